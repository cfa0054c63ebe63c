/* The master's stepping loop (ftlm_cosim.master), in C: the FMI calls of up to one block of
 * communication steps per call, for Gauss-Seidel and Jacobi coupling, with FMI 2.0 and FMI 3.0
 * components mixed.
 *
 * Python builds the plan (ftlm_cosim.stepping: components in evaluation order, value references,
 * where each input comes from) and does everything else: setup, parameters, initialization, the
 * writers, the progress line, Ctrl-C and SIGTERM (a flag this loop reads), the error messages,
 * terminate and free.
 * This file only makes the per-step calls, in the order and with the values the Python loops made
 * (docs/ssp.md), records each row (the state vector X = [time, Y, U]) into the writer's block,
 * and stops at a full block, at the end, or at the first call returning anything but OK or a
 * warning (also a value outside the status enum: negative, or above fmi2Pending / fmi3Fatal).
 *
 * Loaded with ctypes, which releases the GIL for the call: a pythonfmu FMU takes the GIL inside
 * each of its FMI functions, and an FMU's log callback (a ctypes callback) takes it itself.
 * No Python API is used here. Built with -O2 -ffp-contract=off (setup.py): the two roundings of
 * u = y * factor + offset stay two, as in numpy, and the times are the Python loops' to the bit.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>
#include <string.h>

/* FMI 2.0 (fmi2Boolean is an int) and FMI 3.0 (fmi3Boolean is a C bool) signatures */
typedef int (*fmi2_get_real_f)(void *, const unsigned int *, size_t, double *);
typedef int (*fmi2_set_real_f)(void *, const unsigned int *, size_t, const double *);
typedef int (*fmi2_do_step_f)(void *, double, double, int);
typedef int (*fmi3_get_float64_f)(void *, const uint32_t *, size_t, double *, size_t);
typedef int (*fmi3_set_float64_f)(void *, const uint32_t *, size_t, const double *, size_t);
typedef int (*fmi3_do_step_f)(void *, double, double, bool, bool *, bool *, bool *, double *);

/* one component; the layout is ftlm_cosim.stepping.Component's */
typedef struct {
    int fmi_version;                 /* 2 or 3 */
    void *instance;                  /* fmi2Component / fmi3Instance */
    void *get_real, *set_real, *do_step;   /* fmi2GetReal, fmi2SetReal, fmi2DoStep or the fmi3 Float64 ones */
    size_t ny;                       /* outputs, read into Y[y_off ...] */
    const unsigned int *vr_out;
    size_t y_off;
    size_t n1, n2;                   /* inputs set before / after its outputs are read (Gauss-Seidel) */
    const unsigned int *vr_in;       /* n1 + n2 value references */
    size_t u_off;                    /* its inputs are U[u_off ...] */
    const ptrdiff_t *src;            /* input i comes from Y[src[i]] */
    const double *factor, *offset;   /* u = y * factor + offset (two roundings) */
    int identity;                    /* every factor 1 and offset 0: a copy */
    /* fmi3DoStep's output flags, kept per component (the master never allows early return or
       event mode: only terminateSimulation is looked at) */
    bool event, terminate, early;
    double last_time;
} ftlm_component;

enum { CALL_GET_REAL = 0, CALL_SET_REAL = 1, CALL_DO_STEP = 2 };

/* fmi2OK / fmi3OK (0) and fmi2Warning / fmi3Warning (1) let the run go on; every other int fails
   it, also one no enum defines (a negative value is not "better than a warning") */
static inline int status_fails(int s) { return s != 0 && s != 1; }
enum { BLOCK_FULL = 0, FINISHED = 1, FAILED = 2, STOPPED = 3 };

/* one run; the layout is ftlm_cosim.stepping.Plan's */
typedef struct {
    size_t ncomp;
    ftlm_component *comps;           /* in evaluation order */
    double *X;                       /* [time, Y (ny), U]: nx values */
    size_t nx, ny;
    int jacobi;
    double t0, t_end, h;
    int64_t n_steps;
    int nanoseconds;                 /* Jacobi: libcosim's integer-nanosecond clock */
    int64_t t0_ns, h_ns;
    /* where the run is: step k at time t; step_pending: row k is recorded, the step from t_k is
       not made yet (a block ends right after its last row, so the writer can flush and Python
       can look at signals before the FMUs step on) */
    int64_t k;
    double t;
    int step_pending, started;
    /* the failed call: component index, CALL_*, its status, the communication point it was made at;
       terminated: an FMI 3.0 doStep that returned <= warning with terminateSimulation set */
    int64_t fail_component;
    int fail_call, fail_status, terminated;
    double fail_time, terminate_time;
    /* Ctrl-C / SIGTERM: the master runs this loop on a thread of its own and sets stop from the
       main thread; the loop looks at it before each step (between FMI calls) and returns STOPPED.
       recorded: the rows of the current call so far, stored after each row is complete, so the
       main thread can keep them when an FMU never returns from a call (ftlm_cosim.master) */
    int stop;
    int64_t recorded;
} ftlm_plan;

