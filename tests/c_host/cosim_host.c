/* cosim_host.c -- runs the contact FMU through the libcosim C library (libcosimc), from C.
 *
 * Why it exists: issue 16 asks that the native FMU run in "a C program that runs the FMU
 * through the libcosim C library shipped in the libcosimpy wheel" with no Python in the
 * process.  This program links libcosimc.so directly (no dlopen of the FMU of its own: the
 * FMU is loaded by libcosim, as any OSP application would load it), sets the parameters as
 * initial values, drives the mode's input with libcosim's override manipulator, and reads
 * every output through a last-value observer after each step.
 *
 * Usage
 *   cosim_host FMU_PATH [name=value...] < inputs
 *
 *   FMU_PATH      the .fmu file (libcosim unpacks it itself)
 *   name=value    parameters, set with cosim_execution_set_*_initial_value:
 *                 R mu sigma W nu k_support (Real, strtod: decimal or C99 hex),
 *                 jkr_fast_path (0 or 1), control (displacement, load or compliant);
 *                 h=SECONDS, the communication step (default 1e-3, whole nanoseconds)
 *   inputs        one value of the mode's input a line (delta, F_applied or z by control)
 *
 *   Value references are looked up by name with cosim_slave_get_variables, so nothing in
 *   this file depends on the FMU's numbering.
 *
 * Output on stdout, one line per communication step:
 *   step X F a depth k_contact W_ext E_released omega events in_contact small_strain_ok
 * the reals in C99 hex (%a), so that they read back as the same doubles.  If libcosim
 * refuses a step (the FMU returned fmi2Discard or worse), one line
 *   refused X CODE MESSAGE
 * with cosim_last_error_code()/cosim_last_error_message(), and the run stops there.
 *
 * Exit status: 0 every input stepped; 2 usage; 3 a libcosim call other than the step failed;
 * 4 a step was refused.
 *
 * The few declarations of the libcosim C API (libcosimc's cosim.h, as documented there)
 * that this program uses are written out below; the wheel ships no header.
 */
#define _POSIX_C_SOURCE 200809L

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- the libcosim C API used here (libcosimc, include/cosim.h) -------------------------- */
typedef int64_t cosim_time_point;     /* nanoseconds */
typedef int64_t cosim_duration;       /* nanoseconds */
typedef uint32_t cosim_value_reference;
typedef int cosim_slave_index;
typedef struct cosim_execution_s cosim_execution;
typedef struct cosim_slave_s cosim_slave;
typedef struct cosim_observer_s cosim_observer;
typedef struct cosim_manipulator_s cosim_manipulator;

enum { COSIM_REAL = 0, COSIM_INTEGER = 1, COSIM_STRING = 2, COSIM_BOOLEAN = 3 };
enum { COSIM_LOG_ERROR = 4 };
#define COSIM_NAME_SIZE 1024

typedef struct {
    char name[COSIM_NAME_SIZE];
    cosim_value_reference reference;
    int type;          /* cosim_variable_type */
    int causality;     /* cosim_variable_causality */
    int variability;   /* cosim_variable_variability */
} cosim_variable_description;

int cosim_last_error_code(void);
const char *cosim_last_error_message(void);
void cosim_log_set_output_level(int level);
cosim_execution *cosim_execution_create(cosim_time_point start, cosim_duration step);
int cosim_execution_destroy(cosim_execution *e);
cosim_slave *cosim_local_slave_create(const char *fmu_path, const char *instance_name);
int cosim_local_slave_destroy(cosim_slave *s);
cosim_slave_index cosim_execution_add_slave(cosim_execution *e, cosim_slave *s);
int cosim_slave_get_num_variables(cosim_execution *e, cosim_slave_index s);
int cosim_slave_get_variables(cosim_execution *e, cosim_slave_index s,
                              cosim_variable_description v[], size_t n);
int cosim_execution_set_real_initial_value(cosim_execution *e, cosim_slave_index s,
                                           cosim_value_reference vr, double value);
int cosim_execution_set_boolean_initial_value(cosim_execution *e, cosim_slave_index s,
                                              cosim_value_reference vr, bool value);
int cosim_execution_set_string_initial_value(cosim_execution *e, cosim_slave_index s,
                                             cosim_value_reference vr, char *value);
cosim_observer *cosim_last_value_observer_create(void);
int cosim_execution_add_observer(cosim_execution *e, cosim_observer *o);
int cosim_observer_destroy(cosim_observer *o);
cosim_manipulator *cosim_override_manipulator_create(void);
int cosim_execution_add_manipulator(cosim_execution *e, cosim_manipulator *m);
int cosim_manipulator_destroy(cosim_manipulator *m);
int cosim_manipulator_slave_set_real(cosim_manipulator *m, cosim_slave_index s,
                                     const cosim_value_reference vr[], size_t n,
                                     const double values[]);
int cosim_observer_slave_get_real(cosim_observer *o, cosim_slave_index s,
                                  const cosim_value_reference vr[], size_t n, double values[]);
int cosim_observer_slave_get_integer(cosim_observer *o, cosim_slave_index s,
                                     const cosim_value_reference vr[], size_t n, int values[]);
