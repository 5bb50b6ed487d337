/* solve.c -- the iterative path (mirrors contact_fmu/law/solve.py; Hui et al. 2015, (28a),
 * (33)).  See solve.h. */
#include "solve.h"

#include <float.h>
#include <math.h>

static int done(const cf_Kernel *k, double a, cf_Solution *out)
{
    cf_KernelValues v;
    int st = cf_kernel_eval(k, a, &v);
    if (st != CF_OK)
        return st;
    out->a = a;
    out->P = v.P;
    out->dP = v.dP;
    out->d = v.d;
    out->dd = v.dd;
    out->S = cf_slope(v.dP, v.dd, a);
    return CF_OK;
}

int cf_solve(const cf_Kernel *k, int mode, double ik, double X, double a0, double Fp0,
             int has_X0, double X0, double a1, int has_X1, double X1, double a_lo,
             cf_Solution *out)
{
    double lo = a_lo, hi = HUGE_VAL, a;
    int it, st;
    if (k->jkr && mode != CF_COMPLIANT) {
        if (mode == CF_DISPLACEMENT)
            a = k->adhesive ? cf_jkr_depth_root(X) : sqrt(X);
        else
            a = k->adhesive ? cf_jkr_load_root(X) : pow(X, 1.0 / 3.0);
        return done(k, a, out);
    }
    if (has_X0 && a0 > a_lo && Fp0 > 0.0) {
        double dx = X - X0;
        a = a0 + dx / Fp0;
        if (has_X1 && a1 > 0.0) {
            double dx1 = X1 - X0;
            if (dx1 != 0.0 && fabs(dx) <= 4.0 * fabs(dx1)) {
                double q = dx / dx1;   /* (dx/dx1)^2 does not underflow like dx1^2 */
                double corr = (a1 - a0 - dx1 / Fp0) * q * q;
                if (fabs(corr) < 0.5 * fabs(a - a0))
                    a += corr;
            }
        }
        if (!(a > lo))
            a = 0.5 * (lo + a0);
    } else {
        a = a0 > a_lo ? a0 : (a_lo > 0.0 ? 1.5 * a_lo : 1.0);
    }
    for (it = 0; it < 3000; ++it) {
        cf_KernelValues v;
        double F, Fp, r;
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
            out->a = a;
            out->P = v.P;
            out->dP = v.dP;
            out->d = v.d;
            out->dd = v.dd;
            out->S = cf_slope(v.dP, v.dd, a);
            return CF_OK;
        }
        if (Fp > 0.0) {
            double step = -r / Fp, an = a + step;
            if (fabs(step) <= CF_NEWTON_TOL * a) {
                /* converged to first order: evaluate at the corrected root and take one
                 * more Newton step, so that the derivatives are those at the root */
                double s2;
                st = cf_kernel_eval(k, an, &v);
                if (st != CF_OK)
                    return st;
                cf_control(mode, ik, &v, &F, &Fp);
                s2 = Fp > 0.0 ? (X - F) / Fp : 0.0;
                if (!k->adhesive && ((mode != CF_LOAD && fabs(v.d) < DBL_MIN)
                                     || (mode != CF_DISPLACEMENT && fabs(v.P) < DBL_MIN)))
                    /* W = 0, X(a~) built from a subnormal delta~ or P~: X is computed on
                     * the 2^-1074 grid (times 1/k~), s2 is that grid's noise, and the
                     * derivatives at an are not those at an + s2.  Report the branch at the
                     * radius reported (as solve.py; only there, every other bit stays). */
                    return done(k, an + s2, out);
                out->a = an + s2;
                out->P = v.P + v.dP * s2;
                out->dP = v.dP;
                out->d = v.d + v.dd * s2;
                out->dd = v.dd;
                out->S = cf_slope(v.dP, v.dd, an);
                return CF_OK;
            }
            if (lo < an && an < hi) {
                a = an;
                continue;
            }
        }
        if (hi == HUGE_VAL) {
            a = 2.0 * a;
        } else {   /* (W = 0, lo = 0: halving, ~3.3 steps a decade towards tiny radii) */
            a = 0.5 * (lo + hi);
            if (hi - lo <= 4e-16 * hi)
                return done(k, a, out);
        }
    }
    return done(k, a, out);   /* (bisection always terminates first) */
}
