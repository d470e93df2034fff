/* test_pathmetrics.c - cmocka tests of the path metrics (firmware/core/pathmetrics). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "pathmetrics.h"

#define assert_double_eq(a, b)                                                                 \
    do {                                                                                       \
        double a_ = (double)(a), b_ = (double)(b);                                             \
        if (!(a_ == b_)) {                                                                     \
            print_error("%.17g != %.17g\n", a_, b_);                                           \
            fail();                                                                            \
        }                                                                                      \
    } while (0)

static pm_result_t run2(const double (*pts)[2], const double *clear, size_t n, double turn_deg)
{
    pm_t m;
    assert_int_equal(pm_init(&m, 2, turn_deg), NAVCTL_OK);
    for (size_t i = 0; i < n; i++) assert_int_equal(pm_add_point(&m, pts[i], clear[i]), NAVCTL_OK);
    pm_result_t r;
    assert_int_equal(pm_result(&m, &r), NAVCTL_OK);
    return r;
}

static void test_empty_path(void **st)
{
    (void)st;
    pm_result_t r = run2(NULL, NULL, 0, 10);
    assert_double_eq(r.length, 0);
    assert_true(isinf(r.min_clear) && r.min_clear > 0);
    assert_int_equal(r.turns, 0);
    assert_true(isinf(r.Q));
    assert_int_equal(r.n_points, 0);
}

static void test_length_sequential_sum(void **st)
{
    (void)st;
    const double p[4][2] = {{0, 0}, {3, 4}, {3, 4.5}, {0.1, 0.2}};
    const double c[4] = {1, 1, 1, 1};
    pm_result_t r = run2(p, c, 4, 10);
    double d3 = sqrt((0.1 - 3) * (0.1 - 3) + (0.2 - 4.5) * (0.2 - 4.5));
    assert_double_eq(r.length, (5.0 + 0.5) + d3);
}

static void test_straight_path_no_turns(void **st)
{
    (void)st;
    const double p[4][2] = {{0, 0}, {1, 1}, {2, 2}, {3, 3}};
    const double c[4] = {1, 1, 1, 1};
    pm_result_t r = run2(p, c, 4, 10);
    assert_int_equal(r.turns, 0);
    for (int i = 0; i < PM_N_FIXED; i++) assert_int_equal(r.turns_fixed[i], 0);
}

static void test_right_angle_counts_at_every_threshold(void **st)
{
    (void)st;
    const double p[3][2] = {{0, 0}, {1, 0}, {1, 1}};
    const double c[3] = {1, 1, 1};
    pm_result_t r = run2(p, c, 3, 89.9);
    assert_int_equal(r.turns, 1);
    for (int i = 0; i < PM_N_FIXED; i++) assert_int_equal(r.turns_fixed[i], 1);
    /* 90 degrees exactly is not "more than 90" */
    double deg = (acos(0.0) * 180.0) / NAVCTL_PI;
    assert_double_eq(deg, 90.0);
    r = run2(p, c, 3, 90);
    assert_int_equal(r.turns, 0);
}

static void test_threshold_is_strict(void **st)
{
    (void)st;
    /* heading change of about 26.57 degrees (atan(1/2)): counted at 5, 10, 20 only */
    const double p[3][2] = {{0, 0}, {1, 0}, {3, 1}};
    const double c[3] = {1, 1, 1};
    pm_result_t r = run2(p, c, 3, 26.5);
    assert_int_equal(r.turns, 1);
    assert_int_equal(r.turns_fixed[0], 1);
    assert_int_equal(r.turns_fixed[1], 1);
    assert_int_equal(r.turns_fixed[2], 1);
    assert_int_equal(r.turns_fixed[3], 0);
    assert_int_equal(r.turns_fixed[4], 0);
    r = run2(p, c, 3, 26.6);
    assert_int_equal(r.turns, 0);
}

static void test_reversal_counts(void **st)
{
    (void)st;
    const double p[3][2] = {{0, 0}, {1, 0}, {0, 0}};
    const double c[3] = {1, 1, 1};
    pm_result_t r = run2(p, c, 3, 179);
    assert_int_equal(r.turns, 1);
}

static void test_degenerate_steps_skipped(void **st)
{
    (void)st;
    /* a repeated point and a step shorter than 1e-12: the heading is taken from the steps
     * around them, so one 90-degree turn; the tiny step still adds to the length */
    const double p[5][2] = {{0, 0}, {1, 0}, {1, 0}, {1 + 1e-13, 0}, {1 + 1e-13, 1}};
    const double c[5] = {1, 1, 1, 1, 1};
    pm_result_t r = run2(p, c, 5, 10);
    assert_int_equal(r.turns, 1);
    assert_int_equal(r.turns_fixed[4], 1);
    double tiny = sqrt(((1 + 1e-13) - 1) * ((1 + 1e-13) - 1) + 0.0);
    assert_double_eq(r.length, ((1.0 + 0.0) + tiny) + 1.0);
}

static void test_zigzag_counts_each_interior_point(void **st)
{
    (void)st;
    const double p[5][2] = {{0, 0}, {1, 1}, {2, 0}, {3, 1}, {4, 0}};
    const double c[5] = {1, 1, 1, 1, 1};
    pm_result_t r = run2(p, c, 5, 10);
    assert_int_equal(r.turns, 3);
}

static void test_min_clearance_and_Q(void **st)
{
    (void)st;
    const double p[5][2] = {{0, 0}, {1, 0}, {1, 1}, {2, 1}, {2, 2}};
    const double c[5] = {3, 0.5, 2, -0.25, 4};
    pm_result_t r = run2(p, c, 5, 10);
    assert_double_eq(r.min_clear, -0.25);
    assert_int_equal(r.turns, 3);
    assert_double_eq(r.Q, -0.25 / 4.0);
}