static int get_outputs(ftlm_component *c, double *Y) {
    if (c->fmi_version == 3)
        return ((fmi3_get_float64_f)c->get_real)(c->instance, c->vr_out, c->ny, Y + c->y_off, c->ny);
    return ((fmi2_get_real_f)c->get_real)(c->instance, c->vr_out, c->ny, Y + c->y_off);
}

static int set_real(ftlm_component *c, const unsigned int *vr, size_t n, const double *u) {
    if (c->fmi_version == 3)
        return ((fmi3_set_float64_f)c->set_real)(c->instance, vr, n, u, n);
    return ((fmi2_set_real_f)c->set_real)(c->instance, vr, n, u);
}

/* inputs first .. first + n - 1 of the component from Y, then one setReal of them */
static int set_inputs(ftlm_component *c, const double *Y, double *U, size_t first, size_t n) {
    double *u = U + c->u_off + first;
    const ptrdiff_t *src = c->src + first;
    if (c->identity) {
        for (size_t i = 0; i < n; i++)
            u[i] = Y[src[i]];
    } else {
        const double *fac = c->factor + first, *ofs = c->offset + first;
        for (size_t i = 0; i < n; i++) {
            double v = Y[src[i]] * fac[i];
            u[i] = v + ofs[i];
        }
    }
    return set_real(c, c->vr_in + first, n, u);
}

static int do_step(ftlm_component *c, double t, double dt) {
    if (c->fmi_version == 3) {
        return ((fmi3_do_step_f)c->do_step)(c->instance, t, dt, true, &c->event, &c->terminate, &c->early,
                                            &c->last_time);
    }
    return ((fmi2_do_step_f)c->do_step)(c->instance, t, dt, 1);   /* noSetFMUStatePriorToCurrentPoint */
}

static int64_t fail(ftlm_plan *p, size_t i, int call, int status, double t, int64_t rows) {
    p->fail_component = (int64_t)i;
    p->fail_call = call;
    p->fail_status = status;
    p->fail_time = t;
    return rows;
}

/* the communication point after step k (Python's float arithmetic of the loops it replaces) */
static double next_time(const ftlm_plan *p) {
    int64_t k1 = p->k + 1;
    if (k1 == p->n_steps)
        return p->t_end;   /* the last step ends exactly at the stop time */
    if (p->jacobi && p->nanoseconds)
        return (double)(p->t0_ns + k1 * p->h_ns) / 1e9;   /* exact integer below 2^53, then one rounding */
    return p->t0 + (double)k1 * p->h;
}

/* step every component from p->t; FAILED (with the failure recorded) or 0 */
static int step_all(ftlm_plan *p, int64_t rows) {
    double t = p->t, t_next = next_time(p), dt = t_next - t;
    for (size_t i = 0; i < p->ncomp; i++) {
        ftlm_component *c = &p->comps[i];
        int s = do_step(c, t, dt);
        if (c->fmi_version == 3 && c->terminate && !status_fails(s)) {
            /* the FMU asks to stop: the run ends as after an error (ftlm_cosim.fmi_binding) */
            p->terminated = 1;
            p->terminate_time = c->last_time;
            s = 3;
        }
        if (status_fails(s)) {
            fail(p, i, CALL_DO_STEP, s, t, rows);
            return FAILED;
        }
    }
    p->k += 1;
    p->t = t_next;
    p->step_pending = 0;
    return 0;
}

/* Jacobi: every component's outputs, at p->t; FAILED (with the failure recorded) or 0 */
static int get_all_outputs(ftlm_plan *p, double *Y, int64_t rows) {
    for (size_t i = 0; i < p->ncomp; i++) {
        ftlm_component *c = &p->comps[i];
        int s;
        if (c->ny && status_fails(s = get_outputs(c, Y))) {
            fail(p, i, CALL_GET_REAL, s, p->t, rows);
            return FAILED;
        }
    }
    return 0;
}

