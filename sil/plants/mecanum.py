"""The mecanum robot plant of the navigation SIL: a holonomic base in a scenario's world (the
factory map), as an LCM process answering `navctl-node --mode navigate`
(`python -m sil.plants.mecanum --help`). The controller sees only the measured position.

Phase 1 (planning): the plant answers the planner's sensing queries from its map: for a
planner command it senses the sources around the queried position (sil/plants/robot.py's
`sense`, SPEC order) and reports that position's world clearance; the robot does not move.
Phase 2 (tracking, after the final REACHED command): laps n = 1..N; BEGIN_ITERATION(n) puts the
robot back at the start at rest (identical initial condition), each command moves it for one
control period T.

Model (per axis i in {x, y}; heading fixed, so body frame = world frame). Command: a position
setpoint sp_i (m) that the robot's onboard servo follows with its own odometry. Each control
period T is integrated in n_sub sub-steps of dt = T/n_sub (semi-implicit Euler):

    e_i  = kp*(sp_i - x_i) - kd*v_i                      onboard PD servo effort (dimensionless)
    a_i  = sat(dz(e_i))                                  actuator: dead zone d0, saturation a_max
           dz(e) = e - d0 (e > d0), e + d0 (e < -d0), else 0;  sat(a) = clamp(a, -a_max, a_max)
    f_x  = G*(a_x + c_xy*a_y),  f_y = G*(c_yx*a_x + a_y) wheel-mixing imperfection (coupling), N
    m(n) = m0 (n < payload_lap), m0 + dm (n >= payload_lap)     payload change, kg
    moving (v_i != 0):  v' = v_i + (dt/m)*(f_i - b*v_i - Fc*sgn(v_i));  v' = 0 if it changed sign
                        while |f_i| <= Fc (Coulomb friction stops the wheel)
    at rest (v_i = 0):  v' = 0 if |f_i| <= Fc (stiction), else (dt/m)*(f_i - Fc*sgn(f_i))
    x_i' = x_i + dt*v'                                   (both axes' efforts are formed first)

Defaults (DEFAULTS below): T 0.2 s, n_sub 20, m0 20 kg, dm 10 kg from lap 11 (after lap 10),
kp 4 1/m, kd 3 s/m, d0 0.05, a_max 1.5, G 40 N, c_xy 0.08, c_yx -0.05, b 40 N s/m, Fc 4 N.
Per axis: the servo alone is a damped second-order lag (natural frequency sqrt(G*kp/m) =
2.8 rad/s at 20 kg, damping ratio (b + G*kd)/(2*sqrt(G*kp*m)) = 1.4; 2.3 rad/s and 1.15 at 30 kg) whose dead zone, Coulomb
friction and saturation leave a position-dependent under-reach, and whose coupling moves one
axis with the other's effort. A safe command (status != OK) brakes: v = 0, the robot holds.
Clearance: sil.scenario.world_clearance of the position; collision when it is < 0.

Realism (issue 21; sil/plants/rng.py, off by default; phase 2 only, the map of phase 1 is
exact): --noise-sigma (the NavState position is measured: + sigma * g per axis; the clearance
stays the true one), --disturbance-sigma (the servo follows setpoint + sigma * g per axis),
--y0-sigma (each lap starts at start + sigma * g per axis), --seed. Draw order: per lap the
jitter (x, y) then the noise of the first state; per command the disturbance then the noise.

Arithmetic: `math` and plain float operations in the written order (deterministic; the same
bits every run). Protocol: as sil/plants/robot.py (each request answered once with its seq,
a repeated seq gets the stored reply, older seqs ignored). Exit: 0 stopped by the node,
2 bad option or scenario, 4 node lost, 5 transport error, 6 mismatch.
"""
import argparse
import math
import struct
import sys

from sil import scenario as scenario_mod
from sil.plants import robot as robot_mod
from sil.plants._process import (fault_options, faults_of, lcm_open, realism_of, realism_options,
                                 serve_lcm_faults)
from sil.plants.server import LcmCodec, Server, finite
from sil.transport import lcm_bus as lb

