/* plan_run.c - the plan loop of navctl-plan and navctl.Planner.plan (see plan_run.h). */
#include "plan_run.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "geometry.h"
#include "plant_rng.h"

/* The realism draws of one plan (plan_run.h): the streams and whether each option is on. */
typedef struct {
    plan_realism_t o;
    plant_rng_t r_noise, r_dist, r_y0;
} realism_t;

/* v[i] + sigma * g for the dim (<= 3) axes of v[3] (sigma 0: no draw, v unchanged). */
static void perturb(navctl_real_t v[3], int dim, double sigma, plant_rng_t *r)
{
    if (!(sigma > 0.0)) return;
    for (int i = 0; i < dim && i < 3; i++) v[i] = (navctl_real_t)((double)v[i] + sigma * plant_rng_gauss(r));
}

/* The measured position Xm of the true X. */
static void measure(realism_t *rl, const navctl_real_t X[3], navctl_real_t Xm[3], int dim)
{
    for (int i = 0; i < 3; i++) Xm[i] = X[i];
    perturb(Xm, dim, rl->o.noise_sigma, &rl->r_noise);
}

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
                      navctl_real_t (*buf)[3], realism_t *rl)
{
    navctl_real_t X[3] = {s->start[0], s->start[1], s->dim == 3 ? s->start[2] : 0};
    navctl_real_t Xm[3]; /* the measured position: what the planner is given */
    perturb(X, s->dim, rl->o.y0_sigma, &rl->r_y0);
    measure(rl, X, Xm, s->dim);
    if (!path_push(r, Xm, s->dim) || pm_add_point(pm, Xm, geom_clearance(s, X)) != NAVCTL_OK)
        return fail(r, PLAN_RUN_E_MEMORY);
    apf_step_out_t o;
    for (;;) {
        size_t n = geom_sense(s, X, buf);
        navctl_status_t st = apf_step(planner, Xm, (const navctl_real_t (*)[3])buf, n, &o);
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
        perturb(X, s->dim, rl->o.disturbance_sigma, &rl->r_dist);
        measure(rl, X, Xm, s->dim);
        if (!path_push(r, Xm, s->dim) || pm_add_point(pm, Xm, geom_clearance(s, X)) != NAVCTL_OK)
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

bool plan_realism_valid(const plan_realism_t *rl)
{
    const double v[3] = { rl->noise_sigma, rl->disturbance_sigma, rl->y0_sigma };
    for (int i = 0; i < 3; i++) {
        if (!isfinite(v[i]) || v[i] < 0.0) return false;
    }
    return true;
}

bool plan_run(const scenario_t *s, plan_result_t *r)
{
    return plan_run_realism(s, NULL, r);
}

bool plan_run_realism(const scenario_t *s, const plan_realism_t *rlo, plan_result_t *r)
{
    memset(r, 0, sizeof *r);
    static const plan_realism_t off = PLAN_REALISM_OFF;
    realism_t rl;
    rl.o = rlo != NULL ? *rlo : off;
    plant_rng_seed(&rl.r_noise, rl.o.seed, PLANT_RNG_NOISE);
    plant_rng_seed(&rl.r_dist, rl.o.seed, PLANT_RNG_DISTURBANCE);
    plant_rng_seed(&rl.r_y0, rl.o.seed, PLANT_RNG_Y0);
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
        ok = plan_loop(s, r, &planner, &pm, buf, &rl);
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
