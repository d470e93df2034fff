/*
 * mfacf.c - the MFAC family (SPEC section 6): configuration and validation (6.7), the ILC
 * memory with the optional zero-phase Q-filter (6.6), metrics (6.10), learned state, actuator
 * limit and the family's status texts. The steps are in mfacf_siso.c and mfacf_mimo.c.
 */
#include "mfacf_impl.h"

static void ff_limit(mfacf_t *t, navctl_real_t u_lim, navctl_real_t *u);

static bool ff_finite(navctl_real_t x) { return NV_ISFINITE(x) != 0; }
static bool ff_nonneg(navctl_real_t x) { return ff_finite(x) && x >= NV_R(0.0); }

void mfacf_config_default(mfacf_config_t *cfg, mfacf_form_t form)
{
    if (cfg == NULL) { return; }
    mfac_config_t s1;
    mfac_config_default(&s1);
    cfg->form = form;
    cfg->law = s1.law;
    cfg->eta = s1.eta;
    cfg->rho = s1.rho;
    cfg->lambda = s1.lambda;
    cfg->mu = s1.mu;
    cfg->alpha = s1.alpha;
    cfg->beta = s1.beta;
    cfg->phi1 = s1.phi1;
    cfg->eps = s1.eps;
    cfg->K = s1.K;
    cfg->u_lim = s1.u_lim;
    cfg->L = 1u;
    cfg->Ly = 0u;
    cfg->Lu = 1u;
    cfg->m = 1u;
    cfg->rho_vec_n = 0u;
    cfg->phi_init_n = 0u;
    cfg->Phi1_n = 0u;
    for (uint32_t i = 0u; i < MFACF_N_MAX; ++i) {
        cfg->rho_vec[i] = NV_R(0.0);
        cfg->phi_init[i] = NV_R(0.0);
    }
    for (uint32_t i = 0u; i < MFACF_PHI_MAX_ENTRIES; ++i) { cfg->Phi1[i] = NV_R(0.0); }
    cfg->phi_max_set = false;
    cfg->phi_max = NV_R(0.0);
    cfg->q = NV_R(0.0);
}

/* Section 1's parameters, through mfac_validate (the same rules and codes), and K. */
static navctl_status_t validate_common(const mfacf_config_t *cfg)
{
    mfac_config_t s1;
    mfac_config_default(&s1);
    s1.law = cfg->law;
    s1.eta = cfg->eta;
    s1.rho = cfg->rho;
    s1.lambda = cfg->lambda;
    s1.mu = cfg->mu;
    s1.alpha = cfg->alpha;
    s1.beta = cfg->beta;
    s1.phi1 = cfg->phi1;
    s1.eps = cfg->eps;
    s1.u_lim = cfg->u_lim;
    s1.K = 2u; /* K against the family's own capacity */
    navctl_status_t s = mfac_validate(&s1);
    if (s == NAVCTL_OK && (cfg->K < 2u || cfg->K > MFACF_K_CAPACITY)) { s = NAVCTL_E_P_K; }
    return s;
}

static navctl_status_t validate_vectors(const mfacf_config_t *cfg, uint32_t n, uint32_t ci)
{
    if (cfg->rho_vec_n != 0u) {
        if (cfg->rho_vec_n != n) { return NAVCTL_E_P_RHO_VEC; }
        for (uint32_t i = 0u; i < n; ++i) {
            if (!ff_nonneg(cfg->rho_vec[i])) { return NAVCTL_E_P_RHO_VEC; }
        }
        if (!(cfg->rho_vec[ci] > NV_R(0.0))) { return NAVCTL_E_P_RHO_VEC; }
    }
    if (cfg->phi_init_n != 0u) {
        if (cfg->phi_init_n != n) { return NAVCTL_E_P_PHI_INIT; }
        for (uint32_t i = 0u; i < n; ++i) {
            if (!ff_finite(cfg->phi_init[i])) { return NAVCTL_E_P_PHI_INIT; }
        }
        if (cfg->phi_init[ci] == NV_R(0.0)) { return NAVCTL_E_P_PHI_INIT; }
    }
    if (cfg->Phi1_n != 0u) { return NAVCTL_E_P_PHI1_MATRIX; }
    if (cfg->phi_max_set) { return NAVCTL_E_P_PHI_MAX; }
    return NAVCTL_OK;
}

