/*
 * node.c - the node's run state machine and its transport-driven loop (see node.h).
 * Pure: every effect is a message in node_output_t; time comes in as an argument.
 */
#include "node.h"
#include "lockstep.h"

#include <math.h>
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

static const char *tracker_param_name(navctl_status_t s)
{
    const char *p = navctl_status_param(s);
    return p != NULL ? p : "tracker";
}

/* node_validate with a valid param. */
static navctl_status_t node_validate_into(const node_config_t *cfg, const char **param)
{
    *param = NULL;
    if (cfg == NULL) { return NAVCTL_E_NULL; }
    if (cfg->mode != NODE_MODE_TRACK) { *param = "mode"; return NAVCTL_E_RANGE; }
    const navctl_status_t s = mfac_validate(&cfg->tracker);
    if (s != NAVCTL_OK) { *param = tracker_param_name(s); return s; }
    if (cfg->iterations < 1u) { *param = "iterations"; return NAVCTL_E_RANGE; }
    if (!(NV_ISFINITE(cfg->diverge_limit) && cfg->diverge_limit > NV_R(0.0))) {
        *param = "diverge_limit";
        return NAVCTL_E_RANGE;
    }
    if (cfg->resend_us <= 0) { *param = "resend"; return NAVCTL_E_RANGE; }
    if (cfg->timeout_us <= 0) { *param = "timeout"; return NAVCTL_E_RANGE; }
    return NAVCTL_OK;
}

navctl_status_t node_validate(const node_config_t *cfg, const char **param)
{
    const char *dummy;
    return node_validate_into(cfg, (param != NULL) ? param : &dummy);
}

navctl_status_t node_configure(node_t *nd, const node_config_t *cfg)
{
    if (nd == NULL) { return NAVCTL_E_NULL; }
    navctl_status_t s = node_validate(cfg, NULL);
    if (s != NAVCTL_OK) { return s; }
    s = mfac_configure(&nd->tracker, &cfg->tracker);
    if (s != NAVCTL_OK) { return s; }
    nd->cfg = *cfg;
    nd->phase = NODE_IDLE;
    nd->seq = cfg->seq0;
    nd->answered_any = false;
    nd->prev_seq = 0u;
    nd->request.kind = NODE_MSG_NONE;
    nd->sent_us = 0;
    nd->last_tx_us = 0;
    nd->iteration = 1u;
    nd->k = 1u;
    nd->t_us = 0;
    nd->final_code = -1;
    nd->exit_code = -1;
    nd->peer_hash = 0u;
    nd->last_y = NV_R(0.0);
    nd->last_mse = NV_R(0.0);
    nd->last_max_abs_e = NV_R(0.0);
    nd->iterations_done = 0u;
    nd->tracker_status = NAVCTL_OK;
    const node_counters_t zero = { 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u };
    nd->counters = zero;
    nd->configured = true;
    return NAVCTL_OK;
}

/* ---------------------------------------------------------------- output helpers */

static void nd_out_clear(node_output_t *out)
{
    out->n_msgs = 0u;
    out->resend = false;
    out->event = NODE_EV_NONE;
}

static void nd_out_push(node_t *nd, node_output_t *out, const node_msg_t *m)
{
    if (out->n_msgs < NODE_MAX_OUT) {
        out->msgs[out->n_msgs] = *m;
        out->n_msgs += 1u;
        nd->counters.tx += 1u;
    }
}

static void nd_push_status(node_t *nd, node_output_t *out)
{
    node_msg_t m;
    m.kind = NODE_MSG_STATUS;
    node_get_status(nd, &m.u.status);
    nd_out_push(nd, out, &m);
}

static node_msg_t nd_run_msg(const node_t *nd, uint32_t seq, node_run_kind_t kind)
{
    node_msg_t m;
    m.kind = NODE_MSG_RUN;
    m.u.run.seq = seq;
    m.u.run.t_us = nd->t_us;
    m.u.run.kind = kind;
    m.u.run.config_hash = 0u;
    m.u.run.iteration = 0u;
    m.u.run.K = 0u;
    m.u.run.code = 0;
    m.u.run.mse = NV_R(0.0);
    m.u.run.max_abs_e = NV_R(0.0);
    return m;
}

static node_msg_t cmd_msg(const node_t *nd, uint32_t seq, navctl_real_t u, node_cmd_status_t st)
{
    node_msg_t m;
    m.kind = NODE_MSG_TRACK_CMD;
    m.u.cmd.seq = seq;
    m.u.cmd.t_us = nd->t_us;
    m.u.cmd.iteration = nd->iteration;
    m.u.cmd.k = nd->k;
    m.u.cmd.u = u;
    m.u.cmd.status = st;
    return m;
}

