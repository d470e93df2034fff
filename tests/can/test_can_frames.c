/*
 * test_can_frames.c - cmocka tests of the CAN frame layer (firmware/frames/can_frames)
 * and the codecs cantools generates from msgs/navctl.dbc: every frame type round-trips bit for
 * bit, the CRC is CRC-16/CCITT-FALSE, and frames with a bad CRC, a wrong length, an unknown ID or
 * a field out of range are rejected with their own code. No kernel CAN needed.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "can_frames.h"
#include "can_nav_frames.h"
#include "can_plan_frames.h"

static uint64_t bits(double d)
{
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    return u;
}

static double from_bits(uint64_t u)
{
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

static void test_crc_check_value(void **state)
{
    (void)state;
    const uint8_t s[] = { '1', '2', '3', '4', '5', '6', '7', '8', '9' };
    assert_int_equal(can_crc16_ccitt_false(s, sizeof s), 0x29B1);
    assert_int_equal(can_crc16_ccitt_false(NULL, 0u), 0xFFFF);
}

/* Doubles that must survive the wire unchanged, bit for bit. */
static const uint64_t k_doubles[] = {
    0x0000000000000000u, /* +0 */
    0x8000000000000000u, /* -0 */
    0x3FB999999999999Au, /* 0.1 */
    0xBFE0000000000000u, /* -0.5 */
    0x0000000000000001u, /* smallest subnormal */
    0x7FEFFFFFFFFFFFFFu, /* largest finite */
    0x7FF0000000000000u, /* +inf */
    0xFFF0000000000000u, /* -inf */
    0x7FF8000000000001u, /* a NaN with a payload */
};
#define N_DOUBLES (sizeof k_doubles / sizeof k_doubles[0])

static void roundtrip(can_role_t role, const node_msg_t *m, uint32_t want_id, node_msg_t *out)
{
    uint8_t buf[CAN_FRAME_PAYLOAD];
    uint32_t id = 0u;
    assert_int_equal(can_frames_encode(role, m, &id, buf), CAN_FRAMES_OK);
    assert_int_equal(id, want_id);
    assert_int_equal(can_frames_seq(buf, sizeof buf), m->kind == NODE_MSG_RUN ? m->u.run.seq
                     : m->kind == NODE_MSG_TRACK_CMD ? m->u.cmd.seq
                     : m->kind == NODE_MSG_TRACK_STATE ? m->u.state.seq : m->u.status.seq);
    memset(out, 0xA5, sizeof *out);
    assert_int_equal(can_frames_decode(id, buf, sizeof buf, out), CAN_FRAMES_OK);
    assert_int_equal(out->kind, m->kind);
}

static void test_track_state_roundtrip(void **state)
{
    (void)state;
    for (size_t i = 0u; i < N_DOUBLES; ++i) {
        node_msg_t m, o;
        memset(&m, 0, sizeof m);
        m.kind = NODE_MSG_TRACK_STATE;
        m.u.state.seq = 0xFFFFFFFFu - (uint32_t)i; /* around the wrap */
        m.u.state.t_us = -1234567890123LL + (int64_t)i;
        m.u.state.iteration = 85u;
        m.u.state.k = 501u;
        m.u.state.y = from_bits(k_doubles[i]);
        m.u.state.yd = from_bits(k_doubles[N_DOUBLES - 1u - i]);
        roundtrip(CAN_ROLE_PLANT, &m, CAN_ID_TRACK_STATE, &o);
        assert_int_equal(o.u.state.seq, m.u.state.seq);
        assert_true(o.u.state.t_us == m.u.state.t_us);
        assert_int_equal(o.u.state.iteration, 85u);
        assert_int_equal(o.u.state.k, 501u);
        assert_true(bits(o.u.state.y) == k_doubles[i]);
        assert_true(bits(o.u.state.yd) == k_doubles[N_DOUBLES - 1u - i]);
    }
}

