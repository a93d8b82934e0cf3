/* The prepared controller and its per-step law (control.h): parameter checks, the design
 * of both axes, the planned move with its reference, the estimator and the limits.
 *
 * Timing (a Jacobi master): step k reads the crane at t_k; the crane applies u_k (the
 * previous output) over [t_k, t_k+1] and the new output w = u_k+1 over the next step. The
 * lqr mode tracks the design model's own response to the planned move (its state on the
 * grid of that timing) with the plan as feed-forward: the feedback acts on what the crane
 * does differently from the design model.
 */
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

#include "control.h"
#include "dlinalg.h"

size_t ctl_model_size(void) { return sizeof(ctl_model); }
size_t ctl_state_size(void) { return sizeof(ctl_state); }

/* "invalid controller parameter NAME = VALUE: must be ALLOWED" (VALUE as Python prints it) */
static int reject(crane_message *msg, const double *par, int i, const char *allowed)
{
    char text[40];
    const double x = par[i];
    if (CTL_PARAMETERS[i].kind == CRANE_INTEGER && isfinite(x)) snprintf(text, sizeof text, "%.0f", x);
    else {
        ctl_real_text(text, sizeof text, x);
        if (isfinite(x) && !strpbrk(text, ".e")) strcat(text, ".0");   /* a Real, as Python prints it */
    }
    return ctl_fail(msg, CRANE_BAD_PARAMETER, i, "invalid controller parameter %s = %s: must be %s",
                    CTL_PARAMETERS[i].name, text, allowed);
}

static int check(const double *par, crane_message *msg)
{
    const double mode = par[CTL_PAR_MODE];
    if (!(mode == CTL_LQR || mode == CTL_ZVD || mode == CTL_TRAPEZOID))
        return reject(msg, par, CTL_PAR_MODE, "1 (lqr), 2 (zvd) or 3 (trapezoid)");
    if (!(par[CTL_PAR_SAMPLETIME] > 0 && isfinite(par[CTL_PAR_SAMPLETIME])))
        return reject(msg, par, CTL_PAR_SAMPLETIME, "a finite time > 0 s");
    for (int a = 0; a < CTL_NAXES; a++) {
        const int limits[2] = {CTL_AXES[a].limit_a, CTL_AXES[a].limit_v};
        for (int j = 0; j < 2; j++)
            if (!(par[limits[j]] > 0 && isfinite(par[limits[j]])))
                return reject(msg, par, limits[j], "finite and > 0");
    }
    static const struct { int i; int strict; double hi; const char *allowed; } rules[] = {
        {CTL_PAR_LQR_QPOSITION, 1, HUGE_VAL, "> 0"},
        {CTL_PAR_LQR_QSPEED, 0, HUGE_VAL, ">= 0"},
        {CTL_PAR_LQR_QANGLE, 0, HUGE_VAL, ">= 0"},
        {CTL_PAR_LQR_QRATE, 0, HUGE_VAL, ">= 0"},
        {CTL_PAR_LQR_R, 1, HUGE_VAL, "> 0"},
        {CTL_PAR_LQR_REFERENCE, 1, 1.0, "in (0, 1]"},
        {CTL_PAR_ZVD_ZETA, 0, 1.0, "in [0, 1)"},
        {CTL_PAR_APPROACH_BAND, 1, HUGE_VAL, "> 0"},
    };
    for (size_t r = 0; r < sizeof rules / sizeof rules[0]; r++) {
        const double x = par[rules[r].i];
        const int low = rules[r].strict ? x > 0 : x >= 0;
        const int high = rules[r].i == CTL_PAR_ZVD_ZETA ? x < 1.0 : x <= rules[r].hi;
        if (!(low && high && isfinite(x))) return reject(msg, par, rules[r].i, rules[r].allowed);
    }
    return CRANE_OK;
}

