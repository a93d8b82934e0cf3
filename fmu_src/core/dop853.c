/* Dormand-Prince 8(5,3), adaptive, with the lug-distance projection after every accepted
 * step (docs/model.md, "Integrator"). A jump of an input acceleration is never stepped across:
 * when the inputs at a communication point differ from the last ones, the integration
 * restarts exactly there. While they are held, the method keeps its own step across the
 * points and serves the state at each point from its 7th-order dense output, so the work
 * follows the dynamics, not the communication grid. */
#include <math.h>
#include <string.h>

#include "dop853.h"
#include "linalg.h"
#include "model.h"

/* The lower-order pairs, with their FSAL stage (scipy's RK45 and RK23 tables): one
 * Dormand-Prince 5(4) step costs 6 evaluations, one Bogacki-Shampine 3(2) step 3, against
 * DOP853's 12 (docs/model.md, "Integrator", for when each is used). */
typedef struct {
    int stages;          /* stages, the FSAL one not counted */
    double order;        /* of the error estimate: err ~ h^order */
    const double *c, *a, *b, *e;   /* a: stages x stages, row-major; e: stages + 1 */
} rk_pair;
static const double DP5_C[6] = {0.0, 0.2, 0.3, 0.8, 0.8888888888888888, 1.0};
static const double DP5_A[36] = {
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.2, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.075, 0.225, 0.0, 0.0, 0.0, 0.0,
    0.9777777777777777, -3.7333333333333334, 3.5555555555555554, 0.0, 0.0, 0.0,
    2.9525986892242035, -11.595793324188385, 9.822892851699436, -0.2908093278463649, 0.0, 0.0,
    2.8462752525252526, -10.757575757575758, 8.906422717743473, 0.2784090909090909, -0.2735313036020583, 0.0};
static const double DP5_B[6] = {0.09114583333333333, 0.0, 0.44923629829290207, 0.6510416666666666, -0.322376179245283, 0.13095238095238096};
static const double DP5_E[7] = {-0.0012326388888888888, 0.0, 0.0042527702905061394, -0.03697916666666667, 0.05086379716981132, -0.0419047619047619, 0.025};
static const double BS3_C[3] = {0.0, 0.5, 0.75};
static const double BS3_A[9] = {0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.75, 0.0};
static const double BS3_B[3] = {0.2222222222222222, 0.3333333333333333, 0.4444444444444444};
static const double BS3_E[4] = {0.06944444444444445, -0.08333333333333333, -0.1111111111111111, 0.125};
static const rk_pair PAIRS[2] = {{3, 3, BS3_C, BS3_A, BS3_B, BS3_E}, {6, 5, DP5_C, DP5_A, DP5_B, DP5_E}};

#define PI_BETA 0.06      /* the step controller's memory (Hairer: <= 0.1) */
#define PI_ALPHA (1.0 / 8 - 0.2 * PI_BETA)   /* DOP853.f: expo1 */
#define GATE_MAX 1024.0   /* most held points asked for before a step may cross a point */

/* The right-hand side of one input segment: the drives start at drv0 at time t0 and
 * accelerate at acc. f has ny + 1 entries: q', q'' and the multiplier. */
typedef struct {
    const crane_model *m;
    const double *acc, *drv0;
    double t0;
    double *nfev;
    crane_kin k;          /* the kinematics of the last evaluation */
    int kin_new;          /* ... which was at a trial's new point (time and state) */
} call;

static void set_call(call *c, const crane_model *m, const double *acc, const dop853_state *d,
                     double *nfev)
{
    c->m = m;
    c->acc = acc;
    c->drv0 = d->seg_drv0;
    c->t0 = d->seg_t0;
    c->nfev = nfev;
    c->kin_new = 0;
}

static int eval(call *c, double t, const double *y, double *f)
{
    ++*c->nfev;
    c->kin_new = 0;
    return crane_rhs(c->m, c->drv0, c->acc, t - c->t0, y, f, f + 2 * c->m->n, &c->k);
}

/* y + h sum_p a[p] K[p] over the first `stages` stages, into out (ny entries) */
CRANE_INLINE void combine_n(int ny, const double *y, double h, const double *a, int stages,
                            double K[][MAXY + 1], double *out)
{
    double sum[MAXY + 1];
    memset(sum, 0, (size_t)ny * sizeof(double));
    for (int p = 0; p < stages; p++) {      /* stage by stage, each sum still in the order
                                             * of p: fewer instructions, the same bits */
        const double ap = a[p], *Kp = K[p];
        for (int i = 0; i < ny; i++) sum[i] += ap * Kp[i];
    }
    for (int i = 0; i < ny; i++) out[i] = y[i] + h * sum[i];
}

