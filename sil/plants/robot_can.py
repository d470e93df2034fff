"""The robot plant of the planner SIL over CAN FD (python-can, cantools): the robot of
sil/plants/robot.py (the same world model and arithmetic: Robot, sense, the clearances)
answering `navctl-node --mode plan --transport can` on a SocketCAN interface.

Frames (msgs/navctl.dbc): the node sends RunNode and PlanCmd (+ PlanVt, PlanResult..., which
the plant only counts); the plant answers with RunPlant, or with a state: one PlanState frame
and ceil(min(n_sources, 256) / 2) numbered PlanSources frames, all with the request's seq.
Protocol: as sil/plants/robot.py (one answer per request; a repeated seq gets the stored
answer again, every frame of it; older seqs are ignored; START is answered with the plant's
configuration hash). Exit: 0 stopped by the node, 2 bad option or scenario, 4 node lost,
5 transport error, 6 mismatch.

    python -m sil.plants.robot_can SCENARIO.json --ifname vcan0 [--experiment-id ID] ...
"""
from __future__ import annotations

import argparse
import math
import sys

from sil import scenario as scenario_mod
from sil.plants._process import Lockstep, serve_can, write_exit
from sil.plants.robot import SOURCE_CAPACITY, Robot, plan_config_text
from sil.plants.tracking_can import fnv1a64
from sil.transport import can_bus as cb

ID_PLAN_CMD, ID_PLAN_STATE, ID_PLAN_SOURCES, ID_PLAN_VT = 0x102, 0x103, 0x104, 0x105
ID_PLAN_RESULT, ID_PLAN_RESULT_COUNTS, ID_PLAN_VT_STEPS = 0x121, 0x122, 0x123
STATUS_MOVING = 0
NODE_IDS = (cb.ID_RUN_NODE, ID_PLAN_CMD, ID_PLAN_VT, cb.ID_NODE_STATUS, ID_PLAN_RESULT,
            ID_PLAN_RESULT_COUNTS, ID_PLAN_VT_STEPS)


def state_frames(codec: cb.Codec, seq: int, t_us: int, j: int, dim: int, position, clearance,
                 goal_clearance, sources) -> list:
    """[(id, payload), ...] of one state: PlanState, then the numbered PlanSources."""
    n = len(sources)
    out = [codec.encode("PlanState", dict(
        seq=seq, j=j, t_us=t_us, x=position[0], y=position[1], z=position[2],
        clearance=clearance, goal_clearance=goal_clearance, n_sources=n, dim=dim,
        collision=1 if clearance < 0 else 0))]
    carried = sources[:SOURCE_CAPACITY]
    for k in range(0, len(carried), 2):
        pair = carried[k:k + 2]
        f = dict(seq=seq, index=k // 2, count=len(pair), s0_x=pair[0][0], s0_y=pair[0][1],
                 s0_z=pair[0][2])
        if len(pair) == 2:
            f.update(s1_x=pair[1][0], s1_y=pair[1][1], s1_z=pair[1][2])
        out.append(codec.encode("PlanSources", f))
    return out


