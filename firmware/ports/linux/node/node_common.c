/* node_common.c - what navctl-node's modes share (see node_common.h). */
#include "node_common.h"

#include <inttypes.h>
#include <string.h>

#include "channels.h"
#include "cli.h"
#include "lcm_port.h"
#include "lcm_url.h"
#include "scenario.h"

void node_cli_init(node_cli_t *o, const char *mode, int64_t *resend_us, int64_t *timeout_us,
                   uint32_t *seq0)
{
    memset(o, 0, sizeof *o);
    o->mode = mode;
    o->experiment_id = "";
    o->ifname = "vcan0";
    o->resend_us = resend_us;
    o->timeout_us = timeout_us;
    o->seq0 = seq0;
}

int node_usage_error(const char *mode, const char *msg, const char *arg)
{
    fprintf(stderr, "navctl-node: %s%s%s\n", msg, arg ? ": " : "", arg ? arg : "");
    if (mode == NULL)
        fprintf(stderr, "(navctl-node --help lists the options)\n");
    else
        fprintf(stderr, "(navctl-node --mode %s --help lists the options)\n", mode);
    return NODE_EXIT_USAGE;
}

/* -1 after reporting the usage error (the option groups' return value). */
static int fail_mode(const char *mode, const char *msg, const char *arg)
{
    (void)node_usage_error(mode, msg, arg);
    return -1;
}

static int fail(const node_cli_t *o, const char *msg, const char *arg)
{
    return fail_mode(o->mode, msg, arg);
}

/* --name MS (1..3600000) into *dst in microseconds; as the option groups. */
static int opt_ms(int argc, char **argv, int *i, const node_cli_t *o, const char *name,
                  const char *invalid, int64_t *dst)
{
    const char *v = NULL;
    long l;
    const int r = cli_opt(argc, argv, i, name, &v);
    if (r == 0) return 0;
    if (r < 0) return fail(o, "missing value for", name);
    if (!cli_parse_long(v, 1, 3600000L, &l)) return fail(o, invalid, v);
    *dst = (int64_t)l * 1000;
    return 1;
}

int node_opt_protocol(int argc, char **argv, int *i, node_cli_t *o)
{
    const char *v = NULL;
    long l;
    int r;
    if ((r = opt_ms(argc, argv, i, o, "--resend-ms", "invalid --resend-ms (1..3600000)",
                    o->resend_us)) != 0) {
        return r;
    }
    if ((r = opt_ms(argc, argv, i, o, "--timeout-ms", "invalid --timeout-ms (1..3600000)",
                    o->timeout_us)) != 0) {
        return r;
    }
    if ((r = cli_opt(argc, argv, i, "--seq0", &v)) != 0) {
        if (r < 0) return fail(o, "missing value for", "--seq0");
        if (!cli_parse_long(v, 0, 4294967295L, &l)) return fail(o, "invalid --seq0 (0..4294967295)", v);
        *o->seq0 = (uint32_t)l;
    } else if ((r = cli_opt(argc, argv, i, "--lcm-url", &v)) != 0) {
        if (r < 0) return fail(o, "missing value for", "--lcm-url");
        char provider[16];
        const char *resolved = navctl_lcm_url_resolve(v); /* '' means $LCM_DEFAULT_URL, ... */
        if (!navctl_lcm_url_provider(resolved, provider, sizeof provider)) {
            fprintf(stderr, "navctl-node: invalid --lcm-url '%s'%s%s%s: not PROVIDER://NETWORK with "
                    "PROVIDER udpm, mpudpm, tcpq, memq or file\n", v, resolved != v ? " (resolved to '" : "",
                    resolved != v ? resolved : "", resolved != v ? "')" : "");
            return -1;
        }
        o->url = v;
    } else if ((r = cli_opt(argc, argv, i, "--log", &v)) != 0) {
        if (r < 0) return fail(o, "missing value for", "--log");
        char why[160];
        if (!cli_output_ok(v, why, sizeof why)) { /* checked before the run: exit 2 */
            fprintf(stderr, "navctl-node: --log %s: %s\n", v, why);
            return -1;
        }
        o->log_path = v;
    } else if ((r = cli_opt(argc, argv, i, "--experiment-id", &v)) != 0) {
        if (r < 0) return fail(o, "missing value for", "--experiment-id");
        if (strlen(v) > 128u || strpbrk(v, ";=\n") != NULL)
            return fail(o, "invalid --experiment-id (at most 128 characters, no ; = or newline)", v);
        o->experiment_id = v;
    }
    return r;
}

