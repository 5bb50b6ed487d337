/* numfmt.c -- repr(x) and format(x, ".Pg") of Python, from the exact decimal value of x.
 * See numfmt.h. */
#include "numfmt.h"

#include <stdint.h>

#define LIMBS 90          /* base-1e9 limbs: (2^55 + 1) 5^1076 has 769 digits */
#define DIGITS (LIMBS * 9)
#define BASE 1000000000u

/* a decimal d_0 d_1 ... d_{n-1} (no leading or trailing zero) times 10^(decpt - n) */
typedef struct {
    char d[DIGITS];
    int n, decpt;
} Dec;

static void big_mul(uint32_t *limb, int *len, uint32_t m)
{
    uint64_t carry = 0;
    int i;
    for (i = 0; i < *len; ++i) {
        uint64_t t = (uint64_t)limb[i] * m + carry;
        limb[i] = (uint32_t)(t % BASE);
        carry = t / BASE;
    }
    while (carry != 0 && *len < LIMBS) {
        limb[(*len)++] = (uint32_t)(carry % BASE);
        carry /= BASE;
    }
}

/* the exact decimal of m 2^e2 (m > 0, m < 2^56, -1076 <= e2 <= 972) */
static void exact(uint64_t m, int e2, Dec *out)
{
    uint32_t limb[LIMBS];
    int len = 0, i, j, k, dexp;
    while (m != 0) {
        limb[len++] = (uint32_t)(m % BASE);
        m /= BASE;
    }
    if (e2 >= 0) {
        for (k = e2; k > 0; k -= 29)
            big_mul(limb, &len, (uint32_t)1 << (k < 29 ? k : 29));
        dexp = 0;
    } else {   /* m 2^e2 = m 5^-e2 10^e2 */
        for (k = -e2; k > 0; k -= 13) {
            uint32_t p = 1;
            for (i = 0; i < (k < 13 ? k : 13); ++i)
                p *= 5u;
            big_mul(limb, &len, p);
        }
        dexp = e2;
    }
    /* digits, most significant first */
    out->n = 0;
    for (i = len - 1; i >= 0; --i) {
        uint32_t v = limb[i];
        char nine[9];
        for (j = 8; j >= 0; --j) {
            nine[j] = (char)('0' + v % 10u);
            v /= 10u;
        }
        for (j = 0; j < 9; ++j)
            if (out->n > 0 || nine[j] != '0')
                out->d[out->n++] = nine[j];
    }
    out->decpt = out->n + dexp;
    while (out->n > 1 && out->d[out->n - 1] == '0')
        --out->n;
}

/* sign of a - b for two positive decimals */
static int compare(const Dec *a, const Dec *b)
{
    int i, n;
    if (a->decpt != b->decpt)
        return a->decpt < b->decpt ? -1 : 1;
    n = a->n > b->n ? a->n : b->n;
    for (i = 0; i < n; ++i) {
        char x = i < a->n ? a->d[i] : '0', y = i < b->n ? b->d[i] : '0';
        if (x != y)
            return x < y ? -1 : 1;
    }
    return 0;
}

/* the first p digits of x, rounded up by one unit of the last if `up` (carrying) */
static void prefix(const Dec *x, int p, int up, Dec *out)
{
    int i;
    out->n = p < x->n ? p : x->n;
    out->decpt = x->decpt;
    for (i = 0; i < out->n; ++i)
        out->d[i] = x->d[i];
    for (i = out->n; up && i < p; ++i)
        out->d[out->n++] = '0';
    if (up) {
        for (i = out->n - 1; i >= 0 && out->d[i] == '9'; --i)
            out->d[i] = '0';
        if (i >= 0) {
            ++out->d[i];
        } else {
            out->d[0] = '1';
            out->n = 1;
            ++out->decpt;
        }
    }
    while (out->n > 1 && out->d[out->n - 1] == '0')
        --out->n;
}

/* how the digits of x past the first p compare with half a unit of the p-th: -1, 0, 1 */
static int past_half(const Dec *x, int p)
{
    int i;
    if (p >= x->n)
        return -1;
    if (x->d[p] != '5')
        return x->d[p] < '5' ? -1 : 1;
    for (i = p + 1; i < x->n; ++i)
        if (x->d[i] != '0')
            return 1;
    return 0;
}

/* x correctly rounded to p significant digits, ties to an even last digit */
static void round_to(const Dec *x, int p, Dec *out)
{
    int h = past_half(x, p);
    int up = h > 0 || (h == 0 && (x->d[p - 1] - '0') % 2 == 1);
    prefix(x, p, up, out);
}

typedef struct {
    char *out;
    size_t n, len;
} Text;

static void put(Text *t, char c)
{
    if (t->len + 1 < t->n)
        t->out[t->len] = c;
    ++t->len;
}

static void puts_(Text *t, const char *s)
{
    while (*s)
        put(t, *s++);
}

