/*
 * can_codec.h - the node loop's messages (firmware/loop/transport.h) on CAN FD frames for the
 * bare-metal port: the frames of msgs/navctl.dbc, through the same frame layer as the Linux
 * SocketCAN port (firmware/frames/can_frames.c, OS-free and heap-free, over the
 * cantools-generated codec): 64-byte payloads, seq in bytes 0-3, CRC-16/CCITT-FALSE in 62-63.
 *   id 0x100 TrackCmd (node->plant)     0x101 TrackState (plant->node)
 *   id 0x110 RunNode (node->plant)      0x111 RunPlant (plant->node, ACK)
 *   id 0x120 NodeStatus (node->anyone)
 */
#ifndef NAVCTL_CAN_CODEC_H
#define NAVCTL_CAN_CODEC_H

#include <stdbool.h>

#include "can_frames.h"
#include "can_if.h"
#include "transport.h"

/* Encodes m into *f as sent by the node (to_plant) or by the plant: run messages on RunNode
 * or RunPlant. False for a kind that has no frame from that sender (NONE, MALFORMED, BEGIN,
 * a state from the node, a command from the plant). */
bool can_codec_encode(const node_msg_t *m, bool to_plant, can_frame_t *f);

/* Decodes *f into *m after the DBC's checks (64 bytes, CRC, field ranges). An unknown id or a
 * frame that fails a check gives m->kind = NODE_MSG_MALFORMED and false. */
bool can_codec_decode(const can_frame_t *f, node_msg_t *m);

#endif
