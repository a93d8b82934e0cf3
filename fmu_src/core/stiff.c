/* The stiff integrator of the crane and the choice between it and DOP853 (README,
 * "Integrator"): RADAU5 (radau5.c) on y = [q, q'] with the index-1 accelerations as its
 * right-hand side, the same lug-distance projection and swing check after every accepted
 * step as DOP853, and the estimate of the crane's highest eigenfrequency that decides which
 * method a crane gets and names the mode a failing step is limited by. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model.h"

/* The right-hand side for one call: the drives start at drv0 at time t0 and accelerate at
 * acc (held over the call). */
typedef struct {
    const crane_model *m;
    double drv0[6], acc[3], t0;
    crane_kin k;
    double last_t, last_y[MAXY], last_lambda;   /* the last evaluation's point, multiplier */
} call;

static int rhs(void *ctx, double t, const double *y, double *dy)
{
    call *c = ctx;
    c->last_t = t;
    memcpy(c->last_y, y, 2 * (size_t)c->m->n * sizeof(double));
    return crane_rhs(c->m, c->drv0, c->acc, t - c->t0, y, dy, &c->last_lambda, &c->k);
}

/* after an accepted step: back onto Phi = 0, Phi' = 0 if it drifted; swing in range */
static int accepted(void *ctx, double t, double *y, int *moved)
{
    call *c = ctx;
    const crane_model *m = c->m;
    const int n = m->n;
    double pos[3], vel[3], Phiq[MAXN], Phi, Phid, rc;
    crane_drives_at(c->drv0, c->acc, t - c->t0, pos, vel);
    crane_kinematics(m, pos, vel, c->acc, y, y + n, &c->k);
    crane_constraint(m, &c->k, Phiq, &Phi, &Phid, &rc);
    if (fabs(Phi) > 1e-13 * m->d * m->d || fabs(Phid) > 1e-12 * m->d * m->d) {
        const int status = crane_project(m, pos, vel, c->acc, y, y + n, &c->k);
        if (status) return status;
        *moved = 1;
    }
    for (int r = 0; r < 2; r++) {
        const int ix = 2 * m->N + 2 * m->M + 2 * r;
        if (fabs(y[ix]) > m->theta_max || fabs(y[ix + 1]) > m->theta_max) return CRANE_SWING_OVER;
    }
    return CRANE_OK;
}

static int crane_code(int status)
{
    switch (status) {
    case RADAU5_TOO_MANY_STEPS: return CRANE_TOO_MANY_STEPS;
    case RADAU5_STEP_UNDERFLOW: return CRANE_STEP_UNDERFLOW;
    case RADAU5_SINGULAR: return CRANE_STEP_UNDERFLOW;
    case RADAU5_NONFINITE: return CRANE_NONFINITE;
    default: return status;   /* the crane's own code from a callback, or 0 */
    }
}

/* The inputs changed at the state's point (or the integrator has no point of its own
 * yet): restart there, as dop853.c does; a step that had crossed the point was lost. */
static int restart(call *c, crane_state *s, int held)
{
    const dop853_state *d = &s->dp;
    const int ahead = crane_dense_restart(c->m, s);
    if (!held) radau5_inputs_changed(&s->r5);
    if (!ahead) return CRANE_OK;
    /* an interpolated point: its f is not the integrator's, its polynomial not this one's;
     * onto the constraint, as after a step */
    radau5_inputs_changed(&s->r5);
    s->r5.cont_valid = 0;
    memcpy(c->drv0, d->seg_drv0, sizeof c->drv0);
    c->t0 = d->seg_t0;
    int moved = 0;
    return accepted(c, d->t, d->y, &moved);
}

/* Integrate s to t_end under acc with RADAU5. While the inputs are held the last step may
 * cross t_end (as DOP853's, dop853.c) and the state at t_end is then the collocation
 * polynomial's, with one evaluation there for its accelerations. On failure s may hold a
 * changed Jacobian and step size (the caller restores its copy). */
