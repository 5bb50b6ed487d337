/* fmi3_driver.c -- a test program that drives the FMI 3.0 layer (fmi3.c, linked in) the way
 * a host does, for the sanitizer run and the step timing of tests/test_native_fmi3.py.  Not
 * part of the FMU.
 *
 * fmi3_driver            stdin: one line "R mu nu sigma W k_support jkr_fast_path control",
 *                        then one input x per line (strtod syntax: hex floats, nan, inf).  For
 *                        every x it runs a Co-Simulation instance (fmi3SetFloat64, the
 *                        response, fmi3DoStep) and a Model Exchange instance
 *                        (fmi3GetEventIndicators, fmi3UpdateDiscreteStates) and prints
 *                        fmi2_driver.c's line: z, the response (6 reals), the CS and ME
 *                        statuses, the CS outputs after the step (6 reals, in_contact,
 *                        events), the ME outputs after the update (the same); reals as %a.
 * fmi3_driver time N start turn end
 *                        the step cost, FMI 3.0 against FMI 2.0 (fmi2.c, linked in too), in
 *                        the same process: N approach-retract cycles in displacement control
 *                        at the start values (delta start -> turn -> end in 20 + 20 steps, as
 *                        tests/c_host/fmu_host.c), each step set delta + doStep + get F,
 *                        E_released + get events, timed with CLOCK_MONOTONIC; the two
 *                        interfaces alternate cycle by cycle.  Prints "fmi3_step_ns MEDIAN",
 *                        "fmi2_step_ns MEDIAN", then "events E3 E2" (the events counted).
 * Exit status 0, 2 usage, 3 if an instance cannot be made or initialized, 5 a step failed.
 */
#define _POSIX_C_SOURCE 199309L   /* clock_gettime */

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"
#include "fmi3Functions.h"

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                    fmi3String message)
{
    (void)env;
    (void)status;
    fprintf(stderr, "[%s] %s\n", category, message);
}

static const fmi3ValueReference OUT[6] = {11, 12, 13, 16, 17, 18};

static fmi3Instance start(int me, const double p[6], int jkr, const char *control)
{
    static const fmi3ValueReference pvr[6] = {0, 1, 2, 3, 4, 6};
    const fmi3ValueReference bvr = 7, svr = 5;
    fmi3Boolean b = jkr ? fmi3True : fmi3False;
    fmi3Instance c = me ? fmi3InstantiateModelExchange("driver", CF_GUID, "", fmi3False,
                                                        fmi3False, NULL, logger3)
                        : fmi3InstantiateCoSimulation("driver", CF_GUID, "", fmi3False,
                                                       fmi3False, fmi3False, fmi3False, NULL,
                                                       0, NULL, logger3, NULL);
    if (c == NULL)
        return NULL;
    if (fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0) != fmi3OK
        || fmi3SetFloat64(c, pvr, 6, p, 6) != fmi3OK || fmi3SetBoolean(c, &bvr, 1, &b, 1)
        || fmi3SetString(c, &svr, 1, &control, 1) != fmi3OK
        || fmi3ExitInitializationMode(c) != fmi3OK) {
        fmi3FreeInstance(c);
        return NULL;
    }
    return c;
}

static void print_reals(fmi3Instance c)
{
    double v[6];
    int i;
    fmi3GetFloat64(c, OUT, 6, v, 6);
    for (i = 0; i < 6; i++)
        printf(" %a", v[i]);
}

static void print_discrete(fmi3Instance c)
{
    const fmi3ValueReference in_contact = 14, events = 15;
    fmi3Boolean b = 0;
    fmi3Int32 n = 0;
    fmi3GetBoolean(c, &in_contact, 1, &b, 1);
    fmi3GetInt32(c, &events, 1, &n, 1);
    printf(" %d %d", b ? 1 : 0, (int)n);
}

static int walk(void)
{
    double p[6], t = 0.0, z[2];   /* the contact and the small-strain indicator */
    int jkr, mode;
    char control[64], line[256];
    fmi3Instance cs, me;
    fmi3ValueReference in;
    fmi3Boolean need, term, nom, val, next, ev, early;
    double next_t, last_t;
    if (fgets(line, sizeof line, stdin) == NULL
        || sscanf(line, "%lf %lf %lf %lf %lf %lf %d %63s", &p[0], &p[1], &p[2], &p[3], &p[4],
                  &p[5], &jkr, control) != 8)
        return 2;
    mode = strcmp(control, "load") == 0 ? 1 : strcmp(control, "compliant") == 0 ? 2 : 0;
    in = (fmi3ValueReference)(8 + mode);
    cs = start(0, p, jkr, control);
    me = start(1, p, jkr, control);
    if (cs == NULL || me == NULL)
        return 3;
    while (fgets(line, sizeof line, stdin) != NULL) {
        double x = strtod(line, NULL);
        fmi3Status s, sm;
        fmi3SetFloat64(cs, &in, 1, &x, 1);
        fmi3SetFloat64(me, &in, 1, &x, 1);
        fmi3GetEventIndicators(me, z, 2);
        printf("%a", z[0]);
        print_reals(cs);
        s = fmi3DoStep(cs, t, 1e-3, fmi3True, &ev, &term, &early, &last_t);
        if (s == fmi3OK)
            t += 1e-3;
        sm = fmi3UpdateDiscreteStates(me, &need, &term, &nom, &val, &next, &next_t);
        printf(" %d %d", (int)s, (int)sm);
        print_reals(cs);
        print_discrete(cs);
        print_reals(me);
        print_discrete(me);
        putchar('\n');
    }
    fmi3Terminate(cs);
    fmi3FreeInstance(cs);
    fmi3FreeInstance(me);
    return 0;
}

