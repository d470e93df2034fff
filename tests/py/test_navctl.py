"""`import navctl` (issue 20): the C tracker and planner from Python, bit for bit against the
host programs navctl-track (--csv, --trace) and navctl-plan (--json), in both real types."""
import csv
import json
import math
import os
import pathlib
import pickle
import subprocess
import sys
import threading

import numpy as np
import pytest

import navctl
from sil.plants.tracking import TrackingPlant, yd_next

from tools.bench.pytracker import PyTracker

ROOT = pathlib.Path(__file__).resolve().parents[2]

SCENARIOS = ["concave", "I", "L", "U", "3D-1", "3D-2", "3D-3"]
METHODS = ["traditional", "gnron", "conv_vt", "exp_vt"]


def float_bindir(bindir):
    d = bindir.parent.parent / "float" / "bin"
    if not (d / "navctl-track").is_file():
        from conftest import environment_missing
        environment_missing(f"no float build of the host programs in {d} (make variants)")
    return d


def cli_track(bindir, tmp_path, args, trace=False):
    out = tmp_path / "mse.csv"
    cmd = [str(bindir / "navctl-track"), "--quiet", "--csv", str(out)] + args
    if trace:
        cmd += ["--trace", str(tmp_path / "trace.csv")]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert p.returncode in (0, 3), p.stderr
    with open(out) as f:
        rows = list(csv.DictReader(f))
    mse = [float(r["mse"]) for r in rows]
    mx = [float(r["max_abs_e"]) for r in rows]
    return p.returncode, mse, mx, p


def as_cli_args(kw):
    args = []
    for k, v in kw.items():
        name = {"lambda_": "lambda", "a_k": "a-k", "diverge_limit": "diverge-limit"}.get(k, k)
        args += [f"--{name}", str(v) if not isinstance(v, float) else repr(v)]
    return args


def same_bits(a, b):
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


# ------------------------------------------------------------------------------ track

def test_done_means_golden_value_n10():
    """Done means: navctl.track(iterations=10).mse[-1] is SPEC's golden value at n = 10."""
    out = subprocess.run([sys.executable, "-c",
                          "import navctl; print(navctl.track(iterations=10).mse[-1])"],
                         capture_output=True, text=True, check=True, cwd="/")
    v = float(out.stdout)
    assert abs(v - 2.1710991058e-02) <= 1e-9 * 2.1710991058e-02 + 1e-15


@pytest.mark.parametrize("law,n10,n85", [("conventional", 2.1710991058e-02, 3.2637355879e-05),
                                         ("exponential", 2.0657738515e-02, 4.2932320534e-07)])
def test_golden_values(law, n10, n85):
    r = navctl.track(law=law, iterations=85)
    assert r.status == "done" and r.iterations_done == 85
    assert isinstance(r.mse, np.ndarray) and r.mse.dtype == np.float64 and r.mse.shape == (85,)
    for got, want in ((r.mse[9], n10), (r.mse[84], n85)):
        assert abs(got - want) <= 1e-9 * want + 1e-15


TRACK_CASES = [
    {},
    {"law": "exponential"},
    {"law": "conventional", "alpha": 0.3, "iterations": 40},
    {"law": "exponential", "alpha": 2.5, "eta": 0.7, "rho": 0.3, "iterations": 30},
    {"lambda_": 1.7, "mu": 1.1, "beta": 0.2, "phi1": 0.9, "eps": 0.02, "iterations": 25},
    {"K": 300, "iterations": 20, "plant": "script"},
    {"a_k": "hou", "iterations": 12},                      # both laws diverge (SPEC)
    {"a_k": "hou", "law": "exponential", "iterations": 10},
    {"a_k": "const:0.05", "iterations": 15},
    {"diverge_limit": 0.6, "iterations": 5},
    {"K": 2, "iterations": 7},
]


