/* world_cli.c - options and set-up of the C world plants (see world_cli.h). */
#include "world_cli.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int usage(const world_cli_t *o, FILE *f, int code)
{
    const bool mec = o->kind == WORLD_MECANUM;
    fprintf(f, "usage: %s SCENARIO.json [options]\n", o->prog);
    if (mec)
        fprintf(f, "The mecanum robot plant of the navigation SIL (C twin of sil/plants/mecanum%s.py: the "
                "same model and bits)\nas %s process answering navctl-node --mode navigate%s.\n",
                o->can ? "_can" : "", o->can ? "a CAN FD" : "an LCM", o->can ? " --transport can" : "");
    else
        fprintf(f, "The robot plant of the planner SIL (C twin of sil/plants/robot%s.py: the same world "
                "model and bits)\nas %s process answering navctl-node --mode plan%s.\n",
                o->can ? "_can" : "", o->can ? "a CAN FD" : "an LCM", o->can ? " --transport can" : "");
    fprintf(f,
        "  --set NAME=VALUE             planner key override (as navctl-plan; Po is the default\n"
        "                               sensing radius); repeatable\n"
        "  --sense-radius R             sensing radius (default Po)\n");
    if (mec)
        fprintf(f,
        "  --param NAME=VALUE           plant parameter (T n_sub m0 dm payload_lap kp kd d0 a_max G\n"
        "                               c_xy c_yx b Fc); repeatable\n"
        "  --K N --laps N               hashed with --experiment-id (default 200, 20)\n");
    else
        fprintf(f, "  --step-us N                  simulated time per step, microseconds (default 1000)\n");
    fprintf(f, "  --experiment-id ID           (default empty)\n");
    if (o->can)
        fprintf(f, "  --ifname NAME                CAN FD interface (default vcan0)\n"
                   "  --can-profile fd|classic     CAN FD frames (default) or classic CAN parts\n"
                   "  --log FILE                   the plant's own candump -L log\n");
    else
        fprintf(f, "  --lcm-url URL                (default: LCM's, inside a private namespace only)\n"
                   "  --log FILE                   the plant's own LCM event log\n"
                   "  --bin DIR                    accepted and ignored (the Python plant's option)\n");
    fprintf(f,
        "  --timeout-ms N               node lost after N ms without a request (default 10000)\n"
        "  --start-timeout-ms N         wait this long for the first request (default 30000)\n"
        "  --ready-file FILE            create FILE once ready (a launcher waits for it)\n"
        "  --help, --version\n"
        "exit status: 0 stopped by the node, 2 bad option or scenario, 4 node lost,\n"
        "             5 transport error, 6 configuration mismatch\n");
    return code;
}

static bool parse_long(const char *s, long lo, long hi, long *out)
{
    char *end = NULL;
    errno = 0;
    const long v = strtol(s, &end, 10);
    if (s[0] == '\0' || *end != '\0' || errno != 0 || v < lo || v > hi) return false;
    *out = v;
    return true;
}

int world_cli_parse(world_cli_t *o, world_kind_t kind, bool can, const char *prog, int argc, char **argv)
{
    memset(o, 0, sizeof *o);
    o->kind = kind;
    o->can = can;
    o->prog = prog;
    o->experiment_id = "";
    o->step_us = 1000;
    o->K = 200;
    o->laps = 20;
    o->ifname = "vcan0";
    o->can_profile = "fd";
    o->timeout_us = 10000000;
    o->start_timeout_us = 30000000;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            (void)usage(o, stdout, 0);
            return 1;
        }
        if (strcmp(a, "--version") == 0) {
            printf("%s %s\n", prog, NAVCTL_VERSION_STR);
            return 1;
        }
        if (strncmp(a, "--", 2) != 0) {
            if (o->scenario_path != NULL) {
                fprintf(stderr, "%s: unexpected argument: %s\n", prog, a);
                return usage(o, stderr, 2);
            }
            o->scenario_path = a;
            continue;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "%s: unknown option or missing value: %s\n", prog, a);
            return usage(o, stderr, 2);
        }
        const char *v = argv[++i];
        long l = 0;
        bool ok = true;
        const bool mec = kind == WORLD_MECANUM;
        if (strcmp(a, "--set") == 0 || (mec && strcmp(a, "--param") == 0)) {
            const bool set = a[2] == 's';
            size_t *n = set ? &o->n_sets : &o->n_params;
            if (*n >= WORLD_CLI_SETS_MAX || strchr(v, '=') == NULL) ok = false;
            else (set ? o->sets : o->params)[(*n)++] = v;
        } else if (strcmp(a, "--sense-radius") == 0) {
            char *end = NULL;
            o->sense_radius = strtod(v, &end);
            o->have_radius = true;
            ok = v[0] != '\0' && *end == '\0';
        } else if (strcmp(a, "--experiment-id") == 0) o->experiment_id = v;
        else if (!mec && strcmp(a, "--step-us") == 0) { ok = parse_long(v, 1, 1000000000L, &l); o->step_us = l; }
        else if (mec && strcmp(a, "--K") == 0) { ok = parse_long(v, 1, 1000000000L, &l); o->K = l; }
        else if (mec && strcmp(a, "--laps") == 0) { ok = parse_long(v, 1, 1000000000L, &l); o->laps = l; }
        else if (!can && strcmp(a, "--lcm-url") == 0) o->url = v;
        else if (!can && strcmp(a, "--bin") == 0) { /* the Python plant's: ignored */ }
        else if (can && strcmp(a, "--ifname") == 0) o->ifname = v;
        else if (can && strcmp(a, "--can-profile") == 0) {
            o->can_profile = v;
            ok = strcmp(v, "fd") == 0 || strcmp(v, "classic") == 0;
        }
        else if (strcmp(a, "--log") == 0) o->log_path = v;
        else if (strcmp(a, "--ready-file") == 0) o->ready_file = v;
        else if (strcmp(a, "--timeout-ms") == 0) { ok = parse_long(v, 1, 3600000L, &l); o->timeout_us = (int64_t)l * 1000; }
        else if (strcmp(a, "--start-timeout-ms") == 0) { ok = parse_long(v, 1, 3600000L, &l); o->start_timeout_us = (int64_t)l * 1000; }
        else {
            fprintf(stderr, "%s: unknown option: %s\n", prog, a);
            return usage(o, stderr, 2);
        }
        if (!ok) {
            fprintf(stderr, "%s: invalid value for %s: %s\n", prog, a, v);
            return 2;
        }
    }
    if (o->scenario_path == NULL) {
        fprintf(stderr, "%s: the scenario file is required\n", prog);
        return usage(o, stderr, 2);
    }
    if (o->have_radius && !(isfinite(o->sense_radius) && o->sense_radius > 0)) {
        fprintf(stderr, "%s: %s: --sense-radius must be > 0 and finite\n", prog, o->scenario_path);
        return 2;
    }
    return 0;
}

