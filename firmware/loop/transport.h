/*
 * transport.h - the messages of the node loop in transport-neutral form, and the abstract
 * interface a port implements (LCM on Linux; CAN or a loopback on an MCU; nothing in a unit test).
 * The loop never includes a transport header: ports decode their wire format into these structs
 * and encode these structs into it. Pure C11: no OS header, no heap.
 */
#ifndef NAVCTL_TRANSPORT_H
#define NAVCTL_TRANSPORT_H

#include <stdbool.h>
#include <stdint.h>

#include "apf.h"
#include "navctl.h"
#include "pathmetrics.h"

/* Run-control kinds (same values as navctl.run_control_t's constants). */
typedef enum {
    NODE_RUN_START = 1,           /* node -> plant: config hash, iterations, K */
    NODE_RUN_ACK = 2,             /* plant -> node: answers START / END_ITERATION / STOP */
    NODE_RUN_BEGIN_ITERATION = 3, /* node -> plant: answered by the state with k = 1 */
    NODE_RUN_END_ITERATION = 4,   /* node -> plant: mse, max_abs_e of the iteration */
    NODE_RUN_STOP = 5             /* node -> plant: the node's exit code */
} node_run_kind_t;

/* ACK codes (same values as navctl.run_control_t's CODE_*). */
#define NODE_ACK_OK 0
#define NODE_ACK_MISMATCH 6

/* Status of a tracker command (same values as navctl.tracker_command_t's STATUS_*). */
typedef enum {
    NODE_CMD_OK = 0,
    NODE_CMD_SAFE_DIVERGED = 1,
    NODE_CMD_SAFE_PLANT_LOST = 2,
    NODE_CMD_SAFE_STOP = 3
} node_cmd_status_t;

/* Plant -> node: y[k] and yd[k+1] of iteration n, answering request `seq`. */
typedef struct {
    uint32_t seq;
    int64_t t_us;        /* simulated time, microseconds */
    uint32_t iteration;  /* n, 1-based */
    uint32_t k;          /* 1..K+1 */
    navctl_real_t y;
    navctl_real_t yd;
} node_track_state_t;

/* Node -> plant: u[k] of iteration n. */
typedef struct {
    uint32_t seq;
    int64_t t_us;        /* simulated time of the state it answers, microseconds */
    uint32_t iteration;
    uint32_t k;
    navctl_real_t u;
    node_cmd_status_t status;
} node_track_cmd_t;

/* Channels an m-channel tracking message holds (the MFAC family's MIMO form, SPEC 6.7: m <= 4). */
#define NODE_M_MAX 4u

/* Plant -> node, m >= 2 channels (the MIMO form): y_i[k] and yd_i[k+1] of iteration n, channel
 * i at [i], answering request `seq` (NODE_MSG_TRACK_STATE carries m = 1). */
typedef struct {
    uint32_t seq;
    uint32_t iteration;  /* n, 1-based */
    uint32_t k;          /* 1..K+1 */
    uint32_t m;          /* channels, 2..NODE_M_MAX (must equal the node's) */
    int64_t t_us;        /* simulated time, microseconds */
    navctl_real_t y[NODE_M_MAX];  /* entries m.. unused */
    navctl_real_t yd[NODE_M_MAX];
} node_track_state_m_t;

/* Node -> plant, m >= 2 channels: u_i[k] of iteration n. */
typedef struct {
    uint32_t seq;
    uint32_t iteration;
    uint32_t k;
    uint32_t m;
    int64_t t_us;        /* simulated time of the state it answers, microseconds */
    navctl_real_t u[NODE_M_MAX];  /* entries m.. are 0 */
    node_cmd_status_t status;
} node_track_cmd_m_t;

/* Run control, both directions. */
typedef struct {
    uint32_t seq;
    int64_t t_us;        /* simulated time, microseconds */
    node_run_kind_t kind;
    uint64_t config_hash;
    uint32_t iteration;
    uint32_t K;
    int32_t code;
    navctl_real_t mse;
    navctl_real_t max_abs_e;
} node_run_msg_t;

/* The node's counters (also published as navctl.node_status_t). */
typedef struct {
    uint32_t rx;          /* inputs received (malformed included) */
    uint32_t tx;          /* messages sent (re-sends included) */
    uint32_t resends;     /* re-sends of an unanswered request */
    uint32_t duplicates;  /* answers to the previous, already answered request */
    uint32_t stale;       /* answers older than the previous request */
    uint32_t unexpected;  /* newer seq, or right seq with the wrong kind / iteration / k */
    uint32_t malformed;   /* undecodable input (the port could not decode it) */
    uint32_t timeouts;    /* time-outs waiting for the plant */
} node_counters_t;

