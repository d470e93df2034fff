"""A slice of `make soak` (tools/soak.py): 2000 lockstep steps over LCM; the report has its
samples, windows and checks, and the checks hold."""
import json
import subprocess
import sys

import pytest

from faultlib import env_for

pytestmark = pytest.mark.usefixtures("need_netns")  # tests/conftest.py


def test_soak_slice(bindir, root, tmp_path):
    p = subprocess.run([sys.executable, "-m", "tools.soak", "--steps", "2000", "--K", "100",
                        "--windows", "4", "--sample-s", "0.05", "--out", str(tmp_path),
                        "--p99-ratio", "1e9"],  # (timing is a figure, never a test)
                       cwd=root, env=env_for(bindir), capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, (p.stdout, p.stderr)
    r = json.loads((tmp_path / "soak.json").read_text())
    assert r["steps"] == 2000 and r["exit_code"] == 0
    assert len(r["windows"]) == 4 and all(w["p99_us"] >= w["p50_us"] > 0 for w in r["windows"])
    assert r["windows"][-1]["counters"]["timeouts"] == 0
    assert all(r["checks"].values()), r["checks"]


def test_soak_slice_real_time(bindir, root, tmp_path):
    """The soak in real-time mode (--period-us): the node's real-time report is in soak.json,
    every period accounted for, memory flat."""
    p = subprocess.run([sys.executable, "-m", "tools.soak", "--steps", "1000", "--K", "100",
                        "--windows", "2", "--sample-s", "0.05", "--period-us", "1000",
                        "--out", str(tmp_path), "--p99-ratio", "1e9"],
                       cwd=root, env=env_for(bindir), capture_output=True, text=True, timeout=300)
    assert p.returncode in (0, 1), (p.stdout, p.stderr)  # 1: a timing check on a loaded machine
    r = json.loads((tmp_path / "soak.json").read_text())
    assert r["steps"] == 1000 and r["exit_code"] == 0 and r["period_us"] == 1000
    rt = r["realtime"]
    assert rt["period_us"] == 1000 and rt["computed"] >= 1000 and rt["periods"] >= rt["computed"]
    assert r["checks"]["completed"] and r["checks"]["rss_flat"], r["checks"]
    assert "real time:" in p.stdout
