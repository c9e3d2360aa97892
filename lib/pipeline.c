/* pipeline.c: the streaming front of the correction stage: frames in, per-channel scaling,
 * health and zero tracking, per-lane timelines with sequence and clock checks, and event
 * detection with hysteresis on the lane force sum. Closed events go to event.c, their axles
 * to assembly.c. Allocation happens at create and at a lane's first frame only. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pipeline_internal.h"

const char *wim_channel_status_str(enum wim_channel_status s)
{
	static const char *const names[] = { "ok", "missing", "nan", "stuck", "saturated", "noisy", "dead" };
	return (unsigned)s < WIM_ARRAY_SIZE(names) ? names[s] : "?";
}

static struct pl_stream *find_stream(struct wim_pipeline *p, uint32_t id)
{
	for (int i = 0; i < p->n_streams; i++)
		if (p->streams[i].id == id)
			return &p->streams[i];
	return NULL;
}

void wim_pipeline_free(struct wim_pipeline *p)
{
	if (!p)
		return;
	for (int l = 0; l < p->n_lanes; l++) {
		free(p->lanes[l].cond);
		free(p->lanes[l].raw);
		free(p->lanes[l].bad);
		wim_deconv_free(p->lanes[l].dc);
		wim_response_free(&p->lanes[l].resp);
		free(p->lanes[l].dc_y);
		free(p->lanes[l].dc_p);
	}
	for (int i = 0; i < p->n_snips; i++)
		free(p->snips[i].buf);
	free(p->snips);
	free(p->work);
	free(p);
}

/* The lane's line of the response file and its inverse; a lane the file does not name keeps
 * the other speed estimates. A model that does not fit the lane's joint is refused. */
static int lane_response(struct wim_pipeline *p, struct pl_lane *l, struct wim_diag *diag)
{
	const struct wim_config *cfg = p->cfg;
	const struct wim_joint_geometry *g = &l->cfg->geom;
	struct wim_response_info info;
	int e = wim_response_read_file(cfg->response_file, l->lane, &l->resp, &info, diag);
	if (e == -ENOENT)
		return 0;
	if (e)
		return e;
	if (l->resp.n_out != l->n_bearings || l->resp.n_lamellae != g->n_lamellae ||
	    fabs(info.segment_length_m - g->segment_length_m) > 1e-3)
		return wim_diag_set(
			diag, -EINVAL, cfg->response_file, 0, 0,
			"lane %d: the response is of %d bearings, %d lamellae and a %.3f m segment, "
			"the lane has %d, %d and %.3f m",
			l->lane, l->resp.n_out, l->resp.n_lamellae, info.segment_length_m, l->n_bearings,
			g->n_lamellae, g->segment_length_m);
	int n = 256;
	while (n < PL_DECONV_WINDOW_S * l->resp.rate_hz && n < 65536)
		n *= 2;
	l->dc_n = n;
	l->dc_y = malloc(sizeof(double) * (size_t)n * l->n_bearings);
	l->dc_p = malloc(sizeof(double) * (size_t)n * g->n_lamellae);
	if (!l->dc_y || !l->dc_p)
		return -ENOMEM;
	if ((e = wim_deconv_create(&l->resp, n, PL_DECONV_LAMBDA, cfg->processing.deconv_fmax_hz, &l->dc)))
		return wim_diag_set(diag, e, cfg->response_file, 0, 0, "lane %d: the response's inverse: %s",
				    l->lane, wim_strerror(e));
	return 0;
}

