/* can_seg.c - CAN FD payloads <-> classic CAN parts (see can_seg.h). */
#include "can_seg.h"

#include <string.h>

_Static_assert(CAN_SEG_MAX_PARTS * CAN_SEG_PART_DATA >= CAN_SEG_MAX_PAYLOAD, "parts hold 64 bytes");
_Static_assert(CAN_SEG_MAX_PARTS <= CAN_SEG_INDEX_MASK + 1u, "the index fits its 4 bits");
_Static_assert(CAN_SEG_RX_SLOTS >= 1u, "at least one slot");

uint32_t can_seg_parts(size_t len)
{
    if (len > CAN_SEG_MAX_PAYLOAD) {
        return 0u;
    }
    return len == 0u ? 1u : (uint32_t)((len + CAN_SEG_PART_DATA - 1u) / CAN_SEG_PART_DATA);
}

void can_seg_tx_init(can_seg_tx_t *tx)
{
    if (tx != NULL) {
        tx->messages = 0u;
    }
}

uint8_t can_seg_tx_next(can_seg_tx_t *tx)
{
    if (tx == NULL) {
        return 0u;
    }
    const uint8_t tag = (uint8_t)(tx->messages & CAN_SEG_TAG_MASK);
    tx->messages += 1u;
    return tag;
}

int can_seg_part(const uint8_t *p, size_t len, uint8_t tag, uint32_t i, uint8_t *frame,
                 uint8_t *dlc)
{
    const uint32_t parts = can_seg_parts(len);
    if (frame == NULL || dlc == NULL || (p == NULL && len > 0u) || i >= parts) {
        return -1;
    }
    const size_t off = (size_t)i * CAN_SEG_PART_DATA;
    const size_t rest = len - off;
    const size_t n = rest < CAN_SEG_PART_DATA ? rest : CAN_SEG_PART_DATA;
    const bool last = (i + 1u == parts);
    frame[0] = (uint8_t)((i & CAN_SEG_INDEX_MASK) | (last ? CAN_SEG_LAST : 0u) |
                         (uint8_t)((tag & CAN_SEG_TAG_MASK) << CAN_SEG_TAG_SHIFT));
    if (n > 0u) {
        memcpy(&frame[1], &p[off], n);
    }
    *dlc = (uint8_t)(1u + n);
    return 0;
}

/* Slot states: busy = a message being gathered (tag, the parts' bitmap `have`, the part count
 * once the last part came); dead = its message was dropped (later parts with its tag are
 * skipped); neither, with have != 0 = the message completed (kept so that a copy of any of its
 * parts is recognised as a repeat); free otherwise. */

static void slot_free(can_seg_slot_t *s)
{
    s->busy = false;
    s->dead = false;
    s->have = 0u;
    s->n_parts = 0u;
    s->max_idx = 0u;
    s->last_n = 0u;
}

void can_seg_rx_init(can_seg_rx_t *rx)
{
    if (rx == NULL) {
        return;
    }
    for (uint32_t i = 0u; i < CAN_SEG_RX_SLOTS; ++i) {
        slot_free(&rx->slot[i]);
        rx->slot[i].id = 0u;
        rx->slot[i].age = 0u;
        rx->slot[i].tag = 0u;
    }
    rx->clock = 0u;
    memset(&rx->stats, 0, sizeof rx->stats);
}

static bool in_use(const can_seg_slot_t *s)
{
    return s->busy || s->dead || s->have != 0u;
}

/* The slot of id (gathering, dropped or completed), or NULL. */
static can_seg_slot_t *slot_of(can_seg_rx_t *rx, uint32_t id)
{
    for (uint32_t i = 0u; i < CAN_SEG_RX_SLOTS; ++i) {
        can_seg_slot_t *s = &rx->slot[i];
        if (in_use(s) && s->id == id) {
            return s;
        }
    }
    return NULL;
}

