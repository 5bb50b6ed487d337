/* energy.c -- work along the branch and energy released at jumps (mirrors
 * contact_fmu/law/energy.py; Hui et al. 2015, (2a), (18a), (28a), (33)).  See energy.h. */
#include "energy.h"

#include <math.h>

#define CF_PI 3.141592653589793  /* math.pi */
#define CF_MAX_PANELS 1e6        /* more panels than any accepted input needs: refused */

/* P_n(x) and P_{n-1}(x) by the three-term recurrence, and P_n'(x) (1 for n = 1). */
static double legendre(int n, double x, double *dp)
{
    double p0 = 1.0, p1 = x;
    int k;
    for (k = 2; k <= n; ++k) {
        double p2 = ((double)(2 * k - 1) * x * p1 - (double)(k - 1) * p0) / (double)k;
        p0 = p1;
        p1 = p2;
    }
    *dp = n > 1 ? (double)n * (x * p1 - p0) / (x * x - 1.0) : 1.0;
    return p1;
}

int cf_gauss_legendre(int n, double *x, double *w)
{
    double xs[CF_GL_MAX], ws[CF_GL_MAX];
    int i, j, it;
    if (n < 1 || n > CF_GL_MAX)
        return CF_BAD_ORDER;
    for (i = 1; i <= n; ++i) {
        double xi = cos(CF_PI * ((double)i - 0.25) / ((double)n + 0.5)), dp;
        for (it = 0; it < 100; ++it) {
            double p1 = legendre(n, xi, &dp);
            double dx = p1 / dp;
            xi -= dx;
            if (fabs(dx) <= 1e-16)
                break;
        }
        legendre(n, xi, &dp);
        xs[i - 1] = xi;
        ws[i - 1] = 2.0 / ((1.0 - xi * xi) * dp * dp);
    }
    /* ascending order, as Python's stable sorted(range(n), key=xs) */
    for (i = 0; i < n; ++i) {
        x[i] = xs[i];
        w[i] = ws[i];
    }
    for (i = 1; i < n; ++i) {
        double xv = x[i], wv = w[i];
        for (j = i; j > 0 && x[j - 1] > xv; --j) {
            x[j] = x[j - 1];
            w[j] = w[j - 1];
        }
        x[j] = xv;
        w[j] = wv;
    }
    return CF_OK;
}

int cf_branch_work(const cf_Kernel *k, double a1, double a2, double *work)
{
    double gx[12], gw[12], lo_a, hi_a, sign, ratio, panels, q, r, rho, total = 0.0, lo;
    int n_p, n, i, j, st;
    if (a1 == a2) {
        *work = 0.0;
        return CF_OK;
    }
    lo_a = a1 <= a2 ? a1 : a2;
    hi_a = a1 <= a2 ? a2 : a1;
    sign = a1 <= a2 ? 1.0 : -1.0;
    if (lo_a <= 0.0)
        lo_a = hi_a * 1e-7;     /* contribution below is O(1e-28) of the whole */
    ratio = hi_a / lo_a;
    panels = ceil(log(ratio) / log(1.25));
    if (!(panels <= CF_MAX_PANELS))      /* (the Python: OverflowError at inf, else no end) */
        return CF_BAD_A;
    n_p = panels < 1.0 ? 1 : (int)panels;
    q = pow(ratio, 1.0 / (double)n_p);
    r = q > 1.0 ? (q + 1.0) / (q - 1.0) : HUGE_VAL;
    rho = r < 1e150 ? r + sqrt(r * r - 1.0) : 1e150;
    n = (int)ceil(34.54 / (2.0 * log(rho)));   /* rho^(-2n) <= 1e-15 (ln 1e15 = 34.54) */
    n = n > 2 ? n : 2;
    n = n < 12 ? n : 12;
    st = cf_gauss_legendre(n, gx, gw);
    if (st != CF_OK)
        return st;
    lo = lo_a;
    for (i = 0; i < n_p; ++i) {
        double hi = i == n_p - 1 ? hi_a : lo_a * pow(q, (double)(i + 1));
        double c = 0.5 * (hi + lo), hw = 0.5 * (hi - lo), s = 0.0;
        for (j = 0; j < n; ++j) {
            cf_KernelValues v;
            st = cf_kernel_eval(k, c + hw * gx[j], &v);
            if (st != CF_OK)
                return st;
            s += gw[j] * v.P * v.dd;
        }
        total += hw * s;
        lo = hi;
    }
    *work = sign * total;
    return CF_OK;
}

/* One point of a jump at fixed input (energy._jump_point): G/W by (2a) with the compliance
 * C = 2 phi/a~ (18a) and the Hertz-like P_H = a~^3 Pbar_H, d_H = 3 a~^2 deltabar_H; out[0..5] =
 * (G/W, U_E - U_H, extra potential term, Pbar_H, deltabar_H, beta deltabar_H'). */