int node_opt_can(int argc, char **argv, int *i, node_cli_t *o)
{
    const char *v = NULL;
    int r;
    if ((r = cli_opt(argc, argv, i, "--transport", &v)) != 0) {
        if (r < 0) return fail(o, "missing value for", "--transport");
        if (strcmp(v, "lcm") != 0 && strcmp(v, "can") != 0) return fail(o, "invalid --transport (lcm|can)", v);
        o->can = strcmp(v, "can") == 0;
    } else if ((r = cli_opt(argc, argv, i, "--ifname", &v)) != 0) {
        if (r < 0) return fail(o, "missing value for", "--ifname");
        if (v[0] == '\0' || strlen(v) >= CAN_PORT_IFNAME_MAX) return fail(o, "invalid --ifname (1..15 characters)", v);
        o->ifname = v;
    } else if ((r = cli_opt(argc, argv, i, "--can-profile", &v)) != 0) {
        if (r < 0) return fail(o, "missing value for", "--can-profile");
        if (!can_profile_parse(v, &o->can_profile)) return fail(o, "invalid --can-profile (fd|classic)", v);
    }
    return r;
}

int node_opt_task(int argc, char **argv, int *i, node_cli_t *o)
{
    const char *v = NULL;
    int r;
    if ((r = cli_opt(argc, argv, i, "--task", &v)) != 0) {
        if (r < 0) return fail(o, "missing value for", "--task");
        o->task_path = v;
    } else if ((r = cli_opt(argc, argv, i, "--method", &v)) != 0) {
        if (r < 0) return fail(o, "missing value for", "--method");
        o->method = v;
    } else if ((r = cli_opt(argc, argv, i, "--set", &v)) != 0) {
        if (r < 0) return fail(o, "missing value for", "--set");
        if (o->n_sets >= NODE_MAX_SETS) return fail(o, "too many --set options (at most 64)", v);
        o->sets[o->n_sets++] = v;
    }
    return r;
}

/* One of the n options of opts (as the option groups). */
static int opt_real(int argc, char **argv, int *i, const char *mode, const node_real_opt_t *opts,
                    size_t n)
{
    const char *v = NULL;
    for (size_t j = 0; j < n; ++j) {
        const int r = cli_opt(argc, argv, i, opts[j].name, &v);
        if (r < 0) return fail_mode(mode, "missing value for", opts[j].name);
        if (r > 0) {
            double d;
            if (!cli_parse_double(v, &d)) {
                fprintf(stderr, "navctl-node: invalid parameter %s: not a finite number: '%s'\n",
                        opts[j].name, v);
                return -1;
            }
            *opts[j].dst = (navctl_real_t)d;
            return 1;
        }
    }
    return 0;
}

int node_opt_tracker(int argc, char **argv, int *i, const char *mode, mfac_config_t *t,
                     const node_real_opt_t *extra, size_t n_extra)
{
    const node_real_opt_t gains[] = {
        { "--alpha", &t->alpha }, { "--eta", &t->eta }, { "--rho", &t->rho },
        { "--lambda", &t->lambda }, { "--mu", &t->mu }, { "--beta", &t->beta },
        { "--phi1", &t->phi1 }, { "--eps", &t->eps },
    };
    int r = opt_real(argc, argv, i, mode, gains, sizeof gains / sizeof gains[0]);
    if (r == 0) r = opt_real(argc, argv, i, mode, extra, n_extra);
    if (r != 0) return r;
    const char *v = NULL;
    long l;
    if ((r = cli_opt(argc, argv, i, "--law", &v)) != 0) {
        if (r < 0) return fail_mode(mode, "missing value for", "--law");
        if (strcmp(v, "conventional") == 0) t->law = MFAC_LAW_CONVENTIONAL;
        else if (strcmp(v, "exponential") == 0) t->law = MFAC_LAW_EXPONENTIAL;
        else return fail_mode(mode, "invalid parameter law (conventional|exponential)", v);
    } else if ((r = cli_opt(argc, argv, i, "--K", &v)) != 0) {
        if (r < 0) return fail_mode(mode, "missing value for", "--K");
        if (!cli_parse_long(v, 0, 1000000000L, &l))
            return fail_mode(mode, "invalid parameter K", v);
        t->K = (uint32_t)l;
    }
    return r;
}

