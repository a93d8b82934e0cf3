/* The controller's design (control.h): the crane linearized through its core, each axis's
 * design model in a canonical modal basis, the delayed discrete LQR and the Kalman filter.
 *
 * The linearization is crane/linearization.py's, on the same core functions
 * (crane_free_equilibrium, crane_equations, crane_outputs): central differences with
 * Richardson extrapolation (step 1e-4), the constraint's tangent space from a Householder
 * reflection (deterministic, where an SVD's null space is any orthonormal basis).
 *
 * The modal basis of an axis (ctl_axis_model_of): the undamped modes of the crane, the
 * symmetric problem K v = omega^2 M v solved by Jacobi rotations on L^-1 K L^-T (M = L L^T),
 * mass-normalized. Modes of equal frequency (relative 1e-6: the rigid crane's two sways)
 * form a cluster, whose basis is not the eigensolver's but the one the axis's input defines:
 * the left singular vectors of the cluster's modal forcing F = Psi^T (forces of the drive's
 * position, speed and acceleration), in descending singular value, each with the sign that
 * makes the largest component of its right singular vector positive (dl_svd). The
 * combinations with a singular value above 1e-8 of the largest forcing are the ones the
 * input reaches; a cluster of one mode is the same rule (the mode's sign). Each kept mode
 * gives the coordinates eta = psi^T M z and eta'/omega; its block of A is the projection of
 * the linearization's (exact for an undamped crane; a damped one's coupling to the modes
 * left out is dropped).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "control.h"
#include "dlinalg.h"

#define STEP 1e-4             /* finite-difference step (m or rad) */
#define SLOW_MODES 20.0       /* rad/s: the design model keeps the modes below this */
static const double MEASUREMENT_NOISE[CTL_NMEAS] = {1e-6, 1e-6, 1e-6, 1e-6, 1e-2, 1e-2};

int ctl_fail(crane_message *msg, int status, int parameter, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg->text, sizeof msg->text, fmt, ap);
    va_end(ap);
    msg->status = status;
    msg->parameter = parameter;
    return status;
}

const char *ctl_real_text(char *buf, size_t size, double x)
{
    for (int digits = 1; digits <= 17; digits++) {
        snprintf(buf, size, "%.*g", digits, x);
        if (!isfinite(x) || strtod(buf, NULL) == x) break;
    }
    return buf;
}

/* ------------------------------------------------------------------------- linearization */

typedef struct {
    crane_model *model;
    crane_state *state;
    int n;
    double pos0[3], y_offset;
} crane_eval;

/* f - lam Phi_q at (q, p), drives at rest */
static void static_force(const crane_eval *e, double lam, const double *qp, double *out)
{
    double Mm[(CTL_MAXK + 1) * (CTL_MAXK + 1)], Phiq[CTL_MAXK + 1], Phi;
    const double zero[3] = {0, 0, 0};
    double qd[CTL_MAXK + 1] = {0};
    crane_equations(e->model, qp + e->n, zero, zero, qp, qd, Mm, out, Phiq, &Phi);
    for (int i = 0; i < e->n; i++) out[i] -= lam * Phiq[i];
}

/* Richardson-extrapolated central difference of one column: (4 D(h/2) - D(h)) / 3 */
typedef void vector_fn(const void *ctx, const double *x, double *y);

static void derivative(vector_fn *f, const void *ctx, int nx, int ny, const double *x0,
                       double *jac /* ny x nx */)
{
    double x[CTL_MAXX + 9], yp[CRANE_NOUT + CTL_MAXX], ym[CRANE_NOUT + CTL_MAXX];
    double d1[CRANE_NOUT + CTL_MAXX];
    for (int j = 0; j < nx; j++) {
        const double steps[2] = {STEP / 2, STEP};
        for (int s = 0; s < 2; s++) {
            const double h = steps[s];
            memcpy(x, x0, sizeof(double) * nx);
            x[j] = x0[j] + h;
            f(ctx, x, yp);
            x[j] = x0[j] - h;
            f(ctx, x, ym);
            for (int i = 0; i < ny; i++) {
                const double c = (yp[i] - ym[i]) / (2 * h);
                if (s == 0) d1[i] = c;
                else jac[i * nx + j] = (4 * d1[i] - c) / 3;
            }
        }
    }
}

typedef struct {
    const crane_eval *e;
    double lam;
    const double *q0;
    int which;            /* 0: force of (q, p); 1: of qd; 2: of drive speed; 3: of acc; 4: Phi of p */
} force_ctx;

