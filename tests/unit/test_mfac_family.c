/* test_mfac_family.c - cmocka tests of the MFAC family (firmware/core/mfacf, SPEC section 6):
 * the reductions of 6.8 bit for bit against section 1's mfac, the golden values and divergence
 * facts of 6.11 and the sample values of 6.9/6.11, every rejection of 6.7, errors that leave
 * the state unchanged, resets, the Q-filter's ends, the m-channel metrics, the actuator limit,
 * and m = 3, 4 against a reference written from the SPEC text in this file.
 * Built in every variant (make test-variants): the reductions and the reference comparisons
 * are exact bits in every variant (the same operations in navctl_real_t); the golden values
 * (computed in double) get a documented tolerance in float, and the reset counts and the exact
 * divergence steps are checked in double only. */
#include <float.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "mfac.h"
#include "mfacf.h"
#include "mimo2_plant.h"
#include "tracking_plant.h"

#define assert_close(a, b, rel, abs_)                                                          \
    do {                                                                                       \
        double a_ = (double)(a), b_ = (double)(b);                                             \
        double tol_ = (rel) * fabs(b_) + (abs_);                                               \
        if (!(fabs(a_ - b_) <= tol_)) {                                                        \
            print_error("%.17g != %.17g (tolerance %.3g)\n", a_, b_, tol_);                   \
            fail();                                                                            \
        }                                                                                      \
    } while (0)

/* == on doubles, and the same bits (a zero's sign included) */
#define assert_bits(a, b)                                                                      \
    do {                                                                                       \
        navctl_real_t a_ = (a), b_ = (b);                                                      \
        if (memcmp(&a_, &b_, sizeof a_) != 0) {                                                \
            print_error("%.17g and %.17g differ in their bits\n", (double)a_, (double)b_);     \
            fail();                                                                            \
        }                                                                                      \
    } while (0)

typedef navctl_real_t real;
#define R(x) NV_R(x)
#ifdef NAVCTL_REAL_FLOAT
/* Golden values (SPEC 6.11, double) vs the float build: measured relative deviations on
 * x86-64 (libm and nmath alike) are below 4.5e-6 for every row without the Q-filter and reach
 * 5.6e-3 with it (pfdl L = 1, q = 0.1, n = 85: the filtered ILC stalls at MSE 3e-2 and float
 * rounding accumulates over the iterations). Tolerances about 10x and 4x those. The sample
 * values of iteration 1 deviate by at most 1.1e-6 relative; tolerance 1e-4. */
#define GOLD_REL 5e-5
#define GOLD_REL_Q 2e-2
#define GOLD_ABS 1e-9
#define REAL_MAX_VALUE FLT_MAX
#define NEXT_UP(x) nextafterf((x), 1.0f)
#define SAMPLE_REL 1e-4
#define EXACT_DOUBLE 0
#else
#define GOLD_REL 1e-9
#define GOLD_REL_Q 1e-9
#define GOLD_ABS 1e-15
#define REAL_MAX_VALUE DBL_MAX
#define NEXT_UP(x) nextafter((x), 1.0)
#define SAMPLE_REL 1e-9
#define EXACT_DOUBLE 1
#endif

static mfacf_t F, F2, SNAP;
static mfac_t T;

static const tracking_plant_t PAPER = { PLANT_AK_PAPER, 0.0, PLANT_MODEL_PAPER };

static mfacf_config_t fam(mfacf_form_t form, mfac_law_t law)
{
    mfacf_config_t c;
    mfacf_config_default(&c, form);
    c.law = law;
    return c;
}

/* ------------------------------------------------------------------ experiment runner */

typedef enum { PL_TRACKER, PL_MIMO2, PL_MIMO2_BOOK } plant_kind_t;

typedef struct {
    int div_n;          /* iteration of the divergence, 0 if none */
    unsigned div_k;     /* k of the step whose y[k+1] failed */
    real mse[100];      /* per iteration */
    uint32_t resets[100];
} run_result_t;

static run_result_t RES;

/* Runs `iters` iterations of cfg on its plant (SPEC 6.10's divergence rule, limit 1e6). */
static void run_family(const mfacf_config_t *c, plant_kind_t pk, const tracking_plant_t *tp, int iters,
                       run_result_t *r)
{
    memset(r, 0, sizeof *r);
    assert_int_equal(mfacf_configure(&F, c), NAVCTL_OK);
    const unsigned m = mfacf_channels(&F);
    mimo2_plant_t mp;
    mp.variant = (pk == PL_MIMO2_BOOK) ? MIMO2_BOOK : MIMO2_ADAPTED;
    for (int n = 1; n <= iters; ++n) {
        double y[MFACF_M_MAX] = { 0.0 };
        mimo2_plant_reset(&mp);
        for (unsigned k = 1; k <= c->K; ++k) {
            double yd[MFACF_M_MAX];
            real yr[MFACF_M_MAX], ydr[MFACF_M_MAX], u[MFACF_M_MAX];
            if (pk == PL_TRACKER) { yd[0] = tracking_plant_yd_next(k); } else { mimo2_plant_yd_next(k, yd); }
            for (unsigned i = 0; i < m; ++i) {
                yr[i] = (real)y[i];
                ydr[i] = (real)yd[i];
            }
            assert_int_equal(mfacf_step(&F, yr, ydr, u), NAVCTL_OK);
            if (pk == PL_TRACKER) {
                y[0] = tracking_plant_step(tp, k, y[0], (double)u[0]);
            } else {
                double ud[2] = { (double)u[0], (double)u[1] };
                mimo2_plant_step(&mp, k, ud, y);
            }
            for (unsigned i = 0; i < m; ++i) {
                if (!isfinite(y[i]) || fabs(y[i]) > 1e6) {
                    r->div_n = n;
                    r->div_k = k;
                    return;
                }
            }
        }
        real yl[MFACF_M_MAX];
        for (unsigned i = 0; i < m; ++i) { yl[i] = (real)y[i]; }
        assert_int_equal(mfacf_end_iteration(&F, yl), NAVCTL_OK);
        real mx;
        assert_int_equal(mfacf_last_metrics(&F, &r->mse[n - 1], &mx), NAVCTL_OK);
        r->resets[n - 1] = mfacf_last_resets(&F);
    }
}

/* ------------------------------------------------------------------ reductions (6.8) */

typedef struct {
    mfac_config_t c;
    tracking_plant_t p;
    int iters;
} s1_case_t;

/* SPEC 6.8's section-1 configurations (both laws; alpha 0.3 and 2; phi1 1 and -0.4; eps 1e-5;
 * eps 0 with mu = lambda = 0.5; a_k zero with the script plant; K 300 with rho = beta = 0.3;
 * a_k hou). */
static size_t s1_cases(s1_case_t *out)
{
    size_t n = 0;
    for (int law = 0; law < 2; ++law) {
        const s1_case_t base = { { (mfac_law_t)law, R(1.0), R(0.2), R(1.0), R(2.0), R(1.0), R(0.4), R(0.4),
                                   R(0.01), 500u, R(0.0) }, PAPER, 12 };
        s1_case_t x = base;
        out[n++] = x;
        x = base; x.c.alpha = R(0.3); out[n++] = x;
        x = base; x.c.alpha = R(2.0); out[n++] = x;
        x = base; x.c.phi1 = R(1.0); out[n++] = x;
        x = base; x.c.phi1 = R(-0.4); out[n++] = x;
        x = base; x.c.eps = R(1e-5); out[n++] = x;
        x = base; x.c.eps = R(0.0); x.c.mu = R(0.5); x.c.lambda = R(0.5); out[n++] = x;
        x = base; x.p.ak = PLANT_AK_ZERO; x.p.model = PLANT_MODEL_SCRIPT; out[n++] = x;
        x = base; x.c.K = 300u; x.c.rho = R(0.3); x.c.beta = R(0.3); out[n++] = x;
    }
    s1_case_t h = { { MFAC_LAW_CONVENTIONAL, R(1.0), R(0.2), R(1.0), R(2.0), R(1.0), R(0.4), R(0.4),
                      R(0.01), 500u, R(0.0) }, { PLANT_AK_HOU, 0.0, PLANT_MODEL_PAPER }, 10 };
    out[n++] = h;
    return n;
}

static mfacf_config_t from_s1(const mfac_config_t *s, mfacf_form_t form)
{
    mfacf_config_t c;
    mfacf_config_default(&c, form);
    c.law = s->law;
    c.eta = s->eta;
    c.rho = s->rho;
    c.lambda = s->lambda;
    c.mu = s->mu;
    c.alpha = s->alpha;
    c.beta = s->beta;
    c.phi1 = s->phi1;
    c.eps = s->eps;
    c.K = s->K;
    c.u_lim = s->u_lim;
    return c;
}

/* Runs mfac and the family side by side on the same plant; every u, uf, ub, phi, y and e, the
 * metrics and the divergence point must be the same bits. u_lim > 0 adds the actuator limit
 * to both. Returns the iteration of the divergence (0 if none). */
