/*
 * track_main.c - navctl-track: the SPEC 2.3 tracking experiment in one process, with section 1's
 * compact form (--form cfdl, firmware/core/mfac, through sil/plants/tracking_experiment.c) or a
 * form of the MFAC family of SPEC 6 (--form pfdl|ffdl|mimo, firmware/core/mfacf) on the tracker
 * plant or the 2 x 2 mimo2 plant. The controller and the plant twin (sil/plants) meet only
 * through y, yd and u, as they do over a bus.
 * Exit: 0 done, 2 bad option or configuration, 3 diverged.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "mfac.h"
#include "mfacf.h"
#include "mimo2_plant.h"
#include "tracking_experiment.h"
#include "tracking_plant.h"

static mfac_t g_tracker;  /* ~33 kB: static storage, set up once (the port owns it) */
static mfacf_t g_family;  /* the family's controller (m channels of ILC memory) */

static void usage(FILE *f)
{
    fprintf(f,
        "usage: navctl-track [options]   (options in any order; --name=value also works)\n"
        "Runs the SPEC 2.3 ILC-MFAC tracking experiment (or a SPEC 6 form on its plants) in-process\n"
        "and prints MSE per iteration.\n"
        "  --law conventional|exponential   control law (default conventional)\n"
        "  --alpha A --eta E --rho R --lambda L --mu M --beta B --phi1 P --eps X\n"
        "                                   tracker parameters (SPEC defaults 1 1 0.2 1 2 0.4 0.4 0.01)\n"
        "  --K N                            steps per iteration (default 500, max %u)\n"
        "  --iterations N                   iterations to run (default 100)\n"
        "  --form cfdl|pfdl|ffdl|mimo       MFAC form (default cfdl: section 1; SPEC 6 for the others)\n"
        "  --L N                            pfdl: pseudo-gradient length, 1..8 (default 1)\n"
        "  --Ly N --Lu N                    ffdl: output and input orders, 0..4 and 1..4 (default 0, 1)\n"
        "  --m N                            mimo: channels, 1..4 (default 1)\n"
        "  --rho-vec a,b,...                pfdl/ffdl: n step factors (default every entry rho)\n"
        "  --phi-init a,b,...               pfdl/ffdl: n initial entries (default phi1 at the control entry)\n"
        "  --Phi1 a,b,c,d                   mimo: m*m initial matrix, row-major (default phi1*I)\n"
        "  --phi-max X                      mimo: upper bound on the diagonal of Phi (default none)\n"
        "  --q X                            Q-filter on the stored feedforward, 0..0.25 (default 0;\n"
        "                                   with cfdl it runs pfdl L = 1, which is cfdl bit for bit)\n"
        "  --a-k paper|hou|zero|const:V     tracker plant a(k) (default paper)\n"
        "  --plant paper|script|mimo2|mimo2-book\n"
        "                                   plant: the tracker (second regime paper or script; SISO and\n"
        "                                   m = 1, default) or SPEC 6.9's 2 x 2 plant (adapted or book\n"
        "                                   variant; default for --m 2)\n"
        "  --diverge-limit Y                |y| above this ends the run as diverged (default 1e6)\n"
        "  --csv FILE                       write iteration,mse,max_abs_e (%%.17g) to FILE (m >= 2:\n"
        "                                   then mse_1..mse_m; mse is over all channels, SPEC 6.10)\n"
        "  --trace FILE                     write iteration,k,y,yd,u of every step (%%.17g) to FILE\n"
        "                                   (m >= 2: y_1..y_m, yd_1..yd_m, u_1..u_m)\n"
        "  --quiet                          print only the summary line\n"
        "  --help, --version\n"
        "exit status: 0 done, 2 bad option or configuration, 3 diverged\n",
        MFAC_K_CAPACITY);
}

static int bad(const char *msg, const char *arg)
{
    fprintf(stderr, "navctl-track: %s%s%s\n", msg, arg ? ": " : "", arg ? arg : "");
    usage(stderr);
    return 2;
}

