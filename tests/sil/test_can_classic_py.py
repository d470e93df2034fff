"""The classic-CAN profile's segmentation, Python side (sil/transport/can_classic.py), host only:
the twin of firmware/frames/can_seg gives the same parts byte for byte and the same receive
outcomes on one long scripted sequence (driven through build/test/can/can_seg_trace); every
length 0..64; lost, repeated, stray, interleaved and bad parts; the log readers put a classic
log back together into the messages of the same run over CAN FD; cantools reads
msgs/navctl-classic.dbc and, with navctl.dbc, decodes a reassembled message."""
import pathlib
import random
import subprocess

import pytest

from sil.transport import can_bus as cb
from sil.transport import can_classic as cc

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _track_state():
    return cb.Codec().encode("TrackState", dict(seq=0x01020304, iteration=3, k=17, t_us=1000,
                                                 y=0.125, yd=-0.5))


def test_pinned_parts_match_the_c_test():
    """The bytes tests/can/test_can_seg.c pins for the same TrackState with tag 2."""
    fid, payload = _track_state()
    parts = cc.cut(payload, 2)
    assert len(parts) == 10 and all(len(p) == 8 for p in parts[:9]) and len(parts[9]) == 2
    assert parts[0] == bytes([0x40, 0x04, 0x03, 0x02, 0x01, 0x03, 0x00, 0x00])
    assert parts[9] == bytes([0x59, payload[63]])
    seg = cc.Segmenter()
    tags = [seg.parts(payload)[0][0] >> 5 for _ in range(10)]
    assert tags == [0, 1, 2, 3, 4, 5, 6, 7, 0, 1]


def test_every_length_roundtrip():
    seg, rx = cc.Segmenter(), cc.Reassembler()
    for n in range(65):
        payload = bytes((i * 37 + n) & 0xFF for i in range(n))
        parts = seg.parts(payload)
        assert len(parts) == cc.parts_of(n) == max(1, -(-n // 7))
        assert all(1 <= len(p) <= 8 for p in parts) and all(len(p) == 8 for p in parts[:-1])
        outs = [rx.feed(0x101, p) for p in parts]
        assert [o[0] for o in outs] == [cc.PENDING] * (len(parts) - 1) + [cc.DONE]
        assert outs[-1][1] == payload
    assert rx.stats["messages"] == 65 and rx.stats["lost"] == 0
    with pytest.raises(ValueError):
        cc.cut(bytes(65), 0)


def test_lost_repeated_stray_and_interleaved_parts():
    _, payload = _track_state()
    seg = cc.Segmenter()
    for drop in range(10):  # any lost part: never delivered, reported once; the next message is
        rx = cc.Reassembler()
        parts = seg.parts(payload)
        res = [rx.feed(0x101, p)[0] for i, p in enumerate(parts) if i != drop]
        assert res == [cc.PENDING] * 9  # incomplete, not reported yet
        nxt = [rx.feed(0x101, p)[0] for p in seg.parts(payload)]
        assert nxt == [cc.E_GAP] + [cc.PENDING] * 8 + [cc.DONE]  # reported once, next is whole
    for dup in range(10):  # a part received twice in a row: ignored
        rx = cc.Reassembler()
        got = []
        for i, p in enumerate(seg.parts(payload)):
            got.append(rx.feed(0x101, p)[0])
            if i == dup:
                got.append(rx.feed(0x101, p)[0])
        assert got.count(cc.REPEAT) == 1 and got.count(cc.DONE) == 1
    rx = cc.Reassembler()
    a, b = seg.parts(payload), seg.parts(payload)
    assert rx.feed(0x101, b[3])[0] == cc.PENDING  # a stray with nothing started
    got = [rx.feed(0x101, p) for p in a]  # reported when the next message starts: it is whole
    assert [g[0] for g in got] == [cc.E_GAP] + [cc.PENDING] * 8 + [cc.DONE]
    assert got[-1][1] == payload
    a = seg.parts(payload)
    for p in a[:4]:
        rx.feed(0x101, p)
    forged = a[2][:3] + bytes([a[2][3] ^ 1]) + a[2][4:]  # index 2 again, other bytes
    assert rx.feed(0x101, forged)[0] == cc.E_STRAY
    assert all(rx.feed(0x101, p)[0] == cc.SKIP for p in a[4:])  # reported once
    assert rx.stats["lost"] == 2 and rx.stats["messages"] == 1
    # any order: reversed
    rx = cc.Reassembler()
    got = [rx.feed(0x101, p) for p in reversed(seg.parts(payload))]
    assert [g[0] for g in got] == [cc.PENDING] * 9 + [cc.DONE] and got[-1][1] == payload
    # two IDs interleaved part by part: both whole
    rx = cc.Reassembler()
    _, other = cb.Codec().encode("RunPlant", dict(seq=9, kind=cb.ACK))
    pa, pb = cc.Segmenter().parts(payload), cc.Segmenter().parts(other)
    done = {}
    for x, y in zip(pa, pb):
        for fid, p in ((0x101, x), (0x111, y)):
            r, data = rx.feed(fid, p)
            if r == cc.DONE:
                done[fid] = data
    assert done == {0x101: payload, 0x111: other}
    # bad parts
    for bad in (b"", bytes(9), bytes([0x0A]) + bytes(7), bytes([0x00]) + bytes(6),
                bytes([0x19, 1, 2]), bytes([0x13])):
        assert cc.Reassembler().feed(0x101, bad)[0] == cc.E_FORMAT


def _script(rng):
    """A long sequence of commands for can_seg_trace and the twin (random frames, whole
    messages with a part lost, repeated, swapped or forged, interleaved IDs, flushes)."""
    seg = cc.Segmenter()
    cmds = []
    for _ in range(1500):
        op = rng.randrange(10)
        fid = 0x100 + rng.randrange(6)
        if op < 3:
            data = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 9)))
            if data and rng.random() < 0.7:  # a plausible header
                data = bytes([rng.randrange(10) | rng.choice((0, 0x10)) | rng.randrange(8) << 5]) + data[1:]
            cmds.append(("feed", fid, data))
        elif op < 9:
            n = rng.choice((0, 1, 6, 7, 8, 13, 14, 15, 63, 64, rng.randrange(65)))
            parts = seg.parts(bytes(rng.randrange(256) for _ in range(n)))
            harm, k = rng.randrange(6), rng.randrange(len(parts))
            if harm == 5 and len(parts[k]) > 1:  # a forged part: its index with other bytes
                parts.insert(k + 1, parts[k][:1] + bytes([parts[k][1] ^ 0x40]) + parts[k][2:])
            elif harm == 1:
                del parts[k]
            elif harm == 2:
                parts.insert(k, parts[k])
            elif harm == 3 and k + 1 < len(parts):
                parts[k], parts[k + 1] = parts[k + 1], parts[k]
            for p in parts:
                cmds.append(("feed", fid, p))
                if harm == 4 and rng.random() < 0.3:  # another ID in between
                    cmds.append(("feed", fid ^ 1, cc.cut(bytes(3), 5)[0]))
        else:
            cmds.append(("flush",))
    cmds.append(("stats",))
    return cmds


