"""Judging a fault-matrix row from its logs (tools/faults.py; assert_log_complete is shared with
the SIL fault tests): the normalised events of a node / plant log, their results, completeness
and reaction times, and the verdict of a row."""
from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import statistics
from typing import Dict, List

from sil import track
from sil.logs.metrics import mse_and_max
from sil.logs.readers import decoded
from sil.transport import can_bus as cb
from sil.transport import lcm_bus
from sil.transport import lcm_bus as lb
from tools.fault_matrix.table import RUN_END_ITERATION, SETTINGS, STATUS_NAMES, Row, experiment

# ====================================================================== logs, normalised
@dataclasses.dataclass
class Ev:
    ts: int        # wall-clock microseconds
    kind: str      # cmd | run (node requests), state | ack (plant answers), status
    seq: int
    f: dict        # the message's fields
    key: tuple     # (channel or frame id, raw bytes)


def lcm_events(log: pathlib.Path, bindir: pathlib.Path) -> List[Ev]:
    kinds = {lb.CH_TRACK_CMD: "cmd", lb.CH_RUN_NODE: "run", lb.CH_TRACK_STATE: "state",
             lb.CH_RUN_PLANT: "ack", lb.CH_NODE_STATUS: "status"}
    out = []
    if not log.is_file():
        return out
    for ch, msg, data, ts in decoded(log, bindir, with_ts=True):
        f = {k: getattr(msg, k) for k in msg.__slots__}
        out.append(Ev(ts, kinds[ch], msg.seq & 0xFFFFFFFF, f, (ch, data)))
    return out


def can_events(log: pathlib.Path, codec) -> List[Ev]:
    kinds = {"TrackCmd": "cmd", "RunNode": "run", "TrackState": "state", "RunPlant": "ack",
             "NodeStatus": "status"}
    out = []
    if not log.is_file():
        return out
    for ts, _if, fid, data, _fd in cb.read_candump(log):
        try:
            name, sig = codec.decode(fid, data)
        except cb.FrameError:
            continue
        if name in kinds:
            out.append(Ev(int(round(ts * 1e6)), kinds[name], sig["seq"], sig, (fid, data)))
    return out


def first_copies(evs: List[Ev], kinds) -> List[Ev]:
    seen, out = set(), []
    for e in evs:
        if e.kind in kinds and (e.kind, e.seq) not in seen:
            seen.add((e.kind, e.seq))
            out.append(e)
    return out


def safe_commands(evs):
    return [e for e in first_copies(evs, ("cmd",)) if e.f["status"] != 0]


def counters(evs):
    st = [e for e in evs if e.kind == "status"]
    return dict(st[-1].f) if st else {}


def results(evs, K):
    """Per completed iteration, the MSE recomputed from the states in the log (SPEC's sequential
    formula, sil/logs/metrics.py), and whether each equals the MSE the node sent."""
    states: Dict[int, Dict[int, tuple]] = {}
    for e in first_copies(evs, ("state",)):
        states.setdefault(e.f["iteration"], {}).setdefault(e.f["k"], (e.f["y"], e.f["yd"]))
    mse, agrees = [], True
    for e in first_copies(evs, ("run",)):
        if e.f["kind"] != RUN_END_ITERATION:
            continue
        it = states.get(e.f["iteration"], {})
        if not all(k in it for k in range(1, K + 2)):
            agrees = False
            continue
        m, mx = mse_and_max((it[k - 1][1] - it[k][0] for k in range(2, K + 2)), float(K))
        mse.append(m)
        agrees = agrees and m == e.f["mse"] and mx == e.f["max_abs_e"]
    return mse, agrees


