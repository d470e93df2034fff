/*
 * node_plan.h - the node's planner mode: the lockstep run state machine of firmware/loop/node.h
 * driving the APF planner (firmware/core/apf) against a robot plant, with the path metrics
 * (firmware/core/pathmetrics) computed incrementally from what the plant reports. A pure
 * function of (state, decoded input, time) -> (state, outputs): no I/O, no heap, no globals.
 *
 * Protocol (one request outstanding; the answer carries the request's seq):
 *   START(hash, J, dim)                   -> ACK(plant hash, code)   hash mismatch: STOP(6)
 *   BEGIN_ITERATION(1)                    -> state(j = 0): the robot at the start
 *   command(j, next, MOVING)              -> state(j): the robot at next
 *   command(j, X, REACHED|STUCK|MAX_STEPS)-> state(j): the plan is over (the robot holds)
 *   STOP(0 reached, 1 not reached)        -> ACK          the node is done
 * A state carries the robot's position, the sources sensed there (SPEC order), the position's
 * world clearance, the goal's clearance and a collision flag. The node plans from the reported
 * position; the path metrics take each point's clearance from the state (never from the
 * sources) and the goal's from the first state. Collisions are counted, not acted on (the
 * planner's path is the experiment's result). Waiting, re-sends every resend_us, plant lost
 * after timeout_us (safe command: hold position, then STOP(4)), duplicate / stale / unexpected
 * answers and malformed input: exactly as the tracking mode (node.h). A planner error (more
 * sources than APF_SOURCE_CAPACITY, a move leaving the finite range) sends the safe command,
 * then STOP(2). Every ending publishes the result (metrics so far) and the node status.
 * Inputs and outputs have their own message types: a state holds APF_SOURCE_CAPACITY sources,
 * too large for the tracker's node_msg_t (which stays small for MCU builds).
 */
#ifndef NAVCTL_NODE_PLAN_H
#define NAVCTL_NODE_PLAN_H

#include <stdbool.h>
#include <stdint.h>

#include "apf.h"
#include "navctl.h"
#include "node.h"
#include "pathmetrics.h"
#include "transport.h"

/* Status of a planner command (same values as navctl.planner_command_t's STATUS_*). */
typedef enum {
    NODE_PLAN_CMD_MOVING = 0,
    NODE_PLAN_CMD_REACHED = 1,
    NODE_PLAN_CMD_STUCK = 2,
    NODE_PLAN_CMD_MAX_STEPS = 3,
    NODE_PLAN_CMD_SAFE_PLANT_LOST = 4,
    NODE_PLAN_CMD_SAFE_STOP = 5,
    NODE_PLAN_CMD_SAFE_ERROR = 6
} node_plan_cmd_status_t;

/* Plant -> node: the robot's state, answering request `seq`. */
typedef struct {
    uint32_t seq;
    int64_t t_us;                 /* simulated time, microseconds */
    uint32_t j;                   /* planner passes done (0 at the start) */
    int dim;                      /* 2 or 3 (must equal the planner's) */
    navctl_real_t position[3];    /* [2] = 0 in 2D */
    navctl_real_t clearance;      /* world clearance of position (may be +inf, < 0 inside) */
    navctl_real_t goal_clearance; /* world clearance of the goal */
    bool collision;               /* clearance < 0 */
    uint32_t n_sources;           /* sensed; > APF_SOURCE_CAPACITY is a planner error */
    navctl_real_t sources[APF_SOURCE_CAPACITY][3]; /* first min(n, capacity) valid */
} node_plan_state_t;

/* Node -> plant: the next position after pass j (or hold, for a final or safe command). */
typedef struct {
    uint32_t seq;
    int64_t t_us;                 /* simulated time of the state it answers, microseconds */
    uint32_t j;
    int dim;
    navctl_real_t next[3];
    node_plan_cmd_status_t status;
    bool vt_active;               /* a virtual target steered this pass */
    bool vt_created;              /* this pass created it */
    navctl_real_t vt[3];          /* that virtual target (0 when none) */
} node_plan_cmd_t;

/* Node -> anyone: the plan's metrics (published when the run is over). */
typedef struct {
    uint32_t seq;
    int64_t t_us;
    int32_t exit_code;            /* NODE_EXIT_* */
    bool finished;                /* the planner reported a terminal status */
    apf_run_status_t status;      /* that status (APF_MOVING when not finished) */
    navctl_status_t planner_error;/* NAVCTL_OK, or the planner error that ended the run */
    pm_result_t metrics;          /* length, L, N, Q, iterations, n_vt, ... */
    navctl_real_t turn_deg;       /* threshold of metrics.turns */
    const long *vt_steps;         /* metrics.n_vt_stored steps; points into the node state:
                                     valid until the next node_plan_step on that state */
    uint32_t collisions;          /* states received with the collision flag */
    long first_collision_j;       /* j of the first, -1 when none */
} node_plan_result_t;

typedef enum {
    NODE_PLAN_MSG_NONE = 0,
    NODE_PLAN_MSG_RUN,            /* node_run_msg_t, both directions */
    NODE_PLAN_MSG_STATE,          /* node_plan_state_t (input only) */
    NODE_PLAN_MSG_CMD,            /* node_plan_cmd_t (output only) */
    NODE_PLAN_MSG_STATUS,         /* node_status_msg_t (output only) */
    NODE_PLAN_MSG_RESULT,         /* node_plan_result_t (output only) */
    NODE_PLAN_MSG_MALFORMED,      /* input only: could not be decoded */
    NODE_PLAN_MSG_BEGIN           /* input only: begin the run (sends START) */
} node_plan_msg_kind_t;

