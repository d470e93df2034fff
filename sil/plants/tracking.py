"""The SPEC 2.3 tracking plant and reference, and the plant process that answers navctl-node
over LCM (`python -m sil.plants.tracking --help`).

Arithmetic: `math` (libm) and plain float operations in SPEC's order, exactly as the C twin
sil/plants/tracking_plant.c, so both give the same bits; numpy only holds arrays.
Protocol (the same as sil/plants/lcm/tracking_plant_lcm.c): each request is answered once with
the request's seq; a request whose seq was just answered gets the stored reply again (the plant
never steps twice); older seqs are ignored; START is answered with the plant's configuration
hash. Exit: 0 stopped by the node, 2 bad option, 4 node lost, 5 transport error, 6 mismatch.
"""
import argparse
import math
import random
import re
import sys
import time

import numpy as np

from sil.plants._process import LcmLockstep, lcm_open, serve_lcm, write_exit
from sil.transport import lcm_bus as lb

PI = 3.14159265358979323846  # the same double as the C twin's PLANT_PI
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")


def round_half_away(x: float) -> float:
    """C's round(): halves away from zero (Python's round() rounds halves to even)."""
    if x < 0.0:
        return -round_half_away(-x)
    f = float(math.floor(x))
    return f + 1.0 if x - f >= 0.5 else f


class TrackingPlant:
    """SPEC 2.3: y[k+1] from y[k] and u[k]; a(k) options paper|hou|zero|const:V; second
    regime paper|script."""

    def __init__(self, a_k: str = "paper", model: str = "paper"):
        self.a_k, self.a_const = parse_ak(a_k)
        if model not in ("paper", "script"):
            raise ValueError(f"invalid plant model {model!r} (paper|script)")
        self.model = model

    def a(self, k: int) -> float:
        r = round_half_away(k / 500.0)
        if self.a_k == "paper":
            return 0.1 * r
        if self.a_k == "hou":
            return 1.0 + r
        if self.a_k == "const":
            return self.a_const
        return 0.0

    def step(self, k: int, y: float, u: float) -> float:
        """y[k+1] (IEEE double; overflow gives inf / nan as in C, never an exception)."""
        if k < 250:
            c = u + self.a(k) * _sin(y)
            return _div(y * u, 1.0 + y * y) + c * c * c
        if self.model == "script":
            return _div(y * (u * u * u), 1.0 + y * y) + u * u * u
        c = u
        return _div(y * u, 1.0 + y * y) + c * c * c


def yd_next(k: int) -> float:
    """Reference yd[k+1] for step k (SPEC 2.3)."""
    if k < 250:
        m = int(round_half_away(k / 100.0))
        return 0.5 if m % 2 == 0 else -0.5
    return 0.5 * math.sin(k * PI / 100.0) + 0.3 * math.cos(k * PI / 50.0)


def _sin(x: float) -> float:
    return math.sin(x) if math.isfinite(x) else math.nan


def _div(a: float, b: float) -> float:
    """a / b with C semantics for the cases Python raises on (b is never 0 here: 1 + y*y)."""
    try:
        return a / b
    except ZeroDivisionError:
        return math.copysign(math.inf, a) if a != 0.0 and not math.isnan(a) else math.nan


def parse_ak(s: str):
    """("paper"|"hou"|"zero"|"const", V) from "paper|hou|zero|const:V"; ValueError if malformed."""
    if s in ("paper", "hou", "zero"):
        return s, 0.0
    if s.startswith("const:") and _NUMBER.match(s[6:]):
        v = float(s[6:])
        if math.isfinite(v):
            return "const", v
    raise ValueError(f"invalid a(k) {s!r} (paper|hou|zero|const:V)")


