/* test_node.c - cmocka tests of the node's run state machine (firmware/loop/node) with no
 * transport: the tests play the plant, deliver (or withhold) answers and advance time. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "mfac.h"
#include "mfacf.h"
#include "mimo2_plant.h"
#include "node.h"
#include "tracking_plant.h"

#define MS 1000              /* microseconds per millisecond */
#define RESEND_US (200 * MS)
#define TIMEOUT_US (5000 * MS)

static node_t N;   /* large state: off the stack */
static node_t N2;
static mfac_t T;
static mfacf_t F;   /* the family's controller run by the node */
static mfacf_t F2;  /* the same, run in-process */

static node_config_t config(mfac_law_t law, uint32_t K, uint32_t iterations, uint32_t seq0)
{
    node_config_t c;
    memset(&c, 0, sizeof c); /* every byte defined: the node keeps a copy that tests compare */
    mfac_config_default(&c.tracker);
    c.tracker.law = law;
    c.tracker.K = K;
    c.mode = NODE_MODE_TRACK;
    c.iterations = iterations;
    c.diverge_limit = 1e6;
    c.config_hash = 0x1234abcdu;
    c.seq0 = seq0;
    c.resend_us = RESEND_US;
    c.timeout_us = TIMEOUT_US;
    return c;
}

/* ------------------------------------------------------------ a plant played by the test */
typedef struct {
    tracking_plant_t plant;
    uint64_t hash;
    int32_t ack_code;
    uint32_t n, k;
    double y;
    int64_t t_us;
    uint32_t steps;          /* plant steps taken (never twice for one request) */
    node_msg_t last_reply;
} test_plant_t;

static void plant_init(test_plant_t *p, uint64_t hash)
{
    memset(p, 0, sizeof *p);
    p->plant.ak = PLANT_AK_PAPER;
    p->plant.model = PLANT_MODEL_PAPER;
    p->hash = hash;
}

static node_msg_t ack(uint32_t seq, uint64_t hash, int32_t code)
{
    node_msg_t m;
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_RUN;
    m.u.run.seq = seq;
    m.u.run.kind = NODE_RUN_ACK;
    m.u.run.config_hash = hash;
    m.u.run.code = code;
    return m;
}

static node_msg_t state(uint32_t seq, uint32_t n, uint32_t k, double y, double yd)
{
    node_msg_t m;
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_TRACK_STATE;
    m.u.state.seq = seq;
    m.u.state.iteration = n;
    m.u.state.k = k;
    m.u.state.y = y;
    m.u.state.yd = yd;
    return m;
}

/* The plant's answer to request req (SPEC 2.3 plant, as the plant processes answer). */
static node_msg_t plant_answer(test_plant_t *p, const node_msg_t *req)
{
    node_msg_t a;
    if (req->kind == NODE_MSG_RUN) {
        const node_run_msg_t *r = &req->u.run;
        if (r->kind == NODE_RUN_BEGIN_ITERATION) {
            p->n = r->iteration;
            p->k = 1u;
            p->y = 0.0;
            a = state(r->seq, p->n, 1u, 0.0, tracking_plant_yd_next(1u));
        } else {
            a = ack(r->seq, p->hash, r->kind == NODE_RUN_START ? p->ack_code : 0);
        }
    } else {
        assert_int_equal(req->kind, NODE_MSG_TRACK_CMD);
        p->y = tracking_plant_step(&p->plant, p->k, p->y, req->u.cmd.u);
        p->k += 1u;
        p->steps += 1u;
        a = state(req->u.cmd.seq, p->n, p->k, p->y, tracking_plant_yd_next(p->k));
    }
    p->last_reply = a;
    return a;
}

/* The request among out's messages (the last non-status one); NULL if none. */
static const node_msg_t *request_of(const node_output_t *out)
{
    const node_msg_t *r = NULL;
    for (uint32_t i = 0u; i < out->n_msgs; ++i)
        if (out->msgs[i].kind != NODE_MSG_STATUS) r = &out->msgs[i];
    return r;
}

/* Runs nd to the end against p, answering at once; mse[] per iteration; returns exit code. */
static int run_lockstep(node_t *nd, test_plant_t *p, double *mse, uint32_t max_mse)
{
    node_output_t out;
    node_msg_t in = { .kind = NODE_MSG_BEGIN };
    int64_t now = 0;
    uint32_t iters = 0u;
    node_step(nd, &in, now, &out);
    while (!node_is_done(nd)) {
        const node_msg_t *req = request_of(&out);
        assert_non_null(req);
        in = plant_answer(p, req);
        now += 10;
        node_step(nd, &in, now, &out);
        if (out.event == NODE_EV_ITERATION_END && iters < max_mse) mse[iters++] = (double)nd->last_mse;
    }
    return node_exit_code(nd);
}

