"""Realism options of the robot (planning) and mecanum (navigation) plants (issue 21): seeded,
off by default, the same names as the tracking plant's (seed, noise_sigma, disturbance_sigma,
y0_sigma; no a(k) in these plants). The robot plant's C twin is sil/sim/plan_run.c
(navctl.Planner.plan): the same bits in process, through the Python robot plant driven in
process, and through the SIL over LCM (`python -m sil plan`); the mecanum plant's draws are
pinned against the generator streams (sil/plants/rng.py) by hand."""
import json
import subprocess
import sys

import pytest

import navctl
from sil import navigate, plan
from sil.plants import rng
from sil.plants.mecanum import MecanumPhysics, plant_params
from sil.plants.robot import Robot, RobotPhysics

ON = {"seed": 11, "noise_sigma": 0.01, "disturbance_sigma": 0.02, "y0_sigma": 0.05}
CASES = [("U", "exp_vt"), ("concave", "conv_vt"), ("3D-1", "exp_vt")]


class _Clock:
    t_us, step_us, first_sample = 0, 1000, True

    def tick(self):
        if self.first_sample:
            self.first_sample = False
        else:
            self.t_us += self.step_us


def _hexes(path):
    return [[float(v).hex() for v in p] for p in path]


def _drive_robot(name, method, opts):
    """The Python robot plant (sil/plants/robot.py RobotPhysics) answering the planner
    (navctl.PlannerSession) in process, as the node does over a bus: the planner gets the
    measured position and the sources the plant sensed; returns (path of measured positions,
    status)."""
    path = plan.scenario_path(name)
    scn = plan.load(path, method, {})
    phys = RobotPhysics(Robot(scn, scn.planner["Po"]), "", 1000, rng.Realism(**opts))
    s = navctl.Planner(str(path)).session(method)
    clock = _Clock()
    _, st = phys.reset(1, 1, clock)
    pts = []
    seq = 1
    while True:
        X = st["position"][:scn.dim]
        pts.append(X)
        out = s.step(X, sources=[src[:scn.dim] for src in st["sources"]])
        if out["status"] != "moving":
            break
        seq += 1
        _, st = phys.answer("PlanCmd", dict(seq=seq, dim=scn.dim, j=out["j"], status=0,
                                            next=list(out["next"]) + [0.0] * (3 - scn.dim)), clock)
    if out["status"] == "reached":
        pts.append(list(scn.goal[:scn.dim]))
    return pts, out["status"]


@pytest.mark.parametrize("name,method", CASES)
def test_robot_python_plant_equals_c_twin(name, method):
    ref = navctl.Planner(name).plan(method, **ON)
    pts, status = _drive_robot(name, method, ON)
    assert status == ref["status"]
    assert _hexes(pts) == _hexes(ref["path"].tolist())
    plain = navctl.Planner(name).plan(method)
    assert _hexes(ref["path"].tolist()) != _hexes(plain["path"].tolist())


@pytest.mark.parametrize("opt", ["noise_sigma", "disturbance_sigma", "y0_sigma"])
def test_robot_each_option_alone(opt):
    one = {"seed": 5, opt: 0.02}
    ref = navctl.Planner("U").plan("exp_vt", **one)
    pts, _ = _drive_robot("U", "exp_vt", one)
    assert _hexes(pts) == _hexes(ref["path"].tolist())
    assert ref["path"].tolist() != navctl.Planner("U").plan("exp_vt")["path"].tolist()


def test_robot_off_is_unchanged_and_seeds_matter():
    plain = navctl.Planner("U").plan("exp_vt")
    off = navctl.Planner("U").plan("exp_vt", seed=99, noise_sigma=0.0, y0_sigma=0)
    assert _hexes(off["path"].tolist()) == _hexes(plain["path"].tolist())
    for k in ("length", "min_dist", "Q", "iterations"):
        assert off[k] == plain[k]
    a = navctl.Planner("U").plan("exp_vt", **ON)
    b = navctl.Planner("U").plan("exp_vt", **{**ON, "seed": 12})
    assert a["path"].tolist() != b["path"].tolist()
    pts, _ = _drive_robot("U", "exp_vt", {})
    assert _hexes(pts) == _hexes(plain["path"].tolist())


