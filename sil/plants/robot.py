"""The robot plant of the planner SIL: a robot in a scenario's world that moves to the commanded
position and senses the obstacle sources around it, as an LCM process answering
`navctl-node --mode plan` (`python -m sil.plants.robot --help`).

World model (SPEC section 2): the sources seen at X are the obstacle points with |X - P| <= R in
file order, then each cylinder's source point (the nearest surface point outside, an
outward-pushing point inside; geom_cylinder_source's formulas) with |X - S| <= R in file order;
R is the sensing radius (default: the planner's Po). Each state carries the true clearance of
the position (sil.scenario.world_clearance), the goal's clearance and a collision flag
(clearance < 0). Arithmetic: `math` and plain float operations in the C order, so that the
node sees the bits navctl-plan computes in-process; numpy is not needed.

Protocol (the same rules as the tracking plant, sil/plants/tracking.py): each request is
answered once with the request's seq; a request whose seq was just answered gets the stored
reply again (the robot never moves twice); older seqs are ignored; START is answered with the
plant's configuration hash. Exit: 0 stopped by the node, 2 bad option or scenario, 4 node lost,
5 transport error, 6 mismatch.
"""
import argparse
import math
import struct
import sys

from sil import scenario as scenario_mod
from sil.plants._process import (fault_options, faults_of, lcm_open, lcm_plant_options,
                                 realism_of, realism_options, serve_lcm_faults)
from sil.plants.server import SOURCE_CAPACITY, LcmCodec, Server, finite
from sil.transport import lcm_bus as lb

# Channel names: the same as msgs/navctl/channels.h
CH_PLAN_CMD = "NAVCTL_PLAN_CMD"        # planner_command_t, node -> plant
CH_PLAN_STATE = "NAVCTL_PLAN_STATE"    # planner_state_t, plant -> node
CH_PLAN_RESULT = "NAVCTL_PLAN_RESULT"  # planner_result_t, node -> anyone
PLAN_CONFIG_TAG = "navctl.plan/1"
STATUS_MOVING = 0                      # planner_command_t.STATUS_MOVING
CYL_INSIDE_MIN = 1e-9                  # GEOM_CYL_INSIDE_MIN (sil/sim/geometry.h)


def _bits(x: float) -> str:
    return struct.pack(">d", float(x)).hex()


def plan_config_text(dim: int, start, goal, experiment_id: str) -> str:
    """The configuration text node and plant hash (navctl-node --mode plan builds the same):
    coordinates as the 16 hex digits of their IEEE-754 bits."""
    s = ",".join(_bits(v) for v in start[:dim])
    g = ",".join(_bits(v) for v in goal[:dim])
    return f"{PLAN_CONFIG_TAG};dim={dim};start={s};goal={g};experiment={experiment_id}"


def _rmax(a: float, b: float) -> float:
    """C's rmax: b if b > a else a."""
    return b if b > a else a


def cylinder_source(c, x):
    """geom_cylinder_source: the source point of cylinder c = [cx, cy, r, z0, z1] seen from x."""
    cx, cy, r, z0, z1 = c
    dx = x[0] - cx
    dy = x[1] - cy
    q = math.sqrt(dx * dx + dy * dy)
    z = x[2]
    zc = z0 if z < z0 else (z1 if z > z1 else z)
    inside = q <= r and z0 <= z and z <= z1
    if not inside:
        if q > r:
            return [cx + (r * dx) / q, cy + (r * dy) / q, zc]
        return [x[0], x[1], zc]
    nx, ny = 1.0, 0.0
    if q != 0.0:
        nx = dx / q
        ny = dy / q
    m = _rmax(r - q, CYL_INSIDE_MIN)
    return [x[0] - m * nx, x[1] - m * ny, x[2]]


def sense(scn, x, radius: float):
    """Sources within radius of x (3 values; [2] = 0 in 2D), SPEC order, each [s0, s1, s2]."""
    out = []
    pc = scenario_mod.point_clearance
    for p in scn.points:
        if pc(x, p) <= radius:
            out.append([p[0], p[1], p[2] if len(p) == 3 else 0.0])
    for c in scn.cylinders:
        s = cylinder_source(c, x)
        if pc(x, s) <= radius:
            out.append(s)
    return out


class Robot:
    """The robot in its world: position, sensing, clearances."""

    def __init__(self, scn, radius: float):
        self.scn = scn
        self.dim = scn.dim
        self.radius = radius
        self.start = self._pad(scn.start)
        self.goal = self._pad(scn.goal)
        self.goal_clearance = scenario_mod.world_clearance(scn, self.goal)
        self.x = list(self.start)

    @staticmethod
    def _pad(v):
        v = [float(a) for a in v]
        return v + [0.0] * (3 - len(v))

    def reset(self):
        self.x = list(self.start)

    def move_to(self, nxt):
        """Moves to the commanded position (the first dim values; [2] = 0 in 2D)."""
        self.x = [float(nxt[i]) if i < self.dim else 0.0 for i in range(3)]

    def clearance(self) -> float:
        return scenario_mod.world_clearance(self.scn, self.x)

    def sources(self):
        return sense(self.scn, self.x, self.radius)


