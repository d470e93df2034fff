"""The CAN FD codec of the lockstep plant server (sil/plants/server.py): requests from their
frames (msgs/navctl.dbc through sil.transport.can_bus.Codec: CRC and range checked), states as
frames. PROFILES: per physics, the frames it only counts (under one counter); a new physics
over CAN adds its profile, its request ids (IN) and, for a multi-frame state, an encoder."""
from sil.plants.server import SOURCE_CAPACITY
from sil.transport import can_bus as cb

ID_PLAN_CMD, ID_PLAN_STATE, ID_PLAN_SOURCES, ID_PLAN_VT = 0x102, 0x103, 0x104, 0x105
ID_PLAN_RESULT, ID_PLAN_RESULT_COUNTS, ID_PLAN_VT_STEPS = 0x121, 0x122, 0x123
ID_NAV_CMD, ID_NAV_STATE, ID_NAV_REF, ID_NAV_LAP, ID_NAV_LAP_MAX = 0x106, 0x107, 0x108, 0x124, 0x125


class CanCodec:
    """The CAN FD transport (msgs/navctl.dbc through sil.transport.can_bus.Codec): requests
    from their frames (CRC and range checked), states as frames. PROFILES: per physics, the
    frames it answers and the frames it only counts (under one counter)."""

    suffix = " (CAN)"
    PROFILES = {
        "tracking": dict(info=(cb.ID_NODE_STATUS,), info_key="status"),
        "robot": dict(info=(ID_PLAN_VT, cb.ID_NODE_STATUS, ID_PLAN_RESULT, ID_PLAN_RESULT_COUNTS,
                            ID_PLAN_VT_STEPS), info_key="info"),
        "mecanum": dict(info=(ID_PLAN_VT, cb.ID_NODE_STATUS, ID_PLAN_RESULT, ID_PLAN_RESULT_COUNTS,
                              ID_PLAN_VT_STEPS, ID_NAV_REF, ID_NAV_LAP, ID_NAV_LAP_MAX),
                        info_key="info"),
    }
    IN = {"RunNode": cb.ID_RUN_NODE, "TrackCmd": cb.ID_TRACK_CMD, "PlanCmd": ID_PLAN_CMD,
          "NavCmd": ID_NAV_CMD, "TrackCmdM": cb.ID_TRACK_CMD_M}

    def __init__(self, bus, codec: cb.Codec):
        self.bus, self.codec = bus, codec

    def extra_counts(self, physics) -> dict:
        self.profile = self.PROFILES[physics.profile]
        return dict(crc_errors=0, unknown_id=0, **{self.profile["info_key"]: 0})

    def attach(self, server) -> None:
        self.server, self.counts = server, server.counts
        self.answered = {self.IN[n] for n in ("RunNode",) + tuple(server.physics.requests)}
        self.info = set(self.profile["info"])
        self.info_key = self.profile["info_key"]
        self.known = self.answered | self.info

    def on_frame(self, frame_id: int, data: bytes) -> None:
        counts = self.counts
        if frame_id not in self.known:
            counts["unknown_id"] += 1
            return
        counts["rx"] += 1
        try:
            name, f = self.codec.decode(frame_id, data)
        except cb.FrameError as exc:
            counts["crc_errors" if exc.reason == "crc" else "malformed"] += 1
            return
        if frame_id in self.info:
            counts[self.info_key] += 1
            return
        if name == "PlanCmd":
            if f["status"] > 6:
                counts["malformed"] += 1
                return
            f["next"] = [f["next_x"], f["next_y"], f["next_z"]]
        elif name == "NavCmd":
            f["setpoint"] = [f["sp_x"], f["sp_y"]]
        elif name == "TrackCmdM":
            f["u"] = [f["u_1"], f["u_2"], f["u_3"], f["u_4"]]
        self.server.request(name, f)

    def transmit(self, frame_id, data) -> None:
        self.bus.send(frame_id, data)

    def encode(self, name: str, f: dict) -> list:
        if name == "PlanState":
            return self.plan_state_frames(f)
        if name == "NavState":  # the physics gives the position as a list, the frame x and y
            p = f["position"]
            return [self.codec.encode("NavState", dict(
                seq=f["seq"], lap=f["lap"], k=f["k"], collision=1 if f["clearance"] < 0 else 0,
                t_us=f["t_us"], x=p[0], y=p[1], clearance=f["clearance"]))]
        if name == "TrackStateM":  # the m = 2 channels as y_1, y_2, yd_1, yd_2
            return [self.codec.encode(name, dict(
                seq=f["seq"], iteration=f["iteration"], k=f["k"], m=f["m"], t_us=f["t_us"],
                y_1=f["y"][0], y_2=f["y"][1], yd_1=f["yd"][0], yd_2=f["yd"][1]))]
        return [self.codec.encode(name, f)]

    def plan_state_frames(self, f: dict) -> list:
        """One PlanState frame, then ceil(min(n_sources, 256) / 2) numbered PlanSources."""
        seq, p, src = f["seq"], f["position"], f["sources"]
        out = [self.codec.encode("PlanState", dict(
            seq=seq, j=f["j"], t_us=f["t_us"], x=p[0], y=p[1], z=p[2], clearance=f["clearance"],
            goal_clearance=f["goal_clearance"], n_sources=len(src), dim=f["dim"],
            collision=1 if f["clearance"] < 0 else 0))]
        carried = src[:SOURCE_CAPACITY]
        for k in range(0, len(carried), 2):
            pair = carried[k:k + 2]
            g = dict(seq=seq, index=k // 2, count=len(pair), s0_x=pair[0][0], s0_y=pair[0][1],
                     s0_z=pair[0][2])
            if len(pair) == 2:
                g.update(s1_x=pair[1][0], s1_y=pair[1][1], s1_z=pair[1][2])
            out.append(self.codec.encode("PlanSources", g))
        return out
