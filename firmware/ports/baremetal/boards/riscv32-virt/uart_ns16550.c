/*
 * uart_ns16550.c - bm_uart_t (uart_if.h) on the NS16550A UART of qemu riscv32 virt at
 * 0x10000000 (byte registers: RBR/THR 0, IER 1, FCR 2, LCR 3, LSR 5: bit 0 data ready,
 * bit 1 overrun, bit 5 THR empty). Polled, FIFOs on, 8N1.
 */
#include "uart_ns16550.h"

#define R8(regs, off) ((regs)[(off)])
#define U_RBR 0u
#define U_THR 0u
#define U_IER 1u
#define U_FCR 2u
#define U_LCR 3u
#define U_LSR 5u
#define LSR_DR 0x01u
#define LSR_OE 0x02u
#define LSR_THRE 0x20u

static int ns_put(void *ctx, uint8_t c)
{
    const uart_ns16550_t *u = ctx;
    for (uint32_t i = 0u; (R8(u->regs, U_LSR) & LSR_THRE) == 0u; ++i) {
        if (i >= u->tx_spin_limit) return -1;
    }
    R8(u->regs, U_THR) = c;
    return 0;
}

static int ns_get(void *ctx, uint8_t *c)
{
    uart_ns16550_t *u = ctx;
    const uint8_t lsr = R8(u->regs, U_LSR);
    if ((lsr & LSR_OE) != 0u) u->overruns += 1u;
    if ((lsr & LSR_DR) == 0u) return 0;
    *c = R8(u->regs, U_RBR);
    return 1;
}

void uart_ns16550_init(uart_ns16550_t *u, uintptr_t base, bm_uart_t *out)
{
    /* the register block at its bus address: the one integer-to-pointer conversion */
    u->regs = (volatile uint8_t *)base; /* NOLINT(performance-no-int-to-ptr) */
    u->overruns = 0u;
    u->tx_spin_limit = 10000000u;
    R8(u->regs, U_IER) = 0x00u; /* polled */
    R8(u->regs, U_LCR) = 0x03u; /* 8N1, DLAB off (qemu ignores the divisor) */
    R8(u->regs, U_FCR) = 0xC7u; /* FIFOs on and cleared, receive trigger at 14 bytes (qemu then
                              * hands over up to 14 bytes per main-loop turn) */
    out->ctx = u;
    out->put = ns_put;
    out->get = ns_get;
}
