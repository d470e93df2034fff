/* test_mfac.c - cmocka tests of the ILC-MFAC tracker (firmware/core/mfac), one behaviour each. */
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
                          double *mse, double limit)
{
    assert_int_equal(mfac_configure(t, c), NAVCTL_OK);
    for (int n = 1; n <= iters; ++n) {
        double y = 0.0;
        for (unsigned k = 1; k <= c->K; ++k) {
            double u;
            navctl_status_t s = mfac_step(t, y, tracking_plant_yd_next(k), &u);
            if (s != NAVCTL_OK) return n;
            y = tracking_plant_step(p, k, y, u);
            if (!isfinite(y) || fabs(y) > limit) return n;
        }
        assert_int_equal(mfac_end_iteration(t, y), NAVCTL_OK);
        double mx;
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
    assert_true(c.eta == 1.0 && c.rho == 0.2 && c.lambda == 1.0 && c.mu == 2.0);
    assert_true(c.beta == 0.4 && c.phi1 == 0.4 && c.eps == 0.01 && c.alpha == 1.0);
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
        *v = 0.0;
        assert_int_equal(mfac_validate(&c), params[i].strictly_positive ? params[i].code : NAVCTL_OK);
        *v = 4.9406564584124654e-324; /* smallest positive: valid everywhere */
        assert_int_equal(mfac_validate(&c), NAVCTL_OK);
        *v = -4.9406564584124654e-324;
        assert_int_equal(mfac_validate(&c), params[i].code);
        *v = NAN;
        assert_int_equal(mfac_validate(&c), params[i].code);
        *v = INFINITY;
        assert_int_equal(mfac_validate(&c), params[i].code);
        *v = 1.7976931348623157e308; /* huge but finite: valid */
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
    double u;
    assert_int_equal(mfac_step(&T, 0.0, 0.5, &u), NAVCTL_OK);
    memcpy(&T2, &T, sizeof T);
    c.beta = -1.0;
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_E_P_BETA);
    assert_memory_equal(&T, &T2, sizeof T);
}

/* ------------------------------------------------------------------ stepping by hand */

static void test_first_steps_by_hand(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    c.eps = 0.0; /* no reset in this test */
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    double u1, u2, u3;
    /* k = 1: phi = phi1, ub = 0, uf = 0 (n = 1) */
    assert_int_equal(mfac_step(&T, 0.0, 0.5, &u1), NAVCTL_OK);
    assert_true(u1 == 0.0);
    /* k = 2: du = 0 - 0 so phi = phi1; ub = 0 + (rho*phi/(lambda+alpha*phi^2))*(yd3 - y2) */
    const double y2 = 0.1, yd3 = 0.5;
    assert_int_equal(mfac_step(&T, y2, yd3, &u2), NAVCTL_OK);
    const double phi2 = 0.4;
    const double ub2 = 0.0 + ((0.2 * phi2) / (1.0 + 1.0 * (phi2 * phi2))) * (yd3 - y2);
    assert_bits_equal(u2, ub2);
    /* k = 3: du = ub2 - 0, dy = y3 - y2 */
    const double y3 = 0.25, yd4 = -0.5;
    assert_int_equal(mfac_step(&T, y3, yd4, &u3), NAVCTL_OK);
    const double du = ub2 - 0.0, dy = y3 - y2;
    const double phi3 = phi2 + ((1.0 * du) / (2.0 + 1.0 * (du * du))) * (dy - phi2 * du);
    const double ub3 = ub2 + ((0.2 * phi3) / (1.0 + 1.0 * (phi3 * phi3))) * (yd4 - y3);
    assert_bits_equal(u3, ub3);
    /* e[k] = yd[k] - y[k] is stored at k >= 2 */
    assert_bits_equal(T.e[2], (double){ 0.5 - y2 });
    assert_bits_equal(T.e[3], (double){ yd3 - y3 });
}

