/* pil_plan.c - the planner mode's node_transport_t over a can_if_t (see pil_plan.h). */
#include "pil_plan.h"

#include <stdbool.h>

#include "tick.h"

static int pl_send(void *ctx, const node_msg_t *m)
{
    pil_plan_link_t *l = ctx;
    const uint32_t n = can_plan_frames_count(m);
    if (n == 0u) return 0; /* no wire form (the contract of node_transport_t.send) */
    for (uint32_t i = 0u; i < n; ++i) {
        can_frame_t f;
        uint32_t id = 0u;
        if (can_plan_frames_encode(m, i, &id, f.data) != CAN_FRAMES_OK) return -1;
        f.id = id;
        f.len = (uint8_t)CAN_FRAME_PAYLOAD;
        f.flags = CAN_FLAG_FD;
        for (uint32_t tries = 0u;; ++tries) {
            const int r = l->can->send(l->can->ctx, &f);
            if (r == 0) break;
            if (r != CAN_E_FULL || tries >= l->send_retries) return -1;
        }
        l->tx_frames += 1u;
    }
    return 0;
}

static int pl_wait(void *ctx, int64_t deadline_us, node_msg_t *in)
{
    pil_plan_link_t *l = ctx;
    in->kind = NODE_MSG_NONE;
    for (;;) {
        can_frame_t f;
        const int r = l->can->receive(l->can->ctx, &f);
        if (r < 0) return -1;
        if (r > 0) {
            l->rx_frames += 1u;
            if ((f.flags & CAN_FLAG_EXT) != 0u) {
                l->unknown_id += 1u;
                continue;
            }
            bool done = false;
            const can_frames_status_t s = can_plan_frames_rx_feed(&l->rx, f.id, f.data, f.len, &done);
            if (s == CAN_FRAMES_E_ID) {
                l->unknown_id += 1u;
                continue;
            }
            if (s == CAN_FRAMES_E_CRC) {
                l->crc_errors += 1u;
            } else if (s != CAN_FRAMES_OK) {
                l->malformed += 1u;
            }
            if (done) {
                *in = l->rx.in; /* a state points into l->rx: valid until the next wait */
                return 1;
            }
            continue;
        }
        if (bm_tick_now_us() >= deadline_us) return 0;
        if (l->idle != NULL) l->idle(l->idle_ctx);
    }
}

static int64_t pl_now(void *ctx)
{
    (void)ctx;
    return bm_tick_now_us();
}

int pil_plan_link_init(pil_plan_link_t *l, const can_if_t *can, bm_idle_fn idle, void *idle_ctx,
                       node_transport_t *tp)
{
    l->can = can;
    l->idle = idle;
    l->idle_ctx = idle_ctx;
    can_plan_frames_rx_reset(&l->rx);
    l->tx_frames = 0u;
    l->rx_frames = 0u;
    l->crc_errors = 0u;
    l->malformed = 0u;
    l->unknown_id = 0u;
    l->send_retries = 1000000u;
    tp->ctx = l;
    tp->send = pl_send;
    tp->wait = pl_wait;
    tp->now_us = pl_now;
    return can->init(can->ctx);
}