int wim_pipeline_create(const struct wim_config *cfg, const struct wim_pipeline_sink *sink,
			struct wim_pipeline **ret, struct wim_diag *diag)
{
	struct wim_pipeline *p = calloc(1, sizeof(*p));
	if (!p)
		return -ENOMEM;
	p->cfg = cfg;
	if (sink)
		p->sink = *sink;
	int e = -EINVAL;
	p->n_lanes = cfg->n_lanes;
	for (int i = 0; i < cfg->n_lanes; i++) {
		struct pl_lane *l = &p->lanes[i];
		l->cfg = &cfg->lanes[i];
		l->lane = cfg->lanes[i].lane;
		l->index = i;
		l->n_bars = l->cfg->geom.n_bars;
		l->n_bearings = 2 * l->n_bars;
		l->n_slots = l->n_bearings + 1;
		l->gap_m = l->cfg->geom.gap_nominal_m;
		l->gap_filt_mm = 1e3 * l->gap_m * (l->cfg->geom.n_lamellae + 1);
		l->h.lane = l->lane;
		l->h.steer_drift_factor = 1.0;
		l->stream_id = UINT32_MAX;
	}
	p->n_channels = cfg->n_channels;
	for (int c = 0; c < cfg->n_channels; c++) {
		const struct wim_channel_cfg *cc = &cfg->channels[c];
		struct pl_channel *ch = &p->ch[c];
		ch->cfg_index = c;
		ch->lane_index = -1;
		for (int i = 0; i < p->n_lanes; i++)
			if (p->lanes[i].lane == cc->lane)
				ch->lane_index = i;
		if (ch->lane_index < 0) {
			wim_diag_set(diag, e, cfg->path, 0, 0, "channel %s: lane %d is not configured",
				     cc->name, cc->lane);
			goto fail;
		}
		struct pl_lane *l = &p->lanes[ch->lane_index];
		if (cc->end == WIM_END_GAP)
			ch->slot = l->n_bearings;
		else if (cc->bar >= 1 && cc->bar <= l->n_bars)
			ch->slot = 2 * (cc->bar - 1) + (cc->end == WIM_END_REAR);
		else {
			wim_diag_set(diag, e, cfg->path, 0, 0, "channel %s: bar %d outside 1..%d", cc->name,
				     cc->bar, l->n_bars);
			goto fail;
		}
		if (l->chp[ch->slot]) {
			wim_diag_set(diag, e, cfg->path, 0, 0,
				     "channel %s: lane %d bar %d %s is configured twice", cc->name, cc->lane,
				     cc->bar, wim_channel_end_str(cc->end));
			goto fail;
		}
		l->chp[ch->slot] = ch;
		ch->scale = cc->scale;
		ch->offset = cc->offset;
		ch->range_kn = cc->range_kn > 0 ? cc->range_kn : 1e9;
		if (l->stream_id != UINT32_MAX && l->stream_id != cc->stream_id) {
			wim_diag_set(
				diag, e, cfg->path, 0, 0,
				"channel %s: all channels of lane %d must come from one stream (%u and %u)",
				cc->name, cc->lane, l->stream_id, cc->stream_id);
			goto fail;
		}
		l->stream_id = cc->stream_id;
		struct pl_stream *st = find_stream(p, cc->stream_id);
		if (!st) {
			if (p->n_streams == WIM_MAX_STREAMS) {
				wim_diag_set(diag, e, cfg->path, 0, 0, "more than %d streams",
					     WIM_MAX_STREAMS);
				goto fail;
			}
			st = &p->streams[p->n_streams++];
			st->id = cc->stream_id;
			st->lane_index = ch->lane_index;
			st->h.stream_id = st->id;
			for (int k = 0; k < WIM_FRAME_MAX_CHANNELS; k++)
				st->map[k] = -1;
		} else if (st->lane_index != ch->lane_index) {
			wim_diag_set(diag, e, cfg->path, 0, 0,
				     "stream %u feeds two lanes; one stream per lane segment", st->id);
			goto fail;
		}
		if (cc->index < 0 || cc->index >= WIM_FRAME_MAX_CHANNELS) {
			wim_diag_set(diag, e, cfg->path, 0, 0, "channel %s: index %d out of range", cc->name,
				     cc->index);
			goto fail;
		}
		st->map[cc->index] = c;
		if (cc->index + 1 > st->n_map)
			st->n_map = cc->index + 1;
	}
	for (int i = 0; i < p->n_lanes; i++) {
		struct pl_lane *l = &p->lanes[i];
		for (int s = 0; s < l->n_bearings; s++)
			if (!l->chp[s]) {
				wim_diag_set(diag, e, cfg->path, 0, 0, "lane %d: no channel for bar %d %s",
					     l->lane, s / 2 + 1, s % 2 ? "rear" : "front");
				goto fail;
			}
		int er = cfg->response_file[0] ? lane_response(p, l, diag) : 0;
		if (er) {
			e = er;
			goto fail;
		}
	}
	*ret = p;
	return 0;
fail:
	wim_pipeline_free(p);
	return e;
}

/* The lane's buffers, sized for the longest event plus history, at its first frame. */
static int lane_start(struct wim_pipeline *p, struct pl_lane *l, uint32_t rate_hz, int64_t t0_ns)
{
	const struct wim_processing_cfg *pc = &p->cfg->processing;
	l->rate_hz = rate_hz;
	l->dt = 1.0 / rate_hz;
	if (!l->cond) {
		/* an event's window starts pre_s before its first sample above the threshold and
		 * is cut max_event_s after that start, so its pre- and post-samples are within
		 * max_event_s; the margin covers the last frame's samples */
		size_t ring_n = (size_t)((pc->max_event_s + PL_RING_S) * rate_hz);
		size_t need = ring_n * (size_t)PL_EVENT_WORK(l->n_bars);
		if (need > p->work_n) {
			double *w = realloc(p->work, need * sizeof(double));
			if (!w)
				return -ENOMEM;
			p->work = w;
			p->work_n = need;
		}
		/* all or nothing: the next frame tries again on a failure */
		float *cond = calloc(ring_n * (size_t)l->n_slots, sizeof(float));
		float *raw = calloc(ring_n * (size_t)l->n_slots, sizeof(float));
		uint8_t *bad = calloc(ring_n, 1);
		if (!cond || !raw || !bad) {
			free(cond);
			free(raw);
			free(bad);
			return -ENOMEM;
		}
		l->ring_n = ring_n;
		l->cond = cond;
		l->raw = raw;
		l->bad = bad;
		l->ring_pos = (size_t)(l->k % (int64_t)ring_n); /* k % ring_n, as pl_ring_pos */
	}
	l->t_base_ns = t0_ns;
	l->k_base = l->k;
	l->timeline_ok = 1;
	l->warmup_k = l->k + (int64_t)(0.5 * rate_hz);
	return 0;
}

static void close_event(struct wim_pipeline *p, struct pl_lane *l, int partial)
{
	const struct wim_processing_cfg *pc = &p->cfg->processing;
	int64_t k0 = l->ev_start_k, k1 = l->ev_last_above_k + (int64_t)(pc->post_s * l->rate_hz);
	if (k1 > l->k)
		k1 = l->k;
	if (k0 < l->k - (int64_t)l->ring_n + 1)
		k0 = l->k - (int64_t)l->ring_n + 1;
	uint32_t flags = l->ev_flags | (partial ? WIM_FLAG_PARTIAL : 0);
	uint32_t id = ++l->next_event_id;
	l->in_event = 0;
	l->ev_quiet_until_k = l->k + (int64_t)(pc->ringing_s * l->rate_hz);
	l->h.in_event = 0;
	l->h.events++;
	if (k1 - k0 < 4)
		return;
	pl_snippet_store(p, l, k0, k1, id);
	uint64_t axles0 = p->axles;
	pl_event_analyse(p, l, k0, k1, flags, id);
	if (p->sink.event)
		for (int i = 0; i < p->n_snips; i++)
			if (p->snips[i].event_id == id && p->snips[i].lane_index == l->index)
				p->sink.event(p->sink.ctx, l->lane, (int)(p->axles - axles0), &p->snips[i].s);
	pl_snippet_release(p, id, l->index); /* the analysis holds its own references */
}