int crane_radau5_advance(const crane_model *m, crane_state *s, double t_end, const double *acc)
{
    dop853_state *d = &s->dp;
    const size_t ny = 2 * (size_t)m->n;
    call c;
    c.m = m;
    memcpy(c.acc, acc, sizeof c.acc);
    c.last_t = NAN;
    const int held = s->f_valid != 0 && crane_same_acc(acc, s->acc_end);   /* crane_step */
    int status;
    if (!held || d->valid == 0) {
        if ((status = restart(&c, s, held))) return status;
    } else {
        if (d->t > s->t) d->gate = fmax(1, 0.5 * d->gate);   /* a crossing served a point */
        d->held++;
    }
    memcpy(c.drv0, d->seg_drv0, sizeof c.drv0);
    c.t0 = d->seg_t0;
    radau5_problem p;
    memset(&p, 0, sizeof p);
    p.n = 2 * m->n;
    p.m1 = m->n;                 /* q' = v: systems of size n */
    p.rtol = m->rtol;
    p.atol = m->atol;
    p.weight = m->vweight;       /* velocities by the displacement they cause (model.h) */
    p.h_max = m->h_max;
    p.thet = RADAU5_THET;
    p.max_steps = (long)m->max_steps;
    /* Crossing costs one evaluation at each point inside a step (the outputs'
     * accelerations) and saves the steps shortened to land on the points (7-8 evaluations
     * each): it pays where a step spans two intervals or more. Where several steps fit
     * into one interval, the last two are split evenly instead, and crossing there
     * measured 15 % more evaluations (more Newton iterations). */
    p.cross = held && d->held >= fmax(1, d->gate) && s->r5.h_dyn > 2 * (t_end - d->t);
    p.f = rhs;
    p.accept = accepted;
    p.ctx = &c;
    if (d->t < t_end) {
        double t = d->t;
        const double acc0 = s->r5.naccept, rej0 = s->r5.nreject, nfev0 = s->r5.nfev;
        status = crane_code(radau5_integrate(&p, &s->r5, &t, d->y, t_end));
        s->nstep += s->r5.naccept - acc0;
        s->nreject += s->r5.nreject - rej0;
        s->nfev += s->r5.nfev - nfev0;
        s->h = s->r5.h;
        if (status) return status;
        if (t > t_end) {
            d->dense_h = s->r5.h_old;
            d->dense_t0 = t - d->dense_h;
        }
        d->t = t;
    }
    double pos[3], vel[3];
    crane_drives_at(c.drv0, acc, t_end - c.t0, pos, vel);
    for (int i = 0; i < 3; i++) { s->drv[2 * i] = pos[i]; s->drv[2 * i + 1] = vel[i]; }
    s->t = t_end;
    /* f and the multiplier at the end, for the outputs and the next call: the integrator's
     * last evaluation if it was there (it usually is), else one more */
    if (d->t == t_end) {
        memcpy(s->y, d->y, ny * sizeof(double));
        if (s->r5.f0_valid && c.last_t == t_end && !memcmp(c.last_y, s->y, ny * sizeof(double))) {
            memcpy(s->f_end, s->r5.f0, ny * sizeof(double));
            s->lam_end = c.last_lambda;
            memcpy(s->acc_end, acc, sizeof s->acc_end);
            s->f_valid = 1;
            return CRANE_OK;
        }
    } else {
        radau5_dense(&s->r5, (int)ny, d->t, d->y, t_end, s->y);
    }
    status = crane_rhs(m, c.drv0, acc, t_end - c.t0, s->y, s->f_end, &s->lam_end, &c.k);
    s->nfev++;
    if (status) return status;
    memcpy(s->acc_end, acc, sizeof s->acc_end);
    s->f_valid = 1;
    return CRANE_OK;
}

/* ------------------------------------------- highest eigenfrequency, method choice */

/* The acceleration rows A = [d q''/dq, d q''/dq'] (n x 2n, row-major) of the right-hand
 * side at (q, q' = 0) with the drives at rest, by central differences. */
