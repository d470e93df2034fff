/* scenario.c - planner scenario files: load, override, validate (see scenario.h). */
#include "scenario.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "json.h"

static bool fail(char *err, size_t errlen, const char *fmt, ...)
{
    if (err != NULL && errlen > 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
    }
    return false;
}

/* ---------------------------------------------------------------- planner key table */
typedef enum { K_REAL, K_J, K_SIDE } kind_t;
typedef struct {
    const char *name;
    size_t off;  /* offset of the field in apf_config_t */
    kind_t kind;
    bool required;
} pkey_t;

#define PK(n, k, f, r) {.name = (n), .off = offsetof(apf_config_t, f), .kind = (k), .required = (r)}
static const pkey_t PKEYS[] = {
    PK("kappa", K_REAL, kappa, true),
    PK("beta", K_REAL, beta, true),
    PK("Po", K_REAL, Po, true),
    PK("step", K_REAL, step, true),
    PK("J", K_J, J, true),
    PK("alpha", K_REAL, alpha, true),
    PK("d", K_REAL, d, false),
    PK("n", K_REAL, n, false),
    PK("lm_ratio", K_REAL, lm_ratio, false),
    PK("lm_cos", K_REAL, lm_cos, false),
    PK("vt_side", K_SIDE, vt_side, false),
    PK("vt_turn_deg", K_REAL, vt_turn_deg, false),
    PK("vt_timeout", K_REAL, vt_timeout, false),
    PK("goal_tol", K_REAL, goal_tol, false),
    PK("turn_deg", K_REAL, turn_deg, false),
};
#define N_PKEYS (sizeof PKEYS / sizeof PKEYS[0])

static const pkey_t *pkey_find(const char *name)
{
    for (size_t i = 0; i < N_PKEYS; i++) {
        if (strcmp(PKEYS[i].name, name) == 0) return &PKEYS[i];
    }
    return NULL;
}

static navctl_real_t *preal(apf_config_t *c, const pkey_t *k)
{
    return (navctl_real_t *)(void *)((char *)c + k->off);
}

/* Reasons for the planner ranges (the same strings as the SIL harness's scenario.py). */
static const char *range_reason(navctl_status_t st)
{
    switch (st) {
    case NAVCTL_E_P_KAPPA: case NAVCTL_E_P_PO: case NAVCTL_E_P_STEP: case NAVCTL_E_P_APF_ALPHA:
    case NAVCTL_E_P_D: case NAVCTL_E_P_LM_RATIO: case NAVCTL_E_P_VT_TIMEOUT:
    case NAVCTL_E_P_GOAL_TOL:
        return "must be > 0";
    case NAVCTL_E_P_APF_BETA: case NAVCTL_E_P_N:
        return "must be >= 0";
    case NAVCTL_E_P_J:
        return "must be an integer in [1, 2147483647]";
    case NAVCTL_E_P_LM_COS:
        return "must be in [-1, 1]";
    case NAVCTL_E_P_TURN_DEG:
        return "must be in (0, 180)";
    case NAVCTL_E_P_VT_SIDE:
        return "must be \"ccw\" or \"cw\"";
    case NAVCTL_E_P_VT_TURN_DEG:
        return "must be a finite number";
    case NAVCTL_E_P_METHOD:
        return "must be traditional, gnron, conv_vt or exp_vt";
    case NAVCTL_E_P_DIM:
        return "must be 2 or 3";
    default:
        return navctl_status_str(st);
    }
}

/* ---------------------------------------------------------------- value checks */
static const char *TOP_KEYS[] = {"name", "dim", "start", "goal", "points", "cylinders", "planner"};
static const char *TOP_REQUIRED[] = {"name", "dim", "start", "goal", "planner"};

static bool is_num(const json_value_t *v)
{
    return v != NULL && v->type == JSON_NUMBER;
}

/* A finite number that fits the real type. */
static bool get_real(const json_value_t *v, const char *field, navctl_real_t *out, char *err,
                     size_t errlen)
{
    if (!is_num(v)) return fail(err, errlen, "%s: must be a number", field);
    if (!isfinite(v->number)) return fail(err, errlen, "%s: must be a finite number", field);
    navctl_real_t r = (navctl_real_t)v->number;
    if (!NV_ISFINITE(r)) return fail(err, errlen, "%s: must be a finite number", field);
    *out = r;
    return true;
}

