/*
 * nmath_check.h - shared by tests/unit/test_nmath.c and tools/bench/bench_nmath.c: the input
 * generator and the ulp error of the portable math functions against x86-64 long double libm
 * (64-bit significand: its own error is about 2^-11 ulp of double, far below what is measured).
 * Host-only code (long double, libm); never part of firmware/.
 */
#ifndef NAVCTL_NMATH_CHECK_H
#define NAVCTL_NMATH_CHECK_H

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "nmath.h"

typedef enum { NMF_EXP, NMF_ATAN, NMF_POW, NMF_SIN, NMF_COS, NMF_ACOS, NMF_COUNT } nmc_func_t;
static const char *const NMC_NAMES[NMF_COUNT] = { "exp", "atan", "pow", "sin", "cos", "acos" };

typedef struct { uint64_t s; } nmc_rng_t;

/* xorshift64*: deterministic, the same sequence on every run. */
static inline uint64_t nmc_next(nmc_rng_t *r)
{
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    return r->s * UINT64_C(2685821657736338717);
}
static inline double nmc_unit(nmc_rng_t *r) { return (double)(nmc_next(r) >> 11) * 0x1p-53; }
static inline double nmc_uniform(nmc_rng_t *r, double a, double b) { return a + (b - a) * nmc_unit(r); }
/* |x| log-uniform in [2^e0, 2^e1], random sign if sign != 0 */
static inline double nmc_loguni(nmc_rng_t *r, double e0, double e1, int sign)
{
    double x = exp2(nmc_uniform(r, e0, e1));
    if (sign && (nmc_next(r) & 1u)) x = -x;
    return x;
}

/* Error of `got` against the reference `ref` in ulps of the type with p significand bits and
 * minimum exponent emin (ulp of |ref|'s binade; subnormals use the fixed spacing). Equal
 * special values (both NaN, equal infinities, signed zeros equal) give 0; a mismatch in kind
 * gives +Inf. */
static inline double nmc_ulp_err(long double got, long double ref, int p, int emin)
{
    if (isnan(ref) || isnan(got)) return (isnan(ref) && isnan(got)) ? 0.0 : INFINITY;
    /* a reference beyond the type's range must come out as the infinity it rounds to */
    const long double rt = p == FLT_MANT_DIG ? (long double)(float)ref : (long double)(double)ref;
    if (isinf(rt) || isinf(got)) return got == rt ? 0.0 : INFINITY;
    long double a = fabsl(ref);
    int e;
    if (a == 0.0L) e = emin; else { frexpl(a, &e); e -= 1; if (e < emin) e = emin; }
    long double ulp = ldexpl(1.0L, e - p + 1);
    return (double)(fabsl(got - ref) / ulp);
}

/* One input (x, y) and the function's double result and reference. */
static inline double nmc_eval_d(nmc_func_t f, double x, double y, long double *ref)
{
    switch (f) {
    case NMF_EXP: *ref = expl(x); return nm_exp(x);
    case NMF_ATAN: *ref = atanl(x); return nm_atan(x);
    case NMF_POW: *ref = powl(x, y); return nm_pow(x, y);
    case NMF_SIN: *ref = sinl(x); return nm_sin(x);
    case NMF_COS: *ref = cosl(x); return nm_cos(x);
    default: *ref = acosl(x); return nm_acos(x);
    }
}

static inline float nmc_eval_f(nmc_func_t f, float x, float y, long double *ref)
{
    switch (f) {
    case NMF_EXP: *ref = expl(x); return nm_expf(x);
    case NMF_ATAN: *ref = atanl(x); return nm_atanf(x);
    case NMF_POW: *ref = powl(x, y); return nm_powf(x, y);
    case NMF_SIN: *ref = sinl(x); return nm_sinf(x);
    case NMF_COS: *ref = cosl(x); return nm_cosf(x);
    default: *ref = acosl(x); return nm_acosf(x);
    }
}

/* The i-th pseudo-random input of function f (double ranges; the float sweep narrows them):
 * mixtures of the ranges the core uses (exp(-atan(pi|x|)), exp(atan(pi|X|)), pow(rho, 2),
 * pow(rho, 1), cos/sin of angles, acos of clamped dot products) and the full domain. */
