/*
 * pil_plan.h - the planner mode's transport (firmware/loop/transport.h) on a bare-metal board:
 * the frame layer's planner frames (firmware/frames/can_plan_frames.h: a state is PlanState +
 * numbered PlanSources frames, a command PlanCmd [+ PlanVt], the result PlanResult +
 * PlanResultCounts + PlanVtSteps; same ids, seq and CRC as the SocketCAN port) through a
 * can_if_t (the PIL image: SLCAN lines on the UART). The counterpart of bm_transport.c (one
 * frame per message, tracking) and of the Linux can_plan_port.c. Pure port code: no heap.
 */
#ifndef NAVCTL_PIL_PLAN_H
#define NAVCTL_PIL_PLAN_H

#include "bm_transport.h"
#include "can_if.h"
#include "can_plan_frames.h"
#include "transport.h"

typedef struct {
    const can_if_t *can;
    can_plan_rx_t rx;     /* the state assembler (about 6.5 kB with double reals) */
    uint32_t tx_frames;   /* frames sent */
    uint32_t rx_frames;   /* frames received */
    uint32_t crc_errors;  /* frames that failed the CRC */
    uint32_t malformed;   /* frames that failed another check (length, range) */
    uint32_t unknown_id;  /* frames of ids the planner node does not receive (dropped) */
    uint32_t send_retries; /* polls allowed while the transmitter is full, per frame */
    bm_idle_fn idle;      /* called while waiting (may be NULL) */
    void *idle_ctx;
} pil_plan_link_t;

/* Sets l up over can (already filled) and fills *tp with the node_transport_t calls (time from
 * tick.h; idle, which may be NULL, is called while waiting, as in bm_transport.h). Returns 0,
 * or the negative code of can->init. */
int pil_plan_link_init(pil_plan_link_t *l, const can_if_t *can, bm_idle_fn idle, void *idle_ctx,
                       node_transport_t *tp);

#endif
