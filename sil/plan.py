"""python -m sil plan SCENARIO.json --method M [--set NAME=VALUE]... [--out DIR] [--plant-impl python|c]

A planner scenario through the SIL: navctl-node --mode plan (the firmware's planner) and the
robot plant (sil/plants/robot.py, or its C twin navctl-robot-plant with --plant-impl c: the
same bits) exchange LCM messages in lockstep inside a private network
namespace. The node is given only the task (planner parameters, start, goal: task.json in the
run folder); the plant holds the world (the scenario's obstacles) and senses the sources.
SCENARIO is a file or the name of a public scenario (sil/scenarios/NAME.json). The run folder
DIR (created if missing; default: a new temporary folder) receives node.lcmlog, plant.lcmlog,
metrics.json (navctl-plan's JSON keys, from the node's own metrics, plus the SIL's), summary.txt,
task.json, config.json and the processes' output. Exit: 0 reached, 1 not reached (stuck or
max_steps), 2 bad file or option (or a planner error), 4 plant lost, 5 transport error,
6 configuration mismatch (sil/README.md)."""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import pathlib
import sys
import tempfile
import time
from typing import Optional

from sil import runner, safeio
from sil import scenario as scenario_mod
from sil.logs.pathmetrics import path_metrics
from sil.logs.readers import read_plan_log
from sil.transport import faults as faults_mod
from sil.transport import lcm_bus

STATUS = {0: "reached", 1: "unreached", 2: "planner_error", 3: "error", 4: "plant_lost",
          5: "transport_error", 6: "config_mismatch"}
PLANT_IMPLS = ("python", "c")
# the C twins of the robot plant (sil/plants/lockstep/robot_plant.c), per transport
C_PLANT = {"lcm": "navctl-robot-plant", "can": "navctl-robot-plant-can"}
# the robot plant's realism options (issue 21; sil/plants/robot.py, twin sil/sim/plan_run.c)
REALISM_KEYS = ("seed", "noise_sigma", "disturbance_sigma", "y0_sigma")
SCENARIO_DIR = pathlib.Path(__file__).resolve().parent / "scenarios"


class PlanError(ValueError):
    """A bad scenario file or option (exit code 2)."""


def scenario_path(name_or_path) -> pathlib.Path:
    """A scenario file: the path itself if it exists, else sil/scenarios/NAME.json."""
    p = pathlib.Path(name_or_path)
    if p.is_file():
        return p.resolve()
    q = SCENARIO_DIR / f"{name_or_path}.json"
    if q.is_file():
        return q
    return p  # the loader reports "cannot read file"


def _fault_pairs(pairs) -> dict:
    """{name: number} of --fault NAME=VALUE options; PlanError if malformed."""
    try:
        return faults_mod.parse_fault_pairs(pairs)
    except ValueError as exc:
        raise PlanError(str(exc)) from None


def _overrides(sets) -> dict:
    out = {}
    for s in sets or ():
        if "=" not in s:
            raise PlanError(f"--set wants NAME=VALUE, not {s!r}")
        k, v = s.split("=", 1)
        out[k] = v
    return out


def load(path, method: str, overrides: Optional[dict] = None):
    """The validated scenario (sil.scenario.load); PlanError naming the field."""
    if method not in scenario_mod.METHODS:
        raise PlanError(f"--method: unknown method {method!r} (traditional|gnron|conv_vt|exp_vt)")
    try:
        return scenario_mod.load(path, method, overrides)
    except scenario_mod.ScenarioError as exc:
        raise PlanError(f"{path}: {exc}") from None


def check_realism(realism: Optional[dict]) -> dict:
    """The realism options that are on ({} when every sigma is 0: the runs of before issue 21),
    with their seed; PlanError naming a bad key or value."""
    out = {}
    for k, v in (realism or {}).items():
        if k not in REALISM_KEYS:
            raise PlanError(f"unknown realism option {k!r} (known: {', '.join(REALISM_KEYS)})")
        if k == "seed":
            if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < 2 ** 64:
                raise PlanError("seed must be an integer in 0..2^64-1")
        elif (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
              or v < 0):
            raise PlanError(f"{k} must be a finite number >= 0")
        out[k] = v if k == "seed" else float(v)
    if not any(out.get(k, 0.0) > 0.0 for k in REALISM_KEYS[1:]):
        return {}
    return {"seed": out.get("seed", 0),
            **{k: out[k] for k in REALISM_KEYS[1:] if out.get(k, 0.0) > 0.0}}


