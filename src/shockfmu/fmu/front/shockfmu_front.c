/*
 * shockfmu_front.c -- the binary of a self-contained pythonfmu FMU (linux64).
 *
 * pythonfmu's export library (kept in the FMU as binaries/linux64/
 * pythonfmu-export.so) runs the slave in the Python interpreter of the
 * process that loads it and does not link libpython: a host that is not
 * Python fails to load it ("undefined symbol: _Py_NoneStruct") or crashes.
 * This front is the FMU's <modelIdentifier>.so. It
 *
 *   1. reads the interpreter record, resources/shockfmu_interpreter.txt
 *      (written by shockfmu build: the shared libpython, the interpreter's
 *      home and executable and its standard library), and, when the process
 *      has no Python yet, loads that libpython with RTLD_GLOBAL and starts
 *      the interpreter with that home, ignoring the host's PYTHON* variables
 *      and installing no signal handlers;
 *   2. loads pythonfmu's export library and forwards every fmi2* call to it;
 *   3. gives each host thread one Python thread state for as long as the
 *      thread lives, so that pythonfmu's PyGILState_Ensure/Release around
 *      every call find one instead of creating and destroying a thread state
 *      (and its frame stack) on each call;
 *   4. stays loaded from its first instance to the end of the process, with
 *      pythonfmu's library: a host may close the handle an instance was made
 *      with while the instance lives (ecos loads the binary again for each
 *      instance of an FMU and closes the one before), and the instance's
 *      objects are pythonfmu's library's.
 *
 * In a Python host (fmpy, libcosimpy) the running interpreter is used, as
 * pythonfmu alone would. When the recorded interpreter is missing,
 * fmi2Instantiate logs what is missing and how to fix it through the FMI
 * logger and returns NULL; nothing here aborts the host.
 *
 * The FMI 2.0 types and the few CPython entry points used are declared here,
 * so the front builds with a C99 compiler alone (no FMI or Python headers);
 * CPython is reached through dlsym only.
 */
#define _GNU_SOURCE /* dladdr */

#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <wchar.h>

/* ---- FMI 2.0 types (fmi2TypesPlatform.h, fmi2FunctionTypes.h) ------------- */

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;

typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum {
    fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated
} fmi2StatusKind;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status,
                                   fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define EXPORT __attribute__((visibility("default")))

/* ---- CPython entry points (resolved with dlsym) --------------------------- */

typedef int (*py_int_void)(void);
typedef void (*py_void_wstr)(const wchar_t *);
typedef wchar_t *(*py_decode_locale)(const char *, size_t *);
typedef void (*py_void_int)(int);
typedef void *(*py_ptr_void)(void);
typedef void (*py_void_ptr)(void *);

static struct {
    py_int_void IsInitialized;
    py_int_void GILState_Ensure;  /* returns PyGILState_STATE, an int enum */
    py_ptr_void GILState_GetThisThreadState;
    py_ptr_void Eval_SaveThread;
    py_void_ptr Eval_RestoreThread;
    py_void_ptr ThreadState_Clear;
    void (*ThreadState_DeleteCurrent)(void);
    py_int_void IsFinalizing;     /* _Py_IsFinalizing; optional */
} py;

/* ---- the interpreter record ------------------------------------------------ */

#define RECORD_NAME "shockfmu_interpreter.txt"
#define INNER_NAME "pythonfmu-export.so"
#define MSG_MAX 4096

typedef struct {
    char version[64];
    char libpython[4096];
    char home[4096];
    char executable[4096];
    char stdlib[4096];
} Record;

/* ---- state of this library ------------------------------------------------- */

static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER;
static void *g_inner;              /* pythonfmu's export library */
static int g_python_ready;         /* CPython entry points resolved, interpreter running */
static pthread_key_t g_tstate_key; /* this thread's own thread state, released at exit */
static int g_key_made;
static __thread int t_ready;       /* this thread has a thread state */
static int g_live;                 /* instances of pythonfmu's library not yet freed */
/* pythonfmu's finalizePythonInterpreter: drops the library's shared PyState. Its
 * own destructor calls it again when the library goes, and at process exit that
 * is after exit() has destroyed the static holding the PyState: it then reads the
 * freed object (valgrind: "Invalid read ... finalizePythonInterpreter", from
 * _dl_fini), which corrupted the heap of some Python hosts at exit ("corrupted
 * double-linked list"). Called here when the last instance is freed, while every
 * static is alive, it leaves nothing for that late call to touch. */
