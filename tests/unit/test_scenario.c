/* test_scenario.c - cmocka tests of the strict JSON parser and the scenario loader
 * (firmware/ports/linux/json, scenario). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "json.h"
#include "geometry.h"
#include "scenario.h"

/* ------------------------------------------------------------------ JSON */
static json_value_t *ok_json(const char *t)
{
    char err[200];
    json_value_t *v = json_parse(t, strlen(t), err, sizeof err);
    if (v == NULL) {
        print_error("rejected valid JSON %s: %s\n", t, err);
        fail();
    }
    return v;
}

static void bad_json(const char *t, const char *reason)
{
    char err[200];
    json_value_t *v = json_parse(t, strlen(t), err, sizeof err);
    if (v != NULL) {
        json_free(v);
        print_error("accepted invalid JSON: %s\n", t);
        fail();
    }
    if (strstr(err, reason) == NULL) {
        print_error("JSON %s: message '%s' lacks '%s'\n", t, err, reason);
        fail();
    }
}

static void test_json_values(void **st)
{
    (void)st;
    json_value_t *v = ok_json(" {\"a\": [1, -2.5e3, 0.125, true, false, null, \"x\\u00e9\\n\"], \"b\": {}} ");
    assert_int_equal(v->type, JSON_OBJECT);
    const json_value_t *a = json_get(v, "a");
    assert_non_null(a);
    assert_int_equal(a->n, 7);
    assert_true(a->items[0]->number == 1.0);
    assert_true(a->items[1]->number == -2500.0);
    assert_true(a->items[2]->number == 0.125);
    assert_true(a->items[3]->boolean);
    assert_int_equal(a->items[5]->type, JSON_NULL);
    assert_string_equal(a->items[6]->string, "x\xc3\xa9\n");
    assert_int_equal(json_get(v, "b")->type, JSON_OBJECT);
    assert_null(json_get(v, "c"));
    json_free(v);
}

static void test_json_number_rounding(void **st)
{
    (void)st;
    json_value_t *v = ok_json("[0.1, 4.1414213562373092, 1e400, -1e400, 5e-324]");
    assert_true(v->items[0]->number == 0.1);
    assert_true(v->items[1]->number == 4.141421356237309);
    assert_true(isinf(v->items[2]->number) && v->items[2]->number > 0);
    assert_true(isinf(v->items[3]->number) && v->items[3]->number < 0);
    assert_true(v->items[4]->number > 0);
    json_free(v);
}

static void test_json_nan_tokens_are_numbers(void **st)
{
    (void)st;
    json_value_t *v = ok_json("[NaN, Infinity, -Infinity]");
    assert_true(isnan(v->items[0]->number));
    assert_true(isinf(v->items[1]->number));
    assert_true(v->items[2]->number < 0);
    json_free(v);
}

static void test_json_surrogates(void **st)
{
    (void)st;
    json_value_t *v = ok_json("\"\\ud83d\\ude00\"");
    assert_string_equal(v->string, "\xf0\x9f\x98\x80");
    json_free(v);
    bad_json("\"\\ud83d\"", "surrogate");
    bad_json("\"\\ude00\"", "surrogate");
}

static void test_json_strictness(void **st)
{
    (void)st;
    bad_json("[1, 2,]", "unexpected");
    bad_json("{\"a\": 1,}", "key");
    bad_json("{\"a\": 1, \"a\": 2}", "duplicate key");
    bad_json("[01]", "',' or ']'");
    bad_json("[1.]", "digit expected");
    bad_json("[1e]", "digit expected");
    bad_json("[+1]", "unexpected");
    bad_json("[.5]", "unexpected");
    bad_json("\"a\tb\"", "control character");
    bad_json("\"abc", "unterminated");
    bad_json("[1] 2", "extra data");
    bad_json("", "end of input");
    bad_json("// c\n{}", "unexpected");
    bad_json("{'a': 1}", "key");
    bad_json("[nan]", "unexpected");
    bad_json("\"\\x\"", "bad escape");
    bad_json("{\"a\" 1}", "':'");
    bad_json("[tru]", "unexpected");
}

static void test_json_depth_limit(void **st)
{
    (void)st;
    char deep[2 * (JSON_MAX_DEPTH + 2) + 1];
    size_t n = JSON_MAX_DEPTH + 2;
    for (size_t i = 0; i < n; i++) {
        deep[i] = '[';
        deep[n + i] = ']';
    }
    deep[2 * n] = '\0';
    bad_json(deep, "nesting");
    deep[0] = ' ';
    deep[2 * n - 1] = ' ';
    deep[1] = ' ';
    deep[2 * n - 2] = ' ';
    json_free(ok_json(deep));
}