/* --- timing ------------------------------------------------------------------------------------ */
static long long now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static int compare_ll(const void *a, const void *b)
{
    const long long x = *(const long long *)a, y = *(const long long *)b;
    return (x > y) - (x < y);
}

static double median(long long *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, compare_ll);
    return n % 2 ? (double)v[n / 2] : 0.5 * ((double)v[n / 2 - 1] + (double)v[n / 2]);
}

#define LEG 20

/* fmu_host.c's delta_at: step i of one cycle start -> turn -> end */
static double delta_at(int i, double a, double b, double c)
{
    return i <= LEG ? a + (b - a) * i / LEG : b + (c - b) * (i - LEG) / LEG;
}

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                 fmi2String category, fmi2String message, ...)
{
    (void)env; (void)name; (void)status; (void)category; (void)message;
}

static int timing(int cycles, double a, double b, double e)
{
    static const fmi2CallbackFunctions cb2 = {logger2, calloc, free, NULL, NULL};
    const int per = 2 * LEG + 1, total = cycles * per;
    const fmi3ValueReference in = 8, out[2] = {11, 18}, ev_vr = 15;
    long long *d3 = malloc((size_t)total * sizeof *d3), *d2 = malloc((size_t)total * sizeof *d2);
    double p[6] = {1e-4, 1e3, 0.5, 0.02, 1e-4, 0.1}, v[2], t3 = 0.0, t2 = 0.0;
    fmi3Instance c3 = start(0, p, 1, "displacement");
    fmi2Component c2 = fmi2Instantiate("timing", fmi2CoSimulation, CF_GUID, "", &cb2,
                                       fmi2False, fmi2False);
    fmi3Boolean ev, term, early;
    fmi3Int32 n3 = 0;
    fmi2Integer n2 = 0;
    double last;
    int k, i, m3 = 0, m2 = 0, status = 0;
    if (d3 == NULL || d2 == NULL)
        return 2;
    if (c3 == NULL || c2 == NULL || fmi2SetupExperiment(c2, fmi2False, 0, 0, fmi2False, 0)
        || fmi2EnterInitializationMode(c2) || fmi2ExitInitializationMode(c2))
        return 3;
    for (k = 0; k < cycles && status == 0; k++) {
        for (i = 0; i < per; i++) {
            const double x = delta_at(i, a, b, e);
            const long long s = now_ns();
            if (fmi3SetFloat64(c3, &in, 1, &x, 1)
                || fmi3DoStep(c3, t3, 1e-3, fmi3True, &ev, &term, &early, &last)
                || fmi3GetFloat64(c3, out, 2, v, 2) || fmi3GetInt32(c3, &ev_vr, 1, &n3, 1))
                status = 5;
            d3[m3++] = now_ns() - s;
            t3 += 1e-3;
        }
        for (i = 0; i < per; i++) {
            const double x = delta_at(i, a, b, e);
            const long long s = now_ns();
            if (fmi2SetReal(c2, &in, 1, &x) || fmi2DoStep(c2, t2, 1e-3, fmi2True)
                || fmi2GetReal(c2, out, 2, v) || fmi2GetInteger(c2, &ev_vr, 1, &n2))
                status = 5;
            d2[m2++] = now_ns() - s;
            t2 += 1e-3;
        }
    }
    if (status == 0) {
        printf("fmi3_step_ns %.17g\n", median(d3, m3));
        printf("fmi2_step_ns %.17g\n", median(d2, m2));
        printf("events %d %d\n", (int)n3, (int)n2);
    }
    fmi3FreeInstance(c3);
    fmi2FreeInstance(c2);
    free(d3);
    free(d2);
    return status;
}

int main(int argc, char **argv)
{
    if (argc == 1)
        return walk();
    if (argc == 6 && strcmp(argv[1], "time") == 0)
        return timing(atoi(argv[2]), strtod(argv[3], NULL), strtod(argv[4], NULL),
                      strtod(argv[5], NULL));
    fprintf(stderr, "usage: fmi3_driver < walk | fmi3_driver time N start turn end\n");
    return 2;
}
