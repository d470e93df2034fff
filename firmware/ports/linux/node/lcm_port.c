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
#include "lcm_url.h"
#include "navctl_nav_command_t.h"
#include "navctl_nav_lap_t.h"
#include "navctl_nav_state_t.h"
#include "navctl_node_status_t.h"
#include "navctl_planner_command_t.h"
#include "navctl_planner_result_t.h"
#include "navctl_planner_state_t.h"
#include "navctl_run_control_t.h"
#include "navctl_tracker_command_t.h"
#include "navctl_tracker_state_t.h"

#define RING_CAP 64u          /* inputs decoded by one lcm_handle before the loop takes them */
#define PLAN_RING_CAP 16u     /* planner inputs (a state is about 6 kB) */
#define NAV_RING_CAP 16u      /* navigation inputs (each holds a planner input) */
#define TX_BUF_BYTES 2048u    /* larger than every encoded message (checked at encode time) */

typedef enum { PORT_TRACK, PORT_PLAN, PORT_NAV } port_mode_t;

/* Bookkeeping of one receive ring (the slots live beside it). */
typedef struct {
    uint32_t head, count, cap;
} ring_t;

static struct {
    const char *prog;
    lcm_t *lcm;
    lcm_eventlog_t *log;
    port_mode_t mode;          /* which ring the inputs go to */
    node_msg_t ring[RING_CAP];
    ring_t rx;
    node_plan_in_t plan_ring[PLAN_RING_CAP];
    ring_t plan_rx;
    node_plan_in_t plan_in;    /* the input handed out by the last plan wait */
    node_nav_in_t nav_ring[NAV_RING_CAP];
    ring_t nav_rx;
    node_nav_in_t nav_in;      /* the input handed out by the last navigation wait */
    bool error;                /* a log write failed inside the receive handler */
    lcm_port_stats_t stats;
} g_port = {
    .rx = { 0u, 0u, RING_CAP },
    .plan_rx = { 0u, 0u, PLAN_RING_CAP },
    .nav_rx = { 0u, 0u, NAV_RING_CAP },
};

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
    /* the URL liblcm will use (an empty one: $LCM_DEFAULT_URL, then LCM's default) */
    return navctl_lcm_url_network_ok(prog, navctl_lcm_url_resolve(url == NULL ? NAVCTL_DEFAULT_LCM_URL : url));
}

/* Reserves the next slot of r: true and *idx set, else false (full: counted as dropped). */
static bool ring_put(ring_t *r, uint32_t *idx)
{
    if (r->count >= r->cap) {
        g_port.stats.rx_dropped += 1u;
        return false;
    }
    *idx = (r->head + r->count) % r->cap;
    r->count += 1u;
    return true;
}

/* Takes the oldest slot of r: true and *idx set, else false (empty). */
static bool ring_take(ring_t *r, uint32_t *idx)
{
    if (r->count == 0u) return false;
    *idx = r->head;
    r->head = (r->head + 1u) % r->cap;
    r->count -= 1u;
    return true;
}

static void push_input(const node_msg_t *m)
{
    uint32_t idx;
    if (ring_put(&g_port.rx, &idx)) g_port.ring[idx] = *m;
}

/* Logs a received message (a failed write is reported by the next wait). */
static void log_rx(const lcm_recv_buf_t *rb, const char *channel)
{
    if (!log_event(channel, rb->data, rb->data_size, rb->recv_utime)) g_port.error = true;
}

/* Decodes a run_control_t of exactly its size into *out; false if malformed. */
static bool decode_run(const lcm_recv_buf_t *rb, node_run_msg_t *out)
{
    navctl_run_control_t r;
    const int n = navctl_run_control_t_decode(rb->data, 0, (int)rb->data_size, &r);
    if (!(n >= 0 && (uint32_t)n == rb->data_size && r.kind >= NODE_RUN_START && r.kind <= NODE_RUN_STOP))
        return false;
    out->seq = (uint32_t)r.seq;
    out->t_us = r.t_us;
    out->kind = (node_run_kind_t)r.kind;
    out->config_hash = (uint64_t)r.config_hash;
    out->iteration = (uint32_t)r.iteration;
    out->K = (uint32_t)r.K;
    out->code = r.code;
    out->mse = (navctl_real_t)r.mse;
    out->max_abs_e = (navctl_real_t)r.max_abs_e;
    return true;
}

