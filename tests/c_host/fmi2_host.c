/*
 * A minimal FMI 2.0 co-simulation host in plain C, with no Python in it: what OMSimulator,
 * the FMI compliance checker or any C/C++ simulation tool does with an FMU, reduced to the
 * calls that matter.  Used by tests/support/fmi2_host.py.
 *
 *   fmi2_host [options] FMU_OR_FOLDER
 *     FMU_OR_FOLDER        an extracted FMU folder, or an .fmu file (unpacked with unzip)
 *     --stop T             stop time (default 10)
 *     --step H             communication step (default 0.01)
 *     --inputs FILE        CSV: a header of input names, then one row per step (the values
 *                          set before that step; the last row is held)
 *     --set NAME=VALUE     set a Real/Integer/Boolean variable of instance 1 before init
 *     --set2 NAME=VALUE    the same for instance 2
 *     --instances N        1 or 2 instances, stepped interleaved (default 1)
 *     --logging            instantiate with loggingOn = fmi2True
 *     --tolerate-errors    when fmi2DoStep does not return fmi2OK: print STEP_STATUS, call
 *                          fmi2Reset (print RESET_STATUS), stop stepping that instance only
 *     --misuse             after initialization, make wrong fmi2SetReal/fmi2GetReal calls on
 *                          instance 1 (print "MISUSE <what> <status>" for each), then run
 *
 * Output (stdout): "# name,name,..." then, per instance and communication point,
 * "i,t,v1,v2,..." with every Real output in modelDescription order, %.17g.
 * Log messages go to stderr as "LOG <instance> <status> <category>: <message>".
 * Exit status: 0 ok, 2 usage, 3 fmi2Instantiate failed, 4 another FMI call failed.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

static struct {
    fmi2Component (*Instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String, const fmi2CallbackFunctions *,
                                 fmi2Boolean, fmi2Boolean);
    void (*FreeInstance)(fmi2Component);
    fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
    fmi2Status (*EnterInitializationMode)(fmi2Component);
    fmi2Status (*ExitInitializationMode)(fmi2Component);
    fmi2Status (*Terminate)(fmi2Component);
    fmi2Status (*Reset)(fmi2Component);
    fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
    fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
    fmi2Status (*SetReal)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]);
    fmi2Status (*SetInteger)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[]);
    fmi2Status (*SetBoolean)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Boolean[]);
} fmi;

static const char *status_name(fmi2Status s)
{
    static const char *n[] = {"fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending"};
    return (s >= 0 && s <= fmi2Pending) ? n[s] : "?";
}

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env;
    char buf[16384];
    va_list ap;
    va_start(ap, message);
    vsnprintf(buf, sizeof buf, message ? message : "", ap);
    va_end(ap);
    fprintf(stderr, "LOG %s %s %s: %s\n", name ? name : "", status_name(status), category ? category : "", buf);
    fflush(stderr);
}

#include "host_common.h"

/* ---- main ---- */

static int set_value(fmi2Component c, const char *assignment)
{
    char name[256];
    const char *eq = strchr(assignment, '=');
    if (!eq || (size_t)(eq - assignment) >= sizeof name) return -1;
    memcpy(name, assignment, (size_t)(eq - assignment));
    name[eq - assignment] = 0;
    Var *v = find_var(name);
    if (!v) { fprintf(stderr, "no variable %s\n", name); return -1; }
    if (strcmp(v->type, "Real") == 0) {
        double x = strtod(eq + 1, NULL);
        return fmi.SetReal(c, &v->vr, 1, &x) == fmi2OK ? 0 : -1;
    }
    if (strcmp(v->type, "Integer") == 0) {
        int x = atoi(eq + 1);
        return fmi.SetInteger(c, &v->vr, 1, &x) == fmi2OK ? 0 : -1;
    }
    if (strcmp(v->type, "Boolean") == 0) {
        int x = strcmp(eq + 1, "true") == 0 || strcmp(eq + 1, "1") == 0;
        return fmi.SetBoolean(c, &v->vr, 1, &x) == fmi2OK ? 0 : -1;
    }
    return -1;
}

