/* deconv.c: the joint response's regularised inverse (wim/response.h): the lamella loads that
 * explain a window of bearing forces, by a stationary deconvolution per frequency bin for given
 * places of the tyres, its misfit over a stretch, and the search for an axle's track. */
#include <complex.h>
#include <errno.h>
#include <fftw3.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "wim/response.h"

struct wim_deconv {
	int n, nb, n_out, n_lam;
	double lambda;
	fftw_complex *H; /* H[(k · n_out + o) · n_in + in]: the model's frequency responses, bin-major
			  * (a bin's solve reads them in a row) */
	double *d2; /* per bin |D₂|² of the second difference */
	double *buf;
	double *y; /* n_out × n: the outputs set */
	fftw_complex *Y; /* n_out × nb: their spectra */
	fftw_complex *P; /* nb */
	fftw_complex *S; /* n_lam × nb: the loads' spectra */
	fftw_complex *M; /* n_out × nb: the model's outputs for them (the last run's) */
	fftw_plan fwd, inv;
	int have_run;
	int kmax; /* bins solved; above, the loads and the model's outputs are zero */
	double misfit_high; /* the outputs' energy above kmax (set with them): unexplained by any loads */
};

int wim_deconv_create(const struct wim_response *r, int n, double lambda, double f_max_hz,
		      struct wim_deconv **ret)
{
	if (n < 256 || n > 65536 || (n & (n - 1)) || !(lambda >= 0) || !(f_max_hz >= 0))
		return -EINVAL;
	struct wim_deconv *d = calloc(1, sizeof(*d));
	if (!d)
		return -ENOMEM;
	int ni = wim_response_n_in(r), per = wim_response_per_input(r);
	d->n = n;
	d->nb = n / 2 + 1;
	/* the bins solved: up to f_max_hz (0: all); the loads' spectra are zero above */
	d->kmax = d->nb;
	if (f_max_hz > 0 && f_max_hz * n / r->rate_hz + 1 < d->nb)
		d->kmax = (int)ceil(f_max_hz * n / r->rate_hz) + 1;
	d->n_out = r->n_out;
	d->n_lam = r->n_lamellae;
	d->lambda = lambda;
	d->H = fftw_malloc(sizeof(fftw_complex) * (size_t)r->n_out * ni * d->nb);
	d->d2 = malloc(sizeof(double) * (size_t)d->nb);
	d->buf = fftw_malloc(sizeof(double) * (size_t)n);
	d->y = malloc(sizeof(double) * (size_t)r->n_out * n);
	d->Y = fftw_malloc(sizeof(fftw_complex) * (size_t)r->n_out * d->nb);
	d->P = fftw_malloc(sizeof(fftw_complex) * (size_t)d->nb);
	d->S = fftw_malloc(sizeof(fftw_complex) * (size_t)r->n_lamellae * d->nb);
	d->M = fftw_malloc(sizeof(fftw_complex) * (size_t)r->n_out * d->nb);
	if (d->S && d->M) { /* the bins above kmax stay zero */
		memset(d->S, 0, sizeof(fftw_complex) * (size_t)r->n_lamellae * d->nb);
		memset(d->M, 0, sizeof(fftw_complex) * (size_t)r->n_out * d->nb);
	}
	if (!d->H || !d->d2 || !d->buf || !d->y || !d->Y || !d->P || !d->S || !d->M) {
		wim_deconv_free(d);
		return -ENOMEM;
	}
	d->fwd = fftw_plan_dft_r2c_1d(n, d->buf, d->P, FFTW_ESTIMATE);
	d->inv = fftw_plan_dft_c2r_1d(n, d->P, d->buf, FFTW_ESTIMATE);
	if (!d->fwd || !d->inv) {
		wim_deconv_free(d);
		return -ENOMEM;
	}
	/* the rational model's own frequency response at the bins (a window is one period of a
	 * periodic signal to the deconvolution; no truncated impulse response) */
	for (int k = 0; k < d->nb; k++) {
		double complex zi = cexp(-I * 2 * M_PI * k / n), sec[WIM_RESP_MAX_MODES];
		for (int m = 0; m < r->n_modes; m++) {
			double a1, a2;
			wim_response_section(r, m, &a1, &a2);
			sec[m] = WIM_RESP_SECTION_GAIN / (1 + a1 * zi + a2 * zi * zi);
		}
		for (int o = 0; o < r->n_out; o++)
			for (int in = 0; in < ni; in++) {
				const double *b = r->coef + ((size_t)o * ni + in) * per;
				double complex h = b[0];
				for (int m = 0; m < r->n_modes; m++)
					h += sec[m] * (b[1 + 2 * m] + b[2 + 2 * m] * zi);
				d->H[((size_t)k * r->n_out + o) * ni + in] = h;
			}
		double sn = sin(M_PI * k / n);
		d->d2[k] = 16 * sn * sn * sn * sn;
	}
	*ret = d;
	return 0;
}

