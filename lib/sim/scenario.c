/* scenario.c: scenario files (YAML) and their deterministic expansion into a plan of vehicle
 * passages and impulses: mixed traffic, reference runs, isolated hits. */
#include "wim/sim/scenario.h"

#include <libgen.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wim/sim/rng.h"

#define MIN_BUMPER_GAP_M 3.0 /* the closest two vehicles follow each other at any speed */

enum { PURPOSE_TRAFFIC = 1, PURPOSE_ROAD = 2, PURPOSE_REFERENCE = 3, PURPOSE_HITS = 4 };

const char *wim_scenario_kind_str(enum wim_scenario_kind k)
{
	switch (k) {
	case WIM_SCEN_TRAFFIC:
		return "traffic";
	case WIM_SCEN_REFERENCE:
		return "reference";
	case WIM_SCEN_HITS:
		return "hits";
	}
	return "?";
}

void wim_scenario_defaults(struct wim_scenario *s)
{
	memset(s, 0, sizeof(*s));
	s->kind = WIM_SCEN_TRAFFIC;
	s->seed = 1;
	wim_time_parse_utc("2026-06-01T06:00:00Z", &s->start_t_ns);
	s->duration_s = 60;
	s->sample_rate_hz = 5000;
	s->frame_samples = 250;
	snprintf(s->station_id, sizeof(s->station_id), "SIM-A9");
	snprintf(s->station_name, sizeof(s->station_name), "virtual test rig, A9-like joint");
	wim_road_params_default(&s->road);
	wim_sensor_params_default(&s->sensors);
	s->gap_amplitude_mm = 0;
	s->gap_period_s = 86400;
	s->approach_s = 2.5;
	s->run_gap_s = 15;
	s->impulse_kn = 20;
	s->impulse_ms = 2;
	s->impulse_margin_m = 0.2;
}

static int find_type(const struct wim_scenario *s, const char *name)
{
	for (int i = 0; i < s->n_types; i++)
		if (!strcmp(s->types[i].name, name))
			return i;
	return -1;
}

static int type_ref(struct wim_yctx *c, const struct wim_scenario *s, const struct wim_ynode *map,
		    const char *key)
{
	char name[WIM_VEH_NAME_LEN];
	const struct wim_ynode *n = wim_y_node(c, map, key, true);
	if (!wim_y_str(c, map, key, true, name, sizeof(name)))
		return 0;
	int t = find_type(s, name);
	if (t < 0)
		wim_y_error(c, n, "vehicle type '%s' is not listed under 'types'", name);
	return t < 0 ? 0 : t;
}

static void parse_speed(struct wim_yctx *c, const struct wim_ynode *n, struct wim_speed_spec *sp)
{
	static const char *const dists[] = { "normal", "uniform", NULL };
	if (!n)
		return;
	sp->dist = (enum wim_speed_dist)wim_y_enum(c, n, "dist", false, sp->dist, dists);
	sp->mean_kmh = wim_y_num(c, n, "mean", false, sp->mean_kmh, 0, 250);
	sp->sd_kmh = wim_y_num(c, n, "sd", false, sp->sd_kmh, 0, 100);
	sp->min_kmh = wim_y_num(c, n, "min", false, sp->min_kmh, 1, 250);
	sp->max_kmh = wim_y_num(c, n, "max", false, sp->max_kmh, 1, 250);
	if (!c->err && sp->max_kmh < sp->min_kmh)
		wim_y_error(c, n, "speed: max must not be below min");
	wim_y_check_unused(c, n);
}

