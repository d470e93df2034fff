/*
 * check.h - comparison of an image's results with the host's. With the portable math option
 * (NAVCTL_PORTABLE_MATH) every real must be bit-identical; otherwise within a relative
 * tolerance of 1e-12 (double) or 1e-5 (float): |got - exp| <= tol * max(|got|, |exp|, floor).
 * Counts, statuses and step indices must always be equal. The floor is the scale of the
 * quantities a value is computed from: 1 for path coordinates and for the tracking error
 * max|e| (a difference of signals of size ~0.5, so its relative error is unbounded as e -> 0),
 * 2 max|e| for the MSE (an error d in e moves e*e by 2|e|d), 0 for path length, L and Q.
 */
#ifndef NAVCTL_TT_CHECK_H
#define NAVCTL_TT_CHECK_H

#include <stdbool.h>
#include <stdint.h>

typedef struct {
    uint32_t checked;     /* values compared */
    uint32_t identical;   /* of which bit-identical */
    uint32_t failed;      /* outside the rule */
    double worst_rel;     /* largest relative deviation seen */
} tt_tally_t;

/* The tolerance of this build (0 = bit-identical required). */
double tt_tolerance(void);

/* Compares a real; floor guards near-zero values (0 for none). Prints a line on failure
 * (the first few only) and returns true when within the rule. */
bool tt_check_real(tt_tally_t *t, const char *what, long index, double got, double expect,
                   double floor);

/* Compares an integer exactly; prints on failure. */
bool tt_check_int(tt_tally_t *t, const char *what, long index, long got, long expect);

/* Prints "what: checked N, identical M, failed F, worst relative deviation D". */
void tt_report(const char *what, const tt_tally_t *t);

#endif
