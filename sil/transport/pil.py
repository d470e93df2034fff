"""Processor in the loop: the node's MCU image (firmware/ports/baremetal/pil/pil_main.c) boots
under qemu with `-icount shift=0` and its UART on a unix socket; this bridge serves the plant on
the other side of that serial line.

Wire: the frame layer's 64-byte CAN FD frames (msgs/navctl.dbc: ids, seq, CRC) as SLCAN lines
(`d<id:3><dlc:1><data hex>\\r`, DLC code F = 64 bytes; also t/T/D/b/B), both ways. The plant is
sil.plants.tracking_can.CanPlant with sil.transport.can_bus.Codec: the same plant object and frame
codec the CAN SIL serves, so the arithmetic and the bytes are those of the host runs.

Faults (tests): the bridge can drop or corrupt one byte of the i-th line it sends to the image,
drop whole lines, or go silent after N lines (the plant lost); the image detects a damaged line
(SLCAN framing or the frame CRC), re-sends its request, and reports the safe command when the
plant is gone.
"""
from __future__ import annotations

import json
import os
import pathlib
import re
import select
import shlex
import socket
import struct
import subprocess
import tempfile
import time
from typing import Optional, Tuple

from sil.transport import can_bus as cb

FD_LEN = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)
LINE_MAX = 138  # 'D' + 8 id digits + DLC + 128 data digits
_HEX = set(b"0123456789abcdefABCDEF")


class SlcanError(ValueError):
    """A line that is not an SLCAN data frame; .reason: cmd, hex, len, id, long."""

    def __init__(self, reason: str, text: str):
        super().__init__(text)
        self.reason = reason


def slcan_encode(frame_id: int, data: bytes, fd: bool = True, brs: bool = False,
                 ext: bool = False) -> bytes:
    """One SLCAN line with its '\\r' (the same bytes as slcan_encode in C)."""
    n = len(data)
    if fd:
        if n not in FD_LEN:
            raise ValueError(f"{n} is not a CAN FD length")
        cmd, dlc = ("b" if brs else "d"), FD_LEN.index(n)
    else:
        if n > 8:
            raise ValueError("classic CAN carries at most 8 bytes")
        cmd, dlc = "t", n
    if ext:
        cmd = cmd.upper()
    if frame_id > (0x1FFFFFFF if ext else 0x7FF) or frame_id < 0:
        raise ValueError(f"identifier 0x{frame_id:X} out of range")
    ident = f"{frame_id:08X}" if ext else f"{frame_id:03X}"
    return f"{cmd}{ident}{dlc:X}{data.hex().upper()}\r".encode()


def slcan_decode(line: bytes) -> Tuple[int, bytes, dict]:
    """(id, data, {"fd", "brs", "ext"}) of one line without its terminator; SlcanError else."""
    if len(line) > LINE_MAX:
        raise SlcanError("long", f"line of {len(line)} characters")
    if not line:
        raise SlcanError("cmd", "empty line")
    cmd = chr(line[0])
    if cmd not in "tTdDbB":
        raise SlcanError("cmd", f"command {cmd!r}")
    ext = cmd.isupper()
    fd = cmd in "dDbB"
    nid = 8 if ext else 3
    if len(line) < 1 + nid + 1:
        raise SlcanError("len", "line too short")
    body = line[1:]
    if not all(c in _HEX for c in body):
        raise SlcanError("hex", "non-hex character")
    frame_id = int(body[:nid], 16)
    if frame_id > (0x1FFFFFFF if ext else 0x7FF):
        raise SlcanError("id", f"identifier 0x{frame_id:X}")
    dlc = int(body[nid:nid + 1], 16)
    if not fd and dlc > 8:
        raise SlcanError("len", f"classic DLC {dlc}")
    n = FD_LEN[dlc]
    hexdata = body[nid + 1:]
    if len(hexdata) != 2 * n:
        raise SlcanError("len", f"{len(hexdata)} data digits for DLC {dlc}")
    return frame_id, bytes.fromhex(hexdata.decode()), {"fd": fd, "brs": cmd in "bB", "ext": ext}


