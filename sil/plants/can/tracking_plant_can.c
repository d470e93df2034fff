/*
 * tracking_plant_can.c - navctl-tracking-plant-can: the C twin of the SPEC 2.3 tracking plant
 * as a CAN FD process on a SocketCAN interface (the Python plant sil/plants/tracking_can.py is
 * the default; this one has the same protocol and arithmetic, sil/plants/tracking_plant.c,
 * and measures the CAN SIL's own overhead). It links the frame layer and the SocketCAN port
 * (firmware/ports/linux/can, role plant), never the firmware's loop or core.
 *
 * Protocol (plant side, as tracking_plant_lcm.c): every request is answered once with its seq;
 * a repeated seq gets the stored reply again; older seqs are ignored; START is answered with
 * the plant's configuration hash. Exit: 0 stopped by the node, 2 bad option, 4 node lost,
 * 5 transport error, 6 configuration mismatch. With --plant mimo2|mimo2-book it serves SPEC
 * 6.9's 2 x 2 plant on TrackCmdM / TrackStateM (m = 2), with the MFAC family's options hashed
 * as navctl-node hashes them (plant_family.h).
 */
#include <errno.h>
#include <inttypes.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_port.h"
#include "channels.h"
#include "mimo2_plant.h"
#include "plant_family.h"
#include "plant_realism.h"
#include "tracking_plant.h"

#define PROG "navctl-tracking-plant-can"

typedef struct {
    tracking_plant_t plant;
    bool mimo2;          /* --plant mimo2|mimo2-book: the 2 x 2 plant, m = 2 */
    mimo2_plant_t mp;
    double ym[2];
    plant_family_t fam;
    long K, iterations;
    int64_t step_us, timeout_us, start_timeout_us;
    const char *ifname, *log_path, *experiment_id, *ready_file;
    can_profile_t profile;
    uint64_t hash;
    char text[1536];
    plant_realism_t realism; /* issue 21: as tracking_plant_lcm.c (plant_realism.h) */
    double a_off;
    can_port_t port;
    bool have_last;
    uint32_t last_seq;
    node_msg_t reply;
    bool started, mismatch, stopped, error;
    uint32_t n, k;
    double y;
    int64_t t_us;
    bool first_sample;
    uint32_t rx, tx, duplicates, stale, unexpected, malformed;
} plant_proc_t;

static plant_proc_t g;

static void send_reply(void)
{
    if (can_port_send_msg(&g.port, &g.reply) != 0) {
        g.error = true;
        return;
    }
    g.tx += 1u;
}

static void set_ack(uint32_t seq, int32_t code)
{
    memset(&g.reply, 0, sizeof g.reply);
    g.reply.kind = NODE_MSG_RUN;
    g.reply.u.run.seq = seq;
    g.reply.u.run.t_us = g.t_us;
    g.reply.u.run.kind = NODE_RUN_ACK;
    g.reply.u.run.config_hash = g.hash;
    g.reply.u.run.iteration = g.n;
    g.reply.u.run.K = (uint32_t)g.K;
    g.reply.u.run.code = code;
}

static void set_state(uint32_t seq)
{
    memset(&g.reply, 0, sizeof g.reply);
    g.reply.kind = NODE_MSG_TRACK_STATE;
    g.reply.u.state.seq = seq;
    g.reply.u.state.t_us = g.t_us;
    g.reply.u.state.iteration = g.n;
    g.reply.u.state.k = g.k;
    g.reply.u.state.y = (navctl_real_t)plant_realism_measure(&g.realism, g.y);
    g.reply.u.state.yd = (navctl_real_t)tracking_plant_yd_next((unsigned)g.k);
}

static void set_state_m(uint32_t seq)
{
    memset(&g.reply, 0, sizeof g.reply);
    g.reply.kind = NODE_MSG_TRACK_STATE_M;
    node_track_state_m_t *st = &g.reply.u.state_m;
    st->seq = seq;
    st->t_us = g.t_us;
    st->iteration = g.n;
    st->k = g.k;
    st->m = 2u;
    double yd[2];
    mimo2_plant_yd_next((unsigned)g.k, yd);
    for (int i = 0; i < 2; ++i) {
        st->y[i] = (navctl_real_t)g.ym[i];
        st->yd[i] = (navctl_real_t)yd[i];
    }
}

