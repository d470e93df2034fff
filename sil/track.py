"""python -m sil track [EXPERIMENT.json] [options] [--out DIR] [--plant-impl c|python]

The SPEC 2.3 tracking experiment through the SIL: navctl-node (the firmware) and a plant process
exchange LCM messages in lockstep inside a private network namespace. Options are
navctl-track's (they override the experiment file; with neither, SPEC's defaults). The run folder
DIR (created if missing; default: a new temporary folder) receives node.lcmlog, plant.lcmlog,
metrics.json, summary.txt, config.json and the processes' output. The exit code is the node's
(sil/README.md has the table)."""
import argparse
import hashlib
import json
import math
import os
import pathlib
import shlex
import sys
import tempfile
import time
from typing import Dict, List, Optional

import numpy as np

from sil import runner, safeio, track_pil  # track_pil uses this module's functions at call time only
from sil.logs import candump
from sil.logs.metrics import recompute_iterations, recompute_iterations_m
from sil.plants import family
from sil.plants.tracking import parse_ak
from sil.transport import can_batch, lcm_bus
from sil.transport import faults as faults_mod

# key: (type, default); the experiment file's keys (unknown keys are an error)
TRACKER_KEYS = {
    "law": (str, "conventional"), "alpha": (float, 1.0), "eta": (float, 1.0), "rho": (float, 0.2),
    "lambda": (float, 1.0), "mu": (float, 2.0), "beta": (float, 0.4), "phi1": (float, 0.4),
    "eps": (float, 0.01), "K": (int, 500), "iterations": (int, 100),
    "diverge_limit": (float, 1e6),
}
PLANT_KEYS = {"a_k": (str, "paper"), "plant": (str, "paper")}
# the plant's realism options (issue 21; sil/plants/tracking.py Realism): all off by default
REALISM_KEYS = {"seed": (int, 0), "noise_sigma": (float, 0.0), "disturbance_sigma": (float, 0.0),
                "y0_sigma": (float, 0.0), "ak_sigma": (float, 0.0)}
RUN_KEYS = {"plant_impl": (str, "python"), "resend_ms": (int, 200), "timeout_ms": (int, 5000),
            # real-time mode (period_us 0 = lockstep) and learned-state files ("" = none)
            "period_us": (int, 0), "rt_priority": (int, 0), "cpu": (int, -1),
            "save_state": (str, ""), "load_state": (str, "")}
RUN_RANGES = {"period_us": (0, 10000000), "rt_priority": (0, 99), "cpu": (-1, 1023)}
# message-loss faults on the plant's answers (sil/transport/faults.py LOSS_KEYS; the lockstep
# recovers every one: the results stay those without), not part of the experiment id
FAULT_KEYS = {"faults": (dict, {})}
INFO_KEYS = {"name": str, "description": str}
ALL_KEYS = {**TRACKER_KEYS, **PLANT_KEYS, **REALISM_KEYS, **RUN_KEYS, **FAULT_KEYS}
# the MFAC family's options (SPEC 6; sil/plants/family.py): in the settings only when given, so
# that a cfdl run's config.json, metrics.json and experiment id stay those of before the family
FAMILY_KEYS = {"form": str, "L": int, "Ly": int, "Lu": int, "m": int, "rho_vec": list,
               "phi_init": list, "Phi1": list, "phi_max": float, "q": float}
PLANTS = ("paper", "script", "mimo2", "mimo2-book")

STATUS = {0: "done", 1: "unreached", 2: "bad_config", 3: "diverged", 4: "plant_lost",
          5: "transport_error", 6: "config_mismatch"}


class ExperimentError(ValueError):
    """A malformed experiment file or option (exit code 2)."""


def _check_value(key: str, value):
    typ = ALL_KEYS[key][0]
    if typ is dict:
        try:
            return faults_mod.check_loss(value, key)
        except ValueError as exc:
            raise ExperimentError(str(exc)) from None
    if typ is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ExperimentError(f"{key} must be an integer, not {value!r}")
    elif typ is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ExperimentError(f"{key} must be a finite number, not {value!r}")
        value = float(value)
    elif not isinstance(value, str):
        raise ExperimentError(f"{key} must be a string, not {value!r}")
    if key == "law" and value not in ("conventional", "exponential"):
        raise ExperimentError(f"law must be conventional or exponential, not {value!r}")
    if key == "plant" and value not in PLANTS:
        raise ExperimentError(f"plant must be paper, script, mimo2 or mimo2-book, not {value!r}")
    if key == "plant_impl" and value not in ("c", "python"):
        raise ExperimentError(f"plant_impl must be c or python, not {value!r}")
    if key == "a_k":
        try:
            parse_ak(value)
        except ValueError as exc:
            raise ExperimentError(str(exc)) from None
    if key in ("resend_ms", "timeout_ms") and not 1 <= value <= 3600000:
        raise ExperimentError(f"{key} must be in 1..3600000")
    if key in REALISM_KEYS and not (0 <= value < 2 ** 64 if key == "seed" else value >= 0.0):
        raise ExperimentError(f"{key} must be {'in 0..2^64-1' if key == 'seed' else '>= 0'}")
    if key in RUN_RANGES and not RUN_RANGES[key][0] <= value <= RUN_RANGES[key][1]:
        raise ExperimentError(f"{key} must be in {RUN_RANGES[key][0]}..{RUN_RANGES[key][1]}")
    return value