class SerialLink:
    """The plant's side of the image's UART (a connected stream socket): send(id, data) and
    recv(timeout) like sil.transport.can_bus.CanBus, with a candump -L log of the node's frames
    in both directions (the run folder's node.candump) and the faults of the job."""

    def __init__(self, sock: socket.socket, log_path=None, faults: Optional[dict] = None,
                 ifname: str = "uart0"):
        self.sock = sock
        self.sock.setblocking(False)
        self.buf = bytearray()
        self.pending = []
        self.log = open(log_path, "w", buffering=1 << 16) if log_path else None
        self.ifname = ifname
        f = faults or {}
        self.drop_byte = {int(k): int(v) for k, v in f.get("drop_byte", {}).items()}  # line: offset
        self.flip_byte = {int(k): int(v) for k, v in f.get("flip_byte", {}).items()}
        self.drop_lines = set(f.get("drop_lines", ()))
        self.silent_after = f.get("silent_after")
        self.sent = 0
        self.stats = dict(rx_lines=0, tx_lines=0, rx_bad_lines=0, rx_long=0, injected=0,
                          silenced=0, eof=0)
        self.closed = False

    def _log(self, frame_id: int, data: bytes) -> None:
        if self.log is not None:
            self.log.write(cb.candump_line(time.time(), self.ifname, frame_id, data, flags=0))

    def send(self, frame_id: int, data: bytes) -> None:
        line = bytearray(slcan_encode(frame_id, data))
        i = self.sent
        self.sent += 1
        if self.silent_after is not None and i >= self.silent_after:
            self.stats["silenced"] += 1
            return
        self._log(frame_id, data)  # what the plant answered (the node may not get it whole)
        if i in self.drop_lines:
            self.stats["injected"] += 1
            return
        if i in self.drop_byte:
            del line[self.drop_byte[i] % (len(line) - 1)]
            self.stats["injected"] += 1
        if i in self.flip_byte:
            off = self.flip_byte[i] % (len(line) - 1)
            # a hex digit replaced by another hex digit: the SLCAN checks pass, the CRC fails
            line[off] = ord("0") if line[off] != ord("0") else ord("1")
            self.stats["injected"] += 1
        if self.closed:
            return
        try:
            self.sock.sendall(bytes(line))
        except (BrokenPipeError, ConnectionResetError):
            # the image has gone (qemu exited): the line is lost; recv reports the end
            self._hang_up()
            return
        self.stats["tx_lines"] += 1

    def _hang_up(self) -> None:
        self.closed = True
        self.stats["eof"] = 1

    def recv(self, timeout: float):
        """(id, data) of the next good line within timeout seconds, or None; bad lines are
        counted and skipped. Raises EOFError when the image closed the line."""
        deadline = time.monotonic() + max(0.0, timeout)
        while True:
            while self.pending:
                line = self.pending.pop(0)
                try:
                    frame_id, data, _ = slcan_decode(bytes(line))
                except SlcanError as exc:
                    self.stats["rx_bad_lines"] += 1
                    if exc.reason == "long":
                        self.stats["rx_long"] += 1
                    continue
                self.stats["rx_lines"] += 1
                self._log(frame_id, data)
                return frame_id, data
            left = deadline - time.monotonic()
            if left <= 0 or self.closed:
                if self.closed:
                    raise EOFError("the image closed its UART")
                return None
            r, _, _ = select.select([self.sock], [], [], left)
            if not r:
                return None
            try:
                chunk = self.sock.recv(65536)
            except ConnectionResetError:
                # qemu closed the socket with our lines unread (a reset, not a FIN): an end too
                chunk = b""
            if not chunk:
                self._hang_up()
                continue
            self.buf += chunk
            while True:
                cut = min((p for p in (self.buf.find(b"\r"), self.buf.find(b"\n")) if p >= 0),
                          default=-1)
                if cut < 0:
                    if len(self.buf) > 4 * LINE_MAX:  # no terminator in sight: drop it
                        self.stats["rx_bad_lines"] += 1
                        self.stats["rx_long"] += 1
                        self.buf.clear()
                    break
                line = bytes(self.buf[:cut])
                del self.buf[:cut + 1]
                if line:
                    self.pending.append(line)

    def close(self) -> None:
        try:
            self.sock.close()
        except OSError:
            pass
        if self.log is not None:
            self.log.close()
            self.log = None


