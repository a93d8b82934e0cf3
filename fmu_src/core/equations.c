/* The equations of motion at one state: kinematics of every body, the mass matrix and the
 * generalized forces, the lug-distance constraint, the accelerations of the index-1 DAE and
 * the projection back onto the constraint (docs/model.md). */
#include <math.h>
#include <string.h>

#include "model.h"

/* Each function below takes the crane's dimensions as a value, d, so that the compiler can
 * make a copy of it for given ones. BY_DIMS(m, statement) runs the statement with d as
 * constants for each number of rope modes M <= 3, with the girder reduced or not, and as
 * variables otherwise; and with all of d constant for the default crane (N, M = 3, 1: the
 * paper's cases), whose girder loops then unroll too. */
static crane_dims model_dims(const crane_model *m)
{
    return crane_dims_of(m->N, m->M);
}

#define DIMS_CASE(M, R, ...) \
    case 2 * M + R: { const crane_dims d = crane_dims_with(m->N, M, R); __VA_ARGS__; }
#define BY_DIMS(m, ...) \
    if ((m)->N == 3 && (m)->M == 1) { const crane_dims d = crane_dims_with(3, 1, 1); __VA_ARGS__; } \
    switch (2 * (m)->M + crane_dims_of((m)->N, (m)->M).reduced) { \
    DIMS_CASE(0, 0, __VA_ARGS__) DIMS_CASE(0, 1, __VA_ARGS__) \
    DIMS_CASE(1, 0, __VA_ARGS__) DIMS_CASE(1, 1, __VA_ARGS__) \
    DIMS_CASE(2, 0, __VA_ARGS__) DIMS_CASE(2, 1, __VA_ARGS__) \
    DIMS_CASE(3, 0, __VA_ARGS__) DIMS_CASE(3, 1, __VA_ARGS__) \
    default: { const crane_dims d = model_dims(m); __VA_ARGS__; } \
    }

/* ---------------------------------------------------------------- kinematics */

