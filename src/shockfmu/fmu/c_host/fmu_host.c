/*
 * fmu_host -- a minimal FMI 2.0 co-simulation importer, written in C.
 *
 * It is the "non-Python host" of the shockfmu test harness: an FMU that
 * runs here, in fmpy and in libcosim with the same outputs is not relying on
 * anything a Python importer happens to provide.
 *
 * Usage:
 *
 *   fmu_host FMU_DIR MODEL_ID INPUT_CSV OUTPUT_CSV
 *            [--vr-in VR,VR,...] [--vr-out VR,VR,...]
 *            [--param VR=VALUE]... [--start T0] [--guid GUID] [--quiet]
 *
 *   FMU_DIR     the unzipped FMU (holds modelDescription.xml, binaries/,
 *               resources/)
 *   MODEL_ID    the modelIdentifier: binaries/linux64/MODEL_ID.so is loaded
 *   INPUT_CSV   one row per communication step: "time,step,u_1,...,u_n"
 *               with one value per --vr-in reference; lines whose first
 *               field is not a number (a header, a comment) are skipped
 *   OUTPUT_CSV  written as "time,y_1,...,y_m" with one row per step; time
 *               is the end of the step and values are printed with %.17g,
 *               which round-trips every double
 *   --param     a real parameter set after fmi2SetupExperiment and before
 *               fmi2EnterInitializationMode (repeat for several)
 *   --start     start time for fmi2SetupExperiment (default: first row)
 *   --guid      overrides the guid read from modelDescription.xml
 *   --quiet     do not forward fmi2OK log messages to stderr
 *
 * Per row k the host calls fmi2SetReal(inputs), fmi2DoStep(t_k, h_k) and
 * fmi2GetReal(outputs): inputs are held constant over the step (zero-order
 * hold) and outputs are read at t_k + h_k.
 *
 * Exit codes:
 *   0  every call returned fmi2OK
 *   1  usage, file or CSV error
 *   2  the shared library or one of its functions could not be loaded
 *   3  an FMI call returned fmi2Discard, fmi2Error, fmi2Fatal or fmi2Pending
 *      (or fmi2Instantiate returned NULL); the call is named on stderr
 *   4  the run completed, but at least one call returned fmi2Warning
 *
 * With exit code 0 or 4 the host prints "fmu_host: outputs complete" on
 * stdout as soon as the output file is closed, before the FMU is freed and
 * unloaded: a crash after that line is a crash at unload, not during the run.
 *
 * The FMI 2.0 types used are declared below by hand (only the subset
 * needed), so the host builds with nothing but a C99 compiler and libdl.
 */
#define _XOPEN_SOURCE 700 /* realpath, getline, dlopen */

#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- FMI 2.0 subset (fmi2TypesPlatform.h, fmi2FunctionTypes.h) ---------- */

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef const char *fmi2String;

#define fmi2True 1
#define fmi2False 0

typedef enum {
    fmi2OK,
    fmi2Warning,
    fmi2Discard,
    fmi2Error,
    fmi2Fatal,
    fmi2Pending
} fmi2Status;

typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String,
                                   fmi2Status, fmi2String, fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);

typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*fmi2InstantiateTYPE)(fmi2String, fmi2Type, fmi2String,
                                             fmi2String,
                                             const fmi2CallbackFunctions *,
                                             fmi2Boolean, fmi2Boolean);
typedef fmi2Status (*fmi2SetupExperimentTYPE)(fmi2Component, fmi2Boolean,
                                              fmi2Real, fmi2Real, fmi2Boolean,
                                              fmi2Real);
typedef fmi2Status (*fmi2ComponentFunctionTYPE)(fmi2Component);
typedef fmi2Status (*fmi2SetRealTYPE)(fmi2Component, const fmi2ValueReference[],
                                      size_t, const fmi2Real[]);
