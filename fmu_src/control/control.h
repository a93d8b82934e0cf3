/* The anti-sway controller of the crane, in C, on the crane's core (crane.h): the design
 * (the crane linearized through the core, each drive axis's controllable slow part, the
 * delayed discrete LQR, its Kalman filter, the ZVD shaper, the move planner) and the
 * per-step law. Every user calls these functions: the Python package (ctypes,
 * crane.control), the standalone controller FMU (FMI 2.0 and 3.0), the tests.
 *
 * ctl_config.h is generated from the controller's variable table (crane/control.py,
 * VARIABLES and AXES): the parameter, input and output indices (CTL_PAR_*, CTL_IN_*,
 * CTL_OUT_*), their value references, names, ranges and starts, the map of the design.*
 * parameters onto the crane's, and the axes (which crane inputs, outputs and controller
 * variables each uses).
 *
 * Conventions: SI units; matrices row-major. Functions return CRANE_OK (0) or a failure
 * code with a message (crane_message) naming the variable and what to change.
 */
#ifndef CTL_CONTROL_H
#define CTL_CONTROL_H

#include <stddef.h>

#include "crane.h"
#include "ctl_config.h"

#define CTL_MAXK (4 * 10 + 3)          /* independent coordinates (2N + 2M + 3, N, M <= 10) */
#define CTL_MAXX (2 * CTL_MAXK + 6)    /* states of the linearization */
#define CTL_MAXS (2 * CTL_MAXK + 2)    /* states of an axis model */
#define CTL_NMEAS 6                    /* measured outputs of an axis */
#define CTL_MAXPLAN 65536              /* samples of one planned move */
#define CTL_NAXES 2

enum { CTL_LQR = 1, CTL_ZVD = 2, CTL_TRAPEZOID = 3 };

/* The crane linearized about its static equilibrium (crane/linearization.py, the same
 * formulation): x = (z, z', dp, dp'), x' = A x + B u, y - y0 = C x + D u; z the coordinates
 * on the constraint's tangent space q = q0 + T z + G dp. T is the last n - 1 columns of the
 * Householder reflection that maps the constraint gradient Phi_q onto the first axis. */
typedef struct {
    int n, k;                          /* coordinates, independent coordinates */
    double A[CTL_MAXX * CTL_MAXX], B[CTL_MAXX * 3];
    double C[CRANE_NOUT * CTL_MAXX], D[CRANE_NOUT * 3], y0[CRANE_NOUT];
    double q0[CTL_MAXK + 1], T[(CTL_MAXK + 1) * CTL_MAXK], G[(CTL_MAXK + 1) * 3];
    double mass[CTL_MAXK * CTL_MAXK], stiffness[CTL_MAXK * CTL_MAXK], damping[CTL_MAXK * CTL_MAXK];
} ctl_linearization;

/* One axis's design model x' = A x + b u, y = C x + y0 (y the axis's measurements), in
 * modal coordinates: two per kept mode (eta, eta'/omega for the mass-normalized undamped
 * mode shape), then the drive's position and speed. */
typedef struct {
    int n;
    double A[CTL_MAXS * CTL_MAXS], b[CTL_MAXS], C[CTL_NMEAS * CTL_MAXS], y0[CTL_NMEAS];
    double swing_omega, swing_zeta;    /* the cargo's swing mode (rad/s, 1) */
} ctl_axis_model;

typedef struct {
    double q_position, q_speed, q_angle, q_rate, r, reference, zvd_zeta, band;
} ctl_tuning;

/* The LQR design of an axis: w = -K (x, u), the zero-order-hold model (Ad, bd), the Kalman
 * gain L, the state of a unit displacement at rest, and the Riccati residuals. */
typedef struct {
    int n;
    double K[CTL_MAXS + 1], Ad[CTL_MAXS * CTL_MAXS], bd[CTL_MAXS], L[CTL_MAXS * CTL_NMEAS];
    double target[CTL_MAXS];
    double residual_lqr, residual_kalman;
} ctl_lqr;

