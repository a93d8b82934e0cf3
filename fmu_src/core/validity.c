/* The model's range of validity (docs/model.md, "Range of validity"): small girder deflections
 * (Euler-Bernoulli beam theory in its linear form, the sine modes of the straight beam),
 * small rope strains (linear elasticity about the loaded static length; a rope that cannot
 * push), and swing angles away from the singular direction of the angle parametrization
 * (theta_y = +-pi/2). Checked on the parameters (hard limits: the run is refused), at
 * initialization and after every step (warnings, once each; hard limits: the step fails). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

#define SAG_WARN 0.05       /* girder deflection / span: the slope reaches ~0.16 rad */
#define SAG_LIMIT 0.10      /* ~0.3 rad: linear beam theory is off by ~10 % */
#define STRAIN_WARN 0.05    /* rope strain: beyond a steel rope's elastic range */
#define STRAIN_LIMIT 0.25   /* the loaded length itself is no longer a small change */
#define SWING_WARN 1.2      /* rad; the hard limit is the core's theta_max (1.5 rad) */
#define DOP853_EVALUATIONS_PER_STEP 12.5   /* 12 stages and the rejected steps (measured) */
#define SLOW_EVALUATIONS 2e4   /* per simulated second: 50x real time at ~1 us each (README) */

enum { W_SAG = 1, W_STRAIN = 2, W_SLACK = 8, W_SWING = 32 };   /* bits, per rope << r */

/* deflection at x of a simply supported beam (span L, EI) under a point load P at a */
static double beam(double L, double EI, double a, double P, double x)
{
    double b = L - a;
    if (x > a) { const double t = a; a = b; b = t; x = L - x; }   /* mirror */
    return P * b * x * (L * L - b * b - x * x) / (6 * L * EI);
}

/* the girder's largest static deflection (m) under the two trolleys' loads */
static double static_sag(const double *par)
{
    const double L = par[CRANE_PAR_GIRDER_L], EI = par[CRANE_PAR_GIRDER_EIW], g = par[CRANE_PAR_G];
    const double x[2] = {par[CRANE_PAR_TROLLEY1_X0], par[CRANE_PAR_TROLLEY2_X0]};
    const double mt[2] = {par[CRANE_PAR_TROLLEY1_M], par[CRANE_PAR_TROLLEY2_M]};
    const double l[2] = {par[CRANE_PAR_ROPE1_L], par[CRANE_PAR_ROPE2_L]};
    double P[2], worst = 0;
    for (int k = 0; k < 2; k++)
        P[k] = (mt[k] + par[CRANE_PAR_CARGO_M] / 2 + par[CRANE_PAR_ROPE_MU] * l[k]) * g;
    const double at[3] = {x[0], x[1], L / 2};
    for (int i = 0; i < 3; i++)
        worst = fmax(worst, beam(L, EI, x[0], P[0], at[i]) + beam(L, EI, x[1], P[1], at[i]));
    return worst;
}

/* the static strain P(0) / EA of rope r at its trolley */
static double static_strain(const double *par, int r)
{
    const double l = par[r ? CRANE_PAR_ROPE2_L : CRANE_PAR_ROPE1_L];
    const double EA = par[r ? CRANE_PAR_ROPE2_EA : CRANE_PAR_ROPE1_EA];
    return (par[CRANE_PAR_CARGO_M] * par[CRANE_PAR_G] / 2 + par[CRANE_PAR_ROPE_MU] * par[CRANE_PAR_G] * l) / EA;
}

int crane_check_range_parameters(const double *par, crane_message *msg)
{
    const double L = par[CRANE_PAR_GIRDER_L];
    if (par[CRANE_PAR_GIRDER_MODES] >= 1) {
        const double sag = static_sag(par);
        if (!(sag <= SAG_LIMIT * L))
            return crane_fail(msg, CRANE_BAD_PARAMETER, CRANE_PAR_GIRDER_EIW,
                              "invalid parameter girder.EIw = %g: the girder's static deflection "
                              "under the trolleys' loads would be %.3g m, %.3g %% of the span "
                              "girder.L = %g m, beyond the model's limit of %g %% (small-deflection "
                              "beam theory); raise girder.EIw or lower cargo.m and the trolley "
                              "masses", par[CRANE_PAR_GIRDER_EIW], sag, 100 * sag / L, L,
                              100 * SAG_LIMIT);
    }
    if (par[CRANE_PAR_ROPE_MODES] >= 1)
        for (int r = 0; r < 2; r++) {
            const double strain = static_strain(par, r);
            if (!(strain <= STRAIN_LIMIT))
                return crane_fail(msg, CRANE_BAD_PARAMETER, r ? CRANE_PAR_ROPE2_EA : CRANE_PAR_ROPE1_EA,
                                  "invalid parameter rope%d.EA = %g: the rope's static strain under "
                                  "the cargo would be %.3g %%, beyond the model's limit of %g %% "
                                  "(linear elasticity about the loaded length); raise rope%d.EA or "
                                  "lower cargo.m", r + 1, par[r ? CRANE_PAR_ROPE2_EA : CRANE_PAR_ROPE1_EA],
                                  100 * strain, 100 * STRAIN_LIMIT, r + 1);
        }
    return CRANE_OK;
}

