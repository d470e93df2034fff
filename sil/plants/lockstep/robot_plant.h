/*
 * robot_plant.h - C twin of the planner SIL's robot plant (sil/plants/robot.py: the same
 * world model, the same operations in the same order, so the same bits): a robot in a
 * scenario's world (SPEC section 2) that moves to the commanded position and senses the
 * obstacle sources within its sensing radius (points in file order, then each cylinder's
 * source point; sil/sim/geometry.h), with the true clearance of the position, the goal's
 * clearance and the collision flag (clearance < 0).
 * Pure C11 (math through geometry.c), no heap, no globals: the state is a caller-owned
 * robot_plant_t over a caller-owned scenario_t (loaded once at set-up); a state carries at most
 * APF_SOURCE_CAPACITY sources (more are counted in n_sources, and in over_capacity).
 */
#ifndef NAVCTL_ROBOT_PLANT_H
#define NAVCTL_ROBOT_PLANT_H

#include <stdbool.h>
#include <stdint.h>

#include "plant_server.h"
#include "scenario.h"
#include "transport.h"

typedef struct {
    const scenario_t *world;      /* the world (caller-owned; outlives the plant) */
    navctl_real_t radius_m;       /* sensing radius */
    navctl_real_t start[3];       /* [2] = 0 in 2D */
    navctl_real_t goal[3];
    navctl_real_t x[3];           /* the position */
    navctl_real_t goal_clearance; /* world clearance of the goal */
    uint32_t j;                   /* the last command's j */
    uint32_t moves, collisions, over_capacity; /* counters (the Python plant's names) */
    bool count;                   /* count collisions and over_capacity in states */
} robot_plant_t;

/* Sets r up at the start of world (dim 2 or 3) with sensing radius radius_m (> 0). */
void robot_plant_init(robot_plant_t *r, const scenario_t *world, navctl_real_t radius_m);

/* Back to the start (j = 0). */
void robot_plant_reset(robot_plant_t *r);

/* Moves to next (the first dim values; [2] = 0 in 2D). */
void robot_plant_move_to(robot_plant_t *r, const navctl_real_t next[3]);

/* The planner state of the robot where it is into *s (seq, t_us, j given): position,
 * clearances, collision, the sensed sources (the first APF_SOURCE_CAPACITY; n_sources all). */
void robot_plant_state(robot_plant_t *r, uint32_t seq, int64_t t_us, uint32_t j, node_plan_state_t *s);

/* A planner command's check and move (the robot plant's and the mecanum plant's planner
 * phase): false (nothing changed) for a dim other than the plant's or a non-finite next of
 * a MOVING command; else moves on MOVING, holds otherwise, and sets r->j. */
bool robot_plant_command(robot_plant_t *r, const node_plan_cmd_t *c);

/* The robot plant as a plant_server_t physics (phys: a robot_plant_t). */
extern const plant_physics_t robot_plant_physics;

/* The robot plant's configuration text (navctl-node --mode plan hashes the same) into buf;
 * false if it does not fit. */
bool robot_plant_config_text(const robot_plant_t *r, const char *experiment_id, char *buf, size_t n);

#endif /* NAVCTL_ROBOT_PLANT_H */
