"""SIL tests of the navigation with the MFAC family's controller (issue 19 item 4):
`python -m sil navigate --form mimo` (one 2 x 2 MIMO CFDL controller for both axes), with and
without the ILC Q-filter, over LCM in private namespaces: it runs to the end, gives the same bits
run after run, the m = 1 and pfdl L = 1 reductions of SPEC 6.8 give the default navigation's bits,
the Q-filter path is taken, bad values exit 2 naming the parameter, and the default (cfdl)
experiment is unchanged (its id, the node's argv, its files)."""
import json
import subprocess
import sys

import pytest

from sil import navigate

LAW = "exponential"
LAPS = 3


def exp_of(**changes) -> dict:
    raw = json.loads(navigate.DEFAULT_EXPERIMENT.read_text())
    raw.update(laps=LAPS, laws=[LAW], K=100)
    raw.update(changes)
    return navigate.effective(raw)


def hexes(values) -> list:
    return [None if v is None else float(v).hex() for v in values]


def per_lap(r: dict) -> dict:
    return {k: hexes(r[k]) for k in ("mse_x", "mse_y", "max_abs_e_x", "max_abs_e_y")}


@pytest.fixture(scope="module")
def runs(tmp_path_factory, bindir):
    """The default (cfdl) run and the MIMO 2 x 2 run (q = 0), one law, LAPS laps."""
    out = {}
    for name, exp in (("cfdl", exp_of()), ("mimo", exp_of(form="mimo"))):
        d = tmp_path_factory.mktemp(f"nav-{name}")
        out[name] = (d, navigate.run_experiment(exp, d, bindir)["laws"][LAW])
    return out


@pytest.mark.usefixtures("need_netns")
def test_mimo_runs_to_the_end(runs):
    d, r = runs["mimo"]
    assert r["status"] == "done" and r["exit_code"] == 0, r.get("error")
    assert r["laps_done"] == LAPS and r["node_mse_agrees"] is True
    assert r["controller"] == {"form": "mimo", "q": 0.0, "m": 2}
    assert r["collision_laps"] == [] and r["min_clearance"] > r["margin"]
    for axis in ("mse_x", "mse_y"):
        assert r[axis][-1] < 0.5 * r[axis][0], (axis, r[axis])
    # one 2 x 2 controller is not the two SISO channels: the axes are coupled
    _, s = runs["cfdl"]
    assert hexes(r["mse_x"]) != hexes(s["mse_x"])
    node_out = (d / LAW / "node.out").read_text()
    assert "controller form mimo m 2 q 0 controllers 1" in node_out
    assert "controller MIMO 2x2" in (d / "summary.txt").read_text()


@pytest.mark.usefixtures("need_netns")
def test_mimo_deterministic(runs, tmp_path, bindir):
    _, a = runs["mimo"]
    b = navigate.run_experiment(exp_of(form="mimo"), tmp_path, bindir)["laws"][LAW]
    assert b["status"] == "done"
    assert per_lap(a) == per_lap(b)
    assert a["trajectories"] == b["trajectories"]
    assert a["experiment_id"] == b["experiment_id"]


@pytest.mark.usefixtures("need_netns")
@pytest.mark.parametrize("changes", [{"form": "mimo", "m": 1}, {"q": 0.0}],
                         ids=["mimo-m1", "cfdl-q0"])
def test_reductions_give_the_default_bits(runs, tmp_path, bindir, changes):
    """SPEC 6.8: mimo m = 1 (one 1 x 1 per axis, R3) and cfdl with q = 0 (pfdl L = 1, R1 + R4)
    drive the default navigation's bits: every lap's metrics and every trajectory point."""
    _, ref = runs["cfdl"]
    exp = exp_of(**changes)
    assert exp["controller"]["form"] in ("mimo", "pfdl")
    r = navigate.run_experiment(exp, tmp_path, bindir)["laws"][LAW]
    assert r["status"] == "done", r.get("error")
    assert per_lap(r) == per_lap(ref)
    assert r["trajectories"] == ref["trajectories"]
    assert r["experiment_id"] != ref["experiment_id"]  # another experiment, the same bits


@pytest.mark.usefixtures("need_netns")
def test_qfilter_path(runs, tmp_path, bindir):
    """q = 0.1: laps 1 and 2 are the unfiltered laps bit for bit (lap 1's feedforward is 0),
    lap 3 applies the filtered feedforward and differs; the run ends every lap."""
    _, a = runs["mimo"]
    b = navigate.run_experiment(exp_of(form="mimo", q=0.1), tmp_path, bindir)["laws"][LAW]
    assert b["status"] == "done" and b["node_mse_agrees"] is True, b.get("error")
    assert b["controller"]["q"] == 0.1
    pa, pb = per_lap(a), per_lap(b)
    for k in pa:
        assert pa[k][:2] == pb[k][:2], k
    assert pa["mse_x"][2] != pb["mse_x"][2]