navctl_status_t mfacf_validate(const mfacf_config_t *cfg)
{
    if (cfg == NULL) { return NAVCTL_E_NULL; }
    if (cfg->form != MFACF_FORM_PFDL && cfg->form != MFACF_FORM_FFDL && cfg->form != MFACF_FORM_MIMO) {
        return NAVCTL_E_P_FORM;
    }
    navctl_status_t s = validate_common(cfg);
    if (s != NAVCTL_OK) { return s; }
    const mfacf_form_t f = cfg->form;
    /* a structure parameter of another form must keep its default */
    const bool pf = (f == MFACF_FORM_PFDL);
    const bool ff = (f == MFACF_FORM_FFDL);
    const bool mi = (f == MFACF_FORM_MIMO);
    if ((pf && (cfg->L < 1u || cfg->L > MFACF_L_MAX)) || (!pf && cfg->L != 1u)) { return NAVCTL_E_P_L; }
    if ((ff && cfg->Ly > MFACF_LY_MAX) || (!ff && cfg->Ly != 0u)) { return NAVCTL_E_P_LY; }
    if ((ff && (cfg->Lu < 1u || cfg->Lu > MFACF_LU_MAX)) || (!ff && cfg->Lu != 1u)) { return NAVCTL_E_P_LU; }
    if ((mi && (cfg->m < 1u || cfg->m > MFACF_M_MAX)) || (!mi && cfg->m != 1u)) { return NAVCTL_E_P_M; }
    if (f == MFACF_FORM_PFDL) {
        s = validate_vectors(cfg, cfg->L, 0u);
    } else if (f == MFACF_FORM_FFDL) {
        s = validate_vectors(cfg, cfg->Ly + cfg->Lu, cfg->Ly);
    } else {
        if (cfg->rho_vec_n != 0u) { return NAVCTL_E_P_RHO_VEC; }
        if (cfg->phi_init_n != 0u) { return NAVCTL_E_P_PHI_INIT; }
        const uint32_t m = cfg->m;
        if (cfg->Phi1_n != 0u) {
            if (cfg->Phi1_n != m * m) { return NAVCTL_E_P_PHI1_MATRIX; }
            for (uint32_t i = 0u; i < m * m; ++i) {
                if (!ff_finite(cfg->Phi1[i])) { return NAVCTL_E_P_PHI1_MATRIX; }
            }
            for (uint32_t i = 0u; i < m; ++i) {
                if (cfg->Phi1[i * m + i] == NV_R(0.0)) { return NAVCTL_E_P_PHI1_MATRIX; }
            }
        }
        if (cfg->phi_max_set && !(ff_finite(cfg->phi_max) && cfg->phi_max > cfg->eps)) {
            return NAVCTL_E_P_PHI_MAX;
        }
    }
    if (s != NAVCTL_OK) { return s; }
    if (!(ff_finite(cfg->q) && cfg->q >= NV_R(0.0) && cfg->q <= NV_R(0.25))) { return NAVCTL_E_P_Q; }
    return NAVCTL_OK;
}

static void ff_clear_memory(mfacf_t *t)
{
    for (uint32_t i = 0u; i < MFACF_MEM; ++i) {
        t->uf[i] = NV_R(0.0);
        t->e[i] = NV_R(0.0);
        t->uf_prev[i] = NV_R(0.0);
        t->e_prev[i] = NV_R(0.0);
    }
}

