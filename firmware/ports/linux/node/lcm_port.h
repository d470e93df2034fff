/*
 * lcm_port.h - the node's LCM transport (Linux port): an instance implementing the one
 * node_transport_t of firmware/loop/transport.h over LCM, for every mode. It owns the LCM
 * handle, the event log (every message received and sent, re-sends included), one receive ring
 * and the polling of the LCM file descriptor with time-outs; the wire format is lcm_codec.h.
 * Encodes into the instance's buffer and lcm_publish-es raw bytes (no allocation per message:
 * the instance and its ring are allocated once, by lcm_port_open).
 */
#ifndef NAVCTL_LCM_PORT_H
#define NAVCTL_LCM_PORT_H

#include <stdbool.h>
#include <stdint.h>

#include "transport.h"

/* Port statistics that the loop does not see. */
typedef struct {
    uint32_t rx_dropped;   /* inputs dropped because the receive ring was full */
    uint32_t log_errors;   /* event-log writes that failed */
} lcm_port_stats_t;

/* Which plant the node talks to: the channels it subscribes to and the ring's size. */
typedef enum {
    LCM_PORT_TRACK = 0,    /* NAVCTL_RUN_PLANT, NAVCTL_TRACK_STATE; 64 inputs */
    LCM_PORT_PLAN,         /* NAVCTL_RUN_PLANT, NAVCTL_PLAN_STATE; 16 inputs (6 kB each) */
    LCM_PORT_NAV           /* NAVCTL_RUN_PLANT, NAVCTL_PLAN_STATE, NAVCTL_NAV_STATE; 16 inputs */
} lcm_port_mode_t;

typedef struct lcm_port lcm_port_t;

/* Opens LCM at url (NULL: the default URL) and the event log at log_path (NULL: none), and
 * subscribes to the plant's channels of mode; installs the SIGINT/SIGTERM handler. Refuses udpm
 * outside a private network namespace (see lcm_port_network_ok). Returns the port, or NULL with
 * a message on stderr (prefixed by prog) and everything closed. */
lcm_port_t *lcm_port_open(const char *prog, const char *url, const char *log_path,
                          lcm_port_mode_t mode);

/* Fills *tp with the port's transport functions (ctx = p). */
void lcm_port_transport(lcm_port_t *p, node_transport_t *tp);

/* True once SIGINT or SIGTERM arrived (process-wide: the handler sets one flag; the port then
 * reports a transport error to the loop). */
bool lcm_port_interrupted(void);

/* Real-time mode: decodes every message already waiting on the LCM socket into the receive
 * ring without blocking (ctx: the lcm_port_t). Returns how many, or -1 on an error (reported). */
int lcm_port_pump_now(void *ctx);

/* Port statistics so far. */
lcm_port_stats_t lcm_port_stats(const lcm_port_t *p);

/* Closes the log (flushing it), destroys LCM and frees p. Returns false if the log could not be
 * written completely. p may be NULL (true). */
bool lcm_port_close(lcm_port_t *p);

/* url (NULL: the default URL; empty: resolved as liblcm does, firmware/ports/linux/node/lcm_url.h): for a
 * networked provider (udpm, mpudpm, tcpq) true only if this network namespace has no interface
 * except lo (or the environment sets NAVCTL_ALLOW_NETWORK=1); memq and file: always true; an
 * invalid URL: false. Prints why not. */
bool lcm_port_network_ok(const char *prog, const char *url);

/* Monotonic time in microseconds. */
int64_t lcm_port_now_us(void);

#endif
