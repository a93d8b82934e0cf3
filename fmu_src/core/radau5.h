/* RADAU5: the 3-stage Radau IIA method (order 5, L-stable, stiffly accurate) with Hairer's
 * error estimate, step-size control (Gustafsson's predictive controller) and simplified
 * Newton iteration (Hairer and Wanner, "Solving Ordinary Differential Equations II", 2nd ed.,
 * Springer 1996, Section IV.8; their Fortran code radau5.f).
 *
 * Generic: the problem is y' = f(t, y) given by a callback. The Jacobian is computed by
 * forward differences of the callback, kept across steps and calls, and refreshed only when
 * the Newton iteration converges slowly, a step is rejected, or the caller asks. A system of
 * second-order structure (y = [q, v], q' = v: option m1 = n/2) is solved with linear systems
 * of size n/2 (Hairer's M1 = M2 option).
 *
 * Tolerances: the error estimate is held to atol + rtol |y_i| as given (radau5.f converts
 * rtol to 0.1 rtol^(2/3) first; this code does not, so for rtol = 1e-7 its error estimate
 * is 22 times stricter than radau5.f's).
 *
 * Each call integrates from t to exactly t_end: no step crosses t_end, so an input that
 * jumps there is never integrated across; unless the problem allows its last step to
 * cross (cross), for inputs that are known not to jump there. A call takes at most max_steps steps (accepted
 * and rejected); then it fails with RADAU5_TOO_MANY_STEPS.
 *
 * The persistent state (radau5_state) is plain bytes: copying it and (t, y) repeats a
 * computation bit for bit.
 */
#ifndef RADAU5_H
#define RADAU5_H

#ifndef RADAU5_NMAX
#define RADAU5_NMAX 88                    /* largest n */
#endif
#define RADAU5_JMAX (RADAU5_NMAX * RADAU5_NMAX / 2)   /* Jacobian entries stored */

/* Return codes of radau5_integrate; a failing callback's own (positive) code is passed on. */
enum {
    RADAU5_OK = 0,
    RADAU5_TOO_MANY_STEPS = -1,    /* max_steps reached before t_end */
    RADAU5_STEP_UNDERFLOW = -2,    /* the step size fell below round-off of t */
    RADAU5_SINGULAR = -3,          /* the iteration matrix stayed singular */
    RADAU5_BAD_PROBLEM = -4,       /* n, m1 out of range, or t_end before t */
    RADAU5_NONFINITE = -5          /* f is not finite at the current point */
};

/* f(t, y) -> dy; returns 0, or a positive code: at a trial point the step is retried with
 * a smaller step, at the accepted point the call fails with that code. */
typedef int (*radau5_rhs)(void *ctx, double t, const double *y, double *dy);
/* Called after each accepted step; may move y (e.g. project it onto an invariant) and then
 * sets *moved = 1. A positive return code ends the call with that code. */
typedef int (*radau5_accept)(void *ctx, double t, double *y, int *moved);

typedef struct {
    int n;              /* dimension of y, 1..RADAU5_NMAX */
    int m1;             /* 0, or n/2 for second-order structure: f_i(t, y) = y[m1 + i], i < m1 */
    double rtol, atol;  /* local error tolerance per component: atol + rtol |y_i| (RMS norm) */
    const double *weight;   /* or NULL; else an (n - m1) x (n - m1) row-major matrix W: the
                             * last n - m1 components of y, of the error and of the Newton
                             * increments are measured as W times them (e.g. velocities in
                             * units of the displacement they cause) */
    double h_max;       /* largest step */
    double h_init;      /* first step if the state has none (0: 1e-3) */
    double thet;        /* Jacobian reuse: refreshed when Newton contracts slower than this
                         * (Hairer's WORK(3); 0: his default 0.001; larger for costly f) */
    long max_steps;     /* most steps per call (accepted and rejected) */
    int cross;          /* nonzero: the last step may end past t_end (it is then not
                         * shortened to land there); the call returns with *t >= t_end and
                         * radau5_dense serves the points within the last step */
    radau5_rhs f;
    radau5_accept accept;   /* NULL: none */
    void *ctx;
} radau5_problem;

typedef struct {
    double h;                      /* next step size; 0: start afresh */
    double h_acc, err_acc;         /* last accepted step and its error (Gustafsson) */
    double faccon;                 /* Newton's contraction estimate theta / (1 - theta) */
    double h_old;                  /* last accepted step, for the Newton starting values */
    double f0[RADAU5_NMAX];        /* f at the current point, if f0_valid */
    double cont[3][RADAU5_NMAX];   /* the last step's collocation polynomial, if cont_valid */
    double jac[RADAU5_JMAX];       /* df_i/dy_j, rows i = m1..n-1, row-major, if jac_valid */
    double naccept, nreject, nfev, njac, ndec, nsol;   /* counters, all calls */
    double last_h;                 /* size of the last step taken (s) */
    double h_dyn;                  /* the step the last step's error allows, even where
                                    * that step was shortened to land on t_end */
    int f0_valid, cont_valid, jac_valid, pad;
} radau5_state;

/* Zero state: first call chooses its step, evaluates f and the Jacobian. */
void radau5_reset(radau5_state *s);

/* The caller's f changed (e.g. an input jumped): f0 is re-evaluated; the Jacobian is kept
 * (the iteration refreshes it if it no longer serves). */
void radau5_inputs_changed(radau5_state *s);

/* y at time t within the last accepted step, which ended at t_new with y_new (n values),
 * from its collocation polynomial (order 3 in t; radau5.f's CONTR5). */
void radau5_dense(const radau5_state *s, int n, double t_new, const double *y_new, double t,
                  double *y);

/* Integrate y from *t to t_end. On success *t = t_end. On failure *t and y are unchanged and
 * s holds the state reached so far (the caller restores a copy for a clean retry). */
int radau5_integrate(const radau5_problem *p, radau5_state *s, double *t, double *y,
                     double t_end);

#endif