static navctl_planner_state_t g_rx_state; /* decode buffer (6 kB: off the stack) */

/* Decodes a planner_state_t of exactly its size into *d; false if malformed (*d untouched). */
static bool decode_plan_state(const lcm_recv_buf_t *rb, node_plan_state_t *d)
{
    navctl_planner_state_t *s = &g_rx_state;
    const int n = navctl_planner_state_t_decode(rb->data, 0, (int)rb->data_size, s);
    if (!(n >= 0 && (uint32_t)n == rb->data_size && s->j >= 0 && s->n_sources >= 0 &&
          (s->dim == 2 || s->dim == 3) && (s->collision == 0 || s->collision == 1)))
        return false;
    d->seq = (uint32_t)s->seq;
    d->t_us = s->t_us;
    d->j = (uint32_t)s->j;
    d->dim = s->dim;
    for (int i = 0; i < 3; i++) d->position[i] = (navctl_real_t)s->position[i];
    d->clearance = (navctl_real_t)s->clearance;
    d->goal_clearance = (navctl_real_t)s->goal_clearance;
    d->collision = s->collision != 0;
    d->n_sources = (uint32_t)s->n_sources;
    const uint32_t rows = d->n_sources < APF_SOURCE_CAPACITY ? d->n_sources : APF_SOURCE_CAPACITY;
    for (uint32_t k = 0u; k < rows; k++) {
        for (int i = 0; i < 3; i++) d->sources[k][i] = (navctl_real_t)s->sources[k][i];
    }
    return true;
}

static void on_run(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    (void)user;
    log_rx(rb, channel);
    node_msg_t m;
    m.kind = decode_run(rb, &m.u.run) ? NODE_MSG_RUN : NODE_MSG_MALFORMED;
    push_input(&m);
}