static void test_exponential_denominators(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_EXPONENTIAL);
    c.eps = 0.0;
    c.alpha = 0.7;
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    double u;
    assert_int_equal(mfac_step(&T, 0.0, 0.5, &u), NAVCTL_OK);
    const double y2 = -0.2, yd3 = 0.5;
    assert_int_equal(mfac_step(&T, y2, yd3, &u), NAVCTL_OK);
    const double phi = 0.4;
    const double dc = 1.0 + 0.7 * exp(-atan(3.14159265358979323846 * fabs(phi)));
    const double ub2 = ((0.2 * phi) / dc) * (yd3 - y2);
    assert_bits_equal(u, ub2);
    const double y3 = 0.3, yd4 = 0.5;
    assert_int_equal(mfac_step(&T, y3, yd4, &u), NAVCTL_OK);
    const double du = ub2, dy = y3 - y2;
    const double de = 2.0 + 0.7 * exp(-atan(3.14159265358979323846 * fabs(du)));
    const double phi3 = phi + ((1.0 * du) / de) * (dy - phi * du);
    const double dc3 = 1.0 + 0.7 * exp(-atan(3.14159265358979323846 * fabs(phi3)));
    assert_bits_equal(u, (double){ ub2 + ((0.2 * phi3) / dc3) * (yd4 - y3) });
}

static void test_conventional_denominator_alpha_zero(void **st)
{
    (void)st;
    /* alpha = 0: both denominators reduce to lambda and mu exactly */
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    c.alpha = 0.0;
    c.lambda = 3.0;
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    double u;
    assert_int_equal(mfac_step(&T, 0.0, 0.5, &u), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, 0.0, 0.5, &u), NAVCTL_OK);
    assert_bits_equal(u, (double){ ((0.2 * 0.4) / 3.0) * 0.5 });
}

static void test_reset_applied_after_ub(void **st)
{
    (void)st;
    /* eps huge: the reset fires at k = 3 (never at k <= 2); ub[3] must use the un-reset phi. */
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    c.eps = 1e9;
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    double u;
    assert_int_equal(mfac_step(&T, 0.0, 0.5, &u), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, 0.1, 0.5, &u), NAVCTL_OK);
    const double ub2 = u;
    assert_bits_equal(T.phi, (double){ 0.4 }); /* k = 2: no reset, phi2 = phi1 anyway */
    const double y3 = 0.7, yd4 = 0.5;
    assert_int_equal(mfac_step(&T, y3, yd4, &u), NAVCTL_OK);
    const double du = ub2, dy = y3 - 0.1;
    const double phi3 = 0.4 + ((1.0 * du) / (2.0 + du * du)) * (dy - 0.4 * du);
    assert_true(phi3 != 0.4);
    const double ub3 = ub2 + ((0.2 * phi3) / (1.0 + phi3 * phi3)) * (yd4 - y3);
    assert_bits_equal(u, ub3);        /* computed with phi3 before the reset */
    assert_bits_equal(T.phi, (double){ 0.4 }); /* stored phi[3] is reset to phi1 */
}

static void test_reset_on_small_du(void **st)
{
    (void)st;
    /* |du| = |ub[2] - ub[1]| small but non-zero (<= eps = 0.01) at k = 3: phi[3] moves off
     * phi1 by the estimator, then the reset puts it back. */
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    double u;
    assert_int_equal(mfac_step(&T, 0.0, 0.0, &u), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, 0.3, 0.35, &u), NAVCTL_OK);
    const double ub2s = u;
    assert_true(fabs(ub2s) <= 0.01 && ub2s != 0.0);
    assert_int_equal(mfac_step(&T, 0.9, 0.9, &u), NAVCTL_OK);
    const double phi3s = 0.4 + ((1.0 * ub2s) / (2.0 + ub2s * ub2s)) * ((0.9 - 0.3) - 0.4 * ub2s);
    assert_true(phi3s != 0.4 && phi3s > 0.01);   /* the estimator moved phi ... */
    assert_bits_equal(T.phi, (double){ 0.4 });   /* ... and the du rule reset it */
    /* phi[3] <= eps also resets: start with phi1 < 0 (valid). */
    c.phi1 = -0.5;
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, 0.0, 0.5, &u), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, 0.1, 0.5, &u), NAVCTL_OK);
    const double ub2 = u;
    assert_int_equal(mfac_step(&T, 0.2, 0.5, &u), NAVCTL_OK);
    const double du = ub2, dy = 0.1;
    const double phi3 = -0.5 + ((1.0 * du) / (2.0 + du * du)) * (dy - (-0.5) * du);
    assert_true(phi3 <= 0.01);
    assert_bits_equal(T.phi, (double){ -0.5 });
}

