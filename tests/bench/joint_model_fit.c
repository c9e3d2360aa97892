/* joint_model_fit.c: how well a linear model of the joint, driven by the loads the tyres apply
 * to the lamellae, explains the front and rear bearing sums (docs/correction.md, "tried and not
 * kept"). Taking the ringing out of the two sums sample by sample (for the load centroid at
 * 90-130 km/h) needs such a model; this measures the best one of a given form. The rig runs the
 * scenario in memory and hands over, per lane and sample, the applied lamella loads and the
 * bearing forces without sensor noise (wim_rig_sink.loads). Models: each sum as a static gain
 * plus one second-order section per mode (poles fixed: the joint model's own modes, or the
 * --modes given, e.g. a site's identified ones), numerators by least squares, driven either by
 * the lever-rule front and rear sums of the applied loads (2 inputs), by the three lamella
 * loads (3 inputs), by each wheel's loads on them (6), by each side's lever sums times 1, y
 * and y² of its place across the segment (12: numerators quadratic in the wheels' places), or
 * by each lamella's tyre loads times s⁰..s⁴ of their places (15: the rig joint's own structure,
 * its load shapes being quartic; kind 4 for the two sums, kind 5 for each of the six bearings
 * as outputs). Fitted on the
 * axles slower than 90 km/h (their crossing and 80 ms after;
 * --train-all: on every axle), it prints the residual over the signal (rms) on the axles below
 * and above 90 km/h.
 *
 * With --invert the lever-sum models (kinds 0 and 3) are also inverted over each fast axle's
 * window and the load centroid's speed taken from the result (invert_model); kinds 4 and 5 are
 * inverted for the three lamella loads (invert4), the tyres' places given by --inv-places.
 *
 * With --passage-fit the kind 3 or 4 model estimates each fast axle's ringing instead: a patch
 * crossing the lamellae with a free force is fitted through it, its ringing taken out of the sums
 * and the centroid's passages taken; beside it the applied loads' own ringing taken out
 * (passage_fit).
 * With --ringing-modes the kind 0 model tells which modes the fast axles' ringing is made of
 * (ringing_modes).
 *
 * With --train-hits kinds 4 and 5 are fitted on a hits scenario's hammer impulses instead of the
 * traffic (what a site would do before opening: the model identified from its own hits, with the
 * load cells' noise), and with --esprit the poles come from the hits too (ESPRIT on the six
 * bearings' decays, clustered: hits_poles; --esprit-joint: from one subspace over all the hits,
 * hits_poles_joint). With --wiener the kind 4/5 model is inverted by a
 * stationary FFT deconvolution instead of dense least squares (wiener4), and the cost of both is
 * printed; with --response the models come from a response file (wim-calibrate response on a
 * hammer campaign's capture: the product's identification) and are only deconvolved.
 *
 * usage: joint_model_fit SCENARIO [DURATION_S] [--modes F:ZETA,F:ZETA,...] [--train-all]
 *        [--runs P/M] [--invert LAMBDA NOISE_N] [--inv-places 0-5] [--kind K]
 *        [--passage-fit NOISE_N KNOTS] [--ringing-modes] [--train-hits HITS N MS]
 *        [--esprit ORDER] [--esprit-joint ORDER[:ROWS]] [--found-only] [--wiener LAMBDA NOISE_N]
 *        [--wiener-len N] [--wiener-fmax HZ] [--lane N] [--response FILE]
 *        [--bars-place] (--inv-places 3 with --wiener: the half-track by the misfit over the
 *        crossing on a grid, 4: by the correction stage's track search (wim_deconv_track),
 *        5: place and track from the bars' static shares; --bars-place: the axle's place from the bars, not
 * the truth) */
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "wim/calibrate.h"
#include "wim/common.h"
#include "wim/linalg.h"
#include "wim/meta.h"
#include "wim/response.h"
#include "wim/sim/joint.h"
#include "wim/sim/rng.h"
#include "wim/sim/rig.h"
#include "wim/sim/scenario.h"

#define MAX_MODES 32
#define MAX_LANES 4
#define MAX_AXLES 20000
#define AFTER 400 /* samples after an axle's crossing in the fit */
#define BEFORE 20
static bool train_all; /* --train-all: fit on every axle, not only the slow ones */
/* --runs P/M: only every M-th run of load from the P-th (0-based): with one vehicle type of two
 * axles and gaps between the vehicles, its front (0/2) or rear (1/2) axles alone */
static int runs_p, runs_m = 1;
/* --invert LAMBDA NOISE_N: the lever-sum models (kinds 0 and 3) inverted over each fast axle's
 * window (the two sums with white noise of NOISE_N added, regularised least squares on the second
 * differences, weight LAMBDA), and the centroid's passages on the result against those of the
 * exact quasi-static sums */
static bool invert;
static int inv_places; /* --inv-places K: invert4's tyre places (0: the truth's) */
static int only_kind = -1; /* --kind K: that model's inputs only (fit()'s kinds 0-3) */
static double inv_lambda = 1, inv_noise_n = 35;
/* --passage-fit NOISE_N KNOTS: kind 3's model used to estimate each fast axle's ringing through a
 * fitted patch crossing (passage_fit) */
static bool passage_fit_on;
static double pf_noise_n = 35;
static int pf_knots = 6;
static bool ringing_modes_on; /* --ringing-modes: ringing_modes() on kind 0 */
/* --train-hits SCENARIO N MS: kinds 4 and 5 fitted on N hammer hits per lane of MS each (a hits
 * scenario), the load cells' noise (hits_noise_n) added, instead of on the traffic's axles */
static const char *hits_path;
static int hits_n = 60;
static double hits_ms = 0.5, hits_noise_n = 20;
static bool wiener_on; /* --wiener LAMBDA NOISE_N: wiener4() (kinds 4, 5) */
static int esprit_order; /* --esprit ORDER: the poles identified from the hits too (hits_poles) */
static int esprit_joint_order; /* --esprit-joint ORDER: the same from one subspace (hits_poles_joint) */
#define HIT_LEN 2000 /* samples of a hit in the fit */
#define HIT_LEAD 3000 /* samples kept ahead of a hit (compact_hits) */
#define HIT_DECAY 1500 /* samples of a hit's free decay for ESPRIT */
static int je_rows = 300; /* rows of hits_poles_joint's Hankel matrices (--esprit-joint ORDER:ROWS) */
static int only_lane; /* --lane N: that lane only (0: all) */
static bool found_only; /* --found-only: with identified poles, not the joint model's too */
/* --response FILE: no fit; the lanes' models from a response file (wim-calibrate response),
 * deconvolved as --wiener does */
static const char *response_path;
/* --bars-place: wiener4 takes the axle's place across the lane from the bars (their force
 * integrals over the crossing, moment equilibrium) instead of the truth's */
static bool bars_place;
#define ESPRIT_MAX 64

struct lane_data {
	int lane;
	size_t n, cap;
	double *y[2]; /* front, rear bearing sums, N */
	double *yb[WIM_JOINT_MAX_BEARINGS]; /* each bearing, N (bar b: front 2b, rear 2b + 1) */
	int n_bear;
	double *u[WIM_MAX_LAMELLAE]; /* applied lamella loads, N */
	double *w[2 * WIM_MAX_LAMELLAE]; /* the same of the left wheels, then of the right ones */
	double *q[2]; /* their lever-rule front and rear sums */
	/* each side's lever sums times 1, y and y² of its place y across the segment (from its
	 * middle, m): the inputs of a model whose numerators are quadratic in the wheels' places */
	double *p[2 * 2 * 3];
	/* per lamella, its tyres' loads times s⁰..s⁴ of their places (struct wim_rig_loads): the
	 * inputs of the model with the rig joint's own structure (kind 4) */
	double *e[WIM_MAX_LAMELLAE * 5];
	double lever[WIM_MAX_LAMELLAE]; /* the rear bearings' share of lamella j's load */
	double pitch_m, l_bar_m, y_mid_m, lam_w_m, total_w_m;
	double bar_y_m[WIM_MAX_BARS]; /* the bars' places across the segment, from its middle */
	int n_lam;
};

struct collect {
	int n_lanes;
	struct lane_data d[MAX_LANES];
};

static int on_loads(void *ctx, const struct wim_rig_loads *ld)
{
	struct collect *c = ctx;
	struct lane_data *d = NULL;
	const int n_lam = ld->n_lamellae;
	for (int i = 0; i < c->n_lanes; i++)
		if (c->d[i].lane == ld->lane)
			d = &c->d[i];
	if (!d || n_lam > WIM_MAX_LAMELLAE)
		return 0;
	if (d->n == d->cap) {
		size_t cap = d->cap ? 2 * d->cap : 1 << 20;
		for (int i = 0; i < 2; i++)
			if (!(d->y[i] = realloc(d->y[i], cap * sizeof(double))) ||
			    !(d->q[i] = realloc(d->q[i], cap * sizeof(double))))
				return -1;
		for (int i = 0; i < 12; i++)
			if (!(d->p[i] = realloc(d->p[i], cap * sizeof(double))))
				return -1;
		for (int i = 0; i < ld->n_bearings && i < WIM_JOINT_MAX_BEARINGS; i++)
			if (!(d->yb[i] = realloc(d->yb[i], cap * sizeof(double))))
				return -1;
		for (int j = 0; j < n_lam; j++)
			for (int e = 0; e < 5; e++)
				if (!(d->e[j * 5 + e] = realloc(d->e[j * 5 + e], cap * sizeof(double))))
					return -1;
		for (int j = 0; j < n_lam; j++)
			if (!(d->u[j] = realloc(d->u[j], cap * sizeof(double))) ||
			    !(d->w[j] = realloc(d->w[j], cap * sizeof(double))) ||
			    !(d->w[n_lam + j] = realloc(d->w[n_lam + j], cap * sizeof(double))))
				return -1;
		d->cap = cap;
	}
	d->n_lam = n_lam;
	d->y[0][d->n] = d->y[1][d->n] = d->q[0][d->n] = d->q[1][d->n] = 0;
	for (int i = 0; i < ld->n_bearings; i++)
		d->y[i & 1][d->n] += ld->bearing_n[i];
	d->n_bear = ld->n_bearings < WIM_JOINT_MAX_BEARINGS ? ld->n_bearings : WIM_JOINT_MAX_BEARINGS;
	for (int i = 0; i < d->n_bear; i++)
		d->yb[i][d->n] = ld->bearing_n[i];
	for (int side = 0; side < 2; side++) {
		double qf = 0, qr = 0,
		       y = isfinite(ld->wheel_y_m[side]) ? ld->wheel_y_m[side] - d->y_mid_m : 0;
		for (int j = 0; j < n_lam; j++) {
			qf += (1 - d->lever[j]) * ld->lamella_n[side][j];
			qr += d->lever[j] * ld->lamella_n[side][j];
		}
		for (int e = 0; e < 3; e++) {
			double f = e == 0 ? 1 : e == 1 ? y : y * y;
			d->p[side * 6 + e][d->n] = qf * f;
			d->p[side * 6 + 3 + e][d->n] = qr * f;
		}
	}
	for (int j = 0; j < n_lam; j++)
		for (int e = 0; e < 5; e++)
			d->e[j * 5 + e][d->n] = ld->lamella_s_n[j][e];
	for (int j = 0; j < n_lam; j++) {
		double both = ld->lamella_n[0][j] + ld->lamella_n[1][j];
		d->w[j][d->n] = ld->lamella_n[0][j];
		d->w[n_lam + j][d->n] = ld->lamella_n[1][j];
		d->u[j][d->n] = both;
		d->q[0][d->n] += (1 - d->lever[j]) * both;
		d->q[1][d->n] += d->lever[j] * both;
	}
	d->n++;
	return 0;
}

