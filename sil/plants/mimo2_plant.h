/*
 * mimo2_plant.h - C twin of SPEC 6.9's 2 x 2 MIMO benchmark plant (adapted from Hou & Jin's
 * MIMO-CFDL example: coupled, nonlinear, time-varying) and its reference. Lives outside
 * firmware/: the controller never sees it; navctl-track, the tests and the benchmarks link it.
 */
#ifndef NAVCTL_MIMO2_PLANT_H
#define NAVCTL_MIMO2_PLANT_H

#include <stdbool.h>

typedef enum {
    MIMO2_ADAPTED = 0, /* y = (x2, x4): the actuated states, relative degree 1 (default) */
    MIMO2_BOOK = 1     /* y = (x1, x3): the book's outputs, relative degree 2 */
} mimo2_variant_t;

typedef struct {
    mimo2_variant_t variant;
    double x[4]; /* x1..x4 */
} mimo2_plant_t;

/* Parses "adapted|book" into p->variant; false if malformed. */
bool mimo2_plant_parse_variant(mimo2_plant_t *p, const char *s);

/* x = 0 (every iteration starts there, so y[1] = 0). */
void mimo2_plant_reset(mimo2_plant_t *p);

/* One step k: u[k] = (u[0], u[1]) in, y[k+1] (2 values) out; the state advances. */
void mimo2_plant_step(mimo2_plant_t *p, unsigned k, const double *u, double *y_next);

/* Reference yd[k+1] (2 values) for step k. */
void mimo2_plant_yd_next(unsigned k, double *yd);

#endif
