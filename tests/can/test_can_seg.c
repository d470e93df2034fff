/*
 * test_can_seg.c - cmocka tests of the classic-CAN segmentation layer (firmware/frames/can_seg):
 * every payload length 0..64 cut into classic parts (at most 8 bytes, the documented header)
 * and put back together byte for byte; lost, repeated, duplicated-later, stray, interleaved
 * and malformed parts; the pinned wire bytes of one frame (the Python twin,
 * sil/transport/can_classic.py, is checked against the same bytes); and a real frame of the
 * frame layer through both ways with its CRC still checked.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "can_frames.h"
#include "can_seg.h"

typedef struct {
    uint8_t data[CAN_SEG_FRAME];
    uint8_t dlc;
} part_t;

static void fill(uint8_t *p, size_t len, uint8_t salt)
{
    for (size_t i = 0u; i < len; ++i) {
        p[i] = (uint8_t)(i * 37u + salt);
    }
}

/* Cuts payload (len) with the next tag of tx into parts[]; returns the count. */
static uint32_t cut(can_seg_tx_t *tx, const uint8_t *p, size_t len, part_t *parts)
{
    const uint32_t n = can_seg_parts(len);
    const uint8_t tag = can_seg_tx_next(tx);
    for (uint32_t i = 0u; i < n; ++i) {
        assert_int_equal(can_seg_part(p, len, tag, i, parts[i].data, &parts[i].dlc), 0);
    }
    return n;
}

static void test_parts_count(void **state)
{
    (void)state;
    assert_int_equal(can_seg_parts(0u), 1u);
    assert_int_equal(can_seg_parts(1u), 1u);
    assert_int_equal(can_seg_parts(7u), 1u);
    assert_int_equal(can_seg_parts(8u), 2u);
    assert_int_equal(can_seg_parts(63u), 9u);
    assert_int_equal(can_seg_parts(64u), 10u);
    assert_int_equal(can_seg_parts(65u), 0u);
    uint8_t f[CAN_SEG_FRAME];
    uint8_t dlc = 0u;
    const uint8_t p[64] = { 0 };
    assert_int_equal(can_seg_part(p, 64u, 0u, 10u, f, &dlc), -1);
    assert_int_equal(can_seg_part(p, 65u, 0u, 0u, f, &dlc), -1);
    assert_int_equal(can_seg_part(NULL, 1u, 0u, 0u, f, &dlc), -1);
    assert_int_equal(can_seg_part(NULL, 0u, 0u, 0u, f, &dlc), 0);
    assert_int_equal(dlc, 1u);
    assert_int_equal(f[0], CAN_SEG_LAST);
}

/* Every length 0..64, in order: the parts follow the documented layout, and the receiver
 * gives back the same bytes, exactly once, on the last part. */
static void test_every_length_roundtrip(void **state)
{
    (void)state;
    can_seg_tx_t tx;
    can_seg_rx_t rx;
    can_seg_tx_init(&tx);
    can_seg_rx_init(&rx);
    for (size_t len = 0u; len <= CAN_SEG_MAX_PAYLOAD; ++len) {
        uint8_t p[CAN_SEG_MAX_PAYLOAD];
        fill(p, len, (uint8_t)len);
        part_t parts[CAN_SEG_MAX_PARTS];
        const uint32_t n = cut(&tx, p, len, parts);
        const uint8_t tag = (uint8_t)(len & 7u);
        for (uint32_t i = 0u; i < n; ++i) {
            const bool last = i + 1u == n;
            assert_int_equal(parts[i].data[0], i | (last ? 0x10u : 0u) | (uint32_t)tag << 5);
            assert_true(parts[i].dlc >= 1u && parts[i].dlc <= 8u);
            if (!last) {
                assert_int_equal(parts[i].dlc, 8u);
            }
            can_seg_msg_t m;
            memset(&m, 0xEE, sizeof m);
            const can_seg_status_t s = can_seg_rx_feed(&rx, 0x101u, parts[i].data, parts[i].dlc, &m);
            if (!last) {
                assert_int_equal(s, CAN_SEG_PENDING);
                continue;
            }
            assert_int_equal(s, CAN_SEG_DONE);
            assert_int_equal(m.id, 0x101u);
            assert_int_equal(m.len, len);
            if (len > 0u) {
                assert_memory_equal(m.data, p, len);
            }
        }
        assert_int_equal((n - 1u) * 7u + parts[n - 1u].dlc - 1u, len);
    }
    assert_int_equal(rx.stats.messages, 65u);
    assert_int_equal(rx.stats.lost + rx.stats.gaps + rx.stats.stray + rx.stats.format, 0u);
}

