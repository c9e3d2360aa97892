/* rig.c: the virtual test rig's time loop. All lanes advance together, one sample at a time:
 * vehicles near the joint step at the sample rate and load the lamellae through their tyre
 * patches; vehicles on the run-up step at a coarser rate; each lane segment's joint model
 * steps (or stays at rest cheaply when idle); the sensor model turns bearing forces and the
 * gap width into frames. */
#include "wim/sim/rig.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wim/sim/contact.h"
#include "wim/sim/rng.h"

#define COARSE_RATIO 5 /* run-up steps every 5th sample (1 kHz at 5 kHz) */
#define CH_PER_LANE_MAX (2 * WIM_MAX_BARS + 1)
#define FINE_MARGIN_M 1.5 /* fine stepping from this far before the joint edge */
#define DONE_MARGIN_M 1.0 /* a passage ends when its last axle is this far beyond the joint */
#define ENVELOPE_PATCH_M 0.2
#define CENTROID_MIN_N 1.0 /* the load centroid is followed while the lamellae carry more */

struct tyre {
	int lane_index; /* segment it rolls on, -1 if none */
	double y_local_m;
};

struct active {
	const struct wim_passage *ps;
	const struct wim_veh_params *vp;
	struct wim_veh *veh;
	struct wim_road_profile road;
	int n_axles;
	double pos_m[WIM_VEH_MAX_AXLES];
	int tps[WIM_VEH_MAX_AXLES];
	struct tyre tyre[WIM_VEH_MAX_AXLES][2][2]; /* axle, side (0 left), tyre of a dual */
	double zr[2][WIM_VEH_MAX_AXLES]; /* road heights at the last step */
	double force[2][WIM_VEH_MAX_AXLES];
	int64_t t_prev_ns;
	/* ground truth accumulators */
	double sum_n[2][WIM_VEH_MAX_AXLES]; /* Σ force · share carried by the lamellae */
	double sum_w[2][WIM_VEH_MAX_AXLES]; /* Σ share */
	/* Σ load and Σ load · t (s after the passage's joint time) per lamella, for the moments */
	double lam_w[WIM_VEH_MAX_AXLES][WIM_MAX_LAMELLAE], lam_t[WIM_VEH_MAX_AXLES][WIM_MAX_LAMELLAE];
	int n_on[WIM_VEH_MAX_AXLES];
	/* the applied loads' centroid along the direction of travel at the last step (m, s after
	 * the passage's joint time), and its passages over the middle lamella's gap centres */
	double cen_y[WIM_VEH_MAX_AXLES], cen_t[WIM_VEH_MAX_AXLES];
	double cen_pass[WIM_VEH_MAX_AXLES][2];
	bool cen_seen[WIM_VEH_MAX_AXLES], cen_found[WIM_VEH_MAX_AXLES][2];
	int lanes_mask;
	int parked;
};

struct lane_state {
	int lane;
	struct wim_joint_geometry geom;
	struct wim_joint *joint;
	struct wim_joint_surface surface;
	int n_bearings, n_ch;
	double preload_n[WIM_JOINT_MAX_BEARINGS];
	double bearing_n[WIM_JOINT_MAX_BEARINGS];
	double drift_kn[CH_PER_LANE_MAX];
	double temp_sign[CH_PER_LANE_MAX];
	double stuck_kn[CH_PER_LANE_MAX];
	int fault_of[CH_PER_LANE_MAX]; /* active fault index or -1, refreshed per frame */
	char names[CH_PER_LANE_MAX][WIM_NAME_LEN];
	double gap_m;
	int loaded;
	struct wim_rng noise;
	float *frame;
	double scale[CH_PER_LANE_MAX];
	/* the loads applied this sample by the left and the right wheels, and Σ load · place
	 * across the segment per side (wim_rig_sink.loads) */
	double lamella_n[2][WIM_MAX_LAMELLAE], side_ny[2], lamella_s_n[WIM_MAX_LAMELLAE][WIM_RIG_S_POWERS];
};

/* a force f_n on lamella j at y_m across the segment into its Σ f · s^e */
static void add_s_moments(struct lane_state *ls, int j, double y_m, double f_n)
{
	double sp = y_m / ls->geom.segment_length_m - 0.5, sk = 1;
	for (int e = 0; e < WIM_RIG_S_POWERS; e++, sk *= sp)
		ls->lamella_s_n[j][e] += f_n * sk;
}

