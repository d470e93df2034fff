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
 * then STOP(2) (event NODE_EV_PLANNER_ERROR). Every ending publishes the result (metrics so
 * far) and the node status. The planner is a task of the session (session.h); a state arrives
 * by pointer (node_msg_t.u.plan_state: it holds APF_SOURCE_CAPACITY sources). The navigation
 * mode runs the same task in its own session through node_plan_ops and node_plan_answer.
 */
#ifndef NAVCTL_NODE_PLAN_H
#define NAVCTL_NODE_PLAN_H

#include <stdbool.h>
#include <stdint.h>

#include "apf.h"
#include "navctl.h"
#include "session.h"
#include "pathmetrics.h"
#include "transport.h"

typedef struct {
    apf_config_t planner;         /* method, dim, gains (apf_validate's ranges) */
    navctl_real_t start[3];       /* dim values used; finite */
    navctl_real_t goal[3];
    uint64_t config_hash;         /* this end's configuration hash (node_fnv1a64 of its text) */
    uint32_t seq0;                /* sequence number of the first request */
    int64_t resend_us;            /* re-send period while waiting, > 0, microseconds */
    int64_t timeout_us;           /* plant lost after this long without the answer, > 0, us */
} node_plan_config_t;

/* Planner node state: caller-owned (about 7 kB); set up by node_plan_configure. */
typedef struct {
    node_plan_config_t cfg;       /* with the derived planner values resolved */
    node_session_t s;             /* the lockstep session of the planner mode */
    uint32_t j;                   /* j of the state expected next */
    navctl_real_t X[3];           /* latest reported position */
    navctl_real_t goal_clearance; /* from the first state */
    apf_run_status_t status;      /* planner status (APF_MOVING until finished) */
    bool finished;
    navctl_status_t planner_error;
    uint32_t collisions;
    long first_collision_j;
    apf_t planner;
    pm_t pm;
    node_plan_result_t result;    /* the result published at the end (the message points here) */
    bool configured;
} node_plan_t;

/* Checks cfg; NAVCTL_OK, else an error code and *param = the invalid parameter's name (the
 * planner's names as navctl_status_param gives them, "start", "goal", "resend", "timeout"). */
navctl_status_t node_plan_validate(const node_plan_config_t *cfg, const char **param);

/* Validates cfg and sets np up in NODE_IDLE (planner configured with the task, empty path).
 * On error np is left unchanged. */
navctl_status_t node_plan_configure(node_plan_t *np, const node_plan_config_t *cfg);

/* The state machine. in: NULL or NONE = time passed; BEGIN = begin the run; RUN / STATE /
 * MALFORMED = a received message. Fills *out; never fails on bad input (counted, ignored). */
void node_plan_step(node_plan_t *np, const node_msg_t *in, int64_t now_us, node_output_t *out);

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
int node_plan_run(node_plan_t *np, const node_transport_t *tp, node_plan_event_fn on_event,
                  void *ctx);

/* ------------------------------------------------ the planner as a task of another session */

/* The planner task's functions (task = a configured node_plan_t). Its answer function issues
 * STOP when the plan is over; node_plan_answer leaves that to the caller. */
extern const node_task_ops_t node_plan_ops;

/* As node_plan_ops.answer, run in session s: returns -1 while the plan goes on, else the exit
 * code the plan decided (its final or safe command was answered; nothing was issued: the
 * caller stops the session or goes on with another request). */
int node_plan_answer(node_plan_t *np, node_session_t *s, const node_msg_t *in, node_output_t *out,
                     int64_t now_us);

/* As node_plan_get_result for the planner running in session s. */
void node_plan_result_in(const node_plan_t *np, const node_session_t *s, node_plan_result_t *r);

#endif /* NAVCTL_NODE_PLAN_H */
