/*
 * semihost.c - RISC-V semihosting for semihost.h: the uncompressed sequence
 * slli x0,x0,0x1f / ebreak / srai x0,x0,7 (in one 16-byte aligned block), a0 = operation,
 * a1 = argument, result in a0.
 */
#include "semihost.h"

#include "bm_io.h"

#define SYS_WRITE0 0x04u
#define SYS_EXIT_EXTENDED 0x20u
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u

/* The trap sequence as a function: a0 = op, a1 = argument; returns a0. */
uintptr_t bm_sh_trap(uintptr_t op, const void *arg);

__asm__(
    ".section .text.bm_sh_trap, \"ax\", @progbits\n"
    ".balign 16\n"
    ".globl bm_sh_trap\n"
    "bm_sh_trap:\n"
    ".option push\n"
    ".option norvc\n"
    "    slli x0, x0, 0x1f\n"
    "    ebreak\n"
    "    srai x0, x0, 7\n"
    "    ret\n"
    ".option pop\n"
    ".text\n");

void bm_sh_write0(const char *s)
{
    (void)bm_sh_trap(SYS_WRITE0, s);
}

void bm_sh_exit(int code)
{
    bm_flush();
    const uint32_t block[2] = { ADP_STOPPED_APPLICATION_EXIT, (uint32_t)code };
    for (;;) (void)bm_sh_trap(SYS_EXIT_EXTENDED, block);
}

void bm_panic(const char *s, int code)
{
    bm_flush();
    bm_sh_write0(s);
    bm_sh_exit(code);
}