def test_python_twin_equals_c(bindir):
    """One long scripted sequence through firmware/frames/can_seg (can_seg_trace) and through
    the twin: the same outcome, the same payloads, the same counters; and the same parts for
    every length and tag."""
    trace = bindir.parent.parent / "test" / "can" / "can_seg_trace"
    assert trace.exists(), f"{trace} missing (make builds it: mk/can.mk)"
    rng = random.Random(17)
    cmds = _script(rng)
    lines = []
    for c in cmds:
        if c[0] == "feed":
            lines.append(f"feed {c[1]:x} {c[2].hex() or '-'}")
        else:
            lines.append(c[0])
    cuts = []
    for n in range(65):
        payload = bytes(rng.randrange(256) for _ in range(n))
        tag = rng.randrange(8)
        cuts.append((payload, tag))
        lines.append(f"cut {tag:x} {payload.hex()}")
    out = subprocess.run([str(trace)], input="\n".join(lines) + "\n", capture_output=True,
                         text=True, check=True, timeout=60).stdout.splitlines()
    assert len(out) == len(lines)
    rx = cc.Reassembler()
    want = []
    for c in cmds:
        if c[0] == "feed":
            r, data = rx.feed(c[1], c[2])
            want.append(f"1 {c[1]:x} {data.hex()}" if r == cc.DONE else str(r))
        elif c[0] == "flush":
            before = rx.stats["lost"]
            rx.flush()
            want.append(f"lost {rx.stats['lost'] - before}")
        else:
            s = rx.stats
            want.append(f"stats parts {s['parts']} messages {s['messages']} repeats {s['repeats']} "
                        f"skipped {s['skipped']} format {s['format']} stray {s['stray']} gaps {s['gaps']} lost {s['lost']}")
    for payload, tag in cuts:
        want.append("parts " + " ".join(p.hex() for p in cc.cut(payload, tag)))
    assert out == want
    outcomes = {w.split()[0] for w in want}
    assert {"1", "0", "2", "3", "-2", "-3", "-4"} <= outcomes  # every outcome was exercised
    assert rx.stats["messages"] > 300 and rx.stats["lost"] > 50