struct wim_rig {
	const struct wim_scenario *s;
	const struct wim_plan *plan;
	int n_lanes;
	struct lane_state lanes[WIM_MAX_LANES];
	int n_active, cap_active;
	struct active *active;
	int next_passage;
	uint64_t k; /* sample index */
	int in_frame;
	double dt;
	struct wim_rig_stats stats;
	int64_t end_ns;
};

static int64_t sample_t_ns(const struct wim_rig *r, uint64_t k)
{
	return r->s->start_t_ns + (int64_t)((k * (uint64_t)1000000000) / r->s->sample_rate_hz);
}

int64_t wim_rig_now_ns(const struct wim_rig *r)
{
	return sample_t_ns(r, r->k);
}

int wim_rig_done(const struct wim_rig *r)
{
	return sample_t_ns(r, r->k) >= r->end_ns && r->in_frame == 0;
}

void wim_rig_stats(const struct wim_rig *r, struct wim_rig_stats *ret)
{
	*ret = r->stats;
}

static double gap_at(const struct wim_rig *r, const struct lane_state *ls, int64_t t_ns)
{
	const struct wim_scenario *s = r->s;
	double t = (double)(t_ns - s->start_t_ns) * 1e-9;
	double amp_per_gap_m = s->gap_amplitude_mm * 1e-3 / (ls->geom.n_lamellae + 1);
	return ls->geom.gap_nominal_m + amp_per_gap_m * sin(2 * M_PI * t / s->gap_period_s);
}

void wim_rig_free(struct wim_rig *r)
{
	if (!r)
		return;
	for (int i = 0; i < r->n_active; i++) {
		wim_veh_free(r->active[i].veh);
		wim_road_profile_free(&r->active[i].road);
	}
	free(r->active);
	for (int l = 0; l < r->n_lanes; l++) {
		wim_joint_free(r->lanes[l].joint);
		free(r->lanes[l].frame);
	}
	free(r);
}

int wim_rig_create(const struct wim_scenario *s, const struct wim_plan *plan, struct wim_rig **ret,
		   struct wim_diag *diag)
{
	struct wim_rig *r = calloc(1, sizeof(*r));
	if (!r)
		return -ENOMEM;
	r->s = s;
	r->plan = plan;
	r->dt = 1.0 / s->sample_rate_hz;
	r->end_ns = plan->end_t_ns;
	r->n_lanes = s->n_lanes;
	int e = 0;
	for (int l = 0; l < s->n_lanes; l++) {
		struct lane_state *ls = &r->lanes[l];
		ls->lane = s->lanes[l].lane;
		ls->geom = s->lanes[l].joint.geom;
		if ((e = wim_joint_create(&s->lanes[l].joint, s->sample_rate_hz, &ls->joint, diag)))
			goto fail;
		ls->n_bearings = wim_joint_n_bearings(ls->joint);
		ls->n_ch = ls->n_bearings + 1;
		wim_joint_preload(ls->joint, ls->preload_n);
		memcpy(ls->bearing_n, ls->preload_n, sizeof(ls->preload_n));
		ls->frame = calloc((size_t)s->frame_samples * ls->n_ch, sizeof(float));
		if (!ls->frame) {
			e = -ENOMEM;
			goto fail;
		}
		wim_rng_seed(&ls->noise, wim_rng_derive(s->seed, 77, (uint64_t)ls->lane));
		for (int c = 0; c < ls->n_ch; c++) {
			if (c < ls->n_bearings)
				snprintf(ls->names[c], WIM_NAME_LEN, "L%d_B%d_%c", ls->lane, c / 2 + 1,
					 c % 2 ? 'R' : 'F');
			else
				snprintf(ls->names[c], WIM_NAME_LEN, "L%d_GAP", ls->lane);
			ls->temp_sign[c] = wim_rng_uniform(&ls->noise) < 0.5 ? -1.0 : 1.0;
			ls->scale[c] = c < ls->n_bearings ? s->sensors.kn_per_count : 0.001;
			ls->fault_of[c] = -1;
		}
		ls->gap_m = gap_at(r, ls, s->start_t_ns);
		wim_joint_surface_at(&ls->geom, ls->gap_m, &ls->surface);
	}
	*ret = r;
	return 0;
fail:
	wim_rig_free(r);
	return e;
}

