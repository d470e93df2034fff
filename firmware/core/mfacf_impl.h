/*
 * mfacf_impl.h - internals shared by mfacf.c, mfacf_siso.c and mfacf_mimo.c (not an API).
 * SPEC 6.2's sums, norms and denominators, evaluated exactly as written there.
 */
#ifndef NAVCTL_MFACF_IMPL_H
#define NAVCTL_MFACF_IMPL_H

#include <math.h>

#include "mfacf.h"

/* sq(v) = sum(v_i*v_i), i = 1..n in order, starting from the first term (n >= 1). */
static inline navctl_real_t mfacf_sq(const navctl_real_t *v, uint32_t n)
{
    navctl_real_t s = v[0] * v[0];
    for (uint32_t i = 1u; i < n; ++i) { s = s + v[i] * v[i]; }
    return s;
}

/* norm(v) = fabs(v_1) for one entry, else sqrt(sq(v)) (sq given). */
static inline navctl_real_t mfacf_norm(const navctl_real_t *v, uint32_t n, navctl_real_t sq)
{
    return (n == 1u) ? NV_FABS(v[0]) : NV_SQRT(sq);
}

/* dot(a, b) = sum(a_i*b_i), starting from the first term (n >= 1). */
static inline navctl_real_t mfacf_dot(const navctl_real_t *a, const navctl_real_t *b, uint32_t n)
{
    navctl_real_t s = a[0] * b[0];
    for (uint32_t i = 1u; i < n; ++i) { s = s + a[i] * b[i]; }
    return s;
}

/* Denominator of the law: base + alpha*sq (conventional) or base + alpha*exp(-atan(pi*norm))
 * (exponential); base is lambda (control) or mu (estimator). */
static inline navctl_real_t mfacf_den(const mfacf_config_t *c, navctl_real_t base, navctl_real_t sq,
                                      navctl_real_t norm)
{
    if (c->law == MFAC_LAW_CONVENTIONAL) { return base + c->alpha * sq; }
    return base + c->alpha * NV_EXP(-NV_ATAN(NAVCTL_PI * norm));
}

/* Accumulates x*0 (0 for finite x, NaN otherwise): the sum stays 0 only if every x is finite. */
static inline navctl_real_t mfacf_fin(navctl_real_t acc, navctl_real_t x)
{
    return acc + x * NV_R(0.0);
}

/* The pfdl/ffdl and mimo steps: inputs already checked (configured, k <= K, finite y, yd). */
navctl_status_t mfacf_step_siso(mfacf_t *t, navctl_real_t y, navctl_real_t yd_next, navctl_real_t *u);
navctl_status_t mfacf_step_mimo(mfacf_t *t, const navctl_real_t *y, const navctl_real_t *yd_next,
                                navctl_real_t *u);

#endif /* NAVCTL_MFACF_IMPL_H */
