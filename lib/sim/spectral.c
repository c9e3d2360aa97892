/* spectral.c: the spectral method of seed 000: wheel-force spectral densities of a linear
 * vehicle model on a random road, S_FF(f) = H(f) S_zz(f) H(f)^H, and their integrals (eq. 8).
 * The road matrix is used in its factored form (a shared part with PSD ρG, a private part per
 * track with (1 − ρ)G), so only two right-hand sides are solved per frequency; optionally of
 * the forces averaged over each axle's time on the joint (S_FF·|W|², what a joint sees). Also its
 * time-domain reference: the real vehicle model stepped over a synthesised road. And the
 * deterministic load of the joint's own height profile (lamellae below the pavement, gaps
 * bridged by the tyre) through the same linear model, by FFT. */
#include "wim/sim/spectral.h"

#include <fftw3.h>
#include <math.h>
#include <stdbool.h>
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

static bool window_valid(const struct wim_spectral_window *win, int n_wheels)
{
	if (!win->weight || win->n_points < 1 || !isfinite(win->x0_m) || !(win->dx_m > 0) ||
	    !isfinite(win->dx_m))
		return false;
	for (int p = 0; p < n_wheels; p++) {
		double sum = 0;
		for (int k = 0; k < win->n_points; k++) {
			double wk = win->weight[(size_t)p * win->n_points + k];
			if (!(wk >= 0) || !isfinite(wk))
				return false;
			sum += wk;
		}
		if (!(sum > 0))
			return false;
	}
	return true;
}

/* W(f) of wheel p (see spectral.h): the mean of M_p = Σ_k w_k F(t_i + x_k/v) is the force
 * filtered by Σ_k w_k e^{+jω x_k/v}; t_i = a_i/v puts axle i's window where it crosses. The
 * phase steps by a rotation per point, so the sum costs no exponentials. */