static void ff_start_iteration(mfacf_t *t)
{
    t->k = 1u;
    for (uint32_t i = 0u; i < MFACF_PHI_MAX_ENTRIES; ++i) { t->phi[i] = t->phi0[i]; }
    for (uint32_t i = 0u; i < MFACF_N_MAX; ++i) { t->du_h[i] = NV_R(0.0); }
    for (uint32_t i = 0u; i < MFACF_LY_MAX; ++i) { t->dy_h[i] = NV_R(0.0); }
    for (uint32_t i = 0u; i < MFACF_M_MAX; ++i) {
        t->ub1[i] = NV_R(0.0);
        t->ub2[i] = NV_R(0.0);
        t->y1[i] = NV_R(0.0);
        t->yd1[i] = NV_R(0.0);
    }
    t->resets = 0u;
}

static void ff_restart(mfacf_t *t)
{
    for (uint32_t i = 0u; i < MFACF_M_MAX; ++i) { t->u_last[i] = NV_R(0.0); }
    t->n = 1u;
    t->resets_last = 0u;
    ff_clear_memory(t);
    ff_start_iteration(t);
}

/* Field by field: the struct's padding bytes stay as they were (deterministic images). */
static void copy_config(mfacf_config_t *d, const mfacf_config_t *s)
{
    d->form = s->form;
    d->law = s->law;
    d->eta = s->eta;
    d->rho = s->rho;
    d->lambda = s->lambda;
    d->mu = s->mu;
    d->alpha = s->alpha;
    d->beta = s->beta;
    d->phi1 = s->phi1;
    d->eps = s->eps;
    d->K = s->K;
    d->u_lim = s->u_lim;
    d->L = s->L;
    d->Ly = s->Ly;
    d->Lu = s->Lu;
    d->m = s->m;
    d->rho_vec_n = s->rho_vec_n;
    d->phi_init_n = s->phi_init_n;
    d->Phi1_n = s->Phi1_n;
    for (uint32_t i = 0u; i < MFACF_N_MAX; ++i) {
        d->rho_vec[i] = s->rho_vec[i];
        d->phi_init[i] = s->phi_init[i];
    }
    for (uint32_t i = 0u; i < MFACF_PHI_MAX_ENTRIES; ++i) { d->Phi1[i] = s->Phi1[i]; }
    d->phi_max_set = s->phi_max_set;
    d->phi_max = s->phi_max;
    d->q = s->q;
}

navctl_status_t mfacf_configure(mfacf_t *t, const mfacf_config_t *cfg)
{
    if (t == NULL) { return NAVCTL_E_NULL; }
    navctl_status_t s = mfacf_validate(cfg);
    if (s != NAVCTL_OK) { return s; }
    copy_config(&t->cfg, cfg);
    for (uint32_t i = 0u; i < MFACF_N_MAX; ++i) { t->rho_v[i] = NV_R(0.0); }
    for (uint32_t i = 0u; i < MFACF_PHI_MAX_ENTRIES; ++i) { t->phi0[i] = NV_R(0.0); }
    if (cfg->form == MFACF_FORM_MIMO) {
        t->m = cfg->m;
        t->np = cfg->m * cfg->m;
        t->ly = 0u;
        t->lu = 0u;
        for (uint32_t i = 0u; i < cfg->m; ++i) { t->phi0[i * cfg->m + i] = cfg->phi1; }
        if (cfg->Phi1_n != 0u) {
            for (uint32_t i = 0u; i < t->np; ++i) { t->phi0[i] = cfg->Phi1[i]; }
        }
    } else {
        t->m = 1u;
        t->ly = (cfg->form == MFACF_FORM_FFDL) ? cfg->Ly : 0u;
        t->lu = (cfg->form == MFACF_FORM_FFDL) ? cfg->Lu : cfg->L;
        t->np = t->ly + t->lu;
        for (uint32_t i = 0u; i < t->np; ++i) {
            t->rho_v[i] = (cfg->rho_vec_n != 0u) ? cfg->rho_vec[i] : cfg->rho;
            t->phi0[i] = (cfg->phi_init_n != 0u) ? cfg->phi_init[i] : NV_R(0.0);
        }
        if (cfg->phi_init_n == 0u) { t->phi0[t->ly] = cfg->phi1; }
    }
    t->configured = true;
    ff_restart(t);
    return NAVCTL_OK;
}

