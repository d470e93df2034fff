/* test_mfac_state.c - the tracker's learned state: save, load, refusal of bad data. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "mfac.h"
#include "tracking_plant.h"

static mfac_t A, B, SNAP;
static uint8_t BUF[MFAC_K_CAPACITY * 2u * sizeof(navctl_real_t) + 256u];
static double MSE_ONE[100], MSE_SPLIT[100];

static const tracking_plant_t PAPER = { PLANT_AK_PAPER, 0.0, PLANT_MODEL_PAPER };

/* Runs `iters` iterations of the SPEC 2.3 experiment on t, storing each MSE in mse[]. */
static void run(mfac_t *t, int iters, double *mse)
{
    for (int n = 0; n < iters; ++n) {
        double y = 0.0, u, mx;
        for (unsigned k = 1; k <= t->cfg.K; ++k) {
            assert_int_equal(mfac_step(t, y, tracking_plant_yd_next(k), &u), NAVCTL_OK);
            y = tracking_plant_step(&PAPER, k, y, u);
        }
        assert_int_equal(mfac_end_iteration(t, y), NAVCTL_OK);
        assert_int_equal(mfac_last_metrics(t, &mse[n], &mx), NAVCTL_OK);
    }
}

static mfac_config_t cfg(mfac_law_t law)
{
    mfac_config_t c;
    mfac_config_default(&c);
    c.law = law;
    return c;
}

static void test_save_restart_equals_one_run(void **st)
{
    (void)st;
    for (int law = 0; law < 2; ++law) {
        mfac_config_t c = cfg((mfac_law_t)law);
        assert_int_equal(mfac_configure(&A, &c), NAVCTL_OK);
        run(&A, 100, MSE_ONE);
        assert_int_equal(mfac_configure(&A, &c), NAVCTL_OK);
        run(&A, 50, MSE_SPLIT);
        size_t len = 0;
        assert_int_equal(mfac_save_state(&A, BUF, sizeof BUF, &len), NAVCTL_OK);
        assert_int_equal(len, mfac_state_size(&A));
        /* a fresh tracker (a restarted node) loads it and runs the other 50 */
        memset(&B, 0xA5, sizeof B);
        assert_int_equal(mfac_configure(&B, &c), NAVCTL_OK);
        assert_int_equal(mfac_load_state(&B, BUF, len), NAVCTL_OK);
        assert_int_equal(mfac_iterations_done(&B), 50);
        run(&B, 50, MSE_SPLIT + 50);
        assert_memory_equal(MSE_ONE, MSE_SPLIT, sizeof MSE_ONE);
    }
}

static size_t saved_after(int iters, mfac_law_t law)
{
    mfac_config_t c = cfg(law);
    c.K = 20;
    assert_int_equal(mfac_configure(&A, &c), NAVCTL_OK);
    run(&A, iters, MSE_ONE);
    size_t len = 0;
    assert_int_equal(mfac_save_state(&A, BUF, sizeof BUF, &len), NAVCTL_OK);
    return len;
}

static void test_every_corrupted_byte_is_refused(void **st)
{
    (void)st;
    const size_t len = saved_after(3, MFAC_LAW_CONVENTIONAL);
    mfac_config_t c = cfg(MFAC_LAW_CONVENTIONAL);
    c.K = 20;
    assert_int_equal(mfac_configure(&B, &c), NAVCTL_OK);
    memcpy(&SNAP, &B, sizeof B);
    for (size_t i = 0; i < len; ++i) {
        BUF[i] ^= 0x10u;
        navctl_status_t s = mfac_load_state(&B, BUF, len);
        assert_true(s == NAVCTL_E_CORRUPT);
        assert_memory_equal(&B, &SNAP, sizeof B);
        BUF[i] ^= 0x10u;
    }
    for (size_t cut = 0; cut < len; cut += 7) {
        assert_int_equal(mfac_load_state(&B, BUF, cut), NAVCTL_E_CORRUPT);
    }
    assert_int_equal(mfac_load_state(&B, BUF, len), NAVCTL_OK);
}