CH_NAV_CMD = "NAVCTL_NAV_CMD"        # nav_command_t, node -> plant
CH_NAV_STATE = "NAVCTL_NAV_STATE"    # nav_state_t, plant -> node
CH_NAV_LAP = "NAVCTL_NAV_LAP"        # nav_lap_t, node -> anyone
NAV_CONFIG_TAG = "navctl.nav/1"
STATUS_REACHED = 1                   # planner_command_t.STATUS_REACHED
STATUS_OK = 0                        # nav_command_t.STATUS_OK

DEFAULTS = {"T": 0.2, "n_sub": 20, "m0": 20.0, "dm": 10.0, "payload_lap": 11, "kp": 4.0,
            "kd": 3.0, "d0": 0.05, "a_max": 1.5, "G": 40.0, "c_xy": 0.08, "c_yx": -0.05,
            "b": 40.0, "Fc": 4.0}


def _bits(x: float) -> str:
    return struct.pack(">d", float(x)).hex()


def nav_config_text(start, goal, K: int, laps: int, experiment_id: str) -> str:
    """The configuration text node and plant hash (navctl-node --mode navigate builds the same)."""
    return (f"{NAV_CONFIG_TAG};dim=2;start={_bits(start[0])},{_bits(start[1])};goal="
            f"{_bits(goal[0])},{_bits(goal[1])};K={K};laps={laps};experiment={experiment_id}")


def plant_params(overrides=None) -> dict:
    """DEFAULTS with overrides applied (unknown keys: ValueError); checks the ranges."""
    p = dict(DEFAULTS)
    for k, v in (overrides or {}).items():
        if k not in DEFAULTS:
            raise ValueError(f"plant.{k}: unknown plant parameter")
        p[k] = int(v) if k in ("n_sub", "payload_lap") else float(v)
    for k in ("T", "m0", "G", "kp"):
        if not (math.isfinite(p[k]) and p[k] > 0):
            raise ValueError(f"plant.{k}: must be a finite number > 0")
    for k in ("dm", "kd", "d0", "a_max", "b", "Fc"):
        if not (math.isfinite(p[k]) and p[k] >= 0):
            raise ValueError(f"plant.{k}: must be a finite number >= 0")
    for k in ("c_xy", "c_yx"):
        if not math.isfinite(p[k]):
            raise ValueError(f"plant.{k}: must be finite")
    if p["n_sub"] < 1 or p["payload_lap"] < 1:
        raise ValueError("plant.n_sub and plant.payload_lap must be >= 1")
    if not p["m0"] + p["dm"] > 0:
        raise ValueError("plant.dm: the mass must stay > 0")
    return p


class Mecanum:
    """The base's dynamics (module docstring): position x, velocity v (2 axes), lap, mass."""

    def __init__(self, params: dict, start):
        self.p = params
        self.start = [float(start[0]), float(start[1])]
        self.lap = 1
        self.x = list(self.start)
        self.v = [0.0, 0.0]

    def reset(self, lap: int) -> None:
        """The identical initial condition of every lap: at the start, at rest."""
        self.lap = lap
        self.x = list(self.start)
        self.v = [0.0, 0.0]

    def mass(self) -> float:
        p = self.p
        return p["m0"] + p["dm"] if self.lap >= p["payload_lap"] else p["m0"]

    def _actuator(self, e: float) -> float:
        d0, amax = self.p["d0"], self.p["a_max"]
        if e > d0:
            a = e - d0
        elif e < -d0:
            a = e + d0
        else:
            a = 0.0
        return amax if a > amax else (-amax if a < -amax else a)

    def _sub(self, sp, dt: float, m: float) -> None:
        p = self.p
        e = [p["kp"] * (sp[i] - self.x[i]) - p["kd"] * self.v[i] for i in range(2)]
        a = [self._actuator(e[0]), self._actuator(e[1])]
        f = [p["G"] * (a[0] + p["c_xy"] * a[1]), p["G"] * (p["c_yx"] * a[0] + a[1])]
        fc, b = p["Fc"], p["b"]
        for i in range(2):
            v = self.v[i]
            if v == 0.0:
                if abs(f[i]) <= fc:
                    nv = 0.0
                else:
                    nv = v + (dt / m) * (f[i] - fc * (1.0 if f[i] > 0 else -1.0))
            else:
                sg = 1.0 if v > 0 else -1.0
                nv = v + (dt / m) * (f[i] - b * v - fc * sg)
                if nv * sg < 0 and abs(f[i]) <= fc:
                    nv = 0.0
            self.v[i] = nv
            self.x[i] = self.x[i] + dt * nv

    def step(self, setpoint) -> None:
        """One control period T towards the setpoint (n_sub sub-steps)."""
        n = self.p["n_sub"]
        dt = self.p["T"] / n
        m = self.mass()
        for _ in range(n):
            self._sub(setpoint, dt, m)

    def brake(self) -> None:
        """Safe command: stop and hold."""
        self.v = [0.0, 0.0]


