"""PNG plots of the reproduction (matplotlib, Agg backend: no display needed).

Each function takes plain arrays/dicts and a file path, writes one PNG and returns the path."""
import math
import pathlib
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sil.report.paper import PAPER_TABLE1  # noqa: E402

DPI = 110


def _save(fig, path) -> pathlib.Path:
    path = pathlib.Path(path)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def tracking(traces: Dict[int, Tuple[Sequence[float], Sequence[float]]], path, title: str = "") -> pathlib.Path:
    """y against yd for chosen iterations: traces = {iteration: (y[1..K+1], yd[1..K+1])}."""
    fig, ax = plt.subplots(figsize=(8, 4.2))
    yd_drawn = False
    for n, (y, yd) in sorted(traces.items()):
        k = np.arange(1, len(y) + 1)
        if not yd_drawn:
            ax.plot(k, yd, "k--", lw=1.2, label="yd (reference)")
            yd_drawn = True
        ax.plot(k, y, lw=1.0, label=f"y, iteration {n}")
    ax.set_xlabel("time step k")
    ax.set_ylabel("output")
    ax.set_title(title or "Tracking: output against reference")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def mse_curves(curves: Dict[Tuple[str, float], Sequence[float]], path) -> pathlib.Path:
    """MSE per iteration on a log scale; curves = {(law, alpha): [mse per iteration]}.
    The paper's Table 1 points are marked."""
    fig, ax = plt.subplots(figsize=(8, 4.8))
    styles = {"conventional": "-", "exponential": "--"}
    alphas = sorted({a for _, a in curves})
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for (law, alpha), mse in sorted(curves.items()):
        n = np.arange(1, len(mse) + 1)
        vals = np.array([m if m is not None and m > 0 else np.nan for m in mse], dtype=float)
        ax.semilogy(n, vals, styles.get(law, "-"), lw=1.1, color=colors[alphas.index(alpha) % len(colors)],
                    label=f"{law}, alpha {alpha:g}")
    for law, marker in (("conventional", "o"), ("exponential", "s")):
        pts = PAPER_TABLE1[law]
        ax.semilogy(list(pts), list(pts.values()), marker, mfc="none", ms=8, color="k",
                    ls="none", label=f"paper Table 1, {law}")
    ax.set_xlabel("iteration n")
    ax.set_ylabel("MSE")
    ax.set_title("Tracking error per iteration")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    return _save(fig, path)


def path_2d(scenario: dict, paths: Dict[str, dict], path) -> pathlib.Path:
    """2D paths over the obstacle points; paths = {method: {'path': [[x, y]...],
    'vt_steps': [j...], 'vt_positions': optional [[x, y]...]}} (a run's metrics.json)."""
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    pts = np.array(scenario.get("points", []), dtype=float).reshape(-1, 2)
    if len(pts):
        ax.plot(pts[:, 0], pts[:, 1], "ks", ms=4, label="obstacle points")
    for method, r in paths.items():
        p = np.array(r["path"], dtype=float).reshape(-1, 2)
        line, = ax.plot(p[:, 0], p[:, 1], lw=1.2, label=f"{method} ({r.get('status', '')})")
        vts = r.get("vt_positions") or r.get("vt_points")
        if vts:
            v = np.array(vts, dtype=float).reshape(-1, 2)
            ax.plot(v[:, 0], v[:, 1], "x", color=line.get_color(), ms=8)
        for j in r.get("vt_steps", []):
            if 0 <= j - 1 < len(p):
                ax.plot(p[j - 1, 0], p[j - 1, 1], "o", mfc="none", color=line.get_color(), ms=7)
    s, g = scenario["start"], scenario["goal"]
    ax.plot(*s, "g^", ms=9, label="start")
    ax.plot(*g, "r*", ms=12, label="goal")
    ax.set_aspect("equal")
    ax.set_title(f"{scenario['name']}: paths (o = virtual target created, x = its position)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    return _save(fig, path)


def path_3d(scenario: dict, paths: Dict[str, dict], path) -> pathlib.Path:
    """3D paths among the vertical cylinders (cx, cy, r, z0, z1)."""
    fig = plt.figure(figsize=(7.5, 6.0))
    ax = fig.add_subplot(projection="3d")
    th = np.linspace(0, 2 * math.pi, 40)
    for cx, cy, r, z0, z1 in scenario.get("cylinders", []):
        z = np.array([z0, z1])
        T, Z = np.meshgrid(th, z)
        ax.plot_surface(cx + r * np.cos(T), cy + r * np.sin(T), Z, color="gray", alpha=0.25, lw=0)
    for method, r in paths.items():
        p = np.array(r["path"], dtype=float).reshape(-1, 3)
        ax.plot(p[:, 0], p[:, 1], p[:, 2], lw=1.3, label=f"{method} ({r.get('status', '')})")
    s, g = scenario["start"], scenario["goal"]
    ax.scatter(*s, color="g", marker="^", s=50, label="start")
    ax.scatter(*g, color="r", marker="*", s=80, label="goal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    ax.set_title(f"{scenario['name']}: paths among the cylinders")
    ax.legend(fontsize=7)
    return _save(fig, path)


def turning_angles(points: Sequence[Sequence[float]]) -> List[float]:
    """Heading change in degrees at each interior point (steps shorter than 1e-12 skipped),
    as the path metrics define it."""
    steps = []
    for a, b in zip(points[:-1], points[1:]):
        d = [bi - ai for ai, bi in zip(a, b)]
        n = math.sqrt(sum(x * x for x in d))
        if n >= 1e-12:
            steps.append([x / n for x in d])
    out = []
    for u, v in zip(steps[:-1], steps[1:]):
        c = max(-1.0, min(1.0, sum(x * y for x, y in zip(u, v))))
        out.append(math.degrees(math.acos(c)))
    return out


def turning(paths: Dict[str, Sequence[Sequence[float]]], path, turn_deg: float = 10.0,
            title: str = "") -> pathlib.Path:
    """Turning angle along each path (like the paper's Fig. 5b/6b), threshold marked."""
    fig, ax = plt.subplots(figsize=(8, 3.8))
    for method, pts in paths.items():
        ang = turning_angles(pts)
        ax.plot(range(1, len(ang) + 1), ang, lw=1.0, label=method)
    ax.axhline(turn_deg, color="k", ls=":", lw=1, label=f"turn_deg = {turn_deg:g}")
    ax.set_xlabel("path point")
    ax.set_ylabel("heading change (deg)")
    ax.set_title(title or "Turning angle along the path")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)
