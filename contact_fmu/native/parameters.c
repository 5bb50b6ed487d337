/* parameters.c -- the accepted box, the Python's messages and the law's scales (mirrors
 * law/parameters.py and ContactLaw.__init__ in law/machine.py).  See parameters.h. */
#include "parameters.h"

#include <math.h>

#include "numfmt.h"

#define CF_PI 3.141592653589793  /* math.pi */

/* a message being written into the caller's buffer (truncated, always NUL-terminated) */
typedef struct {
    char *out;
    size_t n, len;
} Msg;

static void msg_init(Msg *m, char *out, size_t n)
{
    m->out = out;
    m->n = out != NULL ? n : 0;
    m->len = 0;
    if (m->n > 0)
        out[0] = '\0';
}

static void msg_str(Msg *m, const char *s)
{
    for (; *s; ++s) {
        if (m->len + 1 < m->n) {
            m->out[m->len++] = *s;
            m->out[m->len] = '\0';
        }
    }
}

/* {v} / {v!r} of a float */
static void msg_repr(Msg *m, double v)
{
    char t[CF_NUM_TEXT];
    cf_fmt_repr(v, t, sizeof t);
    msg_str(m, t);
}

/* {v:g}, {v:.6g} */
static void msg_g(Msg *m, double v)
{
    char t[CF_NUM_TEXT];
    cf_fmt_g(v, 6, t, sizeof t);
    msg_str(m, t);
}

static void msg_int(Msg *m, int v)
{
    char t[16];
    int i = 0, j;
    unsigned u = v < 0 ? 0u - (unsigned)v : (unsigned)v;
    do {
        t[i++] = (char)('0' + u % 10u);
        u /= 10u;
    } while (u != 0);
    if (v < 0)
        t[i++] = '-';
    for (j = i - 1; j >= 0; --j) {
        char c[2];
        c[0] = t[j];
        c[1] = '\0';
        msg_str(m, c);
    }
}

/* parameters.finite: "{name} must be finite (got {v} {unit})" */
static int finite_or_refuse(Msg *m, const char *name, double v, const char *unit)
{
    if (isfinite(v))
        return 1;
    msg_str(m, name);
    msg_str(m, " must be finite (got ");
    msg_repr(m, v);
    msg_str(m, " ");
    msg_str(m, unit);
    msg_str(m, ")");
    return 0;
}

/* "{name} must be {rel} (got {v} {unit})" */
static int refuse(Msg *m, const char *name, const char *rel, double v, const char *unit)
{
    msg_str(m, name);
    msg_str(m, " must be ");
    msg_str(m, rel);
    msg_str(m, " (got ");
    msg_repr(m, v);
    if (unit[0] != '\0') {
        msg_str(m, " ");
        msg_str(m, unit);
    }
    msg_str(m, ")");
    return CF_BAD_PARAMETER;
}

int cf_check_parameters(const cf_Parameters *p, char *msg, size_t n)
{
    static const char *const names[4] = {"radius", "shear_modulus", "surface_tension",
                                         "work_of_adhesion"};
    static const char *const units[4] = {"m", "Pa", "N/m", "J/m^2"};
    static const double lo[4] = {CF_RADIUS_MIN, CF_SHEAR_MODULUS_MIN, 0.0,
                                 CF_WORK_OF_ADHESION_MIN};
    static const double hi[4] = {CF_RADIUS_MAX, CF_SHEAR_MODULUS_MAX, CF_SURFACE_TENSION_MAX,
                                 CF_WORK_OF_ADHESION_MAX};
    const double v[4] = {p->radius, p->shear_modulus, p->surface_tension,
                         p->work_of_adhesion};
    Msg m;
    int i;
    msg_init(&m, msg, n);
    for (i = 0; i < 4; ++i)
        if (!finite_or_refuse(&m, names[i], v[i], units[i]))
            return CF_BAD_PARAMETER;
    if (!finite_or_refuse(&m, "poisson_ratio", p->poisson_ratio, ""))
        return CF_BAD_PARAMETER;
    if (p->radius <= 0.0)
        return refuse(&m, "radius", "> 0", p->radius, "m");
    if (p->shear_modulus <= 0.0)
        return refuse(&m, "shear_modulus", "> 0", p->shear_modulus, "Pa");
    if (p->surface_tension < 0.0)
        return refuse(&m, "surface_tension", ">= 0", p->surface_tension, "N/m");
    if (p->work_of_adhesion < 0.0)
        return refuse(&m, "work_of_adhesion", ">= 0", p->work_of_adhesion, "J/m^2");
    if (!(0.0 <= p->poisson_ratio && p->poisson_ratio <= 0.5))
        return refuse(&m, "poisson_ratio", "in [0, 0.5]", p->poisson_ratio, "");
    for (i = 0; i < 4; ++i) {
        if (!((lo[i] <= v[i] && v[i] <= hi[i]) || (v[i] == 0.0 && i == 3))) {
            msg_str(&m, names[i]);
            msg_str(&m, " must be in [");
            msg_g(&m, lo[i]);
            msg_str(&m, ", ");
            msg_g(&m, hi[i]);
            msg_str(&m, "] ");
            msg_str(&m, units[i]);
            if (i == 3)
                msg_str(&m, " or 0");
            msg_str(&m, " (got ");
            msg_repr(&m, v[i]);
            msg_str(&m, " ");
            msg_str(&m, units[i]);
            msg_str(&m, "): outside, the law's scales leave the verified range");
            return CF_BAD_PARAMETER;
        }
    }
    return CF_OK;
}

/* ContactParameters.effective_shear_modulus: mu/(2(1 - nu)) [Pa] (section 5) */
static double effective_modulus(const cf_Parameters *p)
{
    return p->shear_modulus / (2.0 * (1.0 - p->poisson_ratio));
}

