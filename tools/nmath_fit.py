#!/usr/bin/env python3
"""Generates firmware/core/nmath_tab.h: the polynomial coefficients and small tables of the
portable math module (firmware/core/nmath.c), for double and float.

    python3 tools/nmath_fit.py > firmware/core/nmath_tab.h      (needs mpmath)

Coefficients: near-minimax polynomials found with Lawson's iteratively reweighted least
squares on Chebyshev nodes in 60-digit arithmetic, with the leading Taylor terms fixed (they
are exact or carried in double-double by the C code). The script rounds each coefficient to
the target type and then re-measures the approximation error of the rounded polynomial on a
dense grid; that measured bound is printed into the header beside each polynomial.
Constants (2^(j/16), atan(c), log(c), pi/2, ln 2, 2/pi bits) are computed to 60 digits and
split into hi + lo parts of the target type.
"""
import struct
import sys

import mpmath as mp

mp.mp.dps = 40

# polynomial degrees (number of coefficients - 1), chosen so that the approximation error is
# far below the rounding error of the type (see the measured bounds in the header)
DEG = {"exp": {"d": 5, "f": 2}, "log": {"d": 3, "f": 1}, "atan": {"d": 5, "f": 2},
       "sin": {"d": 6, "f": 3}, "cos": {"d": 6, "f": 3}}


def rnd(x, prec):
    """Rounds the mpf x to the nearest double (prec 'd') or float (prec 'f')."""
    d = float(x)  # nearest double (mpmath rounds correctly)
    if prec == "d":
        return mp.mpf(d)
    # nearest float: round the exact value, not the double (avoids double rounding)
    f = struct.unpack("f", struct.pack("f", d))[0]
    cands = [f, float(mp.mpf(f) * (1 + mp.mpf(2) ** -23)), float(mp.mpf(f) * (1 - mp.mpf(2) ** -23))]
    best = None
    for c in cands:
        c = struct.unpack("f", struct.pack("f", c))[0]
        if best is None or abs(mp.mpf(c) - x) < abs(mp.mpf(best) - x):
            best = c
    return mp.mpf(best)


def split(x, prec, bits=None):
    """hi + lo with hi = x rounded to `bits` significant bits (default: the type's), lo = rest."""
    if bits is None:
        hi = rnd(x, prec)
    else:
        e = mp.floor(mp.log(abs(x), 2)) if x != 0 else 0
        q = mp.mpf(2) ** (e - bits + 1)
        hi = mp.nint(x / q) * q
        assert rnd(hi, prec) == hi
    lo = rnd(x - hi, prec)
    return hi, lo


def lit(x, prec):
    x = mp.mpf(x)
    if x == 0:
        return "0.0" if prec == "d" else "0.0f"
    s = repr(float(x))
    if "e" not in s and "." not in s:
        s += ".0"
    if prec == "f":
        s = "%.9e" % float(x)
        return s + "f"
    return "%.17e" % float(x)


def fit(f, basis_pow, step, a, b, deg, relative_to=None, npts=60, iters=20):
    """Near-minimax coefficients c_0..c_deg of f(x) ~ x^basis_pow * sum c_i x^(step*i) on [a, b]
    (weighted by 1/relative_to(x) if given). Lawson's algorithm."""
    xs = [(a + b) / 2 + (b - a) / 2 * mp.cos(mp.pi * (i + mp.mpf(0.5)) / npts) for i in range(npts)]
    xs = [x for x in xs if x != 0]
    rows, rhs, wts = [], [], []
    for x in xs:
        w = 1 / relative_to(x) if relative_to else mp.mpf(1)
        rows.append([w * x ** basis_pow * x ** (step * i) for i in range(deg + 1)])
        rhs.append(w * f(x))
        wts.append(mp.mpf(1))
    A = mp.matrix(rows)
    y = mp.matrix(rhs)
    coef = None
    for _ in range(iters):
        sw = [mp.sqrt(w) for w in wts]
        Aw = mp.matrix(len(xs), deg + 1)
        yw = mp.matrix(len(xs), 1)
        for i in range(len(xs)):
            for j in range(deg + 1):
                Aw[i, j] = A[i, j] * sw[i]
            yw[i] = y[i] * sw[i]
        coef = mp.qr_solve(Aw, yw)[0]
        res = [abs((A[i, :] * coef)[0] - y[i]) for i in range(len(xs))]
        s = sum(wts[i] * res[i] for i in range(len(xs)))
        wts = [wts[i] * res[i] / s for i in range(len(xs))]
    return [coef[i] for i in range(deg + 1)]


def max_err(g, a, b, n=1000):
    """Max of |g| on a dense grid of [a, b] (both ends included)."""
    return max(abs(g(a + (b - a) * mp.mpf(i) / n)) for i in range(n + 1))


def horner(c, z):
    p = mp.mpf(0)
    for ci in reversed(c):
        p = p * z + ci
    return p