def _check_loss(loss) -> dict:
    try:
        return faults_mod.check_loss(loss)
    except ValueError as exc:
        raise PlanError(str(exc)) from None


def realism_argv(realism: dict) -> list:
    """The plant options of check_realism's dict."""
    argv = []
    for k in REALISM_KEYS:
        if k in realism:
            argv += [f"--{k.replace('_', '-')}", repr(realism[k]) if k != "seed" else str(realism[k])]
    return argv


def task_of(scn) -> dict:
    """The node's task: the scenario without its obstacles (resolved planner keys)."""
    planner = {k: v for k, v in scn.planner.items() if k != "method"}
    return {"name": scn.name, "dim": scn.dim, "start": scn.start, "goal": scn.goal,
            "planner": planner}


def experiment_id(scn, sense_radius: float, realism: Optional[dict] = None) -> str:
    """16 hex digits identifying the run's world and task (floats by their exact repr), and
    the robot's realism options when on (without: the ids of before issue 21)."""
    doc = {"name": scn.name, "dim": scn.dim, "start": scn.start, "goal": scn.goal,
           "points": scn.points, "cylinders": scn.cylinders,
           "planner": scn.planner, "sense_radius": sense_radius}
    if realism:
        doc["realism"] = realism
    canon = json.dumps(doc, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canon.encode()).hexdigest()[:16]