/* An array of exactly n finite numbers. */
static bool get_vec(const json_value_t *v, const char *field, size_t n, navctl_real_t *out,
                    char *err, size_t errlen)
{
    if (v == NULL || v->type != JSON_ARRAY || v->n != n)
        return fail(err, errlen, "%s: must be an array of %zu numbers", field, n);
    for (size_t i = 0; i < n; i++) {
        char f[96];
        snprintf(f, sizeof f, "%s[%zu]", field, i);
        if (!get_real(v->items[i], f, &out[i], err, errlen)) return false;
    }
    return true;
}

static bool set_key_value(apf_config_t *c, const pkey_t *k, const json_value_t *v, char *err,
                          size_t errlen)
{
    char field[64];
    snprintf(field, sizeof field, "planner.%s", k->name);
    if (k->kind == K_SIDE) {
        if (v->type != JSON_STRING) return fail(err, errlen, "%s: must be \"ccw\" or \"cw\"", field);
        if (strcmp(v->string, "ccw") == 0 && v->len == 3) c->vt_side = APF_SIDE_CCW;
        else if (strcmp(v->string, "cw") == 0 && v->len == 2) c->vt_side = APF_SIDE_CW;
        else return fail(err, errlen, "%s: must be \"ccw\" or \"cw\"", field);
        return true;
    }
    if (!is_num(v)) return fail(err, errlen, "%s: must be a number", field);
    if (!isfinite(v->number)) return fail(err, errlen, "%s: must be a finite number", field);
    if (k->kind == K_J) {
        double x = v->number;
        if (x != floor(x)) return fail(err, errlen, "%s: must be an integer", field);
        if (!(x >= 1 && x <= (double)APF_J_MAX))
            return fail(err, errlen, "%s: %s", field, range_reason(NAVCTL_E_P_J));
        c->J = (long)x;
        return true;
    }
    return get_real(v, field, preal(c, k), err, errlen);
}

static bool parse_planner(const json_value_t *pl, apf_config_t *c, char *err, size_t errlen)
{
    if (pl->type != JSON_OBJECT) return fail(err, errlen, "planner: must be an object");
    for (size_t i = 0; i < pl->n; i++) {
        if (pkey_find(pl->keys[i]) == NULL)
            return fail(err, errlen, "planner.%s: unknown key", pl->keys[i]);
    }
    for (size_t i = 0; i < N_PKEYS; i++) {
        if (PKEYS[i].required && json_get(pl, PKEYS[i].name) == NULL)
            return fail(err, errlen, "planner.%s: missing required key", PKEYS[i].name);
    }
    for (size_t i = 0; i < N_PKEYS; i++) {
        const json_value_t *v = json_get(pl, PKEYS[i].name);
        if (v != NULL && !set_key_value(c, &PKEYS[i], v, err, errlen)) return false;
    }
    return true;
}

