/* The outputs at a state, written by name (CRANE_OUT_* of the generated crane_config.h, so
 * the order of the table in crane/variables.py is the generator's business, not this file's).
 * docs/fmus.md, lists them with units. */
#include <math.h>
#include <string.h>

#include "model.h"

/* Tension at the trolley of an inextensible rope (M = 0), which no coordinate carries: the
 * force the cargo exerts on the lug (its equations in the lug positions: sum_l C_rl p_l'' =
 * F_rope + m_p g/2 e_z - lambda dPhi/dp_r), plus the rope's own weight and axial inertia,
 * T(0) = T(l) + mu_r int (g e_z - r'') . e ds with r'' . e = c'' . e - s |e'|^2.
 * xdd: the accelerations in the kinematics' coordinates xi (model.h). */
static double inextensible_tension(const crane_model *m, const crane_kin *k,
                                   const double *xdd, double lam, int r)
{
    const int as = m->M + 1;
    const crane_dims d = crane_dims_of(m->N, m->M);
    const crane_rope *rp = &m->rope[r];
    const double *e = k->P[r][as], *ed = k->V[r][as];
    double T_lug = 0, cdd_e = 0, ed2 = 0;
    for (int i = 0; i < 3; i++) {
        double F = -(i == 2 ? 0.5 * m->mp * m->g : 0);
        for (int l = 0; l < 2; l++) {
            double pdd = k->gp[l][i];
            for (int c = 0; c < d.nx; c++) pdd += k->Jp[l][i][c] * xdd[c];
            F += m->C[2 * r + l] * pdd;
        }
        const double dp = k->p[1][i] - k->p[0][i];
        F += lam * (r == 1 ? 2 * dp : -2 * dp);   /* dPhi/dp_r */
        T_lug -= e[i] * F;                          /* the rope pulls the lug towards the trolley */
        double cdd = k->g[r][0][i];
        for (int c = 0; c < d.gcols; c++) cdd += k->col[r][c].u[i] * xdd[k->col[r][c].gc];
        cdd_e += cdd * e[i];
        ed2 += ed[i] * ed[i];
    }
    const double l = rp->l;
    return T_lug + rp->mu_r * (l * (m->g * e[2] - cdd_e) + 0.5 * l * l * ed2);
}

/* the rope's stretch at the lug and its tension at the trolley */
static void rope_outputs(const crane_model *m, const crane_state *s, const crane_kin *k,
                         const double *qdd, double lam, int status, double *out)
{
    static const int STRETCH[2] = {CRANE_OUT_ROPE1_STRETCH, CRANE_OUT_ROPE2_STRETCH};
    static const int TENSION[2] = {CRANE_OUT_ROPE1_TENSION, CRANE_OUT_ROPE2_TENSION};
    const int N = m->N, M = m->M, n = m->n;
    const double *q = s->y, *qd = s->y + n;
    double xdd[MAXX];
    if (M == 0 && status == CRANE_OK) crane_to_reduced(m, k, qdd, xdd);
    for (int r = 0; r < 2; r++) {
        const crane_rope *rp = &m->rope[r];
        const int off = 2 * N + r * M;
        double stretch = 0, tension = rp->P0;
        for (int j = 0; j < M; j++) {
            stretch += rp->fend[1 + j] * q[off + j];
            tension += rp->EAdphi0[j] * (q[off + j] + rp->tau * qd[off + j]);
        }
        if (M == 0) tension = status == CRANE_OK ? inextensible_tension(m, k, xdd, lam, r) : NAN;
        out[STRETCH[r]] = stretch;
        out[TENSION[r]] = tension;
    }
}

/* kinetic energy from the basis velocities, potential from the basis positions (J) */
static double energy(const crane_model *m, const crane_state *s, const crane_kin *k,
                     double cargo_z)
{
    const int N = m->N, M = m->M, n = m->n, nb = m->nb;
    const double *q = s->y, *qd = s->y + n, vy = s->drv[1];
    double T = 0.5 * m->mu * (m->L * vy * vy), U = 0;
    for (int i = 0; i < N; i++) {
        T += m->mu * vy * qd[N + i] * m->ints[i]
             + 0.5 * m->mgir * (qd[i] * qd[i] + qd[N + i] * qd[N + i]);
        U += 0.5 * (m->Ka[i] * q[i] * q[i] + m->Kb[i] * q[N + i] * q[N + i]);
    }
    for (int r = 0; r < 2; r++) {
        const crane_rope *rp = &m->rope[r];
        for (int a = 0; a < nb; a++) {
            for (int b = 0; b < nb; b++) {
                const double wab = rp->W[a * MAXB + b];
                T += 0.5 * wab * (k->V[r][a][0] * k->V[r][b][0] + k->V[r][a][1] * k->V[r][b][1]
                                  + k->V[r][a][2] * k->V[r][b][2]);
            }
            U -= m->g * rp->wg[a] * k->P[r][a][2];
        }
        const int off = 2 * N + r * M;
        for (int j = 0; j < M; j++) {
            U += rp->F[j] * q[off + j];
            for (int i = 0; i < M; i++) U += 0.5 * q[off + j] * rp->K[j * MAXM + i] * q[off + i];
        }
    }
    for (int r = 0; r < 2; r++)
        for (int l = 0; l < 2; l++)
            T += 0.5 * m->C[2 * r + l] * (k->vp[r][0] * k->vp[l][0] + k->vp[r][1] * k->vp[l][1]
                                          + k->vp[r][2] * k->vp[l][2]);
    return T + U - m->mp * m->g * cargo_z;
}

