/*
 * node_nav_mode.c - `navctl-node --mode navigate`: plan with the APF against the plant's map
 * (firmware/loop/node_plan through firmware/loop/node_nav), then drive the plan with two
 * ILC-MFAC channels (or, with --form, a SPEC 6 controller: one 2 x 2 MIMO for both axes, or
 * one per axis; firmware/loop/node_nav_family) over N laps, in lockstep with the mecanum robot plant over LCM
 * (lcm_port.c: subscriptions, codecs, event log) or, with --transport can, CAN FD frames over
 * SocketCAN (can_plan_port.c bound for navigation: can_plan_frames.h, can_nav_frames.h). Exit: 0 done, 1 plan did not reach the goal, 2 bad option or
 * configuration, 3 tracker error, 4 plant lost, 5 transport error (or interrupted),
 * 6 configuration mismatch, 7 safety stop (clearance below the margin or collision).
 */
#include "node_nav_mode.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_plan_port.h"
#include "can_port.h"
#include "channels.h"
#include "cli.h"
#include "lcm_port.h"
#include "node_common.h"
#include "node_nav.h"
#include "node_nav_family.h"
#include "scenario.h"

static node_nav_t g_nav; /* ~300 kB: static storage, owned by this port */
static can_port_t g_can; /* --transport can */
static can_plan_port_t g_can_nav; /* its framing (planner phase assembler, NavState) */

typedef struct {
    node_cli_t cli;       /* the options the modes share (node_common.h) */
    char config_text[768];
} nav_opts_t;

/* ---------------------------------------------------------------- the controller's options */

#define FORM_CFDL (-1) /* the family's forms are mfacf_form_t (>= 0) */

typedef struct {
    int form;             /* FORM_CFDL or mfacf_form_t */
    long L, Ly, Lu, m;
    bool L_g, Ly_g, Lu_g, m_g, q_g, phi_max_g;
    double q, phi_max;
    navctl_real_t rho_vec[MFACF_PHI_MAX_ENTRIES + 1u], phi_init[MFACF_PHI_MAX_ENTRIES + 1u],
        Phi1[MFACF_PHI_MAX_ENTRIES + 1u];
    uint32_t rho_vec_n, phi_init_n, Phi1_n;
} nav_form_opts_t;

static const char *form_name(int form)
{
    switch (form) {
    case MFACF_FORM_PFDL: return "pfdl";
    case MFACF_FORM_FFDL: return "ffdl";
    case MFACF_FORM_MIMO: return "mimo";
    default: return "cfdl";
    }
}

static int bad_param(const char *param, const char *why, const char *arg)
{
    fprintf(stderr, "navctl-node: invalid parameter %s (%s)%s%s\n", param, why, arg ? ": " : "",
            arg ? arg : "");
    fprintf(stderr, "(navctl-node --mode navigate --help lists the options)\n");
    return -1;
}

/* "a,b,..." (finite numbers, at most cap) into v; false if malformed or too many. */
static bool parse_list(const char *s, navctl_real_t *v, uint32_t cap, uint32_t *n)
{
    char buf[64];
    uint32_t count = 0u;
    const char *p = s;
    for (;;) {
        const char *c = strchr(p, ',');
        const size_t len = c ? (size_t)(c - p) : strlen(p);
        if (len == 0u || len >= sizeof buf || count >= cap) return false;
        memcpy(buf, p, len);
        buf[len] = '\0';
        double d;
        if (!cli_parse_double(buf, &d)) return false;
        v[count++] = (navctl_real_t)d;
        if (c == NULL) break;
        p = c + 1;
    }
    *n = count;
    return true;
}

