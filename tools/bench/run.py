"""make bench: every benchmark of the project, printed as tables.

Instruction counts come from callgrind (exact and repeatable); wall-clock figures are printed
for scale only and vary with the machine's load."""
import argparse
import importlib
import pathlib
import subprocess
import sys

HERE = pathlib.Path(__file__).resolve().parent

from tools.bench import callgrind


def bench_tracker(bin_dir: pathlib.Path) -> None:
    exe = str(bin_dir / "bench_mfac")
    print("## Tracker (ILC-MFAC): instructions per mfac_step (x86-64, -O2, callgrind)")
    print(f"{'law':14s} {'instr/step':>11s} {'without libm':>13s} {'libm share':>11s} "
          f"{'target':>7s} {'ns/step':>8s} {'steps timed':>12s}")
    for law, target in (("conventional", 100), ("exponential", 400)):
        steps = 20000
        c = callgrind.count([exe, "--law", law, "--steps", str(steps)], "mfac_step")
        per = c["total"] / steps
        nolibm = (c["total"] - c["libm"]) / steps
        timing = subprocess.run([exe, "--law", law, "--steps", "1000000", "--time"], check=True,
                                capture_output=True, text=True).stdout.split()
        ns = float(timing[timing.index("ns_per_step") + 1])
        print(f"{law:14s} {per:11.1f} {nolibm:13.1f} {c['libm'] / steps:11.1f} "
              f"{target:7d} {ns:8.1f} {1000000:12d}")
    print("(mfac_step only: mfac_end_iteration, O(K) once per iteration, is not counted; "
          "ns/step = the loop with the controller minus the same loop replaying its commands)")
    print()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--bin", type=pathlib.Path, default=pathlib.Path("build/host/bin"))
    args = ap.parse_args()
    bench_tracker(args.bin)
    for name in ("family", "pylib", "apf", "nmath", "sil", "can", "rt", "cross"):
        try:
            mod = importlib.import_module(f"tools.bench.{name}")
        except ModuleNotFoundError:
            continue
        mod.run(args.bin)
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
