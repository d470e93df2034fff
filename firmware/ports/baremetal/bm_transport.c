/* bm_transport.c - node_transport_t over can_if_t + tick.h (see bm_transport.h). */
#include "bm_transport.h"

#include "can_codec.h"
#include "tick.h"

static int bt_send(void *ctx, const node_msg_t *m)
{
    bm_transport_t *t = ctx;
    can_frame_t f;
    if (!can_codec_encode(m, true, &f)) return -1;
    for (uint32_t tries = 0u;; ++tries) {
        const int r = t->can->send(t->can->ctx, &f);
        if (r == 0) { t->tx_frames += 1u; return 0; }
        if (r != CAN_E_FULL || tries >= t->send_retries) return -1;
        if (t->idle != NULL) t->idle(t->idle_ctx);
    }
}

static int bt_wait(void *ctx, int64_t deadline_us, node_msg_t *in)
{
    bm_transport_t *t = ctx;
    for (;;) {
        can_frame_t f;
        const int r = t->can->receive(t->can->ctx, &f);
        if (r < 0) return -1;
        if (r > 0) {
            t->rx_frames += 1u;
            (void)can_codec_decode(&f, in); /* undecodable: in->kind = MALFORMED */
            return 1;
        }
        if (bm_tick_now_us() >= deadline_us) {
            in->kind = NODE_MSG_NONE;
            return 0;
        }
        if (t->idle != NULL) t->idle(t->idle_ctx);
    }
}

static int64_t bt_now(void *ctx)
{
    (void)ctx;
    return bm_tick_now_us();
}

int bm_transport_init(bm_transport_t *t, const can_if_t *can, bm_idle_fn idle, void *idle_ctx,
                      node_transport_t *tp)
{
    t->can = can;
    t->idle = idle;
    t->idle_ctx = idle_ctx;
    t->send_retries = 1000u;
    t->tx_frames = 0u;
    t->rx_frames = 0u;
    tp->ctx = t;
    tp->send = bt_send;
    tp->wait = bt_wait;
    tp->now_us = bt_now;
    return can->init(can->ctx);
}
