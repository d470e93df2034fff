"""Drives the C twins of the world plants (navctl-robot-plant, navctl-mecanum-plant) with the
requests tests/sil/plant_drive.py scripts for their Python twins (duplicates, stale and
malformed requests, unexpected ones, both phases of the mecanum plant), over LCM inside a
private network namespace: the requests and the Python plant's replies are recorded in-process,
then the same requests go to the C process one by one (each waits for as many replies as the
Python plant gave), and the reply bytes and the exit counters are compared.

    python -m sil.transport.netns -- python tests/sil/world_drive.py CASE BIN_DIR
prints one JSON line (tests/sil/test_world_plants.py).
"""
import hashlib
import json
import math
import pathlib
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2]))

import plant_drive as pd  # noqa: E402
from sil import ROOT  # noqa: E402
from sil.transport import lcm_bus as lb  # noqa: E402

REPLY_CHANNELS = (lb.CH_RUN_PLANT, "NAVCTL_PLAN_STATE", "NAVCTL_NAV_STATE")
def rob_odd(name="3D-2"):
    """The robot plant's unexpected requests: commands before START, BEGIN_ITERATION 0, a wrong
    dim, j < 0, a non-finite next, an unknown run kind, a hash mismatch after all."""
    scn = pd.scn_robot(name)
    bus = pd.FakeLcm()
    rb = pd.robot.Robot(scn, scn.planner["Po"])
    p = pd.robot.RobotProcess(bus, pd.msgs, rb, "e", 1000)
    h = lb.fnv1a64(pd.robot.plan_config_text(scn.dim, rb.start, rb.goal, "e"))
    node = pd.LcmNode(bus)

    def cmd(j, x, dim=None, status=0):
        c = pd.msgs.planner_command_t()
        c.j, c.dim, c.next, c.status = j, scn.dim if dim is None else dim, x, status
        node.cmd(pd.robot.CH_PLAN_CMD, c)
    pts = pd.path(scn, 12)
    cmd(0, pts[0])  # before START
    node.run(pd.R.START, h)
    node.run(pd.R.BEGIN_ITERATION, it=0)
    node.run(pd.R.BEGIN_ITERATION, it=1)
    for j, x in enumerate(pts):
        cmd(j, x)
        cmd(j, x, dim=5 - scn.dim)
        cmd(-1, x)
        cmd(j, [math.nan, x[1], x[2]])
        cmd(j, x, status=2 + j % 5)
    node.run(9)
    node.run(pd.R.END_ITERATION, it=1)
    node.run(pd.R.START, h ^ 1)
    node.run(pd.R.STOP)
    return bus.out, p.counts


# case: (plant_drive function, C program, its options)
CASES = {
    "rob_odd": (rob_odd, "navctl-robot-plant", ["3D-2", "--experiment-id", "e"]),
    "rob_lcm": (lambda: pd.rob_lcm("L"), "navctl-robot-plant", ["L", "--experiment-id", "e"]),
    "rob_lcm3": (lambda: pd.rob_lcm("3D-1"), "navctl-robot-plant", ["3D-1", "--experiment-id", "e"]),
    "mec_lcm": (pd.mec_lcm, "navctl-mecanum-plant",
                ["U", "--K", "30", "--laps", "3", "--experiment-id", "m"]),
}


class Recorder(pd.FakeLcm):
    """plant_drive's fake bus, recording every request and how many replies it drew; after the
    answered STOP nothing more reaches the plant (a plant process exits there)."""

    def __init__(self):
        super().__init__()
        self.requests = []
        self.stopped = False

    def subscribe(self, ch, f):
        def h(channel, data):
            if self.stopped:
                return
            before = len(self.out)
            f(channel, data)
            n = len(self.out) - before
            self.requests.append((channel, bytes(data), n))
            if channel == lb.CH_RUN_NODE and n and _kind(data) == pd.R.STOP:
                self.stopped = True
        self.h[ch] = h


def _kind(data):
    try:
        return pd.R.decode(data).kind
    except Exception:  # noqa: BLE001 - a malformed request
        return None


def python_run(case):
    rec = Recorder()
    orig = pd.FakeLcm
    pd.FakeLcm = lambda: rec  # the case builds its bus with FakeLcm()
    try:
        out, counts = CASES[case][0]()
    finally:
        pd.FakeLcm = orig
    return rec.requests, out, counts


def c_run(case, bin_dir, requests):
    _, prog, opts = CASES[case]
    scen = ROOT / "sil" / "scenarios" / f"{opts[0]}.json"
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="world-drive-"))
    ready = tmp / "ready"
    plant = subprocess.Popen([str(pathlib.Path(bin_dir) / prog), str(scen), *opts[1:],
                              "--ready-file", str(ready), "--timeout-ms", "20000"],
                             stderr=subprocess.PIPE, text=True)
    for _ in range(400):
        if ready.exists() or plant.poll() is not None:
            break
        time.sleep(0.025)
    time.sleep(0.1)
    bus = lb.Bus(lb.DEFAULT_URL)
    got = []
    for ch in REPLY_CHANNELS:
        bus.subscribe(ch, lambda c, d: got.append((c, bytes(d))))
    out = []
    late = 0
    for ch, data, n in requests:
        bus.publish(ch, data)
        want = len(got) + n
        deadline = time.monotonic() + (10.0 if n else 0.03)
        while time.monotonic() < deadline and len(got) < want:
            bus.handle_timeout(5)
        if n == 0:  # none expected: anything in the window is a difference
            while bus.handle_timeout(5) > 0:
                pass
        late += max(0, len(got) - want)
        out.extend(got)
        got.clear()
    try:
        _, err = plant.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        plant.kill()
        _, err = plant.communicate()
    bus.close()
    return out, plant.returncode, err.strip().splitlines()[-1] if err.strip() else ""


def sha(out):
    return hashlib.sha256(repr(out).encode()).hexdigest()[:16]


def main(argv):
    case, bin_dir = argv
    requests, py_out, py_counts = python_run(case)
    c_out, rc, line = c_run(case, bin_dir, requests)
    first = next((i for i, (a, b) in enumerate(zip(py_out, c_out)) if a != b), None)
    print(json.dumps({"case": case, "requests": len(requests), "py_replies": len(py_out),
                      "c_replies": len(c_out), "py_sha": sha(py_out), "c_sha": sha(c_out),
                      "first_difference": first, "py_counts": py_counts, "c_exit": rc,
                      "c_line": line}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