# ------------------------------------------------------------------ targets
def targets(cross_dir: pathlib.Path) -> dict:
    """The PIL targets that make pil built (build/cross/pil.json): {name: {elf, qemu, ...}}."""
    p = pathlib.Path(cross_dir) / "pil.json"
    if not p.is_file():
        raise FileNotFoundError(f"{p} missing: run make pil")
    d = json.loads(p.read_text())
    d.pop("_", None)
    return d


def real_bits(x: float) -> str:
    """16 hex digits of a double (the image's command-line form of a real)."""
    return f"{cb.bits(float(x)):016x}"


_ITER = re.compile(r"^PIL iter (\d+) steps (\d+) max (\d+) sum (\d+) mse (?:0x)?([0-9a-fA-F]{16})")
_CLOCK = re.compile(r"^PIL clock (instret|ticks) (\d+)")
_EXIT = re.compile(r"^PIL exit (-?\d+)(.*)$")
_PASS = re.compile(r"^PIL pass (\d+) (\d+)$")


def parse_console(text: str) -> dict:
    """The image's console: clock, per-iteration step costs (in instructions: ticks scaled by
    1e9 / HZ under -icount shift=0), the node's own MSE bits per iteration, the planner mode's
    per-pass costs, final counters."""
    out = {"clock": None, "hz": None, "iterations": [], "passes": [], "exit": None, "counters": {}}
    scale = 1.0
    for line in text.splitlines():
        m = _CLOCK.match(line)
        if m:
            out["clock"], out["hz"] = m.group(1), int(m.group(2))
            scale = 1.0 if m.group(1) == "instret" else 1e9 / int(m.group(2))
            continue
        m = _ITER.match(line)
        if m:
            n, steps, mx, total = (int(m.group(i)) for i in range(1, 5))
            mse = _from_bits(m.group(5))
            out["iterations"].append({
                "iteration": n, "steps": steps,
                "max_instructions": round(mx * scale),
                "mean_instructions": (total * scale / steps) if steps else None,
                "node_mse": mse})
            continue
        m = _PASS.match(line)
        if m:  # planner mode: one line per pass (j of the command, its cost)
            out["passes"].append({"j": int(m.group(1)), "instructions": round(int(m.group(2)) * scale)})
            continue
        m = _EXIT.match(line)
        if m:
            out["exit"] = int(m.group(1))
            p = m.group(2).split()
            out["counters"] = {p[i]: int(p[i + 1]) for i in range(0, len(p) - 1, 2)}
            if "max" in out["counters"]:
                out["counters"]["max_instructions"] = round(out["counters"]["max"] * scale)
    out["resolution_instructions"] = scale
    return out


def _from_bits(h: str) -> float:
    return struct.unpack(">d", bytes.fromhex(h))[0]


# ------------------------------------------------------------------ one run
def track_args(exp: dict, exp_id: str) -> list:
    """The tracking image's command line (pil_main.c): the tracker options, reals as bits."""
    from sil.transport.lcm_bus import fnv1a64, track_config_text
    K, iters = exp["K"], exp["iterations"]
    hash_ = fnv1a64(track_config_text(K, iters, exp_id))
    args = ["mode=track", f"law={exp['law']}", f"K={K}", f"iterations={iters}",
            f"hash={hash_:016x}", "seq0=1", f"resend_us={exp['resend_ms'] * 1000}",
            f"timeout_us={exp['timeout_ms'] * 1000}"]
    for key in ("eta", "rho", "lambda", "mu", "alpha", "beta", "phi1", "eps"):
        args.append(f"{key}={real_bits(exp[key])}")
    args.append(f"diverge={real_bits(exp['diverge_limit'])}")
    return args


