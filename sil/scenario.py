"""Planner scenario files (SPEC section 2, "Scenario files"): the Python twin of
firmware/ports/linux/scenario.c, with the same checks, in the same order, and the same
messages ("FIELD: reason").

    scn = load("sil/scenarios/concave.json", method="exp_vt", overrides={"kappa": 40})
    scn.planner["d"]            # resolved: d = Po, goal_tol = step unless given
    world_clearance(scn, x)     # min over points and cylinders (SPEC arithmetic)

Only the standard library (json, math): clearances give the same bits as the C code.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from sil import safeio

__all__ = ["ScenarioError", "Scenario", "load", "parse", "world_clearance",
           "point_clearance", "cylinder_clearance", "METHODS", "PLANNER_KEYS"]

METHODS = ("traditional", "gnron", "conv_vt", "exp_vt")
TOP_KEYS = ("name", "dim", "start", "goal", "points", "cylinders", "planner")
TOP_REQUIRED = ("name", "dim", "start", "goal", "planner")
# planner key -> (kind, required); the order is the C table's order
PLANNER_KEYS = {
    "kappa": ("real", True), "beta": ("real", True), "Po": ("real", True),
    "step": ("real", True), "J": ("int", True), "alpha": ("real", True),
    "d": ("real", False), "n": ("real", False), "lm_ratio": ("real", False),
    "lm_cos": ("real", False), "vt_side": ("side", False), "vt_turn_deg": ("real", False),
    "vt_timeout": ("real", False), "goal_tol": ("real", False), "turn_deg": ("real", False),
}
DEFAULTS = {"n": 2.0, "lm_ratio": 0.5, "lm_cos": -0.9, "vt_side": "ccw", "vt_turn_deg": 90.0,
            "vt_timeout": 2.0, "turn_deg": 10.0}
J_MAX = 2147483647
ENDPOINT_EPS = 1e-9


class ScenarioError(ValueError):
    """A scenario file or override is invalid; str() is "FIELD: reason" and .field names the
    field (None, and str() = reason, for unreadable files and JSON syntax errors)."""

    def __init__(self, field_name: str | None, reason: str):
        super().__init__(reason if field_name is None else f"{field_name}: {reason}")
        self.field = field_name
        self.reason = reason


@dataclass
class Scenario:
    name: str
    dim: int
    start: list
    goal: list
    points: list = field(default_factory=list)     # [[x, y(, z)], ...] floats
    cylinders: list = field(default_factory=list)  # [[cx, cy, r, z0, z1], ...] floats
    planner: dict = field(default_factory=dict)    # resolved planner keys (+ "method")


def _is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _real(v, fld: str) -> float:
    if not _is_num(v):
        raise ScenarioError(fld, "must be a number")
    try:
        x = float(v)
    except OverflowError:
        raise ScenarioError(fld, "must be a finite number") from None
    if not math.isfinite(x):
        raise ScenarioError(fld, "must be a finite number")
    return x


def _vec(v, fld: str, n: int) -> list:
    if not isinstance(v, list) or len(v) != n:
        raise ScenarioError(fld, f"must be an array of {n} numbers")
    return [_real(x, f"{fld}[{i}]") for i, x in enumerate(v)]


def _planner_value(key: str, v):
    kind, _ = PLANNER_KEYS[key]
    fld = f"planner.{key}"
    if kind == "side":
        if not isinstance(v, str) or v not in ("ccw", "cw"):
            raise ScenarioError(fld, 'must be "ccw" or "cw"')
        return v
    if not _is_num(v):
        raise ScenarioError(fld, "must be a number")
    x = _real(v, fld)
    if kind == "int":
        if x != math.floor(x):
            raise ScenarioError(fld, "must be an integer")
        if not (1 <= x <= J_MAX):
            raise ScenarioError(fld, "must be an integer in [1, 2147483647]")
        return int(x)
    return x


def _override_value(key: str, v):
    """An override (navctl-plan --set NAME=VALUE); strings are parsed as the CLI parses them."""
    if key not in PLANNER_KEYS:
        raise ScenarioError(f"planner.{key}", "unknown key (--set)")
    kind, _ = PLANNER_KEYS[key]
    if not isinstance(v, str):
        return _planner_value(key, v)
    fld = f"planner.{key}"
    if kind == "side":
        if v not in ("ccw", "cw"):
            raise ScenarioError(fld, 'must be "ccw" or "cw" (--set)')
        return v
    if kind == "int":
        try:
            j = int(v, 10)
        except ValueError:
            j = None
        if j is None or not 1 <= j <= J_MAX:
            raise ScenarioError(fld, "must be an integer in [1, 2147483647] (--set)")
        return j
    try:
        x = float(v)
    except ValueError:
        x = math.nan
    if not math.isfinite(x):
        raise ScenarioError(fld, "must be a finite number (--set)")
    return x


def _check_ranges(p: dict, method: str | None):
    """apf_validate's order and reasons."""
    def pos(k):
        return math.isfinite(p[k]) and p[k] > 0

    def nonneg(k):
        return math.isfinite(p[k]) and p[k] >= 0

    if method is not None and method not in METHODS:
        raise ScenarioError("method", "must be traditional, gnron, conv_vt or exp_vt")
    checks = [
        ("kappa", pos, "must be > 0"), ("beta", nonneg, "must be >= 0"),
        ("Po", pos, "must be > 0"), ("step", pos, "must be > 0"),
        ("J", lambda k: 1 <= p[k] <= J_MAX, "must be an integer in [1, 2147483647]"),
        ("alpha", pos, "must be > 0"), ("d", pos, "must be > 0"),
        ("n", nonneg, "must be >= 0"), ("lm_ratio", pos, "must be > 0"),
        ("lm_cos", lambda k: -1 <= p[k] <= 1, "must be in [-1, 1]"),
        ("vt_side", lambda k: p[k] in ("ccw", "cw"), 'must be "ccw" or "cw"'),
        ("vt_turn_deg", lambda k: math.isfinite(p[k]), "must be a finite number"),
        ("vt_timeout", pos, "must be > 0"), ("goal_tol", pos, "must be > 0"),
        ("turn_deg", lambda k: 0 < p[k] < 180, "must be in (0, 180)"),
    ]
    for key, ok, reason in checks:
        if not ok(key):
            raise ScenarioError(f"planner.{key}", reason)


