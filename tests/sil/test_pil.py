"""Processor in the loop (issue 22): the MCU images under qemu (make pil) drive the Python
tracking plant over their UART as SLCAN lines; results bit for bit those of the host build of
the same real type with the portable math; UART faults detected, re-sent and counted; the plant
lost gives the safe command. Short runs (K = 100, 2 iterations): a CMSDK UART takes one byte
per qemu main-loop turn, about 30 ms per step."""
import csv
import json
import pathlib
import subprocess
import sys

import pytest

from sil import track, track_pil
from sil.transport import pil
from sil.transport import can_bus as cb

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = ROOT / "build"
CROSS = BUILD / "cross"
BIN = BUILD / "host" / "bin"
TARGETS = ("m4f", "m7", "rv32imafc")
K, ITER = 100, 2


def host_reference(real: str, law: str = "conventional", K: int = K, iterations: int = ITER,
                   tmp: pathlib.Path = None) -> list:
    """(mse, max_abs_e) per iteration of navctl-track, same real type, portable math."""
    exe = BUILD / ("pmath" if real == "double" else "float-pmath") / "bin" / "navctl-track"
    out = tmp / f"ref-{real}-{law}-{K}-{iterations}.csv"
    subprocess.run([str(exe), "--law", law, "--K", str(K), "--iterations", str(iterations),
                    "--quiet", "--csv", str(out)], check=True, stdout=subprocess.DEVNULL)
    with open(out) as f:
        return [(float(r["mse"]), float(r["max_abs_e"])) for r in csv.DictReader(f)]


def test_python_slcan_codec():
    data = bytes(range(64))
    line = pil.slcan_encode(0x101, data)
    assert line == b"d101F" + data.hex().upper().encode() + b"\r"
    assert pil.slcan_decode(line[:-1]) == (0x101, data, {"fd": True, "brs": False, "ext": False})
    assert pil.slcan_encode(0x123, b"\xde\xad\x01", fd=False) == b"t1233DEAD01\r"
    assert pil.slcan_decode(b"b1009" + b"00" * 12)[1] == bytes(12)
    assert pil.slcan_decode(b"T1ABCDEF01A5")[:2] == (0x1ABCDEF0, b"\xa5")
    for bad, reason in ((b"t1233DEAD0", "len"), (b"t1G33DEAD01", "hex"), (b"r1230", "cmd"),
                        (b"t8000", "id"), (b"t1239" + b"00" * 9, "len"),
                        (b"D" + b"0" * 200, "long")):
        with pytest.raises(pil.SlcanError) as e:
            pil.slcan_decode(bad)
        assert e.value.reason == reason, bad


@pytest.mark.parametrize("target", TARGETS)
def test_pil_track_bit_identical(target, tmp_path):
    info = pil.targets(CROSS)[target]
    # (the mps2 images sleep while they wait: their timers then run in host time, as the host
    # SIL's do; a clean run gets a re-send period no loaded machine's plant reply reaches)
    exp = track.effective({}, {"K": K, "iterations": ITER, "resend_ms": 1000})
    m = track_pil.run_experiment(exp, tmp_path / target, target, BIN, CROSS)
    assert m["status"] == "done", m.get("error")
    assert m["exit_code"] == 0 and m["plant_exit_code"] == 0
    assert m["iterations_done"] == ITER
    assert m["node_mse_agrees"] is True  # the log, recomputed in the image's real type
    ref = host_reference(info["real"], tmp=tmp_path)
    got = m["pil"]["node_mse"]
    assert [cb.bits(x) for x in got] == [cb.bits(r[0]) for r in ref]
    if info["real"] == "double":
        assert [cb.bits(x) for x in m["mse"]] == [cb.bits(r[0]) for r in ref]
        assert [cb.bits(x) for x in m["max_abs_e"]] == [cb.bits(r[1]) for r in ref]
    # the step costs, per iteration, from the emulator's instruction count
    steps = m["pil"]["steps"]
    assert [s["steps"] for s in steps] == [K] * ITER
    assert all(0 < s["mean_instructions"] <= s["max_instructions"] for s in steps)
    assert m["pil"]["worst_step_instructions"] == max(s["max_instructions"] for s in steps)
    assert 0.0 < m["pil"]["budget"]["margin"] < 1.0
    c = m["pil"]["image_counters"]
    assert c["rx_errors"] == 0 and c["resends"] == 0 and c["malformed"] == 0
    on_disk = json.loads((tmp_path / target / "metrics.json").read_text())
    assert on_disk["pil"]["worst_step_instructions"] == m["pil"]["worst_step_instructions"]
    assert (tmp_path / target / "summary.txt").read_text().startswith("status done")


