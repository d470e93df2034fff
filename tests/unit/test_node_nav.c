/* test_node_nav.c - cmocka tests of the navigation mode with no transport: the arc-length
 * resampler (firmware/core/resample) on hand cases, the actuator limit (mfac_saturate), and the
 * state machine (firmware/loop/node_nav) driven by a scripted plant in this file: the U
 * scenario's map answers the planner's sensing queries, a first-order robot follows the
 * setpoints; learning over laps, the safety stop (margin and collision), plant lost, duplicates. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "apf.h"
#include "mfac.h"
#include "node.h"
#include "node_nav.h"
#include "node_nav_family.h"
#include "resample.h"
#include "geometry.h"
#include "scenario.h"

#define MS 1000
#define RESEND_US (200 * MS)
#define TIMEOUT_US (5000 * MS)

static node_nav_t NN;       /* large state: off the stack */
/* An input as the tests keep it: kind NAV_IN_PLAN with run control or a planner state (held
 * by value) in plan, NODE_MSG_NAV_STATE with nav, or another kind; nav_step hands it to
 * node_nav_step as a node_msg_t. */
#define NAV_IN_PLAN 100
typedef struct {
    node_msg_kind_t kind;
    struct {
        node_run_msg_t run;
        node_plan_state_t state;
    } u;
} plan_in_t;
typedef struct {
    int kind;
    plan_in_t plan;
    node_nav_state_t nav;
} nav_in_t;

static void nav_step(node_nav_t *nn, const nav_in_t *in, int64_t now_us, node_output_t *out)
{
    node_msg_t m;
    m.kind = in == NULL ? NODE_MSG_NONE : (node_msg_kind_t)in->kind;
    if (in != NULL && in->kind == NAV_IN_PLAN) {
        m.kind = in->plan.kind;
        if (m.kind == NODE_MSG_RUN) m.u.run = in->plan.u.run;
        if (m.kind == NODE_MSG_PLAN_STATE) m.u.plan_state = &in->plan.u.state;
    }
    if (m.kind == NODE_MSG_NAV_STATE) m.u.nav_state = in->nav;
    node_nav_step(nn, in != NULL ? &m : NULL, now_us, out);
}

static nav_in_t IN;
static mfac_t TRK;

/* ------------------------------------------------------------ resampler hand cases */

static void test_resample_straight_uniform(void **st)
{
    (void)st;
    const navctl_real_t p[2][2] = { { 0.0, 0.0 }, { 1.0, 0.0 } };
    navctl_real_t x[5], y[5];
    assert_int_equal(rs_resample(p, 2, 4, RS_PROFILE_UNIFORM, x, y, 5), NAVCTL_OK);
    const double want[5] = { 0.0, 0.25, 0.5, 0.75, 1.0 };
    for (int i = 0; i < 5; i++) {
        assert_true(x[i] == want[i]);
        assert_true(y[i] == 0.0);
    }
}

static void test_resample_corner_and_duplicates(void **st)
{
    (void)st;
    /* an L with a repeated point (zero-length segment, skipped) */
    const navctl_real_t p[4][2] = { { 0.0, 0.0 }, { 1.0, 0.0 }, { 1.0, 0.0 }, { 1.0, 1.0 } };
    navctl_real_t x[5], y[5];
    navctl_real_t L = 0.0;
    assert_int_equal(rs_path_length(p, 4, &L), NAVCTL_OK);
    assert_true(L == 2.0);
    assert_int_equal(rs_resample(p, 4, 4, RS_PROFILE_UNIFORM, x, y, 5), NAVCTL_OK);
    const double wx[5] = { 0.0, 0.5, 1.0, 1.0, 1.0 };
    const double wy[5] = { 0.0, 0.0, 0.0, 0.5, 1.0 };
    for (int i = 0; i < 5; i++) {
        assert_true(x[i] == wx[i]);
        assert_true(y[i] == wy[i]);
    }
}

static void test_resample_smooth(void **st)
{
    (void)st;
    const navctl_real_t p[2][2] = { { 2.0, 1.0 }, { 6.0, 1.0 } };
    navctl_real_t x[5], y[5];
    assert_int_equal(rs_resample(p, 2, 4, RS_PROFILE_SMOOTH, x, y, 5), NAVCTL_OK);
    /* s = L*((t*t)*(3 - 2t)), L = 4: t = 0.25 -> 0.625, 0.5 -> 2, 0.75 -> 3.375 */
    const double wx[5] = { 2.0, 2.625, 4.0, 5.375, 6.0 };
    for (int i = 0; i < 5; i++) {
        assert_true(x[i] == wx[i]);
        assert_true(y[i] == 1.0);
    }
    /* monotone and at rest at both ends: the first and last increments are the smallest */
    assert_true(x[1] - x[0] < x[2] - x[1]);
    assert_true(x[4] - x[3] < x[3] - x[2]);
}

