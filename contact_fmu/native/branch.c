/* branch.c -- the per-parameter branch table (mirrors contact_fmu/law/branch.py; Hui et al.
 * 2015, (28a), (33)).  See branch.h.  Same operations in the same order as branch.py,
 * Python's left-to-right sum() included. */
#include "branch.h"

#include <math.h>

#include "tables.h"

#define CF_PI 3.141592653589793  /* math.pi */
#define NODES CF_BRANCH_NODES

/* branch._cheb_nodes: Chebyshev points of the first kind cos((2j + 1) pi/(2n)) on [-1, 1]
 * (no end point: u = 0 is never a node) */
static void cheb_nodes(double T[NODES])
{
    int j;
    for (j = 0; j < NODES; ++j)
        T[j] = cos((double)(2 * j + 1) * CF_PI / (double)(2 * NODES));
}

/* branch._lagrange_monomials: M[k][j] = coefficient of t^k in the Lagrange basis
 * polynomial of node j, prod_{m != j} (t - t_m)/(t_j - t_m) expanded low order first */
static void lagrange_monomials(const double T[NODES], double M[NODES][NODES])
{
    int j, m, k, len;
    for (j = 0; j < NODES; ++j) {
        double poly[NODES + 1], nxt[NODES + 1];
        poly[0] = 1.0;
        len = 1;
        for (m = 0; m < NODES; ++m) {
            double den;
            if (m == j)
                continue;
            den = T[j] - T[m];
            for (k = 0; k <= len; ++k)
                nxt[k] = 0.0;
            for (k = 0; k < len; ++k) {
                nxt[k + 1] += poly[k] / den;
                nxt[k] -= poly[k] * T[m] / den;
            }
            ++len;
            for (k = 0; k < len; ++k)
                poly[k] = nxt[k];
        }
        for (k = 0; k < NODES; ++k)
            M[k][j] = poly[k];
    }
}

/* branch._fit: monomial coefficients (in t) of the interpolant through values at T, the
 * mean taken out before the product and put back into c_0 */
static void fit(const double M[NODES][NODES], const double values[NODES], double c[NODES])
{
    double mean = 0.0, dev[NODES];
    int j, k;
    for (j = 0; j < NODES; ++j)
        mean += values[j];
    mean = mean / (double)NODES;
    for (j = 0; j < NODES; ++j)
        dev[j] = values[j] - mean;
    for (k = 0; k < NODES; ++k) {
        double s = 0.0;
        for (j = 0; j < NODES; ++j)
            s += M[k][j] * dev[j];
        c[k] = s;
    }
    c[0] += mean;
}

/* branch._integral: F(t) = left + int_{-1}^t f(tau) half dtau for f = sum c_k tau^k, as
 * NODES + 1 coefficients */
static void integral(const double c[NODES], double half, double left, double up[NODES + 1])
{
    double s = 0.0;
    int k;
    up[0] = 0.0;
    for (k = 0; k < NODES; ++k)
        up[k + 1] = half * c[k] / (double)(k + 1);
    for (k = 0; k <= NODES; ++k)
        s += up[k] * (k % 2 ? -1.0 : 1.0);
    up[0] = left - s;
}

/* BranchTable._edge: the k-th anchored radius edge exp(anchor_log + k h/SUBPANELS) */
static double edge(const cf_BranchTable *t, long k)
{
    return exp(t->anchor_log + (double)k * t->q_log);
}

/* BranchTable._to_pi: the potential from the column value C of a panel holding `side`, at
 * input X with branch values P~ = P, d~ = d */
static double to_pi(const cf_BranchTable *t, int side, double C, double X, double P, double d)
{
    if (t->mode == CF_DISPLACEMENT)
        return C;
    if (t->mode == CF_LOAD)
        return X * d - C;
    if (side)
        return d * (P + 0.5 * d / t->ik) - C;
    return C - 0.5 * t->ik * P * P;
}

/* BranchTable._from_pi: the inverse of to_pi */
static double from_pi(const cf_BranchTable *t, int side, double Pi, double X, double P,
                      double d)
{
    if (t->mode == CF_DISPLACEMENT)
        return Pi;
    if (t->mode == CF_LOAD)
        return X * d - Pi;
    if (side)
        return d * (P + 0.5 * d / t->ik) - Pi;
    return Pi + 0.5 * t->ik * P * P;
}

