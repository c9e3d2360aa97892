/* accuracy.c: the accuracy evaluation against ground truth: Student's t and the COST 323
 * acceptance formulas of wim-standards.md, the matching of records to passages (with split,
 * merged and ghost vehicles), and the error statistics per speed band with the dynamic-load
 * floor of the spectral method beside the static-load figures. */
#include "wim/accuracy.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wim/classify.h"

/* ---------------------------------------------------------------- distributions */

double wim_normal_cdf(double x)
{
	return 0.5 * erfc(-x / M_SQRT2);
}

static double log_gamma(double x)
{
	int sign; /* lgamma() would write the global signgam */
	return lgamma_r(x, &sign);
}

/* Continued fraction of I_x(a, b) by the modified Lentz method; converges fast for
 * x < (a + 1) / (a + b + 2), which the caller ensures through the symmetry I_x(a,b) = 1 - I_1-x(b,a). */
static int beta_cf(double a, double b, double x, double *ret)
{
	const double tiny = 1e-300, eps = 1e-15;
	double c = 1, d = 1 - (a + b) * x / (a + 1);
	if (fabs(d) < tiny)
		d = tiny;
	d = 1 / d;
	double h = d;
	for (int m = 1; m <= 1000; m++) {
		double m2 = 2.0 * m;
		double aa = m * (b - m) * x / ((a + m2 - 1) * (a + m2));
		d = 1 + aa * d;
		d = fabs(d) < tiny ? 1 / tiny : 1 / d;
		c = 1 + aa / c;
		if (fabs(c) < tiny)
			c = tiny;
		h *= d * c;
		aa = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1));
		d = 1 + aa * d;
		d = fabs(d) < tiny ? 1 / tiny : 1 / d;
		c = 1 + aa / c;
		if (fabs(c) < tiny)
			c = tiny;
		double del = d * c;
		h *= del;
		if (fabs(del - 1) < eps) {
			*ret = h;
			return 0;
		}
	}
	return -ERANGE;
}

int wim_beta_inc_reg(double a, double b, double x, double *ret)
{
	if (!(a > 0) || !(b > 0) || !(x >= 0) || !(x <= 1))
		return -EDOM;
	if (x == 0 || x == 1) {
		*ret = x;
		return 0;
	}
	double front = exp(log_gamma(a + b) - log_gamma(a) - log_gamma(b) + a * log(x) + b * log1p(-x));
	double cf;
	int e;
	if (x < (a + 1) / (a + b + 2)) {
		if ((e = beta_cf(a, b, x, &cf)))
			return e;
		*ret = front * cf / a;
	} else {
		if ((e = beta_cf(b, a, 1 - x, &cf)))
			return e;
		*ret = 1 - front * cf / b;
	}
	return 0;
}

/* Upper tail P(T > t), computed without the cancellation of 1 - CDF for large t. */
static double student_t_sf(double t, double nu)
{
	if (isinf(nu) || nu > 1e8)
		return 0.5 * erfc(t / M_SQRT2);
	if (isnan(t))
		return NAN;
	if (isinf(t))
		return t > 0 ? 0 : 1;
	double x = nu / (nu + t * t), ib;
	if (wim_beta_inc_reg(0.5 * nu, 0.5, x, &ib))
		return NAN;
	double tail = 0.5 * ib; /* P(T > |t|) */
	return t > 0 ? tail : 1 - tail;
}

double wim_student_t_cdf(double t, double nu)
{
	if (!(nu > 0))
		return NAN;
	return 1 - student_t_sf(t, nu);
}

/* Root of a monotone f on a bracket [lo, hi] with f(lo) < 0 < f(hi): regula falsi with the
 * Illinois modification (superlinear), bisecting whenever it stalls. */
typedef double (*root_fn)(double x, const void *ctx);

static int solve_bracketed(root_fn f, const void *ctx, double lo, double hi, double tol, double *ret_x)
{
	double flo = f(lo, ctx), fhi = f(hi, ctx);
	if (isnan(flo) || isnan(fhi))
		return -EDOM;
	if (flo > 0 || fhi < 0)
		return -ERANGE;
	int side = 0;
	for (int it = 0; it < 400; it++) {
		double x;
		if (it % 8 == 7 || fhi == flo)
			x = 0.5 * (lo + hi);
		else
			x = (lo * fhi - hi * flo) / (fhi - flo);
		if (!(x > lo && x < hi))
			x = 0.5 * (lo + hi);
		double fx = f(x, ctx);
		if (isnan(fx))
			return -EDOM;
		if (fx == 0 || hi - lo < tol * (1 + fabs(x))) {
			*ret_x = x;
			return 0;
		}
		if (fx < 0) {
			lo = x;
			flo = fx;
			if (side == -1)
				fhi *= 0.5;
			side = -1;
		} else {
			hi = x;
			fhi = fx;
			if (side == 1)
				flo *= 0.5;
			side = 1;
		}
	}
	*ret_x = 0.5 * (lo + hi);
	return 0;
}

struct t_q_ctx {
	double p, nu;
};

static double t_q_fn(double t, const void *ctx)
{
	const struct t_q_ctx *c = ctx;
	/* on the side where the tail is small, compare tails to keep relative precision */
	if (c->p > 0.5)
		return (1 - c->p) - student_t_sf(t, c->nu);
	return wim_student_t_cdf(t, c->nu) - c->p;
}

int wim_student_t_quantile(double p, double nu, double *ret_t)
{
	if (!(p > 0 && p < 1) || !(nu > 0))
		return -EDOM;
	if (p == 0.5) {
		*ret_t = 0;
		return 0;
	}
	struct t_q_ctx c = { p, nu };
	double lo = -1, hi = 1;
	while (t_q_fn(lo, &c) > 0 && lo > -1e300)
		lo *= 2;
	while (t_q_fn(hi, &c) < 0 && hi < 1e300)
		hi *= 2;
	return solve_bracketed(t_q_fn, &c, lo, hi, 1e-14, ret_t);
}

/* ---------------------------------------------------------------- COST 323 */

static const char *const class_names[WIM_COST_N_CLASSES] = { "A(5)",   "B+(7)", "B(10)", "C(15)",
							     "D+(20)", "D(25)", "E" };

/* wim-standards.md, COST 323 v3.0 table (speed and spacing rows unverified) */
static const double tolerance_pct[WIM_COST_N_CRITERIA][WIM_COST_N_CLASSES - 1] = {
	{ 5, 7, 10, 15, 20, 25 },   { 7, 10, 13, 18, 23, 28 }, { 8, 11, 15, 20, 25, 30 },
	{ 10, 14, 20, 25, 30, 35 }, { 2, 3, 4, 6, 8, 10 },     { 2, 3, 4, 6, 8, 10 },
};
static const double class_d[WIM_COST_N_CLASSES - 1] = { 5, 7, 10, 15, 20, 25 };

static const char *const criterion_names[WIM_COST_N_CRITERIA] = {
	"gross weight", "group of axles", "single axle", "axle of a group", "speed", "axle spacing",
};

const char *wim_cost_class_name(int cls)
{
	return cls >= 0 && cls < WIM_COST_N_CLASSES ? class_names[cls] : "n/a";
}

const char *wim_cost_criterion_name(enum wim_cost_criterion c)
{
	return (unsigned)c < WIM_COST_N_CRITERIA ? criterion_names[c] : "?";
}

int wim_cost_plan_parse(const char *s, enum wim_cost_plan *ret)
{
	static const char *const n[] = { "r1", "r2", "R1", "R2" };
	for (int i = 0; i < 4; i++)
		if (s && !strcmp(s, n[i])) {
			*ret = (enum wim_cost_plan)i;
			return 0;
		}
	return -EINVAL;
}

int wim_cost_env_parse(const char *s, enum wim_cost_env *ret)
{
	static const char *const n[] = { "I", "II", "III" }, *const d[] = { "1", "2", "3" };
	for (int i = 0; i < 3; i++)
		if (s && (!strcmp(s, n[i]) || !strcmp(s, d[i]))) {
			*ret = (enum wim_cost_env)(i + 1);
			return 0;
		}
	return -EINVAL;
}

