/*
 * tracking_plant_lcm.c - navctl-tracking-plant: the C twin of the SPEC 2.3 tracking plant as its
 * own LCM process (the Python plant sil/plants/tracking.py is the default; this one has the same
 * protocol and the same arithmetic, sil/plants/tracking_plant.c, and measures the SIL's own
 * overhead). It never links with the firmware.
 *
 * Protocol (plant side): every request from the node is answered once with the request's seq;
 * a request with the seq already answered gets the stored reply again (the plant never steps
 * twice); older seqs are ignored. START is answered with the plant's configuration hash.
 * With --plant mimo2|mimo2-book (SPEC 6.9, the MFAC family's mimo form with m = 2) it serves the
 * 2 x 2 plant (sil/plants/mimo2_plant.c) on the m-channel messages (tracker_state_m_t,
 * tracker_command_m_t); the family's options (--form ...) are hashed as the node hashes them
 * (msgs/navctl/track_family_text.h).
 * Exit: 0 stopped by the node, 2 bad option, 4 node lost (time-out), 5 transport error,
 * 6 configuration mismatch.
 */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/eventlog.h>
#include <lcm/lcm.h>

#include "channels.h"
#include "plant_realism.h"
#include "lcm_url.h"
#include "mimo2_plant.h"
#include "navctl_run_control_t.h"
#include "navctl_tracker_command_m_t.h"
#include "navctl_tracker_command_t.h"
#include "navctl_tracker_state_m_t.h"
#include "navctl_tracker_state_t.h"
#include "plant_family.h"
#include "tracking_plant.h"

#define PROG "navctl-tracking-plant"

typedef struct {
    /* configuration */
    tracking_plant_t plant;
    bool mimo2;                 /* --plant mimo2|mimo2-book: the 2 x 2 plant, m = 2 */
    mimo2_plant_t mp;
    double ym[2];               /* its outputs y[k] */
    plant_family_t fam;         /* the family's options (hashed) */
    long K, iterations;
    int64_t step_us, timeout_us, start_timeout_us;
    const char *url, *log_path, *experiment_id, *ready_file;
    uint64_t hash;
    char text[1536];
    /* realism options (issue 21; tracking_experiment.h's meaning, sil/plants/tracking.py's draws) */
    plant_realism_t realism;
    double a_off;
    /* run state */
    lcm_t *lcm;
    lcm_eventlog_t *log;
    bool have_last;
    uint32_t last_seq;
    const char *reply_channel;
    uint8_t reply[256];
    int reply_len;
    bool started, mismatch, stopped, error;
    int32_t n, k;
    double y;
    int64_t t_us;
    bool first_sample;
    uint32_t rx, tx, duplicates, stale, unexpected, malformed;
} plant_proc_t;

static plant_proc_t g;
static volatile sig_atomic_t g_interrupted;

static void on_signal(int sig) { (void)sig; g_interrupted = 1; }

static int64_t mono_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static int64_t wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static bool log_event(const char *ch, const void *data, int len, int64_t utime)
{
    if (g.log == NULL) return true;
    lcm_eventlog_event_t ev = { 0, utime, (int32_t)strlen(ch), len, (char *)ch, (void *)data };
    if (lcm_eventlog_write_event(g.log, &ev) != 0) { g.error = true; return false; }
    return true;
}

static void publish_reply(void)
{
    if (lcm_publish(g.lcm, g.reply_channel, g.reply, (unsigned)g.reply_len) != 0) {
        fprintf(stderr, PROG ": lcm_publish failed\n");
        g.error = true;
        return;
    }
    g.tx += 1u;
    log_event(g.reply_channel, g.reply, g.reply_len, wall_us());
}