static void test_track_cmd_roundtrip(void **state)
{
    (void)state;
    for (size_t i = 0u; i < N_DOUBLES; ++i) {
        node_msg_t m, o;
        memset(&m, 0, sizeof m);
        m.kind = NODE_MSG_TRACK_CMD;
        m.u.cmd.seq = (uint32_t)i;
        m.u.cmd.t_us = INT64_MAX - (int64_t)i;
        m.u.cmd.iteration = 4294967295u;
        m.u.cmd.k = 1u;
        m.u.cmd.u = from_bits(k_doubles[i]);
        m.u.cmd.status = (node_cmd_status_t)(i % 4u);
        roundtrip(CAN_ROLE_NODE, &m, CAN_ID_TRACK_CMD, &o);
        assert_int_equal(o.u.cmd.seq, m.u.cmd.seq);
        assert_true(o.u.cmd.t_us == m.u.cmd.t_us);
        assert_int_equal(o.u.cmd.iteration, 4294967295u);
        assert_int_equal(o.u.cmd.k, 1u);
        assert_true(bits(o.u.cmd.u) == k_doubles[i]);
        assert_int_equal(o.u.cmd.status, m.u.cmd.status);
    }
}

/* The MFAC family's m-channel frames: TrackCmdM (0x109, m 2..4) and TrackStateM (0x10A, m 2),
 * bit for bit; another m is refused both ways; TrackStateM's unused channels decode as 0. */
static void test_m_channel_frames(void **state)
{
    (void)state;
    for (size_t i = 0u; i + 3u < N_DOUBLES; ++i) {
        node_msg_t m, o;
        uint8_t buf[CAN_FRAME_PAYLOAD];
        uint32_t id = 0u;
        memset(&m, 0, sizeof m);
        m.kind = NODE_MSG_TRACK_CMD_M;
        m.u.cmd_m.seq = 0xFFFFFFF0u + (uint32_t)i;
        m.u.cmd_m.t_us = -77 - (int64_t)i;
        m.u.cmd_m.iteration = 3u;
        m.u.cmd_m.k = 500u;
        m.u.cmd_m.m = 2u + (uint32_t)(i % 3u);
        for (uint32_t c = 0u; c < NODE_M_MAX; ++c) m.u.cmd_m.u[c] = from_bits(k_doubles[i + c]);
        m.u.cmd_m.status = (node_cmd_status_t)(i % 4u);
        assert_int_equal(can_frames_encode(CAN_ROLE_NODE, &m, &id, buf), CAN_FRAMES_OK);
        assert_int_equal(id, CAN_ID_TRACK_CMD_M);
        assert_int_equal(can_frames_seq(buf, sizeof buf), m.u.cmd_m.seq);
        assert_int_equal(can_frames_decode(id, buf, sizeof buf, &o), CAN_FRAMES_OK);
        assert_int_equal(o.kind, NODE_MSG_TRACK_CMD_M);
        assert_int_equal(o.u.cmd_m.m, m.u.cmd_m.m);
        assert_int_equal(o.u.cmd_m.k, 500u);
        assert_int_equal(o.u.cmd_m.status, m.u.cmd_m.status);
        assert_true(o.u.cmd_m.t_us == m.u.cmd_m.t_us);
        for (uint32_t c = 0u; c < NODE_M_MAX; ++c) assert_true(bits(o.u.cmd_m.u[c]) == k_doubles[i + c]);

        memset(&m, 0, sizeof m);
        m.kind = NODE_MSG_TRACK_STATE_M;
        m.u.state_m.seq = (uint32_t)i;
        m.u.state_m.t_us = (int64_t)i * 1000;
        m.u.state_m.iteration = 1u;
        m.u.state_m.k = 501u;
        m.u.state_m.m = 2u;
        m.u.state_m.y[0] = from_bits(k_doubles[i]);
        m.u.state_m.y[1] = from_bits(k_doubles[i + 1u]);
        m.u.state_m.yd[0] = from_bits(k_doubles[i + 2u]);
        m.u.state_m.yd[1] = from_bits(k_doubles[i + 3u]);
        assert_int_equal(can_frames_encode(CAN_ROLE_PLANT, &m, &id, buf), CAN_FRAMES_OK);
        assert_int_equal(id, CAN_ID_TRACK_STATE_M);
        memset(&o, 0xA5, sizeof o);
        assert_int_equal(can_frames_decode(id, buf, sizeof buf, &o), CAN_FRAMES_OK);
        assert_int_equal(o.kind, NODE_MSG_TRACK_STATE_M);
        assert_int_equal(o.u.state_m.m, 2u);
        assert_int_equal(o.u.state_m.k, 501u);
        assert_true(bits(o.u.state_m.y[0]) == k_doubles[i] && bits(o.u.state_m.y[1]) == k_doubles[i + 1u]);
        assert_true(bits(o.u.state_m.yd[0]) == k_doubles[i + 2u] && bits(o.u.state_m.yd[1]) == k_doubles[i + 3u]);
        assert_true(o.u.state_m.y[2] == 0.0 && o.u.state_m.yd[3] == 0.0);
        /* the other role, another m: refused, buf untouched */
        assert_int_equal(can_frames_encode(CAN_ROLE_NODE, &m, &id, buf), CAN_FRAMES_E_KIND);
        m.u.state_m.m = 3u;
        assert_int_equal(can_frames_encode(CAN_ROLE_PLANT, &m, &id, buf), CAN_FRAMES_E_VALUE);
    }
    /* a TrackStateM frame carrying m = 3 (CRC right) is malformed */
    node_msg_t m, o;
    uint8_t buf[CAN_FRAME_PAYLOAD];
    uint32_t id = 0u;
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_TRACK_STATE_M;
    m.u.state_m.m = 2u;
    assert_int_equal(can_frames_encode(CAN_ROLE_PLANT, &m, &id, buf), CAN_FRAMES_OK);
    buf[13] = 3u; /* m: bits 104..111 */
    can_frames_seal(buf);
    assert_int_equal(can_frames_decode(id, buf, sizeof buf, &o), CAN_FRAMES_E_VALUE);
    assert_int_equal(o.kind, NODE_MSG_MALFORMED);
}

