/* test_apf.c - cmocka tests of the APF planner (firmware/core/apf), one behaviour each. */
#include <float.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "apf.h"
#include "pathmetrics.h"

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

/* ------------------------------------------------------------------ helpers */
/* Field-by-field equality of two planner states (memcmp would read struct padding). */
static bool cfg_equal(const apf_config_t *a, const apf_config_t *b)
{
    const double x[] = {a->kappa, a->beta, a->Po, a->step, a->alpha, a->d, a->n, a->lm_ratio,
                        a->lm_cos, a->vt_turn_deg, a->vt_timeout, a->goal_tol, a->turn_deg};
    const double y[] = {b->kappa, b->beta, b->Po, b->step, b->alpha, b->d, b->n, b->lm_ratio,
                        b->lm_cos, b->vt_turn_deg, b->vt_timeout, b->goal_tol, b->turn_deg};
    if (memcmp(x, y, sizeof x) != 0) return false;
    return a->method == b->method && a->dim == b->dim && a->J == b->J && a->vt_side == b->vt_side;
}

static void assert_state_equal(const apf_t *a, const apf_t *b)
{
    assert_true(cfg_equal(&a->cfg, &b->cfg));
    assert_memory_equal(a->start, b->start, sizeof a->start);
    assert_memory_equal(a->goal, b->goal, sizeof a->goal);
    assert_memory_equal(a->G, b->G, sizeof a->G);
    assert_int_equal(a->lifetime, b->lifetime);
    assert_int_equal(a->j, b->j);
    assert_int_equal(a->n_vt, b->n_vt);
    assert_int_equal(a->g_active, b->g_active);
    assert_int_equal(a->configured, b->configured);
    assert_int_equal(a->has_task, b->has_task);
    assert_int_equal(a->finished, b->finished);
    assert_int_equal(a->status, b->status);
}
static apf_config_t cfg2(apf_method_t m)
{
    apf_config_t c;
    apf_config_default(&c);
    c.method = m;
    c.dim = 2;
    c.kappa = 1;
    c.beta = 1;
    c.Po = 2;
    c.step = 0.5;
    c.J = 100;
    return c;
}

static void setup_task(apf_t *p, const apf_config_t *c, double sx, double sy, double gx, double gy)
{
    assert_int_equal(apf_configure(p, c), NAVCTL_OK);
    const double s[2] = {sx, sy}, g[2] = {gx, gy};
    assert_int_equal(apf_set_task(p, s, g), NAVCTL_OK);
}

/* One pass at X with the given sources (2D: [2] ignored). */
static apf_step_out_t step_at(apf_t *p, double x, double y, const double (*src)[3], size_t n)
{
    apf_step_out_t o;
    const double X[2] = {x, y};
    assert_int_equal(apf_step(p, X, src, n, &o), NAVCTL_OK);
    return o;
}

/* ------------------------------------------------------------------ forces */
static void test_attraction_traditional(void **st)
{
    (void)st;
    apf_t p;
    apf_config_t c = cfg2(APF_TRADITIONAL);
    c.kappa = 2;
    setup_task(&p, &c, 1, 2, 4, 6);
    apf_step_out_t o = step_at(&p, 1, 2, NULL, 0);
    /* F = -kappa*(X - Xg) = -2*(-3, -4) = (6, 8); |F| = 10; next = X + 0.5*F/10 */
    assert_double_eq(o.F[0], 6.0);
    assert_double_eq(o.F[1], 8.0);
    assert_double_eq(o.next[0], 1.0 + (0.5 * 6.0) / 10.0);
    assert_double_eq(o.next[1], 2.0 + (0.5 * 8.0) / 10.0);
    assert_int_equal(o.status, APF_MOVING);
    assert_int_equal(o.j, 1);
}

static void test_attraction_gnron_inside_d(void **st)
{
    (void)st;
    apf_t p;
    apf_config_t c = cfg2(APF_GNRON);
    c.kappa = 2;
    c.d = 5; /* r = 5 <= d: linear */
    setup_task(&p, &c, 1, 2, 4, 6);
    apf_step_out_t o = step_at(&p, 1, 2, NULL, 0);
    assert_double_eq(o.F[0], 6.0);
    assert_double_eq(o.F[1], 8.0);
}

static void test_attraction_gnron_outside_d(void **st)
{
    (void)st;
    apf_t p;
    apf_config_t c = cfg2(APF_GNRON);
    c.kappa = 2;
    c.d = 1; /* r = 5 > d: ((-d*kappa)*D)/r = (-2*(-3, -4))/5 */
    setup_task(&p, &c, 1, 2, 4, 6);
    apf_step_out_t o = step_at(&p, 1, 2, NULL, 0);
    assert_double_eq(o.F[0], 6.0 / 5.0);
    assert_double_eq(o.F[1], 8.0 / 5.0);
}

static void test_repulsion_traditional(void **st)
{
    (void)st;
    apf_t p;
    apf_config_t c = cfg2(APF_TRADITIONAL);
    /* X = 0, goal (1, 0): Fatt = (1, 0). Source (0, 1): rho = 1, w = 1 - 1/2, m1 = 0.5,
     * Frep = 0.5*(0 - 0, 0 - 1)/1 = (0, -0.5). */
    setup_task(&p, &c, 0, 0, 1, 0);
    const double src[1][3] = {{0, 1, 0}};
    apf_step_out_t o = step_at(&p, 0, 0, src, 1);
    assert_double_eq(o.F[0], 1.0);
    assert_double_eq(o.F[1], -0.5);
}

