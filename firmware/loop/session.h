/*
 * session.h - the one lockstep session every mode of the node runs, and its one driver.
 *
 * The conversation (one request outstanding at a time; the answer carries the request's seq):
 *   START(hash, ...)  -> ACK(plant hash, code)          hash mismatch: STOP(6)
 *   the task's requests -> their answers                 (BEGIN, commands, END, ...)
 *   STOP(exit code)   -> ACK                             the node is done
 * The session owns the sequence numbers (uint32, serial-number arithmetic, RFC 1982), the
 * outstanding request and its re-send every resend_us, the time-out (plant lost after
 * timeout_us: safe command, STOP(4)), the safe-command -> STOP hand-shake, the START/STOP ACKs,
 * the counters, the exit code and the deadline. A mode is a task behind node_task_ops_t: what
 * START carries and what to send first, what an answer means, what the safe command is, what is
 * published at the end. A transport error is an input like any other (NODE_MSG_TRANSPORT_ERROR).
 * Pure: no I/O, no clock, no heap, no globals (node_session_run is the only place that waits).
 */
#ifndef NAVCTL_SESSION_H
#define NAVCTL_SESSION_H

#include <stdbool.h>
#include <stdint.h>

#include "navctl.h"
#include "transport.h"

/* Exit codes of the node and the runner (README table). */
#define NODE_EXIT_DONE 0
#define NODE_EXIT_UNREACHED 1   /* planner finished without reaching the goal */
#define NODE_EXIT_USAGE 2       /* bad configuration or usage (and a planner error) */
#define NODE_EXIT_DIVERGED 3
#define NODE_EXIT_PLANT_LOST 4
#define NODE_EXIT_TRANSPORT 5
#define NODE_EXIT_MISMATCH 6

typedef enum {
    NODE_IDLE = 0,    /* configured, not started */
    NODE_STARTING,    /* START sent, waiting for the ACK */
    NODE_BEGIN,       /* BEGIN_ITERATION sent, waiting for the first state */
    NODE_RUNNING,     /* command sent, waiting for the next state */
    NODE_ITER_END,    /* END_ITERATION (or the planner's final command) sent, waiting */
    NODE_SAFE,        /* safe command sent, waiting for its answer */
    NODE_STOPPING,    /* STOP sent, waiting for the ACK */
    NODE_DONE         /* finished: the exit code is final */
} node_phase_t;

/* Events reported by a step in node_output_t.event. */
typedef enum {
    NODE_EV_NONE = 0,
    NODE_EV_STARTED,        /* the plant acknowledged START with the same hash (navigation: also
                               the hand-over from the plan to lap 1) */
    NODE_EV_ITERATION_END,  /* an iteration, the plan or a lap ended */
    NODE_EV_DIVERGED,       /* tracking: y non-finite or beyond the limit: safe command sent */
    NODE_EV_TRACKER_ERROR,  /* the tracker refused a step: safe command sent */
    NODE_EV_MISMATCH,       /* the plant's hash differs: STOP(6) sent */
    NODE_EV_PLANT_LOST,     /* no answer within the time-out: safe command and STOP(4) sent */
    NODE_EV_STOP_UNACKED,   /* the plant did not answer the final STOP / safe command (the
                               exit code decided before stays) */
    NODE_EV_DONE,           /* the run is over: the exit code is final */
    NODE_EV_PLANNER_ERROR,  /* the planner refused a pass: safe command (hold) sent, STOP(2) */
    NODE_EV_SAFETY_STOP     /* navigation: clearance below the margin or a collision: safe
                               command (stop) sent, STOP(7) */
} node_event_t;

/* At most this many messages come out of one step (any mode): the most is a time-out of the
 * planner (safe command, STOP, result, status). */
#define NODE_MAX_OUT 4u

typedef struct {
    uint32_t n_msgs;
    node_msg_t msgs[NODE_MAX_OUT];  /* to send, in order */
    bool resend;                    /* msgs[0] is a re-send of the outstanding request */
    node_event_t event;
} node_output_t;

