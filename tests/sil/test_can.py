"""CAN FD over SocketCAN, end to end, in one VM boot (sil/transport/vm.py: a Debian kernel under
virtme-ng with vcan0, since these machines' kernel has no CAN).

Inside the one boot, in a row:
  - the C port's self-test on vcan0 (every frame type bit for bit through the kernel, bad CRC /
    wrong length / unknown IDs counted, round-trip time, frames/s);
  - interop with can-utils: candump records the C port's frames (decoded here with cantools),
    cansend injects good and bad frames that the C port decodes or counts;
  - on vcan1, one guest Python (sil/transport/can_batch.py) playing the plant for a row of
    SIL runs of navctl-node --transport can: the tracker for both laws (per-iteration MSE equal
    to navctl-track's bit for bit; candump's bus log holds every frame the node counted),
    cansend injections while the node runs (unknown ID, wrong length, bad CRC, stale seq:
    counted, results unchanged), frame faults (one frame dropped: re-sent, same results; all
    dropped: plant lost, safe command, exit 4; interface down: exit 5), the planner (paths
    equal to navctl-plan's), the C plant twin, and the MFAC family's MIMO form (m = 2 on
    TrackCmdM / TrackStateM, the mimo2 plant in Python and in C: navctl-track's bits).
Host-side checks (no VM): the Python codec and CRC.
"""
import json
import os
import pathlib
import shlex
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]

from sil.transport import can_bus as cb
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
                # a DBC range [0|0] means none; [2|2] (TrackStateM's m) is one value
                if s.minimum is not None and s.maximum is not None and \
                        (s.maximum > s.minimum or s.minimum != 0):
                    lo, hi = int(s.minimum), int(s.maximum)
                vals[s.name] = rnd.randint(lo, hi)
            a, b = fast.encode(m.name, vals), ref.encode(m.name, vals)
            assert a == b, m.name
            da, db_ = fast.decode(*a)[1], ref.decode(*b)[1]
            assert {k: (cb.bits(v) if isinstance(v, float) else v) for k, v in da.items()} == \
                {k: (cb.bits(v) if isinstance(v, float) else v) for k, v in db_.items()}


JOBS = ("sil_conventional", "sil_exponential", "inject", "drop_one", "drop_all", "ifdown",
        "plan_concave", "c_plant", "navigate", "realtime", "navigate_mimo", "family_mimo",
        "family_mimo_c", "plan_c", "navigate_c", "realism_py", "realism_c", "realism_plan", "loss")
# the MFAC family over CAN FD (SPEC 6): the MIMO form on mimo2 (m = 2), Python and C plant
FAMILY_ARGS = ["--form", "mimo", "--m", "2", "--law", "exponential", "--q", "0.1",
               "--iterations", "2"]
FAMILY_EXP = {"form": "mimo", "m": 2, "law": "exponential", "q": 0.1, "iterations": 2}
LOSS = {"drop_every": 7, "duplicate_every": 11, "corrupt_every": 13}
# every realism option on (issue 21): the plants over CAN draw what they draw over LCM
REALISM = {"seed": 2026, "noise_sigma": 0.01, "disturbance_sigma": 0.005, "y0_sigma": 0.02,
           "ak_sigma": 0.05}
PLAN_REALISM = {"seed": 11, "noise_sigma": 0.01, "disturbance_sigma": 0.02, "y0_sigma": 0.05}
REALISM_K, REALISM_ITERATIONS = 50, 4
NAV_LAW, NAV_LAPS = "exponential", 2
# the navigation with one 2 x 2 MIMO controller and the Q-filter (issue 19): 3 laps, so that
# lap 3 applies a filtered feedforward
NAV_MIMO = {"form": "mimo", "q": 0.1, "laps": 3, "K": 100}
RT_K, RT_ITERATIONS, RT_PERIOD_US = 50, 3, 2000


def _nav_exp(**changes):
    from sil import navigate
    raw = json.loads(navigate.DEFAULT_EXPERIMENT.read_text())
    raw.update(laps=NAV_LAPS, laws=[NAV_LAW])
    raw.update(changes)
    return navigate.effective(raw)
PLAN_SCENARIO, PLAN_METHOD = "concave", "conv_vt"


def _track_exp(law, iterations=ITERATIONS, **kw):
    from sil import track
    return track.effective({}, {"law": law, "iterations": iterations, **kw})


