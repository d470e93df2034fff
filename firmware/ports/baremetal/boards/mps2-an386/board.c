/* board.c - mps2-an386 (Cortex-M4F): SysTick runs from the 25 MHz SYSCLK. */
#include <stdint.h>

/* SysTick counter frequency used by boards/cortex-m/systick.c. */
extern const uint32_t bm_board_tick_hz;
const uint32_t bm_board_tick_hz = 25000000u;

/* SysTick control value: enable, exception on wrap and the clock source. */
extern const uint32_t bm_board_systick_csr;
const uint32_t bm_board_systick_csr = 0x7u;

/* Name printed by the images. */
extern const char bm_board_name[];
const char bm_board_name[] = "mps2-an386";