static void test_run_roundtrip_both_roles(void **state)
{
    (void)state;
    const node_run_kind_t kinds[] = { NODE_RUN_START, NODE_RUN_ACK, NODE_RUN_BEGIN_ITERATION,
                                      NODE_RUN_END_ITERATION, NODE_RUN_STOP };
    for (size_t r = 0u; r < 2u; ++r) {
        for (size_t i = 0u; i < sizeof kinds / sizeof kinds[0]; ++i) {
            node_msg_t m, o;
            memset(&m, 0, sizeof m);
            m.kind = NODE_MSG_RUN;
            m.u.run.seq = 0x80000000u + (uint32_t)i;
            m.u.run.t_us = 500000;
            m.u.run.kind = kinds[i];
            m.u.run.config_hash = 0xCBF29CE484222325u ^ (uint64_t)i;
            m.u.run.iteration = 10u;
            m.u.run.K = 500u;
            m.u.run.code = -6 + (int32_t)i;
            m.u.run.mse = from_bits(k_doubles[i]);
            m.u.run.max_abs_e = from_bits(k_doubles[i + 4u]);
            const can_role_t role = r == 0u ? CAN_ROLE_NODE : CAN_ROLE_PLANT;
            roundtrip(role, &m, r == 0u ? CAN_ID_RUN_NODE : CAN_ID_RUN_PLANT, &o);
            assert_int_equal(o.u.run.seq, m.u.run.seq);
            assert_true(o.u.run.t_us == 500000);
            assert_int_equal(o.u.run.kind, kinds[i]);
            assert_true(o.u.run.config_hash == m.u.run.config_hash);
            assert_int_equal(o.u.run.iteration, 10u);
            assert_int_equal(o.u.run.K, 500u);
            assert_int_equal(o.u.run.code, m.u.run.code);
            assert_true(bits(o.u.run.mse) == k_doubles[i]);
            assert_true(bits(o.u.run.max_abs_e) == k_doubles[i + 4u]);
        }
    }
}

static void test_status_roundtrip(void **state)
{
    (void)state;
    node_msg_t m, o;
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_STATUS;
    m.u.status.seq = 77u;
    m.u.status.t_us = 123456789;
    m.u.status.phase = 7u;
    m.u.status.iteration = 5u;
    m.u.status.k = 501u;
    m.u.status.exit_code = -1;
    const node_counters_t c = { 1u, 2u, 3u, 4u, 5u, 6u, 7u, 0xFFFFFFFFu };
    m.u.status.counters = c;
    roundtrip(CAN_ROLE_NODE, &m, CAN_ID_NODE_STATUS, &o);
    assert_int_equal(o.u.status.seq, 77u);
    assert_true(o.u.status.t_us == 123456789);
    assert_int_equal(o.u.status.phase, 7u);
    assert_int_equal(o.u.status.iteration, 5u);
    assert_int_equal(o.u.status.k, 501u);
    assert_int_equal(o.u.status.exit_code, -1);
    assert_memory_equal(&o.u.status.counters, &c, sizeof c);
}

