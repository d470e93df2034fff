/*
 * node_nav.c - the navigation mode of the node (see node_nav.h). Pure: every effect is a
 * message in node_nav_output_t; time comes in as an argument. Phase 1 delegates to node_plan;
 * phase 2's protocol handling mirrors node.c / node_plan.c rule for rule.
 */
#include "node_nav.h"
#include "lockstep.h"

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
    s = mfac_validate(&cfg->tracker);
    if (s != NAVCTL_OK) {
        const char *p = navctl_status_param(s);
        *pp = p != NULL ? p : "tracker";
        return s;
    }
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

navctl_status_t node_nav_configure(node_nav_t *nn, const node_nav_config_t *cfg)
{
    if (nn == NULL) { return NAVCTL_E_NULL; }
    navctl_status_t s = node_nav_validate(cfg, NULL);
    if (s != NAVCTL_OK) { return s; }
    const node_plan_config_t pc = plan_cfg_of(cfg);
    s = node_plan_configure(&nn->planner, &pc);
    if (s != NAVCTL_OK) { return s; }
    for (int i = 0; i < 2; i++) {
        s = mfac_configure(&nn->trk[i], &cfg->tracker);
        if (s != NAVCTL_OK) { return s; }
    }
    nn->cfg = *cfg;
    nn->stage = STAGE_PLAN;
    nn->n_path = 0u;
    nn->start[0] = cfg->plan.start[0];
    nn->start[1] = cfg->plan.start[1];
    nn->path_length = NV_R(0.0);
    nn->phase = NODE_IDLE;
    nn->seq = cfg->seq0;
    nn->answered_any = false;
    nn->prev_seq = 0u;
    nn->request.kind = NODE_NAV_MSG_NONE;
    nn->sent_us = 0;
    nn->last_tx_us = 0;
    nn->lap = 1u;
    nn->k = 1u;
    nn->t_us = 0;
    nn->final_code = -1;
    nn->exit_code = -1;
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

/* ---------------------------------------------------------------- output helpers */

static void out_clear(node_nav_output_t *out)
{
    out->n_msgs = 0u;
    out->resend = false;
    out->event = NODE_EV_NONE;
}

static void out_push(node_nav_t *nn, node_nav_output_t *out, const node_nav_msg_t *m)
{
    if (out->n_msgs < NODE_NAV_MAX_OUT) {
        out->msgs[out->n_msgs] = *m;
        out->n_msgs += 1u;
        nn->counters.tx += 1u;
    }
}

static node_nav_msg_t run_msg(const node_nav_t *nn, uint32_t seq, node_run_kind_t kind)
{
    node_nav_msg_t m;
    m.kind = NODE_NAV_MSG_RUN;
    m.u.run.seq = seq;
    m.u.run.t_us = nn->t_us;
    m.u.run.kind = kind;
    m.u.run.config_hash = 0u;
    m.u.run.iteration = nn->lap;
    m.u.run.K = nn->cfg.tracker.K;
    m.u.run.code = 0;
    m.u.run.mse = NV_R(0.0);
    m.u.run.max_abs_e = NV_R(0.0);
    return m;
}

/* A command that stops the robot where it is (setpoint = the latest position). */
static node_nav_msg_t safe_msg(const node_nav_t *nn, uint32_t seq, node_nav_cmd_status_t st)
{
    node_nav_msg_t m;
    m.kind = NODE_NAV_MSG_CMD;
    m.u.cmd.seq = seq;
    m.u.cmd.t_us = nn->t_us;
    m.u.cmd.lap = nn->lap;
    m.u.cmd.k = nn->k;
    for (int i = 0; i < 2; i++) {
        m.u.cmd.u[i] = NV_R(0.0);
        m.u.cmd.setpoint[i] = nn->pos[i];
        m.u.cmd.ref[i] = NV_R(0.0);
    }
    m.u.cmd.status = st;
    m.u.cmd.saturated = 0u;
    return m;
}

static void issue(node_nav_t *nn, node_nav_output_t *out, const node_nav_msg_t *m,
                  node_phase_t phase, int64_t now_us)
{
    nn->seq += 1u;
    nn->request = *m;
    nn->sent_us = now_us;
    nn->last_tx_us = now_us;
    nn->phase = phase;
    out_push(nn, out, m);
}

static void issue_stop(node_nav_t *nn, node_nav_output_t *out, int32_t code, int64_t now_us)
{
    node_nav_msg_t m = run_msg(nn, nn->seq + 1u, NODE_RUN_STOP);
    m.u.run.code = code;
    nn->final_code = code;
    issue(nn, out, &m, NODE_STOPPING, now_us);
}

static void push_status(node_nav_t *nn, node_nav_output_t *out)
{
    node_nav_msg_t s;
    s.kind = NODE_NAV_MSG_STATUS;
    node_nav_get_status(nn, &s.u.status);
    out_push(nn, out, &s);
}

static void finish(node_nav_t *nn, node_nav_output_t *out, int32_t code)
{
    nn->phase = NODE_DONE;
    nn->stage = STAGE_OVER;
    nn->final_code = code;
    nn->exit_code = code;
    nn->request.kind = NODE_NAV_MSG_NONE;
    push_status(nn, out);
}

static void push_lap(node_nav_t *nn, node_nav_output_t *out)
{
    nn->cur.seq = nn->seq;
    nn->cur.t_us = nn->t_us;
    nn->last_lap = nn->cur;
    node_nav_msg_t m;
    m.kind = NODE_NAV_MSG_LAP;
    m.u.lap = nn->cur;
    out_push(nn, out, &m);
}

/* Stops the robot (safe command with status st), reports the lap, then STOP(code) once the
 * safe command is answered. */
static void go_safe(node_nav_t *nn, node_nav_output_t *out, node_nav_cmd_status_t st,
                    node_nav_lap_status_t lap_status, int32_t code, int64_t now_us)
{
    nn->cur.status = lap_status;
    push_lap(nn, out);
    const node_nav_msg_t m = safe_msg(nn, nn->seq + 1u, st);
    nn->final_code = code;
    issue(nn, out, &m, NODE_SAFE, now_us);
}

/* ---------------------------------------------------------------- phase 1: planning */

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

static bool is_stop(const node_nav_msg_t *m)
{
    return m->kind == NODE_NAV_MSG_PLAN && m->u.plan.kind == NODE_PLAN_MSG_RUN &&
           m->u.plan.u.run.kind == NODE_RUN_STOP;
}

/* The recorded path as the resampler takes it (read-only view of nn->path). */
static const navctl_real_t (*path_of(const node_nav_t *nn))[2] { return nn->path; }

/* The plan reached the goal: drop the planner's STOP, build the reference, begin lap 1. */
static void hand_over(node_nav_t *nn, node_nav_output_t *out, int64_t now_us)
{
    const navctl_status_t s = rs_resample(path_of(nn), nn->n_path,
                                          nn->cfg.tracker.K, nn->cfg.profile, nn->ref_x,
                                          nn->ref_y, NODE_NAV_K_CAPACITY + 1u);
    if (s != NAVCTL_OK) { /* degenerate path: let the planner's STOP go, as a usage error */
        nn->tracker_status = s;
        nn->planner.final_code = NODE_EXIT_USAGE;
        for (uint32_t i = 0u; i < out->n_msgs; ++i) {
            if (is_stop(&out->msgs[i])) { out->msgs[i].u.plan.u.run.code = NODE_EXIT_USAGE; }
        }
        return;
    }
    (void)rs_path_length(path_of(nn), nn->n_path, &nn->path_length);
    uint32_t w = 0u;
    for (uint32_t i = 0u; i < out->n_msgs; ++i) {
        if (!is_stop(&out->msgs[i])) {
            out->msgs[w] = out->msgs[i];
            w += 1u;
        }
    }
    if (w < out->n_msgs) { nn->planner.counters.tx -= 1u; }
    out->n_msgs = w;
    node_nav_msg_t r;
    r.kind = NODE_NAV_MSG_PLAN;
    r.u.plan.kind = NODE_PLAN_MSG_RESULT;
    node_plan_get_result(&nn->planner, &r.u.plan.u.result);
    r.u.plan.u.result.exit_code = NODE_EXIT_DONE;
    out_push(nn, out, &r);
    nn->stage = STAGE_TRACK;
    nn->seq = nn->planner.seq - 1u; /* the unsent STOP's number is the next request's */
    nn->answered_any = nn->planner.answered_any;
    nn->prev_seq = nn->planner.prev_seq;
    nn->t_us = nn->planner.t_us;
    nn->lap = 1u;
    nn->k = 1u;
    lap_clear(&nn->cur, 1u, nn->cfg.tracker.K);
    const node_nav_msg_t m = run_msg(nn, nn->seq + 1u, NODE_RUN_BEGIN_ITERATION);
    issue(nn, out, &m, NODE_BEGIN, now_us);
    out->event = NODE_EV_STARTED;
}

static void plan_step(node_nav_t *nn, const node_plan_in_t *in, int64_t now_us,
                      node_nav_output_t *out)
{
    node_plan_output_t po;
    node_plan_step(&nn->planner, in, now_us, &po);
    for (uint32_t i = 0u; i < po.n_msgs && out->n_msgs < NODE_NAV_MAX_OUT; ++i) {
        out->msgs[out->n_msgs].kind = NODE_NAV_MSG_PLAN;
        out->msgs[out->n_msgs].u.plan = po.msgs[i];
        out->n_msgs += 1u;
    }
    out->resend = po.resend;
    out->event = po.event;
    capture_path(nn);
    const node_plan_t *np = &nn->planner;
    if (np->phase == NODE_STOPPING && np->finished && np->status == APF_REACHED &&
        np->final_code == NODE_EXIT_DONE && nn->tracker_status == NAVCTL_OK &&
        out->n_msgs > 0u && is_stop(&out->msgs[out->n_msgs - 1u])) {
        hand_over(nn, out, now_us);
        return;
    }
    if (node_plan_is_done(np)) {
        nn->stage = STAGE_OVER;
        nn->phase = NODE_DONE;
        nn->exit_code = np->exit_code;
        nn->final_code = np->exit_code;
    }
}

/* ---------------------------------------------------------------- phase 2: tracking */

static void count_mismatched_seq(node_nav_t *nn, uint32_t seq)
{
    lockstep_count_mismatched(&nn->counters, nn->answered_any, nn->prev_seq, seq, nn->seq);
}

static bool waiting(const node_nav_t *nn)
{
    return nn->stage == STAGE_TRACK && nn->phase != NODE_IDLE && nn->phase != NODE_DONE;
}

static void accept_answer(node_nav_t *nn, uint32_t seq, int64_t t_us)
{
    nn->prev_seq = seq;
    nn->answered_any = true;
    nn->t_us = t_us;
}

static void on_ack(node_nav_t *nn, const node_run_msg_t *r, int64_t now_us, node_nav_output_t *out)
{
    if (!waiting(nn) || r->seq != nn->seq) { count_mismatched_seq(nn, r->seq); return; }
    if (r->kind != NODE_RUN_ACK || (nn->phase != NODE_ITER_END && nn->phase != NODE_STOPPING)) {
        nn->counters.unexpected += 1u;
        return;
    }
    accept_answer(nn, r->seq, nn->t_us);
    if (nn->phase == NODE_STOPPING) {
        finish(nn, out, nn->final_code);
        out->event = NODE_EV_DONE;
        return;
    }
    nn->laps_done += 1u;
    if (nn->lap >= nn->cfg.laps) {
        issue_stop(nn, out, NODE_EXIT_DONE, now_us);
        return;
    }
    nn->lap += 1u;
    nn->k = 1u;
    lap_clear(&nn->cur, nn->lap, nn->cfg.tracker.K);
    const node_nav_msg_t m = run_msg(nn, nn->seq + 1u, NODE_RUN_BEGIN_ITERATION);
    issue(nn, out, &m, NODE_BEGIN, now_us);
}

static navctl_real_t rabs(navctl_real_t x) { return x < NV_R(0.0) ? -x : x; }

/* The end of a lap: both channels end their iteration, the lap is reported, END_ITERATION. */
static void end_lap(node_nav_t *nn, const navctl_real_t *y, int64_t now_us, node_nav_output_t *out)
{
    for (int i = 0; i < 2; i++) {
        navctl_status_t s = mfac_end_iteration(&nn->trk[i], y[i]);
        if (s == NAVCTL_OK) { s = mfac_last_metrics(&nn->trk[i], &nn->cur.mse[i], &nn->cur.max_abs_e[i]); }
        if (s != NAVCTL_OK) {
            nn->tracker_status = s;
            go_safe(nn, out, NODE_NAV_CMD_SAFE_ERROR, NODE_NAV_LAP_ERROR, NODE_EXIT_DIVERGED, now_us);
            out->event = NODE_EV_TRACKER_ERROR;
            return;
        }
    }
    push_lap(nn, out);
    node_nav_msg_t m = run_msg(nn, nn->seq + 1u, NODE_RUN_END_ITERATION);
    m.u.run.mse = nn->cur.mse[0] + nn->cur.mse[1];
    m.u.run.max_abs_e = nn->cur.max_abs_e[0] > nn->cur.max_abs_e[1] ? nn->cur.max_abs_e[0]
                                                                     : nn->cur.max_abs_e[1];
    issue(nn, out, &m, NODE_ITER_END, now_us);
    out->event = NODE_EV_ITERATION_END;
}

/* One tracking step at the reported state (k <= K): commands for step k. */
static void track_step(node_nav_t *nn, const navctl_real_t *y, int64_t now_us, node_nav_output_t *out)
{
    const uint32_t k = nn->k;
    node_nav_msg_t m = safe_msg(nn, nn->seq + 1u, NODE_NAV_CMD_OK);
    const navctl_real_t ref[2] = { nn->ref_x[k], nn->ref_y[k] }; /* sample k+1 */
    for (int i = 0; i < 2; i++) {
        const navctl_real_t yd_next = ref[i] - nn->start[i];
        navctl_real_t u = NV_R(0.0);
        navctl_status_t s = mfac_step(&nn->trk[i], y[i], yd_next, &u);
        if (s == NAVCTL_OK && nn->cfg.u_max > NV_R(0.0)) {
            const navctl_real_t raw = u;
            s = mfac_saturate(&nn->trk[i], nn->cfg.u_max, &u);
            if (u != raw) { m.u.cmd.saturated |= (uint8_t)(1u << (unsigned)i); }
        }
        if (s != NAVCTL_OK) {
            nn->tracker_status = s;
            go_safe(nn, out, NODE_NAV_CMD_SAFE_ERROR, NODE_NAV_LAP_ERROR, NODE_EXIT_DIVERGED, now_us);
            out->event = NODE_EV_TRACKER_ERROR;
            return;
        }
        m.u.cmd.u[i] = u;
        m.u.cmd.ref[i] = ref[i];
        m.u.cmd.setpoint[i] = nn->cfg.ref_feedforward ? ref[i] + u : nn->start[i] + u;
    }
    if (m.u.cmd.saturated != 0u) { nn->cur.saturated_steps += 1u; }
    issue(nn, out, &m, NODE_RUNNING, now_us);
    nn->k = k + 1u;
}

static void on_state(node_nav_t *nn, const node_nav_state_t *st, int64_t now_us, node_nav_output_t *out)
{
    if (!waiting(nn) || st->seq != nn->seq) { count_mismatched_seq(nn, st->seq); return; }
    if (nn->phase == NODE_SAFE) { /* the answer to the safe command */
        accept_answer(nn, st->seq, st->t_us);
        issue_stop(nn, out, nn->final_code, now_us);
        return;
    }
    if ((nn->phase != NODE_BEGIN && nn->phase != NODE_RUNNING) || st->lap != nn->lap ||
        st->k != nn->k) {
        nn->counters.unexpected += 1u;
        return;
    }
    accept_answer(nn, st->seq, st->t_us);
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
        go_safe(nn, out, NODE_NAV_CMD_SAFE_SAFETY, NODE_NAV_LAP_COLLISION, NODE_NAV_EXIT_SAFETY, now_us);
        out->event = NODE_EV_DIVERGED;
        return;
    }
    if (isnan(c) || c < nn->cfg.clearance_margin) {
        go_safe(nn, out, NODE_NAV_CMD_SAFE_SAFETY, NODE_NAV_LAP_SAFETY, NODE_NAV_EXIT_SAFETY, now_us);
        out->event = NODE_EV_DIVERGED;
        return;
    }
    const navctl_real_t y[2] = { st->position[0] - nn->start[0], st->position[1] - nn->start[1] };
    if (!finite || rabs(y[0]) > nn->cfg.diverge_limit || rabs(y[1]) > nn->cfg.diverge_limit) {
        nn->tracker_status = NAVCTL_E_NONFINITE;
        go_safe(nn, out, NODE_NAV_CMD_SAFE_ERROR, NODE_NAV_LAP_ERROR, NODE_EXIT_DIVERGED, now_us);
        out->event = NODE_EV_TRACKER_ERROR;
        return;
    }
    if (nn->k <= nn->cfg.tracker.K) {
        track_step(nn, y, now_us, out);
    } else {
        end_lap(nn, y, now_us, out);
    }
}

