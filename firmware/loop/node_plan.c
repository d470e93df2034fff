/*
 * node_plan.c - the planner mode of the node (see node_plan.h). Pure: every effect is a
 * message in node_plan_output_t; time comes in as an argument. The protocol handling mirrors
 * node.c (tracking mode) rule for rule.
 */
#include "node_plan.h"
#include "lockstep.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>

static const char *param_name(navctl_status_t s)
{
    const char *p = navctl_status_param(s);
    return p != NULL ? p : "planner";
}

static bool finite_n(int dim, const navctl_real_t *v)
{
    for (int i = 0; i < dim; i++) {
        if (!NV_ISFINITE(v[i])) { return false; }
    }
    return true;
}

/* node_plan_validate with a valid param. */
static navctl_status_t np_validate(const node_plan_config_t *cfg, const char **param)
{
    *param = NULL;
    if (cfg == NULL) { return NAVCTL_E_NULL; }
    const navctl_status_t s = apf_validate(&cfg->planner, NULL);
    if (s != NAVCTL_OK) { *param = param_name(s); return s; }
    if (!finite_n(cfg->planner.dim, cfg->start)) { *param = "start"; return NAVCTL_E_P_START; }
    if (!finite_n(cfg->planner.dim, cfg->goal)) { *param = "goal"; return NAVCTL_E_P_GOAL; }
    if (cfg->resend_us <= 0) { *param = "resend"; return NAVCTL_E_RANGE; }
    if (cfg->timeout_us <= 0) { *param = "timeout"; return NAVCTL_E_RANGE; }
    return NAVCTL_OK;
}

navctl_status_t node_plan_validate(const node_plan_config_t *cfg, const char **param)
{
    const char *dummy;
    return np_validate(cfg, (param != NULL) ? param : &dummy);
}

navctl_status_t node_plan_configure(node_plan_t *np, const node_plan_config_t *cfg)
{
    if (np == NULL) { return NAVCTL_E_NULL; }
    navctl_status_t s = node_plan_validate(cfg, NULL);
    if (s != NAVCTL_OK) { return s; }
    apf_config_t resolved;
    s = apf_validate(&cfg->planner, &resolved);
    if (s != NAVCTL_OK) { return s; }
    pm_t pm;
    s = pm_init(&pm, resolved.dim, resolved.turn_deg);
    if (s != NAVCTL_OK) { return s; }
    apf_t planner;
    s = apf_configure(&planner, &resolved);
    if (s == NAVCTL_OK) { s = apf_set_task(&planner, cfg->start, cfg->goal); }
    if (s != NAVCTL_OK) { return s; }
    np->planner = planner;
    np->pm = pm;
    np->cfg = *cfg;
    np->cfg.planner = resolved;
    np->phase = NODE_IDLE;
    np->seq = cfg->seq0;
    np->answered_any = false;
    np->prev_seq = 0u;
    np->request.kind = NODE_PLAN_MSG_NONE;
    np->sent_us = 0;
    np->last_tx_us = 0;
    np->j = 0u;
    np->t_us = 0;
    np->final_code = -1;
    np->exit_code = -1;
    np->peer_hash = 0u;
    for (int i = 0; i < 3; i++) { np->X[i] = (i < resolved.dim) ? cfg->start[i] : NV_R(0.0); }
    np->goal_clearance = NV_R(0.0);
    np->status = APF_MOVING;
    np->finished = false;
    np->planner_error = NAVCTL_OK;
    np->collisions = 0u;
    np->first_collision_j = -1;
    const node_counters_t zero = { 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u };
    np->counters = zero;
    np->configured = true;
    return NAVCTL_OK;
}

/* ---------------------------------------------------------------- output helpers */

static void np_out_clear(node_plan_output_t *out)
{
    out->n_msgs = 0u;
    out->resend = false;
    out->event = NODE_EV_NONE;
}

static void np_out_push(node_plan_t *np, node_plan_output_t *out, const node_plan_msg_t *m)
{
    if (out->n_msgs < NODE_PLAN_MAX_OUT) {
        out->msgs[out->n_msgs] = *m;
        out->n_msgs += 1u;
        np->counters.tx += 1u;
    }
}

