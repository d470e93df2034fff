/* plan_run.c - the plan loop of navctl-plan and navctl.Planner.plan (see plan_run.h). */
#include "plan_run.h"

#include <stdlib.h>
#include <string.h>

#include "geometry.h"

static bool path_push(plan_result_t *r, const navctl_real_t *x, int dim)
{
    if (r->n == r->cap) {
        size_t nc = r->cap ? r->cap * 2 : 1024;
        navctl_real_t *np = realloc(r->pts, nc * 3 * sizeof *np);
        if (np == NULL) return false;
        r->pts = np;
        r->cap = nc;
    }
    for (int i = 0; i < 3; i++) r->pts[r->n * 3 + (size_t)i] = (i < dim) ? x[i] : 0;
    r->n++;
    return true;
}

static bool vt_push(plan_result_t *r, long j)
{
    if (r->nvt == r->vtcap) {
        size_t nc = r->vtcap ? r->vtcap * 2 : 64;
        long *nv = realloc(r->vt, nc * sizeof *nv);
        if (nv == NULL) return false;
        r->vt = nv;
        r->vtcap = nc;
    }
    r->vt[r->nvt++] = j;
    return true;
}

static bool fail(plan_result_t *r, plan_run_failure_t f)
{
    r->failure = f;
    return false;
}

static bool plan_loop(const scenario_t *s, plan_result_t *r, apf_t *planner, pm_t *pm,
                      navctl_real_t (*buf)[3])
{
    navctl_real_t X[3] = {s->start[0], s->start[1], s->dim == 3 ? s->start[2] : 0};
    if (!path_push(r, X, s->dim) || pm_add_point(pm, X, geom_clearance(s, X)) != NAVCTL_OK)
        return fail(r, PLAN_RUN_E_MEMORY);
    apf_step_out_t o;
    for (;;) {
        size_t n = geom_sense(s, X, buf);
        navctl_status_t st = apf_step(planner, X, (const navctl_real_t (*)[3])buf, n, &o);
        if (st != NAVCTL_OK) {
            r->err = st;
            r->err_j = planner->j + 1;
            r->err_nsrc = n;
            return fail(r, PLAN_RUN_E_PLANNER);
        }
        if (o.vt_created) {
            if (!vt_push(r, o.j)) return fail(r, PLAN_RUN_E_MEMORY);
            pm_add_vt(pm, o.j);
        }
        if (o.status != APF_MOVING) break;
        for (int i = 0; i < 3; i++) X[i] = o.next[i];
        if (!path_push(r, X, s->dim) || pm_add_point(pm, X, geom_clearance(s, X)) != NAVCTL_OK)
            return fail(r, PLAN_RUN_E_POINT);
    }
    if (o.status == APF_REACHED) {
        if (!path_push(r, s->goal, s->dim) ||
            pm_add_point(pm, s->goal, geom_clearance(s, s->goal)) != NAVCTL_OK)
            return fail(r, PLAN_RUN_E_MEMORY);
    }
    pm_set_iterations(pm, o.j);
    pm_result(pm, &r->metrics);
    r->status = o.status;
    return true;
}

bool plan_run(const scenario_t *s, plan_result_t *r)
{
    memset(r, 0, sizeof *r);
    apf_t planner;
    pm_t pm;
    const size_t nsrc_cap = s->n_points + s->n_cyls;
    navctl_real_t (*buf)[3] = malloc((nsrc_cap ? nsrc_cap : 1) * sizeof *buf);
    navctl_status_t st = apf_configure(&planner, &s->planner);
    if (st == NAVCTL_OK) st = apf_set_task(&planner, s->start, s->goal);
    if (st == NAVCTL_OK) {
        pm_config_t pc;
        pm_config_default(&pc);
        pc.dim = s->dim;
        pc.turn_deg = s->planner.turn_deg;
        st = pm_configure(&pm, &pc);
    }
    bool ok;
    if (buf == NULL) {
        ok = fail(r, PLAN_RUN_E_MEMORY);
    } else if (st != NAVCTL_OK) {
        r->err = st;
        ok = fail(r, PLAN_RUN_E_CONFIG);
    } else {
        ok = plan_loop(s, r, &planner, &pm, buf);
    }
    free(buf);
    return ok;
}

void plan_result_free(plan_result_t *r)
{
    if (r == NULL) return;
    free(r->pts);
    free(r->vt);
    memset(r, 0, sizeof *r);
}
