/* world.c - sensing and clearance of an embedded scenario (see world.h; the same operations
 * as navctl-plan, sil/sim/geometry.c). */
#include "world.h"

#include "geometry.h"

#include <math.h>

size_t tt_sense(const tt_scenario_t *s, navctl_real_t Po, const navctl_real_t *X,
                navctl_real_t (*buf)[3])
{
    size_t n = 0u;
    for (size_t i = 0u; i < s->n_points; ++i) {
        const navctl_real_t *P = s->points[i];
        if (geom_point_clearance(s->dim, X, P) <= Po) {
            buf[n][0] = P[0];
            buf[n][1] = P[1];
            buf[n][2] = s->dim == 3 ? P[2] : NV_R(0.0);
            ++n;
        }
    }
    for (size_t i = 0u; i < s->n_cyls; ++i) {
        navctl_real_t src[3];
        geom_cylinder_source(&s->cyls[i], X, src);
        if (geom_point_clearance(3, X, src) <= Po) {
            buf[n][0] = src[0];
            buf[n][1] = src[1];
            buf[n][2] = src[2];
            ++n;
        }
    }
    return n;
}

navctl_real_t tt_clearance(const tt_scenario_t *s, const navctl_real_t *X)
{
    navctl_real_t best = (navctl_real_t)INFINITY;
    for (size_t i = 0u; i < s->n_points; ++i) {
        const navctl_real_t c = geom_point_clearance(s->dim, X, s->points[i]);
        if (c < best) best = c;
    }
    for (size_t i = 0u; i < s->n_cyls; ++i) {
        const navctl_real_t c = geom_cylinder_clearance(&s->cyls[i], X);
        if (c < best) best = c;
    }
    return best;
}
