/*
 * mfac.h - feedback-feedforward ILC-MFAC tracker (SPEC section 1), conventional and
 * exponential laws. SISO, fixed step, caller-owned state, no heap, no globals, no I/O.
 *
 * Use:  mfac_config_default(&cfg); cfg.law = ...; mfac_configure(&t, &cfg);
 *       per iteration: for k = 1..K: mfac_step(&t, y_k, yd_k1, &u_k);
 *                      then mfac_end_iteration(&t, y_K1);
 * Any call that returns an error leaves the state unchanged (k does not advance) and,
 * where it has an output, writes the last finite u there (0 before the first).
 */
#ifndef NAVCTL_MFAC_H
#define NAVCTL_MFAC_H

#include "navctl.h"

/* Iteration capacity (the largest K), fixed at compile time. */
#ifndef MFAC_K_CAPACITY
#define MFAC_K_CAPACITY 1024u
#endif

typedef enum {
    MFAC_LAW_CONVENTIONAL = 0, /* Dc = lambda + alpha*phi^2, De = mu + alpha*du^2 (2.1.5/2.1.6) */
    MFAC_LAW_EXPONENTIAL = 1   /* Dc = lambda + alpha*exp(-atan(pi|phi|)), De likewise (2.2.x) */
} mfac_law_t;

/* Tracker parameters (SPEC defaults in mfac_config_default). Dimensionless gains. */
typedef struct {
    mfac_law_t law;
    navctl_real_t eta;    /* estimator step, > 0 */
    navctl_real_t rho;    /* control step, > 0 */
    navctl_real_t lambda; /* control weight, > 0 */
    navctl_real_t mu;     /* estimator weight, > 0 */
    navctl_real_t alpha;  /* denominator factor, >= 0 */
    navctl_real_t beta;   /* ILC learning gain, >= 0 */
    navctl_real_t phi1;   /* initial / reset pseudo-gradient, finite, != 0 */
    navctl_real_t eps;    /* reset threshold, >= 0 */
    uint32_t K;           /* steps per iteration, 2 <= K <= MFAC_K_CAPACITY */
    navctl_real_t u_lim;  /* actuator limit |u[k]| <= u_lim, applied inside mfac_step without
                           * windup (as mfac_saturate); 0 = no limit (the default), else finite
                           * and > 0 */
} mfac_config_t;

/* Tracker state: caller-owned; initialise only through mfac_configure. */
typedef struct {
    mfac_config_t cfg;
    uint32_t n;          /* current iteration, 1-based */
    uint32_t k;          /* next step index, 1..K; K+1 = waiting for mfac_end_iteration */
    navctl_real_t phi;   /* phi[k-1] as used by the next step (after any reset) */
    navctl_real_t ub1;   /* ub[k-1] */
    navctl_real_t ub2;   /* ub[k-2] */
    navctl_real_t y1;    /* y[k-1] */
    navctl_real_t yd1;   /* yd[k], the reference passed at the previous step */
    navctl_real_t u_last;/* last finite u returned (0 before the first) */
    navctl_real_t uf[MFAC_K_CAPACITY + 2u];      /* uf[k] of this iteration, k = 1..K */
    navctl_real_t e[MFAC_K_CAPACITY + 2u];       /* e[k] of this iteration, k = 2..K+1 */
    navctl_real_t uf_prev[MFAC_K_CAPACITY + 2u]; /* uf of the previous iteration */
    navctl_real_t e_prev[MFAC_K_CAPACITY + 2u];  /* e of the previous iteration */
    bool configured;
    bool limited;        /* cfg.u_lim > 0: mfac_step applies the actuator limit */
} mfac_t;

/* Fills cfg with SPEC's defaults (conventional law, eta 1, rho 0.2, lambda 1, mu 2,
 * alpha 1, beta 0.4, phi1 0.4, eps 0.01, K 500) and no actuator limit (u_lim 0). */
void mfac_config_default(mfac_config_t *cfg);

/* Checks cfg against SPEC's ranges; returns NAVCTL_OK or the NAVCTL_E_P_* code of the
 * first invalid parameter (order: law, eta, rho, lambda, mu, alpha, beta, phi1, eps, K, u_lim). */
