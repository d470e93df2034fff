"""python -m sil navigate-compare [EXPERIMENT.json] [--laps 50] [--q 0.1] [--laws L1,L2]
                                [--out DIR] [--bin DIR] [--transport lcm|can] [--quiet]

The navigation experiment (default sil/experiments/navigate-U.json: U scenario, exp_vt plan,
K = 200, payload +10 kg from lap 11, both laws) driven by four controllers, each through the
SIL as `python -m sil navigate` runs it:
  SISO x2       two section-1 ILC-MFAC channels (x, y): the default (form cfdl)
  SISO x2 + Q   the same with the ILC Q-filter (pfdl L = 1 per axis, q)
  MIMO 2x2      one 2 x 2 MIMO CFDL controller (form mimo, m = 2; SPEC 6.5)
  MIMO 2x2 + Q  the same with the Q-filter
over --laps laps (default 50). Per lap and per axis: the tracking MSE and max |e| (from the
node's log, SPEC's formula, checked against the node's own); per controller and law: whether
learning stays bounded late in the run (rule in BOUNDED_RULE).

Writes DIR/compare.md (the tables), DIR/compare.csv (every lap), DIR/compare.json,
DIR/nav-compare-mse.png and DIR/nav-compare-max.png, and each run in DIR/<controller>/ (the
navigate run folder). Exit 0 when every run completed every lap, else 1; 2 bad options.
"""
import argparse
import csv
import json
import math
import pathlib
import sys
import tempfile
from typing import List, Optional

from sil import navigate
from sil import runner
from sil import safeio
from sil.transport import lcm_bus

DEFAULT_LAPS = 50
DEFAULT_Q = 0.1
LATE_LAPS = 10     # the laps that are "late in the run": the last 10
TREND_LAPS = 20    # the trend is fitted over the last 20 laps
DRIFT_MAX = 2.0    # late MSE at most this times the best MSE after the payload change
TREND_MAX = 1.10   # and the fitted MSE grows by less than 10 % per 10 laps
BOUNDED_RULE = (f"bounded late in the run = on both axes, every one of the last {LATE_LAPS} laps has "
                f"an MSE at most {DRIFT_MAX:g} x the best MSE after the payload change, and the "
                f"least-squares trend of log MSE over the last {TREND_LAPS} laps grows by less than "
                f"{(TREND_MAX - 1) * 100:.0f} % per 10 laps")
SHOW_LAPS = (1, 5, 10, 11, 12, 15, 20, 30, 40, 50)


def variants(q: float) -> List[tuple]:
    """(slug, name, experiment changes) of the four controllers."""
    return [("siso", "SISO x2", {}),
            ("siso-q", f"SISO x2 + Q (q {q:g})", {"q": q}),
            ("mimo", "MIMO 2x2", {"form": "mimo"}),
            ("mimo-q", f"MIMO 2x2 + Q (q {q:g})", {"form": "mimo", "q": q})]


def trend_per_10(values: List[Optional[float]]) -> Optional[float]:
    """Factor by which the least-squares fit of log10(values) against the lap grows per 10
    laps (None with fewer than 3 positive values)."""
    pts = [(i, math.log10(v)) for i, v in enumerate(values) if v is not None and v > 0]
    if len(pts) < 3:
        return None
    n = len(pts)
    mx = sum(p[0] for p in pts) / n
    my = sum(p[1] for p in pts) / n
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    sxy = sum((p[0] - mx) * (p[1] - my) for p in pts)
    return 10 ** (10 * sxy / sxx)


