"""The mecanum plant of the navigation SIL over CAN FD (python-can, cantools): the base of
sil/plants/mecanum.py (the same model and arithmetic: Mecanum, and robot.py's sensing for the
planner phase) answering `navctl-node --mode navigate --transport can` on a SocketCAN interface.

Frames (msgs/navctl.dbc): planner phase as sil/plants/robot_can.py (PlanCmd answered by one
PlanState and its numbered PlanSources; the probe moves, the robot does not); tracking phase
(after the REACHED command): the node sends NavRef then NavCmd, the plant answers NavCmd (and
BEGIN_ITERATION) with one NavState; NavLap / NavLapMax / NodeStatus / PlanVt / PlanResult... are
only counted. Protocol and exit codes: as sil/plants/mecanum.py.

    python -m sil.plants.mecanum_can SCENARIO.json --ifname vcan0 [--K N --laps N ...]
"""
from __future__ import annotations

import argparse
import math
import sys

from sil import scenario as scenario_mod
from sil.plants import robot as robot_mod
from sil.plants._process import Lockstep, serve_can, write_exit
from sil.plants.mecanum import Mecanum, nav_config_text, plant_params
from sil.plants.robot_can import state_frames
from sil.plants.tracking_can import fnv1a64
from sil.transport import can_bus as cb

ID_PLAN_CMD = 0x102
ID_NAV_CMD, ID_NAV_STATE, ID_NAV_REF, ID_NAV_LAP, ID_NAV_LAP_MAX = 0x106, 0x107, 0x108, 0x124, 0x125
PLAN_REACHED, PLAN_MOVING, NAV_OK = 1, 0, 0
NODE_IDS = (cb.ID_RUN_NODE, ID_PLAN_CMD, 0x105, cb.ID_NODE_STATUS, 0x121, 0x122, 0x123,
            ID_NAV_CMD, ID_NAV_REF, ID_NAV_LAP, ID_NAV_LAP_MAX)