def _check_family_value(key: str, value):
    typ = FAMILY_KEYS[key]
    if typ is int and (isinstance(value, bool) or not isinstance(value, int)):
        raise ExperimentError(f"{key} must be an integer, not {value!r}")
    if typ is float and (isinstance(value, bool) or not isinstance(value, (int, float))
                         or not math.isfinite(value)):
        raise ExperimentError(f"{key} must be a finite number, not {value!r}")
    if typ is str and not isinstance(value, str):
        raise ExperimentError(f"{key} must be a string, not {value!r}")
    if typ is list:
        try:
            return family.parse_list(value)
        except (TypeError, ValueError) as exc:
            raise ExperimentError(f"invalid parameter {key}: {exc}") from None
    return float(value) if typ is float else value


def load_experiment(path) -> dict:
    """The experiment file's settings (validated keys and types; ranges are the node's job)."""
    try:  # capped, regular files only, strict JSON (sil/safeio.py)
        data = safeio.load_json(path)
    except safeio.InputError as exc:
        raise ExperimentError(f"experiment {exc}") from None
    return check_experiment(data, path)


def check_experiment(data, path="experiment") -> dict:
    """The settings of a loaded experiment document (validated keys and types); ExperimentError
    naming path otherwise."""
    if not isinstance(data, dict):
        raise ExperimentError(f"{path}: an experiment is a JSON object")
    out = {}
    for key, value in data.items():
        if key in INFO_KEYS:
            if not isinstance(value, INFO_KEYS[key]):
                raise ExperimentError(f"{path}: {key} must be a string")
            out[key] = value
            continue
        if key in FAMILY_KEYS:
            out[key] = _check_family_value(key, value)
            continue
        if key not in ALL_KEYS:
            raise ExperimentError(f"{path}: unknown key {key!r} (known: "
                                  f"{', '.join(sorted(list(ALL_KEYS) + list(FAMILY_KEYS)))}, "
                                  "name, description)")
        out[key] = _check_value(key, value)
    return out


def effective(file_settings: dict, overrides: dict) -> dict:
    """Defaults <- file <- command-line options."""
    exp = {k: d for k, (_, d) in ALL_KEYS.items()}
    exp.update(file_settings)
    exp.update({k: v for k, v in overrides.items() if v is not None})
    for k in ALL_KEYS:
        exp[k] = _check_value(k, exp[k])
    if exp["faults"] and exp["plant_impl"] == "c":
        raise ExperimentError("faults: the C plant has no answer faults (plant_impl python)")
    if not exp["faults"]:
        del exp["faults"]  # (none: the configuration of before issue 21)
    for k in FAMILY_KEYS:
        if exp.get(k) is not None:
            exp[k] = _check_family_value(k, exp[k])
        else:
            exp.pop(k, None)
    if not family.active(fam_of(exp)):  # --form cfdl alone: section 1, settings unchanged
        if exp["plant"] in ("mimo2", "mimo2-book"):
            raise ExperimentError("invalid parameter plant: mimo2 is a 2 x 2 plant (--form mimo --m 2)")
        try:
            family.check(fam_of(exp))  # an option of another form (--L with cfdl, ...)
        except ValueError as exc:
            raise ExperimentError(str(exc)) from None
        exp.pop("form", None)
        return exp
    try:
        fam = family.check(fam_of(exp))
    except ValueError as exc:
        raise ExperimentError(str(exc)) from None
    m = family.channels(fam)
    plant_given = "plant" in file_settings or overrides.get("plant") is not None
    if m == 2 and not plant_given:
        exp["plant"] = "mimo2"  # the default plant for m = 2 (SPEC 6.7), as navctl-track
    mimo2 = exp["plant"] in ("mimo2", "mimo2-book")
    if m >= 3:
        raise ExperimentError(f"invalid parameter plant: no benchmark plant for m = {m} "
                              "(tracker: m = 1, mimo2: m = 2; SPEC 6.7)")
    if m == 2 and not mimo2:
        raise ExperimentError("invalid parameter plant: the tracker plant is SISO (m = 1)")
    if mimo2 and m != 2:
        raise ExperimentError("invalid parameter plant: mimo2 needs --form mimo --m 2")
    if mimo2 and (exp["a_k"] != "paper" or realism_active(exp)):
        raise ExperimentError("--a-k and the realism options apply to the tracker plant only")
    return exp


