"""make bench: accuracy and cost of the portable math (firmware/core/nmath), and instructions
per tracker step in each precision and math option (issue 9).

run(bin_dir) prints two tables:
  1. per function and precision: inputs of the full sweep (bench_nmath --sweep, >= 1e6 per
     function and precision, against x86-64 long double libm), max and mean ulp error, and
     instructions per call (callgrind, typical inputs of the core);
  2. instructions per mfac_step (callgrind) for double/float x libm/nmath, both laws.
bin_dir is the host programs' folder (build/host/bin); the variant programs are in the
sibling trees of mk/variants.mk (build/float/bin, build/pmath/bin, build/float-pmath/bin).
"""
import pathlib
import subprocess

HERE = pathlib.Path(__file__).resolve().parent

from tools.bench import callgrind

SWEEP_N = 1000000
CALLS = 20000
STEPS = 20000
FUNCS = ("exp", "atan", "pow", "sin", "cos", "acos")


def _sweep(bin_dir: pathlib.Path):
    p = subprocess.run([str(bin_dir / "bench_nmath"), "--sweep", str(SWEEP_N)], capture_output=True,
                       text=True, timeout=1800)
    rows = {}
    for line in p.stdout.splitlines()[1:]:
        f = line.split()
        rows[(f[0], f[1])] = (int(f[2]), float(f[3]), float(f[4]), f[5], f[6])
    return p.returncode, rows


def _per_call(bin_dir: pathlib.Path, func: str, prec: str) -> float:
    sym = "nm_" + func + ("f" if prec == "float" else "")
    c = callgrind.count([str(bin_dir / "bench_nmath"), "--calls", func, prec, str(CALLS)], sym)
    return c["total"] / CALLS


def run(bin_dir: pathlib.Path) -> None:
    bin_dir = pathlib.Path(bin_dir)
    rc, rows = _sweep(bin_dir)
    print(f"## Portable math (nmath): error against long double libm, {SWEEP_N} inputs per row "
          "(+ ranges the core uses, subnormal results, huge arguments), instructions per call "
          "(x86-64 -O2, callgrind)")
    print(f"{'function':9s} {'precision':9s} {'inputs':>8s} {'max ulp':>8s} {'mean ulp':>9s} "
          f"{'bound':>6s} {'instr/call':>11s}  worst input")
    for func in FUNCS:
        for prec in ("double", "float"):
            n, mx, mean, wx, wy = rows[(func, prec)]
            ipc = _per_call(bin_dir, func, prec)
            worst = f"x={wx}" + (f" y={wy}" if func == "pow" else "")
            print(f"{func:9s} {prec:9s} {n:8d} {mx:8.4f} {mean:9.4f} {'< 1':>6s} {ipc:11.1f}  {worst}")
    print("(all rows within the bound)" if rc == 0 else "SOME ROW EXCEEDS 1 ULP")
    print()
    trees = {"double + libm": bin_dir, "float + libm": bin_dir.parent.parent / "float" / "bin",
             "double + nmath": bin_dir.parent.parent / "pmath" / "bin",
             "float + nmath": bin_dir.parent.parent / "float-pmath" / "bin"}
    print("## Tracker core: instructions per mfac_step (SPEC 2.3 experiment, x86-64 -O2, callgrind)")
    print(f"{'variant':15s} {'law':13s} {'instr/step':>11s} {'of which libm':>14s}")
    for name, d in trees.items():
        exe = d / "nmath_step"
        if not exe.exists():
            print(f"{name:15s} (not built: {exe})")
            continue
        for law in ("conventional", "exponential"):
            c = callgrind.count([str(exe), law, str(STEPS)], "mfac_step")
            print(f"{name:15s} {law:13s} {c['total'] / STEPS:11.1f} {c['libm'] / STEPS:14.1f}")
    print("(float + nmath is what a single-precision FPU target runs; libm counts are glibc's)")
