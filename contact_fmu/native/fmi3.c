/* fmi3.c -- the FMI 3.0 layer of the native contact FMU: Model Exchange and Co-Simulation.
 *
 * The law is machine.h (Hui et al. 2015, the three-mode adhesive contact with surface tension:
 * the equilibrium branch G = W, (28a) and (33), with jump-in and pull-off); this file maps the
 * FMI 3.0 calls onto it exactly as fmi2.c maps the FMI 2.0 ones, with the same variables, value
 * references, units and start values (contact_fmu/fmu/slave.py), in FMI 3.0 types:
 *
 *   0 R [m]  1 mu [Pa]  2 nu [1]  3 sigma [N/m]  4 W [J/m2]  5 control (String)
 *   6 k_support [N/m]  7 jkr_fast_path (Boolean)          -- parameters (fixed)
 *   8 delta [m]  9 F_applied [N]  10 z [m]                 -- inputs
 *   11 F [N]  12 a [m]  13 depth [m]  14 in_contact (Boolean)  15 events (Int32)
 *   16 k_contact [N/m]  17 W_ext [J]  18 E_released [J]  19 omega [1]
 *   20 small_strain_ok (Boolean)                            -- outputs
 *   21 time [s] (independent)  22 contact_indicator [1] (local: the event indicator)
 *
 * Real variables are Float64, Integer is Int32.  FMI 3.0 needs the independent variable and
 * an event indicator that is a variable: 21 and 22 are the two the FMI 2.0 FMU does not have.
 *
 * Outputs are direct feedthrough: the response cf_law_respond(x) to the input currently set;
 * fmi3DoStep commits it (cf_law_step).  Model Exchange has no continuous states and one event
 * indicator in the mode's normalized input X (fmi2.c's rule): out of contact -X (the touch,
 * jump-in at X = 0), in contact X - X_end (the pull-off at the branch end; X for W = 0); the
 * jump is taken in fmi3UpdateDiscreteStates, which commits the input.
 *
 * FMI 3.0 has no memory callbacks: the instance, its name, its branch table (cf_BranchTable,
 * allocated once in fmi3Instantiate*), the control text (fmi3SetString) and FMU states
 * (fmi3GetFMUState) come from calloc/free; nothing is allocated in a step.  The logger of
 * FMI 3.0 takes the message as plain text (no format string), so user text is never a format.
 * Statuses as fmi2.c: fmi3Discard for a refused step (bad input, time going backwards, bad
 * step size) that may be retried, nothing changed; fmi3Error for misuse (unknown value
 * reference, a wrong type, NULL arrays, nValues != nValueReferences, an invalid parameter, a
 * call out of order, a foreign FMU state, a function the FMU does not provide), nothing
 * changed; fmi3Fatal is never returned.  Every refusal is logged at category logStatusError.
 * No globals, no I/O.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "machine.h"

/* The instantiation token: -DCF_GUID="{...}" in the host-platform build (fmu_build3.py),
 * else the generated header of the zig builds and of the source FMU (fmu_build.write_sources),
 * so that an importer compiles sources/ as buildDescription.xml lists it. */
#ifndef CF_GUID
#include "cf_guid.h"
#endif

#define N_VARS 23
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
#define VR_TIME 21
#define VR_INDICATOR 22

#define LOG_SIZE 640
#define NAN_D ((double)NAN)
#define INF_D ((double)INFINITY)

/* the instance's phase: Instantiated, Initialization Mode, initialized (CS: Step Mode; ME:
 * Event or Continuous-Time Mode, event_mode), Terminated */
enum { PHASE_INSTANTIATED, PHASE_INIT, PHASE_STEP, PHASE_TERMINATED };

/* the tag of this model's FMU states: the instantiation token's text */
static const char STATE_MAGIC[] = CF_GUID;

static const char *const INPUT_NAME[3] = {"delta", "F_applied", "z"};
static const char *const CONTROL_NAME[3] = {"displacement", "load", "compliant"};
static const char *const REAL_NAME[11] = {"R", "mu", "nu", "sigma", "W", "control",
                                          "k_support", "jkr_fast_path", "delta",
                                          "F_applied", "z"};

/* start values (slave.py PARAMETERS, INPUTS) */
static const double START_REAL[11] = {1.0e-4, 1.0e3, 0.5, 0.02, 1.0e-4, 0.0, 0.1, 0.0,
                                      -1.0e-8, -1.0e-9, -1.0e-8};

typedef struct Instance {
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logger;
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
    double time;            /* the independent variable: start, doStep's end, fmi3SetTime */
    double t_end, h_last;   /* CS: end and size of the last step (t_end -inf: none yet) */
    char msg[CF_MESSAGE_SIZE];
    char log[LOG_SIZE];
} Instance;

/* an FMU state (fmi3GetFMUState): a copy of everything that changes, table included */
typedef struct State {
    char magic[sizeof STATE_MAGIC];
    Instance inst;
    cf_BranchTable *tab;    /* the state's own copy of the table */
} State;

/* --- logging ----------------------------------------------------------------------------------- */
static void log_text(Instance *c, fmi3Status status, const char *category, const char *text)
{
    if (c->logger == NULL)
        return;
    if (status == fmi3OK && !c->logging)
        return;
    c->logger(c->env, status, category, text);
}

