/*
 * geometry.h - the planner's world for the simulators (navctl-plan, the MCU self-test images,
 * the unit tests): what a robot's sensors would hand the planner. Cylinder source points,
 * signed clearances, the sources sensed within Po of a position and the world clearance of a
 * scenario. Not firmware: on a robot the plant side computes these and the firmware receives
 * the sources. Pure C11 (math.h only), no heap, no globals; also built into the MCU images.
 * Arithmetic as SPEC section 0 (sequential sums of squares, no hypot, no fused multiply-add):
 * the same operations as the planner's own repulsion test, so the same bits.
 */
#ifndef NAVCTL_GEOMETRY_H
#define NAVCTL_GEOMETRY_H

#include <stddef.h>

#include "navctl.h"
#include "scenario.h"

/* Least offset of the source point of a position inside a cylinder (SPEC), per real type. */
#ifdef NAVCTL_REAL_FLOAT
#define GEOM_CYL_INSIDE_MIN NV_R(1e-6)
#else
#define GEOM_CYL_INSIDE_MIN 1e-9
#endif

/* Writes to src the cylinder's source point seen from X (3 values), as in SPEC: nearest
 * surface point outside, an outward-pushing point at least GEOM_CYL_INSIDE_MIN away inside. */
void geom_cylinder_source(const scenario_cylinder_t *c, const navctl_real_t *X, navctl_real_t src[3]);

/* Signed clearance of X (3 values) to the cylinder (SPEC): < 0 inside, 0 on the surface. */
navctl_real_t geom_cylinder_clearance(const scenario_cylinder_t *c, const navctl_real_t *X);

/* Clearance of X to the point P: sqrt of the sequential sum of squares over dim values
 * (dim 3, else 2). */
navctl_real_t geom_point_clearance(int dim, const navctl_real_t *X, const navctl_real_t *P);

/* The sources of s within Po = s->planner.Po of X in SPEC order (points in file order, then
 * each cylinder's source point in file order) into buf (room for n_points + n_cyls); returns
 * their number. [2] = 0 in 2D. */
size_t geom_sense(const scenario_t *s, const navctl_real_t *X, navctl_real_t (*buf)[3]);

/* World clearance at X (dim values): minimum over points (norm of difference) and cylinders
 * (signed clearance), in file order; +inf when there is no obstacle. */
navctl_real_t geom_clearance(const scenario_t *s, const navctl_real_t *X);

#endif /* NAVCTL_GEOMETRY_H */
