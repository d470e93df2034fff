"""Soak of the lockstep SIL over LCM: one long `sil track` run (default 10^6 steps), with the
node's resident memory sampled over time, its counters per iteration (its NodeStatus messages)
and the round-trip latency (request sent -> answer received, the node's own log) in windows:
flat memory, no counter drift, no late growth of p99.

    python -m tools.soak [--steps 1000000] [--K 500] [--plant-impl c|python] [--out DIR]
    make soak [SOAK_STEPS=1000000]

Writes DIR/soak.json (samples, windows, verdict) and prints a table. Exit 0 when the run
completed and the checks hold (RSS growth after the warm-up within --rss-slack-kb, no
time-out, malformed, stale or unexpected message (re-sends are reported: a loaded machine
causes them), the last window's p99 within --p99-ratio of the first's), 1 when a check fails, else the run's exit code.
"""
import argparse
import json
import pathlib
import sys
import tempfile
import threading
import time

from sil import runner, track
from sil.transport import lcm_bus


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


def sample(run_dir: pathlib.Path, done: threading.Event, every_s: float, out: list) -> None:
    """(t_s, rss_kB) of the node every every_s seconds while the run goes on."""
    t0 = time.monotonic()
    pid = None
    while not done.is_set():
        if pid is None and (run_dir / "node.pid").is_file():
            try:
                pid = int((run_dir / "node.pid").read_text())
            except ValueError:
                pid = None
        if pid is not None:
            r = rss_kb(pid)
            if r is not None:
                out.append((round(time.monotonic() - t0, 3), r))
        done.wait(every_s)


def percentile(xs, q):
    if not xs:
        return None
    s = sorted(xs)
    return s[min(len(s) - 1, int(q * (len(s) - 1) + 0.5))]


def windows(run_dir: pathlib.Path, bin_dir: pathlib.Path, n_windows: int) -> list:
    """Latency (us) of each step's round trip, and the counters at the end of each window."""
    m = lcm_bus.types(bin_dir)
    sent, lat, status = {}, [], []
    for ch, data, t in lcm_bus.read_log(run_dir / "node.lcmlog"):
        try:
            if ch == lcm_bus.CH_TRACK_CMD:
                sent.setdefault(m.tracker_command_t.decode(data).seq, t)
            elif ch == lcm_bus.CH_TRACK_STATE:
                seq = m.tracker_state_t.decode(data).seq
                if seq in sent:  # (the answer to the request of the same seq)
                    lat.append(t - sent.pop(seq))
            elif ch == lcm_bus.CH_NODE_STATUS:
                st = m.node_status_t.decode(data)
                status.append((len(lat), {k: getattr(st, k) for k in (
                    "rx", "tx", "resends", "duplicates", "stale", "unexpected", "malformed",
                    "timeouts")}))
        except Exception:  # noqa: BLE001 - a malformed message (the node counts it)
            continue
    n = max(1, len(lat) // n_windows)
    out = []
    for w in range(0, len(lat), n):
        chunk = lat[w:w + n]
        counters = next((c for i, c in status if i >= w + len(chunk)), status[-1][1] if status else None)
        out.append({"steps": [w, w + len(chunk)], "p50_us": percentile(chunk, 0.50),
                    "p99_us": percentile(chunk, 0.99), "max_us": max(chunk), "counters": counters})
    return out


def main(argv) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.soak", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=1000000)
    ap.add_argument("--K", type=int, default=500)
    ap.add_argument("--plant-impl", choices=["c", "python"], default="c")
    ap.add_argument("--windows", type=int, default=10)
    ap.add_argument("--sample-s", type=float, default=1.0)
    ap.add_argument("--rss-slack-kb", type=int, default=256)
    ap.add_argument("--p99-ratio", type=float, default=3.0)
    ap.add_argument("--out")
    ap.add_argument("--bin")
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    if args.steps < args.K or args.K < 2:
        sys.stderr.write("soak: --steps must be >= --K >= 2\n")
        return 2
    bin_dir = pathlib.Path(args.bin).resolve() if args.bin else lcm_bus.default_bin_dir()
    run_dir = pathlib.Path(args.out or tempfile.mkdtemp(prefix="navctl-soak-")).resolve()
    if runner.enter_namespace("soak") is not None:
        return 5
    runner.handle_stop_signals()
    exp = track.effective({}, {"K": args.K, "iterations": args.steps // args.K,
                               "plant_impl": args.plant_impl})
    samples, done = [], threading.Event()
    th = threading.Thread(target=sample, args=(run_dir, done, args.sample_s, samples), daemon=True)
    run_dir.mkdir(parents=True, exist_ok=True)
    th.start()
    t0 = time.monotonic()
    try:
        m = track.run_experiment(exp, run_dir, bin_dir)
    finally:
        done.set()
        th.join()
    wall = time.monotonic() - t0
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
              "plant_impl": args.plant_impl, "rss_samples_kb": samples, "rss_growth_kb": growth,
              "windows": wins, "p99_ratio_last_first": p99_ratio, "counter_drift": drift,
              "checks": checks}
    (run_dir / "soak.json").write_text(json.dumps(report, indent=1) + "\n")
    print(f"soak: {report['steps']} lockstep steps over LCM in {wall:.1f} s (plant {args.plant_impl}), "
          f"run folder {run_dir}")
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


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
