/* uart_cmsdk.h - the CMSDK APB UART driver of the mps2 boards (see uart_cmsdk.c). */
#ifndef NAVCTL_UART_CMSDK_H
#define NAVCTL_UART_CMSDK_H

#include <stdint.h>

#include "uart_if.h"

typedef struct {
    volatile uint32_t *regs; /* the register block (32-bit registers) */
    uint32_t overruns;      /* received bytes lost before they were read */
    uint32_t tx_spin_limit; /* status polls allowed while the transmitter is full */
} uart_cmsdk_t;

/* Programs the UART at base (BAUDDIV = pclk_hz / baud, at least 16; TX and RX on, polled)
 * and fills *out with its calls over u. */
void uart_cmsdk_init(uart_cmsdk_t *u, uintptr_t base, uint32_t pclk_hz, uint32_t baud,
                     bm_uart_t *out);

#endif
