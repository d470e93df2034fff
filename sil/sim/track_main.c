/*
 * track_main.c - navctl-track: the SPEC 2.3 tracking experiment in one process.
 * The controller (firmware/core/mfac) and the plant twin (sil/plants/tracking_plant) meet
 * only through y, yd and u, as they do over a bus, in sil/plants/tracking_experiment.c.
 * Exit: 0 done, 2 bad option or configuration, 3 diverged.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "mfac.h"
#include "tracking_experiment.h"
#include "tracking_plant.h"

static mfac_t g_tracker; /* ~33 kB: static storage, set up once (the port owns it) */

static void usage(FILE *f)
{
    fprintf(f,
        "usage: navctl-track [options]   (options in any order; --name=value also works)\n"
        "Runs the SPEC 2.3 ILC-MFAC tracking experiment in-process and prints MSE per iteration.\n"
        "  --law conventional|exponential   control law (default conventional)\n"
        "  --alpha A --eta E --rho R --lambda L --mu M --beta B --phi1 P --eps X\n"
        "                                   tracker parameters (SPEC defaults 1 1 0.2 1 2 0.4 0.4 0.01)\n"
        "  --K N                            steps per iteration (default 500, max %u)\n"
        "  --iterations N                   iterations to run (default 100)\n"
        "  --a-k paper|hou|zero|const:V     plant a(k) (default paper)\n"
        "  --plant paper|script             plant second regime (default paper)\n"
        "  --diverge-limit Y                |y| above this ends the run as diverged (default 1e6)\n"
        "  --csv FILE                       write iteration,mse,max_abs_e (%%.17g) to FILE\n"
        "  --trace FILE                     write iteration,k,y,yd,u of every step (%%.17g) to FILE\n"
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
        if (matched) continue;
        if ((r = cli_opt(argc, argv, &i, "--law", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--law");
            if (strcmp(v, "conventional") == 0) cfg.law = MFAC_LAW_CONVENTIONAL;
            else if (strcmp(v, "exponential") == 0) cfg.law = MFAC_LAW_EXPONENTIAL;
            else return bad("invalid parameter law (conventional|exponential)", v);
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
        } else if ((r = cli_opt(argc, argv, &i, "--plant", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--plant");
            if (!tracking_plant_parse_model(&plant, v)) return bad("invalid --plant (paper|script)", v);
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