@pytest.fixture(scope="module")
def vm_run(bindir):
    """One VM boot running every CAN command: the port checks (shell, vcan0), then ONE guest
    Python (sil/transport/can_batch.py) playing the plant for every SIL job in a row on vcan1:
    the tracker for both laws, cansend injections, frame faults, the planner, the C plant.
    Returns (work dir, {name: CommandResult}, boot, {job: (run_dir, exit.json)})."""
    from sil import plan, track
    from sil.transport import can_batch
    build = bindir.parent.parent
    check = build / "test" / "can" / "can_port_check"
    assert check.exists(), f"{check} missing (make builds it: mk/can.mk)"
    assert (bindir / "navctl-node").exists() and (bindir / "navctl-tracking-plant-can").exists()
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
    W = str(work)
    IF = "vcan1"

    # frames for cansend: a good state, the same with a bad CRC, a short RunPlant, an unknown ID
    fid, good = codec.encode("TrackState", dict(seq=77, iteration=1, k=2, t_us=1000, y=0.125,
                                                yd=-0.5))
    bad = bytearray(good)
    bad[30] ^= 0x01
    # injected into a running tracker SIL: unknown ID, wrong length, bad CRC, stale seq (2 is
    # long answered when they arrive; a valid frame otherwise)
    _, stale = codec.encode("TrackState", dict(seq=2, iteration=1, k=2, t_us=0, y=9.0, yd=9.0))
    bad_crc = bytearray(stale)
    bad_crc[20] ^= 0x40
    inject = [{"after_rx": 600, "cmd": f"cansend {IF} 1F0##1{stale.hex()}"},
              {"after_rx": 700, "cmd": f"cansend {IF} 101##1{stale[:32].hex()}"},
              {"after_rx": 800, "cmd": f"cansend {IF} 101##1{bytes(bad_crc).hex()}"},
              {"after_rx": 900, "cmd": f"cansend {IF} 101##1{stale.hex()}"}]
    runs = {name: work / name for name in JOBS}
    jobs = [track.track_job(_track_exp(law), runs[f"sil_{law}"], bindir, IF) for law in LAWS]
    jobs.append(track.track_job(_track_exp("conventional"), runs["inject"], bindir, IF,
                                  inject=inject))
    jobs.append(track.track_job(_track_exp("conventional", 2), runs["drop_one"], bindir, IF,
                                  faults={"drop_frames": [300]}))
    jobs.append(track.track_job(_track_exp("conventional", 2, timeout_ms=1500, resend_ms=100),
                                  runs["drop_all"], bindir, IF, faults={"drop_after": 100}))
    jobs.append(track.track_job(_track_exp("conventional", 2), runs["ifdown"], bindir, IF,
                                  faults={"ifdown_after": 100}))
    pjob, pctx = plan.plan_job(PLAN_SCENARIO, PLAN_METHOD, runs["plan_concave"], bindir,
                                  ifname=IF)
    jobs.append(pjob)
    jobs.append(track.track_job(_track_exp("exponential", plant_impl="c"), runs["c_plant"],
                                  bindir, IF))
    from sil import navigate
    nexp = _nav_exp()
    nscn, npath = navigate.load_scenario(nexp)
    njob, nfinish = navigate.can_run(nexp, nscn, npath, NAV_LAW, runs["navigate"], bindir, IF)
    jobs.append(njob)
    mexp = _nav_exp(**NAV_MIMO)
    mjob, mfinish = navigate.can_run(mexp, nscn, npath, NAV_LAW, runs["navigate_mimo"], bindir, IF)
    jobs.append(mjob)
    jobs.append(track.track_job(_track_exp("conventional", RT_ITERATIONS, K=RT_K, plant_impl="c",
                                           period_us=RT_PERIOD_US), runs["realtime"], bindir, IF))
    for name, impl in (("family_mimo", "python"), ("family_mimo_c", "c")):
        jobs.append(track.track_job(track.effective({}, {**FAMILY_EXP, "plant_impl": impl}),
                                    runs[name], bindir, IF))
    # the C twins of the robot and the mecanum plants (navctl-robot-plant-can,
    # navctl-mecanum-plant-can), the same runs as plan_concave and navigate
    pcjob, pcctx = plan.plan_job(PLAN_SCENARIO, PLAN_METHOD, runs["plan_c"], bindir, ifname=IF,
                                 plant_impl="c")
    jobs.append(pcjob)
    ncexp = dict(nexp, plant_impl="c")
    ncjob, ncfinish = navigate.can_run(ncexp, nscn, npath, NAV_LAW, runs["navigate_c"], bindir, IF)
    jobs.append(ncjob)
    for name, impl in (("realism_py", "python"), ("realism_c", "c")):
        jobs.append(track.track_job(_track_exp("exponential", REALISM_ITERATIONS, K=REALISM_K,
                                               plant_impl=impl, **REALISM), runs[name], bindir, IF))
    rjob, rctx = plan.plan_job(PLAN_SCENARIO, PLAN_METHOD, runs["realism_plan"], bindir,
                               ifname=IF, realism=PLAN_REALISM)
    jobs.append(rjob)
    jobs.append(track.track_job(_track_exp("exponential", REALISM_ITERATIONS, K=REALISM_K,
                                           resend_ms=100, faults=LOSS), runs["loss"], bindir, IF))
    cmd, dirs = can_batch.prepare_jobs(jobs, work / "batch", [work], IF)
    cmds = [
        ("selftest", f"{q(str(check))} vcan0 selftest"),
        ("emit", f"timeout 20 stdbuf -oL candump -L -n 5 vcan0 > {W}/emit.candump & CD=$!; sleep 2; "
                 f"{q(str(check))} vcan0 emit; wait $CD"),  # sleep: candump is slow to start under load
        ("cansend", f"{q(str(check))} vcan0 recv 4 3000 > {W}/recv.out & R=$!; sleep 0.5; "
                    f"cansend vcan0 101##1{good.hex()} && cansend vcan0 101##1{bytes(bad).hex()} && "
                    f"cansend vcan0 111##1{good[:8].hex()} && cansend vcan0 1F0##1{good.hex()} && "
                    f"cansend vcan0 111#1122 && cansend vcan0 200##1{good.hex()} && "
                    f"cansend vcan0 101##1{good.hex()}; wait $R; cat {W}/recv.out"),
        ("sil", cmd),
    ]
    boot, results = vm.run_many(cmds, work, timeout=2400, rwdirs=sorted(dirs))  # 20 SIL jobs
    res = {r.name: r for r in results}
    (work / "boot.out").write_text(boot.output)
    print(f"VM boot + all CAN commands: {boot.seconds:.1f} s (exit {boot.code})")
    print((work / "batch" / "can_batch.out").read_text() if (work / "batch" / "can_batch.out").exists() else "")
    assert not boot.timed_out, "VM timed out:\n" + boot.output[-3000:]
    exits = {}
    for name in JOBS:
        f = runs[name] / "exit.json"
        exits[name] = (runs[name], json.loads(f.read_text()) if f.is_file() else None)
    exits["_plan_ctx"] = pctx
    exits["_realism_plan_ctx"] = rctx
    exits["_nav_finish"] = nfinish
    exits["_nav_mimo_finish"] = mfinish
    exits["_plan_c_ctx"] = pcctx
    exits["_nav_c_finish"] = ncfinish
    return work, res, boot, exits


