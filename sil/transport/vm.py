"""A Linux VM with SocketCAN for hosts whose kernel has no CAN (virtme-ng under qemu).

The guest is a Debian kernel (linux-image-*-amd64, downloaded with `apt-get download` into the
build folder and unpacked with dpkg-deb) booted by virtme-ng (`vng`) with the host's root file
system shared read-only over 9p. Inside, `vcan0` is created (CAN FD MTU 72, txqueuelen 1000)
and one shell command runs; its exit status and output come back. One boot runs a whole script,
so many tests share it (a boot under software emulation costs about 20 s).

Network rule: the guest gets no network device (vng's default: only lo and vcan0 exist); this
module never passes --network and never touches the host's interfaces.

API:
    vm = CanVm(build_dir)          # where the kernel lives (BUILD/vm)
    vm.missing()                   # [] when everything is in place, else what is missing
    vm.prepare()                   # installs what is missing (apt packages, kernel), idempotent
    r = vm.run("candump ...", rwdirs=[results], timeout=120)   # -> VmResult(code, output, ...)
    rs = vm.run_many([("name", "cmd"), ...], workdir=results)  # one boot, one result per command

CLI: python -m sil.transport.vm --prepare | --check | [--rwdir DIR] -- COMMAND...
"""
from __future__ import annotations

import argparse
import dataclasses
import glob
import os
import pathlib
import shlex
import shutil
import subprocess
import sys
import time

from sil.transport import stops

ROOT = pathlib.Path(__file__).resolve().parents[2]

# Debian packages the VM needs on the host (busybox-static: vng's initramfs, the 9p modules
# of the Debian kernel are modules; udev: without it the command's output and status are lost).
APT_PACKAGES = ("qemu-system-x86", "udev", "kmod", "can-utils", "busybox-static", "iproute2")
# Tools the packages above provide (checked before asking dpkg).
_TOOLS = {"qemu-system-x86": "qemu-system-x86_64", "udev": "udevadm", "kmod": "depmod",
          "can-utils": "candump", "busybox-static": "busybox", "iproute2": "ip"}
KERNEL_META = "linux-image-amd64"
VCAN_SETUP = ("modprobe vcan && (ip link show vcan0 >/dev/null 2>&1 || "
              "ip link add dev vcan0 type vcan) && ip link set vcan0 mtu 72 && "
              "ip link set vcan0 txqueuelen 1000 && ip link set up vcan0")
MODULES_ROOT = pathlib.Path("/lib/modules")
# set in the guest's environment by CanVm.run: a runner inside the VM uses the guest kernel's
# vcan (the host path) and never boots a VM of its own
IN_VM_ENV = "NAVCTL_IN_CAN_VM"


def inside_can_vm() -> bool:
    """True inside the CAN VM (a command CanVm.run started)."""
    return os.environ.get(IN_VM_ENV) == "1"


class VmError(RuntimeError):
    """The VM cannot be prepared or booted; the message says what to do."""


@dataclasses.dataclass
class VmResult:
    code: int            # exit status of the command in the guest (124: the host's timeout)
    output: str          # stdout and stderr of vng (the guest command's output)
    seconds: float       # wall time of the whole boot
    timed_out: bool = False


@dataclasses.dataclass
class CommandResult:
    name: str
    code: int            # the command's own exit status (-1: it never ran)
    output: str


def _venv_bin() -> pathlib.Path:
    return pathlib.Path(sys.executable).parent


def _find_vng() -> str | None:
    if os.environ.get("NAVCTL_VNG"):  # another vng (the tests' stand-in for the VM)
        return os.environ["NAVCTL_VNG"]
    cand = _venv_bin() / "vng"
    if cand.exists():
        return str(cand)
    return shutil.which("vng")


def _pkg_installed(pkg: str) -> bool:
    tool = _TOOLS.get(pkg)
    if tool and shutil.which(tool, path=os.environ.get("PATH", "") + ":/usr/sbin:/sbin"):
        if pkg != "busybox-static":
            return True
    try:
        st = subprocess.run(["dpkg-query", "-W", "-f=${Status}", pkg], capture_output=True,
                            text=True, check=False).stdout
    except FileNotFoundError:
        return False
    return st.strip() == "install ok installed"


