/* kernel.c -- the law's branch at one radius, its control inputs, roots on it and its end
 * (mirrors contact_fmu/law/kernel.py; Hui et al. 2015, (28a), (33), (3b,c)).  See kernel.h.
 */
#include "kernel.h"
#include "roots.h"

#include <math.h>

/* 2^-511: below it a~^2 is subnormal (< DBL_MIN = 2^-1022); kernel.py's SQRT_DBL_MIN */
#define CF_SQRT_DBL_MIN 0x1p-511

void cf_kernel_init(cf_Kernel *k, double w, int adhesive, int jkr)
{
    k->w = w;
    k->adhesive = adhesive != 0;
    k->jkr = jkr != 0;
    k->cA = adhesive ? 2.0 : 0.0;
    k->cD = adhesive ? 3.0 : 1.0;
    k->cB = adhesive ? 4.0 : 0.0;
}

int cf_kernel_factors(const cf_Kernel *k, double a, double out[8])
{
    cf_HertzValues hv;
    double b;
    int st;
    if (k->jkr) {
        out[0] = 1.0; out[1] = 0.0; out[2] = 1.0; out[3] = 0.0;
        out[4] = 1.0; out[5] = 0.0; out[6] = 1.0; out[7] = 0.0;
        return CF_OK;
    }
    b = k->w / a;
    st = cf_hertz_values(b, &hv);
    if (st != CF_OK)
        return st;
    out[0] = hv.P_H;
    out[2] = hv.delta_H;
    out[4] = hv.phi;
    out[6] = hv.Lambda;
    if (b > 0.0) {
        out[1] = b * hv.dP_H;
        out[3] = b * hv.ddelta_H;
        out[5] = b * hv.dphi;
        out[7] = b * hv.dLambda;
    } else {
        out[1] = out[3] = out[5] = out[7] = 0.0;
    }
    return CF_OK;
}

/* (28a), (33) in the kernel's units, with dbeta/da~ = -beta/a~:
 * dP~/da~ = a~^2 (3 Pbar_H - beta Pbar_H')
 *           - c_A/2 a~^(1/2) Lambda^(-1/2) (3 + beta Lambda'/Lambda),
 * dd~/da~ = c_D a~ (2 deltabar_H - beta deltabar_H')
 *           - c_B/2 Lambda^(-1/2) a~^(-1/2) (phi - 2 beta phi' + phi beta Lambda'/Lambda). */
int cf_kernel_eval(const cf_Kernel *k, double a, cf_KernelValues *out)
{
    double cA = k->cA, cD = k->cD, cB = k->cB, sa = sqrt(a), b, bP, bD, bphi, gL, iL;
    cf_HertzValues hv;
    int st;
    if (k->jkr) {
        out->P = a * a * a - cA * a * sa;
        out->dP = 3.0 * a * a - 1.5 * cA * sa;
        out->d = cD * a * a - cB * sa;
        out->dd = 2.0 * cD * a - 0.5 * cB / sa;
        return CF_OK;
    }
    b = k->w / a;
    st = cf_hertz_values(b, &hv);
    if (st != CF_OK)
        return st;
    if (b > 0.0) {
        bP = b * hv.dP_H;
        bD = b * hv.ddelta_H;
        bphi = b * hv.dphi;
        gL = b * hv.dLambda / hv.Lambda;
    } else {   /* the beta d/dbeta products vanish at beta = 0 (the derivatives diverge) */
        bP = bD = bphi = gL = 0.0;
    }
    iL = 1.0 / sqrt(hv.Lambda);
    if (a < CF_SQRT_DBL_MIN) {
        /* a~^2 would be subnormal (a~ < 2^-511; W = 0 at tiny inputs, where Pbar_H ~ beta
         * = w/a~ is huge): rounded first it kept as few as none of its 53 bits, and P~,
         * dP~/da~, delta~ and the stiffness (normal numbers) with it.  The factor
         * multiplied in first leaves one rounding, of the result.  Only below 2^-511, so
         * every other radius keeps its bits (as kernel.py). */
        out->P = a * (a * (a * hv.P_H)) - cA * a * sa * iL;
        out->dP = a * (a * (3.0 * hv.P_H - bP)) - 0.5 * cA * sa * iL * (3.0 + gL);
        out->d = cD * a * (a * hv.delta_H) - cB * hv.phi * sa * iL;
        out->dd = cD * a * (2.0 * hv.delta_H - bD)
            - 0.5 * cB * iL / sa * (hv.phi - 2.0 * bphi + hv.phi * gL);
        return CF_OK;
    }
    out->P = a * a * (a * hv.P_H) - cA * a * sa * iL;
    out->dP = a * a * (3.0 * hv.P_H - bP) - 0.5 * cA * sa * iL * (3.0 + gL);
    out->d = cD * a * a * hv.delta_H - cB * hv.phi * sa * iL;
    out->dd = cD * a * (2.0 * hv.delta_H - bD)
        - 0.5 * cB * iL / sa * (hv.phi - 2.0 * bphi + hv.phi * gL);
    return CF_OK;
}