/* A slot for a message of an ID that has none: a free one, else the oldest one that is not
 * gathering, else the oldest gathering one (its message lost). */
static can_seg_slot_t *slot_new(can_seg_rx_t *rx)
{
    can_seg_slot_t *best = NULL;
    int best_rank = 3;
    for (uint32_t i = 0u; i < CAN_SEG_RX_SLOTS; ++i) {
        can_seg_slot_t *s = &rx->slot[i];
        const int rank = s->busy ? 2 : (in_use(s) ? 1 : 0);
        if (rank < best_rank || (rank == best_rank && best != NULL &&
                                 (uint32_t)(rx->clock - s->age) > (uint32_t)(rx->clock - best->age))) {
            best = s;
            best_rank = rank;
        }
    }
    if (best != NULL && best->busy) {
        rx->stats.lost += 1u;
    }
    return best;
}

/* Drops the message s is gathering (if any); every state forgotten. */
static void give_up(can_seg_rx_t *rx, can_seg_slot_t *s)
{
    if (s != NULL && s->busy) {
        rx->stats.lost += 1u;
    }
    if (s != NULL) {
        slot_free(s);
    }
}

/* Drops the message s is gathering on an error: its later parts are then skipped. */
static void kill(can_seg_rx_t *rx, can_seg_slot_t *s)
{
    if (s != NULL && s->busy) {
        const uint8_t tag = s->tag;
        give_up(rx, s);
        s->dead = true;
        s->tag = tag;
        s->age = rx->clock;
    }
}

/* The payload bytes part idx of s holds (7, or the last part's count). */
static size_t part_len(const can_seg_slot_t *s, uint8_t idx)
{
    return (s->n_parts > 0u && idx + 1u == s->n_parts) ? s->last_n : CAN_SEG_PART_DATA;
}

/* True when s already holds part idx with exactly these bytes (and this last flag). */
static bool same_part(const can_seg_slot_t *s, uint8_t idx, bool last, const uint8_t *data,
                      size_t n)
{
    if ((s->have & (uint16_t)(1u << idx)) == 0u || (last != (s->n_parts == idx + 1u)) ||
        n != part_len(s, idx)) {
        return false;
    }
    return n == 0u || memcmp(&s->buf[(size_t)idx * CAN_SEG_PART_DATA], &data[1], n) == 0;
}

