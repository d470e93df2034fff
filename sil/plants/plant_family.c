/* plant_family.c - the C plants' MFAC family options (see plant_family.h). */
#include "plant_family.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

bool plant_family_parse_plant(const char *v, bool *mimo2, mimo2_plant_t *mp, tracking_plant_t *tp)
{
    *mimo2 = strcmp(v, "mimo2") == 0 || strcmp(v, "mimo2-book") == 0;
    if (*mimo2) return mimo2_plant_parse_variant(mp, strcmp(v, "mimo2") == 0 ? "adapted" : "book");
    return tracking_plant_parse_model(tp, v);
}

int plant_family_opt(plant_family_t *pf, const char *a, const char *v)
{
    static const char *const ints[4] = { "--L", "--Ly", "--Lu", "--m" };
    unsigned *const idst[4] = { &pf->fam.L, &pf->fam.Ly, &pf->fam.Lu, &pf->fam.m };
    for (int j = 0; j < 4; ++j) {
        if (strcmp(a, ints[j]) != 0) continue;
        char *end = NULL;
        errno = 0;
        const long l = strtol(v, &end, 10);
        if (v[0] == '\0' || *end != '\0' || errno != 0 || l < 0 || l > 1000000L) return -1;
        *idst[j] = (unsigned)l;
        pf->given[j] = true;
        return 1;
    }
    if (strcmp(a, "--rho-vec") == 0)
        return navctl_track_family_parse_list(v, pf->fam.rho_vec, &pf->fam.rho_vec_n) ? 1 : -1;
    if (strcmp(a, "--phi-init") == 0)
        return navctl_track_family_parse_list(v, pf->fam.phi_init, &pf->fam.phi_init_n) ? 1 : -1;
    if (strcmp(a, "--Phi1") == 0)
        return navctl_track_family_parse_list(v, pf->fam.Phi1, &pf->fam.Phi1_n) ? 1 : -1;
    if (strcmp(a, "--phi-max") == 0 || strcmp(a, "--q") == 0) {
        char *end = NULL;
        const double d = strtod(v, &end);
        if (end == v || *end != '\0' || !isfinite(d)) return -1;
        if (a[2] == 'q') {
            pf->fam.q = d;
            pf->q_given = true;
        } else {
            pf->fam.phi_max = d;
            pf->fam.phi_max_set = 1;
        }
        return 1;
    }
    if (strcmp(a, "--form") == 0) {
        if (strcmp(v, "cfdl") == 0) pf->fam.form = NULL;
        else if (strcmp(v, "pfdl") == 0 || strcmp(v, "ffdl") == 0 || strcmp(v, "mimo") == 0) pf->fam.form = v;
        else return -1;
        return 1;
    }
    return 0;
}

int plant_family_text(const plant_family_t *pf, bool mimo2, const char *prog, char *text,
                      size_t n, int w)
{
    const navctl_track_family_t *f = &pf->fam;
    const char *form = f->form != NULL ? f->form : "cfdl";
    const bool pfdl = strcmp(form, "pfdl") == 0, ffdl = strcmp(form, "ffdl") == 0;
    const bool mimo = strcmp(form, "mimo") == 0;
    const char *unused = NULL;
    if (pf->given[0] && !pfdl) unused = "L";
    else if ((pf->given[1] || pf->given[2]) && !ffdl) unused = pf->given[1] ? "Ly" : "Lu";
    else if (pf->given[3] && !mimo) unused = "m";
    else if ((f->rho_vec_n || f->phi_init_n) && !pfdl && !ffdl) unused = f->rho_vec_n ? "rho_vec" : "phi_init";
    else if ((f->Phi1_n || f->phi_max_set) && !mimo) unused = f->Phi1_n ? "Phi1" : "phi_max";
    if (unused != NULL) {
        fprintf(stderr, "%s: invalid parameter %s: not used by --form %s (SPEC 6.7)\n", prog, unused, form);
        return -2;
    }
    const unsigned m = (mimo && pf->given[3]) ? f->m : 1u;
    if (m > 2u || mimo2 != (m == 2u)) {
        fprintf(stderr, "%s: invalid parameter plant: %s\n", prog, m > 2u ? "no benchmark plant for m > 2"
                : (mimo2 ? "mimo2 needs --form mimo --m 2" : "the tracker plant is SISO (m = 1)"));
        return -2;
    }
    if (f->form == NULL && !pf->q_given) return w; /* cfdl: section 1's text */
    navctl_track_family_t t = *f;
    t.form = f->form != NULL ? f->form : "pfdl"; /* cfdl with --q runs pfdl L = 1 */
    if (!pf->given[0]) t.L = 1u;
    if (!pf->given[1]) t.Ly = 0u;
    if (!pf->given[2]) t.Lu = 1u;
    t.m = m;
    return navctl_track_family_text(text, n, w, &t);
}