static void test_repulsion_gnron_n2(void **st)
{
    (void)st;
    apf_t p;
    apf_config_t c = cfg2(APF_GNRON);
    /* goal (2, 0): rho_g = 2, Fatt = (2, 0) (r = 2 <= d = Po = 2). Source (0, 1): rho = 1,
     * w = 0.5, m1 = 0.5*2^2 = 2 -> (0, -2); m2 = ((0.5*2)*1*0.5*0.5)*2^1 = 0.5 ->
     * 0.5*(2, 0)/2 = (0.5, 0). F = (2.5, -2). */
    setup_task(&p, &c, 0, 0, 2, 0);
    const double src[1][3] = {{0, 1, 0}};
    apf_step_out_t o = step_at(&p, 0, 0, src, 1);
    assert_double_eq(o.F[0], 2.5);
    assert_double_eq(o.F[1], -2.0);
}

static void test_repulsion_gnron_n3(void **st)
{
    (void)st;
    apf_t p;
    apf_config_t c = cfg2(APF_GNRON);
    c.n = 3;
    /* m1 = 0.5*2^3 = 4 -> (0, -4); m2 = ((0.5*3)*1*0.25)*2^2 = 1.5 -> (1.5, 0); Fatt (2, 0) */
    setup_task(&p, &c, 0, 0, 2, 0);
    const double src[1][3] = {{0, 1, 0}};
    apf_step_out_t o = step_at(&p, 0, 0, src, 1);
    assert_double_eq(o.F[0], 3.5);
    assert_double_eq(o.F[1], -4.0);
}

static void test_repulsion_3d(void **st)
{
    (void)st;
    apf_t p;
    apf_config_t c = cfg2(APF_TRADITIONAL);
    c.dim = 3;
    assert_int_equal(apf_configure(&p, &c), NAVCTL_OK);
    const double s[3] = {0, 0, 0}, g[3] = {0, 0, 1};
    assert_int_equal(apf_set_task(&p, s, g), NAVCTL_OK);
    /* Fatt = (0, 0, 1); source (0, 0, -1): rho 1, m1 0.5 -> (0, 0, 0.5) */
    const double src[1][3] = {{0, 0, -1}};
    apf_step_out_t o;
    assert_int_equal(apf_step(&p, s, src, 1, &o), NAVCTL_OK);
    assert_double_eq(o.F[0], 0.0);
    assert_double_eq(o.F[1], 0.0);
    assert_double_eq(o.F[2], 1.5);
    assert_double_eq(o.next[2], 0.5);
}

static void test_source_beyond_Po_ignored_and_at_Po_zero(void **st)
{
    (void)st;
    apf_t p;
    apf_config_t c = cfg2(APF_GNRON);
    setup_task(&p, &c, 0, 0, 1, 0);
    /* rho = Po exactly: w = 0, adds 0; rho = nextafter(Po): not counted */
    const double src[2][3] = {{0, 2, 0}, {0, -nextafter(2.0, 3.0), 0}};
    apf_step_out_t o = step_at(&p, 0, 0, src, 2);
    assert_double_eq(o.F[0], 1.0);
    assert_double_eq(o.F[1], 0.0);
}

static void test_robot_on_obstacle_point_finite(void **st)
{
    (void)st;
    for (int m = 0; m < 4; m++) {
        apf_t p;
        apf_config_t c = cfg2((apf_method_t)m);
        setup_task(&p, &c, 0, 0, 1, 1);
        const double src[1][3] = {{0, 0, 0}};
        apf_step_out_t o = step_at(&p, 0, 0, src, 1);
        assert_true(isfinite(o.next[0]) && isfinite(o.next[1]));
        assert_true(isfinite(o.F[0]) && isfinite(o.F[1]));
        assert_int_equal(o.status, APF_MOVING);
    }
}

/* ------------------------------------------------------------------ local minimum */
/* conv_vt at X = 0, goal (2, 0), d = 10: Fatt = (2, 0); one source (1, 0) with n = 0:
 * Frep = (-(beta*0.5), 0) (rho 1, Po 2). */
static apf_step_out_t lm_case(double beta, double lm_ratio, double lm_cos)
{
    apf_t p;
    apf_config_t c = cfg2(APF_CONV_VT);
    c.d = 10;
    c.n = 0;
    c.beta = beta;
    c.lm_ratio = lm_ratio;
    c.lm_cos = lm_cos;
    setup_task(&p, &c, 0, 0, 2, 0);
    const double src[1][3] = {{1, 0, 0}};
    return step_at(&p, 0, 0, src, 1);
}

static void test_local_min_ratio_boundary(void **st)
{
    (void)st;
    /* beta 2: |Frep| = 1, ratio |2 - 1|/2 = 0.5 exactly; the test is strict (<) */
    assert_false(lm_case(2, 0.5, -0.9).vt_created);
    assert_true(lm_case(2, nextafter(0.5, 1.0), -0.9).vt_created);
}

