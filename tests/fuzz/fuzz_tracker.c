/* fuzz_tracker.c - the tracker's configure/step/end_iteration fed arbitrary values.
 * Invariants: every status is a known code; a successful step returns a finite u; an error
 * returns the last finite u and leaves the state byte for byte unchanged. */
#include <math.h>
#include <stdlib.h>

#include "fuzz_input.h"
#include "mfac.h"

static mfac_t T, SNAP;


static int known_status(navctl_status_t s)
{
    return s == NAVCTL_OK || (s >= NAVCTL_E_NULL && s <= NAVCTL_E_MISMATCH) ||
           (s >= NAVCTL_E_P_LAW && s <= NAVCTL_E_P_K);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_t f = { data, size };
    mfac_config_t c;
    mfac_config_default(&c);
    const uint8_t mask = fz_u8(&f); /* which parameters to replace */
    c.law = (fz_u8(&f) & 1u) ? MFAC_LAW_EXPONENTIAL : MFAC_LAW_CONVENTIONAL;
    navctl_real_t *reals[] = { &c.eta, &c.rho, &c.lambda, &c.mu, &c.alpha, &c.beta, &c.phi1, &c.eps };
    for (int i = 0; i < 8; ++i) {
        if (mask & (1u << i)) *reals[i] = fz_double(&f);
    }
    c.K = 2u + (fz_u8(&f) % 30u);
    memset(&T, 0, sizeof T);
    navctl_status_t s = mfac_configure(&T, &c);
    check(known_status(s));
    check((s == NAVCTL_OK) == (mfac_validate(&c) == NAVCTL_OK));
    if (s != NAVCTL_OK) return 0;
    double last_u = 0.0;
    int ops = 0;
    while (!fz_empty(&f) && ops++ < 4000) {
        const uint8_t op = fz_u8(&f);
        memcpy(&SNAP, &T, sizeof T);
        if (op < 200) {
            double y = (op & 1u) ? fz_double(&f) : (double)(op % 17) / 16.0 - 0.5;
            double yd = fz_double(&f);
            double u = 12345.0;
            s = mfac_step(&T, y, yd, &u);
            check(known_status(s));
            if (s == NAVCTL_OK) {
                check(isfinite(u));
                last_u = u;
            } else {
                check(memcmp(&SNAP, &T, sizeof T) == 0);
                check(u == last_u);
            }
        } else if (op < 250) {
            s = mfac_end_iteration(&T, fz_double(&f));
            check(known_status(s));
            if (s != NAVCTL_OK) {
                check(memcmp(&SNAP, &T, sizeof T) == 0);
            } else {
                double mse, mx;
                check(mfac_last_metrics(&T, &mse, &mx) == NAVCTL_OK);
                check(!(mse < 0.0) && !(mx < 0.0));
            }
        } else {
            check(mfac_reset(&T) == NAVCTL_OK);
            last_u = 0.0;
        }
    }
    return 0;
}
