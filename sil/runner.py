"""The one SIL runner: an experiment kind (sil/track.py, sil/plan.py, sil/navigate.py,
tools/replay.py) runs over a transport through it.

- The node's bus options: `lcm_bus_args` (LCM in a private namespace) or `can_bus_args` (CAN FD
  on vcan); a kind builds its node command line once with either, nothing rewrites it.
- LCM: preparing a run folder, the plant + node process list, and launching them in a private
  network namespace through `python -m sil.transport.lcm_bus launch`, collecting their exit codes.
- CAN: `run_can` runs any number of jobs (a kind's job dict and its finish function) on vcan, on
  this host when its kernel has vcan, else in one boot of the CAN VM (sil/transport/can_batch.py);
  `outcome` and `can_line` read what a job left.
"""
from __future__ import annotations

import json
import pathlib
import re
import signal
import subprocess
import sys
import threading
from typing import Optional

from sil.transport import can_batch, netns, stops
from sil.transport.vm import VmError  # noqa: F401 - raised by run_can; the kinds' mains catch it

IFNAME = "vcan0"


def lcm_bus_args(url: str, run_dir: pathlib.Path) -> list:
    """The node's options for LCM on url, with its event log run_dir/node.lcmlog."""
    return ["--lcm-url", url, "--log", str(run_dir / "node.lcmlog")]


def can_bus_args(ifname: str, run_dir: pathlib.Path) -> list:
    """The node's options for CAN FD on ifname, with its frame log run_dir/node.candump."""
    return ["--transport", "can", "--ifname", ifname, "--log", str(run_dir / "node.candump")]


CAN_PROFILES = ("fd", "classic")


def apply_can_profile(job: dict, profile: str) -> dict:
    """Puts a can_batch job on the CAN profile `profile` (fd: the job as it is; classic: every
    message as classic-CAN parts, firmware/frames/can_seg.h): the node's and the C plant's
    --can-profile, the Python plant's bus (job["can_profile"]), and the run's config.json."""
    if profile not in CAN_PROFILES:
        raise ValueError(f"CAN profile {profile!r}: fd or classic")
    if profile == "fd":
        return job
    job["can_profile"] = profile
    job["node_argv"] = list(job["node_argv"]) + ["--can-profile", profile]
    if job.get("plant_argv"):
        job["plant_argv"] = list(job["plant_argv"]) + ["--can-profile", profile]
    cfg = pathlib.Path(job["run_dir"]) / "config.json"
    if cfg.is_file():
        try:
            d = json.loads(cfg.read_text())
            d["can_profile"] = profile
            cfg.write_text(json.dumps(d, indent=1, default=str) + "\n")
        except (OSError, ValueError):
            pass
    return job

# SIGINT, SIGTERM and SIGHUP (a closed terminal) all stop a run the same way: forwarded to the
# launchers (which forward them to the node, which sends the safe command, and the plant), no
# new launch once one has come, the run folder written, exit 5.
# The CAN launchers (the host batch, the VM: a whole process group each) register in the same
# set (sil/transport/stops.py).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
_STOP = stops.STOP
_LIVE = stops.LIVE  # the launcher processes running now
_LOCK = stops.LOCK


def _on_stop_signal(sig, _frame):
    _STOP["sig"] = _STOP["sig"] or sig
    with _LOCK:
        live = list(_LIVE)
    for p in live:
        if p.poll() is None:
            try:
                p.send_signal(sig)
            except OSError:
                pass


def handle_stop_signals() -> None:
    """A runner's main (in the main thread) calls this once: from then on SIGINT, SIGTERM and
    SIGHUP are forwarded to every running launcher, and no new run is launched."""
    if _STOP["installed"] or threading.current_thread() is not threading.main_thread():
        return
    for sig in STOP_SIGNALS:
        signal.signal(sig, _on_stop_signal)
    _STOP["installed"] = True


def stop_signal():
    """The name of the stop signal received (SIGTERM, ...), or None."""
    return signal.Signals(_STOP["sig"]).name if _STOP["sig"] else None


def interrupted(error) -> bool:
    """Whether a run's error text says a stop signal ended it (its status is then
    "interrupted" in metrics.json and summary.txt)."""
    return str(error or "").startswith("interrupted by ")


def clear(run_dir: pathlib.Path, names) -> None:
    """Removes the named files of an earlier run from run_dir (missing ones are fine)."""
    for name in names:
        (run_dir / name).unlink(missing_ok=True)


def procs(run_dir: pathlib.Path, plant: list, node: list) -> list:
    """The launch spec's processes: the plant first (waited for through its ready file
    plant.ready), then the node; output in plant.out/.err and node.out/.err of run_dir."""
    return [
        {"name": "plant", "argv": plant, "stdout": str(run_dir / "plant.out"),
         "stderr": str(run_dir / "plant.err"), "ready_file": str(run_dir / "plant.ready")},
        {"name": "node", "argv": node, "stdout": str(run_dir / "node.out"),
         "stderr": str(run_dir / "node.err")},
    ]


