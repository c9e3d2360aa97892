/* joint_model_fit.c: how well a linear model of the joint, driven by the loads the tyres apply
 * to the lamellae, explains the front and rear bearing sums (docs/correction.md, "tried and not
 * kept"). Taking the ringing out of the two sums sample by sample (for the load centroid at
 * 90-130 km/h) needs such a model; this measures the best one of a given form. The rig runs the
 * scenario in memory and hands over, per lane and sample, the applied lamella loads and the
 * bearing forces without sensor noise (wim_rig_sink.loads). Models: each sum as a static gain
 * plus one second-order section per mode (poles fixed: the joint model's own modes, or the
 * --modes given, e.g. a site's identified ones), numerators by least squares, driven either by
 * the lever-rule front and rear sums of the applied loads (2 inputs), by the three lamella
 * loads (3 inputs), by each wheel's loads on them (6), or by each side's lever sums times 1, y
 * and y² of its place across the segment (12: numerators quadratic in the wheels' places). Fitted on the
 * axles slower than 90 km/h (their crossing and 80 ms after;
 * --train-all: on every axle), it prints the residual over the signal (rms) on the axles below
 * and above 90 km/h.
 *
 * With --invert the lever-sum models (kinds 0 and 3) are also inverted over each fast axle's
 * window and the load centroid's speed taken from the result (invert_model).
 *
 * usage: joint_model_fit SCENARIO [DURATION_S] [--modes F:ZETA,F:ZETA,...] [--train-all]
 *        [--runs P/M] [--invert LAMBDA NOISE_N] [--kind K] */
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wim/common.h"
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
static int only_kind = -1; /* --kind K: that model's inputs only (fit()'s kinds 0-3) */
static double inv_lambda = 1, inv_noise_n = 35;

