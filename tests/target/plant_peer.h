/*
 * plant_peer.h - the plant side of the tracker experiment inside a target image: it answers
 * the node's lockstep protocol (firmware/loop/node.h) on side 1 of a CAN loopback bus with
 * the SPEC 2.3 plant twin (sil/plants/tracking_plant.c, compiled into the image outside the
 * core). It runs in the node transport's idle hook, as a separate process would on a bus.
 */
#ifndef NAVCTL_TT_PLANT_PEER_H
#define NAVCTL_TT_PLANT_PEER_H

#include <stdbool.h>
#include <stdint.h>

#include "can_if.h"
#include "can_loopback.h"
#include "tracking_plant.h"
#ifdef NAVCTL_SELFTEST_CAN_CLASSIC
#include "can_seg_if.h"
#endif

typedef struct {
    can_if_t can;
    can_loopback_port_t port;
    tracking_plant_t plant;
    uint64_t config_hash;   /* this end's configuration hash (answered in the START ACK) */
    uint32_t K;
    uint32_t n, k;          /* iteration and step of the state last sent */
    double y;               /* y[k], kept in double as the plant process does */
    int64_t t_us;           /* simulated time, dt = 1 ms per step */
    bool have_reply;
    uint32_t reply_seq;
    can_frame_t reply;      /* last answer (re-sent for a repeated request) */
    uint32_t steps;         /* plant steps taken */
    uint32_t iterations_ended;
    bool stopped;
    int32_t stop_code;
    uint32_t errors;        /* undecodable or unexpected frames, failed sends */
#ifdef NAVCTL_SELFTEST_CAN_CLASSIC
    can_if_t lower;         /* the loopback side under the classic-profile interface */
    can_seg_if_t seg;
#endif
} plant_peer_t;

/* Attaches the peer to side 1 of bus with the paper's plant options and the given hash. */
void plant_peer_init(plant_peer_t *p, can_loopback_bus_t *bus, uint64_t config_hash);

#ifdef NAVCTL_SELFTEST_CAN_CLASSIC
/* Puts the peer's side on the classic-CAN profile (parts of at most 8 bytes, can_seg_if.h). */
void plant_peer_classic(plant_peer_t *p);
#endif

/* Answers every frame pending for the plant (the idle hook: ctx is the plant_peer_t). */
void plant_peer_poll(void *ctx);

#endif
