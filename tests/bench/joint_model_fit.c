/* joint_model_fit.c: how well a linear model of the joint, driven by the loads the tyres apply
 * to the lamellae, explains the front and rear bearing sums (docs/correction.md, "tried and not
 * kept"). Taking the ringing out of the two sums sample by sample (for the load centroid at
 * 90-130 km/h) needs such a model; this measures the best one of a given form. The rig runs the
 * scenario in memory and hands over, per lane and sample, the applied lamella loads and the
 * bearing forces without sensor noise (wim_rig_sink.loads). Models: each sum as a static gain
 * plus one second-order section per mode (poles fixed: the joint model's own modes, or the
 * --modes given, e.g. a site's identified ones), numerators by least squares, driven either by
 * the lever-rule front and rear sums of the applied loads (2 inputs), by the three lamella
 * loads (3 inputs) or by each wheel's loads on them (6). Fitted on the axles slower than 90 km/h (their
 * crossing and 80 ms after;
 * --train-all: on every axle), it prints the residual over the signal (rms) on the axles below
 * and above 90 km/h.
 *
 * usage: joint_model_fit SCENARIO [DURATION_S] [--modes F:ZETA,F:ZETA,...] [--train-all]
 *        [--runs P/M] */
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wim/common.h"
#include "wim/sim/joint.h"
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

struct lane_data {
	int lane;
	size_t n, cap;
	double *y[2]; /* front, rear bearing sums, N */
	double *u[WIM_MAX_LAMELLAE]; /* applied lamella loads, N */
	double *w[2 * WIM_MAX_LAMELLAE]; /* the same of the left wheels, then of the right ones */
	double *q[2]; /* their lever-rule front and rear sums */
	double lever[WIM_MAX_LAMELLAE]; /* the rear bearings' share of lamella j's load */
	int n_lam;
};

struct collect {
	int n_lanes;
	struct lane_data d[MAX_LANES];
};

static int on_loads(void *ctx, int lane, uint64_t k, const double *lam, int n_lam, const double *b, int n_b)
{
	struct collect *c = ctx;
	struct lane_data *d = NULL;
	for (int i = 0; i < c->n_lanes; i++)
		if (c->d[i].lane == lane)
			d = &c->d[i];
	if (!d || n_lam > WIM_MAX_LAMELLAE)
		return 0;
	if (d->n == d->cap) {
		size_t cap = d->cap ? 2 * d->cap : 1 << 20;
		for (int i = 0; i < 2; i++)
			if (!(d->y[i] = realloc(d->y[i], cap * sizeof(double))) ||
			    !(d->q[i] = realloc(d->q[i], cap * sizeof(double))))
				return -1;
		for (int j = 0; j < n_lam; j++)
			if (!(d->u[j] = realloc(d->u[j], cap * sizeof(double))) ||
			    !(d->w[j] = realloc(d->w[j], cap * sizeof(double))) ||
			    !(d->w[n_lam + j] = realloc(d->w[n_lam + j], cap * sizeof(double))))
				return -1;
		d->cap = cap;
	}
	(void)k;
	d->n_lam = n_lam;
	d->y[0][d->n] = d->y[1][d->n] = d->q[0][d->n] = d->q[1][d->n] = 0;
	for (int i = 0; i < n_b; i++)
		d->y[i & 1][d->n] += b[i];
	for (int j = 0; j < n_lam; j++) {
		double both = lam[j] + lam[n_lam + j];
		d->w[j][d->n] = lam[j];
		d->w[n_lam + j][d->n] = lam[n_lam + j];
		d->u[j][d->n] = both;
		d->q[0][d->n] += (1 - d->lever[j]) * both;
		d->q[1][d->n] += d->lever[j] * both;
	}
	d->n++;
	return 0;
}

/* The least-squares model of a lane's two sums from its inputs (kind 0: the two lever sums, 1:
 * the lamella loads, 2: the lamella loads of each wheel); prints the residual ratios. */
static void fit(const struct lane_data *d, int kind, const struct wim_mode *md, int nm, double rate_hz,
		const char *poles)
{
	int ni = kind == 0 ? 2 : kind == 1 ? d->n_lam : 2 * d->n_lam, per = 1 + 2 * nm, np = ni * per;
	size_t n = d->n;
	double **x = calloc((size_t)np, sizeof(double *));
	for (int p = 0; p < np; p++)
		x[p] = calloc(n, sizeof(double));
	for (int in = 0; in < ni; in++) {
		const double *u = kind == 0 ? d->q[in] : kind == 1 ? d->u[in] : d->w[in];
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
			   : "each wheel's lamella loads",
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
				"[--train-all] [--runs P/M]\n");
		return 2;
	}
	double duration_s = 400;
	struct wim_mode given[MAX_MODES];
	int n_given = 0;
	for (int i = 2; i < argc; i++) {
		if (!strcmp(argv[i], "--train-all")) {
			train_all = true;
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
		for (int kind = 0; kind < 3; kind++) {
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
	}
	free(c);
	return 0;
}
