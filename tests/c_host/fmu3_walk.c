/* fmu3_walk.c -- fmu_walk.c for FMI 3.0: runs input walks through an FMI 3.0 binary of the
 * native contact FMU, in a Co-Simulation and a Model Exchange instance side by side, and
 * prints every output as the bits of its double, so that runs on different platforms (the
 * Windows build under Wine, the aarch64 build under qemu) can be compared byte for byte.
 * C99; dynlib.h loads the binary (dlopen, or LoadLibrary on Windows); the FMI 3.0 types are
 * fmpy's fmi3FunctionTypes.h (compile with -I <fmpy>/c-code).  Used by
 * tests/test_native_platforms3.py.
 *
 * Usage:  fmu3_walk LIBRARY TOKEN VRS < walks
 *   LIBRARY  the FMU's binary (binaries/<arch>-<os>/<modelIdentifier>.<suffix>)
 *   TOKEN    the model description's instantiationToken
 *   VRS      19 comma-separated value references (from modelDescription.xml), in the order
 *            R,mu,nu,sigma,W,k_support,jkr_fast_path,control,delta,F_applied,z,
 *            F,a,depth,k_contact,W_ext,E_released,in_contact,events
 *
 * stdin and stdout as fmu_walk.c's (every real the 16 hex digits of its IEEE-754 bits):
 *   P R mu nu sigma W k_support jkr control   new instances with these parameters
 *   X x                                       one input: the mode's input set to x
 * stdout, one line per command:
 *   P <fmi3ExitInitializationMode status of CS> <of ME>
 *   X <ME event indicator> <CS response before fmi3DoStep: F a depth k_contact W_ext
 *     E_released> <fmi3DoStep status> <fmi3UpdateDiscreteStates status> <CS after the step:
 *     the six reals, in_contact, events> <ME after the update: the same>
 * The ME instance stays in Event Mode (where initialization leaves it): set the input, read
 * the indicator, update the discrete states -- the FMI 2.0 host's sequence.  FMI 3.0's
 * statuses are numbered as FMI 2.0's (OK 0, Discard 2, Error 3), so the lines compare with
 * fmu_walk.c's.  FMU messages go to stderr.  Exit status 0; 2 usage; 3 the library or a
 * function is missing; 4 an instantiation failed.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dynlib.h"
#include "hexbits.h"     /* put_bits: doubles as their bits in hex */
#include "walk_input.h" /* the VRS order, parse_vrs, parse_parameters, input_index */
#include "fmi3FunctionTypes.h"

typedef struct {
    fmi3InstantiateCoSimulationTYPE *instantiateCS;
    fmi3InstantiateModelExchangeTYPE *instantiateME;
    fmi3FreeInstanceTYPE *freeInstance;
    fmi3EnterInitializationModeTYPE *enterInitializationMode;
    fmi3ExitInitializationModeTYPE *exitInitializationMode;
    fmi3SetFloat64TYPE *setFloat64;
    fmi3SetBooleanTYPE *setBoolean;
    fmi3SetStringTYPE *setString;
    fmi3GetFloat64TYPE *getFloat64;
    fmi3GetBooleanTYPE *getBoolean;
    fmi3GetInt32TYPE *getInt32;
    fmi3DoStepTYPE *doStep;
    fmi3GetEventIndicatorsTYPE *getEventIndicators;
    fmi3UpdateDiscreteStatesTYPE *updateDiscreteStates;
} Api;

/* FMI 3.0's logMessage takes the message as plain text */
static void log_message(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                        fmi3String message)
{
    (void)env;
    fprintf(stderr, "[%d] %s: %s\n", (int)status, category ? category : "",
            message ? message : "");
}

/* ---- the FMU ----------------------------------------------------------------------------- */
static int load(DynLib lib, Api *api)
{
    char why[256];
#define LOAD(field, symbol)                                                             \
    do {                                                                                \
        void *sym = dyn_sym(lib, symbol);                                               \
        if (!sym) {                                                                     \
            fprintf(stderr, "fmu3_walk: %s: %s\n", symbol, dyn_error(why, sizeof why)); \
            return 0;                                                                   \
        }                                                                               \
        memcpy(&api->field, &sym, sizeof api->field);                                   \
    } while (0)
    LOAD(instantiateCS, "fmi3InstantiateCoSimulation");
    LOAD(instantiateME, "fmi3InstantiateModelExchange");
    LOAD(freeInstance, "fmi3FreeInstance");
    LOAD(enterInitializationMode, "fmi3EnterInitializationMode");
    LOAD(exitInitializationMode, "fmi3ExitInitializationMode");
    LOAD(setFloat64, "fmi3SetFloat64");
    LOAD(setBoolean, "fmi3SetBoolean");
    LOAD(setString, "fmi3SetString");
    LOAD(getFloat64, "fmi3GetFloat64");
    LOAD(getBoolean, "fmi3GetBoolean");
    LOAD(getInt32, "fmi3GetInt32");
    LOAD(doStep, "fmi3DoStep");
    LOAD(getEventIndicators, "fmi3GetEventIndicators");
    LOAD(updateDiscreteStates, "fmi3UpdateDiscreteStates");
#undef LOAD
    return 1;
}