static void test_resample_errors(void **st)
{
    (void)st;
    const navctl_real_t one[1][2] = { { 0.0, 0.0 } };
    const navctl_real_t same[2][2] = { { 1.0, 1.0 }, { 1.0, 1.0 } };
    const navctl_real_t bad[2][2] = { { 0.0, NAN }, { 1.0, 0.0 } };
    const navctl_real_t ok[2][2] = { { 0.0, 0.0 }, { 1.0, 0.0 } };
    navctl_real_t x[3] = { 7.0, 7.0, 7.0 }, y[3];
    assert_int_equal(rs_resample(one, 1, 2, RS_PROFILE_UNIFORM, x, y, 3), NAVCTL_E_RANGE);
    assert_int_equal(rs_resample(same, 2, 2, RS_PROFILE_UNIFORM, x, y, 3), NAVCTL_E_RANGE);
    assert_int_equal(rs_resample(bad, 2, 2, RS_PROFILE_UNIFORM, x, y, 3), NAVCTL_E_NONFINITE);
    assert_int_equal(rs_resample(ok, 2, 3, RS_PROFILE_UNIFORM, x, y, 3), NAVCTL_E_BUFFER);
    assert_int_equal(rs_resample(ok, 2, 0, RS_PROFILE_UNIFORM, x, y, 3), NAVCTL_E_RANGE);
    assert_int_equal(rs_resample(ok, 2, 2, (rs_profile_t)9, x, y, 3), NAVCTL_E_RANGE);
    assert_int_equal(rs_resample(NULL, 2, 2, RS_PROFILE_UNIFORM, x, y, 3), NAVCTL_E_NULL);
    assert_true(x[0] == 7.0); /* untouched on error */
}

/* ------------------------------------------------------------ actuator limit */

static void test_mfac_saturate(void **st)
{
    (void)st;
    mfac_config_t c;
    mfac_config_default(&c);
    c.K = 4u;
    c.rho = 5.0;
    assert_int_equal(mfac_configure(&TRK, &c), NAVCTL_OK);
    navctl_real_t u = 0.0;
    assert_int_equal(mfac_saturate(&TRK, 0.5, &u), NAVCTL_E_STATE); /* no step yet */
    assert_int_equal(mfac_step(&TRK, 0.0, 1.0, &u), NAVCTL_OK);      /* k = 1: ub = 0 */
    assert_int_equal(mfac_step(&TRK, 0.0, 10.0, &u), NAVCTL_OK);     /* k = 2: large ub */
    assert_true(u > 0.5);
    navctl_real_t uc = 0.0;
    assert_int_equal(mfac_saturate(&TRK, 0.5, &uc), NAVCTL_OK);
    assert_true(uc == 0.5);
    assert_true(TRK.ub1 == 0.5);      /* back-calculated: the feedback holds what was applied */
    assert_true(TRK.u_last == 0.5);
    assert_int_equal(mfac_saturate(&TRK, 0.0, &uc), NAVCTL_E_RANGE);
    assert_int_equal(mfac_saturate(&TRK, 0.5, &uc), NAVCTL_OK); /* inside now: unchanged */
    assert_true(uc == 0.5);
}

/* ------------------------------------------------------------ scripted plant */

typedef struct {
    scenario_t s;
    int phase;                   /* 0 planning, 1 tracking */
    navctl_real_t q[2];          /* planner query position */
    uint32_t j;
    navctl_real_t x[2];          /* robot */
    uint32_t lap, k;
    uint32_t fault_lap, fault_k; /* report fault_clear / collision at this step (0: never) */
    navctl_real_t fault_clear;
    bool fault_collision;
    bool silent;                 /* stop answering (plant lost) */
    uint32_t answers;
    uint32_t safe_cmds;
    uint32_t laps_begun;
    node_nav_lap_t laps[64];
    uint32_t n_laps;
    int32_t stop_code;
    bool got_stop;
    uint64_t cmd_hash[64];       /* per lap: FNV-1a of the bits of every command's u and setpoint */
    double max_abs_u;            /* over every command */
} plant_t;

static plant_t P;

static void plant_load(plant_t *p, const char *name)
{
    char path[256], err[256];
    scenario_free(&p->s);
    memset(p, 0, sizeof *p);
    snprintf(path, sizeof path, "sil/scenarios/%s.json", name);
    assert_true(scenario_load(path, &p->s, err, sizeof err));
    p->stop_code = -1;
}

static void plan_state(plant_t *p, uint32_t seq, nav_in_t *in)
{
    memset(&in->plan, 0, sizeof in->plan);
    in->kind = NAV_IN_PLAN;
    in->plan.kind = NODE_MSG_PLAN_STATE;
    node_plan_state_t *s = &in->plan.u.state;
    s->seq = seq;
    s->j = p->j;
    s->dim = 2;
    const navctl_real_t X[3] = { p->q[0], p->q[1], 0.0 };
    s->position[0] = X[0];
    s->position[1] = X[1];
    s->clearance = geom_clearance(&p->s, X);
    s->goal_clearance = geom_clearance(&p->s, p->s.goal);
    s->collision = s->clearance < 0;
    uint32_t n = 0u;
    for (size_t i = 0; i < p->s.n_points; i++) {
        const navctl_real_t *Pt = p->s.points + 2u * i;
        if (geom_point_clearance(2, X, Pt) <= p->s.planner.Po) {
            s->sources[n][0] = Pt[0];
            s->sources[n][1] = Pt[1];
            n++;
        }
    }
    s->n_sources = n;
}

static void nav_state(plant_t *p, uint32_t seq, nav_in_t *in)
{
    in->kind = NODE_MSG_NAV_STATE;
    node_nav_state_t *s = &in->nav;
    s->seq = seq;
    s->t_us = 0;
    s->lap = p->lap;
    s->k = p->k;
    s->position[0] = p->x[0];
    s->position[1] = p->x[1];
    const navctl_real_t X[3] = { p->x[0], p->x[1], 0.0 };
    s->clearance = geom_clearance(&p->s, X);
    s->collision = false;
    if (p->lap == p->fault_lap && p->k == p->fault_k) {
        s->clearance = p->fault_clear;
        s->collision = p->fault_collision;
    }
}