int cosim_observer_slave_get_boolean(cosim_observer *o, cosim_slave_index s,
                                     const cosim_value_reference vr[], size_t n, bool values[]);
int cosim_execution_step(cosim_execution *e, size_t num_steps);

/* ---- the FMU's variables, by name --------------------------------------------------------- */
static const char *const REAL_PARAMS[] = {"R", "mu", "sigma", "W", "nu", "k_support"};
#define N_REAL_PARAMS (sizeof REAL_PARAMS / sizeof REAL_PARAMS[0])
static const char *const REAL_OUTS[] = {"F", "a", "depth", "k_contact", "W_ext", "E_released",
                                        "omega"};
#define N_REAL_OUTS (sizeof REAL_OUTS / sizeof REAL_OUTS[0])
static const char *const BOOL_OUTS[] = {"in_contact", "small_strain_ok"};
#define N_BOOL_OUTS (sizeof BOOL_OUTS / sizeof BOOL_OUTS[0])

typedef struct {
    cosim_variable_description *vars;
    int n;
} Variables;

/* The value reference of the variable NAME of type TYPE, or -1 (and a message) if the FMU
 * has none. */
static long find_ref(const Variables *v, const char *name, int type)
{
    for (int i = 0; i < v->n; ++i)
        if (v->vars[i].type == type && strcmp(v->vars[i].name, name) == 0)
            return (long)v->vars[i].reference;
    fprintf(stderr, "cosim_host: the FMU has no variable %s of type %d\n", name, type);
    return -1;
}

static int fail(const char *what)
{
    fprintf(stderr, "cosim_host: %s failed: code %d: %s\n", what, cosim_last_error_code(),
            cosim_last_error_message());
    return 3;
}

/* The input variable of a control mode (contact_fmu/fmu/slave.py's INPUTS). */
static const char *input_of(const char *control)
{
    if (strcmp(control, "displacement") == 0) return "delta";
    if (strcmp(control, "load") == 0) return "F_applied";
    if (strcmp(control, "compliant") == 0) return "z";
    return NULL;
}

static bool parse_real(const char *text, double *out)
{
    char *end;
    *out = strtod(text, &end);
    return end != text && *end == '\0';
}

/* Applies the name=value arguments as initial values.  Returns 0, or the exit status. */
static int set_parameters(cosim_execution *ex, cosim_slave_index s, const Variables *v,
                          int argc, char **argv, char *control, size_t control_size)
{
    for (int i = 2; i < argc; ++i) {
        char *eq = strchr(argv[i], '=');
        if (eq == NULL) {
            fprintf(stderr, "cosim_host: expected name=value, got %s\n", argv[i]);
            return 2;
        }
        *eq = '\0';
        const char *name = argv[i], *text = eq + 1;
        double x;
        if (strcmp(name, "h") == 0) continue;   /* read in main */
        if (strcmp(name, "control") == 0) {
            if (strlen(text) >= control_size || input_of(text) == NULL) {
                fprintf(stderr, "cosim_host: unknown control %s\n", text);
                return 2;
            }
            strcpy(control, text);
            long vr = find_ref(v, "control", COSIM_STRING);
            if (vr < 0) return 2;
            if (cosim_execution_set_string_initial_value(ex, s, (cosim_value_reference)vr,
                                                         control) != 0)
                return fail("cosim_execution_set_string_initial_value");
            continue;
        }
        if (strcmp(name, "jkr_fast_path") == 0) {
            long vr = find_ref(v, name, COSIM_BOOLEAN);
            if (vr < 0) return 2;
            if (cosim_execution_set_boolean_initial_value(ex, s, (cosim_value_reference)vr,
                                                          strcmp(text, "0") != 0) != 0)
                return fail("cosim_execution_set_boolean_initial_value");
            continue;
        }
        size_t k = 0;
        while (k < N_REAL_PARAMS && strcmp(REAL_PARAMS[k], name) != 0) ++k;
        if (k == N_REAL_PARAMS || !parse_real(text, &x)) {
            fprintf(stderr, "cosim_host: unknown parameter or bad value: %s=%s\n", name, text);
            return 2;
        }
        long vr = find_ref(v, name, COSIM_REAL);
        if (vr < 0) return 2;
        if (cosim_execution_set_real_initial_value(ex, s, (cosim_value_reference)vr, x) != 0)
            return fail("cosim_execution_set_real_initial_value");
    }
    return 0;
}

/* The refs of NAMES (type TYPE) into OUT.  Returns false if one is missing. */
static bool refs_of(const Variables *v, const char *const names[], size_t n, int type,
                    cosim_value_reference out[])
{
    for (size_t i = 0; i < n; ++i) {
        long vr = find_ref(v, names[i], type);
        if (vr < 0) return false;
        out[i] = (cosim_value_reference)vr;
    }
    return true;
}

