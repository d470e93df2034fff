"""Fault tests through the SIL (issue 6, item 1), beside those of test_sil_track.py (plant
killed, SIGSTOP within the time-out, malformed messages, hou divergence, mismatch): each checks
the node's exit code, the safe command (u = 0) in the node's log when the fault ends the run,
and that the log holds every message up to the fault."""
import math
import os
import signal
import subprocess
import sys
import time

import pytest

from sil.transport import lcm_bus

import faultlib as fl

INJECT = str(fl.HERE / "fault_inject.py")


pytestmark = pytest.mark.usefixtures("need_netns")  # tests/conftest.py


track_mse = fl.track_mse


# ------------------------------------------------------------------ plant stopped too long
def test_plant_stopped_beyond_timeout_is_plant_lost_exit_4(bindir, root, tmp_path):
    """SIGSTOP of the plant for longer than the time-out: the node re-sends, then declares the
    plant lost: safe command (status 2, u = 0), STOP(4), exit 4."""
    out = tmp_path / "run"
    p = subprocess.Popen([sys.executable, "-m", "sil", "track", "--iterations", "40",
                          "--timeout-ms", "600", "--resend-ms", "100", "--out", str(out), "--quiet"],
                         cwd=root, env=fl.env_for(bindir), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    plant_pid = node_pid = None
    try:
        log = out / "node.lcmlog"
        assert fl.wait_for(lambda: (out / "node.pid").is_file() and log.is_file()
                           and log.stat().st_size > 48 * 1024), "the run did not get going"
        plant_pid = int((out / "plant.pid").read_text())
        node_pid = int((out / "node.pid").read_text())
        os.kill(plant_pid, signal.SIGSTOP)

        def node_gone():
            try:
                os.kill(node_pid, 0)
                return False
            except ProcessLookupError:
                return True
        assert fl.wait_for(node_gone, 10.0), "the node did not end while the plant was stopped"
        os.kill(plant_pid, signal.SIGCONT)  # let the supervisor's SIGTERM end it at once
        stdout, stderr = p.communicate(timeout=60)
    finally:
        if plant_pid:
            try:
                os.kill(plant_pid, signal.SIGCONT)
            except ProcessLookupError:
                pass
        if p.poll() is None:
            p.kill()
    assert p.returncode == 4, (stdout, stderr)
    assert "plant lost" in stderr
    safe = fl.safe_commands(out, bindir)
    assert len(safe) == 1 and safe[0].u == 0.0 and safe[0].status == 2
    stop = fl.last_stop(out, bindir)
    assert stop.code == 4 and stop.seq == safe[0].seq + 1
    c = fl.final_counters(out, bindir)
    assert c.timeouts == 1 and c.resends >= 3 and c.exit_code == 4
    # every request but the one the stopped plant never answered (and the safe command and
    # STOP sent after the time-out) has its answer in the node's log
    reqs, _ = fl.assert_log_complete(out, bindir, 500, unanswered_tail=3)
    assert len(reqs) > 100


# ------------------------------------------------------------------ duplicates and stale
def test_duplicate_and_stale_answers_are_counted_and_ignored(bindir, tmp_path):
    """An injector re-publishes every 7th answer (a duplicate) with the answer 3 before it (a
    stale seq): counted, ignored, the results are bit for bit navctl-track's."""
    from sil import track
    exp = track.effective({}, {"iterations": 6})
    exp_id = track.experiment_id(exp)
    node = track.node_argv(bindir, exp, tmp_path, exp_id, lcm_bus.DEFAULT_URL)
    procs = [fl.proc(tmp_path, "plant", fl.plant_argv(bindir, exp, tmp_path, exp_id), ready=True),
             fl.proc(tmp_path, "inject", [sys.executable, INJECT, "echo", tmp_path / "inject.ready",
                                          7, 3], ready=True),
             fl.proc(tmp_path, "node", node)]
    rcs = fl.launch(bindir, tmp_path, procs)
    assert rcs["node"] == 0 and rcs["plant"] == 0, (tmp_path / "node.err").read_text()
    res = track.analyse(tmp_path, bindir, exp["K"])
    assert res["mse"] == track_mse(bindir, "--iterations", "6")
    c = fl.final_counters(tmp_path, bindir)
    injected = (tmp_path / "inject.err").read_text()
    # every copy counted and ignored: a duplicate that arrives after the node's next request is
    # an older sequence number by then and counts as stale (which of the two depends on the
    # timing of the three processes); the copies 3 answers back are always stale
    assert c.duplicates + c.stale >= 200 and c.stale >= 100, (c, injected)
    assert c.unexpected == 0 and c.malformed == 0 and c.timeouts == 0
    assert c.exit_code == 0
    assert fl.safe_commands(tmp_path, bindir) == []  # nothing went wrong: no safe command
    assert fl.last_stop(tmp_path, bindir).code == 0
    fl.assert_log_complete(tmp_path, bindir, exp["K"])


# ------------------------------------------------------------------ NaN from the plant
def test_nan_state_ends_the_run_as_diverged_exit_3(bindir, tmp_path):
    """The plant's state at iteration 2, step 137 carries y = NaN: the node sends the safe
    command for that step (status 1, u = 0), STOP(3), exits 3."""
    from sil import track
    exp = track.effective({}, {"iterations": 5})
    exp_id = track.experiment_id(exp)
    node = track.node_argv(bindir, exp, tmp_path, exp_id, lcm_bus.DEFAULT_URL)
    plant = fl.plant_argv(bindir, exp, tmp_path, exp_id, ["--nan-at", "2:137"])
    rcs = fl.launch(bindir, tmp_path, [fl.proc(tmp_path, "plant", plant, ready=True),
                                       fl.proc(tmp_path, "node", node)])
    err = (tmp_path / "node.err").read_text()
    assert rcs["node"] == 3, err
    assert "diverged at iteration 2 step 137" in err and "nan" in err
    safe = fl.safe_commands(tmp_path, bindir)
    assert len(safe) == 1
    assert safe[0].u == 0.0 and safe[0].status == 1 and (safe[0].iteration, safe[0].k) == (2, 137)
    assert fl.last_stop(tmp_path, bindir).code == 3
    states = [m for ch, m, _ in fl.decoded(tmp_path / "node.lcmlog", bindir)
              if ch == lcm_bus.CH_TRACK_STATE and m.iteration == 2 and m.k == 137]
    assert states and math.isnan(states[0].y)
    res = track.analyse(tmp_path, bindir, exp["K"])
    assert res["mse"] == track_mse(bindir, "--iterations", "1")  # iteration 1 completed
    fl.assert_log_complete(tmp_path, bindir, exp["K"])  # the safe command was answered too


def test_nan_at_option_is_checked(bindir):
    p = subprocess.run([sys.executable, "-m", "sil.plants.tracking", "--nan-at", "x"],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "--nan-at" in p.stderr


# ------------------------------------------------------------------ one invalid parameter
BAD_PARAMS = [  # option, value, the name the message must contain
    ("--eta", "0", "eta"), ("--rho", "-1", "rho"), ("--lambda", "0", "lambda"),
    ("--mu", "0", "mu"), ("--alpha", "-0.5", "alpha"), ("--beta", "-1", "beta"),
    ("--phi1", "0", "phi1"), ("--eps", "-1", "eps"), ("--K", "1", "K"),
    ("--K", "100000", "K"), ("--diverge-limit", "0", "diverge_limit"),
    ("--iterations", "0", "iterations"), ("--resend-ms", "0", "resend-ms"),
    ("--timeout-ms", "0", "timeout-ms"), ("--period-us", "0", "period-us"),
    ("--rt-priority", "100", "rt-priority"), ("--alpha", "nan", "alpha"),
]


@pytest.mark.parametrize("opt,value,name", BAD_PARAMS)
def test_one_invalid_parameter_is_rejected_before_the_loop(bindir, tmp_path, opt, value, name):
    """navctl-node refuses before it opens LCM (no log is created), naming the parameter."""
    log = tmp_path / "node.lcmlog"
    p = subprocess.run([str(bindir / "navctl-node"), opt, value, "--log", str(log),
                        "--lcm-url", "memq://", "--timeout-ms", "100"],
                       capture_output=True, text=True, timeout=10)
    assert p.returncode == 2, (opt, value, p.stderr)
    assert name in p.stderr, p.stderr
    assert not log.exists()  # nothing ran: the loop never started


def test_invalid_parameter_through_the_sil_names_it(bindir, root, tmp_path):
    out = tmp_path / "run"
    p = subprocess.run([sys.executable, "-m", "sil", "track", "--mu", "0", "--out", str(out),
                        "--quiet"], cwd=root, env=fl.env_for(bindir), capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 2
    assert "invalid parameter mu" in p.stderr
    assert not (out / "node.lcmlog").exists() or (out / "node.lcmlog").stat().st_size == 0
    assert '"status": "bad_config"' in (out / "metrics.json").read_text()