static void parse_lane(struct wim_yctx *c, struct wim_scenario *s, const struct wim_ynode *ln,
		       const struct wim_joint_params *joint_default, struct wim_scen_lane *l, int index)
{
	l->lane = (int)wim_y_int(c, ln, "lane", true, index + 1, 1, WIM_MAX_LANES);
	l->joint = *joint_default;
	l->joint.geom.segment_y0_m = (l->lane - 1) * joint_default->geom.segment_length_m;
	const struct wim_ynode *jn = wim_y_map(c, ln, "joint", false);
	if (jn)
		wim_joint_params_parse(c, jn, &l->joint);
	l->joint.geom.segment_y0_m = wim_y_num(c, ln, "y0_m", false, l->joint.geom.segment_y0_m, -100, 100);
	l->flow_veh_h = wim_y_num(c, ln, "flow_veh_h", false, 600, 0, 4000);
	l->min_gap_s = wim_y_num(c, ln, "min_gap_s", false, 0.8, 0.05, 60);
	l->straddle_fraction = wim_y_num(c, ln, "straddle_fraction", false, 0, 0, 1);
	l->braking_fraction = wim_y_num(c, ln, "braking_fraction", false, 0, 0, 1);
	l->offset_mean_m = 0;
	l->offset_sd_m = 0.2;
	const struct wim_ynode *off = wim_y_map(c, ln, "offset_m", false);
	if (off) {
		l->offset_mean_m = wim_y_num(c, off, "mean", false, 0, -1.5, 1.5);
		l->offset_sd_m = wim_y_num(c, off, "sd", false, 0.2, 0, 1.0);
		wim_y_check_unused(c, off);
	}
	const struct wim_ynode *mix = wim_y_seq(c, ln, "mix", s->kind != WIM_SCEN_REFERENCE);
	if (mix) {
		if (mix->n > WIM_SCEN_MAX_TYPES) {
			wim_y_error(c, mix, "at most %d mix entries", WIM_SCEN_MAX_TYPES);
			return;
		}
		double total = 0;
		for (size_t i = 0; i < mix->n && !c->err; i++) {
			const struct wim_ynode *m = mix->items[i];
			struct wim_mix_entry *e = &l->mix[l->n_mix++];
			e->type = type_ref(c, s, m, "type");
			e->share = wim_y_num(c, m, "share", true, 0, 0, 1);
			bool heavy = !c->err && s->types[e->type].n_axles > 2;
			e->speed = (struct wim_speed_spec){ WIM_SPEED_NORMAL, heavy ? 85 : 110,
							    heavy ? 6 : 15, 20, heavy ? 100 : 160 };
			parse_speed(c, wim_y_map(c, m, "speed_kmh", false), &e->speed);
			total += e->share;
			wim_y_check_unused(c, m);
		}
		if (!c->err && !(total > 0))
			wim_y_error(c, mix, "the shares of the mix must not all be 0");
	}
	wim_y_check_unused(c, ln);
}

int wim_scenario_parse(const char *path, struct wim_yctx *c, const struct wim_ynode *root,
		       struct wim_scenario *s)
{
	static const char *const kinds[] = { "traffic", "reference", "hits", NULL };
	wim_scenario_defaults(s);
	snprintf(s->path, sizeof(s->path), "%s", path);
	s->kind = (enum wim_scenario_kind)wim_y_enum(c, root, "kind", true, 0, kinds);
	s->seed = (uint64_t)wim_y_int(c, root, "seed", false, 1, 0, INT32_MAX);
	char tbuf[64];
	const struct wim_ynode *tn = wim_y_node(c, root, "start_time", false);
	if (wim_y_str(c, root, "start_time", false, tbuf, sizeof(tbuf)) &&
	    wim_time_parse_utc(tbuf, &s->start_t_ns) != 0)
		wim_y_error(c, tn, "start_time must look like 2026-06-01T06:00:00Z");
	s->duration_s = wim_y_num(c, root, "duration_s", s->kind != WIM_SCEN_REFERENCE, 60, 1, 30 * 86400.0);
	s->sample_rate_hz = (uint32_t)wim_y_int(c, root, "sample_rate_hz", false, 5000, 500, 100000);
	s->frame_samples = (int)wim_y_int(c, root, "frame_samples", false, 250, 1, 65535);
	s->approach_s = wim_y_num(c, root, "approach_s", false, s->approach_s, 0.2, 30);
	s->run_gap_s = wim_y_num(c, root, "run_gap_s", false, s->run_gap_s, 1, 3600);
	const struct wim_ynode *st = wim_y_map(c, root, "station", false);
	if (st) {
		wim_y_str(c, st, "id", false, s->station_id, sizeof(s->station_id));
		wim_y_str(c, st, "name", false, s->station_name, sizeof(s->station_name));
		wim_y_check_unused(c, st);
	}

