/* The closed loop in a plain C host (no Python): the standalone crane FMU and, optionally,
 * the standalone controller FMU (FMI 2.0, Linux), in libcosim's fixed-step (Jacobi) order:
 * step both with the inputs they hold, then read every output and set every input. Without
 * the controller the crane is fed recorded commands (one row per step), so that the two
 * runs differ by the controller's cost alone.
 *
 *   closed_loop_host --crane DIR ID GUID --measured VR,.. --commands-vr VR,VR,VR
 *                    [--controller DIR ID GUID --ctl-measured VR,.. --ctl-commands VR,VR,VR]
 *                    [--commands FILE] [--real FMU VR=X] [--int FMU VR=N]
 *                    [--stop T] [--step H] [--repeat N]
 *   FMU is "crane" or "controller". Prints "SECONDS s" (the best of N runs' step loops) and
 *   "FINAL c1,c2,c3" (the last commands). Exit 0, 2 (usage), 3 (a call failed).
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

#define MAXV 64

typedef struct {
    void *lib;
    fmi2InstantiateTYPE *Instantiate;
    fmi2SetupExperimentTYPE *SetupExperiment;
    fmi2EnterInitializationModeTYPE *EnterInit;
    fmi2ExitInitializationModeTYPE *ExitInit;
    fmi2DoStepTYPE *DoStep;
    fmi2GetRealTYPE *GetReal;
    fmi2SetRealTYPE *SetReal;
    fmi2SetIntegerTYPE *SetInteger;
    fmi2TerminateTYPE *Terminate;
    fmi2FreeInstanceTYPE *FreeInstance;
    const char *dir, *id, *guid;
    unsigned set_vr[MAXV];
    double set_value[MAXV];
    char set_kind[MAXV];
    int n_set;
} fmu;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env;
    (void)name;
    if (status != fmi2OK) fprintf(stderr, "LOG %d %s: %s\n", (int)status, category, message);
}

static const fmi2CallbackFunctions CALLBACKS = {logger, calloc, free, NULL, NULL};

#define CALL(x) do { if ((x) > fmi2Warning) { printf("FAILED %s\n", #x); return 3; } } while (0)

static int load(fmu *f)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", f->dir, f->id);
    f->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!f->lib) {
        printf("FAILED dlopen %s\n", path);
        return 3;
    }
#define LOAD(field, name) if (!(*(void **)&f->field = dlsym(f->lib, name))) { printf("FAILED dlsym %s\n", name); return 3; }
    LOAD(Instantiate, "fmi2Instantiate") LOAD(SetupExperiment, "fmi2SetupExperiment")
    LOAD(EnterInit, "fmi2EnterInitializationMode") LOAD(ExitInit, "fmi2ExitInitializationMode")
    LOAD(DoStep, "fmi2DoStep") LOAD(GetReal, "fmi2GetReal") LOAD(SetReal, "fmi2SetReal")
    LOAD(SetInteger, "fmi2SetInteger") LOAD(Terminate, "fmi2Terminate")
    LOAD(FreeInstance, "fmi2FreeInstance")
    return 0;
}

static int start(fmu *f, fmi2Component *c)
{
    char uri[4200];
    snprintf(uri, sizeof uri, "file://%s/resources", f->dir);
    *c = f->Instantiate(f->id, fmi2CoSimulation, f->guid, uri, &CALLBACKS, fmi2False, fmi2False);
    if (!*c) {
        printf("FAILED fmi2Instantiate %s\n", f->id);
        return 3;
    }
    CALL(f->SetupExperiment(*c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CALL(f->EnterInit(*c));
    for (int i = 0; i < f->n_set; i++) {
        if (f->set_kind[i] == 'i') {
            const fmi2Integer v = (fmi2Integer)f->set_value[i];
            CALL(f->SetInteger(*c, &f->set_vr[i], 1, &v));
        } else
            CALL(f->SetReal(*c, &f->set_vr[i], 1, &f->set_value[i]));
    }
    CALL(f->ExitInit(*c));
    return 0;
}

static int parse_list(const char *text, unsigned *out, int *n)
{
    *n = 0;
    for (const char *p = text; p && *p && *n < MAXV;) {
        out[(*n)++] = (unsigned)strtoul(p, (char **)&p, 10);
        if (*p == ',') p++;
    }
    return *n > 0 ? 0 : -1;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv)
{
    fmu crane = {0}, ctl = {0};
    unsigned measured[MAXV], commands_vr[3], ctl_measured[MAXV], ctl_commands[3];
    int n_measured = 0, n3 = 0, n_ctl_measured = 0, has_ctl = 0;
    const char *commands_file = NULL;
    double stop = 45.0, step = 0.01;
    long repeat = 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--crane") && i + 3 < argc) {
            crane.dir = argv[++i]; crane.id = argv[++i]; crane.guid = argv[++i];
        } else if (!strcmp(a, "--controller") && i + 3 < argc) {
            ctl.dir = argv[++i]; ctl.id = argv[++i]; ctl.guid = argv[++i];
            has_ctl = 1;
        } else if (!strcmp(a, "--measured") && i + 1 < argc) parse_list(argv[++i], measured, &n_measured);
        else if (!strcmp(a, "--commands-vr") && i + 1 < argc) parse_list(argv[++i], commands_vr, &n3);
        else if (!strcmp(a, "--ctl-measured") && i + 1 < argc) parse_list(argv[++i], ctl_measured, &n_ctl_measured);
        else if (!strcmp(a, "--ctl-commands") && i + 1 < argc) parse_list(argv[++i], ctl_commands, &n3);
        else if (!strcmp(a, "--commands") && i + 1 < argc) commands_file = argv[++i];
        else if ((!strcmp(a, "--real") || !strcmp(a, "--int")) && i + 2 < argc) {
            fmu *f = !strcmp(argv[i + 1], "crane") ? &crane : &ctl;
            f->set_kind[f->n_set] = a[2];
            f->set_vr[f->n_set] = (unsigned)strtoul(argv[i + 2], NULL, 10);
            f->set_value[f->n_set++] = atof(strchr(argv[i + 2], '=') + 1);
            i += 2;
        } else if (!strcmp(a, "--stop") && i + 1 < argc) stop = atof(argv[++i]);
        else if (!strcmp(a, "--step") && i + 1 < argc) step = atof(argv[++i]);
        else if (!strcmp(a, "--repeat") && i + 1 < argc) repeat = atol(argv[++i]);
        else {
            fprintf(stderr, "usage: see closed_loop_host.c (%s)\n", a);
            return 2;
        }
    }
    const long n = (long)(stop / step + 0.5);
    double *recorded = calloc((size_t)n * 3 + 3, sizeof(double));
    if (commands_file) {
        FILE *fp = fopen(commands_file, "r");
        for (long k = 0; fp && k < n; k++)
            if (fscanf(fp, "%lf,%lf,%lf", &recorded[3 * k], &recorded[3 * k + 1], &recorded[3 * k + 2]) != 3) break;
        if (fp) fclose(fp);
    }
    if (load(&crane) || (has_ctl && load(&ctl))) return 3;
    double best = 1e300, u[3] = {0, 0, 0}, y[MAXV];
    for (long r = 0; r < repeat; r++) {
        fmi2Component cc, kc = NULL;
        if (start(&crane, &cc) || (has_ctl && start(&ctl, &kc))) return 3;
        if (has_ctl) {          /* the initial exchange, as libcosim does */
            CALL(crane.GetReal(cc, measured, (size_t)n_measured, y));
            CALL(ctl.GetReal(kc, ctl_commands, 3, u));
            CALL(crane.SetReal(cc, commands_vr, 3, u));
            CALL(ctl.SetReal(kc, ctl_measured, (size_t)n_ctl_measured, y));
        }
        const double t0 = now();
        for (long k = 0; k < n; k++) {
            const double t = (double)k * step, h = (double)(k + 1) * step - t;
            CALL(crane.DoStep(cc, t, h, fmi2True));
            if (has_ctl) {
                CALL(ctl.DoStep(kc, t, h, fmi2True));
                CALL(crane.GetReal(cc, measured, (size_t)n_measured, y));
                CALL(ctl.GetReal(kc, ctl_commands, 3, u));
                CALL(crane.SetReal(cc, commands_vr, 3, u));
                CALL(ctl.SetReal(kc, ctl_measured, (size_t)n_ctl_measured, y));
            } else {
                CALL(crane.GetReal(cc, measured, (size_t)n_measured, y));
                memcpy(u, recorded + 3 * k, sizeof u);
                CALL(crane.SetReal(cc, commands_vr, 3, u));
            }
        }
        const double seconds = now() - t0;
        if (seconds < best) best = seconds;
        crane.Terminate(cc);
        crane.FreeInstance(cc);
        if (has_ctl) {
            ctl.Terminate(kc);
            ctl.FreeInstance(kc);
        }
    }
    printf("SECONDS %.6f\nFINAL %.17g,%.17g,%.17g\n", best, u[0], u[1], u[2]);
    free(recorded);
    return 0;
}