double wim_cost_tolerance_pct(enum wim_cost_criterion c, int cls)
{
	if ((unsigned)c >= WIM_COST_N_CRITERIA || cls < 0 || cls >= WIM_COST_N_CLASSES - 1)
		return NAN;
	return tolerance_pct[c][cls];
}

/* speed and spacing: linear through (0, 0) and their table, extended with the last slope */
static double linear_table(const double *x, const double *y, int n, double v)
{
	if (v <= x[0])
		return v * y[0] / x[0];
	for (int i = 1; i < n; i++)
		if (v <= x[i])
			return y[i - 1] + (v - x[i - 1]) * (y[i] - y[i - 1]) / (x[i] - x[i - 1]);
	return y[n - 1] + (v - x[n - 1]) * (y[n - 1] - y[n - 2]) / (x[n - 1] - x[n - 2]);
}

double wim_cost_delta_of_d(enum wim_cost_criterion c, double d)
{
	switch (c) {
	case WIM_COST_GROSS:
		return d;
	case WIM_COST_GROUP:
		return d < 7 ? d / 0.7 : d < 30 ? d + 3 : 1.1 * d;
	case WIM_COST_SINGLE:
		return d < 10 ? d * (85 - d) / 50 : d < 25 ? d + 5 : 1.2 * d;
	case WIM_COST_AXLE_OF_GROUP:
		return d < 10 ? 2 * d : d < 25 ? d + 10 : 1.2 * d + 5;
	case WIM_COST_SPEED:
	case WIM_COST_SPACING:
		return linear_table(class_d, tolerance_pct[c], WIM_COST_N_CLASSES - 1, d);
	default:
		return NAN;
	}
}

double wim_cost_d_of_delta(enum wim_cost_criterion c, double delta)
{
	switch (c) {
	case WIM_COST_GROSS:
		return delta;
	case WIM_COST_GROUP:
		return delta < 10 ? 0.7 * delta : delta < 33 ? delta - 3 : delta / 1.1;
	case WIM_COST_SINGLE:
		/* d (85 - d) / 50 = δ, the root below 42.5 */
		return delta < 15   ? 0.5 * (85 - sqrt(85.0 * 85.0 - 200 * delta))
		       : delta < 30 ? delta - 5
				    : delta / 1.2;
	case WIM_COST_AXLE_OF_GROUP:
		return delta < 20 ? 0.5 * delta : delta < 35 ? delta - 10 : (delta - 5) / 1.2;
	case WIM_COST_SPEED:
	case WIM_COST_SPACING:
		return linear_table(tolerance_pct[c], class_d, WIM_COST_N_CLASSES - 1, delta);
	default:
		return NAN;
	}
}

int wim_cost_pi0(double n, enum wim_cost_plan plan, enum wim_cost_env env, double *ret_pi0)
{
	static const double u0[] = { 2.675, 2.36, 2.155, 2.0 }, k[] = { 1.0, 1.05, 1.1 };
	if ((unsigned)plan > WIM_PLAN_R2 || env < WIM_ENV_I || env > WIM_ENV_III || !(n >= 2))
		return -EDOM;
	double tq = 0;
	if (!isinf(n)) {
		int e = wim_student_t_quantile(0.975, n - 1, &tq);
		if (e)
			return e;
		tq /= sqrt(n);
	}
	*ret_pi0 = 2 * wim_normal_cdf(u0[plan] / k[env - 1] - tq) - 1;
	return 0;
}

double wim_cost_pi(double delta, double m, double s, double n)
{
	double tq;
	if (!(n >= 2) || !(s > 0) || wim_student_t_quantile(0.975, n - 1, &tq))
		return NAN;
	tq /= sqrt(n);
	return 1 - student_t_sf((delta - m) / s - tq, n - 1) - student_t_sf((delta + m) / s - tq, n - 1);
}

struct pi_ctx {
	double m, s, n, pi0, tq;
};

static double pi_fn(double delta, const void *ctx)
{
	const struct pi_ctx *c = ctx;
	double nu = c->n - 1;
	return 1 - student_t_sf((delta - c->m) / c->s - c->tq, nu) -
	       student_t_sf((delta + c->m) / c->s - c->tq, nu) - c->pi0;
}

int wim_cost_delta_min(double m, double s, double n, double pi0, double *ret_delta)
{
	if (!(n >= 2) || !(s > 0) || !(pi0 > 0 && pi0 < 1) || !isfinite(m))
		return -EDOM;
	struct pi_ctx c = { m, s, n, pi0, 0 };
	int e = wim_student_t_quantile(0.975, n - 1, &c.tq);
	if (e)
		return e;
	c.tq /= sqrt(n);
	/* π(0) <= 0 always (the two tails sum to at least one); widen until π reaches π₀ */
	double hi = fabs(m) + s;
	while (pi_fn(hi, &c) < 0 && hi < 1e12)
		hi *= 2;
	return solve_bracketed(pi_fn, &c, 0, hi, 1e-12, ret_delta);
}

int wim_cost_evaluate(enum wim_cost_criterion c, int n, double mean, double sd, enum wim_cost_plan plan,
		      enum wim_cost_env env, bool initial_verification, struct wim_cost_result *ret)
{
	struct wim_cost_result r = { .n = n,
				     .mean_pct = mean,
				     .sd_pct = sd,
				     .pi0 = NAN,
				     .delta_min_pct = NAN,
				     .d = NAN,
				     .cls = -1,
				     .pi_at_class = NAN };
	int e = -EDOM;
	if ((unsigned)c >= WIM_COST_N_CRITERIA || n < 2 || !(sd > 0))
		goto out;
	if ((e = wim_cost_pi0(n, plan, env, &r.pi0)))
		goto out;
	if ((e = wim_cost_delta_min(mean, sd, n, r.pi0, &r.delta_min_pct)))
		goto out;
	double f = initial_verification ? 0.8 : 1.0;
	r.d = wim_cost_d_of_delta(c, r.delta_min_pct / f);
	r.cls = WIM_COST_CLASS_E;
	for (int k = 0; k < WIM_COST_N_CLASSES - 1; k++)
		if (tolerance_pct[c][k] * f >= r.delta_min_pct) {
			r.cls = k;
			r.pi_at_class = wim_cost_pi(tolerance_pct[c][k] * f, mean, sd, n);
			break;
		}
out:
	*ret = r;
	return e;
}

/* ---------------------------------------------------------------- options */

void wim_acc_options_default(struct wim_acc_options *o)
{
	static const double bands[] = { 5, 30, 60, 90, 130 };
	memset(o, 0, sizeof(*o));
	o->n_bands = (int)WIM_ARRAY_SIZE(bands);
	memcpy(o->band_lo_kmh, bands, sizeof(bands));
	o->match_window_s = 0.25;
	o->axle_window_s = 0.1;
	o->min_load_kn = 20;
	o->within_load_rel = 0.02;
	o->within_speed_rel = 0.01;
	o->within_spacing_rel = 0.02;
	o->within_offset_m = 0.05;
	o->cost_min_gross_kn = 3.5 * 9.80665;
	o->cost_min_axle_kn = 1.0 * 9.80665;
	o->group_spacing_m = 2.0;
	o->plan = WIM_PLAN_R2;
	o->env = WIM_ENV_I;
}

int wim_acc_parse_bands(const char *s, struct wim_acc_options *o)
{
	double v[WIM_ACC_MAX_BANDS];
	int n = 0;
	const char *p = s;
	if (!s || !*s)
		return -EINVAL;
	for (;;) {
		char *end;
		double x = strtod(p, &end);
		if (end == p || !(x >= 0) || !isfinite(x) || n == WIM_ACC_MAX_BANDS || (n && x <= v[n - 1]))
			return -EINVAL;
		v[n++] = x;
		if (*end == 0)
			break;
		if (*end != ',')
			return -EINVAL;
		p = end + 1;
	}
	o->n_bands = n;
	memcpy(o->band_lo_kmh, v, sizeof(double) * (size_t)n);
	return 0;
}

/* ---------------------------------------------------------------- matching */