/* The denominator 1 + a1 z⁻¹ + a2 z⁻² of mode m's second-order section at rate_hz: the discrete
 * poles of a mode of frequency f and damping ratio zeta (every model below shares it). */
static void section_poles(const struct wim_mode *m, double rate_hz, double *ret_a1, double *ret_a2)
{
	double w = 2 * M_PI * m->f_hz, s = m->zeta * w, wd = w * sqrt(1 - m->zeta * m->zeta);
	double r = exp(-s / rate_hz);
	*ret_a1 = -2 * r * cos(wd / rate_hz);
	*ret_a2 = r * r;
}

/* The first upward passages of the centroid s = L·(R/(F + R) − 1/2) of the sums F, R over m
 * samples across ∓pitch/2, where F + R exceeds min_n; 0 if one is missing. */
static int passages(const double *F, const double *R, int m, double pitch, double l_bar, double min_n,
		    double *t)
{
	for (int c = 0; c < 2; c++) {
		double target = (c - 0.5) * pitch, prev = NAN;
		t[c] = NAN;
		for (int j = 0; j < m && isnan(t[c]); j++) {
			double tot = F[j] + R[j];
			if (!(tot > min_n)) {
				prev = NAN;
				continue;
			}
			double s = l_bar * (R[j] / tot - 0.5);
			if (!isnan(prev) && prev < target && s >= target)
				t[c] = j - 1 + (target - prev) / (s - prev);
			prev = s;
		}
		if (isnan(t[c]))
			return 0;
	}
	return 1;
}

/* The fitted model's impulse responses over r samples from each of its ni inputs to each of
 * its no outputs (B, column o for output o; fit()'s layout) into hin[(ni·o + in)·r + i]. */
static void model_impulses(const double *B, int no, int ni, const struct wim_mode *md, int nm, double rate_hz,
			   int r, double *hin)
{
	int per = 1 + 2 * nm;
	double *w = malloc(sizeof(double) * (size_t)r);
	memset(hin, 0, sizeof(double) * (size_t)(no * ni * r));
	for (int k = 0; k < nm; k++) {
		double a1k, a2k;
		section_poles(&md[k], rate_hz, &a1k, &a2k);
		for (int i = 0; i < r; i++)
			w[i] = 1e-3 * (i == 0) - a1k * (i > 0 ? w[i - 1] : 0) - a2k * (i > 1 ? w[i - 2] : 0);
		for (int o = 0; o < no; o++)
			for (int in = 0; in < ni; in++)
				for (int i = 0; i < r; i++)
					hin[(ni * o + in) * r + i] +=
						B[no * (in * per + 1 + 2 * k) + o] * w[i] +
						(i > 0 ? B[no * (in * per + 2 + 2 * k) + o] * w[i - 1] : 0);
	}
	for (int o = 0; o < no; o++)
		for (int in = 0; in < ni; in++)
			hin[(ni * o + in) * r] += B[no * (in * per) + o];
	free(w);
}

/* Rows row0.. of the row-major matrix M (nu columns): weight wl times the second differences of
 * n_series series of m unknowns each, series j in columns j·m.. */
static void second_difference_rows(double *M, int nu, int row0, int n_series, int m, double wl)
{
	for (int j = 0; j < n_series; j++)
		for (int k = 1; k + 1 < m; k++) {
			size_t row = (size_t)(row0 + j * (m - 2) + k - 1) * (size_t)nu + (size_t)(j * m);
			M[row + (size_t)k - 1] = wl;
			M[row + (size_t)k] = -2 * wl;
			M[row + (size_t)k + 1] = wl;
		}
}

/* The inverted front and rear sums F, R (m samples from s0) against the exact lever sums: the
 * centroid's speed error counted where both have their two passages. */
static void invert_tally(const struct lane_data *d, size_t s0, size_t mid, int m, const double *F,
			 const double *R, int *n_ok, int *n_in, double *se2)
{
	double t_exact[2], t_inv[2];
	if (passages(d->q[0] + s0, d->q[1] + s0, m, d->pitch_m, d->l_bar_m, 1.0, t_exact) &&
	    passages(F, R, m, d->pitch_m, d->l_bar_m, 0.15 * (d->q[0][mid] + d->q[1][mid]), t_inv)) {
		double e = (t_exact[1] - t_exact[0]) / (t_inv[1] - t_inv[0]) - 1;
		(*n_ok)++;
		*n_in += fabs(e) < 0.01;
		*se2 += e * e;
	}
}

/* Each side's load at sample i (its lever sums' total, N; 0 where under 1 N) and its place
 * across the segment (from the middle, m; 0 where unloaded); returns the loaded sides. */
static int side_places(const struct lane_data *d, size_t i, double q[2], double y[2])
{
	int n = 0;
	for (int side = 0; side < 2; side++) {
		double q0 = d->p[side * 6][i] + d->p[side * 6 + 3][i];
		q[side] = q0 > 1 ? q0 : 0;
		y[side] = q0 > 1 ? (d->p[side * 6 + 1][i] + d->p[side * 6 + 4][i]) / q0 : 0;
		n += q0 > 1;
	}
	return n;
}

/* The load-weighted mean of s⁰..s⁴ over all the tyres on the lamellae at sample i (the truth's
 * struct wim_rig_loads.lamella_s_n); 0 where none is. */
static void axle_s_moments(const struct lane_data *d, size_t i, double mom[5])
{
	double w0 = 0;
	for (int j = 0; j < d->n_lam; j++)
		w0 += d->e[j * 5][i];
	for (int e = 0; e < 5; e++) {
		mom[e] = 0;
		for (int j = 0; j < d->n_lam; j++)
			mom[e] += w0 > 0 ? d->e[j * 5 + e][i] / w0 : 0;
	}
}

/* --invert: a fitted model (coefficients B, column o for output o; regressor layout as in fit())
 * inverted over each fast axle's window for the front and rear lever sums. Kind 0 has them as
 * its inputs; kind 3 has each side's, times 1, y and y² of the side's place: its response to
 * the sums is taken with those places at the axle's middle and the load shared equally by the
 * loaded sides (the planar vehicles' wheels carry equal loads; the others' nearly). */
static void invert_model(const struct lane_data *d, int kind, const double *B, const struct wim_mode *md,
			 int nm, double rate_hz, const size_t *a0, const size_t *a1, int na, double slow_len)
{
	int ni = kind == 0 ? 2 : 12, n_ok = 0, n_in = 0, n_fast = 0;
	double se2 = 0;
	struct wim_rng rng;
	wim_rng_seed(&rng, 7);
	for (int a = 0; a < na; a++) {
		if ((double)(a1[a] - a0[a]) >= slow_len || a0[a] < 40 || a1[a] + 250 > d->n)
			continue;
		n_fast++;
		size_t s0 = a0[a] - 40;
		int m = (int)(a1[a] + 10 - s0), r = (int)(a1[a] + 250 - s0), nu = 2 * m,
		    ne = 2 * r + 2 * (m - 2);
		/* the model's impulse response from each input to output o (hin), then from the front
		 * and rear lever sums to it (h) */
		double *hin = malloc(sizeof(double) * (size_t)(2 * ni * r)),
		       *h = calloc((size_t)(4 * r), sizeof(double));
		double *M = calloc((size_t)ne * (size_t)nu, sizeof(double)),
		       *rhs = calloc((size_t)ne, sizeof(double));
		model_impulses(B, 2, ni, md, nm, rate_hz, r, hin);
		size_t mid = a0[a] + (a1[a] - a0[a]) / 2;
		/* the sides that carry load at the axle's middle, their places */
		double q_side[2], ys[2];
		int n_sides = side_places(d, mid, q_side, ys);
		for (int o = 0; o < 2; o++)
			for (int lev = 0; lev < 2; lev++) {
				if (kind == 0) {
					memcpy(h + (2 * o + lev) * r, hin + (ni * o + lev) * r,
					       sizeof(double) * (size_t)r);
					continue;
				}
				for (int side = 0; side < 2; side++) {
					if (!(q_side[side] > 0))
						continue;
					for (int e = 0; e < 3; e++) {
						double f = (e == 0   ? 1
							    : e == 1 ? ys[side]
								     : ys[side] * ys[side]) /
							   n_sides;
						const double *src =
							hin + (ni * o + side * 6 + 3 * lev + e) * r;
						for (int i = 0; i < r; i++)
							h[(2 * o + lev) * r + i] += f * src[i];
					}
				}
			}
		for (int o = 0; o < 2; o++)
			for (int i = 0; i < r; i++) {
				for (int in = 0; in < 2; in++)
					for (int j = 0; j < m && j <= i; j++)
						M[(size_t)(o * r + i) * (size_t)nu + (size_t)(in * m + j)] =
							h[(2 * o + in) * r + i - j];
				rhs[o * r + i] = d->y[o][s0 + (size_t)i] + inv_noise_n * wim_rng_normal(&rng);
			}
		second_difference_rows(M, nu, 2 * r, 2, m, sqrt(inv_lambda));
		LAPACKE_dgels(LAPACK_ROW_MAJOR, 'N', ne, nu, 1, M, nu, rhs, 1);
		invert_tally(d, s0, mid, m, rhs, rhs + m, &n_ok, &n_in, &se2);
		free(hin);
		free(h);
		free(M);
		free(rhs);
	}
	printf("  inverted (lambda %g, noise %g N per sum): %d of %d axles above 90 km/h with both passages, "
	       "%d within 1 %% of the exact centroid's speed, rms %.2f %%\n",
	       inv_lambda, inv_noise_n, n_ok, n_fast, n_in, n_ok ? 100 * sqrt(se2 / n_ok) : 0.0);
}

static void model_response_n(const double *B, int no, const struct wim_mode *md, int nm, double rate_hz,
			     double *const *in, int ni, int L, double *const *out);

/* --invert with kind 4 (the rig joint's own structure, exact): the three lamella loads of each
 * fast axle solved from the two sums (white noise of NOISE_N added; regularised least squares on
 * their second differences, weight LAMBDA), each lamella's tyres taken at their places at the
 * axle's middle (the truth's load-weighted moments of s), and the centroid's passages of the
 * solved loads' lever sums against those of the exact ones. */
