/* meta.c: joint geometry helpers and the JSON form of capture metadata (jansson). */
#include "wim/meta.h"

#include <jansson.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "wim/stream.h"
#include "wim/yamldoc.h"

double wim_joint_total_width_m(const struct wim_joint_geometry *g, double gap_m)
{
	return (g->n_lamellae + 1) * gap_m + g->n_lamellae * g->lamella_width_m;
}

double wim_joint_moment_k_m(const struct wim_joint_geometry *g, double gap_m)
{
	double pitch = g->lamella_width_m + gap_m, sum_x2 = 0;
	for (int j = 0; j < g->n_lamellae; j++) {
		double xj = (j - 0.5 * (g->n_lamellae - 1)) * pitch;
		sum_x2 += xj * xj;
	}
	double l_bar = 2 * wim_joint_bearing_x_m(g, gap_m, WIM_END_REAR);
	return l_bar > 0 ? 4 * sum_x2 / (g->n_lamellae * l_bar) : 0;
}

double wim_joint_lamella_x_m(const struct wim_joint_geometry *g, double gap_m, int lamella)
{
	double w = wim_joint_total_width_m(g, gap_m);
	return -0.5 * w + (lamella + 1) * gap_m + lamella * g->lamella_width_m + 0.5 * g->lamella_width_m;
}

double wim_joint_bearing_x_m(const struct wim_joint_geometry *g, double gap_m, enum wim_channel_end e)
{
	double half = 0.5 * wim_joint_total_width_m(g, gap_m) + g->bar_end_offset_m;
	return e == WIM_END_FRONT ? -half : half;
}

void wim_joint_geometry_default(struct wim_joint_geometry *g)
{
	memset(g, 0, sizeof(*g));
	g->n_lamellae = 3;
	g->lamella_width_m = 0.16;
	g->gap_nominal_m = 0.040;
	g->segment_length_m = 3.75;
	g->segment_y0_m = 0.0;
	g->n_bars = 3;
	g->bar_y_m[0] = 0.45;
	g->bar_y_m[1] = 1.875;
	g->bar_y_m[2] = 3.30;
	g->bar_end_offset_m = 0.15;
	g->lamella_drop_mm = 2.0;
	g->direction = 1;
}

int wim_joint_geometry_check(const struct wim_joint_geometry *g, struct wim_diag *d)
{
	/* one lamella has no lever between its bearings' shares: no speed from the moments */
	if (g->n_lamellae < 2 || g->n_lamellae > WIM_MAX_LAMELLAE)
		return wim_diag_set(d, -EINVAL, NULL, 0, 0, "joint: n_lamellae must be 2..%d",
				    WIM_MAX_LAMELLAE);
	if (!(g->lamella_width_m > 0.01 && g->lamella_width_m < 1.0))
		return wim_diag_set(d, -EINVAL, NULL, 0, 0, "joint: lamella_width_m must be in (0.01, 1) m");
	if (!(g->gap_nominal_m >= 0.0 && g->gap_nominal_m < 0.2))
		return wim_diag_set(d, -EINVAL, NULL, 0, 0, "joint: gap_nominal_m must be in [0, 0.2) m");
	if (!(g->segment_length_m > 0.5 && g->segment_length_m < 10.0))
		return wim_diag_set(d, -EINVAL, NULL, 0, 0, "joint: segment_length_m must be in (0.5, 10) m");
	if (g->n_bars < 2 || g->n_bars > WIM_MAX_BARS)
		return wim_diag_set(d, -EINVAL, NULL, 0, 0, "joint: n_bars must be 2..%d", WIM_MAX_BARS);
	for (int i = 0; i < g->n_bars; i++) {
		if (!(g->bar_y_m[i] >= 0.0 && g->bar_y_m[i] <= g->segment_length_m))
			return wim_diag_set(d, -EINVAL, NULL, 0, 0, "joint: bar_y_m[%d] outside the segment",
					    i);
		if (i > 0 && !(g->bar_y_m[i] > g->bar_y_m[i - 1]))
			return wim_diag_set(d, -EINVAL, NULL, 0, 0, "joint: bar_y_m must increase");
	}
	if (!(g->bar_end_offset_m >= 0.0 && g->bar_end_offset_m < 1.0))
		return wim_diag_set(d, -EINVAL, NULL, 0, 0, "joint: bar_end_offset_m must be in [0, 1) m");
	if (!(fabs(g->lamella_drop_mm) < 50.0))
		return wim_diag_set(d, -EINVAL, NULL, 0, 0, "joint: lamella_drop_mm must be within ±50 mm");
	if (g->direction != 1 && g->direction != -1)
		return wim_diag_set(d, -EINVAL, NULL, 0, 0, "joint: direction must be +1 or -1");
	return 0;
}

