"""The plant process skeleton that every plant shares (sil/plants/tracking.py, robot.py,
mecanum.py over LCM; tracking_can.py, robot_can.py over CAN FD): only plumbing, no plant
arithmetic. The lockstep rules are sil/plants/server.py's (one server, a codec per transport).

- serve_lcm / serve_can: the process main loop (ready file, node-lost time-outs, SIGTERM,
  closing the bus, exit codes 0 stopped, 4 node lost, 5 transport error, 6 mismatch).
- lcm_open: the LCM udpm namespace guard, the generated types and the bus with its event log.
- realism_options / realism_of: the seeded realism options (issue 21) of a plant's command line.
- fault_options / faults_of: the answer faults (sil/transport/faults.py AnswerFaults) of an LCM
  plant's command line.
"""
import pathlib
import signal
import sys
import time

from sil.transport import lcm_bus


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


def realism_options(ap, noise: str, disturbance: str, y0: str, ak: str = None) -> None:
    """--seed and the realism sigmas (sil/plants/rng.py Realism), each off at 0; the texts say
    what each does in this plant (ak None: the plant has no a(k), no --ak-sigma)."""
    ap.add_argument("--seed", type=int, default=0, help="seed of the realism options (0..2^64-1)")
    ap.add_argument("--noise-sigma", type=float, default=0.0, help=f"measurement noise: {noise}")
    ap.add_argument("--disturbance-sigma", type=float, default=0.0,
                    help=f"input disturbance: {disturbance}")
    ap.add_argument("--y0-sigma", type=float, default=0.0, help=f"initial-state jitter: {y0}")
    if ak is not None:
        ap.add_argument("--ak-sigma", type=float, default=0.0, help=ak)


def realism_of(args):
    """The Realism of realism_options' args (a fresh generator: one per run); ValueError if a
    value is out of range."""
    from sil.plants.rng import Realism
    return Realism(args.seed, args.noise_sigma, args.disturbance_sigma, args.y0_sigma,
                   getattr(args, "ak_sigma", 0.0))


def fault_options(ap) -> None:
    """The answer-fault options of an LCM plant (AnswerFaults; all off by default)."""
    ap.add_argument("--drop-prob", type=float, default=0.0, metavar="P",
                    help="fault injection: drop each answer transmission with probability P, "
                    "deterministically for a given --drop-seed (the node must re-send)")
    ap.add_argument("--drop-seed", type=int, default=0, metavar="S", help="seed of --drop-prob")
    ap.add_argument("--drop-every", type=int, default=0, metavar="N",
                    help="fault injection: the first copy of every N-th answer is dropped")
    ap.add_argument("--corrupt-every", type=int, default=0, metavar="N",
                    help="fault injection: the first copy of every N-th answer has bytes flipped")
    ap.add_argument("--corrupt-bytes", default="-1", metavar="OFF[:MASK],...",
                    help="byte offsets (negative: from the end) and xor masks of --corrupt-every "
                    "(default -1:0xff)")
    ap.add_argument("--reorder-every", type=int, default=0, metavar="N",
                    help="fault injection: the first copy of every N-th answer is delivered after "
                    "the next answer")
    ap.add_argument("--duplicate-every", type=int, default=0, metavar="N",
                    help="fault injection: every N-th answer is sent twice, then the answer "
                    "three before it (a duplicate and a stale seq)")
    ap.add_argument("--fault-log", default=None, metavar="FILE",
                    help="JSON lines: the time, kind and seq of every injected fault")


def faults_of(args, nan_at=None, nan_mode: str = "state"):
    """The AnswerFaults of fault_options' args (ValueError if a value is out of range)."""
    from sil.transport.faults import AnswerFaults, parse_corrupt_bytes
    return AnswerFaults(args.drop_prob, args.drop_seed, args.corrupt_every,
                        parse_corrupt_bytes(args.corrupt_bytes), args.reorder_every,
                        args.fault_log, duplicate_every=args.duplicate_every, nan_at=nan_at,
                        nan_mode=nan_mode, drop_every=args.drop_every)


def serve_lcm_faults(who: str, proc, bus, args) -> int:
    """serve_lcm for a plant with fault_options: its answers through the faults when any is on
    (then re-sent requests are answered after STOP for a while, and the fault counts end the
    exit line); writes the exit line; returns the exit code."""
    try:
        faults = faults_of(args)
    except ValueError as exc:
        sys.stderr.write(f"{who}: {exc}\n")
        bus.close()
        return 2
    on = faults.active()
    proc.faults = faults if on else None
    try:
        code = serve_lcm(who, proc, bus, args, linger_s=faults.linger_s if on else None)
    finally:
        faults.close()
    write_exit(who, code, dict(proc.counts, **(faults.counts if on else {})))
    return code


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
