/*
 * exp, log1p and cbrt from IEEE-754 basic operations: the C form of ftlm_controller/ieee_math.py
 * (its module doc describes the algorithms and their accuracy). Every function repeats the
 * Python scalar form operation for operation, so that both give the same bits on every
 * platform: +, -, *, / in binary64 (round to nearest even), comparisons, exact integer
 * operations on the bits, table look-ups; no libm call, no fused multiply-add.
 *
 * Compile with -ffp-contract=off (gcc and clang contract a * b + c into an fma where the
 * target has one: aarch64, x86-64 with -mfma) and without -ffast-math; double arithmetic must
 * be evaluated in double (FLT_EVAL_METHOD 0: SSE2 on x86-64, aarch64; not the x87).
 * Plain C99: <float.h>, <stdint.h>, <string.h>.
 */
#ifndef FTLM_IEEE_MATH_H
#define FTLM_IEEE_MATH_H

#include <float.h>
#include <stdint.h>
#include <string.h>

#if !defined(FLT_EVAL_METHOD) || FLT_EVAL_METHOD != 0
#error "ieee_math.h: double arithmetic with excess precision (FLT_EVAL_METHOD != 0) would give other bits"
#endif

static inline uint64_t ftlm_bits(double x) {
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

static inline double ftlm_from_bits(uint64_t b) {
    double x;
    memcpy(&x, &b, sizeof x);
    return x;
}

/* 128/ln 2; ln 2 to 32 significant bits (k LN2_HI exact) and the rest; ieee_math.py's constants */
#define FTLM_INV_LN2_128 0x1.71547652b82fep+7
#define FTLM_LN2_HI 0x1.62e42ff000000p-1
#define FTLM_LN2_LO -0x1.718432a1b0e26p-35
#define FTLM_EXP_SHIFT 0x1.8p+52                           /* x + 1.5 * 2^52 rounds x to an integer */

/* (T_j, t_j): 2^(j/128) correctly rounded and the rest (ieee_math.EXP2_TABLE, computed there in
   exact integer arithmetic; tests/test_ieee_math.py checks every entry against it) */
static const double FTLM_EXP2_TABLE[128][2] = {
    {0x1.0000000000000p+0, 0x0.0p+0},
    {0x1.0163da9fb3335p+0, 0x1.b61299ab8cdb7p-54},
    {0x1.02c9a3e778061p+0, -0x1.19083535b085dp-56},
    {0x1.04315e86e7f85p+0, -0x1.0a31c1977c96ep-54},
    {0x1.059b0d3158574p+0, 0x1.d73e2a475b465p-55},
    {0x1.0706b29ddf6dep+0, -0x1.c91dfe2b13c27p-55},
    {0x1.0874518759bc8p+0, 0x1.186be4bb284ffp-57},
    {0x1.09e3ecac6f383p+0, 0x1.1487818316136p-54},
    {0x1.0b5586cf9890fp+0, 0x1.8a62e4adc610bp-54},
    {0x1.0cc922b7247f7p+0, 0x1.01edc16e24f71p-54},
    {0x1.0e3ec32d3d1a2p+0, 0x1.03a1727c57b53p-59},
    {0x1.0fb66affed31bp+0, -0x1.b9bedc44ebd7bp-57},
    {0x1.11301d0125b51p+0, -0x1.6c51039449b3ap-54},
    {0x1.12abdc06c31ccp+0, -0x1.1b514b36ca5c7p-58},
    {0x1.1429aaea92de0p+0, -0x1.32fbf9af1369ep-54},
    {0x1.15a98c8a58e51p+0, 0x1.2406ab9eeab0ap-55},
    {0x1.172b83c7d517bp+0, -0x1.19041b9d78a76p-55},
    {0x1.18af9388c8deap+0, -0x1.11023d1970f6cp-54},
    {0x1.1a35beb6fcb75p+0, 0x1.e5b4c7b4968e4p-55},
    {0x1.1bbe084045cd4p+0, -0x1.95386352ef607p-54},
    {0x1.1d4873168b9aap+0, 0x1.e016e00a2643cp-54},
    {0x1.1ed5022fcd91dp+0, -0x1.1df98027bb78cp-54},
    {0x1.2063b88628cd6p+0, 0x1.dc775814a8495p-55},
    {0x1.21f49917ddc96p+0, 0x1.2a97e9494a5eep-55},
    {0x1.2387a6e756238p+0, 0x1.9b07eb6c70573p-54},
    {0x1.251ce4fb2a63fp+0, 0x1.ac155bef4f4a4p-55},
    {0x1.26b4565e27cddp+0, 0x1.2bd339940e9d9p-55},
    {0x1.284dfe1f56381p+0, -0x1.a4c3a8c3f0d7ep-54},
    {0x1.29e9df51fdee1p+0, 0x1.612e8afad1255p-55},
    {0x1.2b87fd0dad990p+0, -0x1.10adcd6381aa4p-59},
    {0x1.2d285a6e4030bp+0, 0x1.0024754db41d5p-54},
    {0x1.2ecafa93e2f56p+0, 0x1.1ca0f45d52383p-56},
    {0x1.306fe0a31b715p+0, 0x1.6f46ad23182e4p-55},
    {0x1.32170fc4cd831p+0, 0x1.a9ce78e18047cp-55},
    {0x1.33c08b26416ffp+0, 0x1.32721843659a6p-54},
    {0x1.356c55f929ff1p+0, -0x1.b5cee5c4e4628p-55},
    {0x1.371a7373aa9cbp+0, -0x1.63aeabf42eae2p-54},
    {0x1.38cae6d05d866p+0, -0x1.e958d3c9904bdp-54},
    {0x1.3a7db34e59ff7p+0, -0x1.5e436d661f5e3p-56},
    {0x1.3c32dc313a8e5p+0, -0x1.efff8375d29c3p-54},
    {0x1.3dea64c123422p+0, 0x1.ada0911f09ebcp-55},
    {0x1.3fa4504ac801cp+0, -0x1.7d023f956f9f3p-54},
    {0x1.4160a21f72e2ap+0, -0x1.ef3691c309278p-58},
    {0x1.431f5d950a897p+0, -0x1.1c7dde35f7999p-55},
    {0x1.44e086061892dp+0, 0x1.89b7a04ef80d0p-59},
    {0x1.46a41ed1d0057p+0, 0x1.c944bd1648a76p-54},
    {0x1.486a2b5c13cd0p+0, 0x1.3c1a3b69062f0p-56},
    {0x1.4a32af0d7d3dep+0, 0x1.9cb62f3d1be56p-54},
    {0x1.4bfdad5362a27p+0, 0x1.d4397afec42e2p-56},
    {0x1.4dcb299fddd0dp+0, 0x1.8ecdbbc6a7833p-54},
    {0x1.4f9b2769d2ca7p+0, -0x1.4b309d25957e3p-54},
    {0x1.516daa2cf6642p+0, -0x1.f768569bd93efp-55},
    {0x1.5342b569d4f82p+0, -0x1.07abe1db13cadp-55},
    {0x1.551a4ca5d920fp+0, -0x1.d689cefede59bp-55},
    {0x1.56f4736b527dap+0, 0x1.9bb2c011d93adp-54},
    {0x1.58d12d497c7fdp+0, 0x1.295e15b9a1de8p-55},
    {0x1.5ab07dd485429p+0, 0x1.6324c054647adp-54},
    {0x1.5c9268a5946b7p+0, 0x1.c4b1b816986a2p-60},
    {0x1.5e76f15ad2148p+0, 0x1.ba6f93080e65ep-54},
    {0x1.605e1b976dc09p+0, -0x1.3e2429b56de47p-54},
    {0x1.6247eb03a5585p+0, -0x1.383c17e40b497p-54},
    {0x1.6434634ccc320p+0, -0x1.c483c759d8933p-55},
    {0x1.6623882552225p+0, -0x1.bb60987591c34p-54},
    {0x1.68155d44ca973p+0, 0x1.038ae44f73e65p-57},
    {0x1.6a09e667f3bcdp+0, -0x1.bdd3413b26456p-54},
    {0x1.6c012750bdabfp+0, -0x1.2895667ff0b0dp-56},
    {0x1.6dfb23c651a2fp+0, -0x1.bbe3a683c88abp-57},
    {0x1.6ff7df9519484p+0, -0x1.83c0f25860ef6p-55},
    {0x1.71f75e8ec5f74p+0, -0x1.16e4786887a99p-55},
    {0x1.73f9a48a58174p+0, -0x1.0a8d96c65d53cp-54},
    {0x1.75feb564267c9p+0, -0x1.0245957316dd3p-54},
    {0x1.780694fde5d3fp+0, 0x1.866b80a02162dp-54},
    {0x1.7a11473eb0187p+0, -0x1.41577ee04992fp-55},
    {0x1.7c1ed0130c132p+0, 0x1.f124cd1164dd6p-54},
    {0x1.7e2f336cf4e62p+0, 0x1.05d02ba15797ep-56},
    {0x1.80427543e1a12p+0, -0x1.27c86626d972bp-54},
    {0x1.82589994cce13p+0, -0x1.d4c1dd41532d8p-54},
    {0x1.8471a4623c7adp+0, -0x1.8d684a341cdfbp-55},
    {0x1.868d99b4492edp+0, -0x1.fc6f89bd4f6bap-54},
    {0x1.88ac7d98a6699p+0, 0x1.994c2f37cb53ap-54},
    {0x1.8ace5422aa0dbp+0, 0x1.6e9f156864b27p-54},
    {0x1.8cf3216b5448cp+0, -0x1.0d55e32e9e3aap-56},
    {0x1.8f1ae99157736p+0, 0x1.5cc13a2e3976cp-55},
    {0x1.9145b0b91ffc6p+0, -0x1.dd6792e582524p-54},
    {0x1.93737b0cdc5e5p+0, -0x1.75fc781b57ebcp-57},
    {0x1.95a44cbc8520fp+0, -0x1.64b7c96a5f039p-56},
    {0x1.97d829fde4e50p+0, -0x1.d185b7c1b85d1p-54},
    {0x1.9a0f170ca07bap+0, -0x1.173bd91cee632p-54},
    {0x1.9c49182a3f090p+0, 0x1.c7c46b071f2bep-56},
    {0x1.9e86319e32323p+0, 0x1.824ca78e64c6ep-56},
    {0x1.a0c667b5de565p+0, -0x1.359495d1cd533p-54},
    {0x1.a309bec4a2d33p+0, 0x1.6305c7ddc36abp-54},
    {0x1.a5503b23e255dp+0, -0x1.d2f6edb8d41e1p-54},
    {0x1.a799e1330b358p+0, 0x1.bcb7ecac563c7p-54},
    {0x1.a9e6b5579fdbfp+0, 0x1.0fac90ef7fd31p-54},
    {0x1.ac36bbfd3f37ap+0, -0x1.f9234cae76cd0p-55},
    {0x1.ae89f995ad3adp+0, 0x1.7a1cd345dcc81p-54},
    {0x1.b0e07298db666p+0, -0x1.bdef54c80e425p-54},
    {0x1.b33a2b84f15fbp+0, -0x1.2805e3084d708p-57},
    {0x1.b59728de5593ap+0, -0x1.c71dfbbba6de3p-54},
    {0x1.b7f76f2fb5e47p+0, -0x1.5584f7e54ac3bp-56},
    {0x1.ba5b030a1064ap+0, -0x1.efcd30e54292ep-54},
    {0x1.bcc1e904bc1d2p+0, 0x1.23dd07a2d9e84p-55},
    {0x1.bf2c25bd71e09p+0, -0x1.efdca3f6b9c73p-54},
    {0x1.c199bdd85529cp+0, 0x1.11065895048ddp-55},
    {0x1.c40ab5fffd07ap+0, 0x1.b4537e083c60ap-54},
    {0x1.c67f12e57d14bp+0, 0x1.2884dff483cadp-54},
    {0x1.c8f6d9406e7b5p+0, 0x1.1acbc48805c44p-56},
    {0x1.cb720dcef9069p+0, 0x1.503cbd1e949dbp-56},
    {0x1.cdf0b555dc3fap+0, -0x1.dd83b53829d72p-55},
    {0x1.d072d4a07897cp+0, -0x1.cbc3743797a9cp-54},
    {0x1.d2f87080d89f2p+0, -0x1.d487b719d8578p-54},
    {0x1.d5818dcfba487p+0, 0x1.2ed02d75b3707p-55},
    {0x1.d80e316c98398p+0, -0x1.11ec18beddfe8p-54},
    {0x1.da9e603db3285p+0, 0x1.c2300696db532p-54},
    {0x1.dd321f301b460p+0, 0x1.2da5778f018c3p-54},
    {0x1.dfc97337b9b5fp+0, -0x1.1a5cd4f184b5cp-54},
    {0x1.e264614f5a129p+0, -0x1.7b627817a1496p-54},
    {0x1.e502ee78b3ff6p+0, 0x1.39e8980a9cc8fp-55},
    {0x1.e7a51fbc74c83p+0, 0x1.2d522ca0c8de2p-54},
    {0x1.ea4afa2a490dap+0, -0x1.e9c23179c2893p-54},
    {0x1.ecf482d8e67f1p+0, -0x1.c93f3b411ad8cp-54},
    {0x1.efa1bee615a27p+0, 0x1.dc7f486a4b6b0p-54},
    {0x1.f252b376bba97p+0, 0x1.3a1a5bf0d8e43p-54},
    {0x1.f50765b6e4540p+0, 0x1.9d3e12dd8a18bp-54},
    {0x1.f7bfdad9cbe14p+0, -0x1.dbb12d006350ap-54},
    {0x1.fa7c1819e90d8p+0, 0x1.74853f3a5931ep-55},
    {0x1.fd3c22b8f71f1p+0, 0x1.2eb74966579e7p-57}
};

/* e^x: ieee_math.exp, operation for operation */
static inline double ftlm_exp(double x) {
    const double c0 = 0x1.0000000000000p-1, c1 = 0x1.5555555555555p-3, c2 = 0x1.5555555555555p-5,
                 c3 = 0x1.1111111111111p-7;           /* 1/2!, 1/3!, 1/4!, 1/5!: EXP_COEFFICIENTS */
    const double ln2_128_hi = FTLM_LN2_HI / 128.0, ln2_128_lo = FTLM_LN2_LO / 128.0;
    const uint64_t shift_bits = 0x4338000000000000u;     /* the bits of FTLM_EXP_SHIFT */
    double t, kf, r, r2, p, hi, lo, y;
    uint64_t tb;
    if (x != x) return x + x;                            /* quieted, as ieee_math.exp */
    if (x < -746.0) x = -746.0;                          /* exp rounds to 0 below */
    else if (x > 710.0) x = 710.0;                       /* and overflows above */
    t = x * FTLM_INV_LN2_128 + FTLM_EXP_SHIFT;           /* K + 1.5 * 2^52, K = round(x 128/ln 2) */
    kf = t - FTLM_EXP_SHIFT;
    r = (x - kf * ln2_128_hi) - kf * ln2_128_lo;
    r2 = r * r;
    p = r + (((c3 * r + c2) * r + c1) * r + c0) * r2;
    tb = ftlm_bits(t);
    hi = FTLM_EXP2_TABLE[tb & 127u][0];
    lo = FTLM_EXP2_TABLE[tb & 127u][1];
    y = hi + (hi * p + lo);
    /* 2^k = 2^floor(k/2) 2^(k - floor(k/2)), k = floor(K/128): the first product is exact, the
       second rounds once (subnormal results) */
    return (y * ftlm_from_bits(((tb - shift_bits + 1023u * 256u) >> 8) << 52))
           * ftlm_from_bits(((tb - shift_bits + 1023u * 256u + 128u) >> 8) << 52);
}

/* log(1 + x): ieee_math.log1p, operation for operation */
static inline double ftlm_log1p(double x) {
    static const double c[11] = {              /* 2/3, 2/5, ..., 2/23: LOG_COEFFICIENTS */
        0x1.5555555555555p-1, 0x1.999999999999ap-2, 0x1.2492492492492p-2, 0x1.c71c71c71c71cp-3,
        0x1.745d1745d1746p-3, 0x1.3b13b13b13b14p-3, 0x1.1111111111111p-3, 0x1.e1e1e1e1e1e1ep-4,
        0x1.af286bca1af28p-4, 0x1.8618618618618p-4, 0x1.642c8590b2164p-4};
    const uint64_t one_bits = 0x3ff0000000000000u, sqrt_half_bits = 0x3fe6a09e667f3bcdu;
    double u, xv, e, f, s, z, R, hfsq, kf;
    uint64_t ub;
    int64_t k;
    int i;
    if (!(x > -1.0)) {                                   /* -1 -> -inf, NaN as it is, < -1 -> the default NaN */
        if (x == -1.0) return ftlm_from_bits(0xfff0000000000000u);
        return x != x ? x : ftlm_from_bits(0x7ff8000000000000u);
    }
    if (x == ftlm_from_bits(0x7ff0000000000000u) || x == 0.0) return x;
    u = 1.0 + x;
    xv = u - 1.0;
    e = (1.0 - (u - xv)) + (x - xv);                     /* 1 + x = u + e exactly */
    ub = ftlm_bits(u);
    k = (int64_t)((ub + (one_bits - sqrt_half_bits)) >> 52) - 1023;
    f = ftlm_from_bits(ub - ((uint64_t)k << 52)) - 1.0;   /* u = 2^k (1 + f), 1 + f in [sqrt(1/2), sqrt 2) */
    s = f / (2.0 + f);
    z = s * s;
    R = c[10];
    for (i = 9; i >= 0; i--) R = c[i] + z * R;
    R = z * R;
    hfsq = 0.5 * (f * f);
    kf = (double)k;
    return kf * FTLM_LN2_HI + (f - (hfsq - (s * (hfsq + R) + (kf * FTLM_LN2_LO + e / u))));
}

/* the real cube root: ieee_math.cbrt, operation for operation */
static inline double ftlm_cbrt(double x) {
    const double c0 = 0x1.5555555555555p-2, c1 = -0x1.c71c71c71c71cp-4, c2 = 0x1.f9add3c0ca458p-5,
                 c3 = -0x1.511e8d2b3183bp-5;          /* 1/3, -1/9, 5/81, -10/243: CBRT_COEFFICIENTS */
    const uint64_t one_bits = 0x3ff0000000000000u;
    uint64_t ab, mb;
    int64_t q, scale = 0;
    double m, y, v, t, t3, rho;
    if (x == 0.0 || x != x || x == ftlm_from_bits(0x7ff0000000000000u) || x == ftlm_from_bits(0xfff0000000000000u))
        return x;
    ab = ftlm_bits(x) & 0x7fffffffffffffffu;
    if (ab < 0x0010000000000000u) {                      /* subnormal: 2^54 |x| is normal, cbrt(2^54) = 2^18 */
        ab = ftlm_bits(ftlm_from_bits(ab) * 0x1p54);
        scale = -18;
    }
    q = ((int64_t)(ab >> 52) - 1023 + 1200) / 3 - 400;   /* floor((E - 1023) / 3), numerator > 0 */
    mb = ab - ((uint64_t)(3 * q) << 52);
    m = ftlm_from_bits(mb);                              /* in [1, 8) */
    y = ftlm_from_bits(one_bits + (mb - one_bits) / 3u);
    y = y - (y - m / (y * y)) / 3.0;
    y = y - (y - m / (y * y)) / 3.0;
    v = y * 0x1.000000001p+36;                           /* (2^36 + 1) y: Veltkamp's split */
    t = v - (v - y);                                     /* y to 17 significant bits */
    t3 = t * t * t;                                      /* exact */
    rho = (m - t3) / t3;
    y = (t + t * (rho * (c0 + rho * (c1 + rho * (c2 + rho * c3))))) * ftlm_from_bits((uint64_t)(q + scale + 1023) << 52);
    return x < 0.0 ? -y : y;
}

#endif
