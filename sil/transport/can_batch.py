"""Many CAN SIL runs in one VM boot: the host writes a job list, boots the CAN VM once
(sil/transport/vm.py), and inside the guest ONE Python process (this module's `run`) serves
every job in a row: for each it starts candump (the bus log), starts the node, and plays the
plant itself (sil/plants/tracking_can.CanPlant, robot_can.RobotCanPlant or
mecanum_can.MecanumCanPlant) until
the node exits. Python starts once (under emulation over 9p that takes 30-60 s); a job then
costs only its frames.

Job (a dict, JSON):
    {"name": "...", "kind": "track" | "plan" | "navigate", "run_dir": DIR, "node_argv": [...],
     "plant": {track: "a_k", "plant", "K", "iterations", "experiment_id", "step_us";
               plan: "scenario", "overrides", "sense_radius", "experiment_id", "step_us";
               navigate: "scenario", "overrides", "sense_radius", "K", "laps", "params",
               "experiment_id"; each kind: "realism": {"seed", "noise_sigma", ...} (absent:
               off; sil/plants/rng.py Realism), "answer_faults": {"drop_every", ..., "seed"}
               (absent: none; sil/transport/faults.py check_loss)},
     "faults": {"drop_frames": [i, ...],   # drop the plant's i-th sent frame (0-based)
                "drop_after": N,           # drop every frame the plant sends after N frames
                "ifdown_after": N,         # after N sent frames: ip link set IF down
                # classic profile only, by the index of the plant's sent part (0-based):
                "drop_parts": [i, ...],    # the part lost
                "flip_parts": [i, ...],    # one payload bit of the part flipped (bad CRC)
                "dup_parts": [i, ...]},    # the part sent twice in a row (double reception)
     "can_profile": "fd" | "classic",      # default fd (sil/runner.apply_can_profile)
     "inject": [{"after_rx": N, "cmd": "cansend vcan0 ..."}],   # shell commands while it runs
     "plant_argv": [...],     # instead of the Python plant: a plant program (a C twin:
                              # navctl-tracking-plant-can, navctl-robot-plant-can,
                              # navctl-mecanum-plant-can), started first, waited for

     "node_timeout_s": 600}    # the hang guard (node_timeout_s(steps) for a long run)
Each run folder receives node.out/.err (the node's output), node.candump (the node's own
log), plant.candump, bus.candump (candump -L -d -r 8388608 IF: the capture of the bus, with
candump's DROPCOUNT lines if its socket overflowed), plant.err (counts) and exit.json
({"node": rc, "plant": rc, "seconds": s, "plant_counts": {...}}).

Host:  results = run_jobs(jobs, build_dir, work_dir, rwdirs=[...])
Guest: python -m sil.transport.can_batch run JOBS.json
"""
from __future__ import annotations

import json
import os
import pathlib
import shlex
import shutil
import signal
import subprocess
import sys
import time

from sil import scenario as scenario_mod
from sil.plants.mecanum import plant_params
from sil.plants.mecanum_can import MecanumCanPlant
from sil.plants.robot import Robot
from sil.plants.rng import Realism
from sil.plants.robot_can import RobotCanPlant
from sil.plants.tracking import TrackingPlant
from sil.plants.tracking_can import CanPlant
from sil.transport import can_bus as cb
from sil.transport import stops, vm
from sil.transport.faults import loss_faults
from sil.transport.vm import CanVm, VmError



class FaultBus:
    """A CanBus whose send applies the job's frame faults (counted in .dropped)."""

    def __init__(self, bus, faults: dict, ifname: str):
        self.bus = bus
        self.drop = set(faults.get("drop_frames", ()))
        self.drop_after = faults.get("drop_after")
        self.ifdown_after = faults.get("ifdown_after")
        self.ifname = ifname
        self.sent = 0
        self.dropped = 0
        self.ifdown = False
        self.part_drop = set(faults.get("drop_parts", ()))
        self.part_flip = set(faults.get("flip_parts", ()))
        self.part_dup = set(faults.get("dup_parts", ()))
        self.part_faults = 0
        if self.part_drop or self.part_flip or self.part_dup:
            bus.part_fault = self._part_fault

    def _part_fault(self, i: int, frame_id: int, part: bytes):
        """The parts written for the plant's i-th part (classic profile)."""
        if i in self.part_drop:
            self.part_faults += 1
            return ()
        if i in self.part_flip and len(part) > 1:
            self.part_faults += 1
            return (part[:1] + bytes([part[1] ^ 0x01]) + part[2:],)
        if i in self.part_dup:
            self.part_faults += 1
            return (part, part)
        return (part,)

    def send(self, frame_id: int, data: bytes) -> None:
        i = self.sent
        self.sent += 1
        if self.ifdown_after is not None and i >= self.ifdown_after and not self.ifdown:
            subprocess.run(["ip", "link", "set", self.ifname, "down"], check=False)
            self.ifdown = True
        if i in self.drop or (self.drop_after is not None and i >= self.drop_after):
            self.dropped += 1
            return
        try:
            self.bus.send(frame_id, data)
        except OSError:
            if not self.ifdown:
                raise
            self.dropped += 1  # the interface is down on purpose

    def recv(self, timeout: float):
        return self.bus.recv(timeout)


