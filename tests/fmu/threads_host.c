/*
 * threads_host -- a C FMI 2.0 host that steps instances of one FMU from several threads.
 *
 *   threads_host FMU_DIR MODEL_ID GUID STEP VR_X VR_V VR_F INPUTS OUTPUTS
 *
 * INPUTS has one line per step: "xA vA xB vB xC vC". Three instances of the FMU:
 * A and B are stepped at the same time by two threads of their own (each its whole
 * run); C is stepped by a new thread for every step (created, joined), as a host
 * with a pool of short-lived workers would. OUTPUTS gets one line per step:
 * "FA FB FC" (%.17g). Exit 0 when every call returned fmi2OK, 3 otherwise.
 */
#define _POSIX_C_SOURCE 200809L

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_host.h"

static double h;
static fmi2ValueReference vr_in[2], vr_f;
static long n_steps;
static double *in;    /* n_steps x 6 */
static double *out;   /* n_steps x 3 */
static int failed;

static void one_step(fmi2Component c, int which, long k)
{
    const double *u = in + 6 * k + 2 * which;
    if (set_real(c, vr_in, 2, u) != fmi2OK || do_step(c, k * h, h, 1) != fmi2OK ||
        get_real(c, &vr_f, 1, out + 3 * k + which) != fmi2OK)
        failed = 1;
}

typedef struct { fmi2Component c; int which; long k; } Job;

static void *whole_run(void *arg)
{
    Job *j = arg;
    for (long k = 0; k < n_steps; k++)
        one_step(j->c, j->which, k);
    return NULL;
}

static void *single_step(void *arg)
{
    Job *j = arg;
    one_step(j->c, j->which, j->k);
    return NULL;
}

int main(int argc, char **argv)
{
    if (argc != 10) {
        fprintf(stderr, "usage: threads_host FMU_DIR MODEL_ID GUID STEP VR_X VR_V VR_F IN OUT\n");
        return 1;
    }
    char path[4096], uri[4200];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", argv[1], argv[2]);
    void *lib = fmi2_load(path);
    h = atof(argv[4]);
    vr_in[0] = (unsigned)atol(argv[5]);
    vr_in[1] = (unsigned)atol(argv[6]);
    vr_f = (unsigned)atol(argv[7]);

    FILE *f = fopen(argv[8], "r");
    if (!f)
        return 1;
    size_t cap = 1024;
    in = malloc(cap * 6 * sizeof *in);
    double row[6];
    while (fscanf(f, "%lf %lf %lf %lf %lf %lf", &row[0], &row[1], &row[2], &row[3], &row[4],
                  &row[5]) == 6) {
        if ((size_t)n_steps == cap)
            in = realloc(in, (cap *= 2) * 6 * sizeof *in);
        memcpy(in + 6 * n_steps++, row, sizeof row);
    }
    fclose(f);
    out = calloc((size_t)n_steps * 3, sizeof *out);

    static Callbacks cb = {logger, calloc, free, NULL, NULL};
    snprintf(uri, sizeof uri, "file://%s/resources", argv[1]);
    fmi2Component c[3];
    const char *names[3] = {"A", "B", "C"};
    for (int i = 0; i < 3; i++) {
        c[i] = instantiate(names[i], 1, argv[3], uri, &cb, 0, 0);
        if (!c[i] || setup(c[i], 0, 0.0, 0.0, 0, 0.0) != fmi2OK || enter(c[i]) != fmi2OK ||
            exit_(c[i]) != fmi2OK) {
            fprintf(stderr, "threads_host: instance %s could not be set up\n", names[i]);
            return 3;
        }
    }
    pthread_t ta, tb;
    Job ja = {c[0], 0, 0}, jb = {c[1], 1, 0};
    pthread_create(&ta, NULL, whole_run, &ja);
    pthread_create(&tb, NULL, whole_run, &jb);
    for (long k = 0; k < n_steps; k++) { /* meanwhile: C, one fresh thread per step */
        pthread_t tc;
        Job jc = {c[2], 2, k};
        pthread_create(&tc, NULL, single_step, &jc);
        pthread_join(tc, NULL);
    }
    pthread_join(ta, NULL);
    pthread_join(tb, NULL);

    f = fopen(argv[9], "w");
    for (long k = 0; k < n_steps; k++)
        fprintf(f, "%.17g %.17g %.17g\n", out[3 * k], out[3 * k + 1], out[3 * k + 2]);
    fclose(f);
    for (int i = 0; i < 3; i++) {
        terminate(c[i]);
        free_instance(c[i]);
    }
    dlclose(lib);
    return failed ? 3 : 0;
}
