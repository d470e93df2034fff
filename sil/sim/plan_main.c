/*
 * plan_main.c - navctl-plan (an in-process simulator): runs the APF planner (firmware/core/apf)
 * on a scenario file, in the world of geometry.c, and reports the path metrics
 * (firmware/core/pathmetrics).
 *
 *   navctl-plan SCENARIO.json --method traditional|gnron|conv_vt|exp_vt
 *               [--set NAME=VALUE]... [--json FILE]      (options in any order)
 *
 * The program is the planner's world: at each position X it "senses" the obstacle sources
 * with rho = |X - O| <= Po (rho computed as the planner's repulsion test computes it), in
 * SPEC order (points in file order, then each cylinder's source point in file order), and
 * it gives the path metrics the world clearance of every path point (min over all obstacles).
 * Exit status: 0 reached, 1 stuck or max_steps (JSON still written), 2 bad file, bad option
 * or a run-time planner error such as more sensed sources than APF_SOURCE_CAPACITY (reason on
 * stderr, no JSON). Output JSON: see write_json; "-" as FILE writes the JSON to stdout
 * (and no summary).
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "apf.h"
#include "cli.h"
#include "pathmetrics.h"
#include "plan_run.h"
#include "scenario.h"

static const char *PROG = "navctl-plan";

static void usage(FILE *f)
{
    fprintf(f,
            "usage: %s SCENARIO.json --method traditional|gnron|conv_vt|exp_vt\n"
            "                   [--set NAME=VALUE]... [--json FILE]\n"
            "Runs the APF planner on a scenario file and prints its path metrics.\n"
            "  --method M         planner method (required)\n"
            "  --set NAME=VALUE   override a planner key of the file (repeatable): kappa beta\n"
            "                     Po step J alpha d n lm_ratio lm_cos vt_side vt_turn_deg\n"
            "                     vt_timeout goal_tol turn_deg\n"
            "  --json FILE        write the result as JSON to FILE ('-' = stdout)\n"
            "  --help, --version\n"
            "Exit status: 0 reached, 1 stuck or max_steps, 2 bad file or option.\n",
            PROG);
}

static int die(const char *fmt, const char *a, const char *b)
{
    fprintf(stderr, "%s: ", PROG);
    fprintf(stderr, fmt, a, b);
    fputc('\n', stderr);
    return 2;
}

static void put_num(FILE *f, double v)
{
    if (isfinite(v)) fprintf(f, "%.17g", v);
    else fputs("null", f);
}

static const char *status_name(apf_run_status_t s)
{
    switch (s) {
    case APF_REACHED: return "reached";
    case APF_STUCK: return "stuck";
    case APF_MAX_STEPS: return "max_steps";
    default: return "moving";
    }
}

/* JSON result: scenario, method, status, iterations, length, min_dist, turn_deg, turns,
 * turns_by_deg {"5","10","20","30","45"}, Q, n_vt, vt_steps, path. */
static bool write_json(FILE *f, const scenario_t *s, apf_method_t m, apf_run_status_t st,
                       const pm_result_t *r, const long *vt, size_t nvt, const navctl_real_t *pts,
                       size_t npts)
{
    fprintf(f, "{\n  \"scenario\": \"");
    for (const char *c = s->name; *c; c++) {
        unsigned char u = (unsigned char)*c;
        if (u == '"' || u == '\\') fprintf(f, "\\%c", u);
        else if (u < 0x20) fprintf(f, "\\u%04x", u);
        else fputc(u, f);
    }
    fprintf(f, "\",\n  \"method\": \"%s\",\n", scenario_method_name(m));
    fprintf(f, "  \"status\": \"%s\",\n", status_name(st));
    fprintf(f, "  \"iterations\": %ld,\n", r->iterations);
    fprintf(f, "  \"length\": ");
    put_num(f, r->length);
    fprintf(f, ",\n  \"min_dist\": ");
    put_num(f, r->min_clear);
    fprintf(f, ",\n  \"turn_deg\": ");
    put_num(f, s->planner.turn_deg);
    fprintf(f, ",\n  \"turns\": %ld,\n  \"turns_by_deg\": {", r->turns);
    for (int i = 0; i < PM_N_FIXED; i++) {
        fprintf(f, "%s\"%.0f\": %ld", i ? ", " : "", (double)pm_fixed_deg(i), r->turns_fixed[i]);
    }
    fprintf(f, "},\n  \"Q\": ");
    put_num(f, r->Q);
    fprintf(f, ",\n  \"n_vt\": %zu,\n  \"vt_steps\": [", nvt);
    for (size_t i = 0; i < nvt; i++) fprintf(f, "%s%ld", i ? ", " : "", vt[i]);
    fprintf(f, "],\n  \"path\": [");
    for (size_t k = 0; k < npts; k++) {
        fprintf(f, "%s\n    [", k ? "," : "");
        for (int i = 0; i < s->dim; i++) {
            if (i) fputs(", ", f);
            put_num(f, pts[k * 3 + (size_t)i]);
        }
        fputc(']', f);
    }
    fprintf(f, "\n  ]\n}\n");
    return ferror(f) == 0;
}

