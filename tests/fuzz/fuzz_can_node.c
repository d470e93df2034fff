/* fuzz_can_node.c - CAN FD frames (any ID, length, bytes) through the frame decoder into the
 * node's lockstep state machine, mixed with well-formed plant answers whose values the fuzzer
 * picks (NaN, Inf, huge) and with time jumps. Invariants: the decoder never accepts a frame
 * whose CRC or length is wrong, and a decoded plant frame re-encodes to the same bytes; the node
 * emits at most NODE_MAX_OUT messages, every tracker command is finite, the node's phase stays
 * valid, its exit code is one of the documented ones, and time-outs end a silent run. */
#include <math.h>

#include "can_frames.h"
#include "fuzz_input.h"
#include "node.h"

static node_t N;

static void answer(const node_msg_t *req, fz_t *f, node_msg_t *ans)
{
    memset(ans, 0, sizeof *ans);
    if (req->kind == NODE_MSG_RUN) {
        ans->kind = NODE_MSG_RUN;
        ans->u.run.seq = req->u.run.seq;
        ans->u.run.kind = NODE_RUN_ACK;
        ans->u.run.config_hash = (fz_u8(f) == 7u) ? 12345u : req->u.run.config_hash;
        ans->u.run.iteration = req->u.run.iteration;
        ans->u.run.K = req->u.run.K;
        return;
    }
    ans->kind = NODE_MSG_TRACK_STATE;
    ans->u.state.seq = req->kind == NODE_MSG_TRACK_CMD ? req->u.cmd.seq : 0u;
    ans->u.state.iteration = N.iteration;
    ans->u.state.k = N.k;
    ans->u.state.y = fz_double(f) / 64.0;
    ans->u.state.yd = 0.5;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_t f = { data, size };
    node_config_t cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.mode = NODE_MODE_TRACK;
    mfac_config_default(&cfg.tracker);
    cfg.tracker.K = 3u + (fz_u8(&f) % 8u);
    cfg.iterations = 1u + (fz_u8(&f) % 3u);
    cfg.diverge_limit = 1e6;
    cfg.config_hash = 0xABCDu;
    cfg.seq0 = (uint32_t)fz_u8(&f) << 24 | 0xFFFFF0u;  /* near wrap-around sometimes */
    cfg.resend_us = 1000;
    cfg.timeout_us = 20000;
    if (node_configure(&N, &cfg) != NAVCTL_OK) return 0;
    int64_t now = 0;
    node_output_t out;
    node_msg_t begin;
    memset(&begin, 0, sizeof begin);
    begin.kind = NODE_MSG_BEGIN;
    node_step(&N, &begin, now, &out);
    node_msg_t last_req = out.n_msgs ? out.msgs[0] : begin;
    for (int ops = 0; ops < 2000 && !node_is_done(&N); ++ops) {
        const uint8_t op = fz_u8(&f);
        node_msg_t in;
        memset(&in, 0, sizeof in);
        if (fz_empty(&f)) {
            now += 5000; /* the input ran out: silence, the node must time out */
            in.kind = NODE_MSG_NONE;
        } else if (op < 96u) {       /* a raw frame */
            uint8_t buf[64];
            const uint32_t id = 0x0F0u + fz_u8(&f) % 0x40u;
            const size_t len = (fz_u8(&f) & 1u) ? 64u : (size_t)(fz_u8(&f) % 65u);
            for (size_t i = 0; i < len; ++i) buf[i] = fz_u8(&f);
            const can_frames_status_t st = can_frames_decode(id, buf, len, &in);
            check(st <= CAN_FRAMES_OK && st >= CAN_FRAMES_E_KIND);
            if (st == CAN_FRAMES_OK) {
                check(len == 64u && can_crc16_ccitt_false(buf, 62u) == (uint16_t)(buf[62] | buf[63] << 8));
                if (in.kind == NODE_MSG_TRACK_STATE || (in.kind == NODE_MSG_RUN && (id & 1u))) {
                    uint32_t id2 = 0u;
                    uint8_t buf2[64];
                    check(can_frames_encode(CAN_ROLE_PLANT, &in, &id2, buf2) == CAN_FRAMES_OK);
                    check(id2 == id && memcmp(buf, buf2, 64u) == 0);
                }
            } else {
                check(in.kind == NODE_MSG_MALFORMED || in.kind == NODE_MSG_NONE);
            }
        } else if (op < 224u) {      /* the plant's answer, through the codec */
            node_msg_t ans;
            answer(&last_req, &f, &ans);
            uint8_t buf[64];
            uint32_t id = 0u;
            if (can_frames_encode(CAN_ROLE_PLANT, &ans, &id, buf) != CAN_FRAMES_OK) continue;
            check(can_frames_decode(id, buf, 64u, &in) == CAN_FRAMES_OK);
        } else {                     /* time passes */
            now += (int64_t)fz_u8(&f) * 200;
            in.kind = NODE_MSG_NONE;
        }
        node_step(&N, &in, now, &out);
        check(out.n_msgs <= NODE_MAX_OUT);
        for (uint32_t i = 0; i < out.n_msgs; ++i) {
            if (out.msgs[i].kind == NODE_MSG_TRACK_CMD) check(isfinite(out.msgs[i].u.cmd.u));
        }
        if (out.n_msgs) last_req = out.msgs[0];
        check(N.s.phase <= NODE_DONE);
    }
    /* a run left to itself ends: answer nothing and let time pass */
    for (int i = 0; i < 64 && !node_is_done(&N); ++i) {
        node_msg_t none;
        memset(&none, 0, sizeof none);
        now += 10000;
        node_step(&N, &none, now, &out);
    }
    check(node_is_done(&N));
    const int ec = node_exit_code(&N);
    check(ec == NODE_EXIT_DONE || ec == NODE_EXIT_DIVERGED || ec == NODE_EXIT_PLANT_LOST ||
          ec == NODE_EXIT_MISMATCH);
    return 0;
}
