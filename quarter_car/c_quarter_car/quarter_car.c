/*
 * Quarter car with tire lift-off as an FMI 2.0 co-simulation FMU, written
 * directly in C (no FMI headers, no other library than libm).
 *
 * Same variables, units and results as the Python unit
 * quarter_car.quarter_car.QuarterCar, with the same integration scheme
 * (quarter_car/switched.py):
 *
 *   m_s ddz_s = -k_s x - c_s v - F
 *   m_u ddz_u =  k_s x + c_s v + F + T,   T = max(-W, k_t (z_r - z_u) + c_t (dz_r - dz_u))
 *
 * x = z_s - z_u, v = dx/dt, W = (m_s + m_u) g. F and dz_r are held over a
 * step, the road height is extrapolated as z_r + dz_r tau. In contact and in
 * the air the augmented system d/dt [y; u] = [[A, B], [0, 0]] [y; u],
 * y = [z_s, z_u, dz_s, dz_u, r], u = [F, dz_r, 1], is linear: a step is
 * expm(M h) (scaling and squaring of a degree-16 Taylor polynomial). When the
 * end state contradicts the mode, the sign change of the would-be tire force
 * g = W + k_t (r - z_u) + c_t (dz_r - dz_u) is located by Illinois regula
 * falsi on the exact flow (Taylor series on the state), the mode is switched
 * there and the rest of the step is propagated.
 */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- FMI 2.0 types (declared here, no external headers) ------------------ */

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

#define fmi2True 1
#define fmi2False 0

typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum {
    fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated
} fmi2StatusKind;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String,
                                   fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);

