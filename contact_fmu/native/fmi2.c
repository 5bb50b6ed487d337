/* fmi2.c -- the FMI 2.0 Co-Simulation layer of the native contact FMU.
 *
 * The law itself is machine.h (Hui et al. 2015, the three-mode adhesive contact with surface
 * tension); this file only maps FMI calls onto it, with the variables of the pythonfmu FMU
 * (contact_fmu/fmu/slave.py: PARAMETERS, INPUTS, OUTPUTS) in the same value-reference order,
 * units [SI] and start values:
 *
 *   0 R [m]  1 mu [Pa]  2 nu [1]  3 sigma [N/m]  4 W [J/m2]  5 control (String)
 *   6 k_support [N/m]  7 jkr_fast_path (Boolean)          -- parameters (fixed)
 *   8 delta [m]  9 F_applied [N]  10 z [m]                 -- inputs
 *   11 F [N]  12 a [m]  13 depth [m]  14 in_contact (Boolean)  15 events (Integer)
 *   16 k_contact [N/m]  17 W_ext [J]  18 E_released [J]  19 omega [1]
 *   20 small_strain_ok (Boolean)                            -- outputs
 *
 * Outputs are direct feedthrough: the response cf_law_respond(x) to the input currently set
 * (not committed); fmi2DoStep commits the input (cf_law_step, which reuses that response).
 * The law (cf_Law) and its branch-table storage belong to the instance and are allocated once,
 * in fmi2Instantiate, through the importer's allocateMemory; nothing is allocated in a step
 * (only fmi2SetString, for the control text, and fmi2GetFMUstate allocate).
 *
 * Statuses (docs/native.md, "The FMI layer"): fmi2Discard for a doStep that is refused and
 * may be retried (bad input, time going backwards, a bad step size): nothing changes and
 * the instance is not terminated; fmi2Error for misuse the instance recovers from (unknown
 * value reference, NULL pointer, invalid parameter, a call out of order, a foreign FMU
 * state): nothing changes, fmi2Reset starts afresh; fmi2Fatal is never returned (an
 * instance that cannot be allocated is not made: fmi2Instantiate returns NULL).  Every
 * refusal is logged at category logStatusError.  User text (a control string, a law
 * message) only ever reaches the logger as the argument of "%s".  No globals, no I/O.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "machine.h"

/* The GUID: -DCF_GUID="{...}" in the project's builds, else the source FMU's generated
 * header (fmu_build.write_sources), so that an importer compiles sources/ as listed. */
#ifndef CF_GUID
#include "cf_guid.h"
#endif

#define N_VARS 21
#define VR_R 0
#define VR_MU 1
#define VR_NU 2
#define VR_SIGMA 3
#define VR_W 4
#define VR_CONTROL 5
#define VR_K_SUPPORT 6
#define VR_JKR 7
#define VR_DELTA 8
#define VR_F_APPLIED 9
#define VR_Z 10
#define VR_F 11
#define VR_A 12
#define VR_DEPTH 13
#define VR_IN_CONTACT 14
#define VR_EVENTS 15
#define VR_K_CONTACT 16
#define VR_W_EXT 17
#define VR_E_RELEASED 18
#define VR_OMEGA 19
#define VR_SMALL_STRAIN 20

#define LOG_SIZE 640
/* NaN and infinity as doubles (the macros are floats) */
#define NAN_D ((double)NAN)
#define INF_D ((double)INFINITY)

/* the instance's phase (FMI 2.0 CS state machine) */
enum { PHASE_INSTANTIATED, PHASE_INIT, PHASE_STEP, PHASE_TERMINATED };

/* the tag of this model's FMU states: the GUID's text (compared by content, so that a state
 * taken in one loaded copy of the binary restores in another copy of the same build) */
static const char STATE_MAGIC[] = CF_GUID;

static const char *const INPUT_NAME[3] = {"delta", "F_applied", "z"};
static const char *const CONTROL_NAME[3] = {"displacement", "load", "compliant"};

/* start values (slave.py PARAMETERS, INPUTS) */
static const double START_REAL[11] = {1.0e-4, 1.0e3, 0.5, 0.02, 1.0e-4, 0.0, 0.1, 0.0,
                                      -1.0e-8, -1.0e-9, -1.0e-8};

typedef struct Instance {
    fmi2CallbackFunctions cb;
    char *name;
    int logging;
    int me;                 /* instantiated for Model Exchange */
    int event_mode;         /* ME, initialized: in Event Mode (else Continuous-Time Mode) */
    int phase;
    double real[11];        /* parameters and inputs by value reference (5, 7 unused) */
    int jkr;                /* jkr_fast_path */
    char *control;          /* the control text as set (allocated), or NULL: the start value */
    int law_ok;             /* law made from the present parameters */
    int mode;               /* the law's mode (valid while law_ok) */
    cf_Law law;
    cf_BranchTable *tab;
    int resp_valid;         /* resp is the response to input resp_x ... */
    int resp_ok;            /* ... which the law accepted (else: no response, NaN outputs) */
    double resp_x;
    cf_Output resp;
    int has_committed;      /* a step has been committed: committed is its output */
    cf_Output committed;
    double t_end, h_last;   /* end and size of the last step (t_end -inf: none yet) */
    char msg[CF_MESSAGE_SIZE];
    char log[LOG_SIZE];
} Instance;

