/* calibrate.c: the numeric core of site set-up (wim/calibrate.h): multi-channel ESPRIT for the
 * joint's damped modes in free decays, clustering of the modes found in many decays, reading
 * the reference trucks' static loads, matching records to them, and the calibration factor
 * over speed with an F-test deciding whether the data support a speed dependence, and the heavy
 * vehicles' additive term (kN per axle over speed). */
#include "wim/calibrate.h"

#include <complex.h>
#include <jansson.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "wim/linalg.h"
#include "wim/yamldoc.h"

/* ------------------------------------------------------------------------------------------ */
/* ESPRIT */

#define ESPRIT_MAX_ROWS 120

static int cmp_pole_f(const void *a, const void *b)
{
	const struct wim_pole *x = a, *y = b;
	return (x->f_hz > y->f_hz) - (x->f_hz < y->f_hz);
}

/* a pole z = e^{sΔt} of the upper half plane as a damped mode (its energies zero) */
static void pole_from_z(double complex z, double dt_s, struct wim_pole *pl)
{
	double complex s = clog(z) / dt_s;
	double w0 = cabs(s);
	memset(pl, 0, sizeof(*pl));
	pl->f_hz = w0 / (2 * M_PI);
	pl->zeta = w0 > 0 ? -creal(s) / w0 : 0;
}

/* ESPRIT's shift invariance: the first order columns of the signal subspace U (L rows, stride
 * ldu) shifted by one row against themselves, solved by least squares; its eigenvalues are the
 * poles z = e^{sΔt} (order of them into z) */
static int shift_invariance(const double *U, int L, int ldu, int order, double complex *z)
{
	double *U1 = malloc(sizeof(double) * (size_t)(L - 1) * order);
	double *U2 = malloc(sizeof(double) * (size_t)(L - 1) * order);
	double *Phi = malloc(sizeof(double) * (size_t)order * order);
	int r = -ENOMEM;
	if (U1 && U2 && Phi) {
		for (int i = 0; i < L - 1; i++)
			for (int k = 0; k < order; k++) {
				U1[(size_t)i * order + k] = U[(size_t)i * ldu + k];
				U2[(size_t)i * order + k] = U[(size_t)(i + 1) * ldu + k];
			}
		r = wim_la_lstsq_multi(L - 1, order, order, U1, U2, Phi);
		if (!r)
			r = wim_la_eig(order, Phi, z, NULL);
	}
	free(U1);
	free(U2);
	free(Phi);
	return r;
}

int wim_esprit(const double *x, int n_ch, int n, double dt_s, int order, int rows, struct wim_pole *ret,
	       int max, int *ret_n)
{
	if (n_ch < 1 || n_ch > WIM_ESPRIT_MAX_CH || order < 1 || !(dt_s > 0))
		return -EINVAL;
	int L = rows;
	if (L <= 0) {
		/* a third of the decay is the classical choice; capped because the cost grows with
		 * L² while many channels already give plenty of columns */
		L = n / 3 < ESPRIT_MAX_ROWS ? n / 3 : ESPRIT_MAX_ROWS;
		if (L < 2 * order)
			L = 2 * order;
	}
	int K = n - L + 1, cols = n_ch * K;
	if (L - 1 < order || K < 1 || cols < order || n < order + 1)
		return -EINVAL;
	int r = -ENOMEM;
	double *H = malloc(sizeof(double) * (size_t)L * cols);
	int kmin = L < cols ? L : cols;
	double *U = malloc(sizeof(double) * (size_t)L * kmin), *sv = malloc(sizeof(double) * (size_t)kmin);
	double complex *z = malloc(sizeof(double complex) * (size_t)order);
	double *A = malloc(sizeof(double) * (size_t)n * order);
	double *B = malloc(sizeof(double) * (size_t)n * n_ch);
	double *C = malloc(sizeof(double) * (size_t)order * n_ch);
	int *col_of = malloc(sizeof(int) * (size_t)order);
	if (!H || !U || !sv || !z || !A || !B || !C || !col_of)
		goto free_work;
	/* block Hankel matrix [H_1 ... H_c]: the row shift is the time shift shared by all */
	for (int i = 0; i < L; i++)
		for (int c = 0; c < n_ch; c++)
			memcpy(H + (size_t)i * cols + (size_t)c * K, x + (size_t)c * n + i,
			       sizeof(double) * K);
	if ((r = wim_la_svd_left(L, cols, H, sv, U)) || (r = shift_invariance(U, L, kmin, order, z)))
		goto free_work;
	/* amplitudes: real least squares on one column per real pole and two per pair (the pair's
	 * upper member stands for both); growing poles are referred to the end so nothing overflows */
	int q = 0;
	for (int k = 0; k < order; k++) {
		col_of[k] = -1;
		if (cimag(z[k]) < 0 || cabs(z[k]) == 0)
			continue;
		int two = cimag(z[k]) > 0;
		double complex zk = z[k];
		double complex p = cabs(zk) > 1 ? cpow(zk, -(double)(n - 1)) : 1.0;
		for (int i = 0; i < n; i++) {
			A[(size_t)i * order + q] = creal(p);
			if (two)
				A[(size_t)i * order + q + 1] = cimag(p);
			p *= zk;
		}
		col_of[k] = q;
		q += two ? 2 : 1;
	}
	if (q == 0 || q > order) {
		r = -EDOM;
		goto free_work;
	}
	/* the columns are packed into the first q of each row of stride order; repack to n x q */
	for (int i = 0; i < n; i++)
		memmove(A + (size_t)i * q, A + (size_t)i * order, sizeof(double) * (size_t)q);
	for (int i = 0; i < n; i++)
		for (int c = 0; c < n_ch; c++)
			B[(size_t)i * n_ch + c] = x[(size_t)c * n + i];
	if ((r = wim_la_lstsq_multi(n, q, n_ch, A, B, C)))
		goto free_work;
	int m = 0;
	for (int k = 0; k < order && m < max; k++) {
		if (col_of[k] < 0 || cimag(z[k]) <= 0)
			continue;
		struct wim_pole *pl = &ret[m];
		pole_from_z(z[k], dt_s, pl);
		int j = col_of[k];
		for (int c = 0; c < n_ch; c++) {
			double a = C[(size_t)j * n_ch + c], b = C[(size_t)(j + 1) * n_ch + c], e = 0;
			for (int i = 0; i < n; i++) {
				double v = a * A[(size_t)i * q + j] + b * A[(size_t)i * q + j + 1];
				e += v * v;
			}
			pl->energy[c] = e;
		}
		m++;
	}
	qsort(ret, (size_t)m, sizeof(*ret), cmp_pole_f);
	*ret_n = m;
	r = 0;
free_work:
	free(H);
	free(U);
	free(sv);
	free(z);
	free(A);
	free(B);
	free(C);
	free(col_of);
	return r;
}

