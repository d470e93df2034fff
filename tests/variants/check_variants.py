"""Issue 9 item 3: the tracker experiment and every public planner scenario with portable math
give the libm results within the documented tolerances, and the same bits when run twice;
the float build matches the double build within its tolerances (SPEC section 5).

Run by `make test-variants` (needs the variant programs of mk/variants.mk; NAVCTL_BUILD = the
build folder). Not collected by the plain `pytest tests` run (file name is not test_*.py).

Tolerances (README "Real type and portable math"; measured on x86-64 glibc in brackets):
  tracker, MSE and max|e| of each of 100 iterations, relative:
    double nmath vs double libm   1e-12  [4.5e-16]
    float nmath vs float libm     1e-4   [8.2e-6]
    float vs double (either math) 2e-4   [2.4e-5]
  planner, every scenario x method: status, iterations, turns (at turn_deg), number and steps
  of the virtual targets equal; turns at each of 5/10/20/30/45 degrees equal between the math
  options, within 1 between float and double; length, min_dist, Q relative:
    double nmath vs double libm   1e-12  [0], path points 1e-9 absolute [7.1e-15]
    float nmath vs float libm     1e-4   [0]
    float vs double               2e-4   [2.7e-5]
"""
import csv
import json
import math
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent.parent
BUILD = pathlib.Path(os.environ.get("NAVCTL_BUILD", ROOT / "build"))
TREES = {"double-libm": BUILD / "host", "float-libm": BUILD / "float",
         "double-nmath": BUILD / "pmath", "float-nmath": BUILD / "float-pmath"}
LAWS = ("conventional", "exponential")
SCENARIOS = sorted(p.stem for p in (ROOT / "sil" / "scenarios").glob("*.json"))
METHODS = ("traditional", "gnron", "conv_vt", "exp_vt")
# (variant, reference, relative tolerance of the reals, absolute tolerance of path points)
PAIRS = [("double-nmath", "double-libm", 1e-12, 1e-9), ("float-nmath", "float-libm", 1e-4, None),
         ("float-libm", "double-libm", 2e-4, None), ("float-nmath", "double-nmath", 2e-4, None)]


def track(variant, law, out):
    exe = TREES[variant] / "bin" / "navctl-track"
    p = subprocess.run([str(exe), "--law", law, "--iterations", "100", "--csv", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, (variant, law, p.stdout, p.stderr)
    rows = list(csv.reader(open(out)))[1:]
    return [(float(r[1]), float(r[2])) for r in rows]


def plan(variant, scen, method, out):
    exe = TREES[variant] / "bin" / "navctl-plan"
    p = subprocess.run([str(exe), str(ROOT / "sil" / "scenarios" / f"{scen}.json"), "--method", method,
                        "--json", str(out)], capture_output=True, text=True, timeout=300)
    assert p.returncode in (0, 1), (variant, scen, method, p.stdout, p.stderr)
    return json.loads(out.read_text())


def rel(a, b):
    if a is None or b is None:
        return 0.0 if a == b else math.inf
    return abs(a - b) / abs(b) if b != 0 else abs(a)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    d = tmp_path_factory.mktemp("variants")
    tr = {(v, law): track(v, law, d / f"{v}-{law}.csv") for v in TREES for law in LAWS}
    pl = {(v, s, m): plan(v, s, m, d / f"{v}-{s}-{m}.json") for v in TREES for s in SCENARIOS for m in METHODS}
    return tr, pl


@pytest.mark.parametrize("variant,ref,tol,_", PAIRS)
@pytest.mark.parametrize("law", LAWS)
def test_tracker_within_tolerance(results, variant, ref, tol, _, law):
    tr, _pl = results
    got, want = tr[(variant, law)], tr[(ref, law)]
    assert len(got) == len(want) == 100
    worst = max(max(rel(g[0], w[0]), rel(g[1], w[1])) for g, w in zip(got, want))
    assert worst <= tol, (variant, ref, law, worst)


@pytest.mark.parametrize("variant,ref,tol,path_tol", PAIRS)
def test_planner_within_tolerance(results, variant, ref, tol, path_tol):
    _tr, pl = results
    assert SCENARIOS, "no public scenarios found"
    for s in SCENARIOS:
        for m in METHODS:
            g, w = pl[(variant, s, m)], pl[(ref, s, m)]
            for k in ("status", "iterations", "turns", "n_vt", "vt_steps"):
                assert g[k] == w[k], (variant, ref, s, m, k, g[k], w[k])
            # float vs double: a heading change within float rounding of a threshold may count
            # on either side (3D-2 traditional at 5 degrees): counts per threshold within 1
            slack = 0 if variant.split("-")[0] == ref.split("-")[0] else 1
            assert g["turns_by_deg"].keys() == w["turns_by_deg"].keys()
            for k in g["turns_by_deg"]:
                assert abs(g["turns_by_deg"][k] - w["turns_by_deg"][k]) <= slack, (variant, ref, s, m, k)
            for k in ("length", "min_dist", "Q"):
                assert rel(g[k], w[k]) <= tol, (variant, ref, s, m, k, g[k], w[k])
            if path_tol is not None:
                assert len(g["path"]) == len(w["path"]), (s, m)
                d = max(abs(a - b) for p, q in zip(g["path"], w["path"]) for a, b in zip(p, q))
                assert d <= path_tol, (variant, ref, s, m, d)


@pytest.mark.parametrize("variant", ["double-nmath", "float-nmath"])
def test_portable_runs_twice_same_bits(tmp_path, variant):
    for law in LAWS:
        a, b = tmp_path / f"a-{law}.csv", tmp_path / f"b-{law}.csv"
        track(variant, law, a)
        track(variant, law, b)
        assert a.read_bytes() == b.read_bytes(), (variant, law)
    for s in ("concave", "3D-1"):
        for m in ("conv_vt", "exp_vt"):
            a, b = tmp_path / f"a-{s}-{m}.json", tmp_path / f"b-{s}-{m}.json"
            plan(variant, s, m, a)
            plan(variant, s, m, b)
            assert a.read_bytes() == b.read_bytes(), (variant, s, m)