static void run_ack(uint32_t seq, nav_in_t *in, uint64_t hash)
{
    in->kind = NAV_IN_PLAN;
    in->plan.kind = NODE_MSG_RUN;
    node_run_msg_t *r = &in->plan.u.run;
    memset(r, 0, sizeof *r);
    r->seq = seq;
    r->kind = NODE_RUN_ACK;
    r->config_hash = hash;
}

/* The plant's answer to one node output; false if it has none (a report, a status). */
static bool plant_answer(plant_t *p, const node_msg_t *m, nav_in_t *in)
{
    if (p->silent) return false;
    if (m->kind == NODE_MSG_NAV_LAP) {
        if (p->n_laps < 64u) p->laps[p->n_laps++] = m->u.nav_lap;
        return false;
    }
    const node_run_msg_t *r = NULL;
    if (m->kind == NODE_MSG_RUN) r = &m->u.run;
    if (r != NULL) {
        p->answers++;
        if (r->kind == NODE_RUN_START || r->kind == NODE_RUN_END_ITERATION || r->kind == NODE_RUN_STOP) {
            if (r->kind == NODE_RUN_STOP) { p->got_stop = true; p->stop_code = r->code; }
            run_ack(r->seq, in, NN.cfg.config_hash);
            return true;
        }
        if (r->kind == NODE_RUN_BEGIN_ITERATION) {
            if (p->phase == 0) {
                p->q[0] = p->s.start[0];
                p->q[1] = p->s.start[1];
                p->j = 0u;
                plan_state(p, r->seq, in);
            } else {
                p->lap = r->iteration;
                p->k = 1u;
                p->x[0] = p->s.start[0];
                p->x[1] = p->s.start[1];
                p->laps_begun++;
                nav_state(p, r->seq, in);
            }
            return true;
        }
        return false;
    }
    if (m->kind == NODE_MSG_PLAN_CMD) {
        const node_plan_cmd_t *c = &m->u.plan_cmd;
        p->answers++;
        if (c->status == NODE_PLAN_CMD_MOVING) {
            p->q[0] = c->next[0];
            p->q[1] = c->next[1];
        }
        p->j = c->j;
        plan_state(p, c->seq, in);
        if (c->status == NODE_PLAN_CMD_REACHED) p->phase = 1;
        return true;
    }
    if (m->kind == NODE_MSG_NAV_CMD) {
        const node_nav_cmd_t *c = &m->u.nav_cmd;
        p->answers++;
        if (c->status == NODE_NAV_CMD_OK) {
            if (c->lap >= 1u && c->lap <= 64u) {
                const double v[4] = { c->u[0], c->u[1], c->setpoint[0], c->setpoint[1] };
                unsigned char b[sizeof v];
                memcpy(b, v, sizeof v);
                uint64_t *h = &p->cmd_hash[c->lap - 1u];
                if (*h == 0u) *h = 1469598103934665603ull;
                for (size_t j = 0; j < sizeof b; j++) *h = (*h ^ b[j]) * 1099511628211ull;
            }
            for (int i = 0; i < 2; i++) p->max_abs_u = fmax(p->max_abs_u, fabs(c->u[i]));
            for (int i = 0; i < 2; i++) {
                /* first-order robot with a dead zone: it follows 60 % of the step */
                const navctl_real_t d = c->setpoint[i] - p->x[i];
                if (fabs(d) > 0.002) p->x[i] = p->x[i] + 0.6 * d;
            }
            p->k = c->k + 1u;
        } else {
            p->safe_cmds++;
        }
        nav_state(p, c->seq, in);
        return true;
    }
    return false;
}

/* Runs the node against the scripted plant until done; returns the exit code. Time advances
 * 1 ms per exchange; a silent plant lets time jump to the node's deadline. */
static int drive(node_nav_t *nn, plant_t *p, uint32_t max_steps)
{
    node_output_t out;
    int64_t now = 0;
    nav_in_t begin;
    begin.kind = NODE_MSG_BEGIN;
    nav_step(nn, &begin, now, &out);
    for (uint32_t n = 0u; n < max_steps && !node_nav_is_done(nn); n++) {
        bool have = false;
        for (uint32_t i = 0u; i < out.n_msgs; i++) {
            if (plant_answer(p, &out.msgs[i], &IN)) have = true;
        }
        now += MS;
        if (have) {
            nav_step(nn, &IN, now, &out);
        } else {
            now = node_nav_deadline_us(nn);
            if (now == INT64_MAX) break;
            nav_step(nn, NULL, now, &out);
        }
    }
    for (uint32_t i = 0u; i < out.n_msgs; i++) (void)plant_answer(p, &out.msgs[i], &IN);
    return node_nav_exit_code(nn);
}

static void nav_config(node_nav_config_t *c, const plant_t *p, uint32_t laps)
{
    memset(c, 0, sizeof *c);
    c->plan.planner = p->s.planner;
    c->plan.planner.method = APF_EXP_VT;
    for (int i = 0; i < 3; i++) {
        c->plan.start[i] = i < 2 ? p->s.start[i] : 0.0;
        c->plan.goal[i] = i < 2 ? p->s.goal[i] : 0.0;
    }
    mfac_config_default(&c->tracker);
    c->tracker.K = 100u;
    c->tracker.beta = 0.6;
    c->laps = laps;
    c->profile = RS_PROFILE_SMOOTH;
    c->ref_feedforward = true;
    c->u_max = 0.0;
    c->clearance_margin = 0.1;
    c->diverge_limit = 1e3;
    c->config_hash = 0x1234u;
    c->seq0 = 1u;
    c->resend_us = RESEND_US;
    c->timeout_us = TIMEOUT_US;
}