/* an FMU state (fmi2GetFMUstate): a copy of everything that changes, table included */
typedef struct State {
    char magic[sizeof STATE_MAGIC];   /* STATE_MAGIC: a state of this build */
    Instance inst;
    cf_BranchTable *tab;    /* tab copy (the state owns it) */
} State;

/* --- logging ----------------------------------------------------------------------------------- */
static void log_text(Instance *c, fmi2Status status, const char *category, const char *text)
{
    if (c->cb.logger == NULL)
        return;
    if (status == fmi2OK && !c->logging)
        return;
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category, "%s", text);
}

static fmi2Status refuse(Instance *c, fmi2Status status, const char *text)
{
    log_text(c, fmi2Error, "logStatusError", text);
    return status;
}

/* ------------------------------------------------------------------------------------------------ */
static const char *control_text(const Instance *c)
{
    return c->control ? c->control : "displacement";
}

static void forget_law(Instance *c)
{
    c->law_ok = 0;
    c->resp_valid = 0;
}

static void set_defaults(Instance *c)
{
    memcpy(c->real, START_REAL, sizeof c->real);
    c->jkr = 1;
    if (c->control != NULL) {
        c->cb.freeMemory(c->control);
        c->control = NULL;
    }
    c->phase = PHASE_INSTANTIATED;
    forget_law(c);
    c->has_committed = 0;
    c->t_end = -INF_D;
    c->h_last = 0.0;
}

/* slave.LAW_NAMES: the FMU parameter named by the law's message (first in this order) */
static const char *parameter_named(const char *text)
{
    static const char *const law[6] = {"radius", "shear_modulus", "poisson_ratio",
                                       "surface_tension", "work_of_adhesion",
                                       "support_stiffness"};
    static const char *const fmu[6] = {"R", "mu", "nu", "sigma", "W", "k_support"};
    int i;
    for (i = 0; i < 6; i++)
        if (strstr(text, law[i]) != NULL)
            return fmu[i];
    return NULL;
}

/* The law for the present parameters (ContactFMUSlave._make_law); fmi2Error with a message
 * naming the parameter if they are refused. */
static fmi2Status make_law(Instance *c)
{
    cf_Parameters p;
    const char *ctl = control_text(c), *which;
    int mode, status;
    if (c->law_ok)
        return fmi2OK;
    for (mode = 0; mode < 3; mode++)
        if (strcmp(ctl, CONTROL_NAME[mode]) == 0)
            break;
    if (mode == 3) {
        snprintf(c->log, sizeof c->log, "invalid parameter control: must be one of "
                 "displacement, load, compliant (got '%.200s')", ctl);
        return refuse(c, fmi2Error, c->log);
    }
    p.radius = c->real[VR_R];
    p.shear_modulus = c->real[VR_MU];
    p.poisson_ratio = c->real[VR_NU];
    p.surface_tension = c->real[VR_SIGMA];
    p.work_of_adhesion = c->real[VR_W];
    status = cf_law_init(&c->law, &p, mode, c->real[VR_K_SUPPORT], c->jkr, c->tab,
                         c->msg, sizeof c->msg);
    if (status != CF_OK) {
        which = parameter_named(c->msg);
        snprintf(c->log, sizeof c->log, "invalid %s%s: %s", which ? "parameter " : "parameters",
                 which ? which : "", c->msg);
        return refuse(c, fmi2Error, c->log);
    }
    c->mode = mode;
    c->law_ok = 1;
    c->resp_valid = 0;
    return fmi2OK;
}

/* The response to the present input (ContactFMUSlave._state/_response), cached per input. */
static fmi2Status response(Instance *c, const cf_Output **out)
{
    int events[CF_MAX_STEP_EVENTS], n_events, status;
    double x;
    fmi2Status s = make_law(c);
    if (s != fmi2OK)
        return s;
    x = c->real[VR_DELTA + c->mode];
    if (!(c->resp_valid && c->resp_x == x)) {
        c->resp_valid = 1;
        c->resp_x = x;
        c->resp_ok = 0;
        if (isfinite(x)) {
            status = cf_law_respond(&c->law, x, &c->resp, events, &n_events, c->msg,
                                    sizeof c->msg);
            if (status == CF_OK) {
                c->resp_ok = 1;
            } else {
                snprintf(c->log, sizeof c->log, "input %s = %.17g: %s", INPUT_NAME[c->mode],
                         x, c->msg);
                log_text(c, fmi2Warning, "logStatusWarning", c->log);
            }
        }
    }
    *out = c->resp_ok ? &c->resp : NULL;
    return fmi2OK;
}

static int is_input(fmi2ValueReference vr)
{
    return vr >= VR_DELTA && vr <= VR_Z;
}

static int is_real_parameter(fmi2ValueReference vr)
{
    return vr <= VR_W || vr == VR_K_SUPPORT;
}

