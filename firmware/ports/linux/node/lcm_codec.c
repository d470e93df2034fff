/* lcm_codec.c - the node's LCM wire format (see lcm_codec.h). */
#include "lcm_codec.h"

#include <limits.h>
#include <stddef.h>
#include <string.h>

#include "channels.h"
#include "navctl_nav_command_t.h"
#include "navctl_nav_lap_t.h"
#include "navctl_nav_state_t.h"
#include "navctl_node_status_t.h"
#include "navctl_planner_command_t.h"
#include "navctl_planner_result_t.h"
#include "navctl_run_control_t.h"
#include "navctl_tracker_command_m_t.h"
#include "navctl_tracker_command_t.h"
#include "navctl_tracker_state_m_t.h"
#include "navctl_tracker_state_t.h"

/* ---------------------------------------------------------------- decoders */

/* A run_control_t of exactly size bytes into *out; false if malformed. */
static bool decode_run(const void *data, uint32_t size, node_run_msg_t *out)
{
    navctl_run_control_t r;
    const int n = navctl_run_control_t_decode(data, 0, (int)size, &r);
    if (!(n >= 0 && (uint32_t)n == size && r.kind >= NODE_RUN_START && r.kind <= NODE_RUN_STOP))
        return false;
    out->seq = (uint32_t)r.seq;
    out->t_us = r.t_us;
    out->kind = (node_run_kind_t)r.kind;
    out->config_hash = (uint64_t)r.config_hash;
    out->iteration = (uint32_t)r.iteration;
    out->K = (uint32_t)r.K;
    out->code = r.code;
    out->mse = (navctl_real_t)r.mse;
    out->max_abs_e = (navctl_real_t)r.max_abs_e;
    return true;
}

static bool decode_track_state(const void *data, uint32_t size, node_track_state_t *d)
{
    navctl_tracker_state_t s;
    const int n = navctl_tracker_state_t_decode(data, 0, (int)size, &s);
    if (!(n >= 0 && (uint32_t)n == size && s.iteration >= 0 && s.k >= 0)) return false;
    d->seq = (uint32_t)s.seq;
    d->t_us = s.t_us;
    d->iteration = (uint32_t)s.iteration;
    d->k = (uint32_t)s.k;
    d->y = (navctl_real_t)s.y;
    d->yd = (navctl_real_t)s.yd;
    return true;
}

/* A tracker_state_m_t of exactly size bytes with 2 <= m <= NODE_M_MAX into *d; false if not. */
static bool decode_track_state_m(const void *data, uint32_t size, node_track_state_m_t *d)
{
    navctl_tracker_state_m_t s;
    const int n = navctl_tracker_state_m_t_decode(data, 0, (int)size, &s);
    if (!(n >= 0 && (uint32_t)n == size && s.iteration >= 0 && s.k >= 0 && s.m >= 2 &&
          s.m <= (int8_t)NODE_M_MAX))
        return false;
    d->seq = (uint32_t)s.seq;
    d->t_us = s.t_us;
    d->iteration = (uint32_t)s.iteration;
    d->k = (uint32_t)s.k;
    d->m = (uint32_t)s.m;
    for (uint32_t i = 0u; i < NODE_M_MAX; i++) {
        d->y[i] = (navctl_real_t)s.y[i];
        d->yd[i] = (navctl_real_t)s.yd[i];
    }
    return true;
}

