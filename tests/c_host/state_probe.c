/* A C host for tests that misuses FMU states and instances on purpose: each run makes one
 * probe (a second free, a freed, foreign or another model's state, the other FMI version's
 * state, a byte string that is truncated or corrupted, a state call on a freed instance)
 * against one native FMU, and prints
 * what the FMU answered. No Python in it: the calls are the raw FMI calls a C importer makes.
 *
 *   state_probe PROBE FMI VERSION LIBRARY ID  [OTHER_LIBRARY OTHER_ID]  [TWIN_LIBRARY TWIN_ID]
 *
 * FMI is 2 or 3 (the API of LIBRARY); OTHER is another model of the same FMI version; TWIN is
 * the same model built for the other FMI version. Output, on stdout, one line each:
 *   log <status> <message>        every message the FMU logs
 *   call <name> <status>          the status of each call of the probe (0 OK ... 3 Error, 4 Fatal)
 *   done                          the probe ran to its end (the process did not crash)
 * Exit status 0 after "done"; 2 when a library or symbol is missing, 4 when instantiation fails.
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdarg.h>

#include "fmi2Functions.h"
#include "fmi3Functions.h"

/* ------------------------------------------------------------------ logging */
static void log_line(int status, const char *message) {
    printf("log %d %s\n", status, message ? message : "");
    fflush(stdout);
}

static void logger2(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                    fmi2String message, ...) {
    char buf[2048];
    va_list ap;
    (void)env; (void)instance; (void)category;
    va_start(ap, message);
    vsnprintf(buf, sizeof buf, message, ap);
    va_end(ap);
    log_line((int)status, buf);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env; (void)category;
    log_line((int)status, message);
}

static const fmi2CallbackFunctions callbacks2 = {logger2, calloc, free, NULL, NULL};

/* ------------------------------------------------------ one API over FMI 2.0 and 3.0 */
typedef struct {
    int fmi;
    void *lib;
    void *(*instantiate)(void *lib, const char *name, const char *id);
    void *fns[16];
} Api;

enum { F_INST, F_FREE_INST, F_ENTER, F_EXIT, F_GET_STATE, F_SET_STATE, F_FREE_STATE, F_SIZE, F_SERIALIZE,
       F_DESERIALIZE, F_STEP, F_SETUP };

static void *need(void *lib, const char *symbol) {
    void *f = dlsym(lib, symbol);
    if (!f) { fprintf(stderr, "probe: no symbol %s\n", symbol); exit(2); }
    return f;
}

static void load(Api *api, int fmi, const char *path) {
    static const char *names2[] = {"fmi2Instantiate", "fmi2FreeInstance", "fmi2EnterInitializationMode",
                                   "fmi2ExitInitializationMode", "fmi2GetFMUstate", "fmi2SetFMUstate",
                                   "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate",
                                   "fmi2DeSerializeFMUstate", "fmi2DoStep", "fmi2SetupExperiment"};
    static const char *names3[] = {"fmi3InstantiateCoSimulation", "fmi3FreeInstance", "fmi3EnterInitializationMode",
                                   "fmi3ExitInitializationMode", "fmi3GetFMUState", "fmi3SetFMUState",
                                   "fmi3FreeFMUState", "fmi3SerializedFMUStateSize", "fmi3SerializeFMUState",
                                   "fmi3DeserializeFMUState", "fmi3DoStep", NULL};
    const char **names = fmi == 2 ? names2 : names3;
    int k;
    api->fmi = fmi;
    api->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!api->lib) { fprintf(stderr, "probe: dlopen failed: %s\n", dlerror()); exit(2); }
    for (k = 0; k < 12; k++) api->fns[k] = names[k] ? need(api->lib, names[k]) : NULL;
}

