/* lockstep.c - the lockstep loops' request/answer bookkeeping (see lockstep.h). */
#include "lockstep.h"

void lockstep_count_mismatched(node_counters_t *c, bool answered_any, uint32_t prev_seq,
                               uint32_t seq, uint32_t expected)
{
    if (answered_any && (seq == prev_seq)) { c->duplicates += 1u; }
    else if (node_seq_lt(seq, expected)) { c->stale += 1u; }
    else { c->unexpected += 1u; }
}

bool lockstep_resend_due(int64_t *last_tx_us, int64_t now_us, int64_t resend_us,
                         node_counters_t *c)
{
    bool due = false;
    if ((now_us - *last_tx_us) >= resend_us) {
        *last_tx_us = now_us;
        c->resends += 1u;
        due = true;
    }
    return due;
}

int64_t lockstep_deadline_us(int64_t last_tx_us, int64_t resend_us, int64_t sent_us,
                             int64_t timeout_us)
{
    const int64_t a = last_tx_us + resend_us;
    const int64_t b = sent_us + timeout_us;
    return (a < b) ? a : b;
}
