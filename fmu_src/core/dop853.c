/* Dormand-Prince 8(5,3), adaptive, with the lug-distance projection after every accepted
 * step (README, "Integrator"). Every call ends exactly at its end time, so a jump of an
 * input acceleration is never stepped across. */
#include <math.h>
#include <string.h>

#include "dop853.h"
#include "model.h"

/* Integrate from s->t to t_end with the drive accelerations acc held constant.
 * On failure the state is left as it was (but for s->h after CRANE_TOO_MANY_STEPS: the
 * step size reached) and an error code returned. */
int crane_dop853_advance(const crane_model *m, crane_state *s, double t_end, const double *acc)
{
    const int n = m->n, ny = 2 * n;
    crane_state w;
    memcpy(&w, s, CRANE_STATE_HEAD);   /* the stiff integrator's part is not DOP853's */
    crane_kin k;
    double K[DOP_S + 1][MAXY], ytmp[MAXY], ynew[MAXY], lam_new = 0;
    const double t0 = w.t;
    const double drv0[6] = {w.drv[0], w.drv[1], w.drv[2], w.drv[3], w.drv[4], w.drv[5]};
    int have_k0 = 0, status = CRANE_OK;
    double lam = 0;
    if (!crane_all_finite(acc, 3)) return CRANE_NONFINITE;
    if (w.f_valid != 0 && crane_same_acc(acc, w.acc_end)) {
        memcpy(K[0], w.f_end, (size_t)ny * sizeof(double));
        lam = w.lam_end;
        have_k0 = 1;
    }
    if (!(t_end >= t0)) return CRANE_NONFINITE;
    double h = w.h > 0 ? w.h : 1e-3;
    long steps = 0;
    while (w.t < t_end) {
        if (++steps > (long)m->max_steps) {
            s->h = h;   /* the step reached, for the message (the caller discards s) */
            return CRANE_TOO_MANY_STEPS;
        }
        if (h > m->h_max) h = m->h_max;
        int last = 0;
        double hs = h;
        if (w.t + 1.01 * hs >= t_end) { hs = t_end - w.t; last = 1; }
        const double tau = w.t - t0;
        if (!have_k0) {
            if ((status = crane_rhs(m, drv0, acc, tau, w.y, K[0], &lam, &k))) return status;
            w.nfev++;
            have_k0 = 1;
        }
        for (int st = 1; st < DOP_S; st++) {
            for (int i = 0; i < ny; i++) {
                double sum = 0;
                for (int p = 0; p < st; p++) sum += DOP_A[st][p] * K[p][i];
                ytmp[i] = w.y[i] + hs * sum;
            }
            status = crane_rhs(m, drv0, acc, tau + DOP_C[st] * hs, ytmp, K[st], NULL, &k);
            w.nfev++;
            if (status) break;
        }
        double err = INFINITY;
        if (status == CRANE_OK) {
            for (int i = 0; i < ny; i++) {
                double sum = 0;
                for (int p = 0; p < DOP_S; p++) sum += DOP_B[p] * K[p][i];
                ynew[i] = w.y[i] + hs * sum;
            }
            status = crane_rhs(m, drv0, acc, tau + hs, ynew, K[DOP_S], &lam_new, &k);
            w.nfev++;
        }
        if (status == CRANE_OK && crane_all_finite(ynew, ny)) {
            double e5 = 0, e3 = 0;
            for (int i = 0; i < ny; i++) {
                double s5 = 0, s3 = 0;
                for (int p = 0; p <= DOP_S; p++) { s5 += DOP_E5[p] * K[p][i]; s3 += DOP_E3[p] * K[p][i]; }
                const double sc = m->atol + m->rtol * fmax(fabs(w.y[i]), fabs(ynew[i]));
                s5 = fabs(s5) / sc; s3 = fabs(s3) / sc;
                if (s5 > e5) e5 = s5;
                if (s3 > e3) e3 = s3;
            }
            err = (e5 == 0 && e3 == 0) ? 0 : hs * e5 * e5 / sqrt(e5 * e5 + 0.01 * e3 * e3);
            if (!isfinite(err)) err = INFINITY;
        }
        if (err <= 1) {
            const double fac = err == 0 ? 5 : fmin(5, 0.9 * pow(err, -1.0 / 8));
            w.t = last ? t_end : w.t + hs;
            memcpy(w.y, ynew, (size_t)ny * sizeof(double));
            memcpy(K[0], K[DOP_S], (size_t)ny * sizeof(double));
            lam = lam_new;
            w.nstep++;
            /* keep the lug distance exact */
            double pos[3], vel[3], Phiq[MAXN], Phi, Phid, rc;
            crane_drives_at(drv0, acc, w.t - t0, pos, vel);
            crane_kinematics(m, pos, vel, acc, w.y, w.y + n, &k);
            crane_constraint(m, &k, Phiq, &Phi, &Phid, &rc);
            if (fabs(Phi) > 1e-13 * m->d * m->d || fabs(Phid) > 1e-12 * m->d * m->d) {
                if ((status = crane_project(m, pos, vel, acc, w.y, w.y + n, &k))) return status;
                have_k0 = 0;
            }
            for (int r = 0; r < 2; r++) {
                const int ix = 2 * m->N + 2 * m->M + 2 * r;
                if (fabs(w.y[ix]) > m->theta_max || fabs(w.y[ix + 1]) > m->theta_max)
                    return CRANE_SWING_OVER;
            }
            if (!last || hs >= h) h = hs * fac;
            /* a short final step says nothing about the step the dynamics allow */
            else if (fac < 1) h = hs * fac;
        } else {
            w.nreject++;
            h = hs * (isfinite(err) ? fmax(0.2, 0.9 * pow(err, -1.0 / 8)) : 0.2);
            if (h < 1e-14 * (1 + fabs(w.t))) return CRANE_STEP_UNDERFLOW;
        }
    }
    double pos[3], vel[3];
    crane_drives_at(drv0, acc, t_end - t0, pos, vel);
    for (int i = 0; i < 3; i++) { w.drv[2 * i] = pos[i]; w.drv[2 * i + 1] = vel[i]; }
    w.t = t_end;
    w.h = h;
    if (!crane_all_finite(w.y, ny) || !crane_all_finite(w.drv, 6)) return CRANE_NONFINITE;
    if (!have_k0) {   /* projected at the last step: evaluate at the final state */
        const double tau = t_end - t0;
        if ((status = crane_rhs(m, drv0, acc, tau, w.y, K[0], &lam, &k))) return status;
        w.nfev++;
    }
    memcpy(w.f_end, K[0], (size_t)ny * sizeof(double));
    memcpy(w.acc_end, acc, 3 * sizeof(double));
    w.lam_end = lam;
    w.f_valid = 1;
    memcpy(s, &w, CRANE_STATE_HEAD);
    return CRANE_OK;
}