static bool parse_tree(const json_value_t *root, scenario_t *s, char *err, size_t errlen)
{
    if (root->type != JSON_OBJECT) return fail(err, errlen, "(top level): must be an object");
    for (size_t i = 0; i < root->n; i++) {
        bool known = false;
        for (size_t k = 0; k < sizeof TOP_KEYS / sizeof TOP_KEYS[0]; k++) {
            if (strcmp(root->keys[i], TOP_KEYS[k]) == 0) known = true;
        }
        if (!known) return fail(err, errlen, "%s: unknown key", root->keys[i]);
    }
    for (size_t k = 0; k < sizeof TOP_REQUIRED / sizeof TOP_REQUIRED[0]; k++) {
        if (json_get(root, TOP_REQUIRED[k]) == NULL)
            return fail(err, errlen, "%s: missing required key", TOP_REQUIRED[k]);
    }
    const json_value_t *name = json_get(root, "name");
    if (name->type != JSON_STRING || name->len == 0 || strlen(name->string) != name->len)
        return fail(err, errlen, "name: must be a non-empty string");
    const json_value_t *dim = json_get(root, "dim");
    if (!is_num(dim) || !(dim->number == 2 || dim->number == 3))
        return fail(err, errlen, "dim: must be 2 or 3");
    s->dim = (int)dim->number;
    size_t d = (size_t)s->dim;
    if (!get_vec(json_get(root, "start"), "start", d, s->start, err, errlen)) return false;
    if (!get_vec(json_get(root, "goal"), "goal", d, s->goal, err, errlen)) return false;

    const json_value_t *pts = json_get(root, "points");
    if (pts != NULL) {
        if (pts->type != JSON_ARRAY) return fail(err, errlen, "points: must be an array");
        if (pts->n > 0) {
            if (pts->n > ((size_t)-1) / (d * sizeof(navctl_real_t)))
                return fail(err, errlen, "points: too many");
            s->points = malloc(pts->n * d * sizeof(navctl_real_t));
            if (s->points == NULL) return fail(err, errlen, "points: out of memory");
        }
        for (size_t i = 0; i < pts->n; i++) {
            char f[48];
            snprintf(f, sizeof f, "points[%zu]", i);
            if (!get_vec(pts->items[i], f, d, s->points + i * d, err, errlen)) return false;
            s->n_points = i + 1;
        }
    }
    const json_value_t *cyl = json_get(root, "cylinders");
    if (cyl != NULL) {
        if (s->dim != 3) return fail(err, errlen, "cylinders: only allowed when dim is 3");
        if (cyl->type != JSON_ARRAY) return fail(err, errlen, "cylinders: must be an array");
        if (cyl->n > 0) {
            if (cyl->n > ((size_t)-1) / sizeof(scenario_cylinder_t))
                return fail(err, errlen, "cylinders: too many");
            s->cyls = malloc(cyl->n * sizeof(scenario_cylinder_t));
            if (s->cyls == NULL) return fail(err, errlen, "cylinders: out of memory");
        }
        for (size_t i = 0; i < cyl->n; i++) {
            char f[48];
            snprintf(f, sizeof f, "cylinders[%zu]", i);
            navctl_real_t v[5];
            if (!get_vec(cyl->items[i], f, 5, v, err, errlen)) return false;
            if (!(v[2] > 0)) return fail(err, errlen, "%s[2]: radius must be > 0", f);
            if (!(v[3] <= v[4])) return fail(err, errlen, "%s[4]: z1 must be >= z0", f);
            scenario_cylinder_t c = {v[0], v[1], v[2], v[3], v[4]};
            s->cyls[i] = c;
            s->n_cyls = i + 1;
        }
    }
    apf_config_default(&s->planner);
    s->planner.dim = s->dim;
    if (!parse_planner(json_get(root, "planner"), &s->planner, err, errlen)) return false;
    s->name = malloc(name->len + 1);
    if (s->name == NULL) return fail(err, errlen, "name: out of memory");
    memcpy(s->name, name->string, name->len + 1);
    return true;
}

bool scenario_parse(const char *text, size_t len, scenario_t *s, char *err, size_t errlen)
{
    if (s == NULL) return fail(err, errlen, "(internal): no scenario");
    memset(s, 0, sizeof *s);
    char jerr[200];
    json_value_t *root = json_parse(text, len, jerr, sizeof jerr);
    if (root == NULL) return fail(err, errlen, "invalid JSON: %s", jerr);
    bool ok = parse_tree(root, s, err, errlen);
    json_free(root);
    if (!ok) scenario_free(s);
    return ok;
}

bool scenario_load(const char *path, scenario_t *s, char *err, size_t errlen)
{
    if (s != NULL) memset(s, 0, sizeof *s);
    char *buf = NULL;
    size_t len = 0;
    /* capped, regular files only: /dev/zero, a FIFO or a huge file is refused, never read */
    if (!cli_read_file(path, CLI_FILE_MAX_BYTES, &buf, &len, err, errlen)) return false;
    bool ok = scenario_parse(buf, len, s, err, errlen);
    free(buf);
    return ok;
}

bool scenario_set(scenario_t *s, const char *assignment, char *err, size_t errlen)
{
    if (s == NULL || assignment == NULL) return fail(err, errlen, "--set: missing value");
    const char *eq = strchr(assignment, '=');
    if (eq == NULL) return fail(err, errlen, "--set %s: expected NAME=VALUE", assignment);
    char name[64];
    size_t nl = (size_t)(eq - assignment);
    if (nl == 0 || nl >= sizeof name) return fail(err, errlen, "--set %s: unknown planner key", assignment);
    memcpy(name, assignment, nl);
    name[nl] = '\0';
    const char *val = eq + 1;
    const pkey_t *k = pkey_find(name);
    if (k == NULL) return fail(err, errlen, "planner.%s: unknown key (--set)", name);
    if (k->kind == K_SIDE) {
        if (strcmp(val, "ccw") == 0) s->planner.vt_side = APF_SIDE_CCW;
        else if (strcmp(val, "cw") == 0) s->planner.vt_side = APF_SIDE_CW;
        else return fail(err, errlen, "planner.vt_side: must be \"ccw\" or \"cw\" (--set)");
        return true;
    }
    if (k->kind == K_J) {
        long j;
        if (!cli_parse_long(val, 1, APF_J_MAX, &j))
            return fail(err, errlen, "planner.J: must be an integer in [1, 2147483647] (--set)");
        s->planner.J = j;
        return true;
    }
    double x;
    if (!cli_parse_double(val, &x) || !NV_ISFINITE((navctl_real_t)x))
        return fail(err, errlen, "planner.%s: must be a finite number (--set)", name);
    *preal(&s->planner, k) = (navctl_real_t)x;
    return true;
}

