"""One lockstep plant server for every physics and transport (sil/plants/tracking.py, robot.py,
mecanum.py are only their physics; LcmCodec and CanCodec are the transports).

A physics supplies: `who`, `advice`, `text` and `hash` (its configuration), `step_us`,
`requests` (the command names it answers), `counts` (its own counters, after the common ones),
`reset(seq, iteration, clock) -> state`, `answer(name, fields, clock) -> state or None`
(None: unexpected), `ack_info() -> (iteration, K)`. A state is (message name, fields); the
clock is the server (`clock.tick()` advances the simulated time: not on the first sample,
`clock.t_us`).

The server keeps the request/reply rules once: each request is answered once with its seq; a
request whose seq was just answered gets the stored reply again (every frame of it; the
physics never steps twice); older seqs are ignored; START is answered with the plant's
configuration hash (a mismatch is written to stderr with the physics' advice); BEGIN_ITERATION,
END_ITERATION, STOP. Replies go out through the fault-injecting wrapper when one is set
(`faults`: sil.transport.faults.AnswerFaults).

A codec turns transport input into (name, fields) with the seq rules' inputs (counting rx,
malformed, and whatever it only counts) and a state into the transport's reply frames:
LcmCodec here (sil.transport.lcm_bus.Bus: channel, bytes), CanCodec in sil/plants/can_codec.py
(sil.transport.can_bus: frame id, payload; a profile per physics names the frames it only
counts; kept apart so that an LCM plant does not load cantools).
"""
import math
import sys

from sil.transport import lcm_bus as lb
from sil.transport import lcm_codec
from sil.transport.lcm_bus import seq_lt

START, ACK, BEGIN_ITERATION, END_ITERATION, STOP = 1, 2, 3, 4, 5  # run_control_t's kinds
CODE_OK, CODE_MISMATCH = 0, 6
SOURCE_CAPACITY = 256  # APF_SOURCE_CAPACITY


class Server:
    """The lockstep server of one physics over one codec (module text)."""

    faults = None  # sil.transport.faults.AnswerFaults on the answers, or None

    def __init__(self, physics, codec, bus, first_sample: bool = True):
        self.physics, self.codec, self.bus = physics, codec, bus
        self.who = physics.who + codec.suffix
        self.hash, self.text, self.step_us = physics.hash, physics.text, physics.step_us
        self.have_last = False
        self.last_seq = 0
        self.reply = []
        self.started = self.mismatch = self.stopped = False
        self.t_us = 0
        self.first_sample = first_sample
        self.counts = dict(rx=0, tx=0, duplicates=0, stale=0, unexpected=0, malformed=0)
        self.counts.update(codec.extra_counts(physics))
        self.counts.update(physics.counts)
        physics.counts = self.counts
        codec.attach(self)

    # ------------------------------------------------------------ the clock
    def tick(self) -> None:
        if self.first_sample:
            self.first_sample = False
        else:
            self.t_us += self.step_us

    # ------------------------------------------------------------ requests
    def request(self, name: str, f: dict) -> None:
        """One decoded request (the codec counted it): the seq rules, then run control or the
        physics' answer."""
        seq = f["seq"]
        if self.have_last and seq == self.last_seq:
            self.counts["duplicates"] += 1
            self._send_reply()
            return
        if self.have_last and not seq_lt(self.last_seq, seq):
            self.counts["stale"] += 1
            return
        if name == "RunNode":
            self._run_control(f["kind"], seq, f["iteration"], f["config_hash"])
            return
        state = self.physics.answer(name, f, self) if self.started else None
        if state is None:
            self.counts["unexpected"] += 1
            return
        self._commit(seq, state, True)

    def _run_control(self, kind: int, seq: int, iteration: int, config_hash: int) -> None:
        code = CODE_MISMATCH if self.mismatch else CODE_OK
        if kind == START:
            if config_hash != self.hash:
                self.mismatch = True
                sys.stderr.write(f"{self.who}: configuration mismatch: node hash {config_hash:016x}, "
                                 f"plant hash {self.hash:016x}; the plant hashed \"{self.text}\""
                                 f"{self.physics.advice}\n")
            self.started = not self.mismatch
            self._ack(seq, CODE_MISMATCH if self.mismatch else CODE_OK)
        elif kind == BEGIN_ITERATION:
            if not self.started or iteration < 1:
                self.counts["unexpected"] += 1
                return
            self._commit(seq, self.physics.reset(seq, iteration, self), False)
        elif kind == END_ITERATION:
            if getattr(self.physics, "end_needs_start", True) and not self.started:
                self.counts["unexpected"] += 1
                return
            self._ack(seq, code)
        elif kind == STOP:
            self._ack(seq, code)
            self.stopped = True
        else:
            self.counts["unexpected"] += 1

    # ------------------------------------------------------------ replies
    def _ack(self, seq: int, code: int) -> None:
        iteration, K = self.physics.ack_info()
        self._commit(seq, ("RunPlant", dict(seq=seq, t_us=self.t_us, kind=ACK, config_hash=self.hash,
                                            iteration=iteration, K=K, code=code)))

    def _commit(self, seq: int, state, stepped: bool = False) -> None:
        """Stores the reply of seq (state: (name, fields); stepped: the physics answered a
        command) and sends it."""
        if self.faults is not None:
            state = self.faults.state(self.physics, state, stepped)
        self.reply = self.codec.encode(*state)
        self.have_last = True
        self.last_seq = seq
        self._send_reply()

    def _send_reply(self) -> None:
        transmit = self.codec.transmit
        for frame in self.reply:
            if self.faults is not None:
                self.faults.send(transmit, frame, self.last_seq)
            else:
                transmit(*frame)
            self.counts["tx"] += 1

    def on_frame(self, frame_id: int, data: bytes) -> None:
        """A received CAN frame (serve_can's input)."""
        self.codec.on_frame(frame_id, data)


