/*
 * node.c - the tracking mode of the node: the tracker as a task of the session (see node.h).
 */
#include "node.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>

/* node_validate with a valid param. */
static navctl_status_t node_validate_into(const node_config_t *cfg, const char **param)
{
    *param = NULL;
    if (cfg == NULL) { return NAVCTL_E_NULL; }
    if (cfg->mode != NODE_MODE_TRACK) { *param = "mode"; return NAVCTL_E_RANGE; }
    const navctl_status_t s = mfac_validate(&cfg->tracker);
    if (s != NAVCTL_OK) {
        const char *p = navctl_status_param(s);
        *param = p != NULL ? p : "tracker";
        return s;
    }
    if (cfg->iterations < 1u) { *param = "iterations"; return NAVCTL_E_RANGE; }
    if (!(NV_ISFINITE(cfg->diverge_limit) && cfg->diverge_limit > NV_R(0.0))) {
        *param = "diverge_limit";
        return NAVCTL_E_RANGE;
    }
    const node_session_config_t sc = { cfg->config_hash, cfg->seq0, cfg->resend_us, cfg->timeout_us };
    return node_session_validate(&sc, param);
}

navctl_status_t node_validate(const node_config_t *cfg, const char **param)
{
    const char *dummy;
    return node_validate_into(cfg, (param != NULL) ? param : &dummy);
}

/* ---------------------------------------------------------------- the task */

static node_msg_t cmd_msg(const node_t *nd, uint32_t seq, navctl_real_t u, node_cmd_status_t st)
{
    node_msg_t m;
    m.kind = NODE_MSG_TRACK_CMD;
    m.u.cmd.seq = seq;
    m.u.cmd.t_us = nd->s.t_us; /* the time of the state it answers */
    m.u.cmd.iteration = nd->iteration;
    m.u.cmd.k = nd->k;
    m.u.cmd.u = u;
    m.u.cmd.status = st;
    return m;
}

/* The m-channel command (m >= 2): u NULL = every channel 0 (a safe command). */
static node_msg_t cmd_msg_m(const node_t *nd, uint32_t seq, const navctl_real_t *u,
                            node_cmd_status_t st)
{
    node_msg_t m;
    m.kind = NODE_MSG_TRACK_CMD_M;
    m.u.cmd_m.seq = seq;
    m.u.cmd_m.t_us = nd->s.t_us;
    m.u.cmd_m.iteration = nd->iteration;
    m.u.cmd_m.k = nd->k;
    m.u.cmd_m.m = nd->m;
    for (uint32_t i = 0u; i < NODE_M_MAX; ++i) {
        m.u.cmd_m.u[i] = (u != NULL && i < nd->m) ? u[i] : NV_R(0.0);
    }
    m.u.cmd_m.status = st;
    return m;
}

/* A safe command (u = 0) in the node's message form. */
static node_msg_t tr_safe_cmd(const node_t *nd, uint32_t seq, node_cmd_status_t st)
{
    return nd->m >= 2u ? cmd_msg_m(nd, seq, NULL, st) : cmd_msg(nd, seq, NV_R(0.0), st);
}

static void begin_iteration(node_t *nd, node_output_t *out, int64_t now_us)
{
    node_msg_t m = node_session_run_msg(&nd->s, NODE_RUN_BEGIN_ITERATION);
    m.u.run.iteration = nd->iteration;
    nd->k = 1u;
    node_session_issue(&nd->s, out, &m, NODE_BEGIN, now_us);
}

/* Diverged (or tracker error): send the safe command for the current step; STOP(3) follows. */
static void tr_go_safe(node_t *nd, node_output_t *out, node_event_t ev, int64_t now_us)
{
    const node_msg_t m = tr_safe_cmd(nd, nd->s.seq + 1u, NODE_CMD_SAFE_DIVERGED);
    node_session_go_safe(&nd->s, out, &m, NODE_EXIT_DIVERGED, now_us);
    out->event = ev;
}

static void tr_start(const void *task, node_run_msg_t *m)
{
    const node_t *nd = task;
    m->iteration = nd->cfg.iterations;
    m->K = nd->cfg.tracker.K;
}

static void tr_first(void *task, node_session_t *s, node_output_t *out, int64_t now_us)
{
    (void)s;
    begin_iteration(task, out, now_us);
}

static bool tr_is_answer(const void *task, node_msg_kind_t kind)
{
    const node_t *nd = task;
    const node_msg_kind_t want = (nd->m >= 2u) ? NODE_MSG_TRACK_STATE_M : NODE_MSG_TRACK_STATE;
    return kind == want;
}