def planner_state(seq: int, t_us: int, j: int, robot: Robot, counts=None, realism=None):
    """The PlanState of robot where it is (a server state: sil/plants/server.py; sensed
    sources beyond SOURCE_CAPACITY are counted in n_sources but not carried); counts:
    over_capacity and collisions go there. realism (sil.plants.rng.Realism): the position
    sent is measured (noise_sigma per axis); sources and clearances are the true ones."""
    src = robot.sources()
    clearance = robot.clearance()
    position = list(robot.x)
    if realism is not None and realism.noise_sigma > 0.0:
        position = realism.measure_vec(position[:robot.dim]) + [0.0] * (3 - robot.dim)
    if counts is not None:
        if len(src) > SOURCE_CAPACITY:
            counts["over_capacity"] += 1
        if clearance < 0:
            counts["collisions"] += 1
    return "PlanState", dict(seq=seq, t_us=t_us, j=j, dim=robot.dim, position=position,
                             clearance=clearance, goal_clearance=robot.goal_clearance,
                             sources=src)


# ------------------------------------------------------------------ the physics served
class RobotPhysics:
    """The robot plant as the lockstep server's physics (sil/plants/server.py), served over LCM
    or CAN (sil.plants.robot_can)."""

    who = "robot plant"
    profile = "robot"
    requests = ("PlanCmd",)
    advice = (". Node and plant must be started with the same dim, start, goal and experiment "
              "id. Stopping.")

    def __init__(self, robot: Robot, experiment_id: str = "", step_us: int = 1000,
                 realism=None):
        if realism is not None and realism.ak_sigma > 0.0:
            raise ValueError("ak_sigma: the robot plant has no a(k)")
        self.robot, self.step_us = robot, step_us
        self.realism = realism if realism is not None and realism.active() else None
        self.text = plan_config_text(robot.dim, robot.start, robot.goal, experiment_id)
        self.hash = lb.fnv1a64(self.text)
        self.j = 0
        self.counts = dict(moves=0, collisions=0, over_capacity=0)

    def ack_info(self):
        return 1, self.robot.dim

    def reset(self, seq: int, iteration: int, clock):
        self.robot.reset()
        if self.realism is not None:  # the draws of sil/sim/plan_run.c, in its order
            self.robot.move_to(self.realism.jitter_vec(self.robot.x[:self.robot.dim]))
        self.j = 0
        clock.tick()
        return planner_state(seq, clock.t_us, self.j, self.robot, self.counts, self.realism)

    def answer(self, name: str, f: dict, clock):
        if f["dim"] != self.robot.dim or f["j"] < 0:
            return None
        if f["status"] == STATUS_MOVING:
            if not finite(f["next"][:self.robot.dim]):
                return None
            nxt = f["next"]
            if self.realism is not None:  # the robot ends up off the commanded position
                nxt = self.realism.disturb_vec(nxt[:self.robot.dim])
            self.robot.move_to(nxt)
            self.counts["moves"] += 1
        self.j = f["j"]  # any other status: hold the position
        clock.tick()
        return planner_state(f["seq"], clock.t_us, self.j, self.robot, self.counts, self.realism)


def RobotProcess(bus, msgs, robot: Robot, experiment_id: str, step_us: int,
                 realism=None) -> Server:
    """The robot plant served over LCM (realism: sil.plants.rng.Realism, default off)."""
    return Server(RobotPhysics(robot, experiment_id, step_us, realism), LcmCodec(bus, msgs), bus)


ROBOT_REALISM_HELP = ("the node receives position + SIGMA * gaussian per axis (default 0: off)",
                      "the robot moves to the commanded position + SIGMA * gaussian per axis "
                      "(default off)",
                      "the robot starts at start + SIGMA * gaussian per axis (default off)")


def set_pair(text: str):
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"--set wants NAME=VALUE, not {text!r}")
    k, v = text.split("=", 1)
    return k, v


def world(args):
    """(scenario, sensing radius) of a robot plant's args (scenario, set, sense_radius,
    step_us); ValueError or ScenarioError if invalid."""
    scn = scenario_mod.load(args.scenario, None, dict(args.set))
    radius = scn.planner["Po"] if args.sense_radius is None else args.sense_radius
    if not (math.isfinite(radius) and radius > 0) or args.step_us < 1:
        raise ValueError("--sense-radius must be > 0 and finite, --step-us >= 1")
    return scn, radius


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sil.plants.robot",
                                 description="The robot plant (SPEC 2 world: points and cylinders) "
                                 "as an LCM process answering navctl-node --mode plan (run it inside "
                                 "a private network namespace).")
    ap.add_argument("scenario", help="scenario JSON file (the world: start, goal, obstacles)")
    ap.add_argument("--set", action="append", default=[], type=set_pair, metavar="NAME=VALUE",
                    help="planner key override (as navctl-plan; Po is the default sensing radius)")
    ap.add_argument("--sense-radius", type=float, default=None, help="sensing radius (default Po)")
    lcm_plant_options(ap)
    realism_options(ap, *ROBOT_REALISM_HELP)
    fault_options(ap)
    try:
        args = ap.parse_args(argv)
        scn, radius = world(args)
        realism = realism_of(args)
        faults_of(args).close()  # (checks the fault values before the bus opens)
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    except (ValueError, scenario_mod.ScenarioError) as exc:
        sys.stderr.write(f"robot plant: {args.scenario}: {exc}\n")
        return 2
    opened = lcm_open("robot plant", args, "plan")
    if isinstance(opened, int):
        return opened
    msgs, bus = opened
    proc = RobotProcess(bus, msgs, Robot(scn, radius), args.experiment_id, args.step_us, realism)
    return serve_lcm_faults("robot plant", proc, bus, args)


if __name__ == "__main__":
    sys.exit(main())
