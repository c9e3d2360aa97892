/* vehicle.c: vehicle data files (parse and plausibility checks), the planar multi-body models
 * of seed 001 (bodies with hub and pitch, axles with hop, king-pin constraints by index
 * reduction with Baumgarte stabilisation), their modes and state space, and the dispatch to
 * the 17-DOF truck in vehicle17.c.
 *
 * Sign conventions of the planar model. Coordinates are absolute heights (m, up) and pitch
 * angles (rad, nose up) measured from the configuration in which every spring is unstressed
 * and the road is at 0; the static equilibrium is therefore a displaced state, found by a
 * linear solve. Suspension i of axle A on body b at x (ahead of b's CG):
 *   u = z_A − (z_b + x·β_b)   compression (m), positive when axle and body approach,
 *   v = du/dt                 compression velocity: v ≥ 0 compression, v < 0 rebound,
 *   F = k·u + F_D(v)          pushes the body up at x and the axle down (eq. 2),
 *   F_D = d0·v/(1 + p_C·v) for v ≥ 0,  d0·v/(1 − p_R·v) for v < 0.
 * With p_R > p_C the rebound branch saturates earlier (at d0/p_R) than compression (d0/p_C),
 * as eq. 2 is written. p_C = p_R = 0 selects a linear damper (used for linear checks).
 * Tyre of axle A: F_S = k_T·(z_R − z_A), 0 when negative (the tyre lifts off), and the force
 * on the axle is the lagged F_D with T_D·dF_D/dt = F_S − F_D (eq. 3), or F_S itself for
 * T_D = 0. z_R is the mean of the left and right road heights; F_D is split equally over the
 * left and right wheel.
 * Couplings g = z_a + x_a·β_a − z_b − x_b·β_b = 0 enter as M·y'' = q + Gᵀλ with
 * G·y'' = −2ζω·G·y' − ω²·G·y (index reduction plus Baumgarte, ω = 2π·f_C); M and G are
 * constant, so the KKT matrix is inverted once at create and a step is matrix-vector work.
 * λ is the force on body a at the coupling (negative: body b rests on it).
 * Modes and state space eliminate the constraints exactly (z_b expressed by the coupling,
 * a null-space basis of G), so they carry no Baumgarte dynamics. */
#include "vehicle_internal.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wim/linalg.h"

/* ---------------------------------------------------------------------------------------- */
/* parameter files                                                                          */

static const char *const model_words[] = { "planar", "17dof", NULL };
static const char *const tls_words[] = { "nk",	"Krad", "Pkw",	      "Lfw", "PkwA",
					 "Lkw", "LkwA", "Sattel-Kfz", "Bus", NULL };
static const char *const tls5_words[] = { "nk", "Pkw-group", "PkwA", "Lkw", "LkwA", "Bus", NULL };
/* TLS 8+1 class -> its TLS 5+1 group (same order as tls_words) */
static const char *const tls_to_tls5[] = { "nk",  "Pkw-group", "Pkw-group", "Pkw-group", "PkwA",
					   "Lkw", "LkwA",      "LkwA",	    "Bus" };

#define BIG 1e12

static void parse_body(struct wim_yctx *c, const struct wim_ynode *n, bool is17,
		       struct wim_veh_body_params *b)
{
	wim_y_str(c, n, "name", true, b->name, sizeof(b->name));
	b->mass_kg = wim_y_num(c, n, "mass_kg", true, 0, -BIG, BIG);
	b->pitch_inertia_kgm2 = wim_y_num(c, n, "pitch_inertia_kgm2", true, 0, -BIG, BIG);
	b->roll_inertia_kgm2 = wim_y_num(c, n, "roll_inertia_kgm2", is17, 0, -BIG, BIG);
	b->yaw_inertia_kgm2 = wim_y_num(c, n, "yaw_inertia_kgm2", is17, 0, -BIG, BIG);
	b->h1_m = wim_y_num(c, n, "h1_m", is17, 0, -10, 10);
	b->h2_m = wim_y_num(c, n, "h2_m", false, 0, -10, 10);
	b->x_cg_m = wim_y_num(c, n, "x_cg_m", false, 0, -100, 100);
	const struct wim_ynode *pl = wim_y_map(c, n, "payload", false);
	if (pl) {
		b->payload_min_kg = wim_y_num(c, pl, "min_kg", true, 0, -BIG, BIG);
		b->payload_max_kg = wim_y_num(c, pl, "max_kg", true, 0, -BIG, BIG);
		b->payload_x_m = wim_y_num(c, pl, "x_m", true, 0, -100, 100);
		wim_y_check_unused(c, pl);
	}
	wim_y_check_unused(c, n);
}

static void parse_axle(struct wim_yctx *c, const struct wim_ynode *n, bool is17,
		       struct wim_veh_axle_params *a)
{
	a->body = (int)wim_y_int(c, n, "body", false, 0, 0, WIM_VEH_MAX_BODIES - 1);
	a->x_m = wim_y_num(c, n, "x_m", true, 0, -100, 100);
	a->mass_kg = wim_y_num(c, n, "mass_kg", true, 0, -BIG, BIG);
	const struct wim_ynode *s = wim_y_map(c, n, "suspension", true);
	a->susp_k_n_m = wim_y_num(c, s, "k_n_m", true, 0, -BIG, BIG);
	a->susp_d0_ns_m = wim_y_num(c, s, "d0_ns_m", true, 0, -BIG, BIG);
	a->susp_pc_s_m = wim_y_num(c, s, "pc_s_m", !is17, 0, -1e3, 1e3);
	a->susp_pr_s_m = wim_y_num(c, s, "pr_s_m", !is17, 0, -1e3, 1e3);
	a->susp_lat_k_n_m = wim_y_num(c, s, "lat_k_n_m", is17, 0, -BIG, BIG);
	a->susp_lat_c_ns_m = wim_y_num(c, s, "lat_c_ns_m", is17, 0, -BIG, BIG);
	wim_y_check_unused(c, s);
	const struct wim_ynode *t = wim_y_map(c, n, "tyre", true);
	a->tyre_k_n_m = wim_y_num(c, t, "k_n_m", true, 0, -BIG, BIG);
	a->tyre_lag_s = wim_y_num(c, t, "lag_s", !is17, 0, -10, 10);
	a->tyre_radius_m = wim_y_num(c, t, "radius_m", true, 0, -10, 10);
	a->tyre_k1_n_m = wim_y_num(c, t, "k1_n_m", true, 0, -BIG, BIG);
	a->tyres_per_side = (int)wim_y_int(c, t, "per_side", true, 1, -10, 10);
	a->track_m = wim_y_num(c, t, "track_m", true, 0, -10, 10);
	a->dual_spacing_m = wim_y_num(c, t, "dual_spacing_m", a->tyres_per_side == 2, 0, -10, 10);
	a->tyre_c_ns_m = wim_y_num(c, t, "c_ns_m", is17, 0, -BIG, BIG);
	a->tyre_lat_k_n_m = wim_y_num(c, t, "lat_k_n_m", is17, 0, -BIG, BIG);
	a->tyre_lat_c_ns_m = wim_y_num(c, t, "lat_c_ns_m", is17, 0, -BIG, BIG);
	wim_y_check_unused(c, t);
	wim_y_check_unused(c, n);
}

