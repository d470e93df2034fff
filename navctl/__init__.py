"""navctl: the firmware's C tracker and planner as a Python library, bit for bit.

    import navctl
    r = navctl.track(law="exponential", alpha=1.0, iterations=85)   # SPEC 2.3 in C
    r.status, r.mse[-1]                                             # 'done', 4.29323...e-07

    t = navctl.Tracker(law="conventional", K=500)                   # your own plant
    u = t.step(y, yd_next)            # K times, then
    t.end_iteration(y_last); t.metrics()                            # (mse, max_abs_e)

    p = navctl.Planner("concave")     # a public scenario, a file or a dict (SPEC's format)
    res = p.plan("exp_vt", kappa=40)  # navctl-plan's JSON keys; res["path"] is a numpy array

The numbers come from firmware/core compiled with the project's flags (navctl._core, double;
navctl._core_f, float): the same bits as navctl-track and navctl-plan. Bad parameters raise
navctl.ParameterError (a ValueError) naming the parameter, from the core's own check.

Threads: navctl.track and Planner.plan release the GIL and share no state, so they run in
parallel from a thread pool. Each Tracker/PlannerSession method holds the GIL for its whole call,
so calls on one object never interleave; an object has one iteration in progress, so share it
between threads only with your own ordering. Tracker and Planner pickle as their configuration.
"""
from __future__ import annotations

import abc
import json
import math
import os
import pathlib
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from navctl._errors import (InputError, NavctlError, NumericError, ParameterError,  # noqa: F401
                            ScenarioError, StateError)
from navctl import _core

try:
    from navctl import _core_f
except ImportError:  # a build without the float variant
    _core_f = None

__all__ = ["Tracker", "track", "TrackResult", "Planner", "PlannerSession", "scenarios",
           "REALS", "NavctlError", "ParameterError", "InputError", "StateError",
           "NumericError", "ScenarioError", "__version__"]

try:
    from importlib.metadata import version as _dist_version
    __version__ = _dist_version("navctl")
except Exception:  # noqa: BLE001 - not installed as a distribution (a bare checkout)
    __version__ = _core.CORE_VERSION

_BUILDS = {"double": _core}
if _core_f is not None:
    _BUILDS["float"] = _core_f
REALS = tuple(_BUILDS)
K_CAPACITY = _core.K_CAPACITY


def _build(real: str):
    try:
        return _BUILDS[real]
    except (KeyError, TypeError):
        raise ParameterError(f"invalid parameter real (one of {', '.join(REALS)})", 0,
                             "real") from None


# ------------------------------------------------------------------------------ tracker

class Tracker(abc.ABC):
    """Tracker(*, law="conventional", alpha=1.0, eta=1.0, rho=0.2, lambda_=1.0, mu=2.0,
    beta=0.4, phi1=0.4, eps=0.01, K=500, u_lim=None, real="double")

    The firmware's ILC-MFAC tracker (firmware/core/mfac). Every keyword is a SPEC section 1
    parameter with SPEC's default (lambda is spelled lambda_; Tracker(**{"lambda": 2}) works
    too); u_lim is the actuator limit without windup (None: none); real selects the core's
    real type ("double" or "float"). The object is the C type of that build:

        step(y, yd_next) -> u        k = 1..K
        end_iteration(y_last)        after K steps
        metrics() -> (mse, max_abs_e) of the last ended iteration
        reset(), iterations_done, k, K, law, u_lim, real, config
        save_state() -> bytes, load_state(bytes)   the firmware's learned-state format

    A value SPEC rejects raises ParameterError naming it (mfac_validate's code). The MFAC
    family (form, L, m) will be keywords of this class.
    """

    def __new__(cls, *, law: str = "conventional", alpha: float = 1.0, eta: float = 1.0,
                rho: float = 0.2, lambda_: float = 1.0, mu: float = 2.0, beta: float = 0.4,
                phi1: float = 0.4, eps: float = 0.01, K: int = 500, u_lim: Optional[float] = None,
                real: str = "double", **more):
        # SPEC's defaults, spelled out for help() and editors (tests check that they are the
        # core's mfac_config_default); every value is checked by the core, not here
        args = {"law": law, "alpha": alpha, "eta": eta, "rho": rho, "lambda_": lambda_, "mu": mu,
                "beta": beta, "phi1": phi1, "eps": eps, "K": K, "u_lim": u_lim, **more}
        if "lambda" in more:      # Tracker(**{"lambda": 2}): the C side takes either spelling
            args.pop("lambda_")
        return _build(real).Tracker(**args)


