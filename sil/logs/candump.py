"""Readers of the CAN SIL's candump -L logs (node.candump, plant.candump, bus.candump) as the
messages sil/logs/readers.py reads from LCM logs: the frames of msgs/navctl.dbc are decoded with
cantools' layouts (sil.transport.can_bus.Codec) and the multi-frame planner messages are put
back together, so that each message looks like its LCM type (same attribute names):

    for channel, msg, ts in messages("run/node.candump"):
        ...   # channel: the LCM channel name of the message (NAVCTL_TRACK_STATE, ...)

sil.logs.readers.read_track_log / read_plan_log accept a .candump path and give the same arrays as
for an LCM log. Frames that fail their checks (length, CRC, range) are skipped, as the node
skips them; incomplete planner states (a lost PlanSources frame) are left out, as the node
leaves them out.
"""
from __future__ import annotations

from types import SimpleNamespace
from typing import Iterable, Iterator, Optional, Tuple

from sil.transport import can_bus as cb

CH_RUN_NODE, CH_RUN_PLANT = "NAVCTL_RUN_NODE", "NAVCTL_RUN_PLANT"
CH_TRACK_CMD, CH_TRACK_STATE = "NAVCTL_TRACK_CMD", "NAVCTL_TRACK_STATE"
CH_NODE_STATUS = "NAVCTL_NODE_STATUS"
CH_TRACK_CMD_M, CH_TRACK_STATE_M = "NAVCTL_TRACK_CMD_M", "NAVCTL_TRACK_STATE_M"
CH_PLAN_CMD, CH_PLAN_STATE, CH_PLAN_RESULT = "NAVCTL_PLAN_CMD", "NAVCTL_PLAN_STATE", "NAVCTL_PLAN_RESULT"
CH_NAV_CMD, CH_NAV_STATE, CH_NAV_LAP = "NAVCTL_NAV_CMD", "NAVCTL_NAV_STATE", "NAVCTL_NAV_LAP"
SOURCE_CAPACITY = 256
VT_STEPS_PER_FRAME = 13


def is_candump(path) -> bool:
    """True for a candump log (by its name: *.candump or *.log from candump)."""
    return str(path).endswith(".candump")


def _run(s) -> SimpleNamespace:
    return SimpleNamespace(seq=s["seq"], t_us=s["t_us"], kind=s["kind"],
                           config_hash=s["config_hash"], iteration=s["iteration"], K=s["K"],
                           code=s["code"], mse=s["mse"], max_abs_e=s["max_abs_e"])