/* The ACK of END_ITERATION: the next iteration or STOP(0). */
static void tr_on_ack(node_t *nd, const node_run_msg_t *r, int64_t now_us, node_output_t *out)
{
    if (r->kind != NODE_RUN_ACK || nd->s.request.kind != NODE_MSG_RUN) {
        node_session_unexpected(&nd->s);
        return;
    }
    node_session_accept(&nd->s, r->seq, nd->s.t_us);
    if (nd->s.phase != NODE_ITER_END) { /* an ACK of BEGIN_ITERATION: not an answer */
        node_session_unexpected(&nd->s);
    } else if (nd->iteration < nd->cfg.iterations) {
        nd->iteration += 1u;
        begin_iteration(nd, out, now_us);
    } else {
        node_session_stop(&nd->s, out, NODE_EXIT_DONE, now_us);
    }
}

/* k == K + 1: the iteration is over; END_ITERATION with its metrics. */
static void end_iteration(node_t *nd, const navctl_real_t *y, int64_t now_us, node_output_t *out)
{
    navctl_status_t s;
    navctl_real_t mse = NV_R(0.0);
    navctl_real_t mx = NV_R(0.0);
    if (nd->family == NULL) {
        s = mfac_end_iteration(&nd->tracker, y[0]);
        if (s == NAVCTL_OK) { s = mfac_last_metrics(&nd->tracker, &mse, &mx); }
    } else {
        s = nd->family->end_iteration(nd->family_ctl, y, &mse, &mx, nd->last_mse_ch);
    }
    if (s != NAVCTL_OK) {
        nd->tracker_status = s;
        tr_go_safe(nd, out, NODE_EV_TRACKER_ERROR, now_us);
        return;
    }
    nd->last_mse = mse;
    nd->last_max_abs_e = mx;
    nd->iterations_done += 1u;
    node_msg_t m = node_session_run_msg(&nd->s, NODE_RUN_END_ITERATION);
    m.u.run.iteration = nd->iteration;
    m.u.run.mse = mse;
    m.u.run.max_abs_e = mx;
    node_session_issue(&nd->s, out, &m, NODE_ITER_END, now_us);
    node_session_push_status(&nd->s, out);
    out->event = NODE_EV_ITERATION_END;
}

/* The received state as m channels (a TRACK_STATE is channel 0). */
static void state_view(const node_msg_t *in, node_track_state_m_t *v)
{
    if (in->kind == NODE_MSG_TRACK_STATE_M) {
        *v = in->u.state_m;
        return;
    }
    const node_track_state_t *st = &in->u.state;
    v->seq = st->seq;
    v->iteration = st->iteration;
    v->k = st->k;
    v->m = 1u;
    v->t_us = st->t_us;
    for (uint32_t i = 0u; i < NODE_M_MAX; ++i) {
        v->y[i] = NV_R(0.0);
        v->yd[i] = NV_R(0.0);
    }
    v->y[0] = st->y;
    v->yd[0] = st->yd;
}

/* True if a channel of y left the limits (non-finite or |y_i| > diverge_limit); *bad = it. */
static bool diverged(const node_t *nd, const navctl_real_t *y, navctl_real_t *bad)
{
    for (uint32_t i = 0u; i < nd->m; ++i) {
        if (!NV_ISFINITE(y[i]) || NV_FABS(y[i]) > nd->cfg.diverge_limit) {
            *bad = y[i];
            return true;
        }
    }
    return false;
}

static void tr_answer(void *task, node_session_t *s, const node_msg_t *in, node_output_t *out,
                      int64_t now_us)
{
    node_t *nd = task;
    if (in->kind == NODE_MSG_RUN) { tr_on_ack(nd, &in->u.run, now_us, out); return; }
    node_track_state_m_t view;
    state_view(in, &view);
    const node_track_state_m_t *st = &view;
    if (st->m != nd->m) { /* another channel count: not an answer of this node */
        node_session_unexpected(s);
        return;
    }
    if (s->request.kind == NODE_MSG_RUN &&
        !(s->phase == NODE_BEGIN && st->iteration == nd->iteration && st->k == 1u)) {
        node_session_unexpected(s);
        return;
    }
    if (s->phase == NODE_SAFE) { /* the answer to the safe command: contents do not matter */
        node_session_safe_answered(s, out, st->seq, st->t_us, now_us);
        return;
    }
    if (s->phase == NODE_RUNNING && (st->iteration != nd->iteration || st->k != nd->k)) {
        node_session_unexpected(s);
        return;
    }
    node_session_accept(s, st->seq, st->t_us);
    nd->last_y = st->y[0];
    if (diverged(nd, st->y, &nd->last_y)) {
        tr_go_safe(nd, out, NODE_EV_DIVERGED, now_us);
        return;
    }
    if (st->k > nd->cfg.tracker.K) { end_iteration(nd, st->y, now_us, out); return; }
    navctl_real_t u[NODE_M_MAX] = { NV_R(0.0), NV_R(0.0), NV_R(0.0), NV_R(0.0) };
    const navctl_status_t e = nd->family == NULL
        ? mfac_step(&nd->tracker, st->y[0], st->yd[0], &u[0])
        : nd->family->step(nd->family_ctl, st->y, st->yd, u);
    if (e != NAVCTL_OK) {
        nd->tracker_status = e;
        tr_go_safe(nd, out, NODE_EV_TRACKER_ERROR, now_us);
        return;
    }
    const node_msg_t m = nd->m >= 2u ? cmd_msg_m(nd, s->seq + 1u, u, NODE_CMD_OK)
                                     : cmd_msg(nd, s->seq + 1u, u[0], NODE_CMD_OK);
    node_session_issue(s, out, &m, NODE_RUNNING, now_us);
    nd->k = st->k + 1u;
}