/* the crane's parameters of the design model: design.*, the crane's starts otherwise */
static int design_parameters(const double *par, double *crane_par, crane_message *msg)
{
    for (int i = 0; i < CRANE_NPAR; i++) crane_par[i] = CRANE_PARAMETERS[i].start;
    for (int i = 0; i < CTL_NDESIGN; i++) crane_par[CTL_DESIGN[i][1]] = par[CTL_DESIGN[i][0]];
    crane_message m;
    memset(&m, 0, sizeof m);
    if (crane_check_parameters(crane_par, &m) == CRANE_OK) return CRANE_OK;
    int index = -1;
    for (int i = 0; i < CTL_NDESIGN; i++)
        if (CTL_DESIGN[i][1] == m.parameter) index = CTL_DESIGN[i][0];
    static const char prefix[] = "invalid parameter ";
    if (strncmp(m.text, prefix, sizeof prefix - 1) == 0)
        return ctl_fail(msg, CRANE_BAD_PARAMETER, index, "invalid controller parameter design.%s",
                        m.text + sizeof prefix - 1);
    return ctl_fail(msg, CRANE_BAD_PARAMETER, index, "invalid controller parameter %s: %s",
                    index >= 0 ? CTL_PARAMETERS[index].name : "design", m.text);
}

/* M = [[(I - L C) Ad, (I - L C) bd, -L y0, L], [Kx of those]] */
static void estimator(ctl_axis *ax)
{
    const int n = ax->lqr.n, cols = n + 2 + CTL_NMEAS;
    const ctl_lqr *d = &ax->lqr;
    double IL[CTL_MAXS * CTL_MAXS];
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double s = i == j ? 1.0 : 0.0;
            for (int r = 0; r < CTL_NMEAS; r++) s -= d->L[i * CTL_NMEAS + r] * ax->model.C[r * n + j];
            IL[i * n + j] = s;
        }
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++) {
            double s = 0.0;
            for (int l = 0; l < n; l++) s += IL[i * n + l] * d->Ad[l * n + j];
            ax->M[i * cols + j] = s;
        }
        double s = 0.0, y = 0.0;
        for (int l = 0; l < n; l++) s += IL[i * n + l] * d->bd[l];
        for (int r = 0; r < CTL_NMEAS; r++) y += d->L[i * CTL_NMEAS + r] * ax->model.y0[r];
        ax->M[i * cols + n] = s;
        ax->M[i * cols + n + 1] = -y;
        for (int r = 0; r < CTL_NMEAS; r++) ax->M[i * cols + n + 2 + r] = d->L[i * CTL_NMEAS + r];
    }
    for (int j = 0; j < cols; j++) {
        double s = 0.0;
        for (int i = 0; i < n; i++) s += d->K[i] * ax->M[i * cols + j];
        ax->M[n * cols + j] = s;
    }
}

