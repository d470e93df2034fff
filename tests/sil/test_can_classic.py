"""The classic-CAN profile end to end (`--can-profile classic`: ISO 11898-1 frames of at most
8 bytes, every message cut into parts by firmware/frames/can_seg and put back together), in
one boot of the CAN VM (as tests/sil/test_can.py), on vcan1, one guest Python playing the
plant for every job in a row:
  - tracking with the Python plant and with the C plant (navctl-tracking-plant-can
    --can-profile classic): per-iteration MSE equal bit for bit to navctl-track and to the
    same run over CAN FD in the same boot; every frame on the bus a classic one;
  - the planner (paths and metrics equal to navctl-plan) and navigation (every lap equal to the
    navigation over LCM);
  - the real-time mode (--period-us) over classic CAN with the C plant;
  - part faults: one part lost, one received twice, one with a flipped payload bit (bad CRC),
    and stray parts injected with cansend: each counted (once per message), the message
    re-sent, the results unchanged.
"""
import json
import pathlib

import pytest

import test_can as fdt
from sil.transport import can_bus as cb
from sil.transport.vm import CanVm

IF = "vcan1"
JOBS = ("track_py", "track_c", "track_c_fd", "plan", "navigate", "faults", "stray", "realtime")
PY_ITERATIONS = 1
C_ITERATIONS = 2
# under software emulation on a loaded machine (five VMs at once: load average 20+) a plant can
# take seconds per answer of 10 parts: re-sends at 200 ms would only add copies of the same
# answer and 5 s would declare it lost (results do not depend on either)
PY_PROTO = dict(resend_ms=1000, timeout_ms=30000)
NAV_LAPS = 1
FAULT_K = 150  # the fault runs: shorter iterations (their reference: navctl-track --K 150)


def _ref_mse(bindir, law, iterations, K, tmp):
    import subprocess
    csv = tmp / f"ref_{law}_{K}.csv"
    subprocess.run([str(bindir / "navctl-track"), "--law", law, "--iterations", str(iterations),
                    "--K", str(K), "--csv", str(csv), "--quiet"], capture_output=True, text=True,
                   check=True)
    return [ln.split(",")[1] for ln in csv.read_text().splitlines()[1:] if ln.strip()]


def _nav_exp():
    from sil import navigate
    raw = json.loads(navigate.DEFAULT_EXPERIMENT.read_text())
    raw.update(laps=NAV_LAPS, laws=[fdt.NAV_LAW], **PY_PROTO)
    return navigate.effective(raw)