/* BranchTable._panel: the row of panel [a0, a1] in a~ whose left edge has u = u0, into
 * t->rows[t->n_panels] and t->dside[...]; the left potential (t->left_*) becomes the right
 * edge's; *u1_out the right edge's u.  Nodes by Newton (root_between) from a second-order
 * Taylor predictor in u; the columns a~, y, u dy/du = y'(a~) 2u^2/X'(a~); compliant control
 * holds whichever of d~ and P~/k~ is the smaller part of z~ (values and u-derivatives). */
static int panel(cf_BranchTable *t, double a0, double a1, double u0, double *u1_out)
{
    const int mode = t->mode;
    const double X_end = t->X_end, ik = t->ik;
    double node[NODES][6];     /* per _T index j: (u, a, P, dP q, d, dd q) */
    double cols[3][NODES], integrand[NODES], Wc[NODES + 1], cf[NODES];
    double X1, dX1, u1, half, mid, sP, sD, k, g, X0, W0, sumW;
    double *row = t->rows[t->n_panels];
    cf_KernelValues v1;
    int j, c, side, held_d, st;
    st = cf_kernel_eval(&t->kern, a1, &v1);
    if (st != CF_OK)
        return st;
    cf_control(mode, ik, &v1, &X1, &dX1);
    X1 = X1 - X_end;
    u1 = sqrt(X1 > 0.0 ? X1 : 0.0);
    half = 0.5 * (u1 - u0);
    mid = 0.5 * (u1 + u0);
    for (j = NODES - 1; j >= 0; --j) {     /* nodes from left to right in u */
        double u = mid + half * t->T[j], X = X_end + u * u, a, guess, Xv, Xp, da_du, q;
        cf_KernelValues v;
        if (!t->have_pred) {
            a = a0 + (a1 - a0) * (u - u0) / (u1 - u0);
        } else {
            double ap = t->pred[0][0], up = t->pred[0][1], sp = t->pred[0][2];
            double upp = t->pred[1][1], spp = t->pred[1][2], du = u - up;
            a = ap + sp * du + 0.5 * (sp - spp) / (up - upp) * du * du;
        }
        guess = a0 > a ? a0 : a;           /* min(max(a, a0), a1) */
        guess = a1 < guess ? a1 : guess;
        st = cf_root_between(&t->kern, mode, ik, X, a0, a1, guess, &a, &v);
        if (st != CF_OK)
            return st;
        cf_control(mode, ik, &v, &Xv, &Xp);
        da_du = 2.0 * u / Xp;               /* da~/du = 2u/(dX/da~) */
        if (!t->have_pred) {
            t->pred[1][0] = a0;
            t->pred[1][1] = u0;
            t->pred[1][2] = da_du * 0.999999;
            t->have_pred = 1;
        } else {
            t->pred[1][0] = t->pred[0][0];
            t->pred[1][1] = t->pred[0][1];
            t->pred[1][2] = t->pred[0][2];
        }
        t->pred[0][0] = a;
        t->pred[0][1] = u;
        t->pred[0][2] = da_du;
        q = u * da_du;
        node[j][0] = u;
        node[j][1] = a;
        node[j][2] = v.P;
        node[j][3] = v.dP * q;
        node[j][4] = v.d;
        node[j][5] = v.dd * q;
    }
    /* compliant: hold the smaller part of z~ on this panel (sums in the nodes' build order,
     * j descending, as branch.py's list) */
    side = 0;
    if (mode == CF_COMPLIANT) {
        sP = 0.0;
        sD = 0.0;
        for (j = NODES - 1; j >= 0; --j)
            sP += fabs(node[j][2]) + fabs(node[j][3]);
        for (j = NODES - 1; j >= 0; --j)
            sD += fabs(node[j][4]) + fabs(node[j][5]);
        side = ik * sP > sD;
    }
    held_d = mode == CF_LOAD || side;
    k = ik > 0.0 ? 1.0 / ik : 0.0;
    for (j = 0; j < NODES; ++j) {
        cols[0][j] = node[j][1];
        cols[1][j] = held_d ? node[j][4] : node[j][2];
        cols[2][j] = held_d ? node[j][5] : node[j][3];
        if (side)
            integrand[j] = k * node[j][4] * 2.0 * node[j][0];
        else
            integrand[j] = (mode == CF_LOAD ? node[j][4] : node[j][2]) * 2.0 * node[j][0];
    }
    g = 1.0 / half;
    row[0] = g;
    row[1] = mid * g;
    for (c = 0; c < 3; ++c)
        fit((const double(*)[NODES])t->M, cols[c], row + 2 + c * NODES);
    /* the potential column, continued from the left edge in this panel's form */
    X0 = mode == CF_LOAD ? t->left_P : X_end + u0 * u0;
    if (t->left_side < 0)
        W0 = from_pi(t, side, t->left_value, X0, t->left_P, t->left_d);
    else if (t->left_side != side)
        W0 = from_pi(t, side, to_pi(t, t->left_side, t->left_value, X0, t->left_P, t->left_d),
                     X0, t->left_P, t->left_d);
    else
        W0 = t->left_value;
    fit((const double(*)[NODES])t->M, integrand, cf);
    integral(cf, half, W0, Wc);
    sumW = 0.0;
    for (j = 0; j <= NODES; ++j) {
        row[2 + 3 * NODES + j] = Wc[j];
        sumW += Wc[j];
    }
    t->dside[t->n_panels] = side;
    t->left_side = side;
    t->left_value = sumW;
    t->left_P = v1.P;
    t->left_d = v1.d;
    *u1_out = u1;
    return CF_OK;
}

