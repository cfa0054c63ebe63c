/* A minimal FMI 3.0 co-simulation host with no Python in it, for tests: the FMI 3.0
 * twin of fmi_host.c (the same options, the same order of calls, the same output:
 * host_common.h). This file is the FMI 3.0 binding:
 *   fmi3_host STEPS H [options] -c NAME LIBRARY TOKEN RESOURCE_PATH ...
 * fmi3InstantiateCoSimulation (no event mode, no early return) is followed by
 * fmi3EnterInitializationMode(start 0); the log callback prints
 * "[instance] status category: message" to stderr; a step that asks to terminate
 * the simulation fails.
 */
#include "fmi3Functions.h"

typedef struct {
    fmi3InstantiateCoSimulationTYPE *instantiate;
    fmi3EnterInitializationModeTYPE *enter_initialization;
    fmi3ExitInitializationModeTYPE *exit_initialization;
    fmi3SetFloat64TYPE *set_float64;
    fmi3GetFloat64TYPE *get_float64;
    fmi3DoStepTYPE *do_step;
    fmi3TerminateTYPE *terminate;
    fmi3FreeInstanceTYPE *free_instance;
} HostFunctions;
#define HOST_FMI "fmi3"

#include "host_common.h"

static const char *status_name(fmi3Status s) {
    static const char *names[] = {"OK", "Warning", "Discard", "Error", "Fatal"};
    return (s >= 0 && s <= 4) ? names[s] : "?";
}

static void log_message(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    fprintf(stderr, "[%s] %s %s: %s\n", env ? (const char *)env : "?", status_name(status),
            category ? category : "", message ? message : "");
}

static int load_functions(Component *c) {
    LOAD(instantiate, fmi3InstantiateCoSimulation)
    LOAD(enter_initialization, fmi3EnterInitializationMode)
    LOAD(exit_initialization, fmi3ExitInitializationMode)
    LOAD(set_float64, fmi3SetFloat64)
    LOAD(get_float64, fmi3GetFloat64)
    LOAD(do_step, fmi3DoStep)
    LOAD(terminate, fmi3Terminate)
    LOAD(free_instance, fmi3FreeInstance)
    return 1;
}

static int instantiate(Component *c, const char *token, const char *resource_path) {
    /* the instance environment is the component's name: the log callback prints it */
    c->instance = c->fn.instantiate(c->name, token, resource_path, fmi3False, fmi3True, fmi3False, fmi3False,
                                    NULL, 0, (fmi3InstanceEnvironment)c->name, log_message, NULL);
    if (!c->instance) { fprintf(stderr, "host: %s: fmi3InstantiateCoSimulation returned NULL\n", c->name); return 4; }
    if (c->fn.enter_initialization(c->instance, fmi3False, 0.0, 0.0, fmi3False, 0.0) > fmi3Warning) {
        fprintf(stderr, "host: %s: initialization failed\n", c->name);
        return 5;
    }
    return 0;
}

static int exit_initialization(Component *c) { return c->fn.exit_initialization(c->instance) <= fmi3Warning; }

static int get_real(Component *c, unsigned int vr, double *value) {
    const fmi3ValueReference ref = vr;
    return c->fn.get_float64(c->instance, &ref, 1, value, 1) <= fmi3Warning;
}

static int set_real(Component *c, unsigned int vr, double value) {
    const fmi3ValueReference ref = vr;
    return c->fn.set_float64(c->instance, &ref, 1, &value, 1) <= fmi3Warning;
}

static int do_step(Component *c, double t, double h) {
    fmi3Boolean event = fmi3False, terminate = fmi3False, early = fmi3False;
    fmi3Float64 last = t;
    fmi3Status s = c->fn.do_step(c->instance, t, h, fmi3True, &event, &terminate, &early, &last);
    if (s == fmi3OK && !terminate) return 1;
    fprintf(stderr, "host: %s: fmi3DoStep at t = %g returned %s%s\n", c->name, t, status_name(s),
            terminate ? " with terminateSimulation" : "");
    return 0;
}

int main(int argc, char **argv) { return host_main(argc, argv, "fmi3_host"); }