	/* vehicle types from data files next to the scenario */
	char dirbuf[256], pathcopy[256];
	snprintf(pathcopy, sizeof(pathcopy), "%s", path);
	char vdir[256] = "../vehicles";
	wim_y_str(c, root, "vehicle_dir", false, vdir, sizeof(vdir));
	snprintf(dirbuf, sizeof(dirbuf), "%s", dirname(pathcopy));
	const struct wim_ynode *types = wim_y_seq(c, root, "types", true);
	if (types && types->n > WIM_SCEN_MAX_TYPES)
		return wim_y_error(c, types, "at most %d vehicle types", WIM_SCEN_MAX_TYPES);
	for (size_t i = 0; types && i < types->n && !c->err; i++) {
		const struct wim_ynode *tn2 = types->items[i];
		if (tn2->type != WIM_Y_SCALAR)
			return wim_y_error(c, tn2, "types: expected a vehicle name");
		char file[600];
		if (vdir[0] == '/')
			snprintf(file, sizeof(file), "%s/%s.yaml", vdir, tn2->value);
		else
			snprintf(file, sizeof(file), "%s/%s/%s.yaml", dirbuf, vdir, tn2->value);
		int r = wim_veh_params_load(file, &s->types[s->n_types], c->diag);
		if (r) {
			c->err = r;
			return r;
		}
		s->n_types++;
	}

	struct wim_joint_params joint;
	wim_joint_params_default(&joint);
	const struct wim_ynode *jn = wim_y_map(c, root, "joint", false);
	if (jn)
		wim_joint_params_parse(c, jn, &joint);
	const struct wim_ynode *rn = wim_y_map(c, root, "road", false);
	if (rn)
		wim_road_params_parse(c, rn, &s->road);
	const struct wim_ynode *sn = wim_y_map(c, root, "sensors", false);
	if (sn)
		wim_sensor_params_parse(c, sn, &s->sensors);
	const struct wim_ynode *gn = wim_y_map(c, root, "gap", false);
	if (gn) {
		s->gap_amplitude_mm = wim_y_num(c, gn, "amplitude_mm", false, 0, 0, 50);
		s->gap_period_s = wim_y_num(c, gn, "period_s", false, 86400, 60, 1e8);
		wim_y_check_unused(c, gn);
	}
	const struct wim_ynode *lanes = wim_y_seq(c, root, "lanes", true);
	if (lanes && (lanes->n < 1 || lanes->n > WIM_MAX_LANES))
		return wim_y_error(c, lanes, "lanes: 1 to %d lanes", WIM_MAX_LANES);
	for (size_t i = 0; lanes && i < lanes->n && !c->err; i++) {
		parse_lane(c, s, lanes->items[i], &joint, &s->lanes[i], (int)i);
		for (size_t k = 0; k < i && !c->err; k++)
			if (s->lanes[k].lane == s->lanes[i].lane)
				wim_y_error(c, lanes->items[i], "lane %d is listed twice", s->lanes[i].lane);
		if (!c->err) {
			struct wim_diag jd;
			if (wim_joint_params_check(&s->lanes[i].joint, &jd))
				wim_y_error(c, lanes->items[i], "%s", jd.msg);
		}
		s->n_lanes++;
	}

