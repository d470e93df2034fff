/*
 * apf.c - APF planner with virtual targets (SPEC section 2). See apf.h for the contract.
 * Arithmetic follows SPEC section 0: norms are sqrt of sequential sums, expressions are
 * evaluated as SPEC writes them (left to right), no hypot, no fused multiply-add.
 * Values that SPEC computes per source but that do not depend on the source (1/Po,
 * pow(rho_g, n), pow(rho_g, n - 1), (0.5*n)*beta, Xg - X) are computed once per step:
 * the same operations on the same operands, so the same bits.
 */
#include "apf.h"

#include <math.h>

/* sqrt of the sequential sum of squares of v[0..dim-1]. */
static navctl_real_t apf_norm_n(int dim, const navctl_real_t *v)
{
    navctl_real_t s = v[0] * v[0] + v[1] * v[1];
    if (dim == 3) {
        s = s + v[2] * v[2];
    }
    return NV_SQRT(s);
}

/* |a - b| over dim values. */
static navctl_real_t apf_dist_n(int dim, const navctl_real_t *a, const navctl_real_t *b)
{
    navctl_real_t d[3] = {a[0] - b[0], a[1] - b[1], NV_R(0.0)};
    if (dim == 3) {
        d[2] = a[2] - b[2];
    }
    return apf_norm_n(dim, d);
}

static bool apf_finite_n(int dim, const navctl_real_t *v)
{
    for (int i = 0; i < dim; i++) {
        if (!NV_ISFINITE(v[i])) {
            return false;
        }
    }
    return true;
}

static bool apf_all_finite(int dim, const navctl_real_t (*src)[3], size_t n)
{
    for (size_t k = 0; k < n; k++) {
        if (!apf_finite_n(dim, src[k])) {
            return false;
        }
    }
    return true;
}

static bool apf_uses_vt(apf_method_t m)
{
    return m == APF_CONV_VT || m == APF_EXP_VT;
}

void apf_config_default(apf_config_t *cfg)
{
    if (cfg == NULL) {
        return;
    }
    cfg->method = APF_GNRON;
    cfg->dim = 2;
    cfg->kappa = NV_R(15.0);
    cfg->beta = NV_R(3.0);
    cfg->Po = NV_R(2.0);
    cfg->step = NV_R(0.2);
    cfg->J = 600;
    cfg->alpha = NV_R(0.3);
    cfg->d = APF_DERIVED;
    cfg->n = NV_R(2.0);
    cfg->lm_ratio = NV_R(0.5);
    cfg->lm_cos = NV_R(-0.9);
    cfg->vt_side = APF_SIDE_CCW;
    cfg->vt_turn_deg = NV_R(90.0);
    cfg->vt_timeout = NV_R(2.0);
    cfg->goal_tol = APF_DERIVED;
    cfg->turn_deg = NV_R(10.0);
}

/* finite and > 0 */
static bool apf_pos(navctl_real_t x)
{
    return NV_ISFINITE(x) && x > NV_R(0.0);
}

/* finite and >= 0 */
static bool apf_nonneg(navctl_real_t x)
{
    return NV_ISFINITE(x) && x >= NV_R(0.0);
}

