/* Initial coordinates (docs/model.md, "Initial state"): static equilibrium or undeformed, both on
 * Phi = 0. The given swing angles thetaX1, thetaY1, thetaY2 are held (as by a fixture
 * released at t = 0); thetaX2 is the one that satisfies the lug-distance constraint. In
 * "equilibrium" the elastic coordinates and thetaX2 are in static equilibrium together with
 * the constraint force; in "undeformed" the elastic coordinates are zero.
 */
#include <math.h>
#include <string.h>

#include "model.h"

/* the drives at rest at their initial positions (Y relative to girder.y0) */
static void rest_drives(const crane_model *m, double *pos, double *zero)
{
    pos[0] = 0;
    pos[1] = m->par[CRANE_PAR_TROLLEY1_X0];
    pos[2] = m->par[CRANE_PAR_TROLLEY2_X0];
    zero[0] = zero[1] = zero[2] = 0;
}

/* static generalized force f (drives and coordinates at rest) and the constraint */
static void statics(const crane_model *m, const double *q, double *f, double *Phiq,
                    double *Phi)
{
    double pos[3], zero[3], qd[MAXN] = {0}, Mm[MAXN * MAXN], Phid, rhs;
    crane_kin k;
    rest_drives(m, pos, zero);
    crane_kinematics(m, pos, zero, zero, q, qd, &k);
    crane_assemble(m, &k, zero, q, qd, Mm, f);
    crane_constraint(m, &k, Phiq, Phi, &Phid, &rhs);
}

static int no_hang(const crane_model *m, crane_message *msg, const char *why)
{
    char d[48];
    crane_format_real(d, sizeof d, m->d);
    return crane_fail(msg, CRANE_NO_STATIC_SOLUTION, CRANE_PAR_CARGO_D,
                      "invalid parameter cargo.d = %s: must be a lug spacing with which the "
                      "cargo can hang from both ropes at the initial angles (%s)", d, why);
}

/* Why no thetaX2 closes the lug distance: the lug distance over the range of thetaX2 with
 * the other angles held, the elastic coordinates zero. The message names what to change. */
static int no_closure(const crane_model *m, double *q, crane_message *msg)
{
    const int ix2 = m->n - 4 + 2;
    double f[MAXN], Phiq[MAXN], Phi, lo = INFINITY, hi = 0;
    for (int i = 0; i <= 280; i++) {
        q[ix2] = -1.4 + 0.01 * i;
        statics(m, q, f, Phiq, &Phi);
        const double dist = sqrt(fmax(0, Phi + m->d * m->d));
        lo = fmin(lo, dist);
        hi = fmax(hi, dist);
    }
    const double *par = m->par, l1 = par[CRANE_PAR_ROPE1_L], l2 = par[CRANE_PAR_ROPE2_L];
    const double dy = fabs(l1 * crane_det_sin(par[CRANE_PAR_INIT_THETAY1]) - l2 * crane_det_sin(par[CRANE_PAR_INIT_THETAY2]));
    char d[48];
    crane_format_real(d, sizeof d, m->d);
    if (dy > m->d)
        return crane_fail(msg, CRANE_NO_STATIC_SOLUTION, CRANE_PAR_INIT_THETAY2,
                          "no initial state: the held out-of-plane angles init.thetaY1 = %g and "
                          "init.thetaY2 = %g rad put the lugs %.4g m apart across the girder, more "
                          "than cargo.d = %s m: choose angles closer to each other",
                          par[CRANE_PAR_INIT_THETAY1], par[CRANE_PAR_INIT_THETAY2], dy, d);
    if (lo > m->d) {
        const int cause = fabs(l1 - l2) > m->d ? CRANE_PAR_ROPE2_L
                          : dy > 0.5 * lo ? CRANE_PAR_INIT_THETAY2 : CRANE_PAR_CARGO_D;
        return crane_fail(msg, CRANE_NO_STATIC_SOLUTION, cause,
                          "no initial state: at any in-plane angle of rope 2 (|thetaX2| <= 1.4 rad) "
                          "the lugs stay at least %.4g m apart, more than cargo.d = %s m (rope1.l = "
                          "%g m, rope2.l = %g m, trolleys %g m apart, held angles init.thetaX1 = %g, "
                          "init.thetaY1 = %g, init.thetaY2 = %g rad): make the ropes' lengths or the "
                          "held angles closer, the trolleys closer, or cargo.d larger", lo, d, l1, l2,
                          fabs(par[CRANE_PAR_TROLLEY2_X0] - par[CRANE_PAR_TROLLEY1_X0]),
                          par[CRANE_PAR_INIT_THETAX1], par[CRANE_PAR_INIT_THETAY1],
                          par[CRANE_PAR_INIT_THETAY2]);
    }
    if (hi < m->d)
        return crane_fail(msg, CRANE_NO_STATIC_SOLUTION, CRANE_PAR_CARGO_D,
                          "no initial state: at any in-plane angle of rope 2 (|thetaX2| <= 1.4 rad) "
                          "the lugs come at most %.4g m apart, less than cargo.d = %s m: make "
                          "cargo.d smaller or the trolleys farther apart", hi, d);
    return no_hang(m, msg, "no thetaX2 satisfies |p2 - p1| = d");
}

