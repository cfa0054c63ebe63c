"""exp, log1p and cbrt from IEEE-754 basic operations: the same bits in Python, numpy and C.

The fixed-time law (eqs. 10, 15, 32-33) needs exp (the Gaussian nodes of eq. 10), log1p (the
logarithmic barrier, eq. 15) and cbrt (the exact backward-Euler step of eqs. 32-33). The C
library's functions differ between glibc, mingw's msvcrt/ucrt and others in the last bit, and
numpy's ``np.exp`` may use its own SIMD exponential; so a law evaluated with them gives other
floats on another platform or CPU. These functions use only operations IEEE-754 defines to be
correctly rounded (+, -, *, / in binary64, round to nearest even), comparisons, exact integer
operations on the bits and table look-ups, each in one written order, so that

* the scalar form (``exp``, ``log1p``, ``cbrt``: Python floats),
* the vectorised form (``exp_array``, ``log1p_array``, ``cbrt_array``, ``bind_exp``: elementwise
  numpy ufuncs, which round every element on its own, with no reduction), and
* the C form (``ftlm_native/common/ieee_math.h``: ``ftlm_exp``, ``ftlm_log1p``, ``ftlm_cbrt``,
  compiled with -ffp-contract=off and without excess precision)

give the same bits for every argument (``tests/test_ieee_math.py`` checks it on more than 10^6
arguments and the edge cases). No fused multiply-add, no libm call but ``math.frexp`` and
``math.ldexp`` in the scalar log1p and cbrt, which are exact where they are used (they split a
double into significand and exponent, and scale by a power of two to a normal result: no
rounding on any platform; faster in Python than taking the bits apart with ``struct``);
nothing from Python 3.11+ (``math.cbrt`` is 3.11+).

Accuracy (measured by the tests against correctly rounded values): faithful, i.e. less than
1 ulp from the exact value; exp and cbrt within 0.51 ulp (nearly correctly rounded), log1p
within 0.8 ulp (0.77 seen; the C library's log1p on Linux: 0.74). exp is monotone where tested
(consecutive doubles across every change of K and k, and through the subnormal range).

exp(x) (Tang's table method):
    K = round(x 128/ln 2) (by adding and subtracting 1.5 * 2^52), k = floor(K / 128), j = K mod 128;
    r = (x - K (ln 2/128)_hi) - K (ln 2/128)_lo  (Cody-Waite: the first product and difference exact);
    p = r + r^2 (((r/120 + 1/24) r + 1/6) r + 1/2)  (Taylor, |r| <= ln 2/256: error < 2^-60);
    y = T_j + (T_j p + t_j),  T_j + t_j = 2^(j/128) to 2^-106 (``EXP2_TABLE``, computed exactly);
    exp(x) = (y * 2^floor(k/2)) * 2^(k - floor(k/2)): the first product is exact, the second
    rounds once, so subnormal results are correctly rounded from y and underflow to +0 is
    exact (x <= -745.2 gives 0; results are monotone there). x is first clamped to [-746, 710]
    (exp(-746) rounds to 0, exp(710) overflows to inf), so -inf -> 0, +inf -> inf; NaN -> NaN
    (x + x: a signalling NaN comes back quieted).

log1p(x):
    1 + x = u + e exactly (two-sum); u = 2^k m with m in [sqrt(1/2), sqrt(2)) from u's bits
    (the scalar form: from frexp, the same k and m);
    f = m - 1 (exact), s = f/(2 + f), log(1 + f) = f - f^2/2 + s (f^2/2 + R(s^2)) with
    R(z) = sum_{n=1..11} 2 z^n/(2n + 1) (atanh series, |s| <= 0.172: error < 2^-60);
    log1p(x) = k ln2_hi + (f - (f^2/2 - (s (f^2/2 + R) + (k ln2_lo + e/u)))).
    log1p(-1) = -inf, x < -1 -> NaN, +-0 -> +-0, +inf -> +inf.

cbrt(x):
    |x| = 2^(3q) m with m in [1, 8) from the bits (subnormals first scaled by 2^54; the scalar
    form: from frexp, which splits subnormals too, to the same q and m);
    y0 from the bits (exponent / 3), two Newton steps y <- y - (y - m/y^2)/3 (relative error
    about 2e-5), y rounded to t with 17 significant bits (Veltkamp: v = (2^36 + 1) y,
    t = v - (v - y)) so that t^3 is exact; rho = (m - t^3)/t^3,
    cbrt(m) = t + t rho (1/3 - rho/9 + 5 rho^2/81 - 10 rho^3/243); cbrt(x) = sign(x) 2^q cbrt(m)
    (the product by 2^q exact). +-0, +-inf and NaN are returned as they are.
"""

