/* response.c: the joint response model (bearing forces from the lamellae's tyre loads times
 * s^0..s^4 of their places), its identification from hammer hits by least squares, and the
 * response file (wim/response.h); its inverse is in deconv.c. */
#include "wim/response.h"

#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wim/linalg.h"

int wim_response_init(struct wim_response *r, int n_out, int n_lamellae, double rate_hz,
		      const struct wim_resp_mode *modes, int n_modes)
{
	memset(r, 0, sizeof(*r));
	if (n_out < 1 || n_out > WIM_RESP_MAX_OUT || n_lamellae < 1 || n_lamellae > WIM_MAX_LAMELLAE ||
	    n_modes < 0 || n_modes > WIM_RESP_MAX_MODES || !(rate_hz > 0))
		return -EINVAL;
	for (int k = 0; k < n_modes; k++)
		if (!(modes[k].f_hz > 0) || !(modes[k].f_hz < rate_hz / 2) || !(modes[k].zeta > 0) ||
		    !(modes[k].zeta < 1))
			return -EINVAL;
	r->n_out = n_out;
	r->n_lamellae = n_lamellae;
	r->n_modes = n_modes;
	r->rate_hz = rate_hz;
	if (n_modes)
		memcpy(r->modes, modes, sizeof(*modes) * (size_t)n_modes);
	size_t nc = (size_t)n_out * (size_t)wim_response_n_in(r) * (size_t)wim_response_per_input(r);
	r->coef = calloc(nc, sizeof(double));
	return r->coef ? 0 : -ENOMEM;
}

void wim_response_free(struct wim_response *r)
{
	free(r->coef);
	r->coef = NULL;
}

void wim_response_section(const struct wim_response *r, int k, double *ret_a1, double *ret_a2)
{
	const struct wim_resp_mode *m = &r->modes[k];
	double w = 2 * M_PI * m->f_hz, sg = m->zeta * w, wd = w * sqrt(1 - m->zeta * m->zeta);
	double q = exp(-sg / r->rate_hz);
	*ret_a1 = -2 * q * cos(wd / r->rate_hz);
	*ret_a2 = q * q;
}

/* x's regressor series: x itself, then per mode its section's state now and one sample ago
 * (phi[c · n + i], c < 1 + 2·n_modes) */
static void regressor_series(const struct wim_response *r, const double *x, int n, double *phi)
{
	memcpy(phi, x, sizeof(double) * (size_t)n);
	for (int k = 0; k < r->n_modes; k++) {
		double a1, a2;
		wim_response_section(r, k, &a1, &a2);
		double *s0 = phi + (size_t)(1 + 2 * k) * n, *s1 = s0 + n, p1 = 0, p2 = 0;
		for (int i = 0; i < n; i++) {
			double v = WIM_RESP_SECTION_GAIN * x[i] - a1 * p1 - a2 * p2;
			s1[i] = p1;
			s0[i] = v;
			p2 = p1;
			p1 = v;
		}
	}
}

void wim_response_impulses(const struct wim_response *r, int n, double *ret)
{
	int ni = wim_response_n_in(r), per = wim_response_per_input(r);
	double *phi = malloc(sizeof(double) * (size_t)per * n), *x = calloc((size_t)n, sizeof(double));
	if (!phi || !x) {
		free(phi);
		free(x);
		memset(ret, 0, sizeof(double) * (size_t)r->n_out * ni * n);
		return;
	}
	x[0] = 1;
	regressor_series(r, x, n, phi);
	for (int o = 0; o < r->n_out; o++)
		for (int in = 0; in < ni; in++) {
			const double *b = r->coef + ((size_t)o * ni + in) * per;
			double *h = ret + ((size_t)o * ni + in) * n;
			for (int i = 0; i < n; i++) {
				double acc = 0;
				for (int c = 0; c < per; c++)
					acc += b[c] * phi[(size_t)c * n + i];
				h[i] = acc;
			}
		}
	free(phi);
	free(x);
}