int wim_joint_geometry_parse(struct wim_yctx *c, const struct wim_ynode *node, struct wim_joint_geometry *g)
{
	if (c->err)
		return c->err;
	if (!node || node->type != WIM_Y_MAP)
		return wim_y_error(c, node, "joint geometry must be a mapping");
	/* the ranges of wim_joint_geometry_check, so that errors point at the key (its open
	 * bounds themselves are caught by the check below) */
	struct wim_joint_geometry t = *g;
	t.n_lamellae = (int)wim_y_int(c, node, "n_lamellae", false, t.n_lamellae, 2, WIM_MAX_LAMELLAE);
	t.lamella_width_m = wim_y_num(c, node, "lamella_width_m", false, t.lamella_width_m, 0.01, 1.0);
	t.gap_nominal_m = wim_y_num(c, node, "gap_nominal_m", false, t.gap_nominal_m, 0.0, 0.2);
	t.segment_length_m = wim_y_num(c, node, "segment_length_m", false, t.segment_length_m, 0.5, 10.0);
	t.segment_y0_m = wim_y_num(c, node, "segment_y0_m", false, t.segment_y0_m, -1000.0, 1000.0);
	t.bar_end_offset_m = wim_y_num(c, node, "bar_end_offset_m", false, t.bar_end_offset_m, 0.0, 1.0);
	t.lamella_drop_mm = wim_y_num(c, node, "lamella_drop_mm", false, t.lamella_drop_mm, -50.0, 50.0);
	t.direction = (int)wim_y_int(c, node, "direction", false, t.direction, -1, 1);
	const struct wim_ynode *dn = wim_ymap_lookup(node, "direction");
	if (!c->err && t.direction == 0)
		return wim_y_error(c, dn, "'direction' must be +1 or -1");
	const struct wim_ynode *bars = wim_y_seq(c, node, "bar_y_m", false);
	if (bars) {
		double y[WIM_MAX_BARS];
		int nb = wim_y_num_array(c, node, "bar_y_m", true, y, 2, WIM_MAX_BARS, -1e3, 1e3);
		for (int i = 0; !c->err && i < nb; i++) {
			if (!(y[i] >= 0.0 && y[i] <= t.segment_length_m))
				return wim_y_error(c, bars->items[i],
						   "'bar_y_m'[%d] = %g m is outside the segment [0, %g] m", i,
						   y[i], t.segment_length_m);
			if (i > 0 && !(y[i] > y[i - 1]))
				return wim_y_error(c, bars->items[i], "'bar_y_m' must increase");
		}
		if (c->err)
			return c->err;
		t.n_bars = nb;
		memset(t.bar_y_m, 0, sizeof(t.bar_y_m));
		memcpy(t.bar_y_m, y, sizeof(double) * (size_t)nb);
	}
	if (c->err)
		return c->err;
	struct wim_diag d = { 0 };
	if (wim_joint_geometry_check(&t, &d)) {
		/* open range bounds, or bars kept from g that a new length leaves outside */
		return wim_y_error(c, bars ? bars : node, "%s", d.msg);
	}
	*g = t;
	return 0;
}

const char *wim_channel_end_str(enum wim_channel_end e)
{
	switch (e) {
	case WIM_END_FRONT:
		return "front";
	case WIM_END_REAR:
		return "rear";
	case WIM_END_GAP:
		return "gap";
	}
	return "?";
}

int wim_channel_end_parse(const char *s, enum wim_channel_end *ret)
{
	if (!strcmp(s, "front"))
		*ret = WIM_END_FRONT;
	else if (!strcmp(s, "rear"))
		*ret = WIM_END_REAR;
	else if (!strcmp(s, "gap"))
		*ret = WIM_END_GAP;
	else
		return -EINVAL;
	return 0;
}

