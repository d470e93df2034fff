/* robot_plant.c - the robot plant's physics (see robot_plant.h; sil/plants/robot.py). */
#include "robot_plant.h"

#include <math.h>
#include <stdio.h>

#include "geometry.h"

static void pad(const scenario_t *w, const navctl_real_t *v, navctl_real_t out[3])
{
    out[0] = v[0];
    out[1] = v[1];
    out[2] = w->dim == 3 ? v[2] : NV_R(0.0);
}

void robot_plant_init(robot_plant_t *r, const scenario_t *world, navctl_real_t radius_m)
{
    r->world = world;
    r->radius_m = radius_m;
    pad(world, world->start, r->start);
    pad(world, world->goal, r->goal);
    r->goal_clearance = geom_clearance(world, r->goal);
    r->moves = r->collisions = r->over_capacity = 0u;
    r->count = true;
    robot_plant_reset(r);
}

void robot_plant_reset(robot_plant_t *r)
{
    r->x[0] = r->start[0];
    r->x[1] = r->start[1];
    r->x[2] = r->start[2];
    r->j = 0u;
}

void robot_plant_move_to(robot_plant_t *r, const navctl_real_t next[3])
{
    for (int i = 0; i < 3; i++) r->x[i] = i < r->world->dim ? next[i] : NV_R(0.0);
}

/* robot.py's sense: points in file order, then the cylinders' source points, within the
 * radius; the first APF_SOURCE_CAPACITY stored, all counted. */
static uint32_t sense(const robot_plant_t *r, navctl_real_t (*buf)[3])
{
    const scenario_t *w = r->world;
    const size_t d = (size_t)w->dim;
    uint32_t n = 0u;
    for (size_t i = 0; i < w->n_points; i++) {
        const navctl_real_t *P = w->points + i * d;
        if (geom_point_clearance(w->dim, r->x, P) <= r->radius_m) {
            if (n < APF_SOURCE_CAPACITY) {
                buf[n][0] = P[0];
                buf[n][1] = P[1];
                buf[n][2] = d == 3u ? P[2] : NV_R(0.0);
            }
            n++;
        }
    }
    for (size_t i = 0; i < w->n_cyls; i++) {
        navctl_real_t src[3];
        geom_cylinder_source(&w->cyls[i], r->x, src);
        if (geom_point_clearance(3, r->x, src) <= r->radius_m) {
            if (n < APF_SOURCE_CAPACITY) {
                buf[n][0] = src[0];
                buf[n][1] = src[1];
                buf[n][2] = src[2];
            }
            n++;
        }
    }
    return n;
}

void robot_plant_state(robot_plant_t *r, uint32_t seq, int64_t t_us, uint32_t j, node_plan_state_t *s)
{
    s->seq = seq;
    s->t_us = t_us;
    s->j = j;
    s->dim = r->world->dim;
    s->position[0] = r->x[0];
    s->position[1] = r->x[1];
    s->position[2] = r->x[2];
    s->n_sources = sense(r, s->sources);
    for (uint32_t i = s->n_sources; i < APF_SOURCE_CAPACITY; i++)
        s->sources[i][0] = s->sources[i][1] = s->sources[i][2] = NV_R(0.0);
    s->clearance = geom_clearance(r->world, r->x);
    s->goal_clearance = r->goal_clearance;
    s->collision = s->clearance < NV_R(0.0);
    if (r->count) {
        if (s->n_sources > APF_SOURCE_CAPACITY) r->over_capacity += 1u;
        if (s->collision) r->collisions += 1u;
    }
}

bool robot_plant_command(robot_plant_t *r, const node_plan_cmd_t *c)
{
    if (c->dim != r->world->dim) return false;
    if (c->status == NODE_PLAN_CMD_MOVING) {
        for (int i = 0; i < r->world->dim; i++)
            if (!isfinite(c->next[i])) return false;
        robot_plant_move_to(r, c->next);
        r->moves += 1u;
    }
    r->j = c->j; /* any other status: hold the position */
    return true;
}

bool robot_plant_config_text(const robot_plant_t *r, const char *experiment_id, char *buf, size_t n)
{
    int w = plant_server_points_text(buf, n, "navctl.plan/1", r->world->dim, r->start, r->goal);
    if (w >= 0) w += snprintf(buf + w, n - (size_t)w, ";experiment=%s", experiment_id);
    return w >= 0 && (size_t)w < n;
}

/* ------------------------------------------------------------------ as a server physics */
static bool phys_reset(void *phys, plant_server_t *srv, uint32_t seq, uint32_t iteration, node_msg_t *out)
{
    robot_plant_t *r = phys;
    (void)iteration;
    robot_plant_reset(r);
    plant_server_tick(srv);
    robot_plant_state(r, seq, srv->t_us, r->j, &srv->plan_state);
    out->kind = NODE_MSG_PLAN_STATE;
    out->u.plan_state = &srv->plan_state;
    return true;
}

static bool phys_answer(void *phys, plant_server_t *srv, const node_msg_t *in, node_msg_t *out)
{
    robot_plant_t *r = phys;
    if (in->kind != NODE_MSG_PLAN_CMD || !robot_plant_command(r, &in->u.plan_cmd)) return false;
    plant_server_tick(srv);
    robot_plant_state(r, in->u.plan_cmd.seq, srv->t_us, r->j, &srv->plan_state);
    out->kind = NODE_MSG_PLAN_STATE;
    out->u.plan_state = &srv->plan_state;
    return true;
}

static void phys_ack_info(const void *phys, uint32_t *iteration, uint32_t *K)
{
    const robot_plant_t *r = phys;
    *iteration = 1u;
    *K = (uint32_t)r->world->dim;
}

const plant_physics_t robot_plant_physics = { phys_reset, phys_answer, phys_ack_info, true };
