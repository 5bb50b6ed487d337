/* solve.h -- the iterative path: the stable branch point of an input by safeguarded Newton
 * (mirrors contact_fmu/law/solve.py).
 *
 * Hui et al. (2015), (28a), (33) in the units of kernel.h: the reference the branch
 * tables are tested against, and their fallback where they do not reach.  Safeguarded
 * Newton in a~ (bracketed by the branch end and the evaluated points, bisection or
 * doubling when a step leaves the bracket), warm-started by a quadratic predictor through
 * the last two states; once the correction is below CF_NEWTON_TOL a~, one evaluation at the
 * corrected root and a last Newton step.  Same operations in the same order as solve.py.
 * C99, no globals, no allocation, no I/O.
 */
#ifndef CONTACT_FMU_NATIVE_SOLVE_H
#define CONTACT_FMU_NATIVE_SOLVE_H

#include "kernel.h"

#define CF_NEWTON_TOL 1e-7   /* solve.NEWTON_TOL */

/* The result of cf_solve: (a~, P~, dP~/da~, d~, dd~/da~, S = dP~/dd~). */
typedef struct cf_Solution {
    double a, P, dP, d, dd, S;
} cf_Solution;

/* solve.solve: the stable root of X(a~) = X on (a_lo, inf) for control mode (ik = 1/k~),
 * warm-started from the previous state (a0, X'(a0), X0; has_X0 = 0 for the Python's None)
 * and the one before it (a1, X1; has_X1).  JKR factors outside compliant control: the
 * closed forms (3b), (3c) (Hertz: sqrt, cube root). */
int cf_solve(const cf_Kernel *k, int mode, double ik, double X, double a0, double Fp0,
             int has_X0, double X0, double a1, int has_X1, double X1, double a_lo,
             cf_Solution *out);

#endif
