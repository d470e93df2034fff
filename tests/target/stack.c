/* stack.c - stack painting (see stack.h). */
#include "stack.h"

#define TT_PATTERN 0xA5C35A3Cu

extern uint32_t __stack_limit[];

void tt_stack_paint(void)
{
    const uintptr_t sp = tt_sp();
    for (volatile uint32_t *p = __stack_limit; (uintptr_t)(p + 1) <= sp; ++p) *p = TT_PATTERN;
}

uint32_t tt_stack_used(uintptr_t sp)
{
    const volatile uint32_t *p = __stack_limit;
    while ((uintptr_t)p < sp && *p == TT_PATTERN) ++p;
    return (uint32_t)(sp - (uintptr_t)p);
}
