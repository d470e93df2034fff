/*
 * tick.h - the time source a board provides to the bare-metal port (implemented per
 * architecture in boards/cortex-m/systick.c and boards/riscv32/mtime.c).
 * A new board implements these four functions (or reuses one of those files and sets
 * BM_TICK_HZ for its clock).
 */
#ifndef NAVCTL_BM_TICK_H
#define NAVCTL_BM_TICK_H

#include <stdbool.h>
#include <stdint.h>

/* Starts the free-running tick counter (called once by the startup code before main). */
void bm_tick_init(void);

/* Ticks since bm_tick_init, monotonic, 64 bits (never wraps in practice). */
uint64_t bm_tick_count(void);

/* Tick frequency in Hz (the board's counter clock). */
uint32_t bm_tick_hz(void);

/* Microseconds since bm_tick_init: the monotonic clock of the node loop's transport. */
int64_t bm_tick_now_us(void);

/* Writes the number of instructions retired so far to *n and returns true where the core
 * has an exact instruction counter (RISC-V minstret); returns false elsewhere. */
bool bm_instret(uint64_t *n);

#endif
