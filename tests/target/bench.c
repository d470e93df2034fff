/*
 * bench.c - the benchmark image: per target, instructions per tracker step (both laws) and per
 * planner step (exp_vt, 3D, 16 and 256 sources), and the worst stack depth of one step
 * (painting) of mfac_step, node_step and apf_step. Run it under qemu -icount shift=0: one
 * instruction is then one nanosecond of virtual time, so the board's tick counter counts
 * instructions (ticks = instructions * f / 1e9); RISC-V reads minstret directly.
 * Output lines (parsed by tools/bench/cross.py):
 *   CLOCK instret|ticks HZ
 *   BENCH name units steps        (units: instructions or ticks, see CLOCK)
 *   STACK name bytes
 *   SIZE name bytes               (at this image's capacities)
 */
#include <math.h>
#include <string.h>

#include "apf.h"
#include "bm_io.h"
#include "mfac.h"
#include "node.h"
#include "stack.h"
#include "tick.h"
#include "tracking_plant.h"

#ifndef TT_TARGET
#define TT_TARGET "unknown"
#endif
#ifndef BENCH_K
#define BENCH_K (MFAC_K_CAPACITY < 500u ? MFAC_K_CAPACITY : 500u)
#endif
#define BENCH_ITER 5u   /* timed iterations per law */
#define BENCH_WARM 3u   /* untimed iterations first (the ILC memory fills) */
#define PLAN_STEPS 100u /* timed planner steps per source count */
#define PLAN_MAX_SRC 256u

/* The tracker and the planner sources are never needed at the same time (16 KB boards). */
static union {
    struct {
        mfac_t t;
        navctl_real_t u[BENCH_K + 1u];
    } tr;
    navctl_real_t src[PLAN_MAX_SRC][3];
    node_t node;
} g;
static apf_t g_planner;
static volatile navctl_real_t g_sink;
static bool g_instret;

static uint64_t counter(void)
{
    uint64_t n;
    if (g_instret && bm_instret(&n)) return n;
    return bm_tick_count();
}

static void line(const char *kind, const char *name, uint64_t a, uint64_t b, bool two)
{
    bm_puts(kind);
    bm_puts(" ");
    bm_puts(name);
    bm_puts(" ");
    bm_putu(a);
    if (two) {
        bm_puts(" ");
        bm_putu(b);
    }
    bm_puts("\n");
}

static int bench_tracker(mfac_law_t law, const char *name)
{
    mfac_config_t c;
    mfac_config_default(&c);
    c.law = law;
    c.K = BENCH_K;
    if (mfac_configure(&g.tr.t, &c) != NAVCTL_OK) return 1;
    const tracking_plant_t plant = { PLANT_AK_PAPER, 0.0, PLANT_MODEL_PAPER };
    uint64_t ctrl = 0u;
    for (uint32_t n = 1u; n <= BENCH_WARM + BENCH_ITER; ++n) {
        /* A: controller + plant */
        const uint64_t a0 = counter();
        double y = 0.0;
        for (uint32_t k = 1u; k <= c.K; ++k) {
            navctl_real_t u;
            if (mfac_step(&g.tr.t, (navctl_real_t)y, (navctl_real_t)tracking_plant_yd_next(k), &u)
                != NAVCTL_OK)
                return 1;
            g.tr.u[k] = u;
            y = tracking_plant_step(&plant, k, y, (double)u);
        }
        const uint64_t a1 = counter();
        if (mfac_end_iteration(&g.tr.t, (navctl_real_t)y) != NAVCTL_OK) return 1;
        /* B: the same plant work replaying the commands */
        const uint64_t b0 = counter();
        y = 0.0;
        for (uint32_t k = 1u; k <= c.K; ++k) {
            g_sink = (navctl_real_t)y;
            g_sink = (navctl_real_t)tracking_plant_yd_next(k);
            y = tracking_plant_step(&plant, k, y, (double)g.tr.u[k]);
        }
        const uint64_t b1 = counter();
        if (n > BENCH_WARM) ctrl += (a1 - a0) - (b1 - b0);
    }
    line("BENCH", name, ctrl, (uint64_t)BENCH_ITER * c.K, true);

    /* stack of one mfac_step (a fresh iteration's step k = 2) */
    mfac_reset(&g.tr.t);
    navctl_real_t u;
    mfac_step(&g.tr.t, NV_R(0.0), (navctl_real_t)tracking_plant_yd_next(1u), &u);
    const uintptr_t sp = tt_sp();
    tt_stack_paint();
    mfac_step(&g.tr.t, NV_R(0.1), (navctl_real_t)tracking_plant_yd_next(2u), &u);
    const uint32_t used = tt_stack_used(sp);
    line("STACK", law == MFAC_LAW_EXPONENTIAL ? "mfac_step_exponential" : "mfac_step_conventional",
         used, 0u, false);
    return 0;
}