static void (*g_inner_release)(void);

/* Forwarded entry points of the export library, by FMI name. */
#define FMI_FUNCTIONS(X)                                                                 \
    X(fmi2Instantiate) X(fmi2FreeInstance) X(fmi2SetDebugLogging) X(fmi2SetupExperiment)  \
    X(fmi2EnterInitializationMode) X(fmi2ExitInitializationMode) X(fmi2Terminate)         \
    X(fmi2Reset) X(fmi2GetReal) X(fmi2GetInteger) X(fmi2GetBoolean) X(fmi2GetString)      \
    X(fmi2SetReal) X(fmi2SetInteger) X(fmi2SetBoolean) X(fmi2SetString)                   \
    X(fmi2GetFMUstate) X(fmi2SetFMUstate) X(fmi2FreeFMUstate)                            \
    X(fmi2SerializedFMUstateSize) X(fmi2SerializeFMUstate) X(fmi2DeSerializeFMUstate)     \
    X(fmi2GetDirectionalDerivative) X(fmi2SetRealInputDerivatives)                        \
    X(fmi2GetRealOutputDerivatives) X(fmi2DoStep) X(fmi2CancelStep) X(fmi2GetStatus)      \
    X(fmi2GetRealStatus) X(fmi2GetIntegerStatus) X(fmi2GetBooleanStatus)                  \
    X(fmi2GetStringStatus)

#define DECLARE_SLOT(name) void *name;
static struct { FMI_FUNCTIONS(DECLARE_SLOT) } inner;

/* ---- helpers --------------------------------------------------------------- */

/* Copy msg into out with every '%' doubled: the FMI logger takes a format. */
static void escape_percent(const char *msg, char *out, size_t n)
{
    size_t j = 0;
    for (size_t i = 0; msg[i] && j + 2 < n; i++) {
        out[j++] = msg[i];
        if (msg[i] == '%')
            out[j++] = '%';
    }
    out[j] = '\0';
}

static void log_error(const fmi2CallbackFunctions *cb, fmi2String instance, const char *msg)
{
    char escaped[2 * MSG_MAX];
    if (cb == NULL || cb->logger == NULL) {
        fprintf(stderr, "%s: %s\n", instance ? instance : "shockfmu", msg);
        return;
    }
    escape_percent(msg, escaped, sizeof escaped);
    cb->logger(cb->componentEnvironment, instance, fmi2Error, "logStatusError", escaped);
}

static int is_file(const char *path)
{
    struct stat st;
    return path[0] != '\0' && stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

/* The directory of this library (binaries/linux64), without the final '/'. */
static int own_directory(char *out, size_t n)
{
    Dl_info info;
    if (dladdr((void *)&own_directory, &info) == 0 || info.dli_fname == NULL)
        return -1;
    const char *slash = strrchr(info.dli_fname, '/');
    if (slash == NULL)
        return snprintf(out, n, ".") >= (int)n ? -1 : 0;
    size_t len = (size_t)(slash - info.dli_fname);
    if (len + 1 > n)
        return -1;
    memcpy(out, info.dli_fname, len);
    out[len] = '\0';
    return 0;
}

/* Keep this library (and so pythonfmu's, which it holds) loaded until the process
 * ends, whatever the host closes. Without it, ecos's fourth absorber of the full car
 * unloaded the library under the first three, and the copy of pythonfmu's library
 * that had made their objects went with it: the next call on the first crashed. */
static void pin_self(void)
{
    Dl_info info;
    if (dladdr((void *)&pin_self, &info) != 0 && info.dli_fname != NULL)
        (void)dlopen(info.dli_fname, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
}

/* Path of the resources folder from fmuResourceLocation (a file: URI), else
 * from where this library lies (binaries/linux64/../../resources). */
static int resources_path(fmi2String uri, char *out, size_t n)
{
    if (uri != NULL && strncmp(uri, "file:", 5) == 0) {
        const char *p = uri + 5;
        if (strncmp(p, "///", 3) == 0)
            p += 2;
        else if (strncmp(p, "//localhost/", 12) == 0)
            p += 11;
        size_t j = 0;
        for (; *p && j + 1 < n; p++) {
            if (p[0] == '%' && p[1] && p[2]) {
                char hex[3] = {p[1], p[2], 0};
                out[j++] = (char)strtol(hex, NULL, 16);
                p += 2;
            } else {
                out[j++] = *p;
            }
        }
        out[j] = '\0';
        while (j > 1 && out[j - 1] == '/')
            out[--j] = '\0';
        return 0;
    }
    char dir[4096];
    if (own_directory(dir, sizeof dir) != 0)
        return -1;
    return snprintf(out, n, "%s/../../resources", dir) >= (int)n ? -1 : 0;
}

static int read_record(const char *resources, Record *rec, char *msg, size_t n)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", resources, RECORD_NAME);
    memset(rec, 0, sizeof *rec);
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(msg, n, "this FMU has no interpreter record %s; rebuild it with "
                 "'shockfmu build --force'", path);
        return -1;
    }
    char line[4200];
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = '\0';
        char *eq = strchr(line, '=');
        if (line[0] == '#' || eq == NULL)
            continue;
        *eq = '\0';
        const char *value = eq + 1;
        char *slot = NULL;
        size_t size = 0;
        if (strcmp(line, "version") == 0) { slot = rec->version; size = sizeof rec->version; }
        else if (strcmp(line, "libpython") == 0) { slot = rec->libpython; size = sizeof rec->libpython; }
        else if (strcmp(line, "home") == 0) { slot = rec->home; size = sizeof rec->home; }
        else if (strcmp(line, "executable") == 0) { slot = rec->executable; size = sizeof rec->executable; }
        else if (strcmp(line, "stdlib") == 0) { slot = rec->stdlib; size = sizeof rec->stdlib; }
        if (slot != NULL)
            snprintf(slot, size, "%s", value);
    }
    fclose(f);
    return 0;
}