class RobotCanPlant(Lockstep):
    """The protocol side of the robot plant over a CanBus-like object (send(id, data))."""

    who = "robot plant (CAN)"
    advice = (". Node and plant must be started with the same dim, start, goal and experiment "
              "id. Stopping.")

    def __init__(self, bus, codec: cb.Codec, robot: Robot, experiment_id: str = "",
                 step_us: int = 1000):
        self.bus, self.codec, self.robot = bus, codec, robot
        self.text = plan_config_text(robot.dim, robot.start, robot.goal, experiment_id)
        self.hash = fnv1a64(self.text)
        self.step_us = step_us
        self._init_lockstep([])  # reply: [(id, payload), ...]
        self.j = 0
        self.counts = dict(rx=0, tx=0, duplicates=0, stale=0, unexpected=0, malformed=0,
                           crc_errors=0, unknown_id=0, info=0, moves=0, collisions=0,
                           over_capacity=0)

    def _send_reply(self):
        for fr in self.reply:
            self.bus.send(*fr)
            self.counts["tx"] += 1

    def _commit(self, seq: int, frames: list):
        self._store(seq, frames)

    def _begin(self, iteration: int):
        self.robot.reset()
        self.j = 0
        self._advance_clock()

    def _commit_state(self, seq: int):
        self._commit(seq, self._state(seq))

    def _commit_ack(self, seq: int, code: int):
        self._commit(seq, self._ack(seq, code))

    def _ack(self, seq: int, code: int):
        return [self.codec.encode("RunPlant", dict(
            seq=seq, t_us=self.t_us, kind=cb.ACK, config_hash=self.hash, iteration=1,
            K=self.robot.dim, code=code))]

    def _state(self, seq: int):
        r = self.robot
        clear = r.clearance()
        src = r.sources()
        if len(src) > SOURCE_CAPACITY:
            self.counts["over_capacity"] += 1
        if clear < 0:
            self.counts["collisions"] += 1
        return state_frames(self.codec, seq, self.t_us, self.j, r.dim, r.x, clear,
                            r.goal_clearance, src)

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
        if name not in ("RunNode", "PlanCmd"):
            self.counts["info"] += 1  # PlanVt, status, result: nothing to answer
            return
        seq = s["seq"]
        if name == "PlanCmd":
            if s["status"] > 6:
                self.counts["malformed"] += 1
                return
            if not self._new_request(seq):
                return
            if not self.started or s["dim"] != self.robot.dim:
                self.counts["unexpected"] += 1
                return
            if s["status"] == STATUS_MOVING:
                nxt = [s["next_x"], s["next_y"], s["next_z"]]
                if not all(math.isfinite(v) for v in nxt[:self.robot.dim]):
                    self.counts["unexpected"] += 1
                    return
                self.robot.move_to(nxt)
                self.counts["moves"] += 1
            self.j = s["j"]  # any other status: hold the position
            self._advance_clock()
            self._commit_state(seq)
            return
        if not self._new_request(seq):
            return
        self._run_control(s["kind"], seq, s["iteration"], s["config_hash"], cb)


def _set_pair(text: str):
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"--set wants NAME=VALUE, not {text!r}")
    return tuple(text.split("=", 1))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sil.plants.robot_can",
                                 description="The robot plant (SPEC 2 world) as a CAN FD process "
                                 "answering navctl-node --mode plan --transport can.")
    ap.add_argument("scenario", help="scenario JSON file (the world)")
    ap.add_argument("--ifname", default="vcan0")
    ap.add_argument("--set", action="append", default=[], type=_set_pair, metavar="NAME=VALUE")
    ap.add_argument("--sense-radius", type=float, default=None)
    ap.add_argument("--experiment-id", default="")
    ap.add_argument("--step-us", type=int, default=1000)
    ap.add_argument("--log", default=None, help="candump -L log of the plant's frames")
    ap.add_argument("--timeout-ms", type=int, default=10000)
    ap.add_argument("--start-timeout-ms", type=int, default=30000)
    ap.add_argument("--ready-file", default=None)
    try:
        args = ap.parse_args(argv)
        scn = scenario_mod.load(args.scenario, None, dict(args.set))
        radius = scn.planner["Po"] if args.sense_radius is None else args.sense_radius
        if not (math.isfinite(radius) and radius > 0) or args.step_us < 1:
            raise ValueError("--sense-radius must be > 0 and finite, --step-us >= 1")
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    except (ValueError, scenario_mod.ScenarioError) as exc:
        sys.stderr.write(f"robot plant (CAN): {exc}\n")
        return 2
    try:
        bus = cb.CanBus(args.ifname, args.log)
    except Exception as exc:  # noqa: BLE001 - python-can raises several types
        sys.stderr.write(f"robot plant (CAN): cannot open {args.ifname}: {exc}\n")
        return 5
    code, proc = serve_can("robot plant (CAN)", bus, lambda: RobotCanPlant(
        bus, cb.Codec(), Robot(scn, radius), args.experiment_id, args.step_us), args)
    write_exit("robot plant (CAN)", code, proc.counts)
    return code


if __name__ == "__main__":
    sys.exit(main())
