/*
 * apf.h - artificial-potential-field planner with virtual targets (SPEC section 2):
 * methods traditional (3.1.3 + 3.1.5), gnron (3.2.1 + 3.2.3), conv_vt and exp_vt (gnron
 * forces + local-minimum test 3.3.2 + virtual target 3.3.3 / 3.3.6). 2D and 3D.
 * Caller-owned state, no heap, no globals, no I/O; work per step is O(number of sources).
 *
 * Units: positions, Po, step, d, goal_tol in the scenario's length unit (metres in the
 * paper's 3D case, grid units in 2D); kappa, beta are gains in force units per length unit
 * (the planner only uses the direction of the force); angles in degrees.
 *
 * Use:  apf_config_default(&c); c.method = ...; c.kappa = ...;
 *       apf_configure(&p, &c); apf_set_task(&p, start, goal);
 *       X = start; loop { sense sources at X (SPEC order); apf_step(&p, X, src, n, &out);
 *                         if (out.status != APF_MOVING) break; X = out.next; }
 * One apf_step call is one pass of SPEC's plan loop (j = 1..J), plus a final call after the
 * J-th move that reports reached or max_steps (SPEC's "after the loop" check).
 * Any call that returns an error leaves the state unchanged.
 */
#ifndef NAVCTL_APF_H
#define NAVCTL_APF_H

#include "navctl.h"

/* Largest number of sources one apf_step accepts (compile-time); more is NAVCTL_E_CAPACITY. */
#ifndef APF_SOURCE_CAPACITY
#define APF_SOURCE_CAPACITY 256u
#endif

/* Largest J accepted by apf_configure (keeps every step counter in a long). */
#define APF_J_MAX 2147483647L

/* Guards of SPEC sections 2 and 5, per real type. */
#ifdef NAVCTL_REAL_FLOAT
#define APF_LIFETIME_GUARD NV_R(1e-4)  /* subtracted before ceil() of the VT lifetime */
#define APF_RHO_MIN NV_R(1e-6)         /* rho clamp after the rho <= Po test */
#define APF_DIR_EPS NV_R(1e-6)         /* |h| threshold of the 3D escape direction */
#else
#define APF_LIFETIME_GUARD 1e-9
#define APF_RHO_MIN 1e-12
#define APF_DIR_EPS 1e-12
#endif

/* Below this |F| the sum of squares in the force norm is subnormal (inexact): apf_step then
 * normalises F after scaling it by its largest component (sqrt of the type's least normal). */
#ifdef NAVCTL_REAL_FLOAT
#define APF_NORM_SAFE_MIN NV_R(1.0842022e-19)
#else
#define APF_NORM_SAFE_MIN 1.4916681462400413e-154
#endif

/* Marker for the derived defaults: d = NaN means "d = Po", goal_tol = NaN means
 * "goal_tol = step"; apf_configure resolves them. Any other non-finite value is invalid. */
#define APF_DERIVED NAN

typedef enum {
    APF_TRADITIONAL = 0, /* -kappa*D attraction, 3.1.5 repulsion */
    APF_GNRON = 1,       /* bounded attraction, goal-nonreachable-fixed repulsion 3.2.3 */
    APF_CONV_VT = 2,     /* gnron + conventional virtual target G = X + Po*e (3.3.3) */
    APF_EXP_VT = 3       /* gnron + exponential virtual target (3.3.6) */
} apf_method_t;

typedef enum { APF_SIDE_CCW = 0, APF_SIDE_CW = 1 } apf_side_t;

/* Planner parameters (SPEC names; defaults in apf_config_default). */
typedef struct {
    apf_method_t method;
    int dim;                   /* 2 or 3 */
    navctl_real_t kappa;       /* attraction gain, > 0 */
    navctl_real_t beta;        /* repulsion gain, >= 0 */
    navctl_real_t Po;          /* sensing / influence radius, > 0 (length) */
    navctl_real_t step;        /* step length l, > 0 (length) */
    long J;                    /* at most J moves, 1 <= J <= APF_J_MAX */
    navctl_real_t alpha;       /* exponential virtual-target factor, > 0 */
    navctl_real_t d;           /* attraction saturation distance, > 0; APF_DERIVED = Po */
    navctl_real_t n;           /* goal-distance exponent of the gnron repulsion, >= 0 */
    navctl_real_t lm_ratio;    /* local-minimum magnitude ratio, > 0 */
    navctl_real_t lm_cos;      /* local-minimum cosine threshold, in [-1, 1] */
    apf_side_t vt_side;        /* side of the escape direction */
    navctl_real_t vt_turn_deg; /* escape direction angle from the attraction, degrees, finite */
    navctl_real_t vt_timeout;  /* VT lifetime factor, > 0 (lifetime = ceil(t*|G-X|/l - guard)) */
    navctl_real_t goal_tol;    /* reached when |X - Xg| <= goal_tol, > 0; APF_DERIVED = step */
    navctl_real_t turn_deg;    /* turning-point threshold of the path metrics, (0, 180) deg */
} apf_config_t;