def test_serial_link_peer_reset_is_an_end_not_an_error():
    # qemu closing the UART socket with the plant's lines unread resets the connection
    # (ECONNRESET, not a FIN): the link reports the end (EOFError) and drops later lines
    import socket
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
    link = pil.SerialLink(a)
    link.send(0x101, bytes(8))      # left unread in b's buffer
    b.sendall(pil.slcan_encode(0x102, bytes(4)))
    b.close()                       # unread data: the peer sees a reset
    got = link.recv(1.0)
    assert got == (0x102, bytes(4))
    with pytest.raises(EOFError):
        link.recv(1.0)
    link.send(0x101, bytes(8))      # after the end: no BrokenPipeError
    assert link.stats["eof"] == 1
    link.close()


def test_pil_uart_faults_detected_resent_counted(tmp_path):
    exp = track.effective({}, {"K": 20, "iterations": 1, "resend_ms": 20})
    clean = track_pil.run_experiment(exp, tmp_path / "clean", "m4f", BIN, CROSS)
    assert clean["status"] == "done"
    # plant -> image lines: 0 ACK(START), 1 state k=1, 2.. states
    faults = {"drop_byte": {"5": 30}, "flip_byte": {"9": 40}, "drop_lines": [12]}
    m = track_pil.run_experiment(exp, tmp_path / "faults", "m4f", BIN, CROSS, faults)
    assert m["status"] == "done", m.get("error")
    assert m["pil"]["link"]["injected"] == 3
    c = m["pil"]["image_counters"]
    assert c["rx_errors"] >= 1       # the short line failed the SLCAN length check
    assert c["malformed"] >= 1       # the flipped digit failed the frame CRC
    assert c["resends"] >= 3         # every lost answer was asked for again
    assert m["plant_counts"]["duplicates"] >= 3  # ... and answered from the stored reply
    assert [cb.bits(x) for x in m["pil"]["node_mse"]] == [cb.bits(x) for x in clean["pil"]["node_mse"]]


def test_pil_plant_lost_gives_safe_command(tmp_path):
    exp = track.effective({}, {"K": 20, "iterations": 2, "resend_ms": 10, "timeout_ms": 100})
    m = track_pil.run_experiment(exp, tmp_path / "lost", "m4f", BIN, CROSS, {"silent_after": 8})
    assert m["exit_code"] == 4 and m["status"] == "plant_lost"
    assert m["pil"]["image_counters"]["timeouts"] >= 1
    safe = m["safe_commands"]
    assert safe and safe[0]["status"] == 2 and safe[0]["u"] == 0.0  # SAFE_PLANT_LOST, u = 0


