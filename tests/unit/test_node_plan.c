/* test_node_plan.c - cmocka tests of the node's planner mode (firmware/loop/node_plan) with no
 * transport: the test plays the robot plant (the world of a scenario file, sensed as navctl-plan
 * senses it), delivers or withholds answers and advances time. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "apf.h"
#include "node.h"
#include "node_plan.h"
#include "pathmetrics.h"
#include "geometry.h"
#include "scenario.h"

#define MS 1000
#define RESEND_US (200 * MS)
#define TIMEOUT_US (5000 * MS)
#define MAX_PATH 4096

/* An input as the tests keep it: run control, or a state held by value (node_msg_t carries a
 * planner state by pointer); plan_step hands it to node_plan_step. */
typedef struct {
    node_msg_kind_t kind;
    struct {
        node_run_msg_t run;
        node_plan_state_t state;
    } u;
} plan_in_t;

static void plan_step(node_plan_t *np, const plan_in_t *in, int64_t now_us, node_output_t *out)
{
    node_msg_t m;
    m.kind = in != NULL ? in->kind : NODE_MSG_NONE;
    if (m.kind == NODE_MSG_RUN) m.u.run = in->u.run;
    if (m.kind == NODE_MSG_PLAN_STATE) m.u.plan_state = &in->u.state;
    node_plan_step(np, in != NULL ? &m : NULL, now_us, out);
}

static node_plan_t NP;      /* large state: off the stack */
static node_plan_t NP2;
static plan_in_t IN;   /* one input (a state holds 256 sources) */
static navctl_real_t SENSE_BUF[4096][3];

/* ------------------------------------------------------------ the world (robot plant) */
typedef struct {
    scenario_t s;
    navctl_real_t X[3];
    uint32_t j;
    uint32_t moves;          /* moves made (never twice for one request) */
    int extra_sources;       /* added to the sensed count (capacity test) */
    plan_in_t last_reply;
} world_t;

static world_t W;

static void world_load(world_t *w, const char *name)
{
    char path[256], err[256];
    snprintf(path, sizeof path, "sil/scenarios/%s.json", name);
    scenario_free(&w->s);
    assert_true(scenario_load(path, &w->s, err, sizeof err));
    w->extra_sources = 0;
    w->moves = 0u;
}

/* navctl-plan's sensing: points within Po in file order, then the cylinders' sources. */
static size_t world_sense(const world_t *w, const navctl_real_t *X, navctl_real_t (*buf)[3])
{
    const scenario_t *s = &w->s;
    size_t n = 0, d = (size_t)s->dim;
    for (size_t i = 0; i < s->n_points; i++) {
        const navctl_real_t *P = s->points + i * d;
        if (geom_point_clearance(s->dim, X, P) <= s->planner.Po) {
            buf[n][0] = P[0];
            buf[n][1] = P[1];
            buf[n][2] = d == 3 ? P[2] : 0.0;
            n++;
        }
    }
    for (size_t i = 0; i < s->n_cyls; i++) {
        navctl_real_t src[3];
        geom_cylinder_source(&s->cyls[i], X, src);
        if (geom_point_clearance(3, X, src) <= s->planner.Po) {
            memcpy(buf[n], src, sizeof src);
            n++;
        }
    }
    return n;
}

static void world_state(world_t *w, uint32_t seq, plan_in_t *in)
{
    memset(in, 0, sizeof *in);
    in->kind = NODE_MSG_PLAN_STATE;
    node_plan_state_t *st = &in->u.state;
    st->seq = seq;
    st->j = w->j;
    st->dim = w->s.dim;
    memcpy(st->position, w->X, sizeof w->X);
    st->clearance = geom_clearance(&w->s, w->X);
    st->goal_clearance = geom_clearance(&w->s, w->s.goal);
    st->collision = st->clearance < 0.0;
    const size_t n = world_sense(w, w->X, SENSE_BUF);
    st->n_sources = (uint32_t)n + (uint32_t)w->extra_sources;
    for (size_t k = 0; k < n && k < APF_SOURCE_CAPACITY; k++) memcpy(st->sources[k], SENSE_BUF[k], sizeof SENSE_BUF[k]);
}