/* The lane's stream changed its sample rate: the open event is cut and the rings go, so that
 * lane_start makes them again for the new rate. The zeros and the noise stay: the same load
 * cells. */
static void lane_restart(struct wim_pipeline *p, struct pl_lane *l)
{
	if (l->in_event) {
		l->ev_flags |= WIM_FLAG_DATA_GAP;
		close_event(p, l, 1);
	}
	free(l->cond);
	free(l->raw);
	free(l->bad);
	l->cond = l->raw = NULL;
	l->bad = NULL;
	l->timeline_ok = 0;
}

static inline uint32_t le32(const uint8_t *q)
{
	return (uint32_t)q[0] | ((uint32_t)q[1] << 8) | ((uint32_t)q[2] << 16) | ((uint32_t)q[3] << 24);
}

/* Where a run of a lane's samples comes from: a frame's payload (each slot's column, scale and
 * offset), or nothing (a hole: every value missing). */
struct pl_src {
	const uint8_t *payload;
	size_t stride; /* bytes per sample of all the frame's channels */
	int f32;
	int data_ok; /* 0: the samples were lost */
	int col[PL_MAX_SLOTS]; /* frame channel per slot, -1: no value (NaN) */
	double scale[PL_MAX_SLOTS], offset[PL_MAX_SLOTS];
};

/* One slot's values of src's samples i0 .. i0 + n - 1, in engineering units (NaN without one). */
static void src_column(const struct pl_src *src, int slot, size_t i0, int n, double *val)
{
	int col = src->col[slot];
	if (col < 0) {
		for (int i = 0; i < n; i++)
			val[i] = NAN;
		return;
	}
	const double scale = src->scale[slot], offset = src->offset[slot];
	const uint8_t *q = src->payload + i0 * src->stride + 4 * (size_t)col;
	if (src->f32)
		for (int i = 0; i < n; i++, q += src->stride) {
			uint32_t bits = le32(q);
			float f;
			memcpy(&f, &bits, sizeof(f));
			val[i] = (double)f * scale + offset;
		}
	else
		for (int i = 0; i < n; i++, q += src->stride)
			val[i] = (double)(int32_t)le32(q) * scale + offset;
}

/* per-sample facts of a chunk that the sequential pass needs (lane_chunk) */
enum {
	PL_S_SENSOR = 1, /* a bearing value was unusable (NaN while data flowed) */
	PL_S_SATURATED = 2, /* a bearing reached its range */
	PL_S_FAULTY = 4, /* after the sample a bearing is stuck, dead, NaN or missing */
	PL_S_NOT_OK = 8, /* after the sample a bearing is neither ok nor noisy */
	PL_S_GAP_BAD = 16, /* no usable gap reading */
};
#define PL_CHUNK 256 /* samples per chunk; the ring keeps PL_RING_S beyond the longest event */

/* The gap sensor over a chunk: total opening in mm, slowly filtered (time constant 1 s). Its
 * state lives in locals over the loop, as the bearings' does (lane_bearing_columns). */
static void lane_gap_column(struct wim_pipeline *p, struct pl_lane *l, const struct pl_src *src, size_t i0,
			    int n, uint8_t *fl)
{
	const struct wim_processing_cfg *pc = &p->cfg->processing;
	const int gs = l->n_bearings;
	const size_t ns = (size_t)l->n_slots, ring_n = l->ring_n;
	const double alpha = l->dt / 1.0, lo = pc->gap_min_mm, hi = pc->gap_max_mm;
	struct pl_channel *c = l->chp[gs];
	float *const raw = l->raw + gs, *const cond = l->cond + gs;
	size_t pos = l->ring_pos;
	double val[PL_CHUNK];
	if (!c) {
		for (int i = 0; i < n; i++) {
			raw[pos * ns] = cond[pos * ns] = NAN;
			fl[i] |= PL_S_GAP_BAD;
			if (++pos == ring_n)
				pos = 0;
		}
		l->gap_ok = 0;
		return;
	}
	src_column(src, gs, i0, n, val);
	double filt = l->gap_filt_mm;
	int ok = l->gap_ok;
	enum wim_channel_status st = c->status;
	uint64_t n_bad = 0;
	for (int i = 0; i < n; i++) {
		double v = val[i];
		raw[pos * ns] = cond[pos * ns] = (float)v;
		if (isfinite(v) && v >= lo && v <= hi) {
			if (!ok) {
				filt = v;
				ok = 1;
			}
			filt += alpha * (v - filt);
			st = WIM_CH_OK;
		} else {
			st = isfinite(v) ? WIM_CH_STUCK : WIM_CH_NAN;
			n_bad++;
			ok = 0;
			fl[i] |= PL_S_GAP_BAD;
		}
		if (++pos == ring_n)
			pos = 0;
	}
	l->gap_filt_mm = filt;
	l->gap_ok = ok;
	c->status = st;
	c->bad_samples += n_bad;
}

/* One bearing channel's running state over a chunk, in locals (the build has no strict
 * aliasing, so each store to the ring would otherwise make the compiler load every field of
 * the channel again). */
