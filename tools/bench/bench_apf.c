/*
 * bench_apf.c - drives the APF planner for benchmarks.
 *   bench_apf [--method M] [--dim 2|3] [--sources N] [--steps K] [--time]
 * Each of the K steps is one apf_step at the same position X = 0 with the same N sources,
 * all inside Po (so every source does the whole repulsion work) and placed behind X so the
 * robot is not in a local minimum; apf_reset between steps (outside apf_step) keeps the work
 * identical. Without --time it just runs (for callgrind, which counts apf_step's
 * instructions); with --time it prints "ns_per_step V" (clock_gettime, for scale only).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "apf.h"
#include "cli.h"
#include "scenario.h"

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    apf_config_t cfg;
    apf_config_default(&cfg);
    cfg.kappa = 1;
    cfg.beta = 0.5;
    cfg.Po = 10;
    cfg.step = 0.5;
    cfg.J = 1000000000L;
    long steps = 10000, nsrc = 16, dim = 3;
    int timed = 0;
    for (int i = 1; i < argc; ++i) {
        const char *v;
        if (strcmp(argv[i], "--help") == 0) {
            printf("usage: bench_apf [--method traditional|gnron|conv_vt|exp_vt] [--dim 2|3]\n"
                   "                 [--sources N] [--steps K] [--time]\n");
            return 0;
        }
        if (strcmp(argv[i], "--version") == 0) { cli_print_version("bench_apf"); return 0; }
        if (strcmp(argv[i], "--time") == 0) { timed = 1; continue; }
        if (cli_opt(argc, argv, &i, "--method", &v) > 0) {
            if (!scenario_method(v, &cfg.method)) { fprintf(stderr, "bench_apf: bad --method %s\n", v); return 2; }
        } else if (cli_opt(argc, argv, &i, "--dim", &v) > 0) {
            if (!cli_parse_long(v, 2, 3, &dim)) { fprintf(stderr, "bench_apf: bad --dim\n"); return 2; }
        } else if (cli_opt(argc, argv, &i, "--sources", &v) > 0) {
            if (!cli_parse_long(v, 0, (long)APF_SOURCE_CAPACITY, &nsrc)) {
                fprintf(stderr, "bench_apf: bad --sources (0..%u)\n", (unsigned)APF_SOURCE_CAPACITY);
                return 2;
            }
        } else if (cli_opt(argc, argv, &i, "--steps", &v) > 0) {
            if (!cli_parse_long(v, 1, 1000000000L, &steps)) { fprintf(stderr, "bench_apf: bad --steps\n"); return 2; }
        } else { fprintf(stderr, "bench_apf: unknown option %s\n", argv[i]); return 2; }
    }
    cfg.dim = (int)dim;
    static double src[APF_SOURCE_CAPACITY][3];
    for (long k = 0; k < nsrc; k++) {
        /* behind X (angles 100..260 degrees), radius 2..9, a little height in 3D */
        double th = (100.0 + 160.0 * (double)k / (double)(nsrc > 1 ? nsrc - 1 : 1)) * (NAVCTL_PI / 180.0);
        double r = 2.0 + 7.0 * (double)(k % 8) / 7.0;
        src[k][0] = r * cos(th);
        src[k][1] = r * sin(th);
        src[k][2] = dim == 3 ? 0.1 * (double)(k % 5) : 0.0;
    }
    apf_t p;
    const double X[3] = {0, 0, 0}, goal[3] = {100, 0, 0};
    if (apf_configure(&p, &cfg) != NAVCTL_OK || apf_set_task(&p, X, goal) != NAVCTL_OK) return 2;
    apf_step_out_t o;
    double sink = 0;
    double t0 = now_ns();
    for (long s = 0; s < steps; s++) {
        apf_reset(&p);
        if (apf_step(&p, X, (const double (*)[3])src, (size_t)nsrc, &o) != NAVCTL_OK) return 1;
        if (o.status != APF_MOVING || o.vt_created) return 1;
        sink += o.next[0];
    }
    double t1 = now_ns();
    if (timed) printf("ns_per_step %.1f\n", (t1 - t0) / (double)steps);
    return sink > 0 ? 0 : 1;
}