static void test_wrong_role_kinds(void **state)
{
    (void)state;
    node_msg_t m;
    memset(&m, 0, sizeof m);
    uint8_t buf[CAN_FRAME_PAYLOAD];
    memset(buf, 0x5A, sizeof buf);
    uint32_t id = 12345u;
    m.kind = NODE_MSG_TRACK_STATE; /* only the plant sends states */
    assert_int_equal(can_frames_encode(CAN_ROLE_NODE, &m, &id, buf), CAN_FRAMES_E_KIND);
    m.kind = NODE_MSG_TRACK_CMD;   /* only the node sends commands */
    assert_int_equal(can_frames_encode(CAN_ROLE_PLANT, &m, &id, buf), CAN_FRAMES_E_KIND);
    m.kind = NODE_MSG_MALFORMED;
    assert_int_equal(can_frames_encode(CAN_ROLE_NODE, &m, &id, buf), CAN_FRAMES_E_KIND);
    assert_int_equal(id, 12345u);
    assert_int_equal(buf[0], 0x5A); /* untouched */
    assert_int_equal(can_frames_encode(CAN_ROLE_NODE, NULL, &id, buf), CAN_FRAMES_E_NULL);
    assert_int_equal(can_frames_encode(CAN_ROLE_NODE, &m, NULL, buf), CAN_FRAMES_E_NULL);
    assert_int_equal(can_frames_encode(CAN_ROLE_NODE, &m, &id, NULL), CAN_FRAMES_E_NULL);
}

static void make_state_frame(uint8_t *buf)
{
    node_msg_t m;
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_TRACK_STATE;
    m.u.state.seq = 42u;
    m.u.state.iteration = 1u;
    m.u.state.k = 2u;
    m.u.state.y = 0.25;
    m.u.state.yd = 0.5;
    uint32_t id;
    assert_int_equal(can_frames_encode(CAN_ROLE_PLANT, &m, &id, buf), CAN_FRAMES_OK);
}

static void test_crc_rejects_every_bit_flip(void **state)
{
    (void)state;
    uint8_t good[CAN_FRAME_PAYLOAD];
    make_state_frame(good);
    node_msg_t o;
    for (size_t byte = 0u; byte < CAN_FRAME_PAYLOAD; ++byte) {
        for (unsigned b = 0u; b < 8u; ++b) {
            uint8_t bad[CAN_FRAME_PAYLOAD];
            memcpy(bad, good, sizeof bad);
            bad[byte] = (uint8_t)(bad[byte] ^ (1u << b));
            assert_int_equal(can_frames_decode(CAN_ID_TRACK_STATE, bad, sizeof bad, &o),
                             CAN_FRAMES_E_CRC);
            assert_int_equal(o.kind, NODE_MSG_MALFORMED);
        }
    }
    /* a reserved byte is covered by the CRC too: changing it with a fixed CRC is accepted */
    uint8_t pad[CAN_FRAME_PAYLOAD];
    memcpy(pad, good, sizeof pad);
    pad[50] = 0xEEu;
    const uint16_t c = can_crc16_ccitt_false(pad, CAN_FRAME_CRC_OFFSET);
    pad[62] = (uint8_t)(c & 0xFFu);
    pad[63] = (uint8_t)(c >> 8);
    assert_int_equal(can_frames_decode(CAN_ID_TRACK_STATE, pad, sizeof pad, &o), CAN_FRAMES_OK);
}

