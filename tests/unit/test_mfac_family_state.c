/* test_mfac_family_state.c - the MFAC family's learned state (mfacf_save_state /
 * mfacf_load_state) per form: a saved and reloaded run continues bit for bit, the header names
 * the form, and every other configuration or damaged data is refused with the state unchanged. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "mfac.h"
#include "mfacf.h"
#include "mimo2_plant.h"
#include "tracking_plant.h"

static mfacf_t A, B, SNAP;
static mfac_t S1;
static uint8_t BUF[MFACF_MEM * 2u * sizeof(navctl_real_t) + 512u];
static uint8_t BUF2[sizeof BUF];
static navctl_real_t MSE_ONE[40], MSE_SPLIT[40];

static const tracking_plant_t PAPER = { PLANT_AK_PAPER, 0.0, PLANT_MODEL_PAPER };

/* Runs `iters` iterations on the form's plant (tracker for SISO and m = 1, mimo2 for m = 2). */
static void run(mfacf_t *t, int iters, navctl_real_t *mse)
{
    const uint32_t m = mfacf_channels(t);
    for (int n = 0; n < iters; ++n) {
        mimo2_plant_t mp = { MIMO2_ADAPTED, { 0, 0, 0, 0 } };
        double y[2] = { 0.0, 0.0 };
        for (unsigned k = 1; k <= t->cfg.K; ++k) {
            double yd[2];
            if (m == 1) { yd[0] = tracking_plant_yd_next(k); } else { mimo2_plant_yd_next(k, yd); }
            navctl_real_t yr[2] = { (navctl_real_t)y[0], (navctl_real_t)y[1] };
            navctl_real_t ydr[2] = { (navctl_real_t)yd[0], (navctl_real_t)yd[1] }, u[2];
            assert_int_equal(mfacf_step(t, yr, ydr, u), NAVCTL_OK);
            if (m == 1) {
                y[0] = tracking_plant_step(&PAPER, k, y[0], (double)u[0]);
            } else {
                double ud[2] = { (double)u[0], (double)u[1] };
                mimo2_plant_step(&mp, k, ud, y);
            }
        }
        navctl_real_t yl[2] = { (navctl_real_t)y[0], (navctl_real_t)y[1] }, mx;
        assert_int_equal(mfacf_end_iteration(t, yl), NAVCTL_OK);
        assert_int_equal(mfacf_last_metrics(t, &mse[n], &mx), NAVCTL_OK);
    }
}

static mfacf_config_t form_cfg(int which)
{
    mfacf_config_t c;
    switch (which) {
    case 0:
        mfacf_config_default(&c, MFACF_FORM_PFDL);
        c.L = 3u;
        c.law = MFAC_LAW_EXPONENTIAL;
        break;
    case 1:
        mfacf_config_default(&c, MFACF_FORM_FFDL);
        c.Ly = 1u;
        c.Lu = 2u;
        c.q = NV_R(0.1);
        c.rho_vec_n = 3u;
        c.rho_vec[0] = NV_R(0.1);
        c.rho_vec[1] = NV_R(0.2);
        c.rho_vec[2] = NV_R(0.3);
        break;
    default:
        mfacf_config_default(&c, MFACF_FORM_MIMO);
        c.m = 2u;
        c.q = NV_R(0.05);
        c.phi_max_set = true;
        c.phi_max = NV_R(3.0);
        break;
    }
    c.K = 200u;
    return c;
}

static void test_save_restart_equals_one_run(void **st)
{
    (void)st;
    for (int f = 0; f < 3; ++f) {
        const mfacf_config_t c = form_cfg(f);
        assert_int_equal(mfacf_configure(&A, &c), NAVCTL_OK);
        run(&A, 20, MSE_ONE);
        assert_int_equal(mfacf_configure(&A, &c), NAVCTL_OK);
        run(&A, 12, MSE_SPLIT);
        size_t len = 0;
        assert_int_equal(mfacf_save_state(&A, BUF, sizeof BUF, &len), NAVCTL_OK);
        assert_int_equal(len, mfacf_state_size(&A));
        assert_memory_equal(BUF, "NVMX", 4);
        assert_int_equal(BUF[8], (uint8_t)c.form); /* the form in the header */
        memset(&B, 0xA5, sizeof B);
        assert_int_equal(mfacf_configure(&B, &c), NAVCTL_OK);
        assert_int_equal(mfacf_load_state(&B, BUF, len), NAVCTL_OK);
        assert_int_equal(mfacf_iterations_done(&B), 12);
        run(&B, 8, MSE_SPLIT + 12);
        assert_memory_equal(MSE_ONE, MSE_SPLIT, sizeof MSE_ONE);
        /* saving again gives the same bytes as the uninterrupted run at the same point */
        size_t l2 = 0;
        assert_int_equal(mfacf_save_state(&B, BUF2, sizeof BUF2, &l2), NAVCTL_OK);
        assert_int_equal(mfacf_configure(&A, &c), NAVCTL_OK);
        run(&A, 20, MSE_ONE);
        assert_int_equal(mfacf_save_state(&A, BUF, sizeof BUF, &len), NAVCTL_OK);
        assert_int_equal(len, l2);
        assert_memory_equal(BUF, BUF2, len);
    }
}

