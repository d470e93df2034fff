/*
 * mfacf.h - the MFAC family (SPEC section 6): PFDL (partial form, L = 1..8), FFDL (full form,
 * Ly = 0..4, Lu = 1..4) and MIMO CFDL (m = 1..4 inputs = outputs, Frobenius norm), each with
 * section 1's ILC feedforward, the conventional and exponential laws and an optional zero-phase
 * Q-filter on the stored feedforward. Caller-owned state, capacities fixed at compile time,
 * no heap, no globals, no I/O. Same module shape as mfac.h (section 1's compact form, which
 * stays the smaller module for images that need only it: pfdl L = 1, ffdl (0, 1) and mimo
 * m = 1 are section 1 bit for bit, SPEC 6.8).
 *
 * Use:  mfacf_config_default(&cfg, MFACF_FORM_PFDL); cfg.L = 3; mfacf_configure(&t, &cfg);
 *       per iteration: for k = 1..K: mfacf_step(&t, y_k, yd_k1, u_k);   (m values each)
 *                      then mfacf_end_iteration(&t, y_K1);
 * Any call that returns an error leaves the state unchanged (k does not advance) and, where
 * it has an output, writes the last finite u there (0 before the first).
 *
 * Objects: mfacf.c (configuration, ILC memory and Q-filter, metrics, learned state, actuator
 * limit, status texts), mfacf_siso.c (the pfdl/ffdl step), mfacf_mimo.c (the mimo step). An
 * image that never calls mfacf_* links none of them.
 */
#ifndef NAVCTL_MFACF_H
#define NAVCTL_MFACF_H

#include "mfac.h"

/* Iteration capacity (the largest K), fixed at compile time; section 1's by default. */
#ifndef MFACF_K_CAPACITY
#define MFACF_K_CAPACITY MFAC_K_CAPACITY
#endif

#define MFACF_L_MAX 8u   /* pfdl: L <= 8 */
#define MFACF_LY_MAX 4u  /* ffdl: Ly <= 4 */
#define MFACF_LU_MAX 4u  /* ffdl: Lu <= 4 */
#define MFACF_M_MAX 4u   /* mimo: m <= 4 */
#define MFACF_N_MAX 8u   /* entries of the SISO pseudo-gradient vector (L, or Ly + Lu) */
#define MFACF_PHI_MAX_ENTRIES 16u /* entries of phi or Phi (m*m) */
/* ILC memory per array: m*(K+2) values (k = 0..K+1 per channel) */
#define MFACF_MEM ((MFACF_K_CAPACITY + 2u) * MFACF_M_MAX)

typedef enum {
    MFACF_FORM_PFDL = 0, /* partial form, SISO: phi has L entries, phi_1 the control entry */
    MFACF_FORM_FFDL = 1, /* full form, SISO: Ly + Lu entries, phi_{Ly+1} the control entry */
    MFACF_FORM_MIMO = 2  /* compact form, m x m pseudo-Jacobian Phi */
} mfacf_form_t;

/* Family parameters (SPEC 6.7; defaults from mfacf_config_default). Section 1's parameters
 * keep their meaning, defaults and ranges. A structure field of another form must keep its
 * default (L = 1, Ly = 0, Lu = 1, m = 1), and a vector of another form must be absent (count
 * 0, phi_max_set false): anything else is rejected naming that parameter. */
typedef struct {
    mfacf_form_t form;
    mfac_law_t law;
    navctl_real_t eta;    /* estimator step, > 0 */
    navctl_real_t rho;    /* control step, > 0 (every rho_vec entry by default; mimo: all channels) */
    navctl_real_t lambda; /* control weight, > 0 */
    navctl_real_t mu;     /* estimator weight, > 0 */
    navctl_real_t alpha;  /* denominator factor, >= 0 */
    navctl_real_t beta;   /* ILC learning gain, >= 0 */
    navctl_real_t phi1;   /* control entry of the default phi_init / diagonal of the default Phi1, != 0 */
    navctl_real_t eps;    /* reset threshold, >= 0 */
    uint32_t K;           /* steps per iteration, 2 <= K <= MFACF_K_CAPACITY */
    navctl_real_t u_lim;  /* actuator limit |u_i[k]| <= u_lim on every channel, applied inside
                           * mfacf_step without windup (as mfacf_saturate); 0 = none (default) */
    uint32_t L;           /* pfdl: 1..8 */
    uint32_t Ly;          /* ffdl: 0..4 */
    uint32_t Lu;          /* ffdl: 1..4 */
    uint32_t m;           /* mimo: 1..4 channels */
    uint32_t rho_vec_n;   /* pfdl/ffdl: 0 (absent: every entry rho) or n = L or Ly + Lu */
    navctl_real_t rho_vec[MFACF_N_MAX];  /* finite, >= 0; the control entry > 0 */
    uint32_t phi_init_n;  /* pfdl/ffdl: 0 (absent: phi1 at the control entry, 0 elsewhere) or n */
    navctl_real_t phi_init[MFACF_N_MAX]; /* finite; the control entry != 0 */
    uint32_t Phi1_n;      /* mimo: 0 (absent: phi1 on the diagonal, 0 elsewhere) or m*m */
    navctl_real_t Phi1[MFACF_PHI_MAX_ENTRIES]; /* row-major; finite; every diagonal entry != 0 */
    bool phi_max_set;     /* mimo: upper bound on the diagonal of Phi given */
    navctl_real_t phi_max;/* finite and > eps when set */
    navctl_real_t q;      /* Q-filter weight, 0 <= q <= 0.25 (0: no filter, section 1 exactly) */
} mfacf_config_t;