	const struct wim_ynode *runs = wim_y_seq(c, root, "runs", s->kind == WIM_SCEN_REFERENCE);
	if (runs && runs->n > WIM_SCEN_MAX_RUNS)
		return wim_y_error(c, runs, "at most %d runs", WIM_SCEN_MAX_RUNS);
	for (size_t i = 0; runs && i < runs->n && !c->err; i++) {
		const struct wim_ynode *rn2 = runs->items[i];
		struct wim_scen_run *run = &s->runs[s->n_runs++];
		run->type = type_ref(c, s, rn2, "type");
		run->lane = (int)wim_y_int(c, rn2, "lane", false, 1, 1, WIM_MAX_LANES);
		run->n_speeds = wim_y_num_array(c, rn2, "speeds_kmh", true, run->speeds_kmh, 1, 16, 0, 200);
		run->passes = (int)wim_y_int(c, rn2, "passes", false, 1, 1, 100);
		run->offset_m = wim_y_num(c, rn2, "offset_m", false, 0, -1.5, 1.5);
		run->offset_sd_m = wim_y_num(c, rn2, "offset_sd_m", false, 0.1, 0, 1);
		bool found = false;
		for (int l = 0; l < s->n_lanes; l++)
			found |= s->lanes[l].lane == run->lane;
		if (!c->err && !found)
			wim_y_error(c, rn2, "run on lane %d, which is not in 'lanes'", run->lane);
		wim_y_check_unused(c, rn2);
	}
	const struct wim_ynode *imp = wim_y_map(c, root, "impulses", false);
	if (imp) {
		s->impulses_per_lane = (int)wim_y_int(c, imp, "per_lane", false, 10, 0, 10000);
		s->impulse_kn = wim_y_num(c, imp, "force_kn", false, s->impulse_kn, 0.1, 500);
		s->impulse_ms = wim_y_num(c, imp, "duration_ms", false, s->impulse_ms, 0.2, 50);
		s->impulse_margin_m = wim_y_num(c, imp, "margin_m", false, s->impulse_margin_m, 0, 1);
		wim_y_check_unused(c, imp);
	}
	wim_y_check_unused(c, root);
	return c->err;
}

int wim_scenario_load(const char *path, struct wim_scenario *ret, struct wim_diag *diag)
{
	struct wim_ydoc *doc;
	int r = wim_ydoc_load_file(path, &doc, diag);
	if (r)
		return r;
	struct wim_yctx c;
	wim_yctx_init(&c, doc, diag);
	r = wim_scenario_parse(path, &c, wim_ydoc_root(doc), ret);
	wim_ydoc_free(doc);
	return r;
}

/* ---- planning ---- */

static int add_passage(struct wim_plan *p, const struct wim_passage *ps)
{
	if (p->n_passages == p->cap_passages) {
		int nc = p->cap_passages ? 2 * p->cap_passages : 256;
		struct wim_passage *np = realloc(p->passages, sizeof(*np) * (size_t)nc);
		if (!np)
			return -ENOMEM;
		p->passages = np;
		p->cap_passages = nc;
	}
	p->passages[p->n_passages++] = *ps;
	return 0;
}

static int add_impulse(struct wim_plan *p, const struct wim_impulse *im)
{
	if (p->n_impulses == p->cap_impulses) {
		int nc = p->cap_impulses ? 2 * p->cap_impulses : 64;
		struct wim_impulse *ni = realloc(p->impulses, sizeof(*ni) * (size_t)nc);
		if (!ni)
			return -ENOMEM;
		p->impulses = ni;
		p->cap_impulses = nc;
	}
	p->impulses[p->n_impulses++] = *im;
	return 0;
}

void wim_plan_free(struct wim_plan *p)
{
	free(p->passages);
	free(p->impulses);
	memset(p, 0, sizeof(*p));
}

static double draw_speed_kmh(struct wim_rng *r, const struct wim_speed_spec *sp)
{
	if (sp->dist == WIM_SPEED_UNIFORM)
		return wim_rng_range(r, sp->min_kmh, sp->max_kmh);
	for (int tries = 0; tries < 100; tries++) {
		double v = sp->mean_kmh + sp->sd_kmh * wim_rng_normal(r);
		if (v >= sp->min_kmh && v <= sp->max_kmh)
			return v;
	}
	return fmin(fmax(sp->mean_kmh, sp->min_kmh), sp->max_kmh);
}

