"""python -m sil sweep as a user runs it (issue 21): refusals before anything runs, rows and
their bits (local pool = Dask LocalCluster = navctl.track = the SIL), resumption after SIGINT
and SIGTERM without a lost or repeated row, failed runs as rows, the summary."""
import csv
import json
import os
import signal
import subprocess
import sys
import time

import pytest

import navctl
from sil.sweep import cli

PY = sys.executable


def sweep(tmp_path, spec, *args, name="s.json", timeout=300):
    f = tmp_path / name
    f.write_text(json.dumps(spec) if not isinstance(spec, str) else spec)
    return subprocess.run([PY, "-m", "sil", "sweep", str(f), *args], capture_output=True,
                          text=True, timeout=timeout, cwd=tmp_path)


def rows(out):
    with open(out / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def bits(rs, drop=("wall_s",)):
    return sorted(tuple((k, v) for k, v in r.items() if k not in drop) for r in rs)


BASE = {"experiment": "track", "base": {"K": 50, "iterations": 6},
        "grid": {"alpha": [0.5, 1.0], "law": ["conventional", "exponential"]},
        "seeds": [1, 2], "mode": "inproc"}


@pytest.mark.parametrize("change, key", [
    ({"gird": {}}, "gird"),
    ({"grid": {"alpah": [1.0]}}, "alpah"),
    ({"grid": {}}, "empty grid"),
    ({"grid": {"alpha": []}}, "grid.alpha"),
    ({"grid": {"alpha": [1.0, 1.0]}}, "grid.alpha"),
    ({"grid": {"law": ["conventional", "hyperbolic"]}}, "law"),
    ({"grid": {"alpha": [-1.0]}}, "alpha"),
    ({"base": {"K": 50, "itterations": 3}}, "itterations"),
    ({"base": {"K": 50, "noise_sigma": -0.1}}, "noise_sigma"),
    ({"grid": {"seed": [1, 2]}}, "seed"),
    ({"random": {"n": 3, "ranges": {"eta": [2.0, 1.0]}}}, "random.ranges.eta"),
    ({"random": {"n": 3, "ranges": {"eta": [1.0]}}}, "random.ranges.eta"),
    ({"random": {"n": 3, "ranges": {"law": [0, 1]}}}, "random.ranges.law"),
    ({"random": {"n": 0, "ranges": {"eta": [0.5, 1.0]}}}, "random.n"),
    ({"random": {"n": 2, "ranges": {}}}, "random.ranges"),
    ({"random": {"n": 2, "ranges": {"eta": [0.5, 1]}, "sed": 1}}, "sed"),
    ({"seeds": []}, "seeds"),
    ({"seeds": [1, 1]}, "seeds"),
    ({"mode": "cluster"}, "mode"),
    ({"experiment": "fly"}, "experiment"),
    ({"experiment": "navigate", "base": {}, "grid": {"law": ["conventional"]}}, "mode"),
    ({"grid": {"faults.drop_evry": [1]}}, "faults.drop_evry"),
    ({"grid": {"faults.drop_prob": [0.5, 1.5]}, "mode": "sil"}, "drop_prob"),
    ({"base": {"K": 50, "faults": {"drop_every": -1}}, "mode": "sil"}, "drop_every"),
    ({"grid": {"faults.drop_every": [0, 5]}}, "mode sil"),   # loss in process: refused
    ({"base": {"K": 50, "plant_impl": "c"}, "grid": {"faults.drop_every": [5]}, "mode": "sil"},
     "C plant"),
])
def test_refused_before_anything_runs(tmp_path, capsys, change, key):
    spec = {**BASE, **change}
    f = tmp_path / "s.json"
    f.write_text(json.dumps(spec))
    assert cli.main([str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert key in err, err
    assert not (tmp_path / "out").exists()


def test_refuses_bad_json_and_options(tmp_path):
    p = sweep(tmp_path, '{"experiment": "track", "experiment": "plan"}')
    assert p.returncode == 2 and "duplicate key" in p.stderr
    p = sweep(tmp_path, '{"experiment": NaN}')
    assert p.returncode == 2 and "NaN" in p.stderr and "Traceback" not in p.stderr
    p = sweep(tmp_path, BASE, "--jobs", "0")
    assert p.returncode == 2 and "--jobs" in p.stderr
    p = sweep(tmp_path, BASE, "--scheduler", "tcp://127.0.0.1:8786")
    assert p.returncode == 2 and "--engine dask" in p.stderr


def test_inproc_rows_are_navctl_track_bits_and_local_equals_dask(tmp_path):
    spec = dict(BASE, random={"n": 2, "ranges": {"eta": [0.5, 1.5], "K": [20, 60]}, "seed": 7})
    a, b = tmp_path / "local", tmp_path / "dask"
    p = sweep(tmp_path, spec, "--out", str(a), "--jobs", "2")
    assert p.returncode == 0, p.stderr
    assert "16/16 runs, 0 failed" in p.stderr
    ra = rows(a)
    assert len(ra) == 2 * 2 * 2 * 2 and len({r["run_id"] for r in ra}) == len(ra)
    for r in ra:
        assert 20 <= int(r["K"]) <= 60 and 0.5 <= float(r["eta"]) <= 1.5
        want = navctl.track(law=r["law"], alpha=float(r["alpha"]), eta=float(r["eta"]),
                            K=int(r["K"]), iterations=6)
        assert r["status"] == "done" and r["exit_code"] == "0"
        assert r["final_mse_hex"] == want.final_mse.hex()
        assert float(r["final_mse"]).hex() == want.final_mse.hex()
        assert r["iterations_done"] == "6"
    p = sweep(tmp_path, spec, "--out", str(b), "--engine", "dask", "--jobs", "2")
    assert p.returncode == 0, p.stderr
    assert bits(rows(b)) == bits(ra)
    curves = [json.loads(line) for line in (b / "curves.jsonl").read_text().splitlines()]
    assert sorted(c["run_id"] for c in curves) == sorted(r["run_id"] for r in ra)
    summary = (a / "summary.md").read_text()
    assert "heatmap_final_mse.png" in summary and "bands_mse.png" in summary
    assert (a / "heatmap_final_mse.png").stat().st_size > 1000
    assert (a / "bands_mse.png").stat().st_size > 1000


def test_failed_run_is_a_row(tmp_path):
    spec = {"experiment": "track", "base": {"iterations": 20, "a_k": "hou"},
            "grid": {"law": ["conventional", "exponential"]}, "seeds": [0], "mode": "inproc"}
    p = sweep(tmp_path, spec, "--out", str(tmp_path / "o"), "--jobs", "1")
    assert p.returncode == 1, p.stderr
    rs = rows(tmp_path / "o")
    assert len(rs) == 2 and all(r["status"] == "diverged" and r["exit_code"] == "3" for r in rs)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupt_then_rerun_loses_and_repeats_no_row(tmp_path, sig):
    # runs of about 0.1-0.3 s each on one worker: the signal lands in the middle of the sweep
    spec = {"experiment": "track", "base": {"K": 500, "iterations": 2500},
            "grid": {"alpha": [0.5, 0.75, 1.0, 1.25, 1.5], "law": ["conventional", "exponential"]},
            "seeds": [1, 2], "mode": "inproc"}
    f = tmp_path / "s.json"
    f.write_text(json.dumps(spec))
    out = tmp_path / "o"
    cmd = [PY, "-m", "sil", "sweep", str(f), "--out", str(out), "--jobs", "1", "--no-summary"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    csv_path = out / "results.csv"
    t0 = time.monotonic()
    while time.monotonic() - t0 < 120:
        if csv_path.is_file() and len(csv_path.read_text().splitlines()) >= 3:
            break
        time.sleep(0.02)
    p.send_signal(sig)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    first = rows(out)
    assert 2 <= len(first) < 20, len(first)
    # a torn last line (a writer killed mid-row) is cut off, not taken for a row
    with open(csv_path, "a") as fh:
        fh.write("deadbeef,0.5,conv")
    p2 = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert p2.returncode == 0, p2.stderr
    assert f"{len(first)} already" in p2.stderr
    final = rows(out)
    ids = [r["run_id"] for r in final]
    assert len(ids) == 20 and len(set(ids)) == 20
    assert final[:len(first)] == first
    # the rows of runs that were never interrupted
    for r in final:
        want = navctl.track(law=r["law"], alpha=float(r["alpha"]), K=500, iterations=2500)
        assert r["status"] == "done" and r["final_mse_hex"] == want.final_mse.hex()


def test_other_sweep_in_the_folder_is_refused(tmp_path):
    out = tmp_path / "o"
    assert sweep(tmp_path, BASE, "--out", str(out), "--jobs", "1").returncode == 0
    other = dict(BASE, grid={"eta": [1.0]})
    p = sweep(tmp_path, other, "--out", str(out), "--jobs", "1", name="t.json")
    assert p.returncode == 2 and "another sweep" in p.stderr
    p = sweep(tmp_path, BASE, "--out", str(out), "--jobs", "1")
    assert p.returncode == 0 and "8 already" in p.stderr and len(rows(out)) == 8


def test_plan_inproc(tmp_path):
    spec = {"experiment": "plan", "base": {"scenario": "U", "method": "exp_vt"},
            "grid": {"method": ["traditional", "exp_vt"], "kappa": [20.0, 40.0]},
            "seeds": [0], "mode": "inproc"}
    p = sweep(tmp_path, spec, "--out", str(tmp_path / "o"), "--jobs", "1")
    assert p.returncode in (0, 1), p.stderr
    rs = rows(tmp_path / "o")
    assert len(rs) == 4
    for r in rs:
        want = navctl.Planner("U").plan(r["method"], kappa=float(r["kappa"]))
        assert r["status"] == want["status"] and float(r["length"]).hex() == float(want["length"]).hex()


@pytest.mark.usefixtures("need_netns")
def test_sil_rows_equal_inproc_bits(tmp_path):
    # with every realism option on: the Python and the C plant processes draw what
    # navctl.track's C experiment loop draws (sil/plants/rng.py = plant_rng.h)
    realism = {"noise_sigma": 0.01, "disturbance_sigma": 0.005, "y0_sigma": 0.02, "ak_sigma": 0.1}
    spec = {"experiment": "track", "base": {"K": 40, "iterations": 4, **realism},
            "grid": {"law": ["conventional", "exponential"], "plant_impl": ["python", "c"]},
            "seeds": [3], "mode": "sil"}
    p = sweep(tmp_path, spec, "--out", str(tmp_path / "o"), "--jobs", "2")
    assert p.returncode == 0, p.stderr
    rs = rows(tmp_path / "o")
    assert len(rs) == 4
    for r in rs:
        want = navctl.track(law=r["law"], K=40, iterations=4, seed=3, **realism)
        assert r["final_mse_hex"] == want.final_mse.hex()
        assert want.final_mse != navctl.track(law=r["law"], K=40, iterations=4).final_mse
        assert (tmp_path / "o" / "runs" / r["run_id"] / "node.lcmlog").is_file()


@pytest.mark.usefixtures("need_netns")
def test_navigate_sil_one_run(tmp_path):
    spec = {"experiment": "navigate", "base": {"laps": 2, "K": 50},
            "grid": {"law": ["exponential"]}, "seeds": [0], "mode": "sil"}
    p = sweep(tmp_path, spec, "--out", str(tmp_path / "o"), "--jobs", "1")
    assert p.returncode == 0, p.stderr
    (r,) = rows(tmp_path / "o")
    m = json.loads((tmp_path / "o" / "runs" / r["run_id"] / "metrics.json").read_text())
    law = m["laws"]["exponential"]
    want = (law["mse_x"][-1] + law["mse_y"][-1]) / 2.0
    assert r["status"] == "done" and r["iterations_done"] == "2"
    assert r["final_mse_hex"] == want.hex()


LINK = ("resends", "duplicates", "stale", "malformed", "answers_dropped", "answers_corrupted",
        "answers_held")


@pytest.mark.usefixtures("need_netns")
def test_sil_loss_grid_counts_resends_results_unchanged(tmp_path):
    """A sweep over message loss (the plant's answers dropped every N-th / with a seeded
    probability, corrupted, reordered, duplicated): every row's learning is bit for bit the
    loss-free row's (lockstep re-sends), the re-sends and the injected faults are counted in
    their columns, and the loss-free rows count none."""
    spec = {"experiment": "track",
            "base": {"K": 40, "iterations": 3, "law": "exponential", "resend_ms": 30,
                     "noise_sigma": 0.01},
            "grid": {"faults.drop_every": [0, 6], "faults.drop_prob": [0, 0.1],
                     "faults.corrupt_every": [0, 17]},
            "seeds": [4], "mode": "sil"}
    p = sweep(tmp_path, spec, "--out", str(tmp_path / "o"), "--jobs", "2")
    assert p.returncode == 0, p.stderr
    rs = rows(tmp_path / "o")
    assert len(rs) == 8
    want = navctl.track(law="exponential", K=40, iterations=3, seed=4, noise_sigma=0.01)
    for r in rs:
        assert all(r[c] != "" for c in LINK), r
        assert r["status"] == "done" and r["final_mse_hex"] == want.final_mse.hex(), r
        lossy = r["faults.drop_every"] != "0" or r["faults.drop_prob"] != "0" \
            or r["faults.corrupt_every"] != "0"
        injected = int(r["answers_dropped"]) + int(r["answers_corrupted"])
        if not lossy:
            # (no fault injected; re-sends after resend_ms can still happen on a loaded machine)
            assert injected == 0 and int(r["answers_held"]) == 0
            continue
        assert injected > 0 and int(r["resends"]) >= injected, r
        if r["faults.drop_every"] == "6":  # 3 x 41 states + ACKs: one in six dropped
            assert int(r["answers_dropped"]) >= 3 * 41 // 6
        if r["faults.corrupt_every"] == "17":
            assert int(r["answers_corrupted"]) > 0 and int(r["malformed"]) > 0
        curves = {}
        for line in (tmp_path / "o" / "curves.jsonl").read_text().splitlines():
            d = json.loads(line)
            curves[d["run_id"]] = d["mse"]
        assert [float(x).hex() for x in curves[r["run_id"]]] == [x.hex() for x in want.mse]


@pytest.mark.usefixtures("need_netns")
def test_sil_loss_plan_and_navigate(tmp_path):
    """Loss in a plan sweep (duplicates, reordering) and a navigate sweep (dropped answers):
    the same path metrics / lap MSE as without, the re-sends counted."""
    spec = {"experiment": "plan", "base": {"scenario": "U", "method": "exp_vt"},
            "grid": {"faults.duplicate_every": [0, 5], "faults.reorder_every": [0, 11]},
            "seeds": [0], "mode": "sil"}
    p = sweep(tmp_path, spec, "--out", str(tmp_path / "p"), "--jobs", "2")
    assert p.returncode == 0, p.stderr
    rs = rows(tmp_path / "p")
    ref = navctl.Planner("U").plan("exp_vt")
    assert len(rs) == 4
    for r in rs:
        assert r["status"] == "reached" and float(r["length"]).hex() == float(ref["length"]).hex()
        if r["faults.duplicate_every"] == "5":
            assert int(r["duplicates"]) > 0 and int(r["stale"]) > 0
        if r["faults.reorder_every"] == "11":
            assert int(r["answers_held"]) > 0 and int(r["resends"]) > 0
    spec = {"experiment": "navigate", "base": {"laps": 2, "K": 40, "resend_ms": 30},
            "grid": {"law": ["exponential"], "faults.drop_every": [0, 9]}, "seeds": [0],
            "mode": "sil"}
    p = sweep(tmp_path, spec, "--out", str(tmp_path / "n"), "--jobs", "2")
    assert p.returncode == 0, p.stderr
    rs = {r["faults.drop_every"]: r for r in rows(tmp_path / "n")}
    assert rs["0"]["final_mse_hex"] == rs["9"]["final_mse_hex"] != ""
    assert int(rs["9"]["resends"]) >= int(rs["9"]["answers_dropped"]) > 0
    assert int(rs["0"]["answers_dropped"]) == 0  # (re-sends there: only the machine's load)