# ------------------------------------------------------------------ answer faults (tests)
class AnswerFaults:
    """Fault injection on the plant's outgoing answers (tools/faults.py, tests), transport-blind:
    `send(publish, reply, seq)` stands for `publish(*reply)`, reply = (channel or frame id, bytes).

    - drop_prob P, drop_seed S: each transmission (first or re-sent) of the answer to seq is
      dropped when a draw seeded by (S, seq, attempt) is below P: the same seed drops the same
      transmissions whatever the timing.
    - corrupt_every N, corrupt_bytes [(offset, xor mask), ...]: the first transmission of every
      N-th answer goes out with those bytes flipped (its re-sent copy is intact).
    - reorder_every N: the first transmission of every N-th answer is held back and delivered
      right after the next answer (an answer arriving after a later one, a stale copy).
    Each fault is written to fault_log (JSON lines: t_us wall clock, fault, seq, attempt).
    After STOP the plant keeps answering re-sent requests for linger_s of quiet (a dropped
    STOP acknowledgement would otherwise leave the node waiting)."""

    linger_s = 1.0

    def __init__(self, drop_prob: float = 0.0, drop_seed: int = 0, corrupt_every: int = 0,
                 corrupt_bytes=(), reorder_every: int = 0, fault_log=None):
        if not 0.0 <= drop_prob <= 1.0:
            raise ValueError(f"invalid --drop-prob {drop_prob!r} (0..1)")
        if corrupt_every < 0 or reorder_every < 0:
            raise ValueError("--corrupt-every and --reorder-every are >= 0")
        self.drop_prob, self.drop_seed = drop_prob, drop_seed
        self.corrupt_every, self.corrupt_bytes = corrupt_every, list(corrupt_bytes)
        self.reorder_every = reorder_every
        self.log = open(fault_log, "w", buffering=1) if fault_log else None
        self.seq = None
        self.attempt = 0
        self.answers = 0
        self.held = None  # (seq, reply)
        self.counts = dict(dropped=0, corrupted=0, held=0)

    def active(self) -> bool:
        return self.drop_prob > 0.0 or self.corrupt_every > 0 or self.reorder_every > 0

    def _note(self, fault: str, seq: int, attempt: int) -> None:
        if self.log is not None:
            self.log.write(f'{{"t_us": {int(time.time() * 1e6)}, "fault": "{fault}", '
                           f'"seq": {seq}, "attempt": {attempt}}}\n')

    def _dropped(self, seq: int, attempt: int) -> bool:
        if self.drop_prob <= 0.0:
            return False
        return random.Random((self.drop_seed << 40) ^ (seq << 8) ^ attempt).random() < self.drop_prob

    def send(self, publish, reply, seq: int) -> None:
        if seq != self.seq:
            self.seq, self.attempt = seq, 0
            self.answers += 1
        attempt = self.attempt
        self.attempt += 1
        first = attempt == 0
        if self._dropped(seq, attempt):
            self.counts["dropped"] += 1
            self._note("drop", seq, attempt)
            return
        if first and self.corrupt_every and self.answers % self.corrupt_every == 0:
            data = bytearray(reply[1])
            for off, mask in self.corrupt_bytes:
                data[off % len(data)] ^= mask
            self.counts["corrupted"] += 1
            self._note("corrupt", seq, attempt)
            publish(reply[0], bytes(data))
            return
        if first and self.reorder_every and self.answers % self.reorder_every == 0 and self.held is None:
            self.held = (seq, reply)
            self.counts["held"] += 1
            self._note("hold", seq, attempt)
            return
        publish(*reply)
        if self.held is not None and self.held[0] != seq:
            self._note("release", self.held[0], 0)
            publish(*self.held[1])
            self.held = None

    def close(self) -> None:
        if self.log is not None:
            self.log.close()
            self.log = None


def parse_corrupt_bytes(text: str):
    """[(offset, mask)] from "OFF[:MASK],..." (mask default 0xFF; offsets may be negative)."""
    out = []
    try:
        for part in text.split(","):
            off, _, mask = part.partition(":")
            m = int(mask, 0) if mask else 0xFF
            if not 1 <= m <= 0xFF:
                raise ValueError
            out.append((int(off, 0), m))
    except ValueError:
        raise ValueError(f"invalid --corrupt-bytes {text!r} (OFF[:MASK],...; mask 1..0xff)") from None
    return out