def point_clearance(x, p) -> float:
    """|x - p|: sqrt of the sequential sum of squares (SPEC section 0)."""
    d0 = x[0] - p[0]
    d1 = x[1] - p[1]
    s = d0 * d0 + d1 * d1
    if len(p) == 3:
        d2 = x[2] - p[2]
        s = s + d2 * d2
    return math.sqrt(s)


def _max(a, b):
    """max(a, b) returning a on ties (as the C rmax)."""
    return b if b > a else a


def cylinder_clearance(x, c) -> float:
    """Signed clearance of x (3 values) to cylinder c = [cx, cy, r, z0, z1] (SPEC)."""
    cx, cy, r, z0, z1 = c
    dx = x[0] - cx
    dy = x[1] - cy
    q = math.sqrt(dx * dx + dy * dy)
    dr = q - r
    dz = _max(z0 - x[2], x[2] - z1)
    if dr <= 0 and dz <= 0:
        return _max(dr, dz)
    pr = _max(dr, 0.0)
    pz = _max(dz, 0.0)
    return math.sqrt(pr * pr + pz * pz)


def cylinder_inside(x, c) -> bool:
    cx, cy, r, z0, z1 = c
    dx = x[0] - cx
    dy = x[1] - cy
    q = math.sqrt(dx * dx + dy * dy)
    return q <= r and z0 <= x[2] <= z1


def world_clearance(scn: Scenario, x) -> float:
    """Minimum clearance over the points (file order) then the cylinders; inf if none."""
    best = math.inf
    for p in scn.points:
        c = point_clearance(x, p)
        if c < best:
            best = c
    for cyl in scn.cylinders:
        c = cylinder_clearance(x, cyl)
        if c < best:
            best = c
    return best


