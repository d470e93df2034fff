/*
 * mtime.c - tick.h on the RISC-V machine timer (CLINT mtime of qemu virt, 10 MHz) and the
 * minstret instruction counter (exact under qemu -icount).
 */
#include "tick.h"

#define CLINT_MTIME_LO (*(volatile uint32_t *)0x0200BFF8u)
#define CLINT_MTIME_HI (*(volatile uint32_t *)0x0200BFFCu)

extern const uint32_t bm_board_tick_hz;

static uint64_t g_t0;

static uint64_t mtime(void)
{
    uint32_t hi, lo;
    do {
        hi = CLINT_MTIME_HI;
        lo = CLINT_MTIME_LO;
    } while (hi != CLINT_MTIME_HI);
    return ((uint64_t)hi << 32) | lo;
}

void bm_tick_init(void)
{
    g_t0 = mtime();
}

uint64_t bm_tick_count(void)
{
    return mtime() - g_t0;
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

/* The instruction counter's halves (csrr: the asm output is the value read). */
static uint32_t rd_minstreth(void)
{
    uint32_t v;
    __asm__ volatile("csrr %0, minstreth" : "=r"(v));
    return v;
}

static uint32_t rd_minstret(void)
{
    uint32_t v;
    __asm__ volatile("csrr %0, minstret" : "=r"(v));
    return v;
}

bool bm_instret(uint64_t *n)
{
    uint32_t hi, lo, hi2;
    do {
        hi = rd_minstreth();
        lo = rd_minstret();
        hi2 = rd_minstreth();
    } while (hi != hi2);
    *n = ((uint64_t)hi << 32) | lo;
    return true;
}
