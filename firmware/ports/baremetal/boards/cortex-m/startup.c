/*
 * startup.c - reset handler and vector table shared by the Cortex-M boards (M0..M7).
 * Order at reset: enable the FPU in CPACR (builds with an FPU), copy .data from flash,
 * zero .bss, start the tick, run main(), report its return value as the exit status
 * (semihosting). Faults print their name and exit with status 99, so a broken image ends
 * the emulation instead of hanging it.
 */
#include <stdint.h>

#include "semihost.h"
#include "tick.h"

extern uint32_t __data_load[], __data_start[], __data_end[];
extern uint32_t __bss_start[], __bss_end[];
extern uint32_t __stack_top[];

int main(void);
void bm_systick_isr(void);

/* The reset entry point (vector 1). */
void bm_reset_handler(void) __attribute__((noreturn));

static void nmi_isr(void) { bm_panic("fault: NMI\n", 99); }
static void hard_fault_isr(void) { bm_panic("fault: HardFault\n", 99); }
static void mem_fault_isr(void) { bm_panic("fault: MemManage\n", 99); }
static void bus_fault_isr(void) { bm_panic("fault: BusFault\n", 99); }
static void usage_fault_isr(void) { bm_panic("fault: UsageFault\n", 99); }
static void unexpected_isr(void) { bm_panic("fault: unexpected exception\n", 99); }

typedef void (*bm_vector_t)(void);

/* Initial stack pointer, then the 15 system exceptions (no device interrupts are used). */
typedef struct {
    uint32_t *initial_sp;
    bm_vector_t vectors[15];
} bm_vector_table_t;

__attribute__((section(".vectors"), used))
const bm_vector_table_t bm_vector_table = {
    __stack_top,
    {
        bm_reset_handler, nmi_isr, hard_fault_isr, mem_fault_isr, bus_fault_isr,
        usage_fault_isr, 0, 0, 0, 0, unexpected_isr /* SVC */, unexpected_isr /* DebugMon */,
        0, unexpected_isr /* PendSV */, bm_systick_isr,
    },
};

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

void bm_reset_handler(void)
{
#if defined(__ARM_FP)
    /* CPACR: full access to CP10 and CP11 (the FPU), then wait for it to take effect. */
    volatile uint32_t *const cpacr = (volatile uint32_t *)0xE000ED88u;
    *cpacr |= (0xFu << 20);
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
    const uint32_t *src = __data_load;
    bm_copy_words(__data_start, src, bm_words(__data_start, __data_end));
    bm_zero_words(__bss_start, bm_words(__bss_start, __bss_end));
    bm_tick_init();
    const int rc = main();
    bm_sh_exit(rc);
}
