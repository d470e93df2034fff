/* tracking_experiment.c - the SPEC 2.3 experiment loop (navctl-track, navctl.track). */
#include "tracking_experiment.h"

#include <math.h>

#include "plant_rng.h"

bool tracking_realism_valid(const tracking_realism_t *r)
{
    const double v[4] = { r->noise_sigma, r->disturbance_sigma, r->y0_sigma, r->ak_sigma };
    for (unsigned i = 0u; i < 4u; ++i) {
        if (!isfinite(v[i]) || v[i] < 0.0) { return false; }
    }
    return true;
}

void tracking_experiment_run(const tracking_controller_t *c, const tracking_experiment_t *x,
                             const tracking_sink_t *sink, tracking_outcome_t *out)
{
    const unsigned K = c->K;
    /* yd[k+1] depends on k only: computed once per run by the same function (same bits) */
    double yd_tab[MFAC_K_CAPACITY + 1u];
    for (unsigned k = 0u; k <= K && k <= MFAC_K_CAPACITY; ++k) { yd_tab[k] = tracking_plant_yd_next(k); }
    out->diverged = false;
    out->tracker_error = false;
    out->err = NAVCTL_OK;
    out->n_done = 0;
    out->fail_n = 0;
    out->fail_k = 0u;
    out->fail_y = 0.0;
    if (K < 2u || K > MFAC_K_CAPACITY) {
        out->diverged = true;
        out->tracker_error = true;
        out->err = NAVCTL_E_P_K;
        return;
    }
    const tracking_realism_t *rl = &x->realism;
    const bool noise = rl->noise_sigma > 0.0;
    const bool dist = rl->disturbance_sigma > 0.0;
    plant_rng_t r_noise;
    plant_rng_t r_dist;
    plant_rng_t r_y0;
    plant_rng_t r_ak;
    plant_rng_seed(&r_noise, rl->seed, PLANT_RNG_NOISE);
    plant_rng_seed(&r_dist, rl->seed, PLANT_RNG_DISTURBANCE);
    plant_rng_seed(&r_y0, rl->seed, PLANT_RNG_Y0);
    plant_rng_seed(&r_ak, rl->seed, PLANT_RNG_AK);
    for (long n = 1; n <= x->iterations; ++n) {
        double y = 0.0; /* y[1] = 0 every iteration (or jittered) */
        if (rl->y0_sigma > 0.0) { y = rl->y0_sigma * plant_rng_gauss(&r_y0); }
        const double a_off = rl->ak_sigma > 0.0 ? rl->ak_sigma * plant_rng_gauss(&r_ak) : 0.0;
        for (unsigned k = 1u; k <= K; ++k) {
            double u;
            const double ym = noise ? y + rl->noise_sigma * plant_rng_gauss(&r_noise) : y;
            navctl_status_t s = c->step(c->obj, ym, yd_tab[k], &u);
            if (s != NAVCTL_OK) {
                out->diverged = true;
                out->tracker_error = true;
                out->err = s;
                out->fail_n = n;
                out->fail_k = k;
                return;
            }
            if (sink->on_step != NULL) { sink->on_step(sink->ctx, n, k, ym, yd_tab[k - 1u], u); }
            const double ua = dist ? u + rl->disturbance_sigma * plant_rng_gauss(&r_dist) : u;
            y = tracking_plant_step_a(&x->plant, k, y, ua, a_off);
            if (!isfinite(y) || fabs(y) > x->diverge_limit) {
                out->diverged = true;
                out->fail_n = n;
                out->fail_k = k + 1u;
                out->fail_y = fabs(y);
                return;
            }
        }
        const double ym = noise ? y + rl->noise_sigma * plant_rng_gauss(&r_noise) : y;
        if (sink->on_step != NULL) { sink->on_step(sink->ctx, n, K + 1u, ym, yd_tab[K], (double)NAN); }
        double m;
        double a;
        navctl_status_t s = c->end_iteration(c->obj, ym);
        if (s == NAVCTL_OK) { s = c->metrics(c->obj, &m, &a); }
        if (s != NAVCTL_OK) {
            out->diverged = true;
            out->tracker_error = true;
            out->err = s;
            out->fail_n = n;
            out->fail_k = K + 1u;
            return;
        }
        out->n_done = n;
        if (sink->on_iteration != NULL) { sink->on_iteration(sink->ctx, n, m, a); }
    }
}
