"""Tests of `python -m sil navigate-compare` (sil/navigate_compare.py): the late-run rule on
hand-made curves, the report's tables, bad options (exit 2), and a short real comparison (2 laps,
K = 50, one law) through the SIL: four controllers, every file written, the SISO x2 run equal
to the default navigation bit for bit and the MIMO runs not."""
import json
import math
import subprocess
import sys

import pytest

from sil import navigate
from sil import navigate_compare as nc


def test_boundedness_rule():
    flat = [0.05] * 10 + [1e-3] * 40
    b = nc.boundedness(flat, 11)
    assert b["bounded"] is True and b["drift"] == 1.0 and b["best_lap"] == 11
    assert abs(b["trend_per_10"] - 1.0) < 1e-9
    # a slow upward drift after the payload change: x3 from lap 20 to 50
    drift = [0.05] * 10 + [1e-3] * 10 + [1e-3 * 3 ** ((i - 20) / 30) for i in range(20, 50)]
    d = nc.boundedness(drift, 11)
    assert d["bounded"] is False and d["drift"] > 2.0 and d["trend_per_10"] > 1.1
    assert abs(d["trend_per_10"] - 3 ** (10 / 30)) < 1e-9
    # growth under the drift limit but with a steady trend is still unbounded
    slow = [1e-3] * 30 + [1e-3 * 1.15 ** ((i - 30) / 10) for i in range(30, 50)]
    assert nc.boundedness(slow, 11)["bounded"] is False
    # too short a run: no verdict
    assert nc.boundedness([1e-3] * 15, 11)["bounded"] is None


def test_trend_per_10():
    assert abs(nc.trend_per_10([10 ** (i / 10) for i in range(20)]) - 10.0) < 1e-9
    assert nc.trend_per_10([None, 0.0, 1.0]) is None


def _fake(laps=50):
    res = {"experiment": "navigate-U", "laps": laps, "K": 200, "q": 0.1, "payload_lap": 11,
           "laws": ["conventional"], "transport": "lcm", "rule": nc.BOUNDED_RULE, "controllers": {}}
    for slug, name, _ in nc.variants(0.1):
        grow = 1.05 if slug == "siso" else 1.0
        m = {"mse_x": [1e-3 * grow ** i for i in range(laps)], "mse_y": [2e-3] * laps,
             "max_abs_e_x": [0.1] * laps, "max_abs_e_y": [0.2] * laps, "status": "done",
             "exit_code": 0, "laps_done": laps, "laps_requested": laps, "min_clearance": 0.9,
             "node_mse_agrees": True, "wall_time_s": 1.0}
        res["controllers"][slug] = {"name": name, "controller": None,
                                    "laws": {"conventional": {"metrics": m, "summary": nc.summarize(m, 11)}}}
    return res


def test_report_lines():
    res = _fake()
    text = "\n".join(nc.report_lines(res))
    assert "SISO x2 against MIMO 2x2" in text and nc.BOUNDED_RULE in text
    rows = [ln for ln in text.splitlines() if ln.startswith("| SISO x2 | conventional")]
    assert len(rows) == 1 and rows[0].endswith("| **no** |")
    assert text.count("| yes |") == 3
    assert "| lap 50 |" in text


def test_plots(tmp_path):
    from sil.report import plots_nav
    res = _fake()
    for what in ("mse", "max"):
        p = plots_nav.compare_per_lap(res, what, tmp_path / f"{what}.png")
        assert p.is_file() and p.stat().st_size > 1000


@pytest.mark.parametrize("args,text", [
    (["--laps", "10"], "laps: at least 20"), (["--q", "0"], "q: invalid parameter q"),
    (["--q", "0.3"], "q: invalid parameter q"), (["--laws", "bogus"], "laws"),
])
def test_bad_options(tmp_path, bindir, args, text):
    p = subprocess.run([sys.executable, "-m", "sil", "navigate-compare", "--bin", str(bindir),
                        "--out", str(tmp_path / "out"), *args], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 2 and text in p.stderr, p.stderr
    assert not (tmp_path / "out").exists()


def test_experiment_with_a_controller_refused(tmp_path, bindir):
    raw = json.loads(navigate.DEFAULT_EXPERIMENT.read_text())
    raw["form"] = "mimo"
    path = tmp_path / "e.json"
    path.write_text(json.dumps(raw))
    p = subprocess.run([sys.executable, "-m", "sil", "navigate-compare", str(path), "--bin",
                        str(bindir)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "form:" in p.stderr


@pytest.mark.usefixtures("need_netns")
def test_short_comparison(tmp_path, bindir):
    raw = json.loads(navigate.DEFAULT_EXPERIMENT.read_text())
    raw.update(laps=3, K=50, laws=["conventional"])
    res = nc.run(raw, tmp_path, bindir, q=0.1, log=lambda *_: None)
    assert list(res["controllers"]) == ["siso", "siso-q", "mimo", "mimo-q"]
    for slug, c in res["controllers"].items():
        d = c["laws"]["conventional"]
        assert d["summary"]["status"] == "done" and d["summary"]["node_mse_agrees"] is True, slug
        assert len(d["metrics"]["mse_x"]) == 3
        assert d["summary"]["bounded"] is None  # 3 laps: no late-run verdict
    for f in ("compare.md", "compare.csv", "compare.json", "nav-compare-mse.png", "nav-compare-max.png"):
        assert (tmp_path / f).is_file(), f
    rows = (tmp_path / "compare.csv").read_text().splitlines()
    assert len(rows) == 1 + 4 * 3
    # the SISO x2 run is the default navigation (same experiment id, same bits)
    ref = navigate.run_experiment(navigate.effective(dict(raw)), tmp_path / "ref", bindir)["laws"]["conventional"]
    siso = res["controllers"]["siso"]["laws"]["conventional"]["metrics"]
    mimo = res["controllers"]["mimo"]["laws"]["conventional"]["metrics"]
    assert [v.hex() for v in siso["mse_x"]] == [v.hex() for v in ref["mse_x"]]
    assert [v.hex() for v in mimo["mse_x"]] != [v.hex() for v in ref["mse_x"]]
    # the filter acts from lap 3 on
    sq = res["controllers"]["siso-q"]["laws"]["conventional"]["metrics"]
    assert sq["mse_x"][:2] == siso["mse_x"][:2] and sq["mse_x"][2] != siso["mse_x"][2]
    assert not any(math.isnan(v) for v in sq["mse_x"])
