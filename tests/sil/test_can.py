"""CAN FD over SocketCAN, end to end, in one VM boot (sil/transport/vm.py: a Debian kernel under
virtme-ng with vcan0, since these machines' kernel has no CAN).

Inside the one boot, in a row:
  - the C port's self-test on vcan0 (every frame type bit for bit through the kernel, bad CRC /
    wrong length / unknown IDs counted, round-trip time, frames/s);
  - interop with can-utils: candump records the C port's frames (decoded here with cantools),
    cansend injects good and bad frames that the C port decodes or counts;
  - the tracker SIL over vcan1 for both laws (node: C loop + SocketCAN port; plant: python-can +
    cantools), whose per-iteration MSE must equal navctl-track's bit for bit, with a candump log
    of the bus that holds every frame the node counted.
Host-side checks (no VM): the Python codec and CRC.
"""
import os
import pathlib
import shlex
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from sil.transport import can_bus as cb  # noqa: E402
from sil.transport.vm import CanVm  # noqa: E402

ITERATIONS = 5
LAWS = ("conventional", "exponential")


def test_python_crc_and_codec_roundtrip():
    assert cb.crc16_ccitt_false(b"123456789") == 0x29B1
    codec = cb.Codec()
    for m in codec.db.messages:
        assert m.is_fd and m.length == 64 and not m.is_extended_frame
    fid, data = codec.encode("TrackState", dict(seq=0xFFFFFFFF, iteration=3, k=17, t_us=-5,
                                                y=-0.0, yd=0.1))
    assert fid == cb.ID_TRACK_STATE and len(data) == 64
    name, s = codec.decode(fid, data)
    assert name == "TrackState" and s["seq"] == 0xFFFFFFFF
    assert cb.bits(s["y"]) == cb.bits(-0.0) and cb.bits(s["yd"]) == cb.bits(0.1)
    for i in range(64):  # every byte flip is caught
        bad = bytearray(data)
        bad[i] ^= 0x10
        with pytest.raises(cb.FrameError) as e:
            codec.decode(fid, bytes(bad))
        assert e.value.reason == "crc"
    with pytest.raises(cb.FrameError) as e:
        codec.decode(fid, data[:48])
    assert e.value.reason == "length"
    with pytest.raises(cb.FrameError) as e:
        codec.decode(0x1F0, data)
    assert e.value.reason == "id"


def test_fast_codec_equals_cantools():
    """The plant's struct fast path gives the bytes and values of cantools' own codec."""
    import random
    fast, ref = cb.Codec(), cb.Codec(fast=False)
    rnd = random.Random(7)
    for m in fast.db.messages:
        for _ in range(100):
            vals = {}
            for s in m.signals:
                if s.is_float:
                    vals[s.name] = rnd.choice([rnd.uniform(-1e3, 1e3), -0.0, float("inf"),
                                               5e-324, -1.5e300])
                    continue
                lo, hi = ((-(1 << (s.length - 1)), (1 << (s.length - 1)) - 1) if s.is_signed
                          else (0, (1 << s.length) - 1))
                if s.minimum is not None and s.maximum is not None and s.maximum > s.minimum:
                    lo, hi = int(s.minimum), int(s.maximum)
                vals[s.name] = rnd.randint(lo, hi)
            a, b = fast.encode(m.name, vals), ref.encode(m.name, vals)
            assert a == b, m.name
            da, db_ = fast.decode(*a)[1], ref.decode(*b)[1]
            assert {k: (cb.bits(v) if isinstance(v, float) else v) for k, v in da.items()} == \
                {k: (cb.bits(v) if isinstance(v, float) else v) for k, v in db_.items()}


def _node_cmd(bindir, harness, law, log, ifname="vcan1"):
    """navctl-node if it speaks CAN already, else the test harness (the same loop and port)."""
    node = bindir / "navctl-node"
    try:
        helptext = subprocess.run([str(node), "--help"], capture_output=True, text=True,
                                  timeout=10).stdout
    except (OSError, subprocess.TimeoutExpired):
        helptext = ""
    if "--transport" in helptext and "--ifname" in helptext:
        return [str(node), "--transport", "can", "--ifname", ifname, "--law", law,
                "--iterations", str(ITERATIONS), "--log", str(log)]
    return [str(harness), "--ifname", ifname, "--law", law, "--iterations", str(ITERATIONS),
            "--log", str(log)]


