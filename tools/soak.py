"""Soak of the lockstep SIL over LCM or CAN: one long `sil track` run (default 10^6 steps), with
the node's resident memory sampled over time, its counters per iteration (its NodeStatus messages)
and the round-trip latency (request sent -> answer received, the node's own log) in windows:
flat memory, no counter drift, no late growth of p99.

    python -m tools.soak [--steps 1000000] [--K 500] [--plant-impl c|python] [--out DIR]
                         [--period-us N]   (real-time mode: the node acts every N us)
                         [--transport can]  (CAN FD on vcan: on this host when its kernel has
                                             vcan, else the whole soak runs inside the CAN VM)
    make soak [SOAK_STEPS=1000000] [SOAK_TRANSPORT=can]

Writes DIR/soak.json (samples, windows, verdict) and prints a table. Exit 0 when the run
completed and the checks hold (RSS growth after the warm-up within --rss-slack-kb, no
time-out, malformed, stale or unexpected message (re-sends are reported: a loaded machine
causes them), the last window's p99 within --p99-ratio of the first's), 1 when a check fails, else the run's exit code.
"""
import argparse
import json
import pathlib
import shlex
import sys
import tempfile
import threading
import time

from sil import runner, track
from sil.logs import candump
from sil.transport import can_batch, lcm_bus, vm


def rss_kb(pid: int):
    """VmRSS of pid in kB, or None when it is gone or not (yet) the node (between the
    launcher's fork and the exec, the pid is a copy of the Python launcher)."""
    try:
        if not pathlib.Path(f"/proc/{pid}/comm").read_text().startswith("navctl-node"):
            return None
        for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except (OSError, ValueError):
        return None
    return None


def find_node(run_dir: pathlib.Path):
    """The pid of the navctl-node whose command line names run_dir (the CAN runs write no
    node.pid), or None."""
    key = str(run_dir).encode()
    for d in pathlib.Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            if (d / "comm").read_text().startswith("navctl-node") and key in (d / "cmdline").read_bytes():
                return int(d.name)
        except OSError:
            continue
    return None


def sample(run_dir: pathlib.Path, done: threading.Event, every_s: float, out: list) -> None:
    """(t_s, rss_kB) of the node every every_s seconds while the run goes on; t_s from the
    first sample (the node's start, whenever it comes: other runs may go first in a batch)."""
    t0 = None
    pid = None
    while not done.is_set():
        if pid is None and (run_dir / "node.pid").is_file():
            try:
                pid = int((run_dir / "node.pid").read_text())
            except ValueError:
                pid = None
        if pid is None:
            pid = find_node(run_dir)
        if pid is not None:
            r = rss_kb(pid)
            if r is not None:
                t0 = time.monotonic() if t0 is None else t0
                out.append((round(time.monotonic() - t0, 3), r))
        done.wait(every_s)


def percentile(xs, q):
    if not xs:
        return None
    s = sorted(xs)
    return s[min(len(s) - 1, int(q * (len(s) - 1) + 0.5))]


def _events(run_dir: pathlib.Path, bin_dir: pathlib.Path):
    """(kind, seq or status fields, t_us) of the node's tracking commands, states and status
    messages, from its LCM log or its candump log (CAN)."""
    if (run_dir / "node.candump").is_file() and not (run_dir / "node.lcmlog").is_file():
        want = (candump.CH_TRACK_CMD, candump.CH_TRACK_STATE, candump.CH_NODE_STATUS)
        for ch, msg, ts in candump.messages(run_dir / "node.candump", channels=want):
            yield ch, msg, int(round(ts * 1e6))
        return
    m = lcm_bus.types(bin_dir)
    dec = {lcm_bus.CH_TRACK_CMD: m.tracker_command_t, lcm_bus.CH_TRACK_STATE: m.tracker_state_t,
           lcm_bus.CH_NODE_STATUS: m.node_status_t}
    for ch, data, t in lcm_bus.read_log(run_dir / "node.lcmlog"):
        if ch in dec:
            try:
                yield ch, dec[ch].decode(data), t
            except Exception:  # noqa: BLE001 - a malformed message (the node counts it)
                continue


