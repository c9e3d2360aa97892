/* test_classify.c: the default TLS 8+1 / TLS 5+1 / FHWA 13 tables classify every vehicle type
 * of the virtual test rig right over its payload range with spacings off by ±3 % and loads by
 * ±10 %, axle groups, and the EU weight-limit checks. The rig's geometry is encoded below
 * (from config/vehicles/ *.yaml); where the data files are reachable (WIM_VEHICLE_DIR, or
 * WIM_SOURCE_ROOT/config/vehicles) they are read too, checked against the table and classified
 * against their own ground-truth classes, so a changed vehicle file cannot go unnoticed. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>
#include <dirent.h>
#include <math.h>

#include "wim/classify.h"
#include "wim/config.h"
#include "wim/yamldoc.h"
#include "wim_build_config.h"

#define T_KN 9.80665
#define G_KN_PER_KG (9.80665e-3)
#define MAX_TYPES 32

struct vtype {
	char name[32];
	int n_axles;
	double spacing_m[WIM_RECORD_MAX_AXLES]; /* [i]: axle i to i-1, [0] = 0 */
	double share[WIM_RECORD_MAX_AXLES]; /* rough static load shares, only for the limit-free tests */
	double mass_min_kg, mass_max_kg;
	char tls[16], tls5[16];
	int fhwa;
};

/* From the rig's data files: axle positions through the couplings (fifth wheel, hitch) or
 * x_cg_m (drawbar trailer), masses = bodies + axles + payload range. */
/* clang-format off */
static const struct vtype rig_types[] = {
	{ "motorcycle", 2, { 0, 1.45 }, { 0.45, 0.55 }, 295, 400, "Krad", "Pkw-group", 1 },
	{ "car", 2, { 0, 2.64 }, { 0.55, 0.45 }, 1300, 1750, "Pkw", "Pkw-group", 2 },
	{ "car_trailer", 3, { 0, 2.80, 3.40 }, { 0.4, 0.4, 0.2 }, 1710, 2660, "PkwA", "PkwA", 2 },
	{ "van", 2, { 0, 3.66 }, { 0.5, 0.5 }, 2100, 3500, "Lfw", "Pkw-group", 3 },
	{ "bus", 2, { 0, 6.0 }, { 0.38, 0.62 }, 12500, 18000, "Bus", "Bus", 4 },
	{ "truck2", 2, { 0, 5.0 }, { 0.4, 0.6 }, 7500, 18000, "Lkw", "Lkw", 5 },
	{ "truck3", 3, { 0, 3.9, 1.35 }, { 0.3, 0.35, 0.35 }, 12000, 26000, "Lkw", "Lkw", 6 },
	{ "truck_trailer", 5, { 0, 3.9, 1.35, 4.0, 5.0 }, { 0.18, 0.22, 0.22, 0.19, 0.19 }, 16500, 40000, "LkwA", "LkwA", 9 },
	{ "semi5", 5, { 0, 3.0, 7.46, 1.31, 1.31 }, { 0.15, 0.27, 0.19, 0.19, 0.2 }, 13750, 40000, "Sattel-Kfz", "LkwA", 9 },
	{ "ref_semi5", 5, { 0, 3.0, 7.46, 1.31, 1.31 }, { 0.14, 0.27, 0.2, 0.2, 0.19 }, 40000, 40000, "Sattel-Kfz", "LkwA", 9 },
	{ "ref_truck2", 2, { 0, 5.0 }, { 0.36, 0.64 }, 18000, 18000, "Lkw", "Lkw", 5 },
	{ "ref_truck3", 3, { 0, 3.9, 1.35 }, { 0.29, 0.355, 0.355 }, 26000, 26000, "Lkw", "Lkw", 6 },
	{ "truck3_17dof", 3, { 0, 3.5, 1.4 }, { 0.3, 0.35, 0.35 }, 28304.5, 28304.5, "Lkw", "Lkw", 6 },
};
/* clang-format on */

static struct wim_config cfg; /* defaults */