@pytest.mark.parametrize("kw", TRACK_CASES, ids=lambda kw: ",".join(f"{k}={v}" for k, v in kw.items()) or "defaults")
def test_track_matches_navctl_track(bindir, tmp_path, kw):
    rc, mse, mx, _ = cli_track(bindir, tmp_path, as_cli_args(kw))
    r = navctl.track(**kw)
    assert r.status == ("done" if rc == 0 else "diverged")
    assert same_bits(r.mse, mse) and same_bits(r.max_abs_e, mx)
    if rc == 3:
        assert "diverged" in r.message or "tracker error" in r.message


def test_hou_diverges_as_a_result():
    r = navctl.track(a_k="hou", iterations=100)
    assert r.status == "diverged" and r.iterations_done < 100 and "exceeds the limit" in r.message


def test_track_trace_matches_navctl_track(bindir, tmp_path):
    kw = {"law": "exponential", "iterations": 3, "K": 260}
    cli_track(bindir, tmp_path, as_cli_args(kw), trace=True)
    with open(tmp_path / "trace.csv") as f:
        rows = list(csv.DictReader(f))
    r = navctl.track(trace=True, **kw)
    assert r.y.shape == (3, 261) and r.u.shape == (3, 261) and r.yd.shape == (3, 261)
    for row in rows:
        n, k = int(row["iteration"]), int(row["k"])
        for name, arr in (("y", r.y), ("yd", r.yd), ("u", r.u)):
            a, b = float(row[name]), float(arr[n - 1, k - 1])
            assert (math.isnan(a) and math.isnan(b)) or a.hex() == b.hex(), (name, n, k)
    assert len(rows) == 3 * 261


def test_track_trace_after_divergence_is_nan():
    r = navctl.track(a_k="hou", iterations=20, trace=True)
    assert r.status == "diverged"
    assert r.y.shape[0] == r.iterations_done + 1
    last = r.y[-1]
    assert np.isnan(last).any() and not np.isnan(last[0])


def test_track_float_matches_float_navctl_track(bindir, tmp_path):
    fdir = float_bindir(bindir)
    for kw in ({}, {"law": "exponential", "iterations": 30}, {"a_k": "hou", "iterations": 12}):
        rc, mse, mx, _ = cli_track(fdir, tmp_path, as_cli_args(kw))
        r = navctl.track(real="float", **kw)
        assert r.status == ("done" if rc == 0 else "diverged")
        assert same_bits(r.mse, mse) and same_bits(r.max_abs_e, mx)
    # and the float build is not the double one
    assert not same_bits(navctl.track(real="float", iterations=5).mse, navctl.track(iterations=5).mse)


BAD_TRACKER = [  # (keywords, parameter, navctl-track can say it with the same text)
    ({"law": "pid"}, "law", True), ({"eta": 0.0}, "eta", True), ({"rho": -1.0}, "rho", True),
    ({"lambda_": 0.0}, "lambda", True), ({"mu": math.nan}, "mu", False),
    ({"alpha": -0.5}, "alpha", True), ({"beta": math.inf}, "beta", False),
    ({"phi1": 0.0}, "phi1", True), ({"eps": -1e-3}, "eps", True), ({"K": 1}, "K", True),
    ({"K": 100000}, "K", True), ({"K": 2 ** 70}, "K", False),
]


@pytest.mark.parametrize("kw,param,cli", BAD_TRACKER, ids=[c[1] + str(i) for i, c in enumerate(BAD_TRACKER)])
def test_bad_parameter_names_it_like_navctl_track(bindir, kw, param, cli):
    for real in navctl.REALS:
        with pytest.raises(navctl.ParameterError) as exc:
            navctl.Tracker(real=real, **kw)
        assert exc.value.param == param and isinstance(exc.value, ValueError)
        assert f"parameter {param}" in str(exc.value)
        with pytest.raises(navctl.ParameterError) as exc2:
            navctl.track(real=real, **kw)
        assert exc2.value.param == param and str(exc2.value) == str(exc.value)
    if cli:  # the same text as navctl-track's (the core's navctl_status_str)
        p = subprocess.run([str(bindir / "navctl-track")] + as_cli_args(kw), capture_output=True,
                           text=True)
        assert p.returncode == 2 and str(exc.value) in p.stderr