/* A planner_state_t of exactly size bytes into *d; false if malformed. */
static bool decode_plan_state(const void *data, uint32_t size, node_plan_state_t *d,
                              navctl_planner_state_t *s)
{
    const int n = navctl_planner_state_t_decode(data, 0, (int)size, s);
    if (!(n >= 0 && (uint32_t)n == size && s->j >= 0 && s->n_sources >= 0 &&
          (s->dim == 2 || s->dim == 3) && (s->collision == 0 || s->collision == 1)))
        return false;
    d->seq = (uint32_t)s->seq;
    d->t_us = s->t_us;
    d->j = (uint32_t)s->j;
    d->dim = s->dim;
    for (int i = 0; i < 3; i++) d->position[i] = (navctl_real_t)s->position[i];
    d->clearance = (navctl_real_t)s->clearance;
    d->goal_clearance = (navctl_real_t)s->goal_clearance;
    d->collision = s->collision != 0;
    d->n_sources = (uint32_t)s->n_sources;
    const uint32_t rows = d->n_sources < APF_SOURCE_CAPACITY ? d->n_sources : APF_SOURCE_CAPACITY;
    for (uint32_t k = 0u; k < rows; k++) {
        for (int i = 0; i < 3; i++) d->sources[k][i] = (navctl_real_t)s->sources[k][i];
    }
    return true;
}

static bool decode_nav_state(const void *data, uint32_t size, node_nav_state_t *d)
{
    navctl_nav_state_t s;
    const int n = navctl_nav_state_t_decode(data, 0, (int)size, &s);
    if (!(n >= 0 && (uint32_t)n == size && s.lap >= 0 && s.k >= 0 &&
          (s.collision == 0 || s.collision == 1)))
        return false;
    d->seq = (uint32_t)s.seq;
    d->t_us = s.t_us;
    d->lap = (uint32_t)s.lap;
    d->k = (uint32_t)s.k;
    d->position[0] = (navctl_real_t)s.position[0];
    d->position[1] = (navctl_real_t)s.position[1];
    d->clearance = (navctl_real_t)s.clearance;
    d->collision = s.collision != 0;
    return true;
}

bool lcm_codec_is_input(const char *channel)
{
    return strcmp(channel, NAVCTL_CH_RUN_PLANT) == 0 || strcmp(channel, NAVCTL_CH_TRACK_STATE) == 0 ||
           strcmp(channel, NAVCTL_CH_TRACK_STATE_M) == 0 ||
           strcmp(channel, NAVCTL_CH_PLAN_STATE) == 0 || strcmp(channel, NAVCTL_CH_NAV_STATE) == 0;
}

void lcm_codec_decode(const char *channel, const void *data, uint32_t size, node_msg_t *m,
                      node_plan_state_t *state, lcm_codec_scratch_t *scratch)
{
    m->kind = NODE_MSG_MALFORMED;
    if (strcmp(channel, NAVCTL_CH_RUN_PLANT) == 0) {
        if (decode_run(data, size, &m->u.run)) m->kind = NODE_MSG_RUN;
    } else if (strcmp(channel, NAVCTL_CH_TRACK_STATE) == 0) {
        if (decode_track_state(data, size, &m->u.state)) m->kind = NODE_MSG_TRACK_STATE;
    } else if (strcmp(channel, NAVCTL_CH_TRACK_STATE_M) == 0) {
        if (decode_track_state_m(data, size, &m->u.state_m)) m->kind = NODE_MSG_TRACK_STATE_M;
    } else if (strcmp(channel, NAVCTL_CH_PLAN_STATE) == 0) {
        if (state != NULL && decode_plan_state(data, size, state, &scratch->plan_state)) {
            m->kind = NODE_MSG_PLAN_STATE;
            m->u.plan_state = state;
        }
    } else if (strcmp(channel, NAVCTL_CH_NAV_STATE) == 0) {
        if (decode_nav_state(data, size, &m->u.nav_state)) m->kind = NODE_MSG_NAV_STATE;
    }
}

/* ---------------------------------------------------------------- encoders */

static int32_t clamp_i32(long v)
{
    return v > INT32_MAX ? INT32_MAX : (v < INT32_MIN ? INT32_MIN : (int32_t)v);
}