/* Controller state: caller-owned; initialise only through mfacf_configure. ILC arrays hold
 * channel i of step k at [k*m + i]. */
typedef struct {
    mfacf_config_t cfg;
    uint32_t m;           /* channels (1 for pfdl and ffdl) */
    uint32_t np;          /* entries of phi: L, Ly + Lu, or m*m */
    uint32_t ly;          /* SISO structure (pfdl L is ly = 0, lu = L) */
    uint32_t lu;
    navctl_real_t rho_v[MFACF_N_MAX];             /* effective rho_vec (SISO) */
    navctl_real_t phi0[MFACF_PHI_MAX_ENTRIES];    /* effective phi_init or Phi1 */
    uint32_t n;           /* current iteration, 1-based */
    uint32_t k;           /* next step index, 1..K; K+1 = waiting for mfacf_end_iteration */
    navctl_real_t phi[MFACF_PHI_MAX_ENTRIES];     /* phi[k-1] / Phi[k-1] (after any reset) */
    navctl_real_t du_h[MFACF_N_MAX];  /* SISO: du(k-2), .., du(k-Lu) (du(k-1) = ub1 - ub2) */
    navctl_real_t dy_h[MFACF_LY_MAX]; /* SISO: dy(k-1), .., dy(k-Ly) (dy_h[0] also when Ly = 0) */
    navctl_real_t ub1[MFACF_M_MAX];   /* ub[k-1] per channel */
    navctl_real_t ub2[MFACF_M_MAX];   /* ub[k-2] */
    navctl_real_t y1[MFACF_M_MAX];    /* y[k-1] */
    navctl_real_t yd1[MFACF_M_MAX];   /* yd[k], the reference passed at the previous step */
    navctl_real_t u_last[MFACF_M_MAX];/* last finite u returned (0 before the first) */
    uint32_t resets;      /* steps with a reset in this iteration */
    uint32_t resets_last; /* ... in the last ended iteration */
    navctl_real_t uf[MFACF_MEM];      /* uf[k] of this iteration, k = 1..K */
    navctl_real_t e[MFACF_MEM];       /* e[k] of this iteration, k = 2..K+1 */
    navctl_real_t uf_prev[MFACF_MEM]; /* stored feedforward (Q-filtered when q > 0) */
    navctl_real_t e_prev[MFACF_MEM];  /* e of the previous iteration */
    bool configured;
} mfacf_t;

/* Fills cfg with SPEC 6.7's defaults for form (section 1's values, L = 1, Ly = 0, Lu = 1,
 * m = 1, vectors absent, phi_max absent, q = 0). */
void mfacf_config_default(mfacf_config_t *cfg, mfacf_form_t form);

/* Checks cfg against SPEC 6.7; NAVCTL_OK or the NAVCTL_E_P_* code of the first invalid
 * parameter (order: form, law, eta, rho, lambda, mu, alpha, beta, phi1, eps, K, L, Ly, Lu, m,
 * rho_vec, phi_init, Phi1, phi_max, q; u_lim with section 1's, after eps). */
navctl_status_t mfacf_validate(const mfacf_config_t *cfg);

/* Validates cfg and, if valid, (re)initialises t for iteration 1 with empty memory.
 * On error t is left unchanged. */
navctl_status_t mfacf_configure(mfacf_t *t, const mfacf_config_t *cfg);

/* Forgets the learned memory and restarts at iteration 1, k = 1 (keeps the configuration). */
navctl_status_t mfacf_reset(mfacf_t *t);

/* Channels of t's configuration: m for mimo, 1 otherwise (0 if not configured). */
uint32_t mfacf_channels(const mfacf_t *t);

/* One control step: y[k] and yd[k+1] (m values each) in, u[k] (m values) out; k = 1..K; limited
 * to cfg.u_lim when it is set, exactly as mfacf_saturate right after the step would.
 * Errors: NAVCTL_E_NULL, NAVCTL_E_STATE (not configured or k > K), NAVCTL_E_NONFINITE (an y or
 * yd), NAVCTL_E_NUMERIC (u, phi or e would be non-finite); then u = last finite u, state
 * unchanged. */
navctl_status_t mfacf_step(mfacf_t *t, const navctl_real_t *y, const navctl_real_t *yd_next,
                           navctl_real_t *u);

