/*
 * node_plan_mode.c - `navctl-node --mode plan`: the APF planner (firmware/core/apf) in the
 * lockstep loop (firmware/loop/node_plan) against a robot plant process over LCM (lcm_port).
 * The node is given the task (planner parameters, start, goal: a scenario-format file without
 * obstacles) and the method; it never sees the obstacle list: the plant senses the sources.
 * Exit: 0 reached, 1 not reached (stuck or max_steps), 2 bad option, configuration or planner
 * error, 4 plant lost, 5 transport error (or interrupted), 6 configuration mismatch.
 */
#include "node_plan_mode.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_plan_port.h"
#include "can_port.h"
#include "channels.h"
#include "cli.h"
#include "lcm_port.h"
#include "node_plan.h"
#include "scenario.h"

static node_plan_t g_plan; /* ~7 kB: static storage, owned by this port */
static can_port_t g_can; /* --transport can */
static can_plan_port_t g_can_plan; /* its planner framing (~6.5 kB) */

#define MAX_SETS 64

typedef struct {
    const char *url;
    const char *log_path;
    const char *experiment_id;
    const char *task_path;
    const char *method;
    const char *sets[MAX_SETS];
    int n_sets;
    int quiet;
    int can;              /* --transport can */
    const char *ifname;   /* --ifname (default vcan0) */
    char config_text[512];
} plan_opts_t;

static void usage(FILE *f)
{
    fprintf(f,
        "usage: navctl-node --mode plan --task FILE --method M [options]   (any order)\n"
        "Runs the APF planner as a node in lockstep with a robot plant process over LCM (or,\n"
        "with --transport can, CAN FD frames over SocketCAN).\n"
        "The node plans from the positions and sources the plant reports; it is not given the\n"
        "obstacles.\n"
        "planner:\n"
        "  --task FILE                      the task: a scenario file (SPEC format: name, dim,\n"
        "                                   start, goal, planner) with no points or cylinders\n"
        "  --method traditional|gnron|conv_vt|exp_vt\n"
        "  --set NAME=VALUE                 override a planner key of the task (repeatable, as\n"
        "                                   navctl-plan --set)\n"
        "protocol and transport:\n"
        "  --lcm-url URL                    LCM URL (default %s; udpm only in a\n"
        "                                   private network namespace)\n"
        "  --transport lcm|can              the plant's bus (default lcm); can: CAN FD frames of\n"
        "                                   msgs/navctl.dbc on a SocketCAN interface\n"
        "  --ifname NAME                    the CAN FD interface for --transport can (default vcan0)\n"
        "  --log FILE                       the node's own log of every message in and out (LCM\n"
        "                                   event log; candump -L format with --transport can)\n"
        "  --resend-ms N                    re-send the unanswered request every N ms (default 200)\n"
        "  --timeout-ms N                   plant lost after N ms without an answer (default 5000)\n"
        "  --experiment-id ID               experiment identity, part of the hashed configuration\n"
        "                                   (default empty; the plant must be given the same)\n"
        "  --seq0 N                         first sequence number, 0..4294967295 (default 1)\n"
        "  --quiet                          print only the summary lines\n"
        "  --help, --version\n"
        "The configuration hash is FNV-1a 64 of \"%s;dim=<d>;start=<x>,..;goal=<x>,..;\n"
        "experiment=<ID>\", each coordinate as the 16 hex digits of its IEEE-754 double bits.\n"
        "exit status: 0 reached, 1 not reached (stuck or max_steps), 2 bad option, configuration\n"
        "             or planner error, 4 plant lost, 5 transport error or interrupted,\n"
        "             6 configuration mismatch\n",
        NAVCTL_DEFAULT_LCM_URL, NAVCTL_PLAN_CONFIG_TAG);
}

static int bad(const char *msg, const char *arg)
{
    fprintf(stderr, "navctl-node: %s%s%s\n", msg, arg ? ": " : "", arg ? arg : "");
    fprintf(stderr, "(navctl-node --mode plan --help lists the options)\n");
    return NODE_EXIT_USAGE;
}

static uint64_t bits(navctl_real_t x)
{
    double d = (double)x;
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    return u;
}

/* The hashed configuration text (see usage); false if it does not fit. */
static bool config_text(char *buf, size_t n, int dim, const navctl_real_t *start,
                        const navctl_real_t *goal, const char *id)
{
    int w = snprintf(buf, n, "%s;dim=%d;start=", NAVCTL_PLAN_CONFIG_TAG, dim);
    for (int e = 0; e < 2 && w >= 0 && (size_t)w < n; e++) {
        const navctl_real_t *v = e == 0 ? start : goal;
        if (e == 1) w += snprintf(buf + w, n - (size_t)w, ";goal=");
        for (int i = 0; i < dim && w >= 0 && (size_t)w < n; i++)
            w += snprintf(buf + w, n - (size_t)w, "%s%016" PRIx64, i ? "," : "", bits(v[i]));
    }
    if (w >= 0 && (size_t)w < n) w += snprintf(buf + w, n - (size_t)w, ";experiment=%s", id);
    return w >= 0 && (size_t)w < n;
}