static void test_other_configuration_is_a_mismatch(void **st)
{
    (void)st;
    const size_t len = saved_after(2, MFAC_LAW_EXPONENTIAL);
    mfac_config_t c = cfg(MFAC_LAW_EXPONENTIAL);
    c.K = 20;
    mfac_config_t other[4] = { c, c, c, c };
    other[0].law = MFAC_LAW_CONVENTIONAL;
    other[1].K = 21;
    other[2].alpha = 0.5;
    other[3].beta = nextafter(0.4, 1.0); /* one ulp is a different controller */
    for (int i = 0; i < 4; ++i) {
        assert_int_equal(mfac_configure(&B, &other[i]), NAVCTL_OK);
        memcpy(&SNAP, &B, sizeof B);
        assert_int_equal(mfac_load_state(&B, BUF, len), NAVCTL_E_MISMATCH);
        assert_memory_equal(&B, &SNAP, sizeof B);
    }
    assert_non_null(strstr(navctl_status_str(NAVCTL_E_MISMATCH), "configuration"));
}

static void test_save_needs_an_iteration_boundary(void **st)
{
    (void)st;
    mfac_config_t c = cfg(MFAC_LAW_CONVENTIONAL);
    c.K = 10;
    size_t len = 0;
    assert_int_equal(mfac_configure(&A, &c), NAVCTL_OK);
    assert_int_equal(mfac_save_state(&A, BUF, sizeof BUF, &len), NAVCTL_E_STATE); /* nothing learned */
    run(&A, 1, MSE_ONE);
    double u;
    assert_int_equal(mfac_step(&A, 0.0, 0.5, &u), NAVCTL_OK);
    assert_int_equal(mfac_save_state(&A, BUF, sizeof BUF, &len), NAVCTL_E_STATE); /* mid-iteration */
    assert_int_equal(mfac_load_state(&A, BUF, sizeof BUF), NAVCTL_E_STATE);
    assert_int_equal(mfac_configure(&A, &c), NAVCTL_OK);
    run(&A, 1, MSE_ONE);
    assert_int_equal(mfac_save_state(&A, BUF, mfac_state_size(&A) - 1u, &len), NAVCTL_E_BUFFER);
    assert_int_equal(mfac_save_state(&A, NULL, sizeof BUF, &len), NAVCTL_E_NULL);
    assert_int_equal(mfac_save_state(&A, BUF, mfac_state_size(&A), &len), NAVCTL_OK);
    assert_int_equal(len, 16u + (8u + 2u * 10u) * sizeof(navctl_real_t) + 4u);
    assert_true(BUF[0] == 'N' && BUF[1] == 'V' && BUF[2] == 'M' && BUF[3] == 'F');
}

/* CRC-32 (IEEE, reflected) as the format states: the test forges buffers with a valid CRC. */
static uint32_t crc32_ref(const uint8_t *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; ++i) {
        c ^= p[i];
        for (int b = 0; b < 8; ++b) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return c ^ 0xFFFFFFFFu;
}

static void reseal(uint8_t *buf, size_t len)
{
    const uint32_t c = crc32_ref(buf, len - 4u);
    for (int i = 0; i < 4; ++i) buf[len - 4u + (size_t)i] = (uint8_t)(c >> (8 * i));
}

static void put32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; ++i) p[i] = (uint8_t)(v >> (8 * i));
}

/* Header fields are checked even when the CRC is right (a forged or buggy writer). */
static void test_header_fields_checked_behind_a_valid_crc(void **st)
{
    (void)st;
    const size_t len = saved_after(2, MFAC_LAW_CONVENTIONAL); /* K = 20 */
    mfac_config_t c = cfg(MFAC_LAW_CONVENTIONAL);
    c.K = 20;
    static uint8_t keep[sizeof BUF];
    memcpy(keep, BUF, len);
    struct { size_t off; uint32_t v; int width; navctl_status_t want; } cases[] = {
        { 6, 4u ^ 8u ^ (uint32_t)sizeof(navctl_real_t), 1, NAVCTL_E_MISMATCH }, /* other real size */
        { 8, 1u, 4, NAVCTL_E_CORRUPT },                        /* K < 2 */
        { 8, MFAC_K_CAPACITY + 1u, 4, NAVCTL_E_CORRUPT },      /* K > capacity */
        { 8, 21u, 4, NAVCTL_E_CORRUPT },                       /* K disagrees with the length */
        { 12, 0u, 4, NAVCTL_E_CORRUPT },                       /* no iteration learned */
        { 12, 0xFFFFFFFFu, 4, NAVCTL_E_CORRUPT },              /* iteration count would wrap */
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        memcpy(BUF, keep, len);
        if (cases[i].width == 1) BUF[cases[i].off] = (uint8_t)cases[i].v;
        else put32(&BUF[cases[i].off], cases[i].v);
        reseal(BUF, len);
        assert_int_equal(mfac_configure(&B, &c), NAVCTL_OK);
        memcpy(&SNAP, &B, sizeof B);
        assert_int_equal(mfac_load_state(&B, BUF, len), cases[i].want);
        assert_memory_equal(&B, &SNAP, sizeof B);
    }
    /* a non-finite learned value behind a valid CRC */
    memcpy(BUF, keep, len);
    const navctl_real_t inf = (navctl_real_t)INFINITY;
    memcpy(&BUF[len - 4u - sizeof inf], &inf, sizeof inf);
    reseal(BUF, len);
    assert_int_equal(mfac_load_state(&B, BUF, len), NAVCTL_E_CORRUPT);
    memcpy(BUF, keep, len);
    assert_int_equal(mfac_load_state(&B, BUF, len), NAVCTL_OK);
}

