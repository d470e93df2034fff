"""python -m sil reproduce: the whole reproduction of the paper (make sil).

Tracking for both laws at alpha 0.3, 0.5, 1 and 2 (100 iterations each) and every public
planner scenario with all four methods; then the plots and report.md. Output: one folder
(out/reproduce-<timestamp>/ by default) with report.md and the plots at its root and one run
folder per run inside; its path is printed at the end.

--transport inproc runs the host programs navctl-track and navctl-plan (controller and
plant in one process); other transports run node and plant processes over a bus."""
import argparse
import concurrent.futures
import csv
import datetime
import json
import os
import pathlib
import subprocess
import sys
import time

from sil import ROOT, __version__
from sil import transports
from sil.navigate import report_lines
from sil.report import plots
from sil.report.paper import build_report
from sil.scenario import load as load_scenario

GOLDEN = {"conventional": {10: 2.1710991058e-02, 85: 3.2637355879e-05},
          "exponential": {10: 2.0657738515e-02, 85: 4.2932320534e-07}}
LAWS = ("conventional", "exponential")
ALPHAS = (0.3, 0.5, 1.0, 2.0)
SCENARIOS = ("concave", "I", "L", "U", "3D-1", "3D-2", "3D-3")
METHODS = ("traditional", "gnron", "conv_vt", "exp_vt")
TRACE_ITERATIONS = (1, 10, 100)
# Over CAN (software-emulated VM) a tracking step costs about 7 ms with the Python plant and
# about 2.5 ms with the C plant twin (the same arithmetic and bits): the default over CAN is
# the C twin with the full 100 iterations (the report's header names the plant);
# --plant-impl python --iterations N runs the Python plant.
CAN_ITERATIONS = 100


def bin_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get("NAVCTL_BIN", ROOT / "build" / "host" / "bin"))


def scenario_path(name: str) -> pathlib.Path:
    return ROOT / "sil" / "scenarios" / f"{name}.json"


# ----------------------------------------------------------------------------- runs
def track_inproc(law: str, alpha: float, iterations: int, run_dir: pathlib.Path,
                 plant_impl: str = "c") -> dict:
    """One tracking run with navctl-track (its plant is the C twin; plant_impl is ignored);
    returns metrics (status, mse, max_abs_e) + traces."""
    run_dir.mkdir(parents=True, exist_ok=True)
    csv_path, trace_path = run_dir / "iterations.csv", run_dir / "trace.csv"
    p = subprocess.run([str(bin_dir() / "navctl-track"), "--law", law, "--alpha", repr(alpha),
                        "--iterations", str(iterations), "--csv", str(csv_path),
                        "--trace", str(trace_path), "--quiet"], capture_output=True, text=True)
    if p.returncode not in (0, 3):
        raise RuntimeError(f"navctl-track {law} alpha {alpha}: exit {p.returncode}: {p.stderr.strip()}")
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    traces = {}
    with open(trace_path, newline="") as f:
        for r in csv.DictReader(f):
            n = int(r["iteration"])
            if n in TRACE_ITERATIONS or n == iterations:
                y, yd = traces.setdefault(n, ([], []))
                y.append(float(r["y"]))
                yd.append(float(r["yd"]))
    trace_path.unlink()  # large; the per-iteration CSV and metrics.json stay
    m = {"status": "done" if p.returncode == 0 else "diverged",
         "mse": [float(r["mse"]) for r in rows], "max_abs_e": [float(r["max_abs_e"]) for r in rows]}
    (run_dir / "metrics.json").write_text(json.dumps(m, indent=1) + "\n")
    (run_dir / "summary.txt").write_text(p.stdout.strip().splitlines()[-1] + "\n")
    m["traces"] = traces
    return m


def plan_inproc(scenario: str, method: str, run_dir: pathlib.Path) -> dict:
    """One planner run with navctl-plan; returns its metrics JSON."""
    run_dir.mkdir(parents=True, exist_ok=True)
    js = run_dir / "metrics.json"
    p = subprocess.run([str(bin_dir() / "navctl-plan"), str(scenario_path(scenario)), "--method", method,
                        "--json", str(js)], capture_output=True, text=True)
    if p.returncode not in (0, 1):
        raise RuntimeError(f"navctl-plan {scenario} {method}: exit {p.returncode}: {p.stderr.strip()}")
    (run_dir / "summary.txt").write_text(p.stdout)
    return json.loads(js.read_text())