typedef fmi2Status (*fmi2GetRealTYPE)(fmi2Component, const fmi2ValueReference[],
                                      size_t, fmi2Real[]);
typedef fmi2Status (*fmi2DoStepTYPE)(fmi2Component, fmi2Real, fmi2Real,
                                     fmi2Boolean);
typedef void (*fmi2FreeInstanceTYPE)(fmi2Component);
typedef const char *(*fmi2GetVersionTYPE)(void);

/* ---- small helpers ------------------------------------------------------- */

enum {
    EXIT_USAGE = 1,
    EXIT_LOAD = 2,
    EXIT_FMI = 3,
    EXIT_WARNING = 4
};

/* Printed on stdout once every output row is written and the file closed. */
#define OUTPUTS_COMPLETE "fmu_host: outputs complete"

static int quiet = 0;

static const char *status_name(fmi2Status s)
{
    switch (s) {
    case fmi2OK: return "fmi2OK";
    case fmi2Warning: return "fmi2Warning";
    case fmi2Discard: return "fmi2Discard";
    case fmi2Error: return "fmi2Error";
    case fmi2Fatal: return "fmi2Fatal";
    case fmi2Pending: return "fmi2Pending";
    }
    return "unknown status";
}

/*
 * The message is printed as it is, not used as a printf format: like fmpy,
 * we do not expand variadic arguments, and a '%' in a Python-side message
 * must not be read as a conversion.
 */
static void logger(fmi2ComponentEnvironment env, fmi2String instance,
                   fmi2Status status, fmi2String category, fmi2String message,
                   ...)
{
    (void)env;
    if (quiet && status == fmi2OK)
        return;
    fprintf(stderr, "[%s] %s (%s): %s\n", status_name(status),
            instance ? instance : "?", category ? category : "",
            message ? message : "");
}

static void *allocate_memory(size_t n, size_t size) { return calloc(n, size); }

static void usage(void)
{
    fputs("usage: fmu_host FMU_DIR MODEL_ID INPUT_CSV OUTPUT_CSV\n"
          "                [--vr-in VR,...] [--vr-out VR,...]\n"
          "                [--param VR=VALUE]... [--start T0] [--guid GUID]"
          " [--quiet]\n",
          stderr);
}

static int parse_double(const char *s, double *out)
{
    char *end;
    errno = 0;
    *out = strtod(s, &end);
    if (end == s || errno == ERANGE)
        return -1;
    while (*end == ' ' || *end == '\t' || *end == '\r' || *end == '\n')
        end++;
    return *end == '\0' ? 0 : -1;
}

static int parse_vr(const char *s, const char **end, fmi2ValueReference *vr)
{
    char *e;
    unsigned long v;
    if (*s < '0' || *s > '9')
        return -1;
    errno = 0;
    v = strtoul(s, &e, 10);
    if (errno == ERANGE || v > UINT_MAX)
        return -1;
    *vr = (fmi2ValueReference)v;
    *end = e;
    return 0;
}

/* Parse "1,2,5" (or "") into a newly allocated array; returns -1 on error. */
static int parse_vr_list(const char *s, fmi2ValueReference **vrs, size_t *n)
{
    size_t cap = 1;
    const char *p;
    for (p = s; *p; p++)
        if (*p == ',')
            cap++;
    *vrs = calloc(cap, sizeof **vrs);
    *n = 0;
    if (!*vrs)
        return -1;
    p = s;
    while (*p) {
        const char *end;
        if (parse_vr(p, &end, &(*vrs)[*n]) != 0)
            return -1;
        (*n)++;
        if (*end == ',')
            end++;
        else if (*end != '\0')
            return -1;
        p = end;
    }
    return 0;
}

