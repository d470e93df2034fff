"""make bench: the SIL over CAN FD (vcan0 inside the CAN VM, software emulation): lockstep
steps per second of navctl-node --transport can with the C plant twin
(navctl-tracking-plant-can) and with the Python plant (sil/plants/tracking_can.py), against
bare C frame ping-pongs on the same vcan0 in the same VM boot: the two-process one (the fair
baseline, since the SIL has two processes: can_port_check echo N in one process, ping N in
another; a 64-byte command and a 64-byte state through the kernel per round trip) and the
one-process one (can_port_check selftest). The figures are the ratios to the two-process
ping-pong's round trips per second (targets >= 0.5 with the C plant, >= 0.25 with Python).

    python -m tools.bench.can --bin build/host/bin      (or run(bin_dir) from tools/bench/run.py)
"""
from __future__ import annotations

import argparse
import json
import pathlib
from sil import track
from sil.transport import can_batch
from sil.transport.vm import CanVm

ROOT = pathlib.Path(__file__).resolve().parents[2]

ITERATIONS = 4
K = 500
N_PING2 = 2000  # round trips of the two-process ping-pong


def measure(bin_dir) -> dict:
    """One VM boot: the ping-pong, then a C-plant and a Python-plant run. Returns the figures
    ({"pingpong": {...}, "c": {...}, "python": {...}}) or {"skipped": reason}."""
    bin_dir = pathlib.Path(bin_dir).resolve()
    build = bin_dir.parent.parent
    check = build / "test" / "can" / "can_port_check"
    vm = CanVm(build)
    miss = vm.missing()
    if miss or not check.exists():
        return {"skipped": "; ".join(miss) or f"{check} not built"}
    work = build / "bench-can"
    jobs = []
    for impl in ("c", "python"):
        exp = track.effective({}, {"iterations": ITERATIONS, "plant_impl": impl})
        jobs.append(track.track_job(exp, work / impl, bin_dir, "vcan0"))
    cmd, dirs = can_batch.prepare_jobs(jobs, work / "batch", [work])
    two = (f"{check} vcan0 echo {N_PING2} > {work}/echo.out & E=$!; sleep 1; "
           f"{check} vcan0 ping {N_PING2}; wait $E")
    work.mkdir(parents=True, exist_ok=True)
    boot, res = vm.run_many([("pingpong", f"{check} vcan0 selftest"), ("pingpong2", two),
                             ("sil", cmd)], work, timeout=900, rwdirs=sorted(dirs))
    out = {"boot_s": boot.seconds}
    pp = next((ln.split() for ln in res[0].output.splitlines() if ln.startswith("rtt_us")), None)
    if pp is None:
        return {"skipped": "the ping-pong did not run: " + res[0].output[-300:]}
    p50 = float(pp[pp.index("p50") + 1])
    out["pingpong"] = {"p50_us": p50, "p99_us": float(pp[pp.index("p99") + 1]),
                       "max_us": float(pp[pp.index("max") + 1]), "per_s": 1e6 / p50}
    p2 = next((ln.split() for ln in res[1].output.splitlines() if ln.startswith("rtt2_us")), None)
    if p2 is not None:
        out["pingpong2"] = {"p50_us": float(p2[p2.index("p50") + 1]),
                            "p99_us": float(p2[p2.index("p99") + 1]),
                            "max_us": float(p2[p2.index("max") + 1]),
                            "per_s": float(p2[p2.index("per_s") + 1])}
    else:
        out["pingpong2"] = {"error": "the two-process ping-pong did not run: " + res[1].output[-300:]}
    for impl in ("c", "python"):
        f = work / impl / "exit.json"
        ex = json.loads(f.read_text()) if f.is_file() else None
        if not ex or ex.get("node") != 0 or not ex.get("node_seconds"):
            out[impl] = {"error": f"run failed: {ex}"}
            continue
        steps = ITERATIONS * K
        out[impl] = {"steps": steps, "wall_s": ex["node_seconds"],
                     "per_s": steps / ex["node_seconds"]}
    return out


def run(bin_dir) -> None:
    """Prints the CAN table (tools/bench/run.py)."""
    print("## SIL over CAN FD (vcan0 in the CAN VM, software emulation): lockstep rate")
    r = measure(bin_dir)
    if "skipped" in r:
        print(f"(skipped: {r['skipped']})")
        return
    pp, p2 = r["pingpong"], r["pingpong2"]
    base = p2.get("per_s") or pp["per_s"]  # the two-process baseline when it ran
    print(f"{'what':34s} {'per second':>11s} {'ratio':>6s}  notes")
    if "error" in p2:
        print(f"{'C frame ping-pong, two processes':34s} {'-':>11s} {'-':>6s}  {p2['error']}")
    else:
        print(f"{'C frame ping-pong, two processes':34s} {p2['per_s']:11.0f} {1.0:6.2f}  "
              f"p50 {p2['p50_us']:.0f} us, p99 {p2['p99_us']:.0f} us, max {p2['max_us']:.0f} us "
              "(the baseline: rate = round trips / wall)")
    print(f"{'C frame ping-pong, one process':34s} {pp['per_s']:11.0f} {pp['per_s'] / base:6.2f}  "
          f"p50 {pp['p50_us']:.0f} us, p99 {pp['p99_us']:.0f} us, max {pp['max_us']:.0f} us "
          "(rate = 1 / p50)")
    for impl, label, note in (("c", "SIL steps, C plant twin", " (target ratio >= 0.5)"),
                              ("python", "SIL steps, Python plant", " (target ratio >= 0.25)")):
        x = r[impl]
        if "error" in x:
            print(f"{label:34s} {'-':>11s} {'-':>6s}  {x['error']}")
            continue
        print(f"{label:34s} {x['per_s']:11.0f} {x['per_s'] / base:6.2f}  "
              f"{x['steps']} steps in {x['wall_s']:.2f} s{note}")
    print(f"(one VM boot: {r['boot_s']:.0f} s)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--bin", type=pathlib.Path, default=ROOT / "build" / "host" / "bin")
    run(ap.parse_args().bin)
