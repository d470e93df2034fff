"""The CAN runner's host path, run in CI (issue 17, item 4).

On a machine whose kernel has vcan (`modprobe vcan`), `python -m sil track|plan|navigate
--transport can` runs node and plant on this host: in a private network namespace where vcan0 is
created, never in the main one (sil/transport/can_batch.py, native path). These machines' kernel
has no vcan, but the CAN VM's has: so the runner itself runs inside the VM, from a folder outside
the checkout, exactly as a user runs it on such a host (it finds vcan, takes the host path and
boots no VM of its own), for tracking, planning and navigation; its results are compared bit for
bit with the same experiments over LCM on this machine. Also inside the VM: what the runner
refuses (not root: no private namespace; --vm inside the VM: no nested VM), with exit 5 and a
message. One VM boot for the module.
"""
import json
import pathlib
import shlex
import sys

import pytest

from sil.transport.vm import CanVm

ROOT = pathlib.Path(__file__).resolve().parents[2]
K, ITERATIONS, LAW = 50, 3, "exponential"
PLAN = ("concave", "conv_vt")
NAV_LAPS, NAV_LAW = 2, "exponential"
SOAK_STEPS = 2000


def _hexes(xs):
    return [float(x).hex() for x in xs]


@pytest.fixture(scope="module")
def guest(bindir):
    """One VM boot: tests/sil/host_path_driver.py (tracking, planning and navigation through
    runner.run_can, then the CAN soak slice), its output, and the work folder."""
    build = bindir.parent.parent
    vm = CanVm(build)
    missing = vm.missing()
    assert not missing, f"CAN VM not ready: {missing}; run: {vm.how_to_prepare()}"
    work = build / "can-host-path"
    work.mkdir(parents=True, exist_ok=True)
    (work / "driver.json").unlink(missing_ok=True)
    q = shlex.quote
    args = " ".join(q(str(a)) for a in (work, bindir, K, ITERATIONS, LAW, PLAN[0], PLAN[1],
                                         NAV_LAW, NAV_LAPS, SOAK_STEPS))
    # matplotlib's font cache kept between boots (the guest's home is read-only)
    cmd = (f"cd /tmp && MPLCONFIGDIR={q(str(work / 'mpl'))} {q(sys.executable)} "
           f"{q(str(ROOT / 'tests' / 'sil' / 'host_path_driver.py'))} {args}")
    boot, results = vm.run_many([("driver", cmd)], work, timeout=2400)
    assert not boot.timed_out, "VM timed out:\n" + boot.output[-3000:]
    print(f"VM boot + the runner's runs: {boot.seconds:.1f} s")
    res = results[0]
    assert res.code == 0, res.output[-3000:]
    d = json.loads((work / "driver.json").read_text())
    assert d["vcan"] == "host", d  # the runner found vcan in the guest's kernel: no VM booted
    runs = {n: work / n for n in ("track", "plan", "navigate", "soak")}
    return {"driver": d, "output": res.output, **runs}


def _metrics(guest, name):
    return json.loads((guest[name] / "metrics.json").read_text())


@pytest.mark.usefixtures("need_netns")
def test_track_on_the_host_path_equals_lcm(guest, bindir, tmp_path):
    from sil import track
    m = _metrics(guest, "track")
    assert m["transport"] == "can" and m["can"]["vcan"] == "host", m["can"]
    assert m["status"] == "done" and m["iterations_done"] == ITERATIONS
    assert m["node_mse_agrees"] is True and m["capture"]["complete"]
    ref = track.run_experiment(track.effective({}, {"law": LAW, "K": K, "iterations": ITERATIONS}),
                               tmp_path / "lcm", bindir)
    assert ref["status"] == "done"
    assert _hexes(m["mse"]) == _hexes(ref["mse"])
    assert _hexes(m["max_abs_e"]) == _hexes(ref["max_abs_e"])
    assert m["config_hash"] == ref["config_hash"]


