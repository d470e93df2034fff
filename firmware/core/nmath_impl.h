/*
 * nmath_impl.h - the body of the portable math functions, written once for both precisions.
 * Included only by nmath.c, twice: once with NM_T = double, once with NM_T = float (the
 * macros NM_* are defined there). Private: not a public header.
 *
 * Notation: a "dd" value is an unevaluated sum hi + lo of two NM_T with |lo| <= ulp(hi)/2
 * (double-double, or float-float in the float build). two_sum and two_prod give the exact
 * rounding error of + and * (Knuth, Dekker/Veltkamp: no fma needed, valid in round-to-nearest
 * without overflow). Error bounds below are in units of the last place (ulp) of the result and
 * P = 53 (double) or 24 (float) bits; "u" is 2^-P.
 */

/* ------------------------------------------------------------------ bits and dd primitives */

typedef union { NM_T f; NM_U u; } NM_S(pun_t); /* C11 6.5.2.3: reads reinterpret the bytes */

static NM_U NM_S(to_bits)(NM_T x) { NM_S(pun_t) p; p.f = x; return p.u; }
static NM_T NM_S(from_bits)(NM_U u) { NM_S(pun_t) p; p.u = u; return p.f; }

/* |x| (sign bit cleared). */
static NM_T NM_S(fabs_)(NM_T x) { return NM_S(from_bits)(NM_S(to_bits)(x) & ~((NM_U)1 << ((unsigned)NM_MANT + (unsigned)NM_EXPBITS))); }

/* 2^e for e in the normal exponent range (exact). */
static NM_T NM_S(pow2)(int e)
{
    const int biased = e + NM_BIAS;
    return NM_S(from_bits)((NM_U)biased << NM_MANT);
}

/* s + e = a + b exactly (Knuth). */
static void NM_S(two_sum)(NM_T a, NM_T b, NM_T *s, NM_T *e)
{
    const NM_T s_ = a + b;
    const NM_T bb = s_ - a;
    *e = (a - (s_ - bb)) + (b - bb);
    *s = s_;
}

/* s + e = a + b exactly, when a == 0 or |a| >= |b| (Dekker). */
static void NM_S(fast_two_sum)(NM_T a, NM_T b, NM_T *s, NM_T *e)
{
    const NM_T s_ = a + b;
    *e = b - (s_ - a);
    *s = s_;
}

/* p + e = a * b exactly (Dekker, Veltkamp split); |a|, |b| well below the overflow limit. */
static void NM_S(two_prod)(NM_T a, NM_T b, NM_T *p, NM_T *e)
{
    const NM_T ca = NM_SPLIT * a; const NM_T cb = NM_SPLIT * b;
    const NM_T ah = ca - (ca - a); const NM_T al = a - ah;
    const NM_T bh = cb - (cb - b); const NM_T bl = b - bh;
    const NM_T p_ = a * b;
    *e = (((ah * bh - p_) + ah * bl) + al * bh) + al * bl;
    *p = p_;
}

/* c[0] + z*(c[1] + z*(... c[n-1])), Horner in a fixed order. */
static NM_T NM_S(horner)(const NM_T *c, int n, NM_T z)
{
    NM_T p = c[n - 1];
    for (int i = n - 2; i >= 0; --i) p = p * z + c[i];
    return p;
}

#define NM_LEN(a) ((int)sizeof(a) / (int)sizeof((a)[0]))

/* ------------------------------------------------------------------ exp */

/* y * 2^m, y in [0.9, 2.2], any m the exp/pow reduction produces: one rounding at most (in the
 * subnormal range), overflow to +Inf as IEEE multiplication does. */
static NM_T NM_S(scale)(NM_T y, int m)
{
    if (m > NM_BIAS) return (y * NM_S(pow2)(NM_BIAS)) * NM_S(pow2)(m - NM_BIAS);
    if (m < 3 - NM_BIAS) return (y * NM_S(pow2)(m + NM_MANT + 2)) * NM_S(pow2)(-(NM_MANT + 2));
    return y * NM_S(pow2)(m);
}

