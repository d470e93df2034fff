/* board.c - qemu riscv32 virt: the CLINT machine timer runs at 10 MHz. */
#include <stdint.h>

/* mtime frequency used by boards/riscv32/mtime.c. */
extern const uint32_t bm_board_tick_hz;
const uint32_t bm_board_tick_hz = 10000000u;

/* Name printed by the images. */
extern const char bm_board_name[];
const char bm_board_name[] = "riscv32-virt";
