"""Readers of the SIL's LCM event logs (node.lcmlog, plant.lcmlog) into numpy arrays, with the
generated LCM types (sil.transport.lcm_bus.types).

    p = read_plan_log("run/node.lcmlog", goal=[10, 10])
    p["path"]          # (N, dim) float array: start, one point per move, the goal when reached
    p["clearance"]     # (N,) world clearances of those points (from the plant's states)
    p["commands"]      # dict of arrays: seq, j, next (M, dim), status, vt_active, vt_created, vt
    p["vt_positions"]  # (V, dim) the virtual targets where they were created; p["vt_steps"] their j
    p["result"]        # the node's planner_result_t as a dict (None if the log has none)
    t = read_track_log("run/node.lcmlog")
    t[n]["y"], t[n]["yd"], t[n]["u"]   # iteration n: y[1..K+1], yd[1..K+1] (yd[k] is the
                                        # reference sent with y[k-1]; yd[1] = nan), u[1..K]

A candump log of a CAN run (node.candump, bus.candump; sil/logs/candump.py) is read the same way.
Each request and each answer counts once (the first copy by sequence number: re-sends and
duplicate answers carry the same bytes); payloads whose size is not the type's are skipped
(the node judges them malformed and ignores them too).
"""
from __future__ import annotations

import math
import pathlib
from typing import Dict, Iterable, Iterator, Optional, Tuple

import numpy as np

from sil.logs import candump
from sil.plants.robot import CH_PLAN_CMD, CH_PLAN_RESULT, CH_PLAN_STATE
from sil.transport import lcm_bus, lcm_codec

PLAN_STATUS = {1: "reached", 2: "stuck", 3: "max_steps"}


def events(path, channels: Optional[Iterable[str]] = None) -> Iterator[Tuple[str, bytes, int]]:
    """(channel, payload, timestamp_us) of every event of an LCM log in order (optionally only
    those on `channels`; LCM_SELF_TEST and other channels are then left out). A candump log
    (*.candump, sil/logs/candump.py) gives one event per complete message, with an empty payload."""
    if candump.is_candump(path):
        for ch, _msg, ts in candump.messages(path, channels=channels):
            yield ch, b"", int(ts * 1e6)
        return
    yield from lcm_bus.read_log(path, set(channels) if channels is not None else None)


def decoded(log, bindir, with_ts=False):
    """(channel, message, payload) of every well-formed event of a node or plant log, in order
    (with_ts: and the event's timestamp, microseconds of the wall clock)."""
    m = lcm_bus.types(bindir)
    dec = {lcm_bus.CH_RUN_NODE: m.run_control_t, lcm_bus.CH_RUN_PLANT: m.run_control_t,
           lcm_bus.CH_TRACK_CMD: m.tracker_command_t, lcm_bus.CH_TRACK_STATE: m.tracker_state_t,
           lcm_bus.CH_NODE_STATUS: m.node_status_t,
           lcm_bus.CH_TRACK_CMD_M: m.tracker_command_m_t, lcm_bus.CH_TRACK_STATE_M: m.tracker_state_m_t}
    out = []
    events = lcm_bus.read_log(log)
    while True:
        try:
            ch, data, ts = next(events)
        except StopIteration:
            break
        except Exception:  # noqa: BLE001 - a log cut short by SIGKILL: keep what was written
            break
        t = dec.get(ch)
        if t is None or len(data) != len(t().encode()):
            continue
        try:
            msg = t.decode(data)
        except Exception:  # noqa: BLE001 - malformed (counted by the node)
            continue
        out.append((ch, msg, bytes(data), ts) if with_ts else (ch, msg, bytes(data)))
    return out


def _sizes(m) -> Dict[str, int]:
    return {lcm_bus.CH_RUN_NODE: len(m.run_control_t().encode()),
            lcm_bus.CH_RUN_PLANT: len(m.run_control_t().encode()),
            lcm_bus.CH_TRACK_STATE: len(m.tracker_state_t().encode()),
            lcm_bus.CH_TRACK_CMD: len(m.tracker_command_t().encode()),
            lcm_bus.CH_NODE_STATUS: len(m.node_status_t().encode()),
            lcm_bus.CH_TRACK_STATE_M: len(m.tracker_state_m_t().encode()),
            lcm_bus.CH_TRACK_CMD_M: len(m.tracker_command_m_t().encode()),
            CH_PLAN_STATE: len(m.planner_state_t().encode()),
            CH_PLAN_CMD: len(m.planner_command_t().encode()),
            CH_PLAN_RESULT: len(m.planner_result_t().encode())}