static void invert4(const struct lane_data *d, int no, const double *B, const struct wim_mode *md, int nm,
		    double rate_hz, const size_t *a0, const size_t *a1, int na, double slow_len)
{
	int nl = d->n_lam, ni = 5 * nl, n_ok = 0, n_in = 0, n_fast = 0;
	double *const *Y = no == 2 ? d->y : d->yb, noise_n = inv_noise_n / sqrt(no / 2.0);
	double se2 = 0;
	struct wim_rng rng;
	wim_rng_seed(&rng, 7);
	enum { HIST = 3000 };
	for (int a = 0; a < na; a++) {
		if ((double)(a1[a] - a0[a]) >= slow_len || a0[a] < HIST + 40 || a1[a] + 250 > d->n)
			continue;
		n_fast++;
		size_t s0 = a0[a] - 40, mid = a0[a] + (a1[a] - a0[a]) / 2;
		int m = (int)(a1[a] + 10 - s0), r = (int)(a1[a] + 250 - s0), nu = nl * m,
		    ne = no * r + nl * (m - 2);
		/* the previous axles' response over the window (a tracking stage's job) */
		double *past[WIM_MAX_LAMELLAE * 5], *r_past[WIM_JOINT_MAX_BEARINGS];
		for (int q = 0; q < ni; q++) {
			past[q] = calloc((size_t)(HIST + r), sizeof(double));
			memcpy(past[q], d->e[q] + s0 - HIST, sizeof(double) * HIST);
		}
		for (int o = 0; o < no; o++)
			r_past[o] = malloc(sizeof(double) * (size_t)(HIST + r));
		model_response_n(B, no, md, nm, rate_hz, past, ni, HIST + r, r_past);
		double *hin = malloc(sizeof(double) * (size_t)(no * ni * r)),
		       *h = calloc((size_t)(no * nl * r), sizeof(double));
		double *M = calloc((size_t)ne * (size_t)nu, sizeof(double)),
		       *rhs = calloc((size_t)ne, sizeof(double));
		model_impulses(B, no, ni, md, nm, rate_hz, r, hin);
		/* each lamella's tyres' load-weighted moments of s at the middle (--inv-places 0), or
		 * of single tyres at each side's mean place (1), or at the axle's mean place ± a
		 * nominal half track (2), or ± half a track of 1.5-2.2 m, the one that leaves the least
		 * misfit (3); the sides loaded equally */
		double q_side[2], ys0[2], seg = 2 * d->y_mid_m, axle_mom[5];
		int n_on = side_places(d, mid, q_side, ys0);
		double yl = (q_side[0] * ys0[0] + q_side[1] * ys0[1]) / (q_side[0] + q_side[1]);
		axle_s_moments(d, mid, axle_mom);
		double *noise = malloc(sizeof(double) * (size_t)(no * r)),
		       *best = malloc(sizeof(double) * (size_t)nu);
		for (int i = 0; i < no * r; i++)
			noise[i] = noise_n * wim_rng_normal(&rng);
		int n_cand = inv_places == 3 ? 15 : 1;
		double best_cost = INFINITY;
		for (int cand = 0; cand < n_cand; cand++) {
			double ys[2] = { ys0[0], ys0[1] },
			       half_track = inv_places == 3 ? 0.75 + 0.025 * cand : 0.95;
			if (inv_places >= 2)
				for (int side = 0; side < 2; side++)
					ys[side] = yl + (side ? half_track : -half_track);
			memset(h, 0, sizeof(double) * (size_t)(no * nl * r));
			memset(M, 0, sizeof(double) * (size_t)ne * (size_t)nu);
			for (int j = 0; j < nl; j++) {
				double w0 = d->e[j * 5][mid], mom[5];
				if (inv_places) {
					for (int e = 0; e < 5; e++) {
						mom[e] = 0;
						for (int side = 0; side < 2; side++)
							if (q_side[side] > 0)
								mom[e] += pow(ys[side] / seg, e) / n_on;
					}
				} else if (!(w0 > 1)) { /* not loaded at the middle: the axle's moments */
					memcpy(mom, axle_mom, sizeof(mom));
				} else {
					for (int e = 0; e < 5; e++)
						mom[e] = d->e[j * 5 + e][mid] / w0;
				}
				for (int o = 0; o < no; o++)
					for (int e = 0; e < 5; e++)
						for (int i = 0; i < r; i++)
							h[(nl * o + j) * r + i] +=
								mom[e] * hin[(ni * o + j * 5 + e) * r + i];
			}
			for (int o = 0; o < no; o++)
				for (int i = 0; i < r; i++) {
					for (int j = 0; j < nl; j++)
						for (int k = 0; k < m && k <= i; k++)
							M[(size_t)(o * r + i) * (size_t)nu +
							  (size_t)(j * m + k)] = h[(nl * o + j) * r + i - k];
					rhs[o * r + i] =
						Y[o][s0 + (size_t)i] - r_past[o][HIST + i] + noise[o * r + i];
				}
			for (int i = no * r; i < ne; i++)
				rhs[i] = 0;
			second_difference_rows(M, nu, no * r, nl, m, sqrt(inv_lambda));
			LAPACKE_dgels(LAPACK_ROW_MAJOR, 'N', ne, nu, 1, M, nu, rhs, 1);
			double cost = 0;
			for (int i = nu; i < ne; i++)
				cost += rhs[i] * rhs[i];
			if (cost < best_cost) {
				best_cost = cost;
				memcpy(best, rhs, sizeof(double) * (size_t)nu);
			}
		}
		memcpy(rhs, best, sizeof(double) * (size_t)nu);
		free(noise);
		free(best);
		for (int q = 0; q < ni; q++)
			free(past[q]);
		for (int o = 0; o < no; o++)
			free(r_past[o]);
		double *qf = calloc((size_t)m, sizeof(double)), *qr = calloc((size_t)m, sizeof(double));
		for (int j = 0; j < nl; j++)
			for (int k = 0; k < m; k++) {
				qf[k] += (1 - d->lever[j]) * rhs[j * m + k];
				qr[k] += d->lever[j] * rhs[j * m + k];
			}
		invert_tally(d, s0, mid, m, qf, qr, &n_ok, &n_in, &se2);
		free(qf);
		free(qr);
		free(hin);
		free(h);
		free(M);
		free(rhs);
	}
	printf("  inverted for the lamella loads from %d outputs (lambda %g, noise %g N per sum): %d of %d "
	       "axles above 90 km/h with both passages, %d within 1 %% of the exact centroid's speed, "
	       "rms %.2f %%\n",
	       no, inv_lambda, inv_noise_n, n_ok, n_fast, n_in, n_ok ? 100 * sqrt(se2 / n_ok) : 0.0);
}

/* --wiener: the same three lamella loads estimated by a stationary deconvolution instead of a
 * dense solve per axle (wim_deconv, the product's code: per frequency bin the regularised least
 * squares (HᴴH + λ|D₂|² + ε)⁻¹Hᴴy with H the model's response to each lamella's tyres, its five
 * inputs combined with their moments of s as in invert4), over WF (--wiener-len) samples of the
 * outputs around the axle (noise added as there). Nothing of the previous axles is removed: the
 * deconvolution takes them as what they are, loads of the past. Prints the tally and the time
 * per axle. */
static int WF = 8192; /* --wiener-len N: samples of wiener4's window (a power of two) */
static double wiener_fmax_hz; /* --wiener-fmax HZ: the loads solved up to there (0: all) */

/* One axle's deconvolution for a half-track: its tyres' moments (the truth's with places 0,
 * each side's place with 1, the axle's place ± half from 2 on; with --bars-place a side counts
 * where its place is on the segment), solved on the outputs set; the misfit over [lo, hi) when
 * p is NULL, else the loads into p. */
struct track_try {
	struct wim_deconv *dc;
	const struct lane_data *d;
	size_t mid;
	double yl, q_side[2], ys[2];
	int n_on;
	double seg, axle_mom[5];
	int lo, hi;
};