static fmi3Status refuse(Instance *c, fmi3Status status, const char *text)
{
    log_text(c, fmi3Error, "logStatusError", text);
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
    free(c->control);
    c->control = NULL;
    c->phase = PHASE_INSTANTIATED;
    c->event_mode = 0;
    forget_law(c);
    c->has_committed = 0;
    c->time = 0.0;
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

/* The law for the present parameters (ContactFMUSlave._make_law); fmi3Error with a message
 * naming the parameter if they are refused. */
static fmi3Status make_law(Instance *c)
{
    cf_Parameters p;
    const char *ctl = control_text(c), *which;
    int mode, status;
    if (c->law_ok)
        return fmi3OK;
    for (mode = 0; mode < 3; mode++)
        if (strcmp(ctl, CONTROL_NAME[mode]) == 0)
            break;
    if (mode == 3) {
        snprintf(c->log, sizeof c->log, "invalid parameter control: must be one of "
                 "displacement, load, compliant (got '%.200s')", ctl);
        return refuse(c, fmi3Error, c->log);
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
        return refuse(c, fmi3Error, c->log);
    }
    c->mode = mode;
    c->law_ok = 1;
    c->resp_valid = 0;
    return fmi3OK;
}

/* The response to the present input (ContactFMUSlave._state/_response), cached per input. */
static fmi3Status response(Instance *c, const cf_Output **out)
{
    int events[CF_MAX_STEP_EVENTS], n_events, status;
    double x;
    fmi3Status s = make_law(c);
    if (s != fmi3OK)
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
                log_text(c, fmi3Warning, "logStatusWarning", c->log);
            }
        }
    }
    *out = c->resp_ok ? &c->resp : NULL;
    return fmi3OK;
}

/* The event indicator (fmi2.c's rule) from the committed state and the input set now:
 * out of contact -X (touch at X = 0), in contact X - X_end (pull-off at the branch end), or
 * X without adhesion (W = 0: contact lost at X <= 0); X = x in_scale. */
static fmi3Status indicator(Instance *c, double *z)
{
    const cf_LawState *st;
    double X;
    fmi3Status s = make_law(c);
    if (s != fmi3OK)
        return s;
    st = &c->law.st;
    X = c->real[VR_DELTA + c->mode] * c->law.s.in_scale;
    if (!st->in_contact)
        *z = -X;
    else
        *z = c->law.s.adhesive ? X - c->law.X_min : X;
    return fmi3OK;
}

static int is_input(fmi3ValueReference vr)
{
    return vr >= VR_DELTA && vr <= VR_Z;
}

static int is_real_parameter(fmi3ValueReference vr)
{
    return vr <= VR_W || vr == VR_K_SUPPORT;
}

static int is_real_output(fmi3ValueReference vr)
{
    return (vr >= VR_F && vr <= VR_DEPTH) || (vr >= VR_K_CONTACT && vr <= VR_OMEGA);
}

static fmi3Status bad_reference(Instance *c, const char *call, fmi3ValueReference vr,
                                const char *what)
{
    snprintf(c->log, sizeof c->log, "%s: value reference %u is not %s; nothing was %s", call,
             (unsigned)vr, what, call[4] == 'S' ? "set" : "returned");
    return refuse(c, fmi3Error, c->log);
}

static fmi3Status null_argument(Instance *c, const char *call)
{
    snprintf(c->log, sizeof c->log, "%s: NULL value reference or value array", call);
    return refuse(c, fmi3Error, c->log);
}

/* The checks every get/set starts with: the arrays, and one value per reference (all the
 * variables are scalars).  fmi3OK to go on; *done set when there is nothing to do. */
static fmi3Status check_arrays(Instance *c, const char *call, const void *vr, size_t nvr,
                               const void *value, size_t nvalues, int *done)
{
    *done = 0;
    if (nvalues != nvr) {
        snprintf(c->log, sizeof c->log, "%s: nValues = %lu but nValueReferences = %lu (every "
                 "variable is a scalar); nothing was done", call, (unsigned long)nvalues,
                 (unsigned long)nvr);
        return refuse(c, fmi3Error, c->log);
    }
    if (nvr == 0) {
        *done = 1;
        return fmi3OK;
    }
    if (vr == NULL || value == NULL)
        return null_argument(c, call);
    return fmi3OK;
}

/* A parameter may change until initialization is done; after it, only to the same value. */
static fmi3Status check_parameter(Instance *c, const char *name, int same)
{
    if (c->phase >= PHASE_STEP && !same) {
        snprintf(c->log, sizeof c->log, "parameter %s is fixed after initialization; "
                 "nothing was set", name);
        return refuse(c, fmi3Error, c->log);
    }
    return fmi3OK;
}

/* --- FMI 3.0: common functions ----------------------------------------------------------------- */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    Instance *c = (Instance *)instance;
    (void)nCategories;
    (void)categories;
    if (c == NULL)
        return fmi3Error;
    c->logging = loggingOn ? 1 : 0;
    return fmi3OK;
}

static void log_before_instance(fmi3InstanceEnvironment env, fmi3LogMessageCallback logger,
                                const char *text)
{
    if (logger != NULL)
        logger(env, fmi3Error, "logStatusError", text);
}