/* Makes m (already carrying seq nd->seq + 1) the outstanding request and sends it. */
static void nd_issue(node_t *nd, node_output_t *out, const node_msg_t *m, node_phase_t phase,
                     int64_t now_us)
{
    nd->seq += 1u;
    nd->request = *m;
    nd->sent_us = now_us;
    nd->last_tx_us = now_us;
    nd->phase = phase;
    nd_out_push(nd, out, m);
}

static void nd_issue_stop(node_t *nd, node_output_t *out, int32_t code, int64_t now_us)
{
    node_msg_t m = nd_run_msg(nd, nd->seq + 1u, NODE_RUN_STOP);
    m.u.run.code = code;
    m.u.run.iteration = nd->iteration;
    nd->final_code = code;
    nd_issue(nd, out, &m, NODE_STOPPING, now_us);
}

static void nd_finish(node_t *nd, node_output_t *out, int32_t code)
{
    nd->phase = NODE_DONE;
    nd->final_code = code;
    nd->exit_code = code;
    nd->request.kind = NODE_MSG_NONE;
    nd_push_status(nd, out);
}

/* Diverged (or tracker error): send the safe command for the current step and wait for it. */
static void nd_go_safe(node_t *nd, node_output_t *out, node_event_t ev, int64_t now_us)
{
    const node_msg_t m = cmd_msg(nd, nd->seq + 1u, NV_R(0.0), NODE_CMD_SAFE_DIVERGED);
    nd->final_code = NODE_EXIT_DIVERGED;
    nd_issue(nd, out, &m, NODE_SAFE, now_us);
    out->event = ev;
}

/* ---------------------------------------------------------------- input handling */

/* Counts an answer whose seq is not the expected one. */
static void nd_count_mismatched_seq(node_t *nd, uint32_t seq)
{
    lockstep_count_mismatched(&nd->counters, nd->answered_any, nd->prev_seq, seq, nd->seq);
}

static bool nd_waiting(const node_t *nd)
{
    return nd->phase != NODE_IDLE && nd->phase != NODE_DONE;
}

static void nd_accept_answer(node_t *nd, uint32_t seq, int64_t t_us)
{
    nd->prev_seq = seq;
    nd->answered_any = true;
    nd->t_us = t_us;
}

static void begin_iteration(node_t *nd, node_output_t *out, int64_t now_us)
{
    node_msg_t m = nd_run_msg(nd, nd->seq + 1u, NODE_RUN_BEGIN_ITERATION);
    m.u.run.iteration = nd->iteration;
    nd->k = 1u;
    nd_issue(nd, out, &m, NODE_BEGIN, now_us);
}

static void nd_on_ack(node_t *nd, const node_run_msg_t *r, int64_t now_us, node_output_t *out)
{
    if (!nd_waiting(nd) || r->seq != nd->seq) { nd_count_mismatched_seq(nd, r->seq); return; }
    if (r->kind != NODE_RUN_ACK || nd->request.kind != NODE_MSG_RUN) {
        nd->counters.unexpected += 1u;
        return;
    }
    nd_accept_answer(nd, r->seq, nd->t_us);
    switch (nd->phase) {
    case NODE_STARTING:
        nd->peer_hash = r->config_hash;
        if (r->code == NODE_ACK_MISMATCH || r->config_hash != nd->cfg.config_hash) {
            nd_issue_stop(nd, out, NODE_EXIT_MISMATCH, now_us);
            out->event = NODE_EV_MISMATCH;
        } else {
            begin_iteration(nd, out, now_us);
            out->event = NODE_EV_STARTED;
        }
        break;
    case NODE_ITER_END:
        if (nd->iteration < nd->cfg.iterations) {
            nd->iteration += 1u;
            begin_iteration(nd, out, now_us);
        } else {
            nd_issue_stop(nd, out, NODE_EXIT_DONE, now_us);
        }
        break;
    case NODE_STOPPING:
        nd_finish(nd, out, nd->final_code);
        out->event = NODE_EV_DONE;
        break;
    default:
        /* cannot happen: the request of the other phases is not a run message */
        nd->counters.unexpected += 1u;
        break;
    }
}

static bool diverged(const node_t *nd, navctl_real_t y)
{
    return !NV_ISFINITE(y) || NV_FABS(y) > nd->cfg.diverge_limit;
}

