"""The SIL transports the reproduction can run through: (tracking runner, planning runner) per
transport. Each runner takes the same arguments as the in-process ones in sil/reproduce.py and
returns the same metrics dict (the run's metrics.json) plus, for tracking, the y/yd traces of
the iterations the plots show."""
import pathlib

TRACE_ITERATIONS = (1, 10, 100)


def _bin_dir() -> pathlib.Path:
    from sil.transport import lcm_bus
    return pathlib.Path(lcm_bus.default_bin_dir()).resolve()


def track_lcm(law: str, alpha: float, iterations: int, run_dir: pathlib.Path,
              plant_impl: str = "python") -> dict:
    """One tracking experiment through node and plant processes over LCM."""
    from sil import track
    exp = track.effective({}, {"law": law, "alpha": alpha, "iterations": iterations,
                               "plant_impl": plant_impl})
    m = track.run_experiment(exp, run_dir, _bin_dir())
    if m["exit_code"] not in (0, 3):
        raise RuntimeError(f"node exit {m['exit_code']} ({m['status']}): {m.get('error', '')}".strip())
    traces = {}
    for n in sorted(set(TRACE_ITERATIONS) | {iterations}):
        if n <= m["iterations_done"]:
            y, yd_next = track.trace(run_dir, _bin_dir(), n)
            # the state at step k carries y[k] and yd[k+1]: align yd to y's index
            yd = [0.5] + list(yd_next[:-1]) if len(yd_next) else []
            traces[n] = (list(y), yd)
    m["traces"] = traces
    return m


def plan_lcm(scenario: str, method: str, run_dir: pathlib.Path) -> dict:
    """One planner scenario through node and robot plant processes over LCM."""
    from sil import plan
    m = plan.run_plan(scenario, method, run_dir, _bin_dir())
    if m.get("exit_code") not in (None, 0, 1):
        raise RuntimeError(f"node exit {m['exit_code']} ({m.get('status')}): {m.get('error', '')}".strip())
    return m


def _available() -> dict:
    runners = {}
    try:
        from sil import track  # noqa: F401
        from sil import plan  # noqa: F401
        runners["lcm"] = (track_lcm, plan_lcm)
    except ImportError:
        pass
    return runners


RUNNERS = _available()
