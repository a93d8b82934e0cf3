/* Times one evaluation of the equations of motion (kinematics, mass matrix, forces,
 * constraint, the mass matrix's solve) inside C, so no call from Python is counted.
 * Usage: eval_timer N M COUNT; prints microseconds per evaluation. Built by bench_core.py
 * with the core's sources. */
#define _POSIX_C_SOURCE 199309L   /* clock_gettime */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "crane.h"

int main(int argc, char **argv)
{
    if (argc != 4) return 2;
    double par[CRANE_NPAR];
    for (int i = 0; i < CRANE_NPAR; i++) par[i] = CRANE_PARAMETERS[i].start;
    par[CRANE_PAR_GIRDER_MODES] = atoi(argv[1]);
    par[CRANE_PAR_ROPE_MODES] = atoi(argv[2]);
    par[CRANE_PAR_INIT_THETAX1] = par[CRANE_PAR_INIT_THETAX2] = 0.05;
    const long count = atol(argv[3]);
    crane_model *m = malloc(crane_model_size());
    crane_state *s = malloc(crane_state_size());
    crane_message msg;
    if (crane_prepare(m, par, &msg) || crane_initialize(m, 0.0, s, &msg)) {
        fprintf(stderr, "%s\n", msg.text);
        return 1;
    }
    const int n = 2 * atoi(argv[1]) + 2 * atoi(argv[2]) + 4;
    double q[64], qd[64], drv[6], qdd[64], lam;
    crane_state_vectors(m, s, q, qd, drv);
    for (int i = 0; i < n; i++) qd[i] += 1e-3;
    const double pos[3] = {0, 4, 6.5}, vel[3] = {0.1, 0, 0}, acc[3] = {0.01, 0, 0};
    double best = 1e300;
    for (int round = 0; round < 3; round++) {
        struct timespec a, b;
        clock_gettime(CLOCK_MONOTONIC, &a);
        for (long k = 0; k < count; k++) crane_accelerations(m, pos, vel, acc, q, qd, qdd, &lam);
        clock_gettime(CLOCK_MONOTONIC, &b);
        const double t = (b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec);
        if (t < best) best = t;
    }
    printf("%.4f\n", best / count * 1e6);
    return 0;
}