struct col_state {
	double zero, var;
	uint64_t n_idle, same_run, good_run, n_bad;
	float last;
	enum wim_channel_status st;
};

/* What the chunk's channels share. */
struct col_const {
	double zero_alpha;
	uint64_t zero_n, stuck_n, hold_n;
	int data_ok;
	uint8_t fault_nan;
};

static inline void col_load(struct col_state *cs, const struct pl_channel *c)
{
	*cs = (struct col_state){
		.zero = c->zero_kn,
		.var = c->var_kn2,
		.n_idle = c->n_idle,
		.same_run = c->same_run,
		.good_run = c->good_run,
		.last = c->last_value,
		.st = c->status,
	};
}

static inline void col_store(const struct col_state *cs, struct pl_channel *c)
{
	c->zero_kn = cs->zero;
	c->var_kn2 = cs->var;
	c->n_idle = cs->n_idle;
	c->same_run = cs->same_run;
	c->good_run = cs->good_run;
	c->last_value = cs->last;
	c->status = cs->st;
	c->bad_samples += cs->n_bad;
}

/* One sample v of one bearing: its raw and conditioned values into the ring, health, zero
 * tracking when idle. Returns 0 for an unusable (NaN) sample, which adds nothing to the lane
 * sum; else 1 and the conditioned value in *fc. */
static inline __attribute__((always_inline)) int col_sample(struct col_state *cs, const struct col_const *k,
							    double range, double v, int idle, float *rawp,
							    float *condp, uint8_t *fl, float *fc)
{
	float fv = (float)v;
	*rawp = fv;
	/* one comparison for the common case; NaN and saturation are told apart after it */
	int fault = 0;
	if (!(fabs(v) < range)) {
		if (!isfinite(v)) {
			cs->st = k->data_ok ? WIM_CH_NAN : WIM_CH_MISSING;
			cs->n_bad++;
			cs->good_run = 0;
			*condp = 0;
			*fl |= k->fault_nan;
			return 0;
		}
		cs->st = WIM_CH_SATURATED;
		cs->n_bad++;
		*fl |= PL_S_SATURATED;
		fault = 1;
	}
	/* real channels are never constant for seconds: noise alone moves them */
	if (fv == cs->last) {
		if (++cs->same_run > k->stuck_n) {
			cs->st = fv == 0 ? WIM_CH_DEAD : WIM_CH_STUCK;
			cs->n_bad++;
			fault = 1;
		}
	} else {
		cs->same_run = 0;
		cs->last = fv;
	}
	/* a fault ends after PL_FAULT_HOLD_S of clean data (a glitch must not flag the lane's
	 * records for ever); the events it touched keep their flag. A fault has just made the
	 * status bad, so a good status means no fault. */
	if (cs->st != WIM_CH_OK && cs->st != WIM_CH_NOISY) {
		if (fault)
			cs->good_run = 0;
		else if (++cs->good_run >= k->hold_n)
			cs->st = WIM_CH_OK;
		if (cs->st != WIM_CH_OK)
			*fl |= PL_S_NOT_OK |
			       (cs->st == WIM_CH_STUCK || cs->st == WIM_CH_DEAD ? PL_S_FAULTY : 0);
	}
	if (idle && !fault) {
		double alpha = k->zero_alpha;
		double dev = v - cs->zero;
		if (cs->n_idle < k->zero_n) {
			alpha = 1.0 / (double)(cs->n_idle + 1);
		} else if (dev * dev > PL_ZERO_CLIP2 * (cs->var + PL_ZERO_SD_MIN2)) {
			/* a spike moves the zero and the noise by a bounded step only: one wild
			 * sample must not blind the detection for minutes */
			dev = copysign(sqrt(PL_ZERO_CLIP2 * (cs->var + PL_ZERO_SD_MIN2)), dev);
		}
		cs->zero += alpha * dev;
		cs->var += alpha * (dev * dev - cs->var);
		cs->n_idle++;
	}
	*fc = (float)(v - cs->zero);
	*condp = *fc;
	return 1;
}

/* The bearings over a chunk: raw and conditioned values into the ring, health, zero tracking
 * on the samples that idle[] marks, the lane sum per sample. A bar's two load cells (slots 2b
 * and 2b + 1; every bar has both, pipeline set-up) go through one loop: each one's zero tracking
 * is a chain of dependent operations per sample, and two independent chains side by side take
 * little more time than one. The lane sum adds the channels in their order, as one at a time
 * would. */
