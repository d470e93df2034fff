/*
 * node_nav.h - the node's navigation mode: plan with the APF on the map (phase 1), then drive
 * the plan with two ILC-MFAC channels (x, y) over N laps (phase 2). A pure function of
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
 * Safety: a state with the collision flag, or a clearance below clearance_margin, sends the
 * safe command (SAFETY: the robot stops and holds), publishes the lap report with its status
 * and STOP(NODE_NAV_EXIT_SAFETY). Non-finite positions or a refused tracker step: safe command
 * (ERROR), STOP(3). Plant lost, re-sends, duplicates, stale answers, mismatch: as node.h.
 */
#ifndef NAVCTL_NODE_NAV_H
#define NAVCTL_NODE_NAV_H

#include <stdbool.h>
#include <stdint.h>

#include "mfac.h"
#include "navctl.h"
#include "node.h"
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

/* Status of a navigation command (same values as navctl.nav_command_t's STATUS_*). */
typedef enum {
    NODE_NAV_CMD_OK = 0,
    NODE_NAV_CMD_SAFE_SAFETY = 1,     /* clearance below the margin or collision: stop */
    NODE_NAV_CMD_SAFE_PLANT_LOST = 2,
    NODE_NAV_CMD_SAFE_STOP = 3,       /* the run ended another way (transport error, ...) */
    NODE_NAV_CMD_SAFE_ERROR = 4       /* non-finite position or tracker error */
} node_nav_cmd_status_t;

/* Status of a lap (same values as navctl.nav_lap_t's LAP_*). */
typedef enum {
    NODE_NAV_LAP_OK = 0,
    NODE_NAV_LAP_SAFETY = 1,          /* stopped: clearance below the margin (no contact) */
    NODE_NAV_LAP_COLLISION = 2,       /* stopped: the robot touched an obstacle (clearance < 0) */
    NODE_NAV_LAP_ERROR = 3            /* stopped: tracker error or non-finite position */
} node_nav_lap_status_t;

/* Plant -> node: the robot at step k of lap n (answering request `seq`). */
typedef struct {
    uint32_t seq;
    int64_t t_us;                 /* simulated time, microseconds */
    uint32_t lap;                 /* n, 1-based */
    uint32_t k;                   /* 1..K+1 */
    navctl_real_t position[2];    /* m (scenario length unit) */
    navctl_real_t clearance;      /* world clearance of position, m (< 0 inside an obstacle) */
    bool collision;               /* clearance < 0 (or contact reported by the plant) */
} node_nav_state_t;

/* Node -> plant: the setpoint for step k of lap n. */
typedef struct {
    uint32_t seq;
    int64_t t_us;                 /* simulated time of the state it answers */
    uint32_t lap;
    uint32_t k;
    navctl_real_t u[2];           /* the tracker outputs (after the limit), m */
    navctl_real_t setpoint[2];    /* position setpoint sent to the robot, m */
    navctl_real_t ref[2];         /* reference sample k+1 (absolute), m */
    node_nav_cmd_status_t status;
    uint8_t saturated;            /* bit 0: x limited, bit 1: y limited */
} node_nav_cmd_t;

/* Node -> anyone: the report of one lap (ended or stopped). */
typedef struct {
    uint32_t seq;
    int64_t t_us;
    uint32_t lap;
    uint32_t K;
    uint32_t steps;               /* states received in this lap (K+1 when complete) */
    node_nav_lap_status_t status;
    navctl_real_t mse[2];         /* SPEC MSE per axis (complete laps; else 0) */
    navctl_real_t max_abs_e[2];
    navctl_real_t min_clearance;  /* minimum clearance of the driven trajectory in this lap */
    uint32_t saturated_steps;     /* commands limited by u_max (either axis) */
} node_nav_lap_t;

typedef enum {
    NODE_NAV_MSG_NONE = 0,
    NODE_NAV_MSG_PLAN,            /* a planner-mode message: in u.plan (both directions) */
    NODE_NAV_MSG_RUN,             /* node_run_msg_t (phase 2 run control, both directions) */
    NODE_NAV_MSG_STATE,           /* node_nav_state_t (input only) */
    NODE_NAV_MSG_CMD,             /* node_nav_cmd_t (output only) */
    NODE_NAV_MSG_LAP,             /* node_nav_lap_t (output only) */
    NODE_NAV_MSG_STATUS,          /* node_status_msg_t (output only) */
    NODE_NAV_MSG_MALFORMED,       /* input only */
    NODE_NAV_MSG_BEGIN            /* input only: begin the run */
} node_nav_msg_kind_t;

