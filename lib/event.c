/* event.c: the axles of one closed event of a lane, with the joint's own dynamics removed.
 *
 * The joint is a linear structure resting on its bearings only, so over a window in which it
 * starts and ends at rest, the integral of the bearing forces equals the integral of the
 * applied tyre loads (momentum), and their first time moments agree as well (angular
 * momentum): the ringing integrates out exactly. Axles follow each other before the ringing
 * has died, so each window boundary between two axles is corrected by the momentum the joint
 * carries across it, which is the tail integral of the free vibration fitted in the quiet
 * interval between the axles with the identified modes (boundary placed where that momentum
 * is smallest). From the corrected integrals:
 *   load  W = v · ∫S dt / b_eff,   b_eff = n_lamellae · (lamella width + gap)
 *   speed v = K / (t̄_rear − t̄_front),   K = 4 Σ x_j² / (n_lamellae · L_bar)
 * where t̄ are the first-moment times of the front and rear bearing sums (of the sums divided by
 * the tyre force fitted where the whole patch is on the joint, normalised_dt), x_j the lamella
 * positions (they move with the measured gap) and L_bar the bearing distance: both follow
 * from statics of the bars (lever rule), nothing from ground truth. The lateral load centroid
 * is Σ y_b ∫B_b / Σ ∫B_b over the bars (moment equilibrium). The wheel loads are reported as
 * equal halves: how the load spreads over three bars depends on the track width as strongly as
 * on the left/right split (a 0.1 m track error moves the middle bar's share by 4.5 %), so the
 * split cannot be told apart from the track; a straddler's two halves come from two segments.
 * Below processing.level_speed_max_kmh the speed comes instead from the times at which the load
 * centroid along the bars passes the centres of the gaps between lamellae (level_speed): the
 * centroid depends on the patch's position only, so the tyre force's variation, which weights the
 * moments, drops out; from processing.level_fit_min_kmh the centroid is fitted with a model of a
 * patch crossing the lamellae smoothed as the data are (level_fit), since the smoothing then moves
 * the passages; up to processing.level_blend_max_kmh the centroid's and the moments' speeds are
 * combined by their expected variances. The seed 001 method (dominant mode excited at contact, subtracted)
 * and the raw peak are computed as well and selectable. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pipeline_internal.h"
#include "wim/calibrate.h"
#include "wim/linalg.h"

#define MAX_SIG (2 + WIM_MAX_BARS) /* front sum, rear sum, bars */
#define MAX_FIT_MODES 8
#define HUMPS_RAW_MAX (8 * PL_MAX_EVENT_AXLES) /* humps found before the axle filter */
#define SEED001_GROWTH_MAX 3.0 /* seed001: the back-projected fit may grow e^3 at most */

struct fit {
	int ok;
	int n_modes;
	int i0; /* reference sample of τ = 0 */
	double dt;
	double sigma[MAX_FIT_MODES], omega[MAX_FIT_MODES];
	double c[MAX_SIG][MAX_FIT_MODES], d[MAX_SIG][MAX_FIT_MODES];
};

/* The fitted ringing's tail integrals from a boundary whose modes' phasors e^{−στ}(cos ωτ, sin ωτ)
 * (τ from the fit's reference sample) are pr, pi: T = ∫ X dτ, U = ∫ (τ − τ_m) X dτ. Without a
 * fit (nm 0), none. */
static void tail_at(const struct fit *f, int nm, int sig, const double *pr, const double *pi, double *ret_T,
		    double *ret_U)
{
	double T = 0, U = 0;
	for (int k = 0; k < nm; k++) {
		double s = f->sigma[k], w = f->omega[k];
		double c1 = f->c[sig][k] * pr[k] + f->d[sig][k] * pi[k];
		double d1 = -f->c[sig][k] * pi[k] + f->d[sig][k] * pr[k];
		double q = s * s + w * w;
		T += (c1 * s + d1 * w) / q;
		U += (c1 * (s * s - w * w) + d1 * 2 * s * w) / (q * q);
	}
	*ret_T = T;
	*ret_U = U;
}

/* the first nm modes' phasors at sample m */
static void tail_phasors(const struct fit *f, int nm, int m, double *pr, double *pi)
{
	double tm = (m - f->i0) * f->dt;
	for (int k = 0; k < nm; k++) {
		double e = exp(-f->sigma[k] * tm);
		pr[k] = e * cos(f->omega[k] * tm);
		pi[k] = e * sin(f->omega[k] * tm);
	}
}

/* the phasors' factor for one sample forward (st = +1) or back (st = −1) */
static void tail_factor(const struct fit *f, int nm, int st, double *zr, double *zi)
{
	for (int k = 0; k < nm; k++) {
		double e = exp(-st * f->sigma[k] * f->dt);
		zr[k] = e * cos(f->omega[k] * f->dt);
		zi[k] = st * e * sin(f->omega[k] * f->dt);
	}
}

/* the phasors moved by one sample by the factors zr, zi */
static void tail_step(int nm, const double *zr, const double *zi, double *pr, double *pi)
{
	for (int k = 0; k < nm; k++) {
		double r = pr[k] * zr[k] - pi[k] * zi[k];
		pi[k] = pr[k] * zi[k] + pi[k] * zr[k];
		pr[k] = r;
	}
}

/* Tail integrals from sample m on: T = ∫ X dτ, U = ∫ (τ − τ_m) X dτ of the fitted ringing. */
static void tail(const struct fit *f, int sig, int m, double *ret_T, double *ret_U)
{
	int nm = f->ok ? f->n_modes : 0;
	double pr[MAX_FIT_MODES], pi[MAX_FIT_MODES];
	tail_phasors(f, nm, m, pr, pi);
	tail_at(f, nm, sig, pr, pi, ret_T, ret_U);
}

/* The window boundary at sample m, with the correction by the fitted ringing's tail averaged
 * over boundaries k in [kb, ke): E(k) = ∫_m^k x dτ (signed) + T(k), and the same for the
 * first moment, returned as the T and U of a boundary at m (so callers use them as tail()'s).
 * The fit is never exact (close modes, a few periods of data); its error oscillates with the
 * boundary's position, so a single boundary chosen within a period carries it whole into the
 * moment times at speed, and the mean over one period of boundaries cancels most of it. The
 * tails are stepped from m by rotating the modes' phasors (one complex product a sample). */
static void mean_tail(const struct fit *f, const double *x, int sig, int m, int kb, int ke, double *ret_T,
		      double *ret_U)
{
	int nm = f->ok ? f->n_modes : 0;
	double dt = f->dt, sT = 0, sU = 0, cx = 0, cm = 0, t, u;
	double pr[MAX_FIT_MODES], pi[MAX_FIT_MODES], zr[MAX_FIT_MODES], zi[MAX_FIT_MODES];
	tail_phasors(f, nm, m, pr, pi);
	tail_factor(f, nm, +1, zr, zi);
	for (int k = m; k < ke; k++) { /* k >= m: ∫_m^k x */
		if (k >= kb) {
			tail_at(f, nm, sig, pr, pi, &t, &u);
			sT += cx + t;
			sU += cm + k * dt * t + u;
		}
		tail_step(nm, zr, zi, pr, pi);
		cx += x[k] * dt;
		cm += (double)k * dt * dt * x[k];
	}
	cx = cm = 0;
	tail_phasors(f, nm, m, pr, pi);
	tail_factor(f, nm, -1, zr, zi);
	for (int k = m - 1; k >= kb; k--) { /* k < m: −∫_k^m x */
		tail_step(nm, zr, zi, pr, pi);
		cx += x[k] * dt;
		cm += (double)k * dt * dt * x[k];
		if (k < ke) {
			tail_at(f, nm, sig, pr, pi, &t, &u);
			sT += t - cx;
			sU += k * dt * t + u - cm;
		}
	}
	int nk = ke - kb;
	*ret_T = nk > 0 ? sT / nk : 0;
	*ret_U = nk > 0 ? sU / nk - m * dt * *ret_T : 0;
}

/* Fit free vibration with the lane's modes (plus a constant) on [i0, i1) of each signal;
 * Tikhonov-regularised because closely spaced modes are nearly collinear on short windows. */
static void fit_ringing(const struct pl_lane *l, double *const *sig, int n_sig, int i0, int i1, struct fit *f)
{
	memset(f, 0, sizeof(*f));
	f->i0 = i0;
	f->dt = l->dt;
	const struct wim_lane_cfg *lc = l->cfg;
	int nm = 0;
	for (int k = 0; k < lc->n_modes && nm < MAX_FIT_MODES; k++) {
		if (lc->modes[k].f_hz <= 0 || lc->modes[k].f_hz > 0.4 * l->rate_hz)
			continue;
		double w0 = 2 * M_PI * lc->modes[k].f_hz, z = lc->modes[k].zeta;
		f->sigma[nm] = z * w0;
		f->omega[nm] = w0 * sqrt(fmax(1 - z * z, 1e-6));
		nm++;
	}
	int n = i1 - i0, nu = 2 * nm + 1;
	if (nm == 0 || n < 2 * nu)
		return;
	f->n_modes = nm;
	double *A = calloc((size_t)n * nu, sizeof(double));
	double *B = calloc((size_t)n * n_sig, sizeof(double));
	double *X = calloc((size_t)nu * n_sig, sizeof(double));
	double scale[MAX_SIG];
	if (!A || !B || !X)
		goto out;
	/* basis e^(-σt)(cos ωt, sin ωt) by complex rotation, one exp and sincos per mode */
	for (int k = 0; k < nm; k++) {
		double zr = exp(-f->sigma[k] * l->dt) * cos(f->omega[k] * l->dt);
		double zi = exp(-f->sigma[k] * l->dt) * sin(f->omega[k] * l->dt);
		double re = 1, im = 0;
		for (int i = 0; i < n; i++) {
			A[(size_t)i * nu + 2 * k] = re;
			A[(size_t)i * nu + 2 * k + 1] = im;
			double nr = re * zr - im * zi;
			im = re * zi + im * zr;
			re = nr;
		}
	}
	for (int i = 0; i < n; i++)
		A[(size_t)i * nu + 2 * nm] = 1.0;
	double lambda = 0.05 * sqrt((double)n);
	/* each signal scaled to unit peak so that the regularisation weighs them alike */
	for (int s = 0; s < n_sig; s++) {
		scale[s] = 0;
		for (int i = 0; i < n; i++)
			scale[s] = fmax(scale[s], fabs(sig[s][i0 + i]));
		double inv = scale[s] > 0 ? 1.0 / scale[s] : 0;
		for (int i = 0; i < n; i++)
			B[(size_t)i * n_sig + s] = sig[s][i0 + i] * inv;
	}
	/* The normal equations (AᵀA + λ²I) X = AᵀB, solved by LAPACK: the regularisation bounds
	 * their condition number by n/λ² + 1 = 401 (basis values within ±1), so nothing is lost
	 * against a QR of the stacked system, which cost 20 times more (7.7 % of an offline
	 * run's instructions) */
	double AtA[(2 * MAX_FIT_MODES + 1) * (2 * MAX_FIT_MODES + 1)] = { 0 };
	double AtB[(2 * MAX_FIT_MODES + 1) * MAX_SIG] = { 0 };
	for (int i = 0; i < n; i++) {
		const double *ai = A + (size_t)i * nu, *bi = B + (size_t)i * n_sig;
		for (int a = 0; a < nu; a++) {
			for (int b = 0; b <= a; b++)
				AtA[a * nu + b] += ai[a] * ai[b];
			for (int sg = 0; sg < n_sig; sg++)
				AtB[a * n_sig + sg] += ai[a] * bi[sg];
		}
	}
	for (int a = 0; a < nu; a++) {
		AtA[a * nu + a] += lambda * lambda;
		for (int b = 0; b < a; b++)
			AtA[b * nu + a] = AtA[a * nu + b];
	}
	if (wim_la_solve(nu, n_sig, AtA, AtB, X) != 0)
		goto out;
	for (int s = 0; s < n_sig; s++)
		for (int k = 0; k < nm; k++) {
			f->c[s][k] = X[(size_t)(2 * k) * n_sig + s] * scale[s];
			f->d[s][k] = X[(size_t)(2 * k + 1) * n_sig + s] * scale[s];
		}
	f->ok = 1;
out:
	free(A);
	free(B);
	free(X);
}

