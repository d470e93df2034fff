/*
 * track_family_text.h - the MFAC family's part of the tracking configuration text that node and
 * plant hash (FNV-1a 64) and compare in START (C side; sil/transport/lcm_bus.py
 * track_family_text is the Python twin). Section 1's compact form (cfdl) has no family part:
 * its text, "navctl.track/1;K=<K>;iterations=<N>;experiment=<ID>", is unchanged. A form of the
 * family appends
 *     ";form=<pfdl|ffdl|mimo>" then ";L=<L>" (pfdl), ";Ly=<Ly>;Lu=<Lu>" (ffdl) or ";m=<m>"
 *     (mimo), then the vectors given (";rho_vec=", ";phi_init=", ";Phi1=": comma-separated),
 *     ";phi_max=<x>" when given, and always ";q=<x>"
 * with every real as the 16 lowercase hex digits of its IEEE-754 double bits. cfdl with --q
 * runs pfdl L = 1 and hashes as such. Header only (the node and the C plant twin, which never
 * links the firmware, both include it).
 */
#ifndef NAVCTL_TRACK_FAMILY_TEXT_H
#define NAVCTL_TRACK_FAMILY_TEXT_H

#include <inttypes.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NAVCTL_TRACK_FAMILY_VEC_MAX 16 /* entries of a vector (Phi1 for m = 4) */

typedef struct {
    const char *form;       /* "pfdl", "ffdl" or "mimo" */
    unsigned L, Ly, Lu, m;  /* the form's structure (the others are not written) */
    unsigned rho_vec_n, phi_init_n, Phi1_n; /* 0: not given */
    double rho_vec[NAVCTL_TRACK_FAMILY_VEC_MAX];
    double phi_init[NAVCTL_TRACK_FAMILY_VEC_MAX];
    double Phi1[NAVCTL_TRACK_FAMILY_VEC_MAX];
    int phi_max_set;
    double phi_max;
    double q;
} navctl_track_family_t;

static inline uint64_t navctl_track_family_bits(double x)
{
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return u;
}

/* Appends ";name=<hex>,<hex>.." (n values) at buf + w (n bytes in all); returns the new length,
 * or -1 when it does not fit. */
static inline int navctl_track_family_vec(char *buf, size_t n, int w, const char *name,
                                          const double *v, unsigned count)
{
    if (w < 0 || (size_t)w >= n) return -1;
    w += snprintf(buf + w, n - (size_t)w, ";%s=", name);
    for (unsigned i = 0; i < count && w >= 0 && (size_t)w < n; ++i)
        w += snprintf(buf + w, n - (size_t)w, "%s%016" PRIx64, i ? "," : "",
                      navctl_track_family_bits(v[i]));
    return (w >= 0 && (size_t)w < n) ? w : -1;
}

/* Appends f's family part (header text) at buf + w (buf holds n bytes, w bytes used);
 * returns the new length, or -1 when it does not fit. */
static inline int navctl_track_family_text(char *buf, size_t n, int w, const navctl_track_family_t *f)
{
    if (w < 0 || (size_t)w >= n) return -1;
    w += snprintf(buf + w, n - (size_t)w, ";form=%s", f->form);
    if (w < 0 || (size_t)w >= n) return -1;
    if (strcmp(f->form, "pfdl") == 0) w += snprintf(buf + w, n - (size_t)w, ";L=%u", f->L);
    else if (strcmp(f->form, "ffdl") == 0) w += snprintf(buf + w, n - (size_t)w, ";Ly=%u;Lu=%u", f->Ly, f->Lu);
    else w += snprintf(buf + w, n - (size_t)w, ";m=%u", f->m);
    if (f->rho_vec_n > 0u) w = navctl_track_family_vec(buf, n, w, "rho_vec", f->rho_vec, f->rho_vec_n);
    if (f->phi_init_n > 0u) w = navctl_track_family_vec(buf, n, w, "phi_init", f->phi_init, f->phi_init_n);
    if (f->Phi1_n > 0u) w = navctl_track_family_vec(buf, n, w, "Phi1", f->Phi1, f->Phi1_n);
    if (f->phi_max_set) w = navctl_track_family_vec(buf, n, w, "phi_max", &f->phi_max, 1u);
    return navctl_track_family_vec(buf, n, w, "q", &f->q, 1u);
}

/* Parses "a,b,..." (finite numbers, strtod) into v (at most NAVCTL_TRACK_FAMILY_VEC_MAX);
 * false if malformed or too many. */
static inline int navctl_track_family_parse_list(const char *s, double *v, unsigned *count)
{
    unsigned c = 0;
    const char *p = s;
    for (;;) {
        char tmp[64];
        const char *q = strchr(p, ',');
        const size_t len = q ? (size_t)(q - p) : strlen(p);
        if (len == 0 || len >= sizeof tmp || c >= NAVCTL_TRACK_FAMILY_VEC_MAX) return 0;
        memcpy(tmp, p, len);
        tmp[len] = '\0';
        char *end = NULL;
        const double d = strtod(tmp, &end);
        if (end == tmp || *end != '\0' || !(d - d == 0.0)) return 0; /* d - d: NaN for inf/NaN */
        v[c++] = d;
        if (!q) break;
        p = q + 1;
    }
    *count = c;
    return 1;
}

#endif
