/* plant_server.c - the lockstep core of the C plant twins (see plant_server.h). */
#include "plant_server.h"

#include <inttypes.h>
#include <stdio.h>
#include <string.h>

uint64_t plant_server_fnv1a64(const char *text)
{
    uint64_t h = 0xcbf29ce484222325u;
    for (; *text != '\0'; ++text) {
        h ^= (unsigned char)*text;
        h *= 0x100000001b3u;
    }
    return h;
}

int plant_server_points_text(char *buf, size_t n, const char *tag, int dim, const navctl_real_t *start,
                             const navctl_real_t *goal)
{
    int w = snprintf(buf, n, "%s;dim=%d;start=", tag, dim);
    for (int e = 0; e < 2 && w >= 0 && (size_t)w < n; e++) {
        const navctl_real_t *v = e == 0 ? start : goal;
        if (e == 1) w += snprintf(buf + w, n - (size_t)w, ";goal=");
        for (int i = 0; i < dim && w >= 0 && (size_t)w < n; i++) {
            const double d = (double)v[i];
            uint64_t u;
            memcpy(&u, &d, sizeof u);
            w += snprintf(buf + w, n - (size_t)w, "%s%016" PRIx64, i ? "," : "", u);
        }
    }
    return w >= 0 && (size_t)w < n ? w : -1;
}

bool plant_server_init(plant_server_t *s, const plant_physics_t *ops, void *phys, plant_send_fn send,
                       void *tx, const char *who, const char *advice, const char *text,
                       int64_t step_us, bool first_sample)
{
    memset(s, 0, sizeof *s);
    const size_t len = strlen(text);
    if (len >= sizeof s->text) return false;
    memcpy(s->text, text, len + 1u);
    s->ops = ops;
    s->phys = phys;
    s->send = send;
    s->tx = tx;
    s->who = who;
    s->advice = advice;
    s->hash = plant_server_fnv1a64(s->text);
    s->step_us = step_us;
    s->first_sample = first_sample;
    return true;
}

void plant_server_tick(plant_server_t *s)
{
    if (s->first_sample) s->first_sample = false;
    else s->t_us += s->step_us;
}

static void send_reply(plant_server_t *s)
{
    const int n = s->send(s->tx, &s->reply);
    if (n < 0) {
        s->error = true;
        return;
    }
    s->counts.tx += (uint32_t)n;
}

static void commit(plant_server_t *s, uint32_t seq, const node_msg_t *reply)
{
    if (reply != &s->reply) s->reply = *reply;
    s->have_last = true;
    s->last_seq = seq;
    send_reply(s);
}

static void ack(plant_server_t *s, uint32_t seq, int32_t code)
{
    node_msg_t m;
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_RUN;
    m.u.run.seq = seq;
    m.u.run.t_us = s->t_us;
    m.u.run.kind = NODE_RUN_ACK;
    m.u.run.config_hash = s->hash;
    s->ops->ack_info(s->phys, &m.u.run.iteration, &m.u.run.K);
    m.u.run.code = code;
    commit(s, seq, &m);
}

static void run_control(plant_server_t *s, const node_run_msg_t *r)
{
    const int32_t code = s->mismatch ? NODE_ACK_MISMATCH : NODE_ACK_OK;
    switch (r->kind) {
    case NODE_RUN_START:
        if (r->config_hash != s->hash) {
            s->mismatch = true;
            fprintf(stderr, "%s: configuration mismatch: node hash %016" PRIx64 ", plant hash %016"
                    PRIx64 "; the plant hashed \"%s\"%s\n", s->who, r->config_hash, s->hash, s->text,
                    s->advice);
        }
        s->started = !s->mismatch;
        ack(s, r->seq, s->mismatch ? NODE_ACK_MISMATCH : NODE_ACK_OK);
        break;
    case NODE_RUN_BEGIN_ITERATION: {
        node_msg_t m;
        if (!s->started || r->iteration < 1u || !s->ops->reset(s->phys, s, r->seq, r->iteration, &m)) {
            s->counts.unexpected += 1u;
            return;
        }
        commit(s, r->seq, &m);
        break;
    }
    case NODE_RUN_END_ITERATION:
        if (s->ops->end_needs_start && !s->started) {
            s->counts.unexpected += 1u;
            return;
        }
        ack(s, r->seq, code);
        break;
    case NODE_RUN_STOP:
        ack(s, r->seq, code);
        s->stopped = true;
        break;
    case NODE_RUN_ACK:
    default:
        s->counts.unexpected += 1u;
        break;
    }
}

void plant_server_request(plant_server_t *s, const node_msg_t *in)
{
    uint32_t seq;
    switch (in->kind) {
    case NODE_MSG_RUN: seq = in->u.run.seq; break;
    case NODE_MSG_PLAN_CMD: seq = in->u.plan_cmd.seq; break;
    case NODE_MSG_NAV_CMD: seq = in->u.nav_cmd.seq; break;
    default: s->counts.unexpected += 1u; return;
    }
    if (s->have_last && seq == s->last_seq) {
        s->counts.duplicates += 1u;
        send_reply(s);
        return;
    }
    const uint32_t d = seq - s->last_seq;
    if (s->have_last && !(d != 0u && d < 0x80000000u)) {
        s->counts.stale += 1u;
        return;
    }
    if (in->kind == NODE_MSG_RUN) {
        run_control(s, &in->u.run);
        return;
    }
    node_msg_t m;
    if (!s->started || !s->ops->answer(s->phys, s, in, &m)) {
        s->counts.unexpected += 1u;
        return;
    }
    commit(s, seq, &m);
}
