"""Writes msgs/navctl-classic.dbc, the classic-CAN profile's database, from msgs/navctl.dbc:
for every CAN FD frame, its part frame on the same 11-bit ID (8 bytes, classic, no BRS) with the
part header of firmware/frames/can_seg.h (part_index, part_last, part_tag) and 7 payload bytes.
The payload put back together from the parts is the FD frame of navctl.dbc with that ID.

    python3 tools/gen_classic_dbc.py          # rewrite msgs/navctl-classic.dbc
    python3 tools/gen_classic_dbc.py --check  # exit 1 when the file is not what this writes

Run it after adding a frame to navctl.dbc (tests/sil/test_can_classic_py.py checks both agree)."""
from __future__ import annotations

import pathlib
import sys

import cantools

ROOT = pathlib.Path(__file__).resolve().parents[1]
FD_DBC = ROOT / "msgs" / "navctl.dbc"
CLASSIC_DBC = ROOT / "msgs" / "navctl-classic.dbc"

HEAD = '''VERSION "navctl classic 1"


NS_ :
	NS_DESC_
	CM_
	BA_DEF_
	BA_
	VAL_
	BA_DEF_DEF_

BS_:

BU_: Node Plant

'''


def render(fd_path: pathlib.Path = FD_DBC) -> str:
    db = cantools.database.load_file(str(fd_path), strict=True)
    out = [HEAD]
    comments, attrs = [], []
    for m in sorted(db.messages, key=lambda m: m.frame_id):
        sender = m.senders[0] if m.senders else "Vector__XXX"
        rx = sorted({r for s in m.signals for r in s.receivers}) or ["Vector__XXX"]
        rcv = ",".join(rx)
        out.append(f"BO_ {m.frame_id} {m.name}Part: 8 {sender}\n")
        out.append(f' SG_ part_index : 0|4@1+ (1,0) [0|9] "" {rcv}\n')
        out.append(f' SG_ part_last : 4|1@1+ (1,0) [0|1] "" {rcv}\n')
        out.append(f' SG_ part_tag : 5|3@1+ (1,0) [0|7] "" {rcv}\n')
        out.append(f' SG_ part_data : 8|56@1+ (1,0) [0|0] "" {rcv}\n\n')
        comments.append(f'CM_ BO_ {m.frame_id} "0x{m.frame_id:03X}: one part of the {m.length}-byte '
                        f'{m.name} payload of navctl.dbc (classic CAN, 10 parts of at most 8 bytes; '
                        f'part i carries payload bytes 7i..7i+6; DLC 8 but on the last part).";\n')
        comments.append(f'CM_ SG_ {m.frame_id} part_index "Part number, 0 first (0..9 for 64 bytes).";\n')
        comments.append(f'CM_ SG_ {m.frame_id} part_last "1 on the last part of the message.";\n')
        comments.append(f'CM_ SG_ {m.frame_id} part_tag "Low 3 bits of the sender\'s message '
                        f'counter: the same on every part of one message, different on the next.";\n')
        comments.append(f'CM_ SG_ {m.frame_id} part_data "Up to 7 payload bytes (little-endian '
                        f'signal: byte 1 of the frame is payload byte 7i).";\n')
        attrs.append(f'BA_ "VFrameFormat" BO_ {m.frame_id} 0;\n')
        attrs.append(f'BA_ "NavctlPayload" BO_ {m.frame_id} "{m.name}";\n')
    out += comments
    out.append('BA_DEF_ BO_  "VFrameFormat" ENUM  "StandardCAN","ExtendedCAN","reserved","J1939PG",'
               '"reserved","reserved","reserved","reserved","reserved","reserved","reserved",'
               '"reserved","reserved","reserved","StandardCAN_FD","ExtendedCAN_FD";\n')
    out.append('BA_DEF_ BO_  "NavctlPayload" STRING ;\n')
    out.append('BA_DEF_  "BusType" STRING ;\n')
    out.append('BA_DEF_DEF_  "VFrameFormat" "StandardCAN";\n')
    out.append('BA_DEF_DEF_  "NavctlPayload" "";\n')
    out.append('BA_DEF_DEF_  "BusType" "CAN";\n')
    out.append('BA_ "BusType" "CAN";\n')
    out += attrs
    return "".join(out)


def main(argv) -> int:
    text = render()
    if argv[1:] == ["--check"]:
        ok = CLASSIC_DBC.is_file() and CLASSIC_DBC.read_text() == text
        if not ok:
            sys.stderr.write(f"{CLASSIC_DBC} is stale: python3 tools/gen_classic_dbc.py\n")
        return 0 if ok else 1
    CLASSIC_DBC.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