void wim_rig_meta(const struct wim_rig *r, struct wim_capture_meta *m)
{
	const struct wim_scenario *s = r->s;
	memset(m, 0, sizeof(*m));
	snprintf(m->station_id, sizeof(m->station_id), "%s", s->station_id);
	snprintf(m->station_name, sizeof(m->station_name), "%s", s->station_name);
	snprintf(m->generator, sizeof(m->generator), "wim-sim %s", wim_scenario_kind_str(s->kind));
	m->seed = s->seed;
	m->n_streams = m->n_lanes = r->n_lanes;
	for (int l = 0; l < r->n_lanes; l++) {
		const struct lane_state *ls = &r->lanes[l];
		struct wim_stream_meta *sm = &m->streams[l];
		sm->stream_id = (uint32_t)ls->lane;
		sm->sample_rate_hz = s->sample_rate_hz;
		sm->encoding = s->sensors.encoding;
		sm->n_channels = ls->n_ch;
		for (int c = 0; c < ls->n_ch; c++) {
			struct wim_channel_meta *ch = &sm->ch[c];
			snprintf(ch->name, sizeof(ch->name), "%s", ls->names[c]);
			ch->lane = ls->lane;
			ch->bar = c < ls->n_bearings ? c / 2 + 1 : 0;
			ch->end = c < ls->n_bearings ? (c % 2 ? WIM_END_REAR : WIM_END_FRONT) : WIM_END_GAP;
			snprintf(ch->unit, sizeof(ch->unit), "%s", c < ls->n_bearings ? "kN" : "mm");
			ch->scale = s->sensors.encoding == WIM_ENC_I32_COUNTS ? ls->scale[c] : 1.0;
			ch->offset = 0;
		}
		m->lanes[l].lane = ls->lane;
		m->lanes[l].joint = ls->geom;
	}
}

/* ---- vehicles ---- */

struct pave_ctx {
	const struct wim_road_profile *road;
	int side;
	int direction;
};

static double pavement_z(void *ctx, double x_joint_m)
{
	const struct pave_ctx *p = ctx;
	return wim_road_height(p->road, p->side, p->direction * x_joint_m);
}

static int lane_index_at(const struct wim_rig *r, double y_m, double *ret_local)
{
	for (int l = 0; l < r->n_lanes; l++) {
		const struct wim_joint_geometry *g = &r->lanes[l].geom;
		double yl = y_m - g->segment_y0_m;
		if (yl >= 0 && yl <= g->segment_length_m) {
			*ret_local = yl;
			return l;
		}
	}
	return -1;
}

static double front_x_m(const struct active *a, int64_t t_ns)
{
	if (a->parked)
		return a->ps->park_x_m;
	double tau = (double)(t_ns - a->ps->t_joint_ns) * 1e-9;
	return a->ps->speed_mps * tau + 0.5 * a->ps->accel_mps2 * tau * tau;
}

static int activate(struct wim_rig *r, const struct wim_passage *ps, struct wim_diag *diag)
{
	if (r->n_active == r->cap_active) {
		int nc = r->cap_active ? 2 * r->cap_active : 16;
		struct active *na = realloc(r->active, sizeof(*na) * (size_t)nc);
		if (!na)
			return -ENOMEM;
		r->active = na;
		r->cap_active = nc;
	}
	struct active *a = &r->active[r->n_active];
	memset(a, 0, sizeof(*a));
	a->ps = ps;
	a->vp = &r->s->types[ps->type];
	a->parked = ps->speed_mps == 0;
	int e = wim_veh_create(a->vp, ps->payload_kg, &a->veh, diag);
	if (e)
		return e;
	a->n_axles = wim_veh_n_axles(a->veh);
	double track = 0;
	for (int i = 0; i < a->n_axles; i++) {
		const struct wim_veh_axle_params *ap = &a->vp->axles[i];
		a->pos_m[i] = wim_veh_axle_pos_m(a->veh, i);
		a->tps[i] = ap->tyres_per_side < 1 ? 1 : (ap->tyres_per_side > 2 ? 2 : ap->tyres_per_side);
		track = fmax(track, ap->track_m);
		for (int side = 0; side < 2; side++) {
			double yw = ps->y_center_m + (side ? 0.5 : -0.5) * ap->track_m;
			for (int t = 0; t < a->tps[i]; t++) {
				double y = a->tps[i] == 2 ? yw + (t ? 0.5 : -0.5) * ap->dual_spacing_m : yw;
				struct tyre *ty = &a->tyre[i][side][t];
				ty->lane_index = lane_index_at(r, y, &ty->y_local_m);
				if (ty->lane_index >= 0)
					a->lanes_mask |= 1 << (r->lanes[ty->lane_index].lane - 1);
			}
		}
	}
	/* its own road: from where the last axle starts to beyond the joint */
	double tau0 = -r->s->approach_s;
	double x0 =
		ps->speed_mps * tau0 + 0.5 * ps->accel_mps2 * tau0 * tau0 - a->pos_m[a->n_axles - 1] - 5.0;
	double x1 = a->pos_m[a->n_axles - 1] + 15.0;
	e = wim_road_generate(&r->s->road, track > 0 ? track : 1.0, x0, x1 - x0, 0.0, ps->seed, &a->road);
	if (e) {
		wim_veh_free(a->veh);
		return e;
	}
	wim_road_envelope(&a->road, ENVELOPE_PATCH_M);
	int64_t t0 = ps->t_joint_ns - (int64_t)llround(r->s->approach_s * 1e9);
	double xf = front_x_m(a, t0);
	for (int i = 0; i < a->n_axles; i++) {
		a->zr[0][i] = wim_road_height(&a->road, 0, xf - a->pos_m[i]);
		a->zr[1][i] = wim_road_height(&a->road, 1, xf - a->pos_m[i]);
	}
	wim_veh_reset(a->veh, a->zr[0], a->zr[1]);
	wim_veh_wheel_forces(a->veh, a->force[0], a->force[1]);
	a->t_prev_ns = t0;
	r->n_active++;
	return 0;
}

