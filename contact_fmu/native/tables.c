/* tables.c -- evaluator of the Hertz-like factors Pbar_H, deltabar_H, phi, Lambda at any
 * beta >= 0 (Hui et al. 2015, section 3); mirrors contact_fmu/tables.py's scalar path.
 *
 * Between the nodes: degree-7 local polynomials in t = (ln beta - x_i)/h, one set of eight
 * coefficients per quantity and interval (values and x-derivatives interpolated separately;
 * Lambda = phi + phi_x and Lambda_x = phi_x + phi_xx, (28b) exactly).  Outside: the
 * asymptotic series of (19) (beta -> 0) and (22), (24) (beta -> inf), with (18b), (28b) for
 * phi and Lambda; above huge_beta the leading terms only; at beta = 0 the limits.
 *
 * Every expression below is written in the order of operations of the Python it names, so
 * that the results are the same doubles (see tables.h).  C99, no globals, no allocation,
 * no I/O.
 */
#include "tables.h"

#include <math.h>

/* (18b), (28b) differentiated exactly, in the overflow-free form: from g_m = beta^(m-1) f^(m)
 * of f = Pbar_H (P) and f = deltabar_H (D), with N = deltabar_H - beta deltabar_H'/2 and
 * Den = Pbar_H - beta Pbar_H'/3, phi = N/Den (18b), Lambda = phi + beta phi' (28b).
 * tables.compliance_scaled. */
void cf_compliance_scaled(double beta, const double P[4], const double D[4], double out[5])
{
    double b = beta;
    double num = D[0] - 0.5 * b * D[1];
    double num1 = 0.5 * (D[1] - D[2]);            /* N' */
    double bnum2 = -0.5 * D[3];                   /* beta N'' */
    double den = P[0] - b * P[1] / 3.0;
    double den1 = (2.0 * P[1] - P[2]) / 3.0;      /* Den' */
    double bden2 = (P[2] - P[3]) / 3.0;           /* beta Den'' */
    double phi = num / den;
    double q = (num1 - phi * den1) / den;         /* phi' */
    /* phi'' from (N - phi Den)'' = 0: N'' - phi'' Den - 2 phi' Den' - phi Den'' = 0 (times beta) */
    double bq2 = (bnum2 - 2.0 * q * b * den1 - phi * bden2) / den;
    out[0] = phi;
    out[1] = q;
    out[2] = bq2;
    out[3] = phi + b * q;
    out[4] = 2.0 * q + bq2;
}

/* f = sum c beta^k L^j (L = ln beta) and g_m = beta^(m-1) f^(m), m = 1..3, each summed term
 * by term from s = 0 in the stored order (tables._Series.__call__): the tails (19) for
 * beta -> 0 and (22), (24) for beta -> inf, with their fitted and junction terms. */
void cf_series_eval(const cf_Series *s, double beta, double logb, double out[4])
{
    double bp[CF_SERIES_MAX_EXPONENTS];
    double lp[CF_SERIES_MAX_LOG_POWER + 1];
    int e, j, m, n;
    for (e = 0; e < s->n_exponents; ++e)
        bp[e] = pow(beta, s->exponents[e]);
    lp[0] = 1.0;
    for (j = 1; j <= s->jmax; ++j)
        lp[j] = lp[j - 1] * logb;
    for (m = 0; m < 4; ++m) {
        double acc = 0.0;
        for (n = 0; n < s->n_terms[m]; ++n) {
            const cf_SeriesTerm *term = &s->terms[m][n];
            acc = acc + term->c * bp[term->k_index] * lp[term->j];
        }
        out[m] = acc;
    }
}

/* The tails: P and D from the series pair, phi and Lambda by (18b), (28b)
 * (tables.HertzTable._from_series). */