static json_t *geometry_to_json(const struct wim_joint_geometry *g)
{
	json_t *bars = json_array();
	for (int i = 0; i < g->n_bars; i++)
		json_array_append_new(bars, json_real(g->bar_y_m[i]));
	return json_pack("{s:i,s:f,s:f,s:f,s:f,s:o,s:f,s:f,s:i}", "n_lamellae", g->n_lamellae,
			 "lamella_width_m", g->lamella_width_m, "gap_nominal_m", g->gap_nominal_m,
			 "segment_length_m", g->segment_length_m, "segment_y0_m", g->segment_y0_m, "bar_y_m",
			 bars, "bar_end_offset_m", g->bar_end_offset_m, "lamella_drop_mm", g->lamella_drop_mm,
			 "direction", g->direction);
}

char *wim_meta_to_json(const struct wim_capture_meta *m)
{
	json_t *streams = json_array();
	for (int s = 0; s < m->n_streams; s++) {
		const struct wim_stream_meta *sm = &m->streams[s];
		json_t *chs = json_array();
		for (int c = 0; c < sm->n_channels; c++) {
			const struct wim_channel_meta *ch = &sm->ch[c];
			json_array_append_new(
				chs, json_pack("{s:s,s:i,s:i,s:s,s:s,s:f,s:f}", "name", ch->name, "lane",
					       ch->lane, "bar", ch->bar, "end", wim_channel_end_str(ch->end),
					       "unit", ch->unit, "scale", ch->scale, "offset", ch->offset));
		}
		json_array_append_new(streams,
				      json_pack("{s:I,s:I,s:s,s:o}", "stream_id", (json_int_t)sm->stream_id,
						"sample_rate_hz", (json_int_t)sm->sample_rate_hz, "encoding",
						sm->encoding == WIM_ENC_I32_COUNTS ? "i32_counts" : "f32_kn",
						"channels", chs));
	}
	json_t *lanes = json_array();
	for (int l = 0; l < m->n_lanes; l++)
		json_array_append_new(lanes, json_pack("{s:i,s:o}", "lane", m->lanes[l].lane, "joint",
						       geometry_to_json(&m->lanes[l].joint)));
	json_t *root = json_pack("{s:s,s:{s:s,s:s},s:o,s:o,s:s,s:I}", "schema", WIM_META_SCHEMA, "station",
				 "id", m->station_id, "name", m->station_name, "streams", streams, "lanes",
				 lanes, "generator", m->generator, "seed", (json_int_t)m->seed);
	if (!root)
		return NULL;
	char *s = json_dumps(root, JSON_COMPACT | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(10));
	json_decref(root);
	return s;
}

static int get_num(json_t *o, const char *key, double *ret, struct wim_diag *d, const char *where)
{
	json_t *v = json_object_get(o, key);
	if (!json_is_number(v))
		return wim_diag_set(d, -EINVAL, NULL, 0, 0, "metadata: %s: '%s' missing or not a number",
				    where, key);
	*ret = json_number_value(v);
	return 0;
}

static int get_int(json_t *o, const char *key, int *ret, struct wim_diag *d, const char *where)
{
	json_t *v = json_object_get(o, key);
	if (!json_is_integer(v))
		return wim_diag_set(d, -EINVAL, NULL, 0, 0, "metadata: %s: '%s' missing or not an integer",
				    where, key);
	json_int_t i = json_integer_value(v);
	if (i < INT32_MIN || i > INT32_MAX)
		return wim_diag_set(d, -EINVAL, NULL, 0, 0, "metadata: %s: '%s' out of range", where, key);
	*ret = (int)i;
	return 0;
}

static int get_str(json_t *o, const char *key, char *buf, size_t len, struct wim_diag *d, const char *where)
{
	json_t *v = json_object_get(o, key);
	if (!json_is_string(v))
		return wim_diag_set(d, -EINVAL, NULL, 0, 0, "metadata: %s: '%s' missing or not a string",
				    where, key);
	if (strlen(json_string_value(v)) >= len)
		return wim_diag_set(d, -EINVAL, NULL, 0, 0, "metadata: %s: '%s' longer than %zu", where, key,
				    len - 1);
	snprintf(buf, len, "%s", json_string_value(v));
	return 0;
}