int crane_undeformed(const crane_model *m, double *q, crane_message *msg)
{
    const int ne = m->n - 4, ix2 = ne + 2;
    double f[MAXN], Phiq[MAXN], Phi;
    memset(q, 0, (size_t)m->n * sizeof(double));
    q[ne] = m->par[CRANE_PAR_INIT_THETAX1];
    q[ne + 1] = m->par[CRANE_PAR_INIT_THETAY1];
    q[ne + 2] = m->par[CRANE_PAR_INIT_THETAX2];
    q[ne + 3] = m->par[CRANE_PAR_INIT_THETAY2];
    for (int it = 0; it < 60; it++) {
        statics(m, q, f, Phiq, &Phi);
        if (fabs(Phi) <= 1e-15 * m->d * m->d) return CRANE_OK;
        if (Phiq[ix2] == 0) return no_hang(m, msg, "the constraint does not depend on thetaX2");
        const double step = Phi / Phiq[ix2];
        q[ix2] -= fmax(-0.2, fmin(0.2, step));
        if (fabs(q[ix2]) > 1.4) break;
    }
    return no_closure(m, q, msg);
}

/* the static residual [f - lambda Phi_q, Phi / d^2] over the free coordinates */
static void residual(const crane_model *m, const int *free, int nf, const double *q,
                     double lam, double *r, double *Phiq)
{
    double f[MAXN], Phi;
    statics(m, q, f, Phiq, &Phi);
    for (int c = 0; c < nf; c++) r[c] = f[free[c]] - lam * Phiq[free[c]];
    r[nf] = Phi / (m->d * m->d);
}

/* Newton on [the free coordinates, lambda] from q; the Jacobian by central differences
 * of the equations. lam: the constraint multiplier found. */
static int newton(const crane_model *m, double *q, const int *free, int nf, double *lam_out,
                  crane_message *msg)
{
    const int nz = nf + 1;
    const double scale = m->g * (m->mp + m->par[CRANE_PAR_TROLLEY1_M] + m->par[CRANE_PAR_TROLLEY2_M]);
    double lam = 0, r[MAXN + 1], Phiq[MAXN], J[(MAXN + 1) * (MAXN + 1)];
    double qp[MAXN], qm[MAXN], rp[MAXN + 1], rm[MAXN + 1], Pq[MAXN], dz[MAXN + 1];
    residual(m, free, nf, q, lam, r, Phiq);
    for (int it = 0; it < 50; it++) {
        for (int col = 0; col < nf; col++) {
            const double h = 1e-7;
            memcpy(qp, q, (size_t)m->n * sizeof(double));
            memcpy(qm, q, (size_t)m->n * sizeof(double));
            qp[free[col]] += h;
            qm[free[col]] -= h;
            residual(m, free, nf, qp, lam, rp, Pq);
            residual(m, free, nf, qm, lam, rm, Pq);
            for (int row = 0; row < nz; row++) J[row * nz + col] = (rp[row] - rm[row]) / (2 * h);
        }
        for (int row = 0; row < nf; row++) J[row * nz + nf] = -Phiq[free[row]];
        J[nf * nz + nf] = 0;
        for (int i = 0; i < nz; i++) dz[i] = -r[i];
        if (crane_lu_solve(J, nz, dz)) return no_hang(m, msg, "the static equations are singular");
        for (int c = 0; c < nf; c++) q[free[c]] += dz[c];
        lam += dz[nf];
        residual(m, free, nf, q, lam, r, Phiq);
        double worst = 0;
        for (int c = 0; c < nf; c++) worst = fmax(worst, fabs(r[c]));
        if (worst < 1e-12 * scale && fabs(r[nf]) < 1e-15) {
            if (lam_out) *lam_out = lam;
            return CRANE_OK;
        }
        if (!crane_all_finite(q, m->n)) break;
    }
    return no_hang(m, msg, "the static solve did not converge");
}

/* the initial equilibrium: the elastic coordinates and thetaX2 free, the other angles held */
int crane_equilibrium(const crane_model *m, double *q, crane_message *msg)
{
    const int ne = m->n - 4;
    int free[MAXN];
    for (int c = 0; c < ne; c++) free[c] = c;
    free[ne] = ne + 2;
    const int status = crane_undeformed(m, q, msg);
    return status ? status : newton(m, q, free, ne + 1, NULL, msg);
}

int crane_free_equilibrium(const crane_model *m, double *q, double *lambda, crane_message *msg)
{
    int free[MAXN];
    for (int c = 0; c < m->n; c++) free[c] = c;
    const int status = crane_equilibrium(m, q, msg);
    return status ? status : newton(m, q, free, m->n, lambda, msg);
}