/* instantiated and initialized (start time 0, default parameters) */
static void *instance(Api *api, const char *name, const char *id) {
    void *c;
    int status;
    if (api->fmi == 2) {
        c = ((fmi2InstantiateTYPE *)api->fns[F_INST])(name, fmi2CoSimulation, id, "", &callbacks2, fmi2False,
                                                     fmi2True);
        if (!c) exit(4);
        status = ((fmi2SetupExperimentTYPE *)api->fns[F_SETUP])(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
        status |= ((fmi2EnterInitializationModeTYPE *)api->fns[F_ENTER])(c);
        status |= ((fmi2ExitInitializationModeTYPE *)api->fns[F_EXIT])(c);
    } else {
        c = ((fmi3InstantiateCoSimulationTYPE *)api->fns[F_INST])(name, id, "", fmi3False, fmi3True, fmi3False,
                                                                 fmi3False, NULL, 0, NULL, logger3, NULL);
        if (!c) exit(4);
        status = ((fmi3EnterInitializationModeTYPE *)api->fns[F_ENTER])(c, fmi3False, 0.0, 0.0, fmi3False, 0.0);
        status |= ((fmi3ExitInitializationModeTYPE *)api->fns[F_EXIT])(c);
    }
    if (status != 0) { fprintf(stderr, "probe: initialization failed\n"); exit(4); }
    return c;
}

static void report(const char *call, int status) {
    printf("call %s %d\n", call, status);
    fflush(stdout);
}

static int get_state(Api *a, void *c, void **s) {
    return a->fmi == 2 ? ((fmi2GetFMUstateTYPE *)a->fns[F_GET_STATE])(c, s)
                       : ((fmi3GetFMUStateTYPE *)a->fns[F_GET_STATE])(c, s);
}
static int set_state(Api *a, void *c, void *s) {
    return a->fmi == 2 ? ((fmi2SetFMUstateTYPE *)a->fns[F_SET_STATE])(c, s)
                       : ((fmi3SetFMUStateTYPE *)a->fns[F_SET_STATE])(c, s);
}
static int free_state(Api *a, void *c, void **s) {
    return a->fmi == 2 ? ((fmi2FreeFMUstateTYPE *)a->fns[F_FREE_STATE])(c, s)
                       : ((fmi3FreeFMUStateTYPE *)a->fns[F_FREE_STATE])(c, s);
}
static int state_size(Api *a, void *c, void *s, size_t *n) {
    return a->fmi == 2 ? ((fmi2SerializedFMUstateSizeTYPE *)a->fns[F_SIZE])(c, s, n)
                       : ((fmi3SerializedFMUStateSizeTYPE *)a->fns[F_SIZE])(c, s, n);
}
static int serialize(Api *a, void *c, void *s, unsigned char *b, size_t n) {
    return a->fmi == 2 ? ((fmi2SerializeFMUstateTYPE *)a->fns[F_SERIALIZE])(c, s, (fmi2Byte *)b, n)
                       : ((fmi3SerializeFMUStateTYPE *)a->fns[F_SERIALIZE])(c, s, (fmi3Byte *)b, n);
}
static int deserialize(Api *a, void *c, const unsigned char *b, size_t n, void **s) {
    return a->fmi == 2 ? ((fmi2DeSerializeFMUstateTYPE *)a->fns[F_DESERIALIZE])(c, (const fmi2Byte *)b, n, s)
                       : ((fmi3DeserializeFMUStateTYPE *)a->fns[F_DESERIALIZE])(c, (const fmi3Byte *)b, n, s);
}
static int do_step(Api *a, void *c, double t, double h) {
    if (a->fmi == 2) return ((fmi2DoStepTYPE *)a->fns[F_STEP])(c, t, h, fmi2True);
    {
        fmi3Boolean event, terminate, early;
        fmi3Float64 last;
        return ((fmi3DoStepTYPE *)a->fns[F_STEP])(c, t, h, fmi3True, &event, &terminate, &early, &last);
    }
}
static void free_instance(Api *a, void *c) {
    if (a->fmi == 2) ((fmi2FreeInstanceTYPE *)a->fns[F_FREE_INST])(c);
    else ((fmi3FreeInstanceTYPE *)a->fns[F_FREE_INST])(c);
}

/* a serialized state of c, malloc'd; its size in *n */
static unsigned char *serialized(Api *a, void *c, size_t *n) {
    void *s = NULL;
    unsigned char *bytes;
    report("get", get_state(a, c, &s));
    report("size", state_size(a, c, s, n));
    bytes = (unsigned char *)calloc(*n ? *n : 1, 1);
    report("serialize", serialize(a, c, s, bytes, *n));
    report("free", free_state(a, c, &s));
    return bytes;
}

int main(int argc, char **argv) {
    Api api, other, twin;
    const char *probe;
    void *c, *c2, *s = NULL, *s2 = NULL;
    if (argc < 5) { fprintf(stderr, "usage: state_probe PROBE FMI LIBRARY ID [OTHER ID] [TWIN ID]\n"); return 3; }
    probe = argv[1];
    load(&api, atoi(argv[2]), argv[3]);
    c = instance(&api, "probe", argv[4]);

    if (!strcmp(probe, "free-state-twice")) {
        report("get", get_state(&api, c, &s));
        s2 = s;
        report("free", free_state(&api, c, &s));
        report("free-again", free_state(&api, c, &s2));
    } else if (!strcmp(probe, "set-freed-state")) {
        report("get", get_state(&api, c, &s));
        s2 = s;
        report("free", free_state(&api, c, &s));
        report("set-freed", set_state(&api, c, s2));
    } else if (!strcmp(probe, "foreign-pointer")) {
        /* not an FMU state at all: host memory that happens to be passed */
        double *junk = (double *)calloc(4096, sizeof(double));
        void *p = junk;
        report("set-foreign", set_state(&api, c, p));
        report("free-foreign", free_state(&api, c, &p));
        free(junk);
    } else if (!strcmp(probe, "other-model-state")) {
        load(&other, api.fmi, argv[5]);
        c2 = instance(&other, "other", argv[6]);
        report("get-other", get_state(&other, c2, &s2));
        report("set-other", set_state(&api, c, s2));
        report("free-other-here", free_state(&api, c, &s2));
        report("free-other", free_state(&other, c2, &s2));
        free_instance(&other, c2);
    } else if (!strcmp(probe, "other-version-state")) {
        load(&twin, api.fmi == 2 ? 3 : 2, argv[7]);
        c2 = instance(&twin, "twin", argv[8]);
        report("get-twin", get_state(&twin, c2, &s2));
        report("set-twin", set_state(&api, c, s2));
        report("free-twin", free_state(&twin, c2, &s2));
        free_instance(&twin, c2);
    } else if (!strcmp(probe, "other-instance-state")) {
        c2 = instance(&api, "second", argv[4]);
        report("get-second", get_state(&api, c2, &s2));
        report("set-second", set_state(&api, c, s2));
        report("free-second-here", free_state(&api, c, &s2));
        report("free-second", free_state(&api, c2, &s2));
        free_instance(&api, c2);
    } else if (!strcmp(probe, "free-instance-twice")) {
        report("get", get_state(&api, c, &s));   /* freed with the instance */
        free_instance(&api, c);
        free_instance(&api, c);
        report("freed-twice", 0);
        printf("done\n");
        return 0;
    } else if (!strcmp(probe, "state-calls-on-a-freed-instance")) {
        report("get", get_state(&api, c, &s));   /* freed with the instance */
        free_instance(&api, c);
        s2 = s;
        report("free-state-of-freed", free_state(&api, c, &s2));
        report("set-state-of-freed", set_state(&api, c, s));
        printf("done\n");
        return 0;
    } else if (!strcmp(probe, "serialized-foreign")) {
        size_t n = 0;
        unsigned char *bytes;
        load(&other, api.fmi, argv[5]);
        c2 = instance(&other, "other", argv[6]);
        bytes = serialized(&other, c2, &n);
        report("deserialize-other", deserialize(&api, c, bytes, n, &s));
        free(bytes);
        free_instance(&other, c2);
    } else if (!strcmp(probe, "serialized-other-version")) {
        size_t n = 0;
        unsigned char *bytes;
        load(&twin, api.fmi == 2 ? 3 : 2, argv[7]);
        c2 = instance(&twin, "twin", argv[8]);
        bytes = serialized(&twin, c2, &n);
        report("deserialize-twin", deserialize(&api, c, bytes, n, &s));
        free(bytes);
        free_instance(&twin, c2);
    } else if (!strcmp(probe, "serialized-truncated")) {
        size_t n = 0;
        unsigned char *bytes = serialized(&api, c, &n);
        report("deserialize-short", deserialize(&api, c, bytes, n - 1, &s));
        report("deserialize-header", deserialize(&api, c, bytes, 40, &s));
        report("deserialize-empty", deserialize(&api, c, bytes, 0, &s));
        free(bytes);
    } else if (!strcmp(probe, "serialized-corrupted")) {
        size_t n = 0;
        unsigned char *bytes = serialized(&api, c, &n);
        bytes[n / 2] ^= 0x10;   /* one bit in the payload */
        report("deserialize-corrupted", deserialize(&api, c, bytes, n, &s));
        free(bytes);
    } else if (!strcmp(probe, "serialized-round-trip")) {
        size_t n = 0;
        unsigned char *bytes = serialized(&api, c, &n);
        report("deserialize", deserialize(&api, c, bytes, n, &s));
        report("set", set_state(&api, c, s));
        report("free", free_state(&api, c, &s));
        free(bytes);
    } else {
        fprintf(stderr, "probe: unknown probe %s\n", probe);
        return 3;
    }
    /* the instance is still usable after every refusal */
    report("step", do_step(&api, c, 0.0, 1e-3));
    free_instance(&api, c);
    printf("done\n");
    return 0;
}
