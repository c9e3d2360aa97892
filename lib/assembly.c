/* assembly.c: from axles to vehicle records. Axles wait until every lane's data has passed
 * them (the watermark), so that a vehicle on the boundary of two lane segments can be merged
 * from both, deterministically whatever the order in which the streams arrive; then they
 * join their lane's open vehicle if speed, lateral position and spacing agree; a vehicle is
 * closed when no further axle can belong to it, and gets its groups, classes, limits, flags,
 * uncertainty, record id and raw snippets. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pipeline_internal.h"
#include "wim/calibrate.h"
#include "wim/classify.h"

/* track widths of road vehicles: the lateral distance of a straddler's two wheel loads */
#define STRADDLE_TRACK_MIN_M 1.0
#define STRADDLE_TRACK_MAX_M 2.4

/* ---- snippets ---- */

int pl_snippet_store(struct wim_pipeline *p, struct pl_lane *l, int64_t k0, int64_t k1, uint32_t event_id)
{
	if (p->n_snips == p->cap_snips) {
		int nc = p->cap_snips ? 2 * p->cap_snips : 16;
		struct pl_snippet *ns = realloc(p->snips, sizeof(*ns) * (size_t)nc);
		if (!ns)
			return -ENOMEM;
		p->snips = ns;
		p->cap_snips = nc;
	}
	size_t n = (size_t)(k1 - k0);
	float *buf = malloc(n * (size_t)l->n_slots * sizeof(float));
	if (!buf)
		return -ENOMEM;
	for (size_t i = 0; i < n; i++)
		memcpy(buf + i * (size_t)l->n_slots,
		       l->raw + pl_ring_pos(l, k0 + (int64_t)i) * (size_t)l->n_slots,
		       sizeof(float) * (size_t)l->n_slots);
	struct pl_snippet *s = &p->snips[p->n_snips++];
	s->event_id = event_id;
	s->lane_index = l->index;
	s->refs = 1;
	s->buf = buf;
	s->s = (struct wim_snippet){ .stream_id = l->stream_id,
				     .t0_ns = pl_lane_t_ns(l, k0),
				     .sample_rate_hz = l->rate_hz,
				     .n_channels = l->n_slots,
				     .n_samples = (int)n,
				     .samples = buf };
	return 0;
}

static struct pl_snippet *find_snippet(struct wim_pipeline *p, uint32_t event_id, int lane_index)
{
	for (int i = 0; i < p->n_snips; i++)
		if (p->snips[i].event_id == event_id && p->snips[i].lane_index == lane_index)
			return &p->snips[i];
	return NULL;
}

void pl_snippet_release(struct wim_pipeline *p, uint32_t event_id, int lane_index)
{
	struct pl_snippet *s = find_snippet(p, event_id, lane_index);
	if (!s || --s->refs > 0)
		return;
	free(s->buf);
	*s = p->snips[--p->n_snips];
}

/* ---- records ---- */

static double lane_centre_y(const struct pl_lane *l)
{
	return l->cfg->geom.segment_y0_m + 0.5 * l->cfg->geom.segment_length_m;
}

static void steer_tracking(struct pl_lane *l, const struct wim_vehicle_record *r)
{
	/* loaded five-axle articulated trucks: their steer axle hardly depends on the payload */
	if (r->n_axles != 5 || strcmp(r->class_tls, "Sattel-Kfz") || r->gvw_kn < 300 || !r->valid)
		return;
	int n = l->n_steer < 64 ? l->n_steer : 64;
	l->steer_hist[l->n_steer % 64] = r->axles[0].load_kn;
	l->n_steer++;
	n = l->n_steer < 64 ? l->n_steer : 64;
	double tmp[64];
	memcpy(tmp, l->steer_hist, sizeof(double) * (size_t)n);
	for (int i = 1; i < n; i++)
		for (int j = i; j > 0 && tmp[j - 1] > tmp[j]; j--) {
			double t = tmp[j];
			tmp[j] = tmp[j - 1];
			tmp[j - 1] = t;
		}
	double median = n % 2 ? tmp[n / 2] : 0.5 * (tmp[n / 2 - 1] + tmp[n / 2]);
	double target = l->cfg->cal.steer_target_kn;
	l->h.steer_samples = (uint64_t)l->n_steer;
	if (target > 0 && median > 0 && n >= 10)
		l->h.steer_drift_factor = target / median;
}

/* An axle's own speed is trusted when its hump lasted as long as the joint's loaded width
 * takes at that speed: a tyre force that varies strongly over the crossing (a hopping wheel)
 * both shortens the hump and biases the moments, by up to 50 % */
