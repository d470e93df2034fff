"""The tracking experiment through the SIL (navctl-node + plant process over LCM in a private
network namespace): same bits as navctl-track, deterministic messages, robust to a stopped plant,
divergence, mismatch, plant lost, configuration errors."""
import csv
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from faultlib import env_for

from sil.transport import lcm_bus, netns

ITER = 10  # iterations per run: enough to compare, short enough for the test budget


pytestmark = pytest.mark.usefixtures("need_netns")  # tests/conftest.py


def sil(bindir, root, out, *args, check_rc=None, timeout=120):
    p = subprocess.run([sys.executable, "-m", "sil", "track", *args, "--out", str(out), "--quiet"],
                       cwd=root, env=env_for(bindir), capture_output=True, text=True, timeout=timeout)
    if check_rc is not None:
        assert p.returncode == check_rc, (p.returncode, p.stdout[-3000:], p.stderr[-3000:])
    return p


def metrics(out):
    return json.loads((out / "metrics.json").read_text())


def track_csv(bindir, tmp_path, *args):
    path = tmp_path / f"track-{abs(hash(args))}.csv"
    p = subprocess.run([str(bindir / "navctl-track"), *args, "--csv", str(path), "--quiet"],
                       capture_output=True, text=True, timeout=60)
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return p.returncode, [float(r["mse"]) for r in rows], [float(r["max_abs_e"]) for r in rows]


def payloads(log, channels=None):
    """(channel, payload) of a log in order, re-sends and duplicate answers aside (a re-sent
    message has the same bytes), node status aside (its counters count the re-sends)."""
    seen, out = set(), []
    for ch, data, _ in lcm_bus.read_log(log):
        if ch == lcm_bus.CH_NODE_STATUS or (channels and ch not in channels):
            continue
        if (ch, data) in seen:
            continue
        seen.add((ch, data))
        out.append((ch, data))
    return out


# ------------------------------------------------------------------ bit-for-bit results
@pytest.mark.parametrize("law", ["conventional", "exponential"])
@pytest.mark.parametrize("alpha", ["0.5", "1", "2"])
def test_sil_mse_equals_navctl_track(bindir, root, tmp_path, law, alpha):
    out = tmp_path / "run"
    sil(bindir, root, out, "--law", law, "--alpha", alpha, "--iterations", str(ITER), check_rc=0)
    rc, mse, mx = track_csv(bindir, tmp_path, "--law", law, "--alpha", alpha, "--iterations", str(ITER))
    assert rc == 0
    m = metrics(out)
    assert m["status"] == "done" and m["exit_code"] == 0 and m["plant_exit_code"] == 0
    assert len(m["mse"]) == ITER
    assert m["mse"] == mse  # float equality: bit for bit
    assert m["max_abs_e"] == mx
    assert m["node_mse_agrees"] is True
    for name in ("node.lcmlog", "plant.lcmlog", "summary.txt"):
        assert (out / name).is_file()
    assert (out / "summary.txt").read_text().startswith("status done")


def test_c_plant_equals_python_plant(bindir, root, tmp_path):
    runs = {}
    for impl in ("python", "c"):
        out = tmp_path / impl
        sil(bindir, root, out, "--law", "exponential", "--iterations", "5", "--plant-impl", impl,
            check_rc=0)
        runs[impl] = out
    assert metrics(runs["python"])["mse"] == metrics(runs["c"])["mse"]
    # every message the node received and sent is the same, byte for byte
    assert payloads(runs["python"] / "node.lcmlog") == payloads(runs["c"] / "node.lcmlog")


