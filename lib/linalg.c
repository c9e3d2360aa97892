/* linalg.c: LAPACKE wrappers (eigenproblems, solves, least squares) used by the models and
 * the correction stage. Work arrays are allocated here, never on a per-sample path. */
#include "wim/linalg.h"

#include <errno.h>
#include <lapacke.h>
#include <stdlib.h>
#include <string.h>

int wim_la_sym_eig(int n, const double *K, const double *M, double *ret_w, double *ret_v)
{
	double *a = malloc(sizeof(double) * (size_t)n * n), *b = malloc(sizeof(double) * (size_t)n * n);
	int r = -ENOMEM;
	if (!a || !b)
		goto out;
	memcpy(a, K, sizeof(double) * (size_t)n * n);
	memcpy(b, M, sizeof(double) * (size_t)n * n);
	lapack_int info = LAPACKE_dsygv(LAPACK_ROW_MAJOR, 1, ret_v ? 'V' : 'N', 'U', n, a, n, b, n, ret_w);
	if (info != 0) {
		r = -EDOM;
		goto out;
	}
	if (ret_v)
		memcpy(ret_v, a, sizeof(double) * (size_t)n * n);
	r = 0;
out:
	free(a);
	free(b);
	return r;
}

int wim_la_eig(int n, const double *A, double complex *ret_lambda, double complex *ret_v)
{
	size_t nn = (size_t)n * n;
	double *a = malloc(sizeof(double) * nn), *wr = malloc(sizeof(double) * n),
	       *wi = malloc(sizeof(double) * n), *vr = malloc(sizeof(double) * nn);
	int r = -ENOMEM;
	if (!a || !wr || !wi || !vr)
		goto out;
	memcpy(a, A, sizeof(double) * nn);
	lapack_int info =
		LAPACKE_dgeev(LAPACK_ROW_MAJOR, 'N', ret_v ? 'V' : 'N', n, a, n, wr, wi, NULL, n, vr, n);
	if (info != 0) {
		r = -EDOM;
		goto out;
	}
	for (int j = 0; j < n; j++) {
		ret_lambda[j] = wr[j] + I * wi[j];
		if (!ret_v)
			continue;
		if (wi[j] == 0.0) {
			for (int i = 0; i < n; i++)
				ret_v[(size_t)i * n + j] = vr[(size_t)i * n + j];
		} else if (j + 1 < n) {
			/* conjugate pair stored as real and imaginary columns */
			for (int i = 0; i < n; i++) {
				double re = vr[(size_t)i * n + j], im = vr[(size_t)i * n + j + 1];
				ret_v[(size_t)i * n + j] = re + I * im;
				ret_v[(size_t)i * n + j + 1] = re - I * im;
			}
			ret_lambda[j + 1] = wr[j + 1] + I * wi[j + 1];
			j++;
		}
	}
	r = 0;
out:
	free(a);
	free(wr);
	free(wi);
	free(vr);
	return r;
}

int wim_la_solve(int n, int nrhs, const double *A, const double *B, double *ret_X)
{
	double *a = malloc(sizeof(double) * (size_t)n * n);
	double *x = malloc(sizeof(double) * (size_t)n * nrhs);
	lapack_int *ipiv = malloc(sizeof(lapack_int) * n);
	int r = -ENOMEM;
	if (!a || !x || !ipiv)
		goto out;
	memcpy(a, A, sizeof(double) * (size_t)n * n);
	memcpy(x, B, sizeof(double) * (size_t)n * nrhs);
	r = LAPACKE_dgesv(LAPACK_ROW_MAJOR, n, nrhs, a, n, ipiv, x, nrhs) == 0 ? 0 : -EDOM;
	if (!r)
		memcpy(ret_X, x, sizeof(double) * (size_t)n * nrhs);
out:
	free(a);
	free(x);
	free(ipiv);
	return r;
}

