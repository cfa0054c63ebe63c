/*
 * The part of our table-driven co-simulation slave that is the same in FMI 2.0 and
 * FMI 3.0 (our own code): the instance, its state checks, logging, the lazily computed
 * outputs of a feedthrough model, the argument checks of a get or set, the
 * communication-point rule of a step, the registry of live instances and FMU states,
 * the FMU state copies and their serialization. fmi2_slave.h and
 * fmi3_slave.h include it and keep only their binding: the FMI functions with their
 * types, and what one version has and the other has not.
 *
 * Before including it, a binding defines
 *   SlaveStatus                           its status type (fmi2Status, fmi3Status)
 *   SLAVE_OK, SLAVE_WARNING, SLAVE_ERROR  the statuses (the model files log with the last two)
 *   SLAVE_FMI                             "fmi2" or "fmi3": the prefix of the FMI function names
 *                                         in our messages
 *   SLAVE_GETS_AFTER_ERROR                1 if the getters work after an error (FMI 2.0), else 0
 *   SlaveHost                             a struct of the host's callbacks (Instance.host)
 *   SLAVE_TYPE_NAMES                      the names of its types Real, Integer, Boolean in messages
 * and, after including it, defines
 *   static void host_log(const SlaveHost *host, const char *instance_name, SlaveStatus status,
 *                        const char *category, const char *message);
 * which hands one finished message to the host's logger (if it has one).
 * The model interface and the behaviour are described in fmi2_slave.h.
 */
#ifndef FTLM_SLAVE_COMMON_H
#define FTLM_SLAVE_COMMON_H

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    const char *name;
    int causality; /* 0 input, 1 output, 2 parameter, 3 local */
    int type;      /* 0 Real, 1 Integer, 2 Boolean */
    double start;
} VariableInfo;

typedef enum { ST_INSTANTIATED, ST_INIT, ST_STEP, ST_TERMINATED, ST_ERROR } SlaveState;

struct Instance;
typedef struct Instance Instance;

/* how far a step's communication point may lie from the instance's time: the rounding of
   t0 + k h (relative, at least 1e-12 s absolute) */
#define COMMUNICATION_POINT_TOLERANCE 1e-12

/* Magic numbers: an instance and an FMU state carry the LIVE one while they exist and the
   FREED one from their free on. They guard against a stale copy of a pointer; which pointers
   are live is known from the registry below, without reading memory that may be freed. */
#define INSTANCE_LIVE 0x46544c4d494e5354ull   /* "FTLMINST" */
#define INSTANCE_FREED 0x46544c4d44454144ull  /* "FTLMDEAD" */
#define STATE_LIVE 0x46544c4d53544154ull      /* "FTLMSTAT" */
#define STATE_FREED 0x46544c4d46524545ull     /* "FTLMFREE" */
/* how many freed instances are remembered, to log a second fmi*FreeInstance of one of them */
#define FREED_INSTANCES_REMEMBERED 256
/* the layout of StatePayload and of a serialized state; raise it when either changes */
#define STATE_LAYOUT_VERSION 1u
#define STATE_TAG_SIZE 96
/* serialized: magic (8) tag (STATE_TAG_SIZE) version (4) payload size (4) payload, FNV-1a 64 (8) */
#define SERIAL_HEADER_SIZE (8 + STATE_TAG_SIZE + 4 + 4)
#define SERIAL_MAGIC "FTLMSTAT"

#endif

/* ---- the part below needs the model's types: included once per model file ---- */

#include "variables.h"

static const char *model_configure(Instance *inst);
static const char *model_outputs(Instance *inst);
static const char *model_step(Instance *inst, double t, double h);

#ifdef MODEL_CONTINUOUS_STATES
/* Model Exchange (a model that defines MODEL_CONTINUOUS_STATES in its table):
   - model_exchange_refused: NULL, or why these parameters allow co-simulation only (inst->message);
   - model_get_states / model_set_states: the continuous states, in the order of <Derivatives>;
   - model_derivatives: their derivatives at inst->m's state and the current inputs; NULL or a message.
   The outputs are model_outputs' (from the state and the current inputs). */
static const char *model_exchange_refused(Instance *inst);
static void model_get_states(const Instance *inst, double x[]);
static void model_set_states(Instance *inst, const double x[]);
static const char *model_derivatives(Instance *inst, double dx[]);
#endif

/* What an FMU state holds: everything of the instance that evolves or was set. */
typedef struct {
    SlaveState state;
    int outputs_stale;
    double time;
    double values[N_VARIABLES];
    ModelState m;
} StatePayload;

