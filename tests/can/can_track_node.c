/*
 * can_track_node.c - test harness: the node loop (firmware/loop) with the tracker over the
 * SocketCAN port, for tests/sil/test_can.py until navctl-node has `--transport can`. The same
 * configuration hash and output lines as navctl-node:
 *   can_track_node --ifname vcan0 [--law L] [--alpha A] [--K N] [--iterations N]
 *                  [--experiment-id ID] [--resend-ms N] [--timeout-ms N] [--log FILE]
 * prints "iteration N mse X max_abs_e Y" (%.17g) per iteration, then "status", "counters" and
 * "port" lines; exit code = the node's (0 done, 2 usage, 3 diverged, 4 plant lost, 5 transport,
 * 6 mismatch).
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_port.h"
#include "channels.h"
#include "mfac.h"
#include "node.h"

static node_t g_node;
static can_port_t g_port;

static void on_event(void *ctx, const node_t *nd, node_event_t ev)
{
    (void)ctx;
    if (ev == NODE_EV_ITERATION_END) {
        printf("iteration %u mse %.17g max_abs_e %.17g\n", nd->iteration, (double)nd->last_mse,
               (double)nd->last_max_abs_e);
        fflush(stdout);
    }
}

static int usage(void)
{
    fprintf(stderr, "usage: can_track_node --ifname IF [--law conventional|exponential] "
            "[--alpha A] [--K N] [--iterations N] [--experiment-id ID] [--resend-ms N] "
            "[--timeout-ms N] [--log FILE]\n");
    return NODE_EXIT_USAGE;
}

int main(int argc, char **argv)
{
    node_config_t cfg;
    mfac_config_default(&cfg.tracker);
    cfg.mode = NODE_MODE_TRACK;
    cfg.iterations = 100u;
    cfg.diverge_limit = 1e6;
    cfg.seq0 = 1u;
    cfg.resend_us = 200000;
    cfg.timeout_us = 5000000;
    const char *ifname = NULL, *log_path = NULL, *experiment = "";
    for (int i = 1; i < argc; i += 2) {
        if (i + 1 >= argc) {
            return usage();
        }
        const char *a = argv[i], *v = argv[i + 1];
        char *end = NULL;
        if (strcmp(a, "--ifname") == 0) {
            ifname = v;
        } else if (strcmp(a, "--log") == 0) {
            log_path = v;
        } else if (strcmp(a, "--experiment-id") == 0) {
            experiment = v;
        } else if (strcmp(a, "--law") == 0) {
            if (strcmp(v, "conventional") == 0) {
                cfg.tracker.law = MFAC_LAW_CONVENTIONAL;
            } else if (strcmp(v, "exponential") == 0) {
                cfg.tracker.law = MFAC_LAW_EXPONENTIAL;
            } else {
                return usage();
            }
        } else if (strcmp(a, "--alpha") == 0) {
            cfg.tracker.alpha = (navctl_real_t)strtod(v, &end);
        } else if (strcmp(a, "--K") == 0) {
            cfg.tracker.K = (uint32_t)strtoul(v, &end, 10);
        } else if (strcmp(a, "--iterations") == 0) {
            cfg.iterations = (uint32_t)strtoul(v, &end, 10);
        } else if (strcmp(a, "--resend-ms") == 0) {
            cfg.resend_us = (int64_t)strtol(v, &end, 10) * 1000;
        } else if (strcmp(a, "--timeout-ms") == 0) {
            cfg.timeout_us = (int64_t)strtol(v, &end, 10) * 1000;
        } else {
            return usage();
        }
        if (end != NULL && (*end != '\0' || end == v)) {
            return usage();
        }
    }
    if (ifname == NULL) {
        return usage();
    }
    char text[512];
    const int tn = snprintf(text, sizeof text, "%s;K=%" PRIu32 ";iterations=%" PRIu32
                            ";experiment=%s", NAVCTL_TRACK_CONFIG_TAG, cfg.tracker.K,
                            cfg.iterations, experiment);
    if (tn < 0 || (size_t)tn >= sizeof text) {
        return usage();
    }
    cfg.config_hash = node_fnv1a64(text, (uint32_t)tn);
    const char *param = NULL;
    if (node_validate(&cfg, &param) != NAVCTL_OK || node_configure(&g_node, &cfg) != NAVCTL_OK) {
        fprintf(stderr, "can_track_node: invalid parameter %s\n", param != NULL ? param : "?");
        return NODE_EXIT_USAGE;
    }
    can_port_handle_signals();
    if (can_port_open(&g_port, "can_track_node", ifname, CAN_ROLE_NODE, log_path) != 0) {
        return NODE_EXIT_TRANSPORT;
    }
    node_transport_t tp;
    can_port_transport(&g_port, &tp);
    const int64_t t0 = can_port_now_us();
    int code = node_run(&g_node, &tp, on_event, NULL);
    const int64_t dt = can_port_now_us() - t0;
    const can_port_stats_t ps = g_port.stats;
    if (can_port_close(&g_port) != 0 && code == NODE_EXIT_DONE) {
        fprintf(stderr, "can_track_node: the CAN log is incomplete\n");
        code = NODE_EXIT_TRANSPORT;
    }
    const node_counters_t *c = &g_node.counters;
    printf("status %d iterations_done %" PRIu32 " hash %016" PRIx64 " seconds %.3f\n", code,
           g_node.iterations_done, cfg.config_hash, (double)dt / 1e6);
    printf("counters rx %" PRIu32 " tx %" PRIu32 " resends %" PRIu32 " duplicates %" PRIu32
           " stale %" PRIu32 " unexpected %" PRIu32 " malformed %" PRIu32 " timeouts %" PRIu32 "\n",
           c->rx, c->tx, c->resends, c->duplicates, c->stale, c->unexpected, c->malformed,
           c->timeouts);
    printf("port rx_frames %" PRIu32 " tx_frames %" PRIu32 " rx_inputs %" PRIu32 " malformed %"
           PRIu32 " crc_errors %" PRIu32 " unknown_id %" PRIu32 " error_frames %" PRIu32
           " enobufs %" PRIu32 " rx_dropped %" PRIu32 "\n", ps.rx_frames, ps.tx_frames,
           ps.rx_inputs, ps.malformed, ps.crc_errors, ps.unknown_id, ps.error_frames, ps.enobufs,
           ps.rx_dropped);
    return code;
}
