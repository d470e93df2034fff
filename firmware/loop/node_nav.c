/*
 * node_nav.c - the navigation mode of the node (see node_nav.h). Pure: every effect is a
 * message in node_output_t; time comes in as an argument. One session carries both phases:
 * phase 1 is the planner's task (node_plan.h), phase 2 the controller's laps (cfg.ctrl: two
 * section-1 channels here, or node_nav_family.c's).
 */
#include "node_nav.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#define STAGE_PLAN 0
#define STAGE_TRACK 1
#define STAGE_OVER 2

static node_plan_config_t plan_cfg_of(const node_nav_config_t *cfg)
{
    node_plan_config_t pc = cfg->plan;
    pc.config_hash = cfg->config_hash;
    pc.seq0 = cfg->seq0;
    pc.resend_us = cfg->resend_us;
    pc.timeout_us = cfg->timeout_us;
    return pc;
}

/* ---------------------------------------------------------------- section 1's controller */

/* Two section-1 channels (firmware/core/mfac), one per axis, with cfg->tracker. */
static navctl_status_t s1_validate(const node_nav_config_t *cfg, const char **param)
{
    const navctl_status_t s = mfac_validate(&cfg->tracker);
    if (s != NAVCTL_OK) {
        const char *p = navctl_status_param(s);
        *param = p != NULL ? p : "tracker";
    }
    return s;
}

static navctl_status_t s1_configure(node_nav_t *nn, const node_nav_config_t *cfg)
{
    for (int i = 0; i < 2; i++) {
        const navctl_status_t s = mfac_configure(&nn->trk[i], &cfg->tracker);
        if (s != NAVCTL_OK) { return s; }
    }
    return NAVCTL_OK;
}

static navctl_status_t s1_step(node_nav_t *nn, const navctl_real_t y[2],
                               const navctl_real_t yd_next[2], navctl_real_t u_max,
                               navctl_real_t u[2], uint8_t *saturated)
{
    for (int i = 0; i < 2; i++) {
        navctl_status_t e = mfac_step(&nn->trk[i], y[i], yd_next[i], &u[i]);
        if (e == NAVCTL_OK && u_max > NV_R(0.0)) {
            const navctl_real_t raw = u[i];
            e = mfac_saturate(&nn->trk[i], u_max, &u[i]);
            if (u[i] != raw) { *saturated |= (uint8_t)(1u << (unsigned)i); }
        }
        if (e != NAVCTL_OK) { return e; }
    }
    return NAVCTL_OK;
}

static navctl_status_t s1_end_lap(node_nav_t *nn, const navctl_real_t y[2], navctl_real_t mse[2],
                                  navctl_real_t max_abs_e[2])
{
    for (int i = 0; i < 2; i++) {
        navctl_status_t e = mfac_end_iteration(&nn->trk[i], y[i]);
        if (e == NAVCTL_OK) { e = mfac_last_metrics(&nn->trk[i], &mse[i], &max_abs_e[i]); }
        if (e != NAVCTL_OK) { return e; }
    }
    return NAVCTL_OK;
}

/* The controller of cfg: cfg->ctrl, or section 1's two channels when it is NULL. */
static const node_nav_ctrl_ops_t *ctrl_of(const node_nav_config_t *cfg)
{
    static const node_nav_ctrl_ops_t s1_ctrl = { s1_validate, s1_configure, s1_step, s1_end_lap };
    return cfg->ctrl != NULL ? cfg->ctrl : &s1_ctrl;
}

static bool finite_nonneg(navctl_real_t x) { return NV_ISFINITE(x) && x >= NV_R(0.0); }