#define DUR_RATIO_MIN 0.97
#define DUR_RATIO_MAX 1.15
/* an axle whose speed is not trusted must follow the vehicle's track this closely instead */
#define UNTRUSTED_OFFSET_M 0.1

static int speed_trusted(const struct pl_axle *a)
{
	return !a->speed_partial && a->dur_ratio >= DUR_RATIO_MIN && a->dur_ratio <= DUR_RATIO_MAX;
}

/* a fitted slope smaller than this many of its own standard errors is scatter, not braking */
#define SLOPE_SIGNIFICANT 3.0
/* a vehicle is steady when no axle is off its mean by more than this many of the axle's own
 * expected scatter (or speed_tolerance_rel) */
#define STEADY_K 3.0

/* an axle's weight in the vehicle's speed: its load over the variance of its own speed */
static double speed_weight(const struct pl_axle *a)
{
	double sd = a->speed_sd_rel;
	return fmax(a->load_kn, 0.1) / (sd * sd);
}

/* The weighted straight line v(t) through the axles' own speeds (speed_weight: load over the
 * variance expected from the force's variation), evaluated at each axle (v[i]); two passes, the
 * second without the axle farthest from the first line when there are four or more. A slope
 * within SLOPE_SIGNIFICANT standard errors (from the axles' expected scatter) or above 5 m/s²
 * is scatter, not braking: the line is then flat. */
static void speed_line(const struct pl_vehicle_open *ov, const bool *use, double *v)
{
	int far = -1, n_use = 0;
	for (int i = 0; i < ov->n; i++)
		n_use += use[i];
	for (int pass = 0; pass < 2; pass++) {
		double sw = 0, st = 0, sv = 0, stt = 0, stv = 0;
		for (int i = 0; i < ov->n; i++) {
			if (i == far || !use[i])
				continue;
			double w = speed_weight(&ov->axles[i]);
			double t = (double)(ov->axles[i].t_ns - ov->axles[0].t_ns) * 1e-9;
			sw += w;
			st += w * t;
			sv += w * ov->axles[i].speed_kmh;
			stt += w * t * t;
			stv += w * t * ov->axles[i].speed_kmh;
		}
		double tm = st / sw, vm = sv / sw, var = stt / sw - tm * tm;
		double slope = n_use - (far >= 0) >= 3 && var > 1e-6 ? (stv / sw - tm * vm) / var : 0;
		/* the slope's own scatter from the axles' expected speed errors: a slope within it
		 * is scatter, not a change of speed */
		double num = 0, den = 0;
		for (int i = 0; i < ov->n; i++) {
			if (i == far || !use[i])
				continue;
			double w = speed_weight(&ov->axles[i]);
			double dt = (double)(ov->axles[i].t_ns - ov->axles[0].t_ns) * 1e-9 - tm;
			double sd = vm * ov->axles[i].speed_sd_rel;
			num += w * w * dt * dt * sd * sd;
			den += w * dt * dt;
		}
		if (fabs(slope / 3.6) > 5.0 || !(den > 0) ||
		    fabs(slope) < SLOPE_SIGNIFICANT * sqrt(num) / den)
			slope = 0;
		for (int i = 0; i < ov->n; i++)
			v[i] = vm + slope * ((double)(ov->axles[i].t_ns - ov->axles[0].t_ns) * 1e-9 - tm);
		if (pass == 1 || n_use < 4)
			break;
		far = -1;
		for (int i = 0; i < ov->n; i++)
			if (use[i] && (far < 0 || fabs(ov->axles[i].speed_kmh - v[i]) >
							  fabs(ov->axles[far].speed_kmh - v[far])))
				far = i;
	}
}

/* The heavy-vehicle term (docs/calibration.md) in place of the factor over speed: each axle's
 * load from its uncalibrated load at the vehicle's speed at that axle (the line the loads were
 * derived with), the wheel loads and the uncertainty in proportion, then the gross weight. */
static void apply_heavy(const struct wim_calibration_cfg *cal, const struct pl_vehicle_open *ov,
			const double *vfit, struct wim_vehicle_record *r)
{
	double gvw = 0, u2 = 0;
	for (int i = 0; i < r->n_axles; i++) {
		const struct pl_axle *a = &ov->axles[i];
		struct wim_axle_record *ar = &r->axles[i];
		double v = vfit[i] > 0 ? vfit[i] : a->speed_kmh;
		double load = wim_heavy_load_kn(cal, a->load_uncal_kn, v);
		if (ar->load_kn > 0) {
			double s = load / ar->load_kn;
			ar->load_left_kn *= s;
			ar->load_right_kn *= s;
			ar->uncertainty_kn *= fabs(s);
		} else {
			ar->load_left_kn = ar->load_right_kn = 0.5 * load;
		}
		ar->load_kn = load;
		gvw += load;
		u2 += ar->uncertainty_kn * ar->uncertainty_kn;
	}
	r->gvw_kn = gvw;
	r->gvw_uncertainty_kn = sqrt(u2);
}