navctl_status_t apf_validate(const apf_config_t *cfg, apf_config_t *resolved)
{
    if (cfg == NULL) {
        return NAVCTL_E_NULL;
    }
    if (cfg->method != APF_TRADITIONAL && cfg->method != APF_GNRON &&
        cfg->method != APF_CONV_VT && cfg->method != APF_EXP_VT) {
        return NAVCTL_E_P_METHOD;
    }
    if (cfg->dim != 2 && cfg->dim != 3) {
        return NAVCTL_E_P_DIM;
    }
    if (!apf_pos(cfg->kappa)) {
        return NAVCTL_E_P_KAPPA;
    }
    if (!apf_nonneg(cfg->beta)) {
        return NAVCTL_E_P_APF_BETA;
    }
    if (!apf_pos(cfg->Po)) {
        return NAVCTL_E_P_PO;
    }
    if (!apf_pos(cfg->step)) {
        return NAVCTL_E_P_STEP;
    }
    if (cfg->J < 1 || cfg->J > APF_J_MAX) {
        return NAVCTL_E_P_J;
    }
    if (!apf_pos(cfg->alpha)) {
        return NAVCTL_E_P_APF_ALPHA;
    }
    if ((isnan(cfg->d) == 0) && !apf_pos(cfg->d)) {
        return NAVCTL_E_P_D;
    }
    if (!apf_nonneg(cfg->n)) {
        return NAVCTL_E_P_N;
    }
    if (!apf_pos(cfg->lm_ratio)) {
        return NAVCTL_E_P_LM_RATIO;
    }
    if (!(NV_ISFINITE(cfg->lm_cos) && cfg->lm_cos >= NV_R(-1.0) && cfg->lm_cos <= NV_R(1.0))) {
        return NAVCTL_E_P_LM_COS;
    }
    if (cfg->vt_side != APF_SIDE_CCW && cfg->vt_side != APF_SIDE_CW) {
        return NAVCTL_E_P_VT_SIDE;
    }
    if (!NV_ISFINITE(cfg->vt_turn_deg)) {
        return NAVCTL_E_P_VT_TURN_DEG;
    }
    if (!apf_pos(cfg->vt_timeout)) {
        return NAVCTL_E_P_VT_TIMEOUT;
    }
    if ((isnan(cfg->goal_tol) == 0) && !apf_pos(cfg->goal_tol)) {
        return NAVCTL_E_P_GOAL_TOL;
    }
    if (!(NV_ISFINITE(cfg->turn_deg) && cfg->turn_deg > NV_R(0.0) && cfg->turn_deg < NV_R(180.0))) {
        return NAVCTL_E_P_TURN_DEG;
    }
    if (resolved != NULL) {
        *resolved = *cfg;
        if (isnan(resolved->d) != 0) {
            resolved->d = cfg->Po;
        }
        if (isnan(resolved->goal_tol) != 0) {
            resolved->goal_tol = cfg->step;
        }
    }
    return NAVCTL_OK;
}

/* Clears the run state (not the task). */
static void apf_run_clear(apf_t *p)
{
    for (int i = 0; i < 3; i++) {
        p->G[i] = NV_R(0.0);
    }
    p->lifetime = 0;
    p->j = 0;
    p->n_vt = 0;
    p->g_active = false;
    p->finished = false;
    p->status = APF_MOVING;
}

navctl_status_t apf_configure(apf_t *p, const apf_config_t *cfg)
{
    if (p == NULL || cfg == NULL) {
        return NAVCTL_E_NULL;
    }
    apf_config_t r;
    navctl_status_t st = apf_validate(cfg, &r);
    if (st != NAVCTL_OK) {
        return st;
    }
    p->cfg = r;
    for (int i = 0; i < 3; i++) {
        p->start[i] = NV_R(0.0);
        p->goal[i] = NV_R(0.0);
    }
    apf_run_clear(p);
    p->configured = true;
    p->has_task = false;
    return NAVCTL_OK;
}

navctl_status_t apf_set_task(apf_t *p, const navctl_real_t *start, const navctl_real_t *goal)
{
    if (p == NULL || start == NULL || goal == NULL) {
        return NAVCTL_E_NULL;
    }
    if (!p->configured) {
        return NAVCTL_E_STATE;
    }
    int dim = p->cfg.dim;
    if (!apf_finite_n(dim, start)) {
        return NAVCTL_E_P_START;
    }
    if (!apf_finite_n(dim, goal)) {
        return NAVCTL_E_P_GOAL;
    }
    for (int i = 0; i < 3; i++) {
        p->start[i] = (i < dim) ? start[i] : NV_R(0.0);
        p->goal[i] = (i < dim) ? goal[i] : NV_R(0.0);
    }
    apf_run_clear(p);
    p->has_task = true;
    return NAVCTL_OK;
}

navctl_status_t apf_reset(apf_t *p)
{
    if (p == NULL) {
        return NAVCTL_E_NULL;
    }
    if (!p->configured || !p->has_task) {
        return NAVCTL_E_STATE;
    }
    apf_run_clear(p);
    return NAVCTL_OK;
}

/* Attraction at X toward target T (SPEC "Forces"): traditional -kappa*D; the other methods
 * -kappa*D inside d, else ((-d*kappa)*D)/r. */