static void test_length_id_value_rejections(void **state)
{
    (void)state;
    uint8_t buf[CAN_FRAME_PAYLOAD + 8u];
    make_state_frame(buf);
    node_msg_t o;
    const size_t lens[] = { 0u, 1u, 8u, 48u, 63u, 65u, 72u };
    for (size_t i = 0u; i < sizeof lens / sizeof lens[0]; ++i) {
        assert_int_equal(can_frames_decode(CAN_ID_TRACK_STATE, buf, lens[i], &o),
                         CAN_FRAMES_E_LENGTH);
        assert_int_equal(o.kind, NODE_MSG_MALFORMED);
    }
    const uint32_t unknown[] = { 0x000u, 0x0FFu, 0x102u, 0x112u, 0x121u, 0x1FFu, 0x7FFu };
    for (size_t i = 0u; i < sizeof unknown / sizeof unknown[0]; ++i) {
        assert_int_equal(can_frames_decode(unknown[i], buf, CAN_FRAME_PAYLOAD, &o), CAN_FRAMES_E_ID);
        assert_int_equal(o.kind, NODE_MSG_NONE);
        assert_null(can_frames_name(unknown[i]));
    }
    assert_string_equal(can_frames_name(CAN_ID_TRACK_STATE), "TrackState");
    assert_int_equal(can_frames_decode(CAN_ID_TRACK_STATE, NULL, 64u, &o), CAN_FRAMES_E_NULL);
    assert_int_equal(can_frames_decode(CAN_ID_TRACK_STATE, buf, 64u, NULL), CAN_FRAMES_E_NULL);

    /* run kind 0 and 6, command status 4, status phase 8: out of range (CRC valid) */
    struct { uint32_t id; size_t byte; uint8_t v; } bad[] = {
        { CAN_ID_RUN_PLANT, 12u, 0u }, { CAN_ID_RUN_NODE, 12u, 6u },
        { CAN_ID_TRACK_CMD, 12u, 4u }, { CAN_ID_NODE_STATUS, 12u, 8u },
    };
    for (size_t i = 0u; i < sizeof bad / sizeof bad[0]; ++i) {
        uint8_t f[CAN_FRAME_PAYLOAD];
        memset(f, 0, sizeof f);
        f[bad[i].byte] = bad[i].v;
        const uint16_t c = can_crc16_ccitt_false(f, CAN_FRAME_CRC_OFFSET);
        f[62] = (uint8_t)(c & 0xFFu);
        f[63] = (uint8_t)(c >> 8);
        assert_int_equal(can_frames_decode(bad[i].id, f, sizeof f, &o), CAN_FRAMES_E_VALUE);
        assert_int_equal(o.kind, NODE_MSG_MALFORMED);
    }
    assert_int_equal(can_frames_seq(buf, 3u), 0u);
    assert_string_equal(can_frames_status_str(CAN_FRAMES_E_CRC), "CRC mismatch");
}

/* The layout the DBC documents: seq in bytes 0-3, y at 24, yd at 32, CRC in 62-63 (LE). */
static void test_wire_layout(void **state)
{
    (void)state;
    uint8_t buf[CAN_FRAME_PAYLOAD];
    make_state_frame(buf);
    assert_int_equal(buf[0], 42u);
    assert_int_equal(buf[4], 1u);
    assert_int_equal(buf[8], 2u);
    uint64_t y = 0u, yd = 0u;
    for (unsigned i = 0u; i < 8u; ++i) {
        y |= (uint64_t)buf[24u + i] << (8u * i);
        yd |= (uint64_t)buf[32u + i] << (8u * i);
    }
    assert_true(y == bits(0.25));
    assert_true(yd == bits(0.5));
    for (unsigned i = 40u; i < 62u; ++i) {
        assert_int_equal(buf[i], 0u);
    }
    const uint16_t c = can_crc16_ccitt_false(buf, 62u);
    assert_int_equal(buf[62], c & 0xFFu);
    assert_int_equal(buf[63], c >> 8);
}

/* A planner state of n sources: PlanState + ceil(n/2) PlanSources, reassembled bit for bit in
 * any order of the sources; a lost part leaves it incomplete, a bad CRC is MALFORMED, and a
 * re-sent answer completes it. */