RUNNERS = {"inproc": (track_inproc, plan_inproc)}


def available_transports() -> dict:
    """The transports this build can run: inproc and the SIL transports (sil.transports)."""
    return {**RUNNERS, **transports.RUNNERS}


# ----------------------------------------------------------------------------- main
def golden_lines(mse1: dict, reference=None) -> list:
    """SPEC's golden MSEs against the run's (alpha 1). reference (transports.golden_reference:
    a float PIL target): each value is checked bit for bit against reference(law, n), the
    float build of the same arithmetic; SPEC's binary64 value is then shown for comparison."""
    out = []
    for law, gold in GOLDEN.items():
        for it, want in gold.items():
            series = mse1.get(law, [])
            if len(series) < it:
                continue
            got = series[it - 1]
            if reference is not None:
                ref = reference(law, it)
                ok = float(got).hex() == float(ref).hex()
                out.append((ok, f"golden {law:12s} n={it:<3d} {got:.10e} vs {reference.label} "
                                f"{ref:.10e}: {'agrees' if ok else 'DISAGREES'} (SPEC, binary64: "
                                f"{want:.10e}, relative {abs(got - want) / abs(want):.1e})"))
                continue
            ok = abs(got - want) <= 1e-9 * abs(want) + 1e-15
            out.append((ok, f"golden {law:12s} n={it:<3d} {got:.10e} vs SPEC {want:.10e}: "
                            f"{'agrees' if ok else 'DISAGREES'}"))
    return out