static void ack(plan_in_t *in, uint32_t seq, uint64_t hash, int32_t code)
{
    memset(in, 0, sizeof *in);
    in->kind = NODE_MSG_RUN;
    in->u.run.seq = seq;
    in->u.run.kind = NODE_RUN_ACK;
    in->u.run.config_hash = hash;
    in->u.run.code = code;
}

/* The plant's answer to request req (as sil/plants/robot.py answers). */
static const plan_in_t *world_answer(world_t *w, const node_msg_t *req, uint64_t hash)
{
    if (req->kind == NODE_MSG_RUN) {
        const node_run_msg_t *r = &req->u.run;
        if (r->kind == NODE_RUN_BEGIN_ITERATION) {
            w->X[0] = w->s.start[0];
            w->X[1] = w->s.start[1];
            w->X[2] = w->s.dim == 3 ? w->s.start[2] : 0.0;
            w->j = 0u;
            world_state(w, r->seq, &w->last_reply);
        } else {
            ack(&w->last_reply, r->seq, hash, 0);
        }
    } else {
        assert_int_equal(req->kind, NODE_MSG_PLAN_CMD);
        const node_plan_cmd_t *c = &req->u.plan_cmd;
        if (c->status == NODE_PLAN_CMD_MOVING) {
            memcpy(w->X, c->next, sizeof w->X);
            w->moves += 1u;
        }
        w->j = c->j;
        world_state(w, c->seq, &w->last_reply);
    }
    return &w->last_reply;
}

static const node_msg_t *request_of(const node_output_t *out)
{
    const node_msg_t *r = NULL;
    for (uint32_t i = 0u; i < out->n_msgs; ++i)
        if (out->msgs[i].kind == NODE_MSG_RUN || out->msgs[i].kind == NODE_MSG_PLAN_CMD)
            r = &out->msgs[i];
    return r;
}

static const node_msg_t *find(const node_output_t *out, node_msg_kind_t kind)
{
    for (uint32_t i = 0u; i < out->n_msgs; ++i)
        if (out->msgs[i].kind == kind) return &out->msgs[i];
    return NULL;
}

static node_plan_config_t config_of(const scenario_t *s, apf_method_t method, uint32_t seq0)
{
    node_plan_config_t c;
    memset(&c, 0, sizeof c);
    c.planner = s->planner;
    c.planner.method = method;
    memcpy(c.start, s->start, sizeof c.start);
    memcpy(c.goal, s->goal, sizeof c.goal);
    c.config_hash = 0x5eed5eedu;
    c.seq0 = seq0;
    c.resend_us = RESEND_US;
    c.timeout_us = TIMEOUT_US;
    return c;
}

typedef struct {
    size_t n;
    navctl_real_t pts[MAX_PATH][3];
    pm_result_t pm;
    long vt[PM_VT_CAPACITY];
    size_t nvt;
    apf_run_status_t status;
} direct_t;

static direct_t D;
static node_plan_result_t R;      /* the node's final result */
static long R_VT[PM_VT_CAPACITY];

