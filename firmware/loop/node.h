/*
 * node.h - the node's run state machine (lockstep protocol), a pure function of
 * (state, decoded input, time) -> (state, outputs). No I/O, no heap, no globals: the same code
 * runs over LCM, over CAN, on an MCU and in a unit test with no transport.
 *
 * Protocol (one request outstanding at a time; the answer carries the request's seq):
 *   START(hash, iterations, K)            -> ACK(plant hash, code)     hash mismatch: STOP(6)
 *   BEGIN_ITERATION(n)                    -> state(n, k = 1)
 *   command(n, k, u[k])          k = 1..K -> state(n, k + 1)
 *   END_ITERATION(n, mse, max_abs_e)      -> ACK          then BEGIN_ITERATION(n + 1) or STOP(0)
 *   STOP(exit code)                       -> ACK          the node is done
 * The node advances only on the answer with the expected seq; it re-sends the request every
 * resend_us while waiting; after timeout_us without the answer the plant is lost: the node
 * sends the safe command (u = 0) and STOP(4) and is done. A diverged y (non-finite or
 * |y| > diverge_limit) makes the node send the safe command, then STOP(3).
 * Sequence numbers are uint32 compared with serial-number arithmetic (RFC 1982).
 */
#ifndef NAVCTL_NODE_H
#define NAVCTL_NODE_H

#include <stdbool.h>
#include <stdint.h>

#include "mfac.h"
#include "navctl.h"
#include "transport.h"

/* Exit codes of the node and the runner (README table). */
#define NODE_EXIT_DONE 0
#define NODE_EXIT_UNREACHED 1   /* planner finished without reaching the goal */
#define NODE_EXIT_USAGE 2       /* bad configuration or usage */
#define NODE_EXIT_DIVERGED 3
#define NODE_EXIT_PLANT_LOST 4
#define NODE_EXIT_TRANSPORT 5
#define NODE_EXIT_MISMATCH 6

/* What the node runs. The planner mode (issue 5) adds its own value and config member. */
typedef enum { NODE_MODE_TRACK = 0 } node_mode_t;

typedef enum {
    NODE_IDLE = 0,    /* configured, not started */
    NODE_STARTING,    /* START sent, waiting for the ACK */
    NODE_BEGIN,       /* BEGIN_ITERATION sent, waiting for the state k = 1 */
    NODE_RUNNING,     /* command k sent, waiting for the state k + 1 */
    NODE_ITER_END,    /* END_ITERATION sent, waiting for the ACK */
    NODE_SAFE,        /* safe command sent (diverged), waiting for its answer */
    NODE_STOPPING,    /* STOP sent, waiting for the ACK */
    NODE_DONE         /* finished: node_exit_code() is final */
} node_phase_t;

/* Events reported by node_step in node_output_t.event. */
typedef enum {
    NODE_EV_NONE = 0,
    NODE_EV_STARTED,        /* the plant acknowledged START with the same hash */
    NODE_EV_ITERATION_END,  /* iteration nd->iteration ended: nd->last_mse, nd->last_max_abs_e */
    NODE_EV_DIVERGED,       /* y non-finite or beyond the limit at nd->k: safe command sent */
    NODE_EV_TRACKER_ERROR,  /* the tracker refused a step (nd->tracker_status): safe command sent */
    NODE_EV_MISMATCH,       /* the plant's hash (nd->peer_hash) differs: STOP(6) sent */
    NODE_EV_PLANT_LOST,     /* no answer within the time-out: safe command and STOP(4) sent */
    NODE_EV_STOP_UNACKED,   /* the plant did not answer the final STOP / safe command (the
                               exit code decided before stays) */
    NODE_EV_DONE            /* the run is over: node_exit_code() */
} node_event_t;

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

/* At most this many messages come out of one node_step. */
#define NODE_MAX_OUT 4u

typedef struct {
    uint32_t n_msgs;
    node_msg_t msgs[NODE_MAX_OUT];  /* to send, in order */
    bool resend;                    /* msgs[0] is a re-send of the outstanding request */
    node_event_t event;
} node_output_t;

/* Node state: caller-owned (about 33 kB with the tracker); set up by node_configure. */
typedef struct {
    node_config_t cfg;
    node_phase_t phase;
    uint32_t seq;              /* seq of the outstanding request = the answer expected */
    bool answered_any;         /* prev_seq is valid */
    uint32_t prev_seq;         /* seq of the last answered request */
    node_msg_t request;        /* the outstanding request (re-sent while waiting) */
    int64_t sent_us;           /* time of its first send, microseconds */
    int64_t last_tx_us;        /* time of its latest (re)send, microseconds */
    uint32_t iteration;        /* current iteration n, 1-based */
    uint32_t k;                /* k of the state expected next */
    int64_t t_us;              /* latest simulated time received, microseconds */
    int32_t final_code;        /* exit code decided for the run, -1 while undecided */
    int32_t exit_code;         /* -1 until NODE_DONE */
    uint64_t peer_hash;        /* plant's hash from its ACK */
    navctl_real_t last_y;      /* latest y received */
    navctl_real_t last_mse;    /* metrics of the latest ended iteration */
    navctl_real_t last_max_abs_e;
    uint32_t iterations_done;
    navctl_status_t tracker_status; /* last tracker error (NODE_EV_TRACKER_ERROR) */
    node_counters_t counters;
    mfac_t tracker;
    bool configured;
} node_t;

/* Checks cfg; NAVCTL_OK, else an error code and *param = the invalid parameter's name
 * ("iterations", "diverge_limit", "resend", "timeout", "mode" or the tracker's names). */
navctl_status_t node_validate(const node_config_t *cfg, const char **param);

/* Validates cfg and sets nd up in NODE_IDLE. On error nd is left unchanged. */
navctl_status_t node_configure(node_t *nd, const node_config_t *cfg);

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

/* Serial-number comparison (RFC 1982, 32 bits): true if a precedes b. a and b exactly 2^31
 * apart are incomparable: neither precedes the other. */
bool node_seq_lt(uint32_t a, uint32_t b);

/* True if a follows b (serial-number arithmetic). */
bool node_seq_gt(uint32_t a, uint32_t b);

/* FNV-1a 64-bit hash of n bytes at s (the configuration hash of the text both ends build). */
uint64_t node_fnv1a64(const char *s, uint32_t n);

/* Called by node_run after every node_step that reported an event (may be NULL). */
typedef void (*node_event_fn)(void *ctx, const node_t *nd, node_event_t ev);

/* Drives nd over transport tp until the run is done: begins the run, waits for inputs until
 * each deadline, steps, sends the outputs. Returns the exit code (NODE_EXIT_TRANSPORT when
 * tp reports an error: the node then tries to send the safe command and STOP once). */
int node_run(node_t *nd, const node_transport_t *tp, node_event_fn on_event, void *ctx);

#endif /* NAVCTL_NODE_H */
