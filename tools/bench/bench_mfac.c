/*
 * bench_mfac.c - drives the tracker through the SPEC 2.3 experiment for benchmarks.
 *   bench_mfac --law conventional|exponential --steps N [--time]
 * Without --time it just runs (for callgrind, which counts mfac_step's instructions);
 * with --time it prints the wall-clock nanoseconds per mfac_step call (clock_gettime).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "mfac.h"
#include "tracking_plant.h"

static mfac_t g_t;

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    mfac_config_t cfg;
    mfac_config_default(&cfg);
    long steps = 10000;
    int timed = 0;
    for (int i = 1; i < argc; ++i) {
        const char *v;
        if (strcmp(argv[i], "--help") == 0) {
            printf("usage: bench_mfac [--law conventional|exponential] [--steps N] [--time]\n");
            return 0;
        }
        if (strcmp(argv[i], "--version") == 0) { cli_print_version("bench_mfac"); return 0; }
        if (strcmp(argv[i], "--time") == 0) { timed = 1; continue; }
        if (cli_opt(argc, argv, &i, "--law", &v) > 0) {
            if (strcmp(v, "exponential") == 0) cfg.law = MFAC_LAW_EXPONENTIAL;
            else if (strcmp(v, "conventional") == 0) cfg.law = MFAC_LAW_CONVENTIONAL;
            else { fprintf(stderr, "bench_mfac: bad --law %s\n", v); return 2; }
        } else if (cli_opt(argc, argv, &i, "--steps", &v) > 0) {
            if (!cli_parse_long(v, 1, 1000000000L, &steps)) { fprintf(stderr, "bench_mfac: bad --steps\n"); return 2; }
        } else { fprintf(stderr, "bench_mfac: unknown option %s\n", argv[i]); return 2; }
    }
    const tracking_plant_t plant = { PLANT_AK_PAPER, 0.0, PLANT_MODEL_PAPER };
    if (mfac_configure(&g_t, &cfg) != NAVCTL_OK) return 2;
    /* precompute the reference so that only the controller and the plant run in the loop */
    static double yd[MFAC_K_CAPACITY + 2];
    for (unsigned k = 1; k <= cfg.K; ++k) yd[k] = tracking_plant_yd_next(k);
    double *us = timed ? malloc((size_t)steps * sizeof *us) : NULL;
    if (timed && us == NULL) return 2;
    double y = 0.0, checksum = 0.0;
    unsigned k = 1;
    const double t0 = now_ns();
    for (long s = 0; s < steps; ++s) {
        double u;
        if (mfac_step(&g_t, y, yd[k], &u) != NAVCTL_OK) { free(us); return 3; }
        if (us) us[s] = u;
        y = tracking_plant_step(&plant, k, y, u);
        if (++k > cfg.K) {
            if (mfac_end_iteration(&g_t, y) != NAVCTL_OK) { free(us); return 3; }
            y = 0.0;
            k = 1;
        }
    }
    const double t_loop = now_ns() - t0;
    if (timed) {
        /* the same loop without the controller (recorded u replayed): the difference is the
         * controller's share, free of clock-read overhead */
        double y2 = 0.0;
        k = 1;
        const double t1 = now_ns();
        for (long s = 0; s < steps; ++s) {
            y2 = tracking_plant_step(&plant, k, y2, us[s]); /* NOLINT(clang-analyzer-core.NullDereference): us is set when timed */
            checksum += y2;
            if (++k > cfg.K) { y2 = 0.0; k = 1; }
        }
        const double t_plant = now_ns() - t1;
        printf("ns_per_step %.2f loop_ns_per_step %.2f plant_ns_per_step %.2f steps %ld checksum %.17g\n",
               (t_loop - t_plant) / (double)steps, t_loop / (double)steps, t_plant / (double)steps,
               steps, checksum);
        free(us);
    }
    return 0;
}
