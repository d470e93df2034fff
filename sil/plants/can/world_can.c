/*
 * world_can.c - the C twins of the robot plant (navctl-robot-plant-can) and of the mecanum
 * plant (navctl-mecanum-plant-can) as CAN FD processes on a SocketCAN interface: the lockstep
 * core (sil/plants/lockstep/plant_server.h) with the CAN codec of the Python plants'
 * sil/plants/can_codec.py (msgs/navctl.dbc: RunNode, PlanCmd, NavCmd answered; the frames
 * the plant only counts: PlanVt, NodeStatus, PlanResult, PlanResultCounts, PlanVtSteps, and
 * for the mecanum plant NavRef, NavLap, NavLapMax, under "info"; length, CRC and range checked;
 * replies: RunPlant, PlanState + its numbered PlanSources, NavState) over the SocketCAN port
 * (firmware/ports/linux/can, role plant) and the frame layer. Never the firmware's loop or core.
 */
#include "world_can.h"

#include <inttypes.h>
#include <linux/can.h>
#include <stdio.h>
#include <string.h>

#include "can_frames.h"
#include "can_nav_frames.h"
#include "can_plan_frames.h"
#include "can_port.h"
#include "can_seg.h"
#include "navctl_can.h"

typedef struct {
    const char *prog;
    can_port_t port;
    world_plant_t w;
    uint32_t crc_errors, unknown_id, info;
} can_proc_t;

static can_proc_t g;

static int send_frame(uint32_t id, const uint8_t *buf)
{
    return can_port_send_frame(&g.port, id, buf, CAN_FRAME_PAYLOAD) == 0 ? 1 : -1;
}

/* plant_send_fn: every frame of the reply; the number sent. */
static int send_reply(void *tx, const node_msg_t *m)
{
    (void)tx;
    uint8_t buf[CAN_FRAME_PAYLOAD];
    uint32_t id = 0u;
    can_frames_status_t st = CAN_FRAMES_E_KIND;
    if (m->kind == NODE_MSG_RUN) {
        st = can_frames_encode(CAN_ROLE_PLANT, m, &id, buf);
    } else if (m->kind == NODE_MSG_NAV_STATE) {
        st = can_nav_frames_state_encode(&m->u.nav_state, &id, buf);
    } else if (m->kind == NODE_MSG_PLAN_STATE) {
        const uint32_t n = can_plan_frames_state_count(m->u.plan_state);
        for (uint32_t i = 0; i < n; i++) {
            st = can_plan_frames_state_encode(m->u.plan_state, i, &id, buf);
            if (st != CAN_FRAMES_OK) break;
            if (send_frame(id, buf) < 0) return -1;
        }
        if (st == CAN_FRAMES_OK) return (int)n;
    }
    if (st != CAN_FRAMES_OK) {
        fprintf(stderr, "%s: encoding a frame failed: %s\n", g.prog, can_frames_status_str(st));
        return -1;
    }
    return send_frame(id, buf);
}

static bool is_info(uint32_t id)
{
    switch (id) {
    case CAN_ID_PLAN_VT: case CAN_ID_NODE_STATUS: case CAN_ID_PLAN_RESULT:
    case CAN_ID_PLAN_RESULT_COUNTS: case CAN_ID_PLAN_VT_STEPS:
        return true;
    case CAN_ID_NAV_REF: case CAN_ID_NAV_LAP: case CAN_ID_NAV_LAP_MAX:
        return g.w.kind == WORLD_MECANUM;
    default:
        return false;
    }
}

/* One frame of the navctl block: as CanCodec.on_frame (unknown ids counted apart; rx, then
 * CRC / length / range errors; the counted-only frames; the requests served). */