navctl_status_t node_nav_validate(const node_nav_config_t *cfg, const char **param)
{
    const char *dummy = NULL;
    const char **const pp = (param != NULL) ? param : &dummy;
    *pp = NULL;
    if (cfg == NULL) { return NAVCTL_E_NULL; }
    const node_plan_config_t pc = plan_cfg_of(cfg);
    navctl_status_t s = node_plan_validate(&pc, pp);
    if (s != NAVCTL_OK) { return s; }
    if (cfg->plan.planner.dim != 2) { *pp = "dim"; return NAVCTL_E_P_DIM; }
    if (cfg->plan.planner.J < 1 || (unsigned long)cfg->plan.planner.J + 2UL > NODE_NAV_PATH_CAPACITY) {
        *pp = "J";
        return NAVCTL_E_P_J;
    }
    s = ctrl_of(cfg)->validate(cfg, pp);
    if (s != NAVCTL_OK) { return s; }
    if (cfg->laps < 1u) { *pp = "laps"; return NAVCTL_E_RANGE; }
    if (cfg->profile != RS_PROFILE_UNIFORM && cfg->profile != RS_PROFILE_SMOOTH) {
        *pp = "profile";
        return NAVCTL_E_RANGE;
    }
    if (!finite_nonneg(cfg->u_max)) { *pp = "u_max"; return NAVCTL_E_RANGE; }
    if (!finite_nonneg(cfg->clearance_margin)) { *pp = "margin"; return NAVCTL_E_RANGE; }
    if (!NV_ISFINITE(cfg->diverge_limit) || !(cfg->diverge_limit > NV_R(0.0))) {
        *pp = "diverge_limit";
        return NAVCTL_E_RANGE;
    }
    return NAVCTL_OK;
}

static void lap_clear(node_nav_lap_t *l, uint32_t lap, uint32_t K)
{
    l->seq = 0u;
    l->t_us = 0;
    l->lap = lap;
    l->K = K;
    l->steps = 0u;
    l->status = NODE_NAV_LAP_OK;
    for (int i = 0; i < 2; i++) {
        l->mse[i] = NV_R(0.0);
        l->max_abs_e[i] = NV_R(0.0);
    }
    l->min_clearance = (navctl_real_t)INFINITY;
    l->saturated_steps = 0u;
}

/* ---------------------------------------------------------------- messages */

/* A phase-2 run-control message: every one carries the lap and K. */
static node_msg_t run_msg(const node_nav_t *nn, node_run_kind_t kind)
{
    node_msg_t m = node_session_run_msg(&nn->s, kind);
    m.u.run.iteration = nn->lap;
    m.u.run.K = nn->cfg.tracker.K;
    return m;
}

/* A command that stops the robot where it is (setpoint = the latest position). */
static node_msg_t safe_msg(const node_nav_t *nn, uint32_t seq, node_nav_cmd_status_t st)
{
    node_msg_t m;
    m.kind = NODE_MSG_NAV_CMD;
    m.u.nav_cmd.seq = seq;
    m.u.nav_cmd.t_us = nn->s.t_us;
    m.u.nav_cmd.lap = nn->lap;
    m.u.nav_cmd.k = nn->k;
    for (int i = 0; i < 2; i++) {
        m.u.nav_cmd.u[i] = NV_R(0.0);
        m.u.nav_cmd.setpoint[i] = nn->pos[i];
        m.u.nav_cmd.ref[i] = NV_R(0.0);
    }
    m.u.nav_cmd.status = st;
    m.u.nav_cmd.saturated = 0u;
    return m;
}

static void push_lap(node_nav_t *nn, node_output_t *out)
{
    nn->cur.seq = nn->s.seq;
    nn->cur.t_us = nn->s.t_us;
    nn->last_lap = nn->cur;
    node_msg_t m;
    m.kind = NODE_MSG_NAV_LAP;
    m.u.nav_lap = nn->cur;
    node_session_push(&nn->s, out, &m);
}

static void begin_lap(node_nav_t *nn, node_output_t *out, int64_t now_us)
{
    nn->k = 1u;
    lap_clear(&nn->cur, nn->lap, nn->cfg.tracker.K);
    const node_msg_t m = run_msg(nn, NODE_RUN_BEGIN_ITERATION);
    node_session_issue(&nn->s, out, &m, NODE_BEGIN, now_us);
}

/* Stops the robot (safe command with status st), reports the lap, then STOP(code) once the
 * safe command is answered. */
static void nv_go_safe(node_nav_t *nn, node_output_t *out, node_nav_cmd_status_t st,
                    node_nav_lap_status_t lap_status, int32_t code, node_event_t ev, int64_t now_us)
{
    nn->cur.status = lap_status;
    push_lap(nn, out);
    const node_msg_t m = safe_msg(nn, nn->s.seq + 1u, st);
    node_session_go_safe(&nn->s, out, &m, code, now_us);
    out->event = ev;
}

