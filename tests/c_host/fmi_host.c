/* A minimal FMI 2.0 co-simulation host with no Python in it, for tests.
 *
 * What it does, its options and exit statuses: host_common.h, shared with its FMI 3.0
 * twin fmi3_host.c. This file is the FMI 2.0 binding:
 *   fmi_host STEPS H [options] -c NAME LIBRARY GUID RESOURCE_URI ...
 * fmi2SetupExperiment(start 0) and fmi2EnterInitializationMode follow fmi2Instantiate;
 * the logger prints "[instance] status category: message" to stderr.
 */
#include <stdarg.h>

#include "fmi2Functions.h"

typedef struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_initialization;
    fmi2ExitInitializationModeTYPE *exit_initialization;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    fmi2TerminateTYPE *terminate;
    fmi2FreeInstanceTYPE *free_instance;
} HostFunctions;
#define HOST_FMI "fmi2"

#include "host_common.h"

static const char *status_name(fmi2Status s) {
    static const char *names[] = {"OK", "Warning", "Discard", "Error", "Fatal", "Pending"};
    return (s >= 0 && s <= 5) ? names[s] : "?";
}

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    va_list ap;
    fprintf(stderr, "[%s] %s %s: ", instance ? instance : "?", status_name(status), category ? category : "");
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static int load_functions(Component *c) {
    LOAD(instantiate, fmi2Instantiate)
    LOAD(setup_experiment, fmi2SetupExperiment)
    LOAD(enter_initialization, fmi2EnterInitializationMode)
    LOAD(exit_initialization, fmi2ExitInitializationMode)
    LOAD(set_real, fmi2SetReal)
    LOAD(get_real, fmi2GetReal)
    LOAD(do_step, fmi2DoStep)
    LOAD(terminate, fmi2Terminate)
    LOAD(free_instance, fmi2FreeInstance)
    return 1;
}

static int instantiate(Component *c, const char *guid, const char *resource_uri) {
    c->instance = c->fn.instantiate(c->name, fmi2CoSimulation, guid, resource_uri, &callbacks, fmi2False, fmi2True);
    if (!c->instance) { fprintf(stderr, "host: %s: fmi2Instantiate returned NULL\n", c->name); return 4; }
    if (c->fn.setup_experiment(c->instance, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning ||
        c->fn.enter_initialization(c->instance) > fmi2Warning) {
        fprintf(stderr, "host: %s: initialization failed\n", c->name);
        return 5;
    }
    return 0;
}

static int exit_initialization(Component *c) { return c->fn.exit_initialization(c->instance) <= fmi2Warning; }

static int get_real(Component *c, unsigned int vr, double *value) {
    const fmi2ValueReference ref = vr;
    return c->fn.get_real(c->instance, &ref, 1, value) <= fmi2Warning;
}

static int set_real(Component *c, unsigned int vr, double value) {
    const fmi2ValueReference ref = vr;
    return c->fn.set_real(c->instance, &ref, 1, &value) <= fmi2Warning;
}

static int do_step(Component *c, double t, double h) {
    fmi2Status s = c->fn.do_step(c->instance, t, h, fmi2True);
    if (s == fmi2OK) return 1;
    fprintf(stderr, "host: %s: fmi2DoStep at t = %g returned %s\n", c->name, t, status_name(s));
    return 0;
}

int main(int argc, char **argv) { return host_main(argc, argv, "fmi_host"); }