struct lane_data {
	int lane;
	size_t n, cap;
	double *y[2]; /* front, rear bearing sums, N */
	double *u[WIM_MAX_LAMELLAE]; /* applied lamella loads, N */
	double *w[2 * WIM_MAX_LAMELLAE]; /* the same of the left wheels, then of the right ones */
	double *q[2]; /* their lever-rule front and rear sums */
	/* each side's lever sums times 1, y and y² of its place y across the segment (from its
	 * middle, m): the inputs of a model whose numerators are quadratic in the wheels' places */
	double *p[2 * 2 * 3];
	double lever[WIM_MAX_LAMELLAE]; /* the rear bearings' share of lamella j's load */
	double pitch_m, l_bar_m, y_mid_m;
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

/* --invert: a fitted model (coefficients B, column o for output o; regressor layout as in fit())
 * inverted over each fast axle's window for the front and rear lever sums. Kind 0 has them as
 * its inputs; kind 3 has each side's, times 1, y and y² of the side's place: its response to
 * the sums is taken with those places at the axle's middle and the load shared equally by the
 * loaded sides (the planar vehicles' wheels carry equal loads; the others' nearly). */
static void invert_model(const struct lane_data *d, int kind, const double *B, const struct wim_mode *md,
			 int nm, double rate_hz, const size_t *a0, const size_t *a1, int na, double slow_len)
{
	int per = 1 + 2 * nm, ni = kind == 0 ? 2 : 12, n_ok = 0, n_in = 0, n_fast = 0;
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
		double *hin = calloc((size_t)(2 * ni * r), sizeof(double)),
		       *h = calloc((size_t)(4 * r), sizeof(double));
		double *w = calloc((size_t)r, sizeof(double));
		double *M = calloc((size_t)ne * (size_t)nu, sizeof(double)),
		       *rhs = calloc((size_t)ne, sizeof(double));
		for (int k = 0; k < nm; k++) {
			double wn = 2 * M_PI * md[k].f_hz, sg = md[k].zeta * wn,
			       wd = wn * sqrt(1 - md[k].zeta * md[k].zeta);
			double rr = exp(-sg / rate_hz), a1k = -2 * rr * cos(wd / rate_hz), a2k = rr * rr;
			for (int i = 0; i < r; i++)
				w[i] = 1e-3 * (i == 0) - a1k * (i > 0 ? w[i - 1] : 0) -
				       a2k * (i > 1 ? w[i - 2] : 0);
			for (int o = 0; o < 2; o++)
				for (int in = 0; in < ni; in++)
					for (int i = 0; i < r; i++)
						hin[(ni * o + in) * r + i] +=
							B[2 * (in * per + 1 + 2 * k) + o] * w[i] +
							(i > 0 ? B[2 * (in * per + 2 + 2 * k) + o] * w[i - 1]
							       : 0);
		}
		for (int o = 0; o < 2; o++)
			for (int in = 0; in < ni; in++)
				hin[(ni * o + in) * r] += B[2 * (in * per) + o];
		size_t mid = a0[a] + (a1[a] - a0[a]) / 2;
		for (int o = 0; o < 2; o++)
			for (int lev = 0; lev < 2; lev++) {
				if (kind == 0) {
					memcpy(h + (2 * o + lev) * r, hin + (ni * o + lev) * r,
					       sizeof(double) * (size_t)r);
					continue;
				}
				/* the sides that carry load at the axle's middle, their places */
				double ys[2], n_sides = 0;
				bool on[2];
				for (int side = 0; side < 2; side++) {
					double q0 = d->p[side * 6][mid] + d->p[side * 6 + 3][mid];
					on[side] = q0 > 1;
					ys[side] = on[side] ? (d->p[side * 6 + 1][mid] +
							       d->p[side * 6 + 4][mid]) /
								      q0
							    : 0;
					n_sides += on[side];
				}
				for (int side = 0; side < 2; side++) {
					if (!on[side])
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
		double wl = sqrt(inv_lambda);
		for (int in = 0; in < 2; in++)
			for (int j = 1; j + 1 < m; j++) {
				size_t row = (size_t)(2 * r + in * (m - 2) + j - 1) * (size_t)nu +
					     (size_t)(in * m);
				M[row + (size_t)j - 1] = wl;
				M[row + (size_t)j] = -2 * wl;
				M[row + (size_t)j + 1] = wl;
			}
		LAPACKE_dgels(LAPACK_ROW_MAJOR, 'N', ne, nu, 1, M, nu, rhs, 1);
		double t_exact[2], t_inv[2];
		if (passages(d->q[0] + s0, d->q[1] + s0, m, d->pitch_m, d->l_bar_m, 1.0, t_exact) &&
		    passages(rhs, rhs + m, m, d->pitch_m, d->l_bar_m, 0.15 * (d->q[0][mid] + d->q[1][mid]),
			     t_inv)) {
			double e = (t_exact[1] - t_exact[0]) / (t_inv[1] - t_inv[0]) - 1;
			n_ok++;
			n_in += fabs(e) < 0.01;
			se2 += e * e;
		}
		free(hin);
		free(h);
		free(w);
		free(M);
		free(rhs);
	}
	printf("  inverted (lambda %g, noise %g N per sum): %d of %d axles above 90 km/h with both passages, "
	       "%d within 1 %% of the exact centroid's speed, rms %.2f %%\n",
	       inv_lambda, inv_noise_n, n_ok, n_fast, n_in, n_ok ? 100 * sqrt(se2 / n_ok) : 0.0);
}

/* The least-squares model of a lane's two sums from its inputs (kind 0: the two lever sums, 1:
 * the lamella loads, 2: the lamella loads of each wheel, 3: each side's lever sums times 1, y
 * and y² of its place); prints the residual ratios. */
static void fit(const struct lane_data *d, int kind, const struct wim_mode *md, int nm, double rate_hz,
		const char *poles)
{
	int ni = kind == 0   ? 2
		 : kind == 1 ? d->n_lam
		 : kind == 2 ? 2 * d->n_lam
			     : 12,
	    per = 1 + 2 * nm, np = ni * per;
	size_t n = d->n;
	double **x = calloc((size_t)np, sizeof(double *));
	for (int p = 0; p < np; p++)
		x[p] = calloc(n, sizeof(double));
	for (int in = 0; in < ni; in++) {
		const double *u = kind == 0   ? d->q[in]
				  : kind == 1 ? d->u[in]
				  : kind == 2 ? d->w[in]
					      : d->p[in];
		memcpy(x[in * per], u, n * sizeof(double));
		for (int k = 0; k < nm; k++) {
			double w = 2 * M_PI * md[k].f_hz, s = md[k].zeta * w,
			       wd = w * sqrt(1 - md[k].zeta * md[k].zeta);
			double r = exp(-s / rate_hz), a1 = -2 * r * cos(wd / rate_hz), a2 = r * r;
			double *x0 = x[in * per + 1 + 2 * k], *x1 = x[in * per + 2 + 2 * k];
			for (size_t i = 0; i < n; i++) {
				x0[i] = 1e-3 * u[i] - a1 * (i > 0 ? x0[i - 1] : 0) -
					a2 * (i > 1 ? x0[i - 2] : 0);
				x1[i] = i > 0 ? x0[i - 1] : 0;
			}
		}
	}
	/* axles: runs of the applied load above 1 N; slow ones for the fit */
	static size_t a0[MAX_AXLES], a1[MAX_AXLES];
	int na = 0, n_runs = 0;
	for (size_t i = 1; i < n && na < MAX_AXLES; i++) {
		bool on = d->q[0][i] + d->q[1][i] > 1, was = d->q[0][i - 1] + d->q[1][i - 1] > 1;
		if (on && !was)
			a0[na] = i;
		if (!on && was && n_runs++ % runs_m == runs_p)
			a1[na++] = i;
	}
	/* crossing (total width + patch) at 90 km/h */
	double slow_len = 0.84 / (90 / 3.6) * rate_hz;
	size_t rows = 0;
	for (int a = 0; a < na; a++)
		if ((train_all || (double)(a1[a] - a0[a]) >= slow_len) && a0[a] > BEFORE && a1[a] + AFTER < n)
			rows += a1[a] + AFTER - (a0[a] - BEFORE);
	if (rows < (size_t)np) {
		printf("lane %d: too few slow axles\n", d->lane);
		goto out;
	}
	double *A = malloc(rows * (size_t)np * sizeof(double)), *B = malloc(rows * 2 * sizeof(double));
	double *sv = malloc((size_t)np * sizeof(double));
	size_t r = 0;
	for (int a = 0; a < na; a++)
		if ((train_all || (double)(a1[a] - a0[a]) >= slow_len) && a0[a] > BEFORE && a1[a] + AFTER < n)
			for (size_t i = a0[a] - BEFORE; i < a1[a] + AFTER; i++, r++) {
				for (int p = 0; p < np; p++)
					A[r * (size_t)np + (size_t)p] = x[p][i];
				B[2 * r] = d->y[0][i];
				B[2 * r + 1] = d->y[1][i];
			}
	lapack_int rank = 0;
	LAPACKE_dgelsd(LAPACK_ROW_MAJOR, (lapack_int)rows, np, 2, A, np, B, 2, sv, 1e-10, &rank);
	printf("lane %d, %s, %s poles (%d), fitted on %s: %zu rows, %d parameters, rank %d\n", d->lane,
	       kind == 0   ? "the lever sums"
	       : kind == 1 ? "the lamella loads"
	       : kind == 2 ? "each wheel's lamella loads"
			   : "each side's lever sums over its place (quadratic)",
	       poles, nm, train_all ? "every axle" : "the axles below 90 km/h", rows, np, (int)rank);
	for (int o = 0; o < 2; o++) {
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
					m += B[2 * (size_t)p + (size_t)o] * x[p][i];
				rs[fast] += (d->y[o][i] - m) * (d->y[o][i] - m);
				ps[fast] += d->y[o][i] * d->y[o][i];
			}
		}
		printf("  %s sum: residual / signal (rms) %.3f %% on %d axles below 90 km/h, %.3f %% on %d "
		       "above\n",
		       o ? "rear " : "front", 100 * sqrt(rs[0] / ps[0]), cnt[0], 100 * sqrt(rs[1] / ps[1]),
		       cnt[1]);
	}
	if (invert && (kind == 0 || kind == 3))
		invert_model(d, kind, B, md, nm, rate_hz, a0, a1, na, slow_len);
	free(A);
	free(B);
	free(sv);
out:
	for (int p = 0; p < np; p++)
		free(x[p]);
	free(x);
}

