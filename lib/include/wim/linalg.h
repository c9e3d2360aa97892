/* wim/linalg.h: thin, allocation-explicit wrappers over LAPACKE for what the core needs:
 * symmetric-definite and general eigenproblems, linear solves, least squares, matrix
 * products. Matrices are row-major double arrays; n x n unless stated. */
#ifndef WIM_LINALG_H
#define WIM_LINALG_H

#include <complex.h>
#include <stddef.h>

/* Generalised symmetric-definite eigenproblem K v = w M v (undamped modes): ret_w ascending
 * (rad²/s²), ret_v (may be NULL) n x n with eigenvectors in columns, M-normalised. */
int wim_la_sym_eig(int n, const double *K, const double *M, double *ret_w, double *ret_v);

/* General real eigenproblem A v = λ v: complex eigenvalues, right eigenvectors in columns
 * (ret_v may be NULL). */
int wim_la_eig(int n, const double *A, double complex *ret_lambda, double complex *ret_v);

/* Solve A X = B for X (n x nrhs), A n x n. X may alias B. */
int wim_la_solve(int n, int nrhs, const double *A, const double *B, double *ret_X);
int wim_la_zsolve(int n, int nrhs, const double complex *A, const double complex *B, double complex *ret_X);
/* Inverse of a complex n x n matrix. */
int wim_la_zinv(int n, const double complex *A, double complex *ret_inv);

/* Least squares min |A x - b| for A m x n (m >= n), full rank; b has m values, x gets n. */
int wim_la_lstsq(int m, int n, const double *A, const double *b, double *ret_x);

/* The same for nrhs right-hand sides at once: B is m x nrhs, X gets n x nrhs (row-major). */
int wim_la_lstsq_multi(int m, int n, int nrhs, const double *A, const double *B, double *ret_X);

/* Thin SVD A = U S V^T of A (m x n): singular values descending into ret_s (min(m, n)) and, if
 * ret_u is not NULL, the left singular vectors in the columns of ret_u (m x min(m, n)). */
int wim_la_svd_left(int m, int n, const double *A, double *ret_s, double *ret_u);

/* C = A (m x k) * B (k x n). */
void wim_la_mul(int m, int k, int n, const double *A, const double *B, double *ret_C);

#endif