def log_complete(evs, plant_evs_keys, K, tail, node_raw=None):
    """The CAN twin of tests/sil/faultlib.assert_log_complete over normalised events; returns
    None when complete, else what is missing."""
    reqs, pos, answered = [], {}, set()
    for i, e in enumerate(evs):
        if e.kind in ("cmd", "run"):
            if e.seq not in pos:
                pos[e.seq] = i
                reqs.append(e)
        elif e.kind in ("state", "ack") and e.seq in pos and pos[e.seq] < i:
            answered.add(e.seq)
    if not reqs:
        return "no request in the node's log"
    seqs = [e.seq for e in reqs]
    for a, b in zip(seqs, seqs[1:]):
        if b != (a + 1) & 0xFFFFFFFF:
            return f"request seqs not consecutive: {a} then {b}"
    need = seqs[:len(seqs) - tail] if tail else seqs
    missing = [s for s in need if s not in answered]
    if missing:
        return f"requests without their answer: {missing[:5]}"
    ks: Dict[int, list] = {}
    for e in reqs:
        if e.kind == "cmd" and e.f["status"] == 0:
            ks.setdefault(e.f["iteration"], []).append(e.f["k"])
    for n, kk in ks.items():
        if kk != list(range(1, len(kk) + 1)) or len(kk) > K:
            return f"iteration {n}: commands k not 1..{len(kk)}"
    if plant_evs_keys is not None:
        node_keys = node_raw if node_raw is not None else {e.key for e in evs}
        node_end = max(e.ts for e in evs)
        lost = [k for ts, k in plant_evs_keys if ts <= node_end and k not in node_keys]
        if lost:
            return f"{len(lost)} frames of the plant's log are not in the node's log"
    return None


def reaction_times(evs, faults, kinds=("drop", "corrupt", "hold")):
    """For each injected answer fault: ms from the fault to the node's next transmission of the
    same request (its re-send). Faults the node did not need to react to (it already had an
    answer to that request, e.g. the dropped copy answered a spurious re-send) are skipped.
    Returns (times, faults without a reaction)."""
    tx: Dict[int, List[int]] = {}
    rx: Dict[int, List[int]] = {}
    for e in evs:
        if e.kind in ("cmd", "run"):
            tx.setdefault(e.seq, []).append(e.ts)
        elif e.kind in ("state", "ack"):
            rx.setdefault(e.seq, []).append(e.ts)
    times, unreacted = [], 0
    for f in faults:
        if f["fault"] not in kinds:
            continue
        t0, s = f["t_us"], f["seq"]
        later = [t for t in tx.get(s, []) if t > t0]
        nxt = later[0] if later else math.inf
        if any(t <= nxt for t in rx.get(s, [])):
            continue  # another copy of the answer served the node: nothing to react to
        if later:
            times.append((nxt - t0) / 1000.0)
        elif s in tx:
            unreacted += 1
    return times, unreacted


def read_faults(path: pathlib.Path):
    if not path.is_file():
        return []
    return [json.loads(ln) for ln in path.read_text().splitlines() if ln.strip()]


