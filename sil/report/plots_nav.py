"""PNG plots of the navigation run (matplotlib, Agg): the driven trajectories of laps 1, 5 and
the last over the planned path and the obstacles, and the MSE per lap for both laws. Each
function writes one PNG and returns its path."""
import pathlib
from typing import Dict, Sequence

import numpy as np

DPI = 110


def _pyplot():
    """matplotlib.pyplot on the Agg backend, imported when a plot is drawn: sil.navigate imports
    this module, and a run that draws nothing (the CAN VM's guest, in-process callers) should not
    pay matplotlib's start-up (seconds; minutes under emulation, font cache included)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig, path) -> pathlib.Path:
    path = pathlib.Path(path)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    _pyplot().close(fig)
    return path


def trajectories(scenario: dict, law_metrics: Dict[str, dict], path, laps: Sequence[int] = (1, 5)) -> pathlib.Path:
    """One panel per law: obstacles, planned path, driven trajectories of the given laps and
    the last lap. law_metrics = {law: sil.navigate metrics (plan.path, trajectories)}."""
    n = max(1, len(law_metrics))
    plt = _pyplot()
    fig, axes = plt.subplots(1, n, figsize=(5.2 * n, 5), squeeze=False)
    for ax, (law, r) in zip(axes[0], law_metrics.items()):
        pts = np.array(scenario.get("points", []), dtype=float).reshape(-1, 2)
        if len(pts):
            ax.plot(pts[:, 0], pts[:, 1], "ks", ms=4, label="obstacles")
        plan = np.array(r.get("plan", {}).get("path", []), dtype=float).reshape(-1, 2)
        if len(plan):
            ax.plot(plan[:, 0], plan[:, 1], "k--", lw=1.2, label="planned path")
        trajs = r.get("trajectories", {})
        keys = sorted(int(k) for k in trajs)
        show = [k for k in laps if k in keys]
        if keys and keys[-1] not in show:
            show.append(keys[-1])
        for k in show:
            t = np.array(trajs[str(k)], dtype=float).reshape(-1, 2)
            ax.plot(t[:, 0], t[:, 1], lw=1.1, label=f"driven, lap {k}")
        ax.plot(*scenario["start"][:2], "go", label="start")
        ax.plot(*scenario["goal"][:2], "r*", ms=10, label="goal")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{law} law: {r.get('status')}")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return _save(fig, path)


def mse_per_lap(law_metrics: Dict[str, dict], path) -> pathlib.Path:
    """MSE per lap (log scale), x and y, for each law."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    styles = {"conventional": "-", "exponential": "--"}
    for law, r in law_metrics.items():
        for axis, key in (("x", "mse_x"), ("y", "mse_y")):
            v = np.array([m if m is not None and m > 0 else np.nan for m in r.get(key, [])], dtype=float)
            ax.semilogy(np.arange(1, len(v) + 1), v, styles.get(law, "-"), marker="o", ms=3,
                        lw=1.1, label=f"{law}, {axis}")
    payload = None
    for r in law_metrics.values():
        payload = (r.get("config_plant") or {}).get("payload_lap", payload)
    if payload:
        ax.axvline(payload - 0.5, color="0.5", lw=0.8, ls=":", label="payload change")
    ax.set_xlabel("lap n")
    ax.set_ylabel("tracking MSE (m^2)")
    ax.set_title("Navigation: tracking error per lap")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return _save(fig, path)
