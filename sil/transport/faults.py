"""The fault-injecting bus wrapper of the SIL: a plant's answers go out through AnswerFaults
(drop, corrupt, reorder, duplicate + stale), transport-blind (an LCM publish or a CAN send);
the plants' fault options (sil/plants/tracking.py --drop-prob ...), the fault matrix
(tools/faults.py, tools/faults_can_plant.py) and the tests share it. A plant holds only the
hook (sil.plants.server.Server.faults, None in production). Silence and delay (SIGSTOP, a
dead plant) are the fault matrix's (tools/fault_matrix/run.py)."""
import math
import random
import time


class AnswerFaults:
    """Fault injection on a plant's outgoing answers (the plants' fault options, tools/faults.py,
    tests), transport-blind:
    `send(publish, reply, seq)` stands for `publish(*reply)`, reply = (channel or frame id, bytes).

    - drop_prob P, drop_seed S: each transmission (first or re-sent) of the answer to seq is
      dropped when a draw seeded by (S, seq, attempt) is below P: the same seed drops the same
      transmissions whatever the timing.
    - drop_every N: the first transmission of every N-th answer is dropped (its re-sent copy
      goes out).
    - corrupt_every N, corrupt_bytes [(offset, xor mask), ...]: the first transmission of every
      N-th answer goes out with those bytes flipped (its re-sent copy is intact).
    - reorder_every N: the first transmission of every N-th answer is held back and delivered
      right after the next answer (an answer arriving after a later one, a stale copy).
    - duplicate_every N: every N-th answer goes out twice and then the answer stale_back (3)
      before it (a duplicate and a stale sequence number); `echo` does only this, for answers
      another process sent.
    - nan_at (N, K): the tracking state of iteration N, step K carries y = NaN (`state`).
    Each fault is written to fault_log (JSON lines: t_us wall clock, fault, seq, attempt).
    After STOP the plant keeps answering re-sent requests for linger_s of quiet (a dropped
    STOP acknowledgement would otherwise leave the node waiting)."""

    linger_s = 1.0
    stale_back = 3  # the stale copy: the answer this many before

    def __init__(self, drop_prob: float = 0.0, drop_seed: int = 0, corrupt_every: int = 0,
                 corrupt_bytes=(), reorder_every: int = 0, fault_log=None,
                 duplicate_every: int = 0, nan_at=None, nan_mode: str = "state",
                 drop_every: int = 0):
        if not 0.0 <= drop_prob <= 1.0:
            raise ValueError(f"invalid --drop-prob {drop_prob!r} (0..1)")
        if corrupt_every < 0 or reorder_every < 0 or drop_every < 0:
            raise ValueError("--corrupt-every, --reorder-every and --drop-every are >= 0")
        self.drop_every = drop_every
        if duplicate_every < 0:
            raise ValueError("--duplicate-every is >= 0")
        self.duplicate_every = duplicate_every
        self.nan_at, self.nan_mode = nan_at, nan_mode
        self.history = []  # earlier answers (first transmissions), for the stale copies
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
        return (self.drop_prob > 0.0 or self.corrupt_every > 0 or self.reorder_every > 0
                or self.duplicate_every > 0 or self.drop_every > 0)

    def state(self, physics, state, stepped: bool):
        """The state a plant is about to send (name, fields), with y = NaN at nan_at = (n, k):
        nan_mode "state" (any state of n, k; noted in the fault log) or "plant" (the physics'
        output itself after the step to k, so the next steps start from NaN)."""
        name, f = state
        if self.nan_at is None or name != "TrackState" or (f["iteration"], f["k"]) != self.nan_at:
            return state
        if self.nan_mode == "plant":
            if stepped:
                physics.y = f["y"] = math.nan
        else:
            f["y"] = math.nan
            self.note("nan", f["seq"])
        return state

    def note(self, fault: str, seq: int, attempt: int = 0) -> None:
        """Writes one fault to the fault log."""
        if self.log is not None:
            self.log.write(f'{{"t_us": {int(time.time() * 1e6)}, "fault": "{fault}", '
                           f'"seq": {seq}, "attempt": {attempt}}}\n')

    def _dropped(self, seq: int, attempt: int) -> bool:
        if self.drop_every and attempt == 0 and self.answers % self.drop_every == 0:
            return True
        if self.drop_prob <= 0.0:
            return False
        return random.Random((self.drop_seed << 40) ^ (seq << 8) ^ attempt).random() < self.drop_prob

    def send(self, publish, reply, seq: int) -> None:
        """publish(*reply) for the answer to seq, through the faults."""
        first = seq != self.seq
        self._send(publish, reply, seq)
        if first and self.duplicate_every:
            self._duplicate(publish, reply, seq)

    def echo(self, publish, reply, seq: int = 0):
        """The duplicate and stale copies alone, for an answer another process sent (the
        bus-side injector tests/sil/fault_inject.py): (duplicated, stale) sent."""
        self.answers += 1
        return self._duplicate(publish, reply, seq)

    def _duplicate(self, publish, reply, seq: int):
        """Every duplicate_every-th answer again, then the answer stale_back before it."""
        self.history.append(reply)
        del self.history[:-(self.stale_back + 5)]
        if self.answers % self.duplicate_every != 0:
            return False, False
        publish(*reply)
        self.note("duplicate", seq)
        if len(self.history) <= self.stale_back:
            return True, False
        publish(*self.history[-1 - self.stale_back])
        self.note("stale", seq)
        return True, True

    def _send(self, publish, reply, seq: int) -> None:
        if seq != self.seq:
            self.seq, self.attempt = seq, 0
            self.answers += 1
        attempt = self.attempt
        self.attempt += 1
        first = attempt == 0
        if self._dropped(seq, attempt):
            self.counts["dropped"] += 1
            self.note("drop", seq, attempt)
            return
        if first and self.corrupt_every and self.answers % self.corrupt_every == 0:
            data = bytearray(reply[1])
            for off, mask in self.corrupt_bytes:
                data[off % len(data)] ^= mask
            self.counts["corrupted"] += 1
            self.note("corrupt", seq, attempt)
            publish(reply[0], bytes(data))
            return
        if first and self.reorder_every and self.answers % self.reorder_every == 0 and self.held is None:
            self.held = (seq, reply)
            self.counts["held"] += 1
            self.note("hold", seq, attempt)
            return
        publish(*reply)
        if self.held is not None and self.held[0] != seq:
            self.note("release", self.held[0], 0)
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


