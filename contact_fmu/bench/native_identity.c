/* native_identity.c -- the y = x FMU: the baseline of the native contact FMU's benchmarks.
 *
 * A minimal FMI 2.0 Co-Simulation FMU in C99 with the contact FMU's variables, in the same
 * value-reference order (contact_fmu/native/fmi2.c, contact_fmu/fmu/slave.py):
 *
 *   0 R  1 mu  2 nu  3 sigma  4 W  5 control (String)  6 k_support  7 jkr_fast_path
 *   8 delta  9 F_applied  10 z                               -- inputs
 *   11 F  12 a  13 depth  14 in_contact  15 events  16 k_contact  17 W_ext  18 E_released
 *   19 omega  20 small_strain_ok                             -- outputs
 *
 * and no physics: every Real output is the control mode's input (F = delta in displacement
 * control, F = F_applied in load control, F = z in compliant control), in_contact and
 * small_strain_ok are true, events is 0.  It does what any FMU must do per call and nothing
 * more: check the instance, the arrays and every value reference, check the phase and the
 * step size in fmi2DoStep, keep the clock.  So a host loop over it costs the host's and the
 * calling convention's share of a step, and the native contact FMU's step in the same loop
 * costs that plus the law (contact_fmu/bench/native_cost.py).
 *
 * It is built with the native contact FMU's compiler and flags (contact_fmu/native/build.py
 * CFLAGS, fmu_build.py LINK_FLAGS) against fmpy's FMI 2.0 headers.  No globals, no I/O; the
 * instance is allocated through the importer's allocateMemory.
 */
#include <math.h>
#include <string.h>

#include "fmi2Functions.h"

#ifndef CF_GUID
#error "CF_GUID must be defined by the build (contact_fmu/bench/native_identity.py)"
#endif

#define N_REAL 11       /* parameters and inputs by value reference (5, 7 are not Real) */
#define VR_CONTROL 5
#define VR_JKR 7
#define VR_DELTA 8
#define VR_Z 10
#define VR_IN_CONTACT 14
#define VR_EVENTS 15
#define VR_SMALL_STRAIN 20

enum { PHASE_INSTANTIATED, PHASE_INIT, PHASE_STEP, PHASE_TERMINATED };

static const double START_REAL[N_REAL] = {1.0e-4, 1.0e3, 0.5, 0.02, 1.0e-4, 0.0, 0.1, 0.0,
                                          -1.0e-8, -1.0e-9, -1.0e-8};
static const char *const CONTROL_NAME[3] = {"displacement", "load", "compliant"};

typedef struct {
    fmi2CallbackFunctions cb;
    int phase;
    int mode;               /* 0 displacement, 1 load, 2 compliant: which input is x */
    int jkr;
    double real[N_REAL];
    double t_end;
} Identity;

static int is_real_output(fmi2ValueReference vr)
{
    return (vr >= 11 && vr <= 13) || (vr >= 16 && vr <= 19);
}

static int is_real_settable(fmi2ValueReference vr)
{
    return vr <= VR_Z && vr != VR_CONTROL && vr != VR_JKR;
}

static fmi2Status refuse(Identity *c, const char *text)
{
    if (c->cb.logger != NULL)
        c->cb.logger(c->cb.componentEnvironment, "identity", fmi2Error, "logStatusError",
                     "%s", text);
    return fmi2Error;
}

static void reset(Identity *c)
{
    memcpy(c->real, START_REAL, sizeof c->real);
    c->phase = PHASE_INSTANTIATED;
    c->mode = 0;
    c->jkr = 1;
    c->t_end = 0.0;
}

