"""What the SIL runners share (sil/track.py, sil/plan.py, sil/navigate.py, tools/replay.py):
preparing a run folder, the plant + node process list, and launching them in a private network
namespace through `python -m sil.transport.lcm_bus launch` and collecting their exit codes."""
from __future__ import annotations

import json
import pathlib
import subprocess
import sys

from sil.transport import netns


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
    try:
        cmd = launch_cmd(spec_path)
        p = subprocess.Popen(cmd, env=netns.child_env(), stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
        try:
            out, err = p.communicate()
        except KeyboardInterrupt:
            p.terminate()
            out, err = p.communicate()
        if (run_dir / "exit.json").is_file():
            rcs = json.loads((run_dir / "exit.json").read_text())
            node_rc, plant_rc = rcs.get("node"), rcs.get("plant")
        else:
            error = (err or out or "").strip() or f"the namespace launcher exited {p.returncode}"
            node_rc = 5
    except netns.NetnsUnavailable as exc:
        error = str(exc)
        node_rc = 5
    return node_rc, plant_rc, error


def enter_namespace(prog: str):
    """netns.unshare_prefix() before a runner's first launch: None, or the exit code 5 with
    the reason on stderr when no private network namespace can be had."""
    try:
        netns.unshare_prefix()
    except netns.NetnsUnavailable as exc:
        sys.stderr.write(f"{prog}: {exc}\n")
        return 5
    return None