/* The same experiment in-process (as navctl-track runs it). */
static uint32_t run_direct(const mfac_config_t *c, uint32_t iterations, double *mse)
{
    tracking_plant_t pl = { PLANT_AK_PAPER, 0.0, PLANT_MODEL_PAPER };
    assert_int_equal(mfac_configure(&T, c), NAVCTL_OK);
    for (uint32_t n = 0u; n < iterations; ++n) {
        double y = 0.0;
        for (unsigned k = 1u; k <= c->K; ++k) {
            navctl_real_t u;
            assert_int_equal(mfac_step(&T, y, tracking_plant_yd_next(k), &u), NAVCTL_OK);
            y = tracking_plant_step(&pl, k, y, u);
        }
        assert_int_equal(mfac_end_iteration(&T, y), NAVCTL_OK);
        navctl_real_t m, mx;
        assert_int_equal(mfac_last_metrics(&T, &m, &mx), NAVCTL_OK);
        mse[n] = m;
    }
    return iterations;
}

/* Starts nd and answers START (so the node waits for the state k = 1). */
static void start_and_ack(node_t *nd, test_plant_t *p, node_output_t *out)
{
    node_msg_t in = { .kind = NODE_MSG_BEGIN };
    node_step(nd, &in, 0, out);
    assert_int_equal(out->n_msgs, 1);
    assert_int_equal(out->msgs[0].kind, NODE_MSG_RUN);
    assert_int_equal(out->msgs[0].u.run.kind, NODE_RUN_START);
    in = plant_answer(p, &out->msgs[0]);
    node_step(nd, &in, 10, out);
    assert_int_equal(out->event, NODE_EV_STARTED);
}

/* ------------------------------------------------------------ tests */

static void test_serial_numbers(void **st)
{
    (void)st;
    assert_true(node_seq_lt(1u, 2u));
    assert_false(node_seq_lt(2u, 1u));
    assert_false(node_seq_lt(7u, 7u));
    assert_false(node_seq_gt(7u, 7u));
    assert_true(node_seq_lt(0xFFFFFFFFu, 0u)); /* wrap-around */
    assert_true(node_seq_gt(0u, 0xFFFFFFFFu));
    assert_true(node_seq_gt(5u, 0xFFFFFFF0u));
    assert_true(node_seq_lt(0u, 0x7FFFFFFFu));
    assert_false(node_seq_lt(0u, 0x80000000u)); /* exactly 2^31 apart: incomparable */
    assert_false(node_seq_gt(0u, 0x80000000u));
    assert_true(node_seq_gt(0x80000001u, 2u)); /* 2^31 - 1 ahead */
    assert_true(node_seq_lt(0x80000002u, 1u)); /* 2^31 + 1 ahead = behind */
}

static void test_fnv1a64(void **st)
{
    (void)st;
    assert_true(node_fnv1a64("", 0u) == 0xcbf29ce484222325u);
    assert_true(node_fnv1a64("a", 1u) == 0xaf63dc4c8601ec8cu);
    assert_true(node_fnv1a64("foobar", 6u) == 0x85944171f73967e8u);
}

static void test_validate_names_parameter(void **st)
{
    (void)st;
    const char *p = NULL;
    node_config_t c = config(MFAC_LAW_CONVENTIONAL, 10u, 1u, 1u);
    assert_int_equal(node_validate(&c, &p), NAVCTL_OK);
    c.iterations = 0u;
    assert_int_equal(node_validate(&c, &p), NAVCTL_E_RANGE);
    assert_string_equal(p, "iterations");
    c = config(MFAC_LAW_CONVENTIONAL, 10u, 1u, 1u);
    c.tracker.alpha = -1.0;
    assert_int_equal(node_validate(&c, &p), NAVCTL_E_P_ALPHA);
    assert_string_equal(p, "alpha");
    c = config(MFAC_LAW_CONVENTIONAL, 1u, 1u, 1u);
    assert_int_equal(node_validate(&c, &p), NAVCTL_E_P_K);
    assert_string_equal(p, "K");
    c = config(MFAC_LAW_CONVENTIONAL, 10u, 1u, 1u);
    c.diverge_limit = NAN;
    assert_int_equal(node_validate(&c, &p), NAVCTL_E_RANGE);
    assert_string_equal(p, "diverge_limit");
    c = config(MFAC_LAW_CONVENTIONAL, 10u, 1u, 1u);
    c.resend_us = 0;
    assert_int_equal(node_validate(&c, &p), NAVCTL_E_RANGE);
    assert_string_equal(p, "resend");
    c = config(MFAC_LAW_CONVENTIONAL, 10u, 1u, 1u);
    c.timeout_us = -5;
    assert_int_equal(node_validate(&c, &p), NAVCTL_E_RANGE);
    assert_string_equal(p, "timeout");
    assert_int_equal(node_validate(NULL, &p), NAVCTL_E_NULL);
    /* a refused configuration leaves the node unconfigured: steps do nothing */
    memset(&N2, 0, sizeof N2);
    assert_int_equal(node_configure(&N2, &c), NAVCTL_E_RANGE);
    node_output_t out;
    node_msg_t in = { .kind = NODE_MSG_BEGIN };
    node_step(&N2, &in, 0, &out);
    assert_int_equal(out.n_msgs, 0);
    assert_int_equal(node_deadline_us(&N2), INT64_MAX);
}