def _write_log(path, frames, fd):
    with open(path, "w") as f:
        for i, (fid, data) in enumerate(frames):
            f.write(cb.candump_line(1000.0 + i * 1e-3, "vcan0", fid, data, fd=fd))


def test_log_readers_put_classic_logs_back_together(tmp_path):
    """The same messages logged as CAN FD frames and as classic parts read back the same
    (sil.logs.candump.messages, can_bus.decode_candump); a lost part leaves its message out."""
    from sil.logs import candump
    codec = cb.Codec()
    msgs = []
    for k in range(1, 6):
        msgs.append(codec.encode("TrackCmd", dict(seq=k, iteration=1, k=k, u=0.1 * k)))
        msgs.append(codec.encode("TrackState", dict(seq=k, iteration=1, k=k + 1, y=-0.5 * k, yd=1.0)))
    _write_log(tmp_path / "fd.candump", msgs, True)
    seg_n, seg_p = cc.Segmenter(), cc.Segmenter()
    parts = []
    for fid, data in msgs:
        seg = seg_n if fid == cb.ID_TRACK_CMD else seg_p
        parts += [(fid, p) for p in seg.parts(data)]
    _write_log(tmp_path / "classic.candump", parts, False)
    assert len(parts) == 10 * len(msgs)

    def view(path):
        return [(ch, vars(m)) for ch, m, _ in candump.messages(path)]
    assert view(tmp_path / "classic.candump") == view(tmp_path / "fd.candump")
    a = cb.decode_candump(tmp_path / "fd.candump")
    b = cb.decode_candump(tmp_path / "classic.candump")
    assert {k: {s: v for s, v in d.items() if s != "_t"} for k, d in a.items()} == \
        {k: {s: v for s, v in d.items() if s != "_t"} for k, d in b.items()}
    assert candump.frame_counts(tmp_path / "classic.candump")["TrackState"] == 5
    del parts[13]  # a middle part of the second message (a TrackState)
    _write_log(tmp_path / "lost.candump", parts, False)
    lost = cb.decode_candump(tmp_path / "lost.candump")
    assert len(lost["TrackState"]["seq"]) == 4 and 1 not in lost["TrackState"]["seq"]
    assert lost["_rejected"]["count"][0] == 1  # reported when the next TrackState began


def test_classic_dbc_loads_and_decodes_a_reassembled_message():
    """msgs/navctl-classic.dbc: every frame of navctl.dbc as a classic 8-byte part frame on the
    same ID (part header signals, then the payload bytes); cantools decodes each part's header,
    and the payload put back together decodes with the FD message of the same ID."""
    import cantools
    classic = cantools.database.load_file(str(ROOT / "msgs" / "navctl-classic.dbc"), strict=True)
    fd = cb.Codec().db
    assert {m.frame_id for m in classic.messages} == {m.frame_id for m in fd.messages}
    for m in classic.messages:
        assert not m.is_fd and not m.is_extended_frame and m.length == 8
        assert m.name == fd.get_message_by_frame_id(m.frame_id).name + "Part"
    fid, payload = _track_state()
    pm = classic.get_message_by_frame_id(fid)
    gathered = b""
    for i, p in enumerate(cc.cut(payload, 5)):
        padded = p + bytes(8 - len(p))
        sig = pm.decode(padded, decode_choices=False, scaling=False)
        assert sig["part_index"] == i and sig["part_tag"] == 5
        assert sig["part_last"] == (1 if i == 9 else 0)
        assert sig["part_data"].to_bytes(7, "little") == padded[1:]
        gathered += padded[1:len(p)]
    assert gathered == payload
    s = fd.get_message_by_frame_id(fid).decode(gathered, scaling=False)
    assert s["seq"] == 0x01020304 and s["k"] == 17 and cb.bits(s["yd"]) == cb.bits(-0.5)
    # the file is what tools/gen_classic_dbc.py writes from navctl.dbc (a new FD frame needs it)
    import sys
    chk = subprocess.run([sys.executable, str(ROOT / "tools" / "gen_classic_dbc.py"), "--check"],
                         capture_output=True, text=True)
    assert chk.returncode == 0, chk.stderr