navctl_status_t mfacf_reset(mfacf_t *t)
{
    if (t == NULL) { return NAVCTL_E_NULL; }
    if (!t->configured) { return NAVCTL_E_STATE; }
    ff_restart(t);
    return NAVCTL_OK;
}

uint32_t mfacf_channels(const mfacf_t *t)
{
    return (t != NULL && t->configured) ? t->m : 0u;
}

navctl_status_t mfacf_step(mfacf_t *t, const navctl_real_t *y, const navctl_real_t *yd_next,
                           navctl_real_t *u)
{
    if (t == NULL || u == NULL || y == NULL || yd_next == NULL) {
        if (u != NULL) {
            const uint32_t m = (t != NULL && t->configured) ? t->m : 1u;
            for (uint32_t i = 0u; i < m; ++i) { u[i] = (t != NULL && t->configured) ? t->u_last[i] : NV_R(0.0); }
        }
        return NAVCTL_E_NULL;
    }
    if (!t->configured) {
        u[0] = NV_R(0.0);
        return NAVCTL_E_STATE;
    }
    const uint32_t m = t->m;
    for (uint32_t i = 0u; i < m; ++i) { u[i] = t->u_last[i]; }
    if (t->k < 1u || t->k > t->cfg.K) { return NAVCTL_E_STATE; }
    navctl_real_t acc = NV_R(0.0);
    for (uint32_t i = 0u; i < m; ++i) { acc = mfacf_fin(mfacf_fin(acc, y[i]), yd_next[i]); }
    if (acc != NV_R(0.0)) { return NAVCTL_E_NONFINITE; }
    navctl_status_t s;
    if (t->cfg.form == MFACF_FORM_MIMO) {
        s = mfacf_step_mimo(t, y, yd_next, u);
    } else {
        s = mfacf_step_siso(t, y[0], yd_next[0], u);
    }
    if (s == NAVCTL_OK && t->cfg.u_lim > NV_R(0.0)) { ff_limit(t, t->cfg.u_lim, u); }
    return s;
}

/* The stored feedforward of channel i at step k (1..K) through the Q-filter (SPEC 6.6). */
static navctl_real_t qfilter(const mfacf_t *t, uint32_t k, uint32_t i, navctl_real_t c1)
{
    const uint32_t m = t->m;
    const uint32_t K = t->cfg.K;
    const navctl_real_t q = t->cfg.q;
    const navctl_real_t left = (k >= 2u) ? t->uf[(k - 1u) * m + i] : t->uf[1u * m + i];
    const navctl_real_t mid = t->uf[k * m + i];
    const navctl_real_t right = (k <= K - 1u) ? t->uf[(k + 1u) * m + i] : t->uf[K * m + i];
    return ((q * left) + (c1 * mid)) + (q * right);
}

