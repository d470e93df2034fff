/* test_lcm_codec.c - cmocka tests of the node's LCM wire format (firmware/ports/linux/node/
 * lcm_codec): with the codec pure, every type is checked without a bus. Inputs: bytes encoded by
 * the lcm-gen codecs decode into the loop's node_msg_t field for field; a byte short, a byte too
 * many, out-of-range fields and unknown channels are MALFORMED. Outputs: each kind goes to its
 * channel and decodes back (lcm-gen) to the same fields; kinds with no wire form have none. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "channels.h"
#include "lcm_codec.h"
#include "navctl_nav_command_t.h"
#include "navctl_nav_lap_t.h"
#include "navctl_nav_state_t.h"
#include "navctl_node_status_t.h"
#include "navctl_planner_command_t.h"
#include "navctl_planner_result_t.h"
#include "navctl_run_control_t.h"
#include "navctl_tracker_command_m_t.h"
#include "navctl_tracker_command_t.h"
#include "navctl_tracker_state_m_t.h"
#include "navctl_tracker_state_t.h"

static uint8_t BUF[8192];
static lcm_codec_scratch_t SCRATCH;
static node_plan_state_t STATE;
static navctl_planner_state_t PS;

static void decode(const char *ch, int n, node_msg_t *m)
{
    assert_true(n > 0);
    lcm_codec_decode(ch, BUF, (uint32_t)n, m, &STATE, &SCRATCH);
}

static void test_run_and_tracker_state_decode(void **st)
{
    (void)st;
    navctl_run_control_t r = { 0 };
    r.seq = -2; /* uint32 0xFFFFFFFE on the node side */
    r.t_us = 123456789;
    r.kind = NODE_RUN_ACK;
    r.config_hash = (int64_t)0x8000000000000001ull;
    r.iteration = 3;
    r.K = 500;
    r.code = 6;
    r.mse = -0.0;
    r.max_abs_e = 1.5;
    int n = navctl_run_control_t_encode(BUF, 0, (int)sizeof BUF, &r);
    node_msg_t m;
    decode(NAVCTL_CH_RUN_PLANT, n, &m);
    assert_int_equal(m.kind, NODE_MSG_RUN);
    assert_true(m.u.run.seq == 0xFFFFFFFEu && m.u.run.t_us == 123456789 && m.u.run.kind == NODE_RUN_ACK);
    assert_true(m.u.run.config_hash == 0x8000000000000001ull && m.u.run.iteration == 3u && m.u.run.K == 500u);
    assert_true(m.u.run.code == 6 && m.u.run.mse == 0.0 && signbit(m.u.run.mse) && m.u.run.max_abs_e == 1.5);
    lcm_codec_decode(NAVCTL_CH_RUN_PLANT, BUF, (uint32_t)n - 1u, &m, &STATE, &SCRATCH);
    assert_int_equal(m.kind, NODE_MSG_MALFORMED); /* a byte short */
    lcm_codec_decode(NAVCTL_CH_RUN_PLANT, BUF, (uint32_t)n + 1u, &m, &STATE, &SCRATCH);
    assert_int_equal(m.kind, NODE_MSG_MALFORMED); /* a byte too many */
    r.kind = 9;
    n = navctl_run_control_t_encode(BUF, 0, (int)sizeof BUF, &r);
    decode(NAVCTL_CH_RUN_PLANT, n, &m);
    assert_int_equal(m.kind, NODE_MSG_MALFORMED); /* no such kind */
    navctl_tracker_state_t s = { 0 };
    s.seq = 7;
    s.t_us = 42;
    s.iteration = 2;
    s.k = 501;
    s.y = 0.25;
    s.yd = NAN;
    n = navctl_tracker_state_t_encode(BUF, 0, (int)sizeof BUF, &s);
    decode(NAVCTL_CH_TRACK_STATE, n, &m);
    assert_int_equal(m.kind, NODE_MSG_TRACK_STATE);
    assert_true(m.u.state.seq == 7u && m.u.state.t_us == 42 && m.u.state.iteration == 2u && m.u.state.k == 501u);
    assert_true(m.u.state.y == 0.25 && isnan(m.u.state.yd)); /* NaN is the loop's to judge */
    s.k = -1;
    n = navctl_tracker_state_t_encode(BUF, 0, (int)sizeof BUF, &s);
    decode(NAVCTL_CH_TRACK_STATE, n, &m);
    assert_int_equal(m.kind, NODE_MSG_MALFORMED);
    decode("NAVCTL_SOMETHING_ELSE", n, &m);
    assert_int_equal(m.kind, NODE_MSG_MALFORMED);
    assert_true(lcm_codec_is_input(NAVCTL_CH_NAV_STATE) && !lcm_codec_is_input(NAVCTL_CH_TRACK_CMD));
}

