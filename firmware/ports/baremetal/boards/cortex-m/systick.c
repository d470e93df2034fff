/*
 * systick.c - tick.h on the Cortex-M SysTick timer: a 24-bit down-counter extended to 64 bits
 * by counting its wraps in the SysTick exception. The board (board.c) chooses the clock
 * source (bm_board_systick_csr: 0x7 = processor clock, 0x3 = the external reference clock)
 * and states its frequency (bm_board_tick_hz).
 */
#include "tick.h"

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SCB_ICSR (*(volatile uint32_t *)0xE000ED04u)
#define ICSR_PENDSTSET (1u << 26)

extern const uint32_t bm_board_tick_hz;
extern const uint32_t bm_board_systick_csr;

static volatile uint32_t g_wraps;

/* The SysTick exception handler (vector 15): one more wrap of the 24-bit counter. */
void bm_systick_isr(void);
void bm_systick_isr(void)
{
    g_wraps = g_wraps + 1u;
}

void bm_tick_init(void)
{
    g_wraps = 0u;
    SYST_RVR = 0x00FFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = bm_board_systick_csr; /* enable, exception on wrap, clock source */
    while (SYST_CVR == 0u) {
        /* the counter loads the reload value on its first clock edge */
    }
}

uint64_t bm_tick_count(void)
{
    uint32_t w, v, pend;
    do {
        w = g_wraps;
        v = SYST_CVR;
        pend = SCB_ICSR & ICSR_PENDSTSET;
    } while (w != g_wraps);
    /* a wrap whose exception has not run yet: the counter value already belongs to it */
    if (pend != 0u && v > 0x00800000u) w += 1u;
    return ((uint64_t)w << 24) + (uint64_t)(0x00FFFFFFu - v);
}

uint32_t bm_tick_hz(void)
{
    return bm_board_tick_hz;
}

int64_t bm_tick_now_us(void)
{
    const uint64_t t = bm_tick_count();
    const uint64_t hz = bm_board_tick_hz;
    return (int64_t)((t / hz) * 1000000u + ((t % hz) * 1000000u) / hz);
}

bool bm_instret(uint64_t *n)
{
    *n = 0u; /* no instruction counter on Cortex-M under qemu (DWT is not modelled) */
    return false;
}
