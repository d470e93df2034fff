/*
 * node_main.c - navctl-node: the firmware as its own process. Runs the tracker (firmware/core)
 * in the lockstep loop (firmware/loop/node) against a plant process over LCM (lcm_port);
 * `--mode plan` runs the planner instead (node_plan_mode.c, exit 0 reached, 1 not reached).
 * Exit: 0 done, 2 bad option or configuration, 3 diverged, 4 plant lost, 5 transport error
 * (or interrupted), 6 configuration mismatch.
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_port.h"
#include "channels.h"
#include "cli.h"
#include "family_cli.h"
#include "lcm_port.h"
#include "mfac.h"
#include "node.h"
#include "node_common.h"
#include "node_nav_mode.h"
#include "node_plan_mode.h"
#include "node_ext.h"

static node_t g_node; /* ~33 kB: static storage, owned by this port */
static node_ext_t g_ext; /* real-time mode and learned-state options (node_ext.h) */
static can_port_t g_can; /* --transport can: the SocketCAN port (can_port.h) */
static mfacf_t g_family; /* --form pfdl|ffdl|mimo (or --q): the family's controller (SPEC 6) */

typedef struct {
    node_cli_t cli;       /* the options the modes share (node_common.h) */
    char config_text[1536];
} node_opts_t;

static void usage(FILE *f)
{
    fprintf(f,
        "usage: navctl-node [--mode track] [options]   (options in any order; --name=value also works)\n"
        "       navctl-node --mode plan --task FILE --method M [options]   (see --mode plan --help)\n"
        "Runs the ILC-MFAC tracker (or, with --mode plan, the APF planner) as a node in lockstep\n"
        "with a plant process over LCM (or, with --transport can, CAN FD frames over SocketCAN).\n"
        "tracker (same as navctl-track):\n"
        "  --law conventional|exponential   control law (default conventional)\n"
        "  --alpha A --eta E --rho R --lambda L --mu M --beta B --phi1 P --eps X\n"
        "                                   tracker parameters (SPEC defaults 1 1 0.2 1 2 0.4 0.4 0.01)\n"
        "  --K N                            steps per iteration (default 500, max %u)\n"
        "  --iterations N                   iterations to run (default 100)\n"
        "  --diverge-limit Y                |y| above this ends the run as diverged (default 1e6)\n",
        MFAC_K_CAPACITY);
    family_cli_usage(f);
    node_usage_protocol(f);
    fprintf(f,
        "  --mode track|plan                what the node runs (default track)\n"
        "  --help, --version\n"
        "The configuration hash is FNV-1a 64 of \"%s;K=<K>;iterations=<N>;experiment=<ID>\"\n"
        "(a form of the family appends its part: msgs/navctl/track_family_text.h).\n"
        "exit status: 0 done, 2 bad option, configuration or output file (checked before the run;\n"
        "             also when --save-state or --rt-report cannot be written at the end),\n"
        "             3 diverged, 4 plant lost,\n"
        "             5 transport error or interrupted, 6 configuration mismatch\n",
        NAVCTL_TRACK_CONFIG_TAG);
    node_ext_usage(f);
}

static int bad(const char *msg, const char *arg)
{
    return node_usage_error(NULL, msg, arg);
}

static const char *law_name(const node_t *nd)
{
    return nd->cfg.tracker.law == MFAC_LAW_CONVENTIONAL ? "conventional" : "exponential";
}

