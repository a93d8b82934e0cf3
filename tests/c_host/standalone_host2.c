/* A small FMI 2.0 co-simulation host in C for the standalone FMU, for Linux and (compiled
 * with zig, run under wine) Windows: instantiate, initialize, step, save and restore and
 * serialize the state, terminate. Used by tests/test_standalone_fmu.py; the command line
 * and the output are described in standalone_host.h. */
#ifndef _WIN32
#define _POSIX_C_SOURCE 200809L   /* clock_gettime */
#endif
#include <stdarg.h>

#include "fmi2FunctionTypes.h"
#include "standalone_host.h"

static struct {
    fmi2InstantiateTYPE *Instantiate;
    fmi2FreeInstanceTYPE *FreeInstance;
    fmi2SetupExperimentTYPE *SetupExperiment;
    fmi2EnterInitializationModeTYPE *EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *ExitInitializationMode;
    fmi2TerminateTYPE *Terminate;
    fmi2DoStepTYPE *DoStep;
    fmi2GetRealTYPE *GetReal;
    fmi2SetRealTYPE *SetReal;
    fmi2SetIntegerTYPE *SetInteger;
    fmi2SetBooleanTYPE *SetBoolean;
    fmi2GetFMUstateTYPE *GetFMUstate;
    fmi2SetFMUstateTYPE *SetFMUstate;
    fmi2FreeFMUstateTYPE *FreeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *SerializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *SerializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *DeSerializeFMUstate;
} F;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env, (void)name;
    va_list ap;
    va_start(ap, message);
    fprintf(stderr, "LOG %d %s: ", (int)status, category ? category : "");
    vfprintf(stderr, message, ap);
    fprintf(stderr, "\n");
    va_end(ap);
}

static const fmi2CallbackFunctions CALLBACKS = {logger, calloc, free, NULL, NULL};

#define CALL(x)                                                               \
    do {                                                                      \
        const fmi2Status s_ = (x);                                            \
        if (s_ > fmi2Warning) {                                               \
            printf("FAILED %s status %d\n", #x, (int)s_);                     \
            return 3;                                                         \
        }                                                                     \
    } while (0)

#define LOAD(name)                                                            \
    do {                                                                      \
        *(void **)&F.name = symbol(lib, "fmi2" #name);                        \
        if (!F.name) {                                                        \
            printf("FAILED fmi2%s is not exported\n", #name);                 \
            return 3;                                                         \
        }                                                                     \
    } while (0)

static int load(const options *o, library *out)
{
    char path[4096];
    library_path(o, FMI2_PLATFORM, path, sizeof path);
    library lib = load_library(path);
    if (!lib) {
        printf("FAILED loading %s\n", path);
        return 3;
    }
    LOAD(Instantiate); LOAD(FreeInstance); LOAD(SetupExperiment);
    LOAD(EnterInitializationMode); LOAD(ExitInitializationMode); LOAD(Terminate);
    LOAD(DoStep); LOAD(GetReal); LOAD(SetReal); LOAD(SetInteger); LOAD(SetBoolean);
    LOAD(GetFMUstate); LOAD(SetFMUstate); LOAD(FreeFMUstate); LOAD(SerializedFMUstateSize);
    LOAD(SerializeFMUstate); LOAD(DeSerializeFMUstate);
    *out = lib;
    return 0;
}

static int initialize(const options *o, fmi2Component c)
{
    for (int i = 0; i < o->n_set; i++) {
        const unsigned vr = o->set_vr[i];
        const fmi2Integer n = (fmi2Integer)o->set_value[i];
        if (o->set_kind[i] == 'r') CALL(F.SetReal(c, &vr, 1, &o->set_value[i]));
        if (o->set_kind[i] == 'i') CALL(F.SetInteger(c, &vr, 1, &n));
        if (o->set_kind[i] == 'b') CALL(F.SetBoolean(c, &vr, 1, &n));
    }
    CALL(F.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, o->stop));
    CALL(F.EnterInitializationMode(c));
    CALL(F.ExitInitializationMode(c));
    return 0;
}

/* Steps from..n_steps-1; outputs after step k go to rows[k + 1] (compare: check instead,
 * *same cleared on the first difference). */
static int run(const options *o, fmi2Component c, long from, long n_steps, double *rows,
               int compare, int *same)
{
    double y[MAX_VARS];
    for (long k = from; k < n_steps; k++) {
        const double *u = inputs_of(o, k);
        if (u) CALL(F.SetReal(c, o->inputs, (size_t)o->n_inputs, u));
        CALL(F.DoStep(c, o->times[k], o->h[k], fmi2True));
        double *row = rows + (k + 1) * o->n_outputs;
        CALL(F.GetReal(c, o->outputs, (size_t)o->n_outputs, compare ? y : row));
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
        fmi2Component c = F.Instantiate("cycle", fmi2CoSimulation, o->token, "", &CALLBACKS,
                                        fmi2False, fmi2False);
        if (!c) {
            printf("FAILED fmi2Instantiate\n");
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
    fmi2Component c = F.Instantiate("host", fmi2CoSimulation, o.token, "", &CALLBACKS, fmi2False,
                                    fmi2False);
    if (!c) {
        printf("FAILED fmi2Instantiate\n");
        return 3;
    }
    if (o.check_maps) print_libpython_maps("instantiated");
    if (initialize(&o, c)) return 3;
    if (plan_steps(&o)) return 3;
    const long n_steps = o.n_steps;
    double *rows = malloc((size_t)(n_steps + 1) * (size_t)o.n_outputs * sizeof(double));
    CALL(F.GetReal(c, o.outputs, (size_t)o.n_outputs, rows));
    fmi2FMUstate saved = NULL;
    unsigned char *bytes = NULL;
    size_t size = 0;
    const long save_at = o.save_at >= 0 && o.save_at <= n_steps ? o.save_at : -1;
    const double started = wall_seconds();
    if (run(&o, c, 0, save_at >= 0 ? save_at : n_steps, rows, 0, NULL)) return 3;
    printf("STEP_SECONDS %.6f\n", wall_seconds() - started);
    if (save_at >= 0) {
        CALL(F.GetFMUstate(c, &saved));
        CALL(F.SerializedFMUstateSize(c, saved, &size));
        bytes = malloc(size);
        CALL(F.SerializeFMUstate(c, saved, (fmi2Byte *)bytes, size));
        if (run(&o, c, save_at, n_steps, rows, 0, NULL)) return 3;
        int same = 1;
        CALL(F.SetFMUstate(c, saved));
        if (run(&o, c, save_at, n_steps, rows, 1, &same)) return 3;
        printf("RESTORE_EQUAL %d\n", same);
        fmi2FMUstate copy = NULL;
        CALL(F.DeSerializeFMUstate(c, (const fmi2Byte *)bytes, size, &copy));
        CALL(F.SetFMUstate(c, copy));
        same = 1;
        if (run(&o, c, save_at, n_steps, rows, 1, &same)) return 3;
        printf("DESERIALIZE_EQUAL %d\n", same);
        CALL(F.FreeFMUstate(c, &copy));
        CALL(F.FreeFMUstate(c, &saved));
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