/* compiled apart for the default crane's 24 states, whose sums then stay in registers */
static void combine(int ny, const double *y, double h, const double *a, int stages,
                    double K[][MAXY + 1], double *out)
{
    if (ny == 24) combine_n(24, y, h, a, stages, K, out);
    else combine_n(ny, y, h, a, stages, K, out);
}

/* One trial step of size h from the integrator's point (K[0] = f there) to t_new: the
 * stages, the new point ynew (its multiplier's integral in ynew[ny]) and f there in K[DOP_S],
 * evaluated at t_new itself, the time the point will have, so that settle can reuse that
 * evaluation's kinematics. Returns the error measure (accept if <= 1), INFINITY if an
 * evaluation failed (in *status). */
static double trial(call *c, const dop853_state *d, double h, double t_new,
                    double K[][MAXY + 1], double *ynew, int *status)
{
    const crane_model *m = c->m;
    const int ny = 2 * m->n;
    double ytmp[MAXY];
    *status = CRANE_OK;
    for (int st = 1; st < DOP_S; st++) {
        combine(ny, d->y, h, DOP_A[st], st, K, ytmp);
        if ((*status = eval(c, d->t + DOP_C[st] * h, ytmp, K[st]))) return INFINITY;
    }
    combine(ny, d->y, h, DOP_B, DOP_S, K, ynew);
    double lam_integral = 0;   /* not a state: the multiplier's integral over this step */
    for (int p = 0; p < DOP_S; p++) lam_integral += DOP_B[p] * K[p][ny];
    ynew[ny] = h * lam_integral;
    if (!crane_all_finite(ynew, ny)) return INFINITY;
    if ((*status = eval(c, t_new, ynew, K[DOP_S]))) return INFINITY;
    c->kin_new = 1;
    double e5 = 0, e3 = 0;
    for (int i = 0; i < ny; i++) {
        double s5 = 0, s3 = 0;
        for (int p = 0; p <= DOP_S; p++) { s5 += DOP_E5[p] * K[p][i]; s3 += DOP_E3[p] * K[p][i]; }
        const double sc = m->atol + m->rtol * fmax(fabs(d->y[i]), fabs(ynew[i]));
        s5 = fabs(s5) / sc; s3 = fabs(s3) / sc;
        if (s5 > e5) e5 = s5;
        if (s3 > e3) e3 = s3;
    }
    const double err = (e5 == 0 && e3 == 0) ? 0 : h * e5 * e5 / sqrt(e5 * e5 + 0.01 * e3 * e3);
    return isfinite(err) ? err : INFINITY;
}

/* One step of a lower-order pair from the integrator's point (K[0] = f there) to t_new
 * (d->t + h, as the caller's time has it): the new point into ynew, f there (at t_new itself, as in trial) into
 * K[p->stages]; the error measure (max norm, as DOP853's), INFINITY if an evaluation failed
 * (in *status). */
static double low_trial(call *c, const dop853_state *d, const rk_pair *p, double h,
                        double t_new, double K[][MAXY + 1], double *ynew, int *status)
{
    const crane_model *m = c->m;
    const int ny = 2 * m->n, S = p->stages;
    double ytmp[MAXY];
    *status = CRANE_OK;
    for (int st = 1; st < S; st++) {
        combine(ny, d->y, h, p->a + st * S, st, K, ytmp);
        if ((*status = eval(c, d->t + p->c[st] * h, ytmp, K[st]))) return INFINITY;
    }
    combine(ny, d->y, h, p->b, S, K, ynew);
    if (!crane_all_finite(ynew, ny)) return INFINITY;
    if ((*status = eval(c, t_new, ynew, K[S]))) return INFINITY;
    c->kin_new = 1;
    double err = 0;
    for (int i = 0; i < ny; i++) {
        double e = 0;
        for (int q = 0; q <= S; q++) e += p->e[q] * K[q][i];
        const double sc = m->atol + m->rtol * fmax(fabs(d->y[i]), fabs(ynew[i]));
        err = fmax(err, fabs(h * e) / sc);
    }
    return isfinite(err) ? err : INFINITY;
}

/* The interpolant of the accepted step h from (t0, y0), the step's start, to ynew: three
 * more evaluations (scipy's Dop853 _dense_output_impl). Component ny interpolates the
 * multiplier's integral, so its derivative is the multiplier. */