# ------------------------------------------------------------------ loss faults of experiments
# The message-loss faults an experiment (track, plan, navigate: its "faults" object) or a sweep
# grid ("faults.NAME") selects, applied by the plant process to its answers (AnswerFaults):
# each is recovered by the lockstep protocol (the node re-sends after resend_ms, duplicates and
# stale answers are ignored, a corrupted answer fails its decoding: the LCM fingerprint, the
# CAN FD CRC), so that the results stay bit for bit those of the loss-free run.
LOSS_KEYS = {"drop_every": int, "drop_prob": float, "drop_seed": int, "corrupt_every": int,
             "reorder_every": int, "duplicate_every": int}
LOSS_CORRUPT_BYTES = "0:0x01"  # byte 0: LCM's fingerprint, a CAN FD payload byte under the CRC


def check_loss(faults, where: str = "faults") -> dict:
    """The loss faults of an experiment's "faults" object that are on ({} when none), checked;
    ValueError naming the key otherwise."""
    if faults is None:
        return {}
    if not isinstance(faults, dict):
        raise ValueError(f"{where}: an object of {', '.join(sorted(LOSS_KEYS))}")
    out = {}
    for k, v in faults.items():
        typ = LOSS_KEYS.get(k)
        if typ is None:
            raise ValueError(f"{where}.{k}: unknown fault (known: {', '.join(sorted(LOSS_KEYS))})")
        if isinstance(v, bool) or not isinstance(v, (int, float) if typ is float else int):
            raise ValueError(f"{where}.{k}: must be {'a number' if typ is float else 'an integer'}")
        if k == "drop_prob" and not (math.isfinite(v) and 0.0 <= v <= 1.0):
            raise ValueError(f"{where}.drop_prob: must be in 0..1")
        if k == "drop_seed" and not 0 <= v < 2 ** 24:
            raise ValueError(f"{where}.drop_seed: must be in 0..2^24-1")
        if k.endswith("_every") and not 0 <= v <= 10 ** 9:
            raise ValueError(f"{where}.{k}: must be in 0..1000000000 (0: off)")
        out[k] = float(v) if typ is float else v
    on = {k: v for k, v in out.items() if k != "drop_seed" and v > 0}
    if "drop_prob" in on and "drop_seed" in out:
        on["drop_seed"] = out["drop_seed"]
    return on


def parse_fault_pairs(pairs) -> dict:
    """{name: number} of --fault NAME=VALUE options (values as JSON numbers; check_loss checks
    them); ValueError if one is malformed."""
    import json
    out = {}
    for p in pairs or ():
        k, eq, v = p.partition("=")
        try:
            if not eq:
                raise ValueError
            out[k] = json.loads(v)
        except ValueError:
            raise ValueError(f"--fault wants NAME=NUMBER, not {p!r}") from None
    return out


def loss_argv(faults: dict, seed: int = 0) -> list:
    """A plant process's options of check_loss's faults (drop_seed default: seed, the run's)."""
    argv = []
    if faults.get("drop_prob"):
        argv += ["--drop-prob", repr(faults["drop_prob"]),
                 "--drop-seed", str(faults.get("drop_seed", seed % 2 ** 24))]
    for k in ("drop_every", "corrupt_every", "reorder_every", "duplicate_every"):
        if faults.get(k):
            argv += [f"--{k.replace('_', '-')}", str(faults[k])]
    if faults.get("corrupt_every"):
        argv += ["--corrupt-bytes", LOSS_CORRUPT_BYTES]
    return argv


def loss_faults(faults: dict, seed: int = 0) -> "AnswerFaults":
    """The AnswerFaults of check_loss's faults (a plant served in process: the CAN batch)."""
    return AnswerFaults(faults.get("drop_prob", 0.0), faults.get("drop_seed", seed % 2 ** 24),
                        faults.get("corrupt_every", 0), parse_corrupt_bytes(LOSS_CORRUPT_BYTES),
                        faults.get("reorder_every", 0),
                        duplicate_every=faults.get("duplicate_every", 0),
                        drop_every=faults.get("drop_every", 0))