/* Read the guid attribute of <fmiModelDescription> into a new string. */
static char *read_guid(const char *fmu_dir)
{
    char path[PATH_MAX];
    FILE *f;
    char *xml, *start, *end, *guid = NULL;
    long size;

    snprintf(path, sizeof path, "%s/modelDescription.xml", fmu_dir);
    f = fopen(path, "rb");
    if (!f)
        return NULL;
    if (fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 0 ||
        fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        return NULL;
    }
    xml = malloc((size_t)size + 1);
    if (xml && fread(xml, 1, (size_t)size, f) == (size_t)size) {
        xml[size] = '\0';
        start = strstr(xml, "<fmiModelDescription");
        /* " guid=" with the space so that e.g. "xguid=" cannot match */
        start = start ? strstr(start, " guid=\"") : NULL;
        if (start) {
            start += strlen(" guid=\"");
            end = strchr(start, '"');
            if (end) {
                guid = malloc((size_t)(end - start) + 1);
                if (guid) {
                    memcpy(guid, start, (size_t)(end - start));
                    guid[end - start] = '\0';
                }
            }
        }
    }
    free(xml);
    fclose(f);
    return guid;
}

/* Split a CSV line in place; returns the number of fields found. */
static size_t split_csv(char *line, char **fields, size_t max_fields)
{
    size_t n = 0;
    char *p = line;
    while (n < max_fields) {
        fields[n++] = p;
        p = strchr(p, ',');
        if (!p)
            break;
        *p++ = '\0';
    }
    return n;
}

/* ---- the importer -------------------------------------------------------- */

struct fmi2 {
    void *lib;
    fmi2GetVersionTYPE GetVersion;
    fmi2InstantiateTYPE Instantiate;
    fmi2SetupExperimentTYPE SetupExperiment;
    fmi2ComponentFunctionTYPE EnterInitializationMode;
    fmi2ComponentFunctionTYPE ExitInitializationMode;
    fmi2SetRealTYPE SetReal;
    fmi2GetRealTYPE GetReal;
    fmi2DoStepTYPE DoStep;
    fmi2ComponentFunctionTYPE Terminate;
    fmi2FreeInstanceTYPE FreeInstance;
};

static void *load_symbol(void *lib, const char *name)
{
    void *sym;
    dlerror();
    sym = dlsym(lib, name);
    if (!sym)
        fprintf(stderr, "fmu_host: dlsym(%s) failed: %s\n", name, dlerror());
    return sym;
}

/*
 * Assigning dlsym's void * to a function pointer is not ISO C but is what
 * POSIX guarantees to work; memcpy keeps -Wpedantic quiet about it.
 */
#define LOAD(api, field, name)                                                 \
    do {                                                                       \
        void *sym_ = load_symbol((api)->lib, name);                            \
        if (!sym_)                                                             \
            return -1;                                                         \
        memcpy(&(api)->field, &sym_, sizeof sym_);                             \
    } while (0)

static int load_api(struct fmi2 *api, const char *fmu_dir, const char *model_id)
{
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", fmu_dir, model_id);
    api->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!api->lib) {
        fprintf(stderr, "fmu_host: dlopen(%s) failed: %s\n", path, dlerror());
        return -1;
    }
    LOAD(api, GetVersion, "fmi2GetVersion");
    LOAD(api, Instantiate, "fmi2Instantiate");
    LOAD(api, SetupExperiment, "fmi2SetupExperiment");
    LOAD(api, EnterInitializationMode, "fmi2EnterInitializationMode");
    LOAD(api, ExitInitializationMode, "fmi2ExitInitializationMode");
    LOAD(api, SetReal, "fmi2SetReal");
    LOAD(api, GetReal, "fmi2GetReal");
    LOAD(api, DoStep, "fmi2DoStep");
    LOAD(api, Terminate, "fmi2Terminate");
    LOAD(api, FreeInstance, "fmi2FreeInstance");
    return 0;
}

/*
 * Check the status of one call: returns 0 to go on (fmi2OK, or fmi2Warning,
 * which is remembered in *warned) and -1 to stop.
 */
