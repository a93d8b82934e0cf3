/* Steps the crane's C core directly (crane.h, no FMI layer) over a run and reports its
 * counters and wall time: the driver of the callgrind measurements of the per-step
 * overhead and of benchmarks/bench_instructions.py (docs/performance.md). Usage:
 *   core_steps DT T_END INPUTS [name=value ...]
 * DT communication step (s), T_END run length (s), INPUTS "held" (the paper's girder
 * travel: accelerations piecewise constant, corners on the 10-ms grid), "changing" (the
 * same plus a small ripple, so every communication point has new inputs, as in a closed
 * loop) or "industrial" (the industrial crane's girder travel of bench_stiff.py: 0 -> 0.5
 * m/s over 0-4 s, cruise, back to 0 over 30-34 s). Parameters by FMI name. Prints one line of key=value pairs. Environment: RTOL,
 * ATOL the integrator's tolerances (else the core's defaults); DUMP a file that receives
 * every output every 10 ms (one line each, %.17g), for accuracy comparisons. */
#define _POSIX_C_SOURCE 199309L   /* clock_gettime */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "crane.h"

static int set_parameter(double *par, const char *arg)
{
    const char *eq = strchr(arg, '=');
    if (!eq) return -1;
    for (int i = 0; i < CRANE_NPAR; i++)
        if (strlen(CRANE_PARAMETERS[i].name) == (size_t)(eq - arg)
            && !strncmp(CRANE_PARAMETERS[i].name, arg, (size_t)(eq - arg))) {
            par[i] = atof(eq + 1);
            return 0;
        }
    return -1;
}

/* the paper's girder travel: 0 -> 0.133 m/s over 15 s, cruise, back to 0 at 60 s */
static void inputs(double t, int changing, double *acc)
{
    if (changing == 2) {   /* industrial */
        const double k = floor(t * 100 + 1e-9);
        acc[0] = k < 400 ? 0.125 : k < 3000 ? 0 : k < 3400 ? -0.125 : 0;
        acc[1] = acc[2] = 0;
        return;
    }
    const double a = 0.133 / 15.0;
    const double k = floor(t * 100 + 1e-9);   /* the 10-ms grid */
    acc[0] = k < 1500 ? a : k < 4500 ? 0 : k < 6000 ? -a : 0;
    acc[1] = acc[2] = 0;
    if (changing) acc[0] += 1e-3 * sin(7.0 * t);
}

int main(int argc, char **argv)
{
    if (argc < 4) {
        fprintf(stderr, "usage: core_steps DT T_END held|changing [name=value ...]\n");
        return 2;
    }
    const double dt = atof(argv[1]), t_end = atof(argv[2]);
    const int changing = !strcmp(argv[3], "changing") ? 1 : !strcmp(argv[3], "industrial") ? 2 : 0;
    double par[CRANE_NPAR];
    for (int i = 0; i < CRANE_NPAR; i++) par[i] = CRANE_PARAMETERS[i].start;
    for (int i = 4; i < argc; i++)
        if (set_parameter(par, argv[i])) {
            fprintf(stderr, "unknown parameter %s\n", argv[i]);
            return 2;
        }
    crane_model *m = malloc(crane_model_size());
    crane_state *s = malloc(crane_state_size());
    crane_message msg;
    if (crane_prepare(m, par, &msg) || crane_initialize(m, 0.0, s, &msg)) {
        fprintf(stderr, "%s\n", msg.text);
        return 1;
    }
    if (getenv("RTOL"))
        crane_set_tolerances(m, atof(getenv("RTOL")), getenv("ATOL") ? atof(getenv("ATOL")) : 1e-9, 0.05);
    FILE *dump = getenv("DUMP") ? fopen(getenv("DUMP"), "w") : NULL;
    const long every = lround(0.01 / dt) > 0 ? lround(0.01 / dt) : 1;
    const long steps = lround(t_end / dt);
    double out[CRANE_NOUT], acc[3], sum = 0;
    struct timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (long k = 0; k < steps; k++) {
        inputs(k * dt, changing, acc);
        if (crane_step(m, s, (k + 1) * dt, acc, out, &msg)) {
            fprintf(stderr, "step %ld: %s\n", k, msg.text);
            return 1;
        }
        sum += out[0];
        if (dump && (k + 1) % every == 0) {
            for (int i = 0; i < CRANE_NOUT; i++) fprintf(dump, i ? " %.17g" : "%.17g", out[i]);
            fprintf(dump, "\n");
        }
    }
    if (dump) fclose(dump);
    clock_gettime(CLOCK_MONOTONIC, &b);
    const double wall = (b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec);
    double st[7], info[5];
    crane_stats(s, st);
    crane_solver_info(m, info);
    printf("dt=%g t_end=%g inputs=%s method=%.0f steps=%ld wall=%.6f realtime=%.1f nfev=%.0f "
           "nstep=%.0f nreject=%.0f njac=%.0f ndec=%.0f nsol=%.0f nfev_per_s=%.1f us_per_step=%.3f "
           "check=%.17g\n",
           dt, t_end, argv[3], info[0], steps, wall, t_end / wall, st[0], st[1], st[2], st[4], st[5], st[6],
           st[0] / t_end, 1e6 * wall / steps, sum);
    return 0;
}