def _realism(p: dict):
    """The plant's realism options of a job's "plant" dict ("realism": {seed, noise_sigma, ...},
    absent: off), a fresh generator per run."""
    return Realism(**p.get("realism") or {})


def _plant(job: dict, bus, codec):
    p = job["plant"]
    if job["kind"] == "track":
        name = p.get("plant", "paper")  # mimo2 / mimo2-book: the family's 2 x 2 plant
        plant = name if name in ("mimo2", "mimo2-book") else TrackingPlant(p.get("a_k", "paper"), name)
        return CanPlant(bus, codec, plant, int(p["K"]), int(p["iterations"]),
                        p.get("experiment_id", ""), int(p.get("step_us", 1000)),
                        fam=p.get("family"), realism=_realism(p))
    scn = scenario_mod.load(p["scenario"], None, dict(p.get("overrides", {})))
    if job["kind"] == "navigate":
        return MecanumCanPlant(bus, codec, scn, plant_params(p.get("params") or {}),
                               float(p["sense_radius"]), int(p["K"]), int(p["laps"]),
                               p.get("experiment_id", ""), realism=_realism(p))
    radius = scn.planner["Po"] if p.get("sense_radius") is None else float(p["sense_radius"])
    return RobotCanPlant(bus, codec, Robot(scn, radius), p.get("experiment_id", ""),
                         int(p.get("step_us", 1000)), realism=_realism(p))


def node_timeout_s(steps: int) -> float:
    """The wall-time guard on a job's node for a run of `steps` lockstep steps: 600 s plus 0.1 s
    per step (ten steps a second: slower than software emulation under load ever went), so a
    long run (a soak of 10^6 steps) is never cut short; a node that stops getting answers ends
    itself much earlier (plant lost, exit 4)."""
    return 600.0 + 0.1 * max(0, int(steps))