typedef struct {
    const fmi2CallbackLogger logger;
    const fmi2CallbackAllocateMemory allocateMemory;
    const fmi2CallbackFreeMemory freeMemory;
    const fmi2StepFinished stepFinished;
    const fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define EXPORT __attribute__((visibility("default")))

/* ---- model constants ------------------------------------------------------ */

#define GUID "{8c4a2f0e-5b1d-4e7a-9c3f-2d6b8a1e4f70}"
#define G_N 9.80665

#define NQ 2
#define NW 1
#define NA 1
#define NY 5 /* z_s, z_u, dz_s, dz_u, r */
#define NU 3 /* F, dz_r, 1 */
#define NAUG 8

#define EXPM_DEGREE 16
#define EVENT_MAX_ITER 60
#define EVENT_TTOL 1e-7
#define EVENT_GTOL 1e-9
#define MAX_SWITCHES 8
/* work bounds of one step, as quarter_car.switched */
#define MAX_SUBSTEPS 100000
#define MAX_PIECES 10000
/* doStep's current time must be the unit's time to this (relative, floor 1 s): rounding of
   t0 + k h against a sum of steps stays far below it */
#define TIME_TOL 1e-9

/* value references: parameters, inputs, outputs in declaration order */
enum {
    VR_M_S, VR_M_U, VR_K_S, VR_C_S, VR_K_T, VR_C_T, VR_Z_S0, VR_Z_U0, VR_H_MAX,
    N_PAR
};
enum { VR_Z_R = N_PAR, VR_DZ_R, VR_F, VR_IN_END };
enum { VR_X = VR_IN_END, VR_V, VR_A_S, VR_F_TIRE, VR_TRAVEL, VR_ZS, VR_ZU, VR_DZS, N_VR };
#define N_IN (VR_IN_END - N_PAR)
#define N_OUT (N_VR - VR_IN_END)

static const char *VR_NAMES[N_VR] = {
    "m_s", "m_u", "k_s", "c_s", "k_t", "c_t", "z_s0", "z_u0", "h_max",
    "z_r", "dz_r", "F",
    "x", "v", "a_s", "F_tire_dyn", "travel", "z_s", "z_u", "dz_s"};

/* golden car, internal damper off (quarter_car.quarter_car.PRESETS["golden_car"]) */
static const double PAR_DEFAULT[N_PAR] = {
    250.0, 37.5, 15825.0, 0.0, 163250.0, 0.0, 0.0, 0.0, 1.0e-3};

typedef enum { ST_INSTANTIATED, ST_INIT, ST_STEP, ST_TERMINATED, ST_ERROR } Phase;

/* Everything get/set FMU state saves. */
typedef struct {
    double par[N_PAR];
    double in[N_IN];
    double out[N_OUT];
    double y[NY];
    double t;
    long switches;
    int dirty; /* inputs set since the outputs were computed */
    Phase phase;
} State;

typedef struct {
    State s;
    /* derived from the parameters (rebuilt when leaving initialization) */
    double W;
    double rows[2][NY][NAUG]; /* [flight, contact] */
    double rate[2];
    double h_cache;
    double phi[2][NY][NAUG];
    int have_cache;
    double start_time;
    const fmi2CallbackFunctions *cb;
    char *name;
    int logging;
} Comp;

static void logmsg(Comp *c, fmi2Status status, const char *fmt, ...) {
    char buf[512];
    va_list ap;
    if (!c || !c->cb || !c->cb->logger) return;
    if (status == fmi2OK && !c->logging) return;
    char msg[1024];
    size_t i, j;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    /* The message is the logger's format string: hosts that do not read the
       variadic arguments (Python's ctypes callbacks) still see the text, and
       a '%' in it is escaped so that printf-style loggers print it as is. */
    for (i = 0, j = 0; buf[i] && j + 2 < sizeof msg; i++) {
        if (buf[i] == '%') msg[j++] = '%';
        msg[j++] = buf[i];
    }
    msg[j] = '\0';
    c->cb->logger(c->cb->componentEnvironment, c->name, status,
                  status == fmi2OK ? "logAll" : "logStatusError", msg);
}

/* ---- linear algebra (same operation order as quarter_car/switched.py) ----- */

static void mat_mul(int n, double A[NAUG][NAUG], double B[NAUG][NAUG], double out[NAUG][NAUG]) {
    int i, j, k;
    for (i = 0; i < n; i++) {
        double acc[NAUG];
        for (j = 0; j < n; j++) acc[j] = 0.0;
        for (k = 0; k < n; k++) {
            double a = A[i][k];
            if (a != 0.0)
                for (j = 0; j < n; j++) acc[j] += a * B[k][j];
        }
        for (j = 0; j < n; j++) out[i][j] = acc[j];
    }
}

static void expm(double M[NAUG][NAUG], double E[NAUG][NAUG]) {
    const int n = NAUG;
    double A[NAUG][NAUG], AE[NAUG][NAUG], T[NAUG][NAUG];
    double norm = 0.0, scale;
    int i, j, k, s = 0;
    for (i = 0; i < n; i++) {
        double srow = 0.0;
        for (j = 0; j < n; j++) srow += fabs(M[i][j]);
        if (srow > norm) norm = srow;
    }
    while (norm > 0.5) {
        norm *= 0.5;
        s++;
    }
    scale = ldexp(1.0, -s);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            A[i][j] = M[i][j] * scale;
            E[i][j] = (i == j) ? 1.0 : 0.0;
        }
    for (k = EXPM_DEGREE; k > 0; k--) {
        double inv = 1.0 / k;
        mat_mul(n, A, E, AE);
        for (i = 0; i < n; i++)
            for (j = 0; j < n; j++) E[i][j] = ((i == j) ? 1.0 : 0.0) + AE[i][j] * inv;
    }
    for (k = 0; k < s; k++) {
        mat_mul(n, E, E, T);
        memcpy(E, T, sizeof T);
    }
}

static int taylor_degree(double x) {
    int K = 1;
    double term = x * x / 2.0;
    while (term >= 1e-18 && K < EXPM_DEGREE) {
        K++;
        term *= x / (K + 1);
    }
    return K;
}

static double dot(const double *row, const double *v, int n) {
    double acc = 0.0;
    int j;
    for (j = 0; j < n; j++) acc += row[j] * v[j];
    return acc;
}

/* ---- the vehicle ------------------------------------------------------------ */

