/*
 * pil_main.c - the processor-in-the-loop image: the node's tracking task or planner task
 * (firmware/loop, the same code as every other port) on the board's UART, with no plant inside.
 * The lockstep messages travel as the frame layer's CAN FD frames (tracking: can_codec.c;
 * planning: pil_plan.c over can_plan_frames.c; same ids, seq and CRC as SocketCAN) in SLCAN
 * lines (can_slcan.c); a host bridge (the SIL harness) forwards them to the plant.
 *
 * Configuration: the semihosting command line (qemu -append "key=value ..."): law=conventional|
 * exponential, K, iterations, seq0, resend_us, timeout_us (decimal), hash (16 hex digits: the
 * node's configuration hash), and eta rho lambda mu alpha beta phi1 eps diverge (16 hex
 * digits: the IEEE-754 bits of a double, converted to the image's real type). Missing keys keep
 * SPEC's defaults; a malformed one ends the run with exit code 2.
 * mode=plan runs the planner task instead, with the task on the command line (the node never
 * holds the world: the plant senses the sources): method=traditional|gnron|conv_vt|exp_vt,
 * dim=2|3, J (decimal), vt_side=ccw|cw, start= and goal= (dim comma-separated 16-hex-digit
 * doubles), kappa beta Po step alpha d n lm_ratio lm_cos vt_turn_deg vt_timeout goal_tol
 * turn_deg (16 hex digits each), and hash seq0 resend_us timeout_us as above.
 *
 * Console (semihosting, between steps): "PIL clock instret|ticks HZ", per iteration
 * "PIL iter N steps S max M sum T" (the cost of the steps of that iteration in clock units:
 * from the moment the UART handed over the state line's terminator to the end of the
 * command's last UART byte, i.e. SLCAN and frame decoding, node_step with the tracker, frame
 * and SLCAN encoding, the UART writes; the collection of the line's other bytes, an RX
 * interrupt's or DMA's work on the part, is outside), and at the end "PIL exit RC ..." with
 * the link's counters. The exit status (semihosting) is the node's exit code. In planner mode,
 * "PIL pass J C" per planner pass (C: each of the state's lines from its terminator to its
 * frame, then from the completed state to the command's last UART byte: SLCAN and frame
 * decoding and the state's assembly, node_plan_step with the APF pass and the path metrics,
 * frame and SLCAN encoding, the UART writes) and "PIL plan passes N max M sum T" before the
 * exit line. While waiting, the mps2 images sleep (WFI; see pil_idle).
 */
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "bm_io.h"
#include "bm_main.h"
#include "can_slcan.h"
#include "node.h"
#include "node_plan.h"
#include "pil_plan.h"
#include "semihost.h"
#include "tick.h"

#if defined(PIL_UART_CMSDK)
#include "uart_cmsdk.h"
#ifndef PIL_UART_BASE
#define PIL_UART_BASE 0x40004000u
#endif
#ifndef PIL_UART_PCLK
#define PIL_UART_PCLK 25000000u
#endif
#elif defined(PIL_UART_NS16550)
#include "uart_ns16550.h"
#ifndef PIL_UART_BASE
#define PIL_UART_BASE 0x10000000u
#endif
#else
#error "PIL image: define PIL_UART_CMSDK or PIL_UART_NS16550"
#endif

#define ID_TRACK_CMD 0x100u
#define ID_TRACK_STATE 0x101u

/* one task per run: the two node states share the memory (RAM = the larger) */
static union {
    node_t track;
    struct {
        node_plan_t np;
        pil_plan_link_t link;
    } plan;
} g_mem;
static char g_cmdline[1024];

/* ---------------------------------------------------------------- the step clock */
static bool g_instret;

static uint64_t clock_now(void)
{
    uint64_t n;
    if (g_instret && bm_instret(&n)) return n;
    return bm_tick_count();
}

/* The clock right after the UART handed over the latest line terminator ('\r' or '\n'): a
 * line's window starts there (its decoding is in the window, the collection of its bytes,
 * an RX interrupt's or DMA's work on the part, is not; how many of them one receive call
 * takes depends on when the host's bytes arrived, so it would make the figure wall-dependent). */
static uint64_t g_t_term;