/* Other form, structure, law, K or parameter: NAVCTL_E_MISMATCH, state unchanged. */
static void test_mismatch_refused(void **st)
{
    (void)st;
    for (int f = 0; f < 3; ++f) {
        const mfacf_config_t c = form_cfg(f);
        assert_int_equal(mfacf_configure(&A, &c), NAVCTL_OK);
        run(&A, 1, MSE_ONE);
        size_t len = 0;
        assert_int_equal(mfacf_save_state(&A, BUF, sizeof BUF, &len), NAVCTL_OK);
        mfacf_config_t others[12];
        int n = 0;
        for (int g = 0; g < 3; ++g) {
            if (g != f) { others[n++] = form_cfg(g); }
        }
        mfacf_config_t x = c;
        x.law = (c.law == MFAC_LAW_CONVENTIONAL) ? MFAC_LAW_EXPONENTIAL : MFAC_LAW_CONVENTIONAL;
        others[n++] = x;
        x = c;
        x.K = 199u;
        others[n++] = x;
        x = c;
        x.beta = NV_R(0.41);
        others[n++] = x;
        x = c;
        x.q = NV_R(0.2);
        others[n++] = x;
        x = c;
        if (f == 0) { x.L = 2u; }
        if (f == 1) { x.Lu = 3u; x.rho_vec_n = 0u; }
        if (f == 2) { x.phi_max_set = false; }
        others[n++] = x;
        x = c;
        if (f == 0) { x.phi_init_n = 3u; x.phi_init[0] = NV_R(0.5); }
        if (f == 1) { x.rho_vec[2] = NV_R(0.31); }
        if (f == 2) { x.Phi1_n = 4u; x.Phi1[0] = NV_R(0.4); x.Phi1[1] = NV_R(0.01); x.Phi1[3] = NV_R(0.4); }
        others[n++] = x;
        x = c;
        if (f == 2) { x.phi_max = NV_R(2.5); } else { x.rho = NV_R(0.25); }
        others[n++] = x;
        for (int i = 0; i < n; ++i) {
            assert_int_equal(mfacf_configure(&B, &others[i]), NAVCTL_OK);
            memcpy(&SNAP, &B, sizeof B);
            const navctl_status_t s = mfacf_load_state(&B, BUF, len);
            if (s != NAVCTL_E_MISMATCH) {
                print_error("form %d, other configuration %d: %d\n", f, i, s);
                fail();
            }
            assert_memory_equal(&SNAP, &B, sizeof B);
        }
    }
}

static uint32_t crc32_ref(const uint8_t *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; ++i) {
        c ^= p[i];
        for (int b = 0; b < 8; ++b) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return c ^ 0xFFFFFFFFu;
}

static void put_crc(uint8_t *buf, size_t len)
{
    const uint32_t c = crc32_ref(buf, len - 4u);
    for (int i = 0; i < 4; ++i) buf[len - 4u + (size_t)i] = (uint8_t)(c >> (8 * i));
}

