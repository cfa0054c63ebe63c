/*
 * A small, table-driven FMI 2.0 co-simulation slave (our own code).
 *
 * A model file defines the type ModelState (everything that evolves; copied
 * by get/setFMUstate), includes "fmi_slave.h" (written by the build: it includes
 * this header in an FMI 2.0 FMU, fmi3_slave.h in an FMI 3.0 one; both include
 * slave_common.h, the part they share, which includes the generated "variables.h":
 * VR_*, VARIABLES and MODEL_FEEDTHROUGH, from ftlm_native/models.py), logs with
 * SLAVE_ERROR / SLAVE_WARNING, then defines
 *   - static const char *model_configure(Instance *inst);   validate parameters,
 *         derive constants, set the initial state; NULL or a message (inst->message)
 *   - static const char *model_outputs(Instance *inst);     state (and, with feedthrough,
 *         the current inputs) -> output values; NULL or a message
 *   - static const char *model_step(Instance *inst, double t, double h);  NULL or a message
 *
 * A model with continuous states (MODEL_CONTINUOUS_STATES in its table: the plant) also
 * defines the Model Exchange functions declared in slave_common.h, and this binding then
 * offers fmi2ModelExchange too (no events: no event indicators, nothing in event mode).
 *
 * Without feedthrough (the plant) the outputs are computed after initialization and
 * after each step (in Model Exchange, at a get after a set of the states or the inputs). With MODEL_FEEDTHROUGH (the controllers: the torque at t follows the
 * measurements at t) they are computed lazily, as the pythonfmu adapter does: at the
 * first fmi2Get* after fmi2SetReal (when every input is finite) and at fmi2DoStep before
 * the step, if inputs were set since the last computation.
 *
 * All values live in inst->values[vr] (Integer and Boolean as doubles).
 * Errors: every problem is logged (category "logStatusError") with the
 * variable's name and the call returns fmi2Error. After a failed step or
 * initialization the instance accepts only fmi2Reset, fmi2Terminate and
 * fmi2FreeInstance; a refused get or set or FMU-state call changes nothing and
 * the instance stays usable. FMU states are checked against the registry of
 * slave_common.h before they are read, and can be serialized.
 */
#ifndef FTLM_FMI2_SLAVE_H
#define FTLM_FMI2_SLAVE_H

#include "fmi2Functions.h"

/* the binding slave_common.h needs; the model files log with SLAVE_WARNING / SLAVE_ERROR
   (fmi3_slave.h defines the same names), so that one model file builds with either binding
   (the build's sources/fmi_slave.h picks it) */
typedef fmi2Status SlaveStatus;
#define SLAVE_OK fmi2OK
#define SLAVE_WARNING fmi2Warning
#define SLAVE_ERROR fmi2Error
#define SLAVE_FMI "fmi2"
/* FMI 2.0 allows the getters after fmi2Error, for diagnosis: the values stay readable */
#define SLAVE_GETS_AFTER_ERROR 1
#define SLAVE_TYPE_NAMES {"Real", "Integer", "Boolean"}
typedef struct { fmi2CallbackFunctions cb; } SlaveHost;

#endif

#include "slave_common.h"

static void host_log(const SlaveHost *host, const char *instance_name, fmi2Status status, const char *category,
                     const char *message) {
    if (!host->cb.logger) return;
    /* the message goes through "%s": no format characters of ours reach the host's printf */
    host->cb.logger(host->cb.componentEnvironment, instance_name, status, category, "%s", message);
}

/* ------------------------------------------------------------------ FMI API */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    (void)n; (void)cats;
    if (NOT_A_LIVE_INSTANCE((Instance *)c)) return fmi2Error;
    ((Instance *)c)->logging = on;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String guid,
                              fmi2String resourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    SlaveHost host;
    Instance *inst;
    (void)resourceLocation; (void)visible;
    if (!functions || !functions->logger) return NULL;
#ifdef MODEL_CONTINUOUS_STATES
    if (fmuType != fmi2CoSimulation && fmuType != fmi2ModelExchange) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "%s", "fmi2Instantiate: fmuType is neither fmi2ModelExchange nor fmi2CoSimulation");
        return NULL;
    }
#else
    if (fmuType != fmi2CoSimulation) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "%s", "fmi2Instantiate: " MODEL_IDENTIFIER_STRING " supports co-simulation only");
        return NULL;
    }