/* A lost part (any of them, every length with two parts or more): the message is never
 * delivered, and the next message of the same ID is. */
static void test_lost_part(void **state)
{
    (void)state;
    for (size_t len = 8u; len <= CAN_SEG_MAX_PAYLOAD; ++len) {
        const uint32_t n = can_seg_parts(len);
        for (uint32_t drop = 0u; drop < n; ++drop) {
            can_seg_tx_t tx;
            can_seg_rx_t rx;
            can_seg_tx_init(&tx);
            can_seg_rx_init(&rx);
            uint8_t p[CAN_SEG_MAX_PAYLOAD];
            fill(p, len, 3u);
            part_t parts[CAN_SEG_MAX_PARTS];
            (void)cut(&tx, p, len, parts);
            can_seg_msg_t m;
            for (uint32_t i = 0u; i < n; ++i) {
                if (i == drop) {
                    continue;
                }
                const can_seg_status_t s = can_seg_rx_feed(&rx, 0x100u, parts[i].data, parts[i].dlc, &m);
                assert_int_equal(s, CAN_SEG_PENDING); /* never complete */
            }
            /* the next message (another tag) reports the incomplete one once, and comes whole */
            fill(p, len, 4u);
            (void)cut(&tx, p, len, parts);
            for (uint32_t i = 0u; i < n; ++i) {
                const can_seg_status_t s = can_seg_rx_feed(&rx, 0x100u, parts[i].data, parts[i].dlc, &m);
                assert_int_equal(s, i + 1u == n ? CAN_SEG_DONE : (i == 0u ? CAN_SEG_E_GAP : CAN_SEG_PENDING));
            }
            assert_int_equal(rx.stats.lost, 1u);
            assert_int_equal(rx.stats.gaps, 1u);
            assert_int_equal(m.len, len);
            assert_memory_equal(m.data, p, len);
            assert_int_equal(rx.stats.messages, 1u);
        }
    }
}

/* A part received twice in a row (classic CAN's double reception) is ignored: one message,
 * the same bytes. A part repeated later (not at once) breaks the message. */
