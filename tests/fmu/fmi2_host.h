/*
 * fmi2_host.h -- what the test hosts of this folder share: the FMI 2.0 types they use,
 * the co-simulation entry points as function pointers, a logger that prints every
 * message above fmi2OK on stderr, and fmi2_load(), which loads an FMU's binary and
 * resolves those entry points (exit 2 when it cannot).
 */
#ifndef FMI2_HOST_H
#define FMI2_HOST_H

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef void (*Logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
typedef struct {
    Logger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} Callbacks;

static fmi2Component (*instantiate)(const char *, int, const char *, const char *,
                                    const Callbacks *, int, int);
static fmi2Status (*setup)(fmi2Component, int, double, double, int, double);
static fmi2Status (*enter)(fmi2Component), (*exit_)(fmi2Component);
static fmi2Status (*set_real)(fmi2Component, const fmi2ValueReference *, size_t, const double *);
static fmi2Status (*get_real)(fmi2Component, const fmi2ValueReference *, size_t, double *);
static fmi2Status (*do_step)(fmi2Component, double, double, int);
static fmi2Status (*terminate)(fmi2Component);
static void (*free_instance)(fmi2Component);

static void logger(void *e, const char *name, fmi2Status s, const char *c, const char *m, ...)
{
    (void)e; (void)c;
    if (s == fmi2OK)
        return;
    va_list ap;
    va_start(ap, m);
    fprintf(stderr, "[%s] ", name);
    vfprintf(stderr, m, ap);
    fputc('\n', stderr);
    va_end(ap);
}

/* Load the binary at path and point the entry points above at it. */
static void *fmi2_load(const char *path)
{
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "%s\n", dlerror());
        exit(2);
    }
#define FMI2_SYM(v, name) *(void **)(&v) = dlsym(lib, name); if (!v) exit(2);
    FMI2_SYM(instantiate, "fmi2Instantiate") FMI2_SYM(setup, "fmi2SetupExperiment")
    FMI2_SYM(enter, "fmi2EnterInitializationMode")
    FMI2_SYM(exit_, "fmi2ExitInitializationMode") FMI2_SYM(set_real, "fmi2SetReal")
    FMI2_SYM(get_real, "fmi2GetReal") FMI2_SYM(do_step, "fmi2DoStep")
    FMI2_SYM(terminate, "fmi2Terminate") FMI2_SYM(free_instance, "fmi2FreeInstance")
#undef FMI2_SYM
    return lib;
}

#endif