@pytest.mark.usefixtures("need_netns")
def test_plan_on_the_host_path_equals_lcm(guest, bindir, tmp_path):
    import subprocess
    m = _metrics(guest, "plan")
    assert m["can"]["vcan"] == "host", m["can"]
    out = tmp_path / "lcm"
    r = subprocess.run([sys.executable, "-m", "sil", "plan", PLAN[0], "--method", PLAN[1],
                        "--out", str(out), "--quiet", "--bin", str(bindir)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    ref = json.loads((out / "metrics.json").read_text())
    for k in ("status", "iterations", "length", "min_dist", "turns", "Q", "n_vt", "vt_steps", "path"):
        assert m[k] == ref[k], k


@pytest.mark.usefixtures("need_netns")
def test_navigate_on_the_host_path_equals_lcm(guest, bindir, tmp_path):
    import subprocess
    m = json.loads((guest["navigate"] / NAV_LAW / "metrics.json").read_text())
    assert m["can"]["vcan"] == "host" and m["status"] == "done" and m["laps_done"] == NAV_LAPS
    out = tmp_path / "lcm"
    r = subprocess.run([sys.executable, "-m", "sil", "navigate", "--laps", str(NAV_LAPS),
                        "--laws", NAV_LAW, "--out", str(out), "--quiet", "--bin", str(bindir)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    ref = json.loads((out / NAV_LAW / "metrics.json").read_text())
    for key in ("mse_x", "mse_y", "max_abs_e_x", "max_abs_e_y", "min_clearance_per_lap"):
        assert _hexes(m[key]) == _hexes(ref[key]), key
    assert m["plan"]["path"] == ref["plan"]["path"]


def test_can_soak_slice(guest):
    """tools.soak over CAN (the node's RSS sampled from /proc, the latencies from its candump
    log): the run completes, memory is sampled, the windows hold every step's round trip."""
    rep = json.loads((guest["soak"] / "soak.json").read_text())
    assert guest["driver"]["soak_rc"] == 0, guest["output"][-2000:]
    assert rep["transport"] == "can" and rep["vcan"] == "host", rep.get("vcan")
    assert rep["exit_code"] == 0 and rep["steps"] == SOAK_STEPS
    assert rep["checks"]["completed"] and rep["checks"]["no_counter_drift"], rep["checks"]
    assert rep["rss_samples_kb"], "the node's memory was never sampled"
    assert sum(w["steps"][1] - w["steps"][0] for w in rep["windows"]) >= SOAK_STEPS
    assert "steps over CAN FD (vcan on the host)" in guest["output"]


def test_unprivileged_runner_refused_with_the_reason(monkeypatch, tmp_path):
    """Without root the host path cannot make its private namespace: the runner says so (and,
    when the VM cannot be used either, refuses with that reason: exit 5 at the command line)."""
    from sil.transport import can_batch
    from sil.transport.vm import VmError
    monkeypatch.setattr(can_batch.os, "geteuid", lambda: 1000)
    why = can_batch.host_vcan_problem()
    assert why.startswith("not root") and "private network namespace" in why
    with pytest.raises(VmError, match="not root"):
        can_batch.run_jobs([], tmp_path, tmp_path / "work", use_vm=False)


def test_no_nested_vm(monkeypatch, tmp_path, bindir):
    """Inside the CAN VM the runner never boots a VM of its own: --vm is refused (exit 5,
    the reason named), and CanVm refuses to boot."""
    import subprocess
    from sil.transport import vm
    monkeypatch.setenv(vm.IN_VM_ENV, "1")
    with pytest.raises(vm.VmError, match="no nested VM"):
        vm.CanVm(bindir.parent.parent).run("true")
    r = subprocess.run([sys.executable, "-m", "sil", "track", "--transport", "can", "--vm", "--K",
                        "10", "--iterations", "1", "--out", str(tmp_path / "n"), "--bin",
                        str(bindir)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 5, r.stderr
    assert "inside the CAN VM" in r.stderr and "--vm" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
