/* Dense linear algebra of the C code (linalg.c): row-major n x n matrices, no BLAS, the
 * same bits everywhere. The core's, and the controller's LU, Cholesky factor and
 * eigensolver (dlinalg.c adapts them). */
#ifndef CRANE_LINALG_H
#define CRANE_LINALG_H

/* a function compiled into each caller, so that constant arguments (sizes) unroll its loops */
#if defined(__GNUC__)
#define CRANE_INLINE static inline __attribute__((always_inline))
#else
#define CRANE_INLINE static inline
#endif
/* unroll the next loop (GCC and clang; other compilers ignore it): the kernels' loops are
 * short and their trip counts vary, so the compiler's own choice is not to */
#define CRANE_UNROLL _Pragma("GCC unroll 12")

int crane_cholesky(double *A, int n, double *dinv);
void crane_chol_forward(const double *L, const double *dinv, int n, double *x);
void crane_chol_backward(const double *L, const double *dinv, int n, double *x);
int crane_lu_factor(double *A, int n, int *piv);
void crane_lu_apply(const double *A, int n, const int *piv, double *b);
#define CRANE_LU_SOLVE_MAX 128   /* largest n of crane_lu_solve */
int crane_lu_solve(double *A, int n, double *b);
void crane_rotate(double *X, int len, int step, int stride, int p, int q, double c, double s);
int crane_symmetric_eigen(double *A, int n, double *V, double *w);

#endif