def test_two_runs_same_payloads_same_order(bindir, root, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for out in (a, b):
        sil(bindir, root, out, "--iterations", "3", check_rc=0)
    for log in ("node.lcmlog", "plant.lcmlog"):
        pa, pb = payloads(a / log), payloads(b / log)
        assert len(pa) == 2 * (1 + 3 * (1 + 500 + 1) + 1)  # each request and its answer
        assert pa == pb
    # the node's log holds every message: requests and answers pair up
    chans = [ch for ch, _ in payloads(a / "node.lcmlog")]
    assert chans.count(lcm_bus.CH_TRACK_CMD) == 3 * 500
    assert chans.count(lcm_bus.CH_TRACK_STATE) == 3 * 501


# ------------------------------------------------------------------ a stopped plant
def test_sigstop_plant_two_seconds_changes_nothing(bindir, root, tmp_path):
    out = tmp_path / "run"
    iters = 30
    p = subprocess.Popen([sys.executable, "-m", "sil", "track", "--law", "exponential",
                          "--iterations", str(iters), "--out", str(out), "--quiet"],
                         cwd=root, env=env_for(bindir), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        limit = time.monotonic() + 30
        pid = None
        while time.monotonic() < limit and p.poll() is None:
            log = out / "node.lcmlog"
            if (out / "plant.pid").is_file() and log.is_file() and log.stat().st_size > 64 * 1024:
                pid = int((out / "plant.pid").read_text())
                break
            time.sleep(0.01)
        assert pid is not None, "the run did not get going"
        os.kill(pid, signal.SIGSTOP)
        time.sleep(2.0)
        os.kill(pid, signal.SIGCONT)
        stdout, stderr = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, (stdout, stderr)
    m = metrics(out)
    rc, mse, _ = track_csv(bindir, tmp_path, "--law", "exponential", "--iterations", str(iters))
    assert m["mse"] == mse
    c = m["counters"]
    assert c["resends"] >= 5 and c["timeouts"] == 0  # it really was stopped, and not lost
    assert c["duplicates"] >= 1  # the plant answered the re-sends with its stored reply
    assert m["node_mse_agrees"] is True


# ------------------------------------------------------------------ endings
def test_hou_diverges_exit_3_with_safe_command(bindir, root, tmp_path):
    out = tmp_path / "run"
    p = sil(bindir, root, out, "--a-k", "hou", "--iterations", "10")
    assert p.returncode == 3, (p.stdout, p.stderr)
    m = metrics(out)
    assert m["status"] == "diverged" and m["exit_code"] == 3
    assert m["safe_commands"] and all(s["u"] == 0.0 for s in m["safe_commands"])
    assert m["safe_commands"][0]["status"] == 1  # STATUS_SAFE_DIVERGED
    assert "diverged" in p.stderr
    # the safe command is in the node's log, and the plant received it too
    msgs = lcm_bus.types(bindir)
    for log in ("node.lcmlog", "plant.lcmlog"):
        cmds = [msgs.tracker_command_t.decode(d) for ch, d in payloads(out / log, {lcm_bus.CH_TRACK_CMD})]
        assert cmds[-1].u == 0.0 and cmds[-1].status == 1
    stops = [msgs.run_control_t.decode(d) for ch, d in payloads(out / "node.lcmlog", {lcm_bus.CH_RUN_NODE})]
    assert stops[-1].kind == msgs.run_control_t.STOP and stops[-1].code == 3
    rc, mse, _ = track_csv(bindir, tmp_path, "--a-k", "hou", "--iterations", "10")
    assert rc == 3 and m["mse"] == mse
    import faultlib as fl  # the log holds every message up to the fault (issue 6)
    fl.assert_log_complete(out, bindir, 500)


def test_plant_killed_is_plant_lost_exit_4(bindir, root, tmp_path):
    out = tmp_path / "run"
    p = subprocess.Popen([sys.executable, "-m", "sil", "track", "--iterations", "50", "--timeout-ms",
                          "500", "--resend-ms", "100", "--out", str(out), "--quiet"], cwd=root,
                         env=env_for(bindir), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        limit = time.monotonic() + 30
        while time.monotonic() < limit and not (out / "node.pid").is_file():
            time.sleep(0.01)
        time.sleep(0.3)
        os.kill(int((out / "plant.pid").read_text()), signal.SIGKILL)
        stdout, stderr = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 4, (stdout, stderr)
    m = metrics(out)
    assert m["status"] == "plant_lost"
    assert m["safe_commands"][-1]["u"] == 0.0 and m["safe_commands"][-1]["status"] == 2
    assert m["counters"]["timeouts"] == 1
    assert "plant lost" in stderr
    import faultlib as fl  # the log holds every message up to the fault (issue 6)
    assert fl.last_stop(out, bindir).code == 4
    fl.assert_log_complete(out, bindir, 500, unanswered_tail=3)


def test_config_mismatch_stops_both(bindir, root, tmp_path):
    """Node and plant started with different K: both stop with exit 6 and say why."""
    from sil import track
    exp = track.effective({}, {"K": 20, "iterations": 2})
    node = track.node_argv(bindir, exp, tmp_path, "x", lcm_bus.DEFAULT_URL)
    plant = track.plant_argv(bindir, {**exp, "K": 30}, tmp_path, "x", lcm_bus.DEFAULT_URL)
    spec = {"dir": str(tmp_path), "primary": "node", "grace_s": 5.0, "procs": [
        {"name": "plant", "argv": plant, "stdout": str(tmp_path / "plant.out"),
         "stderr": str(tmp_path / "plant.err"), "ready_file": str(tmp_path / "plant.ready")},
        {"name": "node", "argv": node, "stdout": str(tmp_path / "node.out"),
         "stderr": str(tmp_path / "node.err")}]}
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    p = subprocess.run(netns.wrap([sys.executable, "-m", "sil.transport.lcm_bus", "launch",
                                   str(tmp_path / "spec.json")]), env=netns.child_env(env_for(bindir)),
                       capture_output=True, text=True, timeout=60)
    rcs = json.loads((tmp_path / "exit.json").read_text())
    assert rcs == {"node": 6, "plant": 6}, (p.stderr, (tmp_path / "node.err").read_text())
    assert "configuration mismatch" in (tmp_path / "node.err").read_text()
    assert "configuration mismatch" in (tmp_path / "plant.err").read_text()
    cmds = payloads(tmp_path / "node.lcmlog", {lcm_bus.CH_TRACK_CMD})
    assert cmds == []  # nothing ran


# ------------------------------------------------------------------ configuration
def test_experiment_file_and_overrides(bindir, root, tmp_path):
    exp = tmp_path / "exp.json"
    exp.write_text(json.dumps({"name": "t", "law": "exponential", "alpha": 0.5, "iterations": 3,
                               "plant_impl": "c"}))
    out = tmp_path / "deep" / "run"  # created with its parents
    sil(bindir, root, out, "--alpha", "2", str(exp), check_rc=0)  # options in any order
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["law"] == "exponential" and cfg["alpha"] == 2.0 and cfg["iterations"] == 3
    assert cfg["plant_impl"] == "c"
    rc, mse, _ = track_csv(bindir, tmp_path, "--law", "exponential", "--alpha", "2", "--iterations", "3")
    assert metrics(out)["mse"] == mse


def test_shipped_experiments_are_valid(root):
    """Every shipped experiment is valid for its runner: navigate-*.json for sil.navigate,
    sweep-*.json for sil.sweep (campaigns), the others for sil.track."""
    from sil import navigate, track
    from sil.sweep import spec
    files = sorted((root / "sil" / "experiments").glob("*.json"))
    assert any(not f.name.startswith("navigate-") for f in files)
    for f in files:
        if f.name.startswith("navigate-"):
            navigate.effective(json.loads(f.read_text()))
        elif f.name.startswith("sweep-"):
            assert spec.load(f)["points"]
        else:
            track.effective(track.load_experiment(f), {})


def test_unknown_experiment_key_is_an_error(bindir, root, tmp_path):
    exp = tmp_path / "exp.json"
    exp.write_text(json.dumps({"alpah": 0.5}))
    p = sil(bindir, root, tmp_path / "run", str(exp), check_rc=2)
    assert "unknown key 'alpah'" in p.stderr
    p = sil(bindir, root, tmp_path / "run", "--bogus", check_rc=2)


def test_invalid_parameter_rejected_before_the_loop(bindir, root, tmp_path):
    out = tmp_path / "run"
    p = sil(bindir, root, out, "--alpha", "-1", check_rc=2)
    assert "alpha" in p.stderr
    m = metrics(out)  # written for every run that started
    assert m["status"] == "bad_config" and m["mse"] == []


def test_node_help_and_version(bindir):
    p = subprocess.run([str(bindir / "navctl-node"), "--help"], capture_output=True, text=True)
    assert p.returncode == 0
    for opt in ("--law", "--alpha", "--eta", "--rho", "--lambda", "--mu", "--beta", "--phi1",
                "--eps", "--K", "--iterations", "--diverge-limit", "--lcm-url", "--log",
                "--resend-ms", "--timeout-ms", "--experiment-id", "--seq0", "--quiet", "--help",
                "--version"):
        assert opt in p.stdout, opt
    v = subprocess.run([str(bindir / "navctl-node"), "--version"], capture_output=True, text=True)
    assert v.returncode == 0 and v.stdout.startswith("navctl-node ")
    for bad in (["--alpha", "x"], ["--nope"], ["--K", "1"], ["--alpha", "-1"], ["--resend-ms", "0"]):
        p = subprocess.run([str(bindir / "navctl-node"), *bad], capture_output=True, text=True)
        assert p.returncode == 2, bad  # rejected before any LCM is opened


def test_sequence_wraps_through_the_sil(bindir, tmp_path):
    """The node's sequence numbers start just below 2^32 and wrap mid-run."""
    from sil import track
    exp = track.effective({}, {"K": 50, "iterations": 3})
    node = track.node_argv(bindir, exp, tmp_path, "w", lcm_bus.DEFAULT_URL) + ["--seq0", "4294967200"]
    plant = track.plant_argv(bindir, exp, tmp_path, "w", lcm_bus.DEFAULT_URL)
    spec = {"dir": str(tmp_path), "primary": "node", "procs": [
        {"name": "plant", "argv": plant, "stdout": str(tmp_path / "plant.out"),
         "stderr": str(tmp_path / "plant.err"), "ready_file": str(tmp_path / "plant.ready")},
        {"name": "node", "argv": node, "stdout": str(tmp_path / "node.out"),
         "stderr": str(tmp_path / "node.err")}]}
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    subprocess.run(netns.wrap([sys.executable, "-m", "sil.transport.lcm_bus", "launch",
                               str(tmp_path / "spec.json")]), env=netns.child_env(env_for(bindir)),
                   capture_output=True, text=True, timeout=60)
    assert json.loads((tmp_path / "exit.json").read_text()) == {"node": 0, "plant": 0}
    res = track.analyse(tmp_path, bindir, 50)
    rc, mse, _ = track_csv(bindir, tmp_path, "--K", "50", "--iterations", "3")
    assert res["mse"] == mse and res["node_mse_agrees"]


def test_malformed_messages_counted_and_ignored(bindir, tmp_path):
    """Garbage on the node's channels (wrong fingerprint, truncated, one byte too many) while a
    run goes on: counted as malformed, ignored; the results do not change."""
    from sil import track
    msgs = lcm_bus.types(bindir)
    good = msgs.tracker_state_t().encode()
    bad = [bytes(len(good)), good[:-3], good + b"\0"]  # zero fingerprint, truncated, too long
    hexes = ",".join(b.hex() for b in bad)
    exp = track.effective({}, {"iterations": 10})
    node = track.node_argv(bindir, exp, tmp_path, "m", lcm_bus.DEFAULT_URL)
    plant = track.plant_argv(bindir, exp, tmp_path, "m", lcm_bus.DEFAULT_URL)
    inj = [sys.executable, "-m", "sil.transport.lcm_bus", "inject"]
    spec = {"dir": str(tmp_path), "primary": "node", "procs": [
        {"name": "plant", "argv": plant, "stdout": str(tmp_path / "plant.out"),
         "stderr": str(tmp_path / "plant.err"), "ready_file": str(tmp_path / "plant.ready")},
        {"name": "inj1", "argv": inj + [lcm_bus.CH_TRACK_STATE, hexes, "30", "5"],
         "stdout": str(tmp_path / "inj1.out"), "stderr": str(tmp_path / "inj1.err")},
        {"name": "inj2", "argv": inj + [lcm_bus.CH_RUN_PLANT, hexes, "30", "5"],
         "stdout": str(tmp_path / "inj2.out"), "stderr": str(tmp_path / "inj2.err")},
        {"name": "node", "argv": node, "stdout": str(tmp_path / "node.out"),
         "stderr": str(tmp_path / "node.err")}]}
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    subprocess.run(netns.wrap([sys.executable, "-m", "sil.transport.lcm_bus", "launch",
                               str(tmp_path / "spec.json")]), env=netns.child_env(env_for(bindir)),
                   capture_output=True, text=True, timeout=60)
    rcs = json.loads((tmp_path / "exit.json").read_text())
    assert rcs["node"] == 0 and rcs["plant"] == 0, (tmp_path / "node.err").read_text()
    res = track.analyse(tmp_path, bindir, exp["K"])
    rc, mse, _ = track_csv(bindir, tmp_path, "--iterations", "10")
    assert res["mse"] == mse
    assert res["counters"]["malformed"] >= 10  # some arrived during the run (all are logged)
    import faultlib as fl  # ignored: no safe command, nothing lost (issue 6)
    c = fl.final_counters(tmp_path, bindir)
    assert c.exit_code == 0 and c.unexpected == 0 and c.timeouts == 0
    assert fl.safe_commands(tmp_path, bindir) == [] and fl.last_stop(tmp_path, bindir).code == 0
    fl.assert_log_complete(tmp_path, bindir, exp["K"])
