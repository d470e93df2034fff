/*
 * mfac.c - feedback-feedforward ILC-MFAC tracker, SPEC section 1.
 * Every expression is evaluated in the order SPEC writes it (bit-identical results with the
 * Python twin and on every target built with -ffp-contract=off).
 */
#include "mfac.h"

#include <math.h>

static bool is_finite(navctl_real_t x) { return NV_ISFINITE(x) != 0; }

/* True when a, b and c are all finite: x*0 is 0 for finite x and NaN for NaN or +-Inf, and a NaN
 * survives the sum (IEEE arithmetic; the project never builds with -ffast-math). One compare
 * instead of three classifications on the hot path. */
static bool all_finite3(navctl_real_t a, navctl_real_t b, navctl_real_t c)
{
    const navctl_real_t z = NV_R(0.0);
    return (a * z + b * z + c * z) == z;
}

void mfac_config_default(mfac_config_t *cfg)
{
    if (cfg == NULL) { return; }
    cfg->law = MFAC_LAW_CONVENTIONAL;
    cfg->eta = NV_R(1.0);
    cfg->rho = NV_R(0.2);
    cfg->lambda = NV_R(1.0);
    cfg->mu = NV_R(2.0);
    cfg->alpha = NV_R(1.0);
    cfg->beta = NV_R(0.4);
    cfg->phi1 = NV_R(0.4);
    cfg->eps = NV_R(0.01);
    cfg->K = 500u;
    cfg->u_lim = NV_R(0.0);
}

static bool mfac_positive(navctl_real_t x) { return is_finite(x) && x > NV_R(0.0); }
static bool mfac_nonneg(navctl_real_t x) { return is_finite(x) && x >= NV_R(0.0); }

navctl_status_t mfac_validate(const mfac_config_t *cfg)
{
    if (cfg == NULL) { return NAVCTL_E_NULL; }
    if (cfg->law != MFAC_LAW_CONVENTIONAL && cfg->law != MFAC_LAW_EXPONENTIAL) { return NAVCTL_E_P_LAW; }
    if (!mfac_positive(cfg->eta)) { return NAVCTL_E_P_ETA; }
    if (!mfac_positive(cfg->rho)) { return NAVCTL_E_P_RHO; }
    if (!mfac_positive(cfg->lambda)) { return NAVCTL_E_P_LAMBDA; }
    if (!mfac_positive(cfg->mu)) { return NAVCTL_E_P_MU; }
    if (!mfac_nonneg(cfg->alpha)) { return NAVCTL_E_P_ALPHA; }
    if (!mfac_nonneg(cfg->beta)) { return NAVCTL_E_P_BETA; }
    if (!is_finite(cfg->phi1) || cfg->phi1 == NV_R(0.0)) { return NAVCTL_E_P_PHI1; }
    if (!mfac_nonneg(cfg->eps)) { return NAVCTL_E_P_EPS; }
    if (cfg->K < 2u || cfg->K > MFAC_K_CAPACITY) { return NAVCTL_E_P_K; }
    if (!mfac_nonneg(cfg->u_lim)) { return NAVCTL_E_P_U_LIM; }
    return NAVCTL_OK;
}

static void clear_memory(mfac_t *t)
{
    for (uint32_t i = 0u; i < MFAC_K_CAPACITY + 2u; ++i) {
        t->uf[i] = NV_R(0.0);
        t->e[i] = NV_R(0.0);
        t->uf_prev[i] = NV_R(0.0);
        t->e_prev[i] = NV_R(0.0);
    }
}

static void start_iteration(mfac_t *t)
{
    t->k = 1u;
    t->phi = t->cfg.phi1;
    t->ub1 = NV_R(0.0);
    t->ub2 = NV_R(0.0);
    t->y1 = NV_R(0.0);
    t->yd1 = NV_R(0.0);
}

navctl_status_t mfac_configure(mfac_t *t, const mfac_config_t *cfg)
{
    if (t == NULL) { return NAVCTL_E_NULL; }
    navctl_status_t s = mfac_validate(cfg);
    if (s != NAVCTL_OK) { return s; }
    /* field by field: the struct's padding bytes stay as they were (deterministic images) */
    t->cfg.law = cfg->law;
    t->cfg.eta = cfg->eta;
    t->cfg.rho = cfg->rho;
    t->cfg.lambda = cfg->lambda;
    t->cfg.mu = cfg->mu;
    t->cfg.alpha = cfg->alpha;
    t->cfg.beta = cfg->beta;
    t->cfg.phi1 = cfg->phi1;
    t->cfg.eps = cfg->eps;
    t->cfg.K = cfg->K;
    t->cfg.u_lim = cfg->u_lim;
    t->limited = cfg->u_lim > NV_R(0.0);
    t->configured = true;
    t->u_last = NV_R(0.0);
    t->n = 1u;
    clear_memory(t);
    start_iteration(t);
    return NAVCTL_OK;
}

