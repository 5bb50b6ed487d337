/* kernel.h -- the adhesive branch G = W in the law's internal units, one point at a time
 * (mirrors contact_fmu/law/kernel.py).
 *
 * Hui et al. (2015), (28a) and (33) with the normalization (27), (29a), for one control
 * mode of the law:
 *
 *     P~ = a~^3 Pbar_H(beta) - c_A a~^(3/2)/sqrt(Lambda),
 *     d~ = c_D a~^2 deltabar_H(beta) - c_B phi sqrt(a~/Lambda),   beta = w/a~.
 *
 * W > 0: lengths by a_s, loads by P_s, depths by d_s; (c_A, c_D, c_B) = (2, 3, 4), w = omega.
 * W = 0 (Hertz-like (17a,b)): lengths and depths by R, loads by 16 mu R^2/3, w = sigma/(2 mu R);
 * (c_A, c_D, c_B) = (0, 1, 0).  The control variable X(a~) is d~ (displacement), P~ (load)
 * or z~ = d~ + P~/k~ (compliant support); the stable branch is where dX/da~ > 0 and ends
 * where dX/da~ = 0.  Same operations in the same order as kernel.py.  C99, no globals,
 * no allocation, no I/O.
 */
#ifndef CONTACT_FMU_NATIVE_KERNEL_H
#define CONTACT_FMU_NATIVE_KERNEL_H

#include "theory.h"

/* control modes (kernel.DISPLACEMENT, LOAD, COMPLIANT) */
#define CF_DISPLACEMENT 0
#define CF_LOAD 1
#define CF_COMPLIANT 2

/* Branch values at one radius for one parameter set (kernel.Kernel). */
typedef struct cf_Kernel {
    double w;       /* beta a~ [1]: omega (29a) if adhesive, sigma/(2 mu R) otherwise */
    int adhesive;   /* W > 0 */
    int jkr;        /* exact JKR factors (all 1, derivatives 0) instead of the tables */
    double cA, cD, cB;
} cf_Kernel;

/* (P~, dP~/da~, d~, dd~/da~) at one radius. */
typedef struct cf_KernelValues {
    double P, dP, d, dd;
} cf_KernelValues;

/* Where the stable branch of one control mode ends and where the jump-in lands
 * (kernel.BranchEnd): a_lo the end radius (dX/da~ = 0), X_min its input, the branch values
 * there; a_in the landing radius of the jump-in at first touch (X = 0) and its values;
 * d_end the depth that ends the P(d) curve (dd~/da~ = 0). */
typedef struct cf_BranchEnd {
    double a_lo, X_min, P_lo, dP_lo, d_lo, dd_lo;
    double a_in, P_in, dP_in, d_in, dd_in;
    double d_end;
} cf_BranchEnd;

/* Kernel(w, adhesive, jkr). */
void cf_kernel_init(cf_Kernel *k, double w, int adhesive, int jkr);

/* (Pbar_H, beta Pbar_H', deltabar_H, beta deltabar_H', phi, beta phi', Lambda, beta Lambda')
 * at beta = w/a~ (Kernel.factors): beta d/dbeta products, 0 at beta = 0. */
int cf_kernel_factors(const cf_Kernel *k, double a, double out[8]);

/* (28a), (33) and their a~-derivatives at a~ > 0 (Kernel.eval). */
int cf_kernel_eval(const cf_Kernel *k, double a, cf_KernelValues *out);

/* (X, dX/da~) of control mode from the branch values; ik = 1/k~ (kernel.control). */
void cf_control(int mode, double ik, const cf_KernelValues *v, double *X, double *dX);

/* a~ on [lo, hi] with X(a~) = X, from the guess a, and the branch values there
 * (kernel.root_between): Newton, bisection when a step leaves the bracket; accepted when
 * the correction is below 1e-13 a~ (the values then moved along by it, to first order). */
int cf_root_between(const cf_Kernel *k, int mode, double ik, double X, double lo, double hi,
                    double a, double *a_out, cf_KernelValues *out);

/* dP/dd from the a~-derivatives on a stable branch (kernel.slope); within rounding of the
 * displacement-controlled end (dd~/da~ <= 1e-15 a~) the slope at that resolution. */
double cf_slope(double dP, double dd, double a);

/* Stable root a^ of 3a^2 - 4 sqrt(a^) = D (D >= -3^(2/3)), JKR (3c), by Ferrari's solution in
 * s = sqrt(a^) with a cancellation-free Cardano resolvent and one Newton polish
 * (kernel.jkr_depth_root). */
double cf_jkr_depth_root(double D);

/* Stable root a^ of a^3 - 2 a^(3/2) = P^ (P^ >= -1), JKR (3b) (kernel.jkr_load_root). */
double cf_jkr_load_root(double P);

/* Branch end and touch landing of control mode (ik = 1/k~) by full-precision bracketed
 * roots (kernel.branch_end).  W = 0: all zero (the branch starts at a~ = 0 with X = 0). */
int cf_branch_end(const cf_Kernel *k, int mode, double ik, cf_BranchEnd *out);

#endif
