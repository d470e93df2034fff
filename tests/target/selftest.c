/*
 * selftest.c - the qemu self-test image: runs, inside the target, the SPEC 2.3 tracker
 * experiment through the node loop (firmware/loop) over a CAN loopback bus with the plant twin
 * on the other side, and the concave and 3D-1 planner scenarios; compares every result with
 * the host build of the same real type and math option (expected.h, generated at build time);
 * then the MFAC family's reductions and golden values (family.c).
 * Exit status (semihosting): 0 = all equal within the rule of check.h, 1 = a mismatch,
 * 99 = a fault.
 *
 * Build-time parameters: TT_TARGET (name), TT_SOURCE_BUF (sensed-source buffer), the
 * capacities of the core (MFAC_K_CAPACITY, PM_VT_CAPACITY) where a board has little RAM, and
 * NAVCTL_SELFTEST_CAN_CLASSIC: the tracker runs over the classic-CAN profile (both ends cut
 * every frame into parts of at most 8 bytes, firmware/ports/baremetal/can_seg_if.h).
 */
#include <math.h>
#include <string.h>

#include "apf.h"
#include "bm_io.h"
#include "bm_main.h"
#include "can_loopback.h"
#ifdef NAVCTL_SELFTEST_CAN_CLASSIC
#include "can_seg_if.h"
#endif
#include "check.h"
#include "expected.h"
#include "family.h"
#include "node.h"
#include "pathmetrics.h"
#include "plant_peer.h"
#include "world.h"

#ifndef TT_TARGET
#define TT_TARGET "unknown"
#endif
#ifndef TT_SOURCE_BUF
#define TT_SOURCE_BUF 32u
#endif

extern const char bm_board_name[];

static node_t g_node;            /* the node with its tracker (static storage) */
static can_loopback_bus_t g_bus;
static plant_peer_t g_peer;
static apf_t g_planner;
static pm_t g_pm;
static navctl_real_t g_src[TT_SOURCE_BUF][3];

typedef struct {
    const tt_track_expect_t *e;
    tt_tally_t t;
    uint32_t seen;
    double mse10, mse85; /* this image's MSE at n = 10 and 85 */
} track_ctx_t;

static void on_event(void *ctx, const node_t *nd, node_event_t ev)
{
    track_ctx_t *c = ctx;
    if (ev != NODE_EV_ITERATION_END) return;
    const uint32_t n = nd->iterations_done;
    c->seen = n;
    if (n == 10u) c->mse10 = (double)nd->last_mse;
    if (n == 85u) c->mse85 = (double)nd->last_mse;
    if (n >= 1u && n <= c->e->iterations) {
        /* e = yd - y is a difference of values of size ~0.5: a deviation in it is relative
         * to that scale (floor 1), and e*e deviates by 2|e| times as much (floor 2 max|e|). */
        const double mx = c->e->max_abs_e[n - 1u];
        tt_check_real(&c->t, "mse", (long)n, (double)nd->last_mse, c->e->mse[n - 1u], 2.0 * mx);
        tt_check_real(&c->t, "max_abs_e", (long)n, (double)nd->last_max_abs_e, mx, 1.0);
    }
}

#ifndef NAVCTL_REAL_FLOAT
/* SPEC golden values (K = 500, defaults): 1e-9 relative + 1e-15 absolute. */
static void golden(tt_tally_t *t, mfac_law_t law, uint32_t n, double mse)
{
    static const double g[2][2] = { { 2.1710991058e-02, 3.2637355879e-05 },
                                    { 2.0657738515e-02, 4.2932320534e-07 } };
    const int li = law == MFAC_LAW_EXPONENTIAL ? 1 : 0;
    const double want = n == 10u ? g[li][0] : g[li][1];
    if (!(fabs(mse - want) <= 1e-9 * fabs(want) + 1e-15)) {
        t->failed += 1u;
        bm_puts("  MISMATCH SPEC golden MSE at n = ");
        bm_putu(n);
        bm_puts(": ");
        bm_putd(mse);
        bm_puts(" vs ");
        bm_putd(want);
        bm_puts("\n");
    }
}
#endif