struct hump {
	int lo, hi, c; /* extent and peak of the smoothed sum */
	double peak;
};

/* Axles: maxima of the smoothed sum above thr, split where the sum dips below half of the
 * smaller neighbouring maximum. */
static int find_humps(const double *ss, int n, double thr, struct hump *h, int max)
{
	int nh = 0;
	int i = 0;
	while (i < n && nh < max) {
		while (i < n && ss[i] <= thr)
			i++;
		if (i >= n)
			break;
		int lo = i;
		while (i < n && ss[i] > thr)
			i++;
		int hi = i; /* [lo, hi) above the threshold */
		/* local maxima inside, merged unless a deep dip separates them */
		int first = nh;
		for (int k = lo; k < hi && nh < max; k++) {
			bool is_max = (k == lo || ss[k] >= ss[k - 1]) && (k == hi - 1 || ss[k] > ss[k + 1]);
			if (!is_max)
				continue;
			if (nh > first) {
				struct hump *prev = &h[nh - 1];
				double dip = ss[prev->c];
				int dip_i = prev->c;
				for (int j = prev->c; j <= k; j++)
					if (ss[j] < dip) {
						dip = ss[j];
						dip_i = j;
					}
				if (dip > 0.5 * fmin(prev->peak, ss[k])) {
					if (ss[k] > prev->peak) {
						prev->peak = ss[k];
						prev->c = k;
					}
					continue;
				}
				prev->hi = dip_i;
				h[nh] = (struct hump){ .lo = dip_i, .hi = hi, .c = k, .peak = ss[k] };
				nh++;
				continue;
			}
			h[nh] = (struct hump){ .lo = lo, .hi = hi, .c = k, .peak = ss[k] };
			nh++;
		}
	}
	return nh;
}

/* the weight 1/F of an instant, relative to the plateau's mean force c0, with the fitted force
 * held within ±50 % of c0 */
static double force_weight(double c0, double f)
{
	return c0 / fmin(fmax(f, 0.5 * c0), 1.5 * c0);
}

/* the width a tyre load reaches the lamellae over: the lamellae and the gaps between them */
static double loaded_width_m(const struct wim_joint_geometry *g, double gap_m)
{
	return g->n_lamellae * g->lamella_width_m + (g->n_lamellae - 1) * gap_m;
}

/* The speed with the tyre force's own variation over the crossing taken out. The first-moment
 * times weight each instant by the tyre force F(t); a force that dips while the wheel is on the
 * joint (the lamellae lie below the pavement, the wheel drops and rebounds) weights the middle
 * lamella less than the outer ones and biases the timing by a few per cent, differently for
 * every axle type. While the whole patch is on the joint the lane sum is F(t) itself, so F is
 * fitted there as a quadratic in time (on the sum smoothed over one period of the dominant
 * mode), held at its ends outside, and the front and rear moments are taken of f/F and r/F,
 * which depend on the patch's position only. Returns the time difference in seconds, or 0 where
 * the plateau is shorter than two periods of the dominant mode (at speed, where the force
 * cannot change much over the crossing) or the fit is implausible. */
/* the longest tyre patch the stage reckons with: the patch is wholly on the joint while its
 * centre is within (total width − PATCH_MAX_M) / 2 of the joint's centre */
#define PATCH_MAX_M 0.30
/* a typical patch length, for the time variance of an axle's load (the axle's time) */
#define TREND_PATCH_M 0.20

static double normalised_dt(const struct pl_lane *l, double *const *sig, const double *ss, int n, int i0,
			    int i1, double tc_s, double v_mps, double width_m, int period,
			    const double T[2][2], const double U[2][2])
{
	double half_m = 0.5 * (width_m - PATCH_MAX_M);
	if (!(v_mps > 0) || half_m <= 0.02)
		return 0;
	double tcs = tc_s / l->dt, hs = half_m / v_mps / l->dt;
	int p0 = (int)ceil(tcs - hs), p1 = (int)floor(tcs + hs);
	if (p0 < i0)
		p0 = i0;
	if (p1 > i1 - 1)
		p1 = i1 - 1;
	if (p0 < 0 || p1 >= n || p1 - p0 < 2 * period)
		return 0;
	/* least squares c0 + c1 τ + c2 τ², τ = (i − tcs)/hs */
	double m[3][4] = { { 0 } };
	for (int i = p0; i <= p1; i++) {
		double tau = (i - tcs) / hs, ph[3] = { 1, tau, tau * tau };
		for (int r = 0; r < 3; r++) {
			for (int c = 0; c < 3; c++)
				m[r][c] += ph[r] * ph[c];
			m[r][3] += ph[r] * ss[i];
		}
	}
	for (int c = 0; c < 3; c++) { /* Gauss–Jordan, the matrix is positive definite */
		double piv = m[c][c];
		if (!(fabs(piv) > 1e-12))
			return 0;
		for (int k = c; k < 4; k++)
			m[c][k] /= piv;
		for (int r = 0; r < 3; r++)
			if (r != c) {
				double f = m[r][c];
				for (int k = c; k < 4; k++)
					m[r][k] -= f * m[c][k];
			}
	}
	double c0 = m[0][3], c1 = m[1][3], c2 = m[2][3];
	if (!(c0 > 0))
		return 0;
	/* the force over the plateau: its ends and, inside, its vertex stay within ±30 % */
	double fv[3] = { c0 - c1 + c2, c0 + c1 + c2, c0 };
	if (fabs(c2) > 1e-12 && fabs(c1 / (2 * c2)) < 1)
		fv[2] = c0 - c1 * c1 / (4 * c2);
	for (int k = 0; k < 3; k++)
		if (!(fv[k] > 0.7 * c0 && fv[k] < 1.3 * c0))
			return 0;
	/* Outside the plateau the tyre is on the outer lamellae and the pavement; above 40 km/h the
	 * ramps are short enough for the force's trend to carry on over their first part, so the
	 * quadratic runs on to τ = ±1.3 (bench, road B, first axles at 30-60 km/h: speed sd 1.02
	 * -> 0.80 %); slower, or farther out, the quadratic cannot follow the wheel hop and the
	 * speed gets worse (±1.3 at all speeds: road A 85.1 -> 78.6 % within 1 %) */
	double tmax = v_mps > 40 / 3.6 ? 1.3 : 1.0;
	double A[2] = { 0, 0 }, M[2] = { 0, 0 }, wb[2];
	for (int e = 0; e < 2; e++) {
		double tb = e ? tmax : -tmax, fb = c0 + c1 * tb + c2 * tb * tb;
		wb[e] = force_weight(c0, fb);
	}
	for (int i = i0; i < i1; i++) {
		double tau = (i - tcs) / hs;
		if (tau <= -tmax || tau >= tmax) {
			double wgt = wb[tau > 0];
			for (int sg = 0; sg < 2; sg++) {
				A[sg] += wgt * sig[sg][i];
				M[sg] += wgt * (double)i * sig[sg][i];
			}
			continue;
		}
		double fq = c0 + c1 * tau + c2 * tau * tau;
		double wgt = force_weight(c0, fq);
		for (int sg = 0; sg < 2; sg++) {
			A[sg] += wgt * sig[sg][i];
			M[sg] += wgt * (double)i * sig[sg][i];
		}
	}
	double w0 = wb[0], w1 = wb[1];
	for (int sg = 0; sg < 2; sg++) {
		A[sg] *= l->dt;
		M[sg] *= l->dt * l->dt;
		A[sg] += w1 * T[1][sg] - w0 * T[0][sg];
		M[sg] += w1 * (i1 * l->dt * T[1][sg] + U[1][sg]) - w0 * (i0 * l->dt * T[0][sg] + U[0][sg]);
	}
	if (!(A[0] > 0 && A[1] > 0))
		return 0;
	return M[1] / A[1] - M[0] / A[0];
}

/* How much the tyre force varied while the whole patch (up to PATCH_MAX_M, as in normalised_dt)
 * was on the joint, (max − min) / mean of the smoothed sum ss around the axle's centre (sample
 * tcs) at speed v_mps: what disturbs the moments' speed. 1 where nothing can be said. */
