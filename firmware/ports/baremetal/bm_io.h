/*
 * bm_io.h - minimal console output for the images (no printf: small and stack-light),
 * buffered per line and written with semihosting.
 */
#ifndef NAVCTL_BM_IO_H
#define NAVCTL_BM_IO_H

#include <stdint.h>

/* Appends the string s to the line buffer (flushed at '\n' or when full). */
void bm_puts(const char *s);

/* Appends v in decimal. */
void bm_putu(uint64_t v);

/* Appends v in decimal with a leading '-' when negative. */
void bm_puti(int64_t v);

/* Appends v as 0x followed by `digits` hex digits. */
void bm_puthex(uint64_t v, unsigned digits);

/* Appends d approximately in decimal (sign, 9 significant digits, exponent): for humans;
 * exact values are printed with bm_putbits. */
void bm_putd(double d);

/* Appends the IEEE-754 bits of d as 16 hex digits. */
void bm_putbits(double d);

/* Writes out whatever is buffered. */
void bm_flush(void);

#endif
