/* mecanum_plant.c - the mecanum plant's physics (see mecanum_plant.h; sil/plants/mecanum.py). */
#include "mecanum_plant.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "geometry.h"

void mecanum_params_default(mecanum_params_t *p)
{
    p->T_s = 0.2;
    p->n_sub = 20;
    p->m0_kg = 20.0;
    p->dm_kg = 10.0;
    p->payload_lap = 11;
    p->kp = 4.0;
    p->kd = 3.0;
    p->d0 = 0.05;
    p->a_max = 1.5;
    p->G_N = 40.0;
    p->c_xy = 0.08;
    p->c_yx = -0.05;
    p->b_Ns_m = 40.0;
    p->Fc_N = 4.0;
}

bool mecanum_params_set(mecanum_params_t *p, const char *assignment, char *err, size_t errlen)
{
    const char *eq = strchr(assignment, '=');
    if (eq == NULL) {
        snprintf(err, errlen, "--param wants NAME=VALUE, not '%s'", assignment);
        return false;
    }
    char name[32];
    const size_t nl = (size_t)(eq - assignment);
    if (nl >= sizeof name) {
        snprintf(err, errlen, "plant.%.*s: unknown plant parameter", (int)nl, assignment);
        return false;
    }
    memcpy(name, assignment, nl);
    name[nl] = '\0';
    const char *v = eq + 1;
    if (strcmp(name, "n_sub") == 0 || strcmp(name, "payload_lap") == 0) {
        char *end = NULL;
        errno = 0;
        const long l = strtol(v, &end, 10);
        if (v[0] == '\0' || *end != '\0' || errno != 0) {
            snprintf(err, errlen, "plant.%s: invalid integer '%s'", name, v);
            return false;
        }
        if (name[0] == 'n') p->n_sub = l;
        else p->payload_lap = l;
        return true;
    }
    struct { const char *k; double *dst; } keys[] = {
        {"T", &p->T_s}, {"m0", &p->m0_kg}, {"dm", &p->dm_kg}, {"kp", &p->kp}, {"kd", &p->kd},
        {"d0", &p->d0}, {"a_max", &p->a_max}, {"G", &p->G_N}, {"c_xy", &p->c_xy},
        {"c_yx", &p->c_yx}, {"b", &p->b_Ns_m}, {"Fc", &p->Fc_N},
    };
    for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++) {
        if (strcmp(name, keys[i].k) != 0) continue;
        char *end = NULL;
        const double d = strtod(v, &end);
        if (v[0] == '\0' || *end != '\0') {
            snprintf(err, errlen, "plant.%s: invalid number '%s'", name, v);
            return false;
        }
        *keys[i].dst = d;
        return true;
    }
    snprintf(err, errlen, "plant.%s: unknown plant parameter", name);
    return false;
}

bool mecanum_params_check(const mecanum_params_t *p, char *err, size_t errlen)
{
    struct { const char *k; double v; int rule; } c[] = { /* rule 0: > 0, 1: >= 0, 2: finite */
        {"T", p->T_s, 0}, {"m0", p->m0_kg, 0}, {"G", p->G_N, 0}, {"kp", p->kp, 0},
        {"dm", p->dm_kg, 1}, {"kd", p->kd, 1}, {"d0", p->d0, 1}, {"a_max", p->a_max, 1},
        {"b", p->b_Ns_m, 1}, {"Fc", p->Fc_N, 1}, {"c_xy", p->c_xy, 2}, {"c_yx", p->c_yx, 2},
    };
    static const char *reason[] = {"must be a finite number > 0", "must be a finite number >= 0",
                                   "must be finite"};
    for (size_t i = 0; i < sizeof c / sizeof c[0]; i++) {
        const bool ok = isfinite(c[i].v) && (c[i].rule == 2 || (c[i].rule == 0 ? c[i].v > 0 : c[i].v >= 0));
        if (!ok) {
            snprintf(err, errlen, "plant.%s: %s", c[i].k, reason[c[i].rule]);
            return false;
        }
    }
    if (p->n_sub < 1 || p->payload_lap < 1) {
        snprintf(err, errlen, "plant.n_sub and plant.payload_lap must be >= 1");
        return false;
    }
    if (!(p->m0_kg + p->dm_kg > 0)) {
        snprintf(err, errlen, "plant.dm: the mass must stay > 0");
        return false;
    }
    return true;
}