/* Rows of [A_m, B_m] for mode (bit 0: tire in contact), as ContactSystem.rows. */
static void build_rows(Comp *c, int mode) {
    const double *p = c->s.par;
    const double m[NQ] = {p[VR_M_S], p[VR_M_U]};
    const double S[NQ] = {1.0, -1.0}; /* deflection of spring, damper and absorber */
    double K[NQ][NQ], C[NQ][NQ];
    double(*rows)[NAUG] = c->rows[mode];
    int i, j;
    for (i = 0; i < NQ; i++)
        for (j = 0; j < NQ; j++) {
            K[i][j] = 0.0 + p[VR_K_S] * S[i] * S[j];
            C[i][j] = 0.0 + p[VR_C_S] * S[i] * S[j];
        }
    memset(rows, 0, sizeof c->rows[mode]);
    for (i = 0; i < NQ; i++) rows[i][NQ + i] = 1.0;
    for (i = 0; i < NQ; i++) {
        double f[NAUG];
        double inv_m = 1.0 / m[i];
        for (j = 0; j < NAUG; j++) f[j] = 0.0;
        for (j = 0; j < NQ; j++) {
            f[j] = -K[i][j];
            f[NQ + j] = -C[i][j];
        }
        f[NY + 0] = -S[i];
        if (i == 1) { /* the tire acts on the wheel */
            if (mode & 1) {
                f[i] = f[i] + (-p[VR_K_T]);
                f[NQ + i] = f[NQ + i] + (-p[VR_C_T]);
                f[2 * NQ + 0] = p[VR_K_T];
                f[NY + NA + 0] = p[VR_C_T];
            } else {
                f[NY + NA + NW] = -c->W;
            }
        }
        for (j = 0; j < NAUG; j++) rows[NQ + i][j] = f[j] * inv_m;
    }
    rows[2 * NQ][NY + NA + 0] = 1.0;
    {
        double kmax = 0.0, cmax = 0.0;
        for (i = 0; i < NQ; i++) {
            double ks = 0.0, cs = 0.0;
            for (j = 0; j < NQ; j++) ks += fabs(rows[NQ + i][j]);
            ks += fabs(rows[NQ + i][2 * NQ]);
            for (j = 0; j < NQ; j++) cs += fabs(rows[NQ + i][NQ + j]);
            if (ks > kmax) kmax = ks;
            if (cs > cmax) cmax = cs;
        }
        c->rate[mode] = sqrt(kmax) + cmax;
    }
}

static void build_phi(Comp *c, double h) {
    int mode, i, j;
    for (mode = 0; mode < 2; mode++) {
        double M[NAUG][NAUG], E[NAUG][NAUG];
        for (i = 0; i < NAUG; i++)
            for (j = 0; j < NAUG; j++) M[i][j] = (i < NY) ? c->rows[mode][i][j] * h : 0.0;
        expm(M, E);
        for (i = 0; i < NY; i++)
            for (j = 0; j < NAUG; j++) c->phi[mode][i][j] = E[i][j];
    }
    c->h_cache = h;
    c->have_cache = 1;
}

static double gfun(const Comp *c, const double *y, const double *u) {
    return c->W + c->s.par[VR_K_T] * (y[4] - y[1]) + c->s.par[VR_C_T] * (u[1] - y[3]);
}

static int wrong(double g, int mode) { return (mode & 1) ? (g < 0.0) : (g > 0.0); }

/* Exact flow over tau: Taylor polynomial on the state, pieces with rate tau / p <= 1/2. */
static void flow(const Comp *c, int mode, const double *y, const double *u, double tau,
                 double *out) {
    double x = c->rate[mode] * tau, hp, v[NAUG], w[NAUG], wn[NY];
    int p = 1, K, piece, k, i;
    /* the fewest p with x / p <= 1/2; setup() bounds it by MAX_PIECES */
    if (x > 0.5) p = (int)ceil(2.0 * x);
    hp = tau / p;
    K = taylor_degree(x / p);
    for (i = 0; i < NY; i++) out[i] = y[i];
    for (piece = 0; piece < p; piece++) {
        for (i = 0; i < NY; i++) v[i] = out[i];
        for (i = 0; i < NU; i++) v[NY + i] = u[i];
        memcpy(w, v, sizeof v);
        for (k = K; k > 0; k--) {
            double cc = hp / k;
            for (i = 0; i < NY; i++) wn[i] = v[i] + cc * dot(c->rows[mode][i], w, NAUG);
            for (i = 0; i < NY; i++) w[i] = wn[i];
        }
        for (i = 0; i < NY; i++) out[i] = w[i];
    }
}

