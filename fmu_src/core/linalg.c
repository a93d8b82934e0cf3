/* Dense linear algebra of the core: Cholesky for the mass matrix (its rope block, or all of
 * it for N <= 2; equations.c) and its modes, LU with partial pivoting for the 4 x 4 girder
 * system of the mass matrix's solve, the static solve's Newton steps and the stiff method's
 * iteration matrices, symmetric eigenvalues for the modes. Row-major n x n matrices. */
#include <float.h>
#include <math.h>
#include <string.h>

#include "linalg.h"

/* Small systems dominate the work (the mass matrix's rope block, 2M + 4 rows; its 4 x 4
 * girder system; equations.c): each kernel below is compiled once more for each of the
 * sizes of SMALL_SIZES, with its loops unrolled. The same operations in the same order,
 * so the same bits as the general code. */
#define SMALL_SIZES(X) X(4) X(6) X(8) X(10) X(12)

/* In-place Cholesky factor (lower triangle) of the n x n row-major matrix, with the
 * reciprocals of its diagonal in dinv; 0 on success. */
CRANE_INLINE int cholesky_n(double *A, int n, double *dinv)
{
    for (int j = 0; j < n; j++) {
        const double *rj = A + j * n;
        double s = rj[j];
        CRANE_UNROLL for (int p = 0; p < j; p++) s -= rj[p] * rj[p];
        if (!(s > 0)) return -1;
        const double inv = 1 / sqrt(s);
        dinv[j] = inv;
        for (int i = j + 1; i < n; i++) {
            double *ri = A + i * n;
            double t = ri[j];
            CRANE_UNROLL for (int p = 0; p < j; p++) t -= ri[p] * rj[p];
            ri[j] = t * inv;
        }
    }
    return 0;
}

/* x <- L^-1 x, L from crane_cholesky */
CRANE_INLINE void chol_forward_n(const double *L, const double *dinv, int n, double *x)
{
    for (int i = 0; i < n; i++) {
        const double *ri = L + i * n;
        double s = x[i];
        CRANE_UNROLL for (int p = 0; p < i; p++) s -= ri[p] * x[p];
        x[i] = s * dinv[i];
    }
}

/* x <- L^-T x: after crane_chol_forward, x <- (L L^T)^-1 x */
CRANE_INLINE void chol_backward_n(const double *L, const double *dinv, int n, double *x)
{
    for (int i = n - 1; i >= 0; i--) {
        double s = x[i];
        CRANE_UNROLL for (int p = i + 1; p < n; p++) s -= L[p * n + i] * x[p];
        x[i] = s * dinv[i];
    }
}

/* In-place LU factor with partial pivoting of the n x n matrix A (its multipliers below the
 * diagonal, whole rows swapped, piv[k] the row swapped with row k; the first of equally
 * large pivots). Returns -1 if A is singular to working precision or a pivot is not
 * finite. */
CRANE_INLINE int lu_factor_n(double *A, int n, int *piv)
{
    for (int k = 0; k < n; k++) {
        int p = k;
        double big = fabs(A[k * n + k]);
        for (int i = k + 1; i < n; i++)
            if (fabs(A[i * n + k]) > big) { big = fabs(A[i * n + k]); p = i; }
        piv[k] = p;
        if (!(big > 0) || isinf(big)) return -1;
        if (p != k)
            CRANE_UNROLL for (int j = 0; j < n; j++) {
                const double t = A[k * n + j];
                A[k * n + j] = A[p * n + j];
                A[p * n + j] = t;
            }
        const double inv = 1 / A[k * n + k];
        for (int i = k + 1; i < n; i++) {
            const double l = A[i * n + k] * inv;
            A[i * n + k] = l;
            if (l != 0)
                CRANE_UNROLL for (int j = k + 1; j < n; j++) A[i * n + j] -= l * A[k * n + j];
        }
    }
    return 0;
}

/* b <- A^-1 b with A factored by crane_lu_factor */
CRANE_INLINE void lu_apply_n(const double *A, int n, const int *piv, double *b)
{
    for (int k = 0; k < n; k++) {   /* the factorization swapped whole rows: permute b first */
        const int p = piv[k];
        if (p != k) { double t = b[k]; b[k] = b[p]; b[p] = t; }
    }
    for (int k = 0; k < n; k++)
        CRANE_UNROLL for (int i = k + 1; i < n; i++) b[i] -= A[i * n + k] * b[k];
    for (int i = n - 1; i >= 0; i--) {
        double s = b[i];
        CRANE_UNROLL for (int j = i + 1; j < n; j++) s -= A[i * n + j] * b[j];
        b[i] = s / A[i * n + i];
    }
}

