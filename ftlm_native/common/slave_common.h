/*
 * The part of our table-driven co-simulation slave that is the same in FMI 2.0 and
 * FMI 3.0 (our own code): the instance, its state checks, logging, the lazily computed
 * outputs of a feedthrough model, the argument checks of a get or set, the
 * communication-point rule of a step and the FMU state copies. fmi2_slave.h and
 * fmi3_slave.h include it and keep only their binding: the FMI functions with their
 * types, and what one version has and the other has not.
 *
 * Before including it, a binding defines
 *   SlaveStatus                           its status type (fmi2Status, fmi3Status)
 *   SLAVE_OK, SLAVE_WARNING, SLAVE_ERROR  the statuses (the model files log with the last two)
 *   SLAVE_FMI                             "fmi2" or "fmi3": the prefix of the FMI function names
 *                                         in our messages
 *   SLAVE_GETS_AFTER_ERROR                1 if the getters work after an error (FMI 2.0), else 0
 *   SLAVE_HOST_FIELDS                     the Instance members that hold the host's callbacks
 * and, after including it, defines
 *   static void host_log(Instance *inst, SlaveStatus status, const char *category, const char *message);
 * which hands one finished message to the host's logger (if it has one).
 * The model interface and the behaviour are described in fmi2_slave.h.
 */
#ifndef FTLM_SLAVE_COMMON_H
#define FTLM_SLAVE_COMMON_H

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    const char *name;
    int causality; /* 0 input, 1 output, 2 parameter */
    int type;      /* 0 Real, 1 Integer, 2 Boolean */
    double start;
} VariableInfo;

typedef enum { ST_INSTANTIATED, ST_INIT, ST_STEP, ST_TERMINATED, ST_ERROR } SlaveState;

struct Instance;
typedef struct Instance Instance;

/* how far a step's communication point may lie from the instance's time: the rounding of
   t0 + k h (relative, at least 1e-12 s absolute) */
#define COMMUNICATION_POINT_TOLERANCE 1e-12

#endif

/* ---- the part below needs the model's types: included once per model file ---- */

#include "variables.h"

static const char *model_configure(Instance *inst);
static const char *model_outputs(Instance *inst);
static const char *model_step(Instance *inst, double t, double h);

struct Instance {
    SLAVE_HOST_FIELDS
    char *name;
    int logging;
    SlaveState state;
    int outputs_stale;          /* feedthrough: inputs were set since the outputs were computed */
    double values[N_VARIABLES];
    double time;
    ModelState m;
    char message[512];
};

static void host_log(Instance *inst, SlaveStatus status, const char *category, const char *message);

static void log_msg(Instance *inst, SlaveStatus status, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    if (status == SLAVE_OK && !inst->logging) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    host_log(inst, status,
             status >= SLAVE_ERROR ? "logStatusError" : status == SLAVE_WARNING ? "logStatusWarning" : "logAll",
             buf);
}

