"""python -m sil sweep SWEEP.json [--engine local|dask] [--scheduler ADDRESS] [--jobs N] [--out DIR]

A campaign: every point of SWEEP.json's grid and/or random draw, once per seed, in process
(mode inproc: import navctl) or through the SIL (mode sil: node + plant processes, each run in
its own private network namespace), on a local process pool or a Dask cluster. DIR (default
./sweep-NAME, NAME the file's stem) receives results.csv (one row per run, written when the run
finishes), curves.jsonl (the MSE per iteration of each run), runs/<run_id>/ (SIL run folders),
sweep.json and summary.md with its plots. Re-running the same command skips the finished runs.
Exit: 0 every run done, 1 every run recorded but some failed, 2 refused (bad SWEEP.json or
option, DIR of another sweep), 5 no private network namespace (sil mode), 130 interrupted.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import time

from sil.sweep import engines, results, spec, summary


class Progress:
    """The progress line on stderr: runs done/total, failed, estimated time left."""

    def __init__(self, total: int, already: int, failed: int, stream=sys.stderr):
        self.total, self.done, self.failed = total, already, failed
        self.start_done = already
        self.t0 = time.monotonic()
        self.stream = stream
        self.tty = stream.isatty()
        self.last = 0.0
        self.shown = -1

    def update(self, ok: bool, force: bool = False) -> None:
        self.done += 1
        self.failed += 0 if ok else 1
        self.show(force)

    def show(self, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self.last < (0.1 if self.tty else 2.0) and self.done < self.total:
            return
        self.last = now
        self.shown = self.done
        run = self.done - self.start_done
        el = now - self.t0
        left = (el / run * (self.total - self.done)) if run else float("nan")
        eta = "--:--" if left != left else f"{int(left // 60):d}:{int(left % 60):02d}"
        width = 30
        fill = int(width * self.done / self.total) if self.total else width
        bar = "#" * fill + "." * (width - fill)
        line = (f"[{bar}] {self.done}/{self.total} runs, {self.failed} failed, "
                f"{run / el if el > 0 else 0:.1f} runs/s, {eta} left")
        self.stream.write(("\r" + line + " " * 4) if self.tty else line + "\n")
        self.stream.flush()

    def end(self) -> None:
        if self.shown != self.done:
            self.show(force=True)
        if self.tty:
            self.stream.write("\n")


def _parser():
    ap = argparse.ArgumentParser(prog="python -m sil sweep", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep", help="SWEEP.json (sil/README.md, section Campaigns)")
    ap.add_argument("--engine", choices=["local", "dask"], default="local")
    ap.add_argument("--scheduler", help="Dask scheduler address tcp://HOST:8786 (--engine dask; "
                    "default: a LocalCluster of --jobs worker processes)")
    ap.add_argument("--jobs", type=int, help="worker processes (default: the number of CPUs)")
    ap.add_argument("--out", help="output folder (default ./sweep-NAME)")
    ap.add_argument("--bin", help="folder of the host programs (sil mode; default $NAVCTL_BIN "
                    "or build/host/bin, found by each worker)")
    ap.add_argument("--no-summary", action="store_true", help="do not write summary.md")
    ap.add_argument("--quiet", action="store_true", help="no progress line")
    return ap


def main(argv: list) -> int:
    ap = _parser()
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    prog = "sil sweep"
    if args.jobs is not None and not 1 <= args.jobs <= 4096:
        sys.stderr.write(f"{prog}: --jobs must be in 1..4096\n")
        return 2
    if args.scheduler and args.engine != "dask":
        sys.stderr.write(f"{prog}: --scheduler needs --engine dask\n")
        return 2
    try:
        sw = spec.load(args.sweep)
    except spec.SweepError as exc:
        sys.stderr.write(f"{prog}: {args.sweep}: {exc}\n")
        return 2
    jobs = args.jobs or os.cpu_count() or 1
    out = pathlib.Path(args.out or f"sweep-{pathlib.Path(args.sweep).stem}").resolve()
    bin_dir = str(pathlib.Path(args.bin).resolve()) if args.bin else None
    if sw["mode"] == "sil":
        from sil import runner
        from sil.transport import lcm_bus
        b = pathlib.Path(bin_dir) if bin_dir else lcm_bus.default_bin_dir()
        if not (b / "navctl-node").is_file():
            sys.stderr.write(f"{prog}: navctl-node not built in {b} (run make)\n")
            return 2
        if runner.enter_namespace(prog) is not None:
            return 5
    cols = results.columns(sw["keys"], sw["experiment"], sw["mode"])
    try:
        out.mkdir(parents=True, exist_ok=True)
        store = results.Store(out, cols)
    except results.ResultsError as exc:
        sys.stderr.write(f"{prog}: {exc}\n")
        return 2
    except OSError as exc:
        sys.stderr.write(f"{prog}: cannot write {out}: {exc.strerror or exc}\n")
        return 2
    (out / "sweep.json").write_text(json.dumps(sw["raw"], indent=1) + "\n")
    all_tasks = spec.tasks(sw, out, bin_dir)
    todo = [t for t in all_tasks if t["run_id"] not in store.done]
    ids = {t["run_id"] for t in all_tasks}
    failed0 = sum(1 for rid, r in store.done.items() if rid in ids and r["status"] not in summary.OK)
    prog_bar = Progress(len(all_tasks), len(all_tasks) - len(todo), failed0)
    if not args.quiet:
        sys.stderr.write(f"{prog}: {len(all_tasks)} runs ({len(todo)} to do, "
                         f"{len(all_tasks) - len(todo)} already in {out / 'results.csv'}), "
                         f"engine {args.engine}, {jobs} jobs\n")

    def on_result(task, res):
        row = store.add(task, res)
        if not args.quiet:
            prog_bar.update(row["status"] in summary.OK)

    try:
        with engines.Stop() as stop:
            if args.engine == "dask":
                complete = engines.run_dask(todo, jobs, on_result, stop, args.scheduler)
            else:
                complete = engines.run_local(todo, jobs, on_result, stop)
    except RuntimeError as exc:
        store.close()
        sys.stderr.write(f"{prog}: {exc}\n")
        return 2
    except OSError as exc:
        store.close()
        sys.stderr.write(f"{prog}: {exc}\n")
        return 5
    finally:
        if not args.quiet:
            prog_bar.end()
    store.close()
    if not args.no_summary:
        summary.write(out, sw)
    rows = [r for rid, r in store.done.items() if rid in ids]
    n_fail = sum(1 for r in rows if r["status"] not in summary.OK)
    if not complete:
        sys.stderr.write(f"{prog}: interrupted: {len(rows)}/{len(all_tasks)} runs in "
                         f"{out / 'results.csv'}; run the same command again to finish\n")
        return 130
    print(f"sweep {sw.get('name') or out.name}: {len(rows)} runs, {n_fail} failed, results "
          f"{out / 'results.csv'}, summary {out / 'summary.md'}")
    return 1 if n_fail else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
