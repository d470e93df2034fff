/* tracking_experiment.c - the SPEC 2.3 experiment loop (navctl-track, navctl.track). */
#include "tracking_experiment.h"

#include <math.h>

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
    for (long n = 1; n <= x->iterations; ++n) {
        double y = 0.0; /* y[1] = 0 every iteration */
        for (unsigned k = 1u; k <= K; ++k) {
            double u;
            navctl_status_t s = c->step(c->obj, y, yd_tab[k], &u);
            if (s != NAVCTL_OK) {
                out->diverged = true;
                out->tracker_error = true;
                out->err = s;
                out->fail_n = n;
                out->fail_k = k;
                return;
            }
            if (sink->on_step != NULL) { sink->on_step(sink->ctx, n, k, y, yd_tab[k - 1u], u); }
            y = tracking_plant_step(&x->plant, k, y, u);
            if (!isfinite(y) || fabs(y) > x->diverge_limit) {
                out->diverged = true;
                out->fail_n = n;
                out->fail_k = k + 1u;
                out->fail_y = fabs(y);
                return;
            }
        }
        if (sink->on_step != NULL) { sink->on_step(sink->ctx, n, K + 1u, y, yd_tab[K], (double)NAN); }
        double m;
        double a;
        navctl_status_t s = c->end_iteration(c->obj, y);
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
