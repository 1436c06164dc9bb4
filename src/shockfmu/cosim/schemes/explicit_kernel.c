/* Fixed explicit macro steps of order 0 in a plan without algebraic loops, in C.
 *
 * What shockfmu.cosim.schemes.explicit.ExplicitStepper.step does for such a
 * plan (zero-order hold, no ramped pair fed by an earlier unit, no rollback),
 * for a batch of steps, with the FMI calls made from here instead of through
 * ctypes; shockfmu.cosim.schemes.kernel builds the tables and reads the
 * result.  One macro step t -> t + h:
 *
 *   Gauss-Seidel: unit after unit in the graph's order, its inputs
 *     u_i = factor y_J + offset from the buffer as it is now (fmi2SetReal only
 *     if a value changed), fmi2DoStep, fmi2GetReal of its outputs into the
 *     buffer.  Jacobi: every unit's inputs first, then every unit steps.
 *   Then the feed-through pass: in an order in which every unit comes after
 *   the units that feed its feed-through inputs, those inputs are brought to
 *   the buffer's values at t + h and the outputs re-read when one changed.
 *
 * After each step the buffer is copied to a row of the caller's chunk, and
 * for each unit the energy ledger reads, the inputs held over the step and
 * the outputs right after fmi2DoStep go to a row of the "held" table.  The
 * arithmetic is the Python path's (t_k = t0 + k h, t_k + h, factor y +
 * offset), compiled with -ffp-contract=off, so the values are the same bits.
 *
 * Symbols: y_J buffer entry J; u_i input i of a unit; t time [s]; h step [s].
 */

#include <stddef.h>
#include <string.h>

typedef int (*set_real_fn)(void *, const unsigned int *, size_t, const double *);
typedef int (*get_real_fn)(void *, const unsigned int *, size_t, double *);
typedef int (*do_step_fn)(void *, double, double, int);

#define FMI_WARNING 1 /* the largest status a call may return without failing */

enum { CALL_SET_REAL = 1, CALL_DO_STEP = 2, CALL_GET_REAL = 3 };

typedef struct {
    long i;        /* position of the input in the unit's input array */
    long J;        /* position of the source output in the buffer */
    double factor; /* u_i = factor y_J + offset */
    double offset;
} link_t;

typedef struct {
    void *component;
    set_real_fn set_real;
    get_real_fn get_real;
    do_step_fn do_step;
    const unsigned int *in_vr;
    size_t n_in;
    double *inp;
    const unsigned int *out_vr;
    size_t n_out;
    double *out; /* a view into the buffer */
    const link_t *links;
    long n_links;
    const link_t *ft_links; /* the inputs its feed-through outputs depend on */
    long n_ft_links;
    long held; /* position of its inputs, then outputs, in a held row; -1: none */
} unit_t;

typedef struct {
    long n_units;
    unit_t *units; /* in the graph's (Gauss-Seidel) order */
    long n_ft;
    const long *ft_order; /* positions in units[] of the feed-through pass */
    long jacobi;
    double *big;
    long n_big;
    long held_width;
    /* Set when a call fails: the unit, the call, its status and the time. */
    long fail_unit;
    long fail_call;
    long fail_status;
    double fail_time;
} plan_t;

/* Copy the current source values of links into the input array; 1 if any changed. */
static int take(double *inp, const link_t *links, long n, const double *big)
{
    int changed = 0;
    for (long k = 0; k < n; k++) {
        double val = big[links[k].J] * links[k].factor + links[k].offset;
        if (val != inp[links[k].i]) { /* a NaN always counts as changed */
            inp[links[k].i] = val;
            changed = 1;
        }
    }
    return changed;
}

static int failed(plan_t *p, long unit, long call, int status, double t)
{
    p->fail_unit = unit;
    p->fail_call = call;
    p->fail_status = status;
    p->fail_time = t;
    return status;
}

static int set_inputs(plan_t *p, long k, double t)
{
    unit_t *u = &p->units[k];
    int st = u->set_real(u->component, u->in_vr, u->n_in, u->inp);
    return st > FMI_WARNING ? failed(p, k, CALL_SET_REAL, st, t) : 0;
}

static int get_outputs(plan_t *p, long k, double t)
{
    unit_t *u = &p->units[k];
    if (u->n_out == 0)
        return 0;
    int st = u->get_real(u->component, u->out_vr, u->n_out, u->out);
    return st > FMI_WARNING ? failed(p, k, CALL_GET_REAL, st, t) : 0;
}

static int one_step(plan_t *p, double t, double h, double *held_row)
{
    double *big = p->big;
    double t1 = t + h;
    if (p->jacobi)
        for (long k = 0; k < p->n_units; k++) {
            unit_t *u = &p->units[k];
            if (u->n_in && take(u->inp, u->links, u->n_links, big) && set_inputs(p, k, t))
                return 1;
        }
    for (long k = 0; k < p->n_units; k++) {
        unit_t *u = &p->units[k];
        if (!p->jacobi && u->n_in && take(u->inp, u->links, u->n_links, big)
            && set_inputs(p, k, t))
            return 1;
        int st = u->do_step(u->component, t, h, 1);
        if (st > FMI_WARNING)
            return failed(p, k, CALL_DO_STEP, st, t);
        if (get_outputs(p, k, t1))
            return 1;
        if (u->held >= 0 && held_row != NULL) {
            memcpy(held_row + u->held, u->inp, u->n_in * sizeof(double));
            memcpy(held_row + u->held + u->n_in, u->out, u->n_out * sizeof(double));
        }
    }
    for (long f = 0; f < p->n_ft; f++) {
        long k = p->ft_order[f];
        unit_t *u = &p->units[k];
        if (take(u->inp, u->ft_links, u->n_ft_links, big)
            && (set_inputs(p, k, t1) || get_outputs(p, k, t1)))
            return 1;
    }
    return 0;
}

/* Steps k0 .. k0 + n - 1 of t_k = t0 + k h; returns how many were done.
 *
 * Step j's buffer goes to rows[j * n_big], its end time to times[j], its held
 * values to held[j * held_width] (held may be NULL when held_width is 0).
 * Stops before a step when *stop is non-zero, and at a failed call (whose
 * step is not counted; fail_call says which). */
__attribute__((visibility("default")))
long shockfmu_explicit_steps(plan_t *p, double t0, double h, long k0, long n, double *rows,
                             double *times, double *held, volatile const int *stop)
{
    p->fail_call = 0;
    for (long j = 0; j < n; j++) {
        if (*stop)
            return j;
        double t = t0 + (double)(k0 + j) * h;
        if (one_step(p, t, h, held != NULL ? held + j * p->held_width : NULL))
            return j;
        memcpy(rows + j * p->n_big, p->big, p->n_big * sizeof(double));
        times[j] = t + h;
    }
    return n;
}