@pytest.fixture(scope="module")
def classic_run(bindir):
    """One VM boot running every classic-CAN job; {job: (run_dir, exit.json)} + finishers."""
    from sil import navigate, plan, runner
    from sil.transport import can_batch
    build = bindir.parent.parent
    vm = CanVm(build)
    missing = vm.missing()
    assert not missing, f"CAN VM not ready: {missing}; run: {vm.how_to_prepare()}"
    work = build / "can-classic-test"
    work.mkdir(parents=True, exist_ok=True)
    runs = {name: work / name for name in JOBS}
    from sil import track
    jobs = {
        "track_py": track.track_job(fdt._track_exp("conventional", PY_ITERATIONS, **PY_PROTO),
                                    runs["track_py"], bindir, IF),
        "track_c": track.track_job(fdt._track_exp("exponential", C_ITERATIONS, plant_impl="c",
                                                  **PY_PROTO),
                                   runs["track_c"], bindir, IF),
        "track_c_fd": track.track_job(fdt._track_exp("exponential", C_ITERATIONS, plant_impl="c",
                                                     **PY_PROTO),
                                      runs["track_c_fd"], bindir, IF),
        # the plant's part 305 lost, part 405 received twice, part 507 with a flipped bit
        "faults": track.track_job(fdt._track_exp("conventional", PY_ITERATIONS, K=FAULT_K,
                                                 **PY_PROTO),
                                  runs["faults"], bindir, IF,
                                  faults={"drop_parts": [305], "dup_parts": [405],
                                          "flip_parts": [507]}),
        # stray parts on the node's input ID: a middle part, a last part (other tags)
        "stray": track.track_job(fdt._track_exp("conventional", PY_ITERATIONS, K=FAULT_K,
                                                **PY_PROTO),
                                 runs["stray"], bindir, IF,
                                 inject=[{"after_rx": 40, "cmd": f"cansend {IF} 101#E511223344556677"},
                                         {"after_rx": 100, "cmd": f"cansend {IF} 111#F9AA"}]),
    }
    jobs["realtime"] = track.track_job(
        fdt._track_exp("conventional", fdt.RT_ITERATIONS, K=fdt.RT_K, plant_impl="c",
                       period_us=fdt.RT_PERIOD_US), runs["realtime"], bindir, IF)
    pjob, pctx = plan.plan_job(fdt.PLAN_SCENARIO, fdt.PLAN_METHOD, runs["plan"], bindir, ifname=IF,
                               **PY_PROTO)
    jobs["plan"] = pjob
    nexp = _nav_exp()
    nscn, npath = navigate.load_scenario(nexp)
    njob, nfinish = navigate.can_run(nexp, nscn, npath, fdt.NAV_LAW, runs["navigate"], bindir, IF)
    jobs["navigate"] = njob
    for name, job in jobs.items():
        if name != "track_c_fd":
            runner.apply_can_profile(job, "classic")
    cmd, dirs = can_batch.prepare_jobs([jobs[n] for n in JOBS], work / "batch", [work], IF)
    boot, results = vm.run_many([("sil", cmd)], work, timeout=3600, rwdirs=sorted(dirs))
    (work / "boot.out").write_text(boot.output)
    print(f"VM boot + classic-CAN jobs: {boot.seconds:.1f} s (exit {boot.code})")
    out = work / "batch" / "can_batch.out"
    print(out.read_text() if out.exists() else "")
    assert not boot.timed_out, "VM timed out:\n" + boot.output[-3000:]
    exits = {}
    for name in JOBS:
        f = runs[name] / "exit.json"
        exits[name] = (runs[name], json.loads(f.read_text()) if f.is_file() else None)
    exits["_plan_ctx"] = pctx
    exits["_nav_finish"] = nfinish
    return exits


def _job(run, name, node_rc=0):
    return fdt._job((None, None, None, run), name, node_rc)


def _all_classic(path):
    frames = list(cb.read_candump(path))
    assert frames
    assert all(not f[4] and len(f[3]) <= 8 and f[2] <= 0x7FF for f in frames), path
    return frames


@pytest.mark.parametrize("name,law,iterations", [("track_py", "conventional", PY_ITERATIONS),
                                                 ("track_c", "exponential", C_ITERATIONS)])
def test_tracking_over_classic_can_bit_identical(classic_run, bindir, tmp_path, name, law,
                                                 iterations, monkeypatch):
    from sil import track
    run_dir, ex = _job(classic_run, name)
    assert ex["plant"] == 0, ex
    monkeypatch.setattr(fdt, "ITERATIONS", iterations)
    ref = fdt._track_mse(bindir, law, tmp_path)
    an = fdt._node_mse(run_dir)
    assert an["node_mse_agrees"] is True
    assert fdt._hexes(an["mse"]) == fdt._hexes(v for _, v in ref)
    port, cnt = fdt._can_counters(run_dir)
    node_log = _all_classic(run_dir / "node.candump")
    assert len(node_log) == port["rx_frames"] + port["tx_frames"]
    assert port["rx_frames"] == port["seg_parts"]
    assert port["seg_messages"] + port["malformed"] == port["rx_inputs"]
    assert 10 * port["seg_messages"] <= port["rx_frames"]  # 64-byte payloads: 10 parts each
    _all_classic(run_dir / "bus.candump")
    # candump under emulation may not keep up with 10 frames per message: then the run says so
    from sil import runner
    cap = runner.capture_check(run_dir)
    m = track.finish_track(fdt._track_exp(law, iterations, **PY_PROTO,
                                          **({"plant_impl": "c"} if name == "track_c" else {})),
                           run_dir, bindir, ex, None)
    assert m["capture"] == cap
    assert cap["complete"] or "capture INCOMPLETE" in m["summary"], (cap, m["summary"])
    for k in ("crc_errors", "rx_dropped", "seg_format", "seg_stray"):
        assert port[k] == 0, (k, port)
    # the only incomplete messages: a re-sent copy of an answer overtaking the previous copy's
    # last parts (the kernel may reorder frames; parts in any order are put together)
    assert port["malformed"] == port["seg_gaps"] <= cnt["resends"], (port, cnt)
    assert cnt["malformed"] == port["malformed"]
    # the MSE the node sent, from its log put back together and decoded with cantools
    arr = cb.candump_arrays(run_dir / "node.candump")
    ends = arr["RunNode"]["kind"] == cb.END_ITERATION
    assert fdt._hexes(arr["RunNode"]["mse"][ends]) == fdt._hexes(v for _, v in ref)
    cfg = json.loads((run_dir / "config.json").read_text())
    assert cfg["can_profile"] == "classic"


