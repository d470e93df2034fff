/*
 * can_nav_frames.h - the navigation mode's messages (firmware/loop/transport.h) as CAN FD frames
 * of msgs/navctl.dbc, through the cantools-generated codecs; the same 64-byte payload rules as
 * can_frames.h (seq in bytes 0-3, CRC-16/CCITT-FALSE in bytes 62-63).
 *   command = NavRef (0x108: the reference) then NavCmd (0x106: u, setpoint; the plant answers it)
 *   state   = NavState (0x107)
 *   lap     = NavLap (0x124: MSE, clearance, counts) then NavLapMax (0x125: max |e|)
 * The planner phase of a navigation uses can_plan_frames.h, run control and the node status
 * can_frames.h: can_nav_frames_count / _encode cover every output of the navigation node.
 * Pure C11: no OS header, no heap, no globals; also usable on an MCU.
 */
#ifndef NAVCTL_CAN_NAV_FRAMES_H
#define NAVCTL_CAN_NAV_FRAMES_H

#include <stddef.h>
#include <stdint.h>

#include "can_frames.h"
#include "transport.h"

#define CAN_ID_NAV_CMD 0x106u      /* Node -> Plant: u, setpoint of step k of lap n */
#define CAN_ID_NAV_STATE 0x107u    /* Plant -> Node: position, clearance, collision */
#define CAN_ID_NAV_REF 0x108u      /* Node -> anyone: the reference of the command */
#define CAN_ID_NAV_LAP 0x124u      /* Node -> anyone: lap report */
#define CAN_ID_NAV_LAP_MAX 0x125u  /* Node -> anyone: lap report, max |e| */

/* A short name of a navigation frame ID ("NavCmd", ...), or NULL if it is none of them. */
const char *can_nav_frames_name(uint32_t id);

/* Frames the node's output m takes: NAV_CMD and NAV_LAP 2, any other kind as
 * can_plan_frames_count (RUN, STATUS, the planner phase's outputs); 0 without a wire form. */
uint32_t can_nav_frames_count(const node_msg_t *m);

/* Encodes frame `index` (0 .. can_nav_frames_count(m) - 1) of the node's output m into *id and
 * buf (CAN_FRAME_PAYLOAD bytes, CRC filled); other kinds through can_plan_frames_encode.
 * CAN_FRAMES_E_KIND past the last frame, CAN_FRAMES_E_VALUE for a status out of range. */
can_frames_status_t can_nav_frames_encode(const node_msg_t *m, uint32_t index, uint32_t *id,
                                          uint8_t *buf);

/* Encodes the plant's state s as one NavState frame (*id, buf with CRC). */
can_frames_status_t can_nav_frames_state_encode(const node_nav_state_t *s, uint32_t *id,
                                                uint8_t *buf);

/* Decodes a NavState frame (len bytes at buf) into *out. CAN_FRAMES_E_LENGTH, _CRC or _VALUE
 * (collision flag above 1) on a failed check (*out then unspecified). */
can_frames_status_t can_nav_frames_state_decode(const uint8_t *buf, size_t len,
                                                node_nav_state_t *out);

#endif /* NAVCTL_CAN_NAV_FRAMES_H */
