"""Real-time mode benchmark (make bench): navctl-node --period-us through the SIL (C plant, private
namespace), with the default scheduler and with SCHED_FIFO pinned to a CPU. Prints the wake-up
latency after each absolute deadline (p50 / p99 / max / mean, microseconds), late samples,
overruns and the histogram. Figures vary with the machine and its load: they are printed, never
asserted."""
import pathlib
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent.parent

from sil import track
from sil.transport import netns

CASES = [  # label, period_us, rt_priority, cpu
    ("default scheduler", 1000, 0, -1),
    ("SCHED_FIFO 80, cpu 1", 1000, 80, 1),
    ("SCHED_FIFO 80, cpu 1", 500, 80, 1),
]


def measure(bin_dir: pathlib.Path, period_us: int, prio: int, cpu: int, iterations: int = 10) -> dict:
    exp = track.effective({}, {"iterations": iterations, "plant_impl": "c", "period_us": period_us,
                               "rt_priority": prio, "cpu": cpu})
    with tempfile.TemporaryDirectory(prefix="navctl-bench-rt-") as d:
        m = track.run_experiment(exp, pathlib.Path(d), bin_dir)
    if m["exit_code"] != 0 or not m.get("realtime"):
        raise RuntimeError(f"real-time run failed: {m.get('summary')}")
    return m["realtime"]


def run(bin_dir) -> None:
    bin_dir = pathlib.Path(bin_dir).resolve()
    print("## Real-time mode: wake-up latency after the absolute deadline (navctl-node --period-us,")
    print("## C plant over LCM udpm in a private namespace, K = 500 x 10 iterations)")
    try:
        netns.unshare_prefix()
    except netns.NetnsUnavailable as exc:
        print(f"(skipped: {exc})")
        return
    print(f"{'scheduler':22s} {'period':>7s} {'periods':>8s} {'late':>6s} {'overrun':>8s} "
          f"{'p50 us':>7s} {'p99 us':>7s} {'max us':>7s} {'mean us':>8s} {'mlock':>6s} {'fifo':>5s}")
    hists = []
    for label, period, prio, cpu in CASES:
        rt = measure(bin_dir, period, prio, cpu)
        j = rt["jitter_us"]
        print(f"{label:22s} {period:7d} {rt['periods']:8d} {rt['late']:6d} {rt['overruns']:8d} "
              f"{j['p50']:7d} {j['p99']:7d} {j['max']:7d} {j['mean']:8.1f} "
              f"{'yes' if rt['mlockall'] else 'no':>6s} {'yes' if rt['sched_fifo'] else 'no':>5s}")
        if rt["notes"]:
            print(f"  ({rt['notes']})")
        hists.append((f"{'fifo cpu ' + str(cpu) if prio else 'default'}, {period} us", rt["histogram"]))
    print("histogram of the wake-up latency (periods per bin):")
    print(f"{'bin us':>14s} " + " ".join(f"{h[0]:>20s}" for h in hists))
    for i, b in enumerate(hists[0][1]):
        edge = f"{b['lo_us']}..{b['hi_us']}" if b["hi_us"] is not None else f">= {b['lo_us']}"
        print(f"{edge:>14s} " + " ".join(f"{h[1][i]['count']:20d}" for h in hists))


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else ROOT / "build" / "host" / "bin")
