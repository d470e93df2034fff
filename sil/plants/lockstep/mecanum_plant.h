/*
 * mecanum_plant.h - C twin of the navigation SIL's mecanum plant (sil/plants/mecanum.py: the
 * same model, the same operations in the same order, so the same bits). Phase 1 (planning)
 * answers the planner's sensing queries with a probe robot (robot_plant.h; the base does not
 * move); after the REACHED command, phase 2: laps n = 1..N, each BEGIN_ITERATION puts the base
 * back at the start at rest, each OK command moves it for one control period T (n_sub
 * semi-implicit Euler sub-steps of the onboard PD servo, dead zone, saturation, wheel-mixing
 * coupling, viscous and Coulomb friction, the payload from lap payload_lap; mecanum.py's
 * docstring), a safe command brakes.
 * Pure C11, no heap, no globals: caller-owned state over a caller-owned 2D scenario_t.
 */
#ifndef NAVCTL_MECANUM_PLANT_H
#define NAVCTL_MECANUM_PLANT_H

#include <stdbool.h>
#include <stdint.h>

#include "plant_server.h"
#include "robot_plant.h"
#include "scenario.h"
#include "transport.h"

/* The model's parameters (mecanum.py's DEFAULTS and units). */
typedef struct {
    double T_s;          /* control period */
    long n_sub;          /* sub-steps per period (>= 1) */
    double m0_kg, dm_kg; /* mass, payload added from lap payload_lap */
    long payload_lap;    /* >= 1 */
    double kp, kd;       /* onboard servo gains, 1/m and s/m */
    double d0, a_max;    /* actuator dead zone and saturation (dimensionless) */
    double G_N;          /* effort to force */
    double c_xy, c_yx;   /* wheel-mixing coupling */
    double b_Ns_m, Fc_N; /* viscous and Coulomb friction */
} mecanum_params_t;

/* mecanum.py's DEFAULTS. */
void mecanum_params_default(mecanum_params_t *p);

/* Applies one "NAME=VALUE" parameter (--param; mecanum.py's plant_params: n_sub and
 * payload_lap integers, the others numbers); false with "plant.NAME: reason" in err. */
bool mecanum_params_set(mecanum_params_t *p, const char *assignment, char *err, size_t errlen);

/* plant_params' range checks; false with the reason in err. */
bool mecanum_params_check(const mecanum_params_t *p, char *err, size_t errlen);

typedef struct {
    mecanum_params_t p;
    const scenario_t *world;  /* the map (2D; caller-owned) */
    robot_plant_t probe;      /* phase 1: the sensing query position */
    bool track;               /* phase 2 */
    double start[2];
    double x[2], v[2];        /* position m, velocity m/s */
    uint32_t lap;
    uint32_t queries, steps, laps, collisions, safe_commands; /* counters */
} mecanum_plant_t;

/* Sets m up on the 2D world with parameters p (checked) and sensing radius radius_m. */
void mecanum_plant_init(mecanum_plant_t *m, const scenario_t *world, const mecanum_params_t *p,
                        navctl_real_t radius_m);

/* Lap `lap` from the start at rest. */
void mecanum_plant_reset(mecanum_plant_t *m, uint32_t lap);

/* One control period T towards the setpoint (n_sub sub-steps). */
void mecanum_plant_step(mecanum_plant_t *m, const double setpoint[2]);

/* Simulated time per phase-2 state: round(T * 1e6) microseconds (half to even). */
int64_t mecanum_plant_step_us(const mecanum_params_t *p);

/* The configuration text (navctl-node --mode navigate hashes the same); false if too long. */
bool mecanum_plant_config_text(const mecanum_plant_t *m, long K, long laps, const char *experiment_id,
                               char *buf, size_t n);

/* The mecanum plant as a plant_server_t physics (phys: a mecanum_plant_t). */
extern const plant_physics_t mecanum_plant_physics;

#endif /* NAVCTL_MECANUM_PLANT_H */
