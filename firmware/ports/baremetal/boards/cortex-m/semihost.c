/* semihost.c - ARM semihosting (bkpt 0xab) for semihost.h on Cortex-M. */
#include "semihost.h"

#include "bm_io.h"

#define SYS_WRITE0 0x04u
#define SYS_EXIT_EXTENDED 0x20u
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u

static uintptr_t sh_call(uintptr_t op, const void *arg)
{
    register uintptr_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void bm_sh_write0(const char *s)
{
    (void)sh_call(SYS_WRITE0, s);
}

void bm_sh_exit(int code)
{
    bm_flush();
    const uint32_t block[2] = { ADP_STOPPED_APPLICATION_EXIT, (uint32_t)code };
    for (;;) (void)sh_call(SYS_EXIT_EXTENDED, block);
}

void bm_panic(const char *s, int code)
{
    bm_flush();
    bm_sh_write0(s);
    bm_sh_exit(code);
}