/* One axis of a prepared controller: its design and its planned move (a cache: the plan is
 * a function of the design, the start and the target, re-made when they change). */
typedef struct {
    ctl_axis_model model;
    ctl_lqr lqr;
    double a_max, v_max;
    double amp[3];
    int delay[3];
    /* the estimator and feedback as one product M z, z = (x_k-1, u_k-1, 1, y_k): rows
     * x_k (n) and Kx x_k; columns n + 2 + CTL_NMEAS */
    double M[(CTL_MAXS + 1) * (CTL_MAXS + 2 + CTL_NMEAS)];
    int planned, nplan, nfeed;
    double plan_start, plan_target;
    double plan[CTL_MAXPLAN], feed[CTL_MAXPLAN + 3];
} ctl_axis;

typedef struct {
    double par[CTL_NPAR];              /* the parameters it was prepared from */
    int mode;
    double h;
    ctl_tuning tuning;
    ctl_axis axis[CTL_NAXES];
} ctl_model;

/* The controller's state in time: plain bytes, copyable (the plans are re-made from it). */
typedef struct {
    double t;
    int first;                         /* no step yet: the first estimate is least squares */
    int ended;                         /* a step shorter than the sample was taken */
    double out[CTL_NOUT];
    struct {
        int started;
        long k;
        double start, target, u, u_prev;
        double x[CTL_MAXS];
    } axis[CTL_NAXES];
} ctl_state;

size_t ctl_model_size(void);
size_t ctl_state_size(void);

/* the crane's linearization (par: the crane's parameters, CRANE_PAR_*) */
int ctl_linearize(const double *crane_par, ctl_linearization *lin, crane_message *msg);
/* axis (0 girder, 1 trolley) of a linearization; reduce: only the slow modes the
 * measurements see (the design model), else every mode the input reaches */
int ctl_axis_model_of(const ctl_linearization *lin, int axis, int reduce, ctl_axis_model *am,
                      crane_message *msg);
int ctl_lqr_design(const ctl_axis_model *am, double h, const ctl_tuning *tuning, ctl_lqr *d,
                   crane_message *msg);
/* the ZVD shaper of omega, zeta at the sample h: amplitudes and delays (samples) */
void ctl_zvd_shaper(double omega, double zeta, double h, double *amp, int *delay);
/* accelerations (one per sample) of a rest-to-rest move; a_final <= 0: the trapezoid.
 * Returns the number of samples, or -1 if more than cap. */
int ctl_move_steps(double distance, double a_max, double v_max, double h, double a_final,
                   double t_final, double *a, int cap);
int ctl_shaped_move(double distance, double a_max, double v_max, double h, const double *amp,
                    const int *delay, double band, double *a, int cap);

/* Check the parameters (CTL_PAR_*) and design the controller into m. */
int ctl_prepare(ctl_model *m, const double *par, crane_message *msg);
/* The state at t0, before the first sample; outputs 0. */
int ctl_initialize(const ctl_model *m, double t0, ctl_state *s, crane_message *msg);
/* One communication step [t, t + step] from the inputs in[CTL_NIN] at t: a step of the
 * sample time (to relative 1e-9) gives the new commands out[CTL_NOUT]; a shorter one (a
 * master reaching its stop time) holds them and ends the controller's steps; any other is
 * refused. On failure s and out are unchanged. */
int ctl_step(ctl_model *m, ctl_state *s, double step, const double *in, double *out,
             crane_message *msg);
int ctl_outputs(const ctl_model *m, const ctl_state *s, double *out, crane_message *msg);
double ctl_time(const ctl_state *s);
int ctl_check_state(const ctl_model *m, const ctl_state *s, crane_message *msg);

/* sizeof ctl_linearization, ctl_axis_model, ctl_lqr, ctl_tuning (for bindings) */
void ctl_sizes(size_t *sizes);

/* internal: a message */
int ctl_fail(crane_message *msg, int status, int parameter, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
const char *ctl_real_text(char *buf, size_t size, double x);

#endif
