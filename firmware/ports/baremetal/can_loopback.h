/*
 * can_loopback.h - an in-memory CAN bus with two ports (side 0 and side 1): a frame sent on
 * one side is received on the other, in order. The qemu images put the node on side 0 and
 * the plant twin on side 1. No heap: the caller owns the bus.
 */
#ifndef NAVCTL_CAN_LOOPBACK_H
#define NAVCTL_CAN_LOOPBACK_H

#include <stdint.h>

#include "can_if.h"

#ifndef CAN_LOOPBACK_DEPTH
#define CAN_LOOPBACK_DEPTH 8u /* frames queued per direction */
#endif

typedef struct {
    can_frame_t q[CAN_LOOPBACK_DEPTH];
    uint32_t head, tail; /* head - tail = frames queued */
} can_ring_t;

typedef struct {
    can_ring_t ring[2];  /* ring[s]: frames waiting to be received on side s */
    uint32_t sent[2];    /* frames sent by each side */
    uint32_t full[2];    /* sends refused (queue full) per side */
} can_loopback_bus_t;

typedef struct {
    can_loopback_bus_t *bus;
    unsigned side;       /* 0 or 1 */
} can_loopback_port_t;

/* Empties the bus and its counters. */
void can_loopback_bus_init(can_loopback_bus_t *bus);

/* Makes *iface a driver for side `side` (0 or 1) of bus, using *port as its context. */
void can_loopback_port(can_if_t *iface, can_loopback_port_t *port, can_loopback_bus_t *bus,
                       unsigned side);

#endif
