"""Helpers of the SIL fault tests: run a hand-made process set in a private namespace, read the
node's log, and check that it holds every message up to a fault."""
import json
import os
import pathlib
import subprocess
import sys
import time

from sil.logs.readers import decoded  # noqa: F401 - the tests' name for it
from sil.transport import lcm_bus, netns
from tools.fault_matrix.judge import assert_log_complete  # noqa: F401 - the tests' name for it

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


def wait_for(pred, limit_s=30.0, step_s=0.01):
    t = time.monotonic() + limit_s
    while time.monotonic() < t:
        if pred():
            return True
        time.sleep(step_s)
    return False
