"""make bench: campaigns (issue 21): runs per second of an inproc sweep and of a SIL sweep,
the local process pool against a Dask LocalCluster of the same number of worker processes, in
one run. The machine is shared and its load moves every figure: read the ratio. Each engine
runs each sweep twice, in the order local, Dask, Dask, local (a drift of the load weighs on
both alike); rates are the runs of both passes over their wall time, from the engine ready
(the pool's workers forked and warmed up, the LocalCluster started and warmed up: neither's
start-up is counted; the LocalCluster's is printed) to its last row. Also printed: the median
wall time of one run inside a worker, the CPU seconds of the runs' own processes (node, plant,
launcher) per run, and the load average before and after.

    python -m tools.bench.sweep [--bin DIR] [--jobs N]
"""
from __future__ import annotations

import argparse
import os
import pathlib
import statistics
import sys
import tempfile
import time

from sil.sweep import engines, spec

INPROC = {"experiment": "track", "base": {"K": 500, "iterations": 100, "noise_sigma": 0.001},
          "grid": {"law": ["conventional", "exponential"],
                   "alpha": [0.25, 0.5, 0.75, 1.0, 1.25, 1.5]},
          "seeds": list(range(10)), "mode": "inproc"}
SIL = {"experiment": "track", "base": {"K": 100, "iterations": 5},
       "grid": {"law": ["conventional", "exponential"], "alpha": [0.5, 0.75, 1.0, 1.25]},
       "seeds": [1, 2], "mode": "sil"}


def _tasks(sweep_dict, out, bin_dir):
    sw = spec.check(sweep_dict)
    return spec.tasks(sw, pathlib.Path(out), str(bin_dir))


def _time(engine, tasks, jobs):
    """(seconds from the engine ready to the last row, results, engine start seconds)"""
    got = []
    stop = engines.Stop()
    timing = {"start_s": 0.0}
    t0 = time.monotonic()
    if engine == "local":
        engines.run_local(tasks, jobs, lambda t, r: got.append(r), stop, timing=timing)
    else:
        engines.run_dask(tasks, jobs, lambda t, r: got.append(r), stop, timing=timing)
    return time.monotonic() - t0 - timing["start_s"], got, timing["start_s"]


def _load() -> str:
    return "/".join(f"{x:.1f}" for x in os.getloadavg())


def run(bin_dir, jobs: int = 2) -> None:
    bin_dir = pathlib.Path(bin_dir).resolve()
    print(f"## Campaigns (python -m sil sweep): runs per second, local pool vs Dask LocalCluster, "
          f"{jobs} worker processes (each sweep twice per engine: local, dask, dask, local)")
    print(f"load average before: {_load()} (1/5/15 min, {os.cpu_count()} CPUs)")
    starts = []
    print(f"{'sweep':24s} {'engine':7s} {'runs':>5s} {'failed':>6s} {'wall s':>8s} "
          f"{'runs/s':>8s} {'run s':>7s} {'cpu s':>7s} {'dask/local':>10s}")
    from sil.transport import netns
    try:
        netns.unshare_prefix()
        have_netns = True
    except netns.NetnsUnavailable:
        have_netns = False
    figures = {}
    with tempfile.TemporaryDirectory(prefix="navctl-bench-sweep-") as tmp:
        for name, sw in (("inproc K=500 x100 it", INPROC), ("sil K=100 x5 it", SIL)):
            if sw["mode"] == "sil" and not have_netns:
                print(f"{name:24s} (no private network namespace here: skipped)")
                continue
            acc = {e: {"wall": 0.0, "res": []} for e in ("local", "dask")}
            for i, engine in enumerate(("local", "dask", "dask", "local")):
                tasks = _tasks(sw, pathlib.Path(tmp) / name.split()[0] / f"{engine}{i}", bin_dir)
                wall, got, start = _time(engine, tasks, jobs)
                if engine == "dask":
                    starts.append(start)
                acc[engine]["wall"] += wall
                acc[engine]["res"] += got
            rate = {}
            for engine in ("local", "dask"):
                res, wall = acc[engine]["res"], acc[engine]["wall"]
                n = len(res)
                bad = sum(1 for r in res if r["status"] != "done")
                rate[engine] = n / wall
                per = statistics.median(r["wall_s"] for r in res)
                cpu = statistics.median(r.get("cpu_s", 0.0) for r in res)
                ratio = f"{rate['dask'] / rate['local']:10.2f}" if engine == "dask" else " " * 10
                print(f"{name:24s} {engine:7s} {n:5d} {bad:6d} {wall:8.2f} {rate[engine]:8.2f} "
                      f"{per:7.2f} {cpu:7.2f} {ratio}")
            figures[sw["mode"]] = rate["dask"] / rate["local"]
    print(f"load average after: {_load()}")
    print("(run s: median wall of one run inside a worker; cpu s: median CPU of its processes; "
          "the LocalCluster's start-up, not counted: "
          f"{', '.join(f'{s:.1f}' for s in starts)} s)")
    if "sil" in figures:
        print(f"figure: Dask / local pool, SIL runs per second: {figures['sil']:.2f}x "
              f"(target >= 0.8x); inproc: {figures.get('inproc', float('nan')):.2f}x")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--bin", type=pathlib.Path, default=pathlib.Path("build/host/bin"))
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    run(args.bin, args.jobs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