/* append a warning to msg (several may be found at once) */
static void warn(crane_message *msg, const char *text)
{
    if (!msg) return;
    const size_t used = strlen(msg->text);
    snprintf(msg->text + used, sizeof msg->text - used, "%s%s", used ? "; " : "", text);
    msg->warning = 1;
}

/* A cargo with (almost) no moment of inertia: its tilt, the two ropes stretching against
 * each other, then has only the ropes' own mass to move, and its frequency, EA / l over a
 * rope's mass, is far above every other mode (87,000 rad/s for a fuzzed crane with
 * cargo.J = 0 and a light rope, against 572 rad/s with the inertia of a uniform bar).
 * Both integrators must resolve it once it is excited (the explicit method by its
 * stability limit, the stiff one by its accuracy): the run slows by that ratio without any
 * step failing. The model stays valid (a point mass on a massless bar is a limit of it),
 * so this is a warning, given when J / d^2 is below the ropes' mass, with the cost and the
 * fix: it names cargo.J and the frequency a uniform bar's J = m d^2 / 12 would give. */
static void tilt_inertia_warning(const crane_model *m, crane_message *msg)
{
    const double *par = m->par;
    const double J = par[CRANE_PAR_CARGO_J], d = par[CRANE_PAR_CARGO_D], mp = par[CRANE_PAR_CARGO_M];
    const double ropes = par[CRANE_PAR_ROPE_MU] * (par[CRANE_PAR_ROPE1_L] + par[CRANE_PAR_ROPE2_L]);
    if (m->M < 1 || !(J / (d * d) < ropes)) return;
    double bar[CRANE_NPAR], omega_bar = NAN;
    memcpy(bar, par, sizeof bar);
    bar[CRANE_PAR_CARGO_J] = mp * d * d / 12;
    crane_model *scratch = malloc(crane_model_size());
    crane_message ignored;
    if (scratch && crane_prepare(scratch, bar, &ignored) == CRANE_OK) omega_bar = scratch->omega_max;
    free(scratch);
    const double steps = crane_explicit_steps_per_second(m);
    /* only where the tilt is the stiffest mode and costs: a lighter J on a crane whose
     * stiffest mode stays slow (the lab crane at J = 0: 371 rad/s) warrants no word */
    if (!(omega_bar < m->omega_max / 2 && steps * DOP853_EVALUATIONS_PER_STEP > SLOW_EVALUATIONS))
        return;
    char text[800];
    snprintf(text, sizeof text, "warning: cargo.J = %g kg.m2 gives the cargo's tilt less inertia "
             "(cargo.J / cargo.d^2 = %.3g kg) than the ropes' own mass (%.3g kg): the crane's "
             "stiffest mode is at %.3g rad/s, so the integrators need about %.3g steps and %.3g "
             "model evaluations per simulated second (the explicit method's stability limit; "
             "beyond %g the run is slower than 50x real time at 1 us per evaluation); with cargo.J = cargo.m cargo.d^2 / 12 "
             "= %.3g kg.m2 (a uniform bar) the stiffest mode would be at %.3g rad/s: give "
             "cargo.J the cargo's moment of inertia", J, J / (d * d), ropes, m->omega_max, steps,
             steps * DOP853_EVALUATIONS_PER_STEP, SLOW_EVALUATIONS, mp * d * d / 12, omega_bar);
    warn(msg, text);
}

int crane_check_range_initial(const crane_model *m, crane_state *s, crane_message *msg)
{
    const double *par = m->par;
    char text[400];
    int warned = 0;
    if (m->N >= 1) {
        const double sag = static_sag(par), L = m->L;
        if (sag > SAG_WARN * L) {
            snprintf(text, sizeof text, "warning: the girder's static deflection, %.3g m, is "
                     "%.3g %% of the span (beyond %g %% small-deflection beam theory loses "
                     "accuracy; the run is refused beyond %g %%): consider a larger girder.EIw",
                     sag, 100 * sag / L, 100 * SAG_WARN, 100 * SAG_LIMIT);
            warn(msg, text);
            warned |= W_SAG;
        }
    }
    for (int r = 0; r < 2; r++) {
        const double strain = static_strain(par, r);
        if (m->M >= 1 && strain > STRAIN_WARN) {
            snprintf(text, sizeof text, "warning: rope %d's static strain is %.3g %% (beyond %g %% "
                     "the linear rope model loses accuracy; the run is refused beyond %g %%): "
                     "consider a larger rope%d.EA", r + 1, 100 * strain, 100 * STRAIN_WARN,
                     100 * STRAIN_LIMIT, r + 1);
            warn(msg, text);
            warned |= W_STRAIN << r;
        }
        const int ix = 2 * m->N + 2 * m->M + 2 * r;
        const double th = fmax(fabs(s->y[ix]), fabs(s->y[ix + 1]));
        if (th > SWING_WARN) {
            snprintf(text, sizeof text, "warning: rope %d starts at a swing angle of %.3g rad "
                     "(beyond %g rad the angle parametrization nears its singularity at "
                     "pi/2; the run stops at %g rad): init.thetaX%d, init.thetaY%d",
                     r + 1, th, SWING_WARN, m->theta_max, r + 1, r + 1);
            warn(msg, text);
            warned |= W_SWING << r;
        }
    }
    tilt_inertia_warning(m, msg);
    s->warned = warned;
    return CRANE_OK;
}

