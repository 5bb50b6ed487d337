/* roots.c -- Brent's bracketed root finder (mirrors contact_fmu/_roots.py; see roots.h).
 *
 * The state is the current iterate b (smallest |f| of the bracket ends), the previous
 * iterate a and the contrapoint c (f(c) of the other sign).  Each step is an inverse
 * quadratic interpolation through a, b, c (a secant step when a = c), accepted only inside
 * the b-side three quarters of the bracket and shorter than half the step before last;
 * otherwise a bisection, forced too when the bracket has not halved over CF_STALL steps.
 */
#include "roots.h"
#include "tables.h"

#include <math.h>

#define CF_EPS 2.220446049250313e-16  /* _roots._EPS = 2^-52 */
#define CF_STALL 4                    /* _roots._STALL */

int cf_bracketed_root(cf_Function f, void *ctx, double lo, double hi, double f_lo,
                      double f_hi, int maxiter, double *root)
{
    double a = lo, b = hi, fa = f_lo, fb = f_hi, c, fc, step, step_old, ref_width;
    int stalled = 0, it, st;
    if (fa == 0.0) {
        *root = a;
        return CF_OK;
    }
    if (fb == 0.0) {
        *root = b;
        return CF_OK;
    }
    if ((fa > 0.0) == (fb > 0.0))
        return CF_NO_SIGN_CHANGE;
    c = a;
    fc = fa;
    step = step_old = b - a;
    ref_width = fabs(b - a);
    for (it = 0; it < maxiter; ++it) {
        double tol, half, width;
        int bisect;
        if ((fb > 0.0) == (fc > 0.0)) {   /* b crossed the root: the contrapoint is a */
            c = a;
            fc = fa;
            step = step_old = b - a;
        }
        if (fabs(fc) < fabs(fb)) {        /* b is the end with the smaller residual */
            double t = b;
            a = b; b = c; c = t;
            t = fb;
            fa = fb; fb = fc; fc = t;
        }
        tol = 2.0 * CF_EPS * fabs(b) + 1e-300;
        half = 0.5 * (c - b);
        if (fabs(half) <= tol || fb == 0.0) {
            *root = b;
            return CF_OK;
        }
        width = fabs(c - b);
        if (width <= 0.5 * ref_width) {
            ref_width = width;
            stalled = 0;
        }
        bisect = stalled >= CF_STALL;
        if (bisect) {
            ref_width = width;
            stalled = 0;
        }
        if (bisect || fabs(step_old) < tol || fabs(fa) <= fabs(fb)) {
            step = step_old = half;
        } else {
            /* interpolation step p/q from b (inverse quadratic through a, b, c; secant
             * through a, b when a == c), signs arranged so that p >= 0 */
            double s = fb / fa, p, q, r, before_last;
            if (a == c) {
                p = 2.0 * half * s;
                q = 1.0 - s;
            } else {
                q = fa / fc;
                r = fb / fc;
                p = s * (2.0 * half * q * (q - r) - (b - a) * (r - 1.0));
                q = (q - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if (p > 0.0)
                q = -q;
            else
                p = -p;
            before_last = step_old;
            step_old = step;
            if (2.0 * p < 3.0 * half * q - fabs(tol * q) && p < fabs(0.5 * before_last * q)) {
                step = p / q;
            } else {
                step = step_old = half;
            }
        }
        a = b;
        fa = fb;
        b += fabs(step) > tol ? step : (half > 0.0 ? tol : -tol);
        st = f(ctx, b, &fb);
        if (st != CF_OK)
            return st;
        stalled += 1;
    }
    return CF_NO_CONVERGENCE;
}
