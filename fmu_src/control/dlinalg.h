/* Deterministic dense linear algebra of the controller's design (dlinalg.c): plain loops in
 * a fixed order, no BLAS, no threads, so that the same inputs give the same bits on every
 * machine. Matrices are row-major arrays of doubles; a is m x n means a[i * n + j]. */
#ifndef CTL_DLINALG_H
#define CTL_DLINALG_H

/* c (m x n) = a (m x k) b (k x n); c may not alias a or b */
void dl_mul(int m, int k, int n, const double *a, const double *b, double *c);
/* c (m x n) = a^T b with a (k x m), b (k x n) */
void dl_tmul(int m, int k, int n, const double *a, const double *b, double *c);
/* b (n x m) = a^T, a (m x n) */
void dl_transpose(int m, int n, const double *a, double *b);
/* LU with partial pivoting in place (the first largest pivot); 0, or -1 if singular */
int dl_lu(int n, double *a, int *piv);
/* solve (LU from dl_lu) x = b for nrhs columns of b (n x nrhs), in place; 0, or -1 (out
 * of memory) */
int dl_lu_solve(int n, const double *lu, const int *piv, double *b, int nrhs);
/* x (n x nrhs) = a^-1 b; a is not changed; 0 or -1 (singular) */
int dl_solve(int n, const double *a, const double *b, int nrhs, double *x);
/* Cholesky a = l l^T (l lower, the upper part zeroed); 0 or -1 (not positive definite) */
int dl_cholesky(int n, const double *a, double *l);
/* The symmetric eigenproblem a = v diag(w) v^T by cyclic Jacobi rotations: w ascending, v's
 * columns orthonormal, each with its largest-magnitude component (the first of equal ones)
 * positive. 0, or -1 if it did not converge. */
int dl_sym_eigen(int n, const double *a, double *w, double *v);
/* The singular value decomposition a (m x n) = u diag(s) v^T by one-sided Jacobi (Hestenes)
 * rotations of the columns: s (n) descending, v (n x n) orthogonal, u (m x n) the columns
 * a v / s (zero where s = 0); each column of v with its largest-magnitude component (the
 * first of equal ones) positive. 0 or -1. */
int dl_svd(int m, int n, const double *a, double *u, double *s, double *v);
/* x (n x nrhs) = pinv(a) b, a (m x n): the least-squares solution of least norm, singular
 * values below rcond * the largest taken as zero. 0 or -1. */
int dl_lstsq(int m, int n, const double *a, const double *b, int nrhs, double rcond, double *x);
/* e = exp(a) (n x n): scaling and squaring of the [8/8] Pade approximant. 0 or -1. */
int dl_expm(int n, const double *a, double *e);
/* The stabilizing solution x (n x n, symmetric) of the discrete algebraic Riccati equation
 *     x = a^T x a - a^T x b (r + b^T x b)^-1 b^T x a + q
 * (a n x n, b n x m, q n x n symmetric, r m x m symmetric positive definite), by the
 * structure-preserving doubling algorithm (Chu, Fan, Lin 2005). *residual is the equation's
 * residual, max |lhs - rhs| / max |x|. 0, or -1 (no convergence, singular). */
int dl_dare(int n, int m, const double *a, const double *b, const double *q, const double *r,
            double *x, double *residual);

#endif