def fam_of(exp: dict) -> dict:
    """The family dict (sil/plants/family.py) of an experiment's settings."""
    return {k: exp.get(k) for k in family.KEYS}


def channels(exp: dict) -> int:
    """m of an experiment: 2 for the mimo form with m = 2, else 1 (the scalar messages)."""
    return family.channels(fam_of(exp))


def experiment_id(exp: dict) -> str:
    """16 hex digits identifying the numerical experiment (tracker, plant, K, iterations)."""
    keys = sorted(list(TRACKER_KEYS) + list(PLANT_KEYS))
    if realism_active(exp):  # without realism: the ids of before issue 21
        keys = sorted(keys + list(REALISM_KEYS))
    keys = sorted(keys + [k for k in FAMILY_KEYS if k in exp])  # cfdl: none
    canon = json.dumps({k: exp[k] for k in keys}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canon.encode()).hexdigest()[:16]


def realism_active(exp: dict) -> bool:
    """Any realism option on (a sigma > 0)."""
    return any(exp.get(k, 0.0) > 0.0 for k in REALISM_KEYS if k != "seed")


def realism_of(exp: dict) -> dict:
    """The plant's realism options that are on, with the seed ({} when off)."""
    if not realism_active(exp):
        return {}
    return {"seed": exp["seed"], **{k: exp[k] for k in REALISM_KEYS if k != "seed" and exp[k] > 0.0}}


def realism_argv(exp: dict) -> List[str]:
    """The plant processes' realism options (LCM and CAN, Python and C) of exp."""
    out = []
    for k, v in realism_of(exp).items():
        out += [f"--{k.replace('_', '-')}", str(v) if k == "seed" else _num(v)]
    return out


def _num(x) -> str:
    return repr(float(x))  # shortest round-trip text: the C side parses the same double


def node_argv(bin_dir: pathlib.Path, exp: dict, run_dir: pathlib.Path, exp_id: str,
              url: str, bus: Optional[List[str]] = None) -> List[str]:
    """navctl-node's command line; bus: its bus options (runner.lcm_bus_args / can_bus_args;
    default LCM on url)."""
    if bus is None:
        bus = runner.lcm_bus_args(url, run_dir)
    argv = [str(bin_dir / "navctl-node"), "--law", exp["law"]]
    for key in ("alpha", "eta", "rho", "lambda", "mu", "beta", "phi1", "eps"):
        argv += [f"--{key}", _num(exp[key])]
    argv += ["--K", str(exp["K"]), "--iterations", str(exp["iterations"]),
             "--diverge-limit", _num(exp["diverge_limit"]),
             "--resend-ms", str(exp["resend_ms"]), "--timeout-ms", str(exp["timeout_ms"]),
             "--experiment-id", exp_id, *bus, "--quiet"]
    argv += family.argv(fam_of(exp))  # cfdl: none
    if exp.get("period_us"):
        argv += ["--period-us", str(exp["period_us"]), "--rt-report", str(run_dir / "realtime.json")]
        if exp.get("rt_priority"):
            argv += ["--rt-priority", str(exp["rt_priority"])]
        if exp.get("cpu", -1) >= 0:
            argv += ["--cpu", str(exp["cpu"])]
    for key in ("save_state", "load_state"):
        if exp.get(key):
            argv += [f"--{key.replace('_', '-')}", str(pathlib.Path(exp[key]).resolve())]
    return argv


def plant_argv(bin_dir: pathlib.Path, exp: dict, run_dir: pathlib.Path, exp_id: str,
               url: str) -> List[str]:
    common = ["--a-k", exp["a_k"], "--plant", exp["plant"], "--K", str(exp["K"]),
              "--iterations", str(exp["iterations"]), "--experiment-id", exp_id,
              "--lcm-url", url, "--log", str(run_dir / "plant.lcmlog"),
              "--timeout-ms", str(2 * exp["timeout_ms"] + 1000),
              "--ready-file", str(run_dir / "plant.ready")]
    common += family.argv(fam_of(exp))  # cfdl: none (hashed by the plant as by the node)
    common += realism_argv(exp)
    if exp["plant_impl"] == "c":  # (faults: refused by effective())
        return [str(bin_dir / "navctl-tracking-plant")] + common
    return ([sys.executable, "-m", "sil.plants.tracking", "--bin", str(bin_dir)] + common
            + faults_mod.loss_argv(exp.get("faults") or {}, exp["seed"]))