static void test_duplicated_part(void **state)
{
    (void)state;
    for (size_t len = 0u; len <= CAN_SEG_MAX_PAYLOAD; ++len) {
        const uint32_t n = can_seg_parts(len);
        for (uint32_t dup = 0u; dup < n; ++dup) {
            can_seg_tx_t tx;
            can_seg_rx_t rx;
            can_seg_tx_init(&tx);
            can_seg_rx_init(&rx);
            uint8_t p[CAN_SEG_MAX_PAYLOAD];
            fill(p, len, 9u);
            part_t parts[CAN_SEG_MAX_PARTS];
            (void)cut(&tx, p, len, parts);
            can_seg_msg_t m;
            int done = 0;
            for (uint32_t i = 0u; i < n; ++i) {
                can_seg_status_t s = can_seg_rx_feed(&rx, 0x111u, parts[i].data, parts[i].dlc, &m);
                done += s == CAN_SEG_DONE;
                if (i == dup) {
                    s = can_seg_rx_feed(&rx, 0x111u, parts[i].data, parts[i].dlc, &m);
                    assert_int_equal(s, CAN_SEG_REPEAT);
                }
            }
            assert_int_equal(done, 1);
            assert_int_equal(m.len, len);
            if (len > 0u) {
                assert_memory_equal(m.data, p, len);
            }
            assert_int_equal(rx.stats.repeats, 1u);
        }
    }
    /* parts in another order (reversed, and shuffled): the same message, once; a copy of any
     * part later, even after completion, is a repeat */
    can_seg_tx_t tx;
    can_seg_rx_t rx;
    can_seg_tx_init(&tx);
    can_seg_rx_init(&rx);
    uint8_t p[64];
    fill(p, 64u, 1u);
    part_t parts[CAN_SEG_MAX_PARTS];
    (void)cut(&tx, p, 64u, parts);
    can_seg_msg_t m;
    for (uint32_t k = 0u; k < 10u; ++k) {
        const uint32_t i = 9u - k;
        assert_int_equal(can_seg_rx_feed(&rx, 0x101u, parts[i].data, parts[i].dlc, &m),
                         k == 9u ? CAN_SEG_DONE : CAN_SEG_PENDING);
    }
    assert_memory_equal(m.data, p, 64u);
    assert_int_equal(can_seg_rx_feed(&rx, 0x101u, parts[3].data, 8u, &m), CAN_SEG_REPEAT);
    static const uint32_t order[10] = { 4u, 0u, 9u, 2u, 7u, 1u, 8u, 3u, 6u, 5u };
    fill(p, 64u, 2u);
    (void)cut(&tx, p, 64u, parts);
    for (uint32_t k = 0u; k < 10u; ++k) {
        const uint32_t i = order[k];
        assert_int_equal(can_seg_rx_feed(&rx, 0x101u, parts[i].data, parts[i].dlc, &m),
                         k == 9u ? CAN_SEG_DONE : CAN_SEG_PENDING);
        if (k == 4u) { /* a copy in the middle */
            assert_int_equal(can_seg_rx_feed(&rx, 0x101u, parts[order[1]].data, 8u, &m), CAN_SEG_REPEAT);
        }
    }
    assert_memory_equal(m.data, p, 64u);
    assert_int_equal(rx.stats.messages, 2u);
    assert_int_equal(rx.stats.lost + rx.stats.gaps + rx.stats.stray + rx.stats.format, 0u);
}

/* Stray parts: one with nothing started begins a message that never completes (reported once,
 * when the next message starts: that one is whole); one whose index already holds other bytes
 * of the message being gathered drops that message (reported once, its later parts skipped). */
static void test_stray_part(void **state)
{
    (void)state;
    can_seg_tx_t a, b;
    can_seg_rx_t rx;
    can_seg_tx_init(&a);
    can_seg_tx_init(&b);
    (void)can_seg_tx_next(&b); /* b's tags differ from a's */
    can_seg_rx_init(&rx);
    uint8_t p[64], q[64];
    fill(p, 64u, 5u);
    fill(q, 64u, 6u);
    part_t pa[CAN_SEG_MAX_PARTS], pb[CAN_SEG_MAX_PARTS];
    (void)cut(&a, p, 64u, pa);
    (void)cut(&b, q, 64u, pb);
    can_seg_msg_t m;
    assert_int_equal(can_seg_rx_feed(&rx, 0x101u, pb[4].data, 8u, &m), CAN_SEG_PENDING);
    for (uint32_t i = 0u; i < 10u; ++i) {
        assert_int_equal(can_seg_rx_feed(&rx, 0x101u, pa[i].data, pa[i].dlc, &m),
                         i == 0u ? CAN_SEG_E_GAP : (i == 9u ? CAN_SEG_DONE : CAN_SEG_PENDING));
    }
    assert_memory_equal(m.data, p, 64u);
    assert_int_equal(rx.stats.lost, 1u);
    /* a forged part 3 with the tag of the message being gathered */
    (void)cut(&a, p, 64u, pa);
    for (uint32_t i = 0u; i < 5u; ++i) {
        assert_int_equal(can_seg_rx_feed(&rx, 0x101u, pa[i].data, 8u, &m), CAN_SEG_PENDING);
    }
    uint8_t forged[8];
    memcpy(forged, pa[3].data, 8u);
    forged[5] ^= 0x20u;
    assert_int_equal(can_seg_rx_feed(&rx, 0x101u, forged, 8u, &m), CAN_SEG_E_STRAY);
    for (uint32_t i = 5u; i < 10u; ++i) { /* the dropped message's rest: skipped, not reported */
        assert_int_equal(can_seg_rx_feed(&rx, 0x101u, pa[i].data, pa[i].dlc, &m), CAN_SEG_SKIP);
    }
    assert_int_equal(rx.stats.messages, 1u);
    assert_int_equal(rx.stats.lost, 2u);
    assert_int_equal(rx.stats.skipped, 5u);
    assert_int_equal(rx.stats.stray, 1u);
    /* the next message is whole */
    (void)cut(&a, p, 64u, pa);
    for (uint32_t i = 0u; i < 10u; ++i) {
        assert_int_equal(can_seg_rx_feed(&rx, 0x101u, pa[i].data, pa[i].dlc, &m),
                         i == 9u ? CAN_SEG_DONE : CAN_SEG_PENDING);
    }
    assert_memory_equal(m.data, p, 64u);
    /* a part beyond the last one */
    (void)cut(&a, p, 20u, pa); /* 3 parts */
    assert_int_equal(can_seg_rx_feed(&rx, 0x101u, pa[2].data, pa[2].dlc, &m), CAN_SEG_PENDING);
    uint8_t beyond[8] = { 0 };
    beyond[0] = (uint8_t)((pa[0].data[0] & 0xE0u) | 5u);
    assert_int_equal(can_seg_rx_feed(&rx, 0x101u, beyond, 8u, &m), CAN_SEG_E_FORMAT);
}

