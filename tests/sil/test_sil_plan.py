"""The planner through the SIL (navctl-node --mode plan + the robot plant over LCM in a private
network namespace): the same paths and metrics as navctl-plan bit for bit for every public
scenario and method, the Python metrics of the logged path equal to the node's, exit codes,
bad files naming the field, the log readers."""
import concurrent.futures
import csv
import json
import math
import os
import subprocess
import sys

import pytest

from faultlib import env_for

from sil import plan as sil_plan
from sil import scenario as scn_mod
from sil.transport import lcm_bus, netns
from sil.logs.readers import read_plan_log, read_track_log
from sil.logs.pathmetrics import path_metrics

SCENARIOS = ["concave", "I", "L", "U", "3D-1", "3D-2", "3D-3"]
METHODS = ["traditional", "gnron", "conv_vt", "exp_vt"]
PLAN_KEYS = {"scenario", "method", "status", "iterations", "length", "min_dist", "turn_deg",
             "turns", "turns_by_deg", "Q", "n_vt", "vt_steps", "path"}
FLOATS = ("length", "min_dist", "turn_deg", "Q")
INTS = ("iterations", "turns", "n_vt")


pytestmark = pytest.mark.usefixtures("need_netns")  # tests/conftest.py


def hexf(x):
    return None if x is None else float(x).hex()


