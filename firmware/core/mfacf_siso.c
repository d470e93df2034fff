/*
 * mfacf_siso.c - one step of the partial-form (SPEC 6.3) and full-form (6.4) MFAC, SISO.
 * pfdl(L) is ffdl(Ly = 0, Lu = L) operation for operation (SPEC 6.8 R2), so one routine runs
 * both: phi = (y part phi_1..phi_Ly, u part phi_c..phi_n), c = Ly + 1 (1-based).
 * Every expression is evaluated in the order SPEC writes it.
 */
#include "mfacf_impl.h"

navctl_status_t mfacf_step_siso(mfacf_t *t, navctl_real_t y, navctl_real_t yd_next, navctl_real_t *u)
{
    const mfacf_config_t *c = &t->cfg;
    const uint32_t k = t->k;
    const uint32_t ly = t->ly;
    const uint32_t lu = t->lu;
    const uint32_t np = t->np;
    const uint32_t ci = ly; /* 0-based control entry */

    /* increments: D[j] = du(k-1-j) for j < Lu, dyk = dy(k) */
    navctl_real_t D[MFACF_N_MAX];
    navctl_real_t phi[MFACF_N_MAX];
    navctl_real_t dH[MFACF_N_MAX];
    for (uint32_t j = 0u; j < MFACF_N_MAX; ++j) { /* defined values for the analysers */
        D[j] = NV_R(0.0);
        phi[j] = NV_R(0.0);
        dH[j] = NV_R(0.0);
    }
    D[0] = t->ub1[0] - t->ub2[0];
    for (uint32_t j = 1u; j < lu; ++j) { D[j] = t->du_h[j - 1u]; }
    const navctl_real_t dyk = y - t->y1[0];

    navctl_real_t e_k = NV_R(0.0);
    bool reset = false;
    if (k == 1u) {
        for (uint32_t i = 0u; i < np; ++i) { phi[i] = t->phi0[i]; }
    } else {
        e_k = t->yd1[0] - y;
        /* dH = (dy(k-1), .., dy(k-Ly), du(k-1), .., du(k-Lu)) */
        for (uint32_t i = 0u; i < ly; ++i) { dH[i] = t->dy_h[i]; }
        for (uint32_t j = 0u; j < lu; ++j) { dH[ly + j] = D[j]; }
        const navctl_real_t r = dyk - mfacf_dot(t->phi, dH, np); /* uses only phi[k-1] */
        const navctl_real_t sq = mfacf_sq(dH, np);
        const navctl_real_t nrm = mfacf_norm(dH, np, sq);
        const navctl_real_t De = mfacf_den(c, c->mu, sq, nrm);
        for (uint32_t i = 0u; i < np; ++i) { phi[i] = t->phi[i] + ((c->eta * dH[i]) / De) * r; }
        reset = (k >= 3u) && (phi[ci] <= c->eps || nrm <= c->eps);
    }

    navctl_real_t uf = NV_R(0.0);
    if (t->n > 1u) { uf = t->uf_prev[k] + c->beta * t->e_prev[k + 1u]; }

    navctl_real_t ub = NV_R(0.0);
    if (k > 1u) {
        const navctl_real_t pc = phi[ci];
        const navctl_real_t Dc = mfacf_den(c, c->lambda, pc * pc, NV_FABS(pc));
        navctl_real_t tt = t->ub1[0] + ((t->rho_v[ci] * pc) / Dc) * (yd_next - y);
        if (np >= 2u) {
            /* S: (rho_i*phi_i)*dy(k-i+1) for i = 1..Ly (dy(k) first), then
             *    (rho_i*phi_i)*du(k+Ly-i+1) for i = Ly+2..n (du(k-1) first); one sum from its
             *    first term */
            navctl_real_t S = NV_R(0.0);
            bool first = true;
            for (uint32_t i = 0u; i < ly; ++i) {
                const navctl_real_t d = (i == 0u) ? dyk : t->dy_h[i - 1u];
                const navctl_real_t term = (t->rho_v[i] * phi[i]) * d;
                S = first ? term : S + term;
                first = false;
            }
            for (uint32_t i = ly + 1u; i < np; ++i) {
                const navctl_real_t term = (t->rho_v[i] * phi[i]) * D[i - ly - 1u];
                S = first ? term : S + term;
                first = false;
            }
            tt = tt - (pc * S) / Dc;
        }
        ub = tt;
    }
    if (reset) {
        for (uint32_t i = 0u; i < np; ++i) { phi[i] = t->phi0[i]; }
    }
    const navctl_real_t uk = uf + ub;
    navctl_real_t acc = mfacf_fin(mfacf_fin(NV_R(0.0), uk), e_k);
    for (uint32_t i = 0u; i < np; ++i) { acc = mfacf_fin(acc, phi[i]); }
    if (acc != NV_R(0.0)) { return NAVCTL_E_NUMERIC; }

    /* commit */
    if (k > 1u) { t->e[k] = e_k; }
    t->uf[k] = uf;
    for (uint32_t i = 0u; i < np; ++i) { t->phi[i] = phi[i]; }
    /* the histories keep what the next step reads: du(k-1)..du(k-Lu+1), dy(k)..dy(k-Ly+1) */
    for (uint32_t j = lu - 1u; j > 0u; --j) { t->du_h[j] = t->du_h[j - 1u]; }
    t->du_h[0] = D[0];
    for (uint32_t j = ly; j > 1u; --j) { t->dy_h[j - 1u] = t->dy_h[j - 2u]; }
    t->dy_h[0] = dyk;
    t->ub2[0] = t->ub1[0];
    t->ub1[0] = ub;
    t->y1[0] = y;
    t->yd1[0] = yd_next;
    if (reset) { t->resets += 1u; }
    t->k = k + 1u;
    t->u_last[0] = uk;
    *u = uk;
    return NAVCTL_OK;
}