static int check(fmi2Status s, const char *call, double t, int *warned)
{
    if (s == fmi2OK)
        return 0;
    fprintf(stderr, "fmu_host: %s at t = %.17g returned %s\n", call, t,
            status_name(s));
    if (s == fmi2Warning) {
        *warned = 1;
        return 0;
    }
    return -1;
}

struct options {
    const char *fmu_dir, *model_id, *input_csv, *output_csv, *guid;
    fmi2ValueReference *vr_in, *vr_out, *vr_par;
    size_t n_in, n_out, n_par;
    double *par;
    int start_given;
    double start;
};

static int parse_args(int argc, char **argv, struct options *o)
{
    int i, positional = 0;
    memset(o, 0, sizeof *o);
    o->vr_par = calloc((size_t)argc, sizeof *o->vr_par);
    o->par = calloc((size_t)argc, sizeof *o->par);
    if (!o->vr_par || !o->par)
        return -1;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        int has_value = i + 1 < argc;
        if (strcmp(a, "--quiet") == 0) {
            quiet = 1;
        } else if (strcmp(a, "--vr-in") == 0 && has_value) {
            free(o->vr_in);
            if (parse_vr_list(argv[++i], &o->vr_in, &o->n_in) != 0) {
                fprintf(stderr, "fmu_host: bad --vr-in '%s'\n", argv[i]);
                return -1;
            }
        } else if (strcmp(a, "--vr-out") == 0 && has_value) {
            free(o->vr_out);
            if (parse_vr_list(argv[++i], &o->vr_out, &o->n_out) != 0) {
                fprintf(stderr, "fmu_host: bad --vr-out '%s'\n", argv[i]);
                return -1;
            }
        } else if (strcmp(a, "--param") == 0 && has_value) {
            const char *s = argv[++i], *eq;
            if (parse_vr(s, &eq, &o->vr_par[o->n_par]) != 0 || *eq != '=' ||
                parse_double(eq + 1, &o->par[o->n_par]) != 0) {
                fprintf(stderr, "fmu_host: bad --param '%s' (want VR=VALUE)\n",
                        s);
                return -1;
            }
            o->n_par++;
        } else if (strcmp(a, "--start") == 0 && has_value) {
            if (parse_double(argv[++i], &o->start) != 0) {
                fprintf(stderr, "fmu_host: bad --start '%s'\n", argv[i]);
                return -1;
            }
            o->start_given = 1;
        } else if (strcmp(a, "--guid") == 0 && has_value) {
            o->guid = argv[++i];
        } else if (a[0] == '-' && a[1] == '-') {
            fprintf(stderr, "fmu_host: unknown or incomplete option '%s'\n", a);
            return -1;
        } else {
            const char **slot[] = {&o->fmu_dir, &o->model_id, &o->input_csv,
                                   &o->output_csv};
            if (positional >= 4) {
                fprintf(stderr, "fmu_host: unexpected argument '%s'\n", a);
                return -1;
            }
            *slot[positional++] = a;
        }
    }
    if (positional != 4)
        return -1;
    if (!o->vr_in)
        o->vr_in = calloc(1, sizeof *o->vr_in);
    if (!o->vr_out)
        o->vr_out = calloc(1, sizeof *o->vr_out);
    return (o->vr_in && o->vr_out) ? 0 : -1;
}

