/*
 * node_nav_mode.c - `navctl-node --mode navigate`: plan with the APF against the plant's map
 * (firmware/loop/node_plan through firmware/loop/node_nav), then drive the plan with two
 * ILC-MFAC channels over N laps, in lockstep with the mecanum robot plant over LCM. The LCM
 * side (subscriptions, codecs, event log) is this file's own; lcm_port.c provides the network
 * check and the clock. Exit: 0 done, 1 plan did not reach the goal, 2 bad option or
 * configuration, 3 tracker error, 4 plant lost, 5 transport error (or interrupted),
 * 6 configuration mismatch, 7 safety stop (clearance below the margin or collision).
 */
#include "node_nav_mode.h"

#include <errno.h>
#include <inttypes.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/eventlog.h>
#include <lcm/lcm.h>

#include "channels.h"
#include "cli.h"
#include "lcm_port.h"
#include "navctl_nav_command_t.h"
#include "navctl_nav_lap_t.h"
#include "navctl_nav_state_t.h"
#include "navctl_node_status_t.h"
#include "navctl_planner_command_t.h"
#include "navctl_planner_result_t.h"
#include "navctl_planner_state_t.h"
#include "navctl_run_control_t.h"
#include "node_nav.h"
#include "scenario.h"

static node_nav_t g_nav; /* ~120 kB: static storage, owned by this port */

#define MAX_SETS 64
#define RING_CAP 16u
#define TX_BYTES 2048u

typedef struct {
    const char *url;
    const char *log_path;
    const char *experiment_id;
    const char *task_path;
    const char *method;
    const char *sets[MAX_SETS];
    int n_sets;
    int quiet;
    char config_text[768];
} nav_opts_t;

/* ---------------------------------------------------------------- LCM side */

static struct {
    lcm_t *lcm;
    lcm_eventlog_t *log;
    node_nav_in_t ring[RING_CAP];
    uint32_t head, count;
    node_nav_in_t in;          /* handed out by the last wait */
    bool error;
    uint32_t rx_dropped;
    uint32_t log_errors;
} g_lp;

static uint8_t g_tx[TX_BYTES];
static navctl_planner_state_t g_rx_plan; /* decode buffer (6 kB) */
static volatile sig_atomic_t g_stop;

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

static int64_t wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + (int64_t)(ts.tv_nsec / 1000);
}

static bool log_event(const char *channel, const void *data, uint32_t size, int64_t utime)
{
    if (g_lp.log == NULL) return true;
    lcm_eventlog_event_t ev;
    ev.eventnum = 0;
    ev.timestamp = utime;
    ev.channellen = (int32_t)strlen(channel);
    ev.datalen = (int32_t)size;
    ev.channel = (char *)channel;
    ev.data = (void *)data;
    if (lcm_eventlog_write_event(g_lp.log, &ev) != 0) {
        g_lp.log_errors += 1u;
        return false;
    }
    return true;
}

static node_nav_in_t *slot(void)
{
    if (g_lp.count >= RING_CAP) {
        g_lp.rx_dropped += 1u;
        return NULL;
    }
    node_nav_in_t *m = &g_lp.ring[(g_lp.head + g_lp.count) % RING_CAP];
    g_lp.count += 1u;
    return m;
}

static void on_run(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    (void)user;
    if (!log_event(channel, rb->data, rb->data_size, rb->recv_utime)) g_lp.error = true;
    node_nav_in_t *m = slot();
    if (m == NULL) return;
    navctl_run_control_t r;
    const int n = navctl_run_control_t_decode(rb->data, 0, (int)rb->data_size, &r);
    m->kind = NODE_NAV_MSG_MALFORMED;
    if (!(n >= 0 && (uint32_t)n == rb->data_size && r.kind >= NODE_RUN_START && r.kind <= NODE_RUN_STOP))
        return;
    node_run_msg_t *o = &m->plan.u.run;
    o->seq = (uint32_t)r.seq;
    o->t_us = r.t_us;
    o->kind = (node_run_kind_t)r.kind;
    o->config_hash = (uint64_t)r.config_hash;
    o->iteration = (uint32_t)r.iteration;
    o->K = (uint32_t)r.K;
    o->code = r.code;
    o->mse = (navctl_real_t)r.mse;
    o->max_abs_e = (navctl_real_t)r.max_abs_e;
    m->plan.kind = NODE_PLAN_MSG_RUN;
    m->kind = NODE_NAV_MSG_PLAN;
}

