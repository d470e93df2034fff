"""make bench: campaigns (issue 21): runs per second of an inproc sweep and of a SIL sweep,
the local process pool against a Dask LocalCluster of the same number of worker processes, in
one run (wall clock: the machine's load moves both; read the ratio).

    python -m tools.bench.sweep [--bin DIR] [--jobs N]
"""
from __future__ import annotations

import argparse
import pathlib
import sys
import tempfile
import time

from sil.sweep import engines, spec


def _tasks(sweep_dict, out, bin_dir):
    sw = spec.check(sweep_dict)
    return spec.tasks(sw, pathlib.Path(out), str(bin_dir))


def _time(engine, tasks, jobs):
    """(seconds from the engine ready to the last row, runs, failed, engine start seconds)"""
    got = []
    stop = engines.Stop()
    timing = {"start_s": 0.0}
    t0 = time.monotonic()
    if engine == "local":
        engines.run_local(tasks, jobs, lambda t, r: got.append(r), stop)
    else:
        engines.run_dask(tasks, jobs, lambda t, r: got.append(r), stop, timing=timing)
    wall = time.monotonic() - t0 - timing["start_s"]
    bad = sum(1 for r in got if r["status"] != "done")
    return wall, len(got), bad, timing["start_s"]


def run(bin_dir, jobs: int = 2) -> None:
    bin_dir = pathlib.Path(bin_dir).resolve()
    print(f"## Campaigns (python -m sil sweep): runs per second, local pool vs Dask LocalCluster, "
          f"{jobs} worker processes")
    starts = []
    inproc = {"experiment": "track", "base": {"K": 500, "iterations": 100, "noise_sigma": 0.001},
              "grid": {"law": ["conventional", "exponential"],
                       "alpha": [0.25, 0.5, 0.75, 1.0, 1.25, 1.5]},
              "seeds": list(range(10)), "mode": "inproc"}
    sil = {"experiment": "track", "base": {"K": 100, "iterations": 5},
           "grid": {"law": ["conventional", "exponential"], "alpha": [0.5, 1.0]},
           "seeds": [1, 2], "mode": "sil"}
    print(f"{'sweep':30s} {'engine':7s} {'runs':>5s} {'failed':>6s} {'wall s':>8s} "
          f"{'runs/s':>8s} {'dask/local':>10s}")
    from sil.transport import netns
    try:
        netns.unshare_prefix()
        have_netns = True
    except netns.NetnsUnavailable:
        have_netns = False
    with tempfile.TemporaryDirectory(prefix="navctl-bench-sweep-") as tmp:
        for name, sw in (("inproc K=500 x100 it", inproc), ("sil K=100 x5 it", sil)):
            if sw["mode"] == "sil" and not have_netns:
                print(f"{name:30s} (no private network namespace here: skipped)")
                continue
            rate = {}
            for engine in ("local", "dask"):
                tasks = _tasks(sw, pathlib.Path(tmp) / name.split()[0] / engine, bin_dir)
                wall, n, bad, start = _time(engine, tasks, jobs)
                if engine == "dask":
                    starts.append(start)
                rate[engine] = n / wall
                ratio = f"{rate['dask'] / rate['local']:10.2f}" if engine == "dask" else " " * 10
                print(f"{name:30s} {engine:7s} {n:5d} {bad:6d} {wall:8.2f} {rate[engine]:8.1f} "
                      f"{ratio}")
    print("(the Dask rows exclude the LocalCluster's start, "
          f"{', '.join(f'{s:.2f}' for s in starts)} s; the local pool's start is included; "
          "the SIL target is Dask >= 0.8x the local pool)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--bin", type=pathlib.Path, default=pathlib.Path("build/host/bin"))
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    run(args.bin, args.jobs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