def parse(text, method: str | None = None, overrides: dict | None = None) -> Scenario:
    """Parses and validates a scenario text (str, or bytes of UTF-8; see load)."""
    try:  # the C loader's rules: duplicates, depth, UTF-8 without a byte-order mark
        root = safeio.loads_strict(text)
    except safeio.InputError as e:
        msg = str(e)
        raise ScenarioError(None, msg if msg.startswith("invalid JSON") else f"invalid JSON: {msg}") from None
    if not isinstance(root, dict):
        raise ScenarioError("(top level)", "must be an object")
    for k in root:
        if k not in TOP_KEYS:
            raise ScenarioError(k, "unknown key")
    for k in TOP_REQUIRED:
        if k not in root:
            raise ScenarioError(k, "missing required key")
    name = root["name"]
    if not isinstance(name, str) or name == "" or "\0" in name:
        raise ScenarioError("name", "must be a non-empty string")
    dim = root["dim"]
    if not _is_num(dim) or dim not in (2, 3):
        raise ScenarioError("dim", "must be 2 or 3")
    dim = int(dim)
    start = _vec(root["start"], "start", dim)
    goal = _vec(root["goal"], "goal", dim)
    points = []
    if "points" in root:
        pts = root["points"]
        if not isinstance(pts, list):
            raise ScenarioError("points", "must be an array")
        points = [_vec(p, f"points[{i}]", dim) for i, p in enumerate(pts)]
    cylinders = []
    if "cylinders" in root:
        if dim != 3:
            raise ScenarioError("cylinders", "only allowed when dim is 3")
        cyl = root["cylinders"]
        if not isinstance(cyl, list):
            raise ScenarioError("cylinders", "must be an array")
        for i, c in enumerate(cyl):
            v = _vec(c, f"cylinders[{i}]", 5)
            if not v[2] > 0:
                raise ScenarioError(f"cylinders[{i}][2]", "radius must be > 0")
            if not v[3] <= v[4]:
                raise ScenarioError(f"cylinders[{i}][4]", "z1 must be >= z0")
            cylinders.append(v)
    pl = root["planner"]
    if not isinstance(pl, dict):
        raise ScenarioError("planner", "must be an object")
    for k in pl:
        if k not in PLANNER_KEYS:
            raise ScenarioError(f"planner.{k}", "unknown key")
    for k, (_, req) in PLANNER_KEYS.items():
        if req and k not in pl:
            raise ScenarioError(f"planner.{k}", "missing required key")
    planner = dict(DEFAULTS)
    for k in PLANNER_KEYS:
        if k in pl:
            planner[k] = _planner_value(k, pl[k])
    for k, v in (overrides or {}).items():
        planner[k] = _override_value(k, v)
    planner.setdefault("d", planner["Po"])
    planner.setdefault("goal_tol", planner["step"])
    _check_ranges(planner, method)
    if method is not None:
        planner["method"] = method
    scn = Scenario(name=name, dim=dim, start=start, goal=goal, points=points,
                   cylinders=cylinders, planner=planner)
    for label, x in (("start", start), ("goal", goal)):
        for i, p in enumerate(points):
            if not point_clearance(x, p) > ENDPOINT_EPS:
                raise ScenarioError(label, f"on obstacle points[{i}] (closer than 1e-9)")
        for i, c in enumerate(cylinders):
            if cylinder_inside(x, c):
                raise ScenarioError(label, f"inside cylinders[{i}]")
    return scn


def load(path, method: str | None = None, overrides: dict | None = None) -> Scenario:
    """Loads and validates the scenario file at path; raises ScenarioError naming the field.
    overrides: planner keys to replace (as navctl-plan --set), applied before the checks."""
    try:  # capped, regular files only (safeio): /dev/zero, a FIFO or a huge file is refused
        data = safeio.read_bytes(path)
    except safeio.InputError as e:
        msg = str(e)
        raise ScenarioError(None, msg[msg.find("cannot read file"):]) from None
    return parse(data, method, overrides)