# ------------------------------------------------------------------ the physics served
class MecanumPhysics:
    """The mecanum plant as the lockstep server's physics (sil/plants/server.py): phase 1
    answers sensing queries (PlanCmd), phase 2 the laps (NavCmd); the clock advances by T on
    every phase-2 state, never in phase 1."""

    who = "mecanum plant"
    profile = "mecanum"
    requests = ("PlanCmd", "NavCmd")
    advice = ""
    end_needs_start = False

    def __init__(self, scn, params: dict, radius: float, K: int, laps: int, experiment_id: str,
                 realism=None):
        if realism is not None and realism.ak_sigma > 0.0:
            raise ValueError("ak_sigma: the mecanum plant has no a(k)")
        self.realism = realism if realism is not None and realism.active() else None
        self.scn = scn
        self.probe = robot_mod.Robot(scn, radius)      # phase 1: the sensing query position
        self.robot = Mecanum(params, scn.start)        # phase 2: the base
        self.step_us = int(round(params["T"] * 1e6))
        self.text = nav_config_text(scn.start, scn.goal, K, laps, experiment_id)
        self.hash = lb.fnv1a64(self.text)
        self.phase = "plan"
        self.j = 0
        self.counts = dict(queries=0, steps=0, laps=0, collisions=0, safe_commands=0)

    def ack_info(self):
        return 0, 0

    def _nav_state(self, seq: int, t_us: int, lap: int, k: int):
        c = scenario_mod.world_clearance(self.scn, [self.robot.x[0], self.robot.x[1], 0.0])
        if c < 0:
            self.counts["collisions"] += 1
        pos = list(self.robot.x) if self.realism is None else self.realism.measure_vec(self.robot.x)
        return "NavState", dict(seq=seq, t_us=t_us, lap=lap, k=k, position=pos, clearance=c)

    def reset(self, seq: int, iteration: int, clock):
        if self.phase == "plan":
            self.probe.reset()
            self.j = 0
            return robot_mod.planner_state(seq, clock.t_us, self.j, self.probe)
        self.robot.reset(iteration)
        if self.realism is not None:  # the lap's initial-state jitter
            self.robot.x = self.realism.jitter_vec(self.robot.x)
        self.counts["laps"] += 1
        clock.tick()
        return self._nav_state(seq, clock.t_us, iteration, 1)

    def answer(self, name: str, f: dict, clock):
        return (self._plan if name == "PlanCmd" else self._nav)(f, clock)

    def _plan(self, f: dict, clock):
        if self.phase != "plan" or f["dim"] != 2 or f["j"] < 0:
            return None
        if f["status"] == robot_mod.STATUS_MOVING:
            if not finite(f["next"][:2]):
                return None
            self.probe.move_to(f["next"])   # a sensing query: the robot itself does not move
            self.counts["queries"] += 1
        self.j = f["j"]
        if f["status"] == STATUS_REACHED:
            self.phase = "track"
        return robot_mod.planner_state(f["seq"], clock.t_us, self.j, self.probe)

    def _nav(self, f: dict, clock):
        if self.phase != "track" or f["k"] < 1:
            return None
        if f["status"] == STATUS_OK:
            if not finite(f["setpoint"]):
                return None
            sp = f["setpoint"] if self.realism is None else self.realism.disturb_vec(f["setpoint"])
            self.robot.step(sp)
            self.counts["steps"] += 1
            k = f["k"] + 1
        else:
            self.robot.brake()
            self.counts["safe_commands"] += 1
            k = f["k"]
        clock.tick()
        return self._nav_state(f["seq"], clock.t_us, f["lap"], k)