static void on_state(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    (void)user;
    log_rx(rb, channel);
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

/* ---------------------------------------------------------------- planner mode inputs */

/* The next free slot of the planner ring, or NULL (then counted as dropped). */
static node_plan_in_t *plan_slot(void)
{
    uint32_t idx;
    return ring_put(&g_port.plan_rx, &idx) ? &g_port.plan_ring[idx] : NULL;
}

static void on_plan_run(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    (void)user;
    log_rx(rb, channel);
    node_plan_in_t *m = plan_slot();
    if (m == NULL) return;
    m->kind = decode_run(rb, &m->u.run) ? NODE_PLAN_MSG_RUN : NODE_PLAN_MSG_MALFORMED;
}

static void on_plan_state(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    (void)user;
    log_rx(rb, channel);
    node_plan_in_t *m = plan_slot();
    if (m == NULL) return;
    m->kind = decode_plan_state(rb, &m->u.state) ? NODE_PLAN_MSG_STATE : NODE_PLAN_MSG_MALFORMED;
}

/* ---------------------------------------------------------------- navigation mode inputs */

/* The next free slot of the navigation ring, or NULL (then counted as dropped). */
static node_nav_in_t *nav_slot(void)
{
    uint32_t idx;
    return ring_put(&g_port.nav_rx, &idx) ? &g_port.nav_ring[idx] : NULL;
}

static void on_nav_run(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    (void)user;
    log_rx(rb, channel);
    node_nav_in_t *m = nav_slot();
    if (m == NULL) return;
    m->kind = NODE_NAV_MSG_MALFORMED;
    if (!decode_run(rb, &m->plan.u.run)) return;
    m->plan.kind = NODE_PLAN_MSG_RUN;
    m->kind = NODE_NAV_MSG_PLAN;
}

static void on_nav_plan_state(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    (void)user;
    log_rx(rb, channel);
    node_nav_in_t *m = nav_slot();
    if (m == NULL) return;
    m->kind = NODE_NAV_MSG_MALFORMED;
    if (!decode_plan_state(rb, &m->plan.u.state)) return;
    m->plan.kind = NODE_PLAN_MSG_STATE;
    m->kind = NODE_NAV_MSG_PLAN;
}

static void on_nav_state(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    (void)user;
    log_rx(rb, channel);
    node_nav_in_t *m = nav_slot();
    if (m == NULL) return;
    navctl_nav_state_t s;
    m->kind = NODE_NAV_MSG_MALFORMED;
    const int n = navctl_nav_state_t_decode(rb->data, 0, (int)rb->data_size, &s);
    if (!(n >= 0 && (uint32_t)n == rb->data_size && s.lap >= 0 && s.k >= 0 &&
          (s.collision == 0 || s.collision == 1)))
        return;
    node_nav_state_t *d = &m->nav;
    d->seq = (uint32_t)s.seq;
    d->t_us = s.t_us;
    d->lap = (uint32_t)s.lap;
    d->k = (uint32_t)s.k;
    d->position[0] = (navctl_real_t)s.position[0];
    d->position[1] = (navctl_real_t)s.position[1];
    d->clearance = (navctl_real_t)s.clearance;
    d->collision = s.collision != 0;
    m->kind = NODE_NAV_MSG_STATE;
}

/* Subscribes to the plant channels of g_port.mode; false if one failed. */
static bool subscribe(void)
{
    lcm_t *l = g_port.lcm;
    switch (g_port.mode) {
    case PORT_PLAN:
        return lcm_subscribe(l, NAVCTL_CH_RUN_PLANT, on_plan_run, NULL) != NULL &&
               lcm_subscribe(l, NAVCTL_CH_PLAN_STATE, on_plan_state, NULL) != NULL;
    case PORT_NAV:
        return lcm_subscribe(l, NAVCTL_CH_RUN_PLANT, on_nav_run, NULL) != NULL &&
               lcm_subscribe(l, NAVCTL_CH_PLAN_STATE, on_nav_plan_state, NULL) != NULL &&
               lcm_subscribe(l, NAVCTL_CH_NAV_STATE, on_nav_state, NULL) != NULL;
    default:
        return lcm_subscribe(l, NAVCTL_CH_RUN_PLANT, on_run, NULL) != NULL &&
               lcm_subscribe(l, NAVCTL_CH_TRACK_STATE, on_state, NULL) != NULL;
    }
}

static bool port_open(const char *prog, const char *url, const char *log_path, port_mode_t mode)
{
    g_port.prog = prog;
    g_port.mode = mode;
    url = navctl_lcm_url_resolve(url == NULL ? NAVCTL_DEFAULT_LCM_URL : url); /* as lcm_create */
    if (!lcm_port_network_ok(prog, url)) return false;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal; /* no SA_RESTART: poll returns EINTR */
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL); /* a closed terminal: as SIGINT (safe command, exit 5) */
    if (log_path != NULL) {
        g_port.log = lcm_eventlog_create(log_path, "w");
        if (g_port.log == NULL) {
            fprintf(stderr, "%s: cannot create the event log %s: %s\n", prog, log_path, strerror(errno));
            return false;
        }
    }
    g_port.lcm = lcm_create(url);
    if (g_port.lcm == NULL) {
        /* (the navigation mode's message has always been the short one) */
        fprintf(stderr, "%s: lcm_create(%s) failed%s\n", prog, url,
                mode == PORT_NAV ? "" : " (see LCM's message above)");
        lcm_port_close();
        return false;
    }
    if (!subscribe()) {
        fprintf(stderr, "%s: lcm_subscribe failed\n", prog);
        lcm_port_close();
        return false;
    }
    return true;
}