static void apf_attraction(const apf_config_t *c, const navctl_real_t *X, const navctl_real_t *T,
                       navctl_real_t F[3])
{
    int dim = c->dim;
    navctl_real_t D[3] = {X[0] - T[0], X[1] - T[1], NV_R(0.0)};
    if (dim == 3) {
        D[2] = X[2] - T[2];
    }
    if (c->method == APF_TRADITIONAL) {
        for (int i = 0; i < 3; i++) {
            F[i] = -c->kappa * D[i];
        }
        if (dim == 2) {
            F[2] = NV_R(0.0);
        }
        return;
    }
    navctl_real_t r = apf_norm_n(dim, D);
    if (r <= c->d) {
        for (int i = 0; i < 3; i++) {
            F[i] = -c->kappa * D[i];
        }
    } else {
        navctl_real_t k = -c->d * c->kappa;
        for (int i = 0; i < 3; i++) {
            F[i] = (k * D[i]) / r;
        }
    }
    if (dim == 2) {
        F[2] = NV_R(0.0);
    }
}

/* Repulsion loop bodies (SPEC "Forces"). One loop per (method family, dim, second term) so
 * that no per-source branch other than the rho <= Po test remains. A source that passes the
 * test is finite (X is finite and rho <= Po bounds X - O); if any source fails it, all are
 * checked for finiteness after the loop (keeps the hot loop free of that work). */
#define APF_REP_HEAD2                                                                          \
    navctl_real_t d0 = x0 - src[k][0];                                                         \
    navctl_real_t d1 = x1 - src[k][1];                                                         \
    navctl_real_t rho = NV_SQRT(d0 * d0 + d1 * d1);                                            \
    if (!(rho <= Po)) {                                                                        \
        skipped = true;                                                                        \
        continue;                                                                              \
    }                                                                                          \
    rho = (rho > APF_RHO_MIN) ? rho : APF_RHO_MIN; /* = apf_rmax(rho, APF_RHO_MIN) */              \
    navctl_real_t w = NV_R(1.0) / rho - inv_Po;

#define APF_REP_HEAD3                                                                          \
    navctl_real_t d0 = x0 - src[k][0];                                                         \
    navctl_real_t d1 = x1 - src[k][1];                                                         \
    navctl_real_t d2 = x2 - src[k][2];                                                         \
    navctl_real_t rho = NV_SQRT(d0 * d0 + d1 * d1 + d2 * d2);                                  \
    if (!(rho <= Po)) {                                                                        \
        skipped = true;                                                                        \
        continue;                                                                              \
    }                                                                                          \
    rho = (rho > APF_RHO_MIN) ? rho : APF_RHO_MIN; /* = apf_rmax(rho, APF_RHO_MIN) */              \
    navctl_real_t w = NV_R(1.0) / rho - inv_Po;

/* Whole repulsion at X from the sources (SPEC "Forces"); rho_g = |X - Xg|, gd = Xg - X.
 * Returns false (F untouched) if a source is not finite. */
