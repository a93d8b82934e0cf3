/* The core's internal declarations: the prepared model, the state, the kinematics, and the
 * functions the core's files share. Only the core's own .c files include this; everything
 * outside the core uses crane.h.
 *
 * Formulation (docs/model.md): every material point has a position
 * r(q, t) whose velocity is J q' + r_t. Lagrange's equations of T = 1/2 sum m |r'|^2 are then
 *     (sum m J^T J) q'' = sum J^T (f - m gamma) - dU/dq,   gamma = r'' - J q''
 * so no symbolic differentiation is needed. A rope point is
 *     r(s) = c + (s + sum_j phi_j(s) c_j) e(theta)
 * i.e. a combination of the basis functions {1, phi_1..phi_M, s} of arc length with
 * state-dependent vector coefficients; its mass integrals reduce to the Gram matrix W of
 * that basis, prepared once (prepare.c). The trolley (basis function 1, at s = 0) and the
 * lifting lug (the basis evaluated at s = l) use the same coefficients.
 *
 * Coordinates: q = [a_1..a_N, b_1..b_N, c_11..c_1M, c_21..c_2M, thx1, thy1, thx2, thy2].
 * Drives (prescribed): index 0 girder travel Y (relative to girder.y0), 1 trolley 1 X1,
 * 2 trolley 2 X2.
 */
#ifndef CRANE_MODEL_H
#define CRANE_MODEL_H

#include "crane.h"

#define CRANE_PI 3.141592653589793   /* the double nearest pi (not every C library has M_PI) */
#define MAXM 10
#define MAXB (MAXM + 2)
#define MAXN (4 * MAXM + 4)
#define MAXY (2 * MAXN)
/* the coordinates xi of the mass matrix (equations.c), at most */
#define MAXX MAXN
#define RADAU5_NMAX MAXY
#include "radau5.h"
#include "detmath.h"
#include "linalg.h"

/* The dimensions that follow from the numbers of girder modes N and rope modes M: n
 * coordinates, nb rope basis functions, and the coordinates xi of the mass matrix
 * (equations.c): with reduced = 1 the girder's deflections under the trolleys (ng = 4) and
 * q from index xoff = 2N on, else q itself (ng = 0, xoff = 0); nx of them, girder columns
 * per rope gcols, ncol columns of a rope's Jacobian in all. Reduced where that makes the
 * mass matrix's system smaller (2N > 4). */
typedef struct {
    int N, M, n, nb, reduced, ng, xoff, nx, gcols, ncol;
} crane_dims;

static inline crane_dims crane_dims_with(int N, int M, int reduced)
{
    crane_dims d;
    d.N = N;
    d.M = M;
    d.n = 2 * N + 2 * M + 4;
    d.nb = M + 2;
    d.reduced = reduced;
    d.ng = reduced ? 4 : 0;
    d.xoff = reduced ? 2 * N : 0;
    d.nx = d.ng + d.n - d.xoff;
    d.gcols = reduced ? 2 : 2 * N;
    d.ncol = d.gcols + M + 2;
    return d;
}

static inline crane_dims crane_dims_of(int N, int M)
{
    return crane_dims_with(N, M, 2 * N > 4);
}

typedef struct {
    double l;                    /* loaded rope length (m) */
    double W[MAXB * MAXB];       /* mass Gram of the basis (kg, kg m, kg m^2), trolley in W[0] */
    double wg[MAXB];             /* mass integrals of the basis, trolley included */
    double fend[MAXB];           /* basis values at the lug s = l */
    /* W and wg with the cargo's share of its own lug (C_rr fend fend^T, m_p/2 fend): the
     * lug's part of the mass matrix and of gravity, which assemble_reduced needs (equations.c) */
    double Wc[MAXB * MAXB], wgc[MAXB];
    double K[MAXM * MAXM];       /* axial stiffness EA int phi_i' phi_j' (N/m) */
    double F[MAXM];              /* static-tension generalized force int P phi_j' (N) */
    double tau;                  /* Kelvin-Voigt time constant (s) */
    double P0;                   /* static tension at the trolley (N) */
    double EAdphi0[MAXM];        /* EA phi_j'(0) (N/m) */
    double mu_r;                 /* mass per length (kg/m) */
} crane_rope;