static int setup(void **state)
{
	wim_config_defaults(&cfg);
	struct wim_diag d = { 0 };
	/* the defaults must pass their own cross-checks (with one lane, which they lack) */
	cfg.n_lanes = 1;
	cfg.lanes[0].lane = 1;
	wim_joint_geometry_default(&cfg.lanes[0].geom);
	cfg.lanes[0].cal.factor = cfg.lanes[0].cal.speed_factor = cfg.lanes[0].cal.level_factor = 1;
	cfg.lanes[0].cal.max_speed_kmh = 200;
	snprintf(cfg.station.id, sizeof(cfg.station.id), "T");
	for (int b = 0; b < 3; b++)
		for (int e = 0; e < 2; e++) {
			struct wim_channel_cfg *ch = &cfg.channels[cfg.n_channels];
			snprintf(ch->name, sizeof(ch->name), "c%d", cfg.n_channels);
			ch->index = cfg.n_channels++;
			ch->lane = 1;
			ch->bar = b + 1;
			ch->end = e ? WIM_END_REAR : WIM_END_FRONT;
			ch->scale = 1;
		}
	int r = wim_config_validate(&cfg, &d);
	if (r)
		fprintf(stderr, "defaults: %s\n", d.msg);
	return r;
}

static void make_record(const struct vtype *t, const double *spacing_f, double mass_kg, const double *load_f,
			struct wim_vehicle_record *r)
{
	memset(r, 0, sizeof(*r));
	r->n_axles = t->n_axles;
	double gvw = 0;
	for (int i = 0; i < t->n_axles; i++) {
		r->axles[i].spacing_m = t->spacing_m[i] * spacing_f[i];
		r->axles[i].load_kn = mass_kg * G_KN_PER_KG * t->share[i] * load_f[i];
		gvw += r->axles[i].load_kn;
	}
	r->gvw_kn = gvw;
}

/* Classify t at every corner of the perturbation box (each spacing x (1 ± ds), every axle
 * load x (1 ± dl) together, payload min/mid/max) and at random points inside it.
 * Returns the number of wrong results; prints the first. */
static int check_type(const struct vtype *t, double ds, double dl, bool verbose)
{
	int wrong = 0;
	int ns = t->n_axles - 1;
	uint64_t rng = 0x9e3779b97f4a7c15u;
	for (int p = 0; p < 3; p++) {
		double mass = t->mass_min_kg + 0.5 * p * (t->mass_max_kg - t->mass_min_kg);
		for (int k = 0; k < (1 << ns) * 3 + 200; k++) {
			double sf[WIM_RECORD_MAX_AXLES] = { 1 }, lf[WIM_RECORD_MAX_AXLES];
			if (k < (1 << ns) * 3) {
				int corner = k / 3, lk = k % 3;
				for (int i = 0; i < ns; i++)
					sf[i + 1] = corner >> i & 1 ? 1 + ds : 1 - ds;
				for (int i = 0; i < t->n_axles; i++)
					lf[i] = 1 + (lk - 1) * dl;
			} else {
				for (int i = 0; i < t->n_axles; i++) {
					rng = rng * 6364136223846793005u + 1442695040888963407u;
					double u = (double)(rng >> 11) / 9007199254740992.0;
					rng = rng * 6364136223846793005u + 1442695040888963407u;
					double v = (double)(rng >> 11) / 9007199254740992.0;
					sf[i] = i ? 1 + ds * (2 * u - 1) : 1;
					lf[i] = 1 + dl * (2 * v - 1);
				}
			}
			struct wim_vehicle_record r;
			make_record(t, sf, mass, lf, &r);
			assert_int_equal(wim_classify(&cfg.classification, &r), 0);
			bool ok = !strcmp(r.class_tls, t->tls) && !strcmp(r.class_tls5, t->tls5) &&
				  r.class_fhwa == t->fhwa && !(r.flags & WIM_FLAG_UNCLASSIFIED);
			if (!ok && !wrong && verbose) {
				fprintf(stderr, "%s (%.0f kg, gvw %.1f kN, spacings", t->name, mass,
					r.gvw_kn);
				for (int i = 1; i < t->n_axles; i++)
					fprintf(stderr, " %.3f", r.axles[i].spacing_m);
				fprintf(stderr, "): got %s / %s / %d, want %s / %s / %d\n", r.class_tls,
					r.class_tls5, r.class_fhwa, t->tls, t->tls5, t->fhwa);
			}
			wrong += !ok;
		}
	}
	return wrong;
}