static void on_tick(node_nav_t *nn, int64_t now_us, node_nav_output_t *out)
{
    if (!waiting(nn)) { return; }
    if (now_us - nn->sent_us >= nn->cfg.timeout_us) {
        nn->counters.timeouts += 1u;
        if (nn->phase == NODE_SAFE || nn->phase == NODE_STOPPING) {
            if (nn->phase == NODE_SAFE) {
                const node_nav_msg_t m0 = run_msg(nn, nn->seq + 1u, NODE_RUN_STOP);
                node_nav_msg_t m = m0;
                m.u.run.code = nn->final_code;
                nn->seq += 1u;
                out_push(nn, out, &m);
            }
            finish(nn, out, nn->final_code);
            out->event = NODE_EV_STOP_UNACKED;
            return;
        }
        const node_nav_msg_t safe = safe_msg(nn, nn->seq + 1u, NODE_NAV_CMD_SAFE_PLANT_LOST);
        out_push(nn, out, &safe);
        node_nav_msg_t stop = run_msg(nn, nn->seq + 2u, NODE_RUN_STOP);
        stop.u.run.code = NODE_EXIT_PLANT_LOST;
        out_push(nn, out, &stop);
        nn->seq += 2u;
        finish(nn, out, NODE_EXIT_PLANT_LOST);
        out->event = NODE_EV_PLANT_LOST;
        return;
    }
    if (lockstep_resend_due(&nn->last_tx_us, now_us, nn->cfg.resend_us, &nn->counters)) {
        out_push(nn, out, &nn->request);
        out->resend = true;
    }
}

