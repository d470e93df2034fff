"""The SPEC 2.3 tracking plant as a CAN FD process answering navctl-node over SocketCAN
(`python -m sil.plants.tracking_can --ifname vcan0 ...`; python-can, fd=True, and cantools).

Arithmetic: sil.plants.tracking (TrackingPlant, yd_next: `math`, SPEC's order), the same bits
as the C twin and the LCM plant. Protocol: the same as the LCM plant (sil/plants/tracking.py):
each request is answered once with its seq; a request whose seq was just answered gets the
stored reply again (never a second step); older seqs are ignored; START is answered with the
plant's configuration hash. Frames failing their checks (length, CRC, range) are counted and
dropped. Exit: 0 stopped by the node, 2 bad option, 4 node lost, 5 transport error, 6 mismatch.
"""
from __future__ import annotations

import argparse
import sys

from sil.plants._process import realism_of, realism_options, serve_can, write_exit
from sil.plants.can_codec import CanCodec
from sil.plants.server import Server
from sil.plants import family
from sil.plants.tracking import TrackingPlant, physics, plant_and_family
from sil.transport import can_bus as cb


def CanPlant(bus, codec: cb.Codec, plant: TrackingPlant, K: int, iterations: int,
             experiment_id: str = "", step_us: int = 1000, server=Server, fam: dict = None,
             realism=None) -> Server:
    """The tracking plant served over CAN FD (a CanBus-like bus: send(id, data), recv(t));
    plant "mimo2" / "mimo2-book": SPEC 6.9's 2 x 2 plant on TrackCmdM / TrackStateM; fam: the
    MFAC family's options (hashed; sil/plants/family.py); realism: its seeded realism options
    (sil.plants.rng.Realism, a fresh one per run; default off), the same draws as over LCM."""
    return server(physics(plant, K, iterations, experiment_id, step_us, realism, fam),
                  CanCodec(bus, codec), bus)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sil.plants.tracking_can",
                                 description="The SPEC 2.3 tracking plant as a CAN FD process "
                                 "answering navctl-node over SocketCAN.")
    ap.add_argument("--ifname", default="vcan0", help="CAN FD interface (default vcan0)")
    ap.add_argument("--can-profile", dest="can_profile", choices=["fd", "classic"], default="fd",
                    help="fd (default: CAN FD frames) or classic (8-byte parts, "
                         "sil/transport/can_classic.py)")
    ap.add_argument("--a-k", default="paper", help="paper|hou|zero|const:V (default paper)")
    ap.add_argument("--plant", default="paper", choices=["paper", "script", "mimo2", "mimo2-book"])
    family.add_options(ap)
    ap.add_argument("--K", type=int, default=500)
    ap.add_argument("--iterations", type=int, default=100)
    ap.add_argument("--experiment-id", default="")
    ap.add_argument("--step-us", type=int, default=1000, help="simulated time per step, us")
    ap.add_argument("--log", default=None, help="candump -L log of the plant's frames")
    ap.add_argument("--timeout-ms", type=int, default=10000, help="node lost after this long")
    ap.add_argument("--start-timeout-ms", type=int, default=30000)
    ap.add_argument("--ready-file", default=None, help="created once the bus is open")
    ap.add_argument("--runs", type=int, default=1,
                    help="serve this many node runs in a row (same K and iterations; each starts "
                    "afresh with its own START), default 1")
    realism_options(ap, "the node receives y + SIGMA * gaussian (default 0: off)",
                    "the plant steps with u + SIGMA * gaussian (default off)",
                    "y[1] = SIGMA * gaussian each iteration (default off)",
                    "a(k) + SIGMA * gaussian, drawn per iteration (default off)")
    try:
        args = ap.parse_args(argv)
        plant, fam = plant_and_family(args)
        if isinstance(plant, str) and realism_of(args).active():
            raise ValueError("the realism options apply to the SPEC 2.3 plant only")
        if args.K < 2 or args.iterations < 1 or args.step_us < 1 or args.runs < 1:
            raise ValueError("K >= 2, iterations >= 1, step-us >= 1, runs >= 1")
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    except ValueError as exc:
        sys.stderr.write(f"tracking plant (CAN): {exc}\n")
        return 2
    try:
        bus = cb.CanBus(args.ifname, args.log, profile=args.can_profile)
    except Exception as exc:  # python-can raises several types for a missing interface
        sys.stderr.write(f"tracking plant (CAN): cannot open {args.ifname}: {exc}\n")
        return 5
    codec = cb.Codec()

    def new_run():
        return CanPlant(bus, codec, plant, args.K, args.iterations, args.experiment_id,
                        args.step_us, fam=fam, realism=realism_of(args))
    code, proc = serve_can("tracking plant (CAN)", bus, new_run, args, args.runs)
    c = dict(proc.counts, **{f"bus_{k}": v for k, v in bus.stats.items()}, **bus.seg_stats())
    write_exit("tracking plant (CAN)", code, c)
    return code


if __name__ == "__main__":
    sys.exit(main())
