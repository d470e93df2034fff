"""Planner benchmark (make bench, via tools/bench/run.py): callgrind instructions per apf_step
against the number of sources (0, 16, 64, 256), per method and dimension, and the cost per
source (slope of a least-squares line through the four points, and the 0 -> 256 difference).
Target: under 60 instructions per source for gnron and the virtual-target methods on x86-64
at -O2. The bench program (tools/bench/bench_apf.c) repeats one step at a fixed position with
every source inside Po, so each count is exact and repeatable."""
from __future__ import annotations

import pathlib
import subprocess
import sys

from tools.bench import callgrind

METHODS = ("traditional", "gnron", "conv_vt", "exp_vt")
SOURCES = (0, 16, 64, 256)
STEPS = 2000
TARGET = 60.0


def _slope(xs, ys) -> float:
    n = len(xs)
    mx = sum(xs) / n
    my = sum(ys) / n
    sxx = sum((x - mx) * (x - mx) for x in xs)
    sxy = sum((x - mx) * (y - my) for x, y in zip(xs, ys))
    return sxy / sxx


def measure(bin_dir: pathlib.Path, method: str, dim: int, n: int, steps: int = STEPS) -> float:
    """Instructions per apf_step call (apf_step and its callees, libm included)."""
    exe = str(pathlib.Path(bin_dir) / "bench_apf")
    c = callgrind.count([exe, "--method", method, "--dim", str(dim), "--sources", str(n),
                         "--steps", str(steps)], "apf_step")
    return c["total"] / steps


def ns_per_step(bin_dir: pathlib.Path, method: str, dim: int, n: int) -> float:
    exe = str(pathlib.Path(bin_dir) / "bench_apf")
    out = subprocess.run([exe, "--method", method, "--dim", str(dim), "--sources", str(n),
                          "--steps", "200000", "--time"], check=True, capture_output=True,
                         text=True).stdout.split()
    return float(out[out.index("ns_per_step") + 1])


def run(bin_dir: pathlib.Path) -> None:
    """Prints the planner table."""
    bin_dir = pathlib.Path(bin_dir)
    print("## Planner (APF): instructions per apf_step vs number of sources "
          "(x86-64, -O2, callgrind)")
    head = " ".join(f"{'n=' + str(n):>9s}" for n in SOURCES)
    print(f"{'method':12s} {'dim':>3s} {head} {'per src':>8s} {'0->256':>8s} {'target':>7s} "
          f"{'ns@256':>7s}")
    for dim in (2, 3):
        for m in METHODS:
            counts = [measure(bin_dir, m, dim, n) for n in SOURCES]
            slope = _slope(SOURCES, counts)
            diff = (counts[-1] - counts[0]) / SOURCES[-1]
            target = "-" if m == "traditional" else ("ok" if slope < TARGET else "MISS")
            ns = ns_per_step(bin_dir, m, dim, SOURCES[-1])
            cols = " ".join(f"{c:9.1f}" for c in counts)
            print(f"{m:12s} {dim:3d} {cols} {slope:8.2f} {diff:8.2f} {target:>7s} {ns:7.0f}")
    print(f"(target < {TARGET:.0f} instructions per source for gnron, conv_vt, exp_vt; traditional "
          "reported for comparison; ns = wall clock, for scale only)")


if __name__ == "__main__":
    run(pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "build/host/bin"))
