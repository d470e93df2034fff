"""The MFAC family (SPEC 6) through the SIL: `python -m sil track --form pfdl|ffdl|mimo ...` runs
navctl-node's tracking task on the family against a plant process (the SPEC 2.3 plant for the
SISO forms, mimo2 for m = 2 on the m-channel messages) over LCM, with the Python and the C plant:
the same bits as navctl-track with the same options; the family's options are in the hashed
configuration (a plant started with another form answers mismatch) and cfdl's is unchanged."""
import csv
import json
import subprocess
import sys

import pytest

from faultlib import env_for

from sil.plants import family
from sil.transport import lcm_bus, netns

ITER = 3  # iterations per run: enough to compare, short enough for the test budget

pytestmark = pytest.mark.usefixtures("need_netns")  # tests/conftest.py

FORMS = {"pfdl": ["--form", "pfdl", "--L", "3"],
         "ffdl": ["--form", "ffdl", "--Ly", "1", "--Lu", "2"],
         "mimo": ["--form", "mimo", "--m", "2"]}


def sil(bindir, root, out, *args, check_rc=None, timeout=180):
    p = subprocess.run([sys.executable, "-m", "sil", "track", *args, "--out", str(out), "--quiet"],
                       cwd=root, env=env_for(bindir), capture_output=True, text=True, timeout=timeout)
    if check_rc is not None:
        assert p.returncode == check_rc, (p.returncode, p.stdout[-3000:], p.stderr[-3000:])
    return p


def metrics(out):
    return json.loads((out / "metrics.json").read_text())


