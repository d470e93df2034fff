"""The SPEC 2.3 tracking plant and reference, and the plant process that answers navctl-node
over LCM (`python -m sil.plants.tracking --help`).

Arithmetic: `math` (libm) and plain float operations in SPEC's order, exactly as the C twin
sil/plants/tracking_plant.c, so both give the same bits; numpy only holds arrays.
Protocol (the same as sil/plants/lcm/tracking_plant_lcm.c): each request is answered once with
the request's seq; a request whose seq was just answered gets the stored reply again (the plant
never steps twice); older seqs are ignored; START is answered with the plant's configuration
hash. Exit: 0 stopped by the node, 2 bad option, 4 node lost, 5 transport error, 6 mismatch.
"""
import argparse
import math
import re
import sys

from sil.plants import family, rng
from sil.plants.mimo2 import Mimo2Physics
from sil.plants.rng import Realism  # noqa: F401 - the tracking plant's options (re-exported)
from sil.plants._process import (fault_options, faults_of, lcm_open, lcm_plant_options,
                                 realism_of, realism_options, serve_lcm, write_exit)
from sil.plants.server import LcmCodec, Server
from sil.transport import lcm_bus as lb
from sil.transport.faults import parse_nan_at

PI = 3.14159265358979323846  # the same double as the C twin's PLANT_PI
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")


def round_half_away(x: float) -> float:
    """C's round(): halves away from zero (Python's round() rounds halves to even)."""
    if x < 0.0:
        return -round_half_away(-x)
    f = float(math.floor(x))
    return f + 1.0 if x - f >= 0.5 else f


class TrackingPlant:
    """SPEC 2.3: y[k+1] from y[k] and u[k]; a(k) options paper|hou|zero|const:V; second
    regime paper|script."""

    def __init__(self, a_k: str = "paper", model: str = "paper"):
        self.a_k, self.a_const = parse_ak(a_k)
        if model not in ("paper", "script"):
            raise ValueError(f"invalid plant model {model!r} (paper|script)")
        self.model = model

    def a(self, k: int) -> float:
        r = round_half_away(k / 500.0)
        if self.a_k == "paper":
            return 0.1 * r
        if self.a_k == "hou":
            return 1.0 + r
        if self.a_k == "const":
            return self.a_const
        return 0.0

    def step(self, k: int, y: float, u: float, a_offset: float = 0.0) -> float:
        """y[k+1] (IEEE double; overflow gives inf / nan as in C, never an exception);
        a_offset is added to a(k) (0.0: the same bits as without it)."""
        if k < 250:
            a = self.a(k) if a_offset == 0.0 else self.a(k) + a_offset
            c = u + a * _sin(y)
            return _div(y * u, 1.0 + y * y) + c * c * c
        if self.model == "script":
            return _div(y * (u * u * u), 1.0 + y * y) + u * u * u
        c = u
        return _div(y * u, 1.0 + y * y) + c * c * c


def run_inproc(plant: "TrackingPlant", tracker, K: int, iterations: int, realism: "Realism",
               diverge_limit: float = 1e6):
    """The experiment loop of sil/plants/tracking_experiment.c in Python, for a tracker with
    step(y, yd_next) / end_iteration(y) / metrics() (navctl.Tracker): the MSE per completed
    iteration, and whether it diverged (the twin test's reference)."""
    yd = [yd_next(k) for k in range(K + 1)]
    mse = []
    for _ in range(iterations):
        y = realism.y0()
        a_off = realism.a_offset()
        for k in range(1, K + 1):
            u = tracker.step(realism.measure(y), yd[k])
            y = plant.step(k, y, realism.disturb(u), a_off)
            if not math.isfinite(y) or abs(y) > diverge_limit:
                return mse, True
        tracker.end_iteration(realism.measure(y))
        mse.append(tracker.metrics()[0])
    return mse, False


def yd_next(k: int) -> float:
    """Reference yd[k+1] for step k (SPEC 2.3)."""
    if k < 250:
        m = int(round_half_away(k / 100.0))
        return 0.5 if m % 2 == 0 else -0.5
    return 0.5 * math.sin(k * PI / 100.0) + 0.3 * math.cos(k * PI / 50.0)