static void check_matches_direct(mfac_law_t law, uint32_t seq0)
{
    enum { K = 40, ITER = 4 };
    double got[ITER] = { 0 }, want[ITER];
    node_config_t c = config(law, K, ITER, seq0);
    assert_int_equal(node_configure(&N, &c), NAVCTL_OK);
    test_plant_t p;
    plant_init(&p, c.config_hash);
    assert_int_equal(run_lockstep(&N, &p, got, ITER), NODE_EXIT_DONE);
    run_direct(&c.tracker, ITER, want);
    assert_memory_equal(got, want, sizeof got); /* bit for bit */
    assert_int_equal(N.iterations_done, ITER);
    assert_int_equal(p.steps, K * ITER);
    /* requests: START, per iteration BEGIN + K commands + END, then STOP */
    assert_true(N.s.seq == seq0 + (uint32_t)(1 + ITER * (K + 2) + 1 - 1));
    assert_int_equal(N.s.counters.resends, 0);
    assert_int_equal(N.s.counters.duplicates + N.s.counters.stale + N.s.counters.unexpected, 0);
}

static void test_lockstep_matches_in_process(void **st)
{
    (void)st;
    check_matches_direct(MFAC_LAW_CONVENTIONAL, 1u);
    check_matches_direct(MFAC_LAW_EXPONENTIAL, 1u);
}

static void test_sequence_wraps_around(void **st)
{
    (void)st;
    check_matches_direct(MFAC_LAW_CONVENTIONAL, 0xFFFFFFF0u); /* wraps through 0 mid-run */
    assert_true(N.s.seq < 1000u);
    check_matches_direct(MFAC_LAW_EXPONENTIAL, 0x7FFFFFF8u); /* crosses 2^31 */
}

static void test_duplicates_stale_and_future_ignored(void **st)
{
    (void)st;
    node_config_t c = config(MFAC_LAW_CONVENTIONAL, 20u, 1u, 0xFFFFFFFEu);
    assert_int_equal(node_configure(&N, &c), NAVCTL_OK);
    test_plant_t p;
    plant_init(&p, c.config_hash);
    node_output_t out;
    start_and_ack(&N, &p, &out);
    node_msg_t first_state = plant_answer(&p, request_of(&out)); /* BEGIN -> state k = 1 */
    node_step(&N, &first_state, 20, &out);
    const node_msg_t cmd1 = *request_of(&out);
    assert_int_equal(cmd1.kind, NODE_MSG_TRACK_CMD);
    assert_int_equal(cmd1.u.cmd.k, 1);
    assert_true(cmd1.u.cmd.seq == 0u); /* seq0 = 2^32 - 2: START, BEGIN, then 0 */
    /* the previous answer again (the plant re-sent it): ignored, counted as a duplicate */
    node_step(&N, &first_state, 30, &out);
    assert_int_equal(out.n_msgs, 0);
    assert_int_equal(N.s.counters.duplicates, 1);
    /* an older answer (the START's ACK): stale */
    node_msg_t old = ack(0xFFFFFFFEu, c.config_hash, 0);
    node_step(&N, &old, 31, &out);
    assert_int_equal(out.n_msgs, 0);
    assert_int_equal(N.s.counters.stale, 1);
    /* a future seq: unexpected */
    node_msg_t fut = state(5u, 1u, 2u, 0.1, 0.5);
    node_step(&N, &fut, 32, &out);
    assert_int_equal(N.s.counters.unexpected, 1);
    /* the right seq with the wrong k or iteration, or the wrong kind: unexpected */
    node_msg_t wrong_k = state(0u, 1u, 3u, 0.1, 0.5);
    node_step(&N, &wrong_k, 33, &out);
    node_msg_t wrong_n = state(0u, 2u, 2u, 0.1, 0.5);
    node_step(&N, &wrong_n, 34, &out);
    node_msg_t wrong_kind = ack(0u, c.config_hash, 0);
    node_step(&N, &wrong_kind, 35, &out);
    assert_int_equal(out.n_msgs, 0);
    assert_int_equal(N.s.counters.unexpected, 4);
    node_msg_t junk = { .kind = NODE_MSG_MALFORMED };
    node_step(&N, &junk, 36, &out);
    assert_int_equal(N.s.counters.malformed, 1);
    assert_int_equal(N.s.phase, NODE_RUNNING);
    /* the right answer advances */
    node_msg_t right = plant_answer(&p, &cmd1);
    node_step(&N, &right, 40, &out);
    assert_int_equal(request_of(&out)->u.cmd.k, 2);
    assert_true(request_of(&out)->u.cmd.seq == 1u);
    assert_int_equal(N.s.counters.rx, 10);
}

