/*
 * resample.h - arc-length resampling of a 2D path into a tracking reference of K steps per
 * axis (navigation mode). Pure C11: no heap, no globals, no I/O; O(points + K).
 *
 * Arithmetic (the Python twin in the SIL harness's navigate.py repeats it):
 *   segment length d_j = sqrt(dx*dx + dy*dy) of p[j] - p[j-1]; L = sum of d_j in path order.
 *   Time law, t = (k-1)/K for k = 1..K+1:  uniform s = L*t;  smooth s = L*((t*t)*(3 - 2*t))
 *   (cubic smoothstep: the reference starts and ends at rest).
 *   The sample at arc length s lies on the first segment j (d_j > 0) whose end c_j = c_{j-1} + d_j
 *   satisfies s <= c_j: r = (s - c_{j-1})/d_j clamped to [0, 1],
 *   x = p[j-1].x + r*(p[j].x - p[j-1].x) (same for y). Sample 1 is p[0], sample K+1 the last point.
 */
#ifndef NAVCTL_RESAMPLE_H
#define NAVCTL_RESAMPLE_H

#include "navctl.h"

typedef enum {
    RS_PROFILE_UNIFORM = 0, /* constant speed along the path */
    RS_PROFILE_SMOOTH = 1   /* cubic smoothstep in time: zero speed at both ends */
} rs_profile_t;

/* Total length of the path pts[0..n-1] (length unit of the points). NAVCTL_E_RANGE if n < 2,
 * NAVCTL_E_NONFINITE for a non-finite point; *length unchanged on error. */
navctl_status_t rs_path_length(const navctl_real_t (*pts)[2], size_t n, navctl_real_t *length);

/* Resamples pts[0..n-1] into K+1 samples (k = 1..K+1) written to out_x[0..K], out_y[0..K]
 * (each of capacity cap >= K+1). Errors: NAVCTL_E_NULL, NAVCTL_E_RANGE (n < 2, K < 1, zero
 * length, unknown profile), NAVCTL_E_BUFFER (cap < K+1), NAVCTL_E_NONFINITE; outputs untouched. */
navctl_status_t rs_resample(const navctl_real_t (*pts)[2], size_t n, uint32_t K,
                            rs_profile_t profile, navctl_real_t *out_x, navctl_real_t *out_y,
                            size_t cap);

#endif /* NAVCTL_RESAMPLE_H */