bool world_plant_setup(world_plant_t *w, const world_cli_t *o, const char *who, plant_send_fn send, void *tx)
{
    char err[512];
    memset(w, 0, sizeof *w);
    w->kind = o->kind;
    if (!scenario_load(o->scenario_path, &w->scn, err, sizeof err)) {
        fprintf(stderr, "%s: %s: %s\n", who, o->scenario_path, err);
        return false;
    }
    for (size_t i = 0; i < o->n_sets; i++) {
        if (!scenario_set(&w->scn, o->sets[i], err, sizeof err)) {
            fprintf(stderr, "%s: %s: %s\n", who, o->scenario_path, err);
            return false;
        }
    }
    if (!scenario_check(&w->scn, err, sizeof err)) {
        fprintf(stderr, "%s: %s: %s\n", who, o->scenario_path, err);
        return false;
    }
    const navctl_real_t radius = o->have_radius ? (navctl_real_t)o->sense_radius : w->scn.planner.Po;
    char text[PLANT_SERVER_TEXT_MAX];
    if (o->kind == WORLD_ROBOT) {
        robot_plant_init(&w->robot, &w->scn, radius);
        if (!robot_plant_config_text(&w->robot, o->experiment_id, text, sizeof text) ||
            !plant_server_init(&w->server, &robot_plant_physics, &w->robot, send, tx, who,
                               ". Node and plant must be started with the same dim, start, goal "
                               "and experiment id. Stopping.", text, o->step_us, true)) {
            fprintf(stderr, "%s: experiment id too long\n", who);
            return false;
        }
        return true;
    }
    if (w->scn.dim != 2) {
        fprintf(stderr, "%s: %s: dim: the mecanum plant is 2D\n", who, o->scenario_path);
        return false;
    }
    mecanum_params_t p;
    mecanum_params_default(&p);
    for (size_t i = 0; i < o->n_params; i++) {
        if (!mecanum_params_set(&p, o->params[i], err, sizeof err)) {
            fprintf(stderr, "%s: %s: %s\n", who, o->scenario_path, err);
            return false;
        }
    }
    if (!mecanum_params_check(&p, err, sizeof err)) {
        fprintf(stderr, "%s: %s: %s\n", who, o->scenario_path, err);
        return false;
    }
    mecanum_plant_init(&w->mecanum, &w->scn, &p, radius);
    if (!mecanum_plant_config_text(&w->mecanum, o->K, o->laps, o->experiment_id, text, sizeof text) ||
        !plant_server_init(&w->server, &mecanum_plant_physics, &w->mecanum, send, tx, who, "", text,
                           mecanum_plant_step_us(&p), false)) {
        fprintf(stderr, "%s: experiment id too long\n", who);
        return false;
    }
    return true;
}

void world_plant_free(world_plant_t *w)
{
    scenario_free(&w->scn);
}

void world_plant_exit_line(const world_plant_t *w, const char *who, int code, const char *extra)
{
    const plant_server_counts_t *c = &w->server.counts;
    fprintf(stderr, "%s: exit %d rx %" PRIu32 " tx %" PRIu32 " duplicates %" PRIu32 " stale %" PRIu32
            " unexpected %" PRIu32 " malformed %" PRIu32 "%s", who, code, c->rx, c->tx, c->duplicates,
            c->stale, c->unexpected, c->malformed, extra);
    if (w->kind == WORLD_ROBOT)
        fprintf(stderr, " moves %" PRIu32 " collisions %" PRIu32 " over_capacity %" PRIu32 "\n",
                w->robot.moves, w->robot.collisions, w->robot.over_capacity);
    else
        fprintf(stderr, " queries %" PRIu32 " steps %" PRIu32 " laps %" PRIu32 " collisions %" PRIu32
                " safe_commands %" PRIu32 "\n", w->mecanum.queries, w->mecanum.steps, w->mecanum.laps,
                w->mecanum.collisions, w->mecanum.safe_commands);
}
