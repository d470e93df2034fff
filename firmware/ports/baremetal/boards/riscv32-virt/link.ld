/* qemu riscv32 virt with -bios none: DRAM at 0x80000000; the first 4 MB hold code and
 * constants (as flash would), the next 4 MB the data. */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x80000000, LENGTH = 4M
    RAM (rwx)  : ORIGIN = 0x80400000, LENGTH = 4M
}
BM_STACK_SIZE = 16384;
INCLUDE riscv32.ld