/* ------------------------------------------------------------------------------------------ */
/* ESPRIT over many decays: one summed Gram matrix */

struct wim_esprit_acc {
	int L, n_decays;
	double *G, *Gc;
};

int wim_esprit_acc_create(int rows, struct wim_esprit_acc **ret)
{
	if (rows < 4 || rows > 4096)
		return -EINVAL;
	struct wim_esprit_acc *a = calloc(1, sizeof(*a));
	if (!a)
		return -ENOMEM;
	a->L = rows;
	a->G = calloc((size_t)rows * rows, sizeof(double));
	a->Gc = malloc(sizeof(double) * (size_t)rows * rows);
	if (!a->G || !a->Gc) {
		wim_esprit_acc_free(a);
		return -ENOMEM;
	}
	*ret = a;
	return 0;
}

void wim_esprit_acc_free(struct wim_esprit_acc *a)
{
	if (!a)
		return;
	free(a->G);
	free(a->Gc);
	free(a);
}

int wim_esprit_acc_decays(const struct wim_esprit_acc *a)
{
	return a->n_decays;
}

int wim_esprit_acc_add(struct wim_esprit_acc *a, const double *x, int n)
{
	int L = a->L, K = n - L + 1;
	if (n < 2 * L)
		return -EINVAL;
	for (int i = 0; i < n; i++)
		if (!isfinite(x[i]))
			return -EINVAL;
	double *Gc = a->Gc;
	/* G_ij = Σ_k x[i + k] x[j + k] over the K columns: the first row directly, the rest along
	 * the diagonals (one column in, one out) */
	for (int j = 0; j < L; j++) {
		double acc = 0;
		for (int k = 0; k < K; k++)
			acc += x[k] * x[j + k];
		Gc[j] = acc;
	}
	for (int i = 1; i < L; i++)
		for (int j = i; j < L; j++)
			Gc[(size_t)i * L + j] = Gc[(size_t)(i - 1) * L + j - 1] +
						x[i - 1 + K] * x[j - 1 + K] - x[i - 1] * x[j - 1];
	for (int i = 0; i < L; i++)
		for (int j = i; j < L; j++) {
			a->G[(size_t)i * L + j] += Gc[(size_t)i * L + j];
			if (j != i)
				a->G[(size_t)j * L + i] += Gc[(size_t)i * L + j];
		}
	a->n_decays++;
	return 0;
}

int wim_esprit_acc_poles(const struct wim_esprit_acc *a, double dt_s, int order, struct wim_pole *ret,
			 int max, int *ret_n, double *ret_sv_ratio)
{
	int L = a->L;
	if (order < 1 || order >= L - 1 || !(dt_s > 0) || a->n_decays == 0)
		return -EINVAL;
	int r = -ENOMEM, m = 0;
	double *U = malloc(sizeof(double) * (size_t)L * L), *sv = malloc(sizeof(double) * (size_t)L);
	double complex *z = malloc(sizeof(double complex) * (size_t)order);
	if (!U || !sv || !z)
		goto out;
	/* the summed Gram matrix is symmetric positive semi-definite: its left singular vectors are
	 * its eigenvectors, the signal subspace the first order of them */
	if ((r = wim_la_svd_left(L, L, a->G, sv, U)) || (r = shift_invariance(U, L, L, order, z)))
		goto out;
	for (int k = 0; k < order && m < max; k++) {
		if (cimag(z[k]) <= 0 || cabs(z[k]) == 0)
			continue;
		pole_from_z(z[k], dt_s, &ret[m++]);
	}
	qsort(ret, (size_t)m, sizeof(*ret), cmp_pole_f);
	*ret_n = m;
	if (ret_sv_ratio)
		*ret_sv_ratio = sv[order - 1] > 0 ? sv[order] / sv[order - 1] : 0;
	r = 0;
out:
	free(U);
	free(sv);
	free(z);
	return r;
}