def _kv(line):
    parts = line.split()
    return {parts[i]: parts[i + 1] for i in range(1, len(parts) - 1, 2)}


def test_port_selftest_in_vm(vm_run):
    _, res, _, _ = vm_run
    r = res["selftest"]
    print(r.output)
    assert r.code == 0, r.output
    assert "selftest passed" in r.output


def test_candump_decodes_c_frames(vm_run):
    work, res, _, _ = vm_run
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
    _, res, _, _ = vm_run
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


def _can_counters(run_dir):
    """The node's `can IF key value ...` line and its `counters ...` line as dicts."""
    out = (run_dir / "node.out").read_text()
    can = next(ln for ln in out.splitlines() if ln.startswith("can "))
    cnt = next(ln for ln in out.splitlines() if ln.startswith("counters "))
    p = can.split()
    return ({p[i]: int(p[i + 1]) for i in range(2, len(p) - 1, 2)},
            {k: int(v) for k, v in _kv(cnt).items()})


def _job(vm_run, name, node_rc=0):
    run_dir, ex = vm_run[3][name]
    assert ex is not None, f"{name} did not run (see {run_dir})"
    err = (run_dir / "node.err").read_text() if (run_dir / "node.err").exists() else ""
    assert ex["node"] == node_rc, f"{name}: node exit {ex['node']}: {err}"
    return run_dir, ex