/* Wrong calls in step mode: set the first Real parameter, the first Real output, the first
 * variable that is not Real; get an unknown value reference (after a valid one), get a
 * variable that is not Real. Each must fail and change nothing. */
static void misuse(fmi2Component c)
{
    Var *par = NULL, *out = NULL, *other = NULL;
    for (int i = 0; i < nvars; i++) {
        Var *v = &vars[i];
        int real = strcmp(v->type, "Real") == 0;
        if (real && !par && strcmp(v->causality, "parameter") == 0) par = v;
        if (real && !out && strcmp(v->causality, "output") == 0) out = v;
        if (!real && !other) other = v;
    }
    double x[2] = {1.0, 1.0};
    unsigned unknown[2] = {out ? out->vr : 0, 1000000};
    if (par) printf("MISUSE set_parameter %s\n", status_name(fmi.SetReal(c, &par->vr, 1, x)));
    if (out) printf("MISUSE set_output %s\n", status_name(fmi.SetReal(c, &out->vr, 1, x)));
    if (other) printf("MISUSE set_wrong_type %s\n", status_name(fmi.SetReal(c, &other->vr, 1, x)));
    printf("MISUSE get_unknown %s\n", status_name(fmi.GetReal(c, unknown, 2, x)));
    if (other) printf("MISUSE get_wrong_type %s\n", status_name(fmi.GetReal(c, &other->vr, 1, x)));
    fflush(stdout);
}

#define LOAD(field, sym)                                                               \
    do {                                                                               \
        *(void **)&fmi.field = dlsym(lib, sym);                                        \
        if (!fmi.field) { fprintf(stderr, "%s missing: %s\n", sym, dlerror()); return 4; } \
    } while (0)