def track_rows(bindir, tmp_path, *args):
    """navctl-track's CSV rows (every column as float) with the same options."""
    path = tmp_path / "track.csv"
    p = subprocess.run([str(bindir / "navctl-track"), *args, "--csv", str(path), "--quiet"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def payloads(log, channels=None):
    """(channel, payload) of a log in order, re-sends and node status aside."""
    seen, out = set(), []
    for ch, data, _ in lcm_bus.read_log(log):
        if ch == lcm_bus.CH_NODE_STATUS or (channels and ch not in channels):
            continue
        if (ch, data) in seen:
            continue
        seen.add((ch, data))
        out.append((ch, data))
    return out


# ------------------------------------------------------------------ bit-for-bit results
@pytest.mark.parametrize("impl", ["python", "c"])
@pytest.mark.parametrize("q", [None, "0.1"])
@pytest.mark.parametrize("law", ["conventional", "exponential"])
@pytest.mark.parametrize("form", sorted(FORMS))
def test_family_sil_equals_navctl_track(bindir, root, tmp_path, form, law, q, impl):
    opts = FORMS[form] + ["--law", law, "--iterations", str(ITER)] + (["--q", q] if q else [])
    out = tmp_path / "run"
    sil_csv = tmp_path / "sil.csv"
    sil(bindir, root, out, *opts, "--plant-impl", impl, "--csv", str(sil_csv), check_rc=0)
    rows = track_rows(bindir, tmp_path, *opts)
    m = metrics(out)
    assert m["status"] == "done" and m["exit_code"] == 0 and m["plant_exit_code"] == 0
    assert len(m["mse"]) == ITER
    assert m["mse"] == [r["mse"] for r in rows]  # float equality: bit for bit
    assert m["max_abs_e"] == [r["max_abs_e"] for r in rows]
    assert m["node_mse_agrees"] is True
    assert m["form"] == form
    if form == "mimo":
        assert m["m"] == 2
        for i in (1, 2):
            assert m[f"mse_{i}"] == [r[f"mse_{i}"] for r in rows]
    # sil track --csv writes navctl-track's columns and digits
    track_csv = (tmp_path / "track.csv").read_text()
    assert sil_csv.read_text() == track_csv
    # the hash the node sent in START covers the family's options
    fam = family.check({"form": form, "q": float(q) if q else None,
                        **{k[2:]: int(v) for k, v in zip(FORMS[form][2::2], FORMS[form][3::2])}})
    text = lcm_bus.track_config_text(500, ITER, m["experiment_id"], family.text_of(fam))
    assert m["config_hash"] == f"{lcm_bus.fnv1a64(text):016x}"


def test_mimo_runs_on_the_m_channel_messages(bindir, root, tmp_path):
    runs = {}
    for impl in ("python", "c"):
        out = tmp_path / impl
        sil(bindir, root, out, "--form", "mimo", "--m", "2", "--Phi1", "0.4,0.05,-0.05,0.4",
            "--phi-max", "4", "--iterations", "2", "--plant-impl", impl, check_rc=0)
        runs[impl] = out
    chans = [ch for ch, _ in payloads(runs["python"] / "node.lcmlog")]
    assert chans.count(lcm_bus.CH_TRACK_CMD_M) == 2 * 500
    assert chans.count(lcm_bus.CH_TRACK_STATE_M) == 2 * 501
    assert lcm_bus.CH_TRACK_CMD not in chans and lcm_bus.CH_TRACK_STATE not in chans
    msgs = lcm_bus.types(bindir)
    st = [msgs.tracker_state_m_t.decode(d) for ch, d in payloads(runs["python"] / "node.lcmlog")
          if ch == lcm_bus.CH_TRACK_STATE_M]
    assert all(s.m == 2 and s.y[2:] == (0.0, 0.0) and s.yd[2:] == (0.0, 0.0) for s in st)
    # the Python and the C plant: every message the node received and sent, byte for byte
    assert payloads(runs["python"] / "node.lcmlog") == payloads(runs["c"] / "node.lcmlog")
    assert metrics(runs["python"])["mse_2"] == metrics(runs["c"])["mse_2"]
    rows = track_rows(bindir, tmp_path, "--form", "mimo", "--m", "2", "--Phi1",
                      "0.4,0.05,-0.05,0.4", "--phi-max", "4", "--iterations", "2")
    assert metrics(runs["c"])["mse"] == [r["mse"] for r in rows]


def test_siso_forms_use_the_scalar_messages(bindir, root, tmp_path):
    out = tmp_path / "run"
    sil(bindir, root, out, "--form", "pfdl", "--L", "2", "--iterations", "1", check_rc=0)
    chans = {ch for ch, _ in payloads(out / "node.lcmlog")}
    assert lcm_bus.CH_TRACK_CMD in chans and lcm_bus.CH_TRACK_STATE in chans
    assert lcm_bus.CH_TRACK_CMD_M not in chans and lcm_bus.CH_TRACK_STATE_M not in chans


def test_cfdl_hash_and_settings_unchanged(bindir, root, tmp_path):
    """cfdl (also --form cfdl given) hashes section 1's text and keeps its settings."""
    from sil import track
    assert lcm_bus.track_config_text(500, 3, "x") == "navctl.track/1;K=500;iterations=3;experiment=x"
    assert track.effective({}, {"form": "cfdl"}) == track.effective({}, {})
    assert track.experiment_id(track.effective({}, {"form": "cfdl"})) == \
        track.experiment_id(track.effective({}, {}))
    out = tmp_path / "run"
    sil(bindir, root, out, "--form", "cfdl", "--iterations", "1", check_rc=0)
    m = metrics(out)
    assert "form" not in m and "form" not in m["config"]
    text = lcm_bus.track_config_text(500, 1, m["experiment_id"])
    assert m["config_hash"] == f"{lcm_bus.fnv1a64(text):016x}"


# ------------------------------------------------------------------ the hash covers the form
def launch(bindir, tmp_path, node, plant):
    spec = {"dir": str(tmp_path), "primary": "node", "grace_s": 5.0, "procs": [
        {"name": "plant", "argv": plant, "stdout": str(tmp_path / "plant.out"),
         "stderr": str(tmp_path / "plant.err"), "ready_file": str(tmp_path / "plant.ready")},
        {"name": "node", "argv": node, "stdout": str(tmp_path / "node.out"),
         "stderr": str(tmp_path / "node.err")}]}
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    subprocess.run(netns.wrap([sys.executable, "-m", "sil.transport.lcm_bus", "launch",
                               str(tmp_path / "spec.json")]), env=netns.child_env(env_for(bindir)),
                   capture_output=True, text=True, timeout=60)
    return json.loads((tmp_path / "exit.json").read_text())


@pytest.mark.parametrize("impl", ["python", "c"])
@pytest.mark.parametrize("node_opts,plant_opts", [
    ({"form": "pfdl", "L": 3}, {"form": "pfdl", "L": 2}),
    ({"form": "pfdl", "L": 3}, {"form": "ffdl", "Ly": 0, "Lu": 3}),
    ({}, {"form": "pfdl", "L": 1}),                       # cfdl node, family plant
    ({"form": "pfdl", "L": 1}, {}),                       # and the other way round
    ({"form": "ffdl", "Ly": 1, "Lu": 2}, {"form": "ffdl", "Ly": 1, "Lu": 2, "q": 0.1}),
    ({"form": "mimo", "m": 2}, {"form": "mimo", "m": 2, "phi_max": 3.0}),
])
def test_plant_with_another_form_answers_mismatch(bindir, tmp_path, node_opts, plant_opts, impl):
    from sil import track
    base = {"K": 20, "iterations": 2, "plant_impl": impl}
    nexp = track.effective({}, {**base, **node_opts})
    pexp = track.effective({}, {**base, **plant_opts})
    node = track.node_argv(bindir, nexp, tmp_path, "x", lcm_bus.DEFAULT_URL)
    plant = track.plant_argv(bindir, pexp, tmp_path, "x", lcm_bus.DEFAULT_URL)
    rcs = launch(bindir, tmp_path, node, plant)
    assert rcs == {"node": 6, "plant": 6}, ((tmp_path / "node.err").read_text(),
                                            (tmp_path / "plant.err").read_text())
    assert "configuration mismatch" in (tmp_path / "node.err").read_text()
    assert "configuration mismatch" in (tmp_path / "plant.err").read_text()
    cmds = payloads(tmp_path / "node.lcmlog", {lcm_bus.CH_TRACK_CMD, lcm_bus.CH_TRACK_CMD_M})
    assert cmds == []  # nothing ran


# ------------------------------------------------------------------ configuration errors
@pytest.mark.parametrize("args,word", [
    (["--form", "pfdl", "--m", "2"], "m"),                 # an option of another form
    (["--L", "2"], "L"),                                    # cfdl has no L
    (["--form", "ffdl", "--Phi1", "1,0,0,1"], "Phi1"),
    (["--form", "mimo", "--m", "3"], "plant"),              # no benchmark plant for m = 3
    (["--form", "mimo", "--m", "2", "--plant", "paper"], "plant"),
    (["--plant", "mimo2"], "plant"),                        # cfdl on the 2 x 2 plant
    (["--form", "pfdl", "--rho-vec", "1,x"], "rho_vec"),
])
def test_family_option_errors_exit_2(bindir, root, tmp_path, args, word):
    p = sil(bindir, root, tmp_path / "run", *args, "--iterations", "1")
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert word in p.stderr


@pytest.mark.parametrize("args,param", [
    (["--form", "pfdl", "--L", "9"], "L"),                  # SPEC 6.7's ranges: the node's
    (["--form", "mimo", "--m", "2", "--q", "0.3"], "q"),
])
def test_family_value_rejected_by_the_node_names_it(bindir, root, tmp_path, args, param):
    p = sil(bindir, root, tmp_path / "run", *args, "--iterations", "1")
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert f"invalid parameter {param}" in p.stderr


def test_family_divergence_sends_the_safe_command(bindir, root, tmp_path):
    """y_1 of mimo2 leaves the limit: the m-channel safe command (every u_i = 0), exit 3, at
    the step navctl-track reports ((n, k): k the step whose output y[k+1] failed)."""
    out = tmp_path / "run"
    args = ["--form", "mimo", "--m", "2", "--diverge-limit", "0.9", "--iterations", "5"]
    p = sil(bindir, root, out, *args)
    assert p.returncode == 3, (p.stdout, p.stderr)
    m = metrics(out)
    assert m["status"] == "diverged" and m["mse"] == []
    t = subprocess.run([str(bindir / "navctl-track"), *args, "--quiet"], capture_output=True,
                       text=True, timeout=60)
    assert t.returncode == 3
    k = int(t.stdout.split(" k ")[1].split()[0])
    assert m["safe_commands"] == [{"iteration": 1, "k": k + 1, "u": [0.0, 0.0], "status": 1}]
    assert "diverged" in p.stderr


@pytest.mark.parametrize("impl", ["python", "c"])
def test_mimo2_book_variant_and_experiment_file(bindir, root, tmp_path, impl):
    """--plant mimo2-book (SPEC 6.9's book outputs), and the family's keys in an experiment
    file (a vector as a list or as text): navctl-track's bits."""
    out = tmp_path / "book"
    sil(bindir, root, out, "--form", "mimo", "--m", "2", "--plant", "mimo2-book", "--iterations",
        "2", "--plant-impl", impl, check_rc=0)
    rows = track_rows(bindir, tmp_path, "--form", "mimo", "--m", "2", "--plant", "mimo2-book",
                      "--iterations", "2")
    assert metrics(out)["mse_1"] == [r["mse_1"] for r in rows]
    assert metrics(out)["config"]["plant"] == "mimo2-book"
    exp = tmp_path / "exp.json"
    exp.write_text(json.dumps({"form": "pfdl", "L": 2, "rho_vec": [0.2, 0.1], "phi_init": "0.4,0.05",
                               "iterations": 2, "law": "exponential", "plant_impl": impl}))
    out = tmp_path / "file"
    sil(bindir, root, out, str(exp), check_rc=0)
    rows = track_rows(bindir, tmp_path, "--form", "pfdl", "--L", "2", "--rho-vec", "0.2,0.1",
                      "--phi-init", "0.4,0.05", "--iterations", "2", "--law", "exponential")
    assert metrics(out)["mse"] == [r["mse"] for r in rows]
    assert metrics(out)["config"]["rho_vec"] == [0.2, 0.1]