CRANE_INLINE void kinematics_d(const crane_model *m, const crane_dims d, const double *pos,
                               const double *vel, const double *acc, const double *q,
                               const double *qd, crane_kin *k)
{
    const int N = d.N, M = d.M, nb = d.nb, xo = d.ng - d.xoff;   /* xi = q + xo */
    for (int r = 0; r < 2; r++) {
        const crane_rope *rp = &m->rope[r];
        crane_col *col = k->col[r];
        int nc = d.gcols;
        if (d.reduced) {            /* w(X_r), v(X_r): xi_r, xi_(2 + r) */
            col[0] = (crane_col){r, 0, {0, 0, 1}};
            col[1] = (crane_col){2 + r, 0, {0, 1, 0}};
        }
        const double X = pos[1 + r], Xd = vel[1 + r], Xdd = acc[1 + r];
        /* girder shape at the trolley, total time derivatives (docs/model.md) */
        double w = 0, wx = 0, wxx = 0, wd = 0, wdx = 0;
        double v = 0, vx = 0, vxx = 0, vd = 0, vdx = 0;
        const double th = CRANE_PI * X / m->L;
        double c1, s1;
        crane_det_sincos(th, &s1, &c1);
        double sp = 0, cp = 1, si = s1, ci = c1;   /* sin, cos of (i-1) th and i th */
        for (int i = 0; i < N; i++) {
            const double kw = (i + 1) * CRANE_PI / m->L;
            const double S = si, Sp = kw * ci, Spp = -kw * kw * si;
            const double a = q[i], ad = qd[i], b = q[N + i], bd = qd[N + i];
            w += a * S; wx += a * Sp; wxx += a * Spp; wd += ad * S; wdx += ad * Sp;
            v += b * S; vx += b * Sp; vxx += b * Spp; vd += bd * S; vdx += bd * Sp;
            k->S[r][i] = S;
            if (!d.reduced) {       /* the modal coordinates themselves */
                col[i] = (crane_col){i, 0, {0, 0, S}};
                col[N + i] = (crane_col){N + i, 0, {0, S, 0}};
            }
            const double sn = 2 * c1 * si - sp, cn = 2 * c1 * ci - cp;
            sp = si; cp = ci; si = sn; ci = cn;
        }
        k->w[r] = w; k->v[r] = v;
        double *P0 = k->P[r][0], *V0 = k->V[r][0], *g0 = k->g[r][0];
        P0[0] = X;   P0[1] = pos[0] + v;                   P0[2] = w;
        V0[0] = Xd;  V0[1] = vel[0] + vd + Xd * vx;        V0[2] = wd + Xd * wx;
        g0[0] = Xdd;
        g0[1] = acc[0] + 2 * Xd * vdx + Xdd * vx + Xd * Xd * vxx;
        g0[2] = 2 * Xd * wdx + Xdd * wx + Xd * Xd * wxx;

        /* rope direction and its derivatives */
        const int ix = 2 * N + 2 * M + 2 * r, iy = ix + 1;
        const double tx = q[ix], ty = q[iy], txd = qd[ix], tyd = qd[iy];
        double sx, cx, sy, cy;
        crane_det_sincos(tx, &sx, &cx);
        crane_det_sincos(ty, &sy, &cy);
        const double e[3] = {sx * cy, sy, cx * cy};
        const double ex[3] = {cx * cy, 0, -sx * cy};
        const double ey[3] = {-sx * sy, cy, -cx * sy};
        const double exx[3] = {-sx * cy, 0, -cx * cy};
        const double exy[3] = {-cx * sy, 0, sx * sy};
        const double eyy[3] = {-sx * cy, -sy, -cx * cy};
        double ed[3], kap[3];
        for (int i = 0; i < 3; i++) {
            ed[i] = ex[i] * txd + ey[i] * tyd;
            kap[i] = exx[i] * txd * txd + 2 * exy[i] * txd * tyd + eyy[i] * tyd * tyd;
        }
        k->lam[r][0] = 0;
        for (int j = 0; j < M; j++) {
            const int ic = 2 * N + r * M + j, a = 1 + j;
            const double cj = q[ic], cjd = qd[ic];
            col[nc++] = (crane_col){ic + xo, a, {e[0], e[1], e[2]}};
            k->lam[r][a] = cj;
            for (int i = 0; i < 3; i++) {
                k->g[r][a][i] = 2 * cjd * ed[i] + cj * kap[i];
                k->V[r][a][i] = cjd * e[i] + cj * ed[i];
                k->P[r][a][i] = cj * e[i];
            }
        }
        const int as = M + 1;
        k->lam[r][as] = 1;
        col[nc++] = (crane_col){ix + xo, -1, {ex[0], ex[1], ex[2]}};
        col[nc++] = (crane_col){iy + xo, -1, {ey[0], ey[1], ey[2]}};
        for (int i = 0; i < 3; i++) {
            k->g[r][as][i] = kap[i];
            k->V[r][as][i] = ed[i];
            k->P[r][as][i] = e[i];
        }
        /* lifting lug: the basis at s = l */
        double lam_end = 0;
        for (int a = 0; a < nb; a++) lam_end += k->lam[r][a] * rp->fend[a];
        for (int i = 0; i < 3; i++) {
            double gp = 0, vp = 0, pp = 0;
            for (int a = 0; a < nb; a++) {
                gp += rp->fend[a] * k->g[r][a][i];
                vp += rp->fend[a] * k->V[r][a][i];
                pp += rp->fend[a] * k->P[r][a][i];
            }
            k->gp[r][i] = gp; k->vp[r][i] = vp; k->p[r][i] = pp;
            memset(k->Jp[r][i], 0, (size_t)d.nx * sizeof(double));
        }
        for (int c = 0; c < d.ncol; c++) {
            const double sig = col[c].kind >= 0 ? rp->fend[col[c].kind] : lam_end;
            for (int i = 0; i < 3; i++) k->Jp[r][i][col[c].gc] = sig * col[c].u[i];
        }
    }
}

void crane_kinematics(const crane_model *m, const double *pos, const double *vel,
                      const double *acc, const double *q, const double *qd, crane_kin *k)
{
    BY_DIMS(m, kinematics_d(m, d, pos, vel, acc, q, qd, k); return);   /* every output */
}

/* ------------------------------------------------------ mass, forces, constraint */

/* T^T x: the girder's deflections w(X_1), w(X_2), v(X_1), v(X_2) of the n-vector x */
CRANE_INLINE void at_trolleys_d(const crane_model *m, const crane_dims d, const crane_kin *k,
                                const double *x, double *t)
{
    const int N = d.N;
    for (int r = 0; r < 2; r++) {
        double w = 0, v = 0;
        for (int i = 0; i < N; i++) { w += k->S[r][i] * x[i]; v += k->S[r][i] * x[N + i]; }
        t[r] = w;
        t[2 + r] = v;
    }
}

