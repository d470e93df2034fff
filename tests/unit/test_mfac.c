/* test_mfac.c - cmocka tests of the ILC-MFAC tracker (firmware/core/mfac), one behaviour each.
 * Built in every variant (make test-variants): double or float (-DNAVCTL_REAL_FLOAT), libm or
 * portable math (-DNAVCTL_PORTABLE_MATH). Hand-computed checks repeat the tracker's arithmetic
 * in navctl_real_t with the same NV_* functions, so they are exact bits in every variant. Only
 * the golden MSE values (computed once in double) get a wider, documented tolerance in float
 * (SPEC section 5: the float build is compared with the double build within tolerances). */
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
#include "tracking_plant.h"

/* cmocka's assert_in_range is integer-only: relative + absolute tolerance for doubles. */
#define assert_close(a, b, rel, abs_)                                                          \
    do {                                                                                       \
        double a_ = (double)(a), b_ = (double)(b);                                             \
        double tol_ = (rel) * fabs(b_) + (abs_);                                               \
        if (!(fabs(a_ - b_) <= tol_)) {                                                        \
            print_error("%.17g != %.17g (tolerance %.3g)\n", a_, b_, tol_);                   \
            fail();                                                                            \
        }                                                                                      \
    } while (0)

#define assert_bits_equal(a, b) assert_memory_equal(&(a), &(b), sizeof(a))

typedef navctl_real_t real;
#define R(x) NV_R(x)
#ifdef NAVCTL_REAL_FLOAT
#define REAL_TRUE_MIN FLT_TRUE_MIN
#define REAL_MAX FLT_MAX
#define REAL_BIG 1e30f /* a finite value whose product with itself overflows */
/* Golden MSE (SPEC 1, computed in double) vs the float build, libm or portable math: float
 * rounding (2^-24) grows through the learning iterations. Measured relative deviations (x86-64
 * glibc and nmath): n = 10: 2.1e-7 conventional, 9.1e-7 exponential; n = 85: 1.2e-6 and
 * 2.2e-6. Tolerance 2e-5 relative (about 10x the largest) + 1e-12 absolute. */
#define GOLD_REL_N10 2e-5
#define GOLD_REL_N85_CONV 2e-5
#define GOLD_REL_N85_EXP 2e-5
#define GOLD_ABS 1e-12
#else
#define REAL_TRUE_MIN DBL_TRUE_MIN
#define REAL_MAX DBL_MAX
#define REAL_BIG 1e300
/* SPEC 1: 1e-9 relative + 1e-15 absolute, libm or portable math alike */
#define GOLD_REL_N10 1e-9
#define GOLD_REL_N85_CONV 1e-9
#define GOLD_REL_N85_EXP 1e-9
#define GOLD_ABS 1e-15
#endif

static mfac_t T; /* large state: keep it off the test's stack */
static mfac_t T2;

static mfac_config_t defaults(mfac_law_t law)
{
    mfac_config_t c;
    mfac_config_default(&c);
    c.law = law;
    return c;
}

/* Runs the SPEC 2.3 experiment for `iters` iterations; mse[n-1] per iteration.
 * Returns the iteration in which |y| first exceeded limit (0 if never). */
static int run_experiment(mfac_t *t, const mfac_config_t *c, const tracking_plant_t *p, int iters,
                          real *mse, double limit)
{
    assert_int_equal(mfac_configure(t, c), NAVCTL_OK);
    for (int n = 1; n <= iters; ++n) {
        double y = 0.0; /* the plant runs in double, as in navctl-track */
        for (unsigned k = 1; k <= c->K; ++k) {
            real u;
            navctl_status_t s = mfac_step(t, (real)y, (real)tracking_plant_yd_next(k), &u);
            if (s != NAVCTL_OK) return n;
            y = tracking_plant_step(p, k, y, (double)u);
            if (!isfinite(y) || fabs(y) > limit) return n;
        }
        assert_int_equal(mfac_end_iteration(t, (real)y), NAVCTL_OK);
        real mx;
        assert_int_equal(mfac_last_metrics(t, &mse[n - 1], &mx), NAVCTL_OK);
    }
    return 0;
}