static int is_real_output(fmi2ValueReference vr)
{
    return (vr >= VR_F && vr <= VR_DEPTH) || (vr >= VR_K_CONTACT && vr <= VR_OMEGA);
}

static fmi2Status bad_reference(Instance *c, const char *call, fmi2ValueReference vr,
                                const char *what)
{
    snprintf(c->log, sizeof c->log, "%s: value reference %u is not %s; nothing was %s", call,
             (unsigned)vr, what, call[3] == 'S' ? "set" : "returned");
    return refuse(c, fmi2Error, c->log);
}

static fmi2Status null_argument(Instance *c, const char *call)
{
    snprintf(c->log, sizeof c->log, "%s: NULL value reference or value array", call);
    return refuse(c, fmi2Error, c->log);
}

/* A parameter may change until initialization is done; after it, only to the same value
 * (ContactFMUSlave's check). */
static fmi2Status check_parameter(Instance *c, const char *name, int same)
{
    if (c->phase >= PHASE_STEP && !same) {
        snprintf(c->log, sizeof c->log, "parameter %s is fixed after initialization; "
                 "nothing was set", name);
        return refuse(c, fmi2Error, c->log);
    }
    return fmi2OK;
}

static const char *const REAL_NAME[11] = {"R", "mu", "nu", "sigma", "W", "control",
                                          "k_support", "jkr_fast_path", "delta",
                                          "F_applied", "z"};

/* --- FMI 2.0: common functions ----------------------------------------------------------------- */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Instance *c = (Instance *)comp;
    (void)nCategories;
    (void)categories;
    if (c == NULL)
        return fmi2Error;
    c->logging = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    Instance *c;
    size_t n;
    const char *name = instanceName ? instanceName : "";
    (void)fmuResourceLocation;
    (void)visible;
    if (functions == NULL || functions->allocateMemory == NULL || functions->freeMemory == NULL)
        return NULL;
    if ((fmuType != fmi2CoSimulation && fmuType != fmi2ModelExchange) || fmuGUID == NULL
        || strcmp(fmuGUID, CF_GUID) != 0) {
        if (functions->logger != NULL)
            functions->logger(functions->componentEnvironment, name, fmi2Error,
                              "logStatusError", "%s",
                              fmuGUID != NULL && strcmp(fmuGUID, CF_GUID) == 0
                                  ? "fmi2Instantiate: unknown fmuType"
                                  : "fmi2Instantiate: the GUID is not this FMU's (" CF_GUID ")");
        return NULL;
    }
    c = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (c == NULL)
        return NULL;
    memset(c, 0, sizeof *c);
    c->cb = *functions;
    n = strlen(name) + 1;
    c->name = (char *)functions->allocateMemory(n, 1);
    c->tab = (cf_BranchTable *)functions->allocateMemory(1, cf_branch_table_size());
    if (c->name == NULL || c->tab == NULL) {
        if (c->name)
            functions->freeMemory(c->name);
        if (c->tab)
            functions->freeMemory(c->tab);
        functions->freeMemory(c);
        return NULL;
    }
    memcpy(c->name, name, n);
    c->logging = loggingOn ? 1 : 0;
    c->me = fmuType == fmi2ModelExchange;
    set_defaults(c);
    return (fmi2Component)c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    fmi2CallbackFreeMemory release;
    if (c == NULL)
        return;
    release = c->cb.freeMemory;
    if (c->control)
        release(c->control);
    release(c->tab);
    release(c->name);
    release(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *c = (Instance *)comp;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (c == NULL)
        return fmi2Error;
    if (c->phase != PHASE_INSTANTIATED)
        return refuse(c, fmi2Error, "fmi2SetupExperiment refused: it must come before "
                      "fmi2EnterInitializationMode; the clock is unchanged (fmi2Reset starts "
                      "afresh)");
    c->t_end = isfinite(startTime) ? startTime : -INF_D;
    c->h_last = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    if (c == NULL)
        return fmi2Error;
    if (c->phase != PHASE_INSTANTIATED)
        return refuse(c, fmi2Error, "fmi2EnterInitializationMode refused: the instance is "
                      "already initialized (fmi2Reset starts afresh)");
    c->phase = PHASE_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    fmi2Status s;
    if (c == NULL)
        return fmi2Error;
    if (c->phase != PHASE_INIT)
        return refuse(c, fmi2Error, "fmi2ExitInitializationMode refused: call "
                      "fmi2EnterInitializationMode first");
    s = make_law(c);
    if (s != fmi2OK)
        return s;
    c->phase = PHASE_STEP;
    c->event_mode = 1;      /* ME: Event Mode follows initialization */
    snprintf(c->log, sizeof c->log, "native contact FMU initialized: control = %s, omega = %.6g",
             CONTROL_NAME[c->mode], c->law.s.omega);
    log_text(c, fmi2OK, "logEvents", c->log);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    if (c == NULL)
        return fmi2Error;
    if (c->phase != PHASE_STEP)
        return refuse(c, fmi2Error, "fmi2Terminate refused: the instance is not initialized "
                      "(or already terminated)");
    c->phase = PHASE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    if (c == NULL)
        return fmi2Error;
    set_defaults(c);
    return fmi2OK;
}