/* Why the session asks the task for its safe command. */
typedef enum {
    NODE_SAFE_PLANT_LOST = 0,  /* time-out waiting for the plant */
    NODE_SAFE_TRANSPORT        /* the transport failed */
} node_safe_reason_t;

typedef struct node_session node_session_t;

/* What a mode supplies. `task` is the mode's state; s the session that embeds it. */
typedef struct {
    /* Fills START's iteration and K fields. */
    void (*start)(const void *task, node_run_msg_t *start);
    /* START was acknowledged: issue the first request (node_session_issue). */
    void (*first)(void *task, node_session_t *s, node_output_t *out, int64_t now_us);
    /* True if an input of this kind answers the task's requests (others are unexpected). */
    bool (*is_answer)(const void *task, node_msg_kind_t kind);
    /* An input with the expected seq while waiting (any kind is_answer accepts, and ACKs
     * except those of START and STOP): accept it, act, issue the next request or stop. */
    void (*answer)(void *task, node_session_t *s, const node_msg_t *in, node_output_t *out,
                   int64_t now_us);
    /* Fills *cmd with the safe command (sequence number seq) for reason why. */
    void (*safe)(const void *task, const node_session_t *s, node_safe_reason_t why, uint32_t seq,
                 node_msg_t *cmd);
    /* Sets the fields of a STOP the session builds (iteration, K, t_us); abort: the STOP after
     * a transport error. */
    void (*stop_fields)(const void *task, bool abort, node_run_msg_t *stop);
    /* The run is over (s->exit_code set): push what the mode publishes (node_session_push). */
    void (*finish)(void *task, node_session_t *s, node_output_t *out);
    /* Fills the mode's fields of a status (iteration, k; counters it keeps itself). */
    void (*status)(const void *task, node_status_msg_t *st);
    /* May be NULL. Takes inputs the session must not see (true: consumed, nothing else done). */
    bool (*filter)(void *task, const node_session_t *s, const node_msg_t *in);
    /* The safe command and STOP after a transport error count as sent (tx). */
    bool abort_counts_tx;
} node_task_ops_t;

/* Timing and identity of a session. */
typedef struct {
    uint64_t config_hash;         /* this end's configuration hash (node_fnv1a64 of its text) */
    uint32_t seq0;                /* sequence number of the first request (any value) */
    int64_t resend_us;            /* re-send period while waiting, > 0, microseconds */
    int64_t timeout_us;           /* plant lost after this long without the answer, > 0, us */
} node_session_config_t;

/* Session state, embedded by each mode. Tasks read it; they change it only through the
 * node_session_* calls below. */
struct node_session {
    const node_task_ops_t *ops;
    void *task;
    node_session_config_t cfg;
    node_phase_t phase;
    uint32_t seq;              /* seq of the outstanding request = the answer expected */
    bool answered_any;         /* prev_seq is valid */
    uint32_t prev_seq;         /* seq of the last answered request */
    node_msg_t request;        /* the outstanding request (re-sent while waiting) */
    int64_t sent_us;           /* time of its first send, microseconds */
    int64_t last_tx_us;        /* time of its latest (re)send, microseconds */
    int64_t t_us;              /* latest simulated time received, microseconds */
    int32_t final_code;        /* exit code decided for the run, -1 while undecided */
    int32_t exit_code;         /* -1 until NODE_DONE */
    uint64_t peer_hash;        /* plant's hash from its ACK to START */
    node_counters_t counters;
};

/* Checks the timing (resend_us, timeout_us > 0): NAVCTL_OK, else NAVCTL_E_RANGE and *param =
 * "resend" or "timeout". */
navctl_status_t node_session_validate(const node_session_config_t *cfg, const char **param);

/* Sets s up in NODE_IDLE for task (ops: the mode's functions). cfg must be valid. */
void node_session_init(node_session_t *s, const node_session_config_t *cfg,
                       const node_task_ops_t *ops, void *task);

/* The state machine. in: NULL or NODE_MSG_NONE = time passed; BEGIN = begin the run (sends
 * START); TRANSPORT_ERROR = the transport failed; other kinds = a received message. now_us:
 * monotonic time. Fills *out with the messages to send (in order) and the event; never fails on
 * bad input: unusable inputs are counted and ignored. */