static double wheelbase_m(const struct wim_veh_params *vp)
{
	/* first to last axle along the vehicle, from the bodies' layout */
	double x_cg[WIM_VEH_MAX_BODIES] = { 0 };
	for (int i = 0; i < vp->n_bodies; i++)
		x_cg[i] = vp->bodies[i].x_cg_m;
	for (int k = 0; k < vp->n_couplings; k++) {
		const struct wim_veh_coupling *cp = &vp->couplings[k];
		x_cg[cp->body_b] = x_cg[cp->body_a] + cp->x_a_m - cp->x_b_m;
	}
	double first = x_cg[vp->axles[0].body] + vp->axles[0].x_m;
	double last = x_cg[vp->axles[vp->n_axles - 1].body] + vp->axles[vp->n_axles - 1].x_m;
	return first - last;
}

static void draw_payload(struct wim_rng *r, const struct wim_veh_params *vp, double *payload)
{
	for (int b = 0; b < WIM_VEH_MAX_BODIES; b++)
		payload[b] = b < vp->n_bodies ? wim_rng_range(r, vp->bodies[b].payload_min_kg,
							      vp->bodies[b].payload_max_kg)
					      : 0;
}

/* time the vehicle occupies the joint: from its first axle to its last axle at x = 0 */
static double occupancy_s(const struct wim_scenario *s, const struct wim_passage *ps)
{
	return wheelbase_m(&s->types[ps->type]) / ps->speed_mps;
}

static const struct wim_scen_lane *lane_by_number(const struct wim_scenario *s, int lane)
{
	for (int i = 0; i < s->n_lanes; i++)
		if (s->lanes[i].lane == lane)
			return &s->lanes[i];
	return NULL;
}

static void place_laterally(const struct wim_scenario *s, const struct wim_scen_lane *l, struct wim_rng *r,
			    double offset_m, struct wim_passage *ps)
{
	const struct wim_joint_geometry *g = &l->joint.geom;
	ps->offset_m = offset_m;
	ps->y_center_m = g->segment_y0_m + 0.5 * g->segment_length_m + offset_m;
	(void)s;
	(void)r;
}

