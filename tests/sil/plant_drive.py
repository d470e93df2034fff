"""Drives every plant (tracking, robot, mecanum; LCM and CAN; with the fault wrapper) in-process
with scripted requests (duplicates, stale and malformed requests, CRC errors, unknown ids, a
configuration mismatch) over fake buses: tests/sil/test_plant_server.py pins the reply bytes
and counters (recorded before the plants became one server, issue 16).

    python tests/sil/plant_drive.py      # one line per case: replies, bytes, sha, counters
"""
from sil.transport.faults import AnswerFaults
from tools import faults_can_plant as fcp
import hashlib
import json
import math

from sil import ROOT
from sil.transport import lcm_bus as lb, can_bus as cb
from sil import scenario as scenario_mod
from sil.plants import tracking, tracking_can, robot, robot_can, mecanum

msgs = lb.types()
R = msgs.run_control_t

class FakeLcm:
    def __init__(s): s.h = {}; s.out = []
    def subscribe(s, ch, f): s.h[ch] = f
    def publish(s, ch, d): s.out.append((ch, bytes(d)))
class FakeCan:
    def __init__(s): s.out = []
    def send(s, i, d): s.out.append((i, bytes(d)))

def run_msg(seq, kind, h=0, it=0):
    r = R(); r.seq = lb.to_i32(seq); r.kind = kind; r.config_hash = lb.to_i64(h); r.iteration = it
    return r.encode()

class LcmNode:
    def __init__(s, bus): s.bus = bus; s.seq = 0; s.n = 0
    def send(s, ch, data, dup=False):
        s.bus.h[ch](ch, data)
        if dup: s.bus.h[ch](ch, data)
    def run(s, kind, h=0, it=0):
        s.seq += 1; s.send(lb.CH_RUN_NODE, run_msg(s.seq, kind, h, it), dup=s.seq % 5 == 0)
    def cmd(s, ch, msg):
        s.seq += 1; msg.seq = lb.to_i32(s.seq); d = msg.encode(); s.n += 1
        s.send(ch, d, dup=s.n % 7 == 0)
        if s.n % 11 == 0:  # stale
            m2 = type(msg).decode(d); m2.seq = lb.to_i32(s.seq - 3); s.bus.h[ch](ch, m2.encode())
        if s.n % 13 == 0:
            s.bus.h[ch](ch, d[:-1])

def trk_lcm(h_ok=True, faults=None, nan_at=None):
    bus = FakeLcm()
    p = tracking.PlantProcess(bus, msgs, tracking.TrackingPlant("paper", "paper"), 60, 3, "x", 1000)
    if faults is not None:
        p.faults = faults
    if nan_at is not None:
        faults.nan_at, faults.nan_mode = nan_at, "plant"
    h = lb.fnv1a64(lb.track_config_text(60, 3, "x"))
    node = LcmNode(bus)
    node.run(R.BEGIN_ITERATION, it=1)  # before START: unexpected
    node.run(R.START, h if h_ok else h ^ 1)
    for n in range(1, 4):
        node.run(R.BEGIN_ITERATION, it=n)
        for k in range(1, 61):
            c = msgs.tracker_command_t(); c.iteration = n; c.k = k; c.u = 0.3 * math.sin(k * 0.1 + n)
            node.cmd(lb.CH_TRACK_CMD, c)
        c = msgs.tracker_command_t(); c.iteration = n; c.k = 99; node.cmd(lb.CH_TRACK_CMD, c)
        node.run(R.END_ITERATION, it=n)
    node.run(9)
    node.run(R.STOP)
    return bus.out, p.counts

class CanNode:
    def __init__(s, p, codec): s.p = p; s.c = codec; s.seq = 0; s.n = 0
    def frame(s, name, f, dup=False):
        i, d = s.c.encode(name, f); s.p.on_frame(i, d)
        if dup: s.p.on_frame(i, d)
        return i, d
    def run(s, kind, h=0, it=0):
        s.seq += 1
        s.frame("RunNode", dict(seq=s.seq, iteration=it, K=0, kind=kind, code=0, t_us=0, config_hash=h, mse=0.0, max_abs_e=0.0), dup=s.seq % 5 == 0)
    def cmd(s, name, f):
        s.seq += 1; s.n += 1; f["seq"] = s.seq
        i, d = s.frame(name, f, dup=s.n % 7 == 0)
        if s.n % 11 == 0:
            s.frame(name, dict(f, seq=s.seq - 3))
        if s.n % 13 == 0:
            s.p.on_frame(i, d[:-1] + bytes([d[-1] ^ 1]))
        if s.n % 17 == 0:
            s.p.on_frame(0x7ff, d)
        if s.n % 19 == 0:
            s.frame("NodeStatus", dict(seq=0, iteration=0, k=0, phase=0, exit_code=0, rx=0, tx=0, resends=0, duplicates=0, stale=0, unexpected=0, malformed=0, timeouts=0, t_us=0))

