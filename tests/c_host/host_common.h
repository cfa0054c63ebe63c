/* The part of our minimal C co-simulation hosts (tests only, no Python in them) that is
 * the same for FMI 2.0 (fmi_host.c) and FMI 3.0 (fmi3_host.c): the options, the order of
 * calls and the output. Each host includes it once and keeps only its binding.
 *
 * A host loads one or more unzipped FMUs, instantiates them with logging on (a logger
 * that prints every FMU message to stderr, so that a failure shows the FMU's own
 * reason), initializes them, and steps them with a fixed communication step in the
 * order they were given:
 *
 *   at each communication point t_k = k * h:
 *     1. for each link (in order): out = get(source); set(destination, out)
 *     2. for each driven input: set(input, base + slope * t_k)
 *     3. print every recorded output as C99 hex floats (%a: exact)
 *     4. doStep(t_k, h) on every FMU, in order
 *   after the last step the recorded outputs at t_N are printed once more.
 *
 * Usage (value references and IDs come from the modelDescription.xml, which the caller reads):
 *   HOST STEPS H [options] -c NAME LIBRARY ID RESOURCES ...
 *     -c NAME LIBRARY ID RESOURCES        load an FMU (components are 0, 1, ...); ID is the
 *                                         GUID (FMI 2.0) or instantiation token (FMI 3.0),
 *                                         RESOURCES the resource URI or path
 *     -p COMP VR VALUE                    set a real parameter before initialization
 *     -i COMP VR BASE SLOPE               drive a real input with base + slope * t
 *     -l SRC_COMP SRC_VR DST_COMP DST_VR  link an output to an input
 *     -o COMP VR                          record a real output
 *     --no-free                           skip Terminate/FreeInstance
 *     --dlclose                           dlclose every library before exit
 *
 * Exit status: 0 on success; 2 loading the library or a symbol failed; 3 bad arguments;
 * 4 the instantiate function returned NULL; 5 initialization failed; 6 a step failed;
 * 7 getting or setting a real failed. What happens *after* main returns (static
 * destructors, library destructors) is what the exit tests look at.
 *
 * Before including this header a host defines
 *   HostFunctions   a struct of the FMI functions it calls (looked up by load_functions), among
 *                   them `terminate` and `free_instance` (fmi2/fmi3 Terminate and FreeInstance)
 *   HOST_FMI        "fmi2" or "fmi3": the prefix of the FMI function names in its messages
 * and after it the functions declared below.
 */
#ifndef FTLM_TEST_HOST_COMMON_H
#define FTLM_TEST_HOST_COMMON_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Loading a library: dlopen on POSIX, LoadLibrary on Windows (the same host, cross-compiled
 * with mingw-w64, steps the win64 binaries under wine). */
#ifdef _WIN32
#include <windows.h>
static void *open_library(const char *path) { return (void *)LoadLibraryA(path); }
static void *library_symbol(void *library, const char *name) {
    return (void *)GetProcAddress((HMODULE)library, name);
}
static void close_library(void *library) { FreeLibrary((HMODULE)library); }
static const char *library_error(void) {
    static char text[40];
    snprintf(text, sizeof text, "Windows error %lu", (unsigned long)GetLastError());
    return text;
}
#else
#include <dlfcn.h>
static void *open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *library_symbol(void *library, const char *name) { return dlsym(library, name); }
static void close_library(void *library) { dlclose(library); }
static const char *library_error(void) { return dlerror(); }
#endif

#define MAX_ITEMS 64

typedef struct {
    const char *name;
    void *library;
    void *instance;     /* fmi2Component / fmi3Instance */
    HostFunctions fn;
} Component;

typedef struct { int comp; unsigned int vr; double base, slope; } DrivenInput;
typedef struct { int src, dst; unsigned int src_vr, dst_vr; } Link;
typedef struct { int comp; unsigned int vr; } Output;
typedef struct { int comp; unsigned int vr; double value; } Parameter;

/* the binding: each returns 1 on success (after printing why not, where there is a reason) */
static int load_functions(Component *c);
/* instantiate with logging on and enter initialization mode: 0, or the exit status (4 or 5) */
static int instantiate(Component *c, const char *id, const char *resources);
static int exit_initialization(Component *c);
static int get_real(Component *c, unsigned int vr, double *value);
static int set_real(Component *c, unsigned int vr, double value);
static int do_step(Component *c, double t, double h);

static void terminate_and_free(Component *c) {
    c->fn.terminate(c->instance);
    c->fn.free_instance(c->instance);
}

static void print_outputs(Component *comps, const Output *outs, int n_outs, double t, int *ok) {
    printf("%a", t);
    for (int i = 0; i < n_outs; i++) {
        double v = 0.0;
        if (!get_real(&comps[outs[i].comp], outs[i].vr, &v)) *ok = 0;
        printf(" %a", v);
    }
    putchar('\n');
}

