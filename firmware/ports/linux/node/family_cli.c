/* family_cli.c - navctl-node's MFAC family options (see family_cli.h). */
#include "family_cli.h"

#include <string.h>

#include "cli.h"

static const char *form_name(int form)
{
    switch (form) {
    case MFACF_FORM_PFDL: return "pfdl";
    case MFACF_FORM_FFDL: return "ffdl";
    case MFACF_FORM_MIMO: return "mimo";
    default: return "cfdl";
    }
}

void family_cli_init(family_cli_t *f)
{
    memset(f, 0, sizeof *f);
    f->form = FAMILY_CLI_CFDL;
    f->L = 1;
    f->Ly = 0;
    f->Lu = 1;
    f->m = 1;
}

static int bad(const char *what, const char *v)
{
    fprintf(stderr, "navctl-node: %s: %s\n(navctl-node --help lists the options)\n", what, v);
    return -1;
}

int family_cli_opt(int argc, char **argv, int *i, family_cli_t *f)
{
    const struct { const char *name; long *dst; bool *given; } ints[] = {
        { "--L", &f->L, &f->L_g }, { "--Ly", &f->Ly, &f->Ly_g }, { "--Lu", &f->Lu, &f->Lu_g },
        { "--m", &f->m, &f->m_g },
    };
    const struct { const char *name; const char *param; double *dst; unsigned *n; } lists[] = {
        { "--rho-vec", "rho_vec", f->v.rho_vec, &f->v.rho_vec_n },
        { "--phi-init", "phi_init", f->v.phi_init, &f->v.phi_init_n },
        { "--Phi1", "Phi1", f->v.Phi1, &f->v.Phi1_n },
    };
    const char *v = NULL;
    int r;
    for (size_t j = 0; j < sizeof ints / sizeof ints[0]; ++j) {
        if ((r = cli_opt(argc, argv, i, ints[j].name, &v)) == 0) continue;
        if (r < 0) return bad("missing value for", ints[j].name);
        if (!cli_parse_long(v, 0, 1000000L, ints[j].dst)) {
            fprintf(stderr, "navctl-node: invalid parameter %s (an integer; SPEC 6.7): %s\n",
                    ints[j].name + 2, v);
            return -1;
        }
        *ints[j].given = true;
        return 1;
    }
    for (size_t j = 0; j < sizeof lists / sizeof lists[0]; ++j) {
        if ((r = cli_opt(argc, argv, i, lists[j].name, &v)) == 0) continue;
        if (r < 0) return bad("missing value for", lists[j].name);
        if (!navctl_track_family_parse_list(v, lists[j].dst, lists[j].n)) {
            fprintf(stderr, "navctl-node: invalid parameter %s (comma-separated finite numbers, at "
                    "most %d): %s\n", lists[j].param, NAVCTL_TRACK_FAMILY_VEC_MAX, v);
            return -1;
        }
        return 1;
    }
    if ((r = cli_opt(argc, argv, i, "--form", &v)) != 0) {
        if (r < 0) return bad("missing value for", "--form");
        if (strcmp(v, "cfdl") == 0) f->form = FAMILY_CLI_CFDL;
        else if (strcmp(v, "pfdl") == 0) f->form = MFACF_FORM_PFDL;
        else if (strcmp(v, "ffdl") == 0) f->form = MFACF_FORM_FFDL;
        else if (strcmp(v, "mimo") == 0) f->form = MFACF_FORM_MIMO;
        else return bad("invalid parameter form (cfdl|pfdl|ffdl|mimo)", v);
    } else if ((r = cli_opt(argc, argv, i, "--phi-max", &v)) != 0) {
        if (r < 0) return bad("missing value for", "--phi-max");
        if (!cli_parse_double(v, &f->v.phi_max)) return bad("invalid parameter phi_max (not a finite number)", v);
        f->phi_max_g = true;
        f->v.phi_max_set = 1;
    } else if ((r = cli_opt(argc, argv, i, "--q", &v)) != 0) {
        if (r < 0) return bad("missing value for", "--q");
        if (!cli_parse_double(v, &f->v.q)) return bad("invalid parameter q (not a finite number)", v);
        f->q_g = true;
    }
    return r;
}

bool family_cli_active(const family_cli_t *f)
{
    return f->form != FAMILY_CLI_CFDL || f->q_g;
}

static int not_used(const char *param, int form)
{
    fprintf(stderr, "navctl-node: invalid parameter %s: not used by --form %s (SPEC 6.7)\n", param,
            form_name(form));
    return 2;
}