/* Runs np to the end against w, answering at once; the commanded path into *path. */
static int run_lockstep(node_plan_t *np, world_t *w, direct_t *path)
{
    node_output_t out;
    plan_in_t begin = { .kind = NODE_MSG_BEGIN };
    int64_t now = 0;
    plan_step(np, &begin, now, &out);
    path->n = 0;
    while (!node_plan_is_done(np)) {
        const node_msg_t *req = request_of(&out);
        assert_non_null(req);
        if (req->kind == NODE_MSG_PLAN_CMD && req->u.plan_cmd.status == NODE_PLAN_CMD_MOVING) {
            assert_true(path->n < MAX_PATH);
            memcpy(path->pts[path->n++], req->u.plan_cmd.next, sizeof path->pts[0]);
        }
        const plan_in_t *in = world_answer(w, req, np->cfg.config_hash);
        now += 10;
        plan_step(np, in, now, &out);
    }
    const node_msg_t *r = find(&out, NODE_MSG_PLAN_RESULT);
    assert_non_null(r);
    R = *r->u.plan_result;
    memcpy(R_VT, R.vt_steps, sizeof R_VT);
    assert_non_null(find(&out, NODE_MSG_STATUS));
    return node_plan_exit_code(np);
}

/* navctl-plan's loop in process: the moves and the metrics. */
static void run_direct(const scenario_t *s, apf_method_t method, direct_t *d)
{
    apf_config_t c = s->planner;
    c.method = method;
    static apf_t p;
    pm_t pm;
    assert_int_equal(apf_configure(&p, &c), NAVCTL_OK);
    assert_int_equal(apf_set_task(&p, s->start, s->goal), NAVCTL_OK);
    assert_int_equal(pm_init(&pm, s->dim, p.cfg.turn_deg), NAVCTL_OK);
    navctl_real_t X[3] = { s->start[0], s->start[1], s->dim == 3 ? s->start[2] : 0.0 };
    assert_int_equal(pm_add_point(&pm, X, geom_clearance(s, X)), NAVCTL_OK);
    d->n = 0;
    d->nvt = 0;
    apf_step_out_t o;
    for (;;) {
        const size_t n = world_sense(&W, X, SENSE_BUF);
        assert_int_equal(apf_step(&p, X, (const navctl_real_t (*)[3])SENSE_BUF, n, &o), NAVCTL_OK);
        if (o.vt_created) {
            pm_add_vt(&pm, o.j);
            d->vt[d->nvt++] = o.j;
        }
        if (o.status != APF_MOVING) break;
        memcpy(X, o.next, sizeof X);
        memcpy(d->pts[d->n++], X, sizeof X);
        assert_int_equal(pm_add_point(&pm, X, geom_clearance(s, X)), NAVCTL_OK);
    }
    if (o.status == APF_REACHED) pm_add_point(&pm, s->goal, geom_clearance(s, s->goal));
    pm_set_iterations(&pm, o.j);
    pm_result(&pm, &d->pm);
    d->status = o.status;
}

static void check_matches_direct(const char *name, apf_method_t method, uint32_t seq0)
{
    world_load(&W, name);
    node_plan_config_t c = config_of(&W.s, method, seq0);
    assert_int_equal(node_plan_configure(&NP, &c), NAVCTL_OK);
    static direct_t got;
    const int code = run_lockstep(&NP, &W, &got);
    run_direct(&W.s, method, &D);
    assert_int_equal(code, D.status == APF_REACHED ? NODE_EXIT_DONE : NODE_EXIT_UNREACHED);
    assert_true(R.finished);
    assert_int_equal(R.status, D.status);
    assert_int_equal(got.n, D.n);
    assert_memory_equal(got.pts, D.pts, D.n * sizeof D.pts[0]); /* bit for bit */
    assert_memory_equal(&R.metrics.length, &D.pm.length, sizeof D.pm.length);
    assert_memory_equal(&R.metrics.min_clear, &D.pm.min_clear, sizeof D.pm.min_clear);
    assert_memory_equal(&R.metrics.Q, &D.pm.Q, sizeof D.pm.Q);
    assert_int_equal(R.metrics.turns, D.pm.turns);
    assert_memory_equal(R.metrics.turns_fixed, D.pm.turns_fixed, sizeof D.pm.turns_fixed);
    assert_int_equal(R.metrics.iterations, D.pm.iterations);
    assert_int_equal(R.metrics.n_points, D.pm.n_points);
    assert_int_equal(R.metrics.n_vt, (long)D.nvt);
    assert_memory_equal(R_VT, D.vt, D.nvt * sizeof D.vt[0]);
    assert_int_equal(W.moves, D.n);
    assert_int_equal(NP.s.counters.resends + NP.s.counters.duplicates + NP.s.counters.stale +
                     NP.s.counters.unexpected + NP.s.counters.malformed, 0);
    /* requests: START, BEGIN, one command per move, the final command, STOP */
    assert_true(NP.s.seq == seq0 + (uint32_t)(1 + 1 + D.n + 1 + 1 - 1));
}