static size_t finish(Text *t)
{
    if (t->n > 0)
        t->out[t->len < t->n ? t->len : t->n - 1] = '\0';
    return t->len;
}

/* d.ddde+XX (at least two exponent digits) */
static void put_exponent_form(Text *t, const Dec *v)
{
    int i, e = v->decpt - 1;
    put(t, v->d[0]);
    if (v->n > 1) {
        put(t, '.');
        for (i = 1; i < v->n; ++i)
            put(t, v->d[i]);
    }
    put(t, 'e');
    put(t, e < 0 ? '-' : '+');
    e = e < 0 ? -e : e;
    /* |e| <= 324: two or three digits */
    if (e >= 100)
        put(t, (char)('0' + e / 100));
    put(t, (char)('0' + e / 10 % 10));
    put(t, (char)('0' + e % 10));
}

/* fixed notation; with ".0" when whole if dot0 */
static void put_fixed_form(Text *t, const Dec *v, int dot0)
{
    int i;
    if (v->decpt <= 0) {
        puts_(t, "0.");
        for (i = 0; i < -v->decpt; ++i)
            put(t, '0');
        for (i = 0; i < v->n; ++i)
            put(t, v->d[i]);
        return;
    }
    for (i = 0; i < v->n || i < v->decpt; ++i) {
        if (i == v->decpt)
            put(t, '.');
        put(t, i < v->n ? v->d[i] : '0');
    }
    if (v->n <= v->decpt && dot0)
        puts_(t, ".0");
}

typedef union {
    double d;
    uint64_t u;
} Bits;

/* Writes the sign and returns 1 if x was written whole (inf, nan, zero); else the exact
 * decimal of |x| and x = m 2^e2, with `narrow` set when the lower neighbour is nearer. */
static int split(double x, Text *t, int is_repr, Dec *v, uint64_t *m, int *e2, int *narrow)
{
    Bits b;
    int E;
    uint64_t f;
    b.d = x;
    if (x != x) {
        puts_(t, "nan");
        return 1;
    }
    if (b.u >> 63)
        put(t, '-');
    E = (int)((b.u >> 52) & 0x7ff);
    f = b.u & (((uint64_t)1 << 52) - 1);
    if (E == 0x7ff) {
        puts_(t, "inf");
        return 1;
    }
    if (E == 0 && f == 0) {
        puts_(t, is_repr ? "0.0" : "0");
        return 1;
    }
    *m = E == 0 ? f : f | ((uint64_t)1 << 52);
    *e2 = E == 0 ? -1074 : E - 1075;
    *narrow = f == 0 && E > 1;    /* a power of two: the lower neighbour is half as far */
    exact(*m, *e2, v);
    return 0;
}

size_t cf_fmt_repr(double x, char *out, size_t n)
{
    Text t;
    Dec v, lo, hi, down, up;
    uint64_t m = 0;
    int e2 = 0, narrow = 0, p, even;
    t.out = out;
    t.n = n;
    t.len = 0;
    if (split(x, &t, 1, &v, &m, &e2, &narrow))
        return finish(&t);
    /* the rounding interval: x's neighbours' midpoints, inclusive when m is even */
    exact(2 * m + 1, e2 - 1, &hi);
    if (narrow)
        exact(4 * m - 1, e2 - 2, &lo);
    else
        exact(2 * m - 1, e2 - 1, &lo);
    even = m % 2 == 0;
    for (p = 1; p < v.n; ++p) {
        int cd, cu, in_down, in_up;
        prefix(&v, p, 0, &down);
        prefix(&v, p, 1, &up);
        cd = compare(&down, &lo);
        cu = compare(&up, &hi);
        in_down = cd > 0 || (cd == 0 && even);
        in_up = cu < 0 || (cu == 0 && even);
        if (in_down && in_up) {
            int h = past_half(&v, p);
            if (h > 0 || (h == 0 && (v.d[p - 1] - '0') % 2 == 1))
                v = up;
            else
                v = down;
            break;
        }
        if (in_down || in_up) {
            v = in_down ? down : up;
            break;
        }
    }
    if (v.decpt > -4 && v.decpt <= 16)
        put_fixed_form(&t, &v, 1);
    else
        put_exponent_form(&t, &v);
    return finish(&t);
}

size_t cf_fmt_g(double x, int prec, char *out, size_t n)
{
    Text t;
    Dec v, r;
    uint64_t m = 0;
    int e2 = 0, narrow = 0, X;
    t.out = out;
    t.n = n;
    t.len = 0;
    prec = prec < 1 ? 1 : (prec > 17 ? 17 : prec);
    if (split(x, &t, 0, &v, &m, &e2, &narrow))
        return finish(&t);
    if (v.n > prec) {
        round_to(&v, prec, &r);
        v = r;
    }
    X = v.decpt - 1;
    if (X >= -4 && X < prec)
        put_fixed_form(&t, &v, 0);
    else
        put_exponent_form(&t, &v);
    return finish(&t);
}