/* The least u2 whose u = (u2 > 0 ? sqrt(u2) : 0), as the law takes u from X - X_end, is
 * >= the edge e: -inf for e <= 0; else near e^2, found exactly by stepping one double at a
 * time (sqrt is correctly rounded and monotone, so u >= e exactly when u2 >= it). */
static double sqrt_threshold(double e)
{
    double t;
    if (!(e > 0.0))
        return -HUGE_VAL;
    t = e * e;
    while (!(sqrt(t) >= e))
        t = nextafter(t, HUGE_VAL);
    while (t > 0.0 && sqrt(nextafter(t, 0.0)) >= e)
        t = nextafter(t, 0.0);
    return t > 0.0 ? t : nextafter(0.0, 1.0);
}

/* BranchTable._grow_up: the next chunk of CF_BRANCH_CHUNK panels above the built range */
static int grow_up(cf_BranchTable *t)
{
    double a0;
    long k;
    int i, st;
    if (t->n_panels == 0) {
        cf_KernelValues v0;
        if (t->adhesive) {
            double e;
            a0 = t->a_end;
            k = (long)floor((log(a0) - t->anchor_log) / t->q_log) + 1;
            /* no sliver panel at the branch end, but never skip an edge on a beta-table
             * node (even k) unless it is within 1e-3 of the end */
            e = edge(t, k);
            if (e < a0 * 1.001 || (e < a0 * exp(0.5 * t->q_log) &&
                                   (k % CF_BRANCH_SUBPANELS != 0 || t->table_free)))
                k += 1;
            st = cf_kernel_eval(&t->kern, a0, &v0);
            if (st != CF_OK)
                return st;
            t->left_side = t->mode == CF_COMPLIANT ? -1 : 0;
            t->left_value = 0.0;       /* the column starts at 0 at the end */
        } else {
            k = 1;
            a0 = edge(t, 0);
            st = cf_kernel_eval(&t->kern, a0, &v0);
            if (st != CF_OK)
                return st;
            t->left_side = -1;         /* Pi(a0) = int_0^a0 P dd, the first panel's form */
            st = cf_branch_work(&t->kern, 0.0, a0, &t->left_value);
            if (st != CF_OK)
                return st;
        }
        t->left_P = v0.P;
        t->left_d = v0.d;
        t->a_edges[0] = a0;
        if (t->adhesive) {
            t->u_edges[0] = 0.0;
        } else {
            double X0, dX0;
            cf_control(t->mode, t->ik, &v0, &X0, &dX0);
            t->u_edges[0] = sqrt(X0 > 0.0 ? X0 : 0.0);
        }
        t->u2_min[0] = sqrt_threshold(t->u_edges[0]);
        t->have_pred = 0;
    } else {
        a0 = t->a_edges[t->n_panels];
        k = t->k_next;
    }
    for (i = 0; i < CF_BRANCH_CHUNK; ++i) {
        double a1 = edge(t, k), u1;
        st = panel(t, a0, a1, t->u_edges[t->n_panels], &u1);
        if (st != CF_OK)
            return st;
        t->u_edges[t->n_panels + 1] = u1;
        t->u2_min[t->n_panels + 1] = sqrt_threshold(u1);
        t->a_edges[t->n_panels + 1] = a1;
        ++t->n_panels;
        a0 = a1;
        ++k;
    }
    t->k_next = k;
    ++t->chunks;
    return CF_OK;
}

