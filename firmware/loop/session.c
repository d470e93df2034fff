/*
 * session.c - the lockstep session and its driver (see session.h). Pure: every effect is a
 * message in node_output_t; time comes in as an argument.
 */
#include "session.h"

#include <stddef.h>
#include <stdint.h>

bool node_seq_lt(uint32_t a, uint32_t b)
{
    const uint32_t d = b - a; /* unsigned: wraps modulo 2^32 */
    return d != 0u && d < 0x80000000u;
}

bool node_seq_gt(uint32_t a, uint32_t b)
{
    return node_seq_lt(b, a);
}

uint64_t node_fnv1a64(const char *s, uint32_t n)
{
    uint64_t h = 0xcbf29ce484222325u;
    for (uint32_t i = 0u; i < n; ++i) {
        h ^= (uint64_t)(unsigned char)s[i];
        h *= 0x100000001b3u;
    }
    return h;
}

navctl_status_t node_session_validate(const node_session_config_t *cfg, const char **param)
{
    if (cfg->resend_us <= 0) { *param = "resend"; return NAVCTL_E_RANGE; }
    if (cfg->timeout_us <= 0) { *param = "timeout"; return NAVCTL_E_RANGE; }
    return NAVCTL_OK;
}

void node_session_init(node_session_t *s, const node_session_config_t *cfg,
                       const node_task_ops_t *ops, void *task)
{
    const node_counters_t zero = { 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u };
    s->ops = ops;
    s->task = task;
    /* member by member: a struct copy would carry the caller's padding bytes (undefined for a
     * stack initializer), and callers compare the whole session state byte for byte */
    s->cfg.config_hash = cfg->config_hash;
    s->cfg.seq0 = cfg->seq0;
    s->cfg.resend_us = cfg->resend_us;
    s->cfg.timeout_us = cfg->timeout_us;
    s->phase = NODE_IDLE;
    s->seq = cfg->seq0;
    s->answered_any = false;
    s->prev_seq = 0u;
    s->request.kind = NODE_MSG_NONE;
    s->sent_us = 0;
    s->last_tx_us = 0;
    s->t_us = 0;
    s->final_code = -1;
    s->exit_code = -1;
    s->peer_hash = 0u;
    s->counters = zero;
}

/* ---------------------------------------------------------------- calls for the tasks */

static void out_put(node_output_t *out, const node_msg_t *m)
{
    if (out->n_msgs < NODE_MAX_OUT) {
        out->msgs[out->n_msgs] = *m;
        out->n_msgs += 1u;
    }
}

void node_session_push(node_session_t *s, node_output_t *out, const node_msg_t *m)
{
    if (out->n_msgs < NODE_MAX_OUT) {
        out_put(out, m);
        s->counters.tx += 1u;
    }
}

void node_session_push_status(node_session_t *s, node_output_t *out)
{
    node_msg_t m;
    m.kind = NODE_MSG_STATUS;
    node_session_status(s, &m.u.status);
    node_session_push(s, out, &m);
}

node_msg_t node_session_run_msg(const node_session_t *s, node_run_kind_t kind)
{
    node_msg_t m;
    m.kind = NODE_MSG_RUN;
    m.u.run.seq = s->seq + 1u;
    m.u.run.t_us = s->t_us;
    m.u.run.kind = kind;
    m.u.run.config_hash = 0u;
    m.u.run.iteration = 0u;
    m.u.run.K = 0u;
    m.u.run.code = 0;
    m.u.run.mse = NV_R(0.0);
    m.u.run.max_abs_e = NV_R(0.0);
    return m;
}

void node_session_issue(node_session_t *s, node_output_t *out, const node_msg_t *m,
                        node_phase_t phase, int64_t now_us)
{
    s->seq += 1u;
    s->request = *m;
    s->sent_us = now_us;
    s->last_tx_us = now_us;
    s->phase = phase;
    node_session_push(s, out, m);
}

/* A STOP(code) with seq s->seq + 1 + ahead, the task's fields set. */
static node_msg_t stop_msg(const node_session_t *s, int32_t code, uint32_t ahead, bool abort)
{
    node_msg_t m = node_session_run_msg(s, NODE_RUN_STOP);
    m.u.run.seq += ahead;
    m.u.run.code = code;
    s->ops->stop_fields(s->task, abort, &m.u.run);
    return m;
}

void node_session_stop(node_session_t *s, node_output_t *out, int32_t code, int64_t now_us)
{
    const node_msg_t m = stop_msg(s, code, 0u, false);
    s->final_code = code;
    node_session_issue(s, out, &m, NODE_STOPPING, now_us);
}

void node_session_go_safe(node_session_t *s, node_output_t *out, const node_msg_t *cmd,
                          int32_t code, int64_t now_us)
{
    s->final_code = code;
    node_session_issue(s, out, cmd, NODE_SAFE, now_us);
}

void node_session_accept(node_session_t *s, uint32_t seq, int64_t t_us)
{
    s->prev_seq = seq;
    s->answered_any = true;
    s->t_us = t_us;
}