static void lane_bearing_columns(struct pl_lane *l, const struct pl_src *src, size_t i0, int n,
				 const uint8_t *idle, double *sum, uint8_t *fl)
{
	const size_t ns = (size_t)l->n_slots, ring_n = l->ring_n;
	const struct col_const k = {
		.zero_alpha = l->zero_alpha,
		.zero_n = l->zero_n,
		.stuck_n = l->stuck_n,
		.hold_n = l->fault_hold_n,
		.data_ok = src->data_ok,
		.fault_nan = (uint8_t)((src->data_ok ? PL_S_SENSOR : 0) | PL_S_FAULTY | PL_S_NOT_OK),
	};
	float *const raw0 = l->raw, *const cond0 = l->cond;
	for (int i = 0; i < n; i++)
		sum[i] = 0;
	for (int s = 0; s + 1 < l->n_bearings; s += 2) {
		struct pl_channel *c0 = l->chp[s], *c1 = l->chp[s + 1];
		const double range0 = c0->range_kn, range1 = c1->range_kn;
		double val0[PL_CHUNK], val1[PL_CHUNK];
		struct col_state cs0, cs1;
		src_column(src, s, i0, n, val0);
		src_column(src, s + 1, i0, n, val1);
		col_load(&cs0, c0);
		col_load(&cs1, c1);
		size_t pos = l->ring_pos;
		for (int i = 0; i < n;) {
			/* the samples up to the ring's end are contiguous, a slot row apart */
			int run = ring_n - pos < (size_t)(n - i) ? (int)(ring_n - pos) : n - i;
			float *rawp = raw0 + pos * ns + (size_t)s, *condp = cond0 + pos * ns + (size_t)s;
			pos = pos + (size_t)run == ring_n ? 0 : pos + (size_t)run;
			for (int end = i + run; i < end; i++, rawp += ns, condp += ns) {
				float fc0, fc1;
				int ok0 = col_sample(&cs0, &k, range0, val0[i], idle[i], rawp, condp, &fl[i],
						     &fc0);
				int ok1 = col_sample(&cs1, &k, range1, val1[i], idle[i], rawp + 1, condp + 1,
						     &fl[i], &fc1);
				double acc = sum[i];
				if (ok0)
					acc += fc0;
				if (ok1)
					acc += fc1;
				sum[i] = acc;
			}
		}
		col_store(&cs0, c0);
		col_store(&cs1, c1);
	}
}

/* After an event cut at its longest that left the lane loaded: each load cell's zero moves by
 * its mean over the last PL_REZERO_S, so that the lane can be idle again (a load cell whose
 * zero stepped would otherwise keep the lane in one cut event after the other, for ever). A
 * vehicle standing on the joint is taken into the zero and leaves it again by the idle
 * tracking once it has gone. Counted in the lane's health (zero_resets). */
static void lane_rezero(struct pl_lane *l)
{
	size_t n = (size_t)(PL_REZERO_S * l->rate_hz);
	if (n < 1)
		n = 1;
	if (n > l->ring_n / 2)
		n = l->ring_n / 2;
	for (int s = 0; s < l->n_bearings; s++) {
		double sum = 0;
		size_t pos = (l->ring_pos + l->ring_n - n) % l->ring_n;
		for (size_t i = 0; i < n; i++) {
			sum += l->cond[pos * (size_t)l->n_slots + (size_t)s];
			if (++pos == l->ring_n)
				pos = 0;
		}
		l->chp[s]->zero_kn += sum / (double)n;
	}
	l->rezero = 0;
	l->h.zero_resets++;
}

/* Which samples of a chunk, from i on, track the zero if the lane's event state stays. */
static void idle_mask(const struct pl_lane *l, int i, int n, uint8_t *idle)
{
	const int in_event = l->in_event;
	const int64_t quiet_until = l->ev_quiet_until_k;
	for (int64_t k = l->k; i < n; i++, k++)
		idle[i] = !in_event && k >= quiet_until;
}

/* n <= PL_CHUNK samples of a lane, src's samples i0... The channels are processed a column at a
 * time, on the assumption that the lane's event state holds over the chunk; the detection then
 * runs sample by sample, and where an event opens or closes the columns are made again from the
 * chunk's start with the new state (the samples before it come out the same). The result is
 * that of processing each sample in turn. */