static void test_planner_and_nav_state_decode(void **st)
{
    (void)st;
    memset(&PS, 0, sizeof PS);
    PS.seq = 11;
    PS.t_us = 5;
    PS.j = 4;
    PS.dim = 2;
    PS.position[0] = 1.0;
    PS.position[1] = -2.0;
    PS.clearance = INFINITY;
    PS.goal_clearance = 0.5;
    PS.collision = 0;
    PS.n_sources = 3;
    for (int k = 0; k < 3; k++) PS.sources[k][0] = (double)k + 0.5;
    int n = navctl_planner_state_t_encode(BUF, 0, (int)sizeof BUF, &PS);
    node_msg_t m;
    decode(NAVCTL_CH_PLAN_STATE, n, &m);
    assert_int_equal(m.kind, NODE_MSG_PLAN_STATE);
    assert_ptr_equal(m.u.plan_state, &STATE); /* into the caller's slot */
    assert_true(STATE.seq == 11u && STATE.j == 4u && STATE.dim == 2 && STATE.position[1] == -2.0);
    assert_true(isinf(STATE.clearance) && STATE.goal_clearance == 0.5 && !STATE.collision);
    assert_true(STATE.n_sources == 3u && STATE.sources[2][0] == 2.5);
    lcm_codec_decode(NAVCTL_CH_PLAN_STATE, BUF, (uint32_t)n, &m, NULL, &SCRATCH);
    assert_int_equal(m.kind, NODE_MSG_MALFORMED); /* nowhere to put it */
    PS.dim = 4;
    n = navctl_planner_state_t_encode(BUF, 0, (int)sizeof BUF, &PS);
    decode(NAVCTL_CH_PLAN_STATE, n, &m);
    assert_int_equal(m.kind, NODE_MSG_MALFORMED);
    navctl_nav_state_t s = { 0 };
    s.seq = 9;
    s.lap = 2;
    s.k = 3;
    s.position[0] = 4.0;
    s.position[1] = 5.0;
    s.clearance = -0.1;
    s.collision = 1;
    n = navctl_nav_state_t_encode(BUF, 0, (int)sizeof BUF, &s);
    decode(NAVCTL_CH_NAV_STATE, n, &m);
    assert_int_equal(m.kind, NODE_MSG_NAV_STATE);
    assert_true(m.u.nav_state.seq == 9u && m.u.nav_state.lap == 2u && m.u.nav_state.k == 3u);
    assert_true(m.u.nav_state.position[1] == 5.0 && m.u.nav_state.clearance == -0.1 && m.u.nav_state.collision);
    s.collision = 2;
    n = navctl_nav_state_t_encode(BUF, 0, (int)sizeof BUF, &s);
    decode(NAVCTL_CH_NAV_STATE, n, &m);
    assert_int_equal(m.kind, NODE_MSG_MALFORMED);
}

/* The MFAC family's m-channel pair: tracker_state_m_t decodes (m 2..4; another m, a negative k,
 * a byte short: MALFORMED); a TRACK_CMD_M goes out on NAVCTL_TRACK_CMD_M with its m values. */
