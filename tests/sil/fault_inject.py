"""Test helper run inside a SIL namespace: re-publishes the plant's answers as duplicates and as
stale messages (the node must count and ignore both).

    python tests/sil/fault_inject.py echo READY_FILE EVERY BACK

Every EVERY-th answer on the node's input channels is published again at once (a duplicate of
the answer just accepted) together with the answer BACK answers earlier (a stale sequence
number). Ends on SIGTERM or after 5 s without traffic; prints its counts on stderr.
"""
import pathlib
import signal
import sys
import time

from sil.transport import lcm_bus, netns
from sil.transport.faults import AnswerFaults


def echo(ready: str, every: int, back: int) -> int:
    if [n for n in netns.interfaces() if n != "lo"]:
        sys.stderr.write("fault_inject: refusing outside a private network namespace\n")
        return 5
    bus = lcm_bus.Bus(lcm_bus.DEFAULT_URL, None)
    seen = set()
    faults = AnswerFaults(duplicate_every=every)  # the shared fault wrapper, its copies only
    faults.stale_back = back
    counts = {"answers": 0, "duplicates": 0, "stale": 0}
    last = [time.monotonic()]

    def on_answer(ch, data):
        key = (ch, bytes(data))
        if key in seen:  # our own re-publication (or a plant re-send): leave it
            return
        seen.add(key)
        last[0] = time.monotonic()
        counts["answers"] += 1
        duplicated, stale = faults.echo(bus.publish, key)
        counts["duplicates"] += duplicated
        counts["stale"] += stale

    for ch in (lcm_bus.CH_TRACK_STATE, lcm_bus.CH_RUN_PLANT):
        bus.subscribe(ch, on_answer)

    def _stop(_sig, _frame):
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, _stop)
    pathlib.Path(ready).touch()
    try:
        while time.monotonic() - last[0] < 5.0:
            bus.handle_timeout(100)
    except KeyboardInterrupt:
        pass
    sys.stderr.write("fault_inject: " + " ".join(f"{k} {v}" for k, v in counts.items()) + "\n")
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[1] == "echo":
        sys.exit(echo(sys.argv[2], int(sys.argv[3]), int(sys.argv[4])))
    sys.stderr.write(__doc__)
    sys.exit(2)