def boundedness(mse: List[Optional[float]], payload_lap: int) -> dict:
    """Late-run figures of one axis' per-lap MSE: best after the payload change (lap and
    value), the worst of the last LATE_LAPS laps, their ratio (drift), the trend over the last
    TREND_LAPS laps, and whether both stay within the rule."""
    n = len(mse)
    after = [(i + 1, v) for i, v in enumerate(mse) if i + 1 >= payload_lap and v is not None]
    late = [v for v in mse[max(0, n - LATE_LAPS):] if v is not None]
    if not after or len(late) < min(LATE_LAPS, n) or n < TREND_LAPS:
        return {"best_after": None, "best_lap": None, "late_max": None, "drift": None,
                "trend_per_10": None, "bounded": None}
    best_lap, best = min(after, key=lambda p: p[1])
    late_max = max(late)
    tr = trend_per_10(mse[n - TREND_LAPS:])
    drift = late_max / best if best > 0 else math.inf
    return {"best_after": best, "best_lap": best_lap, "late_max": late_max, "drift": drift,
            "trend_per_10": tr, "bounded": bool(drift <= DRIFT_MAX and tr is not None and tr < TREND_MAX)}


def summarize(r: dict, payload_lap: int) -> dict:
    """The comparison's figures of one run (one controller, one law)."""
    out = {"status": r["status"], "laps_done": r["laps_done"], "laps_requested": r["laps_requested"],
           "node_mse_agrees": r["node_mse_agrees"], "min_clearance": r["min_clearance"],
           "wall_time_s": r["wall_time_s"]}
    for axis in ("x", "y"):
        out[axis] = boundedness(r[f"mse_{axis}"], payload_lap)
        mx = [v for v in r[f"max_abs_e_{axis}"][-LATE_LAPS:] if v is not None]
        out[axis]["late_max_abs_e"] = max(mx) if mx else None
    bx, by = out["x"]["bounded"], out["y"]["bounded"]
    out["bounded"] = None if bx is None or by is None else bool(bx and by and r["status"] == "done")
    return out


def run(raw: dict, out_dir: pathlib.Path, bin_dir, q: float = DEFAULT_Q,
        transport: str = "lcm", log=print) -> dict:
    """The four controllers on the experiment raw (an experiment file's keys, without a
    controller) into out_dir; returns the comparison (also written to out_dir/compare.json,
    .csv, .md and the plots). NavError on a bad experiment."""
    out_dir = pathlib.Path(out_dir)
    exp = navigate.effective(dict(raw))
    out_dir.mkdir(parents=True, exist_ok=True)
    payload_lap = int(exp["plant"].get("payload_lap", 11))
    res = {"experiment": exp["name"], "laps": exp["laps"], "K": exp["K"], "q": q,
           "payload_lap": payload_lap, "laws": exp["laws"], "transport": transport,
           "rule": BOUNDED_RULE, "controllers": {}}
    for slug, name, changes in variants(q):
        e = navigate.effective({**raw, **changes})
        log(f"navigate-compare: {name}: {exp['laps']} laps x {len(exp['laws'])} laws ...")
        m = navigate.run_experiment(e, out_dir / slug, bin_dir, transport=transport)
        res["controllers"][slug] = {
            "name": name, "controller": e.get("controller"),
            "laws": {law: {"metrics": {k: m["laws"][law][k] for k in
                                       ("mse_x", "mse_y", "max_abs_e_x", "max_abs_e_y", "status",
                                        "exit_code", "laps_done", "min_clearance")},
                           "summary": summarize(m["laws"][law], payload_lap)}
                     for law in exp["laws"]}}
    (out_dir / "compare.json").write_text(json.dumps(res, indent=1) + "\n")
    write_csv(res, out_dir / "compare.csv")
    from sil.report import plots_nav
    res["plots"] = [plots_nav.compare_per_lap(res, "mse", out_dir / "nav-compare-mse.png").name,
                    plots_nav.compare_per_lap(res, "max", out_dir / "nav-compare-max.png").name]
    (out_dir / "compare.md").write_text("\n".join(report_lines(res)) + "\n")
    return res