static double force_variation(const double *ss, int n, double tcs, double v_mps, double width_m, double dt)
{
	if (!(v_mps > 0.5 && v_mps < 75))
		return 1.0;
	double hs = 0.5 * (width_m - PATCH_MAX_M) / v_mps / dt;
	double fmin_kn = INFINITY, fmax_kn = -INFINITY, fsum = 0;
	int cnt = 0;
	for (int i = (int)ceil(tcs - hs); i <= (int)floor(tcs + hs); i++)
		if (i >= 0 && i < n) {
			fmin_kn = fmin(fmin_kn, ss[i]);
			fmax_kn = fmax(fmax_kn, ss[i]);
			fsum += ss[i];
			cnt++;
		}
	return cnt > 0 && fsum > 0 ? (fmax_kn - fmin_kn) / (fsum / cnt) : 1.0;
}

/* y = x averaged over bx samples, centred (truncated at the ends) */
static void moving_average(const double *x, double *y, int n, int bx)
{
	double acc = 0;
	for (int i = 0; i < n + bx / 2; i++) {
		if (i < n)
			acc += x[i];
		if (i - bx >= 0)
			acc -= x[i - bx];
		int j = i - bx / 2;
		if (j >= 0 && j < n)
			y[j] = acc / bx;
	}
}

/* An axle's speed from the moments scatters by ~0.9 % when its tyre force is steady over the
 * crossing and by ~1.5 % more for every 10 % the force varies (the rig, both road classes:
 * hopping and pitching axles, whose moments the varying force weights unevenly) */
#define SPEED_SD0_REL 0.009
#define SPEED_SD_PER_VAR 0.15
/* ... and the load cells' noise adds SPEED_SD_NOISE_GAIN · σ_sum / load · √(v / 110 km/h), σ_sum
 * the lane sum's idle noise: the moment times take it over the whole window, whose samples grow
 * as 1/v while K/v shrinks. The gain is the rig's cars at 90-130 km/h: sd 0.72 % with the
 * sensor noise, 0.49 % without (docs/correction.md), so 0.53 % from the noise for their 6.5 kN
 * axles at σ_sum 0.049 kN. A light axle then counts for less than its load alone says, in the
 * vehicle's line and against the centroid in the blend zone (bench, vehicles within 1 %: road A
 * unchanged, road B +1; the other seeds +1 to +2 on three of four captures, 0 on one). */
#define SPEED_SD_NOISE_GAIN 0.7
/* the load centroid's speed (level_speed) scatters by 0.05-0.3 % whatever the force does, up to
 * 60 km/h (bench, both roads) */
#define SPEED_SD_LEVEL_REL 0.003
/* the speed of an axle whose tyre landed on the joint or left it half-way (speed_partial) */
#define SPEED_SD_PARTIAL_REL 1.0

/* Above level_speed_max_kmh the centroid's smoothing spans more of the patch's travel: its
 * speed scatters by ~0.85 % per axle at 70-80 km/h and from 80 km/h on reads low by a growing
 * amount (bench, both roads, vehicles at 80-85 and 85-90 km/h: -0.8 and -1.3 % mean), which is
 * taken as scatter growing by 0.3 % per km/h (tried: 0.1 and 0.2 % per km/h, blending up to
 * 90 km/h; docs/correction.md) */
static double level_sd_fast_rel(double v_kmh)
{
	return 0.0085 + 0.003 * fmax(v_kmh - 80.0, 0.0);
}

/* The centroid alone: from 60 km/h on its scatter and its bias by kind of axle grow (single-tyre
 * steer axles at 65-70 km/h read ~-1 %), so its expected scatter rises linearly to the blend
 * zone's at 70 km/h. With 0.3 % up to 70 km/h a steer axle's bias passed for the vehicle's
 * deceleration (the line through its axles then had a "significant" slope); the rise moved the
 * bench's vehicles within 1 % from 518 to 520 of 548 on road A and 486 to 488 on road B. */
static double level_sd_rel(double v_kmh)
{
	double r = fmin(fmax((v_kmh - 60.0) / 10.0, 0.0), 1.0);
	return SPEED_SD_LEVEL_REL + r * (level_sd_fast_rel(70.0) - SPEED_SD_LEVEL_REL);
}

/* How many of the lane's modes (the strongest first) the centroid's signals are smoothed over,
 * one moving average of one period each (the first before the ratio, the others after it): the
 * first alone leaves the second mode's ringing in the centroid at 40-60 km/h (bench, road A,
 * vehicles at 40-60 km/h more than 1 % off their speed: 17 of 71 with one), a third makes the
 * smoothing's span 25 ms instead of 17 ms and biases the passages from 55 km/h on (vehicles at
 * 55-70 km/h within 1 % on both roads: 74.7 % with three, 98.7 % with two; docs/correction.md) */
#define LEVEL_MODES 2

/* The centroid's passages are searched where the lane sum is above this share of its peak: a
 * hopping wheel lands on the joint lightly, its first passage at 20-30 % of its peak */
#define LEVEL_S_MIN_REL 0.15

/* The centroid's speed is kept within LEVEL_TOL_REL of the moments' in the blend zone (further
 * off, its smoothing or a passage found in ringing has thrown it), and below level_speed_max_kmh
 * within a factor LEVEL_RATIO_MAX: there the moments are what is off when the two disagree, a
 * hopping wheel's by up to 2.3 times (the bench and two more seeds per road, axles below 70 km/h
 * whose two speeds were more than 10 % apart: every one of 81 centroids within -4.4..+2.3 % of
 * the truth, the moments 6.6-58 % off; docs/correction.md) */
#define LEVEL_TOL_REL 0.1
#define LEVEL_RATIO_MAX 3.0

/* From processing.level_fit_min_kmh (the moments' speed) on, the centroid's speed is not taken from its
 * passages but fitted (level_fit): the smoothing then spans more of the patch's travel than the
 * passages' symmetry survives, and the fit models it. It is fitted where the smoothed lane sum is
 * above LEVEL_FIT_REL of its peak (the ratio is noisy and the smoothing's edges lie below), with
 * the patch length free within [PATCH_FIT_MIN_M, PATCH_FIT_MAX_M]. */
#define LEVEL_FIT_REL 0.5
#define PATCH_FIT_MIN_M 0.05
#define PATCH_FIT_MAX_M 0.40
#define LEVEL_FIT_ITER 30
/* In the blend zone the fit reads fast on light axles: cars' by 0.7 %, motorcycles' by 1.4 % at
 * 70-90 km/h (sd 0.8-0.9 %), trucks' and buses' by 0.2-0.4 % (sd 0.1-0.4 %), vans' not (the rig's
 * class A traffic on a smooth road: the error is the model's, not the road's). There an axle
 * lighter than this (uncalibrated) keeps its passages: the vehicles more than 1 % off their speed
 * on the bench's captures and two more seeds per road went from 287 with the fit on every axle to
 * 235 with it from 12 kN (239 from 8 kN, 237 from 20 kN; 308 without the fit). */
#define LEVEL_FIT_MIN_KN 12.0

/* The fitted centroid's speed scatters by ~0.25-0.4 % per axle up to 80 km/h on the class A road
 * and 0.6-0.9 % on class B, and from 80 km/h on by more and more, up to ~1.2 % at 90 (bench,
 * axles' own speeds against the truth; docs/correction.md) */
static double level_fit_sd_rel(double v_kmh)
{
	return 0.005 + 0.001 * fmax(v_kmh - 75.0, 0.0);
}

/* the samples in one period of the lane's mode m, 0 where it has none */
static int mode_box(const struct pl_lane *l, int m)
{
	const struct wim_lane_cfg *lc = l->cfg;
	return m < lc->n_modes && lc->modes[m].f_hz > 0 ? (int)lround(l->rate_hz / lc->modes[m].f_hz) : 0;
}

/* x smoothed in place by moving averages of one period of each of the lane's modes m0..m1-1
 * (centred), with tmp as scratch */
static void smooth_modes(const struct pl_lane *l, double *x, double *tmp, int n, int m0, int m1)
{
	for (int m = m0; m < m1 && m < l->cfg->n_modes; m++) {
		int bx = mode_box(l, m);
		if (bx < 2)
			continue;
		memcpy(tmp, x, (size_t)n * sizeof(double));
		moving_average(tmp, x, n, bx);
	}
}

/* the cumulative pressure of the patch, 1 − u⁴ over u ∈ [−1, 1] (the rig's and seed 000's
 * 4th-order distribution), unnormalised (total 1.6) */
static double patch_cum(double u)
{
	/* plain comparisons: the model's innermost loop (fmin/fmax are calls) */
	u = u < -1.0 ? -1.0 : u > 1.0 ? 1.0 : u;
	double u2 = u * u;
	return u - u * u2 * u2 / 5;
}

/* The centroid a steady tyre force at v_mps gives over m samples, the patch's centre at the
 * middle lamella at sample t0, smoothed exactly as level_speed smooths the measured one (the
 * sums first, the ratio after), in y and s; tmp scratch (m). The patch of length pl_m carries
 * the rig's and seed 000's pressure 1 − u⁴ along its length; what lies over a gap is carried by
 * the rest (the tyre bridges it), what lies beyond the joint by the pavement. Per sample the
 * lamellae's share of the load goes to s and their moment (share × position) to y. */
static void level_model(const struct pl_lane *l, double v_mps, double t0, double pl_m, int m, double *y,
			double *s, double *tmp)
{
	const struct wim_joint_geometry *g = &l->cfg->geom;
	double pitch = g->lamella_width_m + l->gap_m, half = 0.5 * wim_joint_total_width_m(g, l->gap_m);
	double k = 2 / pl_m, hw = 0.5 * g->lamella_width_m, g1 = patch_cum(1.0), peak = 0;
	int nl = g->n_lamellae < WIM_MAX_LAMELLAE ? g->n_lamellae : WIM_MAX_LAMELLAE;
	double xl[WIM_MAX_LAMELLAE];
	for (int j = 0; j < nl; j++)
		xl[j] = (j - 0.5 * (nl - 1)) * pitch;
	for (int i = 0; i < m; i++) {
		double x = v_mps * (i - t0) * l->dt, lam = 0, mom = 0;
		double sup = (patch_cum(k * (-half - x)) + g1) + (g1 - patch_cum(k * (half - x)));
		for (int j = 0; j < nl; j++) {
			double sh = patch_cum(k * (xl[j] + hw - x)) - patch_cum(k * (xl[j] - hw - x));
			lam += sh;
			mom += sh * xl[j];
		}
		sup += lam;
		double inv = sup > 1e-12 ? 1 / sup : 0;
		s[i] = lam * inv;
		y[i] = mom * inv;
	}
	smooth_modes(l, y, tmp, m, 0, 1);
	smooth_modes(l, s, tmp, m, 0, 1);
	for (int i = 0; i < m; i++)
		peak = s[i] > peak ? s[i] : peak;
	for (int i = 0; i < m; i++)
		y[i] = s[i] > 0.05 * peak ? y[i] / s[i] : 0;
	smooth_modes(l, y, tmp, m, 1, LEVEL_MODES);
}