# ====================================================================== judging a row
def judge(row: Row, transport: str, d: pathlib.Path, bindir: pathlib.Path, ref: List[float],
          codec=None) -> dict:
    s = SETTINGS[transport]
    exp, _ = experiment(transport)
    K, N = exp["K"], exp["iterations"]
    out = {"fault": row.title, "key": row.key, "transport": transport, "checks": {}, "note": row.note}
    drv_path = d / "drive.json"
    if not drv_path.is_file():
        out.update(holds=False, why="the row did not run (no drive.json)")
        return out
    drv = json.loads(drv_path.read_text())
    ok = {}
    errs = list(drv.get("errors", []))
    # exit code
    got_rc = drv["rcs"].get("node")
    out["exit"] = (row.exit_code, got_rc)
    ok["exit"] = got_rc == row.exit_code
    # events
    if transport == "lcm":
        evs = lcm_events(d / "node.lcmlog", bindir)
    else:
        evs = can_events(d / "node.candump", codec)
    faults = read_faults(d / "faults.jsonl")
    ctr = counters(evs)
    # safe command
    safe = safe_commands(evs)
    node_err = (d / "node.err").read_text(errors="replace") if (d / "node.err").is_file() else ""
    if row.safe is None:
        out["safe"] = ("no", "no" if not safe else f"yes ({STATUS_NAMES.get(safe[0].f['status'])})")
        ok["safe"] = not safe
    elif row.safe == "attempted":
        # after the transport error the node tries the safe command and STOP once each (and
        # its final status): the port reports each refused write on stderr
        refused = node_err.count("Network is down")
        out["safe"] = ("attempted, bus down", f"attempted, {refused} writes refused" if refused >= 2
                       and not safe else ("on the bus" if safe else "not attempted"))
        ok["safe"] = refused >= 2 and not safe
    else:
        want = f"yes ({STATUS_NAMES[row.safe]}, u = 0)"
        g = safe[0] if safe else None
        gtxt = "no" if g is None else f"yes ({STATUS_NAMES.get(g.f['status'])}, u = {g.f['u']:g})"
        out["safe"] = (want, gtxt)
        ok["safe"] = len(safe) == 1 and g.f["status"] == row.safe and g.f["u"] == 0.0
    # time to detect
    det_txt, det_ok = "-", True
    if row.detect == "timeout":
        t0 = drv.get("t_inject_us")
        if t0 and safe:
            ms = (safe[0].ts - t0) / 1000.0
            lo, hi = s["timeout_ms"] - 200, s["timeout_ms"] + s["detect_slack_ms"]
            det_txt = f"{ms:.0f} ms (time-out {s['timeout_ms']})"
            det_ok = lo <= ms <= hi
        else:
            det_txt, det_ok = "no reaction", False
    elif row.detect == "resend":
        times, unreacted = reaction_times(evs, faults)
        if times:
            det_txt = (f"re-send after {statistics.median(times):.0f} ms median, "
                       f"{max(times):.0f} max (n {len(times)}; re-send {s['resend_ms']})")
            # typically one re-send period; always well before the time-out (a loaded machine
            # delays some re-sends, which the protocol tolerates)
            det_ok = (statistics.median(times) <= s["resend_ms"] + s["react_slack_ms"]
                      and max(times) < s["timeout_ms"] / 2 and unreacted == 0)
            if unreacted:
                det_txt += f"; {unreacted} without reaction"
        else:
            det_txt, det_ok = "no fault injected", False
    elif row.detect == "nan":
        nan_states = [e for e in first_copies(evs, ("state",)) if isinstance(e.f["y"], float)
                      and math.isnan(e.f["y"])]
        if nan_states and safe:
            det_txt = f"{(safe[0].ts - nan_states[0].ts) / 1000.0:.2f} ms (NaN in, safe out)"
            det_ok = 0 <= safe[0].ts - nan_states[0].ts <= 1000 * s["react_slack_ms"]
        else:
            det_txt, det_ok = "no reaction", False
    elif row.detect == "exit":
        t0, t1 = drv.get("t_inject_us"), drv.get("t_node_end_us")
        if t0 and t1:
            det_txt = f"{(t1 - t0) / 1000.0:.0f} ms (interface down to exit)"
            det_ok = t1 - t0 <= 1000 * (s["resend_ms"] + s["detect_slack_ms"])
        else:
            det_txt, det_ok = "not injected", False
    elif row.exit_code == 2:
        det_txt = "before the loop"
    else:
        det_txt = "- (ignored at once)"
    out["detect"] = det_txt
    ok["detect"] = det_ok
    # log complete
    if row.log_tail is None:
        log = d / ("node.lcmlog" if transport == "lcm" else "node.candump")
        empty = not log.exists() or log.stat().st_size == 0
        out["log"] = ("no log (nothing ran)", "no log" if empty else f"{log.stat().st_size} bytes")
        ok["log"] = empty
    else:
        why = None
        if transport == "lcm":
            try:
                assert_log_complete(d, bindir, K, unanswered_tail=row.log_tail)
            except AssertionError as exc:
                why = str(exc)
        else:
            plog = d / "plant.candump"
            pk = None
            if plog.is_file():
                pk = [(int(round(ts * 1e6)), (fid, data)) for ts, _i, fid, data, _fd in
                      cb.read_candump(plog)]
            node_raw = {(fid, data) for _ts, _i, fid, data, _fd in
                        cb.read_candump(d / "node.candump")} if (d / "node.candump").is_file() else set()
            why = log_complete(evs, pk, K, row.log_tail, node_raw)
        out["log"] = ("complete", "complete" if why is None else f"no: {why}")
        ok["log"] = why is None
    # results
    if row.results is None:
        out["results"] = ("n/a", "n/a")
    else:
        if transport == "lcm":
            a = track.analyse(d, bindir, K)
            mse, agrees = a["mse"], a["node_mse_agrees"] is not False
        else:
            mse, agrees = results(evs, K)
        n = len(mse)
        same_prefix = mse == ref[:n]
        if row.results == "same":
            want, good = f"same ({N}/{N} bit for bit)", n == N and same_prefix and agrees
        elif row.results == "prefix":
            want = "same up to the fault"
            good = 1 <= n < N and same_prefix and agrees
        else:
            want, good = "differ (undetected)", n == N and not same_prefix
        if n == N and same_prefix:
            got = f"same ({n}/{N} bit for bit)"
        elif same_prefix:
            got = f"same up to the fault ({n}/{N})"
        else:
            diff = sum(1 for a_, b_ in zip(mse, ref) if a_ != b_)
            got = f"differ ({diff} of {n} iterations)"
        if not agrees:
            got += "; node MSE differs from the log"
        out["results"] = (want, got)
        ok["results"] = good
    # counters
    if row.counter is not None:
        if ctr:
            cok, ctxt = row.counter(ctr, faults, transport)
        else:
            cok, ctxt = False, "no node status in the log"
        out["counted"] = ctxt
        ok["counted"] = cok
    else:
        out["counted"] = "-"
    if errs:
        ok["driver"] = False
    out["checks"] = ok
    out["errors"] = errs
    out["holds"] = all(ok.values())
    failed = [k for k, v in ok.items() if not v]
    out["why"] = ("failed: " + ", ".join(failed) + (f" ({'; '.join(errs)})" if errs else "")) if failed else ""
    return out