static void from_series(const cf_Series pair[2], double beta, double logb, cf_HertzValues *out)
{
    double P[4], D[4], c[5];
    cf_series_eval(&pair[0], beta, logb, P);
    cf_series_eval(&pair[1], beta, logb, D);
    cf_compliance_scaled(beta, P, D, c);
    out->P_H = P[0];
    out->dP_H = P[1];
    out->delta_H = D[0];
    out->ddelta_H = D[1];
    out->phi = c[0];
    out->dphi = c[1];
    out->Lambda = c[3];
    out->dLambda = c[4];
}

/* beta > huge_beta: Pbar_H = c1 beta + c0 (22), deltabar_H = ln beta + d0 (24), so
 * phi = (ln beta + d0 - 1/2)/(k beta), phi' = (3/2 - ln beta - d0)/(k beta^2),
 * Lambda = 1/(k beta), Lambda' = -1/(k beta^2), k = 2 c1/3 = pi/2 ((18b), (28b)); the
 * neglected terms are O(ln beta / beta) < 1e-147 relative (tables.HertzTable._huge). */
static void huge(const cf_HertzTable *t, double beta, double logb, cf_HertzValues *out)
{
    double c1 = t->huge_c1, c0 = t->huge_c0, d0 = t->huge_d0;
    double k = 2.0 * c1 / 3.0;
    double u = 1.0 / beta;
    double a = logb + d0;
    out->P_H = c1 * beta + c0;
    out->dP_H = c1;
    out->delta_H = a;
    out->ddelta_H = u;
    out->phi = ((a - 0.5) / k) * u;
    out->dphi = ((1.5 - a) / k) * u * u;
    out->Lambda = u / k;
    out->dLambda = -(u / k) * u;
}

/* Degree-7 Horner sum of c[0..7] at t, nested as tables.py writes it. */
static double horner8(const double *c, double t)
{
    return c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * (c[5] + t * (c[6]
        + t * c[7]))))));
}

/* Degree-6 Horner sum of c[0..6] at t (the derivative of the phi_x polynomial). */
static double horner7(const double *c, double t)
{
    return c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * (c[5] + t * c[6])))));
}

/* Pbar_H, deltabar_H, phi (18b), Lambda (28b) and d/dbeta of each at beta (tables.py,
 * HertzTable._make_scalar's scalar() and _scalar_outside). */
int cf_table_values(const cf_HertzTable *t, double beta, cf_HertzValues *out)
{
    if (t->eval_beta_min <= beta && beta <= t->eval_beta_max) {
        double u = (log(beta) - t->x0) * t->inv_h;
        int i = (int)u;            /* int(u): truncation toward zero, as Python's */
        const double *a;
        double tt, r, phi, phix, phixx, px, dx;
        if (i > t->last)
            i = t->last;
        tt = u - (double)i;
        a = t->coef[i];
        r = 1.0 / beta;
        phi = horner8(a + 32, tt);
        phix = horner8(a + 40, tt);
        phixx = horner7(a + 48, tt);
        px = horner8(a + 8, tt);
        dx = horner8(a + 24, tt);
        out->P_H = horner8(a, tt);
        out->dP_H = px * r;                       /* dP/dbeta = P_x / beta */
        out->delta_H = horner8(a + 16, tt);
        out->ddelta_H = dx * r;
        out->phi = phi;
        out->dphi = phix * r;
        out->Lambda = phi + phix;                 /* (28b): Lambda = phi + phi_x */
        out->dLambda = (phix + phixx) * r;        /* Lambda_x = phi_x + phi_xx */
        return CF_OK;
    }
    if (beta != beta || beta < 0.0 || beta == HUGE_VAL)
        return CF_BAD_BETA;
    if (beta == 0.0) {
        *out = t->zero;
        return CF_OK;
    }
    if (beta > t->huge_beta) {
        huge(t, beta, log(beta), out);
        return CF_OK;
    }
    from_series(beta < t->eval_beta_min ? t->small : t->large, beta, log(beta), out);
    return CF_OK;
}

int cf_hertz_values(double beta, cf_HertzValues *out)
{
    return cf_table_values(&cf_hertz_table, beta, out);
}