void wim_response_apply(const struct wim_response *r, const double *u, int n, double *y)
{
	int ni = wim_response_n_in(r), per = wim_response_per_input(r);
	double *phi = malloc(sizeof(double) * (size_t)per * n);
	memset(y, 0, sizeof(double) * (size_t)r->n_out * n);
	if (!phi)
		return;
	for (int in = 0; in < ni; in++) {
		regressor_series(r, u + (size_t)in * n, n, phi);
		for (int o = 0; o < r->n_out; o++) {
			const double *b = r->coef + ((size_t)o * ni + in) * per;
			for (int c = 0; c < per; c++)
				if (b[c] != 0)
					for (int i = 0; i < n; i++)
						y[(size_t)o * n + i] += b[c] * phi[(size_t)c * n + i];
		}
	}
	free(phi);
}

/* ---- identification ---- */

struct wim_response_fit {
	struct wim_response model; /* its modes (coef not used) */
	int n_out, n_lam, per, dim; /* dim: unknowns per lamella and output, 5·per */
	double *N; /* per lamella the dim × dim normal matrix (the same for every output) */
	double *rhs; /* per lamella dim × n_out */
	/* per lamella: the distinct places hit, up to the WIM_RESP_POWERS the solve needs */
	int n_places[WIM_MAX_LAMELLAE];
	double places[WIM_MAX_LAMELLAE][WIM_RESP_POWERS];
	int cap_n;
	double *phi; /* per × cap_n */
	double *gram, *cross;
};

int wim_response_fit_create(const struct wim_response *r, struct wim_response_fit **ret)
{
	struct wim_response_fit *f = calloc(1, sizeof(*f));
	if (!f)
		return -ENOMEM;
	f->model = *r;
	f->model.coef = NULL;
	f->n_out = r->n_out;
	f->n_lam = r->n_lamellae;
	f->per = wim_response_per_input(r);
	f->dim = WIM_RESP_POWERS * f->per;
	size_t nn = (size_t)f->dim * f->dim;
	f->N = calloc(nn * f->n_lam, sizeof(double));
	f->rhs = calloc((size_t)f->dim * f->n_out * f->n_lam, sizeof(double));
	f->gram = malloc(sizeof(double) * (size_t)f->per * f->per);
	f->cross = malloc(sizeof(double) * (size_t)f->per * f->n_out);
	if (!f->N || !f->rhs || !f->gram || !f->cross) {
		wim_response_fit_free(f);
		return -ENOMEM;
	}
	*ret = f;
	return 0;
}

void wim_response_fit_free(struct wim_response_fit *f)
{
	if (!f)
		return;
	free(f->N);
	free(f->rhs);
	free(f->phi);
	free(f->gram);
	free(f->cross);
	free(f);
}

int wim_response_fit_add_hit(struct wim_response_fit *f, int lamella, double s, const double *force_n, int n,
			     const double *y)
{
	if (lamella < 0 || lamella >= f->n_lam || n < 3 || !isfinite(s))
		return -EINVAL;
	int per = f->per, no = f->n_out, dim = f->dim;
	if (n > f->cap_n) {
		double *np = realloc(f->phi, sizeof(double) * (size_t)per * n);
		if (!np)
			return -ENOMEM;
		f->phi = np;
		f->cap_n = n;
	}
	regressor_series(&f->model, force_n, n, f->phi);
	for (int c = 0; c < per; c++) {
		const double *a = f->phi + (size_t)c * n;
		for (int c2 = c; c2 < per; c2++) {
			const double *b = f->phi + (size_t)c2 * n;
			double acc = 0;
			for (int i = 0; i < n; i++)
				acc += a[i] * b[i];
			f->gram[c * per + c2] = f->gram[c2 * per + c] = acc;
		}
		for (int o = 0; o < no; o++) {
			const double *yo = y + (size_t)o * n;
			double acc = 0;
			for (int i = 0; i < n; i++)
				acc += a[i] * yo[i];
			f->cross[c * no + o] = acc;
		}
	}
	/* the inputs (lamella, e) are s^e · f: unknown (e, c) at e·per + c of the lamella's block */
	double se[2 * WIM_RESP_POWERS - 1];
	se[0] = 1;
	for (int e = 1; e < 2 * WIM_RESP_POWERS - 1; e++)
		se[e] = se[e - 1] * s;
	double *N = f->N + (size_t)lamella * dim * dim, *rhs = f->rhs + (size_t)lamella * dim * no;
	for (int e = 0; e < WIM_RESP_POWERS; e++)
		for (int c = 0; c < per; c++) {
			int row = e * per + c;
			for (int e2 = 0; e2 < WIM_RESP_POWERS; e2++)
				for (int c2 = 0; c2 < per; c2++)
					N[(size_t)row * dim + e2 * per + c2] +=
						se[e + e2] * f->gram[c * per + c2];
			for (int o = 0; o < no; o++)
				rhs[(size_t)row * no + o] += se[e] * f->cross[c * no + o];
		}
	int *np = &f->n_places[lamella], k = 0;
	double *pl = f->places[lamella];
	while (k < *np && fabs(pl[k] - s) > 1e-3)
		k++;
	if (k == *np && *np < WIM_RESP_POWERS)
		pl[(*np)++] = s;
	return 0;
}