static void advance_clock(void)
{
    if (g.first_sample) g.first_sample = false;
    else g.t_us += g.step_us;
}

/* True if seq is a new request to process (else a duplicate, answered again, or stale). */
static bool new_request(uint32_t seq)
{
    if (g.have_last && seq == g.last_seq) {
        g.duplicates += 1u;
        send_reply();
        return false;
    }
    const uint32_t d = seq - g.last_seq;
    if (g.have_last && !(d != 0u && d < 0x80000000u)) {
        g.stale += 1u;
        return false;
    }
    return true;
}

static void commit(uint32_t seq)
{
    g.have_last = true;
    g.last_seq = seq;
    send_reply();
}

static void on_run(const node_run_msg_t *r)
{
    if (!new_request(r->seq)) return;
    switch (r->kind) {
    case NODE_RUN_START:
        if (r->config_hash != g.hash) {
            g.mismatch = true;
            fprintf(stderr, PROG ": configuration mismatch: node hash %016" PRIx64 ", plant hash %016"
                    PRIx64 "; the plant hashed \"%s\". Node and plant must be started with the same "
                    "K, iterations and experiment id. Stopping.\n", r->config_hash, g.hash, g.text);
        }
        g.started = !g.mismatch;
        set_ack(r->seq, g.mismatch ? NODE_ACK_MISMATCH : NODE_ACK_OK);
        break;
    case NODE_RUN_BEGIN_ITERATION:
        if (!g.started || r->iteration < 1u) { g.unexpected += 1u; return; }
        g.n = r->iteration;
        g.k = 1u;
        g.y = plant_realism_y0(&g.realism); /* y[1] = 0 every iteration (or jittered) */
        g.a_off = plant_realism_a_offset(&g.realism);
        mimo2_plant_reset(&g.mp);
        g.ym[0] = g.ym[1] = 0.0;
        advance_clock();
        if (g.mimo2) set_state_m(r->seq);
        else set_state(r->seq);
        break;
    case NODE_RUN_END_ITERATION:
        if (!g.started) { g.unexpected += 1u; return; }
        set_ack(r->seq, NODE_ACK_OK);
        break;
    case NODE_RUN_STOP:
        set_ack(r->seq, g.mismatch ? NODE_ACK_MISMATCH : NODE_ACK_OK);
        g.stopped = true;
        break;
    default:
        g.unexpected += 1u;
        return;
    }
    commit(r->seq);
}

static void on_cmd(const node_track_cmd_t *c)
{
    if (!new_request(c->seq)) return;
    if (g.mimo2 || !g.started || c->iteration != g.n || c->k != g.k || c->k < 1u) { g.unexpected += 1u; return; }
    g.y = tracking_plant_step_a(&g.plant, (unsigned)g.k, g.y,
                                plant_realism_disturb(&g.realism, (double)c->u), g.a_off);
    g.k += 1u;
    advance_clock();
    set_state(c->seq);
    commit(c->seq);
}

static void on_cmd_m(const node_track_cmd_m_t *c)
{
    if (!new_request(c->seq)) return;
    if (!g.mimo2 || !g.started || c->iteration != g.n || c->k != g.k || c->k < 1u || c->m != 2u) {
        g.unexpected += 1u;
        return;
    }
    const double u[2] = { (double)c->u[0], (double)c->u[1] };
    mimo2_plant_step(&g.mp, (unsigned)g.k, u, g.ym);
    g.k += 1u;
    advance_clock();
    set_state_m(c->seq);
    commit(c->seq);
}

