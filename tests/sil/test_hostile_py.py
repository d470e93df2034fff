"""Hostile input and signals for the Python side (issue 18): `python -m sil track`, `sil plan`,
`sil navigate` and `tools.replay` refuse unbounded or special files, deep/odd JSON, duplicate
keys and bad output paths with exit 2 and a message (never a traceback), resolve the LCM URL as
liblcm does before the network rule, handle SIGTERM and SIGHUP as SIGINT (forwarded, run folder
written, exit 5, no orphan process), stop launching at once when a signal comes while the plant
starts, and say "log corrupt at byte N" or "not a tracking run" for a bad replay input."""
import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import pytest

from conftest import environment_missing
from faultlib import env_for

from sil import safeio
from sil.transport import lcm_bus

GOOD_SCN = {"name": "t", "dim": 2, "start": [4, 4], "goal": [10, 10], "points": [[6, 9], [7, 8]],
            "planner": {"kappa": 50, "beta": 5, "Po": 1.5, "step": 0.2, "J": 600, "alpha": 0.3}}
GOOD_EXP = {"K": 100, "iterations": 2}


def py(root, bindir, *args, timeout=30, env=None):
    return subprocess.run([sys.executable, *map(str, args)], cwd=root,
                          env=env or env_for(bindir), capture_output=True, text=True,
                          timeout=timeout)


def no_traceback(p, err=None):
    err = p.stderr if err is None else err
    assert "Traceback" not in err, err[-3000:]


def hostile_files(tmp_path, good: dict) -> dict:
    """name -> path of each hostile input file (good: the valid document to spoil)."""
    d = tmp_path / "hostile"
    d.mkdir()
    fifo = d / "fifo"
    os.mkfifo(fifo)
    huge = d / "huge.json"
    with open(huge, "wb") as f:
        f.truncate(safeio.FILE_MAX_BYTES + 1)
    text = json.dumps(good)
    files = {"devzero": pathlib.Path("/dev/zero"), "fifo": fifo, "huge": huge, "dir": d}
    for name, data in {
        "deep": b"[" * 100000 + b"]" * 100000,
        "deep_obj": b'{"a":' * 100000 + b"1" + b"}" * 100000,
        "utf8": text.encode()[:-1] + b', "name": "\xff\xfe"}',
        "bigint": (text[:-1] + ', "K": ' + "9" * 5000 + "}").encode(),
        "dupkey": (text[:-1] + ', "' + next(iter(good)) + '": ' + json.dumps(good[next(iter(good))]) + "}").encode(),
        "bom": b"\xef\xbb\xbf" + text.encode(),
    }.items():
        p = d / f"{name}.json"
        p.write_bytes(data)
        files[name] = p
    return files


KINDS = ["devzero", "fifo", "huge", "dir", "deep", "deep_obj", "utf8", "bigint", "dupkey", "bom"]


# ---------------------------------------------------------------- defects 1 and 6: input files
@pytest.mark.parametrize("kind", KINDS)
def test_sil_track_experiment_hostile(bindir, root, tmp_path, kind):
    f = hostile_files(tmp_path, GOOD_EXP)[kind]
    p = py(root, bindir, "-m", "sil", "track", f, "--out", tmp_path / "run", "--quiet")
    no_traceback(p)
    assert p.returncode == 2, (p.returncode, p.stderr[-2000:])
    assert p.stderr.startswith("sil track: ") and str(f) in p.stderr, p.stderr[-2000:]


@pytest.mark.parametrize("kind", KINDS)
def test_sil_plan_scenario_hostile(bindir, root, tmp_path, kind):
    f = hostile_files(tmp_path, GOOD_SCN)[kind]
    p = py(root, bindir, "-m", "sil", "plan", f, "--method", "gnron", "--out", tmp_path / "run",
           "--quiet")
    no_traceback(p)
    assert p.returncode == 2, (p.returncode, p.stderr[-2000:])
    assert p.stderr.startswith("sil plan: "), p.stderr[-2000:]


@pytest.mark.parametrize("kind", KINDS)
def test_sil_navigate_experiment_hostile(bindir, root, tmp_path, kind):
    f = hostile_files(tmp_path, {"laps": 2})[kind]
    p = py(root, bindir, "-m", "sil", "navigate", f, "--out", tmp_path / "run", "--quiet")
    no_traceback(p)
    assert p.returncode == 2, (p.returncode, p.stderr[-2000:])
    assert p.stderr.startswith("sil navigate: "), p.stderr[-2000:]