def write_csv(res: dict, path: pathlib.Path) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["controller", "law", "lap", "mse_x", "mse_y", "max_abs_e_x", "max_abs_e_y"])
        for slug, c in res["controllers"].items():
            for law, d in c["laws"].items():
                mt = d["metrics"]
                for i in range(len(mt["mse_x"])):
                    w.writerow([slug, law, i + 1] + [repr(mt[k][i]) if mt[k][i] is not None else ""
                                                     for k in ("mse_x", "mse_y", "max_abs_e_x", "max_abs_e_y")])


def _g(v, spec=".3g") -> str:
    return "-" if v is None else format(v, spec)


def report_lines(res: dict, plot_dir: str = "") -> List[str]:
    """Markdown of the comparison: per-lap MSE and max |e| at the laps of SHOW_LAPS, the
    late-run figures and the verdict per controller and law (plots under plot_dir, relative
    to the Markdown file)."""
    L = ["## Navigation: SISO x2 against MIMO 2x2, with and without the ILC Q-filter", "",
         f"Experiment {res['experiment']}: {res['laps']} laps of K = {res['K']}, payload +10 kg from "
         f"lap {res['payload_lap']}, Q-filter q = {res['q']:g}, laws {', '.join(res['laws'])}"
         + (" (over CAN FD)" if res.get("transport") == "can" else " (over LCM)")
         + ". Every run is `python -m sil navigate` with the controller's options; per-lap values "
         "come from the node's log (SPEC's MSE, equal to the node's own). Every lap of every run "
         "is in compare.csv.", ""]
    laps = [n for n in SHOW_LAPS if n <= res["laps"]]
    for law in res["laws"]:
        L += [f"### {law} law: MSE per axis x / y (m^2) and max |e| x / y (m) per lap", "",
              "| controller | " + " | ".join(f"lap {n}" for n in laps) + " |",
              "| --- |" + " --- |" * len(laps)]
        for c in res["controllers"].values():
            mt = c["laws"][law]["metrics"]
            cells = []
            for n in laps:
                i = n - 1
                if i < len(mt["mse_x"]):
                    cells.append(f"{_g(mt['mse_x'][i])} / {_g(mt['mse_y'][i])}<br>"
                                 f"{_g(mt['max_abs_e_x'][i], '.2f')} / {_g(mt['max_abs_e_y'][i], '.2f')}")
                else:
                    cells.append("-")
            L.append(f"| {c['name']} | " + " | ".join(cells) + " |")
        L.append("")
    L += ["### Late in the run", "", f"Rule: {res['rule']}.", "",
          "| controller | law | status | best MSE after the payload (lap) x / y | worst of the last "
          f"{LATE_LAPS} laps x / y | drift x / y | trend per 10 laps x / y | max abs e, last {LATE_LAPS} laps x / y | bounded |",
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for c in res["controllers"].values():
        for law in res["laws"]:
            s = c["laws"][law]["summary"]
            x, y = s["x"], s["y"]
            verdict = {True: "yes", False: "**no**", None: "-"}[s["bounded"]]
            L.append(f"| {c['name']} | {law} | {s['status']} {s['laps_done']}/{s['laps_requested']} | "
                     f"{_g(x['best_after'])} ({x['best_lap']}) / {_g(y['best_after'])} ({y['best_lap']}) | "
                     f"{_g(x['late_max'])} / {_g(y['late_max'])} | {_g(x['drift'])} / {_g(y['drift'])} | "
                     f"{_g(x['trend_per_10'])} / {_g(y['trend_per_10'])} | "
                     f"{_g(x['late_max_abs_e'])} / {_g(y['late_max_abs_e'])} | {verdict} |")
    L.append("")
    for p in res.get("plots", []):
        L.append(f"![{p}]({plot_dir}{p})")
    L.append("")
    return L


def report_section(out_dir, experiment=navigate.DEFAULT_EXPERIMENT, bin_dir=None,
                   laps: int = DEFAULT_LAPS, q: float = DEFAULT_Q) -> tuple:
    """For the reproduction report (over LCM): the comparison of the experiment over laps into
    out_dir/navigate-compare; returns (Markdown lines with the plots' paths relative to
    out_dir, True when every run completed every lap)."""
    out_dir = pathlib.Path(out_dir)
    raw = safeio.load_json(experiment)
    raw["laps"] = laps
    bin_dir = pathlib.Path(bin_dir or lcm_bus.default_bin_dir()).resolve()
    res = run(raw, out_dir / "navigate-compare", bin_dir, q, "lcm", log=lambda *_: None)
    ok = all(d["summary"]["status"] == "done" for c in res["controllers"].values()
             for d in c["laws"].values())
    return report_lines(res, "navigate-compare/"), ok


def main(argv: list) -> int:
    ap = argparse.ArgumentParser(prog="python -m sil navigate-compare", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("experiment", nargs="?", default=str(navigate.DEFAULT_EXPERIMENT))
    ap.add_argument("--laps", type=int, default=DEFAULT_LAPS, help="laps per run (default 50)")
    ap.add_argument("--q", type=float, default=DEFAULT_Q, help="the Q-filter weight (default 0.1)")
    ap.add_argument("--laws", help="comma-separated subset of the experiment's laws")
    ap.add_argument("--out", help="output folder (created; default a new temporary folder)")
    ap.add_argument("--bin", help="host programs' folder (default $NAVCTL_BIN or build/host/bin)")
    ap.add_argument("--transport", choices=["lcm", "can"], default="lcm")
    ap.add_argument("--quiet", action="store_true")
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    try:
        raw = safeio.load_json(args.experiment)
        if not isinstance(raw, dict):
            raise navigate.NavError("the experiment must be a JSON object")
        if "form" in raw or any(k in raw for k in navigate.FAMILY_KEYS):
            raise navigate.NavError("form: the comparison sets the controller itself (remove form, q, ...)")
        raw["laps"] = args.laps
        if args.laws:
            raw["laws"] = args.laws.split(",")
        if not (math.isfinite(args.q) and 0 < args.q <= 0.25):
            raise navigate.NavError("q: invalid parameter q (0 < q <= 0.25 for the comparison)")
        exp = navigate.effective(dict(raw))
        if exp["laps"] < TREND_LAPS:
            raise navigate.NavError(f"laps: at least {TREND_LAPS} (the late-run rule)")
    except safeio.InputError as exc:
        sys.stderr.write(f"sil navigate-compare: {exc}\n")
        return 2
    except (navigate.NavError, TypeError, ValueError, OverflowError) as exc:
        sys.stderr.write(f"sil navigate-compare: {exc}\n")
        return 2
    bin_dir = pathlib.Path(args.bin).resolve() if args.bin else lcm_bus.default_bin_dir()
    if not (bin_dir / "navctl-node").is_file():
        sys.stderr.write(f"sil navigate-compare: navctl-node not built in {bin_dir} (run make)\n")
        return 2
    if args.transport == "lcm" and runner.enter_namespace("sil navigate-compare") is not None:
        return 5
    runner.handle_stop_signals()
    try:
        out = (safeio.check_out_dir(args.out) if args.out is not None
               else pathlib.Path(tempfile.mkdtemp(prefix="navctl-navcmp-")))
    except safeio.InputError as exc:
        sys.stderr.write(f"sil navigate-compare: {exc}\n")
        return 2
    try:
        res = run(raw, out, bin_dir, args.q, args.transport,
                  log=(lambda *_: None) if args.quiet else print)
    except runner.VmError as exc:
        sys.stderr.write(f"sil navigate-compare: {exc}\n")
        return 5
    if not args.quiet:
        print("\n".join(report_lines(res)))
    print(f"navigate-compare: {out / 'compare.md'}")
    ok = all(d["summary"]["status"] == "done" for c in res["controllers"].values() for d in c["laws"].values())
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