from __future__ import annotations

import struct
from fractions import Fraction
from math import frexp, isqrt, ldexp

import numpy as np

__all__ = ["exp", "log1p", "cbrt", "exp_array", "log1p_array", "cbrt_array", "bind_exp",
           "EXP2_TABLE", "EXP_COEFFICIENTS", "LOG_COEFFICIENTS", "CBRT_COEFFICIENTS",
           "INV_LN2_128", "LN2_HI", "LN2_LO"]

_DOUBLE = struct.Struct("=d")
_INT64 = struct.Struct("=q")


def _bits(x: float) -> int:
    return _INT64.unpack(_DOUBLE.pack(x))[0]


def _from_bits(b: int) -> float:
    return _DOUBLE.unpack(_INT64.pack(b))[0]


# ---------------------------------------------------------------- constants (the C header repeats them)
INV_LN2_128 = float.fromhex("0x1.71547652b82fep+7")    # 128/ln 2, correctly rounded
LN2_HI = float.fromhex("0x1.62e42ff000000p-1")         # ln 2 to 32 significant bits: k LN2_HI is exact
LN2_LO = float.fromhex("-0x1.718432a1b0e26p-35")       # ln 2 - LN2_HI, correctly rounded
_LN2_128_HI = LN2_HI / 128.0                           # exact (a power of two)
_LN2_128_LO = LN2_LO / 128.0
_SHIFT = 6755399441055744.0                            # 1.5 * 2^52: x + _SHIFT rounds x to an integer
_SHIFT_BITS = _bits(_SHIFT)                            # its bits: + K for that integer K
_EXP_LOW = -746.0                                      # exp rounds to 0 below
_EXP_HIGH = 710.0                                      # exp overflows above
# (K + _K_OFFSET_1) >> 8 = floor(k/2) + 1023, (K + _K_OFFSET_2) >> 8 = k - floor(k/2) + 1023 (biased
# exponents of the two scale factors), from the bits of K + _SHIFT
_K_OFFSET_1 = 1023 * 256 - _SHIFT_BITS
_K_OFFSET_2 = 1023 * 256 + 128 - _SHIFT_BITS

EXP_COEFFICIENTS = tuple(float(Fraction(1, f)) for f in (2, 6, 24, 120))
"""1/2!, 1/3!, 1/4!, 1/5!, correctly rounded: exp(r) - 1 - r = r^2 (((c3 r + c2) r + c1) r + c0) (Horner)."""
LOG_COEFFICIENTS = tuple(float(Fraction(2, 2 * n + 1)) for n in range(1, 12))
"""2/3, 2/5, ..., 2/23, correctly rounded: R(z) = z (c0 + z (c1 + ... + z c10)) (Horner)."""
CBRT_COEFFICIENTS = tuple(float(c) for c in (Fraction(1, 3), Fraction(-1, 9), Fraction(5, 81),
                                               Fraction(-10, 243)))
"""(1 + rho)^(1/3) - 1 = rho (c0 + rho (c1 + rho (c2 + rho c3))) to rho^4, correctly rounded."""


def _exp2_table() -> tuple:
    """(T_j, t_j), j = 0..127: T_j = 2^(j/128) correctly rounded, t_j = 2^(j/128) - T_j correctly
    rounded, from v = floor(2^(j/128 + 120)) (seven integer square roots, exact); v differs from
    2^(j/128 + 120) by less than 1, far below t_j's last bit."""
    precision = 120
    table = []
    for j in range(128):
        v = 1 << (j + 128 * precision)
        for _ in range(7):
            v = isqrt(v)
        t_hi = v / (1 << precision)                     # int / int: correctly rounded
        table.append((t_hi, (v - int(t_hi * float(1 << precision))) / (1 << precision)))   # exact product
    return tuple(table)


