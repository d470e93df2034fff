/* fuzz_input.h - a cursor over the fuzzer's bytes that yields values for the targets. */
#ifndef NAVCTL_FUZZ_INPUT_H
#define NAVCTL_FUZZ_INPUT_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* An invariant of a target: on failure, say which and abort (the fuzzer records the input). */
#define check(c)                                                                       \
    do {                                                                               \
        if (!(c)) {                                                                    \
            fprintf(stderr, "invariant failed at %s:%d: %s\n", __FILE__, __LINE__, #c); \
            abort();                                                                   \
        }                                                                              \
    } while (0)

typedef struct { const uint8_t *p; size_t n; } fz_t;

/* Next byte (0 when the input is exhausted). */
static inline uint8_t fz_u8(fz_t *f)
{
    if (f->n == 0) return 0;
    f->n--;
    return *f->p++;
}

static inline int fz_empty(const fz_t *f) { return f->n == 0; }

/* Next double: either one of the edge values (0, -0, subnormal, huge, Inf, NaN, ...) or the
 * raw bits of the next 8 bytes, or a small "reasonable" value, chosen by a selector byte. */
static inline double fz_double(fz_t *f)
{
    static const double edges[] = { 0.0, -0.0, 4.9406564584124654e-324, 2.2250738585072014e-308,
                                    1.7976931348623157e308, -1.7976931348623157e308, 1e300, -1e300,
                                    1.0 / 0.0, -1.0 / 0.0, 0.0 / 0.0, 1.0, -1.0, 0.5, 1e-9, 1e-12,
                                    2.0, 0.2, 0.4, 0.01, 15.0, 3.0, 1.5, 600.0, -0.9, 90.0, 10.0 };
    const uint8_t sel = fz_u8(f);
    if (sel < 96) return edges[sel % (sizeof edges / sizeof edges[0])];
    if (sel < 160) {
        uint64_t bits = 0;
        for (int i = 0; i < 8; ++i) bits = (bits << 8) | fz_u8(f);
        double d;
        memcpy(&d, &bits, sizeof d);
        return d;
    }
    /* a value in [-32, 32) with 1/256 resolution: plausible positions and gains */
    const int16_t v = (int16_t)(((uint16_t)fz_u8(f) << 8) | fz_u8(f));
    return (double)v / 1024.0;
}

#endif