def _json_num(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def analyse(run_dir: pathlib.Path, bin_dir: pathlib.Path, scn, method: str,
            log_name: str = "node.lcmlog") -> dict:
    """The run from the node's log: the node's reported metrics (planner_result_t), the path
    (positions the plant reported, the goal when reached), and the same metrics recomputed in
    Python (sil/logs/pathmetrics.py) from the logged path and clearances."""
    log = run_dir / log_name
    if not log.is_file():
        return {"log": None, "python": None}
    lg = read_plan_log(log, bin_dir, goal=scn.goal)
    py = None
    try:
        py = path_metrics(lg["path_list"], lg["clearance_list"], scn.planner["turn_deg"],
                          lg["iterations"], lg["vt_steps"])
    except ValueError:
        py = None
    return {"log": lg, "python": py}


KEYS_NUM = ("length", "min_dist", "Q")
KEYS_INT = ("iterations", "turns", "n_vt")


def _agree(node: dict, py: dict) -> bool:
    """Node and Python metrics equal bit for bit (floats compared by their hex form)."""
    def fx(v):
        return float(v).hex()
    if any(fx(node[k]) != fx(py[k]) for k in KEYS_NUM):
        return False
    if any(int(node[k]) != int(py[k]) for k in KEYS_INT):
        return False
    return node["turns_by_deg"] == py["turns_by_deg"] and list(node["vt_steps"]) == list(py["vt_steps"])


def run_scenario(scn, scen_path: pathlib.Path, method: str, run_dir, bin_dir=None,
                 overrides: Optional[dict] = None, plant_impl: str = "python",
                 resend_ms: int = 200, timeout_ms: int = 5000,
                 sense_radius: Optional[float] = None, url: str = lcm_bus.DEFAULT_URL,
                 realism: Optional[dict] = None, loss: Optional[dict] = None,
                 loss_seed: int = 0) -> dict:
    """Runs one validated scenario (sil.scenario.load with method) through the SIL into run_dir;
    returns the metrics written to run_dir/metrics.json (exit_code = the node's). realism: the
    robot plant's options (check_realism; default off); loss: message-loss faults on its answers
    (sil/transport/faults.py check_loss; drop_seed default loss_seed)."""
    realism = check_realism(realism)
    loss = _check_loss(loss)
    check_plant_impl(plant_impl, realism, loss)
    bin_dir = pathlib.Path(bin_dir or lcm_bus.default_bin_dir()).resolve()
    run_dir = pathlib.Path(run_dir).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    runner.clear(run_dir, ("node.lcmlog", "plant.lcmlog", "exit.json", "node.pid", "plant.pid",
                           "plant.ready", "metrics.json"))
    radius = scn.planner["Po"] if sense_radius is None else float(sense_radius)
    exp_id = experiment_id(scn, radius, realism)
    overrides = dict(overrides or {})
    (run_dir / "task.json").write_text(json.dumps(task_of(scn), indent=1) + "\n")
    config = {"scenario": scn.name, "scenario_file": str(scen_path), "method": method,
              "overrides": {k: str(v) for k, v in overrides.items()}, "planner": scn.planner,
              "sense_radius": radius, "plant_impl": plant_impl, "resend_ms": resend_ms,
              "timeout_ms": timeout_ms, "experiment_id": exp_id}
    if realism:
        config["realism"] = realism
    if loss:
        config["faults"] = loss
    (run_dir / "config.json").write_text(json.dumps(config, indent=1) + "\n")
    node = node_argv(bin_dir, run_dir, method, exp_id, runner.lcm_bus_args(url, run_dir),
                     resend_ms, timeout_ms)
    prog = ([str(bin_dir / C_PLANT["lcm"])] if plant_impl == "c"
            else [sys.executable, "-m", "sil.plants.robot"])
    plant = [*prog, str(scen_path), "--experiment-id", exp_id,
             "--sense-radius", repr(radius), "--lcm-url", url, "--log", str(run_dir / "plant.lcmlog"),
             "--timeout-ms", str(2 * timeout_ms + 1000), "--ready-file", str(run_dir / "plant.ready"),
             "--bin", str(bin_dir)] + realism_argv(realism) + faults_mod.loss_argv(loss, loss_seed)
    for k, v in overrides.items():
        plant += ["--set", f"{k}={v}"]
    t0 = time.monotonic()
    node_rc, plant_rc, error = runner.launch(run_dir, runner.procs(run_dir, plant, node))
    wall = time.monotonic() - t0
    return finish_scenario(scn, method, run_dir, bin_dir, config, exp_id, node_rc, plant_rc, error,
                           wall, plant_impl)


def check_plant_impl(plant_impl: str, realism: Optional[dict] = None,
                     loss: Optional[dict] = None) -> None:
    """PlanError unless plant_impl is python or c; the C twin has neither the realism options
    nor the answer faults (they are the Python plant's)."""
    if plant_impl not in PLANT_IMPLS:
        raise PlanError(f"--plant-impl {plant_impl!r}: python or c")
    if plant_impl == "c" and (realism or loss):
        raise PlanError("--plant-impl c: the C robot plant twin has no realism options and no "
                        "answer faults (use the Python plant)")


def node_argv(bin_dir: pathlib.Path, run_dir: pathlib.Path, method: str, exp_id: str, bus: list,
              resend_ms: int, timeout_ms: int) -> list:
    """navctl-node --mode plan's command line; bus: runner.lcm_bus_args or can_bus_args."""
    return [str(bin_dir / "navctl-node"), "--mode", "plan", "--task", str(run_dir / "task.json"),
            "--method", method, "--experiment-id", exp_id, *bus, "--resend-ms", str(resend_ms),
            "--timeout-ms", str(timeout_ms), "--quiet"]


def finish_scenario(scn, method: str, run_dir: pathlib.Path, bin_dir: pathlib.Path, config: dict,
                    exp_id: str, node_rc, plant_rc, error, wall: float, plant_impl: str,
                    log_name: str = "node.lcmlog") -> dict:
    """The metrics of a finished run from the node's log run_dir/log_name (an LCM log, or a
    candump log of a CAN run), written to metrics.json and summary.txt; returned with the
    summary line."""
    an = analyse(run_dir, bin_dir, scn, method, log_name)
    lg, py = an["log"], an["python"]
    node_res = lg["result"] if lg else None
    base = node_res if node_res is not None else py
    status = STATUS.get(node_rc, "error")
    if node_rc in (0, 1) and node_res is not None:
        status = node_res["status"]
    elif runner.interrupted(error):
        status = "interrupted"
    metrics = {"scenario": scn.name, "method": method, "status": status}
    for k in ("iterations", "length", "min_dist", "turn_deg", "turns", "turns_by_deg", "Q",
              "n_vt", "vt_steps"):
        if k == "turn_deg":
            metrics[k] = scn.planner["turn_deg"]
        elif base is not None:
            metrics[k] = _json_num(base[k])
        else:
            metrics[k] = None
    metrics["path"] = [[_json_num(v) for v in p] for p in (lg["path_list"] if lg else [])]
    steps = lg["iterations"] if lg else 0
    metrics.update({
        "exit_code": node_rc, "plant_exit_code": plant_rc,
        "node_metrics": node_res is not None,
        "python_metrics_agree": (_agree(node_res, py) if node_res is not None and py is not None
                                 else None),
        "vt_positions": lg["vt_positions"].tolist() if lg else [],
        "collisions": node_res["collisions"] if node_res else None,
        "first_collision_j": node_res["first_collision_j"] if node_res else None,
        "safe_commands": lg["safe_commands"] if lg else [],
        "counters": lg["counters"] if lg else None,
        "messages": lg["messages"] if lg else None,
        "config_hash": lg["config_hash"] if lg else None, "experiment_id": exp_id,
        "plant_impl": plant_impl, "wall_time_s": wall,
        "steps_per_s": steps / wall if wall > 0 else None, "config": config,
    })
    if node_res is not None and node_res["planner_error"]:
        metrics["planner_error"] = node_res["planner_error"]
    if error:
        metrics["error"] = error
    elif node_rc not in (0, 1):
        err = (run_dir / "node.err")
        text = err.read_text().strip() if err.is_file() else ""
        if text:
            metrics["error"] = text.splitlines()[-1]
    (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=1) + "\n")
    md = metrics["min_dist"]
    summary = (f"status {status} scenario {scn.name} method {method} iterations "
               f"{metrics['iterations']} length {metrics['length']!r} min_dist {md!r} turns "
               f"{metrics['turns']} Q {metrics['Q']!r} n_vt {metrics['n_vt']} plant {plant_impl} "
               f"exit {node_rc} run {run_dir}")
    (run_dir / "summary.txt").write_text(summary + "\n")
    metrics_out = dict(metrics)
    metrics_out["summary"] = summary
    return metrics_out


