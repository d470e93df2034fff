/*
 * world_lcm.c - the C twins of the robot plant (navctl-robot-plant) and of the mecanum plant
 * (navctl-mecanum-plant) as LCM processes: the lockstep core (sil/plants/lockstep/plant_server.h)
 * with the LCM codec (run_control_t, planner_command_t / planner_state_t, nav_command_t /
 * nav_state_t; the sizes checked as the Python plants check them) and the process loop of
 * navctl-tracking-plant (ready file, node-lost time-outs, SIGINT/SIGTERM/SIGHUP: exit 5, the
 * event log). The same protocol, options and reply bytes as sil/plants/robot.py and mecanum.py.
 * It never links with the firmware's loop or core.
 */
#include "world_lcm.h"

#include <errno.h>
#include <inttypes.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include <lcm/eventlog.h>
#include <lcm/lcm.h>

#include "channels.h"
#include "lcm_url.h"
#include "navctl_nav_command_t.h"
#include "navctl_nav_state_t.h"
#include "navctl_planner_command_t.h"
#include "navctl_planner_state_t.h"
#include "navctl_run_control_t.h"

typedef struct {
    const char *prog;
    lcm_t *lcm;
    lcm_eventlog_t *log;
    bool error;
    world_plant_t w;
    uint8_t buf[8192]; /* one encoded reply (planner_state_t: 6,191 bytes) */
} lcm_proc_t;

static lcm_proc_t g;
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

static void log_event(const char *ch, const void *data, int len, int64_t utime)
{
    if (g.log == NULL) return;
    lcm_eventlog_event_t ev = { 0, utime, (int32_t)strlen(ch), len, (char *)ch, (void *)data };
    if (lcm_eventlog_write_event(g.log, &ev) != 0) g.error = true;
}

/* plant_send_fn: encodes the reply as its LCM message and publishes it (1 message). */
static int send_reply(void *tx, const node_msg_t *m)
{
    (void)tx;
    const char *ch = NULL;
    int n = -1;
    if (m->kind == NODE_MSG_RUN) {
        navctl_run_control_t a;
        memset(&a, 0, sizeof a);
        a.seq = (int32_t)m->u.run.seq;
        a.t_us = m->u.run.t_us;
        a.kind = (int8_t)m->u.run.kind;
        a.config_hash = (int64_t)m->u.run.config_hash;
        a.iteration = (int32_t)m->u.run.iteration;
        a.K = (int32_t)m->u.run.K;
        a.code = m->u.run.code;
        ch = NAVCTL_CH_RUN_PLANT;
        n = navctl_run_control_t_encode(g.buf, 0, (int)sizeof g.buf, &a);
    } else if (m->kind == NODE_MSG_PLAN_STATE) {
        static navctl_planner_state_t s; /* 6 kB: not on the stack */
        const node_plan_state_t *p = m->u.plan_state;
        s.seq = (int32_t)p->seq;
        s.t_us = p->t_us;
        s.j = (int32_t)p->j;
        s.dim = (int8_t)p->dim;
        for (int i = 0; i < 3; i++) s.position[i] = (double)p->position[i];
        s.clearance = (double)p->clearance;
        s.goal_clearance = (double)p->goal_clearance;
        s.collision = p->collision ? 1 : 0;
        s.n_sources = (int32_t)p->n_sources;
        for (unsigned i = 0; i < APF_SOURCE_CAPACITY; i++)
            for (int d = 0; d < 3; d++) s.sources[i][d] = (double)p->sources[i][d];
        ch = NAVCTL_CH_PLAN_STATE;
        n = navctl_planner_state_t_encode(g.buf, 0, (int)sizeof g.buf, &s);
    } else if (m->kind == NODE_MSG_NAV_STATE) {
        navctl_nav_state_t s;
        const node_nav_state_t *p = &m->u.nav_state;
        s.seq = (int32_t)p->seq;
        s.t_us = p->t_us;
        s.lap = (int32_t)p->lap;
        s.k = (int32_t)p->k;
        s.position[0] = (double)p->position[0];
        s.position[1] = (double)p->position[1];
        s.clearance = (double)p->clearance;
        s.collision = p->collision ? 1 : 0;
        ch = NAVCTL_CH_NAV_STATE;
        n = navctl_nav_state_t_encode(g.buf, 0, (int)sizeof g.buf, &s);
    }
    if (n < 0 || ch == NULL) {
        fprintf(stderr, "%s: encoding the reply failed\n", g.prog);
        return -1;
    }
    if (lcm_publish(g.lcm, ch, g.buf, (unsigned)n) != 0) {
        fprintf(stderr, "%s: lcm_publish failed\n", g.prog);
        return -1;
    }
    log_event(ch, g.buf, n, wall_us());
    return 1;
}

