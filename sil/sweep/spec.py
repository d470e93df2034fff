"""SWEEP.json: reading, checking and expanding a campaign (issue 21).

    {"experiment": "track", "base": {"K": 50, "iterations": 5},
     "grid": {"alpha": [0.5, 1], "law": ["conventional", "exponential"]},
     "random": {"n": 10, "ranges": {"eta": [0.5, 1.5]}, "seed": 0},
     "seeds": [1, 2], "mode": "inproc"}

experiment: track | plan | navigate; base: an experiment in that kind's file format; grid: the
product of its lists; random: n points drawn uniformly in ranges ([lo, hi]; integer keys draw
integers) by Python's random.Random(seed) (the same points on every machine); with both, every
grid point is combined with every random point. seeds: each point runs once per seed. mode:
inproc (import navctl, no processes) or sil (node + plant processes, each run in its own private
network namespace). Optional: name, description, threshold (the MSE of iters_to_threshold,
default 1e-3). Anything else is refused (SweepError, exit 2) before any run starts.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import pathlib
import random as _random

from sil.sweep import kinds

TOP_KEYS = {"experiment", "base", "grid", "random", "seeds", "mode", "name", "description",
            "threshold"}
RANDOM_KEYS = {"n", "ranges", "seed"}
MODES = ("inproc", "sil")
MAX_RUNS = 1_000_000


class SweepError(ValueError):
    """A malformed SWEEP.json (exit code 2); the message names the key."""


def _reject_duplicates(pairs):
    out = {}
    for k, v in pairs:
        if k in out:
            raise SweepError(f"duplicate key {k!r}")
        out[k] = v
    return out


def _const(name):
    raise SweepError(f"{name} is not JSON (numbers must be finite)")


def load(path) -> dict:
    """The checked sweep of the file at path (SweepError naming the key)."""
    try:
        with open(path, "rb") as f:
            raw = f.read(4 * 1024 * 1024 + 1)
    except OSError as exc:
        raise SweepError(f"cannot read {path}: {exc.strerror or exc}") from None
    if len(raw) > 4 * 1024 * 1024:
        raise SweepError(f"{path}: larger than 4 MiB")
    try:
        data = json.loads(raw.decode("utf-8"), object_pairs_hook=_reject_duplicates,
                          parse_constant=_const)
    except UnicodeDecodeError:
        raise SweepError(f"{path}: not UTF-8 text") from None
    except json.JSONDecodeError as exc:
        raise SweepError(f"{path}: not JSON: {exc}") from None
    return check(data, pathlib.Path(path).resolve().parent)


def check(data, base_dir: pathlib.Path = pathlib.Path(".")) -> dict:
    """The sweep dict checked and resolved: {experiment, mode, base, keys, points, seeds,
    threshold, name, raw}; every point is validated by its kind (the runs cannot be refused
    later for their configuration)."""
    if not isinstance(data, dict):
        raise SweepError("a sweep is a JSON object")
    unknown = sorted(set(data) - TOP_KEYS)
    if unknown:
        raise SweepError(f"unknown key {unknown[0]!r} (known: {', '.join(sorted(TOP_KEYS))})")
    for k in ("experiment", "base", "seeds", "mode"):
        if k not in data:
            raise SweepError(f"missing key {k!r}")
    exp = data["experiment"]
    if exp not in kinds.KINDS:
        raise SweepError(f"experiment: {exp!r} is not one of {', '.join(kinds.KINDS)}")
    kind = kinds.KINDS[exp]
    mode = data["mode"]
    if mode not in MODES:
        raise SweepError(f"mode: {mode!r} is not one of {', '.join(MODES)}")
    if mode not in kind.MODES:
        raise SweepError(f"mode: {exp} runs in {' or '.join(kind.MODES)} mode only")
    for k in ("name", "description"):
        if k in data and not isinstance(data[k], str):
            raise SweepError(f"{k} must be a string")
    threshold = data.get("threshold", 1e-3)
    if isinstance(threshold, bool) or not isinstance(threshold, (int, float)) \
            or not math.isfinite(threshold) or threshold < 0:
        raise SweepError("threshold must be a finite number >= 0")
    seeds = data["seeds"]
    if not isinstance(seeds, list) or not seeds:
        raise SweepError("seeds must be a non-empty list of integers")
    for s in seeds:
        if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s < 2 ** 63:
            raise SweepError(f"seeds: {s!r} is not an integer in 0..2^63-1")
    if len(set(seeds)) != len(seeds):
        raise SweepError("seeds: repeated seed")
    base = data["base"]
    if not isinstance(base, dict):
        raise SweepError("base must be an object (an experiment in the kind's file format)")
    try:
        base = kind.check_base(base, base_dir)
    except kinds.KindError as exc:
        raise SweepError(f"base: {exc}") from None

    grid = data.get("grid")
    rnd = data.get("random")
    if grid is None and rnd is None:
        raise SweepError("grid or random is required (a sweep of no parameter: grid {} is refused)")
    keys = []
    grid_points = [{}]
    if grid is not None:
        if not isinstance(grid, dict) or not grid:
            raise SweepError("grid: an empty grid (an object of non-empty lists is needed)")
        for k, values in grid.items():
            if not isinstance(values, list) or not values:
                raise SweepError(f"grid.{k}: an empty grid axis (a non-empty list is needed)")
            _key(kind, k, "grid")
            reprs = [json.dumps(v, sort_keys=True) for v in values]
            if len(set(reprs)) != len(reprs):
                raise SweepError(f"grid.{k}: repeated value")
            keys.append(k)
        grid_points = [dict(zip(grid, combo)) for combo in itertools.product(*grid.values())]
    rnd_points = [{}]
    if rnd is not None:
        rnd_points, rkeys = _random_points(rnd, kind, set(keys))
        keys += rkeys
    points = [{**g, **r} for g in grid_points for r in rnd_points]
    if len(points) * len(seeds) > MAX_RUNS:
        raise SweepError(f"more than {MAX_RUNS} runs")
    resolved = []
    for p in points:
        try:
            resolved.append(kind.resolve(base, p, mode))
        except kinds.KindError as exc:
            raise SweepError(f"point {json.dumps(p, sort_keys=True)}: {exc}") from None
    return {"experiment": exp, "mode": mode, "base": base, "keys": keys, "points": points,
            "configs": resolved, "seeds": list(seeds), "threshold": float(threshold),
            "name": data.get("name", ""), "raw": data}


def _key(kind, k, where: str):
    try:
        return kind.check_key(k)
    except kinds.KindError as exc:
        raise SweepError(f"{where}.{k}: {exc}") from None


def _random_points(rnd, kind, grid_keys: set):
    if not isinstance(rnd, dict):
        raise SweepError("random must be an object {n, ranges[, seed]}")
    unknown = sorted(set(rnd) - RANDOM_KEYS)
    if unknown:
        raise SweepError(f"random: unknown key {unknown[0]!r} (known: n, ranges, seed)")
    n = rnd.get("n")
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_RUNS:
        raise SweepError(f"random.n must be an integer in 1..{MAX_RUNS}")
    seed = rnd.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise SweepError("random.seed must be an integer")
    ranges = rnd.get("ranges")
    if not isinstance(ranges, dict) or not ranges:
        raise SweepError("random.ranges: an empty range set (an object {key: [lo, hi]} is needed)")
    kinds_of = {}
    for k, r in ranges.items():
        if k in grid_keys:
            raise SweepError(f"random.ranges.{k}: also a grid key")
        typ = _key(kind, k, "random.ranges")
        if typ not in (int, float):
            raise SweepError(f"random.ranges.{k}: not a numeric key")
        if (not isinstance(r, list) or len(r) != 2
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                       for v in r)):
            raise SweepError(f"random.ranges.{k}: a range is [lo, hi] of two finite numbers")
        lo, hi = r
        if lo > hi:
            raise SweepError(f"random.ranges.{k}: lo {lo!r} > hi {hi!r}")
        if typ is int and (lo != int(lo) or hi != int(hi)):
            raise SweepError(f"random.ranges.{k}: an integer key needs integer bounds")
        kinds_of[k] = typ
    rng = _random.Random(seed)
    pts = []
    for _ in range(n):
        p = {}
        for k, (lo, hi) in ranges.items():
            p[k] = rng.randint(int(lo), int(hi)) if kinds_of[k] is int else rng.uniform(lo, hi)
        pts.append(p)
    return pts, list(ranges)


def run_id(sweep: dict, config: dict, seed: int) -> str:
    """16 hex digits: the SHA-256 of the kind, the mode, the resolved run configuration (base
    and point) and the seed; stable across re-runs, engines and machines."""
    canon = json.dumps({"experiment": sweep["experiment"], "mode": sweep["mode"],
                        "config": config, "seed": seed}, sort_keys=True, separators=(",", ":"),
                       default=str)
    return hashlib.sha256(canon.encode()).hexdigest()[:16]


def tasks(sweep: dict, out_dir: pathlib.Path, bin_dir: str) -> list:
    """The runs of a sweep: one task dict per (point, seed), in grid order then seed order."""
    out = []
    for point, config in zip(sweep["points"], sweep["configs"]):
        for seed in sweep["seeds"]:
            rid = run_id(sweep, config, seed)
            out.append({"run_id": rid, "experiment": sweep["experiment"], "mode": sweep["mode"],
                        "point": point, "config": config, "seed": seed,
                        "threshold": sweep["threshold"], "bin_dir": bin_dir,
                        "run_dir": str(out_dir / "runs" / rid)})
    return out
