/*
 * uart_cmsdk.c - bm_uart_t (uart_if.h) on the ARM CMSDK APB UART of the mps2 boards (qemu's
 * cmsdk-apb-uart: DATA 0x00, STATE 0x04 (bit 0 TX full, bit 1 RX full), CTRL 0x08 (bit 0 TX
 * enable, bit 1 RX enable), BAUDDIV 0x10 (>= 16); one-byte buffers, polled, no interrupts).
 * UART0 of mps2-an385/an386/an500 is at 0x40004000 (qemu's first -serial).
 */
#include "uart_cmsdk.h"

#define REG(regs, off) ((regs)[(off) / 4u])
#define U_DATA 0x00u
#define U_STATE 0x04u
#define U_CTRL 0x08u
#define U_BAUDDIV 0x10u
#define STATE_TXFULL 0x1u
#define STATE_RXFULL 0x2u
#define STATE_OVERRUNS 0xCu

static int cm_put(void *ctx, uint8_t c)
{
    const uart_cmsdk_t *u = ctx;
    for (uint32_t i = 0u; (REG(u->regs, U_STATE) & STATE_TXFULL) != 0u; ++i) {
        if (i >= u->tx_spin_limit) return -1;
    }
    REG(u->regs, U_DATA) = c;
    return 0;
}

static int cm_get(void *ctx, uint8_t *c)
{
    uart_cmsdk_t *u = ctx;
    const uint32_t st = REG(u->regs, U_STATE);
    if ((st & STATE_OVERRUNS) != 0u) {
        REG(u->regs, U_STATE) = STATE_OVERRUNS; /* write 1 to clear; a byte was lost */
        u->overruns += 1u;
    }
    if ((st & STATE_RXFULL) == 0u) return 0;
    *c = (uint8_t)REG(u->regs, U_DATA);
    return 1;
}

void uart_cmsdk_init(uart_cmsdk_t *u, uintptr_t base, uint32_t pclk_hz, uint32_t baud,
                     bm_uart_t *out)
{
    /* the register block at its bus address: the one integer-to-pointer conversion */
    u->regs = (volatile uint32_t *)base; /* NOLINT(performance-no-int-to-ptr) */
    u->overruns = 0u;
    u->tx_spin_limit = 10000000u;
    uint32_t div = baud > 0u ? pclk_hz / baud : 16u;
    if (div < 16u) div = 16u;
    REG(u->regs, U_CTRL) = 0u;
    REG(u->regs, U_BAUDDIV) = div;
    REG(u->regs, U_CTRL) = 0x3u; /* TX and RX enabled, no interrupts */
    out->ctx = u;
    out->put = cm_put;
    out->get = cm_get;
}