def test_sil_track_target_cli(tmp_path):
    out = tmp_path / "cli"
    r = subprocess.run([sys.executable, "-m", "sil", "track", "--target", "rv32imafc", "--K", "10",
                        "--iterations", "2", "--out", str(out), "--quiet", "--bin", str(BIN)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "pil rv32imafc worst_step" in r.stdout
    m = json.loads((out / "metrics.json").read_text())
    assert m["transport"] == "pil" and m["iterations_done"] == 2
    bad = subprocess.run([sys.executable, "-m", "sil", "track", "--target", "z80", "--out",
                          str(tmp_path / "z"), "--bin", str(BIN)], capture_output=True, text=True)
    assert bad.returncode == 2 and "unknown PIL target" in bad.stderr


# ------------------------------------------------------------------ planning (issue 22, plan)
from sil import plan, plan_pil  # noqa: E402

PLAN_KEYS = ("status", "iterations", "length", "min_dist", "turns", "turns_by_deg", "Q", "n_vt",
             "vt_steps", "path")
# short runs (71-87 passes), one per target: 2D plans with virtual targets, a 3D plan
PLAN_RUNS = {"m4f": ("I", "conv_vt"), "m7": ("3D-3", "conv_vt"), "rv32imafc": ("3D-3", "exp_vt")}


def plan_reference(real: str, scenario: str, method: str, tmp: pathlib.Path) -> dict:
    """The host's plan with the image's real type and the portable math against the same
    Python world: double, navctl-plan of the pmath build (its C world computes what the Python
    plant does, bit for bit: tests/sil/test_sil_plan.py); float, the SIL with navctl-node of
    the float-pmath build over LCM (navctl-plan's float world senses in float: another plant)."""
    if real == "double":
        exe = BUILD / "pmath" / "bin" / "navctl-plan"
        r = subprocess.run([str(exe), str(plan.scenario_path(scenario)), "--method", method,
                            "--json", "-"], capture_output=True, text=True)
        assert r.returncode in (0, 1), r.stderr
        return json.loads(r.stdout)
    out = tmp / f"ref-{scenario}-{method}"
    r = subprocess.run([sys.executable, "-m", "sil", "plan", scenario, "--method", method, "--bin",
                        str(BUILD / "float-pmath" / "bin"), "--out", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode in (0, 1), r.stderr
    return json.loads((out / "metrics.json").read_text())


def run_pil_plan(target, scenario, method, run_dir, faults=None, resend_ms=1000):
    """While the mps2 images sleep (WFI), virtual time follows the host's clock: a clean run
    gets a re-send period no loaded machine's plant reply reaches."""
    path = plan.scenario_path(scenario)
    scn = plan.load(path, method)
    return plan_pil.run_scenario(scn, path, method, run_dir, target, BIN, CROSS, faults=faults,
                                 resend_ms=resend_ms)


@pytest.mark.parametrize("target", TARGETS)
def test_pil_plan_bit_identical(target, tmp_path):
    scenario, method = PLAN_RUNS[target]
    info = pil.targets(CROSS)[target]
    m = run_pil_plan(target, scenario, method, tmp_path / target)
    ref = plan_reference(info["real"], scenario, method, tmp_path)
    assert m["exit_code"] == 0 and m["plant_exit_code"] == 0, m.get("error")
    assert m["status"] == "reached" and m["node_metrics"] is True
    for k in PLAN_KEYS:  # JSON floats are exact (repr round trip): equal means the same bits
        assert m[k] == ref[k], k
    if info["real"] == "double":
        assert m["python_metrics_agree"] is True
    # one cost per planner pass (the final command's pass included), from -icount
    p = m["pil"]
    assert p["passes"] == len(p["pass_instructions"]) == m["iterations"] + 1
    assert all(x > 0 for x in p["pass_instructions"])
    assert p["worst_pass_instructions"] == max(p["pass_instructions"])
    assert 0 < p["mean_pass_instructions"] <= p["worst_pass_instructions"]
    assert 0.0 < p["budget"]["margin"] < 1.0
    c = p["image_counters"]
    assert c["rx_errors"] == 0 and c["resends"] == 0 and c["crc_errors"] == 0 and c["stray"] == 0
    d = tmp_path / target
    on_disk = json.loads((d / "metrics.json").read_text())
    assert on_disk["transport"] == "pil" and on_disk["pil"]["worst_pass_instructions"] == p["worst_pass_instructions"]
    assert (d / "summary.txt").read_text().startswith("status reached")
    assert (d / "pil.out").is_file() and (d / "qemu.cmd").is_file() and (d / "task.json").is_file()


def test_pil_plan_uart_faults_multi_frame_state(tmp_path):
    # plant -> image lines: 0 ACK(START), then each state: PlanState + PlanSources frames.
    # A line lost or damaged inside a state leaves it incomplete (or malformed): the image
    # asks again and the plant re-sends every frame of its stored answer; the plan is unchanged.
    clean = run_pil_plan("m4f", "I", "exp_vt", tmp_path / "clean")
    faults = {"drop_lines": [4], "flip_byte": {"20": 40}, "drop_byte": {"33": 50}}
    m = run_pil_plan("m4f", "I", "exp_vt", tmp_path / "faults", faults, resend_ms=100)
    assert m["exit_code"] == 0, m.get("error")
    assert m["pil"]["link"]["injected"] == 3
    c = m["pil"]["image_counters"]
    assert c["resends"] >= 2 and c["rx_errors"] >= 1 and c["crc_errors"] >= 1
    assert m["plant_counts"]["duplicates"] >= 2
    for k in PLAN_KEYS:
        assert m[k] == clean[k], k


def test_sil_plan_target_cli(tmp_path):
    out = tmp_path / "cli"
    r = subprocess.run([sys.executable, "-m", "sil", "plan", "3D-3", "--method", "traditional",
                        "--target", "m7", "--out", str(out), "--quiet", "--bin", str(BIN)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "status reached" in r.stdout and "pil m7 worst_pass" in r.stdout
    m = json.loads((out / "metrics.json").read_text())
    assert m["transport"] == "pil" and m["pil"]["target"] == "m7" and m["python_metrics_agree"] is True
    for argv, text in ((["3D-3", "--method", "gnron", "--target", "z80"], "unknown PIL target"),
                       (["no-such-scenario", "--method", "gnron", "--target", "m4f"], "cannot read"),
                       (["I", "--method", "sideways", "--target", "m4f"], "unknown method"),
                       (["I", "--method", "gnron", "--target", "m4f", "--transport", "can"],
                        "--target runs over the image's UART")):
        bad = subprocess.run([sys.executable, "-m", "sil", "plan", *argv, "--out",
                              str(tmp_path / "bad"), "--bin", str(BIN)], capture_output=True,
                             text=True, timeout=120)
        assert bad.returncode == 2 and text in bad.stderr, (argv, bad.stderr)


def test_golden_check_of_a_float_target_is_bit_for_bit():
    # make sil TARGET=m4f: SPEC's golden MSEs are binary64 figures; a float image is checked
    # bit for bit against the float-pmath build of the same arithmetic instead
    from sil import reproduce, transports
    assert transports.golden_reference("pil-m7") is None      # double: SPEC's check
    assert transports.golden_reference("lcm") is None
    ref = transports.golden_reference("pil-m4f")
    exe = BUILD / "float-pmath" / "bin" / "navctl-track"
    out = BUILD / "float-pmath" / "golden-test.csv"
    subprocess.run([str(exe), "--law", "exponential", "--K", "500", "--iterations", "10",
                    "--quiet", "--csv", str(out)], check=True, stdout=subprocess.DEVNULL)
    with open(out) as f:
        f32 = [float(r["mse"]) for r in csv.DictReader(f)]
    out.unlink()
    assert cb.bits(ref("exponential", 10)) == cb.bits(f32[9])
    lines = reproduce.golden_lines({"exponential": f32}, ref)
    assert len(lines) == 1 and lines[0][0] and "agrees" in lines[0][1]
    # one ulp off is a disagreement; SPEC's binary64 value against the float run is one too
    import math
    off = {"exponential": f32[:9] + [math.nextafter(f32[9], 1.0)]}
    assert not reproduce.golden_lines(off, ref)[0][0]
    assert not reproduce.golden_lines({"exponential": f32})[0][0]