static void emit_vehicle(struct wim_pipeline *p, struct pl_vehicle_open *ov, int lane_index)
{
	const struct wim_config *cfg = p->cfg;
	const struct wim_processing_cfg *pc = &cfg->processing;
	struct pl_lane *l = &p->lanes[lane_index];
	double vmean = 0;
	/* The vehicle's speed is better known than one axle's: each axle's own estimate is
	 * disturbed by how its tyre force varies over the lamellae and, for light axles, by the
	 * joint's ringing. vmean: the mean of all axles weighted by load over expected variance
	 * (speed_weight; without the farthest one when there are four or more), for the loads of
	 * a steady vehicle none of whose axles has a trusted speed. */
	int far = -1;
	for (int pass = 0; pass < 2; pass++) {
		double wsum = 0, vw = 0;
		for (int i = 0; i < ov->n; i++) {
			if (i == far)
				continue;
			double w = speed_weight(&ov->axles[i]);
			wsum += w;
			vw += w * ov->axles[i].speed_kmh;
		}
		vmean = vw / wsum;
		if (pass == 1 || ov->n < 4)
			break;
		far = 0;
		for (int i = 1; i < ov->n; i++)
			if (fabs(ov->axles[i].speed_kmh - vmean) > fabs(ov->axles[far].speed_kmh - vmean))
				far = i;
	}
	/* The speed along the vehicle, for its reported speed and axle spacings: a straight line
	 * in time through the axles' own speeds, weighted by their loads (without the farthest axle
	 * when there are four or more). It is the cruising speed, and follows a vehicle that brakes
	 * or accelerates while it crosses (its slope only when significant, so it is the weighted
	 * mean otherwise). Only axles with a trusted speed enter the line (all if none has one): a
	 * hopping trailer tridem reads 10-60 % fast. */
	bool use[WIM_RECORD_MAX_AXLES];
	int n_use = 0;
	for (int i = 0; i < ov->n; i++)
		n_use += use[i] = speed_trusted(&ov->axles[i]);
	int n_trusted = n_use;
	for (int i = 0; i < ov->n && n_use == 0; i++)
		use[i] = true;
	double vfit[WIM_RECORD_MAX_AXLES];
	speed_line(ov, use, vfit);
	/* The area loads re-derived with the line's speed at each axle whenever trusted axles
	 * carry the line, steady or not: an axle that reads fast is one whose tyre force varied,
	 * and its own speed would carry that error into its load (road B: the axle load's sd
	 * against the tyre force 4.7 % -> 1.2 % at 60-90 km/h). Without a trusted axle, only a
	 * steady vehicle's loads take the weighted mean. */
	bool steady = true;
	for (int i = 0; i < ov->n; i++)
		steady &= fabs(ov->axles[i].speed_kmh - vmean) <=
			  fmax(pc->speed_tolerance_rel, STEADY_K * ov->axles[i].speed_sd_rel) * vmean;
	for (int i = 0; i < ov->n && (steady || n_trusted > 0); i++) {
		struct pl_axle *a = &ov->axles[i];
		double vref = n_trusted > 0 ? vfit[i] : vmean;
		if (vref > 0 && a->b_eff_m > 0 && !a->partner_event && !(a->flags & WIM_FLAG_IMPLAUSIBLE)) {
			double scale = vref / a->speed_kmh;
			/* an axle without a speed of its own also had its calibration factor taken at
			 * that speed */
			double cal = a->speed_partial && a->cal_at_speed > 0
					     ? wim_calibration_factor(&l->cfg->cal, vref) / a->cal_at_speed
					     : 1.0;
			if (isfinite(scale) && scale > 0 && isfinite(cal) && cal > 0) {
				a->load_kn *= scale * cal;
				a->load_uncal_kn *= scale;
				a->uncertainty_kn *= scale * cal;
				a->left_kn *= scale * cal;
				a->right_kn *= scale * cal;
				a->cal_at_speed *= cal;
			}
		}
	}
	struct wim_vehicle_record r;
	memset(&r, 0, sizeof(r));
	r.schema_version = WIM_RECORD_SCHEMA_VERSION;
	snprintf(r.station_id, sizeof(r.station_id), "%s", cfg->station.id);
	r.lane = l->lane;
	r.n_axles = ov->n;
	double vsum = 0, ysum = 0;
	for (int i = 0; i < ov->n; i++) {
		const struct pl_axle *a = &ov->axles[i];
		struct wim_axle_record *ar = &r.axles[i];
		ar->t_ns = a->t_ns;
		ar->load_kn = a->load_kn;
		ar->load_left_kn = a->left_kn;
		ar->load_right_kn = a->right_kn;
		ar->uncertainty_kn = a->uncertainty_kn;
		/* the vehicle's speed for an axle without its own (its moments read far off) */
		ar->speed_kmh = a->speed_partial ? vfit[i] : a->speed_kmh;
		ar->lateral_offset_m = a->y_road_m - lane_centre_y(l);
		ar->raw_peak_kn = a->peak_kn;
		if (i > 0) {
			double v = 0.5 * (vfit[i] + vfit[i - 1]) / 3.6;
			ar->spacing_m = v * (double)(a->t_ns - ov->axles[i - 1].t_ns) * 1e-9;
			r.length_m += ar->spacing_m;
			if (ar->spacing_m < 0.6)
				r.flags |= WIM_FLAG_IMPLAUSIBLE;
		}
		r.flags |= a->flags;
		r.lanes_mask |= a->lanes_mask;
		r.gvw_kn += a->load_kn;
		r.gvw_uncertainty_kn += a->uncertainty_kn * a->uncertainty_kn;
		vsum += a->speed_kmh;
		ysum += ar->lateral_offset_m;
	}
	r.t_ns = r.axles[0].t_ns;
	r.speed_kmh = vfit[0] > 0 ? vfit[0] : vmean > 0 ? vmean : vsum / ov->n;
	r.lateral_offset_m = ysum / ov->n;
	r.gvw_uncertainty_kn = sqrt(r.gvw_uncertainty_kn);
	/* the vehicle changed its speed while crossing (the line), or one axle's own estimate is
	 * far off the line */
	if (fabs(vfit[ov->n - 1] - vfit[0]) > pc->speed_tolerance_rel * r.speed_kmh)
		r.flags |= WIM_FLAG_SPEED_CHANGE;
	for (int i = 0; i < ov->n; i++)
		if (fabs(r.axles[i].speed_kmh - vfit[i]) > 3 * pc->speed_tolerance_rel * vfit[i])
			r.flags |= WIM_FLAG_SPEED_CHANGE;
	if (ov->n == 1 && r.gvw_kn < pc->ghost_max_kn)
		r.flags |= WIM_FLAG_GHOST_SUSPECT;
	if (ov->n == 1)
		r.flags |= WIM_FLAG_IMPLAUSIBLE;
	wim_group_axles(pc->group_spacing_m, &r);
	wim_classify(&cfg->classification, &r);
	if (l->cfg->cal.has_heavy && wim_class_is_heavy(r.class_tls)) {
		apply_heavy(&l->cfg->cal, ov, vfit, &r);
		/* the gross weight moved: the groups' loads and a class bounded by gross weight
		 * follow it */
		wim_group_axles(pc->group_spacing_m, &r);
		wim_classify(&cfg->classification, &r);
	}
	wim_check_limits(&cfg->limits, &r);
	/* a value that is not a number would be published as 0 (record.c): the record says so */
	bool finite = isfinite(r.speed_kmh) && isfinite(r.lateral_offset_m) && isfinite(r.gvw_kn) &&
		      isfinite(r.length_m);
	for (int i = 0; i < r.n_axles; i++)
		finite &= isfinite(r.axles[i].load_kn) && isfinite(r.axles[i].spacing_m) &&
			  isfinite(r.axles[i].speed_kmh) && isfinite(r.axles[i].uncertainty_kn);
	if (!finite)
		r.flags |= WIM_FLAG_IMPLAUSIBLE;
	const uint32_t invalid = WIM_FLAG_PARTIAL | WIM_FLAG_SENSOR_FAULT | WIM_FLAG_DATA_GAP |
				 WIM_FLAG_CLOCK | WIM_FLAG_SATURATED | WIM_FLAG_IMPLAUSIBLE |
				 WIM_FLAG_GHOST_SUSPECT | WIM_FLAG_OFF_EDGE;
	r.valid = !(r.flags & invalid);
	snprintf(r.method, sizeof(r.method), "%s", wim_method_str(pc->method));
	snprintf(r.calibration_id, sizeof(r.calibration_id), "%s", l->cfg->cal.id);
	wim_record_make_id(&r);
	steer_tracking(l, &r);
	l->h.vehicles++;
	if (r.flags)
		l->h.flagged++;
	p->vehicles++;

	/* the raw snippets of the events the axles came from (each once) */
	struct wim_snippet sn[2 * WIM_RECORD_MAX_AXLES]; /* a straddler has an event on each side */
	int n_sn = 0;
	for (int i = 0; i < ov->n; i++) {
		for (int lane = 0; lane < p->n_lanes; lane++) {
			if (!(ov->axles[i].lanes_mask & (1 << (p->lanes[lane].lane - 1))))
				continue;
			uint32_t ev = lane == ov->axles[i].lane_index	  ? ov->axles[i].event_id
				      : lane == ov->axles[i].partner_lane ? ov->axles[i].partner_event
									  : 0;
			struct pl_snippet *s = ev ? find_snippet(p, ev, lane) : NULL;
			if (!s)
				continue;
			bool dup = false;
			for (int k = 0; k < n_sn; k++)
				dup |= sn[k].samples == s->s.samples;
			if (!dup && n_sn < (int)WIM_ARRAY_SIZE(sn))
				sn[n_sn++] = s->s;
		}
	}
	if (p->sink.vehicle)
		p->sink.vehicle(p->sink.ctx, &r, sn, n_sn);
	for (int i = 0; i < ov->n; i++) {
		pl_snippet_release(p, ov->axles[i].event_id, ov->axles[i].lane_index);
		if (ov->axles[i].partner_event)
			pl_snippet_release(p, ov->axles[i].partner_event, ov->axles[i].partner_lane);
	}
	ov->active = 0;
	ov->n = 0;
}