# ------------------------------------------------------------------ over CAN
def plan_job(scenario, method: str, run_dir, bin_dir, overrides: Optional[dict] = None,
             ifname: str = runner.IFNAME, faults: Optional[dict] = None, resend_ms: int = 200,
             timeout_ms: int = 5000, name: str = "", plant_impl: str = "python",
             realism: Optional[dict] = None, loss: Optional[dict] = None,
             loss_seed: int = 0) -> tuple:
    """(job, context) of one planner run over CAN FD (writes task.json and config.json);
    plant_impl c: the C twin navctl-robot-plant-can (started by can_batch as a program);
    loss: the loss faults on the plant's answers (as over LCM)."""
    realism = check_realism(realism)
    loss = _check_loss(loss)
    check_plant_impl(plant_impl, realism, loss)
    bin_dir = pathlib.Path(bin_dir).resolve()
    path = scenario_path(scenario)
    ov = {k: str(v) if not isinstance(v, str) else v for k, v in (overrides or {}).items()}
    scn = load(path, method, ov)
    run_dir = pathlib.Path(run_dir).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "metrics.json").unlink(missing_ok=True)
    radius = scn.planner["Po"]
    exp_id = experiment_id(scn, radius, realism)
    (run_dir / "task.json").write_text(json.dumps(task_of(scn), indent=1) + "\n")
    config = {"scenario": scn.name, "scenario_file": str(path), "method": method,
              "overrides": ov, "planner": scn.planner, "sense_radius": radius,
              "plant_impl": plant_impl, "resend_ms": resend_ms, "timeout_ms": timeout_ms,
              "experiment_id": exp_id, "transport": "can", "ifname": ifname}
    if realism:
        config["realism"] = realism
    (run_dir / "config.json").write_text(json.dumps(config, indent=1) + "\n")
    node = node_argv(pathlib.Path(bin_dir), run_dir, method, exp_id,
                     runner.can_bus_args(ifname, run_dir), resend_ms, timeout_ms)
    job = {"name": name or run_dir.name, "kind": "plan", "run_dir": str(run_dir),
           "node_argv": node, "faults": faults or {},
           "plant": {"scenario": str(path), "overrides": ov, "sense_radius": radius,
                     "experiment_id": exp_id, "realism": realism}}
    if loss:
        job["plant"]["answer_faults"] = dict(loss, seed=loss_seed)
        config["faults"] = loss
    if plant_impl == "c":
        job["plant_argv"] = [str(bin_dir / C_PLANT["can"]), str(path), "--ifname", ifname,
                             *[a for k, v in ov.items() for a in ("--set", f"{k}={v}")],
                             "--sense-radius", repr(radius), "--experiment-id", exp_id,
                             "--log", str(run_dir / "plant.candump"),
                             "--timeout-ms", str(2 * timeout_ms + 1000)]
    return job, (scn, method, config, exp_id)