/* One controller option at argv[*i]: 1 taken, 0 not one, -1 bad (message printed). */
static int opt_form(int argc, char **argv, int *i, nav_form_opts_t *f)
{
    struct { const char *name; long *dst; bool *given; } ints[] = {
        { "--L", &f->L, &f->L_g }, { "--Ly", &f->Ly, &f->Ly_g }, { "--Lu", &f->Lu, &f->Lu_g },
        { "--m", &f->m, &f->m_g },
    };
    struct { const char *name; const char *param; navctl_real_t *dst; uint32_t *n; } lists[] = {
        { "--rho-vec", "rho_vec", f->rho_vec, &f->rho_vec_n },
        { "--phi-init", "phi_init", f->phi_init, &f->phi_init_n },
        { "--Phi1", "Phi1", f->Phi1, &f->Phi1_n },
    };
    struct { const char *name; const char *param; double *dst; bool *given; } reals[] = {
        { "--q", "q", &f->q, &f->q_g }, { "--phi-max", "phi_max", &f->phi_max, &f->phi_max_g },
    };
    const char *v = NULL;
    int r;
    for (size_t j = 0; j < sizeof ints / sizeof ints[0]; ++j) {
        if ((r = cli_opt(argc, argv, i, ints[j].name, &v)) == 0) continue;
        if (r < 0) return bad_param(ints[j].name + 2, "missing value", NULL);
        if (!cli_parse_long(v, 0, 1000000L, ints[j].dst))
            return bad_param(ints[j].name + 2, "an integer; SPEC 6.7", v);
        *ints[j].given = true;
        return 1;
    }
    for (size_t j = 0; j < sizeof lists / sizeof lists[0]; ++j) {
        if ((r = cli_opt(argc, argv, i, lists[j].name, &v)) == 0) continue;
        if (r < 0) return bad_param(lists[j].param, "missing value", NULL);
        if (!parse_list(v, lists[j].dst, MFACF_PHI_MAX_ENTRIES + 1u, lists[j].n))
            return bad_param(lists[j].param, "comma-separated finite numbers; SPEC 6.7", v);
        return 1;
    }
    for (size_t j = 0; j < sizeof reals / sizeof reals[0]; ++j) {
        if ((r = cli_opt(argc, argv, i, reals[j].name, &v)) == 0) continue;
        if (r < 0) return bad_param(reals[j].param, "missing value", NULL);
        if (!cli_parse_double(v, reals[j].dst))
            return bad_param(reals[j].param, "not a finite number", v);
        *reals[j].given = true;
        return 1;
    }
    if ((r = cli_opt(argc, argv, i, "--form", &v)) == 0) return 0;
    if (r < 0) return bad_param("form", "missing value", NULL);
    if (strcmp(v, "cfdl") == 0) f->form = FORM_CFDL;
    else if (strcmp(v, "pfdl") == 0) f->form = MFACF_FORM_PFDL;
    else if (strcmp(v, "ffdl") == 0) f->form = MFACF_FORM_FFDL;
    else if (strcmp(v, "mimo") == 0) f->form = MFACF_FORM_MIMO;
    else return bad_param("form", "cfdl|pfdl|ffdl|mimo", v);
    return 1;
}

/* The message of a refused parameter (the family's texts for its codes); NODE_EXIT_USAGE. */
static int family_invalid(navctl_status_t s, const char *param)
{
    if (s == NAVCTL_E_P_M && param != NULL && strcmp(param, "m") == 0) {
        fprintf(stderr, "navctl-node: invalid parameter m (mimo in navigation: 2 for one 2 x 2 "
                "controller, 1 for one 1 x 1 controller per axis)\n");
        return NODE_EXIT_USAGE;
    }
    const char *text = mfacf_status_str(s);
    if (param != NULL && strstr(text, param) != NULL) fprintf(stderr, "navctl-node: %s\n", text);
    else fprintf(stderr, "navctl-node: invalid parameter %s: %s\n", param ? param : "?", text);
    return NODE_EXIT_USAGE;
}

/* Copies a parsed vector into the family configuration; more values than the vector holds
 * give a count that mfacf_validate refuses, naming the parameter. */
static void put_vec(navctl_real_t *dst, uint32_t *dst_n, uint32_t cap, const navctl_real_t *src,
                    uint32_t n)
{
    for (uint32_t i = 0u; i < cap; ++i) dst[i] = i < n ? src[i] : NV_R(0.0);
    *dst_n = n > cap ? cap + 1u : n;
}

/* The controller of the options into cfg (the family's when --form is not cfdl or --q is
 * given); 0, or NODE_EXIT_USAGE with the parameter named (SPEC 6.7). */