static void test_local_min_cos_boundary(void **st)
{
    (void)st;
    /* forces opposed: cos = -1 exactly; the test is inclusive (<=) */
    assert_true(lm_case(2, 0.6, -1.0).vt_created);
    /* an oblique source: compute the cosine as SPEC does, then test both sides of it */
    double O[2] = {0.6, -0.7};
    double d0 = 0 - O[0], d1 = 0 - O[1];
    double rho = sqrt(d0 * d0 + d1 * d1);
    double w = 1.0 / rho - 1.0 / 2.0;
    double m1 = ((2.0 * w) / (rho * rho)) * pow(2.0, 0.0);
    double fr0 = 0 + (m1 * d0) / rho, fr1 = 0 + (m1 * d1) / rho;
    double na = sqrt(2.0 * 2.0 + 0.0 * 0.0), nr = sqrt(fr0 * fr0 + fr1 * fr1);
    double cosv = (2.0 * fr0 + 0.0 * fr1) / (na * nr);
    for (int k = 0; k < 2; k++) {
        apf_t p;
        apf_config_t c = cfg2(APF_CONV_VT);
        c.d = 10;
        c.n = 0;
        c.beta = 2;
        c.lm_ratio = 100;
        c.lm_cos = k == 0 ? cosv : nextafter(cosv, -2.0);
        setup_task(&p, &c, 0, 0, 2, 0);
        const double src[1][3] = {{O[0], O[1], 0}};
        apf_step_out_t o = step_at(&p, 0, 0, src, 1);
        assert_int_equal(o.vt_created, k == 0);
    }
}

static void test_local_min_false_when_no_repulsion(void **st)
{
    (void)st;
    /* beta 0: |Frep| = 0 -> false, however loose the thresholds */
    assert_false(lm_case(0, 100, 1.0).vt_created);
}

static void test_no_vt_for_gnron(void **st)
{
    (void)st;
    apf_t p;
    apf_config_t c = cfg2(APF_GNRON);
    c.d = 10;
    c.n = 0;
    c.beta = 2;
    c.lm_ratio = 100;
    c.lm_cos = 1;
    setup_task(&p, &c, 0, 0, 2, 0);
    const double src[1][3] = {{1, 0, 0}};
    apf_step_out_t o = step_at(&p, 0, 0, src, 1);
    assert_false(o.vt_created);
    assert_false(o.vt_active);
}

/* ------------------------------------------------------------------ virtual targets */
/* Local minimum at X = (x, y) with the goal 2 ahead in +x and a source 1 ahead. */
static apf_step_out_t vt_case(apf_method_t m, apf_side_t side, double x, double y, double turn)
{
    apf_t p;
    apf_config_t c = cfg2(m);
    c.d = 10;
    c.n = 0;
    c.beta = 2;
    c.lm_ratio = 0.6;
    c.vt_side = side;
    c.vt_turn_deg = turn;
    c.alpha = 0.3;
    setup_task(&p, &c, x, y, x + 2, y);
    const double src[1][3] = {{x + 1, y, 0}};
    apf_step_out_t o = step_at(&p, x, y, src, 1);
    assert_true(o.vt_created);
    assert_true(o.vt_active);
    return o;
}

static void test_vt_conventional_ccw(void **st)
{
    (void)st;
    /* a = (1, 0), perp = (-0, 1): G = X + Po*e = (0, 2) */
    apf_step_out_t o = vt_case(APF_CONV_VT, APF_SIDE_CCW, 0, 0, 90);
    assert_double_eq(o.vt[0], 0.0);
    assert_double_eq(o.vt[1], 2.0);
}

static void test_vt_conventional_cw(void **st)
{
    (void)st;
    apf_step_out_t o = vt_case(APF_CONV_VT, APF_SIDE_CW, 0, 0, 90);
    assert_double_eq(o.vt[0], 0.0);
    assert_double_eq(o.vt[1], -2.0);
}

static void test_vt_exponential_both_sides(void **st)
{
    (void)st;
    const double x = 1.0, y = 0.5, Po = 2.0, alpha = 0.3, pi = NAVCTL_PI;
    for (int s = 0; s < 2; s++) {
        apf_step_out_t o = vt_case(APF_EXP_VT, (apf_side_t)s, x, y, 90);
        double e0 = -0.0, e1 = s == 0 ? 1.0 : -1.0;
        if (s == 1) e0 = 0.0;
        double g0 = x + ((Po * e0) * exp(atan(pi * fabs(x)))) * alpha;
        double g1 = y + ((Po * e1) * exp(atan(pi * fabs(y)))) * alpha;
        assert_double_eq(o.vt[0], g0);
        assert_double_eq(o.vt[1], g1);
        assert_close(o.vt[1], y + (s == 0 ? 1 : -1) * Po * alpha * exp(atan(pi * 0.5)), 1e-15, 0);
    }
}

static void test_vt_turn_angle(void **st)
{
    (void)st;
    /* vt_turn_deg 45: e = cos(45)*a + sin(45)*perp, normalised: about (0.7071, 0.7071) */
    apf_step_out_t o = vt_case(APF_CONV_VT, APF_SIDE_CCW, 0, 0, 45);
    assert_close(o.vt[0], 2.0 * sqrt(0.5), 1e-15, 1e-15);
    assert_close(o.vt[1], 2.0 * sqrt(0.5), 1e-15, 1e-15);
}

static void test_vt_3d_vertical_attraction(void **st)
{
    (void)st;
    /* 3D, attraction straight up: |h| = 0 -> perp = (1, 0, 0); G = X + Po*(1, 0, 0) */
    apf_t p;
    apf_config_t c = cfg2(APF_CONV_VT);
    c.dim = 3;
    c.d = 10;
    c.n = 0;
    c.beta = 2;
    c.lm_ratio = 0.6;
    assert_int_equal(apf_configure(&p, &c), NAVCTL_OK);
    const double s[3] = {0, 0, 0}, g[3] = {0, 0, 2};
    assert_int_equal(apf_set_task(&p, s, g), NAVCTL_OK);
    const double src[1][3] = {{0, 0, 1}};
    apf_step_out_t o;
    assert_int_equal(apf_step(&p, s, src, 1, &o), NAVCTL_OK);
    assert_true(o.vt_created);
    assert_double_eq(o.vt[0], 2.0);
    assert_double_eq(o.vt[1], 0.0);
    assert_double_eq(o.vt[2], 0.0);
}

