/*
 * plant_rng.h - the plants' one portable random generator (issue 21's realism options), twin of
 * sil/plants/rng.py: the same bits in C and Python for the same seed, on every platform.
 *
 *   generator  xoshiro256** (Blackman & Vigna), its 256-bit state filled by four outputs of
 *              splitmix64 started at seed XOR (stream + 1) * 0x9E3779B97F4A7C15, one stream per
 *              realism option (0 measurement noise, 1 input disturbance, 2 initial state,
 *              3 a(k) factor), so that turning one option on leaves the others' draws alone
 *   uniform    (next >> 11) * 2^-53 in [0, 1): exact
 *   gaussian   Irwin-Hall: the sum of 12 uniforms, added in order in double, minus 6.0: mean 0,
 *              variance 1, support [-6, 6]; only + and -, so the bits are pinned by IEEE 754
 *              alone (no libm: log/cos differ between C libraries)
 *
 * Header only (static inline): no object to link; no heap, no globals.
 */
#ifndef NAVCTL_PLANT_RNG_H
#define NAVCTL_PLANT_RNG_H

#include <stdint.h>

typedef struct { uint64_t s[4]; } plant_rng_t;

enum { PLANT_RNG_NOISE = 0, PLANT_RNG_DISTURBANCE = 1, PLANT_RNG_Y0 = 2, PLANT_RNG_AK = 3 };

static inline uint64_t plant_rng_splitmix64(uint64_t *x)
{
    uint64_t z = (*x += UINT64_C(0x9E3779B97F4A7C15));
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

/* Seeds stream `stream` (PLANT_RNG_*) of seed. */
static inline void plant_rng_seed(plant_rng_t *r, uint64_t seed, unsigned stream)
{
    uint64_t x = seed ^ ((uint64_t)stream + 1u) * UINT64_C(0x9E3779B97F4A7C15);
    for (unsigned i = 0u; i < 4u; ++i) { r->s[i] = plant_rng_splitmix64(&x); }
}

static inline uint64_t plant_rng_rotl(uint64_t x, unsigned k) { return (x << k) | (x >> (64u - k)); }

/* The next 64 bits (xoshiro256**). */
static inline uint64_t plant_rng_next(plant_rng_t *r)
{
    uint64_t *s = r->s;
    const uint64_t out = plant_rng_rotl(s[1] * 5u, 7u) * 9u;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = plant_rng_rotl(s[3], 45u);
    return out;
}

/* A double in [0, 1) (53 random bits). */
static inline double plant_rng_uniform(plant_rng_t *r)
{
    return (double)(plant_rng_next(r) >> 11) * 0x1p-53;
}

/* A standard normal deviate, Irwin-Hall 12 (see above). */
static inline double plant_rng_gauss(plant_rng_t *r)
{
    double s = 0.0;
    for (unsigned i = 0u; i < 12u; ++i) { s += plant_rng_uniform(r); }
    return s - 6.0;
}

#endif