PLAN_REALS = ("kappa", "beta", "Po", "step", "alpha", "d", "n", "lm_ratio", "lm_cos",
              "vt_turn_deg", "vt_timeout", "goal_tol", "turn_deg")


def plan_args(scn, method: str, exp_id: str, resend_ms: int, timeout_ms: int) -> list:
    """The planner image's command line (pil_main.c mode=plan): the task only (method, the
    resolved planner keys, start, goal; reals as the bits of their doubles) and the hash of
    the configuration text the robot plant checks (sil.plants.robot.plan_config_text)."""
    from sil.plants.robot import plan_config_text
    from sil.transport.lcm_bus import fnv1a64
    p = scn.planner
    hash_ = fnv1a64(plan_config_text(scn.dim, scn.start, scn.goal, exp_id))
    args = ["mode=plan", f"method={method}", f"dim={scn.dim}", f"J={int(p['J'])}",
            f"vt_side={p['vt_side']}", f"hash={hash_:016x}", "seq0=1",
            f"resend_us={resend_ms * 1000}", f"timeout_us={timeout_ms * 1000}"]
    args += [f"{k}={real_bits(p[k])}" for k in PLAN_REALS]
    for name, pt in (("start", scn.start), ("goal", scn.goal)):
        args.append(f"{name}=" + ",".join(real_bits(v) for v in pt[:scn.dim]))
    return args


def run_track(exp: dict, run_dir: pathlib.Path, target: str, cross_dir: pathlib.Path,
              exp_id: str, faults: Optional[dict] = None, timeout_s: Optional[float] = None) -> dict:
    """Boots target's PIL image with exp's tracker options and serves the tracking plant over
    its UART until the node stops; returns {"node", "plant", "seconds", "plant_counts",
    "link", "console", "error"} (node: the image's semihosting exit status). timeout_s: the
    wall-time limit (default 120 s + 0.25 s per step: a CMSDK UART under qemu needs 20-30 ms)."""
    from sil.plants.tracking import TrackingPlant
    from sil.plants.tracking_can import CanPlant

    K, iters = exp["K"], exp["iterations"]
    if timeout_s is None:
        timeout_s = 120.0 + 0.25 * K * iters
    return serve(target, cross_dir, track_args(exp, exp_id), run_dir,
                 lambda link: CanPlant(link, cb.Codec(), TrackingPlant(exp["a_k"], exp["plant"]),
                                       K, iters, exp_id),
                 faults, timeout_s, 2.0 * exp["timeout_ms"] / 1000.0 + 30.0)


def run_plan(scn, method: str, run_dir: pathlib.Path, target: str, cross_dir: pathlib.Path,
             exp_id: str, sense_radius: float, faults: Optional[dict] = None,
             resend_ms: int = 200, timeout_ms: int = 5000,
             timeout_s: Optional[float] = None) -> dict:
    """Boots target's PIL image in planner mode with scn's task and serves the robot plant
    (sil.plants.robot_can.RobotCanPlant: the CAN SIL's plant and frames) over its UART; returns
    what run_track returns. timeout_s: default 120 s + 1 s per allowed pass (J)."""
    from sil.plants.robot import Robot
    from sil.plants.robot_can import RobotCanPlant

    if timeout_s is None:
        timeout_s = 120.0 + 1.0 * min(int(scn.planner["J"]), 100000)
    return serve(target, cross_dir, plan_args(scn, method, exp_id, resend_ms, timeout_ms), run_dir,
                 lambda link: RobotCanPlant(link, cb.Codec(), Robot(scn, sense_radius), exp_id),
                 faults, timeout_s, 2.0 * timeout_ms / 1000.0 + 30.0)


