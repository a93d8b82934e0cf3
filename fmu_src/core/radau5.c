/* RADAU5 (see radau5.h). The algorithm follows Hairer's radau5.f: the stage equations in
 * the variables W = T^-1 Z, where T diagonalizes the Radau IIA matrix into one real
 * eigenvalue and a complex pair, so a Newton iteration solves one real and one complex
 * n x n system (n/2 x n/2 for second-order structure). The tableau constants are those of
 * scipy's Radau (scipy/integrate/_ivp/radau.py), which uses the same transformation. */
#include <float.h>
#include <math.h>
#include <string.h>

#include "detmath.h"
#include "linalg.h"
#include "radau5.h"

/* x^y by crane_det_pow where it is defined (x > 0, finite), else the C library's (exact
 * there: 0 or infinity) */
static double det_pow(double x, double y)
{
    return x > 0 && isfinite(x) ? crane_det_pow(x, y) : pow(x, y);
}

#define NIT 7          /* most Newton iterations per step */
#define SAFE 0.9
#define FAC_SHRINK 5.0 /* step ratio bounds per step: h_new / h in [1/5, 8] */
#define FAC_GROW 0.125
/* A step up to this factor longer than proposed lands on t_end rather than leaving a short
 * remainder (not right after a rejection): the error test still decides. Measured on the
 * industrial cranes of benchmarks/bench_instructions.py at 10-ms intervals: 3.5-5.5 % fewer
 * instructions than with 1.01, as fewer steps and factorizations outweigh the Newton
 * iterations they add. */
#define STRETCH 1.2
#define UROUND DBL_EPSILON

static const double RC[3] = {0.15505102572168222, 0.6449489742783178, 1.0};
static const double RE[3] = {-10.048809399827414, 1.382142733160748, -0.3333333333333333};
static const double MU_REAL = 3.637834252744496;
static const double MU_CRE = 2.6810828736277523, MU_CIM = -3.050430199247411;
static const double RT[3][3] = {{0.09443876248897524, -0.1412552950209542, 0.03002919410514742},
                                {0.2502131229653333, 0.20412935229379994, -0.3829421127572619},
                                {1.0, 1.0, 0.0}};
static const double RTI[3][3] = {{4.178718591551904, 0.32768282076106237, 0.5233764454994495},
                                 {-4.178718591551904, -0.32768282076106237, 0.47662355450055044},
                                 {0.5028726349457868, -2.571926949855605, 0.5960392048282249}};
static const double RP[3][3] = {{10.048809399827414, -25.62959144707664, 15.580782047249224},
                                {-1.382142733160748, 10.296258113743303, -8.914115380582556},
                                {0.3333333333333333, -2.6666666666666665, 3.3333333333333335}};

/* largest reduced dimension: (n - m1) n <= RADAU5_JMAX allows n/2 <= NMAX/2, or n <= NMAX/sqrt 2 */
#define NR_MAX ((RADAU5_NMAX * 71) / 100 + 1)

/* The iteration matrices of one step size: real fac1 I - J and complex (a + ib) I - J, in
 * LU form, reduced to the last n - m1 rows for second-order structure. */
typedef struct {
    int nr;
    double h;                        /* the step they belong to; 0: none */
    double fac1, are, aim;           /* MU_REAL / h, MU_COMPLEX / h */
    double Er[NR_MAX * NR_MAX], Ecr[NR_MAX * NR_MAX], Eci[NR_MAX * NR_MAX];
    int pr[NR_MAX], pc[NR_MAX];
} iteration;

void radau5_reset(radau5_state *s)
{
    memset(s, 0, sizeof *s);
    s->faccon = 1;
}

void radau5_inputs_changed(radau5_state *s)
{
    s->f0_valid = 0;
}

/* ------------------------------------------------------------------- linear algebra */

