"""Helpers of the SIL fault tests: run a hand-made process set in a private namespace, read the
node's log, and check that it holds every message up to a fault."""
import json
import os
import pathlib
import subprocess
import sys
import time

from sil.transport import lcm_bus, netns

HERE = pathlib.Path(__file__).resolve().parent


def env_for(bindir):
    e = dict(os.environ)
    e["NAVCTL_BIN"] = str(bindir)
    return e


def track_mse(bindir, *args):
    """The per-iteration MSE column of navctl-track (the in-process reference)."""
    p = subprocess.run([str(bindir / "navctl-track"), *args, "--quiet", "--csv", "/dev/stdout"],
                       capture_output=True, text=True, timeout=60)
    rows = [r.split(",") for r in p.stdout.splitlines() if r and r[0].isdigit()]
    return [float(r[1]) for r in rows]


def proc(run_dir, name, argv, ready=False):
    p = {"name": name, "argv": [str(a) for a in argv], "stdout": str(run_dir / f"{name}.out"),
         "stderr": str(run_dir / f"{name}.err")}
    if ready:
        p["ready_file"] = str(run_dir / f"{name}.ready")
    return p


def launch(bindir, run_dir, procs, timeout=120, grace_s=3.0):
    """Runs procs (plant first, node last, primary "node") inside a fresh namespace; returns
    exit.json ({name: exit code})."""
    spec = {"dir": str(run_dir), "primary": "node", "grace_s": grace_s, "procs": procs}
    (run_dir / "spec.json").write_text(json.dumps(spec))
    p = subprocess.run(netns.wrap([sys.executable, "-m", "sil.transport.lcm_bus", "launch",
                                   str(run_dir / "spec.json")]), env=netns.child_env(env_for(bindir)),
                       capture_output=True, text=True, timeout=timeout)
    assert (run_dir / "exit.json").is_file(), (p.stdout, p.stderr)
    return json.loads((run_dir / "exit.json").read_text())


def plant_argv(bindir, exp, run_dir, exp_id, extra=()):
    """The Python plant's argv with a ready file named plant.ready (as run_experiment)."""
    from sil import track
    return track.plant_argv(bindir, exp, run_dir, exp_id, lcm_bus.DEFAULT_URL) + list(extra)


def decoded(log, bindir, with_ts=False):
    """(channel, message, payload) of every well-formed event of a node or plant log, in order
    (with_ts: and the event's timestamp, microseconds of the wall clock)."""
    m = lcm_bus.types(bindir)
    dec = {lcm_bus.CH_RUN_NODE: m.run_control_t, lcm_bus.CH_RUN_PLANT: m.run_control_t,
           lcm_bus.CH_TRACK_CMD: m.tracker_command_t, lcm_bus.CH_TRACK_STATE: m.tracker_state_t,
           lcm_bus.CH_NODE_STATUS: m.node_status_t}
    out = []
    events = lcm_bus.read_log(log)
    while True:
        try:
            ch, data, ts = next(events)
        except StopIteration:
            break
        except Exception:  # noqa: BLE001 - a log cut short by SIGKILL: keep what was written
            break
        t = dec.get(ch)
        if t is None or len(data) != len(t().encode()):
            continue
        try:
            msg = t.decode(data)
        except Exception:  # noqa: BLE001 - malformed (counted by the node)
            continue
        out.append((ch, msg, bytes(data), ts) if with_ts else (ch, msg, bytes(data)))
    return out


def safe_commands(run_dir, bindir):
    """Tracker commands with a non-zero status in the node's log (first copy of each seq)."""
    seen, out = set(), []
    for ch, msg, _ in decoded(run_dir / "node.lcmlog", bindir):
        if ch == lcm_bus.CH_TRACK_CMD and msg.status != 0 and msg.seq not in seen:
            seen.add(msg.seq)
            out.append(msg)
    return out


def last_stop(run_dir, bindir):
    m = lcm_bus.types(bindir)
    stops = [msg for ch, msg, _ in decoded(run_dir / "node.lcmlog", bindir)
             if ch == lcm_bus.CH_RUN_NODE and msg.kind == m.run_control_t.STOP]
    return stops[-1] if stops else None


def final_counters(run_dir, bindir):
    st = [msg for ch, msg, _ in decoded(run_dir / "node.lcmlog", bindir) if ch == lcm_bus.CH_NODE_STATUS]
    return st[-1] if st else None


def assert_log_complete(run_dir, bindir, K, unanswered_tail=0):
    """The node's log holds every message up to the fault: its requests carry consecutive
    sequence numbers; every request except the last `unanswered_tail` has its answer (same seq)
    logged after it; each iteration's commands run k = 1, 2, ... without a gap; and every
    message in the plant's log (as far as the plant wrote it) is in the node's log, byte for
    byte. Returns (requests, answered seqs)."""
    events = decoded(run_dir / "node.lcmlog", bindir)
    reqs, answered, pos = [], set(), {}
    for i, (ch, msg, _) in enumerate(events):
        seq = msg.seq & 0xFFFFFFFF
        if ch in (lcm_bus.CH_RUN_NODE, lcm_bus.CH_TRACK_CMD):
            if seq not in pos:
                pos[seq] = i
                reqs.append((ch, msg))
        elif ch in (lcm_bus.CH_RUN_PLANT, lcm_bus.CH_TRACK_STATE):
            if seq in pos and pos[seq] < i:
                answered.add(seq)
    assert reqs, "no request in the node's log"
    seqs = [m.seq & 0xFFFFFFFF for _, m in reqs]
    for a, b in zip(seqs, seqs[1:]):
        assert b == (a + 1) & 0xFFFFFFFF, f"request seqs not consecutive: {a} then {b}"
    need = seqs[:len(seqs) - unanswered_tail] if unanswered_tail else seqs
    missing = [s for s in need if s not in answered]
    assert not missing, f"requests without their answer in the node's log: {missing[:10]}"
    ks = {}
    for ch, msg in reqs:
        if ch == lcm_bus.CH_TRACK_CMD and msg.status == 0:
            ks.setdefault(msg.iteration, []).append(msg.k)
    for n, kk in ks.items():
        assert kk == list(range(1, len(kk) + 1)), f"iteration {n}: commands k not 1..{len(kk)}"
        assert len(kk) <= K
    plant_log = run_dir / "plant.lcmlog"
    if plant_log.is_file() and plant_log.stat().st_size > 0:
        node_payloads = {(ch, d) for ch, _, d in events}
        node_end = max(ts for _, _, _, ts in decoded(run_dir / "node.lcmlog", bindir, True))
        # what the plant logged while the node ran (not answers to re-sends it found queued
        # after a SIGCONT, when the node had already gone)
        plant_events = [(ch, d) for ch, _, d, ts in decoded(plant_log, bindir, True) if ts <= node_end]
        lost = [e for e in plant_events if e not in node_payloads]
        assert not lost, f"{len(lost)} messages of the plant's log are not in the node's log"
    return reqs, answered


def wait_for(pred, limit_s=30.0, step_s=0.01):
    t = time.monotonic() + limit_s
    while time.monotonic() < t:
        if pred():
            return True
        time.sleep(step_s)
    return False