@pytest.mark.parametrize("kind", KINDS)
def test_replay_config_hostile(bindir, root, tmp_path, kind):
    f = hostile_files(tmp_path, {"K": 100})[kind]
    run = tmp_path / "run"
    run.mkdir()
    if kind == "dir":
        (run / "config.json").mkdir()
    else:
        os.symlink(f, run / "config.json")
    (run / "node.lcmlog").write_bytes(b"")
    p = py(root, bindir, "-m", "tools.replay", run, "--out", tmp_path / "rep")
    no_traceback(p)
    assert p.returncode == 2, (p.returncode, p.stderr[-2000:])
    assert p.stderr.startswith("replay: "), p.stderr[-2000:]


def test_strict_json_rules():
    """safeio.loads_strict: the C loader's rules (duplicates, depth 64) plus a digit limit."""
    assert safeio.loads_strict('{"a": [1, 2.5, "x", null, true]}') == {"a": [1, 2.5, "x", None, True]}
    assert safeio.loads_strict("[" * 65 + "]" * 65) is not None  # as json.c: depth 0..64
    for text, why in (("[" * 66 + "]" * 66, "nesting"), ('{"a": 1, "a": 2}', "duplicate key"),
                      ("1" * 5000, "digits"), ("\ufeff{}", "byte-order mark"), ("[1,]", "")):
        with pytest.raises(safeio.InputError) as ei:
            safeio.loads_strict(text)
        assert why in str(ei.value)
    # a string full of brackets is not nesting
    assert safeio.loads_strict('["' + "[" * 1000 + '"]') == ["[" * 1000]


# ---------------------------------------------------------------- defects 5 and 6: output paths
@pytest.mark.parametrize("cmd", ["track", "plan", "replay"])
@pytest.mark.parametrize("out", ["FILE", "/proc/x", "", "/proc/self/nope/x"])
def test_out_folder_checked(bindir, root, tmp_path, cmd, out):
    if out == "FILE":
        out = tmp_path / "a_file"
        out.write_text("keep\n")
    scn = tmp_path / "s.json"
    scn.write_text(json.dumps(GOOD_SCN))
    run = tmp_path / "run"
    run.mkdir()
    args = {"track": ["-m", "sil", "track", "--iterations", "1000"],
            "plan": ["-m", "sil", "plan", scn, "--method", "gnron"],
            "replay": ["-m", "tools.replay", run]}[cmd]
    t0 = time.monotonic()
    p = py(root, bindir, *args, "--out", out)
    no_traceback(p)
    assert p.returncode == 2, (p.returncode, p.stderr[-2000:])
    assert "--out" in p.stderr.splitlines()[0], p.stderr
    assert time.monotonic() - t0 < 20
    if isinstance(out, pathlib.Path):
        assert out.read_text() == "keep\n"


@pytest.mark.parametrize("opt", ["--csv", "--save-state"])
@pytest.mark.parametrize("bad", ["/proc/x.out", "DIR", ""])
def test_sil_track_output_options_checked_before_the_run(bindir, root, tmp_path, opt, bad):
    bad = tmp_path if bad == "DIR" else bad
    out = tmp_path / "run"
    p = py(root, bindir, "-m", "sil", "track", "--iterations", "1000", opt, bad, "--out", out,
           "--quiet")
    no_traceback(p)
    assert p.returncode == 2, (p.returncode, p.stderr[-2000:])
    assert opt in p.stderr.splitlines()[0], p.stderr
    assert not (out / "node.lcmlog").exists()  # nothing ran


def test_sil_plan_json_checked_before_the_run(bindir, root, tmp_path):
    scn = tmp_path / "s.json"
    scn.write_text(json.dumps(GOOD_SCN))
    out = tmp_path / "run"
    p = py(root, bindir, "-m", "sil", "plan", scn, "--method", "gnron", "--json", "/proc/x.json",
           "--out", out, "--quiet")
    no_traceback(p)
    assert p.returncode == 2 and "--json" in p.stderr.splitlines()[0], p.stderr
    assert not (out / "node.lcmlog").exists()


