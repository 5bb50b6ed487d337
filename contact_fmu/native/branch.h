/* branch.h -- the per-parameter branch table: an in-contact step of the law is one
 * interpolation (mirrors contact_fmu/law/branch.py, BranchTable).
 *
 * Hui et al. (2015), (28a) and (33), in the units of kernel.h.  For fixed parameters the
 * stable branch of a control mode is a fixed curve X(a~) rising from the branch end X_end
 * (dX/da~ = 0) to infinity; in u = sqrt(X - X_end) every quantity on it is analytic, the
 * end included.  The table holds, on panels in u, NODES-point Chebyshev interpolants (as
 * monomials in t in [-1, 1]) of
 *   a~(u); the conjugate output y (P~ displacement, d~ load; compliant, panel by panel,
 *   whichever of d~ and P~/k~ is the smaller part of z~: dside); v = u dy/du; and the
 *   potential column C(u) (one degree more), from which the branch work
 *   Pi = int P~ dd~ follows (branch.py's module docstring gives the forms).
 * Panel edges are the beta-tables' nodes a~_j = w e^-x_j refined SUBPANELS times; chunks of
 * CHUNK_PANELS panels are built on demand, outwards, in a fixed order, at most MAX_CHUNKS,
 * so every coefficient is a function of the parameters alone (and equal to the Python's,
 * bit for bit).
 *
 * Storage: cf_BranchTable has a fixed capacity (CF_BRANCH_PANELS panels, ~80 kB); the
 * caller provides it once per parameter set (the core allocates nothing).  Building a
 * chunk is computation only.  C99, no globals, no allocation, no I/O.
 */
#ifndef CONTACT_FMU_NATIVE_BRANCH_H
#define CONTACT_FMU_NATIVE_BRANCH_H

#include <stddef.h>

#include "energy.h"
#include "kernel.h"

#define CF_BRANCH_NODES 8          /* branch.NODES: Chebyshev nodes per panel */
#define CF_BRANCH_SUBPANELS 2      /* branch.SUBPANELS: panels per beta-table interval */
#define CF_BRANCH_CHUNK 16         /* branch.CHUNK_PANELS: panels built at a time */
#define CF_BRANCH_MAX_CHUNKS 16    /* branch.MAX_CHUNKS */
#define CF_BRANCH_PANELS (CF_BRANCH_CHUNK * CF_BRANCH_MAX_CHUNKS)
#define CF_ADHESIONLESS_START 1e-4 /* branch.ADHESIONLESS_START: W = 0 first radius [R] */
/* a row: g, o (t = u g - o), then the coefficients of a~, y, v (NODES each) and C (one more) */
#define CF_BRANCH_ROW (2 + 3 * CF_BRANCH_NODES + CF_BRANCH_NODES + 1)

typedef struct cf_BranchTable {
    cf_Kernel kern;
    int mode;
    double ik;              /* 1/k~ (compliant), else 0 */
    int adhesive;
    double X_end, a_end;    /* input and radius at the branch end (0 for W = 0) */
    double q, q_log;        /* panel ratio e^(h/SUBPANELS) in a~ and its log */
    int table_free;         /* JKR or w = 0: no beta-table joins to respect */
    double anchor_log;      /* ln of a radius on a beta-table node */
    double T[CF_BRANCH_NODES];                   /* branch._T, Chebyshev points */
    double M[CF_BRANCH_NODES][CF_BRANCH_NODES];  /* branch._M, Lagrange -> monomials */
    int n_panels, chunks;
    double u_edges[CF_BRANCH_PANELS + 1];
    double a_edges[CF_BRANCH_PANELS + 1];
    double rows[CF_BRANCH_PANELS][CF_BRANCH_ROW];
    int dside[CF_BRANCH_PANELS];  /* compliant: d~ held (1) or P~ (0) */
    /* the build's state between chunks (branch.py: _left_top, _k_next, _pred) */
    int left_side;          /* -1: left_value is the potential itself (branch.py's None) */
    double left_value, left_P, left_d;
    long k_next;
    int have_pred;
    double pred[2][3];      /* ((a, u, da/du) at the last node, at the one before) */
    /* u2_min[j]: the least u^2 = X - X_end whose u (u2 > 0 ? sqrt(u2) : 0) is >= u_edges[j]
     * (-inf for u_edges[j] = 0), for cf_branch_index_u2 */
    double u2_min[CF_BRANCH_PANELS + 1];
} cf_BranchTable;

/* BranchTable(kern, mode, ik, end): the first chunk.  Returns CF_OK, or the status of the
 * root finder or the work quadrature that failed. */
int cf_branch_table_init(cf_BranchTable *t, const cf_Kernel *k, int mode, double ik,
                         const cf_BranchEnd *end);

/* BranchTable.covers: *covered = whether u lies in the table, building further chunks
 * upwards (within CF_BRANCH_MAX_CHUNKS) if need be.  Never covers below the first edge. */
int cf_branch_covers(cf_BranchTable *t, double u, int *covered);

/* BranchTable.index: the panel holding u (u covered). */
int cf_branch_index(const cf_BranchTable *t, double u);

/* cf_branch_index(t, u) for u = (u2 > 0 ? sqrt(u2) : 0), from u2 itself (the same index,
 * without waiting for the square root). */
int cf_branch_index_u2(const cf_BranchTable *t, double u2);

/* BranchTable.values: (a~, y, u dy/du, C) at a covered u. */
void cf_branch_values(const cf_BranchTable *t, double u, double out[4]);

/* The same values on panel i (cf_branch_index(t, u)), for a caller that has the index. */
void cf_branch_panel_values(const cf_BranchTable *t, int i, double u, double out[4]);

/* Only the first two of them, a~ and y, on panel i (the same operations as there). */
void cf_branch_panel_ay(const cf_BranchTable *t, int i, double u, double *a, double *y);

/* BranchTable.potential: Pi(u) = int P~ dd~ up to the table's constant [E_s] (u covered). */
double cf_branch_potential(const cf_BranchTable *t, double u);

/* sizeof(cf_BranchTable), for callers that allocate it (and the tests' layout check). */
size_t cf_branch_table_size(void);

/* BranchTable.top_potential: Pi at the top edge of the built table. */
double cf_branch_top_potential(const cf_BranchTable *t);

#endif
