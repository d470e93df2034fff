/*
 * lcm_port.h - the node's LCM transport (Linux port): implements node_transport_t of
 * firmware/loop/transport.h over LCM. Encodes into a static buffer and lcm_publish-es raw bytes
 * (no allocation per message), polls the LCM file descriptor with time-outs, and writes its own
 * event log (every message received and sent, re-sends included).
 */
#ifndef NAVCTL_LCM_PORT_H
#define NAVCTL_LCM_PORT_H

#include <stdbool.h>
#include <stdint.h>

#include "node_nav.h"
#include "node_plan.h"
#include "transport.h"

/* Port statistics that the loop does not see. */
typedef struct {
    uint32_t rx_dropped;   /* inputs dropped because the receive ring was full */
    uint32_t log_errors;   /* event-log writes that failed */
} lcm_port_stats_t;

/* Opens LCM at url (NULL: the default URL) and the event log at log_path (NULL: none), and
 * subscribes to the plant's channels. Refuses udpm outside a private network namespace (see
 * lcm_port_network_ok). Returns false with a message on stderr (prefixed by prog). */
bool lcm_port_open(const char *prog, const char *url, const char *log_path);

/* Fills *tp with the port's transport functions (valid after lcm_port_open). */
void lcm_port_transport(node_transport_t *tp);

/* As lcm_port_open for the planner mode: subscribes to the robot plant's channels
 * (NAVCTL_RUN_PLANT, NAVCTL_PLAN_STATE) instead of the tracking plant's. */
bool lcm_port_open_plan(const char *prog, const char *url, const char *log_path);

/* Fills *tp with the planner-mode transport functions (valid after lcm_port_open_plan). */
void lcm_port_plan_transport(node_plan_transport_t *tp);

/* As lcm_port_open for the navigation mode: subscribes to the mecanum robot plant's channels
 * (NAVCTL_RUN_PLANT, NAVCTL_PLAN_STATE, NAVCTL_NAV_STATE). */
bool lcm_port_open_nav(const char *prog, const char *url, const char *log_path);

/* Fills *tp with the navigation-mode transport functions (valid after lcm_port_open_nav). */
void lcm_port_nav_transport(node_nav_transport_t *tp);

/* True once SIGINT or SIGTERM arrived (the port then reports a transport error to the loop). */
bool lcm_port_interrupted(void);

/* Real-time mode: decodes every message already waiting on the LCM socket into the input
 * queue without blocking (ctx unused). Returns how many, or -1 on an error (reported). */
int lcm_port_pump_now(void *ctx);

/* Port statistics so far. */
lcm_port_stats_t lcm_port_stats(void);

/* Closes the log (flushing it) and destroys LCM. Returns false if the log could not be
 * written completely. Safe to call when nothing is open. */
bool lcm_port_close(void);

/* url (NULL: the default URL; empty: resolved as liblcm does, msgs/navctl/lcm_url.h): for a
 * networked provider (udpm, mpudpm, tcpq) true only if this network namespace has no interface
 * except lo (or the environment sets NAVCTL_ALLOW_NETWORK=1); memq and file: always true; an
 * invalid URL: false. Prints why not. */
bool lcm_port_network_ok(const char *prog, const char *url);

/* Monotonic time in microseconds. */
int64_t lcm_port_now_us(void);

#endif