/* The instance for Model Exchange (me) or Co-Simulation, or NULL (a wrong token, no memory). */
static fmi3Instance instantiate(fmi3String instanceName, fmi3String token, int me,
                                fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                                fmi3LogMessageCallback logger)
{
    Instance *c;
    size_t n;
    const char *name = instanceName ? instanceName : "";
    if (token == NULL || strcmp(token, CF_GUID) != 0) {
        log_before_instance(env, logger, "fmi3Instantiate: the instantiation token is not this "
                            "FMU's (" CF_GUID ")");
        return NULL;
    }
    c = (Instance *)calloc(1, sizeof(Instance));
    if (c == NULL)
        return NULL;
    n = strlen(name) + 1;
    c->name = (char *)malloc(n);
    c->tab = (cf_BranchTable *)malloc(cf_branch_table_size());
    if (c->name == NULL || c->tab == NULL) {
        free(c->name);
        free(c->tab);
        free(c);
        return NULL;
    }
    memcpy(c->name, name, n);
    c->env = env;
    c->logger = logger;
    c->logging = loggingOn ? 1 : 0;
    c->me = me;
    set_defaults(c);
    return (fmi3Instance)c;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)resourcePath;
    (void)visible;
    return instantiate(instanceName, instantiationToken, 1, loggingOn, instanceEnvironment,
                       logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName,
                                         fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)resourcePath;
    (void)visible;
    (void)earlyReturnAllowed;         /* doStep never returns early */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    if (eventModeUsed) {
        log_before_instance(instanceEnvironment, logMessage, "fmi3InstantiateCoSimulation: "
                            "eventModeUsed is not possible (hasEventMode = false)");
        return NULL;
    }
    if (nRequiredIntermediateVariables != 0) {
        log_before_instance(instanceEnvironment, logMessage, "fmi3InstantiateCoSimulation: no "
                            "intermediate variables (providesIntermediateUpdate = false)");
        return NULL;
    }
    return instantiate(instanceName, instantiationToken, 0, loggingOn, instanceEnvironment,
                       logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName,
                                               fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    log_before_instance(instanceEnvironment, logMessage, "fmi3InstantiateScheduledExecution: "
                        "the FMU provides Model Exchange and Co-Simulation only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Instance *c = (Instance *)instance;
    if (c == NULL)
        return;
    free(c->control);
    free(c->tab);
    free(c->name);
    free(c);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    Instance *c = (Instance *)instance;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (c == NULL)
        return fmi3Error;
    if (c->phase != PHASE_INSTANTIATED)
        return refuse(c, fmi3Error, "fmi3EnterInitializationMode refused: the instance is "
                      "already initialized (fmi3Reset starts afresh)");
    c->phase = PHASE_INIT;
    c->time = startTime;
    c->t_end = isfinite(startTime) ? startTime : -INF_D;
    c->h_last = 0.0;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    Instance *c = (Instance *)instance;
    fmi3Status s;
    if (c == NULL)
        return fmi3Error;
    if (c->phase != PHASE_INIT)
        return refuse(c, fmi3Error, "fmi3ExitInitializationMode refused: call "
                      "fmi3EnterInitializationMode first");
    s = make_law(c);
    if (s != fmi3OK)
        return s;
    c->phase = PHASE_STEP;
    c->event_mode = c->me;  /* ME: Event Mode follows initialization; CS: Step Mode */
    snprintf(c->log, sizeof c->log, "native contact FMU initialized: control = %s, omega = %.6g",
             CONTROL_NAME[c->mode], c->law.s.omega);
    log_text(c, fmi3OK, "logEvents", c->log);
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    Instance *c = (Instance *)instance;
    if (c == NULL)
        return fmi3Error;
    if (c->phase != PHASE_STEP)
        return refuse(c, fmi3Error, "fmi3Terminate refused: the instance is not initialized "
                      "(or already terminated)");
    c->phase = PHASE_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    Instance *c = (Instance *)instance;
    if (c == NULL)
        return fmi3Error;
    set_defaults(c);
    return fmi3OK;
}

/* --- get ------------------------------------------------------------------------------------------ */
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 value[], size_t nValues)
{
    Instance *c = (Instance *)instance;
    const cf_Output *o = NULL;
    size_t i;
    int need = 0, law = 0, done;
    double z = NAN_D;
    fmi3Status s;
    if (c == NULL)
        return fmi3Error;
    if ((s = check_arrays(c, "fmi3GetFloat64", vr, nvr, value, nValues, &done)) != fmi3OK
        || done)
        return s;
    for (i = 0; i < nvr; i++) {
        if (!(is_real_parameter(vr[i]) || is_input(vr[i]) || is_real_output(vr[i])
              || vr[i] == VR_TIME || vr[i] == VR_INDICATOR))
            return bad_reference(c, "fmi3GetFloat64", vr[i], "a Float64 variable");
        need |= is_real_output(vr[i]) && vr[i] != VR_OMEGA;
        law |= vr[i] == VR_OMEGA || vr[i] == VR_INDICATOR;
    }
    if (need) {
        s = response(c, &o);
        if (s != fmi3OK)
            return s;
    } else if (law) {
        s = make_law(c);   /* omega and the indicator need the law, not a response */
        if (s != fmi3OK)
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
        case VR_TIME: value[i] = c->time; break;
        case VR_INDICATOR:
            indicator(c, &z);
            value[i] = z;
            break;
        default: value[i] = c->real[vr[i]]; break;
        }
    }
    return fmi3OK;
}

/* The discrete outputs: the response's, or without one the committed state's (the start
 * state before the first step). */