static void test_null_and_state_errors(void **st)
{
    (void)st;
    size_t len = 0;
    double mse, mx, u = 0.0;
    mfac_config_default(NULL); /* no effect, no crash */
    assert_int_equal(mfac_reset(NULL), NAVCTL_E_NULL);
    assert_int_equal(mfac_state_size(NULL), 0u);
    assert_int_equal(mfac_iterations_done(NULL), 0u);
    assert_int_equal(mfac_save_state(NULL, BUF, sizeof BUF, &len), NAVCTL_E_NULL);
    assert_int_equal(mfac_save_state(&A, BUF, sizeof BUF, NULL), NAVCTL_E_NULL);
    assert_int_equal(mfac_load_state(NULL, BUF, 10), NAVCTL_E_NULL);
    assert_int_equal(mfac_load_state(&A, NULL, 10), NAVCTL_E_NULL);
    assert_int_equal(mfac_last_metrics(NULL, &mse, &mx), NAVCTL_E_NULL);
    assert_int_equal(mfac_last_metrics(&A, NULL, &mx), NAVCTL_E_NULL);
    assert_int_equal(navctl_mse((const navctl_real_t *)BUF, 1, 1.0, NULL, &mx), NAVCTL_E_NULL);
    memset(&B, 0, sizeof B); /* never configured */
    assert_int_equal(mfac_state_size(&B), 0u);
    assert_int_equal(mfac_save_state(&B, BUF, sizeof BUF, &len), NAVCTL_E_STATE);
    assert_int_equal(mfac_load_state(&B, BUF, sizeof BUF), NAVCTL_E_STATE);
    assert_int_equal(mfac_last_metrics(&B, &mse, &mx), NAVCTL_E_STATE);
    assert_int_equal(mfac_saturate(&B, 1.0, &u), NAVCTL_E_STATE);
    assert_int_equal(mfac_saturate(NULL, 1.0, &u), NAVCTL_E_NULL);
    mfac_config_t c = cfg(MFAC_LAW_CONVENTIONAL);
    c.K = 5;
    assert_int_equal(mfac_configure(&B, &c), NAVCTL_OK);
    assert_int_equal(mfac_saturate(&B, 1.0, NULL), NAVCTL_E_NULL);
    assert_int_equal(mfac_saturate(&B, 1.0, &u), NAVCTL_E_STATE); /* no step yet */
    assert_int_equal(mfac_step(&B, 0.0, 0.5, &u), NAVCTL_OK);
    memcpy(&SNAP, &B, sizeof B);
    assert_int_equal(mfac_saturate(&B, 0.0, &u), NAVCTL_E_RANGE);
    assert_int_equal(mfac_saturate(&B, -1.0, &u), NAVCTL_E_RANGE);
    assert_int_equal(mfac_saturate(&B, (navctl_real_t)NAN, &u), NAVCTL_E_RANGE);
    assert_memory_equal(&B, &SNAP, sizeof B);
    assert_int_equal(mfac_saturate(&B, 1.0, &u), NAVCTL_OK);
}

