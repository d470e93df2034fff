/*
 * can_frames.h - the node's messages (firmware/loop/transport.h) as CAN FD frames of
 * msgs/navctl.dbc: IDs, the 64-byte payload through the codecs cantools generates at build time
 * (navctl_can.[ch]), the sequence number in bytes 0-3 and a CRC-16/CCITT-FALSE over bytes 0-61
 * in bytes 62-63. Pure C11: no OS header, no heap, no globals; also usable on an MCU.
 */
#ifndef NAVCTL_CAN_FRAMES_H
#define NAVCTL_CAN_FRAMES_H

#include <stddef.h>
#include <stdint.h>

#include "transport.h"

/* Frame IDs (11-bit, CAN FD, 64 bytes); the same values as msgs/navctl.dbc. */
#define CAN_ID_TRACK_CMD 0x100u    /* Node -> Plant: tracker command u[k] */
#define CAN_ID_TRACK_STATE 0x101u  /* Plant -> Node: y[k], yd[k+1] */
#define CAN_ID_TRACK_CMD_M 0x109u  /* Node -> Plant: u_i[k] of m = 2..4 channels (MIMO form) */
#define CAN_ID_TRACK_STATE_M 0x10Au /* Plant -> Node: y_i[k], yd_i[k+1] of m = 2 channels */
#define CAN_ID_RUN_NODE 0x110u     /* Node -> Plant: START, BEGIN/END_ITERATION, STOP */
#define CAN_ID_RUN_PLANT 0x111u    /* Plant -> Node: ACK */
#define CAN_ID_NODE_STATUS 0x120u  /* Node -> anyone: counters */
/* The block of IDs navctl owns: (id & CAN_ID_BLOCK_MASK) == CAN_ID_BLOCK_BASE. */
#define CAN_ID_BLOCK_BASE 0x100u
#define CAN_ID_BLOCK_MASK 0x700u

#define CAN_FRAME_PAYLOAD 64u      /* every navctl frame carries exactly this many bytes */
#define CAN_FRAME_CRC_OFFSET 62u   /* CRC (little-endian) in bytes 62-63, over bytes 0-61 */

/* Results of the frame functions (0 = ok, negative = rejected). */
typedef enum {
    CAN_FRAMES_OK = 0,
    CAN_FRAMES_E_NULL = -1,    /* a NULL argument */
    CAN_FRAMES_E_ID = -2,      /* not a navctl frame ID (or not one this role sends) */
    CAN_FRAMES_E_LENGTH = -3,  /* payload length is not CAN_FRAME_PAYLOAD */
    CAN_FRAMES_E_CRC = -4,     /* CRC mismatch */
    CAN_FRAMES_E_VALUE = -5,   /* a field out of its range (kind, status, phase) */
    CAN_FRAMES_E_KIND = -6     /* the message kind has no wire form for this role */
} can_frames_status_t;

/* Who sends: the node's RUN messages go out as RunNode (0x110), the plant's as RunPlant (0x111). */
typedef enum { CAN_ROLE_NODE = 0, CAN_ROLE_PLANT = 1 } can_role_t;

/* CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, not reflected, no final xor) of n bytes at p.
 * The check value of "123456789" is 0x29B1. p may be NULL only when n is 0. */
uint16_t can_frames_crc16(const uint8_t *p, size_t n);

/* The former name of can_frames_crc16 (kept for existing callers). */
static inline uint16_t can_crc16_ccitt_false(const uint8_t *p, size_t n)
{
    return can_frames_crc16(p, n);
}

/* Writes the CRC of bytes 0-61 of a CAN_FRAME_PAYLOAD-byte frame into bytes 62-63
 * (little-endian, as the DBC's crc signal). */
void can_frames_seal(uint8_t *buf);

/* True when bytes 62-63 of a CAN_FRAME_PAYLOAD-byte frame hold the CRC of bytes 0-61. */
bool can_frames_crc_ok(const uint8_t *buf);

/* Encodes m as sent by `role` into buf (CAN_FRAME_PAYLOAD bytes, CRC filled) and *id.
 * Node: RUN -> 0x110, TRACK_CMD -> 0x100, TRACK_CMD_M -> 0x109, STATUS -> 0x120; plant: RUN ->
 * 0x111, TRACK_STATE -> 0x101, TRACK_STATE_M -> 0x10A (m = 2 only: a frame holds 4 doubles;
 * another m, or a command's m outside 2..4: CAN_FRAMES_E_VALUE). Other kinds:
 * CAN_FRAMES_E_KIND (buf and *id untouched). */
can_frames_status_t can_frames_encode(can_role_t role, const node_msg_t *m, uint32_t *id,
                                      uint8_t *buf);

/* Decodes one frame (id, len bytes at buf) of any navctl ID into *out after checking the
 * length and the CRC and the enumerated fields. On error *out->kind = NODE_MSG_MALFORMED
 * (NODE_MSG_NONE for CAN_FRAMES_E_ID) and the reason is returned; never reads past len. */
can_frames_status_t can_frames_decode(uint32_t id, const uint8_t *buf, size_t len,
                                      node_msg_t *out);

/* The sequence number of a payload (bytes 0-3, little-endian) without decoding it; 0 if
 * len < 4. */
uint32_t can_frames_seq(const uint8_t *buf, size_t len);

/* A short name of a frame ID ("TrackCmd", ...), or NULL if not a navctl frame. */
const char *can_frames_name(uint32_t id);

/* Text of a can_frames_status_t. */
const char *can_frames_status_str(can_frames_status_t s);

#endif /* NAVCTL_CAN_FRAMES_H */
