"""The SIL over CAN FD: tracking and planner runs with navctl-node --transport can and the CAN
plants (sil/plants/tracking_can.py, sil/plants/robot_can.py) on vcan0 inside the CAN VM, any
number of runs in ONE boot (sil/transport/can_batch.py). Each run folder gets node.candump (the
node's own frame log), plant.candump, bus.candump (candump -L of the whole bus), metrics.json
(the same keys as an LCM run; per-iteration MSE recomputed from node.candump), summary.txt,
config.json and the node's output.

    ms = run_track_can([(exp, run_dir), ...], bin_dir)      # sil.track.effective() dicts
    ms = run_plan_can([(scenario, method, run_dir, overrides), ...], bin_dir)
    tr, pl = run_batch_can(track_runs, plan_runs, bin_dir)  # both kinds in one boot
"""
from __future__ import annotations

import json
import pathlib
import sys
from typing import Dict, List, Optional

from sil import ROOT

IFNAME = "vcan0"


def build_dir_of(bin_dir: pathlib.Path) -> pathlib.Path:
    """BUILD of BUILD/host/bin (the CAN VM's kernel lives in BUILD/vm)."""
    return pathlib.Path(bin_dir).resolve().parent.parent


def _can_argv(argv: List[str], run_dir: pathlib.Path, ifname: str) -> List[str]:
    """A node argv for LCM with --lcm-url URL and --log X replaced by the CAN options."""
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a == "--lcm-url":
            out += ["--transport", "can", "--ifname", ifname]
            i += 2
            continue
        if a == "--log":
            out += ["--log", str(run_dir / "node.candump")]
            i += 2
            continue
        out.append(a)
        i += 1
    return out


# ------------------------------------------------------------------ tracking
def track_job(exp: dict, run_dir, bin_dir, ifname: str = IFNAME, faults: Optional[dict] = None,
              inject: Optional[list] = None, name: str = "") -> dict:
    """The can_batch job of one tracking experiment (writes config.json)."""
    from sil import track
    run_dir = pathlib.Path(run_dir).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    exp_id = track.experiment_id(exp)
    (run_dir / "config.json").write_text(json.dumps({**exp, "experiment_id": exp_id,
                                                     "transport": "can", "ifname": ifname},
                                                    indent=1) + "\n")
    node = _can_argv(track.node_argv(pathlib.Path(bin_dir), exp, run_dir, exp_id, "x"), run_dir,
                     ifname)
    job = {"name": name or run_dir.name, "kind": "track", "run_dir": str(run_dir),
           "node_argv": node, "faults": faults or {}, "inject": inject or [],
           "plant": {"a_k": exp["a_k"], "plant": exp["plant"], "K": exp["K"],
                     "iterations": exp["iterations"], "experiment_id": exp_id}}
    if exp.get("plant_impl") == "c":
        job["plant_argv"] = [str(pathlib.Path(bin_dir) / "navctl-tracking-plant-can"),
                             "--ifname", ifname, "--a-k", exp["a_k"], "--plant", exp["plant"],
                             "--K", str(exp["K"]), "--iterations", str(exp["iterations"]),
                             "--experiment-id", exp_id, "--log", str(run_dir / "plant.candump"),
                             "--timeout-ms", str(2 * exp["timeout_ms"] + 1000)]
    return job