def _hexes(xs):
    return [float.hex(float(x)) for x in xs]


def _node_mse(run_dir):
    from sil import plan, track
    return track.analyse_track_can(run_dir, 500)


@pytest.mark.parametrize("law", LAWS)
def test_tracker_over_can_bit_identical(vm_run, bindir, law, tmp_path):
    run_dir, ex = _job(vm_run, f"sil_{law}")
    assert ex["plant"] == 0, ex
    ref = _track_mse(bindir, law, tmp_path)
    an = _node_mse(run_dir)
    assert an["node_mse_agrees"] is True
    assert _hexes(an["mse"]) == _hexes(v for _, v in ref)
    port, cnt = _can_counters(run_dir)
    # the node's own log and the bus log (candump) hold every frame the node counted
    node_log = list(cb.read_candump(run_dir / "node.candump"))
    assert len(node_log) == port["rx_frames"] + port["tx_frames"]
    bus = list(cb.read_candump(run_dir / "bus.candump"))
    node_ids = (cb.ID_TRACK_CMD, cb.ID_RUN_NODE, cb.ID_NODE_STATUS)
    assert sum(1 for f in bus if f[2] in node_ids) == port["tx_frames"]
    assert sum(1 for f in bus if f[2] not in node_ids) == port["rx_frames"]
    assert port["crc_errors"] == 0 and port["malformed"] == 0 and port["rx_dropped"] == 0
    print(f"{law}: {ITERATIONS * 500} steps in {ex['seconds']:.1f} s over vcan1 (Python plant)")
    # the MSE the node sent in END_ITERATION frames, decoded from the bus log with cantools
    arr = cb.candump_arrays(run_dir / "bus.candump")
    ends = arr["RunNode"]["kind"] == cb.END_ITERATION
    assert _hexes(arr["RunNode"]["mse"][ends]) == _hexes(v for _, v in ref)
    # sil/logs/readers.py reads the candump log as it reads an LCM log
    from sil.logs.readers import read_track_log
    t = read_track_log(run_dir / "bus.candump")
    assert sorted(t) == list(range(1, ITERATIONS + 1)) and len(t[1]["y"]) == 501


def test_cansend_injections_counted_and_rejected(vm_run, bindir, tmp_path):
    """Unknown ID, wrong length, bad CRC and a stale seq injected with cansend while the node
    runs: each counted, none changes the results."""
    run_dir, ex = _job(vm_run, "inject")
    port, cnt = _can_counters(run_dir)
    assert port["unknown_id"] == 1, port
    assert port["malformed"] == 1 and port["crc_errors"] == 1, port
    assert cnt["stale"] == 1 and cnt["malformed"] == 2, cnt
    ref = _track_mse(bindir, "conventional", tmp_path)
    assert _hexes(_node_mse(run_dir)["mse"]) == _hexes(v for _, v in ref)
    # the bus log has the injected frames too, and every frame of the node
    bus = list(cb.read_candump(run_dir / "bus.candump"))
    assert sum(1 for f in bus if f[2] == 0x1F0) == 1


def test_drop_one_frame_recovers(vm_run, bindir, tmp_path):
    run_dir, ex = _job(vm_run, "drop_one")
    assert ex["plant_counts"]["dropped"] == 1 and ex["plant_counts"]["duplicates"] >= 1, ex
    _, cnt = _can_counters(run_dir)
    assert cnt["resends"] >= 1, cnt
    csv = tmp_path / "ref.csv"
    subprocess.run([str(bindir / "navctl-track"), "--iterations", "2", "--csv", str(csv), "--quiet"],
                   check=True, capture_output=True)
    ref = [ln.split(",")[1] for ln in csv.read_text().splitlines()[1:]]
    assert _hexes(_node_mse(run_dir)["mse"]) == _hexes(ref)


