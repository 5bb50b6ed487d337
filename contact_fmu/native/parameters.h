/* parameters.h -- the accepted parameter box and the law's scales (mirrors
 * contact_fmu/law/parameters.py, ContactParameters, and the checks and scales of
 * ContactLaw.__init__ in contact_fmu/law/machine.py).
 *
 * Hui et al. (2015): a rigid sphere of radius R on an elastic substrate (shear modulus mu,
 * Poisson ratio nu, surface tension sigma) with work of adhesion W.  The scales are those of
 * the omega-theory (10a,b), (27), (29a), (33); a compressible substrate enters only through
 * mu -> mu/(2(1 - nu)) (section 5).  A refusal returns CF_BAD_PARAMETER and fills the
 * caller's message buffer with the text of the Python's ValueError, numbers written as
 * Python writes them (numfmt.h).  C99, no globals, no allocation, no I/O.
 */
#ifndef CONTACT_FMU_NATIVE_PARAMETERS_H
#define CONTACT_FMU_NATIVE_PARAMETERS_H

#include <stddef.h>

#include "kernel.h"

#define CF_BAD_PARAMETER 8  /* refused parameters: the message says which and why */
#define CF_MESSAGE_SIZE 320 /* a buffer this long holds every message in full */

/* the accepted SI box (parameters.RANGES) */
#define CF_RADIUS_MIN 1e-12
#define CF_RADIUS_MAX 1e3
#define CF_SHEAR_MODULUS_MIN 1e-6
#define CF_SHEAR_MODULUS_MAX 1e15
#define CF_SURFACE_TENSION_MAX 1e9
#define CF_WORK_OF_ADHESION_MIN 1e-15
#define CF_WORK_OF_ADHESION_MAX 1e9
/* machine.OMEGA_MAX, machine.K_HAT_RANGE */
#define CF_OMEGA_MAX 1e12
#define CF_K_HAT_MIN 1e-16
#define CF_K_HAT_MAX 1e16

/* Material and geometry (SI), the fields of ContactParameters. */
typedef struct cf_Parameters {
    double radius;            /* R [m] */
    double shear_modulus;     /* mu [Pa] */
    double surface_tension;   /* sigma [N/m] */
    double work_of_adhesion;  /* W [J/m^2] */
    double poisson_ratio;     /* nu [1] */
} cf_Parameters;

/* The law's scales for one parameter set and control mode (ContactLaw._L, _F, ...). */
typedef struct cf_Scales {
    int mode;          /* CF_DISPLACEMENT, CF_LOAD or CF_COMPLIANT */
    int adhesive;      /* W > 0 */
    double L;          /* length scale [m]: a_s (10a) if adhesive, else R */
    double F;          /* force scale [N]: P_s = 3 pi R W/2 (10b), else 16 mu R^2/3 */
    double D;          /* depth scale [m]: d_s = a_s^2/(3R) (33), else R */
    double E;          /* energy scale F D [J] */
    double S;          /* stiffness scale F/D [N/m] */
    double w;          /* the kernel's beta a~: omega (29a), else sigma/(2 mu R) */
    double k;          /* k~ = k D/F (compliant), else inf */
    double k_si;       /* k [N/m] (compliant), else inf */
    double omega;      /* ContactParameters.omega: 0 if sigma = 0, inf if W = 0 < sigma */
    double R5;         /* 0.2 R [m], the small-strain limit a/R <= 0.2 */
    double in_scale;   /* 1/F (load control), else 1/D */
    double ik;         /* 1/k~: 0 unless compliant */
} cf_Scales;

/* ContactParameters.__post_init__: each value finite, R > 0, mu > 0, sigma >= 0, W >= 0,
 * 0 <= nu <= 0.5, then R, mu, sigma, W within the box (W may be 0).  Returns CF_OK, or
 * CF_BAD_PARAMETER with the Python's message in msg (at most n bytes, NUL-terminated). */
int cf_check_parameters(const cf_Parameters *p, char *msg, size_t n);

/* omega (29a) with mu the effective modulus mu/(2(1 - nu)) (ContactParameters.omega). */
double cf_parameters_omega(const cf_Parameters *p);

/* ContactLaw(params, control, support_stiffness): cf_check_parameters, then the scales and
 * their guard, omega <= CF_OMEGA_MAX when W > 0, and for compliant control k finite, > 0
 * and k~ within [CF_K_HAT_MIN, CF_K_HAT_MAX] (support_stiffness is ignored otherwise).
 * Returns CF_OK with *out set, or CF_BAD_PARAMETER with the Python's message (*out
 * untouched).  A mode outside the three is refused with a message naming it by number. */
int cf_law_scales(const cf_Parameters *p, int mode, double support_stiffness, cf_Scales *out,
                  char *msg, size_t n);

#endif
