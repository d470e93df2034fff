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
from sil.plants._process import realism_of, realism_options, serve_can, write_exit
from sil.plants.can_codec import CanCodec
from sil.plants.mecanum import MECANUM_REALISM_HELP, MecanumPhysics, name_value_pair, plant_params
from sil.plants.server import Server
from sil.transport import can_bus as cb


def MecanumCanPlant(bus, codec: cb.Codec, scn, params: dict, radius: float, K: int, laps: int,
                    experiment_id: str = "", realism=None) -> Server:
    """The mecanum plant served over CAN FD (a CanBus-like bus: send(id, data)); the clock
    advances on every phase-2 state, as over LCM."""
    return Server(MecanumPhysics(scn, params, radius, K, laps, experiment_id, realism),
                  CanCodec(bus, codec), bus, first_sample=False)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sil.plants.mecanum_can",
                                 description="The mecanum robot plant (sil/plants/mecanum.py) as "
                                 "a CAN FD process answering navctl-node --mode navigate "
                                 "--transport can.")
    ap.add_argument("scenario", help="scenario JSON file (the map; 2D)")
    ap.add_argument("--ifname", default="vcan0")
    ap.add_argument("--can-profile", dest="can_profile", choices=["fd", "classic"], default="fd",
                    help="fd (default: CAN FD frames) or classic (8-byte parts, "
                         "sil/transport/can_classic.py)")
    ap.add_argument("--set", action="append", default=[], type=name_value_pair, metavar="NAME=VALUE")
    ap.add_argument("--param", action="append", default=[], type=name_value_pair, metavar="NAME=VALUE")
    ap.add_argument("--sense-radius", type=float, default=None)
    ap.add_argument("--K", type=int, default=200)
    ap.add_argument("--laps", type=int, default=20)
    ap.add_argument("--experiment-id", default="")
    ap.add_argument("--log", default=None, help="candump -L log of the plant's frames")
    ap.add_argument("--timeout-ms", type=int, default=10000)
    ap.add_argument("--start-timeout-ms", type=int, default=30000)
    ap.add_argument("--ready-file", default=None)
    realism_options(ap, *MECANUM_REALISM_HELP)
    try:
        args = ap.parse_args(argv)
        realism_of(args)  # (checks the values; the run gets its own generator)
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
        bus = cb.CanBus(args.ifname, args.log, profile=args.can_profile)
    except Exception as exc:  # noqa: BLE001 - python-can raises several types
        sys.stderr.write(f"mecanum plant (CAN): cannot open {args.ifname}: {exc}\n")
        return 5
    code, proc = serve_can("mecanum plant (CAN)", bus, lambda: MecanumCanPlant(
        bus, cb.Codec(), scn, params, radius, args.K, args.laps, args.experiment_id,
        realism_of(args)), args)
    write_exit("mecanum plant (CAN)", code, proc.counts)
    return code


if __name__ == "__main__":
    sys.exit(main())