# ------------------------------------------------------------------ log analysis
def analyse(run_dir: pathlib.Path, bin_dir: pathlib.Path, K: int, mch: int = 1) -> dict:
    """Metrics of a run from the node's own log: per iteration MSE and max |e| with SPEC's
    sequential formula, recomputed from the states the node received (first copy of each seq),
    checked against the MSE the node reported; the safe commands; the final counters. mch >= 2:
    the m-channel states (SPEC 6.10's MSE over all channels, and res["mse_ch"] per channel)."""
    m = lcm_bus.types(bin_dir)
    log = run_dir / "node.lcmlog"
    res = {"mse": [], "max_abs_e": [], "node_mse_agrees": None, "safe_commands": [],
           "counters": None, "config_hash": None, "messages": {"received": 0, "sent": 0}}
    if not log.is_file():
        return res
    size = {lcm_bus.CH_TRACK_STATE: len(m.tracker_state_t().encode()),
            lcm_bus.CH_RUN_NODE: len(m.run_control_t().encode()),
            lcm_bus.CH_RUN_PLANT: len(m.run_control_t().encode()),
            lcm_bus.CH_TRACK_CMD: len(m.tracker_command_t().encode()),
            lcm_bus.CH_NODE_STATUS: len(m.node_status_t().encode()),
            lcm_bus.CH_TRACK_STATE_M: len(m.tracker_state_m_t().encode()),
            lcm_bus.CH_TRACK_CMD_M: len(m.tracker_command_m_t().encode())}
    seen = set()
    states: Dict[int, Dict[int, tuple]] = {}
    ended = []  # (n, mse, max_abs_e) reported by the node
    for ch, data, _ in lcm_bus.read_log(log):
        if ch in (lcm_bus.CH_TRACK_STATE, lcm_bus.CH_RUN_PLANT, lcm_bus.CH_TRACK_STATE_M):
            res["messages"]["received"] += 1
        else:
            res["messages"]["sent"] += 1
        if len(data) != size.get(ch, -1):
            continue  # wrong size: malformed, as the node judges it
        try:
            if ch == lcm_bus.CH_TRACK_STATE:
                s = m.tracker_state_t.decode(data)
                if (ch, s.seq) in seen:
                    continue
                seen.add((ch, s.seq))
                states.setdefault(s.iteration, {}).setdefault(s.k, (s.y, s.yd))
            elif ch == lcm_bus.CH_TRACK_STATE_M:
                s = m.tracker_state_m_t.decode(data)
                if (ch, s.seq) in seen or s.m != mch:
                    continue
                seen.add((ch, s.seq))
                states.setdefault(s.iteration, {}).setdefault(s.k, (tuple(s.y[:mch]), tuple(s.yd[:mch])))
            elif ch == lcm_bus.CH_TRACK_CMD_M:
                c = m.tracker_command_m_t.decode(data)
                if c.status != 0 and (ch, c.seq) not in seen:
                    seen.add((ch, c.seq))
                    res["safe_commands"].append({"iteration": c.iteration, "k": c.k,
                                                 "u": list(c.u[:c.m]), "status": c.status})
            elif ch == lcm_bus.CH_RUN_NODE:
                r = m.run_control_t.decode(data)
                if (ch, r.seq) in seen:
                    continue
                seen.add((ch, r.seq))
                if r.kind == m.run_control_t.END_ITERATION:
                    ended.append((r.iteration, r.mse, r.max_abs_e))
                elif r.kind == m.run_control_t.START:
                    res["config_hash"] = f"{r.config_hash & 0xFFFFFFFFFFFFFFFF:016x}"
            elif ch == lcm_bus.CH_TRACK_CMD:
                c = m.tracker_command_t.decode(data)
                if c.status != 0 and (ch, c.seq) not in seen:
                    seen.add((ch, c.seq))
                    res["safe_commands"].append({"iteration": c.iteration, "k": c.k, "u": c.u,
                                                 "status": c.status})
            elif ch == lcm_bus.CH_NODE_STATUS:
                st = m.node_status_t.decode(data)
                res["counters"] = {k: getattr(st, k) for k in (
                    "rx", "tx", "resends", "duplicates", "stale", "unexpected", "malformed",
                    "timeouts")}
        except Exception:  # noqa: BLE001 - a malformed message in the log (counted by the node)
            continue
    if mch >= 2:
        recompute_iterations_m(res, states, ended, K, mch)
    else:
        recompute_iterations(res, states, ended, K)
    return res