def test_float_build_rejects_what_overflows_its_type():
    navctl.Tracker(alpha=1e300)                    # finite in double
    with pytest.raises(navctl.ParameterError) as exc:
        navctl.Tracker(real="float", alpha=1e300)  # inf in float: mfac_validate refuses it
    assert exc.value.param == "alpha"


@pytest.mark.parametrize("kw,param", [({"iterations": 0}, "iterations"),
                                      ({"diverge_limit": -1.0}, "diverge_limit"),
                                      ({"a_k": "sometimes"}, "a_k"), ({"plant": "pendulum"}, "plant"),
                                      ({"u_lim": -1.0}, "u_lim"), ({"real": "half"}, "real")])
def test_bad_run_parameter(kw, param):
    fn = navctl.Tracker if param == "u_lim" else navctl.track
    with pytest.raises(navctl.ParameterError) as exc:
        fn(**kw)
    assert exc.value.param == param and isinstance(exc.value, ValueError)


def test_wrong_types_and_unknown_keywords():
    for kw in ({"alpha": "1"}, {"K": 2.5}, {"alpha": True}, {"law": 1}):
        with pytest.raises(TypeError):
            navctl.Tracker(**kw)
    with pytest.raises(TypeError):
        navctl.Tracker(alphaa=1.0)
    with pytest.raises(TypeError):
        navctl.track(u_lim=1.0)


# ------------------------------------------------------------------------------ Tracker

def run_tracker(t, iterations, plant=None):
    plant = plant or TrackingPlant()
    out = []
    for _ in range(iterations):
        y = 0.0
        for k in range(1, t.K + 1):
            u = t.step(y, yd_next(k))
            y = plant.step(k, y, u)
        t.end_iteration(y)
        out.append(t.metrics())
    return out


@pytest.mark.parametrize("law", ["conventional", "exponential"])
def test_tracker_loop_gives_track_bits(law):
    t = navctl.Tracker(law=law)
    assert isinstance(t, navctl.Tracker) and t.real == "double" and t.K == 500
    m = run_tracker(t, 12)
    r = navctl.track(law=law, iterations=12)
    assert same_bits([a for a, _ in m], r.mse) and same_bits([b for _, b in m], r.max_abs_e)
    assert t.iterations_done == 12 and t.k == 1


def test_pure_python_tracker_is_the_same_step():
    """The bench's pure-Python yardstick computes the same step (the same bits)."""
    for law in ("conventional", "exponential"):
        a, b = navctl.Tracker(law=law, K=300), PyTracker(law=law, K=300)
        assert same_bits(run_tracker(a, 3), run_tracker(b, 3))


def test_tracker_float_build():
    t = navctl.Tracker(real="float")
    assert isinstance(t, navctl.Tracker) and t.real == "float"
    m = run_tracker(t, 3)
    assert m[-1][0] != run_tracker(navctl.Tracker(), 3)[-1][0]


def test_step_errors_keep_state_and_give_the_safe_output():
    t = navctl.Tracker(K=3)
    with pytest.raises(navctl.StateError):
        t.metrics()
    u1 = t.step(0.0, 0.5)
    with pytest.raises(navctl.InputError) as exc:
        t.step(math.nan, 0.5)
    assert exc.value.u == u1 and t.k == 2
    with pytest.raises(navctl.StateError):
        t.end_iteration(0.1)
    t.step(0.1, 0.5)
    t.step(0.2, 0.5)
    with pytest.raises(navctl.StateError):
        t.step(0.3, 0.5)
    t.end_iteration(0.3)
    assert t.iterations_done == 1 and len(t.metrics()) == 2
    t.reset()
    assert t.iterations_done == 0 and t.k == 1
    with pytest.raises(TypeError):
        t.step(0.0)


def test_save_and_load_state_continue_the_run():
    full = navctl.Tracker(law="exponential")
    m_full = run_tracker(full, 5)
    a = navctl.Tracker(law="exponential")
    run_tracker(a, 3)
    blob = a.save_state()
    assert isinstance(blob, bytes) and blob[:4] == b"NVMF"
    b = navctl.Tracker(law="exponential")
    b.load_state(blob)
    assert b.iterations_done == 3
    assert same_bits(run_tracker(b, 2), m_full[3:])
    with pytest.raises(navctl.InputError):       # corrupt: checksum
        navctl.Tracker(law="exponential").load_state(blob[:-1] + bytes([blob[-1] ^ 1]))
    with pytest.raises(navctl.InputError):       # another configuration
        navctl.Tracker(law="exponential", alpha=2.0).load_state(blob)
    with pytest.raises(navctl.StateError):       # nothing learned yet
        navctl.Tracker().save_state()


