/* spectral.c: the spectral method of seed 000: wheel-force spectral densities of a linear
 * vehicle model on a random road, S_FF(f) = H(f) S_zz(f) H(f)^H, and their integrals (eq. 8).
 * The road matrix is used in its factored form (a shared part with PSD ρG, a private part per
 * track with (1 − ρ)G), so only two right-hand sides are solved per frequency. */
#include "wim/sim/spectral.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "wim/linalg.h"

static int ss_valid(const struct wim_veh_ss *ss)
{
	return ss && ss->nx > 0 && ss->nu > 0 && ss->ny > 0 && ss->A && ss->B0 && ss->C && ss->D0;
}

/* M = jωI − A and the input matrix B0 + jωB1 applied to a complex input vector e (nu). */
static void build_system(const struct wim_veh_ss *ss, double w, double complex *M)
{
	int nx = ss->nx;
	for (int i = 0; i < nx; i++)
		for (int j = 0; j < nx; j++)
			M[(size_t)i * nx + j] = (i == j ? I * w : 0.0) - ss->A[(size_t)i * nx + j];
}

static double complex input_gain(const double *M0, const double *M1, int cols, int row, int col, double w)
{
	double complex g = M0[(size_t)row * cols + col];
	if (M1)
		g += I * w * M1[(size_t)row * cols + col];
	return g;
}

int wim_spectral_frf(const struct wim_veh_ss *ss, double f_hz, double complex *ret_H)
{
	if (!ss_valid(ss) || !ret_H || !isfinite(f_hz))
		return -EINVAL;
	int nx = ss->nx, nu = ss->nu, ny = ss->ny;
	double w = 2.0 * M_PI * f_hz;
	int r = -ENOMEM;
	double complex *M = malloc(sizeof(*M) * (size_t)nx * nx);
	double complex *X = malloc(sizeof(*X) * (size_t)nx * nu);
	if (!M || !X)
		goto free_work;
	build_system(ss, w, M);
	for (int i = 0; i < nx; i++)
		for (int j = 0; j < nu; j++)
			X[(size_t)i * nu + j] = input_gain(ss->B0, ss->B1, nu, i, j, w);
	r = wim_la_zsolve(nx, nu, M, X, X);
	if (r)
		goto free_work;
	for (int p = 0; p < ny; p++)
		for (int j = 0; j < nu; j++) {
			double complex h = input_gain(ss->D0, ss->D1, nu, p, j, w);
			for (int q = 0; q < nx; q++)
				h += ss->C[(size_t)p * nx + q] * X[(size_t)q * nu + j];
			ret_H[(size_t)p * nu + j] = h;
		}
free_work:
	free(M);
	free(X);
	return r;
}

/* Auto-PSD of an output with responses hl, hr to a unit left and right track: the shared part
 * moves both tracks together (power ρ), the private parts independently (1 − ρ each). */
static double auto_psd(double complex hl, double complex hr, double rho, double g_t)
{
	double complex hc = hl + hr;
	return g_t *
	       (rho * creal(hc * conj(hc)) + (1.0 - rho) * (creal(hl * conj(hl)) + creal(hr * conj(hr))));
}

