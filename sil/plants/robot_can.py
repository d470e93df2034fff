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
import sys

from sil import scenario as scenario_mod
from sil.plants._process import realism_of, realism_options, serve_can, write_exit
from sil.plants.robot import ROBOT_REALISM_HELP, Robot, RobotPhysics, set_pair, world
from sil.plants.can_codec import CanCodec
from sil.plants.server import Server
from sil.transport import can_bus as cb

def RobotCanPlant(bus, codec: cb.Codec, robot: Robot, experiment_id: str = "",
                  step_us: int = 1000, realism=None) -> Server:
    """The robot plant served over CAN FD (a CanBus-like bus: send(id, data)); realism: as
    over LCM (sil/plants/robot.py)."""
    return Server(RobotPhysics(robot, experiment_id, step_us, realism), CanCodec(bus, codec), bus)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sil.plants.robot_can",
                                 description="The robot plant (SPEC 2 world) as a CAN FD process "
                                 "answering navctl-node --mode plan --transport can.")
    ap.add_argument("scenario", help="scenario JSON file (the world)")
    ap.add_argument("--ifname", default="vcan0")
    ap.add_argument("--can-profile", dest="can_profile", choices=["fd", "classic"], default="fd",
                    help="fd (default: CAN FD frames) or classic (8-byte parts, "
                         "sil/transport/can_classic.py)")
    ap.add_argument("--set", action="append", default=[], type=set_pair, metavar="NAME=VALUE")
    ap.add_argument("--sense-radius", type=float, default=None)
    ap.add_argument("--experiment-id", default="")
    ap.add_argument("--step-us", type=int, default=1000)
    ap.add_argument("--log", default=None, help="candump -L log of the plant's frames")
    ap.add_argument("--timeout-ms", type=int, default=10000)
    ap.add_argument("--start-timeout-ms", type=int, default=30000)
    ap.add_argument("--ready-file", default=None)
    realism_options(ap, *ROBOT_REALISM_HELP)
    try:
        args = ap.parse_args(argv)
        scn, radius = world(args)
        realism_of(args)  # (checks the values; the run gets its own generator)
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    except (ValueError, scenario_mod.ScenarioError) as exc:
        sys.stderr.write(f"robot plant (CAN): {exc}\n")
        return 2
    try:
        bus = cb.CanBus(args.ifname, args.log, profile=args.can_profile)
    except Exception as exc:  # noqa: BLE001 - python-can raises several types
        sys.stderr.write(f"robot plant (CAN): cannot open {args.ifname}: {exc}\n")
        return 5
    code, proc = serve_can("robot plant (CAN)", bus, lambda: RobotCanPlant(
        bus, cb.Codec(), Robot(scn, radius), args.experiment_id, args.step_us,
        realism_of(args)), args)
    write_exit("robot plant (CAN)", code, proc.counts)
    return code


if __name__ == "__main__":
    sys.exit(main())