static double try_track(const struct track_try *t, double half, double *p)
{
	const struct lane_data *d = t->d;
	double ys[2] = { t->ys[0], t->ys[1] }, mom[WIM_MAX_LAMELLAE][WIM_RESP_POWERS];
	if (inv_places >= 2)
		for (int side = 0; side < 2; side++)
			ys[side] = t->yl + (side ? half : -half);
	bool on[2];
	int n_side = 0;
	for (int side = 0; side < 2; side++) {
		on[side] = bars_place ? fabs(ys[side] / t->seg) <= 0.5 : t->q_side[side] > 0;
		n_side += on[side];
	}
	for (int j = 0; j < d->n_lam; j++) {
		double w0 = d->e[j * 5][t->mid];
		for (int e = 0; e < 5; e++) {
			if (inv_places) {
				mom[j][e] = 0;
				for (int side = 0; side < 2; side++)
					if (on[side])
						mom[j][e] += pow(ys[side] / t->seg, e) /
							     (bars_place ? n_side : t->n_on);
			} else {
				mom[j][e] = w0 > 1 ? d->e[j * 5 + e][t->mid] / w0 : t->axle_mom[e];
			}
		}
	}
	wim_deconv_solve(t->dc, (const double(*)[WIM_RESP_POWERS])mom, p, NULL);
	return p ? 0 : wim_deconv_misfit(t->dc, t->lo, t->hi);
}
static void wiener4(const struct lane_data *d, const struct wim_response *r, const size_t *a0,
		    const size_t *a1, int na, double slow_len)
{
	int no = r->n_out, nl = d->n_lam, n_ok = 0, n_in = 0, n_fast = 0;
	double *const *Y = no == 2 ? d->y : d->yb, noise_n = inv_noise_n / sqrt(no / 2.0), se2 = 0;
	struct wim_deconv *dc = NULL;
	if (r->n_lamellae != nl || wim_deconv_create(r, WF, inv_lambda, wiener_fmax_hz, &dc)) {
		printf("  deconvolved (Wiener): the model does not fit the lane, or wim_deconv_create "
		       "failed\n");
		return;
	}
	double *y = malloc(sizeof(double) * (size_t)no * WF), *p = malloc(sizeof(double) * (size_t)nl * WF);
	/* the model's static gains (bin 0), for --inv-places 5 */
	int ni = 5 * nl, per = 1 + 2 * r->n_modes;
	double *gain = malloc(sizeof(double) * (size_t)no * ni);
	for (int o = 0; o < no; o++)
		for (int in = 0; in < ni; in++) {
			const double *c = r->coef + ((size_t)o * ni + in) * per;
			double g = c[0];
			for (int k = 0; k < r->n_modes; k++) {
				double s1, s2;
				wim_response_section(r, k, &s1, &s2);
				g += WIM_RESP_SECTION_GAIN * (c[1 + 2 * k] + c[2 + 2 * k]) / (1 + s1 + s2);
			}
			gain[(size_t)o * ni + in] = g;
		}
	struct wim_rng rng;
	wim_rng_seed(&rng, 7);
	double t_run = 0, place_se = 0;
	int n_place = 0;
	for (int a = 0; a < na; a++) {
		if ((double)(a1[a] - a0[a]) >= slow_len || a0[a] < (size_t)WF / 2 + 40 ||
		    a1[a] + (size_t)WF / 2 > d->n)
			continue;
		n_fast++;
		size_t s0 = a0[a] - 40, mid = a0[a] + (a1[a] - a0[a]) / 2, c0 = mid - WF / 2;
		int m = (int)(a1[a] + 10 - s0);
		double q_side[2], ys[2], seg = 2 * d->y_mid_m, axle_mom[5];
		int n_on = side_places(d, mid, q_side, ys);
		double yl = (q_side[0] * ys[0] + q_side[1] * ys[1]) / (q_side[0] + q_side[1]);
		axle_s_moments(d, mid, axle_mom);
		for (int o = 0; o < no; o++)
			for (int i = 0; i < WF; i++)
				y[(size_t)o * WF + i] = Y[o][c0 + (size_t)i] + noise_n * wim_rng_normal(&rng);
		double Ab[WIM_MAX_BARS] = { 0 };
		if (bars_place && no == 2 * (no / 2)) {
			/* Σ y_b ∫B_b / Σ ∫B_b over the crossing, from the noisy bearings */
			double num = 0, den = 0;
			for (int b = 0; b < no / 2; b++) {
				double A = 0;
				for (int k = 0; k < m; k++)
					A += y[(size_t)(2 * b) * WF + (s0 - c0) + (size_t)k] +
					     y[(size_t)(2 * b + 1) * WF + (s0 - c0) + (size_t)k];
				num += d->bar_y_m[b] * A;
				den += A;
				Ab[b] = A;
			}
			double yb = den > 0 ? num / den : yl;
			place_se += (yb - yl) * (yb - yl);
			n_place++;
			yl = yb;
		}
		struct timespec t0, t1;
		clock_gettime(CLOCK_MONOTONIC, &t0);
		/* places 3: the half-track of 0.75-1.10 m whose loads explain the bearings best (a
		 * grid of 15), places 4: the same by the correction stage's track search */
		struct track_try tt = { dc,
					d,
					mid,
					yl,
					{ q_side[0], q_side[1] },
					{ ys[0], ys[1] },
					n_on,
					seg,
					{ axle_mom[0], axle_mom[1], axle_mom[2], axle_mom[3], axle_mom[4] },
					(int)(s0 - c0),
					(int)(s0 - c0) + m + 250 };
		wim_deconv_set_outputs(dc, y);
		double half = 0.95;
		if (inv_places == 3) {
			double best = INFINITY;
			for (int cand = 0; cand < 15; cand++) {
				double h = 0.75 + 0.025 * cand, f = try_track(&tt, h, NULL);
				if (f < best) {
					best = f;
					half = h;
				}
			}
		} else if (inv_places == 5 && bars_place) {
			/* the bars' shares of the crossing's force against the model's static ones for
			 * two tyres at yl' ± h (equal halves, summed over the lamellae): the place and
			 * the track that agree best, no solve */
			double tot = 0, best = INFINITY, y_best = yl;
			for (int b = 0; b < no / 2; b++)
				tot += Ab[b];
			for (double yc = yl - 0.3; tot > 0 && yc <= yl + 0.3; yc += 0.01)
				for (double h = 0.75; h <= 1.1001; h += 0.0125) {
					double G[WIM_MAX_BARS] = { 0 }, gt = 0, e2 = 0;
					for (int side = 0; side < 2; side++) {
						double sp = (yc + (side ? h : -h)) / seg;
						if (fabs(sp) > 0.5)
							continue;
						for (int b = 0; b < no / 2; b++)
							for (int j = 0; j < nl; j++) {
								double sk = 1;
								for (int e = 0; e < 5; e++, sk *= sp)
									G[b] += sk * (gain[(2 * b) * ni +
											   j * 5 + e] +
										      gain[(2 * b + 1) * ni +
											   j * 5 + e]);
							}
					}
					for (int b = 0; b < no / 2; b++)
						gt += G[b];
					if (!(gt > 0))
						continue;
					for (int b = 0; b < no / 2; b++)
						e2 += (Ab[b] / tot - G[b] / gt) * (Ab[b] / tot - G[b] / gt);
					if (e2 < best) {
						best = e2;
						y_best = yc;
						half = h;
					}
				}
			tt.yl = y_best;
		}
		if (inv_places == 4) /* the correction stage's own search (a side counts by its place) */
			wim_deconv_track(dc, yl / seg, 0.75 / seg, 1.10 / seg, 0.01 / seg, tt.lo, tt.hi, p,
					 NULL);
		else
			try_track(&tt, half, p);
		clock_gettime(CLOCK_MONOTONIC, &t1);
		t_run += (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
		double *qf = calloc((size_t)m, sizeof(double)), *qr = calloc((size_t)m, sizeof(double));
		for (int j = 0; j < nl; j++)
			for (int k = 0; k < m; k++) {
				double v = p[(size_t)j * WF + (s0 - c0) + (size_t)k];
				qf[k] += (1 - d->lever[j]) * v;
				qr[k] += d->lever[j] * v;
			}
		invert_tally(d, s0, mid, m, qf, qr, &n_ok, &n_in, &se2);
		free(qf);
		free(qr);
	}
	printf("  deconvolved (Wiener, %d samples, lambda %g, noise %g N per sum, places %d): %d of %d axles "
	       "above 90 km/h with both passages, %d within 1 %% of the exact centroid's speed, rms %.2f %%; "
	       "%.2f ms per axle\n",
	       WF, inv_lambda, inv_noise_n, inv_places, n_ok, n_fast, n_in,
	       n_ok ? 100 * sqrt(se2 / n_ok) : 0.0, n_fast ? 1e3 * t_run / n_fast : 0.0);
	if (n_place)
		printf("  the axles' places from the bars: rms %.1f mm from the truth's\n",
		       1e3 * sqrt(place_se / n_place));
	wim_deconv_free(dc);
	free(y);
	free(p);
	free(gain);
}

/* fit()'s model (B, column o for output o) as a wim_response; -EINVAL if it does not fit one */
static int as_response(const double *B, int no, int nl, const struct wim_mode *md, int nm, double rate_hz,
		       struct wim_response *r)
{
	int ni = 5 * nl, per = 1 + 2 * nm;
	struct wim_resp_mode rm[WIM_RESP_MAX_MODES];
	if (nm > WIM_RESP_MAX_MODES)
		return -EINVAL;
	for (int k = 0; k < nm; k++)
		rm[k] = (struct wim_resp_mode){ md[k].f_hz, md[k].zeta };
	int e = wim_response_init(r, no, nl, rate_hz, rm, nm);
	if (e)
		return e;
	for (int o = 0; o < no; o++)
		for (int in = 0; in < ni; in++)
			for (int c = 0; c < per; c++)
				r->coef[((size_t)o * ni + in) * per + c] = B[no * (in * per + c) + o];
	return 0;
}

/* ---- --passage-fit: the ringing estimated through the model, for the centroid's passages ---- */

/* the cumulative pressure 1 − u⁴ of the patch over u ∈ [−1, 1], unnormalised (as lib/event.c) */
static double patch_cum(double u)
{
	u = u < -1.0 ? -1.0 : u > 1.0 ? 1.0 : u;
	double u2 = u * u;
	return u - u * u2 * u2 / 5;
}

/* The fitted model's response (B, column o for output o of no; fit()'s layout) to its ni input
 * sequences in (NULL: zero) over L samples, from rest, into out[0..no). */
static void model_response_n(const double *B, int no, const struct wim_mode *md, int nm, double rate_hz,
			     double *const *in, int ni, int L, double *const *out)
{
	int per = 1 + 2 * nm;
	for (int o = 0; o < no; o++)
		memset(out[o], 0, sizeof(double) * (size_t)L);
	for (int q = 0; q < ni; q++) {
		if (!in[q])
			continue;
		const double *u = in[q];
		for (int o = 0; o < no; o++)
			for (int i = 0; i < L; i++)
				out[o][i] += B[no * (q * per) + o] * u[i];
		for (int k = 0; k < nm; k++) {
			double a1, a2;
			section_poles(&md[k], rate_hz, &a1, &a2);
			const double *b0 = B + no * (q * per + 1 + 2 * k),
				     *b1 = B + no * (q * per + 2 + 2 * k);
			double xm1 = 0, xm2 = 0;
			for (int i = 0; i < L; i++) {
				double x0 = 1e-3 * u[i] - a1 * xm1 - a2 * xm2;
				for (int o = 0; o < no; o++)
					out[o][i] += b0[o] * x0 + b1[o] * xm1;
				xm2 = xm1;
				xm1 = x0;
			}
		}
	}
}

static void model_response(const double *B, const struct wim_mode *md, int nm, double rate_hz,
			   double *const *in, int ni, int L, double *const *out)
{
	model_response_n(B, 2, md, nm, rate_hz, in, ni, L, out);
}

#define PF_MAX_BASIS 60
#define PF_MAX_IN (WIM_MAX_LAMELLAE * 5 > 12 ? WIM_MAX_LAMELLAE * 5 : 12)

/* One fast axle's window for the passage fit: the two measured sums (the previous axles'
 * response removed), the loaded sides, their places and shares of the load. */
struct pf_axle {
	const struct lane_data *d;
	const double *B;
	const struct wim_mode *md;
	int nm, L, n_basis, knots, order; /* order: +1 where lamella 0 is crossed first */
	int kind, ni; /* the model's kind (3 or 4) and its number of inputs */
	double rate_hz, y_side[2], share[2];
	double mom[5]; /* kind 4: the load-weighted mean of s⁰..s⁴ over the axle's tyres */
	bool on[2];
	double *meas[2];
	double *in[PF_MAX_IN], *resp[PF_MAX_BASIS][2], *lever[PF_MAX_BASIS][2];
	double coef[PF_MAX_BASIS];
	bool no_joint; /* fit the exact lever sums with the patch alone (no joint model) */
};

/* The misfit after the linear least squares for the force at speed p[0] (m/s), the patch centre
 * at the middle lamella at sample p[1] and patch length p[2]: the force is piecewise linear in
 * time (knots every pf->knots samples, centred on p[1]), shared by the sides as measured, on the
 * patch of lib/event.c's level_model (the rig's geometry and pressure, gaps bridged); resp and
 * lever hold each force basis's model response and lever sums, coef the force. */
static double pf_misfit(struct pf_axle *pf, const double *p, double *res)
{
	const struct lane_data *d = pf->d;
	int nl = d->n_lam, L = pf->L;
	double v = p[0], t0 = p[1], k = 2 / p[2], dt = 1 / pf->rate_hz;
	double half = 0.5 * d->total_w_m, hw = 0.5 * d->lam_w_m, g1 = patch_cum(1.0);
	double xl[WIM_MAX_LAMELLAE];
	for (int j = 0; j < nl; j++)
		xl[j] = pf->order * (j - 0.5 * (nl - 1)) * d->pitch_m;
	double *qf = malloc(sizeof(double) * (size_t)L), *qr = malloc(sizeof(double) * (size_t)L);
	double *shl[WIM_MAX_LAMELLAE];
	for (int j = 0; j < nl; j++)
		shl[j] = calloc((size_t)L, sizeof(double));
	int first = -1, last = -1;
	for (int i = 0; i < L; i++) {
		double x = v * (i - t0) * dt, sh[WIM_MAX_LAMELLAE], lam = 0;
		double sup = (patch_cum(k * (-half - x)) + g1) + (g1 - patch_cum(k * (half - x)));
		for (int j = 0; j < nl; j++) {
			sh[j] = patch_cum(k * (xl[j] + hw - x)) - patch_cum(k * (xl[j] - hw - x));
			lam += sh[j];
		}
		qf[i] = qr[i] = 0;
		if (!(lam > 1e-9))
			continue;
		first = first < 0 ? i : first;
		last = i;
		for (int j = 0; j < nl; j++) {
			qf[i] += (1 - d->lever[j]) * sh[j] / (sup + lam);
			qr[i] += d->lever[j] * sh[j] / (sup + lam);
			shl[j][i] = sh[j] / (sup + lam);
		}
	}
	if (!pf->n_basis) {
		pf->n_basis = 2 * (int)ceil(0.5 * (last - first) / pf->knots) + 3;
		pf->n_basis = pf->n_basis < PF_MAX_BASIS ? pf->n_basis : PF_MAX_BASIS - 1;
	}
	int nb = pf->n_basis;
	for (int b = 0; b < nb; b++) {
		for (int q = 0; q < pf->ni; q++)
			memset(pf->in[q], 0, sizeof(double) * (size_t)L);
		for (int i = 0; i < L; i++) {
			double u = (i - t0) / pf->knots - (b - 0.5 * (nb - 1));
			double f = fabs(u) < 1 ? 1 - fabs(u) : 0;
			pf->lever[b][0][i] = f * qf[i];
			pf->lever[b][1][i] = f * qr[i];
			if (pf->kind == 4) {
				for (int j = 0; j < nl; j++)
					for (int e = 0; e < 5; e++)
						pf->in[j * 5 + e][i] = f * shl[j][i] * pf->mom[e];
				continue;
			}
			for (int side = 0; side < 2; side++)
				for (int e = 0; e < 3 && pf->on[side]; e++) {
					double g = pf->share[side] *
						   (e == 0   ? 1
						    : e == 1 ? pf->y_side[side]
							     : pf->y_side[side] * pf->y_side[side]);
					pf->in[side * 6 + e][i] = f * qf[i] * g;
					pf->in[side * 6 + 3 + e][i] = f * qr[i] * g;
				}
		}
		if (pf->no_joint)
			for (int o = 0; o < 2; o++)
				memcpy(pf->resp[b][o], pf->lever[b][o], sizeof(double) * (size_t)L);
		else
			model_response(pf->B, pf->md, pf->nm, pf->rate_hz, pf->in, pf->ni, L, pf->resp[b]);
	}
	free(qf);
	free(qr);
	for (int j = 0; j < nl; j++)
		free(shl[j]);
	/* the force by least squares (a small ridge for the knots the patch does not reach) */
	double A[PF_MAX_BASIS * PF_MAX_BASIS] = { 0 }, rhs[PF_MAX_BASIS] = { 0 }, dmax = 0;
	for (int o = 0; o < 2; o++)
		for (int i = 0; i < L; i++)
			for (int a = 0; a < nb; a++) {
				rhs[a] += pf->resp[a][o][i] * pf->meas[o][i];
				for (int b = 0; b < nb; b++)
					A[a * nb + b] += pf->resp[a][o][i] * pf->resp[b][o][i];
			}
	for (int a = 0; a < nb; a++)
		dmax = fmax(dmax, A[a * nb + a]);
	for (int a = 0; a < nb; a++)
		A[a * nb + a] += 1e-7 * dmax;
	if (wim_la_solve(nb, 1, A, rhs, pf->coef))
		return INFINITY;
	double cost = 0;
	for (int o = 0; o < 2; o++)
		for (int i = 0; i < L; i++) {
			double m = 0;
			for (int a = 0; a < nb; a++)
				m += pf->coef[a] * pf->resp[a][o][i];
			if (res)
				res[o * L + i] = pf->meas[o][i] - m;
			cost += (pf->meas[o][i] - m) * (pf->meas[o][i] - m);
		}
	return cost;
}

/* Levenberg–Marquardt on pf_misfit over speed, time and patch length from p (numerical Jacobian;
 * the force is solved inside each misfit: variable projection) */
static void pf_solve(struct pf_axle *pf, double *p)
{
	int n = 2 * pf->L;
	double *r0 = malloc(sizeof(double) * (size_t)n), *J[3];
	for (int a = 0; a < 3; a++)
		J[a] = malloc(sizeof(double) * (size_t)n);
	double lambda = 1e-2, cost = pf_misfit(pf, p, r0);
	for (int it = 0; it < 40; it++) {
		const double h[3] = { 1e-4 * p[0], 0.02, 1e-3 };
		for (int a = 0; a < 3; a++) {
			double q[3] = { p[0], p[1], p[2] };
			q[a] += h[a];
			pf_misfit(pf, q, J[a]);
			for (int i = 0; i < n; i++)
				J[a][i] = (r0[i] - J[a][i]) / h[a];
		}
		double JtJ[9] = { 0 }, Jtr[3] = { 0 };
		for (int i = 0; i < n; i++)
			for (int a = 0; a < 3; a++) {
				Jtr[a] += J[a][i] * r0[i];
				for (int b = 0; b < 3; b++)
					JtJ[3 * a + b] += J[a][i] * J[b][i];
			}
		bool improved = false;
		for (int tries = 0; tries < 10 && !improved; tries++) {
			double A[9], dp[3];
			memcpy(A, JtJ, sizeof(A));
			for (int a = 0; a < 3; a++)
				A[4 * a] *= 1 + lambda;
			if (wim_la_solve(3, 1, A, Jtr, dp))
				break;
			double q[3] = { p[0] + dp[0], p[1] + dp[1], fmin(fmax(p[2] + dp[2], 0.05), 0.45) };
			double c1 = pf_misfit(pf, q, NULL);
			if (c1 < cost) {
				memcpy(p, q, sizeof(q));
				cost = pf_misfit(pf, p, r0);
				lambda *= 0.3;
				improved = true;
			} else {
				lambda *= 10;
			}
		}
		if (!improved)
			break;
	}
	free(r0);
	for (int a = 0; a < 3; a++)
		free(J[a]);
}

struct pf_tally {
	int n;
	double e[MAX_AXLES];
};

static void pf_count(struct pf_tally *t, double e)
{
	if (t->n < MAX_AXLES)
		t->e[t->n++] = fabs(e);
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

/* the count within 1 %, the median and the 95th percentile of |error| */
static void pf_print(const char *what, struct pf_tally *t)
{
	int within = 0;
	for (int i = 0; i < t->n; i++)
		within += t->e[i] < 0.01;
	qsort(t->e, (size_t)t->n, sizeof(double), cmp_double);
	printf("    %-44s %3d axles, %3d within 1 %%, median |e| %.2f %%, p95 %.2f %%\n", what, t->n, within,
	       t->n ? 100 * t->e[t->n / 2] : 0.0, t->n ? 100 * t->e[(int)(0.95 * (t->n - 1))] : 0.0);
}

/* the centroid's speed (m/s) from the passages of the sums F, R over m samples, 0 if one is
 * missing */
static double passage_speed(const struct lane_data *d, const double *F, const double *R, int m, double min_n,
			    double rate_hz)
{
	double t[2];
	return passages(F, R, m, d->pitch_m, d->l_bar_m, min_n, t) ? d->pitch_m / ((t[1] - t[0]) / rate_hz)
								   : 0;
}

/* --passage-fit: for each fast axle, the patch crossing the lamellae fitted through the kind 3
 * model B to its window of the two sums (with white noise of NOISE_N added, the previous axles'
 * response removed as a tracking stage would), against the exact centroid's speed (the passages
 * of the applied loads' lever sums). Printed: the fit's own speed; the passages of the sums with
 * the fitted input's ringing (its model response minus its lever sums) taken out; the same with
 * the applied loads' ringing taken out (what a perfect estimate of the input gives with this
 * model); and the fit of the patch alone to the exact lever sums (no joint: the patch model's
 * own error). The fit starts 2 % fast, about where the moments' speed lies. */
static void passage_fit(const struct lane_data *d, int kind, const double *B, const struct wim_mode *md,
			int nm, double rate_hz, const size_t *a0, const size_t *a1, int na, double slow_len)
{
	int ni = kind == 4 ? 5 * d->n_lam : 12;
	double *const *src = kind == 4 ? d->e : d->p;
	enum { HIST = 3000 };
	struct wim_rng rng;
	wim_rng_seed(&rng, 11);
	static struct pf_tally fitted, ringing_fit, ringing_true, patch_only;
	fitted.n = ringing_fit.n = ringing_true.n = patch_only.n = 0;
	int n_fast = 0, order = 1;
	/* which lamella the wheels cross first: the one whose load comes first on the first axle */
	if (na > 0) {
		double t_first = 0, w_first = 0, t_last = 0, w_last = 0;
		for (size_t i = a0[0]; i < a1[0]; i++) {
			t_first += (double)i * d->u[0][i];
			w_first += d->u[0][i];
			t_last += (double)i * d->u[d->n_lam - 1][i];
			w_last += d->u[d->n_lam - 1][i];
		}
		order = t_first / w_first < t_last / w_last ? 1 : -1;
	}
	for (int a = 0; a < na; a++) {
		if ((double)(a1[a] - a0[a]) >= slow_len || a0[a] < HIST + 40 || a1[a] + 250 > d->n)
			continue;
		n_fast++;
		size_t s0 = a0[a] - 40, mid = a0[a] + (a1[a] - a0[a]) / 2;
		int L = (int)(a1[a] + 250 - s0), m = (int)(a1[a] + 10 - s0), LH = HIST + L;
		double min_n = 0.15 * (d->q[0][mid] + d->q[1][mid]);
		double v_true = passage_speed(d, d->q[0] + s0, d->q[1] + s0, m, 1.0, rate_hz);
		if (!(v_true > 0))
			continue;
		/* the model's response to the applied loads: before the window alone (the previous
		 * axles), and all of them (for the true ringing) */
		double *past[PF_MAX_IN], *all[PF_MAX_IN], *r_past[2], *r_all[2];
		for (int q = 0; q < ni; q++) {
			past[q] = calloc((size_t)LH, sizeof(double));
			all[q] = calloc((size_t)LH, sizeof(double));
			for (int i = 0; i < LH; i++)
				all[q][i] = src[q][s0 - HIST + (size_t)i];
			memcpy(past[q], all[q], sizeof(double) * HIST);
		}
		for (int o = 0; o < 2; o++) {
			r_past[o] = malloc(sizeof(double) * (size_t)LH);
			r_all[o] = malloc(sizeof(double) * (size_t)LH);
		}
		model_response(B, md, nm, rate_hz, past, ni, LH, r_past);
		model_response(B, md, nm, rate_hz, all, ni, LH, r_all);
		struct pf_axle pf = { .d = d,
				      .B = B,
				      .md = md,
				      .nm = nm,
				      .L = L,
				      .knots = pf_knots,
				      .order = order,
				      .kind = kind,
				      .ni = ni,
				      .rate_hz = rate_hz };
		if (kind == 4)
			axle_s_moments(d, mid, pf.mom);
		double q0[2];
		side_places(d, mid, q0, pf.y_side);
		for (int side = 0; side < 2; side++) {
			pf.on[side] = q0[side] > 0;
			pf.share[side] = q0[side] / (q0[0] + q0[1]);
		}
		double *noisy[2], *out[2];
		for (int o = 0; o < 2; o++) {
			noisy[o] = malloc(sizeof(double) * (size_t)L);
			out[o] = malloc(sizeof(double) * (size_t)L);
			for (int i = 0; i < L; i++)
				noisy[o][i] = d->y[o][s0 + (size_t)i] + pf_noise_n * wim_rng_normal(&rng) -
					      r_past[o][HIST + i];
		}
		for (int q = 0; q < ni; q++)
			pf.in[q] = malloc(sizeof(double) * (size_t)L);
		for (int b = 0; b < PF_MAX_BASIS; b++)
			for (int o = 0; o < 2; o++) {
				pf.resp[b][o] = malloc(sizeof(double) * (size_t)L);
				pf.lever[b][o] = malloc(sizeof(double) * (size_t)L);
			}
		/* the fit through the model, its speed and its ringing taken out */
		double p[3] = { 1.02 * v_true, 0.5 * (a0[a] + a1[a]) - (double)s0, 0.2 };
		pf.meas[0] = noisy[0];
		pf.meas[1] = noisy[1];
		pf_solve(&pf, p);
		pf_count(&fitted, p[0] / v_true - 1);
		pf_misfit(&pf, p, NULL);
		for (int o = 0; o < 2; o++)
			for (int i = 0; i < L; i++) {
				double ring = 0;
				for (int b = 0; b < pf.n_basis; b++)
					ring += pf.coef[b] * (pf.resp[b][o][i] - pf.lever[b][o][i]);
				out[o][i] = noisy[o][i] - ring;
			}
		double v = passage_speed(d, out[0], out[1], m, min_n, rate_hz);
		if (v > 0)
			pf_count(&ringing_fit, v / v_true - 1);
		/* the applied loads' ringing taken out */
		for (int o = 0; o < 2; o++)
			for (int i = 0; i < L; i++)
				out[o][i] = noisy[o][i] + r_past[o][HIST + i] -
					    (r_all[o][HIST + i] - d->q[o][s0 + (size_t)i]);
		v = passage_speed(d, out[0], out[1], m, min_n, rate_hz);
		if (v > 0)
			pf_count(&ringing_true, v / v_true - 1);
		/* the patch alone on the exact lever sums */
		double pp[3] = { 1.02 * v_true, 0.5 * (a0[a] + a1[a]) - (double)s0, 0.2 };
		pf.meas[0] = d->q[0] + s0;
		pf.meas[1] = d->q[1] + s0;
		pf.no_joint = true;
		pf.n_basis = 0;
		pf_solve(&pf, pp);
		pf_count(&patch_only, pp[0] / v_true - 1);
		for (int q = 0; q < ni; q++) {
			free(past[q]);
			free(all[q]);
			free(pf.in[q]);
		}
		for (int o = 0; o < 2; o++) {
			free(r_past[o]);
			free(r_all[o]);
			free(noisy[o]);
			free(out[o]);
		}
		for (int b = 0; b < PF_MAX_BASIS; b++)
			for (int o = 0; o < 2; o++) {
				free(pf.resp[b][o]);
				free(pf.lever[b][o]);
			}
	}
	printf("  passage fit (noise %g N per sum, force knots every %d samples), %d axles above 90 km/h, "
	       "speed against the exact centroid's:\n",
	       pf_noise_n, pf_knots, n_fast);
	pf_print("fitted through the model", &fitted);
	pf_print("passages, the fitted input's ringing out", &ringing_fit);
	pf_print("passages, the applied loads' ringing out", &ringing_true);
	pf_print("the patch alone on the exact lever sums", &patch_only);
}

/* --ringing-modes: where a fitted kind 0 model puts the ringing of the fast axles (the measured
 * sums less the exact lever sums), in the lane sum S = F + R and the difference D = R − F: each
 * mode's response less its static part, modes within 2 % of each other's frequency taken as
 * one group (the lamellae's nearly equal modes are not told apart), the groups in order of their
 * energy and the rms of what is left of S's and D's ringing once the first ones are taken out. */
static void ringing_modes(const struct lane_data *d, const double *B, const struct wim_mode *md, int nm,
			  double rate_hz, double *const *x, const size_t *a0, const size_t *a1, int na,
			  double slow_len)
{
	int per = 1 + 2 * nm, group[MAX_MODES], ng = 0, by_f[MAX_MODES];
	for (int k = 0; k < nm; k++)
		by_f[k] = k;
	for (int i = 0; i < nm; i++)
		for (int j = i + 1; j < nm; j++)
			if (md[by_f[j]].f_hz < md[by_f[i]].f_hz) {
				int t = by_f[i];
				by_f[i] = by_f[j];
				by_f[j] = t;
			}
	for (int i = 0; i < nm; i++) {
		if (i > 0 && md[by_f[i]].f_hz > 1.02 * md[by_f[i - 1]].f_hz)
			ng++;
		group[by_f[i]] = ng;
	}
	ng++;
	/* each mode's static gain from input in to output o */
	double G[MAX_MODES][2][2];
	for (int k = 0; k < nm; k++) {
		double a1k, a2k;
		section_poles(&md[k], rate_hz, &a1k, &a2k);
		for (int in = 0; in < 2; in++)
			for (int o = 0; o < 2; o++)
				G[k][in][o] = 1e-3 *
					      (B[2 * (in * per + 1 + 2 * k) + o] +
					       B[2 * (in * per + 2 + 2 * k) + o]) /
					      (1 + a1k + a2k);
	}
	double e_ring[2] = { 0 }, e_own[MAX_MODES][2] = { { 0 } }, e_left[MAX_MODES + 1][2] = { { 0 } };
	double f_lo[MAX_MODES], f_hi[MAX_MODES];
	int order[MAX_MODES], n_fast = 0;
	for (int g = 0; g < ng; g++) {
		order[g] = g;
		f_lo[g] = INFINITY;
		f_hi[g] = 0;
	}
	for (int k = 0; k < nm; k++) {
		f_lo[group[k]] = fmin(f_lo[group[k]], md[k].f_hz);
		f_hi[group[k]] = fmax(f_hi[group[k]], md[k].f_hz);
	}
	for (int pass = 0; pass < 2; pass++) {
		if (pass == 1)
			for (int i = 0; i < ng; i++)
				for (int j = i + 1; j < ng; j++)
					if (e_own[order[j]][0] + e_own[order[j]][1] >
					    e_own[order[i]][0] + e_own[order[i]][1]) {
						int t = order[i];
						order[i] = order[j];
						order[j] = t;
					}
		for (int a = 0; a < na; a++) {
			if ((double)(a1[a] - a0[a]) >= slow_len || a0[a] <= BEFORE || a1[a] + AFTER >= d->n)
				continue;
			n_fast += pass == 0;
			for (size_t i = a0[a] - BEFORE; i < a1[a] + AFTER; i++) {
				double yf = d->y[0][i], yr = d->y[1][i], qf = d->q[0][i], qr = d->q[1][i];
				double ring[2] = { (yf + yr) - (qf + qr), (yr - yf) - (qr - qf) };
				double gr[MAX_MODES][2] = { { 0 } };
				for (int k = 0; k < nm; k++) {
					double c[2] = { 0, 0 };
					for (int o = 0; o < 2; o++)
						for (int in = 0; in < 2; in++)
							c[o] += B[2 * (in * per + 1 + 2 * k) + o] *
									x[in * per + 1 + 2 * k][i] +
								B[2 * (in * per + 2 + 2 * k) + o] *
									x[in * per + 2 + 2 * k][i] -
								G[k][in][o] * d->q[in][i];
					gr[group[k]][0] += c[0] + c[1];
					gr[group[k]][1] += c[1] - c[0];
				}
				for (int o = 0; o < 2; o++) {
					if (pass == 0) {
						e_ring[o] += ring[o] * ring[o];
						for (int g = 0; g < ng; g++)
							e_own[g][o] += gr[g][o] * gr[g][o];
						continue;
					}
					double left = ring[o];
					e_left[0][o] += left * left;
					for (int m = 0; m < ng; m++) {
						left -= gr[order[m]][o];
						e_left[m + 1][o] += left * left;
					}
				}
			}
		}
	}
	printf("  the ringing of %d axles above 90 km/h (the sums less the exact lever sums) by groups of "
	       "modes, "
	       "in order of energy: its own rms and what is left once it and those before are out, over "
	       "the ringing's rms\n",
	       n_fast);
	for (int m = 0; m < ng; m++)
		printf("    %6.1f-%6.1f Hz: own S %6.1f %% D %6.1f %%, left S %5.1f %% D %5.1f %%\n",
		       f_lo[order[m]], f_hi[order[m]], 100 * sqrt(e_own[order[m]][0] / e_ring[0]),
		       100 * sqrt(e_own[order[m]][1] / e_ring[1]),
		       100 * sqrt(e_left[m + 1][0] / e_left[0][0]),
		       100 * sqrt(e_left[m + 1][1] / e_left[0][1]));
}

/* The least-squares model of a lane's two sums from its inputs (kind 0: the two lever sums, 1:
 * the lamella loads, 2: the lamella loads of each wheel, 3: each side's lever sums times 1, y
 * and y² of its place, 4: each lamella's tyre loads times s⁰..s⁴; kind 5: kind 4's inputs, each
 * bearing an output); prints the residual ratios. */
/* The regressors of a model of the given kind over d's samples: per input its value, then per
 * mode its second-order section's two states (ni · (1 + 2·nm) series of d->n samples). */
static double **regressors(const struct lane_data *d, int kind, const struct wim_mode *md, int nm,
			   double rate_hz, int *ret_ni)
{
	int ni = kind == 0   ? 2
		 : kind == 1 ? d->n_lam
		 : kind == 2 ? 2 * d->n_lam
		 : kind == 3 ? 12
			     : 5 * d->n_lam,
	    per = 1 + 2 * nm, np = ni * per;
	size_t n = d->n;
	double **x = calloc((size_t)np, sizeof(double *));
	for (int p = 0; p < np; p++)
		x[p] = calloc(n, sizeof(double));
	for (int in = 0; in < ni; in++) {
		const double *u = kind == 0   ? d->q[in]
				  : kind == 1 ? d->u[in]
				  : kind == 2 ? d->w[in]
				  : kind == 3 ? d->p[in]
					      : d->e[in];
		memcpy(x[in * per], u, n * sizeof(double));
		for (int k = 0; k < nm; k++) {
			double a1, a2;
			section_poles(&md[k], rate_hz, &a1, &a2);
			double *x0 = x[in * per + 1 + 2 * k], *x1 = x[in * per + 2 + 2 * k];
			for (size_t i = 0; i < n; i++) {
				x0[i] = 1e-3 * u[i] - a1 * (i > 0 ? x0[i - 1] : 0) -
					a2 * (i > 1 ? x0[i - 2] : 0);
				x1[i] = i > 0 ? x0[i - 1] : 0;
			}
		}
	}
	*ret_ni = ni;
	return x;
}

/* The hammer hits in a lane's data: where the impulses' load (the lamellae's s⁰ moments) rises
 * above 1 N with no wheel on the joint; their first samples into h0 (at most max). */
static int hit_starts(const struct lane_data *d, size_t *h0, int max)
{
	int nh = 0;
	for (size_t i = 1; i < d->n && nh < max; i++) {
		double e0 = 0, e1 = 0;
		for (int j = 0; j < d->n_lam; j++) {
			e0 += d->e[j * 5][i];
			e1 += d->e[j * 5][i - 1];
		}
		if (e0 > 1 && !(e1 > 1) && !(d->q[0][i] + d->q[1][i] > 1))
			h0[nh++] = i;
	}
	return nh;
}

/* Keep of a hits run only HIT_LEAD samples before each hit and HIT_LEN from it (the rest is the
 * runs' traffic and quiet): the regressors start at rest HIT_LEAD ahead of each hit. */
static int compact_hits(struct lane_data *d)
{
	static size_t h0[MAX_AXLES];
	int nh = hit_starts(d, h0, MAX_AXLES);
	size_t n = 0;
	for (int h = 0; h < nh; h++)
		if (h0[h] >= HIT_LEAD && h0[h] + HIT_LEN <= d->n)
			n += HIT_LEAD + HIT_LEN;
	double **series[] = { d->y, d->q, d->p, d->yb, d->e, d->u, d->w };
	int counts[] = { 2, 2, 12, d->n_bear, 5 * d->n_lam, d->n_lam, 2 * d->n_lam };
	for (int g = 0; g < 7; g++)
		for (int k = 0; k < counts[g]; k++) {
			double *nv = malloc(sizeof(double) * (n ? n : 1)), *ov = series[g][k];
			if (!nv)
				return -1;
			size_t at = 0;
			for (int h = 0; h < nh; h++)
				if (h0[h] >= HIT_LEAD && h0[h] + HIT_LEN <= d->n) {
					memcpy(nv + at, ov + h0[h] - HIT_LEAD,
					       sizeof(double) * (HIT_LEAD + HIT_LEN));
					at += HIT_LEAD + HIT_LEN;
				}
			free(ov);
			series[g][k] = nv;
		}
	d->n = d->cap = n;
	return 0;
}

/* Fit a model of the given kind (poles md) and print how well it explains d's axles; trained on
 * d's own axles, or, with train, on the hammer hits in train's data (HIT_LEN samples each from
 * BEFORE ahead of the hit: what a site can record with an instrumented hammer). */
/* The axles of d: runs of the applied load above 1 N (a0: first sample, a1: one past the last),
 * every --runs M-th from the P-th. */
static int find_axles(const struct lane_data *d, size_t *a0, size_t *a1)
{
	int na = 0, n_runs = 0;
	for (size_t i = 1; i < d->n && na < MAX_AXLES; i++) {
		bool on = d->q[0][i] + d->q[1][i] > 1, was = d->q[0][i - 1] + d->q[1][i - 1] > 1;
		if (on && !was)
			a0[na] = i;
		if (!on && was && n_runs++ % runs_m == runs_p)
			a1[na++] = i;
	}
	return na;
}

/* samples of an axle's crossing (the joint's total width and a patch) at 90 km/h: shorter runs
 * are the fast axles */
static double slow_samples(double rate_hz)
{
	return 0.84 / (90 / 3.6) * rate_hz;
}

static void fit(const struct lane_data *d, const struct lane_data *train, int kind, const struct wim_mode *md,
		int nm, double rate_hz, const char *poles)
{
	int ni, no = kind == 5 ? d->n_bear : 2, per = 1 + 2 * nm;
	double **x = regressors(d, kind, md, nm, rate_hz, &ni),
	       **xt = train ? regressors(train, kind, md, nm, rate_hz, &ni) : x;
	int np = ni * per;
	size_t n = d->n;
	/* axles: runs of the applied load above 1 N; slow ones for the fit */
	static size_t a0[MAX_AXLES], a1[MAX_AXLES];
	int na = find_axles(d, a0, a1);
	double slow_len = slow_samples(rate_hz);
	/* the training windows: d's slow axles (or all), or train's hits */
	static size_t w0[MAX_AXLES], w1[MAX_AXLES];
	int nw = 0;
	if (train) {
		nw = hit_starts(train, w0, MAX_AXLES);
		for (int h = 0; h < nw; h++)
			w1[h] = w0[h] + HIT_LEN;
		int kept = 0;
		for (int h = 0; h < nw; h++)
			if (w0[h] > BEFORE && w1[h] <= train->n) {
				w0[kept] = w0[h] - BEFORE;
				w1[kept++] = w1[h];
			}
		nw = kept;
	} else {
		for (int a = 0; a < na; a++)
			if ((train_all || (double)(a1[a] - a0[a]) >= slow_len) && a0[a] > BEFORE &&
			    a1[a] + AFTER < n) {
				w0[nw] = a0[a] - BEFORE;
				w1[nw++] = a1[a] + AFTER;
			}
	}
	size_t rows = 0;
	for (int w = 0; w < nw; w++)
		rows += w1[w] - w0[w];
	if (rows < (size_t)np) {
		printf("lane %d: too few %s\n", d->lane, train ? "hits" : "slow axles");
		goto out;
	}
	double *const *Y = no == 2 ? d->y : d->yb;
	double *const *Yt = train ? (no == 2 ? train->y : train->yb) : Y;
	double *A = malloc(rows * (size_t)np * sizeof(double)),
	       *B = malloc(rows * (size_t)no * sizeof(double));
	double *sv = malloc((size_t)np * sizeof(double));
	size_t r = 0;
	for (int w = 0; w < nw; w++)
		for (size_t i = w0[w]; i < w1[w]; i++, r++) {
			for (int p = 0; p < np; p++)
				A[r * (size_t)np + (size_t)p] = xt[p][i];
			for (int o = 0; o < no; o++)
				B[(size_t)no * r + (size_t)o] = Yt[o][i];
		}
	lapack_int rank = 0;
	LAPACKE_dgelsd(LAPACK_ROW_MAJOR, (lapack_int)rows, np, no, A, np, B, no, sv, 1e-10, &rank);
	printf("lane %d, %s, %s poles (%d), fitted on %s: %zu rows, %d parameters, rank %d\n", d->lane,
	       kind == 0   ? "the lever sums"
	       : kind == 1 ? "the lamella loads"
	       : kind == 2 ? "each wheel's lamella loads"
	       : kind == 3 ? "each side's lever sums over its place (quadratic)"
	       : kind == 4 ? "each lamella's tyre loads over their places (quartic: the rig's structure)"
			   : "the same, each bearing as an output",
	       poles, nm,
	       train	   ? "the hammer hits (noise added)"
	       : train_all ? "every axle"
			   : "the axles below 90 km/h",
	       rows, np, (int)rank);
	for (int o = 0; o < no; o++) {
		double rs[2] = { 0 }, ps[2] = { 0 };
		int cnt[2] = { 0 };
		for (int a = 0; a < na; a++) {
			if (a0[a] <= BEFORE || a1[a] + AFTER >= n)
				continue;
			int fast = (double)(a1[a] - a0[a]) < slow_len;
			cnt[fast]++;
			for (size_t i = a0[a] - BEFORE; i < a1[a] + AFTER; i++) {
				double m = 0;
				for (int p = 0; p < np; p++)
					m += B[(size_t)no * (size_t)p + (size_t)o] * x[p][i];
				rs[fast] += (Y[o][i] - m) * (Y[o][i] - m);
				ps[fast] += Y[o][i] * Y[o][i];
			}
		}
		printf("  %s %d: residual / signal (rms) %.3f %% on %d axles below 90 km/h, %.3f %% on %d "
		       "above\n",
		       o & 1 ? "rear " : "front", no == 2 ? 0 : o / 2, 100 * sqrt(rs[0] / ps[0]), cnt[0],
		       100 * sqrt(rs[1] / ps[1]), cnt[1]);
	}
	if (ringing_modes_on && kind == 0)
		ringing_modes(d, B, md, nm, rate_hz, x, a0, a1, na, slow_len);
	if (passage_fit_on && (kind == 3 || kind == 4))
		passage_fit(d, kind, B, md, nm, rate_hz, a0, a1, na, slow_len);
	if (invert && (kind == 0 || kind == 3))
		invert_model(d, kind, B, md, nm, rate_hz, a0, a1, na, slow_len);
	if (invert && (kind == 4 || kind == 5))
		invert4(d, no, B, md, nm, rate_hz, a0, a1, na, slow_len);
	struct wim_response resp;
	if (wiener_on && (kind == 4 || kind == 5) && !as_response(B, no, d->n_lam, md, nm, rate_hz, &resp)) {
		wiener4(d, &resp, a0, a1, na, slow_len);
		wim_response_free(&resp);
	}
	free(A);
	free(B);
	free(sv);
out:
	for (int p = 0; p < np; p++) {
		free(x[p]);
		if (train)
			free(xt[p]);
	}
	free(x);
	if (train)
		free(xt);
}

/* Run a scenario's plan through the rig in memory into c (the loads sink): duration_s of it, or
 * with hits_n > 0 a hits scenario with that many hammer impulses per lane of hits_ms each, as
 * long as it takes to make them. The scenario is loaded into s. */
static int run_scenario(const char *path, double duration_s, int n_hits, double hit_ms,
			struct wim_scenario *s, struct collect *c)
{
	struct wim_diag d = { 0 };
	if (wim_scenario_load(path, s, &d)) {
		fprintf(stderr, "joint_model_fit: %s\n", d.msg);
		return 1;
	}
	if (n_hits > 0) {
		if (s->kind != WIM_SCEN_HITS) {
			fprintf(stderr, "joint_model_fit: %s is not a hits scenario\n", path);
			return 1;
		}
		s->impulses_per_lane = n_hits;
		s->impulse_ms = hit_ms;
		/* one hit in every quiet gap of more than 6 s between the runs */
		duration_s = (n_hits + 2) * 1.5 * s->run_gap_s + 30;
	}
	s->duration_s = duration_s;
	struct wim_plan plan;
	struct wim_rig *rig;
	if (wim_scenario_plan(s, &plan) || wim_rig_create(s, &plan, &rig, &d)) {
		fprintf(stderr, "joint_model_fit: %s\n", d.msg);
		return 1;
	}
	c->n_lanes = s->n_lanes < MAX_LANES ? s->n_lanes : MAX_LANES;
	for (int i = 0; i < c->n_lanes; i++) {
		const struct wim_joint_geometry *g = &s->lanes[i].joint.geom;
		double gap = g->gap_nominal_m, l_bar = 2 * wim_joint_bearing_x_m(g, gap, WIM_END_REAR);
		double pitch = g->lamella_width_m + gap;
		c->d[i].lane = s->lanes[i].lane;
		c->d[i].pitch_m = pitch;
		c->d[i].lam_w_m = g->lamella_width_m;
		c->d[i].total_w_m = wim_joint_total_width_m(g, gap);
		c->d[i].y_mid_m = 0.5 * g->segment_length_m;
		for (int b = 0; b < g->n_bars && b < WIM_MAX_BARS; b++)
			c->d[i].bar_y_m[b] = g->bar_y_m[b] - 0.5 * g->segment_length_m;
		c->d[i].l_bar_m = l_bar;
		for (int j = 0; j < g->n_lamellae && j < WIM_MAX_LAMELLAE; j++)
			c->d[i].lever[j] =
				0.5 + g->direction * (j - 0.5 * (g->n_lamellae - 1)) * pitch / l_bar;
	}
	struct wim_rig_sink sink = { .ctx = c, .loads = on_loads };
	int e = wim_rig_run(rig, 0, &sink);
	wim_rig_free(rig);
	wim_plan_free(&plan);
	if (e) {
		fprintf(stderr, "joint_model_fit: the rig failed on %s\n", path);
		return 1;
	}
	printf("%s, %.0f s at %u Hz%s\n", path, duration_s, (unsigned)s->sample_rate_hz,
	       n_hits > 0 ? " (hammer hits)" : "");
	return 0;
}

static void free_collect(struct collect *c)
{
	for (int i = 0; i < c->n_lanes; i++) {
		for (int k = 0; k < 2; k++) {
			free(c->d[i].y[k]);
			free(c->d[i].q[k]);
		}
		for (int k = 0; k < WIM_MAX_LAMELLAE; k++)
			free(c->d[i].u[k]);
		for (int k = 0; k < 2 * WIM_MAX_LAMELLAE; k++)
			free(c->d[i].w[k]);
		for (int k = 0; k < 12; k++)
			free(c->d[i].p[k]);
		for (int k = 0; k < WIM_MAX_LAMELLAE * 5; k++)
			free(c->d[i].e[k]);
		for (int k = 0; k < WIM_JOINT_MAX_BEARINGS; k++)
			free(c->d[i].yb[k]);
	}
	free(c);
}

/* --esprit ORDER: the joint's poles from the hits' free decays (what a site can identify):
 * multi-channel ESPRIT on the six bearings from the end of each hit's impulse over HIT_DECAY
 * samples, the poles of all hits clustered (wim_mode_cluster, 0.4 %); the clusters found in a
 * third of the hits or more, printed and returned ascending in frequency. */
static int hits_poles(const struct lane_data *d, double rate_hz, struct wim_mode *ret, int max)
{
	static size_t h0[MAX_AXLES];
	int nh = hit_starts(d, h0, MAX_AXLES), no = d->n_bear, n_est = 0, n_dec = 0;
	int skip = (int)ceil(hits_ms * 1e-3 * rate_hz) + 1;
	struct wim_mode_estimate *est = malloc(sizeof(*est) * (size_t)nh * ESPRIT_MAX);
	double *y = malloc(sizeof(double) * (size_t)no * HIT_DECAY);
	struct wim_pole poles[ESPRIT_MAX];
	for (int h = 0; h < nh; h++) {
		if (h0[h] + (size_t)(skip + HIT_DECAY) > d->n)
			continue;
		for (int o = 0; o < no; o++)
			memcpy(y + (size_t)o * HIT_DECAY, d->yb[o] + h0[h] + skip,
			       sizeof(double) * HIT_DECAY);
		int np = 0;
		if (wim_esprit(y, no, HIT_DECAY, 1 / rate_hz, esprit_order, 0, poles, ESPRIT_MAX, &np))
			continue;
		double tot = 0;
		for (int k = 0; k < np; k++)
			for (int o = 0; o < no; o++)
				tot += poles[k].energy[o];
		for (int k = 0; k < np; k++) {
			if (poles[k].f_hz < 40 || poles[k].f_hz > 0.45 * rate_hz || !(poles[k].zeta > 0) ||
			    poles[k].zeta > 0.2)
				continue;
			double en = 0;
			for (int o = 0; o < no; o++)
				en += poles[k].energy[o];
			est[n_est++] = (struct wim_mode_estimate){ .f_hz = poles[k].f_hz,
								   .zeta = poles[k].zeta,
								   .strength = en / tot,
								   .decay = n_dec };
		}
		n_dec++;
	}
	struct wim_mode_cluster cl[MAX_MODES * 2];
	int ncl = 0;
	wim_mode_cluster(est, n_est, n_dec, 0.004, (n_dec + 2) / 3, cl, MAX_MODES * 2, &ncl);
	int n = 0;
	for (int k = 0; k < ncl && n < max; k++) {
		memset(&ret[n], 0, sizeof(ret[n]));
		ret[n].f_hz = cl[k].f_hz;
		ret[n++].zeta = cl[k].zeta;
	}
	for (int a = 0; a < n; a++) /* ascending in frequency */
		for (int b = a + 1; b < n; b++)
			if (ret[b].f_hz < ret[a].f_hz) {
				struct wim_mode t = ret[a];
				ret[a] = ret[b];
				ret[b] = t;
			}
	printf("lane %d: ESPRIT (order %d) on %d hits' decays, %d poles in a third of them or more:", d->lane,
	       esprit_order, n_dec, n);
	for (int k = 0; k < n; k++)
		printf(" %.2f:%.4f", ret[k].f_hz, ret[k].zeta);
	printf("\n");
	free(est);
	free(y);
	return n;
}

/* --esprit-joint ORDER: one signal subspace over all the hits' decays and bearings at once
 * (wim_esprit_acc: the sum of their Hankel matrices' Gram matrices, je_rows rows). A hit on one
 * lamella excites some of the modes only, so per-hit estimates clustered over the hits
 * (hits_poles) lose the modes that only a third of the hits or fewer excite; here every hit adds
 * to the one subspace. */
static int hits_poles_joint(const struct lane_data *d, double rate_hz, struct wim_mode *ret, int max)
{
	static size_t h0[MAX_AXLES];
	int nh = hit_starts(d, h0, MAX_AXLES), no = d->n_bear, n = 0, np = 0;
	int skip = (int)ceil(hits_ms * 1e-3 * rate_hz) + 1;
	struct wim_esprit_acc *acc = NULL;
	struct wim_pole poles[2 * MAX_MODES];
	double ratio = 0;
	if (wim_esprit_acc_create(je_rows, &acc))
		return 0;
	for (int h = 0; h < nh; h++)
		if (h0[h] + (size_t)(skip + HIT_DECAY) <= d->n)
			for (int o = 0; o < no; o++)
				wim_esprit_acc_add(acc, d->yb[o] + h0[h] + skip, HIT_DECAY);
	if (wim_esprit_acc_poles(acc, 1 / rate_hz, esprit_joint_order, poles, 2 * MAX_MODES, &np, &ratio))
		np = 0;
	for (int k = 0; k < np && n < max; k++) {
		if (poles[k].f_hz < 40 || poles[k].f_hz > 0.45 * rate_hz || !(poles[k].zeta > 0) ||
		    poles[k].zeta > 0.2)
			continue;
		memset(&ret[n], 0, sizeof(ret[n]));
		ret[n].f_hz = poles[k].f_hz;
		ret[n++].zeta = poles[k].zeta;
	}
	printf("lane %d: ESPRIT on one subspace of %d hits' decays (order %d, %d rows; singular value %d "
	       "over %d: %.2e), %d poles:",
	       d->lane, wim_esprit_acc_decays(acc) / no, esprit_joint_order, je_rows, esprit_joint_order + 1,
	       esprit_joint_order, ratio, n);
	for (int k = 0; k < n; k++)
		printf(" %.2f:%.4f", ret[k].f_hz, ret[k].zeta);
	printf("\n");
	wim_esprit_acc_free(acc);
	return n;
}

int main(int argc, char **argv)
{
	if (argc < 2) {
		fprintf(stderr,
			"usage: joint_model_fit SCENARIO [DURATION_S] [--modes F:ZETA,...] "
			"[--train-all] [--runs P/M] [--invert LAMBDA NOISE_N] [--inv-places 0-5]\n"
			"       [--kind K] [--passage-fit NOISE_N KNOTS] [--ringing-modes]\n"
			"       [--train-hits HITS N MS] [--esprit ORDER] [--esprit-joint ORDER[:ROWS]]\n"
			"       [--found-only] [--wiener LAMBDA NOISE_N] [--wiener-len N] [--lane N]\n"
			"       [--response FILE] [--bars-place] [--wiener-fmax HZ]\n");
		return 2;
	}
	double duration_s = 400;
	struct wim_mode given[MAX_MODES];
	int n_given = 0;
	for (int i = 2; i < argc; i++) {
		if (!strcmp(argv[i], "--train-all")) {
			train_all = true;
		} else if (!strcmp(argv[i], "--kind") && i + 1 < argc) {
			only_kind = atoi(argv[++i]);
		} else if (!strcmp(argv[i], "--invert") && i + 2 < argc) {
			invert = true;
			inv_lambda = atof(argv[++i]);
			inv_noise_n = atof(argv[++i]);
		} else if (!strcmp(argv[i], "--passage-fit") && i + 2 < argc) {
			passage_fit_on = true;
			pf_noise_n = atof(argv[++i]);
			pf_knots = atoi(argv[++i]);
			if (pf_knots < 1) {
				fprintf(stderr,
					"joint_model_fit: --passage-fit NOISE_N KNOTS with KNOTS >= 1\n");
				return 2;
			}
		} else if (!strcmp(argv[i], "--inv-places") && i + 1 < argc) {
			inv_places = atoi(argv[++i]);
		} else if (!strcmp(argv[i], "--train-hits") && i + 3 < argc) {
			hits_path = argv[++i];
			hits_n = atoi(argv[++i]);
			hits_ms = atof(argv[++i]);
		} else if (!strcmp(argv[i], "--wiener") && i + 2 < argc) {
			wiener_on = true;
			inv_lambda = atof(argv[++i]);
			inv_noise_n = atof(argv[++i]);
		} else if (!strcmp(argv[i], "--esprit") && i + 1 < argc) {
			esprit_order = atoi(argv[++i]);
			if (esprit_order > ESPRIT_MAX) {
				fprintf(stderr, "joint_model_fit: --esprit ORDER up to %d\n", ESPRIT_MAX);
				return 2;
			}
		} else if (!strcmp(argv[i], "--ringing-modes")) {
			ringing_modes_on = true;
		} else if (!strcmp(argv[i], "--wiener-fmax") && i + 1 < argc) {
			wiener_fmax_hz = atof(argv[++i]);
		} else if (!strcmp(argv[i], "--wiener-len") && i + 1 < argc) {
			WF = atoi(argv[++i]);
			if (WF < 256 || WF > 65536 || (WF & (WF - 1))) {
				fprintf(stderr,
					"joint_model_fit: --wiener-len N a power of two from 256 to 65536\n");
				return 2;
			}
		} else if (!strcmp(argv[i], "--esprit-joint") && i + 1 < argc) {
			sscanf(argv[++i], "%d:%d", &esprit_joint_order, &je_rows);
			if (esprit_joint_order < 2 || esprit_joint_order > 2 * MAX_MODES ||
			    je_rows > HIT_DECAY / 2 || esprit_joint_order >= je_rows - 1) {
				fprintf(stderr,
					"joint_model_fit: --esprit-joint ORDER[:ROWS], ORDER from 2 to %d, "
					"ROWS above it and up to %d\n",
					2 * MAX_MODES, HIT_DECAY / 2);
				return 2;
			}
		} else if (!strcmp(argv[i], "--bars-place")) {
			bars_place = true;
		} else if (!strcmp(argv[i], "--response") && i + 1 < argc) {
			response_path = argv[++i];
		} else if (!strcmp(argv[i], "--lane") && i + 1 < argc) {
			only_lane = atoi(argv[++i]);
		} else if (!strcmp(argv[i], "--found-only")) {
			found_only = true;
		} else if (!strcmp(argv[i], "--runs") && i + 1 < argc) {
			if (sscanf(argv[++i], "%d/%d", &runs_p, &runs_m) != 2 || runs_m < 1 || runs_p < 0 ||
			    runs_p >= runs_m) {
				fprintf(stderr, "joint_model_fit: --runs P/M with 0 <= P < M\n");
				return 2;
			}
		} else if (!strcmp(argv[i], "--modes") && i + 1 < argc) {
			for (char *t = strtok(argv[++i], ","); t && n_given < MAX_MODES;
			     t = strtok(NULL, ",")) {
				memset(&given[n_given], 0, sizeof(given[0]));
				if (sscanf(t, "%lf:%lf", &given[n_given].f_hz, &given[n_given].zeta) == 2)
					n_given++;
			}
		} else {
			duration_s = atof(argv[i]);
		}
	}
	struct wim_scenario *s = calloc(1, sizeof(*s)), *sh = calloc(1, sizeof(*sh));
	struct collect *c = calloc(1, sizeof(*c)), *ch = calloc(1, sizeof(*ch));
	struct wim_diag d = { 0 };
	if (run_scenario(argv[1], duration_s, 0, 0, s, c))
		return 1;
	if (hits_path) {
		if (run_scenario(hits_path, 0, hits_n, hits_ms, sh, ch))
			return 1;
		struct wim_rng rng;
		wim_rng_seed(&rng, 11);
		for (int i = 0; i < ch->n_lanes; i++)
			if (compact_hits(&ch->d[i]))
				return 1;
		for (int i = 0; i < ch->n_lanes; i++)
			for (int b = 0; b < ch->d[i].n_bear; b++)
				for (size_t k = 0; k < ch->d[i].n; k++)
					ch->d[i].yb[b][k] += hits_noise_n * wim_rng_normal(&rng);
	}
	printf("%s, %.0f s at %u Hz\n", argv[1], duration_s, (unsigned)s->sample_rate_hz);
	for (int i = 0; i < c->n_lanes && response_path; i++) {
		if (only_lane && c->d[i].lane != only_lane)
			continue;
		struct wim_response r;
		struct wim_response_info info;
		struct wim_diag rd = { 0 };
		int re = wim_response_read_file(response_path, c->d[i].lane, &r, &info, &rd);
		if (re) {
			char buf[700];
			fprintf(stderr, "joint_model_fit: %s\n",
				re == -ENOENT ? "no such lane in the response file"
					      : wim_diag_format(&rd, buf, sizeof(buf)));
			return 1;
		}
		static size_t a0[MAX_AXLES], a1[MAX_AXLES];
		int na = find_axles(&c->d[i], a0, a1);
		printf("lane %d, the response of %s (%d modes):\n", c->d[i].lane, response_path, r.n_modes);
		wiener4(&c->d[i], &r, a0, a1, na, slow_samples(s->sample_rate_hz));
		wim_response_free(&r);
	}
	for (int i = 0; i < c->n_lanes && !response_path; i++) {
		if (only_lane && c->d[i].lane != only_lane)
			continue;
		struct wim_joint *j;
		struct wim_mode md[MAX_MODES];
		int nm = 0;
		if (wim_joint_create(&s->lanes[i].joint, s->sample_rate_hz, &j, &d) ||
		    wim_joint_modes(j, md, MAX_MODES, &nm)) {
			fprintf(stderr, "joint_model_fit: %s\n", d.msg);
			return 1;
		}
		wim_joint_free(j);
		const struct lane_data *train = NULL;
		struct wim_mode found[MAX_MODES];
		int n_found = 0;
		if (hits_path) {
			for (int k = 0; k < ch->n_lanes; k++)
				if (ch->d[k].lane == c->d[i].lane)
					train = &ch->d[k];
			if (!train) {
				fprintf(stderr, "joint_model_fit: no lane %d in %s\n", c->d[i].lane,
					hits_path);
				return 1;
			}
			if (esprit_order)
				n_found = hits_poles(train, s->sample_rate_hz, found, MAX_MODES);
			else if (esprit_joint_order)
				n_found = hits_poles_joint(train, s->sample_rate_hz, found, MAX_MODES);
		}
		for (int kind = 0; kind < 6; kind++) {
			if (only_kind >= 0 && kind != only_kind)
				continue;
			if (train && kind < 4)
				continue;
			if (!(found_only && n_found))
				fit(&c->d[i], train, kind, md, nm, s->sample_rate_hz, "the joint model's");
			if (n_given)
				fit(&c->d[i], train, kind, given, n_given, s->sample_rate_hz, "the given");
			if (n_found)
				fit(&c->d[i], train, kind, found, n_found, s->sample_rate_hz,
				    "the hits' identified");
		}
	}
	free(s);
	free(sh);
	free_collect(c);
	free_collect(ch);
	return 0;
}
