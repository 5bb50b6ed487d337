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
 * Built with -DCF_FIXED_CONTROL=0|1|2 (contact-fmu build --native --control MODE) the mode is
 * fixed: control accepts only that mode's name, and each output depends on its input alone.
 *
 * Outputs are direct feedthrough: the response cf_law_respond(x) to the input currently set
 * (not committed); fmi2DoStep commits the input (cf_law_step, which reuses that response).
 * A Model Exchange instance reads cf_law_respond_within(x) instead: the response without
 * taking an event, so that the discrete state changes only in fmi2NewDiscreteStates.
 * The law (cf_Law) and its branch-table storage belong to the instance and are allocated once,
 * in fmi2Instantiate, through the importer's allocateMemory; nothing is allocated in a step
 * (only fmi2SetString, for the control text, fmi2GetFMUstate and fmi2DeSerializeFMUstate
 * allocate).  A serialized state is a little-endian, checksummed blob of ~400 bytes (see
 * "FMU state serialization" below): no branch table, which is rebuilt from the parameters.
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
    int resp_held;          /* ME: resp is the continuous extension (machine.h: 1 past the
                               touch, 2 past the pull-off), else 0 */
    cf_LawState resp_st;    /* the law state behind resp */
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
/* The control text: a build with CF_FIXED_CONTROL (0, 1, 2: contact-fmu build --native
 * --control MODE) has the mode fixed, and control is a constant of its model description. */