def finish_plan(ctx: tuple, run_dir, bin_dir, result: Optional[dict], error: Optional[str]) -> dict:
    """metrics.json of a CAN planner run (navctl-plan's keys + the SIL's), from node.candump."""
    scn, method, config, exp_id = ctx
    run_dir = pathlib.Path(run_dir).resolve()
    node_rc, plant_rc, wall, error = runner.outcome(result, error)
    m = finish_scenario(scn, method, run_dir, pathlib.Path(bin_dir), config, exp_id, node_rc,
                        plant_rc, error, wall, config["plant_impl"], log_name="node.candump")
    m["transport"] = "can"
    m["can"] = runner.can_line(run_dir)
    runner.note_capture(run_dir, m)
    if result:
        m["plant_counts"] = result.get("plant_counts")
    runner.write_metrics(run_dir, m)
    return m


def can_run(scenario, method: str, run_dir, bin_dir, overrides: Optional[dict] = None,
            ifname: str = runner.IFNAME, **job_kw) -> tuple:
    """(job, finish) of one planner run for runner.run_can (job_kw: plan_job's plant_impl,
    realism, loss, loss_seed)."""
    job, ctx = plan_job(scenario, method, run_dir, bin_dir, overrides, ifname, **job_kw)
    return job, lambda result, error: finish_plan(ctx, run_dir, bin_dir, result, error)


def run_plan_can(runs: list, bin_dir, ifname: str = runner.IFNAME, plant_impl: str = "python",
                 **kw) -> list:
    """Planner runs [(scenario, method, run_dir, overrides[, plan_job keywords])] over CAN in
    one go (plant_impl: the default of the runs' plan_job keywords)."""
    return runner.run_can([can_run(r[0], r[1], r[2], bin_dir, r[3], ifname,
                                   **{"plant_impl": plant_impl, **(r[4] if len(r) > 4 else {})})
                           for r in runs],
                          bin_dir, ifname=ifname, **kw)[0]


