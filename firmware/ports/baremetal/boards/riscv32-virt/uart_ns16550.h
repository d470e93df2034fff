/* uart_ns16550.h - the NS16550A UART driver of qemu riscv32 virt (see uart_ns16550.c). */
#ifndef NAVCTL_UART_NS16550_H
#define NAVCTL_UART_NS16550_H

#include <stdint.h>

#include "uart_if.h"

typedef struct {
    volatile uint8_t *regs; /* the register block (byte registers) */
    uint32_t overruns;      /* receive overruns seen in LSR */
    uint32_t tx_spin_limit; /* status polls allowed while the transmitter is busy */
} uart_ns16550_t;

/* Sets the UART at base up (8N1, FIFOs, polled) and fills *out with its calls over u. */
void uart_ns16550_init(uart_ns16550_t *u, uintptr_t base, bm_uart_t *out);

#endif