/* An input of the planner node (large: holds a whole state). */
typedef struct {
    node_plan_msg_kind_t kind;
    union {
        node_run_msg_t run;
        node_plan_state_t state;
    } u;
} node_plan_in_t;

/* An output of the planner node (small). */
typedef struct {
    node_plan_msg_kind_t kind;
    union {
        node_run_msg_t run;
        node_plan_cmd_t cmd;
        node_status_msg_t status;
        node_plan_result_t result;
    } u;
} node_plan_msg_t;

typedef struct {
    apf_config_t planner;         /* method, dim, gains (apf_validate's ranges) */
    navctl_real_t start[3];       /* dim values used; finite */
    navctl_real_t goal[3];
    uint64_t config_hash;         /* this end's configuration hash (node_fnv1a64 of its text) */
    uint32_t seq0;                /* sequence number of the first request */
    int64_t resend_us;            /* re-send period while waiting, > 0, microseconds */
    int64_t timeout_us;           /* plant lost after this long without the answer, > 0, us */
} node_plan_config_t;

#define NODE_PLAN_MAX_OUT 5u

typedef struct {
    uint32_t n_msgs;
    node_plan_msg_t msgs[NODE_PLAN_MAX_OUT]; /* to send, in order */
    bool resend;                  /* msgs[0] is a re-send of the outstanding request */
    node_event_t event;           /* NODE_EV_* of node.h (ITERATION_END = the plan is over) */
} node_plan_output_t;

/* Planner node state: caller-owned (about 7 kB); set up by node_plan_configure. */
typedef struct {
    node_plan_config_t cfg;       /* with the derived planner values resolved */
    node_phase_t phase;           /* NODE_ITER_END: final command sent, waiting for its answer */
    uint32_t seq;                 /* seq of the outstanding request */
    bool answered_any;
    uint32_t prev_seq;
    node_plan_msg_t request;      /* the outstanding request */
    int64_t sent_us;
    int64_t last_tx_us;
    uint32_t j;                   /* j of the state expected next */
    int64_t t_us;                 /* latest simulated time received */
    int32_t final_code;
    int32_t exit_code;
    uint64_t peer_hash;
    navctl_real_t X[3];           /* latest reported position */
    navctl_real_t goal_clearance; /* from the first state */
    apf_run_status_t status;      /* planner status (APF_MOVING until finished) */
    bool finished;
    navctl_status_t planner_error;
    uint32_t collisions;
    long first_collision_j;
    node_counters_t counters;
    apf_t planner;
    pm_t pm;
    bool configured;
} node_plan_t;

/* The interface a port implements for the planner mode: as node_transport_t, except that
 * wait hands out a pointer to a port-owned input (valid until the next wait), so the large
 * state is never copied. Functions return 0 on success, < 0 on a transport error. */
typedef struct {
    void *ctx;
    /* Sends m (a request, a re-send, a status or the result). */
    int (*send)(void *ctx, const node_plan_msg_t *m);
    /* Waits for one input until deadline_us: 1 and *in set when one arrived, 0 at the
     * deadline. Undecodable input is reported as NODE_PLAN_MSG_MALFORMED. */
    int (*wait)(void *ctx, int64_t deadline_us, const node_plan_in_t **in);
    int64_t (*now_us)(void *ctx);
} node_plan_transport_t;

/* Checks cfg; NAVCTL_OK, else an error code and *param = the invalid parameter's name (the
 * planner's names as navctl_status_param gives them, "start", "goal", "resend", "timeout"). */
navctl_status_t node_plan_validate(const node_plan_config_t *cfg, const char **param);

/* Validates cfg and sets np up in NODE_IDLE (planner configured with the task, empty path).
 * On error np is left unchanged. */
navctl_status_t node_plan_configure(node_plan_t *np, const node_plan_config_t *cfg);

/* The state machine. in: NULL or NONE = time passed; BEGIN = begin the run; RUN / STATE /
 * MALFORMED = a received message. Fills *out; never fails on bad input (counted, ignored). */
void node_plan_step(node_plan_t *np, const node_plan_in_t *in, int64_t now_us,
                    node_plan_output_t *out);

/* Time at which node_plan_step must next be called with no input (INT64_MAX: none). */
int64_t node_plan_deadline_us(const node_plan_t *np);

/* True once the run is over (NODE_DONE). */
bool node_plan_is_done(const node_plan_t *np);

/* The run's exit code (NODE_EXIT_*), -1 while not done. */
int node_plan_exit_code(const node_plan_t *np);

/* Fills *r with the metrics so far and the outcome (r->vt_steps points into np). */
void node_plan_get_result(const node_plan_t *np, node_plan_result_t *r);

/* Fills *st with the phase (node_phase_t), iteration 1, k = j, and the counters. */
void node_plan_get_status(const node_plan_t *np, node_status_msg_t *st);

/* Called by node_plan_run after every step that reported an event (may be NULL). */
typedef void (*node_plan_event_fn)(void *ctx, const node_plan_t *np, node_event_t ev);

/* Drives np over tp until the run is done (as node_run). Returns the exit code
 * (NODE_EXIT_TRANSPORT when tp reports an error: safe command and STOP are tried once). */
int node_plan_run(node_plan_t *np, const node_plan_transport_t *tp, node_plan_event_fn on_event,
                  void *ctx);

#endif /* NAVCTL_NODE_PLAN_H */