static int jump_point(const cf_Kernel *k, int kind, double X, double kk, double a,
                      double out[6])
{
    double f[8], Pb, Db, bD, phi, Lam, PH, dH, C, e, G, dd, extra;
    int st = cf_kernel_factors(k, a, f);
    if (st != CF_OK)
        return st;
    Pb = f[0];
    Db = f[2];
    bD = f[3];
    phi = f[4];
    Lam = f[6];
    PH = a * a * a * Pb;
    dH = 3.0 * a * a * Db;
    C = 2.0 * phi / a;                       /* (18a) normalized */
    if (kind == CF_DISPLACEMENT)
        e = (X - dH) / C;
    else if (kind == CF_LOAD)
        e = X - PH;
    else
        e = (kk * (X - dH) - PH) / (1.0 + kk * C);
    G = Lam * e * e / (4.0 * a * a * a);     /* (2a) */
    dd = dH + C * e;
    if (kind == CF_DISPLACEMENT)
        extra = 0.0;
    else if (kind == CF_LOAD)
        extra = -X * dd;
    else
        extra = 0.5 * kk * pow(X - dd, 2.0);
    out[0] = G;
    out[1] = PH * C * e + 0.5 * C * e * e;
    out[2] = extra;
    out[3] = Pb;
    out[4] = Db;
    out[5] = bD;
    return CF_OK;
}

int cf_jump_integral(const cf_Kernel *k, int kind, double X, double a_end, double kk,
                     double tail, int order, double ratio, double *out)
{
    double gx[CF_GL_MAX], gw[CF_GL_MAX], jp[6], a_t, body = 0.0, UH = 0.0, span;
    int n_p, i, j, st;
    a_t = a_end * tail;
    st = cf_gauss_legendre(order, gx, gw);
    if (st != CF_OK)
        return st;
    span = ceil(log(a_end / a_t) / log(ratio));
    if (!(span >= 0.0 && span <= CF_MAX_PANELS))
        return CF_BAD_A;
    n_p = (int)span;
    span = a_end / a_t;
    for (i = 0; i < n_p; ++i) {
        double lo = a_t * pow(span, (double)i / (double)n_p);
        double hi = i + 1 == n_p ? a_end : a_t * pow(span, (double)(i + 1) / (double)n_p);
        double c = 0.5 * (hi + lo), hw = 0.5 * (hi - lo), s = 0.0;
        for (j = 0; j < order; ++j) {
            double a = c + hw * gx[j];
            st = jump_point(k, kind, X, kk, a, jp);
            if (st != CF_OK)
                return st;
            s += gw[j] * (jp[0] - 1.0) * 4.0 * a;
        }
        body += hw * s;
    }
    /* the Hertz-like energy U_H(a_t) = int_0^a_t P_H dd_H, O(a_t^5) */
    for (j = 0; j < order; ++j) {
        double u = 0.5 * a_t * (gx[j] + 1.0);
        st = jump_point(k, kind, X, kk, u, jp);
        if (st != CF_OK)
            return st;
        UH += 0.5 * a_t * gw[j] * pow(u, 3.0) * jp[3] * 3.0 * u * (2.0 * jp[4] - jp[5]);
    }
    st = jump_point(k, kind, X, kk, a_t, jp);
    if (st != CF_OK)
        return st;
    *out = body + UH + jp[1] + jp[2] - 2.0 * a_t * a_t;
    return CF_OK;
}

int cf_jump_energy(const cf_Kernel *k, int mode, double kk, const cf_BranchEnd *end, int kind,
                   double *work, double *release, double *net)
{
    double R, Wk, sep;
    int st;
    if (kind == CF_JUMP_IN) {
        st = cf_jump_integral(k, mode, 0.0, end->a_in, kk, CF_JUMP_TAIL, 10, 2.0, &R);
        if (st != CF_OK)
            return st;
        R = -R;
        Wk = mode == CF_COMPLIANT ? -end->P_in * end->P_in / (2.0 * kk) : 0.0;
        *work = Wk;
        *release = R;
        *net = Wk - R;
        return CF_OK;
    }
    /* the pull-off releases the contact's own separation at fixed depth d_lo; at fixed z~
     * (compliant) also the spring energy P_lo^2/(2 k~), which is its work, so the net is
     * -(separation) without differencing two spring energies */
    st = cf_jump_integral(k, CF_DISPLACEMENT, end->d_lo, end->a_lo, kk, CF_JUMP_TAIL, 10, 2.0,
                          &sep);
    if (st != CF_OK)
        return st;
    if (mode == CF_COMPLIANT) {
        Wk = end->P_lo * end->P_lo / (2.0 * kk);
        *work = Wk;
        *release = Wk + sep;
        *net = -sep;
        return CF_OK;
    }
    *work = 0.0;
    *release = sep;
    *net = -sep;
    return CF_OK;
}