static int encode_run(const node_run_msg_t *m, uint8_t *buf, int cap)
{
    navctl_run_control_t r;
    r.seq = (int32_t)m->seq;
    r.t_us = m->t_us;
    r.kind = (int8_t)m->kind;
    r.config_hash = (int64_t)m->config_hash;
    r.iteration = (int32_t)m->iteration;
    r.K = (int32_t)m->K;
    r.code = m->code;
    r.mse = (double)m->mse;
    r.max_abs_e = (double)m->max_abs_e;
    return navctl_run_control_t_encode(buf, 0, cap, &r);
}

static int encode_track_cmd(const node_track_cmd_t *m, uint8_t *buf, int cap)
{
    navctl_tracker_command_t c;
    c.seq = (int32_t)m->seq;
    c.t_us = m->t_us;
    c.iteration = (int32_t)m->iteration;
    c.k = (int32_t)m->k;
    c.u = (double)m->u;
    c.status = (int8_t)m->status;
    return navctl_tracker_command_t_encode(buf, 0, cap, &c);
}

static int encode_track_cmd_m(const node_track_cmd_m_t *m, uint8_t *buf, int cap)
{
    navctl_tracker_command_m_t c;
    c.seq = (int32_t)m->seq;
    c.t_us = m->t_us;
    c.iteration = (int32_t)m->iteration;
    c.k = (int32_t)m->k;
    c.m = (int8_t)m->m;
    for (uint32_t i = 0u; i < NODE_M_MAX; i++) c.u[i] = (double)m->u[i];
    c.status = (int8_t)m->status;
    return navctl_tracker_command_m_t_encode(buf, 0, cap, &c);
}

static int encode_status(const node_status_msg_t *s, uint8_t *buf, int cap)
{
    navctl_node_status_t st;
    st.seq = (int32_t)s->seq;
    st.t_us = s->t_us;
    st.state = (int8_t)s->phase;
    st.iteration = (int32_t)s->iteration;
    st.k = (int32_t)s->k;
    st.exit_code = s->exit_code;
    st.rx = (int32_t)s->counters.rx;
    st.tx = (int32_t)s->counters.tx;
    st.resends = (int32_t)s->counters.resends;
    st.duplicates = (int32_t)s->counters.duplicates;
    st.stale = (int32_t)s->counters.stale;
    st.unexpected = (int32_t)s->counters.unexpected;
    st.malformed = (int32_t)s->counters.malformed;
    st.timeouts = (int32_t)s->counters.timeouts;
    return navctl_node_status_t_encode(buf, 0, cap, &st);
}

static int encode_plan_cmd(const node_plan_cmd_t *c, uint8_t *buf, int cap)
{
    navctl_planner_command_t o;
    o.seq = (int32_t)c->seq;
    o.t_us = c->t_us;
    o.j = (int32_t)c->j;
    o.dim = (int8_t)c->dim;
    for (int i = 0; i < 3; i++) {
        o.next[i] = (double)c->next[i];
        o.vt[i] = (double)c->vt[i];
    }
    o.status = (int8_t)c->status;
    o.vt_active = c->vt_active ? 1 : 0;
    o.vt_created = c->vt_created ? 1 : 0;
    return navctl_planner_command_t_encode(buf, 0, cap, &o);
}