/* The applied loads' centroid along the direction of travel, s_j of lamella j as in
 * moments_speed_kmh, for axle i at time t_s, lam_n its loads per lamella now: each upward
 * passage over a gap centre of the middle lamella (∓pitch/2), the first of each, interpolated
 * linearly between steps. */
static void centroid_step(const struct wim_rig *r, struct active *a, int i, const double *lam_n, double t_s)
{
	const struct wim_joint_geometry *g = &r->lanes[0].geom;
	double pitch = g->lamella_width_m + r->lanes[0].gap_m, tot = 0, mom = 0;
	for (int j = 0; j < g->n_lamellae; j++) {
		tot += lam_n[j];
		mom += g->direction * (j - 0.5 * (g->n_lamellae - 1)) * pitch * lam_n[j];
	}
	if (!(tot > CENTROID_MIN_N))
		return;
	double y = mom / tot;
	if (a->cen_seen[i])
		for (int k = 0; k < 2; k++) {
			double c = (k - 0.5) * pitch, y0 = a->cen_y[i];
			if (!a->cen_found[i][k] && y0 < c && y >= c) {
				a->cen_pass[i][k] = a->cen_t[i] + (c - y0) / (y - y0) * (t_s - a->cen_t[i]);
				a->cen_found[i][k] = true;
			}
		}
	a->cen_y[i] = y;
	a->cen_t[i] = t_s;
	a->cen_seen[i] = true;
}

/* the load centroid principle's speed (centroid_step's passages), 0 where one is missing */
static double centroid_speed_kmh(const struct wim_rig *r, const struct active *a, int i)
{
	double pitch = r->lanes[0].geom.lamella_width_m + r->lanes[0].gap_m;
	double dt = a->cen_pass[i][1] - a->cen_pass[i][0];
	return a->cen_found[i][0] && a->cen_found[i][1] && dt > 0 ? pitch / dt * 3.6 : 0;
}

/* The correction stage's speed from the applied lamella loads (event.c): lamella j at s_j along
 * the direction of travel, its load shared (1/2 ∓ s_j / L_bar) to the front and rear bearings, the
 * first-moment times of the two sums, v = K / (t̄_rear − t̄_front) (wim_joint_moment_k_m); with
 * lane 1's geometry and gap (the lanes share the joint's design). 0 if undefined. */
static double moments_speed_kmh(const struct wim_rig *r, const struct active *a, int i)
{
	const struct wim_joint_geometry *g = &r->lanes[0].geom;
	double gap = r->lanes[0].gap_m, pitch = g->lamella_width_m + gap;
	double l_bar = 2 * wim_joint_bearing_x_m(g, gap, WIM_END_REAR);
	double af = 0, mf = 0, ar = 0, mr = 0;
	for (int j = 0; j < g->n_lamellae; j++) {
		double s = g->direction * (j - 0.5 * (g->n_lamellae - 1)) * pitch;
		af += (0.5 - s / l_bar) * a->lam_w[i][j];
		mf += (0.5 - s / l_bar) * a->lam_t[i][j];
		ar += (0.5 + s / l_bar) * a->lam_w[i][j];
		mr += (0.5 + s / l_bar) * a->lam_t[i][j];
	}
	if (!(af > 0 && ar > 0 && l_bar > 0))
		return 0;
	double dt = mr / ar - mf / af;
	return dt > 0 ? wim_joint_moment_k_m(g, gap) / dt * 3.6 : 0;
}