def test_drop_all_plant_lost_safe_command(vm_run):
    run_dir, ex = _job(vm_run, "drop_all", node_rc=4)
    assert "plant lost" in (run_dir / "node.err").read_text()
    arr = cb.candump_arrays(run_dir / "bus.candump")
    assert 2 in set(arr["TrackCmd"]["status"].tolist())  # SAFE_PLANT_LOST on the bus
    safe = arr["TrackCmd"]["status"] == 2
    assert set(arr["TrackCmd"]["u"][safe].tolist()) == {0.0}


def test_interface_down_transport_error(vm_run):
    run_dir, ex = _job(vm_run, "ifdown", node_rc=5)
    assert (run_dir / "node.err").read_text().strip()


def test_planner_over_can_bit_identical(vm_run, bindir, tmp_path):
    from sil import plan, track
    run_dir, ex = _job(vm_run, "plan_concave")
    m = plan.finish_plan(vm_run[3]["_plan_ctx"], run_dir, bindir, ex, None)
    js = tmp_path / "ref.json"
    subprocess.run([str(bindir / "navctl-plan"), str(ROOT / "sil" / "scenarios" / f"{PLAN_SCENARIO}.json"),
                    "--method", PLAN_METHOD, "--json", str(js)], check=True, capture_output=True)
    ref = json.loads(js.read_text())
    for k in ("status", "iterations", "length", "min_dist", "turns", "turns_by_deg", "Q", "n_vt",
              "vt_steps", "path"):
        assert m[k] == ref[k], k
    assert m["python_metrics_agree"] is True
    port, _ = _can_counters(run_dir)
    assert port["crc_errors"] == 0 and port["malformed"] == 0 and port["unknown_id"] == 0
    node_log = list(cb.read_candump(run_dir / "node.candump"))
    bus = list(cb.read_candump(run_dir / "bus.candump"))
    assert len(node_log) == len(bus) == port["rx_frames"] + port["tx_frames"]


def test_c_plant_twin_over_can(vm_run, bindir, tmp_path):
    run_dir, ex = _job(vm_run, "c_plant")
    assert ex["plant"] == 0, ex
    ref = _track_mse(bindir, "exponential", tmp_path)
    assert _hexes(_node_mse(run_dir)["mse"]) == _hexes(v for _, v in ref)
    print(f"C plant: {ITERATIONS * 500} steps in {ex['seconds']:.1f} s")


@pytest.mark.usefixtures("need_netns")  # the LCM reference runs
@pytest.mark.parametrize("impl", ["python", "c"])
def test_realism_over_can_equals_lcm(vm_run, bindir, impl, tmp_path):
    """The tracking plant's realism options over CAN (Python plant in can_batch, the C twin
    navctl-tracking-plant-can): per-iteration MSE bit for bit the LCM run's with the same seed
    (and navctl.track's, the in-process C loop), and not the run without realism."""
    import navctl
    from sil import track
    run_dir, ex = _job(vm_run, "realism_py" if impl == "python" else "realism_c")
    assert ex["plant"] == 0, ex
    an = track.analyse_track_can(run_dir, REALISM_K)
    assert an["node_mse_agrees"] is True and len(an["mse"]) == REALISM_ITERATIONS
    exp = _track_exp("exponential", REALISM_ITERATIONS, K=REALISM_K, plant_impl=impl, **REALISM)
    lcm = track.run_experiment(exp, tmp_path / "lcm", bindir)  # over LCM (this namespace)
    assert lcm["status"] == "done", lcm.get("error")
    lcm_mse = lcm["mse"]
    assert _hexes(an["mse"]) == _hexes(lcm_mse)
    ref = navctl.track(law="exponential", K=REALISM_K, iterations=REALISM_ITERATIONS, **REALISM)
    assert _hexes(an["mse"]) == _hexes(ref.mse)
    off = navctl.track(law="exponential", K=REALISM_K, iterations=REALISM_ITERATIONS)
    assert _hexes(an["mse"]) != _hexes(off.mse)