static bool apf_repulsion(const apf_config_t *c, const navctl_real_t *X,
                      const navctl_real_t (*src)[3], size_t n, navctl_real_t rho_g,
                      const navctl_real_t gd[3], navctl_real_t F[3])
{
    const navctl_real_t Po = c->Po;
    const navctl_real_t inv_Po = NV_R(1.0) / Po;
    const navctl_real_t beta = c->beta;
    const navctl_real_t x0 = X[0];
    const navctl_real_t x1 = X[1];
    const navctl_real_t x2 = (c->dim == 3) ? X[2] : NV_R(0.0);
    navctl_real_t f0 = NV_R(0.0);
    navctl_real_t f1 = NV_R(0.0);
    navctl_real_t f2 = NV_R(0.0);
    bool skipped = false;

    if (c->method == APF_TRADITIONAL) {
        if (c->dim == 2) {
            for (size_t k = 0; k < n; k++) {
                APF_REP_HEAD2
                navctl_real_t m1 = (beta * w) / (rho * rho);
                f0 = f0 + (m1 * d0) / rho;
                f1 = f1 + (m1 * d1) / rho;
            }
        } else {
            for (size_t k = 0; k < n; k++) {
                APF_REP_HEAD3
                navctl_real_t m1 = (beta * w) / (rho * rho);
                f0 = f0 + (m1 * d0) / rho;
                f1 = f1 + (m1 * d1) / rho;
                f2 = f2 + (m1 * d2) / rho;
            }
        }
        if (skipped && !apf_all_finite(c->dim, src, n)) {
            return false;
        }
        F[0] = f0;
        F[1] = f1;
        F[2] = f2;
        return true;
    }

    /* gnron and the virtual-target methods */
    const navctl_real_t pg_n = NV_POW(rho_g, c->n);
    const bool second = rho_g > NV_R(0.0);
    const navctl_real_t pg_n1 = second ? NV_POW(rho_g, c->n - NV_R(1.0)) : NV_R(0.0);
    const navctl_real_t hb = (NV_R(0.5) * c->n) * beta;
    const navctl_real_t g0 = gd[0];
    const navctl_real_t g1 = gd[1];
    const navctl_real_t g2 = gd[2];
    if (c->dim == 2 && second) {
        for (size_t k = 0; k < n; k++) {
            APF_REP_HEAD2
            navctl_real_t m1 = ((beta * w) / (rho * rho)) * pg_n;
            navctl_real_t m2 = ((hb * w) * w) * pg_n1;
            f0 = f0 + (m1 * d0) / rho;
            f1 = f1 + (m1 * d1) / rho;
            f0 = f0 + (m2 * g0) / rho_g;
            f1 = f1 + (m2 * g1) / rho_g;
        }
    } else if (c->dim == 2) {
        for (size_t k = 0; k < n; k++) {
            APF_REP_HEAD2
            navctl_real_t m1 = ((beta * w) / (rho * rho)) * pg_n;
            f0 = f0 + (m1 * d0) / rho;
            f1 = f1 + (m1 * d1) / rho;
        }
    } else if (second) {
        for (size_t k = 0; k < n; k++) {
            APF_REP_HEAD3
            navctl_real_t m1 = ((beta * w) / (rho * rho)) * pg_n;
            navctl_real_t m2 = ((hb * w) * w) * pg_n1;
            f0 = f0 + (m1 * d0) / rho;
            f1 = f1 + (m1 * d1) / rho;
            f2 = f2 + (m1 * d2) / rho;
            f0 = f0 + (m2 * g0) / rho_g;
            f1 = f1 + (m2 * g1) / rho_g;
            f2 = f2 + (m2 * g2) / rho_g;
        }
    } else {
        for (size_t k = 0; k < n; k++) {
            APF_REP_HEAD3
            navctl_real_t m1 = ((beta * w) / (rho * rho)) * pg_n;
            f0 = f0 + (m1 * d0) / rho;
            f1 = f1 + (m1 * d1) / rho;
            f2 = f2 + (m1 * d2) / rho;
        }
    }
    if (skipped && !apf_all_finite(c->dim, src, n)) {
        return false;
    }
    F[0] = f0;
    F[1] = f1;
    F[2] = f2;
    return true;
}

/* Local-minimum test 3.3.2 (SPEC reading): magnitudes within lm_ratio and forces opposed. */
static bool apf_local_minimum(const apf_config_t *c, const navctl_real_t Fa[3], const navctl_real_t Fr[3])
{
    int dim = c->dim;
    navctl_real_t na = apf_norm_n(dim, Fa);
    navctl_real_t nr = apf_norm_n(dim, Fr);
    if (na == NV_R(0.0) || nr == NV_R(0.0)) {
        return false;
    }
    navctl_real_t dot = Fa[0] * Fr[0] + Fa[1] * Fr[1];
    if (dim == 3) {
        dot = dot + Fa[2] * Fr[2];
    }
    bool mag = NV_FABS(na - nr) / na < c->lm_ratio;
    bool opp = dot / (na * nr) <= c->lm_cos;
    return mag && opp;
}