/* A model's states name the FMI version, the model and its GUID: another model's state, or
   the other FMI version's, is recognised before its payload is read. */
#define STATE_TAG SLAVE_FMI " " MODEL_IDENTIFIER_STRING " " MODEL_GUID
typedef char state_tag_fits[sizeof STATE_TAG <= STATE_TAG_SIZE ? 1 : -1];

typedef struct {
    uint64_t magic;             /* STATE_LIVE; STATE_FREED once freed */
    char tag[STATE_TAG_SIZE];   /* STATE_TAG, zero-padded */
    uint32_t version;           /* STATE_LAYOUT_VERSION */
    uint32_t size;              /* sizeof(StatePayload) */
    const Instance *owner;      /* the instance that made it (get or deserialize): only it frees it */
    StatePayload payload;
} FmuState;

struct Instance {
    uint64_t magic;             /* INSTANCE_LIVE; INSTANCE_FREED once freed */
    SlaveHost host;
    char *name;
    int logging;
    SlaveState state;
    int outputs_stale;          /* feedthrough: inputs were set since the outputs were computed */
    int model_exchange;         /* instantiated for Model Exchange (else co-simulation) */
    double values[N_VARIABLES];
    double time;
    ModelState m;
    char message[512];
};

static void host_log(const SlaveHost *host, const char *instance_name, SlaveStatus status, const char *category,
                     const char *message);

/* ------------------------------------------------------------------ the registry

   The live instances and FMU states of this FMU (this shared library), and the host
   callbacks of the instances freed last: a pointer is checked against them before it is
   read, so that a second free, a freed state or a foreign pointer is refused without
   touching memory that is not ours. Different instances may be called from different
   threads at once (FMI: one instance's functions need not be thread-safe, different
   instances' must not interfere), hence the lock; it is held only while a list changes
   or is searched. */

typedef struct {
    void **items;
    size_t n, capacity;
} PointerSet;

static PointerSet live_instances, live_states;
static struct {
    const void *address;
    SlaveHost host;
} freed_instances[FREED_INSTANCES_REMEMBERED];
static size_t freed_next;

#if defined(_MSC_VER)
#include <intrin.h>
static volatile long registry_busy;
static void registry_lock(void) { while (_InterlockedExchange(&registry_busy, 1)) { } }
static void registry_unlock(void) { _InterlockedExchange(&registry_busy, 0); }
#else
static volatile int registry_busy;
static void registry_lock(void) { while (__sync_lock_test_and_set(&registry_busy, 1)) { } }
static void registry_unlock(void) { __sync_lock_release(&registry_busy); }
#endif

/* call these with the lock held */
static int set_index(const PointerSet *set, const void *p) {
    size_t k;
    for (k = 0; k < set->n; k++)
        if (set->items[k] == p) return (int)k;
    return -1;
}

static int set_add(PointerSet *set, void *p) {
    if (set->n == set->capacity) {
        size_t capacity = set->capacity ? 2 * set->capacity : 8;
        void **grown = (void **)realloc(set->items, capacity * sizeof *grown);
        if (!grown) return 0;
        set->items = grown;
        set->capacity = capacity;
    }
    set->items[set->n++] = p;
    return 1;
}

static void set_remove_at(PointerSet *set, int k) {
    set->items[k] = set->items[--set->n];
    if (set->n == 0) {   /* nothing left: give the memory back (an FMU unloaded after use leaks nothing) */
        free(set->items);
        set->items = NULL;
        set->capacity = 0;
    }
}

static int is_live(PointerSet *set, const void *p) {
    int live;
    registry_lock();
    live = set_index(set, p) >= 0;
    registry_unlock();
    return live;
}

/* The FMU-state calls are rare: they look the instance up in the registry instead of reading
   its magic number, so that a state call on a freed instance reads nothing of it. */
#define NOT_A_REGISTERED_INSTANCE(inst) (!is_live(&live_instances, (inst)))



static void log_msg(Instance *inst, SlaveStatus status, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    if (status == SLAVE_OK && !inst->logging) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    host_log(&inst->host, inst->name, status,
             status >= SLAVE_ERROR ? "logStatusError" : status == SLAVE_WARNING ? "logStatusWarning" : "logAll",
             buf);
}

/* The instance's magic number: a call on an instance that was freed (while its memory still
   shows the FREED number) returns an error without using anything in it, its logger included. */
#define NOT_A_LIVE_INSTANCE(inst) (!(inst) || (inst)->magic != INSTANCE_LIVE)

static SlaveStatus log_call_error(Instance *inst, const char *func, const char *fmt, va_list ap) {
    char buf[900];
    vsnprintf(buf, sizeof buf, fmt, ap);
    log_msg(inst, SLAVE_ERROR, "%s: %s", func, buf);
    return SLAVE_ERROR;
}

