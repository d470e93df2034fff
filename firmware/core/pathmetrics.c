/* pathmetrics.c - incremental path metrics (SPEC "Path metrics"); see pathmetrics.h. */
#include "pathmetrics.h"

#include <limits.h>
#include <math.h>

navctl_real_t pm_fixed_deg(int i)
{
    switch (i) {
    case 0: return NV_R(5.0);
    case 1: return NV_R(10.0);
    case 2: return NV_R(20.0);
    case 3: return NV_R(30.0);
    case 4: return NV_R(45.0);
    default: return NV_R(0.0);
    }
}

void pm_config_default(pm_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    cfg->dim = 2;
    cfg->turn_deg = NV_R(10.0);
}

navctl_status_t pm_configure(pm_t *m, const pm_config_t *cfg)
{
    if (cfg == NULL) {
        return NAVCTL_E_NULL;
    }
    return pm_init(m, cfg->dim, cfg->turn_deg);
}

navctl_status_t pm_init(pm_t *m, int dim, navctl_real_t turn_deg)
{
    if (m == NULL) {
        return NAVCTL_E_NULL;
    }
    if (dim != 2 && dim != 3) {
        return NAVCTL_E_P_DIM;
    }
    if (!(NV_ISFINITE(turn_deg) && turn_deg > NV_R(0.0) && turn_deg < NV_R(180.0))) {
        return NAVCTL_E_P_TURN_DEG;
    }
    m->dim = dim;
    m->turn_deg = turn_deg;
    m->n_points = 0u;
    for (int i = 0; i < 3; i++) {
        m->last[i] = NV_R(0.0);
        m->u_prev[i] = NV_R(0.0);
    }
    m->have_u = false;
    m->length = NV_R(0.0);
    m->min_clear = (navctl_real_t)INFINITY;
    m->turns = 0;
    for (int i = 0; i < PM_N_FIXED; i++) {
        m->turns_fixed[i] = 0;
    }
    m->iterations = 0;
    m->n_vt = 0;
    for (size_t i = 0; i < PM_VT_CAPACITY; i++) {
        m->vt_steps[i] = 0;
    }
    m->vt_overflow = false;
    return NAVCTL_OK;
}

navctl_status_t pm_add_point(pm_t *m, const navctl_real_t *x, navctl_real_t clearance)
{
    if (m == NULL || x == NULL) {
        return NAVCTL_E_NULL;
    }
    if (m->dim != 2 && m->dim != 3) {
        return NAVCTL_E_STATE;
    }
    const int dim = m->dim;
    for (int i = 0; i < dim; i++) {
        if (!NV_ISFINITE(x[i])) {
            return NAVCTL_E_NONFINITE;
        }
    }
    if (isnan(clearance) != 0) {
        return NAVCTL_E_NONFINITE;
    }

    if (m->n_points > 0u) {
        navctl_real_t s[3] = {x[0] - m->last[0], x[1] - m->last[1], NV_R(0.0)};
        if (dim == 3) {
            s[2] = x[2] - m->last[2];
        }
        navctl_real_t sq = s[0] * s[0] + s[1] * s[1];
        if (dim == 3) {
            sq = sq + s[2] * s[2];
        }
        navctl_real_t len = NV_SQRT(sq);
        if (!NV_ISFINITE(len)) {
            return NAVCTL_E_NUMERIC;
        }
        m->length = m->length + len;
        if (len >= PM_MIN_STEP) {
            navctl_real_t u[3] = {s[0] / len, s[1] / len, NV_R(0.0)};
            if (dim == 3) {
                u[2] = s[2] / len;
            }
            if (m->have_u) {
                navctl_real_t c = m->u_prev[0] * u[0] + m->u_prev[1] * u[1];
                if (dim == 3) {
                    c = c + m->u_prev[2] * u[2];
                }
                if (c > NV_R(1.0)) {
                    c = NV_R(1.0);
                }
                if (c < NV_R(-1.0)) {
                    c = NV_R(-1.0);
                }
                navctl_real_t deg = (NV_ACOS(c) * NV_R(180.0)) / NAVCTL_PI;
                if (deg > m->turn_deg) {
                    m->turns += 1;
                }
                for (int i = 0; i < PM_N_FIXED; i++) {
                    if (deg > pm_fixed_deg(i)) {
                        m->turns_fixed[i] += 1;
                    }
                }
            }
            for (int i = 0; i < 3; i++) {
                m->u_prev[i] = u[i];
            }
            m->have_u = true;
        }
    }
    if (clearance < m->min_clear) {
        m->min_clear = clearance;
    }
    for (int i = 0; i < 3; i++) {
        m->last[i] = (i < dim) ? x[i] : NV_R(0.0);
    }
    m->n_points += 1u;
    return NAVCTL_OK;
}

navctl_status_t pm_add_vt(pm_t *m, long j)
{
    if (m == NULL) {
        return NAVCTL_E_NULL;
    }
    if (m->n_vt >= 0 && (size_t)m->n_vt < PM_VT_CAPACITY) {
        m->vt_steps[m->n_vt] = j;
    } else {
        m->vt_overflow = true;
    }
    if (m->n_vt < LONG_MAX) {
        m->n_vt += 1;
    }
    return NAVCTL_OK;
}

navctl_status_t pm_set_iterations(pm_t *m, long iterations)
{
    if (m == NULL) {
        return NAVCTL_E_NULL;
    }
    m->iterations = iterations;
    return NAVCTL_OK;
}

navctl_status_t pm_result(const pm_t *m, pm_result_t *r)
{
    if (m == NULL || r == NULL) {
        return NAVCTL_E_NULL;
    }
    r->length = m->length;
    r->min_clear = m->min_clear;
    r->turns = m->turns;
    for (int i = 0; i < PM_N_FIXED; i++) {
        r->turns_fixed[i] = m->turns_fixed[i];
    }
    const long n_plus_1 = m->turns + 1;
    r->Q = m->min_clear / (navctl_real_t)n_plus_1;
    r->iterations = m->iterations;
    r->n_vt = m->n_vt;
    if (m->n_vt < 0) {
        r->n_vt_stored = 0u;
    } else if ((size_t)m->n_vt < PM_VT_CAPACITY) {
        r->n_vt_stored = (size_t)m->n_vt;
    } else {
        r->n_vt_stored = PM_VT_CAPACITY;
    }
    r->vt_overflow = m->vt_overflow;
    r->n_points = m->n_points;
    return NAVCTL_OK;
}
