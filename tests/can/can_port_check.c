/*
 * can_port_check.c - checks of the SocketCAN port on a live CAN FD interface (run inside the VM
 * by tests/sil/test_can.py; needs a kernel with vcan).
 *   can_port_check IFNAME selftest      two ports (node, plant) on IFNAME: every frame type
 *                                       through the kernel bit for bit, rejections counted,
 *                                       round-trip time and frames/s; exit 0 when all pass
 *   can_port_check IFNAME recv N MS     node port: print each of N inputs (or stop after MS ms
 *                                       of silence), then the port's counters
 *   can_port_check IFNAME emit          send one frame of every type (node and plant roles)
 * Output lines are "key value ..." for the test to parse.
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_frames.h"
#include "can_port.h"

static can_port_t g_node, g_plant; /* ~64 kB each (log buffers): static storage */
static int g_fail;
/* How long a frame may take before it counts as lost: generous, because the guest is emulated
 * and the host may be loaded (a late frame is not a lost one; a lost one still fails). */
#define WAIT_US INT64_C(10000000)

#define CHECK(cond, what)                                                                    \
    do {                                                                                     \
        if (!(cond)) {                                                                       \
            printf("FAIL %s (line %d)\n", what, __LINE__);                                   \
            g_fail = 1;                                                                      \
        }                                                                                    \
    } while (0)

static uint64_t bits(double d)
{
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    return u;
}

static void print_stats(const char *who, const can_port_stats_t *s)
{
    printf("stats %s rx_frames %" PRIu32 " tx_frames %" PRIu32 " rx_inputs %" PRIu32
           " malformed %" PRIu32 " crc_errors %" PRIu32 " unknown_id %" PRIu32
           " error_frames %" PRIu32 " enobufs %" PRIu32 " rx_dropped %" PRIu32 "\n", who,
           s->rx_frames, s->tx_frames, s->rx_inputs, s->malformed, s->crc_errors, s->unknown_id,
           s->error_frames, s->enobufs, s->rx_dropped);
}

static void print_msg(const node_msg_t *m)
{
    switch (m->kind) {
    case NODE_MSG_TRACK_STATE:
        printf("msg state seq %" PRIu32 " iteration %" PRIu32 " k %" PRIu32 " t_us %" PRId64
               " y %016" PRIx64 " yd %016" PRIx64 "\n", m->u.state.seq, m->u.state.iteration,
               m->u.state.k, m->u.state.t_us, bits((double)m->u.state.y),
               bits((double)m->u.state.yd));
        break;
    case NODE_MSG_RUN:
        printf("msg run seq %" PRIu32 " kind %d iteration %" PRIu32 " K %" PRIu32 " code %" PRId32
               " hash %016" PRIx64 " mse %016" PRIx64 "\n", m->u.run.seq, (int)m->u.run.kind,
               m->u.run.iteration, m->u.run.K, m->u.run.code, m->u.run.config_hash,
               bits((double)m->u.run.mse));
        break;
    case NODE_MSG_MALFORMED:
        printf("msg malformed\n");
        break;
    default:
        printf("msg other %d\n", (int)m->kind);
        break;
    }
}

/* Sends m from `from` and expects it at `to` within WAIT_US; returns the decoded copy. */
static node_msg_t through(can_port_t *from, can_port_t *to, const node_msg_t *m)
{
    node_msg_t in;
    in.kind = NODE_MSG_NONE;
    CHECK(can_port_send_msg(from, m) == 0, "send");
    const int r = can_port_wait_msg(to, can_port_now_us() + WAIT_US, &in);
    CHECK(r == 1, "receive within WAIT_US");
    return in;
}

static void raw(can_port_t *from, uint32_t id, const uint8_t *d, size_t n)
{
    CHECK(can_port_send_frame(from, id, d, n) == 0, "raw send");
}

