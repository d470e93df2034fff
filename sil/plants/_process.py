"""The lockstep plant process skeleton that every plant shares (sil/plants/tracking.py, robot.py,
mecanum.py over LCM; tracking_can.py, robot_can.py over CAN FD): only plumbing, no plant
arithmetic.

- Lockstep: the request/reply rules. Each request is answered once with the request's seq; a
  request whose seq was just answered gets the stored reply again (the plant never steps
  twice); older seqs are ignored. The node's run control (START with the hash check,
  BEGIN_ITERATION, END_ITERATION, STOP) is handled once (`_run_control`); a plant supplies
  `_begin(iteration)` (reset its physics, advance the clock), `_commit_state(seq)` and
  `_commit_ack(seq, code)`, and a transport `_transmit(*reply)`. Replies go out through the
  fault-injecting wrapper when one is set (`faults`: sil.transport.faults.AnswerFaults).
- serve_lcm / serve_can: the process main loop (ready file, node-lost time-outs, SIGTERM,
  closing the bus, exit codes 0 stopped, 4 node lost, 5 transport error, 6 mismatch).
- lcm_open: the LCM udpm namespace guard, the generated types and the bus with its event log.
"""
import pathlib
import signal
import sys
import time

from sil.transport import lcm_bus, lcm_codec, netns
from sil.transport.lcm_bus import seq_lt


class Lockstep:
    """Request/reply state of a plant process (module text). `reply` is what `_send_reply`
    sends again for a duplicate seq; its form is the transport's."""

    who = "plant"   # the name in messages
    advice = ""     # what a configuration mismatch message advises
    faults = None   # sil.transport.faults.AnswerFaults on the answers, or None

    def _init_lockstep(self, reply=None):
        self.have_last = False
        self.last_seq = 0
        self.reply = reply
        self.started = self.mismatch = self.stopped = False
        self.t_us = 0
        self.first_sample = True

    def _transmit(self, *reply):
        raise NotImplementedError

    def _send_reply(self):
        if self.faults is not None:
            self.faults.send(self._transmit, self.reply, self.last_seq)
        else:
            self._transmit(*self.reply)
        self.counts["tx"] += 1

    def _run_control(self, kind: int, seq: int, iteration: int, config_hash: int, C) -> None:
        """One run-control request (the seq rules passed): START (hash check, ACK),
        BEGIN_ITERATION (the first state of the iteration), END_ITERATION (ACK), STOP (ACK,
        stopped). C: the constants (the LCM run_control_t or sil.transport.can_bus)."""
        code = C.CODE_MISMATCH if self.mismatch else C.CODE_OK
        if kind == C.START:
            self._check_hash(config_hash, self.who, self.advice)
            self._commit_ack(seq, C.CODE_MISMATCH if self.mismatch else C.CODE_OK)
        elif kind == C.BEGIN_ITERATION:
            if not self.started or iteration < 1:
                self.counts["unexpected"] += 1
                return
            self._begin(iteration)
            self._commit_state(seq)
        elif kind == C.END_ITERATION:
            if self.end_needs_start and not self.started:
                self.counts["unexpected"] += 1
                return
            self._commit_ack(seq, code)
        elif kind == C.STOP:
            self._commit_ack(seq, code)
            self.stopped = True
        else:
            self.counts["unexpected"] += 1

    end_needs_start = True  # END_ITERATION before a good START is unexpected

    def _new_request(self, seq: int) -> bool:
        if self.have_last and seq == self.last_seq:
            self.counts["duplicates"] += 1
            self._send_reply()
            return False
        if self.have_last and not seq_lt(self.last_seq, seq):
            self.counts["stale"] += 1
            return False
        return True

    def _store(self, seq: int, reply):
        self.reply = reply
        self.have_last = True
        self.last_seq = seq
        self._send_reply()

    def _advance_clock(self):
        if self.first_sample:
            self.first_sample = False
        else:
            self.t_us += self.step_us

    def _check_hash(self, peer: int, who: str, advice: str = "") -> None:
        """START: a node hash other than ours is a mismatch (written to stderr with advice)."""
        if peer != self.hash:
            self.mismatch = True
            sys.stderr.write(f"{who}: configuration mismatch: node hash {peer:016x}, plant "
                             f"hash {self.hash:016x}; the plant hashed \"{self.text}\"{advice}\n")
        self.started = not self.mismatch