static int compare_with_s1(const s1_case_t *sc, const mfacf_config_t *fc, real u_lim)
{
    assert_int_equal(mfac_configure(&T, &sc->c), NAVCTL_OK);
    assert_int_equal(mfacf_configure(&F, fc), NAVCTL_OK);
    for (int n = 1; n <= sc->iters; ++n) {
        double y = 0.0;
        for (unsigned k = 1; k <= sc->c.K; ++k) {
            const real yr = (real)y, yd = (real)tracking_plant_yd_next(k);
            real u1 = R(0.0), u2 = R(0.0);
            const navctl_status_t s1 = mfac_step(&T, yr, yd, &u1);
            const navctl_status_t s2 = mfacf_step(&F, &yr, &yd, &u2);
            assert_int_equal(s1, s2);
            if (s1 != NAVCTL_OK) { return n; }
            if (u_lim > R(0.0)) {
                assert_int_equal(mfac_saturate(&T, u_lim, &u1), NAVCTL_OK);
                assert_int_equal(mfacf_saturate(&F, u_lim, &u2), NAVCTL_OK);
            }
            assert_bits(u1, u2);
            assert_bits(T.phi, F.phi[fc->form == MFACF_FORM_FFDL ? fc->Ly : 0u]);
            assert_bits(T.ub1, F.ub1[0]);
            assert_bits(T.uf[k], F.uf[k]);
            assert_bits(T.e[k], F.e[k]);
            y = tracking_plant_step(&sc->p, k, y, (double)u1);
            if (!isfinite(y) || fabs(y) > 1e6) { return n; }
        }
        const real yl = (real)y;
        assert_int_equal(mfac_end_iteration(&T, yl), NAVCTL_OK);
        assert_int_equal(mfacf_end_iteration(&F, &yl), NAVCTL_OK);
        real m1, x1, m2, x2;
        assert_int_equal(mfac_last_metrics(&T, &m1, &x1), NAVCTL_OK);
        assert_int_equal(mfacf_last_metrics(&F, &m2, &x2), NAVCTL_OK);
        assert_bits(m1, m2);
        assert_bits(x1, x2);
        assert_memory_equal(T.uf_prev, F.uf_prev, (sc->c.K + 2u) * sizeof(real));
        assert_memory_equal(T.e_prev, F.e_prev, (sc->c.K + 2u) * sizeof(real));
    }
    return 0;
}

static void test_reductions_R1_R2_R3(void **st)
{
    (void)st;
    s1_case_t cases[32];
    const size_t nc = s1_cases(cases);
    int diverged = 0;
    for (size_t i = 0; i < nc; ++i) {
        mfacf_config_t p = from_s1(&cases[i].c, MFACF_FORM_PFDL); /* R1: L = 1, default vectors */
        const int d1 = compare_with_s1(&cases[i], &p, R(0.0));
        mfacf_config_t f = from_s1(&cases[i].c, MFACF_FORM_FFDL); /* R2: Ly = 0, Lu = 1 */
        const int d2 = compare_with_s1(&cases[i], &f, R(0.0));
        mfacf_config_t x = from_s1(&cases[i].c, MFACF_FORM_MIMO); /* R3: m = 1 */
        const int d3 = compare_with_s1(&cases[i], &x, R(0.0));
        assert_int_equal(d1, d2);
        assert_int_equal(d1, d3);
        diverged += d1 != 0;
    }
#if EXACT_DOUBLE
    assert_true(diverged >= 3); /* phi1 = -0.4 with both laws and a_k hou diverge */
#endif
}

/* The explicit vectors equal to the defaults are the same configuration. */
static void test_reduction_explicit_defaults(void **st)
{
    (void)st;
    s1_case_t cases[32];
    s1_cases(cases);
    for (int law = 0; law < 2; ++law) {
        const s1_case_t *sc = &cases[law == 0 ? 0 : 9];
        mfacf_config_t p = from_s1(&sc->c, MFACF_FORM_PFDL);
        p.rho_vec_n = 1u;
        p.rho_vec[0] = sc->c.rho;
        p.phi_init_n = 1u;
        p.phi_init[0] = sc->c.phi1;
        assert_int_equal(compare_with_s1(sc, &p, R(0.0)), 0);
        mfacf_config_t x = from_s1(&sc->c, MFACF_FORM_MIMO);
        x.Phi1_n = 1u;
        x.Phi1[0] = sc->c.phi1;
        assert_int_equal(compare_with_s1(sc, &x, R(0.0)), 0);
    }
}

/* The actuator limit keeps the reductions: the same clamping and back-calculation. */
static void test_reduction_with_actuator_limit(void **st)
{
    (void)st;
    s1_case_t cases[32];
    s1_cases(cases);
    for (int law = 0; law < 2; ++law) {
        const s1_case_t *sc = &cases[law == 0 ? 0 : 9];
        mfacf_config_t p = from_s1(&sc->c, MFACF_FORM_PFDL);
        assert_int_equal(compare_with_s1(sc, &p, R(0.45)), 0);
        mfacf_config_t x = from_s1(&sc->c, MFACF_FORM_MIMO);
        assert_int_equal(compare_with_s1(sc, &x, R(0.45)), 0);
        /* the limit as a configuration field (u_lim, applied inside the step) on both sides */
        s1_case_t lim = *sc;
        lim.c.u_lim = R(0.45);
        mfacf_config_t p2 = from_s1(&lim.c, MFACF_FORM_PFDL);
        assert_int_equal(compare_with_s1(&lim, &p2, R(0.0)), 0);
        mfacf_config_t x2 = from_s1(&lim.c, MFACF_FORM_MIMO);
        assert_int_equal(compare_with_s1(&lim, &x2, R(0.0)), 0);
    }
}

/* R2's general form: ffdl(Ly = 0, Lu = L) is pfdl(L) bit for bit (L = 2, 3, 4, both laws). */
static void test_reduction_ffdl0L_is_pfdlL(void **st)
{
    (void)st;
    for (int law = 0; law < 2; ++law) {
        for (uint32_t L = 2u; L <= 4u; ++L) {
            for (int e = 0; e < 2; ++e) {
                mfacf_config_t p = fam(MFACF_FORM_PFDL, (mfac_law_t)law);
                p.L = L;
                p.eps = e ? R(1e-5) : R(0.01);
                mfacf_config_t f = fam(MFACF_FORM_FFDL, (mfac_law_t)law);
                f.Lu = L;
                f.eps = p.eps;
                assert_int_equal(mfacf_configure(&F, &p), NAVCTL_OK);
                assert_int_equal(mfacf_configure(&F2, &f), NAVCTL_OK);
                for (int n = 1; n <= 6; ++n) {
                    double y = 0.0;
                    for (unsigned k = 1; k <= p.K; ++k) {
                        const real yr = (real)y, yd = (real)tracking_plant_yd_next(k);
                        real u1, u2;
                        assert_int_equal(mfacf_step(&F, &yr, &yd, &u1), NAVCTL_OK);
                        assert_int_equal(mfacf_step(&F2, &yr, &yd, &u2), NAVCTL_OK);
                        assert_bits(u1, u2);
                        assert_memory_equal(F.phi, F2.phi, L * sizeof(real));
                        y = tracking_plant_step(&PAPER, k, y, (double)u1);
                    }
                    const real yl = (real)y;
                    assert_int_equal(mfacf_end_iteration(&F, &yl), NAVCTL_OK);
                    assert_int_equal(mfacf_end_iteration(&F2, &yl), NAVCTL_OK);
                    assert_int_equal(mfacf_last_resets(&F), mfacf_last_resets(&F2));
                }
            }
        }
    }
}

/* ------------------------------------------------------------------ golden values (6.11) */

typedef struct {
    const char *name;
    mfacf_form_t form;
    uint32_t a, b;      /* L / (Ly, Lu) / m */
    double eps, q;
    plant_kind_t plant;
    double mse10[2], mse85[2];   /* conventional, exponential */
    uint32_t r10[2], r85[2];
} golden_t;

static const golden_t GOLDEN[] = {
    { "pfdl L=1", MFACF_FORM_PFDL, 1, 0, 0.01, 0.0, PL_TRACKER,
      { 2.1710991058e-02, 2.0657738515e-02 }, { 3.2637355879e-05, 4.2932320534e-07 }, { 266, 364 }, { 495, 495 } },
    { "pfdl L=3", MFACF_FORM_PFDL, 3, 0, 0.01, 0.0, PL_TRACKER,
      { 2.1807372260e-02, 2.0789198311e-02 }, { 3.5592123122e-05, 4.0174672175e-07 }, { 156, 162 }, { 489, 489 } },
    { "pfdl L=3 eps=1e-5", MFACF_FORM_PFDL, 3, 0, 1e-5, 0.0, PL_TRACKER,
      { 1.9790134890e-02, 1.9149608879e-02 }, { 7.9407152030e-05, 4.3119187560e-07 }, { 0, 0 }, { 242, 242 } },
    { "ffdl 1,2", MFACF_FORM_FFDL, 1, 2, 0.01, 0.0, PL_TRACKER,
      { 2.1518894838e-02, 2.0211026454e-02 }, { 3.7147762051e-05, 4.1907644543e-07 }, { 81, 85 }, { 391, 390 } },
    { "ffdl 1,2 eps=1e-5", MFACF_FORM_FFDL, 1, 2, 1e-5, 0.0, PL_TRACKER,
      { 1.9859823629e-02, 1.9207633731e-02 }, { 8.1708850036e-05, 4.4414560975e-07 }, { 0, 0 }, { 243, 243 } },
    { "pfdl L=1 q=0.1", MFACF_FORM_PFDL, 1, 0, 0.01, 0.1, PL_TRACKER,
      { 2.1966430851e-02, 2.0895249970e-02 }, { 3.0830460017e-02, 3.2847387561e-02 }, { 272, 366 }, { 423, 426 } },
    { "mimo m=2", MFACF_FORM_MIMO, 2, 0, 0.01, 0.0, PL_MIMO2,
      { 3.4468735387e-03, 3.5301795508e-03 }, { 1.6579502329e-04, 1.3970315158e-04 }, { 456, 458 }, { 498, 498 } },
    { "mimo m=2 eps=1e-5", MFACF_FORM_MIMO, 2, 0, 1e-5, 0.0, PL_MIMO2,
      { 3.4547697034e-03, 3.5379590558e-03 }, { 1.6441828582e-04, 1.3863958698e-04 }, { 0, 0 }, { 2, 1 } },
    { "mimo m=2 book q=0.1", MFACF_FORM_MIMO, 2, 0, 0.01, 0.1, PL_MIMO2_BOOK,
      { 1.0741135750e-02, 1.0927817844e-02 }, { 2.0156588799e-03, 1.9623365512e-03 }, { 379, 378 }, { 495, 495 } },
};