static const char *control_text(const Instance *c)
{
#ifdef CF_FIXED_CONTROL
    (void)c;
    return CONTROL_NAME[CF_FIXED_CONTROL];
#else
    return c->control ? c->control : "displacement";
#endif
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

/* The law for the present parameters (ContactFMUSlave._make_law) into c->law, without
 * logging: 1, or 0 with c->log saying which parameter is refused and why. */
static int build_law(Instance *c)
{
    cf_Parameters p;
    const char *ctl = control_text(c), *which;
    int mode, status;
    for (mode = 0; mode < 3; mode++)
        if (strcmp(ctl, CONTROL_NAME[mode]) == 0)
            break;
    if (mode == 3) {
        snprintf(c->log, sizeof c->log, "invalid parameter control: must be one of "
                 "displacement, load, compliant (got '%.200s')", ctl);
        return 0;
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
        return 0;
    }
    c->mode = mode;
    c->law_ok = 1;
    c->resp_valid = 0;
    return 1;
}

/* The law for the present parameters; fmi2Error with a message naming the parameter if they
 * are refused. */
static fmi2Status make_law(Instance *c)
{
    if (c->law_ok)
        return fmi2OK;
    return build_law(c) ? fmi2OK : refuse(c, fmi2Error, c->log);
}

/* The instance's response to input x into c->resp, c->resp_st, c->resp_held: Co-Simulation
 * the law's (cf_law_respond: an event the input reaches is in it, as the pythonfmu FMU and
 * ContactLaw.peek have it; fmi2DoStep commits it), Model Exchange the response without an
 * event (cf_law_respond_within: in Continuous-Time Mode, in initialization and in Event Mode
 * before fmi2NewDiscreteStates the outputs continue the committed discrete state; the
 * event's jump is taken by fmi2NewDiscreteStates alone). */
static int respond_to(Instance *c, double x)
{
    int events[CF_MAX_STEP_EVENTS], n_events, status;
    if (c->me)
        return cf_law_respond_within(&c->law, x, &c->resp, &c->resp_st, &c->resp_held,
                                     c->msg, sizeof c->msg);
    status = cf_law_respond_deferred(&c->law, x, &c->resp, events, &n_events, c->msg,
                                     sizeof c->msg);
    if (status == CF_OK) {
        c->resp_st = c->law.peek_st;   /* (stiffness and work possibly deferred in it) */
        c->resp_held = 0;
    }
    return status;
}

/* The response to the present input (ContactFMUSlave._state/_response), cached per input. */
static fmi2Status response(Instance *c, const cf_Output **out)
{
    int status;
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
            status = respond_to(c, x);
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

/* The response's stiffness and external work, deferred by the law's table step, evaluated
 * (cf_law_complete_output: the same bits as a step that evaluated them at once). */
static void complete_response(Instance *c)
{
    if (cf_law_complete_output(&c->law, &c->resp) != CF_OK)
        log_text(c, fmi2Warning, "logStatusWarning", "the stiffness and external work of "
                 "this input could not be evaluated (NaN)");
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
             (unsigned)vr, what, call[4] == 'S' ? "set" : "returned");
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
    if (c->logging) {   /* (formatted only to be logged: a first printf costs ~10 us) */
        snprintf(c->log, sizeof c->log, "native contact FMU initialized: control = %s, "
                 "omega = %.6g", CONTROL_NAME[c->mode], c->law.s.omega);
        log_text(c, fmi2OK, "logEvents", c->log);
    }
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
    int need = 0, omega = 0, deferred = 0;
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
        deferred |= vr[i] == VR_K_CONTACT || vr[i] == VR_W_EXT;
    }
    if (need) {
        s = response(c, &o);
        if (s != fmi2OK)
            return s;
        if (deferred && o != NULL && o->pending)
            complete_response(c);   /* read: evaluate the deferred pair */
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
#ifdef CF_FIXED_CONTROL
        if (strcmp(value[i], control_text(c)) != 0) {
            snprintf(c->log, sizeof c->log, "fmi2SetString: control is a constant of this FMU "
                     "('%s': built with --control %s), not '%.200s'; nothing was set",
                     control_text(c), control_text(c), value[i]);
            return refuse(c, fmi2Error, c->log);
        }
#endif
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
    if (c->resp_valid && c->resp_ok && c->resp_x == x && c->law.peeked && c->law.peek_x == x
        && cf_law_commit(&c->law)) {
        /* The outputs were read at this input (set, get, doStep): commit that response.
         * cf_law_step would commit the same peeked state and compute the same outputs,
         * output_values(peek_st, peek_x), a second time. */
        c->committed = c->resp;
        c->has_committed = 1;
        c->t_end = t + h;
        c->h_last = h;
        return fmi2OK;
    }
    status = cf_law_step_deferred(&c->law, x, &c->committed, events, &n_events, c->msg,
                                  sizeof c->msg);
    if (status != CF_OK) {
        snprintf(why, sizeof why, "input %s: %s", INPUT_NAME[c->mode], c->msg);
        return discard_step(c, t, why);
    }
    c->has_committed = 1;
    c->resp = c->committed;
    c->resp_st = c->law.st;
    c->resp_held = 0;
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
 * Model Exchange past the pull-off (the state held at the branch end, resp_held 2) only the
 * controlled variable moves: the depth (= delta) in displacement, F (= F_applied) in load,
 * and compliant whichever of F and depth output_values takes from z (F = k (z - depth) or
 * depth = z - F/k).  part[] is indexed by value reference (outputs 11 ... 19). */
static void partials(Instance *c, const cf_Output *o, double part[N_VARS])
{
    const cf_Scales *s = &c->law.s;
    const cf_LawState *st = &c->resp_st;
    cf_KernelValues v, lo, hi;
    double X, dX, da, dd_dx, hstep, S_lo, S_hi;
    int i;
    for (i = 0; i < N_VARS; i++)
        part[i] = 0.0;
    if (c->resp_held == 2) {
        if (c->mode == CF_DISPLACEMENT)
            part[VR_DEPTH] = 1.0;
        else if (c->mode == CF_LOAD)
            part[VR_F] = 1.0;
        else if (fabs(st->P) * s->ik <= fabs(st->d))    /* output_values' force side */
            part[VR_DEPTH] = 1.0;
        else
            part[VR_F] = s->k_si;
        return;
    }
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
    if (o != NULL && o->pending)
        complete_response(c);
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
 * at z = 0 exactly the law's own tie rule decides (an event out of contact with W > 0 and in
 * contact with W = 0, none otherwise).  The jump is taken in fmi2NewDiscreteStates alone,
 * which commits the input (cf_law_step, bit for bit ContactLaw.step).  Before it -- in
 * Continuous-Time Mode, in initialization and in Event Mode -- the outputs are the
 * continuous extension of the committed discrete state (cf_law_respond_within, machine.h):
 * past the touch the out-of-contact response, past the pull-off the state held at the
 * branch end; in_contact, events and E_released change only at the event.  The indicator
 * depends on the committed state alone, so it keeps its sign past the event, continuous:
 * -X < 0 past the touch, X - X_end < 0 past the pull-off. */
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
    c->resp_st = c->law.st;
    c->resp_held = 0;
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

/* --- FMU state: an in-memory copy (serialized below) ---------------------------------------------- */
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
    if (c->me != s->inst.me) {  /* a CS state in an ME instance (or the reverse): */
        c->event_mode = 1;
        c->resp_valid = 0;      /* the other interface's response (respond_to) */
    }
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

/* --- FMU state serialization ---------------------------------------------------------------------
 * A serialized state is the same bytes on every platform: little-endian integers (32-bit) and
 * IEEE doubles (their 64 bits), at fixed offsets (SER_*), then the control text and an FNV-1a
 * 64 checksum of every byte before it:
 *
 *     0  "CFFS"               the tag of a native contact FMU state
 *     4  u32 version (1)      8  u32 size of the whole blob
 *    12  the GUID, NUL-padded to 40 bytes: a state of this FMU (every binary built with it)
 *    52  u32 x 9              me, phase, event_mode, jkr_fast_path, law made, a step
 *                             committed, the law's response pending (peeked), response
 *                             cache valid, ... and the law responded to it
 *    88  f64 x 9              R, mu, nu, sigma, W, k_support, delta, F_applied, z as set
 *   160  f64 x 4              the SI inputs behind the cached outputs: the pending response's,
 *                             the cache's input, the input its output was made with, the
 *                             committed output's (0 where absent)
 *   192  180 bytes            the law's own state blob (cf_law_get_state; 0 without a law)
 *   372  u32 n, n bytes       the control text (not NUL-terminated; no NUL inside)
 * 376+n  u64                  the checksum                      (size = 384 + n bytes)
 *
 * The branch table (77.6 kB) is not in it: it is a function of the parameters, and the
 * instance that restores the state rebuilds it (chunks in the same fixed order, bit for bit).
 * The cached responses are not stored either, only the inputs they came from: deserializing
 * recomputes them with the law (they are functions of the law's state and those inputs), so a
 * restored instance goes on bit for bit, and a blob cannot smuggle in an output the law would
 * not give.  The clock is not stored: a restored state sets it free (fmi2SetFMUstate), as an
 * in-memory one does. */
#define SER_MAGIC "CFFS"
#define SER_VERSION 1u
#define SER_GUID 40
#define SER_FLAGS 52
#define SER_REALS 88
#define SER_INPUTS 160
#define SER_LAW 192
#define SER_CONTROL 372
#define SER_FIXED (SER_CONTROL + 4 + 8)
#define SER_N_FLAGS 9
#define SER_MAX_CONTROL 65536u   /* a control text longer than this is refused unread */

/* the GUID must fit its field (a negative array size stops the build otherwise) */
typedef char guid_fits_the_state_field[sizeof CF_GUID <= SER_GUID ? 1 : -1];

/* the value references of the serialized Reals, in blob order */
static const int SER_REAL_VR[9] = {VR_R, VR_MU, VR_NU, VR_SIGMA, VR_W, VR_K_SUPPORT,
                                   VR_DELTA, VR_F_APPLIED, VR_Z};

static void ser_u32(unsigned char *b, size_t at, unsigned long v)
{
    int i;
    for (i = 0; i < 4; i++)
        b[at + i] = (unsigned char)((v >> (8 * i)) & 0xffu);
}

static unsigned long des_u32(const unsigned char *b, size_t at)
{
    unsigned long v = 0;
    int i;
    for (i = 0; i < 4; i++)
        v |= (unsigned long)b[at + i] << (8 * i);
    return v;
}

/* a double's IEEE bits, little-endian (the bytes of a uint64 written low byte first) */
static void ser_f64(unsigned char *b, size_t at, double v)
{
    unsigned long long u;
    int i;
    memcpy(&u, &v, 8);
    for (i = 0; i < 8; i++)
        b[at + i] = (unsigned char)((u >> (8 * i)) & 0xffu);
}

static double des_f64(const unsigned char *b, size_t at)
{
    unsigned long long u = 0;
    double v;
    int i;
    for (i = 0; i < 8; i++)
        u |= (unsigned long long)b[at + i] << (8 * i);
    memcpy(&v, &u, 8);
    return v;
}

static unsigned long long fnv1a64(const unsigned char *b, size_t n)
{
    unsigned long long h = 14695981039346656037ull;
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= b[i];
        h = (h * 1099511628211ull) & 0xffffffffffffffffull;
    }
    return h;
}

static void ser_u64(unsigned char *b, size_t at, unsigned long long v)
{
    int i;
    for (i = 0; i < 8; i++)
        b[at + i] = (unsigned char)((v >> (8 * i)) & 0xffu);
}

static unsigned long long des_u64(const unsigned char *b, size_t at)
{
    unsigned long long v = 0;
    int i;
    for (i = 0; i < 8; i++)
        v |= (unsigned long long)b[at + i] << (8 * i);
    return v;
}

static int same_bits(double a, double b)
{
    return memcmp(&a, &b, sizeof a) == 0;
}

/* What a state's instance holds, as the blob has it (absent parts 0). */
typedef struct Fields {
    unsigned long flag[SER_N_FLAGS];   /* me, phase, event_mode, jkr, law_ok, has_committed,
                                          peeked, resp_valid, resp_ok */
    double real[9];
    double peek_x, resp_x, resp_input, committed_input;
} Fields;

enum { F_ME, F_PHASE, F_EVENT_MODE, F_JKR, F_LAW, F_COMMITTED, F_PEEKED, F_RESP, F_RESP_OK };

static void fields_of(const Instance *in, Fields *f)
{
    int i, law = in->law_ok != 0, resp = law && in->resp_valid;
    memset(f, 0, sizeof *f);
    f->flag[F_ME] = in->me != 0;
    f->flag[F_PHASE] = (unsigned long)in->phase;
    f->flag[F_EVENT_MODE] = in->event_mode != 0;
    f->flag[F_JKR] = in->jkr != 0;
    f->flag[F_LAW] = (unsigned long)law;
    f->flag[F_COMMITTED] = law && in->has_committed;
    f->flag[F_PEEKED] = law && in->law.peeked;
    f->flag[F_RESP] = (unsigned long)resp;
    f->flag[F_RESP_OK] = resp && in->resp_ok;
    for (i = 0; i < 9; i++)
        f->real[i] = in->real[SER_REAL_VR[i]];
    if (f->flag[F_PEEKED])
        f->peek_x = in->law.peek_x;
    if (resp) {
        f->resp_x = in->resp_x;
        if (in->resp_ok)
            f->resp_input = in->resp.input;
    }
    if (f->flag[F_COMMITTED])
        f->committed_input = in->committed.input;
}

static size_t serialized_size(const State *s)
{
    return SER_FIXED + strlen(control_text(&s->inst));
}

static void serialize(const State *s, unsigned char *b)
{
    const Instance *in = &s->inst;
    const char *ctl = control_text(in);
    size_t n = strlen(ctl), size = SER_FIXED + n;
    Fields f;
    int i;
    fields_of(in, &f);
    memset(b, 0, size);
    memcpy(b, SER_MAGIC, 4);
    ser_u32(b, 4, SER_VERSION);
    ser_u32(b, 8, (unsigned long)size);
    memcpy(b + 12, CF_GUID, sizeof CF_GUID - 1);
    for (i = 0; i < SER_N_FLAGS; i++)
        ser_u32(b, SER_FLAGS + 4 * (size_t)i, f.flag[i]);
    for (i = 0; i < 9; i++)
        ser_f64(b, SER_REALS + 8 * (size_t)i, f.real[i]);
    ser_f64(b, SER_INPUTS, f.peek_x);
    ser_f64(b, SER_INPUTS + 8, f.resp_x);
    ser_f64(b, SER_INPUTS + 16, f.resp_input);
    ser_f64(b, SER_INPUTS + 24, f.committed_input);
    if (f.flag[F_LAW])
        cf_law_get_state(&in->law, b + SER_LAW, CF_STATE_SIZE);
    ser_u32(b, SER_CONTROL, (unsigned long)n);
    memcpy(b + SER_CONTROL + 4, ctl, n);
    ser_u64(b, size - 8, fnv1a64(b, size - 8));
}

static int all_zero(const unsigned char *b, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (b[i] != 0)
            return 0;
    return 1;
}

/* The blob's layout and fields, before any law is made: NULL if they are what an instance
 * can hold, else why not.  Fills *f. */
static const char *check_layout(const unsigned char *b, size_t size, Fields *f)
{
    static const char *const bad_flag[SER_N_FLAGS] = {
        "its interface flag (Model Exchange) is neither 0 nor 1",
        "its phase is not one of instantiated, initialization, stepping, terminated",
        "its event-mode flag is neither 0 nor 1", "its jkr_fast_path is neither 0 nor 1",
        "its law flag is neither 0 nor 1", "its committed-step flag is neither 0 nor 1",
        "its pending-response flag is neither 0 nor 1",
        "its response-cache flag is neither 0 nor 1", "its response flag is neither 0 nor 1"};
    unsigned long n, k;
    int i;
    if (size < SER_FIXED || memcmp(b, SER_MAGIC, 4) != 0)
        return "not a serialized state of the native contact FMU (no \"CFFS\" tag, or fewer "
               "than 384 bytes)";
    if (des_u32(b, 4) != SER_VERSION)
        return "its format version is not 1";
    if (des_u32(b, 8) != size)
        return "its length is not the length it records (truncated or extended)";
    n = des_u32(b, SER_CONTROL);
    if (n > SER_MAX_CONTROL || SER_FIXED + n != size)
        return "its control text's length does not match the blob's";
    if (des_u64(b, size - 8) != fnv1a64(b, size - 8))
        return "it is corrupt: its checksum does not match";
    if (memcmp(b + 12, CF_GUID, sizeof CF_GUID - 1) != 0
        || !all_zero(b + 12 + sizeof CF_GUID - 1, SER_GUID - (sizeof CF_GUID - 1)))
        return "it is a state of another FMU (its GUID is not " CF_GUID ")";
    memset(f, 0, sizeof *f);
    for (i = 0; i < SER_N_FLAGS; i++) {
        f->flag[i] = des_u32(b, SER_FLAGS + 4 * (size_t)i);
        if (f->flag[i] > (i == F_PHASE ? (unsigned long)PHASE_TERMINATED : 1ul))
            return bad_flag[i];
    }
    for (i = 0; i < 9; i++)
        f->real[i] = des_f64(b, SER_REALS + 8 * (size_t)i);
    f->peek_x = des_f64(b, SER_INPUTS);
    f->resp_x = des_f64(b, SER_INPUTS + 8);
    f->resp_input = des_f64(b, SER_INPUTS + 16);
    f->committed_input = des_f64(b, SER_INPUTS + 24);
    for (k = 0; k < n; k++)
        if (b[SER_CONTROL + 4 + k] == 0)
            return "its control text holds a NUL byte";
    /* what an instance can be in (fmi2.c's transitions) */
    if (f->flag[F_PHASE] >= PHASE_STEP && !f->flag[F_LAW])
        return "it is initialized but holds no law";
    if (f->flag[F_COMMITTED] && f->flag[F_PHASE] < PHASE_STEP)
        return "it has committed a step before initialization";
    if ((f->flag[F_PEEKED] || f->flag[F_RESP]) && !f->flag[F_LAW])
        return "it holds a response without a law";
    if (f->flag[F_RESP_OK] && !f->flag[F_RESP])
        return "it holds a response outside the response cache";
    if (!f->flag[F_ME] && f->flag[F_PHASE] == PHASE_STEP && !f->flag[F_EVENT_MODE])
        return "a Co-Simulation state in Continuous-Time Mode";
    if ((!f->flag[F_PEEKED] && !same_bits(f->peek_x, 0.0))
        || (!f->flag[F_RESP] && !same_bits(f->resp_x, 0.0))
        || (!f->flag[F_RESP_OK] && !same_bits(f->resp_input, 0.0))
        || (!f->flag[F_COMMITTED] && !same_bits(f->committed_input, 0.0))
        || (!f->flag[F_LAW] && !all_zero(b + SER_LAW, CF_STATE_SIZE)))
        return "it holds an input or a law state that its flags say is absent";
    if (f->flag[F_PEEKED] && f->flag[F_RESP_OK] && !same_bits(f->peek_x, f->resp_input))
        return "its pending response and its response cache have different inputs";
    return NULL;
}

/* The instance the blob describes, made into st (storage allocated: st->tab), its law built
 * and checked by the core (cf_law_set_state) and its cached responses recomputed.  1, or 0
 * with c->log saying why (st's control is then freed by the caller). */
static int restore_into(Instance *c, const unsigned char *b, size_t size, State *st)
{
    Instance *in = &st->inst;
    unsigned char initial[CF_STATE_SIZE], again[CF_STATE_SIZE];
    int events[CF_MAX_STEP_EVENTS], n_events, i;
    const char *why;
    size_t n;
    Fields f;
    double sc;
    cf_Output out;
    why = check_layout(b, size, &f);
    if (why != NULL) {
        snprintf(c->log, sizeof c->log, "fmi2DeSerializeFMUstate refused: %s; nothing was "
                 "changed", why);
        return 0;
    }
    memset(in, 0, sizeof *in);
    in->cb = c->cb;
    in->name = c->name;
    in->logging = c->logging;
    in->tab = st->tab;
    in->me = (int)f.flag[F_ME];
    in->phase = (int)f.flag[F_PHASE];
    in->event_mode = (int)f.flag[F_EVENT_MODE];
    in->jkr = (int)f.flag[F_JKR];
    memcpy(in->real, START_REAL, sizeof in->real);
    for (i = 0; i < 9; i++)
        in->real[SER_REAL_VR[i]] = f.real[i];
    in->t_end = -INF_D;
    n = des_u32(b, SER_CONTROL);
    if (!(n == 12 && memcmp(b + SER_CONTROL + 4, "displacement", 12) == 0)) {
        in->control = (char *)c->cb.allocateMemory(n + 1, 1);
        if (in->control == NULL) {
            snprintf(c->log, sizeof c->log, "fmi2DeSerializeFMUstate: out of memory; nothing "
                     "was changed");
            return 0;
        }
        memcpy(in->control, b + SER_CONTROL + 4, n);
        in->control[n] = '\0';
    }
    if (strlen(control_text(in)) != n || memcmp(control_text(in), b + SER_CONTROL + 4, n) != 0) {
        snprintf(c->log, sizeof c->log, "fmi2DeSerializeFMUstate refused: its control text is "
                 "not this FMU's fixed control ('%s'); nothing was changed", control_text(in));
        return 0;
    }
    if (!f.flag[F_LAW])
        return 1;
#define REFUSE_STATE(...) do { \
        int k_ = snprintf(c->log, sizeof c->log, "fmi2DeSerializeFMUstate refused: "); \
        snprintf(c->log + k_, sizeof c->log - (size_t)k_, __VA_ARGS__); \
        return 0; } while (0)
    if (!build_law(in))
        REFUSE_STATE("the state's law cannot be made: %.400s; nothing was changed", in->log);
    cf_law_get_state(&in->law, initial, sizeof initial);
    if (cf_law_set_state(&in->law, b + SER_LAW, CF_STATE_SIZE, in->msg, sizeof in->msg)
        != CF_OK)
        REFUSE_STATE("the law refuses its state: %.400s; nothing was changed", in->msg);
    cf_law_get_state(&in->law, again, sizeof again);
    if (memcmp(again, b + SER_LAW, CF_STATE_SIZE) != 0)   /* (the core refuses what it
                                                              would not write; kept as a guard) */
        REFUSE_STATE("its law state does not read back as written (a field the law ignores "
                     "is not 0); nothing was changed");
    if (!f.flag[F_COMMITTED] && memcmp(initial, b + SER_LAW, CF_STATE_SIZE) != 0)
        REFUSE_STATE("its law has left the initial state without a committed step; nothing "
                     "was changed");
    sc = in->law.s.in_scale;
    in->has_committed = (int)f.flag[F_COMMITTED];
    if (in->has_committed) {   /* the committed output: the law's state at its own input */
        if (!(in->law.st.has_x && f.committed_input * sc == in->law.st.x)
            || cf_law_respond(&in->law, f.committed_input, &in->committed, events, &n_events,
                              in->msg, sizeof in->msg) != CF_OK)
            REFUSE_STATE("its committed output's input is not the law state's; nothing was "
                         "changed");
        in->law.peeked = 0;
    }
    in->resp_valid = (int)f.flag[F_RESP];
    in->resp_ok = (int)f.flag[F_RESP_OK];
    in->resp_x = f.resp_x;
    if (in->resp_ok) {         /* the response to the cached input, made with resp_input */
        if (!(f.resp_input * sc == f.resp_x * sc) || respond_to(in, f.resp_input) != CF_OK)
            REFUSE_STATE("its cached response is not one the law gives at its input; nothing "
                         "was changed");
        in->law.peeked = 0;
    } else if (in->resp_valid && isfinite(f.resp_x)) {
        int answered = respond_to(in, f.resp_x) == CF_OK;
        memset(&in->resp, 0, sizeof in->resp);     /* (no response is kept) */
        memset(&in->resp_st, 0, sizeof in->resp_st);
        in->resp_held = 0;
        if (answered)
            REFUSE_STATE("it says the law has no response at an input where it has one; "
                         "nothing was changed");
    }
    in->law.peeked = 0;
    if (f.flag[F_PEEKED]
        && cf_law_respond(&in->law, f.peek_x, &out, events, &n_events, in->msg,
                          sizeof in->msg) != CF_OK)
        REFUSE_STATE("its pending response is not one the law gives; nothing was changed");
#undef REFUSE_STATE
    return 1;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size)
{
    Instance *c = (Instance *)comp;
    const State *s = (const State *)state;
    if (c == NULL)
        return fmi2Error;
    if (size == NULL)
        return null_argument(c, "fmi2SerializedFMUstateSize");
    if (s == NULL || !is_state(s))
        return refuse(c, fmi2Error, "fmi2SerializedFMUstateSize: not an FMU state of this "
                      "model");
    *size = serialized_size(s);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size)
{
    Instance *c = (Instance *)comp;
    const State *s = (const State *)state;
    size_t need;
    if (c == NULL)
        return fmi2Error;
    if (bytes == NULL)
        return null_argument(c, "fmi2SerializeFMUstate");
    if (s == NULL || !is_state(s))
        return refuse(c, fmi2Error, "fmi2SerializeFMUstate: not an FMU state of this model");
    need = serialized_size(s);
    if (size < need) {
        snprintf(c->log, sizeof c->log, "fmi2SerializeFMUstate: the buffer holds %lu bytes, "
                 "the state needs %lu (fmi2SerializedFMUstateSize); nothing was written",
                 (unsigned long)size, (unsigned long)need);
        return refuse(c, fmi2Error, c->log);
    }
    serialize(s, (unsigned char *)bytes);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state)
{
    Instance *c = (Instance *)comp;
    State *old, *s;
    if (c == NULL)
        return fmi2Error;
    if (bytes == NULL || state == NULL)
        return null_argument(c, "fmi2DeSerializeFMUstate");
    old = (State *)*state;
    if (old != NULL && !is_state(old))
        return refuse(c, fmi2Error, "fmi2DeSerializeFMUstate: the state passed to overwrite "
                      "is not one of this FMU's; nothing was changed");
    /* made aside, so that a refused blob changes nothing (not even a state to overwrite) */
    s = (State *)c->cb.allocateMemory(1, sizeof(State));
    if (s != NULL) {
        s->tab = (cf_BranchTable *)c->cb.allocateMemory(1, cf_branch_table_size());
        if (s->tab == NULL) {
            c->cb.freeMemory(s);
            s = NULL;
        }
    }
    if (s == NULL)
        return refuse(c, fmi2Error, "fmi2DeSerializeFMUstate: out of memory; nothing was "
                      "changed");
    if (!restore_into(c, (const unsigned char *)bytes, size, s)) {
        if (s->inst.control)
            c->cb.freeMemory(s->inst.control);
        c->cb.freeMemory(s->tab);
        c->cb.freeMemory(s);
        return refuse(c, fmi2Error, c->log);
    }
    memcpy(s->magic, STATE_MAGIC, sizeof STATE_MAGIC);
    if (old == NULL) {
        *state = (fmi2FMUstate)s;
        return fmi2OK;
    }
    /* into the state passed, which keeps its storage */
    if (old->inst.control)
        c->cb.freeMemory(old->inst.control);
    old->inst = s->inst;
    memcpy(old->tab, s->tab, cf_branch_table_size());
    old->inst.tab = old->tab;
    old->inst.law.tab = old->tab;
    c->cb.freeMemory(s->tab);
    c->cb.freeMemory(s);
    return fmi2OK;
}
