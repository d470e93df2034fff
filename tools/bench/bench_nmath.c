/*
 * bench_nmath.c - full accuracy sweeps of the portable math (firmware/core/nmath) and a call
 * loop for instruction counting.
 *   bench_nmath --sweep N [--seed S]     N inputs per function and precision (plus the edge
 *                                        list); prints "func prec inputs max_ulp mean_ulp x y"
 *   bench_nmath --calls FUNC PREC N      calls FUNC (exp|atan|pow|sin|cos|acos) in PREC
 *                                        (double|float) N times on typical inputs (callgrind)
 * Exit status 1 if any measured error exceeds 1 ulp (the documented bound).
 */
#include <stdlib.h>
#include <string.h>

#include "nmath_check.h"

static volatile double g_sink_d;
static volatile float g_sink_f;

static int parse_func(const char *s)
{
    for (int f = 0; f < NMF_COUNT; ++f)
        if (strcmp(s, NMC_NAMES[f]) == 0) return f;
    return -1;
}

/* Typical inputs: the arguments the core passes (|pi*phi| for atan, -atan(...) for exp, ...). */
static int calls(int f, int is_float, long n)
{
    nmc_rng_t r = { 12345u };
    enum { NIN = 1024 };
    static double xs[NIN], ys[NIN];
    static float xf[NIN], yf[NIN];
    for (int i = 0; i < NIN; ++i) {
        double x = nmc_uniform(&r, -1.5, 1.5), y = 0.0;
        if (f == NMF_ATAN) x = nmc_uniform(&r, 0.0, 4.0);
        if (f == NMF_POW) { x = nmc_uniform(&r, 0.1, 20.0); y = 2.0; }
        if (f == NMF_SIN || f == NMF_COS) x = nmc_uniform(&r, -6.3, 6.3);
        if (f == NMF_ACOS) x = nmc_uniform(&r, -1.0, 1.0);
        xs[i] = x; ys[i] = y; xf[i] = (float)x; yf[i] = (float)y;
    }
    for (long i = 0; i < n; ++i) {
        const int j = (int)(i % NIN);
        long double ref;
        (void)ref;
        if (is_float) {
            switch (f) {
            case NMF_EXP: g_sink_f = nm_expf(xf[j]); break;
            case NMF_ATAN: g_sink_f = nm_atanf(xf[j]); break;
            case NMF_POW: g_sink_f = nm_powf(xf[j], yf[j]); break;
            case NMF_SIN: g_sink_f = nm_sinf(xf[j]); break;
            case NMF_COS: g_sink_f = nm_cosf(xf[j]); break;
            default: g_sink_f = nm_acosf(xf[j]); break;
            }
        } else {
            switch (f) {
            case NMF_EXP: g_sink_d = nm_exp(xs[j]); break;
            case NMF_ATAN: g_sink_d = nm_atan(xs[j]); break;
            case NMF_POW: g_sink_d = nm_pow(xs[j], ys[j]); break;
            case NMF_SIN: g_sink_d = nm_sin(xs[j]); break;
            case NMF_COS: g_sink_d = nm_cos(xs[j]); break;
            default: g_sink_d = nm_acos(xs[j]); break;
            }
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 5 && strcmp(argv[1], "--calls") == 0) {
        const int f = parse_func(argv[2]);
        const long n = strtol(argv[4], NULL, 10);
        if (f < 0 || n <= 0 || (strcmp(argv[3], "double") != 0 && strcmp(argv[3], "float") != 0)) {
            fprintf(stderr, "bench_nmath: bad --calls arguments\n");
            return 2;
        }
        return calls(f, strcmp(argv[3], "float") == 0, n);
    }
    long n = 1000000;
    uint64_t seed = 1;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--sweep") == 0 && i + 1 < argc) n = strtol(argv[++i], NULL, 10);
        else if (strcmp(argv[i], "--seed") == 0 && i + 1 < argc) seed = strtoull(argv[++i], NULL, 10);
        else if (strcmp(argv[i], "--help") == 0) {
            printf("usage: bench_nmath [--sweep N] [--seed S] | --calls FUNC double|float N\n");
            return 0;
        } else { fprintf(stderr, "bench_nmath: unknown option %s\n", argv[i]); return 2; }
    }
    if (n <= 0) { fprintf(stderr, "bench_nmath: bad --sweep\n"); return 2; }
    int bad = 0;
    printf("func prec inputs max_ulp mean_ulp worst_x worst_y\n");
    for (int f = 0; f < NMF_COUNT; ++f) {
        for (int fl = 0; fl < 2; ++fl) {
            const nmc_stat_t s = nmc_sweep((nmc_func_t)f, fl, n, seed);
            printf("%s %s %ld %.4f %.4f %.17g %.17g\n", NMC_NAMES[f], fl ? "float" : "double", s.n,
                   s.max_ulp, s.sum_ulp / (double)s.n, s.worst_x, s.worst_y);
            fflush(stdout);
            if (!(s.max_ulp <= 1.0)) bad = 1;
        }
    }
    return bad;
}
