/*
 * bm_main.h - the bare-metal node main loop: configure the node (firmware/loop/node.h) and
 * run the same fixed-step loop as the Linux node, over CAN. A board's main() sets up its
 * clock, tick and CAN driver, then calls bm_node_main.
 */
#ifndef NAVCTL_BM_MAIN_H
#define NAVCTL_BM_MAIN_H

#include "bm_transport.h"
#include "node.h"

/* Validates cfg into nd (caller-owned, static storage: about 33 kB at the default capacity),
 * runs node_run over can until the run is done and returns the node's exit code
 * (NODE_EXIT_USAGE for an invalid cfg, NODE_EXIT_TRANSPORT if the CAN driver fails to start).
 * on_event (may be NULL) sees every node event, as on Linux. */
int bm_node_main(node_t *nd, const node_config_t *cfg, const can_if_t *can, bm_idle_fn idle,
                 void *idle_ctx, node_event_fn on_event, void *event_ctx);

#endif