/* A failed plausibility check: the YAML path of the parameter and what is wrong with it. */
struct chk {
	char path[96];
	char msg[256];
};

static int chk_fail(struct chk *k, const char *path_fmt, int idx, const char *fmt, ...)
	__attribute__((format(printf, 4, 5)));
static int chk_fail(struct chk *k, const char *path_fmt, int idx, const char *fmt, ...)
{
	va_list ap;
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
	snprintf(k->path, sizeof(k->path), path_fmt, idx);
#pragma GCC diagnostic pop
	va_start(ap, fmt);
	vsnprintf(k->msg, sizeof(k->msg), fmt, ap);
	va_end(ap);
	return -EINVAL;
}

static int coupling_of(const struct wim_veh_params *p, int body)
{
	for (int j = 0; j < p->n_couplings; j++)
		if (p->couplings[j].body_b == body)
			return j;
	return -1;
}

/* Longitudinal place of every body's CG relative to body 0's; couplings have body_a < body_b,
 * so one pass in body order resolves chains. */
static void place_bodies(const struct wim_veh_params *p, double *ret_x)
{
	ret_x[0] = 0;
	for (int b = 1; b < p->n_bodies; b++) {
		int j = coupling_of(p, b);
		if (j < 0) {
			ret_x[b] = p->bodies[b].x_cg_m;
			continue;
		}
		const struct wim_veh_coupling *cp = &p->couplings[j];
		ret_x[b] = ret_x[cp->body_a] + cp->x_a_m - cp->x_b_m;
	}
}

static int check_body(const struct wim_veh_params *p, int i, struct chk *k)
{
	const struct wim_veh_body_params *b = &p->bodies[i];
	bool is17 = p->model == WIM_VEH_17DOF;
	if (!b->name[0])
		return chk_fail(k, "bodies[%d].name", i, "a body needs a name");
	if (!(b->mass_kg > 0))
		return chk_fail(k, "bodies[%d].mass_kg", i, "mass %g kg must be positive", b->mass_kg);
	if (!(b->pitch_inertia_kgm2 > 0))
		return chk_fail(k, "bodies[%d].pitch_inertia_kgm2", i,
				"pitch inertia %g kg·m² must be positive", b->pitch_inertia_kgm2);
	if (is17 && !(b->roll_inertia_kgm2 > 0))
		return chk_fail(k, "bodies[%d].roll_inertia_kgm2", i,
				"roll inertia %g kg·m² must be positive", b->roll_inertia_kgm2);
	if (is17 && !(b->yaw_inertia_kgm2 > 0))
		return chk_fail(k, "bodies[%d].yaw_inertia_kgm2", i, "yaw inertia %g kg·m² must be positive",
				b->yaw_inertia_kgm2);
	if (b->payload_min_kg < 0)
		return chk_fail(k, "bodies[%d].payload.min_kg", i,
				"payload minimum %g kg must not be negative", b->payload_min_kg);
	if (b->payload_max_kg < b->payload_min_kg)
		return chk_fail(k, "bodies[%d].payload.max_kg", i,
				"payload maximum %g kg is below the minimum %g kg", b->payload_max_kg,
				b->payload_min_kg);
	if (b->payload_max_kg > 100 * b->mass_kg)
		return chk_fail(k, "bodies[%d].payload.max_kg", i,
				"payload maximum %g kg is implausible for a body of %g kg", b->payload_max_kg,
				b->mass_kg);
	return 0;
}

static int check_axle(const struct wim_veh_params *p, int i, struct chk *k)
{
	const struct wim_veh_axle_params *a = &p->axles[i];
	bool is17 = p->model == WIM_VEH_17DOF;
	if (a->body < 0 || a->body >= p->n_bodies)
		return chk_fail(k, "axles[%d].body", i, "body %d does not exist", a->body);
	if (!(a->mass_kg > 0))
		return chk_fail(k, "axles[%d].mass_kg", i, "unsprung mass %g kg must be positive",
				a->mass_kg);
	if (!(a->susp_k_n_m > 0))
		return chk_fail(k, "axles[%d].suspension.k_n_m", i,
				"suspension stiffness %g N/m must be positive", a->susp_k_n_m);
	if (a->susp_d0_ns_m < 0)
		return chk_fail(k, "axles[%d].suspension.d0_ns_m", i, "damping %g N·s/m must not be negative",
				a->susp_d0_ns_m);
	bool linear = a->susp_pc_s_m == 0 && a->susp_pr_s_m == 0;
	if (is17 && !linear)
		return chk_fail(k, "axles[%d].suspension.pc_s_m", i,
				"the 17-DOF model is linear: p_C = p_R = 0");
	if (!linear && !(a->susp_pc_s_m > 0))
		return chk_fail(k, "axles[%d].suspension.pc_s_m", i,
				"p_C = %g s/m must be positive (eq. 2: p_R > p_C > 0)", a->susp_pc_s_m);
	if (!linear && !(a->susp_pr_s_m > a->susp_pc_s_m))
		return chk_fail(k, "axles[%d].suspension.pr_s_m", i,
				"p_R = %g s/m must exceed p_C = %g s/m (eq. 2)", a->susp_pr_s_m,
				a->susp_pc_s_m);
	if (!(a->tyre_k_n_m > 0))
		return chk_fail(k, "axles[%d].tyre.k_n_m", i, "tyre stiffness %g N/m must be positive",
				a->tyre_k_n_m);
	if (a->tyre_lag_s < 0 || a->tyre_lag_s > 0.1)
		return chk_fail(k, "axles[%d].tyre.lag_s", i, "tyre lag %g s must be in [0, 0.1]",
				a->tyre_lag_s);
	if (a->tyre_radius_m < 0.15 || a->tyre_radius_m > 1.0)
		return chk_fail(k, "axles[%d].tyre.radius_m", i, "tyre radius %g m must be in [0.15, 1]",
				a->tyre_radius_m);
	if (a->tyres_per_side < 1 || a->tyres_per_side > 2)
		return chk_fail(k, "axles[%d].tyre.per_side", i, "%d tyres per side: 1 (single) or 2 (dual)",
				a->tyres_per_side);
	if (a->track_m < 0 || a->track_m > 2.6)
		return chk_fail(k, "axles[%d].tyre.track_m", i, "track %g m must be in [0, 2.6]", a->track_m);
	if (a->track_m == 0 && (a->tyres_per_side != 1 || is17))
		return chk_fail(k, "axles[%d].tyre.track_m", i,
				"track 0 (one wheel, a motorcycle) needs single tyres");
	if (a->tyres_per_side == 2 &&
	    (a->dual_spacing_m < 0.2 || a->dual_spacing_m > 0.5 || a->dual_spacing_m >= a->track_m))
		return chk_fail(k, "axles[%d].tyre.dual_spacing_m", i,
				"dual spacing %g m must be in [0.2, 0.5] and below the track",
				a->dual_spacing_m);
	int n_tyres = a->track_m == 0 ? 1 : 2 * a->tyres_per_side;
	if (!(a->tyre_k1_n_m > 0) || fabs(n_tyres * a->tyre_k1_n_m - a->tyre_k_n_m) > 0.02 * a->tyre_k_n_m)
		return chk_fail(k, "axles[%d].tyre.k1_n_m", i,
				"one tyre's %g N/m times %d tyres must match the axle's %g N/m",
				a->tyre_k1_n_m, n_tyres, a->tyre_k_n_m);
	if (is17) {
		if (!(a->susp_lat_k_n_m > 0) || a->susp_lat_c_ns_m < 0)
			return chk_fail(k, "axles[%d].suspension.lat_k_n_m", i,
					"lateral suspension needs k > 0, c >= 0");
		if (!(a->tyre_lat_k_n_m > 0) || a->tyre_lat_c_ns_m < 0)
			return chk_fail(k, "axles[%d].tyre.lat_k_n_m", i, "lateral tyre needs k > 0, c >= 0");
		if (a->tyre_c_ns_m < 0)
			return chk_fail(k, "axles[%d].tyre.c_ns_m", i,
					"tyre damping %g N·s/m must not be negative", a->tyre_c_ns_m);
	}
	return 0;
}

