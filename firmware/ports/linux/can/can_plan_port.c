/* can_plan_port.c - the planner mode's node_transport_t over SocketCAN (see can_plan_port.h). */
#include "can_plan_port.h"

#include <stdbool.h>
#include <stdio.h>

#include <linux/can.h>

#include "can_nav_frames.h"

void can_plan_port_init(can_plan_port_t *pp, can_port_t *port)
{
    if (pp == NULL) {
        return;
    }
    pp->port = port;
    pp->nav = false;
    can_plan_frames_rx_reset(&pp->rx);
}

void can_plan_port_init_nav(can_plan_port_t *pp, can_port_t *port)
{
    can_plan_port_init(pp, port);
    if (pp != NULL) {
        pp->nav = true;
    }
}

int can_plan_port_send(can_plan_port_t *pp, const node_msg_t *m)
{
    if (pp == NULL || pp->port == NULL || m == NULL) {
        return -1;
    }
    const uint32_t n = can_nav_frames_count(m);
    for (uint32_t i = 0u; i < n; ++i) {
        uint8_t buf[CAN_FRAME_PAYLOAD];
        uint32_t id = 0u;
        const can_frames_status_t s = can_nav_frames_encode(m, i, &id, buf);
        if (s != CAN_FRAMES_OK) {
            fprintf(stderr, "%s: encoding a planner frame failed: %s\n",
                    pp->port->prog != NULL ? pp->port->prog : "can_plan_port",
                    can_frames_status_str(s));
            return -1;
        }
        if (can_port_send_frame(pp->port, id, buf, sizeof buf) != 0) {
            return -1;
        }
    }
    return 0;
}

int can_plan_port_wait(can_plan_port_t *pp, int64_t deadline_us, node_msg_t *in)
{
    if (pp == NULL || pp->port == NULL || in == NULL) {
        return -1;
    }
    in->kind = NODE_MSG_NONE;
    can_port_t *p = pp->port;
    for (;;) {
        uint32_t id = 0u;
        uint8_t data[CAN_FRAME_PAYLOAD];
        size_t len = 0u;
        const int r = can_port_recv_frame(p, deadline_us, &id, data, &len);
        if (r <= 0) {
            return r;
        }
        if ((id & CAN_ERR_FLAG) != 0u) {
            p->stats.error_frames += 1u;
            continue;
        }
        if ((id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0u) {
            p->stats.unknown_id += 1u;
            continue;
        }
        if (pp->nav && id == CAN_ID_NAV_STATE) {
            const can_frames_status_t s = can_nav_frames_state_decode(data, len, &in->u.nav_state);
            if (s == CAN_FRAMES_E_CRC) {
                p->stats.crc_errors += 1u;
            } else if (s != CAN_FRAMES_OK) {
                p->stats.malformed += 1u;
            }
            in->kind = s == CAN_FRAMES_OK ? NODE_MSG_NAV_STATE : NODE_MSG_MALFORMED;
            p->stats.rx_inputs += 1u;
            return 1;
        }
        bool done = false;
        const can_frames_status_t s = can_plan_frames_rx_feed(&pp->rx, id, data, len, &done);
        if (s == CAN_FRAMES_E_ID) {
            p->stats.unknown_id += 1u;
            continue;
        }
        if (s == CAN_FRAMES_E_CRC) {
            p->stats.crc_errors += 1u;
        } else if (s != CAN_FRAMES_OK) {
            p->stats.malformed += 1u;
        }
        if (done) {
            p->stats.rx_inputs += 1u;
            *in = pp->rx.in;
            return 1;
        }
    }
}

static int tp_send(void *ctx, const node_msg_t *m)
{
    return can_plan_port_send((can_plan_port_t *)ctx, m);
}

static int tp_wait(void *ctx, int64_t deadline_us, node_msg_t *in)
{
    return can_plan_port_wait((can_plan_port_t *)ctx, deadline_us, in);
}

static int64_t tp_now(void *ctx)
{
    (void)ctx;
    return can_port_now_us();
}

void can_plan_port_transport(can_plan_port_t *pp, node_transport_t *tp)
{
    if (tp == NULL) {
        return;
    }
    tp->ctx = pp;
    tp->send = tp_send;
    tp->wait = tp_wait;
    tp->now_us = tp_now;
}