#endif
    if (!guid || strcmp(guid, MODEL_GUID) != 0) {
        /* both GUIDs, so that the host sees which FMU (or build) it read the other from */
        char message[400];
        if (guid)
            snprintf(message, sizeof message, "fmi2Instantiate: the host's GUID %.200s does not match this FMU's "
                     "GUID " MODEL_GUID ": not instantiated", guid);
        else
            snprintf(message, sizeof message, "fmi2Instantiate: the host gave no GUID (NULL); this FMU's GUID is "
                     MODEL_GUID ": not instantiated");
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError", "%s", message);
        return NULL;
    }
    host.cb = *functions;
    inst = new_instance(instanceName, loggingOn, &host);
    if (inst) inst->model_exchange = fmuType == fmi2ModelExchange;
    return inst;
}

void fmi2FreeInstance(fmi2Component c) { free_instance((Instance *)c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) {
    Instance *inst = (Instance *)c;
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    if (NOT_A_LIVE_INSTANCE(inst)) return fmi2Error;
    if (inst->state != ST_INSTANTIATED) return fail(inst, "fmi2SetupExperiment", "called in the wrong state");
    inst->time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (NOT_A_LIVE_INSTANCE(inst)) return fmi2Error;
    if (inst->state != ST_INSTANTIATED) return fail(inst, "fmi2EnterInitializationMode", "called in the wrong state");
    inst->state = ST_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return exit_initialization((Instance *)c); }

fmi2Status fmi2Terminate(fmi2Component c) {
    if (NOT_A_LIVE_INSTANCE((Instance *)c)) return fmi2Error;
    ((Instance *)c)->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    if (NOT_A_LIVE_INSTANCE((Instance *)c)) return fmi2Error;
    reset_instance((Instance *)c);
    return fmi2OK;
}

/* Check a get or set of type `type` (0 Real, 1 Integer, 2 Boolean). */
static fmi2Status check_vrs(Instance *inst, const char *func, const fmi2ValueReference vr[], size_t nvr,
                            int type, int setting) {
    size_t i;
    if (check_access(inst, func, vr, nvr, setting) != fmi2OK) return fmi2Error;
    for (i = 0; i < nvr; i++)
        if (check_variable(inst, func, vr[i], type, setting) != fmi2OK) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (check_vrs(inst, "fmi2GetReal", vr, nvr, 0, 0) != fmi2OK) {
        if (value) for (i = 0; i < nvr; i++) value[i] = NAN;   /* never garbage */
        return fmi2Error;
    }
    if (refresh_outputs(inst, "fmi2GetReal") != fmi2OK) return fmi2Error;
    for (i = 0; i < nvr; i++) value[i] = inst->values[vr[i]];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (check_vrs(inst, "fmi2GetInteger", vr, nvr, 1, 0) != fmi2OK) {
        if (value) for (i = 0; i < nvr; i++) value[i] = 0;   /* never garbage */
        return fmi2Error;
    }
    if (refresh_outputs(inst, "fmi2GetInteger") != fmi2OK) return fmi2Error;
    for (i = 0; i < nvr; i++) value[i] = (fmi2Integer)inst->values[vr[i]];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (check_vrs(inst, "fmi2GetBoolean", vr, nvr, 2, 0) != fmi2OK) {
        if (value) for (i = 0; i < nvr; i++) value[i] = fmi2False;   /* never garbage */
        return fmi2Error;
    }
    if (refresh_outputs(inst, "fmi2GetBoolean") != fmi2OK) return fmi2Error;
    for (i = 0; i < nvr; i++) value[i] = inst->values[vr[i]] != 0.0;
    return fmi2OK;
}

/* the pythonfmu adapter's words: "<names>: this FMU has no String variable; call ignored" */
static fmi2Status no_strings(Instance *inst, const char *func, const fmi2ValueReference vr[], size_t nvr,
                             const char *outcome) {
    char names[400];
    if (nvr == 0) return fmi2OK;
    if (!vr) return refuse(inst, func, "NULL value reference array");
    return refuse(inst, func, "%s: this FMU has no String variable; %s", names_of(vr, nvr, names, sizeof names),
                  outcome);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    size_t i;
    if (value) for (i = 0; i < nvr; i++) value[i] = "";
    return no_strings((Instance *)c, "fmi2GetString", vr, nvr, "call ignored");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (check_vrs(inst, "fmi2SetReal", vr, nvr, 0, 1) != fmi2OK) return fmi2Error;
    /* non-finite inputs are refused in fmi2DoStep, parameters in fmi2ExitInitializationMode */
    for (i = 0; i < nvr; i++) inst->values[vr[i]] = value[i];
    if (nvr > 0) inst->outputs_stale = 1;
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (check_vrs(inst, "fmi2SetInteger", vr, nvr, 1, 1) != fmi2OK) return fmi2Error;
    for (i = 0; i < nvr; i++) inst->values[vr[i]] = (double)value[i];
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (check_vrs(inst, "fmi2SetBoolean", vr, nvr, 2, 1) != fmi2OK) return fmi2Error;
    for (i = 0; i < nvr; i++) inst->values[vr[i]] = value[i] ? 1.0 : 0.0;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)value;
    return no_strings((Instance *)c, "fmi2SetString", vr, nvr, "nothing set");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    (void)noSetPrior;
    return do_step((Instance *)c, t, h);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return fail((Instance *)c, "fmi2CancelStep", "not supported (fmi2DoStep never returns fmi2Pending)");
}

