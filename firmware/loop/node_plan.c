/*
 * node_plan.c - the planner mode of the node (see node_plan.h). Pure: every effect is a
 * message in node_output_t; time comes in as an argument. The protocol is the session's
 * (session.c); this file is what the planner's answers mean.
 */
#include "node_plan.h"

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
    const node_session_config_t sc = { cfg->config_hash, cfg->seq0, cfg->resend_us, cfg->timeout_us };
    return node_session_validate(&sc, param);
}

navctl_status_t node_plan_validate(const node_plan_config_t *cfg, const char **param)
{
    const char *dummy;
    return np_validate(cfg, (param != NULL) ? param : &dummy);
}

/* ---------------------------------------------------------------- the task */

/* A command that holds the robot at the latest reported position. */
static node_msg_t hold_msg(const node_plan_t *np, const node_session_t *s, uint32_t seq,
                           node_plan_cmd_status_t st)
{
    node_msg_t m;
    m.kind = NODE_MSG_PLAN_CMD;
    m.u.plan_cmd.seq = seq;
    m.u.plan_cmd.t_us = s->t_us;
    m.u.plan_cmd.j = np->j;
    m.u.plan_cmd.dim = np->cfg.planner.dim;
    for (int i = 0; i < 3; i++) {
        m.u.plan_cmd.next[i] = np->X[i];
        m.u.plan_cmd.vt[i] = NV_R(0.0);
    }
    m.u.plan_cmd.status = st;
    m.u.plan_cmd.vt_active = false;
    m.u.plan_cmd.vt_created = false;
    return m;
}

/* Planner error: hold the robot (safe command), then STOP(2) once it is answered. */
static void pl_go_safe(node_plan_t *np, node_session_t *s, node_output_t *out, navctl_status_t err,
                    int64_t now_us)
{
    const node_msg_t m = hold_msg(np, s, s->seq + 1u, NODE_PLAN_CMD_SAFE_ERROR);
    np->planner_error = err;
    node_session_go_safe(s, out, &m, NODE_EXIT_USAGE, now_us);
    out->event = NODE_EV_PLANNER_ERROR;
}

static void pl_start(const void *task, node_run_msg_t *m)
{
    const node_plan_t *np = task;
    m->iteration = (uint32_t)np->cfg.planner.J;
    m->K = (uint32_t)np->cfg.planner.dim;
}

static void pl_first(void *task, node_session_t *s, node_output_t *out, int64_t now_us)
{
    node_plan_t *np = task;
    node_msg_t m = node_session_run_msg(s, NODE_RUN_BEGIN_ITERATION);
    m.u.run.iteration = 1u;
    np->j = 0u;
    node_session_issue(s, out, &m, NODE_BEGIN, now_us);
}

static bool pl_is_answer(const void *task, node_msg_kind_t kind)
{
    (void)task;
    return kind == NODE_MSG_PLAN_STATE;
}

/* A state whose contents the planner can use: dim, finite position, clearances not NaN. */
static bool state_usable(const node_plan_t *np, const node_plan_state_t *st)
{
    return st->dim == np->cfg.planner.dim && finite_n(st->dim, st->position) &&
           !isnan(st->clearance) && !isnan(st->goal_clearance);
}

