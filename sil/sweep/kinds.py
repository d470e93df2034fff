"""The experiment kinds of a sweep: how a base experiment and a point become one run's
configuration (checked before anything runs), and how a run is executed in each mode.

execute(task) is what a worker runs (a local pool process or a Dask worker): it never raises;
a run that fails is a result with its status and error text. Its result has the row's fields
and the per-iteration MSE curve (track: per iteration; navigate: per lap, mean of x and y;
plan: none).
"""
from __future__ import annotations

import math
import os
import pathlib
import time
import traceback


class KindError(ValueError):
    """A bad base experiment, key or value of a point (the sweep is refused, exit 2)."""


# ------------------------------------------------------------------ loss faults (every kind)
FAULT_PREFIX = "faults."  # a grid / random key "faults.drop_prob": the base's "faults" object's


def _fault_key(k: str):
    from sil.transport import faults
    typ = faults.LOSS_KEYS.get(k[len(FAULT_PREFIX):])
    if typ is None:
        raise KindError(f"unknown fault {k!r} (known: "
                        f"{', '.join(FAULT_PREFIX + n for n in sorted(faults.LOSS_KEYS))})")
    return typ


def _with_faults(base: dict, point: dict) -> dict:
    """point with its faults.NAME keys merged into a "faults" object over the base's."""
    names = {k[len(FAULT_PREFIX):]: v for k, v in point.items() if k.startswith(FAULT_PREFIX)}
    if not names:
        return point
    out = {k: v for k, v in point.items() if not k.startswith(FAULT_PREFIX)}
    out["faults"] = {**(base.get("faults") or {}), **names}
    return out


LINK_COLUMNS = ["resends", "duplicates", "stale", "malformed", "answers_dropped",
                "answers_corrupted", "answers_held"]  # = sil/sweep/results.py LINK


def link_counts(run_dir) -> dict:
    """The message-loss columns of a SIL run (results.csv): the node's counters (its last
    `counters ...` line in node.out: re-sends, duplicates, stale, malformed) and the faults the
    plant injected (its exit line in plant.err: dropped, corrupted, held; 0 without faults);
    None when a file or line is missing."""
    out = dict.fromkeys(LINK_COLUMNS)
    d = pathlib.Path(run_dir)
    node = _last_line(d / "node.out", lambda ln: ln.startswith("counters "))
    plant = _last_line(d / "plant.err", lambda ln: ": exit " in ln)
    for line, keys, col in ((node, ("resends", "duplicates", "stale", "malformed"), "{}"),
                            (plant, ("dropped", "corrupted", "held"), "answers_{}")):
        if line is None:
            continue
        p = line.split()
        kv = {p[i]: p[i + 1] for i in range(len(p) - 1)}
        for k in keys:
            v = kv.get(k, "0" if line is plant else None)
            out[col.format(k)] = int(v) if v is not None and v.isdigit() else None
    return out


def _last_line(path: pathlib.Path, want):
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError:
        return None
    return next((ln for ln in reversed(lines) if want(ln)), None)


def _check_faults(cfg: dict) -> dict:
    from sil.transport import faults
    try:
        return faults.check_loss(cfg.get("faults"))
    except ValueError as exc:
        raise KindError(str(exc)) from None


