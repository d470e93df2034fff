/* can_slcan.c - can_if_t over SLCAN lines on a UART (see can_slcan.h). */
#include "can_slcan.h"

static int cs_init(void *ctx)
{
    can_slcan_t *s = ctx;
    slcan_rx_init(&s->rx);
    return 0;
}

static int cs_send(void *ctx, const can_frame_t *f)
{
    can_slcan_t *s = ctx;
    char line[SLCAN_LINE_MAX + 1u];
    const int n = slcan_encode(f, line, sizeof line);
    if (n < 0) {
        s->tx_errors += 1u;
        return CAN_E_ARG;
    }
    for (int i = 0; i < n; ++i) {
        if (s->uart->put(s->uart->ctx, (uint8_t)line[i]) != 0) {
            s->tx_errors += 1u;
            return CAN_E_IO;
        }
    }
    s->tx_lines += 1u;
    return 0;
}

static int cs_receive(void *ctx, can_frame_t *f)
{
    can_slcan_t *s = ctx;
    for (uint32_t i = 0u; i < s->max_bytes_per_poll; ++i) {
        uint8_t c;
        if (s->uart->get(s->uart->ctx, &c) <= 0) return 0;
        const int r = slcan_rx_frame(&s->rx, c, f);
        if (r == 1) {
            s->rx_lines += 1u;
            return 1;
        }
        if (r < 0) {
            s->rx_errors += 1u;
            if (r == SLCAN_E_LONG) s->rx_long += 1u;
        }
    }
    return 0;
}

void can_slcan_if(can_if_t *can, can_slcan_t *s, const bm_uart_t *uart)
{
    s->uart = uart;
    slcan_rx_init(&s->rx);
    s->tx_lines = 0u;
    s->rx_lines = 0u;
    s->rx_errors = 0u;
    s->rx_long = 0u;
    s->tx_errors = 0u;
    s->max_bytes_per_poll = 2u * (SLCAN_LINE_MAX + 1u);
    can->ctx = s;
    can->init = cs_init;
    can->send = cs_send;
    can->receive = cs_receive;
}