static node_plan_msg_t np_run_msg(const node_plan_t *np, uint32_t seq, node_run_kind_t kind)
{
    node_plan_msg_t m;
    m.kind = NODE_PLAN_MSG_RUN;
    m.u.run.seq = seq;
    m.u.run.t_us = np->t_us;
    m.u.run.kind = kind;
    m.u.run.config_hash = 0u;
    m.u.run.iteration = 0u;
    m.u.run.K = 0u;
    m.u.run.code = 0;
    m.u.run.mse = NV_R(0.0);
    m.u.run.max_abs_e = NV_R(0.0);
    return m;
}

/* A command that holds the robot at the latest reported position. */
static node_plan_msg_t hold_msg(const node_plan_t *np, uint32_t seq, node_plan_cmd_status_t st)
{
    node_plan_msg_t m;
    m.kind = NODE_PLAN_MSG_CMD;
    m.u.cmd.seq = seq;
    m.u.cmd.t_us = np->t_us;
    m.u.cmd.j = np->j;
    m.u.cmd.dim = np->cfg.planner.dim;
    for (int i = 0; i < 3; i++) {
        m.u.cmd.next[i] = np->X[i];
        m.u.cmd.vt[i] = NV_R(0.0);
    }
    m.u.cmd.status = st;
    m.u.cmd.vt_active = false;
    m.u.cmd.vt_created = false;
    return m;
}

static void np_issue(node_plan_t *np, node_plan_output_t *out, const node_plan_msg_t *m,
                     node_phase_t phase, int64_t now_us)
{
    np->seq += 1u;
    np->request = *m;
    np->sent_us = now_us;
    np->last_tx_us = now_us;
    np->phase = phase;
    np_out_push(np, out, m);
}

static void np_issue_stop(node_plan_t *np, node_plan_output_t *out, int32_t code, int64_t now_us)
{
    node_plan_msg_t m = np_run_msg(np, np->seq + 1u, NODE_RUN_STOP);
    m.u.run.code = code;
    m.u.run.iteration = 1u;
    np->final_code = code;
    np_issue(np, out, &m, NODE_STOPPING, now_us);
}

static void np_finish(node_plan_t *np, node_plan_output_t *out, int32_t code)
{
    np->phase = NODE_DONE;
    np->final_code = code;
    np->exit_code = code;
    np->request.kind = NODE_PLAN_MSG_NONE;
    node_plan_msg_t r;
    r.kind = NODE_PLAN_MSG_RESULT;
    node_plan_get_result(np, &r.u.result);
    np_out_push(np, out, &r);
    node_plan_msg_t s;
    s.kind = NODE_PLAN_MSG_STATUS;
    node_plan_get_status(np, &s.u.status);
    np_out_push(np, out, &s);
}

/* Planner error: hold the robot (safe command), then STOP(2) once it is answered. */
static void np_go_safe(node_plan_t *np, node_plan_output_t *out, navctl_status_t err, int64_t now_us)
{
    const node_plan_msg_t m = hold_msg(np, np->seq + 1u, NODE_PLAN_CMD_SAFE_ERROR);
    np->planner_error = err;
    np->final_code = NODE_EXIT_USAGE;
    np_issue(np, out, &m, NODE_SAFE, now_us);
    out->event = NODE_EV_TRACKER_ERROR;
}

/* ---------------------------------------------------------------- input handling */

static void np_count_mismatched_seq(node_plan_t *np, uint32_t seq)
{
    lockstep_count_mismatched(&np->counters, np->answered_any, np->prev_seq, seq, np->seq);
}

static bool np_waiting(const node_plan_t *np)
{
    return np->phase != NODE_IDLE && np->phase != NODE_DONE;
}

static void np_accept_answer(node_plan_t *np, uint32_t seq, int64_t t_us)
{
    np->prev_seq = seq;
    np->answered_any = true;
    np->t_us = t_us;
}

