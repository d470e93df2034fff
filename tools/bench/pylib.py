"""make bench: the navctl Python package (issue 20), per-step cost from Python, in one run:

  Tracker.step        the C tracker called once per step from a Python loop (navctl.Tracker)
  pure Python         the same step written in plain Python (tools/bench/pytracker.py)
  navctl.track        the whole SPEC 2.3 experiment in C: tracker + plant + reference per step

Wall-clock, best of several repeats (the machine is shared: compare the rows with each other,
they are measured side by side). "loop-free" subtracts the same Python loop with an assignment
in place of the call, i.e. the cost of the call itself."""
import sys
import time

import navctl

from tools.bench.pytracker import PyTracker

K = 500
REPEATS = 15


def _per_step_loop(step, end, yds, repeats=REPEATS) -> float:
    """Best ns per call of step(y, yd) over a K-step iteration (then end(y))."""
    best = float("inf")
    for _ in range(repeats):
        y = 0.1
        t0 = time.perf_counter_ns()
        for yd in yds:
            step(y, yd)
        dt = time.perf_counter_ns() - t0
        end(y)
        best = min(best, dt / len(yds))
    return best


def _empty_loop(yds, repeats=REPEATS) -> float:
    best = float("inf")
    for _ in range(repeats):
        y = 0.1
        t0 = time.perf_counter_ns()
        for yd in yds:
            u = y  # noqa: F841 - the loop body without the call
        dt = time.perf_counter_ns() - t0
        best = min(best, dt / len(yds))
    return best


def _track_per_step(law: str, iterations: int = 200, repeats: int = 7) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        r = navctl.track(law=law, iterations=iterations)
        dt = time.perf_counter_ns() - t0
        assert r.status == "done"
        best = min(best, dt / (iterations * K))
    return best


def run(bin_dir=None) -> None:
    from sil.plants.tracking import yd_next
    yds = [yd_next(k) for k in range(1, K + 1)]
    print("## navctl Python package: ns per tracker step (wall clock, best of repeats, one run)")
    print(f"{'law':14s} {'Tracker.step':>13s} {'loop-free':>10s} {'pure Python':>12s} "
          f"{'loop-free':>10s} {'speed-up':>9s} {'navctl.track':>13s}")
    empty = _empty_loop(yds)
    rows = []
    for law in ("conventional", "exponential"):
        t = navctl.Tracker(law=law, K=K)
        c = _per_step_loop(t.step, t.end_iteration, yds)
        p = PyTracker(law=law, K=K)
        py = _per_step_loop(p.step, p.end_iteration, yds, repeats=5)
        tr = _track_per_step(law)
        rows.append((law, c, py, tr))
        print(f"{law:14s} {c:13.1f} {c - empty:10.1f} {py:12.1f} {py - empty:10.1f} "
              f"{py / c:8.1f}x {tr:13.1f}")
    print(f"(empty Python loop: {empty:.1f} ns per pass. Targets: Tracker.step < 200 ns, "
          f"navctl.track < 20 ns per step; navctl.track includes the plant twin's step, whose "
          f"sin() and the law's exp/atan are libm calls)")
    for law, c, _py, tr in rows:
        print(f"  {law}: Tracker.step {'meets' if c < 200 else 'misses'} 200 ns; navctl.track "
              f"{'meets' if tr < 20 else 'misses'} 20 ns")


if __name__ == "__main__":
    run()
    sys.exit(0)