static void test_json_error_position(void **st)
{
    (void)st;
    bad_json("{\n  \"a\": [1,\n   x]}", "line 3 column 4");
}

/* ------------------------------------------------------------------ scenarios */
#define GOOD2                                                                                  \
    "{\"name\": \"t\", \"dim\": 2, \"start\": [4, 4], \"goal\": [10, 10],"                    \
    " \"points\": [[6, 9], [7, 8]],"                                                           \
    " \"planner\": {\"kappa\": 50, \"beta\": 5, \"Po\": 1.5, \"step\": 0.2, \"J\": 600, \"alpha\": 0.3"

static bool parse(const char *t, scenario_t *s, char *err, size_t n)
{
    return scenario_parse(t, strlen(t), s, err, n);
}

/* Expects text t to be rejected (by parse, or by check) with a message starting with field. */
static void rejected(const char *t, const char *field)
{
    scenario_t s;
    char err[300] = "";
    bool ok = parse(t, &s, err, sizeof err);
    if (ok) {
        s.planner.method = APF_EXP_VT;
        ok = scenario_check(&s, err, sizeof err);
        scenario_free(&s);
    }
    if (ok) {
        print_error("accepted: %s\n", t);
        fail();
    }
    if (strncmp(err, field, strlen(field)) != 0 || err[strlen(field)] != ':') {
        print_error("message '%s' does not name '%s'\n", err, field);
        fail();
    }
}

static void test_scenario_good(void **st)
{
    (void)st;
    scenario_t s;
    char err[300];
    assert_true(parse(GOOD2 "}}", &s, err, sizeof err));
    assert_string_equal(s.name, "t");
    assert_int_equal(s.dim, 2);
    assert_int_equal(s.n_points, 2);
    assert_true(s.points[2] == 7.0 && s.points[3] == 8.0);
    assert_true(s.planner.kappa == 50 && s.planner.J == 600);
    assert_true(isnan(s.planner.d) && isnan(s.planner.goal_tol));
    assert_true(scenario_check(&s, err, sizeof err));
    apf_config_t r;
    assert_int_equal(apf_validate(&s.planner, &r), NAVCTL_OK);
    assert_true(r.d == 1.5 && r.goal_tol == 0.2);
    const double X[2] = {6, 8};
    assert_true(geom_clearance(&s, X) == 1.0); /* both points at distance 1 */
    scenario_free(&s);
}

static void test_scenario_3d_good(void **st)
{
    (void)st;
    const char *t = "{\"name\": \"c\", \"dim\": 3, \"start\": [10, 10, 0], \"goal\": [180, 120, 20],"
                    " \"cylinders\": [[50, 38, 10, 0, 60]],"
                    " \"planner\": {\"kappa\": 0.04, \"beta\": 0.1, \"Po\": 30, \"step\": 2, \"J\": 1000,"
                    " \"alpha\": 0.03, \"vt_side\": \"cw\", \"d\": 5}}";
    scenario_t s;
    char err[300];
    assert_true(parse(t, &s, err, sizeof err));
    assert_int_equal(s.n_cyls, 1);
    assert_true(s.cyls[0].r == 10 && s.cyls[0].z1 == 60);
    assert_int_equal(s.planner.vt_side, APF_SIDE_CW);
    assert_true(s.planner.d == 5);
    assert_true(scenario_check(&s, err, sizeof err));
    const double X[3] = {50, 58, 30};
    assert_true(geom_clearance(&s, X) == 10.0);
    scenario_free(&s);
}

static void test_scenario_missing_keys(void **st)
{
    (void)st;
    rejected("{\"dim\": 2, \"start\": [4, 4], \"goal\": [1, 1], \"planner\": {}}", "name");
    rejected("{\"name\": \"t\", \"dim\": 2, \"goal\": [1, 1], \"planner\": {}}", "start");
    rejected("{\"name\": \"t\", \"dim\": 2, \"start\": [4, 4], \"goal\": [1, 1]}", "planner");
    rejected("{\"name\": \"t\", \"dim\": 2, \"start\": [4, 4], \"goal\": [1, 1], \"planner\": "
             "{\"kappa\": 1, \"beta\": 1, \"Po\": 1, \"step\": 1, \"alpha\": 1}}", "planner.J");
}