/* e^(zh + zl) for |zl| <= ulp(zh), zh within [NM_EXP_UNF, NM_EXP_OVF].
 * z = k*ln2/16 + r, |r| <= ln2/32: k*C1 and k*C2 are exact (C1, C2 short), z - k*C1 is exact
 * (Sterbenz), the rest is carried as the dd r = rh + rl (error below 2^-20 u |r|).
 * e^z = 2^(k/16) * (1 + p), p = r + r^2 Q(r) (|p| <= 0.022, |approx error| <= 2^-66 (d) /
 * 2^-37 (f)); T = 2^(j/16) = th + tl. Result th + (th*p + tl): the final rounding (1/2 ulp)
 * plus the error of th*p + tl (< 0.07 ulp) plus the approximation: bound 0.6 ulp. */
static NM_T NM_S(exp_dd)(NM_T zh, NM_T zl)
{
    const NM_T kf = zh * NM_S(INV_LN2_16);
    const int k = (int)(kf < NM_C(0.0) ? kf - NM_C(0.5) : kf + NM_C(0.5));
    const NM_T kd = (NM_T)k;
    const NM_T r1 = zh - kd * NM_S(LN2_16_1);
    NM_T r2; NM_T e2; NM_T rh; NM_T rl;
    NM_S(two_sum)(r1, -(kd * NM_S(LN2_16_2)), &r2, &e2);
    NM_S(two_sum)(r2, (e2 + zl) - kd * NM_S(LN2_16_3), &rh, &rl);
    const NM_T q = NM_S(horner)(NM_S(EXP_Q), NM_LEN(NM_S(EXP_Q)), rh);
    const NM_T p = rh + (rl + (rh * rh) * q);
    const unsigned j = (unsigned)k & 15u;
    const int m = (k - (int)j) / 16;
    const NM_T th = NM_S(EXP2_HI)[j];
    const NM_T y = th + (th * p + NM_S(EXP2_LO)[j]);
    return NM_S(scale)(y, m);
}

NM_T NM_PUB(nm_exp)(NM_T x)
{
    if (x != x) return x + x;                       /* NaN */
    if (x > NM_EXP_OVF) return (NM_T)INFINITY;      /* also +Inf */
    if (x < NM_EXP_UNF) return NM_C(0.0);           /* also -Inf */
    if (x < NM_EXP_TINY && x > -NM_EXP_TINY) return NM_C(1.0) + x;
    return NM_S(exp_dd)(x, NM_C(0.0));
}

/* ------------------------------------------------------------------ log (for pow) */

/* ln(x) as a dd (*h + *l) for finite x > 0, relative error below 2^-75 (d) / 2^-44 (f).
 * x = 2^e * m, m in [0.734, 1.469), c = 1 + i/16 the nearest sixteenth (|m - c| <= 1/32, so
 * m - c is exact), s = (m - c)/(m + c) as a dd (|s| <= 0.0218), ln(m/c) = 2s + 2/3 s^3 +
 * s^5 Q(s^2): 2s, the s^3 term, ln(c) and e*ln2 (three parts, the first two exact) are summed
 * in dd; the rest (below 2^-24 of the result) in plain arithmetic. x near 1 has e = 0, c = 1,
 * so the result carries no cancellation. */