/* complex LU with separate real and imaginary parts; pivot by |re| + |im| as radau5.f */
static int lu_complex(double *Ar, double *Ai, int n, int *piv)
{
    for (int k = 0; k < n; k++) {
        int p = k;
        double big = fabs(Ar[k * n + k]) + fabs(Ai[k * n + k]);
        for (int i = k + 1; i < n; i++) {
            const double v = fabs(Ar[i * n + k]) + fabs(Ai[i * n + k]);
            if (v > big) { big = v; p = i; }
        }
        piv[k] = p;
        if (!(big > 0)) return -1;
        if (p != k)
            for (int j = 0; j < n; j++) {
                double t = Ar[k * n + j]; Ar[k * n + j] = Ar[p * n + j]; Ar[p * n + j] = t;
                t = Ai[k * n + j]; Ai[k * n + j] = Ai[p * n + j]; Ai[p * n + j] = t;
            }
        const double dr = Ar[k * n + k], di = Ai[k * n + k], den = dr * dr + di * di;
        const double ir = dr / den, ii = -di / den;        /* 1 / pivot */
        for (int i = k + 1; i < n; i++) {
            const double xr = Ar[i * n + k], xi = Ai[i * n + k];
            const double lr = xr * ir - xi * ii, li = xr * ii + xi * ir;
            Ar[i * n + k] = lr; Ai[i * n + k] = li;
            if (lr == 0 && li == 0) continue;
            for (int j = k + 1; j < n; j++) {
                const double ur = Ar[k * n + j], ui = Ai[k * n + j];
                Ar[i * n + j] -= lr * ur - li * ui;
                Ai[i * n + j] -= lr * ui + li * ur;
            }
        }
    }
    return 0;
}

static void lu_complex_solve(const double *Ar, const double *Ai, int n, const int *piv,
                             double *br, double *bi)
{
    for (int k = 0; k < n; k++) {
        const int p = piv[k];
        if (p != k) {
            double t = br[k]; br[k] = br[p]; br[p] = t;
            t = bi[k]; bi[k] = bi[p]; bi[p] = t;
        }
    }
    for (int k = 0; k < n; k++) {
        for (int i = k + 1; i < n; i++) {
            const double lr = Ar[i * n + k], li = Ai[i * n + k];
            br[i] -= lr * br[k] - li * bi[k];
            bi[i] -= lr * bi[k] + li * br[k];
        }
    }
    for (int i = n - 1; i >= 0; i--) {
        double sr = br[i], si = bi[i];
        for (int j = i + 1; j < n; j++) {
            const double ur = Ar[i * n + j], ui = Ai[i * n + j];
            sr -= ur * br[j] - ui * bi[j];
            si -= ur * bi[j] + ui * br[j];
        }
        const double dr = Ar[i * n + i], di = Ai[i * n + i], den = dr * dr + di * di;
        br[i] = (sr * dr + si * di) / den;
        bi[i] = (si * dr - sr * di) / den;
    }
}

/* ----------------------------------------------------------- iteration matrices */

/* Build and factor the matrices for step h. With second-order structure, J = [[0, I],
 * [Jq, Jv]] and (c I - J) x = b reduces to (c I - Jv - Jq / c) x2 = b2 + Jq b1 / c,
 * x1 = (b1 + x2) / c. */
static int decompose(const radau5_problem *p, const radau5_state *s, iteration *it, double h)
{
    const int n = p->n, m1 = p->m1, nr = n - m1;
    const double *J = s->jac;
    it->nr = nr;
    it->h = 0;
    it->fac1 = MU_REAL / h;
    it->are = MU_CRE / h;
    it->aim = MU_CIM / h;
    const double den = it->are * it->are + it->aim * it->aim;
    const double ir = it->are / den, ii = -it->aim / den;   /* 1 / (a + ib) */
    for (int r = 0; r < nr; r++)
        for (int c = 0; c < nr; c++) {
            const double jv = J[r * n + m1 + c], jq = m1 ? J[r * n + c] : 0;
            it->Er[r * nr + c] = -jv - (m1 ? jq / it->fac1 : 0);
            it->Ecr[r * nr + c] = -jv - jq * ir;
            it->Eci[r * nr + c] = -jq * ii;
        }
    for (int r = 0; r < nr; r++) {
        it->Er[r * nr + r] += it->fac1;
        it->Ecr[r * nr + r] += it->are;
        it->Eci[r * nr + r] += it->aim;
    }
    if (crane_lu_factor(it->Er, nr, it->pr) || lu_complex(it->Ecr, it->Eci, nr, it->pc)) return -1;
    it->h = h;
    return 0;
}