static int check_params(const struct wim_veh_params *p, struct chk *k)
{
	bool is17 = p->model == WIM_VEH_17DOF;
	int r;
	if (!p->name[0])
		return chk_fail(k, "name", 0, "a vehicle needs a name");
	if (p->model != WIM_VEH_PLANAR && !is17)
		return chk_fail(k, "model", 0, "unknown model %d", (int)p->model);
	if (p->n_bodies < 1 || p->n_bodies > WIM_VEH_MAX_BODIES || (is17 && p->n_bodies != 1))
		return chk_fail(k, "bodies", 0, "%d bodies (planar 1..%d, 17-DOF 1)", p->n_bodies,
				WIM_VEH_MAX_BODIES);
	if (p->n_axles < 1 || p->n_axles > WIM_VEH_MAX_AXLES || (is17 && (p->n_axles < 2 || p->n_axles > 3)))
		return chk_fail(k, "axles", 0, "%d axles (planar 1..%d, 17-DOF 2..3)", p->n_axles,
				WIM_VEH_MAX_AXLES);
	if (p->n_couplings < 0 || p->n_couplings > WIM_VEH_MAX_COUPLINGS || (is17 && p->n_couplings))
		return chk_fail(k, "couplings", 0, "%d couplings", p->n_couplings);
	for (int i = 0; i < p->n_bodies; i++)
		if ((r = check_body(p, i, k)))
			return r;
	for (int j = 0; j < p->n_couplings; j++) {
		const struct wim_veh_coupling *cp = &p->couplings[j];
		if (cp->body_a < 0 || cp->body_b <= cp->body_a || cp->body_b >= p->n_bodies)
			return chk_fail(k, "couplings[%d].body_b", j,
					"coupling %d-%d: bodies must exist and body_a < body_b (the towing "
					"body first)",
					cp->body_a, cp->body_b);
		if (coupling_of(p, cp->body_b) != j)
			return chk_fail(k, "couplings[%d].body_b", j, "body %d hangs on two couplings",
					cp->body_b);
		if (fabs(cp->x_a_m) > 20 || fabs(cp->x_b_m) > 20)
			return chk_fail(k, "couplings[%d].x_b_m", j,
					"coupling point more than 20 m from a CG");
	}
	for (int i = 0; i < p->n_axles; i++)
		if ((r = check_axle(p, i, k)))
			return r;
	/* every body must stand: two supports, an axle or the coupling it hangs on */
	for (int b = 0; b < p->n_bodies; b++) {
		int supports = coupling_of(p, b) >= 0;
		for (int i = 0; i < p->n_axles; i++)
			supports += p->axles[i].body == b;
		if (supports < 2)
			return chk_fail(k, "bodies[%d]", b,
					"body '%s' has %d supports (axles + coupling), needs 2",
					p->bodies[b].name, supports);
	}
	double xb[WIM_VEH_MAX_BODIES];
	place_bodies(p, xb);
	for (int i = 1; i < p->n_axles; i++) {
		double x0 = xb[p->axles[i - 1].body] + p->axles[i - 1].x_m;
		double x1 = xb[p->axles[i].body] + p->axles[i].x_m;
		if (!(x1 < x0 - 0.3))
			return chk_fail(
				k, "axles[%d].x_m", i,
				"axle %d is not behind axle %d (%.3f m vs %.3f m ahead of body 0's CG): "
				"axles go front to rear, at least 0.3 m apart",
				i, i - 1, x1, x0);
	}
	if (p->n_couplings && (!(p->baumgarte_f_hz > 0) || p->baumgarte_f_hz > 1000))
		return chk_fail(k, "baumgarte.f_hz", 0, "Baumgarte frequency %g Hz must be in (0, 1000]",
				p->baumgarte_f_hz);
	if (p->n_couplings && !(p->baumgarte_zeta > 0))
		return chk_fail(k, "baumgarte.zeta", 0, "Baumgarte damping %g must be positive",
				p->baumgarte_zeta);
	if (p->front_overhang_m < 0 || p->front_overhang_m > 5)
		return chk_fail(k, "overhang.front_m", 0, "front overhang %g m must be in [0, 5]",
				p->front_overhang_m);
	if (p->rear_overhang_m < 0 || p->rear_overhang_m > 8)
		return chk_fail(k, "overhang.rear_m", 0, "rear overhang %g m must be in [0, 8]",
				p->rear_overhang_m);
	int tls = -1, tls5 = -1;
	for (int i = 0; tls_words[i]; i++)
		if (!strcmp(p->class_tls, tls_words[i]))
			tls = i;
	for (int i = 0; tls5_words[i]; i++)
		if (!strcmp(p->class_tls5, tls5_words[i]))
			tls5 = i;
	if (tls < 0)
		return chk_fail(k, "classes.tls", 0, "unknown TLS 8+1 class '%s'", p->class_tls);
	if (tls5 < 0 || strcmp(tls_to_tls5[tls], p->class_tls5))
		return chk_fail(k, "classes.tls5", 0,
				"TLS 5+1 class '%s' does not match TLS 8+1 '%s' (expected '%s')",
				p->class_tls5, p->class_tls, tls_to_tls5[tls]);
	if (p->class_fhwa < 1 || p->class_fhwa > 13)
		return chk_fail(k, "classes.fhwa", 0, "FHWA class %d must be 1..13", p->class_fhwa);
	return 0;
}

int wim_veh_params_check(const struct wim_veh_params *p, struct wim_diag *diag)
{
	struct chk k;
	int r = check_params(p, &k);
	if (r)
		return wim_diag_set(diag, r, p->name, 0, 0, "%s: %s", k.path, k.msg);
	return 0;
}

/* The node a check path ("axles[2].tyre.k1_n_m") names, or the deepest one that exists (a
 * parameter left at its default is reported at its section). */
static const struct wim_ynode *node_at_path(const struct wim_ynode *root, const char *path)
{
	const struct wim_ynode *n = root;
	char key[64];
	const char *s = path;
	while (*s && n) {
		size_t l = strcspn(s, ".[");
		if (l >= sizeof(key))
			break;
		memcpy(key, s, l);
		key[l] = 0;
		s += l;
		const struct wim_ynode *next = wim_ymap_lookup(n, key);
		if (!next)
			break;
		n = next;
		if (*s == '[') {
			long idx = strtol(s + 1, NULL, 10);
			if (n->type != WIM_Y_SEQ || idx < 0 || (size_t)idx >= n->n)
				break;
			n = n->items[idx];
			s = strchr(s, ']');
			if (!s)
				break;
			s++;
		}
		if (*s == '.')
			s++;
	}
	return n;
}