static void NM_S(log_dd)(NM_T x, NM_T *h, NM_T *l)
{
    NM_U u = NM_S(to_bits)(x);
    int e = 0;
    if ((u >> NM_MANT) == 0u) { /* subnormal: scale into the normal range (exact) */
        u = NM_S(to_bits)(x * NM_S(pow2)(NM_MANT + 2));
        e = -(NM_MANT + 2);
    }
    e += (int)(u >> NM_MANT) - NM_BIAS;
    NM_T m = NM_S(from_bits)((u & NM_MANT_MASK) | ((NM_U)NM_BIAS << NM_MANT));
    if (m >= NM_C(1.46875)) { m = m * NM_C(0.5); e += 1; }
    const NM_T fi = (m - NM_C(1.0)) * NM_C(16.0);
    const int i = (int)(fi < NM_C(0.0) ? fi - NM_C(0.5) : fi + NM_C(0.5)); /* -4..7 */
    const NM_T c = NM_C(1.0) + (NM_T)i * NM_C(0.0625);
    const NM_T num = m - c;
    NM_T dh; NM_T dl; NM_T sh; NM_T sl; NM_T p; NM_T pe;
    NM_S(two_sum)(m, c, &dh, &dl);
    sh = num / dh;
    NM_S(two_prod)(sh, dh, &p, &pe);
    sl = (((num - p) - pe) - sh * dl) / dh;
    /* s^2, s^3, 2/3 s^3 in dd */
    NM_T qh; NM_T ql; NM_T th; NM_T tl; NM_T uh; NM_T ul;
    NM_S(two_prod)(sh, sh, &qh, &ql);
    ql = ql + NM_C(2.0) * sh * sl;
    NM_S(two_prod)(sh, qh, &th, &tl);
    tl = tl + (sh * ql + sl * qh);
    NM_S(two_prod)(th, NM_S(TWO_THIRDS_HI), &uh, &ul);
    ul = ul + (th * NM_S(TWO_THIRDS_LO) + tl * NM_S(TWO_THIRDS_HI));
    const NM_T rest = ((sh * qh) * qh) * NM_S(horner)(NM_S(LOG_Q), NM_LEN(NM_S(LOG_Q)), qh);
    const NM_T ed = (NM_T)e;
    NM_T s; NM_T e1; NM_T e2; NM_T e3; NM_T e4;
    NM_S(two_sum)(ed * NM_S(LN2_1), NM_S(LOGC_HI)[i + 4], &s, &e1);
    NM_S(two_sum)(s, NM_C(2.0) * sh, &s, &e2);
    NM_S(two_sum)(s, ed * NM_S(LN2_2), &s, &e3);
    NM_S(two_sum)(s, uh, &s, &e4);
    const NM_T low = ((((((e1 + e2) + (e3 + e4)) + ed * NM_S(LN2_3)) + NM_S(LOGC_LO)[i + 4]) +
                      NM_C(2.0) * sl) + ul) + rest;
    NM_S(fast_two_sum)(s, low, h, l);
}

/* ------------------------------------------------------------------ pow */

/* 0: y is not an integer, 1: odd integer, 2: even integer (y finite). */
static int NM_S(int_class)(NM_T y)
{
    const NM_T ay = y < NM_C(0.0) ? -y : y;
    if (ay >= NM_INT_LIMIT) return 2; /* every float this large is an even integer */
    const NM_I iy = (NM_I)y;
    if ((NM_T)iy != y) return 0;
    return ((NM_UI)iy & 1u) ? 1 : 2;
}

/* x^y = e^(y ln|x|): ln|x| as a dd (relative error 2^-75 (d) / 2^-44 (f)), z = y*ln|x| as a
 * dd (two_prod), then exp_dd. |z| <= 745 (d) / 104 (f), so the absolute error of z is below
 * 2^-65 (d) / 2^-36 (f) and adds under 0.01 ulp to exp_dd's bound: bound 0.6 ulp. */