def test_loss_faults_over_can_same_bits(vm_run):
    """An experiment's loss faults over CAN (the CAN batch's plant drops, duplicates and
    corrupts its answers): the node re-sends, the CRC catches the corrupted frames, the MSE is
    the loss-free one bit for bit."""
    import navctl
    from sil import track
    run_dir, ex = _job(vm_run, "loss")
    assert ex["plant"] == 0, ex
    an = track.analyse_track_can(run_dir, REALISM_K)
    ref = navctl.track(law="exponential", K=REALISM_K, iterations=REALISM_ITERATIONS)
    assert _hexes(an["mse"]) == _hexes(ref.mse)
    pc = ex["plant_counts"]
    assert pc["answers_dropped"] > 0 and pc["answers_corrupted"] > 0, pc
    port, cnt = _can_counters(run_dir)
    assert cnt["resends"] > 0 and cnt["duplicates"] > 0  # (a drop whose duplicate went out: none)
    assert port["crc_errors"] == pc["answers_corrupted"] == cnt["malformed"]


def test_robot_realism_over_can_equals_in_process(vm_run, bindir):
    """The robot plant's realism options over CAN: the path and metrics of navctl.Planner.plan
    with the same options and seed (sil/sim/plan_run.c, the twin of the LCM robot plant)."""
    import navctl
    from sil import plan
    run_dir, ex = _job(vm_run, "realism_plan")
    m = plan.finish_plan(vm_run[3]["_realism_plan_ctx"], run_dir, bindir, ex, None)
    ref = navctl.Planner(PLAN_SCENARIO).plan(PLAN_METHOD, **PLAN_REALISM)
    assert m["status"] == ref["status"] and m["iterations"] == ref["iterations"]
    assert [_hexes(p) for p in m["path"]] == [_hexes(p) for p in ref["path"].tolist()]
    for k in ("length", "min_dist", "Q"):
        assert float(m[k]).hex() == float(ref[k]).hex(), k
    plain = navctl.Planner(PLAN_SCENARIO).plan(PLAN_METHOD)
    assert m["path"] != plain["path"].tolist()


@pytest.mark.usefixtures("need_netns")  # the LCM reference run
def test_navigation_over_can_bit_identical(vm_run, bindir, tmp_path):
    """python -m sil navigate --transport can: the planner on the map, then the two channels
    over laps; every lap's MSE and max |e| equal to the navigation over LCM, bit for bit."""
    from sil import navigate
    run_dir, ex = _job(vm_run, "navigate")
    assert ex["plant"] == 0, ex
    m = vm_run[3]["_nav_finish"](ex, None)
    assert m["status"] == "done" and m["laps_done"] == NAV_LAPS, m.get("error")
    assert m["node_mse_agrees"] is True and m["plan"]["status"] == "reached"
    exp = _nav_exp()
    scn, path = navigate.load_scenario(exp)
    ref = navigate.run_law(exp, scn, path, NAV_LAW, tmp_path / "lcm", bindir)
    assert ref["status"] == "done", ref.get("error")
    for key in ("mse_x", "mse_y", "max_abs_e_x", "max_abs_e_y", "min_clearance_per_lap"):
        assert _hexes(m[key]) == _hexes(ref[key]), key
    assert m["plan"]["path"] == ref["plan"]["path"]
    assert m["trajectories"] == ref["trajectories"]
    port, cnt = _can_counters(run_dir)  # (re-sends happen under emulation: not asserted)
    assert port["crc_errors"] == 0 and port["malformed"] == 0 and port["unknown_id"] == 0
    assert cnt["malformed"] == 0 and cnt["unexpected"] == 0
    assert m["capture"]["complete"], m["capture"]


@pytest.mark.usefixtures("need_netns")  # the LCM reference run
def test_navigation_mimo_over_can_bit_identical(vm_run, bindir, tmp_path):
    """python -m sil navigate --form mimo --q 0.1 --transport can: one 2 x 2 controller with the
    Q-filter over the unchanged NavCmd/NavState frames; every lap and trajectory equal to the
    same run over LCM, bit for bit."""
    from sil import navigate
    run_dir, ex = _job(vm_run, "navigate_mimo")
    assert ex["plant"] == 0, ex
    m = vm_run[3]["_nav_mimo_finish"](ex, None)
    assert m["status"] == "done" and m["laps_done"] == NAV_MIMO["laps"], m.get("error")
    assert m["controller"] == {"form": "mimo", "q": 0.1, "m": 2}
    assert m["node_mse_agrees"] is True
    assert "controller form mimo m 2 q 0.10000000000000001 controllers 1" in (run_dir / "node.out").read_text()
    exp = _nav_exp(**NAV_MIMO)
    scn, path = navigate.load_scenario(exp)
    ref = navigate.run_law(exp, scn, path, NAV_LAW, tmp_path / "lcm", bindir)
    assert ref["status"] == "done", ref.get("error")
    for key in ("mse_x", "mse_y", "max_abs_e_x", "max_abs_e_y", "min_clearance_per_lap"):
        assert _hexes(m[key]) == _hexes(ref[key]), key
    assert m["trajectories"] == ref["trajectories"]
    assert m["capture"]["complete"], m["capture"]