navctl_status_t mfac_reset(mfac_t *t)
{
    if (t == NULL) { return NAVCTL_E_NULL; }
    if (!t->configured) { return NAVCTL_E_STATE; }
    t->u_last = NV_R(0.0);
    t->n = 1u;
    clear_memory(t);
    start_iteration(t);
    return NAVCTL_OK;
}

/* Control denominator Dc(phi) of the configured law. */
static navctl_real_t den_control(const mfac_config_t *c, navctl_real_t phi)
{
    if (c->law == MFAC_LAW_CONVENTIONAL) { return c->lambda + c->alpha * (phi * phi); }
    return c->lambda + c->alpha * NV_EXP(-NV_ATAN(NAVCTL_PI * NV_FABS(phi)));
}

/* Estimator denominator De(du) of the configured law. */
static navctl_real_t den_estimator(const mfac_config_t *c, navctl_real_t du)
{
    if (c->law == MFAC_LAW_CONVENTIONAL) { return c->mu + c->alpha * (du * du); }
    return c->mu + c->alpha * NV_EXP(-NV_ATAN(NAVCTL_PI * NV_FABS(du)));
}

/* The actuator limit on the step just taken (k - 1 >= 1, u_lim finite and > 0): clamps u[k]
 * = uf[k] + ub[k] to [-u_lim, u_lim], the stored uf[k] to the same range and back-calculates
 * ub[k] = u_clamped - uf[k]; writes the applied u to *u. Shared by mfac_step (cfg.u_lim) and
 * mfac_saturate: the same operations in the same order. */
static void mfac_limit(mfac_t *t, navctl_real_t u_lim, navctl_real_t *u)
{
    const uint32_t kk = t->k - 1u; /* the step just taken */
    const navctl_real_t uk = t->uf[kk] + t->ub1;
    if (uk > u_lim || uk < -u_lim) {
        const navctl_real_t uc = (uk > u_lim) ? u_lim : -u_lim;
        navctl_real_t uf = t->uf[kk];
        if (uf > u_lim) { uf = u_lim; }
        if (uf < -u_lim) { uf = -u_lim; }
        t->uf[kk] = uf;
        t->ub1 = uc - uf;
        t->u_last = uc;
        *u = uc;
    } else {
        *u = uk;
    }
}

navctl_status_t mfac_step(mfac_t *t, navctl_real_t y, navctl_real_t yd_next, navctl_real_t *u)
{
    if (t == NULL || u == NULL) {
        if (u != NULL) { *u = NV_R(0.0); }
        return NAVCTL_E_NULL;
    }
    *u = t->u_last;
    if (!t->configured || t->k < 1u || t->k > t->cfg.K) { return NAVCTL_E_STATE; }
    if (!all_finite3(y, yd_next, NV_R(0.0))) { return NAVCTL_E_NONFINITE; }

    const mfac_config_t *c = &t->cfg;
    const uint32_t k = t->k;
    const navctl_real_t du = t->ub1 - t->ub2; /* ub[k-1] - ub[k-2] */
    navctl_real_t phi;
    navctl_real_t e_k = NV_R(0.0);
    if (k == 1u) {
        phi = c->phi1;
    } else {
        e_k = t->yd1 - y;
        const navctl_real_t dy = y - t->y1;
        phi = t->phi + ((c->eta * du) / den_estimator(c, du)) * (dy - t->phi * du);
    }
    const bool reset = (k >= 3u) && (phi <= c->eps || NV_FABS(du) <= c->eps);
    navctl_real_t uf = NV_R(0.0);
    if (t->n > 1u) { uf = t->uf_prev[k] + c->beta * t->e_prev[k + 1u]; }
    navctl_real_t ub = NV_R(0.0);
    if (k > 1u) { ub = t->ub1 + ((c->rho * phi) / den_control(c, phi)) * (yd_next - y); }
    if (reset) { phi = c->phi1; }
    const navctl_real_t uk = uf + ub;
    if (!all_finite3(uk, phi, e_k)) { return NAVCTL_E_NUMERIC; }

    /* commit */
    if (k > 1u) { t->e[k] = e_k; }
    t->uf[k] = uf;
    t->phi = phi;
    t->ub2 = t->ub1;
    t->ub1 = ub;
    t->y1 = y;
    t->yd1 = yd_next;
    t->k = k + 1u;
    t->u_last = uk;
    *u = uk;
    if (t->limited) {
        mfac_limit(t, t->cfg.u_lim, u);
    }
    return NAVCTL_OK;
}

