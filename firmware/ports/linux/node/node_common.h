/*
 * node_common.h - what navctl-node's three modes (node_main.c: track, node_plan_mode.c: plan,
 * node_nav_mode.c: navigate) share: the usage error, the option groups they parse alike
 * (protocol, CAN transport, task, tracker), the task loader, the validation messages, the
 * hashed configuration text's coordinates, the tear-down after a run and the summary lines.
 */
#ifndef NAVCTL_NODE_COMMON_H
#define NAVCTL_NODE_COMMON_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "apf.h"
#include "can_port.h"
#include "lcm_port.h"
#include "mfac.h"
#include "navctl.h"
#include "node.h"

#define NODE_MAX_SETS 64   /* --set options at the most */

/* The options the modes share (set up by node_cli_init; the destinations of --resend-ms,
 * --timeout-ms and --seq0 are the mode's configuration). */
typedef struct {
    const char *mode;                 /* "plan", "navigate"; NULL: tracking (for the --help hint) */
    const char *url;                  /* --lcm-url (NULL: the default) */
    const char *log_path;             /* --log */
    const char *experiment_id;        /* --experiment-id (default "") */
    int quiet;                        /* --quiet */
    int can;                          /* --transport can */
    const char *ifname;               /* --ifname (default vcan0) */
    can_profile_t can_profile;        /* --can-profile fd|classic (default fd) */
    const char *task_path;            /* --task */
    const char *method;               /* --method */
    const char *sets[NODE_MAX_SETS];  /* --set NAME=VALUE, in order */
    int n_sets;
    int64_t *resend_us;               /* --resend-ms */
    int64_t *timeout_us;              /* --timeout-ms */
    uint32_t *seq0;                   /* --seq0 */
} node_cli_t;

/* A real-valued option: --name V (a finite number) into *dst. */
typedef struct {
    const char *name;
    navctl_real_t *dst;
} node_real_opt_t;

/* Sets o up for mode (NULL: tracking) with the protocol destinations. */
void node_cli_init(node_cli_t *o, const char *mode, int64_t *resend_us, int64_t *timeout_us,
                   uint32_t *seq0);

/* Prints "navctl-node: msg[: arg]" and where the mode's options are listed on stderr; returns
 * NODE_EXIT_USAGE. */
int node_usage_error(const char *mode, const char *msg, const char *arg);

/* Option groups. Each returns 0 when argv[*i] is none of its options, 1 when it took it (and
 * its value), -1 when the value is missing or invalid (reported: exit with NODE_EXIT_USAGE). */
/* --resend-ms --timeout-ms --seq0 --lcm-url --log --experiment-id */
int node_opt_protocol(int argc, char **argv, int *i, node_cli_t *o);
/* --transport lcm|can --ifname --can-profile */
int node_opt_can(int argc, char **argv, int *i, node_cli_t *o);
/* --task --method --set */
int node_opt_task(int argc, char **argv, int *i, node_cli_t *o);
/* --alpha --eta --rho --lambda --mu --beta --phi1 --eps, the n_extra options of extra, --law
 * and --K into t. */
int node_opt_tracker(int argc, char **argv, int *i, const char *mode, mfac_config_t *t,
                     const node_real_opt_t *extra, size_t n_extra);

/* The usage lines of node_opt_protocol and node_opt_can, and --quiet. */
void node_usage_protocol(FILE *f);

/* Loads o->task_path (a task without obstacles: why_no_obstacles says why), checks its dim
 * (need_dim_msg: NULL any, else the reason it must be 2), applies o's --set overrides and
 * --method, validates, and copies the planner, start and goal (zero beyond dim).
 * NODE_EXIT_DONE, or NODE_EXIT_USAGE with the reason on stderr. */
int node_load_task(const node_cli_t *o, const char *why_no_obstacles, const char *need_dim_msg,
                   apf_config_t *planner, navctl_real_t start[3], navctl_real_t goal[3]);

/* "navctl-node: invalid parameter P: why" (a refused validation); returns NODE_EXIT_USAGE. */
int node_invalid(navctl_status_t s, const char *param);

/* "navctl-node: why" (a refused configure); returns NODE_EXIT_USAGE. */
int node_refused(navctl_status_t s);

/* The IEEE-754 bits of x as a double (the hashed configuration's coordinates). */
uint64_t node_real_bits(navctl_real_t x);

/* Writes "<tag>;dim=<dim>;start=<x>,..;goal=<x>,.." (coordinates as 16 hex digits of their
 * bits) into buf; returns its length, or -1 if it does not fit in n bytes. */
int node_config_points(char *buf, size_t n, const char *tag, int dim, const navctl_real_t *start,
                       const navctl_real_t *goal);

/* Opens the CAN FD port of the node on o->ifname (signals handled); false if it failed. */
bool node_can_open(can_port_t *can, const node_cli_t *o);

/* After a run over CAN: "interrupted; <stopped>" when a signal ended it, closes the port (an
 * incomplete log turns a completed run, NODE_EXIT_DONE or with unreached_ok
 * NODE_EXIT_UNREACHED, into NODE_EXIT_USAGE: an output file failed, not the bus), prints the port's summary line (with
 * " stray N" when stray is not NULL) and sets *rx_dropped. Returns the exit code. */
int node_can_finish(can_port_t *can, const node_cli_t *o, int code, const char *stopped,
                    bool unreached_ok, const uint32_t *stray, uint32_t *rx_dropped);

/* As node_can_finish after a run over LCM (lcm_port; no summary line). */
int node_lcm_finish(lcm_port_t *lcm, const node_cli_t *o, int code, const char *stopped,
                    bool unreached_ok, uint32_t *rx_dropped);

/* The summary line of the loop's counters and the port's dropped inputs. */
void node_print_counters(const node_counters_t *c, uint32_t rx_dropped);

#endif