static fmi2Status no_status(Instance *inst, const char *func) {
    return fail(inst, func, "no asynchronous step: status not available");
}
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) {
    (void)s; (void)v; return no_status((Instance *)c, "fmi2GetStatus");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    Instance *inst = (Instance *)c;
    if (NOT_A_LIVE_INSTANCE(inst)) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) { *v = inst->time; return fmi2OK; }
    return no_status(inst, "fmi2GetRealStatus");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) {
    (void)s; (void)v; return no_status((Instance *)c, "fmi2GetIntegerStatus");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    (void)s; (void)v; return no_status((Instance *)c, "fmi2GetBooleanStatus");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) {
    (void)s; (void)v; return no_status((Instance *)c, "fmi2GetStringStatus");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return fail((Instance *)c, "fmi2SetRealInputDerivatives", "not supported (canInterpolateInputs=false)");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return fail((Instance *)c, "fmi2GetRealOutputDerivatives", "not supported (maxOutputDerivativeOrder=0)");
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    return get_state((Instance *)c, "fmi2GetFMUstate", s);
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    return set_state((Instance *)c, "fmi2SetFMUstate", s);
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
    return free_state((Instance *)c, "fmi2FreeFMUstate", s);
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    return serialized_state_size((Instance *)c, "fmi2SerializedFMUstateSize", s, n);
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    return serialize_state((Instance *)c, "fmi2SerializeFMUstate", s, (unsigned char *)b, n);
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    return deserialize_state((Instance *)c, "fmi2DeSerializeFMUstate", (const unsigned char *)b, n, s);
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    return fail((Instance *)c, "fmi2GetDirectionalDerivative", "not supported");
}

#ifdef MODEL_CONTINUOUS_STATES
/* ---------------------------------------------------------------- Model Exchange (slave_common.h) */
fmi2Status fmi2EnterEventMode(fmi2Component c) { return me_set_mode((Instance *)c, "fmi2EnterEventMode"); }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    Instance *inst = (Instance *)c;
    if (me_check(inst, "fmi2NewDiscreteStates", info, 1, 1, "event info") != fmi2OK) return fmi2Error;
    /* no discrete states, no events: nothing changes, nothing is scheduled */
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    return me_set_mode((Instance *)c, "fmi2EnterContinuousTimeMode");
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    Instance *inst = (Instance *)c;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (me_check(inst, "fmi2CompletedIntegratorStep", NULL, 0, 0, "values") != fmi2OK) return fmi2Error;
    if (enterEventMode) *enterEventMode = fmi2False;
    if (terminateSimulation) *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) { return me_set_time((Instance *)c, "fmi2SetTime", time); }

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    return me_set_states((Instance *)c, "fmi2SetContinuousStates", x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    return me_get_derivatives((Instance *)c, "fmi2GetDerivatives", derivatives, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    return me_get_event_indicators((Instance *)c, "fmi2GetEventIndicators", eventIndicators, ni);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    return me_get_states((Instance *)c, "fmi2GetContinuousStates", x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    return me_get_nominals((Instance *)c, "fmi2GetNominalsOfContinuousStates", x_nominal, nx);
}
#endif