void node_session_safe_answered(node_session_t *s, node_output_t *out, uint32_t seq,
                                int64_t t_us, int64_t now_us)
{
    node_session_accept(s, seq, t_us);
    node_session_stop(s, out, s->final_code, now_us);
}

void node_session_count_mismatch(node_session_t *s, uint32_t seq)
{
    if (s->answered_any && (seq == s->prev_seq)) { s->counters.duplicates += 1u; }
    else if (node_seq_lt(seq, s->seq)) { s->counters.stale += 1u; }
    else { s->counters.unexpected += 1u; }
}

void node_session_unexpected(node_session_t *s)
{
    s->counters.unexpected += 1u;
}

void node_session_malformed(node_session_t *s)
{
    s->counters.malformed += 1u;
}

void node_session_decide(node_session_t *s, int32_t code)
{
    s->final_code = code;
}

/* ---------------------------------------------------------------- the state machine */

static bool waiting(const node_session_t *s)
{
    return s->phase != NODE_IDLE && s->phase != NODE_DONE;
}

static void finish(node_session_t *s, node_output_t *out, int32_t code)
{
    s->phase = NODE_DONE;
    s->final_code = code;
    s->exit_code = code;
    s->request.kind = NODE_MSG_NONE;
    s->ops->finish(s->task, s, out);
}

static void on_begin(node_session_t *s, node_output_t *out, int64_t now_us)
{
    if (s->phase != NODE_IDLE) { return; }
    s->seq -= 1u; /* the issue below advances it back to seq0 */
    node_msg_t m = node_session_run_msg(s, NODE_RUN_START);
    m.u.run.config_hash = s->cfg.config_hash;
    s->ops->start(s->task, &m.u.run);
    node_session_issue(s, out, &m, NODE_STARTING, now_us);
}

static void on_run(node_session_t *s, const node_msg_t *in, int64_t now_us, node_output_t *out)
{
    const node_run_msg_t *r = &in->u.run;
    if (!waiting(s) || r->seq != s->seq) { node_session_count_mismatch(s, r->seq); return; }
    if (s->phase != NODE_STARTING && s->phase != NODE_STOPPING) {
        s->ops->answer(s->task, s, in, out, now_us);
        return;
    }
    if (r->kind != NODE_RUN_ACK) { s->counters.unexpected += 1u; return; }
    node_session_accept(s, r->seq, s->t_us);
    if (s->phase == NODE_STOPPING) {
        finish(s, out, s->final_code);
        out->event = NODE_EV_DONE;
        return;
    }
    s->peer_hash = r->config_hash;
    if (r->code == NODE_ACK_MISMATCH || r->config_hash != s->cfg.config_hash) {
        node_session_stop(s, out, NODE_EXIT_MISMATCH, now_us);
        out->event = NODE_EV_MISMATCH;
    } else {
        s->ops->first(s->task, s, out, now_us);
        out->event = NODE_EV_STARTED;
    }
}

static uint32_t seq_of(const node_msg_t *m)
{
    switch (m->kind) {
    case NODE_MSG_TRACK_STATE: return m->u.state.seq;
    case NODE_MSG_TRACK_STATE_M: return m->u.state_m.seq;
    case NODE_MSG_PLAN_STATE: return m->u.plan_state != NULL ? m->u.plan_state->seq : 0u;
    case NODE_MSG_NAV_STATE: return m->u.nav_state.seq;
    default: return 0u;
    }
}

static void on_answer(node_session_t *s, const node_msg_t *in, int64_t now_us, node_output_t *out)
{
    if (in->kind == NODE_MSG_PLAN_STATE && in->u.plan_state == NULL) {
        s->counters.malformed += 1u;
        return;
    }
    const uint32_t seq = seq_of(in);
    if (!waiting(s) || seq != s->seq) { node_session_count_mismatch(s, seq); return; }
    s->ops->answer(s->task, s, in, out, now_us);
}

static void on_tick(node_session_t *s, int64_t now_us, node_output_t *out)
{
    if (!waiting(s)) { return; }
    if (now_us - s->sent_us >= s->cfg.timeout_us) {
        s->counters.timeouts += 1u;
        if (s->phase == NODE_SAFE || s->phase == NODE_STOPPING) {
            /* the outcome is already decided; tell the plant once more and end */
            if (s->phase == NODE_SAFE) {
                const node_msg_t m = stop_msg(s, s->final_code, 0u, false);
                s->seq += 1u;
                node_session_push(s, out, &m);
            }
            finish(s, out, s->final_code);
            out->event = NODE_EV_STOP_UNACKED;
            return;
        }
        node_msg_t safe;
        s->ops->safe(s->task, s, NODE_SAFE_PLANT_LOST, s->seq + 1u, &safe);
        node_session_push(s, out, &safe);
        const node_msg_t stop = stop_msg(s, NODE_EXIT_PLANT_LOST, 1u, false);
        node_session_push(s, out, &stop);
        s->seq += 2u;
        finish(s, out, NODE_EXIT_PLANT_LOST);
        out->event = NODE_EV_PLANT_LOST;
        return;
    }
    if ((now_us - s->last_tx_us) >= s->cfg.resend_us) {
        s->last_tx_us = now_us;
        s->counters.resends += 1u;
        node_session_push(s, out, &s->request);
        out->resend = true;
    }
}

