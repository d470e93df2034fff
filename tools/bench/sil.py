"""SIL benchmark (make bench): lockstep steps per second through the SIL (navctl-node + plant
over LCM in a private namespace) with the C plant twin and with the Python plant, beside the
round trip of a bare C LCM ping-pong on the same kind of bus. One step = one round trip, so
the ratio SIL steps/s / ping-pong round trips/s is the SIL's efficiency (target >= 0.5 with the
C plant). Rates are taken from the node's log timestamps (process start-up excluded)."""
import json
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent.parent

from sil import track
from sil.transport import lcm_bus, netns


def pingpong(bin_dir: pathlib.Path, count: int = 20000) -> dict:
    """Bare C LCM ping-pong in a private namespace: {per_s, p50_us, p99_us, max_us}."""
    exe = str(bin_dir / "navctl-lcm-pingpong")
    with tempfile.TemporaryDirectory(prefix="navctl-bench-") as d:
        d = pathlib.Path(d)
        spec = {"dir": str(d), "primary": "ping", "grace_s": 5.0, "procs": [
            {"name": "echo", "argv": [exe, "--role", "echo", "--count", str(count)],
             "stdout": str(d / "echo.out"), "stderr": str(d / "echo.err")},
            {"name": "ping", "argv": [exe, "--role", "ping", "--count", str(count)],
             "stdout": str(d / "ping.out"), "stderr": str(d / "ping.err")}]}
        (d / "spec.json").write_text(json.dumps(spec))
        subprocess.run(netns.wrap([sys.executable, "-m", "sil.transport.lcm_bus", "launch",
                                   str(d / "spec.json")]), env=netns.child_env(), check=True,
                       capture_output=True, timeout=300)
        words = (d / "ping.out").read_text().split()
    return {k: float(words[words.index(k) + 1]) for k in ("per_s", "p50_us", "p99_us", "max_us")}


def sil_rate(bin_dir: pathlib.Path, impl: str, iterations: int = 20) -> dict:
    """One SIL tracking run: steps/s from the node log's first to last event, and wall time."""
    exp = track.effective({}, {"iterations": iterations, "plant_impl": impl})
    with tempfile.TemporaryDirectory(prefix="navctl-bench-") as d:
        m = track.run_experiment(exp, pathlib.Path(d), bin_dir)
        ts = [t for _, _, t in lcm_bus.read_log(pathlib.Path(d) / "node.lcmlog")]
    if m["exit_code"] != 0:
        raise RuntimeError(f"SIL run with the {impl} plant failed: {m.get('summary')}")
    steps = iterations * exp["K"]
    return {"steps": steps, "per_s": steps / ((ts[-1] - ts[0]) / 1e6), "wall_s": m["wall_time_s"]}


def run(bin_dir) -> None:
    bin_dir = pathlib.Path(bin_dir).resolve()
    print("## SIL over LCM (udpm in a private network namespace): lockstep rate")
    try:
        netns.unshare_prefix()
    except netns.NetnsUnavailable as exc:
        print(f"(skipped: {exc})")
        return
    pp = pingpong(bin_dir)
    c = sil_rate(bin_dir, "c")
    py = sil_rate(bin_dir, "python")
    print(f"{'what':34s} {'per second':>11s} {'ratio':>6s}  notes")
    print(f"{'bare C ping-pong round trips':34s} {pp['per_s']:11.0f} {1.0:6.2f}  "
          f"p50 {pp['p50_us']:.1f} us, p99 {pp['p99_us']:.1f} us, max {pp['max_us']:.0f} us")
    print(f"{'SIL steps, C plant twin':34s} {c['per_s']:11.0f} {c['per_s'] / pp['per_s']:6.2f}  "
          f"{c['steps']} steps, run wall time {c['wall_s']:.2f} s (target ratio >= 0.5)")
    print(f"{'SIL steps, Python plant':34s} {py['per_s']:11.0f} {py['per_s'] / pp['per_s']:6.2f}  "
          f"{py['steps']} steps, run wall time {py['wall_s']:.2f} s")


if __name__ == "__main__":
    run(sys.argv[1] if len(sys.argv) > 1 else lcm_bus.default_bin_dir())