/* An input. A port decodes run control and planner states into `plan` (plan.kind RUN or
 * STATE; kind = NODE_NAV_MSG_PLAN for both), navigation states into `nav`. Large (a planner
 * state): ports hand out a pointer to their own. */
typedef struct {
    node_nav_msg_kind_t kind;
    node_plan_in_t plan;
    node_nav_state_t nav;
} node_nav_in_t;

/* An output. */
typedef struct {
    node_nav_msg_kind_t kind;
    union {
        node_plan_msg_t plan;     /* NODE_NAV_MSG_PLAN: run control, planner command, result */
        node_run_msg_t run;
        node_nav_cmd_t cmd;
        node_nav_lap_t lap;
        node_status_msg_t status;
    } u;
} node_nav_msg_t;

typedef struct {
    node_plan_config_t plan;      /* planner task (dim 2); its hash, seq0, resend, timeout are
                                     taken from this structure's fields below */
    mfac_config_t tracker;        /* both channels (K = steps per lap) */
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

#define NODE_NAV_MAX_OUT 8u

typedef struct {
    uint32_t n_msgs;
    node_nav_msg_t msgs[NODE_NAV_MAX_OUT];
    bool resend;                  /* msgs[0] is a re-send */
    node_event_t event;           /* NODE_EV_*; ITERATION_END = a lap ended (or the plan) */
} node_nav_output_t;

/* Navigation node state: caller-owned (about 120 kB: two trackers, the path, the reference). */
typedef struct {
    node_nav_config_t cfg;
    int stage;                    /* 0 planning, 1 tracking, 2 over */
    node_plan_t planner;          /* phase 1 */
    uint32_t n_path;
    navctl_real_t path[NODE_NAV_PATH_CAPACITY][2];
    navctl_real_t ref_x[NODE_NAV_K_CAPACITY + 1u];  /* samples k = 1..K+1 */
    navctl_real_t ref_y[NODE_NAV_K_CAPACITY + 1u];
    navctl_real_t start[2];
    navctl_real_t path_length;
    /* phase 2 protocol */
    node_phase_t phase;
    uint32_t seq;
    bool answered_any;
    uint32_t prev_seq;
    node_nav_msg_t request;
    int64_t sent_us;
    int64_t last_tx_us;
    uint32_t lap;                 /* current lap n */
    uint32_t k;                   /* k of the state expected next */
    int64_t t_us;
    int32_t final_code;
    int32_t exit_code;
    navctl_real_t pos[2];         /* latest position */
    node_nav_lap_t cur;           /* report of the current lap */
    node_nav_lap_t last_lap;      /* report of the latest ended or stopped lap */
    uint32_t laps_done;
    uint32_t collisions;          /* states with the collision flag (all laps) */
    navctl_real_t min_clearance;  /* over all laps driven */
    navctl_status_t tracker_status;
    node_counters_t counters;     /* phase 2 (phase 1's are in planner.counters) */
    mfac_t trk[2];
    bool configured;
} node_nav_t;

typedef struct {
    void *ctx;
    int (*send)(void *ctx, const node_nav_msg_t *m);
    /* 1 and *in set (port-owned, valid until the next wait), 0 at the deadline, < 0 error */
    int (*wait)(void *ctx, int64_t deadline_us, const node_nav_in_t **in);
    int64_t (*now_us)(void *ctx);
} node_nav_transport_t;

/* Checks cfg; NAVCTL_OK, else a code and *param = the parameter's name ("laps", "margin",
 * "u_max", "profile", "diverge_limit", "dim", "J", the planner's or the tracker's names). */
navctl_status_t node_nav_validate(const node_nav_config_t *cfg, const char **param);

/* Validates cfg and sets nn up (planner configured, trackers empty). nn unchanged on error. */
navctl_status_t node_nav_configure(node_nav_t *nn, const node_nav_config_t *cfg);

/* The state machine (as node_plan_step): in NULL or NONE = time passed. Never fails. */
void node_nav_step(node_nav_t *nn, const node_nav_in_t *in, int64_t now_us, node_nav_output_t *out);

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
int node_nav_run(node_nav_t *nn, const node_nav_transport_t *tp, node_nav_event_fn on_event,
                 void *ctx);

#endif /* NAVCTL_NODE_NAV_H */