#define FIX_HINT "Install that Python again (the same version, at the same place) or " \
                 "rebuild the FMU on this machine with 'shockfmu build --force' from the " \
                 "project's environment; 'shockfmu doctor' checks every FMU."

/* Resolve CPython in the process, loading the recorded libpython if needed,
 * and start the interpreter if nobody has. 0 on success, else msg says why. */
static int start_python(const Record *rec, const char *record_path, char *msg, size_t n)
{
    void *scope = RTLD_DEFAULT;
    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized") == NULL) {
        /* No Python in the process: a host that is not Python. */
        if (rec->libpython[0] == '\0') {
            snprintf(msg, n, "no Python in this process and the FMU was built by a Python "
                     "without a shared libpython (record %s); rebuild it with a Python built "
                     "with --enable-shared", record_path);
            return -1;
        }
        if (!is_file(rec->libpython)) {
            snprintf(msg, n, "the Python interpreter of this FMU is missing: libpython %s "
                     "(Python %s, from %s) does not exist. " FIX_HINT,
                     rec->libpython, rec->version, record_path);
            return -1;
        }
        char stdlib_os[4200], encodings[4200];
        snprintf(stdlib_os, sizeof stdlib_os, "%s/os.py", rec->stdlib);
        snprintf(encodings, sizeof encodings, "%s/encodings/__init__.py", rec->stdlib);
        if (!is_file(stdlib_os) || !is_file(encodings)) {
            snprintf(msg, n, "the standard library of this FMU's Python %s is missing: %s "
                     "(home %s, from %s). " FIX_HINT,
                     rec->version, is_file(stdlib_os) ? encodings : stdlib_os, rec->home,
                     record_path);
            return -1;
        }
        scope = dlopen(rec->libpython, RTLD_NOW | RTLD_GLOBAL);
        if (scope == NULL) {
            snprintf(msg, n, "cannot load this FMU's libpython %s: %s. " FIX_HINT,
                     rec->libpython, dlerror());
            return -1;
        }
    }