static int build_dense(call *c, dop853_state *d, double t0, const double *y0, double h,
                       double K[16][MAXY + 1], const double *ynew)
{
    const int ny = 2 * c->m->n, nc = ny + 1;
    double ytmp[MAXY];
    for (int s = 0; s < 3; s++) {
        combine(ny, y0, h, DOP_A_EXTRA[s], DOP_S + 1 + s, K, ytmp);
        const int status = eval(c, t0 + DOP_C_EXTRA[s] * h, ytmp, K[DOP_S + 1 + s]);
        if (status) return status;
    }
    for (int i = 0; i < nc; i++) {
        const double yi = i < ny ? y0[i] : 0, dy = i < ny ? ynew[i] - yi : ynew[i];
        double *D = d->dense + i;   /* row r at D[r * nc] */
        D[0] = yi;
        D[nc] = dy;
        D[2 * nc] = h * K[0][i] - dy;
        D[3 * nc] = 2 * dy - h * (K[DOP_S][i] + K[0][i]);
        for (int r = 0; r < 4; r++) {
            double sum = 0;
            for (int p = 0; p < 16; p++) sum += DOP_D[r][p] * K[p][i];
            D[(4 + r) * nc] = h * sum;
        }
    }
    d->dense_t0 = t0;
    d->dense_h = h;
    return CRANE_OK;
}

/* y at time t within the dense step, and f = (q', q'') there with the multiplier in *lam,
 * from the interpolant's derivative */
static void interpolate(const crane_model *m, const dop853_state *d, double t, double *y,
                        double *f, double *lam)
{
    const int n = m->n, ny = 2 * n;
    const double x = (t - d->dense_t0) / d->dense_h;
    const int nc = ny + 1;
    for (int i = 0; i < nc; i++) {
        const double *D = d->dense + i;
        double v = 0, dv = 0;
        if (i < n) {   /* q: its derivative, q', is interpolated itself */
            for (int j = 7; j >= 1; j--) v = (v + D[j * nc]) * ((7 - j) % 2 == 0 ? x : 1 - x);
            y[i] = D[0] + v;
            continue;
        }
        for (int j = 7; j >= 1; j--) {   /* F6 .. F0, times x and 1 - x by turns */
            v += D[j * nc];
            if ((7 - j) % 2 == 0) { dv = dv * x + v; v *= x; }
            else { dv = dv * (1 - x) - v; v *= 1 - x; }
        }
        if (i < ny) {
            y[i] = D[0] + v;
            f[i] = dv / d->dense_h;
        } else {
            *lam = dv / d->dense_h;
        }
    }
    memcpy(f, y + n, (size_t)n * sizeof(double));
}

/* after an accepted step: back onto Phi = 0, Phi' = 0 if the point drifted (f there is
 * then stale), swing in range. at_new: the point is the last trial's new point, whose
 * kinematics the last evaluation left if it was the trial's (kin_new) */
static int settle(call *c, dop853_state *d, int at_new)
{
    const crane_model *m = c->m;
    const int n = m->n;
    double pos[3], vel[3], Phiq[MAXN], Phi, Phid, rc;
    crane_drives_at(c->drv0, c->acc, d->t - c->t0, pos, vel);
    if (!(at_new && c->kin_new)) crane_kinematics(m, pos, vel, c->acc, d->y, d->y + n, &c->k);
    c->kin_new = 0;   /* d->y may now move (projection) */
    crane_constraint(m, &c->k, Phiq, &Phi, &Phid, &rc);
    if (fabs(Phi) > 1e-13 * m->d * m->d || fabs(Phid) > 1e-12 * m->d * m->d) {
        const int status = crane_project(m, pos, vel, c->acc, d->y, d->y + n, &c->k);
        if (status) return status;
        d->f_valid = 0;
    }
    for (int r = 0; r < 2; r++) {
        const int ix = 2 * m->N + 2 * m->M + 2 * r;
        if (fabs(d->y[ix]) > m->theta_max || fabs(d->y[ix + 1]) > m->theta_max)
            return CRANE_SWING_OVER;
    }
    return CRANE_OK;
}

#define LOW_PROBE 16     /* intervals between tries of a pair that does not fit ... */
#define LOW_PROBE_MAX 1024   /* ... doubled after each failed try, up to this */

/* One step of pair i over the whole interval [d->t, t_end]: *done if accepted (the
 * integrator's point is then t_end). Its proposed step is updated either way. */