typedef struct {
    const can_if_t *inner;
    uint64_t t_state;   /* g_t_term of the latest state's line */
    bool have_state;
    uint8_t last_seq[4]; /* seq bytes of the latest command counted (a re-send is not a step) */
    uint32_t steps;     /* of this iteration */
    uint64_t max, sum;
    uint32_t all_steps;
    uint64_t all_max;
} timed_t;

static int tm_init(void *ctx)
{
    timed_t *t = ctx;
    return t->inner->init(t->inner->ctx);
}

static int tm_send(void *ctx, const can_frame_t *f)
{
    timed_t *t = ctx;
    const int r = t->inner->send(t->inner->ctx, f);
    const uint64_t now = clock_now();
    if (r == 0 && f->id == ID_TRACK_CMD && t->have_state &&
        (t->all_steps == 0u || memcmp(t->last_seq, f->data, sizeof t->last_seq) != 0)) {
        const uint64_t d = now - t->t_state;
        t->have_state = false;
        memcpy(t->last_seq, f->data, sizeof t->last_seq);
        t->steps += 1u;
        t->sum += d;
        if (d > t->max) t->max = d;
        t->all_steps += 1u;
        if (d > t->all_max) t->all_max = d;
    }
    return r;
}

static int tm_receive(void *ctx, can_frame_t *f)
{
    timed_t *t = ctx;
    const int r = t->inner->receive(t->inner->ctx, f);
    if (r == 1 && f->id == ID_TRACK_STATE) {
        t->t_state = g_t_term;
        t->have_state = true;
    }
    return r;
}

static void on_event(void *ctx, const node_t *nd, node_event_t ev)
{
    timed_t *t = ctx;
    if (ev != NODE_EV_ITERATION_END) return;
    bm_puts("PIL iter ");
    bm_putu(nd->iterations_done);
    bm_puts(" steps ");
    bm_putu(t->steps);
    bm_puts(" max ");
    bm_putu(t->max);
    bm_puts(" sum ");
    bm_putu(t->sum);
    bm_puts(" mse ");
    bm_putbits((double)nd->last_mse);
    bm_puts("\n");
    t->steps = 0u;
    t->max = 0u;
    t->sum = 0u;
}

/* ---------------------------------------------------------------- the command line */
#define SYS_GET_CMDLINE 0x15u

#if defined(__arm__)
static uintptr_t sh_call(uintptr_t op, void *arg)
{
    register uintptr_t r0 __asm__("r0") = op;
    register void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}
#else
uintptr_t bm_sh_trap(uintptr_t op, const void *arg); /* boards/riscv32/semihost.c */
static uintptr_t sh_call(uintptr_t op, void *arg)
{
    return bm_sh_trap(op, arg);
}
#endif

/* The command line into g_cmdline (empty when the host gives none). */
static void read_cmdline(void)
{
    uintptr_t block[2] = { (uintptr_t)g_cmdline, sizeof g_cmdline - 1u };
    g_cmdline[0] = '\0';
    if (sh_call(SYS_GET_CMDLINE, block) != 0u || block[1] >= sizeof g_cmdline) {
        g_cmdline[0] = '\0';
        return;
    }
    g_cmdline[block[1]] = '\0';
}

static bool parse_hex64(const char *s, size_t n, uint64_t *v)
{
    if (n != 16u) return false;
    uint64_t x = 0u;
    for (size_t i = 0u; i < n; ++i) {
        const char c = s[i];
        unsigned d;
        if (c >= '0' && c <= '9') d = (unsigned)(c - '0');
        else if (c >= 'a' && c <= 'f') d = (unsigned)(c - 'a' + 10);
        else if (c >= 'A' && c <= 'F') d = (unsigned)(c - 'A' + 10);
        else return false;
        x = (x << 4) | d;
    }
    *v = x;
    return true;
}

static bool parse_dec(const char *s, size_t n, uint64_t max, uint64_t *v)
{
    if (n == 0u || n > 19u) return false;
    uint64_t x = 0u;
    for (size_t i = 0u; i < n; ++i) {
        if (s[i] < '0' || s[i] > '9') return false;
        x = x * 10u + (uint64_t)(s[i] - '0');
    }
    if (x > max) return false;
    *v = x;
    return true;
}

static bool parse_real(const char *s, size_t n, navctl_real_t *r)
{
    uint64_t b;
    if (!parse_hex64(s, n, &b)) return false;
    double d;
    memcpy(&d, &b, sizeof d);
    *r = (navctl_real_t)d;
    return true;
}

