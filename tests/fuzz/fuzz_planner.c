/* fuzz_planner.c - the planner's configure/set_task/step fed arbitrary values and source lists.
 * Invariants: known status codes; a successful step gives a known run status and a finite next
 * position; a move never exceeds the step length by more than rounding; an error leaves the
 * state byte for byte unchanged. */
#include <math.h>
#include <stdlib.h>

#include "apf.h"
#include "fuzz_input.h"

static apf_t P, SNAP;
static navctl_real_t SRC[APF_SOURCE_CAPACITY + 8][3];


static int known_status(navctl_status_t s)
{
    return s == NAVCTL_OK || (s >= NAVCTL_E_NULL && s <= NAVCTL_E_MISMATCH) ||
           (s >= NAVCTL_E_P_METHOD && s <= NAVCTL_E_P_GOAL);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_t f = { data, size };
    apf_config_t c;
    apf_config_default(&c);
    const uint8_t b0 = fz_u8(&f);
    c.method = (apf_method_t)(b0 & 3u);
    c.dim = (b0 & 4u) ? 3 : 2;
    c.vt_side = (b0 & 8u) ? APF_SIDE_CW : APF_SIDE_CCW;
    const uint16_t mask = (uint16_t)((fz_u8(&f) << 8) | fz_u8(&f));
    navctl_real_t *reals[] = { &c.kappa, &c.beta, &c.Po, &c.step, &c.alpha, &c.d, &c.n,
                               &c.lm_ratio, &c.lm_cos, &c.vt_turn_deg, &c.vt_timeout,
                               &c.goal_tol, &c.turn_deg };
    for (int i = 0; i < 13; ++i) {
        if (mask & (1u << i)) *reals[i] = fz_double(&f);
    }
    c.J = 1 + (long)(fz_u8(&f) % 64u);
    if (mask & 0x8000u) c.method = (apf_method_t)fz_u8(&f);
    memset(&P, 0, sizeof P);
    navctl_status_t s = apf_configure(&P, &c);
    check(known_status(s));
    if (s != NAVCTL_OK) return 0;
    navctl_real_t start[3] = { fz_double(&f), fz_double(&f), fz_double(&f) };
    navctl_real_t goal[3] = { fz_double(&f), fz_double(&f), fz_double(&f) };
    s = apf_set_task(&P, start, goal);
    check(known_status(s));
    if (s != NAVCTL_OK) return 0;
    navctl_real_t X[3] = { start[0], start[1], start[2] };
    const navctl_real_t step = P.cfg.step;
    for (int it = 0; it < 80 && !fz_empty(&f); ++it) {
        const uint8_t op = fz_u8(&f);
        size_t n = op % 8u;
        if (op >= 250) n = APF_SOURCE_CAPACITY + (op - 250u); /* capacity edge and overflow */
        for (size_t i = 0; i < n; ++i) {
            if (i < 8 || n > APF_SOURCE_CAPACITY - 1) {
                SRC[i][0] = X[0] + fz_double(&f) / 16.0;
                SRC[i][1] = X[1] + fz_double(&f) / 16.0;
                SRC[i][2] = X[2];
            }
        }
        memcpy(&SNAP, &P, sizeof P);
        apf_step_out_t out;
        s = apf_step(&P, X, (const navctl_real_t (*)[3])SRC, n, &out);
        check(known_status(s));
        if (n > APF_SOURCE_CAPACITY) check(s == NAVCTL_E_CAPACITY);
        if (s != NAVCTL_OK) {
            check(memcmp(&SNAP, &P, sizeof P) == 0);
            if (s == NAVCTL_E_STATE) break;
            continue;
        }
        check(out.status == APF_MOVING || out.status == APF_REACHED || out.status == APF_STUCK ||
              out.status == APF_MAX_STEPS);
        for (int i = 0; i < 3; ++i) check(isfinite(out.next[i]));
        if (out.status != APF_MOVING) break;
        /* the move has length step, up to the rounding of the coordinates' magnitude; the
         * length is taken on components scaled by the largest one, so that squaring a tiny
         * move (a step of 1e-162) does not underflow into subnormals and misjudge it */
        double big = 0.0, d2 = 0.0, mag = 0.0;
        for (int i = 0; i < c.dim; ++i) {
            big = fmax(big, fabs(out.next[i] - X[i]));
            mag = fmax(mag, fmax(fabs(X[i]), fabs(out.next[i])));
        }
        for (int i = 0; i < c.dim && big > 0.0; ++i) {
            const double r = (out.next[i] - X[i]) / big;
            d2 += r * r;
        }
        const double len = big * sqrt(d2);
        check(!(len > step * (1.0 + 1e-9) + mag * 1e-15) || !isfinite(len));
        for (int i = 0; i < 3; ++i) X[i] = out.next[i];
    }
    return 0;
}