def _decoded(path, m, channels) -> Iterator[Tuple[str, object, bool]]:
    """(channel, message, first) for every well-sized, decodable event on channels; first is
    False for a repeated (channel, seq) (a re-send or a duplicate answer)."""
    if candump.is_candump(path):
        seen_c = set()
        for ch, msg, _ts in candump.messages(path, channels=channels):
            key = (ch, msg.seq)
            yield ch, msg, key not in seen_c
            seen_c.add(key)
        return
    size = _sizes(m)
    types = {lcm_bus.CH_RUN_NODE: m.run_control_t, lcm_bus.CH_RUN_PLANT: m.run_control_t,
             lcm_bus.CH_TRACK_STATE: m.tracker_state_t, lcm_bus.CH_TRACK_CMD: m.tracker_command_t,
             lcm_bus.CH_NODE_STATUS: m.node_status_t, CH_PLAN_STATE: m.planner_state_t,
             CH_PLAN_CMD: m.planner_command_t, CH_PLAN_RESULT: m.planner_result_t,
             lcm_bus.CH_TRACK_STATE_M: m.tracker_state_m_t,
             lcm_bus.CH_TRACK_CMD_M: m.tracker_command_m_t}
    decoders = {ch: lcm_codec.decoder(t) for ch, t in types.items()}  # lcm-gen's values, faster
    seen = set()
    for ch, data, _ in events(path, channels):
        if len(data) != size.get(ch, -1):
            continue
        try:
            msg = decoders[ch](data)
        except Exception:  # noqa: BLE001 - malformed (the node counts and ignores it)
            continue
        key = (ch, msg.seq)
        first = key not in seen
        seen.add(key)
        yield ch, msg, first


def _counters(st) -> dict:
    return {k: getattr(st, k) for k in ("rx", "tx", "resends", "duplicates", "stale",
                                         "unexpected", "malformed", "timeouts")}


def result_dict(r) -> dict:
    """A planner_result_t as a dict with navctl-plan's JSON names (+ exit_code, collisions)."""
    n = max(0, min(r.n_vt_stored, len(r.vt_steps)))
    return {"status": PLAN_STATUS.get(r.status, "unfinished"), "exit_code": r.exit_code,
            "planner_error": r.planner_error, "iterations": r.iterations,
            "n_points": r.n_points, "length": r.length, "min_dist": r.min_dist,
            "turn_deg": r.turn_deg, "turns": r.turns,
            "turns_by_deg": {k: v for k, v in zip(("5", "10", "20", "30", "45"), r.turns_by_deg)},
            "Q": r.Q, "n_vt": r.n_vt, "vt_steps": list(r.vt_steps[:n]),
            "collisions": r.collisions, "first_collision_j": r.first_collision_j}