#define PYSYM(slot, name, type)                                                           \
    do {                                                                                  \
        slot = (type)dlsym(scope, name);                                                  \
        if (slot == NULL) {                                                               \
            snprintf(msg, n, "the Python in this process has no %s (record %s)", name,     \
                     record_path);                                                        \
            return -1;                                                                    \
        }                                                                                 \
    } while (0)
    PYSYM(py.IsInitialized, "Py_IsInitialized", py_int_void);
    PYSYM(py.GILState_Ensure, "PyGILState_Ensure", py_int_void);
    PYSYM(py.GILState_GetThisThreadState, "PyGILState_GetThisThreadState", py_ptr_void);
    PYSYM(py.Eval_SaveThread, "PyEval_SaveThread", py_ptr_void);
    PYSYM(py.Eval_RestoreThread, "PyEval_RestoreThread", py_void_ptr);
    PYSYM(py.ThreadState_Clear, "PyThreadState_Clear", py_void_ptr);
    PYSYM(py.ThreadState_DeleteCurrent, "PyThreadState_DeleteCurrent", void (*)(void));
    py.IsFinalizing = (py_int_void)dlsym(scope, "_Py_IsFinalizing");

    if (!py.IsInitialized()) {
        py_decode_locale decode;
        py_void_wstr set_home, set_program;
        void (*init_ex)(int);
        PYSYM(decode, "Py_DecodeLocale", py_decode_locale);
        PYSYM(set_home, "Py_SetPythonHome", py_void_wstr);
        PYSYM(set_program, "Py_SetProgramName", py_void_wstr);
        PYSYM(init_ex, "Py_InitializeEx", void (*)(int));
        /* The host's PYTHONHOME/PYTHONPATH belong to some other Python: ignore them. */
        int *flag = (int *)dlsym(scope, "Py_IgnoreEnvironmentFlag");
        if (flag)
            *flag = 1;
        flag = (int *)dlsym(scope, "Py_NoUserSiteDirectory");
        if (flag)
            *flag = 1;
        /* Both strings must live as long as the interpreter: never freed. */
        if (rec->executable[0]) {
            wchar_t *program = decode(rec->executable, NULL);
            if (program)
                set_program(program);
        }
        if (rec->home[0]) {
            wchar_t *home = decode(rec->home, NULL);
            if (home)
                set_home(home);
        }
        init_ex(0); /* 0: leave the host's signal handlers alone */
        if (!py.IsInitialized()) {
            snprintf(msg, n, "Python %s (%s) did not start (record %s). " FIX_HINT,
                     rec->version, rec->libpython, record_path);
            return -1;
        }
        /* Release the GIL; this thread keeps the main thread state. */
        py.Eval_SaveThread();
    }
#undef PYSYM
    return 0;
}

static int load_inner(char *msg, size_t n)
{
    char dir[4096], path[4200];
    if (own_directory(dir, sizeof dir) != 0) {
        snprintf(msg, n, "cannot find the folder of this FMU's binary");
        return -1;
    }
    snprintf(path, sizeof path, "%s/%s", dir, INNER_NAME);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        snprintf(msg, n, "cannot load pythonfmu's library %s: %s", path, dlerror());
        return -1;
    }
#define RESOLVE(name)                                                                     \
    inner.name = dlsym(lib, #name);                                                       \
    if (inner.name == NULL) {                                                             \
        snprintf(msg, n, "%s has no %s", path, #name);                                    \
        dlclose(lib);                                                                     \
        return -1;                                                                        \
    }
    FMI_FUNCTIONS(RESOLVE)
#undef RESOLVE
    g_inner_release = (void (*)(void))dlsym(lib, "finalizePythonInterpreter");  /* optional */
    g_inner = lib;
    return 0;
}

/* Thread exit: give back the thread state this front made for the thread. */
static void release_thread_state(void *tstate)
{
    if (tstate == NULL || py.IsInitialized == NULL || !py.IsInitialized())
        return;
    if (py.IsFinalizing != NULL && py.IsFinalizing())
        return; /* the interpreter deletes every thread state itself */
    /* Not PyGILState_Release: at thread exit the C library may already have
     * emptied CPython's own thread-local slot (keys are cleared in order),
     * and Release would then find "no thread state for this thread". */
    py.Eval_RestoreThread(tstate);
    py.ThreadState_Clear(tstate);
    py.ThreadState_DeleteCurrent(); /* releases the GIL */
}

/* Give the calling thread a Python thread state of its own, kept until the
 * thread exits. Costs one thread-local read once done. */
static inline void ensure_thread_state(void)
{
    if (t_ready || !g_python_ready)
        return;
    if (py.GILState_GetThisThreadState() == NULL) {
        /* Ensure makes a thread state (and takes the GIL); SaveThread drops the
         * GIL but keeps the state bound to this thread, so pythonfmu's own
         * Ensure/Release pairs only take and drop the GIL. */
        py.GILState_Ensure();
        void *tstate = py.Eval_SaveThread();
        if (g_key_made)
            pthread_setspecific(g_tstate_key, tstate);
    }
    t_ready = 1;
}

__attribute__((destructor)) static void front_unload(void)
{
    /* Thread-exit callbacks must not point into an unloaded library. The
     * thread states stay with the interpreter, which is never finalised here:
     * finalising an interpreter at dlclose, with host threads that may still
     * hold thread states, is what crashes hosts at unload. */
    if (g_key_made) {
        pthread_key_delete(g_tstate_key);
        g_key_made = 0;
    }
    /* Once an instance was made (pin_self) this runs at process exit only, and
     * pythonfmu's library is left to the exit's own unloading: its late
     * finalizePythonInterpreter then finds nothing (g_inner_release). */
}

/* ---- the FMI functions ----------------------------------------------------- */

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

typedef fmi2Component (*InstantiateF)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                      const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);