static void np_on_ack(node_plan_t *np, const node_run_msg_t *r, int64_t now_us,
                      node_plan_output_t *out)
{
    if (!np_waiting(np) || r->seq != np->seq) { np_count_mismatched_seq(np, r->seq); return; }
    if (r->kind != NODE_RUN_ACK || np->request.kind != NODE_PLAN_MSG_RUN ||
        (np->phase != NODE_STARTING && np->phase != NODE_STOPPING)) {
        np->counters.unexpected += 1u;
        return;
    }
    np_accept_answer(np, r->seq, np->t_us);
    if (np->phase == NODE_STARTING) {
        np->peer_hash = r->config_hash;
        if (r->code == NODE_ACK_MISMATCH || r->config_hash != np->cfg.config_hash) {
            np_issue_stop(np, out, NODE_EXIT_MISMATCH, now_us);
            out->event = NODE_EV_MISMATCH;
        } else {
            node_plan_msg_t m = np_run_msg(np, np->seq + 1u, NODE_RUN_BEGIN_ITERATION);
            m.u.run.iteration = 1u;
            np->j = 0u;
            np_issue(np, out, &m, NODE_BEGIN, now_us);
            out->event = NODE_EV_STARTED;
        }
        return;
    }
    np_finish(np, out, np->final_code); /* NODE_STOPPING */
    out->event = NODE_EV_DONE;
}

/* A state whose contents the planner can use: dim, finite position, clearances not NaN. */
static bool state_usable(const node_plan_t *np, const node_plan_state_t *st)
{
    return st->dim == np->cfg.planner.dim && finite_n(st->dim, st->position) &&
           !isnan(st->clearance) && !isnan(st->goal_clearance);
}

/* The planner's pass at the reported position (the path already holds it). */
static void plan_pass(node_plan_t *np, const node_plan_state_t *st, int64_t now_us,
                      node_plan_output_t *out)
{
    if (st->n_sources > APF_SOURCE_CAPACITY) {
        np_go_safe(np, out, NAVCTL_E_CAPACITY, now_us);
        return;
    }
    apf_step_out_t o;
    const navctl_status_t s = apf_step(&np->planner, np->X, st->sources, (size_t)st->n_sources, &o);
    if (s != NAVCTL_OK) {
        np_go_safe(np, out, s, now_us);
        return;
    }
    if (o.vt_created) { (void)pm_add_vt(&np->pm, o.j); }
    (void)pm_set_iterations(&np->pm, o.j);
    np->j = (uint32_t)o.j;
    if (o.status == APF_MOVING) {
        node_plan_msg_t m = hold_msg(np, np->seq + 1u, NODE_PLAN_CMD_MOVING);
        for (int i = 0; i < 3; i++) {
            m.u.cmd.next[i] = o.next[i];
            m.u.cmd.vt[i] = o.vt_active ? o.vt[i] : NV_R(0.0);
        }
        m.u.cmd.vt_active = o.vt_active;
        m.u.cmd.vt_created = o.vt_created;
        np_issue(np, out, &m, NODE_RUNNING, now_us);
        return;
    }
    /* terminal: the goal joins the path when reached (SPEC), then the final command */
    np->finished = true;
    np->status = o.status;
    if (o.status == APF_REACHED) {
        if (pm_add_point(&np->pm, np->cfg.goal, np->goal_clearance) != NAVCTL_OK) {
            np_go_safe(np, out, NAVCTL_E_NONFINITE, now_us);
            return;
        }
    }
    node_plan_cmd_status_t cs;
    if (o.status == APF_REACHED) { cs = NODE_PLAN_CMD_REACHED; }
    else if (o.status == APF_STUCK) { cs = NODE_PLAN_CMD_STUCK; }
    else { cs = NODE_PLAN_CMD_MAX_STEPS; }
    np->final_code = (o.status == APF_REACHED) ? (int32_t)NODE_EXIT_DONE : (int32_t)NODE_EXIT_UNREACHED;
    const node_plan_msg_t m = hold_msg(np, np->seq + 1u, cs);
    np_issue(np, out, &m, NODE_ITER_END, now_us);
    out->event = NODE_EV_ITERATION_END;
}