static void tracker_error(node_nav_t *nn, node_output_t *out, navctl_status_t e, int64_t now_us)
{
    nn->tracker_status = e;
    nv_go_safe(nn, out, NODE_NAV_CMD_SAFE_ERROR, NODE_NAV_LAP_ERROR, NODE_EXIT_DIVERGED,
            NODE_EV_TRACKER_ERROR, now_us);
}

/* ---------------------------------------------------------------- phase 1: planning */

/* Appends to nn->path the points the planner's path gained in the last answer. */
static void capture_path(node_nav_t *nn)
{
    const pm_t *pm = &nn->planner.pm;
    if (pm->n_points == (size_t)nn->n_path + 2u && nn->n_path + 2u <= NODE_NAV_PATH_CAPACITY) {
        /* the reported position and the goal joined the path in one step */
        nn->path[nn->n_path][0] = nn->planner.X[0];
        nn->path[nn->n_path][1] = nn->planner.X[1];
        nn->n_path += 1u;
    }
    if (pm->n_points == (size_t)nn->n_path + 1u && nn->n_path < NODE_NAV_PATH_CAPACITY) {
        nn->path[nn->n_path][0] = pm->last[0];
        nn->path[nn->n_path][1] = pm->last[1];
        nn->n_path += 1u;
    }
}

/* The recorded path as the resampler takes it (read-only view of nn->path). */
static const navctl_real_t (*path_of(const node_nav_t *nn))[2] { return nn->path; }

/* The plan reached the goal: build the reference, publish the plan's result, begin lap 1. */
static void hand_over(node_nav_t *nn, node_output_t *out, int64_t now_us)
{
    const navctl_status_t e = rs_resample(path_of(nn), nn->n_path,
                                          nn->cfg.tracker.K, nn->cfg.profile, nn->ref_x,
                                          nn->ref_y, NODE_NAV_K_CAPACITY + 1u);
    if (e != NAVCTL_OK) { /* degenerate path: the run ends as a usage error */
        nn->tracker_status = e;
        node_session_stop(&nn->s, out, NODE_EXIT_USAGE, now_us);
        return;
    }
    (void)rs_path_length(path_of(nn), nn->n_path, &nn->path_length);
    node_plan_result_in(&nn->planner, &nn->s, &nn->plan_result);
    nn->plan_result.seq = nn->s.seq + 1u; /* the seq of the request that follows */
    nn->plan_result.exit_code = NODE_EXIT_DONE;
    node_msg_t r;
    r.kind = NODE_MSG_PLAN_RESULT;
    r.u.plan_result = &nn->plan_result;
    node_session_push(&nn->s, out, &r);
    nn->stage = STAGE_TRACK;
    nn->lap = 1u;
    begin_lap(nn, out, now_us);
    out->event = NODE_EV_STARTED;
}

/* ---------------------------------------------------------------- phase 2: tracking */

/* The ACK of END_ITERATION: the next lap or STOP(0). */
static void nv_on_ack(node_nav_t *nn, const node_run_msg_t *r, int64_t now_us, node_output_t *out)
{
    if (r->kind != NODE_RUN_ACK || nn->s.phase != NODE_ITER_END) {
        node_session_unexpected(&nn->s);
        return;
    }
    node_session_accept(&nn->s, r->seq, nn->s.t_us);
    nn->laps_done += 1u;
    if (nn->lap >= nn->cfg.laps) {
        node_session_stop(&nn->s, out, NODE_EXIT_DONE, now_us);
        return;
    }
    nn->lap += 1u;
    begin_lap(nn, out, now_us);
}

static navctl_real_t rabs(navctl_real_t x) { return x < NV_R(0.0) ? -x : x; }

/* The end of a lap: both channels end their iteration, the lap is reported, END_ITERATION. */
static void end_lap(node_nav_t *nn, const navctl_real_t *y, int64_t now_us, node_output_t *out)
{
    const navctl_status_t e = ctrl_of(&nn->cfg)->end_lap(nn, y, nn->cur.mse, nn->cur.max_abs_e);
    if (e != NAVCTL_OK) {
        tracker_error(nn, out, e, now_us);
        return;
    }
    push_lap(nn, out);
    node_msg_t m = run_msg(nn, NODE_RUN_END_ITERATION);
    m.u.run.mse = nn->cur.mse[0] + nn->cur.mse[1];
    m.u.run.max_abs_e = nn->cur.max_abs_e[0] > nn->cur.max_abs_e[1] ? nn->cur.max_abs_e[0]
                                                                     : nn->cur.max_abs_e[1];
    node_session_issue(&nn->s, out, &m, NODE_ITER_END, now_us);
    out->event = NODE_EV_ITERATION_END;
}

