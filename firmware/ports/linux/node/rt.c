/* rt.c - real-time mode of the Linux node (see rt.h). */
#define _GNU_SOURCE /* sched_setaffinity, CPU_SET */
#include "rt.h"

#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#define RT_PERIOD_MAX_US 10000000
#define US_PER_S 1000000

/* Edges (us) of the printed histogram's bins; the last bin is open-ended. */
static const int64_t k_edges_us[] = { 0, 1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000,
                                      (int64_t)RT_HIST_BINS_US };
#define N_EDGES (sizeof k_edges_us / sizeof k_edges_us[0])

static int64_t mono_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * US_PER_S + (int64_t)(ts.tv_nsec / 1000);
}

static void note(rt_stats_t *st, const char *prog, const char *msg, int err)
{
    fprintf(stderr, "%s: real-time: %s%s%s\n", prog, msg, err ? ": " : "", err ? strerror(err) : "");
    const size_t used = strlen(st->notes);
    if (used + 3u < sizeof st->notes) {
        (void)snprintf(st->notes + used, sizeof st->notes - used, "%s%s%s%s", used ? "; " : "",
                       msg, err ? ": " : "", err ? strerror(err) : "");
    }
}

int rt_validate(const rt_config_t *cfg, const char **param)
{
    const char *dummy;
    if (param == NULL) param = &dummy;
    *param = NULL;
    if (cfg == NULL) return -1;
    if (cfg->period_us < 1 || cfg->period_us > RT_PERIOD_MAX_US) { *param = "period-us"; return -1; }
    if (cfg->rt_priority < 0 || cfg->rt_priority > 99) { *param = "rt-priority"; return -1; }
    if (cfg->cpu < -1 || cfg->cpu >= CPU_SETSIZE) { *param = "cpu"; return -1; }
    return 0;
}

void rt_setup(const char *prog, const rt_config_t *cfg, rt_stats_t *st)
{
    memset(st, 0, sizeof *st);
    if (cfg->lock_memory) {
        if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) st->memory_locked = true;
        else note(st, prog, "mlockall failed, memory not locked (continuing)", errno);
    }
    if (cfg->cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(cfg->cpu, &set);
        if (sched_setaffinity(0, sizeof set, &set) == 0) st->pinned = true;
        else note(st, prog, "CPU affinity not applied, running on any CPU", errno);
    }
    if (cfg->rt_priority > 0) {
        struct sched_param sp;
        memset(&sp, 0, sizeof sp);
        sp.sched_priority = cfg->rt_priority;
        if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) st->fifo = true;
        else note(st, prog, "SCHED_FIFO not permitted, falling back to the default scheduler", errno);
    }
}

/* ---------------------------------------------------------------- the wrapped transport */

static void record_wake(rt_stats_t *st, int64_t late_us)
{
    if (late_us < 0) late_us = 0;
    st->periods += 1u;
    st->jitter_sum_us += late_us;
    if (late_us > st->jitter_max_us) st->jitter_max_us = late_us;
    const uint32_t bin = late_us >= (int64_t)RT_HIST_BINS_US ? RT_HIST_BINS_US : (uint32_t)late_us;
    st->hist_us[bin] += 1u;
}

/* Sleeps until the next deadline (skipping, and counting, those already passed). Returns 0
 * once the deadline is reached, 1 if a signal interrupted the sleep. */
static int sleep_to_deadline(rt_t *rt)
{
    const int64_t now = mono_us();
    if (!rt->started) {
        rt->started = true;
        rt->armed = true;
        rt->next_us = now + rt->cfg.period_us;
    } else if (!rt->armed) {
        /* the period that just ended: its successor, unless that has passed already */
        rt->armed = true;
        rt->next_us += rt->cfg.period_us;
        while (rt->next_us <= now) {
            rt->next_us += rt->cfg.period_us;
            rt->st->overruns += 1u;
        }
    }
    struct timespec ts;
    ts.tv_sec = (time_t)(rt->next_us / US_PER_S);
    ts.tv_nsec = (long)((rt->next_us % US_PER_S) * 1000);
    const int r = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
    return r == EINTR ? 1 : 0;
}