static int truth_mask(const struct wim_truth_vehicle *t)
{
	return t->lanes_mask ? t->lanes_mask : (t->lane >= 1 && t->lane <= 31 ? 1 << (t->lane - 1) : 0);
}

static int record_mask(const struct wim_vehicle_record *r)
{
	return r->lanes_mask ? r->lanes_mask : (r->lane >= 1 && r->lane <= 31 ? 1 << (r->lane - 1) : 0);
}

struct tagged_time {
	int64_t t_ns;
	int owner, index; /* vehicle (passage or record) and axle */
};

static int cmp_tagged(const void *a, const void *b)
{
	const struct tagged_time *x = a, *y = b;
	if (x->t_ns != y->t_ns)
		return x->t_ns < y->t_ns ? -1 : 1;
	if (x->owner != y->owner)
		return x->owner - y->owner;
	return x->index - y->index;
}

struct pair {
	int64_t dt_abs;
	int a, b;
};

static int cmp_pair(const void *a, const void *b)
{
	const struct pair *x = a, *y = b;
	if (x->dt_abs != y->dt_abs)
		return x->dt_abs < y->dt_abs ? -1 : 1;
	if (x->a != y->a)
		return x->a - y->a;
	return x->b - y->b;
}

struct pairs {
	struct pair *p;
	size_t n, cap;
};

static int pairs_add(struct pairs *ps, int64_t dt, int a, int b)
{
	if (ps->n == ps->cap) {
		size_t cap = ps->cap ? 2 * ps->cap : 256;
		struct pair *np = realloc(ps->p, cap * sizeof(*np));
		if (!np)
			return -ENOMEM;
		ps->p = np;
		ps->cap = cap;
	}
	ps->p[ps->n++] = (struct pair){ dt < 0 ? -dt : dt, a, b };
	return 0;
}

/* first index with t >= t0 */
static size_t lower_bound(const struct tagged_time *v, size_t n, int64_t t0)
{
	size_t lo = 0, hi = n;
	while (lo < hi) {
		size_t mid = lo + (hi - lo) / 2;
		if (v[mid].t_ns < t0)
			lo = mid + 1;
		else
			hi = mid;
	}
	return lo;
}

void wim_acc_match_free(struct wim_acc_match *m)
{
	if (!m)
		return;
	free(m->truth_record);
	free(m->record_truth);
	free(m->truth_status);
	free(m->record_status);
	free(m->truth_axles_detected);
	memset(m, 0, sizeof(*m));
}

int wim_acc_match_run(const struct wim_truth_vehicle *truth, int nt, const struct wim_vehicle_record *rec,
		      int nr, const struct wim_acc_options *o, struct wim_acc_match *ret)
{
	if (nt < 0 || nr < 0 || (nt && !truth) || (nr && !rec) || !o || !ret)
		return -EINVAL;
	struct wim_acc_match m = { .n_truth = nt, .n_records = nr };
	struct tagged_time *ta = NULL, *ra = NULL, *rv = NULL;
	struct pairs ap = { 0 }, vp = { 0 };
	int *ax_owner = NULL, *ax_taken = NULL, *rec_first_owner = NULL, *rec_n_owners = NULL;
	int *tr_first_rec = NULL, *tr_n_recs = NULL, *tr_merged = NULL, *rax_owner = NULL, *tax_taken = NULL,
	    *rax_base = NULL;
	size_t nta = 0, nra = 0;
	int e = -ENOMEM;

	for (int i = 0; i < nt; i++)
		nta += (size_t)truth[i].n_axles;
	for (int j = 0; j < nr; j++)
		nra += (size_t)rec[j].n_axles;
	m.truth_record = malloc(sizeof(int) * (size_t)(nt + 1));
	m.truth_status = malloc(sizeof(int) * (size_t)(nt + 1));
	m.truth_axles_detected = calloc((size_t)nt + 1, sizeof(int));
	m.record_truth = malloc(sizeof(int) * (size_t)(nr + 1));
	m.record_status = malloc(sizeof(int) * (size_t)(nr + 1));
	ta = malloc(sizeof(*ta) * (nta + 1));
	ra = malloc(sizeof(*ra) * (nra + 1));
	rv = malloc(sizeof(*rv) * ((size_t)nr + 1));
	ax_owner = malloc(sizeof(int) * (nra + 1)); /* record axle -> passage, -1 */
	ax_taken = calloc(nra + 1, sizeof(int));
	tax_taken = calloc(nta + 1, sizeof(int));
	rax_base = malloc(sizeof(int) * ((size_t)nr + 1));
	rec_first_owner = malloc(sizeof(int) * ((size_t)nr + 1));
	rec_n_owners = calloc((size_t)nr + 1, sizeof(int));
	tr_first_rec = malloc(sizeof(int) * ((size_t)nt + 1));
	tr_n_recs = calloc((size_t)nt + 1, sizeof(int));
	tr_merged = calloc((size_t)nt + 1, sizeof(int));
	rax_owner = malloc(sizeof(int) * (nra + 1));
	if (!m.truth_record || !m.truth_status || !m.truth_axles_detected || !m.record_truth ||
	    !m.record_status || !ta || !ra || !rv || !ax_owner || !ax_taken || !tax_taken || !rax_base ||
	    !rec_first_owner || !rec_n_owners || !tr_first_rec || !tr_n_recs || !tr_merged || !rax_owner)
		goto free_work;

	size_t k = 0;
	for (int i = 0; i < nt; i++)
		for (int a = 0; a < truth[i].n_axles; a++)
			ta[k++] = (struct tagged_time){ truth[i].axles[a].t_ns, i, a };
	k = 0;
	for (int j = 0; j < nr; j++) {
		rax_base[j] = (int)k;
		for (int a = 0; a < rec[j].n_axles; a++)
			ra[k++] = (struct tagged_time){ rec[j].axles[a].t_ns, j, a };
		rv[j] = (struct tagged_time){ rec[j].t_ns, j, 0 };
	}
	qsort(ra, nra, sizeof(*ra), cmp_tagged);
	qsort(rv, (size_t)nr, sizeof(*rv), cmp_tagged);

	/* axles: every candidate within the truth axle's tolerance, on an overlapping lane */
	for (size_t x = 0; x < nta; x++) {
		const struct wim_truth_vehicle *t = &truth[ta[x].owner];
		int a = ta[x].index;
		double tol_s = o->axle_window_s;
		if (a > 0)
			tol_s = fmin(tol_s, 0.45e-9 * (double)(t->axles[a].t_ns - t->axles[a - 1].t_ns));
		if (a + 1 < t->n_axles)
			tol_s = fmin(tol_s, 0.45e-9 * (double)(t->axles[a + 1].t_ns - t->axles[a].t_ns));
		int64_t tol = (int64_t)llround(fmax(tol_s, 1e-4) * 1e9);
		for (size_t y = lower_bound(ra, nra, ta[x].t_ns - tol);
		     y < nra && ra[y].t_ns <= ta[x].t_ns + tol; y++) {
			if (!(truth_mask(t) & record_mask(&rec[ra[y].owner])))
				continue;
			if ((e = pairs_add(&ap, ra[y].t_ns - ta[x].t_ns, (int)x, (int)y)))
				goto free_work;
		}
	}
	if (ap.n) /* qsort wants a valid pointer even for no elements */
		qsort(ap.p, ap.n, sizeof(*ap.p), cmp_pair);
	for (size_t y = 0; y < nra; y++)
		ax_owner[y] = -1;
	for (size_t q = 0; q < ap.n; q++) {
		int x = ap.p[q].a, y = ap.p[q].b;
		if (ax_owner[y] < 0) /* nearest passage axle owns the record axle (duplicates too) */
			ax_owner[y] = ta[x].owner;
		if (!tax_taken[x] && !ax_taken[y]) {
			tax_taken[x] = ax_taken[y] = 1;
			m.truth_axles_detected[ta[x].owner]++;
			m.axles_detected++;
		}
	}
	m.truth_axles = (int)nta;
	m.record_axles = (int)nra;
	m.ghost_axles = (int)nra - m.axles_detected;

	/* which passages each record holds, which records each passage is in */
	for (size_t y = 0; y < nra; y++)
		rax_owner[rax_base[ra[y].owner] + ra[y].index] = ax_owner[y];
	for (int j = 0; j < nr; j++)
		rec_first_owner[j] = -1;
	for (int i = 0; i < nt; i++)
		tr_first_rec[i] = -1;
	for (int j = 0; j < nr; j++) {
		int seen_t[WIM_RECORD_MAX_AXLES], n_seen = 0;
		for (int a = 0; a < rec[j].n_axles; a++) {
			int i = rax_owner[rax_base[j] + a], dup = 0;
			if (i < 0)
				continue;
			for (int s = 0; s < n_seen; s++)
				dup |= seen_t[s] == i;
			if (dup)
				continue;
			seen_t[n_seen++] = i;
			if (rec_first_owner[j] < 0)
				rec_first_owner[j] = i;
			rec_n_owners[j]++;
			if (tr_first_rec[i] < 0)
				tr_first_rec[i] = j;
			else
				tr_n_recs[i]++;
		}
	}
	/* a passage is merged if a record holding one of its axles holds another passage too */
	for (int j = 0; j < nr; j++)
		for (int a = 0; rec_n_owners[j] > 1 && a < rec[j].n_axles; a++)
			if (rax_owner[rax_base[j] + a] >= 0)
				tr_merged[rax_owner[rax_base[j] + a]] = 1;
	/* tr_n_recs counted only records after the first: make it the number of records */
	for (int i = 0; i < nt; i++)
		tr_n_recs[i] += tr_first_rec[i] >= 0;

	/* vehicles: first-axle time within the window, lanes overlapping, closest first */
	int64_t win = (int64_t)llround(o->match_window_s * 1e9);
	for (int i = 0; i < nt; i++)
		for (size_t y = lower_bound(rv, (size_t)nr, truth[i].t_ns - win);
		     y < (size_t)nr && rv[y].t_ns <= truth[i].t_ns + win; y++) {
			if (!(truth_mask(&truth[i]) & record_mask(&rec[rv[y].owner])))
				continue;
			if ((e = pairs_add(&vp, rv[y].t_ns - truth[i].t_ns, i, rv[y].owner)))
				goto free_work;
		}
	if (vp.n)
		qsort(vp.p, vp.n, sizeof(*vp.p), cmp_pair);
	for (int i = 0; i < nt; i++)
		m.truth_record[i] = -1;
	for (int j = 0; j < nr; j++)
		m.record_truth[j] = -1;
	for (size_t q = 0; q < vp.n; q++) {
		int i = vp.p[q].a, j = vp.p[q].b;
		if (m.truth_record[i] < 0 && m.record_truth[j] < 0) {
			m.truth_record[i] = j;
			m.record_truth[j] = i;
		}
	}
	/* second chance: a record holding only this passage's axles, whose first axle was missed */
	for (int i = 0; i < nt; i++) {
		int j = tr_first_rec[i];
		if (m.truth_record[i] < 0 && tr_n_recs[i] == 1 && m.record_truth[j] < 0 &&
		    rec_n_owners[j] == 1) {
			m.truth_record[i] = j;
			m.record_truth[j] = i;
		}
	}

	for (int i = 0; i < nt; i++) {
		int j = m.truth_record[i], st;
		int merged = tr_merged[i];
		if (j >= 0 && rec_n_owners[j] > 1)
			merged = 1;
		if (tr_n_recs[i] == 0 && j < 0)
			st = WIM_ACC_T_MISSED;
		else if (merged)
			st = WIM_ACC_T_MERGED;
		else if (tr_n_recs[i] >= 2)
			st = WIM_ACC_T_SPLIT;
		else if (j < 0)
			st = WIM_ACC_T_UNMATCHED;
		else if (rec[j].n_axles != truth[i].n_axles)
			st = WIM_ACC_T_AXLES;
		else
			st = WIM_ACC_T_OK;
		m.truth_status[i] = st;
		m.missed += st == WIM_ACC_T_MISSED;
		m.merged_truths += st == WIM_ACC_T_MERGED;
		m.split += st == WIM_ACC_T_SPLIT;
		m.unmatched += st == WIM_ACC_T_UNMATCHED;
		m.axle_mismatch += st == WIM_ACC_T_AXLES;
		m.ok += st == WIM_ACC_T_OK;
	}
	for (int j = 0; j < nr; j++) {
		m.record_status[j] = m.record_truth[j] >= 0 ? WIM_ACC_R_MATCHED
				     : rec_n_owners[j] == 0 ? WIM_ACC_R_GHOST
							    : WIM_ACC_R_FRAGMENT;
		m.ghosts += m.record_status[j] == WIM_ACC_R_GHOST;
		m.merged_records += rec_n_owners[j] > 1;
	}
	*ret = m;
	m = (struct wim_acc_match){ 0 };
	e = 0;
free_work:
	wim_acc_match_free(&m);
	free(ap.p);
	free(vp.p);
	free(ta);
	free(ra);
	free(rv);
	free(ax_owner);
	free(ax_taken);
	free(tax_taken);
	free(rax_base);
	free(rec_first_owner);
	free(rec_n_owners);
	free(tr_first_rec);
	free(tr_n_recs);
	free(tr_merged);
	free(rax_owner);
	return e;
}