def _sin(x: float) -> float:
    return math.sin(x) if math.isfinite(x) else math.nan


def _div(a: float, b: float) -> float:
    """a / b with C semantics for the cases Python raises on (b is never 0 here: 1 + y*y)."""
    try:
        return a / b
    except ZeroDivisionError:
        return math.copysign(math.inf, a) if a != 0.0 and not math.isnan(a) else math.nan


def parse_ak(s: str):
    """("paper"|"hou"|"zero"|"const", V) from "paper|hou|zero|const:V"; ValueError if malformed."""
    if s in ("paper", "hou", "zero"):
        return s, 0.0
    if s.startswith("const:") and _NUMBER.match(s[6:]):
        v = float(s[6:])
        if math.isfinite(v):
            return "const", v
    raise ValueError(f"invalid a(k) {s!r} (paper|hou|zero|const:V)")


# ------------------------------------------------------------------ the physics served
class TrackingPhysics:
    """The tracking plant as the lockstep server's physics (sil/plants/server.py): iteration n,
    step k, output y; served over LCM or CAN (sil.plants.tracking_can)."""

    who = "tracking plant"
    profile = "tracking"
    requests = ("TrackCmd",)
    advice = (". Node and plant must be started with the same K, iterations and experiment id. "
              "Stopping.")

    def __init__(self, plant: TrackingPlant, K: int, iterations: int, experiment_id: str = "",
                 step_us: int = 1000, realism: "Realism" = None, fam: dict = None):
        self.plant, self.K, self.step_us = plant, K, step_us
        self.realism = realism if realism is not None else Realism()
        self.a_offset = 0.0
        if fam:  # a SISO form of the MFAC family: the same messages, its part of the hash
            self.advice = Mimo2Physics.advice
        self.text = lb.track_config_text(K, iterations, experiment_id, fam)
        self.hash = lb.fnv1a64(self.text)
        self.yd = [0.0] + [yd_next(k) for k in range(1, K + 3)]  # yd[k+1] for k = 1..K+2
        self.n = self.k = 0
        self.y = 0.0
        self.counts = {}

    def ack_info(self):
        return self.n, self.K

    def state(self, seq: int, clock):
        yd = self.yd[self.k] if self.k < len(self.yd) else yd_next(self.k)
        return "TrackState", dict(seq=seq, t_us=clock.t_us, iteration=self.n, k=self.k,
                                  y=self.realism.measure(self.y), yd=yd)

    def reset(self, seq: int, iteration: int, clock):
        self.n, self.k, self.y = iteration, 1, 0.0  # y[1] = 0 every iteration
        if self.realism.active():  # the draws of tracking_experiment.c, in its order
            self.y = self.realism.y0()
            self.a_offset = self.realism.a_offset()
        clock.tick()
        return self.state(seq, clock)

    def answer(self, name: str, f: dict, clock):
        if f["iteration"] != self.n or f["k"] != self.k or f["k"] < 1:
            return None
        self.y = self.plant.step(self.k, self.y, self.realism.disturb(f["u"]), self.a_offset)
        self.k += 1
        clock.tick()
        return self.state(f["seq"], clock)


def PlantProcess(bus, msgs, plant: TrackingPlant, K: int, iterations: int, experiment_id: str,
                 step_us: int, realism: "Realism" = None, fam: dict = None) -> Server:
    """The tracking plant served over LCM (realism: the seeded noise options, off by default;
    fam: the MFAC family's options, hashed; plant None: the mimo2 plant of fam["variant"])."""
    return Server(physics(plant, K, iterations, experiment_id, step_us, realism, fam),
                  LcmCodec(bus, msgs), bus)