static fmi3Status discrete(Instance *c, fmi3ValueReference vr, int *v)
{
    const cf_Output *o;
    fmi3Status s = response(c, &o);
    if (s != fmi3OK)
        return s;
    if (o == NULL && c->has_committed)
        o = &c->committed;
    if (vr == VR_IN_CONTACT)
        *v = o ? o->in_contact : 0;
    else if (vr == VR_EVENTS)
        *v = o ? o->events : 0;
    else
        *v = o ? o->small_strain_ok : 1;
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int32 value[], size_t nValues)
{
    Instance *c = (Instance *)instance;
    size_t i;
    int v, done;
    fmi3Status s;
    if (c == NULL)
        return fmi3Error;
    if ((s = check_arrays(c, "fmi3GetInt32", vr, nvr, value, nValues, &done)) != fmi3OK || done)
        return s;
    for (i = 0; i < nvr; i++)
        if (vr[i] != VR_EVENTS)
            return bad_reference(c, "fmi3GetInt32", vr[i], "an Int32 variable");
    s = discrete(c, VR_EVENTS, &v);
    if (s != fmi3OK)
        return s;
    for (i = 0; i < nvr; i++)
        value[i] = v;
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Boolean value[], size_t nValues)
{
    Instance *c = (Instance *)instance;
    size_t i;
    int v, done;
    fmi3Status s;
    if (c == NULL)
        return fmi3Error;
    if ((s = check_arrays(c, "fmi3GetBoolean", vr, nvr, value, nValues, &done)) != fmi3OK
        || done)
        return s;
    for (i = 0; i < nvr; i++)
        if (vr[i] != VR_JKR && vr[i] != VR_IN_CONTACT && vr[i] != VR_SMALL_STRAIN)
            return bad_reference(c, "fmi3GetBoolean", vr[i], "a Boolean variable");
    for (i = 0; i < nvr; i++) {
        if (vr[i] == VR_JKR) {
            value[i] = c->jkr ? fmi3True : fmi3False;
        } else {
            s = discrete(c, vr[i], &v);
            if (s != fmi3OK)
                return s;
            value[i] = v ? fmi3True : fmi3False;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         fmi3String value[], size_t nValues)
{
    Instance *c = (Instance *)instance;
    size_t i;
    int done;
    fmi3Status s;
    if (c == NULL)
        return fmi3Error;
    if ((s = check_arrays(c, "fmi3GetString", vr, nvr, value, nValues, &done)) != fmi3OK
        || done)
        return s;
    for (i = 0; i < nvr; i++)
        if (vr[i] != VR_CONTROL)
            return bad_reference(c, "fmi3GetString", vr[i], "a String variable");
    for (i = 0; i < nvr; i++)
        value[i] = control_text(c);
    return fmi3OK;
}

/* The types the model has no variable of: nothing to get or set (nvr = 0 is fine). */
static fmi3Status no_variable(fmi3Instance instance, const char *call, const char *type,
                              const fmi3ValueReference vr[], size_t nvr)
{
    Instance *c = (Instance *)instance;
    char what[48];
    if (c == NULL)
        return fmi3Error;
    if (nvr == 0)
        return fmi3OK;
    if (vr == NULL)
        return null_argument(c, call);
    snprintf(what, sizeof what, "a variable of type %s (the model has none)", type);
    return bad_reference(c, call, vr[0], what);
}

fmi3Status fmi3GetFloat32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float32 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3GetFloat32", "Float32", vr, nvr); }
fmi3Status fmi3GetInt8(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                       fmi3Int8 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3GetInt8", "Int8", vr, nvr); }
fmi3Status fmi3GetUInt8(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        fmi3UInt8 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3GetUInt8", "UInt8", vr, nvr); }
fmi3Status fmi3GetInt16(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int16 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3GetInt16", "Int16", vr, nvr); }
fmi3Status fmi3GetUInt16(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         fmi3UInt16 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3GetUInt16", "UInt16", vr, nvr); }
fmi3Status fmi3GetUInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         fmi3UInt32 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3GetUInt32", "UInt32", vr, nvr); }
fmi3Status fmi3GetInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int64 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3GetInt64", "Int64", vr, nvr); }
fmi3Status fmi3GetUInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         fmi3UInt64 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3GetUInt64", "UInt64", vr, nvr); }
fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         size_t sizes[], fmi3Binary v[], size_t n)
{ (void)sizes; (void)v; (void)n; return no_variable(c, "fmi3GetBinary", "Binary", vr, nvr); }
fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock v[])
{ (void)v; return no_variable(c, "fmi3GetClock", "Clock", vr, nvr); }

/* --- set: all or nothing ---------------------------------------------------------------------------- */
fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 value[], size_t nValues)
{
    Instance *c = (Instance *)instance;
    size_t i;
    int params = 0, done;
    fmi3Status s;
    if (c == NULL)
        return fmi3Error;
    if ((s = check_arrays(c, "fmi3SetFloat64", vr, nvr, value, nValues, &done)) != fmi3OK
        || done)
        return s;
    for (i = 0; i < nvr; i++) {
        if (is_input(vr[i]))
            continue;
        if (!is_real_parameter(vr[i]))
            return bad_reference(c, "fmi3SetFloat64", vr[i], "a Float64 variable that can be "
                                 "set");
        s = check_parameter(c, REAL_NAME[vr[i]], value[i] == c->real[vr[i]]);
        if (s != fmi3OK)
            return s;
        params |= value[i] != c->real[vr[i]] || !(value[i] == value[i]);
    }
    for (i = 0; i < nvr; i++)
        if (is_input(vr[i]) || c->phase < PHASE_STEP)
            c->real[vr[i]] = value[i];
    if (params && c->phase < PHASE_STEP)
        forget_law(c);
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 value[], size_t nValues)
{
    Instance *c = (Instance *)instance;
    int done;
    fmi3Status s;
    if (c == NULL)
        return fmi3Error;
    if ((s = check_arrays(c, "fmi3SetInt32", vr, nvr, value, nValues, &done)) != fmi3OK || done)
        return s;
    return bad_reference(c, "fmi3SetInt32", vr[0], "an Int32 variable that can be set");
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean value[], size_t nValues)
{
    Instance *c = (Instance *)instance;
    size_t i;
    int v, done;
    fmi3Status s;
    if (c == NULL)
        return fmi3Error;
    if ((s = check_arrays(c, "fmi3SetBoolean", vr, nvr, value, nValues, &done)) != fmi3OK
        || done)
        return s;
    v = c->jkr;
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_JKR)
            return bad_reference(c, "fmi3SetBoolean", vr[i], "a Boolean variable that can "
                                 "be set");
        s = check_parameter(c, "jkr_fast_path", (value[i] != fmi3False) == (c->jkr != 0));
        if (s != fmi3OK)
            return s;
        v = value[i] != fmi3False;
    }
    if (v != c->jkr) {
        c->jkr = v;
        forget_law(c);
    }
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3String value[], size_t nValues)
{
    Instance *c = (Instance *)instance;
    size_t i, n;
    const char *last = NULL;
    char *copy;
    int done;
    fmi3Status s;
    if (c == NULL)
        return fmi3Error;
    if ((s = check_arrays(c, "fmi3SetString", vr, nvr, value, nValues, &done)) != fmi3OK
        || done)
        return s;
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_CONTROL)
            return bad_reference(c, "fmi3SetString", vr[i], "a String variable that can be "
                                 "set");
        if (value[i] == NULL)
            return null_argument(c, "fmi3SetString");
        s = check_parameter(c, "control", strcmp(value[i], control_text(c)) == 0);
        if (s != fmi3OK)
            return s;
        last = value[i];
    }
    if (strcmp(last, control_text(c)) == 0)
        return fmi3OK;
    n = strlen(last) + 1;
    copy = (char *)malloc(n);
    if (copy == NULL)
        return refuse(c, fmi3Error, "fmi3SetString: out of memory; nothing was set");
    memcpy(copy, last, n);
    free(c->control);
    c->control = copy;
    forget_law(c);
    return fmi3OK;
}

