/*
 * plant_server.h - the lockstep core of the C plant twins (the robot and the mecanum plants;
 * sil/plants/server.py is its Python twin): the request/reply rules once, for any physics and
 * any transport. The physics (robot_plant.h, mecanum_plant.h) supplies its state and answers;
 * the transport (an LCM or a CAN FD process: sil/plants/lcm, sil/plants/can) decodes requests
 * into node_msg_t (firmware/loop/transport.h), hands them to plant_server_request and sends
 * the stored reply through its send function.
 *
 * Rules (as the Python server): each request is answered once with its seq; a request whose
 * seq was just answered gets the stored reply again (every frame of it; the physics never
 * steps twice); older seqs are ignored; START is answered with the plant's configuration hash
 * (a mismatch is written to stderr with the physics' advice); BEGIN_ITERATION (the physics'
 * reset), END_ITERATION, STOP. The clock (t_us) advances by step_us on every tick but the
 * first (when first_sample is set).
 * No heap: the state is a caller-owned plant_server_t (with room for one planner state).
 */
#ifndef NAVCTL_PLANT_SERVER_H
#define NAVCTL_PLANT_SERVER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "transport.h"

typedef struct plant_server plant_server_t;

/* A physics served by the core. reset / answer write the reply into *out (a planner state
 * into srv->plan_state, out->u.plan_state pointing there) and return true, or return false
 * before writing anything (an unexpected request). */
typedef struct {
    bool (*reset)(void *phys, plant_server_t *srv, uint32_t seq, uint32_t iteration, node_msg_t *out);
    bool (*answer)(void *phys, plant_server_t *srv, const node_msg_t *in, node_msg_t *out);
    void (*ack_info)(const void *phys, uint32_t *iteration, uint32_t *K);
    bool end_needs_start; /* END_ITERATION before START is unexpected */
} plant_physics_t;

/* Sends a reply on the transport: the number of messages or frames sent (>= 0), -1 on a
 * transport error. */
typedef int (*plant_send_fn)(void *tx, const node_msg_t *reply);

/* The common counters (the Python server's rx tx duplicates stale unexpected malformed). */
typedef struct {
    uint32_t rx, tx, duplicates, stale, unexpected, malformed;
} plant_server_counts_t;

#define PLANT_SERVER_TEXT_MAX 512u

struct plant_server {
    const plant_physics_t *ops;
    void *phys;
    plant_send_fn send;
    void *tx;
    const char *who;       /* prefix of stderr messages */
    const char *advice;    /* appended to the mismatch message */
    char text[PLANT_SERVER_TEXT_MAX]; /* the hashed configuration text */
    uint64_t hash;         /* FNV-1a 64 of text */
    int64_t step_us;       /* simulated time per tick, microseconds */
    int64_t t_us;          /* simulated time, microseconds */
    bool first_sample, have_last, started, mismatch, stopped, error;
    uint32_t last_seq;
    node_msg_t reply;              /* the stored reply of last_seq */
    node_plan_state_t plan_state;  /* a planner-state reply's storage */
    plant_server_counts_t counts;
};

/* Sets s up (the configuration text is copied; false if it is longer than
 * PLANT_SERVER_TEXT_MAX - 1). The transport counts rx and malformed itself. */
bool plant_server_init(plant_server_t *s, const plant_physics_t *ops, void *phys, plant_send_fn send,
                       void *tx, const char *who, const char *advice, const char *text,
                       int64_t step_us, bool first_sample);

/* Advances the simulated clock (not on the first sample when first_sample was set). */
void plant_server_tick(plant_server_t *s);

/* One decoded request (NODE_MSG_RUN or a command the physics answers; the transport counted
 * it in rx): the seq rules, then run control or the physics' answer, the reply sent. */
void plant_server_request(plant_server_t *s, const node_msg_t *in);

/* FNV-1a 64 of a NUL-terminated text (the configuration hash). */
uint64_t plant_server_fnv1a64(const char *text);

/* Writes "TAG;dim=D;start=<hex>,..;goal=<hex>,.." (coordinates as the 16 hex digits of their
 * IEEE-754 bits, dim values each) into buf; the length, or -1 if it does not fit. */
int plant_server_points_text(char *buf, size_t n, const char *tag, int dim, const navctl_real_t *start,
                             const navctl_real_t *goal);

#endif /* NAVCTL_PLANT_SERVER_H */