class LcmLockstep(Lockstep):
    """Lockstep over sil.transport.lcm_bus.Bus: reply = (channel, bytes)."""

    def _transmit(self, channel, data):
        self.bus.publish(channel, data)

    def _commit(self, seq: int, channel: str, msg):
        self._store(seq, (channel, lcm_codec.encoder(type(msg))(msg)))

    def _commit_ack(self, seq: int, code: int):
        self._commit(seq, lcm_bus.CH_RUN_PLANT, self._ack(seq, code))

    def on_run(self, channel, data):
        """A run_control_t from the node."""
        R = self.m.run_control_t
        r = self._request(data, R, self._run_size)
        if r is not None:
            self._run_control(r.kind, r.seq & 0xFFFFFFFF, r.iteration,
                              r.config_hash & 0xFFFFFFFFFFFFFFFF, R)

    def _request(self, data, lcm_type, size: int):
        """A received request counted, decoded and checked against the seq rules: the message
        to act on, or None (malformed, a duplicate answered again, or stale)."""
        self.counts["rx"] += 1
        msg = self._decode(data, lcm_type, size)
        if msg is None or not self._new_request(msg.seq & 0xFFFFFFFF):
            return None
        return msg

    def _ack(self, seq: int, code: int, iteration: int = 0, K: int = 0):
        """The run_control_t ACK carrying the plant's hash."""
        a = self.m.run_control_t()
        a.seq = self.lb.to_i32(seq)
        a.t_us = self.t_us
        a.kind = self.m.run_control_t.ACK
        a.config_hash = self.lb.to_i64(self.hash)
        a.iteration = iteration
        a.K = K
        a.code = code
        return a

    def _decode(self, data, lcm_type, size: int):
        """The message, or None (counted malformed) if data is not one of lcm_type."""
        try:
            if len(data) != size:
                raise ValueError("wrong size")
            return lcm_type.decode(data)
        except Exception:  # noqa: BLE001 - anything undecodable is malformed
            self.counts["malformed"] += 1
            return None


def write_exit(who: str, code: int, counts: dict) -> None:
    sys.stderr.write(f"{who}: exit {code} " + " ".join(f"{k} {v}" for k, v in counts.items()) + "\n")


def lcm_plant_options(ap) -> None:
    """The options of an LCM plant process after its own (experiment id, simulated step, bus,
    log, time-outs, ready file, the build's folder)."""
    ap.add_argument("--experiment-id", default="")
    ap.add_argument("--step-us", type=int, default=1000, help="simulated time per step, us")
    ap.add_argument("--lcm-url", default=None)
    ap.add_argument("--log", default=None, help="the plant's own LCM event log")
    ap.add_argument("--timeout-ms", type=int, default=10000, help="node lost after this long")
    ap.add_argument("--start-timeout-ms", type=int, default=30000)
    ap.add_argument("--ready-file", default=None, help="created once subscribed (a launcher waits for it)")
    ap.add_argument("--bin", default=None, help="host programs' folder (finds the generated types)")


def lcm_open(who: str, args, runner: str):
    """(msgs, bus) for a plant's args (lcm_url, bin, log), or an exit code: 2 for an invalid
    --lcm-url, 5 when the URL (resolved as liblcm resolves it: '' is $LCM_DEFAULT_URL, then
    LCM's default) sends over the network outside a private network namespace."""
    url = lcm_bus.resolve_url(lcm_bus.DEFAULT_URL if args.lcm_url is None else args.lcm_url)
    try:
        refusal = lcm_bus.network_refusal(url)
    except ValueError as exc:
        sys.stderr.write(f"{who}: --lcm-url: {exc}\n")
        return 2
    if refusal is not None:
        sys.stderr.write(f"{who}: {refusal} (run through `python -m sil {runner}`)\n")
        return 5
    msgs = lcm_bus.types(pathlib.Path(args.bin) if args.bin else None)
    return msgs, lcm_bus.Bus(url, args.log)