bool scenario_check(const scenario_t *s, char *err, size_t errlen)
{
    if (s == NULL) return fail(err, errlen, "(internal): no scenario");
    navctl_status_t st = apf_validate(&s->planner, NULL);
    if (st != NAVCTL_OK) {
        const char *p = navctl_status_param(st);
        if (st == NAVCTL_E_P_METHOD || st == NAVCTL_E_P_DIM)
            return fail(err, errlen, "%s: %s", p ? p : "?", range_reason(st));
        return fail(err, errlen, "planner.%s: %s", p ? p : "?", range_reason(st));
    }
    const navctl_real_t *ends[2] = {s->start, s->goal};
    const char *names[2] = {"start", "goal"};
    for (int e = 0; e < 2; e++) {
        size_t bad = 0;
        if (!scenario_endpoint_ok(s->dim, ends[e], s->points, s->n_points, s->cyls, s->n_cyls, &bad)) {
            if (bad < s->n_points)
                return fail(err, errlen, "%s: on obstacle points[%zu] (closer than 1e-9)", names[e], bad);
            return fail(err, errlen, "%s: inside cylinders[%zu]", names[e], bad - s->n_points);
        }
    }
    return true;
}

void scenario_free(scenario_t *s)
{
    if (s == NULL) return;
    free(s->name);
    free(s->points);
    free(s->cyls);
    memset(s, 0, sizeof *s);
}

/* |X - P| over dim values (3, else 2): sqrt of the sequential sum of squares. */
static navctl_real_t point_distance(int dim, const navctl_real_t *X, const navctl_real_t *P)
{
    navctl_real_t d[3] = {X[0] - P[0], X[1] - P[1], NV_R(0.0)};
    navctl_real_t q = d[0] * d[0] + d[1] * d[1];
    if (dim == 3) {
        d[2] = X[2] - P[2];
        q = q + d[2] * d[2];
    }
    return NV_SQRT(q);
}

bool scenario_cylinder_inside(const scenario_cylinder_t *c, const navctl_real_t *X)
{
    navctl_real_t dx = X[0] - c->cx;
    navctl_real_t dy = X[1] - c->cy;
    navctl_real_t q = NV_SQRT(dx * dx + dy * dy);
    return q <= c->r && c->z0 <= X[2] && X[2] <= c->z1;
}

bool scenario_endpoint_ok(int dim, const navctl_real_t *X, const navctl_real_t *points,
                          size_t n_points, const scenario_cylinder_t *cyls, size_t n_cyls,
                          size_t *bad_index)
{
    int dn = 2;
    if (dim == 3) {
        dn = 3;
    }
    for (size_t k = 0; k < n_points; k++) {
        if (!(point_distance(dn, X, &points[k * (size_t)dn]) > SCENARIO_ENDPOINT_EPS)) {
            if (bad_index != NULL) {
                *bad_index = k;
            }
            return false;
        }
    }
    if (dn == 3) {
        for (size_t k = 0; k < n_cyls; k++) {
            if (scenario_cylinder_inside(&cyls[k], X)) {
                if (bad_index != NULL) {
                    *bad_index = n_points + k;
                }
                return false;
            }
        }
    }
    return true;
}

static const char *METHOD_NAMES[] = {"traditional", "gnron", "conv_vt", "exp_vt"};

bool scenario_method(const char *name, apf_method_t *m)
{
    for (int i = 0; i < 4; i++) {
        if (name != NULL && strcmp(name, METHOD_NAMES[i]) == 0) {
            *m = (apf_method_t)i;
            return true;
        }
    }
    return false;
}

const char *scenario_method_name(apf_method_t m)
{
    return ((int)m >= 0 && (int)m < 4) ? METHOD_NAMES[m] : "?";
}
