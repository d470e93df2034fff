"""python -m sil navigate [EXPERIMENT.json] [--out DIR] [--laws conventional,exponential] [--bin DIR]
                        [--transport lcm|can [--ifname IF] [--vm]] [--plant-impl python|c] [--laps N]
                        [--form cfdl|pfdl|ffdl|mimo] [--q X] [--m 1|2] [--Phi1 a,b,c,d]
                        [--phi-max X] [--L N] [--Ly N] [--Lu N] [--rho-vec a,..] [--phi-init a,..]

Navigation end to end through the SIL: `navctl-node --mode navigate` plans a path with the APF
against the mecanum plant's map (sil/plants/mecanum.py answers the sensing queries; the robot
does not move), resamples it by arc length into K steps per axis and drives it with two
ILC-MFAC channels (x, y) over N laps, learning lap after lap; the plant puts the robot back at
the start between laps. One node + plant pair per control law, each in its own private network
namespace over LCM, or with --transport can over CAN FD on vcan (sil/plants/mecanum_can.py, the
laws in a row in one boot of the CAN VM when this kernel has no vcan; node.candump in place of
node.lcmlog). --plant-impl c (experiment key plant_impl) serves the mecanum plant with its C
twin (navctl-mecanum-plant, navctl-mecanum-plant-can: the same bits). Default experiment:
sil/experiments/navigate-U.json.

Controller (experiment keys of the same names, or the options, which override them; SPEC 6.7):
form cfdl (default: two section-1 channels, x and y), pfdl or ffdl (one SPEC 6 controller per
axis), mimo (one 2 x 2 MIMO CFDL controller: inputs u_x, u_y, outputs the x, y tracking errors;
m = 1 gives one 1 x 1 per axis, section 1 bit for bit); q the ILC Q-filter weight (0..0.25, with
cfdl it runs pfdl L = 1); Phi1 (m*m values, row-major), phi_max (mimo), L (pfdl), Ly, Lu (ffdl),
rho_vec, phi_init (pfdl, ffdl). A bad value exits 2 naming the parameter.

Run folder DIR (created; default a new temporary folder): metrics.json (both laws),
summary.txt, config.json, and one folder per law (DIR/<law>/) with node.lcmlog, plant.lcmlog,
metrics.json (per-lap MSE and max |e| per axis, recomputed from the node's log with SPEC's
formula and compared with the node's own, minimum clearance of the driven trajectory, lap time,
status), task.json and the processes' output. A lap that collides, or a safety stop, is a
failure: status and exit code say so. Exit: 0 every law done, else the first law's node exit
code (1 plan not reached, 2 bad experiment, 3 tracker error, 4 plant lost, 5 transport,
6 mismatch, 7 safety stop).
"""
import argparse
import concurrent.futures
import hashlib
import json
import math
import pathlib
import sys
import tempfile
import time
from typing import Optional

import lcm

from sil import ROOT
from sil import plan as plan_mod
from sil import runner
from sil import safeio
from sil import scenario as scenario_mod
from sil.logs import candump
from sil.logs.readers import read_plan_log
from sil.plants import mecanum
from sil.report import plots_nav
from sil.report.nav import build_nav_section
from sil.transport import can_batch, lcm_bus
from sil.transport import faults as faults_mod

DEFAULT_EXPERIMENT = ROOT / "sil" / "experiments" / "navigate-U.json"
LAWS = ("conventional", "exponential")
TRACKER_KEYS = ("alpha", "eta", "rho", "lambda", "mu", "beta", "phi1", "eps")
TRACKER_DEFAULTS = {"alpha": 1.0, "eta": 1.0, "rho": 0.2, "lambda": 1.0, "mu": 2.0, "beta": 0.4,
                    "phi1": 0.4, "eps": 0.01}
FORMS = ("cfdl", "pfdl", "ffdl", "mimo")
# the controller's keys (SPEC 6.7), the forms using each, and the node option of each
FAMILY_KEYS = {"L": ("pfdl",), "Ly": ("ffdl",), "Lu": ("ffdl",), "m": ("mimo",),
               "rho_vec": ("pfdl", "ffdl"), "phi_init": ("pfdl", "ffdl"), "Phi1": ("mimo",),
               "phi_max": ("mimo",), "q": FORMS}
FAMILY_OPTS = {"L": "--L", "Ly": "--Ly", "Lu": "--Lu", "m": "--m", "rho_vec": "--rho-vec",
               "phi_init": "--phi-init", "Phi1": "--Phi1", "phi_max": "--phi-max", "q": "--q"}
EXPERIMENT_KEYS = {"name", "description", "scenario", "method", "set", "laws", "tracker", "K",
                   "laps", "profile", "feedforward", "u_max", "margin", "plant", "sense_radius",
                   "resend_ms", "timeout_ms", "diverge_limit", "form", "plant_impl", "faults",
                   *plan_mod.REALISM_KEYS} | set(FAMILY_KEYS)