static bool key_is(const char *k, size_t kn, const char *name)
{
    return strlen(name) == kn && memcmp(k, name, kn) == 0;
}

/* The options every mode shares: true when k is one of them (*ok: its value was valid). */
static bool apply_common(uint64_t *hash, uint32_t *seq0, int64_t *resend_us, int64_t *timeout_us,
                         const char *k, size_t kn, const char *v, size_t vn, bool *ok)
{
    uint64_t x = 0u;
    if (key_is(k, kn, "mode")) {
        *ok = (vn == 5u && memcmp(v, "track", 5u) == 0) || (vn == 4u && memcmp(v, "plan", 4u) == 0);
        return true;
    }
    if (key_is(k, kn, "seq0")) {
        *ok = parse_dec(v, vn, 0xFFFFFFFFu, &x);
        if (*ok) *seq0 = (uint32_t)x;
        return true;
    }
    if (key_is(k, kn, "resend_us") || key_is(k, kn, "timeout_us")) {
        *ok = parse_dec(v, vn, 3600000000u, &x) && x > 0u;
        if (*ok) *(key_is(k, kn, "resend_us") ? resend_us : timeout_us) = (int64_t)x;
        return true;
    }
    if (key_is(k, kn, "hash")) {
        *ok = parse_hex64(v, vn, hash);
        return true;
    }
    return false;
}

/* One key=value token into the tracking cfg; false for an unknown key or a malformed value. */
static bool apply_track(void *ctx, const char *k, size_t kn, const char *v, size_t vn)
{
    node_config_t *cfg = ctx;
    mfac_config_t *t = &cfg->tracker;
    uint64_t x = 0u;
    bool ok = false;
    if (apply_common(&cfg->config_hash, &cfg->seq0, &cfg->resend_us, &cfg->timeout_us, k, kn, v,
                     vn, &ok)) {
        return ok;
    }
    if (key_is(k, kn, "law")) {
        if (vn == 12u && memcmp(v, "conventional", 12u) == 0) t->law = MFAC_LAW_CONVENTIONAL;
        else if (vn == 11u && memcmp(v, "exponential", 11u) == 0) t->law = MFAC_LAW_EXPONENTIAL;
        else return false;
        return true;
    }
    if (key_is(k, kn, "K")) {
        if (!parse_dec(v, vn, MFAC_K_CAPACITY, &x)) return false;
        t->K = (uint32_t)x;
        return true;
    }
    if (key_is(k, kn, "iterations")) {
        if (!parse_dec(v, vn, 0xFFFFFFFFu, &x)) return false;
        cfg->iterations = (uint32_t)x;
        return true;
    }
    if (key_is(k, kn, "eta")) return parse_real(v, vn, &t->eta);
    if (key_is(k, kn, "rho")) return parse_real(v, vn, &t->rho);
    if (key_is(k, kn, "lambda")) return parse_real(v, vn, &t->lambda);
    if (key_is(k, kn, "mu")) return parse_real(v, vn, &t->mu);
    if (key_is(k, kn, "alpha")) return parse_real(v, vn, &t->alpha);
    if (key_is(k, kn, "beta")) return parse_real(v, vn, &t->beta);
    if (key_is(k, kn, "phi1")) return parse_real(v, vn, &t->phi1);
    if (key_is(k, kn, "eps")) return parse_real(v, vn, &t->eps);
    if (key_is(k, kn, "diverge")) return parse_real(v, vn, &cfg->diverge_limit);
    return false;
}

/* dim reals (16 hex digits each, comma-separated) into p[0..dim-1]; p[dim..2] = 0. */
static bool parse_point(const char *v, size_t vn, int dim, navctl_real_t *p)
{
    if (dim != 2 && dim != 3) return false;
    if (vn != (size_t)dim * 17u - 1u) return false;
    for (int i = 0; i < 3; ++i) p[i] = NV_R(0.0);
    for (int i = 0; i < dim; ++i) {
        const char *c = v + (size_t)i * 17u;
        if (i > 0 && c[-1] != ',') return false;
        if (!parse_real(c, 16u, &p[i])) return false;
    }
    return true;
}

typedef struct {
    node_plan_config_t *cfg;
    const char *start;  /* start= and goal= wait for dim (any order on the line) */
    size_t start_n;
    const char *goal;
    size_t goal_n;
} plan_args_t;

