/*
 * scenario_data.h - a planner scenario compiled into a target image: the world (obstacle
 * points and cylinders, start, goal) and the planner keys of the scenario file. The C files
 * are generated at build time from the scenario files (sil/scenarios, JSON) by gen_scenario.py.
 */
#ifndef NAVCTL_TT_SCENARIO_DATA_H
#define NAVCTL_TT_SCENARIO_DATA_H

#include "apf.h"
#include "scenario.h" /* scenario_cylinder_t */

typedef struct {
    const char *name;
    int dim;
    navctl_real_t start[3];
    navctl_real_t goal[3];
    const navctl_real_t (*points)[3]; /* [2] = 0 in 2D */
    size_t n_points;
    const scenario_cylinder_t *cyls;
    size_t n_cyls;
    /* Applies the file's planner keys to cfg (which holds apf_config_default). */
    void (*apply)(apf_config_t *cfg);
} tt_scenario_t;

#endif
