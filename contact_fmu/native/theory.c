/* theory.c -- the branch (28a), (33) and its critical points (mirrors contact_fmu/theory.py).
 *
 * Hui et al. (2015), sections 3.3-3.7: the equilibrium branch G = W in the normalization
 * (27), (29a), its load- and displacement-controlled pull-off (dP^/da^ = 0, dd^/da^ = 0), the
 * zero-load radius (32) and the jump-in at first touch (d^ = 0).  Roots by cf_bracketed_root
 * from the brackets theory.py searches, evaluation for evaluation.  See theory.h.
 */
#include "theory.h"
#include "roots.h"

#include <math.h>

#define CF_PI 3.141592653589793  /* math.pi */
#define CF_BRACKET_TRIES 2000    /* theory.py's bracket searches give up after 2000 steps */

static int finite_nonneg(double w)
{
    return w - w == 0.0 && w >= 0.0;   /* math.isfinite(w) and w >= 0.0 */
}

int cf_branch(double a_hat, double omega, cf_Branch *out)
{
    double a = a_hat, w = omega, b, bP, bD, bphi, bL, sa, iL, gL;
    cf_HertzValues hv;
    int st;
    if (!finite_nonneg(w))
        return CF_BAD_OMEGA;
    if (!(0.0 < a && a < HUGE_VAL))
        return CF_BAD_A;
    b = w / a;
    st = cf_hertz_values(b, &hv);
    if (st != CF_OK)
        return st;
    if (b > 0.0) {
        bP = b * hv.dP_H;
        bD = b * hv.ddelta_H;
        bphi = b * hv.dphi;
        bL = b * hv.dLambda;
    } else {   /* the beta d/dbeta products vanish at beta = 0 (the derivatives diverge) */
        bP = bD = bphi = bL = 0.0;
    }
    sa = sqrt(a);
    iL = 1.0 / sqrt(hv.Lambda);
    gL = bL / hv.Lambda;
    out->P = hv.P_H * (a * a * a) - 2.0 * a * sa * iL;                               /* (28a) */
    out->dP = a * a * (3.0 * hv.P_H - bP) - sa * iL * (3.0 + gL);
    out->delta = 3.0 * a * a * hv.delta_H - 4.0 * hv.phi * sa * iL;                 /* (33) */
    out->ddelta = 3.0 * a * (2.0 * hv.delta_H - bD)
        - 2.0 * iL / sa * (hv.phi - 2.0 * bphi + hv.phi * gL);
    return CF_OK;
}

void cf_jkr_critical(cf_CriticalPoints *out)
{
    out->omega = 0.0;
    out->a0 = pow(4.0, 1.0 / 3.0);
    out->a_off = 1.0;
    out->P_off = -1.0;
    out->a_c = pow(3.0, -2.0 / 3.0);
    out->delta_c = -pow(3.0, 2.0 / 3.0);
    out->P_c = -5.0 / 9.0;
    out->a_in = pow(4.0 / 3.0, 2.0 / 3.0);
    out->P_in = -8.0 / 9.0;
}

/* One field of the branch at fixed omega, as a cf_Function (theory.py's lambdas). */
enum { FIELD_P, FIELD_DP, FIELD_DELTA, FIELD_DDELTA };
typedef struct BranchField {
    double w;
    int field;
} BranchField;

static int branch_field(void *ctx, double a, double *fx)
{
    const BranchField *bf = (const BranchField *)ctx;
    cf_Branch br;
    int st = cf_branch(a, bf->w, &br);
    if (st != CF_OK)
        return st;
    *fx = bf->field == FIELD_P ? br.P : bf->field == FIELD_DP ? br.dP
        : bf->field == FIELD_DELTA ? br.delta : br.ddelta;
    return CF_OK;
}

