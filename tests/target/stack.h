/*
 * stack.h - worst stack depth of one call, measured by painting: fill the free stack with a
 * pattern, make the call, find the deepest word that changed. The stack is the region
 * __stack_limit .. __stack_top of the board's linker script.
 */
#ifndef NAVCTL_TT_STACK_H
#define NAVCTL_TT_STACK_H

#include <stdint.h>

/* The caller's stack pointer (inlined into the caller). */
static inline uintptr_t tt_sp(void)
{
    uintptr_t sp;
#if defined(__arm__)
    __asm__ volatile("mov %0, sp" : "=r"(sp));
#else
    __asm__ volatile("mv %0, sp" : "=r"(sp));
#endif
    return sp;
}

/* Paints the free stack below the caller's frame (from __stack_limit up to this function's
 * own stack pointer). */
void tt_stack_paint(void);

/* Bytes used below sp (the caller's tt_sp() taken before tt_stack_paint) since the paint. */
uint32_t tt_stack_used(uintptr_t sp);

#endif