static void nd_on_state(node_t *nd, const node_track_state_t *st, int64_t now_us, node_output_t *out)
{
    if (!nd_waiting(nd) || st->seq != nd->seq) { nd_count_mismatched_seq(nd, st->seq); return; }
    if (nd->request.kind == NODE_MSG_RUN &&
        !(nd->phase == NODE_BEGIN && st->iteration == nd->iteration && st->k == 1u)) {
        nd->counters.unexpected += 1u;
        return;
    }
    if (nd->phase == NODE_SAFE) { /* the answer to the safe command: contents do not matter */
        nd_accept_answer(nd, st->seq, st->t_us);
        nd_issue_stop(nd, out, nd->final_code, now_us);
        return;
    }
    if (nd->phase == NODE_RUNNING && (st->iteration != nd->iteration || st->k != nd->k)) {
        nd->counters.unexpected += 1u;
        return;
    }
    nd_accept_answer(nd, st->seq, st->t_us);
    nd->last_y = st->y;
    const uint32_t K = nd->cfg.tracker.K;
    if (diverged(nd, st->y)) { nd_go_safe(nd, out, NODE_EV_DIVERGED, now_us); return; }
    if (st->k <= K) {
        navctl_real_t u = NV_R(0.0);
        const navctl_status_t s = mfac_step(&nd->tracker, st->y, st->yd, &u);
        if (s != NAVCTL_OK) {
            nd->tracker_status = s;
            nd_go_safe(nd, out, NODE_EV_TRACKER_ERROR, now_us);
            return;
        }
        const node_msg_t m = cmd_msg(nd, nd->seq + 1u, u, NODE_CMD_OK);
        nd_issue(nd, out, &m, NODE_RUNNING, now_us);
        nd->k = st->k + 1u;
        return;
    }
    /* k == K + 1: the iteration is over */
    navctl_status_t s = mfac_end_iteration(&nd->tracker, st->y);
    navctl_real_t mse = NV_R(0.0);
    navctl_real_t mx = NV_R(0.0);
    if (s == NAVCTL_OK) { s = mfac_last_metrics(&nd->tracker, &mse, &mx); }
    if (s != NAVCTL_OK) {
        nd->tracker_status = s;
        nd_go_safe(nd, out, NODE_EV_TRACKER_ERROR, now_us);
        return;
    }
    nd->last_mse = mse;
    nd->last_max_abs_e = mx;
    nd->iterations_done += 1u;
    node_msg_t m = nd_run_msg(nd, nd->seq + 1u, NODE_RUN_END_ITERATION);
    m.u.run.iteration = nd->iteration;
    m.u.run.mse = mse;
    m.u.run.max_abs_e = mx;
    nd_issue(nd, out, &m, NODE_ITER_END, now_us);
    nd_push_status(nd, out);
    out->event = NODE_EV_ITERATION_END;
}

static void nd_on_tick(node_t *nd, int64_t now_us, node_output_t *out)
{
    if (!nd_waiting(nd)) { return; }
    if (now_us - nd->sent_us >= nd->cfg.timeout_us) {
        nd->counters.timeouts += 1u;
        if (nd->phase == NODE_SAFE || nd->phase == NODE_STOPPING) {
            /* the outcome is already decided; tell the plant once more and end */
            if (nd->phase == NODE_SAFE) {
                node_msg_t m = nd_run_msg(nd, nd->seq + 1u, NODE_RUN_STOP);
                m.u.run.code = nd->final_code;
                m.u.run.iteration = nd->iteration;
                nd->seq += 1u;
                nd_out_push(nd, out, &m);
            }
            nd_finish(nd, out, nd->final_code);
            out->event = NODE_EV_STOP_UNACKED;
            return;
        }
        const node_msg_t safe = cmd_msg(nd, nd->seq + 1u, NV_R(0.0), NODE_CMD_SAFE_PLANT_LOST);
        nd_out_push(nd, out, &safe);
        node_msg_t stop = nd_run_msg(nd, nd->seq + 2u, NODE_RUN_STOP);
        stop.u.run.code = NODE_EXIT_PLANT_LOST;
        stop.u.run.iteration = nd->iteration;
        nd_out_push(nd, out, &stop);
        nd->seq += 2u;
        nd_finish(nd, out, NODE_EXIT_PLANT_LOST);
        out->event = NODE_EV_PLANT_LOST;
        return;
    }
    if (lockstep_resend_due(&nd->last_tx_us, now_us, nd->cfg.resend_us, &nd->counters)) {
        nd_out_push(nd, out, &nd->request);
        out->resend = true;
    }
}

