"""SIL tests of the navigation mode (issue 11): `python -m sil navigate` with navctl-node
--mode navigate and the mecanum plant over LCM in private namespaces. Learning on the default
experiment for both laws, no collision on the public 2D scenarios, the safety stop on a
scenario built to violate the margin, determinism (two runs, identical bits), the report
section, bad experiments."""
import json
import math
import subprocess
import sys

import pytest

from sil import navigate
from sil.plants import mecanum
from sil.report.nav import build_nav_section, verdict

SCENARIOS_2D = ("concave", "I", "L", "U")


pytestmark = pytest.mark.usefixtures("need_netns")  # tests/conftest.py


def default_exp(**changes) -> dict:
    raw = json.loads(navigate.DEFAULT_EXPERIMENT.read_text())
    raw.update(changes)
    return navigate.effective(raw)


@pytest.fixture(scope="module")
def default_run(tmp_path_factory, bindir):
    out = tmp_path_factory.mktemp("nav-default")
    return out, navigate.run_experiment(default_exp(), out, bindir)


def test_default_learns_both_laws(default_run):
    out, m = default_run
    assert m["status"] == "done"
    for law in ("conventional", "exponential"):
        r = m["laws"][law]
        assert r["status"] == "done" and r["exit_code"] == 0, r.get("error")
        assert r["laps_done"] == 20
        for axis in ("mse_x", "mse_y"):
            assert r[axis][9] <= 0.1 * r[axis][0], (law, axis, r[axis][0], r[axis][9])
        assert r["node_mse_agrees"] is True
        assert r["min_clearance"] > r["margin"]
        assert r["collision_laps"] == []
        assert r["plan"]["status"] == "reached"
        for name in ("node.lcmlog", "plant.lcmlog", "metrics.json", "task.json"):
            assert (out / law / name).is_file()
    assert (out / "metrics.json").is_file() and (out / "summary.txt").is_file()


def test_report_section(default_run):
    _, m = default_run
    text = "\n".join(build_nav_section(m))
    assert "## Navigation" in text and "| conventional | done |" in text
    assert verdict(m["laws"]["exponential"]) == "learns"
    bad = dict(m["laws"]["conventional"], status="collision")
    assert verdict(bad).startswith("FAILED")
    assert "**Failure**" in "\n".join(build_nav_section({"laws": {"conventional": bad}}))


@pytest.mark.parametrize("scenario", SCENARIOS_2D)
def test_no_collision_public_2d(tmp_path, bindir, scenario):
    exp = default_exp(scenario=scenario, laps=3, laws=["exponential"])
    m = navigate.run_experiment(exp, tmp_path, bindir)
    r = m["laws"]["exponential"]
    assert r["status"] == "done", r.get("error")
    assert r["collision_laps"] == [] and r["min_clearance"] > 0.1
    assert all(c > 0.1 for c in r["min_clearance_per_lap"])


def test_safety_stop(tmp_path, bindir):
    """A path that passes ~0.37 m from an obstacle, with a 0.5 m margin: the first lap stops."""
    scn = {"name": "tight", "dim": 2, "start": [4, 4], "goal": [10, 10], "points": [[7.3, 6.8]],
           "planner": {"kappa": 15, "beta": 0.05, "Po": 0.6, "step": 0.2, "J": 600, "alpha": 0.3}}
    path = tmp_path / "tight.json"
    path.write_text(json.dumps(scn))
    exp = default_exp(scenario=str(path), laps=3, margin=0.5, laws=["conventional"])
    m = navigate.run_experiment(exp, tmp_path / "run", bindir)
    r = m["laws"]["conventional"]
    assert m["status"] == "safety_stop" and r["exit_code"] == 7 and r["safety_stop"]
    assert r["laps"][0]["status"] == "safety_stop"
    assert r["laps"][0]["min_clearance"] < 0.5
    assert r["safe_commands"] and r["safe_commands"][0]["status"] == 1
    assert r["laps_done"] == 0


def test_deterministic(tmp_path, bindir):
    exp = default_exp(laps=4)
    a = navigate.run_experiment(exp, tmp_path / "a", bindir)
    b = navigate.run_experiment(exp, tmp_path / "b", bindir)
    for law in ("conventional", "exponential"):
        ra, rb = a["laws"][law], b["laws"][law]
        for key in ("mse_x", "mse_y", "max_abs_e_x", "max_abs_e_y", "min_clearance_per_lap"):
            assert [float(v).hex() for v in ra[key]] == [float(v).hex() for v in rb[key]]
        assert ra["trajectories"] == rb["trajectories"]
        assert ra["plan"]["path"] == rb["plan"]["path"]


def test_plant_model_deterministic_and_documented():
    p = mecanum.plant_params({})
    assert p == mecanum.DEFAULTS
    runs = []
    for _ in range(2):
        r = mecanum.Mecanum(p, [4.0, 4.0])
        for k in range(50):
            r.step([4.0 + 0.02 * k, 4.0 - 0.01 * k])
        runs.append((r.x, r.v))
    assert runs[0] == runs[1]
    # dead zone + stiction: a tiny setpoint offset does not move the robot
    r = mecanum.Mecanum(p, [0.0, 0.0])
    r.step([0.01, 0.0])
    assert r.x == [0.0, 0.0]
    # the payload arrives from payload_lap on
    r.reset(p["payload_lap"])
    assert r.mass() == p["m0"] + p["dm"]
    with pytest.raises(ValueError):
        mecanum.plant_params({"nope": 1})


