/* The result CSV's numbers: each double as the shortest decimal text that reads back as the same
 * double (the digits of Python's repr, which fmpy writes), and blocks of rows as fmpy's CSV lines.
 *
 * The digits: Giulietti's "Schubfach" method, written for this project from the paper ("The
 * Schubfach way to render doubles", 2020). For v = c * 2^q, every decimal inside v's rounding
 * interval (the reals that read back as v) is a candidate; with k = floor(log10(width of the
 * interval)) the interval holds one or two integers s, s + 1 in units of 10^k and at most one
 * multiple of 10^(k+1), so the shortest candidate is that multiple if it lies inside, else the one of
 * s, s + 1 inside (both inside: the nearer to v, an exact tie to the even one, as repr does). The
 * interval's ends and v, in units of 10^k, are products with 10^-k rounded up to 126 bits (the
 * table in pow10_table.h, generated exactly by pow10_table.py), kept as floor with a sticky bit
 * ("round to odd"), which the paper proves decides every comparison here as exact arithmetic would.
 *
 * The spelling is the one the result files had when pyarrow formatted them (tests compare with
 * pyarrow): plain notation for decimal exponents -6 .. 9 ("0.000001", "123456789", "1" for 1.0,
 * "-0"), else "d.ddde+X" / "de-X" (no zero padding: "1e-7", "1e+10"), "nan" for every NaN,
 * "inf", "-inf".
 *
 * Plain C, no Python API: loaded with ctypes (ftlm_cosim.result_rows), which releases the GIL for
 * the call, so a block is formatted while the master's thread steps. Integer arithmetic only; the
 * shifts of negative int64 in pow10_table.h's logarithms are arithmetic on every compiler we build
 * with (gcc, clang, MSVC).
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "pow10_table.h"

/* the longest text: "-0.00000" and 17 digits (plain notation down to 1e-6; "-" 17 digits "." "e-308"
   is 24) */
#define FTLM_MAX_TEXT 25

static inline uint64_t mul_high(uint64_t a, uint64_t b, uint64_t *low)
{
#if defined(__SIZEOF_INT128__)
    unsigned __int128 p = (unsigned __int128)a * b;
    *low = (uint64_t)p;
    return (uint64_t)(p >> 64);
#else
    uint64_t a0 = (uint32_t)a, a1 = a >> 32, b0 = (uint32_t)b, b1 = b >> 32;
    uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
    uint64_t mid = (p00 >> 32) + (uint32_t)p01 + (uint32_t)p10;
    *low = (mid << 32) | (uint32_t)p00;
    return p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
#endif
}

/* g * cp / 2^127 rounded to odd (the floor, its lowest bit set when something is left over),
 * g = hi * 2^63 + lo, both halves and cp below 2^63. The product's lowest 64 bits are left out:
 * they hold the table's round-up (g is 10^-k plus less than one unit of its 126 bits, which adds
 * at most cp < 2^63 there), so a product that is exact with 10^-k itself, as at a tie between two
 * candidates (2^50 + 0.25), stays exact; counting those bits made such ties go to the odd digit
 * (tests/test_csv_text.py has them). */
static inline uint64_t scaled_round_odd(uint64_t hi, uint64_t lo, uint64_t cp)
{
    uint64_t y0, x0;
    uint64_t y1 = mul_high(hi, cp, &y0);   /* hi * cp = y1 * 2^64 + y0 */
    uint64_t x1 = mul_high(lo, cp, &x0);   /* lo * cp = x1 * 2^64 + x0, x1 < 2^62 */
    /* g * cp = y1 * 2^127 + ((y0 >> 1) + x1) * 2^64 + (bits below 2^64, left out) */
    uint64_t z = (y0 >> 1) + x1;           /* < 2^64: (y0 >> 1) < 2^63, x1 < 2^62 */
    uint64_t whole = y1 + (z >> 63);
    uint64_t rest = z & ((UINT64_C(1) << 63) - 1);
    (void)x0;
    return whole | (rest != 0);
}