int wim_veh_params_parse(struct wim_yctx *c, const struct wim_ynode *root, struct wim_veh_params *ret)
{
	struct wim_veh_params p;
	memset(&p, 0, sizeof(p));
	if (c->err)
		return c->err;
	if (!root || root->type != WIM_Y_MAP)
		return wim_y_error(c, root, "a vehicle file is a mapping");
	wim_y_str(c, root, "name", true, p.name, sizeof(p.name));
	wim_y_str(c, root, "description", false, p.description, sizeof(p.description));
	p.model = (enum wim_veh_model)(wim_y_enum(c, root, "model", true, 0, model_words) + 1);
	bool is17 = p.model == WIM_VEH_17DOF;
	const struct wim_ynode *cl = wim_y_map(c, root, "classes", true);
	wim_y_str(c, cl, "tls", true, p.class_tls, sizeof(p.class_tls));
	wim_y_str(c, cl, "tls5", true, p.class_tls5, sizeof(p.class_tls5));
	p.class_fhwa = (int)wim_y_int(c, cl, "fhwa", true, 0, -100, 100);
	wim_y_check_unused(c, cl);
	p.baumgarte_f_hz = 10;
	p.baumgarte_zeta = 0.5;
	const struct wim_ynode *bg = wim_y_map(c, root, "baumgarte", false);
	if (bg) {
		p.baumgarte_f_hz = wim_y_num(c, bg, "f_hz", false, 10, -1e6, 1e6);
		p.baumgarte_zeta = wim_y_num(c, bg, "zeta", false, 0.5, -1e6, 1e6);
		wim_y_check_unused(c, bg);
	}
	const struct wim_ynode *oh = wim_y_map(c, root, "overhang", true);
	p.front_overhang_m = wim_y_num(c, oh, "front_m", true, 0, -100, 100);
	p.rear_overhang_m = wim_y_num(c, oh, "rear_m", true, 0, -100, 100);
	wim_y_check_unused(c, oh);

	const struct wim_ynode *cs = wim_y_seq(c, root, "couplings", false);
	if (cs && cs->n > WIM_VEH_MAX_COUPLINGS)
		return wim_y_error(c, cs, "'couplings': at most %d", WIM_VEH_MAX_COUPLINGS);
	for (size_t j = 0; cs && j < cs->n && !c->err; j++) {
		const struct wim_ynode *n = cs->items[j];
		struct wim_veh_coupling *cp = &p.couplings[j];
		cp->body_a = (int)wim_y_int(c, n, "body_a", true, 0, 0, WIM_VEH_MAX_BODIES - 1);
		cp->body_b = (int)wim_y_int(c, n, "body_b", true, 0, 0, WIM_VEH_MAX_BODIES - 1);
		cp->x_a_m = wim_y_num(c, n, "x_a_m", true, 0, -100, 100);
		cp->x_b_m = wim_y_num(c, n, "x_b_m", true, 0, -100, 100);
		wim_y_check_unused(c, n);
		p.n_couplings++;
	}
	const struct wim_ynode *bs = wim_y_seq(c, root, "bodies", true);
	if (bs && (bs->n < 1 || bs->n > WIM_VEH_MAX_BODIES))
		return wim_y_error(c, bs, "'bodies': 1 to %d bodies", WIM_VEH_MAX_BODIES);
	for (size_t b = 0; bs && b < bs->n && !c->err; b++) {
		const struct wim_ynode *n = bs->items[b];
		parse_body(c, n, is17, &p.bodies[b]);
		const struct wim_ynode *xn = wim_ymap_lookup(n, "x_cg_m");
		bool placed = b == 0 || coupling_of(&p, (int)b) >= 0;
		if (placed && xn)
			return wim_y_error(c, xn, "'x_cg_m' of body %zu follows from %s; leave it out", b,
					   b == 0 ? "the definition (body 0 is the origin)" : "its coupling");
		if (!placed && !xn)
			return wim_y_error(
				c, n, "missing 'x_cg_m': body %zu is not coupled, so its place is needed", b);
		p.n_bodies++;
	}
	const struct wim_ynode *as = wim_y_seq(c, root, "axles", true);
	if (as && (as->n < 1 || as->n > WIM_VEH_MAX_AXLES))
		return wim_y_error(c, as, "'axles': 1 to %d axles", WIM_VEH_MAX_AXLES);
	for (size_t i = 0; as && i < as->n && !c->err; i++) {
		parse_axle(c, as->items[i], is17, &p.axles[i]);
		p.n_axles++;
	}
	wim_y_check_unused(c, root);
	if (c->err)
		return c->err;
	/* coupled bodies get their derived place written down */
	double xb[WIM_VEH_MAX_BODIES];
	place_bodies(&p, xb);
	struct chk k;
	if (check_params(&p, &k))
		return wim_y_error(c, node_at_path(root, k.path), "%s: %s", k.path, k.msg);
	for (int b = 0; b < p.n_bodies; b++)
		p.bodies[b].x_cg_m = xb[b];
	*ret = p;
	return 0;
}

int wim_veh_params_load(const char *path, struct wim_veh_params *ret, struct wim_diag *diag)
{
	struct wim_ydoc *doc;
	int r = wim_ydoc_load_file(path, &doc, diag);
	if (r)
		return r;
	struct wim_yctx c;
	wim_yctx_init(&c, doc, diag);
	r = wim_veh_params_parse(&c, wim_ydoc_root(doc), ret);
	wim_ydoc_free(doc);
	return r;
}

/* ---------------------------------------------------------------------------------------- */
/* planar model                                                                             */

#define ZB(b) (2 * (b)) /* body hub */
#define PB(b) (2 * (b) + 1) /* body pitch */

static inline int axle_q(const struct wim_veh *v, int i)
{
	return 2 * v->p.n_bodies + i;
}

double wim_veh_damper_force_n(const struct wim_veh_axle_params *a, double v_m_s)
{
	if (v_m_s >= 0)
		return a->susp_d0_ns_m * v_m_s / (1 + a->susp_pc_s_m * v_m_s);
	return a->susp_d0_ns_m * v_m_s / (1 - a->susp_pr_s_m * v_m_s);
}

double wim_veh_damper_equivalent_ns_m(const struct wim_veh_axle_params *a, double sigma_m_s)
{
	if (!(sigma_m_s > 0) || (a->susp_pc_s_m == 0 && a->susp_pr_s_m == 0))
		return a->susp_d0_ns_m;
	/* Simpson over ±8σ of v·F(v)·φ(v/σ)/σ: the Gaussian's tails beyond carry nothing */
	const int n = 800;
	double h = 16.0 * sigma_m_s / n, num = 0;
	for (int k = 0; k <= n; k++) {
		double v = -8.0 * sigma_m_s + k * h, u = v / sigma_m_s;
		double w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
		num += w * v * wim_veh_damper_force_n(a, v) * exp(-0.5 * u * u);
	}
	num *= h / 3.0 / (sigma_m_s * sqrt(2.0 * M_PI));
	return num / (sigma_m_s * sigma_m_s);
}

