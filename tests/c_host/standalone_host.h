/* What the standalone FMUs' C hosts (standalone_host2.c for FMI 2.0, standalone_host3.c for
 * FMI 3.0) share: loading a shared library on Linux and Windows, the command line, the
 * inputs, the output rows, the process's memory. Plain C99 and the system's own API only, so
 * that the same host runs on Linux and, cross-compiled, under wine.
 *
 * Command line (value references are given by the test, which reads the modelDescription):
 *   --dir FMU_DIR       the extracted FMU
 *   --id ID             modelIdentifier
 *   --token TOKEN       guid (FMI 2) or instantiationToken (FMI 3)
 *   --outputs VR,VR,..  outputs printed at every communication point
 *   --inputs-vr VR,..   the Real inputs, set before every step from --inputs
 *   --inputs FILE       one row of input values per step (comma-separated; the last is held)
 *   --real VR=X, --int VR=N, --bool VR=0|1   a start value, set before initialization
 *   --stop T --step H   the run (default 10 s at 0.01 s)
 *   --accumulate        the communication points as a master that sums its steps has them:
 *                       t += H while t < T, the last step T - t (shorter than H where the
 *                       sum falls short of T); by default t_k = k H, steps ending on the grid
 *   --save-at K         after K steps save the state (and serialize it), run to the end,
 *                       then restore it and deserialize it and repeat the rest of the run
 *                       from there: prints "RESTORE_EQUAL 1" and "DESERIALIZE_EQUAL 1" if
 *                       every output is bit for bit the same as the first time
 *   --check-maps        (Linux) print "MAPS_LIBPYTHON n": lines of /proc/self/maps naming
 *                       libpython, after instantiation and after the run
 *   --cycles N          only load, instantiate, free and unload N times; print
 *                       "RSS_KB before after" (Linux)
 * Output: "t,y1,y2,..." per communication point (%.17g); "STEP_SECONDS s": the wall time of
 * the run's steps (inputs, doStep, outputs; Linux); log messages on stderr as
 * "LOG <status> <category>: <message>". Exit status 0, 2 (usage), 3 (a call failed).
 */
#ifndef STANDALONE_HOST_H
#define STANDALONE_HOST_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <time.h>   /* clock_gettime: the host defines _POSIX_C_SOURCE before any include */
#ifdef _WIN32
#include <windows.h>
typedef HMODULE library;
#define PLATFORM_SUFFIX ".dll"
#define FMI2_PLATFORM "win64"
#define FMI3_PLATFORM "x86_64-windows"
static library load_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(library lib, const char *name) { return (void *)GetProcAddress(lib, name); }
static void unload_library(library lib) { FreeLibrary(lib); }
#else
#include <dlfcn.h>
typedef void *library;
#define PLATFORM_SUFFIX ".so"
#define FMI2_PLATFORM "linux64"
#define FMI3_PLATFORM "x86_64-linux"
static library load_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(library lib, const char *name) { return dlsym(lib, name); }
static void unload_library(library lib) { dlclose(lib); }
#endif

#define MAX_VARS 256

typedef struct {
    const char *dir, *id, *token, *inputs_file;
    unsigned outputs[MAX_VARS], inputs[MAX_VARS];
    int n_outputs, n_inputs;
    unsigned set_vr[MAX_VARS];
    char set_kind[MAX_VARS];   /* 'r', 'i', 'b' */
    double set_value[MAX_VARS];
    int n_set;
    double stop, step;
    long save_at, cycles;
    int check_maps;
    double *rows;              /* n_rows x n_inputs */
    long n_rows;
    int accumulate;
    long n_steps;              /* the run: steps k = 0 .. n_steps - 1 from times[k], of size h[k] */
    double *times, *h;
} options;

/* The communication points of the run (see --accumulate); 0, or -1 (out of memory). */
static int plan_steps(options *o)
{
    const long grid = (long)(o->stop / o->step + 0.5);
    const long cap = grid + 2;
    o->times = malloc((size_t)(cap + 1) * sizeof(double));
    o->h = malloc((size_t)(cap + 1) * sizeof(double));
    if (!o->times || !o->h) return -1;
    long n = 0;
    o->times[0] = 0.0;
    if (!o->accumulate)
        for (n = 0; n < grid; n++) {
            o->times[n + 1] = (double)(n + 1) * o->step;
            o->h[n] = o->times[n + 1] - o->times[n];   /* steps end on the grid */
        }
    else {
        double t = 0.0;
        while (t < o->stop && n < cap) {
            const double h = o->stop - t < o->step ? o->stop - t : o->step;
            o->h[n] = h;
            t += h;
            o->times[++n] = t;
        }
    }
    o->n_steps = n;
    return 0;
}

static int parse_list(const char *text, unsigned *out, int *n)
{
    *n = 0;
    for (const char *p = text; *p && *n < MAX_VARS;) {
        char *end;
        out[(*n)++] = (unsigned)strtoul(p, &end, 10);
        if (end == p) return -1;
        p = *end == ',' ? end + 1 : end;
    }
    return 0;
}