static void record(ftlm_plan *p, double *row) {
    p->X[0] = p->t;
    memcpy(row, p->X, p->nx * sizeof(double));
}

/* Up to max_rows communication points, each recorded into rows (row stride `stride` doubles).
 * Returns the rows recorded; *state = BLOCK_FULL (call again), FINISHED, FAILED (see the plan) or
 * STOPPED (p->stop was set: call again to go on). */
int64_t ftlm_step_block(ftlm_plan *p, double *rows, int64_t max_rows, int64_t stride, int *state) {
    double *Y = p->X + 1, *U = p->X + 1 + p->ny;
    int64_t n = 0;
    *state = FAILED;
    __atomic_store_n(&p->recorded, 0, __ATOMIC_RELEASE);
    /* Jacobi: the outputs after initialization (libcosim: start_simulation) */
    if (p->jacobi && !p->started && get_all_outputs(p, Y, n) == FAILED)
        return n;
    p->started = 1;
    while (n < max_rows) {
        if (p->step_pending) {
            if (__atomic_load_n(&p->stop, __ATOMIC_ACQUIRE)) {
                *state = STOPPED;
                return n;
            }
            if (step_all(p, n) == FAILED)
                return n;
            /* Jacobi: every FMU stepped, read all outputs at the new time */
            if (p->jacobi && get_all_outputs(p, Y, n) == FAILED)
                return n;
        }
        if (p->jacobi) {
            /* exchange: every input from the outputs read last */
            for (size_t i = 0; i < p->ncomp; i++) {
                ftlm_component *c = &p->comps[i];
                size_t m = c->n1 + c->n2;
                int s;
                if (m && status_fails(s = set_inputs(c, Y, U, 0, m)))
                    return fail(p, i, CALL_SET_REAL, s, p->t, n);
            }
        } else {
            /* 1. evaluate in dependency order: the inputs from earlier components, then the outputs */
            for (size_t i = 0; i < p->ncomp; i++) {
                ftlm_component *c = &p->comps[i];
                int s;
                if (c->n1 && status_fails(s = set_inputs(c, Y, U, 0, c->n1)))
                    return fail(p, i, CALL_SET_REAL, s, p->t, n);
                if (c->ny && status_fails(s = get_outputs(c, Y)))
                    return fail(p, i, CALL_GET_REAL, s, p->t, n);
            }
            /* 2. the inputs whose sources were evaluated after the component */
            for (size_t i = 0; i < p->ncomp; i++) {
                ftlm_component *c = &p->comps[i];
                int s;
                if (c->n2 && status_fails(s = set_inputs(c, Y, U, c->n1, c->n2)))
                    return fail(p, i, CALL_SET_REAL, s, p->t, n);
            }
        }
        record(p, rows + n * stride);
        n += 1;
        __atomic_store_n(&p->recorded, n, __ATOMIC_RELEASE);   /* the row above is complete */
        if (p->k == p->n_steps) {
            *state = FINISHED;
            return n;
        }
        p->step_pending = 1;
    }
    *state = BLOCK_FULL;
    return n;
}

/* ftlm bench: FMUs driven without a master, in lockstep, with the calls the master makes per step
 * (setReal of the connected inputs, replayed from a recorded run; getReal of the outputs; doStep
 * from k h to (k + 1) h). One component: that FMU's own step cost, the limit any master over these
 * FMUs can reach, measured the way the master runs (from C; Python times the call). inputs[i]:
 * component i's n_steps x n1 values (row-major). Returns 0, or the status of the first call that
 * failed (status_fails) (*fail_component and *fail_step say which). */
int ftlm_replay(ftlm_component *comps, size_t ncomp, const double *const *inputs, int64_t n_steps, double h,
                double *Y, int64_t *fail_component, int64_t *fail_step) {
    for (int64_t k = 0; k < n_steps; k++) {
        double t = (double)k * h;
        for (size_t i = 0; i < ncomp; i++) {
            ftlm_component *c = &comps[i];
            int s = 0;
            if (c->n1)
                s = set_real(c, c->vr_in, c->n1, inputs[i] + k * (int64_t)c->n1);
            if (!status_fails(s) && c->ny)
                s = get_outputs(c, Y);
            if (!status_fails(s))
                s = do_step(c, t, h);
            if (status_fails(s)) {
                *fail_component = (int64_t)i;
                *fail_step = k;
                return s;
            }
        }
    }
    return 0;
}