int cf_branch_table_init(cf_BranchTable *t, const cf_Kernel *k, int mode, double ik,
                         const cf_BranchEnd *end)
{
    const double H = log(10.0) / 16.0;   /* the beta-tables' node spacing in ln beta */
    double anchor;
    t->kern = *k;
    t->mode = mode;
    t->ik = ik;
    t->adhesive = k->adhesive;
    t->X_end = k->adhesive ? end->X_min : 0.0;
    t->a_end = k->adhesive ? end->a_lo : 0.0;
    t->q_log = H / (double)CF_BRANCH_SUBPANELS;
    t->q = exp(t->q_log);
    t->table_free = k->jkr || k->w == 0.0;
    if (t->table_free) {
        anchor = k->adhesive ? t->a_end : CF_ADHESIONLESS_START;
    } else {
        /* a radius with beta = w/a~ on a node x0 + j h of the tables' grid (x = ln beta);
         * for W = 0 the one just below ADHESIONLESS_START */
        anchor = k->w * exp(-cf_hertz_table.x0);
        if (!k->adhesive) {
            double kk = floor((log(CF_ADHESIONLESS_START) - log(anchor)) / t->q_log);
            anchor *= exp(kk * t->q_log);
        }
    }
    t->anchor_log = log(anchor);
    cheb_nodes(t->T);
    lagrange_monomials(t->T, t->M);
    t->n_panels = 0;
    t->chunks = 0;
    t->k_next = 0;
    return grow_up(t);
}

int cf_branch_covers(cf_BranchTable *t, double u, int *covered)
{
    const double *e = t->u_edges;
    int st;
    if (e[0] <= u && u <= e[t->n_panels]) {
        *covered = 1;
        return CF_OK;
    }
    if (!(u > e[t->n_panels]) || t->chunks >= CF_BRANCH_MAX_CHUNKS) {
        *covered = 0;
        return CF_OK;
    }
    while (u > e[t->n_panels] && t->chunks < CF_BRANCH_MAX_CHUNKS) {
        st = grow_up(t);
        if (st != CF_OK)
            return st;
    }
    *covered = e[0] <= u && u <= e[t->n_panels];
    return CF_OK;
}

/* How many of e[1 ... CF_BRANCH_CHUNK] (increasing) are <= x: all of e[1 ... 8] if e[8] is
 * (then those of e[9 ... 16]), else those of e[1 ... 8]; the same again on that half's
 * e[h + 4]; then the four left, compared at once.  A conditional move, not a branch, at each
 * halving (written out for CF_BRANCH_CHUNK = 16). */
static int count_chunk(const double *e, double x)
{
    int h = e[8] <= x ? 8 : 0;
    h += e[h + 4] <= x ? 4 : 0;
    e += h;
    return h + (((e[1] <= x) + (e[2] <= x)) + ((e[3] <= x) + (e[4] <= x)));
}