/* One tracking step at the reported state (k <= K): commands for step k. */
static void track_step(node_nav_t *nn, const navctl_real_t *y, int64_t now_us, node_output_t *out)
{
    const uint32_t k = nn->k;
    node_msg_t m = safe_msg(nn, nn->s.seq + 1u, NODE_NAV_CMD_OK);
    node_nav_cmd_t *c = &m.u.nav_cmd;
    const navctl_real_t ref[2] = { nn->ref_x[k], nn->ref_y[k] }; /* sample k+1 */
    const navctl_real_t yd_next[2] = { ref[0] - nn->start[0], ref[1] - nn->start[1] };
    navctl_real_t u[2] = { NV_R(0.0), NV_R(0.0) };
    const navctl_status_t e = ctrl_of(&nn->cfg)->step(nn, y, yd_next, nn->cfg.u_max, u, &c->saturated);
    if (e != NAVCTL_OK) {
        tracker_error(nn, out, e, now_us);
        return;
    }
    for (int i = 0; i < 2; i++) {
        c->u[i] = u[i];
        c->ref[i] = ref[i];
        c->setpoint[i] = nn->cfg.ref_feedforward ? ref[i] + u[i] : nn->start[i] + u[i];
    }
    if (c->saturated != 0u) { nn->cur.saturated_steps += 1u; }
    node_session_issue(&nn->s, out, &m, NODE_RUNNING, now_us);
    nn->k = k + 1u;
}

static void on_state(node_nav_t *nn, const node_nav_state_t *st, int64_t now_us, node_output_t *out)
{
    node_session_t *s = &nn->s;
    if (s->phase == NODE_SAFE) { /* the answer to the safe command */
        node_session_safe_answered(s, out, st->seq, st->t_us, now_us);
        return;
    }
    if ((s->phase != NODE_BEGIN && s->phase != NODE_RUNNING) || st->lap != nn->lap ||
        st->k != nn->k) {
        node_session_unexpected(s);
        return;
    }
    node_session_accept(s, st->seq, st->t_us);
    nn->cur.steps += 1u;
    const bool finite = NV_ISFINITE(st->position[0]) && NV_ISFINITE(st->position[1]);
    if (finite) {
        nn->pos[0] = st->position[0];
        nn->pos[1] = st->position[1];
    }
    const navctl_real_t c = st->clearance;
    if (!isnan(c)) {
        if (c < nn->cur.min_clearance) { nn->cur.min_clearance = c; }
        if (c < nn->min_clearance) { nn->min_clearance = c; }
    }
    if (st->collision) { nn->collisions += 1u; }
    if (st->collision || (!isnan(c) && c < NV_R(0.0))) {
        nv_go_safe(nn, out, NODE_NAV_CMD_SAFE_SAFETY, NODE_NAV_LAP_COLLISION, NODE_NAV_EXIT_SAFETY,
                NODE_EV_SAFETY_STOP, now_us);
        return;
    }
    if (isnan(c) || c < nn->cfg.clearance_margin) {
        nv_go_safe(nn, out, NODE_NAV_CMD_SAFE_SAFETY, NODE_NAV_LAP_SAFETY, NODE_NAV_EXIT_SAFETY,
                NODE_EV_SAFETY_STOP, now_us);
        return;
    }
    const navctl_real_t y[2] = { st->position[0] - nn->start[0], st->position[1] - nn->start[1] };
    if (!finite || rabs(y[0]) > nn->cfg.diverge_limit || rabs(y[1]) > nn->cfg.diverge_limit) {
        tracker_error(nn, out, NAVCTL_E_NONFINITE, now_us);
        return;
    }
    if (nn->k <= nn->cfg.tracker.K) {
        track_step(nn, y, now_us, out);
    } else {
        end_lap(nn, y, now_us, out);
    }
}

/* ---------------------------------------------------------------- the task */