/* ---------------------------------------------------------------- dynamic-load floor */

void wim_acc_floor_free(struct wim_acc_floor *f)
{
	if (!f)
		return;
	free(f->points);
	memset(f, 0, sizeof(*f));
}

static int cmp_floor_point(const void *a, const void *b)
{
	const struct wim_acc_floor_point *x = a, *y = b;
	int c = strcmp(x->vehicle, y->vehicle);
	if (c)
		return c;
	return (x->speed_kmh > y->speed_kmh) - (x->speed_kmh < y->speed_kmh);
}

/* A point's optional "payloads": the road's σ and the static loads in kN at points of the payload
 * range, in its order (so the static loads are monotonic: they are linear in the payload). */
static int floor_payloads(const json_t *pl, size_t i, struct wim_acc_floor_point *fp, struct wim_diag *d)
{
	fp->n_payloads = 0;
	if (!pl)
		return 0;
	size_t np = json_array_size(pl);
	if (!json_is_array(pl) || np < 2 || np > WIM_ACC_FLOOR_MAX_PAYLOADS)
		return wim_diag_set(d, -EINVAL, NULL, 0, 0,
				    "floor: points[%zu]: payloads needs 2..%d entries", i,
				    WIM_ACC_FLOOR_MAX_PAYLOADS);
	for (size_t k = 0; k < np; k++) {
		json_t *q = json_array_get(pl, k), *fr = json_object_get(q, "fraction");
		json_t *as = json_object_get(q, "axle_static_kn"), *ag = json_object_get(q, "axle_sigma_kn");
		json_t *gs = json_object_get(q, "gross_static_kn"),
		       *gg = json_object_get(q, "gross_sigma_kn");
		int bad = !json_is_number(fr) || !json_is_array(as) || !json_is_array(ag) ||
			  !json_is_number(gs) || !json_is_number(gg) ||
			  json_array_size(as) != (size_t)fp->n_axles ||
			  json_array_size(ag) != (size_t)fp->n_axles;
		if (!bad) {
			fp->payload_frac[k] = json_number_value(fr);
			fp->gross_static_kn[k] = json_number_value(gs);
			fp->gross_sigma_kn[k] = json_number_value(gg);
			bad |= !(fp->gross_static_kn[k] > 0) || !(fp->gross_sigma_kn[k] >= 0);
			bad |= k > 0 && !(fp->payload_frac[k] > fp->payload_frac[k - 1]);
			for (int a = 0; a < fp->n_axles && !bad; a++) {
				json_t *x = json_array_get(as, (size_t)a), *y = json_array_get(ag, (size_t)a);
				fp->axle_static_kn[k][a] = json_is_number(x) ? json_number_value(x) : NAN;
				fp->axle_sigma_kn[k][a] = json_is_number(y) ? json_number_value(y) : NAN;
				bad |= !(fp->axle_static_kn[k][a] > 0) || !(fp->axle_sigma_kn[k][a] >= 0);
			}
		}
		if (bad)
			return wim_diag_set(
				d, -EINVAL, NULL, 0, 0,
				"floor: points[%zu].payloads[%zu] needs fraction (increasing), "
				"axle_static_kn and axle_sigma_kn (as long as axle_rel, > 0 and >= 0), "
				"gross_static_kn, gross_sigma_kn",
				i, k);
	}
	fp->n_payloads = (int)np;
	return 0;
}

