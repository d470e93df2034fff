/* geometry.c - the simulators' world geometry (see geometry.h). Moved from firmware/core/apf.c
 * (cylinder source and clearance), firmware/ports/linux/scenario.c (world clearance) and
 * navctl-plan (sensing): the same operations in the same order. */
#include "geometry.h"

#include <math.h>

/* Largest of a and b; a when they compare equal (as Python's max(a, b)). */
static navctl_real_t geom_rmax(navctl_real_t a, navctl_real_t b)
{
    return (b > a) ? b : a;
}

void geom_cylinder_source(const scenario_cylinder_t *c, const navctl_real_t *X, navctl_real_t src[3])
{
    navctl_real_t dx = X[0] - c->cx;
    navctl_real_t dy = X[1] - c->cy;
    navctl_real_t q = NV_SQRT(dx * dx + dy * dy);
    navctl_real_t z = X[2];
    navctl_real_t zc = (z < c->z0) ? c->z0 : ((z > c->z1) ? c->z1 : z);
    bool inside = q <= c->r && c->z0 <= z && z <= c->z1;
    if (!inside) {
        if (q > c->r) {
            src[0] = c->cx + (c->r * dx) / q;
            src[1] = c->cy + (c->r * dy) / q;
        } else {
            src[0] = X[0];
            src[1] = X[1];
        }
        src[2] = zc;
        return;
    }
    navctl_real_t nx = NV_R(1.0);
    navctl_real_t ny = NV_R(0.0);
    if (q != NV_R(0.0)) {
        nx = dx / q;
        ny = dy / q;
    }
    navctl_real_t m = geom_rmax(c->r - q, GEOM_CYL_INSIDE_MIN);
    src[0] = X[0] - m * nx;
    src[1] = X[1] - m * ny;
    src[2] = X[2]; /* n_out has no z component */
}

navctl_real_t geom_cylinder_clearance(const scenario_cylinder_t *c, const navctl_real_t *X)
{
    navctl_real_t dx = X[0] - c->cx;
    navctl_real_t dy = X[1] - c->cy;
    navctl_real_t q = NV_SQRT(dx * dx + dy * dy);
    navctl_real_t dr = q - c->r;
    navctl_real_t dz = geom_rmax(c->z0 - X[2], X[2] - c->z1);
    if (dr <= NV_R(0.0) && dz <= NV_R(0.0)) {
        return geom_rmax(dr, dz);
    }
    navctl_real_t pr = geom_rmax(dr, NV_R(0.0));
    navctl_real_t pz = geom_rmax(dz, NV_R(0.0));
    return NV_SQRT(pr * pr + pz * pz);
}

navctl_real_t geom_point_clearance(int dim, const navctl_real_t *X, const navctl_real_t *P)
{
    navctl_real_t d[3] = {X[0] - P[0], X[1] - P[1], NV_R(0.0)};
    navctl_real_t s = d[0] * d[0] + d[1] * d[1];
    if (dim == 3) {
        d[2] = X[2] - P[2];
        s = s + d[2] * d[2];
    }
    return NV_SQRT(s);
}

size_t geom_sense(const scenario_t *s, const navctl_real_t *X, navctl_real_t (*buf)[3])
{
    size_t n = 0, d = (size_t)s->dim;
    const navctl_real_t Po = s->planner.Po;
    for (size_t i = 0; i < s->n_points; i++) {
        const navctl_real_t *P = s->points + i * d;
        if (geom_point_clearance(s->dim, X, P) <= Po) {
            buf[n][0] = P[0];
            buf[n][1] = P[1];
            buf[n][2] = (d == 3) ? P[2] : NV_R(0.0);
            n++;
        }
    }
    for (size_t i = 0; i < s->n_cyls; i++) {
        navctl_real_t src[3];
        geom_cylinder_source(&s->cyls[i], X, src);
        if (geom_point_clearance(3, X, src) <= Po) {
            buf[n][0] = src[0];
            buf[n][1] = src[1];
            buf[n][2] = src[2];
            n++;
        }
    }
    return n;
}

navctl_real_t geom_clearance(const scenario_t *s, const navctl_real_t *X)
{
    navctl_real_t best = (navctl_real_t)INFINITY;
    size_t d = (size_t)s->dim;
    for (size_t i = 0; i < s->n_points; i++) {
        navctl_real_t c = geom_point_clearance(s->dim, X, s->points + i * d);
        if (c < best) best = c;
    }
    for (size_t i = 0; i < s->n_cyls; i++) {
        navctl_real_t c = geom_cylinder_clearance(&s->cyls[i], X);
        if (c < best) best = c;
    }
    return best;
}
