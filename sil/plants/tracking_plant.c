/* tracking_plant.c - SPEC 2.3 plant and reference, evaluated exactly as SPEC writes them. */
#include "tracking_plant.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PLANT_PI 3.14159265358979323846

bool tracking_plant_parse_ak(tracking_plant_t *p, const char *s)
{
    if (strcmp(s, "paper") == 0) { p->ak = PLANT_AK_PAPER; return true; }
    if (strcmp(s, "hou") == 0) { p->ak = PLANT_AK_HOU; return true; }
    if (strcmp(s, "zero") == 0) { p->ak = PLANT_AK_ZERO; return true; }
    if (strncmp(s, "const:", 6) == 0 && s[6] != '\0') {
        char *end = NULL;
        double v = strtod(s + 6, &end);
        if (*end != '\0' || !isfinite(v)) return false;
        p->ak = PLANT_AK_CONST;
        p->ak_const = v;
        return true;
    }
    return false;
}

bool tracking_plant_parse_model(tracking_plant_t *p, const char *s)
{
    if (strcmp(s, "paper") == 0) { p->model = PLANT_MODEL_PAPER; return true; }
    if (strcmp(s, "script") == 0) { p->model = PLANT_MODEL_SCRIPT; return true; }
    return false;
}

double tracking_plant_a(const tracking_plant_t *p, unsigned k)
{
    const double r = round((double)k / 500.0);
    switch (p->ak) {
    case PLANT_AK_PAPER: return 0.1 * r;
    case PLANT_AK_HOU: return 1.0 + r;
    case PLANT_AK_CONST: return p->ak_const;
    case PLANT_AK_ZERO:
    default: return 0.0;
    }
}

double tracking_plant_step(const tracking_plant_t *p, unsigned k, double y, double u)
{
    return tracking_plant_step_a(p, k, y, u, 0.0);
}

double tracking_plant_step_a(const tracking_plant_t *p, unsigned k, double y, double u, double a_offset)
{
    if (k < 250u) {
        const double a = a_offset == 0.0 ? tracking_plant_a(p, k) : tracking_plant_a(p, k) + a_offset;
        const double c = u + a * sin(y);
        return (y * u) / (1.0 + y * y) + c * c * c;
    }
    if (p->model == PLANT_MODEL_SCRIPT) return (y * (u * u * u)) / (1.0 + y * y) + u * u * u;
    const double c = u;
    return (y * u) / (1.0 + y * y) + c * c * c;
}

double tracking_plant_yd_next(unsigned k)
{
    if (k < 250u) {
        const long m = lround((double)k / 100.0);
        return (m % 2 == 0) ? 0.5 : -0.5;
    }
    return 0.5 * sin((double)k * PLANT_PI / 100.0) + 0.3 * cos((double)k * PLANT_PI / 50.0);
}
