/*
 * can_plan_frames.h - the planner mode's messages (firmware/loop/transport.h) as CAN FD frames
 * of msgs/navctl.dbc, through the cantools-generated codecs (navctl_can.[ch]); the same 64-byte
 * payload rules as can_frames.h (seq in bytes 0-3, CRC-16/CCITT-FALSE in bytes 62-63).
 * A message that does not fit one frame spans several, each numbered:
 *   state   = PlanState (0x103) + ceil(min(n_sources, 256) / 2) PlanSources (0x104, index 0..)
 *   command = PlanCmd (0x102) [+ PlanVt (0x105) when a virtual target steered the pass]
 *   result  = PlanResult (0x121) + PlanResultCounts (0x122) + ceil(n_vt_stored / 13)
 *             PlanVtSteps (0x123, index 0..)
 * Run control and the node status use can_frames.h's RunNode/RunPlant/NodeStatus frames.
 * Pure C11: no OS header, no heap, no globals; also usable on an MCU.
 */
#ifndef NAVCTL_CAN_PLAN_FRAMES_H
#define NAVCTL_CAN_PLAN_FRAMES_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "can_frames.h"
#include "transport.h"

#define CAN_ID_PLAN_CMD 0x102u           /* Node -> Plant: next position */
#define CAN_ID_PLAN_STATE 0x103u         /* Plant -> Node: position, clearances, n_sources */
#define CAN_ID_PLAN_SOURCES 0x104u       /* Plant -> Node: two sources, numbered */
#define CAN_ID_PLAN_VT 0x105u            /* Node -> anyone: the virtual target of a command */
#define CAN_ID_PLAN_RESULT 0x121u        /* Node -> anyone: path metrics */
#define CAN_ID_PLAN_RESULT_COUNTS 0x122u /* Node -> anyone: counts */
#define CAN_ID_PLAN_VT_STEPS 0x123u      /* Node -> anyone: 13 virtual-target steps, numbered */

#define CAN_PLAN_SOURCES_PER_FRAME 2u
#define CAN_PLAN_VT_STEPS_PER_FRAME 13u
#define CAN_PLAN_SOURCE_FRAMES_MAX \
    ((APF_SOURCE_CAPACITY + CAN_PLAN_SOURCES_PER_FRAME - 1u) / CAN_PLAN_SOURCES_PER_FRAME)
#define CAN_PLAN_VT_STEP_FRAMES_MAX \
    ((PM_VT_CAPACITY + CAN_PLAN_VT_STEPS_PER_FRAME - 1u) / CAN_PLAN_VT_STEPS_PER_FRAME)

/* The state assembler of the node side: caller-owned (about 6.5 kB: it holds a whole state). */
typedef struct {
    node_msg_t in;          /* the input; complete when can_plan_frames_rx_feed says so (a
                               state: in.u.plan_state points to state below) */
    node_plan_state_t state; /* the state being assembled */
    bool active;            /* a PlanState arrived and sources are missing */
    uint32_t seq;           /* its seq */
    uint32_t expected;      /* PlanSources frames it needs */
    uint32_t got;           /* distinct ones received */
    uint8_t have[(CAN_PLAN_SOURCE_FRAMES_MAX + 7u) / 8u];
    uint32_t stray;         /* PlanSources of no state being assembled (late copies), dropped */
} can_plan_rx_t;

/* A short name of a planner frame ID ("PlanCmd", ...), or NULL if it is none of them. */
const char *can_plan_frames_name(uint32_t id);

/* Frames the node's output m takes (RUN, STATUS: 1; CMD: 1, 2 with a virtual target; RESULT:
 * 2 + ceil(min(n_vt_stored, PM_VT_CAPACITY) / 13)); 0 for kinds that have no wire form. */
uint32_t can_plan_frames_count(const node_msg_t *m);

/* Encodes frame `index` (0 .. can_plan_frames_count(m) - 1) of the node's output m into *id and
 * buf (CAN_FRAME_PAYLOAD bytes, CRC filled). CAN_FRAMES_E_KIND past the last frame. */
can_frames_status_t can_plan_frames_encode(const node_msg_t *m, uint32_t index,
                                           uint32_t *id, uint8_t *buf);

/* Frames a plant's state s takes: 1 + ceil(min(n_sources, APF_SOURCE_CAPACITY) / 2). */
uint32_t can_plan_frames_state_count(const node_plan_state_t *s);

/* Encodes frame `index` of the plant's state s (0: PlanState, then PlanSources index - 1) into
 * *id and buf. CAN_FRAMES_E_KIND past the last frame, CAN_FRAMES_E_VALUE for dim not 2 or 3. */
can_frames_status_t can_plan_frames_state_encode(const node_plan_state_t *s, uint32_t index,
                                          uint32_t *id, uint8_t *buf);

/* Sets rx up with nothing being assembled (counters zeroed). */
void can_plan_frames_rx_reset(can_plan_rx_t *rx);

/* Feeds one frame (id, len bytes at buf) received by the node. Returns CAN_FRAMES_OK with
 * *done = true and rx->in holding a complete input (a RunPlant answer, or a state whose
 * PlanSources have all arrived), or *done = false when a fragment was taken (or dropped as
 * stray). On a failed check (length, CRC, field range) the error is returned, *done = true and
 * rx->in.kind = NODE_MSG_MALFORMED; the state being assembled is kept (a re-sent answer
 * completes it). CAN_FRAMES_E_ID for IDs the planner node does not receive (*done = false). */
can_frames_status_t can_plan_frames_rx_feed(can_plan_rx_t *rx, uint32_t id, const uint8_t *buf,
                                     size_t len, bool *done);

/* The former names (kept for existing callers): can_plan_state_frames, can_plan_state_encode,
 * can_plan_rx_reset, can_plan_rx_feed. */
static inline uint32_t can_plan_state_frames(const node_plan_state_t *s)
{
    return can_plan_frames_state_count(s);
}
static inline can_frames_status_t can_plan_state_encode(const node_plan_state_t *s, uint32_t index,
                                                        uint32_t *id, uint8_t *buf)
{
    return can_plan_frames_state_encode(s, index, id, buf);
}
static inline void can_plan_rx_reset(can_plan_rx_t *rx)
{
    can_plan_frames_rx_reset(rx);
}
static inline can_frames_status_t can_plan_rx_feed(can_plan_rx_t *rx, uint32_t id, const uint8_t *buf,
                                                   size_t len, bool *done)
{
    return can_plan_frames_rx_feed(rx, id, buf, len, done);
}

#endif /* NAVCTL_CAN_PLAN_FRAMES_H */