static void on_frame(uint32_t id, const uint8_t *data, size_t len)
{
    plant_server_t *s = &g.w.server;
    const bool mec = g.w.kind == WORLD_MECANUM;
    if (!(id == CAN_ID_RUN_NODE || id == CAN_ID_PLAN_CMD || (mec && id == CAN_ID_NAV_CMD) || is_info(id))) {
        g.unknown_id += 1u;
        return;
    }
    s->counts.rx += 1u;
    if (len != CAN_FRAME_PAYLOAD) { s->counts.malformed += 1u; return; }
    if (!can_frames_crc_ok(data)) { g.crc_errors += 1u; return; }
    node_msg_t in;
    memset(&in, 0, sizeof in);
    if (id == CAN_ID_RUN_NODE || id == CAN_ID_NODE_STATUS) {
        if (can_frames_decode(id, data, len, &in) != CAN_FRAMES_OK) { s->counts.malformed += 1u; return; }
        if (id == CAN_ID_NODE_STATUS) { g.info += 1u; return; }
    } else if (is_info(id)) {
        g.info += 1u;
        return;
    } else if (id == CAN_ID_PLAN_CMD) {
        struct navctl_can_plan_cmd_t f;
        if (navctl_can_plan_cmd_unpack(&f, data, len) != 0 || f.status > 6u) { s->counts.malformed += 1u; return; }
        in.kind = NODE_MSG_PLAN_CMD;
        in.u.plan_cmd.seq = f.seq;
        in.u.plan_cmd.t_us = f.t_us;
        in.u.plan_cmd.j = f.j;
        in.u.plan_cmd.dim = f.dim;
        in.u.plan_cmd.next[0] = (navctl_real_t)f.next_x;
        in.u.plan_cmd.next[1] = (navctl_real_t)f.next_y;
        in.u.plan_cmd.next[2] = (navctl_real_t)f.next_z;
        in.u.plan_cmd.status = (node_plan_cmd_status_t)f.status;
    } else { /* CAN_ID_NAV_CMD */
        struct navctl_can_nav_cmd_t f;
        if (navctl_can_nav_cmd_unpack(&f, data, len) != 0 || f.status > 4u || f.saturated > 3u) {
            s->counts.malformed += 1u;
            return;
        }
        in.kind = NODE_MSG_NAV_CMD;
        in.u.nav_cmd.seq = f.seq;
        in.u.nav_cmd.t_us = f.t_us;
        in.u.nav_cmd.lap = f.lap;
        in.u.nav_cmd.k = f.k;
        in.u.nav_cmd.u[0] = (navctl_real_t)f.u_x;
        in.u.nav_cmd.u[1] = (navctl_real_t)f.u_y;
        in.u.nav_cmd.setpoint[0] = (navctl_real_t)f.sp_x;
        in.u.nav_cmd.setpoint[1] = (navctl_real_t)f.sp_y;
        in.u.nav_cmd.status = (node_nav_cmd_status_t)f.status;
        in.u.nav_cmd.saturated = f.saturated;
    }
    plant_server_request(s, &in);
}

int world_can_main(int argc, char **argv, world_kind_t kind, const char *prog)
{
    world_cli_t o;
    g.prog = prog;
    const int pr = world_cli_parse(&o, kind, true, prog, argc, argv);
    if (pr != 0) return pr == 1 ? 0 : 2;
    if (!world_plant_setup(&g.w, &o, prog, send_reply, NULL)) {
        world_plant_free(&g.w);
        return 2;
    }
    can_port_handle_signals();
    can_profile_t profile = CAN_PROFILE_FD;
    (void)can_profile_parse(o.can_profile, &profile); /* checked by world_cli_parse */
    if (can_port_open_profile(&g.port, prog, o.ifname, CAN_ROLE_PLANT, o.log_path, profile) != 0) {
        world_plant_free(&g.w);
        return 5;
    }
    if (o.ready_file != NULL) {
        FILE *f = fopen(o.ready_file, "w");
        if (f != NULL) fclose(f);
    }
    plant_server_t *s = &g.w.server;
    int code = 0;
    int64_t last_rx = can_port_now_us();
    while (!s->stopped && !s->error) {
        const int64_t limit = s->have_last ? o.timeout_us : o.start_timeout_us;
        uint32_t id = 0u;
        uint8_t data[64];
        size_t len = 0u;
        const int r = can_port_recv_frame(&g.port, last_rx + limit, &id, data, &len);
        if (r < 0) { code = 5; break; }
        if (r == 0) {
            fprintf(stderr, "%s: node lost: no request for %" PRId64 " ms\n", prog, limit / 1000);
            code = 4;
            break;
        }
        last_rx = can_port_now_us();
        if ((id & CAN_ERR_FLAG) != 0u) { g.port.stats.error_frames += 1u; continue; }
        if ((id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0u) { g.unknown_id += 1u; continue; }
        on_frame(id & CAN_SFF_MASK, data, len);
    }
    if (s->error && code == 0) code = 5;
    const can_port_stats_t ps = g.port.stats;
    if (can_port_close(&g.port) != 0 && code == 0) code = 5;
    if (code == 0 && s->mismatch) code = 6;
    char extra[160];
    snprintf(extra, sizeof extra, " crc_errors %" PRIu32 " unknown_id %" PRIu32 " info %" PRIu32
             " rx_frames %" PRIu32 " tx_frames %" PRIu32, g.crc_errors, g.unknown_id, g.info,
             ps.rx_frames, ps.tx_frames);
    world_plant_exit_line(&g.w, prog, code, extra);
    world_plant_free(&g.w);
    return code;
}
