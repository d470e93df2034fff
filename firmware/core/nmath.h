/*
 * nmath.h - portable math of the core: exp, atan, pow, sin, cos, acos, ceil, fabs in double
 * (nm_exp, ...) and float (nm_expf, ...), written for the project (firmware/core/nmath.c).
 *
 * Same C code on every target: only +, -, *, / and integer operations, evaluated in the
 * written order (build with -ffp-contract=off; FLT_EVAL_METHOD must be 0), no long double,
 * no libm call, tables of at most a few hundred bytes, no globals. The results are therefore
 * the same bits on x86-64, Cortex-M and RISC-V, which libm does not give (toolchains differ
 * by a few ulp). Accuracy (measured, README): under 1 ulp in round-to-nearest for every
 * finite input; special values as C11 Annex F (errno and floating-point flags are not set).
 * sqrt is not here: IEEE sqrt is correctly rounded everywhere, the core keeps libm's.
 * Selected for the core with -DNAVCTL_PORTABLE_MATH (the NV_* names of navctl.h).
 */
#ifndef NAVCTL_NMATH_H
#define NAVCTL_NMATH_H

#include <stdint.h>

/* e^x. Overflow gives +Inf (x > ~709.78 / 88.72), underflow a subnormal or +0; exp(NaN) = NaN,
 * exp(-Inf) = +0, exp(+Inf) = +Inf. */
double nm_exp(double x);
float nm_expf(float x);

/* Arctangent in [-pi/2, pi/2]; atan(+-0) = +-0, atan(+-Inf) = +-pi/2 (rounded), NaN -> NaN. */
double nm_atan(double x);
float nm_atanf(float x);

/* x^y with C11 Annex F's special cases (pow(x, +-0) = 1, pow(1, y) = 1 even for NaN, signed
 * zeros and infinities for x = +-0 / +-Inf, NaN for finite x < 0 and non-integer y, ...). */
double nm_pow(double x, double y);
float nm_powf(float x, float y);

/* Sine and cosine of x radians, any finite x (exact argument reduction for huge |x|);
 * sin(+-0) = +-0, +-Inf and NaN give NaN. */
double nm_sin(double x);
float nm_sinf(float x);
double nm_cos(double x);
float nm_cosf(float x);

/* Arccosine in [0, pi] for x in [-1, 1]; acos(1) = +0; |x| > 1 or NaN gives NaN. */
double nm_acos(double x);
float nm_acosf(float x);

/* Smallest integer value >= x (exact); ceil(-0.5) = -0, +-0, +-Inf and NaN returned as is. */
double nm_ceil(double x);
float nm_ceilf(float x);

/* |x| (clears the sign bit, also of NaN and -0). Inline: as cheap as the compiler's fabs. */
static inline double nm_fabs(double x)
{
    union { double f; uint64_t u; } p; /* C11 6.5.2.3: reading another member reinterprets */
    p.f = x;
    p.u &= ~(UINT64_C(1) << 63);
    return p.f;
}
static inline float nm_fabsf(float x)
{
    union { float f; uint32_t u; } p;
    p.f = x;
    p.u &= ~(UINT32_C(1) << 31);
    return p.f;
}

#endif /* NAVCTL_NMATH_H */
