"""Private network namespaces for the SIL's LCM bus.

LCM udpm (multicast) must never leave the machine: every SIL process runs inside a private
network namespace that holds only the loopback interface. As root the namespace comes from
`unshare --net`; otherwise from `unshare -rn` (a user namespace) where the system allows it;
if neither works, `NetnsUnavailable` says so and nothing runs.

`python -m sil.transport.netns -- CMD...` is the entry point inside the namespace: it brings
`lo` up with multicast and a route for 224.0.0.0/4, checks that the namespace is private (not
the caller's, no interface but lo), then execs CMD.
"""
import functools
import os
import shutil
import subprocess
import sys
from typing import List

PARENT_ENV = "NAVCTL_PARENT_NETNS"


class NetnsUnavailable(RuntimeError):
    """No private network namespace can be created here."""


def _netns_id() -> str:
    st = os.stat("/proc/self/ns/net")
    return f"{st.st_dev}:{st.st_ino}"


def _ip() -> str:
    for cand in (shutil.which("ip"), "/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip"):
        if cand and os.access(cand, os.X_OK):
            return cand
    raise NetnsUnavailable("the `ip` program (iproute2) is missing: apt-get install iproute2")


@functools.lru_cache(maxsize=1)
def unshare_prefix() -> tuple:
    """The command prefix that runs a program in a new network namespace (cached probe).
    Raises NetnsUnavailable with the reasons when neither way works."""
    unshare = shutil.which("unshare") or "/usr/bin/unshare"
    if not os.access(unshare, os.X_OK):
        raise NetnsUnavailable("`unshare` (util-linux) is missing")
    tried = []
    ways = ([[unshare, "--net"]] if os.geteuid() == 0 else []) + [[unshare, "-rn"]]
    for way in ways:
        p = subprocess.run(way + ["true"], capture_output=True, text=True)
        if p.returncode == 0:
            return tuple(way)
        tried.append(f"`{' '.join(['unshare'] + way[1:])}`: {p.stderr.strip() or p.returncode}")
    raise NetnsUnavailable("cannot create a private network namespace (needed so that LCM multicast "
                           "stays on this machine); tried " + "; ".join(tried) +
                           ". Run as root, or allow unprivileged user namespaces "
                           "(sysctl kernel.unprivileged_userns_clone=1).")


def wrap(argv: List[str]) -> List[str]:
    """argv run inside a fresh private network namespace set up for LCM udpm."""
    return list(unshare_prefix()) + [sys.executable, "-m", "sil.transport.netns", "--"] + list(argv)


def child_env(env=None) -> dict:
    """Environment for wrap()'s process: records the caller's namespace for the privacy check."""
    e = dict(os.environ if env is None else env)
    e[PARENT_ENV] = _netns_id()
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    e["PYTHONPATH"] = root + (os.pathsep + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    return e


def interfaces() -> List[str]:
    """Interfaces of the calling process's network namespace."""
    names = []
    with open("/proc/self/net/dev") as f:
        for line in f.readlines()[2:]:
            if ":" in line:
                names.append(line.split(":", 1)[0].strip())
    return names


def setup_inside() -> None:
    """Inside a new namespace: lo up, multicast on, route 224.0.0.0/4 via lo; then checks that
    the namespace is private. Raises NetnsUnavailable otherwise."""
    parent = os.environ.get(PARENT_ENV)
    if parent is None or parent == _netns_id():
        raise NetnsUnavailable("not inside a new network namespace: refusing to set up LCM udpm here")
    others = [n for n in interfaces() if n != "lo"]
    if others:
        raise NetnsUnavailable(f"the namespace is not private (interfaces {others}): refusing")
    ip = _ip()
    for args in (["link", "set", "lo", "up"], ["link", "set", "lo", "multicast", "on"],
                 ["route", "add", "224.0.0.0/4", "dev", "lo"]):
        p = subprocess.run([ip] + args, capture_output=True, text=True)
        if p.returncode != 0:
            raise NetnsUnavailable(f"`ip {' '.join(args)}` failed in the namespace: {p.stderr.strip()}")


def main(argv: List[str]) -> int:
    if not argv or argv[0] != "--" or len(argv) < 2:
        sys.stderr.write("usage: python -m sil.transport.netns -- CMD [ARGS...]  (run by wrap())\n")
        return 2
    try:
        setup_inside()
    except NetnsUnavailable as exc:
        sys.stderr.write(f"netns: {exc}\n")
        return 5
    os.execvp(argv[1], argv[1:])
    return 127  # not reached


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