static void np_on_state(node_plan_t *np, const node_plan_state_t *st, int64_t now_us,
                        node_plan_output_t *out)
{
    if (!np_waiting(np) || st->seq != np->seq) { np_count_mismatched_seq(np, st->seq); return; }
    const bool begin = np->phase == NODE_BEGIN;
    const bool moved = np->phase == NODE_RUNNING;
    const bool held = np->phase == NODE_ITER_END || np->phase == NODE_SAFE;
    if (!(begin || moved || held) || st->j != np->j) {
        np->counters.unexpected += 1u;
        return;
    }
    if (held) { /* the answer to the final or the safe command: contents do not matter */
        np_accept_answer(np, st->seq, st->t_us);
        np_issue_stop(np, out, np->final_code, now_us);
        return;
    }
    if (!state_usable(np, st)) {
        np->counters.malformed += 1u;
        return;
    }
    np_accept_answer(np, st->seq, st->t_us);
    for (int i = 0; i < 3; i++) { np->X[i] = (i < st->dim) ? st->position[i] : NV_R(0.0); }
    if (begin) { np->goal_clearance = st->goal_clearance; }
    if (st->collision) {
        if (np->collisions == 0u) { np->first_collision_j = (long)st->j; }
        np->collisions += 1u;
    }
    if (pm_add_point(&np->pm, np->X, st->clearance) != NAVCTL_OK) {
        np_go_safe(np, out, NAVCTL_E_NONFINITE, now_us);
        return;
    }
    plan_pass(np, st, now_us, out);
}

static void np_on_tick(node_plan_t *np, int64_t now_us, node_plan_output_t *out)
{
    if (!np_waiting(np)) { return; }
    if (now_us - np->sent_us >= np->cfg.timeout_us) {
        np->counters.timeouts += 1u;
        if (np->phase == NODE_SAFE || np->phase == NODE_STOPPING) {
            if (np->phase == NODE_SAFE) {
                node_plan_msg_t m = np_run_msg(np, np->seq + 1u, NODE_RUN_STOP);
                m.u.run.code = np->final_code;
                m.u.run.iteration = 1u;
                np->seq += 1u;
                np_out_push(np, out, &m);
            }
            np_finish(np, out, np->final_code);
            out->event = NODE_EV_STOP_UNACKED;
            return;
        }
        const node_plan_msg_t safe = hold_msg(np, np->seq + 1u, NODE_PLAN_CMD_SAFE_PLANT_LOST);
        np_out_push(np, out, &safe);
        node_plan_msg_t stop = np_run_msg(np, np->seq + 2u, NODE_RUN_STOP);
        stop.u.run.code = NODE_EXIT_PLANT_LOST;
        stop.u.run.iteration = 1u;
        np_out_push(np, out, &stop);
        np->seq += 2u;
        np_finish(np, out, NODE_EXIT_PLANT_LOST);
        out->event = NODE_EV_PLANT_LOST;
        return;
    }
    if (lockstep_resend_due(&np->last_tx_us, now_us, np->cfg.resend_us, &np->counters)) {
        np_out_push(np, out, &np->request);
        out->resend = true;
    }
}

void node_plan_step(node_plan_t *np, const node_plan_in_t *in, int64_t now_us,
                    node_plan_output_t *out)
{
    if (out == NULL) { return; }
    np_out_clear(out);
    if (np == NULL || !np->configured) { return; }
    const node_plan_msg_kind_t kind = in != NULL ? in->kind : NODE_PLAN_MSG_NONE;
    switch (kind) {
    case NODE_PLAN_MSG_NONE:
        np_on_tick(np, now_us, out);
        break;
    case NODE_PLAN_MSG_BEGIN:
        if (np->phase == NODE_IDLE) {
            node_plan_msg_t m = np_run_msg(np, np->seq, NODE_RUN_START);
            m.u.run.config_hash = np->cfg.config_hash;
            m.u.run.iteration = (uint32_t)np->cfg.planner.J;
            m.u.run.K = (uint32_t)np->cfg.planner.dim;
            np->seq -= 1u; /* np_issue() advances it back to seq0 */
            np_issue(np, out, &m, NODE_STARTING, now_us);
        }
        break;
    case NODE_PLAN_MSG_RUN:
        np->counters.rx += 1u;
        np_on_ack(np, &in->u.run, now_us, out);
        break;
    case NODE_PLAN_MSG_STATE:
        np->counters.rx += 1u;
        np_on_state(np, &in->u.state, now_us, out);
        break;
    case NODE_PLAN_MSG_MALFORMED:
        np->counters.rx += 1u;
        np->counters.malformed += 1u;
        break;
    case NODE_PLAN_MSG_CMD:
    case NODE_PLAN_MSG_STATUS:
    case NODE_PLAN_MSG_RESULT:
    default:
        np->counters.rx += 1u;
        np->counters.unexpected += 1u;
        break;
    }
}

