/* can_seg_trace.c - firmware/frames/can_seg driven from stdin, for the Python twin's test
 * (tests/sil/test_can_classic_py.py): each line is a command, each answer one line.
 *   cut TAG HEX        -> the parts of payload HEX with tag TAG: "parts HEX HEX ..."
 *   feed ID HEX        -> one received frame: "OUTCOME" or "1 ID HEX" for a completed message
 *   flush              -> "lost N"
 *   stats              -> "stats parts P messages M repeats R skipped K format F stray S gaps G
 *                          lost L"
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_seg.h"

static size_t unhex(const char *s, uint8_t *out, size_t max)
{
    size_t n = 0u;
    while (s[0] != '\0' && s[1] != '\0' && n < max) {
        unsigned v = 0u;
        if (sscanf(s, "%2x", &v) != 1) {
            break;
        }
        out[n++] = (uint8_t)v;
        s += 2;
    }
    return n;
}

static void puthex(const uint8_t *p, size_t n)
{
    for (size_t i = 0u; i < n; ++i) {
        printf("%02x", p[i]);
    }
}

int main(void)
{
    static can_seg_rx_t rx;
    can_seg_rx_init(&rx);
    char line[512];
    while (fgets(line, sizeof line, stdin) != NULL) {
        char cmd[16] = "";
        char hex[400] = "";
        unsigned a = 0u;
        const int k = sscanf(line, "%15s %x %399s", cmd, &a, hex);
        uint8_t buf[200];
        if (k >= 2 && strcmp(cmd, "cut") == 0) {
            const size_t n = k == 3 ? unhex(hex, buf, sizeof buf) : 0u;
            const uint32_t parts = can_seg_parts(n);
            printf("parts");
            for (uint32_t i = 0u; i < parts; ++i) {
                uint8_t f[CAN_SEG_FRAME];
                uint8_t dlc = 0u;
                (void)can_seg_part(buf, n, (uint8_t)a, i, f, &dlc);
                printf(" ");
                puthex(f, dlc);
            }
            printf("\n");
        } else if (k >= 2 && strcmp(cmd, "feed") == 0) {
            const size_t n = k == 3 && strcmp(hex, "-") != 0 ? unhex(hex, buf, sizeof buf) : 0u;
            can_seg_msg_t m;
            const can_seg_status_t s = can_seg_rx_feed(&rx, a, buf, n, &m);
            if (s == CAN_SEG_DONE) {
                printf("1 %x ", (unsigned)m.id);
                puthex(m.data, m.len);
                printf("\n");
            } else {
                printf("%d\n", (int)s);
            }
        } else if (strcmp(cmd, "flush") == 0) {
            const uint32_t before = rx.stats.lost;
            can_seg_rx_flush(&rx);
            printf("lost %u\n", (unsigned)(rx.stats.lost - before));
        } else if (strcmp(cmd, "stats") == 0) {
            const can_seg_stats_t *st = &rx.stats;
            printf("stats parts %u messages %u repeats %u skipped %u format %u stray %u gaps %u lost %u\n",
                   (unsigned)st->parts, (unsigned)st->messages, (unsigned)st->repeats,
                   (unsigned)st->skipped,
                   (unsigned)st->format, (unsigned)st->stray, (unsigned)st->gaps, (unsigned)st->lost);
        } else {
            printf("?\n");
        }
        fflush(stdout);
    }
    return 0;
}