/* Output of the experiment (tracking_experiment_run's callbacks). */
typedef struct {
    FILE *csv;
    FILE *trace;
    int quiet;
    double mse; /* of the last completed iteration */
} track_out_t;

static void on_step(void *ctx, long n, unsigned k, double y, double yd, double u)
{
    track_out_t *o = ctx;
    if (isnan(u)) fprintf(o->trace, "%ld,%u,%.17g,%.17g,nan\n", n, k, y, yd);
    else fprintf(o->trace, "%ld,%u,%.17g,%.17g,%.17g\n", n, k, y, yd, u);
}

static void on_iteration(void *ctx, long n, double mse, double mx)
{
    track_out_t *o = ctx;
    o->mse = mse;
    if (!o->quiet) printf("%9ld  %-24.17g  %-24.17g\n", n, mse, mx);
    if (o->csv) fprintf(o->csv, "%ld,%.17g,%.17g\n", n, mse, mx);
}

/* The experiment's options besides the controller's parameters. */
typedef struct {
    long iterations;
    double diverge_limit;
    const char *csv_path;
    const char *trace_path;
    int quiet;
} run_opts_t;

typedef enum { FORM_CFDL = -1 } cli_form_t; /* the family's forms are mfacf_form_t (>= 0) */
typedef enum { PLANT_DEFAULT, PLANT_TRACKER, PLANT_MIMO2, PLANT_MIMO2_BOOK } plant_choice_t;

static const char *form_name(int form)
{
    switch (form) {
    case MFACF_FORM_PFDL: return "pfdl";
    case MFACF_FORM_FFDL: return "ffdl";
    case MFACF_FORM_MIMO: return "mimo";
    default: return "cfdl";
    }
}

/* Parses "a,b,..." (finite numbers) into v (at most cap); false if malformed or too many. */
static bool parse_list(const char *s, navctl_real_t *v, uint32_t cap, uint32_t *n)
{
    char buf[64];
    uint32_t count = 0;
    const char *p = s;
    for (;;) {
        const char *q = strchr(p, ',');
        const size_t len = q ? (size_t)(q - p) : strlen(p);
        if (len == 0 || len >= sizeof buf || count >= cap) return false;
        memcpy(buf, p, len);
        buf[len] = '\0';
        double d;
        if (!cli_parse_double(buf, &d)) return false;
        v[count++] = (navctl_real_t)d;
        if (!q) break;
        p = q + 1;
    }
    *n = count;
    return true;
}

/* The reference and one plant step of the chosen plant, m = 1 or 2 channels. */
static void plant_yd(plant_choice_t pc, unsigned k, double *yd)
{
    if (pc == PLANT_TRACKER) { yd[0] = tracking_plant_yd_next(k); } else { mimo2_plant_yd_next(k, yd); }
}

/* SPEC 6's experiment with a form of the family (firmware/core/mfacf). Divergence per SPEC
 * 6.10: reported as (n, k), k the step whose output y[k+1] failed. */
