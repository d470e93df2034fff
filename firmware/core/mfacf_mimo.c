/*
 * mfacf_mimo.c - one step of the MIMO compact-form MFAC (SPEC 6.5), m inputs = m outputs,
 * Frobenius norm, whole-matrix reset. Phi is row-major: Phi_ij at [i*m + j]. Every loop order
 * and expression is the one SPEC writes.
 */
#include "mfacf_impl.h"

navctl_status_t mfacf_step_mimo(mfacf_t *t, const navctl_real_t *y, const navctl_real_t *yd_next,
                                navctl_real_t *u)
{
    const mfacf_config_t *c = &t->cfg;
    const uint32_t k = t->k;
    const uint32_t m = t->m;
    const uint32_t mm = t->np;

    navctl_real_t du[MFACF_M_MAX];
    navctl_real_t P[MFACF_PHI_MAX_ENTRIES];
    for (uint32_t j = 0u; j < MFACF_M_MAX; ++j) { du[j] = NV_R(0.0); }
    for (uint32_t j = 0u; j < MFACF_PHI_MAX_ENTRIES; ++j) { P[j] = NV_R(0.0); }
    for (uint32_t j = 0u; j < m; ++j) { du[j] = t->ub1[j] - t->ub2[j]; }

    navctl_real_t e_k[MFACF_M_MAX];
    bool reset = false;
    if (k == 1u) {
        for (uint32_t i = 0u; i < mm; ++i) { P[i] = t->phi0[i]; }
        for (uint32_t i = 0u; i < m; ++i) { e_k[i] = NV_R(0.0); }
    } else {
        for (uint32_t i = 0u; i < m; ++i) { e_k[i] = t->yd1[i] - y[i]; }
        const navctl_real_t sq = mfacf_sq(du, m);
        const navctl_real_t nrm = mfacf_norm(du, m, sq);
        const navctl_real_t De = mfacf_den(c, c->mu, sq, nrm);
        navctl_real_t r[MFACF_M_MAX];
        navctl_real_t w[MFACF_M_MAX];
        for (uint32_t i = 0u; i < m; ++i) {
            const navctl_real_t dy = y[i] - t->y1[i];
            r[i] = dy - mfacf_dot(&t->phi[(size_t)i * m], du, m); /* every r_i before any update */
        }
        for (uint32_t j = 0u; j < m; ++j) { w[j] = (c->eta * du[j]) / De; }
        for (uint32_t i = 0u; i < m; ++i) {
            for (uint32_t j = 0u; j < m; ++j) { P[i * m + j] = t->phi[i * m + j] + w[j] * r[i]; }
        }
        if (k >= 3u) {
            bool diag = false;
            for (uint32_t i = 0u; i < m; ++i) {
                const navctl_real_t pii = P[i * m + i];
                if (pii <= c->eps || (c->phi_max_set && pii > c->phi_max)) { diag = true; }
            }
            reset = diag || nrm <= c->eps;
        }
    }

    navctl_real_t uf[MFACF_M_MAX];
    for (uint32_t i = 0u; i < m; ++i) {
        uf[i] = NV_R(0.0);
        if (t->n > 1u) { uf[i] = t->uf_prev[k * m + i] + c->beta * t->e_prev[(k + 1u) * m + i]; }
    }

    navctl_real_t ub[MFACF_M_MAX];
    if (k == 1u) {
        for (uint32_t j = 0u; j < m; ++j) { ub[j] = NV_R(0.0); }
    } else {
        const navctl_real_t sq = mfacf_sq(P, mm);
        const navctl_real_t Dc = mfacf_den(c, c->lambda, sq, mfacf_norm(P, mm, sq));
        navctl_real_t d[MFACF_M_MAX];
        for (uint32_t i = 0u; i < m; ++i) { d[i] = yd_next[i] - y[i]; }
        for (uint32_t j = 0u; j < m; ++j) {
            navctl_real_t S = ((c->rho * P[j]) / Dc) * d[0]; /* i = 1: Phi_1j */
            for (uint32_t i = 1u; i < m; ++i) { S = S + ((c->rho * P[i * m + j]) / Dc) * d[i]; }
            ub[j] = t->ub1[j] + S; /* S_j complete, then added once */
        }
    }
    if (reset) {
        for (uint32_t i = 0u; i < mm; ++i) { P[i] = t->phi0[i]; }
    }
    navctl_real_t uk[MFACF_M_MAX];
    navctl_real_t acc = NV_R(0.0);
    for (uint32_t i = 0u; i < m; ++i) {
        uk[i] = uf[i] + ub[i];
        acc = mfacf_fin(mfacf_fin(acc, uk[i]), e_k[i]);
    }
    for (uint32_t i = 0u; i < mm; ++i) { acc = mfacf_fin(acc, P[i]); }
    if (acc != NV_R(0.0)) { return NAVCTL_E_NUMERIC; }

    /* commit */
    for (uint32_t i = 0u; i < m; ++i) {
        if (k > 1u) { t->e[k * m + i] = e_k[i]; }
        t->uf[k * m + i] = uf[i];
        t->ub2[i] = t->ub1[i];
        t->ub1[i] = ub[i];
        t->y1[i] = y[i];
        t->yd1[i] = yd_next[i];
        t->u_last[i] = uk[i];
        u[i] = uk[i];
    }
    for (uint32_t i = 0u; i < mm; ++i) { t->phi[i] = P[i]; }
    if (reset) { t->resets += 1u; }
    t->k = k + 1u;
    return NAVCTL_OK;
}
