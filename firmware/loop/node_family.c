/*
 * node_family.c - the MFAC family (firmware/core/mfacf, SPEC 6) as the tracking task's
 * controller (see node.h: node_configure_family). Its own object: an image that runs only
 * section 1's tracker never links it, nor mfacf.
 */
#include "node.h"

#include <stddef.h>

static navctl_status_t fam_step(void *ctl, const navctl_real_t *y, const navctl_real_t *yd_next,
                                navctl_real_t *u)
{
    return mfacf_step(ctl, y, yd_next, u);
}

static navctl_status_t fam_end(void *ctl, const navctl_real_t *y_last, navctl_real_t *mse,
                               navctl_real_t *max_abs_e, navctl_real_t *mse_ch)
{
    mfacf_t *t = ctl;
    navctl_status_t s = mfacf_end_iteration(t, y_last);
    if (s == NAVCTL_OK) { s = mfacf_last_metrics(t, mse, max_abs_e); }
    const uint32_t m = mfacf_channels(t);
    for (uint32_t i = 0u; i < m && s == NAVCTL_OK; ++i) { s = mfacf_last_channel_mse(t, i, &mse_ch[i]); }
    return s;
}

navctl_status_t node_configure_family(node_t *nd, const node_config_t *cfg,
                                      const mfacf_config_t *fam, mfacf_t *ctl)
{
    static const node_controller_ops_t ops = { fam_step, fam_end };
    if (nd == NULL || cfg == NULL || fam == NULL || ctl == NULL) { return NAVCTL_E_NULL; }
    navctl_status_t s = mfacf_validate(fam);
    if (s != NAVCTL_OK) { return s; }
    node_config_t c = *cfg; /* the family's section-1 parameters for the session and START */
    c.tracker.law = fam->law;
    c.tracker.eta = fam->eta;
    c.tracker.rho = fam->rho;
    c.tracker.lambda = fam->lambda;
    c.tracker.mu = fam->mu;
    c.tracker.alpha = fam->alpha;
    c.tracker.beta = fam->beta;
    c.tracker.phi1 = fam->phi1;
    c.tracker.eps = fam->eps;
    c.tracker.K = fam->K;
    s = node_validate(&c, NULL);
    if (s != NAVCTL_OK) { return s; }
    const uint32_t m = fam->form == MFACF_FORM_MIMO ? fam->m : 1u;
    if (m > NODE_M_MAX) { return NAVCTL_E_RANGE; }
    s = mfacf_configure(ctl, fam);
    if (s != NAVCTL_OK) { return s; }
    return node_configure_controller(nd, &c, &ops, ctl, m);
}