def poly(name, prec, deg, f, basis_pow, step, a, b, relative_to, horner_var, out):
    """Coefficients of degree `deg`, rounded one at a time from the lowest order up (each
    rounding is compensated by refitting the higher ones); writes the C array and returns the
    measured max error of the rounded polynomial."""
    c = []
    for i in range(deg + 1):
        done = list(c)

        def resid(x, done=done):
            return f(x) - x ** basis_pow * sum(done[j] * x ** (step * j) for j in range(len(done)))
        rest = fit(resid, basis_pow + step * len(done), step, a, b, deg - len(done), relative_to)
        c.append(rnd(rest[0], prec))

    def g(x):
        if x == 0:
            return mp.mpf(0)
        r = x ** basis_pow * horner(c, horner_var(x)) - f(x)
        return r / relative_to(x) if relative_to else r
    e = max_err(g, a, b)
    t = "double" if prec == "d" else "float"
    out.append(f"/* {name}: max |error| {float(e):.3e} = 2^{float(mp.log(e, 2)):.1f} "
               f"({'relative' if relative_to else 'absolute'}) on [{float(a):.6g}, {float(b):.6g}] */")
    out.append(f"static const {t} {name}[{len(c)}] = {{ " + ", ".join(lit(v, prec) for v in c) + " };")
    return e