static const tracking_plant_t PAPER = { PLANT_AK_PAPER, 0.0, PLANT_MODEL_PAPER };

/* ------------------------------------------------------------------ validation */

static void test_defaults_are_spec(void **st)
{
    (void)st;
    mfac_config_t c;
    mfac_config_default(&c);
    assert_int_equal(c.law, MFAC_LAW_CONVENTIONAL);
    assert_true(c.eta == R(1.0) && c.rho == R(0.2) && c.lambda == R(1.0) && c.mu == R(2.0));
    assert_true(c.beta == R(0.4) && c.phi1 == R(0.4) && c.eps == R(0.01) && c.alpha == R(1.0));
    assert_int_equal(c.K, 500);
    assert_int_equal(mfac_validate(&c), NAVCTL_OK);
}

typedef struct { size_t off; navctl_status_t code; bool strictly_positive; } real_param_t;

static void test_validation_real_edges(void **st)
{
    (void)st;
    const real_param_t params[] = {
        { offsetof(mfac_config_t, eta), NAVCTL_E_P_ETA, true },
        { offsetof(mfac_config_t, rho), NAVCTL_E_P_RHO, true },
        { offsetof(mfac_config_t, lambda), NAVCTL_E_P_LAMBDA, true },
        { offsetof(mfac_config_t, mu), NAVCTL_E_P_MU, true },
        { offsetof(mfac_config_t, alpha), NAVCTL_E_P_ALPHA, false },
        { offsetof(mfac_config_t, beta), NAVCTL_E_P_BETA, false },
        { offsetof(mfac_config_t, eps), NAVCTL_E_P_EPS, false },
    };
    for (size_t i = 0; i < sizeof params / sizeof params[0]; ++i) {
        mfac_config_t c = defaults(MFAC_LAW_EXPONENTIAL);
        navctl_real_t *v = (navctl_real_t *)((char *)&c + params[i].off);
        *v = R(0.0);
        assert_int_equal(mfac_validate(&c), params[i].strictly_positive ? params[i].code : NAVCTL_OK);
        *v = REAL_TRUE_MIN; /* smallest positive: valid everywhere */
        assert_int_equal(mfac_validate(&c), NAVCTL_OK);
        *v = -REAL_TRUE_MIN;
        assert_int_equal(mfac_validate(&c), params[i].code);
        *v = NAN;
        assert_int_equal(mfac_validate(&c), params[i].code);
        *v = INFINITY;
        assert_int_equal(mfac_validate(&c), params[i].code);
        *v = REAL_MAX; /* huge but finite: valid */
        assert_int_equal(mfac_validate(&c), NAVCTL_OK);
        assert_non_null(navctl_status_param(params[i].code));
    }
}

static void test_validation_phi1_law_K(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    c.phi1 = 0.0;
    assert_int_equal(mfac_validate(&c), NAVCTL_E_P_PHI1);
    c.phi1 = -0.4; /* non-zero negative is valid */
    assert_int_equal(mfac_validate(&c), NAVCTL_OK);
    c.phi1 = NAN;
    assert_int_equal(mfac_validate(&c), NAVCTL_E_P_PHI1);
    c = defaults(MFAC_LAW_CONVENTIONAL);
    c.law = (mfac_law_t)7;
    assert_int_equal(mfac_validate(&c), NAVCTL_E_P_LAW);
    c = defaults(MFAC_LAW_CONVENTIONAL);
    c.K = 1;
    assert_int_equal(mfac_validate(&c), NAVCTL_E_P_K);
    c.K = 2;
    assert_int_equal(mfac_validate(&c), NAVCTL_OK);
    c.K = MFAC_K_CAPACITY;
    assert_int_equal(mfac_validate(&c), NAVCTL_OK);
    c.K = MFAC_K_CAPACITY + 1u;
    assert_int_equal(mfac_validate(&c), NAVCTL_E_P_K);
    assert_string_equal(navctl_status_param(NAVCTL_E_P_K), "K");
    assert_int_equal(mfac_validate(NULL), NAVCTL_E_NULL);
}