static void force_fn(const void *ctx, const double *x, double *y)
{
    const force_ctx *c = ctx;
    const crane_eval *e = c->e;
    double Mm[(CTL_MAXK + 1) * (CTL_MAXK + 1)], Phiq[CTL_MAXK + 1], Phi;
    double qd[CTL_MAXK + 1] = {0}, vel[3] = {0, 0, 0}, acc[3] = {0, 0, 0};
    switch (c->which) {
    case 0: static_force(e, c->lam, x, y); return;
    case 1: crane_equations(e->model, e->pos0, vel, acc, c->q0, x, Mm, y, Phiq, &Phi); return;
    case 2: crane_equations(e->model, e->pos0, x, acc, c->q0, qd, Mm, y, Phiq, &Phi); return;
    case 3: crane_equations(e->model, e->pos0, vel, x, c->q0, qd, Mm, y, Phiq, &Phi); return;
    default:
        crane_equations(e->model, x, vel, acc, c->q0, qd, Mm, y + 1, Phiq, &Phi);
        y[0] = Phi;
    }
}

typedef struct {
    const crane_eval *e;
    const ctl_linearization *lin;
} output_ctx;

/* the crane's outputs at x = (z, z', dp, dp', u) */
static void output_fn(const void *ctx, const double *x, double *y)
{
    const output_ctx *c = ctx;
    const ctl_linearization *lin = c->lin;
    const crane_eval *e = c->e;
    const int n = lin->n, k = lin->k;
    const double *z = x, *zd = x + k, *dp = x + 2 * k, *dv = x + 2 * k + 3, *u = x + 2 * k + 6;
    double q[CTL_MAXK + 1], qd[CTL_MAXK + 1], drv[6];
    for (int i = 0; i < n; i++) {
        double a = lin->q0[i], b = 0.0;
        for (int j = 0; j < k; j++) {
            a += lin->T[i * k + j] * z[j];
            b += lin->T[i * k + j] * zd[j];
        }
        for (int j = 0; j < 3; j++) {
            a += lin->G[i * 3 + j] * dp[j];
            b += lin->G[i * 3 + j] * dv[j];
        }
        q[i] = a;
        qd[i] = b;
    }
    for (int j = 0; j < 3; j++) {
        drv[2 * j] = e->pos0[j] + dp[j];
        drv[2 * j + 1] = dv[j];
    }
    drv[0] -= e->y_offset;          /* the core's girder drive is relative to girder.y0 */
    crane_make_state(e->model, 0.0, q, qd, drv, u, e->state);
    crane_message msg;
    if (crane_outputs(e->model, e->state, y, &msg) != CRANE_OK)
        for (int i = 0; i < CRANE_NOUT; i++) y[i] = NAN;
}

/* T: the last n - 1 columns of the Householder reflection H = I - 2 w w^T / w^T w,
 * w = g + sign(g_0) |g| e_0, which maps g onto -sign(g_0) |g| e_0 */
static void tangent_space(int n, const double *g, double *T)
{
    double w[CTL_MAXK + 1], norm = 0.0, ww = 0.0;
    for (int i = 0; i < n; i++) norm += g[i] * g[i];
    norm = sqrt(norm);
    memcpy(w, g, sizeof(double) * n);
    w[0] += (g[0] >= 0 ? 1.0 : -1.0) * norm;
    for (int i = 0; i < n; i++) ww += w[i] * w[i];
    for (int i = 0; i < n; i++)
        for (int j = 1; j < n; j++)
            T[i * (n - 1) + j - 1] = (i == j ? 1.0 : 0.0) - 2 * w[i] * w[j] / ww;
}