def run_plan(scenario_path_or_name, method: str, run_dir, bin_dir=None,
             overrides: Optional[dict] = None, plant_impl: str = "python",
             realism: Optional[dict] = None, loss: Optional[dict] = None,
             loss_seed: int = 0) -> dict:
    """One planner run through the SIL (for the reproduction runner): loads and validates the
    scenario (PlanError on a bad file or option), runs node and robot plant in a private
    namespace into run_dir, returns the metrics dict written to run_dir/metrics.json."""
    path = scenario_path(scenario_path_or_name)
    ov = {k: str(v) if not isinstance(v, str) else v for k, v in (overrides or {}).items()}
    scn = load(path, method, ov)
    m = run_scenario(scn, path, method, run_dir, bin_dir, ov, plant_impl, realism=realism,
                     loss=loss, loss_seed=loss_seed)
    m.pop("summary", None)
    return m


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m sil plan", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", help="scenario JSON file or public scenario name")
    ap.add_argument("--method", required=True, help="traditional|gnron|conv_vt|exp_vt")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="override a planner key of the file (repeatable; as navctl-plan)")
    ap.add_argument("--transport", choices=["lcm", "can"], default="lcm",
                    help="lcm (default: a private network namespace) or can: CAN FD frames on a "
                    "SocketCAN interface inside the CAN VM (sil/runner.py)")
    ap.add_argument("--ifname", default="vcan0", help="CAN FD interface (--transport can; default vcan0)")
    ap.add_argument("--can-profile", dest="can_profile", choices=["fd", "classic"], default="fd",
                    help="--transport can: fd (default: CAN FD frames) or classic (ISO 11898-1 "
                         "frames of at most 8 bytes: each message cut into parts, "
                         "firmware/frames/can_seg.h)")
    ap.add_argument("--vm", action="store_true",
                    help="--transport can: run in the CAN VM even when this kernel has vcan "
                         "(default: on this host in a private namespace when it can, else the VM)")
    ap.add_argument("--target", default="host",
                    help="host (default), or an MCU image processor in the loop: m4f, m7, "
                    "rv32imafc (make pil; qemu -icount, the UART as SLCAN; sil/plan_pil.py)")
    ap.add_argument("--out", help="run folder (created if missing; default: a new temporary folder)")
    ap.add_argument("--plant-impl", dest="plant_impl", default="python",
                    help="python (default: sil/plants/robot.py) or c (its C twin navctl-robot-plant, "
                    "navctl-robot-plant-can over CAN: the same bits)")
    ap.add_argument("--sense-radius", dest="sense_radius", type=float,
                    help="the robot's sensing radius (default: the planner's Po)")
    runner.realism_fault_options(ap, "robot plant", (
        ("noise_sigma", "measurement noise sigma: the node gets position + SIGMA * gaussian "
         "per axis"),
        ("disturbance_sigma", "input disturbance sigma: the robot moves to the command + "
         "SIGMA * gaussian per axis"),
        ("y0_sigma", "initial-state jitter sigma: the robot starts at start + SIGMA * gaussian "
         "per axis")))
    ap.add_argument("--resend-ms", dest="resend_ms", type=int, default=200)
    ap.add_argument("--timeout-ms", dest="timeout_ms", type=int, default=5000)
    ap.add_argument("--json", help="also write navctl-plan's JSON (the metrics.json keys of "
                    "navctl-plan only) to FILE ('-' = stdout)")
    ap.add_argument("--quiet", action="store_true", help="print only the summary line")
    ap.add_argument("--bin", help="folder of the host programs (default $NAVCTL_BIN or build/host/bin)")
    return ap


PLAN_KEYS = ("scenario", "method", "status", "iterations", "length", "min_dist", "turn_deg",
             "turns", "turns_by_deg", "Q", "n_vt", "vt_steps", "path")