#define CASE(k) case k: return cholesky_n(A, k, dinv);
int crane_cholesky(double *A, int n, double *dinv)
{
    switch (n) { SMALL_SIZES(CASE) default: return cholesky_n(A, n, dinv); }
}
#undef CASE

#define CASE(k) case k: chol_forward_n(L, dinv, k, x); return;
void crane_chol_forward(const double *L, const double *dinv, int n, double *x)
{
    switch (n) { SMALL_SIZES(CASE) default: chol_forward_n(L, dinv, n, x); }
}
#undef CASE

#define CASE(k) case k: chol_backward_n(L, dinv, k, x); return;
void crane_chol_backward(const double *L, const double *dinv, int n, double *x)
{
    switch (n) { SMALL_SIZES(CASE) default: chol_backward_n(L, dinv, n, x); }
}
#undef CASE

#define CASE(k) case k: return lu_factor_n(A, k, piv);
int crane_lu_factor(double *A, int n, int *piv)
{
    switch (n) { SMALL_SIZES(CASE) default: return lu_factor_n(A, n, piv); }
}
#undef CASE

#define CASE(k) case k: lu_apply_n(A, k, piv, b); return;
void crane_lu_apply(const double *A, int n, const int *piv, double *b)
{
    switch (n) { SMALL_SIZES(CASE) default: lu_apply_n(A, n, piv, b); }
}
#undef CASE

/* Solve A x = b in place (b becomes x) by LU with partial pivoting; A is overwritten.
 * Returns -1 if A is singular to working precision or x is not finite. */
int crane_lu_solve(double *A, int n, double *b)
{
    int piv[CRANE_LU_SOLVE_MAX];
    if (n > CRANE_LU_SOLVE_MAX || crane_lu_factor(A, n, piv)) return -1;
    crane_lu_apply(A, n, piv, b);
    for (int i = 0; i < n; i++)
        if (!isfinite(b[i])) return -1;
    return 0;
}

/* Columns p, q of X (or rows: the strides say which) turned by the plane rotation (c, s):
 * x_p <- c x_p - s x_q, x_q <- s x_p + c x_q over `len` entries `step` apart, x_j's first
 * at j * stride. The Jacobi rotations of the eigensolver here and of the controller's SVD
 * (fmu_src/control/dlinalg.c). */
void crane_rotate(double *X, int len, int step, int stride, int p, int q, double c, double s)
{
    for (int k = 0; k < len; k++) {
        double *xp = X + k * step + p * stride, *xq = X + k * step + q * stride;
        const double x = *xp, y = *xq;
        *xp = c * x - s * y;
        *xq = s * x + c * y;
    }
}

/* Eigen-decomposition of the symmetric n x n matrix A by cyclic Jacobi rotations: A is
 * overwritten (its diagonal becomes the eigenvalues, in w, in no particular order), the
 * columns of V are the orthonormal eigenvectors. A pair is rotated while its off-diagonal
 * entry exceeds DBL_EPSILON times the geometric mean of its diagonal entries, so the
 * eigenvalues come out to full relative accuracy, even spread over many decades. Slow (a
 * few n^3 per sweep) but unconditionally convergent. Returns -1 if A is not finite or it
 * does not converge in 100 sweeps. The one eigensolver of the C code (the controller's
 * dl_sym_eigen sorts its result). */
int crane_symmetric_eigen(double *A, int n, double *V, double *w)
{
    for (int i = 0; i < n * n; i++)
        if (!isfinite(A[i])) return -1;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) V[i * n + j] = i == j;
    for (int sweep = 0; sweep < 100; sweep++) {
        int rotated = 0;
        for (int p = 0; p < n - 1; p++)
            for (int q = p + 1; q < n; q++) {
                const double apq = A[p * n + q];
                if (fabs(apq) <= DBL_EPSILON * sqrt(fabs(A[p * n + p] * A[q * n + q])) || apq == 0)
                    continue;
                rotated = 1;
                const double theta = (A[q * n + q] - A[p * n + p]) / (2 * apq);
                const double t = (theta >= 0 ? 1 : -1) / (fabs(theta) + sqrt(theta * theta + 1));
                const double c = 1 / sqrt(t * t + 1), s = t * c;
                crane_rotate(A, n, n, 1, p, q, c, s);    /* A <- A G (columns p, q) */
                crane_rotate(A, n, 1, n, p, q, c, s);    /* A <- G^T A (rows p, q) */
                A[p * n + q] = A[q * n + p] = 0;
                crane_rotate(V, n, n, 1, p, q, c, s);    /* V <- V G */
            }
        if (!rotated) {
            for (int i = 0; i < n; i++) w[i] = A[i * n + i];
            return 0;
        }
    }
    return -1;
}