static void finish_truth(const struct wim_rig *r, const struct active *a, struct wim_truth_vehicle *t)
{
	const struct wim_passage *ps = a->ps;
	const struct wim_veh_params *vp = a->vp;
	memset(t, 0, sizeof(*t));
	t->id = ps->id;
	snprintf(t->vehicle, sizeof(t->vehicle), "%s", vp->name);
	t->lane = ps->lane;
	t->lanes_mask = a->lanes_mask;
	t->straddling = ps->straddling;
	t->t_ns = ps->t_joint_ns;
	t->speed_kmh = ps->speed_mps * 3.6;
	t->accel_mps2 = ps->accel_mps2;
	t->lateral_offset_m = ps->offset_m;
	t->y_center_m = ps->y_center_m;
	snprintf(t->class_tls, sizeof(t->class_tls), "%s", vp->class_tls);
	snprintf(t->class_tls5, sizeof(t->class_tls5), "%s", vp->class_tls5);
	t->class_fhwa = vp->class_fhwa;
	t->n_axles = a->n_axles;
	double sl[WIM_VEH_MAX_AXLES], sr[WIM_VEH_MAX_AXLES];
	wim_veh_static_wheel_loads(a->veh, sl, sr);
	for (int i = 0; i < a->n_axles; i++) {
		struct wim_truth_axle *ax = &t->axles[i];
		const struct wim_veh_axle_params *ap = &vp->axles[i];
		ax->position_m = a->pos_m[i];
		ax->spacing_m = i ? a->pos_m[i] - a->pos_m[i - 1] : 0;
		double acc = ps->accel_mps2, v = ps->speed_mps, tau;
		if (a->parked)
			tau = 0;
		else if (fabs(acc) > 1e-9 && v * v + 2 * acc * a->pos_m[i] > 0)
			tau = (-v + sqrt(v * v + 2 * acc * a->pos_m[i])) / acc;
		else
			tau = a->pos_m[i] / v;
		ax->t_ns = ps->t_joint_ns + (int64_t)llround(tau * 1e9);
		ax->static_left_kn = sl[i] * 1e-3;
		ax->static_right_kn = sr[i] * 1e-3;
		ax->static_kn = ax->static_left_kn + ax->static_right_kn;
		ax->y_left_m = ps->y_center_m - 0.5 * ap->track_m;
		ax->y_right_m = ps->y_center_m + 0.5 * ap->track_m;
		ax->tyres_per_side = a->tps[i];
		ax->samples_on_joint = a->n_on[i];
		if (a->n_on[i]) {
			/* each side: what is left of a wheel that is on no segment is its plain mean */
			for (int side = 0; side < 2; side++) {
				double m = a->sum_w[side][i] > 0 ? a->sum_n[side][i] / a->sum_w[side][i] : 0;
				*(side ? &ax->mean_right_kn : &ax->mean_left_kn) = m * 1e-3;
			}
			ax->mean_kn = ax->mean_left_kn + ax->mean_right_kn;
			ax->speed_moments_kmh = moments_speed_kmh(r, a, i);
			ax->speed_centroid_kmh = centroid_speed_kmh(r, a, i);
		}
		t->gvw_kn += ax->static_kn;
	}
	t->length_m = a->pos_m[a->n_axles - 1];
	t->overall_length_m = t->length_m + vp->front_overhang_m + vp->rear_overhang_m;
}