/* --- get ------------------------------------------------------------------------------------------ */
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    Instance *c = (Instance *)comp;
    const cf_Output *o = NULL;
    size_t i;
    int need = 0, omega = 0;
    fmi2Status s;
    if (c == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return null_argument(c, "fmi2GetReal");
    for (i = 0; i < nvr; i++) {
        if (!(is_real_parameter(vr[i]) || is_input(vr[i]) || is_real_output(vr[i])))
            return bad_reference(c, "fmi2GetReal", vr[i], "a Real variable");
        need |= is_real_output(vr[i]) && vr[i] != VR_OMEGA;
        omega |= vr[i] == VR_OMEGA;
    }
    if (need) {
        s = response(c, &o);
        if (s != fmi2OK)
            return s;
    } else if (omega) {
        s = make_law(c);   /* omega needs the law, not a response */
        if (s != fmi2OK)
            return s;
    }
    for (i = 0; i < nvr; i++) {
        switch (vr[i]) {
        case VR_F: value[i] = o ? o->force : NAN_D; break;
        case VR_A: value[i] = o ? o->radius : NAN_D; break;
        case VR_DEPTH: value[i] = o ? o->depth : NAN_D; break;
        case VR_K_CONTACT: value[i] = o ? o->stiffness : NAN_D; break;
        case VR_W_EXT: value[i] = o ? o->external_work : NAN_D; break;
        case VR_E_RELEASED: value[i] = o ? o->energy_released : NAN_D; break;
        case VR_OMEGA: value[i] = c->law.s.omega; break;
        default: value[i] = c->real[vr[i]]; break;
        }
    }
    return fmi2OK;
}

/* The discrete outputs: the response's, or without one the committed state's (the start
 * state before the first step). */