/* One key=value token into the planner cfg; false for an unknown key or a malformed value. */
static bool apply_plan(void *ctx, const char *k, size_t kn, const char *v, size_t vn)
{
    plan_args_t *a = ctx;
    node_plan_config_t *cfg = a->cfg;
    apf_config_t *p = &cfg->planner;
    uint64_t x = 0u;
    bool ok = false;
    if (apply_common(&cfg->config_hash, &cfg->seq0, &cfg->resend_us, &cfg->timeout_us, k, kn, v,
                     vn, &ok)) {
        return ok;
    }
    if (key_is(k, kn, "method")) {
        static const char *const names[4] = { "traditional", "gnron", "conv_vt", "exp_vt" };
        static const apf_method_t methods[4] = { APF_TRADITIONAL, APF_GNRON, APF_CONV_VT,
                                                 APF_EXP_VT };
        for (int i = 0; i < 4; ++i) {
            if (key_is(v, vn, names[i])) {
                p->method = methods[i];
                return true;
            }
        }
        return false;
    }
    if (key_is(k, kn, "dim")) {
        if (!parse_dec(v, vn, 3u, &x) || x < 2u) return false;
        p->dim = (int)x;
        return true;
    }
    if (key_is(k, kn, "J")) {
        if (!parse_dec(v, vn, (uint64_t)APF_J_MAX, &x) || x < 1u) return false;
        p->J = (long)x;
        return true;
    }
    if (key_is(k, kn, "vt_side")) {
        if (key_is(v, vn, "ccw")) p->vt_side = APF_SIDE_CCW;
        else if (key_is(v, vn, "cw")) p->vt_side = APF_SIDE_CW;
        else return false;
        return true;
    }
    if (key_is(k, kn, "start")) {
        a->start = v;
        a->start_n = vn;
        return true;
    }
    if (key_is(k, kn, "goal")) {
        a->goal = v;
        a->goal_n = vn;
        return true;
    }
    if (key_is(k, kn, "kappa")) return parse_real(v, vn, &p->kappa);
    if (key_is(k, kn, "beta")) return parse_real(v, vn, &p->beta);
    if (key_is(k, kn, "Po")) return parse_real(v, vn, &p->Po);
    if (key_is(k, kn, "step")) return parse_real(v, vn, &p->step);
    if (key_is(k, kn, "alpha")) return parse_real(v, vn, &p->alpha);
    if (key_is(k, kn, "d")) return parse_real(v, vn, &p->d);
    if (key_is(k, kn, "n")) return parse_real(v, vn, &p->n);
    if (key_is(k, kn, "lm_ratio")) return parse_real(v, vn, &p->lm_ratio);
    if (key_is(k, kn, "lm_cos")) return parse_real(v, vn, &p->lm_cos);
    if (key_is(k, kn, "vt_turn_deg")) return parse_real(v, vn, &p->vt_turn_deg);
    if (key_is(k, kn, "vt_timeout")) return parse_real(v, vn, &p->vt_timeout);
    if (key_is(k, kn, "goal_tol")) return parse_real(v, vn, &p->goal_tol);
    if (key_is(k, kn, "turn_deg")) return parse_real(v, vn, &p->turn_deg);
    return false;
}

typedef bool (*apply_fn)(void *ctx, const char *k, size_t kn, const char *v, size_t vn);

static void print_token(const char *tok, const char *end)
{
    char one[2] = { 0, 0 };
    for (const char *c = tok; c < end; ++c) {
        one[0] = *c;
        bm_puts(one);
    }
}

/* Applies every key=value token of the command line (other tokens, like the image's name,
 * are skipped); false at the first bad one (printed). */
static bool parse_cmdline(apply_fn apply, void *ctx)
{
    const char *p = g_cmdline;
    while (*p != '\0') {
        while (*p == ' ') ++p;
        const char *tok = p;
        while (*p != '\0' && *p != ' ') ++p;
        const size_t n = (size_t)(p - tok);
        const char *eq = memchr(tok, '=', n);
        if (n == 0u || eq == NULL) continue;
        if (!apply(ctx, tok, (size_t)(eq - tok), eq + 1, n - (size_t)(eq - tok) - 1u)) {
            bm_puts("PIL error: bad option ");
            print_token(tok, p);
            bm_puts("\n");
            return false;
        }
    }
    return true;
}