/* Run status reported by apf_step. */
typedef enum {
    APF_MOVING = 0,   /* a move was made; call again at out.next */
    APF_REACHED = 1,  /* |X - Xg| <= goal_tol (no move this call) */
    APF_STUCK = 2,    /* |F| == 0 or F not finite (no move this call) */
    APF_MAX_STEPS = 3 /* J moves made without reaching the goal (no move this call) */
} apf_run_status_t;

/* Result of one apf_step. */
typedef struct {
    navctl_real_t next[3];  /* next position (= X when status != APF_MOVING); [2] = 0 in 2D */
    apf_run_status_t status;
    long j;                 /* iterations: passes in which F was computed so far */
    bool vt_created;        /* a virtual target was created in this pass */
    bool vt_active;         /* a virtual target steered this pass (created or inherited) */
    navctl_real_t vt[3];    /* that virtual target (0 when none) */
    navctl_real_t F[3];     /* total force of this pass (0 when none computed) */
} apf_step_out_t;

/* Planner state: caller-owned; initialise only through apf_configure. */
typedef struct {
    apf_config_t cfg;          /* resolved configuration (no APF_DERIVED left) */
    navctl_real_t start[3];
    navctl_real_t goal[3];
    navctl_real_t G[3];        /* active virtual target */
    long lifetime;             /* remaining steps of G */
    long j;                    /* passes done (iterations) */
    long n_vt;                 /* virtual targets created in this plan */
    bool g_active;
    bool configured;
    bool has_task;
    bool finished;             /* a terminal status was reported */
    apf_run_status_t status;   /* last status */
} apf_t;

/* Fills cfg with SPEC's defaults: gnron, dim 2, the Table 2 gains (kappa 15, beta 3, Po 2,
 * step 0.2, J 600, alpha 0.3; scenario files must give their own), d = goal_tol = APF_DERIVED,
 * n 2, lm_ratio 0.5, lm_cos -0.9, ccw, vt_turn_deg 90, vt_timeout 2, turn_deg 10. */
void apf_config_default(apf_config_t *cfg);

/* Checks cfg against SPEC's ranges; NAVCTL_OK or the NAVCTL_E_P_* of the first invalid
 * parameter, in the order of the apf_config_t fields. If resolved != NULL and cfg is valid,
 * writes the configuration with the derived values filled in. */
navctl_status_t apf_validate(const apf_config_t *cfg, apf_config_t *resolved);

/* Validates cfg and, if valid, stores it and clears the task and run state.
 * On error p is unchanged. */
navctl_status_t apf_configure(apf_t *p, const apf_config_t *cfg);

/* Sets start and goal (cfg.dim values each) and resets the run (j = 0, no virtual target).
 * NAVCTL_E_P_START / NAVCTL_E_P_GOAL if non-finite; NAVCTL_E_STATE if not configured. */
navctl_status_t apf_set_task(apf_t *p, const navctl_real_t *start, const navctl_real_t *goal);

/* Restarts the plan of the current task (j = 0, no virtual target, not finished). */
navctl_status_t apf_reset(apf_t *p);

/* One pass of the plan loop at position X (cfg.dim values) with the sources sensed there
 * (n_sources points of 3 reals each, [2] ignored in 2D; SPEC order). Writes *out.
 * Errors (state unchanged, *out untouched): NAVCTL_E_NULL, NAVCTL_E_STATE (not configured, no
 * task, or the plan already finished), NAVCTL_E_CAPACITY (n_sources > APF_SOURCE_CAPACITY),
 * NAVCTL_E_NONFINITE (X or a source), NAVCTL_E_NUMERIC (the move would leave the finite range). */
navctl_status_t apf_step(apf_t *p, const navctl_real_t *X, const navctl_real_t (*sources)[3],
                         size_t n_sources, apf_step_out_t *out);

#endif /* NAVCTL_APF_H */
