"""The planner experiment processor in the loop (`python -m sil plan SCENARIO --target
m4f|m7|rv32imafc`): the node is the MCU image under qemu in planner mode (sil/transport/pil.py,
firmware/ports/baremetal/pil/pil_main.c), the plant is the host's Python robot plant
(sil.plants.robot_can.RobotCanPlant: the world, the sensing, the clearances) over the image's
UART. The image gets only the task (method, planner keys, start, goal) on its semihosting
command line; it never holds the world. The run folder is a CAN planner run's (task.json,
config.json, node.candump, metrics.json, summary.txt) plus pil.out (the image's console) and
qemu.cmd; metrics.json adds "pil": the target, its real type, the instructions of every planner
pass (qemu -icount) and the worst pass against a 1 kHz deadline at the part's clock."""
from __future__ import annotations

import json
import pathlib
from typing import Optional

from sil import plan, runner
from sil.track_pil import budget, default_cross_dir
from sil.transport import pil


def run_scenario(scn, scen_path, method: str, run_dir, target: str, bin_dir, cross_dir=None,
                 overrides: Optional[dict] = None, faults: Optional[dict] = None,
                 resend_ms: int = 200, timeout_ms: int = 5000,
                 sense_radius: Optional[float] = None) -> dict:
    """One PIL planner run of the validated scenario scn (sil.scenario.load with method) into
    run_dir; its metrics (also metrics.json and summary.txt)."""
    run_dir = pathlib.Path(run_dir).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    runner.clear(run_dir, ("node.candump", "pil.out", "qemu.cmd", "metrics.json", "summary.txt"))
    cross_dir = pathlib.Path(cross_dir) if cross_dir else default_cross_dir(bin_dir)
    info = pil.targets(cross_dir)
    if target not in info:
        raise ValueError(f"unknown PIL target {target!r} (built: {', '.join(sorted(info))})")
    radius = scn.planner["Po"] if sense_radius is None else float(sense_radius)
    exp_id = plan.experiment_id(scn, radius)
    (run_dir / "task.json").write_text(json.dumps(plan.task_of(scn), indent=1) + "\n")
    config = {"scenario": scn.name, "scenario_file": str(scen_path), "method": method,
              "overrides": {k: str(v) for k, v in (overrides or {}).items()},
              "planner": scn.planner, "sense_radius": radius, "plant_impl": "python",
              "resend_ms": resend_ms, "timeout_ms": timeout_ms, "experiment_id": exp_id,
              "transport": "pil", "target": target}
    (run_dir / "config.json").write_text(json.dumps(config, indent=1) + "\n")
    r = pil.run_plan(scn, method, run_dir, target, cross_dir, exp_id, radius, faults,
                     resend_ms, timeout_ms)
    m = plan.finish_scenario(scn, method, run_dir, pathlib.Path(bin_dir), config, exp_id,
                             r["node"], r["plant"], r["error"], r["seconds"], "python",
                             log_name="node.candump")
    con = r["console"]
    passes = con["passes"]
    worst = max((p["instructions"] for p in passes), default=None)
    m["transport"] = "pil"
    m["plant_counts"] = r["plant_counts"]
    m["pil"] = {
        "target": target, "real": info[target]["real"],
        "clock": con["clock"], "clock_hz": con["hz"],
        "resolution_instructions": con["resolution_instructions"],
        "passes": len(passes),
        "pass_instructions": [p["instructions"] for p in passes],
        "mean_pass_instructions": (sum(p["instructions"] for p in passes) / len(passes)
                                   if passes else None),
        "worst_pass_instructions": worst, "budget": budget(worst, target),
        "image_counters": con["counters"], "link": r["link"],
    }
    summary = m.pop("summary")
    if worst is not None:
        b = m["pil"]["budget"]
        summary += (f" pil {target} worst_pass {worst} instructions "
                    f"({100 * b['margin']:.1f}% margin to 1 kHz at {b['part_hz'] / 1e6:.0f} MHz)")
    runner.write_metrics(run_dir, m)
    (run_dir / "summary.txt").write_text(summary + "\n")
    m["summary"] = summary
    return m
