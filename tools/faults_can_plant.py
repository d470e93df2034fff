"""The CAN tracking plant (sil.plants.tracking_can, unchanged) with the fault options of the LCM
plant, for tools/faults.py inside the CAN VM:

    python tools/faults_can_plant.py [--drop-prob P --drop-seed S] [--corrupt-every N
        --corrupt-bytes OFF[:MASK],...] [--reorder-every N] [--duplicate-every N]
        [--nan-at N:K] [--fault-log FILE]  TRACKING_CAN_OPTIONS...

The answer faults are sil.transport.faults.AnswerFaults (the same code as the LCM plant's
--drop-prob etc.); --duplicate-every N sends every N-th answer twice and then the answer three
before it (a duplicate and a stale sequence number, as tests/sil/fault_inject.py does on LCM);
--nan-at N:K makes the state of iteration N, step K carry y = NaN. Everything else is passed
to sil.plants.tracking_can, whose CanPlant is replaced by a subclass that routes its replies
through the faults and, after STOP, keeps answering re-sent requests for 1 s of quiet.
"""
import argparse
import sys
import time


from sil.plants import tracking_can
from sil.plants.server import Server
from sil.transport.faults import AnswerFaults, parse_corrupt_bytes, parse_nan_at


def _parser():
    ap = argparse.ArgumentParser(prog="tools/faults_can_plant.py", add_help=False)
    ap.add_argument("--drop-prob", type=float, default=0.0)
    ap.add_argument("--drop-seed", type=int, default=0)
    ap.add_argument("--corrupt-every", type=int, default=0)
    ap.add_argument("--corrupt-bytes", default="-1")
    ap.add_argument("--reorder-every", type=int, default=0)
    ap.add_argument("--duplicate-every", type=int, default=0)
    ap.add_argument("--nan-at", default=None)
    ap.add_argument("--fault-log", default=None)
    return ap


def make_plant_class(faults: AnswerFaults):
    """tracking_can.CanPlant with its answers through faults (the server's hook; NaN states
    from faults.nan_at) and, after STOP, re-sent requests answered for faults.linger_s of
    quiet."""
    base = tracking_can.CanPlant

    class LingeringServer(Server):
        def __init__(self, *a, **kw):
            self._stopped_at = None
            self._last_frame = time.monotonic()
            super().__init__(*a, **kw)
            self.faults = faults

        # `stopped` turns true only after linger_s without a frame once STOP was answered
        @property
        def stopped(self):
            if self._stopped_at is None:
                return False
            return time.monotonic() - self._last_frame >= faults.linger_s

        @stopped.setter
        def stopped(self, value):
            self._stopped_at = time.monotonic() if value else None

        def on_frame(self, frame_id, data):
            self._last_frame = time.monotonic()
            super().on_frame(frame_id, data)

    def plant(*a, **kw):
        return base(*a, server=LingeringServer, **kw)
    return plant


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    ours, rest = _parser().parse_known_args(argv)
    try:
        faults = AnswerFaults(ours.drop_prob, ours.drop_seed, ours.corrupt_every,
                              parse_corrupt_bytes(ours.corrupt_bytes), ours.reorder_every,
                              ours.fault_log, ours.duplicate_every, parse_nan_at(ours.nan_at))
    except ValueError as exc:
        sys.stderr.write(f"faults_can_plant: {exc}\n")
        return 2
    tracking_can.CanPlant = make_plant_class(faults)
    try:
        code = tracking_can.main(rest)
    finally:
        sys.stderr.write("faults_can_plant: " + " ".join(f"{k} {v}" for k, v in faults.counts.items())
                         + "\n")
        faults.close()
    return code


if __name__ == "__main__":
    sys.exit(main())