/* ------------------------------------------------------------------------------------------ */
/* hammer log */

char *wim_hammer_to_json(const struct wim_hammer_hit *h)
{
	char tbuf[40];
	json_t *root =
		json_pack("{s:s,s:I,s:s,s:i,s:i,s:f,s:f,s:f,s:s}", "schema", WIM_HAMMER_SCHEMA, "t_ns",
			  (json_int_t)h->t_ns, "time", wim_time_format_utc(h->t_ns, tbuf, sizeof(tbuf)),
			  "lane", h->lane, "lamella", h->lamella, "y_m", h->y_m, "force_kn", h->force_kn,
			  "duration_ms", h->duration_ms, "shape", "half-sine");
	if (!root)
		return NULL;
	char *s = json_dumps(root, JSON_COMPACT | JSON_REAL_PRECISION(10));
	json_decref(root);
	return s;
}

int wim_hammer_from_json(const char *line, size_t len, struct wim_hammer_hit *h, struct wim_diag *d)
{
	json_error_t je;
	json_t *root = json_loadb(line, len, 0, &je);
	if (!root)
		return wim_diag_set(d, -EINVAL, NULL, 0, je.column, "hammer log: %s", je.text);
	int r = -EINVAL;
	json_t *schema = json_object_get(root, "schema"), *t = json_object_get(root, "t_ns"),
	       *lane = json_object_get(root, "lane"), *lam = json_object_get(root, "lamella"),
	       *y = json_object_get(root, "y_m"), *f = json_object_get(root, "force_kn"),
	       *ms = json_object_get(root, "duration_ms"), *shape = json_object_get(root, "shape");
	if (!json_is_string(schema) || strcmp(json_string_value(schema), WIM_HAMMER_SCHEMA)) {
		wim_diag_set(d, r, NULL, 0, 0, "hammer log: not a %s record", WIM_HAMMER_SCHEMA);
		goto out;
	}
	if (!json_is_integer(t) || !json_is_integer(lane) || !json_is_integer(lam) || !json_is_number(y) ||
	    !json_is_number(f) || !json_is_number(ms)) {
		wim_diag_set(d, r, NULL, 0, 0,
			     "hammer log: t_ns, lane, lamella (integers), y_m, force_kn and duration_ms "
			     "(numbers) are required");
		goto out;
	}
	if (shape && (!json_is_string(shape) || strcmp(json_string_value(shape), "half-sine"))) {
		wim_diag_set(d, r, NULL, 0, 0, "hammer log: shape must be \"half-sine\"");
		goto out;
	}
	h->t_ns = (int64_t)json_integer_value(t);
	h->lane = (int)json_integer_value(lane);
	h->lamella = (int)json_integer_value(lam);
	h->y_m = json_number_value(y);
	h->force_kn = json_number_value(f);
	h->duration_ms = json_number_value(ms);
	if (h->lane < 1 || h->lane > 99 || h->lamella < 1 || h->lamella > WIM_MAX_LAMELLAE ||
	    !(h->y_m >= 0 && h->y_m < 100) || !(h->force_kn > 0 && h->force_kn < 1000) ||
	    !(h->duration_ms > 0 && h->duration_ms < 100)) {
		wim_diag_set(d, r, NULL, 0, 0,
			     "hammer log: implausible hit (lane %d, lamella %d of at most %d, y_m %g, "
			     "force_kn %g, duration_ms %g)",
			     h->lane, h->lamella, WIM_MAX_LAMELLAE, h->y_m, h->force_kn, h->duration_ms);
		goto out;
	}
	r = 0;
out:
	json_decref(root);
	return r;
}

void wim_hammer_force(const struct wim_hammer_hit *h, int64_t t0_ns, double rate_hz, double *f, int n)
{
	double T = h->duration_ms * 1e-3;
	for (int i = 0; i < n; i++) {
		double tau = (double)(t0_ns - h->t_ns) * 1e-9 + i / rate_hz;
		f[i] = tau >= 0 && tau < T ? h->force_kn * sin(M_PI * tau / T) : 0;
	}
}

/* ------------------------------------------------------------------------------------------ */
/* clustering across decays */

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

static int cmp_cluster_strength(const void *a, const void *b)
{
	const struct wim_mode_cluster *x = a, *y = b;
	return (x->strength < y->strength) - (x->strength > y->strength);
}