static void test_nav_learns(void **st)
{
    (void)st;
    plant_load(&P, "U");
    node_nav_config_t c;
    nav_config(&c, &P, 10u);
    assert_int_equal(node_nav_configure(&NN, &c), NAVCTL_OK);
    assert_int_equal(drive(&NN, &P, 100000u), NODE_EXIT_DONE);
    assert_true(P.got_stop);
    assert_int_equal(P.stop_code, 0);
    assert_int_equal(NN.laps_done, 10u);
    assert_int_equal(P.n_laps, 10u);
    assert_true(NN.n_path > 10u);
    assert_true(NN.path[0][0] == 4.0 && NN.path[0][1] == 4.0);
    assert_true(NN.path[NN.n_path - 1u][0] == 10.0 && NN.path[NN.n_path - 1u][1] == 10.0);
    assert_true(NN.ref_x[0] == 4.0 && NN.ref_x[100] == 10.0);
    for (int i = 0; i < 2; i++) {
        assert_true(P.laps[9].mse[i] <= 0.1 * P.laps[0].mse[i]);
        assert_true(P.laps[0].mse[i] > 0.0);
    }
    for (uint32_t n = 0u; n < 10u; n++) {
        assert_int_equal(P.laps[n].status, NODE_NAV_LAP_OK);
        assert_int_equal(P.laps[n].steps, 101u);
        assert_true(P.laps[n].min_clearance > 0.1);
    }
    assert_int_equal(P.safe_cmds, 0u);
    node_status_msg_t s;
    node_nav_get_status(&NN, &s);
    assert_int_equal(s.counters.duplicates + s.counters.stale + s.counters.unexpected, 0u);
}

static void test_nav_deterministic(void **st)
{
    (void)st;
    static node_nav_lap_t first[64];
    plant_load(&P, "U");
    node_nav_config_t c;
    nav_config(&c, &P, 3u);
    assert_int_equal(node_nav_configure(&NN, &c), NAVCTL_OK);
    assert_int_equal(drive(&NN, &P, 100000u), NODE_EXIT_DONE);
    memcpy(first, P.laps, sizeof first);
    plant_load(&P, "U");
    assert_int_equal(node_nav_configure(&NN, &c), NAVCTL_OK);
    assert_int_equal(drive(&NN, &P, 100000u), NODE_EXIT_DONE);
    for (int n = 0; n < 3; n++) {
        assert_memory_equal(first[n].mse, P.laps[n].mse, sizeof first[n].mse);
        assert_memory_equal(first[n].max_abs_e, P.laps[n].max_abs_e, sizeof first[n].max_abs_e);
    }
}

static void test_nav_safety_margin(void **st)
{
    (void)st;
    plant_load(&P, "U");
    P.fault_lap = 2u;
    P.fault_k = 50u;
    P.fault_clear = 0.05; /* below the 0.1 margin, no contact */
    node_nav_config_t c;
    nav_config(&c, &P, 5u);
    assert_int_equal(node_nav_configure(&NN, &c), NAVCTL_OK);
    assert_int_equal(drive(&NN, &P, 100000u), NODE_NAV_EXIT_SAFETY);
    assert_int_equal(P.safe_cmds, 1u);
    assert_true(P.got_stop);
    assert_int_equal(P.stop_code, NODE_NAV_EXIT_SAFETY);
    assert_int_equal(P.n_laps, 2u);
    assert_int_equal(P.laps[1].status, NODE_NAV_LAP_SAFETY);
    assert_int_equal(P.laps[1].steps, 50u);
    assert_true(P.laps[1].min_clearance == 0.05);
    assert_int_equal(NN.laps_done, 1u);
}

static void test_nav_collision(void **st)
{
    (void)st;
    plant_load(&P, "U");
    P.fault_lap = 1u;
    P.fault_k = 30u;
    P.fault_clear = -0.01;
    P.fault_collision = true;
    node_nav_config_t c;
    nav_config(&c, &P, 5u);
    c.clearance_margin = 0.0; /* contact is a failure even without a margin */
    assert_int_equal(node_nav_configure(&NN, &c), NAVCTL_OK);
    assert_int_equal(drive(&NN, &P, 100000u), NODE_NAV_EXIT_SAFETY);
    assert_int_equal(P.n_laps, 1u);
    assert_int_equal(P.laps[0].status, NODE_NAV_LAP_COLLISION);
    assert_int_equal(NN.collisions, 1u);
    assert_int_equal(P.safe_cmds, 1u);
}