void mecanum_plant_init(mecanum_plant_t *m, const scenario_t *world, const mecanum_params_t *p,
                        navctl_real_t radius_m)
{
    memset(m, 0, sizeof *m);
    m->p = *p;
    m->world = world;
    robot_plant_init(&m->probe, world, radius_m);
    m->probe.count = false;
    m->start[0] = (double)world->start[0];
    m->start[1] = (double)world->start[1];
    mecanum_plant_reset(m, 1u);
}

void mecanum_plant_reset(mecanum_plant_t *m, uint32_t lap)
{
    m->lap = lap;
    m->x[0] = m->start[0];
    m->x[1] = m->start[1];
    m->v[0] = m->v[1] = 0.0;
}

static double actuator(const mecanum_params_t *p, double e)
{
    double a;
    if (e > p->d0) a = e - p->d0;
    else if (e < -p->d0) a = e + p->d0;
    else a = 0.0;
    return a > p->a_max ? p->a_max : (a < -p->a_max ? -p->a_max : a);
}

static void sub_step(mecanum_plant_t *m, const double sp[2], double dt, double mass)
{
    const mecanum_params_t *p = &m->p;
    const double e0 = p->kp * (sp[0] - m->x[0]) - p->kd * m->v[0];
    const double e1 = p->kp * (sp[1] - m->x[1]) - p->kd * m->v[1];
    const double a0 = actuator(p, e0);
    const double a1 = actuator(p, e1);
    const double f[2] = {p->G_N * (a0 + p->c_xy * a1), p->G_N * (p->c_yx * a0 + a1)};
    const double fc = p->Fc_N, b = p->b_Ns_m;
    for (int i = 0; i < 2; i++) {
        const double v = m->v[i];
        double nv;
        if (v == 0.0) {
            if (fabs(f[i]) <= fc) nv = 0.0;
            else nv = v + (dt / mass) * (f[i] - fc * (f[i] > 0 ? 1.0 : -1.0));
        } else {
            const double sg = v > 0 ? 1.0 : -1.0;
            nv = v + (dt / mass) * (f[i] - b * v - fc * sg);
            if (nv * sg < 0 && fabs(f[i]) <= fc) nv = 0.0;
        }
        m->v[i] = nv;
        m->x[i] = m->x[i] + dt * nv;
    }
}

void mecanum_plant_step(mecanum_plant_t *m, const double setpoint[2])
{
    const long n = m->p.n_sub;
    const double dt = m->p.T_s / (double)n;
    const double mass = (long)m->lap >= m->p.payload_lap ? m->p.m0_kg + m->p.dm_kg : m->p.m0_kg;
    for (long i = 0; i < n; i++) sub_step(m, setpoint, dt, mass);
}

int64_t mecanum_plant_step_us(const mecanum_params_t *p)
{
    return (int64_t)nearbyint(p->T_s * 1e6);
}

bool mecanum_plant_config_text(const mecanum_plant_t *m, long K, long laps, const char *experiment_id,
                               char *buf, size_t n)
{
    const navctl_real_t *s = m->world->start, *g = m->world->goal;
    int w = plant_server_points_text(buf, n, "navctl.nav/1", 2, s, g);
    if (w >= 0) w += snprintf(buf + w, n - (size_t)w, ";K=%ld;laps=%ld;experiment=%s", K, laps, experiment_id);
    return w >= 0 && (size_t)w < n;
}