static void nv_start(const void *task, node_run_msg_t *m)
{
    const node_nav_t *nn = task;
    node_plan_ops.start(&nn->planner, m);
}

static void nv_first(void *task, node_session_t *s, node_output_t *out, int64_t now_us)
{
    node_nav_t *nn = task;
    node_plan_ops.first(&nn->planner, s, out, now_us);
}

static bool nv_is_answer(const void *task, node_msg_kind_t kind)
{
    const node_nav_t *nn = task;
    return kind == NODE_MSG_PLAN_STATE || (nn->stage == STAGE_TRACK && kind == NODE_MSG_NAV_STATE);
}

static void nv_answer(void *task, node_session_t *s, const node_msg_t *in, node_output_t *out,
                      int64_t now_us)
{
    node_nav_t *nn = task;
    if (nn->stage == STAGE_PLAN) {
        const int code = node_plan_answer(&nn->planner, s, in, out, now_us);
        capture_path(nn);
        if (code == NODE_EXIT_DONE) { hand_over(nn, out, now_us); }
        else if (code > 0) { node_session_stop(s, out, code, now_us); }
        else { /* the plan goes on */ }
        return;
    }
    if (in->kind == NODE_MSG_RUN) { nv_on_ack(nn, &in->u.run, now_us, out); }
    else if (in->kind == NODE_MSG_NAV_STATE) { on_state(nn, &in->u.nav_state, now_us, out); }
    else { node_session_count_mismatch(s, in->u.plan_state->seq); } /* a planner state now */
}

static void nv_safe(const void *task, const node_session_t *s, node_safe_reason_t why,
                    uint32_t seq, node_msg_t *cmd)
{
    const node_nav_t *nn = task;
    if (nn->stage == STAGE_PLAN) {
        node_plan_ops.safe(&nn->planner, s, why, seq, cmd);
    } else {
        *cmd = safe_msg(nn, seq, why == NODE_SAFE_PLANT_LOST ? NODE_NAV_CMD_SAFE_PLANT_LOST
                                                             : NODE_NAV_CMD_SAFE_STOP);
    }
}

/* Phase 1's STOPs are the planner's, except the one after a transport error, which (as in the
 * first release) is a phase-2 message at the time of phase 2 (0 while planning). */
static void nv_stop_fields(const void *task, bool abort, node_run_msg_t *stop)
{
    const node_nav_t *nn = task;
    if (nn->stage == STAGE_PLAN && !abort) {
        node_plan_ops.stop_fields(&nn->planner, abort, stop);
        return;
    }
    stop->iteration = nn->lap;
    stop->K = nn->cfg.tracker.K;
    if (nn->stage == STAGE_PLAN) { stop->t_us = 0; }
}

static void add_counters(node_counters_t *a, const node_counters_t *b)
{
    a->rx += b->rx;
    a->tx += b->tx;
    a->resends += b->resends;
    a->duplicates += b->duplicates;
    a->stale += b->stale;
    a->unexpected += b->unexpected;
    a->malformed += b->malformed;
    a->timeouts += b->timeouts;
}

static void nv_status(const void *task, node_status_msg_t *st)
{
    const node_nav_t *nn = task;
    const bool planning = nn->stage == STAGE_PLAN;
    st->iteration = planning ? 0u : nn->lap;
    st->k = planning ? nn->planner.j : nn->k;
    add_counters(&st->counters, &nn->counters);
}

/* A run that ends while planning publishes what the planner mode publishes (but after a
 * transport error only the navigation status, at the time of phase 2); phase 2 the status. */
static void nv_finish(void *task, node_session_t *s, node_output_t *out)
{
    node_nav_t *nn = task;
    const bool planning = nn->stage == STAGE_PLAN;
    nn->stage = STAGE_OVER;
    if (planning && s->exit_code != NODE_EXIT_TRANSPORT) {
        node_plan_ops.finish(&nn->planner, s, out);
        return;
    }
    node_msg_t m;
    m.kind = NODE_MSG_STATUS;
    node_session_status(s, &m.u.status);
    if (planning) { m.u.status.t_us = 0; }
    node_session_push(s, out, &m);
}