static void test_nav_plant_lost(void **st)
{
    (void)st;
    plant_load(&P, "U");
    node_nav_config_t c;
    nav_config(&c, &P, 3u);
    assert_int_equal(node_nav_configure(&NN, &c), NAVCTL_OK);
    node_output_t out;
    nav_in_t begin;
    begin.kind = NODE_MSG_BEGIN;
    int64_t now = 0;
    nav_step(&NN, &begin, now, &out);
    /* run until tracking has begun, then go silent */
    for (int n = 0; n < 100000 && !(NN.stage == 1 && NN.k > 20u); n++) {
        bool have = false;
        for (uint32_t i = 0u; i < out.n_msgs; i++) have = plant_answer(&P, &out.msgs[i], &IN) || have;
        assert_true(have);
        now += MS;
        nav_step(&NN, &IN, now, &out);
    }
    P.silent = true;
    int resends = 0;
    while (!node_nav_is_done(&NN)) {
        now = node_nav_deadline_us(&NN);
        nav_step(&NN, NULL, now, &out);
        if (out.resend) resends++;
    }
    assert_int_equal(node_nav_exit_code(&NN), NODE_EXIT_PLANT_LOST);
    assert_true(resends >= 20);
    bool safe = false;
    for (uint32_t i = 0u; i < out.n_msgs; i++) {
        if (out.msgs[i].kind == NODE_MSG_NAV_CMD) {
            safe = out.msgs[i].u.nav_cmd.status == NODE_NAV_CMD_SAFE_PLANT_LOST;
        }
    }
    assert_true(safe);
}

static void test_nav_duplicates_ignored(void **st)
{
    (void)st;
    plant_load(&P, "U");
    node_nav_config_t c;
    nav_config(&c, &P, 1u);
    assert_int_equal(node_nav_configure(&NN, &c), NAVCTL_OK);
    node_output_t out;
    nav_in_t begin;
    begin.kind = NODE_MSG_BEGIN;
    int64_t now = 0;
    nav_step(&NN, &begin, now, &out);
    int dup_sent = 0;
    static nav_in_t prev;
    while (!node_nav_is_done(&NN)) {
        bool have = false;
        for (uint32_t i = 0u; i < out.n_msgs; i++) have = plant_answer(&P, &out.msgs[i], &IN) || have;
        assert_true(have);
        now += MS;
        nav_step(&NN, &IN, now, &out);
        if (NN.stage == 1 && IN.kind == NODE_MSG_NAV_STATE && dup_sent < 5) {
            node_output_t o2;
            nav_step(&NN, &prev, now, &o2); /* an old answer again */
            assert_int_equal(o2.n_msgs, 0u);
            dup_sent++;
        }
        prev = IN;
    }
    assert_int_equal(node_nav_exit_code(&NN), NODE_EXIT_DONE);
    node_status_msg_t s;
    node_nav_get_status(&NN, &s);
    assert_int_equal(s.counters.duplicates + s.counters.stale, 5u);
}

static void test_nav_validate(void **st)
{
    (void)st;
    plant_load(&P, "U");
    node_nav_config_t c;
    const char *param = NULL;
    nav_config(&c, &P, 3u);
    assert_int_equal(node_nav_validate(&c, &param), NAVCTL_OK);
    c.laps = 0u;
    assert_int_not_equal(node_nav_validate(&c, &param), NAVCTL_OK);
    assert_string_equal(param, "laps");
    nav_config(&c, &P, 3u);
    c.u_max = -1.0;
    assert_int_not_equal(node_nav_validate(&c, &param), NAVCTL_OK);
    assert_string_equal(param, "u_max");
    nav_config(&c, &P, 3u);
    c.clearance_margin = NAN;
    assert_int_not_equal(node_nav_validate(&c, &param), NAVCTL_OK);
    assert_string_equal(param, "margin");
    nav_config(&c, &P, 3u);
    c.tracker.K = MFAC_K_CAPACITY + 1u;
    assert_int_not_equal(node_nav_validate(&c, &param), NAVCTL_OK);
    nav_config(&c, &P, 3u);
    c.plan.planner.J = (long)NODE_NAV_PATH_CAPACITY;
    assert_int_not_equal(node_nav_validate(&c, &param), NAVCTL_OK);
    assert_string_equal(param, "J");
    /* an invalid configuration leaves the node as it was */
    nav_config(&c, &P, 3u);
    assert_int_equal(node_nav_configure(&NN, &c), NAVCTL_OK);
    c.laps = 0u;
    assert_int_not_equal(node_nav_configure(&NN, &c), NAVCTL_OK);
    assert_int_equal(NN.cfg.laps, 3u);
}

static void test_nav_actuator_limit(void **st)
{
    (void)st;
    plant_load(&P, "U");
    node_nav_config_t c;
    nav_config(&c, &P, 4u);
    c.u_max = 0.02;
    assert_int_equal(node_nav_configure(&NN, &c), NAVCTL_OK);
    node_output_t out;
    nav_in_t begin;
    begin.kind = NODE_MSG_BEGIN;
    int64_t now = 0;
    nav_step(&NN, &begin, now, &out);
    uint32_t limited = 0u;
    while (!node_nav_is_done(&NN)) {
        bool have = false;
        for (uint32_t i = 0u; i < out.n_msgs; i++) {
            const node_msg_t *m = &out.msgs[i];
            if (m->kind == NODE_MSG_NAV_CMD && m->u.nav_cmd.status == NODE_NAV_CMD_OK) {
                for (int a = 0; a < 2; a++) assert_true(fabs(m->u.nav_cmd.u[a]) <= 0.02);
                if (m->u.nav_cmd.saturated != 0u) limited++;
            }
            have = plant_answer(&P, m, &IN) || have;
        }
        assert_true(have || node_nav_is_done(&NN));
        now += MS;
        nav_step(&NN, &IN, now, &out);
    }
    assert_int_equal(node_nav_exit_code(&NN), NODE_EXIT_DONE);
    assert_true(limited > 0u);
    /* no windup: the learned feedforward stays inside the limit */
    for (int a = 0; a < 2; a++) {
        for (uint32_t k = 1u; k <= c.tracker.K; k++) assert_true(fabs(NN.trk[a].uf_prev[k]) <= 0.02);
    }
}

