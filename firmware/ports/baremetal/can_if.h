/*
 * can_if.h - the CAN driver interface of the bare-metal port: init, send, receive.
 * A board's driver fills a can_if_t; the node transport (bm_transport.c) uses only these
 * three calls. can_loopback.c is the implementation the qemu images use.
 * Frames are CAN FD capable (up to 64 data bytes); a classic-CAN driver rejects len > 8.
 */
#ifndef NAVCTL_CAN_IF_H
#define NAVCTL_CAN_IF_H

#include <stdint.h>

#define CAN_MAX_DLEN 64u
#define CAN_FLAG_FD 0x01u  /* CAN FD frame (len may exceed 8) */
#define CAN_FLAG_EXT 0x02u /* 29-bit identifier */

/* Return codes of the driver calls (besides 0 and 1). */
#define CAN_E_FULL (-1)    /* no transmit mailbox free now: retry later */
#define CAN_E_IO (-2)      /* bus or controller error */
#define CAN_E_ARG (-3)     /* invalid frame (length, flags) */

typedef struct {
    uint32_t id;                 /* 11- or 29-bit identifier */
    uint8_t len;                 /* data bytes: 0..8, or 12/16/20/24/32/48/64 for FD */
    uint8_t flags;               /* CAN_FLAG_* */
    uint8_t data[CAN_MAX_DLEN];
} can_frame_t;

typedef struct {
    void *ctx;
    /* Brings the controller up; 0 or a negative CAN_E_* code. */
    int (*init)(void *ctx);
    /* Queues f for transmission; 0, CAN_E_FULL (nothing queued) or another CAN_E_* code. */
    int (*send)(void *ctx, const can_frame_t *f);
    /* Takes one received frame into *f: 1, 0 when none is pending, or a CAN_E_* code. */
    int (*receive)(void *ctx, can_frame_t *f);
} can_if_t;

/* The smallest valid CAN FD length >= n (n <= 64), or 0xFF when n > 64. */
uint8_t can_fd_len(uint32_t n);

#endif