static void test_corrupt_refused(void **st)
{
    (void)st;
    const mfacf_config_t c = form_cfg(2);
    assert_int_equal(mfacf_configure(&A, &c), NAVCTL_OK);
    run(&A, 2, MSE_ONE);
    size_t len = 0;
    assert_int_equal(mfacf_save_state(&A, BUF, sizeof BUF, &len), NAVCTL_OK);
    assert_int_equal(mfacf_configure(&B, &c), NAVCTL_OK);
    memcpy(&SNAP, &B, sizeof B);
    /* every single flipped byte is refused */
    for (size_t i = 0; i < len; i += 7u) {
        memcpy(BUF2, BUF, len);
        BUF2[i] ^= 0x10u;
        const navctl_status_t s = mfacf_load_state(&B, BUF2, len);
        assert_true(s == NAVCTL_E_CORRUPT || s == NAVCTL_E_MISMATCH);
        assert_memory_equal(&SNAP, &B, sizeof B);
    }
    assert_int_equal(mfacf_load_state(&B, BUF, len - 1u), NAVCTL_E_CORRUPT);
    assert_int_equal(mfacf_load_state(&B, BUF, 10u), NAVCTL_E_CORRUPT);
    /* a NaN in the memory behind a valid checksum */
    memcpy(BUF2, BUF, len);
    const navctl_real_t nan = NAN;
    memcpy(&BUF2[len - 4u - sizeof nan], &nan, sizeof nan);
    put_crc(BUF2, len);
    assert_int_equal(mfacf_load_state(&B, BUF2, len), NAVCTL_E_CORRUPT);
    /* another real size behind a valid checksum */
    memcpy(BUF2, BUF, len);
    BUF2[6] = (uint8_t)(sizeof(navctl_real_t) == 8u ? 4u : 8u);
    put_crc(BUF2, len);
    assert_int_equal(mfacf_load_state(&B, BUF2, len), NAVCTL_E_MISMATCH);
    /* a zero iteration count behind a valid checksum */
    memcpy(BUF2, BUF, len);
    memset(&BUF2[16], 0, 4);
    put_crc(BUF2, len);
    assert_int_equal(mfacf_load_state(&B, BUF2, len), NAVCTL_E_CORRUPT);
    /* the form byte changed behind a valid checksum: another form */
    memcpy(BUF2, BUF, len);
    BUF2[8] = (uint8_t)MFACF_FORM_PFDL;
    put_crc(BUF2, len);
    assert_int_equal(mfacf_load_state(&B, BUF2, len), NAVCTL_E_MISMATCH);
    /* section 1's state is not a family state */
    mfac_config_t s1;
    mfac_config_default(&s1);
    s1.K = 200u;
    assert_int_equal(mfac_configure(&S1, &s1), NAVCTL_OK);
    navctl_real_t u, y = 0.0, yd = 0.5;
    for (unsigned k = 1; k <= 200u; ++k) assert_int_equal(mfac_step(&S1, y, yd, &u), NAVCTL_OK);
    assert_int_equal(mfac_end_iteration(&S1, y), NAVCTL_OK);
    size_t l1 = 0;
    assert_int_equal(mfac_save_state(&S1, BUF2, sizeof BUF2, &l1), NAVCTL_OK);
    assert_int_equal(mfacf_load_state(&B, BUF2, l1), NAVCTL_E_CORRUPT);
    assert_memory_equal(&SNAP, &B, sizeof B);
}

static void test_call_rules(void **st)
{
    (void)st;
    const mfacf_config_t c = form_cfg(0);
    size_t len = 0;
    assert_int_equal(mfacf_configure(&A, &c), NAVCTL_OK);
    assert_int_equal(mfacf_save_state(&A, BUF, sizeof BUF, &len), NAVCTL_E_STATE); /* nothing learned */
    run(&A, 1, MSE_ONE);
    assert_int_equal(mfacf_save_state(&A, BUF, mfacf_state_size(&A) - 1u, &len), NAVCTL_E_BUFFER);
    assert_int_equal(mfacf_save_state(&A, BUF, sizeof BUF, &len), NAVCTL_OK);
    assert_int_equal(mfacf_save_state(NULL, BUF, sizeof BUF, &len), NAVCTL_E_NULL);
    assert_int_equal(mfacf_save_state(&A, NULL, sizeof BUF, &len), NAVCTL_E_NULL);
    assert_int_equal(mfacf_load_state(NULL, BUF, len), NAVCTL_E_NULL);
    assert_int_equal(mfacf_load_state(&A, NULL, len), NAVCTL_E_NULL);
    navctl_real_t y = 0.0, yd = 0.5, u;
    assert_int_equal(mfacf_step(&A, &y, &yd, &u), NAVCTL_OK); /* mid-iteration */
    size_t l2;
    assert_int_equal(mfacf_save_state(&A, BUF2, sizeof BUF2, &l2), NAVCTL_E_STATE);
    memcpy(&SNAP, &A, sizeof A);
    assert_int_equal(mfacf_load_state(&A, BUF, len), NAVCTL_E_STATE);
    assert_memory_equal(&SNAP, &A, sizeof A);
    assert_int_equal(mfacf_state_size(NULL), 0u);
    /* sizes: header 20, 10 parameters + vectors, m*K uf and e, CRC */
    const size_t r = sizeof(navctl_real_t);
    assert_int_equal(mfacf_state_size(&A), 20u + (10u + 6u + 2u * 200u) * r + 4u);
    const mfacf_config_t m2 = form_cfg(2);
    assert_int_equal(mfacf_configure(&B, &m2), NAVCTL_OK);
    assert_int_equal(mfacf_state_size(&B), 20u + (10u + 4u + 2u * 2u * 200u) * r + 4u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_save_restart_equals_one_run),
        cmocka_unit_test(test_mismatch_refused),
        cmocka_unit_test(test_corrupt_refused),
        cmocka_unit_test(test_call_rules),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