void wim_deconv_free(struct wim_deconv *d)
{
	if (!d)
		return;
	if (d->fwd)
		fftw_destroy_plan(d->fwd);
	if (d->inv)
		fftw_destroy_plan(d->inv);
	fftw_free(d->H);
	free(d->d2);
	fftw_free(d->buf);
	free(d->y);
	fftw_free(d->Y);
	fftw_free(d->P);
	fftw_free(d->S);
	fftw_free(d->M);
	free(d);
}

void wim_deconv_set_outputs(struct wim_deconv *d, const double *y)
{
	int n = d->n, nb = d->nb;
	memcpy(d->y, y, sizeof(double) * (size_t)d->n_out * n);
	for (int o = 0; o < d->n_out; o++) {
		memcpy(d->buf, y + (size_t)o * n, sizeof(double) * (size_t)n);
		fftw_execute_dft_r2c(d->fwd, d->buf, d->Y + (size_t)o * nb);
	}
	/* Parseval: the half spectrum's inner bins stand for two */
	d->misfit_high = 0;
	for (int k = d->kmax; k < nb; k++) {
		double e = 0;
		for (int o = 0; o < d->n_out; o++) {
			double complex r = d->Y[(size_t)o * nb + k];
			e += creal(r * conj(r));
		}
		d->misfit_high += (2 * k == n ? 1 : 2) * e / n;
	}
	d->have_run = 0;
}

int wim_deconv_run(struct wim_deconv *d, const double (*mom)[WIM_RESP_POWERS], const double *y, double *p,
		   double *ret_misfit)
{
	wim_deconv_set_outputs(d, y);
	return wim_deconv_solve(d, mom, p, ret_misfit);
}

int wim_deconv_solve(struct wim_deconv *d, const double (*mom)[WIM_RESP_POWERS], double *p,
		     double *ret_misfit)
{
	double misfit = d->misfit_high;
	int n = d->n, nb = d->nb, no = d->n_out, nl = d->n_lam, ni = WIM_RESP_POWERS * nl;
	/* per bin: p = (HᴴH + λ|D₂|² + ε)⁻¹ Hᴴ y, H the outputs' response to each lamella's tyres
	 * (its five inputs weighted by their moments); Cholesky of the small Hermitian matrix. Above
	 * kmax the loads are zero and the outputs unexplained (misfit_high). */
	for (int k = 0; k < d->kmax; k++) {
		double complex H[WIM_RESP_MAX_OUT][WIM_MAX_LAMELLAE], A[WIM_MAX_LAMELLAE][WIM_MAX_LAMELLAE],
			b[WIM_MAX_LAMELLAE];
		double norm = 0;
		for (int o = 0; o < no; o++)
			for (int j = 0; j < nl; j++) {
				const fftw_complex *h =
					d->H + ((size_t)k * no + o) * ni + j * WIM_RESP_POWERS;
				double complex acc = 0;
				for (int e = 0; e < WIM_RESP_POWERS; e++)
					acc += mom[j][e] * h[e];
				H[o][j] = acc;
				norm += creal(acc * conj(acc));
			}
		for (int j = 0; j < nl; j++) {
			double complex acc = 0;
			for (int o = 0; o < no; o++)
				acc += conj(H[o][j]) * d->Y[(size_t)o * nb + k];
			b[j] = acc;
			for (int jj = 0; jj <= j; jj++) {
				double complex g = 0;
				for (int o = 0; o < no; o++)
					g += conj(H[o][j]) * H[o][jj];
				A[j][jj] = g;
			}
			A[j][j] += d->lambda * d->d2[k] + 1e-9 * norm + 1e-300;
		}
		/* A = L Lᴴ (lower), then L Lᴴ x = b */
		for (int j = 0; j < nl; j++) {
			double dg = creal(A[j][j]);
			for (int q = 0; q < j; q++)
				dg -= creal(A[j][q] * conj(A[j][q]));
			dg = sqrt(dg > 0 ? dg : 1e-300);
			A[j][j] = dg;
			for (int r = j + 1; r < nl; r++) {
				double complex v = A[r][j];
				for (int q = 0; q < j; q++)
					v -= A[r][q] * conj(A[j][q]);
				A[r][j] = v / dg;
			}
		}
		for (int j = 0; j < nl; j++) {
			double complex v = b[j];
			for (int q = 0; q < j; q++)
				v -= A[j][q] * b[q];
			b[j] = v / creal(A[j][j]);
		}
		for (int j = nl - 1; j >= 0; j--) {
			double complex v = b[j];
			for (int q = j + 1; q < nl; q++)
				v -= conj(A[q][j]) * b[q];
			b[j] = v / creal(A[j][j]);
		}
		for (int j = 0; j < nl; j++)
			d->S[(size_t)j * nb + k] = b[j] / n;
		double e = 0;
		for (int o = 0; o < no; o++) {
			double complex mo = 0;
			for (int j = 0; j < nl; j++)
				mo += H[o][j] * b[j];
			d->M[(size_t)o * nb + k] = mo / n;
			double complex r = d->Y[(size_t)o * nb + k] - mo;
			e += creal(r * conj(r));
		}
		/* Parseval: the half spectrum's inner bins stand for two */
		misfit += (k == 0 || 2 * k == n ? 1 : 2) * e / n;
	}
	if (ret_misfit)
		*ret_misfit = misfit;
	d->have_run = 1;
	for (int j = 0; p && j < nl; j++) {
		memcpy(d->P, d->S + (size_t)j * nb, sizeof(fftw_complex) * (size_t)nb);
		fftw_execute_dft_c2r(d->inv, d->P, d->buf);
		memcpy(p + (size_t)j * n, d->buf, sizeof(double) * (size_t)n);
	}
	return 0;
}

