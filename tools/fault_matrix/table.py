"""The fault matrix's rows: the faults, the transports they run on, their settings and the
node counter that must see each fault (tools/faults.py)."""
from __future__ import annotations

import dataclasses
from typing import Callable, Optional

from sil import track

# protocol timing and run length per transport (a short re-send keeps 20 % loss fast; the CAN
# VM runs under software emulation, hence its longer times and fewer iterations)
SETTINGS = {
    "lcm": dict(iterations=4, resend_ms=20, timeout_ms=600, trigger_bytes=150_000,
                detect_slack_ms=150, react_slack_ms=60),
    "can": dict(iterations=2, resend_ms=60, timeout_ms=3000, trigger_bytes=250_000,
                detect_slack_ms=1500, react_slack_ms=400),
}
STATUS_NAMES = {1: "diverged", 2: "plant lost", 3: "stop"}
RUN_STOP, RUN_END_ITERATION = 5, 4


# ====================================================================== the rows
@dataclasses.dataclass
class Row:
    key: str
    title: str
    transports: tuple
    exit_code: int
    safe: object            # None: no safe command; int: its status; "attempted": not on the bus
    detect: Optional[str]   # timeout | resend | nan | exit | None
    results: Optional[str]  # same | prefix | differ | None
    log_tail: Optional[int]  # the log must be complete but for this many unanswered requests
    plant_opts: Callable = lambda t: []
    timed: Optional[str] = None      # kill | stop | ifdown: injected by the driver
    injector: bool = False           # LCM: tests/sil/fault_inject.py echo
    node_opts: tuple = ()            # extra node options (bad configuration)
    no_plant: bool = False
    counter: Callable = None         # (counters, faults, transport) -> (ok, text)
    note: str = ""


def _c(c, *names):
    return " ".join(f"{n} {c.get(n)}" for n in names)


def _n(faults, kind):
    return sum(1 for f in faults if f["fault"] == kind)


def _ctr_timeout(c, f, t):
    return c.get("timeouts") == 1, _c(c, "timeouts", "resends")


def _ctr_resend(c, f, t):
    drops = _n(f, "drop")
    return (c.get("timeouts") == 0 and c.get("resends", 0) >= 1 and drops >= 1,
            f"dropped {drops}, " + _c(c, "resends", "timeouts"))


def _ctr_dup(c, f, t):
    ok = c.get("duplicates", 0) > 0 and c.get("stale", 0) > 0 and c.get("unexpected") == 0 \
        and c.get("malformed") == 0 and c.get("timeouts") == 0
    return ok, _c(c, "duplicates", "stale")


def _ctr_reorder(c, f, t):
    late = _n(f, "release")
    return (late >= 1 and c.get("stale") == late and c.get("malformed") == 0,
            f"late {late}, " + _c(c, "stale", "resends"))


def _ctr_malformed(c, f, t):
    bad = _n(f, "corrupt")
    return bad >= 1 and c.get("malformed") == bad, f"corrupted {bad}, " + _c(c, "malformed", "resends")


def _ctr_ignored(c, f, t):
    bad = _n(f, "corrupt")
    got = c.get("unexpected", 0) + c.get("stale", 0)
    return (bad >= 1 and got == bad and c.get("malformed") == 0,
            f"corrupted {bad}, " + _c(c, "unexpected", "stale", "resends"))


def _ctr_undetected(c, f, t):
    bad = _n(f, "corrupt")
    return (bad >= 1 and c.get("malformed") == 0 and c.get("unexpected") == 0,
            f"corrupted {bad}, " + _c(c, "malformed", "unexpected"))


def _ctr_none(c, f, t):
    return c.get("timeouts") == 0, _c(c, "timeouts")


# CAN frame layout (msgs/navctl.dbc): y of TrackState in bytes 24-31, the CRC in bytes 62-63.
# LCM (big-endian, after an 8-byte fingerprint): seq in bytes 8-11; y of tracker_state_t in
# bytes 28-35.
ROWS = [
    Row("killed", "plant killed (SIGKILL)", ("lcm", "can"), 4, 2, "timeout", "prefix", 3,
        timed="kill", counter=_ctr_timeout),
    Row("stopped", "plant stopped (SIGSTOP) beyond the time-out", ("lcm", "can"), 4, 2, "timeout",
        "prefix", 3, timed="stop", counter=_ctr_timeout),
    Row("loss1", "1 % answer loss (seed 1)", ("lcm", "can"), 0, None, "resend", "same", 0,
        plant_opts=lambda t: ["--drop-prob", "0.01", "--drop-seed", "1"], counter=_ctr_resend),
    Row("loss20", "20 % answer loss (seed 1)", ("lcm", "can"), 0, None, "resend", "same", 0,
        plant_opts=lambda t: ["--drop-prob", "0.2", "--drop-seed", "1"], counter=_ctr_resend),
    Row("duplicates", "duplicate and stale answers", ("lcm", "can"), 0, None, None, "same", 0,
        injector=True, plant_opts=lambda t: ["--duplicate-every", "7"] if t == "can" else [],
        counter=_ctr_dup),
    Row("reorder", "reordering (an answer after a later one)", ("lcm", "can"), 0, None, "resend",
        "same", 0, plant_opts=lambda t: ["--reorder-every", "40"], counter=_ctr_reorder),
    Row("corrupt", "corrupted payload", ("lcm", "can"), 0, None, "resend", "same", 0,
        plant_opts=lambda t: ["--corrupt-every", "40", "--corrupt-bytes",
                              "8:0x40" if t == "lcm" else "31:0x01"],
        counter=lambda c, f, t: (_ctr_ignored if t == "lcm" else _ctr_malformed)(c, f, t),
        note="LCM: seq bits flipped (no checksum: caught by the sequence check); CAN: a y bit "
             "flipped (caught by the CRC)"),
    Row("corrupt_value", "corrupted value y (LCM has no payload checksum)", ("lcm",), 0, None, None,
        "differ", 0, plant_opts=lambda t: ["--corrupt-every", "400", "--corrupt-bytes", "30:0x80"],
        counter=_ctr_undetected,
        note="expected to go unnoticed: LCM carries no checksum; over CAN the CRC catches it"),
    Row("fingerprint", "wrong fingerprint (LCM) / wrong CRC (CAN)", ("lcm", "can"), 0, None,
        "resend", "same", 0,
        plant_opts=lambda t: ["--corrupt-every", "40", "--corrupt-bytes",
                              "0:0x01" if t == "lcm" else "62:0x01"], counter=_ctr_malformed),
    Row("nan", "NaN state (iteration 2, step 137)", ("lcm", "can"), 3, 1, "nan", "prefix", 0,
        plant_opts=lambda t: ["--nan-at", "2:137"], counter=_ctr_none),
    Row("badconfig", "bad configuration (--mu 0)", ("lcm", "can"), 2, None, None, None, None,
        node_opts=("--mu", "0"), no_plant=True),
    Row("ifdown", "CAN interface down mid-run", ("can",), 5, "attempted", "exit", "prefix", 1,
        timed="ifdown"),
]


def experiment(transport: str):
    s = SETTINGS[transport]
    exp = track.effective({}, {"iterations": s["iterations"], "resend_ms": s["resend_ms"],
                               "timeout_ms": s["timeout_ms"]})
    return exp, track.experiment_id(exp)
