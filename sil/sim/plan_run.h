/*
 * plan_run.h - one whole plan of a scenario in its own world (geometry.c): the planner loop of
 * navctl-plan and of the Python package's navctl.Planner.plan (the same code, the same bits).
 * At each position the world's sources within Po are sensed (geom_sense, SPEC order), the
 * planner takes one apf_step, and the path metrics get the world clearance of every point.
 * Not firmware: the path and the virtual-target steps are collected on the heap.
 */
#ifndef NAVCTL_PLAN_RUN_H
#define NAVCTL_PLAN_RUN_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "apf.h"
#include "pathmetrics.h"
#include "scenario.h"

typedef enum {
    PLAN_RUN_OK = 0,      /* a plan was made (status says how it ended) */
    PLAN_RUN_E_CONFIG,    /* apf_configure / apf_set_task / pm_configure refused: err */
    PLAN_RUN_E_PLANNER,   /* apf_step refused at step err_j with err_nsrc sources: err */
    PLAN_RUN_E_MEMORY,    /* out of memory */
    PLAN_RUN_E_POINT      /* out of memory or a non-finite path point during the plan */
} plan_run_failure_t;

typedef struct {
    navctl_real_t *pts;   /* path: n points of 3 values ([2] = 0 in 2D); the goal appended
                           * when reached */
    size_t n, cap;
    long *vt;             /* the steps j that created a virtual target, nvt of them */
    size_t nvt, vtcap;
    apf_run_status_t status;
    pm_result_t metrics;
    plan_run_failure_t failure;
    navctl_status_t err;
    long err_j;
    size_t err_nsrc;
} plan_result_t;

/* The robot plant's realism (issue 21), seeded, all off at 0 (then the bits are those without
 * it): the twin of sil/plants/robot.py's options, drawn from plant_rng.h, one draw per axis
 * (x, y[, z]) each time: the start's jitter, then the measurement of every position the
 * planner is given; per moving step the disturbance of the commanded position, then the
 * measurement. The planner (and the path metrics) get the measured position; the sources are
 * sensed and the clearances taken at the true one. */
typedef struct {
    uint64_t seed;
    double noise_sigma;        /* >= 0: the planner sees X + noise_sigma * g per axis */
    double disturbance_sigma;  /* >= 0: the robot moves to next + disturbance_sigma * g */
    double y0_sigma;           /* >= 0: the robot starts at start + y0_sigma * g */
} plan_realism_t;

#define PLAN_REALISM_OFF { 0u, 0.0, 0.0, 0.0 }

/* Plans s (loaded, overridden, method set and checked: scenario_check) into *r (free it with
 * plan_result_free, also after a failure). True when r->failure == PLAN_RUN_OK. */
bool plan_run(const scenario_t *s, plan_result_t *r);

/* plan_run with the robot's realism rl (NULL or all sigmas 0: plan_run's bits); every sigma
 * must be finite and >= 0 (plan_realism_valid). */
bool plan_run_realism(const scenario_t *s, const plan_realism_t *rl, plan_result_t *r);

/* true if every sigma of rl is finite and >= 0. */
bool plan_realism_valid(const plan_realism_t *rl);

/* Frees what plan_run allocated and zeroes *r. */
void plan_result_free(plan_result_t *r);

#endif
