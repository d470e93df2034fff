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

#include "navctl.h"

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

/* One message, tagged. */
typedef enum {
    NODE_MSG_NONE = 0,
    NODE_MSG_RUN,         /* node_run_msg_t */
    NODE_MSG_TRACK_STATE, /* node_track_state_t (input only) */
    NODE_MSG_TRACK_CMD,   /* node_track_cmd_t (output only) */
    NODE_MSG_STATUS,      /* node_status_msg_t (output only) */
    NODE_MSG_MALFORMED,   /* input only: something arrived that could not be decoded */
    NODE_MSG_BEGIN        /* input only: the port asks the node to begin the run */
} node_msg_kind_t;

typedef struct {
    node_msg_kind_t kind;
    union {
        node_run_msg_t run;
        node_track_state_t state;
        node_track_cmd_t cmd;
        node_status_msg_t status;
    } u;
} node_msg_t;

/*
 * The interface a port implements. Every function returns 0 on success and a negative value on
 * a transport error (the loop then ends the run with exit code 5). Times are microseconds of a
 * monotonic clock chosen by the port.
 */
typedef struct {
    void *ctx;
    /* Sends m (a request, a re-send, or a status). */
    int (*send)(void *ctx, const node_msg_t *m);
    /* Waits for one input until deadline_us: 1 and *in filled when one arrived, 0 at the
     * deadline (in->kind = NODE_MSG_NONE). A port reports undecodable input as MALFORMED. */
    int (*wait)(void *ctx, int64_t deadline_us, node_msg_t *in);
    /* Current time of the port's monotonic clock. */
    int64_t (*now_us)(void *ctx);
} node_transport_t;

#endif /* NAVCTL_TRANSPORT_H */