int ctl_linearize(const double *crane_par, ctl_linearization *lin, crane_message *msg)
{
    double par[CRANE_NPAR];
    memcpy(par, crane_par, sizeof par);
    par[CRANE_PAR_INIT_THETAX1] = par[CRANE_PAR_INIT_THETAY1] = 0.0;
    par[CRANE_PAR_INIT_THETAX2] = par[CRANE_PAR_INIT_THETAY2] = 0.0;
    par[CRANE_PAR_INIT_EQUILIBRIUM] = 1.0;
    memset(lin, 0, sizeof *lin);
    crane_eval e = {malloc(crane_model_size()), calloc(1, crane_state_size()), 0,
                    {par[CRANE_PAR_GIRDER_Y0], par[CRANE_PAR_TROLLEY1_X0], par[CRANE_PAR_TROLLEY2_X0]},
                    par[CRANE_PAR_GIRDER_Y0]};
    int status = CRANE_OK;
    double *work = malloc(sizeof(double) * (8 * (size_t)CTL_MAXX * CTL_MAXX));
    if (!e.model || !e.state || !work) {
        status = ctl_fail(msg, CRANE_BAD_PARAMETER, -1, "out of memory");
        goto done;
    }
    if ((status = crane_prepare(e.model, par, msg)) != CRANE_OK) goto done;
    const int n = (int)(2 * par[CRANE_PAR_GIRDER_MODES] + 2 * par[CRANE_PAR_ROPE_MODES] + 4);
    const int k = n - 1;
    e.n = lin->n = n;
    lin->k = k;
    double lam;
    if ((status = crane_free_equilibrium(e.model, lin->q0, &lam, msg)) != CRANE_OK) goto done;
    double *Mm = work, *Kqp = work + CTL_MAXX * CTL_MAXX, *Cq = Kqp + CTL_MAXX * CTL_MAXX;
    double *t1 = Cq + CTL_MAXX * CTL_MAXX, *t2 = t1 + CTL_MAXX * CTL_MAXX;
    double *inv = t2 + CTL_MAXX * CTL_MAXX, *CD = inv + CTL_MAXX * CTL_MAXX;
    double f[CTL_MAXK + 1], Phiq[CTL_MAXK + 1], Phi, zero3[3] = {0, 0, 0}, qd0[CTL_MAXK + 1] = {0};
    crane_equations(e.model, e.pos0, zero3, zero3, lin->q0, qd0, Mm, f, Phiq, &Phi);

    force_ctx fc = {&e, lam, lin->q0, 4};
    double Phip[(CTL_MAXK + 2) * 3];
    derivative(force_fn, &fc, 3, 1 + n, e.pos0, Phip);          /* row 0: dPhi/dp */
    tangent_space(n, Phiq, lin->T);
    double gg = 0.0;
    for (int i = 0; i < n; i++) gg += Phiq[i] * Phiq[i];
    for (int i = 0; i < n; i++)
        for (int j = 0; j < 3; j++) lin->G[i * 3 + j] = -Phiq[i] * Phip[j] / gg;

    double qp[CTL_MAXK + 4];
    memcpy(qp, lin->q0, sizeof(double) * n);
    memcpy(qp + n, e.pos0, sizeof e.pos0);
    fc.which = 0;
    derivative(force_fn, &fc, n + 3, n, qp, Kqp);              /* -K (n x n+3) */
    fc.which = 1;
    derivative(force_fn, &fc, n, n, qd0, Cq);                 /* -Cq */
    double Cv[(CTL_MAXK + 1) * 3], Fa[(CTL_MAXK + 1) * 3];
    fc.which = 2;
    derivative(force_fn, &fc, 3, n, zero3, Cv);
    fc.which = 3;
    derivative(force_fn, &fc, 3, n, zero3, Fa);
    /* K, C with the signs of the equations: the derivatives are of the force */
    double *Kq = t1, *Kp = t2;          /* n x n, n x 3 */
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++) Kq[i * n + j] = -Kqp[i * (n + 3) + j];
        for (int j = 0; j < 3; j++) Kp[i * 3 + j] = -Kqp[i * (n + 3) + n + j];
        for (int j = 0; j < n; j++) Cq[i * n + j] = -Cq[i * n + j];
        for (int j = 0; j < 3; j++) Cv[i * 3 + j] = -Cv[i * 3 + j];
    }
    /* reduced matrices T' X T */
    double *tmp = CD;
    dl_mul(n, n, k, Mm, lin->T, tmp);
    dl_tmul(k, n, k, lin->T, tmp, lin->mass);
    dl_mul(n, n, k, Kq, lin->T, tmp);
    dl_tmul(k, n, k, lin->T, tmp, lin->stiffness);
    dl_mul(n, n, k, Cq, lin->T, tmp);
    dl_tmul(k, n, k, lin->T, tmp, lin->damping);
    for (int i = 0; i < k; i++)
        for (int j = i + 1; j < k; j++) {
            double *K = lin->stiffness, *M = lin->mass;
            K[i * k + j] = K[j * k + i] = (K[i * k + j] + K[j * k + i]) / 2;
            M[i * k + j] = M[j * k + i] = (M[i * k + j] + M[j * k + i]) / 2;
        }
    /* inv = Mr^-1 */
    double eye[CTL_MAXK * CTL_MAXK];
    for (int i = 0; i < k * k; i++) eye[i] = (i / k == i % k) ? 1.0 : 0.0;
    if (dl_solve(k, lin->mass, eye, k, inv) != 0) {
        status = ctl_fail(msg, CRANE_SINGULAR_MASS, -1, "the linearized crane's mass matrix is singular");
        goto done;
    }
    const int N = 2 * k + 6;
    /* forces of the drives on the reduced coordinates: T'(Kq G + Kp), T'(Cq G + Cv), T'(Fa - M G) */
    double kd[(CTL_MAXK + 1) * 3], cd[(CTL_MAXK + 1) * 3], fd[(CTL_MAXK + 1) * 3];
    dl_mul(n, n, 3, Kq, lin->G, kd);
    dl_mul(n, n, 3, Cq, lin->G, cd);
    dl_mul(n, n, 3, Mm, lin->G, fd);
    for (int i = 0; i < n * 3; i++) {
        kd[i] += Kp[i];
        cd[i] += Cv[i];
        fd[i] = Fa[i] - fd[i];
    }
    double rk[CTL_MAXK * 3], rc[CTL_MAXK * 3], rf[CTL_MAXK * 3];
    dl_tmul(k, n, 3, lin->T, kd, rk);
    dl_tmul(k, n, 3, lin->T, cd, rc);
    dl_tmul(k, n, 3, lin->T, fd, rf);
    double ik[CTL_MAXK * 3], ic[CTL_MAXK * 3], iff[CTL_MAXK * 3];
    dl_mul(k, k, 3, inv, rk, ik);
    dl_mul(k, k, 3, inv, rc, ic);
    dl_mul(k, k, 3, inv, rf, iff);
    double *ikr = t1, *icr = t2;        /* Mr^-1 Kr, Mr^-1 Cr (Kq, Kp no longer needed) */
    dl_mul(k, k, k, inv, lin->stiffness, ikr);
    dl_mul(k, k, k, inv, lin->damping, icr);
    for (int i = 0; i < k; i++) {
        lin->A[i * N + k + i] = 1.0;
        for (int j = 0; j < k; j++) {
            lin->A[(k + i) * N + j] = -ikr[i * k + j];
            lin->A[(k + i) * N + k + j] = -icr[i * k + j];
        }
        for (int j = 0; j < 3; j++) {
            lin->A[(k + i) * N + 2 * k + j] = -ik[i * 3 + j];
            lin->A[(k + i) * N + 2 * k + 3 + j] = -ic[i * 3 + j];
            lin->B[(k + i) * 3 + j] = iff[i * 3 + j];
        }
    }
    for (int j = 0; j < 3; j++) {
        lin->A[(2 * k + j) * N + 2 * k + 3 + j] = 1.0;
        lin->B[(2 * k + 3 + j) * 3 + j] = 1.0;
    }
    /* outputs */
    output_ctx oc = {&e, lin};
    double x0[CTL_MAXX + 3] = {0};
    derivative(output_fn, &oc, N + 3, CRANE_NOUT, x0, CD);
    for (int i = 0; i < CRANE_NOUT; i++) {
        for (int j = 0; j < N; j++) lin->C[i * N + j] = CD[i * (N + 3) + j];
        for (int j = 0; j < 3; j++) lin->D[i * 3 + j] = CD[i * (N + 3) + N + j];
    }
    output_fn(&oc, x0, lin->y0);
    for (int i = 0; i < CRANE_NOUT * N; i++)
        if (!isfinite(lin->C[i])) {
            status = ctl_fail(msg, CRANE_NONFINITE, -1, "the crane's outputs could not be linearized");
            goto done;
        }
