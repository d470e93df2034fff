/*
 * node_nav.h - the node's navigation mode: plan with the APF on the map (phase 1), then drive
 * the plan with two ILC-MFAC channels (x, y), or one 2 x 2 MIMO controller, over N laps
 * (phase 2). A pure function of
 * (state, decoded input, time) -> (state, outputs): no I/O, no heap, no globals.
 *
 * Protocol (one request outstanding; the answer carries the request's seq):
 *   phase 1 (firmware/loop/node_plan, unchanged: the plant answers sensing queries at the
 *   planner's position from its map, the robot does not move):
 *     START(hash, J, dim) -> ACK;  BEGIN_ITERATION(1) -> planner state (j = 0, the start);
 *     planner command(j, next, MOVING) -> planner state at next;  final planner command
 *     (REACHED) -> planner state.  A plan that does not reach the goal ends the run as in
 *     planner mode (STOP(1)); a reached plan is not stopped: phase 2 follows.
 *   phase 2, per lap n = 1..N:
 *     BEGIN_ITERATION(n)     -> nav state(n, k = 1): the plant puts the robot back at the start
 *     nav command(n, k)      -> nav state(n, k + 1)       k = 1..K
 *     END_ITERATION(n, mse_x + mse_y, max error) -> ACK   (a lap report is published first)
 *   STOP(code) -> ACK.
 * Reference: the planned path (start, reported positions, goal) resampled by arc length into
 * K+1 samples per axis (firmware/core/resample); each channel sees y = position - start and
 * yd = reference - start, so every lap starts at y[1] = 0. The command's setpoint is
 * reference[k+1] + u[k] with reference feed-forward (default), else start + u[k].
 * Actuator limit (u_max > 0): |u| <= u_max per axis through mfac_saturate (no windup).
 * Controller (cfg.ctrl): NULL, the default, is two section-1 channels (mfac, cfg.tracker);
 * node_nav_family_ctrl (node_nav_family.h) is a form of the SPEC 6 family (mfacf, cfg.family):
 * pfdl, ffdl or mimo m = 1 as one controller per axis, mimo m = 2 as one 2 x 2 controller
 * (inputs u_x, u_y; outputs the x, y errors above), each optionally with the ILC Q-filter. The
 * controller is reached only through cfg.ctrl, so an image that never names the family's
 * controller links none of firmware/core/mfacf*.
 * Safety: a state with the collision flag, or a clearance below clearance_margin, sends the
 * safe command (SAFETY: the robot stops and holds), publishes the lap report with its status
 * and STOP(NODE_NAV_EXIT_SAFETY) (event NODE_EV_SAFETY_STOP). Non-finite positions or a refused
 * tracker step: safe command (ERROR), STOP(3). Plant lost, re-sends, duplicates, stale answers,
 * mismatch: the session's (session.h). Both phases run in one session: phase 1 is the planner's
 * task (node_plan_ops, node_plan_answer), and a reached plan hands over to lap 1 in place of the
 * planner's STOP.
 */
#ifndef NAVCTL_NODE_NAV_H
#define NAVCTL_NODE_NAV_H

#include <stdbool.h>
#include <stdint.h>

#include "mfac.h"
#include "mfacf.h"
#include "navctl.h"
#include "session.h"
#include "node_plan.h"
#include "resample.h"
#include "transport.h"

/* Exit code of a run ended by the safety stop (clearance below the margin or a collision). */
#define NODE_NAV_EXIT_SAFETY 7

/* Path capacity (points: start, one per planner move, goal): J + 2 must fit. */
#ifndef NODE_NAV_PATH_CAPACITY
#define NODE_NAV_PATH_CAPACITY 1024u
#endif

/* Steps per lap capacity (the tracker's). */
#define NODE_NAV_K_CAPACITY MFAC_K_CAPACITY

struct node_nav;
struct node_nav_config;

/* A phase-2 controller: the two axes' tracker(s) behind one interface. Every function returns
 * NAVCTL_OK or an error code; on error the run ends with the tracker-error stop. */
typedef struct {
    /* Checks the controller's part of cfg (tracker, family); *param names a bad parameter. */
    navctl_status_t (*validate)(const struct node_nav_config *cfg, const char **param);
    /* Sets the controller state of nn up for lap 1 from cfg (already validated). */
    navctl_status_t (*configure)(struct node_nav *nn, const struct node_nav_config *cfg);
    /* Step k of both axes: y[k] and yd[k+1] (x, y) in, u[k] (x, y) out, limited to |u| <= u_max
     * per axis when u_max > 0 (no windup); bit i of *saturated set when axis i was limited. */
    navctl_status_t (*step)(struct node_nav *nn, const navctl_real_t y[2],
                            const navctl_real_t yd_next[2], navctl_real_t u_max,
                            navctl_real_t u[2], uint8_t *saturated);
    /* Ends the lap with y[K+1] (x, y): per axis MSE (sum over k = 2..K+1 of e*e, in order, / K)
     * and max |e|. */
    navctl_status_t (*end_lap)(struct node_nav *nn, const navctl_real_t y[2],
                               navctl_real_t mse[2], navctl_real_t max_abs_e[2]);
} node_nav_ctrl_ops_t;