void node_session_step(node_session_t *s, const node_msg_t *in, int64_t now_us,
                       node_output_t *out);

/* Time at which the session must next be stepped with no input (INT64_MAX: only inputs). */
int64_t node_session_deadline_us(const node_session_t *s);

/* True once the run is over (NODE_DONE). */
bool node_session_is_done(const node_session_t *s);

/* The run's exit code, -1 while not done. */
int node_session_exit_code(const node_session_t *s);

/* Fills *st: seq, time, phase, exit code and counters, then the task's fields. */
void node_session_status(const node_session_t *s, node_status_msg_t *st);

/* The session's part of a status only (iteration and k 0). */
void node_session_base_status(const node_session_t *s, node_status_msg_t *st);

/* Called by node_session_run after every step that reported an event (may be NULL). */
typedef void (*node_session_event_fn)(void *ctx, node_event_t ev);

/* The one driver: begins the run, waits for inputs until each deadline, steps, sends the
 * outputs, until the run is done. A failed wait or send is stepped as TRANSPORT_ERROR (the
 * safe command and STOP are each tried once, then the reports until one fails). Returns the
 * exit code (NODE_EXIT_USAGE if s or tp is incomplete). */
int node_session_run(node_session_t *s, const node_transport_t *tp, node_session_event_fn on_event,
                     void *ctx);

/* ------------------------------------------------ calls for the tasks (inside a step) */

/* A run-control message of this kind with seq = the next request's and the latest t_us. */
node_msg_t node_session_run_msg(const node_session_t *s, node_run_kind_t kind);

/* Makes m (carrying seq s->seq + 1) the outstanding request in phase and sends it. */
void node_session_issue(node_session_t *s, node_output_t *out, const node_msg_t *m,
                        node_phase_t phase, int64_t now_us);

/* Sends m as a report (not a request): counted as sent. */
void node_session_push(node_session_t *s, node_output_t *out, const node_msg_t *m);

/* Pushes the status (node_session_status). */
void node_session_push_status(node_session_t *s, node_output_t *out);

/* Decides the exit code and issues STOP(code). */
void node_session_stop(node_session_t *s, node_output_t *out, int32_t code, int64_t now_us);

/* Issues the safe command cmd (seq s->seq + 1): STOP(code) follows once it is answered. */
void node_session_go_safe(node_session_t *s, node_output_t *out, const node_msg_t *cmd,
                          int32_t code, int64_t now_us);

/* The safe command was answered by seq at t_us: accept it and issue STOP(final code). */
void node_session_safe_answered(node_session_t *s, node_output_t *out, uint32_t seq,
                                int64_t t_us, int64_t now_us);

/* Accepts the answer seq (the outstanding request is answered); t_us: the time it carries. */
void node_session_accept(node_session_t *s, uint32_t seq, int64_t t_us);

/* Counts an answer whose seq is not the expected one: a duplicate of the last accepted answer,
 * stale (older than expected), else unexpected. */
void node_session_count_mismatch(node_session_t *s, uint32_t seq);

/* Counts an input with the expected seq that does not fit the request (ignored). */
void node_session_unexpected(node_session_t *s);

/* Counts an input with the expected seq whose contents are unusable (ignored). */
void node_session_malformed(node_session_t *s);

/* Decides the exit code of the run (issued with the STOP that follows the current request). */
void node_session_decide(node_session_t *s, int32_t code);

/* Serial-number comparison (RFC 1982, 32 bits): true if a precedes b. a and b exactly 2^31
 * apart are incomparable: neither precedes the other. */
bool node_seq_lt(uint32_t a, uint32_t b);

/* True if a follows b (serial-number arithmetic). */
bool node_seq_gt(uint32_t a, uint32_t b);

/* FNV-1a 64-bit hash of n bytes at s (the configuration hash of the text both ends build). */
uint64_t node_fnv1a64(const char *s, uint32_t n);

#endif /* NAVCTL_SESSION_H */
