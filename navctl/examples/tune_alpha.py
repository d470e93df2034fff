"""Tune the tracker's alpha over a grid for both laws and plot the final MSE.

    python -m navctl.examples.tune_alpha [--points 40] [--iterations 100] [--out alpha.png]

Each point is one whole SPEC 2.3 experiment (navctl.track: the firmware's tracker and the
benchmark plant, in C, bit-identical to navctl-track); the runs go to a thread pool, since
navctl.track releases the GIL. A diverged run is plotted as a gap and listed as such."""
import argparse
import concurrent.futures
import os
import time

import numpy as np

import navctl


def sweep(alphas, law, iterations):
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        runs = list(pool.map(lambda a: navctl.track(law=law, alpha=float(a), iterations=iterations),
                             alphas))
    return np.array([r.mse[-1] if r.status == "done" else np.nan for r in runs])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=40, help="grid points (default 40)")
    ap.add_argument("--lo", type=float, default=0.0, help="smallest alpha (default 0)")
    ap.add_argument("--hi", type=float, default=4.0, help="largest alpha (default 4)")
    ap.add_argument("--iterations", type=int, default=100, help="ILC iterations per run")
    ap.add_argument("--out", default="tune_alpha.png", help="figure file (default tune_alpha.png)")
    args = ap.parse_args(argv)

    alphas = np.linspace(args.lo, args.hi, args.points)
    t0 = time.perf_counter()
    final = {law: sweep(alphas, law, args.iterations) for law in ("conventional", "exponential")}
    dt = time.perf_counter() - t0
    steps = 2 * args.points * args.iterations * 500
    print(f"{2 * args.points} runs, {steps} tracker steps in {dt:.2f} s")
    print(f"{'alpha':>8s}  {'conventional':>14s}  {'exponential':>14s}")
    for i, a in enumerate(alphas):
        print(f"{a:8.3f}  {final['conventional'][i]:14.6e}  {final['exponential'][i]:14.6e}")
    for law, v in final.items():
        if np.all(np.isnan(v)):
            print(f"{law}: every run diverged")
            continue
        i = int(np.nanargmin(v))
        print(f"best {law}: alpha {alphas[i]:.3f}, final MSE {v[i]:.6e}")

    import matplotlib
    matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for law, v in final.items():
        ax.semilogy(alphas, v, marker="o", markersize=3, label=law)
    ax.set_xlabel("alpha")
    ax.set_ylabel(f"MSE at iteration {args.iterations}")
    ax.set_title("ILC-MFAC on the SPEC 2.3 plant (navctl.track)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