static void test_infinite_clearance_allowed_nan_rejected(void **st)
{
    (void)st;
    pm_t m;
    assert_int_equal(pm_init(&m, 2, 10), NAVCTL_OK);
    const double a[2] = {0, 0}, b[2] = {NAN, 0};
    assert_int_equal(pm_add_point(&m, a, INFINITY), NAVCTL_OK);
    assert_int_equal(pm_add_point(&m, a, NAN), NAVCTL_E_NONFINITE);
    assert_int_equal(pm_add_point(&m, b, 1), NAVCTL_E_NONFINITE);
    assert_int_equal(m.n_points, 1);
    assert_int_equal(pm_add_point(NULL, a, 1), NAVCTL_E_NULL);
}

static void test_3d_turn(void **st)
{
    (void)st;
    pm_t m;
    assert_int_equal(pm_init(&m, 3, 10), NAVCTL_OK);
    const double p[3][3] = {{0, 0, 0}, {0, 0, 2}, {0, 2, 2}};
    for (int i = 0; i < 3; i++) assert_int_equal(pm_add_point(&m, p[i], 1), NAVCTL_OK);
    pm_result_t r;
    pm_result(&m, &r);
    assert_int_equal(r.turns, 1);
    assert_double_eq(r.length, 4);
}

static void test_vt_overflow(void **st)
{
    (void)st;
    pm_t m;
    assert_int_equal(pm_init(&m, 2, 10), NAVCTL_OK);
    for (long j = 1; j <= (long)PM_VT_CAPACITY + 5; j++) assert_int_equal(pm_add_vt(&m, j), NAVCTL_OK);
    pm_result_t r;
    pm_result(&m, &r);
    assert_int_equal(r.n_vt, PM_VT_CAPACITY + 5);
    assert_int_equal(r.n_vt_stored, PM_VT_CAPACITY);
    assert_true(r.vt_overflow);
    assert_int_equal(m.vt_steps[0], 1);
    assert_int_equal(m.vt_steps[PM_VT_CAPACITY - 1], (long)PM_VT_CAPACITY);
}

static void test_iterations_and_vt(void **st)
{
    (void)st;
    pm_t m;
    assert_int_equal(pm_init(&m, 2, 10), NAVCTL_OK);
    pm_add_vt(&m, 20);
    pm_add_vt(&m, 47);
    pm_set_iterations(&m, 95);
    pm_result_t r;
    pm_result(&m, &r);
    assert_int_equal(r.iterations, 95);
    assert_int_equal(r.n_vt, 2);
    assert_int_equal(r.n_vt_stored, 2);
    assert_false(r.vt_overflow);
    assert_int_equal(m.vt_steps[1], 47);
}

static void test_bad_init(void **st)
{
    (void)st;
    pm_t m;
    assert_int_equal(pm_init(&m, 1, 10), NAVCTL_E_P_DIM);
    assert_int_equal(pm_init(&m, 4, 10), NAVCTL_E_P_DIM);
    assert_int_equal(pm_init(&m, 2, 0), NAVCTL_E_P_TURN_DEG);
    assert_int_equal(pm_init(&m, 2, 180), NAVCTL_E_P_TURN_DEG);
    assert_int_equal(pm_init(&m, 2, NAN), NAVCTL_E_P_TURN_DEG);
    assert_int_equal(pm_init(NULL, 2, 10), NAVCTL_E_NULL);
    assert_int_equal(pm_init(&m, 2, 179.99999999999997), NAVCTL_OK);
}

/* pm_configure (config struct) starts the same path as pm_init (its compatibility form). */
static void test_configure_equals_init(void **st)
{
    (void)st;
    pm_config_t c;
    pm_config_default(&c);
    assert_int_equal(c.dim, 2);
    assert_true(c.turn_deg == 10.0);
    pm_t a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    c.dim = 3;
    c.turn_deg = 20.0;
    assert_int_equal(pm_configure(&a, &c), NAVCTL_OK);
    assert_int_equal(pm_init(&b, 3, 20.0), NAVCTL_OK);
    assert_memory_equal(&a, &b, sizeof a);
    c.dim = 4;
    assert_int_equal(pm_configure(&a, &c), NAVCTL_E_P_DIM);
    c.dim = 2;
    c.turn_deg = 180.0;
    assert_int_equal(pm_configure(&a, &c), NAVCTL_E_P_TURN_DEG);
    assert_int_equal(pm_configure(&a, NULL), NAVCTL_E_NULL);
    assert_int_equal(pm_configure(NULL, &c), NAVCTL_E_NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_configure_equals_init),
        cmocka_unit_test(test_empty_path),
        cmocka_unit_test(test_length_sequential_sum),
        cmocka_unit_test(test_straight_path_no_turns),
        cmocka_unit_test(test_right_angle_counts_at_every_threshold),
        cmocka_unit_test(test_threshold_is_strict),
        cmocka_unit_test(test_reversal_counts),
        cmocka_unit_test(test_degenerate_steps_skipped),
        cmocka_unit_test(test_zigzag_counts_each_interior_point),
        cmocka_unit_test(test_min_clearance_and_Q),
        cmocka_unit_test(test_infinite_clearance_allowed_nan_rejected),
        cmocka_unit_test(test_3d_turn),
        cmocka_unit_test(test_vt_overflow),
        cmocka_unit_test(test_iterations_and_vt),
        cmocka_unit_test(test_bad_init),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