/* ---- pending axles ---- */

void pl_assembly_add(struct wim_pipeline *p, const struct pl_axle *a)
{
	if (p->n_pending == PL_MAX_PENDING) {
		/* a stalled watermark (a lane held in an event for up to max_event_s while the others
		 * go on) must not grow memory: assign the oldest now. The advance keeps the straddle
		 * window behind the watermark it is given, hence + win; it then assigns at least the
		 * oldest axle (its time lies before oldest + 1, and times are within ±2^62 ns), so
		 * there is always room after it. */
		int64_t win = (int64_t)(p->cfg->processing.straddle_window_s * 1e9);
		pl_assembly_advance(p, p->pending[0].t_ns + 1 + win, 0);
	}
	int i = p->n_pending++;
	while (i > 0 && p->pending[i - 1].t_ns > a->t_ns) {
		p->pending[i] = p->pending[i - 1];
		i--;
	}
	p->pending[i] = *a;
	struct pl_snippet *s = find_snippet(p, a->event_id, a->lane_index);
	if (s)
		s->refs++;
}

/* A straddler leaves one wheel on each of two neighbouring segments: the two load centroids
 * are a track width apart across the shared edge. Two vehicles side by side are a lane apart. */
static int adjacent(const struct wim_pipeline *p, const struct pl_axle *a, const struct pl_axle *b)
{
	const struct wim_joint_geometry *ga = &p->lanes[a->lane_index].cfg->geom,
					*gb = &p->lanes[b->lane_index].cfg->geom;
	double ea = ga->segment_y0_m + ga->segment_length_m, eb = gb->segment_y0_m + gb->segment_length_m;
	double gap_max = 0.5 + fmax(p->lanes[a->lane_index].cfg->neighbour_gap_m, 0);
	double edge;
	if (fabs(ea - gb->segment_y0_m) < gap_max)
		edge = 0.5 * (ea + gb->segment_y0_m); /* b right of a */
	else if (fabs(eb - ga->segment_y0_m) < gap_max)
		edge = 0.5 * (eb + ga->segment_y0_m);
	else
		return 0;
	double d = fabs(a->y_road_m - b->y_road_m);
	if (d < STRADDLE_TRACK_MIN_M || d > STRADDLE_TRACK_MAX_M)
		return 0;
	/* the edge lies between the two wheels */
	return (a->y_road_m - edge) * (b->y_road_m - edge) < 0;
}