/* the weighted squared misfit of the model (level_model into ym) to the measured centroid y_m
 * where the smoothed sum s is above LEVEL_FIT_REL of its peak, weighted by s */
static double level_misfit(const struct pl_lane *l, const double *p, int m, const double *y_m,
			   const double *s, double s_fit, double *ym, double *sm, double *tmp)
{
	level_model(l, p[0], p[1], p[2], m, ym, sm, tmp);
	double c = 0;
	for (int i = 0; i < m; i++)
		if (s[i] > s_fit) {
			double r = s[i] * (y_m[i] - ym[i]);
			c += r * r;
		}
	return c;
}

/* The speed (m/s) from a least-squares fit of the modelled centroid (level_model: speed, time and
 * patch length free; Levenberg–Marquardt with a numerical Jacobian) to the measured one y_m over
 * m samples, from v0 and the sample t0 of the centroid's rising zero crossing; 0 where it fails.
 * work: 6 × m doubles. The tyre force cancels in the ratio as it does for the passages; what the
 * fit adds is the smoothing's own effect on the centroid's shape, which moves the passages from
 * about 60 km/h on. */
static double level_fit(const struct pl_lane *l, const double *y_m, const double *s, int m, double peak,
			double v0, double t0, double *work)
{
	/* ym holds the model at p; a trial step's model goes to jac[0], which the normal equations
	 * no longer need, and takes ym's place when the step is kept */
	double *ym = work, *sm = work + m, *tmp = work + 2 * m;
	double *jac[3] = { work + 3 * m, work + 4 * m, work + 5 * m };
	double s_fit = LEVEL_FIT_REL * peak, p[3] = { v0, t0, 0.2 }, lambda = 1e-3;
	int rows = 0;
	for (int i = 0; i < m; i++)
		rows += s[i] > s_fit;
	if (rows < 6)
		return 0;
	double cost = level_misfit(l, p, m, y_m, s, s_fit, ym, sm, tmp);
	for (int it = 0; it < LEVEL_FIT_ITER; it++) {
		const double h[3] = { 1e-4 * p[0], 0.01, 1e-3 };
		for (int k = 0; k < 3; k++) {
			double q[3] = { p[0], p[1], p[2] };
			q[k] += h[k];
			level_model(l, q[0], q[1], q[2], m, jac[k], sm, tmp);
			for (int i = 0; i < m; i++)
				jac[k][i] = (jac[k][i] - ym[i]) / h[k];
		}
		double JtJ[9] = { 0 }, Jtr[3] = { 0 };
		for (int i = 0; i < m; i++) {
			if (!(s[i] > s_fit))
				continue;
			double w2 = s[i] * s[i], r = y_m[i] - ym[i];
			for (int a = 0; a < 3; a++) {
				Jtr[a] += w2 * jac[a][i] * r;
				for (int b = 0; b < 3; b++)
					JtJ[3 * a + b] += w2 * jac[a][i] * jac[b][i];
			}
		}
		bool improved = false, done = false;
		for (int tries = 0; tries < 8 && !improved; tries++) {
			double A[9], dp[3];
			memcpy(A, JtJ, sizeof(A));
			for (int a = 0; a < 3; a++)
				A[4 * a] *= 1 + lambda;
			if (wim_la_solve(3, 1, A, Jtr, dp) != 0)
				return 0;
			/* a step this small is convergence: trying smaller ones only costs models */
			if (fabs(dp[0]) < 1e-6 * p[0] && fabs(dp[1]) < 1e-3 && fabs(dp[2]) < 1e-5) {
				done = true;
				break;
			}
			double q[3] = { p[0] + dp[0], p[1] + dp[1], p[2] + dp[2] };
			q[2] = fmin(fmax(q[2], PATCH_FIT_MIN_M), PATCH_FIT_MAX_M);
			if (!(q[0] > 0.5 && q[0] < 75))
				return 0;
			double c1 = level_misfit(l, q, m, y_m, s, s_fit, jac[0], sm, tmp);
			if (c1 < cost) {
				done = fabs(q[0] / p[0] - 1) < 1e-6;
				memcpy(p, q, sizeof(p));
				cost = c1;
				lambda *= 0.3;
				improved = true;
				double *t = ym;
				ym = jac[0];
				jac[0] = t;
			} else {
				lambda *= 10;
			}
		}
		if (!improved || done)
			break;
	}
	return p[0];
}

/* The load centroid along the bars that level_speed formed over m samples (in its work): y (m),
 * the lane sum smoothed s, the axle's centre c (a sample of the m), the sum's peak */
struct centroid {
	double *y, *s;
	int m, c;
	double peak;
};

/* The sample i nearest to c (the earlier one first at a tie) in [lo, hi − 1) where the centroid y
 * rises through zero (y[i] ≤ 0 < y[i + 1]) with the sum s above s_min at both; −1 if none. */
static int rising_crossing(const double *y, const double *s, int lo, int hi, int c, double s_min)
{
	for (int d = 0; c - d >= lo || c + d < hi; d++)
		for (int sg = -1; sg <= 1; sg += 2) {
			int i = c + sg * d;
			if (i >= lo && i + 1 < hi && s[i] > s_min && s[i + 1] > s_min && y[i] <= 0 &&
			    y[i + 1] > 0)
				return i;
		}
	return -1;
}

/* The sample (fractional) where the centroid y first passes level lev, searched from sample k in
 * steps of st (±1) while the sum s stays above s_min; -1 if it does not. */
static double level_time(const double *y_m, const double *s, int lo, int hi, int k, int st, double lev,
			 double s_min)
{
	double yp = 0;
	for (int i = k; i >= lo && i < hi; i += st) {
		if (!(s[i] > s_min))
			return -1;
		double y = y_m[i];
		if (i != k && (yp - lev) * (y - lev) <= 0)
			return (i - st) + st * (yp - lev) / (yp - y);
		yp = y;
	}
	return -1;
}

/* The speed from the load centroid y along the bars, the lever rule's (L_bar/2)·(R − F)/(R + F) of
 * the rear and front sums, valid where the lane sum s is loaded. With the patch centred on the middle
 * of the gap between two lamellae the patch loads both equally, whatever its length, pressure or
 * force, so the centroid is then at the gap's centre, ±pitch/2 from the middle lamella; the
 * times of those two passages are pitch/v apart. The tyre force F(t) multiplies every lamella's
 * share alike and cancels in the ratio. The smoothing keeps each passage's time where the
 * centroid's change is locally symmetric about it, which holds while the smoothing spans less
 * than the patch's travel between touching the third lamella: hence the speed limit. Returns
 * m/s, or 0 where a passage is not found on the loaded part of the hump [lo, hi) around the
 * axle's centre c (the sum above LEVEL_S_MIN_REL of its peak). The centroid is formed over the
 * hump and the smoothing's reach around it only, in work (3 × n doubles, left there for
 * level_fit_speed with their span in *ret_cen): slow vehicles' events
 * are long.
 * *ret_partial: exactly one of the two passages was found (the tyre landed on the joint or left
 * it half-way). */
static double level_speed(const struct pl_lane *l, double *const *sig, const double *S, int n, int lo, int hi,
			  int c, double pitch, double *work, bool *ret_partial, struct centroid *ret_cen)
{
	*ret_partial = false;
	*ret_cen = (struct centroid){ 0 };
	const struct wim_lane_cfg *lc = l->cfg;
	/* without identified modes nothing says what to smooth out: the moments' speed stays */
	if (lc->n_modes < 1)
		return 0;
	int reach = 2;
	for (int m = 0; m < LEVEL_MODES; m++)
		reach += mode_box(l, m);
	int r0 = lo - reach > 0 ? lo - reach : 0, r1 = hi + reach < n ? hi + reach : n, m = r1 - r0;
	if (c < lo || c >= hi || m < 2)
		return 0;
	double *y_m = work, *s = work + m, *tmp = work + 2 * m;
	for (int i = 0; i < m; i++) {
		y_m[i] = sig[1][r0 + i] - sig[0][r0 + i];
		s[i] = S[r0 + i];
	}
	/* the dominant mode's ringing is taken out of both sums before the ratio, the next modes'
	 * out of the centroid after it: smoothing the sums over all three first lets the tyre
	 * force's variation within the smoothing's span (~25 ms) shift the passages (a car on road
	 * B at 35 km/h read 0.6-1.2 % slow), smoothing the raw ratio leaves the dominant mode's
	 * ringing in it (+0.5 % on the same car) */
	smooth_modes(l, y_m, tmp, m, 0, 1);
	smooth_modes(l, s, tmp, m, 0, 1);
	const struct wim_joint_geometry *g = &lc->geom;
	double half_l = wim_joint_bearing_x_m(g, l->gap_m, WIM_END_REAR), peak = 0;
	for (int i = lo - r0; i < hi - r0; i++)
		peak = fmax(peak, s[i]);
	if (!(peak > 0))
		return 0;
	for (int i = 0; i < m; i++)
		y_m[i] = s[i] > 0.05 * peak ? g->direction * half_l * y_m[i] / s[i] : 0;
	smooth_modes(l, y_m, tmp, m, 1, LEVEL_MODES);
	double s_min = LEVEL_S_MIN_REL * peak;
	/* the passages are searched from the centroid's rising zero crossing nearest to the axle's
	 * centre: where the tyre force varies strongly (a hopping wheel), the lane sum's first-moment
	 * time lies well off the joint's middle, up to beyond a passage */
	int st = rising_crossing(y_m, s, lo - r0, hi - r0, c - r0, s_min);
	st = st >= 0 ? st : c - r0;
	double ta = level_time(y_m, s, lo - r0, hi - r0, st, -1, -0.5 * pitch, s_min);
	double tb = level_time(y_m, s, lo - r0, hi - r0, st, +1, +0.5 * pitch, s_min);
	*ret_partial = (ta < 0) != (tb < 0);
	if (ta < 0 || tb < 0 || !(tb > ta))
		return 0;
	*ret_cen = (struct centroid){ y_m, s, m, c - r0, peak };
	return pitch / ((tb - ta) * l->dt);
}