def main(argv: list) -> int:
    ap = _parser()
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    try:
        check_plant_impl(args.plant_impl)
        for key, v, lo in (("--resend-ms", args.resend_ms, 1), ("--timeout-ms", args.timeout_ms, 1)):
            if not lo <= v <= 3600000:
                raise PlanError(f"{key} must be in 1..3600000")
        if args.sense_radius is not None and not (math.isfinite(args.sense_radius) and args.sense_radius > 0):
            raise PlanError("--sense-radius must be a finite number > 0")
        path = scenario_path(args.scenario)
        overrides = _overrides(args.set)
        scn = load(path, args.method, overrides)
        realism = check_realism({k: getattr(args, k) for k in REALISM_KEYS
                                 if getattr(args, k) is not None})
        loss = _check_loss(_fault_pairs(args.fault))
    except PlanError as exc:
        sys.stderr.write(f"sil plan: {exc}\n")
        return 2
    bin_dir = pathlib.Path(args.bin).resolve() if args.bin else lcm_bus.default_bin_dir()
    if not (bin_dir / "navctl-node").is_file() or not (lcm_bus.gen_python_dir(bin_dir) / "navctl").is_dir():
        sys.stderr.write(f"sil plan: navctl-node or the generated LCM types not built in {bin_dir} "
                         "(run make)\n")
        return 2
    if args.plant_impl == "c" and args.target != "host":
        sys.stderr.write("sil plan: --target plays the Python robot plant over the image's UART "
                         "(no --plant-impl c)\n")
        return 2
    if args.plant_impl == "c" and not (bin_dir / C_PLANT[args.transport]).is_file():
        sys.stderr.write(f"sil plan: {C_PLANT[args.transport]} not built in {bin_dir} (run make)\n")
        return 2
    try:  # every output path, before the run (exit 2)
        if args.json is not None:
            safeio.check_output(args.json, "--json")
        run_dir = (safeio.check_out_dir(args.out) if args.out is not None
                   else pathlib.Path(tempfile.mkdtemp(prefix="navctl-plan-")))
    except safeio.InputError as exc:
        sys.stderr.write(f"sil plan: {exc}\n")
        return 2
    if args.target != "host":
        from sil import plan_pil  # (it imports this module)
        if realism or loss:
            sys.stderr.write("sil plan: the realism options and --fault are not available with "
                             "--target (the PIL plant has none)\n")
            return 2
        if args.transport != "lcm":
            sys.stderr.write("sil plan: --target runs over the image's UART (no --transport)\n")
            return 2
        runner.handle_stop_signals()  # INT, TERM, HUP: qemu stopped, run folder written, exit 5
        try:
            m = plan_pil.run_scenario(scn, path, args.method, run_dir, args.target, bin_dir,
                                      overrides=overrides, resend_ms=args.resend_ms,
                                      timeout_ms=args.timeout_ms, sense_radius=args.sense_radius)
        except (FileNotFoundError, ValueError) as exc:
            sys.stderr.write(f"sil plan: {exc}\n")
            return 2
        return _report(args, scn, m)
    if args.transport == "can":
        if args.sense_radius is not None:
            sys.stderr.write("sil plan: --sense-radius is not available with --transport can\n")
            return 2
        runner.handle_stop_signals()  # INT, TERM, HUP: to the VM's group, run folder, exit 5
        try:
            m = run_plan_can([(path, args.method, run_dir, overrides,
                               dict(realism=realism, loss=loss, loss_seed=args.seed or 0))], bin_dir,
                             ifname=args.ifname, plant_impl=args.plant_impl,
                             use_vm=True if args.vm else None, can_profile=args.can_profile)[0]
        except runner.VmError as exc:
            sys.stderr.write(f"sil plan: {exc}\n")
            return 5
        return _report(args, scn, m)
    if runner.enter_namespace("sil plan") is not None:
        return 5
    runner.handle_stop_signals()  # INT, TERM, HUP: forwarded, run folder written, exit 5
    m = run_scenario(scn, path, args.method, run_dir, bin_dir, overrides, args.plant_impl,
                     args.resend_ms, args.timeout_ms, args.sense_radius, realism=realism,
                     loss=loss, loss_seed=args.seed or 0)
    return _report(args, scn, m)


def _report(args, scn, m: dict) -> int:
    """Prints a finished run (as the options ask) and returns the node's exit code."""
    if m.get("error"):
        sys.stderr.write(f"sil plan: {m['error']}\n")
    if m["python_metrics_agree"] is False and m.get("pil", {}).get("real") == "float":
        sys.stderr.write("sil plan: note: the metrics recomputed from the log (binary64) differ from "
                         "the float image's; its bits are those of the float build of navctl-plan\n")
    elif m["python_metrics_agree"] is False:
        sys.stderr.write("sil plan: warning: the metrics recomputed from the log differ from the node's\n")
    if args.json:
        text = json.dumps({k: m[k] for k in PLAN_KEYS}, indent=1) + "\n"
        if args.json == "-":
            sys.stdout.write(text)
        else:
            try:
                pathlib.Path(args.json).write_text(text)
            except OSError as exc:  # (checked before the run; a full disk, ...): exit 2
                sys.stderr.write(f"sil plan: --json {args.json}: cannot write: {exc.strerror or exc}\n")
                return 2
    if not args.quiet and args.json != "-":
        over = (f"PIL on {args.target}" if args.target != "host"
                else f"SIL over {args.transport.upper()}")
        print(f"{scn.name} {args.method}: {m['status']} after {m['iterations']} iterations ({over})")
        print(f"  length {m['length']}  min_dist {m['min_dist']}  turns(>{m['turn_deg']:g} deg) "
              f"{m['turns']}  Q {m['Q']}  virtual targets {m['n_vt']}")
    if args.json != "-":
        print(m["summary"])
    return int(m["exit_code"]) if m["exit_code"] is not None else 5


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
