/*
 * scenario.h - planner scenario files (SPEC section 2, "Scenario files") for the host
 * programs: load, override planner keys, validate. The SIL harness's scenario.py is the
 * Python twin and gives the same messages. Every message has the form "FIELD: reason", FIELD being the
 * path of the offending value ("planner.kappa", "points[3][1]", "start", ...).
 *
 * Order of checks: the JSON syntax; top-level keys (unknown keys in file order, then missing
 * required keys in the order name, dim, start, goal, planner); the values of name, dim,
 * start, goal, points, cylinders, planner (types, finiteness, lengths; planner: unknown keys,
 * missing gains, types); then scenario_check: the planner ranges in apf_validate's order,
 * then start and goal against the obstacles.
 */
#ifndef NAVCTL_SCENARIO_H
#define NAVCTL_SCENARIO_H

#include <stdbool.h>
#include <stddef.h>

#include "apf.h"

/* Cylinder obstacle: vertical solid of radius r around (cx, cy) from z0 to z1 (z0 <= z1,
 * r > 0); 3D scenarios only. (The simulators' geometry of it lives with the simulators.) */
typedef struct {
    navctl_real_t cx;
    navctl_real_t cy;
    navctl_real_t r;
    navctl_real_t z0;
    navctl_real_t z1;
} scenario_cylinder_t;

/* Start/goal closer than this to an obstacle point are rejected (SPEC). */
#define SCENARIO_ENDPOINT_EPS NV_R(1e-9)

typedef struct {
    char *name;
    int dim;
    navctl_real_t start[3];
    navctl_real_t goal[3];
    navctl_real_t *points;         /* n_points * dim values, file order */
    size_t n_points;
    scenario_cylinder_t *cyls; /* dim 3 only */
    size_t n_cyls;
    apf_config_t planner;    /* method = APF_GNRON until the caller sets it; d, goal_tol may be APF_DERIVED */
} scenario_t;

/* Loads and structurally checks the file at path into *s (free with scenario_free).
 * Returns false with "FIELD: reason" (or "invalid JSON: ..." / "cannot read file: ...") in err.
 * On failure *s holds nothing to free. Does not run scenario_check. */
bool scenario_load(const char *path, scenario_t *s, char *err, size_t errlen);

/* Same from a text already in memory. */
bool scenario_parse(const char *text, size_t len, scenario_t *s, char *err, size_t errlen);

/* Applies one "NAME=VALUE" override of a planner key (the CLI's --set). Values: numbers
 * (strict, finite), J an integer, vt_side ccw|cw. False with a message naming NAME. */
bool scenario_set(scenario_t *s, const char *assignment, char *err, size_t errlen);

/* Validates the planner parameters (with the method already set) and start/goal against the
 * obstacles. False with "planner.NAME: reason", "start: ..." or "goal: ..." in err. */
bool scenario_check(const scenario_t *s, char *err, size_t errlen);

/* Frees what scenario_load allocated and zeroes *s (a zeroed *s is also accepted). */
void scenario_free(scenario_t *s);

/* True when X (3 values) is inside the cylinder or on its surface (q <= r, z0 <= z <= z1). */
bool scenario_cylinder_inside(const scenario_cylinder_t *c, const navctl_real_t *X);

/* Checks that X (dim values, finite) is not within SCENARIO_ENDPOINT_EPS of any of the points
 * (dim values each) nor inside any cylinder (3D only). Returns
 * true when X is acceptable; else false and, if bad_index != NULL, the index of the first
 * offending obstacle (points first, then cylinders as n_points + i). */
bool scenario_endpoint_ok(int dim, const navctl_real_t *X, const navctl_real_t *points,
                          size_t n_points, const scenario_cylinder_t *cyls, size_t n_cyls,
                          size_t *bad_index);

/* Parses a method name (traditional|gnron|conv_vt|exp_vt); false if unknown. */
bool scenario_method(const char *name, apf_method_t *m);

/* The name of method m. */
const char *scenario_method_name(apf_method_t m);

#endif
