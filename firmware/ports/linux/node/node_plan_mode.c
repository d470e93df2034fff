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
#include "node_common.h"
#include "node_plan.h"
#include "scenario.h"

static node_plan_t g_plan; /* ~7 kB: static storage, owned by this port */
static can_port_t g_can; /* --transport can */
static can_plan_port_t g_can_plan; /* its planner framing (~6.5 kB) */

typedef struct {
    node_cli_t cli;       /* the options the modes share (node_common.h) */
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
        "                                   navctl-plan --set)\n");
    node_usage_protocol(f);
    fprintf(f,
        "  --help, --version\n"
        "The configuration hash is FNV-1a 64 of \"%s;dim=<d>;start=<x>,..;goal=<x>,..;\n"
        "experiment=<ID>\", each coordinate as the 16 hex digits of its IEEE-754 double bits.\n"
        "exit status: 0 reached, 1 not reached (stuck or max_steps), 2 bad option, configuration\n"
        "             or planner error, 4 plant lost, 5 transport error or interrupted,\n"
        "             6 configuration mismatch\n",
        NAVCTL_PLAN_CONFIG_TAG);
}

static int bad(const char *msg, const char *arg)
{
    return node_usage_error("plan", msg, arg);
}

/* The hashed configuration text (see usage); false if it does not fit. */
static bool config_text(char *buf, size_t n, int dim, const navctl_real_t *start,
                        const navctl_real_t *goal, const char *id)
{
    int w = node_config_points(buf, n, NAVCTL_PLAN_CONFIG_TAG, dim, start, goal);
    if (w >= 0) w += snprintf(buf + w, n - (size_t)w, ";experiment=%s", id);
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
        if (!o->cli.quiet)
            printf("plan over after %" PRIu32 " iterations: %s\n", np->j,
                   np->status == APF_REACHED ? "reached" : np->status == APF_STUCK ? "stuck" : "max_steps");
        break;
    case NODE_EV_PLANNER_ERROR:
        fprintf(stderr, "navctl-node: planner error at step %" PRIu32 ": %s; safe command (hold) sent\n",
                np->j + 1u, navctl_status_str(np->planner_error));
        break;
    case NODE_EV_MISMATCH:
        fprintf(stderr, "navctl-node: configuration mismatch: node hash %016" PRIx64 ", plant hash "
                "%016" PRIx64 "; the node hashed \"%s\". Node and plant must be started with the "
                "same dim, start, goal and experiment id. Stopping.\n",
                np->cfg.config_hash, np->s.peer_hash, o->config_text);
        break;
    case NODE_EV_PLANT_LOST:
        fprintf(stderr, "navctl-node: plant lost: no answer to request %" PRIu32 " within %" PRId64
                " ms (step %" PRIu32 "); safe command (hold) sent\n", np->s.seq - 2u,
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

int node_plan_main(int argc, char **argv)
{
    node_plan_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.seq0 = 1u;
    cfg.resend_us = 200000;
    cfg.timeout_us = 5000000;
    static plan_opts_t o; /* zeroed; config_text is large */
    node_cli_init(&o.cli, "plan", &cfg.resend_us, &cfg.timeout_us, &cfg.seq0);

    for (int i = 1; i < argc; ++i) {
        const char *v = NULL;
        int r;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) { usage(stdout); return 0; }
        if (strcmp(argv[i], "--version") == 0) { cli_print_version("navctl-node"); return 0; }
        if (strcmp(argv[i], "--quiet") == 0) { o.cli.quiet = 1; continue; }
        if ((r = cli_opt(argc, argv, &i, "--mode", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--mode");
            if (strcmp(v, "plan") != 0) return bad("invalid --mode here (plan)", v);
        } else if ((r = node_opt_task(argc, argv, &i, &o.cli)) == 0 &&
                   (r = node_opt_protocol(argc, argv, &i, &o.cli)) == 0 &&
                   (r = node_opt_can(argc, argv, &i, &o.cli)) == 0) {
            return bad("unknown option (planner mode)", argv[i]);
        }
        if (r < 0) return NODE_EXIT_USAGE;
    }
    if (o.cli.task_path == NULL) return bad("--task FILE is required in planner mode", NULL);
    if (o.cli.method == NULL) return bad("--method is required (traditional|gnron|conv_vt|exp_vt)", NULL);
    int rc = node_load_task(&o.cli, "(the plant senses them); pass a task without points and "
                            "cylinders", NULL, &cfg.planner, cfg.start, cfg.goal);
    if (rc != NODE_EXIT_DONE) return rc;

    const char *param = NULL;
    navctl_status_t s = node_plan_validate(&cfg, &param);
    if (s != NAVCTL_OK) return node_invalid(s, param);
    const int dim = cfg.planner.dim;
    if (!config_text(o.config_text, sizeof o.config_text, dim, cfg.start, cfg.goal, o.cli.experiment_id))
        return bad("configuration text too long", NULL);
    cfg.config_hash = node_fnv1a64(o.config_text, (uint32_t)strlen(o.config_text));
    s = node_plan_configure(&g_plan, &cfg);
    if (s != NAVCTL_OK) return node_refused(s);

    node_transport_t tp;
    int code;
    uint32_t rx_dropped = 0u;
    if (o.cli.can) {
        if (!node_can_open(&g_can, &o.cli)) return NODE_EXIT_TRANSPORT;
        can_plan_port_init(&g_can_plan, &g_can);
        can_plan_port_transport(&g_can_plan, &tp);
        code = node_plan_run(&g_plan, &tp, on_event, &o);
        code = node_can_finish(&g_can, &o.cli, code, "safe command (hold) sent", true,
                               &g_can_plan.rx.stray, &rx_dropped);
    } else {
        lcm_port_t *lcm = lcm_port_open("navctl-node", o.cli.url, o.cli.log_path, LCM_PORT_PLAN);
        if (lcm == NULL) return NODE_EXIT_TRANSPORT;
        lcm_port_transport(lcm, &tp);
        code = node_plan_run(&g_plan, &tp, on_event, &o);
        code = node_lcm_finish(lcm, &o.cli, code, "safe command (hold) sent", true, &rx_dropped);
    }

    node_plan_result_t res;
    node_plan_get_result(&g_plan, &res);
    const pm_result_t *m = &res.metrics;
    printf("status %s method %s iterations %ld length %.17g min_dist %.17g turns %ld Q %.17g "
           "n_vt %ld collisions %" PRIu32 " hash %016" PRIx64 "\n", status_name(&g_plan, code),
           scenario_method_name(cfg.planner.method), m->iterations, (double)m->length,
           (double)m->min_clear, m->turns, (double)m->Q, m->n_vt, res.collisions, cfg.config_hash);
    node_print_counters(&g_plan.s.counters, rx_dropped);
    return code;
}