def test_output_path_rules(tmp_path):
    safeio.check_output(tmp_path / "new.txt", "--x")
    assert not (tmp_path / "new.txt").exists()
    for bad, why in ((tmp_path, "is a folder"), ("", "empty"), (tmp_path / "no" / "x", "folder"),
                     ("/proc/x.bin", "")):
        with pytest.raises(safeio.InputError) as ei:
            safeio.check_output(bad, "--x")
        assert why in str(ei.value) and "--x" in str(ei.value)
    safeio.check_out_dir(tmp_path / "d1" / "d2", "--out")
    assert (tmp_path / "d1" / "d2").is_dir()
    assert os.listdir(tmp_path / "d1" / "d2") == []


# ---------------------------------------------------------------- defect 2: the LCM URL
@pytest.mark.parametrize("url,env,expected", [
    ("", None, lcm_bus.LCM_LIB_DEFAULT_URL),
    ("", "", lcm_bus.LCM_LIB_DEFAULT_URL),
    ("", "udpm://239.255.76.69:7669?ttl=0", "udpm://239.255.76.69:7669?ttl=0"),
    (None, "memq://", "memq://"),
    ("memq://", "udpm://x", "memq://"),
])
def test_url_resolved_as_liblcm(monkeypatch, url, env, expected):
    monkeypatch.delenv("LCM_DEFAULT_URL", raising=False)
    if env is not None:
        monkeypatch.setenv("LCM_DEFAULT_URL", env)
    assert lcm_bus.resolve_url(url) == expected


@pytest.mark.parametrize("url,networked", [
    ("udpm://239.255.76.67:7667", True), ("mpudpm://239.255.76.67:7667", True),
    ("tcpq://127.0.0.1:7700", True), ("memq://", False), ("file:///tmp/x.log?mode=w", False),
])
def test_url_provider(url, networked):
    assert lcm_bus.url_networked(url) is networked


@pytest.mark.parametrize("url", ["bogus", "nope://x", "://", "udpm:/x"])
def test_bad_url_refused(url):
    with pytest.raises(ValueError):
        lcm_bus.url_networked(url)


def plant_argv(bindir, tmp_path, plant):
    """A Python plant's command line (robot and mecanum are given a small 2D world)."""
    argv = [sys.executable, "-m", f"sil.plants.{plant}", "--bin", str(bindir)]
    if plant != "tracking":
        scn = tmp_path / "world.json"
        scn.write_text(json.dumps(GOOD_SCN))
        argv.append(str(scn))
    return argv


def in_namespace_with_a_second_interface(argv, env):
    unshare = shutil.which("unshare")
    ip = shutil.which("ip") or "/usr/sbin/ip"
    if unshare is None or os.geteuid() != 0:
        environment_missing("needs root and unshare for a private namespace with two interfaces")
    script = f'{ip} link add x0 type ifb && {ip} link set x0 up && exec "$@"'
    p = subprocess.run([unshare, "--net", "sh", "-c", script, "sh", *map(str, argv)],
                       capture_output=True, text=True, timeout=120, env=env)
    if "x0 type ifb" in p.stderr or "Operation not permitted" in p.stderr:
        environment_missing(f"cannot make the test namespace: {p.stderr.strip()}")
    return p


@pytest.mark.parametrize("plant", ["tracking", "robot", "mecanum"])
@pytest.mark.parametrize("form", ["empty", "env", "env-empty", "mpudpm", "explicit", "absent"])
def test_python_plants_guard_every_url_form(bindir, root, tmp_path, plant, form):
    env = {k: v for k, v in env_for(bindir).items() if k not in ("LCM_DEFAULT_URL", "NAVCTL_ALLOW_NETWORK")}
    env["PYTHONPATH"] = str(root)
    url = {"empty": "", "env": "", "env-empty": "", "mpudpm": "mpudpm://239.255.76.67:7667",
           "explicit": "udpm://239.255.76.68:7668?ttl=0", "absent": None}[form]
    if form == "env":
        env["LCM_DEFAULT_URL"] = "udpm://239.255.76.69:7669?ttl=0"
    if form == "env-empty":
        env["LCM_DEFAULT_URL"] = ""
    argv = plant_argv(bindir, tmp_path, plant) + ["--start-timeout-ms", "100"]
    if url is not None:
        argv += ["--lcm-url", url]
    p = in_namespace_with_a_second_interface(argv, env)
    assert "refusing LCM" in p.stderr, (form, p.returncode, p.stderr[-2000:])
    assert p.returncode == 5


