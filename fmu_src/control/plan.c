/* The planned moves (control.h): the ZVD shaper, the rest-to-rest move with a gentle final
 * phase, the shaped move. The same construction as before in Python (the README's
 * "Anti-sway control"): each sample's acceleration is the mean over the sample of a
 * continuous profile; the peak speed (a short move) or the cruise's length is found by
 * Brent's method so that the move, under a zero-order hold, ends exactly at the distance. */
#include <float.h>
#include <math.h>
#include <stdlib.h>

#include "control.h"
#include "detmath.h"   /* the core's exp: the same bits under every C library */

#define PI 3.141592653589793

void ctl_zvd_shaper(double omega, double zeta, double h, double *amp, int *delay)
{
    const double s = sqrt(1 - zeta * zeta);
    const double K = crane_det_exp(-zeta * PI / s), norm = (1 + K) * (1 + K);
    amp[0] = 1.0 / norm;
    amp[1] = 2 * K / norm;
    amp[2] = K * K / norm;
    const double half = PI / (omega * s);
    delay[0] = 0;
    delay[1] = (int)nearbyint(half / h);       /* round half to even, as Python's round */
    delay[2] = (int)nearbyint(2 * half / h);
}

typedef struct {
    double a_max, a_f, t_final, h;
    double peak;      /* the peak speed while the cruise is solved for */
    double *a;        /* the samples of the last evaluation */
    int cap, count;   /* count -1: more than cap samples */
} profile;

/* the samples of the profile of this peak speed and cruise into p->a; the distance */
static double samples(profile *p, double peak, double cruise)
{
    const double v_f = fmin(peak, p->a_f * p->t_final);
    double t[5], v[5] = {0.0, peak, peak, v_f, 0.0};
    t[0] = 0.0;
    t[1] = t[0] + peak / p->a_max;
    t[2] = t[1] + cruise;
    t[3] = t[2] + (peak - v_f) / p->a_max;
    t[4] = t[3] + (p->a_f > 0 ? v_f / p->a_f : 0.0);
    const double steps = ceil(t[4] / p->h - 1e-9);
    if (!(steps < p->cap)) {
        p->count = -1;
        return NAN;
    }
    const int n = (int)steps;
    double prev = 0.0, speed = 0.0, sum_v = 0.0, sum_a = 0.0;
    int seg = 0;
    for (int i = 1; i <= n; i++) {
        const double x = fmin(i * p->h, t[4]);
        double y;                             /* numpy.interp on the breakpoints t */
        if (x >= t[4]) y = v[4];
        else {
            while (seg < 3 && x >= t[seg + 1]) seg++;
            y = (v[seg + 1] - v[seg]) / (t[seg + 1] - t[seg]) * (x - t[seg]) + v[seg];
        }
        double a = (y - prev) / p->h;
        a = fmin(fmax(a, -p->a_max), p->a_max);   /* clipped: round-off never exceeds a_max */
        prev = y;
        p->a[i - 1] = a;
        speed += a;
        sum_v += p->h * speed;
        sum_a += a;
    }
    p->count = n;
    return p->h * sum_v - 0.5 * p->h * p->h * sum_a;
}

typedef double distance_fn(profile *p, double x);
static double of_peak(profile *p, double x) { return samples(p, x, 0.0); }
static double of_cruise(profile *p, double x) { return samples(p, p->peak, x); }

/* Brent's method for f(x) = D on [xa, xb] (scipy.optimize.brentq's algorithm) */
static double brent(profile *p, distance_fn *f, double D, double xa, double xb)
{
    const double xtol = 1e-15, rtol = 4 * DBL_EPSILON;
    double xpre = xa, xcur = xb, xblk = 0.0, fblk = 0.0, spre = 0.0, scur = 0.0;
    double fpre = f(p, xpre) - D, fcur = f(p, xcur) - D;
    if (fpre == 0) return xpre;
    if (fcur == 0) return xcur;
    for (int i = 0; i < 200; i++) {
        if (fpre != 0 && fcur != 0 && (signbit(fpre) != signbit(fcur))) {
            xblk = xpre;
            fblk = fpre;
            spre = scur = xcur - xpre;
        }
        if (fabs(fblk) < fabs(fcur)) {
            xpre = xcur; xcur = xblk; xblk = xpre;
            fpre = fcur; fcur = fblk; fblk = fpre;
        }
        const double delta = (xtol + rtol * fabs(xcur)) / 2;
        const double sbis = (xblk - xcur) / 2;
        if (fcur == 0 || fabs(sbis) < delta) return xcur;
        if (fabs(spre) > delta && fabs(fcur) < fabs(fpre)) {
            double stry;
            if (xpre == xblk) stry = -fcur * (xcur - xpre) / (fcur - fpre);
            else {
                const double dpre = (fpre - fcur) / (xpre - xcur);
                const double dblk = (fblk - fcur) / (xblk - xcur);
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre));
            }
            if (2 * fabs(stry) < fmin(fabs(spre), 3 * fabs(sbis) - delta)) {
                spre = scur;
                scur = stry;
            } else {
                spre = sbis;
                scur = sbis;
            }
        } else {
            spre = sbis;
            scur = sbis;
        }
        xpre = xcur;
        fpre = fcur;
        xcur += fabs(scur) > delta ? scur : (sbis > 0 ? delta : -delta);
        fcur = f(p, xcur) - D;
        if (p->count < 0) return NAN;
    }
    return xcur;
}

int ctl_move_steps(double distance, double a_max, double v_max, double h, double a_final,
                   double t_final, double *a, int cap)
{
    const double D = fabs(distance);
    if (D == 0) return 0;
    profile p = {a_max, a_final > 0 ? fmin(a_final, a_max) : a_max, a_final > 0 ? t_final : 0.0,
                 h, v_max, a, cap, 0};
    double peak, cruise;
    if (samples(&p, v_max, 0.0) >= D) {      /* a short move: no cruise, a lower peak speed */
        if (p.count < 0) return -1;
        peak = brent(&p, of_peak, D, 0.0, v_max);
        cruise = 0.0;
    } else {
        if (p.count < 0) return -1;
        peak = v_max;
        cruise = brent(&p, of_cruise, D, 0.0, D / v_max + 1.0);
    }
    if (p.count < 0 || !isfinite(peak) || !isfinite(cruise)) return -1;
    samples(&p, peak, cruise);
    if (p.count < 0) return -1;
    if (distance < 0)
        for (int i = 0; i < p.count; i++) a[i] = -a[i];
    return p.count;
}

int ctl_shaped_move(double distance, double a_max, double v_max, double h, const double *amp,
                    const int *delay, double band, double *a, int cap)
{
    const double t_final = (delay[2] - delay[1]) * h;
    const double x = 2 * band / (t_final * t_final);
    double *base = malloc(sizeof(double) * (size_t)cap);
    if (!base) return -1;
    const int n = ctl_move_steps(distance, a_max, v_max, h, x / amp[2], t_final, base, cap);
    if (n < 0 || (n > 0 && n + delay[2] > cap)) {
        free(base);
        return -1;
    }
    const int total = n ? n + delay[2] : 0;
    for (int i = 0; i < total; i++) a[i] = 0.0;
    for (int j = 0; j < 3; j++)
        for (int i = 0; i < n; i++) a[delay[j] + i] += amp[j] * base[i];
    free(base);
    return total;
}