navctl_status_t mfac_end_iteration(mfac_t *t, navctl_real_t y_last)
{
    if (t == NULL) { return NAVCTL_E_NULL; }
    if (!t->configured || t->k != t->cfg.K + 1u) { return NAVCTL_E_STATE; }
    if (!is_finite(y_last)) { return NAVCTL_E_NONFINITE; }
    const navctl_real_t e_last = t->yd1 - y_last;
    if (!is_finite(e_last)) { return NAVCTL_E_NUMERIC; }
    t->e[t->cfg.K + 1u] = e_last;
    for (uint32_t i = 0u; i <= t->cfg.K + 1u; ++i) {
        t->uf_prev[i] = t->uf[i];
        t->e_prev[i] = t->e[i];
        t->uf[i] = NV_R(0.0);
        t->e[i] = NV_R(0.0);
    }
    t->n += 1u;
    start_iteration(t);
    return NAVCTL_OK;
}

navctl_status_t mfac_last_metrics(const mfac_t *t, navctl_real_t *mse, navctl_real_t *max_abs_e)
{
    if (t == NULL || mse == NULL || max_abs_e == NULL) { return NAVCTL_E_NULL; }
    if (!t->configured || t->n < 2u) { return NAVCTL_E_STATE; }
    return navctl_mse(&t->e_prev[2], t->cfg.K, (navctl_real_t)t->cfg.K, mse, max_abs_e);
}

uint32_t mfac_iterations_done(const mfac_t *t)
{
    if (t == NULL || !t->configured) { return 0u; }
    return t->n - 1u;
}

/* ------------------------------------------------------------------ learned state */

#define STATE_HEADER 16u /* magic 4, version 2, real size 1, law 1, K 4, iterations 4 */
#define STATE_NPARAM 8u

/* The bit pattern of a real, as an unsigned integer of the same width (C11 union punning). */
#ifdef NAVCTL_REAL_FLOAT
typedef uint32_t real_bits_t;
#else
typedef uint64_t real_bits_t;
#endif
typedef union { navctl_real_t r; real_bits_t u; } real_pun_t;

static void put_u(uint8_t *p, uint64_t v, unsigned nbytes)
{
    for (unsigned i = 0u; i < nbytes; ++i) {
        const unsigned sh = 8u * i;
        p[i] = (uint8_t)(v >> sh);
    }
}

static uint64_t get_u(const uint8_t *p, unsigned nbytes)
{
    uint64_t v = 0u;
    for (unsigned i = 0u; i < nbytes; ++i) {
        const unsigned sh = 8u * i;
        v |= (uint64_t)p[i] << sh;
    }
    return v;
}

static void put_real(uint8_t *p, navctl_real_t x)
{
    real_pun_t b;
    b.r = x;
    put_u(p, (uint64_t)b.u, (unsigned)sizeof(navctl_real_t));
}

static navctl_real_t get_real(const uint8_t *p)
{
    real_pun_t b;
    b.u = (real_bits_t)get_u(p, (unsigned)sizeof(navctl_real_t));
    return b.r;
}

/* CRC-32 (IEEE 802.3, reflected, init and final xor 0xFFFFFFFF), bitwise: no table. */
static uint32_t crc32_ieee(const uint8_t *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0u; i < n; ++i) {
        c ^= p[i];
        for (unsigned b = 0u; b < 8u; ++b) { c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u))); }
    }
    return c ^ 0xFFFFFFFFu;
}

static const navctl_real_t *param_ptr(const mfac_config_t *c, unsigned i)
{
    const navctl_real_t *const p[STATE_NPARAM] = { &c->eta, &c->rho, &c->lambda, &c->mu,
                                                   &c->alpha, &c->beta, &c->phi1, &c->eps };
    return p[i];
}

size_t mfac_state_size(const mfac_t *t)
{
    if (t == NULL || !t->configured) { return 0u; }
    return STATE_HEADER + (STATE_NPARAM + 2u * (size_t)t->cfg.K) * sizeof(navctl_real_t) + 4u;
}