struct crane_model {
    double par[CRANE_NPAR];      /* the parameters it was prepared from */
    int N, M, n, nb;             /* the rest of crane_dims_of(N, M) follows from N, M */
    double L, g, mp, d;
    double C[4];                 /* cargo inertia in the lug velocities (kg) */
    double mgir, mu;             /* girder modal mass mu L/2, mass per length */
    double Ka[MAXM], Kb[MAXM];   /* modal stiffness, vertical (a) and horizontal (b) */
    double Da[MAXM], Db[MAXM];   /* modal damping */
    double ints[MAXM];           /* int_0^L sin(i pi x / L) dx */
    double sin_mid[MAXM];        /* sin(i pi / 2) */
    crane_rope rope[2];
    double rtol, atol, h_max, max_steps;
    double theta_max;            /* swing angle beyond which the state is called diverged */
    int method;                  /* CRANE_EXPLICIT or CRANE_STIFF (solver.method, or chosen) */
    int top_coordinate;          /* the coordinate the highest mode moves most, or -1 */
    double omega_max;            /* highest eigenfrequency (rad/s) at the undeformed state */
    /* the stiff method's velocity error weight (docs/model.md, "Stiff cranes"): velocities are
     * measured as W q', W = Phi diag(1 / max(1, omega_k)) Phi^T M from the modes (Phi,
     * omega) of the crane at its undeformed state, so each mode's velocity error counts
     * as a displacement error of the size it causes. n x n, row-major. */
    double vweight[MAXN * MAXN];
    /* modes.dampAbove: the damping added to the modes above it (n x n, row-major; stiff.c),
     * how many modes that is (-1: asked for, but the modes are unknown) and the lowest one's
     * frequency (Hz; NaN: none) */
    double dmode[MAXN * MAXN];
    int n_damped;
    double damped_from;
};

enum { CRANE_EXPLICIT = 1, CRANE_STIFF = 2 };   /* solver.method (0: chosen by the core) */
#define RADAU5_THET 0.01         /* Jacobian reuse (radau5.h): refreshed below this contraction */

/* The explicit method's own step, which runs ahead of the communication time while the
 * inputs are held (docs/model.md, "Integrator"): the state's (t, y) is then served from the dense
 * output of the step [dense_t0, t] that covers it. Part of the state, so a restored state
 * repeats the same steps. Component ny of f and dense is the multiplier (its integral in
 * dense), so the outputs at an interpolated point need no evaluation. */
typedef struct {
    double valid;                /* nonzero: (t, y) is the integrator's point, else the state's */
    double t;                    /* the integrator's time (>= the state's) */
    double y[MAXY];
    double f[MAXY + 1];          /* f and the multiplier at (t, y), if f_valid */
    double f_valid;
    double seg_t0, seg_drv0[6];  /* the drives' reference: where the inputs last changed */
    double held;                 /* communication points in a row with unchanged inputs */
    double gate;                 /* held points needed before a step may cross a point */
    double err_old;              /* the last accepted step's error (step control) */
    /* the lower-order pairs (Bogacki-Shampine 3(2), Dormand-Prince 5(4); dop853.c): each
     * one's proposed step, the intervals until it is tried again while it does not fit,
     * and that wait after its last failed try */
    double low_h[2], low_wait[2], low_back[2];
    double dense_t0, dense_h;    /* the step [dense_t0, dense_t0 + dense_h] = [., t] */
    /* its interpolant, 8 rows of ny + 1 (y_old, then F0..F6 in scipy's form), packed: last,
     * so that a copy of a state need not go beyond what its crane uses */
    double dense[8 * (MAXY + 1)];
} dop853_state;

struct crane_state {
    double t;
    double y[MAXY];              /* q then q' */
    double drv[6];               /* Y - girder.y0, Y', X1, X1', X2, X2' */
    double acc[3];               /* the drive accelerations of the last step (m/s2) */
    double h;                    /* next step size */
    double nfev, nstep, nreject;
    /* the right-hand side at (t, y) under the accelerations acc_end, and its multiplier:
     * reused by the next step (first-same-as-last) and by the outputs, if the
     * accelerations are unchanged. Part of the state, so a restored state repeats
     * exactly the same evaluations. */
    double f_end[MAXY];
    double acc_end[3];
    double lam_end;
    double f_valid;
    double n_check;              /* the model's n, to recognise a state of another model */
    double method;               /* CRANE_EXPLICIT or CRANE_STIFF: the model's, at initialization */
    double warned;               /* the range warnings given so far (validity.c's bits) */
    dop853_state dp;             /* the explicit integrator's own step (dop853.c) */
    radau5_state r5;             /* the stiff integrator's (last: DOP853 never copies it) */
};
/* the bytes of a state the explicit method uses: everything before r5, and of its dense
 * output the rows of this crane's size */