static double locate(const Comp *c, int mode, const double *y0, const double *u, double span,
                     double ga, double gb) {
    double a = 0.0, b = span, cpt = span, yc[NY];
    double ttol = EVENT_TTOL * span, gtol = EVENT_GTOL * c->W;
    int side = 0, it;
    for (it = 0; it < EVENT_MAX_ITER; it++) {
        double gc;
        cpt = b - gb * (b - a) / (gb - ga);
        if (!(a < cpt && cpt < b)) cpt = 0.5 * (a + b);
        flow(c, mode, y0, u, cpt, yc);
        gc = gfun(c, yc, u);
        if (fabs(gc) <= gtol) break;
        if (wrong(gc, mode)) {
            b = cpt;
            gb = gc;
            if (side == -1) ga *= 0.5;
            side = -1;
        } else {
            a = cpt;
            ga = gc;
            if (side == 1) gb *= 0.5;
            side = 1;
        }
        if (b - a <= ttol) {
            cpt = a;
            break;
        }
    }
    return cpt;
}

static int substep(Comp *c, double *y, const double *u, double h) {
    double v[NAUG], y1[NY], y0[NY], remaining = h;
    int mode = (gfun(c, y, u) >= 0.0) ? 1 : 0, switches = 0, i;
    if (!c->have_cache || c->h_cache != h) build_phi(c, h);
    for (i = 0; i < NY; i++) v[i] = y[i];
    for (i = 0; i < NU; i++) v[NY + i] = u[i];
    for (i = 0; i < NY; i++) y1[i] = dot(c->phi[mode][i], v, NAUG);
    if (!wrong(gfun(c, y1, u), mode)) {
        memcpy(y, y1, sizeof y1);
        return 0;
    }
    memcpy(y0, y, sizeof y0);
    for (;;) {
        /* earliest crossing (one tire) */
        double tau, ga = gfun(c, y0, u), gb = gfun(c, y1, u);
        if (wrong(ga, mode) || ga == 0.0)
            tau = 0.0;
        else
            tau = locate(c, mode, y0, u, remaining, ga, gb);
        if (tau > 0.0) {
            double yt[NY];
            flow(c, mode, y0, u, tau, yt);
            memcpy(y0, yt, sizeof yt);
        }
        remaining -= tau;
        mode ^= 1;
        switches++;
        if (remaining > 0.0)
            flow(c, mode, y0, u, remaining, y1);
        else
            memcpy(y1, y0, sizeof y0);
        if (remaining <= 0.0 || switches >= MAX_SWITCHES || !wrong(gfun(c, y1, u), mode)) break;
    }
    memcpy(y, y1, sizeof y1);
    return switches;
}

/* Substeps of h (no more than MAX_SUBSTEPS), or -1 beyond the bound. */
static int advance(Comp *c, double *y, const double *u, double h) {
    int n = 1, k, switches = 0;
    double hs;
    if (h > c->s.par[VR_H_MAX]) {
        double nf = ceil(h / c->s.par[VR_H_MAX] * (1.0 - 1e-12));
        if (!(nf <= MAX_SUBSTEPS)) return -1; /* also for inf: never cast to int */
        n = (int)nf;
    }
    hs = h / n;
    for (k = 0; k < n; k++) switches += substep(c, y, u, hs);
    return switches;
}

/* Outputs from the state and (z_r, dz_r, F), as QuarterCar._outputs. */
static void outputs(Comp *c, double z_r, double dz_r, double F) {
    const double *p = c->s.par, *y = c->s.y;
    double x = y[0] - y[1];
    double v = y[2] - y[3];
    double T = p[VR_K_T] * (z_r - y[1]) + p[VR_C_T] * (dz_r - y[3]);
    double *o = c->s.out;
    o[0] = x;
    o[1] = v;
    o[2] = (-p[VR_K_S] * x - p[VR_C_S] * v - F) / p[VR_M_S];
    o[3] = (T > -c->W) ? T : -c->W;
    o[4] = x;
    o[5] = y[0];
    o[6] = y[1];
    o[7] = y[2];
    c->s.dirty = 0;
}

static void evaluate(Comp *c) { outputs(c, c->s.in[0], c->s.in[1], c->s.in[2]); }