static void rig_types_classified(void **state)
{
	for (size_t i = 0; i < WIM_ARRAY_SIZE(rig_types); i++) {
		const struct vtype *t = &rig_types[i];
		assert_int_equal(check_type(t, 0.0, 0.0, true), 0);
		assert_int_equal(check_type(t, 0.03, 0.10, true), 0);
		/* the margin beyond what the brief asks: how far the perturbation can grow */
		double m = 1.0;
		while (m < 3.0 && check_type(t, 0.03 * (m + 0.1), 0.10 * (m + 0.1), false) == 0)
			m += 0.1;
		printf("%-14s %-10s %-9s FHWA %2d   right up to ±%.1f %% spacing, ±%.0f %% load\n", t->name,
		       t->tls, t->tls5, t->fhwa, 3.0 * m, 10.0 * m);
	}
}

/* ---- the data files themselves ---- */

static int read_vehicle_file(const char *path, struct vtype *t)
{
	struct wim_ydoc *doc;
	struct wim_diag d = { 0 };
	int r = wim_ydoc_load_file(path, &doc, &d);
	if (r)
		return r;
	struct wim_yctx y;
	wim_yctx_init(&y, doc, &d);
	const struct wim_ynode *root = wim_ydoc_root(doc);
	memset(t, 0, sizeof(*t));
	wim_y_str(&y, root, "name", true, t->name, sizeof(t->name));
	const struct wim_ynode *cl = wim_y_map(&y, root, "classes", true);
	wim_y_str(&y, cl, "tls", true, t->tls, sizeof(t->tls));
	wim_y_str(&y, cl, "tls5", true, t->tls5, sizeof(t->tls5));
	t->fhwa = (int)wim_y_int(&y, cl, "fhwa", true, 0, 1, 13);
	const struct wim_ynode *bodies = wim_y_seq(&y, root, "bodies", true);
	double offset[8] = { 0 };
	bool placed[8] = { true };
	double mass = 0, payload_min = 0, payload_max = 0;
	for (size_t b = 0; bodies && b < bodies->n && b < 8 && !y.err; b++) {
		const struct wim_ynode *bn = bodies->items[b];
		mass += wim_y_num(&y, bn, "mass_kg", true, 0, 0, 1e6);
		if (wim_ymap_lookup(bn, "x_cg_m")) {
			offset[b] = wim_y_num(&y, bn, "x_cg_m", true, 0, -100, 100);
			placed[b] = true;
		}
		const struct wim_ynode *pl = wim_y_map(&y, bn, "payload", false);
		if (pl) {
			payload_min += wim_y_num(&y, pl, "min_kg", true, 0, 0, 1e6);
			payload_max += wim_y_num(&y, pl, "max_kg", true, 0, 0, 1e6);
		}
	}
	const struct wim_ynode *cp = wim_y_seq(&y, root, "couplings", false);
	for (size_t k = 0; cp && k < cp->n && !y.err; k++) {
		const struct wim_ynode *c = cp->items[k];
		int a = (int)wim_y_int(&y, c, "body_a", true, 0, 0, 7),
		    b = (int)wim_y_int(&y, c, "body_b", true, 0, 0, 7);
		offset[b] = offset[a] + wim_y_num(&y, c, "x_a_m", true, 0, -100, 100) -
			    wim_y_num(&y, c, "x_b_m", true, 0, -100, 100);
		placed[b] = true;
	}
	const struct wim_ynode *axles = wim_y_seq(&y, root, "axles", true);
	double x[WIM_RECORD_MAX_AXLES];
	for (size_t i = 0; axles && i < axles->n && i < WIM_RECORD_MAX_AXLES && !y.err; i++) {
		const struct wim_ynode *an = axles->items[i];
		int b = (int)wim_y_int(&y, an, "body", false, 0, 0, 7);
		assert_true(placed[b]);
		x[i] = offset[b] + wim_y_num(&y, an, "x_m", true, 0, -100, 100);
		mass += wim_y_num(&y, an, "mass_kg", true, 0, 0, 1e5);
		t->n_axles++;
	}
	r = y.err;
	if (r)
		fprintf(stderr, "%s: %s\n", path, d.msg);
	wim_ydoc_free(doc);
	if (r)
		return r;
	/* front first */
	for (int i = 1; i < t->n_axles; i++)
		for (int k = i; k > 0 && x[k] > x[k - 1]; k--) {
			double s = x[k];
			x[k] = x[k - 1];
			x[k - 1] = s;
		}
	for (int i = 1; i < t->n_axles; i++)
		t->spacing_m[i] = x[i - 1] - x[i];
	for (int i = 0; i < t->n_axles; i++)
		t->share[i] = 1.0 / t->n_axles;
	t->mass_min_kg = mass + payload_min;
	t->mass_max_kg = mass + payload_max;
	return 0;
}