static mfacf_config_t golden_cfg(const golden_t *g, mfac_law_t law)
{
    mfacf_config_t c = fam(g->form, law);
    if (g->form == MFACF_FORM_PFDL) { c.L = g->a; }
    if (g->form == MFACF_FORM_FFDL) { c.Ly = g->a; c.Lu = g->b; }
    if (g->form == MFACF_FORM_MIMO) { c.m = g->a; }
    c.eps = (real)g->eps;
    c.q = (real)g->q;
    return c;
}

static void test_golden_values(void **st)
{
    (void)st;
    for (size_t i = 0; i < sizeof GOLDEN / sizeof GOLDEN[0]; ++i) {
        for (int law = 0; law < 2; ++law) {
            const golden_t *g = &GOLDEN[i];
            mfacf_config_t c = golden_cfg(g, (mfac_law_t)law);
            run_family(&c, g->plant, &PAPER, 85, &RES);
            if (RES.div_n != 0) { print_error("%s law %d diverged\n", g->name, law); fail(); }
            const double rel = (g->q != 0.0) ? GOLD_REL_Q : GOLD_REL;
            assert_close(RES.mse[9], g->mse10[law], rel, GOLD_ABS);
            assert_close(RES.mse[84], g->mse85[law], rel, GOLD_ABS);
#if EXACT_DOUBLE
            assert_int_equal(RES.resets[9], g->r10[law]);
            assert_int_equal(RES.resets[84], g->r85[law]);
#endif
        }
    }
}

/* 6.6: the book variant without the filter: conventional falls to 8.2e-3 at n = 20 and grows to
 * 8.2e2 at n = 85; the exponential law diverges at (42, 12). Divergence facts of 6.11. */
static void test_divergence_facts(void **st)
{
    (void)st;
    mfacf_config_t c = fam(MFACF_FORM_MIMO, MFAC_LAW_CONVENTIONAL);
    c.m = 2u;
    run_family(&c, PL_MIMO2_BOOK, &PAPER, 85, &RES);
    assert_int_equal(RES.div_n, 0);
    assert_close(RES.mse[19], 8.2e-3, 0.01, 0.0);  /* SPEC gives two digits */
    assert_close(RES.mse[84], 8.2e2, 0.01, 0.0);
#if EXACT_DOUBLE
    c.law = MFAC_LAW_EXPONENTIAL;
    run_family(&c, PL_MIMO2_BOOK, &PAPER, 85, &RES);
    assert_int_equal(RES.div_n, 42);
    assert_int_equal(RES.div_k, 12);
    c = fam(MFACF_FORM_PFDL, MFAC_LAW_CONVENTIONAL);
    c.L = 2u;
    c.beta = R(1.5);
    run_family(&c, PL_TRACKER, &PAPER, 20, &RES);
    assert_int_equal(RES.div_n, 5);
    assert_int_equal(RES.div_k, 51);
    c = fam(MFACF_FORM_PFDL, MFAC_LAW_CONVENTIONAL);
    c.L = 2u;
    c.rho = R(2.0);
    c.lambda = R(0.1);
    run_family(&c, PL_TRACKER, &PAPER, 5, &RES);
    assert_int_equal(RES.div_n, 1);
    assert_int_equal(RES.div_k, 29);
    c = fam(MFACF_FORM_MIMO, MFAC_LAW_EXPONENTIAL);
    c.m = 2u;
    c.rho = R(2.0);
    c.lambda = R(0.1);
    run_family(&c, PL_MIMO2, &PAPER, 5, &RES);
    assert_int_equal(RES.div_n, 1);
    assert_int_equal(RES.div_k, 7);
#endif
}

/* Sample trajectory values of iteration 1 (6.11, tracker plant; 6.9, mimo2). */
static void test_sample_values(void **st)
{
    (void)st;
    /* pfdl L = 3 and ffdl (1, 2), eps = 1e-5, conventional */
    for (int form = 0; form < 2; ++form) {
        mfacf_config_t c = fam(form ? MFACF_FORM_FFDL : MFACF_FORM_PFDL, MFAC_LAW_CONVENTIONAL);
        if (form) { c.Ly = 1u; c.Lu = 2u; } else { c.L = 3u; }
        c.eps = R(1e-5);
        assert_int_equal(mfacf_configure(&F, &c), NAVCTL_OK);
        double y = 0.0;
        for (unsigned k = 1; k <= 300; ++k) {
            const real yr = (real)y, yd = (real)tracking_plant_yd_next(k);
            real u;
            assert_int_equal(mfacf_step(&F, &yr, &yd, &u), NAVCTL_OK);
            y = tracking_plant_step(&PAPER, k, y, (double)u);
            if (k + 1u == 50u && !form) { assert_close(y, 4.992349267098e-01, SAMPLE_REL, 1e-12); }
            if (k + 1u == 300u) {
                assert_close(y, form ? 3.628363750240e-01 : 3.628340252314e-01, SAMPLE_REL, 1e-12);
            }
        }
        real phi[MFACF_N_MAX];
        assert_int_equal(mfacf_phi(&F, phi, MFACF_N_MAX), 3);
        const double want[2][3] = { { 4.014110560943e-01, 1.332175149355e-03, 1.167223749598e-03 },
                                    { 2.611808210494e-03, 4.014090677813e-01, 1.329928538892e-03 } };
        for (int i = 0; i < 3; ++i) { assert_close(phi[i], want[form][i], SAMPLE_REL, 1e-12); }
    }
    /* mimo2, defaults, iteration 1 */
    for (int law = 0; law < 2; ++law) {
        mfacf_config_t c = fam(MFACF_FORM_MIMO, (mfac_law_t)law);
        c.m = 2u;
        assert_int_equal(mfacf_configure(&F, &c), NAVCTL_OK);
        mimo2_plant_t mp = { MIMO2_ADAPTED, { 0, 0, 0, 0 } };
        double y[2] = { 0.0, 0.0 };
        for (unsigned k = 1; k <= c.K; ++k) {
            double yd[2];
            mimo2_plant_yd_next(k, yd);
            real yr[2] = { (real)y[0], (real)y[1] }, ydr[2] = { (real)yd[0], (real)yd[1] }, u[2];
            assert_int_equal(mfacf_step(&F, yr, ydr, u), NAVCTL_OK);
            if (k == 2 && law == 0) {
                assert_close(u[0], 4.592859684181e-02, SAMPLE_REL, 1e-12);
                assert_close(u[1], 3.101694055136e-02, SAMPLE_REL, 1e-12);
            }
            double ud[2] = { (double)u[0], (double)u[1] };
            mimo2_plant_step(&mp, k, ud, y);
            if (k == 2) {
                assert_close(y[0], law ? 4.504366755294e-02 : 4.596707344305e-02, SAMPLE_REL, 1e-12);
                assert_close(y[1], law ? 3.343313847805e-02 : 3.411852576272e-02, SAMPLE_REL, 1e-12);
            }
            if (k == 500 && law == 0) {
                assert_close(y[0], 5.463341357535e-01, SAMPLE_REL, 1e-12);
                assert_close(y[1], 5.786100599016e-01, SAMPLE_REL, 1e-12);
            }
        }
    }
}

/* 6.9 boundedness: with the defaults (both laws, 100 iterations) max|y| = 0.940, max|u| = 0.845. */
static void test_mimo2_bounded(void **st)
{
    (void)st;
    for (int law = 0; law < 2; ++law) {
        mfacf_config_t c = fam(MFACF_FORM_MIMO, (mfac_law_t)law);
        c.m = 2u;
        assert_int_equal(mfacf_configure(&F, &c), NAVCTL_OK);
        double ymax = 0.0, umax = 0.0;
        for (int n = 1; n <= 100; ++n) {
            mimo2_plant_t mp = { MIMO2_ADAPTED, { 0, 0, 0, 0 } };
            double y[2] = { 0.0, 0.0 };
            for (unsigned k = 1; k <= c.K; ++k) {
                double yd[2];
                mimo2_plant_yd_next(k, yd);
                real yr[2] = { (real)y[0], (real)y[1] }, ydr[2] = { (real)yd[0], (real)yd[1] }, u[2];
                assert_int_equal(mfacf_step(&F, yr, ydr, u), NAVCTL_OK);
                double ud[2] = { (double)u[0], (double)u[1] };
                mimo2_plant_step(&mp, k, ud, y);
                for (int i = 0; i < 2; ++i) {
                    if (fabs(y[i]) > ymax) ymax = fabs(y[i]);
                    if (fabs(ud[i]) > umax) umax = fabs(ud[i]);
                }
            }
            real yl[2] = { (real)y[0], (real)y[1] };
            assert_int_equal(mfacf_end_iteration(&F, yl), NAVCTL_OK);
        }
        assert_true(ymax < 0.9405 && umax < 0.8455);
        assert_true(ymax > 0.9 && umax > 0.8);
    }
}

/* ------------------------------------------------------------------ validation (6.7) */

static void test_defaults(void **st)
{
    (void)st;
    for (int f = 0; f < 3; ++f) {
        mfacf_config_t c;
        mfacf_config_default(&c, (mfacf_form_t)f);
        assert_int_equal(c.form, f);
        assert_int_equal(c.law, MFAC_LAW_CONVENTIONAL);
        assert_true(c.eta == R(1.0) && c.rho == R(0.2) && c.lambda == R(1.0) && c.mu == R(2.0));
        assert_true(c.beta == R(0.4) && c.phi1 == R(0.4) && c.eps == R(0.01) && c.alpha == R(1.0));
        assert_int_equal(c.K, 500);
        assert_int_equal(c.L, 1);
        assert_int_equal(c.Ly, 0);
        assert_int_equal(c.Lu, 1);
        assert_int_equal(c.m, 1);
        assert_int_equal(c.rho_vec_n + c.phi_init_n + c.Phi1_n, 0);
        assert_false(c.phi_max_set);
        assert_true(c.q == R(0.0));
        assert_int_equal(mfacf_validate(&c), NAVCTL_OK);
    }
    /* the effective defaults: rho everywhere, phi1 at the control entry */
    mfacf_config_t c = fam(MFACF_FORM_FFDL, MFAC_LAW_CONVENTIONAL);
    c.Ly = 2u;
    c.Lu = 3u;
    assert_int_equal(mfacf_configure(&F, &c), NAVCTL_OK);
    real phi[MFACF_N_MAX];
    assert_int_equal(mfacf_phi(&F, phi, MFACF_N_MAX), 5);
    for (int i = 0; i < 5; ++i) {
        assert_true(phi[i] == (i == 2 ? R(0.4) : R(0.0)));
        assert_true(F.rho_v[i] == R(0.2));
    }
    assert_int_equal(mfacf_phi(&F, phi, 4), 0); /* too small */
    c = fam(MFACF_FORM_MIMO, MFAC_LAW_CONVENTIONAL);
    c.m = 3u;
    assert_int_equal(mfacf_configure(&F, &c), NAVCTL_OK);
    assert_int_equal(mfacf_channels(&F), 3);
    assert_int_equal(mfacf_phi(&F, phi, MFACF_N_MAX), 0);
    real P[16];
    assert_int_equal(mfacf_phi(&F, P, 16), 9);
    for (int i = 0; i < 9; ++i) { assert_true(P[i] == ((i % 4 == 0) ? R(0.4) : R(0.0))); }
}

