/* The core's public functions (crane.h): the life of one crane in time, with the checks
 * of its inputs and the messages of its failures. */
#include <math.h>
#include <string.h>

#include "model.h"

size_t crane_model_size(void) { return sizeof(crane_model); }
size_t crane_state_size(void) { return sizeof(crane_state); }
double crane_time(const crane_state *s) { return s->t; }

void crane_clear_message(crane_message *msg)
{
    if (!msg) return;
    msg->status = CRANE_OK;
    msg->warning = 0;
    msg->parameter = -1;
    msg->text[0] = 0;
}

int crane_outputs(const crane_model *m, const crane_state *s, double *out, crane_message *msg)
{
    double tmp[CRANE_NOUT];
    crane_clear_message(msg);
    const int status = crane_compute_outputs(m, s, tmp);
    if (status)
        return crane_fail(msg, status, -1, "outputs at t = %.6g s: %s", s->t,
                          crane_status_text(status));
    for (int i = 0; i < CRANE_NOUT; i++)
        if (!isfinite(tmp[i]))
            return crane_fail(msg, CRANE_NONFINITE, -1, "output %s at t = %.6g s is not finite",
                              CRANE_OUTPUTS[i].name, s->t);
    memcpy(out, tmp, sizeof tmp);
    return CRANE_OK;
}

int crane_initialize(const crane_model *m, double t0, crane_state *s, crane_message *msg)
{
    crane_state w;
    double out[CRANE_NOUT];
    crane_clear_message(msg);
    if (!isfinite(t0))
        return crane_fail(msg, CRANE_BAD_TIME, -1, "start time %g s is not finite", t0);
    memset(&w, 0, sizeof w);
    w.t = t0;
    w.n_check = m->n;
    w.drv[2] = m->par[CRANE_PAR_TROLLEY1_X0];
    w.drv[4] = m->par[CRANE_PAR_TROLLEY2_X0];
    w.method = m->method;
    radau5_reset(&w.r5);
    int status = m->par[CRANE_PAR_INIT_EQUILIBRIUM] != 0 ? crane_equilibrium(m, w.y, msg)
                                                        : crane_undeformed(m, w.y, msg);
    if (status) return status;
    if ((status = crane_outputs(m, &w, out, msg))) return status;
    crane_check_range_initial(m, &w, msg);   /* warnings only: the limits are the parameters' */
    *s = w;
    return CRANE_OK;
}

/* seconds until x + v tau + a tau^2 / 2 first reaches the girder's end `end`, within
 * [0, dt] (the caller knows it does): the drive's own motion, for the message */
static double leave_time(double x, double v, double a, double end, double dt)
{
    double lo = 0.0, hi = dt;
    const double sign = end > x ? 1.0 : -1.0;
    for (int i = 0; i < 100; i++) {   /* bisection on the first crossing: robust for any a */
        const double mid = 0.5 * (lo + hi);
        double p_lo, p_hi;
        crane_drive_range(x, v, a, mid, &p_lo, &p_hi);
        if ((sign > 0 ? p_hi >= end : p_lo <= end)) hi = mid; else lo = mid;
    }
    return hi;
}