/* initialization with the parameters; the status of fmi3ExitInitializationMode */
static int start(const Api *api, fmi3Instance c, const fmi3ValueReference *vr,
                 const Parameters *p)
{
    const fmi3Boolean jkr = p->jkr ? fmi3True : fmi3False;
    const fmi3String control = p->control;
    api->enterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0);
    api->setFloat64(c, vr + R_R, 6, p->p, 6);   /* R mu nu sigma W k_support: consecutive */
    api->setBoolean(c, vr + R_JKR, 1, &jkr, 1);
    api->setString(c, vr + R_CONTROL, 1, &control, 1);
    return (int)api->exitInitializationMode(c);
}

static void put_outputs(const Api *api, fmi3Instance c, const fmi3ValueReference *vr,
                        int discrete)
{
    double v[6] = {0, 0, 0, 0, 0, 0};
    fmi3Boolean in_contact = fmi3False;
    fmi3Int32 events = 0;
    int i;
    api->getFloat64(c, vr + R_F, 6, v, 6);
    for (i = 0; i < 6; i++) put_bits(v[i]);
    if (!discrete) return;
    api->getBoolean(c, vr + R_F + 6, 1, &in_contact, 1);
    api->getInt32(c, vr + R_F + 7, 1, &events, 1);
    printf(" %d %d", in_contact ? 1 : 0, (int)events);
}

int main(int argc, char **argv)
{
    fmi3ValueReference vr[N_VRS];
    unsigned long vrs[N_VRS];
    char line[512], why[512];
    fmi3Instance cs = NULL, me = NULL;
    fmi3ValueReference input = 0;
    double t = 0.0;
    Api api;
    DynLib lib;
    int i, ready = 0;

    if (argc != 4) {
        fprintf(stderr, "usage: fmu3_walk LIBRARY TOKEN VRS < walks\n");
        return 2;
    }
    if (!parse_vrs(argv[3], vrs)) {
        fprintf(stderr, "fmu3_walk: VRS must be %d comma-separated numbers\n", N_VRS);
        return 2;
    }
    for (i = 0; i < N_VRS; i++) vr[i] = (fmi3ValueReference)vrs[i];
    if (!(lib = dyn_open(argv[1]))) {
        fprintf(stderr, "fmu3_walk: %s: %s\n", argv[1], dyn_error(why, sizeof why));
        return 3;
    }
    if (!load(lib, &api)) return 3;

    while (fgets(line, sizeof line, stdin)) {
        if (line[0] == 'P') {
            Parameters p;
            if (!parse_parameters(line, &p)) {
                fprintf(stderr, "fmu3_walk: bad parameter line: %s", line);
                return 2;
            }
            if (cs) api.freeInstance(cs);
            if (me) api.freeInstance(me);
            cs = api.instantiateCS("walk_cs", argv[2], "", fmi3False, fmi3False, fmi3False,
                                   fmi3False, NULL, 0, NULL, log_message, NULL);
            me = api.instantiateME("walk_me", argv[2], "", fmi3False, fmi3False, NULL,
                                   log_message);
            if (!cs || !me) {
                fprintf(stderr, "fmu3_walk: an fmi3Instantiate function failed\n");
                return 4;
            }
            input = vr[input_index(p.control)];
            {
                const int scs = start(&api, cs, vr, &p), sme = start(&api, me, vr, &p);
                printf("P %d %d\n", scs, sme);
                ready = scs == fmi3OK && sme == fmi3OK;
            }
            t = 0.0;
        } else if (line[0] == 'X') {
            double x, z = 0.0, last = 0.0, next_time = 0.0;
            fmi3Boolean handle = fmi3False, stop = fmi3False, early = fmi3False;
            fmi3Boolean again = fmi3False, nominals = fmi3False, values = fmi3False,
                        timed = fmi3False;
            int step, event;
            if (!ready || !read_bits(line + 2, &x)) {
                fprintf(stderr, "fmu3_walk: an input before good parameters, or bad: %s",
                        line);
                return 2;
            }
            api.setFloat64(cs, &input, 1, &x, 1);
            api.setFloat64(me, &input, 1, &x, 1);
            api.getEventIndicators(me, &z, 1);
            fputs("X", stdout);
            put_bits(z);
            put_outputs(&api, cs, vr, 0);       /* the response to x (direct feedthrough) */
            step = (int)api.doStep(cs, t, 1e-3, fmi3True, &handle, &stop, &early, &last);
            if (step == fmi3OK) t += 1e-3;
            event = (int)api.updateDiscreteStates(me, &again, &stop, &nominals, &values,
                                                  &timed, &next_time);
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