typedef struct {
    const char *what;
    void (*set)(mfacf_config_t *c);
    mfacf_form_t form;
    navctl_status_t want;
} reject_t;

#define SETTER(name, body) static void name(mfacf_config_t *c) { body; }
SETTER(s_form, c->form = (mfacf_form_t)3)
SETTER(s_eta0, c->eta = R(0.0))
SETTER(s_rhonan, c->rho = NAN)
SETTER(s_lambda_neg, c->lambda = R(-1.0))
SETTER(s_mu_inf, c->mu = INFINITY)
SETTER(s_alpha_neg, c->alpha = R(-1e-30))
SETTER(s_beta_nan, c->beta = NAN)
SETTER(s_phi1_0, c->phi1 = R(0.0))
SETTER(s_eps_neg, c->eps = R(-1e-30))
SETTER(s_law, c->law = (mfac_law_t)2)
SETTER(s_ulim_neg, c->u_lim = R(-1.0))
SETTER(s_ulim_nan, c->u_lim = NAN)
SETTER(s_K1, c->K = 1u)
SETTER(s_Kcap, c->K = MFACF_K_CAPACITY + 1u)
SETTER(s_L0, c->L = 0u)
SETTER(s_L9, c->L = 9u)
SETTER(s_L2, c->L = 2u)
SETTER(s_Ly5, c->Ly = 5u)
SETTER(s_Ly1, c->Ly = 1u)
SETTER(s_Lu0, c->Lu = 0u)
SETTER(s_Lu5, c->Lu = 5u)
SETTER(s_Lu2, c->Lu = 2u)
SETTER(s_m0, c->m = 0u)
SETTER(s_m5, c->m = 5u)
SETTER(s_m2, c->m = 2u)
SETTER(s_rv_count, { c->rho_vec_n = 2u; c->rho_vec[0] = R(0.2); c->rho_vec[1] = R(0.2); })
SETTER(s_rv_neg, { c->L = 2u; c->rho_vec_n = 2u; c->rho_vec[0] = R(0.2); c->rho_vec[1] = R(-1e-30); })
SETTER(s_rv_nan, { c->L = 2u; c->rho_vec_n = 2u; c->rho_vec[0] = R(0.2); c->rho_vec[1] = NAN; })
SETTER(s_rv_inf, { c->L = 2u; c->rho_vec_n = 2u; c->rho_vec[0] = INFINITY; c->rho_vec[1] = R(0.1); })
SETTER(s_rv_ctl0, { c->L = 2u; c->rho_vec_n = 2u; c->rho_vec[0] = R(0.0); c->rho_vec[1] = R(0.2); })
SETTER(s_rv_ffdl_ctl0, { c->Ly = 1u; c->Lu = 1u; c->rho_vec_n = 2u; c->rho_vec[0] = R(0.2); c->rho_vec[1] = R(0.0); })
SETTER(s_rv_mimo, { c->rho_vec_n = 1u; c->rho_vec[0] = R(0.2); })
SETTER(s_pi_count, { c->L = 2u; c->phi_init_n = 1u; c->phi_init[0] = R(0.4); })
SETTER(s_pi_nan, { c->L = 2u; c->phi_init_n = 2u; c->phi_init[0] = R(0.4); c->phi_init[1] = NAN; })
SETTER(s_pi_ctl0, { c->L = 2u; c->phi_init_n = 2u; c->phi_init[0] = R(0.0); c->phi_init[1] = R(0.4); })
SETTER(s_pi_ffdl_ctl0, { c->Ly = 1u; c->Lu = 1u; c->phi_init_n = 2u; c->phi_init[0] = R(0.4); c->phi_init[1] = R(0.0); })
SETTER(s_pi_mimo, { c->phi_init_n = 1u; c->phi_init[0] = R(0.4); })
SETTER(s_P_count, { c->m = 2u; c->Phi1_n = 3u; })
SETTER(s_P_nan, { c->m = 2u; c->Phi1_n = 4u; c->Phi1[0] = R(0.4); c->Phi1[1] = NAN; c->Phi1[3] = R(0.4); })
SETTER(s_P_diag0, { c->m = 2u; c->Phi1_n = 4u; c->Phi1[0] = R(0.4); c->Phi1[1] = R(0.1); c->Phi1[3] = R(0.0); })
SETTER(s_P_siso, { c->Phi1_n = 1u; c->Phi1[0] = R(0.4); })
SETTER(s_pm_nan, { c->phi_max_set = true; c->phi_max = NAN; })
SETTER(s_pm_inf, { c->phi_max_set = true; c->phi_max = INFINITY; })
SETTER(s_pm_eps, { c->phi_max_set = true; c->phi_max = c->eps; })
SETTER(s_pm_siso, { c->phi_max_set = true; c->phi_max = R(1.0); })
SETTER(s_q_neg, c->q = R(-1e-30))
SETTER(s_q_big, c->q = NEXT_UP(R(0.25)))
SETTER(s_q_nan, c->q = NAN)
SETTER(s_q_inf, c->q = INFINITY)

static void test_rejections(void **st)
{
    (void)st;
    const mfacf_form_t P = MFACF_FORM_PFDL, FF = MFACF_FORM_FFDL, M = MFACF_FORM_MIMO;
    const reject_t cases[] = {
        { "form", s_form, P, NAVCTL_E_P_FORM }, { "eta", s_eta0, P, NAVCTL_E_P_ETA },
        { "rho", s_rhonan, FF, NAVCTL_E_P_RHO }, { "lambda", s_lambda_neg, M, NAVCTL_E_P_LAMBDA },
        { "mu", s_mu_inf, P, NAVCTL_E_P_MU }, { "alpha", s_alpha_neg, FF, NAVCTL_E_P_ALPHA },
        { "beta", s_beta_nan, M, NAVCTL_E_P_BETA }, { "phi1", s_phi1_0, P, NAVCTL_E_P_PHI1 },
        { "eps", s_eps_neg, M, NAVCTL_E_P_EPS }, { "law", s_law, FF, NAVCTL_E_P_LAW },
        { "u_lim < 0", s_ulim_neg, P, NAVCTL_E_P_U_LIM }, { "u_lim NaN", s_ulim_nan, M, NAVCTL_E_P_U_LIM },
        { "K 1", s_K1, P, NAVCTL_E_P_K }, { "K cap", s_Kcap, M, NAVCTL_E_P_K },
        { "L 0", s_L0, P, NAVCTL_E_P_L }, { "L 9", s_L9, P, NAVCTL_E_P_L },
        { "L with ffdl", s_L2, FF, NAVCTL_E_P_L }, { "L with mimo", s_L2, M, NAVCTL_E_P_L },
        { "Ly 5", s_Ly5, FF, NAVCTL_E_P_LY }, { "Ly with pfdl", s_Ly1, P, NAVCTL_E_P_LY },
        { "Ly with mimo", s_Ly1, M, NAVCTL_E_P_LY }, { "Lu 0", s_Lu0, FF, NAVCTL_E_P_LU },
        { "Lu 5", s_Lu5, FF, NAVCTL_E_P_LU }, { "Lu with pfdl", s_Lu2, P, NAVCTL_E_P_LU },
        { "Lu with mimo", s_Lu2, M, NAVCTL_E_P_LU }, { "m 0", s_m0, M, NAVCTL_E_P_M },
        { "m 5", s_m5, M, NAVCTL_E_P_M }, { "m with pfdl", s_m2, P, NAVCTL_E_P_M },
        { "m with ffdl", s_m2, FF, NAVCTL_E_P_M },
        { "rho_vec count", s_rv_count, P, NAVCTL_E_P_RHO_VEC }, { "rho_vec < 0", s_rv_neg, P, NAVCTL_E_P_RHO_VEC },
        { "rho_vec NaN", s_rv_nan, P, NAVCTL_E_P_RHO_VEC }, { "rho_vec Inf", s_rv_inf, P, NAVCTL_E_P_RHO_VEC },
        { "rho_vec control 0", s_rv_ctl0, P, NAVCTL_E_P_RHO_VEC },
        { "rho_vec ffdl control 0", s_rv_ffdl_ctl0, FF, NAVCTL_E_P_RHO_VEC },
        { "rho_vec with mimo", s_rv_mimo, M, NAVCTL_E_P_RHO_VEC },
        { "phi_init count", s_pi_count, P, NAVCTL_E_P_PHI_INIT }, { "phi_init NaN", s_pi_nan, P, NAVCTL_E_P_PHI_INIT },
        { "phi_init control 0", s_pi_ctl0, P, NAVCTL_E_P_PHI_INIT },
        { "phi_init ffdl control 0", s_pi_ffdl_ctl0, FF, NAVCTL_E_P_PHI_INIT },
        { "phi_init with mimo", s_pi_mimo, M, NAVCTL_E_P_PHI_INIT },
        { "Phi1 count", s_P_count, M, NAVCTL_E_P_PHI1_MATRIX }, { "Phi1 NaN", s_P_nan, M, NAVCTL_E_P_PHI1_MATRIX },
        { "Phi1 diagonal 0", s_P_diag0, M, NAVCTL_E_P_PHI1_MATRIX },
        { "Phi1 with pfdl", s_P_siso, P, NAVCTL_E_P_PHI1_MATRIX }, { "Phi1 with ffdl", s_P_siso, FF, NAVCTL_E_P_PHI1_MATRIX },
        { "phi_max NaN", s_pm_nan, M, NAVCTL_E_P_PHI_MAX }, { "phi_max Inf", s_pm_inf, M, NAVCTL_E_P_PHI_MAX },
        { "phi_max = eps", s_pm_eps, M, NAVCTL_E_P_PHI_MAX },
        { "phi_max with pfdl", s_pm_siso, P, NAVCTL_E_P_PHI_MAX }, { "phi_max with ffdl", s_pm_siso, FF, NAVCTL_E_P_PHI_MAX },
        { "q < 0", s_q_neg, P, NAVCTL_E_P_Q }, { "q > 0.25", s_q_big, M, NAVCTL_E_P_Q },
        { "q NaN", s_q_nan, FF, NAVCTL_E_P_Q }, { "q Inf", s_q_inf, P, NAVCTL_E_P_Q },
    };
    mfacf_config_t ok = fam(MFACF_FORM_PFDL, MFAC_LAW_CONVENTIONAL);
    assert_int_equal(mfacf_configure(&F, &ok), NAVCTL_OK);
    real y = R(0.0), yd = R(0.5), u;
    assert_int_equal(mfacf_step(&F, &y, &yd, &u), NAVCTL_OK);
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        mfacf_config_t c = fam(cases[i].form, MFAC_LAW_CONVENTIONAL);
        cases[i].set(&c);
        const navctl_status_t s = mfacf_validate(&c);
        if (s != cases[i].want) {
            print_error("%s: got %d (%s), want %d\n", cases[i].what, s, mfacf_status_str(s), cases[i].want);
            fail();
        }
        /* configure refuses it and leaves the controller as it was */
        memcpy(&SNAP, &F, sizeof F);
        assert_int_equal(mfacf_configure(&F, &c), cases[i].want);
        assert_memory_equal(&SNAP, &F, sizeof F);
        /* the message names the parameter */
        const char *name = mfacf_status_param(s);
        assert_non_null(name);
        assert_non_null(strstr(mfacf_status_str(s), name));
    }
    assert_int_equal(mfacf_validate(NULL), NAVCTL_E_NULL);
    assert_int_equal(mfacf_configure(NULL, &ok), NAVCTL_E_NULL);
}