static void test_scenario_unknown_keys(void **st)
{
    (void)st;
    rejected(GOOD2 "}, \"obstacles\": []}", "obstacles");
    rejected(GOOD2 ", \"kapa\": 3}}", "planner.kapa");
    rejected(GOOD2 ", \"method\": \"gnron\"}}", "planner.method");
}

static void test_scenario_wrong_dimension(void **st)
{
    (void)st;
    rejected("{\"name\": \"t\", \"dim\": 2, \"start\": [4, 4, 0], \"goal\": [10, 10],"
             " \"planner\": {}}", "start");
    rejected("{\"name\": \"t\", \"dim\": 2, \"start\": [4, 4], \"goal\": [10, 10],"
             " \"points\": [[1, 2], [1, 2, 3]], \"planner\": {}}", "points[1]");
    rejected("{\"name\": \"t\", \"dim\": 4, \"start\": [4, 4], \"goal\": [10, 10], \"planner\": {}}", "dim");
    rejected("{\"name\": \"t\", \"dim\": 2.5, \"start\": [4, 4], \"goal\": [10, 10], \"planner\": {}}", "dim");
    rejected(GOOD2 "}, \"cylinders\": [[1, 2, 3, 0, 1]]}", "cylinders");
    rejected("{\"name\": \"c\", \"dim\": 3, \"start\": [0, 0, 0], \"goal\": [1, 1, 1],"
             " \"cylinders\": [[5, 5, 1, 0]], \"planner\": {}}", "cylinders[0]");
}

static void test_scenario_nonfinite(void **st)
{
    (void)st;
    rejected(GOOD2 ", \"d\": NaN}}", "planner.d");
    rejected("{\"name\": \"t\", \"dim\": 2, \"start\": [4, Infinity], \"goal\": [10, 10],"
             " \"planner\": {}}", "start[1]");
    rejected("{\"name\": \"t\", \"dim\": 2, \"start\": [4, 4], \"goal\": [10, 10],"
             " \"points\": [[1, 1e999]], \"planner\": {}}", "points[0][1]");
}

static void test_scenario_wrong_types(void **st)
{
    (void)st;
    rejected("{\"name\": 3, \"dim\": 2, \"start\": [4, 4], \"goal\": [1, 1], \"planner\": {}}", "name");
    rejected(GOOD2 ", \"vt_side\": \"left\"}}", "planner.vt_side");
    rejected(GOOD2 ", \"n\": \"2\"}}", "planner.n");
    rejected(GOOD2 ", \"lm_cos\": true}}", "planner.lm_cos");
    rejected("[]", "(top level)");
    rejected("{\"name\": \"t\", \"dim\": 2, \"start\": [4, 4], \"goal\": [10, 10],"
             " \"points\": 5, \"planner\": {}}", "points");
}

static void test_scenario_invalid_parameters(void **st)
{
    (void)st;
    rejected(GOOD2 ", \"lm_cos\": -1.5}}", "planner.lm_cos");
    rejected(GOOD2 ", \"turn_deg\": 180}}", "planner.turn_deg");
    rejected(GOOD2 ", \"goal_tol\": 0}}", "planner.goal_tol");
#define NOJ                                                                                    \
    "{\"name\": \"t\", \"dim\": 2, \"start\": [4, 4], \"goal\": [10, 10], \"planner\":"        \
    " {\"kappa\": 1, \"beta\": 5, \"Po\": 1.5, \"step\": 0.2, \"alpha\": 0.3, "
    rejected(NOJ "\"J\": 1.5}}", "planner.J");
    rejected(NOJ "\"J\": 0}}", "planner.J");
    rejected(NOJ "\"J\": 1e10}}", "planner.J");
    rejected("{\"name\": \"t\", \"dim\": 2, \"start\": [4, 4], \"goal\": [10, 10], \"planner\":"
             " {\"kappa\": 0, \"beta\": 5, \"Po\": 1.5, \"step\": 0.2, \"J\": 600, \"alpha\": 0.3}}",
             "planner.kappa");
    rejected("{\"name\": \"c\", \"dim\": 3, \"start\": [0, 0, 0], \"goal\": [1, 1, 1],"
             " \"cylinders\": [[5, 5, 0, 0, 1]], \"planner\": {}}", "cylinders[0][2]");
}