static const char *status_name(const node_plan_t *np, int code)
{
    switch (code) {
    case NODE_EXIT_DONE:
    case NODE_EXIT_UNREACHED:
        if (!np->finished) return "error";
        return np->status == APF_REACHED ? "reached" : np->status == APF_STUCK ? "stuck" : "max_steps";
    case NODE_EXIT_USAGE: return "planner_error";
    case NODE_EXIT_PLANT_LOST: return "plant_lost";
    case NODE_EXIT_TRANSPORT: return "transport_error";
    case NODE_EXIT_MISMATCH: return "config_mismatch";
    default: return "error";
    }
}

static void on_event(void *ctx, const node_plan_t *np, node_event_t ev)
{
    const plan_opts_t *o = ctx;
    switch (ev) {
    case NODE_EV_ITERATION_END:
        if (!o->quiet)
            printf("plan over after %" PRIu32 " iterations: %s\n", np->j,
                   np->status == APF_REACHED ? "reached" : np->status == APF_STUCK ? "stuck" : "max_steps");
        break;
    case NODE_EV_TRACKER_ERROR:
        fprintf(stderr, "navctl-node: planner error at step %" PRIu32 ": %s; safe command (hold) sent\n",
                np->j + 1u, navctl_status_str(np->planner_error));
        break;
    case NODE_EV_MISMATCH:
        fprintf(stderr, "navctl-node: configuration mismatch: node hash %016" PRIx64 ", plant hash "
                "%016" PRIx64 "; the node hashed \"%s\". Node and plant must be started with the "
                "same dim, start, goal and experiment id. Stopping.\n",
                np->cfg.config_hash, np->peer_hash, o->config_text);
        break;
    case NODE_EV_PLANT_LOST:
        fprintf(stderr, "navctl-node: plant lost: no answer to request %" PRIu32 " within %" PRId64
                " ms (step %" PRIu32 "); safe command (hold) sent\n", np->seq - 2u,
                np->cfg.timeout_us / 1000, np->j);
        break;
    case NODE_EV_STOP_UNACKED:
        fprintf(stderr, "navctl-node: the plant did not acknowledge the end of the run within "
                "%" PRId64 " ms\n", np->cfg.timeout_us / 1000);
        break;
    default:
        break;
    }
    fflush(stdout);
}

/* Loads the task file (no obstacles), applies the overrides and the method, validates. */
static int load_task(const plan_opts_t *o, node_plan_config_t *cfg)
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
        fprintf(stderr, "navctl-node: %s: %s: the node is not given obstacles (the plant senses "
                "them); pass a task without points and cylinders\n", o->task_path,
                s.n_points > 0u ? "points" : "cylinders");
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
        cfg->planner = s.planner;
        for (int i = 0; i < 3; i++) {
            cfg->start[i] = i < s.dim ? s.start[i] : NV_R(0.0);
            cfg->goal[i] = i < s.dim ? s.goal[i] : NV_R(0.0);
        }
    }
    scenario_free(&s);
    return rc;
}