/* the inputs' checks of one step from s to t_end; CRANE_OK or the failure, with message */
static int check_step(const crane_model *m, const crane_state *s, double t_end,
                      const double *acc, crane_message *msg)
{
    static const int OFF[2] = {CRANE_TROLLEY1_OFF, CRANE_TROLLEY2_OFF};
    char value[48];
    for (int i = 0; i < CRANE_NIN; i++)
        if (!isfinite(acc[i])) {
            crane_format_real(value, sizeof value, acc[i]);
            return crane_fail(msg, CRANE_BAD_INPUT, -1, "input %s = %s is not finite",
                              CRANE_INPUTS[i].name, value);
        }
    if (!(isfinite(t_end) && t_end >= s->t))
        return crane_fail(msg, CRANE_BAD_TIME, -1, "end time %.17g is not a finite time after %.17g",
                          t_end, s->t);
    const double dt = t_end - s->t;
    for (int k = 1; k <= 2; k++) {   /* the trolley must stay on the girder over the step */
        const double x = s->drv[2 * k], v = s->drv[2 * k + 1], a = acc[k];
        double lo, hi;
        crane_drive_range(x, v, a, dt, &lo, &hi);
        if (lo >= 0 && hi <= m->L) continue;
        crane_format_real(value, sizeof value, a);
        const double end = lo < 0 ? 0.0 : m->L;
        const double when = s->t + leave_time(x, v, a, end, dt);
        return crane_fail(msg, OFF[k - 1], -1,
                          "trolley%d leaves the girder at t = %.6g s (in the step [%.6g, %.6g] s): "
                          "at x = %.6g m it moves at %.6g m/s toward the end x = %g m, and input "
                          "%s = %s %s; slow it down before it gets there",
                          k, when, s->t, t_end, x, v, end, CRANE_INPUTS[k].name, value,
                          a == 0 ? "keeps its speed" : (a > 0) == (end > x) ? "speeds it up"
                                                                            : "brakes it too late");
    }
    return CRANE_OK;
}

/* dst <- the bytes of src the state's method uses: for the explicit method everything
 * before the stiff method's part and of the dense output this crane's rows; for the stiff
 * method all but the unused rest of its Jacobian array (sized for the largest crane) */
static void copy_used(const crane_model *m, crane_state *dst, const crane_state *src)
{
    if (src->method != CRANE_STIFF) {
        memcpy(dst, src, CRANE_STATE_EXPLICIT(m));
        return;
    }
    const size_t jac = offsetof(crane_state, r5.jac), rest = offsetof(crane_state, r5.naccept);
    memcpy(dst, src, jac + (size_t)m->n * 2 * m->n * sizeof(double));   /* rows m1..n-1 */
    memcpy((char *)dst + rest, (const char *)src + rest, sizeof *src - rest);
}

/* t rounded to whole nanoseconds (libcosim's clock) below 1e6 s: importers that compute the
 * same communication times differently (k h against t += h) pass times a few ulp apart, and
 * the integrator's steps across held points follow the exact times, so that these few ulp
 * used to move a run by up to the integrator's tolerance */
static double on_clock(double t)
{
    return fabs(t) < 1e6 ? floor(t * 1e9 + 0.5) / 1e9 : t;
}

int crane_step(const crane_model *m, crane_state *s, double t_end, const double *acc,
               double *out, crane_message *msg)
{
    crane_clear_message(msg);
    if (isfinite(t_end)) t_end = on_clock(t_end);
    int status = check_step(m, s, t_end, acc, msg);
    if (status) return status;
    /* inputs within a few ulp of the last step's count as held (crane_held_acc); the step
     * then uses the last step's values themselves, so that an importer's interpolation noise
     * (fmpy's w0 a + (1 - w0) a) leaves no trace in the results */
    double used[3];
    memcpy(used, s->f_valid && crane_held_acc(acc, s->acc_end) ? s->acc_end : acc, sizeof used);
    /* the state is advanced in place; on failure it is put back from this copy of the
     * bytes the method uses (one copy per step, not two: a step seldom fails) */
    const int stiff = s->method == CRANE_STIFF;
    crane_state before;
    copy_used(m, &before, s);
    status = stiff ? crane_radau5_advance(m, s, t_end, used) : crane_dop853_advance(m, s, t_end, used);
    if (status == CRANE_TOO_MANY_STEPS) {
        status = crane_too_many_steps(m, s, t_end, msg);   /* at the step size reached */
    } else if (status) {
        status = crane_fail(msg, status, -1, "integration from t = %.6g s to %.6g s failed: %s",
                            before.t, t_end, crane_status_text(status));
    } else {
        memcpy(s->acc, used, sizeof s->acc);
        double tmp[CRANE_NOUT];
        if (!(status = crane_outputs(m, s, tmp, msg))
            && !(status = crane_check_range_step(m, s, tmp, msg)))
            memcpy(out, tmp, sizeof tmp);
    }
    if (status) copy_used(m, s, &before);
    return status;
}