/* One instance: pythonfmu's component, with the host's logger seen through ours.
 *
 * pythonfmu's library reports a refusal of the Python slave (an input out of range,
 * a fixed parameter after initialisation, parameters that do not build the model at
 * fmi2ExitInitializationMode) only as a message logged at fmi2Error, and returns
 * fmi2OK from the call. The front remembers the worst status logged during each call
 * and returns it when the call itself said fmi2OK or fmi2Warning (at most fmi2Error),
 * so the host sees the status FMI 2.0 asks for, as from the C units. A call that
 * returned fmi2Discard, fmi2Error or fmi2Fatal keeps its own status. */
typedef struct {
    fmi2Component inner;        /* pythonfmu's instance */
    fmi2CallbackFunctions host; /* the host's callbacks (a copy) */
    fmi2CallbackFunctions ours; /* what pythonfmu gets: our logger, this as environment */
    int worst;                  /* worst status logged during the current call */
} Instance;

/* pythonfmu passes the message already formatted, as the format with no arguments;
 * it goes on to the host the same way. */
static void front_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                         fmi2String category, fmi2String message, ...)
{
    Instance *w = env;
    if ((int)status > w->worst)
        w->worst = (int)status;
    if (w->host.logger != NULL)
        w->host.logger(w->host.componentEnvironment, name, status, category, message);
}

static fmi2Status promote(fmi2Status st, int worst)
{
    if ((st == fmi2OK || st == fmi2Warning) && worst > (int)st)
        return worst >= (int)fmi2Error ? fmi2Error : (fmi2Status)worst;
    return st;
}

EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                     fmi2String fmuGUID, fmi2String fmuResourceLocation,
                                     const fmi2CallbackFunctions *functions,
                                     fmi2Boolean visible, fmi2Boolean loggingOn)
{
    char msg[MSG_MAX];
    msg[0] = '\0';
    pthread_mutex_lock(&g_lock);
    int ok = 1;
    if (!g_python_ready) {
        char resources[4096], record_path[4200];
        Record rec;
        if (resources_path(fmuResourceLocation, resources, sizeof resources) != 0) {
            snprintf(msg, sizeof msg, "cannot find the resources folder of this FMU "
                     "(fmuResourceLocation %s)", fmuResourceLocation ? fmuResourceLocation : "NULL");
            ok = 0;
        } else {
            snprintf(record_path, sizeof record_path, "%s/%s", resources, RECORD_NAME);
            ok = read_record(resources, &rec, msg, sizeof msg) == 0 &&
                 start_python(&rec, record_path, msg, sizeof msg) == 0;
        }
        if (ok) {
            if (!g_key_made && pthread_key_create(&g_tstate_key, release_thread_state) == 0)
                g_key_made = 1;
            g_python_ready = 1;
        }
    }
    if (ok && g_inner == NULL) {
        ok = load_inner(msg, sizeof msg) == 0;
        if (ok)
            pin_self();
    }
    pthread_mutex_unlock(&g_lock);
    if (!ok) {
        log_error(functions, instanceName, msg);
        return NULL;
    }
    ensure_thread_state();
    Instance *w = calloc(1, sizeof *w);
    if (w == NULL) {
        log_error(functions, instanceName, "out of memory");
        return NULL;
    }
    if (functions != NULL)
        w->host = *functions;
    w->ours = w->host;
    w->ours.logger = front_logger;
    w->ours.componentEnvironment = w;
    w->inner = ((InstantiateF)inner.fmi2Instantiate)(instanceName, fmuType, fmuGUID,
                                                     fmuResourceLocation, &w->ours, visible,
                                                     loggingOn);
    if (w->inner == NULL) {
        free(w);
        return NULL;
    }
    pthread_mutex_lock(&g_lock);
    g_live++;
    pthread_mutex_unlock(&g_lock);
    return w;
}