static void test_resend_then_plant_lost(void **st)
{
    (void)st;
    node_config_t c = config(MFAC_LAW_CONVENTIONAL, 10u, 2u, 100u);
    assert_int_equal(node_configure(&N, &c), NAVCTL_OK);
    assert_int_equal(node_deadline_us(&N), INT64_MAX); /* idle: nothing to wait for */
    node_output_t out;
    node_msg_t in = { .kind = NODE_MSG_BEGIN };
    node_step(&N, &in, 1000, &out);
    const node_msg_t start = out.msgs[0];
    assert_int_equal(node_deadline_us(&N), 1000 + RESEND_US);
    node_step(&N, NULL, 1000 + RESEND_US - 1, &out);
    assert_int_equal(out.n_msgs, 0);
    int resends = 0;
    int64_t t = 1000;
    while (!node_is_done(&N)) {
        t = node_deadline_us(&N);
        node_step(&N, NULL, t, &out);
        if (out.resend) {
            ++resends;
            assert_int_equal(out.n_msgs, 1);
            /* the same request */
            assert_int_equal(out.msgs[0].kind, NODE_MSG_RUN);
            assert_int_equal(out.msgs[0].u.run.kind, NODE_RUN_START);
            assert_int_equal(out.msgs[0].u.run.seq, start.u.run.seq);
            assert_true(out.msgs[0].u.run.config_hash == start.u.run.config_hash);
        }
    }
    assert_int_equal(t, 1000 + TIMEOUT_US);
    assert_int_equal(resends, TIMEOUT_US / RESEND_US - 1);
    assert_int_equal(out.event, NODE_EV_PLANT_LOST);
    /* safe command (u = 0), STOP(4), status */
    assert_int_equal(out.n_msgs, 3);
    assert_int_equal(out.msgs[0].kind, NODE_MSG_TRACK_CMD);
    assert_true(out.msgs[0].u.cmd.u == 0.0);
    assert_int_equal(out.msgs[0].u.cmd.status, NODE_CMD_SAFE_PLANT_LOST);
    assert_int_equal(out.msgs[1].kind, NODE_MSG_RUN);
    assert_int_equal(out.msgs[1].u.run.kind, NODE_RUN_STOP);
    assert_int_equal(out.msgs[1].u.run.code, NODE_EXIT_PLANT_LOST);
    assert_int_equal(out.msgs[2].kind, NODE_MSG_STATUS);
    assert_int_equal(out.msgs[2].u.status.exit_code, NODE_EXIT_PLANT_LOST);
    assert_int_equal(node_exit_code(&N), NODE_EXIT_PLANT_LOST);
    assert_int_equal(N.s.counters.timeouts, 1);
    assert_int_equal(node_deadline_us(&N), INT64_MAX);
    /* after the end, inputs change nothing */
    node_msg_t late = ack(100u, c.config_hash, 0);
    node_step(&N, &late, t + 1, &out);
    assert_int_equal(out.n_msgs, 0);
    assert_int_equal(node_exit_code(&N), NODE_EXIT_PLANT_LOST);
}

static void test_delay_below_timeout_changes_nothing(void **st)
{
    (void)st;
    enum { K = 30, ITER = 3 };
    double want[ITER], got[ITER];
    node_config_t c = config(MFAC_LAW_EXPONENTIAL, K, ITER, 1u);
    run_direct(&c.tracker, ITER, want);
    assert_int_equal(node_configure(&N, &c), NAVCTL_OK);
    test_plant_t p;
    plant_init(&p, c.config_hash);
    node_output_t out;
    node_msg_t in = { .kind = NODE_MSG_BEGIN };
    int64_t now = 0;
    uint32_t steps = 0u, it = 0u;
    node_step(&N, &in, now, &out);
    node_msg_t req = *request_of(&out);
    while (!node_is_done(&N)) {
        if (++steps == 50u) {
            /* the plant stops for 2 s: the node re-sends; every re-send is answered late with
             * the stored reply after the first (a plant never steps twice) */
            const int64_t until = now + 2000 * MS;
            int sent = 0;
            while (node_deadline_us(&N) <= until) {
                now = node_deadline_us(&N);
                node_step(&N, NULL, now, &out);
                assert_true(out.resend);
                ++sent;
            }
            assert_int_equal(sent, 10);
            now = until;
            in = plant_answer(&p, &req);
            node_step(&N, &in, now, &out);
            const node_msg_t next = *request_of(&out);
            for (int i = 0; i < sent; ++i) {
                node_step(&N, &in, now, &out); /* the stored reply, once per re-send */
                assert_int_equal(out.n_msgs, 0);
            }
            assert_int_equal(N.s.counters.duplicates, sent);
            req = next;
            continue;
        }
        in = plant_answer(&p, &req);
        now += 20;
        node_step(&N, &in, now, &out);
        if (out.event == NODE_EV_ITERATION_END) got[it++] = N.last_mse;
        if (!node_is_done(&N)) req = *request_of(&out);
    }
    assert_int_equal(node_exit_code(&N), NODE_EXIT_DONE);
    assert_int_equal(it, ITER);
    assert_memory_equal(got, want, sizeof got);
    assert_int_equal(p.steps, K * ITER);
    assert_int_equal(N.s.counters.resends, 10);
}

static void test_hash_mismatch_stops(void **st)
{
    (void)st;
    for (int variant = 0; variant < 2; ++variant) {
        node_config_t c = config(MFAC_LAW_CONVENTIONAL, 10u, 2u, 7u);
        assert_int_equal(node_configure(&N, &c), NAVCTL_OK);
        test_plant_t p;
        /* variant 0: another hash; variant 1: same hash, but the plant says mismatch */
        plant_init(&p, variant == 0 ? c.config_hash ^ 1u : c.config_hash);
        p.ack_code = variant == 0 ? 0 : NODE_ACK_MISMATCH;
        node_output_t out;
        node_msg_t in = { .kind = NODE_MSG_BEGIN };
        node_step(&N, &in, 0, &out);
        in = plant_answer(&p, &out.msgs[0]);
        node_step(&N, &in, 10, &out);
        assert_int_equal(out.event, NODE_EV_MISMATCH);
        assert_true(N.s.peer_hash == p.hash);
        const node_msg_t *stop = request_of(&out);
        assert_int_equal(stop->u.run.kind, NODE_RUN_STOP);
        assert_int_equal(stop->u.run.code, NODE_EXIT_MISMATCH);
        in = plant_answer(&p, stop);
        node_step(&N, &in, 20, &out);
        assert_int_equal(out.event, NODE_EV_DONE);
        assert_int_equal(node_exit_code(&N), NODE_EXIT_MISMATCH);
        assert_int_equal(p.steps, 0); /* nothing ran */
    }
}