int ctl_prepare(ctl_model *m, const double *par, crane_message *msg)
{
    int status = check(par, msg);
    if (status != CRANE_OK) return status;
    double crane_par[CRANE_NPAR];
    if ((status = design_parameters(par, crane_par, msg)) != CRANE_OK) return status;
    ctl_linearization *lin = malloc(sizeof *lin);   /* large: not on the stack */
    if (!lin) {
        status = ctl_fail(msg, CRANE_BAD_PARAMETER, -1, "out of memory");
        goto done;
    }
    const ctl_tuning t = {par[CTL_PAR_LQR_QPOSITION], par[CTL_PAR_LQR_QSPEED], par[CTL_PAR_LQR_QANGLE],
                          par[CTL_PAR_LQR_QRATE], par[CTL_PAR_LQR_R], par[CTL_PAR_LQR_REFERENCE],
                          par[CTL_PAR_ZVD_ZETA], par[CTL_PAR_APPROACH_BAND]};
    const int mode = (int)par[CTL_PAR_MODE];
    const double h = par[CTL_PAR_SAMPLETIME];
    if ((status = ctl_linearize(crane_par, lin, msg)) != CRANE_OK) {
        if (msg->parameter >= 0 && msg->parameter < CRANE_NPAR) {   /* a design parameter */
            char text[CRANE_MESSAGE_SIZE];
            memcpy(text, msg->text, sizeof text);
            int index = -1;
            for (int i = 0; i < CTL_NDESIGN; i++)
                if (CTL_DESIGN[i][1] == msg->parameter) index = CTL_DESIGN[i][0];
            status = ctl_fail(msg, status, index, "invalid controller parameter design: %s", text);
        }
        goto done;
    }
    /* the design of both axes first, then m: a failure leaves m as it was */
    ctl_axis_model models[CTL_NAXES];
    for (int a = 0; a < CTL_NAXES; a++)
        if ((status = ctl_axis_model_of(lin, a, 1, &models[a], msg)) != CRANE_OK) goto done;
    memset(m, 0, sizeof *m);
    memcpy(m->par, par, sizeof m->par);
    m->mode = mode;
    m->h = h;
    m->tuning = t;
    for (int a = 0; a < CTL_NAXES; a++) {
        ctl_axis *ax = &m->axis[a];
        ax->model = models[a];
        ax->a_max = par[CTL_AXES[a].limit_a];
        ax->v_max = par[CTL_AXES[a].limit_v];
        if (mode != CTL_TRAPEZOID)
            ctl_zvd_shaper(ax->model.swing_omega, t.zvd_zeta, h, ax->amp, ax->delay);
        if (mode == CTL_LQR) {
            if ((status = ctl_lqr_design(&ax->model, h, &t, &ax->lqr, msg)) != CRANE_OK) {
                m->mode = 0;      /* not prepared */
                goto done;
            }
            estimator(ax);
        }
    }
done:
    free(lin);
    return status;
}

int ctl_initialize(const ctl_model *m, double t0, ctl_state *s, crane_message *msg)
{
    (void)m;
    if (!isfinite(t0)) return ctl_fail(msg, CRANE_BAD_TIME, -1, "the start time is not finite");
    memset(s, 0, sizeof *s);
    s->t = t0;
    s->first = 1;
    return CRANE_OK;
}

double ctl_time(const ctl_state *s) { return s->t; }

int ctl_outputs(const ctl_model *m, const ctl_state *s, double *out, crane_message *msg)
{
    (void)m;
    (void)msg;
    memcpy(out, s->out, sizeof s->out);
    return CRANE_OK;
}

int ctl_check_state(const ctl_model *m, const ctl_state *s, crane_message *msg)
{
    if (!isfinite(s->t) || (s->first != 0 && s->first != 1) || (s->ended != 0 && s->ended != 1))
        return ctl_fail(msg, CRANE_BAD_STATE, -1, "the bytes are not a state of this controller");
    for (int a = 0; a < CTL_NAXES; a++)
        if (s->axis[a].k < 0 || (s->axis[a].started != 0 && s->axis[a].started != 1))
            return ctl_fail(msg, CRANE_BAD_STATE, -1, "the bytes are not a state of this controller");
    (void)m;
    return CRANE_OK;
}

