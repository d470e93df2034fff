/* test_geometry.c - cmocka tests of the simulators' world geometry (sil/sim/geometry) and of the
 * scenario loader's endpoint check (firmware/ports/linux/scenario), one behaviour each (moved
 * from test_apf.c with the code they test). */
#include <float.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "geometry.h"
#include "scenario.h"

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

/* Exact equality of doubles, printing both on failure. */
#define assert_double_eq(a, b)                                                                 \
    do {                                                                                       \
        double a_ = (double)(a), b_ = (double)(b);                                             \
        if (!(a_ == b_)) {                                                                     \
            print_error("%.17g != %.17g\n", a_, b_);                                           \
            fail();                                                                            \
        }                                                                                      \
    } while (0)

/* ------------------------------------------------------------------ cylinders */
static const scenario_cylinder_t CYL = {10, 20, 2, 0, 5};

static void test_cylinder_source_outside(void **st)
{
    (void)st;
    const double X[3] = {13, 24, 7}; /* q = 5 > r, above the top */
    double s[3];
    geom_cylinder_source(&CYL, X, s);
    assert_double_eq(s[0], 10 + (2.0 * 3) / 5);
    assert_double_eq(s[1], 20 + (2.0 * 4) / 5);
    assert_double_eq(s[2], 5);
    const double Y[3] = {10.5, 20, 6}; /* above the cap, q <= r */
    geom_cylinder_source(&CYL, Y, s);
    assert_double_eq(s[0], 10.5);
    assert_double_eq(s[1], 20);
    assert_double_eq(s[2], 5);
    assert_false(scenario_cylinder_inside(&CYL, X));
    assert_double_eq(geom_cylinder_clearance(&CYL, X), sqrt(3.0 * 3.0 + 2.0 * 2.0));
    assert_double_eq(geom_cylinder_clearance(&CYL, Y), 1.0);
}

static void test_cylinder_source_on_surface(void **st)
{
    (void)st;
    const double X[3] = {12, 20, 1}; /* q = r: inside (surface included) */
    double s[3];
    assert_true(scenario_cylinder_inside(&CYL, X));
    geom_cylinder_source(&CYL, X, s);
    assert_double_eq(s[0], 12 - 1e-9);
    assert_double_eq(s[1], 20);
    assert_double_eq(s[2], 1);
    assert_double_eq(geom_cylinder_clearance(&CYL, X), 0.0);
}

static void test_cylinder_source_inside(void **st)
{
    (void)st;
    const double X[3] = {10, 21.5, 2}; /* q = 1.5, n_out (0, 1, 0) */
    double s[3];
    geom_cylinder_source(&CYL, X, s);
    assert_double_eq(s[0], 10);
    assert_double_eq(s[1], 21.5 - 0.5);
    assert_double_eq(s[2], 2);
    /* force from it points outwards (+y) */
    assert_true(X[1] - s[1] > 0);
    assert_double_eq(geom_cylinder_clearance(&CYL, X), -0.5);
    const double Z[3] = {10, 20.5, 4.5}; /* near the top: max(dr, dz) = max(-1.5, -0.5) */
    assert_double_eq(geom_cylinder_clearance(&CYL, Z), -0.5);
}

static void test_cylinder_source_on_axis(void **st)
{
    (void)st;
    const double X[3] = {10, 20, 3}; /* q = 0: n_out = (1, 0, 0) */
    double s[3];
    geom_cylinder_source(&CYL, X, s);
    assert_double_eq(s[0], 10 - 2.0);
    assert_double_eq(s[1], 20);
    assert_double_eq(s[2], 3);
    assert_double_eq(geom_cylinder_clearance(&CYL, X), -2.0);
}

static void test_endpoint_check(void **st)
{
    (void)st;
    const double pts[4] = {1, 1, 2, 2};
    const double a[2] = {1 + 5e-10, 1}, b[2] = {1 + 2e-9, 1};
    size_t bad = 99;
    assert_false(scenario_endpoint_ok(2, a, pts, 2, NULL, 0, &bad));
    assert_int_equal(bad, 0);
    assert_true(scenario_endpoint_ok(2, b, pts, 2, NULL, 0, &bad));
    const double in[3] = {11, 20, 5}, out[3] = {11, 20, 5.0000001};
    assert_false(scenario_endpoint_ok(3, in, NULL, 0, &CYL, 1, &bad));
    assert_int_equal(bad, 0);
    assert_true(scenario_endpoint_ok(3, out, NULL, 0, &CYL, 1, &bad));
    assert_double_eq(geom_point_clearance(2, b, pts + 2), sqrt((1 + 2e-9 - 2) * (1 + 2e-9 - 2) + 1.0));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cylinder_source_outside),
        cmocka_unit_test(test_cylinder_source_on_surface),
        cmocka_unit_test(test_cylinder_source_inside),
        cmocka_unit_test(test_cylinder_source_on_axis),
        cmocka_unit_test(test_endpoint_check),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