static void test_end_iteration_overflowing_error_refused(void **st)
{
    (void)st;
    mfac_config_t c = cfg(MFAC_LAW_CONVENTIONAL);
    c.K = 2;
    assert_int_equal(mfac_configure(&A, &c), NAVCTL_OK);
    double u;
    assert_int_equal(mfac_step(&A, 0.0, 0.5, &u), NAVCTL_OK);
    assert_int_equal(mfac_step(&A, 0.1, 1.5e308, &u), NAVCTL_OK); /* yd[3] = 1.5e308 */
    memcpy(&SNAP, &A, sizeof A);
    /* e[K+1] = yd[K+1] - y[K+1] = 1.5e308 - (-1.5e308) overflows */
    assert_int_equal(mfac_end_iteration(&A, -1.5e308), NAVCTL_E_NUMERIC);
    assert_memory_equal(&A, &SNAP, sizeof A);
}

/* cfg.u_lim applies the actuator limit inside mfac_step: the same u, the same state, bit for
 * bit, as mfac_saturate called right after each step (the compatibility form). */
static void test_u_lim_in_step_equals_saturate(void **st)
{
    (void)st;
    for (int law = 0; law < 2; ++law) {
        mfac_config_t c = cfg((mfac_law_t)law);
        assert_int_equal(mfac_configure(&A, &c), NAVCTL_OK);
        c.u_lim = 0.3; /* below the unlimited run's |u|: the limit acts */
        assert_int_equal(mfac_configure(&B, &c), NAVCTL_OK);
        int limited = 0;
        for (int n = 0; n < 5; ++n) {
            double ya = 0.0, yb = 0.0, ua, ub;
            for (unsigned k = 1; k <= c.K; ++k) {
                assert_int_equal(mfac_step(&A, ya, tracking_plant_yd_next(k), &ua), NAVCTL_OK);
                assert_int_equal(mfac_saturate(&A, 0.3, &ua), NAVCTL_OK);
                assert_int_equal(mfac_step(&B, yb, tracking_plant_yd_next(k), &ub), NAVCTL_OK);
                assert_memory_equal(&ua, &ub, sizeof ua);
                if (ub == 0.3 || ub == -0.3) ++limited;
                ya = tracking_plant_step(&PAPER, k, ya, ua);
                yb = tracking_plant_step(&PAPER, k, yb, ub);
            }
            assert_int_equal(mfac_end_iteration(&A, ya), NAVCTL_OK);
            assert_int_equal(mfac_end_iteration(&B, yb), NAVCTL_OK);
        }
        assert_true(limited > 0);
        assert_memory_equal(A.uf_prev, B.uf_prev, sizeof A.uf_prev);
        assert_memory_equal(A.e_prev, B.e_prev, sizeof A.e_prev);
        assert_memory_equal(&A.phi, &B.phi, sizeof A.phi);
    }
}

static void test_u_lim_validated(void **st)
{
    (void)st;
    mfac_config_t c = cfg(MFAC_LAW_CONVENTIONAL);
    assert_true(c.u_lim == 0.0); /* default: no limit */
    assert_int_equal(mfac_validate(&c), NAVCTL_OK);
    c.u_lim = -1.0;
    assert_int_equal(mfac_validate(&c), NAVCTL_E_P_U_LIM);
    c.u_lim = (navctl_real_t)NAN;
    assert_int_equal(mfac_validate(&c), NAVCTL_E_P_U_LIM);
    c.u_lim = (navctl_real_t)INFINITY;
    assert_int_equal(mfac_validate(&c), NAVCTL_E_P_U_LIM);
    assert_string_equal(navctl_status_param(NAVCTL_E_P_U_LIM), "u_lim");
    c.u_lim = 2.0;
    assert_int_equal(mfac_validate(&c), NAVCTL_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_save_restart_equals_one_run),
        cmocka_unit_test(test_every_corrupted_byte_is_refused),
        cmocka_unit_test(test_other_configuration_is_a_mismatch),
        cmocka_unit_test(test_save_needs_an_iteration_boundary),
        cmocka_unit_test(test_header_fields_checked_behind_a_valid_crc),
        cmocka_unit_test(test_null_and_state_errors),
        cmocka_unit_test(test_end_iteration_overflowing_error_refused),
        cmocka_unit_test(test_u_lim_in_step_equals_saturate),
        cmocka_unit_test(test_u_lim_validated),
    };
    return cmocka_run_group_tests_name("mfac_state", tests, NULL, NULL);
}
