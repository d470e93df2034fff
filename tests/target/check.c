/* check.c - result comparison of the target images (see check.h). */
#include "check.h"

#include <math.h>
#include <string.h>

#include "bm_io.h"

#ifdef NAVCTL_REAL_FLOAT
#define TT_TOL 1e-5
#else
#define TT_TOL 1e-12
#endif

static uint32_t g_printed;

double tt_tolerance(void)
{
#ifdef NAVCTL_PORTABLE_MATH
    return 0.0;
#else
    return TT_TOL;
#endif
}

static void fail_line(const char *what, long index)
{
    bm_puts("  MISMATCH ");
    bm_puts(what);
    bm_puts("[");
    bm_puti(index);
    bm_puts("]: ");
}

bool tt_check_real(tt_tally_t *t, const char *what, long index, double got, double expect,
                   double floor)
{
    t->checked += 1u;
    uint64_t a, b;
    memcpy(&a, &got, sizeof a);
    memcpy(&b, &expect, sizeof b);
    if (a == b || (isnan(got) && isnan(expect))) {
        t->identical += 1u;
        return true;
    }
    double scale = fabs(got) > fabs(expect) ? fabs(got) : fabs(expect);
    if (scale < floor) scale = floor;
    const double dev = fabs(got - expect);
    const double rel = scale > 0.0 ? dev / scale : dev;
    if (rel > t->worst_rel || rel != rel) t->worst_rel = rel;
    const double tol = tt_tolerance();
    const bool ok = isfinite(got) && isfinite(expect) && tol > 0.0 && dev <= tol * scale;
    if (!ok) {
        t->failed += 1u;
        if (g_printed++ < 12u) {
            fail_line(what, index);
            bm_puts("got ");
            bm_putbits(got);
            bm_puts(" (");
            bm_putd(got);
            bm_puts(") expected ");
            bm_putbits(expect);
            bm_puts(" (");
            bm_putd(expect);
            bm_puts(")\n");
        }
    }
    return ok;
}

bool tt_check_int(tt_tally_t *t, const char *what, long index, long got, long expect)
{
    t->checked += 1u;
    if (got == expect) {
        t->identical += 1u;
        return true;
    }
    t->failed += 1u;
    if (g_printed++ < 12u) {
        fail_line(what, index);
        bm_puts("got ");
        bm_puti(got);
        bm_puts(" expected ");
        bm_puti(expect);
        bm_puts("\n");
    }
    return false;
}

void tt_report(const char *what, const tt_tally_t *t)
{
    bm_puts(t->failed == 0u ? "ok   " : "FAIL ");
    bm_puts(what);
    bm_puts(": ");
    bm_putu(t->checked);
    bm_puts(" values, ");
    bm_putu(t->identical);
    bm_puts(" bit-identical, ");
    bm_putu(t->failed);
    bm_puts(" outside the rule; worst relative deviation ");
    bm_putd(t->worst_rel);
    bm_puts("\n");
}