bool lcm_port_open(const char *prog, const char *url, const char *log_path)
{
    return port_open(prog, url, log_path, PORT_TRACK);
}

bool lcm_port_open_plan(const char *prog, const char *url, const char *log_path)
{
    return port_open(prog, url, log_path, PORT_PLAN);
}

bool lcm_port_open_nav(const char *prog, const char *url, const char *log_path)
{
    return port_open(prog, url, log_path, PORT_NAV);
}

static int encode_run(const node_run_msg_t *m)
{
    navctl_run_control_t r;
    r.seq = (int32_t)m->seq;
    r.t_us = m->t_us;
    r.kind = (int8_t)m->kind;
    r.config_hash = (int64_t)m->config_hash;
    r.iteration = (int32_t)m->iteration;
    r.K = (int32_t)m->K;
    r.code = m->code;
    r.mse = (double)m->mse;
    r.max_abs_e = (double)m->max_abs_e;
    return navctl_run_control_t_encode(g_tx, 0, (int)sizeof g_tx, &r);
}

static int encode_status(const node_status_msg_t *s)
{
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
    return navctl_node_status_t_encode(g_tx, 0, (int)sizeof g_tx, &st);
}

/* Encodes m into g_tx; returns the channel (NULL if m has no wire form) and *len. */
static const char *encode(const node_msg_t *m, int *len)
{
    *len = -1;
    switch (m->kind) {
    case NODE_MSG_RUN:
        *len = encode_run(&m->u.run);
        return NAVCTL_CH_RUN_NODE;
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
    case NODE_MSG_STATUS:
        *len = encode_status(&m->u.status);
        return NAVCTL_CH_NODE_STATUS;
    default:
        return NULL;
    }
}

static int32_t clamp_i32(long v)
{
    return v > INT32_MAX ? INT32_MAX : (v < INT32_MIN ? INT32_MIN : (int32_t)v);
}

static int encode_result(const node_plan_result_t *r)
{
    navctl_planner_result_t o;
    memset(&o, 0, sizeof o);
    o.seq = (int32_t)r->seq;
    o.t_us = r->t_us;
    o.exit_code = r->exit_code;
    o.status = (int8_t)(r->finished ? (int8_t)r->status : NAVCTL_PLANNER_RESULT_T_PLAN_UNFINISHED);
    o.planner_error = (int32_t)r->planner_error;
    o.iterations = clamp_i32(r->metrics.iterations);
    o.n_points = clamp_i32((long)r->metrics.n_points);
    o.length = (double)r->metrics.length;
    o.min_dist = (double)r->metrics.min_clear;
    o.turn_deg = (double)r->turn_deg;
    o.turns = clamp_i32(r->metrics.turns);
    for (int i = 0; i < 5; i++) o.turns_by_deg[i] = clamp_i32(r->metrics.turns_fixed[i]);
    o.Q = (double)r->metrics.Q;
    o.n_vt = clamp_i32(r->metrics.n_vt);
    const size_t nst = r->metrics.n_vt_stored < 256u ? r->metrics.n_vt_stored : 256u;
    o.n_vt_stored = (int32_t)nst;
    for (size_t i = 0; i < nst; i++) o.vt_steps[i] = clamp_i32(r->vt_steps[i]);
    o.collisions = (int32_t)r->collisions;
    o.first_collision_j = clamp_i32(r->first_collision_j);
    return navctl_planner_result_t_encode(g_tx, 0, (int)sizeof g_tx, &o);
}