static int geometry_from_json(json_t *o, struct wim_joint_geometry *g, struct wim_diag *d)
{
	int r;
	json_t *bars = json_object_get(o, "bar_y_m");
	if ((r = get_int(o, "n_lamellae", &g->n_lamellae, d, "joint")) ||
	    (r = get_num(o, "lamella_width_m", &g->lamella_width_m, d, "joint")) ||
	    (r = get_num(o, "gap_nominal_m", &g->gap_nominal_m, d, "joint")) ||
	    (r = get_num(o, "segment_length_m", &g->segment_length_m, d, "joint")) ||
	    (r = get_num(o, "segment_y0_m", &g->segment_y0_m, d, "joint")) ||
	    (r = get_num(o, "bar_end_offset_m", &g->bar_end_offset_m, d, "joint")) ||
	    (r = get_num(o, "lamella_drop_mm", &g->lamella_drop_mm, d, "joint")) ||
	    (r = get_int(o, "direction", &g->direction, d, "joint")))
		return r;
	if (!json_is_array(bars) || json_array_size(bars) < 1 || json_array_size(bars) > WIM_MAX_BARS)
		return wim_diag_set(d, -EINVAL, NULL, 0, 0,
				    "metadata: joint: bar_y_m must be an array of 1..%d", WIM_MAX_BARS);
	g->n_bars = (int)json_array_size(bars);
	for (int i = 0; i < g->n_bars; i++) {
		json_t *v = json_array_get(bars, (size_t)i);
		if (!json_is_number(v))
			return wim_diag_set(d, -EINVAL, NULL, 0, 0,
					    "metadata: joint: bar_y_m[%d] not a number", i);
		g->bar_y_m[i] = json_number_value(v);
	}
	return wim_joint_geometry_check(g, d);
}

