"""Signals on CAN runs (issue 18, defects 3/4 on the CAN launchers): SIGTERM, SIGHUP or SIGINT
to `python -m sil track/plan --transport can` goes to the CAN VM's whole process group (vng,
qemu and what runs in the guest); whatever ignores it is killed after a grace time; the run
folder gets metrics.json and summary.txt with the interruption; exit 5; no process left.

The VM is not booted: NAVCTL_VNG names a stand-in for vng whose "qemu" child ignores the stop
signals (so only the runner's kill of the group ends it) and names the run folder on its
command line (so a survivor is found)."""
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from faultlib import env_for
from test_hostile_py import GOOD_SCN, no_traceback, survivors, wait_for

FAKE_VNG = """#!/bin/sh
# stand-in for vng: a "qemu" that ignores SIGINT/SIGTERM/SIGHUP, then wait for it
"$PYTHON" -c 'import signal, sys, time
for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
    signal.signal(s, signal.SIG_IGN)
open(sys.argv[1], "w").close()
time.sleep(600)' "$FAKE_VM_MARK/qemu.started" &
wait
"""


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGHUP", "SIGINT"])
@pytest.mark.parametrize("cmd", ["track", "plan"])
def test_signal_to_a_can_run_stops_the_vm_group(bindir, root, tmp_path, sig, cmd):
    out = tmp_path / "run"
    out.mkdir()
    vng = tmp_path / "vng"
    vng.write_text(FAKE_VNG)
    vng.chmod(0o755)
    env = env_for(bindir)
    env.update(NAVCTL_VNG=str(vng), FAKE_VM_MARK=str(out), PYTHON=sys.executable)
    if cmd == "track":
        args = ["-m", "sil", "track", "--iterations", "3", "--K", "100"]
    else:
        scn = tmp_path / "s.json"
        scn.write_text(json.dumps(GOOD_SCN))
        args = ["-m", "sil", "plan", scn, "--method", "gnron"]
    p = subprocess.Popen([sys.executable, *map(str, args), "--transport", "can", "--vm",
                          "--out", str(out), "--quiet"], cwd=root, env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert wait_for(lambda: (out / "qemu.started").is_file() or p.poll() is not None, 60), \
            "the stand-in VM did not start"
        assert p.poll() is None, p.communicate()
        t0 = time.monotonic()
        p.send_signal(getattr(signal, sig))
        _, err = p.communicate(timeout=30)
        took = time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
    no_traceback(p, err)
    assert p.returncode == 5, (p.returncode, err[-2000:])
    assert took < 20, took
    m = json.loads((out / "metrics.json").read_text())
    assert m["exit_code"] == 5
    assert f"interrupted by {sig}" in m["error"], m["error"]
    assert "interrupted" in (out / "summary.txt").read_text()
    assert wait_for(lambda: not survivors(out), 5), survivors(out)
    assert not os.path.exists(out / "exit.json")


def test_signal_to_a_can_soak_stops_the_vm_group(bindir, root, tmp_path):
    """tools.soak --transport can runs the whole soak in the CAN VM: a SIGTERM to it goes to the
    VM's process group (the stand-in's qemu, which ignores it, is killed), exit 5, no survivor."""
    out = tmp_path / "soak"
    out.mkdir()
    vng = tmp_path / "vng"
    vng.write_text(FAKE_VNG)
    vng.chmod(0o755)
    env = env_for(bindir)
    env.update(NAVCTL_VNG=str(vng), FAKE_VM_MARK=str(out), PYTHON=sys.executable)
    p = subprocess.Popen([sys.executable, "-m", "tools.soak", "--transport", "can", "--steps",
                          "1000", "--K", "500", "--out", str(out)], cwd=root, env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert wait_for(lambda: (out / "qemu.started").is_file() or p.poll() is not None, 60), \
            "the stand-in VM did not start"
        assert p.poll() is None, p.communicate()
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    no_traceback(p, err)
    assert p.returncode == 5 and "interrupted by SIGTERM" in err, (p.returncode, err[-2000:])
    assert wait_for(lambda: not survivors(out), 5), survivors(out)


def _stopped_process(folder) -> bool:
    """True while a process whose command line names folder is stopped (state T)."""
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                cmd = f.read().decode(errors="replace")
            if str(folder) not in cmd:
                continue
            with open(f"/proc/{pid}/stat") as f:
                if f.read().rsplit(")", 1)[1].split()[0] == "T":
                    return True
        except (OSError, IndexError):
            continue
    return False


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGHUP"])
def test_signal_to_the_fault_matrix_stops_the_row(bindir, root, tmp_path, sig):
    """tools/faults.py signalled during an LCM row (its plant SIGSTOPped by the row's fault, so
    only SIGKILL ends it): the row's process group is stopped and then killed, no other row
    starts, matrix.json says interrupted, exit 5, no process left."""
    from conftest import need_private_netns
    need_private_netns()
    out = tmp_path / "faults"
    p = subprocess.Popen([sys.executable, "tools/faults.py", "--transport", "lcm", "--only",
                          "stopped,loss1", "--bin", str(bindir), "--out", str(out)], cwd=root,
                         env=env_for(bindir), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    row = out / "lcm" / "stopped"
    try:
        assert wait_for(lambda: (row / "node.pid").is_file() or p.poll() is not None, 60), \
            "the row did not start"
        # signal while the row's plant is SIGSTOPped (a fixed wait missed that window on a quiet
        # machine: the node times out 600 ms after the stop and the row ends by itself)
        assert wait_for(lambda: _stopped_process(row) or p.poll() is not None, 60), \
            "the row's plant was never stopped"
        p.send_signal(getattr(signal, sig))
        _, err = p.communicate(timeout=40)
    finally:
        if p.poll() is None:
            p.kill()
    no_traceback(p, err)
    assert p.returncode == 5, (p.returncode, err[-2000:])
    m = json.loads((out / "matrix.json").read_text())
    assert m["interrupted"] == sig
    assert all(r.get("not_run", "").startswith("interrupted") for r in m["rows"]), m["rows"]
    assert not (out / "lcm" / "loss1").exists()
    assert wait_for(lambda: not survivors(out), 5), survivors(out)