static void test_feedforward_update(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    c.K = 4;
    c.beta = 0.25;
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    const double ys[5] = { 0.0, 0.2, 0.4, 0.1, -0.3 };  /* y[1..4], then y[5] = y[K+1] */
    const double yd[5] = { 0.5, 0.5, -0.5, 0.5, 0.0 };  /* yd[2..5] passed at k = 1..4 */
    double u;
    for (unsigned k = 1; k <= 4; ++k) assert_int_equal(mfac_step(&T, ys[k - 1], yd[k - 1], &u), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, 0.0, 0.0, &u), NAVCTL_E_STATE); /* k > K */
    assert_int_equal(mfac_end_iteration(&T, ys[4]), NAVCTL_OK);
    assert_int_equal(mfac_iterations_done(&T), 1);
    /* e_prev[k] = yd[k] - y[k], k = 2..5 */
    for (unsigned k = 2; k <= 5; ++k) assert_bits_equal(T.e_prev[k], (double){ yd[k - 2] - ys[k - 1] });
    /* iteration 2: uf[k] = uf_prev[k] + beta*e_prev[k+1]; uf_prev = 0 after iteration 1 */
    double u1;
    assert_int_equal(mfac_step(&T, 0.0, 0.5, &u1), NAVCTL_OK);
    assert_bits_equal(u1, (double){ 0.0 + 0.25 * T.e_prev[2] }); /* ub[1] = 0 */
    assert_bits_equal(T.uf[1], u1);
}

static void test_mse_routine_is_sequential(void **st)
{
    (void)st;
    const double e[4] = { 1e16, 1.0, -1e16, 3.0 };
    double mse, mx;
    assert_int_equal(navctl_mse(e, 4, 4.0, &mse, &mx), NAVCTL_OK);
    double s = 0.0;
    for (int i = 0; i < 4; ++i) s = s + e[i] * e[i];
    assert_bits_equal(mse, (double){ s / 4.0 });
    assert_true(mx == 1e16);
    assert_int_equal(navctl_mse(e, 0, 4.0, &mse, &mx), NAVCTL_E_RANGE);
    assert_int_equal(navctl_mse(e, 4, 0.0, &mse, &mx), NAVCTL_E_RANGE);
    assert_int_equal(navctl_mse(NULL, 4, 4.0, &mse, &mx), NAVCTL_E_NULL);
}

/* ------------------------------------------------------------------ error paths */

static void test_nonfinite_input_leaves_state(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_EXPONENTIAL);
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    double u;
    assert_int_equal(mfac_step(&T, 0.0, 0.5, &u), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, 0.2, 0.5, &u), NAVCTL_OK);
    const double last = u;
    memcpy(&T2, &T, sizeof T);
    const double bad[3] = { NAN, INFINITY, -INFINITY };
    for (int i = 0; i < 3; ++i) {
        double out = 123.0;
        assert_int_equal(mfac_step(&T, bad[i], 0.5, &out), NAVCTL_E_NONFINITE);
        assert_bits_equal(out, last);
        out = 123.0;
        assert_int_equal(mfac_step(&T, 0.1, bad[i], &out), NAVCTL_E_NONFINITE);
        assert_bits_equal(out, last);
        assert_memory_equal(&T, &T2, sizeof T);
    }
}

static void test_overflow_is_numeric_error(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    c.alpha = 0.0;
    c.rho = 1e300;
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    double u;
    assert_int_equal(mfac_step(&T, 0.0, 0.5, &u), NAVCTL_OK);
    memcpy(&T2, &T, sizeof T);
    /* rho*phi/lambda = 4e299; times (yd - y) = 1e300 overflows to inf */
    assert_int_equal(mfac_step(&T, -1e300, 0.0, &u), NAVCTL_E_NUMERIC);
    assert_bits_equal(u, (double){ 0.0 });
    assert_memory_equal(&T, &T2, sizeof T);
}