static void test_vt_3d_horizontal_attraction(void **st)
{
    (void)st;
    /* 3D, attraction along +x: h = (-0, 1, 0), G = X + Po*(0, 1, 0); cw: (0, -1, 0) */
    for (int side = 0; side < 2; side++) {
        apf_t p;
        apf_config_t c = cfg2(APF_CONV_VT);
        c.dim = 3;
        c.d = 10;
        c.n = 0;
        c.beta = 2;
        c.lm_ratio = 0.6;
        c.vt_side = (apf_side_t)side;
        assert_int_equal(apf_configure(&p, &c), NAVCTL_OK);
        const double s[3] = {0, 0, 5}, g[3] = {2, 0, 5};
        assert_int_equal(apf_set_task(&p, s, g), NAVCTL_OK);
        const double src[1][3] = {{1, 0, 5}};
        apf_step_out_t o;
        assert_int_equal(apf_step(&p, s, src, 1, &o), NAVCTL_OK);
        assert_true(o.vt_created);
        assert_double_eq(o.vt[0], 0.0);
        assert_double_eq(o.vt[1], side == 0 ? 2.0 : -2.0);
        assert_double_eq(o.vt[2], 5.0);
    }
}

/* conv_vt, Po 0.9, l 0.3, vt_timeout 3: |G - X| = 0.9, (3*0.9)/0.3 = 9.000000000000002
 * in double: a bare ceil gives 10, the guarded rule ceil(v - 1e-9) gives 9. */
static void lifetime_case(apf_t *p, double timeout)
{
    apf_config_t c = cfg2(APF_CONV_VT);
    c.Po = 0.9;
    c.step = 0.3;
    c.n = 0;
    c.beta = 0.25;
    c.vt_timeout = timeout;
    setup_task(p, &c, 0, 0, 2, 0);
}

static void test_lifetime_guard(void **st)
{
    (void)st;
    assert_true(ceil((3 * 0.9) / 0.3) == 10.0); /* the trap the guard avoids */
    apf_t p;
    lifetime_case(&p, 3);
    const double src[1][3] = {{0.5, 0, 0}};
    apf_step_out_t o = step_at(&p, 0, 0, src, 1);
    assert_true(o.vt_created);
    assert_double_eq(o.vt[1], 0.9);
    assert_int_equal(p.lifetime, 9 - 1); /* 9 steps, one used in this pass */
}

static void test_lifetime_expiry_drops_vt(void **st)
{
    (void)st;
    apf_t p;
    lifetime_case(&p, 0.1); /* ceil(0.1*0.9/0.3 - 1e-9) = 1 */
    const double src[1][3] = {{0.5, 0, 0}};
    apf_step_out_t o1 = step_at(&p, 0, 0, src, 1);
    assert_true(o1.vt_created);
    assert_int_equal(p.lifetime, 0);
    /* next pass (far from G, no sources): lifetime <= 0 -> dropped, attraction to the goal */
    apf_step_out_t o2 = step_at(&p, 0, -5, NULL, 0);
    assert_false(o2.vt_active);
    assert_false(p.g_active);
}

static void test_vt_dropped_when_reached(void **st)
{
    (void)st;
    apf_t p;
    lifetime_case(&p, 3);
    const double src[1][3] = {{0.5, 0, 0}};
    apf_step_out_t o1 = step_at(&p, 0, 0, src, 1);
    assert_true(o1.vt_created);
    /* at |X - G| <= l the target is dropped */
    apf_step_out_t o2 = step_at(&p, o1.vt[0], o1.vt[1] - 0.3, NULL, 0);
    assert_false(o2.vt_active);
    /* still far: kept */
    apf_t q;
    lifetime_case(&q, 3);
    o1 = step_at(&q, 0, 0, src, 1);
    o2 = step_at(&q, o1.vt[0], o1.vt[1] - nextafter(0.3, 1.0), NULL, 0);
    assert_true(o2.vt_active);
    assert_false(o2.vt_created);
    assert_int_equal(q.lifetime, 9 - 2);
}

/* ------------------------------------------------------------------ statuses */
static void test_reached_at_start(void **st)
{
    (void)st;
    apf_t p;
    apf_config_t c = cfg2(APF_GNRON);
    setup_task(&p, &c, 0, 0, 0.5, 0); /* goal_tol = step = 0.5: inclusive */
    apf_step_out_t o = step_at(&p, 0, 0, NULL, 0);
    assert_int_equal(o.status, APF_REACHED);
    assert_int_equal(o.j, 0);
    assert_double_eq(o.next[0], 0.0);
}

static void test_reached_on_the_Jth_move(void **st)
{
    (void)st;
    apf_t p;
    apf_config_t c = cfg2(APF_GNRON);
    c.step = 0.25;
    c.goal_tol = 0.1;
    c.J = 4;
    setup_task(&p, &c, 0, 0, 1, 0);
    double x = 0;
    for (int k = 1; k <= 4; k++) {
        apf_step_out_t o = step_at(&p, x, 0, NULL, 0);
        assert_int_equal(o.status, APF_MOVING);
        assert_int_equal(o.j, k);
        x = o.next[0];
    }
    assert_double_eq(x, 1.0);
    apf_step_out_t o = step_at(&p, x, 0, NULL, 0);
    assert_int_equal(o.status, APF_REACHED);
    assert_int_equal(o.j, 4);
}