NM_T NM_PUB(nm_pow)(NM_T x, NM_T y)
{
    if (y == NM_C(0.0)) return NM_C(1.0);
    if (x == NM_C(1.0)) return NM_C(1.0);
    if (x != x || y != y) return x + y;
    const NM_T ax = NM_S(fabs_)(x); const NM_T ay = NM_S(fabs_)(y);
    const NM_T inf = (NM_T)INFINITY;
    if (ay == inf) {
        if (ax == NM_C(1.0)) return NM_C(1.0);
        return ((ax < NM_C(1.0)) == (y > NM_C(0.0))) ? NM_C(0.0) : inf;
    }
    const int yc = NM_S(int_class)(y);
    const bool xneg = (NM_S(to_bits)(x) >> ((unsigned)NM_MANT + (unsigned)NM_EXPBITS)) != 0u;
    if (ax == NM_C(0.0) || ax == inf) {
        const bool big = (ax == NM_C(0.0)) ? (y < NM_C(0.0)) : (y > NM_C(0.0));
        const NM_T r = big ? inf : NM_C(0.0);
        return (xneg && yc == 1) ? -r : r;
    }
    if (xneg && yc == 0) return (NM_T)NAN;
    const NM_T sign = (xneg && yc == 1) ? NM_C(-1.0) : NM_C(1.0);
    if (ax == NM_C(1.0)) return sign; /* x = -1, integer y (ln = 0: no two_prod of a huge y) */
    NM_T lh; NM_T ll; NM_T zh; NM_T zl;
    NM_S(log_dd)(ax, &lh, &ll);
    const NM_T zp = y * lh;
    if (zp > NM_EXP_OVF) return sign * inf;
    if (zp < NM_EXP_UNF) return sign * NM_C(0.0);
    NM_S(two_prod)(y, lh, &zh, &zl);
    zl = zl + y * ll;
    return sign * NM_S(exp_dd)(zh, zl);
}

/* ------------------------------------------------------------------ atan */

/* atan(a) as a dd (*h + *l) for 0 < a <= NM_ATAN_HUGE, relative error below 2^-60 (d) /
 * 2^-34 (f). a is in one of 9 intervals with centre c_i = tan(i pi/16) (i = 0: c = 0, i = 8:
 * c = Inf); t = (a - c)/(1 + a c) (t = -1/a for i = 8) is formed as a dd: a - c is exact
 * (Sterbenz: c/2 <= a <= 2c, checked by the generator), 1 + a c is a dd by two_prod, and the
 * division is corrected with its exact residual. |t| <= 0.1, atan(t) = t + t^3 Q(t^2) with
 * |approx error| <= 2^-63 (d) / 2^-36 (f) relative; atan(c_i) is a dd from the table. */
static void NM_S(atan_dd)(NM_T a, NM_T *h, NM_T *l)
{
    int i = 0;
    while (i < 8 && a > NM_S(ATAN_B)[i]) ++i;
    NM_T th; NM_T tl;
    if (i == 0) {
        th = a;
        tl = NM_C(0.0);
    } else if (i == 8) {
        NM_T p; NM_T pe;
        th = NM_C(-1.0) / a;
        NM_S(two_prod)(a, th, &p, &pe);
        tl = ((NM_C(-1.0) - p) - pe) / a;
    } else {
        const NM_T c = NM_S(ATAN_C)[i];
        const NM_T num = a - c;
        NM_T p; NM_T pe; NM_T dh; NM_T dl; NM_T q; NM_T qe;
        NM_S(two_prod)(a, c, &p, &pe);
        NM_S(two_sum)(NM_C(1.0), p, &dh, &dl);
        NM_S(fast_two_sum)(dh, dl + pe, &dh, &dl);
        th = num / dh;
        NM_S(two_prod)(th, dh, &q, &qe);
        tl = (((num - q) - qe) - th * dl) / dh;
    }
    const NM_T z = th * th;
    const NM_T poly = (th * z) * NM_S(horner)(NM_S(ATAN_Q), NM_LEN(NM_S(ATAN_Q)), z);
    NM_T s; NM_T e;
    NM_S(two_sum)(NM_S(ATAN_HI)[i], th, &s, &e);
    NM_S(fast_two_sum)(s, e + (NM_S(ATAN_LO)[i] + (tl + poly)), h, l);
}