int wim_mode_cluster(const struct wim_mode_estimate *e, int n, int n_decays, double rel_tol, int min_decays,
		     struct wim_mode_cluster *ret, int max, int *ret_n)
{
	if (n < 0 || n_decays < 1 || !(rel_tol > 0))
		return -EINVAL;
	int r = -ENOMEM, m = 0;
	bool *used = calloc((size_t)n + 1, sizeof(bool));
	int *pick = malloc(sizeof(int) * (size_t)n_decays);
	double *fs = malloc(sizeof(double) * (size_t)n_decays),
	       *zs = malloc(sizeof(double) * (size_t)n_decays);
	struct wim_mode_cluster *all = malloc(sizeof(*all) * ((size_t)n + 1));
	if (!used || !pick || !fs || !zs || !all)
		goto free_work;
	for (int i = 0; i < n; i++)
		used[i] = e[i].decay < 0 || e[i].decay >= n_decays;
	for (;;) {
		int seed = -1;
		for (int i = 0; i < n; i++)
			if (!used[i] && (seed < 0 || e[i].strength > e[seed].strength))
				seed = i;
		if (seed < 0)
			break;
		double f0 = e[seed].f_hz;
		for (int d = 0; d < n_decays; d++)
			pick[d] = -1;
		for (int i = 0; i < n; i++) {
			int d = e[i].decay;
			if (used[i] || fabs(e[i].f_hz - f0) > rel_tol * f0)
				continue;
			if (pick[d] < 0 || fabs(e[i].f_hz - f0) < fabs(e[pick[d]].f_hz - f0))
				pick[d] = i;
		}
		pick[e[seed].decay] = seed;
		struct wim_mode_cluster cl = { 0 };
		int k = 0;
		double sf = 0, sf2 = 0, sz = 0, sz2 = 0;
		cl.f_min_hz = INFINITY;
		cl.f_max_hz = -INFINITY;
		for (int d = 0; d < n_decays; d++) {
			int i = pick[d];
			if (i < 0)
				continue;
			used[i] = true;
			fs[k] = e[i].f_hz;
			zs[k] = e[i].zeta;
			sf += e[i].f_hz;
			sf2 += e[i].f_hz * e[i].f_hz;
			sz += e[i].zeta;
			sz2 += e[i].zeta * e[i].zeta;
			cl.strength += e[i].strength;
			cl.aux += e[i].aux;
			cl.f_min_hz = fmin(cl.f_min_hz, e[i].f_hz);
			cl.f_max_hz = fmax(cl.f_max_hz, e[i].f_hz);
			k++;
		}
		/* the other estimates of the seed's own decays near it are the same mode split by
		 * noise: consumed so that they do not seed a ghost cluster */
		for (int i = 0; i < n; i++)
			if (!used[i] && fabs(e[i].f_hz - f0) <= 0.25 * rel_tol * f0)
				used[i] = true;
		cl.n_decays = k;
		cl.strength /= n_decays;
		cl.aux /= n_decays;
		cl.f_hz = wim_median_inplace(fs, k);
		cl.zeta = wim_median_inplace(zs, k);
		cl.f_sd_hz = k > 1 ? sqrt(fmax(0, (sf2 - sf * sf / k) / (k - 1))) : 0;
		cl.zeta_sd = k > 1 ? sqrt(fmax(0, (sz2 - sz * sz / k) / (k - 1))) : 0;
		if (k >= min_decays)
			all[m++] = cl;
	}
	qsort(all, (size_t)m, sizeof(*all), cmp_cluster_strength);
	if (m > max)
		m = max;
	memcpy(ret, all, sizeof(*all) * (size_t)m);
	*ret_n = m;
	r = 0;
free_work:
	free(used);
	free(pick);
	free(fs);
	free(zs);
	free(all);
	return r;
}

/* ------------------------------------------------------------------------------------------ */
/* reference trucks */

static void parse_truck(struct wim_yctx *y, const struct wim_ynode *n, struct wim_ref_truck *t)
{
	memset(t, 0, sizeof(*t));
	if (n->type != WIM_Y_MAP) {
		wim_y_error(y, n,
			    "a truck must be a mapping {name, axles, spacings_m, axle_loads_kn, gross_kn}");
		return;
	}
	wim_y_str(y, n, "name", true, t->name, sizeof(t->name));
	t->n_axles = (int)wim_y_int(y, n, "axles", true, 2, 2, WIM_RECORD_MAX_AXLES);
	if (y->err)
		return;
	int ns = wim_y_num_array(y, n, "spacings_m", true, t->spacing_m, t->n_axles - 1, t->n_axles - 1, 0.3,
				 30);
	int nl = wim_y_num_array(y, n, "axle_loads_kn", true, t->axle_kn, t->n_axles, t->n_axles, 0.1, 1000);
	t->gross_kn = wim_y_num(y, n, "gross_kn", true, 0, 0.1, 1e4);
	if (y->err || ns != t->n_axles - 1 || nl != t->n_axles)
		return;
	double sum = 0;
	for (int i = 0; i < t->n_axles; i++)
		sum += t->axle_kn[i];
	if (fabs(sum - t->gross_kn) > 0.005 * t->gross_kn)
		wim_y_error(y, wim_ymap_lookup(n, "gross_kn"),
			    "truck '%s': gross_kn %g is not the sum of its axle loads (%g)", t->name,
			    t->gross_kn, sum);
	wim_y_check_unused(y, n);
}