int main(int argc, char **argv)
{
    double stop = 10.0, step = 0.01;
    const char *inputs = NULL, *fmu = NULL;
    const char *sets[2][64];
    int nsets[2] = {0, 0}, ninst = 1, logging = 0, tolerate = 0, wrong_calls = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--stop") && i + 1 < argc) stop = atof(argv[++i]);
        else if (!strcmp(argv[i], "--step") && i + 1 < argc) step = atof(argv[++i]);
        else if (!strcmp(argv[i], "--inputs") && i + 1 < argc) inputs = argv[++i];
        else if (!strcmp(argv[i], "--set") && i + 1 < argc && nsets[0] < 64) sets[0][nsets[0]++] = argv[++i];
        else if (!strcmp(argv[i], "--set2") && i + 1 < argc && nsets[1] < 64) sets[1][nsets[1]++] = argv[++i];
        else if (!strcmp(argv[i], "--instances") && i + 1 < argc) ninst = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--logging")) logging = 1;
        else if (!strcmp(argv[i], "--tolerate-errors")) tolerate = 1;
        else if (!strcmp(argv[i], "--misuse")) wrong_calls = 1;
        else if (argv[i][0] != '-' && !fmu) fmu = argv[i];
        else { fprintf(stderr, "bad argument %s\n", argv[i]); return 2; }
    }
    if (!fmu || ninst < 1 || ninst > 2) { fprintf(stderr, "usage: fmi2_host [options] FMU_OR_FOLDER\n"); return 2; }

    char dir[4096];
    size_t len = strlen(fmu);
    if (len > 4 && strcmp(fmu + len - 4, ".fmu") == 0) {
        char tmpl[] = "/tmp/fmi2_host_XXXXXX";
        if (!mkdtemp(tmpl)) { perror("mkdtemp"); return 4; }
        snprintf(dir, sizeof dir, "%s", tmpl);
        pid_t pid = fork();
        if (pid == 0) {
            execlp("unzip", "unzip", "-q", "-o", fmu, "-d", dir, (char *)NULL);
            _exit(127);
        }
        int st = 0;
        waitpid(pid, &st, 0);
        if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) { fprintf(stderr, "unzip %s failed\n", fmu); return 4; }
    } else if (!realpath(fmu, dir)) {
        perror(fmu);
        return 2;
    }

    char path[8192];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    if (parse_model_description(path) != 0) { fprintf(stderr, "cannot read %s\n", path); return 4; }
    if (inputs && read_inputs(inputs) != 0) { fprintf(stderr, "cannot read inputs %s\n", inputs); return 2; }

    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, model_id);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen failed: %s\n", dlerror()); return 4; }
    LOAD(Instantiate, "fmi2Instantiate");
    LOAD(FreeInstance, "fmi2FreeInstance");
    LOAD(SetupExperiment, "fmi2SetupExperiment");
    LOAD(EnterInitializationMode, "fmi2EnterInitializationMode");
    LOAD(ExitInitializationMode, "fmi2ExitInitializationMode");
    LOAD(Terminate, "fmi2Terminate");
    LOAD(Reset, "fmi2Reset");
    LOAD(DoStep, "fmi2DoStep");
    LOAD(GetReal, "fmi2GetReal");
    LOAD(SetReal, "fmi2SetReal");
    LOAD(SetInteger, "fmi2SetInteger");
    LOAD(SetBoolean, "fmi2SetBoolean");

    unsigned out_vr[4096];
    int nout = 0;
    printf("# ");
    for (int i = 0; i < nvars; i++)
        if (!strcmp(vars[i].causality, "output") && !strcmp(vars[i].type, "Real")) {
            printf("%s%s", nout ? "," : "", vars[i].name);
            out_vr[nout++] = vars[i].vr;
        }
    printf("\n");

    char uri[8300];
    snprintf(uri, sizeof uri, "file://%s/resources", dir);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c[2] = {NULL, NULL};
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (int k = 0; k < ninst; k++) {
        char name[32];
        snprintf(name, sizeof name, "inst%d", k + 1);
        c[k] = fmi.Instantiate(name, fmi2CoSimulation, guid, uri, &cb, 0, logging);
        if (!c[k]) {
            printf("INSTANTIATE_FAILED %s\n", name);
            fflush(stdout);
            return 3;
        }
        for (int j = 0; j < nsets[k]; j++)
            if (set_value(c[k], sets[k][j]) != 0) { fprintf(stderr, "cannot set %s\n", sets[k][j]); return 4; }
        if (fmi.SetupExperiment(c[k], 0, 0.0, 0.0, 1, stop) > fmi2Warning ||
            fmi.EnterInitializationMode(c[k]) > fmi2Warning || fmi.ExitInitializationMode(c[k]) > fmi2Warning) {
            printf("INIT_FAILED %s\n", name);
            return 4;
        }
    }
    if (wrong_calls) misuse(c[0]);
    double y[4096];
    long nsteps = (long)(stop / step + 0.5);
    int rc = 0, alive[2] = {1, 1};
    for (long n = 0; n <= nsteps && rc == 0; n++) {
        double t = n * step;
        for (int k = 0; k < ninst && rc == 0; k++) {
            if (!alive[k]) continue;
            if (fmi.GetReal(c[k], out_vr, (size_t)nout, y) > fmi2Warning) { printf("GETREAL_FAILED\n"); rc = 4; break; }
            printf("%d,%.17g", k + 1, t);
            for (int j = 0; j < nout; j++) printf(",%.17g", y[j]);
            printf("\n");
            if (n == nsteps) continue;
            if (ninputs) {
                long r = n < nrows ? n : nrows - 1;
                if (r >= 0 && fmi.SetReal(c[k], input_vr, (size_t)ninputs, rows + r * ninputs) > fmi2Warning) {
                    printf("SETREAL_FAILED\n");
                    rc = 4;
                    break;
                }
            }
            fmi2Status s = fmi.DoStep(c[k], t, step, 1);
            if (s != fmi2OK) {
                printf("STEP_STATUS %d %.17g %s\n", k + 1, t, status_name(s));
                if (!tolerate) { rc = 4; break; }
                alive[k] = 0;
                printf("RESET_STATUS %d %s\n", k + 1, status_name(fmi.Reset(c[k])));
            }
        }
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    for (int k = 0; k < ninst; k++) {
        fmi.Terminate(c[k]);
        fmi.FreeInstance(c[k]);
    }
    printf("DONE %.3f\n", (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec));
    fflush(stdout);
    return rc;
}