/* b <- (fac1 I - J)^-1 b */
static void solve_real(const radau5_problem *p, const radau5_state *s, const iteration *it,
                       double *b)
{
    const int n = p->n, m1 = p->m1, nr = it->nr;
    double *b2 = b + m1;
    if (m1) {
        for (int r = 0; r < nr; r++) {
            double sum = 0;
            for (int c = 0; c < m1; c++) sum += s->jac[r * n + c] * b[c];
            b2[r] += sum / it->fac1;
        }
    }
    crane_lu_apply(it->Er, nr, it->pr, b2);
    if (m1)
        for (int c = 0; c < m1; c++) b[c] = (b[c] + b2[c]) / it->fac1;
}

/* (br + i bi) <- ((a + ib) I - J)^-1 (br + i bi) */
static void solve_complex(const radau5_problem *p, const radau5_state *s, const iteration *it,
                          double *br, double *bi)
{
    const int n = p->n, m1 = p->m1, nr = it->nr;
    double *b2r = br + m1, *b2i = bi + m1;
    const double den = it->are * it->are + it->aim * it->aim;
    const double ir = it->are / den, ii = -it->aim / den;
    if (m1) {
        double cr[NR_MAX], ci[NR_MAX];          /* b1 / (a + ib) */
        for (int c = 0; c < m1; c++) {
            cr[c] = br[c] * ir - bi[c] * ii;
            ci[c] = br[c] * ii + bi[c] * ir;
        }
        for (int r = 0; r < nr; r++) {
            double sr = 0, si = 0;
            for (int c = 0; c < m1; c++) { sr += s->jac[r * n + c] * cr[c]; si += s->jac[r * n + c] * ci[c]; }
            b2r[r] += sr;
            b2i[r] += si;
        }
    }
    lu_complex_solve(it->Ecr, it->Eci, nr, it->pc, b2r, b2i);
    if (m1)
        for (int c = 0; c < m1; c++) {
            const double xr = br[c] + b2r[c], xi = bi[c] + b2i[c];
            br[c] = xr * ir - xi * ii;
            bi[c] = xr * ii + xi * ir;
        }
}

/* ------------------------------------------------------------------- Jacobian */

/* Forward differences of f about (t, y), f0 = f(t, y) (radau5.f's increments). */
static int jacobian(const radau5_problem *p, radau5_state *s, double t, double *y)
{
    const int n = p->n, m1 = p->m1;
    double fj[RADAU5_NMAX];
    for (int j = 0; j < n; j++) {
        const double ysafe = y[j];
        double delt = sqrt(UROUND * fmax(1e-5, fabs(ysafe)));
        y[j] = ysafe + delt;
        int status = p->f(p->ctx, t, y, fj);
        s->nfev++;
        if (status) {       /* outside f's domain on this side: try the other */
            y[j] = ysafe - delt;
            status = p->f(p->ctx, t, y, fj);
            s->nfev++;
        }
        delt = y[j] - ysafe;
        y[j] = ysafe;
        if (status) return status;
        for (int r = 0; r < n - m1; r++) s->jac[r * n + j] = (fj[m1 + r] - s->f0[m1 + r]) / delt;
    }
    s->njac++;
    s->jac_valid = 1;
    return 0;
}

/* ------------------------------------------------------------------- one step */

