/*
 * node_ext.h - navctl-node's real-time mode and learned-state options (track mode), kept
 * apart from node_main.c: option parsing, the checks before the loop (load the learned
 * state), the transport wrapping (rt.h) and the work after the loop (reports, save).
 */
#ifndef NAVCTL_NODE_EXT_H
#define NAVCTL_NODE_EXT_H

#include <stdbool.h>
#include <stdio.h>

#include "node.h"
#include "rt.h"

typedef struct {
    rt_config_t rt;            /* rt.period_us == 0: lockstep (no real-time mode) */
    const char *rt_report;     /* --rt-report FILE (JSON), or NULL */
    const char *save_state;    /* --save-state FILE, or NULL */
    const char *load_state;    /* --load-state FILE, or NULL */
    bool rt_prio_given;        /* --rt-priority or --cpu given (need --period-us) */
    rt_t rt_state;             /* the wrapped transport (real-time mode) */
    rt_stats_t rt_stats;
} node_ext_t;

/* Sets the defaults (lockstep, no state files). */
void node_ext_init(node_ext_t *x);

/* Prints the options' help lines. */
void node_ext_usage(FILE *f);

/* If argv[*i] is one of these options, takes it (and its value): 1; a bad or missing value:
 * -1 with a message on stderr; not one of them: 0. */
int node_ext_opt(int argc, char **argv, int *i, node_ext_t *x);

/* Before any transport is opened: checks the options and loads --load-state into nd's
 * tracker. 0, or NODE_EXIT_USAGE with the reason on stderr. */
int node_ext_prepare(node_ext_t *x, node_t *nd);

/* After the port is open: in real-time mode applies mlockall / SCHED_FIFO / affinity and
 * replaces *tp by the real-time transport wrapping it (pump: the port's input pump). */
void node_ext_transport(node_ext_t *x, node_transport_t *tp, rt_pump_fn pump, void *pump_ctx);

/* After node_run: prints (and writes) the real-time report, saves --save-state when the run
 * was done. Returns the exit code: code, or NODE_EXIT_TRANSPORT if a file could not be written. */
int node_ext_finish(node_ext_t *x, const node_t *nd, int code);

#endif /* NAVCTL_NODE_EXT_H */
