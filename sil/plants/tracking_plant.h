/*
 * tracking_plant.h - C twin of the SPEC 2.3 benchmark plant and its reference (the Python
 * plant process sil/plants/tracking.py computes the same bits). Lives outside firmware/:
 * the controller never sees it; navctl-track, the tests and the benchmarks link it.
 */
#ifndef NAVCTL_TRACKING_PLANT_H
#define NAVCTL_TRACKING_PLANT_H

#include <stdbool.h>

typedef enum { PLANT_AK_PAPER, PLANT_AK_HOU, PLANT_AK_ZERO, PLANT_AK_CONST } plant_ak_t;
typedef enum { PLANT_MODEL_PAPER, PLANT_MODEL_SCRIPT } plant_model_t;

typedef struct {
    plant_ak_t ak;        /* a(k) option */
    double ak_const;      /* V of const:V */
    plant_model_t model;  /* second regime: paper or script */
} tracking_plant_t;

/* Parses "paper|hou|zero|const:V" into p->ak (and p->ak_const); false if malformed. */
bool tracking_plant_parse_ak(tracking_plant_t *p, const char *s);

/* Parses "paper|script" into p->model; false if malformed. */
bool tracking_plant_parse_model(tracking_plant_t *p, const char *s);

/* a(k) of the configured option (round half away from zero). */
double tracking_plant_a(const tracking_plant_t *p, unsigned k);

/* y[k+1] from y[k] and u[k] at step k (switch at k = 250). */
double tracking_plant_step(const tracking_plant_t *p, unsigned k, double y, double u);

/* tracking_plant_step with a(k) + a_offset (a_offset 0.0: the same bits as tracking_plant_step;
 * the realism option ak_sigma draws it per iteration). */
double tracking_plant_step_a(const tracking_plant_t *p, unsigned k, double y, double u, double a_offset);

/* Reference yd[k+1] for step k (SPEC 2.3). */
double tracking_plant_yd_next(unsigned k);

#endif