def test_classic_equals_fd_in_the_same_boot(classic_run):
    """The C plant over classic CAN and over CAN FD: the same MSE and max |e| per iteration, and
    the same messages in the node's log (classic: put back together from its parts)."""
    from sil.logs import candump
    c_dir, ex_c = _job(classic_run, "track_c")
    f_dir, ex_f = _job(classic_run, "track_c_fd")
    a, b = fdt._node_mse(c_dir), fdt._node_mse(f_dir)
    assert fdt._hexes(a["mse"]) == fdt._hexes(b["mse"])
    assert fdt._hexes(a["max_abs_e"]) == fdt._hexes(b["max_abs_e"])
    assert all(f[4] for f in cb.read_candump(f_dir / "node.candump"))  # the FD run stayed FD
    assert "can_profile" not in json.loads((f_dir / "config.json").read_text())

    def first_copies(path):
        seen, out = set(), []
        for ch, m, _ in candump.messages(path):
            if ch == candump.CH_NODE_STATUS or (ch, m.seq) in seen:
                continue
            seen.add((ch, m.seq))
            out.append((ch, {k: (cb.bits(v) if isinstance(v, float) else v)
                             for k, v in vars(m).items()}))
        return out
    assert first_copies(c_dir / "node.candump") == first_copies(f_dir / "node.candump")


def test_planner_over_classic_can_bit_identical(classic_run, bindir, tmp_path):
    import subprocess
    from sil import plan
    run_dir, ex = _job(classic_run, "plan")
    m = plan.finish_plan(classic_run["_plan_ctx"], run_dir, bindir, ex, None)
    js = tmp_path / "ref.json"
    subprocess.run([str(bindir / "navctl-plan"),
                    str(fdt.ROOT / "sil" / "scenarios" / f"{fdt.PLAN_SCENARIO}.json"),
                    "--method", fdt.PLAN_METHOD, "--json", str(js)], check=True, capture_output=True)
    ref = json.loads(js.read_text())
    for k in ("status", "iterations", "length", "min_dist", "turns", "turns_by_deg", "Q", "n_vt",
              "vt_steps", "path"):
        assert m[k] == ref[k], k
    assert m["python_metrics_agree"] is True
    port, _ = fdt._can_counters(run_dir)
    assert port["crc_errors"] == 0 and port["malformed"] == 0 and port["unknown_id"] == 0
    assert port["seg_gaps"] == 0 and port["seg_stray"] == 0 and port["seg_lost"] == 0
    _all_classic(run_dir / "node.candump")


@pytest.mark.usefixtures("need_netns")  # the LCM reference run
def test_navigation_over_classic_can_bit_identical(classic_run, bindir, tmp_path):
    from sil import navigate
    run_dir, ex = _job(classic_run, "navigate")
    assert ex["plant"] == 0, ex
    m = classic_run["_nav_finish"](ex, None)
    assert m["status"] == "done" and m["laps_done"] == NAV_LAPS, m.get("error")
    assert m["node_mse_agrees"] is True and m["plan"]["status"] == "reached"
    exp = _nav_exp()
    scn, path = navigate.load_scenario(exp)
    ref = navigate.run_law(exp, scn, path, fdt.NAV_LAW, tmp_path / "lcm", bindir)
    assert ref["status"] == "done", ref.get("error")
    for key in ("mse_x", "mse_y", "max_abs_e_x", "max_abs_e_y", "min_clearance_per_lap"):
        assert fdt._hexes(m[key]) == fdt._hexes(ref[key]), key
    assert m["plan"]["path"] == ref["plan"]["path"]
    assert m["trajectories"] == ref["trajectories"]
    port, cnt = fdt._can_counters(run_dir)
    assert port["crc_errors"] == 0 and port["malformed"] == 0 and port["unknown_id"] == 0
    assert cnt["malformed"] == 0 and cnt["unexpected"] == 0
    _all_classic(run_dir / "node.candump")


