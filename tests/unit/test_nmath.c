/* test_nmath.c - cmocka tests of the portable math (firmware/core/nmath): accuracy on a table of
 * exact references (tests/unit/nmath_ref.h, mpmath) and every special case (C11 Annex F).
 * Runs under valgrind (make test) and in every variant (make test-variants); the 1e5 and 1e6
 * input sweeps against long double libm are bench_nmath (not under valgrind, whose long double
 * is only double). */
#include <float.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "nmath.h"
#include "nmath_ref.h"

/* Documented bound (README): every function below 1 ulp, double and float. */
#define NM_BOUND_ULP 1.0

#define N_OF(a) (sizeof(a) / sizeof((a)[0]))

/* |got - (hi + lo)| in ulps of the type (p bits, minimum exponent emin) at hi. */
static double ulp_err(double got, double hi, double lo, int p, int emin)
{
    if (isinf(hi) || isinf(got)) return got == hi ? 0.0 : INFINITY;
    int e = emin;
    if (hi != 0.0) { frexp(fabs(hi), &e); e -= 1; if (e < emin) e = emin; }
    const double ulp = ldexp(1.0, e - p + 1);
    return fabs((got - hi) - lo) / ulp;
}

typedef double (*fd_t)(double, double);
typedef float (*ff_t)(float, float);
static double d_exp(double x, double y) { (void)y; return nm_exp(x); }
static double d_atan(double x, double y) { (void)y; return nm_atan(x); }
static double d_sin(double x, double y) { (void)y; return nm_sin(x); }
static double d_cos(double x, double y) { (void)y; return nm_cos(x); }
static double d_acos(double x, double y) { (void)y; return nm_acos(x); }
static float f_exp(float x, float y) { (void)y; return nm_expf(x); }
static float f_atan(float x, float y) { (void)y; return nm_atanf(x); }
static float f_sin(float x, float y) { (void)y; return nm_sinf(x); }
static float f_cos(float x, float y) { (void)y; return nm_cosf(x); }
static float f_acos(float x, float y) { (void)y; return nm_acosf(x); }

static void check_table(const char *name, const nm_ref_t *t, size_t n, fd_t fd, ff_t ff)
{
    double worst = 0.0;
    size_t wi = 0;
    for (size_t i = 0; i < n; ++i) {
        double e;
        if (fd) e = ulp_err(fd(t[i].x, t[i].y), t[i].hi, t[i].lo, DBL_MANT_DIG, DBL_MIN_EXP - 1);
        else {
            /* a float reference beyond FLT_MAX must come out as the infinity it rounds to */
            const float hf = (float)t[i].hi;
            const float got = ff((float)t[i].x, (float)t[i].y);
            e = isinf(hf) ? (got == hf ? 0.0 : INFINITY)
                          : ulp_err(got, t[i].hi, t[i].lo, FLT_MANT_DIG, FLT_MIN_EXP - 1);
        }
        if (e > worst) { worst = e; wi = i; }
    }
    printf("  %-5s %-6s %3zu inputs: max %.3f ulp (x = %.17g, y = %.17g)\n", name, fd ? "double" : "float",
           n, worst, t[wi].x, t[wi].y);
    if (!(worst <= NM_BOUND_ULP)) fail_msg("%s: %.3f ulp > bound %.1f", name, worst, NM_BOUND_ULP);
}

static void test_accuracy_double(void **st)
{
    (void)st;
    check_table("exp", NM_REF_EXP_D, N_OF(NM_REF_EXP_D), d_exp, NULL);
    check_table("atan", NM_REF_ATAN_D, N_OF(NM_REF_ATAN_D), d_atan, NULL);
    check_table("pow", NM_REF_POW_D, N_OF(NM_REF_POW_D), nm_pow, NULL);
    check_table("sin", NM_REF_SIN_D, N_OF(NM_REF_SIN_D), d_sin, NULL);
    check_table("cos", NM_REF_COS_D, N_OF(NM_REF_COS_D), d_cos, NULL);
    check_table("acos", NM_REF_ACOS_D, N_OF(NM_REF_ACOS_D), d_acos, NULL);
}