/* The hand-over from the plan to lap 1 happens in the one session: the step that gets the answer
 * to the final planner command sends the plan's result and BEGIN_ITERATION(1), no STOP; every
 * message that came out is counted once in tx. */
static void test_nav_hand_over_in_one_session(void **st)
{
    (void)st;
    plant_load(&P, "U");
    node_nav_config_t c;
    nav_config(&c, &P, 1u);
    assert_int_equal(node_nav_configure(&NN, &c), NAVCTL_OK);
    node_output_t out;
    nav_in_t begin;
    begin.kind = NODE_MSG_BEGIN;
    int64_t now = 0;
    nav_step(&NN, &begin, now, &out);
    uint32_t sent = out.n_msgs, stops = 0u, handovers = 0u;
    while (!node_nav_is_done(&NN)) {
        bool have = false;
        for (uint32_t i = 0u; i < out.n_msgs; i++) have = plant_answer(&P, &out.msgs[i], &IN) || have;
        assert_true(have);
        const bool planning = NN.stage == 0;
        now += MS;
        nav_step(&NN, &IN, now, &out);
        sent += out.n_msgs;
        for (uint32_t i = 0u; i < out.n_msgs; i++) {
            if (planning && out.msgs[i].kind == NODE_MSG_RUN && out.msgs[i].u.run.kind == NODE_RUN_STOP) stops++;
        }
        if (planning && NN.stage == 1) {
            handovers++;
            assert_int_equal(out.event, NODE_EV_STARTED);
            assert_int_equal(out.n_msgs, 2u);
            assert_int_equal(out.msgs[0].kind, NODE_MSG_PLAN_RESULT);
            assert_int_equal(out.msgs[0].u.plan_result->exit_code, NODE_EXIT_DONE);
            assert_true(out.msgs[0].u.plan_result->finished);
            assert_int_equal(out.msgs[1].kind, NODE_MSG_RUN);
            assert_int_equal(out.msgs[1].u.run.kind, NODE_RUN_BEGIN_ITERATION);
            assert_int_equal(out.msgs[1].u.run.iteration, 1u);
            assert_int_equal(out.msgs[0].u.plan_result->seq, out.msgs[1].u.run.seq);
        }
    }
    for (uint32_t i = 0u; i < out.n_msgs; i++) (void)plant_answer(&P, &out.msgs[i], &IN);
    assert_int_equal(handovers, 1u);
    assert_int_equal(stops, 0u);
    assert_int_equal(node_nav_exit_code(&NN), NODE_EXIT_DONE);
    node_status_msg_t s;
    node_nav_get_status(&NN, &s);
    assert_int_equal(s.counters.tx, sent);
}

/* A planner error in phase 1 is a planner error (its own event), the run ends with STOP(2). */
static void test_nav_planner_error_event(void **st)
{
    (void)st;
    plant_load(&P, "U");
    node_nav_config_t c;
    nav_config(&c, &P, 1u);
    assert_int_equal(node_nav_configure(&NN, &c), NAVCTL_OK);
    node_output_t out;
    nav_in_t begin;
    begin.kind = NODE_MSG_BEGIN;
    nav_step(&NN, &begin, 0, &out);
    int64_t now = 0;
    int planner_errors = 0, steps = 0;
    while (!node_nav_is_done(&NN)) {
        bool have = false;
        for (uint32_t i = 0u; i < out.n_msgs; i++) have = plant_answer(&P, &out.msgs[i], &IN) || have;
        assert_true(have);
        if (IN.kind == NAV_IN_PLAN && IN.plan.kind == NODE_MSG_PLAN_STATE && ++steps == 5)
            IN.plan.u.state.n_sources = APF_SOURCE_CAPACITY + 1u; /* more than the planner takes */
        now += MS;
        nav_step(&NN, &IN, now, &out);
        if (out.event == NODE_EV_PLANNER_ERROR) planner_errors++;
        assert_true(out.event != NODE_EV_TRACKER_ERROR);
    }
    for (uint32_t i = 0u; i < out.n_msgs; i++) (void)plant_answer(&P, &out.msgs[i], &IN);
    assert_int_equal(planner_errors, 1);
    assert_int_equal(node_nav_exit_code(&NN), NODE_EXIT_USAGE);
    assert_int_equal(P.stop_code, NODE_EXIT_USAGE);
    assert_int_equal(NN.planner.planner_error, NAVCTL_E_CAPACITY);
}


/* ------------------------------------------------------------ the MFAC family's controller */

/* nav_config with the family's controller: form, m (mimo) and q. */
static void nav_family(node_nav_config_t *c, mfacf_form_t form, uint32_t m, double q)
{
    mfacf_config_default(&c->family, form);
    if (form == MFACF_FORM_MIMO) c->family.m = m;
    c->family.q = q;
    c->ctrl = &node_nav_family_ctrl;
}

/* One run of c against the U plant; the lap reports and command hashes into laps/hash. */
static int run_laps(const node_nav_config_t *c, node_nav_lap_t *laps, uint64_t *hash)
{
    plant_load(&P, "U");
    assert_int_equal(node_nav_configure(&NN, c), NAVCTL_OK);
    const int rc = drive(&NN, &P, 200000u);
    memcpy(laps, P.laps, sizeof P.laps);
    memcpy(hash, P.cmd_hash, sizeof P.cmd_hash);
    return rc;
}