def test_part_faults_counted_and_recovered(classic_run, bindir, tmp_path):
    """A lost part (reassembly gap: the message dropped, malformed once), a part received twice
    (ignored), a flipped payload bit (the frame layer's CRC): each counted, the message re-sent
    on time-out, the results of the run unchanged bit for bit."""
    from sil import track
    run_dir, ex = _job(classic_run, "faults")
    pc = ex["plant_counts"]
    assert pc["part_faults"] == 3, pc
    assert pc["duplicates"] >= 2, pc  # the node re-sent twice: the stored reply again
    port, cnt = fdt._can_counters(run_dir)
    # the lost part: that answer stays incomplete, reported (malformed) when the re-sent one
    # begins; the repeated part ignored; the flipped bit caught by the frame layer's CRC
    assert port["seg_gaps"] >= 1 and port["seg_repeats"] >= 1, port
    assert port["malformed"] == port["seg_gaps"] and port["crc_errors"] == 1, port
    assert port["seg_format"] == 0 and port["seg_stray"] == 0, port
    assert cnt["malformed"] == port["malformed"] + 1 and cnt["resends"] >= 2, cnt
    ref = _ref_mse(bindir, "conventional", PY_ITERATIONS, FAULT_K, tmp_path)
    assert fdt._hexes(track.analyse_track_can(run_dir, FAULT_K)["mse"]) == fdt._hexes(ref)


def test_stray_parts_counted_and_ignored(classic_run, bindir, tmp_path):
    """Stray parts injected with cansend on the node's input IDs: each reported once as
    malformed (no message is put together from them), the results unchanged."""
    from sil import track
    run_dir, ex = _job(classic_run, "stray")
    port, cnt = fdt._can_counters(run_dir)
    # each stray either starts a message that the next answer supersedes (a gap), or meets the
    # answer being gathered (a conflict, or it supersedes it): reported, never delivered
    assert port["malformed"] >= 2 and port["crc_errors"] == 0, port
    assert port["seg_stray"] + port["seg_gaps"] == port["malformed"], port
    assert cnt["malformed"] == port["malformed"], cnt
    ref = _ref_mse(bindir, "conventional", PY_ITERATIONS, FAULT_K, tmp_path)
    assert fdt._hexes(track.analyse_track_can(run_dir, FAULT_K)["mse"]) == fdt._hexes(ref)
    node_log = list(cb.read_candump(run_dir / "node.candump"))  # every frame the node read
    assert sum(1 for f in node_log if f[3] == bytes.fromhex("E511223344556677")) == 1
    assert sum(1 for f in node_log if f[2] == 0x111 and f[3] == bytes.fromhex("F9AA")) == 1


def test_realtime_over_classic_can(classic_run, bindir):
    """navctl-node --period-us over the classic profile: the scheduler's report, and the
    results of the lockstep run bit for bit."""
    from sil import track
    run_dir, ex = _job(classic_run, "realtime")
    assert ex["plant"] == 0, ex
    exp = fdt._track_exp("conventional", fdt.RT_ITERATIONS, K=fdt.RT_K, plant_impl="c",
                         period_us=fdt.RT_PERIOD_US)
    m = track.finish_track(exp, run_dir, bindir, ex, None)
    assert m["exit_code"] == 0, m.get("summary")
    rt = m["realtime"]
    assert rt is not None and rt["period_us"] == fdt.RT_PERIOD_US
    assert rt["computed"] == 1 + fdt.RT_ITERATIONS * (1 + fdt.RT_K + 1) + 1 - 1
    assert sum(b["count"] for b in rt["histogram"]) == rt["periods"]
    _all_classic(run_dir / "node.candump")