static void test_validation_reports_first_invalid(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    c.mu = -1.0;
    c.eps = -1.0;
    c.rho = 0.0;
    assert_int_equal(mfac_validate(&c), NAVCTL_E_P_RHO);
    assert_string_equal(navctl_status_param(mfac_validate(&c)), "rho");
    assert_non_null(strstr(navctl_status_str(NAVCTL_E_P_RHO), "rho"));
}

static void test_configure_error_leaves_state(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    real u;
    assert_int_equal(mfac_step(&T, R(0.0), R(0.5), &u), NAVCTL_OK);
    memcpy(&T2, &T, sizeof T);
    c.beta = R(-1.0);
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_E_P_BETA);
    assert_memory_equal(&T, &T2, sizeof T);
}

/* ------------------------------------------------------------------ stepping by hand */

static void test_first_steps_by_hand(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    c.eps = R(0.0); /* no reset in this test */
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    real u1, u2, u3;
    /* k = 1: phi = phi1, ub = 0, uf = 0 (n = 1) */
    assert_int_equal(mfac_step(&T, R(0.0), R(0.5), &u1), NAVCTL_OK);
    assert_true(u1 == R(0.0));
    /* k = 2: du = 0 - 0 so phi = phi1; ub = 0 + (rho*phi/(lambda+alpha*phi^2))*(yd3 - y2) */
    const real y2 = R(0.1), yd3 = R(0.5);
    assert_int_equal(mfac_step(&T, y2, yd3, &u2), NAVCTL_OK);
    const real phi2 = R(0.4);
    const real ub2 = R(0.0) + ((R(0.2) * phi2) / (R(1.0) + R(1.0) * (phi2 * phi2))) * (yd3 - y2);
    assert_bits_equal(u2, ub2);
    /* k = 3: du = ub2 - 0, dy = y3 - y2 */
    const real y3 = R(0.25), yd4 = -R(0.5);
    assert_int_equal(mfac_step(&T, y3, yd4, &u3), NAVCTL_OK);
    const real du = ub2 - R(0.0), dy = y3 - y2;
    const real phi3 = phi2 + ((R(1.0) * du) / (R(2.0) + R(1.0) * (du * du))) * (dy - phi2 * du);
    const real ub3 = ub2 + ((R(0.2) * phi3) / (R(1.0) + R(1.0) * (phi3 * phi3))) * (yd4 - y3);
    assert_bits_equal(u3, ub3);
    /* e[k] = yd[k] - y[k] is stored at k >= 2 */
    assert_bits_equal(T.e[2], (real){ R(0.5) - y2 });
    assert_bits_equal(T.e[3], (real){ yd3 - y3 });
}

static void test_exponential_denominators(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_EXPONENTIAL);
    c.eps = R(0.0);
    c.alpha = R(0.7);
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    real u;
    assert_int_equal(mfac_step(&T, R(0.0), R(0.5), &u), NAVCTL_OK);
    const real y2 = -R(0.2), yd3 = R(0.5);
    assert_int_equal(mfac_step(&T, y2, yd3, &u), NAVCTL_OK);
    const real phi = R(0.4);
    const real dc = R(1.0) + R(0.7) * NV_EXP(-NV_ATAN(NAVCTL_PI * NV_FABS(phi)));
    const real ub2 = ((R(0.2) * phi) / dc) * (yd3 - y2);
    assert_bits_equal(u, ub2);
    const real y3 = R(0.3), yd4 = R(0.5);
    assert_int_equal(mfac_step(&T, y3, yd4, &u), NAVCTL_OK);
    const real du = ub2, dy = y3 - y2;
    const real de = R(2.0) + R(0.7) * NV_EXP(-NV_ATAN(NAVCTL_PI * NV_FABS(du)));
    const real phi3 = phi + ((R(1.0) * du) / de) * (dy - phi * du);
    const real dc3 = R(1.0) + R(0.7) * NV_EXP(-NV_ATAN(NAVCTL_PI * NV_FABS(phi3)));
    assert_bits_equal(u, (real){ ub2 + ((R(0.2) * phi3) / dc3) * (yd4 - y3) });
}

