/*
 * rt.h - real-time mode of the Linux node (navctl-node --period-us N).
 *
 * The node's loop (node_run over a node_transport_t) is unchanged: rt wraps the port's
 * transport so that the node acts only at absolute deadlines t0 + i * period
 * (clock_nanosleep, TIMER_ABSTIME, CLOCK_MONOTONIC). At each deadline it takes the inputs
 * that arrived since the last one and computes from the latest state (the answer to its
 * outstanding request); once it has sent a new request the period is over. If that answer
 * has not arrived by the deadline the sample is late: the node only handles time (re-sends,
 * time-out) and looks again at the next deadline. Set-up can lock memory (mlockall) and ask
 * for SCHED_FIFO and a CPU; it says when it falls back. Statistics are static (no heap).
 */
#ifndef NAVCTL_RT_H
#define NAVCTL_RT_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "transport.h"

/* Wake-up latencies are binned by microsecond up to this bound; later ones share one bin. */
#define RT_HIST_BINS_US 10000u

/* What the real-time mode was asked for. */
typedef struct {
    int64_t period_us;   /* loop period, microseconds, 1..10000000 */
    int rt_priority;     /* SCHED_FIFO priority 1..99; 0 = keep the default scheduler */
    int cpu;             /* CPU to pin the node to; -1 = no affinity */
    bool lock_memory;    /* mlockall(MCL_CURRENT | MCL_FUTURE) */
} rt_config_t;

/* What happened (filled by rt_setup and the wrapped transport). */
typedef struct {
    uint64_t periods;        /* deadlines the node woke for */
    uint64_t computed;       /* periods that ended with a new request (a step computed) */
    uint64_t late;           /* periods whose awaited answer had not arrived at the deadline */
    uint64_t overruns;       /* deadlines missed: passed before the node was ready to wait */
    int64_t jitter_max_us;   /* largest wake-up latency (after the deadline), microseconds */
    int64_t jitter_sum_us;   /* sum of the wake-up latencies, microseconds */
    int64_t compute_max_us;  /* largest time from wake-up to the new request, microseconds */
    uint32_t hist_us[RT_HIST_BINS_US + 1u]; /* [i] = latencies in [i, i+1) us; last: >= bound */
    bool memory_locked;      /* mlockall succeeded */
    bool fifo;               /* SCHED_FIFO is in effect */
    bool pinned;             /* the CPU affinity is in effect */
    char notes[512];         /* fall-backs, "; "-separated (also printed at set-up) */
} rt_stats_t;

/* Moves every input already waiting at the transport into its queue without blocking;
 * returns >= 0, or < 0 on a transport error. */
typedef int (*rt_pump_fn)(void *ctx);

/* The wrapped transport's state (caller-owned, static in the port). */
typedef struct {
    rt_config_t cfg;
    node_transport_t inner;
    rt_pump_fn pump;
    void *pump_ctx;
    rt_stats_t *st;
    int64_t next_us;         /* the next deadline, monotonic microseconds */
    int64_t wake_us;         /* when the node woke for the current period */
    bool open;               /* inside a period (inputs are being taken) */
    bool started;            /* the first deadline has been set */
    bool armed;              /* next_us is the deadline to sleep to (not yet reached) */
    bool have_req;           /* last_req_seq is valid */
    uint32_t last_req_seq;   /* seq of the latest request sent (a re-send repeats it) */
} rt_t;

/* Checks cfg: 0 if valid, else -1 and *param = the option at fault ("period-us",
 * "rt-priority", "cpu"). */
int rt_validate(const rt_config_t *cfg, const char **param);

/* Applies cfg's memory lock, scheduler and affinity, recording in *st what took effect;
 * prints each fall-back (not permitted, unsupported) on stderr prefixed by prog. */
void rt_setup(const char *prog, const rt_config_t *cfg, rt_stats_t *st);

/* Sets rt up to wrap inner (pump: the port's non-blocking input pump) and fills *out with
 * the real-time transport to pass to node_run. st must be zeroed or come from rt_setup. */
void rt_wrap(rt_t *rt, const rt_config_t *cfg, const node_transport_t *inner, rt_pump_fn pump,
             void *pump_ctx, rt_stats_t *st, node_transport_t *out);

/* Wake-up latency at quantile q (0..1) from the histogram, microseconds (the exact maximum
 * when it falls in the last bin); 0 when there are no samples. */
int64_t rt_percentile_us(const rt_stats_t *st, double q);

/* Prints the counters, p50 / p99 / max and a histogram (power-of-two-ish bins) to f. */
void rt_print_report(FILE *f, const rt_config_t *cfg, const rt_stats_t *st);

/* Writes the same figures as JSON to path; false (and errno) if it cannot. */
bool rt_write_json(const char *path, const rt_config_t *cfg, const rt_stats_t *st);

#endif /* NAVCTL_RT_H */
