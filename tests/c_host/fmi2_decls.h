/* fmi2_decls.h -- the FMI 2.0 declarations (FMI 2.0 standard, section 2.1: the types, the
 * statuses and the callback functions) that the project's FMI 2.0 C hosts fmu_host.c and
 * fmu_walk.c need, written out here rather than taken from the standard's headers, so that
 * the hosts build from this folder alone (and for Windows and ARM64 with zig cc).  C99.
 */
#ifndef CONTACT_FMU_FMI2_DECLS_H
#define CONTACT_FMU_FMI2_DECLS_H

#include <stddef.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef const char *fmi2String;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef unsigned int fmi2ValueReference;
#define fmi2True 1
#define fmi2False 0

typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;

typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String instanceName, fmi2Status,
                   fmi2String category, fmi2String message, ...);
    void *(*allocateMemory)(size_t nobj, size_t size);
    void (*freeMemory)(void *obj);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#endif