static void merge_straddlers(struct wim_pipeline *p, int64_t final_before)
{
	const struct wim_processing_cfg *pc = &p->cfg->processing;
	int64_t win = (int64_t)(pc->straddle_window_s * 1e9);
	for (int i = 0; i < p->n_pending; i++) {
		struct pl_axle *a = &p->pending[i];
		if (a->t_ns >= final_before)
			break;
		if (a->merged)
			continue;
		for (int k = i + 1; k < p->n_pending && p->pending[k].t_ns - a->t_ns <= win; k++) {
			struct pl_axle *b = &p->pending[k];
			if (b->merged || b->lane_index == a->lane_index || !adjacent(p, a, b))
				continue;
			double v = 0.5 * (a->speed_kmh + b->speed_kmh);
			if (!a->speed_partial && !b->speed_partial &&
			    fabs(a->speed_kmh - b->speed_kmh) > 2 * pc->speed_tolerance_rel * v)
				continue;
			double w = a->load_kn + b->load_kn;
			if (!(w > 0)) /* both halves without a load (no speed): nothing to weight by */
				continue;
			a->y_road_m = (a->y_road_m * a->load_kn + b->y_road_m * b->load_kn) / w;
			a->t_ns = a->t_ns + (int64_t)((double)(b->t_ns - a->t_ns) * b->load_kn / w);
			/* a half whose tyre landed or took off on the joint has no speed of its own */
			if (a->speed_partial && !b->speed_partial)
				a->speed_kmh = b->speed_kmh;
			else if (a->speed_partial == b->speed_partial)
				a->speed_kmh = (a->speed_kmh * a->load_kn + b->speed_kmh * b->load_kn) / w;
			a->speed_partial = a->speed_partial && b->speed_partial;
			a->left_kn = a->lane_index < b->lane_index ? a->load_kn : b->load_kn;
			a->right_kn = a->lane_index < b->lane_index ? b->load_kn : a->load_kn;
			a->load_uncal_kn += b->load_uncal_kn;
			a->peak_kn += b->peak_kn;
			a->uncertainty_kn = sqrt(a->uncertainty_kn * a->uncertainty_kn +
						 b->uncertainty_kn * b->uncertainty_kn);
			a->load_kn = w;
			a->flags |= b->flags | WIM_FLAG_STRADDLING;
			a->lanes_mask |= b->lanes_mask;
			/* the partner's snippet reference moves to a */
			a->partner_event = b->event_id;
			a->partner_lane = b->lane_index;
			b->merged = 1;
			break;
		}
	}
}