int main(int argc, char **argv)
{
	if (argc < 2) {
		fprintf(stderr, "usage: joint_model_fit SCENARIO [DURATION_S] [--modes F:ZETA,...] "
				"[--train-all] [--runs P/M] [--invert LAMBDA NOISE_N] [--kind K]\n");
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
	struct wim_scenario *s = calloc(1, sizeof(*s));
	struct wim_diag d = { 0 };
	if (wim_scenario_load(argv[1], s, &d)) {
		fprintf(stderr, "joint_model_fit: %s\n", d.msg);
		return 1;
	}
	s->duration_s = duration_s;
	struct wim_plan plan;
	struct wim_rig *rig;
	if (wim_scenario_plan(s, &plan) || wim_rig_create(s, &plan, &rig, &d)) {
		fprintf(stderr, "joint_model_fit: %s\n", d.msg);
		return 1;
	}
	struct collect *c = calloc(1, sizeof(*c));
	c->n_lanes = s->n_lanes < MAX_LANES ? s->n_lanes : MAX_LANES;
	for (int i = 0; i < c->n_lanes; i++) {
		const struct wim_joint_geometry *g = &s->lanes[i].joint.geom;
		double gap = g->gap_nominal_m, l_bar = 2 * wim_joint_bearing_x_m(g, gap, WIM_END_REAR);
		double pitch = g->lamella_width_m + gap;
		c->d[i].lane = s->lanes[i].lane;
		c->d[i].pitch_m = pitch;
		c->d[i].y_mid_m = 0.5 * g->segment_length_m;
		c->d[i].l_bar_m = l_bar;
		for (int j = 0; j < g->n_lamellae && j < WIM_MAX_LAMELLAE; j++)
			c->d[i].lever[j] =
				0.5 + g->direction * (j - 0.5 * (g->n_lamellae - 1)) * pitch / l_bar;
	}
	struct wim_rig_sink sink = { .ctx = c, .loads = on_loads };
	if (wim_rig_run(rig, 0, &sink)) {
		fprintf(stderr, "joint_model_fit: the rig failed\n");
		return 1;
	}
	printf("%s, %.0f s at %u Hz\n", argv[1], duration_s, (unsigned)s->sample_rate_hz);
	for (int i = 0; i < c->n_lanes; i++) {
		struct wim_joint *j;
		struct wim_mode md[MAX_MODES];
		int nm = 0;
		if (wim_joint_create(&s->lanes[i].joint, s->sample_rate_hz, &j, &d) ||
		    wim_joint_modes(j, md, MAX_MODES, &nm)) {
			fprintf(stderr, "joint_model_fit: %s\n", d.msg);
			return 1;
		}
		wim_joint_free(j);
		for (int kind = 0; kind < 4; kind++) {
			if (only_kind >= 0 && kind != only_kind)
				continue;
			fit(&c->d[i], kind, md, nm, s->sample_rate_hz, "the joint model's");
			if (n_given)
				fit(&c->d[i], kind, given, n_given, s->sample_rate_hz, "the given");
		}
	}
	wim_rig_free(rig);
	wim_plan_free(&plan);
	free(s);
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
	}
	free(c);
	return 0;
}