static SlaveStatus fail(Instance *inst, const char *func, const char *fmt, ...) {
    char buf[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    log_msg(inst, SLAVE_ERROR, "%s: %s", func, buf);
    inst->state = ST_ERROR;
    return SLAVE_ERROR;
}

static int finite_value(double x) { return x - x == 0.0; }

static void set_start_values(Instance *inst) {
    int i;
    for (i = 0; i < N_VARIABLES; i++) inst->values[i] = VARIABLES[i].start;
    memset(&inst->m, 0, sizeof inst->m);
    inst->time = 0.0;
    inst->outputs_stale = 1;
}

static int inputs_finite(const Instance *inst) {
    int i;
    for (i = 0; i < N_VARIABLES; i++)
        if (VARIABLES[i].causality == 0 && !finite_value(inst->values[i])) return 0;
    return 1;
}

/* Feedthrough: compute stale outputs from the current inputs. Non-finite inputs leave the
   outputs as they were (the step refuses them, naming the variable). */
static SlaveStatus refresh_outputs(Instance *inst, const char *func) {
    const char *problem;
    if (!MODEL_FEEDTHROUGH || !inst->outputs_stale || inst->state != ST_STEP || !inputs_finite(inst))
        return SLAVE_OK;
    inst->outputs_stale = 0;
    problem = model_outputs(inst);
    if (problem) return fail(inst, func, "t = %.17g: %s", inst->time, problem);
    return SLAVE_OK;
}

/* A new instance (state Instantiated, the start values) without the host's callbacks,
   which the binding sets; NULL when out of memory. */
static Instance *new_instance(const char *instanceName, int loggingOn) {
    const char *name = instanceName ? instanceName : "";
    Instance *inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->name = (char *)malloc(strlen(name) + 1);
    if (!inst->name) { free(inst); return NULL; }
    strcpy(inst->name, name);
    inst->logging = loggingOn;
    inst->state = ST_INSTANTIATED;
    set_start_values(inst);
    return inst;
}

static void free_instance(Instance *inst) {
    if (!inst) return;
    free(inst->name);
    free(inst);
}

static void reset_instance(Instance *inst) {
    inst->state = ST_INSTANTIATED;
    set_start_values(inst);
}

/* ExitInitializationMode: the parameters are checked and the constants derived (model_configure),
   then the outputs are computed (lazily, with feedthrough) */
static SlaveStatus exit_initialization(Instance *inst) {
    const char *func = SLAVE_FMI "ExitInitializationMode";
    const char *problem;
    if (inst->state != ST_INIT) return fail(inst, func, "called in the wrong state");
    problem = model_configure(inst);
    if (problem) return fail(inst, func, "invalid parameter: %s", problem);
    inst->state = ST_STEP;
    inst->outputs_stale = 1;
    if (MODEL_FEEDTHROUGH) return refresh_outputs(inst, func);
    problem = model_outputs(inst);
    if (problem) return fail(inst, func, "%s", problem);
    inst->outputs_stale = 0;
    return SLAVE_OK;
}

/* The checks every get and set (`setting`) starts with, before its value references. */
static SlaveStatus check_access(Instance *inst, const char *func, const void *vr, size_t nvr, int setting) {
    /* FMI 2.0: after an error the values stay readable (gets are allowed there for diagnosis), so
       that a host that ignores the error still reads what the model wrote at it (the stopped
       controller's NaN torque); FMI 3.0 allows only reset, terminate or free */
    if ((inst->state == ST_ERROR && (setting || !SLAVE_GETS_AFTER_ERROR)) || inst->state == ST_TERMINATED)
        return fail(inst, func, "called after an error or " SLAVE_FMI "Terminate");
    if (nvr > 0 && !vr) return fail(inst, func, "NULL value reference array");
    return SLAVE_OK;
}

/* A get or set (`setting`) of type `type` (0 Real/Float64, 1 Integer/Int32, 2 Boolean) of
   the table's variable `vr`: it must exist, have that type and, to be set, be an input or
   a parameter before ExitInitializationMode. */
static SlaveStatus check_variable(Instance *inst, const char *func, unsigned int vr, int type, int setting) {
    if (vr >= N_VARIABLES) return fail(inst, func, "unknown value reference %u", vr);
    if (VARIABLES[vr].type != type)
        return fail(inst, func, "variable %s (value reference %u) has another type", VARIABLES[vr].name, vr);
    if (setting) {
        int caus = VARIABLES[vr].causality;
        if (caus == 1) return fail(inst, func, "output %s cannot be set", VARIABLES[vr].name);
        if (caus == 2 && inst->state == ST_STEP)
            return fail(inst, func, "parameter %s has variability fixed: it can only be set "
                        "before " SLAVE_FMI "ExitInitializationMode", VARIABLES[vr].name);
    }
    return SLAVE_OK;
}

/* DoStep from t to t + h: the step size, the communication point and the inputs are checked,
   then the model steps; without feedthrough the outputs at t + h are computed after it. */
static SlaveStatus do_step(Instance *inst, double t, double h) {
    const char *func = SLAVE_FMI "DoStep";
    const char *problem;
    int i;
    if (inst->state != ST_STEP) return fail(inst, func, "called before initialization or after an error");
    if (!(h > 0.0 && finite_value(h)))
        return fail(inst, func, "communication step size %g must be finite and > 0", h);
    /* the step must continue the instance's time (the end of its last step, or the start time),
       up to the rounding of t0 + k h: the same rule as fmu_src/adapter_core.py */
    if (!(fabs(t - inst->time) <= COMMUNICATION_POINT_TOLERANCE * (fabs(inst->time) > 1.0 ? fabs(inst->time) : 1.0)))
        return fail(inst, func, "communication point t = %.17g does not continue the instance's time "
                    "t = %.17g (the end of its last step, or the start time): step refused", t, inst->time);
    for (i = 0; i < N_VARIABLES; i++) {
        if (VARIABLES[i].causality == 0 && !finite_value(inst->values[i]))
            return fail(inst, func, "non-finite input %s = %g at t = %.17g: step refused",
                        VARIABLES[i].name, inst->values[i], t);
    }
    if (refresh_outputs(inst, func) != SLAVE_OK) return SLAVE_ERROR;
    problem = model_step(inst, t, h);
    if (problem) return fail(inst, func, "t = %.17g: %s", t, problem);
    inst->time = t + h;
    if (MODEL_FEEDTHROUGH) {
        inst->outputs_stale = 1;    /* the outputs follow the next inputs */
        return SLAVE_OK;
    }
    problem = model_outputs(inst);
    if (problem) return fail(inst, func, "t = %.17g: %s", t + h, problem);
    return SLAVE_OK;
}

/* FMU state: a heap copy of the whole instance (callbacks and name stay the caller's) */
static SlaveStatus get_state(Instance *inst, const char *func, void **s) {
    Instance *copy = *s ? (Instance *)*s : (Instance *)malloc(sizeof(Instance));
    if (!copy) return fail(inst, func, "out of memory");
    *copy = *inst;
    *s = copy;
    return SLAVE_OK;
}

static SlaveStatus set_state(Instance *inst, const char *func, const void *s) {
    const Instance *copy = (const Instance *)s;
    if (!copy) return fail(inst, func, "NULL state");
    inst->state = copy->state;
    inst->outputs_stale = copy->outputs_stale;
    memcpy(inst->values, copy->values, sizeof inst->values);
    inst->time = copy->time;
    inst->m = copy->m;
    return SLAVE_OK;
}

static void free_state(void **s) {
    if (s && *s) { free(*s); *s = NULL; }
}
