"""DIR/summary.md of a sweep, with its plots (matplotlib, Agg): the final MSE over two swept
parameters as a heat map (median over seeds, log10), and the MSE per iteration of each law as
a band (median and 5-95 % over every run of that law: seeds and the other swept keys)."""
from __future__ import annotations

import math
import pathlib

import numpy as np

from sil.sweep import results

OK = ("done", "reached")


def _f(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def _sort_key(v: str):
    x = _f(v)
    return (0, x, "") if x == x else (1, 0.0, v)


def write(out_dir, sweep: dict) -> pathlib.Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = pathlib.Path(out_dir)
    rows = results.read_rows(out_dir)
    curves = results.read_curves(out_dir)
    keys = sweep["keys"]
    n_fail = sum(1 for r in rows if r["status"] not in OK)
    lines = [f"# Sweep {sweep.get('name') or out_dir.name}", "",
             f"experiment `{sweep['experiment']}`, mode `{sweep['mode']}`, swept: "
             f"{', '.join(keys) or '-'}, seeds: {len(sweep['seeds'])}; "
             f"{len(rows)} runs in results.csv, {n_fail} not done.", ""]
    statuses = {}
    for r in rows:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    lines += ["| status | runs |", "| --- | --- |"]
    lines += [f"| {s} | {n} |" for s, n in sorted(statuses.items())]
    lines.append("")

    # per point: median final MSE over seeds
    groups = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in keys), []).append(r)
    lines += ["| " + " | ".join(keys) + " | runs | done | median final_mse | 95 % final_mse |",
              "| " + " | ".join("---" for _ in keys) + " | --- | --- | --- | --- |"]
    for pt in sorted(groups, key=lambda p: [_sort_key(v) for v in p]):
        g = groups[pt]
        fm = np.array([_f(r["final_mse"]) for r in g if r["status"] in OK])
        fm = fm[np.isfinite(fm)]
        med = f"{np.median(fm):.4g}" if fm.size else "-"
        p95 = f"{np.percentile(fm, 95):.4g}" if fm.size else "-"
        lines.append("| " + " | ".join(pt) + f" | {len(g)} | {sum(r['status'] in OK for r in g)}"
                     f" | {med} | {p95} |")
    lines.append("")

    if sweep["experiment"] != "plan":
        heat = _heat_map(plt, out_dir, rows, keys)
        if heat:
            lines += [f"![final MSE heat map]({heat})", ""]
        band = _bands(plt, out_dir, rows, curves, sweep)
        if band:
            lines += [f"![MSE per iteration]({band})", ""]
    path = out_dir / "summary.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def _heat_map(plt, out_dir, rows, keys):
    if len(keys) < 2:
        return None
    kx, ky = keys[0], keys[1]
    xs = sorted({r[kx] for r in rows}, key=_sort_key)
    ys = sorted({r[ky] for r in rows}, key=_sort_key)
    z = np.full((len(ys), len(xs)), np.nan)
    for j, yv in enumerate(ys):
        for i, xv in enumerate(xs):
            fm = np.array([_f(r["final_mse"]) for r in rows
                           if r[kx] == xv and r[ky] == yv and r["status"] in OK])
            fm = fm[np.isfinite(fm) & (fm > 0)]
            if fm.size:
                z[j, i] = math.log10(float(np.median(fm)))
    fig, ax = plt.subplots(figsize=(max(4, 0.8 * len(xs) + 2), max(3, 0.5 * len(ys) + 2)))
    im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis")
    ax.set_xticks(range(len(xs)), xs, rotation=45, ha="right")
    ax.set_yticks(range(len(ys)), ys)
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    ax.set_title("log10 median final MSE (blank: no run done)")
    fig.colorbar(im, ax=ax)
    fig.tight_layout()
    name = "heatmap_final_mse.png"
    fig.savefig(out_dir / name, dpi=100)
    plt.close(fig)
    return name


def _bands(plt, out_dir, rows, curves, sweep):
    base_law = sweep["configs"][0].get("law") if sweep["configs"] else None
    by_law = {}
    for r in rows:
        law = r.get("law") or base_law or "all"
        c = curves.get(r["run_id"])
        if c:
            by_law.setdefault(law, []).append([math.nan if v is None else v for v in c])
    if not by_law:
        return None
    fig, ax = plt.subplots(figsize=(7, 4))
    for law, cs in sorted(by_law.items()):
        n = max(len(c) for c in cs)
        a = np.full((len(cs), n), np.nan)
        for i, c in enumerate(cs):
            a[i, :len(c)] = c
        it = np.arange(1, n + 1)
        with np.errstate(all="ignore"):
            ok = np.isfinite(a).any(axis=0)
            if not ok.any():
                continue
            med = np.nanmedian(a[:, ok], axis=0)
            lo = np.nanpercentile(a[:, ok], 5, axis=0)
            hi = np.nanpercentile(a[:, ok], 95, axis=0)
        line, = ax.plot(it[ok], med, label=f"{law} median ({len(cs)} runs)")
        ax.fill_between(it[ok], lo, hi, alpha=0.25, color=line.get_color(), label=f"{law} 5-95 %")
    ax.set_yscale("log")
    ax.set_xlabel("iteration" if sweep["experiment"] == "track" else "lap")
    ax.set_ylabel("MSE")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    name = "bands_mse.png"
    fig.savefig(out_dir / name, dpi=100)
    plt.close(fig)
    return name