/* Two messages of one ID whose lost parts would fit together (the first's tail and the
 * second's head lost) never combine: the tags differ. */
static void test_no_combination_across_messages(void **state)
{
    (void)state;
    can_seg_tx_t tx;
    can_seg_rx_t rx;
    can_seg_tx_init(&tx);
    can_seg_rx_init(&rx);
    uint8_t p[64], q[64];
    fill(p, 64u, 1u);
    fill(q, 64u, 2u);
    part_t pa[CAN_SEG_MAX_PARTS], pb[CAN_SEG_MAX_PARTS];
    (void)cut(&tx, p, 64u, pa);
    (void)cut(&tx, q, 64u, pb);
    can_seg_msg_t m;
    for (uint32_t k = 1u; k < 10u; ++k) {
        can_seg_rx_init(&rx);
        int done = 0;
        for (uint32_t i = 0u; i < k; ++i) {
            done += can_seg_rx_feed(&rx, 0x100u, pa[i].data, pa[i].dlc, &m) == CAN_SEG_DONE;
        }
        for (uint32_t i = k; i < 10u; ++i) {
            done += can_seg_rx_feed(&rx, 0x100u, pb[i].data, pb[i].dlc, &m) == CAN_SEG_DONE;
        }
        assert_int_equal(done, 0);
    }
    /* eight messages later the tag comes back */
    assert_int_equal(pa[0].data[0] >> 5, 0u);
    for (int i = 0; i < 6; ++i) {
        (void)can_seg_tx_next(&tx);
    }
    (void)cut(&tx, q, 64u, pb);
    assert_int_equal(pb[0].data[0] >> 5, 0u);
}

/* Parts of messages of different IDs interleaved (two senders on one bus): each comes back
 * whole. More IDs at once than slots: the oldest message in progress is given up. */
