/* tables.h -- the beta-table evaluator of the native core (mirrors contact_fmu/tables.py).
 *
 * Hui, Liu, Salez, Raphael, Jagota (2015), section 3: the Hertz-like load and displacement
 * (17a,b) are
 *
 *     P_H = (16 mu a^3 / 3R) Pbar_H(beta),   delta_H = (a^2/R) deltabar_H(beta),
 *     beta = sigma / (2 mu a)   (15d),
 *
 * and the compliance phi (18b) and Lambda = phi + beta dphi/dbeta (28b) follow from them.
 * All four are dimensionless functions of beta; every derivative here is d/dbeta.
 *
 * The data (struct cf_HertzTable) is generated from the committed tables/hertz_tables.json
 * by contact_fmu/native/gen_tables.py (at build time; the tables stay the one source of
 * truth): the per-interval polynomial coefficients that tables.py builds at load, the
 * asymptotic tail series (19), (22), (24) and the beta = 0 limits, float for float.  The
 * evaluator runs the same operations in the same order as tables.py's scalar path, so that
 * with IEEE doubles, no FMA contraction (-ffp-contract=off) and the same libm (log, pow) its
 * results are bit-identical to the Python's.
 *
 * Rules of the core: C99, no mutable globals, no allocation, no I/O.
 */
#ifndef CONTACT_FMU_NATIVE_TABLES_H
#define CONTACT_FMU_NATIVE_TABLES_H

/* Degree of the local polynomials in t = (ln beta - x_i)/h (tables.DEGREE). */
#define CF_TABLE_DEGREE 7
/* Coefficients per interval: P_H, P_H_x, delta_H, delta_H_x, phi, phi_x (8 each) and the
 * derivative of the phi_x polynomial (7): tables.py's 55 coefficient columns. */
#define CF_TABLE_NCOEF 55
/* Fixed capacities of one tail series (the generator refuses data that does not fit;
 * tables.py refuses log powers above 16 in the file). */
#define CF_SERIES_MAX_EXPONENTS 24
#define CF_SERIES_MAX_TERMS 32
#define CF_SERIES_MAX_LOG_POWER 16

/* Status of the evaluator. */
#define CF_OK 0
#define CF_BAD_BETA 1 /* beta is NaN, negative or +inf: "beta must be a finite number >= 0
                         (beta = sigma/(2 mu a))", as tables.py's ValueError */

/* Hertz-like factors at one beta (all dimensionless; derivatives are d/dbeta), in the
 * order of tables.HertzValues. */
typedef struct cf_HertzValues {
    double P_H, dP_H;
    double delta_H, ddelta_H;
    double phi, dphi;
    double Lambda, dLambda;
} cf_HertzValues;

/* One term c beta^k (ln beta)^j of a tail series; k is given as the index of its exponent
 * in cf_Series.exponents (so that each power of beta is computed once, as in tables.py). */
typedef struct cf_SeriesTerm {
    int k_index;
    int j;
    double c;
} cf_SeriesTerm;

/* An asymptotic series f = sum c beta^k L^j (L = ln beta) as tables._Series evaluates it:
 * g_0 = f and g_m = beta^(m-1) f^(m), m = 1, 2, 3, each a list of terms summed in order. */
typedef struct cf_Series {
    int n_exponents;
    double exponents[CF_SERIES_MAX_EXPONENTS];
    int jmax;
    int n_terms[4];
    cf_SeriesTerm terms[4][CF_SERIES_MAX_TERMS];
} cf_Series;

/* The evaluator's data, as tables.HertzTable holds it after load. */
typedef struct cf_HertzTable {
    double x0;            /* ln beta of the first interval in use (HertzTable._x0) */
    double inv_h;         /* 1/h, h the node spacing in ln beta */
    int last;             /* index of the last interval (n_int_eval - 1) */
    double eval_beta_min; /* the interpolant covers [eval_beta_min, eval_beta_max] */
    double eval_beta_max;
    double huge_beta;     /* above it only the leading terms (tables.HUGE_BETA) */
    const double (*coef)[CF_TABLE_NCOEF]; /* last + 1 rows (HertzTable._coef_rows) */
    cf_Series small[2];   /* beta -> 0: P_H, delta_H (19) */
    cf_Series large[2];   /* beta -> inf: P_H, delta_H (22), (24) */
    cf_HertzValues zero;  /* beta = 0: values 1, derivatives their limits beta -> 0+ */
    double huge_c1, huge_c0, huge_d0; /* Pbar_H = c1 beta + c0, deltabar_H = ln beta + d0 */
    const char *source_sha256; /* the table file's sha256 field */
} cf_HertzTable;

/* The table generated from tables/hertz_tables.json (in the generated tables_data.c). */
extern const cf_HertzTable cf_hertz_table;

/* phi, phi', beta phi'', Lambda, Lambda' from g_m = beta^(m-1) f^(m) of f = Pbar_H, deltabar_H
 * ((18b), (28b); tables.compliance_scaled).  out[5] = {phi, dphi, beta d2phi, Lambda, dLambda}. */
void cf_compliance_scaled(double beta, const double P[4], const double D[4], double out[5]);

/* (f, f', beta f'', beta^2 f''') of one tail series at beta, given logb = ln beta
 * (tables._Series.__call__). */
void cf_series_eval(const cf_Series *s, double beta, double logb, double out[4]);

/* Pbar_H, deltabar_H, phi (18b), Lambda (28b) and their beta-derivatives at beta = sigma/(2 mu a)
 * [1] from table t (tables.HertzTable.scalar).  Returns CF_OK, or CF_BAD_BETA (out untouched)
 * if beta is NaN, negative or infinite.  At beta = 0 the values are exactly 1 and the
 * derivatives their infinite limits beta -> 0+. */
int cf_table_values(const cf_HertzTable *t, double beta, cf_HertzValues *out);

/* cf_table_values on the generated table (tables.hertz_values). */
int cf_hertz_values(double beta, cf_HertzValues *out);

#endif