static void lane_chunk(struct wim_pipeline *p, struct pl_lane *l, const struct pl_src *src, size_t i0, int n)
{
	const struct wim_processing_cfg *pc = &p->cfg->processing;
	double sum[PL_CHUNK];
	uint8_t fl[PL_CHUNK], idle[PL_CHUNK] = { 0 };
	struct pl_channel saved[2 * WIM_MAX_BARS];
	const int nb = l->n_bearings;
	if (l->rezero)
		lane_rezero(l);
	for (int s = 0; s < nb; s++)
		saved[s] = *l->chp[s];
	const size_t pos0 = l->ring_pos;
	memset(fl, 0, (size_t)n);
	lane_gap_column(p, l, src, i0, n, fl);
	int gap_ok_end = l->gap_ok;
	idle_mask(l, 0, n, idle);
	lane_bearing_columns(l, src, i0, n, idle, sum, fl);
	const uint8_t gap_bad = src->data_ok ? 0 : PL_BAD_DATA_GAP;
	for (int i = 0; i < n; i++) {
		if (!l->in_event) {
			/* An idle run, with the lane's state in locals (no strict aliasing: each store
			 * to the ring would reload it): each sample's bad-data mark, and whether an
			 * event opens; the event's flags are set when it opens, so the per-sample
			 * ones are not needed here. The sample that opens one goes on below. */
			int64_t k = l->k, warm = l->warmup_k;
			size_t rp = l->ring_pos, rn = l->ring_n;
			uint8_t *const badp = l->bad;
			const double thr = l->thr_on_kn;
			const int can_open = !l->rezero;
			int opens = 0;
			for (; i < n; i++) {
				badp[rp] = (uint8_t)((fl[i] & PL_S_SENSOR ? PL_BAD_SENSOR : 0) | gap_bad);
				if (can_open && k >= warm && sum[i] > thr) {
					opens = 1;
					break;
				}
				k++;
				if (++rp == rn)
					rp = 0;
			}
			l->k = k;
			l->ring_pos = rp;
			if (!opens)
				break;
		} else {
			/* An event's run, likewise in locals: the marks, the event's flags and its
			 * last loud sample, up to the sample that closes the event (or cuts it),
			 * which goes on below. */
			int64_t k = l->k, last = l->ev_last_above_k;
			const int64_t start = l->ev_start_k, quiet = l->quiet_k, max_k = l->max_event_k;
			size_t rp = l->ring_pos, rn = l->ring_n;
			uint8_t *const badp = l->bad;
			const double thr = l->thr_off_kn;
			uint32_t evf = l->ev_flags;
			for (; i < n; i++) {
				int64_t last_i = fabs(sum[i]) > thr ? k : last;
				if (k + 1 - last_i > quiet || k + 1 - start > max_k)
					break;
				last = last_i;
				uint8_t f = fl[i];
				uint8_t bad = (uint8_t)((f & PL_S_SENSOR ? PL_BAD_SENSOR : 0) | gap_bad);
				badp[rp] = bad;
				if (f & PL_S_SATURATED)
					evf |= WIM_FLAG_SATURATED;
				if (f & (PL_S_SENSOR | PL_S_FAULTY))
					evf |= WIM_FLAG_SENSOR_FAULT;
				if (bad & PL_BAD_DATA_GAP)
					evf |= WIM_FLAG_DATA_GAP;
				k++;
				if (++rp == rn)
					rp = 0;
			}
			l->k = k;
			l->ring_pos = rp;
			l->ev_last_above_k = last;
			l->ev_flags = evf;
			if (i == n)
				break;
		}
		int was_in_event = l->in_event;
		int bad = (fl[i] & PL_S_SENSOR ? PL_BAD_SENSOR : 0) | gap_bad;
		l->gap_ok = !(fl[i] & PL_S_GAP_BAD);
		l->bad[l->ring_pos] = (uint8_t)bad;
		if (fl[i] & PL_S_SATURATED)
			l->ev_flags |= WIM_FLAG_SATURATED;
		if (bad & PL_BAD_SENSOR)
			l->ev_flags |= WIM_FLAG_SENSOR_FAULT;
		if (bad & PL_BAD_DATA_GAP)
			l->ev_flags |= WIM_FLAG_DATA_GAP;
		/* detection with hysteresis on the lane sum (thresholds follow the noise, per frame) */
		if (!l->in_event) {
			if (l->k >= l->warmup_k && !l->rezero && sum[i] > l->thr_on_kn) {
				l->in_event = 1;
				l->h.in_event = 1;
				l->ev_start_k = l->k - (int64_t)(pc->pre_s * l->rate_hz);
				if (l->ev_start_k < l->k_base)
					l->ev_start_k = l->k_base;
				l->ev_last_above_k = l->k;
				/* faults already present on the lane */
				l->ev_flags = 0;
				if (fl[i] & PL_S_NOT_OK)
					l->ev_flags |= WIM_FLAG_SENSOR_FAULT;
				if (!l->gap_ok)
					l->ev_flags |= WIM_FLAG_GAP_FALLBACK;
			}
		} else {
			if (fabs(sum[i]) > l->thr_off_kn)
				l->ev_last_above_k = l->k;
			if (fl[i] & PL_S_FAULTY)
				l->ev_flags |= WIM_FLAG_SENSOR_FAULT;
		}
		l->k++;
		if (++l->ring_pos == l->ring_n)
			l->ring_pos = 0;
		if (l->in_event) {
			if (l->k - l->ev_last_above_k > l->quiet_k) {
				close_event(p, l, 0);
			} else if (l->k - l->ev_start_k > l->max_event_k) {
				close_event(p, l, 1);
				/* still loaded after the longest event: the load cells' zero has moved
				 * (or a vehicle stands on the joint); the zero is taken again at the
				 * next chunk, and no event opens until then */
				l->rezero = 1;
			}
		}
		if (l->in_event != was_in_event && i + 1 < n) {
			/* the zero tracking changes from the next sample on: the columns again */
			idle_mask(l, i + 1, n, idle);
			size_t pos = l->ring_pos;
			l->ring_pos = pos0;
			for (int s = 0; s < nb; s++)
				*l->chp[s] = saved[s];
			for (int j = 0; j < n; j++)
				fl[j] &= PL_S_GAP_BAD;
			lane_bearing_columns(l, src, i0, n, idle, sum, fl);
			l->ring_pos = pos;
		}
	}
	l->gap_ok = gap_ok_end;
}

/* n samples of a lane from src, in chunks. */
static void lane_samples(struct wim_pipeline *p, struct pl_lane *l, const struct pl_src *src, size_t n)
{
	size_t chunk = (size_t)(0.5 * PL_RING_S * l->rate_hz);
	if (chunk > PL_CHUNK)
		chunk = PL_CHUNK;
	if (chunk < 1)
		chunk = 1;
	for (size_t i0 = 0; i0 < n; i0 += chunk)
		lane_chunk(p, l, src, i0, (int)(n - i0 < chunk ? n - i0 : chunk));
}

/* Once per frame: detection thresholds from the idle noise, zero-tracking constants. */
static void lane_frame_params(struct wim_pipeline *p, struct pl_lane *l)
{
	const struct wim_processing_cfg *pc = &p->cfg->processing;
	double noise = 0;
	for (int s = 0; s < l->n_bearings; s++)
		noise += l->chp[s]->var_kn2;
	l->noise_sum_kn = sqrt(noise);
	l->thr_on_kn = fmax(pc->detect_on_kn, pc->detect_sigma * l->noise_sum_kn);
	l->thr_off_kn = fmax(pc->detect_off_kn, 0.5 * pc->detect_sigma * l->noise_sum_kn);
	l->zero_alpha = l->dt / pc->zero_tau_s;
	l->zero_n = (uint64_t)(pc->zero_tau_s / l->dt);
	l->quiet_k = (int64_t)(fmax(pc->ringing_s, pc->post_s) * l->rate_hz);
	l->max_event_k = (int64_t)(pc->max_event_s * l->rate_hz);
	l->stuck_n = (uint64_t)(pc->stuck_s * l->rate_hz);
	l->fault_hold_n = (uint64_t)(PL_FAULT_HOLD_S * l->rate_hz);
	for (int s = 0; s < l->n_bearings; s++) {
		struct pl_channel *c = l->chp[s];
		if ((c->status == WIM_CH_NOISY || c->status == WIM_CH_OK) && c->n_idle > 1000)
			c->status =
				c->var_kn2 > pc->noise_max_kn * pc->noise_max_kn ? WIM_CH_NOISY : WIM_CH_OK;
	}
}

