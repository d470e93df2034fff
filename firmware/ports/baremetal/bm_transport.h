/*
 * bm_transport.h - the node loop's transport (firmware/loop/transport.h) on a bare-metal
 * board: messages travel as CAN frames through a can_if_t, time comes from tick.h.
 * While it waits for a frame the transport calls the board's idle hook (WFI on hardware;
 * the plant twin's turn in the qemu images).
 */
#ifndef NAVCTL_BM_TRANSPORT_H
#define NAVCTL_BM_TRANSPORT_H

#include "can_if.h"
#include "transport.h"

/* Called while waiting; may be NULL. */
typedef void (*bm_idle_fn)(void *ctx);

typedef struct {
    const can_if_t *can;
    bm_idle_fn idle;
    void *idle_ctx;
    uint32_t send_retries; /* idle calls allowed while the transmit queue is full, per frame */
    uint32_t tx_frames;    /* frames sent */
    uint32_t rx_frames;    /* frames received (undecodable included) */
} bm_transport_t;

/* Sets up t over can (already initialised) and fills *tp with the node_transport_t calls.
 * Returns 0, or the negative code of can->init. */
int bm_transport_init(bm_transport_t *t, const can_if_t *can, bm_idle_fn idle, void *idle_ctx,
                      node_transport_t *tp);

#endif