def test_actuator_limit():
    t = navctl.Tracker(u_lim=0.3)
    assert t.u_lim == 0.3
    plant = TrackingPlant()
    for _ in range(3):
        y = 0.0
        for k in range(1, 501):
            u = t.step(y, yd_next(k))
            assert abs(u) <= 0.3
            y = plant.step(k, y, u)
        t.end_iteration(y)
    assert navctl.Tracker(u_lim=None).u_lim is None


def test_pickle_is_the_configuration():
    t = navctl.Tracker(law="exponential", alpha=0.7, lambda_=1.5, K=200, u_lim=2.0)
    run_tracker(t, 1)
    t2 = pickle.loads(pickle.dumps(t))
    assert t2.config == t.config and t2.iterations_done == 0
    assert navctl.Tracker(**t.config).config == t.config
    assert navctl.Tracker(**{"lambda": 1.5}).config["lambda_"] == 1.5
    f = pickle.loads(pickle.dumps(navctl.Tracker(real="float", alpha=0.1)))
    assert f.real == "float" and f.config["alpha"] == float(np.float32(0.1))


def test_threads_run_track_in_parallel_with_the_same_bits():
    ref = navctl.track(law="exponential", iterations=20).mse
    results = [None] * 4

    def work(i):
        results[i] = navctl.track(law="exponential", iterations=20).mse

    ts = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for th in ts:
        th.start()
    for th in ts:
        th.join()
    assert all(same_bits(r, ref) for r in results)


# ------------------------------------------------------------------------------ Planner

def cli_plan(bindir, tmp_path, scenario_path, method, sets=()):
    out = tmp_path / "plan.json"
    cmd = [str(bindir / "navctl-plan"), str(scenario_path), "--method", method, "--json", str(out)]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert p.returncode in (0, 1), p.stderr
    return json.loads(out.read_text())


def assert_plan_equal(got, want):
    assert set(got) == set(want)
    for k, v in want.items():
        if k == "path":
            assert isinstance(got["path"], np.ndarray)
            assert same_bits(got["path"], np.array(v, dtype=np.float64).reshape(got["path"].shape))
            assert got["path"].shape == (len(v), len(v[0]))
        elif isinstance(v, float):
            assert got[k] is not None and v.hex() == float(got[k]).hex(), k
        else:
            assert got[k] == v, k


@pytest.mark.parametrize("name", SCENARIOS)
def test_plan_matches_navctl_plan(bindir, tmp_path, name):
    path = ROOT / "sil" / "scenarios" / f"{name}.json"
    p = navctl.Planner(name)
    for method in METHODS:
        assert_plan_equal(p.plan(method), cli_plan(bindir, tmp_path, path, method))


def test_plan_overrides_are_set_names(bindir, tmp_path):
    path = ROOT / "sil" / "scenarios" / "concave.json"
    ov = {"kappa": 40, "vt_side": "cw", "J": 300, "lm_cos": -0.8, "turn_deg": 20.0}
    sets = [f"{k}={v}" for k, v in ov.items()]
    got = navctl.Planner(path).plan("exp_vt", **ov)
    assert_plan_equal(got, cli_plan(bindir, tmp_path, path, "exp_vt", sets))


def test_plan_golden_values():
    r = navctl.Planner("concave").plan("exp_vt")
    assert r["status"] == "reached" and r["iterations"] == 95 and r["turns"] == 37
    for name in ("concave", "I", "L", "U"):
        assert tuple(navctl.Planner(name).plan("gnron")["path"][1]) == (4.141421356237309,
                                                                      4.141421356237309)