static int acceleration_jacobian(const crane_model *m, const double *q, double *A)
{
    const int n = m->n;
    const double drv0[6] = {0, 0, m->par[CRANE_PAR_TROLLEY1_X0], 0, m->par[CRANE_PAR_TROLLEY2_X0], 0};
    const double acc[3] = {0, 0, 0};
    double y[MAXY], fp[MAXY], fm[MAXY];
    crane_kin k;
    memcpy(y, q, (size_t)n * sizeof(double));
    memset(y + n, 0, (size_t)n * sizeof(double));
    for (int j = 0; j < 2 * n; j++) {
        const double yj = y[j], h = 1e-6 * fmax(1, fabs(yj));
        y[j] = yj + h;
        int status = crane_rhs(m, drv0, acc, 0, y, fp, NULL, &k);
        y[j] = yj - h;
        if (!status) status = crane_rhs(m, drv0, acc, 0, y, fm, NULL, &k);
        y[j] = yj;
        if (status) return status;
        for (int i = 0; i < n; i++) A[i * 2 * n + j] = (fp[n + i] - fm[n + i]) / (2 * h);
    }
    return CRANE_OK;
}

/* x <- J x for the first-order system J = [[0, I], [A_q, A_v]] */
static void apply_jacobian(int n, const double *A, const double *x, double *out)
{
    memcpy(out, x + n, (size_t)n * sizeof(double));
    for (int i = 0; i < n; i++) {
        double s = 0;
        for (int j = 0; j < 2 * n; j++) s += A[i * 2 * n + j] * x[j];
        out[n + i] = s;
    }
}

/* Spectral radius of J by power iteration on J^2 (its eigenvalues +-i w of an undamped mode
 * become one real -w^2; a damped pair stays complex, so the radius is the mean growth over
 * many iterations); the coordinate the dominant vector moves most (angles as rope length
 * times angle) in *top. */
static double spectral_radius(const crane_model *m, const double *A, int *top)
{
    const int n = m->n, ny = 2 * n, iterations = 400, averaged = 200;
    double x[MAXY], u[MAXY], v[MAXY], weight[MAXN], log_growth = 0;
    for (int i = 0; i < ny; i++) x[i] = 1 + 0.5 * crane_det_sin(1.0 + i);
    for (int i = 0; i < n; i++) weight[i] = 1;
    for (int r = 0; r < 2; r++) {
        const int ix = 2 * m->N + 2 * m->M + 2 * r;
        weight[ix] = weight[ix + 1] = m->rope[r].l;
    }
    double size[MAXN] = {0};
    for (int it = 0; it < iterations; it++) {
        apply_jacobian(n, A, x, u);
        apply_jacobian(n, A, u, v);
        double norm = 0, before = 0;
        for (int i = 0; i < ny; i++) { norm += v[i] * v[i]; before += x[i] * x[i]; }
        if (!(norm > 0) || !isfinite(norm)) return norm == 0 ? 0 : NAN;
        if (it >= iterations - averaged) log_growth += 0.5 * crane_det_log(norm / before);
        norm = sqrt(norm);
        for (int i = 0; i < ny; i++) x[i] = v[i] / norm;
        if (it >= iterations - 2)
            for (int i = 0; i < n; i++) size[i] += fabs(x[i]) * weight[i];
    }
    *top = 0;
    for (int i = 1; i < n; i++)
        if (size[i] > size[*top]) *top = i;
    return sqrt(crane_det_exp(log_growth / averaged));   /* growth of J^2 per iteration: radius^2 */
}

/* ------------------------------------------------------- velocity error weight */

/* K = -df/dq (n x n) of the generalized force at (q, q' = 0), drives at rest, by central
 * differences, symmetrized; and the mass matrix there */