fmi3Status fmi3SetFloat32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float32 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3SetFloat32", "Float32", vr, nvr); }
fmi3Status fmi3SetInt8(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                       const fmi3Int8 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3SetInt8", "Int8", vr, nvr); }
fmi3Status fmi3SetUInt8(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3UInt8 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3SetUInt8", "UInt8", vr, nvr); }
fmi3Status fmi3SetInt16(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int16 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3SetInt16", "Int16", vr, nvr); }
fmi3Status fmi3SetUInt16(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3UInt16 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3SetUInt16", "UInt16", vr, nvr); }
fmi3Status fmi3SetUInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3UInt32 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3SetUInt32", "UInt32", vr, nvr); }
fmi3Status fmi3SetInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int64 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3SetInt64", "Int64", vr, nvr); }
fmi3Status fmi3SetUInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3UInt64 v[], size_t n)
{ (void)v; (void)n; return no_variable(c, "fmi3SetUInt64", "UInt64", vr, nvr); }
fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         const size_t sizes[], const fmi3Binary v[], size_t n)
{ (void)sizes; (void)v; (void)n; return no_variable(c, "fmi3SetBinary", "Binary", vr, nvr); }
fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock v[])
{ (void)v; return no_variable(c, "fmi3SetClock", "Clock", vr, nvr); }

/* --- what the FMU does not provide --------------------------------------------------------------- */
static fmi3Status not_provided(fmi3Instance instance, const char *text)
{
    Instance *c = (Instance *)instance;
    if (c == NULL)
        return fmi3Error;
    return refuse(c, fmi3Error, text);
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr,
                                               size_t *n)
{
    (void)vr; (void)n;
    return not_provided(c, "fmi3GetNumberOfVariableDependencies: not provided (the "
                        "dependencies are in the model description's ModelStructure)");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t n)
{
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)n;
    return not_provided(c, "fmi3GetVariableDependencies: not provided (the dependencies are "
                        "in the model description's ModelStructure)");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance c)
{
    return not_provided(c, "fmi3EnterConfigurationMode refused: the FMU has no structural "
                        "parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance c)
{
    return not_provided(c, "fmi3ExitConfigurationMode refused: the FMU has no structural "
                        "parameters");
}

#define NO_CLOCKS ": the FMU has no clocks"
fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier q[])
{ (void)vr; (void)nvr; (void)intervals; (void)q;
  return not_provided(c, "fmi3GetIntervalDecimal" NO_CLOCKS); }
fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier q[])
{ (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)q;
  return not_provided(c, "fmi3GetIntervalFraction" NO_CLOCKS); }
fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[])
{ (void)vr; (void)nvr; (void)shifts;
  return not_provided(c, "fmi3GetShiftDecimal" NO_CLOCKS); }
fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{ (void)vr; (void)nvr; (void)counters; (void)resolutions;
  return not_provided(c, "fmi3GetShiftFraction" NO_CLOCKS); }
fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[])
{ (void)vr; (void)nvr; (void)intervals;
  return not_provided(c, "fmi3SetIntervalDecimal" NO_CLOCKS); }
fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{ (void)vr; (void)nvr; (void)counters; (void)resolutions;
  return not_provided(c, "fmi3SetIntervalFraction" NO_CLOCKS); }
fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[])
{ (void)vr; (void)nvr; (void)shifts;
  return not_provided(c, "fmi3SetShiftDecimal" NO_CLOCKS); }
fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{ (void)vr; (void)nvr; (void)counters; (void)resolutions;
  return not_provided(c, "fmi3SetShiftFraction" NO_CLOCKS); }
fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{ (void)clockReference; (void)activationTime;
  return not_provided(c, "fmi3ActivateModelPartition: no Scheduled Execution"); }

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c)
{
    return not_provided(c, "fmi3EvaluateDiscreteStates: not provided "
                        "(providesEvaluateDiscreteStates = false)");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues)
{
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues;
    return not_provided(c, "fmi3GetOutputDerivatives: not provided "
                        "(maxOutputDerivativeOrder = 0)");
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    Instance *c = (Instance *)instance;
    if (c == NULL)
        return fmi3Error;
    return refuse(c, fmi3Error, c->me ? "fmi3EnterStepMode refused: the instance is Model "
                  "Exchange" : "fmi3EnterStepMode refused: Co-Simulation has no Event Mode "
                  "here (hasEventMode = false): the instance is always in Step Mode");
}

/* --- co-simulation ------------------------------------------------------------------------------- */
static fmi3Status discard_step(Instance *c, double t, const char *why)
{
    snprintf(c->log, sizeof c->log, "doStep at t = %.17g refused: %s; state unchanged "
             "(fmi3Discard)", t, why);
    log_text(c, fmi3Error, "logStatusError", c->log);
    return fmi3Discard;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    Instance *c = (Instance *)instance;
    int events[CF_MAX_STEP_EVENTS], n_events, status;
    double x;
    char why[LOG_SIZE - 96];
    (void)noSetFMUStatePriorToCurrentPoint;
    if (c == NULL)
        return fmi3Error;
    if (c->me)
        return refuse(c, fmi3Error, "fmi3DoStep refused: the instance is Model Exchange");
    if (eventHandlingNeeded == NULL || terminateSimulation == NULL || earlyReturn == NULL
        || lastSuccessfulTime == NULL)
        return refuse(c, fmi3Error, "fmi3DoStep: NULL eventHandlingNeeded, "
                      "terminateSimulation, earlyReturn or lastSuccessfulTime");
    if (c->phase != PHASE_STEP)
        return refuse(c, fmi3Error, c->phase == PHASE_TERMINATED
                      ? "fmi3DoStep refused: the instance is terminated (only fmi3Reset or "
                        "fmi3FreeInstance may follow)"
                      : "fmi3DoStep refused: initialization is not complete (call "
                        "fmi3ExitInitializationMode first)");
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    /* a refused step got nowhere: the last successful time is where the state is */
    *lastSuccessfulTime = isfinite(c->t_end) ? c->t_end : t;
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
    c->time = c->t_end;
    *lastSuccessfulTime = c->t_end;
    return fmi3OK;
}

/* The partials of the outputs [SI] with respect to the mode's input x at the present
 * response, from the branch (28a), (33) at its radius: X = x in_scale and the control's
 * dX/da~ (kernel.h) give da/dx = L in_scale/(dX/da~); displacement: dF/ddelta = k_contact,
 * ddepth/ddelta = 1; load: dF/dF_applied = 1, ddepth/dF_applied = 1/k_contact; compliant
 * (support k): dF/dz = k_contact k/(k_contact + k), ddepth/dz = k/(k_contact + k);
 * dW_ext/dx = F ddepth/dx; dk_contact/dx a central difference of dP/dd along the branch
 * (relative step 1e-6 in a~); E_released and omega 0.  Out of contact only the depth moves
 * (= x in displacement and compliant control).  fmi2.c's partials, term for term.
 * part[] is indexed by value reference. */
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

/* The checks of both derivative calls; on fmi3OK *o is the response (NULL: none) and part[]
 * its partials. */
static fmi3Status derivative_setup(Instance *c, const char *call,
                                   const fmi3ValueReference unknowns[], size_t nUnknowns,
                                   const fmi3ValueReference knowns[], size_t nKnowns,
                                   const void *seed, size_t nSeed, const void *sens,
                                   size_t nSens, size_t want_seed, size_t want_sens,
                                   const cf_Output **o, double part[N_VARS])
{
    size_t i;
    fmi3Status st;
    if (nSeed != want_seed || nSens != want_sens) {
        snprintf(c->log, sizeof c->log, "%s: nSeed = %lu and nSensitivity = %lu, expected %lu "
                 "and %lu (every variable is a scalar)", call, (unsigned long)nSeed,
                 (unsigned long)nSens, (unsigned long)want_seed, (unsigned long)want_sens);
        return refuse(c, fmi3Error, c->log);
    }
    if ((nKnowns > 0 && knowns == NULL) || (nUnknowns > 0 && unknowns == NULL)
        || (nSeed > 0 && seed == NULL) || (nSens > 0 && sens == NULL))
        return null_argument(c, call);
    for (i = 0; i < nKnowns; i++)
        if (!is_input(knowns[i]))
            return bad_reference(c, call, knowns[i], "an input");
    for (i = 0; i < nUnknowns; i++)
        if (!is_real_output(unknowns[i]))
            return bad_reference(c, call, unknowns[i], "a Float64 output");
    st = response(c, o);
    if (st != fmi3OK)
        return st;
    if (*o != NULL)
        partials(c, *o, part);
    return fmi3OK;
}

/* sensitivity[i] = sum_j d unknown_i / d known_j seed[j] */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance,
                                        const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns,
                                        const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    Instance *c = (Instance *)instance;
    const cf_Output *o = NULL;
    double part[N_VARS], dx = 0.0;
    size_t i;
    fmi3Status st;
    if (c == NULL)
        return fmi3Error;
    st = derivative_setup(c, "fmi3GetDirectionalDerivative", unknowns, nUnknowns, knowns,
                          nKnowns, seed, nSeed, sensitivity, nSensitivity, nKnowns, nUnknowns,
                          &o, part);
    if (st != fmi3OK)
        return st;
    for (i = 0; i < nKnowns; i++)
        if (knowns[i] == (fmi3ValueReference)(VR_DELTA + c->mode))
            dx += seed[i];           /* the other inputs do not enter */
    for (i = 0; i < nUnknowns; i++)
        sensitivity[i] = o == NULL ? NAN_D : part[unknowns[i]] * dx;
    return fmi3OK;
}