static void data_files_classified(void **state)
{
	char dir[512];
	const char *env = getenv("WIM_VEHICLE_DIR");
	snprintf(dir, sizeof(dir), "%s", env ? env : WIM_SOURCE_ROOT "/config/vehicles");
	DIR *dh = opendir(dir);
	if (!dh) {
		/* not merged into this tree yet: the encoded geometry above stands in */
		printf("no vehicle data files in %s: checked the encoded geometry only\n", dir);
		skip();
	}
	struct dirent *e;
	int n = 0;
	while ((e = readdir(dh))) {
		size_t l = strlen(e->d_name);
		if (l < 6 || strcmp(e->d_name + l - 5, ".yaml"))
			continue;
		char path[1024];
		snprintf(path, sizeof(path), "%s/%s", dir, e->d_name);
		struct vtype t;
		assert_int_equal(read_vehicle_file(path, &t), 0);
		n++;
		for (size_t i = 0; i < WIM_ARRAY_SIZE(rig_types); i++) {
			const struct vtype *k = &rig_types[i];
			if (strcmp(k->name, t.name))
				continue;
			/* the encoded table is what the files say */
			assert_int_equal(k->n_axles, t.n_axles);
			for (int a = 1; a < t.n_axles; a++)
				assert_float_equal(k->spacing_m[a], t.spacing_m[a], 0.006);
			assert_float_equal(k->mass_min_kg, t.mass_min_kg, 1.0);
			assert_float_equal(k->mass_max_kg, t.mass_max_kg, 1.0);
			assert_string_equal(k->tls, t.tls);
			assert_string_equal(k->tls5, t.tls5);
			assert_int_equal(k->fhwa, t.fhwa);
		}
		assert_int_equal(check_type(&t, 0.03, 0.10, true), 0);
	}
	closedir(dh);
	printf("%d vehicle data files in %s classified right\n", n, dir);
	assert_true(n > 0);
}

static void unclassified(void **state)
{
	struct wim_vehicle_record r = { 0 };
	r.n_axles = 1;
	r.axles[0].load_kn = 20;
	r.gvw_kn = 20;
	wim_classify(&cfg.classification, &r);
	assert_string_equal(r.class_tls, "nk");
	assert_string_equal(r.class_tls5, "nk");
	assert_int_equal(r.class_fhwa, 0);
	assert_true(r.flags & WIM_FLAG_UNCLASSIFIED);
	/* a 2-axle vehicle with a 9 m wheelbase is nothing the tables know */
	r.n_axles = 2;
	r.axles[1].spacing_m = 9.0;
	wim_classify(&cfg.classification, &r);
	assert_string_equal(r.class_tls, "nk");
	assert_true(r.flags & WIM_FLAG_UNCLASSIFIED);
	/* classified again: the flag goes */
	r.axles[1].spacing_m = 2.7;
	wim_classify(&cfg.classification, &r);
	assert_string_equal(r.class_tls, "Pkw");
	assert_false(r.flags & WIM_FLAG_UNCLASSIFIED);
	assert_int_equal(wim_classify(NULL, &r), -EINVAL);
}

