"""The report generator's verdicts on fixed inputs, and a short reproduction end to end."""
import math
import subprocess
import sys

import pytest

from sil.report import paper as report


def test_value_verdicts():
    assert report.verdict_value(0.0217, 0.025) == "agrees"          # 13 % off
    assert report.verdict_value(0.0149, 0.015) == "agrees"
    assert report.verdict_value(0.0138, 0.008) == "disagrees"       # 72 % off
    assert report.verdict_value(0.0201, 0.025) == "agrees"          # 19.6 %: inside
    assert report.verdict_value(0.0199, 0.025) == "disagrees"       # 20.4 %: outside
    assert report.verdict_value(None, 0.025) == "not comparable"
    assert report.verdict_value(math.nan, 0.025) == "not comparable"


def test_direction_verdicts():
    assert report.verdict_direction((69, 37), (27, 11)) == "agrees"          # both decrease
    assert report.verdict_direction((14.3, 15.5), (24.2, 20.6)) == "disagrees"
    assert report.verdict_direction((1.0, 1.0), (0.4, 0.6)) == "disagrees"   # no change
    assert report.verdict_direction((None, 6.2), (None, 6.17)) == "not comparable"
    assert report.verdict_direction((3.8, 3.9), (None, 6.17)) == "not comparable"


def _plan(status, **kw):
    base = {"status": status, "iterations": 10, "length": 1.0, "min_dist": 0.5, "turns": 3,
            "Q": 0.1, "n_vt": 1, "path": [[0, 0], [1, 1]], "vt_steps": [1]}
    base.update(kw)
    return base


def test_unreached_plan_is_not_comparable_and_never_a_success():
    plans = {("concave", "conv_vt"): _plan("reached", turns=30),
             ("concave", "exp_vt"): _plan("max_steps", turns=5)}
    rows = [r for r in report.planning_rows(plans) if r["case"] == "concave"]
    assert {r["verdict"] for r in rows} == {"not comparable"}
    text = report.build_report({"transport": "test", "tracking": {}, "plans": plans})
    assert "max_steps" in text


def test_table1_rows_and_summary():
    mse = {"conventional": [0.0217] * 9 + [0.0217] + [0.0149] * 5 + [0.1] * 80,
           "exponential": [0.01] * 95}
    rows = report.tracking_rows(mse)
    got = {(r["law"], r["n"]): r["verdict"] for r in rows}
    assert got[("conventional", 10)] == "agrees"
    assert got[("conventional", 15)] == "agrees"
    assert got[("conventional", 55)] == "disagrees"
    assert got[("exponential", 10)] == "disagrees"
    text = report.build_report({"transport": "lcm", "tracking": {1.0: mse}, "plans": {}})
    assert "Produced through: **lcm**" in text
    assert "| conventional | 10 | 0.025 | 0.0217 | agrees |" in text


@pytest.mark.parametrize("transport", ["lcm", "inproc"])
def test_quick_reproduction_writes_every_file(tmp_path, root, bindir, transport):
    out = tmp_path / "rep"
    env = {"NAVCTL_BIN": str(bindir), "PATH": "/usr/sbin:/usr/bin:/sbin:/bin"}
    p = subprocess.run([sys.executable, "-m", "sil", "reproduce", "--quick", "--transport", transport,
                        "--out", str(out)], cwd=root, capture_output=True, text=True, timeout=900, env=env)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    assert p.stdout.strip().splitlines()[-1] == str(out)
    text = (out / "report.md").read_text()
    for name in ["mse.png", "tracking-conventional.png", "tracking-exponential.png"] + \
            [f"path-{s}.png" for s in ("concave", "I", "L", "U", "3D-1", "3D-2", "3D-3")] + \
            [f"turning-{s}.png" for s in ("concave", "I", "L", "U", "3D-1", "3D-2", "3D-3")]:
        assert (out / name).stat().st_size > 1000, name
        assert f"]({name})" in text, name
    for law in ("conventional", "exponential"):
        assert (out / f"track-{law}-alpha1" / "metrics.json").exists()
    for s in ("concave", "3D-1"):
        for m in ("traditional", "gnron", "conv_vt", "exp_vt"):
            assert (out / f"plan-{s}-{m}" / "metrics.json").exists()
    assert "## Summary" in text
    assert f"Produced through: **{transport}" in text
    # the navigation's controllers compared (issue 19), 20 laps in --quick
    assert "## Navigation: SISO x2 against MIMO 2x2" in text and "| MIMO 2x2 + Q (q 0.1) |" in text
    for name in ("nav-compare-mse.png", "nav-compare-max.png"):
        assert (out / "navigate-compare" / name).stat().st_size > 1000, name
        assert f"](navigate-compare/{name})" in text, name
    if transport == "lcm":  # run folders of the SIL: the node's own log in each
        assert (out / "track-exponential-alpha1" / "node.lcmlog").stat().st_size > 0
        assert (out / "plan-U-exp_vt" / "node.lcmlog").stat().st_size > 0
