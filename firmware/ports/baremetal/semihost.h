/*
 * semihost.h - the few semihosting calls the qemu images use (ARM "bkpt 0xab" and the RISC-V
 * slli/ebreak/srai sequence; implemented in boards/<arch>/semihost.c). On real hardware
 * without a debugger these calls stop the core: a product image leaves them out.
 */
#ifndef NAVCTL_BM_SEMIHOST_H
#define NAVCTL_BM_SEMIHOST_H

#include <stdint.h>

/* Writes the NUL-terminated string s to the host's console (SYS_WRITE0). */
void bm_sh_write0(const char *s);

/* Ends the emulation with exit status code (SYS_EXIT_EXTENDED); does not return. */
void bm_sh_exit(int code) __attribute__((noreturn));

/* Prints s, then exits with status code (used by fault handlers). */
void bm_panic(const char *s, int code) __attribute__((noreturn));

#endif