static void test_max_steps(void **st)
{
    (void)st;
    apf_t p;
    apf_config_t c = cfg2(APF_GNRON);
    c.step = 0.25;
    c.goal_tol = 0.1;
    c.J = 3;
    setup_task(&p, &c, 0, 0, 1, 0);
    double x = 0;
    for (int k = 1; k <= 3; k++) x = step_at(&p, x, 0, NULL, 0).next[0];
    apf_step_out_t o = step_at(&p, x, 0, NULL, 0);
    assert_int_equal(o.status, APF_MAX_STEPS);
    assert_int_equal(o.j, 3);
    /* finished: further steps are refused, state unchanged */
    const double X[2] = {x, 0};
    assert_int_equal(apf_step(&p, X, NULL, 0, &o), NAVCTL_E_STATE);
    assert_int_equal(apf_reset(&p), NAVCTL_OK);
    assert_int_equal(step_at(&p, 0, 0, NULL, 0).status, APF_MOVING);
}

/* A force so small that its squares are subnormal still gives a step of length l along F
 * (found by fuzzing: the literal norm was 0.1 % to 22 % off). */
static void test_tiny_force_step_has_length_l(void **st)
{
    (void)st;
    const double kappas[3] = {1.7e-159, 3e-160, 1e-161};
    for (int i = 0; i < 3; ++i) {
        apf_t p;
        apf_config_t c = cfg2(APF_TRADITIONAL);
        c.kappa = kappas[i];
        setup_task(&p, &c, 0, 0, 3, 4);
        apf_step_out_t o = step_at(&p, 0, 0, NULL, 0);
        assert_int_equal(o.status, APF_MOVING);
        const double len = sqrt(o.next[0] * o.next[0] + o.next[1] * o.next[1]);
        assert_true(fabs(len - 0.5) <= 1e-15);
        assert_true(fabs(o.next[0] / o.next[1] - 0.75) <= 1e-15); /* direction of F = (3, 4) */
    }
}

static void test_stuck_when_F_zero(void **st)
{
    (void)st;
    apf_t p;
    apf_config_t c = cfg2(APF_TRADITIONAL);
    c.beta = 2; /* Frep = (-(2*0.5)/1, 0) = (-1, 0) = -Fatt */
    setup_task(&p, &c, 0, 0, 1, 0);
    const double src[1][3] = {{1, 0, 0}};
    apf_step_out_t o = step_at(&p, 0, 0, src, 1);
    assert_int_equal(o.status, APF_STUCK);
    assert_int_equal(o.j, 1);
    assert_double_eq(o.next[0], 0.0);
    assert_double_eq(o.next[1], 0.0);
    const double X[2] = {0, 0};
    assert_int_equal(apf_step(&p, X, src, 1, &o), NAVCTL_E_STATE);
}

static void test_stuck_when_F_not_finite(void **st)
{
    (void)st;
    apf_t p;
    apf_config_t c = cfg2(APF_TRADITIONAL);
    c.kappa = 1e300; /* |F| overflows */
    setup_task(&p, &c, 0, 0, 1e10, 1e10);
    apf_step_out_t o = step_at(&p, 0, 0, NULL, 0);
    assert_int_equal(o.status, APF_STUCK);
}

/* ------------------------------------------------------------------ errors */
static void test_capacity_overflow(void **st)
{
    (void)st;
    static double src[APF_SOURCE_CAPACITY + 1][3];
    for (size_t k = 0; k <= APF_SOURCE_CAPACITY; k++) {
        src[k][0] = 10 + (double)k;
        src[k][1] = 10;
        src[k][2] = 0;
    }
    apf_t p, before;
    apf_config_t c = cfg2(APF_GNRON);
    setup_task(&p, &c, 0, 0, 1, 1);
    before = p;
    apf_step_out_t o;
    memset(&o, 0x5a, sizeof o);
    apf_step_out_t o0 = o;
    const double X[2] = {0, 0};
    assert_int_equal(apf_step(&p, X, (const double (*)[3])src, APF_SOURCE_CAPACITY + 1, &o),
                     NAVCTL_E_CAPACITY);
    assert_state_equal(&p, &before);
    assert_memory_equal(&o, &o0, sizeof o);
    assert_int_equal(apf_step(&p, X, (const double (*)[3])src, APF_SOURCE_CAPACITY, &o), NAVCTL_OK);
    assert_int_equal(o.j, 1);
}

static void test_nonfinite_inputs_leave_state(void **st)
{
    (void)st;
    apf_t p, before;
    apf_config_t c = cfg2(APF_EXP_VT);
    setup_task(&p, &c, 0, 0, 1, 1);
    before = p;
    apf_step_out_t o;
    const double Xn[2] = {NAN, 0}, Xi[2] = {0, INFINITY}, X[2] = {0, 0};
    const double src[1][3] = {{NAN, 1, 0}};
    assert_int_equal(apf_step(&p, Xn, NULL, 0, &o), NAVCTL_E_NONFINITE);
    assert_int_equal(apf_step(&p, Xi, NULL, 0, &o), NAVCTL_E_NONFINITE);
    assert_int_equal(apf_step(&p, X, src, 1, &o), NAVCTL_E_NONFINITE);
    const double src_inf[2][3] = {{0.5, 0.5, 0}, {-INFINITY, 1, 0}};
    assert_int_equal(apf_step(&p, X, src_inf, 2, &o), NAVCTL_E_NONFINITE);
    const double Xg[2] = {1, 1}; /* at the goal: the sources are still checked */
    assert_int_equal(apf_step(&p, Xg, src, 1, &o), NAVCTL_E_NONFINITE);
    assert_int_equal(apf_step(&p, X, NULL, 1, &o), NAVCTL_E_NULL);
    assert_int_equal(apf_step(NULL, X, NULL, 0, &o), NAVCTL_E_NULL);
    assert_int_equal(apf_step(&p, X, NULL, 0, NULL), NAVCTL_E_NULL);
    assert_state_equal(&p, &before);
    const double bad[2] = {NAN, 0};
    assert_int_equal(apf_set_task(&p, bad, X), NAVCTL_E_P_START);
    assert_int_equal(apf_set_task(&p, X, bad), NAVCTL_E_P_GOAL);
    assert_state_equal(&p, &before);
}