static void reply_ack(uint32_t seq, int32_t code)
{
    navctl_run_control_t a;
    memset(&a, 0, sizeof a);
    a.seq = (int32_t)seq;
    a.t_us = g.t_us;
    a.kind = NAVCTL_RUN_CONTROL_T_ACK;
    a.config_hash = (int64_t)g.hash;
    a.iteration = g.n;
    a.K = (int32_t)g.K;
    a.code = code;
    g.reply_channel = NAVCTL_CH_RUN_PLANT;
    g.reply_len = navctl_run_control_t_encode(g.reply, 0, (int)sizeof g.reply, &a);
}

static void reply_state(uint32_t seq)
{
    navctl_tracker_state_t s;
    s.seq = (int32_t)seq;
    s.t_us = g.t_us;
    s.iteration = g.n;
    s.k = g.k;
    s.y = plant_realism_measure(&g.realism, g.y);
    s.yd = tracking_plant_yd_next((unsigned)g.k);
    g.reply_channel = NAVCTL_CH_TRACK_STATE;
    g.reply_len = navctl_tracker_state_t_encode(g.reply, 0, (int)sizeof g.reply, &s);
}

static void reply_state_m(uint32_t seq)
{
    navctl_tracker_state_m_t s;
    memset(&s, 0, sizeof s);
    s.seq = (int32_t)seq;
    s.t_us = g.t_us;
    s.iteration = g.n;
    s.k = g.k;
    s.m = 2;
    double yd[2];
    mimo2_plant_yd_next((unsigned)g.k, yd);
    for (int i = 0; i < 2; ++i) {
        s.y[i] = g.ym[i];
        s.yd[i] = yd[i];
    }
    g.reply_channel = NAVCTL_CH_TRACK_STATE_M;
    g.reply_len = navctl_tracker_state_m_t_encode(g.reply, 0, (int)sizeof g.reply, &s);
}

static void advance_clock(void)
{
    if (g.first_sample) g.first_sample = false;
    else g.t_us += g.step_us;
}

/* Seq bookkeeping shared by both channels: true if seq is a new request to process. */
static bool new_request(uint32_t seq)
{
    if (g.have_last && seq == g.last_seq) {
        g.duplicates += 1u;
        publish_reply();
        return false;
    }
    if (g.have_last && !((uint32_t)(seq - g.last_seq) != 0u && (uint32_t)(seq - g.last_seq) < 0x80000000u)) {
        g.stale += 1u;
        return false;
    }
    return true;
}

static void commit(uint32_t seq)
{
    if (g.reply_len < 0) {
        fprintf(stderr, PROG ": encoding the reply failed\n");
        g.error = true;
        return;
    }
    g.have_last = true;
    g.last_seq = seq;
    publish_reply();
}

static void on_run(const lcm_recv_buf_t *rb, const char *ch, void *user)
{
    (void)user;
    g.rx += 1u;
    log_event(ch, rb->data, (int)rb->data_size, rb->recv_utime);
    navctl_run_control_t r;
    const int n = navctl_run_control_t_decode(rb->data, 0, (int)rb->data_size, &r);
    if (n < 0 || (uint32_t)n != rb->data_size) { g.malformed += 1u; return; }
    const uint32_t seq = (uint32_t)r.seq;
    if (!new_request(seq)) return;
    switch (r.kind) {
    case NAVCTL_RUN_CONTROL_T_START:
        if ((uint64_t)r.config_hash != g.hash) {
            g.mismatch = true;
            fprintf(stderr, PROG ": configuration mismatch: node hash %016" PRIx64 ", plant hash %016"
                    PRIx64 "; the plant hashed \"%s\". Node and plant must be started with the same "
                    "K, iterations and experiment id. Stopping.\n", (uint64_t)r.config_hash, g.hash, g.text);
        }
        g.started = !g.mismatch;
        reply_ack(seq, g.mismatch ? NAVCTL_RUN_CONTROL_T_CODE_MISMATCH : NAVCTL_RUN_CONTROL_T_CODE_OK);
        break;
    case NAVCTL_RUN_CONTROL_T_BEGIN_ITERATION:
        if (!g.started || r.iteration < 1) { g.unexpected += 1u; return; }
        g.n = r.iteration;
        g.k = 1;
        g.y = plant_realism_y0(&g.realism); /* y[1] = 0 every iteration (or jittered) */
        g.a_off = plant_realism_a_offset(&g.realism);
        mimo2_plant_reset(&g.mp); /* x = 0: y[1] = 0 */
        g.ym[0] = g.ym[1] = 0.0;
        advance_clock();
        if (g.mimo2) reply_state_m(seq);
        else reply_state(seq);
        break;
    case NAVCTL_RUN_CONTROL_T_END_ITERATION:
        if (!g.started) { g.unexpected += 1u; return; }
        reply_ack(seq, NAVCTL_RUN_CONTROL_T_CODE_OK);
        break;
    case NAVCTL_RUN_CONTROL_T_STOP:
        reply_ack(seq, g.mismatch ? NAVCTL_RUN_CONTROL_T_CODE_MISMATCH : NAVCTL_RUN_CONTROL_T_CODE_OK);
        g.stopped = true;
        break;
    default:
        g.unexpected += 1u;
        return;
    }
    commit(seq);
}

