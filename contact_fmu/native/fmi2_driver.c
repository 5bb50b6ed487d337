/* fmi2_driver.c -- a test program that drives the FMI layer (fmi2.c, linked in) the way a
 * host does, for the sanitizer build of tests/test_native_fmu.py.  Not part of the FMU.
 *
 * stdin: one line "R mu nu sigma W k_support jkr_fast_path control", then one input x per
 * line (C99 strtod syntax: hex floats, nan, inf).  For every x it runs a Co-Simulation
 * instance (setReal, getReal = the response, doStep, getReal) and a Model Exchange instance
 * (setReal, getEventIndicators, getReal = the response without an event, newDiscreteStates,
 * getReal) and prints one line:
 *   z F a depth k_contact W_ext E_released (CS, before) cs_status me_status ... (CS, after)
 *   in_contact events ... (ME, after) ... in_contact events (ME, before the event)
 * reals as %a.  Exit status 0, or 3 if an instance cannot be made or initialized.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list ap;
    (void)env;
    (void)name;
    (void)status;
    (void)category;
    va_start(ap, message);
    vfprintf(stderr, message, ap);   /* the FMU's messages: "%s" and the text */
    va_end(ap);
    fputc('\n', stderr);
}

static const fmi2ValueReference OUT[6] = {11, 12, 13, 16, 17, 18};

static fmi2Component start(fmi2Type type, const double p[6], int jkr, const char *control)
{
    static const fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    static const fmi2ValueReference pvr[6] = {0, 1, 2, 3, 4, 6};
    const fmi2ValueReference bvr = 7, svr = 5;
    fmi2Boolean b = jkr ? fmi2True : fmi2False;
    fmi2Component c = fmi2Instantiate("driver", type, CF_GUID, "", &cb, fmi2False, fmi2False);
    if (c == NULL)
        return NULL;
    if (fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK
        || fmi2EnterInitializationMode(c) != fmi2OK || fmi2SetReal(c, pvr, 6, p) != fmi2OK
        || fmi2SetBoolean(c, &bvr, 1, &b) != fmi2OK
        || fmi2SetString(c, &svr, 1, &control) != fmi2OK
        || fmi2ExitInitializationMode(c) != fmi2OK) {
        fmi2FreeInstance(c);
        return NULL;
    }
    return c;
}

static void print_reals(fmi2Component c)
{
    double v[6];
    int i;
    fmi2GetReal(c, OUT, 6, v);
    for (i = 0; i < 6; i++)
        printf(" %a", v[i]);
}

static void print_discrete(fmi2Component c)
{
    const fmi2ValueReference in_contact = 14, events = 15;
    fmi2Boolean b = 0;
    fmi2Integer n = 0;
    fmi2GetBoolean(c, &in_contact, 1, &b);
    fmi2GetInteger(c, &events, 1, &n);
    printf(" %d %d", b ? 1 : 0, (int)n);
}

/* the ME instance's outputs as print_reals and print_discrete write them, into buf */
static void me_outputs(fmi2Component c, char *buf, size_t n)
{
    const fmi2ValueReference in_contact = 14, events = 15;
    double v[6];
    fmi2Boolean b = 0;
    fmi2Integer k = 0;
    fmi2GetReal(c, OUT, 6, v);
    fmi2GetBoolean(c, &in_contact, 1, &b);
    fmi2GetInteger(c, &events, 1, &k);
    snprintf(buf, n, " %a %a %a %a %a %a %d %d", v[0], v[1], v[2], v[3], v[4], v[5],
             b ? 1 : 0, (int)k);
}

int main(void)
{
    double p[6], t = 0.0, z[2];   /* the contact and the small-strain indicator */
    int jkr, mode;
    char control[64], line[256], before[512];
    fmi2Component cs, me;
    fmi2ValueReference in;
    fmi2EventInfo info;
    if (fgets(line, sizeof line, stdin) == NULL
        || sscanf(line, "%lf %lf %lf %lf %lf %lf %d %63s", &p[0], &p[1], &p[2], &p[3], &p[4],
                  &p[5], &jkr, control) != 8)
        return 2;
    mode = strcmp(control, "load") == 0 ? 1 : strcmp(control, "compliant") == 0 ? 2 : 0;
    in = (fmi2ValueReference)(8 + mode);
    cs = start(fmi2CoSimulation, p, jkr, control);
    me = start(fmi2ModelExchange, p, jkr, control);
    if (cs == NULL || me == NULL)
        return 3;
    while (fgets(line, sizeof line, stdin) != NULL) {
        double x = strtod(line, NULL);
        fmi2Status s, sm;
        fmi2SetReal(cs, &in, 1, &x);
        fmi2SetReal(me, &in, 1, &x);
        fmi2GetEventIndicators(me, z, 2);
        printf("%a", z[0]);
        me_outputs(me, before, sizeof before);   /* in Event Mode, before the event */
        print_reals(cs);
        s = fmi2DoStep(cs, t, 1e-3, fmi2True);
        if (s == fmi2OK)
            t += 1e-3;
        sm = fmi2NewDiscreteStates(me, &info);
        printf(" %d %d", (int)s, (int)sm);
        print_reals(cs);
        print_discrete(cs);
        print_reals(me);
        print_discrete(me);
        fputs(before, stdout);
        putchar('\n');
    }
    fmi2Terminate(cs);
    fmi2FreeInstance(cs);
    fmi2FreeInstance(me);
    return 0;
}
