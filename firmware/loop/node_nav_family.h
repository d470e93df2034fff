/*
 * node_nav_family.h - the navigation's phase-2 controller on the MFAC family (SPEC section 6,
 * firmware/core/mfacf): set node_nav_config_t.ctrl = &node_nav_family_ctrl and fill
 * node_nav_config_t.family (form, structure, vectors, q; its section-1 parameters, law and K
 * are taken from node_nav_config_t.tracker). Forms:
 *   pfdl, ffdl, mimo m = 1: one controller per axis (x, y), as section 1's two channels;
 *   mimo m = 2: one 2 x 2 controller for both axes (channel 1 = x, channel 2 = y): inputs
 *   u_x, u_y, outputs the x, y tracking errors, coupled through Phi and the denominators.
 * The actuator limit u_max is applied per axis right after each step (mfacf_saturate, no
 * windup), as section 1's channels do with mfac_saturate. The per-axis lap metrics are SPEC
 * 6.10's per-channel MSE and max |e|. Pure: no I/O, no heap, no writable globals.
 */
#ifndef NAVCTL_NODE_NAV_FAMILY_H
#define NAVCTL_NODE_NAV_FAMILY_H

#include "node_nav.h"

/* The family's controller (a constant table of functions). Validation names the parameter
 * as SPEC 6.7 spells it; mimo takes m = 1 or 2 only (navigation has two axes: "m"). */
extern const node_nav_ctrl_ops_t node_nav_family_ctrl;

/* The family configuration the controller runs for cfg (cfg->family with the section-1
 * parameters, law, K and u_lim of cfg->tracker). */
mfacf_config_t node_nav_family_config(const node_nav_config_t *cfg);

/* Controllers the family configuration of cfg runs: 1 for mimo m = 2, else 2 (one per axis). */
uint32_t node_nav_family_controllers(const node_nav_config_t *cfg);

#endif /* NAVCTL_NODE_NAV_FAMILY_H */
