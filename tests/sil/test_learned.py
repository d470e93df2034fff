"""Learned state through the SIL (issue 6, item 4): 50 iterations, --save-state, a restarted
node with --load-state and 50 more give the per-iteration MSE of 100 in one run, bit for bit;
a corrupted, truncated or mismatched file (another alpha, law or K) is refused before the loop
with a clear message and exit 2."""
import json
import shutil
import struct
import subprocess
import sys

import pytest

from sil import track


pytestmark = pytest.mark.usefixtures("need_netns")  # tests/conftest.py


def run(bindir, out, **kw):
    exp = track.effective({}, {"plant_impl": "c", **kw})
    return track.run_experiment(exp, out, bindir)


@pytest.fixture(scope="module")
def saved(bindir, tmp_path_factory):
    """The 100-iteration run, and 50 iterations with --save-state."""
    d = tmp_path_factory.mktemp("learned")
    whole = run(bindir, d / "whole", iterations=100)
    assert whole["exit_code"] == 0
    first = run(bindir, d / "first", iterations=50, save_state=str(d / "state.nvmf"))
    assert first["exit_code"] == 0, first.get("summary")
    return d, whole, first


def test_save_restart_load_equals_one_run_bit_for_bit(bindir, saved):
    d, whole, first = saved
    data = (d / "state.nvmf").read_bytes()
    assert data[:4] == b"NVMF" and struct.unpack_from("<H", data, 4)[0] == 1
    assert struct.unpack_from("<I", data, 12)[0] == 50  # iterations learned
    second = run(bindir, d / "second", iterations=50, load_state=str(d / "state.nvmf"))
    assert second["exit_code"] == 0, second.get("summary")
    assert "learned state loaded" in (d / "second" / "node.err").read_text()
    assert first["mse"] + second["mse"] == whole["mse"]  # float equality: bit for bit
    assert first["max_abs_e"] + second["max_abs_e"] == whole["max_abs_e"]
    assert json.loads((d / "second" / "config.json").read_text())["load_state"] == str(d / "state.nvmf")


def refused(bindir, d, name, state, **kw):
    out = d / name
    m = run(bindir, out, load_state=str(state), **kw)
    err = (out / "node.err").read_text()
    assert m["exit_code"] == 2 and m["status"] == "bad_config", (m.get("summary"), err)
    assert "refused" in err and "not started" in err
    assert not (out / "node.lcmlog").exists() or (out / "node.lcmlog").stat().st_size == 0  # no loop
    assert m["mse"] == []
    return err


def test_corrupted_or_truncated_state_is_refused(bindir, saved):
    d, _, _ = saved
    good = (d / "state.nvmf").read_bytes()
    flipped = bytearray(good)
    flipped[len(good) // 2] ^= 0x01  # one bit of the ILC memory: the CRC catches it
    (d / "flipped.nvmf").write_bytes(bytes(flipped))
    (d / "short.nvmf").write_bytes(good[:-10])
    (d / "junk.nvmf").write_bytes(b"not a learned state")
    for name in ("flipped", "short", "junk"):
        err = refused(bindir, d, f"bad_{name}", d / f"{name}.nvmf", iterations=50)
        assert "not a valid learned state" in err and "corrupted" in err


def test_mismatched_state_is_refused_naming_what_differs(bindir, saved):
    d, _, _ = saved
    err = refused(bindir, d, "other_alpha", d / "state.nvmf", iterations=50, alpha=0.5)
    assert "alpha = 1, this run uses alpha = 0.5" in err
    err = refused(bindir, d, "other_law", d / "state.nvmf", iterations=50, law="exponential")
    assert "law conventional, this run uses exponential" in err
    err = refused(bindir, d, "other_K", d / "state.nvmf", iterations=50, K=400)
    assert "K = 500, this run uses K = 400" in err


def test_missing_file_and_unwritable_folder(bindir, saved, tmp_path):
    d, _, _ = saved
    p = subprocess.run([str(bindir / "navctl-node"), "--load-state", str(tmp_path / "none"),
                        "--lcm-url", "memq://"], capture_output=True, text=True, timeout=10)
    assert p.returncode == 2 and "cannot open" in p.stderr
    p = subprocess.run([str(bindir / "navctl-node"), "--save-state", str(tmp_path / "no" / "x"),
                        "--lcm-url", "memq://"], capture_output=True, text=True, timeout=10)
    assert p.returncode == 2 and "missing or not writable" in p.stderr


def test_failed_run_saves_nothing(bindir, tmp_path):
    """A run that does not complete (diverged: |y| > 0.3) keeps the previous file untouched."""
    state = tmp_path / "state.nvmf"
    state.write_bytes(b"previous")
    m = run(bindir, tmp_path / "hou", iterations=3, diverge_limit=0.3, save_state=str(state))
    assert m["exit_code"] == 3
    assert state.read_bytes() == b"previous"
    assert "not saved" in (tmp_path / "hou" / "node.err").read_text()