EXP2_TABLE = _exp2_table()
_INF = float("inf")
_NAN = _from_bits(0x7FF8000000000000)                  # the default quiet NaN (ieee_math.h returns these bits)
_ONE_BITS = 0x3FF0000000000000
_SQRT_HALF_OFFSET = _ONE_BITS - _bits(float.fromhex("0x1.6a09e667f3bcdp-1"))   # carries when m >= sqrt 2
_SIGN = 1 << 63
_ABS = (1 << 63) - 1
_MIN_NORMAL_BITS = 0x0010000000000000
_TWO_54 = float.fromhex("0x1p54")
_TWO_53 = float.fromhex("0x1p53")
_TWO_M52 = float.fromhex("0x1p-52")
_SQRT_HALF = float.fromhex("0x1.6a09e667f3bcdp-1")      # sqrt(1/2) rounded: log1p's split point
_SPLIT_17 = float((1 << 36) + 1)                       # Veltkamp's splitter: t = y rounded to 17 bits

# ---------------------------------------------------------------- scalar forms


def exp(x: float) -> float:
    """e^x (module doc), faithfully rounded; the same bits as ``exp_array`` and ``ftlm_exp``."""
    if x != x:
        return x + x                                     # quieted, as the arithmetic of exp_array does
    if x < _EXP_LOW:
        x = _EXP_LOW
    elif x > _EXP_HIGH:
        x = _EXP_HIGH
    t = x * INV_LN2_128 + _SHIFT
    kf = t - _SHIFT
    r = (x - kf * _LN2_128_HI) - kf * _LN2_128_LO
    r2 = r * r
    c0, c1, c2, c3 = EXP_COEFFICIENTS
    p = r + (((c3 * r + c2) * r + c1) * r + c0) * r2
    tb = _bits(t)
    hi, lo = EXP2_TABLE[tb & 127]
    y = hi + (hi * p + lo)
    return (y * _from_bits(((tb + _K_OFFSET_1) >> 8) << 52)) * _from_bits(((tb + _K_OFFSET_2) >> 8) << 52)


def log1p(x: float) -> float:
    """log(1 + x) (module doc), faithfully rounded; the same bits as ``log1p_array`` and ``ftlm_log1p``."""
    if not x > -1.0:
        return -_INF if x == -1.0 else (x if x != x else _NAN)
    if x == _INF or x == 0.0:
        return x
    u = 1.0 + x
    xv = u - 1.0
    e = (1.0 - (u - xv)) + (x - xv)                     # 1 + x = u + e exactly
    m, k = frexp(u)                                     # u = m 2^k, m in [1/2, 1): exact
    if m < _SQRT_HALF:
        m = m + m                                       # m in [sqrt(1/2), sqrt 2): exact
        k -= 1
    f = m - 1.0
    s = f / (2.0 + f)
    z = s * s
    c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10 = LOG_COEFFICIENTS
    R = z * (c0 + z * (c1 + z * (c2 + z * (c3 + z * (c4 + z * (c5 + z * (c6 + z * (c7 + z * (c8 + z * (c9
                                                                                              + z * c10))))))))))
    hfsq = 0.5 * (f * f)
    kf = float(k)
    return kf * LN2_HI + (f - (hfsq - (s * (hfsq + R) + (kf * LN2_LO + e / u))))


def cbrt(x: float) -> float:
    """The real cube root (module doc), faithfully rounded; the same bits as ``cbrt_array`` and ``ftlm_cbrt``."""
    ax = abs(x)
    if not 0.0 < ax < _INF:
        return x                                        # +-0, +-inf, NaN as they are
    fr, e = frexp(ax)                                   # |x| = fr 2^e, fr in [1/2, 1), subnormals too: exact
    q, s = divmod(e - 1, 3)                             # s = 0, 1 or 2
    m = ldexp(fr, s + 1)                                # |x| / 2^(3q), in [1, 8): exact
    # y0: the bits of m less the bits of 1 (s 2^52 + (2 fr - 1) 2^52, fr 2^53 an integer),
    # divided by 3, as the bits of a number in [1, 2)
    y = 1.0 + (((s - 1) << 52) + int(fr * _TWO_53)) // 3 * _TWO_M52
    y = y - (y - m / (y * y)) / 3.0
    y = y - (y - m / (y * y)) / 3.0
    v = y * _SPLIT_17
    t = v - (v - y)                                     # y to 17 significant bits (Veltkamp)
    t3 = t * t * t
    rho = (m - t3) / t3
    c0, c1, c2, c3 = CBRT_COEFFICIENTS
    y = ldexp(t + t * (rho * (c0 + rho * (c1 + rho * (c2 + rho * c3)))), q)   # exact: the result is normal
    return -y if x < 0.0 else y