def run_job(job: dict, ifname: str, codec) -> dict:
    """Runs one job in the guest (see the module text); returns its exit.json."""
    run_dir = pathlib.Path(job["run_dir"])
    run_dir.mkdir(parents=True, exist_ok=True)
    for n in ("exit.json", "node.candump", "plant.candump", "bus.candump"):
        (run_dir / n).unlink(missing_ok=True)
    subprocess.run(["ip", "link", "set", ifname, "up"], check=False)
    t0 = time.monotonic()
    cd, bus_log = _start_candump(run_dir / "bus.candump", ifname)
    if job.get("plant_argv"):
        return _run_external(job, run_dir, ifname, cd, bus_log, t0)
    raw = cb.CanBus(ifname, str(run_dir / "plant.candump"), profile=job.get("can_profile", "fd"))
    bus = FaultBus(raw, job.get("faults", {}), ifname)
    plant_rc = 0
    node_rc = None
    node = None
    node_s = None
    try:
        plant = _plant(job, bus, codec)
        loss = job["plant"].get("answer_faults")
        if loss:  # the loss faults on the plant's answers (sil/transport/faults.py)
            seed = loss.get("seed", 0)
            plant.faults = loss_faults({k: v for k, v in loss.items() if k != "seed"}, seed)
        with open(run_dir / "node.out", "w") as out, open(run_dir / "node.err", "w") as err:
            t_node = time.monotonic()
            node = subprocess.Popen(job["node_argv"], stdout=out, stderr=err,
                                    stdin=subprocess.DEVNULL)
            injects = sorted(job.get("inject", []), key=lambda x: x["after_rx"])
            deadline = time.monotonic() + float(job.get("node_timeout_s", 600))
            while True:
                rc = node.poll()
                if rc is not None:
                    node_rc = rc
                    node_s = time.monotonic() - t_node
                    break
                if time.monotonic() > deadline:
                    node.send_signal(signal.SIGTERM)
                    node_rc = node.wait()
                    plant_rc = 4
                    break
                try:
                    fr = bus.recv(0.05)
                except Exception:  # noqa: BLE001 - python-can's errors are not all OSError
                    fr = None
                    if not bus.ifdown:
                        plant_rc = 5
                if fr is not None:
                    plant.on_frame(*fr)
                while injects and plant.counts["rx"] >= injects[0]["after_rx"]:
                    cmd = injects.pop(0)["cmd"]
                    subprocess.run(cmd, shell=True, check=False)
        if plant_rc == 0 and plant.mismatch:
            plant_rc = 6
        elif plant_rc == 0 and not plant.stopped:
            plant_rc = 4  # the node ended without STOP reaching the plant
        counts = dict(plant.counts, dropped=bus.dropped, sent_frames=bus.sent)
        if not raw.fd:
            counts.update(raw.seg_stats(), part_faults=bus.part_faults,
                          sent_parts=raw.parts_sent)
        if plant.faults is not None:
            counts.update({f"answers_{k}": v for k, v in plant.faults.counts.items()})
    except Exception as exc:  # noqa: BLE001 - reported in exit.json, the next job runs
        counts = {"error": repr(exc)}
        plant_rc = 5
        if node is not None and node.poll() is None:
            node.kill()
            node_rc = node.wait()
    finally:
        raw.close()
        _stop_candump(cd, bus_log)
        subprocess.run(["ip", "link", "set", ifname, "up"], check=False)
    res = {"node": node_rc, "plant": plant_rc, "seconds": time.monotonic() - t0,
           "node_seconds": node_s, "plant_counts": counts}
    (run_dir / "plant.err").write_text("plant (CAN): exit %s %s\n" % (
        plant_rc, " ".join(f"{k} {v}" for k, v in counts.items())))
    (run_dir / "exit.json").write_text(json.dumps(res) + "\n")
    return res


RCVLIST = pathlib.Path("/proc/net/can/rcvlist_all")


def _receivers(ifname: str) -> int:
    """How many CAN receive filters are registered on ifname (/proc/net/can/rcvlist_all), or -1
    where the kernel does not say."""
    try:
        text = RCVLIST.read_text(errors="replace")
    except OSError:
        return -1
    return sum(1 for line in text.splitlines() if line.split()[:1] == [ifname])


def _start_candump(path: pathlib.Path, ifname: str, timeout_s: float = 30.0):
    """candump -L on ifname into path, returned once it is listening (its receive filter is
    registered: frames sent from then on are captured), so the capture misses no first frame.
    Line-buffered: candump ends by a signal, and a block-buffered tail would be lost. -d: candump
    writes a DROPCOUNT line when its socket dropped frames (runner.capture_check counts them)."""
    before = _receivers(ifname)
    bus_log = open(path, "w")
    cd = subprocess.Popen(["stdbuf", "-oL", "candump", "-L", "-d", "-r", "8388608", ifname],
                          stdout=bus_log, stderr=subprocess.DEVNULL)
    if before < 0:
        time.sleep(0.3)  # no receive list to look at: the first release's grace time
        return cd, bus_log
    deadline = time.monotonic() + timeout_s
    while _receivers(ifname) <= before and cd.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    return cd, bus_log


def _stop_candump(cd, bus_log, quiet_s: float = 1.0, timeout_s: float = 120.0) -> None:
    """Stops the capture once candump has written every frame it has received: the bus is idle
    when this is called, so the log stops growing when candump has drained its socket (under
    emulation it can lag seconds behind the bus; a fixed wait cut its tail)."""
    deadline = time.monotonic() + timeout_s
    last, still = -1, time.monotonic()
    while cd.poll() is None and time.monotonic() < deadline:
        size = os.fstat(bus_log.fileno()).st_size  # candump writes through the same file
        if size != last:
            last, still = size, time.monotonic()
        elif time.monotonic() - still >= quiet_s:
            break
        time.sleep(0.1)
    cd.send_signal(signal.SIGINT)
    try:
        cd.wait(timeout=5)
    except subprocess.TimeoutExpired:
        cd.kill()
    bus_log.close()