static int setup(Comp *c) {
    const double *p = c->s.par;
    static const int positive[] = {VR_M_S, VR_M_U, VR_K_T, VR_H_MAX};
    static const int nonneg[] = {VR_K_S, VR_C_S, VR_C_T};
    size_t i;
    for (i = 0; i < sizeof positive / sizeof positive[0]; i++)
        if (!(p[positive[i]] > 0.0) || !isfinite(p[positive[i]])) {
            logmsg(c, fmi2Error, "%s = %g: must be > 0", VR_NAMES[positive[i]], p[positive[i]]);
            return 0;
        }
    for (i = 0; i < sizeof nonneg / sizeof nonneg[0]; i++)
        if (!(p[nonneg[i]] >= 0.0) || !isfinite(p[nonneg[i]])) {
            logmsg(c, fmi2Error, "%s = %g: must be >= 0", VR_NAMES[nonneg[i]], p[nonneg[i]]);
            return 0;
        }
    c->W = (p[VR_M_S] + p[VR_M_U]) * G_N;
    build_rows(c, 0);
    build_rows(c, 1);
    { /* the contact mode is the stiffest: it bounds the pieces of any flow over a substep */
        double pieces = ceil(2.0 * c->rate[1] * p[VR_H_MAX]);
        if (!(pieces <= MAX_PIECES)) {
            logmsg(c, fmi2Error, "masses [%g, %g] kg with h_max = %g s: the fastest mode "
                   "(%.3g 1/s) needs %.3g Taylor pieces per substep (at most %d); use "
                   "realistic masses or a shorter h_max", p[VR_M_S], p[VR_M_U], p[VR_H_MAX],
                   c->rate[1], pieces, MAX_PIECES);
            return 0;
        }
    }
    c->have_cache = 0;
    c->s.y[0] = p[VR_Z_S0];
    c->s.y[1] = p[VR_Z_U0];
    c->s.y[2] = 0.0;
    c->s.y[3] = 0.0;
    c->s.y[4] = c->s.in[0];
    c->s.switches = 0;
    c->s.t = c->start_time;
    evaluate(c);
    return 1;
}

static void defaults(Comp *c) {
    memset(&c->s, 0, sizeof c->s);
    memcpy(c->s.par, PAR_DEFAULT, sizeof PAR_DEFAULT);
    c->s.phase = ST_INSTANTIATED;
    c->start_time = 0.0;
    c->W = (PAR_DEFAULT[VR_M_S] + PAR_DEFAULT[VR_M_U]) * G_N;
    evaluate(c);
}

/* ---- FMI 2.0 API ---------------------------------------------------------- */

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n,
                                      const fmi2String categories[]) {
    (void)n;
    (void)categories;
    if (!comp) return fmi2Error;
    ((Comp *)comp)->logging = loggingOn;
    return fmi2OK;
}

EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                     fmi2String fmuGUID, fmi2String fmuResourceLocation,
                                     const fmi2CallbackFunctions *functions,
                                     fmi2Boolean visible, fmi2Boolean loggingOn) {
    Comp *c;
    (void)fmuResourceLocation;
    (void)visible;
    if (fmuType != fmi2CoSimulation) return NULL;
    if (!fmuGUID || strcmp(fmuGUID, GUID) != 0) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                              "logStatusError", "GUID %s does not match %s",
                              fmuGUID ? fmuGUID : "(null)", GUID);
        return NULL;
    }
    c = (Comp *)calloc(1, sizeof(Comp));
    if (!c) return NULL;
    c->cb = functions;
    c->logging = loggingOn;
    c->name = (char *)malloc(strlen(instanceName ? instanceName : "") + 1);
    if (!c->name) {
        free(c);
        return NULL;
    }
    strcpy(c->name, instanceName ? instanceName : "");
    defaults(c);
    return c;
}

