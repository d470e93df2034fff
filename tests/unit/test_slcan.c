/* test_slcan.c - the SLCAN codec of the PIL link (firmware/ports/baremetal/slcan.c). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "slcan.h"

static can_frame_t frame(uint32_t id, uint8_t len, uint8_t flags)
{
    can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    f.flags = flags;
    for (uint32_t i = 0u; i < len; ++i) f.data[i] = (uint8_t)(i * 37u + 5u);
    return f;
}

static void expect_line(const can_frame_t *f, const char *want)
{
    char line[SLCAN_LINE_MAX + 1u];
    const int n = slcan_encode(f, line, sizeof line);
    assert_int_equal(n, (int)strlen(want));
    assert_memory_equal(line, want, (size_t)n);
}

static void test_encode_classic(void **state)
{
    (void)state;
    can_frame_t f = frame(0x123u, 3u, 0u);
    f.data[0] = 0xDEu;
    f.data[1] = 0xADu;
    f.data[2] = 0x01u;
    expect_line(&f, "t1233DEAD01\r");
    f = frame(0x7FFu, 0u, 0u);
    expect_line(&f, "t7FF0\r");
    f = frame(0x1ABCDEF0u, 1u, CAN_FLAG_EXT);
    f.data[0] = 0xA5u;
    expect_line(&f, "T1ABCDEF01A5\r");
}

static void test_encode_fd_dlc_codes(void **state)
{
    (void)state;
    static const uint8_t lens[] = { 12, 16, 20, 24, 32, 48, 64 };
    static const char codes[] = "9ABCDEF";
    for (size_t i = 0u; i < sizeof lens; ++i) {
        can_frame_t f = frame(0x101u, lens[i], CAN_FLAG_FD);
        char line[SLCAN_LINE_MAX + 1u];
        const int n = slcan_encode(&f, line, sizeof line);
        assert_int_equal(n, 1 + 3 + 1 + 2 * lens[i] + 1);
        assert_int_equal(line[0], 'd');
        assert_int_equal(line[4], codes[i]);
        assert_int_equal(line[n - 1], '\r');
    }
    can_frame_t f = frame(0x100u, 64u, CAN_FLAG_FD | SLCAN_FLAG_BRS);
    char line[SLCAN_LINE_MAX + 1u];
    assert_int_equal(slcan_encode(&f, line, sizeof line), 134);
    assert_int_equal(line[0], 'b');
    f = frame(0x1FFFFFFFu, 64u, CAN_FLAG_FD | CAN_FLAG_EXT);
    assert_int_equal(slcan_encode(&f, line, sizeof line), (int)SLCAN_LINE_MAX + 1);
    assert_int_equal(line[0], 'D');
}

static void test_encode_rejects(void **state)
{
    (void)state;
    char line[SLCAN_LINE_MAX + 1u];
    can_frame_t f = frame(0x800u, 1u, 0u); /* 11-bit id out of range */
    assert_int_equal(slcan_encode(&f, line, sizeof line), SLCAN_E_ARG);
    f = frame(0x20000000u, 1u, CAN_FLAG_EXT);
    assert_int_equal(slcan_encode(&f, line, sizeof line), SLCAN_E_ARG);
    f = frame(0x100u, 9u, 0u); /* classic > 8 */
    assert_int_equal(slcan_encode(&f, line, sizeof line), SLCAN_E_ARG);
    f = frame(0x100u, 13u, CAN_FLAG_FD); /* not an FD length */
    assert_int_equal(slcan_encode(&f, line, sizeof line), SLCAN_E_ARG);
    f = frame(0x100u, 64u, CAN_FLAG_FD);
    assert_int_equal(slcan_encode(&f, line, 133u), SLCAN_E_ARG); /* needs 134 */
    assert_int_equal(slcan_encode(&f, line, 134u), 134);
}

static void test_round_trip_every_length(void **state)
{
    (void)state;
    static const uint8_t flags[] = { 0u, CAN_FLAG_EXT, CAN_FLAG_FD, CAN_FLAG_FD | CAN_FLAG_EXT,
                                     CAN_FLAG_FD | SLCAN_FLAG_BRS };
    for (size_t fi = 0u; fi < sizeof flags; ++fi) {
        const int fd = (flags[fi] & CAN_FLAG_FD) != 0u;
        for (uint32_t n = 0u; n <= (fd ? 64u : 8u); ++n) {
            if (fd && slcan_fd_dlc(n) < 0) continue;
            const can_frame_t f = frame((flags[fi] & CAN_FLAG_EXT) ? 0x12345678u : 0x5A5u,
                                        (uint8_t)n, flags[fi]);
            char line[SLCAN_LINE_MAX + 1u];
            const int len = slcan_encode(&f, line, sizeof line);
            assert_true(len > 0);
            can_frame_t g;
            memset(&g, 0xEE, sizeof g);
            assert_int_equal(slcan_decode(line, (size_t)len - 1u, &g), SLCAN_OK);
            assert_int_equal(g.id, f.id);
            assert_int_equal(g.len, f.len);
            assert_int_equal(g.flags, f.flags);
            assert_memory_equal(g.data, f.data, n);
        }
    }
}

static int dec(const char *s)
{
    can_frame_t f;
    return slcan_decode(s, strlen(s), &f);
}

