/* roots.h -- bracketed scalar root finder of the native core (mirrors contact_fmu/_roots.py).
 *
 * Brent's method (R. P. Brent, Algorithms for Minimization without Derivatives, 1973, ch. 4)
 * with the forced bisection of _roots.py when the bracket has not halved over four
 * evaluations; the same steps in the same order, so that the same function gives the same
 * root, bit for bit.  C99, no globals, no allocation, no I/O.
 */
#ifndef CONTACT_FMU_NATIVE_ROOTS_H
#define CONTACT_FMU_NATIVE_ROOTS_H

#define CF_NO_SIGN_CHANGE 4  /* f(lo), f(hi) of the same sign (_roots.py's ValueError) */
#define CF_NO_CONVERGENCE 5  /* more than maxiter evaluations (_roots.py's RuntimeError) */

/* A function of one double: writes f(x) to *fx and returns CF_OK, or a non-zero status
 * that ends the search and is passed on (the Python's exception). */
typedef int (*cf_Function)(void *ctx, double x, double *fx);

/* Root of f in [lo, hi] to full double precision, given f_lo = f(lo), f_hi = f(hi) with
 * f_lo f_hi <= 0 (_roots.bracketed_root with f_lo, f_hi given).  Writes the root to *root.
 * Returns CF_OK, CF_NO_SIGN_CHANGE, CF_NO_CONVERGENCE or the status of f. */
int cf_bracketed_root(cf_Function f, void *ctx, double lo, double hi, double f_lo,
                      double f_hi, int maxiter, double *root);

/* The maxiter of _roots.bracketed_root's default. */
#define CF_ROOT_MAXITER 500

#endif