static void test_conventional_denominator_alpha_zero(void **st)
{
    (void)st;
    /* alpha = 0: both denominators reduce to lambda and mu exactly */
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    c.alpha = R(0.0);
    c.lambda = R(3.0);
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    real u;
    assert_int_equal(mfac_step(&T, R(0.0), R(0.5), &u), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, R(0.0), R(0.5), &u), NAVCTL_OK);
    assert_bits_equal(u, (real){ ((R(0.2) * R(0.4)) / R(3.0)) * R(0.5) });
}

static void test_reset_applied_after_ub(void **st)
{
    (void)st;
    /* eps huge: the reset fires at k = 3 (never at k <= 2); ub[3] must use the un-reset phi. */
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    c.eps = R(1e9);
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    real u;
    assert_int_equal(mfac_step(&T, R(0.0), R(0.5), &u), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, R(0.1), R(0.5), &u), NAVCTL_OK);
    const real ub2 = u;
    assert_bits_equal(T.phi, (real){ R(0.4) }); /* k = 2: no reset, phi2 = phi1 anyway */
    const real y3 = R(0.7), yd4 = R(0.5);
    assert_int_equal(mfac_step(&T, y3, yd4, &u), NAVCTL_OK);
    const real du = ub2, dy = y3 - R(0.1);
    const real phi3 = R(0.4) + ((R(1.0) * du) / (R(2.0) + du * du)) * (dy - R(0.4) * du);
    assert_true(phi3 != R(0.4));
    const real ub3 = ub2 + ((R(0.2) * phi3) / (R(1.0) + phi3 * phi3)) * (yd4 - y3);
    assert_bits_equal(u, ub3);        /* computed with phi3 before the reset */
    assert_bits_equal(T.phi, (real){ R(0.4) }); /* stored phi[3] is reset to phi1 */
}

static void test_reset_on_small_du(void **st)
{
    (void)st;
    /* |du| = |ub[2] - ub[1]| small but non-zero (<= eps = 0.01) at k = 3: phi[3] moves off
     * phi1 by the estimator, then the reset puts it back. */
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    real u;
    assert_int_equal(mfac_step(&T, R(0.0), R(0.0), &u), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, R(0.3), R(0.35), &u), NAVCTL_OK);
    const real ub2s = u;
    assert_true(NV_FABS(ub2s) <= R(0.01) && ub2s != R(0.0));
    assert_int_equal(mfac_step(&T, R(0.9), R(0.9), &u), NAVCTL_OK);
    const real phi3s = R(0.4) + ((R(1.0) * ub2s) / (R(2.0) + ub2s * ub2s)) * ((R(0.9) - R(0.3)) - R(0.4) * ub2s);
    assert_true(phi3s != R(0.4) && phi3s > R(0.01));   /* the estimator moved phi ... */
    assert_bits_equal(T.phi, (real){ R(0.4) });   /* ... and the du rule reset it */
    /* phi[3] <= eps also resets: start with phi1 < 0 (valid). */
    c.phi1 = -R(0.5);
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, R(0.0), R(0.5), &u), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, R(0.1), R(0.5), &u), NAVCTL_OK);
    const real ub2 = u;
    assert_int_equal(mfac_step(&T, R(0.2), R(0.5), &u), NAVCTL_OK);
    const real du = ub2, dy = R(0.1);
    const real phi3 = -R(0.5) + ((R(1.0) * du) / (R(2.0) + du * du)) * (dy - (-R(0.5)) * du);
    assert_true(phi3 <= R(0.01));
    assert_bits_equal(T.phi, (real){ -R(0.5) });
}

