/*
 * plant_math.h - forced include (-include) for the plant twin when the portable math option
 * is selected: its sin and cos become the project's nm_sin / nm_cos (firmware/core/nmath.h),
 * so the reference signal and the plant give the same bits on the host and on every target.
 * (round and lround are exact in every libm.) Used for the host reference builds and the
 * images alike; the plant's source is unchanged.
 */
#ifndef NAVCTL_TT_PLANT_MATH_H
#define NAVCTL_TT_PLANT_MATH_H

#include <math.h>

#include "nmath.h"

#define sin(x) nm_sin(x)
#define cos(x) nm_cos(x)

#endif