/* One vehicle at sample time t: step if due, load the lamellae. Returns 1 when done. */
static int advance_vehicle(struct wim_rig *r, struct active *a, int64_t t_ns)
{
	double xf = front_x_m(a, t_ns);
	double half = 0.5 * wim_joint_total_width_m(&r->lanes[0].geom, r->lanes[0].gap_m);
	double xl = xf - a->pos_m[a->n_axles - 1];
	if (a->parked ? t_ns >= r->end_ns : xl > half + DONE_MARGIN_M)
		return 1;
	bool fine = a->parked || xf > -(half + FINE_MARGIN_M + 2 * COARSE_RATIO * r->dt * a->ps->speed_mps);
	if (!fine && r->k % COARSE_RATIO != 0)
		return 0;
	double zr[2][WIM_VEH_MAX_AXLES];
	struct wim_patch patch[WIM_VEH_MAX_AXLES][2][2];
	memset(patch, 0, sizeof(patch));
	bool touching[WIM_VEH_MAX_AXLES];
	for (int i = 0; i < a->n_axles; i++) {
		double x = xf - a->pos_m[i];
		const struct wim_veh_axle_params *ap = &a->vp->axles[i];
		touching[i] = false;
		for (int side = 0; side < 2; side++) {
			double f_tyre = a->force[side][i] / a->tps[i];
			double len = wim_contact_length_m(f_tyre, ap->tyre_radius_m, ap->tyre_k1_n_m);
			if (!(fabs(x) < half + 0.5 * len + 0.01)) {
				zr[side][i] = wim_road_height(&a->road, side, x);
				continue;
			}
			double zsum = 0;
			for (int t = 0; t < a->tps[i]; t++) {
				const struct tyre *ty = &a->tyre[i][side][t];
				struct wim_patch *pt = &patch[i][side][t];
				struct pave_ctx pc = { &a->road, side, 1 };
				if (ty->lane_index < 0) {
					zsum += wim_road_height(&a->road, side, x);
					continue;
				}
				struct lane_state *ls = &r->lanes[ty->lane_index];
				double lam_z[WIM_MAX_LAMELLAE];
				for (int j = 0; j < ls->geom.n_lamellae; j++)
					lam_z[j] = -ls->geom.lamella_drop_mm * 1e-3 -
						   wim_joint_deflection_m(ls->joint, j, ty->y_local_m);
				pc.direction = ls->geom.direction;
				wim_contact_patch(&ls->surface, ls->geom.direction * x, len, pavement_z, &pc,
						  lam_z, pt);
				zsum += pt->z_mean_m;
				touching[i] |= pt->on_joint && pt->share_pavement < 1.0;
			}
			zr[side][i] = zsum / a->tps[i];
		}
	}
	double dt = (double)(t_ns - a->t_prev_ns) * 1e-9;
	if (dt > 0) {
		wim_veh_step(a->veh, dt, a->zr[0], a->zr[1], zr[0], zr[1]);
		r->stats.vehicle_steps++;
	}
	memcpy(a->zr, zr, sizeof(zr));
	a->t_prev_ns = t_ns;
	wim_veh_wheel_forces(a->veh, a->force[0], a->force[1]);
	double tj_s = (double)(t_ns - a->ps->t_joint_ns) * 1e-9;
	for (int i = 0; i < a->n_axles; i++) {
		double x = xf - a->pos_m[i];
		if (!(fabs(x) < half + 0.3) || !touching[i])
			continue;
		double lam_n[WIM_MAX_LAMELLAE] = { 0 };
		for (int side = 0; side < 2; side++) {
			double f_tyre = a->force[side][i] / a->tps[i];
			double share = 0;
			for (int t = 0; t < a->tps[i]; t++) {
				const struct tyre *ty = &a->tyre[i][side][t];
				if (ty->lane_index < 0)
					continue;
				struct lane_state *ls = &r->lanes[ty->lane_index];
				const struct wim_patch *pt = &patch[i][side][t];
				for (int j = 0; j < ls->geom.n_lamellae; j++)
					if (pt->share_lamella[j] > 0) {
						wim_joint_add_load(ls->joint, j, ty->y_local_m,
								   f_tyre * pt->share_lamella[j]);
						ls->loaded = 1;
						double fj = f_tyre * pt->share_lamella[j];
						lam_n[j] += fj;
						ls->lamella_n[side][j] += fj;
						ls->side_ny[side] += fj * ty->y_local_m;
						add_s_moments(ls, j, ty->y_local_m, fj);
						a->lam_w[i][j] += fj;
						a->lam_t[i][j] += fj * tj_s;
						share += pt->share_lamella[j] / a->tps[i];
					}
			}
			/* the truth is the tyre force weighted by how much of it the joint carries:
			 * what the joint can know */
			a->sum_n[side][i] += a->force[side][i] * share;
			a->sum_w[side][i] += share;
		}
		a->n_on[i]++;
		centroid_step(r, a, i, lam_n, tj_s);
	}
	return 0;
}

/* ---- sensors ---- */

static void refresh_faults(struct wim_rig *r, struct lane_state *ls, int64_t t_ns)
{
	const struct wim_sensor_params *sp = &r->s->sensors;
	double t = (double)(t_ns - r->s->start_t_ns) * 1e-9;
	for (int c = 0; c < ls->n_ch; c++) {
		int was = ls->fault_of[c];
		ls->fault_of[c] = -1;
		for (int f = 0; f < sp->n_faults; f++)
			if (!strcmp(sp->faults[f].channel, ls->names[c]) && t >= sp->faults[f].from_s &&
			    t < sp->faults[f].to_s)
				ls->fault_of[c] = f;
		if (ls->fault_of[c] >= 0 && was != ls->fault_of[c])
			ls->stuck_kn[c] = NAN; /* captured at the first faulty sample */
	}
}