int family_cli_config(const family_cli_t *f, const mfac_config_t *t, mfacf_config_t *fc)
{
    const int form = f->form;
    if (f->L_g && form != MFACF_FORM_PFDL) return not_used("L", form);
    if (f->Ly_g && form != MFACF_FORM_FFDL) return not_used("Ly", form);
    if (f->Lu_g && form != MFACF_FORM_FFDL) return not_used("Lu", form);
    if (f->m_g && form != MFACF_FORM_MIMO) return not_used("m", form);
    const bool siso = form == MFACF_FORM_PFDL || form == MFACF_FORM_FFDL;
    if (f->v.rho_vec_n && !siso) return not_used("rho_vec", form);
    if (f->v.phi_init_n && !siso) return not_used("phi_init", form);
    if (f->v.Phi1_n && form != MFACF_FORM_MIMO) return not_used("Phi1", form);
    if (f->phi_max_g && form != MFACF_FORM_MIMO) return not_used("phi_max", form);
    mfacf_config_default(fc, form == FAMILY_CLI_CFDL ? MFACF_FORM_PFDL : (mfacf_form_t)form);
    fc->law = t->law;
    fc->eta = t->eta;
    fc->rho = t->rho;
    fc->lambda = t->lambda;
    fc->mu = t->mu;
    fc->alpha = t->alpha;
    fc->beta = t->beta;
    fc->phi1 = t->phi1;
    fc->eps = t->eps;
    fc->K = t->K;
    fc->L = (uint32_t)f->L;
    fc->Ly = (uint32_t)f->Ly;
    fc->Lu = (uint32_t)f->Lu;
    fc->m = (uint32_t)f->m;
    fc->rho_vec_n = f->v.rho_vec_n;
    fc->phi_init_n = f->v.phi_init_n;
    fc->Phi1_n = f->v.Phi1_n;
    for (uint32_t i = 0; i < MFACF_PHI_MAX_ENTRIES; ++i) {
        if (i < MFACF_N_MAX) {
            fc->rho_vec[i] = (navctl_real_t)f->v.rho_vec[i < f->v.rho_vec_n ? i : 0];
            fc->phi_init[i] = (navctl_real_t)f->v.phi_init[i < f->v.phi_init_n ? i : 0];
        }
        fc->Phi1[i] = (navctl_real_t)f->v.Phi1[i < f->v.Phi1_n ? i : 0];
    }
    /* more values than the form's vector holds: the count check of mfacf_validate names it */
    if (f->v.rho_vec_n > MFACF_N_MAX) fc->rho_vec_n = MFACF_N_MAX + 1u;
    if (f->v.phi_init_n > MFACF_N_MAX) fc->phi_init_n = MFACF_N_MAX + 1u;
    fc->phi_max_set = f->phi_max_g;
    fc->phi_max = (navctl_real_t)f->v.phi_max;
    fc->q = (navctl_real_t)f->v.q;
    const navctl_status_t s = mfacf_validate(fc);
    if (s != NAVCTL_OK) {
        const char *p = mfacf_status_param(s);
        fprintf(stderr, "navctl-node: invalid parameter %s: %s\n", p ? p : "?", mfacf_status_str(s));
        return 2;
    }
    return 0;
}

int family_cli_text(const family_cli_t *f, const mfacf_config_t *fc, char *buf, size_t n, int w)
{
    navctl_track_family_t t = f->v;
    t.form = form_name((int)fc->form);
    t.L = fc->L;
    t.Ly = fc->Ly;
    t.Lu = fc->Lu;
    t.m = fc->m;
    t.phi_max_set = f->phi_max_g ? 1 : 0;
    return navctl_track_family_text(buf, n, w, &t);
}

void family_cli_usage(FILE *out)
{
    fprintf(out,
        "MFAC family (SPEC 6; as navctl-track; the plant must be given the same, they are hashed):\n"
        "  --form cfdl|pfdl|ffdl|mimo       MFAC form (default cfdl: section 1)\n"
        "  --L N | --Ly N --Lu N | --m N    pfdl length 1..8 | ffdl orders 0..4, 1..4 | mimo channels\n"
        "                                   1..4 (m >= 2: the m-channel tracking messages)\n"
        "  --rho-vec a,b,.. --phi-init a,b,..   pfdl/ffdl vectors\n"
        "  --Phi1 a,b,c,d --phi-max X       mimo initial matrix (row-major), diagonal bound\n"
        "  --q X                            Q-filter, 0..0.25 (cfdl with --q runs pfdl L = 1)\n");
}
