/*
 * can_codec.h - the node loop's messages (firmware/loop/transport.h) on CAN FD frames, one
 * message per frame, fields little-endian, reals as IEEE binary64 in either build.
 * This is the bare-metal port's own wire format (msgs/ has no CAN database yet); a port for a
 * real bus swaps these two functions for the generated codec.
 *   id 0x100 run control node->plant    0x101 run control plant->node (ACK)
 *   id 0x110 tracker command            0x111 tracker state
 *   id 0x120 node status
 */
#ifndef NAVCTL_CAN_CODEC_H
#define NAVCTL_CAN_CODEC_H

#include <stdbool.h>

#include "can_if.h"
#include "transport.h"

#define CAN_ID_RUN_TO_PLANT 0x100u
#define CAN_ID_RUN_TO_NODE 0x101u
#define CAN_ID_TRACK_CMD 0x110u
#define CAN_ID_TRACK_STATE 0x111u
#define CAN_ID_STATUS 0x120u

/* Encodes m into *f (run messages with the id for direction to_plant). False for a kind
 * that has no frame (NONE, MALFORMED, BEGIN). */
bool can_codec_encode(const node_msg_t *m, bool to_plant, can_frame_t *f);

/* Decodes *f into *m. An unknown id or a short frame gives m->kind = NODE_MSG_MALFORMED
 * and false. */
bool can_codec_decode(const can_frame_t *f, node_msg_t *m);

#endif