def NavPlantProcess(bus, msgs, scn, params: dict, radius: float, K: int, laps: int,
                    experiment_id: str, realism=None) -> Server:
    """The mecanum plant served over LCM (the clock advances on every phase-2 state; realism:
    sil.plants.rng.Realism, default off)."""
    return Server(MecanumPhysics(scn, params, radius, K, laps, experiment_id, realism),
                  LcmCodec(bus, msgs), bus, first_sample=False)


MECANUM_REALISM_HELP = ("the node receives position + SIGMA * gaussian per axis in the laps "
                        "(default 0: off)",
                        "the servo follows setpoint + SIGMA * gaussian per axis (default off)",
                        "each lap starts at start + SIGMA * gaussian per axis (default off)")


def name_value_pair(text: str):
    """(NAME, VALUE) of a NAME=VALUE option (--set, --param); an argparse error otherwise."""
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"wants NAME=VALUE, not {text!r}")
    k, v = text.split("=", 1)
    return k, v


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sil.plants.mecanum",
                                 description="The mecanum robot plant (module docstring: model and "
                                 "defaults) as an LCM process answering navctl-node --mode navigate "
                                 "(run it inside a private network namespace).")
    ap.add_argument("scenario", help="scenario JSON file (the map: start, goal, obstacles; 2D)")
    ap.add_argument("--set", action="append", default=[], type=name_value_pair, metavar="NAME=VALUE",
                    help="planner key override (as navctl-plan; Po is the default sensing radius)")
    ap.add_argument("--param", action="append", default=[], type=name_value_pair, metavar="NAME=VALUE",
                    help="plant parameter (T n_sub m0 dm payload_lap kp kd d0 a_max G c_xy c_yx b Fc)")
    ap.add_argument("--sense-radius", type=float, default=None, help="sensing radius (default Po)")
    ap.add_argument("--K", type=int, default=200)
    ap.add_argument("--laps", type=int, default=20)
    ap.add_argument("--experiment-id", default="")
    ap.add_argument("--lcm-url", default=None)
    ap.add_argument("--log", default=None, help="the plant's own LCM event log")
    ap.add_argument("--timeout-ms", type=int, default=10000, help="node lost after this long")
    ap.add_argument("--start-timeout-ms", type=int, default=30000)
    ap.add_argument("--ready-file", default=None)
    ap.add_argument("--bin", default=None, help="host programs' folder (finds the generated types)")
    realism_options(ap, *MECANUM_REALISM_HELP)
    fault_options(ap)
    try:
        args = ap.parse_args(argv)
        realism = realism_of(args)
        faults_of(args).close()  # (checks the fault values before the bus opens)
        scn = scenario_mod.load(args.scenario, None, dict(args.set))
        if scn.dim != 2:
            raise ValueError("dim: the mecanum plant is 2D")
        params = plant_params(dict(args.param))
        radius = scn.planner["Po"] if args.sense_radius is None else args.sense_radius
        if not (math.isfinite(radius) and radius > 0) or args.K < 1 or args.laps < 1:
            raise ValueError("--sense-radius must be > 0, --K and --laps >= 1")
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    except (ValueError, scenario_mod.ScenarioError) as exc:
        sys.stderr.write(f"mecanum plant: {args.scenario}: {exc}\n")
        return 2
    opened = lcm_open("mecanum plant", args, "navigate")
    if isinstance(opened, int):
        return opened
    msgs, bus = opened
    proc = NavPlantProcess(bus, msgs, scn, params, radius, args.K, args.laps, args.experiment_id,
                           realism)
    return serve_lcm_faults("mecanum plant", proc, bus, args)


if __name__ == "__main__":
    sys.exit(main())
