/*
 * node_nav_family.c - the navigation's controller on the MFAC family (see node_nav_family.h).
 */
#include "node_nav_family.h"

#include <stddef.h>
#include <stdint.h>

mfacf_config_t node_nav_family_config(const node_nav_config_t *cfg)
{
    mfacf_config_t fc = cfg->family;
    const mfac_config_t *t = &cfg->tracker;
    fc.law = t->law;
    fc.eta = t->eta;
    fc.rho = t->rho;
    fc.lambda = t->lambda;
    fc.mu = t->mu;
    fc.alpha = t->alpha;
    fc.beta = t->beta;
    fc.phi1 = t->phi1;
    fc.eps = t->eps;
    fc.K = t->K;
    fc.u_lim = t->u_lim;
    return fc;
}

uint32_t node_nav_family_controllers(const node_nav_config_t *cfg)
{
    return (cfg->family.form == MFACF_FORM_MIMO && cfg->family.m == 2u) ? 1u : 2u;
}

static navctl_status_t fam_validate(const node_nav_config_t *cfg, const char **param)
{
    const mfacf_config_t fc = node_nav_family_config(cfg);
    const navctl_status_t s = mfacf_validate(&fc);
    if (s != NAVCTL_OK) {
        const char *p = mfacf_status_param(s);
        *param = p != NULL ? p : "tracker";
        return s;
    }
    if (fc.form == MFACF_FORM_MIMO && fc.m > 2u) { /* two axes: 2 x 2, or 1 x 1 per axis */
        *param = "m";
        return NAVCTL_E_P_M;
    }
    return NAVCTL_OK;
}

static navctl_status_t fam_configure(node_nav_t *nn, const node_nav_config_t *cfg)
{
    const mfacf_config_t fc = node_nav_family_config(cfg);
    const uint32_t n = node_nav_family_controllers(cfg);
    for (uint32_t i = 0u; i < n; i++) {
        const navctl_status_t s = mfacf_configure(&nn->fam[i], &fc);
        if (s != NAVCTL_OK) { return s; }
    }
    return NAVCTL_OK;
}

/* One controller's step (m = 1 or 2 channels starting at axis a0), then the limit. */
static navctl_status_t fam_step_one(mfacf_t *t, uint32_t a0, const navctl_real_t *y,
                                    const navctl_real_t *yd_next, navctl_real_t u_max,
                                    navctl_real_t *u, uint8_t *saturated)
{
    const uint32_t m = mfacf_channels(t); /* 2 - a0 at most (configured so) */
    navctl_status_t e = mfacf_step(t, &y[a0], &yd_next[a0], &u[a0]);
    if (e == NAVCTL_OK && u_max > NV_R(0.0)) {
        navctl_real_t raw[2] = { NV_R(0.0), NV_R(0.0) };
        for (uint32_t i = 0u; i < m && a0 + i < 2u; i++) { raw[a0 + i] = u[a0 + i]; }
        e = mfacf_saturate(t, u_max, &u[a0]);
        for (uint32_t i = 0u; i < m && a0 + i < 2u; i++) {
            if (u[a0 + i] != raw[a0 + i]) { *saturated |= (uint8_t)(1u << (a0 + i)); }
        }
    }
    return e;
}

static navctl_status_t nav_fam_step(node_nav_t *nn, const navctl_real_t y[2],
                                    const navctl_real_t yd_next[2], navctl_real_t u_max,
                                    navctl_real_t u[2], uint8_t *saturated)
{
    if (node_nav_family_controllers(&nn->cfg) == 1u) {
        return fam_step_one(&nn->fam[0], 0u, y, yd_next, u_max, u, saturated);
    }
    for (uint32_t i = 0u; i < 2u; i++) {
        const navctl_status_t e = fam_step_one(&nn->fam[i], i, y, yd_next, u_max, u, saturated);
        if (e != NAVCTL_OK) { return e; }
    }
    return NAVCTL_OK;
}

static navctl_status_t fam_end_lap(node_nav_t *nn, const navctl_real_t y[2], navctl_real_t mse[2],
                                   navctl_real_t max_abs_e[2])
{
    if (node_nav_family_controllers(&nn->cfg) == 1u) {
        navctl_status_t e = mfacf_end_iteration(&nn->fam[0], y);
        for (uint32_t i = 0u; i < 2u && e == NAVCTL_OK; i++) {
            e = mfacf_last_channel_metrics(&nn->fam[0], i, &mse[i], &max_abs_e[i]);
        }
        return e;
    }
    for (uint32_t i = 0u; i < 2u; i++) {
        navctl_status_t e = mfacf_end_iteration(&nn->fam[i], &y[i]);
        if (e == NAVCTL_OK) { e = mfacf_last_channel_metrics(&nn->fam[i], 0u, &mse[i], &max_abs_e[i]); }
        if (e != NAVCTL_OK) { return e; }
    }
    return NAVCTL_OK;
}

const node_nav_ctrl_ops_t node_nav_family_ctrl = { fam_validate, fam_configure, nav_fam_step, fam_end_lap };