static int lane_of_y(const struct wim_pipeline *p, double y, int fallback)
{
	for (int l = 0; l < p->n_lanes; l++) {
		const struct wim_joint_geometry *g = &p->lanes[l].cfg->geom;
		if (y >= g->segment_y0_m && y < g->segment_y0_m + g->segment_length_m)
			return l;
	}
	return fallback;
}

/* Road vehicles' structure: the axle loads and spacings a vehicle can have, beyond the plain
 * spacing and speed limits (light vehicle, heavy vehicle, tridem last) */
#define LIGHT_AXLE_KN 20.0 /* every axle of a car or van (with or without a light trailer) */
#define HEAVY_AXLE_KN 40.0 /* an axle no light vehicle or its trailer carries */
#define CAR_LIGHT_KN 12.0 /* lighter than any axle of a truck, bus or truck trailer */
#define SLOW_TRAFFIC_KMH 50.0 /* below it, loads separate vehicles the spacing cannot */
#define COUPLING_SPACING_M 6.0 /* longer than any spacing but a coupling's (king pin, drawbar) */
/* no two vehicles follow closer than their overhangs (1.6 m between the last axle of one and the
 * first of the next) and this headway (5.6 m at 100 km/h); the rig's traffic keeps 1 s */
#define MIN_VEHICLE_GAP_M 1.6
#define MIN_HEADWAY_S 0.2
#define EDGE_DY_MAX_M 1.1 /* a wheel off the joint moves an axle's load centroid by up to a half track */
#define FIT_OFF_EDGE 2 /* fits(): the axle belongs to the vehicle, across a wheel off the joint */

/* The next axle of a's lane already waiting in the pending list follows it closer than a group's
 * spacing, at a's own speed (the vehicle's, v_mps, if a has none): a leads a tandem or tridem,
 * which no car has (its axles are 2.2 m apart or more; at the truck's speed, a slower car's
 * would not be) */
static bool leads_group(const struct wim_pipeline *p, const struct pl_axle *a, double v_mps)
{
	if (a < p->pending || a >= p->pending + p->n_pending)
		return false;
	if (!a->speed_partial)
		v_mps = a->speed_kmh / 3.6;
	for (const struct pl_axle *b = a + 1; b < p->pending + p->n_pending; b++)
		if (!b->merged && b->lane_index == a->lane_index)
			return v_mps * (double)(b->t_ns - a->t_ns) * 1e-9 <
			       p->cfg->processing.group_spacing_m;
	return false;
}

