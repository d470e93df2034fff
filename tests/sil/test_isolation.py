"""Isolation under load (issue 18): 8 SIL tracking runs at once over LCM, each in its own
private network namespace (`python -m sil track` processes in parallel), give results bit for
bit identical to the same runs one at a time: the per-iteration MSE and max |e| (as hex floats)
and the node's counters apart from re-sends (which depend on timing by design: a re-send and
its duplicate answer are taken out of tx and rx)."""
import json
import subprocess
import sys

import pytest

from faultlib import env_for

RUNS = [("conventional", a) for a in (0.5, 1.0, 2.0, 3.0)] + \
       [("exponential", a) for a in (0.5, 1.0, 2.0, 3.0)]


@pytest.fixture
def netns_ok():
    from conftest import need_private_netns
    need_private_netns()


def start(root, bindir, out, law, alpha):
    return subprocess.Popen([sys.executable, "-m", "sil", "track", "--law", law, "--alpha",
                             repr(alpha), "--K", "500", "--iterations", "3", "--out", str(out),
                             "--quiet"], cwd=root, env=env_for(bindir),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def result(out) -> dict:
    m = json.loads((out / "metrics.json").read_text())
    assert m["exit_code"] == 0 and m["iterations_done"] == 3, m
    c = dict(m["counters"])
    # a re-send (after --resend-ms without an answer: timing, by design) is one more tx, and
    # its second answer one more rx, counted as a duplicate (or as stale when it comes after
    # the next step began); everything else must be equal
    extra = c["duplicates"] + c["stale"]
    assert extra <= c["resends"], c
    counters = {k: v for k, v in c.items() if k not in ("resends", "duplicates", "stale")}
    counters["tx"] -= c["resends"]
    counters["rx"] -= extra
    return {"mse": [float(x).hex() for x in m["mse"]],
            "max_abs_e": [float(x).hex() for x in m["max_abs_e"]],
            "counters": counters, "node_mse_agrees": m["node_mse_agrees"],
            "config_hash": m["config_hash"]}


def test_eight_runs_at_once_match_the_runs_one_at_a_time(bindir, root, tmp_path, netns_ok):
    alone = {}
    for law, alpha in RUNS:
        out = tmp_path / f"alone-{law}-{alpha}"
        p = start(root, bindir, out, law, alpha)
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err[-2000:]
        alone[(law, alpha)] = result(out)
    procs = {(law, alpha): start(root, bindir, tmp_path / f"together-{law}-{alpha}", law, alpha)
             for law, alpha in RUNS}
    for key, p in procs.items():
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, (key, err[-2000:])
    for law, alpha in RUNS:
        together = result(tmp_path / f"together-{law}-{alpha}")
        assert together == alone[(law, alpha)], (law, alpha)
    # the runs differ from each other (each one's own result, not a shared one)
    assert len({json.dumps(r["mse"]) for r in alone.values()}) == len(RUNS)