static int rt_send(void *ctx, const node_msg_t *m)
{
    rt_t *rt = ctx;
    const int r = rt->inner.send(rt->inner.ctx, m);
    if (r < 0) return r;
    uint32_t seq = 0u;
    bool request = true;
    if (m->kind == NODE_MSG_RUN) seq = m->u.run.seq;
    else if (m->kind == NODE_MSG_TRACK_CMD) seq = m->u.cmd.seq;
    else request = false;
    if (request && (!rt->have_req || seq != rt->last_req_seq)) {
        /* a new request (not a re-send): this period's computation is done */
        rt->have_req = true;
        rt->last_req_seq = seq;
        if (rt->open) {
            rt->open = false;
            rt->st->computed += 1u;
            const int64_t c = mono_us() - rt->wake_us;
            if (c > rt->st->compute_max_us) rt->st->compute_max_us = c;
        }
    }
    return 0;
}

static int rt_wait(void *ctx, int64_t deadline_us, node_msg_t *in)
{
    rt_t *rt = ctx;
    (void)deadline_us; /* time is handled at the period's deadlines */
    in->kind = NODE_MSG_NONE;
    if (!rt->open) {
        if (sleep_to_deadline(rt) != 0) {
            /* a signal: the port reports it (interrupted) or it was harmless */
            return rt->inner.wait(rt->inner.ctx, INT64_MIN, in);
        }
        rt->armed = false;
        rt->wake_us = mono_us();
        record_wake(rt->st, rt->wake_us - rt->next_us);
        rt->open = true;
        if (rt->pump(rt->pump_ctx) < 0) return -1;
    }
    const int r = rt->inner.wait(rt->inner.ctx, INT64_MIN, in); /* queued inputs only */
    if (r != 0) return r;
    /* nothing (more) arrived by this deadline and no new request went out: a late sample.
     * The node handles time now (re-send, time-out) and looks again at the next deadline. */
    rt->open = false;
    rt->st->late += 1u;
    return 0;
}

static int64_t rt_now(void *ctx)
{
    rt_t *rt = ctx;
    return rt->inner.now_us(rt->inner.ctx);
}

void rt_wrap(rt_t *rt, const rt_config_t *cfg, const node_transport_t *inner, rt_pump_fn pump,
             void *pump_ctx, rt_stats_t *st, node_transport_t *out)
{
    memset(rt, 0, sizeof *rt);
    rt->cfg = *cfg;
    rt->inner = *inner;
    rt->pump = pump;
    rt->pump_ctx = pump_ctx;
    rt->st = st;
    out->ctx = rt;
    out->send = rt_send;
    out->wait = rt_wait;
    out->now_us = rt_now;
}

/* ---------------------------------------------------------------- reports */

int64_t rt_percentile_us(const rt_stats_t *st, double q)
{
    if (st->periods == 0u) return 0;
    if (q < 0.0) q = 0.0;
    if (q > 1.0) q = 1.0;
    uint64_t rank = (uint64_t)(q * (double)st->periods);
    if ((double)rank < q * (double)st->periods) rank += 1u; /* ceil */
    if (rank < 1u) rank = 1u;
    uint64_t cum = 0u;
    for (uint32_t i = 0u; i <= RT_HIST_BINS_US; ++i) {
        cum += st->hist_us[i];
        if (cum >= rank) return i == RT_HIST_BINS_US ? st->jitter_max_us : (int64_t)i;
    }
    return st->jitter_max_us;
}

static uint64_t bin_count(const rt_stats_t *st, int64_t lo, int64_t hi)
{
    uint64_t n = 0u;
    for (int64_t i = lo; i < hi && i <= (int64_t)RT_HIST_BINS_US; ++i) n += st->hist_us[i];
    return n;
}