/* Bound: the final rounding of h + l (1/2 ulp) plus atan_dd's relative error (< 0.01 ulp);
 * |x| < NM_ATAN_TINY returns x (error below x^3/3 <= 1/6 ulp), |x| > NM_ATAN_HUGE +-pi/2
 * rounded (the correct rounding there). */
NM_T NM_PUB(nm_atan)(NM_T x)
{
    if (x != x) return x + x;
    const NM_T a = NM_S(fabs_)(x);
    if (a < NM_ATAN_TINY) return x; /* +-0, subnormals, tiny */
    NM_T r;
    if (a > NM_ATAN_HUGE) {
        r = NM_S(PIO2_HI);
    } else {
        NM_T h; NM_T l;
        NM_S(atan_dd)(a, &h, &l);
        r = h + l;
    }
    return x < NM_C(0.0) ? -r : r;
}

/* ------------------------------------------------------------------ sin, cos */

/* 16 bits of the 256-bit little-endian integer z starting at bit `lo` (0 <= lo <= 240). */
static uint32_t NM_S(bits16)(const uint32_t *z, int lo)
{
    const unsigned ulo = (unsigned)lo;
    const unsigned limb = ulo >> 5u;
    const unsigned off = ulo & 31u;
    uint32_t v = z[limb] >> off;
    if (off > 16u) v |= z[limb + 1u] << (32u - off);
    return v & 0xFFFFu;
}

/* Payne-Hanek: for a = M*2^E >= NM_CW_LIMIT, a*2/pi = N + f exactly enough (f to 128 bits,
 * from 192 bits of 2/pi, in 32-bit integer arithmetic); returns N mod 4 (after rounding f to
 * [-1/2, 1/2]) and r = f*pi/2 as a dd. The 2/pi bits above the window contribute multiples of
 * 4 and are skipped; the ones below contribute less than 2^-138 to f. */
static int NM_S(reduce_big)(NM_T a, NM_T *rh, NM_T *rl)
{
    const NM_U u = NM_S(to_bits)(a);
    const uint64_t M = (uint64_t)((u & NM_MANT_MASK) | ((NM_U)1 << NM_MANT));
    const int E = (int)(u >> NM_MANT) - NM_BIAS - NM_MANT;
    const int j0 = E >= 2 ? (E - 2) / 32 : 0;
    const int s0 = E - 32 * (j0 + 1);
    uint32_t z[8] = { 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u };
    for (int w = 0; w < 2; ++w) {
        const uint64_t mw = w == 0 ? (M & 0xFFFFFFFFu) : (M >> 32);
        uint64_t carry = 0u;
        for (int i = 0; i < 6; ++i) {
            const uint64_t t = mw * (uint64_t)TWO_OVER_PI_BITS[j0 + 5 - i] + z[w + i] + carry;
            z[w + i] = (uint32_t)t;
            carry = t >> 32;
        }
        z[w + 6] = (uint32_t)(z[w + 6] + carry);
    }
    const int b0 = 160 - s0; /* bit of weight 2^0 */
    const uint32_t n0 = NM_S(bits16)(z, b0) & 3u;
    int n = (int)n0;
    uint32_t ch[8];
    for (int c = 0; c < 8; ++c) ch[c] = NM_S(bits16)(z, b0 - 16 * (c + 1));
    bool neg = false;
    if ((ch[0] & 0x8000u) != 0u) { /* f >= 1/2: N + 1 and f - 1 = -(2^128 - F) 2^-128 */
        n += 1;
        neg = true;
        uint32_t carry = 1u;
        for (int c = 7; c >= 0; --c) {
            const uint32_t v = (~ch[c] & 0xFFFFu) + carry;
            ch[c] = v & 0xFFFFu;
            carry = v >> 16;
        }
    }
    NM_T h = NM_C(0.0); NM_T l = NM_C(0.0); NM_T w = NM_C(1.0); NM_T e;
    for (int c = 0; c < 8; ++c) {
        w = w * NM_C(1.52587890625e-05); /* 2^-16 */
        if (ch[c] == 0u && h == NM_C(0.0)) continue;
        NM_S(fast_two_sum)(h, (NM_T)ch[c] * w, &h, &e);
        l = l + e;
    }
    NM_T p; NM_T pe;
    NM_S(two_prod)(h, NM_S(PIO2_HI), &p, &pe);
    pe = pe + (h * NM_S(PIO2_LO) + l * NM_S(PIO2_HI));
    NM_S(fast_two_sum)(p, pe, rh, rl);
    if (neg) { *rh = -*rh; *rl = -*rl; }
    return n;
}

