"""Hostile input to the C programs (issue 18): every file reader is capped and refuses what is
not a regular file (no unbounded read, no hang on a FIFO), every output path is checked before
the run starts (exit 2 naming the option), invalid UTF-8 and a byte-order mark are refused by
the JSON loader, option errors name the option, subnormal numbers are read one way everywhere,
and the LCM URL is resolved as liblcm resolves it before the private-namespace guard."""
import json
import os
import shutil
import subprocess

import pytest

from conftest import environment_missing

GOOD = {"name": "t", "dim": 2, "start": [4, 4], "goal": [10, 10], "points": [[6, 9], [7, 8]],
        "planner": {"kappa": 50, "beta": 5, "Po": 1.5, "step": 0.2, "J": 600, "alpha": 0.3}}
CAP = 16 << 20  # CLI_FILE_MAX_BYTES


def run(bindir, prog, *args, timeout=20, env=None, stdin=None):
    return subprocess.run([str(bindir / prog), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=env, stdin=stdin)


def first_line(p):
    return p.stderr.splitlines()[0] if p.stderr else ""


@pytest.fixture
def hostile(tmp_path):
    """The hostile inputs: /dev/zero, a FIFO, a directory, a sparse file past the cap."""
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    huge = tmp_path / "huge.json"
    with open(huge, "wb") as f:
        f.truncate(CAP + 1)
    return {"/dev/zero": "/dev/zero", "fifo": fifo, "dir": tmp_path, "huge": huge}


# ---------------------------------------------------------------- defect 1: capped readers
@pytest.mark.parametrize("kind", ["/dev/zero", "fifo", "dir", "huge"])
def test_plan_refuses_unbounded_or_special_files(bindir, hostile, kind):
    path = hostile[kind]
    p = run(bindir, "navctl-plan", path, "--method", "exp_vt")
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert str(path) in first_line(p) and "cannot read file" in first_line(p), p.stderr


@pytest.mark.parametrize("kind", ["/dev/zero", "fifo", "huge"])
def test_node_task_refuses_unbounded_or_special_files(bindir, hostile, kind):
    path = hostile[kind]
    p = run(bindir, "navctl-node", "--mode", "plan", "--task", path, "--method", "exp_vt",
            "--lcm-url", "memq://")
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert str(path) in first_line(p) and "cannot read file" in first_line(p), p.stderr


@pytest.mark.parametrize("kind", ["/dev/zero", "fifo", "dir", "huge"])
def test_node_load_state_refuses_special_files(bindir, hostile, kind):
    path = hostile[kind]
    p = run(bindir, "navctl-node", "--load-state", path, "--lcm-url", "memq://")
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert f"--load-state {path}" in first_line(p), p.stderr


def test_file_at_the_cap_is_read(bindir, tmp_path):
    """A scenario padded with white space to exactly the cap is still accepted."""
    text = json.dumps(GOOD)
    f = tmp_path / "big.json"
    f.write_text(text + " " * (CAP - len(text)))
    assert f.stat().st_size == CAP
    p = run(bindir, "navctl-plan", f, "--method", "gnron", timeout=60)
    assert p.returncode in (0, 1), p.stderr


# ---------------------------------------------------------------- defect 5: output paths
def slow_scenario(tmp_path):
    """A scenario that plans for minutes (tiny step, J = 2e9): an output error must come first."""
    d = json.loads(json.dumps(GOOD))
    d["planner"].update(step=1e-9, J=2000000000, goal_tol=1e-12)
    f = tmp_path / "slow.json"
    f.write_text(json.dumps(d))
    return f


@pytest.mark.parametrize("out", ["/proc/x.json", "DIR", "", "NOFOLDER"])
def test_plan_json_path_checked_before_the_run(bindir, tmp_path, out):
    out = {"DIR": tmp_path, "NOFOLDER": tmp_path / "no" / "x.json"}.get(out, out)
    p = run(bindir, "navctl-plan", slow_scenario(tmp_path), "--method", "gnron", "--json", out,
            timeout=10)
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert "--json" in first_line(p), p.stderr
    assert p.stdout == ""


@pytest.mark.parametrize("opt", ["--csv", "--trace"])
@pytest.mark.parametrize("out", ["/proc/x.csv", "DIR", "", "NOFOLDER"])
def test_track_output_paths_checked_before_the_run(bindir, tmp_path, opt, out):
    out = {"DIR": tmp_path, "NOFOLDER": tmp_path / "no" / "x.csv"}.get(out, out)
    p = run(bindir, "navctl-track", opt, out, "--iterations", "1000000", timeout=10)
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert opt in first_line(p), p.stderr
    assert "iteration" not in p.stdout


def test_track_csv_and_trace_same_file_refused(bindir, tmp_path):
    f = tmp_path / "out.csv"
    for b in (f, tmp_path / "." / "out.csv"):
        p = run(bindir, "navctl-track", "--csv", f, "--trace", b, "--iterations", "2")
        assert p.returncode == 2, (p.returncode, p.stderr)
        assert "--csv" in first_line(p) and "--trace" in first_line(p), p.stderr
        assert not f.exists()
    f.write_text("keep\n")  # an existing file named twice: refused, left as it was
    p = run(bindir, "navctl-track", "--csv", f, "--trace", f, "--iterations", "2")
    assert p.returncode == 2 and f.read_text() == "keep\n"


def test_output_check_leaves_no_file_behind(bindir, tmp_path):
    """The check of a new output file creates nothing when the run is refused (here for the
    second output path)."""
    out = tmp_path / "new.csv"
    p = run(bindir, "navctl-track", "--csv", out, "--trace", "/proc/x.csv")
    assert p.returncode == 2 and "--trace" in first_line(p) and not out.exists()


@pytest.mark.parametrize("opt", ["--save-state", "--log", "--rt-report"])
@pytest.mark.parametrize("out", ["/proc/x.bin", "DIR"])
def test_node_output_paths_exit_2_before_the_run(bindir, tmp_path, opt, out):
    out = tmp_path if out == "DIR" else out
    extra = ["--period-us", "1000"] if opt == "--rt-report" else []
    p = run(bindir, "navctl-node", opt, out, *extra, "--lcm-url", "memq://", "--timeout-ms", "100")
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert opt in first_line(p), p.stderr
    assert "status" not in p.stdout


def test_node_plan_mode_log_checked(bindir, tmp_path):
    task = tmp_path / "t.json"
    task.write_text(json.dumps({**GOOD, "points": []}))
    p = run(bindir, "navctl-node", "--mode", "plan", "--task", task, "--method", "gnron",
            "--log", "/proc/x.log", "--lcm-url", "memq://", "--timeout-ms", "100")
    assert p.returncode == 2 and "--log" in first_line(p), (p.returncode, p.stderr)


# ---------------------------------------------------------------- defect 8: small ones
def plan_text(bindir, tmp_path, data: bytes, *extra):
    f = tmp_path / "s.json"
    f.write_bytes(data)
    return run(bindir, "navctl-plan", f, "--method", "gnron", *extra)


@pytest.mark.parametrize("bad", [b"\xff", b"\xc0\xaf", b"\xed\xa0\x80", b"\xe2\x82", b"\xf4\x90\x80\x80"])
def test_invalid_utf8_in_a_string_is_refused(bindir, tmp_path, bad):
    data = json.dumps(GOOD).encode().replace(b'"t"', b'"t' + bad + b'"')
    p = plan_text(bindir, tmp_path, data, "--json", "-")
    assert p.returncode == 2, (p.returncode, p.stdout)
    assert "invalid UTF-8" in p.stderr, p.stderr
    assert p.stdout == ""


def test_valid_utf8_name_is_kept_and_json_parses(bindir, tmp_path):
    d = dict(GOOD, name="caf\u00e9 \u2603 \U0001f600")
    p = plan_text(bindir, tmp_path, json.dumps(d, ensure_ascii=False).encode(), "--json", "-")
    assert p.returncode in (0, 1), p.stderr
    assert json.loads(p.stdout)["scenario"] == d["name"]


def test_bom_gets_a_clear_message(bindir, tmp_path):
    p = plan_text(bindir, tmp_path, b"\xef\xbb\xbf" + json.dumps(GOOD).encode())
    assert p.returncode == 2
    assert "byte-order mark" in p.stderr and "'?'" not in p.stderr, p.stderr


@pytest.mark.parametrize("prog", ["navctl-track", "navctl-node"])
@pytest.mark.parametrize("args,opt", [
    (["--alpha", "nan"], "--alpha"), (["--alpha", ""], "--alpha"), (["--alpha=inf"], "--alpha"),
    (["--eta", "1e999"], "--eta"), (["--diverge-limit", "x"], "--diverge-limit"),
])
def test_option_errors_name_the_option(bindir, prog, args, opt):
    p = run(bindir, prog, *args, "--lcm-url", "memq://") if prog == "navctl-node" else \
        run(bindir, prog, *args)
    assert p.returncode == 2
    assert opt in first_line(p), p.stderr


def test_subnormals_one_rule_everywhere(bindir, tmp_path):
    """1e-320 (a subnormal double) is a finite number from --set as from a file, and so is a
    value that underflows to 0 (1e-400): both are read as their correctly rounded double,
    as Python's float() reads them; only overflow (1e999) is refused."""
    f = tmp_path / "g.json"
    f.write_text(json.dumps(GOOD))
    p_set = run(bindir, "navctl-plan", f, "--method", "gnron", "--set", "beta=1e-320", "--json", "-")
    g = json.loads(json.dumps(GOOD))
    f2 = tmp_path / "g2.json"
    f2.write_text(json.dumps(g).replace('"beta": 5', '"beta": 1e-320'))
    p_file = run(bindir, "navctl-plan", f2, "--method", "gnron", "--json", "-")
    assert p_set.returncode in (0, 1) and p_file.returncode in (0, 1), (p_set.stderr, p_file.stderr)
    assert p_set.stdout == p_file.stdout
    p = run(bindir, "navctl-plan", f, "--method", "gnron", "--set", "beta=1e-400", "--json", "-")
    assert p.returncode in (0, 1), p.stderr
    p = run(bindir, "navctl-plan", f, "--method", "gnron", "--set", "beta=1e999")
    assert p.returncode == 2 and "planner.beta" in p.stderr
    # the tracker's options follow the same rule (1e-320 is a valid, tiny eps)
    p = run(bindir, "navctl-track", "--eps", "1e-320", "--iterations", "1", "--quiet")
    assert p.returncode == 0, p.stderr


@pytest.mark.parametrize("url", ["bogus", "nope://x", "udpm:/x", "://"])
@pytest.mark.parametrize("prog", ["navctl-node", "navctl-tracking-plant"])
def test_bad_lcm_url_exit_2_naming_the_option(bindir, prog, url):
    p = run(bindir, prog, "--lcm-url", url, "--timeout-ms" if prog == "navctl-node" else "--K",
            "100")
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert "--lcm-url" in first_line(p), p.stderr


# ---------------------------------------------------------------- defect 2: URL resolution
def in_namespace_with_a_second_interface(argv, env):
    """Runs argv in a new private network namespace that has an interface besides lo (an
    ifb device: it forwards nothing), where LCM multicast must be refused."""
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


@pytest.mark.parametrize("prog", ["navctl-node", "navctl-tracking-plant", "navctl-lcm-pingpong"])
@pytest.mark.parametrize("form", ["empty", "env", "env-empty", "mpudpm", "explicit"])
def test_multicast_guard_applies_to_every_url_form(bindir, prog, form):
    env = {k: v for k, v in os.environ.items() if k not in ("LCM_DEFAULT_URL", "NAVCTL_ALLOW_NETWORK")}
    url = {"empty": "", "env": "", "env-empty": "", "mpudpm": "mpudpm://239.255.76.67:7667",
           "explicit": "udpm://239.255.76.68:7668?ttl=0"}[form]
    if form == "env":
        env["LCM_DEFAULT_URL"] = "udpm://239.255.76.69:7669?ttl=0"
    if form == "env-empty":
        env["LCM_DEFAULT_URL"] = ""
    extra = {"navctl-node": ["--timeout-ms", "100"], "navctl-tracking-plant": ["--K", "100"],
             "navctl-lcm-pingpong": ["--role", "echo", "--count", "1"]}[prog]
    p = in_namespace_with_a_second_interface([bindir / prog, "--lcm-url", url, *extra], env)
    assert "refusing LCM" in p.stderr and "x0" in p.stderr, (form, p.returncode, p.stderr)
    assert p.returncode == 5


def test_memq_and_file_urls_are_not_guarded(bindir, tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "LCM_DEFAULT_URL"}
    env["LCM_DEFAULT_URL"] = "memq://"
    p = in_namespace_with_a_second_interface([bindir / "navctl-node", "--lcm-url", "",
                                              "--timeout-ms", "100"], env)
    assert "refusing" not in p.stderr and p.returncode == 4, (p.returncode, p.stderr)


# ---------------------------------------------------------------- defect 3 (C side): signals
@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM", "SIGHUP"])
def test_node_handles_term_and_hup_as_int(bindir, sig):
    """A node waiting for its plant (memq: no plant) stops on INT, TERM and HUP alike: the
    safe command, exit 5 (interrupted), its summary lines; HUP no longer kills it."""
    import signal
    import time
    p = subprocess.Popen([str(bindir / "navctl-node"), "--lcm-url", "memq://", "--timeout-ms",
                          "20000"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(0.5)
    p.send_signal(getattr(signal, sig))
    out, err = p.communicate(timeout=10)
    assert p.returncode == 5, (p.returncode, err)
    assert "interrupted" in err and "safe command" in err, err
    assert out.startswith("status ") or "\nstatus " in out, out


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGHUP"])
def test_c_plant_handles_term_and_hup(bindir, sig):
    import signal
    import time
    p = subprocess.Popen([str(bindir / "navctl-tracking-plant"), "--lcm-url", "memq://"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(0.5)
    p.send_signal(getattr(signal, sig))
    out, err = p.communicate(timeout=10)
    assert p.returncode == 5, (p.returncode, err)
    assert "exit 5" in err, err
