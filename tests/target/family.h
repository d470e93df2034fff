/* family.h - the MFAC family's part of the self-test image (family.c). */
#ifndef NAVCTL_TT_FAMILY_H
#define NAVCTL_TT_FAMILY_H

/* Runs the family's reductions and golden values inside the image; returns the failures. */
int tt_family_selftest(void);

#endif