static void tr_safe(const void *task, const node_session_t *s, node_safe_reason_t why,
                    uint32_t seq, node_msg_t *cmd)
{
    (void)s;
    *cmd = tr_safe_cmd(task, seq,
                    why == NODE_SAFE_PLANT_LOST ? NODE_CMD_SAFE_PLANT_LOST : NODE_CMD_SAFE_STOP);
}

static void tr_stop_fields(const void *task, bool abort, node_run_msg_t *stop)
{
    const node_t *nd = task;
    stop->iteration = abort ? 0u : nd->iteration;
}

static void tr_finish(void *task, node_session_t *s, node_output_t *out)
{
    (void)task;
    node_session_push_status(s, out);
}

static void tr_status(const void *task, node_status_msg_t *st)
{
    const node_t *nd = task;
    st->iteration = nd->iteration;
    st->k = nd->k;
}

/* ---------------------------------------------------------------- the mode's API */

navctl_status_t node_configure(node_t *nd, const node_config_t *cfg)
{
    if (nd == NULL) { return NAVCTL_E_NULL; }
    navctl_status_t s = node_validate(cfg, NULL);
    if (s != NAVCTL_OK) { return s; }
    s = mfac_configure(&nd->tracker, &cfg->tracker);
    if (s != NAVCTL_OK) { return s; }
    nd->cfg = *cfg;
    const node_session_config_t sc = { cfg->config_hash, cfg->seq0, cfg->resend_us, cfg->timeout_us };
    static const node_task_ops_t ops = {
        tr_start, tr_first, tr_is_answer, tr_answer, tr_safe, tr_stop_fields, tr_finish, tr_status,
        NULL, false
    };
    node_session_init(&nd->s, &sc, &ops, nd);
    nd->iteration = 1u;
    nd->k = 1u;
    nd->last_y = NV_R(0.0);
    nd->last_mse = NV_R(0.0);
    nd->last_max_abs_e = NV_R(0.0);
    nd->iterations_done = 0u;
    nd->tracker_status = NAVCTL_OK;
    nd->family = NULL;
    nd->family_ctl = NULL;
    nd->m = 1u;
    for (uint32_t i = 0u; i < NODE_M_MAX; ++i) { nd->last_mse_ch[i] = NV_R(0.0); }
    nd->configured = true;
    return NAVCTL_OK;
}

navctl_status_t node_configure_controller(node_t *nd, const node_config_t *cfg,
                                          const node_controller_ops_t *ops, void *ctl, uint32_t m)
{
    if (nd == NULL || ops == NULL || ops->step == NULL || ops->end_iteration == NULL ||
        ctl == NULL) {
        return NAVCTL_E_NULL;
    }
    if (m < 1u || m > NODE_M_MAX) { return NAVCTL_E_RANGE; }
    const navctl_status_t s = node_configure(nd, cfg);
    if (s != NAVCTL_OK) { return s; }
    nd->family = ops;
    nd->family_ctl = ctl;
    nd->m = m;
    return NAVCTL_OK;
}

void node_step(node_t *nd, const node_msg_t *in, int64_t now_us, node_output_t *out)
{
    node_session_step((nd != NULL && nd->configured) ? &nd->s : NULL, in, now_us, out);
}

int64_t node_deadline_us(const node_t *nd)
{
    return node_session_deadline_us(nd != NULL ? &nd->s : NULL);
}

bool node_is_done(const node_t *nd)
{
    return nd != NULL && node_session_is_done(&nd->s);
}

int node_exit_code(const node_t *nd)
{
    return nd != NULL ? node_session_exit_code(&nd->s) : -1;
}

void node_get_status(const node_t *nd, node_status_msg_t *st)
{
    if (nd != NULL && st != NULL) { node_session_status(&nd->s, st); }
}

typedef struct {
    node_event_fn fn;
    void *ctx;
    const node_t *nd;
} tr_event_t;

static void tr_on_event(void *ctx, node_event_t ev)
{
    const tr_event_t *e = ctx;
    if (e->fn != NULL) { e->fn(e->ctx, e->nd, ev); }
}

int node_run(node_t *nd, const node_transport_t *tp, node_event_fn on_event, void *ctx)
{
    if (nd == NULL || !nd->configured) { return NODE_EXIT_USAGE; }
    tr_event_t e = { on_event, ctx, nd };
    return node_session_run(&nd->s, tp, tr_on_event, &e);
}