static void check_diverges_on(double bad_y)
{
    node_config_t c = config(MFAC_LAW_CONVENTIONAL, 10u, 2u, 1u);
    assert_int_equal(node_configure(&N, &c), NAVCTL_OK);
    test_plant_t p;
    plant_init(&p, c.config_hash);
    node_output_t out;
    start_and_ack(&N, &p, &out);
    node_msg_t s1 = plant_answer(&p, request_of(&out));
    node_step(&N, &s1, 20, &out);
    const node_msg_t cmd = *request_of(&out);
    node_msg_t bad = state(cmd.u.cmd.seq, 1u, 2u, bad_y, 0.5);
    node_step(&N, &bad, 30, &out);
    assert_int_equal(out.event, NODE_EV_DIVERGED);
    const node_msg_t *safe = request_of(&out);
    assert_int_equal(safe->kind, NODE_MSG_TRACK_CMD);
    assert_true(safe->u.cmd.u == 0.0);
    assert_int_equal(safe->u.cmd.status, NODE_CMD_SAFE_DIVERGED);
    assert_int_equal(safe->u.cmd.k, 2);
    /* the safe command is re-sent like any request */
    node_step(&N, NULL, 30 + RESEND_US, &out);
    assert_true(out.resend);
    assert_true(out.msgs[0].u.cmd.u == 0.0);
    node_msg_t ans = state(safe->u.cmd.seq, 1u, 3u, NAN, 0.5);
    node_step(&N, &ans, 40 + RESEND_US, &out);
    const node_msg_t *stop = request_of(&out);
    assert_int_equal(stop->u.run.kind, NODE_RUN_STOP);
    assert_int_equal(stop->u.run.code, NODE_EXIT_DIVERGED);
    node_msg_t a = ack(stop->u.run.seq, c.config_hash, 0);
    node_step(&N, &a, 50 + RESEND_US, &out);
    assert_int_equal(node_exit_code(&N), NODE_EXIT_DIVERGED);
}

static void test_divergence_sends_safe_command(void **st)
{
    (void)st;
    check_diverges_on(2e6);
    check_diverges_on(-1e7);
    check_diverges_on(NAN);
    check_diverges_on(INFINITY);
}

static void test_stop_unacked_keeps_exit_code(void **st)
{
    (void)st;
    node_config_t c = config(MFAC_LAW_CONVENTIONAL, 5u, 1u, 1u);
    assert_int_equal(node_configure(&N, &c), NAVCTL_OK);
    test_plant_t p;
    plant_init(&p, c.config_hash);
    node_output_t out;
    node_msg_t in = { .kind = NODE_MSG_BEGIN };
    int64_t now = 0;
    node_step(&N, &in, now, &out);
    while (N.s.phase != NODE_STOPPING) {
        in = plant_answer(&p, request_of(&out));
        node_step(&N, &in, ++now, &out);
    }
    assert_int_equal(request_of(&out)->u.run.code, NODE_EXIT_DONE);
    while (!node_is_done(&N)) node_step(&N, NULL, node_deadline_us(&N), &out);
    assert_int_equal(out.event, NODE_EV_STOP_UNACKED);
    assert_int_equal(node_exit_code(&N), NODE_EXIT_DONE);
    assert_int_equal(N.s.counters.timeouts, 1);
}

static void test_status_snapshot(void **st)
{
    (void)st;
    node_config_t c = config(MFAC_LAW_CONVENTIONAL, 5u, 1u, 1u);
    assert_int_equal(node_configure(&N, &c), NAVCTL_OK);
    node_status_msg_t s;
    node_get_status(&N, &s);
    assert_int_equal(s.phase, NODE_IDLE);
    assert_int_equal(s.exit_code, -1);
    assert_int_equal(node_exit_code(&N), -1);
    node_step(NULL, NULL, 0, NULL); /* NULLs are harmless */
    node_output_t out;
    node_step(NULL, NULL, 0, &out);
    assert_int_equal(out.n_msgs, 0);
}

/* A transport error is an input of the step function: safe command (SAFE_STOP), STOP(5) and the
 * status come out (the first two not counted as sent, as in the first release). */