/* Node status snapshot. */
typedef struct {
    uint32_t seq;
    int64_t t_us;
    uint8_t phase;       /* node_phase_t */
    uint32_t iteration;
    uint32_t k;
    int32_t exit_code;   /* -1 while running */
    node_counters_t counters;
} node_status_msg_t;

/* ---------------------------------------------------------------- planner mode */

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

/* Plant -> node: the robot's state, answering request `seq` (large: a port hands it out by
 * pointer, see node_msg_t). */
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

/* Node -> anyone: the plan's metrics (published when the plan is over). */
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
                                     valid until the next step on that state */
    uint32_t collisions;          /* states received with the collision flag */
    long first_collision_j;       /* j of the first, -1 when none */
} node_plan_result_t;

/* ---------------------------------------------------------------- navigation mode */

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

/* ---------------------------------------------------------------- the one message type */

/* One message of any mode, tagged. Inputs: RUN, the states, MALFORMED, and the two events of
 * the driver (BEGIN, TRANSPORT_ERROR); outputs: RUN, the commands, STATUS, PLAN_RESULT,
 * NAV_LAP. The values of the first seven kinds are those of the first release. */
typedef enum {
    NODE_MSG_NONE = 0,
    NODE_MSG_RUN,             /* node_run_msg_t, both directions */
    NODE_MSG_TRACK_STATE,     /* node_track_state_t (input) */
    NODE_MSG_TRACK_CMD,       /* node_track_cmd_t (output) */
    NODE_MSG_STATUS,          /* node_status_msg_t (output) */
    NODE_MSG_MALFORMED,       /* input: something arrived that could not be decoded */
    NODE_MSG_BEGIN,           /* input: the driver begins the run (sends START) */
    NODE_MSG_PLAN_STATE,      /* input: *u.plan_state (port-owned, valid until the next wait) */
    NODE_MSG_PLAN_CMD,        /* node_plan_cmd_t (output) */
    NODE_MSG_PLAN_RESULT,     /* *u.plan_result (output; points into the node state) */
    NODE_MSG_NAV_STATE,       /* node_nav_state_t (input) */
    NODE_MSG_NAV_CMD,         /* node_nav_cmd_t (output) */
    NODE_MSG_NAV_LAP,         /* node_nav_lap_t (output) */
    NODE_MSG_TRANSPORT_ERROR, /* input: the transport failed (the run ends with exit code 5) */
    NODE_MSG_TRACK_STATE_M,   /* node_track_state_m_t (input; m >= 2 channels) */
    NODE_MSG_TRACK_CMD_M      /* node_track_cmd_m_t (output; m >= 2 channels) */
} node_msg_kind_t;

typedef struct {
    node_msg_kind_t kind;
    union {
        node_run_msg_t run;
        node_track_state_t state;
        node_track_cmd_t cmd;
        node_status_msg_t status;
        const node_plan_state_t *plan_state; /* large (APF_SOURCE_CAPACITY sources): by pointer */
        node_plan_cmd_t plan_cmd;
        const node_plan_result_t *plan_result; /* into the node state: valid until its next step */
        node_nav_state_t nav_state;
        node_nav_cmd_t nav_cmd;
        node_nav_lap_t nav_lap;
        node_track_state_m_t state_m;
        node_track_cmd_m_t cmd_m;
    } u;
} node_msg_t;

/*
 * The interface every port implements, for every mode. Every function returns 0 on success and
 * a negative value on a transport error (the driver then steps the session with
 * NODE_MSG_TRANSPORT_ERROR: exit code 5). Times are microseconds of a monotonic clock chosen
 * by the port.
 */
typedef struct {
    void *ctx;
    /* Sends m (a request, a re-send, a status or a report). Kinds without a wire form on this
     * port are skipped (0). */
    int (*send)(void *ctx, const node_msg_t *m);
    /* Waits for one input until deadline_us: 1 and *in filled when one arrived, 0 at the
     * deadline (in->kind = NODE_MSG_NONE). A port reports undecodable input as MALFORMED; a
     * PLAN_STATE points into the port, valid until the next wait. */
    int (*wait)(void *ctx, int64_t deadline_us, node_msg_t *in);
    /* Current time of the port's monotonic clock. */
    int64_t (*now_us)(void *ctx);
} node_transport_t;

#endif /* NAVCTL_TRANSPORT_H */
