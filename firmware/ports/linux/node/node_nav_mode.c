/*
 * node_nav_mode.c - `navctl-node --mode navigate`: plan with the APF against the plant's map
 * (firmware/loop/node_plan through firmware/loop/node_nav), then drive the plan with two
 * ILC-MFAC channels over N laps, in lockstep with the mecanum robot plant over LCM
 * (lcm_port.c: subscriptions, codecs, event log). Exit: 0 done, 1 plan did not reach the goal, 2 bad option or
 * configuration, 3 tracker error, 4 plant lost, 5 transport error (or interrupted),
 * 6 configuration mismatch, 7 safety stop (clearance below the margin or collision).
 */
#include "node_nav_mode.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "channels.h"
#include "cli.h"
#include "lcm_port.h"
#include "node_nav.h"
#include "scenario.h"

static node_nav_t g_nav; /* ~120 kB: static storage, owned by this port */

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
    char config_text[768];
} nav_opts_t;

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
    if (!lcm_port_open_nav("navctl-node", o.url, o.log_path)) {
        (void)lcm_port_close();
        return NODE_EXIT_TRANSPORT;
    }
    node_nav_transport_t tp;
    lcm_port_nav_transport(&tp);
    int code = node_nav_run(&g_nav, &tp, on_event, &o);
    if (lcm_port_interrupted()) fprintf(stderr, "navctl-node: interrupted; the robot was stopped\n");
    if (!lcm_port_close()) {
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
           c->unexpected, c->malformed, c->timeouts, lcm_port_stats().rx_dropped);
    return code;
}