/* Starts np and answers START and BEGIN (np then waits for the answer to command j = 1). */
static void start_to_first_command(node_plan_t *np, world_t *w, node_output_t *out)
{
    plan_in_t begin = { .kind = NODE_MSG_BEGIN };
    plan_step(np, &begin, 0, out);
    assert_int_equal(out->n_msgs, 1);
    assert_int_equal(out->msgs[0].u.run.kind, NODE_RUN_START);
    assert_int_equal(out->msgs[0].u.run.K, w->s.dim);
    plan_step(np, world_answer(w, &out->msgs[0], np->cfg.config_hash), 10, out);
    assert_int_equal(out->event, NODE_EV_STARTED);
    assert_int_equal(request_of(out)->u.run.kind, NODE_RUN_BEGIN_ITERATION);
    plan_step(np, world_answer(w, request_of(out), np->cfg.config_hash), 20, out);
    assert_int_equal(request_of(out)->kind, NODE_MSG_PLAN_CMD);
    assert_int_equal(request_of(out)->u.plan_cmd.j, 1);
}

/* ------------------------------------------------------------ tests */

static void test_every_method_matches_in_process(void **st)
{
    (void)st;
    const apf_method_t m[4] = { APF_TRADITIONAL, APF_GNRON, APF_CONV_VT, APF_EXP_VT };
    for (int i = 0; i < 4; i++) {
        check_matches_direct("concave", m[i], 1u);
        check_matches_direct("3D-1", m[i], 7u);
    }
}

static void test_golden_concave_exp_vt_and_first_step(void **st)
{
    (void)st;
    check_matches_direct("concave", APF_EXP_VT, 1u);
    assert_int_equal(NP.s.exit_code, NODE_EXIT_DONE);
    assert_int_equal(R.metrics.iterations, 95);
    assert_int_equal(R.metrics.turns, 37);
    assert_true(D.pts[0][0] == 4.141421356237309 && D.pts[0][1] == 4.141421356237309);
    assert_int_equal(R.collisions, 0);
    assert_int_equal(R.first_collision_j, -1);
}

static void test_sequence_wraps_around(void **st)
{
    (void)st;
    check_matches_direct("I", APF_CONV_VT, 0xFFFFFFF0u);
    assert_true(NP.s.seq < 1000u);
    check_matches_direct("L", APF_EXP_VT, 0x7FFFFFF0u);
}

static void test_max_steps_exits_one(void **st)
{
    (void)st;
    world_load(&W, "U");
    node_plan_config_t c = config_of(&W.s, APF_GNRON, 1u);
    c.planner.J = 5;
    assert_int_equal(node_plan_configure(&NP, &c), NAVCTL_OK);
    static direct_t got;
    assert_int_equal(run_lockstep(&NP, &W, &got), NODE_EXIT_UNREACHED);
    assert_int_equal(R.status, APF_MAX_STEPS);
    assert_int_equal(R.exit_code, NODE_EXIT_UNREACHED);
    assert_int_equal(R.metrics.iterations, 5);
    assert_int_equal(R.metrics.n_points, 6); /* start + 5 moves, no goal */
    assert_int_equal(got.n, 5);
}