static int run_track(const tt_track_expect_t *e)
{
    node_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.mode = NODE_MODE_TRACK;
    mfac_config_default(&cfg.tracker);
    cfg.tracker.law = e->law;
    cfg.tracker.K = e->K;
    cfg.iterations = e->iterations;
    cfg.diverge_limit = NV_R(1e6);
    static const char text[] = "navctl target self-test: SPEC 2.3 tracker, paper plant";
    cfg.config_hash = node_fnv1a64(text, (uint32_t)(sizeof text - 1u));
    cfg.seq0 = 1u;
    cfg.resend_us = 1000000;   /* the in-image plant answers at once: never reached */
    cfg.timeout_us = 10000000;

    can_loopback_bus_init(&g_bus);
    plant_peer_init(&g_peer, &g_bus, cfg.config_hash);
    can_if_t can;
    can_loopback_port_t port;
    can_loopback_port(&can, &port, &g_bus, 0u);
#ifdef NAVCTL_SELFTEST_CAN_CLASSIC
    static can_seg_if_t seg;
    can_if_t lower = can;
    can_seg_if_init(&seg, &lower, &can);
    plant_peer_classic(&g_peer);
#endif

    track_ctx_t c;
    memset(&c, 0, sizeof c);
    c.e = e;
    const char *law = e->law == MFAC_LAW_EXPONENTIAL ? "exponential" : "conventional";
    const int rc = bm_node_main(&g_node, &cfg, &can, plant_peer_poll, &g_peer, on_event, &c);
    tt_check_int(&c.t, "node exit code", 0, rc, NODE_EXIT_DONE);
    tt_check_int(&c.t, "iterations", 0, (long)c.seen, (long)e->iterations);
    tt_check_int(&c.t, "plant stop code", 0, g_peer.stop_code, 0);
    tt_check_int(&c.t, "plant errors", 0, (long)g_peer.errors, 0);
    tt_check_int(&c.t, "plant steps", 0, (long)g_peer.steps, (long)e->K * (long)e->iterations);
    tt_check_int(&c.t, "node resends", 0, (long)g_node.s.counters.resends, 0);
#ifdef NAVCTL_SELFTEST_CAN_CLASSIC
    /* the run's last message out to the end, then: every frame crossed as classic parts, 10
     * per 64-byte message, none failed */
    for (int i = 0; i < 64 && can_seg_if_flush(&seg) > 0; ++i) {
        plant_peer_poll(&g_peer);
    }
    plant_peer_poll(&g_peer);
    tt_check_int(&c.t, "classic parts queued", 0, (long)can_seg_if_flush(&seg), 0);
    tt_check_int(&c.t, "classic messages failed", 0, (long)(seg.failed + g_peer.seg.failed), 0);
    tt_check_int(&c.t, "classic parts out", 0, (long)seg.tx_parts, 10L * (long)seg.tx.messages);
    tt_check_int(&c.t, "classic parts in", 0, (long)seg.rx.stats.parts,
                 10L * (long)g_peer.seg.tx.messages);
    tt_check_int(&c.t, "classic messages in", 0, (long)seg.rx.stats.messages,
                 (long)g_peer.seg.tx.messages);
    bm_puts("CAN profile classic: ");
    bm_putu(seg.tx_parts + g_peer.seg.tx_parts);
    bm_puts(" parts of <= 8 bytes\n");
#endif
#ifndef NAVCTL_REAL_FLOAT
    if (e->K == 500u && e->iterations >= 85u) {
        const uint32_t before = c.t.failed;
        golden(&c.t, e->law, 10u, c.mse10);
        golden(&c.t, e->law, 85u, c.mse85);
        bm_puts(c.t.failed == before ? "ok   SPEC golden MSE at n = 10 and 85 (1e-9 relative)\n"
                                     : "FAIL SPEC golden MSE\n");
    }
#endif
    bm_puts("tracker ");
    bm_puts(law);
    bm_puts(" K=");
    bm_putu(e->K);
    bm_puts(": node exit ");
    bm_puti(rc);
    bm_puts(", MSE at n=");
    bm_putu(e->iterations);
    bm_puts(" ");
    bm_putd((double)g_node.last_mse);
    bm_puts(", CAN frames node->plant ");
    bm_putu(g_bus.sent[0]);
    bm_puts(" plant->node ");
    bm_putu(g_bus.sent[1]);
    bm_puts("\n");
    tt_report(law, &c.t);
    return c.t.failed == 0u ? 0 : 1;
}

static const char *method_name(apf_method_t m)
{
    switch (m) {
    case APF_TRADITIONAL: return "traditional";
    case APF_GNRON: return "gnron";
    case APF_CONV_VT: return "conv_vt";
    default: return "exp_vt";
    }
}

static void check_point(tt_tally_t *t, const tt_plan_expect_t *e, size_t k, const navctl_real_t *X)
{
    if (k >= e->n_path) {
        tt_check_int(t, "path length", (long)k, (long)k + 1, (long)e->n_path);
        return;
    }
    for (int i = 0; i < e->scen->dim && i < 3; ++i) {
        tt_check_real(t, "path", (long)(k * 3u + (size_t)i), (double)X[i], e->path[k][i], 1.0);
    }
}