bool wim_veh_params_degressive(const struct wim_veh_params *p)
{
	for (int i = 0; i < p->n_axles; i++)
		if (p->axles[i].susp_pc_s_m != 0 || p->axles[i].susp_pr_s_m != 0)
			return true;
	return false;
}

/* ODE right-hand side at state s with mean road heights zr per axle; the multipliers go to
 * ret_lambda when asked for. */
static void planar_eval(const struct wim_veh *v, const double *s, const double *zr, double *ds,
			double *ret_lambda)
{
	const int nq = v->nq, nc = v->nc, nk = nq + nc;
	const double *y = s, *yd = s + nq, *fd = s + 2 * nq;
	double rhs[VEH_NK_MAX];
	memcpy(rhs, v->fg, sizeof(double) * nq);
	for (int i = 0; i < v->p.n_axles; i++) {
		const struct wim_veh_axle_params *a = &v->p.axles[i];
		int b = a->body, qa = axle_q(v, i);
		double u = y[qa] - y[ZB(b)] - a->x_m * y[PB(b)];
		double ud = yd[qa] - yd[ZB(b)] - a->x_m * yd[PB(b)];
		double f = a->susp_k_n_m * u + wim_veh_damper_force_n(a, ud);
		rhs[ZB(b)] += f;
		rhs[PB(b)] += f * a->x_m;
		double fs = a->tyre_k_n_m * (zr[i] - y[qa]);
		if (fs < 0)
			fs = 0;
		if (a->tyre_lag_s > 0) {
			rhs[qa] += fd[i] - f;
			ds[2 * nq + i] = (fs - fd[i]) / a->tyre_lag_s;
		} else {
			rhs[qa] += fs - f;
			ds[2 * nq + i] = 0;
		}
	}
	for (int j = 0; j < nc; j++) {
		const double *g = v->G + j * VEH_NQ_MAX;
		double gy = 0, gyd = 0;
		for (int k = 0; k < nq; k++) {
			gy += g[k] * y[k];
			gyd += g[k] * yd[k];
		}
		rhs[nq + j] = -v->bg_c * gyd - v->bg_k * gy;
	}
	memcpy(ds, yd, sizeof(double) * nq);
	for (int r = 0; r < nq; r++) {
		const double *row = v->kkt_inv + r * VEH_NK_MAX;
		double acc = 0;
		for (int k = 0; k < nk; k++)
			acc += row[k] * rhs[k];
		ds[nq + r] = acc;
	}
	if (ret_lambda)
		for (int j = 0; j < nc; j++) {
			const double *row = v->kkt_inv + (nq + j) * VEH_NK_MAX;
			double l = 0;
			for (int k = 0; k < nk; k++)
				l += row[k] * rhs[k];
			ret_lambda[j] = l;
		}
}

static void axle_means(const struct wim_veh *v, const double *zl, const double *zr, double *ret)
{
	for (int i = 0; i < v->p.n_axles; i++)
		ret[i] = 0.5 * (zl[i] + zr[i]);
}

static void planar_reset(struct wim_veh *v, const double *zr_left, const double *zr_right)
{
	const int nq = v->nq, nk = nq + v->nc;
	double zr[WIM_VEH_MAX_AXLES], rhs[VEH_NK_MAX] = { 0 };
	axle_means(v, zr_left, zr_right, zr);
	memcpy(rhs, v->fg, sizeof(double) * nq);
	for (int i = 0; i < v->p.n_axles; i++)
		rhs[axle_q(v, i)] += v->p.axles[i].tyre_k_n_m * zr[i];
	memset(v->s, 0, sizeof(v->s));
	for (int r = 0; r < nq; r++) {
		double acc = 0;
		for (int k = 0; k < nk; k++)
			acc += v->static_inv[r * VEH_NK_MAX + k] * rhs[k];
		v->s[r] = acc;
	}
	for (int i = 0; i < v->p.n_axles; i++) {
		double fs = v->p.axles[i].tyre_k_n_m * (zr[i] - v->s[axle_q(v, i)]);
		v->s[2 * nq + i] = fs > 0 ? fs : 0;
		v->zr_m[2 * i] = zr_left[i];
		v->zr_m[2 * i + 1] = zr_right[i];
		v->zr_rate_m_s[2 * i] = v->zr_rate_m_s[2 * i + 1] = 0;
	}
}

static void planar_step(struct wim_veh *v, double dt, const double *zr0_left, const double *zr0_right,
			const double *zr1_left, const double *zr1_right)
{
	const int ns = v->ns, nq = v->nq;
	double z0[WIM_VEH_MAX_AXLES], z1[WIM_VEH_MAX_AXLES], zm[WIM_VEH_MAX_AXLES];
	axle_means(v, zr0_left, zr0_right, z0);
	axle_means(v, zr1_left, zr1_right, z1);
	for (int i = 0; i < v->p.n_axles; i++)
		zm[i] = 0.5 * (z0[i] + z1[i]);
	planar_eval(v, v->s, z0, v->k1, NULL);
	for (int k = 0; k < ns; k++)
		v->tmp[k] = v->s[k] + 0.5 * dt * v->k1[k];
	planar_eval(v, v->tmp, zm, v->k2, NULL);
	for (int k = 0; k < ns; k++)
		v->tmp[k] = v->s[k] + 0.5 * dt * v->k2[k];
	planar_eval(v, v->tmp, zm, v->k3, NULL);
	for (int k = 0; k < ns; k++)
		v->tmp[k] = v->s[k] + dt * v->k3[k];
	planar_eval(v, v->tmp, z1, v->k4, NULL);
	for (int k = 0; k < ns; k++)
		v->s[k] += dt / 6 * (v->k1[k] + 2 * v->k2[k] + 2 * v->k3[k] + v->k4[k]);
	for (int i = 0; i < v->p.n_axles; i++) {
		const struct wim_veh_axle_params *a = &v->p.axles[i];
		if (a->tyre_lag_s <= 0) {
			double fs = a->tyre_k_n_m * (z1[i] - v->s[axle_q(v, i)]);
			v->s[2 * nq + i] = fs > 0 ? fs : 0;
		}
		v->zr_m[2 * i] = zr1_left[i];
		v->zr_m[2 * i + 1] = zr1_right[i];
		v->zr_rate_m_s[2 * i] = (zr1_left[i] - zr0_left[i]) / dt;
		v->zr_rate_m_s[2 * i + 1] = (zr1_right[i] - zr0_right[i]) / dt;
	}
}

/* Stiffness of suspensions (and of tyres when with_tyres) in full coordinates; damping when
 * ret_d is given (linear slope d0, or damper_ns_m[i] per axle when given). Only tyres without lag
 * states when lagged_out is set. */
