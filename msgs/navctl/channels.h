/*
 * channels.h - LCM channel names of the navctl exchange (C side; sil/transport/lcm_bus.py holds
 * the same names for Python). One type per channel; the direction is in the name.
 */
#ifndef NAVCTL_CHANNELS_H
#define NAVCTL_CHANNELS_H

#define NAVCTL_CH_RUN_NODE "NAVCTL_RUN_NODE"       /* run_control_t, node -> plant */
#define NAVCTL_CH_RUN_PLANT "NAVCTL_RUN_PLANT"     /* run_control_t (ACK), plant -> node */
#define NAVCTL_CH_TRACK_CMD "NAVCTL_TRACK_CMD"     /* tracker_command_t, node -> plant */
#define NAVCTL_CH_TRACK_STATE "NAVCTL_TRACK_STATE" /* tracker_state_t, plant -> node */
#define NAVCTL_CH_TRACK_CMD_M "NAVCTL_TRACK_CMD_M"     /* tracker_command_m_t, node -> plant (m >= 2) */
#define NAVCTL_CH_TRACK_STATE_M "NAVCTL_TRACK_STATE_M" /* tracker_state_m_t, plant -> node (m >= 2) */
#define NAVCTL_CH_NODE_STATUS "NAVCTL_NODE_STATUS" /* node_status_t, node -> anyone */
#define NAVCTL_CH_PLAN_CMD "NAVCTL_PLAN_CMD"       /* planner_command_t, node -> plant */
#define NAVCTL_CH_PLAN_STATE "NAVCTL_PLAN_STATE"   /* planner_state_t, plant (robot) -> node */
#define NAVCTL_CH_PLAN_RESULT "NAVCTL_PLAN_RESULT" /* planner_result_t, node -> anyone */
#define NAVCTL_CH_NAV_CMD "NAVCTL_NAV_CMD"         /* nav_command_t, node -> plant */
#define NAVCTL_CH_NAV_STATE "NAVCTL_NAV_STATE"     /* nav_state_t, plant (mecanum) -> node */
#define NAVCTL_CH_NAV_LAP "NAVCTL_NAV_LAP"         /* nav_lap_t, node -> anyone */

/* Default LCM URL: multicast with TTL 0. Use it only inside a private network namespace
 * (python -m sil ... creates one); the programs refuse udpm when other interfaces exist. */
#define NAVCTL_DEFAULT_LCM_URL "udpm://239.255.76.67:7667?ttl=0"

/* Version tag of the tracking configuration text that both ends hash (FNV-1a 64). */
#define NAVCTL_TRACK_CONFIG_TAG "navctl.track/1"

/* Version tag of the planner configuration text (FNV-1a 64), see navctl-node --help. */
#define NAVCTL_PLAN_CONFIG_TAG "navctl.plan/1"

/* Version tag of the navigation configuration text (FNV-1a 64), see --mode navigate --help. */
#define NAVCTL_NAV_CONFIG_TAG "navctl.nav/1"

#endif