/* A point's joint term, per axle and gross; nonzero when a value is not a number of magnitude
 * below lim (INFINITY: any finite number). */
static int joint_terms(const json_t *axles, const json_t *gross, int n, double lim, double *ret_axle,
		       double *ret_gross)
{
	*ret_gross = json_number_value(gross);
	int bad = !(fabs(*ret_gross) < lim);
	for (int a = 0; a < n; a++) {
		json_t *x = json_array_get(axles, (size_t)a);
		ret_axle[a] = json_is_number(x) ? json_number_value(x) : NAN;
		bad |= !(fabs(ret_axle[a]) < lim);
	}
	return bad;
}

int wim_acc_floor_from_json(const char *text, size_t len, struct wim_acc_floor *ret, struct wim_diag *d)
{
	json_error_t je;
	json_t *root = json_loadb(text, len, 0, &je);
	if (!root)
		return wim_diag_set(d, -EINVAL, NULL, je.line, je.column, "floor: %s", je.text);
	struct wim_acc_floor f = { 0 };
	int e = -EINVAL;
	json_t *schema = json_object_get(root, "schema"), *pts = json_object_get(root, "points");
	if (!json_is_string(schema) || strcmp(json_string_value(schema), "wim-floor/1") ||
	    !json_is_array(pts)) {
		wim_diag_set(d, e, NULL, 0, 0, "floor: not a wim-floor/1 document (schema, points)");
		goto free_root;
	}
	const char *rc = json_string_value(json_object_get(root, "road_class"));
	snprintf(f.road_class, sizeof(f.road_class), "%s", rc ? rc : "");
	size_t n = json_array_size(pts);
	if (!(f.points = calloc(n + 1, sizeof(*f.points)))) {
		e = -ENOMEM;
		goto free_root;
	}
	for (size_t i = 0; i < n; i++) {
		json_t *p = json_array_get(pts, i), *ar = json_object_get(p, "axle_rel");
		json_t *v = json_object_get(p, "vehicle"), *sp = json_object_get(p, "speed_kmh");
		json_t *g = json_object_get(p, "gross_rel");
		struct wim_acc_floor_point *fp = &f.points[i];
		if (!json_is_string(v) || !json_is_number(sp) || !json_is_array(ar) || !json_is_number(g) ||
		    json_array_size(ar) < 1 || json_array_size(ar) > WIM_VEH_MAX_AXLES ||
		    strlen(json_string_value(v)) >= sizeof(fp->vehicle)) {
			wim_diag_set(
				d, e, NULL, 0, 0,
				"floor: points[%zu] needs vehicle, speed_kmh, axle_rel[1..%d], gross_rel", i,
				WIM_VEH_MAX_AXLES);
			goto free_points;
		}
		json_t *aj = json_object_get(p, "axle_joint_rel"),
		       *gj = json_object_get(p, "gross_joint_rel");
		json_t *ak = json_object_get(p, "axle_joint_kn"), *gk = json_object_get(p, "gross_joint_kn");
		if (((aj || gj) && !(json_is_array(aj) && json_array_size(aj) == json_array_size(ar) &&
				     json_is_number(gj))) ||
		    ((ak || gk) && !(json_is_array(ak) && json_array_size(ak) == json_array_size(ar) &&
				     json_is_number(gk)))) {
			wim_diag_set(d, e, NULL, 0, 0,
				     "floor: points[%zu]: axle_joint_rel/_kn (as long as axle_rel) and "
				     "gross_joint_rel/_kn go together",
				     i);
			goto free_points;
		}
		snprintf(fp->vehicle, sizeof(fp->vehicle), "%s", json_string_value(v));
		fp->speed_kmh = json_number_value(sp);
		fp->gross_rel = json_number_value(g);
		fp->n_axles = (int)json_array_size(ar);
		for (int a = 0; a < fp->n_axles; a++)
			fp->axle_rel[a] = json_number_value(json_array_get(ar, (size_t)a));
		int bad = !(fp->speed_kmh > 0) || !(fp->gross_rel >= 0);
		for (int a = 0; a < fp->n_axles; a++)
			bad |= !(fp->axle_rel[a] >= 0 && fp->axle_rel[a] < 10);
		if ((fp->has_joint = aj != NULL))
			bad |= joint_terms(aj, gj, fp->n_axles, 10, fp->axle_joint_rel, &fp->gross_joint_rel);
		if ((fp->has_joint_kn = ak != NULL))
			bad |= joint_terms(ak, gk, fp->n_axles, INFINITY, fp->axle_joint_kn,
					   &fp->gross_joint_kn);
		if (bad) {
			wim_diag_set(d, e, NULL, 0, 0,
				     "floor: points[%zu]: speed must be > 0, ratios in [0, 10) (joint terms "
				     "in (-10, 10))",
				     i);
			goto free_points;
		}
		if ((e = floor_payloads(json_object_get(p, "payloads"), i, fp, d)))
			goto free_points;
		e = -EINVAL;
	}
	f.n_points = (int)n;
	qsort(f.points, n, sizeof(*f.points), cmp_floor_point);
	*ret = f;
	f.points = NULL;
	e = 0;
free_points:
	free(f.points);
free_root:
	json_decref(root);
	return e;
}

enum floor_term { TERM_ROAD, TERM_JOINT_REL, TERM_JOINT_KN, TERM_ROAD_KN };

/* The road's σ in kN at a static load, linear in it between the point's payload points and held
 * at the ends: the static loads are linear in the payload, so they run one way along the points. */
static double road_kn_at(const struct wim_acc_floor_point *p, int axle, double static_kn)
{
	int n = p->n_payloads;
	if (n < 2 || axle >= p->n_axles || !isfinite(static_kn))
		return NAN;
	double s[WIM_ACC_FLOOR_MAX_PAYLOADS], g[WIM_ACC_FLOOR_MAX_PAYLOADS];
	for (int k = 0; k < n; k++) {
		s[k] = axle < 0 ? p->gross_static_kn[k] : p->axle_static_kn[k][axle];
		g[k] = axle < 0 ? p->gross_sigma_kn[k] : p->axle_sigma_kn[k][axle];
	}
	double span = s[n - 1] - s[0];
	/* an axle the payload does not load: keep σ at the maximum payload, as the floor was */
	if (!(fabs(span) > 1e-6 * fabs(s[n - 1])))
		return g[n - 1];
	double sign = span > 0 ? 1 : -1, x = sign * static_kn;
	if (x <= sign * s[0])
		return g[0];
	for (int k = 1; k < n; k++)
		if (x <= sign * s[k]) {
			double w = (static_kn - s[k - 1]) / (s[k] - s[k - 1]);
			return (1 - w) * g[k - 1] + w * g[k];
		}
	return g[n - 1];
}

static double point_rel(const struct wim_acc_floor_point *p, int axle, enum floor_term term, double static_kn)
{
	if ((term == TERM_JOINT_REL && !p->has_joint) || (term == TERM_JOINT_KN && !p->has_joint_kn))
		return NAN;
	if (term == TERM_ROAD_KN)
		return road_kn_at(p, axle, static_kn);
	if (axle < 0)
		return term == TERM_ROAD ? p->gross_rel
					 : (term == TERM_JOINT_REL ? p->gross_joint_rel : p->gross_joint_kn);
	if (axle >= p->n_axles)
		return NAN;
	return term == TERM_ROAD
		       ? p->axle_rel[axle]
		       : (term == TERM_JOINT_REL ? p->axle_joint_rel[axle] : p->axle_joint_kn[axle]);
}