def traces(run_dir: pathlib.Path, bin_dir: pathlib.Path, iterations) -> dict:
    """{n: (y[1..K+1], yd[2..K+2])} of the iterations n (numpy arrays) from the node's log, in
    one read (per n and k the first state in the log)."""
    m = lcm_bus.types(bin_dir)
    decode = m.tracker_state_t.decode
    got = {n: {} for n in iterations}
    for _, data, _ in lcm_bus.read_log(run_dir / "node.lcmlog", {lcm_bus.CH_TRACK_STATE}):
        try:
            s = decode(data)
        except Exception:  # noqa: BLE001 - malformed (counted by the node)
            continue
        it = got.get(s.iteration)
        if it is not None:
            it.setdefault(s.k, (s.y, s.yd))
    out = {}
    for n, it in got.items():
        ks = sorted(it)
        out[n] = (np.array([it[k][0] for k in ks]), np.array([it[k][1] for k in ks]))
    return out


def _json_num(x):
    return x if isinstance(x, float) and math.isfinite(x) else (None if isinstance(x, float) else x)


# ------------------------------------------------------------------ one run
def run_experiment(exp: dict, run_dir: pathlib.Path, bin_dir: Optional[pathlib.Path] = None,
                   url: str = lcm_bus.DEFAULT_URL, quiet: bool = True,
                   node_prefix: Optional[List[str]] = None) -> dict:
    """Runs one tracking experiment (an `effective()` dict) through the SIL into run_dir;
    returns the metrics written to run_dir/metrics.json (exit_code = the node's). node_prefix
    (default: $NAVCTL_NODE_PREFIX split like a shell) runs the node under a wrapper, e.g.
    valgrind or `env LD_PRELOAD=...`."""
    bin_dir = pathlib.Path(bin_dir or lcm_bus.default_bin_dir()).resolve()
    run_dir = pathlib.Path(run_dir).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    if node_prefix is None:
        node_prefix = shlex.split(os.environ.get("NAVCTL_NODE_PREFIX", ""))
    runner.clear(run_dir, ("node.lcmlog", "plant.lcmlog", "exit.json", "node.pid", "plant.pid",
                           "plant.ready", "realtime.json"))
    exp_id = experiment_id(exp)
    (run_dir / "config.json").write_text(json.dumps({**exp, "experiment_id": exp_id}, indent=1) + "\n")
    procs = runner.procs(run_dir, plant_argv(bin_dir, exp, run_dir, exp_id, url),
                         list(node_prefix) + node_argv(bin_dir, exp, run_dir, exp_id, url))
    t0 = time.monotonic()
    node_rc, plant_rc, error = runner.launch(run_dir, procs)
    wall = time.monotonic() - t0
    return finish_experiment(exp, run_dir, bin_dir, exp_id, node_rc, plant_rc, error, wall)


def finish_experiment(exp: dict, run_dir: pathlib.Path, bin_dir: pathlib.Path, exp_id: str,
                      node_rc, plant_rc, error, wall: float, res: Optional[dict] = None) -> dict:
    """The metrics of a finished run (res: analyse()'s dict, default: analyse the node's LCM
    log), written to metrics.json and summary.txt; returned with the summary line."""
    if res is None:
        res = analyse(run_dir, bin_dir, exp["K"], channels(exp))
    status = "interrupted" if runner.interrupted(error) else STATUS.get(node_rc, "error")
    steps = len(res["mse"]) * exp["K"]
    metrics = {
        "status": status, "exit_code": node_rc, "plant_exit_code": plant_rc,
        "law": exp["law"], "alpha": exp["alpha"], "K": exp["K"],
        "iterations": exp["iterations"], "iterations_done": len(res["mse"]),
        "mse": [_json_num(x) for x in res["mse"]],
        "max_abs_e": [_json_num(x) for x in res["max_abs_e"]],
        "node_mse_agrees": res["node_mse_agrees"], "safe_commands": res["safe_commands"],
        "counters": res["counters"], "messages": res["messages"],
        "config_hash": res["config_hash"], "experiment_id": exp_id,
        "plant_impl": exp["plant_impl"], "wall_time_s": wall,
        "steps_per_s": steps / wall if wall > 0 else None, "config": exp,
    }
    if family.active(fam_of(exp)):  # the family's keys (a cfdl run's metrics are unchanged)
        metrics["form"] = family.effective(fam_of(exp))["form"]
        metrics["m"] = channels(exp)
        for i in range(channels(exp) if channels(exp) >= 2 else 0):
            metrics[f"mse_{i + 1}"] = [_json_num(row[i]) for row in res.get("mse_ch", [])]
    if (run_dir / "realtime.json").is_file():
        try:
            metrics["realtime"] = json.loads((run_dir / "realtime.json").read_text())
        except ValueError:
            metrics["realtime"] = None
    if error:
        metrics["error"] = error
    (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=1) + "\n")
    final = res["mse"][-1] if res["mse"] else float("nan")
    summary = (f"status {status} law {exp['law']} alpha {exp['alpha']!r} iterations_done "
               f"{len(res['mse'])}/{exp['iterations']} final_mse {final!r} plant {exp['plant_impl']} "
               f"exit {node_rc} run {run_dir}")
    (run_dir / "summary.txt").write_text(summary + "\n")
    metrics["summary"] = summary
    return metrics