int crane_check_state(const crane_model *m, const crane_state *s, crane_message *msg)
{
    crane_clear_message(msg);
    if (s->n_check != m->n || !(s->method == CRANE_EXPLICIT || s->method == CRANE_STIFF)
        || !isfinite(s->t) || !crane_all_finite(s->y, 2 * m->n)
        || !crane_all_finite(s->drv, 6) || !crane_all_finite(s->acc, 3)
        || (s->dp.valid != 0 && !(s->dp.t >= s->t && isfinite(s->dp.t)
                                 && (s->dp.t == s->t || (s->dp.dense_h > 0
                                     && s->dp.dense_t0 <= s->t)))))
        return crane_fail(msg, CRANE_BAD_STATE, -1,
                          "not a state of this crane (it was saved by a crane with other "
                          "parameters, or is corrupt)");
    double out[CRANE_NOUT];
    return crane_outputs(m, s, out, msg);
}

/* ------------------------------------------------ access for the Python package and tests */

/* coordinates q, velocities qd (n each) and drives (Y - girder.y0, Y', X1, X1', X2, X2') */
void crane_state_vectors(const crane_model *m, const crane_state *s, double *q, double *qd,
                         double *drv)
{
    memcpy(q, s->y, (size_t)m->n * sizeof(double));
    memcpy(qd, s->y + m->n, (size_t)m->n * sizeof(double));
    memcpy(drv, s->drv, sizeof s->drv);
}

/* a state at (q, qd, drives) under accelerations acc, as if a step had just ended there */
void crane_make_state(const crane_model *m, double t, const double *q, const double *qd,
                      const double *drv, const double *acc, crane_state *s)
{
    memset(s, 0, sizeof *s);
    s->t = t;
    s->n_check = m->n;
    memcpy(s->y, q, (size_t)m->n * sizeof(double));
    memcpy(s->y + m->n, qd, (size_t)m->n * sizeof(double));
    memcpy(s->drv, drv, sizeof s->drv);
    memcpy(s->acc, acc, sizeof s->acc);
    s->method = m->method;
    radau5_reset(&s->r5);
}

/* the integrator's counters: evaluations, accepted and rejected steps, next step size;
 * the stiff method's Jacobians, LU decompositions and linear solves (0 under DOP853) */
void crane_stats(const crane_state *s, double *stats)
{
    stats[0] = s->nfev;
    stats[1] = s->nstep;
    stats[2] = s->nreject;
    stats[3] = s->h;
    stats[4] = s->r5.njac;
    stats[5] = s->r5.ndec;
    stats[6] = s->r5.nsol;
}

/* Mass matrix, generalized force (at rest if qd = 0), constraint gradient and value at
 * drives (pos, vel, acc): the statics and the tests against an independent derivation. */
int crane_equations(const crane_model *m, const double *pos, const double *vel,
                    const double *acc, const double *q, const double *qd, double *Mm,
                    double *f, double *Phiq, double *Phi)
{
    crane_kin k;
    double Phid, rc;
    crane_kinematics(m, pos, vel, acc, q, qd, &k);
    crane_assemble(m, &k, acc, q, qd, Mm, f);
    for (int i = 0; i < m->n; i++)             /* crane_assemble fills the lower triangle */
        for (int j = i + 1; j < m->n; j++) Mm[i * m->n + j] = Mm[j * m->n + i];
    crane_constraint(m, &k, Phiq, Phi, &Phid, &rc);
    return CRANE_OK;
}

/* q'' and the multiplier at a state */
int crane_accelerations(const crane_model *m, const double *pos, const double *vel,
                        const double *acc, const double *q, const double *qd, double *qdd,
                        double *lambda)
{
    crane_kin k;
    return crane_solve_accelerations(m, pos, vel, acc, q, qd, qdd, lambda, &k);
}