/* Phase 1 hands the session only the planner's inputs; after the run, inputs are only counted. */
static bool nv_filter(void *task, const node_session_t *s, const node_msg_t *in)
{
    node_nav_t *nn = task;
    (void)s;
    const node_msg_kind_t kind = in->kind;
    if (kind == NODE_MSG_NONE || kind == NODE_MSG_BEGIN || kind == NODE_MSG_TRANSPORT_ERROR) {
        return nn->stage == STAGE_OVER && kind != NODE_MSG_TRANSPORT_ERROR;
    }
    if (nn->stage == STAGE_OVER) {
        nn->counters.rx += 1u;
        return true;
    }
    if (nn->stage == STAGE_PLAN && kind != NODE_MSG_RUN && kind != NODE_MSG_PLAN_STATE) {
        nn->counters.rx += 1u;
        if (kind == NODE_MSG_MALFORMED) { nn->counters.malformed += 1u; }
        else { nn->counters.unexpected += 1u; }
        return true;
    }
    return false;
}

/* ---------------------------------------------------------------- the mode's API */

navctl_status_t node_nav_configure(node_nav_t *nn, const node_nav_config_t *cfg)
{
    if (nn == NULL) { return NAVCTL_E_NULL; }
    navctl_status_t s = node_nav_validate(cfg, NULL);
    if (s != NAVCTL_OK) { return s; }
    const node_plan_config_t pc = plan_cfg_of(cfg);
    s = node_plan_configure(&nn->planner, &pc);
    if (s != NAVCTL_OK) { return s; }
    s = ctrl_of(cfg)->configure(nn, cfg);
    if (s != NAVCTL_OK) { return s; }
    nn->cfg = *cfg;
    nn->stage = STAGE_PLAN;
    nn->n_path = 0u;
    nn->start[0] = cfg->plan.start[0];
    nn->start[1] = cfg->plan.start[1];
    nn->path_length = NV_R(0.0);
    const node_session_config_t sc = { cfg->config_hash, cfg->seq0, cfg->resend_us, cfg->timeout_us };
    static const node_task_ops_t ops = {
        nv_start, nv_first, nv_is_answer, nv_answer, nv_safe, nv_stop_fields, nv_finish, nv_status,
        nv_filter, true
    };
    node_session_init(&nn->s, &sc, &ops, nn);
    nn->lap = 1u;
    nn->k = 1u;
    nn->pos[0] = nn->start[0];
    nn->pos[1] = nn->start[1];
    lap_clear(&nn->cur, 1u, cfg->tracker.K);
    lap_clear(&nn->last_lap, 0u, cfg->tracker.K);
    nn->laps_done = 0u;
    nn->collisions = 0u;
    nn->min_clearance = (navctl_real_t)INFINITY;
    nn->tracker_status = NAVCTL_OK;
    const node_counters_t zero = { 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u };
    nn->counters = zero;
    nn->configured = true;
    return NAVCTL_OK;
}

void node_nav_step(node_nav_t *nn, const node_msg_t *in, int64_t now_us, node_output_t *out)
{
    node_session_step((nn != NULL && nn->configured) ? &nn->s : NULL, in, now_us, out);
}

int64_t node_nav_deadline_us(const node_nav_t *nn)
{
    return (nn != NULL && nn->configured) ? node_session_deadline_us(&nn->s) : INT64_MAX;
}

bool node_nav_is_done(const node_nav_t *nn)
{
    return nn != NULL && nn->configured && nn->stage == STAGE_OVER;
}

int node_nav_exit_code(const node_nav_t *nn)
{
    return node_nav_is_done(nn) ? (int)nn->s.exit_code : -1;
}

void node_nav_get_status(const node_nav_t *nn, node_status_msg_t *st)
{
    if (nn != NULL && st != NULL) { node_session_status(&nn->s, st); }
}

typedef struct {
    node_nav_event_fn fn;
    void *ctx;
    const node_nav_t *nn;
} nv_event_t;

static void nv_on_event(void *ctx, node_event_t ev)
{
    const nv_event_t *e = ctx;
    if (e->fn != NULL) { e->fn(e->ctx, e->nn, ev); }
}

int node_nav_run(node_nav_t *nn, const node_transport_t *tp, node_nav_event_fn on_event, void *ctx)
{
    if (nn == NULL || !nn->configured) { return NODE_EXIT_USAGE; }
    nv_event_t e = { on_event, ctx, nn };
    return node_session_run(&nn->s, tp, nv_on_event, &e);
}