# ------------------------------------------------------------------ over CAN
def track_job(exp: dict, run_dir, bin_dir, ifname: str = runner.IFNAME,
              faults: Optional[dict] = None, inject: Optional[list] = None, name: str = "") -> dict:
    """The can_batch job of one tracking experiment over CAN FD (writes config.json)."""
    bin_dir = pathlib.Path(bin_dir).resolve()
    run_dir = pathlib.Path(run_dir).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    exp_id = experiment_id(exp)
    (run_dir / "config.json").write_text(json.dumps({**exp, "experiment_id": exp_id,
                                                     "transport": "can", "ifname": ifname},
                                                    indent=1) + "\n")
    node = node_argv(pathlib.Path(bin_dir), exp, run_dir, exp_id, "",
                     runner.can_bus_args(ifname, run_dir))
    job = {"name": name or run_dir.name, "kind": "track", "run_dir": str(run_dir),
           "node_argv": node, "faults": faults or {}, "inject": inject or [],
           "plant": {"a_k": exp["a_k"], "plant": exp["plant"], "K": exp["K"],
                     "iterations": exp["iterations"], "experiment_id": exp_id,
                     "realism": realism_of(exp)},
           "node_timeout_s": can_batch.node_timeout_s(exp["K"] * exp["iterations"])}
    if family.active(fam_of(exp)):  # the family's options, hashed by the plant (cfdl: none)
        job["plant"]["family"] = family.text_of(family.check(fam_of(exp)))
    if exp.get("faults"):  # the loss faults on the Python plant's answers (can_batch)
        job["plant"]["answer_faults"] = dict(exp["faults"], seed=exp["seed"])
    if exp.get("plant_impl") == "c":
        job["plant_argv"] = [str(pathlib.Path(bin_dir) / "navctl-tracking-plant-can"),
                             "--ifname", ifname, "--a-k", exp["a_k"], "--plant", exp["plant"],
                             "--K", str(exp["K"]), "--iterations", str(exp["iterations"]),
                             "--experiment-id", exp_id, "--log", str(run_dir / "plant.candump"),
                             "--timeout-ms", str(2 * exp["timeout_ms"] + 1000), *realism_argv(exp)]
        job["plant_argv"] += family.argv(fam_of(exp))
    return job


def analyse_track_can(run_dir: pathlib.Path, K: int, mch: int = 1) -> dict:
    """analyse() for a CAN run: from node.candump (first copy of each seq); mch >= 2: the
    m-channel frames."""
    res = {"mse": [], "max_abs_e": [], "node_mse_agrees": None, "safe_commands": [],
           "counters": None, "config_hash": None, "messages": {"received": 0, "sent": 0}}
    log = pathlib.Path(run_dir) / "node.candump"
    if not log.is_file():
        return res
    seen = set()
    states: Dict[int, Dict[int, tuple]] = {}
    ended = []
    for ch, msg, _ in candump.messages(log):
        if ch in (candump.CH_TRACK_STATE, candump.CH_RUN_PLANT, candump.CH_TRACK_STATE_M):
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
        elif ch == candump.CH_TRACK_STATE_M and msg.m == mch:
            states.setdefault(msg.iteration, {}).setdefault(msg.k, (msg.y, msg.yd))
        elif ch == candump.CH_TRACK_CMD_M and msg.status != 0:
            res["safe_commands"].append({"iteration": msg.iteration, "k": msg.k, "u": list(msg.u),
                                         "status": msg.status})
        elif ch == candump.CH_RUN_NODE:
            if msg.kind == 4:
                ended.append((msg.iteration, msg.mse, msg.max_abs_e))
            elif msg.kind == 1:
                res["config_hash"] = f"{msg.config_hash:016x}"
        elif ch == candump.CH_TRACK_CMD and msg.status != 0:
            res["safe_commands"].append({"iteration": msg.iteration, "k": msg.k, "u": msg.u,
                                         "status": msg.status})
    if mch >= 2:
        recompute_iterations_m(res, states, ended, K, mch)
    else:
        recompute_iterations(res, states, ended, K)
    return res


