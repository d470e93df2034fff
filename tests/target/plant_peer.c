/* plant_peer.c - the in-image plant of the tracker experiment (see plant_peer.h). */
#include "plant_peer.h"

#include "can_codec.h"
#include "transport.h"

void plant_peer_init(plant_peer_t *p, can_loopback_bus_t *bus, uint64_t config_hash)
{
    can_loopback_port(&p->can, &p->port, bus, 1u);
    p->plant.ak = PLANT_AK_PAPER;
    p->plant.ak_const = 0.0;
    p->plant.model = PLANT_MODEL_PAPER;
    p->config_hash = config_hash;
    p->K = 0u;
    p->n = 0u;
    p->k = 0u;
    p->y = 0.0;
    p->t_us = 0;
    p->have_reply = false;
    p->reply_seq = 0u;
    p->steps = 0u;
    p->iterations_ended = 0u;
    p->stopped = false;
    p->stop_code = -1;
    p->errors = 0u;
}

#ifdef NAVCTL_SELFTEST_CAN_CLASSIC
void plant_peer_classic(plant_peer_t *p)
{
    p->lower = p->can;
    can_seg_if_init(&p->seg, &p->lower, &p->can);
}
#endif

static void send_reply(plant_peer_t *p, uint32_t seq, const node_msg_t *m)
{
    if (!can_codec_encode(m, false, &p->reply)) { p->errors += 1u; return; }
    p->have_reply = true;
    p->reply_seq = seq;
    if (p->can.send(p->can.ctx, &p->reply) != 0) p->errors += 1u;
}

static void send_ack(plant_peer_t *p, const node_run_msg_t *r)
{
    node_msg_t m;
    m.kind = NODE_MSG_RUN;
    m.u.run = *r;
    m.u.run.kind = NODE_RUN_ACK;
    m.u.run.config_hash = p->config_hash;
    m.u.run.code = NODE_ACK_OK;
    m.u.run.t_us = p->t_us;
    send_reply(p, r->seq, &m);
}

static void send_state(plant_peer_t *p, uint32_t seq)
{
    node_msg_t m;
    m.kind = NODE_MSG_TRACK_STATE;
    m.u.state.seq = seq;
    m.u.state.t_us = p->t_us;
    m.u.state.iteration = p->n;
    m.u.state.k = p->k;
    m.u.state.y = (navctl_real_t)p->y;
    m.u.state.yd = (navctl_real_t)tracking_plant_yd_next(p->k);
    send_reply(p, seq, &m);
}

static void on_run(plant_peer_t *p, const node_run_msg_t *r)
{
    switch (r->kind) {
    case NODE_RUN_START:
        p->K = r->K;
        send_ack(p, r);
        break;
    case NODE_RUN_BEGIN_ITERATION:
        p->n = r->iteration;
        p->k = 1u;
        p->y = 0.0; /* y[1] = 0 every iteration */
        send_state(p, r->seq);
        break;
    case NODE_RUN_END_ITERATION:
        p->iterations_ended += 1u;
        send_ack(p, r);
        break;
    case NODE_RUN_STOP:
        p->stopped = true;
        p->stop_code = r->code;
        send_ack(p, r);
        break;
    default:
        p->errors += 1u;
        break;
    }
}

static void on_cmd(plant_peer_t *p, const node_track_cmd_t *c)
{
    if (c->status == NODE_CMD_OK && c->iteration == p->n && c->k == p->k && p->k <= p->K) {
        p->y = tracking_plant_step(&p->plant, p->k, p->y, (double)c->u);
        p->k += 1u;
        p->t_us += 1000;
        p->steps += 1u;
    } else if (c->status == NODE_CMD_OK) {
        p->errors += 1u; /* out of order: answer with the unchanged state */
    }
    send_state(p, c->seq);
}

void plant_peer_poll(void *ctx)
{
    plant_peer_t *p = ctx;
    can_frame_t f;
    while (p->can.receive(p->can.ctx, &f) > 0) {
        node_msg_t m;
        if (!can_codec_decode(&f, &m)) { p->errors += 1u; continue; }
        if (m.kind == NODE_MSG_STATUS) continue; /* the node's status reports: not requests */
        const uint32_t seq = m.kind == NODE_MSG_RUN ? m.u.run.seq : m.u.cmd.seq;
        if (p->have_reply && seq == p->reply_seq) { /* a re-sent request: answer again */
            if (p->can.send(p->can.ctx, &p->reply) != 0) p->errors += 1u;
            continue;
        }
        if (m.kind == NODE_MSG_RUN) on_run(p, &m.u.run);
        else if (m.kind == NODE_MSG_TRACK_CMD) on_cmd(p, &m.u.cmd);
        else p->errors += 1u;
    }
}