/* True when the command line holds the token mode=plan. */
static bool plan_mode(void)
{
    for (const char *p = g_cmdline; (p = strstr(p, "mode=plan")) != NULL; p += 9) {
        const bool starts = p == g_cmdline || p[-1] == ' ';
        const bool ends = p[9] == '\0' || p[9] == ' ';
        if (starts && ends) return true;
    }
    return false;
}

/* ---------------------------------------------------------------- the UART link */
static bm_uart_t g_uart_dev; /* the driver */
static bm_uart_t g_uart;     /* the driver with the terminator's time stamp (g_t_term) */

static int tu_put(void *ctx, uint8_t c)
{
    (void)ctx;
    return g_uart_dev.put(g_uart_dev.ctx, c);
}

static int tu_get(void *ctx, uint8_t *c)
{
    (void)ctx;
    const int r = g_uart_dev.get(g_uart_dev.ctx, c);
    if (r == 1 && (*c == (uint8_t)'\r' || *c == (uint8_t)'\n')) g_t_term = clock_now();
    return r;
}
#if defined(PIL_UART_CMSDK)
static uart_cmsdk_t g_dev;
#else
static uart_ns16550_t g_dev;
#endif
static can_slcan_t g_link;

static void pil_idle_init(void);

static void link_init(can_if_t *slcan)
{
#if defined(PIL_UART_CMSDK)
    uart_cmsdk_init(&g_dev, PIL_UART_BASE, PIL_UART_PCLK, 115200u, &g_uart_dev);
#else
    uart_ns16550_init(&g_dev, PIL_UART_BASE, &g_uart_dev);
#endif
    g_uart.ctx = NULL;
    g_uart.put = tu_put;
    g_uart.get = tu_get;
    can_slcan_if(slcan, &g_link, &g_uart);
    pil_idle_init();
    bm_puts("PIL clock ");
    bm_puts(g_instret ? "instret 0" : "ticks ");
    if (!g_instret) bm_putu(bm_tick_hz());
    bm_puts("\n");
    bm_flush();
}

static void print_link_counters(const node_counters_t *c)
{
    bm_puts(" tx_lines ");
    bm_putu(g_link.tx_lines);
    bm_puts(" rx_lines ");
    bm_putu(g_link.rx_lines);
    bm_puts(" rx_errors ");
    bm_putu(g_link.rx_errors);
    bm_puts(" rx_long ");
    bm_putu(g_link.rx_long);
    bm_puts(" overruns ");
    bm_putu(g_dev.overruns);
    bm_puts(" resends ");
    bm_putu(c->resends);
    bm_puts(" malformed ");
    bm_putu(c->malformed);
    bm_puts(" timeouts ");
    bm_putu(c->timeouts);
}

/* While the transport waits for the host. On the mps2 boards the core sleeps (WFI) until the
 * UART has a byte or a 1 ms wake-up timer (CMSDK APB timer 0) expires: both interrupts are
 * enabled in the UART, the timer and the NVIC only while the core sleeps, with PRIMASK set
 * (a pending interrupt wakes WFI; none is taken: their pending state is cleared before
 * PRIMASK is). Under qemu a sleeping vCPU leaves the host's CPU and qemu's I/O lock to the
 * thread that delivers the host's bytes (the CMSDK UART takes one per main-loop turn), where
 * polling the status register back to back competes with it for both; under -icount (sleep on)
 * virtual time follows the host's clock while the core sleeps. The step windows never include
 * a wait, so this changes the wall time of a step, not its instruction count. */
#if defined(PIL_UART_CMSDK) && !defined(PIL_POLL_ONLY)
#define PIL_NVIC_ISER0 (*(volatile uint32_t *)0xE000E100u)
#define PIL_NVIC_ICPR0 (*(volatile uint32_t *)0xE000E280u)
#define PIL_UART_RX_IRQ 0u          /* mps2 AN385/AN386/AN500: UART0 RX */
#define PIL_TIMER_IRQ 8u            /* CMSDK APB timer 0 */
#define PIL_TIMER_BASE 0x40000000u
#define PIL_UART_CTRL_RXINT 0x8u
#define PIL_UART_STATE_RXFULL 0x2u
#define PIL_UART_INT_RX 0x2u

static volatile uint32_t *pil_reg(uintptr_t base, uint32_t off)
{
    return (volatile uint32_t *)(base + off); /* NOLINT(performance-no-int-to-ptr) */
}