int wim_spectral_run(const struct wim_spectral_input *in, struct wim_spectral_result *ret,
		     const struct wim_spectral_psd *psd)
{
	if (!in || !ret || !ss_valid(in->ss) || !in->road || !in->axle_pos_m)
		return -EINVAL;
	const struct wim_veh_ss *ss = in->ss;
	const struct wim_road_params *road = in->road;
	int na = in->n_axles, nx = ss->nx, nu = ss->nu;
	if (na < 1 || na > WIM_VEH_MAX_AXLES || nu != 2 * na || ss->ny != 2 * na)
		return -EINVAL;
	if (!(in->speed_m_s > 0) || !(road->n_min_cyc_m > 0) || !(road->n_max_cyc_m > road->n_min_cyc_m) ||
	    in->n_freq < 0 || in->n_freq == 1 || !(in->f_limit_hz >= 0))
		return -EINVAL;
	for (int i = 0; i < na; i++)
		if (!isfinite(in->axle_pos_m[i]))
			return -EINVAL;

	double v = in->speed_m_s;
	int nf = in->n_freq ? in->n_freq : WIM_SPECTRAL_DEFAULT_NFREQ;
	double f_lo = road->n_min_cyc_m * v, f_hi = road->n_max_cyc_m * v;
	if (in->f_limit_hz > 0 && in->f_limit_hz < f_hi)
		f_hi = in->f_limit_hz;
	if (f_hi < f_lo)
		f_hi = f_lo; /* nothing of the road below f_limit: a grid of zero width, σ = 0 */
	struct wim_spectral_result res = {
		.n_wheels = 2 * na, .n_axles = na, .f_lo_hz = f_lo, .f_hi_hz = f_hi
	};

	int r = -ENOMEM;
	double complex *M = malloc(sizeof(*M) * (size_t)nx * nx);
	double complex *X = malloc(sizeof(*X) * (size_t)nx * 2);
	double complex *delay = malloc(sizeof(*delay) * (size_t)na);
	double *var = calloc((size_t)(3 * na + 1), sizeof(double)); /* wheels, axles, gross */
	if (!M || !X || !delay || !var)
		goto free_work;

	double log_ratio = log(f_hi / f_lo);
	for (int k = 0; k < nf; k++) {
		/* logarithmic grid: the resonances (body 1-3 Hz, axle hop 8-15 Hz) get the same
		 * relative resolution; trapezoid weights in f */
		double f = f_lo * exp(log_ratio * k / (nf - 1));
		double f_prev = f_lo * exp(log_ratio * (k > 0 ? k - 1 : 0) / (nf - 1));
		double f_next = f_lo * exp(log_ratio * (k < nf - 1 ? k + 1 : nf - 1) / (nf - 1));
		double df = 0.5 * (f_next - f_prev);
		double w = 2.0 * M_PI * f;
		double n = f / v;
		/* the grid ends are the band ends: keep rounding from dropping them out of the band */
		n = fmin(fmax(n, road->n_min_cyc_m), road->n_max_cyc_m);
		double g_t = wim_road_psd(road, n) / v; /* one-sided PSD in time frequency, m²/Hz */
		double rho = road->input_mode == WIM_ROAD_EACH_OWN ? wim_road_coherence(road, n, in->track_m)
								   : 1.0;
		rho = fmin(fmax(rho, 0.0), 1.0);
		/* axle i rolls over the profile a_i/v later: u_i(t) = z(v t − a_i) */
		for (int i = 0; i < na; i++)
			delay[i] = cexp(-I * w * in->axle_pos_m[i] / v);

		build_system(ss, w, M);
		for (int q = 0; q < nx; q++)
			for (int s = 0; s < 2; s++) {
				double complex b = 0;
				for (int i = 0; i < na; i++)
					b += input_gain(ss->B0, ss->B1, nu, q, 2 * i + s, w) * delay[i];
				X[(size_t)q * 2 + s] = b;
			}
		r = wim_la_zsolve(nx, 2, M, X, X);
		if (r)
			goto free_work;

		double complex axle_h[WIM_VEH_MAX_AXLES][2] = { { 0 } };
		double complex gross_h[2] = { 0 };
		for (int p = 0; p < 2 * na; p++) {
			double complex h[2];
			for (int s = 0; s < 2; s++) {
				double complex hs = 0;
				for (int i = 0; i < na; i++)
					hs += input_gain(ss->D0, ss->D1, nu, p, 2 * i + s, w) * delay[i];
				for (int q = 0; q < nx; q++)
					hs += ss->C[(size_t)p * nx + q] * X[(size_t)q * 2 + s];
				h[s] = hs;
				axle_h[p / 2][s] += hs;
				gross_h[s] += hs;
			}
			double sp = auto_psd(h[0], h[1], rho, g_t);
			var[p] += sp * df;
			if (psd && psd->wheel_n2_hz)
				psd->wheel_n2_hz[(size_t)k * 2 * na + p] = sp;
		}
		for (int i = 0; i < na; i++) {
			double sp = auto_psd(axle_h[i][0], axle_h[i][1], rho, g_t);
			var[2 * na + i] += sp * df;
			if (psd && psd->axle_n2_hz)
				psd->axle_n2_hz[(size_t)k * na + i] = sp;
		}
		double sg = auto_psd(gross_h[0], gross_h[1], rho, g_t);
		var[3 * na] += sg * df;
		if (psd && psd->gross_n2_hz)
			psd->gross_n2_hz[k] = sg;
		if (psd && psd->f_hz)
			psd->f_hz[k] = f;
	}
	for (int p = 0; p < 2 * na; p++)
		res.wheel_sigma_n[p] = sqrt(var[p]);
	for (int i = 0; i < na; i++)
		res.axle_sigma_n[i] = sqrt(var[2 * na + i]);
	res.gross_sigma_n = sqrt(var[3 * na]);
	*ret = res;
	r = 0;
free_work:
	free(M);
	free(X);
	free(delay);
	free(var);
	return r;
}
