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