int wim_ref_trucks_load(const char *path, struct wim_ref_truck *ret, int max, int *ret_n,
			struct wim_diag *diag)
{
	struct wim_ydoc *doc;
	int r = wim_ydoc_load_file(path, &doc, diag);
	if (r)
		return r;
	struct wim_yctx y;
	wim_yctx_init(&y, doc, diag);
	const struct wim_ynode *root = wim_ydoc_root(doc);
	int n = 0;
	if (!root || root->type != WIM_Y_MAP) {
		wim_y_error(&y, root, "a loads file must be a mapping with 'trucks'");
		goto free_doc;
	}
	const struct wim_ynode *tr = wim_y_seq(&y, root, "trucks", true);
	if (tr && !y.err && (tr->n < 1 || (int)tr->n > max))
		wim_y_error(&y, tr, "1 to %d trucks expected, got %zu", max, tr->n);
	for (size_t i = 0; tr && i < tr->n && !y.err; i++) {
		parse_truck(&y, tr->items[i], &ret[n]);
		for (int k = 0; k < n && !y.err; k++)
			if (!strcmp(ret[k].name, ret[n].name))
				wim_y_error(&y, tr->items[i], "truck '%s' is listed twice", ret[n].name);
		n++;
	}
	wim_y_check_unused(&y, root);
free_doc:
	r = y.err;
	wim_ydoc_free(doc);
	if (!r)
		*ret_n = n;
	return r;
}

/* spacings that fit this much worse than the best truck's are another geometry */
#define MATCH_SAME_GEOMETRY_REL 0.02

int wim_ref_truck_match(const struct wim_ref_truck *t, int n, const struct wim_vehicle_record *r,
			double tol_rel)
{
	double dev[WIM_CAL_MAX_TRUCKS], best_dev = INFINITY;
	for (int k = 0; k < n && k < WIM_CAL_MAX_TRUCKS; k++) {
		dev[k] = INFINITY;
		if (t[k].n_axles != r->n_axles)
			continue;
		double d = 0;
		for (int i = 1; i < r->n_axles; i++)
			d = fmax(d,
				 fabs(r->axles[i].spacing_m - t[k].spacing_m[i - 1]) / t[k].spacing_m[i - 1]);
		dev[k] = d;
		best_dev = fmin(best_dev, d);
	}
	/* the same truck weighed at two loads has one geometry: among the trucks whose spacings fit
	 * as well as the best one's (within the spacing's own scatter), the nearest gross weight */
	int best = -1;
	double best_gross = INFINITY;
	for (int k = 0; k < n && k < WIM_CAL_MAX_TRUCKS; k++) {
		if (!(dev[k] < tol_rel) || dev[k] > best_dev + MATCH_SAME_GEOMETRY_REL)
			continue;
		double g = t[k].gross_kn > 0 && r->gvw_kn > 0 ? fabs(log(r->gvw_kn / t[k].gross_kn)) : 0;
		if (g < best_gross) {
			best = k;
			best_gross = g;
		}
	}
	return best;
}

/* ------------------------------------------------------------------------------------------ */
/* factor over speed */

void wim_cal_fit_opts_default(struct wim_cal_fit_opts *o)
{
	o->min_bin_passes = 3;
	o->bin_rel = 0.15;
	o->bin_min_kmh = 5.0;
	/* Runs at one target speed spread by well under this, runs at the next by 5 km/h and more:
	 * without it a bin's width could end inside a cluster (the 10 km/h runs, measured at
	 * 9.98-10.02 km/h from the load centroid, fell half into the 5 km/h bin) */
	o->bin_gap_kmh = 2.0;
	o->alpha = 0.01;
	o->min_effect = 0.005;
}

static int cmp_obs_speed(const void *a, const void *b)
{
	const struct wim_cal_obs *x = a, *y = b;
	return (x->speed_kmh > y->speed_kmh) - (x->speed_kmh < y->speed_kmh);
}

struct bin {
	int lo, hi; /* [lo, hi) of the sorted observations */
};

static double bin_mean_speed(const struct wim_cal_obs *o, const struct bin *b)
{
	double s = 0;
	for (int i = b->lo; i < b->hi; i++)
		s += o[i].speed_kmh;
	return s / (b->hi - b->lo);
}

static void merge_bin(struct bin *b, int *nb, int i, int with)
{
	int a = i < with ? i : with;
	b[a].lo = b[i].lo < b[with].lo ? b[i].lo : b[with].lo;
	b[a].hi = b[i].hi > b[with].hi ? b[i].hi : b[with].hi;
	for (int k = a + 1; k + 1 < *nb; k++)
		b[k] = b[k + 1];
	(*nb)--;
}