double wim_deconv_misfit(struct wim_deconv *d, int i0, int i1)
{
	const double *y = d->y;
	if (!d->have_run || i0 < 0 || i1 > d->n || i1 <= i0)
		return NAN;
	double e = 0;
	for (int o = 0; o < d->n_out; o++) {
		memcpy(d->P, d->M + (size_t)o * d->nb, sizeof(fftw_complex) * (size_t)d->nb);
		fftw_execute_dft_c2r(d->inv, d->P, d->buf);
		for (int i = i0; i < i1; i++) {
			double r = y[(size_t)o * d->n + i] - d->buf[i];
			e += r * r;
		}
	}
	return e;
}

int wim_deconv_two_tyres_moments(int n_lamellae, double s_left, double s_right,
				 double (*mom)[WIM_RESP_POWERS])
{
	double side_s[2] = { s_left, s_right };
	int n_on = 0;
	memset(mom, 0, sizeof(*mom) * (size_t)n_lamellae);
	for (int side = 0; side < 2; side++)
		n_on += fabs(side_s[side]) <= 0.5;
	for (int side = 0; side < 2 && n_on; side++) {
		if (!(fabs(side_s[side]) <= 0.5))
			continue;
		double sk = 1;
		for (int e = 0; e < WIM_RESP_POWERS; e++, sk *= side_s[side])
			for (int j = 0; j < n_lamellae; j++)
				mom[j][e] += sk / n_on;
	}
	if (!n_on) /* the axle is not on this segment: the middle stands in */
		for (int j = 0; j < n_lamellae; j++)
			mom[j][0] = 1;
	return n_on;
}

/* the misfit over [lo, hi) of the loads for two tyres at s_c ± half_s (p NULL), or those loads */
static double two_tyres(struct wim_deconv *d, double s_c, double half_s, int lo, int hi, double *p)
{
	double mom[WIM_MAX_LAMELLAE][WIM_RESP_POWERS];
	wim_deconv_two_tyres_moments(d->n_lam, s_c - half_s, s_c + half_s, mom);
	wim_deconv_solve(d, (const double(*)[WIM_RESP_POWERS])mom, p, NULL);
	return p ? 0 : wim_deconv_misfit(d, lo, hi);
}

double wim_deconv_track(struct wim_deconv *d, double s_c, double half_min_s, double half_max_s, double tol_s,
			int lo, int hi, double *p)
{
	const double gr = 0.5 * (sqrt(5.0) - 1);
	double a = half_min_s, b = half_max_s, x1 = b - gr * (b - a), x2 = a + gr * (b - a);
	double f1 = two_tyres(d, s_c, x1, lo, hi, NULL), f2 = two_tyres(d, s_c, x2, lo, hi, NULL);
	while (b - a > tol_s) {
		if (f1 < f2) {
			b = x2;
			x2 = x1;
			f2 = f1;
			x1 = b - gr * (b - a);
			f1 = two_tyres(d, s_c, x1, lo, hi, NULL);
		} else {
			a = x1;
			x1 = x2;
			f1 = f2;
			x2 = a + gr * (b - a);
			f2 = two_tyres(d, s_c, x2, lo, hi, NULL);
		}
	}
	double half = f1 < f2 ? x1 : x2;
	two_tyres(d, s_c, half, lo, hi, p);
	return half;
}