static void test_feedforward_update(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    c.K = 4;
    c.beta = R(0.25);
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    const real ys[5] = { R(0.0), R(0.2), R(0.4), R(0.1), -R(0.3) };  /* y[1..4], then y[5] = y[K+1] */
    const real yd[5] = { R(0.5), R(0.5), -R(0.5), R(0.5), R(0.0) };  /* yd[2..5] passed at k = 1..4 */
    real u;
    for (unsigned k = 1; k <= 4; ++k) assert_int_equal(mfac_step(&T, ys[k - 1], yd[k - 1], &u), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, R(0.0), R(0.0), &u), NAVCTL_E_STATE); /* k > K */
    assert_int_equal(mfac_end_iteration(&T, ys[4]), NAVCTL_OK);
    assert_int_equal(mfac_iterations_done(&T), 1);
    /* e_prev[k] = yd[k] - y[k], k = 2..5 */
    for (unsigned k = 2; k <= 5; ++k) assert_bits_equal(T.e_prev[k], (real){ yd[k - 2] - ys[k - 1] });
    /* iteration 2: uf[k] = uf_prev[k] + beta*e_prev[k+1]; uf_prev = 0 after iteration 1 */
    real u1;
    assert_int_equal(mfac_step(&T, R(0.0), R(0.5), &u1), NAVCTL_OK);
    assert_bits_equal(u1, (real){ R(0.0) + R(0.25) * T.e_prev[2] }); /* ub[1] = 0 */
    assert_bits_equal(T.uf[1], u1);
}

static void test_mse_routine_is_sequential(void **st)
{
    (void)st;
    const real e[4] = { R(1e16), R(1.0), -R(1e16), R(3.0) };
    real mse, mx;
    assert_int_equal(navctl_mse(e, 4, R(4.0), &mse, &mx), NAVCTL_OK);
    real s = R(0.0);
    for (int i = 0; i < 4; ++i) s = s + e[i] * e[i];
    assert_bits_equal(mse, (real){ s / R(4.0) });
    assert_true(mx == R(1e16));
    assert_int_equal(navctl_mse(e, 0, R(4.0), &mse, &mx), NAVCTL_E_RANGE);
    assert_int_equal(navctl_mse(e, 4, R(0.0), &mse, &mx), NAVCTL_E_RANGE);
    assert_int_equal(navctl_mse(NULL, 4, R(4.0), &mse, &mx), NAVCTL_E_NULL);
}

/* ------------------------------------------------------------------ error paths */

static void test_nonfinite_input_leaves_state(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_EXPONENTIAL);
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    real u;
    assert_int_equal(mfac_step(&T, R(0.0), R(0.5), &u), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, R(0.2), R(0.5), &u), NAVCTL_OK);
    const real last = u;
    memcpy(&T2, &T, sizeof T);
    const real bad[3] = { NAN, INFINITY, -INFINITY };
    for (int i = 0; i < 3; ++i) {
        real out = R(123.0);
        assert_int_equal(mfac_step(&T, bad[i], R(0.5), &out), NAVCTL_E_NONFINITE);
        assert_bits_equal(out, last);
        out = R(123.0);
        assert_int_equal(mfac_step(&T, R(0.1), bad[i], &out), NAVCTL_E_NONFINITE);
        assert_bits_equal(out, last);
        assert_memory_equal(&T, &T2, sizeof T);
    }
}

