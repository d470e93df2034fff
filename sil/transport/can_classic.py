"""The classic-CAN profile's segmentation layer, Python twin of firmware/frames/can_seg.[ch]
(the same parts, byte for byte, and the same receive rules): one CAN FD payload of the frame
layer (up to 64 bytes, already carrying its seq and CRC) is cut into classic ISO 11898-1 data
frames of at most 8 bytes, all on the payload's own 11-bit ID, and put back together on
receive. The layer never looks inside the payload.

Part: byte 0 = part index (bits 0-3) | 0x10 on the last part | transfer tag << 5 (the low 3
bits of the sender's message counter); then up to 7 payload bytes (part i: bytes 7i..7i+6).
Every part but the last has DLC 8. msgs/navctl-classic.dbc describes the parts; the
reassembled payload is the FD message of msgs/navctl.dbc with the same ID.

Receive rules (per ID, parts in any order: a controller with several mailboxes or Linux's
per-CPU receive queues can reorder frames of one ID): a part with the tag of the message being
gathered fills its place; a copy of a part already held is ignored (double reception); the
message is complete when its last part and every part before it are in. A part with another
tag starts the next message and the incomplete one is reported lost (E_GAP); two different
parts with one index, a bad part or a part beyond the last drop the message, reported once
(its later parts are skipped).
"""
from __future__ import annotations

from typing import Dict, Iterator, List, Optional, Tuple

FRAME = 8
PART_DATA = 7
MAX_PAYLOAD = 64
MAX_PARTS = 10
LAST = 0x10
TAG_SHIFT = 5
TAG_MASK = 0x07
RX_SLOTS = 4

# outcomes of Reassembler.feed (can_seg_status_t)
PENDING, DONE, REPEAT, SKIP = 0, 1, 2, 3
E_FORMAT, E_STRAY, E_GAP = -2, -3, -4
PROFILES = ("fd", "classic")


def parts_of(n: int) -> int:
    """Parts of an n-byte payload (1 for 0 bytes), 0 when n > 64."""
    if n > MAX_PAYLOAD:
        return 0
    return 1 if n == 0 else (n + PART_DATA - 1) // PART_DATA


def cut(payload: bytes, tag: int) -> List[bytes]:
    """The classic parts (each <= 8 bytes) of payload with transfer tag (0..7)."""
    n = parts_of(len(payload))
    if n == 0:
        raise ValueError(f"a payload of {len(payload)} bytes (at most {MAX_PAYLOAD})")
    out = []
    for i in range(n):
        hdr = i | (LAST if i + 1 == n else 0) | ((tag & TAG_MASK) << TAG_SHIFT)
        out.append(bytes([hdr]) + bytes(payload[i * PART_DATA:(i + 1) * PART_DATA]))
    return out


class Segmenter:
    """Sender state: the message counter whose low 3 bits tag each message's parts."""

    def __init__(self):
        self.messages = 0

    def parts(self, payload: bytes) -> List[bytes]:
        tag = self.messages & TAG_MASK
        self.messages += 1
        return cut(payload, tag)


class _Slot:
    __slots__ = ("id", "age", "busy", "dead", "tag", "n_parts", "max_idx", "last_n", "have", "buf")

    def __init__(self):
        self.id, self.age, self.tag = 0, 0, 0
        self.free()

    def free(self):
        self.busy, self.dead = False, False
        self.n_parts, self.max_idx, self.last_n, self.have = 0, 0, 0, 0
        self.buf = bytearray(MAX_PAYLOAD)

    def in_use(self) -> bool:
        return self.busy or self.dead or self.have != 0

    def part_len(self, idx: int) -> int:
        return self.last_n if self.n_parts and idx + 1 == self.n_parts else PART_DATA

    def same_part(self, idx: int, last: bool, data: bytes) -> bool:
        n = len(data) - 1
        if not self.have & (1 << idx) or last != (self.n_parts == idx + 1) or n != self.part_len(idx):
            return False
        off = idx * PART_DATA
        return bytes(self.buf[off:off + n]) == bytes(data[1:])


