/*
 * reload_host -- a C FMI 2.0 host that closes an FMU's binary under a live instance.
 *
 *   reload_host FMU_DIR MODEL_ID GUID STEP VR_X VR_V VR_F N_STEPS [OTHER_DIR OTHER_ID OTHER_GUID]
 *
 * As ecos's loader does for each new instance of an FMU already loaded: instance A is
 * made, the handle it was made with is closed, the binary is loaded again for instance
 * B, and both go on through the new handle (what ecos's calls reach when the binary
 * comes back at its old address). An instance of the OTHER FMU is made first and
 * kept, as ecos makes the system's first component before the absorbers: its copy of
 * pythonfmu's library is then the one the dynamic linker keeps loaded for good (it
 * defines the C++ runtime's unique symbols first), and the FMU under test's copy can
 * be unloaded. Both get x = 0.02 sin(2 pi 2 t), v = its rate, and
 * print "F_A F_B" per step (%.17g). Exit 0 when every call returned fmi2OK, 3 otherwise.
 */
#define _DEFAULT_SOURCE /* MAP_ANONYMOUS */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/mman.h>

#include "fmi2_host.h"

int main(int argc, char **argv)
{
    if (argc != 9 && argc != 12) {
        fprintf(stderr, "usage: reload_host FMU_DIR MODEL_ID GUID STEP VR_X VR_V VR_F N "
                "[OTHER_DIR OTHER_ID OTHER_GUID]\n");
        return 1;
    }
    char path[4096], uri[4200];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", argv[1], argv[2]);
    snprintf(uri, sizeof uri, "file://%s/resources", argv[1]);
    double h = atof(argv[4]);
    fmi2ValueReference vr_in[2] = {(unsigned)atol(argv[5]), (unsigned)atol(argv[6])};
    fmi2ValueReference vr_f = (unsigned)atol(argv[7]);
    long n = atol(argv[8]);
    static Callbacks cb = {logger, calloc, free, NULL, NULL};

    if (argc == 12) {
        char other[4096], other_uri[4200];
        snprintf(other, sizeof other, "%s/binaries/linux64/%s.so", argv[9], argv[10]);
        snprintf(other_uri, sizeof other_uri, "file://%s/resources", argv[9]);
        fmi2_load(other);
        if (!instantiate("other", 1, argv[11], other_uri, &cb, 0, 0)) {
            fprintf(stderr, "reload_host: the other FMU could not be instantiated\n");
            return 3;
        }
    }
    void *lib = fmi2_load(path);
    fmi2Component a = instantiate("A", 1, argv[3], uri, &cb, 0, 0);
    dlclose(lib); /* the handle A was made with */
    /* Memory mapped in the meantime (ecos loads the system's other FMUs here) takes the
     * addresses it left, so that the binary does not simply come back where it was. */
    for (int k = 0; k < 64; k++)
        mmap(NULL, 16384, PROT_READ, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    lib = fmi2_load(path);
    fmi2Component b = instantiate("B", 1, argv[3], uri, &cb, 0, 0);
    fmi2Component c[2] = {a, b};
    int failed = 0;
    for (int i = 0; i < 2; i++)
        if (!c[i] || setup(c[i], 0, 0.0, 0.0, 0, 0.0) != fmi2OK || enter(c[i]) != fmi2OK ||
            exit_(c[i]) != fmi2OK) {
            fprintf(stderr, "reload_host: instance %c could not be set up\n", "AB"[i]);
            return 3;
        }
    const double w = 2.0 * 3.14159265358979323846 * 2.0;
    for (long k = 0; k < n; k++) {
        double u[2] = {0.02 * sin(w * k * h), 0.02 * w * cos(w * k * h)}, f[2];
        for (int i = 0; i < 2; i++)
            if (set_real(c[i], vr_in, 2, u) != fmi2OK || do_step(c[i], k * h, h, 1) != fmi2OK ||
                get_real(c[i], &vr_f, 1, &f[i]) != fmi2OK)
                failed = 1;
        printf("%.17g %.17g\n", f[0], f[1]);
    }
    for (int i = 0; i < 2; i++) {
        terminate(c[i]);
        free_instance(c[i]);
    }
    dlclose(lib);
    return failed ? 3 : 0;
}