int wim_cal_fit_factor(const struct wim_cal_obs *obs, int n, const struct wim_cal_fit_opts *opts,
		       struct wim_cal_fit *ret)
{
	struct wim_cal_fit_opts dflt;
	if (!opts) {
		wim_cal_fit_opts_default(&dflt);
		opts = &dflt;
	}
	if (n < 2)
		return -EINVAL;
	struct wim_cal_obs *o = malloc(sizeof(*o) * (size_t)n);
	struct bin *b = malloc(sizeof(*b) * (size_t)n);
	double *v = malloc(sizeof(double) * (size_t)n);
	int r = -ENOMEM;
	if (!o || !b || !v)
		goto free_work;
	memcpy(o, obs, sizeof(*o) * (size_t)n);
	qsort(o, (size_t)n, sizeof(*o), cmp_obs_speed);
	struct wim_cal_fit f;
	memset(&f, 0, sizeof(f));
	f.n_obs = n;
	for (int i = 0; i < n; i++)
		v[i] = o[i].ratio;
	wim_mean_sd(v, n, &f.factor, &f.factor_sd);
	f.min_speed_kmh = o[0].speed_kmh;
	f.max_speed_kmh = o[n - 1].speed_kmh;
	/* bins of passes driven at about the same speed */
	int nb = 0;
	for (int i = 0; i < n;) {
		double v0 = o[i].speed_kmh, w = fmax(opts->bin_min_kmh, opts->bin_rel * v0);
		int j = i;
		while (j < n && o[j].speed_kmh <= v0 + w &&
		       (j == i || o[j].speed_kmh - o[j - 1].speed_kmh <= opts->bin_gap_kmh))
			j++;
		b[nb++] = (struct bin){ i, j };
		i = j;
	}
	/* too few passes in a bin: merge with the neighbour closest in speed; too many bins for
	 * the calibration points: merge the closest pair */
	for (;;) {
		int worst = -1;
		for (int i = 0; i < nb; i++)
			if (b[i].hi - b[i].lo < opts->min_bin_passes &&
			    (worst < 0 || b[i].hi - b[i].lo < b[worst].hi - b[worst].lo))
				worst = i;
		if (nb > 1 && worst >= 0) {
			double s = bin_mean_speed(o, &b[worst]);
			int with = worst == 0 ? 1 : worst == nb - 1 ? nb - 2 : -1;
			if (with < 0)
				with = fabs(bin_mean_speed(o, &b[worst - 1]) - s) <=
						       fabs(bin_mean_speed(o, &b[worst + 1]) - s)
					       ? worst - 1
					       : worst + 1;
			merge_bin(b, &nb, worst, with);
			continue;
		}
		if (nb > WIM_CFG_MAX_CAL_POINTS) {
			int best = 0;
			double gap = INFINITY;
			for (int i = 0; i + 1 < nb; i++) {
				double g = bin_mean_speed(o, &b[i + 1]) - bin_mean_speed(o, &b[i]);
				if (g < gap) {
					gap = g;
					best = i;
				}
			}
			merge_bin(b, &nb, best, best + 1);
			continue;
		}
		break;
	}
	f.n_bins = nb;
	double ssb = 0, ssw = 0, max_dev = 0;
	for (int k = 0; k < nb; k++) {
		int cnt = b[k].hi - b[k].lo;
		f.bin_n[k] = cnt;
		f.bin_speed_kmh[k] = bin_mean_speed(o, &b[k]);
		wim_mean_sd(v + b[k].lo, cnt, &f.bin_factor[k], &f.bin_sd[k]);
		ssb += cnt * (f.bin_factor[k] - f.factor) * (f.bin_factor[k] - f.factor);
		for (int i = b[k].lo; i < b[k].hi; i++)
			ssw += (v[i] - f.bin_factor[k]) * (v[i] - f.bin_factor[k]);
		max_dev = fmax(max_dev, fabs(f.bin_factor[k] - f.factor));
	}
	f.p_value = 1.0;
	if (nb >= 2 && n > nb) {
		double d1 = nb - 1, d2 = n - nb;
		if (ssw > 0) {
			f.f_stat = (ssb / d1) / (ssw / d2);
			f.p_value = wim_f_sf(f.f_stat, d1, d2);
		} else {
			f.f_stat = ssb > 0 ? INFINITY : 0;
			f.p_value = ssb > 0 ? 0 : 1;
		}
	}
	f.piecewise = nb >= 2 && f.p_value < opts->alpha && max_dev >= opts->min_effect;
	*ret = f;
	r = 0;
free_work:
	free(o);
	free(b);
	free(v);
	return r;
}

void wim_cal_fit_apply(const struct wim_cal_fit *f, struct wim_calibration_cfg *cal)
{
	cal->factor = f->factor;
	cal->n_points = 0;
	if (f->piecewise)
		for (int k = 0; k < f->n_bins && k < WIM_CFG_MAX_CAL_POINTS; k++) {
			cal->speed_kmh[k] = f->bin_speed_kmh[k];
			cal->factor_at[k] = f->bin_factor[k];
			cal->n_points++;
		}
	cal->min_speed_kmh = f->min_speed_kmh;
	cal->max_speed_kmh = f->max_speed_kmh;
}

static double piecewise(const double *x, const double *y, int n, double at)
{
	if (at <= x[0])
		return y[0];
	for (int i = 1; i < n; i++)
		if (at <= x[i])
			return y[i - 1] + (at - x[i - 1]) / (x[i] - x[i - 1]) * (y[i] - y[i - 1]);
	return y[n - 1];
}