@pytest.mark.parametrize("bad", [{"noise_sigma": -1.0}, {"y0_sigma": float("nan")},
                                 {"disturbance_sigma": float("inf")}, {"seed": -1},
                                 {"seed": 2 ** 64}])
def test_robot_bad_values_refused(bad):
    with pytest.raises(navctl.ParameterError):
        navctl.Planner("U").plan("exp_vt", **bad)
    with pytest.raises(plan.PlanError):
        plan.check_realism(bad)


def test_robot_no_ak_and_unknown_refused():
    with pytest.raises(ValueError):
        RobotPhysics(Robot(plan.load(plan.scenario_path("U"), "exp_vt", {}), 1.0), "", 1000,
                     rng.Realism(ak_sigma=0.1))
    with pytest.raises(plan.PlanError):
        plan.check_realism({"ak_sigma": 0.1})
    with pytest.raises(TypeError):
        navctl.Planner("U")._core.plan(navctl.Planner("U")._text, "exp_vt", [], {"ak_sigma": 1.0})


@pytest.mark.parametrize("argv", [["--noise-sigma", "-1"], ["--y0-sigma", "nan"],
                                  ["--seed", "-3"], ["--ak-sigma", "0.1"]])
@pytest.mark.parametrize("plant", ["robot", "robot_can", "mecanum", "mecanum_can"])
def test_plant_processes_refuse_bad_realism(plant, argv, root):
    r = subprocess.run([sys.executable, "-m", f"sil.plants.{plant}",
                        str(root / "sil" / "scenarios" / "U.json"), *argv],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr


def _mecanum(opts):
    scn = plan.load(plan.scenario_path("U"), "exp_vt", {})
    p = MecanumPhysics(scn, plant_params({}), scn.planner["Po"], 10, 3, "", rng.Realism(**opts))
    p.phase = "track"
    return scn, p


def test_mecanum_draws_pinned():
    """Per lap: the start's jitter (x, y) then the first state's noise; per command the
    setpoint's disturbance (x, y), then the noise."""
    opts = {"seed": 3, "noise_sigma": 0.01, "disturbance_sigma": 0.02, "y0_sigma": 0.05}
    scn, p = _mecanum(opts)
    clock = _Clock()
    r_y0, r_n, r_d = rng.Rng(3, rng.Y0), rng.Rng(3, rng.NOISE), rng.Rng(3, rng.DISTURBANCE)
    _, st = p.reset(1, 1, clock)
    x0 = [scn.start[0] + 0.05 * r_y0.gauss(), scn.start[1] + 0.05 * r_y0.gauss()]
    assert p.robot.x == x0
    assert st["position"] == [x0[0] + 0.01 * r_n.gauss(), x0[1] + 0.01 * r_n.gauss()]
    assert st["clearance"] == navigate.scenario_mod.world_clearance(scn, [x0[0], x0[1], 0.0])
    # the same step on a plant without realism, from the same state, with the disturbed setpoint
    _, q = _mecanum({})
    q.reset(1, 1, _Clock())
    q.robot.x = list(x0)
    sp = [x0[0] + 0.3, x0[1] - 0.2]
    _, st = p.answer("NavCmd", dict(seq=2, lap=1, k=1, status=0, setpoint=sp), clock)
    q.robot.step([sp[0] + 0.02 * r_d.gauss(), sp[1] + 0.02 * r_d.gauss()])
    assert p.robot.x == q.robot.x and p.robot.v == q.robot.v
    assert st["position"] == [q.robot.x[0] + 0.01 * r_n.gauss(), q.robot.x[1] + 0.01 * r_n.gauss()]
    # lap 2: a new jitter (the stream goes on), at rest
    _, st = p.reset(3, 2, clock)
    assert p.robot.x == [scn.start[0] + 0.05 * r_y0.gauss(), scn.start[1] + 0.05 * r_y0.gauss()]
    assert p.robot.v == [0.0, 0.0]


def test_mecanum_off_is_unchanged():
    scn, p = _mecanum({})
    _, q = _mecanum({"seed": 8})  # a seed alone: off
    c1, c2 = _Clock(), _Clock()
    for phys, c in ((p, c1), (q, c2)):
        phys.reset(1, 1, c)
    sp = [scn.start[0] + 0.4, scn.start[1] + 0.1]
    for k in range(1, 6):
        a = p.answer("NavCmd", dict(seq=k + 1, lap=1, k=k, status=0, setpoint=sp), c1)
        b = q.answer("NavCmd", dict(seq=k + 1, lap=1, k=k, status=0, setpoint=sp), c2)
        assert a == b
    assert p.robot.x != [scn.start[0], scn.start[1]]  # (it moved)


def test_navigate_experiment_keys():
    raw = json.loads(navigate.DEFAULT_EXPERIMENT.read_text())
    exp = navigate.effective(raw)
    assert navigate.realism_of(exp) == {}
    assert "noise_sigma" not in exp  # off: the experiment ids of before issue 21
    on = navigate.effective({**raw, "noise_sigma": 0.01, "seed": 4})
    assert navigate.realism_of(on) == {"seed": 4, "noise_sigma": 0.01}
    scn, _ = navigate.load_scenario(exp)
    assert navigate.experiment_id(on, scn, "exponential") != navigate.experiment_id(exp, scn, "exponential")
    for bad in ({"noise_sigma": -1}, {"y0_sigma": "x"}, {"seed": 1.5}, {"ak_sigma": 0.1}):
        with pytest.raises(navigate.NavError):
            navigate.effective({**raw, **bad})


@pytest.mark.usefixtures("need_netns")
def test_sil_plan_with_realism_equals_c_twin(tmp_path, bindir):
    """`python -m sil plan` with every realism option: the robot plant process over LCM gives
    navctl.Planner.plan's path and metrics bit for bit; the run's id records the options."""
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "sil", "plan", "3D-1", "--method", "exp_vt",
                        "--seed", "11", "--noise-sigma", "0.01", "--disturbance-sigma", "0.02",
                        "--y0-sigma", "0.05", "--out", str(out), "--json", str(tmp_path / "p.json"),
                        "--quiet", "--bin", str(bindir)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    got = json.loads((tmp_path / "p.json").read_text())
    ref = navctl.Planner("3D-1").plan("exp_vt", **ON)
    assert _hexes(got["path"]) == _hexes(ref["path"].tolist())
    for k in ("length", "min_dist", "Q"):
        assert float(got[k]).hex() == float(ref[k]).hex()
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["realism"] == ON
    m = json.loads((out / "metrics.json").read_text())
    assert m["python_metrics_agree"] is True


@pytest.mark.parametrize("cmd", [["track"], ["plan", "U", "--method", "exp_vt"], ["navigate"]])
@pytest.mark.parametrize("bad", [["--fault", "drop_every"], ["--fault", "drop_evry=3"],
                                 ["--fault", "drop_prob=2"], ["--noise-sigma", "-1"]])
def test_cli_bad_fault_and_realism_options_exit_2(cmd, bad, tmp_path):
    r = subprocess.run([sys.executable, "-m", "sil", *cmd, *bad, "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and not (tmp_path / "o").exists()


@pytest.mark.usefixtures("need_netns")
def test_cli_track_with_loss_same_bits(tmp_path, bindir):
    """`python -m sil track --fault drop_every=5 --fault duplicate_every=7`: the node re-sends,
    the plant counts what it dropped, the MSE is the loss-free run's bit for bit."""
    args = [sys.executable, "-m", "sil", "track", "--K", "40", "--iterations", "3",
            "--resend-ms", "30", "--seed", "9", "--y0-sigma", "0.01", "--quiet", "--bin",
            str(bindir)]
    runs = {}
    for name, extra in (("plain", []), ("loss", ["--fault", "drop_every=5", "--fault",
                                                 "duplicate_every=7"])):
        r = subprocess.run(args + extra + ["--out", str(tmp_path / name)], capture_output=True,
                           text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        runs[name] = json.loads((tmp_path / name / "metrics.json").read_text())
    assert [float(x).hex() for x in runs["loss"]["mse"]] == \
        [float(x).hex() for x in runs["plain"]["mse"]]
    assert runs["loss"]["counters"]["resends"] > 0 and runs["loss"]["counters"]["duplicates"] > 0
    err = (tmp_path / "loss" / "plant.err").read_text()
    dropped = int(err.split(" dropped ")[1].split()[0])
    assert dropped > 0  # (a dropped answer whose duplicate went out needs no re-send)
    assert " dropped " not in (tmp_path / "plain" / "plant.err").read_text()
    assert runs["loss"]["experiment_id"] == runs["plain"]["experiment_id"]