static void test_numeric_overflow_of_move(void **st)
{
    (void)st;
    apf_t p, before;
    apf_config_t c = cfg2(APF_TRADITIONAL);
    c.kappa = 1e-300;
    c.step = 1e308;
    c.goal_tol = 1;
    setup_task(&p, &c, 1e308, 0, 1.5e308, 0);
    before = p;
    apf_step_out_t o;
    const double X[2] = {1e308, 0};
    assert_int_equal(apf_step(&p, X, NULL, 0, &o), NAVCTL_E_NUMERIC);
    assert_state_equal(&p, &before);
}

static void test_not_configured(void **st)
{
    (void)st;
    apf_t p;
    memset(&p, 0, sizeof p);
    apf_step_out_t o;
    const double X[2] = {0, 0};
    assert_int_equal(apf_step(&p, X, NULL, 0, &o), NAVCTL_E_STATE);
    assert_int_equal(apf_set_task(&p, X, X), NAVCTL_E_STATE);
    assert_int_equal(apf_reset(&p), NAVCTL_E_STATE);
    apf_config_t c = cfg2(APF_GNRON);
    assert_int_equal(apf_configure(&p, &c), NAVCTL_OK);
    assert_int_equal(apf_step(&p, X, NULL, 0, &o), NAVCTL_E_STATE); /* no task */
}

/* ------------------------------------------------------------------ configuration */
typedef struct {
    size_t off;
    double bad, good;
    navctl_status_t code;
} edge_t;

#define E(f, b, g, c) {offsetof(apf_config_t, f), b, g, c}

static void test_bad_config_edges(void **st)
{
    (void)st;
    const double tiny = 4.9406564584124654e-324;
    const edge_t edges[] = {
        E(kappa, 0, tiny, NAVCTL_E_P_KAPPA), E(kappa, NAN, 1, NAVCTL_E_P_KAPPA),
        E(kappa, INFINITY, 1, NAVCTL_E_P_KAPPA),
        E(beta, -tiny, 0, NAVCTL_E_P_APF_BETA), E(beta, INFINITY, 0, NAVCTL_E_P_APF_BETA),
        E(Po, 0, tiny, NAVCTL_E_P_PO), E(step, 0, tiny, NAVCTL_E_P_STEP),
        E(alpha, 0, tiny, NAVCTL_E_P_APF_ALPHA),
        E(d, 0, tiny, NAVCTL_E_P_D), E(d, INFINITY, NAN, NAVCTL_E_P_D),
        E(n, -tiny, 0, NAVCTL_E_P_N),
        E(lm_ratio, 0, tiny, NAVCTL_E_P_LM_RATIO),
        E(lm_cos, -1.0000000000000002, -1, NAVCTL_E_P_LM_COS),
        E(lm_cos, 1.0000000000000002, 1, NAVCTL_E_P_LM_COS),
        E(lm_cos, NAN, 0, NAVCTL_E_P_LM_COS),
        E(vt_turn_deg, INFINITY, -1e300, NAVCTL_E_P_VT_TURN_DEG),
        E(vt_timeout, 0, tiny, NAVCTL_E_P_VT_TIMEOUT),
        E(goal_tol, 0, tiny, NAVCTL_E_P_GOAL_TOL), E(goal_tol, -INFINITY, NAN, NAVCTL_E_P_GOAL_TOL),
        E(turn_deg, 0, tiny, NAVCTL_E_P_TURN_DEG), E(turn_deg, 180, 179.99999999999997, NAVCTL_E_P_TURN_DEG),
    };
    for (size_t i = 0; i < sizeof edges / sizeof edges[0]; i++) {
        apf_config_t c = cfg2(APF_EXP_VT);
        double *f = (double *)(void *)((char *)&c + edges[i].off);
        *f = edges[i].bad;
        apf_t p;
        memset(&p, 0, sizeof p);
        apf_t before = p;
        if (apf_configure(&p, &c) != edges[i].code) {
            print_error("edge %zu: bad value %g not rejected with %d\n", i, edges[i].bad, edges[i].code);
            fail();
        }
        assert_state_equal(&p, &before);
        *f = edges[i].good;
        if (apf_configure(&p, &c) != NAVCTL_OK) {
            print_error("edge %zu: good value %g rejected\n", i, edges[i].good);
            fail();
        }
    }
    apf_config_t c = cfg2(APF_GNRON);
    apf_t p;
    c.J = 0;
    assert_int_equal(apf_configure(&p, &c), NAVCTL_E_P_J);
    c.J = 1;
    assert_int_equal(apf_configure(&p, &c), NAVCTL_OK);
    c.J = -5;
    assert_int_equal(apf_configure(&p, &c), NAVCTL_E_P_J);
    c = cfg2(APF_GNRON);
    c.dim = 1;
    assert_int_equal(apf_configure(&p, &c), NAVCTL_E_P_DIM);
    c.dim = 4;
    assert_int_equal(apf_configure(&p, &c), NAVCTL_E_P_DIM);
    c = cfg2((apf_method_t)4);
    assert_int_equal(apf_configure(&p, &c), NAVCTL_E_P_METHOD);
    c = cfg2(APF_GNRON);
    c.vt_side = (apf_side_t)2;
    assert_int_equal(apf_configure(&p, &c), NAVCTL_E_P_VT_SIDE);
    /* first invalid parameter wins, in field order */
    c = cfg2(APF_GNRON);
    c.turn_deg = 0;
    c.kappa = -1;
    assert_int_equal(apf_configure(&p, &c), NAVCTL_E_P_KAPPA);
    assert_int_equal(apf_configure(&p, NULL), NAVCTL_E_NULL);
}

