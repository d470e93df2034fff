"""The stop signals of a SIL runner, shared by every launcher (sil/runner.py's LCM launcher, the
CAN batch on this host and the CAN VM in sil/transport/vm.py): SIGINT, SIGTERM and SIGHUP are
recorded once (STOP["sig"]) and forwarded to every live process in LIVE (objects with poll()
and send_signal(sig): a Popen, or a Group for a whole process group). Standard library only."""
from __future__ import annotations

import os
import signal
import subprocess
import threading
import time

STOP = {"sig": None, "installed": False}
LIVE = set()  # the launcher processes (or groups) running now
LOCK = threading.Lock()
GRACE_S = 5.0  # after a forwarded signal, what is left of a group is killed after this


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
        return True
    except ProcessLookupError:
        return False
    except PermissionError:
        return True


class Group:
    """A process group started with start_new_session=True (the VM's vng and qemu, or the host's
    unshare + guest batch + node + candump): a stop signal goes to every process of the group,
    and whatever is left GRACE_S later is killed (no orphan)."""

    def __init__(self, proc: subprocess.Popen, grace_s: float = GRACE_S):
        self.proc = proc
        self.grace_s = grace_s
        self.signalled = False

    def poll(self):
        return self.proc.poll()

    def send_signal(self, sig) -> None:
        self.signalled = True
        try:
            os.killpg(self.proc.pid, sig)
        except (ProcessLookupError, PermissionError):
            return
        t = threading.Timer(self.grace_s, self.kill)
        t.daemon = True
        t.start()

    def kill(self) -> None:
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass

    def reap(self) -> None:
        """After the leader ended: waits (up to grace_s) for the rest of the group, then kills
        what is left, so nothing of it outlives the call."""
        deadline = time.monotonic() + self.grace_s
        while _group_alive(self.proc.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        self.kill()


def stop_name():
    """The name of the stop signal received (SIGTERM, ...), or None."""
    return signal.Signals(STOP["sig"]).name if STOP["sig"] else None


def run_group(argv: list, timeout: float, merge_stderr: bool = False, **popen_kw) -> tuple:
    """Runs argv in a new process group, stdout and stderr captured as text, registered in LIVE
    (a stop signal is forwarded to the whole group; merge_stderr: stderr into stdout, as one
    stream in the order written). Returns (returncode, stdout, stderr,
    timed_out, interrupted). The group is gone when this returns: on a time-out or a stop
    signal, or if anything of it outlives its leader, it is killed."""
    with LOCK:
        err_to = subprocess.STDOUT if merge_stderr else subprocess.PIPE
        p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=err_to, text=True,
                             stdin=subprocess.DEVNULL, start_new_session=True, **popen_kw)
        g = Group(p)
        LIVE.add(g)
    timed_out = False
    try:
        if STOP["sig"]:  # it came while the group was being started
            g.send_signal(STOP["sig"])
        try:
            out, err = p.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            timed_out = True
            g.kill()
            out, err = p.communicate()
    finally:
        with LOCK:
            LIVE.discard(g)
        g.reap()
    return p.returncode, out or "", err or "", timed_out, g.signalled or bool(STOP["sig"])