/* theory._root with f(lo), f(hi) known: an end where f is 0 is the root. */
static int root(cf_Function f, void *ctx, double lo, double hi, double flo, double fhi,
                double *x)
{
    if (flo == 0.0) {
        *x = lo;
        return CF_OK;
    }
    if (fhi == 0.0) {
        *x = hi;
        return CF_OK;
    }
    return cf_bracketed_root(f, ctx, lo, hi, flo, fhi, CF_ROOT_MAXITER, x);
}

/* theory._bracket_up: (x1, x2, f(x1), f(x2)) with f(x1) < 0 < f(x2), x1 >= lo, doubling from
 * the guess, for f increasing through its root above lo; f(x1) is evaluated here when
 * x1 = lo (theory._root's f(lo)), so the caller always gets both values. */
static int bracket_up(cf_Function f, void *ctx, double lo, double guess, double *x1,
                      double *x2, double *f1, double *f2)
{
    double y = lo > 0.0 ? lo * 1.5 : guess;
    double x = y > guess ? y : guess, fx, fl = 0.0;
    int k, st, have_f1 = 0;
    *x1 = lo;
    for (k = 0; k < CF_BRACKET_TRIES; ++k) {
        st = f(ctx, x, &fx);
        if (st != CF_OK)
            return st;
        if (fx > 0.0) {
            *x2 = x;
            *f2 = fx;
            if (!have_f1) {       /* theory._root evaluates f(lo) itself */
                st = f(ctx, lo, &fl);
                if (st != CF_OK)
                    return st;
            }
            *f1 = fl;
            return CF_OK;
        }
        *x1 = x;
        fl = fx;
        have_f1 = 1;
        x = 2.0 * x;
    }
    return CF_NO_BRACKET;
}

/* theory._bracket_sign: (lo, hi, f(lo), f(hi)) with f(lo) < 0 < f(hi) for f negative at small
 * and positive at large x, halving resp. doubling from the guess. */
static int bracket_sign(cf_Function f, void *ctx, double guess, double *lo, double *hi,
                        double *flo, double *fhi)
{
    double f0;
    int k, st;
    *lo = guess;
    st = f(ctx, guess, &f0);
    if (st != CF_OK)
        return st;
    *flo = f0;
    for (k = 0; k < CF_BRACKET_TRIES && !(*flo < 0.0); ++k) {
        *lo *= 0.5;
        st = f(ctx, *lo, flo);
        if (st != CF_OK)
            return st;
    }
    if (!(*flo < 0.0))
        return CF_NO_BRACKET;
    *hi = guess;
    *fhi = f0;
    for (k = 0; k < CF_BRACKET_TRIES && !(*fhi > 0.0); ++k) {
        *hi *= 2.0;
        st = f(ctx, *hi, fhi);
        if (st != CF_OK)
            return st;
    }
    if (!(*fhi > 0.0))
        return CF_NO_BRACKET;
    return CF_OK;
}

/* theory._guess: a^_off between JKR (1) and the liquid limit (2/3) sqrt(2/(pi omega)). */
static double guess_a_off(double w)
{
    return 1.0 / (1.0 + 1.5 * sqrt(0.5 * CF_PI * w));
}

static int minimum_of(double w, int field, double guess, double *a)
{
    BranchField bf;
    double lo, hi, flo, fhi;
    int st;
    bf.w = w;
    bf.field = field;
    st = bracket_sign(branch_field, &bf, guess, &lo, &hi, &flo, &fhi);
    if (st != CF_OK)
        return st;
    return root(branch_field, &bf, lo, hi, flo, fhi, a);
}

int cf_pull_off_load_control(double omega, double *a_off, double *P_off)
{
    cf_Branch br;
    double a;
    int st;
    if (!finite_nonneg(omega))
        return CF_BAD_OMEGA;
    if (omega == 0.0) {
        *a_off = 1.0;
        *P_off = -1.0;
        return CF_OK;
    }
    st = minimum_of(omega, FIELD_DP, guess_a_off(omega), &a);
    if (st == CF_OK)
        st = cf_branch(a, omega, &br);
    if (st != CF_OK)
        return st;
    *a_off = a;
    *P_off = br.P;
    return CF_OK;
}