navctl_status_t mfacf_end_iteration(mfacf_t *t, const navctl_real_t *y_last)
{
    if (t == NULL || y_last == NULL) { return NAVCTL_E_NULL; }
    if (!t->configured || t->k != t->cfg.K + 1u) { return NAVCTL_E_STATE; }
    const uint32_t m = t->m;
    const uint32_t K = t->cfg.K;
    navctl_real_t e_last[MFACF_M_MAX];
    navctl_real_t acc = NV_R(0.0);
    for (uint32_t i = 0u; i < m; ++i) { acc = mfacf_fin(acc, y_last[i]); }
    if (acc != NV_R(0.0)) { return NAVCTL_E_NONFINITE; }
    for (uint32_t i = 0u; i < m; ++i) {
        e_last[i] = t->yd1[i] - y_last[i];
        acc = mfacf_fin(acc, e_last[i]);
    }
    const bool filter = t->cfg.q != NV_R(0.0);
    const navctl_real_t c1 = NV_R(1.0) - NV_R(2.0) * t->cfg.q;
    if (filter) { /* a filtered value could round past the largest real: refuse before writing */
        for (uint32_t k = 1u; k <= K; ++k) {
            for (uint32_t i = 0u; i < m; ++i) { acc = mfacf_fin(acc, qfilter(t, k, i, c1)); }
        }
    }
    if (acc != NV_R(0.0)) { return NAVCTL_E_NUMERIC; }

    for (uint32_t i = 0u; i < m; ++i) { t->e[(K + 1u) * m + i] = e_last[i]; }
    if (filter) { /* from the unfiltered uf, never in place */
        for (uint32_t k = 1u; k <= K; ++k) {
            for (uint32_t i = 0u; i < m; ++i) { t->uf_prev[k * m + i] = qfilter(t, k, i, c1); }
        }
    } else {
        for (uint32_t x = 1u * m; x < (K + 1u) * m; ++x) { t->uf_prev[x] = t->uf[x]; }
    }
    for (uint32_t x = 0u; x < (K + 2u) * m; ++x) {
        t->e_prev[x] = t->e[x];
        t->uf[x] = NV_R(0.0);
        t->e[x] = NV_R(0.0);
    }
    t->n += 1u;
    t->resets_last = t->resets;
    ff_start_iteration(t);
    return NAVCTL_OK;
}

navctl_status_t mfacf_last_metrics(const mfacf_t *t, navctl_real_t *mse, navctl_real_t *max_abs_e)
{
    if (t == NULL || mse == NULL || max_abs_e == NULL) { return NAVCTL_E_NULL; }
    if (!t->configured || t->n < 2u) { return NAVCTL_E_STATE; }
    const uint32_t mk = t->m * t->cfg.K;
    return navctl_mse(&t->e_prev[(size_t)2u * t->m], mk, (navctl_real_t)mk, mse, max_abs_e);
}

navctl_status_t mfacf_last_channel_metrics(const mfacf_t *t, uint32_t i, navctl_real_t *mse,
                                           navctl_real_t *max_abs_e)
{
    if (t == NULL || mse == NULL || max_abs_e == NULL) { return NAVCTL_E_NULL; }
    if (!t->configured || t->n < 2u) { return NAVCTL_E_STATE; }
    if (i >= t->m) { return NAVCTL_E_RANGE; }
    navctl_real_t s = NV_R(0.0);
    navctl_real_t mx = NV_R(0.0);
    for (uint32_t k = 2u; k <= t->cfg.K + 1u; ++k) {
        const navctl_real_t e = t->e_prev[k * t->m + i];
        s = s + e * e;
        const navctl_real_t a = NV_FABS(e);
        if (a > mx) { mx = a; }
    }
    *mse = s / (navctl_real_t)t->cfg.K;
    *max_abs_e = mx;
    return NAVCTL_OK;
}

navctl_status_t mfacf_last_channel_mse(const mfacf_t *t, uint32_t i, navctl_real_t *mse)
{
    navctl_real_t mx = NV_R(0.0);
    return mfacf_last_channel_metrics(t, i, mse, &mx);
}

uint32_t mfacf_last_resets(const mfacf_t *t)
{
    return (t != NULL && t->configured) ? t->resets_last : 0u;
}

uint32_t mfacf_phi(const mfacf_t *t, navctl_real_t *out, uint32_t cap)
{
    if (t == NULL || out == NULL || !t->configured || cap < t->np) { return 0u; }
    for (uint32_t i = 0u; i < t->np; ++i) { out[i] = t->phi[i]; }
    return t->np;
}

uint32_t mfacf_iterations_done(const mfacf_t *t)
{
    if (t == NULL || !t->configured) { return 0u; }
    return t->n - 1u;
}

/* ------------------------------------------------------------------ actuator limit */

/* The actuator limit on the step just taken (k - 1 >= 1, u_lim finite and > 0), per channel:
 * clamps u_i[k] = uf_i[k] + ub_i[k], the stored uf_i[k] and back-calculates ub_i[k]; writes the
 * applied u. Shared by mfacf_step (cfg.u_lim) and mfacf_saturate. */
