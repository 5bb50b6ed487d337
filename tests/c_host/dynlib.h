/* dynlib.h -- open a shared library and find a function in it: dlopen/dlsym on POSIX,
 * LoadLibraryA/GetProcAddress on Windows.  For the project's C hosts (fmu_host.c,
 * fmu_walk.c), so that the same host source builds for Linux, macOS and Windows (the
 * Windows build: zig cc -target x86_64-windows-gnu, run under Wine by the tests).
 *
 *   dyn_open(path)           the library, or NULL
 *   dyn_sym(lib, name)       the function's address as a void *, or NULL
 *   dyn_close(lib)           0 on success
 *   dyn_error(buf, size)     why the last call failed, written into buf
 *   DYN_PLATFORM, DYN_SUFFIX the FMI 2.0 binaries folder and library suffix of this build
 */
#ifndef CONTACT_FMU_DYNLIB_H
#define CONTACT_FMU_DYNLIB_H

#include <stdio.h>
#include <string.h>

#if defined(_WIN32)
#include <windows.h>

#define DYN_PLATFORM "win64"
#define DYN_SUFFIX ".dll"
typedef HMODULE DynLib;

static DynLib dyn_open(const char *path) { return LoadLibraryA(path); }

static void *dyn_sym(DynLib lib, const char *name)
{
    /* GetProcAddress returns a function pointer type; ISO C has no cast to void *, so copy
     * the bits (both are 64-bit addresses on win64) */
    FARPROC f = GetProcAddress(lib, name);
    void *p = NULL;
    memcpy(&p, &f, sizeof p < sizeof f ? sizeof p : sizeof f);
    return p;
}

static int dyn_close(DynLib lib) { return FreeLibrary(lib) ? 0 : -1; }

static const char *dyn_error(char *buf, size_t size)
{
    snprintf(buf, size, "Windows error %lu", (unsigned long)GetLastError());
    return buf;
}

#else
#include <dlfcn.h>

#if defined(__APPLE__)
#define DYN_PLATFORM "darwin64"
#define DYN_SUFFIX ".dylib"
#elif defined(__aarch64__)
#define DYN_PLATFORM "aarch64-linux" /* FMI 2.0 names none: FMI 3.0's tuple */
#define DYN_SUFFIX ".so"
#else
#define DYN_PLATFORM "linux64"
#define DYN_SUFFIX ".so"
#endif
typedef void *DynLib;

static DynLib dyn_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }

static void *dyn_sym(DynLib lib, const char *name) { return dlsym(lib, name); }

static int dyn_close(DynLib lib) { return dlclose(lib); }

static const char *dyn_error(char *buf, size_t size)
{
    const char *e = dlerror();
    snprintf(buf, size, "%s", e ? e : "unknown error");
    return buf;
}
#endif

#endif