int cf_branch_index(const cf_BranchTable *t, double u)
{
    /* bisect_right(u_edges, u) - 1: the last edge <= u, capped at the top panel (u on the
     * top edge).  For u_edges[0] <= u that is the number of edges u_edges[1 ... n_panels]
     * <= u, capped at n_panels - 1.  The table is built in whole chunks of CF_BRANCH_CHUNK
     * panels, so it is CF_BRANCH_CHUNK c + the edges <= u among the CF_BRANCH_CHUNK above
     * the first of chunk c, c the number of chunks' first edges above u_edges[0] that are
     * <= u.  Compares that do not depend on each other (count_chunk): no chain of loads as
     * in a bisection, no branch on u.  The edges increase strictly, so this is the
     * index bisect_right gives. */
    const double *e = t->u_edges;
    int c = 0, i, k;
    for (k = 1; k < t->chunks; ++k)
        c += e[k * CF_BRANCH_CHUNK] <= u;
    i = c * CF_BRANCH_CHUNK + count_chunk(e + c * CF_BRANCH_CHUNK, u);
    if (i > t->n_panels - 1)
        i = t->n_panels - 1;
    return t->u_edges[0] <= u ? i : 0;   /* (u below the table: never asked, not covered) */
}

int cf_branch_index_u2(const cf_BranchTable *t, double u2)
{
    /* cf_branch_index(t, u) for u = (u2 > 0 ? sqrt(u2) : 0): the same count, of the edges'
     * thresholds u2_min <= u2 (u_edges[j] <= u exactly when u2_min[j] <= u2), so that it
     * needs no square root */
    const double *e = t->u2_min;
    int c = 0, i, k;
    for (k = 1; k < t->chunks; ++k)
        c += e[k * CF_BRANCH_CHUNK] <= u2;
    i = c * CF_BRANCH_CHUNK + count_chunk(e + c * CF_BRANCH_CHUNK, u2);
    if (i > t->n_panels - 1)
        i = t->n_panels - 1;
    return t->u2_min[0] <= u2 ? i : 0;
}

/* (count_chunk is written out for chunks of 16 panels) */
typedef char cf_chunk_is_16[CF_BRANCH_CHUNK == 16 ? 1 : -1];

/* (horner is written out for NODES = 8) */
typedef char cf_horner_nodes_is_8[NODES == 8 ? 1 : -1];

/* the degree NODES - 1 interpolant of coefficients c at x, by Horner's rule from the top
 * coefficient (v = v x + c_k, k = NODES - 2 ... 0: branch.py's nested form, same order) */
static double horner(const double c[NODES], double x)
{
    double v = c[7];
    v = v * x + c[6];
    v = v * x + c[5];
    v = v * x + c[4];
    v = v * x + c[3];
    v = v * x + c[2];
    v = v * x + c[1];
    return v * x + c[0];
}

/* the potential column, one degree more */
static double horner_column(const double c[NODES + 1], double x)
{
    return horner(c + 1, x) * x + c[0];
}

void cf_branch_panel_values(const cf_BranchTable *t, int i, double u, double out[4])
{
    const double *row = t->rows[i];
    const double x = u * row[0] - row[1];   /* t = u g - o on the panel */
    out[0] = horner(row + 2, x);
    out[1] = horner(row + 2 + NODES, x);
    out[2] = horner(row + 2 + 2 * NODES, x);
    out[3] = horner_column(row + 2 + 3 * NODES, x);
}

void cf_branch_panel_ay(const cf_BranchTable *t, int i, double u, double *a, double *y)
{
    const double *row = t->rows[i];
    const double x = u * row[0] - row[1];
    *a = horner(row + 2, x);
    *y = horner(row + 2 + NODES, x);
}

void cf_branch_values(const cf_BranchTable *t, double u, double out[4])
{
    cf_branch_panel_values(t, cf_branch_index(t, u), u, out);
}

double cf_branch_potential(const cf_BranchTable *t, double u)
{
    int i = cf_branch_index(t, u);
    double val[4], y, C, X;
    cf_branch_panel_values(t, i, u, val);
    y = val[1];
    C = val[3];
    X = t->X_end + u * u;
    if (t->mode == CF_DISPLACEMENT)
        return C;
    if (t->mode == CF_LOAD)
        return X * y - C;
    if (t->dside[i])
        return y * ((X - y) / t->ik + 0.5 * y / t->ik) - C;
    return C - 0.5 * t->ik * y * y;
}

double cf_branch_top_potential(const cf_BranchTable *t)
{
    return cf_branch_potential(t, t->u_edges[t->n_panels]);
}

size_t cf_branch_table_size(void)
{
    return sizeof(cf_BranchTable);
}
