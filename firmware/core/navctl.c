/* navctl.c - status code names and texts, the MSE routine (no OS header, no heap; constant
 * tables only). */
#include "navctl.h"

#include <math.h>

/* Compact texts (the default on MCUs: a build for no hosted OS, or -DNAVCTL_COMPACT_STATUS): a
 * parameter error's text is only its rule, e.g. "must be finite and > 0": identical rules are
 * stored once, which saves about 1 kB of flash; the parameter's name stays available from
 * navctl_status_param(). -DNAVCTL_FULL_STATUS keeps the full texts on an MCU. */
#if !defined(NAVCTL_FULL_STATUS) && !defined(__linux__) && !defined(__unix__) && !defined(__APPLE__) && \
    !defined(_WIN32)
#ifndef NAVCTL_COMPACT_STATUS
#define NAVCTL_COMPACT_STATUS 1
#endif
#endif
#ifdef NAVCTL_COMPACT_STATUS
#define PTEXT(full, rule) (rule)
#else
#define PTEXT(full, rule) (full)
#endif

#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

/* The entry of table for code - base, or NULL when code is outside it. */
static const char *lookup(const char *const *table, size_t n, int base, navctl_status_t s)
{
    const int i = (int)s - base;
    if (i < 0 || (size_t)i >= n) { return NULL; }
    return table[i];
}

const char *navctl_status_param(navctl_status_t s)
{
    /* Indexed by code - NAVCTL_E_P_LAW and code - NAVCTL_E_P_METHOD (the enums are contiguous). */
    static const char *const tracker_param_names[] = {
        "law",
        "eta",
        "rho",
        "lambda",
        "mu",
        "alpha",
        "beta",
        "phi1",
        "eps",
        "K",
        "u_lim"
    };
    static const char *const planner_param_names[] = {
        "method",
        "dim",
        "kappa",
        "beta",
        "Po",
        "step",
        "J",
        "alpha",
        "d",
        "n",
        "lm_ratio",
        "lm_cos",
        "vt_side",
        "vt_turn_deg",
        "vt_timeout",
        "goal_tol",
        "turn_deg",
        "start",
        "goal"
    };
    const char *t = lookup(tracker_param_names, COUNT(tracker_param_names), (int)NAVCTL_E_P_LAW, s);
    if (t == NULL) {
        t = lookup(planner_param_names, COUNT(planner_param_names), (int)NAVCTL_E_P_METHOD, s);
    }
    return t;
}

const char *navctl_status_str(navctl_status_t s)
{
    /* Indexed by code - NAVCTL_OK, code - NAVCTL_E_P_LAW and code - NAVCTL_E_P_METHOD. */
    static const char *const runtime_texts[] = {
        "ok",
        "null pointer argument",
        "call not valid in the current state",
        "input is NaN or infinite",
        "result would be non-finite",
        "more items than the compile-time capacity",
        "input out of range",
        "buffer too small or malformed",
        "saved data is corrupt (magic, version, size or checksum)",
        "saved data was made with another configuration or real type"
    };
    static const char *const tracker_param_texts[] = {
        PTEXT("invalid parameter law (conventional|exponential)", "conventional|exponential"),
        PTEXT("invalid parameter eta (must be finite and > 0)", "must be finite and > 0"),
        PTEXT("invalid parameter rho (must be finite and > 0)", "must be finite and > 0"),
        PTEXT("invalid parameter lambda (must be finite and > 0)", "must be finite and > 0"),
        PTEXT("invalid parameter mu (must be finite and > 0)", "must be finite and > 0"),
        PTEXT("invalid parameter alpha (must be finite and >= 0)", "must be finite and >= 0"),
        PTEXT("invalid parameter beta (must be finite and >= 0)", "must be finite and >= 0"),
        PTEXT("invalid parameter phi1 (must be finite and non-zero)", "must be finite and non-zero"),
        PTEXT("invalid parameter eps (must be finite and >= 0)", "must be finite and >= 0"),
        PTEXT("invalid parameter K (2 <= K <= capacity)", "2 <= K <= capacity"),
        PTEXT("invalid parameter u_lim (must be finite and >= 0; 0 = no limit)", "must be finite and >= 0")
    };
    static const char *const planner_param_texts[] = {
        PTEXT("invalid parameter method (traditional|gnron|conv_vt|exp_vt)", "traditional|gnron|conv_vt|exp_vt"),
        PTEXT("invalid parameter dim (2 or 3)", "2 or 3"),
        PTEXT("invalid parameter kappa (must be finite and > 0)", "must be finite and > 0"),
        PTEXT("invalid parameter beta (must be finite and >= 0)", "must be finite and >= 0"),
        PTEXT("invalid parameter Po (must be finite and > 0)", "must be finite and > 0"),
        PTEXT("invalid parameter step (must be finite and > 0)", "must be finite and > 0"),
        PTEXT("invalid parameter J (must be >= 1)", "must be >= 1"),
        PTEXT("invalid parameter alpha (must be finite and > 0)", "must be finite and > 0"),
        PTEXT("invalid parameter d (must be finite and > 0)", "must be finite and > 0"),
        PTEXT("invalid parameter n (must be finite and >= 0)", "must be finite and >= 0"),
        PTEXT("invalid parameter lm_ratio (must be finite and > 0)", "must be finite and > 0"),
        PTEXT("invalid parameter lm_cos (must be in [-1, 1])", "must be in [-1, 1]"),
        PTEXT("invalid parameter vt_side (ccw|cw)", "ccw|cw"),
        PTEXT("invalid parameter vt_turn_deg (must be finite)", "must be finite"),
        PTEXT("invalid parameter vt_timeout (must be finite and > 0)", "must be finite and > 0"),
        PTEXT("invalid parameter goal_tol (must be finite and > 0)", "must be finite and > 0"),
        PTEXT("invalid parameter turn_deg (0 < turn_deg < 180)", "0 < turn_deg < 180"),
        PTEXT("invalid start (non-finite, on an obstacle point or inside a cylinder)", "non-finite, on an obstacle point or inside a cylinder"),
        PTEXT("invalid goal (non-finite, on an obstacle point or inside a cylinder)", "non-finite, on an obstacle point or inside a cylinder")
    };
    const char *t = lookup(runtime_texts, COUNT(runtime_texts), (int)NAVCTL_OK, s);
    if (t == NULL) {
        t = lookup(tracker_param_texts, COUNT(tracker_param_texts), (int)NAVCTL_E_P_LAW, s);
    }
    if (t == NULL) {
        t = lookup(planner_param_texts, COUNT(planner_param_texts), (int)NAVCTL_E_P_METHOD, s);
    }
    return (t != NULL) ? t : "unknown status";
}

navctl_status_t navctl_mse(const navctl_real_t *e, size_t n, navctl_real_t divisor,
                           navctl_real_t *mse, navctl_real_t *max_abs_e)
{
    if (e == NULL || mse == NULL || max_abs_e == NULL) { return NAVCTL_E_NULL; }
    if (n == 0u || !(divisor > NV_R(0.0))) { return NAVCTL_E_RANGE; }
    navctl_real_t sum = NV_R(0.0);
    navctl_real_t mx = NV_R(0.0);
    for (size_t i = 0u; i < n; ++i) {
        sum = sum + e[i] * e[i];
        const navctl_real_t a = NV_FABS(e[i]);
        if (a > mx) { mx = a; }
    }
    *mse = sum / divisor;
    *max_abs_e = mx;
    return NAVCTL_OK;
}