/* cargo position, attitude and axial force; the constraint residual */
static void cargo_outputs(const crane_model *m, const crane_kin *k, double lam, int status,
                          double y0, double *out)
{
    double dp[3], len = 0;
    for (int i = 0; i < 3; i++) {
        dp[i] = k->p[1][i] - k->p[0][i];
        len += dp[i] * dp[i];
    }
    len = sqrt(len);
    out[CRANE_OUT_CARGO_X] = 0.5 * (k->p[0][0] + k->p[1][0]);
    out[CRANE_OUT_CARGO_Y] = y0 + 0.5 * (k->p[0][1] + k->p[1][1]);
    out[CRANE_OUT_CARGO_Z] = 0.5 * (k->p[0][2] + k->p[1][2]);
    out[CRANE_OUT_CARGO_PITCH] = crane_det_asin(fmax(-1, fmin(1, -dp[2] / len)));
    out[CRANE_OUT_CARGO_YAW] = crane_det_atan2(dp[1], dp[0]);
    out[CRANE_OUT_CARGO_AXIALFORCE] = status == CRANE_OK ? 2 * lam * m->d : NAN;
    out[CRANE_OUT_CONSTRAINTRESIDUAL] = len - m->d;
}

static void girder_outputs(const crane_model *m, const crane_state *s, const crane_kin *k,
                           double *out)
{
    const int N = m->N;
    double wm = 0, vm = 0;
    for (int i = 0; i < N; i++) { wm += s->y[i] * m->sin_mid[i]; vm += s->y[N + i] * m->sin_mid[i]; }
    out[CRANE_OUT_GIRDER_W1] = k->w[0];
    out[CRANE_OUT_GIRDER_W2] = k->w[1];
    out[CRANE_OUT_GIRDER_WMID] = wm;
    out[CRANE_OUT_GIRDER_V1] = k->v[0];
    out[CRANE_OUT_GIRDER_V2] = k->v[1];
    out[CRANE_OUT_GIRDER_VMID] = vm;
}

static void drive_and_swing_outputs(const crane_model *m, const crane_state *s, double y0,
                                    double *out)
{
    const int ix = 2 * m->N + 2 * m->M, n = m->n;
    out[CRANE_OUT_GIRDER_Y] = y0 + s->drv[0];
    out[CRANE_OUT_GIRDER_SPEED] = s->drv[1];
    out[CRANE_OUT_TROLLEY1_X] = s->drv[2];
    out[CRANE_OUT_TROLLEY1_SPEED] = s->drv[3];
    out[CRANE_OUT_TROLLEY2_X] = s->drv[4];
    out[CRANE_OUT_TROLLEY2_SPEED] = s->drv[5];
    out[CRANE_OUT_ROPE1_THETAX] = s->y[ix];
    out[CRANE_OUT_ROPE1_THETAY] = s->y[ix + 1];
    out[CRANE_OUT_ROPE2_THETAX] = s->y[ix + 2];
    out[CRANE_OUT_ROPE2_THETAY] = s->y[ix + 3];
    out[CRANE_OUT_ROPE1_THETAXRATE] = s->y[n + ix];
    out[CRANE_OUT_ROPE1_THETAYRATE] = s->y[n + ix + 1];
    out[CRANE_OUT_ROPE2_THETAXRATE] = s->y[n + ix + 2];
    out[CRANE_OUT_ROPE2_THETAYRATE] = s->y[n + ix + 3];
}

/* Every output at state s under the accelerations of its last step (they enter the
 * constraint force). Returns the status of the acceleration solve; the outputs that do
 * not need it are written in any case, those that do are NaN on failure. */
int crane_compute_outputs(const crane_model *m, const crane_state *s, double *out)
{
    const int n = m->n;
    const double *q = s->y, *qd = s->y + n, *acc = s->acc;
    const double pos[3] = {s->drv[0], s->drv[2], s->drv[4]};
    const double vel[3] = {s->drv[1], s->drv[3], s->drv[5]};
    const double y0 = m->par[CRANE_PAR_GIRDER_Y0];
    double qdd_buf[MAXN], lam;
    const double *qdd = qdd_buf;
    crane_kin k;
    int status = CRANE_OK;
    if (s->f_valid != 0 && crane_same_acc(acc, s->acc_end)) {
        lam = s->lam_end;
        qdd = s->f_end + n;
        crane_kinematics(m, pos, vel, acc, q, qd, &k);
    } else {
        status = crane_solve_accelerations(m, pos, vel, acc, q, qd, qdd_buf, &lam, &k);
    }
    drive_and_swing_outputs(m, s, y0, out);
    rope_outputs(m, s, &k, qdd, lam, status, out);
    cargo_outputs(m, &k, lam, status, y0, out);
    girder_outputs(m, s, &k, out);
    out[CRANE_OUT_ENERGY] = energy(m, s, &k, out[CRANE_OUT_CARGO_Z]);
    return status;
}