def finish_track(exp: dict, run_dir, bin_dir, result: Optional[dict], error: Optional[str]) -> dict:
    """metrics.json of a CAN tracking run from its exit.json (result) and node.candump."""
    run_dir = pathlib.Path(run_dir).resolve()
    node_rc, plant_rc, wall, error = runner.outcome(result, error)
    res = analyse_track_can(run_dir, exp["K"], channels(exp))
    m = finish_experiment(exp, run_dir, pathlib.Path(bin_dir), experiment_id(exp),
                          node_rc, plant_rc, error, wall, res)
    m["transport"] = "can"
    if result:
        m["plant_counts"] = result.get("plant_counts")
    m["can"] = runner.can_line(run_dir)
    runner.note_capture(run_dir, m)
    runner.write_metrics(run_dir, m)
    return m


def can_run(exp: dict, run_dir, bin_dir, ifname: str = runner.IFNAME, **job_kw) -> tuple:
    """(job, finish) of one tracking run for runner.run_can."""
    job = track_job(exp, run_dir, bin_dir, ifname, **job_kw)
    return job, lambda result, error: finish_track(exp, run_dir, bin_dir, result, error)


def run_track_can(runs: list, bin_dir, ifname: str = runner.IFNAME, **kw) -> list:
    """Tracking runs [(exp, run_dir)] over CAN in one go (runner.run_can); their metrics."""
    return runner.run_can([can_run(exp, rd, bin_dir, ifname) for exp, rd in runs], bin_dir,
                          ifname=ifname, **kw)[0]


# ------------------------------------------------------------------ command line
def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m sil track", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("experiment", nargs="?", help="experiment JSON file (sil/README.md)")
    ap.add_argument("--law", choices=["conventional", "exponential"])
    for key in ("alpha", "eta", "rho", "lambda", "mu", "beta", "phi1", "eps"):
        ap.add_argument(f"--{key}", type=float, dest=key)
    ap.add_argument("--K", type=int)
    ap.add_argument("--iterations", type=int)
    ap.add_argument("--a-k", dest="a_k", help="paper|hou|zero|const:V")
    ap.add_argument("--plant", choices=list(PLANTS),
                    help="paper|script: the SPEC 2.3 plant (SISO forms); mimo2|mimo2-book: SPEC 6.9's "
                    "2 x 2 plant (--form mimo --m 2; its default)")
    family.add_options(ap)
    ap.add_argument("--diverge-limit", dest="diverge_limit", type=float)
    ap.add_argument("--plant-impl", dest="plant_impl", choices=["c", "python"])
    runner.realism_fault_options(ap, "plant", (
        ("noise_sigma", "measurement noise sigma"), ("disturbance_sigma", "input disturbance sigma"),
        ("y0_sigma", "initial-state jitter sigma"),
        ("ak_sigma", "a(k) offset sigma, drawn per iteration")))
    ap.add_argument("--resend-ms", dest="resend_ms", type=int)
    ap.add_argument("--timeout-ms", dest="timeout_ms", type=int)
    ap.add_argument("--period-us", dest="period_us", type=int,
                    help="real-time mode: the node acts every N us on absolute deadlines")
    ap.add_argument("--rt-priority", dest="rt_priority", type=int, help="SCHED_FIFO priority (1..99)")
    ap.add_argument("--cpu", dest="cpu", type=int, help="pin the node to this CPU")
    ap.add_argument("--save-state", dest="save_state", help="save the learned state at the end")
    ap.add_argument("--load-state", dest="load_state", help="start from a saved learned state")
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
                    "rv32imafc (make pil; qemu -icount, the UART as SLCAN; sil/track_pil.py)")
    ap.add_argument("--out", help="run folder (created if missing; default: a new temporary folder)")
    ap.add_argument("--csv", help="also write iteration,mse,max_abs_e (as navctl-track --csv)")
    ap.add_argument("--quiet", action="store_true", help="print only the summary line")
    ap.add_argument("--bin", help="folder of the host programs (default $NAVCTL_BIN or build/host/bin)")
    return ap


