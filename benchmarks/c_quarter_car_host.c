/*
 * c_quarter_car_host -- the quarter car (road -> vehicle <-> absorber) stepped by a
 * plain C host, Gauss-Seidel at a fixed step, timing the macro steps only.
 *
 * Driven by bench_c_host_thread_state.py, which unzips the FMUs and passes the
 * value references. Usage:
 *
 *   c_quarter_car_host MODE LIBPYTHON PYTHONHOME N_STEPS STEP
 *       ROAD_DIR ROAD_ID VEH_DIR VEH_ID ABS_DIR ABS_ID
 *       road.z_r road.dz_r veh.z_r veh.dz_r veh.F veh.x veh.v abs.x abs.v abs.F
 *       [abs_vr=value ...]
 *
 * MODE
 *   front      the FMUs as shipped (binaries/linux64/<id>.so); the host knows
 *              nothing of Python (start it with env -i PATH=/usr/bin:/bin)
 *   hold       the same FMUs, but the host first loads LIBPYTHON, starts the
 *              interpreter and keeps its thread state: the floor
 *   pythonfmu  pythonfmu's own library (binaries/linux64/pythonfmu-export.so),
 *              LIBPYTHON loaded globally by the host as LD_PRELOAD would: a
 *              thread state is made and destroyed on every FMI call
 *
 * Prints "us_per_step=<t> checksum=<sum of F>".
 */
#define _POSIX_C_SOURCE 200809L

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <wchar.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef void (*Logger)(void *, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef struct {
    Logger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} Callbacks;

typedef struct {
    void *lib;
    fmi2Component c;
    fmi2Component (*instantiate)(fmi2String, int, fmi2String, fmi2String, const Callbacks *,
                                 fmi2Boolean, fmi2Boolean);
    fmi2Status (*setup)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
    fmi2Status (*enter)(fmi2Component);
    fmi2Status (*exit_)(fmi2Component);
    fmi2Status (*set)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
    fmi2Status (*get)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
    fmi2Status (*step)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
    fmi2Status (*terminate)(fmi2Component);
    void (*free_)(fmi2Component);
} Unit;

static void logger(void *env, fmi2String name, fmi2Status s, fmi2String cat, fmi2String msg, ...)
{
    (void)env; (void)cat;
    if (s == fmi2OK)
        return;
    va_list ap;
    va_start(ap, msg);
    fprintf(stderr, "[%s] ", name);
    vfprintf(stderr, msg, ap);
    fputc('\n', stderr);
    va_end(ap);
}

static void die(const char *what)
{
    fprintf(stderr, "c_quarter_car_host: %s\n", what);
    exit(3);
}

static void check(fmi2Status s, const char *what)
{
    if (s > fmi2Warning)
        die(what);
}

static char *read_guid(const char *dir)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    FILE *f = fopen(path, "r");
    if (!f)
        die("no modelDescription.xml");
    static char buf[1 << 20];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = 0;
    char *p = strstr(buf, "guid=\"");
    if (!p)
        die("no guid");
    p += 6;
    char *q = strchr(p, '"');
    *q = 0;
    return strdup(p);
}

static void load(Unit *u, const char *dir, const char *id, const char *lib_name, const char *name)
{
    char path[4096], uri[4200];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s", dir, lib_name ? lib_name : id);
    if (!lib_name)
        strncat(path, ".so", sizeof path - strlen(path) - 1);
    u->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!u->lib) {
        fprintf(stderr, "%s\n", dlerror());
        die("dlopen");
    }
#define SYM(field, nm) *(void **)(&u->field) = dlsym(u->lib, nm); if (!u->field) die(nm);
    SYM(instantiate, "fmi2Instantiate") SYM(setup, "fmi2SetupExperiment")
    SYM(enter, "fmi2EnterInitializationMode") SYM(exit_, "fmi2ExitInitializationMode")
    SYM(set, "fmi2SetReal") SYM(get, "fmi2GetReal") SYM(step, "fmi2DoStep")
    SYM(terminate, "fmi2Terminate") SYM(free_, "fmi2FreeInstance")