def parse_nan_at(text):
    """(N, K) from "N:K" (both >= 1), None for None; ValueError if malformed."""
    if text is None:
        return None
    try:
        nan_at = tuple(int(x) for x in text.split(":"))
    except ValueError:
        nan_at = ()
    if len(nan_at) != 2 or min(nan_at) < 1:
        raise ValueError(f"invalid --nan-at {text!r} (N:K, both >= 1)")
    return nan_at


# ------------------------------------------------------------------ the plant process
class PlantProcess(LcmLockstep):
    """The protocol side of the plant (transport: sil.transport.lcm_bus.Bus)."""

    nan_at = None  # fault injection for tests: (n, k) whose state carries y = NaN
    faults = None  # fault injection on the answers (AnswerFaults), tools/faults.py and tests

    def __init__(self, bus, msgs, plant: TrackingPlant, K: int, iterations: int,
                 experiment_id: str, step_us: int):
        self.lb, self.bus, self.m, self.plant = lb, bus, msgs, plant
        self.K = K
        self.text = lb.track_config_text(K, iterations, experiment_id)
        self.hash = lb.fnv1a64(self.text)
        self.step_us = step_us
        # yd[k+1] for k = 1..K+1, computed once with math (numpy only stores it)
        self.yd = np.zeros(K + 3)
        for k in range(1, K + 3):
            self.yd[k] = yd_next(k)
        self._init_lockstep()  # reply: (channel, bytes)
        self.n = self.k = 0
        self.y = 0.0
        self.counts = dict(rx=0, tx=0, duplicates=0, stale=0, unexpected=0, malformed=0)
        self._run_size = len(msgs.run_control_t().encode())
        self._cmd_size = len(msgs.tracker_command_t().encode())
        bus.subscribe(lb.CH_RUN_NODE, self.on_run)
        bus.subscribe(lb.CH_TRACK_CMD, self.on_cmd)

    def _yd(self, k: int) -> float:
        return float(self.yd[k]) if k < len(self.yd) else yd_next(k)

    def _send_reply(self):
        if self.faults is not None:
            self.faults.send(self.bus.publish, self.reply, self.last_seq)
        else:
            self.bus.publish(*self.reply)
        self.counts["tx"] += 1

    def _ack(self, seq: int, code: int):
        return super()._ack(seq, code, self.n, self.K)

    def _state(self, seq: int):
        s = self.m.tracker_state_t()
        s.seq = self.lb.to_i32(seq)
        s.t_us = self.t_us
        s.iteration = self.n
        s.k = self.k
        s.y = self.y
        s.yd = self._yd(self.k)
        return s

    def on_run(self, channel, data):
        R = self.m.run_control_t
        r = self._request(data, R, self._run_size)
        if r is None:
            return
        seq = r.seq & 0xFFFFFFFF
        if r.kind == R.START:
            self._check_hash(r.config_hash & 0xFFFFFFFFFFFFFFFF, "tracking plant",
                             ". Node and plant must be started with the same K, iterations and "
                             "experiment id. Stopping.")
            reply = self._ack(seq, R.CODE_MISMATCH if self.mismatch else R.CODE_OK)
            self._commit(seq, self.lb.CH_RUN_PLANT, reply)
        elif r.kind == R.BEGIN_ITERATION:
            if not self.started or r.iteration < 1:
                self.counts["unexpected"] += 1
                return
            self.n, self.k, self.y = r.iteration, 1, 0.0  # y[1] = 0 every iteration
            self._advance_clock()
            self._commit(seq, self.lb.CH_TRACK_STATE, self._state(seq))
        elif r.kind == R.END_ITERATION:
            if not self.started:
                self.counts["unexpected"] += 1
                return
            self._commit(seq, self.lb.CH_RUN_PLANT, self._ack(seq, R.CODE_OK))
        elif r.kind == R.STOP:
            code = R.CODE_MISMATCH if self.mismatch else R.CODE_OK
            self._commit(seq, self.lb.CH_RUN_PLANT, self._ack(seq, code))
            self.stopped = True
        else:
            self.counts["unexpected"] += 1

    def on_cmd(self, channel, data):
        c = self._request(data, self.m.tracker_command_t, self._cmd_size)
        if c is None:
            return
        seq = c.seq & 0xFFFFFFFF
        if not self.started or c.iteration != self.n or c.k != self.k or c.k < 1:
            self.counts["unexpected"] += 1
            return
        self.y = self.plant.step(self.k, self.y, c.u)
        self.k += 1
        if self.nan_at == (self.n, self.k):
            self.y = math.nan
        self._advance_clock()
        self._commit(seq, self.lb.CH_TRACK_STATE, self._state(seq))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sil.plants.tracking",
                                 description="The SPEC 2.3 tracking plant as an LCM process "
                                 "answering navctl-node (run it inside a private network namespace).")
    ap.add_argument("--a-k", default="paper", help="paper|hou|zero|const:V (default paper)")
    ap.add_argument("--plant", default="paper", choices=["paper", "script"])
    ap.add_argument("--K", type=int, default=500)
    ap.add_argument("--iterations", type=int, default=100)
    ap.add_argument("--experiment-id", default="")
    ap.add_argument("--step-us", type=int, default=1000, help="simulated time per step, us")
    ap.add_argument("--lcm-url", default=None)
    ap.add_argument("--log", default=None, help="the plant's own LCM event log")
    ap.add_argument("--timeout-ms", type=int, default=10000, help="node lost after this long")
    ap.add_argument("--start-timeout-ms", type=int, default=30000)
    ap.add_argument("--ready-file", default=None, help="created once subscribed (a launcher waits for it)")
    ap.add_argument("--bin", default=None, help="host programs' folder (finds the generated types)")
    ap.add_argument("--nan-at", default=None, metavar="N:K",
                    help="fault injection (tests): the state of iteration N, step K carries y = NaN")
    ap.add_argument("--drop-prob", type=float, default=0.0, metavar="P",
                    help="fault injection: drop each answer transmission with probability P, "
                    "deterministically for a given --drop-seed (the node must re-send)")
    ap.add_argument("--drop-seed", type=int, default=0, metavar="S", help="seed of --drop-prob")
    ap.add_argument("--corrupt-every", type=int, default=0, metavar="N",
                    help="fault injection: the first copy of every N-th answer has bytes flipped")
    ap.add_argument("--corrupt-bytes", default="-1", metavar="OFF[:MASK],...",
                    help="byte offsets (negative: from the end) and xor masks of --corrupt-every "
                    "(default -1:0xff)")
    ap.add_argument("--reorder-every", type=int, default=0, metavar="N",
                    help="fault injection: the first copy of every N-th answer is delivered after "
                    "the next answer")
    ap.add_argument("--fault-log", default=None, metavar="FILE",
                    help="JSON lines: the time, kind and seq of every injected fault")
    try:
        args = ap.parse_args(argv)
        plant = TrackingPlant(args.a_k, args.plant)
        nan_at = parse_nan_at(args.nan_at)
        if args.K < 2 or args.iterations < 1 or args.step_us < 1:
            raise ValueError("K >= 2, iterations >= 1, step-us >= 1")
        faults = AnswerFaults(args.drop_prob, args.drop_seed, args.corrupt_every,
                              parse_corrupt_bytes(args.corrupt_bytes), args.reorder_every,
                              args.fault_log)
        if not faults.active():
            faults.close()
            faults = None
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    except ValueError as exc:
        sys.stderr.write(f"tracking plant: {exc}\n")
        return 2
    opened = lcm_open("tracking plant", args, "track")
    if isinstance(opened, int):
        return opened
    msgs, bus = opened
    proc = PlantProcess(bus, msgs, plant, args.K, args.iterations, args.experiment_id, args.step_us)
    proc.nan_at = nan_at
    proc.faults = faults
    try:
        code = serve_lcm("tracking plant", proc, bus, args,
                         linger_s=faults.linger_s if faults is not None else None)
    finally:
        if faults is not None:
            faults.close()
    write_exit("tracking plant", code, dict(proc.counts, **(faults.counts if faults is not None else {})))
    return code


if __name__ == "__main__":
    sys.exit(main())