/* Run the rows of `in` through the instance; returns an exit code. */
static int simulate(const struct fmi2 *api, fmi2Component c,
                    const struct options *o, FILE *in, FILE *out, int *warned)
{
    char *line = NULL;
    size_t line_cap = 0, line_no = 0, max_fields = o->n_in + 3;
    char **fields = calloc(max_fields, sizeof *fields);
    double *u = calloc(o->n_in + 1, sizeof *u);
    double *y = calloc(o->n_out + 1, sizeof *y);
    int rc = 0;
    size_t i;

    if (!fields || !u || !y) {
        fputs("fmu_host: out of memory\n", stderr);
        rc = EXIT_USAGE;
        goto done;
    }
    fputs("time", out);
    for (i = 0; i < o->n_out; i++)
        fprintf(out, ",%u", o->vr_out[i]);
    fputc('\n', out);

    while (getline(&line, &line_cap, in) != -1) {
        double t, h;
        size_t n;
        line_no++;
        line[strcspn(line, "\r\n")] = '\0';
        if (line[0] == '\0')
            continue;
        n = split_csv(line, fields, max_fields);
        if (parse_double(fields[0], &t) != 0)
            continue; /* header or comment */
        if (n != o->n_in + 2 || parse_double(fields[1], &h) != 0) {
            fprintf(stderr,
                    "fmu_host: %s line %zu: want time,step and %zu input "
                    "value(s)\n",
                    o->input_csv, line_no, o->n_in);
            rc = EXIT_USAGE;
            goto done;
        }
        for (i = 0; i < o->n_in; i++) {
            if (parse_double(fields[i + 2], &u[i]) != 0) {
                fprintf(stderr, "fmu_host: %s line %zu: field %zu is not a "
                                "number\n",
                        o->input_csv, line_no, i + 3);
                rc = EXIT_USAGE;
                goto done;
            }
        }
        if (o->n_in > 0 &&
            check(api->SetReal(c, o->vr_in, o->n_in, u), "fmi2SetReal", t,
                  warned) != 0) {
            rc = EXIT_FMI;
            goto done;
        }
        if (check(api->DoStep(c, t, h, fmi2True), "fmi2DoStep", t, warned) !=
            0) {
            rc = EXIT_FMI;
            goto done;
        }
        if (o->n_out > 0 &&
            check(api->GetReal(c, o->vr_out, o->n_out, y), "fmi2GetReal",
                  t + h, warned) != 0) {
            rc = EXIT_FMI;
            goto done;
        }
        fprintf(out, "%.17g", t + h);
        for (i = 0; i < o->n_out; i++)
            fprintf(out, ",%.17g", y[i]);
        fputc('\n', out);
    }
    if (ferror(in)) {
        fprintf(stderr, "fmu_host: error reading %s\n", o->input_csv);
        rc = EXIT_USAGE;
    }
done:
    free(line);
    free(fields);
    free(u);
    free(y);
    return rc;
}

/* Time of the first data row, or 0 if there is none. */
static double first_time(FILE *in)
{
    char *line = NULL;
    size_t cap = 0;
    double t = 0.0;
    while (getline(&line, &cap, in) != -1) {
        char *comma = strchr(line, ',');
        if (comma)
            *comma = '\0';
        if (parse_double(line, &t) == 0)
            break;
        t = 0.0;
    }
    free(line);
    rewind(in);
    return t;
}

/*
 * Close the output file once (later calls do nothing) and settle the exit
 * code; on success say so on stdout, so a caller can tell a crash while the
 * FMU is unloaded from one during the run.
 */
static int finish_output(FILE **out, const struct options *o, int rc,
                         int warned)
{
    if (!*out)
        return rc;
    if (fclose(*out) != 0 && rc == 0) {
        fprintf(stderr, "fmu_host: error writing %s\n", o->output_csv);
        rc = EXIT_USAGE;
    }
    *out = NULL;
    if (rc == 0 && warned)
        rc = EXIT_WARNING;
    if (rc == 0 || rc == EXIT_WARNING) {
        puts(OUTPUTS_COMPLETE);
        fflush(stdout);
    }
    return rc;
}