int64_t node_plan_deadline_us(const node_plan_t *np)
{
    if (np == NULL || !np_waiting(np)) { return INT64_MAX; }
    return lockstep_deadline_us(np->last_tx_us, np->cfg.resend_us, np->sent_us,
                                np->cfg.timeout_us);
}

bool node_plan_is_done(const node_plan_t *np)
{
    return np != NULL && np->phase == NODE_DONE;
}

int node_plan_exit_code(const node_plan_t *np)
{
    return (np != NULL && np->phase == NODE_DONE) ? (int)np->exit_code : -1;
}

void node_plan_get_result(const node_plan_t *np, node_plan_result_t *r)
{
    if (np == NULL || r == NULL) { return; }
    r->seq = np->seq;
    r->t_us = np->t_us;
    r->exit_code = np->exit_code;
    r->finished = np->finished;
    r->status = np->status;
    r->planner_error = np->planner_error;
    (void)pm_result(&np->pm, &r->metrics);
    r->turn_deg = np->cfg.planner.turn_deg;
    r->vt_steps = np->pm.vt_steps;
    r->collisions = np->collisions;
    r->first_collision_j = np->first_collision_j;
}

void node_plan_get_status(const node_plan_t *np, node_status_msg_t *st)
{
    if (np == NULL || st == NULL) { return; }
    st->seq = np->seq;
    st->t_us = np->t_us;
    st->phase = (uint8_t)np->phase;
    st->iteration = 1u;
    st->k = np->j;
    st->exit_code = np->exit_code;
    st->counters = np->counters;
}

/* ---------------------------------------------------------------- driver */

static int np_send_all(const node_plan_transport_t *tp, const node_plan_output_t *out)
{
    for (uint32_t i = 0u; i < out->n_msgs; ++i) {
        if (tp->send(tp->ctx, &out->msgs[i]) < 0) { return -1; }
    }
    return 0;
}

int node_plan_run(node_plan_t *np, const node_plan_transport_t *tp, node_plan_event_fn on_event,
                  void *ctx)
{
    if (np == NULL || !np->configured || tp == NULL || tp->send == NULL || tp->wait == NULL ||
        tp->now_us == NULL) {
        return NODE_EXIT_USAGE;
    }
    node_plan_output_t out;
    node_plan_in_t begin;
    begin.kind = NODE_PLAN_MSG_BEGIN;
    node_plan_step(np, &begin, tp->now_us(tp->ctx), &out);
    int err = np_send_all(tp, &out);
    while (err == 0 && !node_plan_is_done(np)) {
        const node_plan_in_t *in = NULL;
        const int r = tp->wait(tp->ctx, node_plan_deadline_us(np), &in);
        if (r < 0) { err = -1; break; }
        node_plan_step(np, r > 0 ? in : NULL, tp->now_us(tp->ctx), &out);
        err = np_send_all(tp, &out);
        if (out.event != NODE_EV_NONE && on_event != NULL) { on_event(ctx, np, out.event); }
    }
    if (err != 0) {
        const node_plan_msg_t safe = hold_msg(np, np->seq + 1u, NODE_PLAN_CMD_SAFE_STOP);
        node_plan_msg_t stop = np_run_msg(np, np->seq + 2u, NODE_RUN_STOP);
        stop.u.run.code = NODE_EXIT_TRANSPORT;
        np->seq += 2u;
        (void)tp->send(tp->ctx, &safe);
        (void)tp->send(tp->ctx, &stop);
        np_out_clear(&out);
        np_finish(np, &out, NODE_EXIT_TRANSPORT);
        (void)np_send_all(tp, &out);
        if (on_event != NULL) { on_event(ctx, np, NODE_EV_DONE); }
    }
    return node_plan_exit_code(np);
}