/* An error after which the instance accepts only Reset, Terminate and FreeInstance. */
static SlaveStatus fail(Instance *inst, const char *func, const char *fmt, ...) {
    va_list ap;
    if (NOT_A_LIVE_INSTANCE(inst)) return SLAVE_ERROR;
    va_start(ap, fmt);
    log_call_error(inst, func, fmt, ap);
    va_end(ap);
    inst->state = ST_ERROR;
    return SLAVE_ERROR;
}

/* An error of this call only: logged, the instance unchanged and usable (a call with bad
   arguments that did nothing, such as setting a state that is not one of ours). */
static SlaveStatus refuse(Instance *inst, const char *func, const char *fmt, ...) {
    va_list ap;
    if (NOT_A_LIVE_INSTANCE(inst)) return SLAVE_ERROR;
    va_start(ap, fmt);
    log_call_error(inst, func, fmt, ap);
    va_end(ap);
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

/* The first non-finite input, or -1 */
static int non_finite_input(const Instance *inst) {
    int i;
    for (i = 0; i < N_VARIABLES; i++)
        if (VARIABLES[i].causality == 0 && !finite_value(inst->values[i])) return i;
    return -1;
}

/* A feedthrough model's outputs, and in Model Exchange every output (the states or inputs were
   set): computed again from the current inputs when they are stale. In co-simulation
   non-finite inputs leave the outputs as they were (the step refuses them, naming the variable);
   in Model Exchange, where no step follows, the get is refused naming the input. */
static SlaveStatus refresh_outputs(Instance *inst, const char *func) {
    const char *problem;
    int bad;
    if (!(MODEL_FEEDTHROUGH || inst->model_exchange) || !inst->outputs_stale || inst->state != ST_STEP)
        return SLAVE_OK;
    bad = non_finite_input(inst);
    if (bad >= 0) {
        if (!inst->model_exchange) return SLAVE_OK;
        return fail(inst, func, "non-finite input %s = %g at t = %.17g: outputs not computed", VARIABLES[bad].name,
                    inst->values[bad], inst->time);
    }
    inst->outputs_stale = 0;
    problem = model_outputs(inst);
    if (problem) return fail(inst, func, "t = %.17g: %s", inst->time, problem);
    return SLAVE_OK;
}

/* A new instance (state Instantiated, the start values) with the host's callbacks;
   NULL when out of memory. */
static Instance *new_instance(const char *instanceName, int loggingOn, const SlaveHost *host) {
    const char *name = instanceName ? instanceName : "";
    size_t k;
    Instance *inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->name = (char *)malloc(strlen(name) + 1);
    if (!inst->name) { free(inst); return NULL; }
    strcpy(inst->name, name);
    inst->host = *host;
    inst->logging = loggingOn;
    inst->state = ST_INSTANTIATED;
    inst->magic = INSTANCE_LIVE;
    set_start_values(inst);
    registry_lock();
    if (!set_add(&live_instances, inst)) {
        registry_unlock();
        free(inst->name);
        free(inst);
        return NULL;
    }
    for (k = 0; k < FREED_INSTANCES_REMEMBERED; k++)   /* the address is live again */
        if (freed_instances[k].address == inst) freed_instances[k].address = NULL;
    registry_unlock();
    return inst;
}

static void release_state(FmuState *s) {
    s->magic = STATE_FREED;
    free(s);
}

/* fmi*FreeInstance: the instance and the FMU states it made. A pointer that is not a live
   instance is not touched: a second free of one of the last FREED_INSTANCES_REMEMBERED
   instances is logged through the callbacks it had; anything else cannot be reported. */
static void free_instance(Instance *inst) {
    size_t k;
    int index;
    SlaveHost host;
    if (!inst) return;
    registry_lock();
    index = set_index(&live_instances, inst);
    if (index < 0) {
        int known = 0;
        for (k = 0; k < FREED_INSTANCES_REMEMBERED && !known; k++)
            if (freed_instances[k].address == inst) {
                host = freed_instances[k].host;
                known = 1;
            }
        registry_unlock();
        if (known)
            host_log(&host, "", SLAVE_ERROR, "logStatusError",
                     SLAVE_FMI "FreeInstance: the instance was freed already: not freed again");
        return;
    }
    set_remove_at(&live_instances, index);
    for (k = live_states.n; k-- > 0;) {
        FmuState *s = (FmuState *)live_states.items[k];
        if (s->owner == inst) {
            set_remove_at(&live_states, (int)k);
            release_state(s);
        }
    }
    freed_instances[freed_next].address = inst;
    freed_instances[freed_next].host = inst->host;
    freed_next = (freed_next + 1) % FREED_INSTANCES_REMEMBERED;
    registry_unlock();
    inst->magic = INSTANCE_FREED;
    free(inst->name);
    free(inst);
}

static void reset_instance(Instance *inst) {
    inst->state = ST_INSTANTIATED;
    set_start_values(inst);
}

/* Why ExitInitializationMode cannot run in this state: the call order, in the words of the
   pythonfmu twins (AdapterSlave._not_in_initialization in fmu_src/adapter_core.py) */
static const char *exit_order_problem(const Instance *inst) {
    switch (inst->state) {
    case ST_INSTANTIATED: return "called before " SLAVE_FMI "EnterInitializationMode";
    case ST_STEP: return "called again after initialization";
    case ST_TERMINATED: return "called after " SLAVE_FMI "Terminate";
    default: return "called after an error";
    }
}

/* ExitInitializationMode: the parameters are checked and the constants derived (model_configure),
   then the outputs are computed (lazily, with feedthrough) */
static SlaveStatus exit_initialization(Instance *inst) {
    const char *func = SLAVE_FMI "ExitInitializationMode";
    const char *problem;
    if (NOT_A_LIVE_INSTANCE(inst)) return SLAVE_ERROR;
    if (inst->state != ST_INIT)
        return fail(inst, func, "%s: the instance is not in initialization mode", exit_order_problem(inst));
    problem = model_configure(inst);
    if (problem) return fail(inst, func, "invalid parameter: %s", problem);
#ifdef MODEL_CONTINUOUS_STATES
    if (inst->model_exchange && (problem = model_exchange_refused(inst)) != NULL)
        return fail(inst, func, "Model Exchange: %s", problem);
#endif
    inst->state = ST_STEP;
    inst->outputs_stale = 1;
    if (MODEL_FEEDTHROUGH) return refresh_outputs(inst, func);
    problem = model_outputs(inst);
    if (problem) return fail(inst, func, "%s", problem);
    inst->outputs_stale = 0;
    return SLAVE_OK;
}

/* The variables' names for a message, as the pythonfmu adapter writes them (AdapterSlave._names):
   "tau1, unknown value reference 9999", cut at the buffer's end. */
static const char *names_of(const unsigned int *vr, size_t nvr, char *buf, size_t size) {
    size_t i, used = 0;
    buf[0] = '\0';
    for (i = 0; i < nvr && used + 1 < size; i++) {
        int n = vr[i] < N_VARIABLES ? snprintf(buf + used, size - used, "%s%s", i ? ", " : "", VARIABLES[vr[i]].name)
                                    : snprintf(buf + used, size - used, "%sunknown value reference %u", i ? ", " : "",
                                               vr[i]);
        if (n < 0) break;
        used += (size_t)n;
    }
    return buf;
}

/* The checks every get and set starts with, before its value references. A refused get
   or set is an error of that call only (fmi*Error, logged): the instance stays usable, as
   the pythonfmu twins' (docs/interop.md, "Twins that answer alike"). After Terminate the
   getters still answer (FMI 2.0 and 3.0 allow them in the Terminated state). */
static SlaveStatus check_access(Instance *inst, const char *func, const unsigned int *vr, size_t nvr,
                                int setting) {
    char names[400];
    if (NOT_A_LIVE_INSTANCE(inst)) return SLAVE_ERROR;
    if (nvr > 0 && !vr) return refuse(inst, func, "NULL value reference array");
    /* FMI 2.0: after an error the values stay readable (gets are allowed there for diagnosis), so
       that a host that ignores the error still reads what the model wrote at it (the stopped
       controller's NaN torque); FMI 3.0 allows only reset, terminate or free */
    if (inst->state == ST_ERROR && (setting || !SLAVE_GETS_AFTER_ERROR))
        return refuse(inst, func, "called after an error");
    if (inst->state == ST_TERMINATED && setting)
        return refuse(inst, func, "%s: called after " SLAVE_FMI "Terminate: nothing set", names_of(vr, nvr, names,
                      sizeof names));
    return SLAVE_OK;
}

static const char *const TYPE_NAMES[3] = SLAVE_TYPE_NAMES;

/* A get or set (`setting`) of type `type` (0 Real/Float64, 1 Integer/Int32, 2 Boolean) of
   the table's variable `vr`: it must exist, have that type and, to be set, be an input or
   a parameter before ExitInitializationMode. The messages are the pythonfmu adapter's
   (fmu_src/adapter_core.py), word for word. */
static SlaveStatus check_variable(Instance *inst, const char *func, unsigned int vr, int type, int setting) {
    const char *outcome = setting ? "nothing set" : "call ignored";
    if (vr >= N_VARIABLES) return refuse(inst, func, "unknown value reference %u: %s", vr, outcome);
    if (VARIABLES[vr].type != type)
        return refuse(inst, func, "%s (value reference %u) is %s, not %s: %s", VARIABLES[vr].name, vr,
                      TYPE_NAMES[VARIABLES[vr].type], TYPE_NAMES[type], outcome);
    if (setting) {
        int caus = VARIABLES[vr].causality;
        if (caus == 1)
            return refuse(inst, func, "%s is an output (outputs cannot be set): nothing set", VARIABLES[vr].name);
        if (caus == 3)
            return refuse(inst, func, "%s is a local variable (calculated, it cannot be set): nothing set",
                          VARIABLES[vr].name);
        if (caus == 2 && inst->state == ST_STEP)
            return refuse(inst, func, "%s is a parameter with variability fixed: it can only be set before "
                          SLAVE_FMI "ExitInitializationMode: nothing set", VARIABLES[vr].name);
    }
    return SLAVE_OK;
}

/* DoStep from t to t + h: the step size, the communication point and the inputs are checked,
   then the model steps; without feedthrough the outputs at t + h are computed after it. */
static SlaveStatus do_step(Instance *inst, double t, double h) {
    const char *func = SLAVE_FMI "DoStep";
    const char *problem;
    int i;
    if (NOT_A_LIVE_INSTANCE(inst)) return SLAVE_ERROR;
    if (inst->state != ST_STEP) return fail(inst, func, "called before initialization or after an error");
    if (inst->model_exchange) return fail(inst, func, "the instance was instantiated for Model Exchange: no steps");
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
    /* a feedthrough model's outputs before its step (the model may use them); the others' are
       computed after it */
    if (MODEL_FEEDTHROUGH && refresh_outputs(inst, func) != SLAVE_OK) return SLAVE_ERROR;
    problem = model_step(inst, t, h);
    if (problem) return fail(inst, func, "t = %.17g: %s", t, problem);
    inst->time = t + h;
    if (MODEL_FEEDTHROUGH) {
        inst->outputs_stale = 1;    /* the outputs follow the next inputs */
        return SLAVE_OK;
    }
    problem = model_outputs(inst);
    if (problem) return fail(inst, func, "t = %.17g: %s", t + h, problem);
    inst->outputs_stale = 0;    /* computed from the inputs of the step */
    return SLAVE_OK;
}

/* ---------------------------------------------------------------- FMU states

   An FMU state is an FmuState made by fmi*GetFMUState or fmi*DeserializeFMUState and
   registered as live until fmi*FreeFMUState or the fmi*FreeInstance of the instance that
   made it. Only a live state is read: a freed one, another FMU's (it lives in another
   library's registry) or any other pointer is refused without being touched. A live state
   of another instance of this FMU may be set (as in the pythonfmu FMUs); only its owner
   frees it. Its tag, version and size are checked before its payload is copied. */

/* A new live state of inst; NULL (logged) when out of memory. */
static FmuState *new_state(Instance *inst, const char *func) {
    FmuState *s = (FmuState *)malloc(sizeof(FmuState));
    int added;
    if (!s) { refuse(inst, func, "out of memory"); return NULL; }
    s->owner = inst;
    s->magic = STATE_FREED;   /* until it is filled */
    registry_lock();
    added = set_add(&live_states, s);
    registry_unlock();
    if (!added) {
        free(s);
        refuse(inst, func, "out of memory");
        return NULL;
    }
    return s;
}

static void capture_state(const Instance *inst, FmuState *s) {
    memset(s, 0, sizeof *s);
    s->magic = STATE_LIVE;
    memcpy(s->tag, STATE_TAG, sizeof STATE_TAG);
    s->version = STATE_LAYOUT_VERSION;
    s->size = (uint32_t)sizeof(StatePayload);
    s->owner = inst;
    s->payload.state = inst->state;
    s->payload.outputs_stale = inst->outputs_stale;
    s->payload.time = inst->time;
    memcpy(s->payload.values, inst->values, sizeof inst->values);
    memcpy(&s->payload.m, &inst->m, sizeof inst->m);
}

/* the tag as text for a message: printable characters only, at most STATE_TAG_SIZE */
static void printable_tag(const char *tag, char out[STATE_TAG_SIZE + 1]) {
    int k;
    for (k = 0; k < STATE_TAG_SIZE && tag[k]; k++)
        out[k] = (tag[k] >= 32 && tag[k] < 127) ? tag[k] : '?';
    out[k] = '\0';
}

/* The checks of a state's tag, version and size; NULL or what is wrong (in inst->message). */
static const char *state_mismatch(Instance *inst, const char *tag, uint32_t version, uint32_t size) {
    char found[STATE_TAG_SIZE + 1];
    if (memcmp(tag, STATE_TAG, sizeof STATE_TAG) != 0) {
        printable_tag(tag, found);
        snprintf(inst->message, sizeof inst->message, "the state is one of \"%s\", not of \"%s\"", found,
                 STATE_TAG);
        return inst->message;
    }
    if (version != STATE_LAYOUT_VERSION) {
        snprintf(inst->message, sizeof inst->message, "state layout version %u, this FMU reads version %u",
                 (unsigned)version, (unsigned)STATE_LAYOUT_VERSION);
        return inst->message;
    }
    if (size != sizeof(StatePayload)) {
        snprintf(inst->message, sizeof inst->message, "state payload of %u bytes, this FMU's has %u",
                 (unsigned)size, (unsigned)sizeof(StatePayload));
        return inst->message;
    }
    return NULL;
}

/* A live state of this FMU with a matching tag, or NULL (logged: `what` the caller does). */
static const FmuState *readable_state(Instance *inst, const char *func, const void *s, const char *what) {
    const FmuState *state = (const FmuState *)s;
    const char *problem;
    if (!state) { refuse(inst, func, "NULL FMU state%s", what); return NULL; }
    if (!is_live(&live_states, s) || state->magic != STATE_LIVE) {
        refuse(inst, func, "not a live FMU state of %s (freed, made by another FMU, or not an FMU state)%s",
               MODEL_IDENTIFIER_STRING, what);
        return NULL;
    }
    problem = state_mismatch(inst, state->tag, state->version, state->size);
    if (problem) { refuse(inst, func, "%s%s", problem, what); return NULL; }
    return state;
}

/* *s (not NULL): a state this instance made, to be overwritten; else NULL, logged */
static FmuState *own_state(Instance *inst, const char *func, void *s) {
    int live;
    registry_lock();
    live = set_index(&live_states, s) >= 0 && ((FmuState *)s)->owner == inst;
    registry_unlock();
    if (!live) {
        refuse(inst, func, "*FMUState is not a live state of this instance (NULL asks for a new one): nothing written");
        return NULL;
    }
    return (FmuState *)s;
}

static SlaveStatus get_state(Instance *inst, const char *func, void **s) {
    FmuState *state;
    if (NOT_A_REGISTERED_INSTANCE(inst)) return SLAVE_ERROR;
    if (!s) return refuse(inst, func, "NULL FMUState pointer");
    state = *s ? own_state(inst, func, *s) : new_state(inst, func);
    if (!state) return SLAVE_ERROR;
    capture_state(inst, state);
    *s = state;
    return SLAVE_OK;
}

static SlaveStatus set_state(Instance *inst, const char *func, const void *s) {
    if (NOT_A_REGISTERED_INSTANCE(inst)) return SLAVE_ERROR;
    const FmuState *state = readable_state(inst, func, s, ": the instance is unchanged");
    if (!state) return SLAVE_ERROR;
    if (state->payload.state < ST_INSTANTIATED || state->payload.state > ST_ERROR)
        return refuse(inst, func, "the state's phase %d is not one of ours: the instance is unchanged",
                      (int)state->payload.state);
    inst->state = state->payload.state;
    inst->outputs_stale = state->payload.outputs_stale;
    inst->time = state->payload.time;
    memcpy(inst->values, state->payload.values, sizeof inst->values);
    memcpy(&inst->m, &state->payload.m, sizeof inst->m);
    return SLAVE_OK;
}

static SlaveStatus free_state(Instance *inst, const char *func, void **s) {
    int k;
    FmuState *state;
    if (NOT_A_REGISTERED_INSTANCE(inst)) return SLAVE_ERROR;
    if (!s || !*s) return SLAVE_OK;   /* freeing NULL does nothing, as free(NULL) */
    registry_lock();
    k = set_index(&live_states, *s);
    state = k >= 0 ? (FmuState *)live_states.items[k] : NULL;
    if (state && state->owner != inst) state = NULL;
    if (state) set_remove_at(&live_states, k);
    registry_unlock();
    if (!state)
        return refuse(inst, func, "not a live FMU state of this instance (freed already, or made by another "
                      "instance or FMU): not freed");
    release_state(state);
    *s = NULL;
    return SLAVE_OK;
}

/* ------------------------------------------------------- serialized FMU states */

static uint64_t fnv1a64(const unsigned char *bytes, size_t n) {
    uint64_t hash = 0xcbf29ce484222325ull;
    size_t k;
    for (k = 0; k < n; k++) {
        hash ^= bytes[k];
        hash *= 0x100000001b3ull;
    }
    return hash;
}

#define SERIAL_SIZE (SERIAL_HEADER_SIZE + sizeof(StatePayload) + 8)

static SlaveStatus serialized_state_size(Instance *inst, const char *func, const void *s, size_t *n) {
    if (NOT_A_REGISTERED_INSTANCE(inst)) return SLAVE_ERROR;
    if (!n) return refuse(inst, func, "NULL size pointer");
    if (!readable_state(inst, func, s, "")) return SLAVE_ERROR;
    *n = SERIAL_SIZE;
    return SLAVE_OK;
}

static SlaveStatus serialize_state(Instance *inst, const char *func, const void *s, unsigned char *bytes,
                                   size_t n) {
    const FmuState *state;
    uint64_t hash;
    uint32_t word;
    unsigned char *p = bytes;
    if (NOT_A_REGISTERED_INSTANCE(inst)) return SLAVE_ERROR;
    state = readable_state(inst, func, s, "");
    if (!state) return SLAVE_ERROR;
    if (!bytes) return refuse(inst, func, "NULL byte array");
    if (n != SERIAL_SIZE)
        return refuse(inst, func, "byte array of %lu bytes, the serialized state has %lu", (unsigned long)n,
                      (unsigned long)SERIAL_SIZE);
    memcpy(p, SERIAL_MAGIC, 8); p += 8;
    memcpy(p, state->tag, STATE_TAG_SIZE); p += STATE_TAG_SIZE;
    word = state->version; memcpy(p, &word, 4); p += 4;
    word = state->size; memcpy(p, &word, 4); p += 4;
    memcpy(p, &state->payload, sizeof(StatePayload)); p += sizeof(StatePayload);
    hash = fnv1a64(bytes, (size_t)(p - bytes));
    memcpy(p, &hash, 8);
    return SLAVE_OK;
}

/* A byte string is checked (length, magic, tag, version, size, checksum) before it becomes
   a state of this instance; a foreign, truncated or corrupted one is refused. */
static SlaveStatus deserialize_state(Instance *inst, const char *func, const unsigned char *bytes, size_t n,
                                     void **s) {
    char tag[STATE_TAG_SIZE];
    uint32_t version, size;
    uint64_t hash;
    const char *problem;
    FmuState *state;
    if (NOT_A_REGISTERED_INSTANCE(inst)) return SLAVE_ERROR;
    if (!s) return refuse(inst, func, "NULL FMUState pointer");
    if (!bytes && n > 0) return refuse(inst, func, "NULL byte array");
    if (n < SERIAL_HEADER_SIZE || memcmp(bytes, SERIAL_MAGIC, 8) != 0)
        return refuse(inst, func, "%lu bytes that are not a serialized FMU state of ours: refused", (unsigned long)n);
    memcpy(tag, bytes + 8, STATE_TAG_SIZE);
    memcpy(&version, bytes + 8 + STATE_TAG_SIZE, 4);
    memcpy(&size, bytes + 8 + STATE_TAG_SIZE + 4, 4);
    problem = state_mismatch(inst, tag, version, size);
    if (problem) return refuse(inst, func, "%s: refused", problem);
    if (n != SERIAL_SIZE)
        return refuse(inst, func, "%lu bytes, a serialized state of %s has %lu (truncated or padded): refused",
                      (unsigned long)n, MODEL_IDENTIFIER_STRING, (unsigned long)SERIAL_SIZE);
    memcpy(&hash, bytes + n - 8, 8);
    if (hash != fnv1a64(bytes, n - 8)) return refuse(inst, func, "checksum mismatch (corrupted bytes): refused");
    state = *s ? own_state(inst, func, *s) : new_state(inst, func);
    if (!state) return SLAVE_ERROR;
    memset(state, 0, sizeof *state);
    state->magic = STATE_LIVE;
    state->owner = inst;
    memcpy(state->tag, tag, STATE_TAG_SIZE);
    state->version = version;
    state->size = size;
    memcpy(&state->payload, bytes + SERIAL_HEADER_SIZE, sizeof(StatePayload));
    *s = state;
    return SLAVE_OK;
}

#ifdef MODEL_CONTINUOUS_STATES
/* ---------------------------------------------------------------- Model Exchange

   The same instance, initialized as for co-simulation (model_configure), then driven by the
   host's integrator: it sets the time, the continuous states and the inputs, and reads the
   derivatives (model_derivatives) and the outputs (model_outputs, computed again after a set).
   The model has no events: no event indicators, no discrete states, no time events. */

/* Every call of Model Exchange but the mode changes: an instance instantiated for it, initialized,
   not failed; the array of n values (n = MODEL_CONTINUOUS_STATES, or 0 event indicators). */
static SlaveStatus me_check(Instance *inst, const char *func, const void *array, size_t n, size_t expected,
                            const char *what) {
    if (NOT_A_LIVE_INSTANCE(inst)) return SLAVE_ERROR;
    if (!inst->model_exchange) return refuse(inst, func, "the instance was instantiated for co-simulation");
    if (inst->state == ST_ERROR) return refuse(inst, func, "called after an error");
    if (inst->state != ST_STEP)
        return refuse(inst, func, "called before " SLAVE_FMI "ExitInitializationMode or after " SLAVE_FMI
                      "Terminate (the states follow the parameters at initialization)");
    if (n != expected)
        return refuse(inst, func, "%lu %s, this FMU has %lu: nothing done", (unsigned long)n, what,
                      (unsigned long)expected);
    if (n > 0 && !array) return refuse(inst, func, "NULL array of %s", what);
    return SLAVE_OK;
}

static SlaveStatus me_set_time(Instance *inst, const char *func, double t) {
    if (me_check(inst, func, NULL, 0, 0, "values") != SLAVE_OK) return SLAVE_ERROR;
    if (!finite_value(t)) return fail(inst, func, "time %g is not finite", t);
    inst->time = t;
    return SLAVE_OK;
}

static SlaveStatus me_set_states(Instance *inst, const char *func, const double x[], size_t n) {
    size_t k;
    if (me_check(inst, func, x, n, MODEL_CONTINUOUS_STATES, "continuous states") != SLAVE_OK) return SLAVE_ERROR;
    for (k = 0; k < n; k++)
        if (!finite_value(x[k]))
            return fail(inst, func, "non-finite continuous state %s = %g at t = %.17g", VARIABLES[STATE_VRS[k]].name,
                        x[k], inst->time);
    model_set_states(inst, x);
    for (k = 0; k < n; k++) inst->values[STATE_VRS[k]] = x[k];
    inst->outputs_stale = 1;
    return SLAVE_OK;
}

static SlaveStatus me_get_states(Instance *inst, const char *func, double x[], size_t n) {
    if (me_check(inst, func, x, n, MODEL_CONTINUOUS_STATES, "continuous states") != SLAVE_OK) return SLAVE_ERROR;
    model_get_states(inst, x);
    return SLAVE_OK;
}

/* the states' nominal magnitudes: angles and rates of about 1 rad, 1 rad/s */
static SlaveStatus me_get_nominals(Instance *inst, const char *func, double x[], size_t n) {
    size_t k;
    if (me_check(inst, func, x, n, MODEL_CONTINUOUS_STATES, "continuous states") != SLAVE_OK) return SLAVE_ERROR;
    for (k = 0; k < n; k++) x[k] = 1.0;
    return SLAVE_OK;
}

static SlaveStatus me_get_derivatives(Instance *inst, const char *func, double dx[], size_t n) {
    const char *problem;
    size_t k;
    int bad;
    if (me_check(inst, func, dx, n, MODEL_CONTINUOUS_STATES, "derivatives") != SLAVE_OK) return SLAVE_ERROR;
    bad = non_finite_input(inst);
    if (bad >= 0)
        return fail(inst, func, "non-finite input %s = %g at t = %.17g: derivatives not computed",
                    VARIABLES[bad].name, inst->values[bad], inst->time);
    problem = model_derivatives(inst, dx);
    if (problem) return fail(inst, func, "t = %.17g: %s", inst->time, problem);
    for (k = 0; k < n; k++)
        if (!finite_value(dx[k]))
            return fail(inst, func, "t = %.17g: the derivative of %s is %g (the plant diverged)", inst->time,
                        VARIABLES[STATE_VRS[k]].name, dx[k]);
    return SLAVE_OK;
}

static SlaveStatus me_get_event_indicators(Instance *inst, const char *func, double z[], size_t n) {
    return me_check(inst, func, z, n, 0, "event indicators");
}

/* Enter event mode / continuous-time mode (after initialization): without events the two modes
   answer alike, so the instance accepts every Model Exchange call in either */
static SlaveStatus me_set_mode(Instance *inst, const char *func) {
    return me_check(inst, func, NULL, 0, 0, "values");
}
#endif
