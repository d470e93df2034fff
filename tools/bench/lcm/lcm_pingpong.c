/*
 * lcm_pingpong.c - navctl-lcm-pingpong: the bare round trip over the same LCM bus the SIL uses
 * (the baseline of the SIL's lockstep rate). `--role echo` answers every PING with a PONG of the
 * same bytes; `--role ping` sends N pings one at a time (lockstep) and prints the round-trip
 * percentiles and the rate. Run both inside one private network namespace (tools/bench/sil.py).
 */
#include <errno.h>
#include <poll.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/lcm.h>

#include "channels.h"
#include "lcm_url.h"

#define PAYLOAD_BYTES 57 /* the size of an encoded tracker message */

static lcm_t *g_lcm;
static int g_got;
static long g_echoed;
static long g_count = 10000;

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void on_ping(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    (void)ch; (void)u;
    lcm_publish(g_lcm, "BENCH_PONG", rb->data, rb->data_size);
    ++g_echoed;
}

static void on_pong(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    (void)ch; (void)u; (void)rb;
    g_got = 1;
}

static int cmp_i64(const void *a, const void *b)
{
    const int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

static int wait_handle(int ms)
{
    struct pollfd p = { lcm_get_fileno(g_lcm), POLLIN, 0 };
    const int r = poll(&p, 1, ms);
    if (r > 0) return lcm_handle(g_lcm) == 0 ? 1 : -1;
    return r < 0 && errno != EINTR ? -1 : 0;
}

int main(int argc, char **argv)
{
    const char *role = NULL, *url = NAVCTL_DEFAULT_LCM_URL;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (strcmp(argv[i], "--role") == 0) role = argv[i + 1];
        else if (strcmp(argv[i], "--count") == 0) g_count = strtol(argv[i + 1], NULL, 10);
        else if (strcmp(argv[i], "--lcm-url") == 0) url = argv[i + 1];
    }
    if (role == NULL || g_count < 1 || g_count > 10000000) {
        fprintf(stderr, "usage: navctl-lcm-pingpong --role echo|ping [--count N] [--lcm-url URL]\n");
        return 2;
    }
    url = navctl_lcm_url_resolve(url); /* as lcm_create does; then the network rule */
    if (!navctl_lcm_url_network_ok("navctl-lcm-pingpong", url)) return 5;
    g_lcm = lcm_create(url);
    if (g_lcm == NULL) return 5;
    if (strcmp(role, "echo") == 0) {
        lcm_subscribe(g_lcm, "BENCH_PING", on_ping, NULL);
        while (g_echoed < g_count + 1) /* + 1 warm-up */
            if (wait_handle(10000) <= 0) break;
        lcm_destroy(g_lcm);
        return 0;
    }
    lcm_subscribe(g_lcm, "BENCH_PONG", on_pong, NULL);
    int64_t *rtt = malloc(sizeof *rtt * (size_t)g_count);
    if (rtt == NULL) return 5;
    uint8_t buf[PAYLOAD_BYTES] = { 0 };
    /* warm-up: repeat the first ping until the echo is there */
    for (int tries = 0; !g_got && tries < 500; ++tries) {
        lcm_publish(g_lcm, "BENCH_PING", buf, sizeof buf);
        while (!g_got && wait_handle(20) > 0) {}
    }
    if (!g_got) { fprintf(stderr, "no echo\n"); free(rtt); lcm_destroy(g_lcm); return 4; }
    const int64_t t0 = now_ns();
    for (long i = 0; i < g_count; ++i) {
        g_got = 0;
        memcpy(buf, &i, sizeof i);
        const int64_t a = now_ns();
        lcm_publish(g_lcm, "BENCH_PING", buf, sizeof buf);
        while (!g_got) if (wait_handle(5000) <= 0) { fprintf(stderr, "lost\n"); free(rtt); lcm_destroy(g_lcm); return 4; }
        rtt[i] = now_ns() - a;
    }
    const double secs = (double)(now_ns() - t0) / 1e9;
    qsort(rtt, (size_t)g_count, sizeof *rtt, cmp_i64);
    const long i50 = g_count / 2, i99 = (g_count * 99) / 100;
    printf("round_trips %ld per_s %.1f p50_us %.1f p99_us %.1f max_us %.1f\n", g_count,
           (double)g_count / secs, (double)rtt[i50] / 1e3,
           (double)rtt[i99] / 1e3, (double)rtt[g_count - 1] / 1e3);
    free(rtt);
    lcm_destroy(g_lcm);
    return 0;
}