/* a >= 0 finite: a = N pi/2 + r, |r| <= pi/4 (+ a hair), r = *rh + *rl; returns N mod 4.
 * Below NM_CW_LIMIT: Cody-Waite with pi/2 in four parts (k*C1..k*C3 exact, 150 (d) / 75 (f)
 * bits of pi/2 in all), enough for the closest approach of any such a to a multiple of pi/2. */
static int NM_S(reduce)(NM_T a, NM_T *rh, NM_T *rl)
{
    if (a <= NM_PIO4) { *rh = a; *rl = NM_C(0.0); return 0; }
    if (a >= NM_CW_LIMIT) return NM_S(reduce_big)(a, rh, rl) & 3;
    const NM_T kf = a * NM_S(TWO_OVER_PI) + NM_C(0.5);
    const int k = (int)kf;
    const NM_T kd = (NM_T)k;
    const NM_T t1 = a - kd * NM_S(PIO2_CW1);
    NM_T t2; NM_T e2; NM_T t3; NM_T e3;
    NM_S(two_sum)(t1, -(kd * NM_S(PIO2_CW2)), &t2, &e2);
    NM_S(two_sum)(t2, -(kd * NM_S(PIO2_CW3)), &t3, &e3);
    NM_S(two_sum)(t3, (e2 + e3) - kd * NM_S(PIO2_CW4), rh, rl);
    return k & 3;
}

/* sin(rh + rl), |r| <= pi/4: rh + (rh^3 S(rh^2) + rl cos(rh)). The cubic and higher part is at
 * most 0.103 |r| and carries 2.5u relative error: bound 1/2 + 0.29 + 0.03 < 0.85 ulp. */
static NM_T NM_S(sin_k)(NM_T rh, NM_T rl)
{
    const NM_T z = rh * rh;
    const NM_T poly = (rh * z) * NM_S(horner)(NM_S(SIN_S), NM_LEN(NM_S(SIN_S)), z);
    return rh + (poly + (rl - (NM_C(0.5) * z) * rl));
}

/* cos(rh + rl), |r| <= pi/4: (1 - rh^2/2) as an exact dd, + rh^4 C(rh^2) - rh rl.
 * The result is >= 0.707 and the plain part is below 0.016 of it: bound 0.55 ulp. */
static NM_T NM_S(cos_k)(NM_T rh, NM_T rl)
{
    NM_T zh; NM_T zl;
    NM_S(two_prod)(rh, rh, &zh, &zl);
    const NM_T hz = NM_C(0.5) * zh;
    const NM_T w = NM_C(1.0) - hz;
    const NM_T e = (NM_C(1.0) - w) - hz;
    const NM_T poly = (zh * zh) * NM_S(horner)(NM_S(COS_C), NM_LEN(NM_S(COS_C)), zh);
    return w + ((e - NM_C(0.5) * zl) + (poly - rh * rl));
}