static int bench_node(void)
{
    node_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.mode = NODE_MODE_TRACK;
    mfac_config_default(&cfg.tracker);
    cfg.tracker.law = MFAC_LAW_EXPONENTIAL;
    cfg.tracker.K = BENCH_K;
    cfg.iterations = 1u;
    cfg.diverge_limit = NV_R(1e6);
    cfg.config_hash = 42u;
    cfg.seq0 = 1u;
    cfg.resend_us = 1000000;
    cfg.timeout_us = 10000000;
    if (node_configure(&g.node, &cfg) != NAVCTL_OK) return 1;
    node_output_t out;
    node_msg_t in;
    memset(&in, 0, sizeof in);
    in.kind = NODE_MSG_BEGIN;
    node_step(&g.node, &in, 0, &out);                 /* START sent (seq 1) */
    in.kind = NODE_MSG_RUN;
    in.u.run.seq = 1u;
    in.u.run.kind = NODE_RUN_ACK;
    in.u.run.config_hash = 42u;
    in.u.run.code = NODE_ACK_OK;
    node_step(&g.node, &in, 1, &out);                 /* BEGIN_ITERATION sent (seq 2) */
    memset(&in, 0, sizeof in);
    in.kind = NODE_MSG_TRACK_STATE;
    in.u.state.seq = 2u;
    in.u.state.iteration = 1u;
    in.u.state.k = 1u;
    in.u.state.yd = NV_R(0.5);
    node_step(&g.node, &in, 2, &out);                 /* command k = 1 (seq 3) */
    in.u.state.seq = 3u;
    in.u.state.k = 2u;
    in.u.state.y = NV_R(0.1);
    const uintptr_t sp = tt_sp();
    tt_stack_paint();
    node_step(&g.node, &in, 3, &out);                 /* command k = 2: a full loop step */
    const uint32_t used = tt_stack_used(sp);
    if (out.n_msgs != 1u || out.msgs[0].kind != NODE_MSG_TRACK_CMD) return 1;
    line("STACK", "node_step", used, 0u, false);
    return 0;
}

static int bench_planner(uint32_t n_src, const char *name, const char *stack_name)
{
    apf_config_t c;
    apf_config_default(&c);
    c.method = APF_EXP_VT;
    c.dim = 3;
    c.kappa = NV_R(1.0);
    c.beta = NV_R(0.1);
    c.Po = NV_R(3.0);
    c.step = NV_R(0.01);
    c.J = 1000L;
    c.alpha = NV_R(0.3);
    const navctl_real_t start[3] = { NV_R(0.0), NV_R(0.0), NV_R(0.0) };
    const navctl_real_t goal[3] = { NV_R(100.0), NV_R(50.0), NV_R(20.0) };
    if (apf_configure(&g_planner, &c) != NAVCTL_OK) return 1;
    if (apf_set_task(&g_planner, start, goal) != NAVCTL_OK) return 1;
    /* sources on a spiral over a shell of radius 1..1.5 around the start: all within Po */
    for (uint32_t i = 0u; i < n_src; ++i) {
        const double t = (double)i + 0.5;
        const double zc = 1.0 - (2.0 * t) / (double)n_src;
        const double r = sqrt(1.0 - zc * zc);
        const double ph = 2.399963229728653 * t;
        const double rad = 1.0 + (0.5 * (double)i) / (double)n_src;
        g.src[i][0] = (navctl_real_t)(rad * r * cos(ph));
        g.src[i][1] = (navctl_real_t)(rad * r * sin(ph));
        g.src[i][2] = (navctl_real_t)(rad * zc);
    }
    navctl_real_t X[3] = { start[0], start[1], start[2] };
    apf_step_out_t o;
    const uint64_t t0 = counter();
    for (uint32_t s = 0u; s < PLAN_STEPS; ++s) {
        if (apf_step(&g_planner, X, (const navctl_real_t(*)[3])g.src, n_src, &o) != NAVCTL_OK) return 1;
        if (o.status != APF_MOVING) return 1;
        X[0] = o.next[0];
        X[1] = o.next[1];
        X[2] = o.next[2];
    }
    const uint64_t t1 = counter();
    line("BENCH", name, t1 - t0, PLAN_STEPS, true);
    const uintptr_t sp = tt_sp();
    tt_stack_paint();
    const navctl_status_t st = apf_step(&g_planner, X, (const navctl_real_t(*)[3])g.src, n_src, &o);
    const uint32_t used = tt_stack_used(sp);
    if (st != NAVCTL_OK) return 1;
    line("STACK", stack_name, used, 0u, false);
    return 0;
}

int main(void)
{
    uint64_t probe;
    g_instret = bm_instret(&probe);
    bm_puts("# navctl bench ");
    bm_puts(TT_TARGET);
#ifdef NAVCTL_REAL_FLOAT
    bm_puts(" float");
#else
    bm_puts(" double");
#endif
#ifdef NAVCTL_PORTABLE_MATH
    bm_puts(" portable-math");
#else
    bm_puts(" libm");
#endif
    bm_puts("\n");
    line("CLOCK", g_instret ? "instret" : "ticks", g_instret ? 0u : bm_tick_hz(), 0u, false);
    line("SIZE", "node_t", sizeof(node_t), 0u, false);
    line("SIZE", "K", BENCH_K, 0u, false);
    int fails = 0;
    fails += bench_tracker(MFAC_LAW_CONVENTIONAL, "tracker_conventional");
    fails += bench_tracker(MFAC_LAW_EXPONENTIAL, "tracker_exponential");
    fails += bench_node();
    fails += bench_planner(16u, "planner_16", "apf_step_16");
    fails += bench_planner(256u, "planner_256", "apf_step_256");
    bm_puts(fails == 0 ? "# done\n" : "# FAILED\n");
    return fails == 0 ? 0 : 1;
}