static int apply_form(const nav_form_opts_t *f, node_nav_config_t *cfg)
{
    const bool siso = f->form == MFACF_FORM_PFDL || f->form == MFACF_FORM_FFDL;
    const struct { const char *param; bool given; bool used; } uses[] = {
        { "L", f->L_g, f->form == MFACF_FORM_PFDL },
        { "Ly", f->Ly_g, f->form == MFACF_FORM_FFDL },
        { "Lu", f->Lu_g, f->form == MFACF_FORM_FFDL },
        { "m", f->m_g, f->form == MFACF_FORM_MIMO },
        { "rho_vec", f->rho_vec_n > 0u, siso },
        { "phi_init", f->phi_init_n > 0u, siso },
        { "Phi1", f->Phi1_n > 0u, f->form == MFACF_FORM_MIMO },
        { "phi_max", f->phi_max_g, f->form == MFACF_FORM_MIMO },
    };
    for (size_t j = 0; j < sizeof uses / sizeof uses[0]; ++j) {
        if (uses[j].given && !uses[j].used) {
            fprintf(stderr, "navctl-node: invalid parameter %s: not used by --form %s (SPEC 6.7)\n",
                    uses[j].param, form_name(f->form));
            return NODE_EXIT_USAGE;
        }
    }
    if (f->form == FORM_CFDL && !f->q_g) {
        cfg->ctrl = NULL; /* section 1's two channels */
        return 0;
    }
    mfacf_config_t *fc = &cfg->family;
    mfacf_config_default(fc, f->form == FORM_CFDL ? MFACF_FORM_PFDL : (mfacf_form_t)f->form);
    fc->L = (uint32_t)f->L;
    fc->Ly = (uint32_t)f->Ly;
    fc->Lu = (uint32_t)f->Lu;
    fc->m = f->form == MFACF_FORM_MIMO ? (uint32_t)f->m : 1u;
    put_vec(fc->rho_vec, &fc->rho_vec_n, MFACF_N_MAX, f->rho_vec, f->rho_vec_n);
    put_vec(fc->phi_init, &fc->phi_init_n, MFACF_N_MAX, f->phi_init, f->phi_init_n);
    put_vec(fc->Phi1, &fc->Phi1_n, MFACF_PHI_MAX_ENTRIES, f->Phi1, f->Phi1_n);
    fc->phi_max_set = f->phi_max_g;
    fc->phi_max = f->phi_max_g ? (navctl_real_t)f->phi_max : NV_R(0.0);
    fc->q = (navctl_real_t)f->q;
    cfg->ctrl = &node_nav_family_ctrl;
    /* the controller's parameters before the task is read */
    const char *param = NULL;
    const navctl_status_t s = node_nav_family_ctrl.validate(cfg, &param);
    return s == NAVCTL_OK ? 0 : family_invalid(s, param);
}


/* ---------------------------------------------------------------- program */

static void usage(FILE *f)
{
    fprintf(f,
        "usage: navctl-node --mode navigate --task FILE --method M [options]   (any order)\n"
        "Plans a path with the APF against the robot plant's map (the plant answers sensing\n"
        "queries; the robot does not move), resamples it by arc length into K steps per axis and\n"
        "drives it with two ILC-MFAC channels (x, y) over N laps, in lockstep over LCM (or, with\n"
        "--transport can, CAN FD frames over SocketCAN).\n"
        "planner:\n"
        "  --task FILE --method traditional|gnron|conv_vt|exp_vt --set NAME=VALUE   (as --mode plan;\n"
        "                                   the task is 2D and has no obstacles)\n"
        "tracker (two channels, same parameters):\n"
        "  --law conventional|exponential --alpha --eta --rho --lambda --mu --beta --phi1 --eps\n"
        "                                   (SPEC defaults 1 1 0.2 1 2 0.4 0.4 0.01)\n"
        "  --form cfdl|pfdl|ffdl|mimo       controller (default cfdl: two section-1 channels;\n"
        "                                   pfdl, ffdl: one SPEC 6 controller per axis; mimo: one\n"
        "                                   2 x 2 controller, inputs u_x, u_y, outputs the x, y errors)\n"
        "  --m 1|2                          mimo: 2 (default) one 2 x 2 controller, 1 one 1 x 1 per axis\n"
        "  --L N (pfdl) --Ly N --Lu N (ffdl) --rho-vec a,b,.. --phi-init a,b,.. (pfdl, ffdl)\n"
        "  --Phi1 a,b,c,d --phi-max X (mimo)   SPEC 6.7 (defaults there; Phi1 row-major)\n"
        "  --q X                            ILC Q-filter weight, 0 <= q <= 0.25 (default 0 = off;\n"
        "                                   with cfdl it runs pfdl L = 1, section 1 bit for bit)\n"
        "  --K N                            steps per lap (default 200, max %u)\n"
        "  --laps N                         laps to drive (default 20)\n"
        "  --profile smooth|uniform         time law of the reference (default smooth: at rest at\n"
        "                                   both ends)\n"
        "  --feedforward on|off             setpoint = reference + u (on, default) or start + u\n"
        "  --u-max M                        actuator limit |u| <= M per axis, m (default 0 = off;\n"
        "                                   no windup: mfac_saturate)\n"
        "  --margin M                       safety stop when the clearance is below M, m\n"
        "                                   (default 0.1; 0: only on contact)\n"
        "  --diverge-limit D                |position - start| above D: error stop (default 1e3)\n"
        "protocol and transport: --lcm-url --log --resend-ms --timeout-ms --experiment-id --seq0\n"
        "  --transport lcm|can --ifname IF --quiet (as the other modes)\n"
        "The configuration hash is FNV-1a 64 of \"%s;dim=2;start=<x>,<y>;goal=<x>,<y>;K=<K>;\n"
        "laps=<N>;experiment=<ID>\" (coordinates as the 16 hex digits of their IEEE-754 bits).\n"
        "exit status: 0 done, 1 plan not reached, 2 bad option or configuration, 3 tracker error,\n"
        "             4 plant lost, 5 transport error or interrupted, 6 configuration mismatch,\n"
        "             7 safety stop (clearance below the margin or collision)\n",
        NODE_NAV_K_CAPACITY, NAVCTL_NAV_CONFIG_TAG);
}