static int stiffness_and_mass(const crane_model *m, const double *q, double *K, double *Mm)
{
    const int n = m->n;
    const double pos[3] = {0, m->par[CRANE_PAR_TROLLEY1_X0], m->par[CRANE_PAR_TROLLEY2_X0]};
    const double zero[3] = {0, 0, 0};
    double qq[MAXN], qd[MAXN] = {0}, fp[MAXN], fm[MAXN], Mtmp[MAXN * MAXN];
    crane_kin k;
    memcpy(qq, q, (size_t)n * sizeof(double));
    crane_kinematics(m, pos, zero, zero, qq, qd, &k);
    crane_assemble(m, &k, zero, qq, qd, Mm, fp);
    for (int j = 0; j < n; j++) {
        const double h = 1e-6 * fmax(1, fabs(q[j]));
        qq[j] = q[j] + h;
        crane_kinematics(m, pos, zero, zero, qq, qd, &k);
        crane_assemble(m, &k, zero, qq, qd, Mtmp, fp);
        qq[j] = q[j] - h;
        crane_kinematics(m, pos, zero, zero, qq, qd, &k);
        crane_assemble(m, &k, zero, qq, qd, Mtmp, fm);
        qq[j] = q[j];
        for (int i = 0; i < n; i++) K[i * n + j] = -(fp[i] - fm[i]) / (2 * h);
    }
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) K[i * n + j] = K[j * n + i] = 0.5 * (K[i * n + j] + K[j * n + i]);
    return crane_all_finite(K, n * n) && crane_all_finite(Mm, n * n) ? CRANE_OK : CRANE_NONFINITE;
}

/* The crane's modes at q, without the lug-distance constraint (its weight and its damping of
 * fast modes need the modes' shapes and frequencies, not their last digit): K Phi = M Phi
 * Omega^2. With M = L L^T and C = L^-1 K L^-T = V Omega^2 V^T: Phi = L^-T V, Phi^T M = V^T L^T.
 * L: the factor (lower triangle, diagonal included, zeros above), dinv its diagonal's
 * reciprocals, V the eigenvectors of C (columns), w2 = Omega^2. */
static int undeformed_modes(const crane_model *m, const double *q, double *L, double *dinv,
                            double *V, double *w2)
{
    const int n = m->n;
    double K[MAXN * MAXN];
    int status = stiffness_and_mass(m, q, K, L);
    if (status) return status;
    if (crane_cholesky(L, n, dinv)) return CRANE_SINGULAR_MASS;
    for (int i = 0; i < n; i++) {
        L[i * n + i] = 1 / dinv[i];
        for (int j = i + 1; j < n; j++) L[i * n + j] = 0;
    }
    for (int pass = 0; pass < 2; pass++) {     /* K <- L^-1 K, then (L^-1 K^T): C in K */
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++) {
                double s = K[i * n + j];
                for (int p = 0; p < i; p++) s -= L[i * n + p] * K[p * n + j];
                K[i * n + j] = s * dinv[i];
            }
        for (int i = 0; i < n; i++)
            for (int j = i + 1; j < n; j++) { double t = K[i * n + j]; K[i * n + j] = K[j * n + i]; K[j * n + i] = t; }
    }
    return crane_symmetric_eigen(K, n, V, w2) ? CRANE_SINGULAR_CONSTRAINT : CRANE_OK;
}

/* W = Phi diag(1 / max(1, omega_k)) Phi^T M (model.h) from the modes */
static int velocity_weight(const crane_model *m, const double *L, const double *dinv,
                           const double *V, const double *w2, double *W)
{
    const int n = m->n;
    double Phi[MAXN * MAXN], B[MAXN * MAXN];
    for (int j = 0; j < n; j++)                /* Phi = L^-T V, column by column */
        for (int i = n - 1; i >= 0; i--) {
            double s = V[i * n + j];
            for (int p = i + 1; p < n; p++) s -= L[p * n + i] * Phi[p * n + j];
            Phi[i * n + j] = s * dinv[i];
        }
    for (int k = 0; k < n; k++) {              /* B = diag(1 / omega) V^T L^T */
        const double inv_omega = 1 / fmax(1, sqrt(fmax(0, w2[k])));
        for (int j = 0; j < n; j++) {
            double s = 0;
            for (int p = 0; p <= j; p++) s += V[p * n + k] * L[j * n + p];
            B[k * n + j] = inv_omega * s;
        }
    }
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double s = 0;
            for (int k = 0; k < n; k++) s += Phi[i * n + k] * B[k * n + j];
            W[i * n + j] = s;
        }
    return crane_all_finite(W, n * n) ? CRANE_OK : CRANE_NONFINITE;
}