static void test_overflow_is_numeric_error(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    c.alpha = R(0.0);
    c.rho = REAL_BIG;
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    real u;
    assert_int_equal(mfac_step(&T, R(0.0), R(0.5), &u), NAVCTL_OK);
    memcpy(&T2, &T, sizeof T);
    /* rho*phi/lambda = 0.4 BIG; times (yd - y) = BIG overflows to inf */
    assert_int_equal(mfac_step(&T, -REAL_BIG, R(0.0), &u), NAVCTL_E_NUMERIC);
    assert_bits_equal(u, (real){ R(0.0) });
    assert_memory_equal(&T, &T2, sizeof T);
}

static void test_call_order_errors(void **st)
{
    (void)st;
    real u = R(5.0);
    memset(&T, 0, sizeof T);
    assert_int_equal(mfac_step(&T, R(0.0), R(0.0), &u), NAVCTL_E_STATE); /* never configured */
    assert_true(u == R(0.0));
    assert_int_equal(mfac_end_iteration(&T, R(0.0)), NAVCTL_E_STATE);
    assert_int_equal(mfac_reset(&T), NAVCTL_E_STATE);
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    assert_int_equal(mfac_configure(NULL, &c), NAVCTL_E_NULL);
    assert_int_equal(mfac_configure(&T, NULL), NAVCTL_E_NULL);
    assert_int_equal(mfac_step(NULL, R(0.0), R(0.0), &u), NAVCTL_E_NULL);
    assert_int_equal(mfac_step(&T, R(0.0), R(0.0), NULL), NAVCTL_E_NULL);
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    real mse, mx;
    assert_int_equal(mfac_last_metrics(&T, &mse, &mx), NAVCTL_E_STATE); /* no iteration ended */
    assert_int_equal(mfac_step(&T, R(0.0), R(0.5), &u), NAVCTL_OK);
    memcpy(&T2, &T, sizeof T);
    assert_int_equal(mfac_end_iteration(&T, R(0.0)), NAVCTL_E_STATE); /* only 1 of K steps */
    assert_memory_equal(&T, &T2, sizeof T);
    assert_int_equal(mfac_end_iteration(NULL, R(0.0)), NAVCTL_E_NULL);
}

static void test_end_iteration_nonfinite(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    c.K = 2;
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    real u;
    assert_int_equal(mfac_step(&T, R(0.0), R(0.5), &u), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, R(0.1), R(0.5), &u), NAVCTL_OK);
    memcpy(&T2, &T, sizeof T);
    assert_int_equal(mfac_end_iteration(&T, NAN), NAVCTL_E_NONFINITE);
    assert_memory_equal(&T, &T2, sizeof T);
    assert_int_equal(mfac_end_iteration(&T, R(0.2)), NAVCTL_OK);
    assert_int_equal(T.k, 1);
    assert_int_equal(T.n, 2);
}

static void test_reset_forgets_memory(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_EXPONENTIAL);
    static real m1[3], m2[3];
    assert_int_equal(run_experiment(&T, &c, &PAPER, 3, m1, 1e6), 0);
    assert_int_equal(mfac_reset(&T), NAVCTL_OK);
    assert_int_equal(mfac_iterations_done(&T), 0);
    /* the same 3 iterations again from the reset state give the same bits */
    for (int n = 0; n < 3; ++n) {
        double y = 0.0;
        real u;
        for (unsigned k = 1; k <= c.K; ++k) {
            assert_int_equal(mfac_step(&T, (real)y, (real)tracking_plant_yd_next(k), &u), NAVCTL_OK);
            y = tracking_plant_step(&PAPER, k, y, (double)u);
        }
        real mx;
        assert_int_equal(mfac_end_iteration(&T, (real)y), NAVCTL_OK);
        assert_int_equal(mfac_last_metrics(&T, &m2[n], &mx), NAVCTL_OK);
    }
    assert_memory_equal(m1, m2, sizeof m1);
}

/* ------------------------------------------------------------------ experiments */