static int bad(const char *msg, const char *arg)
{
    return node_usage_error("navigate", msg, arg);
}

static bool config_text(char *buf, size_t n, const node_nav_config_t *c, const char *id)
{
    int w = node_config_points(buf, n, NAVCTL_NAV_CONFIG_TAG, 2, c->plan.start, c->plan.goal);
    if (w >= 0)
        w += snprintf(buf + w, n - (size_t)w, ";K=%" PRIu32 ";laps=%" PRIu32 ";experiment=%s",
                      c->tracker.K, c->laps, id);
    return w >= 0 && (size_t)w < n;
}

static const char *status_word(int code)
{
    switch (code) {
    case NODE_EXIT_DONE: return "done";
    case NODE_EXIT_UNREACHED: return "plan_not_reached";
    case NODE_EXIT_USAGE: return "error";
    case NODE_EXIT_DIVERGED: return "tracker_error";
    case NODE_EXIT_PLANT_LOST: return "plant_lost";
    case NODE_EXIT_TRANSPORT: return "transport_error";
    case NODE_EXIT_MISMATCH: return "config_mismatch";
    case NODE_NAV_EXIT_SAFETY: return "safety_stop";
    default: return "error";
    }
}

static void on_event(void *ctx, const node_nav_t *nn, node_event_t ev)
{
    const nav_opts_t *o = ctx;
    switch (ev) {
    case NODE_EV_STARTED:
        if (!o->cli.quiet)
            printf("plan reached after %" PRIu32 " iterations: %" PRIu32 " points, length %.17g; "
                   "tracking %" PRIu32 " laps of K = %" PRIu32 "\n", nn->planner.j, nn->n_path,
                   (double)nn->path_length, nn->cfg.laps, nn->cfg.tracker.K);
        break;
    case NODE_EV_ITERATION_END:
        if (!o->cli.quiet && nn->stage == 1 && nn->last_lap.lap == nn->lap)
            printf("lap %" PRIu32 " mse_x %.17g mse_y %.17g max_x %.17g max_y %.17g min_clearance "
                   "%.17g\n", nn->lap, (double)nn->last_lap.mse[0], (double)nn->last_lap.mse[1],
                   (double)nn->last_lap.max_abs_e[0], (double)nn->last_lap.max_abs_e[1],
                   (double)nn->last_lap.min_clearance);
        break;
    case NODE_EV_SAFETY_STOP:
        fprintf(stderr, "navctl-node: safety stop at lap %" PRIu32 " step %" PRIu32 ": clearance %g "
                "(margin %g)%s; the robot was stopped\n", nn->lap, nn->k,
                (double)nn->last_lap.min_clearance, (double)nn->cfg.clearance_margin,
                nn->last_lap.status == NODE_NAV_LAP_COLLISION ? ", COLLISION" : "");
        break;
    case NODE_EV_PLANNER_ERROR:
        fprintf(stderr, "navctl-node: planner error: %s\n", navctl_status_str(nn->planner.planner_error));
        break;
    case NODE_EV_TRACKER_ERROR:
        fprintf(stderr, "navctl-node: tracker error at lap %" PRIu32 " step %" PRIu32 ": %s; the "
                "robot was stopped\n", nn->lap, nn->k, navctl_status_str(nn->tracker_status));
        break;
    case NODE_EV_MISMATCH:
        fprintf(stderr, "navctl-node: configuration mismatch: node hash %016" PRIx64 ", plant hash "
                "%016" PRIx64 "; the node hashed \"%s\". Stopping.\n", nn->cfg.config_hash,
                nn->s.peer_hash, o->config_text);
        break;
    case NODE_EV_PLANT_LOST:
        fprintf(stderr, "navctl-node: plant lost (no answer within %" PRId64 " ms); the robot was "
                "stopped\n", nn->cfg.timeout_us / 1000);
        break;
    case NODE_EV_STOP_UNACKED:
        fprintf(stderr, "navctl-node: the plant did not acknowledge the end of the run\n");
        break;
    default:
        break;
    }
    fflush(stdout);
}