static float sense(struct wim_rig *r, struct lane_state *ls, int c, double true_value, double temp_phase)
{
	const struct wim_sensor_params *sp = &r->s->sensors;
	bool gap = c == ls->n_bearings;
	double noise = gap ? sp->gap_noise_mm : sp->noise_kn, q = gap ? sp->gap_quant_mm : sp->quant_kn;
	int f = ls->fault_of[c];
	if (f >= 0 && sp->faults[f].kind == WIM_FAULT_NOISY)
		noise *= sp->faults[f].value;
	double v = true_value + noise * wim_rng_normal(&ls->noise);
	if (!gap)
		v += ls->drift_kn[c] + sp->temp_zero_kn * ls->temp_sign[c] * temp_phase;
	if (f >= 0 && sp->faults[f].kind == WIM_FAULT_OFFSET)
		v += sp->faults[f].value;
	if (q > 0)
		v = q * nearbyint(v / q);
	if (!gap)
		v = fmax(-sp->range_kn, fmin(sp->range_kn, v));
	if (f >= 0) {
		switch (sp->faults[f].kind) {
		case WIM_FAULT_DEAD:
			v = 0;
			break;
		case WIM_FAULT_STUCK:
			if (isnan(ls->stuck_kn[c]))
				ls->stuck_kn[c] = v;
			v = ls->stuck_kn[c];
			break;
		case WIM_FAULT_NAN:
			v = NAN;
			break;
		default:
			break;
		}
	}
	return (float)v;
}

static int emit_frames(struct wim_rig *r, const struct wim_rig_sink *sink)
{
	const struct wim_scenario *s = r->s;
	uint64_t k0 = r->k - (uint64_t)r->in_frame;
	for (int l = 0; l < r->n_lanes; l++) {
		struct lane_state *ls = &r->lanes[l];
		struct wim_frame_header h = {
			.version = WIM_FRAME_VERSION,
			.type = WIM_FRAME_SAMPLES,
			.stream_id = (uint32_t)ls->lane,
			.t0_ns = sample_t_ns(r, k0),
			.sample_rate_hz = s->sample_rate_hz,
			.channel_count = (uint16_t)ls->n_ch,
			.samples_per_channel = (uint16_t)r->in_frame,
			.encoding = (uint8_t)s->sensors.encoding,
			.payload_len = (uint32_t)(ls->n_ch * r->in_frame * 4),
		};
		if (sink && sink->frame) {
			int e = sink->frame(sink->ctx, &h, ls->frame);
			if (e)
				return e;
		}
	}
	r->in_frame = 0;
	return 0;
}

static void start_frame(struct wim_rig *r, int64_t t_ns)
{
	const struct wim_scenario *s = r->s;
	double frame_h = s->frame_samples * r->dt / 3600.0;
	for (int l = 0; l < r->n_lanes; l++) {
		struct lane_state *ls = &r->lanes[l];
		double g = gap_at(r, ls, t_ns);
		if (fabs(g - ls->gap_m) > 1e-5) {
			ls->gap_m = g;
			wim_joint_surface_at(&ls->geom, g, &ls->surface);
		}
		for (int c = 0; c < ls->n_bearings; c++)
			ls->drift_kn[c] +=
				s->sensors.drift_kn_sqrt_h * sqrt(frame_h) * wim_rng_normal(&ls->noise);
		refresh_faults(r, ls, t_ns);
	}
}