static double complex window_gain(const struct wim_spectral_window *win, int p, double sum, double w,
				  double axle_pos_m, double v)
{
	const double *wk = win->weight + (size_t)p * win->n_points;
	double complex rot = cexp(I * w * win->dx_m / v), ph = cexp(I * w * (axle_pos_m + win->x0_m) / v);
	double complex g = 0;
	for (int k = 0; k < win->n_points; k++) {
		g += wk[k] * ph;
		ph *= rot;
	}
	return g / sum;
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
	const struct wim_spectral_window *win = in->window;
	if (win && !window_valid(win, 2 * na))
		return -EINVAL;
	if (in->n_extra < 0 || in->n_extra > WIM_VEH_MAX_AXLES || (in->n_extra > 0 && !in->extra_rows))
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
	/* wheels, axles, gross, extra outputs */
	double *var = calloc((size_t)(3 * na + 1 + in->n_extra), sizeof(double));
	double *wsum = win ? calloc((size_t)(2 * na), sizeof(double)) : NULL;
	if (!M || !X || !delay || !var || (win && !wsum))
		goto free_work;
	for (int p = 0; win && p < 2 * na; p++)
		for (int k = 0; k < win->n_points; k++)
			wsum[p] += win->weight[(size_t)p * win->n_points + k];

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
			double complex wheel_window =
				win ? window_gain(win, p, wsum[p], w, in->axle_pos_m[p / 2], v) : 1.0;
			for (int s = 0; s < 2; s++) {
				double complex hs = 0;
				for (int i = 0; i < na; i++)
					hs += input_gain(ss->D0, ss->D1, nu, p, 2 * i + s, w) * delay[i];
				for (int q = 0; q < nx; q++)
					hs += ss->C[(size_t)p * nx + q] * X[(size_t)q * 2 + s];
				h[s] = hs * wheel_window;
				axle_h[p / 2][s] += h[s];
				gross_h[s] += h[s];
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
		for (int e = 0; e < in->n_extra; e++) {
			double complex h[2] = { 0, 0 };
			for (int s = 0; s < 2; s++)
				for (int q = 0; q < nx; q++)
					h[s] += in->extra_rows[(size_t)e * nx + q] * X[(size_t)q * 2 + s];
			var[3 * na + 1 + e] += auto_psd(h[0], h[1], rho, g_t) * df;
		}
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
	for (int e = 0; e < in->n_extra; e++)
		res.extra_sigma[e] = sqrt(var[3 * na + 1 + e]);
	*ret = res;
	r = 0;
free_work:
	free(M);
	free(X);
	free(delay);
	free(var);
	free(wsum);
	return r;
}

double wim_spectral_track_m(const struct wim_veh_params *p)
{
	double track = 0;
	for (int i = 0; i < p->n_axles; i++)
		track = fmax(track, p->axles[i].track_m);
	return track > 0 ? track : 1.0;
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

/* ---- the joint's own height profile ---- */

#define JOINT_DX_M 4e-3 /* grid step along the road */
#define JOINT_MARGIN_M 0.05 /* beyond the patch's reach, the profile is flat pavement */
#define JOINT_MAX_LOG2 22

static double flat_pavement(void *ctx, double x_m)
{
	(void)ctx;
	(void)x_m;
	return 0.0;
}

void wim_spectral_joint_height(const struct wim_joint_surface *s, double drop_m, double length_m, double x_m,
			       double *ret_z_m, double *ret_share)
{
	double lam_z[WIM_MAX_LAMELLAE];
	for (int j = 0; j < s->n_lamellae; j++)
		lam_z[j] = -drop_m;
	struct wim_patch pt;
	/* the rig evaluates the patch in joint coordinates: direction · x */
	wim_contact_patch(s, s->direction * x_m, length_m, flat_pavement, NULL, lam_z, &pt);
	double share = 0;
	for (int j = 0; j < s->n_lamellae; j++)
		share += pt.share_lamella[j];
	*ret_z_m = pt.z_mean_m;
	if (ret_share)
		*ret_share = share;
}

/* The modal form of the model: λ, B̃ = V⁻¹ B (B0 and B1), C̃ = C V, so that H(f) costs
 * O(nx·(nu + ny)) per frequency instead of a complex solve. */
struct modal {
	int nx, nu, ny;
	double complex *lambda, *b0, *b1, *c; /* nx; nx × nu; nx × nu (or NULL); ny × nx */
};

static void modal_free(struct modal *m)
{
	free(m->lambda);
	free(m->b0);
	free(m->b1);
	free(m->c);
}

static int modal_form(const struct wim_veh_ss *ss, struct modal *ret)
{
	int nx = ss->nx, nu = ss->nu, ny = ss->ny, r = -ENOMEM;
	struct modal m = { .nx = nx, .nu = nu, .ny = ny };
	double complex *V = malloc(sizeof(*V) * (size_t)nx * nx);
	double complex *Vi = malloc(sizeof(*Vi) * (size_t)nx * nx);
	m.lambda = malloc(sizeof(*m.lambda) * (size_t)nx);
	m.b0 = calloc((size_t)nx * nu, sizeof(*m.b0));
	m.b1 = ss->B1 ? calloc((size_t)nx * nu, sizeof(*m.b1)) : NULL;
	m.c = calloc((size_t)ny * nx, sizeof(*m.c));
	if (!V || !Vi || !m.lambda || !m.b0 || (ss->B1 && !m.b1) || !m.c)
		goto free_work;
	if ((r = wim_la_eig(nx, ss->A, m.lambda, V)) || (r = wim_la_zinv(nx, V, Vi)))
		goto free_work;
	for (int i = 0; i < nx; i++)
		for (int j = 0; j < nu; j++)
			for (int q = 0; q < nx; q++) {
				m.b0[(size_t)i * nu + j] +=
					Vi[(size_t)i * nx + q] * ss->B0[(size_t)q * nu + j];
				if (m.b1)
					m.b1[(size_t)i * nu + j] +=
						Vi[(size_t)i * nx + q] * ss->B1[(size_t)q * nu + j];
			}
	for (int p = 0; p < ny; p++)
		for (int i = 0; i < nx; i++)
			for (int q = 0; q < nx; q++)
				m.c[(size_t)p * nx + i] += ss->C[(size_t)p * nx + q] * V[(size_t)q * nx + i];
	*ret = m;
	m = (struct modal){ 0 };
	r = 0;
free_work:
	modal_free(&m);
	free(V);
	free(Vi);
	return r;
}

/* Static wheel loads and each tyre's static patch length (as the rig computes it from the
 * tyre force, one of tyres_per_side); returns the longest. */
static double static_patches(const struct wim_veh_params *p, const struct wim_veh *veh,
			     double ret_st[2][WIM_VEH_MAX_AXLES], double ret_len[2][WIM_VEH_MAX_AXLES])
{
	double len_max = 0;
	wim_veh_static_wheel_loads(veh, ret_st[0], ret_st[1]);
	for (int i = 0; i < wim_veh_n_axles(veh); i++) {
		const struct wim_veh_axle_params *ap = &p->axles[i];
		int tps = ap->tyres_per_side < 1 ? 1 : (ap->tyres_per_side > 2 ? 2 : ap->tyres_per_side);
		for (int s = 0; s < 2; s++) {
			ret_len[s][i] =
				wim_contact_length_m(ret_st[s][i] / tps, ap->tyre_radius_m, ap->tyre_k1_n_m);
			len_max = fmax(len_max, ret_len[s][i]);
		}
	}
	return len_max;
}

int wim_spectral_joint(const struct wim_veh_params *p, const double *payload_kg,
		       const struct wim_joint_geometry *g, double speed_m_s,
		       struct wim_spectral_joint_result *ret)
{
	if (!p || !g || !ret || !(speed_m_s > 0) || !isfinite(speed_m_s) || g->n_lamellae < 1 ||
	    g->n_lamellae > WIM_MAX_LAMELLAE || !isfinite(g->lamella_drop_mm))
		return -EINVAL;
	struct wim_veh *veh;
	int r = wim_veh_create(p, payload_kg, &veh, NULL);
	if (r)
		return r;
	struct wim_veh_ss ss = { 0 };
	struct modal m = { 0 };
	double *buf = NULL, *u = NULL, *w = NULL;
	fftw_complex *spec = NULL, *U = NULL, *Y = NULL;
	fftw_plan fwd = NULL, inv = NULL;
	if ((r = wim_veh_state_space(veh, &ss)))
		goto free_veh;
	const int na = wim_veh_n_axles(veh), nu = ss.nu, nx = ss.nx;
	if (nu != 2 * na || ss.ny != nu) {
		r = -EINVAL;
		goto free_ss;
	}
	if ((r = modal_form(&ss, &m)))
		goto free_ss;
	double rate = INFINITY;
	for (int k = 0; k < nx; k++)
		rate = fmin(rate, -creal(m.lambda[k]));
	if (!(rate > 0)) {
		r = -ERANGE;
		goto free_modal;
	}

	struct wim_spectral_joint_result res = { .n_axles = na };
	double pos[WIM_VEH_MAX_AXLES], st[2][WIM_VEH_MAX_AXLES], len[2][WIM_VEH_MAX_AXLES];
	double len_max = static_patches(p, veh, st, len);
	for (int i = 0; i < na; i++) {
		pos[i] = wim_veh_axle_pos_m(veh, i);
		res.axle_static_n[i] = st[0][i] + st[1][i];
	}
	struct wim_joint_surface surf;
	wim_joint_surface_at(g, g->gap_nominal_m, &surf);
	const double v = speed_m_s, reach = -surf.deck_end_x_m + 0.5 * len_max + JOINT_MARGIN_M;
	const double dt = JOINT_DX_M / v;
	/* from the first axle a reach before the joint's centre to the last a reach beyond it,
	 * then zeros until the response has decayed, so that the circular convolution of the FFT
	 * is the linear one on the crossing */
	double t_cross = (2 * reach + pos[na - 1]) / v, t_total = t_cross + TD_SETTLE_TAU / rate;
	long N = 2;
	while ((double)N * dt < t_total && N < (1L << JOINT_MAX_LOG2))
		N *= 2;
	if ((double)N * dt < t_total) {
		r = -E2BIG;
		goto free_modal;
	}
	long nh = N / 2 + 1;
	r = -ENOMEM;
	buf = fftw_alloc_real((size_t)N);
	spec = fftw_alloc_complex((size_t)nh);
	U = fftw_alloc_complex((size_t)nh * nu);
	Y = fftw_alloc_complex((size_t)nh * nu);
	long n_cross = (long)ceil(t_cross / dt) + 1;
	if (n_cross > N)
		n_cross = N; /* a padding shorter than two steps */
	u = calloc((size_t)n_cross * nu, sizeof(double));
	w = calloc((size_t)n_cross * nu, sizeof(double));
	if (!buf || !spec || !U || !Y || !u || !w)
		goto free_fft;
	fwd = fftw_plan_dft_r2c_1d((int)N, buf, spec, FFTW_ESTIMATE);
	inv = fftw_plan_dft_c2r_1d((int)N, spec, buf, FFTW_ESTIMATE);
	if (!fwd || !inv)
		goto free_fft;

	/* the inputs: heights and lamella shares under every wheel (u[n·nu + j]) */
	const double drop_m = g->lamella_drop_mm * 1e-3;
	for (long n = 0; n < n_cross; n++) {
		double xf = -reach + v * dt * (double)n;
		for (int i = 0; i < na; i++) {
			double x = xf - pos[i];
			if (!(fabs(x) < reach))
				continue;
			for (int s = 0; s < 2; s++)
				wim_spectral_joint_height(&surf, drop_m, len[s][i], x, &u[n * nu + 2 * i + s],
							  &w[n * nu + 2 * i + s]);
		}
	}
	for (int j = 0; j < nu; j++) {
		memset(buf, 0, sizeof(double) * (size_t)N);
		for (long n = 0; n < n_cross; n++)
			buf[n] = u[n * nu + j];
		fftw_execute(fwd);
		memcpy(&U[(size_t)j * nh], spec, sizeof(fftw_complex) * (size_t)nh);
	}
	/* Y(f) = H(f) U(f) per frequency, in modal coordinates */
	double complex q[2 * WIM_VEH_MAX_DOF + WIM_VEH_MAX_AXLES];
	if (nx > (int)WIM_ARRAY_SIZE(q)) {
		r = -EINVAL;
		goto free_fft;
	}
	for (long k = 0; k < nh; k++) {
		double om = 2.0 * M_PI * (double)k / ((double)N * dt);
		double complex uk[2 * WIM_VEH_MAX_AXLES];
		for (int j = 0; j < nu; j++)
			uk[j] = U[(size_t)j * nh + k]; /* <complex.h> before <fftw3.h>: double complex */
		for (int i = 0; i < nx; i++) {
			double complex b = 0;
			for (int j = 0; j < nu; j++)
				b += (m.b0[(size_t)i * nu + j] +
				      (m.b1 ? I * om * m.b1[(size_t)i * nu + j] : 0)) *
				     uk[j];
			q[i] = b / (I * om - m.lambda[i]);
		}
		for (int o = 0; o < nu; o++) {
			double complex y = 0;
			for (int i = 0; i < nx; i++)
				y += m.c[(size_t)o * nx + i] * q[i];
			for (int j = 0; j < nu; j++)
				y += (ss.D0[(size_t)o * nu + j] +
				      (ss.D1 ? I * om * ss.D1[(size_t)o * nu + j] : 0)) *
				     uk[j];
			Y[(size_t)o * nh + k] = y;
		}
	}
	/* back to time; the truth's weighted mean per wheel while its tyre is on the lamellae */
	double gross_mean = 0, gross_static = 0;
	for (int o = 0; o < nu; o++) {
		memcpy(spec, &Y[(size_t)o * nh], sizeof(fftw_complex) * (size_t)nh);
		fftw_execute(inv);
		double sw = 0, swf = 0;
		for (long n = 0; n < n_cross; n++) {
			double wn = w[n * nu + o];
			sw += wn;
			swf += wn * buf[n] / (double)N;
		}
		res.axle_mean_n[o / 2] += sw > 0 ? swf / sw : 0;
	}
	for (int i = 0; i < na; i++) {
		res.axle_rel[i] = res.axle_mean_n[i] / res.axle_static_n[i];
		gross_mean += res.axle_mean_n[i];
		gross_static += res.axle_static_n[i];
	}
	res.gross_rel = gross_mean / gross_static;
	res.dt_s = dt;
	res.n_fft = N;
	*ret = res;
	r = 0;
free_fft:
	if (fwd)
		fftw_destroy_plan(fwd);
	if (inv)
		fftw_destroy_plan(inv);
	fftw_free(buf);
	fftw_free(spec);
	fftw_free(U);
	fftw_free(Y);
	free(u);
	free(w);
free_modal:
	modal_free(&m);
free_ss:
	wim_veh_ss_free(&ss);
free_veh:
	wim_veh_free(veh);
	return r;
}

/* Statistical (equivalent) linearisation of degressive dampers: each damper's slope becomes
 * E[v·F(v)]/E[v²] at the σ of its compression velocity on this road at this speed, which the
 * model linearised with those slopes gives; iterated to a fixed point. Linearised at rest (d0)
 * the model responded 8-20 % less than the real one on a class B road at 60-120 km/h (semi5,
 * loaded, spectral ÷ time domain 0.80-0.92 per axle, docs/virtual-test-rig.md): the degressive
 * damper's slope falls with velocity. d (n_axles) receives the slopes; d0 for linear dampers
 * and the 17-DOF model, which is linear. */
#define EQ_MAX_ITER 50
/* the slopes change by a fifth of their last change per step (semi5, class B, 90 km/h: 25 %,
 * 4 %, 0.8 %, 0.14 %): a change under 0.1 % moves the forces' σ by less than 0.05 % */
#define EQ_TOL 1e-3
static int equivalent_dampers(const struct wim_veh *v, const struct wim_veh_params *p,
			      const struct wim_spectral_input *base, double *d)
{
	int na = p->n_axles;
	for (int i = 0; i < na; i++)
		d[i] = p->axles[i].susp_d0_ns_m;
	if (p->model == WIM_VEH_17DOF || !wim_veh_params_degressive(p))
		return 0;
	struct wim_veh_ss ss;
	int r = wim_veh_state_space(v, &ss);
	if (r)
		return r;
	double *rows = malloc(sizeof(double) * (size_t)na * (size_t)ss.nx);
	wim_veh_ss_free(&ss);
	if (!rows)
		return -ENOMEM;
	for (int it = 0; it < EQ_MAX_ITER; it++) {
		if ((r = wim_veh_state_space_damped(v, d, &ss, rows)))
			break;
		struct wim_spectral_input in = *base;
		in.ss = &ss;
		in.window = NULL;
		in.extra_rows = rows;
		in.n_extra = na;
		struct wim_spectral_result res;
		r = wim_spectral_run(&in, &res, NULL);
		wim_veh_ss_free(&ss);
		if (r)
			break;
		double change = 0;
		for (int i = 0; i < na; i++) {
			double dn = wim_veh_damper_equivalent_ns_m(&p->axles[i], res.extra_sigma[i]);
			if (d[i] > 0)
				change = fmax(change, fabs(dn / d[i] - 1));
			d[i] = dn;
		}
		if (change < EQ_TOL)
			break;
	}
	free(rows);
	return r;
}

/* The spectral method for a vehicle type at a payload: its linearised model and axle positions;
 * with a joint (g), the forces averaged over each tyre's time on the lamellae (the window of
 * lamella shares under its static patch, on the grid of wim_spectral_joint). */
static int vehicle_run(const struct wim_veh_params *p, const double *payload_kg,
		       const struct wim_road_params *road, const struct wim_joint_geometry *g,
		       double speed_m_s, double f_limit_hz, int n_freq, struct wim_spectral_result *ret,
		       const struct wim_spectral_psd *psd)
{
	if (!p || !road || !ret)
		return -EINVAL;
	if (g && (g->n_lamellae < 1 || g->n_lamellae > WIM_MAX_LAMELLAE || !isfinite(g->lamella_drop_mm)))
		return -EINVAL;
	struct wim_veh *v;
	int r = wim_veh_create(p, payload_kg, &v, NULL);
	if (r)
		return r;
	struct wim_veh_ss ss;
	double *weight = NULL;
	int na = wim_veh_n_axles(v);
	double pos[WIM_VEH_MAX_AXLES], d_eq[WIM_VEH_MAX_AXLES];
	for (int i = 0; i < na; i++)
		pos[i] = wim_veh_axle_pos_m(v, i);
	struct wim_spectral_input in = {
		.n_axles = na,
		.axle_pos_m = pos,
		.track_m = wim_spectral_track_m(p),
		.road = road,
		.speed_m_s = speed_m_s,
		.f_limit_hz = f_limit_hz,
		.n_freq = n_freq,
	};
	if ((r = equivalent_dampers(v, p, &in, d_eq)))
		goto free_veh;
	if ((r = p->model == WIM_VEH_17DOF ? wim_veh_state_space(v, &ss)
					   : wim_veh_state_space_damped(v, d_eq, &ss, NULL)))
		goto free_veh;
	in.ss = &ss;
	struct wim_spectral_window win;
	if (g) {
		double st[2][WIM_VEH_MAX_AXLES], len[2][WIM_VEH_MAX_AXLES];
		double len_max = static_patches(p, v, st, len);
		struct wim_joint_surface surf;
		wim_joint_surface_at(g, g->gap_nominal_m, &surf);
		/* the same grid as wim_spectral_joint: the whole crossing of the longest patch */
		const double reach = -surf.deck_end_x_m + 0.5 * len_max + JOINT_MARGIN_M;
		const int half = (int)ceil(reach / JOINT_DX_M), npt = 2 * half + 1;
		r = -ENOMEM;
		if (!(weight = malloc(sizeof(*weight) * (size_t)npt * 2 * na)))
			goto free_ss;
		const double drop_m = g->lamella_drop_mm * 1e-3;
		for (int i = 0; i < na; i++)
			for (int s = 0; s < 2; s++)
				for (int k = 0; k < npt; k++) {
					double z;
					wim_spectral_joint_height(&surf, drop_m, len[s][i],
								  (k - half) * JOINT_DX_M, &z,
								  &weight[(size_t)(2 * i + s) * npt + k]);
				}
		win = (struct wim_spectral_window){
			.x0_m = -half * JOINT_DX_M, .dx_m = JOINT_DX_M, .n_points = npt, .weight = weight
		};
		in.window = &win;
	}
	r = wim_spectral_run(&in, ret, psd);
	free(weight);
free_ss:
	wim_veh_ss_free(&ss);
free_veh:
	wim_veh_free(v);
	return r;
}

int wim_spectral_vehicle(const struct wim_veh_params *p, const double *payload_kg,
			 const struct wim_road_params *road, double speed_m_s, double f_limit_hz, int n_freq,
			 struct wim_spectral_result *ret, const struct wim_spectral_psd *psd)
{
	return vehicle_run(p, payload_kg, road, NULL, speed_m_s, f_limit_hz, n_freq, ret, psd);
}

int wim_spectral_vehicle_on_joint(const struct wim_veh_params *p, const double *payload_kg,
				  const struct wim_road_params *road, const struct wim_joint_geometry *g,
				  double speed_m_s, double f_limit_hz, int n_freq,
				  struct wim_spectral_result *ret, const struct wim_spectral_psd *psd)
{
	return vehicle_run(p, payload_kg, road, g, speed_m_s, f_limit_hz, n_freq, ret, psd);
}
