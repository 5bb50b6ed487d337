/* machine.h -- the contact law's state machine (mirrors contact_fmu/law/machine.py).
 *
 * Hui et al. (2015), sections 2-3.7 and 5: in contact the state lies on the adhesive
 * equilibrium branch G = W, (28a) and (33), in the units of kernel.h.  This first part
 * holds the law's state (LawState) and the in-contact step on the branch table
 * (ContactLaw._follow where the table reaches): radius, force, depth, the stiffness dP/dd
 * along the branch and the work W_ext = E_released + (base + Pi(X)), which telescopes
 * along the branch.  The event loop, the closed-form and iterative paths and the state
 * blob come next (docs/native.md).  C99, no globals, no allocation, no I/O.
 */
#ifndef CONTACT_FMU_NATIVE_MACHINE_H
#define CONTACT_FMU_NATIVE_MACHINE_H

#include "branch.h"

/* events (machine.EVENT_NONE, EVENT_JUMP_IN, EVENT_PULL_OFF) */
#define CF_EVENT_NONE 0
#define CF_EVENT_JUMP_IN 1
#define CF_EVENT_PULL_OFF 2

/* LawState (normalized units of kernel.h); has_x = 0 stands for the Python's x = None */
typedef struct cf_LawState {
    int in_contact;
    double a;          /* contact radius a~ */
    int has_x;
    double x;          /* input X of this state */
    double P, d;       /* force P~, depth d~ */
    double S;          /* stiffness dP~/dd~ along the branch */
    double Fp;         /* dX/da~ (the iterative path's predictor; 0 from the tables) */
    double work;       /* accumulated int P dd */
    double released;   /* accumulated energy released at jumps */
    int events;        /* jump-ins + pull-offs */
    int last_event;    /* CF_EVENT_* */
    double a_prev;     /* the state before on the branch (iterative predictor) ... */
    int has_x_prev;
    double x_prev;     /* ... and its input */
    double base;       /* work - released - Pi(X): constant along the branch */
} cf_LawState;

/* ContactLaw._follow on the branch table: the state at input X on the stable branch,
 * reached along it from st (only st's released, events, last_event and base are used).
 * If u = sqrt(X - X_end) lies in the table (built further within its chunks if need be),
 * *covered = 1 and *out is the state: a~ and the conjugate output from the panel, the
 * other from X (compliant: P~ = k~(z~ - d~) or d~ = z~ - P~/k~ by the side held), S from
 * u dy/du and u dX/du = 2u^2 (at u = 0 the end's slope: -inf-like in displacement, 0 in
 * load, -k~ compliant), work = released + (base + Pi).  Else *covered = 0, *out untouched
 * (the caller falls back to the iterative path).  k = k~ and ik = 1/k~ (compliant). */
int cf_follow_table(cf_BranchTable *tab, const cf_BranchEnd *end, double k, double ik,
                    const cf_LawState *st, double X, cf_LawState *out, int *covered);

#endif