# ------------------------------------------------------------------ LCM
class LcmCodec:
    """The LCM transport: requests from their channels (size-checked, decoded by lcm_codec),
    states as one (channel, bytes) each."""

    suffix = ""
    IN = {"RunNode": (lb.CH_RUN_NODE, "run_control_t"),
          "TrackCmd": (lb.CH_TRACK_CMD, "tracker_command_t"),
          "TrackCmdM": (lb.CH_TRACK_CMD_M, "tracker_command_m_t"),
          "PlanCmd": ("NAVCTL_PLAN_CMD", "planner_command_t"),
          "NavCmd": ("NAVCTL_NAV_CMD", "nav_command_t")}
    OUT = {"RunPlant": (lb.CH_RUN_PLANT, "run_control_t"),
           "TrackState": (lb.CH_TRACK_STATE, "tracker_state_t"),
           "TrackStateM": (lb.CH_TRACK_STATE_M, "tracker_state_m_t"),
           "PlanState": ("NAVCTL_PLAN_STATE", "planner_state_t"),
           "NavState": ("NAVCTL_NAV_STATE", "nav_state_t")}

    def __init__(self, bus, msgs):
        self.bus, self.m = bus, msgs

    def extra_counts(self, physics) -> dict:
        return {}

    def attach(self, server) -> None:
        self.server = server
        for name in ("RunNode",) + tuple(server.physics.requests):
            channel, type_name = self.IN[name]
            t = getattr(self.m, type_name)
            size = len(t().encode())
            names = lcm_codec.fields(type_name)
            self.bus.subscribe(channel, self._handler(name, t, size, [n for n, _, _ in names]))

    def _handler(self, name, t, size, names):
        counts, server = self.server.counts, self.server

        def handle(channel, data):
            counts["rx"] += 1
            try:
                if len(data) != size:
                    raise ValueError("wrong size")
                msg = t.decode(data)
            except Exception:  # noqa: BLE001 - anything undecodable is malformed
                counts["malformed"] += 1
                return
            f = {n: getattr(msg, n) for n in names}
            f["seq"] &= 0xFFFFFFFF
            if "config_hash" in f:
                f["config_hash"] &= 0xFFFFFFFFFFFFFFFF
            server.request(name, f)
        return handle

    def transmit(self, channel, data) -> None:
        self.bus.publish(channel, data)

    def encode(self, name: str, f: dict) -> list:
        channel, type_name = self.OUT[name]
        t = getattr(self.m, type_name)
        msg = t()
        for k, v in f.items():
            setattr(msg, k, v)
        msg.seq = lb.to_i32(f["seq"])
        if name == "RunPlant":
            msg.config_hash = lb.to_i64(f["config_hash"])
        elif name == "PlanState":
            src = f["sources"]
            msg.n_sources = len(src)
            src = src[:SOURCE_CAPACITY]
            msg.sources = src + [[0.0, 0.0, 0.0] for _ in range(SOURCE_CAPACITY - len(src))]
            msg.collision = 1 if f["clearance"] < 0 else 0
        elif name == "NavState":
            msg.collision = 1 if f["clearance"] < 0 else 0
        return [(channel, lcm_codec.encoder(t)(msg))]


def finite(values) -> bool:
    return all(math.isfinite(v) for v in values)