static void real_traffic_patterns(void **state)
{
	/* common European vehicles beyond the rig's: spacings in m, gvw in t */
	static const struct {
		const char *what;
		int n;
		double s[6];
		double gvw_t;
		const char *tls;
		int fhwa;
	} v[] = {
		{ "8x4 tipper", 4, { 0, 1.95, 3.2, 1.35 }, 30, "Lkw", 7 },
		{ "3+2 tractor semi", 5, { 0, 3.3, 1.35, 6.5, 1.31 }, 38, "Sattel-Kfz", 9 },
		{ "2+3 semi, 1.31 m tridem", 5, { 0, 3.7, 7.2, 1.31, 1.31 }, 36, "Sattel-Kfz", 9 },
		{ "3+3 tractor semi", 6, { 0, 3.3, 1.35, 6.2, 1.31, 1.31 }, 40, "Sattel-Kfz", 10 },
		{ "2+2 drawbar", 4, { 0, 4.8, 4.2, 5.0 }, 30, "LkwA", 8 },
		{ "3-axle coach", 3, { 0, 6.3, 1.45 }, 24, "Bus", 4 },
		{ "car + caravan (tandem)", 4, { 0, 2.8, 4.3, 0.9 }, 3.5, "PkwA", 2 },
		{ "Sprinter LWB", 2, { 0, 4.32, 0 }, 3.4, "Lfw", 3 },
		{ "7.5 t truck", 2, { 0, 3.9, 0 }, 7.0, "Lkw", 5 },
	};
	for (size_t i = 0; i < WIM_ARRAY_SIZE(v); i++) {
		struct wim_vehicle_record r = { 0 };
		r.n_axles = v[i].n;
		for (int a = 0; a < v[i].n; a++)
			r.axles[a].spacing_m = v[i].s[a];
		r.gvw_kn = v[i].gvw_t * T_KN;
		wim_classify(&cfg.classification, &r);
		if (strcmp(r.class_tls, v[i].tls) || r.class_fhwa != v[i].fhwa)
			fprintf(stderr, "%s: %s / %d\n", v[i].what, r.class_tls, r.class_fhwa);
		assert_string_equal(r.class_tls, v[i].tls);
		assert_int_equal(r.class_fhwa, v[i].fhwa);
	}
}

/* ---- groups and limits ---- */

static void semi(struct wim_vehicle_record *r, double tridem_spacing_m, const double *loads_t)
{
	static const double s[] = { 0, 3.6, 7.4, 0, 0 };
	memset(r, 0, sizeof(*r));
	r->n_axles = 5;
	for (int i = 0; i < 5; i++) {
		r->axles[i].spacing_m = i >= 3 ? tridem_spacing_m : s[i];
		r->axles[i].load_kn = loads_t[i] * T_KN;
		r->gvw_kn += r->axles[i].load_kn;
	}
	wim_group_axles(cfg.processing.group_spacing_m, r);
}

static void groups(void **state)
{
	const double l[] = { 6, 11, 8, 8, 8 };
	struct wim_vehicle_record r;
	semi(&r, 1.1, l);
	assert_int_equal(r.n_groups, 3);
	assert_int_equal(r.groups[0].n_axles, 1);
	assert_int_equal(r.groups[1].n_axles, 1);
	assert_int_equal(r.groups[2].first_axle, 2);
	assert_int_equal(r.groups[2].n_axles, 3);
	assert_float_equal(r.groups[2].load_kn, 24 * T_KN, 1e-9);
	assert_int_equal(r.axles[4].group, 2);
	/* truck + drawbar trailer: steer, tandem, single, single */
	struct wim_vehicle_record t = { 0 };
	const double sp[] = { 0, 3.9, 1.35, 4.0, 5.0 };
	t.n_axles = 5;
	for (int i = 0; i < 5; i++) {
		t.axles[i].spacing_m = sp[i];
		t.axles[i].load_kn = 50;
	}
	wim_group_axles(2.0, &t);
	assert_int_equal(t.n_groups, 4);
	assert_int_equal(t.groups[1].n_axles, 2);
	assert_int_equal(t.axles[2].group, 1);
	assert_int_equal(t.axles[3].group, 2);
	/* twelve single axles: more than the record's groups, the rest joins the last */
	struct wim_vehicle_record m = { 0 };
	m.n_axles = 12;
	for (int i = 1; i < 12; i++)
		m.axles[i].spacing_m = 3;
	wim_group_axles(2.0, &m);
	assert_int_equal(m.n_groups, WIM_RECORD_MAX_GROUPS);
	assert_int_equal(m.groups[WIM_RECORD_MAX_GROUPS - 1].n_axles, 12 - WIM_RECORD_MAX_GROUPS + 1);
}

