"""The bus capture of a CAN run says when it is incomplete (runner.capture_check/note_capture):
candump's DROPCOUNT lines, or fewer frames than the node's own log holds."""
import json

from sil import runner

FRAME = "(1.000000) vcan1 100##0" + "00" * 64 + "\n"


def _run(tmp_path, bus_frames, node_frames, drop_line=None):
    (tmp_path / "node.candump").write_text(FRAME * node_frames)
    text = FRAME * bus_frames
    if drop_line:
        text = FRAME + drop_line + text
    (tmp_path / "bus.candump").write_text(text)
    return tmp_path


def test_complete_capture(tmp_path):
    cap = runner.capture_check(_run(tmp_path, 12, 10))
    assert cap == {"bus_frames": 12, "node_frames": 10, "dropped": 0, "complete": True}


def test_short_capture_is_incomplete_and_said_in_the_summary(tmp_path):
    rd = _run(tmp_path, 1502, 3020)
    m = {"summary": "status done law conventional"}
    runner.note_capture(rd, m)
    assert m["capture"]["complete"] is False
    assert "capture INCOMPLETE: bus.candump holds 1502 frames, the node's log 3020" in m["summary"]
    assert (rd / "summary.txt").read_text().strip() == m["summary"]
    json.dumps(m)  # metrics.json can hold it


def test_candump_drops_make_it_incomplete(tmp_path):
    line = "DROPCOUNT: dropped 7 CAN frames on 'vcan1' socket (total drops 7)\n"
    cap = runner.capture_check(_run(tmp_path, 20, 10, line))
    assert cap["dropped"] == 7 and cap["complete"] is False
    assert cap["bus_frames"] == 21  # the DROPCOUNT line is not a frame


def test_no_capture_no_entry(tmp_path):
    m = {"summary": "s"}
    runner.note_capture(tmp_path, m)
    assert "capture" not in m and m["summary"] == "s"
