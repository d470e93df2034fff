"""The SIL's CAN bus, Python side (CAN FD, or the classic-CAN profile through
sil/transport/can_classic.py): the frames of msgs/navctl.dbc (cantools), their CRC, a
python-can SocketCAN bus with its own candump log, and a candump log reader.

Frames (see msgs/navctl.dbc and firmware/frames/can_frames.h): 64-byte CAN FD payloads,
bytes 0-3 the sequence number, bytes 62-63 a CRC-16/CCITT-FALSE over bytes 0-61 (little-endian).
Real values are IEEE doubles, encoded and decoded raw (scaling off), so bits pass unchanged.
"""
from __future__ import annotations

import binascii
import errno
import pathlib
import struct
import time
from typing import Dict, Iterator, Optional, Tuple

import can
import cantools
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
DBC_PATH = ROOT / "msgs" / "navctl.dbc"

ID_TRACK_CMD = 0x100     # Node -> Plant
ID_TRACK_STATE = 0x101   # Plant -> Node
ID_RUN_NODE = 0x110      # Node -> Plant
ID_RUN_PLANT = 0x111     # Plant -> Node
ID_NODE_STATUS = 0x120   # Node -> anyone
ID_TRACK_CMD_M = 0x109   # Node -> Plant: m = 2..4 channels (the MFAC family's MIMO form)
ID_TRACK_STATE_M = 0x10A  # Plant -> Node: m = 2 channels
ID_BLOCK_BASE, ID_BLOCK_MASK = 0x100, 0x700
PAYLOAD = 64
CRC_OFFSET = 62

# run_control kinds, command status values (firmware/loop/transport.h)
START, ACK, BEGIN_ITERATION, END_ITERATION, STOP = 1, 2, 3, 4, 5
CODE_OK, CODE_MISMATCH = 0, 6