int main(int argc, char **argv)
{
    struct options o;
    struct fmi2 api;
    fmi2CallbackFunctions callbacks;
    fmi2Component c = NULL;
    char resources[PATH_MAX], uri[PATH_MAX + 16];
    char *guid_read = NULL;
    FILE *in = NULL, *out = NULL;
    int rc = 0, warned = 0;
    double t0;

    if (parse_args(argc, argv, &o) != 0) {
        usage();
        return EXIT_USAGE;
    }
    if (!o.guid) {
        guid_read = read_guid(o.fmu_dir);
        if (!guid_read) {
            fprintf(stderr, "fmu_host: no guid in %s/modelDescription.xml\n",
                    o.fmu_dir);
            return EXIT_USAGE;
        }
        o.guid = guid_read;
    }
    {
        char rel[PATH_MAX];
        snprintf(rel, sizeof rel, "%s/resources", o.fmu_dir);
        if (!realpath(rel, resources)) {
            fprintf(stderr, "fmu_host: %s: %s\n", rel, strerror(errno));
            return EXIT_USAGE;
        }
        snprintf(uri, sizeof uri, "file://%s", resources);
    }
    in = fopen(o.input_csv, "r");
    if (!in) {
        fprintf(stderr, "fmu_host: %s: %s\n", o.input_csv, strerror(errno));
        return EXIT_USAGE;
    }
    out = fopen(o.output_csv, "w");
    if (!out) {
        fprintf(stderr, "fmu_host: %s: %s\n", o.output_csv, strerror(errno));
        fclose(in);
        return EXIT_USAGE;
    }
    t0 = o.start_given ? o.start : first_time(in);

    memset(&api, 0, sizeof api);
    if (load_api(&api, o.fmu_dir, o.model_id) != 0) {
        rc = EXIT_LOAD;
        goto close_files;
    }
    if (strcmp(api.GetVersion(), "2.0") != 0) {
        fprintf(stderr, "fmu_host: fmi2GetVersion() = '%s', want '2.0'\n",
                api.GetVersion());
        rc = EXIT_LOAD;
        goto unload;
    }

    callbacks.logger = logger;
    callbacks.allocateMemory = allocate_memory;
    callbacks.freeMemory = free;
    callbacks.stepFinished = NULL;
    callbacks.componentEnvironment = NULL;
    c = api.Instantiate(o.model_id, fmi2CoSimulation, o.guid, uri, &callbacks,
                        fmi2False, fmi2True);
    if (!c) {
        fprintf(stderr, "fmu_host: fmi2Instantiate returned NULL\n");
        rc = EXIT_FMI;
        goto unload;
    }
    if (check(api.SetupExperiment(c, fmi2False, 0.0, t0, fmi2False, 0.0),
              "fmi2SetupExperiment", t0, &warned) != 0 ||
        (o.n_par > 0 &&
         check(api.SetReal(c, o.vr_par, o.n_par, o.par), "fmi2SetReal(params)",
               t0, &warned) != 0) ||
        check(api.EnterInitializationMode(c), "fmi2EnterInitializationMode",
              t0, &warned) != 0 ||
        check(api.ExitInitializationMode(c), "fmi2ExitInitializationMode", t0,
              &warned) != 0) {
        rc = EXIT_FMI;
        goto free_instance;
    }
    rc = simulate(&api, c, &o, in, out, &warned);
    if (rc == 0 &&
        check(api.Terminate(c), "fmi2Terminate", t0, &warned) != 0)
        rc = EXIT_FMI;
free_instance:
    /*
     * Close the outputs before the FMU is freed and unloaded: pythonfmu
     * finalises its embedded interpreter when the library goes away, and a
     * crash there (seen with extension modules such as scipy) must neither
     * lose the results nor hide that they were complete.
     */
    rc = finish_output(&out, &o, rc, warned);
    api.FreeInstance(c);
unload:
    rc = finish_output(&out, &o, rc, warned);
    dlclose(api.lib);
close_files:
    rc = finish_output(&out, &o, rc, warned);
    fclose(in);
    free(guid_read);
    free(o.vr_in);
    free(o.vr_out);
    free(o.vr_par);
    free(o.par);
    return rc;
}
