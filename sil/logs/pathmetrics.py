"""Path metrics of SPEC section 2 ("Path metrics") in Python, with the same operations in the
same order as firmware/core/pathmetrics.c, so that the results are the same bits.

    m = path_metrics(path, clearances, turn_deg=10.0, iterations=95, vt_steps=[20, 47])

path: list of points (2 or 3 floats each, in path order, start first, goal last when
reached); clearances: the world clearance of each point (sil.scenario.world_clearance).
Only `math` (libm): no numpy reductions (numpy sums pairwise).

  step s = p[k] - p[k-1]; len = sqrt(s0*s0 + s1*s1 [+ s2*s2]); length = length + len
  steps with len < 1e-12 are skipped for headings (they still add to length)
  u = s/len; c = u_prev . u (sequential), clamped to [-1, 1]; deg = (acos(c)*180)/pi
  a turning point counts at threshold T when deg > T; L = min clearance; Q = L/(N + 1)
"""
from __future__ import annotations

import math

FIXED_DEG = (5.0, 10.0, 20.0, 30.0, 45.0)
MIN_STEP = 1e-12


def path_metrics(path, clearances, turn_deg: float = 10.0, iterations: int = 0,
                 vt_steps=()) -> dict:
    """Metrics dict with the keys of navctl-plan's JSON: length, min_dist, turns,
    turns_by_deg {"5": .., "10": .., "20": .., "30": .., "45": ..}, Q, iterations, n_vt,
    vt_steps."""
    if len(path) != len(clearances):
        raise ValueError("path and clearances differ in length")
    if not (math.isfinite(turn_deg) and 0 < turn_deg < 180):
        raise ValueError("turn_deg must be in (0, 180)")
    length = 0.0
    min_clear = math.inf
    turns = 0
    fixed = [0] * len(FIXED_DEG)
    last = None
    u_prev = None
    for p, clear in zip(path, clearances):
        p = [float(v) for v in p]
        clear = float(clear)
        if any(not math.isfinite(v) for v in p) or math.isnan(clear):
            raise ValueError("non-finite path point or NaN clearance")
        if last is not None:
            s = [p[i] - last[i] for i in range(len(p))]
            sq = s[0] * s[0] + s[1] * s[1]
            if len(s) == 3:
                sq = sq + s[2] * s[2]
            ln = math.sqrt(sq)
            length = length + ln
            if ln >= MIN_STEP:
                u = [v / ln for v in s]
                if u_prev is not None:
                    c = u_prev[0] * u[0] + u_prev[1] * u[1]
                    if len(u) == 3:
                        c = c + u_prev[2] * u[2]
                    if c > 1.0:
                        c = 1.0
                    if c < -1.0:
                        c = -1.0
                    deg = (math.acos(c) * 180.0) / math.pi
                    if deg > turn_deg:
                        turns += 1
                    for i, t in enumerate(FIXED_DEG):
                        if deg > t:
                            fixed[i] += 1
                u_prev = u
        if clear < min_clear:
            min_clear = clear
        last = p
    vt_steps = list(vt_steps)
    return {
        "length": length,
        "min_dist": min_clear,
        "turns": turns,
        "turns_by_deg": {f"{t:.0f}": n for t, n in zip(FIXED_DEG, fixed)},
        "Q": min_clear / float(turns + 1),
        "iterations": int(iterations),
        "n_vt": len(vt_steps),
        "vt_steps": vt_steps,
    }