/* xi = E^T x: the girder's part of the n-vector x at the trolleys (if reduced), the rest
 * as is */
CRANE_INLINE void to_reduced_d(const crane_model *m, const crane_dims d, const crane_kin *k,
                               const double *x, double *xi)
{
    if (d.reduced) at_trolleys_d(m, d, k, x, xi);
    memcpy(xi + d.ng, x + d.xoff, (size_t)(d.nx - d.ng) * sizeof(double));
}

void crane_to_reduced(const crane_model *m, const crane_kin *k, const double *x, double *xi)
{
    to_reduced_d(m, model_dims(m), k, x, xi);
}

/* x += E xi: a force on xi as generalized forces of q */
CRANE_INLINE void add_from_reduced_d(const crane_model *m, const crane_dims d,
                                     const crane_kin *k, const double *xi, double *x)
{
    const int N = d.N, ng = d.ng, xo = d.xoff - ng;
    if (d.reduced)
        for (int i = 0; i < N; i++) {
            x[i] += k->S[0][i] * xi[0] + k->S[1][i] * xi[1];
            x[N + i] += k->S[0][i] * xi[2] + k->S[1][i] * xi[3];
        }
    for (int c = ng; c < d.nx; c++) x[c + xo] += xi[c];
}

/* Rope r's part of K and of the forces fx on xi (and of f: its elasticity). The cargo's
 * share of lug r is in Wc and wgc; its coupling to the other lug's acceleration bias is
 * C_12 fend_a gp_other, added to the bias of each basis function. */
CRANE_INLINE void assemble_rope_d(const crane_model *m, const crane_dims d, const crane_kin *k,
                                  int r, const double *q, const double *qd, double *K,
                                  double *fx, double *f)
{
    const int M = d.M, nb = d.nb, nx = d.nx;
    const crane_rope *rp = &m->rope[r];
    const crane_col *col = k->col[r];
    const int nc = d.ncol;
    const double *lam = k->lam[r], *go = k->gp[1 - r], c12 = m->C[1];
    double Wlam[MAXB], lWl = 0, Wg[MAXB][3], lamWg[3] = {0, 0, 0};
    for (int a = 0; a < nb; a++) {
        double s = 0;
        for (int b = 0; b < nb; b++) s += rp->Wc[a * MAXB + b] * lam[b];
        Wlam[a] = s;
        lWl += lam[a] * s;
    }
    /* Wg_a = sum_b Wc_ab g_b + C_12 fend_a gp_other - g wgc_a e_z: inertia bias minus
     * gravity, per basis function */
    for (int a = 0; a < nb; a++) {
        const double *Wa = rp->Wc + a * MAXB;
        double s0 = 0, s1 = 0, s2 = 0;
        for (int b = 0; b < nb; b++) {
            s0 += Wa[b] * k->g[r][b][0];
            s1 += Wa[b] * k->g[r][b][1];
            s2 += Wa[b] * k->g[r][b][2];
        }
        const double cf = c12 * rp->fend[a];
        Wg[a][0] = s0 + cf * go[0];
        Wg[a][1] = s1 + cf * go[1];
        Wg[a][2] = s2 + cf * go[2] - m->g * rp->wgc[a];
        for (int i = 0; i < 3; i++) lamWg[i] += lam[a] * Wg[a][i];
    }
    for (int c = 0; c < nc; c++) {
        const crane_col *A = &col[c];
        const double *Wg_c = A->kind >= 0 ? Wg[A->kind] : lamWg;
        fx[A->gc] -= A->u[0] * Wg_c[0] + A->u[1] * Wg_c[1] + A->u[2] * Wg_c[2];
        for (int c2 = c; c2 < nc; c2++) {
            const crane_col *B = &col[c2];
            double kWk;
            if (A->kind >= 0)
                kWk = B->kind >= 0 ? rp->Wc[A->kind * MAXB + B->kind] : Wlam[A->kind];
            else
                kWk = B->kind >= 0 ? Wlam[B->kind] : lWl;
            if (kWk == 0) continue;
            const double uu = A->u[0] * B->u[0] + A->u[1] * B->u[1] + A->u[2] * B->u[2];
            K[B->gc * nx + A->gc] += kWk * uu;   /* lower triangle: B->gc >= A->gc */
        }
    }
    /* rope elasticity: static tension, stiffness, Kelvin-Voigt damping */
    const int off = 2 * d.N + r * M;
    for (int j = 0; j < M; j++) {
        double s = rp->F[j];
        for (int i = 0; i < M; i++)
            s += rp->K[j * MAXM + i] * (q[off + i] + rp->tau * qd[off + i]);
        f[off + j] -= s;
    }
}

