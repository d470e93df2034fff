/*
 * navctl.h - types shared by every firmware/core module: the real type, the status codes,
 * the version. Pure C11: no OS header, no heap, no globals.
 */
#ifndef NAVCTL_H
#define NAVCTL_H

#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#define NAVCTL_VERSION "0.1.0"

/* The one real type of the core. Double by default; -DNAVCTL_REAL_FLOAT selects float
 * (SPEC section 5). The NV_* names are the math functions for that type: libm by default,
 * the project's own (nmath.h: the same bits on every target) with -DNAVCTL_PORTABLE_MATH.
 * NV_SQRT is always IEEE sqrt (correctly rounded on every target). */
#ifdef NAVCTL_PORTABLE_MATH
#include "nmath.h"
#endif
#ifdef NAVCTL_REAL_FLOAT
typedef float navctl_real_t;
#define NV_R(x) x##f
#define NV_SQRT sqrtf
#ifdef NAVCTL_PORTABLE_MATH
#define NV_EXP nm_expf
#define NV_ATAN nm_atanf
#define NV_POW nm_powf
#define NV_FABS nm_fabsf
#define NV_SIN nm_sinf
#define NV_COS nm_cosf
#define NV_ACOS nm_acosf
#define NV_CEIL nm_ceilf
#else
#define NV_EXP expf
#define NV_ATAN atanf
#define NV_POW powf
#define NV_FABS fabsf
#define NV_SIN sinf
#define NV_COS cosf
#define NV_ACOS acosf
#define NV_CEIL ceilf
#endif
#define NV_ISFINITE(x) isfinite(x)
#else
typedef double navctl_real_t;
#define NV_R(x) x
#define NV_SQRT sqrt
#ifdef NAVCTL_PORTABLE_MATH
#define NV_EXP nm_exp
#define NV_ATAN nm_atan
#define NV_POW nm_pow
#define NV_FABS nm_fabs
#define NV_SIN nm_sin
#define NV_COS nm_cos
#define NV_ACOS nm_acos
#define NV_CEIL nm_ceil
#else
#define NV_EXP exp
#define NV_ATAN atan
#define NV_POW pow
#define NV_FABS fabs
#define NV_SIN sin
#define NV_COS cos
#define NV_ACOS acos
#define NV_CEIL ceil
#endif
#define NV_ISFINITE(x) isfinite(x)
#endif

/* pi to more digits than any real type holds (C11 has no M_PI). */
#define NAVCTL_PI NV_R(3.14159265358979323846264338327950288)

/* Status codes of every core call. 0 is success; NAVCTL_E_P_* name the first invalid
 * parameter found by a *_configure call (SPEC ranges); the others describe a run-time error.
 * Any call that returns an error leaves the module's state unchanged. */
typedef enum {
    NAVCTL_OK = 0,
    NAVCTL_E_NULL = 1,      /* a required pointer argument is NULL */
    NAVCTL_E_STATE = 2,     /* call not valid now (not configured, past K, ...) */
    NAVCTL_E_NONFINITE = 3, /* an input value is NaN or infinite */
    NAVCTL_E_NUMERIC = 4,   /* the result would be non-finite (overflow) */
    NAVCTL_E_CAPACITY = 5,  /* more items than the compile-time capacity */
    NAVCTL_E_RANGE = 6,     /* an input is out of its valid range */
    NAVCTL_E_BUFFER = 7,    /* a caller buffer is too small or malformed */
    NAVCTL_E_CORRUPT = 8,   /* saved data: bad magic, version, size or checksum */
    NAVCTL_E_MISMATCH = 9,  /* saved data was made with another configuration or type */

    /* tracker parameters (mfac_config_t) */
    NAVCTL_E_P_LAW = 100,
    NAVCTL_E_P_ETA,
    NAVCTL_E_P_RHO,
    NAVCTL_E_P_LAMBDA,
    NAVCTL_E_P_MU,
    NAVCTL_E_P_ALPHA,
    NAVCTL_E_P_BETA,
    NAVCTL_E_P_PHI1,
    NAVCTL_E_P_EPS,
    NAVCTL_E_P_K,
    NAVCTL_E_P_U_LIM,

    /* planner parameters (apf_config_t) */
    NAVCTL_E_P_METHOD = 200,
    NAVCTL_E_P_DIM,
    NAVCTL_E_P_KAPPA,
    NAVCTL_E_P_APF_BETA,
    NAVCTL_E_P_PO,
    NAVCTL_E_P_STEP,
    NAVCTL_E_P_J,
    NAVCTL_E_P_APF_ALPHA,
    NAVCTL_E_P_D,
    NAVCTL_E_P_N,
    NAVCTL_E_P_LM_RATIO,
    NAVCTL_E_P_LM_COS,
    NAVCTL_E_P_VT_SIDE,
    NAVCTL_E_P_VT_TURN_DEG,
    NAVCTL_E_P_VT_TIMEOUT,
    NAVCTL_E_P_GOAL_TOL,
    NAVCTL_E_P_TURN_DEG,
    NAVCTL_E_P_START,       /* start not finite, on a source point or inside a cylinder */
    NAVCTL_E_P_GOAL,        /* goal not finite, on a source point or inside a cylinder */

    /* MFAC family parameters (mfacf_config_t, SPEC 6.7); their names and texts come from
     * mfacf_status_param / mfacf_status_str (mfacf.h), so that an image with the compact
     * form only carries none of them */
    NAVCTL_E_P_FORM = 300,
    NAVCTL_E_P_L,
    NAVCTL_E_P_LY,
    NAVCTL_E_P_LU,
    NAVCTL_E_P_M,
    NAVCTL_E_P_RHO_VEC,
    NAVCTL_E_P_PHI_INIT,
    NAVCTL_E_P_PHI1_MATRIX,  /* Phi1 */
    NAVCTL_E_P_PHI_MAX,
    NAVCTL_E_P_Q
} navctl_status_t;

/* Returns a static, human-readable description of s (never NULL). On an MCU (no hosted OS)
 * or with -DNAVCTL_COMPACT_STATUS, a parameter code's text is its rule only (name:
 * navctl_status_param); -DNAVCTL_FULL_STATUS keeps the full texts there. */
const char *navctl_status_str(navctl_status_t s);

/* Returns the parameter's name (as in SPEC and the CLI) for a NAVCTL_E_P_* code, else NULL. */
const char *navctl_status_param(navctl_status_t s);

/* SPEC's one MSE routine (the tracking metric; mfac_last_metrics uses it): (sum of e[i]^2 for
 * i = 0..n-1, in order) / divisor; max |e| too. NAVCTL_E_NULL for a NULL pointer,
 * NAVCTL_E_RANGE if n == 0 or divisor <= 0. */
navctl_status_t navctl_mse(const navctl_real_t *e, size_t n, navctl_real_t divisor,
                           navctl_real_t *mse, navctl_real_t *max_abs_e);

#endif /* NAVCTL_H */
