/* Deterministic dense linear algebra (see dlinalg.h): every loop in a fixed order, so the
 * bits of a result depend on the inputs alone (the build uses -ffp-contract=off). */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dlinalg.h"
#include "linalg.h"

#define EPS DBL_EPSILON

void dl_mul(int m, int k, int n, const double *a, const double *b, double *c)
{
    for (int i = 0; i < m; i++)
        for (int j = 0; j < n; j++) {
            double sum = 0.0;
            for (int l = 0; l < k; l++) sum += a[i * k + l] * b[l * n + j];
            c[i * n + j] = sum;
        }
}

void dl_tmul(int m, int k, int n, const double *a, const double *b, double *c)
{
    for (int i = 0; i < m; i++)
        for (int j = 0; j < n; j++) {
            double sum = 0.0;
            for (int l = 0; l < k; l++) sum += a[l * m + i] * b[l * n + j];
            c[i * n + j] = sum;
        }
}

void dl_transpose(int m, int n, const double *a, double *b)
{
    for (int i = 0; i < m; i++)
        for (int j = 0; j < n; j++) b[j * m + i] = a[i * n + j];
}

int dl_lu(int n, double *a, int *piv)
{
    return crane_lu_factor(a, n, piv);   /* the core's (linalg.c) */
}

int dl_lu_solve(int n, const double *lu, const int *piv, double *b, int nrhs)
{
    double *col = malloc(sizeof(double) * (size_t)(n ? n : 1));
    if (!col) return -1;
    for (int j = 0; j < nrhs; j++) {            /* column by column, by the core's solve */
        for (int i = 0; i < n; i++) col[i] = b[i * nrhs + j];
        crane_lu_apply(lu, n, piv, col);
        for (int i = 0; i < n; i++) b[i * nrhs + j] = col[i];
    }
    free(col);
    return 0;
}

int dl_solve(int n, const double *a, const double *b, int nrhs, double *x)
{
    double *lu = malloc(sizeof(double) * (size_t)n * n);
    int *piv = malloc(sizeof(int) * (size_t)(n ? n : 1));
    int status = -1;
    if (lu && piv) {
        memcpy(lu, a, sizeof(double) * (size_t)n * n);
        memmove(x, b, sizeof(double) * (size_t)n * nrhs);
        status = dl_lu(n, lu, piv);
        if (status == 0) status = dl_lu_solve(n, lu, piv, x, nrhs);
    }
    free(lu);
    free(piv);
    return status;
}

int dl_cholesky(int n, const double *a, double *l)
{
    double *dinv = malloc(sizeof(double) * (size_t)(n ? n : 1));
    if (!dinv) return -1;
    memcpy(l, a, sizeof(double) * (size_t)n * n);
    const int status = crane_cholesky(l, n, dinv);   /* the core's (linalg.c) */
    for (int i = 0; i < n; i++) {
        if (status == 0) l[i * n + i] = 1.0 / dinv[i];
        for (int j = i + 1; j < n; j++) l[i * n + j] = 0.0;
    }
    free(dinv);
    return status;
}

/* the sign that makes the largest-magnitude entry (the first of equal ones) of column j of
 * v (rows x cols) positive */
static double column_sign(int rows, int cols, const double *v, int j)
{
    int best = 0;
    for (int i = 1; i < rows; i++)
        if (fabs(v[i * cols + j]) > fabs(v[best * cols + j])) best = i;
    return v[best * cols + j] < 0.0 ? -1.0 : 1.0;
}

/* order[] of the values: ascending (dir 1) or descending (-1), stable */
static void sort_order(int n, const double *w, int dir, int *order)
{
    for (int i = 0; i < n; i++) order[i] = i;
    for (int i = 1; i < n; i++) {
        const int o = order[i];
        int j = i - 1;
        while (j >= 0 && dir * w[order[j]] > dir * w[o]) {
            order[j + 1] = order[j];
            j--;
        }
        order[j + 1] = o;
    }
}