def main(argv: list) -> int:
    ap = argparse.ArgumentParser(prog="python -m sil reproduce", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=pathlib.Path, help="output folder (default out/reproduce-<timestamp>)")
    ap.add_argument("--iterations", type=int, default=None,
                    help=f"tracking iterations (default 100; {CAN_ITERATIONS} over CAN, see CAN_ITERATIONS)")
    ap.add_argument("--quick", action="store_true", help="a short run: 5 iterations, alpha 1 only")
    ap.add_argument("--transport", default=None,
                    help="inproc, or a SIL transport (default: lcm when available, else inproc)")
    ap.add_argument("--jobs", type=int, default=2, help="runs in parallel (default 2)")
    ap.add_argument("--plant-impl", choices=("python", "c"), default=None,
                    help="tracking plant process over a bus: python (default) or its C twin "
                    "(the default over CAN, see CAN_ITERATIONS)")
    ap.add_argument("--version", action="version", version=f"sil reproduce {__version__}")
    args = ap.parse_args(argv)
    runners = available_transports()
    transport = args.transport or ("lcm" if "lcm" in runners else "inproc")
    if transport not in runners:
        ap.error(f"transport {transport!r} is not available (have: {', '.join(sorted(runners))})")
    if args.plant_impl is None:
        args.plant_impl = "c" if transport == "can" else "python"
    iterations = 5 if args.quick else (args.iterations if args.iterations is not None else
                                       (CAN_ITERATIONS if transport == "can" else 100))
    if iterations < 1 or args.jobs < 1:
        ap.error("--iterations and --jobs must be >= 1")
    alphas = (1.0,) if args.quick else ALPHAS
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    from sil import runner, safeio
    try:  # the output folder, before any run (exit 2)
        out = safeio.check_out_dir(args.out or (ROOT / "out" / f"reproduce-{stamp}")).resolve()
    except safeio.InputError as exc:
        sys.stderr.write(f"sil reproduce: {exc}\n")
        return 2
    runner.handle_stop_signals()  # INT, TERM, HUP: the runs stop (exit 5), nothing new starts
    track_run, plan_run = runners[transport]

    jobs = [("track", law, a) for a in alphas for law in LAWS] + \
           [("plan", sc, m) for sc in SCENARIOS for m in METHODS]
    t0 = time.monotonic()
    results = {"transport": transport if transport == "inproc" else
               f"{transport} (node and plant processes; tracking plant: {args.plant_impl})"
               + (f"; CAN FD on vcan0 in one VM boot, {iterations} tracking iterations"
                  + (" (fewer than the paper's 100)" if iterations < 100 else "")
                  if transport == "can" else ""),
               "tracking": {}, "plans": {}, "traces": {}}
    done = 0
    errors = []
    image_mse = {}

    def submit(pool, job):
        kind, a, b = job
        if kind == "track":
            return pool.submit(track_run, a, b, iterations, out / f"track-{a}-alpha{b:g}", args.plant_impl)
        return pool.submit(plan_run, a, b, out / f"plan-{a}-{b}")

    def outcomes():
        if transport == "can":  # every run in one boot of the CAN VM
            print(f"{len(jobs)} runs over CAN in one VM boot ...", flush=True)
            try:
                yield from transports.batch_can(jobs, iterations, out, args.plant_impl)
            except Exception as exc:  # noqa: BLE001 - the VM is not ready, ...
                for j in jobs:
                    yield j, exc
            return
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
            futures = {submit(pool, j): j for j in jobs}
            for fut in concurrent.futures.as_completed(futures):
                try:
                    yield futures[fut], fut.result()
                except Exception as exc:  # noqa: BLE001
                    yield futures[fut], exc

    if True:
        for (kind, a, b), r in outcomes():
            done += 1
            label = f"track {a} alpha {b:g}" if kind == "track" else f"plan {a} {b}"
            try:
                if isinstance(r, Exception):
                    raise r
            except Exception as exc:  # a failed run is reported, the others go on
                errors.append(f"{label}: {exc}")
                print(f"[{done:2d}/{len(jobs)}] {label}: FAILED ({exc})", flush=True)
                continue
            if kind == "track":
                results["tracking"].setdefault(b, {})[a] = r["mse"]
                if b == 1.0 and "pil" in r:  # the image's own MSE (its real type), for the check
                    image_mse[a] = r["pil"]["node_mse"]
                if b == 1.0:
                    results["traces"][a] = r.get("traces", {})
                status = f"{r['status']}, {len(r['mse'])} iterations"
            else:
                results["plans"][(a, b)] = r
                status = f"{r['status']} in {r['iterations']} iterations"
            print(f"[{done:2d}/{len(jobs)}] {label}: {status} ({time.monotonic() - t0:.1f} s)", flush=True)

    results["plans"] = {k: results["plans"][k] for k in sorted(results["plans"],
                        key=lambda k: (SCENARIOS.index(k[0]), METHODS.index(k[1])))}
    results["plots"] = make_plots(out, results)
    results["wall_s"] = time.monotonic() - t0
    report = build_report(results)
    try:  # navigation (issue 11): both laws after the others, its plots and section appended
        if transport == "can":  # (its own VM boot, after the others)
            print("navigation over CAN (both laws) ...", flush=True)
        nav_lines, nav_ok = report_lines(out, transport=transport)
        report += "\n" + "\n".join(nav_lines)
        if not nav_ok:
            errors.append("navigate: a law did not complete every lap safely (see report.md)")
    except Exception as exc:  # reported, the rest of the report stands
        errors.append(f"navigate: {exc}")
    (out / "report.md").write_text(report)
    reference = transports.golden_reference(transport)
    gl = golden_lines(image_mse if reference is not None else results["tracking"].get(1.0, {}),
                      reference)
    for _, line in gl:
        print(line)
    for e in errors:
        print("error:", e)
    print(f"report: {out / 'report.md'}")
    print(out)
    return 0 if not errors and all(ok for ok, _ in gl) else 1


def make_plots(out: pathlib.Path, results: dict) -> list:
    """Writes the PNGs into out; returns their file names (for the report)."""
    names = []
    for law, traces in results["traces"].items():
        if traces:
            names.append(plots.tracking(traces, out / f"tracking-{law}.png",
                                        f"{law} law, alpha 1: y against yd").name)
    curves = {(law, a): mse for a, laws in results["tracking"].items() for law, mse in laws.items()}
    if curves:
        names.append(plots.mse_curves(curves, out / "mse.png").name)
    for sc in SCENARIOS:
        paths = {m: r for (s, m), r in results["plans"].items() if s == sc}
        if not paths:
            continue
        scen = load_scenario(scenario_path(sc))
        raw = json.loads(scenario_path(sc).read_text())
        if raw["dim"] == 2:
            names.append(plots.path_2d(raw, paths, out / f"path-{sc}.png").name)
        else:
            names.append(plots.path_3d(raw, paths, out / f"path-{sc}.png").name)
        turn_deg = scen.planner["turn_deg"]
        names.append(plots.turning({m: r["path"] for m, r in paths.items() if "vt" in m},
                                   out / f"turning-{sc}.png", turn_deg,
                                   f"{sc}: turning angle along the path").name)
    return names


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
