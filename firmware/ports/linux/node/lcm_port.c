/* lcm_port.c - the node's node_transport_t over LCM, one instance per run (see lcm_port.h). */
#include "lcm_port.h"

#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/eventlog.h>
#include <lcm/lcm.h>

#include "channels.h"
#include "lcm_url.h"
#include "lcm_codec.h"

#define TRACK_RING_CAP 64u    /* inputs decoded by one lcm_handle before the loop takes them */
#define STATE_RING_CAP 16u    /* planner / navigation inputs (a planner state is about 6 kB) */
#define TX_BUF_BYTES 2048u    /* larger than every encoded message (checked at encode time) */

struct lcm_port {
    const char *prog;
    lcm_port_mode_t mode;
    lcm_t *lcm;
    lcm_eventlog_t *log;
    /* the receive ring: msgs[i] (a PLAN_STATE points into states[i]) */
    node_msg_t *msgs;
    node_plan_state_t *states;  /* NULL in tracking mode */
    uint32_t head, count, cap;
    bool error;                 /* a log write failed inside the receive handler */
    lcm_port_stats_t stats;
    lcm_codec_scratch_t scratch;
    uint8_t tx[TX_BUF_BYTES];
};

static volatile sig_atomic_t g_interrupted; /* set by the signal handler (process-wide) */

static void on_signal(int sig)
{
    (void)sig;
    g_interrupted = 1;
}

int64_t lcm_port_now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + (int64_t)(ts.tv_nsec / 1000);
}

static int64_t wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + (int64_t)(ts.tv_nsec / 1000);
}

static bool log_event(lcm_port_t *p, const char *channel, const void *data, uint32_t size,
                      int64_t utime)
{
    if (p->log == NULL) return true;
    lcm_eventlog_event_t ev;
    ev.eventnum = 0; /* assigned by lcm_eventlog_write_event */
    ev.timestamp = utime;
    ev.channellen = (int32_t)strlen(channel);
    ev.datalen = (int32_t)size;
    ev.channel = (char *)channel;
    ev.data = (void *)data;
    if (lcm_eventlog_write_event(p->log, &ev) != 0) {
        p->stats.log_errors += 1u;
        return false;
    }
    return true;
}

bool lcm_port_network_ok(const char *prog, const char *url)
{
    /* the URL liblcm will use (an empty one: $LCM_DEFAULT_URL, then LCM's default) */
    return navctl_lcm_url_network_ok(prog, navctl_lcm_url_resolve(url == NULL ? NAVCTL_DEFAULT_LCM_URL : url));
}

/* Logs a received message (a failed write is reported by the next wait) and decodes it into
 * the next slot of the ring (a full ring: counted as dropped). */
static void on_input(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    lcm_port_t *p = user;
    if (!log_event(p, channel, rb->data, rb->data_size, rb->recv_utime)) p->error = true;
    if (p->count >= p->cap) {
        p->stats.rx_dropped += 1u;
        return;
    }
    const uint32_t idx = (p->head + p->count) % p->cap;
    p->count += 1u;
    lcm_codec_decode(channel, rb->data, rb->data_size, &p->msgs[idx],
                     p->states != NULL ? &p->states[idx] : NULL, &p->scratch);
}

/* Subscribes to the plant channels of p->mode; false if one failed. */
static bool subscribe(lcm_port_t *p)
{
    const char *state_ch = p->mode == LCM_PORT_TRACK ? NAVCTL_CH_TRACK_STATE : NAVCTL_CH_PLAN_STATE;
    return lcm_subscribe(p->lcm, NAVCTL_CH_RUN_PLANT, on_input, p) != NULL &&
           lcm_subscribe(p->lcm, state_ch, on_input, p) != NULL &&
           (p->mode != LCM_PORT_TRACK ||
            lcm_subscribe(p->lcm, NAVCTL_CH_TRACK_STATE_M, on_input, p) != NULL) &&
           (p->mode != LCM_PORT_NAV || lcm_subscribe(p->lcm, NAVCTL_CH_NAV_STATE, on_input, p) != NULL);
}