double wim_speed_factor(const struct wim_calibration_cfg *c, double raw_kmh)
{
	if (c->n_speed_points > 0)
		return piecewise(c->speed_pt_kmh, c->speed_factor_at, c->n_speed_points, raw_kmh);
	return c->speed_factor > 0 ? c->speed_factor : 1.0;
}

double wim_level_factor(const struct wim_calibration_cfg *c, double fit_kmh)
{
	if (c->n_level_points > 0)
		return piecewise(c->level_pt_kmh, c->level_factor_at, c->n_level_points, fit_kmh);
	return c->level_factor > 0 ? c->level_factor : 1.0;
}

double wim_calibration_factor(const struct wim_calibration_cfg *c, double v_kmh)
{
	if (c->n_points == 0)
		return c->factor > 0 ? c->factor : 1.0;
	if (v_kmh <= c->speed_kmh[0])
		return c->factor_at[0];
	for (int i = 1; i < c->n_points; i++)
		if (v_kmh <= c->speed_kmh[i]) {
			double u = (v_kmh - c->speed_kmh[i - 1]) / (c->speed_kmh[i] - c->speed_kmh[i - 1]);
			return c->factor_at[i - 1] + u * (c->factor_at[i] - c->factor_at[i - 1]);
		}
	return c->factor_at[c->n_points - 1];
}

/* ------------------------------------------------------------------------------------------ */
/* heavy-vehicle term */

/* the F-test level and the smallest effect over the speed range for the factor's slope */
#define HEAVY_SLOPE_ALPHA 0.01
#define HEAVY_SLOPE_MIN_EFFECT 0.005

/* Least squares of the heavy term with (np 4) or without (np 3) the factor's slope; x in the
 * scaled units of the columns (speed in 100 km/h), ret_rss the residual sum of squares. */
static int heavy_lstsq(const struct wim_heavy_obs *o, int n, int np, double *A, double *b, double *x,
		       double *ret_rss)
{
	for (int i = 0; i < n; i++) {
		double u = o[i].speed_kmh / 100.0;
		double *row = A + (size_t)np * i;
		row[0] = o[i].measured_kn;
		row[1] = u;
		row[2] = u * u;
		if (np == 4)
			row[3] = u * o[i].measured_kn;
		b[i] = o[i].static_kn;
	}
	int r = wim_la_lstsq(n, np, A, b, x);
	if (r)
		return r;
	double rss = 0;
	for (int i = 0; i < n; i++) {
		double u = o[i].speed_kmh / 100.0;
		double m = x[0] * o[i].measured_kn + x[1] * u + x[2] * u * u;
		if (np == 4)
			m += x[3] * u * o[i].measured_kn;
		rss += (o[i].static_kn - m) * (o[i].static_kn - m);
	}
	*ret_rss = rss;
	return 0;
}

int wim_cal_fit_heavy(const struct wim_heavy_obs *o, int n, bool two_loads, struct wim_heavy_fit *ret)
{
	if (n < 5)
		return -EINVAL;
	double vmin = INFINITY, vmax = -INFINITY;
	for (int i = 0; i < n; i++) {
		vmin = fmin(vmin, o[i].speed_kmh);
		vmax = fmax(vmax, o[i].speed_kmh);
	}
	if (!(vmax - vmin >= 20))
		return -EDOM;
	double *A = malloc(sizeof(double) * 4 * (size_t)n), *b = malloc(sizeof(double) * (size_t)n);
	int r = -ENOMEM;
	if (!A || !b)
		goto free_work;
	double x3[3], x4[4], rss3, rss4;
	if ((r = heavy_lstsq(o, n, 3, A, b, x3, &rss3)) || (r = heavy_lstsq(o, n, 4, A, b, x4, &rss4)))
		goto free_work;
	struct wim_heavy_fit f = { .p_factor_speed = 1.0 };
	if (two_loads && rss4 > 0 && rss3 > rss4) {
		double fs = (rss3 - rss4) / (rss4 / (n - 4));
		f.p_factor_speed = wim_f_sf(fs, 1, n - 4);
	}
	double slope = x4[3] / 100.0;
	f.factor_over_speed =
		f.p_factor_speed < HEAVY_SLOPE_ALPHA && fabs(slope) * (vmax - vmin) >= HEAVY_SLOPE_MIN_EFFECT;
	const double *x = f.factor_over_speed ? x4 : x3;
	f.factor = x[0];
	f.factor_per_kmh = f.factor_over_speed ? slope : 0;
	f.kn_per_kmh = x[1] / 100.0;
	f.kn_per_kmh2 = x[2] / 1e4;
	f.n_obs = n;
	f.min_speed_kmh = vmin;
	f.max_speed_kmh = vmax;
	int np = f.factor_over_speed ? 4 : 3;
	f.resid_sd_kn = sqrt((f.factor_over_speed ? rss4 : rss3) / (n - np));
	*ret = f;
free_work:
	free(A);
	free(b);
	return r;
}

double wim_heavy_offset_kn(const struct wim_calibration_cfg *c, double speed_kmh)
{
	if (!c->has_heavy)
		return 0;
	/* held beyond the calibrated range, like the factors: a quadratic extrapolates badly */
	double v = speed_kmh;
	if (c->max_speed_kmh > c->min_speed_kmh)
		v = fmin(fmax(v, c->min_speed_kmh), c->max_speed_kmh);
	return c->heavy_kn_per_kmh * v + c->heavy_kn_per_kmh2 * v * v;
}