# ---------------------------------------------------------------- vectorised forms (numpy)

def _c(value, dtype=np.float64) -> np.ndarray:
    """A constant operand as a 0-d (or column) array: ufuncs convert Python scalars on every call."""
    return np.array(value, dtype=dtype)


_V_LOW, _V_HIGH, _V_INV, _V_SHIFT = _c(_EXP_LOW), _c(_EXP_HIGH), _c(INV_LN2_128), _c(_SHIFT)
_V_LN2_128_HI, _V_LN2_128_LO = _c(_LN2_128_HI), _c(_LN2_128_LO)
_V_EXP_C = tuple(_c(c) for c in EXP_COEFFICIENTS)
_V_TABLE = _c([[hi for hi, _ in EXP2_TABLE], [lo for _, lo in EXP2_TABLE]])   # (2, 128): T_j; t_j
_V_K_OFFSET_1, _V_K_OFFSET_2 = _c(_K_OFFSET_1, np.int64), _c(_K_OFFSET_2, np.int64)
_V_8, _V_52, _V_127 = _c(8, np.int64), _c(52, np.int64), _c(127, np.int64)


def bind_exp(x: np.ndarray, out: np.ndarray):
    """A function ``evaluate()`` writing exp(x) into ``out`` (the bits of ``exp`` elementwise),
    without allocation: ``x``, ``out`` float64 1-D contiguous arrays, read and written at each
    call (``out`` may be ``x``).

    x is clamped into both halves of one array of twice its length, so that the two Cody-Waite
    products (K (ln 2/128)_hi, K (ln 2/128)_lo) and the two scale factors are one call each over
    both halves, and T_j, t_j one take: the same operations on every element as ``exp``, so the
    same bits, in 28 calls instead of 32.

    Every step is one ufunc on contiguous 1-D arrays and 0-d constants (``out`` passed by
    position where numpy allows it: parsed faster than the keyword): for the few dozen elements
    of the law a call costs its overhead (about 0.5 us), and broadcast or strided operands cost
    several times that."""
    for name, a in (("x", x), ("out", out)):
        if not (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.ndim == 1 and a.flags.c_contiguous):
            raise ValueError(f"bind_exp: {name} must be a contiguous 1-D float64 array")
    if x.shape != out.shape:
        raise ValueError(f"bind_exp: x {x.shape} and out {out.shape} differ in shape")
    n = out.shape[0]
    m = 2 * n                                           # the doubled arrays: both halves
    xc, t, kf, a = (np.empty(m) for _ in range(4))
    r, r2, p = (np.empty(n) for _ in range(3))
    hl = np.empty((2, n))
    hi, lo = hl                                         # T_j, t_j (one take for both)
    t_bits = t.view(np.int64)
    e = np.empty(m, dtype=np.int64)                     # both scale factors' bits
    f = e.view(np.float64)
    f1, f2 = f[:n], f[n:]
    # the second halves compute K (ln 2/128)_lo and the bits of 2^(k - floor(k/2))
    ln2 = np.concatenate([np.full(n, _LN2_128_HI), np.full(n, _LN2_128_LO)])
    offsets = np.concatenate([np.full(n, _K_OFFSET_1, dtype=np.int64), np.full(n, _K_OFFSET_2, dtype=np.int64)])
    j = np.empty(n, dtype=np.int64)
    xc1, xc2, t_bits1, a1, a2 = xc[:n], xc[n:], t_bits[:n], a[:n], a[n:]
    c0, c1, c2, c3 = _V_EXP_C
    maximum, minimum, add, subtract, multiply = np.maximum, np.minimum, np.add, np.subtract, np.multiply
    take = _V_TABLE.take
    bitwise_and, right_shift, left_shift = np.bitwise_and, np.right_shift, np.left_shift

    def evaluate():
        maximum(x, _V_LOW, out=xc1)                     # x twice (maximum, minimum: out by keyword only)
        maximum(x, _V_LOW, out=xc2)
        minimum(xc, _V_HIGH, out=xc)
        multiply(xc, _V_INV, t)
        add(t, _V_SHIFT, t)                             # t = K + 1.5 * 2^52
        subtract(t, _V_SHIFT, kf)                       # K
        multiply(kf, ln2, a)                            # K (ln 2/128)_hi, K (ln 2/128)_lo
        subtract(xc1, a1, r)
        subtract(r, a2, r)                              # r
        multiply(r, r, r2)
        multiply(r, c3, p)
        add(p, c2, p)
        multiply(p, r, p)
        add(p, c1, p)
        multiply(p, r, p)
        add(p, c0, p)
        multiply(p, r2, p)
        add(p, r, p)                                    # p = r + r^2 (((c3 r + c2) r + c1) r + c0)
        bitwise_and(t_bits1, _V_127, j)                 # j = K mod 128
        take(j, 1, hl, "clip")                          # T_j, t_j
        multiply(p, hi, p)
        add(p, lo, p)
        add(p, hi, out)                                 # y = T + (T p + t)
        add(t_bits, offsets, e)
        right_shift(e, _V_8, e)
        left_shift(e, _V_52, e)                         # 2^floor(k/2), 2^(k - floor(k/2))
        multiply(out, f1, out)
        multiply(out, f2, out)
        return out

    return evaluate