static void test_validate_names_parameter(void **st)
{
    (void)st;
    world_load(&W, "concave");
    const char *p = NULL;
    node_plan_config_t c = config_of(&W.s, APF_EXP_VT, 1u);
    assert_int_equal(node_plan_validate(&c, &p), NAVCTL_OK);
    c.planner.kappa = -1.0;
    assert_int_equal(node_plan_validate(&c, &p), NAVCTL_E_P_KAPPA);
    assert_string_equal(p, "kappa");
    c = config_of(&W.s, APF_EXP_VT, 1u);
    c.start[1] = NAN;
    assert_int_equal(node_plan_validate(&c, &p), NAVCTL_E_P_START);
    assert_string_equal(p, "start");
    c = config_of(&W.s, APF_EXP_VT, 1u);
    c.goal[0] = INFINITY;
    assert_int_equal(node_plan_validate(&c, &p), NAVCTL_E_P_GOAL);
    assert_string_equal(p, "goal");
    c = config_of(&W.s, APF_EXP_VT, 1u);
    c.resend_us = 0;
    assert_int_equal(node_plan_validate(&c, &p), NAVCTL_E_RANGE);
    assert_string_equal(p, "resend");
    c = config_of(&W.s, APF_EXP_VT, 1u);
    c.timeout_us = -1;
    assert_int_equal(node_plan_validate(&c, &p), NAVCTL_E_RANGE);
    assert_string_equal(p, "timeout");
    assert_int_equal(node_plan_validate(NULL, &p), NAVCTL_E_NULL);
    /* a refused configuration leaves the node unconfigured: steps do nothing */
    memset(&NP2, 0, sizeof NP2);
    assert_int_equal(node_plan_configure(&NP2, &c), NAVCTL_E_RANGE);
    node_output_t out;
    plan_in_t begin = { .kind = NODE_MSG_BEGIN };
    plan_step(&NP2, &begin, 0, &out);
    assert_int_equal(out.n_msgs, 0);
    assert_int_equal(node_plan_deadline_us(&NP2), INT64_MAX);
    assert_int_equal(node_plan_exit_code(&NP2), -1);
}

static void test_duplicates_stale_unexpected_malformed_ignored(void **st)
{
    (void)st;
    world_load(&W, "concave");
    node_plan_config_t c = config_of(&W.s, APF_EXP_VT, 0xFFFFFFFEu);
    assert_int_equal(node_plan_configure(&NP, &c), NAVCTL_OK);
    node_output_t out;
    start_to_first_command(&NP, &W, &out);
    const node_msg_t cmd1 = *request_of(&out);
    assert_true(cmd1.u.plan_cmd.seq == 0u); /* START 2^32-2, BEGIN 2^32-1, then 0 */
    static plan_in_t first_state;
    first_state = W.last_reply; /* the answer to BEGIN */
    /* the previous answer again: a duplicate */
    plan_step(&NP, &first_state, 30, &out);
    assert_int_equal(out.n_msgs, 0);
    assert_int_equal(NP.s.counters.duplicates, 1);
    /* START's ACK again: stale */
    ack(&IN, 0xFFFFFFFEu, c.config_hash, 0);
    plan_step(&NP, &IN, 31, &out);
    assert_int_equal(NP.s.counters.stale, 1);
    /* a future seq, the right seq with the wrong j, the wrong kind: unexpected */
    IN = first_state;
    IN.u.state.seq = 5u;
    plan_step(&NP, &IN, 32, &out);
    IN = first_state;
    IN.u.state.seq = 0u;
    IN.u.state.j = 2u;
    plan_step(&NP, &IN, 33, &out);
    ack(&IN, 0u, c.config_hash, 0);
    plan_step(&NP, &IN, 34, &out);
    assert_int_equal(out.n_msgs, 0);
    assert_int_equal(NP.s.counters.unexpected, 3);
    /* the right seq and j but unusable contents: malformed, ignored */
    IN = first_state;
    IN.u.state.seq = 0u;
    IN.u.state.j = 1u;
    IN.u.state.position[0] = NAN;
    plan_step(&NP, &IN, 35, &out);
    IN.u.state.position[0] = 4.0;
    IN.u.state.dim = 3;
    plan_step(&NP, &IN, 36, &out);
    IN.u.state.dim = 2;
    IN.u.state.clearance = NAN;
    plan_step(&NP, &IN, 37, &out);
    IN.kind = NODE_MSG_MALFORMED;
    plan_step(&NP, &IN, 38, &out);
    assert_int_equal(out.n_msgs, 0);
    assert_int_equal(NP.s.counters.malformed, 4);
    assert_int_equal(NP.s.phase, NODE_RUNNING);
    /* the right answer advances; the robot moved once */
    plan_step(&NP, world_answer(&W, &cmd1, c.config_hash), 40, &out);
    assert_int_equal(request_of(&out)->u.plan_cmd.j, 2);
    assert_true(request_of(&out)->u.plan_cmd.seq == 1u);
    assert_int_equal(W.moves, 1);
    assert_int_equal(NP.s.counters.rx, 2 + 10);
}