static void ff_limit(mfacf_t *t, navctl_real_t u_lim, navctl_real_t *u)
{
    const uint32_t kk = t->k - 1u; /* the step just taken */
    for (uint32_t i = 0u; i < t->m; ++i) {
        const navctl_real_t uk = t->uf[kk * t->m + i] + t->ub1[i];
        if (uk > u_lim || uk < -u_lim) {
            const navctl_real_t uc = (uk > u_lim) ? u_lim : -u_lim;
            navctl_real_t uf = t->uf[kk * t->m + i];
            if (uf > u_lim) { uf = u_lim; }
            if (uf < -u_lim) { uf = -u_lim; }
            t->uf[kk * t->m + i] = uf;
            t->ub1[i] = uc - uf;
            t->u_last[i] = uc;
            u[i] = uc;
        } else {
            u[i] = uk;
        }
    }
}

navctl_status_t mfacf_saturate(mfacf_t *t, navctl_real_t u_lim, navctl_real_t *u)
{
    if (t == NULL || u == NULL) { return NAVCTL_E_NULL; }
    if (!t->configured || t->k < 2u) { return NAVCTL_E_STATE; }
    if (!ff_finite(u_lim) || !(u_lim > NV_R(0.0))) { return NAVCTL_E_RANGE; }
    ff_limit(t, u_lim, u);
    return NAVCTL_OK;
}

/* ------------------------------------------------------------------ learned state */

#define STATE_HEADER 20u /* magic 4, version 2, real size, law, form, s1, s2, flags, K 4, done 4 */
#define STATE_NPARAM 10u /* eta rho lambda mu alpha beta phi1 eps q phi_max */

#ifdef NAVCTL_REAL_FLOAT
typedef uint32_t mfacf_bits_t;
#else
typedef uint64_t mfacf_bits_t;
#endif
typedef union { navctl_real_t r; mfacf_bits_t u; } mfacf_pun_t;

static void ff_put_u(uint8_t *p, uint64_t v, unsigned nbytes)
{
    for (unsigned i = 0u; i < nbytes; ++i) {
        const unsigned sh = 8u * i;
        p[i] = (uint8_t)(v >> sh);
    }
}

static uint64_t ff_get_u(const uint8_t *p, unsigned nbytes)
{
    uint64_t v = 0u;
    for (unsigned i = 0u; i < nbytes; ++i) {
        const unsigned sh = 8u * i;
        v |= (uint64_t)p[i] << sh;
    }
    return v;
}

static void ff_put_real(uint8_t *p, navctl_real_t x)
{
    mfacf_pun_t b;
    b.r = x;
    ff_put_u(p, (uint64_t)b.u, (unsigned)sizeof(navctl_real_t));
}

static mfacf_bits_t ff_get_bits(const uint8_t *p)
{
    return (mfacf_bits_t)ff_get_u(p, (unsigned)sizeof(navctl_real_t));
}

static navctl_real_t ff_get_real(const uint8_t *p)
{
    mfacf_pun_t b;
    b.u = ff_get_bits(p);
    return b.r;
}

static uint32_t ff_crc32(const uint8_t *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0u; i < n; ++i) {
        c ^= p[i];
        for (unsigned b = 0u; b < 8u; ++b) { c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u))); }
    }
    return c ^ 0xFFFFFFFFu;
}

/* The configuration reals in file order: 10 parameters, then the effective vectors. */
static uint32_t config_reals(const mfacf_t *t, navctl_real_t *out)
{
    const mfacf_config_t *c = &t->cfg;
    navctl_real_t pmax = NV_R(0.0);
    if (c->phi_max_set) { pmax = c->phi_max; }
    const navctl_real_t p[STATE_NPARAM] = { c->eta, c->rho, c->lambda, c->mu, c->alpha, c->beta,
                                            c->phi1, c->eps, c->q, pmax };
    uint32_t n = 0u;
    for (uint32_t i = 0u; i < STATE_NPARAM; ++i) {
        out[n] = p[i];
        n += 1u;
    }
    if (c->form != MFACF_FORM_MIMO) {
        for (uint32_t i = 0u; i < t->np; ++i) {
            out[n] = t->rho_v[i];
            n += 1u;
        }
    }
    for (uint32_t i = 0u; i < t->np; ++i) {
        out[n] = t->phi0[i];
        n += 1u;
    }
    return n;
}