def write_spec(run_dir: pathlib.Path, proc_list: list) -> pathlib.Path:
    """run_dir/launch.json for proc_list (the node is the primary process)."""
    spec = {"dir": str(run_dir), "primary": "node", "grace_s": 3.0, "procs": proc_list}
    path = run_dir / "launch.json"
    path.write_text(json.dumps(spec, indent=1) + "\n")
    return path


def launch_cmd(spec_path: pathlib.Path) -> list:
    """The command that runs a launch spec inside a private namespace (netns.wrap; raises
    netns.NetnsUnavailable); run it with env=netns.child_env()."""
    return netns.wrap([sys.executable, "-m", "sil.transport.lcm_bus", "launch", str(spec_path)])


def launch(run_dir: pathlib.Path, proc_list: list) -> tuple:
    """Runs proc_list (plant first) in a private namespace through lcm_bus.launch; returns
    (node exit code, plant exit code, error text or None)."""
    spec_path = write_spec(run_dir, proc_list)
    node_rc, plant_rc, error = None, None, None
    if stop_signal():  # interrupted before this run: nothing is launched
        return 5, None, f"interrupted by {stop_signal()} before the run started"
    try:
        cmd = launch_cmd(spec_path)
        with _LOCK:
            p = subprocess.Popen(cmd, env=netns.child_env(), stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True)
            _LIVE.add(p)
        try:
            if stop_signal():  # it came while the launcher was being started
                p.send_signal(_STOP["sig"])
            try:
                out, err = p.communicate()
            except KeyboardInterrupt:  # (no handler installed: a library caller)
                p.terminate()
                out, err = p.communicate()
        finally:
            with _LOCK:
                _LIVE.discard(p)
        if (run_dir / "exit.json").is_file():
            rcs = json.loads((run_dir / "exit.json").read_text())
            node_rc, plant_rc = rcs.get("node"), rcs.get("plant")
            if rcs.get("interrupted"):
                error = f"interrupted by {rcs['interrupted']}" + (
                    " before the node started" if node_rc is None else "")
            if node_rc is None:
                node_rc = 5
        else:
            error = (err or out or "").strip() or f"the namespace launcher exited {p.returncode}"
            node_rc = 5
        if error is None and stop_signal():
            error = f"interrupted by {stop_signal()}"
    except netns.NetnsUnavailable as exc:
        error = str(exc)
        node_rc = 5
    return node_rc, plant_rc, error


def realism_fault_options(ap, plant: str, sigmas, suffix: str = "default 0: off") -> None:
    """The plant realism options (--seed and each (key, text) of sigmas) and --fault of a
    runner's command line (sil track, plan, navigate); dests are the experiment keys."""
    ap.add_argument("--seed", type=int, help=f"seed of the {plant}'s realism options (default 0)")
    for key, text in sigmas:
        ap.add_argument(f"--{key.replace('_', '-')}", dest=key, type=float,
                        help=f"{text} (plant realism, {suffix})")
    ap.add_argument("--fault", action="append", default=[], metavar="NAME=VALUE",
                    help=f"a message-loss fault on the {plant}'s answers (repeatable): drop_every, "
                    "drop_prob, drop_seed (default: --seed), corrupt_every, reorder_every, "
                    "duplicate_every (the experiment's \"faults\" object)")


def enter_namespace(prog: str):
    """netns.unshare_prefix() before a runner's first launch: None, or the exit code 5 with
    the reason on stderr when no private network namespace can be had."""
    try:
        netns.unshare_prefix()
    except netns.NetnsUnavailable as exc:
        sys.stderr.write(f"{prog}: {exc}\n")
        return 5
    return None


# ------------------------------------------------------------------ CAN (host vcan or the VM)
def build_dir_of(bin_dir: pathlib.Path) -> pathlib.Path:
    """BUILD of BUILD/host/bin (the CAN VM's kernel lives in BUILD/vm)."""
    return pathlib.Path(bin_dir).resolve().parent.parent


def outcome(result: Optional[dict], error: Optional[str]) -> tuple:
    """(node exit code, plant exit code, seconds, error) of a CAN job from its exit.json (result;
    None: the run did not finish inside the VM)."""
    if result is None and error is None:
        error = "the run did not finish inside the VM"
    if not result:
        return 5, None, 0.0, error
    return result.get("node"), result.get("plant"), result.get("seconds", 0.0), error


def can_line(run_dir: pathlib.Path) -> Optional[dict]:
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


def _frames(path: pathlib.Path) -> tuple:
    """(frames, candump's total drops) of a candump -L log."""
    frames = dropped = 0
    with open(path, errors="replace") as f:
        for line in f:
            if line.startswith("("):
                frames += 1
            elif line.startswith("DROPCOUNT"):
                m = re.search(r"total drops (\d+)", line)
                dropped = max(dropped, int(m.group(1))) if m else dropped + 1
    return frames, dropped