class CanVm:
    """The CAN VM of one build folder (kernel unpacked under BUILD/vm)."""

    def __init__(self, build_dir: str | os.PathLike = ROOT / "build", cpus: int = 2,
                 memory: str = "1G") -> None:
        self.build_dir = pathlib.Path(build_dir).resolve()
        self.vm_dir = self.build_dir / "vm"
        self.kernel_dir = self.vm_dir / "kernel"
        self.cpus = cpus
        self.memory = memory

    # ------------------------------------------------------------ set-up
    def kernel(self) -> tuple[pathlib.Path, str] | None:
        """(vmlinuz, version) of the unpacked kernel, or None."""
        found = sorted(glob.glob(str(self.kernel_dir / "boot" / "vmlinuz-*")))
        if not found:
            return None
        vmlinuz = pathlib.Path(found[-1])
        version = vmlinuz.name[len("vmlinuz-"):]
        if not (self.kernel_dir / "lib" / "modules" / version).is_dir():
            return None
        return vmlinuz, version

    def _modules_ok(self, version: str) -> bool:
        link = MODULES_ROOT / version
        return (link / "modules.dep").exists() and (link / "kernel").is_dir()

    def missing(self) -> list[str]:
        """What is not in place yet (empty: the VM can boot)."""
        out = [f"apt package {p}" for p in APT_PACKAGES if not _pkg_installed(p)]
        if _find_vng() is None:
            out.append("virtme-ng (pip package, in requirements.txt)")
        k = self.kernel()
        if k is None:
            out.append(f"kernel ({KERNEL_META} unpacked into {self.kernel_dir})")
        elif not self._modules_ok(k[1]):
            out.append(f"modules of {k[1]} under {MODULES_ROOT} (depmod)")
        return out

    def how_to_prepare(self) -> str:
        return (f"make BUILD={self.build_dir} can-vm   (or: {sys.executable} -m sil.transport.vm "
                f"--prepare --build {self.build_dir})")

    def prepare(self, log=sys.stderr) -> None:
        """Installs what is missing: apt packages, the kernel .deb, the modules link; idempotent
        (nothing is downloaded when everything is there). Raises VmError."""
        pkgs = [p for p in APT_PACKAGES if not _pkg_installed(p)]
        if pkgs:
            r = subprocess.run(["bash", str(ROOT / "tools" / "setup_apt.sh"), *pkgs], check=False)
            if r.returncode != 0:
                raise VmError(f"installing {' '.join(pkgs)} failed")
        if _find_vng() is None:
            raise VmError("virtme-ng is not installed: pip install -r requirements.txt")
        if self.kernel() is None:
            self._fetch_kernel(log)
        k = self.kernel()
        if k is None:
            raise VmError(f"no kernel found in {self.kernel_dir} after unpacking")
        self._link_modules(*k)

    def _kernel_package(self) -> str:
        def depends() -> str | None:
            r = subprocess.run(["apt-cache", "depends", KERNEL_META], capture_output=True,
                               text=True, check=False)
            for line in r.stdout.splitlines():
                line = line.strip()
                if line.startswith("Depends: linux-image-"):
                    return line.split(":", 1)[1].strip()
            return None
        pkg = depends()
        if pkg is None:
            subprocess.run(["apt-get", "update", "-qq"], check=False)
            pkg = depends()
        if pkg is None:
            raise VmError(f"apt-cache cannot resolve {KERNEL_META} (is apt configured?)")
        return pkg

    def _fetch_kernel(self, log) -> None:
        pkg = self._kernel_package()
        self.vm_dir.mkdir(parents=True, exist_ok=True)
        debs = sorted(self.vm_dir.glob(f"{pkg}_*.deb"))
        if not debs:
            print(f"vm: downloading {pkg} (apt-get download) into {self.vm_dir}", file=log)
            r = subprocess.run(["apt-get", "download", "-qq", pkg], cwd=self.vm_dir,
                               capture_output=True, text=True, check=False)
            debs = sorted(self.vm_dir.glob(f"{pkg}_*.deb"))
            if r.returncode != 0 or not debs:
                raise VmError(f"apt-get download {pkg} failed: {r.stderr.strip()}")
        tmp = self.vm_dir / "kernel.tmp"
        shutil.rmtree(tmp, ignore_errors=True)
        print(f"vm: unpacking {debs[-1].name}", file=log)
        subprocess.run(["dpkg-deb", "-x", str(debs[-1]), str(tmp)], check=True)
        shutil.rmtree(self.kernel_dir, ignore_errors=True)
        tmp.rename(self.kernel_dir)

    def _link_modules(self, vmlinuz: pathlib.Path, version: str) -> None:
        ours = self.kernel_dir / "lib" / "modules" / version
        link = MODULES_ROOT / version
        if link.is_symlink() or not link.exists():
            if not (link.is_symlink() and link.resolve() == ours.resolve()):
                MODULES_ROOT.mkdir(parents=True, exist_ok=True)
                if link.is_symlink():
                    link.unlink()
                link.symlink_to(ours)
        # else: a real installed kernel of that version: use it as it is
        if not self._modules_ok(version):
            depmod = shutil.which("depmod") or "/sbin/depmod"
            subprocess.run([depmod, version], check=True)

    # ------------------------------------------------------------ running
    def run(self, command: str, rwdirs: list | tuple = (), timeout: float = 180.0,
            setup_vcan: bool = True) -> VmResult:
        """Boots the VM, runs `command` (a shell command line) as root with vcan0 up, powers off.
        rwdirs: host folders the guest may write (everything else is read-only; the guest has
        its own /tmp). Raises VmError when the VM is not prepared."""
        if inside_can_vm():
            raise VmError("already inside the CAN VM: no nested VM (its kernel has vcan: the "
                          "runs use it directly)")
        miss = self.missing()
        if miss:
            raise VmError("the CAN VM is not ready (missing: " + "; ".join(miss) + "). Run: "
                          + self.how_to_prepare())
        vmlinuz, _ = self.kernel()  # type: ignore[misc]
        script = f"export {IN_VM_ENV}=1; " + (f"{VCAN_SETUP} && {command}" if setup_vcan else command)
        args = [_find_vng(), "--disable-kvm", "--disable-microvm", "--force-9p",
                "--run", str(vmlinuz), "--user", "root", "--cpus", str(self.cpus),
                "--memory", self.memory, "--cwd", str(ROOT)]
        for d in rwdirs:
            args.append(f"--rwdir={pathlib.Path(d).resolve()}")
        args += ["--exec", script]
        env = dict(os.environ)
        env["PATH"] = f"{_venv_bin()}:{env.get('PATH', '/usr/bin:/bin')}:/usr/sbin:/sbin"
        t0 = time.monotonic()
        # vng and its qemu in their own process group, registered with the runner's stop
        # signals (a SIGTERM/SIGHUP/SIGINT to the runner goes to the whole group, the rest is
        # killed after a grace time); on a time-out the group is killed (stops.run_group)
        rc, out, _, timed_out, _ = stops.run_group(args, timeout, merge_stderr=True, env=env)
        if timed_out:
            return VmResult(124, out, time.monotonic() - t0, timed_out=True)
        return VmResult(rc, out, time.monotonic() - t0)

    def run_many(self, commands: list, workdir: str | os.PathLike, timeout: float = 240.0,
                 rwdirs: list | tuple = ()) -> tuple[VmResult, list]:
        """One boot runs each (name, shell command) in order (each with its own status and
        output, in workdir/NAME.out and .rc); later commands run even if one fails.
        Returns (the boot's VmResult, [CommandResult, ...])."""
        work = pathlib.Path(workdir).resolve()
        work.mkdir(parents=True, exist_ok=True)
        lines = ["#!/bin/sh", "cd " + shlex.quote(str(ROOT))]
        names = []
        for name, cmd in commands:
            if not name.replace("_", "").replace("-", "").isalnum():
                raise ValueError(f"bad command name {name!r}")
            names.append(name)
            out = shlex.quote(str(work / f"{name}.out"))
            rc = shlex.quote(str(work / f"{name}.rc"))
            lines.append(f"( {cmd} ) > {out} 2>&1 < /dev/null; echo $? > {rc}")
        lines.append("echo vm-script-done")
        script = work / "vm_script.sh"
        script.write_text("\n".join(lines) + "\n")
        for n in names:
            for suffix in (".out", ".rc"):
                (work / f"{n}{suffix}").unlink(missing_ok=True)
        boot = self.run("sh " + shlex.quote(str(script)), rwdirs=[work, *rwdirs],
                        timeout=timeout)
        results = []
        for n in names:
            rcf, outf = work / f"{n}.rc", work / f"{n}.out"
            code = int(rcf.read_text().strip() or -1) if rcf.exists() else -1
            text = outf.read_text(errors="replace") if outf.exists() else ""
            results.append(CommandResult(n, code, text))
        return boot, results