# the C twins of the mecanum plant (sil/plants/lockstep/mecanum_plant.c), per transport
C_PLANT = {"lcm": "navctl-mecanum-plant", "can": "navctl-mecanum-plant-can"}
STATUS = {0: "done", 1: "plan_not_reached", 2: "bad_configuration", 3: "tracker_error",
          4: "plant_lost", 5: "transport_error", 6: "config_mismatch", 7: "safety_stop"}
LAP_STATUS = {0: "ok", 1: "safety_stop", 2: "collision", 3: "error"}


class NavError(ValueError):
    """A bad experiment file or option (exit 2)."""


def _finite(v, key: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise NavError(f"{key}: invalid parameter {key} (a finite number; SPEC 6.7)")
    return float(v)


def _integer(v, key: str, lo: int, hi: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) and not (isinstance(v, float) and v.is_integer()):
        raise NavError(f"{key}: invalid parameter {key} (an integer, {lo} <= {key} <= {hi}; SPEC 6.7)")
    if not lo <= int(v) <= hi:
        raise NavError(f"{key}: invalid parameter {key} ({lo} <= {key} <= {hi}; SPEC 6.7)")
    return int(v)


def _vector(v, key: str, n: int, what: str) -> list:
    if isinstance(v, str):  # "a,b,c" (the command line's form)
        try:
            v = [float(x) for x in v.split(",")]
        except ValueError:
            raise NavError(f"{key}: invalid parameter {key} (comma-separated finite numbers)") from None
    if not isinstance(v, list) or len(v) != n:
        raise NavError(f"{key}: invalid parameter {key} ({n} values: {what}; SPEC 6.7)")
    return [_finite(x, key) for x in v]


def family(raw: dict, tracker: dict) -> Optional[dict]:
    """The controller of the experiment: None for section 1's two channels (form cfdl without
    q: the default, whose experiment and files stay as they were), else the SPEC 6 family's
    keys with their defaults filled in ({"form", "q", and the form's structure and vectors}).
    NavError naming the parameter (SPEC 6.7) on a bad value or a key of another form."""
    form = raw.get("form", "cfdl")
    if form not in FORMS:
        raise NavError(f"form: invalid parameter form {form!r} (cfdl|pfdl|ffdl|mimo)")
    for key, forms in FAMILY_KEYS.items():
        if raw.get(key) is not None and form not in forms:
            raise NavError(f"{key}: invalid parameter {key}: not used by form {form} (SPEC 6.7)")
    if form == "cfdl" and raw.get("q") is None:
        return None
    q = _finite(raw.get("q", 0.0), "q")
    if not 0.0 <= q <= 0.25:
        raise NavError("q: invalid parameter q (0 <= q <= 0.25; SPEC 6.6)")
    fam = {"form": "pfdl" if form == "cfdl" else form, "q": q}
    eps = tracker["eps"]
    if fam["form"] == "mimo":
        m = _integer(raw.get("m", 2), "m", 1, 2)  # navigation has two axes
        fam["m"] = m
        if raw.get("Phi1") is not None:
            P = _vector(raw["Phi1"], "Phi1", m * m, "m*m, row-major")
            if any(P[i * m + i] == 0.0 for i in range(m)):
                raise NavError("Phi1: invalid parameter Phi1 (every diagonal entry non-zero)")
            fam["Phi1"] = P
        if raw.get("phi_max") is not None:
            pm = _finite(raw["phi_max"], "phi_max")
            if not pm > eps:
                raise NavError(f"phi_max: invalid parameter phi_max (> eps = {eps!r})")
            fam["phi_max"] = pm
        return fam
    if fam["form"] == "pfdl":
        fam["L"] = _integer(raw.get("L", 1), "L", 1, 8)
        n, c = fam["L"], 0
    else:
        fam["Ly"] = _integer(raw.get("Ly", 0), "Ly", 0, 4)
        fam["Lu"] = _integer(raw.get("Lu", 1), "Lu", 1, 4)
        n, c = fam["Ly"] + fam["Lu"], fam["Ly"]
    if raw.get("rho_vec") is not None:
        r = _vector(raw["rho_vec"], "rho_vec", n, "one per entry")
        if any(x < 0.0 for x in r) or not r[c] > 0.0:
            raise NavError("rho_vec: invalid parameter rho_vec (values >= 0, the control entry > 0)")
        fam["rho_vec"] = r
    if raw.get("phi_init") is not None:
        v = _vector(raw["phi_init"], "phi_init", n, "one per entry")
        if v[c] == 0.0:
            raise NavError("phi_init: invalid parameter phi_init (the control entry non-zero)")
        fam["phi_init"] = v
    return fam


def family_args(fam: Optional[dict]) -> list:
    """navctl-node options of the controller (none for section 1's two channels)."""
    if fam is None:
        return []
    out = ["--form", fam["form"]]
    for key, opt in FAMILY_OPTS.items():
        v = fam.get(key)
        if v is None:
            continue
        if isinstance(v, list):
            out += [opt, ",".join(repr(float(x)) for x in v)]
        elif isinstance(v, int):
            out += [opt, str(v)]
        else:
            out += [opt, repr(float(v))]
    return out


def controller_name(fam: Optional[dict]) -> str:
    """A short name of the controller: 'SISO x2', 'MIMO 2x2', with q when the filter is on."""
    if fam is None:
        return "SISO x2 (cfdl)"
    f = fam["form"]
    base = {"pfdl": f"SISO x2 (pfdl L {fam.get('L')})", "ffdl": f"SISO x2 (ffdl {fam.get('Ly')},{fam.get('Lu')})",
            "mimo": "MIMO 2x2" if fam.get("m") == 2 else "MIMO 1x1 x2"}[f]
    return base + (f", q {fam['q']:g}" if fam["q"] > 0 else "")


def effective(raw: dict) -> dict:
    """The experiment with every key resolved (defaults filled in); NavError on a bad key."""
    unknown = sorted(set(raw) - EXPERIMENT_KEYS)
    if unknown:
        raise NavError(f"{unknown[0]}: unknown experiment key")
    for key, typ, what in (("set", dict, "an object"), ("tracker", dict, "an object"),
                           ("plant", dict, "an object"), ("laws", list, "an array"),
                           ("name", str, "a string"), ("description", str, "a string"),
                           ("scenario", str, "a string"), ("method", str, "a string"),
                           ("profile", str, "a string")):
        if raw.get(key) is not None and not isinstance(raw[key], typ):  # (found by fuzzing)
            raise NavError(f"{key}: must be {what}")
    exp = {"name": raw.get("name", "navigate"), "description": raw.get("description", ""),
           "scenario": raw.get("scenario", "U"), "method": raw.get("method", "exp_vt"),
           "set": dict(raw.get("set", {})), "laws": list(raw.get("laws", LAWS)),
           "K": int(raw.get("K", 200)), "laps": int(raw.get("laps", 20)),
           "profile": raw.get("profile", "smooth"), "feedforward": bool(raw.get("feedforward", True)),
           "u_max": float(raw.get("u_max", 0.0)), "margin": float(raw.get("margin", 0.1)),
           "sense_radius": raw.get("sense_radius"), "resend_ms": int(raw.get("resend_ms", 200)),
           "timeout_ms": int(raw.get("timeout_ms", 5000)),
           "diverge_limit": float(raw.get("diverge_limit", 1e3)),
           "plant_impl": raw.get("plant_impl", "python")}
    if exp["plant_impl"] not in ("python", "c"):
        raise NavError(f"plant_impl: python or c, not {exp['plant_impl']!r}")
    tr = dict(TRACKER_DEFAULTS)
    for k, v in (raw.get("tracker") or {}).items():
        if k not in TRACKER_DEFAULTS:
            raise NavError(f"tracker.{k}: unknown tracker parameter")
        tr[k] = float(v)
    exp["tracker"] = tr
    fam = family(raw, tr)
    if fam is not None:  # only then: the default experiment (and its id and files) unchanged
        exp["controller"] = fam
    try:
        exp["plant"] = mecanum.plant_params(raw.get("plant") or {})
    except ValueError as exc:
        raise NavError(str(exc)) from None
    for law in exp["laws"]:
        if law not in LAWS:
            raise NavError(f"laws: unknown law {law!r} (conventional|exponential)")
    if exp["profile"] not in ("smooth", "uniform"):
        raise NavError("profile: smooth|uniform")
    if not 1 <= exp["laps"] <= 100000 or not 2 <= exp["K"] <= 1024:
        raise NavError("laps must be >= 1 and K in 2..1024")
    if not (math.isfinite(exp["u_max"]) and exp["u_max"] >= 0):
        raise NavError("u_max: must be a finite number >= 0 (0 = off)")
    if not (math.isfinite(exp["margin"]) and exp["margin"] >= 0):
        raise NavError("margin: must be a finite number >= 0")
    try:  # the mecanum plant's realism (issue 21): in exp only when on (the ids of before)
        exp.update(plan_mod.check_realism({k: raw[k] for k in plan_mod.REALISM_KEYS if k in raw}))
    except plan_mod.PlanError as exc:
        raise NavError(str(exc)) from None
    try:  # loss faults on the plant's answers: in exp only when on, never in the id
        loss = faults_mod.check_loss(raw.get("faults"))
    except ValueError as exc:
        raise NavError(str(exc)) from None
    if loss:
        exp["faults"] = loss
    if exp["plant_impl"] == "c" and (loss or realism_of(exp)):
        raise NavError("plant_impl c: the C mecanum plant twin has no realism options and no "
                       "answer faults (use the Python plant)")
    return exp


def realism_of(exp: dict) -> dict:
    """The realism options of an effective() experiment ({} when off)."""
    return {k: exp[k] for k in plan_mod.REALISM_KEYS if k in exp}


def experiment_id(exp: dict, scn, law: str) -> str:
    """16 hex digits of the SHA-256 of the canonical experiment (world, task, law, plant)."""
    canon = json.dumps({"scenario": {"name": scn.name, "start": scn.start, "goal": scn.goal,
                                     "points": scn.points, "planner": scn.planner},
                        "exp": {k: v for k, v in exp.items()  # (plant_impl: the same bits)
                                if k not in ("name", "description", "laws", "plant_impl", "faults")},
                        "law": law}, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(canon.encode()).hexdigest()[:16]


# ------------------------------------------------------------------ log analysis
def spec_mse(e) -> tuple:
    """SPEC's MSE routine: (sum of e*e in order)/len, and max |e|."""
    s = 0.0
    mx = 0.0
    for v in e:
        s = s + v * v
        a = abs(v)
        if a > mx:
            mx = a
    return s / len(e), mx


def _nav_messages(log: pathlib.Path, bin_dir: pathlib.Path):
    """(channel, message) of the navigation channels of the node's log: an LCM event log, or
    a candump log of a CAN run (sil/logs/candump.py gives the same attribute names)."""
    chans = (mecanum.CH_NAV_CMD, mecanum.CH_NAV_STATE, mecanum.CH_NAV_LAP)
    if candump.is_candump(log):
        for ch, msg, _ts in candump.messages(log, channels=chans):
            yield ch, msg
        return
    m = lcm_bus.types(bin_dir)
    types = {mecanum.CH_NAV_CMD: m.nav_command_t, mecanum.CH_NAV_STATE: m.nav_state_t,
             mecanum.CH_NAV_LAP: m.nav_lap_t}
    ev = lcm.EventLog(str(log), "r")
    try:
        for e in ev:
            if e.channel in types:
                yield e.channel, types[e.channel].decode(e.data)
    finally:
        ev.close()


def analyse(run_dir: pathlib.Path, bin_dir: pathlib.Path, scn, K: int,
            log_name: str = "node.lcmlog") -> dict:
    """The run from the node's log run_dir/log_name (LCM, or candump over CAN): planned path
    (sil.logs.readers.read_plan_log), per lap the driven trajectory, references, the node's lap
    reports and the per-axis MSE recomputed here."""
    log = run_dir / log_name
    out = {"plan": None, "laps": {}, "node_laps": {}, "status": None}
    if not log.is_file():
        return out
    out["plan"] = read_plan_log(log, bin_dir, goal=scn.goal)
    cmd_seen, st_seen = set(), set()
    laps = out["laps"]
    for ch, msg in _nav_messages(log, bin_dir):
        if ch == mecanum.CH_NAV_CMD:
            c = msg
            key = c.seq & 0xFFFFFFFF
            if key in cmd_seen:
                continue
            cmd_seen.add(key)
            if c.status == 0:
                laps.setdefault(c.lap, {"pos": {}, "clear": {}, "ref": {}, "u": {}, "sp": {}})
                L = laps[c.lap]
                L["ref"][c.k] = list(c.ref)
                L["u"][c.k] = list(c.u)
                L["sp"][c.k] = list(c.setpoint)
            else:
                out.setdefault("safe_commands", []).append({"lap": c.lap, "k": c.k, "status": c.status})
        elif ch == mecanum.CH_NAV_STATE:
            s = msg
            key = (s.lap, s.k)
            if key in st_seen:
                continue
            st_seen.add(key)
            L = laps.setdefault(s.lap, {"pos": {}, "clear": {}, "ref": {}, "u": {}, "sp": {}})
            L["pos"][s.k] = list(s.position)
            L["clear"][s.k] = s.clearance
        elif ch == mecanum.CH_NAV_LAP:
            r = msg
            out["node_laps"][r.lap] = {"status": LAP_STATUS.get(r.status, str(r.status)),
                                      "steps": r.steps, "mse": list(r.mse),
                                      "max_abs_e": list(r.max_abs_e),
                                      "min_clearance": r.min_clearance,
                                      "saturated_steps": r.saturated_steps}
    start = scn.start
    for n, L in laps.items():
        ks = sorted(L["pos"])
        L["trajectory"] = [L["pos"][k] for k in ks]
        cl = [L["clear"][k] for k in ks]
        L["min_clearance"] = min(cl) if cl else None
        complete = all(k in L["pos"] for k in range(1, K + 2)) and all(k in L["ref"] for k in range(1, K + 1))
        L["complete"] = complete
        if complete:
            mse, mx = [], []
            for i in range(2):
                e = []
                for k in range(2, K + 2):
                    yd = L["ref"][k - 1][i] - start[i]
                    y = L["pos"][k][i] - start[i]
                    e.append(yd - y)
                a, b = spec_mse(e)
                mse.append(a)
                mx.append(b)
            L["mse"], L["max_abs_e"] = mse, mx
    return out


def _num(x):
    return None if isinstance(x, float) and not math.isfinite(x) else x


def law_setup(exp: dict, scn, law: str, run_dir: pathlib.Path, bin_dir: pathlib.Path,
              bus: list) -> tuple:
    """(node argv, experiment id, sensing radius) of one law (writes run_dir/task.json); bus:
    runner.lcm_bus_args or can_bus_args."""
    run_dir.mkdir(parents=True, exist_ok=True)
    runner.clear(run_dir, ("node.lcmlog", "plant.lcmlog", "exit.json", "node.pid", "plant.pid",
                           "plant.ready", "metrics.json"))
    exp_id = experiment_id(exp, scn, law)
    task = plan_mod.task_of(scn)
    (run_dir / "task.json").write_text(json.dumps(task, indent=1) + "\n")
    tr = exp["tracker"]
    node = [str(bin_dir / "navctl-node"), "--mode", "navigate", "--task", str(run_dir / "task.json"),
            "--method", exp["method"], "--law", law, "--K", str(exp["K"]), "--laps", str(exp["laps"]),
            "--profile", exp["profile"], "--feedforward", "on" if exp["feedforward"] else "off",
            "--u-max", repr(exp["u_max"]), "--margin", repr(exp["margin"]),
            "--diverge-limit", repr(exp["diverge_limit"]),
            "--experiment-id", exp_id, *bus,
            "--resend-ms", str(exp["resend_ms"]), "--timeout-ms", str(exp["timeout_ms"]), "--quiet"]
    for k in TRACKER_KEYS:
        node += [f"--{k}", repr(tr[k])]
    node += family_args(exp.get("controller"))
    for k, v in exp["set"].items():
        node += ["--set", f"{k}={v}"]
    radius = scn.planner["Po"] if exp["sense_radius"] is None else float(exp["sense_radius"])
    return node, exp_id, radius


def run_law(exp: dict, scn, scen_path: pathlib.Path, law: str, run_dir: pathlib.Path,
            bin_dir: pathlib.Path, url: str = lcm_bus.DEFAULT_URL) -> dict:
    """One law: node and mecanum plant in a private namespace into run_dir; returns metrics."""
    node, exp_id, radius = law_setup(exp, scn, law, run_dir, bin_dir,
                                     runner.lcm_bus_args(url, run_dir))
    prog = ([str(bin_dir / C_PLANT["lcm"])] if exp["plant_impl"] == "c"
            else [sys.executable, "-m", "sil.plants.mecanum"])
    plant = [*prog, str(scen_path), "--experiment-id", exp_id,
             "--K", str(exp["K"]), "--laps", str(exp["laps"]), "--sense-radius", repr(radius),
             "--lcm-url", url, "--log", str(run_dir / "plant.lcmlog"),
             "--timeout-ms", str(2 * exp["timeout_ms"] + 1000),
             "--ready-file", str(run_dir / "plant.ready"), "--bin", str(bin_dir)]
    plant += plan_mod.realism_argv(realism_of(exp))
    plant += faults_mod.loss_argv(exp.get("faults") or {}, exp.get("seed", 0))
    for k, v in exp["set"].items():
        plant += ["--set", f"{k}={v}"]
    for k, v in exp["plant"].items():
        plant += ["--param", f"{k}={v!r}"]
    t0 = time.monotonic()
    node_rc, plant_rc, error = runner.launch(run_dir, runner.procs(run_dir, plant, node))
    wall = time.monotonic() - t0
    return finish_law(exp, scn, law, run_dir, bin_dir, exp_id, node_rc, plant_rc, error, wall)


def finish_law(exp: dict, scn, law: str, run_dir: pathlib.Path, bin_dir: pathlib.Path,
               exp_id: str, node_rc, plant_rc, error, wall: float,
               log_name: str = "node.lcmlog") -> dict:
    """The metrics of a finished law from the node's log (run_dir/metrics.json)."""
    an = analyse(run_dir, bin_dir, scn, exp["K"], log_name)
    lg = an["plan"]
    laps = an["laps"]
    nl = an["node_laps"]
    done = sorted(n for n, L in laps.items() if L.get("complete") and n in nl and nl[n]["status"] == "ok")
    per_lap = []
    agree = True
    for n in sorted(set(laps) | set(nl)):
        L = laps.get(n, {})
        r = nl.get(n)
        row = {"lap": n, "status": r["status"] if r else ("incomplete" if not L.get("complete") else "ok"),
               "mse": L.get("mse"), "max_abs_e": L.get("max_abs_e"),
               "min_clearance": _num(L.get("min_clearance")) if L else None,
               "steps": len(L.get("trajectory", [])), "saturated_steps": r["saturated_steps"] if r else None}
        if r and L.get("mse") is not None:
            same = all(float(a).hex() == float(b).hex() for a, b in zip(r["mse"] + r["max_abs_e"],
                                                                      L["mse"] + L["max_abs_e"]))
            row["node_mse_agrees"] = same
            agree = agree and same
        per_lap.append(row)
    collided = [row["lap"] for row in per_lap if row["status"] == "collision" or
                (row["min_clearance"] is not None and row["min_clearance"] < 0)]
    status = STATUS.get(node_rc, "error")
    if collided:
        status = "collision"
    clear_all = [row["min_clearance"] for row in per_lap if row["min_clearance"] is not None]
    res = lg["result"] if lg else None
    metrics = {
        "law": law, "status": status, "exit_code": node_rc, "plant_exit_code": plant_rc,
        "laps_done": len(done), "laps_requested": exp["laps"], "K": exp["K"],
        "lap_time_s": exp["K"] * exp["plant"]["T"],
        "mse_x": [row["mse"][0] if row["mse"] else None for row in per_lap],
        "mse_y": [row["mse"][1] if row["mse"] else None for row in per_lap],
        "max_abs_e_x": [row["max_abs_e"][0] if row["max_abs_e"] else None for row in per_lap],
        "max_abs_e_y": [row["max_abs_e"][1] if row["max_abs_e"] else None for row in per_lap],
        "min_clearance": min(clear_all) if clear_all else None,
        "min_clearance_per_lap": [row["min_clearance"] for row in per_lap],
        "collision_laps": collided, "margin": exp["margin"],
        "safety_stop": node_rc == 7, "node_mse_agrees": agree if per_lap else None,
        "laps": per_lap,
        "plan": {"status": lg["status"] if lg else None,
                 "length": _num(res["length"]) if res else None,
                 "min_dist": _num(res["min_dist"]) if res else None,
                 "iterations": res["iterations"] if res else None,
                 "path": lg["path_list"] if lg else []},
        "trajectories": {str(n): laps[n]["trajectory"] for n in sorted(laps)},
        "safe_commands": an.get("safe_commands", []),
        "config_plant": exp["plant"], "plant_impl": exp["plant_impl"],
        **({"controller": exp["controller"]} if exp.get("controller") else {}),
        "experiment_id": exp_id, "wall_time_s": wall,
        "lap_wall_s": wall / max(1, len(laps)),
    }
    if error:
        metrics["error"] = error
    elif node_rc not in (0,):
        err = run_dir / "node.err"
        text = err.read_text().strip() if err.is_file() else ""
        if text:
            metrics["error"] = text.splitlines()[-1]
    (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=1) + "\n")
    return metrics


def load_scenario(exp: dict) -> tuple:
    """(scenario, its path) of exp; NavError when it cannot be loaded or is not 2D."""
    scen_path = plan_mod.scenario_path(exp["scenario"])
    try:
        scn = plan_mod.load(scen_path, exp["method"], {k: str(v) for k, v in exp["set"].items()})
    except plan_mod.PlanError as exc:
        raise NavError(str(exc)) from None
    if scn.dim != 2:
        raise NavError(f"{scen_path}: dim: navigation is 2D")
    return scn, scen_path


def can_run(exp: dict, scn, scen_path: pathlib.Path, law: str, run_dir: pathlib.Path,
            bin_dir: pathlib.Path, ifname: str = runner.IFNAME) -> tuple:
    """(job, finish) of one law over CAN FD for runner.run_can: the node over SocketCAN, the
    mecanum plant (sil/plants/mecanum_can.py) served by sil/transport/can_batch.py."""
    node, exp_id, radius = law_setup(exp, scn, law, run_dir, bin_dir,
                                     runner.can_bus_args(ifname, run_dir))
    job = {"name": f"navigate-{law}", "kind": "navigate", "run_dir": str(run_dir),
           "node_argv": node, "faults": {},
           "plant": {"scenario": str(scen_path), "overrides": {k: str(v) for k, v in exp["set"].items()},
                     "sense_radius": radius, "K": exp["K"], "laps": exp["laps"],
                     "params": exp["plant"], "experiment_id": exp_id, "realism": realism_of(exp)},
           "node_timeout_s": can_batch.node_timeout_s(exp["K"] * exp["laps"])}
    if exp.get("faults"):
        job["plant"]["answer_faults"] = dict(exp["faults"], seed=exp.get("seed", 0))
    if exp["plant_impl"] == "c":  # the C twin, started by can_batch as a program
        job["plant_argv"] = [str(bin_dir / C_PLANT["can"]), str(scen_path), "--ifname", ifname,
                             "--experiment-id", exp_id, "--K", str(exp["K"]),
                             "--laps", str(exp["laps"]), "--sense-radius", repr(radius),
                             "--log", str(run_dir / "plant.candump"),
                             "--timeout-ms", str(2 * exp["timeout_ms"] + 1000)]
        for k, v in exp["set"].items():
            job["plant_argv"] += ["--set", f"{k}={v}"]
        for k, v in exp["plant"].items():
            job["plant_argv"] += ["--param", f"{k}={v!r}"]

    def finish(result, error):
        node_rc, plant_rc, wall, error = runner.outcome(result, error)
        m = finish_law(exp, scn, law, run_dir, bin_dir, exp_id, node_rc, plant_rc, error, wall,
                       "node.candump")
        m["transport"] = "can"
        m["can"] = runner.can_line(run_dir)
        runner.note_capture(run_dir, m)
        if result:
            m["plant_counts"] = result.get("plant_counts")
        (run_dir / "metrics.json").write_text(json.dumps(m, indent=1) + "\n")
        return m
    return job, finish


def run_experiment(exp: dict, run_dir, bin_dir=None, jobs: int = 2, transport: str = "lcm",
                   ifname: str = runner.IFNAME, use_vm=None, can_profile: str = "fd") -> dict:
    """Every law of exp (validated by effective()) into run_dir/<law>/ over transport (lcm: in
    private namespaces; can: CAN FD on vcan, on this host or in one boot of the CAN VM, which
    raises runner.VmError when it is not ready); returns the combined metrics written to
    run_dir/metrics.json."""
    bin_dir = pathlib.Path(bin_dir or lcm_bus.default_bin_dir()).resolve()
    run_dir = pathlib.Path(run_dir).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    scn, scen_path = load_scenario(exp)
    (run_dir / "config.json").write_text(json.dumps({**exp, "scenario_file": str(scen_path)},
                                                    indent=1, default=str) + "\n")
    t0 = time.monotonic()
    results = {}
    if transport == "can":
        ms, _info = runner.run_can([can_run(exp, scn, scen_path, law, run_dir / law, bin_dir, ifname)
                                    for law in exp["laws"]], bin_dir, ifname=ifname, use_vm=use_vm,
                                   can_profile=can_profile)
        results = dict(zip(exp["laws"], ms))
    else:
        with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            futs = {law: pool.submit(run_law, exp, scn, scen_path, law, run_dir / law, bin_dir)
                    for law in exp["laws"]}
            for law in exp["laws"]:
                results[law] = futs[law].result()
    statuses = [results[law]["status"] for law in exp["laws"]]
    overall = "done" if all(s == "done" for s in statuses) else next(s for s in statuses if s != "done")
    combined = {"name": exp["name"], "scenario": scn.name, "method": exp["method"],
                "status": overall, "transport": transport, "laws": results, "wall_time_s": time.monotonic() - t0,
                "config": exp}
    (run_dir / "metrics.json").write_text(json.dumps(combined, indent=1, default=str) + "\n")
    lines = []
    for law in exp["laws"]:
        r = results[law]
        mx, my = r["mse_x"], r["mse_y"]
        lines.append(f"status {r['status']} law {law} laps {r['laps_done']}/{r['laps_requested']} "
                     f"mse_x lap1 {mx[0] if mx else None!r} last {mx[-1] if mx else None!r} "
                     f"mse_y lap1 {my[0] if my else None!r} last {my[-1] if my else None!r} "
                     f"min_clearance {r['min_clearance']!r} exit {r['exit_code']} run {run_dir / law}"
                     + (f" controller {controller_name(exp['controller'])}" if exp.get("controller") else ""))
    (run_dir / "summary.txt").write_text("\n".join(lines) + "\n")
    combined["summary"] = lines
    return combined


def report_lines(out_dir, experiment=DEFAULT_EXPERIMENT, bin_dir=None,
                 transport: str = "lcm") -> tuple:
    """For the reproduction report: runs the experiment (both laws) into out_dir/navigate over
    transport (lcm, or can: CAN FD on vcan), writes its plots into out_dir and returns
    (Markdown lines of the navigation section, True when every law completed every lap
    safely)."""
    out_dir = pathlib.Path(out_dir)
    exp = effective(safeio.load_json(experiment))  # (capped, strict: sil/safeio.py)
    m = run_experiment(exp, out_dir / "navigate", bin_dir,
                       transport="can" if transport == "can" else "lcm")
    raw = safeio.load_json(plan_mod.scenario_path(exp["scenario"]))
    m["plots"] = [plots_nav.trajectories(raw, m["laws"], out_dir / "nav-trajectories.png").name,
                  plots_nav.mse_per_lap(m["laws"], out_dir / "nav-mse.png").name]
    return build_nav_section(m), m["status"] == "done"


def _cli_value(key: str, v: str):
    """A controller option's text as the experiment key's value (NavError when malformed)."""
    try:
        if key in ("L", "Ly", "Lu", "m"):
            return int(v)
        if key in ("rho_vec", "phi_init", "Phi1"):
            return [float(x) for x in v.split(",")]
        return float(v)
    except ValueError:
        raise NavError(f"{key}: invalid parameter {key}: {v!r}") from None


def main(argv: list) -> int:
    ap = argparse.ArgumentParser(prog="python -m sil navigate", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("experiment", nargs="?", default=str(DEFAULT_EXPERIMENT),
                    help="experiment JSON (default sil/experiments/navigate-U.json)")
    ap.add_argument("--out", help="run folder (created; default a new temporary folder)")
    ap.add_argument("--laws", help="comma-separated subset of the experiment's laws")
    ap.add_argument("--laps", type=int, help="override the number of laps")
    runner.realism_fault_options(ap, "mecanum plant", (
        ("noise_sigma", "measurement noise sigma: the node gets position + SIGMA * gaussian "
         "per axis"),
        ("disturbance_sigma", "input disturbance sigma: the servo follows setpoint + SIGMA * "
         "gaussian per axis"),
        ("y0_sigma", "initial-state jitter sigma: each lap starts at start + SIGMA * gaussian "
         "per axis")), "overrides the file; default 0: off")
    ap.add_argument("--transport", choices=["lcm", "can"], default="lcm",
                    help="lcm (default: private network namespaces) or can: CAN FD frames on a "
                         "vcan interface (this host's, or the CAN VM's)")
    ap.add_argument("--ifname", default=runner.IFNAME, help="CAN FD interface (default vcan0)")
    ap.add_argument("--can-profile", dest="can_profile", choices=["fd", "classic"], default="fd",
                    help="--transport can: fd (default: CAN FD frames) or classic (ISO 11898-1 "
                         "frames of at most 8 bytes: each message cut into parts, "
                         "firmware/frames/can_seg.h)")
    ap.add_argument("--vm", action="store_true",
                    help="--transport can: run in the CAN VM even when this kernel has vcan")
    ap.add_argument("--form", choices=FORMS, help="controller: cfdl (default: two section-1 "
                    "channels), pfdl|ffdl (one SPEC 6 controller per axis), mimo (one 2 x 2)")
    for key, opt in FAMILY_OPTS.items():
        if key != "form":
            ap.add_argument(opt, dest=f"fam_{key}", metavar="V",
                            help=f"SPEC 6.7's {key} (forms: {', '.join(FAMILY_KEYS[key])})")
    ap.add_argument("--plant-impl", dest="plant_impl", choices=["python", "c"],
                    help="the mecanum plant: python (sil/plants/mecanum.py) or c (its C twin "
                         "navctl-mecanum-plant(-can): the same bits); default the experiment's "
                         "plant_impl, else python")
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument("--bin", help="host programs' folder (default $NAVCTL_BIN or build/host/bin)")
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    try:
        raw = safeio.load_json(args.experiment)  # capped, regular file, strict JSON
        if not isinstance(raw, dict):
            raise NavError("the experiment must be a JSON object")
        if args.laws:
            raw["laws"] = args.laws.split(",")
        if args.laps:
            raw["laps"] = args.laps
        if args.form:
            raw["form"] = args.form
        for key in FAMILY_OPTS:
            v = getattr(args, f"fam_{key}")
            if v is not None:
                raw[key] = _cli_value(key, v)
        if args.plant_impl:
            raw["plant_impl"] = args.plant_impl
        for k in plan_mod.REALISM_KEYS:
            if getattr(args, k) is not None:
                raw[k] = getattr(args, k)
        if args.fault:
            raw["faults"] = {**(raw.get("faults") or {}), **plan_mod._fault_pairs(args.fault)}
        exp = effective(raw)
    except safeio.InputError as exc:
        sys.stderr.write(f"sil navigate: {exc}\n")
        return 2
    except plan_mod.PlanError as exc:  # a malformed --fault
        sys.stderr.write(f"sil navigate: {exc}\n")
        return 2
    except (NavError, TypeError, ValueError, OverflowError) as exc:  # a value of a wrong type
        sys.stderr.write(f"sil navigate: {args.experiment}: {exc}\n")
        return 2
    bin_dir = pathlib.Path(args.bin).resolve() if args.bin else lcm_bus.default_bin_dir()
    if not (bin_dir / "navctl-node").is_file():
        sys.stderr.write(f"sil navigate: navctl-node not built in {bin_dir} (run make)\n")
        return 2
    if exp["plant_impl"] == "c" and not (bin_dir / C_PLANT[args.transport]).is_file():
        sys.stderr.write(f"sil navigate: {C_PLANT[args.transport]} not built in {bin_dir} (run make)\n")
        return 2
    if args.transport == "lcm" and runner.enter_namespace("sil navigate") is not None:
        return 5
    runner.handle_stop_signals()  # INT, TERM, HUP: forwarded, run folder written, exit 5
    try:  # the output folder, before the run (exit 2)
        run_dir = (safeio.check_out_dir(args.out) if args.out is not None
                   else pathlib.Path(tempfile.mkdtemp(prefix="navctl-nav-")))
    except safeio.InputError as exc:
        sys.stderr.write(f"sil navigate: {exc}\n")
        return 2
    try:
        m = run_experiment(exp, run_dir, bin_dir, transport=args.transport, ifname=args.ifname,
                           use_vm=True if args.vm else None, can_profile=args.can_profile)
    except NavError as exc:
        sys.stderr.write(f"sil navigate: {exc}\n")
        return 2
    except runner.VmError as exc:
        sys.stderr.write(f"sil navigate: {exc}\n")
        return 5
    if not args.quiet:
        for law, r in m["laws"].items():
            print(f"{law}: {r['status']}, {r['laps_done']} laps, min clearance {r['min_clearance']}")
            for row in r["laps"]:
                if row["lap"] in (1, 5, 10) or row is r["laps"][-1]:
                    print(f"  lap {row['lap']:3d} {row['status']:10s} mse {row['mse']} max {row['max_abs_e']}")
            if r.get("error"):
                print(f"  error: {r['error']}")
    for line in m["summary"]:
        print(line)
    for law in exp["laws"]:
        rc = m["laws"][law]["exit_code"]
        if m["laws"][law]["status"] != "done":
            return int(rc) if rc else 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