static int finite_all(const double *x, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

/* x as the norms measure it: its last n - m1 components through p->weight */
static void measured(const radau5_problem *p, const double *x, double *out)
{
    const int n = p->n, m1 = p->m1, nr = n - m1;
    if (!p->weight) {
        memcpy(out, x, (size_t)n * sizeof(double));
        return;
    }
    memcpy(out, x, (size_t)m1 * sizeof(double));
    for (int r = 0; r < nr; r++) {
        const double *row = p->weight + r * nr;
        double sum = 0;
        for (int c = 0; c < nr; c++) sum += row[c] * x[m1 + c];
        out[m1 + r] = sum;
    }
}

/* RMS of x / scal, x measured */
static double scaled_rms(const radau5_problem *p, const double *x, const double *scal)
{
    double xm[RADAU5_NMAX], sum = 0;
    measured(p, x, xm);
    for (int i = 0; i < p->n; i++) sum += (xm[i] / scal[i]) * (xm[i] / scal[i]);
    return sqrt(sum / p->n);
}

/* Simplified Newton for the stage increments Z at (t, y), step h. Returns 1 converged,
 * 0 diverged or too slow (*hfac: the factor to retry with), and sets *theta (contraction)
 * and *nit (iterations). */
static int newton(const radau5_problem *p, radau5_state *s, const iteration *it, double t,
                  const double *y, double h, const double *scal, double fnewt, double thet,
                  double Z[3][RADAU5_NMAX], double *theta, int *nit, double *hfac)
{
    const int n = p->n;
    double W[3][RADAU5_NMAX], F[3][RADAU5_NMAX], yi[RADAU5_NMAX];
    double dynold = 0, thqold = 0;
    for (int i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) W[k][i] = RTI[k][0] * Z[0][i] + RTI[k][1] * Z[1][i] + RTI[k][2] * Z[2][i];
    s->faccon = det_pow(fmax(s->faccon, UROUND), 0.8);
    *theta = thet;
    *hfac = 0.5;
    for (int newt = 0; newt < NIT; ) {
        for (int k = 0; k < 3; k++) {
            for (int i = 0; i < n; i++) yi[i] = y[i] + Z[k][i];
            const int status = p->f(p->ctx, t + RC[k] * h, yi, F[k]);
            s->nfev++;
            if (status || !finite_all(F[k], n)) return 0;
        }
        double dr[RADAU5_NMAX], dcr[RADAU5_NMAX], dci[RADAU5_NMAX];
        for (int i = 0; i < n; i++) {
            const double t0 = RTI[0][0] * F[0][i] + RTI[0][1] * F[1][i] + RTI[0][2] * F[2][i];
            const double t1 = RTI[1][0] * F[0][i] + RTI[1][1] * F[1][i] + RTI[1][2] * F[2][i];
            const double t2 = RTI[2][0] * F[0][i] + RTI[2][1] * F[1][i] + RTI[2][2] * F[2][i];
            dr[i] = t0 - it->fac1 * W[0][i];
            dcr[i] = t1 - it->are * W[1][i] + it->aim * W[2][i];
            dci[i] = t2 - it->are * W[2][i] - it->aim * W[1][i];
        }
        solve_real(p, s, it, dr);
        solve_complex(p, s, it, dcr, dci);
        s->nsol++;
        newt++;
        const double ar = scaled_rms(p, dr, scal), acr = scaled_rms(p, dcr, scal),
                     aci = scaled_rms(p, dci, scal);
        const double dyno = sqrt((ar * ar + acr * acr + aci * aci) / 3);
        if (!isfinite(dyno)) return 0;
        if (newt > 1 && newt < NIT) {
            const double thq = dyno / dynold;
            *theta = newt == 2 ? thq : sqrt(thq * thqold);
            thqold = thq;
            if (!(*theta < 0.99)) return 0;
            s->faccon = *theta / (1 - *theta);
            const double dyth = s->faccon * dyno * det_pow(*theta, NIT - 1 - newt) / fnewt;
            if (dyth >= 1) {   /* will not converge in time: retry with a smaller step */
                const double qnewt = fmax(1e-4, fmin(20, dyth));
                *hfac = 0.8 * det_pow(qnewt, -1.0 / (4 + NIT - 1 - newt));
                return 0;
            }
        }
        dynold = fmax(dyno, UROUND);
        for (int i = 0; i < n; i++) {
            W[0][i] += dr[i]; W[1][i] += dcr[i]; W[2][i] += dci[i];
            for (int k = 0; k < 3; k++)
                Z[k][i] = RT[k][0] * W[0][i] + RT[k][1] * W[1][i] + RT[k][2] * W[2][i];
        }
        *nit = newt;
        if (s->faccon * dyno <= fnewt) return 1;
    }
    return 0;
}

/* The error estimate (radau5.f's ESTRAD): filtered through (fac1 I - J)^-1 so that stiff
 * components do not count; once more through f on the first step and after rejections. */
static double error_norm(const radau5_problem *p, radau5_state *s, const iteration *it,
                         double t, const double *y, double h, double Z[3][RADAU5_NMAX],
                         const double *scal, int again)
{
    const int n = p->n;
    double ze[RADAU5_NMAX], e[RADAU5_NMAX];
    for (int i = 0; i < n; i++) {
        ze[i] = (RE[0] * Z[0][i] + RE[1] * Z[1][i] + RE[2] * Z[2][i]) / h;
        e[i] = s->f0[i] + ze[i];
    }
    solve_real(p, s, it, e);
    double err = fmax(scaled_rms(p, e, scal), 1e-10);
    if (err >= 1 && again) {
        double yt[RADAU5_NMAX], ft[RADAU5_NMAX];
        for (int i = 0; i < n; i++) yt[i] = y[i] + e[i];
        s->nfev++;
        if (p->f(p->ctx, t, yt, ft) == 0 && finite_all(ft, n)) {
            for (int i = 0; i < n; i++) e[i] = ft[i] + ze[i];
            solve_real(p, s, it, e);
            err = fmax(scaled_rms(p, e, scal), 1e-10);
        }
    }
    return isfinite(err) ? err : INFINITY;
}

void radau5_dense(const radau5_state *s, int n, double t_new, const double *y_new, double t,
                  double *y)
{
    const double x = 1 + (t - t_new) / s->h_old;
    const double d1 = x - 1, d2 = x * x - 1, d3 = x * x * x - 1;
    for (int i = 0; i < n; i++)
        y[i] = y_new[i] + s->cont[0][i] * d1 + s->cont[1][i] * d2 + s->cont[2][i] * d3;
}

/* ---------------------------------------------------------------- integration */

int radau5_integrate(const radau5_problem *p, radau5_state *s, double *t_io, double *y_io,
                     double t_end)
{
    const int n = p->n, m1 = p->m1;
    if (n < 1 || n > RADAU5_NMAX || !(m1 == 0 || 2 * m1 == n) || (n - m1) * n > RADAU5_JMAX)
        return RADAU5_BAD_PROBLEM;
    double t = *t_io, y[RADAU5_NMAX];
    if (!(t_end >= t) || !isfinite(t_end)) return RADAU5_BAD_PROBLEM;
    if (t_end == t) return RADAU5_OK;
    memcpy(y, y_io, (size_t)n * sizeof(double));
    const double thet = p->thet > 0 ? p->thet : 0.001;
    const double fnewt = fmax(10 * UROUND / p->rtol, fmin(0.03, sqrt(p->rtol)));
    const double h_max = p->h_max > 0 ? p->h_max : INFINITY;
    int status;
    if (!s->f0_valid) {
        status = p->f(p->ctx, t, y, s->f0);
        s->nfev++;
        if (status) return status;
        if (!finite_all(s->f0, n)) return RADAU5_NONFINITE;
        s->f0_valid = 1;
    }
    int caljac = 0;              /* the Jacobian is from this point */
    if (!s->jac_valid) {
        if ((status = jacobian(p, s, t, y))) return status;
        caljac = 1;
    }
    iteration it;
    it.h = 0;                    /* no factorization yet */
    double h = s->h > 0 ? s->h : (p->h_init > 0 ? p->h_init : 1e-3);
    int first = s->naccept == 0, reject = 0, nsing = 0;
    long steps = 0;
    for (;;) {
        if (++steps > p->max_steps) return RADAU5_TOO_MANY_STEPS;
        h = fmin(h, h_max);
        int last = 0;
        double hs = h;
        /* after a rejection no stretch: the retry must be shorter than the step refused */
        const double stretch = reject ? 1.01 : STRETCH;
        if (t + stretch * hs >= t_end && (!p->cross || t + 0.99 * hs <= t_end)) {
            hs = t_end - t;
            last = 1;
        } else if (!p->cross && t + 2 * hs > t_end) {
            hs = 0.5 * (t_end - t);   /* two equal steps, no sliver */
        }
        if (hs <= 10 * UROUND * fabs(t)) {
            if (!last) return RADAU5_STEP_UNDERFLOW;
            for (int i = 0; i < n; i++) y[i] += hs * s->f0[i];   /* t_end within round-off */
            t = t_end;
            s->f0_valid = 0;
            break;
        }
        if (it.h != hs) {
            s->ndec++;
            if (decompose(p, s, &it, hs)) {
                if (++nsing >= 5) return RADAU5_SINGULAR;
                h = 0.5 * hs;
                reject = 1;
                continue;
            }
        }
        double scal[RADAU5_NMAX], Z[3][RADAU5_NMAX];
        measured(p, y, scal);
        for (int i = 0; i < n; i++) scal[i] = p->atol + p->rtol * fabs(scal[i]);
        if (s->cont_valid) {   /* extrapolate the last step's collocation polynomial */
            for (int k = 0; k < 3; k++) {
                const double x = 1 + RC[k] * hs / s->h_old;
                const double d1 = x - 1, d2 = x * x - 1, d3 = x * x * x - 1;
                for (int i = 0; i < n; i++)
                    Z[k][i] = s->cont[0][i] * d1 + s->cont[1][i] * d2 + s->cont[2][i] * d3;
            }
        } else {
            memset(Z, 0, sizeof Z);
        }
        double theta, hfac;
        int nit = 0;
        if (!newton(p, s, &it, t, y, hs, scal, fnewt, thet, Z, &theta, &nit, &hfac)) {
            h = hfac * hs;
            reject = 1;
            it.h = 0;
            if (!caljac) {
                if ((status = jacobian(p, s, t, y))) return status;
                caljac = 1;
            }
            continue;
        }
        const double err = error_norm(p, s, &it, t, y, hs, Z, scal, first || reject);
        const double fac = fmin(SAFE, SAFE * (1 + 2 * NIT) / (nit + 2 * NIT));
        double quot = fmax(FAC_GROW, fmin(FAC_SHRINK, det_pow(err, 0.25) / fac));
        double hnew = hs / quot;
        if (!(err < 1)) {
            s->nreject++;
            h = first ? 0.1 * hs : hnew;
            reject = 1;
            if (!caljac && theta > thet) {   /* a fresh Jacobian only if Newton was slow too */
                if ((status = jacobian(p, s, t, y))) return status;
                caljac = 1;
                it.h = 0;
            }
            continue;
        }
        /* accepted */
        if (s->naccept >= 1) {   /* Gustafsson's predictive controller */
            double facgus = (s->h_acc / hs) * det_pow(err * err / s->err_acc, 0.25) / SAFE;
            facgus = fmax(FAC_GROW, fmin(FAC_SHRINK, facgus));
            quot = fmax(quot, facgus);
            hnew = hs / quot;
        }
        s->h_acc = hs;
        s->err_acc = fmax(1e-2, err);
        s->naccept++;
        first = 0;
        for (int i = 0; i < n; i++) {
            y[i] += Z[2][i];
            for (int k = 0; k < 3; k++)
                s->cont[k][i] = Z[0][i] * RP[0][k] + Z[1][i] * RP[1][k] + Z[2][i] * RP[2][k];
        }
        s->cont_valid = 1;
        s->h_old = hs;
        s->last_h = hs;
        t = last ? t_end : t + hs;
        if (p->accept) {
            int moved = 0;
            if ((status = p->accept(p->ctx, t, y, &moved))) return status;
        }
        status = p->f(p->ctx, t, y, s->f0);
        s->nfev++;
        if (status) return status;
        if (!finite_all(s->f0, n) || !finite_all(y, n)) return RADAU5_NONFINITE;
        hnew = fmin(hnew, h_max);
        if (reject) hnew = fmin(hnew, hs);
        reject = 0;
        caljac = 0;
        if (theta > thet) {      /* slow contraction: a fresh Jacobian for the next step */
            if ((status = jacobian(p, s, t, y))) return status;
            caljac = 1;
            it.h = 0;
        } else if (hnew / hs >= 1 && hnew / hs <= 1.2) {
            hnew = hs;           /* keep the factorization */
        }
        s->h_dyn = hnew;
        if (last) {
            /* a step shortened to land on t_end says nothing about the step the dynamics
             * allow: keep the longer proposal unless the error asks for less */
            s->h = hs < h && hnew >= hs ? h : hnew;
            break;
        }
        h = hnew;
        if (t > t_end) {   /* crossed (p->cross) */
            s->h = hnew;
            break;
        }
    }
    *t_io = t > t_end ? t : t_end;
    memcpy(y_io, y, (size_t)n * sizeof(double));
    return RADAU5_OK;
}
