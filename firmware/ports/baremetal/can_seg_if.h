/*
 * can_seg_if.h - the classic-CAN profile on the bare-metal port: a can_if_t over a classic CAN
 * driver (bxCAN, MCAN in classic mode, ...: frames of at most 8 bytes). The node transport
 * (bm_transport.c) hands it the frame layer's CAN FD frames (up to 64 bytes); each is cut into
 * classic parts (firmware/frames/can_seg.h) sent on its own ID, and received parts are put back
 * together into the FD frame, so the layers above do not change.
 *   - send: the parts go to the driver as its mailboxes allow; the rest waits in a queue of one
 *     message and is pushed on the next send or receive call. CAN_E_FULL while a message is
 *     still queued (the caller retries, as for a full mailbox).
 *   - receive: 1 with a whole frame; a message whose reassembly failed (lost, stray or bad
 *     part) comes up as a frame of length 0 (the frame layer rejects it: malformed, once per
 *     message); an FD frame from the driver likewise (a classic bus carries none).
 * No heap: caller-owned state of fixed size.
 */
#ifndef NAVCTL_CAN_SEG_IF_H
#define NAVCTL_CAN_SEG_IF_H

#include <stdint.h>

#include "can_if.h"
#include "can_seg.h"

typedef struct {
    const can_if_t *lower;                           /* the classic driver */
    can_seg_tx_t tx;
    can_seg_rx_t rx;
    uint32_t q_id;                                   /* the queued message's ID and flags */
    uint8_t q_flags;
    uint8_t q_part[CAN_SEG_MAX_PARTS][CAN_SEG_FRAME];
    uint8_t q_dlc[CAN_SEG_MAX_PARTS];
    uint32_t q_n, q_next;                            /* parts queued, parts already sent */
    uint32_t tx_parts;                               /* parts the driver took */
    uint32_t failed;                                 /* messages handed up as length 0 */
} can_seg_if_t;

/* Makes *iface the classic-profile interface over lower (its context: s). */
void can_seg_if_init(can_seg_if_t *s, const can_if_t *lower, can_if_t *iface);

/* Pushes what is still queued as far as the driver takes it: the parts still waiting (0 when
 * the last message is all out), or a negative CAN_E_* code. Call it until 0 before the bus is
 * left (the last message of a run would otherwise stay in part in the queue). */
int can_seg_if_flush(can_seg_if_t *s);

#endif
