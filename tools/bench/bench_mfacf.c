/*
 * bench_mfacf.c - drives a form of the MFAC family (firmware/core/mfacf, SPEC 6) through its
 * experiment for instruction counting (tools/bench/family.py: callgrind --toggle-collect=
 * mfacf_step or mfacf_end_iteration).
 *   bench_mfacf --form pfdl|ffdl|mimo [--L N] [--Ly N] [--Lu N] [--m N] [--law conventional|
 *               exponential] [--q X] [--eps X] --steps N
 * Plants: the tracker (SISO and m = 1), mimo2 (m = 2), and for m = 3, 4 a coupled linear plant
 * y_i[k+1] = 0.5 y_i + (0.8 + 0.1 i) u_i + 0.1 u_{i+1}. Prints the last u as a checksum.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "mfacf.h"
#include "mimo2_plant.h"
#include "tracking_plant.h"

static mfacf_t g_t;

int main(int argc, char **argv)
{
    mfacf_config_t c;
    mfacf_config_default(&c, MFACF_FORM_PFDL);
    long steps = 0, L = 1, Ly = 0, Lu = 1, m = 1;
    double q = 0.0, eps = 0.01;
    int law = 0;
    for (int i = 1; i < argc; ++i) {
        const char *v = NULL;
        if (cli_opt(argc, argv, &i, "--form", &v) > 0) {
            if (strcmp(v, "pfdl") == 0) c.form = MFACF_FORM_PFDL;
            else if (strcmp(v, "ffdl") == 0) c.form = MFACF_FORM_FFDL;
            else if (strcmp(v, "mimo") == 0) c.form = MFACF_FORM_MIMO;
            else return 2;
        } else if (cli_opt(argc, argv, &i, "--law", &v) > 0) {
            law = strcmp(v, "exponential") == 0;
        } else if (cli_opt(argc, argv, &i, "--L", &v) > 0) {
            if (!cli_parse_long(v, 1, 8, &L)) return 2;
        } else if (cli_opt(argc, argv, &i, "--Ly", &v) > 0) {
            if (!cli_parse_long(v, 0, 4, &Ly)) return 2;
        } else if (cli_opt(argc, argv, &i, "--Lu", &v) > 0) {
            if (!cli_parse_long(v, 1, 4, &Lu)) return 2;
        } else if (cli_opt(argc, argv, &i, "--m", &v) > 0) {
            if (!cli_parse_long(v, 1, 4, &m)) return 2;
        } else if (cli_opt(argc, argv, &i, "--q", &v) > 0) {
            if (!cli_parse_double(v, &q)) return 2;
        } else if (cli_opt(argc, argv, &i, "--eps", &v) > 0) {
            if (!cli_parse_double(v, &eps)) return 2;
        } else if (cli_opt(argc, argv, &i, "--steps", &v) > 0) {
            if (!cli_parse_long(v, 1, 1000000000L, &steps)) return 2;
        } else {
            fprintf(stderr, "bench_mfacf: unknown option %s\n", argv[i]);
            return 2;
        }
    }
    if (steps <= 0) { fprintf(stderr, "usage: bench_mfacf --form F [...] --steps N\n"); return 2; }
    c.law = law ? MFAC_LAW_EXPONENTIAL : MFAC_LAW_CONVENTIONAL;
    if (c.form == MFACF_FORM_PFDL) c.L = (uint32_t)L;
    if (c.form == MFACF_FORM_FFDL) { c.Ly = (uint32_t)Ly; c.Lu = (uint32_t)Lu; }
    if (c.form == MFACF_FORM_MIMO) c.m = (uint32_t)m;
    c.q = (navctl_real_t)q;
    c.eps = (navctl_real_t)eps;
    navctl_status_t s = mfacf_configure(&g_t, &c);
    if (s != NAVCTL_OK) { fprintf(stderr, "bench_mfacf: %s\n", mfacf_status_str(s)); return 2; }
    const uint32_t ch = mfacf_channels(&g_t);
    const tracking_plant_t tp = { PLANT_AK_PAPER, 0.0, PLANT_MODEL_PAPER };
    mimo2_plant_t mp = { MIMO2_ADAPTED, { 0, 0, 0, 0 } };
    double y[MFACF_M_MAX] = { 0 };
    navctl_real_t u[MFACF_M_MAX] = { 0 };
    unsigned k = 1;
    for (long st = 0; st < steps; ++st) {
        double yd[MFACF_M_MAX] = { 0.0 };
        if (ch == 1u) yd[0] = tracking_plant_yd_next(k);
        else if (ch == 2u) mimo2_plant_yd_next(k, yd);
        else for (uint32_t i = 0; i < ch; ++i) yd[i] = 0.4 * sin(0.05 * (double)(k * (i + 1u)));
        navctl_real_t yr[MFACF_M_MAX], ydr[MFACF_M_MAX];
        for (uint32_t i = 0; i < ch; ++i) { yr[i] = (navctl_real_t)y[i]; ydr[i] = (navctl_real_t)yd[i]; }
        if (mfacf_step(&g_t, yr, ydr, u) != NAVCTL_OK) return 3;
        if (ch == 1u) {
            y[0] = tracking_plant_step(&tp, k, y[0], (double)u[0]);
        } else if (ch == 2u) {
            const double ud[2] = { (double)u[0], (double)u[1] };
            mimo2_plant_step(&mp, k, ud, y);
        } else {
            double yn[MFACF_M_MAX];
            for (uint32_t i = 0; i < ch; ++i)
                yn[i] = 0.5 * y[i] + (0.8 + 0.1 * (double)i) * (double)u[i] + 0.1 * (double)u[(i + 1u) % ch];
            for (uint32_t i = 0; i < ch; ++i) y[i] = yn[i];
        }
        if (++k > c.K) {
            navctl_real_t yl[MFACF_M_MAX];
            for (uint32_t i = 0; i < ch; ++i) yl[i] = (navctl_real_t)y[i];
            if (mfacf_end_iteration(&g_t, yl) != NAVCTL_OK) return 3;
            for (uint32_t i = 0; i < ch; ++i) y[i] = 0.0;
            mimo2_plant_reset(&mp);
            k = 1;
        }
    }
    printf("last_u %.9g\n", (double)u[0]);
    return 0;
}
