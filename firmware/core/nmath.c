/*
 * nmath.c - portable exp, atan, pow, sin, cos, acos, ceil, fabs in double and float (nmath.h).
 * One algorithm per function, written once (nmath_impl.h) and instantiated for each type;
 * coefficients and tables come from tools/nmath_fit.py (nmath_tab.h). Plain IEEE arithmetic
 * in the written order, integer bit operations through a union (defined in C11), no libm call
 * except sqrt (correctly rounded by IEEE 754), no long double, no writable data.
 */
#include "nmath.h"

#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>

#include "nmath_tab.h"

/* The algorithms rely on every operation being rounded to its type (no x87-style excess
 * precision) and, by the build flags, on no contraction into fused multiply-adds. */
#if !defined(FLT_EVAL_METHOD) || FLT_EVAL_METHOD != 0
#error "nmath needs FLT_EVAL_METHOD == 0 (SSE2, ARM, RISC-V; not x87)"
#endif

/* ---------------------------------------------------------------- double */
#define NM_T double
#define NM_U uint64_t
#define NM_I int64_t
#define NM_UI uint64_t
#define NM_S(n) n##_d
#define NM_PUB(n) n
#define NM_C(x) x
#define NM_MANT 52
#define NM_EXPBITS 11
#define NM_EXP_FIELD 0x7FFu
#define NM_BIAS 1023
#define NM_MANT_MASK UINT64_C(0x000FFFFFFFFFFFFF)
#define NM_SPLIT 134217729.0 /* 2^27 + 1 */
#define NM_SQRT sqrt
#define NM_EXP_OVF 709.79     /* > ln(DBL_MAX) = 709.7827; between, the scaling overflows */
#define NM_EXP_UNF (-745.2)   /* < ln(2^-1075) = -745.1332; between, it rounds to 0 */
#define NM_EXP_TINY 5.5511151231257827e-17 /* 2^-54: e^x rounds to 1 + x */
#define NM_INT_LIMIT 9007199254740992.0    /* 2^53 */
#define NM_ATAN_TINY 3.7252902984619141e-09 /* 2^-28 */
#define NM_ATAN_HUGE 1.8014398509481984e16  /* 2^54: atan rounds to pi/2 above */
#define NM_SIN_TINY 7.4505805969238281e-09  /* 2^-27 */
#define NM_COS_TINY 7.4505805969238281e-09  /* 2^-27 */
#define NM_PIO4 0.78539816339744828        /* pi/4 rounded down */
#define NM_CW_LIMIT 1048576.0               /* 2^20: k < 2^20 in Cody-Waite */
#include "nmath_impl.h"
#undef NM_T
#undef NM_U
#undef NM_I
#undef NM_UI
#undef NM_S
#undef NM_PUB
#undef NM_C
#undef NM_MANT
#undef NM_EXPBITS
#undef NM_EXP_FIELD
#undef NM_BIAS
#undef NM_MANT_MASK
#undef NM_SPLIT
#undef NM_SQRT
#undef NM_EXP_OVF
#undef NM_EXP_UNF
#undef NM_EXP_TINY
#undef NM_INT_LIMIT
#undef NM_ATAN_TINY
#undef NM_ATAN_HUGE
#undef NM_SIN_TINY
#undef NM_COS_TINY
#undef NM_PIO4
#undef NM_CW_LIMIT

/* ---------------------------------------------------------------- float */
#define NM_T float
#define NM_U uint32_t
#define NM_I int32_t
#define NM_UI uint32_t
#define NM_S(n) n##_f
#define NM_PUB(n) n##f
#define NM_C(x) x##f
#define NM_MANT 23
#define NM_EXPBITS 8
#define NM_EXP_FIELD 0xFFu
#define NM_BIAS 127
#define NM_MANT_MASK UINT32_C(0x007FFFFF)
#define NM_SPLIT 4097.0f /* 2^12 + 1 */
#define NM_SQRT sqrtf
#define NM_EXP_OVF 88.73f     /* > ln(FLT_MAX) = 88.7228 */
#define NM_EXP_UNF (-104.0f)  /* < ln(2^-150) = -103.972 */
#define NM_EXP_TINY 2.98023224e-08f /* 2^-25 */
#define NM_INT_LIMIT 16777216.0f    /* 2^24 */
#define NM_ATAN_TINY 1.22070312e-04f /* 2^-13 */
#define NM_ATAN_HUGE 67108864.0f     /* 2^26 */
#define NM_SIN_TINY 2.44140625e-04f  /* 2^-12 */
#define NM_COS_TINY 2.44140625e-04f  /* 2^-12 */
#define NM_PIO4 0.785398185f         /* pi/4 rounded up: within the kernels' range */
#define NM_CW_LIMIT 128.0f           /* 2^7 */
#include "nmath_impl.h"
