/* can_seg_if.c - CAN FD frames over a classic CAN driver (see can_seg_if.h). */
#include "can_seg_if.h"

#include <string.h>

/* Pushes queued parts while the driver takes them: 0, or the driver's error (not FULL). */
static int pump(can_seg_if_t *s)
{
    while (s->q_next < s->q_n) {
        can_frame_t f;
        f.id = s->q_id;
        f.flags = s->q_flags;
        f.len = s->q_dlc[s->q_next];
        memcpy(f.data, s->q_part[s->q_next], f.len);
        const int r = s->lower->send(s->lower->ctx, &f);
        if (r == CAN_E_FULL) {
            return 0;
        }
        if (r != 0) {
            s->q_n = 0u; /* the message cannot go out: dropped */
            s->q_next = 0u;
            return r;
        }
        s->q_next += 1u;
        s->tx_parts += 1u;
    }
    return 0;
}

static int sif_init(void *ctx)
{
    can_seg_if_t *s = ctx;
    return s->lower->init(s->lower->ctx);
}

static int sif_send(void *ctx, const can_frame_t *f)
{
    can_seg_if_t *s = ctx;
    if (f == NULL || f->len > CAN_SEG_MAX_PAYLOAD) {
        return CAN_E_ARG;
    }
    const int r = pump(s);
    if (r != 0) {
        return r;
    }
    if (s->q_next < s->q_n) {
        return CAN_E_FULL; /* the previous message is still going out */
    }
    const uint8_t tag = can_seg_tx_next(&s->tx);
    const uint32_t n = can_seg_parts(f->len);
    for (uint32_t i = 0u; i < n; ++i) {
        if (can_seg_part(f->data, f->len, tag, i, s->q_part[i], &s->q_dlc[i]) != 0) {
            return CAN_E_ARG;
        }
    }
    s->q_id = f->id;
    s->q_flags = (uint8_t)(f->flags & CAN_FLAG_EXT); /* classic: never the FD flag */
    s->q_n = n;
    s->q_next = 0u;
    return pump(s);
}

static int sif_receive(void *ctx, can_frame_t *f)
{
    can_seg_if_t *s = ctx;
    if (f == NULL) {
        return CAN_E_ARG;
    }
    const int pr = pump(s);
    if (pr != 0) {
        return pr;
    }
    for (;;) {
        can_frame_t lf;
        const int r = s->lower->receive(s->lower->ctx, &lf);
        if (r <= 0) {
            return r;
        }
        if ((lf.flags & CAN_FLAG_FD) != 0u || lf.len > CAN_SEG_FRAME) {
            f->id = lf.id;
            f->flags = lf.flags;
            f->len = 0u;
            s->failed += 1u;
            return 1;
        }
        can_seg_msg_t m;
        const can_seg_status_t st = can_seg_rx_feed(&s->rx, lf.id, lf.data, lf.len, &m);
        if (st == CAN_SEG_DONE) {
            f->id = m.id;
            f->flags = (uint8_t)(CAN_FLAG_FD | (lf.flags & CAN_FLAG_EXT));
            f->len = (uint8_t)m.len;
            memcpy(f->data, m.data, m.len);
            return 1;
        }
        if (st < 0) {
            f->id = lf.id;
            f->flags = lf.flags;
            f->len = 0u;
            s->failed += 1u;
            return 1;
        }
    }
}

int can_seg_if_flush(can_seg_if_t *s)
{
    const int r = pump(s);
    return r != 0 ? r : (int)(s->q_n - s->q_next);
}

void can_seg_if_init(can_seg_if_t *s, const can_if_t *lower, can_if_t *iface)
{
    s->lower = lower;
    can_seg_tx_init(&s->tx);
    can_seg_rx_init(&s->rx);
    s->q_id = 0u;
    s->q_flags = 0u;
    s->q_n = 0u;
    s->q_next = 0u;
    s->tx_parts = 0u;
    s->failed = 0u;
    iface->ctx = s;
    iface->init = sif_init;
    iface->send = sif_send;
    iface->receive = sif_receive;
}
