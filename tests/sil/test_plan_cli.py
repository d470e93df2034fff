"""navctl-plan as a user runs it: all public scenarios x methods, JSON schema, exit codes,
bad files and options, Python path metrics equal to the C ones bit for bit, scenario files
equal to their generator, Python loader equal to the C loader."""
import importlib.util
import json
import math
import subprocess

import pytest

from sil import scenario as scn_mod
from sil.logs.pathmetrics import path_metrics

SCENARIOS = ["concave", "I", "L", "U", "3D-1", "3D-2", "3D-3"]
METHODS = ["traditional", "gnron", "conv_vt", "exp_vt"]
KEYS = {"scenario", "method", "status", "iterations", "length", "min_dist", "turn_deg", "turns",
        "turns_by_deg", "Q", "n_vt", "vt_steps", "path"}
GOOD = {"name": "t", "dim": 2, "start": [4, 4], "goal": [10, 10], "points": [[6, 9], [7, 8]],
        "planner": {"kappa": 50, "beta": 5, "Po": 1.5, "step": 0.2, "J": 600, "alpha": 0.3}}


def run(bindir, *args, timeout=120):
    return subprocess.run([str(bindir / "navctl-plan"), *map(str, args)], capture_output=True,
                          text=True, timeout=timeout)


def scen_path(root, name):
    return root / "sil" / "scenarios" / f"{name}.json"


def strict_load(text):
    """json.loads that refuses NaN/Infinity in navctl-plan's output (it must write null)."""
    def bad(c):
        raise ValueError(f"non-standard JSON constant {c}")
    return json.loads(text, parse_constant=bad)


_cache = {}


def plan(bindir, root, name, method):
    key = (name, method)
    if key not in _cache:
        p = run(bindir, scen_path(root, name), "--method", method, "--json", "-")
        assert p.returncode in (0, 1), (p.returncode, p.stderr)
        assert p.stderr == ""
        _cache[key] = (p.returncode, strict_load(p.stdout))
    return _cache[key]


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("method", METHODS)
def test_every_scenario_and_method_runs(bindir, root, name, method):
    rc, j = plan(bindir, root, name, method)
    assert set(j) == KEYS
    assert j["scenario"] == name and j["method"] == method
    assert j["status"] in ("reached", "stuck", "max_steps")
    assert rc == (0 if j["status"] == "reached" else 1)
    assert isinstance(j["iterations"], int) and j["iterations"] >= 1
    assert set(j["turns_by_deg"]) == {"5", "10", "20", "30", "45"}
    assert j["turns_by_deg"]["10"] == j["turns"]  # turn_deg 10 by default
    assert j["n_vt"] == len(j["vt_steps"])
    if method in ("traditional", "gnron"):
        assert j["n_vt"] == 0
    assert all(1 <= s <= j["iterations"] for s in j["vt_steps"])
    assert j["vt_steps"] == sorted(j["vt_steps"])
    dim = 2 if name in ("concave", "I", "L", "U") else 3
    assert all(len(p) == dim for p in j["path"])
    scn = scn_mod.load(scen_path(root, name), method)
    assert j["path"][0] == scn.start
    # start, one point per move, and the goal when reached (a stuck pass makes no move)
    moves = j["iterations"] - (1 if j["status"] == "stuck" else 0)
    assert len(j["path"]) == 1 + moves + (1 if j["status"] == "reached" else 0)
    if j["status"] == "reached":
        assert j["path"][-1] == scn.goal


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("method", METHODS)
def test_python_metrics_equal_c_bit_for_bit(bindir, root, name, method):
    _, j = plan(bindir, root, name, method)
    scn = scn_mod.load(scen_path(root, name), method)
    clear = [scn_mod.world_clearance(scn, p) for p in j["path"]]
    m = path_metrics(j["path"], clear, scn.planner["turn_deg"], j["iterations"], j["vt_steps"])
    for k, v in m.items():
        c = j[k]
        if isinstance(v, float):
            if not math.isfinite(v):
                assert c is None, k
                continue
            assert float(c).hex() == v.hex(), (k, c, v)
        else:
            assert c == v, (k, c, v)


def test_golden_values(bindir, root):
    for name in ("concave", "I", "L", "U"):
        for method in METHODS:
            _, j = plan(bindir, root, name, method)
            assert j["path"][1] == [4.141421356237309, 4.141421356237309], (name, method)
    rc, j = plan(bindir, root, "concave", "exp_vt")
    assert rc == 0 and j["status"] == "reached"
    assert j["iterations"] == 95
    assert j["turns"] == 37


def test_vt_methods_reach_every_goal(bindir, root):
    for name in SCENARIOS:
        for method in ("conv_vt", "exp_vt"):
            assert plan(bindir, root, name, method)[1]["status"] == "reached", (name, method)