static int run_family(const mfacf_config_t *cfg, plant_choice_t pc, tracking_plant_t tplant,
                      const run_opts_t *o)
{
    navctl_status_t s = mfacf_configure(&g_family, cfg);
    if (s != NAVCTL_OK) {
        fprintf(stderr, "navctl-track: %s\n", mfacf_status_str(s));
        return 2;
    }
    const uint32_t m = mfacf_channels(&g_family);
    FILE *csv = NULL;
    if (o->csv_path != NULL) {
        csv = fopen(o->csv_path, "w");
        if (csv == NULL) { fprintf(stderr, "navctl-track: --csv %s: %s\n", o->csv_path, strerror(errno)); return 2; }
        fprintf(csv, "iteration,mse,max_abs_e");
        if (m >= 2u) { for (uint32_t i = 1; i <= m; ++i) fprintf(csv, ",mse_%u", i); }
        fprintf(csv, "\n");
    }
    FILE *trace = NULL;
    if (o->trace_path != NULL) {
        trace = fopen(o->trace_path, "w");
        if (trace == NULL) {
            fprintf(stderr, "navctl-track: --trace %s: %s\n", o->trace_path, strerror(errno));
            if (csv) fclose(csv);
            return 2;
        }
        if (m == 1u) {
            fprintf(trace, "iteration,k,y,yd,u\n");
        } else {
            fprintf(trace, "iteration,k");
            for (uint32_t i = 1; i <= m; ++i) fprintf(trace, ",y_%u", i);
            for (uint32_t i = 1; i <= m; ++i) fprintf(trace, ",yd_%u", i);
            for (uint32_t i = 1; i <= m; ++i) fprintf(trace, ",u_%u", i);
            fprintf(trace, "\n");
        }
    }
    const char *law = cfg->law == MFAC_LAW_CONVENTIONAL ? "conventional" : "exponential";
    const char *pname = pc == PLANT_TRACKER ? "tracker" : (pc == PLANT_MIMO2 ? "mimo2" : "mimo2-book");
    if (!o->quiet) {
        printf("# form %s", form_name((int)cfg->form));
        if (cfg->form == MFACF_FORM_PFDL) printf(" L %u", cfg->L);
        if (cfg->form == MFACF_FORM_FFDL) printf(" Ly %u Lu %u", cfg->Ly, cfg->Lu);
        if (cfg->form == MFACF_FORM_MIMO) printf(" m %u", cfg->m);
        printf(" law %s alpha %.17g q %.17g K %u plant %s\n%9s  %-24s  %-24s", law, (double)cfg->alpha,
               (double)cfg->q, cfg->K, pname, "iteration", "mse", "max_abs_e");
        if (m >= 2u) { for (uint32_t i = 1; i <= m; ++i) printf("  mse_%-19u", i); }
        printf("\n");
    }
    mimo2_plant_t mp;
    mp.variant = (pc == PLANT_MIMO2_BOOK) ? MIMO2_BOOK : MIMO2_ADAPTED;
    int diverged = 0;
    long n;
    double mse = NAN;
    for (n = 1; n <= o->iterations && !diverged; ++n) {
        double y[MFACF_M_MAX] = { 0.0 }; /* y[1] = 0 every iteration */
        double yd_prev[MFACF_M_MAX] = { 0.0 }; /* yd[k] for the trace (yd[1]: the reference of step 0) */
        plant_yd(pc, 0u, yd_prev);
        mimo2_plant_reset(&mp);
        for (unsigned k = 1; k <= cfg->K; ++k) {
            double yd[MFACF_M_MAX] = { 0.0 };
            navctl_real_t yr[MFACF_M_MAX], ydr[MFACF_M_MAX], u[MFACF_M_MAX];
            plant_yd(pc, k, yd);
            for (uint32_t i = 0; i < m; ++i) {
                yr[i] = (navctl_real_t)y[i];
                ydr[i] = (navctl_real_t)yd[i];
            }
            s = mfacf_step(&g_family, yr, ydr, u);
            if (s != NAVCTL_OK) {
                fprintf(stderr, "navctl-track: iteration %ld step %u: controller error: %s\n", n, k,
                        mfacf_status_str(s));
                diverged = 1;
                break;
            }
            if (trace) {
                fprintf(trace, "%ld,%u", n, k);
                for (uint32_t i = 0; i < m; ++i) fprintf(trace, ",%.17g", y[i]);
                for (uint32_t i = 0; i < m; ++i) fprintf(trace, ",%.17g", yd_prev[i]);
                for (uint32_t i = 0; i < m; ++i) fprintf(trace, ",%.17g", (double)u[i]);
                fprintf(trace, "\n");
            }
            for (uint32_t i = 0; i < m; ++i) yd_prev[i] = yd[i];
            if (pc == PLANT_TRACKER) {
                y[0] = tracking_plant_step(&tplant, k, y[0], (double)u[0]);
            } else {
                const double ud[2] = { (double)u[0], (double)u[1] };
                mimo2_plant_step(&mp, k, ud, y);
            }
            for (uint32_t i = 0; i < m && !diverged; ++i) {
                if (!isfinite(y[i]) || fabs(y[i]) > o->diverge_limit) {
                    fprintf(stderr, "navctl-track: diverged at (n, k) = (%ld, %u): |y_%u[%u]| = %g exceeds "
                            "the limit %g; safe command u = 0 applied\n", n, k, i + 1u, k + 1u, fabs(y[i]),
                            o->diverge_limit);
                    printf("status diverged form %s law %s alpha %.17g iterations_done %u n %ld k %u\n",
                           form_name((int)cfg->form), law, (double)cfg->alpha,
                           mfacf_iterations_done(&g_family), n, k);
                    diverged = 2;
                }
            }
            if (diverged) break;
        }
        if (diverged) break;
        if (trace) {
            fprintf(trace, "%ld,%u", n, cfg->K + 1u);
            for (uint32_t i = 0; i < m; ++i) fprintf(trace, ",%.17g", y[i]);
            for (uint32_t i = 0; i < m; ++i) fprintf(trace, ",%.17g", yd_prev[i]);
            for (uint32_t i = 0; i < m; ++i) fprintf(trace, ",nan");
            fprintf(trace, "\n");
        }
        navctl_real_t yl[MFACF_M_MAX], mm, a, mi[MFACF_M_MAX];
        for (uint32_t i = 0; i < m; ++i) yl[i] = (navctl_real_t)y[i];
        s = mfacf_end_iteration(&g_family, yl);
        if (s == NAVCTL_OK) s = mfacf_last_metrics(&g_family, &mm, &a);
        for (uint32_t i = 0; i < m && s == NAVCTL_OK; ++i) s = mfacf_last_channel_mse(&g_family, i, &mi[i]);
        if (s != NAVCTL_OK) {
            fprintf(stderr, "navctl-track: iteration %ld: %s\n", n, mfacf_status_str(s));
            diverged = 1;
            break;
        }
        mse = (double)mm;
        if (!o->quiet) {
            printf("%9ld  %-24.17g  %-24.17g", n, mse, (double)a);
            if (m >= 2u) { for (uint32_t i = 0; i < m; ++i) printf("  %-24.17g", (double)mi[i]); }
            printf("  resets %u\n", mfacf_last_resets(&g_family));
        }
        if (csv) {
            fprintf(csv, "%ld,%.17g,%.17g", n, mse, (double)a);
            if (m >= 2u) { for (uint32_t i = 0; i < m; ++i) fprintf(csv, ",%.17g", (double)mi[i]); }
            fprintf(csv, "\n");
        }
    }
    if (csv && fclose(csv) != 0) { fprintf(stderr, "navctl-track: --csv %s: write error\n", o->csv_path); return 2; }
    if (trace && fclose(trace) != 0) { fprintf(stderr, "navctl-track: --trace %s: write error\n", o->trace_path); return 2; }
    if (diverged) {
        if (diverged == 1) {
            printf("status diverged form %s law %s alpha %.17g iterations_done %u\n", form_name((int)cfg->form),
                   law, (double)cfg->alpha, mfacf_iterations_done(&g_family));
        }
        return 3;
    }
    printf("status done form %s law %s alpha %.17g iterations %ld final_mse %.17g\n",
           form_name((int)cfg->form), law, (double)cfg->alpha, o->iterations, mse);
    return 0;
}

