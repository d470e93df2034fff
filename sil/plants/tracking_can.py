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

from sil.plants._process import Lockstep, serve_can, write_exit
from sil.plants.tracking import TrackingPlant, yd_next
from sil.transport import can_bus as cb
# the node protocol's hash, serial numbers and configuration text (the same as navctl-node's)
from sil.transport.lcm_bus import TRACK_CONFIG_TAG, fnv1a64, seq_lt, track_config_text  # noqa: F401


class CanPlant(Lockstep):
    """The protocol side of the plant over a CanBus-like object (send(id, data), recv(t))."""

    who = "tracking plant (CAN)"
    advice = (". Node and plant must be started with the same K, iterations and experiment id. "
              "Stopping.")

    def __init__(self, bus, codec: cb.Codec, plant: TrackingPlant, K: int, iterations: int,
                 experiment_id: str = "", step_us: int = 1000):
        self.bus, self.codec, self.plant = bus, codec, plant
        self.K = K
        self.text = track_config_text(K, iterations, experiment_id)
        self.hash = fnv1a64(self.text)
        self.step_us = step_us
        self.yd = [0.0] * (K + 3)
        for k in range(1, K + 3):
            self.yd[k] = yd_next(k)
        self._init_lockstep()  # reply: (id, payload)
        self.n = self.k = 0
        self.y = 0.0
        self.counts = dict(rx=0, tx=0, duplicates=0, stale=0, unexpected=0, malformed=0,
                           crc_errors=0, unknown_id=0, status=0)

    # ------------------------------------------------------------ replies
    def _transmit(self, frame_id, data):
        self.bus.send(frame_id, data)

    def _commit(self, seq: int, name: str, fields: dict):
        self._store(seq, self.codec.encode(name, fields))

    def _ack(self, seq: int, code: int) -> dict:
        return dict(seq=seq, t_us=self.t_us, kind=cb.ACK, config_hash=self.hash,
                    iteration=self.n, K=self.K, code=code)

    def _begin(self, iteration: int):
        self.n, self.k, self.y = iteration, 1, 0.0  # y[1] = 0 every iteration
        self._advance_clock()

    def _commit_state(self, seq: int):
        self._commit(seq, "TrackState", self._state(seq))

    def _commit_ack(self, seq: int, code: int):
        self._commit(seq, "RunPlant", self._ack(seq, code))

    def _state(self, seq: int) -> dict:
        yd = self.yd[self.k] if self.k < len(self.yd) else yd_next(self.k)
        return dict(seq=seq, t_us=self.t_us, iteration=self.n, k=self.k, y=self.y, yd=yd)

    # ------------------------------------------------------------ input
    def on_frame(self, frame_id: int, data: bytes) -> None:
        """Handles one received frame."""
        if frame_id not in (cb.ID_TRACK_CMD, cb.ID_RUN_NODE, cb.ID_NODE_STATUS):
            self.counts["unknown_id"] += 1
            return
        self.counts["rx"] += 1
        try:
            name, s = self.codec.decode(frame_id, data)
        except cb.FrameError as exc:
            self.counts["crc_errors" if exc.reason == "crc" else "malformed"] += 1
            return
        if name == "NodeStatus":
            self.counts["status"] += 1
            return
        seq = s["seq"]
        if not self._new_request(seq):
            return
        if name == "TrackCmd":
            if not self.started or s["iteration"] != self.n or s["k"] != self.k or s["k"] < 1:
                self.counts["unexpected"] += 1
                return
            self.y = self.plant.step(self.k, self.y, s["u"])
            self.k += 1
            self._advance_clock()
            self._commit_state(seq)
            return
        self._run_control(s["kind"], seq, s["iteration"], s["config_hash"], cb)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sil.plants.tracking_can",
                                 description="The SPEC 2.3 tracking plant as a CAN FD process "
                                 "answering navctl-node over SocketCAN.")
    ap.add_argument("--ifname", default="vcan0", help="CAN FD interface (default vcan0)")
    ap.add_argument("--a-k", default="paper", help="paper|hou|zero|const:V (default paper)")
    ap.add_argument("--plant", default="paper", choices=["paper", "script"])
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
    try:
        args = ap.parse_args(argv)
        plant = TrackingPlant(args.a_k, args.plant)
        if args.K < 2 or args.iterations < 1 or args.step_us < 1 or args.runs < 1:
            raise ValueError("K >= 2, iterations >= 1, step-us >= 1, runs >= 1")
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    except ValueError as exc:
        sys.stderr.write(f"tracking plant (CAN): {exc}\n")
        return 2
    try:
        bus = cb.CanBus(args.ifname, args.log)
    except Exception as exc:  # python-can raises several types for a missing interface
        sys.stderr.write(f"tracking plant (CAN): cannot open {args.ifname}: {exc}\n")
        return 5
    codec = cb.Codec()

    def new_run():
        return CanPlant(bus, codec, plant, args.K, args.iterations, args.experiment_id,
                        args.step_us)
    code, proc = serve_can("tracking plant (CAN)", bus, new_run, args, args.runs)
    c = dict(proc.counts, **{f"bus_{k}": v for k, v in bus.stats.items()})
    write_exit("tracking plant (CAN)", code, c)
    return code


if __name__ == "__main__":
    sys.exit(main())