static int fits(const struct wim_pipeline *p, const struct pl_vehicle_open *ov, const struct pl_axle *a)
{
	const struct wim_processing_cfg *pc = &p->cfg->processing;
	if (!ov->active || ov->n >= WIM_RECORD_MAX_AXLES)
		return 0;
	const struct pl_axle *last = &ov->axles[ov->n - 1];
	/* the vehicle's speed so far, load-weighted over its trusted axles (all if none is): a
	 * light axle's own estimate is the least sure */
	double heaviest = 0, wsum = 0, vw = 0, wsum_t = 0, vw_t = 0;
	for (int i = 0; i < ov->n; i++) {
		double w = fmax(ov->axles[i].load_kn, 0.1);
		heaviest = fmax(heaviest, ov->axles[i].load_kn);
		wsum += w;
		vw += w * ov->axles[i].speed_kmh;
		if (speed_trusted(&ov->axles[i])) {
			wsum_t += w;
			vw_t += w * ov->axles[i].speed_kmh;
		}
	}
	double v_kmh = wsum_t > 0 ? vw_t / wsum_t : vw / wsum, v = v_kmh / 3.6;
	double spacing = v * (double)(a->t_ns - last->t_ns) * 1e-9;
	if (spacing > pc->max_axle_spacing_m)
		return 0;
	/* Closer than two vehicles ever follow each other (their overhangs and a headway), at the
	 * vehicle's speed and at the axle's own (a fast vehicle a second behind a crawling one is
	 * close only at the slow one's speed), two axles of one lane segment are one vehicle's,
	 * whatever their speeds say (a hopping trailer axle's moments can read 50 % fast and its
	 * hump still look steady) and even when their offsets disagree by up to a half track
	 * (below) */
	double gap_min_m = MIN_VEHICLE_GAP_M + MIN_HEADWAY_S * v;
	double own_spacing = a->speed_kmh / 3.6 * (double)(a->t_ns - last->t_ns) * 1e-9;
	bool inseparable = a->lane_index == last->lane_index && a->lanes_mask == last->lanes_mask &&
			   spacing < gap_min_m && (a->speed_partial || own_spacing < gap_min_m);
	/* the speed rules below: not for an axle without a speed of its own, nor an inseparable one */
	bool speed_rules = !a->speed_partial && !inseparable;
	/* speed may change between axles (braking: flagged later) and single axles' estimates
	 * scatter, but not like another vehicle's; a light axle's speed is not trusted for it,
	 * nor one whose force varied over the crossing: that one must keep the track */
	double dy = fabs(a->y_road_m - last->y_road_m);
	double vtol = (speed_trusted(a) && wsum_t > 0 && a->load_kn > 0.7 * heaviest ? 3 : 4) *
		      pc->speed_tolerance_rel;
	if (speed_rules && a->load_kn > 0.35 * heaviest && (speed_trusted(a) || dy > UNTRUSTED_OFFSET_M) &&
	    fabs(a->speed_kmh - v_kmh) > vtol * fmax(v_kmh, 1))
		return 0;
	/* An axle twice as fast or half as fast as the vehicle, and so far behind at its own speed
	 * that no vehicle is that long, is another vehicle (a van at 112 km/h one second behind a
	 * bus at 15 km/h). A hopping empty trailer's axle alone reads up to 85 % fast on a class B
	 * road, so speed alone cannot tell (nor can the trusted flag, on that road). An axle whose
	 * tyre landed on the joint or left it half-way (speed_partial) has no speed of its own: its
	 * moments read up to five times off. */
	if (speed_rules && (a->speed_kmh > 2 * v_kmh || 2 * a->speed_kmh < v_kmh) &&
	    own_spacing > pc->max_axle_spacing_m)
		return 0;
	/* Inseparable axles whose offsets disagree by up to a half track: a wheel beyond the
	 * station's instrumented width takes its share off one axle's load centroid and not the
	 * next's (a semi-trailer 0.9 m off its lane's centre: its steer axle's outer wheel off the
	 * joint, the drive axle's twin tyres half on it, their offsets 0.66 m apart); the record is
	 * flagged off_edge, its loads miss that wheel's share */
	bool off_edge = false;
	if (dy > pc->offset_tolerance_m) {
		off_edge = inseparable && dy <= EDGE_DY_MAX_M;
		if (!off_edge)
			return 0;
	}
	/* A gap as long as a coupling: in queued traffic the next vehicle can follow as close (one
	 * second at 30 km/h is 8 m), so there the axle must keep the vehicle's track closely (a
	 * trailer follows its tractor's track; the offset does not depend on the tyre force) */
	if (spacing >= COUPLING_SPACING_M && dy > 0.5 * pc->offset_tolerance_m)
		return 0;
	/* nothing follows a trailer's tridem */
	int group = 1;
	for (int i = ov->n - 1; i > 0; i--) {
		if (v * (double)(ov->axles[i].t_ns - ov->axles[i - 1].t_ns) * 1e-9 >= pc->group_spacing_m)
			break;
		group++;
	}
	if (group >= 3 && spacing >= pc->group_spacing_m)
		return 0;
	/* In slow traffic the gap between two vehicles can be as short as a spacing within one;
	 * there the loads tell them apart (at speed the spacing does, and a hopping empty trailer's
	 * axle can read as light as a car's) */
	if (v_kmh < SLOW_TRAFFIC_KMH) {
		/* a car or van does not pull a truck's axle */
		if (heaviest < LIGHT_AXLE_KN && a->load_kn > HEAVY_AXLE_KN && a->load_kn > 3 * heaviest)
			return 0;
		/* and a truck's unit is not followed, in the same vehicle, by a car's axle; an empty
		 * trailer's axle that hops over the joint can read as light, but it leads a group */
		if (heaviest > HEAVY_AXLE_KN && a->load_kn < CAR_LIGHT_KN && spacing >= pc->group_spacing_m &&
		    !leads_group(p, a, v))
			return 0;
	}
	return off_edge ? FIT_OFF_EDGE : 1;
}