/* Encodes a planner-mode output m into g_tx (as encode). */
static const char *encode_plan(const node_plan_msg_t *m, int *len)
{
    *len = -1;
    switch (m->kind) {
    case NODE_PLAN_MSG_RUN:
        *len = encode_run(&m->u.run);
        return NAVCTL_CH_RUN_NODE;
    case NODE_PLAN_MSG_CMD: {
        const node_plan_cmd_t *c = &m->u.cmd;
        navctl_planner_command_t o;
        o.seq = (int32_t)c->seq;
        o.t_us = c->t_us;
        o.j = (int32_t)c->j;
        o.dim = (int8_t)c->dim;
        for (int i = 0; i < 3; i++) {
            o.next[i] = (double)c->next[i];
            o.vt[i] = (double)c->vt[i];
        }
        o.status = (int8_t)c->status;
        o.vt_active = c->vt_active ? 1 : 0;
        o.vt_created = c->vt_created ? 1 : 0;
        *len = navctl_planner_command_t_encode(g_tx, 0, (int)sizeof g_tx, &o);
        return NAVCTL_CH_PLAN_CMD;
    }
    case NODE_PLAN_MSG_STATUS:
        *len = encode_status(&m->u.status);
        return NAVCTL_CH_NODE_STATUS;
    case NODE_PLAN_MSG_RESULT:
        *len = encode_result(&m->u.result);
        return NAVCTL_CH_PLAN_RESULT;
    default:
        return NULL;
    }
}

/* Encodes a navigation-mode output m into g_tx (as encode). */
static const char *encode_nav(const node_nav_msg_t *m, int *len)
{
    *len = -1;
    switch (m->kind) {
    case NODE_NAV_MSG_PLAN:
        return encode_plan(&m->u.plan, len);
    case NODE_NAV_MSG_RUN:
        *len = encode_run(&m->u.run);
        return NAVCTL_CH_RUN_NODE;
    case NODE_NAV_MSG_CMD: {
        const node_nav_cmd_t *c = &m->u.cmd;
        navctl_nav_command_t o;
        o.seq = (int32_t)c->seq;
        o.t_us = c->t_us;
        o.lap = (int32_t)c->lap;
        o.k = (int32_t)c->k;
        for (int i = 0; i < 2; i++) {
            o.u[i] = (double)c->u[i];
            o.setpoint[i] = (double)c->setpoint[i];
            o.ref[i] = (double)c->ref[i];
        }
        o.status = (int8_t)c->status;
        o.saturated = (int8_t)c->saturated;
        *len = navctl_nav_command_t_encode(g_tx, 0, (int)sizeof g_tx, &o);
        return NAVCTL_CH_NAV_CMD;
    }
    case NODE_NAV_MSG_LAP: {
        const node_nav_lap_t *l = &m->u.lap;
        navctl_nav_lap_t o;
        o.seq = (int32_t)l->seq;
        o.t_us = l->t_us;
        o.lap = (int32_t)l->lap;
        o.K = (int32_t)l->K;
        o.steps = (int32_t)l->steps;
        o.status = (int8_t)l->status;
        for (int i = 0; i < 2; i++) {
            o.mse[i] = (double)l->mse[i];
            o.max_abs_e[i] = (double)l->max_abs_e[i];
        }
        o.min_clearance = (double)l->min_clearance;
        o.saturated_steps = (int32_t)l->saturated_steps;
        *len = navctl_nav_lap_t_encode(g_tx, 0, (int)sizeof g_tx, &o);
        return NAVCTL_CH_NAV_LAP;
    }
    case NODE_NAV_MSG_STATUS:
        *len = encode_status(&m->u.status);
        return NAVCTL_CH_NODE_STATUS;
    default:
        return NULL;
    }
}