can_seg_status_t can_seg_rx_feed(can_seg_rx_t *rx, uint32_t id, const uint8_t *data,
                                 size_t dlc, can_seg_msg_t *out)
{
    if (rx == NULL || out == NULL || (data == NULL && dlc > 0u)) {
        return CAN_SEG_E_NULL;
    }
    rx->stats.parts += 1u;
    rx->clock += 1u;
    can_seg_slot_t *s = slot_of(rx, id);
    if (dlc < 1u || dlc > CAN_SEG_FRAME) {
        kill(rx, s);
        rx->stats.format += 1u;
        return CAN_SEG_E_FORMAT;
    }
    const uint8_t hdr = data[0];
    const uint8_t idx = (uint8_t)(hdr & CAN_SEG_INDEX_MASK);
    const bool last = (hdr & CAN_SEG_LAST) != 0u;
    const uint8_t tag = (uint8_t)((hdr >> CAN_SEG_TAG_SHIFT) & CAN_SEG_TAG_MASK);
    const size_t n = dlc - 1u;
    const size_t off = (size_t)idx * CAN_SEG_PART_DATA;
    if (idx >= CAN_SEG_MAX_PARTS || off + n > CAN_SEG_MAX_PAYLOAD ||
        (!last && dlc != CAN_SEG_FRAME) || (last && idx > 0u && n == 0u)) {
        kill(rx, s);
        rx->stats.format += 1u;
        return CAN_SEG_E_FORMAT;
    }
    if (s != NULL && s->dead && tag == s->tag) {
        s->age = rx->clock;
        rx->stats.skipped += 1u;
        return CAN_SEG_SKIP;
    }
    if (s != NULL && !s->busy && !s->dead && tag == s->tag && same_part(s, idx, last, data, n)) {
        s->age = rx->clock; /* a copy of a part of the message just completed */
        rx->stats.repeats += 1u;
        return CAN_SEG_REPEAT;
    }
    can_seg_status_t st = CAN_SEG_PENDING;
    if (s != NULL && s->busy && tag == s->tag) {
        if ((s->have & (uint16_t)(1u << idx)) != 0u) {
            if (same_part(s, idx, last, data, n)) {
                s->age = rx->clock;
                rx->stats.repeats += 1u;
                return CAN_SEG_REPEAT;
            }
            kill(rx, s); /* two different parts with one index: not one message */
            rx->stats.stray += 1u;
            return CAN_SEG_E_STRAY;
        }
        if ((s->n_parts > 0u && idx >= s->n_parts) || (last && s->max_idx > idx)) {
            kill(rx, s); /* a part beyond the last one */
            rx->stats.format += 1u;
            return CAN_SEG_E_FORMAT;
        }
    } else {
        if (s != NULL && s->busy) {
            give_up(rx, s); /* another message on this ID: the incomplete one is lost */
            rx->stats.gaps += 1u;
            st = CAN_SEG_E_GAP;
        } else if (s != NULL) {
            slot_free(s);
        } else {
            s = slot_new(rx);
            slot_free(s);
        }
        s->id = id;
        s->busy = true;
        s->tag = tag;
    }
    if (n > 0u) {
        memcpy(&s->buf[off], &data[1], n);
    }
    s->have = (uint16_t)(s->have | (uint16_t)(1u << idx));
    if (idx > s->max_idx) {
        s->max_idx = idx;
    }
    if (last) {
        s->n_parts = (uint8_t)(idx + 1u);
        s->last_n = (uint8_t)n;
    }
    s->age = rx->clock;
    if (s->n_parts == 0u || s->have != (uint16_t)((1u << s->n_parts) - 1u)) {
        return st;
    }
    s->busy = false; /* complete: tag and parts kept for the repeats */
    out->id = id;
    out->len = (size_t)(s->n_parts - 1u) * CAN_SEG_PART_DATA + s->last_n;
    memcpy(out->data, s->buf, out->len);
    rx->stats.messages += 1u;
    return CAN_SEG_DONE;
}

void can_seg_rx_flush(can_seg_rx_t *rx)
{
    if (rx == NULL) {
        return;
    }
    for (uint32_t i = 0u; i < CAN_SEG_RX_SLOTS; ++i) {
        give_up(rx, &rx->slot[i]);
    }
}

bool can_profile_parse(const char *name, can_profile_t *out)
{
    if (name == NULL || out == NULL) {
        return false;
    }
    if (strcmp(name, "fd") == 0) {
        *out = CAN_PROFILE_FD;
        return true;
    }
    if (strcmp(name, "classic") == 0) {
        *out = CAN_PROFILE_CLASSIC;
        return true;
    }
    return false;
}

const char *can_profile_name(can_profile_t p)
{
    return p == CAN_PROFILE_CLASSIC ? "classic" : "fd";
}

const char *can_seg_status_str(can_seg_status_t s)
{
    switch (s) {
    case CAN_SEG_PENDING: return "part taken";
    case CAN_SEG_DONE: return "message complete";
    case CAN_SEG_REPEAT: return "repeated part ignored";
    case CAN_SEG_SKIP: return "part of a dropped message ignored";
    case CAN_SEG_E_NULL: return "NULL argument";
    case CAN_SEG_E_FORMAT: return "bad part (length or index)";
    case CAN_SEG_E_STRAY: return "stray part (no message in progress, or another tag)";
    case CAN_SEG_E_GAP: return "part missing";
    default: return "unknown status";
    }
}
