/* fmu_walk.c -- runs input walks through an FMI 2.0 binary of the native contact FMU, in a
 * Co-Simulation and a Model Exchange instance side by side, and prints every output as the
 * bits of its double, so that runs on different platforms (the Windows build under Wine,
 * the aarch64 build under qemu) can be compared byte for byte.  C99; dynlib.h loads the
 * binary (dlopen, or LoadLibrary on Windows).  Used by tests/test_native_platforms.py.
 *
 * Usage:  fmu_walk LIBRARY GUID VRS < walks
 *   LIBRARY  the FMU's binary (binaries/<platform>/<modelIdentifier>.<suffix>)
 *   GUID     the model description's guid
 *   VRS      19 comma-separated value references (from modelDescription.xml), in the order
 *            R,mu,nu,sigma,W,k_support,jkr_fast_path,control,delta,F_applied,z,
 *            F,a,depth,k_contact,W_ext,E_released,in_contact,events
 *
 * stdin, one command a line; every real is written as the 16 hex digits of its IEEE-754
 * bits (no strtod or printf of floats, whose hex support differs between C runtimes):
 *   P R mu nu sigma W k_support jkr control   new instances with these parameters
 *                                             (jkr 0/1, control displacement|load|compliant)
 *   X x                                       one input: the mode's input set to x
 * stdout, one line per command:
 *   P <exitInitializationMode status of CS> <of ME>
 *   X <ME event indicator> <CS response before doStep: F a depth k_contact W_ext
 *     E_released> <doStep status> <newDiscreteStates status> <CS after doStep: the six
 *     reals, in_contact, events> <ME after newDiscreteStates: the same>
 * FMU messages go to stderr.  Exit status 0; 2 usage; 3 the library or a function is missing;
 * 4 fmi2Instantiate failed.
 */
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dynlib.h"
#include "hexbits.h"     /* put_bits: doubles as their bits in hex */
#include "walk_input.h" /* the VRS order, parse_vrs, parse_parameters, input_index */

/* ---- the FMI 2.0 declarations used here (FMI 2.0 standard, section 2.1) ---------------- */
#include "fmi2_decls.h" /* the types, statuses and callback functions */
typedef struct {
    fmi2Boolean newDiscreteStatesNeeded, terminateSimulation, nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged, nextEventTimeDefined;
    fmi2Real nextEventTime;
} fmi2EventInfo;

typedef struct {
    fmi2Component (*instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                 const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
    void (*freeInstance)(fmi2Component);
    fmi2Status (*setupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                                  fmi2Real);
    fmi2Status (*enterInitializationMode)(fmi2Component);
    fmi2Status (*exitInitializationMode)(fmi2Component);
    fmi2Status (*setReal)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]);
    fmi2Status (*setBoolean)(fmi2Component, const fmi2ValueReference[], size_t,
                             const fmi2Boolean[]);
    fmi2Status (*setString)(fmi2Component, const fmi2ValueReference[], size_t,
                            const fmi2String[]);
    fmi2Status (*getReal)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
    fmi2Status (*getBoolean)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Boolean[]);
    fmi2Status (*getInteger)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[]);
    fmi2Status (*doStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
    fmi2Status (*getEventIndicators)(fmi2Component, fmi2Real[], size_t);
    fmi2Status (*newDiscreteStates)(fmi2Component, fmi2EventInfo *);
} Api;

/* The FMU logs as logger(env, name, status, category, "%s", text). */
static void log_message(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                        fmi2String category, fmi2String message, ...)
{
    va_list ap;
    (void)env;
    fprintf(stderr, "[%d] %s %s: ", (int)status, name ? name : "", category ? category : "");
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
}

/* ---- the FMU ----------------------------------------------------------------------------- */
static int load(DynLib lib, Api *api)
{
    char why[256];
#define LOAD(field, symbol)                                                            \
    do {                                                                               \
        void *sym = dyn_sym(lib, symbol);                                              \
        if (!sym) {                                                                    \
            fprintf(stderr, "fmu_walk: %s: %s\n", symbol, dyn_error(why, sizeof why)); \
            return 0;                                                                  \
        }                                                                              \
        memcpy(&api->field, &sym, sizeof api->field);                                  \
    } while (0)
    LOAD(instantiate, "fmi2Instantiate");
    LOAD(freeInstance, "fmi2FreeInstance");
    LOAD(setupExperiment, "fmi2SetupExperiment");
    LOAD(enterInitializationMode, "fmi2EnterInitializationMode");
    LOAD(exitInitializationMode, "fmi2ExitInitializationMode");
    LOAD(setReal, "fmi2SetReal");
    LOAD(setBoolean, "fmi2SetBoolean");
    LOAD(setString, "fmi2SetString");
    LOAD(getReal, "fmi2GetReal");
    LOAD(getBoolean, "fmi2GetBoolean");
    LOAD(getInteger, "fmi2GetInteger");
    LOAD(doStep, "fmi2DoStep");
    LOAD(getEventIndicators, "fmi2GetEventIndicators");
    LOAD(newDiscreteStates, "fmi2NewDiscreteStates");
#undef LOAD
    return 1;
}