static void pil_idle_init(void)
{
    *pil_reg(PIL_TIMER_BASE, 0x0u) = 0u;                         /* CTRL: stopped */
    *pil_reg(PIL_TIMER_BASE, 0x8u) = PIL_UART_PCLK / 1000u - 1u; /* RELOAD: 1 ms */
    PIL_NVIC_ISER0 = (1u << PIL_UART_RX_IRQ) | (1u << PIL_TIMER_IRQ);
}

static void pil_idle(void *ctx)
{
    (void)ctx;
    volatile uint32_t *const uctrl = pil_reg(PIL_UART_BASE, 0x08u);
    __asm__ volatile("cpsid i" ::: "memory");
    *uctrl |= PIL_UART_CTRL_RXINT;
    *pil_reg(PIL_TIMER_BASE, 0x4u) = PIL_UART_PCLK / 1000u - 1u; /* VALUE */
    *pil_reg(PIL_TIMER_BASE, 0x0u) = 0x9u;                       /* enable, interrupt */
    if ((*pil_reg(PIL_UART_BASE, 0x04u) & PIL_UART_STATE_RXFULL) == 0u) {
        __asm__ volatile("wfi" ::: "memory");
    }
    *pil_reg(PIL_TIMER_BASE, 0x0u) = 0u;
    *uctrl &= ~PIL_UART_CTRL_RXINT;
    *pil_reg(PIL_UART_BASE, 0x0Cu) = PIL_UART_INT_RX;            /* INTCLEAR */
    *pil_reg(PIL_TIMER_BASE, 0xCu) = 1u;                         /* INTCLEAR */
    PIL_NVIC_ICPR0 = (1u << PIL_UART_RX_IRQ) | (1u << PIL_TIMER_IRQ);
    __asm__ volatile("dsb\n\tisb\n\tcpsie i" ::: "memory");
}
#else
static void pil_idle_init(void)
{
}
/* RISC-V virt: polled (its NS16550 hands over up to 14 bytes per main-loop turn). */
static void pil_idle(void *ctx)
{
    (void)ctx;
}
#endif

/* ---------------------------------------------------------------- tracking */
static int run_track(void)
{
    node_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.mode = NODE_MODE_TRACK;
    mfac_config_default(&cfg.tracker);
    cfg.iterations = 100u;
    cfg.diverge_limit = NV_R(1e6);
    cfg.seq0 = 1u;
    cfg.resend_us = 200000;
    cfg.timeout_us = 5000000;
    if (!parse_cmdline(apply_track, &cfg)) return NODE_EXIT_USAGE;

    can_if_t slcan;
    link_init(&slcan);
    static timed_t timed;
    memset(&timed, 0, sizeof timed);
    timed.inner = &slcan;
    const can_if_t can = { &timed, tm_init, tm_send, tm_receive };

    node_t *nd = &g_mem.track;
    const int rc = bm_node_main(nd, &cfg, &can, pil_idle, NULL, on_event, &timed);
    bm_puts("PIL exit ");
    bm_puti(rc);
    bm_puts(" steps ");
    bm_putu(timed.all_steps);
    bm_puts(" max ");
    bm_putu(timed.all_max);
    print_link_counters(&nd->s.counters);
    bm_puts("\n");
    return rc;
}

/* ---------------------------------------------------------------- planning */
typedef struct {
    const can_if_t *inner;     /* the SLCAN link */
    node_transport_t tp;       /* the planner transport over this wrapper */
    uint64_t rx_acc;           /* receive calls that returned a frame, since the last send */
    uint64_t rx_state;         /* rx_acc when the latest state completed */
    uint64_t t_state;          /* clock when the wait returned it */
    bool have_state;
    uint32_t last_seq;         /* seq of the latest command counted (a re-send is not a pass) */
    uint32_t passes;
    uint64_t max, sum;
} plan_timed_t;

static int ptm_init(void *ctx)
{
    plan_timed_t *t = ctx;
    return t->inner->init(t->inner->ctx);
}

static int ptm_send(void *ctx, const can_frame_t *f)
{
    plan_timed_t *t = ctx;
    return t->inner->send(t->inner->ctx, f);
}

static int ptm_receive(void *ctx, can_frame_t *f)
{
    plan_timed_t *t = ctx;
    const int r = t->inner->receive(t->inner->ctx, f);
    if (r == 1) t->rx_acc += clock_now() - g_t_term;
    return r;
}