/* sensitivity[j] = sum_i seed[i] d unknown_i / d known_j */
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    Instance *c = (Instance *)instance;
    const cf_Output *o = NULL;
    double part[N_VARS], dual = 0.0;
    size_t i;
    fmi3Status st;
    if (c == NULL)
        return fmi3Error;
    st = derivative_setup(c, "fmi3GetAdjointDerivative", unknowns, nUnknowns, knowns, nKnowns,
                          seed, nSeed, sensitivity, nSensitivity, nUnknowns, nKnowns, &o, part);
    if (st != fmi3OK)
        return st;
    if (o != NULL)
        for (i = 0; i < nUnknowns; i++)
            dual += seed[i] * part[unknowns[i]];
    for (i = 0; i < nKnowns; i++)
        sensitivity[i] = o == NULL ? NAN_D
                         : knowns[i] == (fmi3ValueReference)(VR_DELTA + c->mode) ? dual : 0.0;
    return fmi3OK;
}

/* --- Model Exchange: no continuous states, one event indicator ----------------------------------
 * The law's state changes only at events (see the top of the file for the indicator); the
 * jump is taken in fmi3UpdateDiscreteStates, which commits the input (cf_law_step); in
 * Continuous-Time Mode the outputs are the response to the input. */
static fmi3Status me_only(Instance *c, const char *call, int event_mode)
{
    if (!c->me || c->phase != PHASE_STEP || (event_mode >= 0 && c->event_mode != event_mode)) {
        snprintf(c->log, sizeof c->log, "%s refused: %s", call,
                 !c->me ? "the instance is Co-Simulation"
                 : c->phase != PHASE_STEP ? "the instance is not initialized (or terminated)"
                 : event_mode ? "only in Event Mode" : "only in Continuous-Time Mode");
        return refuse(c, fmi3Error, c->log);
    }
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    Instance *c = (Instance *)instance;
    fmi3Status s;
    if (c == NULL)
        return fmi3Error;
    if ((s = me_only(c, "fmi3EnterEventMode", -1)) != fmi3OK)
        return s;
    c->event_mode = 1;
    return fmi3OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    Instance *c = (Instance *)instance;
    int events[CF_MAX_STEP_EVENTS], n_events, status;
    double x;
    fmi3Status s;
    char why[LOG_SIZE - 96];
    if (c == NULL)
        return fmi3Error;
    if (discreteStatesNeedUpdate == NULL || terminateSimulation == NULL
        || nominalsOfContinuousStatesChanged == NULL || valuesOfContinuousStatesChanged == NULL
        || nextEventTimeDefined == NULL || nextEventTime == NULL)
        return null_argument(c, "fmi3UpdateDiscreteStates");
    if ((s = me_only(c, "fmi3UpdateDiscreteStates", 1)) != fmi3OK)
        return s;
    x = c->real[VR_DELTA + c->mode];
    status = cf_law_step(&c->law, x, &c->committed, events, &n_events, c->msg, sizeof c->msg);
    if (status != CF_OK) {
        snprintf(why, sizeof why, "fmi3UpdateDiscreteStates refused: input %s: %s; state "
                 "unchanged (fmi3Discard)", INPUT_NAME[c->mode], c->msg);
        log_text(c, fmi3Error, "logStatusError", why);
        return fmi3Discard;
    }
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    c->has_committed = 1;
    c->resp = c->committed;
    c->resp_x = x;
    c->resp_ok = c->resp_valid = 1;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    Instance *c = (Instance *)instance;
    fmi3Status s;
    if (c == NULL)
        return fmi3Error;
    if ((s = me_only(c, "fmi3EnterContinuousTimeMode", 1)) != fmi3OK)
        return s;
    c->event_mode = 0;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation)
{
    Instance *c = (Instance *)instance;
    fmi3Status s;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (c == NULL)
        return fmi3Error;
    if (enterEventMode == NULL || terminateSimulation == NULL)
        return null_argument(c, "fmi3CompletedIntegratorStep");
    if ((s = me_only(c, "fmi3CompletedIntegratorStep", 0)) != fmi3OK)
        return s;
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    Instance *c = (Instance *)instance;
    if (c == NULL)
        return fmi3Error;
    if (!c->me)
        return refuse(c, fmi3Error, "fmi3SetTime refused: the instance is Co-Simulation");
    c->time = time;   /* the quasi-static law does not depend on time */
    return fmi3OK;
}