static int encode_result(const node_plan_result_t *r, uint8_t *buf, int cap)
{
    navctl_planner_result_t o;
    memset(&o, 0, sizeof o);
    o.seq = (int32_t)r->seq;
    o.t_us = r->t_us;
    o.exit_code = r->exit_code;
    o.status = (int8_t)(r->finished ? (int8_t)r->status : NAVCTL_PLANNER_RESULT_T_PLAN_UNFINISHED);
    o.planner_error = (int32_t)r->planner_error;
    o.iterations = clamp_i32(r->metrics.iterations);
    o.n_points = clamp_i32((long)r->metrics.n_points);
    o.length = (double)r->metrics.length;
    o.min_dist = (double)r->metrics.min_clear;
    o.turn_deg = (double)r->turn_deg;
    o.turns = clamp_i32(r->metrics.turns);
    for (int i = 0; i < 5; i++) o.turns_by_deg[i] = clamp_i32(r->metrics.turns_fixed[i]);
    o.Q = (double)r->metrics.Q;
    o.n_vt = clamp_i32(r->metrics.n_vt);
    const size_t nst = r->metrics.n_vt_stored < 256u ? r->metrics.n_vt_stored : 256u;
    o.n_vt_stored = (int32_t)nst;
    for (size_t i = 0; i < nst; i++) o.vt_steps[i] = clamp_i32(r->vt_steps[i]);
    o.collisions = (int32_t)r->collisions;
    o.first_collision_j = clamp_i32(r->first_collision_j);
    return navctl_planner_result_t_encode(buf, 0, cap, &o);
}

static int encode_nav_cmd(const node_nav_cmd_t *c, uint8_t *buf, int cap)
{
    navctl_nav_command_t o;
    o.seq = (int32_t)c->seq;
    o.t_us = c->t_us;
    o.lap = (int32_t)c->lap;
    o.k = (int32_t)c->k;
    for (int i = 0; i < 2; i++) {
        o.u[i] = (double)c->u[i];
        o.setpoint[i] = (double)c->setpoint[i];
        o.ref[i] = (double)c->ref[i];
    }
    o.status = (int8_t)c->status;
    o.saturated = (int8_t)c->saturated;
    return navctl_nav_command_t_encode(buf, 0, cap, &o);
}

static int encode_lap(const node_nav_lap_t *l, uint8_t *buf, int cap)
{
    navctl_nav_lap_t o;
    o.seq = (int32_t)l->seq;
    o.t_us = l->t_us;
    o.lap = (int32_t)l->lap;
    o.K = (int32_t)l->K;
    o.steps = (int32_t)l->steps;
    o.status = (int8_t)l->status;
    for (int i = 0; i < 2; i++) {
        o.mse[i] = (double)l->mse[i];
        o.max_abs_e[i] = (double)l->max_abs_e[i];
    }
    o.min_clearance = (double)l->min_clearance;
    o.saturated_steps = (int32_t)l->saturated_steps;
    return navctl_nav_lap_t_encode(buf, 0, cap, &o);
}

const char *lcm_codec_encode(const node_msg_t *m, uint8_t *buf, int cap, int *len)
{
    *len = -1;
    switch (m->kind) {
    case NODE_MSG_RUN:
        *len = encode_run(&m->u.run, buf, cap);
        return NAVCTL_CH_RUN_NODE;
    case NODE_MSG_TRACK_CMD:
        *len = encode_track_cmd(&m->u.cmd, buf, cap);
        return NAVCTL_CH_TRACK_CMD;
    case NODE_MSG_TRACK_CMD_M:
        *len = encode_track_cmd_m(&m->u.cmd_m, buf, cap);
        return NAVCTL_CH_TRACK_CMD_M;
    case NODE_MSG_STATUS:
        *len = encode_status(&m->u.status, buf, cap);
        return NAVCTL_CH_NODE_STATUS;
    case NODE_MSG_PLAN_CMD:
        *len = encode_plan_cmd(&m->u.plan_cmd, buf, cap);
        return NAVCTL_CH_PLAN_CMD;
    case NODE_MSG_PLAN_RESULT:
        *len = encode_result(m->u.plan_result, buf, cap);
        return NAVCTL_CH_PLAN_RESULT;
    case NODE_MSG_NAV_CMD:
        *len = encode_nav_cmd(&m->u.nav_cmd, buf, cap);
        return NAVCTL_CH_NAV_CMD;
    case NODE_MSG_NAV_LAP:
        *len = encode_lap(&m->u.nav_lap, buf, cap);
        return NAVCTL_CH_NAV_LAP;
    default:
        return NULL;
    }
}