/* the shortest decimal f * 10^e that reads back as the positive finite double of these bits */
static void shortest_decimal(uint64_t bits, uint64_t *f_out, int *e_out)
{
    const uint64_t hidden = UINT64_C(1) << 52;
    uint64_t fraction = bits & (hidden - 1);
    int biased = (int)(bits >> 52) & 0x7ff;
    uint64_t c;
    int q;
    if (biased != 0) {
        c = fraction | hidden;
        q = biased - 1075;
        /* an integer below 2^53: its own digits are the shortest (the interval is at most 1 wide) */
        if (q <= 0 && q >= -52 && (c & ((UINT64_C(1) << -q) - 1)) == 0) {
            *f_out = c >> -q;
            *e_out = 0;
            return;
        }
    } else {
        c = fraction;
        q = -1074;
    }
    /* in quarter units of 2^q: v = 4c, the interval's ends halfway to the neighbours; the one
       below a power of two is a quarter of the spacing away (the spacing halves there) */
    uint64_t cb = c << 2, cbr = cb + 2, cbl;
    int k;
    if (c != hidden || biased <= 1) {
        cbl = cb - 2;
        k = FLOOR_LOG10_POW2(q);
    } else {
        cbl = cb - 1;
        k = FLOOR_LOG10_3_4_POW2(q);
    }
    int h = q + FLOOR_LOG2_POW10(-k) + 2;
    uint64_t g_hi = POW10_G[k - FTLM_K_MIN][0], g_lo = POW10_G[k - FTLM_K_MIN][1];
    /* 4 v / 10^k and the ends, rounded to odd */
    uint64_t vb = scaled_round_odd(g_hi, g_lo, cb << h);
    uint64_t vbl = scaled_round_odd(g_hi, g_lo, cbl << h);
    uint64_t vbr = scaled_round_odd(g_hi, g_lo, cbr << h);
    /* an odd c's interval excludes its ends (they read back as the even neighbour) */
    uint64_t open = c & 1;
    uint64_t s = vb >> 2;
    /* the one multiple of 10 units the interval may hold (0 never: the lower end is above 0) */
    uint64_t s10 = s / 10 * 10, t10 = s10 + 10;
    int s10_in = vbl + open <= s10 << 2, t10_in = (t10 << 2) + open <= vbr;
    if (s10_in != t10_in) {
        *f_out = s10_in ? s10 : t10;
        *e_out = k;
        return;
    }
    uint64_t t = s + 1;
    int s_in = vbl + open <= s << 2, t_in = (t << 2) + open <= vbr;
    if (s_in != t_in) {
        *f_out = s_in ? s : t;
        *e_out = k;
        return;
    }
    /* both inside: the nearer to v (4v against 2(s + t)), a tie to the even one */
    int64_t side = (int64_t)(vb - ((s + t) << 1));
    *f_out = (side < 0 || (side == 0 && (s & 1) == 0)) ? s : t;
    *e_out = k;
}

