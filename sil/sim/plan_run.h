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

/* Plans s (loaded, overridden, method set and checked: scenario_check) into *r (free it with
 * plan_result_free, also after a failure). True when r->failure == PLAN_RUN_OK. */
bool plan_run(const scenario_t *s, plan_result_t *r);

/* Frees what plan_run allocated and zeroes *r. */
void plan_result_free(plan_result_t *r);

#endif
