/*
 * nmath_step.c - drives the tracker through the SPEC 2.3 experiment in whatever variant it is
 * built (double or float, libm or portable math: mk/variants.mk), for instruction counting.
 *   nmath_step conventional|exponential STEPS
 * callgrind --toggle-collect=mfac_step gives the instructions of the core per step.
 * Prints the last u (%.9g) as a checksum.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mfac.h"
#include "tracking_plant.h"

static mfac_t g_t;

int main(int argc, char **argv)
{
    if (argc != 3 || (strcmp(argv[1], "conventional") != 0 && strcmp(argv[1], "exponential") != 0)) {
        fprintf(stderr, "usage: nmath_step conventional|exponential STEPS\n");
        return 2;
    }
    const long steps = strtol(argv[2], NULL, 10);
    if (steps <= 0) { fprintf(stderr, "nmath_step: bad STEPS\n"); return 2; }
    mfac_config_t cfg;
    mfac_config_default(&cfg);
    cfg.law = strcmp(argv[1], "exponential") == 0 ? MFAC_LAW_EXPONENTIAL : MFAC_LAW_CONVENTIONAL;
    const tracking_plant_t plant = { PLANT_AK_PAPER, 0.0, PLANT_MODEL_PAPER };
    if (mfac_configure(&g_t, &cfg) != NAVCTL_OK) return 2;
    double y = 0.0;
    navctl_real_t u = NV_R(0.0);
    unsigned k = 1;
    for (long s = 0; s < steps; ++s) {
        if (mfac_step(&g_t, (navctl_real_t)y, (navctl_real_t)tracking_plant_yd_next(k), &u) != NAVCTL_OK) return 3;
        y = tracking_plant_step(&plant, k, y, (double)u);
        if (++k > cfg.K) {
            if (mfac_end_iteration(&g_t, (navctl_real_t)y) != NAVCTL_OK) return 3;
            y = 0.0;
            k = 1;
        }
    }
    printf("sizeof_real %u last_u %.9g\n", (unsigned)sizeof(navctl_real_t), (double)u);
    return 0;
}