static void test_resend_then_plant_lost(void **st)
{
    (void)st;
    world_load(&W, "concave");
    node_plan_config_t c = config_of(&W.s, APF_CONV_VT, 100u);
    assert_int_equal(node_plan_configure(&NP, &c), NAVCTL_OK);
    assert_int_equal(node_plan_deadline_us(&NP), INT64_MAX);
    node_output_t out;
    start_to_first_command(&NP, &W, &out);
    const node_msg_t cmd = *request_of(&out);
    const int64_t t0 = 20;
    assert_int_equal(node_plan_deadline_us(&NP), t0 + RESEND_US);
    plan_step(&NP, NULL, t0 + RESEND_US - 1, &out);
    assert_int_equal(out.n_msgs, 0);
    plan_step(&NP, NULL, t0 + RESEND_US, &out);
    assert_true(out.resend);
    assert_int_equal(out.n_msgs, 1);
    assert_int_equal(out.msgs[0].kind, NODE_MSG_PLAN_CMD); /* the same request, same seq */
    assert_int_equal(out.msgs[0].u.plan_cmd.seq, cmd.u.plan_cmd.seq);
    assert_int_equal(out.msgs[0].u.plan_cmd.j, cmd.u.plan_cmd.j);
    assert_memory_equal(out.msgs[0].u.plan_cmd.next, cmd.u.plan_cmd.next, sizeof cmd.u.plan_cmd.next);
    int64_t t = t0 + RESEND_US;
    while (t + RESEND_US < t0 + TIMEOUT_US) {
        t += RESEND_US;
        plan_step(&NP, NULL, t, &out);
        assert_true(out.resend);
    }
    plan_step(&NP, NULL, t0 + TIMEOUT_US, &out);
    assert_int_equal(out.event, NODE_EV_PLANT_LOST);
    assert_true(node_plan_is_done(&NP));
    assert_int_equal(node_plan_exit_code(&NP), NODE_EXIT_PLANT_LOST);
    /* safe command (hold at the last reported position = the start), STOP(4), result, status */
    assert_int_equal(out.n_msgs, 4);
    assert_int_equal(out.msgs[0].kind, NODE_MSG_PLAN_CMD);
    assert_int_equal(out.msgs[0].u.plan_cmd.status, NODE_PLAN_CMD_SAFE_PLANT_LOST);
    assert_true(out.msgs[0].u.plan_cmd.next[0] == 4.0 && out.msgs[0].u.plan_cmd.next[1] == 4.0);
    assert_int_equal(out.msgs[1].u.run.kind, NODE_RUN_STOP);
    assert_int_equal(out.msgs[1].u.run.code, NODE_EXIT_PLANT_LOST);
    assert_int_equal(out.msgs[2].kind, NODE_MSG_PLAN_RESULT);
    assert_int_equal(out.msgs[2].u.plan_result->exit_code, NODE_EXIT_PLANT_LOST);
    assert_false(out.msgs[2].u.plan_result->finished);
    assert_int_equal(out.msgs[2].u.plan_result->metrics.n_points, 1); /* the start */
    assert_int_equal(out.msgs[3].kind, NODE_MSG_STATUS);
    assert_int_equal(NP.s.counters.timeouts, 1);
    assert_true(NP.s.counters.resends >= 20);
    assert_int_equal(node_plan_deadline_us(&NP), INT64_MAX);
}

