"""make faults: the fault matrix of navctl-node over LCM and over CAN FD (issue 12, item 4).

    python tools/faults.py [--bin DIR] [--build DIR] [--out DIR] [--transport lcm,can]
                           [--only KEY,...] [--list]
    python tools/faults.py drive SPEC.json...  (internal: each row's processes in turn, inside
                                               the private namespace or the CAN VM)
    python tools/faults.py plant-server DIR    (internal: forks the CAN plants in the VM)

Each row runs navctl-node against the tracking plant with one fault and checks, from the logs:
the node's exit code, whether the safe command went out (and its status), the time to detect
(from the fault's injection to the node's reaction, both from timestamps: the plant's fault log
or the injector's clock, and the node's own log), whether the node's log is complete (every
request has its answer, consecutive sequence numbers, every message of the plant's log is in the
node's), whether the results are unchanged where they should be (per-iteration MSE bit for bit
navctl-track's, or its prefix up to the fault), and the node counter that saw the fault.

LCM rows run one at a time, each in its own private network namespace (sil.transport.netns);
the CAN rows run in one VM boot (sil.transport.vm.CanVm.run_many), each on its own vcan
interface. The matrix is printed and written to OUT/matrix.md and OUT/matrix.json (default
OUT: BUILD/faults); the run folders stay in OUT/lcm/KEY and OUT/can/KEY. Exit 0 when every row
holds, 1 when a row fails (or the CAN rows cannot run at all), 2 on a usage error.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import pathlib
import shlex
import signal
import statistics
import subprocess
import sys
import time
from typing import Callable, Dict, List, Optional

import can  # noqa: F401 - imported once by the plant server, inherited by every plant

from sil import ROOT, track
from sil.logs.metrics import mse_and_max
from sil.logs.readers import decoded
from sil.transport import can_bus as cb
from sil.transport import lcm_bus
from sil.transport import lcm_bus as lb
from sil.transport import netns
from sil.transport.vm import CanVm, VmError
from tools import faults_can_plant as fcp
from tools.fault_matrix.judge import assert_log_complete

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


# ====================================================================== the driver
def drive(spec_path: str) -> int:
    """Runs one row's processes (inside the namespace or the VM) and injects a timed fault;
    writes DIR/drive.json (exit codes, injection and node end times in wall-clock us)."""
    spec = json.loads(pathlib.Path(spec_path).read_text())
    d = pathlib.Path(spec["dir"])
    res = {"rcs": {}, "t_inject_us": None, "t_node_end_us": None, "errors": []}
    for cmd in spec.get("setup", []):
        r = subprocess.run(cmd, shell=True, capture_output=True, text=True)
        if r.returncode != 0:
            res["errors"].append(f"setup {cmd!r}: {r.stderr.strip()}")
    procs: Dict[str, subprocess.Popen] = {}
    files = []
    t_end = time.monotonic() + spec.get("run_timeout_s", 120)
    try:
        for pr in spec["procs"]:
            if pr.get("forkserver"):
                p = Forked(pr["forkserver"], pr["name"], d, pr["argv"])
            else:
                out, err = open(d / f"{pr['name']}.out", "w"), open(d / f"{pr['name']}.err", "w")
                files += [out, err]
                p = subprocess.Popen(pr["argv"], stdout=out, stderr=err, stdin=subprocess.DEVNULL)
            procs[pr["name"]] = p
            (d / f"{pr['name']}.pid").write_text(f"{p.pid}\n")
            ready = pr.get("ready_file")
            if ready:
                limit = time.monotonic() + spec.get("ready_timeout_s", 20)
                while not os.path.exists(ready) and p.poll() is None and time.monotonic() < limit:
                    time.sleep(0.005)
                if not os.path.exists(ready):
                    res["errors"].append(f"{pr['name']} never got ready")
        node = procs["node"]
        fault = spec.get("fault")
        if fault:
            trig = pathlib.Path(fault["trigger_file"])
            while node.poll() is None and time.monotonic() < t_end:
                if trig.is_file() and trig.stat().st_size >= fault["trigger_bytes"]:
                    break
                time.sleep(0.002)
            if node.poll() is None:
                target = procs.get("plant")
                res["t_inject_us"] = int(time.time() * 1e6)
                if fault["kind"] == "kill":
                    target.send_signal(signal.SIGKILL)
                elif fault["kind"] == "stop":
                    target.send_signal(signal.SIGSTOP)
                elif fault["kind"] == "ifdown":
                    subprocess.run(["ip", "link", "set", fault["ifname"], "down"], check=False)
            else:
                res["errors"].append("the node ended before the fault was injected")
        while node.poll() is None and time.monotonic() < t_end:
            time.sleep(0.001)
        res["t_node_end_us"] = int(time.time() * 1e6)
        if node.poll() is None:
            res["errors"].append("the node did not end in time (killed)")
            node.kill()
        res["rcs"]["node"] = node.wait()
        if fault and fault["kind"] == "stop" and "plant" in procs:
            procs["plant"].send_signal(signal.SIGCONT)
        grace = time.monotonic() + spec.get("grace_s", 3.0)
        for name, p in procs.items():
            if name == "node":
                continue
            try:
                res["rcs"][name] = p.wait(timeout=max(0.0, grace - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.terminate()
                try:
                    res["rcs"][name] = p.wait(timeout=2.0)
                except subprocess.TimeoutExpired:
                    p.kill()
                    res["rcs"][name] = p.wait()
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
        for f in files:
            f.close()
        for cmd in spec.get("teardown", []):
            subprocess.run(cmd, shell=True, capture_output=True)
    (d / "drive.json").write_text(json.dumps(res) + "\n")
    return 0


# ====================================================================== the plant fork server
# Under the CAN VM's software emulation a Python plant needs about half a minute to import
# python-can and cantools and to read the DBC; the fork server does that once and forks one
# plant process per row (tools/faults_can_plant.py's main in the child, the same code).
class Forked:
    """A plant process forked by the server in `sdir` (Popen's poll/wait/send_signal)."""

    def __init__(self, sdir, name, d, argv):
        self.sdir = pathlib.Path(sdir)
        self.id = f"{d.name}-{name}-{os.getpid()}"
        req = {"argv": argv, "stdout": str(d / f"{name}.out"), "stderr": str(d / f"{name}.err")}
        tmp = self.sdir / f"{self.id}.tmp"
        tmp.write_text(json.dumps(req))
        tmp.rename(self.sdir / f"{self.id}.req")
        pidf = self.sdir / f"{self.id}.pid"
        limit = time.monotonic() + 300
        while not (pidf.is_file() and pidf.read_text().strip()) and time.monotonic() < limit:
            time.sleep(0.005)
        self.pid = int(pidf.read_text())
        self.returncode = None

    def poll(self):
        rcf = self.sdir / f"{self.id}.rc"
        if self.returncode is None and rcf.is_file():
            text = rcf.read_text().strip()
            if text:
                self.returncode = int(text)
        return self.returncode

    def wait(self, timeout=None):
        limit = None if timeout is None else time.monotonic() + timeout
        while self.poll() is None:
            if limit is not None and time.monotonic() >= limit:
                raise subprocess.TimeoutExpired("forked plant", timeout)
            time.sleep(0.005)
        return self.returncode

    def send_signal(self, sig):
        if self.poll() is None:
            try:
                os.kill(self.pid, sig)
            except ProcessLookupError:
                pass

    def terminate(self):
        self.send_signal(signal.SIGTERM)

    def kill(self):
        self.send_signal(signal.SIGKILL)


def _write_atomic(path: pathlib.Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    tmp.rename(path)


def plant_server(sdir: str, idle_s: float = 900.0) -> int:
    """Serves fork requests (SDIR/ID.req) until SDIR/stop exists or idle_s without one."""
    sdir = pathlib.Path(sdir)
    sdir.mkdir(parents=True, exist_ok=True)
    codec = cb.Codec()
    (sdir / "ready").write_text(f"{os.getpid()}\n")
    children: Dict[int, str] = {}
    last = time.monotonic()
    while not (sdir / "stop").exists() and (children or time.monotonic() - last < idle_s):
        for req in sorted(sdir.glob("*.req")):
            spec = json.loads(req.read_text())
            rid = req.stem
            req.unlink()
            pid = os.fork()
            if pid == 0:  # the plant
                code = 5
                try:
                    fd_in = os.open(os.devnull, os.O_RDONLY)
                    fd_out = os.open(spec["stdout"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
                    fd_err = os.open(spec["stderr"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
                    os.dup2(fd_in, 0)
                    os.dup2(fd_out, 1)
                    os.dup2(fd_err, 2)
                    signal.signal(signal.SIGTERM, signal.SIG_DFL)
                    cb.Codec = lambda *a, **k: codec  # the DBC read once, in the server
                    code = fcp.main(spec["argv"][2:])
                except BaseException as exc:  # noqa: BLE001 - report, then leave the child
                    try:
                        os.write(2, f"plant child: {exc!r}\n".encode())
                    except OSError:
                        pass
                finally:
                    try:
                        sys.stdout.flush()
                        sys.stderr.flush()
                    finally:
                        os._exit(code if isinstance(code, int) else 5)
            children[pid] = rid
            _write_atomic(sdir / f"{rid}.pid", f"{pid}\n")
            last = time.monotonic()
        while children:
            pid, status = os.waitpid(-1, os.WNOHANG)
            if pid == 0:
                break
            rid = children.pop(pid, None)
            if rid is not None:
                rc = os.waitstatus_to_exitcode(status)
                _write_atomic(sdir / f"{rid}.rc", f"{rc}\n")
            last = time.monotonic()
        time.sleep(0.005)
    return 0


# ====================================================================== logs, normalised
@dataclasses.dataclass
class Ev:
    ts: int        # wall-clock microseconds
    kind: str      # cmd | run (node requests), state | ack (plant answers), status
    seq: int
    f: dict        # the message's fields
    key: tuple     # (channel or frame id, raw bytes)


def lcm_events(log: pathlib.Path, bindir: pathlib.Path) -> List[Ev]:
    kinds = {lb.CH_TRACK_CMD: "cmd", lb.CH_RUN_NODE: "run", lb.CH_TRACK_STATE: "state",
             lb.CH_RUN_PLANT: "ack", lb.CH_NODE_STATUS: "status"}
    out = []
    if not log.is_file():
        return out
    for ch, msg, data, ts in decoded(log, bindir, with_ts=True):
        f = {k: getattr(msg, k) for k in msg.__slots__}
        out.append(Ev(ts, kinds[ch], msg.seq & 0xFFFFFFFF, f, (ch, data)))
    return out


def can_events(log: pathlib.Path, codec) -> List[Ev]:
    kinds = {"TrackCmd": "cmd", "RunNode": "run", "TrackState": "state", "RunPlant": "ack",
             "NodeStatus": "status"}
    out = []
    if not log.is_file():
        return out
    for ts, _if, fid, data, _fd in cb.read_candump(log):
        try:
            name, sig = codec.decode(fid, data)
        except cb.FrameError:
            continue
        if name in kinds:
            out.append(Ev(int(round(ts * 1e6)), kinds[name], sig["seq"], sig, (fid, data)))
    return out


def first_copies(evs: List[Ev], kinds) -> List[Ev]:
    seen, out = set(), []
    for e in evs:
        if e.kind in kinds and (e.kind, e.seq) not in seen:
            seen.add((e.kind, e.seq))
            out.append(e)
    return out


def safe_commands(evs):
    return [e for e in first_copies(evs, ("cmd",)) if e.f["status"] != 0]


def counters(evs):
    st = [e for e in evs if e.kind == "status"]
    return dict(st[-1].f) if st else {}


def results(evs, K):
    """Per completed iteration, the MSE recomputed from the states in the log (SPEC's sequential
    formula, sil/logs/metrics.py), and whether each equals the MSE the node sent."""
    states: Dict[int, Dict[int, tuple]] = {}
    for e in first_copies(evs, ("state",)):
        states.setdefault(e.f["iteration"], {}).setdefault(e.f["k"], (e.f["y"], e.f["yd"]))
    mse, agrees = [], True
    for e in first_copies(evs, ("run",)):
        if e.f["kind"] != RUN_END_ITERATION:
            continue
        it = states.get(e.f["iteration"], {})
        if not all(k in it for k in range(1, K + 2)):
            agrees = False
            continue
        m, mx = mse_and_max((it[k - 1][1] - it[k][0] for k in range(2, K + 2)), float(K))
        mse.append(m)
        agrees = agrees and m == e.f["mse"] and mx == e.f["max_abs_e"]
    return mse, agrees


def log_complete(evs, plant_evs_keys, K, tail, node_raw=None):
    """The CAN twin of tests/sil/faultlib.assert_log_complete over normalised events; returns
    None when complete, else what is missing."""
    reqs, pos, answered = [], {}, set()
    for i, e in enumerate(evs):
        if e.kind in ("cmd", "run"):
            if e.seq not in pos:
                pos[e.seq] = i
                reqs.append(e)
        elif e.kind in ("state", "ack") and e.seq in pos and pos[e.seq] < i:
            answered.add(e.seq)
    if not reqs:
        return "no request in the node's log"
    seqs = [e.seq for e in reqs]
    for a, b in zip(seqs, seqs[1:]):
        if b != (a + 1) & 0xFFFFFFFF:
            return f"request seqs not consecutive: {a} then {b}"
    need = seqs[:len(seqs) - tail] if tail else seqs
    missing = [s for s in need if s not in answered]
    if missing:
        return f"requests without their answer: {missing[:5]}"
    ks: Dict[int, list] = {}
    for e in reqs:
        if e.kind == "cmd" and e.f["status"] == 0:
            ks.setdefault(e.f["iteration"], []).append(e.f["k"])
    for n, kk in ks.items():
        if kk != list(range(1, len(kk) + 1)) or len(kk) > K:
            return f"iteration {n}: commands k not 1..{len(kk)}"
    if plant_evs_keys is not None:
        node_keys = node_raw if node_raw is not None else {e.key for e in evs}
        node_end = max(e.ts for e in evs)
        lost = [k for ts, k in plant_evs_keys if ts <= node_end and k not in node_keys]
        if lost:
            return f"{len(lost)} frames of the plant's log are not in the node's log"
    return None


def reaction_times(evs, faults, kinds=("drop", "corrupt", "hold")):
    """For each injected answer fault: ms from the fault to the node's next transmission of the
    same request (its re-send). Faults the node did not need to react to (it already had an
    answer to that request, e.g. the dropped copy answered a spurious re-send) are skipped.
    Returns (times, faults without a reaction)."""
    tx: Dict[int, List[int]] = {}
    rx: Dict[int, List[int]] = {}
    for e in evs:
        if e.kind in ("cmd", "run"):
            tx.setdefault(e.seq, []).append(e.ts)
        elif e.kind in ("state", "ack"):
            rx.setdefault(e.seq, []).append(e.ts)
    times, unreacted = [], 0
    for f in faults:
        if f["fault"] not in kinds:
            continue
        t0, s = f["t_us"], f["seq"]
        later = [t for t in tx.get(s, []) if t > t0]
        nxt = later[0] if later else math.inf
        if any(t <= nxt for t in rx.get(s, [])):
            continue  # another copy of the answer served the node: nothing to react to
        if later:
            times.append((nxt - t0) / 1000.0)
        elif s in tx:
            unreacted += 1
    return times, unreacted


def read_faults(path: pathlib.Path):
    if not path.is_file():
        return []
    return [json.loads(ln) for ln in path.read_text().splitlines() if ln.strip()]


# ====================================================================== building the rows
def reference_mse(bindir: pathlib.Path, iterations: int) -> List[float]:
    p = subprocess.run([str(bindir / "navctl-track"), "--iterations", str(iterations), "--quiet",
                        "--csv", "/dev/stdout"], capture_output=True, text=True, timeout=120)
    rows = [r.split(",") for r in p.stdout.splitlines() if r and r[0].isdigit()]
    return [float(r[1]) for r in rows]


def experiment(transport: str):
    s = SETTINGS[transport]
    exp = track.effective({}, {"iterations": s["iterations"], "resend_ms": s["resend_ms"],
                               "timeout_ms": s["timeout_ms"]})
    return exp, track.experiment_id(exp)


def node_supports_can(bindir: pathlib.Path) -> bool:
    try:
        h = subprocess.run([str(bindir / "navctl-node"), "--help"], capture_output=True, text=True,
                           timeout=10).stdout
    except (OSError, subprocess.TimeoutExpired):
        return False
    return "--transport" in h and "--ifname" in h


def lcm_spec(row: Row, d: pathlib.Path, bindir: pathlib.Path) -> dict:
    exp, eid = experiment("lcm")
    node = track.node_argv(bindir, exp, d, eid, lcm_bus.DEFAULT_URL) + list(row.node_opts)
    procs = []
    if not row.no_plant:
        plant = track.plant_argv(bindir, exp, d, eid, lcm_bus.DEFAULT_URL) + row.plant_opts("lcm") \
            + ["--fault-log", str(d / "faults.jsonl")]
        procs.append({"name": "plant", "argv": plant, "ready_file": str(d / "plant.ready")})
    if row.injector:
        procs.append({"name": "inject", "argv": [sys.executable, str(ROOT / "tests" / "sil" /
                      "fault_inject.py"), "echo", str(d / "inject.ready"), "7", "3"],
                      "ready_file": str(d / "inject.ready")})
    procs.append({"name": "node", "argv": node})
    spec = {"dir": str(d), "procs": procs, "run_timeout_s": 120, "grace_s": 3.0}
    if row.timed:
        spec["fault"] = {"kind": row.timed, "trigger_file": str(d / "node.lcmlog"),
                         "trigger_bytes": SETTINGS["lcm"]["trigger_bytes"]}
    return spec


def can_spec(row: Row, d: pathlib.Path, bindir: pathlib.Path, ifname: str,
             server: Optional[pathlib.Path] = None) -> dict:
    exp, eid = experiment("can")
    node = track.node_argv(bindir, exp, d, eid, lcm_bus.DEFAULT_URL)
    i = node.index("--lcm-url")
    node[i:i + 2] = ["--transport", "can", "--ifname", ifname]
    node[node.index("--log") + 1] = str(d / "node.candump")
    node += list(row.node_opts)
    procs = []
    if not row.no_plant:
        plant = [sys.executable, str(ROOT / "tools" / "faults_can_plant.py"), *row.plant_opts("can"),
                 "--fault-log", str(d / "faults.jsonl"), "--ifname", ifname,
                 "--a-k", exp["a_k"], "--plant", exp["plant"], "--K", str(exp["K"]),
                 "--iterations", str(exp["iterations"]), "--experiment-id", eid,
                 "--log", str(d / "plant.candump"), "--timeout-ms", str(2 * exp["timeout_ms"] + 1000),
                 "--start-timeout-ms", "240000", "--ready-file", str(d / "plant.ready")]
        procs.append({"name": "plant", "argv": plant, "ready_file": str(d / "plant.ready"),
                      "forkserver": str(server) if server else None})
    procs.append({"name": "node", "argv": node})
    q = shlex.quote(ifname)
    spec = {"dir": str(d), "procs": procs, "run_timeout_s": 200, "grace_s": 4.0,
            "ready_timeout_s": 240,
            "setup": [f"ip link add dev {q} type vcan && ip link set {q} mtu 72 && "
                      f"ip link set {q} txqueuelen 1000 && ip link set up {q}"],
            "teardown": [f"ip link del dev {q}"]}
    if row.timed:
        spec["fault"] = {"kind": row.timed, "trigger_file": str(d / "node.candump"),
                         "trigger_bytes": SETTINGS["can"]["trigger_bytes"], "ifname": ifname}
    return spec


def clean(d: pathlib.Path) -> None:
    d.mkdir(parents=True, exist_ok=True)
    for f in d.iterdir():
        if f.is_file():
            f.unlink()


# ====================================================================== judging a row
def judge(row: Row, transport: str, d: pathlib.Path, bindir: pathlib.Path, ref: List[float],
          codec=None) -> dict:
    s = SETTINGS[transport]
    exp, _ = experiment(transport)
    K, N = exp["K"], exp["iterations"]
    out = {"fault": row.title, "key": row.key, "transport": transport, "checks": {}, "note": row.note}
    drv_path = d / "drive.json"
    if not drv_path.is_file():
        out.update(holds=False, why="the row did not run (no drive.json)")
        return out
    drv = json.loads(drv_path.read_text())
    ok = {}
    errs = list(drv.get("errors", []))
    # exit code
    got_rc = drv["rcs"].get("node")
    out["exit"] = (row.exit_code, got_rc)
    ok["exit"] = got_rc == row.exit_code
    # events
    if transport == "lcm":
        evs = lcm_events(d / "node.lcmlog", bindir)
    else:
        evs = can_events(d / "node.candump", codec)
    faults = read_faults(d / "faults.jsonl")
    ctr = counters(evs)
    # safe command
    safe = safe_commands(evs)
    node_err = (d / "node.err").read_text(errors="replace") if (d / "node.err").is_file() else ""
    if row.safe is None:
        out["safe"] = ("no", "no" if not safe else f"yes ({STATUS_NAMES.get(safe[0].f['status'])})")
        ok["safe"] = not safe
    elif row.safe == "attempted":
        # after the transport error the node tries the safe command and STOP once each (and
        # its final status): the port reports each refused write on stderr
        refused = node_err.count("Network is down")
        out["safe"] = ("attempted, bus down", f"attempted, {refused} writes refused" if refused >= 2
                       and not safe else ("on the bus" if safe else "not attempted"))
        ok["safe"] = refused >= 2 and not safe
    else:
        want = f"yes ({STATUS_NAMES[row.safe]}, u = 0)"
        g = safe[0] if safe else None
        gtxt = "no" if g is None else f"yes ({STATUS_NAMES.get(g.f['status'])}, u = {g.f['u']:g})"
        out["safe"] = (want, gtxt)
        ok["safe"] = len(safe) == 1 and g.f["status"] == row.safe and g.f["u"] == 0.0
    # time to detect
    det_txt, det_ok = "-", True
    if row.detect == "timeout":
        t0 = drv.get("t_inject_us")
        if t0 and safe:
            ms = (safe[0].ts - t0) / 1000.0
            lo, hi = s["timeout_ms"] - 200, s["timeout_ms"] + s["detect_slack_ms"]
            det_txt = f"{ms:.0f} ms (time-out {s['timeout_ms']})"
            det_ok = lo <= ms <= hi
        else:
            det_txt, det_ok = "no reaction", False
    elif row.detect == "resend":
        times, unreacted = reaction_times(evs, faults)
        if times:
            det_txt = (f"re-send after {statistics.median(times):.0f} ms median, "
                       f"{max(times):.0f} max (n {len(times)}; re-send {s['resend_ms']})")
            # typically one re-send period; always well before the time-out (a loaded machine
            # delays some re-sends, which the protocol tolerates)
            det_ok = (statistics.median(times) <= s["resend_ms"] + s["react_slack_ms"]
                      and max(times) < s["timeout_ms"] / 2 and unreacted == 0)
            if unreacted:
                det_txt += f"; {unreacted} without reaction"
        else:
            det_txt, det_ok = "no fault injected", False
    elif row.detect == "nan":
        nan_states = [e for e in first_copies(evs, ("state",)) if isinstance(e.f["y"], float)
                      and math.isnan(e.f["y"])]
        if nan_states and safe:
            det_txt = f"{(safe[0].ts - nan_states[0].ts) / 1000.0:.2f} ms (NaN in, safe out)"
            det_ok = 0 <= safe[0].ts - nan_states[0].ts <= 1000 * s["react_slack_ms"]
        else:
            det_txt, det_ok = "no reaction", False
    elif row.detect == "exit":
        t0, t1 = drv.get("t_inject_us"), drv.get("t_node_end_us")
        if t0 and t1:
            det_txt = f"{(t1 - t0) / 1000.0:.0f} ms (interface down to exit)"
            det_ok = t1 - t0 <= 1000 * (s["resend_ms"] + s["detect_slack_ms"])
        else:
            det_txt, det_ok = "not injected", False
    elif row.exit_code == 2:
        det_txt = "before the loop"
    else:
        det_txt = "- (ignored at once)"
    out["detect"] = det_txt
    ok["detect"] = det_ok
    # log complete
    if row.log_tail is None:
        log = d / ("node.lcmlog" if transport == "lcm" else "node.candump")
        empty = not log.exists() or log.stat().st_size == 0
        out["log"] = ("no log (nothing ran)", "no log" if empty else f"{log.stat().st_size} bytes")
        ok["log"] = empty
    else:
        why = None
        if transport == "lcm":
            try:
                assert_log_complete(d, bindir, K, unanswered_tail=row.log_tail)
            except AssertionError as exc:
                why = str(exc)
        else:
            plog = d / "plant.candump"
            pk = None
            if plog.is_file():
                pk = [(int(round(ts * 1e6)), (fid, data)) for ts, _i, fid, data, _fd in
                      cb.read_candump(plog)]
            node_raw = {(fid, data) for _ts, _i, fid, data, _fd in
                        cb.read_candump(d / "node.candump")} if (d / "node.candump").is_file() else set()
            why = log_complete(evs, pk, K, row.log_tail, node_raw)
        out["log"] = ("complete", "complete" if why is None else f"no: {why}")
        ok["log"] = why is None
    # results
    if row.results is None:
        out["results"] = ("n/a", "n/a")
    else:
        if transport == "lcm":
            a = track.analyse(d, bindir, K)
            mse, agrees = a["mse"], a["node_mse_agrees"] is not False
        else:
            mse, agrees = results(evs, K)
        n = len(mse)
        same_prefix = mse == ref[:n]
        if row.results == "same":
            want, good = f"same ({N}/{N} bit for bit)", n == N and same_prefix and agrees
        elif row.results == "prefix":
            want = "same up to the fault"
            good = 1 <= n < N and same_prefix and agrees
        else:
            want, good = "differ (undetected)", n == N and not same_prefix
        if n == N and same_prefix:
            got = f"same ({n}/{N} bit for bit)"
        elif same_prefix:
            got = f"same up to the fault ({n}/{N})"
        else:
            diff = sum(1 for a_, b_ in zip(mse, ref) if a_ != b_)
            got = f"differ ({diff} of {n} iterations)"
        if not agrees:
            got += "; node MSE differs from the log"
        out["results"] = (want, got)
        ok["results"] = good
    # counters
    if row.counter is not None:
        if ctr:
            cok, ctxt = row.counter(ctr, faults, transport)
        else:
            cok, ctxt = False, "no node status in the log"
        out["counted"] = ctxt
        ok["counted"] = cok
    else:
        out["counted"] = "-"
    if errs:
        ok["driver"] = False
    out["checks"] = ok
    out["errors"] = errs
    out["holds"] = all(ok.values())
    failed = [k for k, v in ok.items() if not v]
    out["why"] = ("failed: " + ", ".join(failed) + (f" ({'; '.join(errs)})" if errs else "")) if failed else ""
    return out


# ====================================================================== the table
def _cell(r, name):
    want, got = r.get(name, ("?", "?"))
    return got if r.get("checks", {}).get(name, True) else f"{got} (expected {want})"


def markdown(rows: List[dict], wall: float, header: str) -> str:
    lines = [header, "",
             "| fault | bus | exit (expected / got) | safe command (expected / got) | time to detect | "
             "log complete | results | counted | holds |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        if r.get("not_run"):
            lines.append(f"| {r['fault']} | {r['transport'].upper()} | not run: {r['not_run']} "
                         "| | | | | | no |")
            continue
        e = r.get("exit", ("?", "?"))
        sf = r.get("safe", ("?", "?"))
        lines.append(
            f"| {r['fault']} | {r['transport'].upper()} | {e[0]} / {e[1]} | {sf[0]} / {sf[1]} | "
            f"{r.get('detect', '-')} | {_cell(r, 'log')} | {_cell(r, 'results')} | "
            f"{r.get('counted', '-')} | "
            f"{'yes' if r['holds'] else 'NO: ' + r.get('why', '')} |")
    notes = [f"- {r['transport'].upper()} {r['key']}: {r['note']}" for r in rows if r.get("note")]
    if notes:
        lines += ["", "Notes:"] + sorted(set(notes))
    lines += ["", f"Wall time {wall:.0f} s."]
    return "\n".join(lines) + "\n"


# ====================================================================== main
def run_lcm(rows, out: pathlib.Path, bindir: pathlib.Path, ref, log) -> List[dict]:
    res = []
    try:
        netns.unshare_prefix()
    except netns.NetnsUnavailable as exc:
        return [{"fault": r.title, "key": r.key, "transport": "lcm", "holds": False,
                 "not_run": f"no private network namespace ({exc})"} for r in rows]
    env = dict(os.environ, NAVCTL_BIN=str(bindir))
    for row in rows:
        d = out / "lcm" / row.key
        clean(d)
        spec = lcm_spec(row, d, bindir)
        (d / "spec.json").write_text(json.dumps(spec, indent=1))
        t = time.monotonic()
        subprocess.run(netns.wrap([sys.executable, str(pathlib.Path(__file__).resolve()), "drive",
                                   str(d / "spec.json")]), env=netns.child_env(env),
                       capture_output=True, text=True, timeout=300)
        r = judge(row, "lcm", d, bindir, ref)
        res.append(r)
        print(f"  LCM {row.key:14s} {'holds' if r['holds'] else r.get('why')} "
              f"({time.monotonic() - t:.1f} s)", file=log, flush=True)
    return res


def run_can(rows, out: pathlib.Path, bindir: pathlib.Path, build: pathlib.Path, ref, log):

    def not_run(why):
        return [{"fault": r.title, "key": r.key, "transport": "can", "holds": False,
                 "not_run": why} for r in rows]
    if not node_supports_can(bindir):
        return not_run("navctl-node has no --transport can in this build")
    vm = CanVm(build)
    miss = vm.missing()
    if miss:
        return not_run("CAN VM not ready (" + "; ".join(miss) + f"): {vm.how_to_prepare()}")
    work = out / "can"
    work.mkdir(parents=True, exist_ok=True)
    me = shlex.quote(str(pathlib.Path(__file__).resolve()))
    server = work / "server"
    if server.is_dir():
        for f in server.iterdir():
            f.unlink()
    server.mkdir(parents=True, exist_ok=True)
    py = shlex.quote(sys.executable)
    sq = shlex.quote(str(server))
    # the fork server starts first (in the background) and is told to stop at the end
    cmds = [("plant_server", f"{{ {py} {me} plant-server {sq} > {sq}/server.log 2>&1 & }}; "
                             f"i=0; while [ ! -e {sq}/ready ] && [ $i -lt 1200 ]; do sleep 0.1; "
                             f"i=$((i+1)); done; test -e {sq}/ready")]
    specs = []
    for i, row in enumerate(rows):
        d = work / row.key
        clean(d)
        spec = can_spec(row, d, bindir, f"vcanf{i}", server)
        (d / "spec.json").write_text(json.dumps(spec, indent=1))
        specs.append(shlex.quote(str(d / "spec.json")))
    cmds.append(("rows", f"{py} {me} drive {' '.join(specs)}"))
    cmds.append(("plant_server_stop", f"touch {sq}/stop"))
    try:
        boot, results = vm.run_many(cmds, work, timeout=540)
    except VmError as exc:
        return not_run(f"VM: {exc}")
    (work / "boot.out").write_text(boot.output)
    print(f"  CAN: one VM boot, {len(cmds)} rows, {boot.seconds:.0f} s (exit {boot.code}"
          f"{', timed out' if boot.timed_out else ''})", file=log, flush=True)
    codec = cb.Codec()
    res = []
    if results and results[0].code != 0:
        print(f"  CAN: the plant fork server did not start: {results[0].output[-500:]}", file=log)
    for row in rows:
        r = judge(row, "can", work / row.key, bindir, ref, codec)
        res.append(r)
        print(f"  CAN {row.key:14s} {'holds' if r['holds'] else r.get('why')}", file=log, flush=True)
    return res


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["plant-server"] and len(argv) == 2:
        return plant_server(argv[1])
    if argv[:1] == ["drive"]:
        if len(argv) < 2:
            sys.stderr.write("usage: tools/faults.py drive SPEC.json...\n")
            return 2
        rc = 0
        for spec in argv[1:]:  # one process for all (a Python start costs seconds in the VM)
            t = time.monotonic()
            try:
                drive(spec)
                print(f"drive {spec}: done in {time.monotonic() - t:.1f} s", flush=True)
            except Exception as exc:  # noqa: BLE001 - the next rows still run
                print(f"drive {spec}: {exc!r}", flush=True)
                rc = 1
        return rc
    ap = argparse.ArgumentParser(prog="tools/faults.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default=os.environ.get("NAVCTL_BIN", str(ROOT / "build" / "host" / "bin")))
    ap.add_argument("--build", default=None, help="build folder (the CAN VM's kernel; default: BIN/../..)")
    ap.add_argument("--out", default=None, help="default BUILD/faults")
    ap.add_argument("--transport", default="lcm,can")
    ap.add_argument("--only", default=None, help="row keys, comma-separated")
    ap.add_argument("--list", action="store_true", help="list the rows")
    ap.add_argument("--judge-only", action="store_true",
                    help="run nothing: judge the run folders of OUT again and rewrite the matrix")
    a = ap.parse_args(argv)
    if a.list:
        for r in ROWS:
            print(f"{r.key:14s} {','.join(r.transports):8s} {r.title}")
        return 0
    bindir = pathlib.Path(a.bin).resolve()
    build = pathlib.Path(a.build).resolve() if a.build else bindir.parent.parent
    out = pathlib.Path(a.out).resolve() if a.out else build / "faults"
    transports = [t for t in a.transport.split(",") if t]
    only = set(a.only.split(",")) if a.only else None
    if any(t not in SETTINGS for t in transports) or (only and only - {r.key for r in ROWS}):
        sys.stderr.write("tools/faults.py: unknown transport or row (see --list)\n")
        return 2
    if not (bindir / "navctl-node").is_file() or not (bindir / "navctl-track").is_file():
        sys.stderr.write(f"tools/faults.py: navctl-node / navctl-track not built in {bindir} (run make)\n")
        return 2
    os.environ["NAVCTL_BIN"] = str(bindir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    allres = []
    for t in transports:
        rows = [r for r in ROWS if t in r.transports and (only is None or r.key in only)]
        if not rows:
            continue
        ref = reference_mse(bindir, SETTINGS[t]["iterations"])
        print(f"fault matrix over {t.upper()} ({len(rows)} rows)", file=sys.stderr, flush=True)
        if a.judge_only:
            codec = None
            if t == "can":
                codec = cb.Codec()
            allres += [judge(r, t, out / t / r.key, bindir, ref, codec) for r in rows]
        elif t == "lcm":
            allres += run_lcm(rows, out, bindir, ref, sys.stderr)
        else:
            allres += run_can(rows, out, bindir, build, ref, sys.stderr)
    wall = time.monotonic() - t0
    if a.judge_only and (out / "matrix.json").is_file():  # the wall time of the runs themselves
        wall = json.loads((out / "matrix.json").read_text()).get("wall_time_s", wall)
    hdr = ("Fault matrix (`make faults`, tools/faults.py): navctl-node with the tracking plant, "
           f"K = 500; LCM: {SETTINGS['lcm']['iterations']} iterations, re-send "
           f"{SETTINGS['lcm']['resend_ms']} ms, time-out {SETTINGS['lcm']['timeout_ms']} ms, in a "
           f"private network namespace; CAN FD: {SETTINGS['can']['iterations']} iterations, re-send "
           f"{SETTINGS['can']['resend_ms']} ms, time-out {SETTINGS['can']['timeout_ms']} ms, on vcan "
           "in one VM boot (software emulation). Results: per-iteration MSE against navctl-track, "
           "bit for bit.")
    md = markdown(allres, wall, hdr)
    (out / "matrix.md").write_text(md)
    (out / "matrix.json").write_text(json.dumps({"wall_time_s": wall, "rows": allres}, indent=1,
                                                default=str) + "\n")
    print(md)
    failed = [r for r in allres if not r["holds"]]
    # CAN rows that could not run at all fail the command too (make faults must show them)
    print(f"{len(allres) - len(failed)}/{len(allres)} rows hold; matrix in {out / 'matrix.md'}",
          file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