/* modes.dampAbove (README, "Options that change the model"): a damping ratio of 1 added to
 * every mode above the frequency, D = M Phi_f diag(2 omega_k) Phi_f^T M
 * = (L V_f) diag(2 omega_k) (L V_f)^T over the fast modes f, so that they follow their
 * static deflection instead of ringing; the other modes keep their own damping (D Phi_k = 0
 * for them at the undeformed state). */
static void mode_damping(crane_model *m, const double *L, const double *V, const double *w2)
{
    const int n = m->n;
    const double omega_c = 2 * CRANE_PI * m->par[CRANE_PAR_MODES_DAMPABOVE];
    double LV[MAXN * MAXN], c[MAXN];
    m->n_damped = 0;
    m->damped_from = NAN;
    memset(m->dmode, 0, sizeof m->dmode);
    if (!(omega_c > 0)) return;
    for (int k = 0; k < n; k++) {
        const double omega = sqrt(fmax(0, w2[k]));
        c[k] = omega > omega_c ? 2 * omega : 0;
        if (c[k] == 0) continue;
        m->n_damped++;
        m->damped_from = fmin(isnan(m->damped_from) ? INFINITY : m->damped_from, omega / (2 * CRANE_PI));
    }
    for (int i = 0; i < n; i++)
        for (int k = 0; k < n; k++) {
            double s = 0;
            for (int p = 0; p <= i; p++) s += L[i * n + p] * V[p * n + k];
            LV[i * n + k] = s;
        }
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double s = 0;
            for (int k = 0; k < n; k++) s += LV[i * n + k] * c[k] * LV[j * n + k];
            m->dmode[i * n + j] = s;
        }
}

/* solver.method: as given, or (0) the stiff method above |lambda|max = STIFF_ABOVE. DOP853's
 * step on these cranes settles at |h lambda| of 1-2.5, so it costs 5-12 |lambda|max
 * evaluations per second, RADAU5 800-2,600 at about 1.5 times the cost each (its LU
 * decompositions); measured over 60 s of seven cranes (docs/model.md, "Stiff cranes") the stiff
 * method is the faster from about 200 1/s on. The bound sits at 300 1/s so that the paper's six
 * cases (|lambda|max <= 266 1/s) keep the explicit method and their results. */
#define DOP853_STABILITY 2.5      /* |h lambda| where DOP853's step settles, at best */
#define STIFF_ABOVE 300.0         /* 1/s */
void crane_choose_method(crane_model *m)
{
    const int n = m->n;
    double q[MAXN], A[MAXN * MAXY], L[MAXN * MAXN], dinv[MAXN], V[MAXN * MAXN], w2[MAXN];
    m->omega_max = NAN;
    m->top_coordinate = -1;
    m->n_damped = 0;
    m->damped_from = NAN;
    const int undeformed = crane_undeformed(m, q, NULL) == CRANE_OK;
    const int modes = undeformed && undeformed_modes(m, q, L, dinv, V, w2) == CRANE_OK;
    if (modes)
        mode_damping(m, L, V, w2);
    else if (m->par[CRANE_PAR_MODES_DAMPABOVE] > 0)
        m->n_damped = -1;   /* asked for, not possible: crane_prepare refuses the crane */
    const int known = undeformed && acceleration_jacobian(m, q, A) == CRANE_OK;
    if (known) m->omega_max = spectral_radius(m, A, &m->top_coordinate);
    const int asked = (int)m->par[CRANE_PAR_SOLVER_METHOD];
    if (asked == CRANE_EXPLICIT || asked == CRANE_STIFF)
        m->method = asked;
    else
        m->method = m->omega_max > STIFF_ABOVE ? CRANE_STIFF : CRANE_EXPLICIT;
    /* the stiff method's weight: from the modes, else each coordinate's own frequency */
    memset(m->vweight, 0, sizeof m->vweight);
    for (int i = 0; i < n; i++) m->vweight[i * n + i] = 1;
    if (m->method == CRANE_STIFF && known && !(modes && velocity_weight(m, L, dinv, V, w2, m->vweight) == CRANE_OK)) {
        memset(m->vweight, 0, sizeof m->vweight);
        for (int i = 0; i < n; i++) m->vweight[i * n + i] = 1 / fmax(1, sqrt(fabs(A[i * 2 * n + i])));
    }
}

