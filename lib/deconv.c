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

/* The bins are solved in blocks of DC_KB, each quantity of a block held as a vector of its DC_KB
 * real parts and one of its imaginary parts (GCC's vector extension; two doubles are SSE2's and
 * NEON's width, and took fewer instructions than four or eight): the small per-bin solve runs
 * across the bins of a block, the same operations in the same order per bin as a scalar solve
 * would do, so the result does not depend on it. */
#define DC_KB 2
#define DC_ALIGN (DC_KB * sizeof(double))
typedef double dc_vec __attribute__((vector_size(DC_KB * sizeof(double))));

/* z = re + i im, exactly (C11 lays a complex out as its two parts; CMPLX is not in every
 * compiler's complex.h) */
static inline void set_complex(fftw_complex *z, double re, double im)
{
	double *p = (double *)z;
	p[0] = re;
	p[1] = im;
}

/* a block's first nq bins (re + i im) · scale into z; a full block's loop has a constant count */
static inline void store_block(fftw_complex *z, dc_vec re, dc_vec im, double scale, int nq)
{
	if (nq == DC_KB)
		for (int q = 0; q < DC_KB; q++)
			set_complex(&z[q], re[q] * scale, im[q] * scale);
	else
		for (int q = 0; q < nq; q++)
			set_complex(&z[q], re[q] * scale, im[q] * scale);
}