static int usage(FILE *f, int code)
{
    fprintf(f,
        "usage: " PROG " [options]\n"
        "The SPEC 2.3 tracking plant (C twin) as a CAN FD process answering navctl-node\n"
        "--transport can (frames of msgs/navctl.dbc).\n"
        "  --ifname NAME                  CAN FD interface (default vcan0)\n"
        "  --can-profile fd|classic       CAN FD frames (default) or classic CAN parts\n"
        "  --a-k paper|hou|zero|const:V   plant a(k) (default paper)\n"
        "  --plant paper|script|mimo2|mimo2-book\n"
        "                                 second regime (default paper), or SPEC 6.9's 2 x 2 plant\n"
        "                                 (--form mimo --m 2; TrackCmdM / TrackStateM)\n"
        "  --form cfdl|pfdl|ffdl|mimo --L N --Ly N --Lu N --m N --rho-vec a,.. --phi-init a,..\n"
        "  --Phi1 a,.. --phi-max X --q X  the MFAC family's options (hashed as navctl-node does)\n"
        "  --K N --iterations N           hashed with --experiment-id (must match the node's)\n"
        "  --experiment-id ID             (default empty)\n"
        "  --step-us N                    simulated time per step, microseconds (default 1000)\n"
        "  --log FILE                     the plant's own candump -L log\n"
        "  --timeout-ms N                 node lost after N ms without a request (default 10000)\n"
        "  --start-timeout-ms N           wait this long for the first request (default 30000)\n"
        "  --ready-file FILE              create FILE once the socket is open\n"
        PLANT_REALISM_USAGE
        "  --help\n"
        "exit status: 0 stopped by the node, 2 bad option, 4 node lost, 5 transport error,\n"
        "             6 configuration mismatch\n");
    return code;
}

static bool parse_long(const char *s, long lo, long hi, long *out)
{
    char *end = NULL;
    errno = 0;
    const long v = strtol(s, &end, 10);
    if (s[0] == '\0' || *end != '\0' || errno != 0 || v < lo || v > hi) return false;
    *out = v;
    return true;
}

static uint64_t fnv1a64(const char *s)
{
    uint64_t h = 0xcbf29ce484222325u;
    for (; *s != '\0'; ++s) { h ^= (unsigned char)*s; h *= 0x100000001b3u; }
    return h;
}