/* The planner's pass at the reported position (the path already holds it). */
static void plan_pass(node_plan_t *np, node_session_t *s, const node_plan_state_t *st,
                      int64_t now_us, node_output_t *out)
{
    if (st->n_sources > APF_SOURCE_CAPACITY) {
        pl_go_safe(np, s, out, NAVCTL_E_CAPACITY, now_us);
        return;
    }
    apf_step_out_t o;
    const navctl_status_t e = apf_step(&np->planner, np->X, st->sources, (size_t)st->n_sources, &o);
    if (e != NAVCTL_OK) {
        pl_go_safe(np, s, out, e, now_us);
        return;
    }
    if (o.vt_created) { (void)pm_add_vt(&np->pm, o.j); }
    (void)pm_set_iterations(&np->pm, o.j);
    np->j = (uint32_t)o.j;
    if (o.status == APF_MOVING) {
        node_msg_t m = hold_msg(np, s, s->seq + 1u, NODE_PLAN_CMD_MOVING);
        for (int i = 0; i < 3; i++) {
            m.u.plan_cmd.next[i] = o.next[i];
            m.u.plan_cmd.vt[i] = o.vt_active ? o.vt[i] : NV_R(0.0);
        }
        m.u.plan_cmd.vt_active = o.vt_active;
        m.u.plan_cmd.vt_created = o.vt_created;
        node_session_issue(s, out, &m, NODE_RUNNING, now_us);
        return;
    }
    /* terminal: the goal joins the path when reached (SPEC), then the final command */
    np->finished = true;
    np->status = o.status;
    if (o.status == APF_REACHED) {
        if (pm_add_point(&np->pm, np->cfg.goal, np->goal_clearance) != NAVCTL_OK) {
            pl_go_safe(np, s, out, NAVCTL_E_NONFINITE, now_us);
            return;
        }
    }
    node_plan_cmd_status_t cs;
    if (o.status == APF_REACHED) { cs = NODE_PLAN_CMD_REACHED; }
    else if (o.status == APF_STUCK) { cs = NODE_PLAN_CMD_STUCK; }
    else { cs = NODE_PLAN_CMD_MAX_STEPS; }
    node_session_decide(s, (o.status == APF_REACHED) ? (int32_t)NODE_EXIT_DONE : (int32_t)NODE_EXIT_UNREACHED);
    const node_msg_t m = hold_msg(np, s, s->seq + 1u, cs);
    node_session_issue(s, out, &m, NODE_ITER_END, now_us);
    out->event = NODE_EV_ITERATION_END;
}

int node_plan_answer(node_plan_t *np, node_session_t *s, const node_msg_t *in, node_output_t *out,
                     int64_t now_us)
{
    if (in->kind != NODE_MSG_PLAN_STATE) { /* run control other than the START/STOP ACKs */
        node_session_unexpected(s);
        return -1;
    }
    const node_plan_state_t *st = in->u.plan_state;
    const bool begin = s->phase == NODE_BEGIN;
    const bool moved = s->phase == NODE_RUNNING;
    const bool held = s->phase == NODE_ITER_END || s->phase == NODE_SAFE;
    if (!(begin || moved || held) || st->j != np->j) {
        node_session_unexpected(s);
        return -1;
    }
    if (held) { /* the answer to the final or the safe command: contents do not matter */
        node_session_accept(s, st->seq, st->t_us);
        return s->final_code;
    }
    if (!state_usable(np, st)) {
        node_session_malformed(s);
        return -1;
    }
    node_session_accept(s, st->seq, st->t_us);
    for (int i = 0; i < 3; i++) { np->X[i] = (i < st->dim) ? st->position[i] : NV_R(0.0); }
    if (begin) { np->goal_clearance = st->goal_clearance; }
    if (st->collision) {
        if (np->collisions == 0u) { np->first_collision_j = (long)st->j; }
        np->collisions += 1u;
    }
    if (pm_add_point(&np->pm, np->X, st->clearance) != NAVCTL_OK) {
        pl_go_safe(np, s, out, NAVCTL_E_NONFINITE, now_us);
        return -1;
    }
    plan_pass(np, s, st, now_us, out);
    return -1;
}

static void pl_answer(void *task, node_session_t *s, const node_msg_t *in, node_output_t *out,
                      int64_t now_us)
{
    const int code = node_plan_answer(task, s, in, out, now_us);
    if (code >= 0) { node_session_stop(s, out, code, now_us); }
}

static void pl_safe(const void *task, const node_session_t *s, node_safe_reason_t why,
                    uint32_t seq, node_msg_t *cmd)
{
    *cmd = hold_msg(task, s, seq,
                    why == NODE_SAFE_PLANT_LOST ? NODE_PLAN_CMD_SAFE_PLANT_LOST : NODE_PLAN_CMD_SAFE_STOP);
}