def test_planner_from_dict_and_errors(bindir, tmp_path):
    d = json.loads((ROOT / "sil" / "scenarios" / "U.json").read_text())
    assert_plan_equal(navctl.Planner(d).plan("conv_vt"), navctl.Planner("U").plan("conv_vt"))
    bad = dict(d)
    del bad["goal"]
    with pytest.raises(navctl.ScenarioError) as exc:
        navctl.Planner(bad)
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    p = subprocess.run([str(bindir / "navctl-plan"), str(tmp_path / "bad.json"), "--method", "gnron"],
                       capture_output=True, text=True)
    assert p.returncode == 2 and str(exc.value) in p.stderr and exc.value.field == "goal"
    with pytest.raises(navctl.ScenarioError) as exc:
        navctl.Planner("U").plan("gnron", kappa=-1)
    assert str(exc.value).startswith("planner.kappa:")
    with pytest.raises(navctl.ScenarioError):
        navctl.Planner("U").plan("gnron", kapa=1.0)
    with pytest.raises(navctl.ParameterError) as exc:
        navctl.Planner("U").plan("astar")
    assert exc.value.param == "method"
    with pytest.raises(navctl.ScenarioError):
        navctl.Planner("no-such-scenario")
    assert set(SCENARIOS) <= set(navctl.scenarios())


def test_plan_float_matches_float_navctl_plan(bindir, tmp_path):
    fdir = float_bindir(bindir)
    for name in ("concave", "3D-1"):
        path = ROOT / "sil" / "scenarios" / f"{name}.json"
        assert_plan_equal(navctl.Planner(name, real="float").plan("exp_vt"),
                          cli_plan(fdir, tmp_path, path, "exp_vt"))


@pytest.mark.parametrize("name", ["concave", "3D-2"])
def test_session_steps_give_the_plan(name):
    planner = navctl.Planner(name)
    whole = planner.plan("exp_vt")
    s = planner.session("exp_vt")
    X = s.start
    path = [X]
    own = planner.session("exp_vt")
    while True:
        out = s.step(X)
        out2 = own.step(X, sources=own.sense(X))   # the user senses (here: the same world)
        assert out == out2
        if out["status"] != "moving":
            break
        X = out["next"]
        path.append(X)
    if out["status"] == "reached":
        path.append(s.goal)
    assert out["status"] == whole["status"] and out["j"] == whole["iterations"]
    assert same_bits(np.array(path), whole["path"])
    with pytest.raises(navctl.StateError):
        s.step(X)
    s.reset()
    assert s.step(s.start)["j"] == 1


def test_planner_pickles_and_plans_in_threads():
    p = pickle.loads(pickle.dumps(navctl.Planner("3D-1")))
    ref = p.plan("exp_vt")
    out = [None] * 3

    def work(i):
        out[i] = p.plan("exp_vt")

    ts = [threading.Thread(target=work, args=(i,)) for i in range(3)]
    for th in ts:
        th.start()
    for th in ts:
        th.join()
    for r in out:
        assert_plan_equal(r, {**ref, "path": ref["path"].tolist()})


# ------------------------------------------------------------------------------ example

def test_example_script_runs(tmp_path):
    out = tmp_path / "alpha.png"
    p = subprocess.run([sys.executable, "-m", "navctl.examples.tune_alpha", "--points", "4",
                        "--iterations", "20", "--out", str(out)], capture_output=True, text=True,
                       timeout=120, env={**os.environ, "MPLBACKEND": "Agg"})
    assert p.returncode == 0, p.stderr
    assert out.stat().st_size > 1000 and "exponential" in p.stdout