NM_T NM_PUB(nm_sin)(NM_T x)
{
    if (x != x) return x + x;
    const NM_T a = NM_S(fabs_)(x);
    if (a == (NM_T)INFINITY) return (NM_T)NAN;
    if (a < NM_SIN_TINY) return x; /* +-0, subnormals: sin x = x (1 - x^2/6) rounds to x */
    NM_T rh; NM_T rl; NM_T r;
    switch (NM_S(reduce)(a, &rh, &rl)) {
    case 0: r = NM_S(sin_k)(rh, rl); break;
    case 1: r = NM_S(cos_k)(rh, rl); break;
    case 2: r = -NM_S(sin_k)(rh, rl); break;
    default: r = -NM_S(cos_k)(rh, rl); break;
    }
    return x < NM_C(0.0) ? -r : r;
}

NM_T NM_PUB(nm_cos)(NM_T x)
{
    if (x != x) return x + x;
    const NM_T a = NM_S(fabs_)(x);
    if (a == (NM_T)INFINITY) return (NM_T)NAN;
    if (a < NM_COS_TINY) return NM_C(1.0);
    NM_T rh; NM_T rl;
    switch (NM_S(reduce)(a, &rh, &rl)) {
    case 0: return NM_S(cos_k)(rh, rl);
    case 1: return -NM_S(sin_k)(rh, rl);
    case 2: return -NM_S(cos_k)(rh, rl);
    default: return NM_S(sin_k)(rh, rl);
    }
}

/* ------------------------------------------------------------------ acos */

/* acos(x) = 2 atan(sqrt((1 - x)/(1 + x))): the quotient and its square root are dds (exact
 * residuals; sqrt is IEEE correctly rounded), atan_dd takes the head and the tail enters as
 * sl/(1 + sh^2). Relative error before the final rounding below 2^-58 (d) / 2^-32 (f):
 * bound 0.52 ulp. */
NM_T NM_PUB(nm_acos)(NM_T x)
{
    if (x != x) return x + x;
    if (x > NM_C(1.0) || x < NM_C(-1.0)) return (NM_T)NAN;
    if (x == NM_C(1.0)) return NM_C(0.0);
    if (x == NM_C(-1.0)) return NM_S(PI_HI);
    NM_T nh; NM_T nl; NM_T dh; NM_T dl; NM_T p; NM_T pe;
    NM_S(two_sum)(NM_C(1.0), -x, &nh, &nl);
    NM_S(two_sum)(NM_C(1.0), x, &dh, &dl);
    const NM_T wh = nh / dh;
    NM_S(two_prod)(wh, dh, &p, &pe);
    const NM_T wl = ((((nh - p) - pe) + nl) - wh * dl) / dh;
    const NM_T sh = NM_SQRT(wh);
    NM_S(two_prod)(sh, sh, &p, &pe);
    const NM_T sl = (((wh - p) - pe) + wl) / (NM_C(2.0) * sh);
    NM_T h; NM_T l;
    NM_S(atan_dd)(sh, &h, &l);
    l = l + sl / (NM_C(1.0) + sh * sh);
    return NM_C(2.0) * (h + l);
}

/* ------------------------------------------------------------------ ceil (fabs: nmath.h) */

NM_T NM_PUB(nm_ceil)(NM_T x)
{
    const NM_U u = NM_S(to_bits)(x);
    const NM_U bexp = (u >> NM_MANT) & NM_EXP_FIELD;
    const int ex = (int)bexp - NM_BIAS;
    if (ex == NM_BIAS + 1) return x + x; /* Inf, NaN (quieted) */
    if (ex >= NM_MANT) return x;         /* already an integer */
    if (ex < 0) {                        /* |x| < 1 */
        if (x > NM_C(0.0)) return NM_C(1.0);
        if (x < NM_C(0.0)) return NM_C(-0.0);
        return x;
    }
    const NM_U frac = NM_MANT_MASK >> ex;
    if ((u & frac) == 0u) return x;
    const NM_T t = NM_S(from_bits)(u & ~frac); /* truncated toward zero */
    return x > NM_C(0.0) ? t + NM_C(1.0) : t;
}

#undef NM_LEN