static void test_accuracy_float(void **st)
{
    (void)st;
    check_table("exp", NM_REF_EXP_F, N_OF(NM_REF_EXP_F), NULL, f_exp);
    check_table("atan", NM_REF_ATAN_F, N_OF(NM_REF_ATAN_F), NULL, f_atan);
    check_table("pow", NM_REF_POW_F, N_OF(NM_REF_POW_F), NULL, nm_powf);
    check_table("sin", NM_REF_SIN_F, N_OF(NM_REF_SIN_F), NULL, f_sin);
    check_table("cos", NM_REF_COS_F, N_OF(NM_REF_COS_F), NULL, f_cos);
    check_table("acos", NM_REF_ACOS_F, N_OF(NM_REF_ACOS_F), NULL, f_acos);
}

/* Same value including the sign of zero; any NaN equals any NaN. */
#define assert_same(got, want)                                                                 \
    do {                                                                                       \
        const double g_ = (double)(got), w_ = (double)(want);                                  \
        if (!((isnan(g_) && isnan(w_)) ||                                                      \
              (g_ == w_ && signbit(g_) == signbit(w_)))) {                                     \
            print_error("%s = %.17g, want %.17g\n", #got, g_, w_);                           \
            fail();                                                                            \
        }                                                                                      \
    } while (0)

static const double DMIN_SUB = 4.9406564584124654e-324;
static const float FMIN_SUB = 1.40129846e-45f;

static void test_exp_special(void **st)
{
    (void)st;
    assert_same(nm_exp(0.0), 1.0);
    assert_same(nm_exp(-0.0), 1.0);
    assert_same(nm_exp(INFINITY), INFINITY);
    assert_same(nm_exp(-INFINITY), 0.0);
    assert_same(nm_exp(NAN), NAN);
    assert_same(nm_exp(DMIN_SUB), 1.0);
    assert_same(nm_exp(710.0), INFINITY);               /* overflow */
    assert_same(nm_exp(709.78271289338397), 1.7976931348622732e308); /* just below DBL_MAX */
    assert_same(nm_exp(-746.0), 0.0);                   /* underflow */
    assert_true(nm_exp(-745.0) > 0.0 && nm_exp(-745.0) < 1e-322); /* subnormal result */
    assert_same(nm_exp(1.0), 2.7182818284590451);
    assert_same(nm_expf(0.0f), 1.0f);
    assert_same(nm_expf(-0.0f), 1.0f);
    assert_same(nm_expf(INFINITY), INFINITY);
    assert_same(nm_expf(-INFINITY), 0.0f);
    assert_same(nm_expf(NAN), NAN);
    assert_same(nm_expf(FMIN_SUB), 1.0f);
    assert_same(nm_expf(89.0f), INFINITY);
    assert_same(nm_expf(-105.0f), 0.0f);
    assert_true(nm_expf(-100.0f) > 0.0f && nm_expf(-100.0f) < FLT_MIN);
    assert_same(nm_expf(1.0f), 2.71828175f);
}

static void test_atan_special(void **st)
{
    (void)st;
    assert_same(nm_atan(0.0), 0.0);
    assert_same(nm_atan(-0.0), -0.0);
    assert_same(nm_atan(DMIN_SUB), DMIN_SUB);
    assert_same(nm_atan(-DMIN_SUB), -DMIN_SUB);
    assert_same(nm_atan(INFINITY), 1.5707963267948966);
    assert_same(nm_atan(-INFINITY), -1.5707963267948966);
    assert_same(nm_atan(DBL_MAX), 1.5707963267948966);
    assert_same(nm_atan(NAN), NAN);
    assert_same(nm_atan(1.0), 0.78539816339744828);
    assert_same(nm_atanf(0.0f), 0.0f);
    assert_same(nm_atanf(-0.0f), -0.0f);
    assert_same(nm_atanf(FMIN_SUB), FMIN_SUB);
    assert_same(nm_atanf(INFINITY), 1.57079637f);
    assert_same(nm_atanf(-FLT_MAX), -1.57079637f);
    assert_same(nm_atanf(NAN), NAN);
    assert_same(nm_atanf(1.0f), 0.785398185f);
}

static void test_sin_cos_special(void **st)
{
    (void)st;
    assert_same(nm_sin(0.0), 0.0);
    assert_same(nm_sin(-0.0), -0.0);
    assert_same(nm_sin(DMIN_SUB), DMIN_SUB);
    assert_same(nm_sin(-DMIN_SUB), -DMIN_SUB);
    assert_same(nm_sin(INFINITY), NAN);
    assert_same(nm_sin(-INFINITY), NAN);
    assert_same(nm_sin(NAN), NAN);
    assert_same(nm_cos(0.0), 1.0);
    assert_same(nm_cos(-0.0), 1.0);
    assert_same(nm_cos(DMIN_SUB), 1.0);
    assert_same(nm_cos(INFINITY), NAN);
    assert_same(nm_cos(NAN), NAN);
    /* sin and cos of huge arguments (Payne-Hanek): known correctly rounded values */
    assert_same(nm_sin(1e22), -0.85220084976718879);
    assert_same(nm_cos(1e22), 0.52321478539513899);
    assert_true(fabs(nm_sin(DBL_MAX)) <= 1.0 && fabs(nm_cos(DBL_MAX)) <= 1.0);
    assert_same(nm_sin(-1e22), 0.85220084976718879);
    assert_same(nm_sinf(0.0f), 0.0f);
    assert_same(nm_sinf(-0.0f), -0.0f);
    assert_same(nm_sinf(FMIN_SUB), FMIN_SUB);
    assert_same(nm_sinf(INFINITY), NAN);
    assert_same(nm_sinf(NAN), NAN);
    assert_same(nm_cosf(0.0f), 1.0f);
    assert_same(nm_cosf(-INFINITY), NAN);
    assert_same(nm_cosf(NAN), NAN);
    assert_true(fabsf(nm_sinf(FLT_MAX)) <= 1.0f && fabsf(nm_cosf(FLT_MAX)) <= 1.0f);
}

static void test_acos_special(void **st)
{
    (void)st;
    assert_same(nm_acos(1.0), 0.0);
    assert_same(nm_acos(-1.0), 3.1415926535897931);
    assert_same(nm_acos(0.0), 1.5707963267948966);
    assert_same(nm_acos(-0.0), 1.5707963267948966);
    assert_same(nm_acos(1.0000000000000002), NAN);
    assert_same(nm_acos(-1.0000000000000002), NAN);
    assert_same(nm_acos(INFINITY), NAN);
    assert_same(nm_acos(NAN), NAN);
    assert_same(nm_acos(0.5), 1.0471975511965979);
    assert_same(nm_acosf(1.0f), 0.0f);
    assert_same(nm_acosf(-1.0f), 3.14159274f);
    assert_same(nm_acosf(0.0f), 1.57079637f);
    assert_same(nm_acosf(1.00000012f), NAN);
    assert_same(nm_acosf(-INFINITY), NAN);
    assert_same(nm_acosf(NAN), NAN);
}

static void test_ceil_fabs(void **st)
{
    (void)st;
    const double dc[][2] = {
        { 0.0, 0.0 }, { -0.0, -0.0 }, { 0.5, 1.0 }, { -0.5, -0.0 }, { 1.0, 1.0 }, { 1.5, 2.0 },
        { -1.5, -1.0 }, { 4503599627370495.5, 4503599627370496.0 }, { -4503599627370495.5, -4503599627370495.0 },
        { 9007199254740993.0, 9007199254740993.0 }, { 1e300, 1e300 }, { DMIN_SUB, 1.0 },
        { -DMIN_SUB, -0.0 }, { INFINITY, INFINITY }, { -INFINITY, -INFINITY }, { 2.0000000000000004, 3.0 },
    };
    for (size_t i = 0; i < N_OF(dc); ++i) assert_same(nm_ceil(dc[i][0]), dc[i][1]);
    assert_same(nm_ceil(NAN), NAN);
    const float fc[][2] = {
        { 0.0f, 0.0f }, { -0.0f, -0.0f }, { 0.5f, 1.0f }, { -0.5f, -0.0f }, { 1.5f, 2.0f }, { -1.5f, -1.0f },
        { 8388607.5f, 8388608.0f }, { 16777215.0f, 16777215.0f }, { 3e38f, 3e38f }, { FMIN_SUB, 1.0f },
        { -FMIN_SUB, -0.0f }, { INFINITY, INFINITY }, { 1.00000012f, 2.0f },
    };
    for (size_t i = 0; i < N_OF(fc); ++i) assert_same(nm_ceilf(fc[i][0]), fc[i][1]);
    assert_same(nm_ceilf(NAN), NAN);
    assert_same(nm_fabs(-0.0), 0.0);
    assert_same(nm_fabs(-2.5), 2.5);
    assert_same(nm_fabs(-INFINITY), INFINITY);
    assert_same(nm_fabs(-DMIN_SUB), DMIN_SUB);
    assert_true(isnan(nm_fabs(-NAN)) && !signbit(nm_fabs(-NAN)));
    assert_same(nm_fabsf(-0.0f), 0.0f);
    assert_same(nm_fabsf(-FLT_MAX), FLT_MAX);
    assert_true(isnan(nm_fabsf(-NAN)) && !signbit(nm_fabsf(-NAN)));
}

/* C11 F.10.4.4, in order; the same list for float. */
typedef struct { double x, y, want; } pow_case_t;
static const pow_case_t POW_CASES[] = {
    { 0.0, -3.0, INFINITY }, { -0.0, -3.0, -INFINITY },          /* pole, odd y < 0 */
    { 0.0, -2.0, INFINITY }, { -0.0, -2.0, INFINITY }, { -0.0, -0.5, INFINITY },
    { 0.0, -INFINITY, INFINITY }, { -0.0, -INFINITY, INFINITY },
    { 0.0, 3.0, 0.0 }, { -0.0, 3.0, -0.0 },                      /* odd y > 0 */
    { 0.0, 2.0, 0.0 }, { -0.0, 2.0, 0.0 }, { -0.0, 0.5, 0.0 }, { -0.0, INFINITY, 0.0 },
    { -1.0, INFINITY, 1.0 }, { -1.0, -INFINITY, 1.0 },
    { 1.0, NAN, 1.0 }, { 1.0, INFINITY, 1.0 }, { 1.0, -3.5, 1.0 },
    { NAN, 0.0, 1.0 }, { NAN, -0.0, 1.0 }, { INFINITY, 0.0, 1.0 }, { -7.0, -0.0, 1.0 },
    { -2.0, 0.5, NAN }, { -3.0, -1.5, NAN },                     /* finite x < 0, non-integer y */
    { 0.5, -INFINITY, INFINITY }, { -0.5, -INFINITY, INFINITY }, { 2.0, -INFINITY, 0.0 }, { -2.0, -INFINITY, 0.0 },
    { 0.5, INFINITY, 0.0 }, { -0.5, INFINITY, 0.0 }, { 2.0, INFINITY, INFINITY }, { -2.0, INFINITY, INFINITY },
    { -INFINITY, -3.0, -0.0 }, { -INFINITY, -2.0, 0.0 }, { -INFINITY, -0.5, 0.0 },
    { -INFINITY, 3.0, -INFINITY }, { -INFINITY, 2.0, INFINITY }, { -INFINITY, 0.5, INFINITY },
    { INFINITY, -1.0, 0.0 }, { INFINITY, 0.5, INFINITY },
    { NAN, 1.0, NAN }, { 2.0, NAN, NAN }, { NAN, NAN, NAN },
    { -2.0, 3.0, -8.0 }, { -2.0, 2.0, 4.0 }, { -2.0, -1.0, -0.5 }, { 2.0, 10.0, 1024.0 },
    { 10.0, 2.0, 100.0 }, { 9.0, 0.5, 3.0 }, { 0.25, -0.5, 2.0 }, { 3.0, 1.0, 3.0 },
    { 2.0, 2000.0, INFINITY }, { -2.0, 2001.0, -INFINITY }, { 2.0, -2000.0, 0.0 }, { -2.0, -2001.0, -0.0 },
    { 2.0, -1074.0, 4.9406564584124654e-324 }, { 2.0, 1023.0, 8.98846567431158e307 },
};

static void test_pow_special(void **st)
{
    (void)st;
    for (size_t i = 0; i < N_OF(POW_CASES); ++i) {
        const pow_case_t *c = &POW_CASES[i];
        const double got = nm_pow(c->x, c->y);
        if (!((isnan(got) && isnan(c->want)) || (got == c->want && signbit(got) == signbit(c->want))))
            fail_msg("pow(%g, %g) = %.17g, want %.17g", c->x, c->y, got, c->want);
        /* float: the same cases, except the two whose double results are out of float's range */
        if (fabs(c->want) > 0.0 && (fabs(c->want) < FLT_MIN || (fabs(c->want) > FLT_MAX && !isinf(c->want)))) continue;
        if (fabs(c->y) >= 1000.0 && isfinite(c->y)) continue;
        const float gf = nm_powf((float)c->x, (float)c->y);
        const float wf = (float)c->want;
        if (!((isnan(gf) && isnan(wf)) || (gf == wf && signbit(gf) == signbit(wf))))
            fail_msg("powf(%g, %g) = %.9g, want %.9g", c->x, c->y, (double)gf, (double)wf);
    }
    /* subnormal bases, huge integer exponents (even beyond 2^53 / 2^24) */
    assert_same(nm_pow(DMIN_SUB, 0.5), 2.2227587494850775e-162);
    assert_same(nm_pow(-1.0, 1e300), 1.0);
    assert_same(nm_pow(-0.5, 1e300), 0.0);
    assert_same(nm_pow(-2.0, 9007199254740993.0 * 2.0), INFINITY);
    assert_same(nm_powf(FMIN_SUB, 0.5f), 3.74339207e-23f);
    assert_same(nm_powf(-1.0f, 3e38f), 1.0f);
    assert_same(nm_powf(2.0f, 130.0f), INFINITY);
    assert_same(nm_powf(-2.0f, 129.0f), -INFINITY);
    assert_same(nm_powf(2.0f, -149.0f), FMIN_SUB);
    assert_same(nm_powf(-2.0f, -149.0f), -FMIN_SUB);
    /* the planner's uses: pow(r, 2) and pow(r, 1) */
    assert_same(nm_pow(1.25, 1.0), 1.25);
    assert_same(nm_pow(1.25, 2.0), 1.5625);
    assert_same(nm_powf(1.25f, 2.0f), 1.5625f);
}

/* Deterministic: the same bits on a second call (no hidden state). */
static void test_repeatable(void **st)
{
    (void)st;
    double acc1 = 0.0, acc2 = 0.0;
    for (int pass = 0; pass < 2; ++pass) {
        double acc = 0.0;
        for (int i = 1; i <= 200; ++i) {
            const double x = (double)i * 0.37 - 30.0;
            acc += nm_exp(x * 0.1) + nm_atan(x) + nm_sin(x) + nm_cos(x) + nm_pow(fabs(x) + 0.5, 1.7) +
                   nm_acos(x / 75.0) + (double)(nm_expf((float)x * 0.1f) + nm_sinf((float)x));
        }
        if (pass == 0) acc1 = acc; else acc2 = acc;
    }
    assert_memory_equal(&acc1, &acc2, sizeof acc1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_accuracy_double),
        cmocka_unit_test(test_accuracy_float),
        cmocka_unit_test(test_exp_special),
        cmocka_unit_test(test_atan_special),
        cmocka_unit_test(test_sin_cos_special),
        cmocka_unit_test(test_acos_special),
        cmocka_unit_test(test_ceil_fabs),
        cmocka_unit_test(test_pow_special),
        cmocka_unit_test(test_repeatable),
    };
    return cmocka_run_group_tests_name("nmath", tests, NULL, NULL);
}