int dl_sym_eigen(int n, const double *a0, double *w, double *v)
{
    double *a = malloc(sizeof(double) * ((size_t)n * n * 2 + n + 1));
    int *order = malloc(sizeof(int) * (size_t)(n ? n : 1));
    if (!a || !order) {
        free(a);
        free(order);
        return -1;
    }
    double *vv = a + (size_t)n * n, *diag = vv + (size_t)n * n;
    memcpy(a, a0, sizeof(double) * (size_t)n * n);
    const int status = crane_symmetric_eigen(a, n, vv, diag);   /* the core's (linalg.c) */
    if (status == 0) {
        sort_order(n, diag, 1, order);
        for (int j = 0; j < n; j++) {
            const int o = order[j];
            w[j] = diag[o];
            const double sg = column_sign(n, n, vv, o);
            for (int i = 0; i < n; i++) v[i * n + j] = sg * vv[i * n + o];
        }
    }
    free(a);
    free(order);
    return status;
}

int dl_svd(int m, int n, const double *a, double *u, double *s, double *v)
{
    double *uu = malloc(sizeof(double) * ((size_t)m * n + (size_t)n * n + n + 1));
    int *order = malloc(sizeof(int) * (size_t)(n ? n : 1));
    if (!uu || !order) {
        free(uu);
        free(order);
        return -1;
    }
    double *vv = uu + (size_t)m * n, *norm = vv + (size_t)n * n;
    memcpy(uu, a, sizeof(double) * (size_t)m * n);
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) vv[i * n + j] = i == j ? 1.0 : 0.0;
    int converged = 0;
    for (int sweep = 0; sweep < 100 && !converged; sweep++) {
        converged = 1;
        for (int p = 0; p < n - 1; p++)
            for (int q = p + 1; q < n; q++) {
                double alpha = 0.0, beta = 0.0, gamma = 0.0;
                for (int k = 0; k < m; k++) {
                    alpha += uu[k * n + p] * uu[k * n + p];
                    beta += uu[k * n + q] * uu[k * n + q];
                    gamma += uu[k * n + p] * uu[k * n + q];
                }
                /* converged pair, or a column negligible beside the other (a rank-deficient
                 * a, where the rotations would only move round-off between the two) */
                if (gamma == 0.0 || fabs(gamma) <= EPS * sqrt(alpha * beta)
                    || fmin(alpha, beta) <= EPS * EPS * fmax(alpha, beta))
                    continue;
                converged = 0;
                const double zeta = (beta - alpha) / (2.0 * gamma);
                const double t = (zeta >= 0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
                const double c = 1.0 / sqrt(1.0 + t * t), sn = c * t;
                crane_rotate(uu, m, n, 1, p, q, c, sn);   /* the core's (linalg.c) */
                crane_rotate(vv, n, n, 1, p, q, c, sn);
            }
    }
    if (converged) {
        for (int j = 0; j < n; j++) {
            double sum = 0.0;
            for (int k = 0; k < m; k++) sum += uu[k * n + j] * uu[k * n + j];
            norm[j] = sqrt(sum);
        }
        sort_order(n, norm, -1, order);
        for (int j = 0; j < n; j++) {
            const int o = order[j];
            const double sg = column_sign(n, n, vv, o);
            s[j] = norm[o];
            for (int i = 0; i < n; i++) v[i * n + j] = sg * vv[i * n + o];
            for (int k = 0; k < m; k++)
                u[k * n + j] = norm[o] > 0.0 ? sg * uu[k * n + o] / norm[o] : 0.0;
        }
    }
    free(uu);
    free(order);
    return converged ? 0 : -1;
}