static void test_scenario_start_goal_on_obstacle(void **st)
{
    (void)st;
    rejected("{\"name\": \"t\", \"dim\": 2, \"start\": [6, 9], \"goal\": [10, 10],"
             " \"points\": [[6, 9]], \"planner\": {\"kappa\": 1, \"beta\": 1, \"Po\": 1,"
             " \"step\": 1, \"J\": 1, \"alpha\": 1}}", "start");
    rejected("{\"name\": \"t\", \"dim\": 2, \"start\": [4, 4], \"goal\": [6, 9.0000000001],"
             " \"points\": [[6, 9]], \"planner\": {\"kappa\": 1, \"beta\": 1, \"Po\": 1,"
             " \"step\": 1, \"J\": 1, \"alpha\": 1}}", "goal");
    rejected("{\"name\": \"c\", \"dim\": 3, \"start\": [5, 5, 1], \"goal\": [100, 100, 1],"
             " \"cylinders\": [[5, 6, 1, 0, 1]], \"planner\": {\"kappa\": 1, \"beta\": 1, \"Po\": 1,"
             " \"step\": 1, \"J\": 1, \"alpha\": 1}}", "start");
}

static void test_scenario_set(void **st)
{
    (void)st;
    scenario_t s;
    char err[300];
    assert_true(parse(GOOD2 "}}", &s, err, sizeof err));
    assert_true(scenario_set(&s, "kappa=12.5", err, sizeof err));
    assert_true(s.planner.kappa == 12.5);
    assert_true(scenario_set(&s, "J=7", err, sizeof err));
    assert_int_equal(s.planner.J, 7);
    assert_true(scenario_set(&s, "vt_side=cw", err, sizeof err));
    assert_int_equal(s.planner.vt_side, APF_SIDE_CW);
    assert_true(scenario_set(&s, "d=0.5", err, sizeof err));
    assert_false(scenario_set(&s, "kappa=abc", err, sizeof err));
    assert_non_null(strstr(err, "planner.kappa"));
    assert_false(scenario_set(&s, "kappa=nan", err, sizeof err));
    assert_false(scenario_set(&s, "J=1.5", err, sizeof err));
    assert_non_null(strstr(err, "planner.J"));
    assert_false(scenario_set(&s, "nope=1", err, sizeof err));
    assert_non_null(strstr(err, "planner.nope"));
    assert_false(scenario_set(&s, "kappa", err, sizeof err));
    assert_true(scenario_set(&s, "beta=-1", err, sizeof err)); /* range checked later */
    s.planner.method = APF_GNRON;
    assert_false(scenario_check(&s, err, sizeof err));
    assert_non_null(strstr(err, "planner.beta"));
    scenario_free(&s);
}

static void test_scenario_methods(void **st)
{
    (void)st;
    apf_method_t m;
    assert_true(scenario_method("exp_vt", &m));
    assert_int_equal(m, APF_EXP_VT);
    assert_true(scenario_method("traditional", &m));
    assert_int_equal(m, APF_TRADITIONAL);
    assert_false(scenario_method("exp", &m));
    assert_string_equal(scenario_method_name(APF_CONV_VT), "conv_vt");
}

static void test_scenario_missing_file(void **st)
{
    (void)st;
    scenario_t s;
    char err[300];
    assert_false(scenario_load("/nonexistent/x.json", &s, err, sizeof err));
    assert_non_null(strstr(err, "cannot read file"));
    scenario_free(&s); /* zeroed: harmless */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_json_values),
        cmocka_unit_test(test_json_number_rounding),
        cmocka_unit_test(test_json_nan_tokens_are_numbers),
        cmocka_unit_test(test_json_surrogates),
        cmocka_unit_test(test_json_strictness),
        cmocka_unit_test(test_json_depth_limit),
        cmocka_unit_test(test_json_error_position),
        cmocka_unit_test(test_scenario_good),
        cmocka_unit_test(test_scenario_3d_good),
        cmocka_unit_test(test_scenario_missing_keys),
        cmocka_unit_test(test_scenario_unknown_keys),
        cmocka_unit_test(test_scenario_wrong_dimension),
        cmocka_unit_test(test_scenario_nonfinite),
        cmocka_unit_test(test_scenario_wrong_types),
        cmocka_unit_test(test_scenario_invalid_parameters),
        cmocka_unit_test(test_scenario_start_goal_on_obstacle),
        cmocka_unit_test(test_scenario_set),
        cmocka_unit_test(test_scenario_methods),
        cmocka_unit_test(test_scenario_missing_file),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