static void summary(FILE *f, const scenario_t *s, apf_method_t m, apf_run_status_t st,
                    const pm_result_t *r, const long *vt, size_t nvt)
{
    fprintf(f, "%s %s: %s after %ld iterations\n", s->name, scenario_method_name(m),
            status_name(st), r->iterations);
    fprintf(f, "  length %.6g  min_dist %.6g  turns(>%g deg) %ld  Q %.6g\n", (double)r->length,
            (double)r->min_clear, (double)s->planner.turn_deg, r->turns, (double)r->Q);
    fprintf(f, "  turns by deg:");
    for (int i = 0; i < PM_N_FIXED; i++) fprintf(f, " >%.0f:%ld", (double)pm_fixed_deg(i), r->turns_fixed[i]);
    fprintf(f, "\n  virtual targets %zu", nvt);
    for (size_t i = 0; i < nvt && i < 20; i++) fprintf(f, "%s%ld", i ? ", " : " at j = ", vt[i]);
    if (nvt > 20) fprintf(f, ", ...");
    fputc('\n', f);
}

int main(int argc, char **argv)
{
    const char *file = NULL, *method_s = NULL, *json_path = NULL;
    const char **sets = calloc((size_t)argc + 1, sizeof *sets);
    size_t n_sets = 0;
    if (sets == NULL) return die("%s%s", "out of memory", "");
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = NULL;
        int r;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            free(sets);
            return 0;
        }
        if (strcmp(a, "--version") == 0) {
            cli_print_version(PROG);
            free(sets);
            return 0;
        }
        if ((r = cli_opt(argc, argv, &i, "--method", &v)) != 0) {
            if (r < 0) { free(sets); return die("%s: missing value%s", a, ""); }
            if (method_s != NULL) { free(sets); return die("--method given twice%s%s", "", ""); }
            method_s = v;
        } else if ((r = cli_opt(argc, argv, &i, "--set", &v)) != 0) {
            if (r < 0) { free(sets); return die("%s: missing value%s", a, ""); }
            sets[n_sets++] = v;
        } else if ((r = cli_opt(argc, argv, &i, "--json", &v)) != 0) {
            if (r < 0) { free(sets); return die("%s: missing value%s", a, ""); }
            if (json_path != NULL) { free(sets); return die("--json given twice%s%s", "", ""); }
            if (*v == '\0') { free(sets); return die("--json: empty file name%s%s", "", ""); }
            json_path = v;
        } else if (a[0] == '-' && a[1] != '\0') {
            free(sets);
            fprintf(stderr, "%s: unknown option '%s' (see --help)\n", PROG, a);
            return 2;
        } else {
            if (file != NULL) {
                free(sets);
                return die("more than one scenario file ('%s', '%s')", file, a);
            }
            file = a;
        }
    }
    if (file == NULL) { free(sets); usage(stderr); return die("no scenario file given%s%s", "", ""); }
    if (method_s == NULL) { free(sets); return die("--method is required (traditional|gnron|conv_vt|exp_vt)%s%s", "", ""); }
    apf_method_t method;
    if (!scenario_method(method_s, &method)) {
        free(sets);
        return die("--method: unknown method '%s'%s (traditional|gnron|conv_vt|exp_vt)", method_s, "");
    }

    char err[512];
    /* the output path is checked before the run (exit 2 naming the option) */
    if (json_path != NULL && strcmp(json_path, "-") != 0 && !cli_output_ok(json_path, err, sizeof err)) {
        free(sets);
        return die("--json %s: %s", json_path, err);
    }
    scenario_t s;
    if (!scenario_load(file, &s, err, sizeof err)) {
        free(sets);
        return die("%s: %s", file, err);
    }
    for (size_t k = 0; k < n_sets; k++) {
        if (!scenario_set(&s, sets[k], err, sizeof err)) {
            free(sets);
            scenario_free(&s);
            return die("%s: %s", file, err);
        }
    }
    free(sets);
    s.planner.method = method;
    if (!scenario_check(&s, err, sizeof err)) {
        scenario_free(&s);
        return die("%s: %s", file, err);
    }

    /* the plan loop is plan_run.c (shared with navctl.Planner.plan) */
    int rc = 2;
    plan_result_t pr;
    if (!plan_run(&s, &pr)) {
        switch (pr.failure) {
        case PLAN_RUN_E_CONFIG:
            fprintf(stderr, "%s: %s: %s\n", PROG, file, navctl_status_str(pr.err));
            break;
        case PLAN_RUN_E_PLANNER:
            fprintf(stderr, "%s: %s: planner error at step %ld with %zu sensed sources: %s\n", PROG,
                    file, pr.err_j, pr.err_nsrc, navctl_status_str(pr.err));
            break;
        case PLAN_RUN_E_POINT:
            fprintf(stderr, "%s: out of memory or non-finite path point\n", PROG);
            break;
        default:
            fprintf(stderr, "%s: out of memory\n", PROG);
            break;
        }
        goto out;
    }
    const pm_result_t res = pr.metrics;

    bool to_stdout = json_path != NULL && strcmp(json_path, "-") == 0;
    if (json_path != NULL) {
        FILE *f = to_stdout ? stdout : fopen(json_path, "w");
        if (f == NULL) {
            fprintf(stderr, "%s: --json %s: %s\n", PROG, json_path, strerror(errno));
            goto out;
        }
        bool ok = write_json(f, &s, method, pr.status, &res, pr.vt, pr.nvt, pr.pts, pr.n);
        if (!to_stdout) ok = (fclose(f) == 0) && ok;
        else ok = (fflush(f) == 0) && ok;
        if (!ok) {
            fprintf(stderr, "%s: --json %s: write error\n", PROG, json_path);
            goto out;
        }
    }
    if (!to_stdout) summary(stdout, &s, method, pr.status, &res, pr.vt, pr.nvt);
    rc = (pr.status == APF_REACHED) ? 0 : 1;
out:
    plan_result_free(&pr);
    scenario_free(&s);
    return rc;
}
