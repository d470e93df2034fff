/* resample.c - arc-length resampling of a 2D path (see resample.h). */
#include "resample.h"

#include <math.h>

static navctl_real_t seg_len(const navctl_real_t *a, const navctl_real_t *b)
{
    const navctl_real_t dx = b[0] - a[0];
    const navctl_real_t dy = b[1] - a[1];
    return NV_SQRT(dx * dx + dy * dy);
}

navctl_status_t rs_path_length(const navctl_real_t (*pts)[2], size_t n, navctl_real_t *length)
{
    if (pts == NULL || length == NULL) { return NAVCTL_E_NULL; }
    if (n < 2u) { return NAVCTL_E_RANGE; }
    navctl_real_t L = NV_R(0.0);
    for (size_t j = 0u; j < n; ++j) {
        if (!NV_ISFINITE(pts[j][0]) || !NV_ISFINITE(pts[j][1])) { return NAVCTL_E_NONFINITE; }
        if (j > 0u) { L = L + seg_len(pts[j - 1u], pts[j]); }
    }
    if (!NV_ISFINITE(L)) { return NAVCTL_E_NONFINITE; }
    *length = L;
    return NAVCTL_OK;
}

navctl_status_t rs_resample(const navctl_real_t (*pts)[2], size_t n, uint32_t K,
                            rs_profile_t profile, navctl_real_t *out_x, navctl_real_t *out_y,
                            size_t cap)
{
    if (pts == NULL || out_x == NULL || out_y == NULL) { return NAVCTL_E_NULL; }
    if (K < 1u || (profile != RS_PROFILE_UNIFORM && profile != RS_PROFILE_SMOOTH)) {
        return NAVCTL_E_RANGE;
    }
    if (cap < (size_t)K + 1u) { return NAVCTL_E_BUFFER; }
    navctl_real_t L = NV_R(0.0);
    const navctl_status_t s = rs_path_length(pts, n, &L);
    if (s != NAVCTL_OK) { return s; }
    if (!(L > NV_R(0.0))) { return NAVCTL_E_RANGE; }

    size_t j = 1u;                       /* current segment: pts[j-1] -> pts[j] */
    navctl_real_t c0 = NV_R(0.0);        /* arc length at pts[j-1] */
    navctl_real_t d = seg_len(pts[0], pts[1]);
    for (uint32_t k = 1u; k <= K + 1u; ++k) {
        const uint32_t i = k - 1u;
        if (k == 1u) {
            out_x[i] = pts[0][0];
            out_y[i] = pts[0][1];
            continue;
        }
        if (k == K + 1u) {
            out_x[i] = pts[n - 1u][0];
            out_y[i] = pts[n - 1u][1];
            continue;
        }
        const navctl_real_t t = (navctl_real_t)i / (navctl_real_t)K; /* i = k - 1 */
        navctl_real_t sk = L * t;
        if (profile == RS_PROFILE_SMOOTH) { sk = L * ((t * t) * (NV_R(3.0) - NV_R(2.0) * t)); }
        /* advance to the first segment with length > 0 whose end reaches sk */
        bool reached = false;
        while (j < n - 1u && !reached) {
            reached = (d > NV_R(0.0)) && !(sk > c0 + d);
            if (!reached) {
                c0 = c0 + d;
                j += 1u;
                d = seg_len(pts[j - 1u], pts[j]);
            }
        }
        navctl_real_t r = NV_R(0.0);
        if (d > NV_R(0.0)) { r = (sk - c0) / d; }
        if (r < NV_R(0.0)) { r = NV_R(0.0); }
        if (r > NV_R(1.0)) { r = NV_R(1.0); }
        out_x[i] = pts[j - 1u][0] + r * (pts[j][0] - pts[j - 1u][0]);
        out_y[i] = pts[j - 1u][1] + r * (pts[j][1] - pts[j - 1u][1]);
    }
    return NAVCTL_OK;
}