void node_usage_protocol(FILE *f)
{
    fprintf(f,
        "protocol and transport:\n"
        "  --lcm-url URL                    LCM URL (default %s; udpm only in a\n"
        "                                   private network namespace)\n"
        "  --transport lcm|can              the plant's bus (default lcm); can: CAN FD frames of\n"
        "                                   msgs/navctl.dbc on a SocketCAN interface\n"
        "  --ifname NAME                    the CAN FD interface for --transport can (default vcan0)\n"
        "  --can-profile fd|classic         --transport can: CAN FD frames (default), or classic\n"
        "                                   CAN (8-byte frames, each message cut into parts)\n"
        "  --log FILE                       the node's own log of every message in and out (LCM\n"
        "                                   event log; candump -L format with --transport can)\n"
        "  --resend-ms N                    re-send the unanswered request every N ms (default 200)\n"
        "  --timeout-ms N                   plant lost after N ms without an answer (default 5000)\n"
        "  --experiment-id ID               experiment identity, part of the hashed configuration\n"
        "                                   (default empty; the plant must be given the same)\n"
        "  --seq0 N                         first sequence number, 0..4294967295 (default 1)\n"
        "  --quiet                          print only the summary lines\n",
        NAVCTL_DEFAULT_LCM_URL);
}

int node_load_task(const node_cli_t *o, const char *why_no_obstacles, const char *need_dim_msg,
                   apf_config_t *planner, navctl_real_t start[3], navctl_real_t goal[3])
{
    apf_method_t method;
    if (!scenario_method(o->method, &method))
        return node_usage_error(o->mode, "--method: unknown method (traditional|gnron|conv_vt|exp_vt)",
                                o->method);
    char err[512];
    scenario_t s;
    if (!scenario_load(o->task_path, &s, err, sizeof err)) {
        fprintf(stderr, "navctl-node: %s: %s\n", o->task_path, err);
        return NODE_EXIT_USAGE;
    }
    int rc = NODE_EXIT_DONE;
    if (s.n_points > 0u || s.n_cyls > 0u) {
        fprintf(stderr, "navctl-node: %s: %s: the node is not given obstacles %s\n", o->task_path,
                s.n_points > 0u ? "points" : "cylinders", why_no_obstacles);
        rc = NODE_EXIT_USAGE;
    }
    if (rc == NODE_EXIT_DONE && need_dim_msg != NULL && s.dim != 2) {
        fprintf(stderr, "navctl-node: %s: dim: %s\n", o->task_path, need_dim_msg);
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
        *planner = s.planner;
        for (int i = 0; i < 3; i++) {
            start[i] = i < s.dim ? s.start[i] : NV_R(0.0);
            goal[i] = i < s.dim ? s.goal[i] : NV_R(0.0);
        }
    }
    scenario_free(&s);
    return rc;
}

int node_invalid(navctl_status_t s, const char *param)
{
    fprintf(stderr, "navctl-node: invalid parameter %s: %s\n", param ? param : "?",
            navctl_status_str(s));
    return NODE_EXIT_USAGE;
}

int node_refused(navctl_status_t s)
{
    fprintf(stderr, "navctl-node: %s\n", navctl_status_str(s));
    return NODE_EXIT_USAGE;
}

uint64_t node_real_bits(navctl_real_t x)
{
    double d = (double)x;
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    return u;
}