/* A family option given to a form that does not use it: SPEC 6.7 rejects it, naming it. */
static int not_used(const char *param, int form)
{
    fprintf(stderr, "navctl-track: invalid parameter %s: not used by --form %s (SPEC 6.7)\n", param,
            form_name(form));
    usage(stderr);
    return 2;
}

int main(int argc, char **argv)
{
    mfac_config_t cfg;
    mfac_config_default(&cfg);
    tracking_plant_t plant = { PLANT_AK_PAPER, 0.0, PLANT_MODEL_PAPER };
    long iterations = 100;
    double diverge_limit = 1e6;
    const char *csv_path = NULL;
    const char *trace_path = NULL;
    int quiet = 0;
    int form = FORM_CFDL;
    plant_choice_t pc = PLANT_DEFAULT;
    const char *plant_arg = NULL;
    bool ak_given = false;
    /* family options, with whether they were given */
    long L = 1, Ly = 0, Lu = 1, m = 1;
    bool L_g = false, Ly_g = false, Lu_g = false, m_g = false;
    navctl_real_t rho_vec[MFACF_PHI_MAX_ENTRIES], phi_init[MFACF_PHI_MAX_ENTRIES], Phi1[MFACF_PHI_MAX_ENTRIES];
    uint32_t rho_vec_n = 0, phi_init_n = 0, Phi1_n = 0;
    double phi_max = 0.0, q = 0.0;
    bool phi_max_g = false, q_g = false;
    struct { const char *name; long *dst; bool *given; } ints[] = {
        { "--L", &L, &L_g }, { "--Ly", &Ly, &Ly_g }, { "--Lu", &Lu, &Lu_g }, { "--m", &m, &m_g },
    };
    struct { const char *name; const char *param; navctl_real_t *dst; uint32_t *n; } lists[] = {
        { "--rho-vec", "rho_vec", rho_vec, &rho_vec_n }, { "--phi-init", "phi_init", phi_init, &phi_init_n },
        { "--Phi1", "Phi1", Phi1, &Phi1_n },
    };

    struct { const char *name; navctl_real_t *dst; } reals[] = {
        { "--alpha", &cfg.alpha }, { "--eta", &cfg.eta }, { "--rho", &cfg.rho },
        { "--lambda", &cfg.lambda }, { "--mu", &cfg.mu }, { "--beta", &cfg.beta },
        { "--phi1", &cfg.phi1 }, { "--eps", &cfg.eps },
    };
    for (int i = 1; i < argc; ++i) {
        const char *v = NULL;
        int r;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) { usage(stdout); return 0; }
        if (strcmp(argv[i], "--version") == 0) { cli_print_version("navctl-track"); return 0; }
        if (strcmp(argv[i], "--quiet") == 0) { quiet = 1; continue; }
        int matched = 0;
        for (size_t j = 0; j < sizeof reals / sizeof reals[0]; ++j) {
            r = cli_opt(argc, argv, &i, reals[j].name, &v);
            if (r < 0) return bad("missing value for", reals[j].name);
            if (r > 0) {
                double d;
                if (!cli_parse_double(v, &d)) {
                    char what[64];
                    snprintf(what, sizeof what, "invalid %s (not a finite number)", reals[j].name);
                    return bad(what, v);
                }
                *reals[j].dst = (navctl_real_t)d;
                matched = 1;
                break;
            }
        }
        for (size_t j = 0; j < sizeof ints / sizeof ints[0] && !matched; ++j) {
            r = cli_opt(argc, argv, &i, ints[j].name, &v);
            if (r < 0) return bad("missing value for", ints[j].name);
            if (r > 0) {
                if (!cli_parse_long(v, 0, 1000000L, ints[j].dst)) {
                    fprintf(stderr, "navctl-track: invalid parameter %s (an integer; SPEC 6.7): %s\n",
                            ints[j].name + 2, v);
                    usage(stderr);
                    return 2;
                }
                *ints[j].given = true;
                matched = 1;
            }
        }
        for (size_t j = 0; j < sizeof lists / sizeof lists[0] && !matched; ++j) {
            r = cli_opt(argc, argv, &i, lists[j].name, &v);
            if (r < 0) return bad("missing value for", lists[j].name);
            if (r > 0) {
                if (!parse_list(v, lists[j].dst, MFACF_PHI_MAX_ENTRIES, lists[j].n)) {
                    fprintf(stderr, "navctl-track: invalid parameter %s (comma-separated finite numbers, "
                            "at most %u): %s\n", lists[j].param, MFACF_PHI_MAX_ENTRIES, v);
                    usage(stderr);
                    return 2;
                }
                matched = 1;
            }
        }
        if (matched) continue;
        if ((r = cli_opt(argc, argv, &i, "--law", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--law");
            if (strcmp(v, "conventional") == 0) cfg.law = MFAC_LAW_CONVENTIONAL;
            else if (strcmp(v, "exponential") == 0) cfg.law = MFAC_LAW_EXPONENTIAL;
            else return bad("invalid parameter law (conventional|exponential)", v);
        } else if ((r = cli_opt(argc, argv, &i, "--form", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--form");
            if (strcmp(v, "cfdl") == 0) form = FORM_CFDL;
            else if (strcmp(v, "pfdl") == 0) form = MFACF_FORM_PFDL;
            else if (strcmp(v, "ffdl") == 0) form = MFACF_FORM_FFDL;
            else if (strcmp(v, "mimo") == 0) form = MFACF_FORM_MIMO;
            else return bad("invalid parameter form (cfdl|pfdl|ffdl|mimo)", v);
        } else if ((r = cli_opt(argc, argv, &i, "--phi-max", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--phi-max");
            if (!cli_parse_double(v, &phi_max)) return bad("invalid parameter phi_max (not a finite number)", v);
            phi_max_g = true;
        } else if ((r = cli_opt(argc, argv, &i, "--q", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--q");
            if (!cli_parse_double(v, &q)) return bad("invalid parameter q (not a finite number)", v);
            q_g = true;
        } else if ((r = cli_opt(argc, argv, &i, "--K", &v)) != 0) {
            long K;
            if (r < 0) return bad("missing value for", "--K");
            if (!cli_parse_long(v, 0, 1000000000L, &K)) return bad("invalid parameter K", v);
            cfg.K = (uint32_t)K;
        } else if ((r = cli_opt(argc, argv, &i, "--iterations", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--iterations");
            if (!cli_parse_long(v, 1, 1000000L, &iterations)) return bad("invalid --iterations (1..1000000)", v);
        } else if ((r = cli_opt(argc, argv, &i, "--a-k", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--a-k");
            if (!tracking_plant_parse_ak(&plant, v)) return bad("invalid --a-k (paper|hou|zero|const:V)", v);
            ak_given = true;
        } else if ((r = cli_opt(argc, argv, &i, "--plant", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--plant");
            if (strcmp(v, "mimo2") == 0) pc = PLANT_MIMO2;
            else if (strcmp(v, "mimo2-book") == 0) pc = PLANT_MIMO2_BOOK;
            else if (tracking_plant_parse_model(&plant, v)) pc = PLANT_TRACKER;
            else return bad("invalid --plant (paper|script|mimo2|mimo2-book)", v);
            plant_arg = v;
        } else if ((r = cli_opt(argc, argv, &i, "--diverge-limit", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--diverge-limit");
            if (!cli_parse_double(v, &diverge_limit) || !(diverge_limit > 0.0))
                return bad("invalid --diverge-limit (finite, > 0)", v);
        } else if ((r = cli_opt(argc, argv, &i, "--csv", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--csv");
            csv_path = v;
        } else if ((r = cli_opt(argc, argv, &i, "--trace", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--trace");
            trace_path = v;
        } else {
            return bad("unknown option", argv[i]);
        }
    }

    /* parameters of another form (SPEC 6.7) */
    if (L_g && form != MFACF_FORM_PFDL) return not_used("L", form);
    if (Ly_g && form != MFACF_FORM_FFDL) return not_used("Ly", form);
    if (Lu_g && form != MFACF_FORM_FFDL) return not_used("Lu", form);
    if (m_g && form != MFACF_FORM_MIMO) return not_used("m", form);
    if (rho_vec_n && form != MFACF_FORM_PFDL && form != MFACF_FORM_FFDL) return not_used("rho_vec", form);
    if (phi_init_n && form != MFACF_FORM_PFDL && form != MFACF_FORM_FFDL) return not_used("phi_init", form);
    if (Phi1_n && form != MFACF_FORM_MIMO) return not_used("Phi1", form);
    if (phi_max_g && form != MFACF_FORM_MIMO) return not_used("phi_max", form);

    const bool family = (form != FORM_CFDL || q_g);
    if (!family && (pc == PLANT_MIMO2 || pc == PLANT_MIMO2_BOOK))
        return bad("invalid --plant: mimo2 is a 2 x 2 plant (--form mimo --m 2)", plant_arg);
    if (family) {
        /* the family: cfdl with --q runs pfdl L = 1 (section 1 bit for bit, SPEC 6.8) */
        mfacf_config_t fc;
        mfacf_config_default(&fc, form == FORM_CFDL ? MFACF_FORM_PFDL : (mfacf_form_t)form);
        fc.law = cfg.law;
        fc.eta = cfg.eta;
        fc.rho = cfg.rho;
        fc.lambda = cfg.lambda;
        fc.mu = cfg.mu;
        fc.alpha = cfg.alpha;
        fc.beta = cfg.beta;
        fc.phi1 = cfg.phi1;
        fc.eps = cfg.eps;
        fc.K = cfg.K;
        fc.L = (uint32_t)L;
        fc.Ly = (uint32_t)Ly;
        fc.Lu = (uint32_t)Lu;
        fc.m = (uint32_t)m;
        fc.rho_vec_n = rho_vec_n;
        fc.phi_init_n = phi_init_n;
        fc.Phi1_n = Phi1_n;
        for (uint32_t i = 0; i < MFACF_PHI_MAX_ENTRIES; ++i) {
            if (i < MFACF_N_MAX) {
                fc.rho_vec[i] = rho_vec[i < rho_vec_n ? i : 0];
                fc.phi_init[i] = phi_init[i < phi_init_n ? i : 0];
            }
            fc.Phi1[i] = Phi1[i < Phi1_n ? i : 0];
        }
        /* more values than the form's vector holds: the count check of mfacf_validate names it */
        if (rho_vec_n > MFACF_N_MAX) fc.rho_vec_n = MFACF_N_MAX + 1u;
        if (phi_init_n > MFACF_N_MAX) fc.phi_init_n = MFACF_N_MAX + 1u;
        fc.phi_max_set = phi_max_g;
        fc.phi_max = (navctl_real_t)phi_max;
        fc.q = (navctl_real_t)q;
        navctl_status_t s = mfacf_validate(&fc);
        if (s != NAVCTL_OK) {
            fprintf(stderr, "navctl-track: %s\n", mfacf_status_str(s));
            return 2;
        }
        /* the plant: the tracker for SISO and m = 1, mimo2 for m = 2 (SPEC 6.7) */
        const uint32_t ch = (fc.form == MFACF_FORM_MIMO) ? fc.m : 1u;
        if (pc == PLANT_DEFAULT) {
            if (ch == 1u) pc = PLANT_TRACKER;
            else if (ch == 2u) pc = PLANT_MIMO2;
            else {
                fprintf(stderr, "navctl-track: invalid parameter plant: no benchmark plant for m = %u "
                        "(tracker: m = 1, mimo2: m = 2; SPEC 6.7)\n", ch);
                return 2;
            }
        }
        if (pc == PLANT_TRACKER && ch != 1u) return bad("invalid parameter plant: the tracker plant is SISO (m = 1)", plant_arg);
        if ((pc == PLANT_MIMO2 || pc == PLANT_MIMO2_BOOK) && ch != 2u)
            return bad("invalid parameter plant: mimo2 needs --form mimo --m 2", plant_arg);
        if (ak_given && pc != PLANT_TRACKER) return bad("--a-k applies to the tracker plant only", NULL);
        /* every output path is checked before the run (exit 2 naming the option) */
        const char *fouts[2][2] = { { "--csv", csv_path }, { "--trace", trace_path } };
        for (int j = 0; j < 2; ++j) {
            char why[160];
            if (fouts[j][1] != NULL && !cli_output_ok(fouts[j][1], why, sizeof why)) {
                fprintf(stderr, "navctl-track: %s %s: %s\n", fouts[j][0], fouts[j][1], why);
                return 2;
            }
        }
        if (csv_path != NULL && trace_path != NULL && cli_same_file(csv_path, trace_path)) {
            fprintf(stderr, "navctl-track: --csv %s and --trace %s name the same file\n", csv_path,
                    trace_path);
            return 2;
        }
        const run_opts_t o = { iterations, diverge_limit, csv_path, trace_path, quiet };
        return run_family(&fc, pc, plant, &o);
    }

    navctl_status_t s = mfac_configure(&g_tracker, &cfg);
    if (s != NAVCTL_OK) {
        fprintf(stderr, "navctl-track: %s\n", navctl_status_str(s));
        return 2;
    }
    /* every output path is checked before the run (exit 2 naming the option) */
    const char *outs[2][2] = { { "--csv", csv_path }, { "--trace", trace_path } };
    for (int j = 0; j < 2; ++j) {
        char why[160];
        if (outs[j][1] != NULL && !cli_output_ok(outs[j][1], why, sizeof why)) {
            fprintf(stderr, "navctl-track: %s %s: %s\n", outs[j][0], outs[j][1], why);
            return 2;
        }
    }
    if (csv_path != NULL && trace_path != NULL && cli_same_file(csv_path, trace_path)) {
        fprintf(stderr, "navctl-track: --csv %s and --trace %s name the same file\n", csv_path,
                trace_path);
        return 2;
    }
    FILE *csv = NULL;
    if (csv_path != NULL) {
        csv = fopen(csv_path, "w");
        if (csv == NULL) { fprintf(stderr, "navctl-track: --csv %s: %s\n", csv_path, strerror(errno)); return 2; }
        fprintf(csv, "iteration,mse,max_abs_e\n");
    }
    FILE *trace = NULL;
    if (trace_path != NULL) {
        trace = fopen(trace_path, "w");
        if (trace == NULL) {
            fprintf(stderr, "navctl-track: --trace %s: %s\n", trace_path, strerror(errno));
            if (csv) fclose(csv);
            return 2;
        }
        fprintf(trace, "iteration,k,y,yd,u\n");
    }

    const char *law = cfg.law == MFAC_LAW_CONVENTIONAL ? "conventional" : "exponential";
    if (!quiet) printf("# law %s alpha %.17g K %u\n%9s  %-24s  %-24s\n", law, (double)cfg.alpha,
                       cfg.K, "iteration", "mse", "max_abs_e");
    /* the experiment loop is sil/plants/tracking_experiment.c (shared with navctl.track) */
    track_out_t o = { csv, trace, quiet, NAN };
    const tracking_experiment_t x = { iterations, diverge_limit, plant };
    const tracking_sink_t sink = { trace ? on_step : NULL, on_iteration, &o };
    const tracking_controller_t ctl = tracking_controller_mfac(&g_tracker);
    tracking_outcome_t r;
    tracking_experiment_run(&ctl, &x, &sink, &r);
    const int diverged = r.diverged;
    const double mse = o.mse;
    if (r.tracker_error && r.fail_k <= cfg.K) {
        fprintf(stderr, "navctl-track: iteration %ld step %u: tracker error: %s\n", r.fail_n, r.fail_k,
                navctl_status_str(r.err));
    } else if (r.tracker_error) {
        fprintf(stderr, "navctl-track: iteration %ld: %s\n", r.fail_n, navctl_status_str(r.err));
    } else if (diverged) {
        fprintf(stderr, "navctl-track: diverged at iteration %ld step %u: |y| = %g exceeds "
                "the limit %g; safe command u = 0 applied\n", r.fail_n, r.fail_k, r.fail_y, diverge_limit);
    }
    if (csv && fclose(csv) != 0) { fprintf(stderr, "navctl-track: --csv %s: write error\n", csv_path); return 2; }
    if (trace && fclose(trace) != 0) { fprintf(stderr, "navctl-track: --trace %s: write error\n", trace_path); return 2; }
    if (diverged) {
        printf("status diverged law %s alpha %.17g iterations_done %u\n", law, (double)cfg.alpha,
               mfac_iterations_done(&g_tracker));
        return 3;
    }
    printf("status done law %s alpha %.17g iterations %ld final_mse %.17g\n", law,
           (double)cfg.alpha, iterations, mse);
    return 0;
}