def windows(run_dir: pathlib.Path, bin_dir: pathlib.Path, n_windows: int) -> list:
    """Latency (us) of each step's round trip, and the counters at the end of each window."""
    sent, lat, status = {}, [], []
    for ch, msg, t in _events(run_dir, bin_dir):
        if ch == lcm_bus.CH_TRACK_CMD:
            sent.setdefault(msg.seq, t)
        elif ch == lcm_bus.CH_TRACK_STATE:
            if msg.seq in sent:  # (the answer to the request of the same seq)
                lat.append(t - sent.pop(msg.seq))
        elif ch == lcm_bus.CH_NODE_STATUS:
            status.append((len(lat), {k: getattr(msg, k) for k in (
                "rx", "tx", "resends", "duplicates", "stale", "unexpected", "malformed",
                "timeouts")}))
    if not lat:
        return []
    n = max(1, len(lat) // n_windows)
    out = []
    for w in range(0, len(lat), n):
        chunk = lat[w:w + n]
        counters = next((c for i, c in status if i >= w + len(chunk)), status[-1][1] if status else None)
        out.append({"steps": [w, w + len(chunk)], "p50_us": percentile(chunk, 0.50),
                    "p99_us": percentile(chunk, 0.99), "max_us": max(chunk), "counters": counters})
    return out


def parse(argv):
    """The soak's options (argparse namespace), or an exit status (0 for --help, 2)."""
    ap = argparse.ArgumentParser(prog="python -m tools.soak", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=1000000)
    ap.add_argument("--K", type=int, default=500)
    ap.add_argument("--plant-impl", choices=["c", "python"], default="c")
    ap.add_argument("--windows", type=int, default=10)
    ap.add_argument("--sample-s", type=float, default=1.0)
    ap.add_argument("--rss-slack-kb", type=int, default=256)
    ap.add_argument("--p99-ratio", type=float, default=3.0)
    ap.add_argument("--period-us", dest="period_us", type=int, default=0,
                    help="real-time mode: the node acts every N us on absolute deadlines "
                         "(default 0: lockstep); its real-time report goes into soak.json")
    ap.add_argument("--transport", choices=["lcm", "can"], default="lcm",
                    help="lcm (default, a private namespace) or can (CAN FD on vcan)")
    ap.add_argument("--timeout-s", dest="timeout_s", type=float, default=14400.0,
                    help="CAN in the VM: the boot's wall-time limit (default 4 h)")
    ap.add_argument("--out")
    ap.add_argument("--bin")
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    if args.steps < args.K or args.K < 2:
        sys.stderr.write("soak: --steps must be >= --K >= 2\n")
        return 2
    return args


def experiment(args) -> dict:
    """The tracking experiment of the soak (raises track.ExperimentError)."""
    return track.effective({}, {"K": args.K, "iterations": args.steps // args.K,
                                "plant_impl": args.plant_impl, "period_us": args.period_us})


class Sampler:
    """The node's RSS sampled in a thread while a run goes on: start(), then stop() -> samples."""

    def __init__(self, run_dir: pathlib.Path, every_s: float):
        self.samples, self.done = [], threading.Event()
        self.thread = threading.Thread(target=sample, args=(run_dir, self.done, every_s,
                                                            self.samples), daemon=True)

    def start(self) -> "Sampler":
        self.thread.start()
        return self

    def stop(self) -> list:
        self.done.set()
        self.thread.join()
        return self.samples


def main(argv) -> int:
    args = parse(argv)
    if isinstance(args, int):
        return args
    bin_dir = pathlib.Path(args.bin).resolve() if args.bin else lcm_bus.default_bin_dir()
    run_dir = pathlib.Path(args.out or tempfile.mkdtemp(prefix="navctl-soak-")).resolve()
    if args.transport == "can" and not vm.inside_can_vm() and not can_batch.host_has_vcan():
        runner.handle_stop_signals()  # INT, TERM, HUP: to the VM's process group, exit 5
        return in_vm(argv, run_dir, bin_dir, args.timeout_s)
    if args.transport == "lcm" and runner.enter_namespace("soak") is not None:
        return 5
    runner.handle_stop_signals()
    try:
        exp = experiment(args)
    except track.ExperimentError as exc:
        sys.stderr.write(f"soak: {exc}\n")
        return 2
    run_dir.mkdir(parents=True, exist_ok=True)
    sampler = Sampler(run_dir, args.sample_s).start()
    t0 = time.monotonic()
    try:
        if args.transport == "can":
            m = track.run_track_can([(exp, run_dir)], bin_dir)[0]
        else:
            m = track.run_experiment(exp, run_dir, bin_dir)
    finally:
        samples = sampler.stop()
    return finish(args, m, run_dir, bin_dir, samples, time.monotonic() - t0)


def finish(args, m: dict, run_dir: pathlib.Path, bin_dir: pathlib.Path, samples: list,
           wall: float) -> int:
    """The checks and figures of a finished soak run (m its metrics): soak.json, the printed
    table; 0 when the run completed and every check holds, 1 when a check fails, else the
    run's exit code."""
    wins = windows(run_dir, bin_dir, args.windows)
    first_rss = [r for t, r in samples if t >= min(5.0, wall / args.windows)] or [r for _, r in samples]
    growth = (first_rss[-1] - first_rss[0]) if first_rss else None
    # drift: a message lost, late past the time-out, malformed, stale or unexpected; re-sends
    # (and the duplicates they cause) come from scheduling delays on a loaded machine: reported
    drift = {k: v for k, v in (wins[-1]["counters"] or {}).items()
             if k in ("stale", "unexpected", "malformed", "timeouts") and v} if wins else {}
    p99_ratio = (wins[-1]["p99_us"] / wins[0]["p99_us"]) if len(wins) > 1 and wins[0]["p99_us"] else None
    checks = {"completed": m["exit_code"] == 0,
              "rss_flat": growth is not None and growth <= args.rss_slack_kb,
              "no_counter_drift": not drift,
              "p99_no_late_growth": p99_ratio is None or p99_ratio <= args.p99_ratio}
    report = {"steps": len(m["mse"]) * args.K, "wall_s": wall, "exit_code": m["exit_code"],
              "transport": args.transport, "vcan": (m.get("can") or {}).get("vcan"),
              "plant_impl": args.plant_impl, "period_us": args.period_us,
              "realtime": m.get("realtime"), "rss_samples_kb": samples, "rss_growth_kb": growth,
              "windows": wins, "p99_ratio_last_first": p99_ratio, "counter_drift": drift,
              "checks": checks}
    (run_dir / "soak.json").write_text(json.dumps(report, indent=1) + "\n")
    mode = f"real-time (period {args.period_us} us)" if args.period_us else "lockstep"
    over = "LCM" if args.transport == "lcm" else f"CAN FD (vcan on the {report['vcan']})"
    print(f"soak: {report['steps']} {mode} steps over {over} in {wall:.1f} s "
          f"(plant {args.plant_impl}), run folder {run_dir}")
    rt = m.get("realtime")
    if rt:
        j = rt.get("jitter_us") or {}
        print(f"  real time: {rt.get('periods')} periods, {rt.get('computed')} computed, "
              f"{rt.get('late')} late, {rt.get('overruns')} overruns; jitter us p50 {j.get('p50')} "
              f"p99 {j.get('p99')} max {j.get('max')}; compute max {rt.get('compute_max_us')} us "
              f"(SCHED_FIFO {rt.get('sched_fifo')}, pinned {rt.get('pinned')})")
    rss = [r for _, r in samples]
    print(f"  node RSS kB: first {rss[0] if rss else None} last {rss[-1] if rss else None} "
          f"max {max(rss) if rss else None} ({len(rss)} samples), growth after warm-up {growth}")
    print(f"  {'steps':>17s} {'p50_us':>8s} {'p99_us':>8s} {'max_us':>8s}  counters")
    for w in wins:
        c = w["counters"] or {}
        print(f"  {w['steps'][0]:>8d}-{w['steps'][1]:<8d} {w['p50_us']:>8d} {w['p99_us']:>8d} "
              f"{w['max_us']:>8d}  rx {c.get('rx')} tx {c.get('tx')} resends {c.get('resends')} "
              f"timeouts {c.get('timeouts')} malformed {c.get('malformed')}")
    print("  checks: " + ", ".join(f"{k} {'ok' if v else 'FAILED'}" for k, v in checks.items()))
    if m["exit_code"] != 0:
        return int(m["exit_code"] or 5)
    return 0 if all(checks.values()) else 1


def in_vm(argv: list, run_dir: pathlib.Path, bin_dir: pathlib.Path, timeout_s: float) -> int:
    """The whole soak inside the CAN VM (this host's kernel has no vcan): the same command
    there, where the runner takes the host path; its output printed here, its exit status."""
    run_dir.mkdir(parents=True, exist_ok=True)
    drop = {i + 1 for i, a in enumerate(argv) if a in ("--out", "--bin")}
    rest = [a for i, a in enumerate(argv) if i not in drop and a not in ("--out", "--bin")
            and not a.startswith(("--out=", "--bin="))]
    cmd = (f"cd /tmp && {shlex.quote(sys.executable)} -m tools.soak "
           + " ".join(shlex.quote(a) for a in rest)
           + f" --out {shlex.quote(str(run_dir))} --bin {shlex.quote(str(bin_dir))}")
    try:
        r = vm.CanVm(runner.build_dir_of(bin_dir)).run(cmd, rwdirs=[run_dir], timeout=timeout_s)
    except vm.VmError as exc:
        sys.stderr.write(f"soak: {exc}\n")
        return 5
    sys.stdout.write(r.output)
    if runner.stop_signal():  # forwarded to the VM's process group: all gone
        sys.stderr.write(f"soak: interrupted by {runner.stop_signal()}\n")
        return 5
    if r.timed_out:
        sys.stderr.write(f"soak: the CAN VM timed out after {r.seconds:.0f} s\n")
        return 5
    return r.code


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
