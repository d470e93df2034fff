/* board.c - mps2-an500 (Cortex-M7, double FPU): SysTick runs from the 1 MHz reference
 * clock (qemu 7.2 gives the AN500 SysTick no processor clock). */
#include <stdint.h>

/* SysTick counter frequency used by boards/cortex-m/systick.c. */
extern const uint32_t bm_board_tick_hz;
const uint32_t bm_board_tick_hz = 1000000u;

/* SysTick control value: enable, exception on wrap and the clock source. */
extern const uint32_t bm_board_systick_csr;
const uint32_t bm_board_systick_csr = 0x3u;

/* Name printed by the images. */
extern const char bm_board_name[];
const char bm_board_name[] = "mps2-an500";