void cf_control(int mode, double ik, const cf_KernelValues *v, double *X, double *dX)
{
    if (mode == CF_DISPLACEMENT) {
        *X = v->d;
        *dX = v->dd;
    } else if (mode == CF_LOAD) {
        *X = v->P;
        *dX = v->dP;
    } else {
        *X = v->d + v->P * ik;       /* z~ = d~ + P~/k~ */
        *dX = v->dd + v->dP * ik;
    }
}

int cf_root_between(const cf_Kernel *k, int mode, double ik, double X, double lo, double hi,
                    double a, double *a_out, cf_KernelValues *out)
{
    cf_KernelValues v;
    int it, st;
    for (it = 0; it < 200; ++it) {
        double F, Fp, r, step, an;
        st = cf_kernel_eval(k, a, &v);
        if (st != CF_OK)
            return st;
        cf_control(mode, ik, &v, &F, &Fp);
        r = F - X;
        if (r > 0.0) {
            hi = a;
        } else if (r < 0.0) {
            lo = a;
        } else {
            *a_out = a;
            *out = v;
            return CF_OK;
        }
        step = Fp > 0.0 ? -r / Fp : HUGE_VAL;
        if (fabs(step) <= 1e-13 * a) {
            *a_out = a + step;
            out->P = v.P + v.dP * step;
            out->dP = v.dP;
            out->d = v.d + v.dd * step;
            out->dd = v.dd;
            return CF_OK;
        }
        an = a + step;
        if (!(lo < an && an < hi)) {
            an = 0.5 * (lo + hi);
            if (hi - lo <= 1e-15 * hi) {
                *a_out = a;
                *out = v;
                return CF_OK;
            }
        }
        a = an;
    }
    *a_out = a;       /* bisection terminates first; kept as kernel.py's fall-through */
    *out = v;
    return CF_OK;
}

double cf_slope(double dP, double dd, double a)
{
    double floor_ = 1e-15 * a;
    return dP / (dd > floor_ ? dd : floor_);
}

double cf_jkr_depth_root(double D)
{
    double A = D / 3.0, B = 2.0 / 9.0, disc, m, r2, q, s, g1;
    disc = 0.25 * B * B + A * A * A / 27.0;
    if (disc >= 0.0) {
        double u = pow(0.5 * B + sqrt(disc), 1.0 / 3.0);
        double v = -A / (3.0 * u);
        m = A <= 0.0 ? u + v : B / (u * u + v * v + A / 3.0);
    } else {
        double t = sqrt(-A / 3.0);
        double c = 0.5 * B / (t * t * t);
        c = c < 1.0 ? c : 1.0;            /* min(1.0, c) */
        c = c > -1.0 ? c : -1.0;          /* max(-1.0, .) */
        m = 2.0 * t * cos(acos(c) / 3.0);
    }
    r2 = sqrt(2.0 * m);
    q = -2.0 * m + (4.0 / 3.0) * r2 / m;
    s = 0.5 * (r2 + sqrt(q > 0.0 ? q : 0.0));
    /* one Newton polish on the quartic (skipped at the double root, where g' = 0) */
    g1 = 12.0 * s * s * s - 4.0;
    if (g1 > 1e-3)
        s -= (3.0 * pow(s, 4.0) - 4.0 * s - D) / g1;
    return s * s;
}

double cf_jkr_load_root(double P)
{
    double q = 1.0 + P;
    return pow(1.0 + sqrt(q > 0.0 ? q : 0.0), 2.0 / 3.0);
}

/* X(a~) or dX/da~ of one mode, as a cf_Function (branch_end's closures X, Xp). */
typedef struct ControlFn {
    const cf_Kernel *k;
    int mode;
    double ik;
    int derivative;
} ControlFn;