def serve_lcm(who: str, proc, bus, args, linger_s=None) -> int:
    """The LCM plant main loop until STOP, node lost or a stop signal (SIGINT, SIGTERM, SIGHUP:
    exit 5, the log closed cleanly); closes the bus. args: ready_file, timeout_ms,
    start_timeout_ms. With linger_s, re-sent requests after STOP are answered while they come
    (until linger_s of quiet)."""
    import signal
    stop = {"sig": None}

    def _stop(sig, _frame):
        stop["sig"] = sig

    def stopped() -> bool:  # (a Python call: a pending signal handler has run before it returns)
        return stop["sig"] is not None

    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, _stop)

    def handle(ms: int) -> None:
        try:
            bus.handle_timeout(ms)
        except OSError:  # lcm_handle_timeout interrupted by a signal
            if not stopped():
                raise
    code = 0
    last_rx = time.monotonic()
    try:
        if args.ready_file:
            open(args.ready_file, "w").close()
        while not proc.stopped and not stopped():
            limit = (args.timeout_ms if proc.have_last else args.start_timeout_ms) / 1000.0
            idle = time.monotonic() - last_rx
            if idle >= limit:
                sys.stderr.write(f"{who}: node lost: no request for {limit * 1000:.0f} ms\n")
                code = 4
                break
            before = proc.counts["rx"]
            handle(max(1, min(1000, int((limit - idle) * 1000) + 1)))
            if proc.counts["rx"] != before:
                last_rx = time.monotonic()
        if proc.stopped and linger_s is not None:  # answer re-sent STOPs while they come
            quiet = time.monotonic()
            while time.monotonic() - quiet < linger_s and not stopped():
                before = proc.counts["rx"]
                handle(50)
                if proc.counts["rx"] != before:
                    quiet = time.monotonic()
    finally:
        bus.close()
    if stopped():
        sys.stderr.write(f"{who}: interrupted by {signal.Signals(stop['sig']).name}\n")
        code = 5
    if code == 0 and proc.mismatch:
        code = 6
    return code


def serve_can(who: str, bus, new_run, args, runs: int = 1):
    """The CAN plant main loop: serves `runs` node runs in a row (each a fresh new_run(),
    from its own START) until the last STOP, a mismatch, node lost or a transport error;
    closes the bus. args: ready_file, timeout_ms, start_timeout_ms. Returns (code, proc)."""
    import signal

    def _stop(_sig, _frame):
        raise KeyboardInterrupt  # SIGTERM and SIGHUP as SIGINT: stop, exit 5
    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGHUP, _stop)
    proc = new_run()
    if args.ready_file:
        open(args.ready_file, "w").close()
    code = 0
    runs_done = 0
    last_rx = time.monotonic()
    try:
        while True:
            if proc.stopped:
                runs_done += 1
                if proc.mismatch or runs_done >= runs:
                    break
                proc = new_run()
                last_rx = time.monotonic()
            limit = (args.timeout_ms if proc.have_last else args.start_timeout_ms) / 1000.0
            idle = time.monotonic() - last_rx
            if idle >= limit:
                sys.stderr.write(f"{who}: node lost: no request for {limit * 1000:.0f} ms\n")
                code = 4
                break
            fr = bus.recv(min(1.0, limit - idle))
            if fr is not None:
                last_rx = time.monotonic()
                proc.on_frame(*fr)
    except KeyboardInterrupt:
        code = 5
    except OSError as exc:
        sys.stderr.write(f"{who}: transport error: {exc}\n")
        code = 5
    finally:
        bus.close()
    if code == 0 and proc.mismatch:
        code = 6
    return code, proc