navctl_status_t mfac_validate(const mfac_config_t *cfg);

/* Validates cfg and, if valid, (re)initialises t for iteration 1 with empty memory.
 * On error t is left unchanged (and stays unusable if it never was configured). */
navctl_status_t mfac_configure(mfac_t *t, const mfac_config_t *cfg);

/* Forgets the learned memory and restarts at iteration 1, k = 1 (keeps the configuration). */
navctl_status_t mfac_reset(mfac_t *t);

/* One control step: given y[k] and yd[k+1], writes u[k] to *u (limited to cfg.u_lim when it is
 * set, exactly as mfac_saturate right after the step would). Valid for k = 1..K.
 * Errors: NAVCTL_E_NULL, NAVCTL_E_STATE (not configured or k > K), NAVCTL_E_NONFINITE
 * (y or yd), NAVCTL_E_NUMERIC (u would overflow); then *u = last finite u, state unchanged. */
navctl_status_t mfac_step(mfac_t *t, navctl_real_t y, navctl_real_t yd_next, navctl_real_t *u);

/* Ends the iteration with y[K+1]: forms e[K+1], moves uf/e to the ILC memory, n += 1, k = 1.
 * Valid only after K steps. The next iteration starts from y[1] = 0 (caller's plant). */
navctl_status_t mfac_end_iteration(mfac_t *t, navctl_real_t y_last);

/* Tracking error of the last ended iteration: mse = (sum k=2..K+1 of e[k]^2, in order)/K and
 * max |e|. NAVCTL_E_STATE before the first mfac_end_iteration. */
navctl_status_t mfac_last_metrics(const mfac_t *t, navctl_real_t *mse, navctl_real_t *max_abs_e);

/* navctl_mse (SPEC's one MSE routine) is declared in navctl.h, beside the status codes of the
 * navctl_ module; this header includes it. */

/* ---- learned state: the ILC memory, saved at an iteration boundary and loaded at a restart --
 * Format (little-endian, version 1): "NVMF", u16 version, u8 sizeof(real), u8 law, u32 K,
 * u32 iterations done, the 8 real parameters (eta rho lambda mu alpha beta phi1 eps),
 * uf_prev[1..K], e_prev[2..K+1], then a CRC-32 (IEEE) of everything before it. */
#define MFAC_STATE_VERSION 1u

/* Bytes mfac_save_state writes for t's configuration (0 if t is NULL or not configured). */
size_t mfac_state_size(const mfac_t *t);

/* Writes the learned state to buf (cap bytes) and its length to *len. Valid at an iteration
 * boundary (k = 1) after at least one iteration: NAVCTL_E_STATE otherwise; NAVCTL_E_BUFFER if
 * cap is too small. */
navctl_status_t mfac_save_state(const mfac_t *t, uint8_t *buf, size_t cap, size_t *len);

/* Loads a learned state into a configured tracker at an iteration boundary: the next
 * iteration continues as if the saved run had gone on. NAVCTL_E_CORRUPT (magic, version,
 * length, checksum, non-finite values), NAVCTL_E_MISMATCH (other real type, law, K or
 * parameters than t's configuration), NAVCTL_E_STATE (mid-iteration); t unchanged on error. */
navctl_status_t mfac_load_state(mfac_t *t, const uint8_t *buf, size_t len);

/* Actuator limit without windup, called right after mfac_step (the compatibility form of
 * cfg.u_lim, which applies the same limit inside the step): if u[k] = uf[k] + ub[k] is outside
 * [-u_lim, u_lim], clamps it, clamps the stored feedforward uf[k] to the limits (the ILC memory
 * never learns beyond them) and back-calculates ub[k] = u_clamped - uf[k] (the feedback state
 * holds what was applied), then writes the applied u to *u. u_lim > 0 and finite; NAVCTL_E_STATE
 * when no step was taken in this iteration; t unchanged on error. Never called: no effect. */
navctl_status_t mfac_saturate(mfac_t *t, navctl_real_t u_lim, navctl_real_t *u);

/* Iterations completed so far (0 before the first mfac_end_iteration). */
uint32_t mfac_iterations_done(const mfac_t *t);

#endif /* NAVCTL_MFAC_H */