/* theory.omega_from_si: omega = sigma/[(mu R)^(2/3) (9 pi W/4)^(1/3)] (29a) [1] */
static double omega_from_si(double R, double mu, double s, double W)
{
    return s / (pow(mu * R, 2.0 / 3.0) * pow(2.25 * CF_PI * W, 1.0 / 3.0));
}

/* theory.length_scale: a_s = (9 pi W/4 mu)^(1/3) R^(2/3)/2 (10a), (27b) [m] */
static double length_scale(double R, double mu, double W)
{
    return 0.5 * pow(2.25 * CF_PI * W / mu, 1.0 / 3.0) * pow(R, 2.0 / 3.0);
}

double cf_parameters_omega(const cf_Parameters *p)
{
    if (p->surface_tension == 0.0)
        return 0.0;
    if (p->work_of_adhesion == 0.0)
        return HUGE_VAL;
    return omega_from_si(p->radius, effective_modulus(p), p->surface_tension,
                         p->work_of_adhesion);
}

int cf_law_scales(const cf_Parameters *p, int mode, double support_stiffness, cf_Scales *out,
                  char *msg, size_t n)
{
    static const char *const names[5] = {"length", "force", "depth", "energy", "stiffness"};
    cf_Scales s;
    double k = HUGE_VAL, mu, R, sg, W, v[5];
    Msg m;
    int i, st;
    st = cf_check_parameters(p, msg, n);
    if (st != CF_OK)
        return st;
    msg_init(&m, msg, n);
    if (mode != CF_DISPLACEMENT && mode != CF_LOAD && mode != CF_COMPLIANT) {
        msg_str(&m, "control must be 'displacement', 'load' or 'compliant' (got mode ");
        msg_int(&m, mode);
        msg_str(&m, ")");
        return CF_BAD_PARAMETER;
    }
    if (mode == CF_COMPLIANT) {
        k = support_stiffness;
        if (!finite_or_refuse(&m, "support_stiffness", k, "N/m"))
            return CF_BAD_PARAMETER;
        if (k <= 0.0)
            return refuse(&m, "support_stiffness", "> 0", k, "N/m");
    }
    mu = effective_modulus(p);
    R = p->radius;
    sg = p->surface_tension;
    W = p->work_of_adhesion;
    s.mode = mode;
    s.adhesive = W > 0.0;
    if (s.adhesive) {
        s.L = length_scale(R, mu, W);
        s.F = 1.5 * CF_PI * R * W;                 /* theory.load_scale (10b) */
        s.D = pow(length_scale(R, mu, W), 2.0) / (3.0 * R);   /* theory.depth_scale (33) */
        s.w = cf_parameters_omega(p);
    } else {   /* lengths by R, so beta = (sigma/2 mu R)/a~; Hertz scales for load and depth */
        s.L = R;
        s.D = R;
        s.w = sg / (2.0 * mu * R);
        s.F = 16.0 * mu * R * R / 3.0;
    }
    s.E = s.F * s.D;
    s.S = s.F / s.D;
    /* a guard only: over the box these scales lie within 1e-52 ... 1e25 */
    v[0] = s.L;
    v[1] = s.F;
    v[2] = s.D;
    v[3] = s.E;
    v[4] = s.S;
    for (i = 0; i < 5; ++i) {
        if (!(isfinite(v[i]) && v[i] >= 1e-290)) {
            msg_str(&m, "parameters out of the representable range: the ");
            msg_str(&m, names[i]);
            msg_str(&m, " scale is ");
            msg_repr(&m, v[i]);
            msg_str(&m, " (R = ");
            msg_repr(&m, R);
            msg_str(&m, " m, mu = ");
            msg_repr(&m, mu);
            msg_str(&m, " Pa, W = ");
            msg_repr(&m, W);
            msg_str(&m, " J/m^2)");
            return CF_BAD_PARAMETER;
        }
    }
    if (s.adhesive && s.w > CF_OMEGA_MAX) {
        msg_str(&m, "surface_tension too large for work_of_adhesion: omega = ");
        msg_g(&m, s.w);
        msg_str(&m, " exceeds ");
        msg_g(&m, CF_OMEGA_MAX);
        msg_str(&m, " (the law is verified to there; the liquid-like limit omega -> inf is "
                    "reached to rounding long before)");
        return CF_BAD_PARAMETER;
    }
    s.k = mode == CF_COMPLIANT ? k * s.D / s.F : HUGE_VAL;
    if (mode == CF_COMPLIANT && !(CF_K_HAT_MIN <= s.k && s.k <= CF_K_HAT_MAX)) {
        msg_str(&m, "support_stiffness must be within ");
        msg_g(&m, CF_K_HAT_MIN);
        msg_str(&m, " \xe2\x80\xa6 ");   /* U+2026 HORIZONTAL ELLIPSIS, in UTF-8 */
        msg_g(&m, CF_K_HAT_MAX);
        msg_str(&m, " times the contact's stiffness scale ");
        msg_g(&m, s.S);
        msg_str(&m, " N/m (got ");
        msg_repr(&m, k);
        msg_str(&m, " N/m): beyond, use control='load' (k \xe2\x86\x92 0) or "  /* U+2192 */
                    "'displacement' (k \xe2\x86\x92 \xe2\x88\x9e)");            /* U+221E */
        return CF_BAD_PARAMETER;
    }
    s.k_si = k;
    s.omega = cf_parameters_omega(p);
    s.R5 = 0.2 * R;
    s.in_scale = 1.0 / (mode == CF_LOAD ? s.F : s.D);
    s.ik = 1.0 / s.k;
    *out = s;
    return CF_OK;
}