static int cmp_i64(const void *a, const void *b)
{
    const int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

static int selftest(const char *ifname)
{
    if (can_port_open(&g_node, "can_port_check", ifname, CAN_ROLE_NODE, NULL) != 0 ||
        can_port_open(&g_plant, "can_port_check", ifname, CAN_ROLE_PLANT, NULL) != 0) {
        return 2;
    }
    /* 1. every frame type through the kernel, bit for bit */
    node_msg_t m, o;
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_TRACK_STATE;
    m.u.state.seq = 0xFFFFFFFFu;
    m.u.state.iteration = 3u;
    m.u.state.k = 17u;
    m.u.state.t_us = 16000;
    m.u.state.y = -0.0;
    m.u.state.yd = 0.1;
    o = through(&g_plant, &g_node, &m);
    CHECK(o.kind == NODE_MSG_TRACK_STATE && o.u.state.seq == 0xFFFFFFFFu && o.u.state.k == 17u &&
          bits((double)o.u.state.y) == bits(-0.0) && bits((double)o.u.state.yd) == bits(0.1),
          "TrackState through the kernel");
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_RUN;
    m.u.run.seq = 0u;
    m.u.run.kind = NODE_RUN_ACK;
    m.u.run.config_hash = 0xFEDCBA9876543210u;
    m.u.run.K = 500u;
    o = through(&g_plant, &g_node, &m);
    CHECK(o.kind == NODE_MSG_RUN && o.u.run.kind == NODE_RUN_ACK &&
          o.u.run.config_hash == 0xFEDCBA9876543210u && o.u.run.K == 500u, "RunPlant");
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_TRACK_CMD;
    m.u.cmd.seq = 7u;
    m.u.cmd.k = 500u;
    m.u.cmd.u = 1.0 / 3.0;
    m.u.cmd.status = NODE_CMD_SAFE_PLANT_LOST;
    o = through(&g_node, &g_plant, &m);
    CHECK(o.kind == NODE_MSG_TRACK_CMD && bits((double)o.u.cmd.u) == bits(1.0 / 3.0) &&
          o.u.cmd.status == NODE_CMD_SAFE_PLANT_LOST, "TrackCmd");
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_RUN;
    m.u.run.seq = 8u;
    m.u.run.kind = NODE_RUN_END_ITERATION;
    m.u.run.mse = 2.1710991058e-02;
    o = through(&g_node, &g_plant, &m);
    CHECK(o.kind == NODE_MSG_RUN && o.u.run.kind == NODE_RUN_END_ITERATION &&
          bits((double)o.u.run.mse) == bits(2.1710991058e-02), "RunNode");
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_STATUS;
    m.u.status.seq = 9u;
    m.u.status.exit_code = -1;
    m.u.status.counters.timeouts = 3u;
    o = through(&g_node, &g_plant, &m);
    CHECK(o.kind == NODE_MSG_STATUS && o.u.status.counters.timeouts == 3u &&
          o.u.status.exit_code == -1, "NodeStatus");

    /* 2. rejections: bad CRC, wrong length, unknown ID in the block; outside the block and
     *    extended IDs never reach the port (kernel filter) */
    uint8_t f[CAN_FRAME_PAYLOAD];
    uint32_t id = 0u;
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_TRACK_STATE;
    m.u.state.seq = 5u;
    CHECK(can_frames_encode(CAN_ROLE_PLANT, &m, &id, f) == CAN_FRAMES_OK, "encode");
    f[24] ^= 0x01u;
    raw(&g_plant, CAN_ID_TRACK_STATE, f, sizeof f);
    node_msg_t in;
    CHECK(can_port_wait_msg(&g_node, can_port_now_us() + WAIT_US, &in) == 1 &&
          in.kind == NODE_MSG_MALFORMED, "bad CRC -> malformed");
    CHECK(g_node.stats.crc_errors == 1u, "bad CRC counted");
    raw(&g_plant, CAN_ID_RUN_PLANT, f, 48u);
    CHECK(can_port_wait_msg(&g_node, can_port_now_us() + WAIT_US, &in) == 1 &&
          in.kind == NODE_MSG_MALFORMED, "short frame -> malformed");
    CHECK(g_node.stats.malformed == 1u, "short frame counted");
    raw(&g_plant, 0x1F0u, f, sizeof f);
    raw(&g_plant, 0x200u, f, sizeof f); /* outside the block: filtered by the kernel */
    raw(&g_plant, CAN_ID_TRACK_CMD, f, sizeof f); /* the node's own output ID: unknown to it */
    CHECK(can_port_wait_msg(&g_node, can_port_now_us() + 200000, &in) == 0, "nothing else");
    CHECK(g_node.stats.unknown_id == 2u, "unknown IDs counted");
    CHECK(g_node.stats.rx_frames == 6u, "frames seen by the node (0x200 filtered)");

    /* 3. ping-pong round trip: node sends a command, plant answers with a state */
    enum { N_RTT = 2000 };
    static int64_t rtt[N_RTT];
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_TRACK_CMD;
    node_msg_t st;
    memset(&st, 0, sizeof st);
    st.kind = NODE_MSG_TRACK_STATE;
    int ok = 1;
    for (int i = 0; i < N_RTT && ok; ++i) {
        m.u.cmd.seq = (uint32_t)i;
        const int64_t t0 = can_port_now_us();
        ok = can_port_send_msg(&g_node, &m) == 0 &&
             can_port_wait_msg(&g_plant, t0 + WAIT_US, &in) == 1 && in.kind == NODE_MSG_TRACK_CMD;
        st.u.state.seq = in.u.cmd.seq;
        ok = ok && can_port_send_msg(&g_plant, &st) == 0 &&
             can_port_wait_msg(&g_node, t0 + WAIT_US, &in) == 1 && in.u.state.seq == (uint32_t)i;
        rtt[i] = can_port_now_us() - t0;
    }
    CHECK(ok, "ping-pong");
    qsort(rtt, N_RTT, sizeof rtt[0], cmp_i64);
    printf("rtt_us p50 %" PRId64 " p99 %" PRId64 " max %" PRId64 " n %d\n", rtt[N_RTT / 2],
           rtt[N_RTT * 99 / 100], rtt[N_RTT - 1], N_RTT);

    /* 4. throughput: batches of 100 frames, node -> plant, none lost */
    enum { N_TP = 20000, BATCH = 100 };
    const int64_t t0 = can_port_now_us();
    uint32_t got = 0u;
    for (int i = 0; i < N_TP && ok; i += BATCH) {
        for (int j = 0; j < BATCH && ok; ++j) {
            m.u.cmd.seq = (uint32_t)(i + j);
            ok = can_port_send_msg(&g_node, &m) == 0;
        }
        for (int j = 0; j < BATCH && ok; ++j) {
            const int64_t w0 = can_port_now_us();
            const int r = can_port_wait_msg(&g_plant, w0 + WAIT_US, &in);
            ok = r == 1 && in.kind == NODE_MSG_TRACK_CMD && in.u.cmd.seq == got;
            if (!ok) { /* say whether the frame was late (r == 0) or another came instead */
                printf("throughput: expected seq %" PRIu32 ": wait %d kind %d seq %" PRIu32
                       " after %" PRId64 " us\n", got, r, (int)in.kind, in.u.cmd.seq,
                       can_port_now_us() - w0);
            }
            got += ok ? 1u : 0u;
        }
    }
    const int64_t dt = can_port_now_us() - t0;
    CHECK(ok && got == (uint32_t)N_TP, "throughput: every frame in order");
    printf("throughput frames %" PRIu32 " seconds %.3f frames_per_s %.0f\n", got, (double)dt / 1e6,
           dt > 0 ? (double)got * 1e6 / (double)dt : 0.0);
    print_stats("node", &g_node.stats);
    print_stats("plant", &g_plant.stats);
    CHECK(g_plant.stats.rx_dropped == 0u && g_node.stats.rx_dropped == 0u, "no kernel drops");
    (void)can_port_close(&g_node);
    (void)can_port_close(&g_plant);
    printf("selftest %s\n", g_fail ? "FAILED" : "passed");
    return g_fail ? 1 : 0;
}

static int recv_mode(const char *ifname, long n, long ms)
{
    if (can_port_open(&g_node, "can_port_check", ifname, CAN_ROLE_NODE, NULL) != 0) {
        return 2;
    }
    printf("ready\n");
    fflush(stdout);
    long got = 0;
    while (got < n) {
        node_msg_t in;
        const int r = can_port_wait_msg(&g_node, can_port_now_us() + (int64_t)ms * 1000, &in);
        if (r <= 0) {
            break;
        }
        print_msg(&in);
        ++got;
    }
    print_stats("node", &g_node.stats);
    (void)can_port_close(&g_node);
    return 0;
}

static int emit_mode(const char *ifname)
{
    if (can_port_open(&g_node, "can_port_check", ifname, CAN_ROLE_NODE, NULL) != 0 ||
        can_port_open(&g_plant, "can_port_check", ifname, CAN_ROLE_PLANT, NULL) != 0) {
        return 2;
    }
    node_msg_t m;
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_TRACK_CMD;
    m.u.cmd.seq = 11u; m.u.cmd.iteration = 2u; m.u.cmd.k = 3u; m.u.cmd.t_us = 4000;
    m.u.cmd.u = 0.1; m.u.cmd.status = NODE_CMD_OK;
    int rc = can_port_send_msg(&g_node, &m);
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_TRACK_STATE;
    m.u.state.seq = 11u; m.u.state.iteration = 2u; m.u.state.k = 4u; m.u.state.t_us = 5000;
    m.u.state.y = -1.5; m.u.state.yd = 0.3;
    rc |= can_port_send_msg(&g_plant, &m);
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_RUN;
    m.u.run.seq = 12u; m.u.run.kind = NODE_RUN_END_ITERATION; m.u.run.iteration = 2u;
    m.u.run.mse = 0.02; m.u.run.max_abs_e = 0.5; m.u.run.config_hash = 0x8000000000000001u;
    rc |= can_port_send_msg(&g_node, &m);
    m.u.run.kind = NODE_RUN_ACK; m.u.run.code = 6;
    rc |= can_port_send_msg(&g_plant, &m);
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_STATUS;
    m.u.status.seq = 13u; m.u.status.phase = 7u; m.u.status.exit_code = 0;
    m.u.status.counters.rx = 100u; m.u.status.counters.tx = 101u;
    rc |= can_port_send_msg(&g_node, &m);
    (void)can_port_close(&g_node);
    (void)can_port_close(&g_plant);
    printf("emit %s\n", rc == 0 ? "done" : "failed");
    return rc == 0 ? 0 : 1;
}

/* Two-process ping-pong (the fair baseline of the SIL, which has two processes): `echo N`
 * answers N commands with states (plant role); `ping N` (node role) sends N commands, each
 * after the previous answer, and prints the round trips. Same 64-byte frames as the SIL. */
static int echo_mode(const char *ifname, long n)
{
    if (can_port_open(&g_plant, "can_port_check", ifname, CAN_ROLE_PLANT, NULL) != 0) {
        return 2;
    }
    printf("ready\n");
    fflush(stdout);
    node_msg_t in, st;
    memset(&st, 0, sizeof st);
    st.kind = NODE_MSG_TRACK_STATE;
    long done = 0;
    while (done < n) {
        const int r = can_port_wait_msg(&g_plant, can_port_now_us() + 10 * WAIT_US, &in);
        if (r <= 0) {
            break;
        }
        if (in.kind != NODE_MSG_TRACK_CMD) {
            continue;
        }
        st.u.state.seq = in.u.cmd.seq;
        if (can_port_send_msg(&g_plant, &st) != 0) {
            break;
        }
        ++done;
    }
    (void)can_port_close(&g_plant);
    printf("echo %ld\n", done);
    return done == n ? 0 : 1;
}

static int ping_mode(const char *ifname, long n)
{
    enum { N_MAX = 100000 };
    static int64_t rtt[N_MAX];
    if (n < 1 || n > N_MAX ||
        can_port_open(&g_node, "can_port_check", ifname, CAN_ROLE_NODE, NULL) != 0) {
        return 2;
    }
    node_msg_t m, in;
    memset(&m, 0, sizeof m);
    m.kind = NODE_MSG_TRACK_CMD;
    const int64_t t_all = can_port_now_us();
    long i = 0;
    for (; i < n; ++i) {
        m.u.cmd.seq = (uint32_t)i;
        const int64_t t0 = can_port_now_us();
        if (can_port_send_msg(&g_node, &m) != 0) {
            break;
        }
        int r;
        do {
            r = can_port_wait_msg(&g_node, t0 + 10 * WAIT_US, &in);
        } while (r == 1 && !(in.kind == NODE_MSG_TRACK_STATE && in.u.state.seq == (uint32_t)i));
        if (r != 1) {
            break;
        }
        rtt[i] = can_port_now_us() - t0;
    }
    const int64_t wall = can_port_now_us() - t_all;
    (void)can_port_close(&g_node);
    if (i < n) {
        printf("ping: no answer to %ld\n", i);
        return 1;
    }
    qsort(rtt, (size_t)n, sizeof rtt[0], cmp_i64);
    printf("rtt2_us p50 %" PRId64 " p99 %" PRId64 " max %" PRId64 " n %ld per_s %.1f\n",
           rtt[n / 2], rtt[n * 99 / 100], rtt[n - 1], n, wall > 0 ? 1e6 * (double)n / (double)wall : 0.0);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc >= 3 && strcmp(argv[2], "selftest") == 0) {
        return selftest(argv[1]);
    }
    if (argc >= 5 && strcmp(argv[2], "recv") == 0) {
        return recv_mode(argv[1], strtol(argv[3], NULL, 10), strtol(argv[4], NULL, 10));
    }
    if (argc >= 4 && strcmp(argv[2], "echo") == 0) {
        return echo_mode(argv[1], strtol(argv[3], NULL, 10));
    }
    if (argc >= 4 && strcmp(argv[2], "ping") == 0) {
        return ping_mode(argv[1], strtol(argv[3], NULL, 10));
    }
    if (argc >= 3 && strcmp(argv[2], "emit") == 0) {
        return emit_mode(argv[1]);
    }
    fprintf(stderr, "usage: can_port_check IFNAME selftest | recv N MS | emit | echo N | ping N\n");
    return 2;
}