static void test_plan_state_frames(void **state)
{
    (void)state;
    static node_plan_state_t s;
    static can_plan_rx_t rx;
    memset(&s, 0, sizeof s);
    s.seq = 0xFFFFFFF0u;
    s.t_us = 123456;
    s.j = 17u;
    s.dim = 3;
    s.position[0] = 0.1; s.position[1] = -2.5; s.position[2] = 1e-300;
    s.clearance = -0.0;
    s.goal_clearance = INFINITY;
    s.collision = true;
    s.n_sources = 5u;
    for (unsigned i = 0u; i < 5u; ++i)
        for (unsigned d = 0u; d < 3u; ++d) s.sources[i][d] = (navctl_real_t)(0.1 * (double)(3u * i + d) - 0.7);
    assert_int_equal(can_plan_state_frames(&s), 4u);
    uint8_t f[4][CAN_FRAME_PAYLOAD];
    uint32_t id[4];
    for (uint32_t k = 0u; k < 4u; ++k) assert_int_equal(can_plan_state_encode(&s, k, &id[k], f[k]), CAN_FRAMES_OK);
    assert_int_equal(can_plan_state_encode(&s, 4u, &id[0], f[0] /* untouched on error */), CAN_FRAMES_E_KIND);
    assert_int_equal(id[0], CAN_ID_PLAN_STATE);
    assert_int_equal(id[3], CAN_ID_PLAN_SOURCES);
    can_plan_rx_reset(&rx);
    bool done = true;
    assert_int_equal(can_plan_rx_feed(&rx, id[0], f[0], 64u, &done), CAN_FRAMES_OK);
    assert_false(done);
    assert_int_equal(can_plan_rx_feed(&rx, id[3], f[3], 64u, &done), CAN_FRAMES_OK);
    assert_int_equal(can_plan_rx_feed(&rx, id[1], f[1], 64u, &done), CAN_FRAMES_OK);
    assert_false(done); /* frame 2 lost */
    uint8_t bad[CAN_FRAME_PAYLOAD];
    memcpy(bad, f[2], sizeof bad);
    bad[9] ^= 0x01u;
    assert_int_equal(can_plan_rx_feed(&rx, id[2], bad, 64u, &done), CAN_FRAMES_E_CRC);
    assert_true(done);
    assert_int_equal(rx.in.kind, NODE_MSG_MALFORMED);
    assert_int_equal(can_plan_rx_feed(&rx, id[2], f[2], 32u, &done), CAN_FRAMES_E_LENGTH);
    /* the re-sent answer: every frame again */
    for (uint32_t k = 0u; k < 4u; ++k) {
        assert_int_equal(can_plan_rx_feed(&rx, id[k], f[k], 64u, &done), CAN_FRAMES_OK);
        assert_true(done == (k == 3u));
    }
    const node_plan_state_t *g = &rx.state;
    assert_int_equal(rx.in.kind, NODE_MSG_PLAN_STATE);
    assert_int_equal(g->seq, s.seq);
    assert_int_equal(g->j, 17u);
    assert_int_equal(g->dim, 3);
    assert_true(g->collision);
    assert_int_equal(g->n_sources, 5u);
    assert_true(bits(g->position[2]) == bits(1e-300) && bits(g->clearance) == bits(-0.0));
    assert_true(isinf(g->goal_clearance));
    for (unsigned i = 0u; i < 5u; ++i)
        for (unsigned d = 0u; d < 3u; ++d) assert_true(bits(g->sources[i][d]) == bits(s.sources[i][d]));
    /* a stray copy of a part after completion is dropped and counted */
    assert_int_equal(can_plan_rx_feed(&rx, id[1], f[1], 64u, &done), CAN_FRAMES_OK);
    assert_false(done);
    assert_int_equal(rx.stray, 1u);
    /* no sources: the PlanState alone is complete; the node does not receive its own IDs */
    s.n_sources = 0u;
    assert_int_equal(can_plan_state_frames(&s), 1u);
    assert_int_equal(can_plan_state_encode(&s, 0u, &id[0], f[0]), CAN_FRAMES_OK);
    assert_int_equal(can_plan_rx_feed(&rx, id[0], f[0], 64u, &done), CAN_FRAMES_OK);
    assert_true(done);
    assert_int_equal(can_plan_rx_feed(&rx, CAN_ID_PLAN_CMD, f[0], 64u, &done), CAN_FRAMES_E_ID);
}

