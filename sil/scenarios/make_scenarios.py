#!/usr/bin/env python3
"""Generates the public planner scenarios of SPEC section 2 ("Scenarios (public)").

    python3 sil/scenarios/make_scenarios.py          write the seven JSON files beside this script
    python3 sil/scenarios/make_scenarios.py --check  exit 1 if a file differs from this output

2D shapes: points on a 0.25 grid. A wall runs along x + y = 15 from (x0, 15 - x0) to
(x1, 15 - x1) in steps of (+0.25, -0.25); an arm of length A (in x) leaves a wall end toward
the start in steps of (-0.25, -0.25), the wall end excluded (A/0.25 points). Points are
listed wall first (from x0), then the arm at x0, then the arm at x1.
3D: vertical cylinders [cx, cy, r, z0, z1] with z from 0 to 60.
Only the gains of SPEC's tables are written; the other planner keys take their defaults
(d = Po, goal_tol = step, n 2, lm_ratio 0.5, lm_cos -0.9, ccw, 90, 2, turn_deg 10).
Every coordinate is a multiple of 0.25, so the files hold exact binary values.
"""
import json
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
GRID = 0.25

GAINS_CONCAVE = {"kappa": 50, "beta": 5, "Po": 1.5, "step": 0.2, "J": 600, "alpha": 0.3}
GAINS_TABLE2 = {"kappa": 15, "beta": 3, "Po": 2, "step": 0.2, "J": 600, "alpha": 0.3}
GAINS_TABLE3 = {"kappa": 0.04, "beta": 0.1, "Po": 30, "step": 2, "J": 1000, "alpha": 0.03}

CYLINDERS = [(50, 38, 10), (95, 62, 12), (135, 100, 10), (70, 66, 10), (120, 40, 10),
             (160, 70, 8)]
Z0, Z1 = 0, 60


def _num(v):
    """An exact grid value as a JSON-friendly number (int when whole)."""
    return int(v) if float(v).is_integer() else v


def wall_points(x0, x1, arm0=0.0, arm1=0.0):
    """Wall from x0 to x1 on x + y = 15, then the arm at x0, then the arm at x1."""
    n = round((x1 - x0) / GRID)
    wall = [(x0 + i * GRID, 15 - (x0 + i * GRID)) for i in range(n + 1)]
    pts = list(wall)
    for (ex, ey), a in ((wall[0], arm0), (wall[-1], arm1)):
        for i in range(1, round(a / GRID) + 1):
            pts.append((ex - i * GRID, ey - i * GRID))
    return [[_num(x), _num(y)] for x, y in pts]


def scenarios():
    """All public scenarios as dicts, in file-name order of SPEC's tables."""
    s2 = {"dim": 2, "start": [4, 4], "goal": [10, 10]}
    out = [
        dict(name="concave", **s2, points=wall_points(6, 8.75, 0.5, 0.5), planner=GAINS_CONCAVE),
        dict(name="I", **s2, points=wall_points(6, 8.75), planner=GAINS_TABLE2),
        dict(name="L", **s2, points=wall_points(6.25, 8.5, 0.75, 0.0), planner=GAINS_TABLE2),
        dict(name="U", **s2, points=wall_points(6.25, 9, 1.0, 1.0), planner=GAINS_TABLE2),
    ]
    cyl1 = [[cx, cy, r, Z0, Z1] for cx, cy, r in CYLINDERS]
    cyl2 = cyl1[:-1] + [[168, 112, 8, Z0, Z1]]
    out += [
        dict(name="3D-1", dim=3, start=[10, 10, 0], goal=[180, 120, 20], cylinders=cyl1,
             planner=GAINS_TABLE3),
        dict(name="3D-2", dim=3, start=[10, 10, 0], goal=[180, 120, 20], cylinders=cyl2,
             planner=GAINS_TABLE3),
        dict(name="3D-3", dim=3, start=[0, 50, 0], goal=[135, 80, 20], cylinders=cyl1,
             planner=GAINS_TABLE3),
    ]
    return out


def render(s):
    """The file text of scenario dict s: one point or cylinder per line."""
    lines = ["{"]
    lines.append(f'  "name": {json.dumps(s["name"])},')
    lines.append(f'  "dim": {s["dim"]},')
    lines.append(f'  "start": {json.dumps(s["start"])},')
    lines.append(f'  "goal": {json.dumps(s["goal"])},')
    for key in ("points", "cylinders"):
        if key in s:
            rows = ",\n".join("    " + json.dumps(p) for p in s[key])
            lines.append(f'  "{key}": [\n{rows}\n  ],')
    lines.append(f'  "planner": {json.dumps(s["planner"])}')
    lines.append("}")
    return "\n".join(lines) + "\n"


def files():
    """{file name: text} of every public scenario."""
    return {s["name"] + ".json": render(s) for s in scenarios()}


def main(argv):
    check = "--check" in argv[1:]
    bad = 0
    for fname, text in files().items():
        p = HERE / fname
        if check:
            if not p.exists() or p.read_text() != text:
                print(f"{p}: differs from make_scenarios.py output", file=sys.stderr)
                bad = 1
        else:
            p.write_text(text)
    return bad


if __name__ == "__main__":
    sys.exit(main(sys.argv))