def crc16_ccitt_false(data: bytes) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor);
    crc16_ccitt_false(b"123456789") == 0x29B1 (binascii.crc_hqx is this CRC with init 0xFFFF)."""
    return binascii.crc_hqx(data, 0xFFFF)


class FrameError(ValueError):
    """A frame that failed its checks; .reason is 'id', 'length', 'crc' or 'value'."""

    def __init__(self, reason: str, text: str):
        super().__init__(text)
        self.reason = reason


class _Layout:
    """A struct format for one message, built from its cantools signals (byte-aligned,
    little-endian, 8/16/32/64 bits); None-equivalent when the message does not fit that shape."""

    _INT = {(8, False): "B", (8, True): "b", (16, False): "H", (16, True): "h",
            (32, False): "I", (32, True): "i", (64, False): "Q", (64, True): "q"}

    def __init__(self, msg):
        fields = []
        for s in msg.signals:
            if s.byte_order != "little_endian" or s.start % 8 or s.length not in (8, 16, 32, 64):
                raise ValueError(f"{msg.name}.{s.name}: not a byte-aligned little-endian signal")
            if s.is_float and s.length != 64:
                raise ValueError(f"{msg.name}.{s.name}: only doubles are supported")
            code = "d" if s.is_float else self._INT[(s.length, bool(s.is_signed))]
            fields.append((s.start // 8, code, s.name, s.is_float))
        fields.sort()
        fmt, pos = "<", 0
        for off, code, _, _ in fields:
            if off < pos:
                raise ValueError(f"{msg.name}: overlapping signals")
            fmt += f"{off - pos}x" if off > pos else ""
            fmt += code
            pos = off + struct.calcsize("<" + code)
        fmt += f"{msg.length - pos}x" if msg.length > pos else ""
        self.st = struct.Struct(fmt)
        self.names = [f[2] for f in fields]
        self.floats = [f[3] for f in fields]


class Codec:
    """Encoder/decoder of the navctl frames of the DBC. The frame layouts come from cantools'
    reading of the DBC; per frame, `fast` (default) packs with a struct format derived from
    those signals, checked at start-up to give the same bytes as cantools' own encode/decode;
    fast=False uses cantools for every frame."""

    def __init__(self, dbc_path: pathlib.Path = DBC_PATH, fast: bool = True):
        self.db = cantools.database.load_file(str(dbc_path), strict=True)
        self.by_id = {m.frame_id: m for m in self.db.messages}
        self.by_name = {m.name: m for m in self.db.messages}
        for m in self.db.messages:
            if not m.is_fd or m.length != PAYLOAD:
                raise ValueError(f"{dbc_path}: {m.name} is not a 64-byte CAN FD frame")
        self.layouts = {}
        if fast:
            for m in self.db.messages:
                lay = _Layout(m)
                self.layouts[m.name] = lay
                probe = {n: (0.1 + i if f else i + 1) for i, (n, f) in
                         enumerate(zip(lay.names, lay.floats))}
                ref = bytes(m.encode(probe, scaling=False, padding=False, strict=False))
                if lay.st.pack(*[probe[n] for n in lay.names]) != ref:
                    raise ValueError(f"{m.name}: struct layout disagrees with cantools")

    def encode(self, name: str, fields: Dict[str, object]) -> Tuple[int, bytes]:
        """(id, 64-byte payload with the CRC) of frame `name`; unnamed signals are 0."""
        m = self.by_name[name]
        lay = self.layouts.get(name)
        if lay is not None:
            vals = [float(fields.get(n, 0)) if f else int(fields.get(n, 0))
                    for n, f in zip(lay.names, lay.floats)]
            vals[lay.names.index("crc")] = 0
            raw = bytearray(lay.st.pack(*vals))
        else:
            data = {}
            for s in m.signals:
                v = fields.get(s.name, 0)
                data[s.name] = float(v) if s.is_float else int(v)
            data["crc"] = 0
            raw = bytearray(m.encode(data, scaling=False, padding=False, strict=True))
        c = crc16_ccitt_false(bytes(raw[:CRC_OFFSET]))
        raw[CRC_OFFSET] = c & 0xFF
        raw[CRC_OFFSET + 1] = c >> 8
        return m.frame_id, bytes(raw)

    def decode(self, frame_id: int, data: bytes) -> Tuple[str, Dict[str, object]]:
        """(name, signals) of a frame after the length, CRC and range checks; FrameError else."""
        m = self.by_id.get(frame_id)
        if m is None:
            raise FrameError("id", f"unknown frame ID 0x{frame_id:X}")
        if len(data) != PAYLOAD:
            raise FrameError("length", f"{m.name}: {len(data)} bytes, expected {PAYLOAD}")
        data = bytes(data)
        got = data[CRC_OFFSET] | (data[CRC_OFFSET + 1] << 8)
        if got != crc16_ccitt_false(data[:CRC_OFFSET]):
            raise FrameError("crc", f"{m.name}: CRC mismatch")
        lay = self.layouts.get(m.name)
        if lay is not None:
            sig = dict(zip(lay.names, lay.st.unpack(data)))
        else:
            sig = m.decode(data, decode_choices=False, scaling=False)
        if m.name in ("RunNode", "RunPlant") and not START <= sig["kind"] <= STOP:
            raise FrameError("value", f"{m.name}: kind {sig['kind']}")
        if m.name == "TrackCmd" and sig["status"] > 3:
            raise FrameError("value", f"TrackCmd: status {sig['status']}")
        if m.name == "TrackCmdM" and (sig["status"] > 3 or not 2 <= sig["m"] <= 4):
            raise FrameError("value", f"TrackCmdM: status {sig['status']} m {sig['m']}")
        if m.name == "TrackStateM" and sig["m"] != 2:
            raise FrameError("value", f"TrackStateM: m {sig['m']}")
        if m.name == "NavCmd" and (sig["status"] > 4 or sig["saturated"] > 3):
            raise FrameError("value", f"NavCmd: status {sig['status']}")
        if m.name == "NavState" and sig["collision"] > 1:
            raise FrameError("value", f"NavState: collision {sig['collision']}")
        if m.name == "NodeStatus" and sig["phase"] > 7:
            raise FrameError("value", f"NodeStatus: phase {sig['phase']}")
        return m.name, sig


def candump_line(ts: float, ifname: str, frame_id: int, data: bytes, fd: bool = True,
                 flags: int = 1) -> str:
    """One candump -L line: "(sec.usec) IF 101##1<hex>" (FD; flags nibble, 1 = BRS)."""
    sec = int(ts)
    usec = int(round((ts - sec) * 1e6))
    if usec >= 1000000:
        sec, usec = sec + 1, usec - 1000000
    sep = f"##{flags:X}" if fd else "#"
    return f"({sec}.{usec:06d}) {ifname} {frame_id:03X}{sep}{data.hex().upper()}\n"


def read_candump(path) -> Iterator[Tuple[float, str, int, bytes, bool]]:
    """(timestamp, interface, id, data, is_fd) of every data frame in a candump -L log
    (error frames and comments skipped)."""
    with open(path) as f:
        for line in f:
            parts = line.split()
            if len(parts) != 3 or not parts[0].startswith("("):
                continue
            ts = float(parts[0][1:-1])
            ident, _, rest = parts[2].partition("#")
            frame_id = int(ident, 16)
            if len(ident) == 8 and frame_id & 0x20000000:
                continue  # error frame
            if rest.startswith("#"):
                yield ts, parts[1], frame_id, bytes.fromhex(rest[2:]), True
            elif not rest.startswith("R"):
                yield ts, parts[1], frame_id, bytes.fromhex(rest), False


def read_messages(path) -> Iterator[Tuple[float, str, int, bytes, bool]]:
    """read_candump with the classic-CAN profile's parts put back together (each completed
    message once, as (ts, interface, id, 64-byte payload, False)); a CAN FD log unchanged."""
    from sil.transport.can_classic import reassemble_log
    return reassemble_log(read_candump(path))


def decode_candump(path, codec: Optional[Codec] = None) -> Dict[str, Dict[str, list]]:
    """Every valid navctl frame of a candump log, per frame name: {signal: [values in order]}
    plus "_t" (timestamps); frames failing their checks are counted under "_rejected"."""
    codec = codec or Codec()
    out: Dict[str, Dict[str, list]] = {"_rejected": {"count": [0]}}
    for ts, _if, fid, data, _fd in read_messages(path):
        try:
            name, sig = codec.decode(fid, data)
        except FrameError:
            out["_rejected"]["count"][0] += 1
            continue
        d = out.setdefault(name, {"_t": []})
        d["_t"].append(ts)
        for k, v in sig.items():
            d.setdefault(k, []).append(v)
    return out


def candump_arrays(path, codec: Optional[Codec] = None):
    """decode_candump as numpy arrays (float64 for doubles and timestamps, int64/uint64 else)."""
    res = {}
    for name, d in decode_candump(path, codec).items():
        res[name] = {}
        for k, v in d.items():
            if v and isinstance(v[0], float):
                res[name][k] = np.array(v, dtype=np.float64)
            elif v and max(v) >= 1 << 63:
                res[name][k] = np.array(v, dtype=np.uint64)
            else:
                res[name][k] = np.array(v, dtype=np.int64)
    return res


class CanBus:
    """A python-can SocketCAN bus on one interface, receiving the navctl ID block, with a
    candump -L log of every frame read and written. ENOBUFS on send is retried with back-off
    (counted in .stats['enobufs']).

    profile "fd" (default): each message one CAN FD frame (BRS). profile "classic": each
    64-byte payload goes out as classic parts of at most 8 bytes (sil/transport/can_classic.py,
    the twin of firmware/frames/can_seg), and recv gives back whole payloads; a message that
    failed its reassembly (a lost, stray or bad part) comes back as (id, b"") so the frame
    codec rejects it (length) and the caller counts it as malformed. .part_fault, when set, is
    called as part_fault(index, id, part) -> the parts to write instead (fault injection)."""

    def __init__(self, ifname: str, log_path: Optional[str] = None,
                 enobufs_budget_s: float = 1.0, profile: str = "fd"):
        from sil.transport import can_classic
        if profile not in can_classic.PROFILES:
            raise ValueError(f"CAN profile {profile!r}: fd or classic")
        self._can = can
        self.ifname = ifname
        self.profile = profile
        self.fd = profile == "fd"
        self.bus = can.Bus(interface="socketcan", channel=ifname, fd=self.fd,
                           receive_own_messages=False,
                           can_filters=[{"can_id": ID_BLOCK_BASE, "can_mask": ID_BLOCK_MASK,
                                         "extended": False}])
        self.log = open(log_path, "w", buffering=1 << 16) if log_path else None
        self.budget = enobufs_budget_s
        self.stats = dict(rx_frames=0, tx_frames=0, error_frames=0, enobufs=0)
        self.part_fault = None
        if not self.fd:
            self.seg = can_classic.Segmenter()
            self.rx = can_classic.Reassembler()
            self.parts_sent = 0

    def _write(self, frame_id: int, data: bytes) -> None:
        msg = self._can.Message(arbitration_id=frame_id, data=data, is_extended_id=False,
                                is_fd=self.fd, bitrate_switch=self.fd)
        waited, backoff = 0.0, 50e-6
        while True:
            try:
                self.bus.send(msg, timeout=1.0)
                break
            except self._can.CanOperationError as exc:
                code = getattr(exc, "error_code", None)
                if code not in (errno.ENOBUFS, errno.EAGAIN) or waited >= self.budget:
                    raise OSError(code or errno.EIO, f"send on {self.ifname}: {exc}") from exc
                self.stats["enobufs"] += 1
                time.sleep(backoff)
                waited += backoff
                backoff = min(backoff * 2, 5e-3)
        self.stats["tx_frames"] += 1
        if self.log is not None:
            self.log.write(candump_line(time.time(), self.ifname, frame_id, data, fd=self.fd))

    _CLASSIC = struct.Struct("=IB3x8s")  # struct can_frame: id, len, pad, res0, len8_dlc, data

    def _write_classic(self, frame_id: int, data: bytes) -> None:
        """One classic frame straight on the socket (a message is 10 of them: python-can's
        per-message path costs several times more under emulation)."""
        raw = self._CLASSIC.pack(frame_id & 0x7FF, len(data), data)
        waited, backoff = 0.0, 50e-6
        while True:
            try:
                self.bus.socket.send(raw)
                break
            except OSError as exc:
                if exc.errno not in (errno.ENOBUFS, errno.EAGAIN) or waited >= self.budget:
                    raise OSError(exc.errno or errno.EIO, f"send on {self.ifname}: {exc}") from exc
                self.stats["enobufs"] += 1
                time.sleep(backoff)
                waited += backoff
                backoff = min(backoff * 2, 5e-3)
        self.stats["tx_frames"] += 1
        if self.log is not None:
            self.log.write(candump_line(time.time(), self.ifname, frame_id, data, fd=False))

    def send(self, frame_id: int, data: bytes) -> None:
        """Writes one message: a CAN FD frame (BRS), or its classic parts; raises OSError when
        the queue stays full."""
        if self.fd:
            self._write(frame_id, data)
            return
        for part in self.seg.parts(data):
            i = self.parts_sent
            self.parts_sent += 1
            for p in (self.part_fault(i, frame_id, part) if self.part_fault else (part,)):
                self._write_classic(frame_id, p)

    def _recv_frame(self, deadline: float):
        while True:
            msg = self.bus.recv(timeout=max(0.0, deadline - time.monotonic()))
            if msg is None:
                return None
            self.stats["rx_frames"] += 1
            if msg.is_error_frame:
                self.stats["error_frames"] += 1
                if self.log is not None:
                    self.log.write(f"({msg.timestamp:.6f}) {self.ifname} "
                                   f"{msg.arbitration_id | 0x20000000:08X}#\n")
                continue
            data = bytes(msg.data)
            if self.log is not None:
                self.log.write(candump_line(msg.timestamp, self.ifname, msg.arbitration_id, data,
                                            fd=msg.is_fd, flags=1 if msg.bitrate_switch else 0))
            return msg.arbitration_id, data, msg.is_fd

    def recv(self, timeout: float):
        """(id, data) of the next message within timeout seconds, or None. Error frames are
        counted and skipped. Classic: (id, payload) once its last part is in; (id, b"") for a
        message that failed its reassembly."""
        deadline = time.monotonic() + max(0.0, timeout)
        while True:
            fr = self._recv_frame(deadline)
            if fr is None:
                return None
            fid, data, is_fd = fr
            if self.fd or is_fd:
                return fid, data
            res, payload = self.rx.feed(fid, data)
            if res == 1:
                return fid, payload
            if res < 0:
                return fid, b""

    def seg_stats(self) -> dict:
        """The reassembler's counters (classic), prefixed seg_; {} for CAN FD."""
        return {} if self.fd else {f"seg_{k}": v for k, v in self.rx.stats.items()}

    def close(self) -> None:
        self.bus.shutdown()
        if self.log is not None:
            self.log.close()
            self.log = None


def bits(x: float) -> int:
    """The IEEE bits of a double (for bit-for-bit comparisons)."""
    return struct.unpack("<Q", struct.pack("<d", x))[0]


__all__ = ["Codec", "CanBus", "FrameError", "crc16_ccitt_false", "read_candump", "read_messages",
           "decode_candump", "candump_arrays", "candump_line", "bits"]