/* Command (+ virtual target) and result (+ counts + steps) frame counts and contents. */
static void test_plan_cmd_and_result_frames(void **state)
{
    (void)state;
    node_msg_t m;
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_PLAN_CMD;
    m.u.plan_cmd.seq = 9u;
    m.u.plan_cmd.dim = 2;
    m.u.plan_cmd.next[0] = 0.3;
    m.u.plan_cmd.status = NODE_PLAN_CMD_MOVING;
    assert_int_equal(can_plan_frames_count(&m), 1u);
    m.u.plan_cmd.vt_active = true;
    m.u.plan_cmd.vt[1] = -4.0;
    assert_int_equal(can_plan_frames_count(&m), 2u);
    uint8_t buf[CAN_FRAME_PAYLOAD];
    uint32_t id = 0u;
    assert_int_equal(can_plan_frames_encode(&m, 0u, &id, buf), CAN_FRAMES_OK);
    assert_int_equal(id, CAN_ID_PLAN_CMD);
    assert_int_equal(can_frames_seq(buf, 64u), 9u);
    uint64_t x;
    memcpy(&x, buf + 24, 8);
    assert_true(x == bits(0.3)); /* next_x at byte 24 (little-endian host) */
    assert_int_equal(can_plan_frames_encode(&m, 1u, &id, buf), CAN_FRAMES_OK);
    assert_int_equal(id, CAN_ID_PLAN_VT);
    assert_int_equal(can_plan_frames_encode(&m, 2u, &id, buf), CAN_FRAMES_E_KIND);
    static long steps[PM_VT_CAPACITY];
    for (unsigned i = 0u; i < 20u; ++i) steps[i] = (long)(10u * i + 1u);
    memset(&m, 0, sizeof m);
    static node_plan_result_t res;
    m.kind = NODE_MSG_PLAN_RESULT;
    m.u.plan_result = &res;
    res.seq = 5u;
    res.metrics.n_vt = 20;
    res.metrics.n_vt_stored = 20u;
    res.vt_steps = steps;
    assert_int_equal(can_plan_frames_count(&m), 4u); /* result, counts, 13 + 7 steps */
    int32_t st;
    assert_int_equal(can_plan_frames_encode(&m, 3u, &id, buf), CAN_FRAMES_OK);
    assert_int_equal(id, CAN_ID_PLAN_VT_STEPS);
    assert_int_equal(buf[4], 1u);  /* index */
    assert_int_equal(buf[6], 7u);  /* count */
    memcpy(&st, buf + 8, 4);
    assert_int_equal(st, 131);     /* steps[13] */
    m.kind = NODE_MSG_NONE;
    assert_int_equal(can_plan_frames_count(&m), 0u);
}

