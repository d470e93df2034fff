/*
 * family_cli.h - navctl-node's options of the MFAC family (SPEC 6; the same as navctl-track's:
 * --form cfdl|pfdl|ffdl|mimo --L --Ly --Lu --m --rho-vec --phi-init --Phi1 --phi-max --q), the
 * family configuration they give and its part of the hashed configuration text
 * (msgs/navctl/track_family_text.h).
 */
#ifndef NAVCTL_FAMILY_CLI_H
#define NAVCTL_FAMILY_CLI_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

#include "mfac.h"
#include "mfacf.h"
#include "track_family_text.h"

#define FAMILY_CLI_CFDL (-1) /* --form cfdl: section 1 (firmware/core/mfac) */

typedef struct {
    int form;                 /* FAMILY_CLI_CFDL or an mfacf_form_t */
    long L, Ly, Lu, m;
    bool L_g, Ly_g, Lu_g, m_g, phi_max_g, q_g;  /* given */
    navctl_track_family_t v;  /* the vectors, phi_max and q as given */
} family_cli_t;

/* Defaults: cfdl, nothing given. */
void family_cli_init(family_cli_t *f);

/* One of the family's options at argv[*i]: 0 none, 1 taken, -1 missing or invalid (reported). */
int family_cli_opt(int argc, char **argv, int *i, family_cli_t *f);

/* True when the family runs: a form other than cfdl, or --q (cfdl with --q runs pfdl L = 1). */
bool family_cli_active(const family_cli_t *f);

/* The family configuration of f with section 1's parameters of t (law, gains, K): 0, or 2
 * with the reason on stderr naming the parameter as SPEC 6.7 spells it (an option of another
 * form, a rejected value). */
int family_cli_config(const family_cli_t *f, const mfac_config_t *t, mfacf_config_t *fc);

/* Appends the family part of the configuration text for fc (as given in f) at buf + w;
 * returns the new length or -1 when it does not fit. */
int family_cli_text(const family_cli_t *f, const mfacf_config_t *fc, char *buf, size_t n, int w);

/* The usage lines of the options. */
void family_cli_usage(FILE *out);

#endif