static void test_decode_errors(void **state)
{
    (void)state;
    assert_int_equal(dec("t1233DEAD01"), SLCAN_OK);
    assert_int_equal(dec("t1233dead01"), SLCAN_OK); /* lower case is read */
    assert_int_equal(dec(""), SLCAN_E_CMD);
    assert_int_equal(dec("r1230"), SLCAN_E_CMD);     /* remote frame: not data */
    assert_int_equal(dec("x1230"), SLCAN_E_CMD);
    assert_int_equal(dec("t1G33DEAD01"), SLCAN_E_HEX); /* bad id digit */
    assert_int_equal(dec("t123GDEAD01"), SLCAN_E_HEX); /* bad DLC digit */
    assert_int_equal(dec("t1233DEXD01"), SLCAN_E_HEX); /* bad data digit */
    assert_int_equal(dec("t1233DEAD0"), SLCAN_E_LEN);  /* one digit short */
    assert_int_equal(dec("t1233DEAD0101"), SLCAN_E_LEN); /* one byte long */
    assert_int_equal(dec("t123"), SLCAN_E_LEN);        /* no DLC */
    assert_int_equal(dec("t12"), SLCAN_E_LEN);
    assert_int_equal(dec("t1239"), SLCAN_E_LEN);       /* classic DLC 9 */
    assert_int_equal(dec("t800"), SLCAN_E_LEN);        /* short before the id check */
    assert_int_equal(dec("t8000"), SLCAN_E_ID);        /* 11-bit id 0x800 */
    assert_int_equal(dec("T200000000"), SLCAN_E_ID);   /* 29-bit id 0x20000000 */
    char big[SLCAN_LINE_MAX + 2u];
    memset(big, '0', sizeof big);
    big[0] = 'D';
    assert_int_equal(slcan_decode(big, SLCAN_LINE_MAX + 1u, &(can_frame_t){ 0 }), SLCAN_E_LONG);
    big[9] = 'F';
    assert_int_equal(slcan_decode(big, SLCAN_LINE_MAX, &(can_frame_t){ 0 }), SLCAN_OK);
    /* a dropped byte of a 64-byte FD line: length no longer matches the DLC */
    can_frame_t f = frame(0x101u, 64u, CAN_FLAG_FD);
    char line[SLCAN_LINE_MAX + 1u];
    const int n = slcan_encode(&f, line, sizeof line);
    memmove(line + 20, line + 21, (size_t)n - 21u);
    assert_int_equal(slcan_decode(line, (size_t)n - 2u, &f), SLCAN_E_LEN);
}

static int feed_str(slcan_rx_t *rx, const char *s, can_frame_t *f, int *errors)
{
    int frames = 0;
    for (const char *p = s; *p != '\0'; ++p) {
        const int r = slcan_rx_frame(rx, (uint8_t)*p, f);
        if (r == 1) frames += 1;
        if (r < 0) *errors += 1;
    }
    return frames;
}

static void test_stream_assembly(void **state)
{
    (void)state;
    slcan_rx_t rx;
    slcan_rx_init(&rx);
    can_frame_t f;
    int errors = 0;
    assert_int_equal(feed_str(&rx, "\r\nt1231AA\rt1232BBCC\n\r", &f, &errors), 2);
    assert_int_equal(errors, 0);
    assert_int_equal(f.len, 2);
    assert_int_equal(f.data[1], 0xCC);
    /* a bad line between good ones costs only itself */
    assert_int_equal(feed_str(&rx, "t1231A\rt1231AB\r", &f, &errors), 1);
    assert_int_equal(errors, 1);
    assert_int_equal(f.data[0], 0xAB);
    /* an overlong line is dropped at its terminator; the next one decodes */
    errors = 0;
    for (unsigned i = 0u; i < 400u; ++i) {
        assert_true(slcan_rx_frame(&rx, (uint8_t)'0', &f) == 0);
    }
    assert_int_equal(slcan_rx_frame(&rx, (uint8_t)'\r', &f), SLCAN_E_LONG);
    assert_int_equal(feed_str(&rx, "t7FF0\r", &f, &errors), 1);
    assert_int_equal(errors, 0);
    assert_int_equal(f.id, 0x7FFu);
    /* exactly SLCAN_LINE_MAX characters is a line, one more is overlong */
    char big[SLCAN_LINE_MAX + 3u];
    memset(big, '0', sizeof big);
    big[0] = 'D';
    big[9] = 'F';
    big[SLCAN_LINE_MAX] = '\r';
    big[SLCAN_LINE_MAX + 1u] = '\0';
    assert_int_equal(feed_str(&rx, big, &f, &errors), 1);
    assert_int_equal(f.len, 64);
    assert_int_equal(f.id, 0u);
    big[SLCAN_LINE_MAX] = '0';
    big[SLCAN_LINE_MAX + 1u] = '\r';
    big[SLCAN_LINE_MAX + 2u] = '\0';
    assert_int_equal(feed_str(&rx, big, &f, &errors), 0);
    assert_int_equal(errors, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_encode_classic),
        cmocka_unit_test(test_encode_fd_dlc_codes),
        cmocka_unit_test(test_encode_rejects),
        cmocka_unit_test(test_round_trip_every_length),
        cmocka_unit_test(test_decode_errors),
        cmocka_unit_test(test_stream_assembly),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
