/*
 * can_slcan.h - a can_if_t (can_if.h) over a serial line: every frame travels as one SLCAN
 * line (slcan.h; the node's 64-byte CAN FD frames as 'd' lines), so the lockstep messages of
 * can_codec.c (same ids, sequence numbers and CRC as on SocketCAN) reach a host bridge
 * through the board's UART. A line that fails the SLCAN checks (bad hex, bad length, overlong,
 * unknown command) is dropped and counted; the frame layer's CRC catches a corrupted payload
 * and the node's re-send recovers the lost frame.
 */
#ifndef NAVCTL_CAN_SLCAN_H
#define NAVCTL_CAN_SLCAN_H

#include "can_if.h"
#include "slcan.h"
#include "uart_if.h"

typedef struct {
    const bm_uart_t *uart;
    slcan_rx_t rx;
    uint32_t tx_lines;    /* lines sent */
    uint32_t rx_lines;    /* lines decoded into frames */
    uint32_t rx_errors;   /* lines rejected (any SLCAN_E_* code) */
    uint32_t rx_long;     /* of which overlong */
    uint32_t tx_errors;   /* frames not sent (encode error or UART stuck) */
    uint32_t max_bytes_per_poll; /* bytes one receive call may take before it returns 0 */
} can_slcan_t;

/* Fills *can with the three calls over s (which is initialised here; uart already set up). */
void can_slcan_if(can_if_t *can, can_slcan_t *s, const bm_uart_t *uart);

#endif