def main(argv: list) -> int:
    ap = _parser()
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:
        return 0 if exc.code == 0 else 2
    try:
        settings = load_experiment(args.experiment) if args.experiment else {}
        overrides = {k: getattr(args, k) for k in list(ALL_KEYS) + list(FAMILY_KEYS)
                     if getattr(args, k, None) is not None}
        if args.fault:
            try:
                pairs = faults_mod.parse_fault_pairs(args.fault)
            except ValueError as exc:
                raise ExperimentError(str(exc)) from None
            overrides["faults"] = {**settings.get("faults", {}), **pairs}
        exp = effective(settings, overrides)
    except ExperimentError as exc:
        sys.stderr.write(f"sil track: {exc}\n")
        return 2
    bin_dir = pathlib.Path(args.bin).resolve() if args.bin else lcm_bus.default_bin_dir()
    needed = ["navctl-node"] + (["navctl-tracking-plant"] if exp["plant_impl"] == "c" else [])
    missing = [n for n in needed if not (bin_dir / n).is_file()]
    if missing or not (lcm_bus.gen_python_dir(bin_dir) / "navctl").is_dir():
        sys.stderr.write(f"sil track: {', '.join(missing) or 'generated LCM types'} not built in "
                         f"{bin_dir} (run make)\n")
        return 2
    # INT, TERM, HUP: forwarded (LCM launcher, or the CAN VM's group), run folder, exit 5
    runner.handle_stop_signals()
    try:  # every output path, before the run (exit 2)
        if args.csv is not None:
            safeio.check_output(args.csv, "--csv")
        if exp["save_state"] or args.save_state is not None:
            safeio.check_output(exp["save_state"], "--save-state")
        run_dir = (safeio.check_out_dir(args.out) if args.out is not None
                   else pathlib.Path(tempfile.mkdtemp(prefix="navctl-track-")))
    except safeio.InputError as exc:
        sys.stderr.write(f"sil track: {exc}\n")
        return 2
    if family.active(fam_of(exp)) and args.target != "host":
        sys.stderr.write("sil track: --target: the MCU images run section 1's tracker (cfdl) only\n")
        return 2
    if args.target != "host":
        try:
            m = track_pil.run_experiment(exp, run_dir, args.target, bin_dir)
        except (FileNotFoundError, ValueError) as exc:
            sys.stderr.write(f"sil track: {exc}\n")
            return 2
    elif args.transport == "can":
        try:
            m = run_track_can([(exp, run_dir)], bin_dir, ifname=args.ifname,
                              use_vm=True if args.vm else None, can_profile=args.can_profile)[0]
        except runner.VmError as exc:
            sys.stderr.write(f"sil track: {exc}\n")
            return 5
    else:
        if runner.enter_namespace("sil track") is not None:
            return 5
        runner.handle_stop_signals()  # INT, TERM, HUP: forwarded, run folder written, exit 5
        m = run_experiment(exp, run_dir, bin_dir)
    if m.get("error"):
        sys.stderr.write(f"sil track: {m['error']}\n")
    node_err = (run_dir / "node.err")
    if m["exit_code"] != 0 and node_err.is_file() and node_err.read_text().strip():
        sys.stderr.write(node_err.read_text())
    mch = channels(exp)
    per = [m.get(f"mse_{i + 1}", []) for i in range(mch)] if mch >= 2 else []
    if not args.quiet:
        form = f" form {m['form']}" if "form" in m else ""
        print(f"# law {exp['law']} alpha {exp['alpha']!r} K {exp['K']}{form} plant {exp['plant_impl']} (SIL over {args.transport.upper()})")
        print(f"{'iteration':>9s}  {'mse':24s}  {'max_abs_e':24s}"
              + "".join(f"  {'mse_' + str(i + 1):24s}" for i in range(len(per))))
        for n, (a, b) in enumerate(zip(m["mse"], m["max_abs_e"]), 1):
            print(f"{n:9d}  {a!r:24s}  {b!r:24s}" + "".join(f"  {c[n - 1]!r:24s}" for c in per))
    if args.csv:
        try:
            with open(args.csv, "w") as f:
                f.write("iteration,mse,max_abs_e" + "".join(f",mse_{i + 1}" for i in range(len(per)))
                        + "\n")
                for n, (a, b) in enumerate(zip(m["mse"], m["max_abs_e"]), 1):
                    f.write(f"{n},{a:.17g},{b:.17g}" + "".join(f",{c[n - 1]:.17g}" for c in per)
                            + "\n")
        except OSError as exc:  # (checked before the run; a full disk, ...): exit 2
            sys.stderr.write(f"sil track: --csv {args.csv}: cannot write: {exc.strerror or exc}\n")
            print(m["summary"])
            return 2
    if m["node_mse_agrees"] is False:
        sys.stderr.write("sil track: warning: the MSE recomputed from the log differs from the node's\n")
    print(m["summary"])
    return int(m["exit_code"]) if m["exit_code"] is not None else 5


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