def physics(plant, K: int, iterations: int, experiment_id: str, step_us: int,
            realism: "Realism" = None, fam: dict = None):
    """The physics of a tracking run: the SPEC 2.3 plant (TrackingPlant), or mimo2 when plant is
    "mimo2" or "mimo2-book" (SPEC 6.9, m = 2 channels)."""
    if isinstance(plant, str):
        return Mimo2Physics("book" if plant == "mimo2-book" else "adapted", K, iterations,
                            experiment_id, step_us, fam)
    return TrackingPhysics(plant, K, iterations, experiment_id, step_us, realism, fam)


def plant_and_family(args):
    """(plant, family text dict) of the tracking plants' options (LCM and CAN processes):
    plant a TrackingPlant, or "mimo2" / "mimo2-book" (SPEC 6.9) for the mimo form with m = 2;
    ValueError naming the parameter when they do not fit together (as navctl-track)."""
    fam = family.from_args(args)
    m = family.channels(fam)
    mimo2 = args.plant in ("mimo2", "mimo2-book")
    if fam["form"] == "mimo" and m >= 3:
        raise ValueError(f"invalid parameter plant: no benchmark plant for m = {m} (tracker: m = 1, "
                         "mimo2: m = 2; SPEC 6.7)")
    if mimo2 and m != 2:
        raise ValueError("invalid parameter plant: mimo2 needs --form mimo --m 2")
    if m == 2 and not mimo2:
        raise ValueError("invalid parameter plant: the tracker plant is SISO (m = 1)")
    plant = args.plant if mimo2 else TrackingPlant(args.a_k, args.plant)
    return plant, family.text_of(fam)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sil.plants.tracking",
                                 description="The SPEC 2.3 tracking plant as an LCM process "
                                 "answering navctl-node (run it inside a private network namespace).")
    ap.add_argument("--a-k", default="paper", help="paper|hou|zero|const:V (default paper)")
    ap.add_argument("--plant", default="paper", choices=["paper", "script", "mimo2", "mimo2-book"],
                    help="paper|script (the SPEC 2.3 plant, m = 1) or mimo2|mimo2-book (SPEC 6.9, "
                    "the 2 x 2 plant: --form mimo --m 2, the m-channel messages)")
    ap.add_argument("--K", type=int, default=500)
    ap.add_argument("--iterations", type=int, default=100)
    family.add_options(ap)
    lcm_plant_options(ap)
    realism_options(ap, "the node receives y + SIGMA * gaussian (default 0: off)",
                    "the plant steps with u + SIGMA * gaussian (default off)",
                    "y[1] = SIGMA * gaussian each iteration (default off)",
                    "a(k) + SIGMA * gaussian, drawn per iteration (default off)")
    ap.add_argument("--nan-at", default=None, metavar="N:K",
                    help="fault injection (tests): the state of iteration N, step K carries y = NaN")
    fault_options(ap)
    try:
        args = ap.parse_args(argv)
        plant, fam = plant_and_family(args)
        realism = realism_of(args)
        if args.K < 2 or args.iterations < 1 or args.step_us < 1:
            raise ValueError("K >= 2, iterations >= 1, step-us >= 1")
        if isinstance(plant, str) and realism.active():
            raise ValueError("the realism options apply to the SPEC 2.3 plant only")
        faults = faults_of(args, parse_nan_at(args.nan_at), "plant")
        answers = faults.active()  # answer faults (with --nan-at alone: no linger, no counts)
        if not answers and faults.nan_at is None:
            faults.close()
            faults = None
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    except ValueError as exc:
        sys.stderr.write(f"tracking plant: {exc}\n")
        return 2
    opened = lcm_open("tracking plant", args, "track")
    if isinstance(opened, int):
        return opened
    msgs, bus = opened
    proc = PlantProcess(bus, msgs, plant, args.K, args.iterations, args.experiment_id, args.step_us,
                        realism, fam)
    proc.faults = faults
    try:
        code = serve_lcm("tracking plant", proc, bus, args,
                         linger_s=faults.linger_s if answers else None)
    finally:
        if faults is not None:
            faults.close()
    write_exit("tracking plant", code, dict(proc.counts, **(faults.counts if answers else {})))
    return code


if __name__ == "__main__":
    sys.exit(main())
