"""The tracking experiment processor in the loop (`python -m sil track --target m4f|m7|rv32imafc`):
the node is the MCU image under qemu (sil/transport/pil.py), the plant is the host's Python
plant. The run folder is a CAN SIL run's (config.json, node.candump, metrics.json, summary.txt)
plus pil.out (the image's console) and qemu.cmd; metrics.json adds "pil": the target, its real
type, the instructions per control step per iteration (from qemu -icount) and the margin to a
1 kHz deadline on a 168 MHz Cortex-M4F-class and a 100 MHz RV32 part."""
from __future__ import annotations

import json
import pathlib
from typing import Optional

from sil import runner, track
from sil.transport import pil

# the clock of the part each target stands for (the deadline table)
PART_HZ = {"m4f": 168e6, "m7": 168e6, "rv32imafc": 100e6, "rv32imac": 100e6}
DEADLINE_S = 1e-3


def default_cross_dir(bin_dir) -> pathlib.Path:
    return runner.build_dir_of(bin_dir) / "cross"


def budget(max_instructions: Optional[int], target: str) -> dict:
    """The worst step against the 1 kHz deadline at the part's clock, one instruction per cycle."""
    hz = PART_HZ.get(target, 100e6)
    if max_instructions is None:
        return {"part_hz": hz, "deadline_s": DEADLINE_S}
    step_s = max_instructions / hz
    return {"part_hz": hz, "deadline_s": DEADLINE_S, "worst_step_s": step_s,
            "budget_instructions": int(hz * DEADLINE_S),
            "margin": 1.0 - step_s / DEADLINE_S}


def run_experiment(exp: dict, run_dir, target: str, bin_dir, cross_dir=None,
                   faults: Optional[dict] = None) -> dict:
    """One PIL tracking run into run_dir; its metrics (also metrics.json, summary.txt)."""
    run_dir = pathlib.Path(run_dir).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    runner.clear(run_dir, ("node.candump", "pil.out", "metrics.json", "summary.txt"))
    cross_dir = pathlib.Path(cross_dir) if cross_dir else default_cross_dir(bin_dir)
    exp_id = track.experiment_id(exp)
    (run_dir / "config.json").write_text(json.dumps({**exp, "experiment_id": exp_id,
                                                     "transport": "pil", "target": target},
                                                    indent=1) + "\n")
    r = pil.run_track(exp, run_dir, target, cross_dir, exp_id, faults)
    res = track.analyse_track_can(run_dir, exp["K"])
    m = track.finish_experiment(exp, run_dir, pathlib.Path(bin_dir), exp_id, r["node"],
                                r["plant"], r["error"], r["seconds"], res)
    con = r["console"]
    its = con["iterations"]
    worst = max((i["max_instructions"] for i in its), default=None)
    m["transport"] = "pil"
    m["plant_counts"] = r["plant_counts"]
    m["pil"] = {
        "target": target, "real": pil.targets(cross_dir)[target]["real"],
        "clock": con["clock"], "clock_hz": con["hz"],
        "resolution_instructions": con["resolution_instructions"],
        "node_mse": [i["node_mse"] for i in its],
        "steps": [{k: i[k] for k in ("iteration", "steps", "max_instructions", "mean_instructions")}
                  for i in its],
        "worst_step_instructions": worst, "budget": budget(worst, target),
        "image_counters": con["counters"], "link": r["link"],
    }
    # the tracker's own MSE, in the image's real type, must be what it sent in END_ITERATION
    runner.write_metrics(run_dir, m)
    b = m["pil"]["budget"]
    if worst is not None:
        m["summary"] += (f" pil {target} worst_step {worst} instructions "
                         f"({100 * b['margin']:.1f}% margin to 1 kHz at {b['part_hz'] / 1e6:.0f} MHz)")
    (run_dir / "summary.txt").write_text(m["summary"] + "\n")
    return m