EXPORT void fmi2FreeInstance(fmi2Component comp) {
    Comp *c = (Comp *)comp;
    if (!c) return;
    free(c->name);
    free(c);
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                                      fmi2Real tolerance, fmi2Real startTime,
                                      fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Comp *c = (Comp *)comp;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!c || c->s.phase != ST_INSTANTIATED) return fmi2Error;
    c->start_time = startTime;
    c->s.t = startTime;
    return fmi2OK;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Comp *c = (Comp *)comp;
    if (!c || c->s.phase != ST_INSTANTIATED) return fmi2Error;
    c->s.phase = ST_INIT;
    return fmi2OK;
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Comp *c = (Comp *)comp;
    if (!c || c->s.phase != ST_INIT) return fmi2Error;
    if (!setup(c)) {
        c->s.phase = ST_ERROR;
        return fmi2Error;
    }
    c->s.phase = ST_STEP;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Terminate(fmi2Component comp) {
    Comp *c = (Comp *)comp;
    if (!c) return fmi2Error;
    c->s.phase = ST_TERMINATED;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Reset(fmi2Component comp) {
    Comp *c = (Comp *)comp;
    if (!c) return fmi2Error;
    defaults(c);
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                              fmi2Real value[]) {
    Comp *c = (Comp *)comp;
    size_t i;
    if (!c) return fmi2Error;
    if (nvr && c->s.dirty) evaluate(c);
    for (i = 0; i < nvr; i++) {
        fmi2ValueReference r = vr[i];
        if (r < N_PAR)
            value[i] = c->s.par[r];
        else if (r < VR_IN_END)
            value[i] = c->s.in[r - N_PAR];
        else if (r < N_VR)
            value[i] = c->s.out[r - VR_IN_END];
        else {
            logmsg(c, fmi2Error, "fmi2GetReal: unknown value reference %u", r);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                              const fmi2Real value[]) {
    Comp *c = (Comp *)comp;
    size_t i;
    if (!c) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        fmi2ValueReference r = vr[i];
        if (r < N_PAR) {
            if (c->s.phase != ST_INSTANTIATED && c->s.phase != ST_INIT) {
                logmsg(c, fmi2Error, "%s is a fixed parameter: it cannot be set after "
                       "initialization", VR_NAMES[r]);
                return fmi2Error;
            }
            c->s.par[r] = value[i];
        } else if (r < VR_IN_END) {
            if (!isfinite(value[i])) {
                logmsg(c, fmi2Error, "%s = %g at t = %g s: must be finite [input]", VR_NAMES[r],
                       value[i], c->s.t);
                return fmi2Error;
            }
            c->s.in[r - N_PAR] = value[i];
            c->s.dirty = 1;
        } else {
            logmsg(c, fmi2Error, "fmi2SetReal: value reference %u is not a parameter or input",
                   r);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h,
                             fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Comp *c = (Comp *)comp;
    double y[NY], u[NU];
    int i, switches;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!c || c->s.phase != ST_STEP) return fmi2Error;
    if (!(h > 0.0) || !isfinite(h)) {
        logmsg(c, fmi2Error, "step h = %g s at t = %g s: must be > 0", h, t);
        return fmi2Error;
    }
    if (!(fabs(t - c->s.t) <= TIME_TOL * fmax(1.0, fabs(c->s.t)))) {
        logmsg(c, fmi2Error, "fmi2DoStep at t = %.17g s, but the unit is at t = %.17g s: a "
               "step starts where the last one ended (go back with fmi2SetFMUstate)", t,
               c->s.t);
        return fmi2Error;
    }
    for (i = 0; i < NY - 1; i++) y[i] = c->s.y[i];
    y[4] = c->s.in[0];
    u[0] = c->s.in[2];
    u[1] = c->s.in[1];
    u[2] = 1.0;
    switches = advance(c, y, u, h);
    if (switches < 0) {
        logmsg(c, fmi2Error, "at t = %g s: step h = %g s needs %.3g substeps of h_max = %g s "
               "(at most %d per step): use a shorter communication step or a longer h_max",
               t, h, ceil(h / c->s.par[VR_H_MAX] * (1.0 - 1e-12)), c->s.par[VR_H_MAX],
               MAX_SUBSTEPS);
        return fmi2Error;
    }
    for (i = 0; i < NY - 1; i++)
        if (!isfinite(y[i])) {
            logmsg(c, fmi2Error, "non-finite vehicle state at t = %g s (step h = %g s)", t + h, h);
            return fmi2Error;
        }
    memcpy(c->s.y, y, sizeof y);
    c->s.switches += switches;
    c->s.t = t + h;
    outputs(c, y[4], u[1], u[0]);
    return fmi2OK;
}

EXPORT fmi2Status fmi2CancelStep(fmi2Component comp) {
    (void)comp;
    return fmi2Error;
}

EXPORT fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    (void)comp;
    (void)s;
    (void)value;
    return fmi2Error;
}

EXPORT fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s,
                                    fmi2Real *value) {
    Comp *c = (Comp *)comp;
    if (!c || s != fmi2LastSuccessfulTime) return fmi2Error;
    *value = c->s.t;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s,
                                       fmi2Integer *value) {
    (void)comp;
    (void)s;
    (void)value;
    return fmi2Error;
}

EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s,
                                       fmi2Boolean *value) {
    Comp *c = (Comp *)comp;
    if (!c || s != fmi2Terminated) return fmi2Error;
    *value = fmi2False;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s,
                                      fmi2String *value) {
    (void)comp;
    (void)s;
    (void)value;
    return fmi2Error;
}