/* One request received: counted, size-checked and decoded (malformed otherwise), served. */
static void on_request(const lcm_recv_buf_t *rb, const char *ch, void *user)
{
    (void)user;
    plant_server_t *s = &g.w.server;
    s->counts.rx += 1u;
    log_event(ch, rb->data, (int)rb->data_size, rb->recv_utime);
    node_msg_t in;
    memset(&in, 0, sizeof in);
    int n = -1;
    if (strcmp(ch, NAVCTL_CH_RUN_NODE) == 0) {
        navctl_run_control_t r;
        n = navctl_run_control_t_decode(rb->data, 0, (int)rb->data_size, &r);
        in.kind = NODE_MSG_RUN;
        in.u.run.seq = (uint32_t)r.seq;
        in.u.run.t_us = r.t_us;
        in.u.run.kind = (node_run_kind_t)r.kind;
        in.u.run.config_hash = (uint64_t)r.config_hash;
        in.u.run.iteration = r.iteration < 1 ? 0u : (uint32_t)r.iteration; /* < 1: unexpected */
        in.u.run.K = (uint32_t)r.K;
        in.u.run.code = r.code;
    } else if (strcmp(ch, NAVCTL_CH_PLAN_CMD) == 0) {
        navctl_planner_command_t c;
        n = navctl_planner_command_t_decode(rb->data, 0, (int)rb->data_size, &c);
        in.kind = NODE_MSG_PLAN_CMD;
        in.u.plan_cmd.seq = (uint32_t)c.seq;
        in.u.plan_cmd.t_us = c.t_us;
        in.u.plan_cmd.j = (uint32_t)c.j;
        /* a j < 0 has no node_plan_cmd_t form: dim 0 (no plant's) makes it unexpected, as the
         * Python plants answer it */
        in.u.plan_cmd.dim = c.j < 0 ? 0 : c.dim;
        for (int i = 0; i < 3; i++) in.u.plan_cmd.next[i] = (navctl_real_t)c.next[i];
        in.u.plan_cmd.status = (node_plan_cmd_status_t)c.status;
    } else if (strcmp(ch, NAVCTL_CH_NAV_CMD) == 0) {
        navctl_nav_command_t c;
        n = navctl_nav_command_t_decode(rb->data, 0, (int)rb->data_size, &c);
        in.kind = NODE_MSG_NAV_CMD;
        in.u.nav_cmd.seq = (uint32_t)c.seq;
        in.u.nav_cmd.t_us = c.t_us;
        in.u.nav_cmd.lap = (uint32_t)c.lap;
        in.u.nav_cmd.k = c.k < 1 ? 0u : (uint32_t)c.k; /* < 1: unexpected */
        for (int i = 0; i < 2; i++) {
            in.u.nav_cmd.u[i] = (navctl_real_t)c.u[i];
            in.u.nav_cmd.setpoint[i] = (navctl_real_t)c.setpoint[i];
            in.u.nav_cmd.ref[i] = (navctl_real_t)c.ref[i];
        }
        in.u.nav_cmd.status = (node_nav_cmd_status_t)c.status;
        in.u.nav_cmd.saturated = (uint8_t)c.saturated;
    }
    if (n < 0 || (uint32_t)n != rb->data_size) {
        s->counts.malformed += 1u;
        return;
    }
    plant_server_request(s, &in);
    if (s->error) g.error = true;
}