static void pl_stop_fields(const void *task, bool abort, node_run_msg_t *stop)
{
    (void)task;
    stop->iteration = 1u;
    if (abort) { stop->iteration = 0u; }
}

static void pl_status(const void *task, node_status_msg_t *st)
{
    const node_plan_t *np = task;
    st->iteration = 1u;
    st->k = np->j;
}

/* Publishes the result and the planner's status. */
static void pl_finish(void *task, node_session_t *s, node_output_t *out)
{
    node_plan_t *np = task;
    node_msg_t m;
    m.kind = NODE_MSG_PLAN_RESULT;
    node_plan_result_in(np, s, &np->result);
    m.u.plan_result = &np->result;
    node_session_push(s, out, &m);
    m.kind = NODE_MSG_STATUS;
    node_session_base_status(s, &m.u.status);
    pl_status(np, &m.u.status);
    node_session_push(s, out, &m);
}

const node_task_ops_t node_plan_ops = {
    pl_start, pl_first, pl_is_answer, pl_answer, pl_safe, pl_stop_fields, pl_finish, pl_status,
    NULL, false
};

/* ---------------------------------------------------------------- the mode's API */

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
    const node_session_config_t sc = { cfg->config_hash, cfg->seq0, cfg->resend_us, cfg->timeout_us };
    node_session_init(&np->s, &sc, &node_plan_ops, np);
    np->j = 0u;
    for (int i = 0; i < 3; i++) { np->X[i] = (i < resolved.dim) ? cfg->start[i] : NV_R(0.0); }
    np->goal_clearance = NV_R(0.0);
    np->status = APF_MOVING;
    np->finished = false;
    np->planner_error = NAVCTL_OK;
    np->collisions = 0u;
    np->first_collision_j = -1;
    np->configured = true;
    return NAVCTL_OK;
}

void node_plan_step(node_plan_t *np, const node_msg_t *in, int64_t now_us, node_output_t *out)
{
    node_session_step((np != NULL && np->configured) ? &np->s : NULL, in, now_us, out);
}

int64_t node_plan_deadline_us(const node_plan_t *np)
{
    return node_session_deadline_us(np != NULL ? &np->s : NULL);
}

bool node_plan_is_done(const node_plan_t *np)
{
    return np != NULL && node_session_is_done(&np->s);
}

int node_plan_exit_code(const node_plan_t *np)
{
    return np != NULL ? node_session_exit_code(&np->s) : -1;
}

void node_plan_result_in(const node_plan_t *np, const node_session_t *s, node_plan_result_t *r)
{
    r->seq = s->seq;
    r->t_us = s->t_us;
    r->exit_code = s->exit_code;
    r->finished = np->finished;
    r->status = np->status;
    r->planner_error = np->planner_error;
    (void)pm_result(&np->pm, &r->metrics);
    r->turn_deg = np->cfg.planner.turn_deg;
    r->vt_steps = np->pm.vt_steps;
    r->collisions = np->collisions;
    r->first_collision_j = np->first_collision_j;
}

void node_plan_get_result(const node_plan_t *np, node_plan_result_t *r)
{
    if (np != NULL && r != NULL) { node_plan_result_in(np, &np->s, r); }
}

void node_plan_get_status(const node_plan_t *np, node_status_msg_t *st)
{
    if (np != NULL && st != NULL) { node_session_status(&np->s, st); }
}

typedef struct {
    node_plan_event_fn fn;
    void *ctx;
    const node_plan_t *np;
} pl_event_t;

static void pl_on_event(void *ctx, node_event_t ev)
{
    const pl_event_t *e = ctx;
    if (e->fn != NULL) { e->fn(e->ctx, e->np, ev); }
}

int node_plan_run(node_plan_t *np, const node_transport_t *tp, node_plan_event_fn on_event,
                  void *ctx)
{
    if (np == NULL || !np->configured) { return NODE_EXIT_USAGE; }
    pl_event_t e = { on_event, ctx, np };
    return node_session_run(&np->s, tp, pl_on_event, &e);
}