def _num_ok(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


# ------------------------------------------------------------------ track
class Track:
    """SPEC 2.3 tracking: base in sil/track.py's experiment file format (its keys)."""
    MODES = ("inproc", "sil")

    @staticmethod
    def _mod():
        from sil import track
        return track

    @classmethod
    def check_key(cls, k):
        t = cls._mod()
        if k == "seed":
            raise KindError("seed is not swept here: the sweep's seeds list gives each run's seed")
        if k.startswith(FAULT_PREFIX):
            return _fault_key(k)
        if k not in t.ALL_KEYS:
            raise KindError(f"unknown key {k!r} of a track experiment (known: "
                            f"{', '.join(sorted(t.ALL_KEYS))})")
        return t.ALL_KEYS[k][0]

    @classmethod
    def check_base(cls, base: dict, base_dir: pathlib.Path) -> dict:
        t = cls._mod()
        out = {}
        for k, v in base.items():
            if k in t.INFO_KEYS:
                continue
            cls.check_key(k)
            try:
                out[k] = t._check_value(k, v)
            except t.ExperimentError as exc:
                raise KindError(str(exc)) from None
        return out

    @classmethod
    def resolve(cls, base: dict, point: dict, mode: str) -> dict:
        t = cls._mod()
        for k, v in point.items():
            cls.check_key(k)
        try:
            point = _with_faults(base, point)
            exp = t.effective(base, point)
        except t.ExperimentError as exc:
            raise KindError(str(exc)) from None
        if mode == "inproc":
            if exp.get("faults"):
                raise KindError("faults: message loss needs mode sil (no messages in process)")
            import navctl
            try:  # the core's own range check, before anything runs
                navctl.Tracker(**_tracker_args(exp))
            except navctl.ParameterError as exc:
                raise KindError(str(exc)) from None
            if not exp["diverge_limit"] > 0 or exp["iterations"] < 1:
                raise KindError("diverge_limit must be > 0 and iterations >= 1")
        return exp

    @staticmethod
    def run(task: dict) -> dict:
        exp = {**task["config"], "seed": task["seed"]}  # the realism options' seed
        if task["mode"] == "inproc":
            import navctl
            realism = {k: exp[k] for k in ("noise_sigma", "disturbance_sigma", "y0_sigma",
                                           "ak_sigma") if exp[k] > 0.0}
            if realism:
                realism["seed"] = exp["seed"]
            r = navctl.track(plant=exp["plant"], a_k=exp["a_k"], iterations=exp["iterations"],
                             diverge_limit=exp["diverge_limit"], **_tracker_args(exp), **realism)
            rc = 0 if r.status == "done" else 3
            return {"status": r.status, "exit_code": rc, "mse": [float(x) for x in r.mse],
                    "error": r.message if rc else ""}
        from sil import track
        m = track.run_experiment(exp, pathlib.Path(task["run_dir"]), task["bin_dir"])
        return {"status": m["status"], "exit_code": m["exit_code"],
                "mse": [math.nan if x is None else x for x in m["mse"]],
                "error": m.get("error", "") or "", "extra": link_counts(task["run_dir"])}


def _tracker_args(exp: dict) -> dict:
    args = {k: exp[k] for k in ("law", "alpha", "eta", "rho", "mu", "beta", "phi1", "eps", "K")}
    args["lambda_"] = exp["lambda"]
    return args


# ------------------------------------------------------------------ plan
class Plan:
    """The APF planner: base {"scenario": NAME|PATH, "method": M, PLANNER_KEY: value, ...};
    every other key is a planner key of the scenario (navctl-plan's --set) or a robot plant
    realism option (noise_sigma, disturbance_sigma, y0_sigma; the run's seed is the sweep's).
    Sweepable: method, scenario, the planner keys and the realism options."""
    MODES = ("inproc", "sil")

    @staticmethod
    def check_key(k):
        from sil import plan, scenario
        if k == "method" or k == "scenario":
            return str
        _no_seed(k)
        if k.startswith(FAULT_PREFIX):
            return _fault_key(k)
        if k == "faults":
            return dict
        if k in plan.REALISM_KEYS:
            return float
        if k not in scenario.PLANNER_KEYS:
            raise KindError(f"unknown planner key {k!r} (known: method, scenario, "
                            f"{', '.join(sorted(scenario.PLANNER_KEYS))})")
        kind = scenario.PLANNER_KEYS[k][0]
        return {"side": str, "int": int}.get(kind, float)

    @classmethod
    def check_base(cls, base: dict, base_dir: pathlib.Path) -> dict:
        out = dict(base)
        out.setdefault("method", "exp_vt")
        if "scenario" not in out or not isinstance(out["scenario"], str):
            raise KindError("scenario: a public scenario name or a file path (string) is needed")
        p = pathlib.Path(out["scenario"])
        if not p.is_absolute() and (base_dir / p).is_file():
            out["scenario"] = str((base_dir / p).resolve())
        return out

    @classmethod
    def resolve(cls, base: dict, point: dict, mode: str) -> dict:
        from sil import plan
        cfg = {**base, **_with_faults(base, point)}
        loss = _check_faults(cfg)
        cfg.pop("faults", None)
        method = cfg.pop("method")
        scen = cfg.pop("scenario")
        if not isinstance(method, str) or not isinstance(scen, str):
            raise KindError("method and scenario are strings")
        path = plan.scenario_path(scen)
        realism = {k: cfg.pop(k) for k in plan.REALISM_KEYS if k in cfg}
        for k in realism:
            cls.check_key(k)
        overrides = {k: _set_text(v) for k, v in cfg.items()}
        try:
            plan.load(path, method, overrides)
            realism = plan.check_realism(realism)
        except plan.PlanError as exc:
            raise KindError(str(exc)) from None
        out = {"scenario": str(path), "method": method, "set": overrides}
        if realism:  # (absent when off: the run ids of before issue 21)
            out["realism"] = {k: v for k, v in realism.items() if k != "seed"}
        if loss:
            if mode == "inproc":
                raise KindError("faults: message loss needs mode sil (no messages in process)")
            out["faults"] = loss
        return out

    @staticmethod
    def run(task: dict) -> dict:
        cfg = task["config"]
        realism = {**cfg["realism"], "seed": task["seed"]} if cfg.get("realism") else {}
        if task["mode"] == "inproc":
            import navctl
            r = navctl.Planner(cfg["scenario"]).plan(cfg["method"], **cfg["set"], **realism)
            status = r["status"]
            rc = 0 if status == "reached" else 1
        else:
            from sil import plan
            r = plan.run_plan(cfg["scenario"], cfg["method"], task["run_dir"], task["bin_dir"],
                              cfg["set"], realism=realism, loss=cfg.get("faults"),
                              loss_seed=task["seed"])
            status, rc = r["status"], r["exit_code"]
        extra = {k: r.get(k) for k in ("iterations", "length", "min_dist", "Q")}
        if task["mode"] == "sil":
            extra.update(link_counts(task["run_dir"]))
        return {"status": status, "exit_code": rc, "mse": [], "error": r.get("error", "") or "",
                "extra": extra}


def _no_seed(k):
    if k == "seed":
        raise KindError("seed is not swept here: the sweep's seeds list gives each run's seed")


def _set_text(v) -> str:
    if isinstance(v, float):
        return repr(v)
    return str(v)


# ------------------------------------------------------------------ navigate
class Navigate:
    """Navigation (plan + ILC-MFAC laps on the mecanum plant), SIL only: base in
    sil/navigate.py's experiment format; sweepable: its top-level keys, "law" (one law per run)
    and the tracker gains (alpha, eta, ...). final_mse is the last lap's mean of the x and y
    MSE."""
    MODES = ("sil",)

    @staticmethod
    def check_key(k):
        from sil import navigate
        if k == "law":
            return str
        _no_seed(k)
        if k.startswith(FAULT_PREFIX):
            return _fault_key(k)
        if k in navigate.TRACKER_KEYS:
            return float
        if k in navigate.EXPERIMENT_KEYS - {"name", "description", "laws", "tracker"}:
            return {"K": int, "laps": int, "resend_ms": int, "timeout_ms": int}.get(k, float)
        raise KindError(f"unknown key {k!r} of a navigate experiment")

    @classmethod
    def check_base(cls, base: dict, base_dir: pathlib.Path) -> dict:
        from sil import navigate
        for k in base:
            _no_seed(k)
        try:
            navigate.effective(base)
        except (navigate.NavError, TypeError, ValueError) as exc:
            raise KindError(str(exc)) from None
        return dict(base)

    @classmethod
    def resolve(cls, base: dict, point: dict, mode: str) -> dict:
        from sil import navigate
        raw = {**base, "tracker": dict(base.get("tracker") or {})}
        for k, v in point.items():
            cls.check_key(k)
            if k == "law":
                raw["laws"] = [v]
            elif k.startswith(FAULT_PREFIX):
                raw["faults"] = {**(raw.get("faults") or {}), k[len(FAULT_PREFIX):]: v}
            elif k in navigate.TRACKER_KEYS:
                raw["tracker"][k] = v
            else:
                raw[k] = v
        try:
            exp = navigate.effective(raw)
        except (navigate.NavError, TypeError, ValueError) as exc:
            raise KindError(str(exc)) from None
        if len(exp["laws"]) != 1:
            raise KindError("a navigate run drives one law: sweep \"law\" or give base.laws one law")
        return exp

    @staticmethod
    def run(task: dict) -> dict:
        from sil import navigate
        exp = task["config"]
        if navigate.realism_of(exp):  # the realism options' seed: the run's
            exp = {**exp, "seed": task["seed"]}
        m = navigate.run_experiment(exp, task["run_dir"], task["bin_dir"], jobs=1)
        r = m["laws"][exp["laws"][0]]
        curve = [math.nan if (x is None or y is None) else (x + y) / 2.0
                 for x, y in zip(r["mse_x"], r["mse_y"])]
        return {"status": r["status"], "exit_code": r["exit_code"], "mse": curve,
                "error": r.get("error", "") or "",
                "extra": link_counts(pathlib.Path(task["run_dir"]) / exp["laws"][0])}


KINDS = {"track": Track, "plan": Plan, "navigate": Navigate}


WARM = {"track": ("navctl", "sil.track"), "plan": ("navctl", "sil.plan"),
        "navigate": ("sil.navigate",)}


def warm_up(experiment: str = "track", mode: str = "inproc") -> str:
    """A worker's start: imports the modules the kind's runs import and, for SIL runs, probes
    the private namespace launcher (sil/transport/netns.py, cached per process), so that no run
    pays for either; returns the worker's host:pid."""
    import importlib
    for name in WARM.get(experiment, ()):
        importlib.import_module(name)
    if mode == "sil":
        from sil.transport import netns
        try:
            netns.unshare_prefix()
        except netns.NetnsUnavailable:
            pass  # (the runs say so in their rows)
    return f"{os.uname().nodename}:{os.getpid()}"


def _children_cpu_s() -> float:
    import resource
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def execute_many(tasks: list) -> list:
    """execute() of each task in order (a Dask task of several short inproc runs)."""
    return [execute(t) for t in tasks]


def execute(task: dict) -> dict:
    """Runs one task (spec.tasks) in this process; returns its result (never raises)."""
    t0 = time.monotonic()
    c0 = _children_cpu_s()
    try:
        res = KINDS[task["experiment"]].run(task)
    except Exception as exc:  # noqa: BLE001 - a failed run is a row with its status
        res = {"status": "error", "exit_code": None, "mse": [],
               "error": f"{type(exc).__name__}: {exc}".splitlines()[0][:300],
               "traceback": traceback.format_exc()[-2000:]}
    res["wall_s"] = time.monotonic() - t0
    res["cpu_s"] = _children_cpu_s() - c0  # the run's processes (node, plant, launcher)
    res["run_id"] = task["run_id"]
    res["worker"] = f"{os.uname().nodename}:{os.getpid()}"
    return res