static void test_derived_defaults(void **st)
{
    (void)st;
    apf_config_t c, r;
    apf_config_default(&c);
    assert_true(isnan(c.d) && isnan(c.goal_tol));
    c.Po = 1.5;
    c.step = 0.2;
    assert_int_equal(apf_validate(&c, &r), NAVCTL_OK);
    assert_double_eq(r.d, 1.5);
    assert_double_eq(r.goal_tol, 0.2);
    assert_double_eq(r.n, 2);
    assert_double_eq(r.lm_ratio, 0.5);
    assert_double_eq(r.lm_cos, -0.9);
    assert_double_eq(r.vt_turn_deg, 90);
    assert_double_eq(r.vt_timeout, 2);
    assert_double_eq(r.turn_deg, 10);
    assert_int_equal(r.vt_side, APF_SIDE_CCW);
}

/* ------------------------------------------------------------------ scenarios (SPEC) */
typedef struct {
    double pts[64][2];
    size_t n;
    apf_config_t cfg;
} scen2_t;

/* SPEC wall x0..x1 on x + y = 15, arms of a0 (at x0) and a1 (at x1) toward the start. */
static void wall(scen2_t *s, double x0, double x1, double a0, double a1)
{
    s->n = 0;
    int nw = (int)lround((x1 - x0) / 0.25);
    for (int i = 0; i <= nw; i++) {
        s->pts[s->n][0] = x0 + i * 0.25;
        s->pts[s->n][1] = 15 - (x0 + i * 0.25);
        s->n++;
    }
    double ends[2][2] = {{x0, 15 - x0}, {x1, 15 - x1}}, arms[2] = {a0, a1};
    for (int e = 0; e < 2; e++) {
        for (int i = 1; i <= (int)lround(arms[e] / 0.25); i++) {
            s->pts[s->n][0] = ends[e][0] - i * 0.25;
            s->pts[s->n][1] = ends[e][1] - i * 0.25;
            s->n++;
        }
    }
}

static void scen(scen2_t *s, const char *name, apf_method_t m)
{
    apf_config_default(&s->cfg);
    s->cfg.method = m;
    s->cfg.dim = 2;
    if (strcmp(name, "concave") == 0) {
        wall(s, 6, 8.75, 0.5, 0.5);
        s->cfg.kappa = 50; s->cfg.beta = 5; s->cfg.Po = 1.5;
    } else {
        if (strcmp(name, "I") == 0) wall(s, 6, 8.75, 0, 0);
        else if (strcmp(name, "L") == 0) wall(s, 6.25, 8.5, 0.75, 0);
        else wall(s, 6.25, 9, 1, 1);
        s->cfg.kappa = 15; s->cfg.beta = 3; s->cfg.Po = 2;
    }
    s->cfg.step = 0.2;
    s->cfg.J = 600;
    s->cfg.alpha = 0.3;
}

/* |X - P| in 2D: sqrt of the sequential sum of squares (the planner's repulsion test). */
static double dist2(const double *X, const double *P)
{
    const double d0 = X[0] - P[0], d1 = X[1] - P[1];
    return sqrt(d0 * d0 + d1 * d1);
}

static double clearance(const scen2_t *s, const double *X)
{
    double best = INFINITY;
    for (size_t k = 0; k < s->n; k++) {
        double c = dist2(X, s->pts[k]);
        if (c < best) best = c;
    }
    return best;
}

/* Runs a whole plan from [4, 4] to [10, 10]; path (up to cap points) and metrics. */
static apf_run_status_t plan(const scen2_t *s, double (*path)[2], size_t cap, size_t *np,
                             pm_result_t *r)
{
    apf_t p;
    pm_t m;
    assert_int_equal(apf_configure(&p, &s->cfg), NAVCTL_OK);
    const double st[2] = {4, 4}, g[2] = {10, 10};
    assert_int_equal(apf_set_task(&p, st, g), NAVCTL_OK);
    assert_int_equal(pm_init(&m, 2, s->cfg.turn_deg), NAVCTL_OK);
    double X[2] = {4, 4};
    double src[64][3];
    *np = 0;
    path[(*np)++][0] = X[0];
    path[*np - 1][1] = X[1];
    assert_int_equal(pm_add_point(&m, X, clearance(s, X)), NAVCTL_OK);
    apf_step_out_t o;
    for (;;) {
        size_t n = 0;
        for (size_t k = 0; k < s->n; k++) {
            if (dist2(X, s->pts[k]) <= p.cfg.Po) {
                src[n][0] = s->pts[k][0];
                src[n][1] = s->pts[k][1];
                src[n][2] = 0;
                n++;
            }
        }
        assert_int_equal(apf_step(&p, X, (const double (*)[3])src, n, &o), NAVCTL_OK);
        if (o.vt_created) pm_add_vt(&m, o.j);
        if (o.status != APF_MOVING) break;
        X[0] = o.next[0];
        X[1] = o.next[1];
        assert_true(*np < cap);
        path[*np][0] = X[0];
        path[*np][1] = X[1];
        (*np)++;
        assert_int_equal(pm_add_point(&m, X, clearance(s, X)), NAVCTL_OK);
    }
    if (o.status == APF_REACHED) assert_int_equal(pm_add_point(&m, g, clearance(s, g)), NAVCTL_OK);
    pm_set_iterations(&m, o.j);
    pm_result(&m, r);
    return o.status;
}