@pytest.fixture(scope="module")
def vm_run(bindir):
    """One VM boot running every CAN command; returns (work dir, {name: CommandResult}, boot)."""
    build = bindir.parent.parent
    tests = build / "test" / "can"
    check, harness = tests / "can_port_check", tests / "can_track_node"
    for p in (check, harness):
        assert p.exists(), f"{p} missing (make builds it: mk/can.mk)"
    vm = CanVm(build)
    missing = vm.missing()
    assert not missing, f"CAN VM not ready: {missing}; run: {vm.how_to_prepare()}"
    work = build / "can-test"
    work.mkdir(parents=True, exist_ok=True)
    for f in work.glob("*"):
        if f.is_file():
            f.unlink()
    codec = cb.Codec()
    q = shlex.quote
    py = q(sys.executable)
    W = str(work)

    # frames for cansend: a good state, the same with a bad CRC, a short RunPlant, an unknown ID
    fid, good = codec.encode("TrackState", dict(seq=77, iteration=1, k=2, t_us=1000, y=0.125,
                                                yd=-0.5))
    bad = bytearray(good)
    bad[30] ^= 0x01
    # The plant (Python: slow to start under emulation) starts first, on its own vcan1, and
    # serves both laws' runs in a row; the port checks run on vcan0 meanwhile.
    plant = (f"{py} -m sil.plants.tracking_can --ifname vcan1 --runs {len(LAWS)} --K 500 "
             f"--iterations {ITERATIONS} --log {W}/plant.candump --ready-file {W}/plant.ready "
             f"--start-timeout-ms 240000 2> {W}/plant.err; echo $? > {W}/plant.rc")
    cmds = [
        ("plant_start", "ip link add dev vcan1 type vcan && ip link set vcan1 mtu 72 && "
                        "ip link set vcan1 txqueuelen 1000 && ip link set up vcan1 && "
                        f"{{ sh -c {q(plant)} & }}"),
        ("selftest", f"{q(str(check))} vcan0 selftest"),
        ("emit", f"timeout 20 candump -L -n 5 vcan0 > {W}/emit.candump & CD=$!; sleep 0.5; "
                 f"{q(str(check))} vcan0 emit; wait $CD"),
        ("cansend", f"{q(str(check))} vcan0 recv 4 3000 > {W}/recv.out & R=$!; sleep 0.5; "
                    f"cansend vcan0 101##1{good.hex()} && cansend vcan0 101##1{bytes(bad).hex()} && "
                    f"cansend vcan0 111##1{good[:8].hex()} && cansend vcan0 1F0##1{good.hex()} && "
                    f"cansend vcan0 111#1122 && cansend vcan0 200##1{good.hex()} && "
                    f"cansend vcan0 101##1{good.hex()}; wait $R; cat {W}/recv.out"),
    ]
    for law in LAWS:
        node = " ".join(q(a) for a in _node_cmd(bindir, harness, law, f"{W}/node_{law}.candump"))
        cmds.append((f"sil_{law}",
                     f"i=0; while [ ! -e {W}/plant.ready ] && [ $i -lt 1500 ]; do sleep 0.1; "
                     f"i=$((i+1)); done; "
                     f"candump -L -r 8388608 vcan1 > {W}/bus_{law}.candump & CD=$!; sleep 0.3; "
                     f"T0=$(date +%s.%N); {node}; RC=$?; T1=$(date +%s.%N); "
                     f"sleep 0.3; kill $CD; wait $CD; "
                     f"echo node_rc $RC t0 $T0 t1 $T1; exit $RC"))
    cmds.append(("plant_wait", f"i=0; while [ ! -e {W}/plant.rc ] && [ $i -lt 300 ]; do "
                               f"sleep 0.1; i=$((i+1)); done; cat {W}/plant.err; "
                               f"exit $(cat {W}/plant.rc)"))
    boot, results = vm.run_many(cmds, work, timeout=300)
    res = {r.name: r for r in results}
    (work / "boot.out").write_text(boot.output)
    print(f"VM boot + all CAN commands: {boot.seconds:.1f} s (exit {boot.code})")
    assert not boot.timed_out, "VM timed out:\n" + boot.output[-3000:]
    return work, res, boot


def _kv(line):
    parts = line.split()
    return {parts[i]: parts[i + 1] for i in range(1, len(parts) - 1, 2)}


def test_port_selftest_in_vm(vm_run):
    _, res, _ = vm_run
    r = res["selftest"]
    print(r.output)
    assert r.code == 0, r.output
    assert "selftest passed" in r.output


