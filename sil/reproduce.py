"""python -m sil reproduce: the reproduction of the paper's experiments (make sil).

This stage runs the tracker experiment (both laws, alpha = 1, 100 iterations) with
navctl-track and every public planner scenario with all four methods with navctl-plan,
and prints their tables; the outputs go to one folder (out/reproduce-<timestamp>/)."""
import argparse
import csv
import datetime
import json
import os
import pathlib
import subprocess
import sys

from sil import ROOT

GOLDEN = {"conventional": {10: 2.1710991058e-02, 85: 3.2637355879e-05},
          "exponential": {10: 2.0657738515e-02, 85: 4.2932320534e-07}}
PAPER_TABLE1 = {"conventional": {10: 0.025, 15: 0.015, 55: 0.008, 85: 0.003},
                "exponential": {10: 0.005, 15: 7.999e-9, 55: 0.004, 85: 1.637e-7}}
SCENARIOS = ["concave", "I", "L", "U", "3D-1", "3D-2", "3D-3"]
METHODS = ["traditional", "gnron", "conv_vt", "exp_vt"]


def _bin_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get("NAVCTL_BIN", ROOT / "build" / "host" / "bin"))


def run_tracking(out: pathlib.Path, iterations: int, alpha: float) -> dict:
    """Runs navctl-track for both laws; returns {law: [mse per iteration]}."""
    result = {}
    for law in ("conventional", "exponential"):
        path = out / f"track-{law}-alpha{alpha:g}.csv"
        p = subprocess.run([str(_bin_dir() / "navctl-track"), "--law", law, "--alpha", repr(alpha),
                            "--iterations", str(iterations), "--csv", str(path), "--quiet"],
                           capture_output=True, text=True)
        if p.returncode not in (0, 3):
            raise RuntimeError(f"navctl-track failed ({p.returncode}): {p.stderr.strip()}")
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        result[law] = [float(r["mse"]) for r in rows]
    return result


def print_tracking(mse: dict, alpha: float) -> bool:
    print(f"Tracking (SPEC 2.3), alpha = {alpha:g}: MSE per iteration")
    print(f"{'iteration':>9s}  {'conventional':>24s}  {'exponential':>24s}")
    n = max(len(v) for v in mse.values())
    for i in range(n):
        cells = [f"{v[i]:24.17g}" if i < len(v) else f"{'diverged':>24s}" for v in mse.values()]
        print(f"{i + 1:9d}  {cells[0]}  {cells[1]}")
    ok = True
    if alpha == 1.0:
        for law, gold in GOLDEN.items():
            for it, want in gold.items():
                if len(mse[law]) < it:
                    continue
                got = mse[law][it - 1]
                agree = abs(got - want) <= 1e-9 * abs(want) + 1e-15
                ok &= agree
                print(f"golden {law:12s} n={it:<3d} {got:.10e} vs SPEC {want:.10e}: "
                      f"{'agrees' if agree else 'DISAGREES'}; paper's Table 1: "
                      f"{PAPER_TABLE1[law].get(it, float('nan')):g}")
    return ok


def run_planning(out: pathlib.Path) -> list:
    rows = []
    for sc in SCENARIOS:
        for m in METHODS:
            js = out / f"plan-{sc}-{m}.json"
            p = subprocess.run([str(_bin_dir() / "navctl-plan"), str(ROOT / "sil" / "scenarios" / f"{sc}.json"),
                                "--method", m, "--json", str(js)], capture_output=True, text=True)
            if p.returncode not in (0, 1):
                raise RuntimeError(f"navctl-plan {sc} {m} failed ({p.returncode}): {p.stderr.strip()}")
            r = json.loads(js.read_text())
            r["scenario"], r["method"] = sc, m
            rows.append(r)
    return rows


def _fmt(v, spec):
    return "null" if v is None else format(v, spec)


def print_planning(rows: list) -> None:
    print("Planning (SPEC section 2): every public scenario with every method")
    print(f"{'scenario':8s} {'method':12s} {'status':10s} {'iters':>5s} {'length':>9s} "
          f"{'min_dist':>9s} {'turns':>5s} {'Q':>9s} {'n_vt':>4s}")
    for r in rows:
        print(f"{r['scenario']:8s} {r['method']:12s} {r['status']:10s} {r['iterations']:5d} "
              f"{_fmt(r['length'], '9.4f')} {_fmt(r['min_dist'], '9.4f')} {r['turns']:5d} "
              f"{_fmt(r['Q'], '9.5f')} {r['n_vt']:4d}")


def main(argv: list) -> int:
    ap = argparse.ArgumentParser(prog="python -m sil reproduce", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=pathlib.Path, help="output folder (default out/reproduce-<timestamp>)")
    ap.add_argument("--iterations", type=int, default=100, help="tracking iterations (default 100)")
    ap.add_argument("--quick", action="store_true", help="few iterations (a smoke run)")
    args = ap.parse_args(argv)
    iterations = 5 if args.quick else args.iterations
    if iterations < 1:
        ap.error("--iterations must be >= 1")
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    out = args.out or (ROOT / "out" / f"reproduce-{stamp}")
    out.mkdir(parents=True, exist_ok=True)
    mse = run_tracking(out, iterations, 1.0)
    ok = print_tracking(mse, 1.0)
    print()
    if (_bin_dir() / "navctl-plan").exists():
        print_planning(run_planning(out))
        print()
    print(f"outputs in {out}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