static void test_m_channel_messages(void **st)
{
    (void)st;
    navctl_tracker_state_m_t s;
    memset(&s, 0, sizeof s);
    s.seq = -1;
    s.t_us = 5;
    s.iteration = 4;
    s.k = 501;
    s.m = 2;
    s.y[0] = -0.0;
    s.y[1] = 0.5;
    s.yd[0] = NAN;
    s.yd[1] = 1e300;
    int n = navctl_tracker_state_m_t_encode(BUF, 0, (int)sizeof BUF, &s);
    node_msg_t m;
    decode(NAVCTL_CH_TRACK_STATE_M, n, &m);
    assert_int_equal(m.kind, NODE_MSG_TRACK_STATE_M);
    assert_true(m.u.state_m.seq == 0xFFFFFFFFu && m.u.state_m.t_us == 5 && m.u.state_m.iteration == 4u);
    assert_true(m.u.state_m.k == 501u && m.u.state_m.m == 2u);
    assert_true(m.u.state_m.y[0] == 0.0 && signbit(m.u.state_m.y[0]) && m.u.state_m.y[1] == 0.5);
    assert_true(isnan(m.u.state_m.yd[0]) && m.u.state_m.yd[1] == 1e300 && m.u.state_m.y[3] == 0.0);
    assert_true(lcm_codec_is_input(NAVCTL_CH_TRACK_STATE_M) && !lcm_codec_is_input(NAVCTL_CH_TRACK_CMD_M));
    lcm_codec_decode(NAVCTL_CH_TRACK_STATE_M, BUF, (uint32_t)n - 1u, &m, &STATE, &SCRATCH);
    assert_int_equal(m.kind, NODE_MSG_MALFORMED);
    const int8_t bad_m[] = { 0, 1, 5, -2 };
    for (size_t i = 0; i < sizeof bad_m; ++i) {
        s.m = bad_m[i];
        n = navctl_tracker_state_m_t_encode(BUF, 0, (int)sizeof BUF, &s);
        decode(NAVCTL_CH_TRACK_STATE_M, n, &m);
        assert_int_equal(m.kind, NODE_MSG_MALFORMED);
    }
    s.m = 4;
    s.k = -1;
    n = navctl_tracker_state_m_t_encode(BUF, 0, (int)sizeof BUF, &s);
    decode(NAVCTL_CH_TRACK_STATE_M, n, &m);
    assert_int_equal(m.kind, NODE_MSG_MALFORMED);
    /* a scalar state on the m channel is the wrong size: MALFORMED */
    navctl_tracker_state_t s1 = { 0 };
    n = navctl_tracker_state_t_encode(BUF, 0, (int)sizeof BUF, &s1);
    decode(NAVCTL_CH_TRACK_STATE_M, n, &m);
    assert_int_equal(m.kind, NODE_MSG_MALFORMED);

    int len = 0;
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_TRACK_CMD_M;
    m.u.cmd_m.seq = 9u;
    m.u.cmd_m.t_us = -3;
    m.u.cmd_m.iteration = 2u;
    m.u.cmd_m.k = 7u;
    m.u.cmd_m.m = 3u;
    m.u.cmd_m.u[0] = 1.0;
    m.u.cmd_m.u[1] = -0.0;
    m.u.cmd_m.u[2] = 3.5;
    m.u.cmd_m.status = NODE_CMD_SAFE_DIVERGED;
    assert_string_equal(lcm_codec_encode(&m, BUF, (int)sizeof BUF, &len), NAVCTL_CH_TRACK_CMD_M);
    navctl_tracker_command_m_t c;
    assert_int_equal(navctl_tracker_command_m_t_decode(BUF, 0, len, &c), len);
    assert_true(c.seq == 9 && c.t_us == -3 && c.iteration == 2 && c.k == 7 && c.m == 3);
    assert_true(c.u[0] == 1.0 && signbit(c.u[1]) && c.u[2] == 3.5 && c.u[3] == 0.0);
    assert_int_equal(c.status, NODE_CMD_SAFE_DIVERGED);
    navctl_tracker_command_m_t_decode_cleanup(&c);
}