def read_plan_log(path, bin_dir=None, goal=None) -> dict:
    """The planner run recorded in a node's (or the plant's) log; see the module text. goal:
    the task's goal, appended to the path (with the first state's goal clearance) when the plan
    reached it; without it the path ends at the last position."""
    m = lcm_bus.types(pathlib.Path(bin_dir) if bin_dir else None)
    R = m.run_control_t
    C = m.planner_command_t
    begin_seqs, moving_seqs = set(), set()
    states = {}          # seq -> first state answering it
    order = []           # request seqs in order: ("begin"|"move", seq)
    cmds = []
    res = {"result": None, "counters": None, "config_hash": None, "status": None,
           "messages": {"received": 0, "sent": 0}, "safe_commands": []}
    for ch, data, _ in events(path):
        if ch in (CH_PLAN_STATE, lcm_bus.CH_RUN_PLANT):
            res["messages"]["received"] += 1
        elif ch in (CH_PLAN_CMD, lcm_bus.CH_RUN_NODE, lcm_bus.CH_NODE_STATUS, CH_PLAN_RESULT):
            res["messages"]["sent"] += 1
    chans = (lcm_bus.CH_RUN_NODE, CH_PLAN_CMD, CH_PLAN_STATE, CH_PLAN_RESULT, lcm_bus.CH_NODE_STATUS)
    for ch, msg, first in _decoded(path, m, chans):
        if ch == lcm_bus.CH_NODE_STATUS:
            res["counters"] = _counters(msg)
            continue
        if ch == CH_PLAN_RESULT:
            res["result"] = result_dict(msg)
            continue
        if not first:
            continue
        seq = msg.seq & 0xFFFFFFFF
        if ch == lcm_bus.CH_RUN_NODE:
            if msg.kind == R.START:
                res["config_hash"] = f"{msg.config_hash & 0xFFFFFFFFFFFFFFFF:016x}"
            elif msg.kind == R.BEGIN_ITERATION:
                begin_seqs.add(seq)
                order.append(("begin", seq))
        elif ch == CH_PLAN_CMD:
            cmds.append(msg)
            if msg.status == C.STATUS_MOVING:
                moving_seqs.add(seq)
                order.append(("move", seq))
            elif msg.status in PLAN_STATUS:
                res["status"] = PLAN_STATUS[msg.status]
            else:
                res["safe_commands"].append({"j": msg.j, "status": msg.status,
                                             "next": list(msg.next)})
        elif ch == CH_PLAN_STATE:
            states.setdefault(seq, msg)
    dim = 2
    for s in states.values():
        dim = s.dim
        break
    if cmds:
        dim = cmds[0].dim
    pts, clear = [], []
    goal_clear = None
    path_states = []
    for kind, seq in order:
        s = states.get(seq)
        if s is None:
            continue  # the request was never answered (plant lost)
        if kind == "begin":
            pts, clear, path_states = [], [], []  # a plan starts at the BEGIN answer
            goal_clear = s.goal_clearance
        pts.append(list(s.position[:dim]))
        clear.append(s.clearance)
        path_states.append(s)
    if res["status"] == "reached" and goal is not None:
        pts.append([float(v) for v in goal[:dim]])
        clear.append(goal_clear if goal_clear is not None else math.nan)
    res["dim"] = dim
    res["path"] = np.array(pts, dtype=float).reshape(-1, dim)
    res["clearance"] = np.array(clear, dtype=float)
    res["path_list"] = pts
    res["clearance_list"] = clear
    res["goal_clearance"] = goal_clear
    res["collision"] = np.array([bool(s.collision) for s in path_states], dtype=bool)
    res["n_sources"] = np.array([s.n_sources for s in path_states], dtype=int)
    res["commands"] = {
        "seq": np.array([c.seq & 0xFFFFFFFF for c in cmds], dtype=np.int64),
        "j": np.array([c.j for c in cmds], dtype=np.int64),
        "next": np.array([list(c.next[:dim]) for c in cmds], dtype=float).reshape(-1, dim),
        "status": np.array([c.status for c in cmds], dtype=int),
        "vt_active": np.array([bool(c.vt_active) for c in cmds], dtype=bool),
        "vt_created": np.array([bool(c.vt_created) for c in cmds], dtype=bool),
        "vt": np.array([list(c.vt[:dim]) for c in cmds], dtype=float).reshape(-1, dim),
    }
    created = [c for c in cmds if c.vt_created]
    res["vt_positions"] = np.array([list(c.vt[:dim]) for c in created], dtype=float).reshape(-1, dim)
    res["vt_steps"] = [c.j for c in created]
    res["iterations"] = max([c.j for c in cmds], default=0)
    return res


def read_track_log(path, bin_dir=None) -> Dict[int, Dict[str, np.ndarray]]:
    """Per iteration n of a tracking run: {"y": y[1..K+1], "yd": the reference yd[k] for each
    y[k] (yd[1] = nan: the first state carries yd[2]), "yd_next": yd[k+1] as sent with y[k],
    "u": u[1..K]} from a node's log (first copy of each state and command). A run of the MFAC
    family's MIMO form (the m-channel messages, m >= 2) gives every array one column per
    channel (shape (K+1, m) and (K, m))."""
    m = lcm_bus.types(pathlib.Path(bin_dir) if bin_dir else None)
    ys: Dict[int, Dict[int, Tuple[float, float]]] = {}
    us: Dict[int, Dict[int, float]] = {}
    chans = (lcm_bus.CH_TRACK_STATE, lcm_bus.CH_TRACK_CMD, lcm_bus.CH_TRACK_STATE_M,
             lcm_bus.CH_TRACK_CMD_M)
    mch = None  # channels of the m-channel messages
    for ch, msg, first in _decoded(path, m, chans):
        if not first:
            continue
        if ch == lcm_bus.CH_TRACK_STATE:
            ys.setdefault(msg.iteration, {}).setdefault(msg.k, (msg.y, msg.yd))
        elif ch == lcm_bus.CH_TRACK_STATE_M:
            mch = mch or msg.m
            if msg.m == mch:
                ys.setdefault(msg.iteration, {}).setdefault(msg.k, (tuple(msg.y[:mch]),
                                                                    tuple(msg.yd[:mch])))
        elif msg.status == 0:
            u = tuple(msg.u[:msg.m]) if ch == lcm_bus.CH_TRACK_CMD_M else msg.u
            us.setdefault(msg.iteration, {}).setdefault(msg.k, u)
    out = {}
    for n in sorted(ys):
        ks = sorted(ys[n])
        y = np.array([ys[n][k][0] for k in ks])
        yd_next = np.array([ys[n][k][1] for k in ks])
        nan_row = [[math.nan] * yd_next.shape[1]] if yd_next.ndim == 2 else [math.nan]
        yd = np.concatenate((nan_row, yd_next[:-1])) if len(ks) else yd_next
        uk = sorted(us.get(n, {}))
        out[n] = {"k": np.array(ks), "y": y, "yd": yd, "yd_next": yd_next,
                  "u": np.array([us[n][k] for k in uk])}
    return out
