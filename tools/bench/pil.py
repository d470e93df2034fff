"""The worst control step processor in the loop (issue 22; `make bench`, or `make bench-pil`).

Per PIL target (make pil: $(BUILD)/cross/pil.json) one tracking run per law (K = 500, 2
iterations: the second learns from the first) against the Python plant over the UART
(sil/track_pil.py). The image measures every control step from the receive call that returned
the plant's state to the last UART byte of its command: SLCAN and frame decoding, node_step
with the tracker, frame and SLCAN encoding, the UART writes. qemu -icount shift=0 makes one
instruction one virtual nanosecond, so the tick counter gives instructions (ticks * 1e9 / f;
resolution 40 instructions on the mps2-an386's 25 MHz SysTick, 1000 on the mps2-an500's 1 MHz
reference clock; RISC-V minstret is exact). The table states the worst step against a 1 kHz
deadline on a 168 MHz Cortex-M4F-class part (m4f, m7) and a 100 MHz RV32 part, one instruction
per cycle (no wait states, no cache misses: a lower bound of the time).

Planning (sil/plan_pil.py): per target the scenarios of PLAN_RUNS planned by the image against
the Python robot plant; the image measures every planner pass from the receive calls that
returned the state's frames (PlanState + PlanSources) through the completed state to the last
UART byte of the command: SLCAN and frame decoding, the state's assembly, node_plan_step with
the APF pass and the path metrics, frame and SLCAN encoding, the UART writes. The worst pass is
stated against the same 1 kHz budget (a planner pass per control period).
"""
import argparse
import pathlib
import sys
import tempfile

from sil import plan, plan_pil, track, track_pil
from sil.transport import pil

# the planner runs of the table: 2D with virtual targets, the concave room (most sources), 3D
PLAN_RUNS = (("I", "conv_vt"), ("concave", "conv_vt"), ("3D-2", "exp_vt"))


def measure(cross: pathlib.Path, bin_dir: pathlib.Path, target: str, K: int = 500,
            iterations: int = 2) -> dict:
    worst, mean, n = 0, 0.0, 0
    for law in ("conventional", "exponential"):
        exp = track.effective({}, {"law": law, "K": K, "iterations": iterations})
        with tempfile.TemporaryDirectory(prefix="navctl-bench-pil-") as d:
            m = track_pil.run_experiment(exp, pathlib.Path(d), target, bin_dir, cross)
        if m["status"] != "done":
            raise RuntimeError(f"{target} {law}: {m['status']} {m.get('error', '')}")
        for s in m["pil"]["steps"]:
            worst = max(worst, s["max_instructions"])
            mean += s["mean_instructions"] * s["steps"]
            n += s["steps"]
        res = m["pil"]["resolution_instructions"]
    b = track_pil.budget(worst, target)
    return {"target": target, "worst": worst, "mean": mean / n, "steps": n, "resolution": res,
            **b}


def table(cross: pathlib.Path, bin_dir: pathlib.Path) -> None:
    print("## PIL: instructions per control step (image under qemu -icount shift=0, "
          "UART SLCAN link, Python plant)")
    print(f"{'target':10s} {'steps':>6s} {'mean':>8s} {'worst':>8s} {'res':>5s} "
          f"{'part':>8s} {'worst us':>9s} {'1 kHz budget':>12s} {'margin':>7s}")
    for t in pil.targets(cross):
        r = measure(cross, bin_dir, t)
        print(f"{t:10s} {r['steps']:6d} {r['mean']:8.0f} {r['worst']:8d} {r['resolution']:5.0f} "
              f"{r['part_hz'] / 1e6:6.0f}MHz {r['worst_step_s'] * 1e6:9.1f} "
              f"{r['budget_instructions']:12d} {100 * r['margin']:6.1f}%")
    print("worst us = worst instructions / part clock (1 instruction per cycle); the UART's own "
          "wire time is not in it (a 64-byte frame is 134 SLCAN characters: 1.2 ms at 1 Mbit/s)")


def measure_plan(cross: pathlib.Path, bin_dir: pathlib.Path, target: str) -> dict:
    worst, total, n, sources = 0, 0, 0, 0
    for scenario, method in PLAN_RUNS:
        path = plan.scenario_path(scenario)
        scn = plan.load(path, method)
        with tempfile.TemporaryDirectory(prefix="navctl-bench-pil-") as d:
            m = plan_pil.run_scenario(scn, path, method, pathlib.Path(d), target, bin_dir, cross)
        if m["exit_code"] not in (0, 1) or not m["pil"]["passes"]:
            raise RuntimeError(f"{target} {scenario} {method}: {m['status']} {m.get('error', '')}")
        worst = max(worst, m["pil"]["worst_pass_instructions"])
        total += sum(m["pil"]["pass_instructions"])
        n += m["pil"]["passes"]
        res = m["pil"]["resolution_instructions"]
    b = track_pil.budget(worst, target)
    return {"target": target, "worst": worst, "mean": total / n, "steps": n, "resolution": res,
            **b}


def plan_table(cross: pathlib.Path, bin_dir: pathlib.Path) -> None:
    runs = ", ".join(f"{s} {m}" for s, m in PLAN_RUNS)
    print(f"## PIL: instructions per planner pass ({runs}; image under qemu -icount shift=0, "
          "UART SLCAN link, Python robot plant)")
    print(f"{'target':10s} {'passes':>6s} {'mean':>8s} {'worst':>8s} {'res':>5s} "
          f"{'part':>8s} {'worst us':>9s} {'1 kHz budget':>12s} {'margin':>7s}")
    for t in pil.targets(cross):
        r = measure_plan(cross, bin_dir, t)
        print(f"{t:10s} {r['steps']:6d} {r['mean']:8.0f} {r['worst']:8d} {r['resolution']:5.0f} "
              f"{r['part_hz'] / 1e6:6.0f}MHz {r['worst_step_s'] * 1e6:9.1f} "
              f"{r['budget_instructions']:12d} {100 * r['margin']:6.1f}%")
    print("a pass's state is 1 + ceil(sources / 2) frames of 134 SLCAN characters each way "
          "(the wire time is not in the figure)")


def run(bin_dir) -> None:
    """The hook of tools/bench/run.py."""
    bin_dir = pathlib.Path(bin_dir).resolve()
    table(bin_dir.parent.parent / "cross", bin_dir)
    plan_table(bin_dir.parent.parent / "cross", bin_dir)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cross", default="build/cross")
    ap.add_argument("--bin", default="build/host/bin")
    a = ap.parse_args()
    try:
        table(pathlib.Path(a.cross), pathlib.Path(a.bin).resolve())
        plan_table(pathlib.Path(a.cross), pathlib.Path(a.bin).resolve())
    except (FileNotFoundError, RuntimeError) as exc:
        sys.stderr.write(f"bench pil: {exc}\n")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