/* The cargo's coupling of the two lugs: C_12 (Jp_1^T Jp_2 + Jp_2^T Jp_1) over the columns of
 * rope 1 and rope 2, into K's lower triangle. Their columns are disjoint where the girder is
 * reduced; else they share the girder's, whose diagonal takes both terms. */
CRANE_INLINE void assemble_lug_coupling_d(const crane_model *m, const crane_dims d,
                                          const crane_kin *k, double *K)
{
    const int nx = d.nx;
    const double c12 = m->C[1];
    for (int c = 0; c < d.ncol; c++) {
        const int a = k->col[0][c].gc;
        const double j0 = k->Jp[0][0][a], j1 = k->Jp[0][1][a], j2 = k->Jp[0][2][a];
        for (int c2 = 0; c2 < d.ncol; c2++) {
            const int b = k->col[1][c2].gc;
            const double v = c12 * (j0 * k->Jp[1][0][b] + j1 * k->Jp[1][1][b]
                                    + j2 * k->Jp[1][2][b]);
            if (a > b) K[a * nx + b] += v;
            else K[b * nx + a] += a == b ? 2 * v : v;
        }
    }
}

/* The mass matrix is M = diag(mgir I, 0) + E K E^T: the girder's own modal mass and K, the
 * mass of trolleys, ropes and cargo in the reduced coordinates xi (nx x nx, row-major, its
 * lower triangle; docs/model.md, "Mass matrix"); f the generalized force in q,
 * f = Q_gravity - bias - dU/dq - damping.
 * Rope r contributes sum over its columns c, c' of (kappa_c Wc kappa_c') (u_c . u_c'):
 * Wc the Gram of the basis, mass-weighted, with the trolley in Wc[0][0] and the cargo's
 * share of its own lug (prepare.c). The cargo's coupling of the two lugs adds C_12 Jp_1^T Jp_2. */
CRANE_INLINE void assemble_reduced_d(const crane_model *m, const crane_dims d,
                                     const crane_kin *k, const double *acc, const double *q,
                                     const double *qd, double *K, double *f)
{
    const int N = d.N, n = d.n, nx = d.nx;
    double fx[MAXX];             /* the forces on xi */
    memset(K, 0, (size_t)nx * nx * sizeof(double));
    memset(f, 0, (size_t)n * sizeof(double));
    memset(fx, 0, (size_t)nx * sizeof(double));
    for (int i = 0; i < N; i++) {
        f[i] -= m->Ka[i] * q[i] + m->Da[i] * qd[i];
        f[N + i] -= m->Kb[i] * q[N + i] + m->Db[i] * qd[N + i] + m->mu * m->ints[i] * acc[0];
    }
    if (m->n_damped)                        /* modes.dampAbove (stiff.c) */
        for (int i = 0; i < n; i++) {
            double s = 0;
            for (int j = 0; j < n; j++) s += m->dmode[i * n + j] * qd[j];
            f[i] -= s;
        }
    for (int r = 0; r < 2; r++) assemble_rope_d(m, d, k, r, q, qd, K, fx, f);
    assemble_lug_coupling_d(m, d, k, K);
    add_from_reduced_d(m, d, k, fx, f);
}

/* The mass matrix M (n x n, row-major: its lower triangle, which is all the Cholesky factor
 * reads; the upper stays zero, crane_equations mirrors it) and the generalized force f, for
 * the statics, the modes and the tests; the integration never forms it (mass_solve). */