static double floor_interp(const struct wim_acc_floor *f, const char *vehicle, int axle, double v,
			   enum floor_term term, double static_kn)
{
	if (!f || !vehicle)
		return NAN;
	int lo = -1, hi = -1;
	for (int i = 0; i < f->n_points; i++) {
		if (strcmp(f->points[i].vehicle, vehicle))
			continue;
		if (lo < 0)
			lo = i;
		hi = i;
	}
	if (lo < 0)
		return NAN;
	if (v <= f->points[lo].speed_kmh)
		return point_rel(&f->points[lo], axle, term, static_kn);
	for (int i = lo + 1; i <= hi; i++)
		if (v <= f->points[i].speed_kmh) {
			const struct wim_acc_floor_point *a = &f->points[i - 1], *b = &f->points[i];
			double w = (v - a->speed_kmh) / (b->speed_kmh - a->speed_kmh);
			return (1 - w) * point_rel(a, axle, term, static_kn) +
			       w * point_rel(b, axle, term, static_kn);
		}
	return point_rel(&f->points[hi], axle, term, static_kn);
}

double wim_acc_floor_rel(const struct wim_acc_floor *f, const char *vehicle, int axle, double v)
{
	return floor_interp(f, vehicle, axle, v, TERM_ROAD, NAN);
}

double wim_acc_floor_joint_rel(const struct wim_acc_floor *f, const char *vehicle, int axle, double v)
{
	return floor_interp(f, vehicle, axle, v, TERM_JOINT_REL, NAN);
}

/* a term in kN (read at payload_kn, NAN: at maximum payload) over the passage's static load,
 * or the older relative term where the floor has no kN */
static double term_at(const struct wim_acc_floor *f, const char *vehicle, int axle, double v,
		      enum floor_term term_kn, double payload_kn, enum floor_term term_rel, double static_kn)
{
	double kn = floor_interp(f, vehicle, axle, v, term_kn, payload_kn);
	if (isfinite(kn))
		return static_kn > 0 ? kn / static_kn : NAN;
	return floor_interp(f, vehicle, axle, v, term_rel, NAN);
}

double wim_acc_floor_road_at(const struct wim_acc_floor *f, const char *vehicle, int axle, double v,
			     double static_kn)
{
	return term_at(f, vehicle, axle, v, TERM_ROAD_KN, static_kn, TERM_ROAD, static_kn);
}

double wim_acc_floor_joint_at(const struct wim_acc_floor *f, const char *vehicle, int axle, double v,
			      double static_kn)
{
	return term_at(f, vehicle, axle, v, TERM_JOINT_KN, NAN, TERM_JOINT_REL, static_kn);
}

/* ---------------------------------------------------------------- statistics */

const char *const wim_acc_tls_classes[WIM_ACC_N_TLS] = { "nk",	"Krad", "Pkw",	      "Lfw", "PkwA",
							 "Lkw", "LkwA", "Sattel-Kfz", "Bus" };

static int tls_index(const char *c)
{
	for (int i = 0; i < WIM_ACC_N_TLS; i++)
		if (!strcmp(c, wim_acc_tls_classes[i]))
			return i;
	return 0;
}

const char *wim_acc_quantity_name(enum wim_acc_quantity q)
{
	static const char *const n[WIM_ACC_N_QUANTITIES] = {
		"axle_inst",
		"axle_static",
		"gross_inst",
		"gross_static",
		"group_static",
		"single_static",
		"axle_of_group_static",
		"speed",
		"spacing",
		"offset",
		"ideal_axle_static",
		"ideal_gross_static",
		"ideal_group_static",
		"ideal_single_static",
		"ideal_axle_of_group_static",
		"moments_speed",
		"centroid_speed",
	};
	return (unsigned)q < WIM_ACC_N_QUANTITIES ? n[q] : "?";
}

const char *wim_acc_truth_status_str(enum wim_acc_truth_status s)
{
	static const char *const n[] = { "ok", "missed", "split", "merged", "axle_count", "unmatched" };
	return (unsigned)s < WIM_ARRAY_SIZE(n) ? n[s] : "?";
}

struct sample {
	double err, floor, joint; /* joint: the joint-profile term, % (NAN: none) */
	int q, band;
};

struct samples {
	struct sample *s;
	size_t n, cap;
};

static int add_sample_joint(struct samples *v, int q, int band, double err, double floor, double joint)
{
	if (!isfinite(err))
		return 0;
	if (v->n == v->cap) {
		size_t cap = v->cap ? 2 * v->cap : 1024;
		struct sample *ns = realloc(v->s, cap * sizeof(*ns));
		if (!ns)
			return -ENOMEM;
		v->s = ns;
		v->cap = cap;
	}
	v->s[v->n++] = (struct sample){ err, floor, joint, q, band };
	return 0;
}