static void test_late_answer_below_timeout_changes_nothing(void **st)
{
    (void)st;
    world_load(&W, "I");
    node_plan_config_t c = config_of(&W.s, APF_EXP_VT, 1u);
    assert_int_equal(node_plan_configure(&NP, &c), NAVCTL_OK);
    node_output_t out;
    plan_in_t begin = { .kind = NODE_MSG_BEGIN };
    int64_t now = 0;
    plan_step(&NP, &begin, now, &out);
    static direct_t got;
    got.n = 0;
    uint32_t k = 0;
    while (!node_plan_is_done(&NP)) {
        const node_msg_t req = *request_of(&out);
        if (req.kind == NODE_MSG_PLAN_CMD && req.u.plan_cmd.status == NODE_PLAN_CMD_MOVING)
            memcpy(got.pts[got.n++], req.u.plan_cmd.next, sizeof got.pts[0]);
        if (++k % 7 == 0) { /* every 7th answer late: re-sends, then the plant answers twice */
            for (int r = 0; r < 3; r++) {
                now += RESEND_US;
                plan_step(&NP, NULL, now, &out);
                assert_true(out.resend);
            }
            const plan_in_t *a = world_answer(&W, &req, c.config_hash);
            plan_step(&NP, a, ++now, &out);
            const node_output_t keep = out;
            plan_step(&NP, a, ++now, &out); /* the duplicate answer: ignored */
            assert_int_equal(out.n_msgs, 0);
            out = keep;
        } else {
            plan_step(&NP, world_answer(&W, &req, c.config_hash), ++now, &out);
        }
    }
    run_direct(&W.s, APF_EXP_VT, &D);
    assert_int_equal(node_plan_exit_code(&NP), NODE_EXIT_DONE);
    assert_int_equal(got.n, D.n);
    assert_memory_equal(got.pts, D.pts, D.n * sizeof D.pts[0]);
    node_plan_get_result(&NP, &R);
    assert_memory_equal(&R.metrics.length, &D.pm.length, sizeof D.pm.length);
    assert_true(NP.s.counters.duplicates > 0u && NP.s.counters.resends > 0u);
    assert_int_equal(NP.s.counters.timeouts, 0);
}

static void test_mismatch_stops_with_six(void **st)
{
    (void)st;
    world_load(&W, "concave");
    node_plan_config_t c = config_of(&W.s, APF_EXP_VT, 1u);
    assert_int_equal(node_plan_configure(&NP, &c), NAVCTL_OK);
    node_output_t out;
    plan_in_t begin = { .kind = NODE_MSG_BEGIN };
    plan_step(&NP, &begin, 0, &out);
    ack(&IN, out.msgs[0].u.run.seq, 0xdeadu, NODE_ACK_MISMATCH);
    plan_step(&NP, &IN, 10, &out);
    assert_int_equal(out.event, NODE_EV_MISMATCH);
    assert_int_equal(NP.s.peer_hash, 0xdeadu);
    const node_msg_t *stop = request_of(&out);
    assert_int_equal(stop->u.run.kind, NODE_RUN_STOP);
    assert_int_equal(stop->u.run.code, NODE_EXIT_MISMATCH);
    ack(&IN, stop->u.run.seq, 0xdeadu, NODE_ACK_MISMATCH);
    plan_step(&NP, &IN, 20, &out);
    assert_int_equal(out.event, NODE_EV_DONE);
    assert_int_equal(node_plan_exit_code(&NP), NODE_EXIT_MISMATCH);
    assert_non_null(find(&out, NODE_MSG_PLAN_RESULT));
    assert_int_equal(W.moves, 0);
}