def analyse_track_can(run_dir: pathlib.Path, K: int) -> dict:
    """sil.track.analyse for a CAN run: from node.candump (first copy of each seq)."""
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    from tools import candump
    from tools.metrics import recompute_iterations
    res = {"mse": [], "max_abs_e": [], "node_mse_agrees": None, "safe_commands": [],
           "counters": None, "config_hash": None, "messages": {"received": 0, "sent": 0}}
    log = pathlib.Path(run_dir) / "node.candump"
    if not log.is_file():
        return res
    seen = set()
    states: Dict[int, Dict[int, tuple]] = {}
    ended = []
    for ch, msg, _ in candump.messages(log):
        if ch in (candump.CH_TRACK_STATE, candump.CH_RUN_PLANT):
            res["messages"]["received"] += 1
        else:
            res["messages"]["sent"] += 1
        first = (ch, msg.seq) not in seen
        if ch == candump.CH_NODE_STATUS:
            res["counters"] = {k: getattr(msg, k) for k in (
                "rx", "tx", "resends", "duplicates", "stale", "unexpected", "malformed",
                "timeouts")}
            continue
        seen.add((ch, msg.seq))
        if not first:
            continue
        if ch == candump.CH_TRACK_STATE:
            states.setdefault(msg.iteration, {}).setdefault(msg.k, (msg.y, msg.yd))
        elif ch == candump.CH_RUN_NODE:
            if msg.kind == 4:
                ended.append((msg.iteration, msg.mse, msg.max_abs_e))
            elif msg.kind == 1:
                res["config_hash"] = f"{msg.config_hash:016x}"
        elif ch == candump.CH_TRACK_CMD and msg.status != 0:
            res["safe_commands"].append({"iteration": msg.iteration, "k": msg.k, "u": msg.u,
                                         "status": msg.status})
    recompute_iterations(res, states, ended, K)
    return res


def _outcome(result: Optional[dict], error: Optional[str]) -> tuple:
    """(node exit code, plant exit code, seconds, error) of a job from its exit.json (result;
    None: the run did not finish inside the VM)."""
    if result is None and error is None:
        error = "the run did not finish inside the VM"
    if not result:
        return 5, None, 0.0, error
    return result.get("node"), result.get("plant"), result.get("seconds", 0.0), error


def finish_track(exp: dict, run_dir, bin_dir, result: Optional[dict], error: Optional[str]) -> dict:
    """metrics.json of a CAN tracking run from its exit.json (result) and node.candump."""
    from sil import track
    run_dir = pathlib.Path(run_dir).resolve()
    node_rc, plant_rc, wall, error = _outcome(result, error)
    res = analyse_track_can(run_dir, exp["K"])
    m = track.finish_experiment(exp, run_dir, pathlib.Path(bin_dir), track.experiment_id(exp),
                                node_rc, plant_rc, error, wall, res)
    m["transport"] = "can"
    if result:
        m["plant_counts"] = result.get("plant_counts")
    m["can"] = _can_line(run_dir)
    (run_dir / "metrics.json").write_text(json.dumps({k: v for k, v in m.items() if k != "summary"},
                                                     indent=1) + "\n")
    return m


def _can_line(run_dir: pathlib.Path) -> Optional[dict]:
    """The node's `can IF rx_frames ...` counters, or None."""
    f = run_dir / "node.out"
    if not f.is_file():
        return None
    for line in f.read_text(errors="replace").splitlines():
        p = line.split()
        if len(p) >= 3 and p[0] == "can":
            d = {"ifname": p[1]}
            d.update({p[i]: int(p[i + 1]) for i in range(2, len(p) - 1, 2)})
            return d
    return None


# ------------------------------------------------------------------ planner
def plan_job(scenario, method: str, run_dir, bin_dir, overrides: Optional[dict] = None,
             ifname: str = IFNAME, faults: Optional[dict] = None, resend_ms: int = 200,
             timeout_ms: int = 5000, name: str = "") -> tuple:
    """(job, context) of one planner run (writes task.json and config.json)."""
    from sil import plan
    path = plan.scenario_path(scenario)
    ov = {k: str(v) if not isinstance(v, str) else v for k, v in (overrides or {}).items()}
    scn = plan.load(path, method, ov)
    run_dir = pathlib.Path(run_dir).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "metrics.json").unlink(missing_ok=True)
    radius = scn.planner["Po"]
    exp_id = plan.experiment_id(scn, radius)
    (run_dir / "task.json").write_text(json.dumps(plan.task_of(scn), indent=1) + "\n")
    config = {"scenario": scn.name, "scenario_file": str(path), "method": method,
              "overrides": ov, "planner": scn.planner, "sense_radius": radius,
              "plant_impl": "python", "resend_ms": resend_ms, "timeout_ms": timeout_ms,
              "experiment_id": exp_id, "transport": "can", "ifname": ifname}
    (run_dir / "config.json").write_text(json.dumps(config, indent=1) + "\n")
    node = [str(pathlib.Path(bin_dir) / "navctl-node"), "--mode", "plan", "--task",
            str(run_dir / "task.json"), "--method", method, "--experiment-id", exp_id,
            "--transport", "can", "--ifname", ifname, "--log", str(run_dir / "node.candump"),
            "--resend-ms", str(resend_ms), "--timeout-ms", str(timeout_ms), "--quiet"]
    job = {"name": name or run_dir.name, "kind": "plan", "run_dir": str(run_dir),
           "node_argv": node, "faults": faults or {},
           "plant": {"scenario": str(path), "overrides": ov, "sense_radius": radius,
                     "experiment_id": exp_id}}
    return job, (scn, method, config, exp_id)