def navctl_plan(bindir, root, name, method, *args):
    p = subprocess.run([str(bindir / "navctl-plan"), str(root / "sil" / "scenarios" / f"{name}.json"),
                        "--method", method, "--json", "-", *args], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode in (0, 1), p.stderr
    return p.returncode, json.loads(p.stdout)


@pytest.fixture(scope="module")
def runs(bindir, root, tmp_path_factory):
    """Every public scenario x method through the SIL (two runs at a time, each in its own
    namespace) and through navctl-plan: {(name, method): (sil metrics, run dir, rc, ref)}."""
    base = tmp_path_factory.mktemp("sil-plan")

    def one(key):
        name, method = key
        d = base / f"{name}-{method}"
        m = sil_plan.run_plan(name, method, d, bindir)
        rc, ref = navctl_plan(bindir, root, name, method)
        dc = base / f"{name}-{method}-c"  # the same run with the C twin of the robot plant
        mc = sil_plan.run_plan(name, method, dc, bindir, plant_impl="c")
        return key, (m, d, rc, ref, mc, dc)

    keys = [(s, m) for s in SCENARIOS for m in METHODS]
    with concurrent.futures.ThreadPoolExecutor(2) as ex:
        return dict(ex.map(one, keys))


# ------------------------------------------------------------------ bit for bit
@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("method", METHODS)
def test_sil_plan_equals_navctl_plan_bit_for_bit(runs, name, method):
    m, d, rc, ref = runs[(name, method)][:4]
    assert m["exit_code"] == rc, (m.get("error"), (d / "node.err").read_text())
    assert m["plant_exit_code"] == 0
    assert PLAN_KEYS <= set(m)
    assert json.loads((d / "metrics.json").read_text()) == m  # the returned dict is the file
    for k in ("scenario", "method", "status", "turns_by_deg", "vt_steps") + INTS:
        assert m[k] == ref[k], k
    for k in FLOATS:
        assert hexf(m[k]) == hexf(ref[k]), k
    assert len(m["path"]) == len(ref["path"])
    for a, b in zip(m["path"], ref["path"]):
        assert [hexf(v) for v in a] == [hexf(v) for v in b]
    assert m["node_metrics"] is True
    assert m["counters"]["resends"] + m["counters"]["malformed"] + m["counters"]["timeouts"] == 0
    for f in ("node.lcmlog", "plant.lcmlog", "summary.txt", "task.json", "config.json"):
        assert (d / f).is_file(), f
    assert (d / "summary.txt").read_text().startswith(f"status {ref['status']} ")
    task = json.loads((d / "task.json").read_text())
    assert "points" not in task and "cylinders" not in task  # the node never sees obstacles


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("method", METHODS)
def test_python_metrics_of_logged_path_equal_nodes(runs, bindir, root, name, method):
    m, d = runs[(name, method)][:2]
    assert m["python_metrics_agree"] is True
    scn = scn_mod.load(root / "sil" / "scenarios" / f"{name}.json", method)
    lg = read_plan_log(d / "node.lcmlog", bindir, goal=scn.goal)
    node = lg["result"]
    py = path_metrics(lg["path_list"], lg["clearance_list"], scn.planner["turn_deg"],
                      lg["iterations"], lg["vt_steps"])
    for k in ("length", "min_dist", "Q"):
        assert hexf(py[k]) == hexf(node[k]) == hexf(m[k]), k
    for k in INTS + ("turns_by_deg", "vt_steps"):
        assert py[k] == node[k] == m[k], k
    # clearances in the log are the world's (sil.scenario), not derived from the sources
    for p, c in zip(lg["path_list"], lg["clearance_list"]):
        assert hexf(c) == hexf(scn_mod.world_clearance(scn, p + [0.0] * (3 - len(p))))
    # the readers' arrays agree with the metrics
    assert lg["path"].shape == (len(m["path"]), scn.dim)
    assert lg["vt_positions"].shape == (m["n_vt"], scn.dim)
    assert lg["status"] == m["status"]
    moves = int((lg["commands"]["status"] == 0).sum())
    assert moves == len(m["path"]) - 1 - (1 if m["status"] == "reached" else 0)
    assert node["collisions"] == int(lg["collision"].sum())


def plant_replies(log):
    """(channel, bytes) of every message the plant sent (its own event log), in order; a
    re-sent reply (the node re-sent its request under load) counted once."""
    import lcm
    out = []
    for ev in lcm.EventLog(str(log), "r"):
        if ev.channel in (lcm_bus.CH_RUN_PLANT, "NAVCTL_PLAN_STATE"):
            msg = (ev.channel, bytes(ev.data))
            if not out or out[-1] != msg:
                out.append(msg)
    return out


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("method", METHODS)
def test_c_robot_plant_same_bits_as_python_plant(runs, name, method):
    """--plant-impl c (navctl-robot-plant, sil/plants/lockstep): the same metrics and path bits
    as the Python plant, and the same reply bytes, message for message."""
    m, d, rc, ref, mc, dc = runs[(name, method)]
    assert mc["exit_code"] == m["exit_code"] == rc, (mc.get("error"), (dc / "node.err").read_text())
    assert mc["plant_exit_code"] == 0, (dc / "plant.err").read_text()
    assert mc["plant_impl"] == "c" and m["plant_impl"] == "python"
    for k in ("scenario", "method", "status", "turns_by_deg", "vt_steps", "collisions",
              "first_collision_j", "python_metrics_agree", "config_hash") + INTS:
        assert mc[k] == m[k], k
    for k in FLOATS:
        assert hexf(mc[k]) == hexf(m[k]), k
    assert [[hexf(v) for v in p] for p in mc["path"]] == [[hexf(v) for v in p] for p in m["path"]]
    py, c = plant_replies(d / "plant.lcmlog"), plant_replies(dc / "plant.lcmlog")
    assert len(c) == len(py) > 2
    assert c == py  # every ACK and state, byte for byte


# ------------------------------------------------------------------ the command line
def sil_cli(bindir, root, *args, timeout=120):
    return subprocess.run([sys.executable, "-m", "sil", "plan", *map(str, args)], cwd=root,
                          env=env_for(bindir), capture_output=True, text=True, timeout=timeout)


def test_cli_json_and_exit_codes(bindir, root, tmp_path):
    out = tmp_path / "a"
    p = sil_cli(bindir, root, "sil/scenarios/3D-3.json", "--out", out, "--json", "-", "--method", "exp_vt")
    assert p.returncode == 0, p.stderr
    j = json.loads(p.stdout)
    assert set(j) == PLAN_KEYS
    _, ref = navctl_plan(bindir, root, "3D-3", "exp_vt")
    assert j == ref  # numbers equal (navctl-plan writes 0 for 0.0); bits checked above for all runs
    # not reached: exit 1, metrics.json still written (options in any order, --set as navctl-plan)
    out = tmp_path / "b"
    p = sil_cli(bindir, root, "--set", "J=7", "--method", "gnron", "U", "--out", out, "--quiet")
    assert p.returncode == 1, p.stderr
    m = json.loads((out / "metrics.json").read_text())
    rc, ref = navctl_plan(bindir, root, "U", "gnron", "--set", "J=7")
    assert rc == 1 and m["status"] == ref["status"] == "max_steps" and m["iterations"] == 7
    assert [[hexf(v) for v in q] for q in m["path"]] == [[hexf(v) for v in q] for q in ref["path"]]
    assert p.stdout.startswith("status max_steps scenario U method gnron")


def bad_file(tmp_path, **change):
    doc = {"name": "t", "dim": 2, "start": [4, 4], "goal": [10, 10], "points": [[6, 9], [7, 8]],
           "planner": {"kappa": 50, "beta": 5, "Po": 1.5, "step": 0.2, "J": 600, "alpha": 0.3}}
    for k, v in change.items():
        if k.startswith("planner_"):
            doc["planner"][k[8:]] = v
        elif v is None:
            del doc[k]
        else:
            doc[k] = v
    path = tmp_path / f"bad-{len(list(tmp_path.iterdir()))}.json"
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize("change,field", [
    ({"planner_kappa": -1}, "planner.kappa: must be > 0"),
    ({"planner_Pox": 1}, "planner.Pox: unknown key"),
    ({"start": None}, "start: missing required key"),
    ({"goal": [6, 9]}, "goal: on obstacle points[0]"),
    ({"points": [[1, 2, 3]]}, "points[0]: must be an array of 2 numbers"),
])
def test_bad_scenario_file_exits_2_naming_the_field(bindir, root, tmp_path, change, field):
    path = bad_file(tmp_path, **change)
    out = tmp_path / "run"
    p = sil_cli(bindir, root, path, "--method", "exp_vt", "--out", out)
    assert p.returncode == 2
    assert field in p.stderr, p.stderr
    assert not out.exists()  # nothing ran


@pytest.mark.parametrize("args,text", [
    (["--method", "nope"], "--method"),
    (["--method", "exp_vt", "--set", "J=0"], "planner.J"),
    (["--method", "exp_vt", "--set", "kappa"], "NAME=VALUE"),
    (["--method", "exp_vt", "--plant-impl", "fortran"], "plant-impl"),
    (["--method", "exp_vt", "--target", "m4f", "--plant-impl", "c"], "--plant-impl c"),
    (["--bogus"], ""),
])
def test_bad_options_exit_2(bindir, root, tmp_path, args, text):
    p = sil_cli(bindir, root, "concave", *args, "--out", tmp_path / "run")
    assert p.returncode == 2
    assert text in p.stderr


def test_node_takes_no_obstacles_and_names_the_field(bindir, root, tmp_path):
    node = str(bindir / "navctl-node")
    p = subprocess.run([node, "--mode", "plan", "--task", str(root / "sil/scenarios/concave.json"),
                        "--method", "exp_vt"], capture_output=True, text=True, timeout=30)
    assert p.returncode == 2 and "points: the node is not given obstacles" in p.stderr
    task = tmp_path / "task.json"
    task.write_text(json.dumps({"name": "t", "dim": 2, "start": [0, 0], "goal": [1, 1],
                                "planner": {"kappa": 1, "beta": 1, "Po": 1, "step": 0.1, "J": 10,
                                            "alpha": 0.5, "lm_cos": 2}}))
    p = subprocess.run([node, "--mode", "plan", "--task", str(task), "--method", "conv_vt"],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 2 and "planner.lm_cos" in p.stderr
    p = subprocess.run([node, "--mode", "plan", "--method", "conv_vt"], capture_output=True, text=True)
    assert p.returncode == 2 and "--task" in p.stderr
    p = subprocess.run([node, "--mode", "plan", "--help"], capture_output=True, text=True)
    assert p.returncode == 0 and "--task FILE" in p.stdout and "--method" in p.stdout
    p = subprocess.run([node, "--mode", "fly"], capture_output=True, text=True)
    assert p.returncode == 2


def test_node_without_plant_is_plant_lost(bindir, root, tmp_path):
    """No plant on the bus: re-sends, then the safe command (hold), STOP(4), the result."""
    task = tmp_path / "task.json"
    scn = scn_mod.load(root / "sil/scenarios/I.json", "exp_vt")
    task.write_text(json.dumps(sil_plan.task_of(scn)))
    log = tmp_path / "node.lcmlog"
    cmd = netns.wrap([str(bindir / "navctl-node"), "--mode", "plan", "--task", str(task),
                      "--method", "exp_vt", "--resend-ms", "50", "--timeout-ms", "400",
                      "--log", str(log), "--quiet"])
    p = subprocess.run(cmd, env=netns.child_env(env_for(bindir)), capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 4, p.stderr
    assert "plant lost" in p.stderr
    lg = read_plan_log(log, bindir)
    assert lg["result"]["exit_code"] == 4 and lg["result"]["status"] == "unfinished"
    assert lg["counters"]["timeouts"] == 1 and lg["counters"]["resends"] >= 5
    assert [c["status"] for c in lg["safe_commands"]] == [4]
    assert lg["path"].shape == (0, 2)


def test_stopped_plant_changes_nothing(bindir, root, tmp_path):
    """SIGSTOP of the robot plant for 1 s mid-plan, then SIGCONT: re-sends and duplicate answers,
    the same path and metrics."""
    import signal
    import time
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "sil", "plan", "L", "--method", "traditional",
                             "--out", str(out), "--quiet"], cwd=root, env=env_for(bindir),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    log = out / "node.lcmlog"
    limit = time.monotonic() + 30
    while time.monotonic() < limit and not (log.is_file() and log.stat().st_size > 200_000):
        time.sleep(0.005)  # about 30 steps exchanged (a state is 6 kB)
    pid = int((out / "plant.pid").read_text())
    os.kill(pid, signal.SIGSTOP)
    time.sleep(1.0)
    os.kill(pid, signal.SIGCONT)
    proc.communicate(timeout=120)
    assert proc.returncode == 1  # traditional on L: max_steps
    m = json.loads((out / "metrics.json").read_text())
    rc, ref = navctl_plan(bindir, root, "L", "traditional")
    assert [[hexf(v) for v in q] for q in m["path"]] == [[hexf(v) for v in q] for q in ref["path"]]
    assert hexf(m["length"]) == hexf(ref["length"]) and m["turns"] == ref["turns"]
    assert m["counters"]["resends"] >= 1, m["counters"]  # the stop happened mid-run
    assert m["counters"]["timeouts"] == 0


# ------------------------------------------------------------------ the tracker log reader
def test_read_track_log_matches_navctl_track_trace(bindir, root, tmp_path):
    out = tmp_path / "track"
    p = subprocess.run([sys.executable, "-m", "sil", "track", "--iterations", "2", "--K", "60",
                        "--out", str(out), "--quiet"], cwd=root, env=env_for(bindir),
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    trace = tmp_path / "trace.csv"
    subprocess.run([str(bindir / "navctl-track"), "--iterations", "2", "--K", "60", "--trace",
                    str(trace), "--quiet"], check=True, capture_output=True, timeout=60)
    with open(trace, newline="") as f:
        rows = list(csv.DictReader(f))
    t = read_track_log(out / "node.lcmlog", bindir)
    assert sorted(t) == [1, 2]
    for n in (1, 2):
        want = [r for r in rows if int(r["iteration"]) == n]
        assert len(t[n]["y"]) == 61 and len(t[n]["u"]) == 60
        assert [hexf(v) for v in t[n]["y"]] == [hexf(float(r["y"])) for r in want]
        assert [hexf(v) for v in t[n]["u"]] == [hexf(float(r["u"])) for r in want[:60]]
        assert math.isnan(t[n]["yd"][0])
        assert [hexf(v) for v in t[n]["yd"][1:]] == [hexf(float(r["yd"])) for r in want[1:]]