for _b in _BUILDS.values():
    Tracker.register(_b.Tracker)


@dataclass
class TrackResult:
    """The outcome of navctl.track: status "done" or "diverged" (a result, not an exception),
    mse and max_abs_e per completed iteration, and with trace=True the steps of every
    iteration run: y[k], yd[k] for k = 1..K+1 and u[k] for k = 1..K (u[K+1] is NaN), as rows
    of K+1 (NaN after a divergence). message says why a run diverged."""
    status: str
    mse: np.ndarray
    max_abs_e: np.ndarray
    params: dict
    message: str = ""
    y: Optional[np.ndarray] = None
    yd: Optional[np.ndarray] = None
    u: Optional[np.ndarray] = None

    def __repr__(self) -> str:
        last = f", final_mse={self.final_mse!r}" if self.mse.shape[0] else ""
        return (f"TrackResult(status={self.status!r}, iterations_done={self.iterations_done}"
                f"{last}{', trace' if self.y is not None else ''})")

    @property
    def iterations_done(self) -> int:
        return int(self.mse.shape[0])

    @property
    def final_mse(self) -> float:
        return float(self.mse[-1]) if self.mse.shape[0] else math.nan


def track(plant: str = "paper", a_k: str = "paper", iterations: int = 100, *,
          law: str = "conventional", alpha: float = 1.0, eta: float = 1.0, rho: float = 0.2,
          lambda_: float = 1.0, mu: float = 2.0, beta: float = 0.4, phi1: float = 0.4,
          eps: float = 0.01, K: int = 500, diverge_limit: float = 1e6,
          trace: bool = False, real: str = "double", **more) -> TrackResult:
    """The whole SPEC 2.3 experiment in C, as navctl-track runs it, with the GIL released.

    Keywords are navctl-track's options with '-' written '_': law, alpha, eta, rho, lambda_
    (lambda), mu, beta, phi1, eps, K, iterations, a_k (paper|hou|zero|const:V), plant
    (paper|script), diverge_limit. trace=True also returns y, yd, u per step; real="float"
    runs the float build of the core."""
    core = _build(real)
    args = {"plant": plant, "a_k": a_k, "iterations": iterations, "law": law, "alpha": alpha,
            "eta": eta, "rho": rho, "lambda_": lambda_, "mu": mu, "beta": beta, "phi1": phi1,
            "eps": eps, "K": K, "diverge_limit": diverge_limit, **more}
    if "lambda" in more:          # track(**{"lambda": 2}): the C side takes either spelling
        args.pop("lambda_")
    rc, n_done, message, b_mse, b_mx, b_y, b_yd, b_u, n_rows = core.track(args, bool(trace))
    mse = np.frombuffer(b_mse, dtype=np.float64, count=n_done)
    mx = np.frombuffer(b_mx, dtype=np.float64, count=n_done)
    res = TrackResult("done" if rc == 0 else "diverged", mse, mx, {**args, "real": real}, message)
    if trace:
        K = int(args["K"])
        shape = (n_rows, K + 1)
        res.y = np.frombuffer(b_y, dtype=np.float64, count=n_rows * (K + 1)).reshape(shape)
        res.yd = np.frombuffer(b_yd, dtype=np.float64, count=n_rows * (K + 1)).reshape(shape)
        res.u = np.frombuffer(b_u, dtype=np.float64, count=n_rows * (K + 1)).reshape(shape)
    return res


# ------------------------------------------------------------------------------ planner

def _scenario_dir() -> pathlib.Path:
    """sil/scenarios, found without importing sil (the harness package)."""
    import importlib.util
    spec = importlib.util.find_spec("sil")
    if spec is None or not spec.submodule_search_locations:
        raise ScenarioError("the public scenarios are not installed (package sil)", -1)
    return pathlib.Path(list(spec.submodule_search_locations)[0]) / "scenarios"


def scenarios() -> list:
    """The names of the public scenarios that ship with navctl (SPEC section 2)."""
    return sorted(p.stem for p in _scenario_dir().glob("*.json"))