int wim_response_fit_solve(struct wim_response_fit *f, struct wim_response *r, int *ret_rank)
{
	int per = f->per, no = f->n_out, dim = f->dim, ni = WIM_RESP_POWERS * f->n_lam, rank = 0;
	if (r->n_out != no || r->n_lamellae != f->n_lam || wim_response_per_input(r) != per)
		return -EINVAL;
	for (int j = 0; j < f->n_lam; j++)
		if (f->n_places[j] < WIM_RESP_POWERS)
			return -EDOM;
	double *w = malloc(sizeof(double) * (size_t)dim), *V = malloc(sizeof(double) * (size_t)dim * dim),
	       *Id = calloc((size_t)dim * dim, sizeof(double)),
	       *t = malloc(sizeof(double) * (size_t)dim * no);
	int e = -ENOMEM;
	if (!w || !V || !Id || !t)
		goto out;
	for (int i = 0; i < dim; i++)
		Id[(size_t)i * dim + i] = 1;
	for (int j = 0; j < f->n_lam; j++) {
		const double *N = f->N + (size_t)j * dim * dim, *rhs = f->rhs + (size_t)j * dim * no;
		/* the minimum-norm least squares through the eigenvalues: those below 1e-12 of the
		 * largest are left out (inputs the hits did not excite, near-repeated poles) */
		if ((e = wim_la_sym_eig(dim, N, Id, w, V)))
			goto out;
		double wmax = w[dim - 1], floor = 1e-12 * wmax;
		memset(t, 0, sizeof(double) * (size_t)dim * no);
		for (int q = 0; q < dim; q++) {
			if (!(w[q] > floor))
				continue;
			rank++;
			for (int o = 0; o < no; o++) {
				double proj = 0;
				for (int i = 0; i < dim; i++)
					proj += V[(size_t)i * dim + q] * rhs[(size_t)i * no + o];
				proj /= w[q];
				for (int i = 0; i < dim; i++)
					t[(size_t)i * no + o] += V[(size_t)i * dim + q] * proj;
			}
		}
		for (int o = 0; o < no; o++)
			for (int ee = 0; ee < WIM_RESP_POWERS; ee++)
				for (int c = 0; c < per; c++)
					r->coef[((size_t)o * ni + j * WIM_RESP_POWERS + ee) * per + c] =
						t[(size_t)(ee * per + c) * no + o];
	}
	if (ret_rank)
		*ret_rank = rank;
	e = 0;
out:
	free(w);
	free(V);
	free(Id);
	free(t);
	return e;
}

/* ---- the response file ---- */

char *wim_response_to_json(const struct wim_response *r, const struct wim_response_info *info)
{
	json_t *modes = json_array(), *coef = json_array();
	for (int k = 0; k < r->n_modes; k++)
		json_array_append_new(
			modes, json_pack("{s:f,s:f}", "f_hz", r->modes[k].f_hz, "zeta", r->modes[k].zeta));
	size_t nc = (size_t)r->n_out * wim_response_n_in(r) * wim_response_per_input(r);
	for (size_t i = 0; i < nc; i++)
		json_array_append_new(coef, json_real(r->coef[i]));
	json_t *root =
		json_pack("{s:s,s:i,s:f,s:f,s:i,s:i,s:i,s:f,s:o,s:o}", "schema", WIM_RESPONSE_SCHEMA, "lane",
			  info->lane, "rate_hz", r->rate_hz, "segment_length_m", info->segment_length_m,
			  "n_bearings", r->n_out, "n_lamellae", r->n_lamellae, "n_hits", info->n_hits,
			  "residual_rel", info->residual_rel, "modes", modes, "coef", coef);
	if (!root)
		return NULL;
	char *s = json_dumps(root, JSON_COMPACT | JSON_REAL_PRECISION(12));
	json_decref(root);
	return s;
}