#define CRANE_STATE_EXPLICIT(m) \
    (offsetof(crane_state, dp.dense) + 8 * (size_t)(2 * (m)->n + 1) * sizeof(double))

/* One column of a rope's Jacobian in the reduced coordinates xi: dr(s)/dxi_c = (kappa_c .
 * f(s)) u_c, f the arc-length basis. kappa_c is a unit vector of the basis (kind >= 0) or,
 * for the swing angles, lambda = (0, c_1..c_M, 1), the coefficients of s + u(s) (kind < 0). */
typedef struct {
    int gc, kind;
    double u[3];
} crane_col;

/* The kinematics at one state. The girder moves a rope only through its deflection under
 * the trolley, w(X_r) = sum_i S_i(X_r) a_i (and v alike), so the rope's and the cargo's
 * Jacobians are kept in the coordinates xi = E^T q (docs/model.md, "Mass matrix"): xi =
 * (w(X_1), w(X_2), v(X_1), v(X_2), q's rope coordinates) where that is shorter than q
 * (crane_dims' reduced), else q itself; S[r][i] = sin(i pi X_r / L). */
typedef struct {
    crane_col col[2][2 * MAXM + MAXM + 2];
    double S[2][MAXM];           /* girder mode shapes under each trolley */
    double lam[2][MAXB];         /* coefficients of s + u(s) over the basis */
    double g[2][MAXB][3];        /* basis bias accelerations */
    double V[2][MAXB][3];        /* basis velocities */
    double P[2][MAXB][3];        /* basis positions */
    double Jp[2][3][MAXX], gp[2][3], vp[2][3], p[2][3];   /* lug: Jacobian in xi, bias, ... */
    double w[2], v[2];           /* girder deflection under each trolley */
} crane_kin;

/* equations.c */
void crane_kinematics(const crane_model *m, const double *pos, const double *vel,
                      const double *acc, const double *q, const double *qd, crane_kin *k);
void crane_assemble(const crane_model *m, const crane_kin *k, const double *acc,
                    const double *q, const double *qd, double *Mm, double *f);
void crane_to_reduced(const crane_model *m, const crane_kin *k, const double *x, double *xi);
void crane_constraint(const crane_model *m, const crane_kin *k, double *Phiq, double *Phi,
                      double *Phid, double *rhs);
int crane_solve_accelerations(const crane_model *m, const double *pos, const double *vel,
                              const double *acc, const double *q, const double *qd,
                              double *qdd, double *lambda, crane_kin *k);
int crane_rhs(const crane_model *m, const double *drv0, const double *acc, double tau,
              const double *y, double *dy, double *lambda, crane_kin *k);
int crane_project(const crane_model *m, const double *pos, const double *vel,
                  const double *acc, double *q, double *qd, crane_kin *k);

/* drives.c (crane_drives_at, crane_drive_range in crane.h) */
int crane_same_acc(const double *a, const double *b);
int crane_held_acc(const double *a, const double *b);


/* dop853.c */
int crane_dop853_advance(const crane_model *m, crane_state *s, double t_end, const double *acc);
/* the continuation point (s->dp) restarted at the state s after a restart at a communication
 * point, shared by both integrators; nonzero if the point had run ahead of s (dop853.c) */
int crane_dense_restart(const crane_model *m, crane_state *s);

/* stiff.c */
int crane_radau5_advance(const crane_model *m, crane_state *s, double t_end, const double *acc);
void crane_choose_method(crane_model *m);
/* the explicit method's steps per simulated second that its stability limit at the
 * highest mode demands (omega_max / DOP853_STABILITY); NaN if omega_max is unknown */
double crane_explicit_steps_per_second(const crane_model *m);
int crane_too_many_steps(const crane_model *m, const crane_state *s, double t_end,
                         crane_message *msg);

/* validity.c */
int crane_check_range_parameters(const double *par, crane_message *msg);
int crane_check_range_initial(const crane_model *m, crane_state *s, crane_message *msg);
int crane_check_range_step(const crane_model *m, crane_state *s, const double *out,
                           crane_message *msg);

/* outputs.c */
int crane_compute_outputs(const crane_model *m, const crane_state *s, double *out);

/* statics.c */
int crane_undeformed(const crane_model *m, double *q, crane_message *msg);
int crane_equilibrium(const crane_model *m, double *q, crane_message *msg);

/* messages.c; crane.c: an empty message (status OK, no parameter, no text) */
void crane_clear_message(crane_message *msg);
int crane_fail(crane_message *msg, int status, int parameter, const char *fmt, ...);
void crane_format_real(char *buf, size_t size, double x);
int crane_all_finite(const double *x, int n);

#endif
