/* can_codec.c - node messages <-> the CAN FD frames of msgs/navctl.dbc (see can_codec.h). */
#include "can_codec.h"

#include <string.h>

_Static_assert(CAN_MAX_DLEN >= CAN_FRAME_PAYLOAD, "can_if.h: frames hold 64 bytes");

bool can_codec_encode(const node_msg_t *m, bool to_plant, can_frame_t *f)
{
    if (m == NULL || f == NULL) return false;
    uint32_t id = 0u;
    const can_role_t role = to_plant ? CAN_ROLE_NODE : CAN_ROLE_PLANT;
    if (can_frames_encode(role, m, &id, f->data) != CAN_FRAMES_OK) return false;
    f->id = id;
    f->len = (uint8_t)CAN_FRAME_PAYLOAD;
    f->flags = CAN_FLAG_FD;
    return true;
}

bool can_codec_decode(const can_frame_t *f, node_msg_t *m)
{
    if (m == NULL) return false;
    if (f == NULL || (f->flags & CAN_FLAG_EXT) != 0u || f->len > CAN_MAX_DLEN) {
        m->kind = NODE_MSG_MALFORMED;
        return false;
    }
    if (can_frames_decode(f->id, f->data, f->len, m) != CAN_FRAMES_OK) {
        m->kind = NODE_MSG_MALFORMED;
        return false;
    }
    return true;
}
