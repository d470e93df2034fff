/* mimo2_plant.c - SPEC 6.9 plant and reference, evaluated exactly as SPEC writes them. */
#include "mimo2_plant.h"

#include <math.h>
#include <string.h>

#define MIMO2_PI 3.14159265358979323846

bool mimo2_plant_parse_variant(mimo2_plant_t *p, const char *s)
{
    if (strcmp(s, "adapted") == 0) { p->variant = MIMO2_ADAPTED; return true; }
    if (strcmp(s, "book") == 0) { p->variant = MIMO2_BOOK; return true; }
    return false;
}

void mimo2_plant_reset(mimo2_plant_t *p)
{
    for (int i = 0; i < 4; ++i) p->x[i] = 0.0;
}

void mimo2_plant_step(mimo2_plant_t *p, unsigned k, const double *u, double *y_next)
{
    const double kk = (double)k;
    const double a = 1.0 + 0.1 * sin(((2.0 * MIMO2_PI) * kk) / 1500.0);
    const double b = 1.0 + 0.1 * cos(((2.0 * MIMO2_PI) * kk) / 1500.0);
    const double x1 = p->x[0], x2 = p->x[1], x3 = p->x[2], x4 = p->x[3];
    const double n1 = (x1 * x1) / (1.0 + x1 * x1) + 0.3 * x2;
    const double n2 = (x1 * x1) / (((1.0 + x2 * x2) + x3 * x3) + x4 * x4) + a * u[0];
    const double n3 = (x3 * x3) / (1.0 + x3 * x3) + 0.2 * x4;
    const double n4 = (x3 * x3) / (((1.0 + x1 * x1) + x2 * x2) + x4 * x4) + b * u[1];
    p->x[0] = n1;
    p->x[1] = n2;
    p->x[2] = n3;
    p->x[3] = n4;
    if (p->variant == MIMO2_BOOK) {
        y_next[0] = n1;
        y_next[1] = n3;
    } else {
        y_next[0] = n2;
        y_next[1] = n4;
    }
}

void mimo2_plant_yd_next(unsigned k, double *yd)
{
    const double kk = (double)k;
    const double s2 = 0.25 * sin(((0.5 * MIMO2_PI) * kk) / 100.0);
    yd[0] = (0.5 + 0.25 * cos(((0.25 * MIMO2_PI) * kk) / 100.0)) + s2;
    yd[1] = (0.5 + 0.25 * sin(((0.25 * MIMO2_PI) * kk) / 100.0)) + s2;
}