/* Publishes and logs the len bytes of g_tx on ch. */
static int publish_tx(const char *ch, int len)
{
    if (ch == NULL) return 0; /* nothing to put on the wire */
    if (len < 0) {
        fprintf(stderr, "%s: encoding a message failed\n", g_port.prog);
        return -1;
    }
    if (g_port.lcm == NULL) return -1;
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

static int port_send(void *ctx, const node_msg_t *m)
{
    (void)ctx;
    if (g_port.lcm == NULL) return -1;
    int len;
    const char *ch = encode(m, &len);
    return publish_tx(ch, len);
}

static int port_plan_send(void *ctx, const node_plan_msg_t *m)
{
    (void)ctx;
    if (g_port.lcm == NULL) return -1;
    int len;
    const char *ch = encode_plan(m, &len);
    return publish_tx(ch, len);
}

static int port_nav_send(void *ctx, const node_nav_msg_t *m)
{
    (void)ctx;
    if (g_port.lcm == NULL) return -1;
    int len;
    const char *ch = encode_nav(m, &len);
    return publish_tx(ch, len);
}

/* Waits for LCM input until deadline_us and dispatches one message: 1 handled, 0 deadline
 * (or interrupted by a signal: the caller checks), -1 error (reported). */
static int pump(int64_t deadline_us)
{
    if (g_port.error) {
        fprintf(stderr, "%s: writing the event log failed\n", g_port.prog);
        return -1;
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
        if (errno == EINTR) return 2; /* look again (g_interrupted decides) */
        fprintf(stderr, "%s: poll: %s\n", g_port.prog, strerror(errno));
        return -1;
    }
    if (r == 0) return 2; /* the caller re-checks the deadline */
    if (pfd.revents & (POLLERR | POLLNVAL)) {
        fprintf(stderr, "%s: the LCM socket reported an error\n", g_port.prog);
        return -1;
    }
    if (lcm_handle(g_port.lcm) != 0) {
        fprintf(stderr, "%s: lcm_handle failed\n", g_port.prog);
        return -1;
    }
    return 1;
}

/* Waits until deadline_us for an input on r: 1 with *idx its slot, 0 at the deadline, -1 on
 * an error (reported) or once interrupted. The navigation mode stops on a signal before it
 * hands out inputs already queued; the other modes hand those out first. */
static int wait_slot(ring_t *r, int64_t deadline_us, uint32_t *idx)
{
    for (;;) {
        if (g_port.error) {
            fprintf(stderr, "%s: writing the event log failed\n", g_port.prog);
            return -1;
        }
        if (g_port.mode == PORT_NAV && g_interrupted) return -1;
        if (ring_take(r, idx)) return 1;
        const int rc = pump(deadline_us);
        if (rc <= 0) return rc;
    }
}

static int port_wait(void *ctx, int64_t deadline_us, node_msg_t *in)
{
    (void)ctx;
    in->kind = NODE_MSG_NONE;
    uint32_t idx;
    const int r = wait_slot(&g_port.rx, deadline_us, &idx);
    if (r == 1) *in = g_port.ring[idx];
    return r;
}

static int port_plan_wait(void *ctx, int64_t deadline_us, const node_plan_in_t **in)
{
    (void)ctx;
    *in = NULL;
    uint32_t idx;
    const int r = wait_slot(&g_port.plan_rx, deadline_us, &idx);
    if (r == 1) {
        g_port.plan_in = g_port.plan_ring[idx];
        *in = &g_port.plan_in;
    }
    return r;
}

static int port_nav_wait(void *ctx, int64_t deadline_us, const node_nav_in_t **in)
{
    (void)ctx;
    *in = NULL;
    uint32_t idx;
    const int r = wait_slot(&g_port.nav_rx, deadline_us, &idx);
    if (r == 1) {
        g_port.nav_in = g_port.nav_ring[idx];
        *in = &g_port.nav_in;
    }
    return r;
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

void lcm_port_plan_transport(node_plan_transport_t *tp)
{
    tp->ctx = NULL;
    tp->send = port_plan_send;
    tp->wait = port_plan_wait;
    tp->now_us = port_now;
}

void lcm_port_nav_transport(node_nav_transport_t *tp)
{
    tp->ctx = NULL;
    tp->send = port_nav_send;
    tp->wait = port_nav_wait;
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
    while (g_port.rx.count < RING_CAP && !g_port.error) {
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