#define CONFIG_REALS_MAX (STATE_NPARAM + MFACF_PHI_MAX_ENTRIES)

static void header(const mfacf_t *t, uint8_t *h)
{
    const mfacf_config_t *c = &t->cfg;
    h[0] = (uint8_t)'N';
    h[1] = (uint8_t)'V';
    h[2] = (uint8_t)'M';
    h[3] = (uint8_t)'X';
    ff_put_u(&h[4], MFACF_STATE_VERSION, 2u);
    h[6] = (uint8_t)sizeof(navctl_real_t);
    h[7] = (uint8_t)c->law;
    h[8] = (uint8_t)c->form;
    h[9] = (uint8_t)(c->form == MFACF_FORM_PFDL ? c->L : (c->form == MFACF_FORM_FFDL ? c->Ly : c->m));
    h[10] = (uint8_t)(c->form == MFACF_FORM_FFDL ? c->Lu : 0u);
    h[11] = (uint8_t)(c->phi_max_set ? 1u : 0u);
    ff_put_u(&h[12], c->K, 4u);
    ff_put_u(&h[16], (uint64_t)t->n - 1u, 4u);
}

size_t mfacf_state_size(const mfacf_t *t)
{
    if (t == NULL || !t->configured) { return 0u; }
    navctl_real_t r[CONFIG_REALS_MAX];
    const size_t nr = config_reals(t, r);
    return STATE_HEADER + (nr + 2u * (size_t)t->m * t->cfg.K) * sizeof(navctl_real_t) + 4u;
}

navctl_status_t mfacf_save_state(const mfacf_t *t, uint8_t *buf, size_t cap, size_t *len)
{
    if (t == NULL || buf == NULL || len == NULL) { return NAVCTL_E_NULL; }
    if (!t->configured || t->k != 1u || t->n < 2u) { return NAVCTL_E_STATE; }
    const size_t need = mfacf_state_size(t);
    if (cap < need) { return NAVCTL_E_BUFFER; }
    const uint32_t m = t->m;
    const uint32_t K = t->cfg.K;
    header(t, buf);
    size_t off = STATE_HEADER;
    navctl_real_t r[CONFIG_REALS_MAX];
    const uint32_t nr = config_reals(t, r);
    for (uint32_t i = 0u; i < nr; ++i) {
        ff_put_real(&buf[off], r[i]);
        off += sizeof(navctl_real_t);
    }
    for (uint32_t x = 1u * m; x < (K + 1u) * m; ++x) {
        ff_put_real(&buf[off], t->uf_prev[x]);
        off += sizeof(navctl_real_t);
    }
    for (uint32_t x = 2u * m; x < (K + 2u) * m; ++x) {
        ff_put_real(&buf[off], t->e_prev[x]);
        off += sizeof(navctl_real_t);
    }
    ff_put_u(&buf[off], ff_crc32(buf, off), 4u);
    *len = need;
    return NAVCTL_OK;
}