static void planar_kd(const struct wim_veh *v, bool with_tyres, bool lagged_out, const double *damper_ns_m,
		      double *ret_k, double *ret_d)
{
	const int nq = v->nq;
	memset(ret_k, 0, sizeof(double) * nq * nq);
	if (ret_d)
		memset(ret_d, 0, sizeof(double) * nq * nq);
	for (int i = 0; i < v->p.n_axles; i++) {
		const struct wim_veh_axle_params *a = &v->p.axles[i];
		int idx[3] = { axle_q(v, i), ZB(a->body), PB(a->body) };
		double c[3] = { 1, -1, -a->x_m };
		for (int r = 0; r < 3; r++)
			for (int s = 0; s < 3; s++) {
				ret_k[idx[r] * nq + idx[s]] += a->susp_k_n_m * c[r] * c[s];
				if (ret_d)
					ret_d[idx[r] * nq + idx[s]] +=
						(damper_ns_m ? damper_ns_m[i] : a->susp_d0_ns_m) * c[r] *
						c[s];
			}
		if (with_tyres && !(lagged_out && a->tyre_lag_s > 0))
			ret_k[idx[0] * nq + idx[0]] += a->tyre_k_n_m;
	}
}

/* Invert the KKT matrix [A −Gᵀ; G 0] (A nq x nq) into ret (stride VEH_NK_MAX). */
static int kkt_invert(const struct wim_veh *v, const double *A, double *ret)
{
	const int nq = v->nq, nc = v->nc, nk = nq + nc;
	double K[VEH_NK_MAX * VEH_NK_MAX] = { 0 }, eye[VEH_NK_MAX * VEH_NK_MAX] = { 0 },
			      X[VEH_NK_MAX * VEH_NK_MAX];
	for (int r = 0; r < nq; r++)
		for (int s = 0; s < nq; s++)
			K[r * nk + s] = A[r * nq + s];
	for (int j = 0; j < nc; j++)
		for (int s = 0; s < nq; s++) {
			K[(nq + j) * nk + s] = v->G[j * VEH_NQ_MAX + s];
			K[s * nk + nq + j] = -v->G[j * VEH_NQ_MAX + s];
		}
	for (int r = 0; r < nk; r++)
		eye[r * nk + r] = 1;
	int r = wim_la_solve(nk, nk, K, eye, X);
	if (r)
		return r;
	for (int a = 0; a < nk; a++)
		for (int b = 0; b < nk; b++)
			ret[a * VEH_NK_MAX + b] = X[a * nk + b];
	return 0;
}

static int planar_init(struct wim_veh *v, struct wim_diag *diag)
{
	const struct wim_veh_params *p = &v->p;
	const int nb = p->n_bodies, na = p->n_axles;
	const int nq = v->nq = 2 * nb + na;
	v->nc = p->n_couplings;
	v->nlag = na;
	v->ns = 2 * nq + na;
	memset(v->M, 0, sizeof(v->M));
	for (int b = 0; b < nb; b++) {
		const struct wim_veh_body_params *bp = &p->bodies[b];
		double mp = v->payload_kg[b], xp = bp->payload_x_m;
		v->M[ZB(b) * nq + ZB(b)] = bp->mass_kg + mp;
		v->M[ZB(b) * nq + PB(b)] = v->M[PB(b) * nq + ZB(b)] = mp * xp;
		v->M[PB(b) * nq + PB(b)] = bp->pitch_inertia_kgm2 + mp * xp * xp;
		v->fg[ZB(b)] = -(bp->mass_kg + mp) * WIM_VEH_G_M_S2;
		v->fg[PB(b)] = -mp * xp * WIM_VEH_G_M_S2;
	}
	for (int i = 0; i < na; i++) {
		v->M[axle_q(v, i) * nq + axle_q(v, i)] = p->axles[i].mass_kg;
		v->fg[axle_q(v, i)] = -p->axles[i].mass_kg * WIM_VEH_G_M_S2;
	}
	memset(v->G, 0, sizeof(v->G));
	for (int j = 0; j < v->nc; j++) {
		const struct wim_veh_coupling *cp = &p->couplings[j];
		double *g = v->G + j * VEH_NQ_MAX;
		g[ZB(cp->body_a)] = 1;
		g[PB(cp->body_a)] = cp->x_a_m;
		g[ZB(cp->body_b)] = -1;
		g[PB(cp->body_b)] = -cp->x_b_m;
	}
	double w = 2 * M_PI * p->baumgarte_f_hz;
	v->bg_k = w * w;
	v->bg_c = 2 * p->baumgarte_zeta * w;
	double K[VEH_NQ_MAX * VEH_NQ_MAX];
	planar_kd(v, true, false, NULL, K, NULL);
	if (kkt_invert(v, v->M, v->kkt_inv) || kkt_invert(v, K, v->static_inv))
		return wim_diag_set(diag, -EINVAL, p->name, 0, 0, "singular mass or stiffness matrix");
	return 0;
}

/* Null-space basis of G: every coupled body's hub follows from its coupling, the other
 * coordinates stay. T is nq x nr (row-major). */
static int planar_reduction(const struct wim_veh *v, double *T)
{
	const struct wim_veh_params *p = &v->p;
	const int nq = v->nq;
	int red[VEH_NQ_MAX], nr = 0;
	for (int k = 0; k < nq; k++) {
		bool elim = k < 2 * p->n_bodies && k % 2 == 0 && coupling_of(p, k / 2) >= 0;
		red[k] = elim ? -1 : nr++;
	}
	memset(T, 0, sizeof(double) * nq * nr);
	for (int k = 0; k < nq; k++)
		if (red[k] >= 0)
			T[k * nr + red[k]] = 1;
	for (int b = 1; b < p->n_bodies; b++) {
		int j = coupling_of(p, b);
		if (j < 0)
			continue;
		const struct wim_veh_coupling *cp = &p->couplings[j];
		for (int c = 0; c < nr; c++)
			T[ZB(b) * nr + c] = T[ZB(cp->body_a) * nr + c] +
					    cp->x_a_m * T[PB(cp->body_a) * nr + c] -
					    cp->x_b_m * T[PB(b) * nr + c];
	}
	return nr;
}

/* Tᵀ A T for A nq x nq, T nq x nr. */
static void congruence(int nq, int nr, const double *T, const double *A, double *ret)
{
	double AT[VEH_NQ_MAX * VEH_NQ_MAX];
	wim_la_mul(nq, nq, nr, A, T, AT);
	for (int a = 0; a < nr; a++)
		for (int b = 0; b < nr; b++) {
			double s = 0;
			for (int k = 0; k < nq; k++)
				s += T[k * nr + a] * AT[k * nr + b];
			ret[a * nr + b] = s;
		}
}

static void planar_labels(const struct wim_veh *v, char (*labels)[WIM_MODE_LABEL_LEN])
{
	for (int b = 0; b < v->p.n_bodies; b++) {
		snprintf(labels[ZB(b)], WIM_MODE_LABEL_LEN, "%s hub", v->p.bodies[b].name);
		snprintf(labels[PB(b)], WIM_MODE_LABEL_LEN, "%s pitch", v->p.bodies[b].name);
	}
	for (int i = 0; i < v->p.n_axles; i++)
		snprintf(labels[axle_q(v, i)], WIM_MODE_LABEL_LEN, "axle %d hop", i + 1);
}

static int planar_modes(const struct wim_veh *v, struct wim_mode *ret, int max, int *ret_n)
{
	const int nq = v->nq;
	double T[VEH_NQ_MAX * VEH_NQ_MAX], K[VEH_NQ_MAX * VEH_NQ_MAX], Mr[VEH_NQ_MAX * VEH_NQ_MAX],
		Kr[VEH_NQ_MAX * VEH_NQ_MAX];
	char labels[VEH_NQ_MAX][WIM_MODE_LABEL_LEN];
	int nr = planar_reduction(v, T);
	planar_kd(v, true, false, NULL, K, NULL);
	congruence(nq, nr, T, v->M, Mr);
	congruence(nq, nr, T, K, Kr);
	planar_labels(v, labels);
	return wim_veh_modes_from(nq, nr, T, v->M, Mr, Kr, (const char(*)[WIM_MODE_LABEL_LEN])labels, ret,
				  max, ret_n);
}