static int host_main(int argc, char **argv, const char *program) {
    static Component comps[MAX_ITEMS];
    static DrivenInput inputs[MAX_ITEMS];
    static Link links[MAX_ITEMS];
    static Output outs[MAX_ITEMS];
    static Parameter params[MAX_ITEMS];
    int n_comps = 0, n_inputs = 0, n_links = 0, n_outs = 0, n_params = 0, free_at_end = 1, close_at_end = 0;
    const char *ids[MAX_ITEMS], *resources[MAX_ITEMS];

    if (argc < 3) { fprintf(stderr, "usage: %s STEPS H [options]\n", program); return 3; }
    long steps = strtol(argv[1], NULL, 10);
    double h = strtod(argv[2], NULL);
    for (int a = 3; a < argc; a++) {
        const char *opt = argv[a];
#define NEED(n) if (a + (n) >= argc || n_comps >= MAX_ITEMS) { fprintf(stderr, "host: bad %s\n", opt); return 3; }
#define VR(text) ((unsigned int)strtoul((text), NULL, 10))
        if (!strcmp(opt, "-c")) {
            NEED(4)
            Component *c = &comps[n_comps];
            c->name = argv[a + 1];
            c->library = open_library(argv[a + 2]);
            if (!c->library) { fprintf(stderr, "host: loading %s failed: %s\n", argv[a + 2], library_error()); return 2; }
            if (!load_functions(c)) return 2;
            ids[n_comps] = argv[a + 3];
            resources[n_comps] = argv[a + 4];
            n_comps++;
            a += 4;
        } else if (!strcmp(opt, "-p")) {
            NEED(3)
            params[n_params++] = (Parameter){atoi(argv[a + 1]), VR(argv[a + 2]), strtod(argv[a + 3], NULL)};
            a += 3;
        } else if (!strcmp(opt, "-i")) {
            NEED(4)
            inputs[n_inputs++] = (DrivenInput){atoi(argv[a + 1]), VR(argv[a + 2]), strtod(argv[a + 3], NULL),
                                               strtod(argv[a + 4], NULL)};
            a += 4;
        } else if (!strcmp(opt, "-l")) {
            NEED(4)
            links[n_links++] = (Link){atoi(argv[a + 1]), atoi(argv[a + 3]), VR(argv[a + 2]), VR(argv[a + 4])};
            a += 4;
        } else if (!strcmp(opt, "-o")) {
            NEED(2)
            outs[n_outs++] = (Output){atoi(argv[a + 1]), VR(argv[a + 2])};
            a += 2;
        } else if (!strcmp(opt, "--no-free")) {
            free_at_end = 0;
        } else if (!strcmp(opt, "--dlclose")) {
            close_at_end = 1;
        } else {
            fprintf(stderr, "host: unknown option %s\n", opt);
            return 3;
        }
#undef VR
#undef NEED
    }

    for (int i = 0; i < n_comps; i++) {
        int status = instantiate(&comps[i], ids[i], resources[i]);
        if (status) return status;
    }
    for (int i = 0; i < n_params; i++)
        if (!set_real(&comps[params[i].comp], params[i].vr, params[i].value)) return 7;
    for (int i = 0; i < n_comps; i++) {
        if (!exit_initialization(&comps[i])) {
            fprintf(stderr, "host: %s: " HOST_FMI "ExitInitializationMode failed\n", comps[i].name);
            return 5;
        }
    }

    int ok = 1;
    for (long k = 0; k <= steps; k++) {
        double t = (double)k * h;
        for (int i = 0; i < n_links; i++) {
            double v;
            if (!get_real(&comps[links[i].src], links[i].src_vr, &v) ||
                !set_real(&comps[links[i].dst], links[i].dst_vr, v)) return 7;
        }
        for (int i = 0; i < n_inputs; i++)
            if (!set_real(&comps[inputs[i].comp], inputs[i].vr, inputs[i].base + inputs[i].slope * t)) return 7;
        print_outputs(comps, outs, n_outs, t, &ok);
        if (!ok) return 7;
        if (k == steps) break;
        for (int i = 0; i < n_comps; i++)
            if (!do_step(&comps[i], t, h)) return 6;
    }
    fflush(stdout);
    if (free_at_end)
        for (int i = 0; i < n_comps; i++) terminate_and_free(&comps[i]);
    if (close_at_end)
        for (int i = n_comps - 1; i >= 0; i--) close_library(comps[i].library);
    fprintf(stderr, "host: done\n");
    return 0;
}

/* look one FMI function up into c->fn.field (the FMI headers' <name>TYPE) */
#define LOAD(field, symbol)                                                               \
    c->fn.field = (symbol##TYPE *)library_symbol(c->library, #symbol);                    \
    if (!c->fn.field) { fprintf(stderr, "host: %s: no symbol %s\n", c->name, #symbol); return 0; }

#endif