static void test_interleaved_ids(void **state)
{
    (void)state;
    can_seg_tx_t tx[CAN_SEG_RX_SLOTS + 1u];
    can_seg_rx_t rx;
    can_seg_rx_init(&rx);
    uint8_t p[CAN_SEG_RX_SLOTS + 1u][64];
    part_t parts[CAN_SEG_RX_SLOTS + 1u][CAN_SEG_MAX_PARTS];
    uint32_t n[CAN_SEG_RX_SLOTS + 1u];
    for (uint32_t s = 0u; s <= CAN_SEG_RX_SLOTS; ++s) {
        can_seg_tx_init(&tx[s]);
        fill(p[s], 40u + s, (uint8_t)(s * 11u));
        n[s] = cut(&tx[s], p[s], 40u + s, parts[s]);
    }
    can_seg_msg_t m;
    int done[CAN_SEG_RX_SLOTS + 1u] = { 0 };
    for (uint32_t i = 0u; i < CAN_SEG_MAX_PARTS; ++i) {
        for (uint32_t s = 0u; s < CAN_SEG_RX_SLOTS; ++s) {
            if (i >= n[s]) {
                continue;
            }
            const can_seg_status_t r = can_seg_rx_feed(&rx, 0x100u + s, parts[s][i].data,
                                                       parts[s][i].dlc, &m);
            assert_true(r == CAN_SEG_PENDING || r == CAN_SEG_DONE);
            if (r == CAN_SEG_DONE) {
                assert_int_equal(m.id, 0x100u + s);
                assert_int_equal(m.len, 40u + s);
                assert_memory_equal(m.data, p[s], m.len);
                done[s] += 1;
            }
        }
    }
    for (uint32_t s = 0u; s < CAN_SEG_RX_SLOTS; ++s) {
        assert_int_equal(done[s], 1);
    }
    /* one more ID than slots, all in progress: the oldest (ID 0x100) is given up */
    can_seg_rx_init(&rx);
    for (uint32_t s = 0u; s <= CAN_SEG_RX_SLOTS; ++s) {
        assert_int_equal(can_seg_rx_feed(&rx, 0x100u + s, parts[s][0].data, 8u, &m), CAN_SEG_PENDING);
    }
    assert_int_equal(rx.stats.lost, 1u);
    for (uint32_t s = 1u; s <= CAN_SEG_RX_SLOTS; ++s) {
        for (uint32_t i = 1u; i < n[s]; ++i) {
            const can_seg_status_t r = can_seg_rx_feed(&rx, 0x100u + s, parts[s][i].data,
                                                       parts[s][i].dlc, &m);
            assert_int_equal(r, i + 1u == n[s] ? CAN_SEG_DONE : CAN_SEG_PENDING);
        }
        assert_memory_equal(m.data, p[s], m.len);
    }
    can_seg_rx_flush(&rx);
    assert_int_equal(rx.stats.lost, 1u); /* nothing was in progress any more */
    assert_int_equal(can_seg_rx_feed(&rx, 0x100u, parts[0][0].data, 8u, &m), CAN_SEG_PENDING);
    can_seg_rx_flush(&rx);
    assert_int_equal(rx.stats.lost, 2u);
}

/* Malformed parts: each dropped with the message in progress of its ID. */
static void test_bad_parts(void **state)
{
    (void)state;
    can_seg_rx_t rx;
    can_seg_msg_t m;
    const uint8_t z[8] = { 0 };
    struct {
        uint8_t hdr;
        uint8_t dlc;
    } bad[] = {
        { 0x00u, 0u },   /* no header */
        { 0x00u, 9u },   /* longer than classic CAN */
        { 0x0Au, 8u },   /* index 10 */
        { 0x1Fu, 2u },   /* index 15, last */
        { 0x00u, 7u },   /* a first part, not last, shorter than 8 */
        { 0x19u, 3u },   /* index 9 last with 2 bytes: 65 bytes */
        { 0x09u, 8u },   /* index 9 not last: beyond 64 */
        { 0x13u, 1u },   /* a last part with no data after part 0 */
    };
    for (size_t k = 0u; k < sizeof bad / sizeof bad[0]; ++k) {
        can_seg_rx_init(&rx);
        uint8_t first[8] = { 0x00u, 1, 2, 3, 4, 5, 6, 7 };
        assert_int_equal(can_seg_rx_feed(&rx, 0x101u, first, 8u, &m), CAN_SEG_PENDING);
        uint8_t f[8];
        memcpy(f, z, sizeof f);
        f[0] = bad[k].hdr;
        assert_int_equal(can_seg_rx_feed(&rx, 0x101u, f, bad[k].dlc, &m), CAN_SEG_E_FORMAT);
        assert_int_equal(rx.stats.lost, 1u);
        uint8_t second[8] = { 0x01u, 1, 2, 3, 4, 5, 6, 7 };
        assert_int_equal(can_seg_rx_feed(&rx, 0x101u, second, 8u, &m), CAN_SEG_SKIP);
        second[0] = 0x21u; /* another tag: the next message begins */
        assert_int_equal(can_seg_rx_feed(&rx, 0x101u, second, 8u, &m), CAN_SEG_PENDING);
    }
    assert_int_equal(can_seg_rx_feed(NULL, 1u, z, 1u, &m), CAN_SEG_E_NULL);
    assert_int_equal(can_seg_rx_feed(&rx, 1u, NULL, 1u, &m), CAN_SEG_E_NULL);
    assert_int_equal(can_seg_rx_feed(&rx, 1u, z, 1u, NULL), CAN_SEG_E_NULL);
    assert_string_equal(can_seg_status_str(CAN_SEG_E_GAP), "part missing");
    /* the largest index with its last byte: 64 bytes exactly */
    can_seg_rx_init(&rx);
    uint8_t p[64];
    fill(p, 64u, 0u);
    can_seg_tx_t tx;
    can_seg_tx_init(&tx);
    part_t parts[CAN_SEG_MAX_PARTS];
    (void)cut(&tx, p, 64u, parts);
    assert_int_equal(parts[9].data[0], 0x19u);
    assert_int_equal(parts[9].dlc, 2u);
}

