/* From parameters to prepared equations: the checks of every parameter, and everything that
 * depends only on the parameters (mode-shape integrals, Gram matrices of the rope's basis,
 * modal stiffness and damping), computed once per parameter set.
 *
 * The girder's Ritz functions are the bare beam's eigenmodes sin(i pi x / L); the rope's are
 * phi_1(eta) = eta and phi_j(eta) = sin((j-1) pi eta), eta = s / l (docs/model.md).
 * The rope integrals are taken by Gauss-Legendre quadrature, exact to round-off for these
 * functions at 96 nodes.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "model.h"

#define GL_NODES 96
#define MAX_MODES 10

/* ---------------------------------------------------------------- checks */

/* "invalid parameter NAME = VALUE: must be ALLOWED" for parameter i */
static int bad_parameter(crane_message *msg, const double *par, int i, const char *fmt, ...)
{
    char value[48], allowed[400];
    const crane_variable *v = &CRANE_PARAMETERS[i];
    const double x = par[i];
    if (v->kind != CRANE_REAL && x == floor(x) && fabs(x) < 1e15)
        snprintf(value, sizeof value, "%.0f", x);
    else
        crane_format_real(value, sizeof value, x);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(allowed, sizeof allowed, fmt, ap);
    va_end(ap);
    return crane_fail(msg, CRANE_BAD_PARAMETER, i, "invalid parameter %s = %s: must be %s",
                      v->name, value, allowed);
}

/* the declared range of parameter i (crane/variables.py), e.g. "in [0.1, 1000] m" */
static int check_declared(const double *par, int i, crane_message *msg)
{
    const crane_variable *v = &CRANE_PARAMETERS[i];
    const double x = par[i];
    const char *unit = strcmp(v->unit, "1") == 0 ? "" : v->unit;
    const char *sep = *unit ? " " : "";
    if (!isfinite(x)) return bad_parameter(msg, par, i, "finite");
    if (v->kind == CRANE_BOOLEAN) {
        if (x != 0 && x != 1) return bad_parameter(msg, par, i, "0 (false) or 1 (true)");
        return CRANE_OK;
    }
    if (v->kind == CRANE_INTEGER && (x != floor(x) || x < v->min || x > v->max))
        return bad_parameter(msg, par, i, "an integer in [%g, %g]", v->min, v->max);
    if (x >= v->min && x <= v->max) return CRANE_OK;
    if (isinf(v->max)) return bad_parameter(msg, par, i, ">= %g%s%s", v->min, sep, unit);
    if (isinf(v->min)) return bad_parameter(msg, par, i, "<= %g%s%s", v->max, sep, unit);
    return bad_parameter(msg, par, i, "in [%g, %g]%s%s", v->min, v->max, sep, unit);
}

/* the conditions between parameters: trolleys on the girder, a cargo that can hang */
static int check_geometry(const double *par, crane_message *msg)
{
    static const int X0[2] = {CRANE_PAR_TROLLEY1_X0, CRANE_PAR_TROLLEY2_X0};
    const double L = par[CRANE_PAR_GIRDER_L];
    char span[48];
    crane_format_real(span, sizeof span, L);
    for (int k = 0; k < 2; k++)
        if (!(par[X0[k]] >= 0 && par[X0[k]] <= L))
            return bad_parameter(msg, par, X0[k], "within the girder, in [0, girder.L = %s] m", span);
    const double spacing = fabs(par[CRANE_PAR_TROLLEY2_X0] - par[CRANE_PAR_TROLLEY1_X0]);
    const double reach = par[CRANE_PAR_ROPE1_L] + par[CRANE_PAR_ROPE2_L];
    const double d = par[CRANE_PAR_CARGO_D];
    if (!(spacing - reach < d && d < spacing + reach))
        return bad_parameter(msg, par, CRANE_PAR_CARGO_D,
                             "between |x2 - x1| - (l1 + l2) = %g m and |x2 - x1| + (l1 + l2) = "
                             "%g m, or the cargo cannot hang from both ropes",
                             spacing - reach, spacing + reach);
    return CRANE_OK;
}

int crane_check_parameters(const double *par, crane_message *msg)
{
    crane_clear_message(msg);
    for (int i = 0; i < CRANE_NPAR; i++) {
        const int status = check_declared(par, i, msg);
        if (status) return status;
    }
    const int status = check_geometry(par, msg);
    return status ? status : crane_check_range_parameters(par, msg);
}

/* ---------------------------------------------------------------- quadrature */