static void test_accepted_edges(void **st)
{
    (void)st;
    mfacf_config_t c = fam(MFACF_FORM_PFDL, MFAC_LAW_CONVENTIONAL);
    c.L = 8u;
    c.rho_vec_n = 8u;
    c.phi_init_n = 8u;
    for (int i = 0; i < 8; ++i) {
        c.rho_vec[i] = (i == 0) ? R(0.2) : R(0.0);  /* zero off the control entry: valid */
        c.phi_init[i] = (i == 0) ? R(-0.4) : R(1e30);  /* negative control entry: valid */
    }
    c.q = R(0.25);
    assert_int_equal(mfacf_validate(&c), NAVCTL_OK);
    c = fam(MFACF_FORM_FFDL, MFAC_LAW_EXPONENTIAL);
    c.Ly = 4u;
    c.Lu = 4u;
    c.K = MFACF_K_CAPACITY;
    assert_int_equal(mfacf_validate(&c), NAVCTL_OK);
    c.Ly = 0u;
    c.Lu = 1u;
    c.K = 2u;
    assert_int_equal(mfacf_validate(&c), NAVCTL_OK);
    c = fam(MFACF_FORM_MIMO, MFAC_LAW_CONVENTIONAL);
    c.m = 4u;
    c.Phi1_n = 16u;
    for (int i = 0; i < 16; ++i) { c.Phi1[i] = (i % 5 == 0) ? R(-0.3) : R(0.0); }
    c.phi_max_set = true;
    c.phi_max = NEXT_UP(c.eps); /* just above eps: valid */
    assert_int_equal(mfacf_validate(&c), NAVCTL_OK);
}

/* ------------------------------------------------------------------ steps, errors, resets */

static void test_errors_leave_state_unchanged(void **st)
{
    (void)st;
    for (int f = 0; f < 3; ++f) {
        mfacf_config_t c = fam((mfacf_form_t)f, MFAC_LAW_EXPONENTIAL);
        if (f == 0) { c.L = 3u; }
        if (f == 1) { c.Ly = 2u; c.Lu = 2u; }
        if (f == 2) { c.m = 2u; }
        c.K = 4u;
        assert_int_equal(mfacf_configure(&F, &c), NAVCTL_OK);
        real y[2] = { R(0.1), R(0.2) }, yd[2] = { R(0.5), R(0.4) }, u[2] = { R(9.0), R(9.0) };
        assert_int_equal(mfacf_end_iteration(&F, y), NAVCTL_E_STATE); /* before K steps */
        assert_int_equal(mfacf_saturate(&F, R(1.0), u), NAVCTL_E_STATE); /* no step yet */
        assert_int_equal(mfacf_step(&F, y, yd, u), NAVCTL_OK);
        assert_int_equal(mfacf_step(&F, y, yd, u), NAVCTL_OK);
        const real u0 = u[0];
        memcpy(&SNAP, &F, sizeof F);
        real bad[2] = { NAN, R(0.0) };
        u[0] = R(7.0);
        assert_int_equal(mfacf_step(&F, bad, yd, u), NAVCTL_E_NONFINITE);
        assert_bits(u[0], u0);
        assert_memory_equal(&SNAP, &F, sizeof F);
        bad[0] = R(0.0);
        bad[1] = INFINITY;
        assert_int_equal(mfacf_step(&F, y, bad, u), f == 2 ? NAVCTL_E_NONFINITE : NAVCTL_OK);
        if (f == 2) { assert_memory_equal(&SNAP, &F, sizeof F); }
        memcpy(&SNAP, &F, sizeof F);
        /* yd - y overflows: ub and u would be non-finite; the error returns the last u */
        const real ulast = F.u_last[0];
        real hy[2] = { REAL_MAX_VALUE, REAL_MAX_VALUE }, hyd[2] = { -REAL_MAX_VALUE, -REAL_MAX_VALUE };
        u[0] = R(5.0);
        assert_int_equal(mfacf_step(&F, hy, hyd, u), NAVCTL_E_NUMERIC);
        assert_memory_equal(&SNAP, &F, sizeof F);
        assert_bits(u[0], ulast);
        assert_int_equal(mfacf_step(NULL, y, yd, u), NAVCTL_E_NULL);
        assert_int_equal(mfacf_step(&F, NULL, yd, u), NAVCTL_E_NULL);
        assert_int_equal(mfacf_step(&F, y, NULL, u), NAVCTL_E_NULL);
        assert_int_equal(mfacf_step(&F, y, yd, NULL), NAVCTL_E_NULL);
        assert_int_equal(mfacf_saturate(&F, R(0.0), u), NAVCTL_E_RANGE);
        assert_int_equal(mfacf_saturate(&F, NAN, u), NAVCTL_E_RANGE);
        assert_int_equal(mfacf_end_iteration(NULL, y), NAVCTL_E_NULL);
        assert_int_equal(mfacf_end_iteration(&F, NULL), NAVCTL_E_NULL);
    }
    mfacf_t *none = &F2;
    memset(none, 0, sizeof *none);
    real y = R(0.0), u = R(3.0);
    assert_int_equal(mfacf_step(none, &y, &y, &u), NAVCTL_E_STATE);
    assert_true(u == R(0.0));
    assert_int_equal(mfacf_reset(none), NAVCTL_E_STATE);
    assert_int_equal(mfacf_reset(NULL), NAVCTL_E_NULL);
    assert_int_equal(mfacf_iterations_done(none), 0);
    assert_int_equal(mfacf_channels(NULL), 0);
    real m, x;
    assert_int_equal(mfacf_last_metrics(none, &m, &x), NAVCTL_E_STATE);
}

/* Past K, end_iteration with NaN, and an overflowing final error. */
static void test_call_order_and_end_errors(void **st)
{
    (void)st;
    mfacf_config_t c = fam(MFACF_FORM_MIMO, MFAC_LAW_CONVENTIONAL);
    c.m = 2u;
    c.K = 3u;
    assert_int_equal(mfacf_configure(&F, &c), NAVCTL_OK);
    real y[2] = { R(0.0), R(0.0) }, yd[2] = { R(0.5), R(0.5) }, u[2];
    for (int k = 0; k < 3; ++k) { assert_int_equal(mfacf_step(&F, y, yd, u), NAVCTL_OK); }
    memcpy(&SNAP, &F, sizeof F);
    assert_int_equal(mfacf_step(&F, y, yd, u), NAVCTL_E_STATE);
    real bad[2] = { R(0.0), NAN };
    assert_int_equal(mfacf_end_iteration(&F, bad), NAVCTL_E_NONFINITE);
    assert_memory_equal(&SNAP, &F, sizeof F);
    real m, x;
    assert_int_equal(mfacf_last_metrics(&F, &m, &x), NAVCTL_E_STATE);
    assert_int_equal(mfacf_last_channel_mse(&F, 0u, &m), NAVCTL_E_STATE);
    assert_int_equal(mfacf_end_iteration(&F, y), NAVCTL_OK);
    assert_int_equal(mfacf_iterations_done(&F), 1);
    assert_int_equal(mfacf_last_channel_mse(&F, 2u, &m), NAVCTL_E_RANGE);
    assert_int_equal(mfacf_last_channel_mse(&F, 1u, NULL), NAVCTL_E_NULL);
}

/* The reset is tested only for k >= 3 and applied after ub[k]: with phi_init_1 < 0 (pfdl) every
 * step k >= 3 resets; with phi_max below the diagonal (mimo) likewise; the whole vector or matrix
 * returns to its initial value. */