/* The transport failed: the safe command and STOP(5), then the end of the run. */
static void on_transport_error(node_session_t *s, node_output_t *out)
{
    node_msg_t safe;
    s->ops->safe(s->task, s, NODE_SAFE_TRANSPORT, s->seq + 1u, &safe);
    const node_msg_t stop = stop_msg(s, NODE_EXIT_TRANSPORT, 1u, true);
    s->seq += 2u;
    if (s->ops->abort_counts_tx) {
        node_session_push(s, out, &safe);
        node_session_push(s, out, &stop);
    } else {
        out_put(out, &safe);
        out_put(out, &stop);
    }
    finish(s, out, NODE_EXIT_TRANSPORT);
    out->event = NODE_EV_DONE;
}

void node_session_step(node_session_t *s, const node_msg_t *in, int64_t now_us,
                       node_output_t *out)
{
    if (out == NULL) { return; }
    out->n_msgs = 0u;
    out->resend = false;
    out->event = NODE_EV_NONE;
    if (s == NULL || s->ops == NULL) { return; }
    if (in != NULL && s->ops->filter != NULL && s->ops->filter(s->task, s, in)) { return; }
    const node_msg_kind_t kind = in != NULL ? in->kind : NODE_MSG_NONE;
    switch (kind) {
    case NODE_MSG_NONE:
        on_tick(s, now_us, out);
        break;
    case NODE_MSG_BEGIN:
        on_begin(s, out, now_us);
        break;
    case NODE_MSG_TRANSPORT_ERROR:
        on_transport_error(s, out);
        break;
    case NODE_MSG_RUN:
        s->counters.rx += 1u;
        on_run(s, in, now_us, out);
        break;
    case NODE_MSG_MALFORMED:
        s->counters.rx += 1u;
        s->counters.malformed += 1u;
        break;
    default:
        s->counters.rx += 1u;
        if (s->ops->is_answer(s->task, kind)) { on_answer(s, in, now_us, out); }
        else { s->counters.unexpected += 1u; }
        break;
    }
    /* a tick that finds the deadline already passed is handled on the next call */
}

int64_t node_session_deadline_us(const node_session_t *s)
{
    if (s == NULL || !waiting(s)) { return INT64_MAX; }
    const int64_t a = s->last_tx_us + s->cfg.resend_us;
    const int64_t b = s->sent_us + s->cfg.timeout_us;
    return (a < b) ? a : b;
}

bool node_session_is_done(const node_session_t *s)
{
    return s != NULL && s->phase == NODE_DONE;
}

int node_session_exit_code(const node_session_t *s)
{
    return node_session_is_done(s) ? (int)s->exit_code : -1;
}

void node_session_status(const node_session_t *s, node_status_msg_t *st)
{
    node_session_base_status(s, st);
    s->ops->status(s->task, st);
}

void node_session_base_status(const node_session_t *s, node_status_msg_t *st)
{
    st->seq = s->seq;
    st->t_us = s->t_us;
    st->phase = (uint8_t)s->phase;
    st->iteration = 0u;
    st->k = 0u;
    st->exit_code = s->exit_code;
    st->counters = s->counters;
}

/* ---------------------------------------------------------------- driver */

/* Sends out's messages in order; the first `tolerated` may fail, the others stop the sending. */
static int send_all(const node_transport_t *tp, const node_output_t *out, uint32_t tolerated)
{
    for (uint32_t i = 0u; i < out->n_msgs; ++i) {
        if (tp->send(tp->ctx, &out->msgs[i]) < 0 && i >= tolerated) { return -1; }
    }
    return 0;
}

int node_session_run(node_session_t *s, const node_transport_t *tp, node_session_event_fn on_event,
                     void *ctx)
{
    if (s == NULL || s->ops == NULL || tp == NULL || tp->send == NULL || tp->wait == NULL ||
        tp->now_us == NULL) {
        return NODE_EXIT_USAGE;
    }
    node_output_t out;
    node_msg_t in;
    in.kind = NODE_MSG_BEGIN;
    node_session_step(s, &in, tp->now_us(tp->ctx), &out);
    int err = send_all(tp, &out, 0u);
    while (err == 0 && !node_session_is_done(s)) {
        const int r = tp->wait(tp->ctx, node_session_deadline_us(s), &in);
        if (r < 0) { err = -1; break; }
        node_session_step(s, r > 0 ? &in : NULL, tp->now_us(tp->ctx), &out);
        err = send_all(tp, &out, 0u);
        if (out.event != NODE_EV_NONE && on_event != NULL) { on_event(ctx, out.event); }
    }
    if (err != 0) {
        in.kind = NODE_MSG_TRANSPORT_ERROR;
        node_session_step(s, &in, s->last_tx_us, &out); /* (the clock is not asked again) */
        (void)send_all(tp, &out, 2u); /* the safe command and STOP: each tried once */
        if (on_event != NULL) { on_event(ctx, out.event); }
    }
    return node_session_exit_code(s);
}
