/*
 * expected.h - the values a target image must reproduce, generated at build time by
 * gen_expected.py from the host programs (navctl-track, navctl-plan) built with the same
 * real type and math option as the image. Values are doubles (a float result is exact in one).
 */
#ifndef NAVCTL_TT_EXPECTED_H
#define NAVCTL_TT_EXPECTED_H

#include <stddef.h>
#include <stdint.h>

#include "apf.h"
#include "mfac.h"
#include "scenario_data.h"

typedef struct {
    mfac_law_t law;
    uint32_t K;
    uint32_t iterations;
    const double *mse;        /* per iteration n = 1..iterations */
    const double *max_abs_e;
} tt_track_expect_t;

typedef struct {
    const tt_scenario_t *scen;
    apf_method_t method;
    apf_run_status_t status;
    long iterations;
    double length, min_dist, Q;
    long turns;
    long turns_fixed[5];      /* 5, 10, 20, 30, 45 degrees */
    long n_vt;
    const long *vt_steps;
    size_t n_path;
    const double (*path)[3];  /* [2] = 0 in 2D */
} tt_plan_expect_t;

extern const char tt_expect_host[];      /* description of the host reference build */
extern const tt_track_expect_t tt_expect_track[];
extern const size_t tt_n_expect_track;
extern const tt_plan_expect_t tt_expect_plan[];
extern const size_t tt_n_expect_plan;

#endif