def test_readme_python_example_runs(capsys):
    text = (ROOT / "README.md").read_text()
    block = text.split("## Python: `import navctl`", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    exec(compile(block, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "done 4.293232053441864e-07" in out and "invalid parameter alpha" in out


def test_hostile_inputs_give_clear_errors():
    t = navctl.Tracker(K=np.int64(50))               # numpy scalars are numbers
    assert isinstance(t.step(np.float64(0.1), np.float32(0.2)), float)
    with pytest.raises(TypeError):
        t.step("0.1", 0.2)
    with pytest.raises(TypeError):
        t.load_state("NVMF")
    for blob in (b"", b"NVMF", bytes(5000)):
        with pytest.raises(navctl.InputError):
            navctl.Tracker().load_state(blob)
    with pytest.raises(navctl.ParameterError):
        navctl.track(alpha=10 ** 400)                   # an int beyond double: +inf, refused
    with pytest.raises(navctl.ParameterError):
        navctl.track(iterations=10 ** 30)
    s = navctl.Planner("U").session("gnron")
    with pytest.raises(ValueError):
        s.step([4.0])
    with pytest.raises(TypeError):
        s.step([4.0, 4.0], sources=[3])
    with pytest.raises(navctl.NumericError):          # more than APF_SOURCE_CAPACITY
        s.step([4.0, 4.0], sources=[(6.0, 9.0)] * (navctl._core.APF_SOURCE_CAPACITY + 1))
    assert s.j == 0                                   # refused steps leave the plan unchanged
    with pytest.raises(navctl.ScenarioError) as exc:
        navctl.Planner({"name": "x", "dim": 2, "start": [0, 0], "goal": [1, math.nan],
                        "planner": {}})
    assert exc.value.field == "goal[1]"
    with pytest.raises(navctl.ScenarioError):
        navctl.Planner("U").plan("gnron", J=1.5)
    with pytest.raises(TypeError):
        navctl.Planner(42)


def _spin(state):
    count = 0
    while not state["finished"]:
        if state["started"]:
            count += 1
    return count


def test_track_releases_the_gil():
    """While one thread is inside navctl.track, another runs Python code. With the GIL held,
    the other thread would only get the interpreter's switch intervals around the call (a few
    ms); released, it runs the whole call long."""
    import time
    interval = sys.getswitchinterval()
    # the spinning loop's rate: passes in 4 switch intervals
    state = {"started": True, "finished": False}
    timer = threading.Timer(4 * interval, lambda: state.update(finished=True))
    timer.start()
    per_4_intervals = _spin(state)
    timer.join()

    state = {"started": False, "finished": False}

    def work():
        state["started"] = True
        t0 = time.perf_counter()
        navctl.track(iterations=10000)
        state["seconds"] = time.perf_counter() - t0
        state["finished"] = True

    th = threading.Thread(target=work)
    th.start()
    count = _spin(state)
    th.join()
    assert state["seconds"] > 8 * interval, "the run is too short to tell"
    assert count > 2 * per_4_intervals


def test_overrides_can_repair_a_scenario_as_with_set(bindir, tmp_path):
    d = json.loads((ROOT / "sil" / "scenarios" / "I.json").read_text())
    d["planner"]["kappa"] = -1.0                      # out of range in the file ...
    p = navctl.Planner(d)                             # ... loads (navctl-plan loads it too)
    assert p.name == "I" and p.dim == 2
    with pytest.raises(navctl.ScenarioError):
        p.plan("gnron")
    (tmp_path / "k.json").write_text(json.dumps(d))
    assert_plan_equal(p.plan("gnron", kappa=15), cli_plan(bindir, tmp_path, tmp_path / "k.json",
                                                           "gnron", ["kappa=15"]))


def test_signature_defaults_are_the_cores():
    import inspect
    sig = inspect.signature(navctl.Tracker.__new__)
    defaults = {k: p.default for k, p in sig.parameters.items()
                if p.default is not inspect.Parameter.empty}
    for real in navctl.REALS:
        cfg = navctl._BUILDS[real].Tracker().config      # mfac_config_default, through C only
        want = {k: defaults[k] for k in cfg}
        if real == "float":                                 # the float build's values
            want = {k: float(np.float32(v)) if isinstance(v, float) else v for k, v in want.items()}
            want["real"] = "float"
        assert want == cfg
    cfg = navctl._core.Tracker().config
    tsig = inspect.signature(navctl.track)
    for k in cfg:
        if k not in ("u_lim",):
            assert tsig.parameters[k].default == cfg[k], k
    assert tsig.parameters["diverge_limit"].default == 1e6
    assert navctl.track(iterations=3, **{"lambda": 1.5}).mse.tobytes() == \
        navctl.track(iterations=3, lambda_=1.5).mse.tobytes()