void crane_assemble(const crane_model *m, const crane_kin *k, const double *acc,
                    const double *q, const double *qd, double *Mm, double *f)
{
    const crane_dims d = model_dims(m);
    const int N = d.N, n = d.n, nx = d.nx, ng = d.ng;
    double K[MAXX * MAXX], E[MAXN * MAXX], EK[MAXN * MAXX];
    assemble_reduced_d(m, d, k, acc, q, qd, K, f);
    for (int a = 0; a < nx; a++)
        for (int b = a + 1; b < nx; b++) K[a * nx + b] = K[b * nx + a];
    memset(E, 0, (size_t)n * nx * sizeof(double));
    if (d.reduced)
        for (int i = 0; i < N; i++)
            for (int r = 0; r < 2; r++) {
                E[i * nx + r] = k->S[r][i];
                E[(N + i) * nx + 2 + r] = k->S[r][i];
            }
    for (int c = ng; c < nx; c++) E[(c - ng + d.xoff) * nx + c] = 1;
    for (int i = 0; i < n; i++)
        for (int b = 0; b < nx; b++) {
            double s = 0;
            for (int a = 0; a < nx; a++) s += E[i * nx + a] * K[a * nx + b];
            EK[i * nx + b] = s;
        }
    memset(Mm, 0, (size_t)n * n * sizeof(double));
    for (int i = 0; i < n; i++)
        for (int j = 0; j <= i; j++) {
            double s = 0;
            for (int b = 0; b < nx; b++) s += EK[i * nx + b] * E[j * nx + b];
            Mm[i * n + j] = s;
        }
    for (int i = 0; i < 2 * N; i++) Mm[i * n + i] += m->mgir;
}

/* mass_solve's girder part: x_g, y_g from b_g and z = L^-1 b_r, Y = L^-1 Krg (X's rows:
 * z_x, z_y, then Y's 4 columns; it leaves z - Y T^T x_g in z, for the back substitution) */
CRANE_INLINE int girder_solve_d(const crane_model *m, const crane_dims d, const crane_kin *k,
                                const double *K, double X[][MAXX], double *x, double *y)
{
    const int N = d.N, nx = d.nx, nr = nx - 4;
    double (*Y)[MAXX] = X + 2, S[4][4], Z[16], G[2][2] = {{0, 0}, {0, 0}};
    int piv[4];
    for (int i = 0; i < N; i++) {
        G[0][0] += k->S[0][i] * k->S[0][i];
        G[0][1] += k->S[0][i] * k->S[1][i];
        G[1][1] += k->S[1][i] * k->S[1][i];
    }
    G[1][0] = G[0][1];
    for (int a = 0; a < 4; a++)              /* S = Kgg - Y^T Y */
        for (int b = 0; b <= a; b++) {
            double s = K[a * nx + b];
            for (int i = 0; i < nr; i++) s -= Y[a][i] * Y[b][i];
            S[a][b] = S[b][a] = s;
        }
    for (int a = 0; a < 4; a++) {            /* Z = mgir I + G S, G per bending plane */
        const int p = a / 2 * 2, r = a % 2;
        for (int b = 0; b < 4; b++)
            Z[a * 4 + b] = G[r][0] * S[p][b] + G[r][1] * S[p + 1][b] + (a == b ? m->mgir : 0);
    }
    if (crane_lu_factor(Z, 4, piv)) return -1;
    double *rhs[2] = {x, y};
    for (int v = 0; v < 2; v++) {
        double *b = rhs[v], *z = X[v], c[4] = {0, 0, 0, 0}, t[4], u[4];
        for (int i = 0; i < nr; i++)         /* Y^T z */
            for (int a = 0; a < 4; a++) c[a] += Y[a][i] * z[i];
        for (int i = 0; i < N; i++) {        /* b_g - T Y^T z */
            b[i] -= k->S[0][i] * c[0] + k->S[1][i] * c[1];
            b[N + i] -= k->S[0][i] * c[2] + k->S[1][i] * c[3];
        }
        at_trolleys_d(m, d, k, b, t);
        crane_lu_apply(Z, 4, piv, t);
        for (int a = 0; a < 4; a++) u[a] = S[a][0] * t[0] + S[a][1] * t[1] + S[a][2] * t[2] + S[a][3] * t[3];
        for (int i = 0; i < N; i++) {
            b[i] = (b[i] - k->S[0][i] * u[0] - k->S[1][i] * u[1]) / m->mgir;
            b[N + i] = (b[N + i] - k->S[0][i] * u[2] - k->S[1][i] * u[3]) / m->mgir;
        }
        at_trolleys_d(m, d, k, b, t);        /* T^T x_g */
        for (int i = 0; i < nr; i++) z[i] -= Y[0][i] * t[0] + Y[1][i] * t[1] + Y[2][i] * t[2] + Y[3][i] * t[3];
    }
    return 0;
}