/* One 2 x 2 controller drives both axes to the end of every lap, learns, and gives the same
 * bits run after run; it is not the two SISO channels (the axes are coupled through Phi and
 * the denominators). */
static void test_nav_mimo_runs(void **st)
{
    (void)st;
    static node_nav_lap_t a[64], b[64], s1[64];
    static uint64_t ha[64], hb[64], hs[64];
    node_nav_config_t c;
    plant_load(&P, "U");
    nav_config(&c, &P, 10u);
    assert_int_equal(run_laps(&c, s1, hs), NODE_EXIT_DONE);
    nav_family(&c, MFACF_FORM_MIMO, 2u, 0.0);
    assert_int_equal(node_nav_family_controllers(&c), 1u);
    assert_int_equal(run_laps(&c, a, ha), NODE_EXIT_DONE);
    assert_int_equal(NN.laps_done, 10u);
    assert_int_equal(P.n_laps, 10u);
    assert_int_equal(P.safe_cmds, 0u);
    assert_int_equal(mfacf_channels(&NN.fam[0]), 2u);
    assert_int_equal(mfacf_iterations_done(&NN.fam[0]), 10u);
    for (uint32_t n = 0u; n < 10u; n++) {
        assert_int_equal(a[n].status, NODE_NAV_LAP_OK);
        assert_int_equal(a[n].steps, 101u);
    }
    for (int i = 0; i < 2; i++) {
        assert_true(a[0].mse[i] > 0.0);
        assert_true(a[9].mse[i] <= 0.1 * a[0].mse[i]);
        assert_true(a[0].mse[i] != s1[0].mse[i]); /* coupled: not the SISO channels' bits */
    }
    /* the lap's metrics are the controller's per-channel metrics (SPEC 6.10) */
    for (uint32_t i = 0u; i < 2u; i++) {
        navctl_real_t mse = 0.0, mx = 0.0;
        assert_int_equal(mfacf_last_channel_metrics(&NN.fam[0], i, &mse, &mx), NAVCTL_OK);
        assert_true(mse == a[9].mse[i] && mx == a[9].max_abs_e[i]);
    }
    assert_int_equal(run_laps(&c, b, hb), NODE_EXIT_DONE);
    assert_memory_equal(a, b, 10u * sizeof a[0]);
    assert_memory_equal(ha, hb, 10u * sizeof ha[0]);
}

/* SPEC 6.8's reductions on the navigation: pfdl L = 1 per axis (R1), ffdl (0, 1) (R2), mimo
 * m = 1 per axis (R3), each with q = 0 (R4), drive every lap with section 1's bits: the same
 * commands and the same lap reports as the default two channels. */
static void test_nav_family_reductions(void **st)
{
    (void)st;
    static node_nav_lap_t ref[64], got[64];
    static uint64_t href[64], hgot[64];
    node_nav_config_t c;
    for (int law = 0; law < 2; law++) {
        plant_load(&P, "U");
        nav_config(&c, &P, 4u);
        c.tracker.law = law == 0 ? MFAC_LAW_CONVENTIONAL : MFAC_LAW_EXPONENTIAL;
        c.u_max = law == 0 ? 0.0 : 0.05; /* and the actuator limit (mfac_saturate = mfacf_saturate) */
        assert_int_equal(run_laps(&c, ref, href), NODE_EXIT_DONE);
        const mfacf_form_t forms[3] = { MFACF_FORM_PFDL, MFACF_FORM_FFDL, MFACF_FORM_MIMO };
        for (int f = 0; f < 3; f++) {
            node_nav_config_t d = c;
            nav_family(&d, forms[f], 1u, 0.0);
            assert_int_equal(node_nav_family_controllers(&d), 2u);
            assert_int_equal(run_laps(&d, got, hgot), NODE_EXIT_DONE);
            assert_int_equal(P.n_laps, 4u);
            assert_memory_equal(href, hgot, 4u * sizeof href[0]);
            for (int n = 0; n < 4; n++) {
                assert_memory_equal(ref[n].mse, got[n].mse, sizeof ref[n].mse);
                assert_memory_equal(ref[n].max_abs_e, got[n].max_abs_e, sizeof ref[n].max_abs_e);
                assert_int_equal(ref[n].saturated_steps, got[n].saturated_steps);
            }
        }
    }
}

/* The Q-filter acts on the stored feedforward only: laps 1 and 2 are the unfiltered laps bit
 * for bit, lap 3 differs, the filtered run ends every lap and still learns. */
static void test_nav_qfilter(void **st)
{
    (void)st;
    static node_nav_lap_t a[64], b[64];
    static uint64_t ha[64], hb[64];
    node_nav_config_t c;
    const mfacf_form_t forms[2] = { MFACF_FORM_PFDL, MFACF_FORM_MIMO };
    for (int f = 0; f < 2; f++) {
        plant_load(&P, "U");
        nav_config(&c, &P, 6u);
        nav_family(&c, forms[f], 2u, 0.0);
        assert_int_equal(run_laps(&c, a, ha), NODE_EXIT_DONE);
        c.family.q = 0.1;
        assert_int_equal(run_laps(&c, b, hb), NODE_EXIT_DONE);
        assert_int_equal(P.n_laps, 6u);
        /* lap 1's feedforward is 0, so lap 2's stored part Q(0) = 0: laps 1 and 2 are the
         * unfiltered ones, lap 3 is the first to apply a filtered feedforward */
        for (int n = 0; n < 2; n++) {
            assert_true(ha[n] == hb[n]);
            assert_memory_equal(a[n].mse, b[n].mse, sizeof a[n].mse);
        }
        assert_true(ha[2] != hb[2]);
        assert_true(a[2].mse[0] != b[2].mse[0]);
        for (int n = 0; n < 6; n++) assert_int_equal(b[n].status, NODE_NAV_LAP_OK);
        /* the filter keeps learning bounded: lap 6 well below lap 1 on both axes */
        for (int i = 0; i < 2; i++) assert_true(b[5].mse[i] < 0.5 * b[0].mse[i]);
    }
}