int world_lcm_main(int argc, char **argv, world_kind_t kind, const char *prog)
{
    world_cli_t o;
    g.prog = prog;
    const int pr = world_cli_parse(&o, kind, false, prog, argc, argv);
    if (pr != 0) return pr == 1 ? 0 : 2;
    const char *url = navctl_lcm_url_resolve(o.url != NULL ? o.url : NAVCTL_DEFAULT_LCM_URL);
    char provider[16];
    if (!navctl_lcm_url_provider(url, provider, sizeof provider)) {
        fprintf(stderr, "%s: invalid --lcm-url '%s': not PROVIDER://NETWORK with PROVIDER udpm, "
                "mpudpm, tcpq, memq or file\n", prog, o.url);
        return 2;
    }
    if (!world_plant_setup(&g.w, &o, prog, send_reply, NULL)) {
        world_plant_free(&g.w);
        return 2;
    }
    if (!navctl_lcm_url_network_ok(prog, url)) {
        world_plant_free(&g.w);
        return 5;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL); /* a closed terminal: as SIGINT (stop, exit 5) */

    int code = 0;
    if (o.log_path != NULL && (g.log = lcm_eventlog_create(o.log_path, "w")) == NULL) {
        fprintf(stderr, "%s: cannot create %s: %s\n", prog, o.log_path, strerror(errno));
        world_plant_free(&g.w);
        return 5;
    }
    g.lcm = lcm_create(url);
    if (g.lcm == NULL || lcm_subscribe(g.lcm, NAVCTL_CH_RUN_NODE, on_request, NULL) == NULL ||
        lcm_subscribe(g.lcm, NAVCTL_CH_PLAN_CMD, on_request, NULL) == NULL ||
        (kind == WORLD_MECANUM && lcm_subscribe(g.lcm, NAVCTL_CH_NAV_CMD, on_request, NULL) == NULL)) {
        fprintf(stderr, "%s: LCM set-up failed for %s\n", prog, url);
        code = 5;
    }
    if (code == 0 && o.ready_file != NULL) {
        FILE *rf = fopen(o.ready_file, "w");
        if (rf == NULL || fclose(rf) != 0) { fprintf(stderr, "%s: cannot create %s\n", prog, o.ready_file); code = 5; }
    }
    plant_server_t *s = &g.w.server;
    int64_t last_rx = mono_us();
    while (code == 0 && !s->stopped) {
        const int64_t limit = s->have_last ? o.timeout_us : o.start_timeout_us;
        const int64_t now = mono_us();
        if (now - last_rx >= limit) {
            fprintf(stderr, "%s: node lost: no request for %" PRId64 " ms\n", prog, limit / 1000);
            code = 4;
            break;
        }
        if (g_interrupted) { fprintf(stderr, "%s: interrupted\n", prog); code = 5; break; }
        const int64_t rem = limit - (now - last_rx);
        struct pollfd pfd = { lcm_get_fileno(g.lcm), POLLIN, 0 };
        const int r = poll(&pfd, 1, (int)((rem + 999) / 1000 > 1000 ? 1000 : (rem + 999) / 1000));
        if (r < 0 && errno == EINTR) continue;
        if (r < 0 || (r > 0 && (pfd.revents & (POLLERR | POLLNVAL)))) { code = 5; break; }
        if (r == 0) continue;
        const uint32_t before = s->counts.rx;
        if (lcm_handle(g.lcm) != 0) { fprintf(stderr, "%s: lcm_handle failed\n", prog); code = 5; break; }
        if (s->counts.rx != before) last_rx = mono_us();
        if (g.error) { code = 5; break; }
    }
    if (code == 0 && s->mismatch) code = 6;
    if (g.lcm != NULL) lcm_destroy(g.lcm);
    if (g.log != NULL) {
        if (fflush(g.log->f) != 0 && code == 0) code = 5;
        lcm_eventlog_destroy(g.log);
    }
    world_plant_exit_line(&g.w, prog, code, "");
    world_plant_free(&g.w);
    return code;
}
