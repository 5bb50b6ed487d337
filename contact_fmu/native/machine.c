/* machine.c -- the contact law's state machine (mirrors contact_fmu/law/machine.py; Hui et
 * al. 2015, (28a), (33)).  See machine.h. */
#include "machine.h"

#include <math.h>

/* ContactLaw._kernel_slope: dP~/dd~ at radius a~ from the kernel (where a table's derived
 * derivative lost its sign to rounding) */
static int kernel_slope(const cf_Kernel *kern, double a, double *S)
{
    cf_KernelValues v;
    int st = cf_kernel_eval(kern, a, &v);
    if (st != CF_OK)
        return st;
    *S = cf_slope(v.dP, v.dd, a);
    return CF_OK;
}

int cf_follow_table(cf_BranchTable *tab, const cf_BranchEnd *end, double k, double ik,
                    const cf_LawState *st, double X, cf_LawState *out, int *covered)
{
    double u2 = X - tab->X_end, u, val[4], a, y, v, Pi, w, P, d, S;
    int i, status, inside;
    u = u2 > 0.0 ? sqrt(u2) : 0.0;
    inside = tab->u_edges[0] <= u && u <= tab->u_edges[tab->n_panels];
    if (!inside) {
        status = cf_branch_covers(tab, u, &inside);
        if (status != CF_OK)
            return status;
        if (!inside) {
            *covered = 0;
            return CF_OK;
        }
    }
    i = cf_branch_index(tab, u);
    cf_branch_values(tab, u, val);
    a = val[0];
    y = val[1];
    v = val[2];        /* u dy/du */
    Pi = val[3];       /* the potential column */
    w = 2.0 * u * u;   /* u dX/du */
    if (tab->mode == CF_DISPLACEMENT) {
        P = y;
        d = X;
        S = u > 0.0 ? v / w : cf_slope(end->dP_lo, end->dd_lo, end->a_lo);
    } else if (tab->mode == CF_LOAD) {
        P = X;
        d = y;
        S = u > 0.0 ? w / v : 0.0;
        Pi = X * y - Pi;
    } else if (tab->dside[i]) {
        /* d~ held: P~ = k~(z~ - d~), u dd~/du = v, u dP~/du = k~(2u^2 - v) */
        P = k * (X - y);
        d = y;
        if (u > 0.0) {
            if (v > 0.0) {
                S = k * (w - v) / v;
            } else {
                status = kernel_slope(&tab->kern, a, &S);
                if (status != CF_OK)
                    return status;
            }
        } else {
            S = -k;
        }
        Pi = d * (P + 0.5 * k * d) - Pi;
    } else {
        /* P~ held: d~ = z~ - P~/k~, u dd~/du = 2u^2 - v/k~ */
        double dd;
        P = y;
        d = X - ik * y;
        dd = w - ik * v;
        if (u > 0.0) {
            if (dd > 0.0) {
                S = v / dd;
            } else {
                status = kernel_slope(&tab->kern, a, &S);
                if (status != CF_OK)
                    return status;
            }
        } else {
            S = -k;
        }
        Pi -= 0.5 * ik * P * P;
    }
    out->in_contact = 1;
    out->a = a;
    out->has_x = 1;
    out->x = X;
    out->P = P;
    out->d = d;
    out->S = S;
    out->Fp = 0.0;
    out->work = st->released + (st->base + Pi);
    out->released = st->released;
    out->events = st->events;
    out->last_event = st->last_event;
    out->a_prev = 0.0;
    out->has_x_prev = 0;
    out->x_prev = 0.0;
    out->base = st->base;
    *covered = 1;
    return CF_OK;
}