static void test_too_many_sources_is_a_planner_error(void **st)
{
    (void)st;
    world_load(&W, "concave");
    node_plan_config_t c = config_of(&W.s, APF_EXP_VT, 1u);
    assert_int_equal(node_plan_configure(&NP, &c), NAVCTL_OK);
    node_output_t out;
    start_to_first_command(&NP, &W, &out);
    W.extra_sources = (int)APF_SOURCE_CAPACITY + 1; /* the next state reports > capacity */
    plan_step(&NP, world_answer(&W, request_of(&out), c.config_hash), 30, &out);
    assert_int_equal(out.event, NODE_EV_PLANNER_ERROR);
    assert_int_equal(NP.planner_error, NAVCTL_E_CAPACITY);
    const node_msg_t safe = *request_of(&out);
    assert_int_equal(safe.u.plan_cmd.status, NODE_PLAN_CMD_SAFE_ERROR);
    assert_memory_equal(safe.u.plan_cmd.next, W.X, sizeof W.X); /* hold where the robot is */
    const uint32_t moves = W.moves;
    plan_step(&NP, world_answer(&W, &safe, c.config_hash), 40, &out);
    assert_int_equal(W.moves, moves);
    const node_msg_t *stop = request_of(&out);
    assert_int_equal(stop->u.run.code, NODE_EXIT_USAGE);
    plan_step(&NP, world_answer(&W, stop, c.config_hash), 50, &out);
    assert_int_equal(node_plan_exit_code(&NP), NODE_EXIT_USAGE);
    const node_msg_t *r = find(&out, NODE_MSG_PLAN_RESULT);
    assert_non_null(r);
    assert_int_equal(r->u.plan_result->planner_error, NAVCTL_E_CAPACITY);
    assert_false(r->u.plan_result->finished);
}

static void test_collision_is_counted(void **st)
{
    (void)st;
    world_load(&W, "concave");
    node_plan_config_t c = config_of(&W.s, APF_GNRON, 1u);
    assert_int_equal(node_plan_configure(&NP, &c), NAVCTL_OK);
    node_output_t out;
    start_to_first_command(&NP, &W, &out);
    const node_msg_t cmd = *request_of(&out);
    const plan_in_t *a = world_answer(&W, &cmd, c.config_hash);
    IN = *a;
    IN.u.state.collision = true;
    IN.u.state.clearance = -0.25;
    plan_step(&NP, &IN, 30, &out);
    assert_int_equal(request_of(&out)->u.plan_cmd.j, 2); /* the plan goes on */
    node_plan_get_result(&NP, &R);
    assert_int_equal(R.collisions, 1);
    assert_int_equal(R.first_collision_j, 1);
    assert_true(R.metrics.min_clear == -0.25);
}

static int teardown(void **st)
{
    (void)st;
    scenario_free(&W.s);
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_method_matches_in_process),
        cmocka_unit_test(test_golden_concave_exp_vt_and_first_step),
        cmocka_unit_test(test_sequence_wraps_around),
        cmocka_unit_test(test_max_steps_exits_one),
        cmocka_unit_test(test_validate_names_parameter),
        cmocka_unit_test(test_duplicates_stale_unexpected_malformed_ignored),
        cmocka_unit_test(test_resend_then_plant_lost),
        cmocka_unit_test(test_late_answer_below_timeout_changes_nothing),
        cmocka_unit_test(test_mismatch_stops_with_six),
        cmocka_unit_test(test_too_many_sources_is_a_planner_error),
        cmocka_unit_test(test_collision_is_counted),
    };
    return cmocka_run_group_tests(tests, NULL, teardown);
}
