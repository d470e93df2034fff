/* fuzz_family.c - the MFAC family (mfacf) configured and driven with arbitrary values: any form
 * (and invalid ones), structure, vectors, phi_max and q, then steps, ends of iteration, resets,
 * the actuator limit and a save/load round trip in any order.
 * Invariants: every status is a known code; configure succeeds exactly when validate does; a
 * successful step returns m finite values; an error returns the last finite u and leaves the
 * state byte for byte unchanged; metrics are non-negative; a saved state loads back. */
#include <math.h>
#include <stdlib.h>

#include "fuzz_input.h"
#include "mfacf.h"

static mfacf_t T, SNAP;
static uint8_t BUF[20u + (10u + 16u + 2u * MFACF_MEM) * sizeof(navctl_real_t) + 4u];

static int known_status(navctl_status_t s)
{
    return s == NAVCTL_OK || (s >= NAVCTL_E_NULL && s <= NAVCTL_E_MISMATCH) ||
           (s >= NAVCTL_E_P_LAW && s <= NAVCTL_E_P_K) || (s >= NAVCTL_E_P_FORM && s <= NAVCTL_E_P_Q);
}

/* a plausible value most of the time, anything otherwise */
static double value(fz_t *f, double plausible)
{
    const uint8_t sel = fz_u8(f);
    if (sel < 160u) return plausible * (double)(1 + (sel % 8u)) / 4.0;
    return fz_double(f);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_t f = { data, size };
    mfacf_config_t c;
    const uint8_t form = fz_u8(&f);
    mfacf_config_default(&c, (mfacf_form_t)(form % 3u));
    if (form >= 250u) c.form = (mfacf_form_t)(form - 247u); /* 3..8: invalid */
    const uint8_t mask = fz_u8(&f);
    c.law = (mask & 1u) ? MFAC_LAW_EXPONENTIAL : MFAC_LAW_CONVENTIONAL;
    navctl_real_t *reals[] = { &c.eta, &c.rho, &c.lambda, &c.mu, &c.alpha, &c.beta, &c.phi1, &c.eps };
    for (int i = 1; i < 8; ++i) {
        if (mask & (1u << i)) *reals[i] = fz_double(&f);
    }
    c.K = 2u + (fz_u8(&f) % 30u);
    const uint8_t st = fz_u8(&f);
    if (c.form == MFACF_FORM_PFDL) c.L = 1u + (st % 9u);           /* 9: invalid */
    if (c.form == MFACF_FORM_FFDL) { c.Ly = st % 6u; c.Lu = (st / 6u) % 6u; }
    if (c.form == MFACF_FORM_MIMO) c.m = (st % 6u);                /* 0, 5: invalid */
    if (st >= 240u) c.L = 2u;                                      /* a parameter of another form */
    const uint8_t vec = fz_u8(&f);
    if (vec & 1u) {
        c.rho_vec_n = fz_u8(&f) % 10u;
        for (uint32_t i = 0; i < MFACF_N_MAX; ++i) c.rho_vec[i] = value(&f, 0.2);
    }
    if (vec & 2u) {
        c.phi_init_n = fz_u8(&f) % 10u;
        for (uint32_t i = 0; i < MFACF_N_MAX; ++i) c.phi_init[i] = value(&f, 0.4);
    }
    if (vec & 4u) {
        c.Phi1_n = fz_u8(&f) % 18u;
        for (uint32_t i = 0; i < MFACF_PHI_MAX_ENTRIES; ++i) c.Phi1[i] = value(&f, 0.4);
    }
    if (vec & 8u) {
        c.phi_max_set = true;
        c.phi_max = value(&f, 1.0);
    }
    if (vec & 16u) c.q = value(&f, 0.05);
    memset(&T, 0, sizeof T);
    navctl_status_t s = mfacf_configure(&T, &c);
    check(known_status(s));
    check((s == NAVCTL_OK) == (mfacf_validate(&c) == NAVCTL_OK));
    check(mfacf_status_str(s) != NULL);
    if (s != NAVCTL_OK) {
        check(mfacf_status_param(s) != NULL);
        return 0;
    }
    const uint32_t m = mfacf_channels(&T);
    check(m >= 1u && m <= MFACF_M_MAX);
    double last_u[MFACF_M_MAX] = { 0 };
    int ops = 0;
    while (!fz_empty(&f) && ops++ < 4000) {
        const uint8_t op = fz_u8(&f);
        memcpy(&SNAP, &T, sizeof T);
        if (op < 190) {
            double y[MFACF_M_MAX], yd[MFACF_M_MAX], u[MFACF_M_MAX];
            for (uint32_t i = 0; i < m; ++i) {
                y[i] = (op & 1u) ? fz_double(&f) : (double)((op + 3u * i) % 17u) / 16.0 - 0.5;
                yd[i] = fz_double(&f);
                u[i] = 12345.0;
            }
            s = mfacf_step(&T, y, yd, u);
            check(known_status(s));
            if (s == NAVCTL_OK) {
                for (uint32_t i = 0; i < m; ++i) { check(isfinite(u[i])); last_u[i] = u[i]; }
            } else {
                check(memcmp(&SNAP, &T, sizeof T) == 0);
                for (uint32_t i = 0; i < m; ++i) check(u[i] == last_u[i]);
            }
        } else if (op < 230) {
            double y[MFACF_M_MAX];
            for (uint32_t i = 0; i < m; ++i) y[i] = fz_double(&f);
            s = mfacf_end_iteration(&T, y);
            check(known_status(s));
            if (s != NAVCTL_OK) {
                check(memcmp(&SNAP, &T, sizeof T) == 0);
            } else {
                double mse, mx;
                check(mfacf_last_metrics(&T, &mse, &mx) == NAVCTL_OK);
                check(!(mse < 0.0) && !(mx < 0.0));
                for (uint32_t i = 0; i < m; ++i) {
                    check(mfacf_last_channel_mse(&T, i, &mse) == NAVCTL_OK);
                    check(!(mse < 0.0));
                }
                size_t len = 0;
                check(mfacf_save_state(&T, BUF, sizeof BUF, &len) == NAVCTL_OK);
                check(len == mfacf_state_size(&T));
                if (op & 1u) { /* loading it back restores the same memory */
                    memcpy(&SNAP, &T, sizeof T);
                    check(mfacf_load_state(&T, BUF, len) == NAVCTL_OK);
                    check(memcmp(T.uf_prev, SNAP.uf_prev, sizeof T.uf_prev) == 0);
                    check(memcmp(T.e_prev, SNAP.e_prev, sizeof T.e_prev) == 0);
                    check(T.n == SNAP.n && T.k == 1u);
                }
            }
        } else if (op < 245) {
            double u[MFACF_M_MAX];
            const double lim = fz_double(&f);
            s = mfacf_saturate(&T, lim, u);
            check(s == NAVCTL_OK || s == NAVCTL_E_RANGE || s == NAVCTL_E_STATE);
            if (s != NAVCTL_OK) {
                check(memcmp(&SNAP, &T, sizeof T) == 0);
            } else {
                for (uint32_t i = 0; i < m; ++i) {
                    check(isfinite(u[i]) && fabs(u[i]) <= lim);
                    last_u[i] = u[i];
                }
            }
        } else {
            check(mfacf_reset(&T) == NAVCTL_OK);
            for (uint32_t i = 0; i < m; ++i) last_u[i] = 0.0;
        }
    }
    return 0;
}