static void on_event(void *ctx, const node_t *nd, node_event_t ev)
{
    const node_opts_t *o = ctx;
    switch (ev) {
    case NODE_EV_ITERATION_END:
        if (!o->cli.quiet) {
            printf("iteration %u mse %.17g max_abs_e %.17g", nd->iteration,
                   (double)nd->last_mse, (double)nd->last_max_abs_e);
            for (uint32_t i = 0; nd->m >= 2u && i < nd->m; ++i)
                printf(" mse_%u %.17g", i + 1u, (double)nd->last_mse_ch[i]);
            printf("\n");
        }
        break;
    case NODE_EV_DIVERGED:
        fprintf(stderr, "navctl-node: diverged at iteration %u step %u: y = %g (limit %g); "
                "safe command u = 0 sent\n", nd->iteration, nd->k, (double)nd->last_y,
                (double)nd->cfg.diverge_limit);
        break;
    case NODE_EV_TRACKER_ERROR:
        fprintf(stderr, "navctl-node: tracker error at iteration %u step %u: %s; safe command "
                "u = 0 sent\n", nd->iteration, nd->k, nd->family != NULL
                ? mfacf_status_str(nd->tracker_status) : navctl_status_str(nd->tracker_status));
        break;
    case NODE_EV_MISMATCH:
        fprintf(stderr, "navctl-node: configuration mismatch: node hash %016" PRIx64 ", plant hash "
                "%016" PRIx64 "; the node hashed \"%s\". Node and plant must be started with the "
                "same K, iterations and experiment id. Stopping.\n",
                nd->cfg.config_hash, nd->s.peer_hash, o->config_text);
        break;
    case NODE_EV_PLANT_LOST:
        fprintf(stderr, "navctl-node: plant lost: no answer to request %" PRIu32 " within %" PRId64
                " ms (iteration %u step %u); safe command u = 0 sent\n", nd->s.seq - 2u,
                nd->cfg.timeout_us / 1000, nd->iteration, nd->k);
        break;
    case NODE_EV_STOP_UNACKED:
        fprintf(stderr, "navctl-node: the plant did not acknowledge the end of the run within "
                "%" PRId64 " ms\n", nd->cfg.timeout_us / 1000);
        break;
    default:
        break;
    }
    fflush(stdout);
}

static const char *status_word(int code)
{
    switch (code) {
    case NODE_EXIT_DONE: return "done";
    case NODE_EXIT_DIVERGED: return "diverged";
    case NODE_EXIT_PLANT_LOST: return "plant_lost";
    case NODE_EXIT_TRANSPORT: return "transport_error";
    case NODE_EXIT_MISMATCH: return "config_mismatch";
    default: return "error";
    }
}

/* The value of --mode among the arguments ("track" when absent); NULL if its value is missing. */
static const char *find_mode(int argc, char **argv)
{
    const char *mode = "track";
    for (int i = 1; i < argc; ++i) {
        const char *v = NULL;
        const int r = cli_opt(argc, argv, &i, "--mode", &v);
        if (r < 0) return NULL;
        if (r > 0) mode = v;
    }
    return mode;
}