int crane_check_range_step(const crane_model *m, crane_state *s, const double *out,
                           crane_message *msg)
{
    static const int TENSION[2] = {CRANE_OUT_ROPE1_TENSION, CRANE_OUT_ROPE2_TENSION};
    static const int ANGLE[2][2] = {{CRANE_OUT_ROPE1_THETAX, CRANE_OUT_ROPE1_THETAY},
                                    {CRANE_OUT_ROPE2_THETAX, CRANE_OUT_ROPE2_THETAY}};
    int warned = (int)s->warned;
    char text[400];
    if (m->N >= 1) {
        static const int DEFLECTION[6] = {CRANE_OUT_GIRDER_W1, CRANE_OUT_GIRDER_W2,
                                          CRANE_OUT_GIRDER_WMID, CRANE_OUT_GIRDER_V1,
                                          CRANE_OUT_GIRDER_V2, CRANE_OUT_GIRDER_VMID};
        double worst = 0;
        for (int i = 0; i < 6; i++) worst = fmax(worst, fabs(out[DEFLECTION[i]]));
        if (worst > SAG_LIMIT * m->L)
            return crane_fail(msg, CRANE_OUT_OF_RANGE, -1, "at t = %.6g s the girder deflects "
                              "%.3g m, %.3g %% of the span, beyond the model's limit of %g %% "
                              "(small-deflection beam theory): stiffen the girder (girder.EIw, "
                              "girder.EIv), damp it (girder.zeta) or drive it more gently",
                              s->t, worst, 100 * worst / m->L, 100 * SAG_LIMIT);
        if (worst > SAG_WARN * m->L && !(warned & W_SAG)) {
            snprintf(text, sizeof text, "warning: at t = %.6g s the girder deflects %.3g m, "
                     "%.3g %% of the span (beyond %g %% small-deflection beam theory loses "
                     "accuracy; the run stops at %g %%)", s->t, worst, 100 * worst / m->L,
                     100 * SAG_WARN, 100 * SAG_LIMIT);
            warn(msg, text);
            warned |= W_SAG;
        }
    }
    for (int r = 0; r < 2; r++) {
        if (m->M >= 1) {
            const double EA = m->par[r ? CRANE_PAR_ROPE2_EA : CRANE_PAR_ROPE1_EA];
            const double T = out[TENSION[r]], strain = T / EA;
            if (strain > STRAIN_LIMIT)
                return crane_fail(msg, CRANE_OUT_OF_RANGE, -1, "at t = %.6g s rope %d stretches "
                                  "by %.3g %%, beyond the model's limit of %g %% (linear "
                                  "elasticity about the loaded length): raise rope%d.EA or drive "
                                  "more gently", s->t, r + 1, 100 * strain, 100 * STRAIN_LIMIT, r + 1);
            if (strain > STRAIN_WARN && !(warned & (W_STRAIN << r))) {
                snprintf(text, sizeof text, "warning: at t = %.6g s rope %d stretches by %.3g %% "
                         "(beyond %g %% the linear rope model loses accuracy; the run stops at "
                         "%g %%)", s->t, r + 1, 100 * strain, 100 * STRAIN_WARN, 100 * STRAIN_LIMIT);
                warn(msg, text);
                warned |= W_STRAIN << r;
            }
        }
        if (out[TENSION[r]] < 0 && !(warned & (W_SLACK << r))) {
            snprintf(text, sizeof text, "warning: at t = %.6g s rope %d's tension is %.3g N: the "
                     "rope would go slack, but the model's rope carries compression", s->t, r + 1,
                     out[TENSION[r]]);
            warn(msg, text);
            warned |= W_SLACK << r;
        }
        const double th = fmax(fabs(out[ANGLE[r][0]]), fabs(out[ANGLE[r][1]]));
        if (th > SWING_WARN && !(warned & (W_SWING << r))) {
            snprintf(text, sizeof text, "warning: at t = %.6g s rope %d swings to %.3g rad (beyond "
                     "%g rad the angle parametrization nears its singularity at pi/2; the run "
                     "stops at %g rad)", s->t, r + 1, th, SWING_WARN, m->theta_max);
            warn(msg, text);
            warned |= W_SWING << r;
        }
    }
    s->warned = warned;
    return CRANE_OK;
}
