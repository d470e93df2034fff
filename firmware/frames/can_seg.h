/*
 * can_seg.h - the classic-CAN profile's segmentation layer: one CAN FD payload of the frame
 * layer (can_frames.h: up to 64 bytes, already carrying its seq and CRC) cut into classic
 * ISO 11898-1 data frames of at most 8 bytes, all sent on the payload's own 11-bit ID, and put
 * back together on receive. The layer never looks inside the payload: any length 0..64 of any
 * message goes through unchanged.
 *
 * Part layout (msgs/navctl-classic.dbc, msgs/README.md):
 *   byte 0   part header: bits 0-3 the part index (0 first), bit 4 set on the last part,
 *            bits 5-7 the transfer tag (the low 3 bits of the sender's message counter:
 *            consecutive messages of a sender differ, so parts of two messages never combine)
 *   bytes 1.. up to 7 payload bytes: part i carries payload bytes 7i .. 7i+6
 *   DLC      8 on every part but the last; the last carries the rest (DLC 1..8), so the length
 *            is (index of the last) * 7 + DLC - 1. A 64-byte payload takes 10 parts.
 * Receive rules (per ID; the parts of a message may come in any order: a controller with
 * several transmit mailboxes, or Linux's per-CPU receive queues, can reorder frames of one ID):
 * a part with the tag of the message being gathered fills its place; a copy of a part already
 * held (same bytes; classic CAN's double reception) is ignored; the message is complete when
 * the last part and every part before it are in. A part with another tag starts the next
 * message, and one still incomplete on that ID is given up and reported (E_GAP: a part was
 * lost). Two different parts with one index, a bad DLC or index, or a part beyond the last
 * drop the message, reported once: its later parts are skipped. The frame layer's CRC then
 * checks the reassembled payload.
 * Pure C11: no OS header, no heap, no globals; caller-owned state of fixed size.
 */
#ifndef NAVCTL_CAN_SEG_H
#define NAVCTL_CAN_SEG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define CAN_SEG_FRAME 8u          /* classic CAN: at most 8 data bytes */
#define CAN_SEG_PART_DATA 7u      /* payload bytes per part (one header byte) */
#define CAN_SEG_MAX_PAYLOAD 64u   /* the largest CAN FD payload */
#define CAN_SEG_MAX_PARTS 10u     /* ceil(64 / 7) */
#define CAN_SEG_INDEX_MASK 0x0Fu
#define CAN_SEG_LAST 0x10u
#define CAN_SEG_TAG_SHIFT 5u
#define CAN_SEG_TAG_MASK 0x07u
#ifndef CAN_SEG_RX_SLOTS
#define CAN_SEG_RX_SLOTS 4u       /* messages of different IDs reassembled at the same time */
#endif

/* The CAN profile of a port: CAN FD frames, or classic frames through this layer. */
typedef enum { CAN_PROFILE_FD = 0, CAN_PROFILE_CLASSIC = 1 } can_profile_t;

/* Outcome of can_seg_rx_feed. */
typedef enum {
    CAN_SEG_PENDING = 0,     /* part taken, the message is not complete yet */
    CAN_SEG_DONE = 1,        /* part taken and the message is complete (*out filled) */
    CAN_SEG_REPEAT = 2,      /* a copy of a part already held (or of the message just
                                completed): ignored */
    CAN_SEG_SKIP = 3,        /* a later part of a message already dropped (same ID and tag):
                                ignored, so one broken message is reported once */
    CAN_SEG_E_NULL = -1,     /* a NULL argument */
    CAN_SEG_E_FORMAT = -2,   /* DLC 0 or > 8, an index > 9, a non-last part shorter than 8,
                                a last part beyond 64 bytes: the part and its message dropped */
    CAN_SEG_E_STRAY = -3,    /* a part whose index already holds other bytes: the message
                                dropped (a stray part, or two senders on one ID) */
    CAN_SEG_E_GAP = -4       /* the part starts another message while one was incomplete on
                                that ID: that one is lost (this part is taken) */
} can_seg_status_t;

/* Sender state: the message counter whose low bits tag the parts. */
typedef struct {
    uint32_t messages;       /* messages cut so far */
} can_seg_tx_t;

/* One message being put back together. */
typedef struct {
    uint32_t id;
    uint32_t age;            /* rx->clock when last fed (the oldest slot is reused first) */
    bool busy;               /* gathering */
    bool dead;               /* its message was dropped: later parts with its tag are skipped */
    uint8_t tag;
    uint8_t n_parts;         /* the part count, once the last part came (0 before) */
    uint8_t max_idx;         /* the highest index seen */
    uint8_t last_n;          /* payload bytes of the last part */
    uint16_t have;           /* bit i: part i is in */
    uint8_t buf[CAN_SEG_MAX_PAYLOAD];
} can_seg_slot_t;
/* Receive counters. */
typedef struct {
    uint32_t parts;          /* parts fed */
    uint32_t messages;       /* messages completed */
    uint32_t repeats;        /* repeated parts ignored */
    uint32_t skipped;        /* later parts of dropped messages ignored */
    uint32_t format;         /* CAN_SEG_E_FORMAT */
    uint32_t stray;          /* CAN_SEG_E_STRAY */
    uint32_t gaps;           /* CAN_SEG_E_GAP */
    uint32_t lost;           /* incomplete messages given up (superseded, dropped on an error,
                                a slot reused, flushed) */
} can_seg_stats_t;

/* Receiver state, caller-owned. */
typedef struct {
    can_seg_slot_t slot[CAN_SEG_RX_SLOTS];
    uint32_t clock;
    can_seg_stats_t stats;
} can_seg_rx_t;

/* A reassembled message (points into nothing: the bytes are copied). */
typedef struct {
    uint32_t id;
    size_t len;
    uint8_t data[CAN_SEG_MAX_PAYLOAD];
} can_seg_msg_t;

/* Number of parts of a payload of len bytes (1 for len 0), or 0 when len > 64. */
uint32_t can_seg_parts(size_t len);

/* Starts the sender's message counter at 0. */
void can_seg_tx_init(can_seg_tx_t *tx);

/* The tag of the next message (its parts all carry it) and advances the counter; 0 for a NULL tx. */
uint8_t can_seg_tx_next(can_seg_tx_t *tx);

/* Part i (< can_seg_parts(len)) of the len-byte payload at p with tag into frame (8 bytes);
 * *dlc its data length. 0, or -1 for a bad argument (frame and *dlc untouched). */
int can_seg_part(const uint8_t *p, size_t len, uint8_t tag, uint32_t i, uint8_t *frame,
                 uint8_t *dlc);

/* Empties every slot and the counters. */
void can_seg_rx_init(can_seg_rx_t *rx);

/* Feeds one received classic frame (id, dlc bytes at data) to the reassembler. CAN_SEG_DONE
 * fills *out; the other outcomes leave *out untouched. Never reads past dlc (or past 8). */
can_seg_status_t can_seg_rx_feed(can_seg_rx_t *rx, uint32_t id, const uint8_t *data,
                                 size_t dlc, can_seg_msg_t *out);

/* Gives up every message in progress (counted as lost); e.g. after a time-out. */
void can_seg_rx_flush(can_seg_rx_t *rx);

/* The profile named "fd" or "classic" into *out: true, or false for any other text (or NULL). */
bool can_profile_parse(const char *name, can_profile_t *out);

/* "fd" or "classic". */
const char *can_profile_name(can_profile_t p);

/* Text of a can_seg_status_t. */
const char *can_seg_status_str(can_seg_status_t s);

#endif /* NAVCTL_CAN_SEG_H */
