/* energy.h -- energies of the adhesive contact: work along the branch and energy released at
 * jumps (mirrors contact_fmu/law/energy.py).
 *
 * Hui et al. (2015), (2a,b), (18a), (28a), (33), normalized as in kernel.h (energies in
 * E_s = P_s d_s = pi W a_s^2 / 2 when W > 0, so the adhesion energy of a contact of radius a~
 * is W pi a^2 = 2 a~^2 E_s).  The work int P dd along the stable branch is by composite
 * Gauss-Legendre in a~; the release at a jump at fixed input X is the drop of the total
 * potential from the landing radius to the free surface, int_0^a_end (G/W - 1) 4a~ da~,
 * computed apart from the work so that work = release over a closed cycle is a real check.
 * Same operations in the same order as energy.py.  C99, no globals, no allocation, no I/O.
 */
#ifndef CONTACT_FMU_NATIVE_ENERGY_H
#define CONTACT_FMU_NATIVE_ENERGY_H

#include "kernel.h"

#define CF_BAD_ORDER 7     /* a Gauss-Legendre order outside 1 .. CF_GL_MAX */
#define CF_GL_MAX 64       /* the largest Gauss-Legendre order the stack arrays hold */
#define CF_JUMP_TAIL 1e-6  /* energy.TAIL: radius fraction below which the closed form is used */

/* jump kinds of cf_jump_energy (energy.jump_energy's kind = "in" / "off") */
#define CF_JUMP_IN 0
#define CF_JUMP_OFF 1

/* Nodes x[0..n-1] (ascending) and weights w of the n-point Gauss-Legendre rule on [-1, 1]
 * (energy.gauss_legendre): Newton on P_n from cos(pi (i - 1/4)/(n + 1/2)), the three-term
 * recurrence for P_n, P_n', weights 2/((1 - x^2) P_n'(x)^2).  Returns CF_OK or CF_BAD_ORDER. */
int cf_gauss_legendre(int n, double *x, double *w);

/* int P~(a~) dd~/da~ da~ from a1 to a2 [E_s] by composite Gauss-Legendre in a~ on panels
 * growing by at most 1.25 (energy.branch_work). */
int cf_branch_work(const cf_Kernel *k, double a1, double a2, double *work);

/* Pi_X(a_end) - Pi_X(0+) = int_0^a_end (G/W - 1) 4a~ da~ at fixed input X [E_s], W > 0, G by
 * (2a) with the compliance (18a); kind the fixed quantity (CF_DISPLACEMENT: d~ = X, CF_LOAD:
 * P~ = X, CF_COMPLIANT: z~ = X with spring kk = k~).  Composite Gauss-Legendre of `order`
 * nodes on panels growing by `ratio` over [tail a_end, a_end], the closed-form potential
 * below (energy.jump_integral). */
int cf_jump_integral(const cf_Kernel *k, int kind, double X, double a_end, double kk,
                     double tail, int order, double ratio, double *out);

/* (work, release, net = work - release) [E_s] of the jump-in (CF_JUMP_IN, at first touch
 * X = 0) or the pull-off (CF_JUMP_OFF, at the branch end) of control mode with support kk = k~
 * (energy.jump_energy, with its defaults tail = CF_JUMP_TAIL, order 10, ratio 2).  The
 * pull-off releases the separation at fixed depth d_lo (2a), (18a); the compliant one also
 * the spring energy P_lo^2/(2 k~), its work, so net = -(separation) is not a difference of two
 * spring energies (which are ~1/k~ >> E_s on a soft support). */
int cf_jump_energy(const cf_Kernel *k, int mode, double kk, const cf_BranchEnd *end, int kind,
                   double *work, double *release, double *net);

#endif