def _scenario_bytes(scenario) -> bytes:
    if isinstance(scenario, dict):
        return json.dumps(scenario, allow_nan=True).encode()
    if isinstance(scenario, (bytes, bytearray)):
        return bytes(scenario)
    if isinstance(scenario, (str, os.PathLike)):
        p = pathlib.Path(scenario)
        if p.is_file():
            return p.read_bytes()
        if isinstance(scenario, str) and os.sep not in scenario and not scenario.endswith(".json"):
            pub = _scenario_dir() / f"{scenario}.json"
            if pub.is_file():
                return pub.read_bytes()
            raise ScenarioError(f"unknown scenario {scenario!r} (a file, a dict or one of "
                                f"{', '.join(scenarios())})", -1)
        raise ScenarioError(f"cannot read file: {scenario}", -1)
    raise TypeError(f"scenario must be a path, a public name or a dict, not {type(scenario).__name__}")


def _set_value(name: str, v) -> str:
    """An override as navctl-plan's --set NAME=VALUE (repr: the float's exact digits)."""
    if not isinstance(name, str):
        raise TypeError("override names are strings")
    if isinstance(v, bool):
        return f"{name}={v}"           # refused by the scenario loader, naming the key
    if isinstance(v, (int, np.integer)):
        return f"{name}={int(v)}"
    if isinstance(v, (float, np.floating)):
        return f"{name}={float(v)!r}"
    return f"{name}={v}"


PLAN_REALISM_KEYS = ("seed", "noise_sigma", "disturbance_sigma", "y0_sigma")


class Planner:
    """Planner(scenario, real="double"): the firmware's APF planner on a scenario (a file
    path, a public name such as "concave" or "3D-1", or a dict in SPEC's format).

        plan(method, **overrides) -> dict   the whole plan in C (GIL released), with
            navctl-plan's JSON keys and values (scenario, method, status, iterations, length,
            min_dist, turn_deg, turns, turns_by_deg, Q, n_vt, vt_steps, path); path is an
            (n, dim) numpy array; overrides are --set's names (kappa=40, vt_side="cw"), and
            the robot plant's realism options seed, noise_sigma, disturbance_sigma, y0_sigma
            (off by default; sil/sim/plan_run.h: the same bits as `python -m sil plan`).
        session(method, **overrides) -> PlannerSession   one apf_step at a time.
    """

    def __init__(self, scenario, real: str = "double"):
        self._core = _build(real)
        self.real = real
        self._text = _scenario_bytes(scenario)
        # loaded once now, so that a malformed file fails here with navctl-plan's message;
        # the ranges are checked per plan, after the overrides (navctl-plan's order)
        self.name, self.dim = self._core.scenario_info(self._text)

    def _sets(self, overrides: dict) -> list:
        return [_set_value(k, v) for k, v in overrides.items()]

    def plan(self, method: str, **overrides) -> dict:
        realism = {k: overrides.pop(k) for k in PLAN_REALISM_KEYS if k in overrides}
        r = self._core.plan(self._text, method, self._sets(overrides), realism)
        dim = r.pop("dim")
        r["path"] = np.frombuffer(r["path"], dtype=np.float64).reshape(-1, dim)
        return r

    def session(self, method: str, **overrides) -> "PlannerSession":
        return PlannerSession(self._core.PlannerSession(self._text, method, self._sets(overrides)))

    def __reduce__(self):
        return (_planner_from_bytes, (self._text, self.real))

    def __repr__(self) -> str:
        return f"navctl.Planner({self.name!r}, real={self.real!r})"


def _planner_from_bytes(text: bytes, real: str) -> Planner:
    return Planner(text, real)


class PlannerSession:
    """The planner one pass at a time (SPEC's plan loop body, apf_step): for users who sense
    their own world.

        s = navctl.Planner("U").session("exp_vt")
        X = s.start
        while True:
            out = s.step(X)                # or s.step(X, sources=my_sensed_points)
            if out["status"] != "moving": break
            X = out["next"]

    sense(X) and clearance(X) are the scenario's own world (what navctl-plan uses)."""

    def __init__(self, impl):
        self._impl = impl
        self.info = impl.info

    @property
    def start(self) -> tuple:
        return self.info["start"]

    @property
    def goal(self) -> tuple:
        return self.info["goal"]

    @property
    def j(self) -> int:
        return self._impl.info["j"]

    def step(self, X, sources=None) -> dict:
        return self._impl.step(X, sources)

    def sense(self, X) -> list:
        return self._impl.sense(X)

    def clearance(self, X) -> float:
        return self._impl.clearance(X)

    def reset(self) -> None:
        self._impl.reset()