static void test_resets(void **st)
{
    (void)st;
    mfacf_config_t c = fam(MFACF_FORM_PFDL, MFAC_LAW_CONVENTIONAL);
    c.L = 3u;
    c.K = 20u;
    c.phi_init_n = 3u;
    c.phi_init[0] = R(-0.4);
    c.phi_init[1] = R(0.05);
    c.phi_init[2] = R(-0.02);
    c.eps = R(0.0);
    assert_int_equal(mfacf_configure(&F, &c), NAVCTL_OK);
    for (unsigned k = 1; k <= c.K; ++k) {
        real y = R(0.01) * (real)k, yd = R(0.5), u;
        assert_int_equal(mfacf_step(&F, &y, &yd, &u), NAVCTL_OK);
        real phi[8];
        assert_int_equal(mfacf_phi(&F, phi, 8), 3);
        if (k >= 3) { assert_memory_equal(phi, c.phi_init, 3 * sizeof(real)); }
        assert_int_equal(F.resets, k >= 3 ? k - 2u : 0u);
    }
    real yl = R(0.0);
    assert_int_equal(mfacf_end_iteration(&F, &yl), NAVCTL_OK);
    assert_int_equal(mfacf_last_resets(&F), c.K - 2u);

    c = fam(MFACF_FORM_MIMO, MFAC_LAW_EXPONENTIAL);
    c.m = 2u;
    c.K = 10u;
    c.eps = R(0.0);
    c.Phi1_n = 4u;
    c.Phi1[0] = R(0.5);
    c.Phi1[1] = R(0.1);
    c.Phi1[2] = R(-0.1);
    c.Phi1[3] = R(0.6);
    c.phi_max_set = true;
    c.phi_max = R(0.3); /* below the diagonal: every k >= 3 resets */
    assert_int_equal(mfacf_configure(&F, &c), NAVCTL_OK);
    for (unsigned k = 1; k <= c.K; ++k) {
        real y[2] = { R(0.02) * (real)k, R(-0.01) * (real)(k * k) }, yd[2] = { R(0.5), R(0.3) }, u[2];
        assert_int_equal(mfacf_step(&F, y, yd, u), NAVCTL_OK);
        real P[16];
        assert_int_equal(mfacf_phi(&F, P, 16), 4);
        if (k >= 3) { assert_memory_equal(P, c.Phi1, 4 * sizeof(real)); }
        assert_int_equal(F.resets, k >= 3 ? k - 2u : 0u);
    }
    /* no bound, eps = 0, moving inputs: no reset, and Phi moves off Phi1 */
    c.phi_max_set = false;
    assert_int_equal(mfacf_configure(&F, &c), NAVCTL_OK);
    for (unsigned k = 1; k <= c.K; ++k) {
        real y[2] = { R(0.02) * (real)k, R(-0.01) * (real)(k * k) }, yd[2] = { R(0.5), R(0.3) }, u[2];
        assert_int_equal(mfacf_step(&F, y, yd, u), NAVCTL_OK);
    }
    assert_int_equal(F.resets, 0u);
    assert_true(memcmp(F.phi, c.Phi1, 4 * sizeof(real)) != 0);
}

/* mfacf_reset forgets the memory: the run after it equals a fresh run, bit for bit. */
static void test_reset_forgets_memory(void **st)
{
    (void)st;
    mfacf_config_t c = fam(MFACF_FORM_FFDL, MFAC_LAW_CONVENTIONAL);
    c.Ly = 1u;
    c.Lu = 2u;
    c.q = R(0.05);
    run_family(&c, PL_TRACKER, &PAPER, 3, &RES);
    const real first = RES.mse[0];
    real y = R(0.0), yd = R(0.5), u;
    assert_int_equal(mfacf_step(&F, &y, &yd, &u), NAVCTL_OK);
    assert_int_equal(mfacf_reset(&F), NAVCTL_OK);
    assert_int_equal(mfacf_iterations_done(&F), 0);
    memcpy(&F2, &F, sizeof F);
    assert_int_equal(mfacf_configure(&F, &c), NAVCTL_OK);
    assert_memory_equal(&F2, &F, sizeof F);
    run_family(&c, PL_TRACKER, &PAPER, 1, &RES);
    assert_bits(RES.mse[0], first);
}

/* ------------------------------------------------------------------ Q-filter (6.6) */

/* Runs one iteration of K steps with uf = 0 (n = 1), then writes the given feedforward into the
 * ended iteration's uf and ends it. */
static void end_with_feedforward(mfacf_t *t, const mfacf_config_t *c, const real *uf)
{
    assert_int_equal(mfacf_configure(t, c), NAVCTL_OK);
    const uint32_t m = mfacf_channels(t);
    real y[4] = { 0 }, yd[4] = { 0 }, u[4];
    for (unsigned k = 1; k <= c->K; ++k) { assert_int_equal(mfacf_step(t, y, yd, u), NAVCTL_OK); }
    for (unsigned k = 1; k <= c->K; ++k) {
        for (uint32_t i = 0; i < m; ++i) { t->uf[k * m + i] = uf[k * m + i]; }
    }
    assert_int_equal(mfacf_end_iteration(t, y), NAVCTL_OK);
}

static void test_qfilter_ends_and_gain(void **st)
{
    (void)st;
    mfacf_config_t c = fam(MFACF_FORM_MIMO, MFAC_LAW_CONVENTIONAL);
    c.m = 2u;
    c.K = 6u;
    c.q = R(0.25);
    real uf[16] = { 0 };
    /* channel 0: a constant; channel 1: the highest frequency (+1, -1, ...) */
    for (unsigned k = 1; k <= 6; ++k) {
        uf[k * 2] = R(1.0);
        uf[k * 2 + 1] = (k % 2) ? R(1.0) : R(-1.0);
    }
    end_with_feedforward(&F, &c, uf);
    for (unsigned k = 1; k <= 6; ++k) {
        assert_true(F.uf_prev[k * 2] == R(1.0)); /* a constant passes, ends included */
        /* gain 1 - 4q = 0 at w = pi inside; the replicated ends keep half */
        const real want = (k == 1) ? R(0.5) : (k == 6 ? R(-0.5) : R(0.0));
        assert_true(F.uf_prev[k * 2 + 1] == want);
    }
    /* general values: the formula, ends replicated, from the unfiltered uf */
    c.q = R(0.1);
    c.K = 5u;
    const real v[6] = { R(0.0), R(0.3), R(-1.7), R(2.25), R(0.125), R(-0.6) };
    for (unsigned k = 1; k <= 5; ++k) { uf[k * 2] = v[k]; uf[k * 2 + 1] = -v[k]; }
    end_with_feedforward(&F, &c, uf);
    const real q = R(0.1), c1 = R(1.0) - R(2.0) * q;
    for (unsigned k = 1; k <= 5; ++k) {
        const real l = v[k >= 2 ? k - 1 : 1], mid = v[k], r = v[k <= 4 ? k + 1 : 5];
        const real want = ((q * l) + (c1 * mid)) + (q * r);
        assert_bits(F.uf_prev[k * 2], want);
        const real want1 = ((q * -l) + (c1 * -mid)) + (q * -r);
        assert_bits(F.uf_prev[k * 2 + 1], want1);
    }
    /* q = 0: a copy, no arithmetic (-0 stays -0) */
    c.q = R(0.0);
    uf[2] = -R(0.0);
    end_with_feedforward(&F, &c, uf);
    for (unsigned k = 1; k <= 5; ++k) { assert_bits(F.uf_prev[k * 2], uf[k * 2]); }
    /* the filter acts on the stored feedforward only: the next iteration applies
     * uf[k] = (Q uf)[k] + beta*e_prev[k+1] (e not filtered) */
    c = fam(MFACF_FORM_PFDL, MFAC_LAW_CONVENTIONAL);
    c.q = R(0.2);
    c.K = 8u;
    assert_int_equal(mfacf_configure(&F, &c), NAVCTL_OK);
    real e_k1[10];
    for (unsigned k = 1; k <= c.K; ++k) {
        real y = R(0.05) * (real)k, yd = R(0.3), u;
        assert_int_equal(mfacf_step(&F, &y, &yd, &u), NAVCTL_OK);
    }
    real yl = R(0.1);
    assert_int_equal(mfacf_end_iteration(&F, &yl), NAVCTL_OK);
    memcpy(e_k1, F.e_prev, sizeof e_k1);
    real fprev[10];
    memcpy(fprev, F.uf_prev, sizeof fprev);
    for (unsigned k = 1; k <= c.K; ++k) {
        real y = R(0.0), yd = R(0.0), u;
        assert_int_equal(mfacf_step(&F, &y, &yd, &u), NAVCTL_OK);
        assert_bits(F.uf[k], fprev[k] + c.beta * e_k1[k + 1]);
    }
    /* iteration 2's feedforward is not zero, and filtering it gives what the formula gives */
    real uf2[10];
    memcpy(uf2, F.uf, sizeof uf2);
    assert_int_equal(mfacf_end_iteration(&F, &yl), NAVCTL_OK);
    for (unsigned k = 1; k <= c.K; ++k) {
        const real l = uf2[k >= 2 ? k - 1 : 1], r = uf2[k <= c.K - 1 ? k + 1 : c.K];
        const real cc = R(1.0) - R(2.0) * c.q;
        assert_bits(F.uf_prev[k], ((c.q * l) + (cc * uf2[k])) + (c.q * r));
    }
}

