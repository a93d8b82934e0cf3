/* A small FMI 3.0 co-simulation host in C for the standalone FMU, for Linux and (compiled
 * with zig, run under wine) Windows: instantiate, initialize, step, save and restore and
 * serialize the state, terminate. Used by tests/test_fmi3.py; the command line and the
 * output are described in standalone_host.h (the same as standalone_host2.c's). */
#ifndef _WIN32
#define _POSIX_C_SOURCE 200809L   /* clock_gettime */
#endif
#include "fmi3FunctionTypes.h"
#include "standalone_host.h"

static struct {
    fmi3InstantiateCoSimulationTYPE *InstantiateCoSimulation;
    fmi3FreeInstanceTYPE *FreeInstance;
    fmi3EnterInitializationModeTYPE *EnterInitializationMode;
    fmi3ExitInitializationModeTYPE *ExitInitializationMode;
    fmi3TerminateTYPE *Terminate;
    fmi3DoStepTYPE *DoStep;
    fmi3GetFloat64TYPE *GetFloat64;
    fmi3SetFloat64TYPE *SetFloat64;
    fmi3SetInt32TYPE *SetInt32;
    fmi3SetBooleanTYPE *SetBoolean;
    fmi3GetFMUStateTYPE *GetFMUState;
    fmi3SetFMUStateTYPE *SetFMUState;
    fmi3FreeFMUStateTYPE *FreeFMUState;
    fmi3SerializedFMUStateSizeTYPE *SerializedFMUStateSize;
    fmi3SerializeFMUStateTYPE *SerializeFMUState;
    fmi3DeserializeFMUStateTYPE *DeserializeFMUState;
} F;

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message)
{
    (void)env;
    fprintf(stderr, "LOG %d %s: %s\n", (int)status, category ? category : "", message);
}

