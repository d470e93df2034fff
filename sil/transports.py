"""The SIL transports the reproduction can run through: (tracking runner, planning runner) per
transport. Each runner takes the same arguments as the in-process ones in sil/reproduce.py and
returns the same metrics dict (the run's metrics.json) plus, for tracking, the y/yd traces of
the iterations the plots show."""
import pathlib

from sil import plan, runner, track
from sil.logs.readers import read_track_log
from sil.transport import lcm_bus

TRACE_ITERATIONS = (1, 10, 100)


def _bin_dir() -> pathlib.Path:
    return pathlib.Path(lcm_bus.default_bin_dir()).resolve()


def track_lcm(law: str, alpha: float, iterations: int, run_dir: pathlib.Path,
              plant_impl: str = "python") -> dict:
    """One tracking experiment through node and plant processes over LCM."""
    exp = track.effective({}, {"law": law, "alpha": alpha, "iterations": iterations,
                               "plant_impl": plant_impl})
    m = track.run_experiment(exp, run_dir, _bin_dir())
    if m["exit_code"] not in (0, 3):
        raise RuntimeError(f"node exit {m['exit_code']} ({m['status']}): {m.get('error', '')}".strip())
    traces = {}
    wanted = [n for n in sorted(set(TRACE_ITERATIONS) | {iterations}) if n <= m["iterations_done"]]
    for n, (y, yd_next) in track.traces(run_dir, _bin_dir(), wanted).items():
        # the state at step k carries y[k] and yd[k+1]: align yd to y's index
        yd = [0.5] + list(yd_next[:-1]) if len(yd_next) else []
        traces[n] = (list(y), yd)
    m["traces"] = traces
    return m


def plan_lcm(scenario: str, method: str, run_dir: pathlib.Path) -> dict:
    """One planner scenario through node and robot plant processes over LCM."""
    m = plan.run_plan(scenario, method, run_dir, _bin_dir())
    if m.get("exit_code") not in (None, 0, 1):
        raise RuntimeError(f"node exit {m['exit_code']} ({m.get('status')}): {m.get('error', '')}".strip())
    return m


def batch_can(jobs: list, iterations: int, out: pathlib.Path, plant_impl: str = "python") -> list:
    """The whole reproduction over CAN in ONE boot of the CAN VM (sil/runner.py): jobs are
    reproduce's ("track", law, alpha) / ("plan", scenario, method); returns [(job, metrics or
    the exception)], tracking metrics with the traces of the plotted iterations."""
    runs = []
    for kind, a, b in jobs:
        if kind == "track":
            exp = track.effective({}, {"law": a, "alpha": b, "iterations": iterations,
                                       "plant_impl": plant_impl})
            runs.append(track.can_run(exp, out / f"track-{a}-alpha{b:g}", _bin_dir()))
        else:
            runs.append(plan.can_run(a, b, out / f"plan-{a}-{b}", _bin_dir()))
    ms, _info = runner.run_can(runs, _bin_dir(), work_dir=out, rwdirs=[out])
    res = []
    for job, m in zip(jobs, ms):
        ok = (0, 3) if job[0] == "track" else (0, 1)
        if m.get("exit_code") not in ok:
            res.append((job, RuntimeError(f"node exit {m.get('exit_code')} ({m.get('status')}): "
                                          f"{m.get('error', '')}".strip())))
            continue
        if job[0] == "track":
            log = pathlib.Path(out / f"track-{job[1]}-alpha{job[2]:g}") / "node.candump"
            t = read_track_log(log) if log.is_file() else {}
            m["traces"] = {}
            for n in sorted(set(TRACE_ITERATIONS) | {iterations}):
                if n in t:
                    yd_next = list(t[n]["yd_next"])
                    m["traces"][n] = (list(t[n]["y"]), [0.5] + yd_next[:-1] if yd_next else [])
        res.append((job, m))
    return res


# over CAN the runs go to one VM boot together (reproduce calls batch_can)
RUNNERS = {"lcm": (track_lcm, plan_lcm), "can": (None, None)}


# ------------------------------------------------------------------ processor in the loop
def _track_pil(target: str):
    """The tracking runner of transport pil-<target>: the MCU image under qemu is the node
    (sil/track_pil.py), the plant the host's Python plant; traces from its node.candump."""

    def run(law: str, alpha: float, iterations: int, run_dir: pathlib.Path,
            plant_impl: str = "python") -> dict:
        from sil import track_pil
        exp = track.effective({}, {"law": law, "alpha": alpha, "iterations": iterations})
        m = track_pil.run_experiment(exp, run_dir, target, _bin_dir())
        if m["exit_code"] not in (0, 3):
            raise RuntimeError(f"node exit {m['exit_code']} ({m['status']}): {m.get('error', '')}".strip())
        log = pathlib.Path(run_dir) / "node.candump"
        t = read_track_log(log) if log.is_file() else {}
        m["traces"] = {}
        for n in sorted(set(TRACE_ITERATIONS) | {iterations}):
            if n in t:
                yd_next = list(t[n]["yd_next"])
                m["traces"][n] = (list(t[n]["y"]), [0.5] + yd_next[:-1] if yd_next else [])
        return m
    return run


def _plan_pil(target: str):
    """The planning runner of transport pil-<target>: the image plans (sil/plan_pil.py) against
    the host's Python robot plant; the same metrics as plan_lcm (float images: the float
    build's bits)."""

    def run(scenario: str, method: str, run_dir: pathlib.Path) -> dict:
        from sil import plan_pil
        path = plan.scenario_path(scenario)
        scn = plan.load(path, method)
        m = plan_pil.run_scenario(scn, path, method, run_dir, target, _bin_dir())
        m.pop("summary", None)
        if m.get("exit_code") not in (0, 1):
            raise RuntimeError(f"node exit {m['exit_code']} ({m.get('status')}): {m.get('error', '')}".strip())
        return m
    return run


def golden_reference(transport: str):
    """For a float PIL target, the reference of the reproduction's golden check: fn(law, n) ->
    the MSE of iteration n (alpha 1, K 500) of navctl-track of the float-pmath build (the
    image's real type and math; SPEC's golden values are binary64 figures). None otherwise."""
    if not transport.startswith("pil-"):
        return None
    from sil import track_pil
    from sil.transport import pil
    target = transport[4:]
    cross = track_pil.default_cross_dir(_bin_dir())
    try:
        real = pil.targets(cross)[target]["real"]
    except (FileNotFoundError, KeyError):
        return None
    if real != "float":
        return None
    exe = runner.build_dir_of(_bin_dir()) / "float-pmath" / "bin" / "navctl-track"
    cache = {}

    def ref(law: str, n: int) -> float:
        if law not in cache:
            import csv
            import subprocess
            import tempfile
            with tempfile.TemporaryDirectory(prefix="navctl-golden-") as d:
                out = pathlib.Path(d) / "ref.csv"
                subprocess.run([str(exe), "--law", law, "--alpha", "1", "--K", "500",
                                "--iterations", "100", "--quiet", "--csv", str(out)], check=True,
                               stdout=subprocess.DEVNULL)
                with open(out) as f:
                    cache[law] = [float(r["mse"]) for r in csv.DictReader(f)]
        return cache[law][n - 1]
    ref.label = f"{target} (float): navctl-track of the float-pmath build, bit for bit"
    return ref


# make sil TARGET=m4f: the tracking rows and the planner rows through PIL on that target
for _t in ("m4f", "m7", "rv32imafc"):
    RUNNERS[f"pil-{_t}"] = (_track_pil(_t), _plan_pil(_t))
