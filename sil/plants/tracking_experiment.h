/*
 * tracking_experiment.h - the SPEC 2.3 tracking experiment in one process: a tracker and the
 * plant twin (tracking_plant.h) meet only through y, yd and u, as they do over a bus. The one
 * loop of navctl-track and of the Python package's navctl.track (the same code, the same bits).
 * Not firmware: it owns the plant; the tracker is reached through tracking_controller_t, so
 * that any tracker of firmware/core (mfac, the MFAC family) runs the same experiment.
 * No heap, no I/O: per-step and per-iteration output goes to the caller's callbacks.
 */
#ifndef NAVCTL_TRACKING_EXPERIMENT_H
#define NAVCTL_TRACKING_EXPERIMENT_H

#include <stdint.h>

#include "mfac.h"
#include "tracking_plant.h"

/* A tracker as the experiment drives it (reals as double; the adapter converts). */
typedef struct {
    void *obj;
    uint32_t K; /* steps per iteration, <= MFAC_K_CAPACITY */
    navctl_status_t (*step)(void *obj, double y, double yd_next, double *u);
    navctl_status_t (*end_iteration)(void *obj, double y_last);
    navctl_status_t (*metrics)(const void *obj, double *mse, double *max_abs_e);
} tracking_controller_t;

/* Plant realism (issue 21), seeded, all off at 0 (then the run's bits are those without it).
 * Draws come from plant_rng.h, one stream per option, in this order within an iteration:
 * y0 and the a(k) factor at its start, then per step k = 1..K the noise of y[k] and the
 * disturbance of u[k], then the noise of y[K+1]. The twin is sil/plants/tracking.py. */
typedef struct {
    uint64_t seed;
    double noise_sigma;        /* >= 0: the tracker sees y[k] + noise_sigma * g (plant keeps y) */
    double disturbance_sigma;  /* >= 0: the plant gets u[k] + disturbance_sigma * g */
    double y0_sigma;           /* >= 0: y[1] = y0_sigma * g each iteration (instead of 0) */
    double ak_sigma;           /* >= 0: a(k) + ak_sigma * g, g drawn per iteration */
} tracking_realism_t;

#define TRACKING_REALISM_OFF { 0u, 0.0, 0.0, 0.0, 0.0 }

/* The experiment's settings (navctl-track's options). */
typedef struct {
    long iterations;        /* >= 1 */
    double diverge_limit;   /* |y| above this (or y not finite) ends the run as diverged; > 0 */
    tracking_plant_t plant;
    tracking_realism_t realism;
} tracking_experiment_t;

/* true if every sigma is finite and >= 0. */
bool tracking_realism_valid(const tracking_realism_t *r);

/* Output callbacks, each may be NULL. on_step: after step k of iteration n with y[k], yd[k],
 * u[k], and once at k = K+1 with y[K+1], yd[K+1], u = NaN. on_iteration: after each completed
 * iteration with its metrics. */
typedef struct {
    void (*on_step)(void *ctx, long n, unsigned k, double y, double yd, double u);
    void (*on_iteration)(void *ctx, long n, double mse, double max_abs_e);
    void *ctx;
} tracking_sink_t;

/* How the run ended. */
typedef struct {
    bool diverged;        /* false: every iteration done */
    bool tracker_error;   /* diverged because the tracker refused a call (err) */
    navctl_status_t err;
    long n_done;          /* iterations completed */
    long fail_n;          /* iteration and step where it diverged */
    unsigned fail_k;
    double fail_y;        /* |y| that exceeded the limit */
} tracking_outcome_t;

/* Runs the experiment: per iteration y[1] = 0, K steps of the tracker and the plant, then
 * end_iteration and the metrics. The tracker must be configured and at iteration start. */
void tracking_experiment_run(const tracking_controller_t *c, const tracking_experiment_t *x,
                             const tracking_sink_t *sink, tracking_outcome_t *out);

/* The adapter of firmware/core/mfac (static inline: no link dependency for users without it). */
static inline navctl_status_t tracking_mfac_step(void *obj, double y, double yd_next, double *u)
{
    navctl_real_t uu;
    const navctl_status_t s = mfac_step((mfac_t *)obj, (navctl_real_t)y, (navctl_real_t)yd_next, &uu);
    *u = (double)uu;
    return s;
}

static inline navctl_status_t tracking_mfac_end(void *obj, double y_last)
{
    return mfac_end_iteration((mfac_t *)obj, (navctl_real_t)y_last);
}

static inline navctl_status_t tracking_mfac_metrics(const void *obj, double *mse, double *max_abs_e)
{
    navctl_real_t m;
    navctl_real_t a;
    const navctl_status_t s = mfac_last_metrics((const mfac_t *)obj, &m, &a);
    *mse = (double)m;
    *max_abs_e = (double)a;
    return s;
}

static inline tracking_controller_t tracking_controller_mfac(mfac_t *t)
{
    tracking_controller_t c = { t, t->cfg.K, tracking_mfac_step, tracking_mfac_end, tracking_mfac_metrics };
    return c;
}

#endif