class MecanumCanPlant(Lockstep):
    """The protocol side of the mecanum plant over a CanBus-like object (send(id, data))."""

    who = "mecanum plant (CAN)"
    end_needs_start = False

    def __init__(self, bus, codec: cb.Codec, scn, params: dict, radius: float, K: int,
                 laps: int, experiment_id: str = ""):
        self.bus, self.codec, self.scn = bus, codec, scn
        self.probe = robot_mod.Robot(scn, radius)      # phase 1: the sensing query position
        self.robot = Mecanum(params, scn.start)        # phase 2: the base
        self.step_us = int(round(params["T"] * 1e6))
        self.text = nav_config_text(scn.start, scn.goal, K, laps, experiment_id)
        self.hash = fnv1a64(self.text)
        self.phase = "plan"
        self._init_lockstep([])  # reply: [(id, payload), ...]
        self.j = 0
        self._lap = 1
        self.counts = dict(rx=0, tx=0, duplicates=0, stale=0, unexpected=0, malformed=0,
                           crc_errors=0, unknown_id=0, info=0, queries=0, steps=0, laps=0,
                           collisions=0, safe_commands=0)

    def _transmit(self, *frames):
        for fr in frames:
            self.bus.send(*fr)

    def _commit_ack(self, seq: int, code: int):
        self._store(seq, [self.codec.encode("RunPlant", dict(
            seq=seq, t_us=self.t_us, kind=cb.ACK, config_hash=self.hash, iteration=0, K=0,
            code=code))])

    def _plan_state(self, seq: int):
        p = self.probe  # n_sources counts every sensed source; the frames carry the capacity
        return state_frames(self.codec, seq, self.t_us, self.j, 2, p.x, p.clearance(),
                            p.goal_clearance, p.sources())

    def _nav_state(self, seq: int, lap: int, k: int):
        x = self.robot.x
        c = scenario_mod.world_clearance(self.scn, [x[0], x[1], 0.0])
        if c < 0:
            self.counts["collisions"] += 1
        return [self.codec.encode("NavState", dict(
            seq=seq, lap=lap, k=k, collision=1 if c < 0 else 0, t_us=self.t_us, x=x[0], y=x[1],
            clearance=c))]

    def _begin(self, iteration: int):
        if self.phase == "plan":
            self.probe.reset()
            self.j = 0
        else:
            self.robot.reset(iteration)
            self.counts["laps"] += 1
            self.t_us += self.step_us
            self._lap = iteration

    def _commit_state(self, seq: int):
        if self.phase == "plan":
            self._store(seq, self._plan_state(seq))
        else:
            self._store(seq, self._nav_state(seq, self._lap, 1))

    def on_frame(self, frame_id: int, data: bytes) -> None:
        """Handles one received frame."""
        if frame_id not in NODE_IDS:
            self.counts["unknown_id"] += 1
            return
        self.counts["rx"] += 1
        try:
            name, s = self.codec.decode(frame_id, data)
        except cb.FrameError as exc:
            self.counts["crc_errors" if exc.reason == "crc" else "malformed"] += 1
            return
        if name not in ("RunNode", "PlanCmd", "NavCmd"):
            self.counts["info"] += 1  # NavRef, laps, status, planner results: nothing to answer
            return
        seq = s["seq"]
        if name == "RunNode":
            if self._new_request(seq):
                self._run_control(s["kind"], seq, s["iteration"], s["config_hash"], cb)
            return
        if name == "PlanCmd":
            if s["status"] > 6:
                self.counts["malformed"] += 1
                return
            if not self._new_request(seq):
                return
            if not self.started or self.phase != "plan" or s["dim"] != 2:
                self.counts["unexpected"] += 1
                return
            if s["status"] == PLAN_MOVING:
                nxt = [s["next_x"], s["next_y"], s["next_z"]]
                if not all(math.isfinite(v) for v in nxt[:2]):
                    self.counts["unexpected"] += 1
                    return
                self.probe.move_to(nxt)  # a sensing query: the robot itself does not move
                self.counts["queries"] += 1
            self.j = s["j"]
            self._store(seq, self._plan_state(seq))
            if s["status"] == PLAN_REACHED:
                self.phase = "track"
            return
        if not self._new_request(seq):
            return
        if not self.started or self.phase != "track" or s["k"] < 1:
            self.counts["unexpected"] += 1
            return
        if s["status"] == NAV_OK:
            sp = [s["sp_x"], s["sp_y"]]
            if not all(math.isfinite(v) for v in sp):
                self.counts["unexpected"] += 1
                return
            self.robot.step(sp)
            self.counts["steps"] += 1
            k = s["k"] + 1
        else:
            self.robot.brake()
            self.counts["safe_commands"] += 1
            k = s["k"]
        self.t_us += self.step_us
        self._store(seq, self._nav_state(seq, s["lap"], k))


def _set_pair(text: str):
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"wants NAME=VALUE, not {text!r}")
    return tuple(text.split("=", 1))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sil.plants.mecanum_can",
                                 description="The mecanum robot plant (sil/plants/mecanum.py) as "
                                 "a CAN FD process answering navctl-node --mode navigate "
                                 "--transport can.")
    ap.add_argument("scenario", help="scenario JSON file (the map; 2D)")
    ap.add_argument("--ifname", default="vcan0")
    ap.add_argument("--set", action="append", default=[], type=_set_pair, metavar="NAME=VALUE")
    ap.add_argument("--param", action="append", default=[], type=_set_pair, metavar="NAME=VALUE")
    ap.add_argument("--sense-radius", type=float, default=None)
    ap.add_argument("--K", type=int, default=200)
    ap.add_argument("--laps", type=int, default=20)
    ap.add_argument("--experiment-id", default="")
    ap.add_argument("--log", default=None, help="candump -L log of the plant's frames")
    ap.add_argument("--timeout-ms", type=int, default=10000)
    ap.add_argument("--start-timeout-ms", type=int, default=30000)
    ap.add_argument("--ready-file", default=None)
    try:
        args = ap.parse_args(argv)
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
        sys.stderr.write(f"mecanum plant (CAN): {exc}\n")
        return 2
    try:
        bus = cb.CanBus(args.ifname, args.log)
    except Exception as exc:  # noqa: BLE001 - python-can raises several types
        sys.stderr.write(f"mecanum plant (CAN): cannot open {args.ifname}: {exc}\n")
        return 5
    code, proc = serve_can("mecanum plant (CAN)", bus, lambda: MecanumCanPlant(
        bus, cb.Codec(), scn, params, radius, args.K, args.laps, args.experiment_id), args)
    write_exit("mecanum plant (CAN)", code, proc.counts)
    return code


if __name__ == "__main__":
    sys.exit(main())