static inline void nmc_input(nmc_func_t f, nmc_rng_t *r, int is_float, double *x, double *y)
{
    const uint64_t sel = nmc_next(r) % 8u;
    const double big = is_float ? 88.7 : 709.7, small_ = is_float ? -103.9 : -745.1;
    *y = 0.0;
    switch (f) {
    case NMF_EXP:
        if (sel < 3) *x = nmc_uniform(r, small_, big);
        else if (sel < 5) *x = nmc_uniform(r, -2.0, 2.0);
        else if (sel < 7) *x = nmc_loguni(r, -60.0, 0.0, 1);
        else *x = nmc_uniform(r, is_float ? -104.0 : -745.2, is_float ? -87.0 : -708.0); /* subnormal results */
        break;
    case NMF_ATAN:
        if (sel < 4) *x = nmc_uniform(r, -12.0, 12.0);
        else if (sel < 7) *x = nmc_loguni(r, -30.0, 60.0, 1);
        else *x = nmc_loguni(r, -1074.0, 1023.0, 1);
        break;
    case NMF_POW: {
        double lx;
        if (sel < 3) *x = nmc_loguni(r, -20.0, 20.0, 0);
        else if (sel < 5) *x = 1.0 + nmc_loguni(r, -52.0, -1.0, 1);
        else if (sel < 6) *x = nmc_uniform(r, 0.0, 200.0);
        else if (sel < 7) *x = nmc_loguni(r, is_float ? -149.0 : -1074.0, is_float ? 127.0 : 1023.0, 0);
        else *x = -nmc_loguni(r, -10.0, 10.0, 0);
        lx = log(fabs(*x));
        if (*x < 0.0) { /* integer exponents */
            *y = (double)((int64_t)(nmc_next(r) % 61u) - 30);
        } else if (sel == 5) {
            *y = (double)(nmc_next(r) % 4u); /* pow(rho, n), pow(rho, n - 1) */
        } else {
            const double lim = (is_float ? 88.0 : 709.0) / (fabs(lx) > 1e-300 ? fabs(lx) : 1e-300);
            *y = nmc_uniform(r, -1.0, 1.0) * (lim < 1e6 ? lim : 1e6);
            if (nmc_next(r) % 4u == 0u) *y = nmc_uniform(r, -4.0, 4.0);
        }
        break;
    }
    case NMF_SIN:
    case NMF_COS:
        if (sel < 3) *x = nmc_uniform(r, -10.0, 10.0);
        else if (sel < 4) *x = nmc_uniform(r, -4.0, 4.0) * 1.5707963267948966 + nmc_uniform(r, -1e-6, 1e-6);
        else if (sel < 6) *x = nmc_loguni(r, -30.0, 30.0, 1);
        else if (sel < 7) *x = nmc_loguni(r, 30.0, is_float ? 127.0 : 1023.0, 1);
        else *x = nmc_uniform(r, -1e6, 1e6);
        break;
    default:
        if (sel < 5) *x = nmc_uniform(r, -1.0, 1.0);
        else if (sel < 7) *x = 1.0 - nmc_loguni(r, -53.0, 0.0, 0);
        else *x = -1.0 + nmc_loguni(r, -53.0, 0.0, 0);
        break;
    }
}

typedef struct { long n; double max_ulp, sum_ulp; double worst_x, worst_y; } nmc_stat_t;

/* Runs n inputs of f in double (is_float = 0) or float; accumulates the errors. */
static inline nmc_stat_t nmc_sweep(nmc_func_t f, int is_float, long n, uint64_t seed)
{
    nmc_rng_t r = { seed * UINT64_C(0x9E3779B97F4A7C15) + 1u + (uint64_t)f };
    nmc_stat_t s = { 0, 0.0, 0.0, 0.0, 0.0 };
    for (long i = 0; i < n; ++i) {
        double x, y;
        long double ref;
        double err;
        nmc_input(f, &r, is_float, &x, &y);
        if (is_float) {
            const float xf = (float)x, yf = (float)y;
            const float got = nmc_eval_f(f, xf, yf, &ref);
            err = nmc_ulp_err(got, ref, FLT_MANT_DIG, FLT_MIN_EXP - 1);
            x = xf; y = yf;
        } else {
            const double got = nmc_eval_d(f, x, y, &ref);
            err = nmc_ulp_err(got, ref, DBL_MANT_DIG, DBL_MIN_EXP - 1);
        }
        s.n++;
        s.sum_ulp += err;
        if (err > s.max_ulp) { s.max_ulp = err; s.worst_x = x; s.worst_y = y; }
    }
    return s;
}

#endif /* NAVCTL_NMATH_CHECK_H */