/* The wire bytes of one frame, pinned: a TrackState of the frame layer cut into its 10 parts
 * (the Python twin's test pins the same bytes); reassembled, it decodes with its CRC checked,
 * and one flipped payload bit in one part is caught by that CRC. */
static void test_frame_layer_payload(void **state)
{
    (void)state;
    node_msg_t st;
    memset(&st, 0, sizeof st);
    st.kind = NODE_MSG_TRACK_STATE;
    st.u.state.seq = 0x01020304u;
    st.u.state.iteration = 3u;
    st.u.state.k = 17u;
    st.u.state.t_us = 1000;
    st.u.state.y = 0.125;
    st.u.state.yd = -0.5;
    uint8_t buf[CAN_FRAME_PAYLOAD];
    uint32_t id = 0u;
    assert_int_equal(can_frames_encode(CAN_ROLE_PLANT, &st, &id, buf), CAN_FRAMES_OK);
    can_seg_tx_t tx;
    can_seg_tx_init(&tx);
    (void)can_seg_tx_next(&tx);
    (void)can_seg_tx_next(&tx); /* tag 2 */
    part_t parts[CAN_SEG_MAX_PARTS];
    assert_int_equal(cut(&tx, buf, sizeof buf, parts), 10u);
    static const uint8_t first[8] = { 0x40u, 0x04u, 0x03u, 0x02u, 0x01u, 0x03u, 0x00u, 0x00u };
    assert_memory_equal(parts[0].data, first, 8u);
    assert_int_equal(parts[9].data[0], 0x59u);
    assert_int_equal(parts[9].dlc, 2u);
    assert_int_equal(parts[9].data[1], buf[63]);
    can_seg_rx_t rx;
    can_seg_rx_init(&rx);
    can_seg_msg_t m;
    for (uint32_t i = 0u; i < 10u; ++i) {
        (void)can_seg_rx_feed(&rx, id, parts[i].data, parts[i].dlc, &m);
    }
    node_msg_t out;
    assert_int_equal(can_frames_decode(m.id, m.data, m.len, &out), CAN_FRAMES_OK);
    assert_int_equal(out.kind, NODE_MSG_TRACK_STATE);
    assert_int_equal(out.u.state.seq, 0x01020304u);
    assert_int_equal(cut(&tx, buf, sizeof buf, parts), 10u); /* sent again (tag 3) */
    parts[4].data[3] ^= 0x08u; /* a bit error the bus did not catch */
    for (uint32_t i = 0u; i < 10u; ++i) {
        (void)can_seg_rx_feed(&rx, id, parts[i].data, parts[i].dlc, &m);
    }
    assert_int_equal(can_frames_decode(m.id, m.data, m.len, &out), CAN_FRAMES_E_CRC);
    assert_int_equal(out.kind, NODE_MSG_MALFORMED);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parts_count),
        cmocka_unit_test(test_every_length_roundtrip),
        cmocka_unit_test(test_lost_part),
        cmocka_unit_test(test_duplicated_part),
        cmocka_unit_test(test_stray_part),
        cmocka_unit_test(test_no_combination_across_messages),
        cmocka_unit_test(test_interleaved_ids),
        cmocka_unit_test(test_bad_parts),
        cmocka_unit_test(test_frame_layer_payload),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