int cf_pull_off_displacement_control(double omega, double *a_c, double *delta_c,
                                     double *P_c)
{
    cf_Branch br;
    double a;
    int st;
    if (!finite_nonneg(omega))
        return CF_BAD_OMEGA;
    if (omega == 0.0) {
        cf_CriticalPoints j;
        cf_jkr_critical(&j);
        *a_c = j.a_c;
        *delta_c = j.delta_c;
        *P_c = j.P_c;
        return CF_OK;
    }
    st = minimum_of(omega, FIELD_DDELTA, 0.48 * guess_a_off(omega), &a);
    if (st == CF_OK)
        st = cf_branch(a, omega, &br);
    if (st != CF_OK)
        return st;
    *a_c = a;
    *delta_c = br.delta;
    *P_c = br.P;
    return CF_OK;
}

/* The stable root above a_lo of one branch field, bracketed up from guess = factor a_lo. */
static int root_above(double w, int field, double a_lo, double factor, double *a)
{
    BranchField bf;
    double x1, x2, f1, f2;
    int st;
    bf.w = w;
    bf.field = field;
    st = bracket_up(branch_field, &bf, a_lo, factor * a_lo, &x1, &x2, &f1, &f2);
    if (st != CF_OK)
        return st;
    return root(branch_field, &bf, x1, x2, f1, f2, a);
}

int cf_zero_load_radius(double omega, double a_off, double *a0)
{
    double P_off;
    int st;
    if (!finite_nonneg(omega))
        return CF_BAD_OMEGA;
    if (omega == 0.0) {
        *a0 = pow(4.0, 1.0 / 3.0);
        return CF_OK;
    }
    if (a_off < 0.0) {
        st = cf_pull_off_load_control(omega, &a_off, &P_off);
        if (st != CF_OK)
            return st;
    }
    return root_above(omega, FIELD_P, a_off, 1.6, a0);
}

int cf_jump_in(double omega, double a_c, double *a_in, double *P_in)
{
    cf_Branch br;
    double d_c, P_c, a;
    int st;
    if (!finite_nonneg(omega))
        return CF_BAD_OMEGA;
    if (omega == 0.0) {
        *a_in = pow(4.0 / 3.0, 2.0 / 3.0);
        *P_in = -8.0 / 9.0;
        return CF_OK;
    }
    if (a_c < 0.0) {
        st = cf_pull_off_displacement_control(omega, &a_c, &d_c, &P_c);
        if (st != CF_OK)
            return st;
    }
    st = root_above(omega, FIELD_DELTA, a_c, 2.5, &a);
    if (st == CF_OK)
        st = cf_branch(a, omega, &br);
    if (st != CF_OK)
        return st;
    *a_in = a;
    *P_in = br.P;
    return CF_OK;
}

int cf_critical_points(double omega, cf_CriticalPoints *out)
{
    cf_CriticalPoints cp;
    int st;
    if (!finite_nonneg(omega))
        return CF_BAD_OMEGA;
    if (omega == 0.0) {
        cf_jkr_critical(out);
        return CF_OK;
    }
    cp.omega = omega;
    st = cf_pull_off_load_control(omega, &cp.a_off, &cp.P_off);
    if (st == CF_OK)
        st = cf_pull_off_displacement_control(omega, &cp.a_c, &cp.delta_c, &cp.P_c);
    if (st == CF_OK)
        st = cf_zero_load_radius(omega, cp.a_off, &cp.a0);
    if (st == CF_OK)
        st = cf_jump_in(omega, cp.a_c, &cp.a_in, &cp.P_in);
    if (st != CF_OK)
        return st;
    *out = cp;
    return CF_OK;
}