static void limits_single_axle(void **state)
{
	struct wim_limits_cfg lim = cfg.limits;
	struct wim_vehicle_record r;
	/* default tolerance 10 %: a 10.8 t steer axle passes, 11.2 t is flagged */
	semi(&r, 1.31, (const double[]){ 10.8, 11, 7, 7, 7 });
	wim_check_limits(&lim, &r);
	assert_false(r.overload & WIM_OVERLOAD_AXLE);
	semi(&r, 1.31, (const double[]){ 11.2, 11, 7, 7, 7 });
	wim_check_limits(&lim, &r);
	assert_true(r.overload & WIM_OVERLOAD_AXLE);
	assert_float_equal(r.groups[0].limit_kn, 10 * T_KN, 1e-9);
	/* no tolerance: a single axle over 10 t is flagged, the drive axle may carry 11.5 t */
	lim.tolerance_rel = 0;
	semi(&r, 1.31, (const double[]){ 10.1, 11, 7, 7, 7 });
	wim_check_limits(&lim, &r);
	assert_true(r.overload & WIM_OVERLOAD_AXLE);
	semi(&r, 1.31, (const double[]){ 7, 11.4, 7, 7, 7 });
	wim_check_limits(&lim, &r);
	assert_false(r.overload & WIM_OVERLOAD_AXLE);
	assert_float_equal(r.groups[1].limit_kn, 11.5 * T_KN, 1e-9);
	semi(&r, 1.31, (const double[]){ 7, 11.6, 7, 7, 7 });
	wim_check_limits(&lim, &r);
	assert_true(r.overload & WIM_OVERLOAD_AXLE);
	assert_false(r.overload & (WIM_OVERLOAD_GROUP | WIM_OVERLOAD_GROSS));
	/* a trailer's single axle (not the second axle) is held to 10 t */
	struct wim_vehicle_record t = { 0 };
	const double sp[] = { 0, 4.5, 4.0, 5.0 }, ld[] = { 6, 10, 7, 10.4 };
	t.n_axles = 4;
	for (int i = 0; i < 4; i++) {
		t.axles[i].spacing_m = sp[i];
		t.axles[i].load_kn = ld[i] * T_KN;
		t.gvw_kn += t.axles[i].load_kn;
	}
	wim_group_axles(2.0, &t);
	wim_check_limits(&lim, &t);
	assert_true(t.overload & WIM_OVERLOAD_AXLE);
	/* a heavy transport of 12 axles 3 m apart: the axles beyond the record's 8 groups share
	 * the last, whose configuration has no limit; each is still held to a single axle's */
	struct wim_vehicle_record h = { 0 };
	h.n_axles = 12;
	for (int i = 0; i < 12; i++) {
		h.axles[i].spacing_m = i ? 3.0 : 0;
		h.axles[i].load_kn = (i == 10 ? 10.4 : 9) * T_KN;
		h.gvw_kn += h.axles[i].load_kn;
	}
	wim_group_axles(2.0, &h);
	assert_int_equal(h.n_groups, WIM_RECORD_MAX_GROUPS);
	wim_check_limits(&lim, &h);
	assert_true(h.overload & WIM_OVERLOAD_AXLE);
	h.axles[10].load_kn = 9 * T_KN;
	wim_check_limits(&lim, &h);
	assert_false(h.overload & WIM_OVERLOAD_AXLE);
	/* the other overload bits are the caller's */
	t.overload = 1u << 7;
	t.axles[3].load_kn = 9 * T_KN;
	t.gvw_kn -= 1.4 * T_KN; /* 31.6 t, under the 32 t of four axles */
	wim_check_limits(&lim, &t);
	assert_int_equal(t.overload, 1u << 7);
}

