/* fuzz_can_seg.c - the classic-CAN segmentation layer (firmware/frames/can_seg) under any
 * sequence of classic frames (IDs from a small set, any DLC 0..15, any bytes), mixed with whole
 * messages the fuzzer sizes and with parts of them dropped, repeated or swapped. Invariants:
 * every outcome is a documented one; a completed message holds at most 64 bytes and comes
 * from exactly its parts (re-cut with its tag, it gives the very frame that completed it); the counters only grow; a message sent whole after a flush comes back
 * byte for byte. */
#include <string.h>

#include "can_seg.h"
#include "fuzz_input.h"

static can_seg_rx_t RX;

static void send_whole(can_seg_tx_t *tx, uint32_t id, const uint8_t *p, size_t len)
{
    const uint32_t n = can_seg_parts(len);
    const uint8_t tag = can_seg_tx_next(tx);
    can_seg_msg_t m;
    can_seg_status_t s = CAN_SEG_PENDING;
    for (uint32_t i = 0u; i < n; ++i) {
        uint8_t f[CAN_SEG_FRAME];
        uint8_t dlc = 0u;
        if (can_seg_part(p, len, tag, i, f, &dlc) != 0) __builtin_trap();
        s = can_seg_rx_feed(&RX, id, f, dlc, &m);
        if (s != (i + 1u == n ? CAN_SEG_DONE : CAN_SEG_PENDING)) __builtin_trap();
    }
    if (m.id != id || m.len != len || (len > 0u && memcmp(m.data, p, len) != 0)) __builtin_trap();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_t f = { data, size };
    can_seg_rx_init(&RX);
    can_seg_tx_t tx;
    can_seg_tx_init(&tx);
    can_seg_stats_t before = RX.stats;
    for (int ops = 0; ops < 4000 && !fz_empty(&f); ++ops) {
        const uint8_t op = fz_u8(&f);
        const uint32_t id = 0x100u + (uint32_t)(fz_u8(&f) % 6u);
        can_seg_msg_t m;
        if (op < 128u) { /* one raw frame */
            uint8_t fr[16];
            const size_t dlc = fz_u8(&f) % 16u;
            for (size_t i = 0u; i < sizeof fr; ++i) fr[i] = fz_u8(&f);
            const can_seg_status_t s = can_seg_rx_feed(&RX, id, fr, dlc, &m);
            if (s < CAN_SEG_E_GAP || s > CAN_SEG_SKIP || s == CAN_SEG_E_NULL) __builtin_trap();
            if (s == CAN_SEG_DONE) {
                if (m.len > CAN_SEG_MAX_PAYLOAD || m.id != id) __builtin_trap();
                /* the part fed is that part of the message re-cut with its tag */
                uint8_t again[CAN_SEG_FRAME];
                uint8_t adlc = 0u;
                const uint32_t last = (uint32_t)(fr[0] & CAN_SEG_INDEX_MASK);
                const uint8_t tag = (uint8_t)(fr[0] >> CAN_SEG_TAG_SHIFT);
                if (can_seg_part(m.data, m.len, tag, last, again, &adlc) != 0) __builtin_trap();
                if (adlc != dlc || memcmp(again, fr, dlc) != 0) __builtin_trap();
            }
        } else if (op < 192u) { /* a whole message, possibly damaged on the way */
            uint8_t p[CAN_SEG_MAX_PAYLOAD];
            const size_t len = fz_u8(&f) % (CAN_SEG_MAX_PAYLOAD + 1u);
            for (size_t i = 0u; i < len; ++i) p[i] = fz_u8(&f);
            const uint8_t harm = fz_u8(&f);
            const uint32_t n = can_seg_parts(len);
            const uint8_t tag = can_seg_tx_next(&tx);
            const uint32_t k = (uint32_t)(harm >> 2) % n;
            for (uint32_t i = 0u; i < n; ++i) {
                uint8_t fr[CAN_SEG_FRAME];
                uint8_t dlc = 0u;
                const uint32_t j = ((harm & 3u) == 3u && i + 1u < n && i == k) ? i + 1u
                                   : ((harm & 3u) == 3u && i == k + 1u) ? k : i;
                if (can_seg_part(p, len, tag, j, fr, &dlc) != 0) __builtin_trap();
                if ((harm & 3u) == 1u && i == k) continue;              /* lost */
                (void)can_seg_rx_feed(&RX, id, fr, dlc, &m);
                if ((harm & 3u) == 2u && i == k) (void)can_seg_rx_feed(&RX, id, fr, dlc, &m);
            }
        } else if (op < 200u) {
            can_seg_rx_flush(&RX);
            uint8_t p[CAN_SEG_MAX_PAYLOAD];
            const size_t len = fz_u8(&f) % (CAN_SEG_MAX_PAYLOAD + 1u);
            for (size_t i = 0u; i < len; ++i) p[i] = fz_u8(&f);
            send_whole(&tx, id, p, len);
        }
        const can_seg_stats_t now = RX.stats;
        if (now.parts < before.parts || now.messages < before.messages ||
            now.lost < before.lost || now.stray < before.stray || now.gaps < before.gaps ||
            now.format < before.format || now.repeats < before.repeats ||
            now.skipped < before.skipped) __builtin_trap();
        before = now;
    }
    return 0;
}
