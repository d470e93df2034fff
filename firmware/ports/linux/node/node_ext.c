/* node_ext.c - real-time and learned-state options of navctl-node (see node_ext.h). */
#include "node_ext.h"

#include <string.h>

#include "cli.h"
#include "learned.h"

#define PROG "navctl-node"

void node_ext_init(node_ext_t *x)
{
    memset(x, 0, sizeof *x);
    x->rt.period_us = 0;
    x->rt.rt_priority = 0;
    x->rt.cpu = -1;
    x->rt.lock_memory = true;
}

void node_ext_usage(FILE *f)
{
    fprintf(f,
        "real-time mode and learned state (track mode):\n"
        "  --period-us N                    real-time mode: act on absolute deadlines every N us\n"
        "                                   (1..10000000), computing from the latest state;\n"
        "                                   counts late samples and overruns, prints a jitter\n"
        "                                   histogram and p50/p99/max at the end\n"
        "  --rt-priority P                  with --period-us: SCHED_FIFO priority 1..99 (falls\n"
        "                                   back to the default scheduler when not permitted)\n"
        "  --cpu C                          with --period-us: pin the node to CPU C\n"
        "  --no-mlock                       with --period-us: do not lock memory (mlockall)\n"
        "  --rt-report FILE                 with --period-us: also write the figures as JSON\n"
        "  --save-state FILE                at the end of a completed run, save the tracker's\n"
        "                                   learned state (ILC memory; atomic write)\n"
        "  --load-state FILE                at start, continue from a saved learned state\n"
        "                                   (refused, exit 2, if corrupted or made with another\n"
        "                                   law, K or tracker parameters)\n");
}

static int missing(const char *name)
{
    fprintf(stderr, PROG ": missing value for: %s\n(" PROG " --help lists the options)\n", name);
    return -1;
}

static int invalid(const char *what, const char *v)
{
    fprintf(stderr, PROG ": invalid %s: %s\n(" PROG " --help lists the options)\n", what, v);
    return -1;
}

int node_ext_opt(int argc, char **argv, int *i, node_ext_t *x)
{
    const char *v = NULL;
    long l;
    int r;
    if (strcmp(argv[*i], "--no-mlock") == 0) {
        x->rt.lock_memory = false;
        return 1;
    }
    if ((r = cli_opt(argc, argv, i, "--period-us", &v)) != 0) {
        if (r < 0) return missing("--period-us");
        if (!cli_parse_long(v, 1, 10000000L, &l)) return invalid("--period-us (1..10000000)", v);
        x->rt.period_us = (int64_t)l;
        return 1;
    }
    if ((r = cli_opt(argc, argv, i, "--rt-priority", &v)) != 0) {
        if (r < 0) return missing("--rt-priority");
        if (!cli_parse_long(v, 1, 99, &l)) return invalid("--rt-priority (1..99)", v);
        x->rt.rt_priority = (int)l;
        x->rt_prio_given = true;
        return 1;
    }
    if ((r = cli_opt(argc, argv, i, "--cpu", &v)) != 0) {
        if (r < 0) return missing("--cpu");
        if (!cli_parse_long(v, 0, 1023, &l)) return invalid("--cpu (0..1023)", v);
        x->rt.cpu = (int)l;
        x->rt_prio_given = true;
        return 1;
    }
    if ((r = cli_opt(argc, argv, i, "--rt-report", &v)) != 0) {
        if (r < 0) return missing("--rt-report");
        char why[160];
        if (!cli_output_ok(v, why, sizeof why)) { /* checked before the run: exit 2 */
            fprintf(stderr, PROG ": --rt-report %s: %s\n", v, why);
            return -1;
        }
        x->rt_report = v;
        return 1;
    }
    if ((r = cli_opt(argc, argv, i, "--save-state", &v)) != 0) {
        if (r < 0) return missing("--save-state");
        if (v[0] == '\0') return invalid("--save-state (empty path)", v);
        x->save_state = v;
        return 1;
    }
    if ((r = cli_opt(argc, argv, i, "--load-state", &v)) != 0) {
        if (r < 0) return missing("--load-state");
        if (v[0] == '\0') return invalid("--load-state (empty path)", v);
        x->load_state = v;
        return 1;
    }
    return 0;
}

int node_ext_prepare(node_ext_t *x, node_t *nd)
{
    if (x->rt.period_us == 0 && (x->rt_prio_given || x->rt_report != NULL)) {
        fprintf(stderr, PROG ": --rt-priority, --cpu and --rt-report need --period-us\n");
        return NODE_EXIT_USAGE;
    }
    if (x->rt.period_us > 0) {
        const char *param = NULL;
        if (rt_validate(&x->rt, &param) != 0) {
            fprintf(stderr, PROG ": invalid parameter %s\n", param ? param : "?");
            return NODE_EXIT_USAGE;
        }
    }
    if (x->save_state != NULL && !learned_path_writable(PROG, x->save_state)) return NODE_EXIT_USAGE;
    if (x->load_state != NULL) {
        if (learned_load_file(PROG, &nd->tracker, x->load_state) != NAVCTL_OK) {
            fprintf(stderr, PROG ": not started\n");
            return NODE_EXIT_USAGE;
        }
        fprintf(stderr, PROG ": learned state loaded from %s (%u iterations learned)\n",
                x->load_state, (unsigned)mfac_iterations_done(&nd->tracker));
    }
    return 0;
}

void node_ext_transport(node_ext_t *x, node_transport_t *tp, rt_pump_fn pump, void *pump_ctx)
{
    if (x->rt.period_us <= 0) return;
    rt_setup(PROG, &x->rt, &x->rt_stats);
    const node_transport_t inner = *tp;
    rt_wrap(&x->rt_state, &x->rt, &inner, pump, pump_ctx, &x->rt_stats, tp);
}

int node_ext_finish(node_ext_t *x, const node_t *nd, int code)
{
    if (x->rt.period_us > 0) {
        rt_print_report(stdout, &x->rt, &x->rt_stats);
        if (x->rt_report != NULL && !rt_write_json(x->rt_report, &x->rt, &x->rt_stats)) {
            fprintf(stderr, PROG ": --rt-report %s: cannot write the real-time report\n", x->rt_report);
            if (code == NODE_EXIT_DONE) code = NODE_EXIT_USAGE; /* an output, not the transport */
        }
    }
    if (x->save_state != NULL) {
        if (code != NODE_EXIT_DONE) {
            fprintf(stderr, PROG ": --save-state %s: not saved: the run did not complete (exit %d)\n",
                    x->save_state, code);
        } else if (learned_save_file(PROG, &nd->tracker, x->save_state) != NAVCTL_OK) {
            code = NODE_EXIT_USAGE; /* the output path failed (checked at start): not the transport */
        }
    }
    fflush(stdout);
    return code;
}