def _run_external(job: dict, run_dir: pathlib.Path, ifname: str, cd, bus_log, t0: float) -> dict:
    """A job whose plant is a program (plant_argv): plant first (its ready file), then node."""
    ready = run_dir / "plant.ready"
    ready.unlink(missing_ok=True)
    argv = list(job["plant_argv"]) + ["--ready-file", str(ready)]
    node_rc = plant_rc = None
    node_s = None
    with open(run_dir / "plant.out", "w") as pout, open(run_dir / "plant.err", "w") as perr:
        plant = subprocess.Popen(argv, stdout=pout, stderr=perr, stdin=subprocess.DEVNULL)
        for _ in range(600):
            if ready.exists() or plant.poll() is not None:
                break
            time.sleep(0.05)
        time.sleep(0.2)
        with open(run_dir / "node.out", "w") as out, open(run_dir / "node.err", "w") as err:
            t_node = time.monotonic()
            node = subprocess.Popen(job["node_argv"], stdout=out, stderr=err,
                                    stdin=subprocess.DEVNULL)
            try:
                node_rc = node.wait(timeout=float(job.get("node_timeout_s", 600)))
                node_s = time.monotonic() - t_node
            except subprocess.TimeoutExpired:
                node.send_signal(signal.SIGTERM)
                node_rc = node.wait()
        try:
            plant_rc = plant.wait(timeout=15)
        except subprocess.TimeoutExpired:
            plant.send_signal(signal.SIGTERM)
            plant_rc = plant.wait()
    _stop_candump(cd, bus_log)
    res = {"node": node_rc, "plant": plant_rc, "seconds": time.monotonic() - t0,
           "node_seconds": node_s,
           "plant_counts": {"plant_err": (run_dir / "plant.err").read_text(errors="replace").strip()}}
    (run_dir / "exit.json").write_text(json.dumps(res) + "\n")
    return res


def guest_main(jobs_path: str) -> int:
    """The guest side: every job of the file in a row."""
    spec = json.loads(pathlib.Path(jobs_path).read_text())
    ifname = spec.get("ifname", "vcan0")
    codec = cb.Codec()
    print(f"can_batch: {len(spec['jobs'])} jobs", flush=True)
    for i, job in enumerate(spec["jobs"]):
        r = run_job(job, ifname, codec)
        print(f"can_batch: [{i + 1}/{len(spec['jobs'])}] {job.get('name', '')}: node {r['node']} "
              f"plant {r['plant']} {r['seconds']:.1f} s", flush=True)
    return 0


def prepare_jobs(jobs: list, work_dir, rwdirs=(), ifname: str = "vcan0") -> tuple:
    """Writes work_dir/can_jobs.json; returns (the guest's shell command, the host folders the
    guest must be able to write: pass them as rwdirs to CanVm.run / run_many). The command
    creates ifname when it is not vcan0 (CAN FD MTU, txqueuelen 1000)."""
    work = pathlib.Path(work_dir).resolve()
    work.mkdir(parents=True, exist_ok=True)
    jobs_file = work / "can_jobs.json"
    jobs_file.write_text(json.dumps({"ifname": ifname, "jobs": jobs}, indent=1) + "\n")
    dirs = {work} | {pathlib.Path(d).resolve() for d in rwdirs}
    for j in jobs:
        rd = pathlib.Path(j["run_dir"]).resolve()
        rd.mkdir(parents=True, exist_ok=True)
        (rd / "exit.json").unlink(missing_ok=True)
        dirs.add(rd)
    cmd = (f"{shlex.quote(sys.executable)} -m sil.transport.can_batch run "
           f"{shlex.quote(str(jobs_file))} > {shlex.quote(str(work / 'can_batch.out'))} 2>&1")
    if ifname != "vcan0":
        cmd = (f"(ip link show {ifname} >/dev/null 2>&1 || ip link add dev {ifname} type vcan) && "
               f"ip link set {ifname} mtu 72 && ip link set {ifname} txqueuelen 1000 && "
               f"ip link set up {ifname} && " + cmd)
    return cmd, _minimal(dirs)


def host_vcan_problem():
    """None when this host can run the jobs itself (root, unshare and ip present, and the kernel
    creates a vcan interface inside a throw-away network namespace), else why not, in words.
    These machines' kernel cannot: the jobs then run in the VM."""
    if os.geteuid() != 0:
        return ("not root: the host path creates vcan0 in a private network namespace, which "
                "needs root (CAP_SYS_ADMIN and CAP_NET_ADMIN)")
    for tool in ("unshare", "ip"):
        if shutil.which(tool) is None:
            return f"{tool} not found (util-linux, iproute2)"
    p = subprocess.run(["unshare", "--net", "sh", "-c",
                        "modprobe vcan 2>/dev/null; ip link add dev navctlprobe type vcan"],
                       capture_output=True, text=True, timeout=20)
    if p.returncode != 0:
        return ("this kernel cannot create a vcan interface (modprobe vcan: "
                + (p.stderr.strip().splitlines() or ["no message"])[-1] + ")")
    return None