int node_nav_main(int argc, char **argv)
{
    static node_nav_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    mfac_config_default(&cfg.tracker);
    cfg.tracker.K = 200u;
    cfg.laps = 20u;
    cfg.profile = RS_PROFILE_SMOOTH;
    cfg.ref_feedforward = true;
    cfg.u_max = NV_R(0.0);
    cfg.clearance_margin = NV_R(0.1);
    cfg.diverge_limit = NV_R(1e3);
    cfg.seq0 = 1u;
    cfg.resend_us = 200000;
    cfg.timeout_us = 5000000;
    static nav_opts_t o;
    static nav_form_opts_t fo;
    memset(&fo, 0, sizeof fo);
    fo.form = FORM_CFDL;
    fo.L = 1;
    fo.Ly = 0;
    fo.Lu = 1;
    fo.m = 2; /* navigation has two axes: mimo is one 2 x 2 controller unless --m 1 */
    node_cli_init(&o.cli, "navigate", &cfg.resend_us, &cfg.timeout_us, &cfg.seq0);

    const node_real_opt_t reals[] = {
        { "--u-max", &cfg.u_max }, { "--margin", &cfg.clearance_margin },
        { "--diverge-limit", &cfg.diverge_limit },
    };
    for (int i = 1; i < argc; ++i) {
        const char *v = NULL;
        int r;
        long l;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) { usage(stdout); return 0; }
        if (strcmp(argv[i], "--version") == 0) { cli_print_version("navctl-node"); return 0; }
        if (strcmp(argv[i], "--quiet") == 0) { o.cli.quiet = 1; continue; }
        if ((r = node_opt_tracker(argc, argv, &i, "navigate", &cfg.tracker, reals,
                                  sizeof reals / sizeof reals[0])) != 0) {
            if (r < 0) return NODE_EXIT_USAGE;
            continue;
        }
        if ((r = opt_form(argc, argv, &i, &fo)) != 0) {
            if (r < 0) return NODE_EXIT_USAGE;
            continue;
        }
        if ((r = cli_opt(argc, argv, &i, "--mode", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--mode");
            if (strcmp(v, "navigate") != 0) return bad("invalid --mode here (navigate)", v);
        } else if ((r = cli_opt(argc, argv, &i, "--laps", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--laps");
            if (!cli_parse_long(v, 1, 1000000L, &l)) return bad("invalid --laps (1..1000000)", v);
            cfg.laps = (uint32_t)l;
        } else if ((r = cli_opt(argc, argv, &i, "--profile", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--profile");
            if (strcmp(v, "smooth") == 0) cfg.profile = RS_PROFILE_SMOOTH;
            else if (strcmp(v, "uniform") == 0) cfg.profile = RS_PROFILE_UNIFORM;
            else return bad("invalid --profile (smooth|uniform)", v);
        } else if ((r = cli_opt(argc, argv, &i, "--feedforward", &v)) != 0) {
            if (r < 0) return bad("missing value for", "--feedforward");
            if (strcmp(v, "on") == 0) cfg.ref_feedforward = true;
            else if (strcmp(v, "off") == 0) cfg.ref_feedforward = false;
            else return bad("invalid --feedforward (on|off)", v);
        } else if ((r = node_opt_task(argc, argv, &i, &o.cli)) == 0 &&
                   (r = node_opt_protocol(argc, argv, &i, &o.cli)) == 0 &&
                   (r = node_opt_can(argc, argv, &i, &o.cli)) == 0) {
            return bad("unknown option (navigation mode)", argv[i]);
        }
        if (r < 0) return NODE_EXIT_USAGE;
    }
    if (apply_form(&fo, &cfg) != 0) return NODE_EXIT_USAGE;
    if (o.cli.task_path == NULL) return bad("--task FILE is required in navigation mode", NULL);
    if (o.cli.method == NULL) return bad("--method is required (traditional|gnron|conv_vt|exp_vt)", NULL);
    int rc = node_load_task(&o.cli, "(the plant holds the map)", "navigation is 2D",
                            &cfg.plan.planner, cfg.plan.start, cfg.plan.goal);
    if (rc != NODE_EXIT_DONE) return rc;
    const char *param = NULL;
    navctl_status_t s = node_nav_validate(&cfg, &param);
    if (s != NAVCTL_OK) return family_invalid(s, param);
    if (!config_text(o.config_text, sizeof o.config_text, &cfg, o.cli.experiment_id))
        return bad("configuration text too long", NULL);
    cfg.config_hash = node_fnv1a64(o.config_text, (uint32_t)strlen(o.config_text));
    s = node_nav_configure(&g_nav, &cfg);
    if (s != NAVCTL_OK) return node_refused(s);
    node_transport_t tp;
    uint32_t rx_dropped = 0u;
    int code;
    if (o.cli.can) {
        if (!node_can_open(&g_can, &o.cli)) return NODE_EXIT_TRANSPORT;
        can_plan_port_init_nav(&g_can_nav, &g_can);
        can_plan_port_transport(&g_can_nav, &tp);
        code = node_nav_run(&g_nav, &tp, on_event, &o);
        code = node_can_finish(&g_can, &o.cli, code, "the robot was stopped", false,
                               &g_can_nav.rx.stray, &rx_dropped);
    } else {
        lcm_port_t *lcm = lcm_port_open("navctl-node", o.cli.url, o.cli.log_path, LCM_PORT_NAV);
        if (lcm == NULL) return NODE_EXIT_TRANSPORT;
        lcm_port_transport(lcm, &tp);
        code = node_nav_run(&g_nav, &tp, on_event, &o);
        code = node_lcm_finish(lcm, &o.cli, code, "the robot was stopped", false, &rx_dropped);
    }
    node_status_msg_t st;
    node_nav_get_status(&g_nav, &st);
    printf("status %s law %s laps_done %" PRIu32 " path_points %" PRIu32 " path_length %.17g "
           "min_clearance %.17g collisions %" PRIu32 " last_lap %" PRIu32 " mse_x %.17g mse_y %.17g "
           "hash %016" PRIx64 "\n", status_word(code),
           cfg.tracker.law == MFAC_LAW_CONVENTIONAL ? "conventional" : "exponential",
           g_nav.laps_done, g_nav.n_path, (double)g_nav.path_length, (double)g_nav.min_clearance,
           g_nav.collisions, g_nav.last_lap.lap, (double)g_nav.last_lap.mse[0],
           (double)g_nav.last_lap.mse[1], cfg.config_hash);
    if (cfg.ctrl != NULL) {
        const mfacf_config_t fc = node_nav_family_config(&cfg);
        printf("controller form %s", form_name((int)fc.form));
        if (fc.form == MFACF_FORM_PFDL) printf(" L %" PRIu32, fc.L);
        if (fc.form == MFACF_FORM_FFDL) printf(" Ly %" PRIu32 " Lu %" PRIu32, fc.Ly, fc.Lu);
        if (fc.form == MFACF_FORM_MIMO) printf(" m %" PRIu32, fc.m);
        printf(" q %.17g controllers %" PRIu32 "\n", (double)fc.q, node_nav_family_controllers(&cfg));
    }
    node_print_counters(&st.counters, rx_dropped);
    return code;
}