/* Escape direction e (unit) from the attraction Fa (non-zero). */
static void apf_escape_direction(const apf_config_t *c, const navctl_real_t Fa[3], navctl_real_t e[3])
{
    int dim = c->dim;
    navctl_real_t na = apf_norm_n(dim, Fa);
    navctl_real_t a[3] = {Fa[0] / na, Fa[1] / na, NV_R(0.0)};
    if (dim == 3) {
        a[2] = Fa[2] / na;
    }
    navctl_real_t perp[3];
    if (dim == 2) {
        perp[0] = -a[1];
        perp[1] = a[0];
        perp[2] = NV_R(0.0);
    } else {
        navctl_real_t h[3] = {-a[1], a[0], NV_R(0.0)};
        navctl_real_t hn = apf_norm_n(3, h);
        if (hn <= APF_DIR_EPS) {
            perp[0] = NV_R(1.0);
            perp[1] = NV_R(0.0);
            perp[2] = NV_R(0.0);
        } else {
            for (int i = 0; i < 3; i++) {
                perp[i] = h[i] / hn;
            }
        }
    }
    if (c->vt_side == APF_SIDE_CW) {
        for (int i = 0; i < 3; i++) {
            perp[i] = -perp[i];
        }
    }
    if (c->vt_turn_deg == NV_R(90.0)) {
        for (int i = 0; i < 3; i++) {
            e[i] = perp[i];
        }
        return;
    }
    navctl_real_t t = (c->vt_turn_deg * NAVCTL_PI) / NV_R(180.0);
    navctl_real_t ct = NV_COS(t);
    navctl_real_t stt = NV_SIN(t);
    navctl_real_t v[3];
    for (int i = 0; i < 3; i++) {
        v[i] = ct * a[i] + stt * perp[i];
    }
    navctl_real_t vn = apf_norm_n(dim, v);
    for (int i = 0; i < 3; i++) {
        e[i] = v[i] / vn;
    }
    if (dim == 2) {
        e[2] = NV_R(0.0);
    }
}

/* Virtual target at X along e: 3.3.3 (conv_vt) or 3.3.6 (exp_vt). */
static void apf_virtual_target(const apf_config_t *c, const navctl_real_t *X, const navctl_real_t e[3],
                           navctl_real_t G[3])
{
    for (int i = 0; i < 3; i++) {
        if (i >= c->dim) {
            G[i] = NV_R(0.0);
        } else if (c->method == APF_EXP_VT) {
            G[i] = X[i] + ((c->Po * e[i]) * NV_EXP(NV_ATAN(NAVCTL_PI * NV_FABS(X[i])))) * c->alpha;
        } else {
            G[i] = X[i] + c->Po * e[i];
        }
    }
}

/* Lifetime ceil(vt_timeout*|G - X|/l - guard), capped at J + 1 (a cap that is never reached
 * within one plan; it also catches NaN). */
static long apf_vt_lifetime(const apf_config_t *c, const navctl_real_t *X, const navctl_real_t G[3])
{
    navctl_real_t gx = apf_dist_n(c->dim, G, X);
    navctl_real_t v = NV_CEIL((c->vt_timeout * gx) / c->step - APF_LIFETIME_GUARD);
    navctl_real_t cap = (navctl_real_t)c->J + NV_R(1.0);
    if (!(v < cap)) {
        return c->J + 1;
    }
    if (v < NV_R(0.0)) {
        return 0;
    }
    return (long)v;
}