/* The plan from the state's start to its target, made unless it is the one in the cache. */
static int ensure_plan(ctl_model *m, int a, double start, double target, crane_message *msg)
{
    ctl_axis *ax = &m->axis[a];
    if (ax->planned && ax->plan_start == start && ax->plan_target == target) return CRANE_OK;
    const double distance = target - start, h = m->h;
    int n;
    if (m->mode == CTL_TRAPEZOID) n = ctl_move_steps(distance, ax->a_max, ax->v_max, h, 0.0, 0.0, ax->plan, CTL_MAXPLAN);
    else {
        const double f = m->mode == CTL_LQR ? m->tuning.reference : 1.0;
        n = ctl_shaped_move(distance, f * ax->a_max, f * ax->v_max, h, ax->amp, ax->delay,
                            m->tuning.band, ax->plan, CTL_MAXPLAN);
    }
    if (n < 0) {
        char a_text[32];
        ax->planned = 0;
        return ctl_fail(msg, CRANE_BAD_INPUT, -1, "the move to %s = %s m takes more than %d "
                        "samples: a larger sampleTime, larger limits or a shorter move",
                        CTL_INPUTS[CTL_AXES[a].target].name, ctl_real_text(a_text, sizeof a_text, target),
                        CTL_MAXPLAN);
    }
    ax->nplan = n;
    if (m->mode == CTL_LQR) {
        /* the reference: the design model's response to the plan, plan[j - 1] applied over
         * [t_j, t_j+1] (one sample in flight); its feedback Kx x_ref at each sample, then
         * at rest on the target */
        const int N = ax->lqr.n;
        const double *Ad = ax->lqr.Ad, *bd = ax->lqr.bd, *K = ax->lqr.K;
        const double y0 = ax->model.y0[0];
        double x[CTL_MAXS], next[CTL_MAXS];
        for (int i = 0; i < N; i++) x[i] = ax->lqr.target[i] * (start - y0);
        for (int j = 0; j <= n + 1; j++) {
            double f = 0.0;
            for (int i = 0; i < N; i++) f += K[i] * x[i];
            ax->feed[j] = f;
            const double applied = j == 0 ? 0.0 : j <= n ? ax->plan[j - 1] : 0.0;
            for (int i = 0; i < N; i++) {
                double s = 0.0;
                for (int l = 0; l < N; l++) s += Ad[i * N + l] * x[l];
                next[i] = s + bd[i] * applied;
            }
            memcpy(x, next, sizeof(double) * N);
        }
        double f = 0.0;
        for (int i = 0; i < N; i++) f += K[i] * ax->lqr.target[i];
        ax->feed[n + 2] = f * (target - y0);
        ax->nfeed = n + 3;
    }
    ax->plan_start = start;
    ax->plan_target = target;
    ax->planned = 1;
    return CRANE_OK;
}

/* the next output of axis a (m/s2) from its position, speed, target and feedback Kx x_k */
static double command(ctl_model *m, ctl_state *s, int a, double position, double speed,
                      double target, double feedback, crane_message *msg, int *status)
{
    ctl_axis *ax = &m->axis[a];
    if (!s->axis[a].started || target != s->axis[a].target) {   /* a new move, from rest */
        s->axis[a].started = 1;
        s->axis[a].start = position;
        s->axis[a].target = target;
        s->axis[a].k = 0;
    }
    if ((*status = ensure_plan(m, a, s->axis[a].start, s->axis[a].target, msg)) != CRANE_OK) return 0.0;
    const long k = s->axis[a].k, n = ax->nplan;
    double w = k < n ? ax->plan[k] : 0.0;
    const double u = s->axis[a].u;
    if (m->mode == CTL_LQR) {
        const double feed = k < ax->nfeed ? ax->feed[k] : ax->feed[ax->nfeed - 1];
        const double u_ref = (k > 0 && k <= n) ? ax->plan[k - 1] : 0.0;
        w += feed - feedback - ax->lqr.K[ax->lqr.n] * (u - u_ref);
    }
    s->axis[a].k = k + 1;
    /* limits: |w| <= a_max, and the speed at the end of the step w acts in within v_max */
    const double h = m->h, v_next = speed + h * u;
    const double lo = fmax(-ax->a_max, (-ax->v_max - v_next) / h);
    const double hi = fmin(ax->a_max, (ax->v_max - v_next) / h);
    w = lo <= hi ? fmin(fmax(w, lo), hi) : (v_next < 0 ? lo : hi);
    s->axis[a].u_prev = u;
    s->axis[a].u = w;
    return w;
}