EXPORT void fmi2FreeInstance(fmi2Component c)
{
    if (c == NULL || g_inner == NULL)
        return;
    ensure_thread_state();
    Instance *w = c;
    ((void (*)(fmi2Component))inner.fmi2FreeInstance)(w->inner);
    free(w);
    pthread_mutex_lock(&g_lock);
    if (--g_live == 0 && g_inner_release != NULL)
        g_inner_release(); /* the next fmi2Instantiate makes a new PyState */
    pthread_mutex_unlock(&g_lock);
}

/* Every other function: make sure of the thread state, then forward to pythonfmu's
 * instance, and return the worst of the call's status and what it logged. */
#define FORWARD(ret, name, params, args)                                                  \
    EXPORT ret name params                                                                \
    {                                                                                     \
        if (c == NULL)                                                                    \
            return fmi2Error;                                                             \
        ensure_thread_state();                                                            \
        Instance *w = c;                                                                  \
        c = w->inner;                                                                     \
        w->worst = fmi2OK;                                                                \
        ret st = ((ret(*) params)inner.name) args;                                        \
        return promote(st, w->worst);                                                     \
    }

FORWARD(fmi2Status, fmi2SetDebugLogging,
        (fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]), (c, on, n, cats))
FORWARD(fmi2Status, fmi2SetupExperiment,
        (fmi2Component c, fmi2Boolean tol_on, fmi2Real tol, fmi2Real t0, fmi2Boolean stop_on,
         fmi2Real t1), (c, tol_on, tol, t0, stop_on, t1))
FORWARD(fmi2Status, fmi2EnterInitializationMode, (fmi2Component c), (c))
FORWARD(fmi2Status, fmi2ExitInitializationMode, (fmi2Component c), (c))
FORWARD(fmi2Status, fmi2Terminate, (fmi2Component c), (c))
FORWARD(fmi2Status, fmi2Reset, (fmi2Component c), (c))
FORWARD(fmi2Status, fmi2GetReal,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]), (c, vr, n, v))
FORWARD(fmi2Status, fmi2GetInteger,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]), (c, vr, n, v))
FORWARD(fmi2Status, fmi2GetBoolean,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]), (c, vr, n, v))
FORWARD(fmi2Status, fmi2GetString,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]), (c, vr, n, v))
FORWARD(fmi2Status, fmi2SetReal,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]),
        (c, vr, n, v))
FORWARD(fmi2Status, fmi2SetInteger,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]),
        (c, vr, n, v))
FORWARD(fmi2Status, fmi2SetBoolean,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]),
        (c, vr, n, v))
FORWARD(fmi2Status, fmi2SetString,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]),
        (c, vr, n, v))
FORWARD(fmi2Status, fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))
FORWARD(fmi2Status, fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate s), (c, s))
FORWARD(fmi2Status, fmi2FreeFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s))
FORWARD(fmi2Status, fmi2SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, size_t *n),
        (c, s, n))
FORWARD(fmi2Status, fmi2SerializeFMUstate,
        (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n), (c, s, b, n))
FORWARD(fmi2Status, fmi2DeSerializeFMUstate,
        (fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s), (c, b, n, s))
FORWARD(fmi2Status, fmi2GetDirectionalDerivative,
        (fmi2Component c, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference z[],
         size_t nz, const fmi2Real dz[], fmi2Real du[]), (c, u, nu, z, nz, dz, du))
FORWARD(fmi2Status, fmi2SetRealInputDerivatives,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer order[],
         const fmi2Real v[]), (c, vr, n, order, v))
FORWARD(fmi2Status, fmi2GetRealOutputDerivatives,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer order[],
         fmi2Real v[]), (c, vr, n, order, v))
FORWARD(fmi2Status, fmi2DoStep,
        (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior), (c, t, h, no_prior))
FORWARD(fmi2Status, fmi2CancelStep, (fmi2Component c), (c))
FORWARD(fmi2Status, fmi2GetStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Status *v),
        (c, k, v))
FORWARD(fmi2Status, fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Real *v),
        (c, k, v))
FORWARD(fmi2Status, fmi2GetIntegerStatus,
        (fmi2Component c, const fmi2StatusKind k, fmi2Integer *v), (c, k, v))
FORWARD(fmi2Status, fmi2GetBooleanStatus,
        (fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v), (c, k, v))
FORWARD(fmi2Status, fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind k, fmi2String *v),
        (c, k, v))
