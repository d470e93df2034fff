/*
 * can_port.h - the SocketCAN port (Linux): node_transport_t of firmware/loop/transport.h over a
 * raw CAN socket bound to one named interface (vcan0, can0, ...), in one of two profiles:
 *   - CAN FD (default): CAN_RAW_FD_FRAMES; the interface must have the CAN FD MTU (72); each
 *     payload of the frame layer is one CAN FD frame (BRS).
 *   - classic (can_port_open_profile): ISO 11898-1 frames only (no FD flag, no BRS; an
 *     interface of MTU 16 or 72); each payload is cut into classic parts of at most 8 bytes on
 *     its own ID and put back together on receive (firmware/frames/can_seg.h). A message whose
 *     reassembly failed (a lost, stray or bad part) is handed up as a frame of length 0, so the
 *     frame layer rejects it (wrong length: malformed) as it rejects a bad FD frame.
 *   - Receive filter: the navctl ID block 0x100-0x1FF (standard data frames) and error frames.
 *     Inside the block, the frames the role receives are decoded (can_frames.h); any other ID
 *     is counted as unknown and dropped. Wrong length / bad CRC / bad field: counted, and handed
 *     to the loop as NODE_MSG_MALFORMED (the loop counts it too), never a crash.
 *   - poll() with time-outs on a non-blocking socket; a write that fails with ENOBUFS (the
 *     interface's queue is full) is retried with exponential back-off and counted; after the
 *     back-off budget it is a transport error.
 *   - SO_RXQ_OVFL: frames the kernel dropped on this socket are counted.
 *   - Optional log of every frame read and written, in candump -L format.
 * No heap: the state is a caller-owned can_port_t (the log's stdio buffer lives inside it).
 */
#ifndef NAVCTL_CAN_PORT_H
#define NAVCTL_CAN_PORT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "can_frames.h"
#include "can_seg.h"
#include "transport.h"

#define CAN_PORT_IFNAME_MAX 16u        /* IFNAMSIZ */
#define CAN_PORT_LOG_BUF 65536u        /* the log's stdio buffer */

/* Counters of the port (the loop's own counters are in node_counters_t). */
typedef struct {
    uint32_t rx_frames;     /* frames read from the socket (error frames included) */
    uint32_t tx_frames;     /* frames written */
    uint32_t rx_inputs;     /* decoded inputs handed to the caller */
    uint32_t malformed;     /* input ID with a wrong length or a field out of range */
    uint32_t crc_errors;    /* input ID with a bad CRC */
    uint32_t unknown_id;    /* frames in the navctl block that this role does not receive */
    uint32_t error_frames;  /* CAN error frames (CAN_ERR_FLAG) */
    uint32_t enobufs;       /* writes refused with ENOBUFS / EAGAIN (each one retried) */
    uint32_t rx_dropped;    /* frames the kernel dropped on this socket (SO_RXQ_OVFL) */
    uint32_t log_errors;    /* log writes that failed */
} can_port_stats_t;

/* Port state, caller-owned; set up by can_port_open. */
typedef struct {
    int fd;                          /* -1 when closed */
    can_role_t role;
    char ifname[CAN_PORT_IFNAME_MAX];
    const char *prog;                /* prefix of messages on stderr */
    int64_t enobufs_budget_us;       /* total back-off before a write fails (default 1 s) */
    FILE *log;
    char log_buf[CAN_PORT_LOG_BUF];
    uint32_t kernel_drops;           /* last SO_RXQ_OVFL value */
    can_port_stats_t stats;
    can_profile_t profile;           /* CAN_PROFILE_FD or CAN_PROFILE_CLASSIC */
    can_seg_tx_t seg_tx;             /* classic: the part tags of sent messages */
    can_seg_rx_t seg_rx;             /* classic: messages being reassembled, its counters */
} can_port_t;

/* Opens a raw CAN FD socket on ifname for role (the node receives TrackState and RunPlant;
 * the plant TrackCmd, RunNode and NodeStatus) and, when log_path is not NULL, the candump log.
 * Returns 0, or -1 with the reason on stderr (prefixed by prog); p is then closed. */
int can_port_open(can_port_t *p, const char *prog, const char *ifname, can_role_t role,
                  const char *log_path);

/* can_port_open with a profile (can_port_open is CAN_PROFILE_FD). */
int can_port_open_profile(can_port_t *p, const char *prog, const char *ifname, can_role_t role,
                          const char *log_path, can_profile_t profile);

/* Writes one payload (standard id, len <= 64 bytes): one CAN FD frame (BRS set), or in the
 * classic profile its classic parts; ENOBUFS retried with back-off. 0 on success, -1 on a
 * transport error (message on stderr). */
int can_port_send_frame(can_port_t *p, uint32_t id, const uint8_t *data, size_t len);

/* Reads one frame until deadline_us (can_port_now_us clock): 1 with *id (CAN_ERR_FLAG and the
 * class bits for an error frame), data (up to 64 bytes) and *len; 0 at the deadline; -1 on a
 * transport error or after SIGINT/SIGTERM (when can_port_handle_signals was called). Classic
 * profile: one reassembled payload (*len 0 for a message whose reassembly failed). */
int can_port_recv_frame(can_port_t *p, int64_t deadline_us, uint32_t *id, uint8_t *data,
                        size_t *len);

/* Encodes m for the port's role (can_frames_encode) and sends it. Kinds with no frame for the
 * role are skipped (0). 0 on success, -1 on a transport or encoding error. */
int can_port_send_msg(can_port_t *p, const node_msg_t *m);

/* Waits for one input of the role until deadline_us: 1 and *in filled (NODE_MSG_MALFORMED for
 * a frame that failed its checks), 0 at the deadline (in->kind = NODE_MSG_NONE), -1 on a
 * transport error. Unknown IDs and error frames are counted and skipped. */
int can_port_wait_msg(can_port_t *p, int64_t deadline_us, node_msg_t *in);

/* The real-time mode's input pump (rt.h's rt_pump_fn; ctx: the can_port_t): the socket's
 * receive queue is the port's queue, and a wait with a past deadline takes only the frames
 * already queued there, so nothing needs moving: 0, or -1 for a closed port. */
int can_port_pump_now(void *ctx);

/* Fills *tp with functions over p (send = can_port_send_msg, wait = can_port_wait_msg). */
void can_port_transport(can_port_t *p, node_transport_t *tp);

/* Closes the socket and the log (flushed). Returns 0, or -1 if the log is incomplete.
 * Safe to call on a closed port. */
int can_port_close(can_port_t *p);

/* Monotonic time in microseconds (the port's clock). */
int64_t can_port_now_us(void);

/* Installs SIGINT/SIGTERM handlers that make waits return -1 (no SA_RESTART). */
void can_port_handle_signals(void);

/* True once SIGINT or SIGTERM arrived after can_port_handle_signals. */
bool can_port_interrupted(void);

#endif /* NAVCTL_CAN_PORT_H */