static int plan_traffic_lane(const struct wim_scenario *s, const struct wim_scen_lane *l, int li,
			     struct wim_plan *p, bool hits)
{
	struct wim_rng r;
	wim_rng_seed(&r, wim_rng_derive(s->seed, hits ? PURPOSE_HITS : PURPOSE_TRAFFIC, (uint64_t)l->lane));
	double total = 0;
	for (int i = 0; i < l->n_mix; i++)
		total += l->mix[i].share;
	if (total <= 0 || (!hits && l->flow_veh_h <= 0))
		return 0;
	double mean_headway_s = hits ? s->run_gap_s : 3600.0 / l->flow_veh_h;
	double t = s->approach_s + wim_rng_uniform(&r) * fmin(mean_headway_s, 10.0);
	double prev_end = -1e9, prev_rear_m = 0;
	const struct wim_scen_lane *left = lane_by_number(s, l->lane - 1),
				   *right = lane_by_number(s, l->lane + 1);
	for (;;) {
		struct wim_passage ps = { 0 };
		double u = wim_rng_uniform(&r) * total, acc = 0;
		int m = 0;
		for (; m < l->n_mix - 1; m++) {
			acc += l->mix[m].share;
			if (u < acc)
				break;
		}
		ps.type = l->mix[m].type;
		ps.lane = l->lane;
		double v_kmh = draw_speed_kmh(&r, &l->mix[m].speed);
		ps.speed_mps = v_kmh / 3.6;
		draw_payload(&r, &s->types[ps.type], ps.payload_kg);
		double offset = l->offset_mean_m + l->offset_sd_m * wim_rng_normal(&r);
		offset = fmax(-0.9, fmin(0.9, offset));
		if (!hits && wim_rng_uniform(&r) < l->straddle_fraction && (left || right)) {
			/* centre line near the boundary to a neighbour lane segment */
			bool to_right = right && (!left || wim_rng_uniform(&r) < 0.5);
			double half = 0.5 * l->joint.geom.segment_length_m;
			offset = (to_right ? half : -half) + 0.15 * wim_rng_normal(&r);
			ps.straddling = 1;
		}
		if (!hits && v_kmh > 40 && wim_rng_uniform(&r) < l->braking_fraction)
			ps.accel_mps2 = -wim_rng_range(&r, 1.0, 3.0);
		place_laterally(s, l, &r, offset, &ps);
		double gap = hits ? s->run_gap_s * wim_rng_range(&r, 0.8, 1.2)
				  : wim_rng_exponential(&r, mean_headway_s);
		t += gap;
		/* at least min_gap_s between the last axle of one and the first of the next, and room
		 * for both overhangs and a bumper gap: vehicles do not overlap in slow traffic */
		double gap_s = fmax(l->min_gap_s,
				    (prev_rear_m + s->types[ps.type].front_overhang_m + MIN_BUMPER_GAP_M) /
					    ps.speed_mps);
		if (t < prev_end + gap_s)
			t = prev_end + gap_s;
		if (t > s->duration_s - 3.0)
			break;
		ps.t_joint_ns = s->start_t_ns + (int64_t)llround(t * 1e9);
		prev_end = t + occupancy_s(s, &ps);
		prev_rear_m = s->types[ps.type].rear_overhang_m;
		int e = add_passage(p, &ps);
		if (e)
			return e;
	}
	(void)li;
	return 0;
}

static int cmp_passage(const void *a, const void *b)
{
	const struct wim_passage *x = a, *y = b;
	if (x->t_joint_ns != y->t_joint_ns)
		return x->t_joint_ns < y->t_joint_ns ? -1 : 1;
	return x->lane - y->lane;
}

/* A straddling vehicle also occupies the neighbour segment: drop neighbour-lane passages
 * that would overlap it, so that the ground truth stays unambiguous. */
static void clear_around_straddlers(const struct wim_scenario *s, struct wim_plan *p)
{
	int w = 0;
	for (int i = 0; i < p->n_passages; i++) {
		const struct wim_passage *ps = &p->passages[i];
		bool drop = false;
		for (int k = 0; k < p->n_passages && !drop; k++) {
			const struct wim_passage *st = &p->passages[k];
			if (k == i || !st->straddling || st->lane == ps->lane ||
			    abs(st->lane - ps->lane) != 1)
				continue;
			double t0 = (double)(st->t_joint_ns - s->start_t_ns) * 1e-9 - 1.0;
			double t1 = t0 + 2.0 + occupancy_s(s, st);
			double u0 = (double)(ps->t_joint_ns - s->start_t_ns) * 1e-9,
			       u1 = u0 + occupancy_s(s, ps);
			drop = !ps->straddling && u1 > t0 && u0 < t1;
		}
		if (!drop)
			p->passages[w++] = p->passages[i];
	}
	p->n_passages = w;
}

static int plan_reference(const struct wim_scenario *s, struct wim_plan *p)
{
	struct wim_rng r;
	wim_rng_seed(&r, wim_rng_derive(s->seed, PURPOSE_REFERENCE, 0));
	double t = s->approach_s + 1.0;
	for (int pass = 0; pass < WIM_SCEN_MAX_RUNS * 100; pass++) {
		bool any = false;
		for (int i = 0; i < s->n_runs; i++) {
			const struct wim_scen_run *run = &s->runs[i];
			if (pass >= run->passes)
				continue;
			for (int k = 0; k < run->n_speeds; k++) {
				any = true;
				struct wim_passage ps = { 0 };
				ps.type = run->type;
				ps.lane = run->lane;
				ps.speed_mps = run->speeds_kmh[k] / 3.6;
				draw_payload(&r, &s->types[ps.type], ps.payload_kg);
				double off = run->offset_m + run->offset_sd_m * wim_rng_normal(&r);
				place_laterally(s, lane_by_number(s, run->lane), &r,
						fmax(-0.9, fmin(0.9, off)), &ps);
				ps.t_joint_ns = s->start_t_ns + (int64_t)llround(t * 1e9);
				t += occupancy_s(s, &ps) + s->run_gap_s;
				int e = add_passage(p, &ps);
				if (e)
					return e;
			}
		}
		if (!any)
			break;
	}
	return 0;
}