static void test_call_order_errors(void **st)
{
    (void)st;
    double u = 5.0;
    memset(&T, 0, sizeof T);
    assert_int_equal(mfac_step(&T, 0.0, 0.0, &u), NAVCTL_E_STATE); /* never configured */
    assert_true(u == 0.0);
    assert_int_equal(mfac_end_iteration(&T, 0.0), NAVCTL_E_STATE);
    assert_int_equal(mfac_reset(&T), NAVCTL_E_STATE);
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    assert_int_equal(mfac_configure(NULL, &c), NAVCTL_E_NULL);
    assert_int_equal(mfac_configure(&T, NULL), NAVCTL_E_NULL);
    assert_int_equal(mfac_step(NULL, 0.0, 0.0, &u), NAVCTL_E_NULL);
    assert_int_equal(mfac_step(&T, 0.0, 0.0, NULL), NAVCTL_E_NULL);
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    double mse, mx;
    assert_int_equal(mfac_last_metrics(&T, &mse, &mx), NAVCTL_E_STATE); /* no iteration ended */
    assert_int_equal(mfac_step(&T, 0.0, 0.5, &u), NAVCTL_OK);
    memcpy(&T2, &T, sizeof T);
    assert_int_equal(mfac_end_iteration(&T, 0.0), NAVCTL_E_STATE); /* only 1 of K steps */
    assert_memory_equal(&T, &T2, sizeof T);
    assert_int_equal(mfac_end_iteration(NULL, 0.0), NAVCTL_E_NULL);
}

static void test_end_iteration_nonfinite(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    c.K = 2;
    assert_int_equal(mfac_configure(&T, &c), NAVCTL_OK);
    double u;
    assert_int_equal(mfac_step(&T, 0.0, 0.5, &u), NAVCTL_OK);
    assert_int_equal(mfac_step(&T, 0.1, 0.5, &u), NAVCTL_OK);
    memcpy(&T2, &T, sizeof T);
    assert_int_equal(mfac_end_iteration(&T, NAN), NAVCTL_E_NONFINITE);
    assert_memory_equal(&T, &T2, sizeof T);
    assert_int_equal(mfac_end_iteration(&T, 0.2), NAVCTL_OK);
    assert_int_equal(T.k, 1);
    assert_int_equal(T.n, 2);
}

static void test_reset_forgets_memory(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_EXPONENTIAL);
    static double m1[3], m2[3];
    assert_int_equal(run_experiment(&T, &c, &PAPER, 3, m1, 1e6), 0);
    assert_int_equal(mfac_reset(&T), NAVCTL_OK);
    assert_int_equal(mfac_iterations_done(&T), 0);
    /* the same 3 iterations again from the reset state give the same bits */
    for (int n = 0; n < 3; ++n) {
        double y = 0.0, u;
        for (unsigned k = 1; k <= c.K; ++k) {
            assert_int_equal(mfac_step(&T, y, tracking_plant_yd_next(k), &u), NAVCTL_OK);
            y = tracking_plant_step(&PAPER, k, y, u);
        }
        double mx;
        assert_int_equal(mfac_end_iteration(&T, y), NAVCTL_OK);
        assert_int_equal(mfac_last_metrics(&T, &m2[n], &mx), NAVCTL_OK);
    }
    assert_memory_equal(m1, m2, sizeof m1);
}

/* ------------------------------------------------------------------ experiments */

static double MSE_A[100], MSE_B[100];

static void test_golden_conventional(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_CONVENTIONAL);
    assert_int_equal(run_experiment(&T, &c, &PAPER, 85, MSE_A, 1e6), 0);
    assert_close(MSE_A[9], 2.1710991058e-02, 1e-9, 1e-15);
    assert_close(MSE_A[84], 3.2637355879e-05, 1e-9, 1e-15);
}

static void test_golden_exponential(void **st)
{
    (void)st;
    mfac_config_t c = defaults(MFAC_LAW_EXPONENTIAL);
    assert_int_equal(run_experiment(&T, &c, &PAPER, 85, MSE_A, 1e6), 0);
    assert_close(MSE_A[9], 2.0657738515e-02, 1e-9, 1e-15);
    assert_close(MSE_A[84], 4.2932320534e-07, 1e-9, 1e-15);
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
        c.alpha = 0.5;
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