/* Gauss-Legendre nodes and weights on [-1, 1] (Newton on the Legendre polynomial) */
static void gauss_legendre(int n, double *x, double *w)
{
    for (int i = 0; i < n; i++) {
        double z = crane_det_cos(CRANE_PI * (i + 0.75) / (n + 0.5)), dp = 1;
        for (int it = 0; it < 100; it++) {
            double p0 = 1, p1 = z;
            for (int k = 2; k <= n; k++) {
                const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
                p0 = p1; p1 = p2;
            }
            dp = n * (z * p1 - p0) / (z * z - 1);
            const double dz = p1 / dp;
            z -= dz;
            if (fabs(dz) < 1e-16) break;
        }
        x[n - 1 - i] = z;                       /* ascending */
        w[n - 1 - i] = 2 / ((1 - z * z) * dp * dp);
    }
}

/* phi_j(eta) and d phi_j / d eta, j = 1..M */
static void rope_shapes(double eta, int M, double *phi, double *dphi)
{
    if (M) { phi[0] = eta; dphi[0] = 1; }
    for (int j = 1; j < M; j++) {
        double s, c;
        crane_det_sincos(j * CRANE_PI * eta, &s, &c);
        phi[j] = s;
        dphi[j] = j * CRANE_PI * c;
    }
}

/* The integrator's default tolerances: relative 1e-7, absolute 1e-9 (m, rad, m/s, rad/s:
 * 1e-9 is 1e-7 of 1 cm or 10 mrad, the scale below which the motions do not matter). */
#define DEFAULT_RTOL 1e-7
#define ATOL_PER_RTOL 1e-2

/* ---------------------------------------------------------------- preparation */

static void prepare_rope(const double *par, int r, const double *gx, const double *gw,
                         crane_rope *rp)
{
    static const int LEN[2] = {CRANE_PAR_ROPE1_L, CRANE_PAR_ROPE2_L};
    static const int EAS[2] = {CRANE_PAR_ROPE1_EA, CRANE_PAR_ROPE2_EA};
    static const int MT[2] = {CRANE_PAR_TROLLEY1_M, CRANE_PAR_TROLLEY2_M};
    const double l = par[LEN[r]], EA = par[EAS[r]], mu_r = par[CRANE_PAR_ROPE_MU];
    const double mp = par[CRANE_PAR_CARGO_M], g = par[CRANE_PAR_G];
    const int M = (int)par[CRANE_PAR_ROPE_MODES], nb = M + 2;
    const double F_static = mp * g / 2;
    double phi[MAXM], dphi[MAXM], basis[MAXB];
    memset(rp, 0, sizeof *rp);
    for (int q = 0; q < GL_NODES; q++) {
        const double s = (gx[q] + 1) * l / 2, w = gw[q] * l / 2;
        rope_shapes(s / l, M, phi, dphi);
        basis[0] = 1;
        for (int j = 0; j < M; j++) basis[1 + j] = phi[j];
        basis[M + 1] = s;
        for (int a = 0; a < nb; a++) {
            rp->wg[a] += mu_r * w * basis[a];
            for (int b = 0; b < nb; b++) rp->W[a * MAXB + b] += mu_r * w * basis[a] * basis[b];
        }
        const double tension = F_static + mu_r * g * (l - s);     /* static tension P(s) */
        for (int i = 0; i < M; i++) {
            rp->F[i] += w * tension * dphi[i] / l;
            for (int j = 0; j < M; j++) rp->K[i * MAXM + j] += EA * w * dphi[i] * dphi[j] / (l * l);
        }
    }
    rp->W[0] += par[MT[r]];
    rp->wg[0] += par[MT[r]];
    rope_shapes(1.0, M, phi, dphi);
    rp->fend[0] = 1;
    for (int j = 0; j < M; j++) rp->fend[1 + j] = phi[j];
    rp->fend[M + 1] = l;
    rope_shapes(0.0, M, phi, dphi);
    for (int j = 0; j < M; j++) rp->EAdphi0[j] = EA * dphi[j] / l;
    const double bounce = sqrt(EA / (l * (mp / 2 + mu_r * l / 3)));
    rp->tau = 2 * par[CRANE_PAR_ROPE_ZETA] / bounce;
    rp->P0 = F_static + mu_r * g * l;
    rp->l = l;
    rp->mu_r = mu_r;
}

/* The cargo's share of lug r (C_rr, half its weight) on rope r's Gram and mass integrals */
static void add_cargo_share(crane_rope *rp, double c_rr, double mp, int nb)
{
    for (int a = 0; a < nb; a++) {
        rp->wgc[a] = rp->wg[a] + 0.5 * mp * rp->fend[a];
        for (int b = 0; b < nb; b++)
            rp->Wc[a * MAXB + b] = rp->W[a * MAXB + b] + c_rr * rp->fend[a] * rp->fend[b];
    }
}