def test_default_experiment_unchanged(tmp_path, bindir):
    """The default (form cfdl, no q) keeps its experiment id, its node argv (no family option)
    and its config: the ids are those of the first release."""
    exp = navigate.effective(json.loads(navigate.DEFAULT_EXPERIMENT.read_text()))
    assert "controller" not in exp
    scn, _ = navigate.load_scenario(exp)
    assert navigate.experiment_id(exp, scn, "conventional") == "1b86e9bb7951f1c3"
    assert navigate.experiment_id(exp, scn, "exponential") == "468eebc72bba294e"
    argv, _, _ = navigate.law_setup(exp, scn, "conventional", tmp_path, bindir, [])
    assert not any(a in argv for a in navigate.FAMILY_OPTS.values()) and "--form" not in argv
    same = navigate.effective(dict(json.loads(navigate.DEFAULT_EXPERIMENT.read_text()), form="cfdl"))
    assert same == exp
    # the family's options reach the node
    mimo = exp_of(form="mimo", q=0.05, Phi1=[0.4, 0.0, 0.0, 0.4], phi_max=2)
    argv, _, _ = navigate.law_setup(mimo, scn, LAW, tmp_path, bindir, [])
    i = argv.index("--form")
    assert argv[i:] == ["--form", "mimo", "--m", "2", "--Phi1", "0.4,0.0,0.0,0.4",
                        "--phi-max", "2.0", "--q", "0.05"]


BAD = [  # (experiment changes, the parameter the message names)
    ({"form": "bogus"}, "form"), ({"form": "mimo", "m": 3}, "m"), ({"form": "mimo", "m": 0}, "m"),
    ({"form": "mimo", "q": 0.3}, "q"), ({"q": -0.1}, "q"), ({"q": "x"}, "q"),
    ({"form": "mimo", "Phi1": [1, 0, 0]}, "Phi1"), ({"form": "mimo", "Phi1": [0, 0, 0, 1]}, "Phi1"),
    ({"form": "mimo", "phi_max": 0.005}, "phi_max"), ({"Phi1": [1, 0, 0, 1]}, "Phi1"),
    ({"form": "pfdl", "L": 9}, "L"), ({"form": "pfdl", "L": 2, "rho_vec": [1]}, "rho_vec"),
    ({"form": "ffdl", "Ly": 1, "Lu": 1, "phi_init": [1, 0]}, "phi_init"),
    ({"form": "mimo", "L": 2}, "L"), ({"form": "pfdl", "m": 2}, "m"),
]


@pytest.mark.parametrize("changes,param", BAD, ids=[f"{p}-{i}" for i, (_, p) in enumerate(BAD)])
def test_bad_values_name_the_parameter(tmp_path, bindir, changes, param):
    with pytest.raises(navigate.NavError, match=rf"^{param}: invalid parameter {param}\b"):
        exp_of(**changes)
    # the same through the command line (an experiment file), exit 2 before anything runs
    raw = json.loads(navigate.DEFAULT_EXPERIMENT.read_text())
    raw.update(changes)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(raw))
    p = subprocess.run([sys.executable, "-m", "sil", "navigate", str(path), "--bin", str(bindir),
                        "--out", str(tmp_path / "out")], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, p.stderr
    assert f"invalid parameter {param}" in p.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("args,param", [
    (["--form", "mimo", "--m", "3"], "m"), (["--q", "0.5"], "q"), (["--form", "mimo", "--Phi1", "1,0,0"], "Phi1"),
    (["--form", "cfdl", "--phi-max", "1"], "phi_max"), (["--form", "mimo", "--q", "nan"], "q"),
    (["--form", "mimo", "--Phi1", "1,x,0,1"], "Phi1"), (["--form", "ffdl", "--Lu", "5"], "Lu"),
])
def test_bad_options_exit_2(tmp_path, bindir, args, param):
    """`python -m sil navigate` options, and the node's own (navctl-node --mode navigate) checks
    before the task is read: exit 2 naming the parameter."""
    p = subprocess.run([sys.executable, "-m", "sil", "navigate", "--bin", str(bindir),
                        "--out", str(tmp_path / "out"), *args], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and f"invalid parameter {param}" in p.stderr, p.stderr
    node = subprocess.run([str(bindir / "navctl-node"), "--mode", "navigate", *args, "--task",
                           str(tmp_path / "none.json"), "--method", "exp_vt"],
                          capture_output=True, text=True, timeout=30)
    assert node.returncode == 2 and f"invalid parameter {param}" in node.stderr, node.stderr
    assert "cannot read" not in node.stderr  # the controller's values are checked first