/* The centroid's speed fitted (level_fit) on what level_speed left in cen, from the moments' speed
 * v0 and the rising zero crossing nearest to the axle's centre on the part it is fitted on;
 * work: 6 × cen->m doubles (after level_speed's 3 × m). 0 where it fails. */
static double level_fit_speed(const struct pl_lane *l, const struct centroid *cen, double v0, double *work)
{
	const double *y = cen->y, *s = cen->s;
	int m = cen->m, c = cen->c;
	if (m < 2 || c < 0 || c >= m)
		return 0;
	double s_fit = LEVEL_FIT_REL * cen->peak;
	int hit = rising_crossing(y, s, 0, m, c, s_fit);
	double t0 = hit >= 0 ? hit + y[hit] / (y[hit] - y[hit + 1]) : c;
	/* the model is needed where it is fitted and the smoothing's reach around it only */
	int f0 = -1, f1 = -1, reach = 2;
	for (int i = 0; i < m; i++)
		if (s[i] > s_fit) {
			f0 = f0 < 0 ? i : f0;
			f1 = i + 1;
		}
	for (int k = 0; k < LEVEL_MODES; k++)
		if (mode_box(l, k) > 0)
			reach += mode_box(l, k) / 2 + 1;
	if (f0 < 0)
		return 0;
	int w0 = f0 - reach > 0 ? f0 - reach : 0, w1 = f1 + reach < m ? f1 + reach : m;
	return level_fit(l, y + w0, s + w0, w1 - w0, cen->peak, v0, t0 - w0, work);
}

#define DECONV_HALF_MIN_M 0.75 /* the half-tracks searched: 1.5-2.2 m tracks */
#define DECONV_HALF_MAX_M 1.10
#define DECONV_HALF_TOL_M 0.01
#define DECONV_TAIL_S 0.05 /* the misfit is taken over the crossing and this long after it */
#define DECONV_EDGE 8 /* samples the crossing must stay clear of the window's edges */
#define DECONV_SD_REL 0.004 /* the deconvolved centroid's expected scatter (bench: rms 0.5 %) */
#define DECONV_FIT_AXLES 32 /* the health's fit ratio: a running geometric mean over about these */

/* The load centroid's speed from the lamella loads deconvolved from the bearings (the lane's
 * response, wim/response.h): the window of dc_n samples centred on the axle's centre kc (or
 * ending at the newest sample), the tyres at the bars' place s_c ± the half-track whose loads
 * explain the bearings best over the crossing [klo, khi) (a grid and parabolic steps), then the
 * centroid Σ x_j p_j / Σ p_j along the direction of travel and its passages of ∓pitch/2 (the
 * gap centres of the middle lamella's pitch), pitch / v apart. As level_speed's centroid the
 * tyre force cancels in it, but nothing needs smoothing: the joint's ringing is in the model.
 * Returns m/s, 0 where the window does not fit the ring or a passage is missing. */
static double deconv_speed(struct pl_lane *l, int64_t kc, int64_t klo, int64_t khi, double y_seg_m,
			   double pitch)
{
	const struct wim_joint_geometry *g = &l->cfg->geom;
	int n = l->dc_n, no = l->n_bearings, nl = l->resp.n_lamellae;
	if (!l->dc || l->rate_hz != (uint32_t)lround(l->resp.rate_hz))
		return 0;
	int64_t start = kc - n / 2, oldest = l->k - (int64_t)l->ring_n + 1;
	if (start + n > l->k)
		start = l->k - n;
	if (start < oldest || klo < start + DECONV_EDGE || khi > start + n - DECONV_EDGE)
		return 0;
	for (int i = 0; i < n; i++) {
		const float *c = l->cond + pl_ring_pos(l, start + i) * (size_t)l->n_slots;
		for (int o = 0; o < no; o++)
			l->dc_y[(size_t)o * n + i] = c[o];
	}
	wim_deconv_set_outputs(l->dc, l->dc_y);
	double L = g->segment_length_m, s_c = y_seg_m / L - 0.5;
	int lo = (int)(klo - start), hi = (int)(khi - start) + (int)(DECONV_TAIL_S * l->rate_hz);
	hi = hi < n ? hi : n;
	double misfit = NAN;
	wim_deconv_track(l->dc, s_c, DECONV_HALF_MIN_M / L, DECONV_HALF_MAX_M / L, DECONV_HALF_TOL_M / L, lo,
			 hi, l->dc_p, &misfit);
	/* how well the response explains the crossing: the misfit over what the load cells' idle
	 * noise leaves in the band, its geometric mean over about the last DECONV_FIT_AXLES axles
	 * in the lane's health (a response that no longer fits the joint shows there first) */
	double noise = 0;
	for (int o = 0; o < no; o++)
		noise += l->chp[o]->var_kn2;
	noise *= wim_deconv_band_share(l->dc) * (hi - lo);
	if (misfit > 0 && noise > 0 && isfinite(misfit / noise)) {
		double a = l->dc_fit_n < DECONV_FIT_AXLES ? 1.0 / (double)(l->dc_fit_n + 1)
							  : 1.0 / DECONV_FIT_AXLES;
		l->dc_fit_log += a * (log(misfit / noise) - l->dc_fit_log);
		l->dc_fit_n++;
		l->h.deconv_fit_ratio = exp(l->dc_fit_log);
	}
	/* the centroid along the direction of travel where the loads are above LEVEL_S_MIN_REL of
	 * their peak over the crossing, and its first rising passages of -pitch/2 and +pitch/2 */
	int c0 = (int)(klo - start), c1 = (int)(khi - start);
	double peak = 0;
	for (int i = c0; i < c1; i++) {
		double t = 0;
		for (int j = 0; j < nl; j++)
			t += l->dc_p[(size_t)j * n + i];
		peak = fmax(peak, t);
	}
	if (!(peak > 0))
		return 0;
	double t_pass[2] = { -1, -1 }, xp = NAN;
	int want = 0;
	for (int i = c0; i < c1 && want < 2; i++) {
		double t = 0, m = 0;
		for (int j = 0; j < nl; j++) {
			double pj = l->dc_p[(size_t)j * n + i];
			t += pj;
			m += pj * g->direction * (j - 0.5 * (nl - 1)) * pitch;
		}
		if (!(t > LEVEL_S_MIN_REL * peak)) {
			xp = NAN;
			continue;
		}
		double x = m / t, lev = (want - 0.5) * pitch;
		if (!isnan(xp) && xp < lev && x >= lev)
			t_pass[want++] = i - 1 + (lev - xp) / (x - xp);
		xp = x;
	}
	if (want < 2 || !(t_pass[1] > t_pass[0]))
		return 0;
	return pitch / ((t_pass[1] - t_pass[0]) * l->dt);
}

/* the moments' speed (m/s) from a window's corrected integrals A and first moments M of the
 * front and rear sums (signals 0 and 1): K over the rear's first-moment time less the front's, 0
 * where that is not positive */
static double moments_v(const double *A, const double *M, int direction, double K)
{
	double tf = A[0] != 0 ? M[0] / A[0] : 0, tr = A[1] != 0 ? M[1] / A[1] : 0;
	double dtfr = direction * (tr - tf);
	return dtfr > 0 ? K / dtfr : 0;
}

/* moments_v where it is plausible (0.5-75 m/s), else 0 */
static double moments_speed(const double *A, const double *M, int direction, double K)
{
	double v = moments_v(A, M, direction, K);
	return v > 0.5 && v < 75 ? v : 0;
}

/* the nearer of hump a's neighbours (by their peaks' times) */
static int nearer_hump(const struct hump *hu, int na, int a)
{
	if (a == 0)
		return 1;
	if (a == na - 1)
		return na - 2;
	return hu[a].c - hu[a - 1].c < hu[a + 1].c - hu[a].c ? a - 1 : a + 1;
}

/* the hump with the largest area (a excluded) whose moments give a speed, -1 if none does: a
 * hopping wheel's moments can read far too fast and still plausibly, a heavy axle's cannot */
static int heaviest_timed(const double (*AA)[MAX_SIG], const double (*MM)[MAX_SIG], int na, int a,
			  int direction, double K)
{
	int best = -1;
	for (int b = 0; b < na; b++)
		if (b != a && moments_speed(AA[b], MM[b], direction, K) > 0 &&
		    (best < 0 || AA[b][0] + AA[b][1] > AA[best][0] + AA[best][1]))
			best = b;
	return best;
}