int wim_veh_modes_from(int nfull, int n, const double *T, const double *Mfull, const double *Mred,
		       const double *Kred, const char (*labels)[WIM_MODE_LABEL_LEN], struct wim_mode *ret,
		       int max, int *ret_n)
{
	double w[VEH_NQ_MAX], V[VEH_NQ_MAX * VEH_NQ_MAX];
	int r = wim_la_sym_eig(n, Kred, Mred, w, V);
	if (r)
		return r;
	int nout = n < max ? n : max;
	for (int m = 0; m < nout; m++) {
		double phi[VEH_NQ_MAX], e[VEH_NQ_MAX], tot = 0;
		for (int k = 0; k < nfull; k++) {
			phi[k] = 0;
			for (int c = 0; c < n; c++)
				phi[k] += (T ? T[k * n + c] : (k == c)) * V[c * n + m];
		}
		/* diagonal masses only: with a payload off the CG the hub-pitch mass coupling would
		 * make single terms of φᵀMφ negative */
		for (int k = 0; k < nfull; k++)
			tot += e[k] = Mfull[k * nfull + k] * phi[k] * phi[k];
		int d1 = 0, d2 = -1;
		for (int k = 1; k < nfull; k++)
			if (e[k] > e[d1])
				d1 = k;
		for (int k = 0; k < nfull; k++)
			if (k != d1 && (d2 < 0 || e[k] > e[d2]))
				d2 = k;
		struct wim_mode *md = &ret[m];
		memset(md, 0, sizeof(*md));
		md->f_hz = sqrt(w[m] > 0 ? w[m] : 0) / (2 * M_PI);
		snprintf(md->dominant, sizeof(md->dominant), "%s", labels[d1]);
		md->share = tot > 0 ? e[d1] / tot : 0;
		if (d2 >= 0 && e[d2] > 0) {
			snprintf(md->second, sizeof(md->second), "%s", labels[d2]);
			md->second_share = e[d2] / tot;
		}
	}
	*ret_n = nout;
	return 0;
}

int wim_veh_ss_alloc(struct wim_veh_ss *ss, int nx, int nu, int ny)
{
	memset(ss, 0, sizeof(*ss));
	ss->nx = nx;
	ss->nu = nu;
	ss->ny = ny;
	ss->A = calloc((size_t)nx * nx, sizeof(double));
	ss->B0 = calloc((size_t)nx * nu, sizeof(double));
	ss->B1 = calloc((size_t)nx * nu, sizeof(double));
	ss->C = calloc((size_t)ny * nx, sizeof(double));
	ss->D0 = calloc((size_t)ny * nu, sizeof(double));
	ss->D1 = calloc((size_t)ny * nu, sizeof(double));
	if (!ss->A || !ss->B0 || !ss->B1 || !ss->C || !ss->D0 || !ss->D1) {
		wim_veh_ss_free(ss);
		return -ENOMEM;
	}
	return 0;
}

void wim_veh_ss_free(struct wim_veh_ss *ss)
{
	if (!ss)
		return;
	free(ss->A);
	free(ss->B0);
	free(ss->B1);
	free(ss->C);
	free(ss->D0);
	free(ss->D1);
	memset(ss, 0, sizeof(*ss));
}

/* x = [q_r, q_r', F_D of the lagged axles]: reduced coordinates, so the constraints hold
 * exactly and no Baumgarte poles appear. */
static int planar_state_space(const struct wim_veh *v, const double *damper_ns_m, struct wim_veh_ss *ret,
			      double *ret_rows)
{
	const struct wim_veh_params *p = &v->p;
	const int nq = v->nq, na = p->n_axles;
	double T[VEH_NQ_MAX * VEH_NQ_MAX], K[VEH_NQ_MAX * VEH_NQ_MAX], D[VEH_NQ_MAX * VEH_NQ_MAX];
	double Mr[VEH_NQ_MAX * VEH_NQ_MAX], Kr[VEH_NQ_MAX * VEH_NQ_MAX], Dr[VEH_NQ_MAX * VEH_NQ_MAX];
	double eye[VEH_NQ_MAX * VEH_NQ_MAX] = { 0 }, Mi[VEH_NQ_MAX * VEH_NQ_MAX];
	int nr = planar_reduction(v, T);
	planar_kd(v, true, true, damper_ns_m, K, D);
	congruence(nq, nr, T, v->M, Mr);
	congruence(nq, nr, T, K, Kr);
	congruence(nq, nr, T, D, Dr);
	for (int k = 0; k < nr; k++)
		eye[k * nr + k] = 1;
	int r = wim_la_solve(nr, nr, Mr, eye, Mi);
	if (r)
		return r;
	double MiKr[VEH_NQ_MAX * VEH_NQ_MAX], MiDr[VEH_NQ_MAX * VEH_NQ_MAX];
	wim_la_mul(nr, nr, nr, Mi, Kr, MiKr);
	wim_la_mul(nr, nr, nr, Mi, Dr, MiDr);
	int lag_idx[WIM_VEH_MAX_AXLES], nl = 0;
	for (int i = 0; i < na; i++)
		lag_idx[i] = p->axles[i].tyre_lag_s > 0 ? nl++ : -1;
	const int nx = 2 * nr + nl, nu = 2 * na;
	struct wim_veh_ss ss;
	if ((r = wim_veh_ss_alloc(&ss, nx, nu, nu)))
		return r;
	for (int a = 0; a < nr; a++) {
		ss.A[a * nx + nr + a] = 1;
		for (int b = 0; b < nr; b++) {
			ss.A[(nr + a) * nx + b] = -MiKr[a * nr + b];
			ss.A[(nr + a) * nx + nr + b] = -MiDr[a * nr + b];
		}
	}
	for (int i = 0; i < na; i++) {
		const struct wim_veh_axle_params *ax = &p->axles[i];
		const double *trow = T + axle_q(v, i) * nr; /* z_A = trow · q_r */
		double mte[VEH_NQ_MAX]; /* M_r⁻¹ Tᵀ e_A: acceleration per newton on the axle */
		for (int a = 0; a < nr; a++) {
			mte[a] = 0;
			for (int b = 0; b < nr; b++)
				mte[a] += Mi[a * nr + b] * trow[b];
		}
		int l = lag_idx[i];
		if (l >= 0) {
			int xl = 2 * nr + l;
			for (int a = 0; a < nr; a++)
				ss.A[(nr + a) * nx + xl] = mte[a];
			for (int b = 0; b < nr; b++)
				ss.A[xl * nx + b] = -ax->tyre_k_n_m / ax->tyre_lag_s * trow[b];
			ss.A[xl * nx + xl] = -1 / ax->tyre_lag_s;
			for (int s = 0; s < 2; s++) {
				ss.B0[xl * nu + 2 * i + s] = 0.5 * ax->tyre_k_n_m / ax->tyre_lag_s;
				ss.C[(2 * i + s) * nx + xl] = 0.5;
			}
		} else {
			for (int s = 0; s < 2; s++) {
				for (int a = 0; a < nr; a++)
					ss.B0[(nr + a) * nu + 2 * i + s] = 0.5 * ax->tyre_k_n_m * mte[a];
				for (int b = 0; b < nr; b++)
					ss.C[(2 * i + s) * nx + b] = -0.5 * ax->tyre_k_n_m * trow[b];
				ss.D0[(2 * i + s) * nu + 2 * i] = ss.D0[(2 * i + s) * nu + 2 * i + 1] =
					0.25 * ax->tyre_k_n_m;
			}
		}
	}
	/* compression velocity u' = z_A' − z_B' − x·φ_B' = (row of T)·q_r' */
	for (int i = 0; ret_rows && i < na; i++) {
		const struct wim_veh_axle_params *ax = &p->axles[i];
		double *row = ret_rows + (size_t)i * nx;
		memset(row, 0, sizeof(double) * (size_t)nx);
		for (int b = 0; b < nr; b++)
			row[nr + b] = T[axle_q(v, i) * nr + b] - T[ZB(ax->body) * nr + b] -
				      ax->x_m * T[PB(ax->body) * nr + b];
	}
	*ret = ss;
	return 0;
}