def test_realtime_over_can(vm_run, bindir, tmp_path):
    """navctl-node --transport can --period-us: the real-time scheduler over the CAN port (its
    report, deadline counts), with the results of the lockstep run."""
    from sil import track
    run_dir, ex = _job(vm_run, "realtime")
    assert ex["plant"] == 0, ex
    exp = _track_exp("conventional", RT_ITERATIONS, K=RT_K, plant_impl="c", period_us=RT_PERIOD_US)
    m = track.finish_track(exp, run_dir, bindir, ex, None)
    assert m["exit_code"] == 0, m.get("summary")
    rt = m["realtime"]
    assert rt is not None and rt["period_us"] == RT_PERIOD_US
    # one new request per period that had its answer (START before the first deadline)
    assert rt["computed"] == 1 + RT_ITERATIONS * (1 + RT_K + 1) + 1 - 1
    assert rt["computed"] + rt["late"] <= rt["periods"]
    hist = rt["histogram"]
    assert sum(b["count"] for b in hist) == rt["periods"]
    j = rt["jitter_us"]
    assert 0 <= j["p50"] <= j["p99"] <= j["max"]
    assert "jitter histogram" in (run_dir / "node.out").read_text()
    csv = tmp_path / "lockstep.csv"
    subprocess.run([str(bindir / "navctl-track"), "--law", "conventional", "--K", str(RT_K),
                    "--iterations", str(RT_ITERATIONS), "--csv", str(csv), "--quiet"],
                   capture_output=True, text=True, check=True)
    rows = [ln.split(",") for ln in csv.read_text().splitlines()[1:] if ln.strip()]
    assert _hexes(m["mse"]) == _hexes(float(r[1]) for r in rows)


def test_family_frames_codec():
    """TrackCmdM / TrackStateM (0x109 / 0x10A): 4 doubles with the header, seq and CRC; m and
    status range-checked (TrackStateM holds m = 2: y_1, y_2, yd_1, yd_2)."""
    codec = cb.Codec()
    fid, data = codec.encode("TrackStateM", dict(seq=5, iteration=1, k=2, m=2, t_us=7, y_1=-0.0,
                                                 y_2=0.5, yd_1=1e-300, yd_2=-2.0))
    assert fid == cb.ID_TRACK_STATE_M == 0x10A and len(data) == 64
    name, s = codec.decode(fid, data)
    assert name == "TrackStateM" and cb.bits(s["y_1"]) == cb.bits(-0.0) and s["yd_1"] == 1e-300
    fid, data = codec.encode("TrackCmdM", dict(seq=6, iteration=1, k=2, m=4, status=0, t_us=7,
                                               u_1=1.0, u_2=2.0, u_3=3.0, u_4=4.0))
    assert fid == cb.ID_TRACK_CMD_M == 0x109
    assert [codec.decode(fid, data)[1][f"u_{i}"] for i in range(1, 5)] == [1.0, 2.0, 3.0, 4.0]
    for name, bad in (("TrackStateM", dict(m=3)), ("TrackCmdM", dict(m=1)),
                      ("TrackCmdM", dict(m=2, status=4))):
        fid, data = codec.encode(name, dict(seq=1, **bad))
        with pytest.raises(cb.FrameError) as e:
            codec.decode(fid, data)
        assert e.value.reason == "value"