int pl_event_analyse(struct wim_pipeline *p, struct pl_lane *l, int64_t k0, int64_t k1, uint32_t flags,
		     uint32_t event_id)
{
	const struct wim_processing_cfg *pc = &p->cfg->processing;
	const struct wim_lane_cfg *lc = l->cfg;
	const struct wim_joint_geometry *g = &lc->geom;
	int n = (int)(k1 - k0);
	int nb = l->n_bars, n_sig = 2 + nb;
	double *w = p->work;
	double *sig[MAX_SIG], *S = w + (size_t)n * n_sig, *ss = S + n;
	for (int s = 0; s < n_sig; s++)
		sig[s] = w + (size_t)s * n;
	for (int i = 0; i < n; i++) {
		size_t pos = pl_ring_pos(l, k0 + i);
		const float *c = l->cond + pos * (size_t)l->n_slots;
		double fsum = 0, rsum = 0;
		for (int b = 0; b < nb; b++) {
			fsum += c[2 * b];
			rsum += c[2 * b + 1];
			sig[2 + b][i] = (double)c[2 * b] + c[2 * b + 1];
		}
		sig[0][i] = fsum;
		sig[1][i] = rsum;
		S[i] = fsum + rsum;
		if (l->bad[pos] & PL_BAD_SENSOR)
			flags |= WIM_FLAG_SENSOR_FAULT;
		if (l->bad[pos] & PL_BAD_DATA_GAP)
			flags |= WIM_FLAG_DATA_GAP;
	}
	/* a bearing that does not move while the lane is loaded is dead or stuck, even before
	 * its status has had time to say so */
	{
		/* plain comparisons: the values are finite (a NaN sample is stored as 0) */
		double smin = INFINITY, smax = -INFINITY;
		for (int i = 0; i < n; i++) {
			smin = S[i] < smin ? S[i] : smin;
			smax = S[i] > smax ? S[i] : smax;
		}
		if (smax - smin > 10 * pc->detect_on_kn) {
			float cmin[PL_MAX_SLOTS], cmax[PL_MAX_SLOTS];
			for (int b = 0; b < l->n_bearings; b++) {
				cmin[b] = INFINITY;
				cmax[b] = -INFINITY;
			}
			size_t pos = pl_ring_pos(l, k0);
			for (int i = 0; i < n; i++) {
				const float *c = l->cond + pos * (size_t)l->n_slots;
				for (int b = 0; b < l->n_bearings; b++) {
					cmin[b] = c[b] < cmin[b] ? c[b] : cmin[b];
					cmax[b] = c[b] > cmax[b] ? c[b] : cmax[b];
				}
				if (++pos == l->ring_n)
					pos = 0;
			}
			for (int b = 0; b < l->n_bearings; b++)
				if (cmax[b] - cmin[b] < 0.01 * (smax - smin))
					flags |= WIM_FLAG_SENSOR_FAULT;
		}
	}
	/* smoothing over one period of the dominant mode cancels its ringing */
	double f_dom = lc->n_modes > 0 ? lc->modes[0].f_hz : 100.0;
	int box = (int)lround(l->rate_hz / f_dom);
	if (box < 1)
		box = 1;
	moving_average(S, ss, n, box);
	/* humps are axles only if they stand out: ringing leaking through the smoothing makes
	 * short, low humps after heavy axles */
	double smax = 0;
	for (int i = 0; i < n; i++)
		smax = fmax(smax, ss[i]);
	double thr = fmax(fmax(0.75 * pc->detect_on_kn, 3 * l->noise_sum_kn), 0.04 * smax);
	/* the raw humps include the ringing's small ones after each axle: room for several per
	 * axle, so that they do not take the place of later axles */
	struct hump hu_all[HUMPS_RAW_MAX], hu[PL_MAX_EVENT_AXLES];
	int n_all = find_humps(ss, n, thr, hu_all, HUMPS_RAW_MAX), na = 0;
	if (n_all == HUMPS_RAW_MAX) /* humps beyond the last found are not measured */
		flags |= WIM_FLAG_PARTIAL;
	int min_width = (int)(0.006 * l->rate_hz);
	for (int i = 0; i < n_all; i++) {
		int width = 0;
		for (int k = hu_all[i].lo; k < hu_all[i].hi; k++)
			width += ss[k] > 0.5 * hu_all[i].peak;
		bool axle = width >= min_width && hu_all[i].peak > fmax(pc->detect_on_kn, 0.05 * smax);
		if (axle && na == PL_MAX_EVENT_AXLES) {
			flags |= WIM_FLAG_PARTIAL; /* more axles in one event than are measured */
			break;
		}
		if (axle)
			hu[na++] = hu_all[i];
		else if (na > 0)
			hu[na - 1].hi = hu_all[i].hi; /* its samples stay with the axle before */
	}
	if (na == 0)
		return 0;
	/* A hump ends where the tyre has left the joint: at speed the smoothed sum stays above the
	 * threshold for a while in ringing that leaks through the smoothing (the modes other than
	 * the dominant one), and a window edge placed late lengthens the lever arm of the tail
	 * fit's error on the moment times (a van at 105-125 km/h on a smooth road: speed error
	 * sd 2.6 % -> 0.8 %). The crossing is located by the half-height width of the hump, which
	 * is the loaded width over the speed whatever the patch length; the tyre is on the joint
	 * within half the total width plus half the longest patch of the crossing's middle, and
	 * the smoothed sum half a box longer. The window margin (box/2 + 2 ms) follows. What the
	 * window holds after the tyre has left is ringing and the sensors' noise, whose lever arm
	 * on the moment times is long: a car's or van's speed at 90-130 km/h scattered by 0.7-1.1 %
	 * with the rig's 0.02 kN of noise and by 0.5 % without it. 25 % allowed on the hump's speed
	 * beyond that cost light vehicles' speeds (bench: 87.5 -> 88.6 % within 1 % on road A
	 * without it); the fit's tail carried back to the tyre's exit instead of the samples was
	 * worse still (the identified modes do not model the first milliseconds after it). A hump
	 * only ever shrinks, and never past its peak. */
	double wt_m = wim_joint_total_width_m(g, l->gap_m); /* the joint's total width now */
	{
		double loaded = loaded_width_m(g, l->gap_m);
		for (int a = 0; a < na; a++) {
			int first = -1, last = -1;
			for (int k = hu[a].lo; k < hu[a].hi; k++)
				if (ss[k] > 0.5 * hu[a].peak) {
					if (first < 0)
						first = k;
					last = k;
				}
			if (first < 0 || last <= first)
				continue;
			double v_est = loaded / ((last - first + 1) * l->dt);
			double mid = 0.5 * (first + last);
			int ext = (int)ceil(0.5 * (wt_m + PATCH_MAX_M) / v_est / l->dt) + box / 2 + 1;
			int hi = (int)ceil(mid) + ext, lo = (int)floor(mid) - ext;
			if (hi < hu[a].hi && hi > hu[a].c)
				hu[a].hi = hi;
			if (lo > hu[a].lo && lo < hu[a].c)
				hu[a].lo = lo;
		}
	}
	/* Windows: each axle from just before its hump to just after it, so that noise over long
	 * quiet stretches does not enter its moments. The ringing present at a window's start
	 * and end is the free vibration fitted in the quiet interval around it; its tail
	 * integrals are the momentum entering and leaving the window, averaged over one period of
	 * the dominant mode's window edges (mean_tail); where the quiet interval is shorter than
	 * that, the edge goes where that momentum is smallest within the period. */
	int ws[PL_MAX_EVENT_AXLES], we[PL_MAX_EVENT_AXLES];
	double Ts[PL_MAX_EVENT_AXLES][MAX_SIG], Us[PL_MAX_EVENT_AXLES][MAX_SIG];
	double Te[PL_MAX_EVENT_AXLES][MAX_SIG], Ue[PL_MAX_EVENT_AXLES][MAX_SIG];
	uint32_t overlap[PL_MAX_EVENT_AXLES] = { 0 };
	memset(Ts, 0, sizeof(Ts));
	memset(Us, 0, sizeof(Us));
	memset(Te, 0, sizeof(Te));
	memset(Ue, 0, sizeof(Ue));
	int margin = box / 2 + (int)(0.002 * l->rate_hz), period = box;
	int min_quiet = 4 * (2 * (lc->n_modes < MAX_FIT_MODES ? lc->n_modes : MAX_FIT_MODES) + 1);
	ws[0] = hu[0].lo - margin > 0 ? hu[0].lo - margin : 0;
	for (int a = 0; a < na; a++) {
		int e_min = hu[a].hi + margin < n ? hu[a].hi + margin : n;
		int s_max = a + 1 < na ? hu[a + 1].lo - margin : n;
		struct fit f;
		if (a + 1 < na && s_max - e_min < min_quiet) {
			/* no quiet interval: both windows meet where the sum dips, the fit is made
			 * around the dip where the quasi-static load is smallest */
			int d = hu[a].c;
			for (int j = hu[a].c; j <= hu[a + 1].c; j++)
				if (ss[j] < ss[d])
					d = j;
			double qthr = fmax(0.08 * fmin(hu[a].peak, hu[a + 1].peak), 2 * thr / 3);
			int q0 = d, q1 = d;
			while (q0 > hu[a].c && ss[q0 - 1] < qthr)
				q0--;
			while (q1 < hu[a + 1].c && ss[q1 + 1] < qthr)
				q1++;
			fit_ringing(l, sig, n_sig, q0, q1 + 1, &f);
			int m = d;
			if (f.ok) {
				double best = INFINITY;
				for (int k = q0; k <= q1; k++) {
					double t0, u0, t1, u1;
					tail(&f, 0, k, &t0, &u0);
					tail(&f, 1, k, &t1, &u1);
					if (fabs(t0 + t1) < best) {
						best = fabs(t0 + t1);
						m = k;
					}
				}
			} else {
				overlap[a] |= WIM_FLAG_OVERLAP;
				overlap[a + 1] |= WIM_FLAG_OVERLAP;
			}
			we[a] = ws[a + 1] = m;
			/* the shared boundary's correction averaged over the period around it */
			int kb = m - period / 2 > hu[a].c ? m - period / 2 : hu[a].c;
			int ke =
				m - period / 2 + period < hu[a + 1].c ? m - period / 2 + period : hu[a + 1].c;
			for (int sg = 0; sg < n_sig; sg++) {
				if (f.ok && ke - kb >= period / 2)
					mean_tail(&f, sig[sg], sg, m, kb, ke, &Te[a][sg], &Ue[a][sg]);
				else
					tail(&f, sg, m, &Te[a][sg], &Ue[a][sg]);
				Ts[a + 1][sg] = Te[a][sg];
				Us[a + 1][sg] = Ue[a][sg];
			}
			continue;
		}
		/* fit where the boundary is, a few periods of the dominant mode at most: a long
		 * quiet stretch gets one fit at each end */
		int q0 = e_min, q1 = s_max;
		int span = 4 * period > 2 * min_quiet ? 4 * period : 2 * min_quiet;
		int e_hi = q1 - q0 > 2 * span ? q0 + span : q1;
		fit_ringing(l, sig, n_sig, q0, e_hi, &f);
		we[a] = q0;
		bool avg = f.ok && q1 - q0 >= period;
		if (avg) {
			for (int sg = 0; sg < n_sig; sg++)
				mean_tail(&f, sig[sg], sg, q0, q0, q0 + period, &Te[a][sg], &Ue[a][sg]);
		} else if (f.ok && q1 > q0) {
			double best = INFINITY;
			for (int k = q0; k < q1 && k < q0 + period; k++) {
				double t0, u0, t1, u1;
				tail(&f, 0, k, &t0, &u0);
				tail(&f, 1, k, &t1, &u1);
				if (fabs(t0 + t1) < best) {
					best = fabs(t0 + t1);
					we[a] = k;
				}
			}
		}
		for (int sg = 0; sg < n_sig && !avg; sg++)
			tail(&f, sg, we[a], &Te[a][sg], &Ue[a][sg]);
		if (a + 1 < na) {
			if (e_hi < q1)
				fit_ringing(l, sig, n_sig, q1 - span, q1, &f);
			ws[a + 1] = q1;
			avg = f.ok && q1 - q0 >= period;
			if (avg) {
				for (int sg = 0; sg < n_sig; sg++)
					mean_tail(&f, sig[sg], sg, q1, q1 - period, q1, &Ts[a + 1][sg],
						  &Us[a + 1][sg]);
			} else if (f.ok) {
				double best = INFINITY;
				for (int k = q1 - 1; k >= q0 && k > q1 - period; k--) {
					double t0, u0, t1, u1;
					tail(&f, 0, k, &t0, &u0);
					tail(&f, 1, k, &t1, &u1);
					if (fabs(t0 + t1) < best) {
						best = fabs(t0 + t1);
						ws[a + 1] = k;
					}
				}
			}
			for (int sg = 0; sg < n_sig && !avg; sg++)
				tail(&f, sg, ws[a + 1], &Ts[a + 1][sg], &Us[a + 1][sg]);
		}
	}

	/* geometry at the measured gap */
	double gap = l->gap_m, pitch = g->lamella_width_m + gap;
	double K = wim_joint_moment_k_m(g, gap);
	double b_eff = g->n_lamellae * pitch;
	if (!l->gap_ok)
		flags |= WIM_FLAG_GAP_FALLBACK;
	int64_t t_ev0 = pl_lane_t_ns(l, k0);

	/* the corrected integrals and first moments of every axle window */
	double AA[PL_MAX_EVENT_AXLES][MAX_SIG], MM[PL_MAX_EVENT_AXLES][MAX_SIG];
	for (int a = 0; a < na; a++) {
		int i0 = ws[a], i1 = we[a];
		for (int sg = 0; sg < n_sig; sg++) {
			double a0 = 0, m0 = 0;
			for (int i = i0; i < i1; i++) {
				a0 += sig[sg][i];
				m0 += (double)i * sig[sg][i];
			}
			a0 *= l->dt;
			m0 *= l->dt * l->dt;
			/* + momentum leaving at the end, - momentum entering at the start */
			a0 += Te[a][sg] - Ts[a][sg];
			m0 += (i1 * l->dt * Te[a][sg] + Ue[a][sg]) - (i0 * l->dt * Ts[a][sg] + Us[a][sg]);
			AA[a][sg] = a0;
			MM[a][sg] = m0;
		}
	}
	/* A hump that carries next to nothing is not an axle but a piece of one (ringing), and so is
	 * one whose timing gives no speed and that lies within the crossing of its nearer neighbour
	 * (a hopping tyre's pulse with a dip): integrals and moments add, so it joins the neighbour
	 * exactly. Farther off it is an axle of its own whose tyre hopped over the joint (an empty
	 * trailer's at 120 km/h: its moments read five times too fast or backwards), and it keeps
	 * its window; joined, its moments threw the neighbour's, and a whole tractor and tridem
	 * became one axle (seed 4242, road B). The crossing is reckoned at the speed of the heaviest
	 * hump whose timing gives one. */
	for (;;) {
		double amax = 0;
		for (int a = 0; a < na; a++)
			amax = fmax(amax, AA[a][0] + AA[a][1]);
		int bad = -1;
		for (int a = 0; a < na && na > 1 && bad < 0; a++) {
			double area = AA[a][0] + AA[a][1];
			if (area < 0.03 * amax) {
				bad = a;
				continue;
			}
			if (moments_speed(AA[a], MM[a], g->direction, K) > 0)
				continue;
			int nn = nearer_hump(hu, na, a), ref = heaviest_timed(AA, MM, na, a, g->direction, K);
			double v_ref = ref >= 0 ? moments_speed(AA[ref], MM[ref], g->direction, K) : 0;
			if (!(v_ref > 0) || abs(hu[a].c - hu[nn].c) * l->dt < (wt_m + PATCH_MAX_M) / v_ref)
				bad = a;
		}
		if (bad < 0)
			break;
		int into = nearer_hump(hu, na, bad);
		for (int sg = 0; sg < n_sig; sg++) {
			AA[into][sg] += AA[bad][sg];
			MM[into][sg] += MM[bad][sg];
			/* the joined window's ends are the outer ends of the two, with their tails */
			if (bad < into) {
				Ts[into][sg] = Ts[bad][sg];
				Us[into][sg] = Us[bad][sg];
			} else {
				Te[into][sg] = Te[bad][sg];
				Ue[into][sg] = Ue[bad][sg];
			}
		}
		if (hu[bad].peak > hu[into].peak) {
			hu[into].peak = hu[bad].peak;
			hu[into].c = hu[bad].c;
		}
		hu[into].lo = hu[into].lo < hu[bad].lo ? hu[into].lo : hu[bad].lo;
		hu[into].hi = hu[into].hi > hu[bad].hi ? hu[into].hi : hu[bad].hi;
		ws[into] = ws[into] < ws[bad] ? ws[into] : ws[bad];
		we[into] = we[into] > we[bad] ? we[into] : we[bad];
		overlap[into] |= overlap[bad];
		for (int a = bad; a + 1 < na; a++) {
			memcpy(AA[a], AA[a + 1], sizeof(AA[a]));
			memcpy(MM[a], MM[a + 1], sizeof(MM[a]));
			memcpy(Ts[a], Ts[a + 1], sizeof(Ts[a]));
			memcpy(Us[a], Us[a + 1], sizeof(Us[a]));
			memcpy(Te[a], Te[a + 1], sizeof(Te[a]));
			memcpy(Ue[a], Ue[a + 1], sizeof(Ue[a]));
			hu[a] = hu[a + 1];
			ws[a] = ws[a + 1];
			we[a] = we[a + 1];
			overlap[a] = overlap[a + 1];
		}
		na--;
	}

	for (int a = 0; a < na; a++) {
		double A[MAX_SIG], M[MAX_SIG];
		int i0 = ws[a], i1 = we[a];
		memcpy(A, AA[a], sizeof(A));
		memcpy(M, MM[a], sizeof(M));
		struct pl_axle ax = { 0 };
		ax.lane_index = l->index;
		ax.lanes_mask = 1 << (l->lane - 1);
		ax.event_id = event_id;
		ax.flags = flags | overlap[a];
		double area = A[0] + A[1];
		/* the lane sum's first-moment time (s from the event's start): the axle's centre */
		double tc = area != 0 ? (M[0] + M[1]) / area : (hu[a].c * l->dt);
		/* a near-zero area can put the first moment anywhere: never outside the axle's
		 * window (it becomes sample indices below) */
		if (!(tc >= ws[a] * l->dt && tc <= we[a] * l->dt))
			tc = hu[a].c * l->dt;
		double v = moments_v(A, M, g->direction, K);
		/* an axle of its own whose timing gives no speed (its tyre hopped, kept above): the
		 * heaviest timed axle's moments stand in, for its load, until the vehicle's speed does */
		bool borrowed = false;
		if (!(v > 0.5 && v < 75) && na > 1) {
			int ref = heaviest_timed(AA, MM, na, a, g->direction, K);
			if (ref >= 0) {
				v = moments_speed(AA[ref], MM[ref], g->direction, K);
				ax.speed_partial = borrowed = true;
			}
		}
		if (v > 0.5 && v < 75 && !borrowed) {
			double Tb[2][2] = { { Ts[a][0], Ts[a][1] }, { Te[a][0], Te[a][1] } };
			double Ub[2][2] = { { Us[a][0], Us[a][1] }, { Ue[a][0], Ue[a][1] } };
			double dn =
				g->direction * normalised_dt(l, sig, ss, n, i0, i1, tc, v, wt_m, box, Tb, Ub);
			if (dn > 0)
				v = K / dn;
		}
		double vl = 0;
		bool hopping = false; /* the centroid kept against moments that are far off */
		bool fitted = false; /* the centroid's speed is level_fit's */
		/* level_speed_max_kmh 0 switches the centroid off, the blend zone above it too; it is
		 * looked at up to LEVEL_RATIO_MAX times the blend zone: a hopping wheel's moments can
		 * read that fast, and the centroid says so (hopping, speed_partial) */
		if (v > 0.5 && !borrowed && pc->level_speed_max_kmh > 0 &&
		    v * 3.6 < LEVEL_RATIO_MAX * pc->level_blend_max_kmh) {
			struct centroid cen = { 0 };
			vl = level_speed(l, sig, S, n, hu[a].lo, hu[a].hi, (int)lround(tc / l->dt), pitch,
					 ss + n, &ax.speed_partial, &cen);
			/* above the blend zone only a hopping wheel's centroid counts */
			if (v * 3.6 >= pc->level_blend_max_kmh && !(vl * 3.6 < pc->level_speed_max_kmh))
				vl = 0;
			/* A passage found in ringing rather than the centroid's change is far off the
			 * moments' speed, unless the moments are what is off: a tyre force that varied
			 * strongly over the crossing (a hopping wheel) throws them, the centroid not */
			if (vl > 0 && !(fabs(vl / v - 1) < LEVEL_TOL_REL)) {
				hopping = vl * 3.6 < pc->level_speed_max_kmh && v < LEVEL_RATIO_MAX * vl &&
					  vl < LEVEL_RATIO_MAX * v;
				if (!hopping)
					vl = 0;
			}
			/* from level_fit_min_kmh on, the fitted centroid in place of its passages
			 * (in the blend zone for axles of LEVEL_FIT_MIN_KN or more), with the lane's
			 * centroid factor (calibrated on reference trucks: the fit reads 0.1-0.4 % fast
			 * at 70-90 km/h, the joint's own dynamics, which it does not model) */
			if (vl > 0 && !hopping && v * 3.6 >= pc->level_fit_min_kmh &&
			    (v * 3.6 < pc->level_speed_max_kmh || v * area / b_eff >= LEVEL_FIT_MIN_KN)) {
				double vf = level_fit_speed(l, &cen, v, ss + n + 3 * (size_t)cen.m);
				if (vf > 0 && fabs(vf / v - 1) < LEVEL_TOL_REL) {
					vl = vf * wim_level_factor(&lc->cal, vf * 3.6);
					fitted = true;
				}
			}
		}
		const double v_mom = v;
		if (vl > 0 && (v * 3.6 < pc->level_speed_max_kmh || hopping)) {
			v = vl;
			ax.level_speed = true;
		}
		/* lateral centroid by moment equilibrium over the bars */
		double sb = 0, syb = 0;
		for (int b = 0; b < nb; b++) {
			sb += A[2 + b];
			syb += A[2 + b] * g->bar_y_m[b];
		}
		double yc = sb > 0 ? syb / sb : 0.5 * g->segment_length_m;
		/* from deconv_min_kmh on, with the lane's response: the centroid of the lamella loads
		 * deconvolved from the bearings (deconv_speed), where it agrees with the moments; not
		 * with a faulty or missing bearing sample in the event (the model needs all six) */
		bool deconv = false;
		if (l->dc && !borrowed && !hopping && pc->deconv_min_kmh > 0 &&
		    v_mom * 3.6 >= pc->deconv_min_kmh &&
		    !(ax.flags & (WIM_FLAG_SENSOR_FAULT | WIM_FLAG_DATA_GAP))) {
			double vd = deconv_speed(l, k0 + (int64_t)lround(tc / l->dt), k0 + hu[a].lo,
						 k0 + hu[a].hi, yc, pitch);
			if (vd > 0 && fabs(vd / v_mom - 1) < LEVEL_TOL_REL) {
				v = vd;
				ax.level_speed = deconv = true;
				l->h.deconv_used++;
			} else {
				l->h.deconv_refused++;
			}
		}
		ax.force_var = force_variation(ss, n, tc / l->dt, v, wt_m, l->dt);
		if (ax.level_speed) {
			ax.speed_sd_rel = deconv   ? DECONV_SD_REL
					  : fitted ? level_fit_sd_rel(v * 3.6)
						   : level_sd_rel(v * 3.6);
		} else {
			v *= wim_speed_factor(&lc->cal, v * 3.6);
			/* uncalibrated, a scale; an implausible speed (flagged below) must not make the
			 * weight NaN */
			double vp = fmax(v, 0.0), load_kn = fmax(vp * area / b_eff, 0.1);
			ax.speed_sd_rel = hypot(hypot(SPEED_SD0_REL, SPEED_SD_PER_VAR * ax.force_var),
						SPEED_SD_NOISE_GAIN * l->noise_sum_kn / load_kn *
							sqrt(vp * 3.6 / 110.0));
			if (vl > 0) {
				/* the blend zone: the two estimates' errors are independent (the
				 * centroid's from the smoothing and the ringing, the moments' from the
				 * tyre force's variation), so each is weighted by its inverse variance */
				double sl = fitted ? level_fit_sd_rel(v_mom * 3.6)
						   : level_sd_fast_rel(v_mom * 3.6);
				double wm = 1 / (ax.speed_sd_rel * ax.speed_sd_rel), wl = 1 / (sl * sl);
				v = (wm * v + wl * vl) / (wm + wl);
				ax.speed_sd_rel = 1 / sqrt(wm + wl);
			}
		}
		/* a tyre that landed on the joint or left it half-way: its own speed says nothing */
		if (ax.speed_partial)
			ax.speed_sd_rel = fmax(ax.speed_sd_rel, SPEED_SD_PARTIAL_REL);
		if (!(v > 0.5 && v < 75)) {
			ax.flags |= WIM_FLAG_IMPLAUSIBLE;
			v = fmax(v, 0);
		}
		/* The lane sum's first-moment time weights each instant by the tyre force, so a force
		 * that rises or falls over the crossing (F ∝ 1 + a·τ) moves it by a times the load's
		 * time variance, (Σ x_j²/n + (w² + ℓ²)/12)/v² for lamellae at x_j of width w and a
		 * patch of length ℓ (0.2 m taken). The same trend tips the load towards the rear or
		 * front bearings: ∫(R − F) / ∫(R + F) = a·K/(2v). Taken out, axle spacings within 2 %
		 * on the bench went from 94.3 to 94.8 % (road B) and 99.5 to 99.6 % (road A). */
		if (area > 0 && v > 0.5 && K > 0) {
			double trend = g->direction * (A[1] - A[0]) / area * 2 * v / K;
			/* Σ x_j²/n = K·L_bar/4 */
			double l_bar = 2 * wim_joint_bearing_x_m(g, gap, WIM_END_REAR);
			double var_m2 = K * l_bar / 4 + (g->lamella_width_m * g->lamella_width_m +
							 TREND_PATCH_M * TREND_PATCH_M) /
								12;
			/* a hopping tyre's impulses can tip far: never more than 30 % of the
			 * crossing's duration */
			double shift = trend * var_m2 / (v * v), lim = 0.3 * loaded_width_m(g, gap) / v;
			tc -= fmin(fmax(shift, -lim), lim);
		}
		ax.t_ns = t_ev0 + (int64_t)llround(tc * 1e9);
		ax.speed_kmh = v * 3.6;
		double peak = 0;
		for (int i = hu[a].lo; i < hu[a].hi; i++)
			peak = fmax(peak, S[i]);
		ax.peak_kn = peak;
		{
			int wh = 0;
			for (int i = hu[a].lo; i < hu[a].hi; i++)
				wh += ss[i] > 0.5 * hu[a].peak;
			double loaded_m = loaded_width_m(g, gap);
			ax.dur_ratio = loaded_m > 0 ? wh * l->dt * v / loaded_m : 0;
		}
		double w_area = v > 0 ? v * area / b_eff : 0;
		double w_method = w_area;
		switch (pc->method) {
		case WIM_METHOD_PEAK:
			w_method = peak;
			break;
		case WIM_METHOD_SEED001: {
			/* the dominant mode, started at the tyre contact, fitted after the axle has
			 * left and subtracted over the axle */
			int onset = hu[a].lo;
			while (onset < hu[a].c && ss[onset] < 0.1 * hu[a].peak)
				onset++;
			struct pl_lane one = *l;
			struct wim_lane_cfg lc1 = *lc;
			lc1.n_modes = lc->n_modes > 0 ? 1 : 0;
			if (lc->n_modes == 0) {
				lc1.n_modes = 1;
				lc1.modes[0] = (struct wim_mode_cfg){ 100.0, 0.03 };
			}
			one.cfg = &lc1;
			int q0 = hu[a].hi, q1 = a + 1 < na ? hu[a + 1].lo : n;
			if (q1 - q0 > 10) {
				double *s0 = S;
				struct fit f;
				fit_ringing(&one, &s0, 1, q0, q1, &f);
				double best = 0;
				double s1 = f.sigma[0], tq = (q0 - onset) * l->dt;
				/* the fit projected back to the contact grows as exp(s1 tq): beyond e^3 its
				 * error swamps the load (crawling traffic), and the peak is reported */
				if (f.ok && s1 * tq <= SEED001_GROWTH_MAX) {
					double w1 = f.omega[0];
					/* coefficients referred to the onset */
					double e = exp(s1 * tq);
					double cq = f.c[0][0] * e, dq = f.d[0][0] * e;
					double c0 = cq * cos(w1 * tq) - dq * sin(w1 * tq);
					double d0 = cq * sin(w1 * tq) + dq * cos(w1 * tq);
					double run = 0;
					int win = box;
					for (int i = onset; i < hu[a].hi; i++) {
						double tau = (i - onset) * l->dt;
						double dyn = exp(-s1 * tau) *
							     (c0 * cos(w1 * tau) + d0 * sin(w1 * tau));
						double corr = S[i] - dyn;
						run += corr;
						if (i - onset >= win) {
							double tau2 = (i - win - onset) * l->dt;
							run -= S[i - win] -
							       exp(-s1 * tau2) * (c0 * cos(w1 * tau2) +
										  d0 * sin(w1 * tau2));
						}
						if (i - onset >= win - 1)
							best = fmax(best, run / win);
					}
				}
				if (best > 0 && best <= 2 * peak) {
					w_method = best;
				} else {
					w_method = peak;
					ax.flags |= WIM_FLAG_OVERLAP;
				}
			} else {
				w_method = peak;
				ax.flags |= WIM_FLAG_OVERLAP;
			}
			break;
		}
		default:
			break;
		}
		ax.load_uncal_kn = w_method;
		ax.area_kns = area;
		ax.b_eff_m = pc->method == WIM_METHOD_AREA ? b_eff : 0;
		ax.cal_at_speed = wim_calibration_factor(&lc->cal, ax.speed_kmh);
		ax.load_kn = w_method * ax.cal_at_speed;
		ax.y_road_m = g->segment_y0_m + yc;
		ax.left_kn = ax.right_kn = 0.5 * ax.load_kn;
		double u_rel = lc->cal.residual_rel > 0 ? lc->cal.residual_rel : 0.05;
		double u_noise = v > 0 ? v / b_eff * l->noise_sum_kn * sqrt((double)(i1 - i0)) * l->dt : 0;
		ax.uncertainty_kn = sqrt(pow(u_rel * ax.load_kn, 2) + u_noise * u_noise);
		if (ax.flags &
		    (WIM_FLAG_OVERLAP | WIM_FLAG_SENSOR_FAULT | WIM_FLAG_DATA_GAP | WIM_FLAG_PARTIAL))
			ax.uncertainty_kn *= 2;
		/* (an axle without a speed of its own leaves that to its vehicle's other axles) */
		if (lc->cal.max_speed_kmh > 0 && !ax.speed_partial &&
		    (ax.speed_kmh > lc->cal.max_speed_kmh * 1.05 ||
		     ax.speed_kmh < lc->cal.min_speed_kmh * 0.95))
			ax.flags |= WIM_FLAG_OUT_OF_RANGE;
		if (lc->cal.max_load_kn > 0 && ax.load_kn > lc->cal.max_load_kn * 1.1)
			ax.flags |= WIM_FLAG_OUT_OF_RANGE;
		l->h.axles++;
		p->axles++;
		if (p->sink.axle) {
			struct wim_axle_event e = { 0 };
			snprintf(e.station_id, sizeof(e.station_id), "%s", p->cfg->station.id);
			e.lane = l->lane;
			e.t_ns = ax.t_ns;
			e.load_kn = ax.load_kn;
			e.speed_kmh = ax.speed_kmh;
			e.lateral_offset_m = ax.y_road_m - g->segment_y0_m - 0.5 * g->segment_length_m;
			e.flags = ax.flags;
			e.seq = ++p->axle_seq[l->index];
			p->sink.axle(p->sink.ctx, &e);
		}
		pl_assembly_add(p, &ax);
	}
	return 0;
}