static void test_outputs_encode(void **st)
{
    (void)st;
    int len = 0;
    node_msg_t m;
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_TRACK_CMD;
    m.u.cmd.seq = 0xFFFFFFFFu;
    m.u.cmd.iteration = 1u;
    m.u.cmd.k = 2u;
    m.u.cmd.u = -0.125;
    m.u.cmd.status = NODE_CMD_SAFE_PLANT_LOST;
    assert_string_equal(lcm_codec_encode(&m, BUF, (int)sizeof BUF, &len), NAVCTL_CH_TRACK_CMD);
    navctl_tracker_command_t c;
    assert_int_equal(navctl_tracker_command_t_decode(BUF, 0, len, &c), len);
    assert_true(c.seq == -1 && c.k == 2 && c.u == -0.125 && c.status == NODE_CMD_SAFE_PLANT_LOST);
    navctl_tracker_command_t_decode_cleanup(&c);

    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_STATUS;
    m.u.status.seq = 3u;
    m.u.status.phase = 7u;
    m.u.status.exit_code = 4;
    m.u.status.counters.timeouts = 1u;
    m.u.status.counters.rx = 9u;
    assert_string_equal(lcm_codec_encode(&m, BUF, (int)sizeof BUF, &len), NAVCTL_CH_NODE_STATUS);
    navctl_node_status_t s;
    assert_int_equal(navctl_node_status_t_decode(BUF, 0, len, &s), len);
    assert_true(s.seq == 3 && s.state == 7 && s.exit_code == 4 && s.timeouts == 1 && s.rx == 9);
    navctl_node_status_t_decode_cleanup(&s);

    static const long steps[3] = { 5, 9, 40 };
    static node_plan_result_t r;
    memset(&r, 0, sizeof r);
    r.exit_code = 1;
    r.finished = true;
    r.status = APF_MAX_STEPS;
    r.metrics.n_vt = 3;
    r.metrics.n_vt_stored = 3u;
    r.metrics.iterations = 600;
    r.vt_steps = steps;
    r.first_collision_j = -1;
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_PLAN_RESULT;
    m.u.plan_result = &r;
    assert_string_equal(lcm_codec_encode(&m, BUF, (int)sizeof BUF, &len), NAVCTL_CH_PLAN_RESULT);
    static navctl_planner_result_t o;
    assert_int_equal(navctl_planner_result_t_decode(BUF, 0, len, &o), len);
    assert_true(o.exit_code == 1 && o.status == APF_MAX_STEPS && o.iterations == 600 && o.n_vt_stored == 3);
    assert_true(o.vt_steps[2] == 40 && o.first_collision_j == -1);
    r.finished = false;
    (void)lcm_codec_encode(&m, BUF, (int)sizeof BUF, &len);
    assert_int_equal(navctl_planner_result_t_decode(BUF, 0, len, &o), len);
    assert_int_equal(o.status, NAVCTL_PLANNER_RESULT_T_PLAN_UNFINISHED);

    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_NAV_CMD;
    m.u.nav_cmd.seq = 8u;
    m.u.nav_cmd.setpoint[1] = 2.5;
    m.u.nav_cmd.saturated = 3u;
    assert_string_equal(lcm_codec_encode(&m, BUF, (int)sizeof BUF, &len), NAVCTL_CH_NAV_CMD);
    navctl_nav_command_t nc;
    assert_int_equal(navctl_nav_command_t_decode(BUF, 0, len, &nc), len);
    assert_true(nc.seq == 8 && nc.setpoint[1] == 2.5 && nc.saturated == 3);
    navctl_nav_command_t_decode_cleanup(&nc);

    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_NAV_LAP;
    m.u.nav_lap.lap = 4u;
    m.u.nav_lap.status = NODE_NAV_LAP_COLLISION;
    m.u.nav_lap.min_clearance = -0.01;
    assert_string_equal(lcm_codec_encode(&m, BUF, (int)sizeof BUF, &len), NAVCTL_CH_NAV_LAP);
    navctl_nav_lap_t l;
    assert_int_equal(navctl_nav_lap_t_decode(BUF, 0, len, &l), len);
    assert_true(l.lap == 4 && l.status == NODE_NAV_LAP_COLLISION && l.min_clearance == -0.01);
    navctl_nav_lap_t_decode_cleanup(&l);

    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_PLAN_CMD;
    m.u.plan_cmd.dim = 3;
    m.u.plan_cmd.vt_active = true;
    m.u.plan_cmd.next[2] = 7.0;
    assert_string_equal(lcm_codec_encode(&m, BUF, (int)sizeof BUF, &len), NAVCTL_CH_PLAN_CMD);
    navctl_planner_command_t pc;
    assert_int_equal(navctl_planner_command_t_decode(BUF, 0, len, &pc), len);
    assert_true(pc.dim == 3 && pc.vt_active == 1 && pc.vt_created == 0 && pc.next[2] == 7.0);
    navctl_planner_command_t_decode_cleanup(&pc);

    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_RUN;
    m.u.run.kind = NODE_RUN_STOP;
    m.u.run.code = 5;
    assert_string_equal(lcm_codec_encode(&m, BUF, (int)sizeof BUF, &len), NAVCTL_CH_RUN_NODE);
    assert_true(lcm_codec_encode(&m, BUF, 8, &len) != NULL && len < 0); /* does not fit */
    m.kind = NODE_MSG_MALFORMED;
    assert_null(lcm_codec_encode(&m, BUF, (int)sizeof BUF, &len));
    assert_int_equal(len, -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_run_and_tracker_state_decode),
        cmocka_unit_test(test_planner_and_nav_state_decode),
        cmocka_unit_test(test_outputs_encode),
        cmocka_unit_test(test_m_channel_messages),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
