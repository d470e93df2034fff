/*
 * world.h - the planner's world inside a target image, as navctl-plan computes it: the
 * sources sensed at X (within Po, SPEC order) and the world clearance of a path point.
 */
#ifndef NAVCTL_TT_WORLD_H
#define NAVCTL_TT_WORLD_H

#include "scenario_data.h"

/* Writes the sources of s within Po of X (points in file order, then each cylinder's source
 * point) to buf (room for n_points + n_cyls) and returns their number. */
size_t tt_sense(const tt_scenario_t *s, navctl_real_t Po, const navctl_real_t *X,
                navctl_real_t (*buf)[3]);

/* Minimum clearance of X over the points and cylinders of s (+inf when none). */
navctl_real_t tt_clearance(const tt_scenario_t *s, const navctl_real_t *X);

#endif
