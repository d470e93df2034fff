/* navctl.c - status code names (no OS header, no heap). */
#include "navctl.h"

const char *navctl_status_param(navctl_status_t s)
{
    switch (s) {
    case NAVCTL_E_P_LAW: return "law";
    case NAVCTL_E_P_ETA: return "eta";
    case NAVCTL_E_P_RHO: return "rho";
    case NAVCTL_E_P_LAMBDA: return "lambda";
    case NAVCTL_E_P_MU: return "mu";
    case NAVCTL_E_P_ALPHA: return "alpha";
    case NAVCTL_E_P_BETA: return "beta";
    case NAVCTL_E_P_PHI1: return "phi1";
    case NAVCTL_E_P_EPS: return "eps";
    case NAVCTL_E_P_K: return "K";
    case NAVCTL_E_P_METHOD: return "method";
    case NAVCTL_E_P_DIM: return "dim";
    case NAVCTL_E_P_KAPPA: return "kappa";
    case NAVCTL_E_P_APF_BETA: return "beta";
    case NAVCTL_E_P_PO: return "Po";
    case NAVCTL_E_P_STEP: return "step";
    case NAVCTL_E_P_J: return "J";
    case NAVCTL_E_P_APF_ALPHA: return "alpha";
    case NAVCTL_E_P_D: return "d";
    case NAVCTL_E_P_N: return "n";
    case NAVCTL_E_P_LM_RATIO: return "lm_ratio";
    case NAVCTL_E_P_LM_COS: return "lm_cos";
    case NAVCTL_E_P_VT_SIDE: return "vt_side";
    case NAVCTL_E_P_VT_TURN_DEG: return "vt_turn_deg";
    case NAVCTL_E_P_VT_TIMEOUT: return "vt_timeout";
    case NAVCTL_E_P_GOAL_TOL: return "goal_tol";
    case NAVCTL_E_P_TURN_DEG: return "turn_deg";
    case NAVCTL_E_P_START: return "start";
    case NAVCTL_E_P_GOAL: return "goal";
    default: return NULL;
    }
}

const char *navctl_status_str(navctl_status_t s)
{
    switch (s) {
    case NAVCTL_OK: return "ok";
    case NAVCTL_E_NULL: return "null pointer argument";
    case NAVCTL_E_STATE: return "call not valid in the current state";
    case NAVCTL_E_NONFINITE: return "input is NaN or infinite";
    case NAVCTL_E_NUMERIC: return "result would be non-finite";
    case NAVCTL_E_CAPACITY: return "more items than the compile-time capacity";
    case NAVCTL_E_RANGE: return "input out of range";
    case NAVCTL_E_BUFFER: return "buffer too small or malformed";
    case NAVCTL_E_CORRUPT: return "saved data is corrupt (magic, version, size or checksum)";
    case NAVCTL_E_MISMATCH: return "saved data was made with another configuration or real type";
    case NAVCTL_E_P_LAW: return "invalid parameter law (conventional|exponential)";
    case NAVCTL_E_P_ETA: return "invalid parameter eta (must be finite and > 0)";
    case NAVCTL_E_P_RHO: return "invalid parameter rho (must be finite and > 0)";
    case NAVCTL_E_P_LAMBDA: return "invalid parameter lambda (must be finite and > 0)";
    case NAVCTL_E_P_MU: return "invalid parameter mu (must be finite and > 0)";
    case NAVCTL_E_P_ALPHA: return "invalid parameter alpha (must be finite and >= 0)";
    case NAVCTL_E_P_BETA: return "invalid parameter beta (must be finite and >= 0)";
    case NAVCTL_E_P_PHI1: return "invalid parameter phi1 (must be finite and non-zero)";
    case NAVCTL_E_P_EPS: return "invalid parameter eps (must be finite and >= 0)";
    case NAVCTL_E_P_K: return "invalid parameter K (2 <= K <= capacity)";
    case NAVCTL_E_P_METHOD: return "invalid parameter method (traditional|gnron|conv_vt|exp_vt)";
    case NAVCTL_E_P_DIM: return "invalid parameter dim (2 or 3)";
    case NAVCTL_E_P_KAPPA: return "invalid parameter kappa (must be finite and > 0)";
    case NAVCTL_E_P_APF_BETA: return "invalid parameter beta (must be finite and >= 0)";
    case NAVCTL_E_P_PO: return "invalid parameter Po (must be finite and > 0)";
    case NAVCTL_E_P_STEP: return "invalid parameter step (must be finite and > 0)";
    case NAVCTL_E_P_J: return "invalid parameter J (must be >= 1)";
    case NAVCTL_E_P_APF_ALPHA: return "invalid parameter alpha (must be finite and > 0)";
    case NAVCTL_E_P_D: return "invalid parameter d (must be finite and > 0)";
    case NAVCTL_E_P_N: return "invalid parameter n (must be finite and >= 0)";
    case NAVCTL_E_P_LM_RATIO: return "invalid parameter lm_ratio (must be finite and > 0)";
    case NAVCTL_E_P_LM_COS: return "invalid parameter lm_cos (must be in [-1, 1])";
    case NAVCTL_E_P_VT_SIDE: return "invalid parameter vt_side (ccw|cw)";
    case NAVCTL_E_P_VT_TURN_DEG: return "invalid parameter vt_turn_deg (must be finite)";
    case NAVCTL_E_P_VT_TIMEOUT: return "invalid parameter vt_timeout (must be finite and > 0)";
    case NAVCTL_E_P_GOAL_TOL: return "invalid parameter goal_tol (must be finite and > 0)";
    case NAVCTL_E_P_TURN_DEG: return "invalid parameter turn_deg (0 < turn_deg < 180)";
    case NAVCTL_E_P_START: return "invalid start (non-finite, on an obstacle point or inside a cylinder)";
    case NAVCTL_E_P_GOAL: return "invalid goal (non-finite, on an obstacle point or inside a cylinder)";
    default: return "unknown status";
    }
}