navctl_status_t apf_step(apf_t *p, const navctl_real_t *X, const navctl_real_t (*sources)[3],
                         size_t n_sources, apf_step_out_t *out)
{
    if (p == NULL || X == NULL || out == NULL) {
        return NAVCTL_E_NULL;
    }
    if (n_sources > 0u && sources == NULL) {
        return NAVCTL_E_NULL;
    }
    if (!p->configured || !p->has_task || p->finished) {
        return NAVCTL_E_STATE;
    }
    if (n_sources > APF_SOURCE_CAPACITY) {
        return NAVCTL_E_CAPACITY;
    }
    const apf_config_t *c = &p->cfg;
    /* dim is 2 or 3 (apf_configure); the loops over the local 3-vectors below also test
     * i < 3 so that the bound is visible where they are indexed */
    const int dim = c->dim;
    if (!apf_finite_n(dim, X)) {
        return NAVCTL_E_NONFINITE;
    }
    /* the sources are checked for finiteness by the repulsion loop (O(1) extra per source
     * that fails the rho <= Po test), or here when the plan ends without a pass */

    apf_step_out_t o;
    for (int i = 0; i < 3; i++) {
        o.next[i] = (i < dim) ? X[i] : NV_R(0.0);
        o.vt[i] = NV_R(0.0);
        o.F[i] = NV_R(0.0);
    }
    o.vt_created = false;
    o.vt_active = false;
    o.j = p->j;

    /* goal test (inside the loop and after it: the same test) */
    navctl_real_t Dg[3] = {X[0] - p->goal[0], X[1] - p->goal[1], NV_R(0.0)};
    if (dim == 3) {
        Dg[2] = X[2] - p->goal[2];
    }
    navctl_real_t rho_g = apf_norm_n(dim, Dg);
    if (rho_g <= c->goal_tol || p->j >= c->J) {
        if (!apf_all_finite(dim, sources, n_sources)) {
            return NAVCTL_E_NONFINITE;
        }
        o.status = (rho_g <= c->goal_tol) ? APF_REACHED : APF_MAX_STEPS;
        p->finished = true;
        p->status = o.status;
        *out = o;
        return NAVCTL_OK;
    }
    const long j = p->j + 1;

    navctl_real_t gd[3] = {p->goal[0] - X[0], p->goal[1] - X[1], NV_R(0.0)};
    if (dim == 3) {
        gd[2] = p->goal[2] - X[2];
    }
    navctl_real_t Frep[3];
    if (!apf_repulsion(c, X, sources, n_sources, rho_g, gd, Frep)) {
        return NAVCTL_E_NONFINITE;
    }

    bool g_active = p->g_active;
    navctl_real_t G[3] = {p->G[0], p->G[1], p->G[2]};
    long lifetime = p->lifetime;
    if (g_active && (apf_dist_n(dim, X, G) <= c->step || lifetime <= 0)) {
        g_active = false;
    }

    navctl_real_t Fatt[3] = {NV_R(0.0), NV_R(0.0), NV_R(0.0)};
    if (!g_active) {
        apf_attraction(c, X, p->goal, Fatt);
        if (apf_uses_vt(c->method) && apf_local_minimum(c, Fatt, Frep)) {
            navctl_real_t e[3];
            apf_escape_direction(c, Fatt, e);
            apf_virtual_target(c, X, e, G);
            lifetime = apf_vt_lifetime(c, X, G);
            g_active = true;
            o.vt_created = true;
        }
    }
    if (g_active) {
        apf_attraction(c, X, G, Fatt);
        lifetime -= 1;
        o.vt_active = true;
        for (int i = 0; (i < dim) && (i < 3); i++) {
            o.vt[i] = G[i];
        }
    }

    navctl_real_t F[3] = {Fatt[0] + Frep[0], Fatt[1] + Frep[1], NV_R(0.0)};
    if (dim == 3) {
        F[2] = Fatt[2] + Frep[2];
    }
    navctl_real_t nF = apf_norm_n(dim, F);
    o.j = j;
    for (int i = 0; i < 3; i++) {
        o.F[i] = F[i];
    }

    bool stuck = !(nF > NV_R(0.0)) || !NV_ISFINITE(nF) || !apf_finite_n(dim, F);
    if (stuck) {
        o.status = APF_STUCK;
    } else {
        if (nF >= APF_NORM_SAFE_MIN) {
            for (int i = 0; (i < dim) && (i < 3); i++) {
                o.next[i] = X[i] + (c->step * F[i]) / nF;
            }
        } else {
            /* |F| so small that the squares in its norm are subnormal: the literal formula
             * would give a step up to ~22 % off length l. Scale F by its largest component
             * first (the direction is unchanged; the bits of every normal case are SPEC's). */
            navctl_real_t big = NV_R(0.0);
            for (int i = 0; (i < dim) && (i < 3); i++) {
                if (NV_FABS(F[i]) > big) { big = NV_FABS(F[i]); }
            }
            navctl_real_t Fs[3] = {F[0] / big, F[1] / big, dim == 3 ? F[2] / big : NV_R(0.0)};
            const navctl_real_t nFs = apf_norm_n(dim, Fs);
            for (int i = 0; (i < dim) && (i < 3); i++) {
                o.next[i] = X[i] + (c->step * Fs[i]) / nFs;
            }
        }
        if (!apf_finite_n(dim, o.next)) {
            return NAVCTL_E_NUMERIC;
        }
        o.status = APF_MOVING;
    }

    /* commit */
    p->j = j;
    p->g_active = g_active;
    for (int i = 0; i < 3; i++) {
        p->G[i] = g_active ? G[i] : NV_R(0.0);
    }
    p->lifetime = g_active ? lifetime : 0;
    if (o.vt_created) {
        p->n_vt += 1;
    }
    p->status = o.status;
    if (stuck) {
        p->finished = true;
    }
    *out = o;
    return NAVCTL_OK;
}