static int low_step(call *c, crane_state *w, int i, double t_end, double K[][MAXY + 1],
                    double *ynew, int *done)
{
    dop853_state *d = &w->dp;
    const int ny = 2 * c->m->n;
    const rk_pair *p = &PAIRS[i];
    const double dt = t_end - d->t;
    int status;
    if (!d->f_valid) {
        if ((status = eval(c, d->t, d->y, d->f))) return status;
        d->f_valid = 1;
    }
    memcpy(K[0], d->f, (size_t)(ny + 1) * sizeof(double));
    const double err = low_trial(c, d, p, dt, t_end, K, ynew, &status);   /* failed: err infinite */
    d->low_h[i] = dt * (err == 0 ? 5 : isfinite(err) ? fmin(5, 0.9 * crane_det_pow(err, -1.0 / p->order)) : 0.2);
    if (!(err <= 1)) {
        w->nreject++;
        return CRANE_OK;
    }
    d->t = t_end;
    memcpy(d->y, ynew, (size_t)ny * sizeof(double));
    memcpy(d->f, K[p->stages], (size_t)(ny + 1) * sizeof(double));
    w->nstep++;
    *done = 1;
    return settle(c, d, 1);
}

/* A communication interval that no step will cross (docs/model.md, "Integrator"): one step of
 * the cheapest pair whose own step size covers it, Bogacki-Shampine 3(2) (3 evaluations a
 * step), then Dormand-Prince 5(4) (6), else DOP853's steps (12 each). A pair that does not
 * fit is tried again after LOW_PROBE intervals, the wait doubling with each failed try, so
 * that the tries cost at most a few per cent where it never fits. *done: covered. */
static int try_low(call *c, crane_state *w, double t_end, double K[][MAXY + 1], double *ynew,
                   int *done)
{
    dop853_state *d = &w->dp;
    const double dt = t_end - d->t;
    *done = 0;
    for (int i = 0; i < 2 && !*done; i++) {
        if (d->low_h[i] < dt && d->low_wait[i] > 0) {
            d->low_wait[i]--;
            continue;
        }
        const int fits = d->low_h[i] >= dt;
        const int status = low_step(c, w, i, t_end, K, ynew, done);
        if (status) return status;
        if (*done && !fits) d->low_back[i] = LOW_PROBE;   /* a try that fitted */
        if (!*done) {
            d->low_back[i] = d->low_back[i] > 0 ? fmin(LOW_PROBE_MAX, 2 * d->low_back[i]) : LOW_PROBE;
            d->low_wait[i] = d->low_back[i];
        }
    }
    return CRANE_OK;
}

/* The inputs changed at the state's point (or the integrator has no point of its own yet):
 * restart there. A step that had crossed the point was spent in vain: ask for more held
 * points before the next crossing. */
int crane_dense_restart(const crane_model *m, crane_state *w)
{
    dop853_state *d = &w->dp;
    const int ahead = d->valid != 0 && d->t > w->t;
    if (ahead) d->gate = fmin(GATE_MAX, 2 * fmax(1, d->gate));
    d->valid = 1;
    d->t = w->t;
    memcpy(d->y, w->y, (size_t)(2 * m->n) * sizeof(double));
    d->seg_t0 = w->t;
    memcpy(d->seg_drv0, w->drv, sizeof d->seg_drv0);
    d->dense_h = 0;
    d->held = 0;
    return ahead;
}

static int restart(const crane_model *m, crane_state *w, const double *acc, int held)
{
    dop853_state *d = &w->dp;
    const int n = m->n, ny = 2 * n;
    const int ahead = crane_dense_restart(m, w);
    d->f_valid = held;
    if (held) {
        memcpy(d->f, w->f_end, (size_t)ny * sizeof(double));
        d->f[ny] = w->lam_end;
    }
    if (!ahead) return CRANE_OK;
    /* an interpolated point: onto the constraint, as after a step */
    double nfev = 0;
    call c;
    set_call(&c, m, acc, d, &nfev);
    return settle(&c, d, 0);
}

/* Integrate the state w from w->t to t_end with the drive accelerations acc held
 * constant, in place (the caller keeps a copy: on failure w is to be discarded; w->h then
 * holds the step size reached, for the message). */
