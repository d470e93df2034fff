"""Run inside the CAN VM by tests/sil/test_can_host_path.py (one Python process: each one costs
tens of seconds under emulation): the runner's CAN path on a kernel that has vcan, as on a user's
host with `modprobe vcan`. A tracking, a planning, a navigation run and a slice of the CAN soak
(tools.soak's experiment, sampler and checks, as make soak SOAK_TRANSPORT=can) through
runner.run_can in one go (one guest batch; the native path: vcan0 in a private namespace, no
VM). Writes WORK/driver.json.

    python tests/sil/host_path_driver.py WORK BIN_DIR K ITERATIONS LAW SCENARIO METHOD NAV_LAW NAV_LAPS SOAK_STEPS
"""
import json
import pathlib
import sys
import time

T0 = time.monotonic()


def say(what: str) -> None:
    """A progress line with the seconds since start (a boot under emulation is slow)."""
    print(f"[{time.monotonic() - T0:7.1f} s] {what}", flush=True)


from sil import navigate, plan, runner, track  # noqa: E402
from tools import soak  # noqa: E402


def main(argv) -> int:
    say("imported")
    work, bin_dir = pathlib.Path(argv[0]), pathlib.Path(argv[1])
    K, iterations, law, scenario, method, nav_law = int(argv[2]), int(argv[3]), argv[4], argv[5], argv[6], argv[7]
    nav_laps, soak_steps = int(argv[8]), int(argv[9])
    raw = json.loads(navigate.DEFAULT_EXPERIMENT.read_text())
    raw.update(laps=nav_laps, laws=[nav_law])
    nexp = navigate.effective(raw)
    scn, scn_path = navigate.load_scenario(nexp)
    soak_dir = work / "soak"
    soak_args = soak.parse(["--transport", "can", "--steps", str(soak_steps), "--K", "500",
                            "--windows", "2", "--sample-s", "0.5"])
    runs = [track.can_run(track.effective({}, {"law": law, "K": K, "iterations": iterations}),
                          work / "track", bin_dir),
            plan.can_run(scenario, method, work / "plan", bin_dir),
            navigate.can_run(nexp, scn, scn_path, nav_law, work / "navigate" / nav_law, bin_dir),
            track.can_run(soak.experiment(soak_args), soak_dir, bin_dir)]
    say("jobs ready")
    sampler = soak.Sampler(soak_dir, soak_args.sample_s).start()
    try:
        ms, info = runner.run_can(runs, bin_dir, work_dir=work / "batch")
    finally:
        samples = sampler.stop()
    out = {"vcan": info["vcan"], "status": [m.get("status") for m in ms]}
    say(f"runs done: {out}")
    # the soak's checks and figures, as tools.soak prints them (wall: the node's own)
    out["soak_rc"] = soak.finish(soak_args, ms[3], soak_dir, bin_dir, samples,
                                 ms[3].get("wall_time_s") or 0.0)
    say(f"soak done: {out['soak_rc']}")
    (work / "driver.json").write_text(json.dumps(out) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