#define CALL(x)                                                               \
    do {                                                                      \
        const fmi3Status s_ = (x);                                            \
        if (s_ > fmi3Warning) {                                               \
            printf("FAILED %s status %d\n", #x, (int)s_);                     \
            return 3;                                                         \
        }                                                                     \
    } while (0)

#define LOAD(name)                                                            \
    do {                                                                      \
        *(void **)&F.name = symbol(lib, "fmi3" #name);                        \
        if (!F.name) {                                                        \
            printf("FAILED fmi3%s is not exported\n", #name);                 \
            return 3;                                                         \
        }                                                                     \
    } while (0)

static int load(const options *o, library *out)
{
    char path[4096];
    library_path(o, FMI3_PLATFORM, path, sizeof path);
    library lib = load_library(path);
    if (!lib) {
        printf("FAILED loading %s\n", path);
        return 3;
    }
    LOAD(InstantiateCoSimulation); LOAD(FreeInstance); LOAD(EnterInitializationMode);
    LOAD(ExitInitializationMode); LOAD(Terminate); LOAD(DoStep); LOAD(GetFloat64);
    LOAD(SetFloat64); LOAD(SetInt32); LOAD(SetBoolean); LOAD(GetFMUState); LOAD(SetFMUState);
    LOAD(FreeFMUState); LOAD(SerializedFMUStateSize); LOAD(SerializeFMUState);
    LOAD(DeserializeFMUState);
    *out = lib;
    return 0;
}

static int initialize(const options *o, fmi3Instance c)
{
    for (int i = 0; i < o->n_set; i++) {
        const unsigned vr = o->set_vr[i];
        const fmi3Int32 n = (fmi3Int32)o->set_value[i];
        const fmi3Boolean b = o->set_value[i] != 0;
        if (o->set_kind[i] == 'r') CALL(F.SetFloat64(c, &vr, 1, &o->set_value[i], 1));
        if (o->set_kind[i] == 'i') CALL(F.SetInt32(c, &vr, 1, &n, 1));
        if (o->set_kind[i] == 'b') CALL(F.SetBoolean(c, &vr, 1, &b, 1));
    }
    CALL(F.EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3True, o->stop));
    CALL(F.ExitInitializationMode(c));
    return 0;
}

/* Steps from..n_steps-1; outputs after step k go to rows[k + 1] (compare: check instead,
 * *same cleared on the first difference). */
static int run(const options *o, fmi3Instance c, long from, long n_steps, double *rows,
               int compare, int *same)
{
    double y[MAX_VARS], reached;
    fmi3Boolean event, terminate, early;
    for (long k = from; k < n_steps; k++) {
        const double *u = inputs_of(o, k);
        if (u) CALL(F.SetFloat64(c, o->inputs, (size_t)o->n_inputs, u, (size_t)o->n_inputs));
        CALL(F.DoStep(c, o->times[k], o->h[k], fmi3True, &event, &terminate, &early, &reached));
        double *row = rows + (k + 1) * o->n_outputs;
        CALL(F.GetFloat64(c, o->outputs, (size_t)o->n_outputs, compare ? y : row,
                          (size_t)o->n_outputs));
        if (compare && memcmp(y, row, (size_t)o->n_outputs * sizeof(double)) != 0) *same = 0;
    }
    return 0;
}

static int cycles(const options *o)
{
    const long before = resident_kb();
    for (long i = 0; i < o->cycles; i++) {
        library lib;
        if (load(o, &lib)) return 3;
        fmi3Instance c = F.InstantiateCoSimulation("cycle", o->token, "", fmi3False, fmi3False,
                                                   fmi3False, fmi3False, NULL, 0, NULL, logger,
                                                   NULL);
        if (!c) {
            printf("FAILED fmi3InstantiateCoSimulation\n");
            return 3;
        }
        F.FreeInstance(c);
        unload_library(lib);
    }
    printf("RSS_KB %ld %ld\n", before, resident_kb());
    return 0;
}

int main(int argc, char **argv)
{
    options o;
    if (parse_options(argc, argv, &o) != 0) {
        fprintf(stderr, "usage: see standalone_host.h\n");
        return 2;
    }
    if (o.cycles) return cycles(&o);
    library lib;
    if (load(&o, &lib)) return 3;
    fmi3Instance c = F.InstantiateCoSimulation("host", o.token, "", fmi3False, fmi3False,
                                               fmi3False, fmi3False, NULL, 0, NULL, logger, NULL);
    if (!c) {
        printf("FAILED fmi3InstantiateCoSimulation\n");
        return 3;
    }
    if (o.check_maps) print_libpython_maps("instantiated");
    if (initialize(&o, c)) return 3;
    if (plan_steps(&o)) return 3;
    const long n_steps = o.n_steps;
    double *rows = malloc((size_t)(n_steps + 1) * (size_t)o.n_outputs * sizeof(double));
    CALL(F.GetFloat64(c, o.outputs, (size_t)o.n_outputs, rows, (size_t)o.n_outputs));
    fmi3FMUState saved = NULL;
    unsigned char *bytes = NULL;
    size_t size = 0;
    const long save_at = o.save_at >= 0 && o.save_at <= n_steps ? o.save_at : -1;
    const double started = wall_seconds();
    if (run(&o, c, 0, save_at >= 0 ? save_at : n_steps, rows, 0, NULL)) return 3;
    printf("STEP_SECONDS %.6f\n", wall_seconds() - started);
    if (save_at >= 0) {
        CALL(F.GetFMUState(c, &saved));
        CALL(F.SerializedFMUStateSize(c, saved, &size));
        bytes = malloc(size);
        CALL(F.SerializeFMUState(c, saved, bytes, size));
        if (run(&o, c, save_at, n_steps, rows, 0, NULL)) return 3;
        int same = 1;
        CALL(F.SetFMUState(c, saved));
        if (run(&o, c, save_at, n_steps, rows, 1, &same)) return 3;
        printf("RESTORE_EQUAL %d\n", same);
        fmi3FMUState copy = NULL;
        CALL(F.DeserializeFMUState(c, bytes, size, &copy));
        CALL(F.SetFMUState(c, copy));
        same = 1;
        if (run(&o, c, save_at, n_steps, rows, 1, &same)) return 3;
        printf("DESERIALIZE_EQUAL %d\n", same);
        CALL(F.FreeFMUState(c, &copy));
        CALL(F.FreeFMUState(c, &saved));
        free(bytes);
    }
    if (o.check_maps) print_libpython_maps("after-run");
    for (long k = 0; k <= n_steps; k++) print_row(o.times[k], rows + k * o.n_outputs, o.n_outputs);
    CALL(F.Terminate(c));
    F.FreeInstance(c);
    unload_library(lib);
    free(rows);
    printf("DONE\n");
    return 0;
}
