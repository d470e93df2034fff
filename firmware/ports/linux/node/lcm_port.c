/* lcm_port.c - node_transport_t over LCM (see lcm_port.h). */
#include "lcm_port.h"

#include <errno.h>
#include <limits.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/eventlog.h>
#include <lcm/lcm.h>

#include "channels.h"
#include "navctl_node_status_t.h"
#include "navctl_run_control_t.h"
#include "navctl_tracker_command_t.h"
#include "navctl_tracker_state_t.h"

#define RING_CAP 64u          /* inputs decoded by one lcm_handle before the loop takes them */
#define TX_BUF_BYTES 512u     /* larger than every encoded message (checked at encode time) */

static struct {
    const char *prog;
    lcm_t *lcm;
    lcm_eventlog_t *log;
    node_msg_t ring[RING_CAP];
    uint32_t head, count;
    bool error;                /* a log write failed inside the receive handler */
    lcm_port_stats_t stats;
} g_port;

static uint8_t g_tx[TX_BUF_BYTES];
static volatile sig_atomic_t g_interrupted;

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

static bool log_event(const char *channel, const void *data, uint32_t size, int64_t utime)
{
    if (g_port.log == NULL) return true;
    lcm_eventlog_event_t ev;
    ev.eventnum = 0; /* assigned by lcm_eventlog_write_event */
    ev.timestamp = utime;
    ev.channellen = (int32_t)strlen(channel);
    ev.datalen = (int32_t)size;
    ev.channel = (char *)channel;
    ev.data = (void *)data;
    if (lcm_eventlog_write_event(g_port.log, &ev) != 0) {
        g_port.stats.log_errors += 1u;
        return false;
    }
    return true;
}

bool lcm_port_network_ok(const char *prog, const char *url)
{
    if (url == NULL) url = NAVCTL_DEFAULT_LCM_URL;
    if (strncmp(url, "udpm", 4) != 0) return true;
    const char *allow = getenv("NAVCTL_ALLOW_NETWORK");
    if (allow != NULL && strcmp(allow, "1") == 0) return true;
    FILE *f = fopen("/proc/self/net/dev", "r");
    if (f == NULL) {
        fprintf(stderr, "%s: cannot read /proc/self/net/dev to check the network namespace\n", prog);
        return false;
    }
    char line[512];
    bool ok = true;
    int n = 0;
    while (fgets(line, sizeof line, f) != NULL) {
        if (++n <= 2) continue; /* two header lines */
        char *colon = strchr(line, ':');
        if (colon == NULL) continue;
        *colon = '\0';
        char *name = line;
        while (*name == ' ') ++name;
        if (strcmp(name, "lo") != 0) {
            fprintf(stderr, "%s: refusing LCM udpm: this network namespace has interface %s "
                    "besides lo, and multicast must not leave the machine. Run through "
                    "`python -m sil ...` (a private namespace), or set NAVCTL_ALLOW_NETWORK=1 on "
                    "a network meant for it.\n", prog, name);
            ok = false;
            break;
        }
    }
    fclose(f);
    return ok;
}

static void push_input(const node_msg_t *m)
{
    if (g_port.count >= RING_CAP) {
        g_port.stats.rx_dropped += 1u;
        return;
    }
    g_port.ring[(g_port.head + g_port.count) % RING_CAP] = *m;
    g_port.count += 1u;
}

static void on_run(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    (void)user;
    if (!log_event(channel, rb->data, rb->data_size, rb->recv_utime)) g_port.error = true;
    navctl_run_control_t r;
    node_msg_t m;
    m.kind = NODE_MSG_MALFORMED;
    const int n = navctl_run_control_t_decode(rb->data, 0, (int)rb->data_size, &r);
    if (n >= 0 && (uint32_t)n == rb->data_size && r.kind >= NODE_RUN_START && r.kind <= NODE_RUN_STOP) {
        m.kind = NODE_MSG_RUN;
        m.u.run.seq = (uint32_t)r.seq;
        m.u.run.t_us = r.t_us;
        m.u.run.kind = (node_run_kind_t)r.kind;
        m.u.run.config_hash = (uint64_t)r.config_hash;
        m.u.run.iteration = (uint32_t)r.iteration;
        m.u.run.K = (uint32_t)r.K;
        m.u.run.code = r.code;
        m.u.run.mse = (navctl_real_t)r.mse;
        m.u.run.max_abs_e = (navctl_real_t)r.max_abs_e;
    }
    push_input(&m);
}