/* the new commands of a sample from the inputs (both axes) */
static int sample(ctl_model *m, ctl_state *s, const double *in, double *out, crane_message *msg)
{
    double feedback[CTL_NAXES] = {0.0, 0.0};
    if (m->mode == CTL_LQR)
        for (int a = 0; a < CTL_NAXES; a++) {
            const ctl_axis *ax = &m->axis[a];
            const int n = ax->lqr.n, cols = n + 2 + CTL_NMEAS;
            double y[CTL_NMEAS], x[CTL_MAXS];
            for (int r = 0; r < CTL_NMEAS; r++) y[r] = in[CTL_AXES[a].measured[r]];
            if (s->first) {               /* the first estimate: least squares from y alone */
                double dy[CTL_NMEAS];
                for (int r = 0; r < CTL_NMEAS; r++) dy[r] = y[r] - ax->model.y0[r];
                const double rcond = 2.220446049250313e-16 * (n > CTL_NMEAS ? n : CTL_NMEAS);
                if (dl_lstsq(CTL_NMEAS, n, ax->model.C, dy, 1, rcond, x) != 0)
                    return ctl_fail(msg, CRANE_NONFINITE, -1, "the first state estimate failed");
                double f = 0.0;
                for (int i = 0; i < n; i++) f += ax->lqr.K[i] * x[i];
                feedback[a] = f;
            } else {                      /* x_k and Kx x_k = M (x_k-1, u_k-1, 1, y_k) */
                double z[CTL_MAXS + 2 + CTL_NMEAS];
                memcpy(z, s->axis[a].x, sizeof(double) * n);
                z[n] = s->axis[a].u_prev;
                z[n + 1] = 1.0;
                memcpy(z + n + 2, y, sizeof y);
                for (int i = 0; i <= n; i++) {
                    double v = 0.0;
                    for (int j = 0; j < cols; j++) v += ax->M[i * cols + j] * z[j];
                    if (i < n) x[i] = v;
                    else feedback[a] = v;
                }
            }
            memcpy(s->axis[a].x, x, sizeof(double) * n);
        }
    s->first = 0;
    for (int a = 0; a < CTL_NAXES; a++) {
        const ctl_axis_def *d = &CTL_AXES[a];
        int status = CRANE_OK;
        const double w = command(m, s, a, in[d->measured[0]], in[d->measured[1]], in[d->target],
                                 feedback[a], msg, &status);
        if (status != CRANE_OK) return status;
        for (int o = 0; o < d->noutputs; o++) out[d->outputs[o]] = w;
    }
    return CRANE_OK;
}

int ctl_step(ctl_model *m, ctl_state *s, double step, const double *in, double *out,
             crane_message *msg)
{
    char a[32], b[32];
    const double h = m->h;
    if (s->ended)
        return ctl_fail(msg, CRANE_BAD_TIME, -1, "a step after one shorter than the sample time: "
                        "the controller's samples ended at t = %s s", ctl_real_text(a, sizeof a, s->t));
    const int is_sample = fabs(step - h) <= 1e-9 * h;
    if (!is_sample && !(step >= 0 && step < h))
        return ctl_fail(msg, CRANE_BAD_TIME, -1, "communication step %s s differs from the sample "
                        "time the controller is designed for, sampleTime = %s s",
                        ctl_real_text(a, sizeof a, step), ctl_real_text(b, sizeof b, h));
    for (int i = 0; i < CTL_NIN; i++)
        if (!isfinite(in[i]))
            return ctl_fail(msg, CRANE_BAD_INPUT, -1, "input %s = %s is not finite",
                            CTL_INPUTS[i].name, ctl_real_text(a, sizeof a, in[i]));
    if (!is_sample) {                     /* a master reaching its stop time: hold */
        s->t += step;
        s->ended = 1;
        memcpy(out, s->out, sizeof s->out);
        return CRANE_OK;
    }
    ctl_state next = *s;
    double o[CTL_NOUT];
    memcpy(o, s->out, sizeof o);
    const int status = sample(m, &next, in, o, msg);
    if (status != CRANE_OK) return status;
    next.t = s->t + step;
    memcpy(next.out, o, sizeof o);
    *s = next;
    memcpy(out, o, sizeof o);
    return CRANE_OK;
}

void ctl_sizes(size_t *sizes)
{
    sizes[0] = sizeof(ctl_linearization);
    sizes[1] = sizeof(ctl_axis_model);
    sizes[2] = sizeof(ctl_lqr);
    sizes[3] = sizeof(ctl_tuning);
}
