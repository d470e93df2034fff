"""DIR/results.csv and DIR/curves.jsonl: append-only, one record per finished run.

A record is written, flushed and fsync'ed as soon as its run finishes (in the process that
owns the folder; workers only return results), so that SIGINT, SIGTERM or a lost worker lose
no finished row. On opening, a torn last line (the process was killed while writing it) is cut
off; the run ids of the complete rows are the finished runs, which a re-run skips.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import pathlib

FIXED_BEFORE = ["run_id"]
FIXED_AFTER = ["seed", "status", "exit_code", "final_mse", "final_mse_hex", "iterations_done",
               "iters_to_threshold", "wall_s", "error"]
EXTRA = ["iterations", "length", "min_dist", "Q"]  # plan runs
# SIL runs: the messages' re-sends and the plant's injected faults (sil/sweep/kinds.py)
LINK = ["resends", "duplicates", "stale", "malformed", "answers_dropped", "answers_corrupted",
        "answers_held"]


class ResultsError(RuntimeError):
    """DIR holds the results of another sweep (other columns)."""


def columns(keys: list, experiment: str, mode: str = "inproc") -> list:
    cols = FIXED_BEFORE + list(keys) + FIXED_AFTER
    if experiment == "plan":
        cols += EXTRA
    if mode == "sil":
        cols += LINK
    return cols


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _cut_torn(path: pathlib.Path) -> None:
    """Drops an incomplete last line (no newline) left by a killed writer."""
    if not path.is_file():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        keep = data.rfind(b"\n") + 1
        with open(path, "r+b") as f:
            f.truncate(keep)
            os.fsync(f.fileno())


class Store:
    def __init__(self, out_dir: pathlib.Path, cols: list):
        self.dir = pathlib.Path(out_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.csv_path = self.dir / "results.csv"
        self.curve_path = self.dir / "curves.jsonl"
        self.cols = cols
        _cut_torn(self.csv_path)
        _cut_torn(self.curve_path)
        self.done = {}
        if self.csv_path.is_file() and self.csv_path.stat().st_size > 0:
            with open(self.csv_path, newline="") as f:
                rd = csv.reader(f)
                header = next(rd, None)
                if header != cols:
                    raise ResultsError(f"{self.csv_path}: its columns are of another sweep "
                                       f"({','.join(header or [])}); use another --out")
                for row in rd:
                    if len(row) == len(cols):
                        self.done[row[0]] = dict(zip(cols, row))
        self._csv = open(self.csv_path, "a", newline="")
        if self.csv_path.stat().st_size == 0:
            self._write_line(self._csv, cols)
        self._curves = open(self.curve_path, "a")

    @staticmethod
    def _write_line(f, values) -> None:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(values)
        f.write(buf.getvalue())
        f.flush()
        os.fsync(f.fileno())

    def add(self, task: dict, res: dict) -> dict:
        """Writes the row (and the curve) of a finished run; returns the row."""
        mse = res.get("mse") or []
        final = mse[-1] if mse else math.nan
        thr = task["threshold"]
        hit = next((i for i, m in enumerate(mse, 1) if m == m and m <= thr), None)
        row = {"run_id": task["run_id"], "seed": task["seed"], "status": res["status"],
               "exit_code": res.get("exit_code"),
               "final_mse": final if mse else None,
               "final_mse_hex": float(final).hex() if mse else None,
               "iterations_done": len(mse) if task["experiment"] != "plan" else None,
               "iters_to_threshold": hit, "wall_s": round(res.get("wall_s", 0.0), 6),
               "error": (res.get("error") or "").replace("\n", " ")[:300]}
        for k in task["point"]:
            row[k] = task["point"][k]
        for k, v in (res.get("extra") or {}).items():
            row[k] = v
        text = {c: _fmt(row.get(c)) for c in self.cols}
        # the curve first: a row in results.csv always has its curve
        self._curves.write(json.dumps({"run_id": task["run_id"],
                                       "mse": [m if m == m and abs(m) != math.inf else None
                                               for m in mse]}) + "\n")
        self._curves.flush()
        os.fsync(self._curves.fileno())
        self._write_line(self._csv, [text[c] for c in self.cols])
        self.done[task["run_id"]] = text
        return text

    def close(self) -> None:
        for f in (self._csv, self._curves):
            try:
                f.close()
            except OSError:
                pass


def read_rows(out_dir) -> list:
    """The rows of DIR/results.csv (dicts of text)."""
    with open(pathlib.Path(out_dir) / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def read_curves(out_dir) -> dict:
    """run_id -> MSE per iteration (None where not finite), the last record of each id."""
    out = {}
    p = pathlib.Path(out_dir) / "curves.jsonl"
    if not p.is_file():
        return out
    for line in p.read_text().splitlines():
        try:
            d = json.loads(line)
        except ValueError:
            continue
        out[d["run_id"]] = d["mse"]
    return out