int dl_lstsq(int m, int n, const double *a, const double *b, int nrhs, double rcond, double *x)
{
    double *u = malloc(sizeof(double) * ((size_t)m * n + (size_t)n * n + n + 1));
    if (!u) return -1;
    double *v = u + (size_t)m * n, *s = v + (size_t)n * n;
    int status = dl_svd(m, n, a, u, s, v);
    if (status == 0) {
        const double cut = rcond * (n ? s[0] : 0.0);
        for (int c = 0; c < nrhs; c++)
            for (int i = 0; i < n; i++) x[i * nrhs + c] = 0.0;
        for (int j = 0; j < n; j++) {
            if (!(s[j] > cut)) continue;
            for (int c = 0; c < nrhs; c++) {
                double coef = 0.0;     /* u_j^T b / s_j */
                for (int k = 0; k < m; k++) coef += u[k * n + j] * b[k * nrhs + c];
                coef /= s[j];
                for (int i = 0; i < n; i++) x[i * nrhs + c] += v[i * n + j] * coef;
            }
        }
    }
    free(u);
    return status;
}

int dl_expm(int n, const double *a, double *e)
{
    enum { Q = 8 };
    const size_t nn = (size_t)n * n;
    double *w = malloc(sizeof(double) * (nn * 5 + 1));
    if (!w) return -1;
    double *x = w, *p = w + nn, *num = w + 2 * nn, *den = w + 3 * nn, *t = w + 4 * nn;
    double norm = 0.0;                  /* infinity norm */
    for (int i = 0; i < n; i++) {
        double row = 0.0;
        for (int j = 0; j < n; j++) row += fabs(a[i * n + j]);
        if (row > norm) norm = row;
    }
    if (!isfinite(norm)) {
        free(w);
        return -1;
    }
    int squarings = 0;
    double scale = 1.0;
    while (norm * scale > 0.5) {        /* ||a / 2^s|| <= 1/2: the [8/8] error below 1e-20 */
        scale *= 0.5;
        squarings++;
    }
    for (size_t i = 0; i < nn; i++) {
        x[i] = a[i] * scale;
        num[i] = den[i] = 0.0;
    }
    for (int i = 0; i < n; i++) num[i * n + i] = den[i * n + i] = 1.0;
    memcpy(p, x, sizeof(double) * nn);          /* p = x^k */
    double c = 1.0;
    for (int k = 1; k <= Q; k++) {
        c = c * (Q - k + 1) / ((double)(2 * Q - k + 1) * k);
        const double sg = (k % 2) ? -1.0 : 1.0;
        for (size_t i = 0; i < nn; i++) {
            num[i] += c * p[i];
            den[i] += sg * c * p[i];
        }
        if (k < Q) {
            dl_mul(n, n, n, p, x, t);
            memcpy(p, t, sizeof(double) * nn);
        }
    }
    int status = dl_solve(n, den, num, n, e);
    for (int s = 0; s < squarings && status == 0; s++) {
        dl_mul(n, n, n, e, e, t);
        memcpy(e, t, sizeof(double) * nn);
    }
    free(w);
    return status;
}

static void symmetrize(int n, double *x)
{
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) x[i * n + j] = x[j * n + i] = 0.5 * (x[i * n + j] + x[j * n + i]);
}

static double max_abs(size_t count, const double *x)
{
    double m = 0.0;
    for (size_t i = 0; i < count; i++)
        if (fabs(x[i]) > m || x[i] != x[i]) m = x[i] != x[i] ? NAN : fabs(x[i]);
    return m;
}

/* the right-hand side a^T x a - a^T x b (r + b^T x b)^-1 b^T x a + q into out */
static int riccati_rhs(int n, int m, const double *a, const double *b, const double *q,
                       const double *r, const double *x, double *out)
{
    const size_t nn = (size_t)n * n;
    double *w = malloc(sizeof(double) * (3 * nn + 3 * (size_t)n * m + 2 * (size_t)m * m + 1));
    if (!w) return -1;
    double *xa = w, *axa = w + nn, *xb = w + 2 * nn, *bxa = xb + (size_t)n * m;
    double *s = bxa + (size_t)m * n, *sol = s + (size_t)m * m, *t = sol + (size_t)m * n;
    dl_mul(n, n, n, x, a, xa);
    dl_tmul(n, n, n, a, xa, axa);
    dl_mul(n, n, m, x, b, xb);
    dl_tmul(m, n, n, b, xa, bxa);                 /* b^T x a */
    dl_tmul(m, n, m, b, xb, s);
    for (int i = 0; i < m * m; i++) s[i] += r[i];
    int status = dl_solve(m, s, bxa, n, sol);     /* (r + b^T x b)^-1 b^T x a */
    if (status == 0) {
        dl_tmul(n, m, n, bxa, sol, t);            /* (b^T x a)^T sol */
        for (size_t i = 0; i < nn; i++) out[i] = axa[i] - t[i] + q[i];
    }
    free(w);
    return status;
}