int node_config_points(char *buf, size_t n, const char *tag, int dim, const navctl_real_t *start,
                       const navctl_real_t *goal)
{
    int w = snprintf(buf, n, "%s;dim=%d;start=", tag, dim);
    for (int e = 0; e < 2 && w >= 0 && (size_t)w < n; e++) {
        const navctl_real_t *v = e == 0 ? start : goal;
        if (e == 1) w += snprintf(buf + w, n - (size_t)w, ";goal=");
        for (int i = 0; i < dim && w >= 0 && (size_t)w < n; i++)
            w += snprintf(buf + w, n - (size_t)w, "%s%016" PRIx64, i ? "," : "", node_real_bits(v[i]));
    }
    return w >= 0 && (size_t)w < n ? w : -1;
}

bool node_can_open(can_port_t *can, const node_cli_t *o)
{
    can_port_handle_signals();
    return can_port_open_profile(can, "navctl-node", o->ifname, CAN_ROLE_NODE, o->log_path,
                                 o->can_profile) == 0;
}

/* A completed run's code turned into NODE_EXIT_USAGE (its --log output file is incomplete: a
 * failed output, never reported as a transport error). */
static int log_incomplete(int code, bool unreached_ok)
{
    return code == NODE_EXIT_DONE || (unreached_ok && code == NODE_EXIT_UNREACHED)
        ? NODE_EXIT_USAGE : code;
}

int node_can_finish(can_port_t *can, const node_cli_t *o, int code, const char *stopped,
                    bool unreached_ok, const uint32_t *stray, uint32_t *rx_dropped)
{
    if (can_port_interrupted()) fprintf(stderr, "navctl-node: interrupted; %s\n", stopped);
    const can_port_stats_t cs = can->stats;
    if (can_port_close(can) != 0) {
        fprintf(stderr, "navctl-node: the CAN log %s is incomplete\n", o->log_path);
        code = log_incomplete(code, unreached_ok);
    }
    *rx_dropped = cs.rx_dropped;
    printf("can %s rx_frames %" PRIu32 " tx_frames %" PRIu32 " rx_inputs %" PRIu32 " malformed %"
           PRIu32 " crc_errors %" PRIu32 " unknown_id %" PRIu32 " error_frames %" PRIu32
           " enobufs %" PRIu32 " rx_dropped %" PRIu32, o->ifname, cs.rx_frames, cs.tx_frames,
           cs.rx_inputs, cs.malformed, cs.crc_errors, cs.unknown_id, cs.error_frames, cs.enobufs,
           cs.rx_dropped);
    if (stray != NULL) printf(" stray %" PRIu32, *stray);
    if (can->profile == CAN_PROFILE_CLASSIC) {
        const can_seg_stats_t *g = &can->seg_rx.stats;
        printf(" seg_parts %" PRIu32 " seg_messages %" PRIu32 " seg_repeats %" PRIu32
               " seg_format %" PRIu32 " seg_stray %" PRIu32 " seg_gaps %" PRIu32 " seg_lost %"
               PRIu32, g->parts, g->messages, g->repeats, g->format, g->stray, g->gaps, g->lost);
    }
    printf("\n");
    return code;
}

int node_lcm_finish(lcm_port_t *lcm, const node_cli_t *o, int code, const char *stopped,
                    bool unreached_ok, uint32_t *rx_dropped)
{
    if (lcm_port_interrupted()) fprintf(stderr, "navctl-node: interrupted; %s\n", stopped);
    *rx_dropped = lcm_port_stats(lcm).rx_dropped;
    if (!lcm_port_close(lcm)) {
        fprintf(stderr, "navctl-node: the event log %s is incomplete\n", o->log_path);
        code = log_incomplete(code, unreached_ok);
    }
    return code;
}

void node_print_counters(const node_counters_t *c, uint32_t rx_dropped)
{
    printf("counters rx %" PRIu32 " tx %" PRIu32 " resends %" PRIu32 " duplicates %" PRIu32
           " stale %" PRIu32 " unexpected %" PRIu32 " malformed %" PRIu32 " timeouts %" PRIu32
           " rx_dropped %" PRIu32 "\n", c->rx, c->tx, c->resends, c->duplicates, c->stale,
           c->unexpected, c->malformed, c->timeouts, rx_dropped);
}