static double mean_us(const rt_stats_t *st)
{
    return st->periods ? (double)st->jitter_sum_us / (double)st->periods : 0.0;
}

void rt_print_report(FILE *f, const rt_config_t *cfg, const rt_stats_t *st)
{
    fprintf(f, "realtime period_us %lld periods %llu computed %llu late %llu overruns %llu "
            "mlockall %s sched_fifo %s cpu %s\n", (long long)cfg->period_us,
            (unsigned long long)st->periods, (unsigned long long)st->computed,
            (unsigned long long)st->late, (unsigned long long)st->overruns,
            st->memory_locked ? "yes" : "no", st->fifo ? "yes" : "no",
            st->pinned ? "pinned" : "any");
    fprintf(f, "jitter_us p50 %lld p99 %lld max %lld mean %.2f compute_max_us %lld\n",
            (long long)rt_percentile_us(st, 0.50), (long long)rt_percentile_us(st, 0.99),
            (long long)st->jitter_max_us, mean_us(st), (long long)st->compute_max_us);
    fprintf(f, "jitter histogram (wake-up latency after the deadline, us):\n");
    for (size_t b = 0u; b < N_EDGES; ++b) {
        const int64_t lo = k_edges_us[b];
        const int64_t hi = b + 1u < N_EDGES ? k_edges_us[b + 1u] : INT64_MAX;
        const uint64_t n = bin_count(st, lo, hi);
        if (hi == INT64_MAX) fprintf(f, "  >= %-12lld %10llu\n", (long long)lo, (unsigned long long)n);
        else fprintf(f, "  %5lld .. %-6lld %10llu\n", (long long)lo, (long long)hi, (unsigned long long)n);
    }
}

static void json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s != '\0'; ++s) {
        const unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') fprintf(f, "\\%c", c);
        else if (c < 0x20u) fprintf(f, "\\u%04x", c);
        else fputc(c, f);
    }
    fputc('"', f);
}

bool rt_write_json(const char *path, const rt_config_t *cfg, const rt_stats_t *st)
{
    FILE *f = fopen(path, "w");
    if (f == NULL) return false;
    fprintf(f, "{\"period_us\": %lld, \"rt_priority\": %d, \"cpu\": %d, \"periods\": %llu, "
            "\"computed\": %llu, \"late\": %llu, \"overruns\": %llu,\n",
            (long long)cfg->period_us, cfg->rt_priority, cfg->cpu,
            (unsigned long long)st->periods, (unsigned long long)st->computed,
            (unsigned long long)st->late, (unsigned long long)st->overruns);
    fprintf(f, " \"mlockall\": %s, \"sched_fifo\": %s, \"pinned\": %s, \"notes\": ",
            st->memory_locked ? "true" : "false", st->fifo ? "true" : "false",
            st->pinned ? "true" : "false");
    json_string(f, st->notes);
    fprintf(f, ",\n \"jitter_us\": {\"p50\": %lld, \"p99\": %lld, \"max\": %lld, \"mean\": %.3f},"
            " \"compute_max_us\": %lld,\n \"histogram\": [",
            (long long)rt_percentile_us(st, 0.50), (long long)rt_percentile_us(st, 0.99),
            (long long)st->jitter_max_us, mean_us(st), (long long)st->compute_max_us);
    for (size_t b = 0u; b < N_EDGES; ++b) {
        const int64_t lo = k_edges_us[b];
        const bool last = b + 1u == N_EDGES;
        const int64_t hi = last ? INT64_MAX : k_edges_us[b + 1u];
        fprintf(f, "%s{\"lo_us\": %lld, \"hi_us\": ", b ? ", " : "", (long long)lo);
        if (last) fprintf(f, "null");
        else fprintf(f, "%lld", (long long)hi);
        fprintf(f, ", \"count\": %llu}", (unsigned long long)bin_count(st, lo, hi));
    }
    fprintf(f, "]}\n");
    const bool ok = ferror(f) == 0;
    return fclose(f) == 0 && ok;
}