int dl_dare(int n, int m, const double *a, const double *b, const double *q, const double *r,
            double *x, double *residual)
{
    const size_t nn = (size_t)n * n;
    double *w = malloc(sizeof(double) * (10 * nn + 2 * (size_t)n * m + 1));
    int *piv = malloc(sizeof(int) * (size_t)(n ? n : 1));
    if (!w || !piv) {
        free(w);
        free(piv);
        return -1;
    }
    double *ak = w, *g = w + nn, *h = w + 2 * nn, *lu = w + 3 * nn, *y1 = w + 4 * nn;
    double *y2 = w + 5 * nn, *t1 = w + 6 * nn, *t2 = w + 7 * nn, *rb = w + 8 * nn;
    double *hn = w + 9 * nn, *rinv_bt = w + 10 * nn;
    int status = -1;
    /* g = b r^-1 b^T */
    dl_transpose(n, m, b, rb);                    /* b^T (m x n) */
    if (dl_solve(m, r, rb, n, rinv_bt) != 0) goto done;
    dl_mul(n, m, n, b, rinv_bt, g);
    symmetrize(n, g);
    memcpy(ak, a, sizeof(double) * nn);
    memcpy(h, q, sizeof(double) * nn);
    symmetrize(n, h);
    for (int it = 0; it < 100; it++) {
        dl_mul(n, n, n, g, h, lu);                /* I + g h */
        for (int i = 0; i < n; i++) lu[i * n + i] += 1.0;
        if (dl_lu(n, lu, piv) != 0) goto done;
        memcpy(y1, ak, sizeof(double) * nn);
        if (dl_lu_solve(n, lu, piv, y1, n) != 0) goto done;   /* (I + g h)^-1 a_k */
        memcpy(y2, g, sizeof(double) * nn);
        if (dl_lu_solve(n, lu, piv, y2, n) != 0) goto done;   /* (I + g h)^-1 g */
        /* h += a_k^T h y1 */
        dl_mul(n, n, n, h, y1, t1);
        dl_tmul(n, n, n, ak, t1, t2);
        for (size_t i = 0; i < nn; i++) hn[i] = h[i] + t2[i];
        symmetrize(n, hn);
        /* g += a_k y2 a_k^T */
        dl_mul(n, n, n, ak, y2, t1);
        for (int i = 0; i < n; i++)
            for (int j = 0; j < n; j++) {
                double sum = 0.0;
                for (int l = 0; l < n; l++) sum += t1[i * n + l] * ak[j * n + l];
                g[i * n + j] += sum;
            }
        symmetrize(n, g);
        /* a_k = a_k y1 */
        dl_mul(n, n, n, ak, y1, t1);
        memcpy(ak, t1, sizeof(double) * nn);
        double change = 0.0;
        for (size_t i = 0; i < nn; i++) change = fmax(change, fabs(hn[i] - h[i]));
        memcpy(h, hn, sizeof(double) * nn);
        const double size = max_abs(nn, h);
        if (!isfinite(size)) goto done;
        if (change <= 4 * EPS * size) {
            status = 0;
            break;
        }
    }
    if (status != 0) goto done;
    memcpy(x, h, sizeof(double) * nn);
    if (riccati_rhs(n, m, a, b, q, r, x, t1) != 0) {
        status = -1;
        goto done;
    }
    double worst = 0.0;
    for (size_t i = 0; i < nn; i++) worst = fmax(worst, fabs(x[i] - t1[i]));
    const double size = max_abs(nn, x);
    *residual = size > 0 ? worst / size : worst;
done:
    free(w);
    free(piv);
    return status;
}