static void on_cmd(const lcm_recv_buf_t *rb, const char *ch, void *user)
{
    (void)user;
    g.rx += 1u;
    log_event(ch, rb->data, (int)rb->data_size, rb->recv_utime);
    navctl_tracker_command_t c;
    const int n = navctl_tracker_command_t_decode(rb->data, 0, (int)rb->data_size, &c);
    if (n < 0 || (uint32_t)n != rb->data_size) { g.malformed += 1u; return; }
    const uint32_t seq = (uint32_t)c.seq;
    if (!new_request(seq)) return;
    if (g.mimo2 || !g.started || c.iteration != g.n || c.k != g.k || c.k < 1) { g.unexpected += 1u; return; }
    const double ua = plant_realism_disturb(&g.realism, c.u);
    g.y = tracking_plant_step_a(&g.plant, (unsigned)g.k, g.y, ua, g.a_off);
    g.k += 1;
    advance_clock();
    reply_state(seq);
    commit(seq);
}

static void on_cmd_m(const lcm_recv_buf_t *rb, const char *ch, void *user)
{
    (void)user;
    g.rx += 1u;
    log_event(ch, rb->data, (int)rb->data_size, rb->recv_utime);
    navctl_tracker_command_m_t c;
    const int n = navctl_tracker_command_m_t_decode(rb->data, 0, (int)rb->data_size, &c);
    if (n < 0 || (uint32_t)n != rb->data_size) { g.malformed += 1u; return; }
    const uint32_t seq = (uint32_t)c.seq;
    if (!new_request(seq)) return;
    if (!g.started || c.iteration != g.n || c.k != g.k || c.k < 1 || c.m != 2) { g.unexpected += 1u; return; }
    const double u[2] = { c.u[0], c.u[1] };
    mimo2_plant_step(&g.mp, (unsigned)g.k, u, g.ym);
    g.k += 1;
    advance_clock();
    reply_state_m(seq);
    commit(seq);
}

