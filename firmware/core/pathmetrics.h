/*
 * pathmetrics.h - incremental, allocation-free path metrics (SPEC "Path metrics"):
 * length, minimum clearance L, turning points N at turn_deg and at 5/10/20/30/45 degrees,
 * Q = L/(N+1) (3.5.1), iterations, virtual targets and the steps j that created them.
 * Points are added one at a time with the clearance the world reports there (not the sensed
 * sources). tools/pathmetrics.py computes the same numbers with the same operations.
 *
 * Arithmetic (SPEC section 0; the Python twin repeats it):
 *   step s = p[k] - p[k-1]; len = sqrt(s0*s0 + s1*s1 [+ s2*s2]); length = length + len.
 *   Steps with len < 1e-12 are skipped for headings (they still add to length).
 *   u = s/len per component; heading change of two consecutive kept steps:
 *   c = u_prev . u (sequential), clamped to [-1, 1]; deg = (acos(c)*180)/pi;
 *   a turning point is counted at threshold T when deg > T.
 *   L = min over points of the clearance (+inf for an empty path); Q = L/(N + 1).
 *
 * Virtual-target list overflow: n_vt keeps counting, the stored list holds the first
 * PM_VT_CAPACITY steps and vt_overflow is set.
 */
#ifndef NAVCTL_PATHMETRICS_H
#define NAVCTL_PATHMETRICS_H

#include "navctl.h"

#ifndef PM_VT_CAPACITY
#define PM_VT_CAPACITY 256u
#endif

/* The fixed report thresholds in degrees: 5, 10, 20, 30, 45. */
#define PM_N_FIXED 5
#define PM_MIN_STEP NV_R(1e-12)

/* Metrics state: caller-owned; initialise with pm_configure (or pm_init). */
typedef struct {
    int dim;                        /* 2 or 3 */
    navctl_real_t turn_deg;         /* main threshold, (0, 180) degrees */
    size_t n_points;                /* points added */
    navctl_real_t last[3];          /* last point added */
    navctl_real_t u_prev[3];        /* last kept unit step */
    bool have_u;                    /* u_prev valid */
    navctl_real_t length;           /* sum of segment lengths (length unit) */
    navctl_real_t min_clear;        /* L, minimum clearance (length unit) */
    long turns;                     /* N at turn_deg */
    long turns_fixed[PM_N_FIXED];   /* N at 5, 10, 20, 30, 45 degrees */
    long iterations;                /* planner passes (set by the caller) */
    long n_vt;                      /* virtual targets created */
    long vt_steps[PM_VT_CAPACITY];  /* j of the first PM_VT_CAPACITY virtual targets */
    bool vt_overflow;               /* more than PM_VT_CAPACITY were recorded */
} pm_t;

/* Result snapshot. */
typedef struct {
    navctl_real_t length;
    navctl_real_t min_clear;        /* L */
    long turns;                     /* N at turn_deg */
    long turns_fixed[PM_N_FIXED];   /* N at 5/10/20/30/45 */
    navctl_real_t Q;                /* L/(N+1) */
    long iterations;
    long n_vt;
    size_t n_vt_stored;             /* entries valid in pm_t.vt_steps */
    bool vt_overflow;
    size_t n_points;
} pm_result_t;

/* The fixed thresholds (degrees) for index i in [0, PM_N_FIXED); 0 for any other i. */
navctl_real_t pm_fixed_deg(int i);

/* Metrics parameters (as the other modules: config struct, default, configure). */
typedef struct {
    int dim;                        /* 2 or 3 */
    navctl_real_t turn_deg;         /* turning-point threshold, finite, 0 < turn_deg < 180 deg */
} pm_config_t;

/* Fills cfg with the defaults: dim 2, turn_deg 10 (SPEC's turn_deg). */
void pm_config_default(pm_config_t *cfg);

/* Validates cfg and starts an empty path. NAVCTL_E_NULL, NAVCTL_E_P_DIM / NAVCTL_E_P_TURN_DEG
 * for a bad dim or turn_deg; m is unchanged on error. */
navctl_status_t pm_configure(pm_t *m, const pm_config_t *cfg);

/* The same with the two parameters as arguments (the compatibility form of pm_configure). */
navctl_status_t pm_init(pm_t *m, int dim, navctl_real_t turn_deg);

/* Adds point x (dim values) whose world clearance is `clearance` (may be +inf, or negative
 * inside an obstacle). NAVCTL_E_NONFINITE if x is not finite or clearance is NaN
 * (m unchanged). O(1). */
navctl_status_t pm_add_point(pm_t *m, const navctl_real_t *x, navctl_real_t clearance);

/* Records a virtual target created at planner step j (see the overflow rule above). */
navctl_status_t pm_add_vt(pm_t *m, long j);

/* Sets the planner's iteration count (passes in which F was computed). */
navctl_status_t pm_set_iterations(pm_t *m, long iterations);

/* Writes the current metrics to *r. */
navctl_status_t pm_result(const pm_t *m, pm_result_t *r);

#endif /* NAVCTL_PATHMETRICS_H */