static real MSE_A[100], MSE_B[100];

static void test_golden_conventional(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    assert_int_equal(run_experiment(&T, &c, &PAPER, 85, MSE_A, 1e6), 0);
    assert_close(MSE_A[9], 2.1710991058e-02, GOLD_REL_N10, GOLD_ABS);
    assert_close(MSE_A[84], 3.2637355879e-05, GOLD_REL_N85_CONV, GOLD_ABS);
}

static void test_golden_exponential(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_EXPONENTIAL);
    assert_int_equal(run_experiment(&T, &c, &PAPER, 85, MSE_A, 1e6), 0);
    assert_close(MSE_A[9], 2.0657738515e-02, GOLD_REL_N10, GOLD_ABS);
    assert_close(MSE_A[84], 4.2932320534e-07, GOLD_REL_N85_EXP, GOLD_ABS);
}

static void test_hou_diverges_both_laws(void **st)
{
    (void)st;
    const tracking_plant_t hou = { PLANT_AK_HOU, 0.0, PLANT_MODEL_PAPER };
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    assert_int_not_equal(run_experiment(&T, &c, &hou, 100, MSE_A, 1e6), 0);
    c = defaults(MFAC_LAW_EXPONENTIAL);
    assert_int_not_equal(run_experiment(&T, &c, &hou, 100, MSE_A, 1e6), 0);
    /* ... while the paper's a(k) does not diverge in 100 iterations */
    assert_int_equal(run_experiment(&T, &c, &PAPER, 100, MSE_A, 1e6), 0);
}

static void test_determinism_bits(void **st)
{
    (void)st;
    for (int law = 0; law < 2; ++law) {
        mfac_config_t c = defaults((mfac_law_t)law);
        c.alpha = R(0.5);
        assert_int_equal(run_experiment(&T, &c, &PAPER, 20, MSE_A, 1e6), 0);
        assert_int_equal(run_experiment(&T2, &c, &PAPER, 20, MSE_B, 1e6), 0);
        assert_memory_equal(MSE_A, MSE_B, 20 * sizeof MSE_A[0]);
    }
}

static void test_status_strings(void **st)
{
    (void)st;
    for (int s = 0; s < 300; ++s) assert_non_null(navctl_status_str((navctl_status_t)s));
    for (int s = NAVCTL_E_P_LAW; s <= NAVCTL_E_P_K; ++s) assert_non_null(navctl_status_param((navctl_status_t)s));
    assert_null(navctl_status_param(NAVCTL_OK));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_are_spec),
        cmocka_unit_test(test_validation_real_edges),
        cmocka_unit_test(test_validation_phi1_law_K),
        cmocka_unit_test(test_validation_reports_first_invalid),
        cmocka_unit_test(test_configure_error_leaves_state),
        cmocka_unit_test(test_first_steps_by_hand),
        cmocka_unit_test(test_exponential_denominators),
        cmocka_unit_test(test_conventional_denominator_alpha_zero),
        cmocka_unit_test(test_reset_applied_after_ub),
        cmocka_unit_test(test_reset_on_small_du),
        cmocka_unit_test(test_feedforward_update),
        cmocka_unit_test(test_mse_routine_is_sequential),
        cmocka_unit_test(test_nonfinite_input_leaves_state),
        cmocka_unit_test(test_overflow_is_numeric_error),
        cmocka_unit_test(test_call_order_errors),
        cmocka_unit_test(test_end_iteration_nonfinite),
        cmocka_unit_test(test_reset_forgets_memory),
        cmocka_unit_test(test_golden_conventional),
        cmocka_unit_test(test_golden_exponential),
        cmocka_unit_test(test_hou_diverges_both_laws),
        cmocka_unit_test(test_determinism_bits),
        cmocka_unit_test(test_status_strings),
    };
    return cmocka_run_group_tests_name("mfac", tests, NULL, NULL);
}