int wim_la_zsolve(int n, int nrhs, const double complex *A, const double complex *B, double complex *ret_X)
{
	lapack_complex_double *a = malloc(sizeof(*a) * (size_t)n * n);
	lapack_complex_double *x = malloc(sizeof(*x) * (size_t)n * nrhs);
	lapack_int *ipiv = malloc(sizeof(lapack_int) * n);
	int r = -ENOMEM;
	if (!a || !x || !ipiv)
		goto out;
	memcpy(a, A, sizeof(*a) * (size_t)n * n);
	memcpy(x, B, sizeof(*x) * (size_t)n * nrhs);
	r = LAPACKE_zgesv(LAPACK_ROW_MAJOR, n, nrhs, a, n, ipiv, x, nrhs) == 0 ? 0 : -EDOM;
	if (!r)
		memcpy(ret_X, x, sizeof(*x) * (size_t)n * nrhs);
out:
	free(a);
	free(x);
	free(ipiv);
	return r;
}

int wim_la_zinv(int n, const double complex *A, double complex *ret_inv)
{
	double complex *eye = calloc((size_t)n * n, sizeof(*eye));
	if (!eye)
		return -ENOMEM;
	for (int i = 0; i < n; i++)
		eye[(size_t)i * n + i] = 1.0;
	int r = wim_la_zsolve(n, n, A, eye, ret_inv);
	free(eye);
	return r;
}

int wim_la_lstsq(int m, int n, const double *A, const double *b, double *ret_x)
{
	if (m < n)
		return -EINVAL;
	double *a = malloc(sizeof(double) * (size_t)m * n), *x = malloc(sizeof(double) * m);
	int r = -ENOMEM;
	if (!a || !x)
		goto out;
	memcpy(a, A, sizeof(double) * (size_t)m * n);
	memcpy(x, b, sizeof(double) * m);
	r = LAPACKE_dgels(LAPACK_ROW_MAJOR, 'N', m, n, 1, a, n, x, 1) == 0 ? 0 : -EDOM;
	if (!r)
		memcpy(ret_x, x, sizeof(double) * n);
out:
	free(a);
	free(x);
	return r;
}

int wim_la_lstsq_multi(int m, int n, int nrhs, const double *A, const double *B, double *ret_X)
{
	if (m < n || nrhs < 1)
		return -EINVAL;
	double *a = malloc(sizeof(double) * (size_t)m * n), *x = malloc(sizeof(double) * (size_t)m * nrhs);
	int r = -ENOMEM;
	if (!a || !x)
		goto out;
	memcpy(a, A, sizeof(double) * (size_t)m * n);
	memcpy(x, B, sizeof(double) * (size_t)m * nrhs);
	r = LAPACKE_dgels(LAPACK_ROW_MAJOR, 'N', m, n, nrhs, a, n, x, nrhs) == 0 ? 0 : -EDOM;
	if (!r)
		memcpy(ret_X, x, sizeof(double) * (size_t)n * nrhs);
out:
	free(a);
	free(x);
	return r;
}

int wim_la_svd_left(int m, int n, const double *A, double *ret_s, double *ret_u)
{
	int k = m < n ? m : n;
	if (k < 1)
		return -EINVAL;
	double *a = malloc(sizeof(double) * (size_t)m * n), *u = malloc(sizeof(double) * (size_t)m * k);
	double *s = malloc(sizeof(double) * (size_t)k), *superb = malloc(sizeof(double) * (size_t)k);
	int r = -ENOMEM;
	if (!a || !u || !s || !superb)
		goto out;
	memcpy(a, A, sizeof(double) * (size_t)m * n);
	lapack_int info = LAPACKE_dgesvd(LAPACK_ROW_MAJOR, ret_u ? 'S' : 'N', 'N', m, n, a, n, s, u, k, NULL,
					 1, superb);
	if (info != 0) {
		r = -EDOM;
		goto out;
	}
	memcpy(ret_s, s, sizeof(double) * (size_t)k);
	if (ret_u)
		memcpy(ret_u, u, sizeof(double) * (size_t)m * k);
	r = 0;
out:
	free(a);
	free(u);
	free(s);
	free(superb);
	return r;
}

void wim_la_mul(int m, int k, int n, const double *A, const double *B, double *ret_C)
{
	for (int i = 0; i < m; i++)
		for (int j = 0; j < n; j++) {
			double s = 0;
			for (int l = 0; l < k; l++)
				s += A[(size_t)i * k + l] * B[(size_t)l * n + j];
			ret_C[(size_t)i * n + j] = s;
		}
}
