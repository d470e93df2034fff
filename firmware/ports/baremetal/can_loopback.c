/* can_loopback.c - the two-port in-memory CAN bus of can_loopback.h. */
#include "can_loopback.h"

#include <string.h>

uint8_t can_fd_len(uint32_t n)
{
    static const uint8_t fd[] = { 12u, 16u, 20u, 24u, 32u, 48u, 64u };
    if (n <= 8u) return (uint8_t)n;
    for (unsigned i = 0u; i < sizeof fd; ++i) {
        if (n <= fd[i]) return fd[i];
    }
    return 0xFFu;
}

void can_loopback_bus_init(can_loopback_bus_t *bus)
{
    memset(bus, 0, sizeof *bus);
}

static int lb_init(void *ctx)
{
    return ctx != NULL ? 0 : CAN_E_ARG;
}

static int lb_send(void *ctx, const can_frame_t *f)
{
    can_loopback_port_t *p = ctx;
    if (f == NULL || can_fd_len(f->len) != f->len) return CAN_E_ARG;
    if (f->len > 8u && (f->flags & CAN_FLAG_FD) == 0u) return CAN_E_ARG;
    can_ring_t *r = &p->bus->ring[1u - p->side];
    if (r->head - r->tail >= CAN_LOOPBACK_DEPTH) {
        p->bus->full[p->side] += 1u;
        return CAN_E_FULL;
    }
    r->q[r->head % CAN_LOOPBACK_DEPTH] = *f;
    r->head += 1u;
    p->bus->sent[p->side] += 1u;
    return 0;
}

static int lb_receive(void *ctx, can_frame_t *f)
{
    can_loopback_port_t *p = ctx;
    can_ring_t *r = &p->bus->ring[p->side];
    if (r->head == r->tail) return 0;
    *f = r->q[r->tail % CAN_LOOPBACK_DEPTH];
    r->tail += 1u;
    return 1;
}

void can_loopback_port(can_if_t *iface, can_loopback_port_t *port, can_loopback_bus_t *bus,
                       unsigned side)
{
    port->bus = bus;
    port->side = side & 1u;
    iface->ctx = port;
    iface->init = lb_init;
    iface->send = lb_send;
    iface->receive = lb_receive;
}