static fmi2Status discrete(Instance *c, fmi2ValueReference vr, int *v)
{
    const cf_Output *o;
    fmi2Status s = response(c, &o);
    if (s != fmi2OK)
        return s;
    if (o == NULL && c->has_committed)
        o = &c->committed;
    if (vr == VR_IN_CONTACT)
        *v = o ? o->in_contact : 0;
    else if (vr == VR_EVENTS)
        *v = o ? o->events : 0;
    else
        *v = o ? o->small_strain_ok : 1;
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    Instance *c = (Instance *)comp;
    size_t i;
    int v;
    fmi2Status s;
    if (c == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return null_argument(c, "fmi2GetInteger");
    for (i = 0; i < nvr; i++)
        if (vr[i] != VR_EVENTS)
            return bad_reference(c, "fmi2GetInteger", vr[i], "an Integer variable");
    s = discrete(c, VR_EVENTS, &v);
    if (s != fmi2OK)
        return s;
    for (i = 0; i < nvr; i++)
        value[i] = v;
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    Instance *c = (Instance *)comp;
    size_t i;
    int v;
    fmi2Status s;
    if (c == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return null_argument(c, "fmi2GetBoolean");
    for (i = 0; i < nvr; i++)
        if (vr[i] != VR_JKR && vr[i] != VR_IN_CONTACT && vr[i] != VR_SMALL_STRAIN)
            return bad_reference(c, "fmi2GetBoolean", vr[i], "a Boolean variable");
    for (i = 0; i < nvr; i++) {
        if (vr[i] == VR_JKR) {
            value[i] = c->jkr ? fmi2True : fmi2False;
        } else {
            s = discrete(c, vr[i], &v);
            if (s != fmi2OK)
                return s;
            value[i] = v ? fmi2True : fmi2False;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    Instance *c = (Instance *)comp;
    size_t i;
    if (c == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return null_argument(c, "fmi2GetString");
    for (i = 0; i < nvr; i++)
        if (vr[i] != VR_CONTROL)
            return bad_reference(c, "fmi2GetString", vr[i], "a String variable");
    for (i = 0; i < nvr; i++)
        value[i] = control_text(c);
    return fmi2OK;
}

/* --- set: all or nothing ---------------------------------------------------------------------------- */
fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    Instance *c = (Instance *)comp;
    size_t i;
    int params = 0;
    fmi2Status s;
    if (c == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return null_argument(c, "fmi2SetReal");
    for (i = 0; i < nvr; i++) {
        if (is_input(vr[i]))
            continue;
        if (!is_real_parameter(vr[i]))
            return bad_reference(c, "fmi2SetReal", vr[i], "a Real variable that can be set");
        s = check_parameter(c, REAL_NAME[vr[i]], value[i] == c->real[vr[i]]);
        if (s != fmi2OK)
            return s;
        params |= value[i] != c->real[vr[i]] || !(value[i] == value[i]);
    }
    for (i = 0; i < nvr; i++)
        if (is_input(vr[i]) || c->phase < PHASE_STEP)
            c->real[vr[i]] = value[i];
    if (params && c->phase < PHASE_STEP)
        forget_law(c);
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    Instance *c = (Instance *)comp;
    (void)value;
    if (c == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return null_argument(c, "fmi2SetInteger");
    return bad_reference(c, "fmi2SetInteger", vr[0], "an Integer variable that can be set");
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    Instance *c = (Instance *)comp;
    size_t i;
    int v = c ? c->jkr : 0;
    fmi2Status s;
    if (c == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return null_argument(c, "fmi2SetBoolean");
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_JKR)
            return bad_reference(c, "fmi2SetBoolean", vr[i], "a Boolean variable that can "
                                 "be set");
        s = check_parameter(c, "jkr_fast_path", (value[i] != fmi2False) == (c->jkr != 0));
        if (s != fmi2OK)
            return s;
        v = value[i] != fmi2False;
    }
    if (v != c->jkr) {
        c->jkr = v;
        forget_law(c);
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    Instance *c = (Instance *)comp;
    size_t i, n;
    const char *last = NULL;
    char *copy;
    fmi2Status s;
    if (c == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return null_argument(c, "fmi2SetString");
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_CONTROL)
            return bad_reference(c, "fmi2SetString", vr[i], "a String variable that can be "
                                 "set");
        if (value[i] == NULL)
            return null_argument(c, "fmi2SetString");
        s = check_parameter(c, "control", strcmp(value[i], control_text(c)) == 0);
        if (s != fmi2OK)
            return s;
        last = value[i];
    }
    if (strcmp(last, control_text(c)) == 0)
        return fmi2OK;
    n = strlen(last) + 1;
    copy = (char *)c->cb.allocateMemory(n, 1);
    if (copy == NULL)
        return refuse(c, fmi2Error, "fmi2SetString: out of memory; nothing was set");
    memcpy(copy, last, n);
    if (c->control)
        c->cb.freeMemory(c->control);
    c->control = copy;
    forget_law(c);
    return fmi2OK;
}

/* --- co-simulation ------------------------------------------------------------------------------- */
static fmi2Status discard_step(Instance *c, double t, const char *why)
{
    snprintf(c->log, sizeof c->log, "doStep at t = %.17g refused: %s; state unchanged "
             "(fmi2Discard)", t, why);
    log_text(c, fmi2Error, "logStatusError", c->log);
    return fmi2Discard;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *c = (Instance *)comp;
    int events[CF_MAX_STEP_EVENTS], n_events, status;
    double x;
    char why[LOG_SIZE - 96];
    (void)noSetFMUStatePriorToCurrentPoint;
    if (c == NULL)
        return fmi2Error;
    if (c->me)
        return refuse(c, fmi2Error, "fmi2DoStep refused: the instance is Model Exchange");
    if (c->phase != PHASE_STEP)
        return refuse(c, fmi2Error, c->phase == PHASE_TERMINATED
                      ? "fmi2DoStep refused: the instance is terminated (only fmi2Reset or "
                        "fmi2FreeInstance may follow)"
                      : "fmi2DoStep refused: initialization is not complete (call "
                        "fmi2ExitInitializationMode first)");
    if (!(h > 0.0) || !isfinite(h))
        return discard_step(c, t, "communication step size must be finite and > 0");
    if (!isfinite(t) || !isfinite(t + h))
        return discard_step(c, t, "the communication point and the step's end must be finite");
    if (t < c->t_end - (1e-9 * c->h_last + 1e-12 * fabs(c->t_end)))
        return discard_step(c, t, "communication time goes backwards (restore an FMU state "
                            "to go back)");
    x = c->real[VR_DELTA + c->mode];
    status = cf_law_step(&c->law, x, &c->committed, events, &n_events, c->msg, sizeof c->msg);
    if (status != CF_OK) {
        snprintf(why, sizeof why, "input %s: %s", INPUT_NAME[c->mode], c->msg);
        return discard_step(c, t, why);
    }
    c->has_committed = 1;
    c->resp = c->committed;
    c->resp_x = x;
    c->resp_ok = c->resp_valid = 1;
    c->t_end = t + h;
    c->h_last = h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    if (c == NULL)
        return fmi2Error;
    return refuse(c, fmi2Error, "fmi2CancelStep: doStep is never asynchronous here");
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value)
{
    Instance *c = (Instance *)comp;
    (void)s;
    if (c == NULL || value == NULL)
        return fmi2Error;
    return refuse(c, fmi2Discard, "fmi2GetStatus: doStep is never asynchronous here");
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *c = (Instance *)comp;
    if (c == NULL || value == NULL)
        return fmi2Error;
    if (s != fmi2LastSuccessfulTime)
        return refuse(c, fmi2Discard, "fmi2GetRealStatus: only fmi2LastSuccessfulTime");
    *value = c->t_end;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value)
{
    Instance *c = (Instance *)comp;
    (void)s;
    if (c == NULL || value == NULL)
        return fmi2Error;
    return refuse(c, fmi2Discard, "fmi2GetIntegerStatus: no integer status");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value)
{
    Instance *c = (Instance *)comp;
    if (c == NULL || value == NULL)
        return fmi2Error;
    if (s != fmi2Terminated)
        return refuse(c, fmi2Discard, "fmi2GetBooleanStatus: only fmi2Terminated");
    *value = fmi2False;   /* the FMU never asks to end a simulation */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value)
{
    Instance *c = (Instance *)comp;
    (void)s;
    if (c == NULL || value == NULL)
        return fmi2Error;
    return refuse(c, fmi2Discard, "fmi2GetStringStatus: no string status");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    Instance *c = (Instance *)comp;
    (void)vr; (void)nvr; (void)order; (void)value;
    if (c == NULL)
        return fmi2Error;
    return refuse(c, fmi2Error, "fmi2SetRealInputDerivatives: not provided "
                  "(canInterpolateInputs = false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    Instance *c = (Instance *)comp;
    (void)vr; (void)nvr; (void)order; (void)value;
    if (c == NULL)
        return fmi2Error;
    return refuse(c, fmi2Error, "fmi2GetRealOutputDerivatives: not provided "
                  "(maxOutputDerivativeOrder = 0)");
}

/* The partials of the outputs [SI] with respect to the mode's input x (delta [m], F_applied
 * [N] or z [m]) at the present response, from the branch (28a), (33) at its radius: with
 * X = x in_scale and the control's dX/da~ (kernel.h), da/dx = L in_scale/(dX/da~);
 * displacement: dF/ddelta = k_contact, ddepth/ddelta = 1; load: dF/dF_applied = 1,
 * ddepth/dF_applied = 1/k_contact; compliant (support k): dF/dz = k_contact k/(k_contact + k),
 * ddepth/dz = k/(k_contact + k); dW_ext/dx = F ddepth/dx; dk_contact/dx from a central
 * difference of dP/dd along the branch (relative step 1e-6 in a~); E_released and omega 0.
 * Out of contact only the depth moves (= x in displacement and compliant control).
 * part[] is indexed by value reference (outputs 11 ... 19). */
static void partials(Instance *c, const cf_Output *o, double part[N_VARS])
{
    const cf_Scales *s = &c->law.s;
    const cf_LawState *st = c->law.peeked ? &c->law.peek_st : &c->law.st;
    cf_KernelValues v, lo, hi;
    double X, dX, da, dd_dx, hstep, S_lo, S_hi;
    int i;
    for (i = 0; i < N_VARS; i++)
        part[i] = 0.0;
    if (!o->in_contact || !(st->a > 0.0)
        || cf_kernel_eval(&c->law.kern, st->a, &v) != CF_OK) {
        part[VR_DEPTH] = c->mode == CF_LOAD ? 0.0 : 1.0;
        return;
    }
    cf_control(c->mode, s->ik, &v, &X, &dX);
    da = s->in_scale / dX;                                /* da~/dx */
    part[VR_A] = s->L * da;
    if (c->mode == CF_DISPLACEMENT) {
        part[VR_F] = o->stiffness;
        dd_dx = 1.0;
    } else if (c->mode == CF_LOAD) {
        part[VR_F] = 1.0;
        dd_dx = 1.0 / o->stiffness;
    } else {
        dd_dx = s->k_si / (o->stiffness + s->k_si);
        part[VR_F] = o->stiffness * dd_dx;
    }
    part[VR_DEPTH] = dd_dx;
    part[VR_W_EXT] = o->force * dd_dx;
    hstep = 1e-6 * st->a;
    if (cf_kernel_eval(&c->law.kern, st->a - hstep, &lo) == CF_OK
        && cf_kernel_eval(&c->law.kern, st->a + hstep, &hi) == CF_OK) {
        S_lo = cf_slope(lo.dP, lo.dd, st->a - hstep);
        S_hi = cf_slope(hi.dP, hi.dd, st->a + hstep);
        part[VR_K_CONTACT] = s->S * (S_hi - S_lo) / (2.0 * hstep) * da;
    } else {
        part[VR_K_CONTACT] = NAN_D;
    }
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[])
{
    Instance *c = (Instance *)comp;
    const cf_Output *o;
    double part[N_VARS], seed = 0.0;
    size_t i;
    fmi2Status st;
    if (c == NULL)
        return fmi2Error;
    if ((nu > 0 && (u == NULL || dv == NULL)) || (nz > 0 && (z == NULL || dz == NULL)))
        return null_argument(c, "fmi2GetDirectionalDerivative");
    for (i = 0; i < nu; i++)
        if (!is_input(u[i]))
            return bad_reference(c, "fmi2GetDirectionalDerivative", u[i], "an input");
    for (i = 0; i < nz; i++)
        if (!is_real_output(z[i]))
            return bad_reference(c, "fmi2GetDirectionalDerivative", z[i], "a Real output");
    st = response(c, &o);
    if (st != fmi2OK)
        return st;
    for (i = 0; i < nu; i++)
        if (u[i] == (fmi2ValueReference)(VR_DELTA + c->mode))
            seed += dv[i];           /* the other inputs do not enter */
    if (o != NULL)
        partials(c, o, part);
    for (i = 0; i < nz; i++)
        dz[i] = o == NULL ? NAN_D : part[z[i]] * seed;
    return fmi2OK;
}

/* --- Model Exchange: no continuous states, one event indicator ----------------------------------
 * The law's state changes only at events.  Out of contact the indicator is -X (the jump-in
 * at X >= 0; W = 0: contact at X > 0); in contact X - X_end (the branch end's input, u^2 of
 * the branch table: pull-off at X < X_end) or X (W = 0: contact lost at X <= 0); X = x
 * in_scale is the mode's normalized input.  So z > 0 keeps the state and z < 0 changes it;
 * at z = 0 exactly the law's own tie rule decides.  The jump is taken in fmi2NewDiscreteStates, which commits the
 * input (cf_law_step); in Continuous-Time Mode the outputs are the response to the input. */
static fmi2Status me_only(Instance *c, const char *call, int event_mode)
{
    if (!c->me || c->phase != PHASE_STEP || (event_mode >= 0 && c->event_mode != event_mode)) {
        snprintf(c->log, sizeof c->log, "%s refused: %s", call,
                 !c->me ? "the instance is Co-Simulation"
                 : c->phase != PHASE_STEP ? "the instance is not initialized (or terminated)"
                 : event_mode ? "only in Event Mode" : "only in Continuous-Time Mode");
        return refuse(c, fmi2Error, c->log);
    }
    return fmi2OK;
}

fmi2Status fmi2EnterEventMode(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    fmi2Status s;
    if (c == NULL)
        return fmi2Error;
    if ((s = me_only(c, "fmi2EnterEventMode", -1)) != fmi2OK)
        return s;
    c->event_mode = 1;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info)
{
    Instance *c = (Instance *)comp;
    int events[CF_MAX_STEP_EVENTS], n_events, status;
    double x;
    fmi2Status s;
    char why[LOG_SIZE - 96];
    if (c == NULL)
        return fmi2Error;
    if (info == NULL)
        return null_argument(c, "fmi2NewDiscreteStates");
    if ((s = me_only(c, "fmi2NewDiscreteStates", 1)) != fmi2OK)
        return s;
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    x = c->real[VR_DELTA + c->mode];
    status = cf_law_step(&c->law, x, &c->committed, events, &n_events, c->msg, sizeof c->msg);
    if (status != CF_OK) {
        snprintf(why, sizeof why, "fmi2NewDiscreteStates refused: input %s: %s; state "
                 "unchanged (fmi2Discard)", INPUT_NAME[c->mode], c->msg);
        log_text(c, fmi2Error, "logStatusError", why);
        return fmi2Discard;
    }
    c->has_committed = 1;
    c->resp = c->committed;
    c->resp_x = x;
    c->resp_ok = c->resp_valid = 1;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    fmi2Status s;
    if (c == NULL)
        return fmi2Error;
    if ((s = me_only(c, "fmi2EnterContinuousTimeMode", 1)) != fmi2OK)
        return s;
    c->event_mode = 0;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation)
{
    Instance *c = (Instance *)comp;
    fmi2Status s;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (c == NULL)
        return fmi2Error;
    if (enterEventMode == NULL || terminateSimulation == NULL)
        return null_argument(c, "fmi2CompletedIntegratorStep");
    if ((s = me_only(c, "fmi2CompletedIntegratorStep", 0)) != fmi2OK)
        return s;
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real time)
{
    Instance *c = (Instance *)comp;
    (void)time;       /* the quasi-static law does not depend on time */
    if (c == NULL)
        return fmi2Error;
    if (!c->me)
        return refuse(c, fmi2Error, "fmi2SetTime refused: the instance is Co-Simulation");
    return fmi2OK;
}

static fmi2Status no_states(Instance *c, const char *call, const void *p, size_t nx)
{
    if (c == NULL)
        return fmi2Error;
    if (!c->me) {
        snprintf(c->log, sizeof c->log, "%s refused: the instance is Co-Simulation", call);
        return refuse(c, fmi2Error, c->log);
    }
    if (nx != 0 || (p == NULL && nx != 0)) {
        snprintf(c->log, sizeof c->log, "%s: the model has no continuous states (got nx = %lu)",
                 call, (unsigned long)nx);
        return refuse(c, fmi2Error, c->log);
    }
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t nx)
{
    return no_states((Instance *)comp, "fmi2SetContinuousStates", x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real derivatives[], size_t nx)
{
    return no_states((Instance *)comp, "fmi2GetDerivatives", derivatives, nx);
}

fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx)
{
    return no_states((Instance *)comp, "fmi2GetContinuousStates", x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real x_nominal[],
                                             size_t nx)
{
    return no_states((Instance *)comp, "fmi2GetNominalsOfContinuousStates", x_nominal, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real z[], size_t ni)
{
    Instance *c = (Instance *)comp;
    const cf_LawState *st;
    double X;
    fmi2Status s;
    if (c == NULL)
        return fmi2Error;
    if (!c->me)
        return refuse(c, fmi2Error, "fmi2GetEventIndicators refused: the instance is "
                      "Co-Simulation");
    if (ni != 1 || z == NULL) {
        snprintf(c->log, sizeof c->log, "fmi2GetEventIndicators: the model has one event "
                 "indicator (got ni = %lu%s)", (unsigned long)ni, z == NULL ? ", z NULL" : "");
        return refuse(c, fmi2Error, c->log);
    }
    if ((s = make_law(c)) != fmi2OK)
        return s;
    st = &c->law.st;
    X = c->real[VR_DELTA + c->mode] * c->law.s.in_scale;
    if (!st->in_contact)
        z[0] = -X;                                       /* touch at X = 0 */
    else
        z[0] = c->law.s.adhesive ? X - c->law.X_min : X;  /* pull-off at X_end (W = 0: 0) */
    return fmi2OK;
}

static int is_state(const State *s)
{
    return memcmp(s->magic, STATE_MAGIC, sizeof STATE_MAGIC) == 0;
}

/* --- FMU state: an in-memory copy (serialization is not provided yet) ------------------------------- */
fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    Instance *c = (Instance *)comp;
    State *s;
    char *control = NULL;
    if (c == NULL)
        return fmi2Error;
    if (state == NULL)
        return null_argument(c, "fmi2GetFMUstate");
    if (c->control) {     /* first the one allocation that can fail for an old state */
        size_t n = strlen(c->control) + 1;
        control = (char *)c->cb.allocateMemory(n, 1);
        if (control == NULL)
            return refuse(c, fmi2Error, "fmi2GetFMUstate: out of memory");
        memcpy(control, c->control, n);
    }
    s = (State *)*state;
    if (s == NULL) {
        s = (State *)c->cb.allocateMemory(1, sizeof(State));
        if (s != NULL) {
            s->tab = (cf_BranchTable *)c->cb.allocateMemory(1, cf_branch_table_size());
            if (s->tab == NULL) {
                c->cb.freeMemory(s);
                s = NULL;
            }
        }
        if (s == NULL) {
            if (control)
                c->cb.freeMemory(control);
            return refuse(c, fmi2Error, "fmi2GetFMUstate: out of memory");
        }
    } else if (!is_state(s)) {
        if (control)
            c->cb.freeMemory(control);
        return refuse(c, fmi2Error, "fmi2GetFMUstate: the state passed to overwrite is not "
                      "one of this FMU's");
    } else if (s->inst.control) {
        c->cb.freeMemory(s->inst.control);
    }
    memcpy(s->magic, STATE_MAGIC, sizeof STATE_MAGIC);
    s->inst = *c;
    s->inst.control = control;
    memcpy(s->tab, c->tab, cf_branch_table_size());
    *state = (fmi2FMUstate)s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state)
{
    Instance *c = (Instance *)comp;
    const State *s = (const State *)state;
    char *control = NULL;
    Instance keep;
    if (c == NULL)
        return fmi2Error;
    if (s == NULL || !is_state(s))
        return refuse(c, fmi2Error, "fmi2SetFMUstate: not an FMU state of this model; the "
                      "instance is unchanged");
    if (s->inst.control) {
        size_t n = strlen(s->inst.control) + 1;
        control = (char *)c->cb.allocateMemory(n, 1);
        if (control == NULL)
            return refuse(c, fmi2Error, "fmi2SetFMUstate: out of memory; the instance is "
                          "unchanged");
        memcpy(control, s->inst.control, n);
    }
    keep = *c;
    if (c->control)
        c->cb.freeMemory(c->control);
    *c = s->inst;
    /* the instance keeps its own identity: callbacks, name, table storage, logging */
    c->cb = keep.cb;
    c->name = keep.name;
    c->logging = keep.logging;
    c->me = keep.me;
    if (c->me != s->inst.me)    /* a CS state in an ME instance (or the reverse) */
        c->event_mode = 1;
    c->tab = keep.tab;
    c->control = control;
    memcpy(c->tab, s->tab, cf_branch_table_size());
    c->law.tab = c->tab;
    /* a restored state sets the clock free, as the pythonfmu FMU does */
    c->t_end = -INF_D;
    c->h_last = 0.0;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    Instance *c = (Instance *)comp;
    State *s;
    if (c == NULL)
        return fmi2Error;
    if (state == NULL)
        return null_argument(c, "fmi2FreeFMUstate");
    s = (State *)*state;
    if (s == NULL)
        return fmi2OK;
    if (!is_state(s))
        return refuse(c, fmi2Error, "fmi2FreeFMUstate: not an FMU state of this model");
    if (s->inst.control)
        c->cb.freeMemory(s->inst.control);
    c->cb.freeMemory(s->tab);
    s->magic[0] = '\0';
    c->cb.freeMemory(s);
    *state = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size)
{
    Instance *c = (Instance *)comp;
    (void)state; (void)size;
    if (c == NULL)
        return fmi2Error;
    return refuse(c, fmi2Error, "fmi2SerializedFMUstateSize: serialization is not provided "
                  "(canSerializeFMUstate = false)");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size)
{
    Instance *c = (Instance *)comp;
    (void)state; (void)bytes; (void)size;
    if (c == NULL)
        return fmi2Error;
    return refuse(c, fmi2Error, "fmi2SerializeFMUstate: serialization is not provided "
                  "(canSerializeFMUstate = false)");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state)
{
    Instance *c = (Instance *)comp;
    (void)bytes; (void)size; (void)state;
    if (c == NULL)
        return fmi2Error;
    return refuse(c, fmi2Error, "fmi2DeSerializeFMUstate: serialization is not provided "
                  "(canSerializeFMUstate = false)");
}
