"""A fast subset of the fault matrix (tools/faults.py, `make faults`) over LCM, so that make test
covers the plant's fault options: 20 % answer loss with a fixed seed (the node re-sends, the
results are navctl-track's bit for bit), reordering (an answer delivered after a later one) and
a corrupted payload; plus the options' own checks and the determinism of --drop-seed."""
import importlib.util
import json
import subprocess
import sys

import pytest

from conftest import ROOT, need_private_netns

from sil.transport.faults import AnswerFaults, parse_corrupt_bytes


def _faults_tool():
    spec = importlib.util.spec_from_file_location("navctl_faults_tool", ROOT / "tools" / "faults.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def tool():
    need_private_netns()
    return _faults_tool()


@pytest.fixture(scope="module")
def rows(tool, bindir, tmp_path_factory):
    """The three rows in a row, with 2 iterations (the matrix runs 4)."""
    tool.SETTINGS["lcm"]["iterations"] = 2
    ref = tool.reference_mse(bindir, 2)
    assert len(ref) == 2
    want = [r for r in tool.ROWS if r.key in ("loss20", "reorder", "corrupt")]
    out = tmp_path_factory.mktemp("faults")
    res = tool.run_lcm(want, out, bindir, ref, sys.stderr)
    return {r["key"]: r for r in res}, out


@pytest.mark.parametrize("key", ["loss20", "reorder", "corrupt"])
def test_matrix_row_holds(rows, key):
    res, out = rows
    r = res[key]
    assert r["holds"], json.dumps(r, indent=1, default=str)
    assert r["exit"] == (0, 0)
    assert r["results"][1].startswith("same (2/2 bit for bit)")
    assert r["log"] == ("complete", "complete")


def test_loss20_drops_about_a_fifth_and_node_resends_each(rows):
    res, out = rows
    faults = [json.loads(ln) for ln in (out / "lcm" / "loss20" / "faults.jsonl").read_text().splitlines()]
    drops = [f for f in faults if f["fault"] == "drop"]
    # 2 iterations: about 1,008 answers (plus the re-sent ones), 20 % of them dropped
    assert 150 <= len(drops) <= 320, len(drops)
    assert "resends" in res["loss20"]["counted"] and "timeouts 0" in res["loss20"]["counted"]


def test_reorder_answers_arrive_late_and_are_counted_stale(rows):
    res, out = rows
    faults = [json.loads(ln) for ln in (out / "lcm" / "reorder" / "faults.jsonl").read_text().splitlines()]
    held = [f["seq"] for f in faults if f["fault"] == "hold"]
    released = [f["seq"] for f in faults if f["fault"] == "release"]
    assert held and released == held[:len(released)] and len(held) - len(released) <= 1
    assert f"stale {len(released)}" in res["reorder"]["counted"]


def test_drop_seed_is_deterministic_and_timing_blind():
    def dropped(seed, p, order):
        sent, f = [], AnswerFaults(drop_prob=p, drop_seed=seed)
        for seq, n in order:  # n transmissions of the answer to seq
            for _ in range(n):
                f.send(lambda ch, data, s=seq: sent.append(s), ("ch", b"x"), seq)
        return f.counts["dropped"], len(sent)
    one = [(s, 1) for s in range(1, 2001)]
    a, b = dropped(1, 0.2, one), dropped(1, 0.2, one)
    assert a == b and 330 <= a[0] <= 470  # 20 % of 2000, the same every time
    assert dropped(2, 0.2, one) != a      # another seed, another pattern
    # the first transmission of each answer meets the same fate whatever the re-sends
    f1, f2 = AnswerFaults(0.2, 5), AnswerFaults(0.2, 5)
    assert [f1._dropped(s, 0) for s in range(500)] == [f2._dropped(s, 0) for s in range(500)]
    assert dropped(1, 0.0, one) == (0, 2000) and dropped(1, 1.0, one) == (2000, 0)


def test_corrupt_and_reorder_semantics():
    sent = []
    f = AnswerFaults(corrupt_every=2, corrupt_bytes=parse_corrupt_bytes("0:0x01,-1"))
    for seq in (1, 2, 2, 3):  # the answer to 2 is corrupted once, its re-sent copy is intact
        f.send(lambda ch, data: sent.append((ch, data)), ("ch", b"\x10\x20\x30"), seq)
    assert [d for _, d in sent] == [b"\x10\x20\x30", b"\x11\x20\xcf", b"\x10\x20\x30", b"\x10\x20\x30"]
    sent.clear()
    f = AnswerFaults(reorder_every=2)
    for seq in (1, 2, 2, 3):  # 2 held back, re-sent copy goes out, the held one after 3
        f.send(lambda ch, data: sent.append(data), ("ch", bytes([seq])), seq)
    assert sent == [b"\x01", b"\x02", b"\x03", b"\x02"]


@pytest.mark.parametrize("args", [["--drop-prob", "1.5"], ["--drop-prob", "x"],
                                  ["--corrupt-bytes", "3:0x100"], ["--corrupt-every", "-1"],
                                  ["--reorder-every", "-2"], ["--corrupt-bytes", "a"]])
def test_fault_options_are_checked(args):
    p = subprocess.run([sys.executable, "-m", "sil.plants.tracking", *args], cwd=ROOT,
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, (args, p.stderr)