/* Steps once per input line; prints a line per step.  Returns the exit status. */
static int run(cosim_execution *ex, cosim_slave_index s, const Variables *v,
               cosim_observer *obs, cosim_manipulator *man, const char *control)
{
    cosim_value_reference in_ref[1], real_ref[N_REAL_OUTS], bool_ref[N_BOOL_OUTS], ev_ref[1];
    static const char *const events[] = {"events"};
    const char *input[] = {input_of(control)};
    if (!refs_of(v, input, 1, COSIM_REAL, in_ref) ||
        !refs_of(v, REAL_OUTS, N_REAL_OUTS, COSIM_REAL, real_ref) ||
        !refs_of(v, BOOL_OUTS, N_BOOL_OUTS, COSIM_BOOLEAN, bool_ref) ||
        !refs_of(v, events, 1, COSIM_INTEGER, ev_ref))
        return 2;

    char line[256];
    while (fgets(line, sizeof line, stdin) != NULL) {
        line[strcspn(line, "\r\n")] = '\0';
        if (line[0] == '\0') continue;
        double x;
        if (!parse_real(line, &x)) {
            fprintf(stderr, "cosim_host: not a number: %s\n", line);
            return 2;
        }
        if (cosim_manipulator_slave_set_real(man, s, in_ref, 1, &x) != 0)
            return fail("cosim_manipulator_slave_set_real");
        if (cosim_execution_step(ex, 1) != 0) {
            printf("refused %a %d %s\n", x, cosim_last_error_code(), cosim_last_error_message());
            return 4;
        }
        double r[N_REAL_OUTS];
        bool b[N_BOOL_OUTS];
        int n_events;
        if (cosim_observer_slave_get_real(obs, s, real_ref, N_REAL_OUTS, r) != 0 ||
            cosim_observer_slave_get_boolean(obs, s, bool_ref, N_BOOL_OUTS, b) != 0 ||
            cosim_observer_slave_get_integer(obs, s, ev_ref, 1, &n_events) != 0)
            return fail("cosim_observer_slave_get_*");
        printf("step %a", x);
        for (size_t i = 0; i < N_REAL_OUTS; ++i) printf(" %a", r[i]);
        printf(" %d %d %d\n", n_events, (int)b[0], (int)b[1]);
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: cosim_host FMU_PATH [name=value...] < inputs\n");
        return 2;
    }
    cosim_log_set_output_level(COSIM_LOG_ERROR);

    cosim_duration step_ns = 1000000;  /* 1 ms, unless h= says otherwise */
    for (int i = 2; i < argc; ++i)     /* h= first: the execution is created with it */
        if (strncmp(argv[i], "h=", 2) == 0) {
            double h;
            if (!parse_real(argv[i] + 2, &h) || !(h >= 1e-9 && h <= 1e6)) {
                fprintf(stderr, "cosim_host: h must be a step in seconds, got %s\n", argv[i] + 2);
                return 2;
            }
            step_ns = (cosim_duration)(h * 1e9 + 0.5);
        }

    int status = 0;
    cosim_execution *ex = cosim_execution_create(0, step_ns);
    cosim_slave *slave = NULL;
    cosim_observer *obs = NULL;
    cosim_manipulator *man = NULL;
    Variables v = {NULL, 0};
    char control[16] = "displacement";
    cosim_slave_index s;
    int n;
    if (ex == NULL) return fail("cosim_execution_create");

    slave = cosim_local_slave_create(argv[1], "contact");
    if (slave == NULL) { status = fail("cosim_local_slave_create"); goto done; }
    s = cosim_execution_add_slave(ex, slave);
    if (s < 0) { status = fail("cosim_execution_add_slave"); goto done; }
    n = cosim_slave_get_num_variables(ex, s);
    if (n <= 0) { status = fail("cosim_slave_get_num_variables"); goto done; }
    v.vars = calloc((size_t)n, sizeof *v.vars);
    if (v.vars == NULL) { status = 3; goto done; }
    v.n = cosim_slave_get_variables(ex, s, v.vars, (size_t)n);
    if (v.n <= 0) { status = fail("cosim_slave_get_variables"); goto done; }

    status = set_parameters(ex, s, &v, argc, argv, control, sizeof control);
    if (status != 0) goto done;

    obs = cosim_last_value_observer_create();
    man = cosim_override_manipulator_create();
    if (obs == NULL || man == NULL) {
        status = fail("creating the observer/manipulator");
        goto done;
    }
    if (cosim_execution_add_observer(ex, obs) != 0) {
        status = fail("cosim_execution_add_observer");
        goto done;
    }
    if (cosim_execution_add_manipulator(ex, man) != 0) {
        status = fail("cosim_execution_add_manipulator");
        goto done;
    }

    status = run(ex, s, &v, obs, man, control);

done:
    fflush(stdout);
    /* the execution keeps its own references to the slave, observer and manipulator; the
     * handles created here are the caller's to destroy (libcosimc holds shared pointers) */
    if (ex != NULL) cosim_execution_destroy(ex);
    if (slave != NULL) cosim_local_slave_destroy(slave);
    if (obs != NULL) cosim_observer_destroy(obs);
    if (man != NULL) cosim_manipulator_destroy(man);
    free(v.vars);
    return status;
}