navctl_status_t mfacf_load_state(mfacf_t *t, const uint8_t *buf, size_t len)
{
    if (t == NULL || buf == NULL) { return NAVCTL_E_NULL; }
    if (!t->configured || t->k != 1u) { return NAVCTL_E_STATE; }
    if (len < STATE_HEADER + 4u || buf[0] != (uint8_t)'N' || buf[1] != (uint8_t)'V' ||
        buf[2] != (uint8_t)'M' || buf[3] != (uint8_t)'X' || ff_get_u(&buf[4], 2u) != MFACF_STATE_VERSION) {
        return NAVCTL_E_CORRUPT;
    }
    if (ff_crc32(buf, len - 4u) != (uint32_t)ff_get_u(&buf[len - 4u], 4u)) { return NAVCTL_E_CORRUPT; }
    if (buf[6] != (uint8_t)sizeof(navctl_real_t)) { return NAVCTL_E_MISMATCH; }
    uint8_t h[STATE_HEADER];
    header(t, h);
    const uint64_t done = ff_get_u(&buf[16], 4u);
    if (done < 1u || done >= 0xFFFFFFFFu) { return NAVCTL_E_CORRUPT; }
    for (unsigned i = 7u; i < 16u; ++i) {
        if (buf[i] != h[i]) { return NAVCTL_E_MISMATCH; } /* law, form, structure, flags, K */
    }
    if (len != mfacf_state_size(t)) { return NAVCTL_E_CORRUPT; }
    size_t off = STATE_HEADER;
    navctl_real_t r[CONFIG_REALS_MAX];
    const uint32_t nr = config_reals(t, r);
    for (uint32_t i = 0u; i < nr; ++i) {
        mfacf_pun_t b;
        b.r = r[i];
        if (ff_get_bits(&buf[off]) != b.u) { return NAVCTL_E_MISMATCH; }
        off += sizeof(navctl_real_t);
    }
    for (size_t i = off; i < len - 4u; i += sizeof(navctl_real_t)) {
        if (!ff_finite(ff_get_real(&buf[i]))) { return NAVCTL_E_CORRUPT; }
    }
    /* valid: commit */
    const uint32_t m = t->m;
    const uint32_t K = t->cfg.K;
    ff_clear_memory(t);
    for (uint32_t x = 1u * m; x < (K + 1u) * m; ++x) {
        t->uf_prev[x] = ff_get_real(&buf[off]);
        off += sizeof(navctl_real_t);
    }
    for (uint32_t x = 2u * m; x < (K + 2u) * m; ++x) {
        t->e_prev[x] = ff_get_real(&buf[off]);
        off += sizeof(navctl_real_t);
    }
    t->n = (uint32_t)done + 1u;
    t->resets_last = 0u;
    ff_start_iteration(t);
    return NAVCTL_OK;
}

/* ------------------------------------------------------------------ status texts */

#define FAMILY_CODES 10

const char *mfacf_status_param(navctl_status_t s)
{
    static const char *const names[FAMILY_CODES] = { "form", "L", "Ly", "Lu", "m", "rho_vec",
                                                     "phi_init", "Phi1", "phi_max", "q" };
    const int i = (int)s - (int)NAVCTL_E_P_FORM;
    if (i >= 0 && i < FAMILY_CODES) { return names[i]; }
    return navctl_status_param(s);
}

const char *mfacf_status_str(navctl_status_t s)
{
    static const char *const texts[FAMILY_CODES] = {
        "invalid parameter form (pfdl|ffdl|mimo)",
        "invalid parameter L (integer, 1 <= L <= 8; pfdl only)",
        "invalid parameter Ly (integer, 0 <= Ly <= 4; ffdl only)",
        "invalid parameter Lu (integer, 1 <= Lu <= 4; ffdl only)",
        "invalid parameter m (integer, 1 <= m <= 4; mimo only)",
        "invalid parameter rho_vec (n finite values >= 0, the control entry > 0; pfdl and ffdl only)",
        "invalid parameter phi_init (n finite values, the control entry non-zero; pfdl and ffdl only)",
        "invalid parameter Phi1 (m*m finite values, every diagonal entry non-zero; mimo only)",
        "invalid parameter phi_max (finite and > eps; mimo only)",
        "invalid parameter q (finite, 0 <= q <= 0.25)"
    };
    const int i = (int)s - (int)NAVCTL_E_P_FORM;
    if (i >= 0 && i < FAMILY_CODES) { return texts[i]; }
    return navctl_status_str(s);
}