void node_nav_step(node_nav_t *nn, const node_nav_in_t *in, int64_t now_us, node_nav_output_t *out)
{
    if (out == NULL) { return; }
    out_clear(out);
    if (nn == NULL || !nn->configured) { return; }
    const node_nav_msg_kind_t kind = in != NULL ? in->kind : NODE_NAV_MSG_NONE;
    if (nn->stage == STAGE_PLAN) {
        if (kind == NODE_NAV_MSG_NONE) {
            plan_step(nn, NULL, now_us, out);
        } else if (kind == NODE_NAV_MSG_BEGIN) {
            node_plan_in_t b;
            b.kind = NODE_PLAN_MSG_BEGIN;
            plan_step(nn, &b, now_us, out);
        } else if (kind == NODE_NAV_MSG_PLAN) {
            plan_step(nn, &in->plan, now_us, out);
        } else {
            nn->counters.rx += 1u;
            if (kind == NODE_NAV_MSG_MALFORMED) { nn->counters.malformed += 1u; }
            else { nn->counters.unexpected += 1u; }
        }
        return;
    }
    if (nn->stage == STAGE_OVER) {
        if (kind != NODE_NAV_MSG_NONE && kind != NODE_NAV_MSG_BEGIN) { nn->counters.rx += 1u; }
        return;
    }
    switch (kind) {
    case NODE_NAV_MSG_NONE:
        on_tick(nn, now_us, out);
        break;
    case NODE_NAV_MSG_PLAN:
        nn->counters.rx += 1u;
        if (in->plan.kind == NODE_PLAN_MSG_RUN) { on_ack(nn, &in->plan.u.run, now_us, out); }
        else if (in->plan.kind == NODE_PLAN_MSG_STATE) { count_mismatched_seq(nn, in->plan.u.state.seq); }
        else { nn->counters.malformed += 1u; }
        break;
    case NODE_NAV_MSG_RUN:
        nn->counters.rx += 1u;
        on_ack(nn, &in->plan.u.run, now_us, out);
        break;
    case NODE_NAV_MSG_STATE:
        nn->counters.rx += 1u;
        on_state(nn, &in->nav, now_us, out);
        break;
    case NODE_NAV_MSG_MALFORMED:
        nn->counters.rx += 1u;
        nn->counters.malformed += 1u;
        break;
    case NODE_NAV_MSG_BEGIN:
        break;
    case NODE_NAV_MSG_CMD:
    case NODE_NAV_MSG_LAP:
    case NODE_NAV_MSG_STATUS:
    default:
        nn->counters.rx += 1u;
        nn->counters.unexpected += 1u;
        break;
    }
}