def test_bad_experiment(tmp_path, bindir):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"lapz": 3}))
    p = subprocess.run([sys.executable, "-m", "sil", "navigate", str(bad), "--bin", str(bindir)],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "lapz" in p.stderr
    with pytest.raises(navigate.NavError):
        navigate.effective({"plant": {"kp": -1}})
    with pytest.raises(navigate.NavError):
        navigate.effective({"laws": ["fuzzy"]})


def test_cli_run_and_node_options(tmp_path, bindir):
    p = subprocess.run([sys.executable, "-m", "sil", "navigate", "--laps", "2", "--out",
                        str(tmp_path / "cli"), "--bin", str(bindir), "--quiet"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.count("status done") == 2
    m = json.loads((tmp_path / "cli" / "metrics.json").read_text())
    assert m["laws"]["exponential"]["laps_done"] == 2
    node = str(bindir / "navctl-node")
    h = subprocess.run([node, "--mode", "navigate", "--help"], capture_output=True, text=True)
    assert h.returncode == 0 and "--u-max" in h.stdout and "7 safety stop" in h.stdout
    task = tmp_path / "cli" / "exponential" / "task.json"
    for bad in (["--laps", "0"], ["--u-max", "-1"], ["--margin", "nan"], ["--profile", "x"],
                ["--bogus", "1"]):
        r = subprocess.run([node, "--mode", "navigate", "--task", str(task), "--method", "exp_vt"] + bad,
                           capture_output=True, text=True)
        assert r.returncode == 2, (bad, r.stderr)


# ------------------------------------------------------------------ the C twin of the plant
NAV_KEYS = ("mse_x", "mse_y", "max_abs_e_x", "max_abs_e_y", "min_clearance_per_lap")


def nav_replies(log):
    """(channel, bytes) of every message the plant sent (its own event log), in order; a
    re-sent reply counted once."""
    import lcm
    out = []
    for ev in lcm.EventLog(str(log), "r"):
        if ev.channel in ("NAVCTL_RUN_PLANT", "NAVCTL_PLAN_STATE", "NAVCTL_NAV_STATE"):
            msg = (ev.channel, bytes(ev.data))
            if not out or out[-1] != msg:
                out.append(msg)
    return out


def same_bits(rp, rc, dp, dc):
    assert rc["plant_impl"] == "c" and rp["plant_impl"] == "python"
    for key in ("status", "exit_code", "plant_exit_code", "laps_done", "collision_laps",
                "safety_stop", "node_mse_agrees", "experiment_id", "safe_commands"):
        assert rc[key] == rp[key], key
    def hexes(xs):  # (None: a lap that did not complete)
        return [None if v is None else float(v).hex() for v in xs]
    for key in NAV_KEYS:
        assert hexes(rc[key]) == hexes(rp[key]), key
    assert hexes([rc["min_clearance"]]) == hexes([rp["min_clearance"]])
    assert rc["trajectories"] == rp["trajectories"] and rc["plan"] == rp["plan"]
    py, c = nav_replies(dp / "plant.lcmlog"), nav_replies(dc / "plant.lcmlog")
    assert len(c) == len(py) > 10
    assert c == py  # every ACK and state of both phases, byte for byte


def test_c_plant_same_bits_as_python_plant(default_run, tmp_path, bindir):
    """--plant-impl c (navctl-mecanum-plant): the default experiment (both laws, 20 laps) with
    the same laps, trajectories, plan and reply bytes as with the Python plant."""
    out, m = default_run
    mc = navigate.run_experiment(default_exp(plant_impl="c"), tmp_path, bindir)
    assert mc["status"] == m["status"] == "done"
    for law in ("conventional", "exponential"):
        same_bits(m["laws"][law], mc["laws"][law], out / law, tmp_path / law)


def test_c_plant_safety_stop_same_bits(tmp_path, bindir):
    """The safety stop (safe commands: the plant brakes) with the C twin as with the Python plant."""
    scn = {"name": "tight", "dim": 2, "start": [4, 4], "goal": [10, 10], "points": [[7.3, 6.8]],
           "planner": {"kappa": 15, "beta": 0.05, "Po": 0.6, "step": 0.2, "J": 600, "alpha": 0.3}}
    path = tmp_path / "tight.json"
    path.write_text(json.dumps(scn))
    runs = {}
    for impl in ("python", "c"):
        exp = default_exp(scenario=str(path), laps=3, margin=0.5, laws=["conventional"],
                          plant_impl=impl, plant={"n_sub": 10, "Fc": 3.5})
        runs[impl] = navigate.run_experiment(exp, tmp_path / impl, bindir)["laws"]["conventional"]
    assert runs["c"]["exit_code"] == 7
    same_bits(runs["python"], runs["c"], tmp_path / "python" / "conventional",
              tmp_path / "c" / "conventional")


def test_plant_impl_refused(tmp_path, bindir):
    with pytest.raises(navigate.NavError, match="plant_impl"):
        default_exp(plant_impl="fortran")
    p = subprocess.run([sys.executable, "-m", "sil", "navigate", "--plant-impl", "fortran",
                        "--out", str(tmp_path / "x")], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "--plant-impl" in p.stderr