static int add_sample(struct samples *v, int q, int band, double err, double floor)
{
	return add_sample_joint(v, q, band, err, floor, NAN);
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

/* linear interpolation between order statistics (the common "type 7" definition) */
static double percentile_sorted(const double *v, int n, double p)
{
	if (n <= 0)
		return NAN;
	double h = (n - 1) * p;
	int i = (int)floor(h);
	if (i >= n - 1)
		return v[n - 1];
	return v[i] + (h - i) * (v[i + 1] - v[i]);
}

/* A passage's speed by one of the truth's principles (the moments', or the load centroid's),
 * weighted over its axles by their static loads; 0 where no axle has one. */
static double principle_speed_kmh(const struct wim_truth_vehicle *t, bool centroid)
{
	double w = 0, wv = 0;
	for (int a = 0; a < t->n_axles; a++) {
		double v = centroid ? t->axles[a].speed_centroid_kmh : t->axles[a].speed_moments_kmh;
		if (v > 0) {
			w += t->axles[a].static_kn;
			wv += t->axles[a].static_kn * v;
		}
	}
	return w > 0 ? wv / w : 0;
}

static double tolerance_of(const struct wim_acc_options *o, int q)
{
	switch (q) {
	case WIM_ACC_AXLE_INST:
	case WIM_ACC_AXLE_STATIC:
	case WIM_ACC_GROSS_INST:
	case WIM_ACC_GROSS_STATIC:
	case WIM_ACC_IDEAL_AXLE_STATIC:
	case WIM_ACC_IDEAL_GROSS_STATIC:
		return 100 * o->within_load_rel;
	case WIM_ACC_SPEED:
	case WIM_ACC_MOMENTS_SPEED:
	case WIM_ACC_CENTROID_SPEED:
		return 100 * o->within_speed_rel;
	case WIM_ACC_SPACING:
		return 100 * o->within_spacing_rel;
	case WIM_ACC_OFFSET:
		return o->within_offset_m;
	default:
		return NAN;
	}
}

/* band < 0: every band */
static void fill_stat(const struct samples *v, int q, int band, const struct wim_acc_options *o, double *work,
		      struct wim_acc_stat *st)
{
	int n = 0, nf = 0, nj[WIM_ACC_MAX_BANDS] = { 0 }, in = 0;
	double sum = 0, fsum2 = 0, jsum[WIM_ACC_MAX_BANDS] = { 0 }, jsum2[WIM_ACC_MAX_BANDS] = { 0 },
	       tol = tolerance_of(o, q);
	for (size_t i = 0; i < v->n; i++) {
		const struct sample *s = &v->s[i];
		if (s->q != q || (band >= 0 && s->band != band))
			continue;
		work[n++] = fabs(s->err);
		sum += s->err;
		in += fabs(s->err) <= tol;
		if (isfinite(s->floor)) {
			fsum2 += s->floor * s->floor;
			nf++;
			if (isfinite(s->joint) && s->band >= 0 && s->band < WIM_ACC_MAX_BANDS) {
				jsum[s->band] += s->joint;
				jsum2[s->band] += s->joint * s->joint;
				nj[s->band]++;
			}
		}
	}
	memset(st, 0, sizeof(*st));
	st->n = n;
	st->mean = st->sd = st->p95_abs = st->within = st->floor_sd = NAN;
	st->floor_road_sd = st->floor_joint_sd = st->floor_joint_mean = NAN;
	st->n_floor = nf;
	if (nf) {
		/* the joint term is deterministic per type, axle and speed: what varies over a band's
		 * items about the band's mean is what a calibration per speed cannot take out; over
		 * several bands (the overall row) the within-band variances pooled, since the
		 * calibration follows the speed */
		int njt = 0;
		double jt = 0, jss = 0;
		for (int b = 0; b < WIM_ACC_MAX_BANDS; b++)
			if (nj[b]) {
				njt += nj[b];
				jt += jsum[b];
				jss += fmax(jsum2[b] - jsum[b] * jsum[b] / nj[b], 0);
			}
		double jvar = njt ? jss / njt : 0;
		st->floor_road_sd = sqrt(fsum2 / nf);
		st->floor_joint_sd = sqrt(jvar);
		st->floor_joint_mean = njt ? jt / njt : NAN;
		st->floor_sd = sqrt(fsum2 / nf + jvar);
	}
	if (!n)
		return;
	st->mean = sum / n;
	double ss = 0;
	for (size_t i = 0; i < v->n; i++) {
		const struct sample *s = &v->s[i];
		if (s->q == q && (band < 0 || s->band == band))
			ss += (s->err - st->mean) * (s->err - st->mean);
	}
	st->sd = n > 1 ? sqrt(ss / (n - 1)) : NAN;
	qsort(work, (size_t)n, sizeof(double), cmp_double);
	st->p95_abs = percentile_sorted(work, n, 0.95);
	if (!isnan(tol))
		st->within = (double)in / n;
}

static const int cost_quantity[WIM_COST_N_CRITERIA] = {
	WIM_ACC_GROSS_STATIC,	      WIM_ACC_GROUP_STATIC, WIM_ACC_SINGLE_STATIC,
	WIM_ACC_AXLE_OF_GROUP_STATIC, WIM_ACC_SPEED,	    WIM_ACC_SPACING,
};

/* the same four load criteria for a perfect joint */
static const int ideal_quantity[WIM_COST_AXLE_OF_GROUP + 1] = {
	WIM_ACC_IDEAL_GROSS_STATIC,
	WIM_ACC_IDEAL_GROUP_STATIC,
	WIM_ACC_IDEAL_SINGLE_STATIC,
	WIM_ACC_IDEAL_AXLE_OF_GROUP_STATIC,
};

static void fill_band(const struct samples *v, int band, const struct wim_acc_options *o, double *work,
		      struct wim_acc_band *b)
{
	for (int q = 0; q < WIM_ACC_N_QUANTITIES; q++)
		fill_stat(v, q, band, o, work, &b->q[q]);
	for (int c = 0; c < WIM_COST_N_CRITERIA; c++) {
		const struct wim_acc_stat *st = &b->q[cost_quantity[c]];
		wim_cost_evaluate((enum wim_cost_criterion)c, st->n, st->mean, st->sd, o->plan, o->env,
				  o->initial_verification, &b->cost[c]);
		if (c <= WIM_COST_AXLE_OF_GROUP) {
			const struct wim_acc_stat *id = &b->q[ideal_quantity[c]];
			wim_cost_evaluate((enum wim_cost_criterion)c, id->n, id->mean, id->sd, o->plan,
					  o->env, o->initial_verification, &b->cost_ideal[c]);
		} else {
			wim_cost_evaluate((enum wim_cost_criterion)c, 0, NAN, NAN, o->plan, o->env,
					  o->initial_verification, &b->cost_ideal[c]);
		}
		if (c <= WIM_COST_AXLE_OF_GROUP && st->n_floor >= 2) {
			wim_cost_evaluate((enum wim_cost_criterion)c, st->n_floor, 0, st->floor_sd, o->plan,
					  o->env, o->initial_verification, &b->cost_floor[c]);
			wim_cost_evaluate((enum wim_cost_criterion)c, st->n_floor, 0, st->floor_road_sd,
					  o->plan, o->env, o->initial_verification, &b->cost_floor_road[c]);
		} else {
			wim_cost_evaluate((enum wim_cost_criterion)c, 0, NAN, NAN, o->plan, o->env,
					  o->initial_verification, &b->cost_floor[c]);
			wim_cost_evaluate((enum wim_cost_criterion)c, 0, NAN, NAN, o->plan, o->env,
					  o->initial_verification, &b->cost_floor_road[c]);
		}
	}
}

static int band_of(const struct wim_acc_options *o, double v)
{
	int b = 0;
	while (b + 1 < o->n_bands && v >= o->band_lo_kmh[b + 1])
		b++;
	return b;
}

static double rel_pct(double value, double ref)
{
	return ref > 0 ? 100 * (value - ref) / ref : NAN;
}

/* Errors of one passage measured by a record with the same number of axles. */
static int vehicle_errors(const struct wim_truth_vehicle *t, const struct wim_vehicle_record *r, int band,
			  const struct wim_acc_options *o, const struct wim_acc_floor *fl,
			  const struct wim_acc_error_sink *sink, struct samples *v, int *offset_skipped)
{
	int e = 0, n = t->n_axles;
	int group_first[WIM_VEH_MAX_AXLES], group_size[WIM_VEH_MAX_AXLES];
	/* groups from the true spacings with the records' rule (wim_group_axles) */
	for (int a = 0; a < n; a++) {
		group_first[a] = a > 0 && t->axles[a].spacing_m < o->group_spacing_m ? group_first[a - 1] : a;
		group_size[a] = 0;
	}
	for (int a = 0; a < n; a++)
		group_size[group_first[a]]++;
	double inst_sum = 0;
	for (int a = 0; a < n; a++)
		inst_sum += t->axles[a].mean_kn;
	for (int a = 0; a < n; a++) {
		const struct wim_truth_axle *ta = &t->axles[a];
		const struct wim_axle_record *ra = &r->axles[a];
		double fa = wim_acc_floor_road_at(fl, t->vehicle, a, t->speed_kmh, ta->static_kn) * 100,
		       ja = wim_acc_floor_joint_at(fl, t->vehicle, a, t->speed_kmh, ta->static_kn) * 100;
		double e_inst = rel_pct(ra->load_kn, ta->mean_kn),
		       e_static = rel_pct(ra->load_kn, ta->static_kn);
		int gs = group_size[group_first[a]];
		double e_ideal = rel_pct(ta->mean_kn, ta->static_kn);
		if (ta->static_kn >= o->min_load_kn) {
			if ((e = add_sample(v, WIM_ACC_AXLE_INST, band, e_inst, NAN)) ||
			    (e = add_sample_joint(v, WIM_ACC_AXLE_STATIC, band, e_static, fa, ja)) ||
			    (e = add_sample_joint(v, WIM_ACC_IDEAL_AXLE_STATIC, band, e_ideal, fa, ja)))
				return e;
		}
		if (ta->static_kn > o->cost_min_axle_kn &&
		    ((e = add_sample_joint(v, gs == 1 ? WIM_ACC_SINGLE_STATIC : WIM_ACC_AXLE_OF_GROUP_STATIC,
					   band, e_static, fa, ja)) ||
		     (e = add_sample_joint(
			      v, gs == 1 ? WIM_ACC_IDEAL_SINGLE_STATIC : WIM_ACC_IDEAL_AXLE_OF_GROUP_STATIC,
			      band, e_ideal, fa, ja))))
			return e;
		if (a > 0 &&
		    (e = add_sample(v, WIM_ACC_SPACING, band, rel_pct(ra->spacing_m, ta->spacing_m), NAN)))
			return e;
		double wl = ta->mean_left_kn, wr = ta->mean_right_kn;
		if (r->lane == t->lane && wl + wr > 0) {
			double lane_centre_m = t->y_center_m - t->lateral_offset_m;
			double centroid_m = (wl * ta->y_left_m + wr * ta->y_right_m) / (wl + wr);
			if ((e = add_sample(v, WIM_ACC_OFFSET, band,
					    ra->lateral_offset_m - (centroid_m - lane_centre_m), NAN)))
				return e;
		} else {
			(*offset_skipped)++;
		}
		if (sink && sink->error) {
			struct wim_acc_error er = { .kind = "axle",
						    .truth_id = t->id,
						    .vehicle = t->vehicle,
						    .class_tls = t->class_tls,
						    .lane = t->lane,
						    .axle = a,
						    .n_axles = n,
						    .group_size = gs,
						    .valid = r->valid,
						    .speed_kmh = t->speed_kmh,
						    .static_kn = ta->static_kn,
						    .inst_kn = ta->mean_kn,
						    .load_kn = ra->load_kn,
						    .raw_peak_kn = ra->raw_peak_kn,
						    .err_inst_pct = e_inst,
						    .err_static_pct = e_static,
						    .floor_rel = fa / 100 };
			sink->error(sink->ctx, &er);
		}
	}
	/* groups of two or more axles */
	for (int a = 0; a < n; a++) {
		if (group_first[a] != a || group_size[a] < 2)
			continue;
		double st = 0, ld = 0, inst = 0, var = 0, jsum = 0;
		int floor_ok = 1;
		for (int k = a; k < a + group_size[a]; k++) {
			st += t->axles[k].static_kn;
			ld += r->axles[k].load_kn;
			inst += t->axles[k].mean_kn;
			double f = wim_acc_floor_road_at(fl, t->vehicle, k, t->speed_kmh,
							 t->axles[k].static_kn) *
				   t->axles[k].static_kn;
			floor_ok &= isfinite(f);
			var += f * f; /* root-sum-square: the spectral output has no cross-spectra of axles */
			jsum += wim_acc_floor_joint_at(fl, t->vehicle, k, t->speed_kmh,
						       t->axles[k].static_kn) *
				t->axles[k].static_kn;
		}
		double fgrp = floor_ok ? 100 * sqrt(var) / st : NAN, jgrp = 100 * jsum / st;
		if (st > o->cost_min_axle_kn &&
		    ((e = add_sample_joint(v, WIM_ACC_GROUP_STATIC, band, rel_pct(ld, st), fgrp, jgrp)) ||
		     (e = add_sample_joint(v, WIM_ACC_IDEAL_GROUP_STATIC, band, rel_pct(inst, st), fgrp,
					   jgrp))))
			return e;
	}
	double fg = wim_acc_floor_road_at(fl, t->vehicle, -1, t->speed_kmh, t->gvw_kn) * 100,
	       jg = wim_acc_floor_joint_at(fl, t->vehicle, -1, t->speed_kmh, t->gvw_kn) * 100;
	double eg_inst = rel_pct(r->gvw_kn, inst_sum), eg_static = rel_pct(r->gvw_kn, t->gvw_kn);
	if (t->gvw_kn > o->cost_min_gross_kn) {
		if ((e = add_sample(v, WIM_ACC_GROSS_INST, band, eg_inst, NAN)) ||
		    (e = add_sample_joint(v, WIM_ACC_GROSS_STATIC, band, eg_static, fg, jg)) ||
		    (e = add_sample_joint(v, WIM_ACC_IDEAL_GROSS_STATIC, band, rel_pct(inst_sum, t->gvw_kn),
					  fg, jg)))
			return e;
	}
	if (sink && sink->error) {
		struct wim_acc_error er = { .kind = "gross",
					    .truth_id = t->id,
					    .vehicle = t->vehicle,
					    .class_tls = t->class_tls,
					    .lane = t->lane,
					    .axle = -1,
					    .n_axles = n,
					    .group_size = 0,
					    .valid = r->valid,
					    .speed_kmh = t->speed_kmh,
					    .static_kn = t->gvw_kn,
					    .inst_kn = inst_sum,
					    .load_kn = r->gvw_kn,
					    .raw_peak_kn = NAN,
					    .err_inst_pct = eg_inst,
					    .err_static_pct = eg_static,
					    .floor_rel = fg / 100 };
		sink->error(sink->ctx, &er);
	}
	return 0;
}

int wim_acc_evaluate(const struct wim_truth_vehicle *truth, int nt, const struct wim_vehicle_record *rec,
		     int nr, const struct wim_acc_options *o, const struct wim_acc_floor *fl,
		     const struct wim_acc_error_sink *sink, struct wim_acc_report *ret)
{
	if (!o || !ret || o->n_bands < 1 || o->n_bands > WIM_ACC_MAX_BANDS)
		return -EINVAL;
	struct wim_acc_match m;
	struct samples v = { 0 };
	double *work = NULL;
	struct wim_acc_report *r = calloc(1, sizeof(*r));
	if (!r)
		return -ENOMEM;
	int e = wim_acc_match_run(truth, nt, rec, nr, o, &m);
	if (e)
		goto free_report;
	r->truth_vehicles = nt;
	r->records = nr;
	for (int j = 0; j < nr; j++) {
		r->valid_records += rec[j].valid;
		r->flagged_records += rec[j].flags != 0;
	}
	struct wim_acc_match_counts *c = &r->counts;
	c->ok = m.ok;
	c->missed = m.missed;
	c->split = m.split;
	c->merged_records = m.merged_records;
	c->merged_truths = m.merged_truths;
	c->axle_mismatch = m.axle_mismatch;
	c->unmatched = m.unmatched;
	c->ghosts = m.ghosts;
	c->truth_axles = m.truth_axles;
	c->axles_detected = m.axles_detected;
	c->record_axles = m.record_axles;
	c->ghost_axles = m.ghost_axles;
	r->n_bands = o->n_bands;
	for (int b = 0; b < o->n_bands; b++) {
		r->bands[b].lo_kmh = o->band_lo_kmh[b];
		r->bands[b].hi_kmh = b + 1 < o->n_bands ? o->band_lo_kmh[b + 1] : INFINITY;
	}
	r->overall.lo_kmh = 0;
	r->overall.hi_kmh = INFINITY;
	for (int i = 0; i < nt; i++) {
		const struct wim_truth_vehicle *t = &truth[i];
		int j = m.truth_record[i], b = band_of(o, t->speed_kmh),
		    ok = m.truth_status[i] == WIM_ACC_T_OK;
		struct wim_acc_band *bb = &r->bands[b];
		bb->vehicles++;
		bb->axles += t->n_axles;
		bb->assembled_ok += ok;
		r->overall.vehicles++;
		r->overall.axles += t->n_axles;
		r->overall.assembled_ok += ok;
		int row = tls_index(t->class_tls);
		r->confusion[row][j >= 0 ? tls_index(rec[j].class_tls) : WIM_ACC_N_TLS]++;
		int class_ok = j >= 0 && !strcmp(rec[j].class_tls, t->class_tls);
		if (wim_class_is_heavy(t->class_tls)) {
			c->heavy++;
			c->heavy_class_ok += class_ok;
		}
		if (t->straddling) {
			c->straddling++;
			c->straddling_ok += ok;
		}
		if (j < 0)
			continue;
		c->matched++;
		c->class_ok += class_ok;
		bb->matched++;
		r->overall.matched++;
		if (o->valid_only && !rec[j].valid)
			continue;
		if ((e = add_sample(&v, WIM_ACC_SPEED, b, rel_pct(rec[j].speed_kmh, t->speed_kmh), NAN)))
			goto free_match;
		for (int centroid = 0; centroid < 2; centroid++) {
			double vp = principle_speed_kmh(t, centroid);
			if (vp > 0 &&
			    (e = add_sample(&v, centroid ? WIM_ACC_CENTROID_SPEED : WIM_ACC_MOMENTS_SPEED, b,
					    rel_pct(vp, t->speed_kmh), NAN)))
				goto free_match;
		}
		if (rec[j].n_axles == t->n_axles && m.truth_status[i] != WIM_ACC_T_MERGED &&
		    (e = vehicle_errors(t, &rec[j], b, o, fl, sink, &v, &c->offset_skipped)))
			goto free_match;
	}
	if (!(work = malloc(sizeof(double) * (v.n + 1)))) {
		e = -ENOMEM;
		goto free_match;
	}
	for (int b = 0; b < o->n_bands; b++)
		fill_band(&v, b, o, work, &r->bands[b]);
	fill_band(&v, -1, o, work, &r->overall);
	*ret = *r;
	e = 0;
free_match:
	wim_acc_match_free(&m);
	free(v.s);
	free(work);
free_report:
	free(r);
	return e;
}