static void on_state(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    (void)user;
    if (!log_event(channel, rb->data, rb->data_size, rb->recv_utime)) g_port.error = true;
    navctl_tracker_state_t s;
    node_msg_t m;
    m.kind = NODE_MSG_MALFORMED;
    const int n = navctl_tracker_state_t_decode(rb->data, 0, (int)rb->data_size, &s);
    if (n >= 0 && (uint32_t)n == rb->data_size && s.iteration >= 0 && s.k >= 0) {
        m.kind = NODE_MSG_TRACK_STATE;
        m.u.state.seq = (uint32_t)s.seq;
        m.u.state.t_us = s.t_us;
        m.u.state.iteration = (uint32_t)s.iteration;
        m.u.state.k = (uint32_t)s.k;
        m.u.state.y = (navctl_real_t)s.y;
        m.u.state.yd = (navctl_real_t)s.yd;
    }
    push_input(&m);
}

bool lcm_port_open(const char *prog, const char *url, const char *log_path)
{
    g_port.prog = prog;
    if (url == NULL) url = NAVCTL_DEFAULT_LCM_URL;
    if (!lcm_port_network_ok(prog, url)) return false;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal; /* no SA_RESTART: poll returns EINTR */
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    if (log_path != NULL) {
        g_port.log = lcm_eventlog_create(log_path, "w");
        if (g_port.log == NULL) {
            fprintf(stderr, "%s: cannot create the event log %s: %s\n", prog, log_path, strerror(errno));
            return false;
        }
    }
    g_port.lcm = lcm_create(url);
    if (g_port.lcm == NULL) {
        fprintf(stderr, "%s: lcm_create(%s) failed (see LCM's message above)\n", prog, url);
        lcm_port_close();
        return false;
    }
    if (lcm_subscribe(g_port.lcm, NAVCTL_CH_RUN_PLANT, on_run, NULL) == NULL ||
        lcm_subscribe(g_port.lcm, NAVCTL_CH_TRACK_STATE, on_state, NULL) == NULL) {
        fprintf(stderr, "%s: lcm_subscribe failed\n", prog);
        lcm_port_close();
        return false;
    }
    return true;
}

/* Encodes m into g_tx; returns the channel (NULL if m has no wire form) and *len. */
static const char *encode(const node_msg_t *m, int *len)
{
    *len = -1;
    switch (m->kind) {
    case NODE_MSG_RUN: {
        navctl_run_control_t r;
        r.seq = (int32_t)m->u.run.seq;
        r.t_us = m->u.run.t_us;
        r.kind = (int8_t)m->u.run.kind;
        r.config_hash = (int64_t)m->u.run.config_hash;
        r.iteration = (int32_t)m->u.run.iteration;
        r.K = (int32_t)m->u.run.K;
        r.code = m->u.run.code;
        r.mse = (double)m->u.run.mse;
        r.max_abs_e = (double)m->u.run.max_abs_e;
        *len = navctl_run_control_t_encode(g_tx, 0, (int)sizeof g_tx, &r);
        return NAVCTL_CH_RUN_NODE;
    }
    case NODE_MSG_TRACK_CMD: {
        navctl_tracker_command_t c;
        c.seq = (int32_t)m->u.cmd.seq;
        c.t_us = m->u.cmd.t_us;
        c.iteration = (int32_t)m->u.cmd.iteration;
        c.k = (int32_t)m->u.cmd.k;
        c.u = (double)m->u.cmd.u;
        c.status = (int8_t)m->u.cmd.status;
        *len = navctl_tracker_command_t_encode(g_tx, 0, (int)sizeof g_tx, &c);
        return NAVCTL_CH_TRACK_CMD;
    }
    case NODE_MSG_STATUS: {
        const node_status_msg_t *s = &m->u.status;
        navctl_node_status_t st;
        st.seq = (int32_t)s->seq;
        st.t_us = s->t_us;
        st.state = (int8_t)s->phase;
        st.iteration = (int32_t)s->iteration;
        st.k = (int32_t)s->k;
        st.exit_code = s->exit_code;
        st.rx = (int32_t)s->counters.rx;
        st.tx = (int32_t)s->counters.tx;
        st.resends = (int32_t)s->counters.resends;
        st.duplicates = (int32_t)s->counters.duplicates;
        st.stale = (int32_t)s->counters.stale;
        st.unexpected = (int32_t)s->counters.unexpected;
        st.malformed = (int32_t)s->counters.malformed;
        st.timeouts = (int32_t)s->counters.timeouts;
        *len = navctl_node_status_t_encode(g_tx, 0, (int)sizeof g_tx, &st);
        return NAVCTL_CH_NODE_STATUS;
    }
    default:
        return NULL;
    }
}