struct wim_deconv {
	int n, nb, n_out, n_lam, n_in;
	int kmax; /* bins solved; above, the loads and the model's outputs are zero */
	int n_blk; /* blocks of DC_KB bins covering kmax; a padding bin has H = Y = 0 */
	double inv_n; /* 1/n, exact (n a power of two): a product, not a division, per bin */
	dc_vec *Hs; /* the model's frequency responses: block b, output o, input in at
		     * ((b · n_out + o) · n_in + in) · 2 (real parts, then imaginary) */
	dc_vec *Ys; /* the outputs' spectra: block b, output o at (b · n_out + o) · 2 */
	dc_vec *reg; /* per block λ|D₂|² of the second difference at its bins */
	dc_vec *wt; /* per block Parseval's weights: the half spectrum's inner bins stand for two */
	double *buf;
	fftw_complex *R; /* n_out × nb, times 1/n: what the last solve's loads leave of the outputs'
			  * spectra (above kmax the outputs' own, set with them) */
	fftw_complex *P; /* nb */
	fftw_complex *S; /* n_lam × nb, times 1/n: the loads' spectra */
	fftw_complex *S_best; /* n_lam × nb: a track search's best loads so far */
	fftw_plan fwd, inv;
	/* the band-limited residual's inverse at n / dec samples (every dec-th sample exactly: the
	 * solved bins are all below that transform's Nyquist bin) */
	int dec, n_dec;
	fftw_complex *P_dec;
	double *buf_dec;
	fftw_plan inv_dec;
	int have_run;
	int have_high;
	double misfit_high; /* the outputs' energy above kmax: unexplained by any loads */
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
	d->inv_n = 1.0 / n;
	/* the bins solved: up to f_max_hz (0: all); the loads' spectra are zero above */
	d->kmax = d->nb;
	if (f_max_hz > 0 && f_max_hz * n / r->rate_hz + 1 < d->nb)
		d->kmax = (int)ceil(f_max_hz * n / r->rate_hz) + 1;
	d->n_blk = (d->kmax + DC_KB - 1) / DC_KB;
	d->n_out = r->n_out;
	d->n_lam = r->n_lamellae;
	d->n_in = ni;
	size_t nbins = (size_t)d->n_blk * DC_KB;
	d->Hs = aligned_alloc(DC_ALIGN, sizeof(dc_vec) * 2 * (size_t)d->n_blk * r->n_out * ni);
	d->Ys = aligned_alloc(DC_ALIGN, sizeof(dc_vec) * 2 * (size_t)d->n_blk * r->n_out);
	d->reg = aligned_alloc(DC_ALIGN, sizeof(dc_vec) * (size_t)d->n_blk);
	d->wt = aligned_alloc(DC_ALIGN, sizeof(dc_vec) * (size_t)d->n_blk);
	d->buf = fftw_malloc(sizeof(double) * (size_t)n);
	d->P = fftw_malloc(sizeof(fftw_complex) * (size_t)d->nb);
	d->S = fftw_malloc(sizeof(fftw_complex) * (size_t)r->n_lamellae * d->nb);
	d->R = fftw_malloc(sizeof(fftw_complex) * (size_t)r->n_out * d->nb);
	d->S_best = fftw_malloc(sizeof(fftw_complex) * (size_t)r->n_lamellae * d->nb);
	for (d->dec = 1; 2 * (d->kmax - 1) < n / (2 * d->dec) && n / (2 * d->dec) >= 64;)
		d->dec *= 2;
	d->n_dec = n / d->dec;
	d->P_dec = fftw_malloc(sizeof(fftw_complex) * (size_t)(d->n_dec / 2 + 1));
	d->buf_dec = fftw_malloc(sizeof(double) * (size_t)d->n_dec);
	if (!d->S_best || !d->P_dec || !d->buf_dec || !d->Hs || !d->Ys || !d->reg || !d->wt || !d->buf ||
	    !d->R || !d->P || !d->S) {
		wim_deconv_free(d);
		return -ENOMEM;
	}
	/* the bins above kmax stay zero, and so do the padding bins' responses and outputs */
	memset(d->S, 0, sizeof(fftw_complex) * (size_t)r->n_lamellae * d->nb);
	memset(d->S_best, 0, sizeof(fftw_complex) * (size_t)r->n_lamellae * d->nb);
	memset(d->Hs, 0, sizeof(dc_vec) * 2 * (size_t)d->n_blk * r->n_out * ni);
	memset(d->Ys, 0, sizeof(dc_vec) * 2 * (size_t)d->n_blk * r->n_out);
	d->fwd = fftw_plan_dft_r2c_1d(n, d->buf, d->P, FFTW_ESTIMATE);
	d->inv = fftw_plan_dft_c2r_1d(n, d->P, d->buf, FFTW_ESTIMATE);
	d->inv_dec = fftw_plan_dft_c2r_1d(d->n_dec, d->P_dec, d->buf_dec, FFTW_ESTIMATE);
	if (!d->fwd || !d->inv || !d->inv_dec) {
		wim_deconv_free(d);
		return -ENOMEM;
	}
	/* the rational model's own frequency response at the bins (a window is one period of a
	 * periodic signal to the deconvolution; no truncated impulse response) */
	for (int k = 0; k < (int)nbins; k++) {
		double sn = sin(M_PI * k / n);
		d->reg[k / DC_KB][k % DC_KB] = lambda * (16 * sn * sn * sn * sn);
		d->wt[k / DC_KB][k % DC_KB] = k >= d->kmax ? 0 : k == 0 || 2 * k == n ? 1 : 2;
		if (k >= d->kmax)
			continue;
		double complex zi = cexp(-I * 2 * M_PI * k / n), sec[WIM_RESP_MAX_MODES];
		for (int m = 0; m < r->n_modes; m++) {
			double a1, a2;
			wim_response_section(r, m, &a1, &a2);
			sec[m] = WIM_RESP_SECTION_GAIN / (1 + a1 * zi + a2 * zi * zi);
		}
		int b = k / DC_KB, q = k % DC_KB;
		for (int o = 0; o < r->n_out; o++)
			for (int in = 0; in < ni; in++) {
				const double *c = r->coef + ((size_t)o * ni + in) * per;
				double complex h = c[0];
				for (int m = 0; m < r->n_modes; m++)
					h += sec[m] * (c[1 + 2 * m] + c[2 + 2 * m] * zi);
				dc_vec *hs = d->Hs + (((size_t)b * r->n_out + o) * ni + in) * 2;
				hs[0][q] = creal(h);
				hs[1][q] = cimag(h);
			}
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
	if (d->inv_dec)
		fftw_destroy_plan(d->inv_dec);
	fftw_free(d->P_dec);
	fftw_free(d->buf_dec);
	free(d->Hs);
	free(d->Ys);
	free(d->reg);
	free(d->wt);
	fftw_free(d->buf);
	fftw_free(d->P);
	fftw_free(d->S);
	fftw_free(d->R);
	fftw_free(d->S_best);
	free(d);
}

/* a half spectrum (nb bins, times 1/n) back in time: the n samples in buf */
static const double *to_time(struct wim_deconv *d, const fftw_complex *spectrum)
{
	memcpy(d->P, spectrum, sizeof(fftw_complex) * (size_t)d->nb);
	fftw_execute_dft_c2r(d->inv, d->P, d->buf);
	return d->buf;
}

void wim_deconv_set_outputs(struct wim_deconv *d, const double *y)
{
	int n = d->n, nb = d->nb;
	for (int o = 0; o < d->n_out; o++) {
		fftw_complex *R = d->R + (size_t)o * nb;
		memcpy(d->buf, y + (size_t)o * n, sizeof(double) * (size_t)n);
		fftw_execute_dft_r2c(d->fwd, d->buf, R);
		for (int k = 0; k < d->kmax; k++) {
			dc_vec *ys = d->Ys + ((size_t)(k / DC_KB) * d->n_out + o) * 2;
			ys[0][k % DC_KB] = creal(R[k]);
			ys[1][k % DC_KB] = cimag(R[k]);
		}
		for (int k = d->kmax; k < nb; k++)
			R[k] *= d->inv_n;
	}
	d->have_run = d->have_high = 0;
}

int wim_deconv_run(struct wim_deconv *d, const double (*mom)[WIM_RESP_POWERS], const double *y, double *p,
		   double *ret_misfit)
{
	wim_deconv_set_outputs(d, y);
	return wim_deconv_solve(d, mom, p, ret_misfit);
}

/* One block of bins: p = (HᴴH + λ|D₂|² + ε)⁻¹ Hᴴ y per bin, H the outputs' response to each
 * lamella's tyres (its five inputs weighted by their moments); Cholesky of the small Hermitian
 * matrix. Writes the block's loads and residuals (times 1/n, for the inverse FFT) where
 * below kmax and returns the block's misfit energies per bin in *ret_e. Every dc_vec operation
 * is one across the block's bins. */
static void solve_block(struct wim_deconv *d, int blk, const dc_vec (*mv)[WIM_RESP_POWERS], dc_vec *ret_e)
{
	const int no = d->n_out, nl = d->n_lam, ni = d->n_in, nb = d->nb, k0 = blk * DC_KB;
	const dc_vec *H = d->Hs + (size_t)blk * no * ni * 2, *Y = d->Ys + (size_t)blk * no * 2;
	dc_vec hr[WIM_RESP_MAX_OUT][WIM_MAX_LAMELLAE], hi[WIM_RESP_MAX_OUT][WIM_MAX_LAMELLAE];
	dc_vec lr[WIM_MAX_LAMELLAE][WIM_MAX_LAMELLAE], li[WIM_MAX_LAMELLAE][WIM_MAX_LAMELLAE];
	dc_vec br[WIM_MAX_LAMELLAE], bi[WIM_MAX_LAMELLAE], norm = { 0 };
	for (int o = 0; o < no; o++)
		for (int j = 0; j < nl; j++) {
			const dc_vec *h = H + ((size_t)o * ni + j * WIM_RESP_POWERS) * 2;
			dc_vec ar = { 0 }, ai = { 0 };
#pragma GCC unroll 5
			for (int x = 0; x < WIM_RESP_POWERS; x++) {
				ar += mv[j][x] * h[2 * x];
				ai += mv[j][x] * h[2 * x + 1];
			}
			hr[o][j] = ar;
			hi[o][j] = ai;
			norm += ar * ar + ai * ai;
		}
	/* b = Hᴴ y; the lower triangle of A = HᴴH (+ the regularisation on the diagonal) */
	for (int j = 0; j < nl; j++) {
		dc_vec sr = { 0 }, si = { 0 };
		for (int o = 0; o < no; o++) {
			sr += hr[o][j] * Y[2 * o] + hi[o][j] * Y[2 * o + 1];
			si += hr[o][j] * Y[2 * o + 1] - hi[o][j] * Y[2 * o];
		}
		br[j] = sr;
		bi[j] = si;
		for (int jj = 0; jj < j; jj++) {
			dc_vec gr = { 0 }, gi = { 0 };
			for (int o = 0; o < no; o++) {
				gr += hr[o][j] * hr[o][jj] + hi[o][j] * hi[o][jj];
				gi += hr[o][j] * hi[o][jj] - hi[o][j] * hr[o][jj];
			}
			lr[j][jj] = gr;
			li[j][jj] = gi;
		}
		dc_vec gd = { 0 }; /* the diagonal: real */
		for (int o = 0; o < no; o++)
			gd += hr[o][j] * hr[o][j] + hi[o][j] * hi[o][j];
		lr[j][j] = gd + (d->reg[blk] + 1e-9 * norm + 1e-300);
	}
	/* A = L Lᴴ (lower, in place; the diagonal real) */
	for (int j = 0; j < nl; j++) {
		dc_vec dg = lr[j][j];
		for (int c = 0; c < j; c++)
			dg -= lr[j][c] * lr[j][c] + li[j][c] * li[j][c];
		for (int q = 0; q < DC_KB; q++)
			dg[q] = sqrt(dg[q] > 0 ? dg[q] : 1e-300);
		lr[j][j] = dg;
		for (int r = j + 1; r < nl; r++) {
			dc_vec vr = lr[r][j], vi = li[r][j];
			for (int c = 0; c < j; c++) {
				vr -= lr[r][c] * lr[j][c] + li[r][c] * li[j][c];
				vi -= li[r][c] * lr[j][c] - lr[r][c] * li[j][c];
			}
			lr[r][j] = vr / dg;
			li[r][j] = vi / dg;
		}
	}
	/* L Lᴴ x = b: forward, then back (x in b) */
	for (int j = 0; j < nl; j++) {
		dc_vec vr = br[j], vi = bi[j];
		for (int c = 0; c < j; c++) {
			vr -= lr[j][c] * br[c] - li[j][c] * bi[c];
			vi -= lr[j][c] * bi[c] + li[j][c] * br[c];
		}
		br[j] = vr / lr[j][j];
		bi[j] = vi / lr[j][j];
	}
	for (int j = nl - 1; j >= 0; j--) {
		dc_vec vr = br[j], vi = bi[j];
		for (int c = j + 1; c < nl; c++) {
			vr -= lr[c][j] * br[c] + li[c][j] * bi[c];
			vi -= lr[c][j] * bi[c] - li[c][j] * br[c];
		}
		br[j] = vr / lr[j][j];
		bi[j] = vi / lr[j][j];
	}
	/* the model's outputs for these loads and what they leave unexplained */
	const int nq = d->kmax - k0 < DC_KB ? d->kmax - k0 : DC_KB;
	dc_vec e = { 0 };
	for (int o = 0; o < no; o++) {
		dc_vec mr = { 0 }, mi = { 0 };
		for (int j = 0; j < nl; j++) {
			mr += hr[o][j] * br[j] - hi[o][j] * bi[j];
			mi += hr[o][j] * bi[j] + hi[o][j] * br[j];
		}
		const dc_vec rr = Y[2 * o] - mr, ri = Y[2 * o + 1] - mi;
		e += rr * rr + ri * ri;
		store_block(d->R + (size_t)o * nb + k0, rr, ri, d->inv_n, nq);
	}
	for (int j = 0; j < nl; j++)
		store_block(d->S + (size_t)j * nb + k0, br[j], bi[j], d->inv_n, nq);
	*ret_e = e;
}

int wim_deconv_solve(struct wim_deconv *d, const double (*mom)[WIM_RESP_POWERS], double *p,
		     double *ret_misfit)
{
	int n = d->n, nb = d->nb, nl = d->n_lam;
	if (ret_misfit && !d->have_high) {
		/* Parseval: the half spectrum's inner bins stand for two */
		d->misfit_high = 0;
		for (int k = d->kmax; k < nb; k++) {
			double e = 0;
			for (int o = 0; o < d->n_out; o++) {
				double complex r = d->R[(size_t)o * nb + k];
				e += creal(r * conj(r));
			}
			d->misfit_high += (2 * k == n ? 1 : 2) * e * n;
		}
		d->have_high = 1;
	}
	double misfit = d->misfit_high;
	dc_vec mv[WIM_MAX_LAMELLAE][WIM_RESP_POWERS]; /* the moments in every lane */
	for (int j = 0; j < nl; j++)
		for (int x = 0; x < WIM_RESP_POWERS; x++)
			for (int q = 0; q < DC_KB; q++)
				mv[j][x][q] = mom[j][x];
	for (int blk = 0; blk < d->n_blk; blk++) {
		dc_vec e;
		solve_block(d, blk, (const dc_vec(*)[WIM_RESP_POWERS])mv, &e);
		for (int q = 0; q < DC_KB; q++)
			misfit += d->wt[blk][q] * e[q] / n;
	}
	if (ret_misfit)
		*ret_misfit = misfit;
	d->have_run = 1;
	for (int j = 0; p && j < nl; j++)
		memcpy(p + (size_t)j * n, to_time(d, d->S + (size_t)j * nb), sizeof(double) * (size_t)n);
	return 0;
}

double wim_deconv_misfit(struct wim_deconv *d, int i0, int i1)
{
	if (!d->have_run || i0 < 0 || i1 > d->n || i1 <= i0)
		return NAN;
	double e = 0;
	for (int o = 0; o < d->n_out; o++) {
		const double *r = to_time(d, d->R + (size_t)o * d->nb);
		for (int i = i0; i < i1; i++)
			e += r[i] * r[i];
	}
	return e;
}

double wim_deconv_misfit_band(struct wim_deconv *d, int i0, int i1)
{
	if (!d->have_run || i0 < 0 || i1 > d->n || i1 <= i0)
		return NAN;
	int nd = d->n_dec, dec = d->dec;
	double e = 0;
	for (int o = 0; o < d->n_out; o++) {
		memcpy(d->P_dec, d->R + (size_t)o * d->nb, sizeof(fftw_complex) * (size_t)d->kmax);
		memset(d->P_dec + d->kmax, 0, sizeof(fftw_complex) * (size_t)(nd / 2 + 1 - d->kmax));
		fftw_execute_dft_c2r(d->inv_dec, d->P_dec, d->buf_dec);
		for (int i = (i0 + dec - 1) / dec; i * dec < i1; i++)
			e += d->buf_dec[i] * d->buf_dec[i];
	}
	return e * dec;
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

/* The track search: misfits on a grid of DC_TRACK_GRID half-tracks over the range, then up to
 * DC_TRACK_STEPS steps to the vertex of the parabola through the best and its neighbours (at an
 * end of the range, the two next to it: a car's least lies between the lower end and the grid's
 * middle). The misfit has one minimum over the range for 453 of 455 fast axles of the
 * benchmark's road B (a grid of 36), near it sharp and often lopsided. On both of the
 * benchmark's roads and two more seeds each, as good as a golden-section search to 1 cm (the
 * vehicles within 1 % of their speed: -0.3 to +0.6 points of 550-590 per capture), in 5.0
 * solves per axle instead of 11. */
#define DC_TRACK_GRID 3
#define DC_TRACK_STEPS 3

/* the band's misfit over [lo, hi) of the loads for two tyres at s_c ± half_s; the loads' spectra
 * are kept in S_best where they are the search's best so far (*best its misfit, *best_half its
 * half-track) */
static double two_tyres(struct wim_deconv *d, double s_c, double half_s, int lo, int hi, double *best,
			double *best_half)
{
	double mom[WIM_MAX_LAMELLAE][WIM_RESP_POWERS];
	wim_deconv_two_tyres_moments(d->n_lam, s_c - half_s, s_c + half_s, mom);
	wim_deconv_solve(d, (const double(*)[WIM_RESP_POWERS])mom, NULL, NULL);
	double f = wim_deconv_misfit_band(d, lo, hi);
	if (isnan(*best_half) || f < *best) {
		*best = f;
		*best_half = half_s;
		for (int j = 0; j < d->n_lam; j++) /* above kmax both stay zero */
			memcpy(d->S_best + (size_t)j * d->nb, d->S + (size_t)j * d->nb,
			       sizeof(fftw_complex) * (size_t)d->kmax);
	}
	return f;
}

double wim_deconv_band_share(const struct wim_deconv *d)
{
	return (2.0 * d->kmax - 1) / d->n;
}

double wim_deconv_track(struct wim_deconv *d, double s_c, double half_min_s, double half_max_s, double tol_s,
			int lo, int hi, double *p, double *ret_misfit)
{
	double xs[DC_TRACK_GRID + DC_TRACK_STEPS], fs[DC_TRACK_GRID + DC_TRACK_STEPS], best = NAN, half = NAN;
	int nx = 0;
	for (; nx < DC_TRACK_GRID; nx++) {
		xs[nx] = half_min_s + (half_max_s - half_min_s) * nx / (DC_TRACK_GRID - 1);
		fs[nx] = two_tyres(d, s_c, xs[nx], lo, hi, &best, &half);
	}
	for (int step = 0; step < DC_TRACK_STEPS; step++) {
		/* the points in order of half-track; the best with its neighbour on each side, or
		 * at an end of the range with the two next to it */
		int ord[DC_TRACK_GRID + DC_TRACK_STEPS], ib = 0;
		for (int i = 0; i < nx; i++) {
			int k = i;
			for (; k > 0 && xs[ord[k - 1]] > xs[i]; k--)
				ord[k] = ord[k - 1];
			ord[k] = i;
		}
		for (int k = 1; k < nx; k++)
			if (fs[ord[k]] < fs[ord[ib]])
				ib = k;
		ib = ib < 1 ? 1 : ib > nx - 2 ? nx - 2 : ib;
		double x0 = xs[ord[ib - 1]], x1 = xs[ord[ib]], x2 = xs[ord[ib + 1]];
		double d01 = (fs[ord[ib]] - fs[ord[ib - 1]]) / (x1 - x0),
		       d12 = (fs[ord[ib + 1]] - fs[ord[ib]]) / (x2 - x1);
		double curv = (d12 - d01) / (x2 - x0);
		if (!(curv > 0)) /* no minimum of a parabola there */
			break;
		double xv = 0.5 * (x0 + x1) - d01 / (2 * curv);
		xv = xv < half_min_s ? half_min_s : xv > half_max_s ? half_max_s : xv;
		double near = INFINITY;
		for (int i = 0; i < nx; i++)
			near = fmin(near, fabs(xs[i] - xv));
		if (near < 0.3 * tol_s) /* there already, to the tolerance */
			break;
		xs[nx] = xv;
		fs[nx] = two_tyres(d, s_c, xv, lo, hi, &best, &half);
		nx++;
	}
	/* the best misfit's loads, solved already */
	for (int j = 0; p && j < d->n_lam; j++)
		memcpy(p + (size_t)j * d->n, to_time(d, d->S_best + (size_t)j * d->nb),
		       sizeof(double) * (size_t)d->n);
	if (ret_misfit)
		*ret_misfit = best;
	return half;
}
