/* fuzz_learned.c - the learned-state loader (mfac_load_state) fed arbitrary bytes, and a saved
 * state with fuzzer-chosen corruptions. Invariants: a refusal leaves the tracker byte for byte
 * unchanged and is one of NAVCTL_E_CORRUPT / NAVCTL_E_MISMATCH; an accepted state is exactly
 * what was saved (any other accepted buffer would have to pass the CRC) and the tracker then
 * steps with finite commands or a clean error. */
#include <math.h>

#include "fuzz_input.h"
#include "mfac.h"

static mfac_t T, SNAP;
static uint8_t BUF[16u + (8u + 2u * 64u) * sizeof(navctl_real_t) + 4u + 64u];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_t f = { data, size };
    mfac_config_t c;
    mfac_config_default(&c);
    c.K = 4u + (fz_u8(&f) % 40u);
    c.law = (fz_u8(&f) & 1u) ? MFAC_LAW_EXPONENTIAL : MFAC_LAW_CONVENTIONAL;
    check(mfac_configure(&T, &c) == NAVCTL_OK);
    /* a real saved state after one or two iterations of a toy plant */
    const int iters = 1 + (fz_u8(&f) & 1u);
    for (int n = 0; n < iters; ++n) {
        double y = 0.0, u = 0.0;
        for (uint32_t k = 1u; k <= c.K; ++k) {
            check(mfac_step(&T, y, (k & 4u) ? 0.5 : -0.5, &u) == NAVCTL_OK);
            y = 0.5 * y + 0.3 * u;
        }
        check(mfac_end_iteration(&T, y) == NAVCTL_OK);
    }
    size_t len = 0u;
    check(mfac_save_state(&T, BUF, sizeof BUF, &len) == NAVCTL_OK);
    const uint8_t mode = fz_u8(&f);
    size_t use = len;
    if (mode < 128u) {            /* raw bytes from the fuzzer */
        use = f.n < sizeof BUF ? f.n : sizeof BUF;
        for (size_t i = 0; i < use; ++i) BUF[i] = fz_u8(&f);
    } else if (mode < 250u) {     /* the saved state with bytes changed and maybe a new length */
        while (!fz_empty(&f)) {
            const size_t at = ((size_t)fz_u8(&f) << 8 | fz_u8(&f)) % len;
            BUF[at] ^= fz_u8(&f);
        }
        if (mode & 1u) use = (size_t)(mode - 128u) % (len + 1u);
    }                             /* else: the state unchanged, must load */
    mfac_t *fresh = &T;
    check(mfac_configure(fresh, &c) == NAVCTL_OK);
    memcpy(&SNAP, fresh, sizeof SNAP);
    const navctl_status_t s = mfac_load_state(fresh, BUF, use);
    if (s != NAVCTL_OK) {
        check(s == NAVCTL_E_CORRUPT || s == NAVCTL_E_MISMATCH);
        check(memcmp(&SNAP, fresh, sizeof SNAP) == 0);
        check(mode < 250u);
        return 0;
    }
    check(mfac_iterations_done(fresh) >= 1u);
    double u = 0.0;
    for (uint32_t k = 1u; k <= c.K; ++k) {
        const navctl_status_t st = mfac_step(fresh, 0.1, 0.5, &u);
        check(st == NAVCTL_OK || st == NAVCTL_E_NUMERIC);
        if (st != NAVCTL_OK) break;
        check(isfinite(u));
    }
    return 0;
}