double crane_explicit_steps_per_second(const crane_model *m)
{
    return m->omega_max / DOP853_STABILITY;
}

/* ------------------------------------------------------- the step budget's message */

/* "rope 1 axial mode 2 (rope.modes, rope1.EA, rope.zeta)": coordinate i in words, with the
 * parameters that set its frequency */
static void describe_coordinate(const crane_model *m, int i, char *buf, size_t size)
{
    const int N = m->N, M = m->M;
    if (i < 0)
        snprintf(buf, size, "unknown");
    else if (i < N)
        snprintf(buf, size, "girder vertical mode %d (girder.modes, girder.EIw, girder.zeta)", i + 1);
    else if (i < 2 * N)
        snprintf(buf, size, "girder horizontal mode %d (girder.modes, girder.EIv, girder.zeta)", i - N + 1);
    else if (i < 2 * N + 2 * M) {
        const int r = (i - 2 * N) / M + 1, j = (i - 2 * N) % M + 1;
        snprintf(buf, size, "rope %d axial mode %d (rope.modes, rope%d.EA, rope%d.l, rope.zeta)",
                 r, j, r, r);
    } else {
        const int r = (i - 2 * N - 2 * M) / 2 + 1;
        snprintf(buf, size, "the swing of rope %d (rope%d.l)", r, r);
    }
}

int crane_too_many_steps(const crane_model *m, const crane_state *s, double t_end,
                         crane_message *msg)
{
    char mode[160];
    describe_coordinate(m, m->top_coordinate, mode, sizeof mode);
    const double w = m->omega_max, h = s->h;
    if (s->method == CRANE_EXPLICIT)
        return crane_fail(msg, CRANE_TOO_MANY_STEPS, CRANE_PAR_SOLVER_MAXSTEPS,
                          "the step from t = %.6g s to %.6g s needs more than solver.maxSteps = %.0f "
                          "internal steps of the explicit method (solver.method = 1): its step "
                          "(%.3g s) is held down by the crane's fastest mode, %s, with |eigenvalue| "
                          "%.4g 1/s. Choose solver.method = 2 (stiff) or 0 (automatic), fewer "
                          "modes, or a larger solver.maxSteps", s->t, t_end, m->max_steps, h, mode, w);
    return crane_fail(msg, CRANE_TOO_MANY_STEPS, CRANE_PAR_SOLVER_MAXSTEPS,
                      "the step from t = %.6g s to %.6g s needs more than solver.maxSteps = %.0f "
                      "internal steps of the stiff method: the motion changes too fast for its "
                      "step (%.3g s; the crane's fastest mode is %s, with |eigenvalue| %.4g 1/s). "
                      "Use a smaller communication step, more damping (girder.zeta, rope.zeta), "
                      "fewer modes (girder.modes, rope.modes), or a larger solver.maxSteps",
                      s->t, t_end, m->max_steps, h, mode, w);
}

void crane_solver_info(const crane_model *m, double *info)
{
    info[0] = m->method;
    info[1] = m->omega_max;
    info[2] = m->top_coordinate;
    info[3] = m->n_damped;
    info[4] = m->damped_from;
}