static void test_nav_frames(void **state)
{
    (void)state;
    node_msg_t m;
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_NAV_CMD;
    node_nav_cmd_t *c = &m.u.nav_cmd;
    c->seq = 77u;
    c->t_us = 123456;
    c->lap = 3u;
    c->k = 41u;
    c->u[0] = 1e-300;
    c->u[1] = -0.1;
    c->setpoint[0] = 2.5;
    c->setpoint[1] = from_bits(0x3FF0000000000001ull);
    c->ref[0] = 0.3;
    c->ref[1] = -7.0;
    c->status = NODE_NAV_CMD_OK;
    c->saturated = 2u;
    assert_int_equal(can_nav_frames_count(&m), 2u);
    uint8_t buf[CAN_FRAME_PAYLOAD];
    uint32_t id = 0u;
    uint64_t x;
    /* NavRef first (the plant answers the NavCmd that completes the command) */
    assert_int_equal(can_nav_frames_encode(&m, 0u, &id, buf), CAN_FRAMES_OK);
    assert_int_equal(id, CAN_ID_NAV_REF);
    assert_int_equal(can_frames_seq(buf, 64u), 77u);
    memcpy(&x, buf + 16, 8);
    assert_true(x == bits(0.3)); /* ref_x at byte 16 */
    assert_int_equal(can_nav_frames_encode(&m, 1u, &id, buf), CAN_FRAMES_OK);
    assert_int_equal(id, CAN_ID_NAV_CMD);
    memcpy(&x, buf + 48, 8);
    assert_true(x == 0x3FF0000000000001ull); /* sp_y at byte 48, bit for bit */
    assert_int_equal(buf[13], 2u);           /* saturated */
    assert_int_equal(can_nav_frames_encode(&m, 2u, &id, buf), CAN_FRAMES_E_KIND);
    c->status = (node_nav_cmd_status_t)9;
    assert_int_equal(can_nav_frames_encode(&m, 1u, &id, buf), CAN_FRAMES_E_VALUE);

    /* the lap report: NavLap + NavLapMax */
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_NAV_LAP;
    m.u.nav_lap.seq = 5u;
    m.u.nav_lap.lap = 2u;
    m.u.nav_lap.K = 200u;
    m.u.nav_lap.mse[1] = 0.0123;
    m.u.nav_lap.max_abs_e[0] = 0.5;
    assert_int_equal(can_nav_frames_count(&m), 2u);
    assert_int_equal(can_nav_frames_encode(&m, 0u, &id, buf), CAN_FRAMES_OK);
    assert_int_equal(id, CAN_ID_NAV_LAP);
    memcpy(&x, buf + 40, 8);
    assert_true(x == bits(0.0123)); /* mse_y at byte 40 */
    assert_int_equal(can_nav_frames_encode(&m, 1u, &id, buf), CAN_FRAMES_OK);
    assert_int_equal(id, CAN_ID_NAV_LAP_MAX);
    memcpy(&x, buf + 8, 8);
    assert_true(x == bits(0.5));

    /* other kinds go through the planner's frames */
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_RUN;
    m.u.run.kind = NODE_RUN_START;
    assert_int_equal(can_nav_frames_count(&m), 1u);
    assert_int_equal(can_nav_frames_encode(&m, 0u, &id, buf), CAN_FRAMES_OK);
    assert_int_equal(id, CAN_ID_RUN_NODE);

    /* the state: round trip, then every bit flip and a wrong length rejected */
    node_nav_state_t s, back;
    memset(&s, 0, sizeof s);
    s.seq = 0xFFFFFFFFu;
    s.t_us = -5;
    s.lap = 20u;
    s.k = 201u;
    s.position[0] = -1.25;
    s.position[1] = from_bits(0x0000000000000001ull);
    s.clearance = -0.01;
    s.collision = true;
    assert_int_equal(can_nav_frames_state_encode(&s, &id, buf), CAN_FRAMES_OK);
    assert_int_equal(id, CAN_ID_NAV_STATE);
    memset(&back, 0, sizeof back);
    assert_int_equal(can_nav_frames_state_decode(buf, sizeof buf, &back), CAN_FRAMES_OK);
    assert_int_equal(back.seq, s.seq);
    assert_true(back.t_us == s.t_us);
    assert_int_equal(back.lap, 20u);
    assert_int_equal(back.k, 201u);
    assert_true(bits(back.position[0]) == bits(s.position[0]));
    assert_true(bits(back.position[1]) == 1u);
    assert_true(bits(back.clearance) == bits(s.clearance));
    assert_true(back.collision);
    for (unsigned b = 0u; b < 8u * CAN_FRAME_PAYLOAD; ++b) {
        uint8_t bad[CAN_FRAME_PAYLOAD];
        memcpy(bad, buf, sizeof bad);
        bad[b / 8u] = (uint8_t)(bad[b / 8u] ^ (1u << (b % 8u)));
        assert_int_equal(can_nav_frames_state_decode(bad, sizeof bad, &back), CAN_FRAMES_E_CRC);
    }
    assert_int_equal(can_nav_frames_state_decode(buf, 63u, &back), CAN_FRAMES_E_LENGTH);
    buf[12] = 2u; /* collision flag out of range, CRC re-sealed */
    const uint16_t crc = can_frames_crc16(buf, CAN_FRAME_CRC_OFFSET);
    buf[62] = (uint8_t)(crc & 0xFFu);
    buf[63] = (uint8_t)(crc >> 8);
    assert_int_equal(can_nav_frames_state_decode(buf, sizeof buf, &back), CAN_FRAMES_E_VALUE);
    assert_null(can_nav_frames_name(0x100u));
    assert_string_equal(can_nav_frames_name(CAN_ID_NAV_STATE), "NavState");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc_check_value),
        cmocka_unit_test(test_track_state_roundtrip),
        cmocka_unit_test(test_track_cmd_roundtrip),
        cmocka_unit_test(test_m_channel_frames),
        cmocka_unit_test(test_run_roundtrip_both_roles),
        cmocka_unit_test(test_status_roundtrip),
        cmocka_unit_test(test_wrong_role_kinds),
        cmocka_unit_test(test_crc_rejects_every_bit_flip),
        cmocka_unit_test(test_length_id_value_rejections),
        cmocka_unit_test(test_wire_layout),
        cmocka_unit_test(test_plan_state_frames),
        cmocka_unit_test(test_plan_cmd_and_result_frames),
        cmocka_unit_test(test_nav_frames),
    };
    return cmocka_run_group_tests_name("can_frames", tests, NULL, NULL);
}