int wim_rig_run(struct wim_rig *r, int64_t t_end_ns, const struct wim_rig_sink *sink)
{
	const struct wim_scenario *s = r->s;
	const struct wim_plan *p = r->plan;
	int64_t stop = t_end_ns > 0 && t_end_ns < r->end_ns ? t_end_ns : r->end_ns;
	for (;;) {
		int64_t t = sample_t_ns(r, r->k);
		if (r->in_frame == 0) {
			if (t >= stop)
				break;
			start_frame(r, t);
		}
		/* passages starting their run-up */
		while (r->next_passage < p->n_passages &&
		       p->passages[r->next_passage].t_joint_ns - (int64_t)llround(s->approach_s * 1e9) <= t) {
			int e = activate(r, &p->passages[r->next_passage], NULL);
			if (e)
				return e;
			r->next_passage++;
		}
		for (int l = 0; l < r->n_lanes; l++) {
			wim_joint_clear_loads(r->lanes[l].joint);
			r->lanes[l].loaded = 0;
			memset(r->lanes[l].lamella_n, 0, sizeof(r->lanes[l].lamella_n));
			memset(r->lanes[l].side_ny, 0, sizeof(r->lanes[l].side_ny));
			memset(r->lanes[l].lamella_s_n, 0, sizeof(r->lanes[l].lamella_s_n));
		}
		for (int i = 0; i < r->n_active;) {
			struct active *a = &r->active[i];
			if (!advance_vehicle(r, a, t)) {
				i++;
				continue;
			}
			struct wim_truth_vehicle tv;
			finish_truth(r, a, &tv);
			wim_veh_free(a->veh);
			wim_road_profile_free(&a->road);
			r->active[i] = r->active[--r->n_active];
			r->stats.passages_done++;
			if (sink && sink->truth) {
				int e = sink->truth(sink->ctx, &tv);
				if (e)
					return e;
			}
		}
		for (int m = 0; m < p->n_impulses; m++) {
			const struct wim_impulse *im = &p->impulses[m];
			double tau = (double)(t - im->t_ns) * 1e-9;
			if (tau < 0 || tau > im->duration_s)
				continue;
			for (int l = 0; l < r->n_lanes; l++)
				if (r->lanes[l].lane == im->lane) {
					struct lane_state *ls = &r->lanes[l];
					double f = im->force_n * sin(M_PI * tau / im->duration_s);
					wim_joint_add_load(ls->joint, im->lamella, im->y_m, f);
					ls->loaded = 1;
					if (im->lamella < WIM_MAX_LAMELLAE)
						add_s_moments(ls, im->lamella, im->y_m, f);
				}
		}
		double temp_phase = sin(2 * M_PI * (double)(t - s->start_t_ns) * 1e-9 / s->gap_period_s);
		for (int l = 0; l < r->n_lanes; l++) {
			struct lane_state *ls = &r->lanes[l];
			if (ls->loaded || !wim_joint_idle(ls->joint)) {
				wim_joint_step(ls->joint);
				wim_joint_bearing_forces(ls->joint, ls->bearing_n);
				r->stats.joint_steps++;
			} else {
				memcpy(ls->bearing_n, ls->preload_n, sizeof(double) * (size_t)ls->n_bearings);
			}
			if (sink && sink->loads) {
				struct wim_rig_loads ld = { .lane = ls->lane,
							    .k = r->k,
							    .n_lamellae = ls->geom.n_lamellae,
							    .n_bearings = ls->n_bearings };
				memcpy(ld.lamella_n, ls->lamella_n, sizeof(ld.lamella_n));
				memcpy(ld.lamella_s_n, ls->lamella_s_n, sizeof(ld.lamella_s_n));
				for (int side = 0; side < 2; side++) {
					double f = 0;
					for (int j = 0; j < ld.n_lamellae; j++)
						f += ld.lamella_n[side][j];
					ld.wheel_y_m[side] = f > 0 ? ls->side_ny[side] / f : NAN;
				}
				for (int c = 0; c < ls->n_bearings; c++)
					ld.bearing_n[c] = ls->bearing_n[c] - ls->preload_n[c];
				int e = sink->loads(sink->ctx, &ld);
				if (e)
					return e;
			}
			float *row = ls->frame + (size_t)r->in_frame * ls->n_ch;
			for (int c = 0; c < ls->n_bearings; c++)
				row[c] = sense(r, ls, c, ls->bearing_n[c] * 1e-3, temp_phase);
			row[ls->n_bearings] = sense(r, ls, ls->n_bearings,
						    1e3 * (ls->geom.n_lamellae + 1) * ls->gap_m, temp_phase);
		}
		r->stats.samples++;
		r->k++;
		if (++r->in_frame == s->frame_samples) {
			int e = emit_frames(r, sink);
			if (e)
				return e;
		}
	}
	if (stop < r->end_ns)
		return 0;
	/* the end of the plan: passages still on the rig (parked vehicles) end here */
	while (r->n_active > 0) {
		struct active *a = &r->active[--r->n_active];
		struct wim_truth_vehicle tv;
		finish_truth(r, a, &tv);
		wim_veh_free(a->veh);
		wim_road_profile_free(&a->road);
		r->stats.passages_done++;
		if (sink && sink->truth) {
			int e = sink->truth(sink->ctx, &tv);
			if (e)
				return e;
		}
	}
	return 0;
}
