/* slcan.c - SLCAN (Lawicel) lines with the CAN FD extension (see slcan.h). */
#include "slcan.h"

static const uint8_t k_fd_len[16] = { 0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64 };
static const char k_hex[16] = { '0', '1', '2', '3', '4', '5', '6', '7',
                                '8', '9', 'A', 'B', 'C', 'D', 'E', 'F' };

int slcan_fd_dlc(uint32_t n)
{
    for (int i = 0; i < 16; ++i) {
        if (k_fd_len[i] == n) return i;
    }
    return -1;
}

static int hexval(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
}

int slcan_encode(const can_frame_t *f, char *line, size_t cap)
{
    const int ext = (f->flags & CAN_FLAG_EXT) != 0u;
    const int fd = (f->flags & CAN_FLAG_FD) != 0u;
    const unsigned id_digits = ext ? 8u : 3u;
    if (f->id > (ext ? 0x1FFFFFFFu : 0x7FFu)) return SLCAN_E_ARG;
    int dlc;
    if (fd) {
        dlc = slcan_fd_dlc(f->len);
        if (dlc < 0) return SLCAN_E_ARG;
    } else {
        if (f->len > 8u) return SLCAN_E_ARG;
        dlc = (int)f->len;
    }
    const size_t need = 1u + id_digits + 1u + 2u * (size_t)f->len + 1u;
    if (cap < need) return SLCAN_E_ARG;
    static const char k_cmd[] = "tdbTDB"; /* classic, FD, FD + BRS; then 29-bit ids */
    const unsigned kind = fd ? ((f->flags & SLCAN_FLAG_BRS) != 0u ? 2u : 1u) : 0u;
    const char cmd = k_cmd[(ext ? 3u : 0u) + kind];
    size_t p = 0u;
    line[p++] = cmd;
    for (unsigned i = 0u; i < id_digits; ++i) {
        line[p++] = k_hex[(f->id >> (4u * (id_digits - 1u - i))) & 0xFu];
    }
    line[p++] = k_hex[dlc];
    for (uint32_t i = 0u; i < f->len; ++i) {
        line[p++] = k_hex[f->data[i] >> 4];
        line[p++] = k_hex[f->data[i] & 0xFu];
    }
    line[p++] = '\r';
    return (int)p;
}

int slcan_decode(const char *line, size_t n, can_frame_t *f)
{
    if (n < 1u) return SLCAN_E_CMD;
    uint8_t flags;
    unsigned id_digits;
    switch (line[0]) {
    case 't': flags = 0u; id_digits = 3u; break;
    case 'T': flags = CAN_FLAG_EXT; id_digits = 8u; break;
    case 'd': flags = CAN_FLAG_FD; id_digits = 3u; break;
    case 'D': flags = CAN_FLAG_FD | CAN_FLAG_EXT; id_digits = 8u; break;
    case 'b': flags = CAN_FLAG_FD | SLCAN_FLAG_BRS; id_digits = 3u; break;
    case 'B': flags = CAN_FLAG_FD | SLCAN_FLAG_BRS | CAN_FLAG_EXT; id_digits = 8u; break;
    default: return SLCAN_E_CMD;
    }
    if (n > SLCAN_LINE_MAX) return SLCAN_E_LONG;
    if (n < 1u + id_digits + 1u) return SLCAN_E_LEN;
    uint32_t id = 0u;
    for (unsigned i = 0u; i < id_digits; ++i) {
        const int v = hexval(line[1u + i]);
        if (v < 0) return SLCAN_E_HEX;
        id = (id << 4) | (uint32_t)v;
    }
    if (id > ((flags & CAN_FLAG_EXT) != 0u ? 0x1FFFFFFFu : 0x7FFu)) return SLCAN_E_ID;
    const int dlc = hexval(line[1u + id_digits]);
    if (dlc < 0) return SLCAN_E_HEX;
    if ((flags & CAN_FLAG_FD) == 0u && dlc > 8) return SLCAN_E_LEN;
    const uint32_t len = k_fd_len[dlc];
    const size_t head = 1u + id_digits + 1u;
    if (n != head + 2u * (size_t)len) return SLCAN_E_LEN;
    for (size_t i = 0u; i < len; ++i) {
        const int hi = hexval(line[head + 2u * i]);
        const int lo = hexval(line[head + 2u * i + 1u]);
        if (hi < 0 || lo < 0) return SLCAN_E_HEX;
        f->data[i] = (uint8_t)((hi << 4) | lo);
    }
    f->id = id;
    f->len = (uint8_t)len;
    f->flags = flags;
    return SLCAN_OK;
}

void slcan_rx_init(slcan_rx_t *rx)
{
    rx->n = 0u;
    rx->overlong = 0u;
    rx->done = 0u;
}

int slcan_rx_feed(slcan_rx_t *rx, uint8_t c)
{
    if (rx->done != 0u) { /* the previous call returned a line: this byte starts the next */
        rx->n = 0u;
        rx->done = 0u;
    }
    if (c == '\r' || c == '\n') {
        if (rx->overlong != 0u) {
            rx->overlong = 0u;
            rx->n = 0u;
            return SLCAN_E_LONG;
        }
        if (rx->n == 0u) return 0;
        rx->done = 1u;
        return 1;
    }
    if (rx->overlong != 0u) return 0;
    if (rx->n >= SLCAN_LINE_MAX) { /* dropped up to its terminator */
        rx->overlong = 1u;
        rx->n = 0u;
        return 0;
    }
    rx->buf[rx->n++] = (char)c;
    return 0;
}

int slcan_rx_frame(slcan_rx_t *rx, uint8_t c, can_frame_t *f)
{
    const int r = slcan_rx_feed(rx, c);
    if (r <= 0) return r;
    const int d = slcan_decode(rx->buf, rx->n, f);
    return d == SLCAN_OK ? 1 : d;
}