int node_plan_main(int argc, char **argv)
{
    node_plan_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.seq0 = 1u;
    cfg.resend_us = 200000;
    cfg.timeout_us = 5000000;
    static plan_opts_t o; /* zeroed; config_text is large */
    o.experiment_id = "";
    o.ifname = "vcan0";

    for (int i = 1; i < argc; ++i) {
        const char *v = NULL;
        int r;
        long l;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) { usage(stdout); return 0; }
        if (strcmp(argv[i], "--version") == 0) { cli_print_version("navctl-node"); return 0; }
        if (strcmp(argv[i], "--quiet") == 0) { o.quiet = 1; continue; }
        if ((r = cli_opt(argc, argv, &i, "--mode", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--mode");
            if (strcmp(v, "plan") != 0) return bad("invalid --mode here (plan)", v);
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
        } else if ((r = cli_opt(argc, argv, &i, "--transport", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--transport");
            if (strcmp(v, "lcm") != 0 && strcmp(v, "can") != 0) return bad("invalid --transport (lcm|can)", v);
            o.can = strcmp(v, "can") == 0;
        } else if ((r = cli_opt(argc, argv, &i, "--ifname", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--ifname");
            if (v[0] == '\0' || strlen(v) >= CAN_PORT_IFNAME_MAX) return bad("invalid --ifname (1..15 characters)", v);
            o.ifname = v;
        } else if ((r = cli_opt(argc, argv, &i, "--experiment-id", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--experiment-id");
            if (strlen(v) > 128u || strpbrk(v, ";=\n") != NULL)
                return bad("invalid --experiment-id (at most 128 characters, no ; = or newline)", v);
            o.experiment_id = v;
        } else {
            return bad("unknown option (planner mode)", argv[i]);
        }
    }
    if (o.task_path == NULL) return bad("--task FILE is required in planner mode", NULL);
    if (o.method == NULL) return bad("--method is required (traditional|gnron|conv_vt|exp_vt)", NULL);
    int rc = load_task(&o, &cfg);
    if (rc != NODE_EXIT_DONE) return rc;

    const char *param = NULL;
    navctl_status_t s = node_plan_validate(&cfg, &param);
    if (s != NAVCTL_OK) {
        fprintf(stderr, "navctl-node: invalid parameter %s: %s\n", param ? param : "?",
                navctl_status_str(s));
        return NODE_EXIT_USAGE;
    }
    const int dim = cfg.planner.dim;
    if (!config_text(o.config_text, sizeof o.config_text, dim, cfg.start, cfg.goal, o.experiment_id))
        return bad("configuration text too long", NULL);
    cfg.config_hash = node_fnv1a64(o.config_text, (uint32_t)strlen(o.config_text));
    s = node_plan_configure(&g_plan, &cfg);
    if (s != NAVCTL_OK) {
        fprintf(stderr, "navctl-node: %s\n", navctl_status_str(s));
        return NODE_EXIT_USAGE;
    }

    node_plan_transport_t tp;
    int code;
    lcm_port_stats_t ps = { 0u, 0u };
    if (o.can) {
        can_port_handle_signals();
        if (can_port_open(&g_can, "navctl-node", o.ifname, CAN_ROLE_NODE, o.log_path) != 0)
            return NODE_EXIT_TRANSPORT;
        can_plan_port_init(&g_can_plan, &g_can);
        can_plan_port_transport(&g_can_plan, &tp);
        code = node_plan_run(&g_plan, &tp, on_event, &o);
        if (can_port_interrupted()) fprintf(stderr, "navctl-node: interrupted; safe command (hold) sent\n");
        const can_port_stats_t cs = g_can.stats;
        if (can_port_close(&g_can) != 0) {
            fprintf(stderr, "navctl-node: the CAN log %s is incomplete\n", o.log_path);
            if (code == NODE_EXIT_DONE || code == NODE_EXIT_UNREACHED) code = NODE_EXIT_TRANSPORT;
        }
        ps.rx_dropped = cs.rx_dropped;
        printf("can %s rx_frames %" PRIu32 " tx_frames %" PRIu32 " rx_inputs %" PRIu32 " malformed %"
               PRIu32 " crc_errors %" PRIu32 " unknown_id %" PRIu32 " error_frames %" PRIu32
               " enobufs %" PRIu32 " rx_dropped %" PRIu32 " stray %" PRIu32 "\n", o.ifname,
               cs.rx_frames, cs.tx_frames, cs.rx_inputs, cs.malformed, cs.crc_errors, cs.unknown_id,
               cs.error_frames, cs.enobufs, cs.rx_dropped, g_can_plan.rx.stray);
    } else {
        if (!lcm_port_open_plan("navctl-node", o.url, o.log_path)) {
            lcm_port_close();
            return NODE_EXIT_TRANSPORT;
        }
        lcm_port_plan_transport(&tp);
        code = node_plan_run(&g_plan, &tp, on_event, &o);
        if (lcm_port_interrupted()) fprintf(stderr, "navctl-node: interrupted; safe command (hold) sent\n");
        ps = lcm_port_stats();
        if (!lcm_port_close()) {
            fprintf(stderr, "navctl-node: the event log %s is incomplete\n", o.log_path);
            if (code == NODE_EXIT_DONE || code == NODE_EXIT_UNREACHED) code = NODE_EXIT_TRANSPORT;
        }
    }

    node_plan_result_t res;
    node_plan_get_result(&g_plan, &res);
    const pm_result_t *m = &res.metrics;
    printf("status %s method %s iterations %ld length %.17g min_dist %.17g turns %ld Q %.17g "
           "n_vt %ld collisions %" PRIu32 " hash %016" PRIx64 "\n", status_name(&g_plan, code),
           scenario_method_name(cfg.planner.method), m->iterations, (double)m->length,
           (double)m->min_clear, m->turns, (double)m->Q, m->n_vt, res.collisions, cfg.config_hash);
    const node_counters_t *c = &g_plan.counters;
    printf("counters rx %" PRIu32 " tx %" PRIu32 " resends %" PRIu32 " duplicates %" PRIu32
           " stale %" PRIu32 " unexpected %" PRIu32 " malformed %" PRIu32 " timeouts %" PRIu32
           " rx_dropped %" PRIu32 "\n", c->rx, c->tx, c->resends, c->duplicates, c->stale,
           c->unexpected, c->malformed, c->timeouts, ps.rx_dropped);
    return code;
}