int wim_response_from_json(const char *line, size_t len, struct wim_response *r,
			   struct wim_response_info *info, struct wim_diag *d)
{
	memset(r, 0, sizeof(*r));
	memset(info, 0, sizeof(*info));
	json_error_t je;
	json_t *root = json_loadb(line, len, 0, &je);
	if (!root)
		return wim_diag_set(d, -EINVAL, NULL, 0, je.column, "response: %s", je.text);
	int e = -EINVAL;
	json_t *schema = json_object_get(root, "schema"), *modes = json_object_get(root, "modes"),
	       *coef = json_object_get(root, "coef");
	if (!json_is_string(schema) || strcmp(json_string_value(schema), WIM_RESPONSE_SCHEMA) ||
	    !json_is_array(modes) || !json_is_array(coef)) {
		wim_diag_set(d, e, NULL, 0, 0, "response: not a %s line (schema, modes and coef)",
			     WIM_RESPONSE_SCHEMA);
		goto out;
	}
	struct wim_resp_mode m[WIM_RESP_MAX_MODES];
	int nm = (int)json_array_size(modes);
	if (nm > WIM_RESP_MAX_MODES) {
		wim_diag_set(d, e, NULL, 0, 0, "response: %d modes, at most %d", nm, WIM_RESP_MAX_MODES);
		goto out;
	}
	for (int k = 0; k < nm; k++) {
		json_t *mk = json_array_get(modes, (size_t)k);
		m[k].f_hz = json_number_value(json_object_get(mk, "f_hz"));
		m[k].zeta = json_number_value(json_object_get(mk, "zeta"));
	}
	info->lane = (int)json_integer_value(json_object_get(root, "lane"));
	info->segment_length_m = json_number_value(json_object_get(root, "segment_length_m"));
	info->n_hits = (int)json_integer_value(json_object_get(root, "n_hits"));
	info->residual_rel = json_number_value(json_object_get(root, "residual_rel"));
	int no = (int)json_integer_value(json_object_get(root, "n_bearings")),
	    nl = (int)json_integer_value(json_object_get(root, "n_lamellae"));
	double rate = json_number_value(json_object_get(root, "rate_hz"));
	if (info->lane < 1 || !(info->segment_length_m > 0) || wim_response_init(r, no, nl, rate, m, nm)) {
		wim_diag_set(d, e, NULL, 0, 0,
			     "response: implausible model (lane %d, segment %g m, %d bearings, %d lamellae, "
			     "%g Hz, or a mode not stable below Nyquist)",
			     info->lane, info->segment_length_m, no, nl, rate);
		goto out;
	}
	size_t nc = (size_t)no * wim_response_n_in(r) * wim_response_per_input(r);
	if (json_array_size(coef) != nc) {
		wim_diag_set(d, e, NULL, 0, 0, "response: %zu coefficients, %zu expected",
			     json_array_size(coef), nc);
		goto out;
	}
	for (size_t i = 0; i < nc; i++) {
		json_t *c = json_array_get(coef, i);
		if (!json_is_number(c) || !isfinite(json_number_value(c))) {
			wim_diag_set(d, e, NULL, 0, 0, "response: coefficient %zu is not a finite number", i);
			goto out;
		}
		r->coef[i] = json_number_value(c);
	}
	e = 0;
out:
	if (e)
		wim_response_free(r);
	json_decref(root);
	return e;
}

int wim_response_read_file(const char *path, int lane, struct wim_response *r, struct wim_response_info *info,
			   struct wim_diag *d)
{
	memset(r, 0, sizeof(*r));
	FILE *f = fopen(path, "r");
	if (!f)
		return wim_diag_set(d, -errno, path, 0, 0, "%s", strerror(errno));
	char *line = NULL;
	size_t cap = 0;
	ssize_t len;
	int lineno = 0, e = -ENOENT;
	while (e == -ENOENT && (len = getline(&line, &cap, f)) > 0) {
		lineno++;
		if (len <= 1)
			continue;
		struct wim_diag ld = { 0 };
		if (wim_response_from_json(line, (size_t)len, r, info, &ld)) {
			e = wim_diag_set(d, -EINVAL, path, lineno, ld.column, "%s", ld.msg);
			break;
		}
		if (info->lane == lane)
			e = 0;
		else
			wim_response_free(r);
	}
	free(line);
	fclose(f);
	return e;
}