def host_has_vcan() -> bool:
    """True when this host can run the jobs on its own kernel's vcan (host_vcan_problem)."""
    return host_vcan_problem() is None


def native_command(cmd: str, ifname: str) -> list:
    """The argv that runs the guest command on this host instead: in a private network
    namespace where ifname is created as a CAN FD vcan (MTU 72, txqueuelen 1000)."""
    setup = (f"ip link set lo up && ip link add dev {shlex.quote(ifname)} type vcan && "
             f"ip link set {shlex.quote(ifname)} mtu 72 && "
             f"ip link set {shlex.quote(ifname)} txqueuelen 1000 && "
             f"ip link set up {shlex.quote(ifname)} && ")
    return ["unshare", "--net", "sh", "-c", setup + cmd]


class _NativeResult:
    """What run_jobs reads from a VM boot, for a run on the host."""
    def __init__(self, p, seconds: float, timed_out: bool):
        self.returncode = p[0] if p is not None else None
        self.output = (p[1] + p[2]) if p is not None else ""
        self.seconds = seconds
        self.timed_out = timed_out


def run_jobs(jobs: list, build_dir, work_dir, rwdirs=(), ifname: str = "vcan0",
             timeout: float = 3600.0, use_vm=None) -> dict:
    """Host side: runs every job (in order) on vcan: on this host in a private namespace when
    its kernel has vcan (use_vm None: detect; False: require it), else (or with use_vm True)
    in one boot of the CAN VM. work_dir (a host folder, writable from the guest) gets
    can_jobs.json and the output. Returns {"boot": result, "results": [exit.json dicts or
    None], "output": text, "native": True when the jobs ran on this host}. Raises sil.transport.vm.VmError when the VM is not prepared."""
    work = pathlib.Path(work_dir).resolve()
    cmd, dirs = prepare_jobs(jobs, work, rwdirs, ifname)
    problem = None if use_vm else host_vcan_problem()
    native = (not use_vm) and problem is None
    if not native and (use_vm is False or vm.inside_can_vm()):
        if vm.inside_can_vm():
            raise VmError("inside the CAN VM, which boots no VM of its own (no nested VM): "
                          + (problem or "--vm asks for one; this kernel has vcan: run without --vm"))
        raise VmError(f"no vcan on this host: {problem}")
    if native:
        if ifname == "vcan0" or " type vcan" not in cmd:
            argv = native_command(cmd, ifname)
        else:
            argv = ["unshare", "--net", "sh", "-c", "ip link set lo up && " + cmd]
        t0 = time.monotonic()
        # its own process group (unshare, the batch, node, candump), registered with the
        # runner's stop signals; killed on a time-out (stops.run_group)
        rc, out, err, timed_out, _ = stops.run_group(argv, timeout)
        boot = _NativeResult(None if timed_out else (rc, out, err), time.monotonic() - t0,
                             timed_out)
    else:
        boot = CanVm(build_dir).run(cmd, rwdirs=sorted(dirs), timeout=timeout)
    results = []
    for j in jobs:
        f = pathlib.Path(j["run_dir"]) / "exit.json"
        results.append(json.loads(f.read_text()) if f.is_file() else None)
    out = work / "can_batch.out"
    return {"boot": boot, "results": results, "native": native,
            "output": out.read_text(errors="replace") if out.is_file() else boot.output}


def _under(p: pathlib.Path, d: pathlib.Path) -> bool:
    try:
        p.relative_to(d)
        return True
    except ValueError:
        return False


def _minimal(dirs) -> set:
    """The folders of dirs not inside another one of them."""
    ds = sorted(set(dirs), key=lambda p: len(p.parts))
    out = []
    for d in ds:
        if not any(_under(d, o) for o in out):
            out.append(d)
    return set(out)


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "run":
        sys.exit(guest_main(sys.argv[2]))
    sys.stderr.write("usage: python -m sil.transport.can_batch run JOBS.json (inside the CAN VM)\n")
    sys.exit(2)
