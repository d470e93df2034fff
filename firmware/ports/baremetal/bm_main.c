/* bm_main.c - the bare-metal node main loop (see bm_main.h). */
#include "bm_main.h"

int bm_node_main(node_t *nd, const node_config_t *cfg, const can_if_t *can, bm_idle_fn idle,
                 void *idle_ctx, node_event_fn on_event, void *event_ctx)
{
    if (node_configure(nd, cfg) != NAVCTL_OK) return NODE_EXIT_USAGE;
    bm_transport_t t;
    node_transport_t tp;
    if (bm_transport_init(&t, can, idle, idle_ctx, &tp) != 0) return NODE_EXIT_TRANSPORT;
    return node_run(nd, &tp, on_event, event_ctx);
}
