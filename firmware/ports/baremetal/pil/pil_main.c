/*
 * pil_main.c - the processor-in-the-loop image: the node's tracking task (firmware/loop, the
 * same code as every other port) on the board's UART, with no plant inside. The lockstep
 * messages travel as the frame layer's CAN FD frames (can_codec.c: same ids, seq and CRC as
 * SocketCAN) in SLCAN lines (can_slcan.c); a host bridge (the SIL harness) forwards them
 * to the plant.
 *
 * Configuration: the semihosting command line (qemu -append "key=value ..."): law=conventional|
 * exponential, K, iterations, seq0, resend_us, timeout_us (decimal), hash (16 hex digits: the
 * node's configuration hash), and eta rho lambda mu alpha beta phi1 eps diverge (16 hex
 * digits: the IEEE-754 bits of a double, converted to the image's real type). Missing keys keep
 * SPEC's defaults; a malformed one ends the run with exit code 2.
 *
 * Console (semihosting, between steps): "PIL clock instret|ticks HZ", per iteration
 * "PIL iter N steps S max M sum T" (the cost of the steps of that iteration in clock units:
 * from the receive call that returned the state to the end of the command's last UART byte,
 * i.e. SLCAN and frame decoding, node_step with the tracker, frame and SLCAN encoding, the
 * UART writes), and at the end "PIL exit RC ..." with the link's counters. The exit status
 * (semihosting) is the node's exit code.
 */
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "bm_io.h"
#include "bm_main.h"
#include "can_slcan.h"
#include "node.h"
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

static node_t g_node;
static char g_cmdline[512];

/* ---------------------------------------------------------------- the step clock */
static bool g_instret;

static uint64_t clock_now(void)
{
    uint64_t n;
    if (g_instret && bm_instret(&n)) return n;
    return bm_tick_count();
}

typedef struct {
    const can_if_t *inner;
    uint64_t t_state;   /* clock before the receive call that returned the latest state */
    bool have_state;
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
    if (r == 0 && f->id == ID_TRACK_CMD && t->have_state) {
        const uint64_t d = clock_now() - t->t_state;
        t->have_state = false;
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
    const uint64_t t0 = clock_now();
    const int r = t->inner->receive(t->inner->ctx, f);
    if (r == 1 && f->id == ID_TRACK_STATE) {
        t->t_state = t0;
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

/* One key=value token into cfg; false for an unknown key or a malformed value. */
static bool apply(node_config_t *cfg, const char *k, size_t kn, const char *v, size_t vn)
{
    mfac_config_t *t = &cfg->tracker;
    uint64_t x = 0u;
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
    if (key_is(k, kn, "seq0")) {
        if (!parse_dec(v, vn, 0xFFFFFFFFu, &x)) return false;
        cfg->seq0 = (uint32_t)x;
        return true;
    }
    if (key_is(k, kn, "resend_us")) {
        if (!parse_dec(v, vn, 3600000000u, &x)) return false;
        cfg->resend_us = (int64_t)x;
        return true;
    }
    if (key_is(k, kn, "timeout_us")) {
        if (!parse_dec(v, vn, 3600000000u, &x)) return false;
        cfg->timeout_us = (int64_t)x;
        return true;
    }
    if (key_is(k, kn, "hash")) return parse_hex64(v, vn, &cfg->config_hash);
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

/* Applies every key=value token of the command line (other tokens, like the image's name,
 * are skipped); false at the first bad one (printed). */
static bool parse_cmdline(node_config_t *cfg)
{
    const char *p = g_cmdline;
    while (*p != '\0') {
        while (*p == ' ') ++p;
        const char *tok = p;
        while (*p != '\0' && *p != ' ') ++p;
        const size_t n = (size_t)(p - tok);
        const char *eq = memchr(tok, '=', n);
        if (n == 0u || eq == NULL) continue;
        if (!apply(cfg, tok, (size_t)(eq - tok), eq + 1, n - (size_t)(eq - tok) - 1u)) {
            bm_puts("PIL error: bad option ");
            char one[2] = { 0, 0 };
            for (const char *c = tok; c < p; ++c) {
                one[0] = *c;
                bm_puts(one);
            }
            bm_puts("\n");
            return false;
        }
    }
    return true;
}

/* ---------------------------------------------------------------- main */
int main(void)
{
    uint64_t probe;
    g_instret = bm_instret(&probe);
    read_cmdline();

    node_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.mode = NODE_MODE_TRACK;
    mfac_config_default(&cfg.tracker);
    cfg.iterations = 100u;
    cfg.diverge_limit = NV_R(1e6);
    cfg.seq0 = 1u;
    cfg.resend_us = 200000;
    cfg.timeout_us = 5000000;
    if (!parse_cmdline(&cfg)) bm_sh_exit(NODE_EXIT_USAGE);

    bm_uart_t uart;
#if defined(PIL_UART_CMSDK)
    static uart_cmsdk_t dev;
    uart_cmsdk_init(&dev, PIL_UART_BASE, PIL_UART_PCLK, 115200u, &uart);
#else
    static uart_ns16550_t dev;
    uart_ns16550_init(&dev, PIL_UART_BASE, &uart);
#endif
    static can_slcan_t link;
    can_if_t slcan;
    can_slcan_if(&slcan, &link, &uart);
    static timed_t timed;
    memset(&timed, 0, sizeof timed);
    timed.inner = &slcan;
    const can_if_t can = { &timed, tm_init, tm_send, tm_receive };

    bm_puts("PIL clock ");
    bm_puts(g_instret ? "instret 0" : "ticks ");
    if (!g_instret) bm_putu(bm_tick_hz());
    bm_puts("\n");
    bm_flush();

    const int rc = bm_node_main(&g_node, &cfg, &can, NULL, NULL, on_event, &timed);
    bm_puts("PIL exit ");
    bm_puti(rc);
    bm_puts(" steps ");
    bm_putu(timed.all_steps);
    bm_puts(" max ");
    bm_putu(timed.all_max);
    bm_puts(" tx_lines ");
    bm_putu(link.tx_lines);
    bm_puts(" rx_lines ");
    bm_putu(link.rx_lines);
    bm_puts(" rx_errors ");
    bm_putu(link.rx_errors);
    bm_puts(" rx_long ");
    bm_putu(link.rx_long);
    bm_puts(" overruns ");
    bm_putu(dev.overruns);
    bm_puts(" resends ");
    bm_putu(g_node.s.counters.resends);
    bm_puts(" malformed ");
    bm_putu(g_node.s.counters.malformed);
    bm_puts(" timeouts ");
    bm_putu(g_node.s.counters.timeouts);
    bm_puts("\n");
    bm_sh_exit(rc);
}