done:
    free(e.model);
    free(e.state);
    free(work);
    return status;
}

/* ------------------------------------------------------------------------- axis model */

int ctl_axis_model_of(const ctl_linearization *lin, int axis, int reduce, ctl_axis_model *am,
                      crane_message *msg)
{
    const ctl_axis_def *ax = &CTL_AXES[axis];
    const int k = lin->k, N = 2 * k + 6;
    double bfull[CTL_MAXX] = {0}, d[3];
    for (int i = 0; i < N; i++)
        for (int c = 0; c < ax->ninputs; c++) bfull[i] += lin->B[i * 3 + ax->crane_inputs[c]];
    for (int j = 0; j < 3; j++) d[j] = bfull[2 * k + 3 + j];        /* which drives move */
    /* the forcing of the z'' rows by the drive's p, v and by u (k x 3) */
    double force[CTL_MAXK * 3];
    for (int i = 0; i < k; i++) {
        double fp = 0.0, fv = 0.0;
        for (int j = 0; j < 3; j++) {
            fp += lin->A[(k + i) * N + 2 * k + j] * d[j];
            fv += lin->A[(k + i) * N + 2 * k + 3 + j] * d[j];
        }
        force[i * 3] = fp;
        force[i * 3 + 1] = fv;
        force[i * 3 + 2] = bfull[k + i];
    }
    /* undamped modes: Kr v = w^2 Mr v, mass-normalized (Psi^T Mr Psi = I) */
    double L[CTL_MAXK * CTL_MAXK], S[CTL_MAXK * CTL_MAXK], Y[CTL_MAXK * CTL_MAXK], w2[CTL_MAXK];
    double Psi[CTL_MAXK * CTL_MAXK], Linv[CTL_MAXK * CTL_MAXK], eye[CTL_MAXK * CTL_MAXK];
    if (dl_cholesky(k, lin->mass, L) != 0)
        return ctl_fail(msg, CRANE_SINGULAR_MASS, -1, "the linearized mass matrix is not positive definite");
    for (int i = 0; i < k * k; i++) eye[i] = (i / k == i % k) ? 1.0 : 0.0;
    dl_solve(k, L, eye, k, Linv);
    double t[CTL_MAXK * CTL_MAXK];
    dl_mul(k, k, k, Linv, lin->stiffness, t);
    for (int i = 0; i < k; i++)                           /* S = Linv K Linv^T */
        for (int j = 0; j < k; j++) {
            double s = 0.0;
            for (int l = 0; l < k; l++) s += t[i * k + l] * Linv[j * k + l];
            S[i * k + j] = s;
        }
    for (int i = 0; i < k; i++)
        for (int j = i + 1; j < k; j++) S[i * k + j] = S[j * k + i] = (S[i * k + j] + S[j * k + i]) / 2;
    if (dl_sym_eigen(k, S, w2, Y) != 0)
        return ctl_fail(msg, CRANE_NONFINITE, -1, "the crane's modes could not be computed");
    dl_tmul(k, k, k, Linv, Y, Psi);                       /* Psi = Linv^T Y */
    /* modal forcing F = Psi^T Mr (forcing), i.e. Psi^T (Mr force) */
    double mforce[CTL_MAXK * 3], F[CTL_MAXK * 3];
    dl_mul(k, k, 3, lin->mass, force, mforce);
    dl_tmul(k, k, 3, Psi, mforce, F);
    double scale_f = 0.0;
    for (int i = 0; i < k * 3; i++) scale_f = fmax(scale_f, fabs(F[i]));
    /* the axis's measurements: C rows of z and z' */
    const double *C = lin->C;
    double scale_c = 0.0;
    double Cm[CTL_NMEAS * CTL_MAXX];
    for (int r = 0; r < CTL_NMEAS; r++)
        for (int j = 0; j < N; j++) Cm[r * N + j] = C[ax->crane_measured[r] * N + j];
    /* the scale of what the measurements see of a mode: C of its eta (z = psi eta) and eta' */
    for (int m = 0; m < k; m++)
        for (int r = 0; r < CTL_NMEAS; r++) {
            double a = 0.0, b = 0.0;
            for (int i = 0; i < k; i++) {
                a += Cm[r * N + i] * Psi[i * k + m];
                b += Cm[r * N + k + i] * Psi[i * k + m];
            }
            scale_c = fmax(scale_c, fmax(fabs(a), fabs(b)));
        }
    /* clusters of equal frequency, ascending; the kept shapes psi (mass-normalized) */
    double kept[CTL_MAXK * CTL_MAXK], omega[CTL_MAXK];
    int nkept = 0;
    for (int m0 = 0; m0 < k;) {
        const double wmax = sqrt(fmax(w2[k - 1], 0.0));
        const double scale = fmax(wmax, 1.0);
        int m1 = m0 + 1;
        while (m1 < k && fabs(sqrt(fmax(w2[m1], 0.0)) - sqrt(fmax(w2[m0], 0.0))) < 1e-6 * scale) m1++;
        const int size = m1 - m0;
        double Fc[CTL_MAXK * 3], U[CTL_MAXK * 3], sv[3], V[9];
        for (int i = 0; i < size; i++)
            for (int j = 0; j < 3; j++) Fc[i * 3 + j] = F[(m0 + i) * 3 + j];
        if (dl_svd(size, 3, Fc, U, sv, V) != 0)
            return ctl_fail(msg, CRANE_NONFINITE, -1, "the crane's modal forcing could not be decomposed");
        for (int j = 0; j < 3 && j < size; j++) {
            if (!(sv[j] > 1e-8 * scale_f)) continue;      /* not reached by the input */
            const double w = sqrt(fmax(w2[m0], 0.0));
            double psi[CTL_MAXK];
            for (int i = 0; i < k; i++) {
                double s = 0.0;
                for (int c = 0; c < size; c++) s += Psi[i * k + m0 + c] * U[c * 3 + j];
                psi[i] = s;
            }
            /* seen: the measurements move with it (C of its eta or eta') */
            double seen = 0.0;
            for (int r = 0; r < CTL_NMEAS; r++) {
                double a = 0.0, b = 0.0;
                for (int i = 0; i < k; i++) {
                    a += Cm[r * N + i] * psi[i];
                    b += Cm[r * N + k + i] * psi[i];
                }
                seen = fmax(seen, fmax(fabs(a), fabs(b)));
            }
            const int keep = !reduce || (w < SLOW_MODES && seen > 1e-8 * scale_c);
            if (!keep) continue;
            if (!(w > 0.0))
                return ctl_fail(msg, CRANE_NONFINITE, -1, "the crane has a mode of zero frequency the "
                                "axis's input reaches: no swing model");
            memcpy(kept + nkept * CTL_MAXK, psi, sizeof psi);
            omega[nkept++] = w;
        }
        m0 = m1;
    }
    /* S (basis, 2k x 2m) and P (coordinates, 2m x 2k) of the kept modes */
    const int nm = 2 * nkept, n = nm + 2;
    if (n > CTL_MAXS) return ctl_fail(msg, CRANE_BAD_PARAMETER, -1, "design model too large");
    double *Sb = calloc((size_t)2 * k * nm + 1, sizeof(double));
    double *P = calloc((size_t)2 * k * nm + 1, sizeof(double));
    if (!Sb || !P) {
        free(Sb);
        free(P);
        return ctl_fail(msg, CRANE_BAD_PARAMETER, -1, "out of memory");
    }
    for (int m = 0; m < nkept; m++) {
        const double *psi = kept + m * CTL_MAXK;
        double mp[CTL_MAXK];
        dl_mul(1, k, k, psi, lin->mass, mp);           /* psi^T Mr (Mr symmetric) */
        for (int i = 0; i < k; i++) {
            Sb[i * nm + 2 * m] = psi[i];
            Sb[(k + i) * nm + 2 * m + 1] = omega[m] * psi[i];
            P[(2 * m) * 2 * k + i] = mp[i];
            P[(2 * m + 1) * 2 * k + k + i] = mp[i] / omega[m];
        }
    }
    memset(am, 0, sizeof *am);
    am->n = n;
    /* A = [P Amm S, P Amd D; 0 1; 0 0], b = [P b; 0; 1], C = [Cmech S, Cdrive D] */
    for (int r = 0; r < nm; r++) {
        for (int c = 0; c < nm; c++) {
            double s = 0.0;
            for (int i = 0; i < 2 * k; i++) {
                double a = 0.0;
                for (int j = 0; j < 2 * k; j++) a += lin->A[i * N + j] * Sb[j * nm + c];
                s += P[r * 2 * k + i] * a;
            }
            am->A[r * n + c] = s;
        }
        double sp = 0.0, sv_ = 0.0, sb = 0.0;
        for (int i = 0; i < 2 * k; i++) {
            double ap = 0.0, av = 0.0;
            for (int j = 0; j < 3; j++) {
                ap += lin->A[i * N + 2 * k + j] * d[j];
                av += lin->A[i * N + 2 * k + 3 + j] * d[j];
            }
            sp += P[r * 2 * k + i] * ap;
            sv_ += P[r * 2 * k + i] * av;
            sb += P[r * 2 * k + i] * bfull[i];
        }
        am->A[r * n + nm] = sp;
        am->A[r * n + nm + 1] = sv_;
        am->b[r] = sb;
    }
    am->A[nm * n + nm + 1] = 1.0;
    am->b[nm + 1] = 1.0;
    for (int r = 0; r < CTL_NMEAS; r++) {
        for (int c = 0; c < nm; c++) {
            double s = 0.0;
            for (int i = 0; i < 2 * k; i++) s += Cm[r * N + i] * Sb[i * nm + c];
            am->C[r * n + c] = s;
        }
        double cp = 0.0, cv = 0.0;
        for (int j = 0; j < 3; j++) {
            cp += Cm[r * N + 2 * k + j] * d[j];
            cv += Cm[r * N + 2 * k + 3 + j] * d[j];
        }
        am->C[r * n + nm] = cp;
        am->C[r * n + nm + 1] = cv;
        am->y0[r] = lin->y0[ax->crane_measured[r]];
    }
    free(Sb);
    free(P);
    /* the swing mode: the largest low-frequency gain of the first angle among the kept
     * modes, |c| |b| / (2 |lambda|^2) of each mode's 2 x 2 block (module doc) */
    double best = -1.0;
    for (int m = 0; m < nkept; m++) {
        const double a11 = am->A[2 * m * n + 2 * m], a12 = am->A[2 * m * n + 2 * m + 1];
        const double a21 = am->A[(2 * m + 1) * n + 2 * m], a22 = am->A[(2 * m + 1) * n + 2 * m + 1];
        const double tr = a11 + a22, det = a11 * a22 - a12 * a21, disc = tr * tr / 4 - det;
        if (disc >= 0) continue;                         /* overdamped: not a swing */
        const double re = tr / 2, im = sqrt(-disc), mag2 = re * re + im * im;
        const double c1 = am->C[2 * n + 2 * m], c2 = am->C[2 * n + 2 * m + 1];
        const double b1 = am->b[2 * m], b2 = am->b[2 * m + 1];
        const double score = sqrt(c1 * c1 + c2 * c2) * sqrt(b1 * b1 + b2 * b2) / mag2;
        if (score > best) {
            best = score;
            am->swing_omega = sqrt(mag2);
            am->swing_zeta = -re / sqrt(mag2);
        }
    }
    if (best < 0)
        return ctl_fail(msg, CRANE_BAD_PARAMETER, -1, "invalid controller parameter design = -: "
                        "must be a design model with a swinging cargo");
    return CRANE_OK;
}