double wim_heavy_offset_max_kn(const struct wim_calibration_cfg *c, double *ret_at_kmh)
{
	/* |c1 v + c2 v²| is largest at an end of the range or at the parabola's vertex */
	double cand[3] = { c->min_speed_kmh, c->max_speed_kmh, c->min_speed_kmh };
	if (c->heavy_kn_per_kmh2 != 0) {
		double vx = -c->heavy_kn_per_kmh / (2 * c->heavy_kn_per_kmh2);
		if (vx > c->min_speed_kmh && vx < c->max_speed_kmh)
			cand[2] = vx;
	}
	double best = 0, at = c->min_speed_kmh;
	for (int i = 0; i < 3; i++) {
		double v = cand[i], off = fabs(c->heavy_kn_per_kmh * v + c->heavy_kn_per_kmh2 * v * v);
		if (off > best) {
			best = off;
			at = v;
		}
	}
	if (ret_at_kmh)
		*ret_at_kmh = at;
	return best;
}

double wim_heavy_factor_extreme(const struct wim_calibration_cfg *c, double *ret_at_kmh)
{
	double best = 0, at = c->min_speed_kmh, worst = -1;
	for (int e = 0; e < 2; e++) {
		double v = e ? c->max_speed_kmh : c->min_speed_kmh;
		double f = c->heavy_factor + c->heavy_factor_per_kmh * v;
		double dist = f > 0 ? fabs(log(f)) : INFINITY;
		if (e == 0 || !(dist <= worst)) {
			best = f;
			at = v;
			worst = dist;
		}
	}
	if (ret_at_kmh)
		*ret_at_kmh = at;
	return best;
}

double wim_heavy_load_kn(const struct wim_calibration_cfg *c, double load_uncal_kn, double speed_kmh)
{
	if (!c->has_heavy)
		return load_uncal_kn * wim_calibration_factor(c, speed_kmh);
	double v = speed_kmh;
	if (c->max_speed_kmh > c->min_speed_kmh)
		v = fmin(fmax(v, c->min_speed_kmh), c->max_speed_kmh);
	return (c->heavy_factor + c->heavy_factor_per_kmh * v) * load_uncal_kn +
	       wim_heavy_offset_kn(c, speed_kmh);
}

/* ------------------------------------------------------------------------------------------ */
/* statistics */

/* continued fraction of the incomplete beta function (modified Lentz) */
static double betacf(double a, double b, double x)
{
	const double eps = 1e-15, tiny = 1e-300;
	double qab = a + b, qap = a + 1, qam = a - 1, c = 1, d = 1 - qab * x / qap;
	if (fabs(d) < tiny)
		d = tiny;
	d = 1 / d;
	double h = d;
	for (int m = 1; m <= 500; m++) {
		int m2 = 2 * m;
		double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
		d = 1 + aa * d;
		d = fabs(d) < tiny ? tiny : d;
		c = 1 + aa / c;
		c = fabs(c) < tiny ? tiny : c;
		d = 1 / d;
		h *= d * c;
		aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
		d = 1 + aa * d;
		d = fabs(d) < tiny ? tiny : d;
		c = 1 + aa / c;
		c = fabs(c) < tiny ? tiny : c;
		d = 1 / d;
		double del = d * c;
		h *= del;
		if (fabs(del - 1) < eps)
			break;
	}
	return h;
}

static double lgam(double x)
{
	int sign; /* lgamma() would write the global signgam */
	return lgamma_r(x, &sign);
}

double wim_betainc(double a, double b, double x)
{
	if (!(x > 0))
		return 0;
	if (x >= 1)
		return 1;
	double bt = exp(lgam(a + b) - lgam(a) - lgam(b) + a * log(x) + b * log1p(-x));
	if (x < (a + 1) / (a + b + 2))
		return bt * betacf(a, b, x) / a;
	return 1 - bt * betacf(b, a, 1 - x) / b;
}

double wim_f_sf(double f, double d1, double d2)
{
	if (!(f > 0))
		return 1;
	if (isinf(f))
		return 0;
	return wim_betainc(0.5 * d2, 0.5 * d1, d2 / (d2 + d1 * f));
}

double wim_t_sf2(double t, double dof)
{
	if (!isfinite(t))
		return 0;
	return wim_betainc(0.5 * dof, 0.5, dof / (dof + t * t));
}

double wim_median_inplace(double *v, int n)
{
	if (n <= 0)
		return 0;
	qsort(v, (size_t)n, sizeof(double), cmp_double);
	return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void wim_mean_sd(const double *v, int n, double *ret_mean, double *ret_sd)
{
	double s = 0, s2 = 0;
	for (int i = 0; i < n; i++)
		s += v[i];
	double m = n > 0 ? s / n : 0;
	for (int i = 0; i < n; i++)
		s2 += (v[i] - m) * (v[i] - m);
	*ret_mean = m;
	*ret_sd = n > 1 ? sqrt(s2 / (n - 1)) : 0;
}