/* A filtered value that rounds past the largest real is refused with the state unchanged. */
static void test_qfilter_overflow(void **st)
{
    (void)st;
    mfacf_config_t c = fam(MFACF_FORM_PFDL, MFAC_LAW_CONVENTIONAL);
    c.K = 3u;
    int refused = 0;
    const real qs[4] = { R(0.1), R(0.05), R(0.2), R(0.15) };
    for (int j = 0; j < 4; ++j) {
        c.q = qs[j];
        assert_int_equal(mfacf_configure(&F, &c), NAVCTL_OK);
        real y = R(0.0), u;
        for (unsigned k = 1; k <= 3; ++k) { assert_int_equal(mfacf_step(&F, &y, &y, &u), NAVCTL_OK); }
        for (unsigned k = 1; k <= 3; ++k) { F.uf[k] = (real)REAL_MAX_VALUE; }
        const real cc = R(1.0) - R(2.0) * c.q;
        const real M = (real)REAL_MAX_VALUE;
        volatile real want = ((c.q * M) + (cc * M)) + (c.q * M);
        memcpy(&SNAP, &F, sizeof F);
        const navctl_status_t s = mfacf_end_iteration(&F, &y);
        if (isfinite(want)) {
            assert_int_equal(s, NAVCTL_OK);
        } else {
            assert_int_equal(s, NAVCTL_E_NUMERIC);
            assert_memory_equal(&SNAP, &F, sizeof F);
            refused++;
        }
    }
    (void)refused; /* which q rounds past depends on the real type */
}

/* ------------------------------------------------------------------ metrics (6.10) */

static void test_mimo_metrics(void **st)
{
    (void)st;
    mfacf_config_t c = fam(MFACF_FORM_MIMO, MFAC_LAW_CONVENTIONAL);
    c.m = 2u;
    run_family(&c, PL_MIMO2, &PAPER, 2, &RES);
    const uint32_t K = c.K;
    real sum = R(0.0), s0 = R(0.0), s1 = R(0.0), mx = R(0.0);
    for (uint32_t k = 2; k <= K + 1; ++k) {
        for (uint32_t i = 0; i < 2; ++i) {
            const real e = F.e_prev[k * 2 + i];
            sum = sum + e * e;
            if (fabs((double)e) > (double)mx) mx = (real)fabs((double)e);
        }
        s0 = s0 + F.e_prev[k * 2] * F.e_prev[k * 2];
        s1 = s1 + F.e_prev[k * 2 + 1] * F.e_prev[k * 2 + 1];
    }
    real mse, mxe, m0, m1;
    assert_int_equal(mfacf_last_metrics(&F, &mse, &mxe), NAVCTL_OK);
    assert_bits(mse, sum / (real)(2u * K));
    assert_bits(mxe, mx);
    assert_bits(RES.mse[1], mse);
    assert_int_equal(mfacf_last_channel_mse(&F, 0u, &m0), NAVCTL_OK);
    assert_int_equal(mfacf_last_channel_mse(&F, 1u, &m1), NAVCTL_OK);
    assert_bits(m0, s0 / (real)K);
    assert_bits(m1, s1 / (real)K);
    assert_close(mse, (m0 + m1) / 2.0, 1e-5, 0.0);
}

/* ------------------------------------------------------------------ reference from the SPEC text */

/* A direct transcription of SPEC 6.3-6.6 (one iteration loop, arrays indexed as the SPEC
 * writes them, nothing shared with mfacf), used on structures and sizes the golden values do
 * not cover: pfdl L = 8, ffdl (4, 4) and (2, 3), mimo m = 3 and 4, with the Q-filter. */
typedef struct {
    mfacf_config_t c;
    uint32_t m, np, ly, lu;
    real rho_v[8], phi0[16];
    real phi[16];
    real yd1[4];
    real ub[4][600], y[4][600], uf[4][600], e[4][600], ufp[4][600], ep[4][600];
    uint32_t n;
} ref_t;
static ref_t REF;

static real ref_den(const mfacf_config_t *c, real base, const real *v, uint32_t n)
{
    real sq = v[0] * v[0];
    for (uint32_t i = 1; i < n; ++i) sq = sq + v[i] * v[i];
    if (c->law == MFAC_LAW_CONVENTIONAL) return base + c->alpha * sq;
    const real nrm = (n == 1) ? NV_FABS(v[0]) : NV_SQRT(sq);
    return base + c->alpha * NV_EXP(-NV_ATAN(NAVCTL_PI * nrm));
}

static real du_(const ref_t *r, uint32_t i, long j) { return j >= 1 ? r->ub[i][j] - r->ub[i][j - 1] : R(0.0); }
static real dy_(const ref_t *r, uint32_t i, long j) { return j >= 1 ? r->y[i][j] - r->y[i][j - 1] : R(0.0); }

/* step k of the reference: y_k and yd_{k+1} in (y[k] stored), u out */
static void ref_step(ref_t *r, uint32_t k, const real *yk, const real *ydk1, real *u)
{
    const mfacf_config_t *c = &r->c;
    const uint32_t m = r->m;
    for (uint32_t i = 0; i < m; ++i) r->y[i][k] = yk[i];
    if (k == 1) { for (uint32_t i = 0; i < 4; ++i) { r->y[i][0] = R(0.0); r->ub[i][0] = R(0.0); } }
    for (uint32_t i = 0; i < m; ++i) {
        r->e[i][k] = (k >= 2) ? r->yd1[i] - yk[i] : R(0.0); /* e[k] = yd[k] - y[k] */
        r->yd1[i] = ydk1[i];
    }
    real P[16];
    bool reset = false;
    if (c->form != MFACF_FORM_MIMO) {
        const uint32_t ly = r->ly, lu = r->lu, n = r->np, cc = ly;
        real dH[8];
        if (k == 1) {
            for (uint32_t i = 0; i < n; ++i) P[i] = r->phi0[i];
        } else {
            for (uint32_t i = 1; i <= ly; ++i) dH[i - 1] = dy_(r, 0, (long)k - (long)i);
            for (uint32_t j = 1; j <= lu; ++j) dH[ly + j - 1] = du_(r, 0, (long)k - (long)j);
            real dot = r->phi[0] * dH[0];
            for (uint32_t i = 1; i < n; ++i) dot = dot + r->phi[i] * dH[i];
            const real rr = (r->y[0][k] - r->y[0][k - 1]) - dot;
            const real De = ref_den(c, c->mu, dH, n);
            for (uint32_t i = 0; i < n; ++i) P[i] = r->phi[i] + ((c->eta * dH[i]) / De) * rr;
            real sq = dH[0] * dH[0];
            for (uint32_t i = 1; i < n; ++i) sq = sq + dH[i] * dH[i];
            const real nrm = (n == 1) ? NV_FABS(dH[0]) : NV_SQRT(sq);
            reset = k >= 3 && (P[cc] <= c->eps || nrm <= c->eps);
        }
        r->uf[0][k] = (r->n == 1) ? R(0.0) : r->ufp[0][k] + c->beta * r->ep[0][k + 1];
        if (k == 1) {
            r->ub[0][1] = R(0.0);
        } else {
            const real pc = P[cc];
            const real Dc = ref_den(c, c->lambda, &pc, 1);
            real t = r->ub[0][k - 1] + ((r->rho_v[cc] * pc) / Dc) * (ydk1[0] - r->y[0][k]);
            if (n >= 2) {
                real S = R(0.0);
                int first = 1;
                for (uint32_t i = 1; i <= ly; ++i) {
                    const real term = (r->rho_v[i - 1] * P[i - 1]) * dy_(r, 0, (long)k - (long)i + 1);
                    S = first ? term : S + term;
                    first = 0;
                }
                for (uint32_t i = ly + 2; i <= n; ++i) {
                    const real term = (r->rho_v[i - 1] * P[i - 1]) * du_(r, 0, (long)k + (long)ly - (long)i + 1);
                    S = first ? term : S + term;
                    first = 0;
                }
                t = t - (pc * S) / Dc;
            }
            r->ub[0][k] = t;
        }
        if (reset) for (uint32_t i = 0; i < n; ++i) P[i] = r->phi0[i];
        for (uint32_t i = 0; i < n; ++i) r->phi[i] = P[i];
    } else {
        if (k == 1) {
            for (uint32_t i = 0; i < m * m; ++i) P[i] = r->phi0[i];
        } else {
            real du[4], rr[4], w[4];
            for (uint32_t j = 0; j < m; ++j) du[j] = r->ub[j][k - 1] - (k >= 2 ? r->ub[j][k - 2] : R(0.0));
            const real De = ref_den(c, c->mu, du, m);
            for (uint32_t i = 0; i < m; ++i) {
                real dot = r->phi[i * m] * du[0];
                for (uint32_t j = 1; j < m; ++j) dot = dot + r->phi[i * m + j] * du[j];
                rr[i] = (r->y[i][k] - r->y[i][k - 1]) - dot;
            }
            for (uint32_t j = 0; j < m; ++j) w[j] = (c->eta * du[j]) / De;
            for (uint32_t i = 0; i < m; ++i)
                for (uint32_t j = 0; j < m; ++j) P[i * m + j] = r->phi[i * m + j] + w[j] * rr[i];
            real sq = du[0] * du[0];
            for (uint32_t j = 1; j < m; ++j) sq = sq + du[j] * du[j];
            const real nrm = (m == 1) ? NV_FABS(du[0]) : NV_SQRT(sq);
            bool d = false;
            for (uint32_t i = 0; i < m; ++i) {
                if (P[i * m + i] <= c->eps || (c->phi_max_set && P[i * m + i] > c->phi_max)) d = true;
            }
            reset = k >= 3 && (d || nrm <= c->eps);
        }
        for (uint32_t i = 0; i < m; ++i)
            r->uf[i][k] = (r->n == 1) ? R(0.0) : r->ufp[i][k] + c->beta * r->ep[i][k + 1];
        if (k == 1) {
            for (uint32_t j = 0; j < m; ++j) r->ub[j][1] = R(0.0);
        } else {
            const real Dc = ref_den(c, c->lambda, P, m * m);
            for (uint32_t j = 0; j < m; ++j) {
                real S = ((c->rho * P[j]) / Dc) * (ydk1[0] - r->y[0][k]);
                for (uint32_t i = 1; i < m; ++i) S = S + ((c->rho * P[i * m + j]) / Dc) * (ydk1[i] - r->y[i][k]);
                r->ub[j][k] = r->ub[j][k - 1] + S;
            }
        }
        if (reset) for (uint32_t i = 0; i < m * m; ++i) P[i] = r->phi0[i];
        for (uint32_t i = 0; i < m * m; ++i) r->phi[i] = P[i];
    }
    for (uint32_t i = 0; i < m; ++i) u[i] = r->uf[i][k] + r->ub[i][k];
}

