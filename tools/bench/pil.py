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
"""
import argparse
import pathlib
import sys
import tempfile

from sil import track, track_pil
from sil.transport import pil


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


def run(bin_dir) -> None:
    """The hook of tools/bench/run.py."""
    bin_dir = pathlib.Path(bin_dir).resolve()
    table(bin_dir.parent.parent / "cross", bin_dir)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cross", default="build/cross")
    ap.add_argument("--bin", default="build/host/bin")
    a = ap.parse_args()
    try:
        table(pathlib.Path(a.cross), pathlib.Path(a.bin).resolve())
    except (FileNotFoundError, RuntimeError) as exc:
        sys.stderr.write(f"bench pil: {exc}\n")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