def assert_log_complete(run_dir, bindir, K, unanswered_tail=0):
    """The node's log holds every message up to the fault: its requests carry consecutive
    sequence numbers; every request except the last `unanswered_tail` has its answer (same seq)
    logged after it; each iteration's commands run k = 1, 2, ... without a gap; and every
    message in the plant's log (as far as the plant wrote it) is in the node's log, byte for
    byte. Returns (requests, answered seqs)."""
    events = decoded(run_dir / "node.lcmlog", bindir)
    reqs, answered, pos = [], set(), {}
    for i, (ch, msg, _) in enumerate(events):
        seq = msg.seq & 0xFFFFFFFF
        if ch in (lcm_bus.CH_RUN_NODE, lcm_bus.CH_TRACK_CMD):
            if seq not in pos:
                pos[seq] = i
                reqs.append((ch, msg))
        elif ch in (lcm_bus.CH_RUN_PLANT, lcm_bus.CH_TRACK_STATE):
            if seq in pos and pos[seq] < i:
                answered.add(seq)
    assert reqs, "no request in the node's log"
    seqs = [m.seq & 0xFFFFFFFF for _, m in reqs]
    for a, b in zip(seqs, seqs[1:]):
        assert b == (a + 1) & 0xFFFFFFFF, f"request seqs not consecutive: {a} then {b}"
    need = seqs[:len(seqs) - unanswered_tail] if unanswered_tail else seqs
    missing = [s for s in need if s not in answered]
    assert not missing, f"requests without their answer in the node's log: {missing[:10]}"
    ks = {}
    for ch, msg in reqs:
        if ch == lcm_bus.CH_TRACK_CMD and msg.status == 0:
            ks.setdefault(msg.iteration, []).append(msg.k)
    for n, kk in ks.items():
        assert kk == list(range(1, len(kk) + 1)), f"iteration {n}: commands k not 1..{len(kk)}"
        assert len(kk) <= K
    plant_log = run_dir / "plant.lcmlog"
    if plant_log.is_file() and plant_log.stat().st_size > 0:
        node_payloads = {(ch, d) for ch, _, d in events}
        node_end = max(ts for _, _, _, ts in decoded(run_dir / "node.lcmlog", bindir, True))
        # what the plant logged while the node ran (not answers to re-sends it found queued
        # after a SIGCONT, when the node had already gone)
        plant_events = [(ch, d) for ch, _, d, ts in decoded(plant_log, bindir, True) if ts <= node_end]
        lost = [e for e in plant_events if e not in node_payloads]
        assert not lost, f"{len(lost)} messages of the plant's log are not in the node's log"
    return reqs, answered