static void on_plan_state(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    (void)user;
    if (!log_event(channel, rb->data, rb->data_size, rb->recv_utime)) g_lp.error = true;
    node_nav_in_t *m = slot();
    if (m == NULL) return;
    navctl_planner_state_t *s = &g_rx_plan;
    m->kind = NODE_NAV_MSG_MALFORMED;
    const int n = navctl_planner_state_t_decode(rb->data, 0, (int)rb->data_size, s);
    if (!(n >= 0 && (uint32_t)n == rb->data_size && s->j >= 0 && s->n_sources >= 0 &&
          (s->dim == 2 || s->dim == 3) && (s->collision == 0 || s->collision == 1)))
        return;
    node_plan_state_t *d = &m->plan.u.state;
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
    m->plan.kind = NODE_PLAN_MSG_STATE;
    m->kind = NODE_NAV_MSG_PLAN;
}

static void on_nav_state(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    (void)user;
    if (!log_event(channel, rb->data, rb->data_size, rb->recv_utime)) g_lp.error = true;
    node_nav_in_t *m = slot();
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

static bool lp_open(const char *url, const char *log_path)
{
    if (url == NULL) url = NAVCTL_DEFAULT_LCM_URL;
    if (!lcm_port_network_ok("navctl-node", url)) return false;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    if (log_path != NULL) {
        g_lp.log = lcm_eventlog_create(log_path, "w");
        if (g_lp.log == NULL) {
            fprintf(stderr, "navctl-node: cannot create the event log %s: %s\n", log_path, strerror(errno));
            return false;
        }
    }
    g_lp.lcm = lcm_create(url);
    if (g_lp.lcm == NULL) {
        fprintf(stderr, "navctl-node: lcm_create(%s) failed\n", url);
        return false;
    }
    if (lcm_subscribe(g_lp.lcm, NAVCTL_CH_RUN_PLANT, on_run, NULL) == NULL ||
        lcm_subscribe(g_lp.lcm, NAVCTL_CH_PLAN_STATE, on_plan_state, NULL) == NULL ||
        lcm_subscribe(g_lp.lcm, NAVCTL_CH_NAV_STATE, on_nav_state, NULL) == NULL) {
        fprintf(stderr, "navctl-node: lcm_subscribe failed\n");
        return false;
    }
    return true;
}

static bool lp_close(void)
{
    bool ok = g_lp.log_errors == 0u;
    if (g_lp.lcm != NULL) {
        lcm_destroy(g_lp.lcm);
        g_lp.lcm = NULL;
    }
    if (g_lp.log != NULL) {
        if (fflush(g_lp.log->f) != 0) ok = false;
        lcm_eventlog_destroy(g_lp.log);
        g_lp.log = NULL;
    }
    return ok;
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
    o.status = (int8_t)NAVCTL_PLANNER_RESULT_T_PLAN_UNFINISHED;
    if (r->finished) { o.status = (int8_t)r->status; }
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

static const char *encode(const node_nav_msg_t *m, int *len)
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

static int lp_send(void *ctx, const node_nav_msg_t *m)
{
    (void)ctx;
    if (g_lp.lcm == NULL) return -1;
    int len;
    const char *ch = encode(m, &len);
    if (ch == NULL) return 0;
    if (len < 0) {
        fprintf(stderr, "navctl-node: encoding a message failed\n");
        return -1;
    }
    if (lcm_publish(g_lp.lcm, ch, g_tx, (unsigned)len) != 0) {
        fprintf(stderr, "navctl-node: lcm_publish on %s failed\n", ch);
        return -1;
    }
    if (!log_event(ch, g_tx, (uint32_t)len, wall_us())) {
        fprintf(stderr, "navctl-node: writing the event log failed\n");
        return -1;
    }
    return 0;
}

static int lp_wait(void *ctx, int64_t deadline_us, const node_nav_in_t **in)
{
    (void)ctx;
    *in = NULL;
    for (;;) {
        if (g_lp.error) {
            fprintf(stderr, "navctl-node: writing the event log failed\n");
            return -1;
        }
        if (g_stop) return -1;
        if (g_lp.count > 0u) {
            g_lp.in = g_lp.ring[g_lp.head];
            g_lp.head = (g_lp.head + 1u) % RING_CAP;
            g_lp.count -= 1u;
            *in = &g_lp.in;
            return 1;
        }
        const int64_t now = lcm_port_now_us();
        if (now >= deadline_us) return 0;
        const int64_t ms64 = (deadline_us - now + 999) / 1000;
        const int ms = ms64 > 60000 ? 60000 : (int)ms64;
        struct pollfd pfd;
        pfd.fd = lcm_get_fileno(g_lp.lcm);
        pfd.events = POLLIN;
        pfd.revents = 0;
        const int r = poll(&pfd, 1, ms);
        if (r < 0) {
            if (errno == EINTR) continue;
            fprintf(stderr, "navctl-node: poll: %s\n", strerror(errno));
            return -1;
        }
        if (r == 0) continue;
        if (pfd.revents & (POLLERR | POLLNVAL)) {
            fprintf(stderr, "navctl-node: the LCM socket reported an error\n");
            return -1;
        }
        if (lcm_handle(g_lp.lcm) != 0) {
            fprintf(stderr, "navctl-node: lcm_handle failed\n");
            return -1;
        }
    }
}

static int64_t lp_now(void *ctx)
{
    (void)ctx;
    return lcm_port_now_us();
}

/* ---------------------------------------------------------------- program */

static void usage(FILE *f)
{
    fprintf(f,
        "usage: navctl-node --mode navigate --task FILE --method M [options]   (any order)\n"
        "Plans a path with the APF against the robot plant's map (the plant answers sensing\n"
        "queries; the robot does not move), resamples it by arc length into K steps per axis and\n"
        "drives it with two ILC-MFAC channels (x, y) over N laps, in lockstep over LCM.\n"
        "planner:\n"
        "  --task FILE --method traditional|gnron|conv_vt|exp_vt --set NAME=VALUE   (as --mode plan;\n"
        "                                   the task is 2D and has no obstacles)\n"
        "tracker (two channels, same parameters):\n"
        "  --law conventional|exponential --alpha --eta --rho --lambda --mu --beta --phi1 --eps\n"
        "                                   (SPEC defaults 1 1 0.2 1 2 0.4 0.4 0.01)\n"
        "  --K N                            steps per lap (default 200, max %u)\n"
        "  --laps N                         laps to drive (default 20)\n"
        "  --profile smooth|uniform         time law of the reference (default smooth: at rest at\n"
        "                                   both ends)\n"
        "  --feedforward on|off             setpoint = reference + u (on, default) or start + u\n"
        "  --u-max M                        actuator limit |u| <= M per axis, m (default 0 = off;\n"
        "                                   no windup: mfac_saturate)\n"
        "  --margin M                       safety stop when the clearance is below M, m\n"
        "                                   (default 0.1; 0: only on contact)\n"
        "  --diverge-limit D                |position - start| above D: error stop (default 1e3)\n"
        "protocol and transport: --lcm-url --log --resend-ms --timeout-ms --experiment-id --seq0\n"
        "  --quiet (as the other modes)\n"
        "The configuration hash is FNV-1a 64 of \"%s;dim=2;start=<x>,<y>;goal=<x>,<y>;K=<K>;\n"
        "laps=<N>;experiment=<ID>\" (coordinates as the 16 hex digits of their IEEE-754 bits).\n"
        "exit status: 0 done, 1 plan not reached, 2 bad option or configuration, 3 tracker error,\n"
        "             4 plant lost, 5 transport error or interrupted, 6 configuration mismatch,\n"
        "             7 safety stop (clearance below the margin or collision)\n",
        NODE_NAV_K_CAPACITY, NAVCTL_NAV_CONFIG_TAG);
}

static int bad(const char *msg, const char *arg)
{
    fprintf(stderr, "navctl-node: %s%s%s\n", msg, arg ? ": " : "", arg ? arg : "");
    fprintf(stderr, "(navctl-node --mode navigate --help lists the options)\n");
    return NODE_EXIT_USAGE;
}

static uint64_t bits(navctl_real_t x)
{
    double d = (double)x;
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    return u;
}

static bool config_text(char *buf, size_t n, const node_nav_config_t *c, const char *id)
{
    const int w = snprintf(buf, n, "%s;dim=2;start=%016" PRIx64 ",%016" PRIx64 ";goal=%016" PRIx64
                           ",%016" PRIx64 ";K=%" PRIu32 ";laps=%" PRIu32 ";experiment=%s",
                           NAVCTL_NAV_CONFIG_TAG, bits(c->plan.start[0]), bits(c->plan.start[1]),
                           bits(c->plan.goal[0]), bits(c->plan.goal[1]), c->tracker.K, c->laps, id);
    return w >= 0 && (size_t)w < n;
}

static const char *status_word(int code)
{
    switch (code) {
    case NODE_EXIT_DONE: return "done";
    case NODE_EXIT_UNREACHED: return "plan_not_reached";
    case NODE_EXIT_USAGE: return "error";
    case NODE_EXIT_DIVERGED: return "tracker_error";
    case NODE_EXIT_PLANT_LOST: return "plant_lost";
    case NODE_EXIT_TRANSPORT: return "transport_error";
    case NODE_EXIT_MISMATCH: return "config_mismatch";
    case NODE_NAV_EXIT_SAFETY: return "safety_stop";
    default: return "error";
    }
}

static void on_event(void *ctx, const node_nav_t *nn, node_event_t ev)
{
    const nav_opts_t *o = ctx;
    switch (ev) {
    case NODE_EV_STARTED:
        if (!o->quiet)
            printf("plan reached after %" PRIu32 " iterations: %" PRIu32 " points, length %.17g; "
                   "tracking %" PRIu32 " laps of K = %" PRIu32 "\n", nn->planner.j, nn->n_path,
                   (double)nn->path_length, nn->cfg.laps, nn->cfg.tracker.K);
        break;
    case NODE_EV_ITERATION_END:
        if (!o->quiet && nn->stage == 1 && nn->last_lap.lap == nn->lap)
            printf("lap %" PRIu32 " mse_x %.17g mse_y %.17g max_x %.17g max_y %.17g min_clearance "
                   "%.17g\n", nn->lap, (double)nn->last_lap.mse[0], (double)nn->last_lap.mse[1],
                   (double)nn->last_lap.max_abs_e[0], (double)nn->last_lap.max_abs_e[1],
                   (double)nn->last_lap.min_clearance);
        break;
    case NODE_EV_DIVERGED:
        fprintf(stderr, "navctl-node: safety stop at lap %" PRIu32 " step %" PRIu32 ": clearance %g "
                "(margin %g)%s; the robot was stopped\n", nn->lap, nn->k,
                (double)nn->last_lap.min_clearance, (double)nn->cfg.clearance_margin,
                nn->last_lap.status == NODE_NAV_LAP_COLLISION ? ", COLLISION" : "");
        break;
    case NODE_EV_TRACKER_ERROR:
        if (nn->stage == 0)
            fprintf(stderr, "navctl-node: planner error: %s\n", navctl_status_str(nn->planner.planner_error));
        else
            fprintf(stderr, "navctl-node: tracker error at lap %" PRIu32 " step %" PRIu32 ": %s; the "
                    "robot was stopped\n", nn->lap, nn->k, navctl_status_str(nn->tracker_status));
        break;
    case NODE_EV_MISMATCH:
        fprintf(stderr, "navctl-node: configuration mismatch: node hash %016" PRIx64 ", plant hash "
                "%016" PRIx64 "; the node hashed \"%s\". Stopping.\n", nn->cfg.config_hash,
                nn->planner.peer_hash, o->config_text);
        break;
    case NODE_EV_PLANT_LOST:
        fprintf(stderr, "navctl-node: plant lost (no answer within %" PRId64 " ms); the robot was "
                "stopped\n", nn->cfg.timeout_us / 1000);
        break;
    case NODE_EV_STOP_UNACKED:
        fprintf(stderr, "navctl-node: the plant did not acknowledge the end of the run\n");
        break;
    default:
        break;
    }
    fflush(stdout);
}

static int load_task(const nav_opts_t *o, node_nav_config_t *cfg)
{
    apf_method_t method;
    if (!scenario_method(o->method, &method))
        return bad("--method: unknown method (traditional|gnron|conv_vt|exp_vt)", o->method);
    char err[512];
    scenario_t s;
    if (!scenario_load(o->task_path, &s, err, sizeof err)) {
        fprintf(stderr, "navctl-node: %s: %s\n", o->task_path, err);
        return NODE_EXIT_USAGE;
    }
    int rc = NODE_EXIT_DONE;
    if (s.n_points > 0u || s.n_cyls > 0u) {
        fprintf(stderr, "navctl-node: %s: %s: the node is not given obstacles (the plant holds the "
                "map)\n", o->task_path, s.n_points > 0u ? "points" : "cylinders");
        rc = NODE_EXIT_USAGE;
    }
    if (rc == NODE_EXIT_DONE && s.dim != 2) {
        fprintf(stderr, "navctl-node: %s: dim: navigation is 2D\n", o->task_path);
        rc = NODE_EXIT_USAGE;
    }
    for (int k = 0; rc == NODE_EXIT_DONE && k < o->n_sets; k++) {
        if (!scenario_set(&s, o->sets[k], err, sizeof err)) {
            fprintf(stderr, "navctl-node: %s: %s\n", o->task_path, err);
            rc = NODE_EXIT_USAGE;
        }
    }
    if (rc == NODE_EXIT_DONE) {
        s.planner.method = method;
        if (!scenario_check(&s, err, sizeof err)) {
            fprintf(stderr, "navctl-node: %s: %s\n", o->task_path, err);
            rc = NODE_EXIT_USAGE;
        }
    }
    if (rc == NODE_EXIT_DONE) {
        cfg->plan.planner = s.planner;
        for (int i = 0; i < 3; i++) {
            cfg->plan.start[i] = i < s.dim ? s.start[i] : NV_R(0.0);
            cfg->plan.goal[i] = i < s.dim ? s.goal[i] : NV_R(0.0);
        }
    }
    scenario_free(&s);
    return rc;
}

int node_nav_main(int argc, char **argv)
{
    static node_nav_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    mfac_config_default(&cfg.tracker);
    cfg.tracker.K = 200u;
    cfg.laps = 20u;
    cfg.profile = RS_PROFILE_SMOOTH;
    cfg.ref_feedforward = true;
    cfg.u_max = NV_R(0.0);
    cfg.clearance_margin = NV_R(0.1);
    cfg.diverge_limit = NV_R(1e3);
    cfg.seq0 = 1u;
    cfg.resend_us = 200000;
    cfg.timeout_us = 5000000;
    static nav_opts_t o;
    o.experiment_id = "";

    struct { const char *name; navctl_real_t *dst; } reals[] = {
        { "--alpha", &cfg.tracker.alpha }, { "--eta", &cfg.tracker.eta },
        { "--rho", &cfg.tracker.rho }, { "--lambda", &cfg.tracker.lambda },
        { "--mu", &cfg.tracker.mu }, { "--beta", &cfg.tracker.beta },
        { "--phi1", &cfg.tracker.phi1 }, { "--eps", &cfg.tracker.eps },
        { "--u-max", &cfg.u_max }, { "--margin", &cfg.clearance_margin },
        { "--diverge-limit", &cfg.diverge_limit },
    };
    for (int i = 1; i < argc; ++i) {
        const char *v = NULL;
        int r;
        long l;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) { usage(stdout); return 0; }
        if (strcmp(argv[i], "--version") == 0) { cli_print_version("navctl-node"); return 0; }
        if (strcmp(argv[i], "--quiet") == 0) { o.quiet = 1; continue; }
        int matched = 0;
        for (size_t j = 0; j < sizeof reals / sizeof reals[0]; ++j) {
            r = cli_opt(argc, argv, &i, reals[j].name, &v);
            if (r < 0) return bad("missing value for", reals[j].name);
            if (r > 0) {
                double d;
                if (!cli_parse_double(v, &d)) {
                    fprintf(stderr, "navctl-node: invalid parameter %s: not a finite number: %s\n",
                            reals[j].name + 2, v);
                    return NODE_EXIT_USAGE;
                }
                *reals[j].dst = (navctl_real_t)d;
                matched = 1;
                break;
            }
        }
        if (matched) continue;
        if ((r = cli_opt(argc, argv, &i, "--mode", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--mode");
            if (strcmp(v, "navigate") != 0) return bad("invalid --mode here (navigate)", v);
        } else if ((r = cli_opt(argc, argv, &i, "--task", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--task");
            o.task_path = v;
        } else if ((r = cli_opt(argc, argv, &i, "--method", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--method");
            o.method = v;
        } else if ((r = cli_opt(argc, argv, &i, "--set", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--set");
            if (o.n_sets >= MAX_SETS) return bad("too many --set options (at most 64)", v);
            o.sets[o.n_sets++] = v;
        } else if ((r = cli_opt(argc, argv, &i, "--law", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--law");
            if (strcmp(v, "conventional") == 0) cfg.tracker.law = MFAC_LAW_CONVENTIONAL;
            else if (strcmp(v, "exponential") == 0) cfg.tracker.law = MFAC_LAW_EXPONENTIAL;
            else return bad("invalid parameter law (conventional|exponential)", v);
        } else if ((r = cli_opt(argc, argv, &i, "--K", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--K");
            if (!cli_parse_long(v, 0, 1000000000L, &l)) return bad("invalid parameter K", v);
            cfg.tracker.K = (uint32_t)l;
        } else if ((r = cli_opt(argc, argv, &i, "--laps", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--laps");
            if (!cli_parse_long(v, 1, 1000000L, &l)) return bad("invalid --laps (1..1000000)", v);
            cfg.laps = (uint32_t)l;
        } else if ((r = cli_opt(argc, argv, &i, "--profile", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--profile");
            if (strcmp(v, "smooth") == 0) cfg.profile = RS_PROFILE_SMOOTH;
            else if (strcmp(v, "uniform") == 0) cfg.profile = RS_PROFILE_UNIFORM;
            else return bad("invalid --profile (smooth|uniform)", v);
        } else if ((r = cli_opt(argc, argv, &i, "--feedforward", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--feedforward");
            if (strcmp(v, "on") == 0) cfg.ref_feedforward = true;
            else if (strcmp(v, "off") == 0) cfg.ref_feedforward = false;
            else return bad("invalid --feedforward (on|off)", v);
        } else if ((r = cli_opt(argc, argv, &i, "--resend-ms", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--resend-ms");
            if (!cli_parse_long(v, 1, 3600000L, &l)) return bad("invalid --resend-ms (1..3600000)", v);
            cfg.resend_us = (int64_t)l * 1000;
        } else if ((r = cli_opt(argc, argv, &i, "--timeout-ms", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--timeout-ms");
            if (!cli_parse_long(v, 1, 3600000L, &l)) return bad("invalid --timeout-ms (1..3600000)", v);
            cfg.timeout_us = (int64_t)l * 1000;
        } else if ((r = cli_opt(argc, argv, &i, "--seq0", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--seq0");
            if (!cli_parse_long(v, 0, 4294967295L, &l)) return bad("invalid --seq0 (0..4294967295)", v);
            cfg.seq0 = (uint32_t)l;
        } else if ((r = cli_opt(argc, argv, &i, "--lcm-url", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--lcm-url");
            o.url = v;
        } else if ((r = cli_opt(argc, argv, &i, "--log", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--log");
            o.log_path = v;
        } else if ((r = cli_opt(argc, argv, &i, "--experiment-id", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--experiment-id");
            if (strlen(v) > 128u || strpbrk(v, ";=\n") != NULL)
                return bad("invalid --experiment-id (at most 128 characters, no ; = or newline)", v);
            o.experiment_id = v;
        } else {
            return bad("unknown option (navigation mode)", argv[i]);
        }
    }
    if (o.task_path == NULL) return bad("--task FILE is required in navigation mode", NULL);
    if (o.method == NULL) return bad("--method is required (traditional|gnron|conv_vt|exp_vt)", NULL);
    int rc = load_task(&o, &cfg);
    if (rc != NODE_EXIT_DONE) return rc;
    const char *param = NULL;
    navctl_status_t s = node_nav_validate(&cfg, &param);
    if (s != NAVCTL_OK) {
        fprintf(stderr, "navctl-node: invalid parameter %s: %s\n", param ? param : "?",
                navctl_status_str(s));
        return NODE_EXIT_USAGE;
    }
    if (!config_text(o.config_text, sizeof o.config_text, &cfg, o.experiment_id))
        return bad("configuration text too long", NULL);
    cfg.config_hash = node_fnv1a64(o.config_text, (uint32_t)strlen(o.config_text));
    s = node_nav_configure(&g_nav, &cfg);
    if (s != NAVCTL_OK) {
        fprintf(stderr, "navctl-node: %s\n", navctl_status_str(s));
        return NODE_EXIT_USAGE;
    }
    if (!lp_open(o.url, o.log_path)) {
        (void)lp_close();
        return NODE_EXIT_TRANSPORT;
    }
    node_nav_transport_t tp = { NULL, lp_send, lp_wait, lp_now };
    int code = node_nav_run(&g_nav, &tp, on_event, &o);
    if (g_stop) fprintf(stderr, "navctl-node: interrupted; the robot was stopped\n");
    if (!lp_close()) {
        fprintf(stderr, "navctl-node: the event log %s is incomplete\n", o.log_path);
        if (code == NODE_EXIT_DONE) code = NODE_EXIT_TRANSPORT;
    }
    node_status_msg_t st;
    node_nav_get_status(&g_nav, &st);
    printf("status %s law %s laps_done %" PRIu32 " path_points %" PRIu32 " path_length %.17g "
           "min_clearance %.17g collisions %" PRIu32 " last_lap %" PRIu32 " mse_x %.17g mse_y %.17g "
           "hash %016" PRIx64 "\n", status_word(code),
           cfg.tracker.law == MFAC_LAW_CONVENTIONAL ? "conventional" : "exponential",
           g_nav.laps_done, g_nav.n_path, (double)g_nav.path_length, (double)g_nav.min_clearance,
           g_nav.collisions, g_nav.last_lap.lap, (double)g_nav.last_lap.mse[0],
           (double)g_nav.last_lap.mse[1], cfg.config_hash);
    const node_counters_t *c = &st.counters;
    printf("counters rx %" PRIu32 " tx %" PRIu32 " resends %" PRIu32 " duplicates %" PRIu32
           " stale %" PRIu32 " unexpected %" PRIu32 " malformed %" PRIu32 " timeouts %" PRIu32
           " rx_dropped %" PRIu32 "\n", c->rx, c->tx, c->resends, c->duplicates, c->stale,
           c->unexpected, c->malformed, c->timeouts, g_lp.rx_dropped);
    return code;
}