def capture_check(run_dir: pathlib.Path) -> Optional[dict]:
    """Whether the bus capture run_dir/bus.candump of a CAN run is complete, or None without
    one: complete when candump reported no drop and it holds at least every frame the node's own
    log holds (every frame on the bus is the node's or reaches the node's socket, but for frames
    the node's filter keeps out)."""
    bus, node = run_dir / "bus.candump", run_dir / "node.candump"
    if not bus.is_file():
        return None
    bus_frames, dropped = _frames(bus)
    node_frames = _frames(node)[0] if node.is_file() else 0
    return {"bus_frames": bus_frames, "node_frames": node_frames, "dropped": dropped,
            "complete": dropped == 0 and bus_frames >= node_frames}


def note_capture(run_dir: pathlib.Path, m: dict) -> None:
    """m["capture"] from capture_check; an incomplete capture is said in the summary line (and
    summary.txt), so that a reader of bus.candump knows it misses frames."""
    cap = capture_check(run_dir)
    if cap is None:
        return
    m["capture"] = cap
    if not cap["complete"] and "summary" in m:
        m["summary"] += (f" capture INCOMPLETE: bus.candump holds {cap['bus_frames']} frames, "
                         f"the node's log {cap['node_frames']}, candump dropped {cap['dropped']}")
        (run_dir / "summary.txt").write_text(m["summary"] + "\n")


def write_metrics(run_dir: pathlib.Path, m: dict) -> None:
    """run_dir/metrics.json: m without its summary line."""
    (run_dir / "metrics.json").write_text(json.dumps({k: v for k, v in m.items() if k != "summary"},
                                                     indent=1) + "\n")


def _note_vcan(path: pathlib.Path, where: str) -> None:
    """Adds can.vcan = where to the metrics.json a kind's finish wrote (its layout kept)."""
    try:
        d = json.loads(path.read_text())
    except (OSError, ValueError):
        return
    if isinstance(d, dict) and isinstance(d.get("can"), dict):
        d["can"]["vcan"] = where
        path.write_text(json.dumps(d, indent=1) + "\n")


def run_can(runs: list, bin_dir, work_dir=None, rwdirs=(), ifname: str = IFNAME,
            timeout: float = 7200.0, use_vm: Optional[bool] = None,
            can_profile: str = "fd") -> tuple:
    """Every run on vcan in one go: on this host when its kernel has vcan, else (or with use_vm
    True) in one VM boot. runs: [(job, finish)], job a kind's can_batch job dict, finish(result,
    error) its metrics from the job's exit.json (None: it did not finish). Returns ([metrics],
    batch info {"boot_s", "output", "vcan": "host" or "vm"}); each run's metrics["can"]["vcan"]
    says the same. Raises VmError when the VM is not ready."""
    bin_dir = pathlib.Path(bin_dir).resolve()
    if not runs:
        return [], {"boot_s": 0.0, "output": ""}
    jobs = [apply_can_profile(job, can_profile) for job, _ in runs]
    work = pathlib.Path(work_dir or pathlib.Path(jobs[0]["run_dir"])).resolve()
    if stop_signal():  # interrupted before: no boot, every run folder says so
        return [finish(None, f"interrupted by {stop_signal()} before the run started")
                for _, finish in runs], {"boot_s": 0.0, "output": ""}
    # the boot's guard covers its jobs' own (long runs scale theirs: can_batch.node_timeout_s)
    timeout = max(timeout, 600.0 + sum(float(j.get("node_timeout_s", 600)) for j in jobs))
    r = can_batch.run_jobs(jobs, build_dir_of(bin_dir), work, rwdirs, ifname, timeout, use_vm)
    error = None
    if stop_signal():  # forwarded to the VM's (or the host batch's) process group: all gone
        error = f"interrupted by {stop_signal()}"
    elif r["boot"].timed_out:
        error = f"the CAN VM timed out after {r['boot'].seconds:.0f} s"
    where = "host" if r["native"] else "vm"
    ms = []
    for (job, finish), res in zip(runs, r["results"]):
        err = error if res is None else None
        if res is None and error is None:
            err = f"the run did not finish {'on vcan' if r['native'] else 'inside the VM'}: " \
                + r["output"][-500:].strip()
        m = finish(res, err)
        if isinstance(m, dict) and isinstance(m.get("can"), dict):
            # where vcan was: this host's kernel (a private namespace) or the CAN VM
            m["can"]["vcan"] = where
            _note_vcan(pathlib.Path(job["run_dir"]) / "metrics.json", where)
        ms.append(m)
    return ms, {"boot_s": r["boot"].seconds, "output": r["output"], "vcan": where}