static int run_plan(const tt_plan_expect_t *e)
{
    const tt_scenario_t *s = e->scen;
    tt_tally_t t;
    memset(&t, 0, sizeof t);
    bm_puts("plan ");
    bm_puts(s->name);
    bm_puts("/");
    bm_puts(method_name(e->method));
    bm_puts(": ");
    if (s->n_points + s->n_cyls > TT_SOURCE_BUF) {
        bm_puts("FAIL: more obstacles than TT_SOURCE_BUF\n");
        return 1;
    }
    apf_config_t c;
    apf_config_default(&c);
    s->apply(&c);
    c.method = e->method;
    navctl_status_t st = apf_configure(&g_planner, &c);
    if (st == NAVCTL_OK) st = apf_set_task(&g_planner, s->start, s->goal);
    if (st == NAVCTL_OK) st = pm_init(&g_pm, s->dim, g_planner.cfg.turn_deg);
    if (st != NAVCTL_OK) {
        bm_puts("FAIL: set-up: ");
        bm_puts(navctl_status_str(st));
        bm_puts("\n");
        return 1;
    }
    navctl_real_t X[3] = { s->start[0], s->start[1], s->dim == 3 ? s->start[2] : NV_R(0.0) };
    size_t k = 0u;
    long n_vt = 0;
    check_point(&t, e, k++, X);
    pm_add_point(&g_pm, X, tt_clearance(s, X));
    apf_step_out_t o;
    memset(&o, 0, sizeof o);
    for (;;) {
        const size_t n = tt_sense(s, g_planner.cfg.Po, X, g_src);
        st = apf_step(&g_planner, X, (const navctl_real_t(*)[3])g_src, n, &o);
        if (st != NAVCTL_OK) {
            bm_puts("FAIL: planner error ");
            bm_puts(navctl_status_str(st));
            bm_puts("\n");
            return 1;
        }
        if (o.vt_created) {
            const long want = n_vt < e->n_vt ? e->vt_steps[n_vt] : -1;
            tt_check_int(&t, "vt_steps", n_vt, o.j, want);
            pm_add_vt(&g_pm, o.j);
            ++n_vt;
        }
        if (o.status != APF_MOVING) break;
        for (int i = 0; i < 3; ++i) X[i] = o.next[i];
        check_point(&t, e, k++, X);
        if (pm_add_point(&g_pm, X, tt_clearance(s, X)) != NAVCTL_OK) {
            bm_puts("FAIL: non-finite path point\n");
            return 1;
        }
    }
    if (o.status == APF_REACHED) {
        check_point(&t, e, k++, s->goal);
        pm_add_point(&g_pm, s->goal, tt_clearance(s, s->goal));
    }
    pm_set_iterations(&g_pm, o.j);
    pm_result_t r;
    pm_result(&g_pm, &r);
    tt_check_int(&t, "path points", 0, (long)k, (long)e->n_path);
    tt_check_int(&t, "status", 0, (long)o.status, (long)e->status);
    tt_check_int(&t, "iterations", 0, r.iterations, e->iterations);
    tt_check_int(&t, "n_vt", 0, r.n_vt, e->n_vt);
    tt_check_int(&t, "turns", 0, r.turns, e->turns);
    for (int i = 0; i < PM_N_FIXED; ++i) tt_check_int(&t, "turns_by_deg", i, r.turns_fixed[i], e->turns_fixed[i]);
    tt_check_real(&t, "length", 0, (double)r.length, e->length, 0.0);
    tt_check_real(&t, "min_dist", 0, (double)r.min_clear, e->min_dist, 0.0);
    tt_check_real(&t, "Q", 0, (double)r.Q, e->Q, 0.0);
    bm_puts(o.status == APF_REACHED ? "reached" : "not reached");
    bm_puts(" after ");
    bm_puti(r.iterations);
    bm_puts(" iterations, length ");
    bm_putd((double)r.length);
    bm_puts(", N ");
    bm_puti(r.turns);
    bm_puts(", virtual targets ");
    bm_puti(r.n_vt);
    bm_puts("\n");
    tt_report("plan", &t);
    return t.failed == 0u ? 0 : 1;
}

int main(void)
{
    bm_puts("navctl self-test ");
    bm_puts(TT_TARGET);
    bm_puts(" on ");
    bm_puts(bm_board_name);
#ifdef NAVCTL_REAL_FLOAT
    bm_puts(": float");
#else
    bm_puts(": double");
#endif
#ifdef NAVCTL_PORTABLE_MATH
    bm_puts(", portable math (bit-identical required)");
#else
    bm_puts(", toolchain libm (relative tolerance ");
    bm_putd(tt_tolerance());
    bm_puts(")");
#endif
    bm_puts("; MFAC_K_CAPACITY ");
    bm_putu(MFAC_K_CAPACITY);
    bm_puts(", node_t ");
    bm_putu(sizeof(node_t));
    bm_puts(" bytes\nreference: ");
    bm_puts(tt_expect_host);
    bm_puts("\n");
    int fails = 0;
    for (size_t i = 0u; i < tt_n_expect_track; ++i) fails += run_track(&tt_expect_track[i]);
    for (size_t i = 0u; i < tt_n_expect_plan; ++i) fails += run_plan(&tt_expect_plan[i]);
    fails += tt_family_selftest();
    bm_puts(fails == 0 ? "PASS " : "FAIL ");
    bm_puts(TT_TARGET);
    bm_puts("\n");
    return fails == 0 ? 0 : 1;
}
