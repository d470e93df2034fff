"""Real-time mode (issue 6, item 3): navctl-node --period-us runs on absolute deadlines, counts
late samples and overruns, and reports a jitter histogram and p50/p99/max (stdout and
metrics.json). These tests check only that the mode runs, counts and reports; timing figures
are measured by `make bench` (tools/bench/rt.py), never asserted here."""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from conftest import environment_missing

from sil import track

import faultlib as fl


pytestmark = pytest.mark.usefixtures("need_netns")  # tests/conftest.py


track_mse = fl.track_mse


def check_report(rt, out_dir):
    hist = rt["histogram"]
    assert sum(b["count"] for b in hist) == rt["periods"]
    assert hist[0]["lo_us"] == 0 and hist[-1]["hi_us"] is None
    j = rt["jitter_us"]
    assert 0 <= j["p50"] <= j["p99"] <= j["max"]
    assert rt["computed"] + rt["late"] <= rt["periods"]
    assert rt["mlockall"] or rt["notes"]  # locked, or it said why not
    text = (out_dir / "node.out").read_text()
    assert "jitter histogram" in text and f"p50 {j['p50']} p99 {j['p99']} max {j['max']}" in text


def test_realtime_mode_runs_and_reports(bindir, tmp_path):
    exp = track.effective({}, {"K": 50, "iterations": 3, "plant_impl": "c", "period_us": 1000,
                               "rt_priority": 10, "cpu": 0})
    m = track.run_experiment(exp, tmp_path / "run", bindir)
    assert m["exit_code"] == 0, m.get("summary")
    assert m["mse"] == track_mse(bindir, "--K", "50", "--iterations", "3")  # same bits as lockstep
    rt = m["realtime"]
    assert rt["period_us"] == 1000 and rt["rt_priority"] == 10 and rt["cpu"] == 0
    # one new request per period that had its answer: START goes out before the first deadline
    assert rt["computed"] == 1 + 3 * (1 + 50 + 1) + 1 - 1
    assert rt["periods"] >= rt["computed"]
    assert rt["sched_fifo"] or "SCHED_FIFO" in rt["notes"]  # in effect, or a fall-back said so
    check_report(rt, tmp_path / "run")


def test_late_samples_and_overruns_are_counted(bindir, root, tmp_path):
    """The node stopped for 150 ms misses deadlines (overruns); the plant stopped for 150 ms
    makes samples late. The results stay bit for bit those of lockstep."""
    out = tmp_path / "run"
    p = subprocess.Popen([sys.executable, "-m", "sil", "track", "--K", "200", "--iterations", "6",
                          "--plant-impl", "c", "--period-us", "1000", "--out", str(out), "--quiet"],
                         cwd=root, env=fl.env_for(bindir), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        log = out / "node.lcmlog"
        assert fl.wait_for(lambda: (out / "node.pid").is_file() and log.is_file()
                           and log.stat().st_size > 8 * 1024), "the run did not get going"
        for name in ("node", "plant"):
            pid = int((out / f"{name}.pid").read_text())
            os.kill(pid, signal.SIGSTOP)
            time.sleep(0.15)
            os.kill(pid, signal.SIGCONT)
            time.sleep(0.05)
        stdout, stderr = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, (stdout, stderr)
    m = json.loads((out / "metrics.json").read_text())
    rt = m["realtime"]
    assert rt["overruns"] >= 100, rt  # ~150 deadlines passed while the node was stopped
    assert rt["late"] >= 100, rt      # ~150 deadlines found no answer while the plant was stopped
    assert m["mse"] == track_mse(bindir, "--K", "200", "--iterations", "6")
    check_report(rt, out)


def test_fall_back_is_reported_when_not_permitted(bindir, tmp_path):
    """Without CAP_SYS_NICE / CAP_IPC_LOCK the node says it falls back and runs anyway (memq
    transport, no plant: it ends as plant lost with the safe command and the report)."""
    if shutil.which("setpriv") is None or shutil.which("prlimit") is None:
        environment_missing("setpriv / prlimit (util-linux) missing")
    report = tmp_path / "rt.json"
    p = subprocess.run(["prlimit", "--memlock=0:0", "--rtprio=0:0", "setpriv",
                        "--bounding-set=-sys_nice,-ipc_lock", "--inh-caps=-sys_nice,-ipc_lock",
                        str(bindir / "navctl-node"), "--lcm-url", "memq://", "--period-us", "1000",
                        "--rt-priority", "50", "--timeout-ms", "200", "--resend-ms", "50",
                        "--log", str(tmp_path / "node.lcmlog"), "--rt-report", str(report)],
                       capture_output=True, text=True, timeout=30)
    if "setpriv" in p.stderr and p.returncode != 4:
        environment_missing(f"setpriv cannot drop capabilities here: {p.stderr.strip()}")
    assert p.returncode == 4, p.stderr
    assert "SCHED_FIFO not permitted, falling back to the default scheduler" in p.stderr
    assert "mlockall failed" in p.stderr
    rt = json.loads(report.read_text())
    assert rt["sched_fifo"] is False and rt["mlockall"] is False and "SCHED_FIFO" in rt["notes"]
    assert rt["late"] == rt["periods"] > 0  # nothing ever answered
    assert "jitter histogram" in p.stdout
    safe = fl.safe_commands(tmp_path, bindir)
    assert safe and safe[-1].u == 0.0 and safe[-1].status == 2


def test_realtime_options_need_period(bindir):
    for args in (["--rt-priority", "5"], ["--cpu", "0"], ["--rt-report", "/tmp/x.json"]):
        p = subprocess.run([str(bindir / "navctl-node"), *args, "--lcm-url", "memq://"],
                           capture_output=True, text=True, timeout=10)
        assert p.returncode == 2 and "need --period-us" in p.stderr, args
    p = subprocess.run([str(bindir / "navctl-node"), "--help"], capture_output=True, text=True)
    for opt in ("--period-us", "--rt-priority", "--cpu", "--no-mlock", "--rt-report",
                "--save-state", "--load-state"):
        assert opt in p.stdout, opt
