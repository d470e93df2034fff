"""The C twins of the world plants (sil/plants/lockstep: navctl-robot-plant,
navctl-mecanum-plant over LCM) against their Python twins (sil/plants/robot.py, mecanum.py):
tests/sil/world_drive.py sends the requests tests/sil/plant_drive.py scripts (duplicates,
stale, malformed and unexpected requests, 2D and 3D worlds, both phases of the mecanum plant)
to the C process in a private network namespace; every reply byte and every exit counter must
equal the Python plant's. Their options and refusals; the SIL runs are in test_sil_plan.py
(every public scenario and method) and test_navigate.py."""
import json
import os
import re
import subprocess
import sys

import pytest

from sil import ROOT
from sil.transport import netns

pytestmark = pytest.mark.usefixtures("need_netns")  # tests/conftest.py


def drive(bindir, case):
    p = subprocess.run(netns.wrap([sys.executable, str(ROOT / "tests" / "sil" / "world_drive.py"),
                                   case, str(bindir)]),
                       capture_output=True, text=True, timeout=300, env=netns.child_env())
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


def counters(line):
    """The C plant's exit line as {name: value} (after "exit N")."""
    words = line.split(": ", 1)[1].split()
    assert words[0] == "exit"
    return {words[i]: int(words[i + 1]) for i in range(2, len(words) - 1, 2)}


@pytest.mark.parametrize("case", ["rob_lcm", "rob_lcm3", "rob_odd", "mec_lcm"])
def test_c_world_plant_replies_equal_python_plant(bindir, case):
    r = drive(bindir, case)
    assert r["c_exit"] == (6 if case == "rob_odd" else 0), r  # rob_odd ends with a mismatch
    assert r["py_replies"] > 30 and r["c_replies"] == r["py_replies"], r
    assert r["first_difference"] is None and r["c_sha"] == r["py_sha"], r
    c = counters(r["c_line"])
    assert c == r["py_counts"], (c, r["py_counts"])
    assert c["duplicates"] > 0 and c["stale"] > 0 and c["malformed"] > 0  # the script's faults
    if case == "rob_odd":
        assert c["unexpected"] > 40


@pytest.mark.parametrize("prog", ["navctl-robot-plant", "navctl-mecanum-plant"])
def test_c_world_plant_options(bindir, prog, tmp_path):
    exe = str(bindir / prog)
    p = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=10)
    assert p.returncode == 0 and "--sense-radius" in p.stdout and "exit status" in p.stdout
    p = subprocess.run([exe, "--version"], capture_output=True, text=True, timeout=10)
    assert p.returncode == 0 and p.stdout.startswith(prog + " ")
    bad = [[], [str(ROOT / "sil/scenarios/U.json"), "--bogus", "1"],
           [str(ROOT / "sil/scenarios/U.json"), "--sense-radius", "-1"],
           [str(ROOT / "sil/scenarios/U.json"), "--set", "J=0"],
           [str(tmp_path / "missing.json")]]
    for argv in bad:
        p = subprocess.run([exe, *argv], capture_output=True, text=True, timeout=10)
        assert p.returncode == 2, (argv, p.stderr)
        assert p.stderr.strip(), argv
    p = subprocess.run([exe, str(ROOT / "sil/scenarios/U.json"), "--set", "J=0"],
                       capture_output=True, text=True, timeout=10)
    assert "planner.J" in p.stderr
    # a networked LCM URL outside a private namespace is refused (exit 5), never used
    env = {k: v for k, v in os.environ.items() if k != "NAVCTL_ALLOW_NETWORK"}
    p = subprocess.run([exe, str(ROOT / "sil/scenarios/U.json"), "--lcm-url",
                        "udpm://239.255.76.67:7667?ttl=0", "--start-timeout-ms", "100"],
                       capture_output=True, text=True, timeout=10, env=env)
    assert p.returncode == 5 and "refusing LCM" in p.stderr, p.stderr


@pytest.mark.parametrize("prog", ["navctl-robot-plant-can", "navctl-mecanum-plant-can"])
def test_c_world_can_plant_profile_option(bindir, prog):
    """The CAN twins take --can-profile fd|classic (the port's classic parts, as the tracking
    twin); another value exits 2 naming the option; the LCM twins do not have it."""
    exe = str(bindir / prog)
    p = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=10)
    assert p.returncode == 0 and "--can-profile fd|classic" in p.stdout
    p = subprocess.run([exe, str(ROOT / "sil/scenarios/U.json"), "--can-profile", "canopen"],
                       capture_output=True, text=True, timeout=10)
    assert p.returncode == 2 and "--can-profile" in p.stderr, p.stderr
    lcm = str(bindir / prog[:-len("-can")])
    p = subprocess.run([lcm, str(ROOT / "sil/scenarios/U.json"), "--can-profile", "classic"],
                       capture_output=True, text=True, timeout=10)
    assert p.returncode == 2 and "unknown option" in p.stderr, p.stderr


def test_c_mecanum_plant_refuses_3d_and_bad_params(bindir):
    exe = str(bindir / "navctl-mecanum-plant")
    for argv, text in (([str(ROOT / "sil/scenarios/3D-1.json")], "2D"),
                       ([str(ROOT / "sil/scenarios/U.json"), "--param", "m0=-1"], "plant.m0"),
                       ([str(ROOT / "sil/scenarios/U.json"), "--param", "nope=1"], "plant.nope"),
                       ([str(ROOT / "sil/scenarios/U.json"), "--param", "n_sub=0"], "n_sub"),
                       ([str(ROOT / "sil/scenarios/U.json"), "--K", "0"], "--K")):
        p = subprocess.run([exe, *argv], capture_output=True, text=True, timeout=10)
        assert p.returncode == 2 and re.search(re.escape(text), p.stderr), (argv, p.stderr)
