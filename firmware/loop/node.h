/*
 * node.h - the node's tracking mode: the ILC-MFAC tracker (firmware/core/mfac) as a task of the
 * lockstep session (firmware/loop/session.h). A pure function of (state, decoded input, time)
 * -> (state, outputs): no I/O, no heap, no globals: the same code runs over LCM, over CAN, on an
 * MCU and in a unit test with no transport.
 *
 * Protocol (the session's, with these requests):
 *   START(hash, iterations, K)            -> ACK(plant hash, code)     hash mismatch: STOP(6)
 *   BEGIN_ITERATION(n)                    -> state(n, k = 1)
 *   command(n, k, u[k])          k = 1..K -> state(n, k + 1)
 *   END_ITERATION(n, mse, max_abs_e)      -> ACK          then BEGIN_ITERATION(n + 1) or STOP(0)
 *   STOP(exit code)                       -> ACK          the node is done
 * Re-sends, time-out (safe command u = 0, STOP(4)) and sequence numbers: session.h. A diverged
 * y (non-finite or |y| > diverge_limit) makes the node send the safe command, then STOP(3).
 */
#ifndef NAVCTL_NODE_H
#define NAVCTL_NODE_H

#include <stdbool.h>
#include <stdint.h>

#include "mfac.h"
#include "mfacf.h"
#include "navctl.h"
#include "session.h"
#include "transport.h"

/* What the node runs (the planner and navigation modes have their own configurations). */
typedef enum { NODE_MODE_TRACK = 0 } node_mode_t;

typedef struct {
    node_mode_t mode;
    mfac_config_t tracker;        /* NODE_MODE_TRACK */
    uint32_t iterations;          /* iterations to run, >= 1 */
    navctl_real_t diverge_limit;  /* |y| above this ends the run as diverged, > 0 */
    uint64_t config_hash;         /* this end's configuration hash (node_fnv1a64 of its text) */
    uint32_t seq0;                /* sequence number of the first request (any value) */
    int64_t resend_us;            /* re-send period while waiting, > 0, microseconds */
    int64_t timeout_us;           /* plant lost after this long without the answer, > 0, us */
} node_config_t;

/* A controller of the MFAC family (SPEC 6) run by the tracking task in place of section 1's
 * tracker (node_configure_family; firmware/loop/node_family.c for mfacf). ctl is caller-owned. */
typedef struct {
    /* u[m] from y[m] and yd_next[m] (step k of the iteration) */
    navctl_status_t (*step)(void *ctl, const navctl_real_t *y, const navctl_real_t *yd_next,
                            navctl_real_t *u);
    /* ends the iteration with y[K+1] (m values): the metrics over all channels and per channel */
    navctl_status_t (*end_iteration)(void *ctl, const navctl_real_t *y_last, navctl_real_t *mse,
                                     navctl_real_t *max_abs_e, navctl_real_t *mse_ch);
} node_controller_ops_t;

/* Node state: caller-owned (about 33 kB with the tracker); set up by node_configure. */
typedef struct {
    node_config_t cfg;
    node_session_t s;          /* the lockstep session (seq, request, counters, exit code) */
    uint32_t iteration;        /* current iteration n, 1-based */
    uint32_t k;                /* k of the state expected next */
    navctl_real_t last_y;      /* latest y received */
    navctl_real_t last_mse;    /* metrics of the latest ended iteration */
    navctl_real_t last_max_abs_e;
    uint32_t iterations_done;
    navctl_status_t tracker_status; /* last tracker error (NODE_EV_TRACKER_ERROR) */
    mfac_t tracker;
    bool configured;
    /* the family (node_configure_family); NULL: section 1's tracker above */
    const node_controller_ops_t *family;
    void *family_ctl;
    uint32_t m;                /* channels: 1 (messages TRACK_STATE/CMD) or 2..4 (*_M) */
    navctl_real_t last_mse_ch[NODE_M_MAX]; /* per-channel MSE of the latest ended iteration */
} node_t;

/* Checks cfg; NAVCTL_OK, else an error code and *param = the invalid parameter's name
 * ("iterations", "diverge_limit", "resend", "timeout", "mode" or the tracker's names). */
navctl_status_t node_validate(const node_config_t *cfg, const char **param);

/* Validates cfg and sets nd up in NODE_IDLE. On error nd is left unchanged. */
navctl_status_t node_configure(node_t *nd, const node_config_t *cfg);

/* As node_configure, with a controller of the MFAC family (SPEC 6) in place of cfg->tracker:
 * the task steps fam (m channels: m >= 2 uses the m-channel messages) through ops on ctl, the
 * caller-owned controller already configured for K = cfg->tracker.K. m: 1..NODE_M_MAX.
 * NAVCTL_E_RANGE (param "m") for another m; on error nd is left unchanged. */
navctl_status_t node_configure_controller(node_t *nd, const node_config_t *cfg,
                                          const node_controller_ops_t *ops, void *ctl, uint32_t m);

/* The family's controller (firmware/core/mfacf) on the tracking task: validates fam (its K,
 * law and section-1 parameters replace cfg->tracker's), configures *ctl with it and nd as
 * node_configure_controller. Errors: node_validate's or mfacf_validate's (NAVCTL_E_P_* of the
 * family: mfacf_status_param names it); nd and ctl unchanged on error. */
navctl_status_t node_configure_family(node_t *nd, const node_config_t *cfg,
                                      const mfacf_config_t *fam, mfacf_t *ctl);

/* The state machine. in: NULL or NODE_MSG_NONE = time passed; NODE_MSG_BEGIN = begin the run
 * (sends START); RUN / TRACK_STATE / MALFORMED = a received message. now_us: monotonic time.
 * Fills *out with the messages to send (in order) and the event; never fails on bad input:
 * unusable inputs are counted and ignored. */
void node_step(node_t *nd, const node_msg_t *in, int64_t now_us, node_output_t *out);

/* Time at which node_step must next be called with no input (INT64_MAX: only inputs matter). */
int64_t node_deadline_us(const node_t *nd);

/* True once the run is over (NODE_DONE). */
bool node_is_done(const node_t *nd);

/* The run's exit code (NODE_EXIT_*), -1 while not done. */
int node_exit_code(const node_t *nd);

/* Fills *st with the node's phase, position and counters. */
void node_get_status(const node_t *nd, node_status_msg_t *st);

/* Called by node_run after every node_step that reported an event (may be NULL). */
typedef void (*node_event_fn)(void *ctx, const node_t *nd, node_event_t ev);

/* Drives nd over transport tp until the run is done: begins the run, waits for inputs until
 * each deadline, steps, sends the outputs. Returns the exit code (NODE_EXIT_TRANSPORT when
 * tp reports an error: the node then tries to send the safe command and STOP once). */
int node_run(node_t *nd, const node_transport_t *tp, node_event_fn on_event, void *ctx);

#endif /* NAVCTL_NODE_H */
