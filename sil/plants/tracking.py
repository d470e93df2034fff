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
import re
import sys
import time

import numpy as np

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


# ------------------------------------------------------------------ the plant process
class PlantProcess:
    """The protocol side of the plant (transport: sil.transport.lcm_bus.Bus)."""

    nan_at = None  # fault injection for tests: (n, k) whose state carries y = NaN

    def __init__(self, bus, msgs, plant: TrackingPlant, K: int, iterations: int,
                 experiment_id: str, step_us: int):
        from sil.transport import lcm_bus as lb
        self.lb, self.bus, self.m, self.plant = lb, bus, msgs, plant
        self.K = K
        self.text = lb.track_config_text(K, iterations, experiment_id)
        self.hash = lb.fnv1a64(self.text)
        self.step_us = step_us
        # yd[k+1] for k = 1..K+1, computed once with math (numpy only stores it)
        self.yd = np.zeros(K + 3)
        for k in range(1, K + 3):
            self.yd[k] = yd_next(k)
        self.have_last = False
        self.last_seq = 0
        self.reply = None  # (channel, bytes)
        self.started = self.mismatch = self.stopped = False
        self.n = self.k = 0
        self.y = 0.0
        self.t_us = 0
        self.first_sample = True
        self.counts = dict(rx=0, tx=0, duplicates=0, stale=0, unexpected=0, malformed=0)
        self._run_size = len(msgs.run_control_t().encode())
        self._cmd_size = len(msgs.tracker_command_t().encode())
        bus.subscribe(lb.CH_RUN_NODE, self.on_run)
        bus.subscribe(lb.CH_TRACK_CMD, self.on_cmd)

    def _yd(self, k: int) -> float:
        return float(self.yd[k]) if k < len(self.yd) else yd_next(k)

    def _send_reply(self):
        self.bus.publish(*self.reply)
        self.counts["tx"] += 1

    def _new_request(self, seq: int) -> bool:
        if self.have_last and seq == self.last_seq:
            self.counts["duplicates"] += 1
            self._send_reply()
            return False
        if self.have_last and not self.lb.seq_lt(self.last_seq, seq):
            self.counts["stale"] += 1
            return False
        return True

    def _commit(self, seq: int, channel: str, msg):
        self.reply = (channel, msg.encode())
        self.have_last = True
        self.last_seq = seq
        self._send_reply()

    def _ack(self, seq: int, code: int):
        a = self.m.run_control_t()
        a.seq = self.lb.to_i32(seq)
        a.t_us = self.t_us
        a.kind = self.m.run_control_t.ACK
        a.config_hash = self.lb.to_i64(self.hash)
        a.iteration = self.n
        a.K = self.K
        a.code = code
        return a

    def _state(self, seq: int):
        s = self.m.tracker_state_t()
        s.seq = self.lb.to_i32(seq)
        s.t_us = self.t_us
        s.iteration = self.n
        s.k = self.k
        s.y = self.y
        s.yd = self._yd(self.k)
        return s

    def _advance_clock(self):
        if self.first_sample:
            self.first_sample = False
        else:
            self.t_us += self.step_us

    def on_run(self, channel, data):
        self.counts["rx"] += 1
        R = self.m.run_control_t
        try:
            if len(data) != self._run_size:
                raise ValueError("wrong size")
            r = R.decode(data)
        except Exception:
            self.counts["malformed"] += 1
            return
        seq = r.seq & 0xFFFFFFFF
        if not self._new_request(seq):
            return
        if r.kind == R.START:
            peer = r.config_hash & 0xFFFFFFFFFFFFFFFF
            if peer != self.hash:
                self.mismatch = True
                sys.stderr.write(f"tracking plant: configuration mismatch: node hash {peer:016x}, plant "
                                 f"hash {self.hash:016x}; the plant hashed \"{self.text}\". Node and "
                                 "plant must be started with the same K, iterations and experiment "
                                 "id. Stopping.\n")
            self.started = not self.mismatch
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
        self.counts["rx"] += 1
        try:
            if len(data) != self._cmd_size:
                raise ValueError("wrong size")
            c = self.m.tracker_command_t.decode(data)
        except Exception:
            self.counts["malformed"] += 1
            return
        seq = c.seq & 0xFFFFFFFF
        if not self._new_request(seq):
            return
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
    try:
        args = ap.parse_args(argv)
        plant = TrackingPlant(args.a_k, args.plant)
        nan_at = None
        if args.nan_at is not None:
            try:
                nan_at = tuple(int(x) for x in args.nan_at.split(":"))
            except ValueError:
                nan_at = ()
            if len(nan_at) != 2 or min(nan_at) < 1:
                raise ValueError(f"invalid --nan-at {args.nan_at!r} (N:K, both >= 1)")
        if args.K < 2 or args.iterations < 1 or args.step_us < 1:
            raise ValueError("K >= 2, iterations >= 1, step-us >= 1")
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    except ValueError as exc:
        sys.stderr.write(f"tracking plant: {exc}\n")
        return 2
    from sil.transport import lcm_bus, netns
    url = args.lcm_url or lcm_bus.DEFAULT_URL
    if url.startswith("udpm") and [n for n in netns.interfaces() if n != "lo"]:
        sys.stderr.write("tracking plant: refusing LCM udpm outside a private network namespace "
                         "(run through `python -m sil track`)\n")
        return 5
    import pathlib
    msgs = lcm_bus.types(pathlib.Path(args.bin) if args.bin else None)
    bus = lcm_bus.Bus(url, args.log)
    proc = PlantProcess(bus, msgs, plant, args.K, args.iterations, args.experiment_id, args.step_us)
    proc.nan_at = nan_at
    import signal

    def _stop(_sig, _frame):
        raise KeyboardInterrupt  # close the log cleanly on SIGTERM too
    signal.signal(signal.SIGTERM, _stop)
    code = 0
    if args.ready_file:
        open(args.ready_file, "w").close()
    last_rx = time.monotonic()
    try:
        while not proc.stopped:
            limit = (args.timeout_ms if proc.have_last else args.start_timeout_ms) / 1000.0
            idle = time.monotonic() - last_rx
            if idle >= limit:
                sys.stderr.write(f"tracking plant: node lost: no request for {limit * 1000:.0f} ms\n")
                code = 4
                break
            before = proc.counts["rx"]
            bus.handle_timeout(max(1, min(1000, int((limit - idle) * 1000) + 1)))
            if proc.counts["rx"] != before:
                last_rx = time.monotonic()
    except KeyboardInterrupt:
        code = 5
    finally:
        bus.close()
    if code == 0 and proc.mismatch:
        code = 6
    c = proc.counts
    sys.stderr.write(f"tracking plant: exit {code} " + " ".join(f"{k} {v}" for k, v in c.items()) + "\n")
    return code


if __name__ == "__main__":
    sys.exit(main())