navctl_status_t mfac_save_state(const mfac_t *t, uint8_t *buf, size_t cap, size_t *len)
{
    if (t == NULL || buf == NULL || len == NULL) { return NAVCTL_E_NULL; }
    if (!t->configured || t->k != 1u || t->n < 2u) { return NAVCTL_E_STATE; }
    const size_t need = mfac_state_size(t);
    if (cap < need) { return NAVCTL_E_BUFFER; }
    const uint32_t K = t->cfg.K;
    buf[0] = (uint8_t)'N';
    buf[1] = (uint8_t)'V';
    buf[2] = (uint8_t)'M';
    buf[3] = (uint8_t)'F';
    put_u(&buf[4], MFAC_STATE_VERSION, 2u);
    buf[6] = (uint8_t)sizeof(navctl_real_t);
    buf[7] = (uint8_t)t->cfg.law;
    put_u(&buf[8], K, 4u);
    put_u(&buf[12], (uint64_t)t->n - 1u, 4u);
    size_t off = STATE_HEADER;
    for (unsigned i = 0u; i < STATE_NPARAM; ++i) {
        put_real(&buf[off], *param_ptr(&t->cfg, i));
        off += sizeof(navctl_real_t);
    }
    for (uint32_t k = 1u; k <= K; ++k) {
        put_real(&buf[off], t->uf_prev[k]);
        off += sizeof(navctl_real_t);
    }
    for (uint32_t k = 2u; k <= K + 1u; ++k) {
        put_real(&buf[off], t->e_prev[k]);
        off += sizeof(navctl_real_t);
    }
    put_u(&buf[off], crc32_ieee(buf, off), 4u);
    *len = need;
    return NAVCTL_OK;
}

navctl_status_t mfac_load_state(mfac_t *t, const uint8_t *buf, size_t len)
{
    if (t == NULL || buf == NULL) { return NAVCTL_E_NULL; }
    if (!t->configured || t->k != 1u) { return NAVCTL_E_STATE; }
    if (len < STATE_HEADER + 4u || buf[0] != (uint8_t)'N' || buf[1] != (uint8_t)'V' ||
        buf[2] != (uint8_t)'M' || buf[3] != (uint8_t)'F' || get_u(&buf[4], 2u) != MFAC_STATE_VERSION) {
        return NAVCTL_E_CORRUPT;
    }
    if (crc32_ieee(buf, len - 4u) != (uint32_t)get_u(&buf[len - 4u], 4u)) { return NAVCTL_E_CORRUPT; }
    if (buf[6] != (uint8_t)sizeof(navctl_real_t)) { return NAVCTL_E_MISMATCH; }
    const uint64_t K = get_u(&buf[8], 4u);
    const uint64_t done = get_u(&buf[12], 4u);
    if (K < 2u || K > MFAC_K_CAPACITY ||
        len != STATE_HEADER + (STATE_NPARAM + 2u * (size_t)K) * sizeof(navctl_real_t) + 4u ||
        done < 1u || done >= 0xFFFFFFFFu) {
        return NAVCTL_E_CORRUPT;
    }
    if (buf[7] != (uint8_t)t->cfg.law || K != t->cfg.K) { return NAVCTL_E_MISMATCH; }
    size_t off = STATE_HEADER;
    for (unsigned i = 0u; i < STATE_NPARAM; ++i) {
        real_pun_t a;
        real_pun_t b;
        a.r = get_real(&buf[off]);
        b.r = *param_ptr(&t->cfg, i);
        if (a.u != b.u) { return NAVCTL_E_MISMATCH; }
        off += sizeof(navctl_real_t);
    }
    for (size_t i = off; i < len - 4u; i += sizeof(navctl_real_t)) {
        if (!is_finite(get_real(&buf[i]))) { return NAVCTL_E_CORRUPT; }
    }
    /* valid: commit */
    clear_memory(t);
    for (uint32_t k = 1u; k <= (uint32_t)K; ++k) {
        t->uf_prev[k] = get_real(&buf[off]);
        off += sizeof(navctl_real_t);
    }
    for (uint32_t k = 2u; k <= (uint32_t)K + 1u; ++k) {
        t->e_prev[k] = get_real(&buf[off]);
        off += sizeof(navctl_real_t);
    }
    t->n = (uint32_t)done + 1u;
    start_iteration(t);
    return NAVCTL_OK;
}

/* ------------------------------------------------------------------ actuator limit */

navctl_status_t mfac_saturate(mfac_t *t, navctl_real_t u_lim, navctl_real_t *u)
{
    if (t == NULL || u == NULL) { return NAVCTL_E_NULL; }
    if (!t->configured || t->k < 2u) { return NAVCTL_E_STATE; }
    if (!is_finite(u_lim) || !(u_lim > NV_R(0.0))) { return NAVCTL_E_RANGE; }
    mfac_limit(t, u_lim, u);
    return NAVCTL_OK;
}