def _flat(x) -> tuple:
    a = np.asarray(x, dtype=np.float64)
    return a, np.ascontiguousarray(a.reshape(-1))


def exp_array(x) -> np.ndarray:
    """exp elementwise (the bits of ``exp``), a new float64 array of x's shape."""
    a, flat = _flat(x)
    out = np.empty_like(flat)
    bind_exp(flat, out)()
    return out.reshape(a.shape)


def log1p_array(x) -> np.ndarray:
    """log1p elementwise (the bits of ``log1p``), a new float64 array of x's shape."""
    a, x = _flat(x)
    special = ~(x > -1.0) | (x == _INF) | (x == 0.0)
    xs = np.where(special, 1.0, x)                      # ordinary operands in the special places
    u = xs + 1.0
    xv = u - 1.0
    e = (1.0 - (u - xv)) + (xs - xv)
    ub = u.view(np.int64)
    k = ((ub + _SQRT_HALF_OFFSET) >> 52) - 1023
    f = (ub - (k << 52)).view(np.float64) - 1.0
    s = f / (2.0 + f)
    z = s * s
    c = LOG_COEFFICIENTS
    R = np.full_like(z, c[10])
    for i in range(9, -1, -1):
        R = c[i] + z * R
    R = z * R
    hfsq = 0.5 * (f * f)
    kf = k.astype(np.float64)
    out = kf * LN2_HI + (f - (hfsq - (s * (hfsq + R) + (kf * LN2_LO + e / u))))
    out = np.where(special, x, out)                      # +-0, +inf, NaN as they are
    out = np.where(x == -1.0, -_INF, out)
    out = np.where(x < -1.0, _NAN, out)
    return out.reshape(a.shape)


def cbrt_array(x) -> np.ndarray:
    """cbrt elementwise (the bits of ``cbrt``), a new float64 array of x's shape."""
    a, x = _flat(x)
    special = (x == 0.0) | ~np.isfinite(x)
    b = np.where(special, 1.0, x).view(np.int64)
    sign = b & np.int64(-_SIGN)                          # the sign bit (int64 -2^63)
    ab = b & np.int64(_ABS)
    subnormal = ab < _MIN_NORMAL_BITS
    scaled = (np.where(subnormal, ab.view(np.float64), 0.0) * _TWO_54).view(np.int64)   # only where subnormal
    ab = np.where(subnormal, scaled, ab)
    scale = np.where(subnormal, -18, 0)
    q = ((ab >> 52) - 1023) // 3
    mb = ab - ((3 * q) << 52)
    m = mb.view(np.float64)
    y = (_ONE_BITS + (mb - _ONE_BITS) // 3).view(np.float64)
    y = y - (y - m / (y * y)) / 3.0
    y = y - (y - m / (y * y)) / 3.0
    v = y * _SPLIT_17
    t = v - (v - y)
    t3 = t * t * t
    rho = (m - t3) / t3
    c0, c1, c2, c3 = CBRT_COEFFICIENTS
    y = (t + t * (rho * (c0 + rho * (c1 + rho * (c2 + rho * c3))))) * ((q + scale + 1023) << 52).view(np.float64)
    out = np.where(special, x, (y.view(np.int64) | sign).view(np.float64))
    return out.reshape(a.shape)
