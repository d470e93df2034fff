/*
 * uart_if.h - the byte-serial driver interface of the bare-metal port (the PIL link runs CAN
 * frames over it as SLCAN lines, can_slcan.h). A board fills a bm_uart_t with two calls over
 * its UART: boards/cmsdk-uart (the ARM CMSDK APB UART of the mps2 boards) and
 * boards/riscv32-virt/uart_ns16550.c (qemu riscv32 virt).
 */
#ifndef NAVCTL_UART_IF_H
#define NAVCTL_UART_IF_H

#include <stdint.h>

typedef struct {
    void *ctx;
    /* Queues byte c for transmission, waiting while the transmitter is busy; 0, or -1 when
     * it stayed busy too long. */
    int (*put)(void *ctx, uint8_t c);
    /* Takes one received byte into *c: 1, or 0 when none is waiting (never blocks). */
    int (*get)(void *ctx, uint8_t *c);
} bm_uart_t;

#endif