def test_summary_without_json(bindir, root):
    p = run(bindir, "--method", "exp_vt", scen_path(root, "concave"))
    assert p.returncode == 0
    assert "concave exp_vt: reached after 95 iterations" in p.stdout
    assert "turns(>10 deg) 37" in p.stdout


def test_json_file_and_option_order(bindir, root, tmp_path):
    out = tmp_path / "r.json"
    p = run(bindir, "--json", out, "--set", "J=5", scen_path(root, "I"), "--method=gnron")
    assert p.returncode == 1
    j = strict_load(out.read_text())
    assert j["status"] == "max_steps" and j["iterations"] == 5 and len(j["path"]) == 6
    # 17 significant digits: the text round-trips
    assert "4.1414213562373092" in out.read_text()


def test_set_overrides(bindir, root):
    p = run(bindir, scen_path(root, "concave"), "--method", "exp_vt", "--set", "turn_deg=45",
            "--set=vt_side=cw", "--json", "-")
    j = strict_load(p.stdout)
    assert j["turn_deg"] == 45 and j["turns"] == j["turns_by_deg"]["45"]
    base = plan(bindir, root, "concave", "exp_vt")[1]
    assert j["path"] != base["path"]


def test_stuck_exit_1(bindir, tmp_path):
    # traditional, X = 0, goal (2, 0): Fatt = (2, 0); point (1, 0), Po 2: rho 1, w 0.5,
    # Frep = (-(4*0.5), 0) = -Fatt: F = 0 at the start
    s = {"name": "stuck", "dim": 2, "start": [0, 0], "goal": [2, 0], "points": [[1, 0]],
         "planner": {"kappa": 1, "beta": 4, "Po": 2, "step": 0.5, "J": 10, "alpha": 1}}
    f = tmp_path / "s.json"
    f.write_text(json.dumps(s))
    p = run(bindir, f, "--method", "traditional", "--json", "-")
    j = strict_load(p.stdout)
    assert p.returncode == 1
    assert j["status"] == "stuck" and j["iterations"] == 1 and len(j["path"]) == 1


def test_help_and_version(bindir):
    p = run(bindir, "--help")
    assert p.returncode == 0 and "usage: navctl-plan" in p.stdout
    p = run(bindir, "--version")
    assert p.returncode == 0 and p.stdout.startswith("navctl-plan ")


def bad_file(bindir, tmp_path, text, field, method="exp_vt", extra=()):
    f = tmp_path / "bad.json"
    f.write_text(text)
    p = run(bindir, f, "--method", method, "--json", tmp_path / "out.json", *extra)
    assert p.returncode == 2, p.stdout
    assert p.stdout == ""
    assert not (tmp_path / "out.json").exists()
    assert f": {field}: " in p.stderr, p.stderr
    # the Python loader rejects it with the same message
    overrides = dict(e.split("=", 1) for e in extra[1::2]) if extra else None
    with pytest.raises(scn_mod.ScenarioError) as ei:
        scn_mod.parse(text, method, overrides)
    if not str(ei.value).startswith("invalid JSON"):
        assert p.stderr.strip().endswith(str(ei.value)), (p.stderr, str(ei.value))
        assert ei.value.field == field
    return p.stderr


def with_(**kw):
    d = json.loads(json.dumps(GOOD))
    for k, v in kw.items():
        if k.startswith("p_"):
            d["planner"][k[2:]] = v
        elif v is None:
            del d[k]
        else:
            d[k] = v
    return json.dumps(d)


def test_bad_missing_key(bindir, tmp_path):
    bad_file(bindir, tmp_path, with_(goal=None), "goal")
    d = json.loads(json.dumps(GOOD))
    del d["planner"]["Po"]
    bad_file(bindir, tmp_path, json.dumps(d), "planner.Po")


def test_bad_unknown_key(bindir, tmp_path):
    bad_file(bindir, tmp_path, with_(obstacle=[]), "obstacle")
    bad_file(bindir, tmp_path, with_(p_Kappa=1), "planner.Kappa")


def test_bad_wrong_dimension(bindir, tmp_path):
    bad_file(bindir, tmp_path, with_(start=[4, 4, 0]), "start")
    bad_file(bindir, tmp_path, with_(points=[[6, 9], [7, 8, 1]]), "points[1]")
    bad_file(bindir, tmp_path, with_(dim=3), "start")
    bad_file(bindir, tmp_path, with_(cylinders=[[1, 1, 1, 0, 1]]), "cylinders")