lcm_port_t *lcm_port_open(const char *prog, const char *url, const char *log_path,
                          lcm_port_mode_t mode)
{
    url = navctl_lcm_url_resolve(url == NULL ? NAVCTL_DEFAULT_LCM_URL : url); /* as lcm_create */
    if (!lcm_port_network_ok(prog, url)) return NULL;
    lcm_port_t *p = calloc(1u, sizeof *p);
    const uint32_t cap = mode == LCM_PORT_TRACK ? TRACK_RING_CAP : STATE_RING_CAP;
    if (p != NULL) {
        p->msgs = calloc(cap, sizeof *p->msgs);
        if (mode != LCM_PORT_TRACK) p->states = calloc(cap, sizeof *p->states);
    }
    if (p == NULL || p->msgs == NULL || (mode != LCM_PORT_TRACK && p->states == NULL)) {
        fprintf(stderr, "%s: out of memory for the LCM port\n", prog);
        (void)lcm_port_close(p);
        return NULL;
    }
    p->prog = prog;
    p->mode = mode;
    p->cap = cap;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal; /* no SA_RESTART: poll returns EINTR */
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL); /* a closed terminal: as SIGINT (safe command, exit 5) */
    if (log_path != NULL) {
        p->log = lcm_eventlog_create(log_path, "w");
        if (p->log == NULL) {
            fprintf(stderr, "%s: cannot create the event log %s: %s\n", prog, log_path, strerror(errno));
            (void)lcm_port_close(p);
            return NULL;
        }
    }
    p->lcm = lcm_create(url);
    if (p->lcm == NULL) {
        /* (the navigation mode's message has always been the short one) */
        fprintf(stderr, "%s: lcm_create(%s) failed%s\n", prog, url,
                mode == LCM_PORT_NAV ? "" : " (see LCM's message above)");
        (void)lcm_port_close(p);
        return NULL;
    }
    if (!subscribe(p)) {
        fprintf(stderr, "%s: lcm_subscribe failed\n", prog);
        (void)lcm_port_close(p);
        return NULL;
    }
    return p;
}

/* Publishes and logs the len bytes of p->tx on ch. */
static int publish_tx(lcm_port_t *p, const char *ch, int len)
{
    if (ch == NULL) return 0; /* nothing to put on the wire */
    if (len < 0) {
        fprintf(stderr, "%s: encoding a message failed\n", p->prog);
        return -1;
    }
    if (lcm_publish(p->lcm, ch, p->tx, (unsigned)len) != 0) {
        fprintf(stderr, "%s: lcm_publish on %s failed\n", p->prog, ch);
        return -1;
    }
    if (!log_event(p, ch, p->tx, (uint32_t)len, wall_us())) {
        fprintf(stderr, "%s: writing the event log failed\n", p->prog);
        return -1;
    }
    return 0;
}

static int port_send(void *ctx, const node_msg_t *m)
{
    lcm_port_t *p = ctx;
    if (p == NULL || p->lcm == NULL) return -1;
    int len;
    const char *ch = lcm_codec_encode(m, p->tx, (int)sizeof p->tx, &len);
    return publish_tx(p, ch, len);
}

/* Waits for LCM input until deadline_us and dispatches one message: 1 handled, 2 look again
 * (time-out of one poll, or a signal: the caller checks), 0 deadline, -1 error (reported). */