static void limits_tridem(void **state)
{
	struct wim_limits_cfg lim = cfg.limits;
	lim.tolerance_rel = 0;
	struct wim_vehicle_record r;
	/* 1.3 m: the boundary of the 21 t and 24 t rows; the higher limit applies */
	semi(&r, 1.3, (const double[]){ 7, 11, 7.8, 7.8, 7.8 });
	wim_check_limits(&lim, &r);
	assert_float_equal(r.groups[2].limit_kn, 24 * T_KN, 1e-9);
	assert_false(r.overload & (WIM_OVERLOAD_GROUP | WIM_OVERLOAD_AXLE));
	semi(&r, 1.3, (const double[]){ 7, 11, 8.4, 8.4, 8.4 });
	wim_check_limits(&lim, &r);
	assert_true(r.overload & WIM_OVERLOAD_GROUP);
	/* 8.4 t is above the tridem's 8 t per axle */
	assert_true(r.overload & WIM_OVERLOAD_AXLE);
	/* 23.4 t with one heavy axle: the group is legal, its heaviest axle is not */
	semi(&r, 1.3, (const double[]){ 7, 11, 8.6, 7.4, 7.4 });
	wim_check_limits(&lim, &r);
	assert_false(r.overload & WIM_OVERLOAD_GROUP);
	assert_true(r.overload & WIM_OVERLOAD_AXLE);
	/* a closer tridem: 21 t */
	semi(&r, 1.2, (const double[]){ 7, 11, 7.8, 7.8, 7.8 });
	wim_check_limits(&lim, &r);
	assert_float_equal(r.groups[2].limit_kn, 21 * T_KN, 1e-9);
	assert_true(r.overload & WIM_OVERLOAD_GROUP);
	/* tandem of a 3-axle truck at 1.35 m: 19 t */
	struct wim_vehicle_record t = { 0 };
	const double sp[] = { 0, 3.9, 1.35 }, ld[] = { 7.4, 9.25, 9.25 };
	t.n_axles = 3;
	for (int i = 0; i < 3; i++) {
		t.axles[i].spacing_m = sp[i];
		t.axles[i].load_kn = ld[i] * T_KN;
		t.gvw_kn += t.axles[i].load_kn;
	}
	wim_group_axles(2.0, &t);
	wim_check_limits(&lim, &t);
	assert_float_equal(t.groups[1].limit_kn, 19 * T_KN, 1e-9);
	assert_int_equal(t.overload, 0);
}

static void limits_gross(void **state)
{
	struct wim_vehicle_record r;
	/* a 40 t 5-axle articulated vehicle at 44.1 t, with the default 10 % tolerance */
	semi(&r, 1.31, (const double[]){ 7.1, 11.0, 8.6, 8.7, 8.7 });
	assert_float_equal(r.gvw_kn, 44.1 * T_KN, 1e-6);
	wim_check_limits(&cfg.limits, &r);
	assert_true(r.overload & WIM_OVERLOAD_GROSS);
	semi(&r, 1.31, (const double[]){ 7.0, 11.0, 8.6, 8.6, 8.6 }); /* 43.8 t */
	wim_check_limits(&cfg.limits, &r);
	assert_false(r.overload & WIM_OVERLOAD_GROSS);
	semi(&r, 1.31, (const double[]){ 6.0, 10.5, 7.8, 7.8, 7.8 }); /* 39.9 t */
	wim_check_limits(&cfg.limits, &r);
	assert_int_equal(r.overload, 0);
	/* no groups formed: every axle counts as single */
	r.n_groups = 0;
	r.axles[3].load_kn = 11.5 * T_KN;
	wim_check_limits(&cfg.limits, &r);
	assert_true(r.overload & WIM_OVERLOAD_AXLE);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(rig_types_classified),
		cmocka_unit_test(data_files_classified),
		cmocka_unit_test(unclassified),
		cmocka_unit_test(real_traffic_patterns),
		cmocka_unit_test(groups),
		cmocka_unit_test(limits_single_axle),
		cmocka_unit_test(limits_tridem),
		cmocka_unit_test(limits_gross),
	};
	return cmocka_run_group_tests(tests, setup, NULL);
}
