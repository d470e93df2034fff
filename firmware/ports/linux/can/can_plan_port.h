/*
 * can_plan_port.h - the SocketCAN port for the planner mode: the node_transport_t of
 * firmware/loop/transport.h over an open can_port_t (can_port.h), with the multi-frame
 * messages of can_plan_frames.h. The node receives RunPlant, PlanState and PlanSources; any
 * other frame of the navctl block is counted as unknown (can_port_stats_t.unknown_id), bad
 * frames as crc_errors / malformed and handed to the loop as MALFORMED. No heap: the state
 * (with the assembler, about 6.5 kB) is caller-owned.
 * The navigation mode uses the same port bound with can_plan_port_init_nav: it also receives
 * NavState (can_nav_frames.h) and sends the navigation's commands and lap reports.
 */
#ifndef NAVCTL_CAN_PLAN_PORT_H
#define NAVCTL_CAN_PLAN_PORT_H

#include <stdbool.h>
#include <stdint.h>

#include "can_plan_frames.h"
#include "can_port.h"
#include "transport.h"

typedef struct {
    can_port_t *port;  /* opened with CAN_ROLE_NODE */
    can_plan_rx_t rx;  /* the state being assembled / the input handed out */
    bool nav;          /* navigation mode: NavState is an input too */
} can_plan_port_t;

/* Binds pp to the open port (its counters stay in port->stats; rx.stray counts late parts). */
void can_plan_port_init(can_plan_port_t *pp, can_port_t *port);

/* As can_plan_port_init, for the navigation mode (planner phase, then NavState / NavCmd). */
void can_plan_port_init_nav(can_plan_port_t *pp, can_port_t *port);

/* Sends every frame of m (can_nav_frames_encode: the planner's and the navigation's outputs). 0, or -1 on a transport or encoding error. */
int can_plan_port_send(can_plan_port_t *pp, const node_msg_t *m);

/* Waits until deadline_us for one complete input: 1 and *in filled (a state points into pp,
 * valid until the next call), 0 at the deadline (in->kind = NODE_MSG_NONE), -1 on a transport
 * error or after SIGINT/SIGTERM. */
int can_plan_port_wait(can_plan_port_t *pp, int64_t deadline_us, node_msg_t *in);

/* Fills *tp with functions over pp. */
void can_plan_port_transport(can_plan_port_t *pp, node_transport_t *tp);

#endif /* NAVCTL_CAN_PLAN_PORT_H */
