/* mps2-an386 (Cortex-M4F): ZBT SSRAM1 (4 MB at 0, used as flash), SSRAM2/3 (4 MB at 0x20000000). */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 4M
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 4M
}
BM_STACK_SIZE = 16384;
INCLUDE cortex-m.ld