def test_candump_decodes_c_frames(vm_run):
    work, res, _ = vm_run
    assert res["emit"].code == 0, res["emit"].output
    frames = list(cb.read_candump(work / "emit.candump"))
    assert [f[2] for f in frames] == [0x100, 0x101, 0x110, 0x111, 0x120]
    assert all(f[4] and len(f[3]) == 64 for f in frames)
    codec = cb.Codec()
    dec = [codec.decode(f[2], f[3]) for f in frames]
    assert dec[0][1]["seq"] == 11 and cb.bits(dec[0][1]["u"]) == cb.bits(0.1)
    assert dec[1][1]["k"] == 4 and cb.bits(dec[1][1]["y"]) == cb.bits(-1.5)
    assert cb.bits(dec[1][1]["yd"]) == cb.bits(0.3)
    assert dec[2][1]["kind"] == cb.END_ITERATION and cb.bits(dec[2][1]["mse"]) == cb.bits(0.02)
    assert dec[2][1]["config_hash"] == 0x8000000000000001
    assert dec[3][1]["kind"] == cb.ACK and dec[3][1]["code"] == 6
    assert dec[4][1]["rx"] == 100 and dec[4][1]["tx"] == 101 and dec[4][1]["phase"] == 7


def test_cansend_frames_reach_the_c_port(vm_run):
    _, res, _ = vm_run
    r = res["cansend"]
    assert r.code == 0, r.output
    lines = r.output.splitlines()
    msgs = [ln for ln in lines if ln.startswith("msg ")]
    # good state, bad CRC (malformed), short RunPlant (malformed), classic 2-byte RunPlant
    # (malformed); unknown 0x1F0 counted, 0x200 filtered by the kernel
    assert msgs[0].startswith("msg state seq 77 iteration 1 k 2 t_us 1000")
    assert f"y {cb.bits(0.125):016x} yd {cb.bits(-0.5):016x}" in msgs[0]
    assert msgs[1:4] == ["msg malformed"] * 3
    st = _kv(next(ln for ln in lines if ln.startswith("stats node")).replace("stats node", "x"))
    assert st["crc_errors"] == "1" and st["malformed"] == "2" and st["unknown_id"] == "1"
    assert st["rx_frames"] == "5"  # the last good frame is not read (4 inputs asked)


def _track_mse(bindir, law, tmp):
    csv = tmp / f"track_{law}.csv"
    subprocess.run([str(bindir / "navctl-track"), "--law", law, "--iterations", str(ITERATIONS),
                    "--csv", str(csv), "--quiet"], capture_output=True, text=True, check=True)
    rows = [ln.split(",") for ln in csv.read_text().splitlines()[1:] if ln.strip()]
    return [(int(r[0]), r[1]) for r in rows]


def _mse_lines(text):
    got = []
    for ln in text.splitlines():
        p = ln.split()
        if len(p) >= 4 and p[0] == "iteration" and p[2] == "mse":
            got.append((int(p[1]), p[3]))
    return got


@pytest.mark.parametrize("law", LAWS)
def test_tracker_over_can_bit_identical(vm_run, bindir, law, tmp_path):
    work, res, _ = vm_run
    r = res[f"sil_{law}"]
    print(r.output)
    assert r.code == 0, r.output
    can_mse = _mse_lines(r.output)
    ref = _track_mse(bindir, law, tmp_path)
    assert len(can_mse) == ITERATIONS
    # %.17g text equality is bit equality for doubles
    assert [float.hex(float(v)) for _, v in can_mse] == [float.hex(float(v)) for _, v in ref]
    # the bus log holds every frame the node counted (its port's own log agrees)
    port = _kv(next(ln for ln in r.output.splitlines() if ln.startswith("port ")))
    node_log = list(cb.read_candump(work / f"node_{law}.candump"))
    assert len(node_log) == int(port["rx_frames"]) + int(port["tx_frames"])
    bus = list(cb.read_candump(work / f"bus_{law}.candump"))
    steps = ITERATIONS * 500
    t = _kv("x " + next(ln for ln in r.output.splitlines() if ln.startswith("node_rc")))
    print(f"{law}: {steps} steps in {float(t['t1']) - float(t['t0']):.1f} s over vcan1")
    node_ids = (cb.ID_TRACK_CMD, cb.ID_RUN_NODE, cb.ID_NODE_STATUS)
    assert sum(1 for f in bus if f[2] in node_ids) == int(port["tx_frames"])
    assert sum(1 for f in bus if f[2] not in node_ids) == int(port["rx_frames"])
    assert port["crc_errors"] == "0" and port["malformed"] == "0" and port["rx_dropped"] == "0"
    # the MSE the node sent in END_ITERATION frames, decoded from the bus log with cantools
    arr = cb.candump_arrays(work / f"bus_{law}.candump")
    ends = arr["RunNode"]["kind"] == cb.END_ITERATION
    mse_bus = arr["RunNode"]["mse"][ends]
    assert [float.hex(float(x)) for x in mse_bus] == [float.hex(float(v)) for _, v in ref]


def test_plant_served_both_runs(vm_run):
    _, res, _ = vm_run
    r = res["plant_wait"]
    assert r.code == 0, r.output
    assert "malformed 0" in r.output and "crc_errors 0" in r.output