def finish_plan(ctx: tuple, run_dir, bin_dir, result: Optional[dict], error: Optional[str]) -> dict:
    """metrics.json of a CAN planner run (navctl-plan's keys + the SIL's), from node.candump."""
    from sil import plan
    scn, method, config, exp_id = ctx
    run_dir = pathlib.Path(run_dir).resolve()
    node_rc, plant_rc, wall, error = _outcome(result, error)
    m = plan.finish_scenario(scn, method, run_dir, pathlib.Path(bin_dir), config, exp_id, node_rc,
                             plant_rc, error, wall, "python", log_name="node.candump")
    m["transport"] = "can"
    m["can"] = _can_line(run_dir)
    if result:
        m["plant_counts"] = result.get("plant_counts")
    (run_dir / "metrics.json").write_text(json.dumps({k: v for k, v in m.items() if k != "summary"},
                                                     indent=1) + "\n")
    return m


# ------------------------------------------------------------------ batches
def run_batch_can(track_runs: list, plan_runs: list, bin_dir, work_dir=None,
                  rwdirs=(), ifname: str = IFNAME, timeout: float = 7200.0,
                  track_extra: Optional[list] = None, use_vm: Optional[bool] = None) -> tuple:
    """Every run on vcan: on this host when its kernel has vcan, else (or with use_vm True) in
    one VM boot. track_runs: [(exp, run_dir)] or [(exp, run_dir, job_kw)];
    plan_runs: [(scenario, method, run_dir, overrides)]. Returns ([track metrics], [plan
    metrics], batch info {"boot_s", "output"}). Raises VmError when the VM is not ready."""
    from sil.transport import can_batch
    bin_dir = pathlib.Path(bin_dir).resolve()
    jobs, finish = [], []
    for tr in track_runs:
        exp, rd = tr[0], tr[1]
        kw = tr[2] if len(tr) > 2 else {}
        jobs.append(track_job(exp, rd, bin_dir, ifname, **kw))
        finish.append(("track", exp, rd))
    for sc, method, rd, ov in plan_runs:
        job, ctx = plan_job(sc, method, rd, bin_dir, ov, ifname)
        jobs.append(job)
        finish.append(("plan", ctx, rd))
    if not jobs:
        return [], [], {"boot_s": 0.0, "output": ""}
    work = pathlib.Path(work_dir or pathlib.Path(jobs[0]["run_dir"])).resolve()
    r = can_batch.run_jobs(jobs, build_dir_of(bin_dir), work, rwdirs, ifname, timeout, use_vm)
    error = None
    if r["boot"].timed_out:
        error = f"the CAN VM timed out after {r['boot'].seconds:.0f} s"
    tms, pms = [], []
    for (kind, a, rd), res in zip(finish, r["results"]):
        err = error if res is None else None
        if res is None and error is None:
            err = "the run did not finish inside the VM: " + r["output"][-500:].strip()
        if kind == "track":
            tms.append(finish_track(a, rd, bin_dir, res, err))
        else:
            pms.append(finish_plan(a, rd, bin_dir, res, err))
    return tms, pms, {"boot_s": r["boot"].seconds, "output": r["output"]}


def run_track_can(runs: list, bin_dir, **kw) -> list:
    """Tracking runs [(exp, run_dir)] over CAN in one VM boot; their metrics."""
    return run_batch_can(runs, [], bin_dir, **kw)[0]


def run_plan_can(runs: list, bin_dir, **kw) -> list:
    """Planner runs [(scenario, method, run_dir, overrides)] over CAN in one VM boot."""
    return run_batch_can([], runs, bin_dir, **kw)[1]