def messages(path, codec: Optional[cb.Codec] = None,
             channels: Optional[Iterable[str]] = None) -> Iterator[Tuple[str, object, float]]:
    """(LCM channel name, message, timestamp) of every complete message of a candump log in
    order (re-sends and repeated answers included, as in an LCM log)."""
    codec = codec or cb.Codec()
    want = set(channels) if channels is not None else None
    state = None        # [msg, missing frame indices]
    cmd = None          # a PlanCmd waiting for its PlanVt
    result = None       # [msg, frames still expected or None]
    nav_ref = None      # the NavRef of the NavCmd that follows it
    nav_lap = None      # a NavLap waiting for its NavLapMax

    def out(ch, msg, ts):
        return (ch, msg, ts) if want is None or ch in want else None

    pending = []
    for ts, _if, fid, data, _fd in cb.read_messages(path):
        try:
            name, s = codec.decode(fid, data)
        except cb.FrameError:
            continue
        if cmd is not None and not (name == "PlanVt" and s["seq"] == cmd[0].seq):
            pending.append(out(CH_PLAN_CMD, cmd[0], cmd[1]))
            cmd = None
        if name == "TrackState":
            pending.append(out(CH_TRACK_STATE, SimpleNamespace(
                seq=s["seq"], t_us=s["t_us"], iteration=s["iteration"], k=s["k"], y=s["y"],
                yd=s["yd"]), ts))
        elif name == "TrackCmd":
            pending.append(out(CH_TRACK_CMD, SimpleNamespace(
                seq=s["seq"], t_us=s["t_us"], iteration=s["iteration"], k=s["k"], u=s["u"],
                status=s["status"]), ts))
        elif name == "TrackStateM":  # m = 2 on CAN FD
            pending.append(out(CH_TRACK_STATE_M, SimpleNamespace(
                seq=s["seq"], t_us=s["t_us"], iteration=s["iteration"], k=s["k"], m=s["m"],
                y=(s["y_1"], s["y_2"]), yd=(s["yd_1"], s["yd_2"])), ts))
        elif name == "TrackCmdM":
            pending.append(out(CH_TRACK_CMD_M, SimpleNamespace(
                seq=s["seq"], t_us=s["t_us"], iteration=s["iteration"], k=s["k"], m=s["m"],
                u=tuple(s[f"u_{i}"] for i in range(1, s["m"] + 1)), status=s["status"]), ts))
        elif name in ("RunNode", "RunPlant"):
            pending.append(out(CH_RUN_NODE if name == "RunNode" else CH_RUN_PLANT, _run(s), ts))
        elif name == "NodeStatus":
            st = SimpleNamespace(**{k: s[k] for k in (
                "seq", "t_us", "iteration", "k", "exit_code", "rx", "tx", "resends", "duplicates",
                "stale", "unexpected", "malformed", "timeouts")})
            st.state = s["phase"]
            pending.append(out(CH_NODE_STATUS, st, ts))
        elif name == "NavRef":
            nav_ref = s
        elif name == "NavCmd":
            ref = ([nav_ref["ref_x"], nav_ref["ref_y"]] if nav_ref is not None and
                   nav_ref["seq"] == s["seq"] else [0.0, 0.0])
            nav_ref = None
            pending.append(out(CH_NAV_CMD, SimpleNamespace(
                seq=s["seq"], t_us=s["t_us"], lap=s["lap"], k=s["k"], u=[s["u_x"], s["u_y"]],
                setpoint=[s["sp_x"], s["sp_y"]], ref=ref, status=s["status"],
                saturated=s["saturated"]), ts))
        elif name == "NavState":
            pending.append(out(CH_NAV_STATE, SimpleNamespace(
                seq=s["seq"], t_us=s["t_us"], lap=s["lap"], k=s["k"], position=[s["x"], s["y"]],
                clearance=s["clearance"], collision=s["collision"]), ts))
        elif name == "NavLap":
            nav_lap = (SimpleNamespace(
                seq=s["seq"], t_us=s["t_us"], lap=s["lap"], K=s["K"], steps=s["steps"],
                status=s["status"], mse=[s["mse_x"], s["mse_y"]], max_abs_e=[0.0, 0.0],
                min_clearance=s["min_clearance"], saturated_steps=s["saturated_steps"]), ts)
        elif name == "NavLapMax":
            if nav_lap is not None and nav_lap[0].seq == s["seq"]:
                nav_lap[0].max_abs_e = [s["max_abs_e_x"], s["max_abs_e_y"]]
                pending.append(out(CH_NAV_LAP, nav_lap[0], nav_lap[1]))
            nav_lap = None
        elif name == "PlanState":
            n = min(s["n_sources"], SOURCE_CAPACITY)
            msg = SimpleNamespace(seq=s["seq"], t_us=s["t_us"], j=s["j"], dim=s["dim"],
                                  position=[s["x"], s["y"], s["z"]], clearance=s["clearance"],
                                  goal_clearance=s["goal_clearance"], collision=s["collision"],
                                  n_sources=s["n_sources"], sources=[[0.0] * 3 for _ in range(n)])
            missing = set(range((n + 1) // 2))
            state = [msg, missing]
            if not missing:
                pending.append(out(CH_PLAN_STATE, msg, ts))
                state = None
        elif name == "PlanSources":
            if state is not None and s["seq"] == state[0].seq and s["index"] in state[1]:
                i = 2 * s["index"]
                state[0].sources[i] = [s["s0_x"], s["s0_y"], s["s0_z"]]
                if s["count"] == 2 and i + 1 < len(state[0].sources):
                    state[0].sources[i + 1] = [s["s1_x"], s["s1_y"], s["s1_z"]]
                state[1].discard(s["index"])
                if not state[1]:
                    pending.append(out(CH_PLAN_STATE, state[0], ts))
                    state = None
        elif name == "PlanCmd":
            cmd = (SimpleNamespace(seq=s["seq"], t_us=s["t_us"], j=s["j"], dim=s["dim"],
                                   next=[s["next_x"], s["next_y"], s["next_z"]],
                                   status=s["status"], vt_active=s["vt_active"],
                                   vt_created=s["vt_created"], vt=[0.0, 0.0, 0.0]), ts)
            if not s["vt_active"]:
                pending.append(out(CH_PLAN_CMD, cmd[0], ts))
                cmd = None
        elif name == "PlanVt":
            if cmd is not None:
                cmd[0].vt = [s["vt_x"], s["vt_y"], s["vt_z"]]
                pending.append(out(CH_PLAN_CMD, cmd[0], cmd[1]))
                cmd = None
        elif name == "PlanResult":
            msg = SimpleNamespace(seq=s["seq"], t_us=s["t_us"], exit_code=s["exit_code"],
                                  status=s["status"], iterations=s["iterations"],
                                  n_points=s["n_points"], length=s["length"],
                                  min_dist=s["min_dist"], turn_deg=s["turn_deg"], Q=s["Q"],
                                  planner_error=0, turns=0, turns_by_deg=[0] * 5, n_vt=0,
                                  n_vt_stored=0, vt_steps=[], collisions=0, first_collision_j=-1)
            result = [msg, None, ts]
        elif name == "PlanResultCounts" and result is not None and s["seq"] == result[0].seq:
            r = result[0]
            r.turns = s["turns"]
            r.turns_by_deg = [s[f"turns_{d}"] for d in (5, 10, 20, 30, 45)]
            for k in ("n_vt", "n_vt_stored", "collisions", "first_collision_j", "planner_error"):
                setattr(r, k, s[k])
            r.vt_steps = [0] * max(0, r.n_vt_stored)
            result[1] = set(range((max(0, r.n_vt_stored) + VT_STEPS_PER_FRAME - 1) // VT_STEPS_PER_FRAME))
            if not result[1]:
                pending.append(out(CH_PLAN_RESULT, r, result[2]))
                result = None
        elif name == "PlanVtSteps" and result is not None and result[1] is not None \
                and s["seq"] == result[0].seq and s["index"] in result[1]:
            r = result[0]
            for i in range(s["count"]):
                k = VT_STEPS_PER_FRAME * s["index"] + i
                if k < len(r.vt_steps):
                    r.vt_steps[k] = s[f"step{i}"]
            result[1].discard(s["index"])
            if not result[1]:
                pending.append(out(CH_PLAN_RESULT, r, result[2]))
                result = None
        for item in pending:
            if item is not None:
                yield item
        pending.clear()
    if cmd is not None:
        item = out(CH_PLAN_CMD, cmd[0], cmd[1])
        if item is not None:
            yield item


def frame_counts(path) -> dict:
    """Frames per navctl frame name in a candump log (all of them, failed checks included
    under '_rejected'), and '_total'; the classic profile's parts counted as the messages they
    make up."""
    codec = cb.Codec()
    counts = {"_total": 0, "_rejected": 0}
    for _ts, _if, fid, data, _fd in cb.read_messages(path):
        counts["_total"] += 1
        try:
            name, _ = codec.decode(fid, data)
        except cb.FrameError:
            counts["_rejected"] += 1
            continue
        counts[name] = counts.get(name, 0) + 1
    return counts


__all__ = ["messages", "is_candump", "frame_counts"]