static void test_transport_error_is_an_input(void **st)
{
    (void)st;
    node_config_t c = config(MFAC_LAW_CONVENTIONAL, 5u, 1u, 7u);
    assert_int_equal(node_configure(&N, &c), NAVCTL_OK);
    test_plant_t p;
    plant_init(&p, c.config_hash);
    node_output_t out;
    node_msg_t in = { .kind = NODE_MSG_BEGIN };
    node_step(&N, &in, 0, &out);                          /* START (seq 7) */
    in = plant_answer(&p, request_of(&out));
    node_step(&N, &in, 10, &out);                         /* BEGIN (seq 8) */
    in = plant_answer(&p, request_of(&out));
    node_step(&N, &in, 20, &out);                         /* command k = 1 (seq 9) */
    const uint32_t tx = N.s.counters.tx;
    in.kind = NODE_MSG_TRANSPORT_ERROR;
    node_step(&N, &in, 30, &out);
    assert_int_equal(out.event, NODE_EV_DONE);
    assert_int_equal(out.n_msgs, 3);
    assert_int_equal(out.msgs[0].kind, NODE_MSG_TRACK_CMD);
    assert_int_equal(out.msgs[0].u.cmd.seq, 10u);
    assert_int_equal(out.msgs[0].u.cmd.status, NODE_CMD_SAFE_STOP);
    assert_true(out.msgs[0].u.cmd.u == 0.0);
    assert_int_equal(out.msgs[1].u.run.kind, NODE_RUN_STOP);
    assert_int_equal(out.msgs[1].u.run.seq, 11u);
    assert_int_equal(out.msgs[1].u.run.code, NODE_EXIT_TRANSPORT);
    assert_int_equal(out.msgs[2].kind, NODE_MSG_STATUS);
    assert_int_equal(out.msgs[2].u.status.exit_code, NODE_EXIT_TRANSPORT);
    assert_int_equal(out.msgs[2].u.status.counters.tx, tx);
    assert_int_equal(node_exit_code(&N), NODE_EXIT_TRANSPORT);
}

/* The driver over a transport that answers at once and fails its n-th wait. */
typedef struct {
    test_plant_t plant;
    node_msg_t pending;
    bool have;
    int waits, fail_at, sent;
    int64_t now;
    node_msg_t last;
    int events[8];
    int n_events;
} fake_tp_t;

static int ftp_send(void *ctx, const node_msg_t *m)
{
    fake_tp_t *f = ctx;
    f->sent++;
    f->last = *m;
    if (m->kind == NODE_MSG_RUN || m->kind == NODE_MSG_TRACK_CMD) {
        f->pending = plant_answer(&f->plant, m);
        f->have = true;
    }
    return 0;
}

static int ftp_wait(void *ctx, int64_t deadline_us, node_msg_t *in)
{
    fake_tp_t *f = ctx;
    (void)deadline_us;
    if (++f->waits == f->fail_at) return -1;
    f->now += 10;
    if (!f->have) { in->kind = NODE_MSG_NONE; return 0; }
    *in = f->pending;
    f->have = false;
    return 1;
}

static int64_t ftp_now(void *ctx) { return ((fake_tp_t *)ctx)->now; }

static void ftp_event(void *ctx, const node_t *nd, node_event_t ev)
{
    fake_tp_t *f = ctx;
    (void)nd;
    if (f->n_events < 8) f->events[f->n_events++] = (int)ev;
}

static void test_run_ends_on_transport_error(void **st)
{
    (void)st;
    node_config_t c = config(MFAC_LAW_EXPONENTIAL, 20u, 3u, 1u);
    assert_int_equal(node_configure(&N, &c), NAVCTL_OK);
    static fake_tp_t f;
    memset(&f, 0, sizeof f);
    plant_init(&f.plant, c.config_hash);
    f.fail_at = 30;
    const node_transport_t tp = { &f, ftp_send, ftp_wait, ftp_now };
    assert_int_equal(node_run(&N, &tp, ftp_event, &f), NODE_EXIT_TRANSPORT);
    assert_int_equal(f.last.kind, NODE_MSG_STATUS);
    assert_int_equal(f.last.u.status.exit_code, NODE_EXIT_TRANSPORT);
    assert_int_equal(f.events[f.n_events - 1], NODE_EV_DONE);
    /* the same run without the failure completes */
    assert_int_equal(node_configure(&N, &c), NAVCTL_OK);
    memset(&f, 0, sizeof f);
    plant_init(&f.plant, c.config_hash);
    assert_int_equal(node_run(&N, &tp, ftp_event, &f), NODE_EXIT_DONE);
    assert_int_equal(N.iterations_done, 3u);
    const node_transport_t incomplete = { &f, ftp_send, NULL, ftp_now };
    assert_int_equal(node_run(&N, &incomplete, NULL, NULL), NODE_EXIT_USAGE);
}

/* ------------------------------------------------------------ the MFAC family (SPEC 6) */

/* The family's controller on the tracking task against the plant played here (the SPEC 2.3
 * plant for m = 1 on the scalar messages, mimo2 for m = 2 on the m-channel ones), and the same
 * experiment in-process (as navctl-track runs it): every iteration's MSE, max |e| and
 * per-channel MSE equal bit for bit; each request of an m = 2 node is a TRACK_CMD_M. */