int wim_meta_from_json(const char *text, size_t len, struct wim_capture_meta *ret, struct wim_diag *d)
{
	json_error_t jerr;
	json_t *root = json_loadb(text, len, 0, &jerr);
	if (!root)
		return wim_diag_set(d, -EINVAL, "metadata", jerr.line, jerr.column, "%s", jerr.text);
	struct wim_capture_meta *m = calloc(1, sizeof(*m));
	int r = -ENOMEM;
	if (!m)
		goto out_root;
	r = -EINVAL;
	json_t *schema = json_object_get(root, "schema");
	if (!json_is_string(schema) || strcmp(json_string_value(schema), WIM_META_SCHEMA) != 0) {
		wim_diag_set(d, r, NULL, 0, 0, "metadata: schema is not %s", WIM_META_SCHEMA);
		goto out_m;
	}
	json_t *st = json_object_get(root, "station");
	if (!json_is_object(st)) {
		wim_diag_set(d, r, NULL, 0, 0, "metadata: station missing");
		goto out_m;
	}
	if ((r = get_str(st, "id", m->station_id, sizeof(m->station_id), d, "station")) ||
	    (r = get_str(st, "name", m->station_name, sizeof(m->station_name), d, "station")))
		goto out_m;
	json_t *gen = json_object_get(root, "generator");
	if (json_is_string(gen))
		snprintf(m->generator, sizeof(m->generator), "%s", json_string_value(gen));
	json_t *seed = json_object_get(root, "seed");
	if (json_is_integer(seed))
		m->seed = (uint64_t)json_integer_value(seed);

	json_t *streams = json_object_get(root, "streams");
	r = -EINVAL;
	if (!json_is_array(streams) || json_array_size(streams) > WIM_MAX_STREAMS) {
		wim_diag_set(d, r, NULL, 0, 0, "metadata: streams must be an array of at most %d",
			     WIM_MAX_STREAMS);
		goto out_m;
	}
	m->n_streams = (int)json_array_size(streams);
	for (int s = 0; s < m->n_streams; s++) {
		json_t *so = json_array_get(streams, (size_t)s);
		struct wim_stream_meta *sm = &m->streams[s];
		int id, rate;
		char enc[16];
		if ((r = get_int(so, "stream_id", &id, d, "stream")) ||
		    (r = get_int(so, "sample_rate_hz", &rate, d, "stream")) ||
		    (r = get_str(so, "encoding", enc, sizeof(enc), d, "stream")))
			goto out_m;
		r = -EINVAL;
		if (id < 0 || rate <= 0 || (unsigned)rate > WIM_FRAME_MAX_RATE_HZ) {
			wim_diag_set(d, r, NULL, 0, 0, "metadata: stream %d: bad id or sample rate", s);
			goto out_m;
		}
		sm->stream_id = (uint32_t)id;
		sm->sample_rate_hz = (uint32_t)rate;
		if (!strcmp(enc, "f32_kn"))
			sm->encoding = WIM_ENC_F32_KN;
		else if (!strcmp(enc, "i32_counts"))
			sm->encoding = WIM_ENC_I32_COUNTS;
		else {
			wim_diag_set(d, r, NULL, 0, 0, "metadata: stream %d: unknown encoding '%s'", s, enc);
			goto out_m;
		}
		json_t *chs = json_object_get(so, "channels");
		if (!json_is_array(chs) || json_array_size(chs) < 1 ||
		    json_array_size(chs) > WIM_MAX_STREAM_CHANNELS) {
			wim_diag_set(d, r, NULL, 0, 0, "metadata: stream %d: channels must be 1..%d", s,
				     WIM_MAX_STREAM_CHANNELS);
			goto out_m;
		}
		sm->n_channels = (int)json_array_size(chs);
		for (int c = 0; c < sm->n_channels; c++) {
			json_t *co = json_array_get(chs, (size_t)c);
			struct wim_channel_meta *ch = &sm->ch[c];
			char end[8];
			if ((r = get_str(co, "name", ch->name, sizeof(ch->name), d, "channel")) ||
			    (r = get_int(co, "lane", &ch->lane, d, "channel")) ||
			    (r = get_int(co, "bar", &ch->bar, d, "channel")) ||
			    (r = get_str(co, "end", end, sizeof(end), d, "channel")) ||
			    (r = get_str(co, "unit", ch->unit, sizeof(ch->unit), d, "channel")) ||
			    (r = get_num(co, "scale", &ch->scale, d, "channel")) ||
			    (r = get_num(co, "offset", &ch->offset, d, "channel")))
				goto out_m;
			if ((r = wim_channel_end_parse(end, &ch->end))) {
				wim_diag_set(d, r, NULL, 0, 0,
					     "metadata: channel %s: end '%s' is not front, rear or gap",
					     ch->name, end);
				goto out_m;
			}
		}
	}
	json_t *lanes = json_object_get(root, "lanes");
	r = -EINVAL;
	if (!json_is_array(lanes) || json_array_size(lanes) > WIM_MAX_LANES) {
		wim_diag_set(d, r, NULL, 0, 0, "metadata: lanes must be an array of at most %d",
			     WIM_MAX_LANES);
		goto out_m;
	}
	m->n_lanes = (int)json_array_size(lanes);
	for (int l = 0; l < m->n_lanes; l++) {
		json_t *lo = json_array_get(lanes, (size_t)l);
		if ((r = get_int(lo, "lane", &m->lanes[l].lane, d, "lane")))
			goto out_m;
		json_t *jo = json_object_get(lo, "joint");
		if (!json_is_object(jo)) {
			r = wim_diag_set(d, -EINVAL, NULL, 0, 0, "metadata: lane %d: joint missing",
					 m->lanes[l].lane);
			goto out_m;
		}
		if ((r = geometry_from_json(jo, &m->lanes[l].joint, d)))
			goto out_m;
	}
	*ret = *m;
	r = 0;
out_m:
	free(m);
out_root:
	json_decref(root);
	return r;
}

const struct wim_stream_meta *wim_meta_find_stream(const struct wim_capture_meta *m, uint32_t stream_id)
{
	for (int i = 0; i < m->n_streams; i++)
		if (m->streams[i].stream_id == stream_id)
			return &m->streams[i];
	return NULL;
}

const struct wim_lane_meta *wim_meta_find_lane(const struct wim_capture_meta *m, int lane)
{
	for (int i = 0; i < m->n_lanes; i++)
		if (m->lanes[i].lane == lane)
			return &m->lanes[i];
	return NULL;
}