/* x <- M^-1 x and y <- M^-1 y, M = diag(mgir I, 0) + E K E^T (K from assemble_reduced, its
 * lower triangle), by blocks (docs/model.md, "Mass matrix"): K = [[Kgg, Kgr], [Krg, Krr]]
 * over xi's girder part (4) and the rope coordinates, Krr = L L^T. Eliminating the rope
 * coordinates, x_r = Krr^-1 (b_r - Krg T^T x_g), leaves (mgir I + T S T^T) x_g =
 * b_g - T Y^T z with Y = L^-1 Krg, z = L^-1 b_r, S = Kgg - Y^T Y (4 x 4) and T the mode
 * shapes at the trolleys, which Woodbury's identity solves with the 4 x 4 matrix
 * mgir I + G S, G = T^T T: a factor of the ropes' size and one of 4, whatever the number of
 * girder modes. Without the reduction (N <= 2: xi = q), a Cholesky factor of M itself.
 * 0, or -1 if M is singular. */
CRANE_INLINE int mass_solve_d(const crane_model *m, const crane_dims d, const crane_kin *k,
                              const double *K, double *x, double *y)
{
    const int nx = d.nx, ng = d.ng, nr = nx - ng, xo = d.xoff, nc = 2 + ng;
    double Lr[MAXX * MAXX], dinv[MAXX], X[6][MAXX];   /* z_x, z_y, then Y */
    for (int i = 0; i < nr; i++) {
        const double *Ki = K + (ng + i) * nx;
        memcpy(Lr + i * nr, Ki + ng, (size_t)(i + 1) * sizeof(double));
        for (int a = 0; a < ng; a++) X[2 + a][i] = Ki[a];   /* Krg */
    }
    memcpy(X[0], x + xo, (size_t)nr * sizeof(double));
    memcpy(X[1], y + xo, (size_t)nr * sizeof(double));
    if (!d.reduced)                         /* xi = q: M = K + the girder's modal mass */
        for (int i = 0; i < 2 * d.N; i++) Lr[i * nr + i] += m->mgir;
    if (crane_cholesky(Lr, nr, dinv)) return -1;
    for (int c = 0; c < nc; c++) crane_chol_forward(Lr, dinv, nr, X[c]);
    if (d.reduced && girder_solve_d(m, d, k, K, X, x, y)) return -1;
    for (int v = 0; v < 2; v++) {            /* x_r = L^-T (z - Y T^T x_g) */
        crane_chol_backward(Lr, dinv, nr, X[v]);
        memcpy((v ? y : x) + xo, X[v], (size_t)nr * sizeof(double));
    }
    return 0;
}

/* constraint Phi = |p2 - p1|^2 - d^2: gradient (in q, n entries), time derivative and the
 * right-hand side of Phi_q q'' = rhs (the part of Phi'' not proportional to q'') */
CRANE_INLINE void constraint_d(const crane_model *m, const crane_dims d, const crane_kin *k,
                               double *Phiq, double *Phi, double *Phid, double *rhs)
{
    double dp[3], dv[3], dg[3], Phix[MAXX];
    for (int i = 0; i < 3; i++) {
        dp[i] = k->p[1][i] - k->p[0][i];
        dv[i] = k->vp[1][i] - k->vp[0][i];
        dg[i] = k->gp[1][i] - k->gp[0][i];
    }
    for (int c = 0; c < d.nx; c++) {
        double s = 0;
        for (int i = 0; i < 3; i++) s += dp[i] * (k->Jp[1][i][c] - k->Jp[0][i][c]);
        Phix[c] = 2 * s;
    }
    memset(Phiq, 0, (size_t)d.n * sizeof(double));
    add_from_reduced_d(m, d, k, Phix, Phiq);
    const double pp = dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2];
    *Phi = pp - m->d * m->d;
    *Phid = 2 * (dp[0] * dv[0] + dp[1] * dv[1] + dp[2] * dv[2]);
    *rhs = -2 * (dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2])
           - 2 * (dp[0] * dg[0] + dp[1] * dg[1] + dp[2] * dg[2]);
}

