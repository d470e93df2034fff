/*
 * lcm_codec.h - the node's LCM wire format: decodes every message a plant sends and encodes
 * every message the node sends (the lcm-gen codecs of the types in msgs/navctl) to and from the loop's
 * node_msg_t. Pure: no I/O, no clock, no globals, no heap (the caller owns every buffer).
 */
#ifndef NAVCTL_LCM_CODEC_H
#define NAVCTL_LCM_CODEC_H

#include <stdbool.h>
#include <stdint.h>

#include "navctl_planner_state_t.h"
#include "transport.h"

/* Decode scratch: the lcm-gen form of a planner state (about 6 kB; caller-owned). */
typedef struct {
    navctl_planner_state_t plan_state;
} lcm_codec_scratch_t;

/* True if channel carries an input of the node (NAVCTL_CH_RUN_PLANT, the state channels). */
bool lcm_codec_is_input(const char *channel);

/* Decodes the size bytes at data received on channel into *m: RUN, TRACK_STATE, TRACK_STATE_M, PLAN_STATE
 * (into *state, m->u.plan_state = state), NAV_STATE, or MALFORMED when the bytes are not
 * exactly one valid message of the channel's type (or the channel is no input). */
void lcm_codec_decode(const char *channel, const void *data, uint32_t size, node_msg_t *m,
                      node_plan_state_t *state, lcm_codec_scratch_t *scratch);

/* Encodes m into buf (cap bytes): returns the channel and *len (bytes, -1 when encoding
 * failed), or NULL for a kind with no wire form (*len = -1). */
const char *lcm_codec_encode(const node_msg_t *m, uint8_t *buf, int cap, int *len);

#endif /* NAVCTL_LCM_CODEC_H */