def main() -> int:
    out = ["/* nmath_tab.h - GENERATED by tools/nmath_fit.py (mpmath, 60 digits); do not edit.",
           " * Coefficients and tables of firmware/core/nmath.c, suffix _d = double, _f = float.",
           " * Included only by nmath.c. Every table is const (no writable globals). */",
           "#ifndef NAVCTL_NMATH_TAB_H", "#define NAVCTL_NMATH_TAB_H", ""]
    pi = mp.pi
    ln2 = mp.log(2)
    for prec in ("d", "f"):
        t = "double" if prec == "d" else "float"
        P = 53 if prec == "d" else 24
        S = "_" + prec
        out.append(f"/* ---------------------------------------------------------------- {t} */")
        # exp: x = k*ln2/16 + r, |r| <= ln2/32 (+ margin); exp(r) - 1 - r = r^2 * Q(r)
        R = ln2 / 32 * (1 + mp.mpf(2) ** -10)
        poly("EXP_Q" + S, prec, DEG["exp"][prec], lambda r: mp.exp(r) - 1 - r, 2, 1, -R, R, None, lambda r: r, out)
        hi = [split(mp.mpf(2) ** (mp.mpf(j) / 16), prec) for j in range(16)]
        out.append(f"static const {t} EXP2_HI{S}[16] = {{ " + ", ".join(lit(h, prec) for h, _ in hi) + " };")
        out.append(f"static const {t} EXP2_LO{S}[16] = {{ " + ", ".join(lit(l, prec) for _, l in hi) + " };")
        # ln2/16 in three parts: k*C1 and k*C2 exact for |k| < 2^15 (double) / 2^12 (float)
        kb = 15 if prec == "d" else 12
        c = ln2 / 16
        c1, _ = split(c, prec, P - kb)
        c2, _ = split(c - c1, prec, P - kb)
        c3 = rnd(c - c1 - c2, prec)
        out.append(f"#define LN2_16_1{S} {lit(c1, prec)}")
        out.append(f"#define LN2_16_2{S} {lit(c2, prec)}")
        out.append(f"#define LN2_16_3{S} {lit(c3, prec)}")
        out.append(f"#define INV_LN2_16{S} {lit(rnd(16 / ln2, prec), prec)}")
        # ln 2 in three parts for e*ln2 (|e| < 2^11 double, 2^8 float)
        eb = 11 if prec == "d" else 8
        l1, _ = split(ln2, prec, P - eb)
        l2, _ = split(ln2 - l1, prec, P - eb)
        l3 = rnd(ln2 - l1 - l2, prec)
        out.append(f"#define LN2_1{S} {lit(l1, prec)}")
        out.append(f"#define LN2_2{S} {lit(l2, prec)}")
        out.append(f"#define LN2_3{S} {lit(l3, prec)}")
        # log: m/c = (1+s)/(1-s), |s| <= (1/32)/(2*0.71875); ln = 2s + 2/3 s^3 + s^5 Q(s^2)
        Smax = (mp.mpf(1) / 32) / (2 * mp.mpf(0.71875)) * (1 + mp.mpf(2) ** -10)
        poly("LOG_Q" + S, prec, DEG["log"][prec],
             lambda s: mp.log((1 + s) / (1 - s)) - 2 * s - mp.mpf(2) / 3 * s ** 3, 5, 2, -Smax, Smax,
             lambda s: 2 * s, lambda s: s * s, out)
        th, tl = split(mp.mpf(2) / 3, prec)
        out.append(f"#define TWO_THIRDS_HI{S} {lit(th, prec)}")
        out.append(f"#define TWO_THIRDS_LO{S} {lit(tl, prec)}")
        lc = [split(mp.log(1 + mp.mpf(i) / 16), prec) for i in range(-4, 8)]
        out.append(f"static const {t} LOGC_HI{S}[12] = {{ " + ", ".join(lit(h, prec) for h, _ in lc) + " };")
        out.append(f"static const {t} LOGC_LO{S}[12] = {{ " + ", ".join(lit(l, prec) for _, l in lc) + " };")
        # atan: |t| <= 0.1 (+ margin); atan(t) = t + t^3 Q(t^2)
        Tm = mp.mpf("0.1") * (1 + mp.mpf(2) ** -10)
        poly("ATAN_Q" + S, prec, DEG["atan"][prec], lambda x: mp.atan(x) - x, 3, 2, -Tm, Tm, lambda x: x, lambda x: x * x, out)
        cs = [mp.mpf(0)] + [rnd(mp.tan(i * pi / 16), prec) for i in range(1, 8)] + [mp.mpf(0)]
        A = [mp.mpf(0)] + [mp.atan(cs[i]) for i in range(1, 8)] + [pi / 2]
        Ad = [split(a, prec) for a in A]
        bnd = [mp.mpf("0.1")] + [rnd(mp.tan((2 * i + 1) * pi / 32), prec) for i in range(1, 7)] + [mp.mpf(10)]
        # check the reduced argument bound and Sterbenz (c/2 <= a <= 2c) on each interval
        for i in range(1, 8):
            lo_, hi_ = bnd[i - 1], bnd[i]
            for a_ in (lo_, hi_):
                tt = abs((a_ - cs[i]) / (1 + a_ * cs[i]))
                assert tt <= Tm, (i, a_, tt)
            assert cs[i] / 2 <= lo_ and hi_ <= 2 * cs[i], i
        assert 1 / bnd[7] <= Tm
        out.append(f"static const {t} ATAN_C{S}[9] = {{ " + ", ".join(lit(v, prec) for v in cs) + " };")
        out.append(f"static const {t} ATAN_B{S}[8] = {{ " + ", ".join(lit(v, prec) for v in bnd) + " };")
        out.append(f"static const {t} ATAN_HI{S}[9] = {{ " + ", ".join(lit(h, prec) for h, _ in Ad) + " };")
        out.append(f"static const {t} ATAN_LO{S}[9] = {{ " + ", ".join(lit(l, prec) for _, l in Ad) + " };")
        # sin/cos on |r| <= pi/4 (+ margin): sin = r + r^3 S(r^2); cos = 1 - r^2/2 + r^4 C(r^2)
        Rm = pi / 4 * (1 + mp.mpf(2) ** -20)
        poly("SIN_S" + S, prec, DEG["sin"][prec], lambda x: mp.sin(x) - x, 3, 2, -Rm, Rm, lambda x: x, lambda x: x * x, out)
        poly("COS_C" + S, prec, DEG["cos"][prec], lambda x: mp.cos(x) - 1 + x * x / 2, 4, 2, -Rm, Rm, None,
             lambda x: x * x, out)
        ph, pl = split(pi / 2, prec)
        out.append(f"#define PIO2_HI{S} {lit(ph, prec)}")
        out.append(f"#define PIO2_LO{S} {lit(pl, prec)}")
        pih, pil = split(pi, prec)
        out.append(f"#define PI_HI{S} {lit(pih, prec)}")
        out.append(f"#define PI_LO{S} {lit(pil, prec)}")
        out.append(f"#define TWO_OVER_PI{S} {lit(rnd(2 / pi, prec), prec)}")
        # Cody-Waite pi/2 in four parts: k*C1..k*C3 exact for k < 2^20 (double) / 2^7 (float)
        kb = 20 if prec == "d" else 7  # |x| < 2^20 / 2^7
        rest = pi / 2
        parts = []
        for _ in range(3):
            p_, _ = split(rest, prec, P - kb)
            parts.append(p_)
            rest -= p_
        parts.append(rnd(rest, prec))
        for i, p_ in enumerate(parts):
            out.append(f"#define PIO2_CW{i + 1}{S} {lit(p_, prec)}")
        out.append("")
    # 2/pi: 40 words of 32 bits after the binary point (shared by both precisions)
    mp.mp.dps = 450
    v = 2 / mp.pi
    words = []
    for _ in range(40):
        v *= 2 ** 32
        w = int(mp.floor(v))
        words.append(w)
        v -= w
    out.append("/* 2/pi = sum of TWO_OVER_PI_BITS[j] * 2^(-32(j+1)), 1280 bits (Payne-Hanek reduction) */")
    out.append("static const uint32_t TWO_OVER_PI_BITS[40] = {")
    for i in range(0, 40, 6):
        out.append("    " + ", ".join("0x%08Xu" % w for w in words[i:i + 6]) + ",")
    out.append("};")
    out.append("")
    out.append("#endif /* NAVCTL_NMATH_TAB_H */")
    # a negative literal's macro is parenthesized (bugprone-macro-parentheses, MISRA 20.7)
    out = [f"{ln.rsplit(' ', 1)[0]} ({ln.rsplit(' ', 1)[1]})"
           if ln.startswith("#define ") and ln.rsplit(" ", 1)[1].startswith("-") else ln for ln in out]
    sys.stdout.write("\n".join(out) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