static int pump(lcm_port_t *p, int64_t deadline_us)
{
    if (p->error) {
        fprintf(stderr, "%s: writing the event log failed\n", p->prog);
        return -1;
    }
    if (g_interrupted) return -1;
    const int64_t now = lcm_port_now_us();
    if (now >= deadline_us) return 0;
    const int64_t rem_us = deadline_us - now;
    const int64_t ms64 = (rem_us + 999) / 1000; /* round up: never wake before the deadline */
    const int ms = ms64 > 60000 ? 60000 : (int)ms64;
    struct pollfd pfd;
    pfd.fd = lcm_get_fileno(p->lcm);
    pfd.events = POLLIN;
    pfd.revents = 0;
    const int r = poll(&pfd, 1, ms);
    if (r < 0) {
        if (errno == EINTR) return 2; /* look again (g_interrupted decides) */
        fprintf(stderr, "%s: poll: %s\n", p->prog, strerror(errno));
        return -1;
    }
    if (r == 0) return 2; /* the caller re-checks the deadline */
    if (pfd.revents & (POLLERR | POLLNVAL)) {
        fprintf(stderr, "%s: the LCM socket reported an error\n", p->prog);
        return -1;
    }
    if (lcm_handle(p->lcm) != 0) {
        fprintf(stderr, "%s: lcm_handle failed\n", p->prog);
        return -1;
    }
    return 1;
}

/* Waits until deadline_us for an input: 1 with *in the oldest one, 0 at the deadline, -1 on an
 * error (reported) or once interrupted. The navigation mode stops on a signal before it hands
 * out inputs already queued; the other modes hand those out first. */
static int port_wait(void *ctx, int64_t deadline_us, node_msg_t *in)
{
    lcm_port_t *p = ctx;
    in->kind = NODE_MSG_NONE;
    if (p == NULL || p->lcm == NULL) return -1;
    for (;;) {
        if (p->error) {
            fprintf(stderr, "%s: writing the event log failed\n", p->prog);
            return -1;
        }
        if (p->mode == LCM_PORT_NAV && g_interrupted) return -1;
        if (p->count > 0u) {
            *in = p->msgs[p->head]; /* a state stays in its slot until the next wait */
            p->head = (p->head + 1u) % p->cap;
            p->count -= 1u;
            return 1;
        }
        const int rc = pump(p, deadline_us);
        if (rc <= 0) return rc;
    }
}

static int64_t port_now(void *ctx)
{
    (void)ctx;
    return lcm_port_now_us();
}

void lcm_port_transport(lcm_port_t *p, node_transport_t *tp)
{
    tp->ctx = p;
    tp->send = port_send;
    tp->wait = port_wait;
    tp->now_us = port_now;
}

bool lcm_port_interrupted(void)
{
    return g_interrupted != 0;
}

int lcm_port_pump_now(void *ctx)
{
    lcm_port_t *p = ctx;
    if (p == NULL || p->lcm == NULL) return -1;
    int n = 0;
    while (p->count < p->cap && !p->error) {
        struct pollfd pfd;
        pfd.fd = lcm_get_fileno(p->lcm);
        pfd.events = POLLIN;
        pfd.revents = 0;
        const int r = poll(&pfd, 1, 0);
        if (r < 0 && errno == EINTR) return n; /* the next wait reports an interruption */
        if (r < 0 || (r > 0 && (pfd.revents & (POLLERR | POLLNVAL)))) {
            fprintf(stderr, "%s: polling the LCM socket failed\n", p->prog);
            return -1;
        }
        if (r == 0) break;
        if (lcm_handle(p->lcm) != 0) {
            fprintf(stderr, "%s: lcm_handle failed\n", p->prog);
            return -1;
        }
        n += 1;
    }
    return n;
}

lcm_port_stats_t lcm_port_stats(const lcm_port_t *p)
{
    const lcm_port_stats_t zero = { 0u, 0u };
    return p != NULL ? p->stats : zero;
}

bool lcm_port_close(lcm_port_t *p)
{
    if (p == NULL) return true;
    bool ok = p->stats.log_errors == 0u;
    if (p->lcm != NULL) lcm_destroy(p->lcm);
    if (p->log != NULL) {
        if (fflush(p->log->f) != 0) ok = false;
        lcm_eventlog_destroy(p->log);
    }
    free(p->states);
    free(p->msgs);
    free(p);
    return ok;
}