/* ------------------------------------------------------------------ as a server physics */
static void nav_state(mecanum_plant_t *m, uint32_t seq, int64_t t_us, uint32_t lap, uint32_t k, node_msg_t *out)
{
    const navctl_real_t X[3] = {(navctl_real_t)m->x[0], (navctl_real_t)m->x[1], NV_R(0.0)};
    const navctl_real_t c = geom_clearance(m->world, X);
    if (c < NV_R(0.0)) m->collisions += 1u;
    memset(out, 0, sizeof *out);
    out->kind = NODE_MSG_NAV_STATE;
    out->u.nav_state.seq = seq;
    out->u.nav_state.t_us = t_us;
    out->u.nav_state.lap = lap;
    out->u.nav_state.k = k;
    out->u.nav_state.position[0] = (navctl_real_t)m->x[0];
    out->u.nav_state.position[1] = (navctl_real_t)m->x[1];
    out->u.nav_state.clearance = c;
    out->u.nav_state.collision = c < NV_R(0.0);
}

static void plan_state(mecanum_plant_t *m, plant_server_t *srv, uint32_t seq, node_msg_t *out)
{
    robot_plant_state(&m->probe, seq, srv->t_us, m->probe.j, &srv->plan_state);
    out->kind = NODE_MSG_PLAN_STATE;
    out->u.plan_state = &srv->plan_state;
}

static bool phys_reset(void *phys, plant_server_t *srv, uint32_t seq, uint32_t iteration, node_msg_t *out)
{
    mecanum_plant_t *m = phys;
    if (!m->track) { /* a sensing query from the start; the clock does not advance in phase 1 */
        robot_plant_reset(&m->probe);
        plan_state(m, srv, seq, out);
        return true;
    }
    mecanum_plant_reset(m, iteration);
    m->laps += 1u;
    plant_server_tick(srv);
    nav_state(m, seq, srv->t_us, iteration, 1u, out);
    return true;
}

static bool answer_plan(mecanum_plant_t *m, plant_server_t *srv, const node_plan_cmd_t *c, node_msg_t *out)
{
    if (m->track) return false;
    const uint32_t moves = m->probe.moves;
    if (!robot_plant_command(&m->probe, c)) return false; /* the robot itself does not move */
    m->queries += m->probe.moves - moves;
    if (c->status == NODE_PLAN_CMD_REACHED) m->track = true;
    plan_state(m, srv, c->seq, out);
    return true;
}

static bool answer_nav(mecanum_plant_t *m, plant_server_t *srv, const node_nav_cmd_t *c, node_msg_t *out)
{
    if (!m->track || c->k < 1u) return false;
    uint32_t k;
    if (c->status == NODE_NAV_CMD_OK) {
        const double sp[2] = {(double)c->setpoint[0], (double)c->setpoint[1]};
        if (!isfinite(sp[0]) || !isfinite(sp[1])) return false;
        mecanum_plant_step(m, sp);
        m->steps += 1u;
        k = c->k + 1u;
    } else {
        m->v[0] = m->v[1] = 0.0; /* a safe command brakes: stop and hold */
        m->safe_commands += 1u;
        k = c->k;
    }
    plant_server_tick(srv);
    nav_state(m, c->seq, srv->t_us, c->lap, k, out);
    return true;
}

static bool phys_answer(void *phys, plant_server_t *srv, const node_msg_t *in, node_msg_t *out)
{
    mecanum_plant_t *m = phys;
    if (in->kind == NODE_MSG_PLAN_CMD) return answer_plan(m, srv, &in->u.plan_cmd, out);
    if (in->kind == NODE_MSG_NAV_CMD) return answer_nav(m, srv, &in->u.nav_cmd, out);
    return false;
}

static void phys_ack_info(const void *phys, uint32_t *iteration, uint32_t *K)
{
    (void)phys;
    *iteration = 0u;
    *K = 0u;
}

const plant_physics_t mecanum_plant_physics = { phys_reset, phys_answer, phys_ack_info, false };