static int ptp_send(void *ctx, const node_msg_t *m)
{
    plan_timed_t *t = ctx;
    const int r = t->tp.send(t->tp.ctx, m);
    const uint64_t now = clock_now();
    if (r == 0 && m->kind == NODE_MSG_PLAN_CMD && t->have_state &&
        (t->passes == 0u || m->u.plan_cmd.seq != t->last_seq)) {
        const uint64_t d = t->rx_state + (now - t->t_state);
        t->have_state = false;
        t->last_seq = m->u.plan_cmd.seq;
        t->passes += 1u;
        t->sum += d;
        if (d > t->max) t->max = d;
        bm_puts("PIL pass ");
        bm_putu(m->u.plan_cmd.j);
        bm_puts(" ");
        bm_putu(d);
        bm_puts("\n");
    }
    t->rx_acc = 0u;
    return r;
}

static int ptp_wait(void *ctx, int64_t deadline_us, node_msg_t *in)
{
    plan_timed_t *t = ctx;
    const int r = t->tp.wait(t->tp.ctx, deadline_us, in);
    if (r == 1 && in->kind == NODE_MSG_PLAN_STATE) {
        t->t_state = clock_now();
        t->rx_state = t->rx_acc;
        t->have_state = true;
    }
    return r;
}

static int64_t ptp_now(void *ctx)
{
    plan_timed_t *t = ctx;
    return t->tp.now_us(t->tp.ctx);
}

static int run_plan(void)
{
    node_plan_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    apf_config_default(&cfg.planner);
    cfg.seq0 = 1u;
    cfg.resend_us = 200000;
    cfg.timeout_us = 5000000;
    plan_args_t a = { &cfg, NULL, 0u, NULL, 0u };
    if (!parse_cmdline(apply_plan, &a)) return NODE_EXIT_USAGE;
    if (a.start == NULL || a.goal == NULL ||
        !parse_point(a.start, a.start_n, cfg.planner.dim, cfg.start) ||
        !parse_point(a.goal, a.goal_n, cfg.planner.dim, cfg.goal)) {
        bm_puts("PIL error: start= and goal= want dim comma-separated 16-hex-digit doubles\n");
        return NODE_EXIT_USAGE;
    }
    node_plan_t *np = &g_mem.plan.np;
    const char *param = NULL;
    if (node_plan_validate(&cfg, &param) != NAVCTL_OK ||
        node_plan_configure(np, &cfg) != NAVCTL_OK) {
        bm_puts("PIL error: invalid planner parameter ");
        bm_puts(param != NULL ? param : "?");
        bm_puts("\n");
        return NODE_EXIT_USAGE;
    }

    can_if_t slcan;
    link_init(&slcan);
    static plan_timed_t timed;
    memset(&timed, 0, sizeof timed);
    timed.inner = &slcan;
    const can_if_t can = { &timed, ptm_init, ptm_send, ptm_receive };
    if (pil_plan_link_init(&g_mem.plan.link, &can, pil_idle, NULL, &timed.tp) != 0) {
        return NODE_EXIT_TRANSPORT;
    }
    const node_transport_t tp = { &timed, ptp_send, ptp_wait, ptp_now };

    const int rc = node_plan_run(np, &tp, NULL, NULL);
    bm_puts("PIL plan passes ");
    bm_putu(timed.passes);
    bm_puts(" max ");
    bm_putu(timed.max);
    bm_puts(" sum ");
    bm_putu(timed.sum);
    bm_puts("\n");
    bm_puts("PIL exit ");
    bm_puti(rc);
    bm_puts(" steps ");
    bm_putu(timed.passes);
    bm_puts(" max ");
    bm_putu(timed.max);
    print_link_counters(&np->s.counters);
    const pil_plan_link_t *l = &g_mem.plan.link;
    bm_puts(" crc_errors ");
    bm_putu(l->crc_errors);
    bm_puts(" frame_errors ");
    bm_putu(l->malformed);
    bm_puts(" unknown_id ");
    bm_putu(l->unknown_id);
    bm_puts(" stray ");
    bm_putu(l->rx.stray);
    bm_puts("\n");
    return rc;
}

/* ---------------------------------------------------------------- main */
int main(void)
{
    uint64_t probe;
    g_instret = bm_instret(&probe);
    read_cmdline();
    bm_sh_exit(plan_mode() ? run_plan() : run_track());
}
