/* spectral.c: the spectral method of seed 000: wheel-force spectral densities of a linear
 * vehicle model on a random road, S_FF(f) = H(f) S_zz(f) H(f)^H, and their integrals (eq. 8).
 * The road matrix is used in its factored form (a shared part with PSD ρG, a private part per
 * track with (1 − ρ)G), so only two right-hand sides are solved per frequency. Also its
 * time-domain reference: the real vehicle model stepped over a synthesised road. */
#include "wim/sim/spectral.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "wim/linalg.h"

/* time-domain reference (see spectral.h) */
#define TD_MAX_DT_S 1e-3
#define TD_STEPS_PER_PERIOD 20 /* of the highest road frequency */
#define TD_POINTS_PER_WAVE                                                                                   \
	32 /* of the shortest road wave: linear interpolation loses < 0.7 % of its power                     \
	    */
#define TD_SETTLE_TAU 8.0 /* time constants of the slowest mode: e^-8 of the initial transient */
#define TD_SETTLE_MIN_S 5.0
#define TD_SETTLE_MAX_S 60.0
/* a wheel force beyond this many times its static load: the model has run away (the tyre
 * lag of eq. 3 is a negative damper k_T·T_D, which a degressive damper at high velocities can
 * no longer outweigh) */
#define TD_RUNAWAY 10.0
#define TD_MAX_LOG2 26 /* 64 M points, 1.5 GB of road and FFT: beyond it -E2BIG */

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

/* Slowest decay rate of the model, min −Re λ(A) (1/s); not positive for an unstable or
 * undamped model, whose response to a stationary road has no standard deviation. */