int crane_dop853_advance(const crane_model *m, crane_state *w, double t_end, const double *acc)
{
    const int n = m->n, ny = 2 * n;
    dop853_state *d = &w->dp;
    int status = CRANE_OK;
    if (!crane_all_finite(acc, 3) || !(t_end >= w->t)) return CRANE_NONFINITE;
    const int held = w->f_valid != 0 && crane_same_acc(acc, w->acc_end);   /* crane_step */
    if (!held || d->valid == 0) {
        if ((status = restart(m, w, acc, held))) return status;
    } else {
        if (d->t > w->t) d->gate = fmax(1, 0.5 * d->gate);   /* a crossing served a point */
        d->held++;
    }
    /* cross a point only after enough held ones: a crossing is lost if the inputs change */
    const int cross = held && d->held >= fmax(1, d->gate);
    call c;   /* not zeroed: its kinematics are scratch space */
    set_call(&c, m, acc, d, &w->nfev);
    double K[16][MAXY + 1], ynew[MAXY + 1];
    double h = w->h > 0 ? w->h : 1e-3;
    if (!cross && d->t == w->t && t_end > d->t) {
        int done;
        if ((status = try_low(&c, w, t_end, K, ynew, &done))) return status;
    }
    long steps = 0;
    int rejected = 0;
    while (d->t < t_end) {
        if (++steps > (long)m->max_steps) {
            w->h = h;
            return CRANE_TOO_MANY_STEPS;
        }
        if (h > m->h_max) h = m->h_max;
        int last = 0;
        double hs = h;
        if (d->t + 1.01 * hs >= t_end && (!cross || d->t + 0.99 * hs <= t_end)) {
            hs = t_end - d->t;
            last = 1;
        }
        if (!d->f_valid) {
            if ((status = eval(&c, d->t, d->y, d->f))) return status;
            d->f_valid = 1;
        }
        memcpy(K[0], d->f, (size_t)(ny + 1) * sizeof(double));
        const double t_new = last ? t_end : d->t + hs;
        const double err = trial(&c, d, hs, t_new, K, ynew, &status);
        if (err <= 1) {
            /* a step of its own size: PI control (DOP853.f's form), which steadies the step
             * where stability, not accuracy, limits it (the crane's fastest mode), where
             * plain control oscillates between accepted and rejected steps; a step
             * shortened to a point: plain control, as before crossing existed */
            double fac;
            if (last) {
                fac = err == 0 ? 5 : fmin(5, 0.9 * crane_det_pow(err, -1.0 / 8));
            } else {
                const double e = fmax(err, 1e-4), e_old = d->err_old > 0 ? d->err_old : 1e-4;
                fac = fmin(5, fmax(0.2, 0.9 * crane_det_pow(e, -PI_ALPHA) * crane_det_pow(e_old, PI_BETA)));
                d->err_old = e;
            }
            /* a step across t_end gets its interpolant, after settle: settle first reuses
             * the kinematics of the trial's last evaluation */
            const int crossed = !last && d->t + hs > t_end;
            const double t0 = d->t;
            double y0[MAXY];
            if (crossed) memcpy(y0, d->y, (size_t)ny * sizeof(double));
            d->t = t_new;
            memcpy(d->y, ynew, (size_t)ny * sizeof(double));
            memcpy(d->f, K[DOP_S], (size_t)(ny + 1) * sizeof(double));
            w->nstep++;
            if ((status = settle(&c, d, 1))) return status;
            if (crossed && (status = build_dense(&c, d, t0, y0, hs, K, ynew))) return status;
            double h_next = hs * fac;
            if (rejected) h_next = fmin(h_next, hs);   /* no growth right after a rejection */
            rejected = 0;
            if (!last || hs >= h) h = h_next;
            /* a short final step says nothing about the step the dynamics allow */
            else if (fac < 1) h = h_next;
        } else {
            w->nreject++;
            rejected = 1;
            h = hs * (isfinite(err) ? fmax(0.2, 0.9 * crane_det_pow(err, -1.0 / 8)) : 0.2);
            if (h < 1e-14 * (1 + fabs(d->t))) return CRANE_STEP_UNDERFLOW;
        }
    }
    if (d->t == t_end) {
        if (!d->f_valid) {   /* projected at the last step: evaluate at the final state */
            if ((status = eval(&c, d->t, d->y, d->f))) return status;
            d->f_valid = 1;
        }
        memcpy(w->y, d->y, (size_t)ny * sizeof(double));
        memcpy(w->f_end, d->f, (size_t)ny * sizeof(double));
        w->lam_end = d->f[ny];
    } else {
        interpolate(m, d, t_end, w->y, w->f_end, &w->lam_end);
    }
    double pos[3], vel[3];
    crane_drives_at(d->seg_drv0, acc, t_end - d->seg_t0, pos, vel);
    for (int i = 0; i < 3; i++) { w->drv[2 * i] = pos[i]; w->drv[2 * i + 1] = vel[i]; }
    w->t = t_end;
    w->h = h;
    if (!crane_all_finite(w->y, ny) || !crane_all_finite(w->drv, 6)) return CRANE_NONFINITE;
    memcpy(w->acc_end, acc, 3 * sizeof(double));
    w->f_valid = 1;
    return CRANE_OK;
}