static const char DIGIT_PAIRS[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

static const uint64_t POW10[] = {
    UINT64_C(1), UINT64_C(10), UINT64_C(100), UINT64_C(1000), UINT64_C(10000), UINT64_C(100000),
    UINT64_C(1000000), UINT64_C(10000000), UINT64_C(100000000), UINT64_C(1000000000),
    UINT64_C(10000000000), UINT64_C(100000000000), UINT64_C(1000000000000), UINT64_C(10000000000000),
    UINT64_C(100000000000000), UINT64_C(1000000000000000), UINT64_C(10000000000000000),
    UINT64_C(100000000000000000), UINT64_C(1000000000000000000)};

/* the number of decimal digits of 0 < f < 10^19: from its bit length (log10(2) ~ 1233 / 4096, low
   by at most one), then one comparison */
static inline int digit_count(uint64_t f)
{
#if defined(__GNUC__) || defined(__clang__)
    int bit_length = 64 - __builtin_clzll(f);
#else
    int bit_length = 0;
    for (uint64_t rest = f; rest; rest >>= 1)
        bit_length++;
#endif
    int n = (bit_length * 1233) >> 12;   /* floor(log10(2^(bit_length - 1))) + 1 or one less */
    return n + (f >= POW10[n]);
}

/* the n decimal digits of f (n = digit_count(f)) into out[0 .. n-1]: eight at a time in 32-bit
   arithmetic, two at a time from the table */
static inline void write_digits(uint64_t f, int n, char *out)
{
    char *p = out + n;
    while (f >= 100000000) {
        uint32_t eight = (uint32_t)(f % 100000000);
        f /= 100000000;
        uint32_t high = eight / 10000, low = eight % 10000;
        memcpy(p - 2, DIGIT_PAIRS + 2 * (low % 100), 2);
        memcpy(p - 4, DIGIT_PAIRS + 2 * (low / 100), 2);
        memcpy(p - 6, DIGIT_PAIRS + 2 * (high % 100), 2);
        memcpy(p - 8, DIGIT_PAIRS + 2 * (high / 100), 2);
        p -= 8;
    }
    uint32_t rest = (uint32_t)f;
    while (rest >= 100) {
        memcpy(p - 2, DIGIT_PAIRS + 2 * (rest % 100), 2);
        rest /= 100;
        p -= 2;
    }
    if (rest >= 10)
        memcpy(p - 2, DIGIT_PAIRS + 2 * rest, 2);
    else
        p[-1] = (char)('0' + rest);
}

/* the text of the double with these bits, as the result CSV spells it (see the top of this file);
   its length, at most FTLM_MAX_TEXT */
static inline size_t double_text(uint64_t bits, char *out)
{
    char *p = out;
    uint64_t magnitude = bits & ~(UINT64_C(1) << 63);
    if (magnitude >= UINT64_C(0x7ff0000000000000)) {
        if (magnitude > UINT64_C(0x7ff0000000000000)) {   /* NaN, whatever its sign and payload */
            memcpy(p, "nan", 3);
            return 3;
        }
        if (bits >> 63)
            *p++ = '-';
        memcpy(p, "inf", 3);
        return (size_t)(p - out) + 3;
    }
    if (bits >> 63)
        *p++ = '-';
    if (magnitude == 0) {
        *p++ = '0';
        return (size_t)(p - out);
    }
    uint64_t f;
    int e;
    shortest_decimal(magnitude, &f, &e);
    /* trailing zeros move into the exponent (the candidates carry up to 17 of them): 16, 8, 4, 2
       and 1 at a time, which removes any count of them up to 31 */
    if (f % 10 == 0) {
        if (f % UINT64_C(10000000000000000) == 0) { f /= UINT64_C(10000000000000000); e += 16; }
        if (f % 100000000 == 0) { f /= 100000000; e += 8; }
        if (f % 10000 == 0) { f /= 10000; e += 4; }
        if (f % 100 == 0) { f /= 100; e += 2; }
        if (f % 10 == 0) { f /= 10; e += 1; }
    }
    int n = digit_count(f);
    int x = e + n - 1;   /* the exponent of the first digit: v = d.ddd * 10^x */
    if (x >= -6 && x < 10) {
        if (x < 0) {                     /* 0.000ddd */
            p[0] = '0';
            p[1] = '.';
            memset(p + 2, '0', (size_t)(-x - 1));
            p += 1 - x;
            write_digits(f, n, p);
            p += n;
        } else if (x >= n - 1) {         /* ddd000, no point */
            write_digits(f, n, p);
            memset(p + n, '0', (size_t)(x - n + 1));
            p += x + 1;
        } else {                         /* dd.ddd: the digits one place on, the first x + 1 moved back */
            write_digits(f, n, p + 1);
            memmove(p, p + 1, (size_t)(x + 1));
            p[x + 1] = '.';
            p += n + 1;
        }
        return (size_t)(p - out);
    }
    write_digits(f, n, p + 1);           /* d.ddd: the first digit moved before the point */
    p[0] = p[1];
    if (n > 1) {
        p[1] = '.';
        p += n + 1;
    } else {
        p += 1;
    }
    *p++ = 'e';
    *p++ = x < 0 ? '-' : '+';
    int ax = x < 0 ? -x : x;
    if (ax >= 100) {
        *p++ = (char)('0' + ax / 100);
        memcpy(p, DIGIT_PAIRS + 2 * (ax % 100), 2);
        p += 2;
    } else if (ax >= 10) {
        memcpy(p, DIGIT_PAIRS + 2 * ax, 2);
        p += 2;
    } else {
        *p++ = (char)('0' + ax);
    }
    return (size_t)(p - out);
}

static inline uint64_t bits_of(double v)
{
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    return bits;
}

/* v's text as the result CSV spells it; its length, at most FTLM_MAX_TEXT */
size_t ftlm_double_text(double v, char *out)
{
    return double_text(bits_of(v), out);
}

/* n values' texts one after the other into out (room for FTLM_MAX_TEXT * n bytes); ends[i]: where the text
 * of values[i] ends. Returns the bytes written. */
size_t ftlm_double_texts(const double *values, size_t n, char *out, int64_t *ends)
{
    size_t at = 0;
    for (size_t i = 0; i < n; i++) {
        at += double_text(bits_of(values[i]), out + at);
        ends[i] = (int64_t)at;
    }
    return at;
}

/* The CSV lines of nrow rows of ncol columns: row r's value in column j is
 * values[r * row_stride + column_at[j]] (the writer's block as the loop recorded it, row by row,
 * column_at the recorded column of each output column; or columns one after the other: row_stride
 * 1, column_at[j] = j * nrow). Values separated by ",", each line ended by "\n", nothing quoted
 * (numbers have no comma, quote or line break).
 *
 * A column bit for bit equal to an earlier one over these rows (an input beside the output that
 * drives it, a constant, a column chosen twice) is formatted once per row and copied. scratch:
 * 3 * ncol int64 (the column each column repeats, or -1; where its text starts in the current
 * line; its length). capacity: the room at out, at least (FTLM_MAX_TEXT + 1) * ncol * nrow (each
 * value's text and its separator). Returns the bytes written, or -1 when the room is too small
 * (nothing written then).
 */
int64_t ftlm_csv_rows(const double *values, size_t nrow, ptrdiff_t row_stride, size_t ncol,
                      const int64_t *column_at, char *out, size_t capacity, int64_t *scratch)
{
    if (ncol == 0 || nrow == 0)
        return 0;
    if (capacity / (FTLM_MAX_TEXT + 1) / ncol < nrow)
        return -1;
    int64_t *same = scratch, *start = scratch + ncol, *length = scratch + 2 * ncol;
    for (size_t j = 0; j < ncol; j++) {
        same[j] = -1;
        for (size_t i = 0; i < j && same[j] < 0; i++) {
            if (same[i] >= 0)
                continue;
            size_t r = 0;   /* bits: -0 and 0 differ, NaN payloads too */
            while (r < nrow && bits_of(values[(ptrdiff_t)r * row_stride + column_at[i]]) ==
                               bits_of(values[(ptrdiff_t)r * row_stride + column_at[j]]))
                r++;
            if (r == nrow)
                same[j] = (int64_t)i;
        }
    }
    char *p = out;
    for (size_t r = 0; r < nrow; r++) {
        const double *row = values + (ptrdiff_t)r * row_stride;
        char *line = p;
        for (size_t j = 0; j < ncol; j++) {
            int64_t from = same[j];
            size_t len;
            if (from < 0) {
                len = double_text(bits_of(row[column_at[j]]), p);
            } else {
                len = (size_t)length[from];
                memcpy(p, line + start[from], len);
            }
            start[j] = p - line;
            length[j] = (int64_t)len;
            p += len;
            *p++ = ',';
        }
        p[-1] = '\n';
    }
    return (int64_t)(p - out);
}