def test_bad_nan(bindir, tmp_path):
    # json.dumps writes NaN / Infinity tokens; 1e999 overflows to inf when read
    bad_file(bindir, tmp_path, with_(p_beta=float("nan")), "planner.beta")
    bad_file(bindir, tmp_path, with_(goal=[10, float("inf")]), "goal[1]")
    bad_file(bindir, tmp_path, with_(p_step=1.5).replace('"step": 1.5', '"step": 1e999'),
             "planner.step")
    text = with_(points=[[6, 9], [1, 7]]).replace("[1, 7]", "[1, -1e999]")
    bad_file(bindir, tmp_path, text, "points[1][1]")


def test_bad_parameter_ranges(bindir, tmp_path):
    for key, value in (("kappa", 0), ("beta", -1), ("Po", -2), ("J", 0), ("J", 2.5),
                       ("lm_cos", 1.5), ("turn_deg", 0), ("vt_side", "up"), ("alpha", 0),
                       ("goal_tol", 0), ("vt_timeout", -1), ("lm_ratio", 0), ("n", -1), ("d", 0)):
        bad_file(bindir, tmp_path, with_(**{f"p_{key}": value}), f"planner.{key}")


def test_bad_start_on_obstacle(bindir, tmp_path):
    bad_file(bindir, tmp_path, with_(start=[6, 9]), "start")
    bad_file(bindir, tmp_path, with_(goal=[7, 8 + 1e-10]), "goal")
    cyl = {"name": "c", "dim": 3, "start": [5, 5, 1], "goal": [100, 100, 1],
           "cylinders": [[5, 6, 1, 0, 1]], "planner": GOOD["planner"]}
    bad_file(bindir, tmp_path, json.dumps(cyl), "start")


def test_bad_set(bindir, tmp_path):
    bad_file(bindir, tmp_path, json.dumps(GOOD), "planner.kappa", extra=("--set", "kappa=-3"))
    f = tmp_path / "g.json"
    f.write_text(json.dumps(GOOD))
    for s in ("kappa=abc", "nope=1", "J=1.5", "vt_side=up", "kappa", "Po=nan"):
        p = run(bindir, f, "--method", "gnron", "--set", s)
        assert p.returncode == 2 and p.stdout == "", s
        assert "planner." in p.stderr or "--set" in p.stderr, (s, p.stderr)


def test_bad_options(bindir, root, tmp_path):
    good = scen_path(root, "I")
    for args in ([good], [good, "--method", "best"], [good, "--method"],
                 [good, "--method", "gnron", "--bogus"], ["--method", "gnron"],
                 [good, good, "--method", "gnron"], [good, "--method", "gnron", "--json"],
                 [tmp_path / "absent.json", "--method", "gnron"]):
        p = run(bindir, *args)
        assert p.returncode == 2, args
        assert p.stdout == "" and p.stderr != "", args


def test_bad_json_syntax(bindir, tmp_path):
    f = tmp_path / "x.json"
    f.write_text('{"name": "t",, }')
    p = run(bindir, f, "--method", "gnron")
    assert p.returncode == 2 and "invalid JSON: line 1 column" in p.stderr


def test_python_loader_resolves_like_c(root):
    s = scn_mod.load(scen_path(root, "concave"), "exp_vt")
    assert s.planner["d"] == 1.5 and s.planner["goal_tol"] == 0.2
    assert len(s.points) == 16
    s = scn_mod.load(scen_path(root, "3D-2"), "gnron", {"Po": 20})
    assert s.planner["d"] == 20 and s.cylinders[-1] == [168, 112, 8, 0, 60]


def test_scenario_files_match_generator(root):
    spec = importlib.util.spec_from_file_location(
        "make_scenarios", root / "sil" / "scenarios" / "make_scenarios.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    files = mod.files()
    assert sorted(files) == sorted(f"{n}.json" for n in SCENARIOS)
    for fname, text in files.items():
        assert (root / "sil" / "scenarios" / fname).read_text() == text, fname


def test_scenario_shapes(root):
    def load(n):
        return json.loads(scen_path(root, n).read_text())
    c = load("concave")["points"]
    assert c[0] == [6, 9] and c[11] == [8.75, 6.25] and c[12:] == [[5.75, 8.75], [5.5, 8.5],
                                                                    [8.5, 6], [8.25, 5.75]]
    assert len(load("I")["points"]) == 12
    L = load("L")["points"]
    assert L[0] == [6.25, 8.75] and L[9] == [8.5, 6.5] and L[10:] == [[6, 8.5], [5.75, 8.25], [5.5, 8]]
    U = load("U")["points"]
    assert len(U) == 12 + 4 + 4 and U[12] == [6, 8.5] and U[11] == [9, 6] and U[16] == [8.75, 5.75]
    for n in ("concave", "I", "L", "U"):
        assert all(x + y == 15 for x, y in load(n)["points"][:10])
        assert all((4 * v) == int(4 * v) for p in load(n)["points"] for v in p)
    assert load("3D-3")["start"] == [0, 50, 0] and load("3D-3")["goal"] == [135, 80, 20]