void crane_constraint(const crane_model *m, const crane_kin *k, double *Phiq, double *Phi,
                      double *Phid, double *rhs)
{
    constraint_d(m, model_dims(m), k, Phiq, Phi, Phid, rhs);
}

/* accelerations of the DAE in index-1 form; lambda the multiplier */
CRANE_INLINE int solve_accelerations_d(const crane_model *m, const crane_dims d,
                                       const double *pos, const double *vel, const double *acc,
                                       const double *q, const double *qd, double *qdd,
                                       double *lambda, crane_kin *k)
{
    const int n = d.n;
    double K[MAXX * MAXX], Phiq[MAXN], y[MAXN], Phi, Phid, rhs;
    kinematics_d(m, d, pos, vel, acc, q, qd, k);
    assemble_reduced_d(m, d, k, acc, q, qd, K, qdd);
    constraint_d(m, d, k, Phiq, &Phi, &Phid, &rhs);
    memcpy(y, Phiq, (size_t)n * sizeof(double));
    if (mass_solve_d(m, d, k, K, qdd, y)) return CRANE_SINGULAR_MASS;
    double s = 0, pz = 0;
    for (int c = 0; c < n; c++) { s += Phiq[c] * y[c]; pz += Phiq[c] * qdd[c]; }
    if (!(s > 0)) return CRANE_SINGULAR_CONSTRAINT;
    const double lam = (pz - rhs) / s;
    for (int c = 0; c < n; c++) qdd[c] -= lam * y[c];
    if (lambda) *lambda = lam;
    return CRANE_OK;
}

/* The evaluation the integrators repeat, compiled for the crane's dimensions (BY_DIMS): the
 * same operations in the same order as the general code, so the same bits. */
int crane_solve_accelerations(const crane_model *m, const double *pos, const double *vel,
                              const double *acc, const double *q, const double *qd,
                              double *qdd, double *lambda, crane_kin *k)
{
    BY_DIMS(m, return solve_accelerations_d(m, d, pos, vel, acc, q, qd, qdd, lambda, k));
}

int crane_rhs(const crane_model *m, const double *drv0, const double *acc, double tau,
               const double *y, double *dy, double *lambda, crane_kin *k)
{
    double pos[3], vel[3];
    const int n = m->n;
    crane_drives_at(drv0, acc, tau, pos, vel);
    memcpy(dy, y + n, (size_t)n * sizeof(double));
    return crane_solve_accelerations(m, pos, vel, acc, y, y + n, dy + n, lambda, k);
}

/* ------------------------------------------------------------------ projection */

/* Move (q, q') onto Phi = 0, Phi' = 0 along M^-1 Phi_q^T, the mass-weighted nearest point. */
int crane_project(const crane_model *m, const double *pos, const double *vel,
                   const double *acc, double *q, double *qd, crane_kin *k)
{
    const crane_dims d = model_dims(m);
    const int n = d.n;
    double K[MAXX * MAXX], f[MAXN], Phiq[MAXN], y[MAXN], Phi, Phid, rhs_c;
    for (int it = 0; it < 4; it++) {
        kinematics_d(m, d, pos, vel, acc, q, qd, k);
        constraint_d(m, d, k, Phiq, &Phi, &Phid, &rhs_c);
        if (fabs(Phi) <= 1e-15 * m->d * m->d && it > 0) break;
        assemble_reduced_d(m, d, k, acc, q, qd, K, f);
        memcpy(y, Phiq, (size_t)n * sizeof(double));
        if (mass_solve_d(m, d, k, K, y, f)) return CRANE_SINGULAR_MASS;
        double s = 0;
        for (int c = 0; c < n; c++) s += Phiq[c] * y[c];
        if (!(s > 0)) return CRANE_SINGULAR_CONSTRAINT;
        const double mu_p = Phi / s, mu_v = Phid / s;
        for (int c = 0; c < n; c++) { q[c] -= mu_p * y[c]; qd[c] -= mu_v * y[c]; }
        if (fabs(Phi) <= 1e-15 * m->d * m->d) break;
    }
    kinematics_d(m, d, pos, vel, acc, q, qd, k);
    constraint_d(m, d, k, Phiq, &Phi, &Phid, &rhs_c);
    if (fabs(Phi) > 1e-10 * m->d * m->d) return CRANE_PROJECTION;
    return CRANE_OK;
}