static fmi3Status no_states(Instance *c, const char *call, size_t nx)
{
    if (c == NULL)
        return fmi3Error;
    if (!c->me) {
        snprintf(c->log, sizeof c->log, "%s refused: the instance is Co-Simulation", call);
        return refuse(c, fmi3Error, c->log);
    }
    if (nx != 0) {
        snprintf(c->log, sizeof c->log, "%s: the model has no continuous states (got nx = %lu)",
                 call, (unsigned long)nx);
        return refuse(c, fmi3Error, c->log);
    }
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t nx)
{
    (void)x;
    return no_states((Instance *)instance, "fmi3SetContinuousStates", nx);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 dx[], size_t nx)
{
    (void)dx;
    return no_states((Instance *)instance, "fmi3GetContinuousStateDerivatives", nx);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t nx)
{
    (void)x;
    return no_states((Instance *)instance, "fmi3GetContinuousStates", nx);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nx)
{
    (void)nominals;
    return no_states((Instance *)instance, "fmi3GetNominalsOfContinuousStates", nx);
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n)
{
    Instance *c = (Instance *)instance;
    fmi3Status s = no_states(c, "fmi3GetNumberOfContinuousStates", 0);
    if (s != fmi3OK)
        return s;
    if (n == NULL)
        return null_argument(c, "fmi3GetNumberOfContinuousStates");
    *n = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n)
{
    Instance *c = (Instance *)instance;
    fmi3Status s = no_states(c, "fmi3GetNumberOfEventIndicators", 0);
    if (s != fmi3OK)
        return s;
    if (n == NULL)
        return null_argument(c, "fmi3GetNumberOfEventIndicators");
    *n = 1;
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 z[], size_t ni)
{
    Instance *c = (Instance *)instance;
    if (c == NULL)
        return fmi3Error;
    if (!c->me)
        return refuse(c, fmi3Error, "fmi3GetEventIndicators refused: the instance is "
                      "Co-Simulation");
    if (ni != 1 || z == NULL) {
        snprintf(c->log, sizeof c->log, "fmi3GetEventIndicators: the model has one event "
                 "indicator (got nEventIndicators = %lu%s)", (unsigned long)ni,
                 z == NULL ? ", NULL array" : "");
        return refuse(c, fmi3Error, c->log);
    }
    return indicator(c, &z[0]);
}

/* --- FMU state: an in-memory copy (serialization is not provided yet) ------------------------------- */
static int is_state(const State *s)
{
    return memcmp(s->magic, STATE_MAGIC, sizeof STATE_MAGIC) == 0;
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state)
{
    Instance *c = (Instance *)instance;
    State *s;
    char *control = NULL;
    if (c == NULL)
        return fmi3Error;
    if (state == NULL)
        return null_argument(c, "fmi3GetFMUState");
    if (c->control) {     /* first the one allocation that can fail for an old state */
        size_t n = strlen(c->control) + 1;
        control = (char *)malloc(n);
        if (control == NULL)
            return refuse(c, fmi3Error, "fmi3GetFMUState: out of memory");
        memcpy(control, c->control, n);
    }
    s = (State *)*state;
    if (s == NULL) {
        s = (State *)calloc(1, sizeof(State));
        if (s != NULL) {
            s->tab = (cf_BranchTable *)malloc(cf_branch_table_size());
            if (s->tab == NULL) {
                free(s);
                s = NULL;
            }
        }
        if (s == NULL) {
            free(control);
            return refuse(c, fmi3Error, "fmi3GetFMUState: out of memory");
        }
    } else if (!is_state(s)) {
        free(control);
        return refuse(c, fmi3Error, "fmi3GetFMUState: the state passed to overwrite is not "
                      "one of this FMU's");
    } else {
        free(s->inst.control);
    }
    memcpy(s->magic, STATE_MAGIC, sizeof STATE_MAGIC);
    s->inst = *c;
    s->inst.control = control;
    memcpy(s->tab, c->tab, cf_branch_table_size());
    *state = (fmi3FMUState)s;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state)
{
    Instance *c = (Instance *)instance;
    const State *s = (const State *)state;
    char *control = NULL;
    Instance keep;
    if (c == NULL)
        return fmi3Error;
    if (s == NULL || !is_state(s))
        return refuse(c, fmi3Error, "fmi3SetFMUState: not an FMU state of this model; the "
                      "instance is unchanged");
    if (s->inst.control) {
        size_t n = strlen(s->inst.control) + 1;
        control = (char *)malloc(n);
        if (control == NULL)
            return refuse(c, fmi3Error, "fmi3SetFMUState: out of memory; the instance is "
                          "unchanged");
        memcpy(control, s->inst.control, n);
    }
    keep = *c;
    free(c->control);
    *c = s->inst;
    /* the instance keeps its own identity: logger, name, table storage, logging, interface */
    c->env = keep.env;
    c->logger = keep.logger;
    c->name = keep.name;
    c->logging = keep.logging;
    c->me = keep.me;
    if (c->me != s->inst.me)    /* a CS state in an ME instance (or the reverse) */
        c->event_mode = c->me;
    c->tab = keep.tab;
    c->control = control;
    memcpy(c->tab, s->tab, cf_branch_table_size());
    c->law.tab = c->tab;
    /* a restored state sets the clock free, as the pythonfmu FMU does */
    c->t_end = -INF_D;
    c->h_last = 0.0;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state)
{
    Instance *c = (Instance *)instance;
    State *s;
    if (c == NULL)
        return fmi3Error;
    if (state == NULL)
        return null_argument(c, "fmi3FreeFMUState");
    s = (State *)*state;
    if (s == NULL)
        return fmi3OK;
    if (!is_state(s))
        return refuse(c, fmi3Error, "fmi3FreeFMUState: not an FMU state of this model");
    free(s->inst.control);
    free(s->tab);
    s->magic[0] = '\0';
    free(s);
    *state = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState state, size_t *size)
{
    (void)state; (void)size;
    return not_provided(c, "fmi3SerializedFMUStateSize: serialization is not provided "
                        "(canSerializeFMUState = false)");
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState state, fmi3Byte bytes[],
                                 size_t size)
{
    (void)state; (void)bytes; (void)size;
    return not_provided(c, "fmi3SerializeFMUState: serialization is not provided "
                        "(canSerializeFMUState = false)");
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte bytes[], size_t size,
                                   fmi3FMUState *state)
{
    (void)bytes; (void)size; (void)state;
    return not_provided(c, "fmi3DeserializeFMUState: serialization is not provided "
                        "(canSerializeFMUState = false)");
}