/* Ends the iteration with y[K+1] (m values): forms e[K+1], stores the feedforward (through the
 * Q-filter when q > 0) and e as the ILC memory, n += 1, k = 1. Valid only after K steps. */
navctl_status_t mfacf_end_iteration(mfacf_t *t, const navctl_real_t *y_last);

/* Tracking error of the last ended iteration (SPEC 6.10): mse = (sum over k = 2..K+1, within k
 * over the channels, of e^2) / (m*K) and max |e| over every k and channel. NAVCTL_E_STATE
 * before the first mfacf_end_iteration. */
navctl_status_t mfacf_last_metrics(const mfacf_t *t, navctl_real_t *mse, navctl_real_t *max_abs_e);

/* MSE of channel i (0-based) of the last ended iteration: (sum over k of e_i^2) / K.
 * NAVCTL_E_RANGE if i >= channels; NAVCTL_E_STATE before the first end of iteration. */
navctl_status_t mfacf_last_channel_mse(const mfacf_t *t, uint32_t i, navctl_real_t *mse);

/* MSE (as mfacf_last_channel_mse) and max |e| over k = 2..K+1 of channel i (0-based) of the last
 * ended iteration; for m = 1 the same bits as mfacf_last_metrics. Errors as
 * mfacf_last_channel_mse; the outputs are written only on success. */
navctl_status_t mfacf_last_channel_metrics(const mfacf_t *t, uint32_t i, navctl_real_t *mse,
                                           navctl_real_t *max_abs_e);

/* Steps with a reset of phi in the last ended iteration (a diagnostic, SPEC 6.11). */
uint32_t mfacf_last_resets(const mfacf_t *t);

/* Copies phi (np entries: L, Ly + Lu or m*m row-major), as the next step will use it (after
 * any reset), to out (cap entries); returns the entries written, 0 on error. */
uint32_t mfacf_phi(const mfacf_t *t, navctl_real_t *out, uint32_t cap);

/* Iterations completed so far (0 before the first mfacf_end_iteration). */
uint32_t mfacf_iterations_done(const mfacf_t *t);

/* Actuator limit without windup, called right after mfacf_step (per channel, as mfac_saturate;
 * the compatibility form of cfg.u_lim): a u_i outside [-u_lim, u_lim] is clamped, the stored feedforward uf_i[k] is
 * clamped to the limits and ub_i[k] = u_clamped - uf_i[k]; u receives the applied values.
 * u_lim > 0 and finite (NAVCTL_E_RANGE); NAVCTL_E_STATE when no step was taken in this
 * iteration; t unchanged on error. */
navctl_status_t mfacf_saturate(mfacf_t *t, navctl_real_t u_lim, navctl_real_t *u);

/* ---- learned state: the ILC memory with the form in the header ----
 * Format (little-endian, version 1): "NVMX", u16 version, u8 sizeof(real), u8 law, u8 form,
 * u8 L (pfdl) / Ly (ffdl) / m (mimo), u8 Lu (ffdl, else 0), u8 flags (bit 0: phi_max set),
 * u32 K, u32 iterations done; reals: eta rho lambda mu alpha beta phi1 eps q phi_max (0 when
 * absent), then rho_vec[n] and phi_init[n] (SISO, effective values) or Phi1[m*m] (mimo);
 * uf_prev[k*m + i] for k = 1..K, i = 0..m-1; e_prev likewise for k = 2..K+1; CRC-32 (IEEE) of
 * everything before it. */
#define MFACF_STATE_VERSION 1u

/* Bytes mfacf_save_state writes for t's configuration (0 if t is NULL or not configured). */
size_t mfacf_state_size(const mfacf_t *t);

/* Writes the learned state to buf (cap bytes), its length to *len. Valid at an iteration
 * boundary after at least one iteration (NAVCTL_E_STATE); NAVCTL_E_BUFFER if cap is short. */
navctl_status_t mfacf_save_state(const mfacf_t *t, uint8_t *buf, size_t cap, size_t *len);

/* Loads a learned state into a configured controller at an iteration boundary.
 * NAVCTL_E_CORRUPT (magic, version, length, checksum, non-finite values), NAVCTL_E_MISMATCH
 * (other real type, form, structure, law, K or parameters), NAVCTL_E_STATE (mid-iteration);
 * t unchanged on error. */
navctl_status_t mfacf_load_state(mfacf_t *t, const uint8_t *buf, size_t len);

/* Parameter name (SPEC spelling: "form", "L", "Ly", "Lu", "m", "rho_vec", "phi_init",
 * "Phi1", "phi_max", "q") of a family code, else navctl_status_param(s). */
const char *mfacf_status_param(navctl_status_t s);

/* Text of any status code: the family's parameter codes here, the others navctl_status_str. */
const char *mfacf_status_str(navctl_status_t s);

#endif /* NAVCTL_MFACF_H */