static void check_family_matches_in_process(const mfacf_config_t *fc)
{
    node_config_t c = config(MFAC_LAW_CONVENTIONAL, fc->K, 3u, 1u);
    assert_int_equal(node_configure_family(&N, &c, fc, &F), NAVCTL_OK);
    const uint32_t m = mfacf_channels(&F);
    assert_int_equal(N.m, m);
    assert_int_equal(N.cfg.tracker.K, fc->K);
    assert_int_equal(N.cfg.tracker.law, fc->law);
    assert_int_equal(mfacf_configure(&F2, fc), NAVCTL_OK);
    tracking_plant_t tp = { PLANT_AK_PAPER, 0.0, PLANT_MODEL_PAPER };
    mimo2_plant_t mp = { MIMO2_ADAPTED, { 0.0, 0.0, 0.0, 0.0 } };
    mimo2_plant_t mq = mp;
    double want[3][2 + NODE_M_MAX];
    for (uint32_t n = 0u; n < 3u; ++n) { /* in-process */
        double y[2] = { 0.0, 0.0 };
        mimo2_plant_reset(&mq);
        for (unsigned k = 1u; k <= fc->K; ++k) {
            double yd[2];
            if (m == 1u) { yd[0] = tracking_plant_yd_next(k); } else { mimo2_plant_yd_next(k, yd); }
            navctl_real_t u[NODE_M_MAX];
            assert_int_equal(mfacf_step(&F2, y, yd, u), NAVCTL_OK);
            if (m == 1u) { y[0] = tracking_plant_step(&tp, k, y[0], u[0]); }
            else { mimo2_plant_step(&mq, k, u, y); }
        }
        assert_int_equal(mfacf_end_iteration(&F2, y), NAVCTL_OK);
        navctl_real_t mse, mx;
        assert_int_equal(mfacf_last_metrics(&F2, &mse, &mx), NAVCTL_OK);
        want[n][0] = mse;
        want[n][1] = mx;
        for (uint32_t i = 0u; i < m; ++i) {
            assert_int_equal(mfacf_last_channel_mse(&F2, i, &mse), NAVCTL_OK);
            want[n][2 + i] = mse;
        }
    }
    /* through the node: the test plays the plant */
    node_output_t out;
    node_msg_t in = { .kind = NODE_MSG_BEGIN };
    int64_t now = 0;
    uint32_t iters = 0u, n = 0u, k = 0u, cmds = 0u;
    double y[2] = { 0.0, 0.0 };
    node_step(&N, &in, now, &out);
    while (!node_is_done(&N)) {
        const node_msg_t *req = request_of(&out);
        assert_non_null(req);
        memset(&in, 0, sizeof in);
        if (req->kind == NODE_MSG_RUN && req->u.run.kind == NODE_RUN_BEGIN_ITERATION) {
            n = req->u.run.iteration;
            k = 1u;
            y[0] = y[1] = 0.0;
            mimo2_plant_reset(&mp);
        } else if (req->kind == NODE_MSG_RUN) {
            in = ack(req->u.run.seq, c.config_hash, 0);
        } else {
            assert_int_equal(req->kind, m >= 2u ? NODE_MSG_TRACK_CMD_M : NODE_MSG_TRACK_CMD);
            assert_int_equal(m >= 2u ? req->u.cmd_m.k : req->u.cmd.k, k);
            if (m >= 2u) {
                assert_int_equal(req->u.cmd_m.m, m);
                assert_true(req->u.cmd_m.u[2] == 0.0 && req->u.cmd_m.u[3] == 0.0);
                const double u[2] = { req->u.cmd_m.u[0], req->u.cmd_m.u[1] };
                mimo2_plant_step(&mp, k, u, y);
            } else {
                y[0] = tracking_plant_step(&tp, k, y[0], req->u.cmd.u);
            }
            k += 1u;
            cmds += 1u;
        }
        if (in.kind != NODE_MSG_RUN) { /* a state: k (after BEGIN_ITERATION or a command) */
            const uint32_t seq = req->kind == NODE_MSG_RUN ? req->u.run.seq
                               : (m >= 2u ? req->u.cmd_m.seq : req->u.cmd.seq);
            if (m >= 2u) {
                double yd[2];
                mimo2_plant_yd_next(k, yd);
                in.kind = NODE_MSG_TRACK_STATE_M;
                in.u.state_m.seq = seq;
                in.u.state_m.iteration = n;
                in.u.state_m.k = k;
                in.u.state_m.m = m;
                for (uint32_t i = 0u; i < 2u; ++i) {
                    in.u.state_m.y[i] = y[i];
                    in.u.state_m.yd[i] = yd[i];
                }
            } else {
                in = state(seq, n, k, y[0], tracking_plant_yd_next(k));
            }
        }
        now += 10;
        node_step(&N, &in, now, &out);
        if (out.event == NODE_EV_ITERATION_END) {
            assert_true(iters < 3u);
            assert_true((double)N.last_mse == want[iters][0]);
            assert_true((double)N.last_max_abs_e == want[iters][1]);
            for (uint32_t i = 0u; m >= 2u && i < m; ++i) {
                assert_true((double)N.last_mse_ch[i] == want[iters][2 + i]);
            }
            iters += 1u;
        }
    }
    assert_int_equal(node_exit_code(&N), NODE_EXIT_DONE);
    assert_int_equal(iters, 3u);
    assert_int_equal(cmds, 3u * fc->K);
}