static int parse_set(options *o, char kind, const char *text)
{
    const char *eq = strchr(text, '=');
    if (!eq || o->n_set >= MAX_VARS) return -1;
    o->set_vr[o->n_set] = (unsigned)strtoul(text, NULL, 10);
    o->set_kind[o->n_set] = kind;
    o->set_value[o->n_set] = strtod(eq + 1, NULL);
    o->n_set++;
    return 0;
}

static int read_rows(options *o)
{
    if (!o->inputs_file) return 0;
    FILE *f = fopen(o->inputs_file, "r");
    if (!f) return -1;
    long cap = 1024;
    o->rows = malloc((size_t)cap * (size_t)o->n_inputs * sizeof(double));
    char line[8192];
    while (o->rows && fgets(line, sizeof line, f)) {
        if (o->n_rows == cap) {
            cap *= 2;
            o->rows = realloc(o->rows, (size_t)cap * (size_t)o->n_inputs * sizeof(double));
            if (!o->rows) break;
        }
        char *p = line;
        for (int j = 0; j < o->n_inputs; j++) {
            o->rows[o->n_rows * o->n_inputs + j] = strtod(p, &p);
            if (*p == ',') p++;
        }
        o->n_rows++;
    }
    fclose(f);
    return o->rows ? 0 : -1;
}

static int parse_options(int argc, char **argv, options *o)
{
    memset(o, 0, sizeof *o);
    o->stop = 10.0;
    o->step = 0.01;
    o->save_at = -1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        int ok = 1;
        if (!strcmp(a, "--check-maps")) { o->check_maps = 1; continue; }
        if (!strcmp(a, "--accumulate")) { o->accumulate = 1; continue; }
        if (!v) return -1;
        if (!strcmp(a, "--dir")) o->dir = v;
        else if (!strcmp(a, "--id")) o->id = v;
        else if (!strcmp(a, "--token")) o->token = v;
        else if (!strcmp(a, "--inputs")) o->inputs_file = v;
        else if (!strcmp(a, "--outputs")) ok = parse_list(v, o->outputs, &o->n_outputs) == 0;
        else if (!strcmp(a, "--inputs-vr")) ok = parse_list(v, o->inputs, &o->n_inputs) == 0;
        else if (!strcmp(a, "--real")) ok = parse_set(o, 'r', v) == 0;
        else if (!strcmp(a, "--int")) ok = parse_set(o, 'i', v) == 0;
        else if (!strcmp(a, "--bool")) ok = parse_set(o, 'b', v) == 0;
        else if (!strcmp(a, "--stop")) o->stop = atof(v);
        else if (!strcmp(a, "--step")) o->step = atof(v);
        else if (!strcmp(a, "--save-at")) o->save_at = atol(v);
        else if (!strcmp(a, "--cycles")) o->cycles = atol(v);
        else ok = 0;
        if (!ok) return -1;
        i++;
    }
    if (!o->dir || !o->id || !o->token) return -1;
    return read_rows(o);
}

/* the inputs of step n (the last row is held) */
static const double *inputs_of(const options *o, long n)
{
    if (!o->n_rows || !o->n_inputs) return NULL;
    return o->rows + (n < o->n_rows ? n : o->n_rows - 1) * o->n_inputs;
}

static void library_path(const options *o, const char *platform, char *out, size_t size)
{
    snprintf(out, size, "%s/binaries/%s/%s%s", o->dir, platform, o->id, PLATFORM_SUFFIX);
#ifdef _WIN32
    for (char *p = out; *p; p++)
        if (*p == '/') *p = '\\';
#endif
}

static void print_row(double t, const double *y, int n)
{
    printf("%.17g", t);
    for (int j = 0; j < n; j++) printf(",%.17g", y[j]);
    printf("\n");
}

/* wall-clock seconds (Linux; 0 elsewhere) */
static double wall_seconds(void)
{
#ifdef _WIN32
    return 0.0;
#else
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
#endif
}

static long resident_kb(void)
{
#ifdef _WIN32
    return -1;
#else
    long pages = -1, resident = -1;
    FILE *f = fopen("/proc/self/statm", "r");
    if (f) {
        if (fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = -1;
        fclose(f);
    }
    return resident < 0 ? -1 : resident * 4;
#endif
}

static void print_libpython_maps(const char *when)
{
#ifndef _WIN32
    FILE *f = fopen("/proc/self/maps", "r");
    char line[4096];
    int n = 0, lines = 0;
    while (f && fgets(line, sizeof line, f)) {
        lines++;
        if (strstr(line, "libpython")) n++;
    }
    if (f) fclose(f);
    printf("MAPS_LIBPYTHON %s %d of %d\n", when, n, lines);
#else
    (void)when;
#endif
}

#endif
