/*
 * plant_realism.h - the tracking plant processes' realism options (issue 21), shared by the C
 * twins over LCM (lcm/tracking_plant_lcm.c) and over CAN (can/tracking_plant_can.c): the same
 * options, meaning and draws as tracking_experiment.h's tracking_realism_t and the Python
 * plants' (sil/plants/rng.py Realism), one plant_rng.h stream per option, all off at 0.
 *
 *   per iteration (BEGIN_ITERATION): y[1] = y0_sigma * g (else 0), then the a(k) offset
 *   per state sent: y + noise_sigma * g; per command: u + disturbance_sigma * g
 *
 * Header only (static inline): no object to link; no heap, no globals.
 */
#ifndef NAVCTL_PLANT_REALISM_H
#define NAVCTL_PLANT_REALISM_H

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "plant_rng.h"

typedef struct {
    uint64_t seed;
    double noise_sigma, disturbance_sigma, y0_sigma, ak_sigma; /* >= 0; 0: off */
    plant_rng_t r_noise, r_dist, r_y0, r_ak;
} plant_realism_t;

/* The usage lines of the options (after a plant's own). */
#define PLANT_REALISM_USAGE \
    "  --seed S                       seed of the realism options (default 0)\n" \
    "  --noise-sigma X                measurement noise on the y sent (default 0: off)\n" \
    "  --disturbance-sigma X          input disturbance on u (default 0: off)\n" \
    "  --y0-sigma X                   initial-state jitter per iteration (default 0: off)\n" \
    "  --ak-sigma X                   a(k) offset drawn per iteration (default 0: off)\n"

/* A realism sigma: a finite number >= 0. */
static inline bool plant_realism_parse_sigma(const char *s, double *out)
{
    char *end = NULL;
    errno = 0;
    const double v = strtod(s, &end);
    if (s[0] == '\0' || *end != '\0' || errno != 0 || !isfinite(v) || v < 0.0) return false;
    *out = v;
    return true;
}

/* A seed: decimal 0..2^64-1. */
static inline bool plant_realism_parse_seed(const char *s, uint64_t *out)
{
    char *end = NULL;
    errno = 0;
    if (s[0] < '0' || s[0] > '9') return false;
    const unsigned long long v = strtoull(s, &end, 10);
    if (*end != '\0' || errno != 0) return false;
    *out = (uint64_t)v;
    return true;
}

/* Option `name` with `value`: 1 taken, 0 a realism option with a bad value, -1 not one. */
static inline int plant_realism_option(plant_realism_t *r, const char *name, const char *value)
{
    if (strcmp(name, "--seed") == 0) return plant_realism_parse_seed(value, &r->seed) ? 1 : 0;
    double *slot = strcmp(name, "--noise-sigma") == 0 ? &r->noise_sigma
                 : strcmp(name, "--disturbance-sigma") == 0 ? &r->disturbance_sigma
                 : strcmp(name, "--y0-sigma") == 0 ? &r->y0_sigma
                 : strcmp(name, "--ak-sigma") == 0 ? &r->ak_sigma : NULL;
    if (slot == NULL) return -1;
    return plant_realism_parse_sigma(value, slot) ? 1 : 0;
}

/* Seeds the streams (after the options; again for every run a process serves). */
static inline void plant_realism_start(plant_realism_t *r)
{
    plant_rng_seed(&r->r_noise, r->seed, PLANT_RNG_NOISE);
    plant_rng_seed(&r->r_dist, r->seed, PLANT_RNG_DISTURBANCE);
    plant_rng_seed(&r->r_y0, r->seed, PLANT_RNG_Y0);
    plant_rng_seed(&r->r_ak, r->seed, PLANT_RNG_AK);
}

/* y[1] of an iteration (0 without jitter). */
static inline double plant_realism_y0(plant_realism_t *r)
{
    return r->y0_sigma > 0.0 ? r->y0_sigma * plant_rng_gauss(&r->r_y0) : 0.0;
}

/* The iteration's a(k) offset (drawn after y[1]). */
static inline double plant_realism_a_offset(plant_realism_t *r)
{
    return r->ak_sigma > 0.0 ? r->ak_sigma * plant_rng_gauss(&r->r_ak) : 0.0;
}

/* The y the node is sent. */
static inline double plant_realism_measure(plant_realism_t *r, double y)
{
    return r->noise_sigma > 0.0 ? y + r->noise_sigma * plant_rng_gauss(&r->r_noise) : y;
}

/* The u the plant steps with. */
static inline double plant_realism_disturb(plant_realism_t *r, double u)
{
    return r->disturbance_sigma > 0.0 ? u + r->disturbance_sigma * plant_rng_gauss(&r->r_dist) : u;
}

#endif