static int usage(FILE *f, int code)
{
    fprintf(f,
        "usage: " PROG " [options]\n"
        "The SPEC 2.3 tracking plant (C twin) as an LCM process answering navctl-node.\n"
        "  --a-k paper|hou|zero|const:V   plant a(k) (default paper)\n"
        "  --plant paper|script|mimo2|mimo2-book\n"
        "                                 second regime (default paper), or SPEC 6.9's 2 x 2 plant\n"
        "                                 (--form mimo --m 2; the m-channel messages)\n"
        "  --form cfdl|pfdl|ffdl|mimo --L N --Ly N --Lu N --m N --rho-vec a,.. --phi-init a,..\n"
        "  --Phi1 a,.. --phi-max X --q X  the MFAC family's options (hashed as navctl-node does)\n"
        "  --K N --iterations N           hashed with --experiment-id (must match the node's)\n"
        "  --experiment-id ID             (default empty)\n"
        "  --step-us N                    simulated time per step, microseconds (default 1000)\n"
        "  --lcm-url URL                  (default %s)\n"
        "  --log FILE                     the plant's own LCM event log\n"
        "  --timeout-ms N                 node lost after N ms without a request (default 10000)\n"
        "  --start-timeout-ms N           wait this long for the first request (default 30000)\n"
        "  --ready-file FILE              create FILE once subscribed (a launcher waits for it)\n"
        PLANT_REALISM_USAGE
        "  --help, --version\n"
        "exit status: 0 stopped by the node, 2 bad option, 4 node lost, 5 transport error,\n"
        "             6 configuration mismatch\n", NAVCTL_DEFAULT_LCM_URL);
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
    g.url = NAVCTL_DEFAULT_LCM_URL;
    g.experiment_id = "";
    g.first_sample = true;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) return usage(stdout, 0);
        if (strcmp(a, "--version") == 0) { printf(PROG " %s\n", NAVCTL_VERSION_STR); return 0; }
        if (i + 1 >= argc) { fprintf(stderr, PROG ": unknown option or missing value: %s\n", a); return usage(stderr, 2); }
        const char *v = argv[++i];
        long l = 0;
        bool ok = true;
        int realism;
        if (strcmp(a, "--a-k") == 0) ok = tracking_plant_parse_ak(&g.plant, v);
        else if (strcmp(a, "--plant") == 0) ok = plant_family_parse_plant(v, &g.mimo2, &g.mp, &g.plant);
        else if ((l = plant_family_opt(&g.fam, a, v)) != 0) ok = l > 0;
        else if (strcmp(a, "--K") == 0) { ok = parse_long(v, 2, 1000000000L, &l); g.K = l; }
        else if (strcmp(a, "--iterations") == 0) { ok = parse_long(v, 1, 1000000L, &l); g.iterations = l; }
        else if (strcmp(a, "--step-us") == 0) { ok = parse_long(v, 1, 1000000000L, &l); g.step_us = l; }
        else if (strcmp(a, "--timeout-ms") == 0) { ok = parse_long(v, 1, 3600000L, &l); g.timeout_us = (int64_t)l * 1000; }
        else if (strcmp(a, "--start-timeout-ms") == 0) { ok = parse_long(v, 1, 3600000L, &l); g.start_timeout_us = (int64_t)l * 1000; }
        else if (strcmp(a, "--lcm-url") == 0) {
            char provider[16];
            g.url = navctl_lcm_url_resolve(v); /* as lcm_create resolves it ('' -> env -> default) */
            if (!navctl_lcm_url_provider(g.url, provider, sizeof provider)) {
                fprintf(stderr, PROG ": invalid --lcm-url '%s': not PROVIDER://NETWORK with PROVIDER "
                        "udpm, mpudpm, tcpq, memq or file\n", v);
                return 2;
            }
        }
        else if (strcmp(a, "--log") == 0) g.log_path = v;
        else if (strcmp(a, "--experiment-id") == 0) g.experiment_id = v;
        else if (strcmp(a, "--ready-file") == 0) g.ready_file = v;
        else if ((realism = plant_realism_option(&g.realism, a, v)) >= 0) ok = realism == 1;
        else { fprintf(stderr, PROG ": unknown option %s\n", a); return usage(stderr, 2); }
        if (!ok) { fprintf(stderr, PROG ": invalid value for %s: %s\n", a, v); return 2; }
    }
    plant_realism_start(&g.realism);
    int tn = snprintf(g.text, sizeof g.text, "%s;K=%ld;iterations=%ld;experiment=%s",
                      NAVCTL_TRACK_CONFIG_TAG, g.K, g.iterations, g.experiment_id);
    if (tn >= 0 && (size_t)tn < sizeof g.text) tn = plant_family_text(&g.fam, g.mimo2, PROG, g.text, sizeof g.text, tn);
    if (tn == -2) return 2;
    if (g.mimo2 && (g.realism.noise_sigma > 0.0 || g.realism.disturbance_sigma > 0.0 ||
                    g.realism.y0_sigma > 0.0 || g.realism.ak_sigma > 0.0)) {
        fprintf(stderr, PROG ": the realism options apply to the SPEC 2.3 plant only\n");
        return 2;
    }
    if (tn < 0 || (size_t)tn >= sizeof g.text) { fprintf(stderr, PROG ": experiment id too long\n"); return 2; }
    g.hash = fnv1a64(g.text);
    if (!navctl_lcm_url_network_ok(PROG, g.url)) return 5;

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL); /* a closed terminal: as SIGINT (stop, exit 5) */

    int code = 0;
    if (g.log_path != NULL && (g.log = lcm_eventlog_create(g.log_path, "w")) == NULL) {
        fprintf(stderr, PROG ": cannot create %s: %s\n", g.log_path, strerror(errno));
        return 5;
    }
    g.lcm = lcm_create(g.url);
    if (g.lcm == NULL || lcm_subscribe(g.lcm, NAVCTL_CH_RUN_NODE, on_run, NULL) == NULL ||
        lcm_subscribe(g.lcm, NAVCTL_CH_TRACK_CMD, on_cmd, NULL) == NULL ||
        (g.mimo2 && lcm_subscribe(g.lcm, NAVCTL_CH_TRACK_CMD_M, on_cmd_m, NULL) == NULL)) {
        fprintf(stderr, PROG ": LCM set-up failed for %s\n", g.url);
        code = 5;
    }
    if (code == 0 && g.ready_file != NULL) {
        FILE *rf = fopen(g.ready_file, "w");
        if (rf == NULL || fclose(rf) != 0) { fprintf(stderr, PROG ": cannot create %s\n", g.ready_file); code = 5; }
    }
    int64_t last_rx = mono_us();
    while (code == 0 && !g.stopped) {
        const int64_t limit = (g.have_last ? g.timeout_us : g.start_timeout_us);
        const int64_t now = mono_us();
        if (now - last_rx >= limit) {
            fprintf(stderr, PROG ": node lost: no request for %" PRId64 " ms\n", limit / 1000);
            code = 4;
            break;
        }
        if (g_interrupted) { fprintf(stderr, PROG ": interrupted\n"); code = 5; break; }
        const int64_t rem = limit - (now - last_rx);
        struct pollfd pfd = { lcm_get_fileno(g.lcm), POLLIN, 0 };
        const int r = poll(&pfd, 1, (int)((rem + 999) / 1000 > 1000 ? 1000 : (rem + 999) / 1000));
        if (r < 0 && errno == EINTR) continue;
        if (r < 0 || (r > 0 && (pfd.revents & (POLLERR | POLLNVAL)))) { code = 5; break; }
        if (r == 0) continue;
        const uint32_t before = g.rx;
        if (lcm_handle(g.lcm) != 0) { fprintf(stderr, PROG ": lcm_handle failed\n"); code = 5; break; }
        if (g.rx != before) last_rx = mono_us();
        if (g.error) { code = 5; break; }
    }
    if (code == 0 && g.mismatch) code = 6;
    if (g.lcm != NULL) lcm_destroy(g.lcm);
    if (g.log != NULL) {
        if (fflush(g.log->f) != 0 && code == 0) code = 5;
        lcm_eventlog_destroy(g.log);
    }
    fprintf(stderr, PROG ": exit %d rx %" PRIu32 " tx %" PRIu32 " duplicates %" PRIu32 " stale %"
            PRIu32 " unexpected %" PRIu32 " malformed %" PRIu32 "\n", code, g.rx, g.tx,
            g.duplicates, g.stale, g.unexpected, g.malformed);
    return code;
}