/* setup, initialization with the parameters; the status of exitInitializationMode */
static int start(const Api *api, fmi2Component c, const fmi2ValueReference *vr,
                 const Parameters *p)
{
    const fmi2Boolean jkr = p->jkr ? 1 : 0;
    const fmi2String control = p->control;
    api->setupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
    api->enterInitializationMode(c);
    api->setReal(c, vr + R_R, 6, p->p);    /* R mu nu sigma W k_support: consecutive */
    api->setBoolean(c, vr + R_JKR, 1, &jkr);
    api->setString(c, vr + R_CONTROL, 1, &control);
    return (int)api->exitInitializationMode(c);
}

static void put_outputs(const Api *api, fmi2Component c, const fmi2ValueReference *vr,
                        int discrete)
{
    double v[6] = {0, 0, 0, 0, 0, 0};
    fmi2Boolean in_contact = 0;
    fmi2Integer events = 0;
    int i;
    api->getReal(c, vr + R_F, 6, v);
    for (i = 0; i < 6; i++) put_bits(v[i]);
    if (!discrete) return;
    api->getBoolean(c, vr + R_F + 6, 1, &in_contact);
    api->getInteger(c, vr + R_F + 7, 1, &events);
    printf(" %d %d", in_contact ? 1 : 0, (int)events);
}

int main(int argc, char **argv)
{
    static const fmi2CallbackFunctions callbacks = {log_message, calloc, free, NULL, NULL};
    fmi2ValueReference vr[N_VRS];
    unsigned long vrs[N_VRS];
    char line[512], why[512];
    fmi2Component cs = NULL, me = NULL;
    fmi2ValueReference input = 0;
    double t = 0.0;
    Api api;
    DynLib lib;
    int i, ready = 0;

    if (argc != 4) {
        fprintf(stderr, "usage: fmu_walk LIBRARY GUID VRS < walks\n");
        return 2;
    }
    if (!parse_vrs(argv[3], vrs)) {
        fprintf(stderr, "fmu_walk: VRS must be %d comma-separated numbers\n", N_VRS);
        return 2;
    }
    for (i = 0; i < N_VRS; i++) vr[i] = (fmi2ValueReference)vrs[i];
    if (!(lib = dyn_open(argv[1]))) {
        fprintf(stderr, "fmu_walk: %s: %s\n", argv[1], dyn_error(why, sizeof why));
        return 3;
    }
    if (!load(lib, &api)) return 3;

    while (fgets(line, sizeof line, stdin)) {
        if (line[0] == 'P') {
            Parameters p;
            if (!parse_parameters(line, &p)) {
                fprintf(stderr, "fmu_walk: bad parameter line: %s", line);
                return 2;
            }
            if (cs) api.freeInstance(cs);
            if (me) api.freeInstance(me);
            cs = api.instantiate("walk_cs", fmi2CoSimulation, argv[2], "", &callbacks, 0, 0);
            me = api.instantiate("walk_me", fmi2ModelExchange, argv[2], "", &callbacks, 0, 0);
            if (!cs || !me) {
                fprintf(stderr, "fmu_walk: fmi2Instantiate failed\n");
                return 4;
            }
            input = vr[input_index(p.control)];
            {
                const int scs = start(&api, cs, vr, &p), sme = start(&api, me, vr, &p);
                printf("P %d %d\n", scs, sme);
                ready = scs == fmi2OK && sme == fmi2OK;
            }
            t = 0.0;
        } else if (line[0] == 'X') {
            double x, z = 0.0;
            fmi2EventInfo info;
            int step, event;
            if (!ready || !read_bits(line + 2, &x)) {
                fprintf(stderr, "fmu_walk: an input before good parameters, or bad: %s", line);
                return 2;
            }
            api.setReal(cs, &input, 1, &x);
            api.setReal(me, &input, 1, &x);
            api.getEventIndicators(me, &z, 1);
            fputs("X", stdout);
            put_bits(z);
            put_outputs(&api, cs, vr, 0);       /* the response to x (direct feedthrough) */
            step = (int)api.doStep(cs, t, 1e-3, 1);
            if (step == fmi2OK) t += 1e-3;
            event = (int)api.newDiscreteStates(me, &info);
            printf(" %d %d", step, event);
            put_outputs(&api, cs, vr, 1);
            put_outputs(&api, me, vr, 1);
            putchar('\n');
        }
    }
    if (cs) api.freeInstance(cs);
    if (me) api.freeInstance(me);
    fflush(stdout);
    dyn_close(lib);
    return 0;
}