#undef SYM
    static Callbacks cb = {logger, calloc, free, NULL, NULL};
    snprintf(uri, sizeof uri, "file://%s/resources", dir);
    u->c = u->instantiate(name, 1, read_guid(dir), uri, &cb, 0, 0);
    if (!u->c)
        die("fmi2Instantiate returned NULL");
    check(u->setup(u->c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
}

static void hold_python(const char *libpython, const char *home)
{
    void *py = dlopen(libpython, RTLD_NOW | RTLD_GLOBAL);
    if (!py)
        die("cannot load libpython");
    void (*init)(int) = (void (*)(int))dlsym(py, "Py_InitializeEx");
    void *(*save)(void) = (void *(*)(void))dlsym(py, "PyEval_SaveThread");
    void (*set_home)(const wchar_t *) = (void (*)(const wchar_t *))dlsym(py, "Py_SetPythonHome");
    wchar_t *(*decode)(const char *, size_t *) =
        (wchar_t *(*)(const char *, size_t *))dlsym(py, "Py_DecodeLocale");
    if (!init || !save || !set_home || !decode)
        die("libpython lacks Py_InitializeEx");
    set_home(decode(home, NULL));
    init(0);
    save(); /* release the GIL, keep this thread's state */
}

int main(int argc, char **argv)
{
    if (argc < 22)
        die("usage: see the header of c_quarter_car_host.c");
    const char *mode = argv[1], *libpython = argv[2], *home = argv[3];
    argv++; /* the rest as if PYTHONHOME were not there */
    argc--;
    long n = atol(argv[3]);
    double h = atof(argv[4]);
    unsigned vr[10];
    for (int i = 0; i < 10; i++)
        vr[i] = (unsigned)atol(argv[11 + i]);
    const char *inner = NULL;
    if (strcmp(mode, "hold") == 0) {
        hold_python(libpython, home);
    } else if (strcmp(mode, "pythonfmu") == 0) {
        if (!dlopen(libpython, RTLD_NOW | RTLD_GLOBAL))
            die("cannot load libpython");
        inner = "pythonfmu-export.so";
    } else if (strcmp(mode, "front") != 0) {
        die("MODE: front, hold or pythonfmu");
    }
    Unit road, veh, ab;
    load(&road, argv[5], argv[6], inner, "road");
    load(&veh, argv[7], argv[8], inner, "vehicle");
    load(&ab, argv[9], argv[10], inner, "absorber");
    for (int i = 21; i < argc; i++) {
        unsigned r;
        double value;
        if (sscanf(argv[i], "%u=%lf", &r, &value) != 2)
            die("parameter: VR=VALUE");
        check(ab.set(ab.c, &r, 1, &value), "fmi2SetReal(parameter)");
    }
    Unit *all[3] = {&road, &veh, &ab};
    for (int i = 0; i < 3; i++) check(all[i]->enter(all[i]->c), "enter");
    for (int i = 0; i < 3; i++) check(all[i]->exit_(all[i]->c), "exit");

    double zr[2], xv[2], F = 0.0, sum = 0.0;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long k = 0; k < n; k++) {
        double t = k * h;
        /* Gauss-Seidel: road, vehicle (with the absorber force of the last step), absorber */
        check(road.step(road.c, t, h, 1), "road step");
        check(road.get(road.c, &vr[0], 2, zr), "road get");
        check(veh.set(veh.c, &vr[2], 2, zr), "vehicle set");
        check(veh.set(veh.c, &vr[4], 1, &F), "vehicle set F");
        check(veh.step(veh.c, t, h, 1), "vehicle step");
        check(veh.get(veh.c, &vr[5], 2, xv), "vehicle get");
        check(ab.set(ab.c, &vr[7], 2, xv), "absorber set");
        check(ab.step(ab.c, t, h, 1), "absorber step");
        check(ab.get(ab.c, &vr[9], 1, &F), "absorber get");
        sum += F;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double us = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / 1e3 / n;
    printf("us_per_step=%.3f checksum=%.17g\n", us, sum);
    fflush(stdout);
    for (int i = 0; i < 3; i++) {
        all[i]->terminate(all[i]->c);
        all[i]->free_(all[i]->c);
    }
    return 0;
}