@pytest.mark.parametrize("plant", ["tracking", "robot", "mecanum"])
def test_python_plants_bad_url_exit_2(bindir, root, tmp_path, plant):
    p = py(root, bindir, *plant_argv(bindir, tmp_path, plant)[1:], "--lcm-url", "bogus")
    no_traceback(p)
    assert p.returncode == 2 and "--lcm-url" in p.stderr, p.stderr


# ---------------------------------------------------------------- defects 3 and 4: signals
def survivors(run_dir) -> list:
    """Live processes whose command line names run_dir (the launcher, node and plant do)."""
    out = []
    key = str(run_dir).encode()
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            cmd = pathlib.Path(f"/proc/{pid}/cmdline").read_bytes()
            st = pathlib.Path(f"/proc/{pid}/stat").read_text()
        except OSError:
            continue
        if key in cmd and st.split(")")[-1].split()[0] != "Z":
            out.append((int(pid), cmd.replace(b"\0", b" ")[:200]))
    return out


def wait_for(pred, timeout):
    limit = time.monotonic() + timeout
    while time.monotonic() < limit:
        if pred():
            return True
        time.sleep(0.002)
    return False


@pytest.fixture
def netns_ok():
    from conftest import need_private_netns
    need_private_netns()


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGHUP", "SIGINT"])
@pytest.mark.parametrize("cmd", ["track", "plan"])
def test_signal_to_the_runner_stops_everything(bindir, root, tmp_path, netns_ok, sig, cmd):
    """The runner alone is signalled (as by kill or a closed terminal): it forwards, the node
    sends the safe command and stops, the run folder is complete, exit 5, no orphan."""
    out = tmp_path / "run"
    if cmd == "track":
        args = ["-m", "sil", "track", "--iterations", "100000", "--K", "500"]
    else:
        d = json.loads(json.dumps(GOOD_SCN))
        d["planner"].update(step=1e-6, J=2000000000, goal_tol=1e-9)
        scn = tmp_path / "slow.json"
        scn.write_text(json.dumps(d))
        args = ["-m", "sil", "plan", scn, "--method", "gnron"]
    p = subprocess.Popen([sys.executable, *map(str, args), "--out", str(out), "--quiet"], cwd=root,
                         env=env_for(bindir), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    try:
        assert wait_for(lambda: (out / "node.lcmlog").is_file() and
                        (out / "node.lcmlog").stat().st_size > 20000, 30), "the run did not start"
        p.send_signal(getattr(signal, sig))
        _, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    no_traceback(p, err)
    assert p.returncode == 5, (p.returncode, err[-2000:])
    m = json.loads((out / "metrics.json").read_text())
    assert m["exit_code"] == 5
    assert (out / "summary.txt").read_text().strip()
    assert "interrupted" in (out / "node.err").read_text()
    assert wait_for(lambda: not survivors(out), 5), survivors(out)


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_signal_while_the_plant_starts_stops_at_once(bindir, root, tmp_path, netns_ok, sig):
    """A signal after the plant was launched and before it is ready: no node is launched, the
    runner exits 5 at once (not after the node's time-out) with its run folder."""
    out = tmp_path / "run"
    p = subprocess.Popen([sys.executable, "-m", "sil", "track", "--iterations", "5", "--K", "100",
                          "--out", str(out), "--quiet"], cwd=root, env=env_for(bindir),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert wait_for(lambda: (out / "plant.pid").is_file(), 30), "the plant was not launched"
        if (out / "plant.ready").exists():
            pytest.skip("the plant was ready before the signal could be sent")  # not seen here
        t0 = time.monotonic()
        p.send_signal(getattr(signal, sig))
        _, err = p.communicate(timeout=30)
        took = time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
    no_traceback(p, err)
    assert p.returncode == 5, (p.returncode, err[-2000:])
    assert took < 10.0, took  # (the defect: the node launched, its 5 s time-out, exit 4)
    assert not (out / "node.pid").exists(), "the node was launched after the signal"
    m = json.loads((out / "metrics.json").read_text())
    assert m["exit_code"] == 5 and "interrupted" in m.get("error", ""), m
    assert wait_for(lambda: not survivors(out), 5), survivors(out)


@pytest.mark.parametrize("plant", ["tracking", "robot", "mecanum"])
def test_python_plants_stop_on_hup(bindir, root, tmp_path, netns_ok, plant):
    """In a private namespace, a Python plant waiting for its node stops on SIGHUP (exit 5,
    its log closed) as on SIGTERM."""
    from sil.transport import netns
    ready = tmp_path / "ready"
    argv = netns.wrap(plant_argv(bindir, tmp_path, plant) +
                      ["--ready-file", str(ready), "--log", str(tmp_path / "p.lcmlog")])
    p = subprocess.Popen(argv, cwd=root, env=netns.child_env(env_for(bindir)),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert wait_for(ready.exists, 30), p.stderr.read() if p.poll() is not None else "no ready"
        p.send_signal(signal.SIGHUP)
        _, err = p.communicate(timeout=10)
    finally:
        if p.poll() is None:
            p.kill()
    no_traceback(p, err)
    assert p.returncode == 5, (p.returncode, err)


# ---------------------------------------------------------------- defect 7: replay input
@pytest.fixture(scope="module")
def recorded(bindir, tmp_path_factory):
    from conftest import need_private_netns
    need_private_netns()
    from sil import track
    d = tmp_path_factory.mktemp("rec")
    m = track.run_experiment(track.effective({}, {"K": 100, "iterations": 2}), d / "run", bindir)
    assert m["exit_code"] == 0
    return d / "run"


@pytest.mark.parametrize("how", ["truncated", "garbage_inside", "bad_sync", "huge_length"])
def test_replay_corrupt_log(bindir, root, recorded, tmp_path, how):
    run = tmp_path / "run"
    shutil.copytree(recorded, run)
    log = run / "node.lcmlog"
    data = bytearray(log.read_bytes())
    if how == "truncated":
        data = data[:len(data) // 2]
    elif how == "garbage_inside":  # 64 bytes of garbage from the event header nearest the middle
        mid = bytes(data).find(lcm_bus.LOG_SYNC.to_bytes(4, "big"), len(data) // 2)
        data[mid:mid + 64] = b"\x55" * 64
    elif how == "bad_sync":
        data[0:4] = b"\0\0\0\0"
    else:  # the first event claims a 2 GB payload
        data[24:28] = (0x7FFFFFF0).to_bytes(4, "big")
    log.write_bytes(bytes(data))
    t0 = time.monotonic()
    p = py(root, bindir, "-m", "tools.replay", run, "--out", tmp_path / "rep")
    no_traceback(p)
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert "log corrupt at byte " in p.stderr, p.stderr
    assert "DIFFERS" not in p.stdout
    assert time.monotonic() - t0 < 15


def test_replay_of_a_planner_run_says_so(bindir, root, tmp_path, netns_ok):
    scn = tmp_path / "s.json"
    scn.write_text(json.dumps(GOOD_SCN))
    run = tmp_path / "plan"
    p = py(root, bindir, "-m", "sil", "plan", scn, "--method", "gnron", "--out", run, "--quiet",
           timeout=120)
    assert p.returncode in (0, 1), p.stderr
    p = py(root, bindir, "-m", "tools.replay", run, "--out", tmp_path / "rep")
    no_traceback(p)
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert "not a tracking run" in p.stderr, p.stderr


def test_strict_log_reader_reads_a_good_log(bindir, recorded):
    events = list(lcm_bus.read_log_strict(recorded / "node.lcmlog"))
    assert events == [(c, d, t) for c, d, t in lcm_bus.read_log(recorded / "node.lcmlog")]


# ---------------------------------------------------------------- fuzzing the Python loaders
def test_py_loader_fuzz_corpus_replays(root):
    """The atheris target's seed corpus (tests/fuzz/corpus/py_loaders) through its one_input,
    without atheris: every input ends in a value or the loader's own error."""
    sys.path.insert(0, str(root / "tests" / "fuzz"))
    try:
        import fuzz_py_loaders
    finally:
        sys.path.pop(0)
    files = sorted((root / "tests" / "fuzz" / "corpus" / "py_loaders").iterdir())
    assert len(files) >= 10
    for f in files:
        fuzz_py_loaders.one_input(f.read_bytes())


def test_navigate_wrong_types_exit_2(bindir, root, tmp_path):
    """The fuzzer's finding: an object-valued key given a number was a traceback."""
    for doc in ({"tracker": 5}, {"plant": []}, {"laws": 1}, {"set": "x"}):
        f = tmp_path / "exp.json"
        f.write_text(json.dumps(doc))
        p = py(root, bindir, "-m", "sil", "navigate", f, "--out", tmp_path / "run", "--quiet")
        no_traceback(p)
        assert p.returncode == 2 and p.stderr.startswith("sil navigate: "), (doc, p.stderr)
