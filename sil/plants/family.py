"""The MFAC family's options (SPEC 6; navctl-track's and navctl-node's: --form, --L, --Ly, --Lu,
--m, --rho-vec, --phi-init, --Phi1, --phi-max, --q) as the SIL and the plant processes take
them: parsed once, passed on to the node and the plant as the same text, and hashed by both
(sil.transport.lcm_bus.track_family_text, msgs/navctl/track_family_text.h).

A family dict holds the options as given: form (cfdl|pfdl|ffdl|mimo), L, Ly, Lu, m (int or
None), rho_vec, phi_init, Phi1 (lists of floats or None), phi_max, q (float or None). The
family runs when form is not cfdl or q is given (cfdl with --q runs pfdl L = 1, as
navctl-track does); otherwise the run is section 1's, untouched."""
import math
from typing import List, Optional

FORMS = ("cfdl", "pfdl", "ffdl", "mimo")
INTS = ("L", "Ly", "Lu", "m")
LISTS = ("rho_vec", "phi_init", "Phi1")
REALS = ("phi_max", "q")
KEYS = ("form",) + INTS + LISTS + REALS
USED_BY = {"L": ("pfdl",), "Ly": ("ffdl",), "Lu": ("ffdl",), "m": ("mimo",),
           "rho_vec": ("pfdl", "ffdl"), "phi_init": ("pfdl", "ffdl"), "Phi1": ("mimo",),
           "phi_max": ("mimo",), "q": FORMS}
DEFAULTS = {"L": 1, "Ly": 0, "Lu": 1, "m": 1}


def parse_list(text) -> List[float]:
    """"a,b,..." (or a list of numbers) -> finite floats; ValueError if malformed."""
    items = text.split(",") if isinstance(text, str) else list(text)
    out = []
    for v in items:
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"not a comma-separated list of finite numbers: {text!r}") from None
        if isinstance(v, bool) or not math.isfinite(x):
            raise ValueError(f"not a comma-separated list of finite numbers: {text!r}")
        out.append(x)
    if not out or len(out) > 16:
        raise ValueError(f"1..16 values expected: {text!r}")
    return out


def add_options(ap) -> None:
    """The family's options on an argparse parser (dest = the SPEC name; default None)."""
    ap.add_argument("--form", choices=FORMS, help="MFAC form (default cfdl: section 1)")
    for key in INTS:
        ap.add_argument(f"--{key}", dest=key, type=int, help=f"{key} of the form (SPEC 6.7)")
    for key in LISTS:
        ap.add_argument(f"--{key.replace('_', '-')}", dest=key, metavar="a,b,...",
                        help=f"{key} (comma-separated)")
    ap.add_argument("--phi-max", dest="phi_max", type=float, help="mimo: bound on Phi's diagonal")
    ap.add_argument("--q", dest="q", type=float, help="Q-filter weight, 0..0.25")


def from_args(args) -> dict:
    """The family dict of parsed options (lists parsed; ValueError naming the parameter)."""
    fam = {k: getattr(args, k, None) for k in KEYS}
    return check(fam)


def check(fam: dict) -> dict:
    """fam with its lists parsed and its options checked against the form (SPEC 6.7: an option
    of another form is rejected naming it); ValueError otherwise. Ranges are the node's."""
    out = dict(fam)
    form = out.get("form") or "cfdl"
    if form not in FORMS:
        raise ValueError(f"invalid parameter form {form!r} (cfdl|pfdl|ffdl|mimo)")
    out["form"] = form
    for key in LISTS:
        if out.get(key) is not None:
            try:
                out[key] = parse_list(out[key])
            except ValueError as exc:
                raise ValueError(f"invalid parameter {key}: {exc}") from None
    for key, forms in USED_BY.items():
        if out.get(key) is not None and form not in forms:
            raise ValueError(f"invalid parameter {key}: not used by --form {form} (SPEC 6.7)")
    return out


def active(fam: Optional[dict]) -> bool:
    return bool(fam) and ((fam.get("form") or "cfdl") != "cfdl" or fam.get("q") is not None)


def effective(fam: dict) -> dict:
    """The form run and its structure (cfdl with --q: pfdl L = 1), for the hashed text."""
    e = {k: fam.get(k) for k in KEYS}
    if (e["form"] or "cfdl") == "cfdl":
        e["form"] = "pfdl"
    for k, d in DEFAULTS.items():
        if e[k] is None:
            e[k] = d
    return e


def channels(fam: Optional[dict]) -> int:
    """m of the run: the mimo form's m, else 1."""
    if not active(fam) or fam.get("form") != "mimo":
        return 1
    return fam.get("m") if fam.get("m") is not None else 1


def _num(x) -> str:
    return repr(float(x))  # shortest round-trip text: the C side parses the same double


def argv(fam: Optional[dict]) -> List[str]:
    """The options of an active family as navctl-node (and the plants) take them; [] for cfdl."""
    if not active(fam):
        return []
    out = ["--form", fam.get("form") or "cfdl"]
    for key in INTS:
        if fam.get(key) is not None:
            out += [f"--{key}", str(fam[key])]
    for key in LISTS:
        if fam.get(key) is not None:
            out += [f"--{key.replace('_', '-')}", ",".join(_num(v) for v in fam[key])]
    for key in REALS:
        if fam.get(key) is not None:
            out += [f"--{key.replace('_', '-')}", _num(fam[key])]
    return out


def text_of(fam: Optional[dict]) -> Optional[dict]:
    """The dict lcm_bus.track_config_text hashes (None for cfdl)."""
    return effective(fam) if active(fam) else None
