"""Replay (issue 6, item 5): tools/replay.py feeds the plant messages of a recorded node.lcmlog
to a fresh node in a private namespace; its commands reproduce bit for bit, for a normal run
and for a run that ended on a fault; a changed configuration is caught."""
import json
import shutil
import subprocess
import sys

import pytest

from sil import track

import faultlib as fl


pytestmark = pytest.mark.usefixtures("need_netns")  # tests/conftest.py


def replay(bindir, root, run_dir, out):
    return subprocess.run([sys.executable, "-m", "tools.replay", str(run_dir), "--out", str(out)],
                          cwd=root, env=fl.env_for(bindir), capture_output=True, text=True,
                          timeout=120)


@pytest.fixture(scope="module")
def recorded(bindir, tmp_path_factory):
    d = tmp_path_factory.mktemp("replay")
    m = track.run_experiment(track.effective({}, {"K": 100, "iterations": 4, "law": "exponential"}),
                             d / "run", bindir)
    assert m["exit_code"] == 0
    return d / "run"


def test_replay_reproduces_commands_bit_for_bit(bindir, root, recorded, tmp_path):
    p = replay(bindir, root, recorded, tmp_path / "rep")
    assert p.returncode == 0, (p.stdout, p.stderr)
    assert "reproduced: 410 requests bit for bit" in p.stdout  # START, 4 x (BEGIN, 100, END), STOP
    # the fresh node computed the same per-iteration metrics from the replayed states
    assert track.analyse(tmp_path / "rep", bindir, 100)["mse"] == \
        json.loads((recorded / "metrics.json").read_text())["mse"]


def test_replay_of_a_fault_reproduces_the_safe_command(bindir, root, tmp_path):
    """A run that diverged (|y| > 0.3): the replayed node sends the same safe command and STOP(3)."""
    run = tmp_path / "run"
    m = track.run_experiment(track.effective({}, {"K": 100, "iterations": 2, "diverge_limit": 0.3}),
                             run, bindir)
    assert m["exit_code"] == 3 and m["safe_commands"]
    p = replay(bindir, root, run, tmp_path / "rep")
    assert p.returncode == 0, (p.stdout, p.stderr)
    assert "exit code 3" in p.stdout
    assert [(s.k, s.u, s.status) for s in fl.safe_commands(tmp_path / "rep", bindir)] == \
        [(s["k"], s["u"], s["status"]) for s in m["safe_commands"]]


def test_replay_detects_a_different_node(bindir, root, recorded, tmp_path):
    """The same recording replayed with another alpha: the first differing command is shown."""
    run = tmp_path / "changed"
    shutil.copytree(recorded, run)
    cfg = json.loads((run / "config.json").read_text())
    cfg["alpha"] = 0.5
    (run / "config.json").write_text(json.dumps(cfg))
    p = replay(bindir, root, run, tmp_path / "rep")
    assert p.returncode == 1, (p.stdout, p.stderr)
    assert "DIFFERS" in p.stdout and "first difference at request" in p.stdout
    assert "NAVCTL_TRACK_CMD" in p.stdout


def test_replay_refuses_a_folder_that_is_not_a_run(bindir, root, tmp_path):
    p = replay(bindir, root, tmp_path, tmp_path / "rep")
    assert p.returncode == 2 and "not a run folder" in p.stderr