static void prepare_girder(const double *par, crane_model *m)
{
    const double L = par[CRANE_PAR_GIRDER_L], mu = par[CRANE_PAR_GIRDER_MU];
    const double EIw = par[CRANE_PAR_GIRDER_EIW], EIv = par[CRANE_PAR_GIRDER_EIV];
    const double zeta = par[CRANE_PAR_GIRDER_ZETA];
    m->mgir = mu * L / 2;
    m->mu = mu;
    for (int i = 0; i < m->N; i++) {
        const double kw = (i + 1) * CRANE_PI / L;
        m->Ka[i] = EIw * kw * kw * kw * kw * L / 2;
        m->Kb[i] = EIv * kw * kw * kw * kw * L / 2;
        m->Da[i] = 2 * zeta * kw * kw * sqrt(EIw / mu) * m->mgir;
        m->Db[i] = 2 * zeta * kw * kw * sqrt(EIv / mu) * m->mgir;
        m->ints[i] = L * (1 - crane_det_cos((i + 1) * CRANE_PI)) / ((i + 1) * CRANE_PI);
        m->sin_mid[i] = crane_det_sin((i + 1) * CRANE_PI / 2);
    }
}

int crane_prepare(crane_model *m, const double *par, crane_message *msg)
{
    const int status = crane_check_parameters(par, msg);
    if (status) return status;
    double gx[GL_NODES], gw[GL_NODES];
    gauss_legendre(GL_NODES, gx, gw);
    crane_model w;
    memset(&w, 0, sizeof w);
    memcpy(w.par, par, sizeof w.par);
    const crane_dims d = crane_dims_of((int)par[CRANE_PAR_GIRDER_MODES],
                                       (int)par[CRANE_PAR_ROPE_MODES]);
    w.N = d.N; w.M = d.M; w.n = d.n; w.nb = d.nb;
    w.L = par[CRANE_PAR_GIRDER_L];
    w.g = par[CRANE_PAR_G];
    w.mp = par[CRANE_PAR_CARGO_M];
    w.d = par[CRANE_PAR_CARGO_D];
    const double a = w.mp / 4, b = par[CRANE_PAR_CARGO_J] / (w.d * w.d);
    w.C[0] = a + b; w.C[1] = a - b; w.C[2] = a - b; w.C[3] = a + b;
    prepare_girder(par, &w);
    for (int r = 0; r < 2; r++) {
        prepare_rope(par, r, gx, gw, &w.rope[r]);
        add_cargo_share(&w.rope[r], w.C[3 * r], w.mp, w.nb);
    }
    w.rtol = DEFAULT_RTOL;
    w.atol = DEFAULT_RTOL * ATOL_PER_RTOL;
    w.h_max = 0.05;
    w.max_steps = par[CRANE_PAR_SOLVER_MAXSTEPS];
    w.theta_max = 1.5;
    crane_choose_method(&w);
    if (w.n_damped < 0)
        return crane_fail(msg, CRANE_BAD_PARAMETER, CRANE_PAR_MODES_DAMPABOVE,
                          "invalid parameter modes.dampAbove = %g Hz: the crane's modes, which it "
                          "damps, could not be computed at its undeformed state; set it to 0",
                          par[CRANE_PAR_MODES_DAMPABOVE]);
    *m = w;
    return CRANE_OK;
}

int crane_set_tolerances(crane_model *m, double rtol, double atol, double h_max)
{
    if (!(rtol > 0 && atol > 0 && h_max > 0)) return CRANE_BAD_PARAMETER;
    m->rtol = rtol;
    m->atol = atol;
    m->h_max = h_max;
    return CRANE_OK;
}

int crane_set_relative_tolerance(crane_model *m, double tolerance, crane_message *msg)
{
    char given[32], lo[32], hi[32], used[32];
    crane_format_real(given, sizeof given, tolerance);
    if (!(tolerance > 0 && isfinite(tolerance)))
        return crane_fail(msg, CRANE_BAD_PARAMETER, -1, "tolerance %s is not a positive number: "
                          "give a relative tolerance in [%g, %g], or none for the default %g",
                          given, CRANE_RTOL_MIN, CRANE_RTOL_MAX, DEFAULT_RTOL);
    const double rtol = fmin(fmax(tolerance, CRANE_RTOL_MIN), CRANE_RTOL_MAX);
    if (m) {   /* NULL: only the check and the message */
        m->rtol = rtol;
        m->atol = rtol * ATOL_PER_RTOL;
    }
    msg->status = CRANE_OK;
    msg->warning = rtol != tolerance;
    msg->parameter = -1;
    crane_format_real(lo, sizeof lo, CRANE_RTOL_MIN);
    crane_format_real(hi, sizeof hi, CRANE_RTOL_MAX);
    crane_format_real(used, sizeof used, rtol);
    if (msg->warning)
        snprintf(msg->text, sizeof msg->text, "tolerance %s is outside [%s, %s], the range of "
                 "relative tolerances the integrator is used with: integrating with %s", given,
                 lo, hi, used);
    else
        snprintf(msg->text, sizeof msg->text, "integrating with relative tolerance %s, absolute "
                 "%g", used, rtol * ATOL_PER_RTOL);
    return CRANE_OK;
}
