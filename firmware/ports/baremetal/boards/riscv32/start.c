/*
 * start.c - reset code of the RV32 images (machine mode, no firmware: qemu -bios none).
 * _start sets gp, sp and tp (thread pointer: picolibc keeps errno in TLS), then bm_reset_c
 * enables the FPU (mstatus.FS, builds with F), installs the trap handler, copies .data and
 * .tdata, zeroes .bss (TLS .tbss included), starts the tick and runs main(); its return value
 * becomes the exit status (semihosting). A trap prints mcause and exits with status 99.
 */
#include <stdint.h>

#include "bm_io.h"
#include "semihost.h"
#include "tick.h"

extern uint32_t __data_load[], __data_start[], __data_end[];
extern uint32_t __tdata_load[], __tdata_start[], __tdata_end[];
extern uint32_t __bss_start[], __bss_end[];

int main(void);

/* C part of the reset sequence (called by _start with a valid stack). */
void bm_reset_c(void) __attribute__((noreturn));

/* Machine-mode trap handler (mtvec, direct mode): reports and ends the emulation. */
void bm_trap(void) __attribute__((aligned(4), noreturn));

__asm__(
    ".section .text.start, \"ax\", @progbits\n"
    ".globl _start\n"
    "_start:\n"
    ".option push\n"
    ".option norelax\n"
    "    la gp, __global_pointer$\n"
    ".option pop\n"
    "    la sp, __stack_top\n"
    "    la tp, __tdata_start\n"
    "    j bm_reset_c\n"
    ".text\n");

void bm_trap(void)
{
    uint32_t cause, epc;
    __asm__ volatile("csrr %0, mcause" : "=r"(cause));
    __asm__ volatile("csrr %0, mepc" : "=r"(epc));
    bm_puts("fault: trap mcause ");
    bm_puthex(cause, 8u);
    bm_puts(" mepc ");
    bm_puthex(epc, 8u);
    bm_puts("\n");
    bm_sh_exit(99);
}

/* Words from the linker symbol begin to end (their addresses: the symbols are distinct objects,
 * so they are compared as integers, not as pointers). */
static uintptr_t bm_words(const uint32_t *begin, const uint32_t *end)
{
    return ((uintptr_t)end - (uintptr_t)begin) / sizeof(uint32_t);
}

static void bm_copy_words(uint32_t *dst, const uint32_t *src, uintptr_t n)
{
    for (uintptr_t i = 0u; i < n; ++i) dst[i] = src[i];
}

static void bm_zero_words(uint32_t *dst, uintptr_t n)
{
    for (uintptr_t i = 0u; i < n; ++i) dst[i] = 0u;
}

void bm_reset_c(void)
{
#if defined(__riscv_flen)
    __asm__ volatile("csrs mstatus, %0" ::"r"(0x2000u)); /* FS = initial: FPU on */
    __asm__ volatile("csrw fcsr, zero");
#endif
    __asm__ volatile("csrw mtvec, %0" ::"r"((uintptr_t)&bm_trap));
    const uint32_t *src = __data_load;
    bm_copy_words(__data_start, src, bm_words(__data_start, __data_end));
    src = __tdata_load;
    bm_copy_words(__tdata_start, src, bm_words(__tdata_start, __tdata_end));
    bm_zero_words(__bss_start, bm_words(__bss_start, __bss_end));
    bm_tick_init();
    const int rc = main();
    bm_sh_exit(rc);
}
