/* can_codec.c - node messages <-> CAN FD frames (layout in can_codec.h). */
#include "can_codec.h"

#include <string.h>

typedef struct {
    uint8_t *p;
    uint32_t n;
} wr_t;

static void put_u(wr_t *w, uint64_t v, unsigned bytes)
{
    for (unsigned i = 0u; i < bytes; ++i) w->p[w->n++] = (uint8_t)(v >> (8u * i));
}

static void put_real(wr_t *w, navctl_real_t x)
{
    const double d = (double)x;
    uint64_t b;
    memcpy(&b, &d, sizeof b);
    put_u(w, b, 8u);
}

typedef struct {
    const uint8_t *p;
    uint32_t n, len;
    bool ok;
} rd_t;

static uint64_t get_u(rd_t *r, unsigned bytes)
{
    uint64_t v = 0u;
    if (r->n + bytes > r->len) { r->ok = false; return 0u; }
    for (unsigned i = 0u; i < bytes; ++i) v |= (uint64_t)r->p[r->n++] << (8u * i);
    return v;
}

static navctl_real_t get_real(rd_t *r)
{
    const uint64_t b = get_u(r, 8u);
    double d;
    memcpy(&d, &b, sizeof d);
    return (navctl_real_t)d;
}

static void finish(can_frame_t *f, uint32_t id, uint32_t n)
{
    f->id = id;
    f->len = can_fd_len(n);
    f->flags = CAN_FLAG_FD;
    memset(f->data + n, 0, (size_t)(f->len - n));
}

bool can_codec_encode(const node_msg_t *m, bool to_plant, can_frame_t *f)
{
    wr_t w = { f->data, 0u };
    switch (m->kind) {
    case NODE_MSG_RUN: {
        const node_run_msg_t *r = &m->u.run;
        put_u(&w, r->seq, 4u);
        put_u(&w, (uint64_t)r->t_us, 8u);
        put_u(&w, (uint64_t)r->kind, 1u);
        put_u(&w, r->config_hash, 8u);
        put_u(&w, r->iteration, 4u);
        put_u(&w, r->K, 4u);
        put_u(&w, (uint32_t)r->code, 4u);
        put_real(&w, r->mse);
        put_real(&w, r->max_abs_e);
        finish(f, to_plant ? CAN_ID_RUN_TO_PLANT : CAN_ID_RUN_TO_NODE, w.n);
        return true;
    }
    case NODE_MSG_TRACK_CMD: {
        const node_track_cmd_t *c = &m->u.cmd;
        put_u(&w, c->seq, 4u);
        put_u(&w, (uint64_t)c->t_us, 8u);
        put_u(&w, c->iteration, 4u);
        put_u(&w, c->k, 4u);
        put_real(&w, c->u);
        put_u(&w, (uint64_t)c->status, 1u);
        finish(f, CAN_ID_TRACK_CMD, w.n);
        return true;
    }
    case NODE_MSG_TRACK_STATE: {
        const node_track_state_t *s = &m->u.state;
        put_u(&w, s->seq, 4u);
        put_u(&w, (uint64_t)s->t_us, 8u);
        put_u(&w, s->iteration, 4u);
        put_u(&w, s->k, 4u);
        put_real(&w, s->y);
        put_real(&w, s->yd);
        finish(f, CAN_ID_TRACK_STATE, w.n);
        return true;
    }
    case NODE_MSG_STATUS: {
        const node_status_msg_t *s = &m->u.status;
        const node_counters_t *c = &s->counters;
        put_u(&w, s->seq, 4u);
        put_u(&w, (uint64_t)s->t_us, 8u);
        put_u(&w, s->phase, 1u);
        put_u(&w, s->iteration, 4u);
        put_u(&w, s->k, 4u);
        put_u(&w, (uint32_t)s->exit_code, 4u);
        const uint32_t cv[8] = { c->rx, c->tx, c->resends, c->duplicates, c->stale,
                                 c->unexpected, c->malformed, c->timeouts };
        for (unsigned i = 0u; i < 8u; ++i) put_u(&w, cv[i], 4u);
        finish(f, CAN_ID_STATUS, w.n);
        return true;
    }
    default:
        return false;
    }
}

bool can_codec_decode(const can_frame_t *f, node_msg_t *m)
{
    rd_t r = { f->data, 0u, f->len <= CAN_MAX_DLEN ? f->len : 0u, true };
    switch (f->id) {
    case CAN_ID_RUN_TO_PLANT:
    case CAN_ID_RUN_TO_NODE: {
        node_run_msg_t *x = &m->u.run;
        m->kind = NODE_MSG_RUN;
        x->seq = (uint32_t)get_u(&r, 4u);
        x->t_us = (int64_t)get_u(&r, 8u);
        x->kind = (node_run_kind_t)get_u(&r, 1u);
        x->config_hash = get_u(&r, 8u);
        x->iteration = (uint32_t)get_u(&r, 4u);
        x->K = (uint32_t)get_u(&r, 4u);
        x->code = (int32_t)(uint32_t)get_u(&r, 4u);
        x->mse = get_real(&r);
        x->max_abs_e = get_real(&r);
        break;
    }
    case CAN_ID_TRACK_CMD: {
        node_track_cmd_t *x = &m->u.cmd;
        m->kind = NODE_MSG_TRACK_CMD;
        x->seq = (uint32_t)get_u(&r, 4u);
        x->t_us = (int64_t)get_u(&r, 8u);
        x->iteration = (uint32_t)get_u(&r, 4u);
        x->k = (uint32_t)get_u(&r, 4u);
        x->u = get_real(&r);
        x->status = (node_cmd_status_t)get_u(&r, 1u);
        break;
    }
    case CAN_ID_TRACK_STATE: {
        node_track_state_t *x = &m->u.state;
        m->kind = NODE_MSG_TRACK_STATE;
        x->seq = (uint32_t)get_u(&r, 4u);
        x->t_us = (int64_t)get_u(&r, 8u);
        x->iteration = (uint32_t)get_u(&r, 4u);
        x->k = (uint32_t)get_u(&r, 4u);
        x->y = get_real(&r);
        x->yd = get_real(&r);
        break;
    }
    case CAN_ID_STATUS: {
        node_status_msg_t *x = &m->u.status;
        m->kind = NODE_MSG_STATUS;
        x->seq = (uint32_t)get_u(&r, 4u);
        x->t_us = (int64_t)get_u(&r, 8u);
        x->phase = (uint8_t)get_u(&r, 1u);
        x->iteration = (uint32_t)get_u(&r, 4u);
        x->k = (uint32_t)get_u(&r, 4u);
        x->exit_code = (int32_t)(uint32_t)get_u(&r, 4u);
        uint32_t cv[8];
        for (unsigned i = 0u; i < 8u; ++i) cv[i] = (uint32_t)get_u(&r, 4u);
        x->counters.rx = cv[0]; x->counters.tx = cv[1]; x->counters.resends = cv[2];
        x->counters.duplicates = cv[3]; x->counters.stale = cv[4];
        x->counters.unexpected = cv[5]; x->counters.malformed = cv[6];
        x->counters.timeouts = cv[7];
        break;
    }
    default:
        r.ok = false;
        break;
    }
    if (!r.ok) m->kind = NODE_MSG_MALFORMED;
    return r.ok;
}
