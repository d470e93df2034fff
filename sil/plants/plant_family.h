/*
 * plant_family.h - the MFAC family's options as the C plant twins take them (navctl-tracking-
 * plant over LCM and navctl-tracking-plant-can): parsed, checked against the form and the plant
 * (as sil/plants/tracking.py does) and hashed as navctl-node hashes them
 * (msgs/navctl/track_family_text.h). The plants only hash them: the controller is the node's.
 */
#ifndef NAVCTL_PLANT_FAMILY_H
#define NAVCTL_PLANT_FAMILY_H

#include <stdbool.h>
#include <stddef.h>

#include "mimo2_plant.h"
#include "track_family_text.h"
#include "tracking_plant.h"

typedef struct {
    navctl_track_family_t fam; /* fam.form NULL: cfdl */
    bool q_given;
    bool given[4];             /* --L --Ly --Lu --m */
} plant_family_t;

/* --plant V: paper|script (the SPEC 2.3 plant's second regime into *tp, *mimo2 false) or
 * mimo2|mimo2-book (SPEC 6.9's variant into *mp, *mimo2 true); false if V is none of them. */
bool plant_family_parse_plant(const char *v, bool *mimo2, mimo2_plant_t *mp, tracking_plant_t *tp);

/* One family option (a, its value v) into pf: 1 taken, 0 not a family option, -1 bad value. */
int plant_family_opt(plant_family_t *pf, const char *a, const char *v);

/* Checks pf against the form (an option of another form) and the plant (mimo2: the mimo form
 * with m = 2; the tracker plant: m = 1) and appends the family part of the configuration text
 * at text + w (n bytes in all; cfdl: nothing). Returns the new length, -1 when it does not fit,
 * -2 refused (the reason on stderr after "prog: "). */
int plant_family_text(const plant_family_t *pf, bool mimo2, const char *prog, char *text,
                      size_t n, int w);

#endif