static int port_send(void *ctx, const node_msg_t *m)
{
    (void)ctx;
    if (g_port.lcm == NULL) return -1;
    int len;
    const char *ch = encode(m, &len);
    if (ch == NULL) return 0; /* nothing to put on the wire */
    if (len < 0) {
        fprintf(stderr, "%s: encoding a message failed\n", g_port.prog);
        return -1;
    }
    if (lcm_publish(g_port.lcm, ch, g_tx, (unsigned)len) != 0) {
        fprintf(stderr, "%s: lcm_publish on %s failed\n", g_port.prog, ch);
        return -1;
    }
    if (!log_event(ch, g_tx, (uint32_t)len, wall_us())) {
        fprintf(stderr, "%s: writing the event log failed\n", g_port.prog);
        return -1;
    }
    return 0;
}

static int port_wait(void *ctx, int64_t deadline_us, node_msg_t *in)
{
    (void)ctx;
    in->kind = NODE_MSG_NONE;
    for (;;) {
        if (g_port.error) {
            fprintf(stderr, "%s: writing the event log failed\n", g_port.prog);
            return -1;
        }
        if (g_port.count > 0u) {
            *in = g_port.ring[g_port.head];
            g_port.head = (g_port.head + 1u) % RING_CAP;
            g_port.count -= 1u;
            return 1;
        }
        if (g_interrupted) return -1;
        const int64_t now = lcm_port_now_us();
        if (now >= deadline_us) return 0;
        const int64_t rem_us = deadline_us - now;
        const int64_t ms64 = (rem_us + 999) / 1000; /* round up: never wake before the deadline */
        const int ms = ms64 > 60000 ? 60000 : (int)ms64;
        struct pollfd pfd;
        pfd.fd = lcm_get_fileno(g_port.lcm);
        pfd.events = POLLIN;
        pfd.revents = 0;
        const int r = poll(&pfd, 1, ms);
        if (r < 0) {
            if (errno == EINTR) continue;
            fprintf(stderr, "%s: poll: %s\n", g_port.prog, strerror(errno));
            return -1;
        }
        if (r == 0) continue;
        if (pfd.revents & (POLLERR | POLLNVAL)) {
            fprintf(stderr, "%s: the LCM socket reported an error\n", g_port.prog);
            return -1;
        }
        if (lcm_handle(g_port.lcm) != 0) {
            fprintf(stderr, "%s: lcm_handle failed\n", g_port.prog);
            return -1;
        }
    }
}

static int64_t port_now(void *ctx)
{
    (void)ctx;
    return lcm_port_now_us();
}

void lcm_port_transport(node_transport_t *tp)
{
    tp->ctx = NULL;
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
    (void)ctx;
    if (g_port.lcm == NULL) return -1;
    int n = 0;
    while (g_port.count < RING_CAP && !g_port.error) {
        struct pollfd pfd;
        pfd.fd = lcm_get_fileno(g_port.lcm);
        pfd.events = POLLIN;
        pfd.revents = 0;
        const int r = poll(&pfd, 1, 0);
        if (r < 0 && errno == EINTR) return n; /* the next wait reports an interruption */
        if (r < 0 || (r > 0 && (pfd.revents & (POLLERR | POLLNVAL)))) {
            fprintf(stderr, "%s: polling the LCM socket failed\n", g_port.prog);
            return -1;
        }
        if (r == 0) break;
        if (lcm_handle(g_port.lcm) != 0) {
            fprintf(stderr, "%s: lcm_handle failed\n", g_port.prog);
            return -1;
        }
        n += 1;
    }
    return n;
}

lcm_port_stats_t lcm_port_stats(void)
{
    return g_port.stats;
}

bool lcm_port_close(void)
{
    bool ok = g_port.stats.log_errors == 0u;
    if (g_port.lcm != NULL) {
        lcm_destroy(g_port.lcm);
        g_port.lcm = NULL;
    }
    if (g_port.log != NULL) {
        if (fflush(g_port.log->f) != 0) ok = false;
        lcm_eventlog_destroy(g_port.log);
        g_port.log = NULL;
    }
    return ok;
}