static int plan_impulses(const struct wim_scenario *s, struct wim_plan *p)
{
	/* in the quiet time between passages of each lane */
	for (int li = 0; li < s->n_lanes; li++) {
		const struct wim_scen_lane *l = &s->lanes[li];
		struct wim_rng r;
		wim_rng_seed(&r, wim_rng_derive(s->seed, PURPOSE_HITS, 1000 + (uint64_t)l->lane));
		int64_t prev = s->start_t_ns + (int64_t)(1e9 * s->approach_s);
		int made = 0;
		double margin_m = fmin(s->impulse_margin_m, 0.45 * l->joint.geom.segment_length_m);
		for (int i = 0; i <= p->n_passages && made < s->impulses_per_lane; i++) {
			if (i < p->n_passages && p->passages[i].lane != l->lane)
				continue;
			int64_t next = i < p->n_passages ? p->passages[i].t_joint_ns
							 : s->start_t_ns + (int64_t)(1e9 * s->duration_s);
			if (next - prev > (int64_t)(6e9)) {
				struct wim_impulse im = {
					.lane = l->lane,
					.t_ns = prev + (next - prev) / 2,
					.lamella =
						(int)(wim_rng_u64(&r) % (uint64_t)l->joint.geom.n_lamellae),
					.y_m = wim_rng_range(&r, margin_m,
							     l->joint.geom.segment_length_m - margin_m),
					.force_n = s->impulse_kn * 1e3 * wim_rng_range(&r, 0.7, 1.3),
					.duration_s = s->impulse_ms * 1e-3,
				};
				int e = add_impulse(p, &im);
				if (e)
					return e;
				made++;
			}
			if (i < p->n_passages)
				prev = p->passages[i].t_joint_ns +
				       (int64_t)(1e9 * (occupancy_s(s, &p->passages[i]) + 1.0));
		}
	}
	return 0;
}

int wim_scenario_plan(const struct wim_scenario *s, struct wim_plan *ret)
{
	struct wim_plan p = { 0 };
	int e = 0;
	if (s->kind == WIM_SCEN_REFERENCE) {
		e = plan_reference(s, &p);
	} else {
		for (int li = 0; li < s->n_lanes && !e; li++)
			e = plan_traffic_lane(s, &s->lanes[li], li, &p, s->kind == WIM_SCEN_HITS);
	}
	if (e) {
		wim_plan_free(&p);
		return e;
	}
	qsort(p.passages, (size_t)p.n_passages, sizeof(*p.passages), cmp_passage);
	clear_around_straddlers(s, &p);
	if (s->kind == WIM_SCEN_HITS && (e = plan_impulses(s, &p))) {
		wim_plan_free(&p);
		return e;
	}
	int64_t end = s->start_t_ns + (int64_t)llround(s->duration_s * 1e9);
	for (int i = 0; i < p.n_passages; i++) {
		struct wim_passage *ps = &p.passages[i];
		ps->id = (uint32_t)(i + 1);
		ps->seed = wim_rng_derive(s->seed, PURPOSE_ROAD, ps->id);
		int64_t done = ps->t_joint_ns + (int64_t)llround((occupancy_s(s, ps) + 1.5) * 1e9);
		if (done > end)
			end = done;
	}
	p.end_t_ns = end;
	*ret = p;
	return 0;
}