def main(argv: list | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sil.transport.vm",
                                 description="Boot a Linux VM with vcan0 (virtme-ng) and run a "
                                             "command in it.")
    ap.add_argument("--build", default=str(ROOT / "build"), help="build folder (kernel in BUILD/vm)")
    ap.add_argument("--prepare", action="store_true", help="install what the VM needs")
    ap.add_argument("--check", action="store_true", help="exit 1 and say what is missing")
    ap.add_argument("--rwdir", action="append", default=[], help="host folder writable in the guest")
    ap.add_argument("--timeout", type=float, default=180.0, help="seconds (default 180)")
    ap.add_argument("command", nargs=argparse.REMAINDER, help="-- COMMAND... (run in the guest)")
    a = ap.parse_args(argv)
    vm = CanVm(a.build)
    try:
        if a.prepare:
            vm.prepare()
        if a.check:
            miss = vm.missing()
            for m in miss:
                print(f"missing: {m}")
            if miss:
                print("install with: " + vm.how_to_prepare())
                return 1
        cmd = a.command[1:] if a.command[:1] == ["--"] else a.command
        if cmd:
            r = vm.run(" ".join(shlex.quote(c) for c in cmd) if len(cmd) > 1 else cmd[0],
                       rwdirs=a.rwdir, timeout=a.timeout)
            sys.stdout.write(r.output)
            print(f"vm: exit {r.code} after {r.seconds:.1f} s"
                  + (" (timed out)" if r.timed_out else ""), file=sys.stderr)
            return r.code
    except VmError as exc:
        print(f"vm: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