def trk_can(h_ok=True, cls=None):
    bus = FakeCan(); codec = cb.Codec()
    p = (cls or tracking_can.CanPlant)(bus, codec, tracking.TrackingPlant("hou", "script"), 60, 3, "x", 1000)
    h = lb.fnv1a64(lb.track_config_text(60, 3, "x"))
    node = CanNode(p, codec)
    node.run(cb.BEGIN_ITERATION, it=1)
    node.run(cb.START, h if h_ok else h ^ 1)
    for n in range(1, 4):
        node.run(cb.BEGIN_ITERATION, it=n)
        for k in range(1, 61):
            node.cmd("TrackCmd", dict(iteration=n, k=k, status=0, t_us=0, u=0.3 * math.sin(k * 0.1 + n)))
        node.run(cb.END_ITERATION, it=n)
    node.run(cb.STOP)
    return bus.out, p.counts

def scn_robot(name):
    return scenario_mod.load(str(ROOT / "sil" / "scenarios" / f"{name}.json"), None, {})

def path(scn, steps):
    s, g = robot.Robot._pad(scn.start), robot.Robot._pad(scn.goal)
    return [[s[i] + (g[i] - s[i]) * j / steps for i in range(3)] for j in range(1, steps + 1)]

def rob_lcm(name="L"):
    scn = scn_robot(name); bus = FakeLcm()
    rb = robot.Robot(scn, scn.planner["Po"])
    p = robot.RobotProcess(bus, msgs, rb, "e", 1000)
    h = lb.fnv1a64(robot.plan_config_text(scn.dim, rb.start, rb.goal, "e"))
    node = LcmNode(bus)
    node.run(R.START, h); node.run(R.BEGIN_ITERATION, it=1)
    for j, x in enumerate(path(scn, 40)):
        c = msgs.planner_command_t(); c.j = j; c.dim = scn.dim; c.next = x; c.status = 0 if j < 39 else 1
        node.cmd(robot.CH_PLAN_CMD, c)
    node.run(R.END_ITERATION, it=1); node.run(R.STOP)
    return bus.out, p.counts

def rob_can(name="L"):
    scn = scn_robot(name); bus = FakeCan(); codec = cb.Codec()
    rb = robot.Robot(scn, scn.planner["Po"])
    p = robot_can.RobotCanPlant(bus, codec, rb, "e", 1000)
    h = lb.fnv1a64(robot.plan_config_text(scn.dim, rb.start, rb.goal, "e"))
    node = CanNode(p, codec)
    node.run(cb.START, h); node.run(cb.BEGIN_ITERATION, it=1)
    for j, x in enumerate(path(scn, 40)):
        node.cmd("PlanCmd", dict(j=j, dim=scn.dim, status=0 if j < 39 else 1, vt_active=0, vt_created=0, t_us=0, next_x=x[0], next_y=x[1], next_z=x[2]))
    node.run(cb.END_ITERATION, it=1); node.run(cb.STOP)
    return bus.out, p.counts

def mec_lcm():
    scn = scn_robot("U"); bus = FakeLcm()
    params = mecanum.plant_params({})
    p = mecanum.NavPlantProcess(bus, msgs, scn, params, scn.planner["Po"], 30, 3, "m")
    h = lb.fnv1a64(mecanum.nav_config_text(scn.start, scn.goal, 30, 3, "m"))
    node = LcmNode(bus)
    node.run(R.END_ITERATION, it=0)
    node.run(R.START, h); node.run(R.BEGIN_ITERATION, it=1)
    pts = path(scn, 20)
    for j, x in enumerate(pts):
        c = msgs.planner_command_t(); c.j = j; c.dim = 2; c.next = x; c.status = 0 if j < 19 else 1
        node.cmd(robot.CH_PLAN_CMD, c)
    for lap in range(1, 4):
        node.run(R.BEGIN_ITERATION, it=lap)
        for k in range(1, 31):
            c = msgs.nav_command_t(); c.lap = lap; c.k = k; c.setpoint = pts[k % 20][:2]; c.status = 0 if k % 9 else 1
            node.cmd(mecanum.CH_NAV_CMD, c)
        node.run(R.END_ITERATION, it=lap)
    node.run(R.STOP)
    return bus.out, p.counts

CASES = [("trk_lcm", trk_lcm), ("trk_lcm_mismatch", lambda: trk_lcm(False)), ("trk_can", trk_can),
         ("trk_can_mismatch", lambda: trk_can(False)), ("rob_lcm", rob_lcm),
         ("rob_lcm3", lambda: rob_lcm("3D-1")), ("rob_can", rob_can),
         ("rob_can3", lambda: rob_can("3D-1")), ("mec_lcm", mec_lcm),
         ("trk_lcm_faults", lambda: trk_lcm(True, AnswerFaults(0.2, 3, 5, [(-1, 0xff), (9, 1)], 7), (2, 10))),
         ("trk_can_faults", lambda: trk_can(True, fcp.make_plant_class(
             AnswerFaults(0.1, 4, 6, [(-1, 0xff)], 0, None, 5, (2, 7)))))]


def run(name: str) -> str:
    """One case's line: replies, bytes, sha of the replies, counters."""
    out, counts = dict(CASES)[name]()
    h = hashlib.sha256(repr(out).encode()).hexdigest()[:16]
    return f"{name} {len(out)} replies {sum(len(d) for _, d in out)} bytes {h} {json.dumps(counts)}"


if __name__ == "__main__":
    for name, _ in CASES:
        print(run(name))
