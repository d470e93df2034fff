"""Running the fault matrix: a row's processes (the driver inside the namespace or the VM),
the CAN plant fork server, the run specs per transport and the LCM / CAN loops over the rows
(tools/faults.py)."""
from __future__ import annotations

import json
import os
import pathlib
import shlex
import signal
import subprocess
import sys
import time
from typing import Dict, List, Optional

import can  # noqa: F401 - imported once by the plant server, inherited by every plant

from sil import ROOT, track
from sil.transport import can_bus as cb
from sil.transport import lcm_bus
from sil.transport import netns, stops
from sil.transport.vm import CanVm, VmError
from tools import faults_can_plant as fcp
from tools.fault_matrix.judge import judge, results
from tools.fault_matrix.table import SETTINGS, Row, experiment

# the command line whose `drive` and `plant-server` verbs run inside the namespace or the VM
FAULTS_PY = ROOT / "tools" / "faults.py"


# ====================================================================== the driver
def drive(spec_path: str) -> int:
    """Runs one row's processes (inside the namespace or the VM) and injects a timed fault;
    writes DIR/drive.json (exit codes, injection and node end times in wall-clock us)."""
    spec = json.loads(pathlib.Path(spec_path).read_text())
    d = pathlib.Path(spec["dir"])
    res = {"rcs": {}, "t_inject_us": None, "t_node_end_us": None, "errors": []}
    for cmd in spec.get("setup", []):
        r = subprocess.run(cmd, shell=True, capture_output=True, text=True)
        if r.returncode != 0:
            res["errors"].append(f"setup {cmd!r}: {r.stderr.strip()}")
    procs: Dict[str, subprocess.Popen] = {}
    files = []
    t_end = time.monotonic() + spec.get("run_timeout_s", 120)
    try:
        for pr in spec["procs"]:
            if pr.get("forkserver"):
                p = Forked(pr["forkserver"], pr["name"], d, pr["argv"])
            else:
                out, err = open(d / f"{pr['name']}.out", "w"), open(d / f"{pr['name']}.err", "w")
                files += [out, err]
                p = subprocess.Popen(pr["argv"], stdout=out, stderr=err, stdin=subprocess.DEVNULL)
            procs[pr["name"]] = p
            (d / f"{pr['name']}.pid").write_text(f"{p.pid}\n")
            ready = pr.get("ready_file")
            if ready:
                limit = time.monotonic() + spec.get("ready_timeout_s", 20)
                while not os.path.exists(ready) and p.poll() is None and time.monotonic() < limit:
                    time.sleep(0.005)
                if not os.path.exists(ready):
                    res["errors"].append(f"{pr['name']} never got ready")
        node = procs["node"]
        fault = spec.get("fault")
        if fault:
            trig = pathlib.Path(fault["trigger_file"])
            while node.poll() is None and time.monotonic() < t_end:
                if trig.is_file() and trig.stat().st_size >= fault["trigger_bytes"]:
                    break
                time.sleep(0.002)
            if node.poll() is None:
                target = procs.get("plant")
                res["t_inject_us"] = int(time.time() * 1e6)
                if fault["kind"] == "kill":
                    target.send_signal(signal.SIGKILL)
                elif fault["kind"] == "stop":
                    target.send_signal(signal.SIGSTOP)
                elif fault["kind"] == "ifdown":
                    subprocess.run(["ip", "link", "set", fault["ifname"], "down"], check=False)
            else:
                res["errors"].append("the node ended before the fault was injected")
        while node.poll() is None and time.monotonic() < t_end:
            time.sleep(0.001)
        res["t_node_end_us"] = int(time.time() * 1e6)
        if node.poll() is None:
            res["errors"].append("the node did not end in time (killed)")
            node.kill()
        res["rcs"]["node"] = node.wait()
        if fault and fault["kind"] == "stop" and "plant" in procs:
            procs["plant"].send_signal(signal.SIGCONT)
        grace = time.monotonic() + spec.get("grace_s", 3.0)
        for name, p in procs.items():
            if name == "node":
                continue
            try:
                res["rcs"][name] = p.wait(timeout=max(0.0, grace - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.terminate()
                try:
                    res["rcs"][name] = p.wait(timeout=2.0)
                except subprocess.TimeoutExpired:
                    p.kill()
                    res["rcs"][name] = p.wait()
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
        for f in files:
            f.close()
        for cmd in spec.get("teardown", []):
            subprocess.run(cmd, shell=True, capture_output=True)
    (d / "drive.json").write_text(json.dumps(res) + "\n")
    return 0


# ====================================================================== the plant fork server
# Under the CAN VM's software emulation a Python plant needs about half a minute to import
# python-can and cantools and to read the DBC; the fork server does that once and forks one
# plant process per row (tools/faults_can_plant.py's main in the child, the same code).
class Forked:
    """A plant process forked by the server in `sdir` (Popen's poll/wait/send_signal)."""

    def __init__(self, sdir, name, d, argv):
        self.sdir = pathlib.Path(sdir)
        self.id = f"{d.name}-{name}-{os.getpid()}"
        req = {"argv": argv, "stdout": str(d / f"{name}.out"), "stderr": str(d / f"{name}.err")}
        tmp = self.sdir / f"{self.id}.tmp"
        tmp.write_text(json.dumps(req))
        tmp.rename(self.sdir / f"{self.id}.req")
        pidf = self.sdir / f"{self.id}.pid"
        limit = time.monotonic() + 300
        while not (pidf.is_file() and pidf.read_text().strip()) and time.monotonic() < limit:
            time.sleep(0.005)
        self.pid = int(pidf.read_text())
        self.returncode = None

    def poll(self):
        rcf = self.sdir / f"{self.id}.rc"
        if self.returncode is None and rcf.is_file():
            text = rcf.read_text().strip()
            if text:
                self.returncode = int(text)
        return self.returncode

    def wait(self, timeout=None):
        limit = None if timeout is None else time.monotonic() + timeout
        while self.poll() is None:
            if limit is not None and time.monotonic() >= limit:
                raise subprocess.TimeoutExpired("forked plant", timeout)
            time.sleep(0.005)
        return self.returncode

    def send_signal(self, sig):
        if self.poll() is None:
            try:
                os.kill(self.pid, sig)
            except ProcessLookupError:
                pass

    def terminate(self):
        self.send_signal(signal.SIGTERM)

    def kill(self):
        self.send_signal(signal.SIGKILL)


def _write_atomic(path: pathlib.Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    tmp.rename(path)


def plant_server(sdir: str, idle_s: float = 900.0) -> int:
    """Serves fork requests (SDIR/ID.req) until SDIR/stop exists or idle_s without one."""
    sdir = pathlib.Path(sdir)
    sdir.mkdir(parents=True, exist_ok=True)
    codec = cb.Codec()
    (sdir / "ready").write_text(f"{os.getpid()}\n")
    children: Dict[int, str] = {}
    last = time.monotonic()
    while not (sdir / "stop").exists() and (children or time.monotonic() - last < idle_s):
        for req in sorted(sdir.glob("*.req")):
            spec = json.loads(req.read_text())
            rid = req.stem
            req.unlink()
            pid = os.fork()
            if pid == 0:  # the plant
                code = 5
                try:
                    fd_in = os.open(os.devnull, os.O_RDONLY)
                    fd_out = os.open(spec["stdout"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
                    fd_err = os.open(spec["stderr"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
                    os.dup2(fd_in, 0)
                    os.dup2(fd_out, 1)
                    os.dup2(fd_err, 2)
                    signal.signal(signal.SIGTERM, signal.SIG_DFL)
                    cb.Codec = lambda *a, **k: codec  # the DBC read once, in the server
                    code = fcp.main(spec["argv"][2:])
                except BaseException as exc:  # noqa: BLE001 - report, then leave the child
                    try:
                        os.write(2, f"plant child: {exc!r}\n".encode())
                    except OSError:
                        pass
                finally:
                    try:
                        sys.stdout.flush()
                        sys.stderr.flush()
                    finally:
                        os._exit(code if isinstance(code, int) else 5)
            children[pid] = rid
            _write_atomic(sdir / f"{rid}.pid", f"{pid}\n")
            last = time.monotonic()
        while children:
            pid, status = os.waitpid(-1, os.WNOHANG)
            if pid == 0:
                break
            rid = children.pop(pid, None)
            if rid is not None:
                rc = os.waitstatus_to_exitcode(status)
                _write_atomic(sdir / f"{rid}.rc", f"{rc}\n")
            last = time.monotonic()
        time.sleep(0.005)
    return 0


# ====================================================================== building the rows
def reference_mse(bindir: pathlib.Path, iterations: int) -> List[float]:
    p = subprocess.run([str(bindir / "navctl-track"), "--iterations", str(iterations), "--quiet",
                        "--csv", "/dev/stdout"], capture_output=True, text=True, timeout=120)
    rows = [r.split(",") for r in p.stdout.splitlines() if r and r[0].isdigit()]
    return [float(r[1]) for r in rows]


def node_supports_can(bindir: pathlib.Path) -> bool:
    try:
        h = subprocess.run([str(bindir / "navctl-node"), "--help"], capture_output=True, text=True,
                           timeout=10).stdout
    except (OSError, subprocess.TimeoutExpired):
        return False
    return "--transport" in h and "--ifname" in h


def lcm_spec(row: Row, d: pathlib.Path, bindir: pathlib.Path) -> dict:
    exp, eid = experiment("lcm")
    node = track.node_argv(bindir, exp, d, eid, lcm_bus.DEFAULT_URL) + list(row.node_opts)
    procs = []
    if not row.no_plant:
        plant = track.plant_argv(bindir, exp, d, eid, lcm_bus.DEFAULT_URL) + row.plant_opts("lcm") \
            + ["--fault-log", str(d / "faults.jsonl")]
        procs.append({"name": "plant", "argv": plant, "ready_file": str(d / "plant.ready")})
    if row.injector:
        procs.append({"name": "inject", "argv": [sys.executable, str(ROOT / "tests" / "sil" /
                      "fault_inject.py"), "echo", str(d / "inject.ready"), "7", "3"],
                      "ready_file": str(d / "inject.ready")})
    procs.append({"name": "node", "argv": node})
    spec = {"dir": str(d), "procs": procs, "run_timeout_s": 120, "grace_s": 3.0}
    if row.timed:
        spec["fault"] = {"kind": row.timed, "trigger_file": str(d / "node.lcmlog"),
                         "trigger_bytes": SETTINGS["lcm"]["trigger_bytes"]}
    return spec


def can_spec(row: Row, d: pathlib.Path, bindir: pathlib.Path, ifname: str,
             server: Optional[pathlib.Path] = None) -> dict:
    exp, eid = experiment("can")
    node = track.node_argv(bindir, exp, d, eid, lcm_bus.DEFAULT_URL)
    i = node.index("--lcm-url")
    node[i:i + 2] = ["--transport", "can", "--ifname", ifname]
    node[node.index("--log") + 1] = str(d / "node.candump")
    node += list(row.node_opts)
    procs = []
    if not row.no_plant:
        plant = [sys.executable, str(ROOT / "tools" / "faults_can_plant.py"), *row.plant_opts("can"),
                 "--fault-log", str(d / "faults.jsonl"), "--ifname", ifname,
                 "--a-k", exp["a_k"], "--plant", exp["plant"], "--K", str(exp["K"]),
                 "--iterations", str(exp["iterations"]), "--experiment-id", eid,
                 "--log", str(d / "plant.candump"), "--timeout-ms", str(2 * exp["timeout_ms"] + 1000),
                 "--start-timeout-ms", "240000", "--ready-file", str(d / "plant.ready")]
        procs.append({"name": "plant", "argv": plant, "ready_file": str(d / "plant.ready"),
                      "forkserver": str(server) if server else None})
    procs.append({"name": "node", "argv": node})
    q = shlex.quote(ifname)
    spec = {"dir": str(d), "procs": procs, "run_timeout_s": 200, "grace_s": 4.0,
            "ready_timeout_s": 240,
            "setup": [f"ip link add dev {q} type vcan && ip link set {q} mtu 72 && "
                      f"ip link set {q} txqueuelen 1000 && ip link set up {q}"],
            "teardown": [f"ip link del dev {q}"]}
    if row.timed:
        spec["fault"] = {"kind": row.timed, "trigger_file": str(d / "node.candump"),
                         "trigger_bytes": SETTINGS["can"]["trigger_bytes"], "ifname": ifname}
    return spec


def clean(d: pathlib.Path) -> None:
    d.mkdir(parents=True, exist_ok=True)
    for f in d.iterdir():
        if f.is_file():
            f.unlink()


# ====================================================================== main
def run_lcm(rows, out: pathlib.Path, bindir: pathlib.Path, ref, log) -> List[dict]:
    res = []
    try:
        netns.unshare_prefix()
    except netns.NetnsUnavailable as exc:
        return [{"fault": r.title, "key": r.key, "transport": "lcm", "holds": False,
                 "not_run": f"no private network namespace ({exc})"} for r in rows]
    env = dict(os.environ, NAVCTL_BIN=str(bindir))
    for row in rows:
        if stops.stop_name():  # a stop signal came: no new row
            res.append({"fault": row.title, "key": row.key, "transport": "lcm", "holds": False,
                        "not_run": f"interrupted by {stops.stop_name()}"})
            continue
        d = out / "lcm" / row.key
        clean(d)
        spec = lcm_spec(row, d, bindir)
        (d / "spec.json").write_text(json.dumps(spec, indent=1))
        t = time.monotonic()
        # the driver's process group (driver, node, plant) gets the runner's stop signals
        stops.run_group(netns.wrap([sys.executable, str(FAULTS_PY), "drive",
                                    str(d / "spec.json")]), 300, env=netns.child_env(env))
        r = judge(row, "lcm", d, bindir, ref)
        if stops.stop_name():
            r.update(holds=False, not_run=f"interrupted by {stops.stop_name()}")
        res.append(r)
        print(f"  LCM {row.key:14s} {'holds' if r['holds'] else r.get('why')} "
              f"({time.monotonic() - t:.1f} s)", file=log, flush=True)
    return res


def run_can(rows, out: pathlib.Path, bindir: pathlib.Path, build: pathlib.Path, ref, log):

    def not_run(why):
        return [{"fault": r.title, "key": r.key, "transport": "can", "holds": False,
                 "not_run": why} for r in rows]
    if stops.stop_name():
        return not_run(f"interrupted by {stops.stop_name()}")
    if not node_supports_can(bindir):
        return not_run("navctl-node has no --transport can in this build")
    vm = CanVm(build)
    miss = vm.missing()
    if miss:
        return not_run("CAN VM not ready (" + "; ".join(miss) + f"): {vm.how_to_prepare()}")
    work = out / "can"
    work.mkdir(parents=True, exist_ok=True)
    me = shlex.quote(str(FAULTS_PY))
    server = work / "server"
    if server.is_dir():
        for f in server.iterdir():
            f.unlink()
    server.mkdir(parents=True, exist_ok=True)
    py = shlex.quote(sys.executable)
    sq = shlex.quote(str(server))
    # the fork server starts first (in the background) and is told to stop at the end
    cmds = [("plant_server", f"{{ {py} {me} plant-server {sq} > {sq}/server.log 2>&1 & }}; "
                             f"i=0; while [ ! -e {sq}/ready ] && [ $i -lt 1200 ]; do sleep 0.1; "
                             f"i=$((i+1)); done; test -e {sq}/ready")]
    specs = []
    for i, row in enumerate(rows):
        d = work / row.key
        clean(d)
        spec = can_spec(row, d, bindir, f"vcanf{i}", server)
        (d / "spec.json").write_text(json.dumps(spec, indent=1))
        specs.append(shlex.quote(str(d / "spec.json")))
    cmds.append(("rows", f"{py} {me} drive {' '.join(specs)}"))
    cmds.append(("plant_server_stop", f"touch {sq}/stop"))
    try:
        boot, results = vm.run_many(cmds, work, timeout=540)
    except VmError as exc:
        return not_run(f"VM: {exc}")
    (work / "boot.out").write_text(boot.output)
    print(f"  CAN: one VM boot, {len(cmds)} rows, {boot.seconds:.0f} s (exit {boot.code}"
          f"{', timed out' if boot.timed_out else ''})", file=log, flush=True)
    codec = cb.Codec()
    res = []
    if results and results[0].code != 0:
        print(f"  CAN: the plant fork server did not start: {results[0].output[-500:]}", file=log)
    for row in rows:
        r = judge(row, "can", work / row.key, bindir, ref, codec)
        if stops.stop_name():  # the VM's group was stopped (vm.run): the row did not finish
            r.update(holds=False, not_run=f"interrupted by {stops.stop_name()}")
        res.append(r)
        print(f"  CAN {row.key:14s} {'holds' if r['holds'] else r.get('why')}", file=log, flush=True)
    return res