static int slowest_decay_rate(const struct wim_veh_ss *ss, double *ret_rate)
{
	double complex *lambda = malloc(sizeof(*lambda) * (size_t)ss->nx);
	if (!lambda)
		return -ENOMEM;
	int r = wim_la_eig(ss->nx, ss->A, lambda, NULL);
	if (!r) {
		double rate = INFINITY;
		for (int k = 0; k < ss->nx; k++)
			rate = fmin(rate, -creal(lambda[k]));
		*ret_rate = rate;
	}
	free(lambda);
	return r;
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

	double rate;
	int r = slowest_decay_rate(ss, &rate);
	if (r)
		return r;
	if (!(rate > 0))
		return -ERANGE; /* H(f) exists, but no stationary response does */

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

	r = -ENOMEM;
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

double wim_spectral_track_m(const struct wim_veh_params *p)
{
	double track = 0;
	for (int i = 0; i < p->n_axles; i++)
		track = fmax(track, p->axles[i].track_m);
	return track > 0 ? track : 1.0;
}

int wim_spectral_vehicle(const struct wim_veh_params *p, const double *payload_kg,
			 const struct wim_road_params *road, double speed_m_s, double f_limit_hz, int n_freq,
			 struct wim_spectral_result *ret, const struct wim_spectral_psd *psd)
{
	if (!p || !road || !ret)
		return -EINVAL;
	struct wim_veh *v;
	int r = wim_veh_create(p, payload_kg, &v, NULL);
	if (r)
		return r;
	struct wim_veh_ss ss;
	if ((r = wim_veh_state_space(v, &ss)))
		goto free_veh;
	int na = wim_veh_n_axles(v);
	double pos[WIM_VEH_MAX_AXLES];
	for (int i = 0; i < na; i++)
		pos[i] = wim_veh_axle_pos_m(v, i);
	struct wim_spectral_input in = {
		.ss = &ss,
		.n_axles = na,
		.axle_pos_m = pos,
		.track_m = wim_spectral_track_m(p),
		.road = road,
		.speed_m_s = speed_m_s,
		.f_limit_hz = f_limit_hz,
		.n_freq = n_freq,
	};
	r = wim_spectral_run(&in, ret, psd);
	wim_veh_ss_free(&ss);
free_veh:
	wim_veh_free(v);
	return r;
}

/* Settling time: TD_SETTLE_TAU time constants of the slowest mode of the linearised model;
 * -ERANGE for a linearisation that does not decay. */
static int settle_time_s(const struct wim_veh *v, double *ret_s)
{
	struct wim_veh_ss ss;
	int r = wim_veh_state_space(v, &ss);
	if (r)
		return r;
	double rate;
	r = slowest_decay_rate(&ss, &rate);
	wim_veh_ss_free(&ss);
	if (r)
		return r;
	if (!(rate > 0))
		return -ERANGE;
	*ret_s = fmin(fmax(TD_SETTLE_TAU / rate, TD_SETTLE_MIN_S), TD_SETTLE_MAX_S);
	return 0;
}

/* Height of a periodic profile of N points at x (linear interpolation, wrapping around):
 * the synthesis is a sum of harmonics of 1/(N dx), so z[N] would be z[0] exactly. */
static double periodic_height(const double *z, long N, double dx, double x_m)
{
	double s = x_m / dx, fl = floor(s);
	long i = (long)fmod(fl, (double)N);
	if (i < 0)
		i += N;
	long j = i + 1 == N ? 0 : i + 1;
	return z[i] + (s - fl) * (z[j] - z[i]);
}

static void td_heights(const struct wim_road_profile *prof, long N, int na, const double *pos,
		       double x_front_m, double *ret_left, double *ret_right)
{
	for (int i = 0; i < na; i++) {
		ret_left[i] = periodic_height(prof->z[0], N, prof->dx_m, x_front_m - pos[i]);
		ret_right[i] = periodic_height(prof->z[1], N, prof->dx_m, x_front_m - pos[i]);
	}
}

int wim_spectral_time_domain(const struct wim_veh_params *p, const double *payload_kg,
			     const struct wim_road_params *road, double speed_m_s, double duration_s,
			     uint64_t seed, struct wim_spectral_result *ret)
{
	if (!p || !road || !ret || !(speed_m_s > 0) || !isfinite(speed_m_s) || !(duration_s > 0) ||
	    !isfinite(duration_s) || !(road->dx_m > 0) || !(road->n_max_cyc_m > road->n_min_cyc_m) ||
	    !(road->n_min_cyc_m > 0))
		return -EINVAL;
	const double v = speed_m_s, T = duration_s;
	/* one period of the synthesis is the measured stretch: N points at dx, N dx = v T */
	double dx_max = fmin(road->dx_m, 1.0 / (TD_POINTS_PER_WAVE * road->n_max_cyc_m));
	double length_m = v * T;
	long N = 2;
	while (N * dx_max < length_m && N < (1L << TD_MAX_LOG2))
		N *= 2;
	if (N * dx_max < length_m)
		return -E2BIG;
	struct wim_road_params rp = *road;
	rp.dx_m = length_m / (double)N;
	double dt_max = fmin(TD_MAX_DT_S, 1.0 / (TD_STEPS_PER_PERIOD * road->n_max_cyc_m * v));
	long n_meas = (long)ceil(T / dt_max);
	double dt = T / (double)n_meas, step_m = v * dt;

	struct wim_veh *veh;
	int r = wim_veh_create(p, payload_kg, &veh, NULL);
	if (r)
		return r;
	double settle_s;
	if ((r = settle_time_s(veh, &settle_s)))
		goto free_veh;
	long n_settle = (long)ceil(settle_s / dt);
	struct wim_road_profile prof;
	if ((r = wim_road_generate(&rp, wim_spectral_track_m(p), 0.0, (double)(N - 1) * rp.dx_m, 0.0, seed,
				   &prof)))
		goto free_veh;
	if (prof.n != N) { /* the length above is N − 1 steps of the grid */
		r = -EINVAL;
		goto free_road;
	}

	const int na = wim_veh_n_axles(veh), nv = 3 * na + 1; /* wheels, axles, gross */
	double pos[WIM_VEH_MAX_AXLES], st_l[WIM_VEH_MAX_AXLES], st_r[WIM_VEH_MAX_AXLES];
	double z0_l[WIM_VEH_MAX_AXLES], z0_r[WIM_VEH_MAX_AXLES], z1_l[WIM_VEH_MAX_AXLES],
		z1_r[WIM_VEH_MAX_AXLES], f_l[WIM_VEH_MAX_AXLES], f_r[WIM_VEH_MAX_AXLES];
	double sum[3 * WIM_VEH_MAX_AXLES + 1] = { 0 }, sum2[3 * WIM_VEH_MAX_AXLES + 1] = { 0 };
	for (int i = 0; i < na; i++)
		pos[i] = wim_veh_axle_pos_m(veh, i);
	wim_veh_static_wheel_loads(veh, st_l, st_r);
	td_heights(&prof, N, na, pos, 0.0, z0_l, z0_r);
	wim_veh_reset(veh, z0_l, z0_r);
	for (long k = 1; k <= n_settle + n_meas; k++) {
		td_heights(&prof, N, na, pos, (double)k * step_m, z1_l, z1_r);
		wim_veh_step(veh, dt, z0_l, z0_r, z1_l, z1_r);
		memcpy(z0_l, z1_l, sizeof(double) * (size_t)na);
		memcpy(z0_r, z1_r, sizeof(double) * (size_t)na);
		if (k <= n_settle)
			continue;
		/* deviations from the static loads, so that the sums do not cancel */
		double val[3 * WIM_VEH_MAX_AXLES + 1];
		wim_veh_wheel_forces(veh, f_l, f_r);
		val[3 * na] = 0;
		for (int i = 0; i < na; i++) {
			if (!(f_l[i] < TD_RUNAWAY * st_l[i] && f_r[i] < TD_RUNAWAY * st_r[i])) {
				r = -ERANGE;
				goto free_road;
			}
			val[2 * i] = f_l[i] - st_l[i];
			val[2 * i + 1] = f_r[i] - st_r[i];
			val[2 * na + i] = val[2 * i] + val[2 * i + 1];
			val[3 * na] += val[2 * na + i];
		}
		for (int j = 0; j < nv; j++) {
			sum[j] += val[j];
			sum2[j] += val[j] * val[j];
		}
	}
	struct wim_spectral_result res = { .n_wheels = 2 * na,
					   .n_axles = na,
					   .f_lo_hz = road->n_min_cyc_m * v,
					   .f_hi_hz = road->n_max_cyc_m * v };
	double sd[3 * WIM_VEH_MAX_AXLES + 1];
	for (int j = 0; j < nv; j++) {
		double mean = sum[j] / (double)n_meas;
		sd[j] = sqrt(fmax(sum2[j] / (double)n_meas - mean * mean, 0.0));
	}
	memcpy(res.wheel_sigma_n, sd, sizeof(double) * (size_t)(2 * na));
	memcpy(res.axle_sigma_n, sd + 2 * na, sizeof(double) * (size_t)na);
	res.gross_sigma_n = sd[3 * na];
	*ret = res;
	r = 0;
free_road:
	wim_road_profile_free(&prof);
free_veh:
	wim_veh_free(veh);
	return r;
}
