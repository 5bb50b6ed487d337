/* theory.h -- the normalized omega-theory the law needs (mirrors contact_fmu/theory.py).
 *
 * Hui, Liu, Salez, Raphael & Jagota, Proc. R. Soc. A (2015), sections 2-3.7.  Normalization
 * (27a,b), (29a) and the depth scale of (33):
 *
 *     a^ = a / a_s,  a_s = 1/2 (9 pi W / 4 mu)^(1/3) R^(2/3)   (10a)
 *     P^ = P / P_s,  P_s = 3 pi R W / 2                         (10b)
 *     d^ = d / d_s,  d_s = a_s^2 / (3R)
 *     omega = sigma / [(mu R)^(2/3) (9 pi W / 4)^(1/3)] = beta a^   (29a), (15d)
 *
 * and the adhesive branch (G = W) is
 *
 *     P^(a^; omega) = Pbar_H(beta) a^3 - 2 a^(3/2) / sqrt(Lambda(beta))        (28a)
 *     d^(a^; omega) = 3 a^2 deltabar_H(beta) - 4 phi(beta) sqrt(a^ / Lambda(beta))  (33)
 *
 * with the factors of tables.h.  The a^-derivatives use beta d/dbeta products, which stay
 * finite as beta -> 0 (taken as their limit 0 at beta = 0).  Each function runs the float
 * path of theory.py in the same order of operations.  C99, no globals, no allocation,
 * no I/O.
 */
#ifndef CONTACT_FMU_NATIVE_THEORY_H
#define CONTACT_FMU_NATIVE_THEORY_H

#include "tables.h"

#define CF_BAD_A 2      /* a^ not finite and > 0: "a_hat must be finite and > 0" */
#define CF_BAD_OMEGA 3  /* omega not finite and >= 0: "omega must be finite and >= 0" */
#define CF_NO_BRACKET 6 /* a bracket search gave up (theory.py's RuntimeError) */

/* P^, dP^/da^, d^, dd^/da^ on the branch (28a), (33) (theory.Branch). */
typedef struct cf_Branch {
    double P, dP, delta, ddelta;
} cf_Branch;

/* Critical points of the adhesive branch at one omega (theory.CriticalPoints). */
typedef struct cf_CriticalPoints {
    double omega;
    double a0;            /* zero load, (32) */
    double a_off, P_off;  /* load-controlled pull-off, dP^/da^ = 0 */
    double a_c, delta_c, P_c; /* displacement-controlled pull-off, dd^/da^ = 0 */
    double a_in, P_in;    /* jump-in at first touch, d^ = 0 on the stable branch */
} cf_CriticalPoints;

/* (28a), (33) and their analytic a^-derivatives at a^ [1] > 0, omega [1] >= 0, from one
 * table evaluation (theory.branch, float path); with beta = omega/a^, dbeta/da^ = -beta/a^:
 *   dP^/da^ = a^2 (3 Pbar_H - beta Pbar_H') - a^(1/2) Lambda^(-1/2) (3 + beta Lambda'/Lambda),
 *   dd^/da^ = 3a (2 deltabar_H - beta deltabar_H')
 *             - 2 a^(-1/2) Lambda^(-1/2) (phi - 2 beta phi' + phi beta Lambda'/Lambda).
 * Returns CF_OK, CF_BAD_A, CF_BAD_OMEGA or CF_BAD_BETA (omega/a^ overflows). */
int cf_branch(double a_hat, double omega, cf_Branch *out);

/* The JKR (omega = 0) critical points in closed form (theory.JKR_CRITICAL): a0 = 4^(1/3);
 * pull-off a^ = 1, P^ = -1; fixed grips a^ = 3^(-2/3), d^ = -3^(2/3), P^ = -5/9; first touch
 * a^ = (4/3)^(2/3), P^ = -8/9. */
void cf_jkr_critical(cf_CriticalPoints *out);

/* Load-controlled pull-off (a^_off, P^_off): the minimum of (28a), dP^/da^ = 0
 * (theory.pull_off_load_control).  omega [1] >= 0; omega = 0 gives (1, -1). */
int cf_pull_off_load_control(double omega, double *a_off, double *P_off);

/* Displacement-controlled pull-off (a^_c, d^_c, P^_c): the minimum of (33), dd^/da^ = 0
 * (theory.pull_off_displacement_control). */
int cf_pull_off_displacement_control(double omega, double *a_c, double *delta_c,
                                     double *P_c);

/* Zero-load radius a^_0, (32): the root of (28a) on the stable branch, bracketed up from
 * a_off (theory.zero_load_radius with a_off given; pass a_off < 0 to have it computed). */
int cf_zero_load_radius(double omega, double a_off, double *a0);

/* Jump-in at first touch under displacement control (a^_in, P^_in): d^ = 0 in (33) above
 * a_c (theory.jump_in; pass a_c < 0 to have it computed). */
int cf_jump_in(double omega, double a_c, double *a_in, double *P_in);

/* All critical points at omega (theory.critical_points for a float omega). */
int cf_critical_points(double omega, cf_CriticalPoints *out);

#endif