def serve(target: str, cross_dir: pathlib.Path, image_args: list, run_dir: pathlib.Path,
          make_plant, faults: Optional[dict], timeout_s: float, lost_s: float) -> dict:
    """Boots target's PIL image with image_args (its semihosting command line), serves the
    plant make_plant(link) builds (a sil.plants.server.Server) over the image's UART until the
    image exits; run_dir gets qemu.cmd, pil.out (the console) and node.candump. lost_s: wall
    seconds without a line after which the plant counts the node lost. A stop signal
    (sil.runner.handle_stop_signals) stops qemu: node exit 5, error "interrupted by SIG..."."""
    from sil import runner
    run_dir = pathlib.Path(run_dir).resolve()
    t = targets(cross_dir)
    if target not in t:
        raise ValueError(f"unknown PIL target {target!r} (built: {', '.join(sorted(t))})")
    info = t[target]
    tmp = tempfile.mkdtemp(prefix="navctl-pil-")
    sock_path = os.path.join(tmp, "uart.sock")
    srv = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    srv.bind(sock_path)
    srv.listen(1)
    cmd = shlex.split(info["qemu"]) + ["-serial", f"unix:{sock_path}", "-kernel", info["elf"],
                                       "-append", " ".join(image_args)]
    (run_dir / "qemu.cmd").write_text(shlex.join(cmd) + "\n")
    console = open(run_dir / "pil.out", "w")
    t0 = time.monotonic()
    q = subprocess.Popen(cmd, stdout=console, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    res = {"node": None, "plant": None, "seconds": 0.0, "plant_counts": None, "link": None,
           "error": None}
    link = None
    try:
        srv.settimeout(30.0)
        try:
            conn, _ = srv.accept()
        except socket.timeout:
            raise RuntimeError("qemu did not connect to the UART socket within 30 s") from None
        link = SerialLink(conn, run_dir / "node.candump", faults)
        plant = make_plant(link)
        plant_code = None
        last = time.monotonic()
        while q.poll() is None:
            if runner.stop_signal():  # INT, TERM, HUP (runner.handle_stop_signals): qemu stopped
                res["error"] = f"interrupted by {runner.stop_signal()}"
                q.kill()
                break
            if time.monotonic() - t0 > timeout_s:
                res["error"] = f"the PIL run timed out after {timeout_s:.0f} s"
                break
            try:
                fr = link.recv(0.2)
            except EOFError:
                break
            if fr is not None:
                last = time.monotonic()
                plant.on_frame(*fr)
            elif time.monotonic() - last > lost_s and plant_code is None:
                plant_code = 4
        try:
            rc = q.wait(timeout=30.0)
        except subprocess.TimeoutExpired:
            q.kill()
            rc = q.wait()
            res["error"] = res["error"] or "qemu did not exit after the run"
        res["node"] = 5 if runner.interrupted(res["error"]) else rc
        if plant_code is None:
            plant_code = 6 if plant.mismatch else (0 if plant.stopped else 4)
        res["plant"] = plant_code
        res["plant_counts"] = dict(plant.counts)
        res["link"] = dict(link.stats)
    except Exception as exc:  # noqa: BLE001 - reported in metrics.json; qemu is stopped below
        res["error"] = f"{type(exc).__name__}: {exc}"
        res["node"] = 5
    finally:
        if q.poll() is None:
            q.kill()
            q.wait()
        console.close()
        if link is not None:
            link.close()
        srv.close()
        try:
            os.unlink(sock_path)
            os.rmdir(tmp)
        except OSError:
            pass
    res["seconds"] = time.monotonic() - t0
    res["console"] = parse_console((run_dir / "pil.out").read_text(errors="replace"))
    return res
