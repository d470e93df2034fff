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

import numpy as np

from sil import runner, track
from sil.logs import candump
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


def float_agreement(run_dir: pathlib.Path, K: int) -> Optional[bool]:
    """For a float image: the MSE and max |e| the node reported in END_ITERATION, recomputed
    from the states in its log in binary32 with SPEC's sequential formula (y and yd rounded to
    float as the node stores them): True when every ended iteration agrees bit for bit."""
    seen, states, ended = set(), {}, []
    for ch, msg, _ in candump.messages(pathlib.Path(run_dir) / "node.candump"):
        if ch not in (candump.CH_TRACK_STATE, candump.CH_RUN_NODE) or (ch, msg.seq) in seen:
            continue
        seen.add((ch, msg.seq))
        if ch == candump.CH_TRACK_STATE:
            states.setdefault(msg.iteration, {}).setdefault(msg.k, (msg.y, msg.yd))
        elif msg.kind == 4:
            ended.append((msg.iteration, msg.mse, msg.max_abs_e))
    if not ended:
        return None
    f32 = np.float32
    for n, mse, mx in ended:
        it = states.get(n, {})
        if not all(k in it for k in range(1, K + 2)):
            return False
        total, peak = f32(0.0), f32(0.0)
        for k in range(2, K + 2):
            e = f32(it[k - 1][1]) - f32(it[k][0])  # e[k] = yd[k] - y[k]
            total = f32(total + e * e)
            peak = max(peak, f32(abs(e)))
        if float(f32(total / f32(K))) != mse or float(peak) != mx:
            return False
    return True


def run_experiment(exp: dict, run_dir, target: str, bin_dir, cross_dir=None,
                   faults: Optional[dict] = None) -> dict:
    """One PIL tracking run into run_dir; its metrics (also metrics.json, summary.txt)."""
    unsupported = [k for k in ("period_us", "save_state", "load_state") if exp.get(k)]
    if exp.get("plant_impl", "python") != "python":
        unsupported.append("plant_impl c")
    if unsupported:
        raise ValueError(f"--target {target}: the PIL runs the lockstep with the Python plant "
                         f"(not supported: {', '.join(unsupported)})")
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
    real = pil.targets(cross_dir)[target]["real"]
    if real == "float":
        m["node_mse_agrees"] = float_agreement(run_dir, exp["K"])
    con = r["console"]
    its = con["iterations"]
    worst = max((i["max_instructions"] for i in its), default=None)
    m["transport"] = "pil"
    m["plant_counts"] = r["plant_counts"]
    m["pil"] = {
        "target": target, "real": real,
        "clock": con["clock"], "clock_hz": con["hz"],
        "resolution_instructions": con["resolution_instructions"],
        "node_mse": [i["node_mse"] for i in its],
        "steps": [{k: i[k] for k in ("iteration", "steps", "max_instructions", "mean_instructions")}
                  for i in its],
        "worst_step_instructions": worst, "budget": budget(worst, target),
        "image_counters": con["counters"], "link": r["link"],
    }
    runner.write_metrics(run_dir, m)
    b = m["pil"]["budget"]
    if worst is not None:
        m["summary"] += (f" pil {target} worst_step {worst} instructions "
                         f"({100 * b['margin']:.1f}% margin to 1 kHz at {b['part_hz'] / 1e6:.0f} MHz)")
    (run_dir / "summary.txt").write_text(m["summary"] + "\n")
    return m