int main(int argc, char **argv)
{
    g.plant.ak = PLANT_AK_PAPER;
    g.plant.model = PLANT_MODEL_PAPER;
    g.K = 500;
    g.iterations = 100;
    g.step_us = 1000;
    g.timeout_us = 10000000;
    g.start_timeout_us = 30000000;
    g.ifname = "vcan0";
    g.experiment_id = "";
    g.first_sample = true;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) return usage(stdout, 0);
        if (i + 1 >= argc) { fprintf(stderr, PROG ": unknown option or missing value: %s\n", a); return usage(stderr, 2); }
        const char *v = argv[++i];
        long l;
        bool ok = true;
        int realism;
        if (strcmp(a, "--ifname") == 0) g.ifname = v;
        else if (strcmp(a, "--can-profile") == 0) ok = can_profile_parse(v, &g.profile);
        else if (strcmp(a, "--a-k") == 0) ok = tracking_plant_parse_ak(&g.plant, v);
        else if (strcmp(a, "--plant") == 0) ok = plant_family_parse_plant(v, &g.mimo2, &g.mp, &g.plant);
        else if ((l = plant_family_opt(&g.fam, a, v)) != 0) ok = l > 0;
        else if (strcmp(a, "--K") == 0) { ok = parse_long(v, 2, 1000000, &l); g.K = l; }
        else if (strcmp(a, "--iterations") == 0) { ok = parse_long(v, 1, 1000000, &l); g.iterations = l; }
        else if (strcmp(a, "--experiment-id") == 0) g.experiment_id = v;
        else if (strcmp(a, "--step-us") == 0) { ok = parse_long(v, 1, 1000000000L, &l); g.step_us = l; }
        else if (strcmp(a, "--log") == 0) g.log_path = v;
        else if (strcmp(a, "--timeout-ms") == 0) { ok = parse_long(v, 1, 3600000, &l); g.timeout_us = (int64_t)l * 1000; }
        else if (strcmp(a, "--start-timeout-ms") == 0) { ok = parse_long(v, 1, 3600000, &l); g.start_timeout_us = (int64_t)l * 1000; }
        else if (strcmp(a, "--ready-file") == 0) g.ready_file = v;
        else if ((realism = plant_realism_option(&g.realism, a, v)) >= 0) ok = realism == 1;
        else { fprintf(stderr, PROG ": unknown option: %s\n", a); return usage(stderr, 2); }
        if (!ok) { fprintf(stderr, PROG ": invalid value for %s: %s\n", a, v); return 2; }
    }
    int tn = snprintf(g.text, sizeof g.text, "%s;K=%ld;iterations=%ld;experiment=%s",
                      NAVCTL_TRACK_CONFIG_TAG, g.K, g.iterations, g.experiment_id);
    if (tn >= 0 && (size_t)tn < sizeof g.text) tn = plant_family_text(&g.fam, g.mimo2, PROG, g.text, sizeof g.text, tn);
    if (tn == -2) return 2;
    if (tn < 0 || (size_t)tn >= sizeof g.text) { fprintf(stderr, PROG ": experiment id too long\n"); return 2; }
    g.hash = fnv1a64(g.text);
    if (g.mimo2 && (g.realism.noise_sigma > 0.0 || g.realism.disturbance_sigma > 0.0 ||
                    g.realism.y0_sigma > 0.0 || g.realism.ak_sigma > 0.0)) {
        fprintf(stderr, PROG ": the realism options apply to the SPEC 2.3 plant only\n");
        return 2;
    }
    plant_realism_start(&g.realism);
    can_port_handle_signals();
    if (can_port_open_profile(&g.port, PROG, g.ifname, CAN_ROLE_PLANT, g.log_path, g.profile) != 0) return 5;
    if (g.ready_file != NULL) {
        FILE *f = fopen(g.ready_file, "w");
        if (f != NULL) fclose(f);
    }
    int code = 0;
    int64_t last_rx = can_port_now_us();
    while (!g.stopped && !g.error) {
        const int64_t limit = g.have_last ? g.timeout_us : g.start_timeout_us;
        node_msg_t in;
        const int r = can_port_wait_msg(&g.port, last_rx + limit, &in);
        if (r < 0) { code = 5; break; }
        if (r == 0) {
            fprintf(stderr, PROG ": node lost: no request for %" PRId64 " ms\n", limit / 1000);
            code = 4;
            break;
        }
        last_rx = can_port_now_us();
        g.rx += 1u;
        if (in.kind == NODE_MSG_RUN) on_run(&in.u.run);
        else if (in.kind == NODE_MSG_TRACK_CMD) on_cmd(&in.u.cmd);
        else if (in.kind == NODE_MSG_TRACK_CMD_M) on_cmd_m(&in.u.cmd_m);
        else if (in.kind == NODE_MSG_MALFORMED) g.malformed += 1u;
        /* NODE_MSG_STATUS: informational */
    }
    if (g.error && code == 0) code = 5;
    const can_port_stats_t ps = g.port.stats;
    if (can_port_close(&g.port) != 0 && code == 0) code = 5;
    if (code == 0 && g.mismatch) code = 6;
    fprintf(stderr, PROG ": exit %d rx %" PRIu32 " tx %" PRIu32 " duplicates %" PRIu32 " stale %"
            PRIu32 " unexpected %" PRIu32 " malformed %" PRIu32 " crc_errors %" PRIu32
            " unknown_id %" PRIu32 " rx_frames %" PRIu32 " tx_frames %" PRIu32 "\n", code, g.rx, g.tx,
            g.duplicates, g.stale, g.unexpected, g.malformed, ps.crc_errors, ps.unknown_id,
            ps.rx_frames, ps.tx_frames);
    if (g.profile == CAN_PROFILE_CLASSIC) {
        const can_seg_stats_t *st = &g.port.seg_rx.stats;
        fprintf(stderr, PROG ": classic parts %" PRIu32 " messages %" PRIu32 " repeats %" PRIu32
                " format %" PRIu32 " stray %" PRIu32 " gaps %" PRIu32 " lost %" PRIu32 "\n",
                st->parts, st->messages, st->repeats, st->format, st->stray, st->gaps, st->lost);
    }
    return code;
}