static void ref_end(ref_t *r, const real *yK1, const real *ydK1)
{
    const uint32_t K = r->c.K;
    for (uint32_t i = 0; i < r->m; ++i) {
        r->e[i][K + 1] = ydK1[i] - yK1[i];
        for (uint32_t k = 1; k <= K; ++k) {
            if (r->c.q == R(0.0)) {
                r->ufp[i][k] = r->uf[i][k];
            } else {
                const real q = r->c.q, c1 = R(1.0) - R(2.0) * q;
                const real l = (k >= 2) ? r->uf[i][k - 1] : r->uf[i][1];
                const real rr = (k <= K - 1) ? r->uf[i][k + 1] : r->uf[i][K];
                r->ufp[i][k] = ((q * l) + (c1 * r->uf[i][k])) + (q * rr);
            }
        }
        for (uint32_t k = 0; k <= K + 1; ++k) r->ep[i][k] = r->e[i][k];
    }
    r->n += 1;
}

static void compare_with_reference(const mfacf_config_t *c, int iters)
{
    memset(&REF, 0, sizeof REF);
    REF.c = *c;
    REF.n = 1;
    assert_int_equal(mfacf_configure(&F, c), NAVCTL_OK);
    REF.m = F.m;
    REF.np = F.np;
    REF.ly = F.ly;
    REF.lu = F.lu;
    /* the effective vectors as SPEC 6.7 defines them, written here independently */
    if (c->form == MFACF_FORM_MIMO) {
        for (uint32_t i = 0; i < c->m; ++i) REF.phi0[i * c->m + i] = c->phi1;
        if (c->Phi1_n) for (uint32_t i = 0; i < c->m * c->m; ++i) REF.phi0[i] = c->Phi1[i];
    } else {
        for (uint32_t i = 0; i < REF.np; ++i) {
            REF.rho_v[i] = c->rho_vec_n ? c->rho_vec[i] : c->rho;
            REF.phi0[i] = c->phi_init_n ? c->phi_init[i] : (i == REF.ly ? c->phi1 : R(0.0));
        }
    }
    const uint32_t m = REF.m;
    /* a coupled, stable linear plant of m channels: y_i[k+1] = 0.5 y_i + g_i u_i + 0.1 u_{i+1} */
    for (int n = 1; n <= iters; ++n) {
        real y[4] = { 0 };
        for (uint32_t k = 1; k <= c->K; ++k) {
            real yd[4], u1[4], u2[4];
            for (uint32_t i = 0; i < m; ++i) yd[i] = R(0.4) * (real)sin(0.05 * (double)(k * (i + 1)));
            ref_step(&REF, k, y, yd, u1);
            assert_int_equal(mfacf_step(&F, y, yd, u2), NAVCTL_OK);
            for (uint32_t i = 0; i < m; ++i) assert_bits(u1[i], u2[i]);
            real yn[4];
            for (uint32_t i = 0; i < m; ++i)
                yn[i] = R(0.5) * y[i] + (R(0.8) + R(0.1) * (real)i) * u1[i] + R(0.1) * u1[(i + 1) % m];
            for (uint32_t i = 0; i < m; ++i) y[i] = yn[i];
            if (k == c->K) {
                ref_end(&REF, y, yd);
                assert_int_equal(mfacf_end_iteration(&F, y), NAVCTL_OK);
            }
        }
        for (uint32_t k = 1; k <= c->K; ++k)
            for (uint32_t i = 0; i < m; ++i) assert_bits(F.uf_prev[k * m + i], REF.ufp[i][k]);
    }
}

static void test_against_spec_reference(void **st)
{
    (void)st;
    for (int law = 0; law < 2; ++law) {
        for (int e = 0; e < 2; ++e) {
            mfacf_config_t c = fam(MFACF_FORM_PFDL, (mfac_law_t)law);
            c.K = 60u;
            c.eps = e ? R(0.0) : R(0.01);
            c.L = 8u;
            c.q = R(0.1);
            c.rho_vec_n = 8u;
            for (int i = 0; i < 8; ++i) c.rho_vec[i] = R(0.2) + R(0.05) * (real)i;
            compare_with_reference(&c, 4);
            c = fam(MFACF_FORM_FFDL, (mfac_law_t)law);
            c.K = 60u;
            c.eps = e ? R(0.0) : R(0.01);
            c.Ly = 4u;
            c.Lu = 4u;
            compare_with_reference(&c, 4);
            c.Ly = 2u;
            c.Lu = 3u;
            c.phi_init_n = 5u;
            for (int i = 0; i < 5; ++i) c.phi_init[i] = (i == 2) ? R(0.7) : R(0.01) * (real)(i + 1);
            c.q = R(0.25);
            compare_with_reference(&c, 4);
            for (uint32_t m = 1; m <= 4; ++m) {
                c = fam(MFACF_FORM_MIMO, (mfac_law_t)law);
                c.K = 60u;
                c.eps = e ? R(0.0) : R(0.01);
                c.m = m;
                c.q = (m % 2) ? R(0.0) : R(0.15);
                if (m == 3) {
                    c.Phi1_n = 9u;
                    for (int i = 0; i < 9; ++i) c.Phi1[i] = (i % 4 == 0) ? R(0.9) : R(0.05);
                    c.phi_max_set = true;
                    c.phi_max = R(2.0);
                }
                compare_with_reference(&c, 4);
            }
        }
    }
}

/* m = 3 and 4 have no benchmark plant: on the coupled linear plant above, learning lowers the MSE. */
static void test_mimo_3_4_learn(void **st)
{
    (void)st;
    for (uint32_t m = 3; m <= 4; ++m) {
        mfacf_config_t c = fam(MFACF_FORM_MIMO, MFAC_LAW_EXPONENTIAL);
        c.m = m;
        c.K = 100u;
        c.phi1 = R(0.8);
        assert_int_equal(mfacf_configure(&F, &c), NAVCTL_OK);
        real first = R(0.0), last = R(0.0);
        for (int n = 1; n <= 30; ++n) {
            real y[4] = { 0 };
            real yd[4];
            for (uint32_t k = 1; k <= c.K; ++k) {
                real u[4];
                for (uint32_t i = 0; i < m; ++i) yd[i] = R(0.4) * (real)sin(0.05 * (double)(k * (i + 1)));
                assert_int_equal(mfacf_step(&F, y, yd, u), NAVCTL_OK);
                real yn[4];
                for (uint32_t i = 0; i < m; ++i)
                    yn[i] = R(0.5) * y[i] + (R(0.8) + R(0.1) * (real)i) * u[i] + R(0.1) * u[(i + 1) % m];
                for (uint32_t i = 0; i < m; ++i) y[i] = yn[i];
            }
            assert_int_equal(mfacf_end_iteration(&F, y), NAVCTL_OK);
            real mse, mx;
            assert_int_equal(mfacf_last_metrics(&F, &mse, &mx), NAVCTL_OK);
            if (n == 1) first = mse;
            last = mse;
        }
        assert_true(last < first / 100.0);
    }
}

/* ------------------------------------------------------------------ actuator limit */

static void test_saturate_per_channel(void **st)
{
    (void)st;
    mfacf_config_t c = fam(MFACF_FORM_MIMO, MFAC_LAW_CONVENTIONAL);
    c.m = 2u;
    c.K = 5u;
    c.rho = R(5.0);
    assert_int_equal(mfacf_configure(&F, &c), NAVCTL_OK);
    real y[2] = { R(0.0), R(0.0) }, yd[2] = { R(5.0), R(0.01) }, u[2];
    assert_int_equal(mfacf_step(&F, y, yd, u), NAVCTL_OK);
    assert_int_equal(mfacf_step(&F, y, yd, u), NAVCTL_OK);
    const real ub1 = F.ub1[1];
    assert_true(u[0] > R(1.0) && u[1] < R(1.0) && u[1] > R(-1.0));
    const real u1 = u[1];
    memcpy(&SNAP, &F, sizeof F);
    assert_int_equal(mfacf_saturate(&F, R(-1.0), u), NAVCTL_E_RANGE);
    assert_memory_equal(&SNAP, &F, sizeof F);
    assert_int_equal(mfacf_saturate(&F, R(1.0), u), NAVCTL_OK);
    assert_true(u[0] == R(1.0));
    assert_bits(u[1], u1);              /* within the limit: unchanged */
    assert_true(F.ub1[0] == R(1.0) - F.uf[2 * 2]); /* back-calculated */
    assert_bits(F.ub1[1], ub1);
    assert_true(F.u_last[0] == R(1.0));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reductions_R1_R2_R3),
        cmocka_unit_test(test_reduction_explicit_defaults),
        cmocka_unit_test(test_reduction_with_actuator_limit),
        cmocka_unit_test(test_reduction_ffdl0L_is_pfdlL),
        cmocka_unit_test(test_golden_values),
        cmocka_unit_test(test_divergence_facts),
        cmocka_unit_test(test_sample_values),
        cmocka_unit_test(test_mimo2_bounded),
        cmocka_unit_test(test_defaults),
        cmocka_unit_test(test_rejections),
        cmocka_unit_test(test_accepted_edges),
        cmocka_unit_test(test_errors_leave_state_unchanged),
        cmocka_unit_test(test_call_order_and_end_errors),
        cmocka_unit_test(test_resets),
        cmocka_unit_test(test_reset_forgets_memory),
        cmocka_unit_test(test_qfilter_ends_and_gain),
        cmocka_unit_test(test_qfilter_overflow),
        cmocka_unit_test(test_mimo_metrics),
        cmocka_unit_test(test_against_spec_reference),
        cmocka_unit_test(test_mimo_3_4_learn),
        cmocka_unit_test(test_saturate_per_channel),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
