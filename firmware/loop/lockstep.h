/*
 * lockstep.h - the request/answer bookkeeping the lockstep loops share (firmware/loop/node.c,
 * node_plan.c, node_nav.c): the classification of an answer with the wrong seq, the re-send
 * timer and the next deadline. Pure: no I/O, no heap, no globals.
 */
#ifndef NAVCTL_LOCKSTEP_H
#define NAVCTL_LOCKSTEP_H

#include <stdbool.h>
#include <stdint.h>

#include "node.h"

/* Counts an answer whose seq is not the expected one: a duplicate of the last accepted answer
 * (prev_seq, once answered_any), stale (before expected, node_seq_lt), else unexpected. */
void lockstep_count_mismatched(node_counters_t *c, bool answered_any, uint32_t prev_seq,
                               uint32_t seq, uint32_t expected);

/* True when the outstanding request is due for a re-send at now_us (resend_us after the last
 * transmission); then *last_tx_us = now_us and the re-send is counted in c. */
bool lockstep_resend_due(int64_t *last_tx_us, int64_t now_us, int64_t resend_us,
                         node_counters_t *c);

/* The deadline of a waiting loop: the next re-send or the time-out, whichever comes first. */
int64_t lockstep_deadline_us(int64_t last_tx_us, int64_t resend_us, int64_t sent_us,
                             int64_t timeout_us);

#endif