typedef struct node_nav_config {
    node_plan_config_t plan;      /* planner task (dim 2); its hash, seq0, resend, timeout are
                                     taken from this structure's fields below */
    mfac_config_t tracker;        /* both channels (K = steps per lap); with the family's
                                     controller its section-1 parameters, law and K */
    const node_nav_ctrl_ops_t *ctrl; /* NULL: two section-1 channels; else the controller */
    mfacf_config_t family;        /* the family's form, structure, vectors and q (used by
                                     node_nav_family_ctrl; its section-1 fields are tracker's) */
    uint32_t laps;                /* N >= 1 */
    rs_profile_t profile;         /* time law of the reference */
    bool ref_feedforward;         /* setpoint = reference + u (else start + u) */
    navctl_real_t u_max;          /* actuator limit per axis, m; 0 = off */
    navctl_real_t clearance_margin; /* safety stop below this clearance, m (>= 0) */
    navctl_real_t diverge_limit;  /* |position - start| above this: error stop, m (> 0) */
    uint64_t config_hash;
    uint32_t seq0;
    int64_t resend_us;            /* > 0 */
    int64_t timeout_us;           /* > 0 */
} node_nav_config_t;

/* Navigation node state: caller-owned (about 300 kB in double: the controllers' state, 265 kB
 * for two mfacf_t at the default capacities (the two mfac_t share it), the path, the reference). */
typedef struct node_nav {
    node_nav_config_t cfg;
    int stage;                    /* 0 planning, 1 tracking, 2 over */
    node_plan_t planner;          /* phase 1 */
    uint32_t n_path;
    navctl_real_t path[NODE_NAV_PATH_CAPACITY][2];
    navctl_real_t ref_x[NODE_NAV_K_CAPACITY + 1u];  /* samples k = 1..K+1 */
    navctl_real_t ref_y[NODE_NAV_K_CAPACITY + 1u];
    navctl_real_t start[2];
    navctl_real_t path_length;
    node_plan_result_t plan_result; /* the plan's result published at the hand-over */
    node_session_t s;             /* the session of both phases */
    uint32_t lap;                 /* current lap n */
    uint32_t k;                   /* k of the state expected next */
    navctl_real_t pos[2];         /* latest position */
    node_nav_lap_t cur;           /* report of the current lap */
    node_nav_lap_t last_lap;      /* report of the latest ended or stopped lap */
    uint32_t laps_done;
    uint32_t collisions;          /* states with the collision flag (all laps) */
    navctl_real_t min_clearance;  /* over all laps driven */
    navctl_status_t tracker_status;
    node_counters_t counters;     /* inputs kept out of the session: those of no planner kind
                                     during phase 1 (malformed ones too), any after the end */
    union {                       /* the controller's state (cfg.ctrl): */
        mfac_t trk[2];            /*   section 1: one channel per axis */
        mfacf_t fam[2];           /*   the family: one per axis, or fam[0] for both (mimo m = 2) */
    };
    bool configured;
} node_nav_t;

/* Checks cfg; NAVCTL_OK, else a code and *param = the parameter's name ("laps", "margin",
 * "u_max", "profile", "diverge_limit", "dim", "J", the planner's or the tracker's names). */
navctl_status_t node_nav_validate(const node_nav_config_t *cfg, const char **param);

/* Validates cfg and sets nn up (planner configured, trackers empty). nn unchanged on error. */
navctl_status_t node_nav_configure(node_nav_t *nn, const node_nav_config_t *cfg);

/* The state machine (as node_plan_step): in NULL or NONE = time passed. Never fails. */
void node_nav_step(node_nav_t *nn, const node_msg_t *in, int64_t now_us, node_output_t *out);

/* Time of the next call without input (INT64_MAX: none). */
int64_t node_nav_deadline_us(const node_nav_t *nn);

/* True once the run is over. */
bool node_nav_is_done(const node_nav_t *nn);

/* The exit code (NODE_EXIT_* or NODE_NAV_EXIT_SAFETY), -1 while running. */
int node_nav_exit_code(const node_nav_t *nn);

/* Phase, lap, k and the counters of both phases summed. */
void node_nav_get_status(const node_nav_t *nn, node_status_msg_t *st);

/* Callback after each step with an event (may be NULL). */
typedef void (*node_nav_event_fn)(void *ctx, const node_nav_t *nn, node_event_t ev);

/* Drives nn over tp until done; returns the exit code (transport error: safe command and STOP
 * tried once, NODE_EXIT_TRANSPORT). */
int node_nav_run(node_nav_t *nn, const node_transport_t *tp, node_nav_event_fn on_event,
                 void *ctx);

#endif /* NAVCTL_NODE_NAV_H */