/* --- common functions ------------------------------------------------------------------ */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean on, size_t n,
                               const fmi2String cats[])
{
    (void)on;
    (void)n;
    (void)cats;
    return comp ? fmi2OK : fmi2Error;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Identity *c;
    (void)name;
    (void)resources;
    (void)visible;
    (void)loggingOn;
    if (functions == NULL || functions->allocateMemory == NULL || functions->freeMemory == NULL
        || type != fmi2CoSimulation || guid == NULL || strcmp(guid, CF_GUID) != 0)
        return NULL;
    c = (Identity *)functions->allocateMemory(1, sizeof *c);
    if (c == NULL)
        return NULL;
    memset(c, 0, sizeof *c);
    c->cb = *functions;
    reset(c);
    return c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    Identity *c = (Identity *)comp;
    if (c != NULL)
        c->cb.freeMemory(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tolDefined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stopDefined, fmi2Real stop)
{
    Identity *c = (Identity *)comp;
    (void)tolDefined;
    (void)tol;
    (void)stopDefined;
    (void)stop;
    if (c == NULL || c->phase != PHASE_INSTANTIATED)
        return fmi2Error;
    c->t_end = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    Identity *c = (Identity *)comp;
    if (c == NULL || c->phase != PHASE_INSTANTIATED)
        return fmi2Error;
    c->phase = PHASE_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    Identity *c = (Identity *)comp;
    if (c == NULL || c->phase != PHASE_INIT)
        return fmi2Error;
    c->phase = PHASE_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    Identity *c = (Identity *)comp;
    if (c == NULL || c->phase != PHASE_STEP)
        return fmi2Error;
    c->phase = PHASE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    Identity *c = (Identity *)comp;
    if (c == NULL)
        return fmi2Error;
    reset(c);
    return fmi2OK;
}

/* --- get and set ----------------------------------------------------------------------- */
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    Identity *c = (Identity *)comp;
    size_t i;
    if (c == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return refuse(c, "fmi2GetReal: NULL array");
    for (i = 0; i < nvr; i++)
        if (!(is_real_settable(vr[i]) || is_real_output(vr[i])))
            return refuse(c, "fmi2GetReal: not a Real variable");
    for (i = 0; i < nvr; i++)
        value[i] = is_real_output(vr[i]) ? c->real[VR_DELTA + c->mode] : c->real[vr[i]];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    Identity *c = (Identity *)comp;
    size_t i;
    if (c == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return refuse(c, "fmi2GetInteger: NULL array");
    for (i = 0; i < nvr; i++)
        if (vr[i] != VR_EVENTS)
            return refuse(c, "fmi2GetInteger: not an Integer variable");
    for (i = 0; i < nvr; i++)
        value[i] = 0;
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    Identity *c = (Identity *)comp;
    size_t i;
    if (c == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return refuse(c, "fmi2GetBoolean: NULL array");
    for (i = 0; i < nvr; i++)
        if (vr[i] != VR_JKR && vr[i] != VR_IN_CONTACT && vr[i] != VR_SMALL_STRAIN)
            return refuse(c, "fmi2GetBoolean: not a Boolean variable");
    for (i = 0; i < nvr; i++)
        value[i] = vr[i] == VR_JKR ? c->jkr : fmi2True;
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    Identity *c = (Identity *)comp;
    size_t i;
    if (c == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return refuse(c, "fmi2GetString: NULL array");
    for (i = 0; i < nvr; i++)
        if (vr[i] != VR_CONTROL)
            return refuse(c, "fmi2GetString: not a String variable");
    for (i = 0; i < nvr; i++)
        value[i] = CONTROL_NAME[c->mode];
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    Identity *c = (Identity *)comp;
    size_t i;
    if (c == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return refuse(c, "fmi2SetReal: NULL array");
    for (i = 0; i < nvr; i++)
        if (!is_real_settable(vr[i]))
            return refuse(c, "fmi2SetReal: not a Real variable that can be set");
    for (i = 0; i < nvr; i++)
        c->real[vr[i]] = value[i];
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    Identity *c = (Identity *)comp;
    (void)vr;
    (void)value;
    if (c == NULL)
        return fmi2Error;
    return nvr == 0 ? fmi2OK : refuse(c, "fmi2SetInteger: no Integer variable can be set");
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    Identity *c = (Identity *)comp;
    size_t i;
    if (c == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return refuse(c, "fmi2SetBoolean: NULL array");
    for (i = 0; i < nvr; i++)
        if (vr[i] != VR_JKR)
            return refuse(c, "fmi2SetBoolean: not a Boolean variable that can be set");
    for (i = 0; i < nvr; i++)
        c->jkr = value[i] != fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    Identity *c = (Identity *)comp;
    size_t i;
    int k, mode = c ? c->mode : 0;
    if (c == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return refuse(c, "fmi2SetString: NULL array");
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_CONTROL || value[i] == NULL)
            return refuse(c, "fmi2SetString: not a String variable that can be set");
        for (k = 0; k < 3 && strcmp(value[i], CONTROL_NAME[k]) != 0; k++)
            ;
        if (k == 3)
            return refuse(c, "fmi2SetString: control must be displacement, load or compliant");
        mode = k;
    }
    c->mode = mode;
    return fmi2OK;
}

/* --- FMU state and derivatives: not supported (the bench never calls them) ------------- */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s)
{
    (void)c;
    (void)s;
    return fmi2Error;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s)
{
    (void)c;
    (void)s;
    return fmi2Error;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s)
{
    (void)c;
    (void)s;
    return fmi2Error;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n)
{
    (void)c;
    (void)s;
    (void)n;
    return fmi2Error;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n)
{
    (void)c;
    (void)s;
    (void)b;
    (void)n;
    return fmi2Error;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n,
                                   fmi2FMUstate *s)
{
    (void)c;
    (void)b;
    (void)n;
    (void)s;
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[])
{
    (void)c;
    (void)u;
    (void)nu;
    (void)z;
    (void)nz;
    (void)dv;
    (void)dz;
    return fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    (void)c;
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    (void)c;
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return fmi2Error;
}

/* --- co-simulation --------------------------------------------------------------------- */
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noPrior)
{
    Identity *c = (Identity *)comp;
    (void)noPrior;
    if (c == NULL)
        return fmi2Error;
    if (c->phase != PHASE_STEP)
        return refuse(c, "fmi2DoStep: not initialized");
    if (!(h > 0.0) || !isfinite(h) || !isfinite(t))
        return fmi2Discard;
    c->t_end = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    (void)c;
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v)
{
    (void)c;
    (void)s;
    (void)v;
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *v)
{
    Identity *c = (Identity *)comp;
    if (c == NULL || v == NULL || s != fmi2LastSuccessfulTime)
        return fmi2Discard;
    *v = c->t_end;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v)
{
    (void)c;
    (void)s;
    (void)v;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v)
{
    (void)c;
    (void)s;
    (void)v;
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v)
{
    (void)c;
    (void)s;
    (void)v;
    return fmi2Discard;
}