static void test_family_matches_in_process(void **st)
{
    (void)st;
    mfacf_config_t fc;
    mfacf_config_default(&fc, MFACF_FORM_PFDL);
    fc.K = 60u;
    fc.L = 3u;
    check_family_matches_in_process(&fc);
    mfacf_config_default(&fc, MFACF_FORM_FFDL);
    fc.K = 60u;
    fc.Ly = 1u;
    fc.Lu = 2u;
    fc.q = 0.1;
    fc.law = MFAC_LAW_EXPONENTIAL;
    check_family_matches_in_process(&fc);
    mfacf_config_default(&fc, MFACF_FORM_MIMO);
    fc.K = 60u;
    fc.m = 2u;
    check_family_matches_in_process(&fc);
    fc.law = MFAC_LAW_EXPONENTIAL;
    fc.q = 0.2;
    fc.phi_max_set = true;
    fc.phi_max = 3.0;
    check_family_matches_in_process(&fc);
}

/* An m = 2 node: a scalar state, or an m-channel state of another m, is no answer (unexpected,
 * nothing sent); a diverged channel gives the m-channel safe command (every u_i = 0), STOP(3);
 * a configuration the family refuses leaves the node unchanged. */
static void test_family_m_channel_answers(void **st)
{
    (void)st;
    mfacf_config_t fc;
    mfacf_config_default(&fc, MFACF_FORM_MIMO);
    fc.K = 20u;
    fc.m = 2u;
    node_config_t c = config(MFAC_LAW_CONVENTIONAL, 20u, 2u, 1u);
    c.diverge_limit = 10.0;
    assert_int_equal(node_configure_family(&N, &c, &fc, &F), NAVCTL_OK);
    test_plant_t p;
    plant_init(&p, c.config_hash);
    node_output_t out;
    start_and_ack(&N, &p, &out);
    const node_msg_t *begin = request_of(&out);
    assert_int_equal(begin->u.run.kind, NODE_RUN_BEGIN_ITERATION);
    const uint32_t seq = begin->u.run.seq;
    node_msg_t in = state(seq, 1u, 1u, 0.0, 0.5); /* scalar: not this node's answer */
    node_step(&N, &in, 20, &out);
    assert_int_equal(out.n_msgs, 0u);
    assert_int_equal(N.s.counters.unexpected, 1u);
    memset(&in, 0, sizeof in);
    in.kind = NODE_MSG_TRACK_STATE_M;
    in.u.state_m.seq = seq;
    in.u.state_m.iteration = 1u;
    in.u.state_m.k = 1u;
    in.u.state_m.m = 3u; /* another m */
    node_step(&N, &in, 30, &out);
    assert_int_equal(out.n_msgs, 0u);
    assert_int_equal(N.s.counters.unexpected, 2u);
    in.u.state_m.m = 2u;
    in.u.state_m.y[1] = 11.0; /* channel 2 beyond the limit */
    node_step(&N, &in, 40, &out);
    assert_int_equal(out.event, NODE_EV_DIVERGED);
    assert_true(N.last_y == 11.0);
    const node_msg_t *safe = request_of(&out);
    assert_int_equal(safe->kind, NODE_MSG_TRACK_CMD_M);
    assert_int_equal(safe->u.cmd_m.status, NODE_CMD_SAFE_DIVERGED);
    assert_int_equal(safe->u.cmd_m.m, 2u);
    for (uint32_t i = 0u; i < NODE_M_MAX; ++i) assert_true(safe->u.cmd_m.u[i] == 0.0);
    /* refused configurations: nd untouched (on a node just configured: after a run its stored
     * messages hold union bytes no one wrote, which a byte comparison would read) */
    memset(&N, 0, sizeof N);
    assert_int_equal(node_configure_family(&N, &c, &fc, &F), NAVCTL_OK);
    memcpy(&N2, &N, sizeof N);
    fc.m = 5u;
    assert_int_equal(node_configure_family(&N, &c, &fc, &F), NAVCTL_E_P_M);
    fc.m = 2u;
    c.iterations = 0u;
    assert_int_equal(node_configure_family(&N, &c, &fc, &F), NAVCTL_E_RANGE);
    assert_memory_equal(&N, &N2, sizeof N);
    assert_int_equal(node_configure_family(NULL, &c, &fc, &F), NAVCTL_E_NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_serial_numbers),
        cmocka_unit_test(test_fnv1a64),
        cmocka_unit_test(test_validate_names_parameter),
        cmocka_unit_test(test_lockstep_matches_in_process),
        cmocka_unit_test(test_sequence_wraps_around),
        cmocka_unit_test(test_duplicates_stale_and_future_ignored),
        cmocka_unit_test(test_resend_then_plant_lost),
        cmocka_unit_test(test_delay_below_timeout_changes_nothing),
        cmocka_unit_test(test_hash_mismatch_stops),
        cmocka_unit_test(test_divergence_sends_safe_command),
        cmocka_unit_test(test_stop_unacked_keeps_exit_code),
        cmocka_unit_test(test_status_snapshot),
        cmocka_unit_test(test_transport_error_is_an_input),
        cmocka_unit_test(test_run_ends_on_transport_error),
        cmocka_unit_test(test_family_matches_in_process),
        cmocka_unit_test(test_family_m_channel_answers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