/* Data lost: the timeline goes on with missing samples if the hole is short, else restarts. */
static void lane_hole(struct wim_pipeline *p, struct pl_lane *l, int64_t n_missing)
{
	lane_frame_params(p, l);
	if (n_missing <= (int64_t)(l->ring_n / 4)) {
		struct pl_src src = { .data_ok = 0 };
		for (int s = 0; s < PL_MAX_SLOTS; s++)
			src.col[s] = -1;
		lane_samples(p, l, &src, (size_t)n_missing);
		return;
	}
	if (l->in_event) {
		l->ev_flags |= WIM_FLAG_DATA_GAP;
		close_event(p, l, 1);
	}
	l->timeline_ok = 0;
}

static int64_t watermark(const struct wim_pipeline *p)
{
	int64_t newest = INT64_MIN, w = INT64_MAX;
	for (int i = 0; i < p->n_lanes; i++)
		if (p->lanes[i].timeline_ok && p->lanes[i].last_t_ns > newest)
			newest = p->lanes[i].last_t_ns;
	for (int i = 0; i < p->n_lanes; i++) {
		const struct pl_lane *l = &p->lanes[i];
		if (!l->timeline_ok ||
		    l->last_t_ns < newest - (int64_t)5e9) /* a silent lane does not hold others */
			continue;
		int64_t t = l->in_event ? pl_lane_t_ns(l, l->ev_start_k) : pl_lane_t_ns(l, l->k);
		if (t < w)
			w = t;
	}
	return w == INT64_MAX ? INT64_MIN : w;
}

int wim_pipeline_push(struct wim_pipeline *p, const struct wim_frame_view *f)
{
	const struct wim_frame_header *h = &f->h;
	if (h->type == WIM_FRAME_META) {
		p->metadata_frames++;
		return 0;
	}
	struct pl_stream *st = find_stream(p, h->stream_id);
	if (!st) {
		p->unknown_stream_frames++;
		return 0;
	}
	struct pl_lane *l = &p->lanes[st->lane_index];
	/* a timestamp more than 146 years from the epoch is no clock: counted with the frames of
	 * the wrong layout, and the time arithmetic below cannot overflow */
	if (h->channel_count < st->n_map || h->t0_ns > PL_T_MAX_NS || h->t0_ns < -PL_T_MAX_NS) {
		st->h.wrong_layout++;
		return 0;
	}
	if (st->rate_hz && h->sample_rate_hz != st->rate_hz) {
		/* a DAQ set to another rate: after PL_RATE_FRAMES frames in a row at the new one the
		 * lane starts again at it (one odd frame is refused, not followed) */
		st->new_rate_run = h->sample_rate_hz == st->new_rate_hz ? st->new_rate_run + 1 : 1;
		st->new_rate_hz = h->sample_rate_hz;
		if (st->new_rate_run < PL_RATE_FRAMES) {
			st->h.wrong_layout++;
			return 0;
		}
		lane_restart(p, l);
		st->started = 0;
		st->rate_hz = 0;
	}
	st->new_rate_run = 0;
	int64_t period_ns = (int64_t)(1e9 / h->sample_rate_hz);
	if (st->started) {
		int32_t d = (int32_t)(h->seq - st->next_seq);
		if (d < 0) {
			/* far behind and on time, or behind for long: the DAQ restarted and counts
			 * from its start again; that is a new start of the stream, not old frames */
			bool restart = d < -PL_REORDER_FRAMES && (h->t0_ns >= st->next_t_ns - WIM_NS_PER_S ||
								  ++st->behind_run > PL_REORDER_FRAMES);
			if (!restart) {
				if (d == -1)
					st->h.duplicates++;
				else
					st->h.reordered++;
				return 0;
			}
			st->h.seq_gaps++;
			d = 0;
		}
		st->behind_run = 0;
		if (d > 0) {
			st->h.seq_gaps++;
			st->h.frames_lost += (uint64_t)d;
		}
		/* where this frame should start; a sequence jump of billions of frames is a jump of
		 * the clock as well (the product can leave int64) */
		int64_t span, expect, jump;
		if (__builtin_mul_overflow((int64_t)d * h->samples_per_channel, period_ns, &span) ||
		    __builtin_add_overflow(st->next_t_ns, span, &expect) ||
		    __builtin_sub_overflow(h->t0_ns, expect, &jump))
			jump = INT64_MAX;
		bool clock_jump = jump > period_ns / 2 + 1 || jump < -(period_ns / 2 + 1);
		if (clock_jump) {
			st->h.clock_jumps++;
			if (l->in_event)
				l->ev_flags |= WIM_FLAG_CLOCK;
		}
		if (d > 0)
			lane_hole(p, l, (int64_t)d * h->samples_per_channel);
		if (!clock_jump && l->timeline_ok) {
			/* the frames' times lead: a DAQ whose sample clock runs some ppm off its
			 * synchronised time would otherwise carry the records' times away from it,
			 * by seconds a day at 20-50 ppm, and the lanes apart */
			l->t_base_ns = h->t0_ns -
				       (int64_t)((double)(l->k - l->k_base) * 1e9 / h->sample_rate_hz + 0.5);
		}
		if (clock_jump || !l->timeline_ok) {
			/* re-anchor the timeline at this frame */
			if (l->in_event && jump < 0) {
				l->ev_flags |= WIM_FLAG_CLOCK;
				close_event(p, l, 1);
			}
			l->t_base_ns = h->t0_ns;
			l->k_base = l->k;
			if (!l->timeline_ok) {
				l->timeline_ok = 1;
				l->warmup_k = l->k + (int64_t)(0.5 * h->sample_rate_hz);
			}
		}
	} else {
		st->rate_hz = h->sample_rate_hz;
		int e = lane_start(p, l, h->sample_rate_hz, h->t0_ns);
		if (e)
			return e;
		st->started = 1;
	}
	st->next_seq = h->seq + 1;
	st->next_t_ns = h->t0_ns + (int64_t)h->samples_per_channel * period_ns;
	st->h.frames++;
	st->h.samples += h->samples_per_channel;
	st->h.last_t_ns = h->t0_ns;
	if (h->flags & WIM_FRAME_FLAG_DAQ_OVERRUN) {
		st->h.overruns++;
		l->ev_flags |= WIM_FLAG_DATA_GAP;
	}
	if (h->flags & WIM_FRAME_FLAG_CLOCK_UNSYNC) {
		st->h.unsynced_frames++;
		if (l->in_event)
			l->ev_flags |= WIM_FLAG_CLOCK;
	}
	for (int c = 0; c < st->n_map; c++)
		if (st->map[c] >= 0)
			p->ch[st->map[c]].seen = 1;
	lane_frame_params(p, l);
	/* the frame's channels that feed the lane: each slot's column and scaling */
	struct pl_src src = { .payload = f->payload,
			      .stride = 4u * h->channel_count,
			      .f32 = h->encoding == WIM_ENC_F32_KN,
			      .data_ok = 1 };
	for (int s = 0; s < PL_MAX_SLOTS; s++)
		src.col[s] = -1;
	for (int c = 0; c < st->n_map; c++) {
		int pc = st->map[c];
		if (pc < 0)
			continue;
		src.col[p->ch[pc].slot] = c;
		src.scale[p->ch[pc].slot] = p->ch[pc].scale;
		src.offset[p->ch[pc].slot] = p->ch[pc].offset;
	}
	lane_samples(p, l, &src, h->samples_per_channel);
	l->last_t_ns = pl_lane_t_ns(l, l->k);
	/* the gap per opening, from the filtered total */
	const struct wim_joint_geometry *g = &l->cfg->geom;
	l->gap_m = l->gap_ok ? 1e-3 * l->gap_filt_mm / (g->n_lamellae + 1) : g->gap_nominal_m;
	l->h.gap_mm = l->gap_filt_mm;
	l->h.gap_ok = l->gap_ok;
	pl_assembly_advance(p, watermark(p), 0);
	return 0;
}

