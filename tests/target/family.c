/*
 * family.c - the MFAC family (firmware/core/mfacf, SPEC 6) inside the self-test image: the
 * reductions of SPEC 6.8 bit for bit on the target (pfdl L = 1 and mimo m = 1 against section
 * 1's mfac, both laws, 3 iterations on the tracker plant twin) and golden values of SPEC 6.11
 * (MSE at n = 10: pfdl L = 3 and ffdl (1, 2) on the tracker plant, mimo m = 2 on the mimo2 plant
 * twin; tolerance SPEC's 1e-9 relative in double, 5e-5 in float as the host float build).
 * Needs the RAM of an mfac_t and an mfacf_t at the image's capacity: skipped on the boards
 * built with a small MFAC_K_CAPACITY (the 16 KB microbit).
 */
#include <math.h>

#include "bm_io.h"
#include "family.h"
#include "mfac.h"
#include "mfacf.h"
#include "mimo2_plant.h"
#include "tracking_plant.h"

#if MFAC_K_CAPACITY >= 500u

static mfac_t g_s1;
static mfacf_t g_fam;

#ifdef NAVCTL_REAL_FLOAT
#define FAM_GOLD_REL 5e-5
#else
#define FAM_GOLD_REL 1e-9
#endif

static const tracking_plant_t FAM_PAPER = { PLANT_AK_PAPER, 0.0, PLANT_MODEL_PAPER };

/* pfdl L = 1 or mimo m = 1 beside mfac: every u the same bits. Returns the mismatches. */
static int reduction(mfac_law_t law, mfacf_form_t form)
{
    mfac_config_t c;
    mfac_config_default(&c);
    c.law = law;
    mfacf_config_t f;
    mfacf_config_default(&f, form);
    f.law = law;
    if (mfac_configure(&g_s1, &c) != NAVCTL_OK || mfacf_configure(&g_fam, &f) != NAVCTL_OK) { return 1; }
    int bad = 0;
    for (int n = 1; n <= 3; ++n) {
        double y = 0.0;
        for (unsigned k = 1u; k <= c.K; ++k) {
            const navctl_real_t yr = (navctl_real_t)y;
            const navctl_real_t yd = (navctl_real_t)tracking_plant_yd_next(k);
            navctl_real_t u1 = NV_R(0.0);
            navctl_real_t u2 = NV_R(0.0);
            if (mfac_step(&g_s1, yr, yd, &u1) != NAVCTL_OK || mfacf_step(&g_fam, &yr, &yd, &u2) != NAVCTL_OK) {
                return bad + 1;
            }
            /* the same value and the same sign of zero (u is finite here): the same bits */
            if (u1 != u2 || signbit(u1) != signbit(u2)) { bad += 1; }
            y = tracking_plant_step(&FAM_PAPER, k, y, (double)u1);
        }
        const navctl_real_t yl = (navctl_real_t)y;
        if (mfac_end_iteration(&g_s1, yl) != NAVCTL_OK || mfacf_end_iteration(&g_fam, &yl) != NAVCTL_OK) {
            return bad + 1;
        }
    }
    return bad;
}

/* MSE at n = 10 of cfg on its plant (tracker for SISO, mimo2 for m = 2); negative on error. */
static double mse10(const mfacf_config_t *cfg)
{
    if (mfacf_configure(&g_fam, cfg) != NAVCTL_OK) { return -1.0; }
    const uint32_t m = mfacf_channels(&g_fam);
    navctl_real_t mse = NV_R(-1.0);
    for (int n = 1; n <= 10; ++n) {
        mimo2_plant_t mp;
        mp.variant = MIMO2_ADAPTED;
        mimo2_plant_reset(&mp);
        double y[2] = { 0.0, 0.0 };
        for (unsigned k = 1u; k <= cfg->K; ++k) {
            double yd[2] = { 0.0, 0.0 };
            if (m == 1u) { yd[0] = tracking_plant_yd_next(k); } else { mimo2_plant_yd_next(k, yd); }
            const navctl_real_t yr[2] = { (navctl_real_t)y[0], (navctl_real_t)y[1] };
            const navctl_real_t ydr[2] = { (navctl_real_t)yd[0], (navctl_real_t)yd[1] };
            navctl_real_t u[2] = { NV_R(0.0), NV_R(0.0) };
            if (mfacf_step(&g_fam, yr, ydr, u) != NAVCTL_OK) { return -1.0; }
            if (m == 1u) {
                y[0] = tracking_plant_step(&FAM_PAPER, k, y[0], (double)u[0]);
            } else {
                const double ud[2] = { (double)u[0], (double)u[1] };
                mimo2_plant_step(&mp, k, ud, y);
            }
        }
        const navctl_real_t yl[2] = { (navctl_real_t)y[0], (navctl_real_t)y[1] };
        navctl_real_t mx;
        if (mfacf_end_iteration(&g_fam, yl) != NAVCTL_OK || mfacf_last_metrics(&g_fam, &mse, &mx) != NAVCTL_OK) {
            return -1.0;
        }
    }
    return (double)mse;
}

int tt_family_selftest(void)
{
    int fails = 0;
    for (int law = 0; law < 2; ++law) {
        for (int form = 0; form < 2; ++form) {
            const int bad = reduction((mfac_law_t)law, form ? MFACF_FORM_MIMO : MFACF_FORM_PFDL);
            bm_puts(form ? "family: mimo m = 1" : "family: pfdl L = 1");
            bm_puts(law ? " exponential" : " conventional");
            bm_puts(bad == 0 ? " = section 1 bit for bit (3 iterations): ok\n" : " differs from section 1: FAIL\n");
            fails += (bad != 0);
        }
    }
    struct { const char *name; mfacf_form_t form; uint32_t a, b; double want; } gold[] = {
        { "pfdl L = 3", MFACF_FORM_PFDL, 3u, 0u, 2.1807372260e-02 },
        { "ffdl Ly = 1, Lu = 2", MFACF_FORM_FFDL, 1u, 2u, 2.1518894838e-02 },
        { "mimo m = 2 (mimo2)", MFACF_FORM_MIMO, 2u, 0u, 3.4468735387e-03 },
    };
    for (size_t i = 0u; i < sizeof gold / sizeof gold[0]; ++i) {
        mfacf_config_t c;
        mfacf_config_default(&c, gold[i].form);
        if (gold[i].form == MFACF_FORM_PFDL) { c.L = gold[i].a; }
        if (gold[i].form == MFACF_FORM_FFDL) { c.Ly = gold[i].a; c.Lu = gold[i].b; }
        if (gold[i].form == MFACF_FORM_MIMO) { c.m = gold[i].a; }
        const double got = mse10(&c);
        const int ok = fabs(got - gold[i].want) <= FAM_GOLD_REL * gold[i].want + 1e-15;
        bm_puts("family golden ");
        bm_puts(gold[i].name);
        bm_puts(" conventional MSE n = 10: ");
        bm_putd(got);
        bm_puts(ok ? " ok\n" : " FAIL\n");
        fails += !ok;
    }
    return fails;
}

#else

int tt_family_selftest(void)
{
    bm_puts("family: skipped (MFAC_K_CAPACITY < 500: too little RAM for an mfacf_t at K = 500)\n");
    return 0;
}

#endif