/* No Integer, Boolean or String variables: only empty requests succeed. */
EXPORT fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                 fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return (comp && nvr == 0) ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                 fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return (comp && nvr == 0) ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                fmi2String value[]) {
    (void)vr;
    (void)value;
    return (comp && nvr == 0) ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                 const fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return (comp && nvr == 0) ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                 const fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return (comp && nvr == 0) ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                const fmi2String value[]) {
    (void)vr;
    (void)value;
    return (comp && nvr == 0) ? fmi2OK : fmi2Error;
}

/* ---- FMU state ------------------------------------------------------------ */

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    Comp *c = (Comp *)comp;
    State *s;
    if (!c || !FMUstate) return fmi2Error;
    s = (State *)*FMUstate;
    if (!s) {
        s = (State *)malloc(sizeof(State));
        if (!s) return fmi2Error;
        *FMUstate = s;
    }
    *s = c->s;
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate FMUstate) {
    Comp *c = (Comp *)comp;
    State *s = (State *)FMUstate;
    int rebuild;
    if (!c || !s) return fmi2Error;
    rebuild = memcmp(c->s.par, s->par, sizeof s->par) != 0;
    c->s = *s;
    if (rebuild && c->s.phase == ST_STEP) {
        /* parameters belong to the state: rebuild what is derived from them */
        State keep = c->s;
        if (!setup(c)) return fmi2Error;
        c->s = keep;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    (void)comp;
    if (!FMUstate) return fmi2Error;
    free(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

#define STATE_MAGIC 0x51434152u /* "QCAR" */

EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate FMUstate,
                                             size_t *size) {
    (void)comp;
    (void)FMUstate;
    *size = sizeof(unsigned) + sizeof(State);
    return fmi2OK;
}

EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate FMUstate,
                                        fmi2Byte serializedState[], size_t size) {
    unsigned magic = STATE_MAGIC;
    (void)comp;
    if (!FMUstate || size < sizeof magic + sizeof(State)) return fmi2Error;
    memcpy(serializedState, &magic, sizeof magic);
    memcpy(serializedState + sizeof magic, FMUstate, sizeof(State));
    return fmi2OK;
}

EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serializedState[],
                                          size_t size, fmi2FMUstate *FMUstate) {
    unsigned magic;
    State *s;
    Comp *c = (Comp *)comp;
    if (!FMUstate || size != sizeof magic + sizeof(State)) {
        logmsg(c, fmi2Error, "serialized state of %u bytes: expected %u", (unsigned)size,
               (unsigned)(sizeof magic + sizeof(State)));
        return fmi2Error;
    }
    memcpy(&magic, serializedState, sizeof magic);
    if (magic != STATE_MAGIC) {
        logmsg(c, fmi2Error, "serialized state is not a quarter car state");
        return fmi2Error;
    }
    s = (State *)*FMUstate;
    if (!s) {
        s = (State *)malloc(sizeof(State));
        if (!s) return fmi2Error;
        *FMUstate = s;
    }
    memcpy(s, serializedState + sizeof magic, sizeof(State));
    return fmi2OK;
}

/* ---- not supported -------------------------------------------------------- */

EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp,
                                               const fmi2ValueReference vUnknown_ref[],
                                               size_t nUnknown,
                                               const fmi2ValueReference vKnown_ref[],
                                               size_t nKnown, const fmi2Real dvKnown[],
                                               fmi2Real dvUnknown[]) {
    (void)comp;
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return fmi2Error;
}

EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                              size_t nvr, const fmi2Integer order[],
                                              const fmi2Real value[]) {
    (void)comp;
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return fmi2Error;
}

EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp,
                                               const fmi2ValueReference vr[], size_t nvr,
                                               const fmi2Integer order[], fmi2Real value[]) {
    (void)comp;
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return fmi2Error;
}