int wim_pipeline_flush(struct wim_pipeline *p)
{
	for (int i = 0; i < p->n_lanes; i++) {
		struct pl_lane *l = &p->lanes[i];
		if (l->in_event) {
			int64_t quiet = (int64_t)(p->cfg->processing.ringing_s * l->rate_hz);
			close_event(p, l, l->k - l->ev_last_above_k < quiet / 2);
		}
	}
	pl_assembly_advance(p, INT64_MAX, 1);
	return 0;
}

void wim_pipeline_get_health(const struct wim_pipeline *p, struct wim_pipeline_health *h)
{
	memset(h, 0, sizeof(*h));
	h->n_streams = p->n_streams;
	for (int i = 0; i < p->n_streams; i++)
		h->streams[i] = p->streams[i].h;
	h->n_channels = p->n_channels;
	for (int c = 0; c < p->n_channels; c++) {
		const struct pl_channel *ch = &p->ch[c];
		struct wim_channel_health *ch_h = &h->channels[c];
		snprintf(ch_h->name, sizeof(ch_h->name), "%s", p->cfg->channels[c].name);
		ch_h->lane = p->cfg->channels[c].lane;
		ch_h->status = ch->seen ? ch->status : WIM_CH_MISSING;
		ch_h->zero_kn = ch->zero_kn;
		ch_h->noise_kn = sqrt(ch->var_kn2);
		ch_h->bad_samples = ch->bad_samples;
	}
	/* a stream that stopped while the others go on: its channels are missing, however they
	 * were when its last frame came */
	int64_t newest = INT64_MIN;
	for (int i = 0; i < p->n_streams; i++)
		if (p->streams[i].started && p->streams[i].h.last_t_ns > newest)
			newest = p->streams[i].h.last_t_ns;
	for (int i = 0; i < p->n_streams; i++) {
		const struct pl_stream *st = &p->streams[i];
		if (!st->started || st->h.last_t_ns >= newest - PL_SILENT_NS)
			continue;
		for (int c = 0; c < st->n_map; c++)
			if (st->map[c] >= 0)
				h->channels[st->map[c]].status = WIM_CH_MISSING;
	}
	h->n_lanes = p->n_lanes;
	for (int l = 0; l < p->n_lanes; l++)
		h->lanes[l] = p->lanes[l].h;
	h->unknown_stream_frames = p->unknown_stream_frames;
	h->metadata_frames = p->metadata_frames;
	h->vehicles = p->vehicles;
	h->axles = p->axles;
}