@pytest.mark.parametrize("job", ["family_mimo", "family_mimo_c"])
def test_family_mimo_over_can_bit_identical(vm_run, bindir, tmp_path, job):
    """python -m sil track --form mimo --m 2 --transport can (Python and C mimo2 plant): the
    MSE over both channels and per channel equal navctl-track's bit for bit; the node sent
    TrackCmdM frames only and received TrackStateM frames only."""
    from sil import track
    run_dir, ex = _job(vm_run, job)
    assert ex["plant"] == 0, ex
    csv = tmp_path / "track.csv"
    subprocess.run([str(bindir / "navctl-track"), *FAMILY_ARGS, "--csv", str(csv), "--quiet"],
                   capture_output=True, text=True, check=True)
    rows = [ln.split(",") for ln in csv.read_text().splitlines()[1:] if ln.strip()]
    an = track.analyse_track_can(run_dir, 500, 2)
    assert an["node_mse_agrees"] is True
    assert _hexes(an["mse"]) == _hexes(r[1] for r in rows)
    assert _hexes(an["max_abs_e"]) == _hexes(r[2] for r in rows)
    assert [_hexes(c) for c in zip(*an["mse_ch"])] == [_hexes(r[3] for r in rows),
                                                       _hexes(r[4] for r in rows)]
    ids = {f[2] for f in cb.read_candump(run_dir / "node.candump")}
    assert cb.ID_TRACK_CMD_M in ids and cb.ID_TRACK_STATE_M in ids
    assert cb.ID_TRACK_CMD not in ids and cb.ID_TRACK_STATE not in ids


PLANT_IDS = (0x111, 0x103, 0x104, 0x107)  # RunPlant, PlanState, PlanSources, NavState


def _plant_frames(run_dir):
    """The answers the plant sent (its own candump log), in order, each a tuple of its frames
    ((id, payload): a state and its PlanSources, or one frame); a re-sent answer (the node
    re-sent its request under emulation) counted once."""
    answers = []
    for _ts, _if, fid, data, _fd in cb.read_candump(run_dir / "plant.candump"):
        if fid == 0x104 and answers:
            answers[-1].append((fid, bytes(data)))
        elif fid in PLANT_IDS:
            answers.append([(fid, bytes(data))])
    out = []
    for a in map(tuple, answers):
        if not out or out[-1] != a:
            out.append(a)
    return out


def test_c_robot_plant_over_can_same_bits(vm_run, bindir):
    """--plant-impl c over CAN (navctl-robot-plant-can): the planner run of plan_concave with
    the same metrics, path and plant frames as with the Python plant, in the same boot."""
    from sil import plan
    run_dir, ex = _job(vm_run, "plan_c")
    assert ex["plant"] == 0, ex
    assert "navctl-robot-plant-can: exit 0" in ex["plant_counts"]["plant_err"]
    mc = plan.finish_plan(vm_run[3]["_plan_c_ctx"], run_dir, bindir, ex, None)
    pdir, pex = _job(vm_run, "plan_concave")
    m = plan.finish_plan(vm_run[3]["_plan_ctx"], pdir, bindir, pex, None)
    assert mc["plant_impl"] == "c" and m["plant_impl"] == "python"
    for k in ("status", "iterations", "length", "min_dist", "turns", "turns_by_deg", "Q", "n_vt",
              "vt_steps", "path", "python_metrics_agree", "collisions", "config_hash"):
        assert mc[k] == m[k], k
    c, py = _plant_frames(run_dir), _plant_frames(pdir)
    assert len(c) == len(py) > 50
    assert c == py  # every RunPlant, PlanState and PlanSources frame, byte for byte


def test_c_mecanum_plant_over_can_same_bits(vm_run, bindir):
    """--plant-impl c over CAN (navctl-mecanum-plant-can): the navigation of the navigate job
    with the same laps, trajectories, plan and plant frames as with the Python plant."""
    run_dir, ex = _job(vm_run, "navigate_c")
    assert ex["plant"] == 0, ex
    mc = vm_run[3]["_nav_c_finish"](ex, None)
    pdir, pex = _job(vm_run, "navigate")
    m = vm_run[3]["_nav_finish"](pex, None)
    assert mc["status"] == m["status"] == "done", mc.get("error")
    assert mc["plant_impl"] == "c" and m["plant_impl"] == "python"
    for key in ("mse_x", "mse_y", "max_abs_e_x", "max_abs_e_y", "min_clearance_per_lap"):
        assert _hexes(mc[key]) == _hexes(m[key]), key
    assert mc["trajectories"] == m["trajectories"] and mc["plan"] == m["plan"]
    c, py = _plant_frames(run_dir), _plant_frames(pdir)
    assert len(c) == len(py) > 100
    assert c == py  # every RunPlant, PlanState, PlanSources and NavState frame