/* ---------------------------------------------------------------------------------------- */
/* instance and dispatch                                                                    */

int wim_veh_create(const struct wim_veh_params *p, const double *payload_kg, struct wim_veh **ret,
		   struct wim_diag *diag)
{
	int r = wim_veh_params_check(p, diag);
	if (r)
		return r;
	struct wim_veh *v = calloc(1, sizeof(*v));
	if (!v)
		return -ENOMEM;
	v->p = *p;
	for (int b = 0; b < p->n_bodies; b++) {
		const struct wim_veh_body_params *bp = &p->bodies[b];
		double m = payload_kg ? payload_kg[b] : bp->payload_min_kg;
		if (!(m >= bp->payload_min_kg && m <= bp->payload_max_kg)) {
			r = wim_diag_set(diag, -EINVAL, p->name, 0, 0,
					 "payload %g kg of body '%s' outside [%g, %g] kg", m, bp->name,
					 bp->payload_min_kg, bp->payload_max_kg);
			goto free_veh;
		}
		v->payload_kg[b] = m;
	}
	place_bodies(p, v->body_x_m);
	for (int b = 0; b < p->n_bodies; b++)
		v->p.bodies[b].x_cg_m = v->body_x_m[b];
	for (int i = 0; i < p->n_axles; i++)
		v->axle_x_m[i] = v->body_x_m[p->axles[i].body] + p->axles[i].x_m;
	r = p->model == WIM_VEH_17DOF ? wim_veh17_init(v, diag) : planar_init(v, diag);
	if (r)
		goto free_veh;
	double flat[WIM_VEH_MAX_AXLES] = { 0 };
	wim_veh_reset(v, flat, flat);
	wim_veh_wheel_forces(v, v->static_left_n, v->static_right_n);
	for (int i = 0; i < p->n_axles; i++)
		if (!(v->static_left_n[i] > 0 && v->static_right_n[i] > 0)) {
			r = wim_diag_set(
				diag, -EINVAL, p->name, 0, 0,
				"axle %d carries no load at rest (%g N, %g N): check masses and positions",
				i + 1, v->static_left_n[i], v->static_right_n[i]);
			goto free_veh;
		}
	*ret = v;
	return 0;
free_veh:
	free(v);
	return r;
}

void wim_veh_free(struct wim_veh *v)
{
	free(v);
}

const struct wim_veh_params *wim_veh_get_params(const struct wim_veh *v)
{
	return &v->p;
}

int wim_veh_n_axles(const struct wim_veh *v)
{
	return v->p.n_axles;
}

double wim_veh_axle_pos_m(const struct wim_veh *v, int axle)
{
	return v->axle_x_m[0] - v->axle_x_m[axle];
}

void wim_veh_static_wheel_loads(const struct wim_veh *v, double *ret_left_n, double *ret_right_n)
{
	memcpy(ret_left_n, v->static_left_n, sizeof(double) * v->p.n_axles);
	memcpy(ret_right_n, v->static_right_n, sizeof(double) * v->p.n_axles);
}

void wim_veh_reset(struct wim_veh *v, const double *zr_left_m, const double *zr_right_m)
{
	if (v->p.model == WIM_VEH_17DOF)
		wim_veh17_reset(v, zr_left_m, zr_right_m);
	else
		planar_reset(v, zr_left_m, zr_right_m);
}

void wim_veh_step(struct wim_veh *v, double dt, const double *zr0_left, const double *zr0_right,
		  const double *zr1_left, const double *zr1_right)
{
	if (v->p.model == WIM_VEH_17DOF)
		wim_veh17_step(v, dt, zr0_left, zr0_right, zr1_left, zr1_right);
	else
		planar_step(v, dt, zr0_left, zr0_right, zr1_left, zr1_right);
}

void wim_veh_wheel_forces(const struct wim_veh *v, double *ret_left_n, double *ret_right_n)
{
	if (v->p.model == WIM_VEH_17DOF) {
		wim_veh17_wheel_forces(v, ret_left_n, ret_right_n);
		return;
	}
	for (int i = 0; i < v->p.n_axles; i++)
		ret_left_n[i] = ret_right_n[i] = 0.5 * v->s[2 * v->nq + i];
}

double wim_veh_constraint_residual(const struct wim_veh *v)
{
	double worst = 0;
	for (int j = 0; j < v->nc; j++) {
		double g = 0;
		for (int k = 0; k < v->nq; k++)
			g += v->G[j * VEH_NQ_MAX + k] * v->s[k];
		if (fabs(g) > worst)
			worst = fabs(g);
	}
	return worst;
}

double wim_veh_coupling_force_n(const struct wim_veh *v, int coupling)
{
	if (coupling < 0 || coupling >= v->nc)
		return 0;
	double zr[WIM_VEH_MAX_AXLES], ds[VEH_NS_MAX], lambda[WIM_VEH_MAX_COUPLINGS];
	for (int i = 0; i < v->p.n_axles; i++)
		zr[i] = 0.5 * (v->zr_m[2 * i] + v->zr_m[2 * i + 1]);
	planar_eval(v, v->s, zr, ds, lambda);
	return -lambda[coupling];
}

int wim_veh_state_space(const struct wim_veh *v, struct wim_veh_ss *ret)
{
	if (v->p.model == WIM_VEH_17DOF)
		return wim_veh17_state_space(v, ret);
	return planar_state_space(v, NULL, ret, NULL);
}

int wim_veh_state_space_damped(const struct wim_veh *v, const double *damper_ns_m, struct wim_veh_ss *ret,
			       double *ret_rows)
{
	if (v->p.model == WIM_VEH_17DOF)
		return -ENOTSUP;
	return planar_state_space(v, damper_ns_m, ret, ret_rows);
}

int wim_veh_modes(const struct wim_veh *v, struct wim_mode *ret, int max, int *ret_n)
{
	if (v->p.model == WIM_VEH_17DOF)
		return wim_veh17_modes(v, ret, max, ret_n);
	return planar_modes(v, ret, max, ret_n);
}