static double PATH_A[700][2], PATH_B[700][2];

static void test_golden_first_step_every_2d_scenario(void **st)
{
    (void)st;
    const char *names[4] = {"concave", "I", "L", "U"};
    for (int i = 0; i < 4; i++) {
        for (int m = 0; m < 4; m++) {
            scen2_t s;
            scen(&s, names[i], (apf_method_t)m);
            apf_t p;
            assert_int_equal(apf_configure(&p, &s.cfg), NAVCTL_OK);
            const double a[2] = {4, 4}, g[2] = {10, 10};
            assert_int_equal(apf_set_task(&p, a, g), NAVCTL_OK);
            /* no source within Po of [4, 4] in any 2D scenario */
            for (size_t k = 0; k < s.n; k++) assert_true(dist2(a, s.pts[k]) > s.cfg.Po);
            apf_step_out_t o;
            assert_int_equal(apf_step(&p, a, NULL, 0, &o), NAVCTL_OK);
            assert_double_eq(o.next[0], 4.141421356237309);
            assert_double_eq(o.next[1], 4.141421356237309);
        }
    }
}

static void test_golden_concave_exp_vt(void **st)
{
    (void)st;
    scen2_t s;
    scen(&s, "concave", APF_EXP_VT);
    assert_int_equal(s.n, 16);
    size_t np;
    pm_result_t r;
    assert_int_equal(plan(&s, PATH_A, 700, &np, &r), APF_REACHED);
    assert_int_equal(r.iterations, 95);
    assert_int_equal(r.turns, 37);
}

static void test_determinism(void **st)
{
    (void)st;
    const char *names[4] = {"concave", "I", "L", "U"};
    for (int i = 0; i < 4; i++) {
        for (int m = 0; m < 4; m++) {
            scen2_t s;
            scen(&s, names[i], (apf_method_t)m);
            size_t na, nb;
            pm_result_t ra, rb;
            memset(&ra, 0, sizeof ra);
            memset(&rb, 0, sizeof rb);
            apf_run_status_t sa = plan(&s, PATH_A, 700, &na, &ra);
            apf_run_status_t sb = plan(&s, PATH_B, 700, &nb, &rb);
            assert_int_equal(sa, sb);
            assert_int_equal(na, nb);
            assert_memory_equal(PATH_A, PATH_B, na * sizeof PATH_A[0]);
            assert_memory_equal(&ra, &rb, sizeof ra);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_attraction_traditional),
        cmocka_unit_test(test_attraction_gnron_inside_d),
        cmocka_unit_test(test_attraction_gnron_outside_d),
        cmocka_unit_test(test_repulsion_traditional),
        cmocka_unit_test(test_repulsion_gnron_n2),
        cmocka_unit_test(test_repulsion_gnron_n3),
        cmocka_unit_test(test_repulsion_3d),
        cmocka_unit_test(test_source_beyond_Po_ignored_and_at_Po_zero),
        cmocka_unit_test(test_robot_on_obstacle_point_finite),
        cmocka_unit_test(test_local_min_ratio_boundary),
        cmocka_unit_test(test_local_min_cos_boundary),
        cmocka_unit_test(test_local_min_false_when_no_repulsion),
        cmocka_unit_test(test_no_vt_for_gnron),
        cmocka_unit_test(test_vt_conventional_ccw),
        cmocka_unit_test(test_vt_conventional_cw),
        cmocka_unit_test(test_vt_exponential_both_sides),
        cmocka_unit_test(test_vt_turn_angle),
        cmocka_unit_test(test_vt_3d_vertical_attraction),
        cmocka_unit_test(test_vt_3d_horizontal_attraction),
        cmocka_unit_test(test_lifetime_guard),
        cmocka_unit_test(test_lifetime_expiry_drops_vt),
        cmocka_unit_test(test_vt_dropped_when_reached),
        cmocka_unit_test(test_reached_at_start),
        cmocka_unit_test(test_reached_on_the_Jth_move),
        cmocka_unit_test(test_max_steps),
        cmocka_unit_test(test_tiny_force_step_has_length_l),
        cmocka_unit_test(test_stuck_when_F_zero),
        cmocka_unit_test(test_stuck_when_F_not_finite),
        cmocka_unit_test(test_capacity_overflow),
        cmocka_unit_test(test_nonfinite_inputs_leave_state),
        cmocka_unit_test(test_numeric_overflow_of_move),
        cmocka_unit_test(test_not_configured),
        cmocka_unit_test(test_bad_config_edges),
        cmocka_unit_test(test_derived_defaults),
        cmocka_unit_test(test_golden_first_step_every_2d_scenario),
        cmocka_unit_test(test_golden_concave_exp_vt),
        cmocka_unit_test(test_determinism),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