/* ------------------------------------------------------------------------- LQR, Kalman */

int ctl_lqr_design(const ctl_axis_model *am, double h, const ctl_tuning *tu, ctl_lqr *d,
                   crane_message *msg)
{
    const int n = am->n, n1 = n + 1;
    memset(d, 0, sizeof *d);
    d->n = n;
    double *w = malloc(sizeof(double) * (size_t)(12 * CTL_MAXS * CTL_MAXS + 64 * CTL_MAXS));
    if (!w) return ctl_fail(msg, CRANE_BAD_PARAMETER, -1, "out of memory");
    double *blk = w, *E = blk + (size_t)n1 * n1, *Q = E + (size_t)n1 * n1, *As = Q + (size_t)n1 * n1;
    double *Qs = As + (size_t)n1 * n1, *P = Qs + (size_t)n1 * n1, *t = P + (size_t)n1 * n1;
    double *AdT = t + (size_t)n1 * n1, *Qn = AdT + (size_t)n * n, *Pn = Qn + (size_t)n * n;
    double *CT = Pn + (size_t)n * n;
    int status = CRANE_OK;
    /* zero-order hold: exp([[A, b], [0, 0]] h) */
    memset(blk, 0, sizeof(double) * (size_t)n1 * n1);
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++) blk[i * n1 + j] = am->A[i * n + j] * h;
        blk[i * n1 + n] = am->b[i] * h;
    }
    if (dl_expm(n1, blk, E) != 0) {
        status = ctl_fail(msg, CRANE_NONFINITE, -1, "the design model could not be discretized");
        goto done;
    }
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++) d->Ad[i * n + j] = E[i * n1 + j];
        d->bd[i] = E[i * n1 + n];
    }
    /* Q = C^T W C + 1e-6 trace / n I */
    const double W[CTL_NMEAS] = {tu->q_position, tu->q_speed, tu->q_angle, tu->q_angle, tu->q_rate, tu->q_rate};
    double trace = 0.0;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double s = 0.0;
            for (int r = 0; r < CTL_NMEAS; r++) s += am->C[r * n + i] * W[r] * am->C[r * n + j];
            Q[i * n + j] = s;
        }
    for (int i = 0; i < n; i++) trace += Q[i * n + i];
    for (int i = 0; i < n; i++) Q[i * n + i] += 1e-6 * trace / n;
    /* the delayed system (x, u): As = [[Ad, bd], [0, 0]], Bs = e_n, Qs = diag(Q, 0) */
    memset(As, 0, sizeof(double) * (size_t)n1 * n1);
    memset(Qs, 0, sizeof(double) * (size_t)n1 * n1);
    double Bs[CTL_MAXS + 1] = {0};
    Bs[n] = 1.0;
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++) {
            As[i * n1 + j] = d->Ad[i * n + j];
            Qs[i * n1 + j] = Q[i * n + j];
        }
        As[i * n1 + n] = d->bd[i];
    }
    const double R = tu->r;
    if (dl_dare(n1, 1, As, Bs, Qs, &R, P, &d->residual_lqr) != 0 || !(d->residual_lqr < 1e-8)) {
        status = ctl_fail(msg, CRANE_NONFINITE, -1, "the LQR's Riccati equation has no stabilizing "
                          "solution here (residual %g): change the lqr.* weights", d->residual_lqr);
        goto done;
    }
    /* K = (R + Bs^T P Bs)^-1 Bs^T P As: row n of P */
    {
        const double s = R + P[n * n1 + n];
        for (int j = 0; j < n1; j++) {
            double v = 0.0;
            for (int l = 0; l < n1; l++) v += P[n * n1 + l] * As[l * n1 + j];
            d->K[j] = v / s;
        }
    }
    /* Kalman: process noise on the input, Qn = bd bd^T + 1e-6 trace / n I; DARE of (Ad^T, C^T) */
    trace = 0.0;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) Qn[i * n + j] = d->bd[i] * d->bd[j];
    for (int i = 0; i < n; i++) trace += Qn[i * n + i];
    for (int i = 0; i < n; i++) Qn[i * n + i] += 1e-6 * trace / n;
    dl_transpose(n, n, d->Ad, AdT);
    dl_transpose(CTL_NMEAS, n, am->C, CT);
    double Rn[CTL_NMEAS * CTL_NMEAS] = {0};
    for (int i = 0; i < CTL_NMEAS; i++) Rn[i * CTL_NMEAS + i] = MEASUREMENT_NOISE[i];
    if (dl_dare(n, CTL_NMEAS, AdT, CT, Qn, Rn, Pn, &d->residual_kalman) != 0
        || !(d->residual_kalman < 1e-8)) {
        status = ctl_fail(msg, CRANE_NONFINITE, -1, "the Kalman filter's Riccati equation has no "
                          "solution (residual %g)", d->residual_kalman);
        goto done;
    }
    /* L = Pn C^T (C Pn C^T + Rn)^-1, i.e. L^T = (C Pn C^T + Rn)^-1 C Pn */
    {
        double CP[CTL_NMEAS * CTL_MAXS], S[CTL_NMEAS * CTL_NMEAS], LT[CTL_NMEAS * CTL_MAXS];
        dl_mul(CTL_NMEAS, n, n, am->C, Pn, CP);
        for (int i = 0; i < CTL_NMEAS; i++)
            for (int j = 0; j < CTL_NMEAS; j++) {
                double s = Rn[i * CTL_NMEAS + j];
                for (int l = 0; l < n; l++) s += CP[i * n + l] * am->C[j * n + l];
                S[i * CTL_NMEAS + j] = s;
            }
        if (dl_solve(CTL_NMEAS, S, CP, n, LT) != 0) {
            status = ctl_fail(msg, CRANE_NONFINITE, -1, "the Kalman gain is singular");
            goto done;
        }
        dl_transpose(CTL_NMEAS, n, LT, d->L);
    }
    /* a unit displacement at rest: [A; C_position] x = (0, 1), least squares */
    {
        double M[(CTL_MAXS + 1) * CTL_MAXS], rhs[CTL_MAXS + 1] = {0};
        memcpy(M, am->A, sizeof(double) * (size_t)n * n);
        memcpy(M + n * n, am->C, sizeof(double) * n);
        rhs[n] = 1.0;
        if (dl_lstsq(n + 1, n, M, rhs, 1, 2.220446049250313e-16 * (n + 1), d->target) != 0) {
            status = ctl_fail(msg, CRANE_NONFINITE, -1, "the design model has no state at rest");
            goto done;
        }
    }
done:
    free(w);
    return status;
}