void node_step(node_t *nd, const node_msg_t *in, int64_t now_us, node_output_t *out)
{
    if (out == NULL) { return; }
    nd_out_clear(out);
    if (nd == NULL || !nd->configured) { return; }
    const node_msg_kind_t kind = in != NULL ? in->kind : NODE_MSG_NONE;
    switch (kind) {
    case NODE_MSG_NONE:
        nd_on_tick(nd, now_us, out);
        break;
    case NODE_MSG_BEGIN:
        if (nd->phase == NODE_IDLE) {
            node_msg_t m = nd_run_msg(nd, nd->seq, NODE_RUN_START);
            m.u.run.config_hash = nd->cfg.config_hash;
            m.u.run.iteration = nd->cfg.iterations;
            m.u.run.K = nd->cfg.tracker.K;
            nd->seq -= 1u; /* nd_issue() advances it back to seq0 */
            nd_issue(nd, out, &m, NODE_STARTING, now_us);
        }
        break;
    case NODE_MSG_RUN:
        nd->counters.rx += 1u;
        nd_on_ack(nd, &in->u.run, now_us, out);
        break;
    case NODE_MSG_TRACK_STATE:
        nd->counters.rx += 1u;
        nd_on_state(nd, &in->u.state, now_us, out);
        break;
    case NODE_MSG_MALFORMED:
        nd->counters.rx += 1u;
        nd->counters.malformed += 1u;
        break;
    case NODE_MSG_TRACK_CMD:
    case NODE_MSG_STATUS:
    default:
        nd->counters.rx += 1u;
        nd->counters.unexpected += 1u;
        break;
    }
    /* a tick that finds the deadline already passed is handled on the next call */
}

int64_t node_deadline_us(const node_t *nd)
{
    if (nd == NULL || !nd_waiting(nd)) { return INT64_MAX; }
    return lockstep_deadline_us(nd->last_tx_us, nd->cfg.resend_us, nd->sent_us,
                                nd->cfg.timeout_us);
}

bool node_is_done(const node_t *nd)
{
    return nd != NULL && nd->phase == NODE_DONE;
}

int node_exit_code(const node_t *nd)
{
    return (nd != NULL && nd->phase == NODE_DONE) ? (int)nd->exit_code : -1;
}

void node_get_status(const node_t *nd, node_status_msg_t *st)
{
    if (nd == NULL || st == NULL) { return; }
    st->seq = nd->seq;
    st->t_us = nd->t_us;
    st->phase = (uint8_t)nd->phase;
    st->iteration = nd->iteration;
    st->k = nd->k;
    st->exit_code = nd->exit_code;
    st->counters = nd->counters;
}

/* ---------------------------------------------------------------- driver */

static int nd_send_all(const node_transport_t *tp, const node_output_t *out)
{
    for (uint32_t i = 0u; i < out->n_msgs; ++i) {
        if (tp->send(tp->ctx, &out->msgs[i]) < 0) { return -1; }
    }
    return 0;
}

int node_run(node_t *nd, const node_transport_t *tp, node_event_fn on_event, void *ctx)
{
    if (nd == NULL || !nd->configured || tp == NULL || tp->send == NULL || tp->wait == NULL ||
        tp->now_us == NULL) {
        return NODE_EXIT_USAGE;
    }
    node_output_t out;
    node_msg_t in;
    in.kind = NODE_MSG_BEGIN;
    node_step(nd, &in, tp->now_us(tp->ctx), &out);
    int err = nd_send_all(tp, &out);
    while (err == 0 && !node_is_done(nd)) {
        const int r = tp->wait(tp->ctx, node_deadline_us(nd), &in);
        if (r < 0) { err = -1; break; }
        node_step(nd, r > 0 ? &in : NULL, tp->now_us(tp->ctx), &out);
        err = nd_send_all(tp, &out);
        if (out.event != NODE_EV_NONE && on_event != NULL) { on_event(ctx, nd, out.event); }
    }
    if (err != 0) {
        /* transport failed: one attempt at the safe command and STOP, then report */
        const node_msg_t safe = cmd_msg(nd, nd->seq + 1u, NV_R(0.0), NODE_CMD_SAFE_STOP);
        node_msg_t stop = nd_run_msg(nd, nd->seq + 2u, NODE_RUN_STOP);
        stop.u.run.code = NODE_EXIT_TRANSPORT;
        nd->seq += 2u;
        (void)tp->send(tp->ctx, &safe);
        (void)tp->send(tp->ctx, &stop);
        nd_out_clear(&out);
        nd_finish(nd, &out, NODE_EXIT_TRANSPORT);
        (void)nd_send_all(tp, &out);
        if (on_event != NULL) { on_event(ctx, nd, NODE_EV_DONE); }
    }
    return node_exit_code(nd);
}