class Reassembler:
    """Receiver state (can_seg_rx_t): RX_SLOTS messages of different IDs at once, parts in any
    order; .stats."""

    def __init__(self):
        self.slots = [_Slot() for _ in range(RX_SLOTS)]
        self.clock = 0
        self.stats = dict(parts=0, messages=0, repeats=0, skipped=0, format=0, stray=0, gaps=0,
                          lost=0)

    def _slot_of(self, fid: int) -> Optional[_Slot]:
        for s in self.slots:
            if s.in_use() and s.id == fid:
                return s
        return None

    def _older(self, a: _Slot, b: _Slot) -> bool:
        return ((self.clock - a.age) & 0xFFFFFFFF) > ((self.clock - b.age) & 0xFFFFFFFF)

    def _slot_new(self) -> _Slot:
        best, rank_best = None, 3
        for s in self.slots:
            rank = 2 if s.busy else (1 if s.in_use() else 0)
            if rank < rank_best or (rank == rank_best and best is not None and self._older(s, best)):
                best, rank_best = s, rank
        if best.busy:
            self.stats["lost"] += 1
        return best

    def _give_up(self, s: Optional[_Slot]) -> None:
        if s is None:
            return
        if s.busy:
            self.stats["lost"] += 1
        s.free()

    def _kill(self, s: Optional[_Slot]) -> None:
        if s is not None and s.busy:
            tag = s.tag
            self._give_up(s)
            s.dead, s.tag, s.age = True, tag, self.clock

    def feed(self, fid: int, data: bytes) -> Tuple[int, Optional[bytes]]:
        """(outcome, payload or None) of one received classic frame (can_seg_rx_feed)."""
        st = self.stats
        st["parts"] += 1
        self.clock = (self.clock + 1) & 0xFFFFFFFF
        s = self._slot_of(fid)
        dlc = len(data)
        if dlc < 1 or dlc > FRAME:
            self._kill(s)
            st["format"] += 1
            return E_FORMAT, None
        hdr = data[0]
        idx, last, tag = hdr & 0x0F, bool(hdr & LAST), (hdr >> TAG_SHIFT) & TAG_MASK
        n = dlc - 1
        off = idx * PART_DATA
        if (idx >= MAX_PARTS or off + n > MAX_PAYLOAD or (not last and dlc != FRAME)
                or (last and idx > 0 and n == 0)):
            self._kill(s)
            st["format"] += 1
            return E_FORMAT, None
        if s is not None and s.dead and tag == s.tag:
            s.age = self.clock
            st["skipped"] += 1
            return SKIP, None
        if (s is not None and not s.busy and not s.dead and tag == s.tag
                and s.same_part(idx, last, data)):
            s.age = self.clock
            st["repeats"] += 1
            return REPEAT, None
        res = PENDING
        if s is not None and s.busy and tag == s.tag:
            if s.have & (1 << idx):
                if s.same_part(idx, last, data):
                    s.age = self.clock
                    st["repeats"] += 1
                    return REPEAT, None
                self._kill(s)
                st["stray"] += 1
                return E_STRAY, None
            if (s.n_parts and idx >= s.n_parts) or (last and s.max_idx > idx):
                self._kill(s)
                st["format"] += 1
                return E_FORMAT, None
        else:
            if s is not None and s.busy:
                self._give_up(s)
                st["gaps"] += 1
                res = E_GAP
            elif s is not None:
                s.free()
            else:
                s = self._slot_new()
                s.free()
            s.id, s.busy, s.tag = fid, True, tag
        s.buf[off:off + n] = bytes(data[1:])
        s.have |= 1 << idx
        s.max_idx = max(s.max_idx, idx)
        if last:
            s.n_parts, s.last_n = idx + 1, n
        s.age = self.clock
        if not s.n_parts or s.have != (1 << s.n_parts) - 1:
            return res, None
        s.busy = False
        st["messages"] += 1
        return DONE, bytes(s.buf[:(s.n_parts - 1) * PART_DATA + s.last_n])

    def flush(self) -> None:
        for s in self.slots:
            self._give_up(s)


def reassemble_log(frames) -> Iterator[Tuple[float, str, int, bytes, bool]]:
    """The frames of a candump log (sil.transport.can_bus.read_candump tuples) with the classic
    parts put back together: FD frames as they are, each completed classic message once (its
    last part's time stamp, is_fd False); a part refused by the reassembler is given as it is
    (so a reader rejects it as a frame of the wrong length, as it rejects a stray classic frame
    in a CAN FD log); parts still waiting for the rest are left out. One reassembler per
    interface."""
    rx: Dict[str, Reassembler] = {}
    for ts, ifname, fid, data, is_fd in frames:
        if is_fd:
            yield ts, ifname, fid, data, True
            continue
        r = rx.setdefault(ifname, Reassembler())
        res, payload = r.feed(fid, data)
        if res == DONE:
            yield ts, ifname, fid, payload, False
        elif res < 0:
            yield ts, ifname, fid, data, False


__all__ = ["cut", "parts_of", "Segmenter", "Reassembler", "reassemble_log", "PROFILES"]