static int64_t close_time(const struct wim_pipeline *p, const struct pl_vehicle_open *ov)
{
	/* when the next axle, at most max_axle_spacing_m behind, would have arrived */
	double v = fmax(ov->last_speed_kmh / 3.6, 0.1);
	double wait = fmin(p->cfg->processing.max_axle_spacing_m / v, p->cfg->processing.max_axle_gap_s);
	return ov->last_t_ns + (int64_t)(wait * 1e9);
}

void pl_assembly_advance(struct wim_pipeline *p, int64_t watermark_ns, int flush)
{
	if (watermark_ns == INT64_MIN && !flush)
		return;
	int64_t win = (int64_t)(p->cfg->processing.straddle_window_s * 1e9);
	int64_t final_before = flush ? INT64_MAX : watermark_ns - win;
	merge_straddlers(p, final_before);
	int used = 0;
	for (; used < p->n_pending; used++) {
		struct pl_axle *a = &p->pending[used];
		if (a->t_ns >= final_before)
			break;
		if (a->merged)
			continue;
		/* close vehicles that this axle is too late for */
		for (int l = 0; l < p->n_lanes; l++)
			if (p->open[l].active && close_time(p, &p->open[l]) < a->t_ns)
				emit_vehicle(p, &p->open[l], l);
		int lane = a->lane_index;
		if (a->lanes_mask & ~(1 << (p->lanes[lane].lane - 1))) {
			/* a straddler: the lane whose open vehicle it continues, else its centroid's */
			int other = -1;
			for (int l = 0; l < p->n_lanes; l++)
				if (l != lane && (a->lanes_mask & (1 << (p->lanes[l].lane - 1))))
					other = l;
			if (!fits(p, &p->open[lane], a) && other >= 0 && fits(p, &p->open[other], a))
				lane = other;
			else if (!fits(p, &p->open[lane], a))
				lane = lane_of_y(p, a->y_road_m, lane);
		}
		struct pl_vehicle_open *ov = &p->open[lane];
		int fit = fits(p, ov, a);
		if (!fit && ov->active)
			emit_vehicle(p, ov, lane);
		if (!ov->active) {
			ov->active = 1;
			ov->n = 0;
		}
		ov->axles[ov->n++] = *a;
		if (fit == FIT_OFF_EDGE)
			ov->axles[ov->n - 1].flags |= WIM_FLAG_OFF_EDGE;
		ov->last_t_ns = a->t_ns;
		ov->last_speed_kmh = a->speed_kmh;
	}
	if (used > 0) {
		memmove(p->pending, p->pending + used, sizeof(*p->pending) * (size_t)(p->n_pending - used));
		p->n_pending -= used;
	}
	for (int l = 0; l < p->n_lanes; l++)
		if (p->open[l].active && (flush || close_time(p, &p->open[l]) < final_before))
			emit_vehicle(p, &p->open[l], l);
}