/* The 2 x 2 controller (with the Q-filter) under the actuator limit: |u| <= u_max on both
 * axes of every command, saturated steps reported, every lap ends. */
static void test_nav_mimo_actuator_limit(void **st)
{
    (void)st;
    static node_nav_lap_t a[64];
    static uint64_t ha[64];
    node_nav_config_t c;
    plant_load(&P, "U");
    nav_config(&c, &P, 4u);
    c.u_max = 0.02;
    nav_family(&c, MFACF_FORM_MIMO, 2u, 0.05);
    assert_int_equal(run_laps(&c, a, ha), NODE_EXIT_DONE);
    uint32_t sat = 0u;
    for (int n = 0; n < 4; n++) {
        assert_int_equal(a[n].status, NODE_NAV_LAP_OK);
        sat += a[n].saturated_steps;
    }
    assert_true(sat > 0u);
    assert_true(P.max_abs_u <= 0.02);
    assert_true(P.max_abs_u == 0.02); /* the limit was reached */
}

/* The family's parameters are checked as SPEC 6.7 spells them; navigation takes m = 1 or 2. */
static void test_nav_family_validate(void **st)
{
    (void)st;
    plant_load(&P, "U");
    node_nav_config_t c, base;
    const char *param = NULL;
    nav_config(&base, &P, 3u);
    nav_family(&base, MFACF_FORM_MIMO, 2u, 0.0);
    assert_int_equal(node_nav_validate(&base, &param), NAVCTL_OK);
    struct { const char *param; int what; } cases[] = {
        { "m", 0 }, { "m", 1 }, { "q", 2 }, { "q", 3 }, { "Phi1", 4 }, { "Phi1", 5 },
        { "phi_max", 6 }, { "L", 7 }, { "rho_vec", 8 }, { "rho", 9 }, { "K", 10 }, { "form", 11 },
    };
    for (size_t j = 0; j < sizeof cases / sizeof cases[0]; j++) {
        c = base;
        switch (cases[j].what) {
        case 0: c.family.m = 3u; break;                 /* three channels: navigation has two axes */
        case 1: c.family.m = 0u; break;
        case 2: c.family.q = 0.3; break;
        case 3: c.family.q = NAN; break;
        case 4: c.family.Phi1_n = 3u; break;            /* not m*m values */
        case 5: c.family.Phi1_n = 4u; c.family.Phi1[0] = 0.0; c.family.Phi1[3] = 0.4; break;
        case 6: c.family.phi_max_set = true; c.family.phi_max = 0.005; break; /* <= eps */
        case 7: c.family.L = 2u; break;                 /* a pfdl field with mimo */
        case 8: c.family.form = MFACF_FORM_PFDL; c.family.m = 1u; c.family.rho_vec_n = 2u; break;
        case 9: c.tracker.rho = 0.0; break;             /* section 1's, through the family */
        case 10: c.tracker.K = MFACF_K_CAPACITY + 1u; break;
        default: c.family.form = (mfacf_form_t)7; break;
        }
        param = NULL;
        assert_int_not_equal(node_nav_validate(&c, &param), NAVCTL_OK);
        assert_non_null(param);
        assert_string_equal(param, cases[j].param);
        /* refused by configure too, the node as it was */
        assert_int_equal(node_nav_configure(&NN, &base), NAVCTL_OK);
        assert_int_not_equal(node_nav_configure(&NN, &c), NAVCTL_OK);
        assert_true(NN.cfg.ctrl == &node_nav_family_ctrl && NN.cfg.family.m == 2u);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_resample_straight_uniform),
        cmocka_unit_test(test_resample_corner_and_duplicates),
        cmocka_unit_test(test_resample_smooth),
        cmocka_unit_test(test_resample_errors),
        cmocka_unit_test(test_mfac_saturate),
        cmocka_unit_test(test_nav_learns),
        cmocka_unit_test(test_nav_deterministic),
        cmocka_unit_test(test_nav_safety_margin),
        cmocka_unit_test(test_nav_collision),
        cmocka_unit_test(test_nav_plant_lost),
        cmocka_unit_test(test_nav_duplicates_ignored),
        cmocka_unit_test(test_nav_validate),
        cmocka_unit_test(test_nav_actuator_limit),
        cmocka_unit_test(test_nav_hand_over_in_one_session),
        cmocka_unit_test(test_nav_planner_error_event),
        cmocka_unit_test(test_nav_mimo_runs),
        cmocka_unit_test(test_nav_family_reductions),
        cmocka_unit_test(test_nav_qfilter),
        cmocka_unit_test(test_nav_mimo_actuator_limit),
        cmocka_unit_test(test_nav_family_validate),
    };
    const int rc = cmocka_run_group_tests(tests, NULL, NULL);
    scenario_free(&P.s);
    return rc;
}