int64_t node_nav_deadline_us(const node_nav_t *nn)
{
    if (nn == NULL || !nn->configured) { return INT64_MAX; }
    if (nn->stage == STAGE_PLAN) { return node_plan_deadline_us(&nn->planner); }
    if (!waiting(nn)) { return INT64_MAX; }
    return lockstep_deadline_us(nn->last_tx_us, nn->cfg.resend_us, nn->sent_us,
                                nn->cfg.timeout_us);
}

bool node_nav_is_done(const node_nav_t *nn)
{
    return nn != NULL && nn->configured && nn->stage == STAGE_OVER;
}

int node_nav_exit_code(const node_nav_t *nn)
{
    return node_nav_is_done(nn) ? (int)nn->exit_code : -1;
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

void node_nav_get_status(const node_nav_t *nn, node_status_msg_t *st)
{
    if (nn == NULL || st == NULL) { return; }
    const bool planning = nn->stage == STAGE_PLAN;
    st->seq = planning ? nn->planner.seq : nn->seq;
    st->t_us = planning ? nn->planner.t_us : nn->t_us;
    st->phase = (uint8_t)(planning ? nn->planner.phase : nn->phase);
    st->iteration = planning ? 0u : nn->lap;
    st->k = planning ? nn->planner.j : nn->k;
    st->exit_code = nn->exit_code;
    st->counters = nn->counters;
    add_counters(&st->counters, &nn->planner.counters);
}

/* ---------------------------------------------------------------- driver */

static int send_all(const node_nav_transport_t *tp, const node_nav_output_t *out)
{
    for (uint32_t i = 0u; i < out->n_msgs; ++i) {
        if (tp->send(tp->ctx, &out->msgs[i]) < 0) { return -1; }
    }
    return 0;
}

int node_nav_run(node_nav_t *nn, const node_nav_transport_t *tp, node_nav_event_fn on_event, void *ctx)
{
    if (nn == NULL || !nn->configured || tp == NULL || tp->send == NULL || tp->wait == NULL ||
        tp->now_us == NULL) {
        return NODE_EXIT_USAGE;
    }
    node_nav_output_t out;
    node_nav_in_t begin;
    begin.kind = NODE_NAV_MSG_BEGIN;
    node_nav_step(nn, &begin, tp->now_us(tp->ctx), &out);
    int err = send_all(tp, &out);
    while (err == 0 && !node_nav_is_done(nn)) {
        const node_nav_in_t *in = NULL;
        const int r = tp->wait(tp->ctx, node_nav_deadline_us(nn), &in);
        if (r < 0) { err = -1; break; }
        node_nav_step(nn, r > 0 ? in : NULL, tp->now_us(tp->ctx), &out);
        err = send_all(tp, &out);
        if (out.event != NODE_EV_NONE && on_event != NULL) { on_event(ctx, nn, out.event); }
    }
    if (err != 0) {
        out_clear(&out);
        if (nn->stage == STAGE_PLAN) {
            node_plan_msg_t pm;
            pm.kind = NODE_PLAN_MSG_CMD;
            pm.u.cmd.seq = nn->planner.seq + 1u;
            pm.u.cmd.t_us = nn->planner.t_us;
            pm.u.cmd.j = nn->planner.j;
            pm.u.cmd.dim = 2;
            for (int i = 0; i < 3; i++) {
                pm.u.cmd.next[i] = nn->planner.X[i];
                pm.u.cmd.vt[i] = NV_R(0.0);
            }
            pm.u.cmd.status = NODE_PLAN_CMD_SAFE_STOP;
            pm.u.cmd.vt_active = false;
            pm.u.cmd.vt_created = false;
            node_nav_msg_t w;
            w.kind = NODE_NAV_MSG_PLAN;
            w.u.plan = pm;
            out_push(nn, &out, &w);
            nn->seq = nn->planner.seq + 1u;
        } else {
            const node_nav_msg_t safe = safe_msg(nn, nn->seq + 1u, NODE_NAV_CMD_SAFE_STOP);
            out_push(nn, &out, &safe);
            nn->seq += 1u;
        }
        node_nav_msg_t stop = run_msg(nn, nn->seq + 1u, NODE_RUN_STOP);
        stop.u.run.code = NODE_EXIT_TRANSPORT;
        nn->seq += 1u;
        out_push(nn, &out, &stop);
        finish(nn, &out, NODE_EXIT_TRANSPORT);
        (void)send_all(tp, &out);
        if (on_event != NULL) { on_event(ctx, nn, NODE_EV_DONE); }
    }
    return node_nav_exit_code(nn);
}
