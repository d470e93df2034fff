"""The fault matrix as Markdown (tools/faults.py)."""
from __future__ import annotations

from typing import List

# ====================================================================== the table
def _cell(r, name):
    want, got = r.get(name, ("?", "?"))
    return got if r.get("checks", {}).get(name, True) else f"{got} (expected {want})"


def markdown(rows: List[dict], wall: float, header: str) -> str:
    lines = [header, "",
             "| fault | bus | exit (expected / got) | safe command (expected / got) | time to detect | "
             "log complete | results | counted | holds |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        if r.get("not_run"):
            lines.append(f"| {r['fault']} | {r['transport'].upper()} | not run: {r['not_run']} "
                         "| | | | | | no |")
            continue
        e = r.get("exit", ("?", "?"))
        sf = r.get("safe", ("?", "?"))
        lines.append(
            f"| {r['fault']} | {r['transport'].upper()} | {e[0]} / {e[1]} | {sf[0]} / {sf[1]} | "
            f"{r.get('detect', '-')} | {_cell(r, 'log')} | {_cell(r, 'results')} | "
            f"{r.get('counted', '-')} | "
            f"{'yes' if r['holds'] else 'NO: ' + r.get('why', '')} |")
    notes = [f"- {r['transport'].upper()} {r['key']}: {r['note']}" for r in rows if r.get("note")]
    if notes:
        lines += ["", "Notes:"] + sorted(set(notes))
    lines += ["", f"Wall time {wall:.0f} s."]
    return "\n".join(lines) + "\n"