int main(int argc, char **argv)
{
    const char *mode = find_mode(argc, argv);
    if (mode == NULL) return bad("missing value for", "--mode");
    if (strcmp(mode, "plan") == 0) return node_plan_main(argc, argv);
    if (strcmp(mode, "navigate") == 0) return node_nav_main(argc, argv);
    if (strcmp(mode, "track") != 0) return bad("invalid --mode (track|plan|navigate)", mode);
    node_config_t cfg;
    mfac_config_default(&cfg.tracker);
    cfg.mode = NODE_MODE_TRACK;
    cfg.iterations = 100u;
    cfg.diverge_limit = 1e6;
    cfg.config_hash = 0u;
    cfg.seq0 = 1u;
    cfg.resend_us = 200000;
    cfg.timeout_us = 5000000;
    static node_opts_t o;
    node_cli_init(&o.cli, NULL, &cfg.resend_us, &cfg.timeout_us, &cfg.seq0);
    node_ext_init(&g_ext);
    family_cli_t fam;
    family_cli_init(&fam);

    const node_real_opt_t reals[] = { { "--diverge-limit", &cfg.diverge_limit } };
    for (int i = 1; i < argc; ++i) {
        const char *v = NULL;
        int r;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) { usage(stdout); return 0; }
        if (strcmp(argv[i], "--version") == 0) { cli_print_version("navctl-node"); return 0; }
        if (strcmp(argv[i], "--quiet") == 0) { o.cli.quiet = 1; continue; }
        if (cli_opt(argc, argv, &i, "--mode", &v) != 0) continue; /* track (checked above) */
        if ((r = node_opt_tracker(argc, argv, &i, NULL, &cfg.tracker, reals, 1u)) == 0 &&
            (r = family_cli_opt(argc, argv, &i, &fam)) == 0 &&
            (r = node_opt_protocol(argc, argv, &i, &o.cli)) == 0 &&
            (r = node_opt_can(argc, argv, &i, &o.cli)) == 0) {
            long l;
            if ((r = cli_opt(argc, argv, &i, "--iterations", &v)) != 0) {
                if (r < 0) return bad("missing value for", "--iterations");
                if (!cli_parse_long(v, 1, 1000000L, &l)) return bad("invalid --iterations (1..1000000)", v);
                cfg.iterations = (uint32_t)l;
            } else if ((r = node_ext_opt(argc, argv, &i, &g_ext)) != 0) {
                if (r < 0) return NODE_EXIT_USAGE;
            } else {
                return bad("unknown option", argv[i]);
            }
        }
        if (r < 0) return NODE_EXIT_USAGE;
    }

    const char *param = NULL;
    navctl_status_t s = node_validate(&cfg, &param);
    if (s != NAVCTL_OK) return node_invalid(s, param);
    const bool family = family_cli_active(&fam);
    mfacf_config_t fc;
    if (family) {
        const int frc = family_cli_config(&fam, &cfg.tracker, &fc);
        if (frc != 0) return frc;
        if (g_ext.save_state != NULL || g_ext.load_state != NULL)
            return bad("--save-state / --load-state hold section 1's learned state: not with "
                       "--form pfdl|ffdl|mimo or --q", NULL);
    }
    int tn = snprintf(o.config_text, sizeof o.config_text, "%s;K=%" PRIu32 ";iterations=%"
                      PRIu32 ";experiment=%s", NAVCTL_TRACK_CONFIG_TAG, cfg.tracker.K,
                      cfg.iterations, o.cli.experiment_id);
    if (family && tn >= 0) tn = family_cli_text(&fam, &fc, o.config_text, sizeof o.config_text, tn);
    if (tn < 0 || (size_t)tn >= sizeof o.config_text) return bad("configuration text too long", NULL);
    cfg.config_hash = node_fnv1a64(o.config_text, (uint32_t)tn);
    s = family ? node_configure_family(&g_node, &cfg, &fc, &g_family) : node_configure(&g_node, &cfg);
    if (s != NAVCTL_OK) {
        if (family) {
            fprintf(stderr, "navctl-node: %s\n", mfacf_status_str(s));
            return NODE_EXIT_USAGE;
        }
        return node_refused(s);
    }
    const int ext_rc = node_ext_prepare(&g_ext, &g_node); /* learned state: before the loop */
    if (ext_rc != 0) return ext_rc;

    node_transport_t tp;
    int code;
    uint32_t rx_dropped = 0u;
    if (o.cli.can) {
        if (!node_can_open(&g_can, &o.cli)) return NODE_EXIT_TRANSPORT;
        can_port_transport(&g_can, &tp);
        node_ext_transport(&g_ext, &tp, can_port_pump_now, &g_can); /* real-time mode wraps it */
        code = node_run(&g_node, &tp, on_event, &o);
        code = node_can_finish(&g_can, &o.cli, code, "safe command u = 0 sent", false, NULL, &rx_dropped);
    } else {
        lcm_port_t *lcm = lcm_port_open("navctl-node", o.cli.url, o.cli.log_path, LCM_PORT_TRACK);
        if (lcm == NULL) return NODE_EXIT_TRANSPORT;
        lcm_port_transport(lcm, &tp);
        node_ext_transport(&g_ext, &tp, lcm_port_pump_now, lcm); /* real-time mode wraps it */
        code = node_run(&g_node, &tp, on_event, &o);
        code = node_lcm_finish(lcm, &o.cli, code, "safe command u = 0 sent", false, &rx_dropped);
    }
    code = node_ext_finish(&g_ext, &g_node, code); /* real-time report, --save-state */

    printf("status %s law %s alpha %.17g iterations_done %" PRIu32 " final_mse %.17g hash %016"
           PRIx64 "\n", status_word(code), law_name(&g_node), (double)cfg.tracker.alpha,
           g_node.iterations_done, g_node.iterations_done > 0u ? (double)g_node.last_mse : 0.0,
           cfg.config_hash);
    node_print_counters(&g_node.s.counters, rx_dropped);
    return code;
}