static int control_fn(void *ctx, double a, double *fx)
{
    const ControlFn *c = (const ControlFn *)ctx;
    cf_KernelValues v;
    double X, dX;
    int st = cf_kernel_eval(c->k, a, &v);
    if (st != CF_OK)
        return st;
    cf_control(c->mode, c->ik, &v, &X, &dX);
    *fx = c->derivative ? dX : X;
    return CF_OK;
}

/* theory._root with both end values known. */
static int root_known(cf_Function f, void *ctx, double lo, double hi, double flo, double fhi,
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

/* theory._bracket_up followed by theory._root (f(lo) evaluated when x1 = lo). */
static int root_up(cf_Function f, void *ctx, double lo, double guess, double *x)
{
    double y = lo > 0.0 ? lo * 1.5 : guess;
    double xx = y > guess ? y : guess, x1 = lo, f1 = 0.0, fx;
    int n, st, have_f1 = 0;
    for (n = 0; n < 2000; ++n) {
        st = f(ctx, xx, &fx);
        if (st != CF_OK)
            return st;
        if (fx > 0.0) {
            if (!have_f1) {
                st = f(ctx, x1, &f1);
                if (st != CF_OK)
                    return st;
            }
            return root_known(f, ctx, x1, xx, f1, fx, x);
        }
        x1 = xx;
        f1 = fx;
        have_f1 = 1;
        xx = 2.0 * xx;
    }
    return CF_NO_BRACKET;
}

int cf_branch_end(const cf_Kernel *k, int mode, double ik, cf_BranchEnd *out)
{
    cf_CriticalPoints J;
    cf_KernelValues lo_v, in_v;
    ControlFn Xf, Xpf;
    double w = k->w, a_c, d_end, a_off = 0.0, a_lo, a_in, X_min, dX, P_c;
    int st;
    if (!k->adhesive) {
        cf_BranchEnd z = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
        *out = z;
        return CF_OK;
    }
    cf_jkr_critical(&J);
    if (k->jkr) {
        a_c = J.a_c;
        d_end = J.delta_c;
        a_off = J.a_off;
    } else {
        st = cf_pull_off_displacement_control(w, &a_c, &d_end, &P_c);
        if (st == CF_OK && mode != CF_DISPLACEMENT)
            st = cf_pull_off_load_control(w, &a_off, &P_c);
        if (st != CF_OK)
            return st;
    }
    Xf.k = Xpf.k = k;
    Xf.mode = Xpf.mode = mode;
    Xf.ik = Xpf.ik = ik;
    Xf.derivative = 0;
    Xpf.derivative = 1;
    if (mode == CF_DISPLACEMENT) {
        a_lo = a_c;
    } else if (mode == CF_LOAD) {
        a_lo = a_off;
    } else {
        /* (at extreme k the end values can lose their sign to round-off: use the limit) */
        double f_c, f_off;
        st = control_fn(&Xpf, a_c, &f_c);
        if (st != CF_OK)
            return st;
        if (f_c >= 0.0) {
            a_lo = a_c;
        } else {
            st = control_fn(&Xpf, a_off, &f_off);
            if (st == CF_OK && f_off <= 0.0)
                a_lo = a_off;
            else if (st == CF_OK)
                st = root_known(control_fn, &Xpf, a_c, a_off, f_c, f_off, &a_lo);
            if (st != CF_OK)
                return st;
        }
    }
    if (k->jkr && mode == CF_DISPLACEMENT) {
        a_in = J.a_in;
    } else if (k->jkr && mode == CF_LOAD) {
        a_in = J.a0;
    } else {
        st = root_up(control_fn, &Xf, a_lo, 1.6 * a_lo, &a_in);
        if (st != CF_OK)
            return st;
    }
    st = cf_kernel_eval(k, a_lo, &lo_v);
    if (st != CF_OK)
        return st;
    cf_control(mode, ik, &lo_v, &X_min, &dX);
    if (k->jkr && mode == CF_DISPLACEMENT)
        X_min = J.delta_c;
    else if (k->jkr && mode == CF_LOAD)
        X_min = -1.0;
    st = cf_kernel_eval(k, a_in, &in_v);
    if (st != CF_OK)
        return st;
    out->a_lo = a_lo;
    out->X_min = X_min;
    out->P_lo = lo_v.P;
    out->dP_lo = lo_v.dP;
    out->d_lo = lo_v.d;
    out->dd_lo = lo_v.dd;
    out->a_in = a_in;
    out->P_in = in_v.P;
    out->dP_in = in_v.dP;
    out->d_in = in_v.d;
    out->dd_in = in_v.dd;
    out->d_end = d_end;
    return CF_OK;
}
