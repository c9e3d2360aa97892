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
	}
	for (int i = 0; i < p->n_snips; i++)
		free(p->snips[i].buf);
	free(p->snips);
	free(p->work);
	free(p);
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
		for (int s = 0; s < PL_MAX_SLOTS; s++)
			l->ch[s] = -1;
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
		if (l->ch[ch->slot] >= 0) {
			wim_diag_set(diag, e, cfg->path, 0, 0,
				     "channel %s: lane %d bar %d %s is configured twice", cc->name, cc->lane,
				     cc->bar, wim_channel_end_str(cc->end));
			goto fail;
		}
		l->ch[ch->slot] = c;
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
			if (l->ch[s] < 0) {
				wim_diag_set(diag, e, cfg->path, 0, 0, "lane %d: no channel for bar %d %s",
					     l->lane, s / 2 + 1, s % 2 ? "rear" : "front");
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
		l->ring_n = (size_t)((pc->max_event_s + PL_RING_S) * rate_hz);
		l->cond = calloc(l->ring_n * (size_t)l->n_slots, sizeof(float));
		l->raw = calloc(l->ring_n * (size_t)l->n_slots, sizeof(float));
		l->bad = calloc(l->ring_n, 1);
		if (!l->cond || !l->raw || !l->bad)
			return -ENOMEM;
		size_t need = l->ring_n * (size_t)(l->n_slots + 8);
		if (need > p->work_n) {
			double *w = realloc(p->work, need * sizeof(double));
			if (!w)
				return -ENOMEM;
			p->work = w;
			p->work_n = need;
		}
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

static void channel_fault(struct pl_channel *c, enum wim_channel_status s)
{
	c->status = s;
	c->bad_samples++;
}

/* One sample of a lane: values[slot] in engineering units (NaN when missing). */
static void lane_sample(struct wim_pipeline *p, struct pl_lane *l, const double *values, int data_ok)
{
	const struct wim_processing_cfg *pc = &p->cfg->processing;
	size_t pos = l->ring_pos;
	float *cond = l->cond + pos * (size_t)l->n_slots, *raw = l->raw + pos * (size_t)l->n_slots;
	double sum = 0;
	int bad = data_ok ? 0 : PL_BAD_DATA_GAP;
	int idle = !l->in_event && l->k >= l->ev_quiet_until_k;
	for (int s = 0; s < l->n_bearings; s++) {
		struct pl_channel *c = &p->ch[l->ch[s]];
		double v = values[s];
		float fv = (float)v;
		raw[s] = fv;
		/* one comparison for the common case; NaN and saturation are told apart after it */
		int fault = 0;
		if (!(fabs(v) < c->range_kn)) {
			if (!isfinite(v)) {
				channel_fault(c, data_ok ? WIM_CH_NAN : WIM_CH_MISSING);
				c->good_run = 0;
				cond[s] = 0;
				bad |= data_ok ? PL_BAD_SENSOR : 0;
				continue;
			}
			channel_fault(c, WIM_CH_SATURATED);
			l->ev_flags |= WIM_FLAG_SATURATED;
			fault = 1;
		}
		/* real channels are never constant for seconds: noise alone moves them */
		if (fv == c->last_value) {
			if (++c->same_run > l->stuck_n) {
				channel_fault(c, fv == 0 ? WIM_CH_DEAD : WIM_CH_STUCK);
				fault = 1;
			}
		} else {
			c->same_run = 0;
			c->last_value = fv;
		}
		/* a fault ends after PL_FAULT_HOLD_S of clean data (a glitch must not flag the
		 * lane's records for ever); the events it touched keep their flag */
		if (fault)
			c->good_run = 0;
		else if (c->status != WIM_CH_OK && c->status != WIM_CH_NOISY &&
			 ++c->good_run >= l->fault_hold_n)
			c->status = WIM_CH_OK;
		if (idle) {
			double alpha = l->zero_alpha;
			if (c->n_idle < l->zero_n)
				alpha = 1.0 / (double)(c->n_idle + 1);
			double dev = v - c->zero_kn;
			c->zero_kn += alpha * dev;
			c->var_kn2 += alpha * (dev * dev - c->var_kn2);
			c->n_idle++;
		}
		cond[s] = (float)(v - c->zero_kn);
		sum += cond[s];
	}
	/* gap sensor: total opening in mm, slowly filtered */
	int gs = l->n_bearings;
	if (l->ch[gs] >= 0) {
		struct pl_channel *c = &p->ch[l->ch[gs]];
		double v = values[gs];
		raw[gs] = (float)v;
		cond[gs] = (float)v;
		if (isfinite(v) && v >= pc->gap_min_mm && v <= pc->gap_max_mm) {
			double alpha = l->dt / 1.0;
			if (!l->gap_ok) {
				l->gap_filt_mm = v;
				l->gap_ok = 1;
			}
			l->gap_filt_mm += alpha * (v - l->gap_filt_mm);
			c->status = WIM_CH_OK;
		} else {
			channel_fault(c, isfinite(v) ? WIM_CH_STUCK : WIM_CH_NAN);
			l->gap_ok = 0;
		}
	} else {
		raw[gs] = cond[gs] = NAN;
		l->gap_ok = 0;
	}
	l->bad[pos] = (uint8_t)bad;
	if (bad & PL_BAD_SENSOR)
		l->ev_flags |= WIM_FLAG_SENSOR_FAULT;
	if (bad & PL_BAD_DATA_GAP)
		l->ev_flags |= WIM_FLAG_DATA_GAP;

	/* detection with hysteresis on the lane sum (thresholds follow the noise, per frame) */
	double on = l->thr_on_kn, off = l->thr_off_kn;
	if (!l->in_event) {
		if (l->k >= l->warmup_k && sum > on) {
			l->in_event = 1;
			l->h.in_event = 1;
			l->ev_start_k = l->k - (int64_t)(pc->pre_s * l->rate_hz);
			if (l->ev_start_k < l->k_base)
				l->ev_start_k = l->k_base;
			l->ev_last_above_k = l->k;
			/* faults already present on the lane */
			l->ev_flags = 0;
			for (int s = 0; s < l->n_bearings; s++)
				if (p->ch[l->ch[s]].status != WIM_CH_OK &&
				    p->ch[l->ch[s]].status != WIM_CH_NOISY)
					l->ev_flags |= WIM_FLAG_SENSOR_FAULT;
			if (!l->gap_ok)
				l->ev_flags |= WIM_FLAG_GAP_FALLBACK;
		}
	} else {
		if (fabs(sum) > off)
			l->ev_last_above_k = l->k;
		for (int s = 0; s < l->n_bearings; s++) {
			enum wim_channel_status st = p->ch[l->ch[s]].status;
			if (st == WIM_CH_STUCK || st == WIM_CH_DEAD || st == WIM_CH_NAN ||
			    st == WIM_CH_MISSING)
				l->ev_flags |= WIM_FLAG_SENSOR_FAULT;
		}
	}
	l->k++;
	if (++l->ring_pos == l->ring_n)
		l->ring_pos = 0;
	if (l->in_event) {
		if (l->k - l->ev_last_above_k > l->quiet_k)
			close_event(p, l, 0);
		else if (l->k - l->ev_start_k > l->max_event_k)
			close_event(p, l, 1);
	}
}

/* Once per frame: detection thresholds from the idle noise, zero-tracking constants. */
static void lane_frame_params(struct wim_pipeline *p, struct pl_lane *l)
{
	const struct wim_processing_cfg *pc = &p->cfg->processing;
	double noise = 0;
	for (int s = 0; s < l->n_bearings; s++)
		noise += p->ch[l->ch[s]].var_kn2;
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
		struct pl_channel *c = &p->ch[l->ch[s]];
		if ((c->status == WIM_CH_NOISY || c->status == WIM_CH_OK) && c->n_idle > 1000)
			c->status =
				c->var_kn2 > pc->noise_max_kn * pc->noise_max_kn ? WIM_CH_NOISY : WIM_CH_OK;
	}
}

/* Data lost: the timeline goes on with missing samples if the hole is short, else restarts. */
static void lane_hole(struct wim_pipeline *p, struct pl_lane *l, int64_t n_missing)
{
	double values[PL_MAX_SLOTS];
	for (int s = 0; s < PL_MAX_SLOTS; s++)
		values[s] = NAN;
	lane_frame_params(p, l);
	if (n_missing <= (int64_t)(l->ring_n / 4)) {
		for (int64_t i = 0; i < n_missing; i++)
			lane_sample(p, l, values, 0);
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
	if (h->channel_count < st->n_map || (st->rate_hz && h->sample_rate_hz != st->rate_hz)) {
		st->h.wrong_layout++;
		return 0;
	}
	int64_t period_ns = (int64_t)(1e9 / h->sample_rate_hz);
	if (st->started) {
		int32_t d = (int32_t)(h->seq - st->next_seq);
		if (d < 0) {
			if (d == -1)
				st->h.duplicates++;
			else
				st->h.reordered++;
			return 0;
		}
		if (d > 0) {
			st->h.seq_gaps++;
			st->h.frames_lost += (uint64_t)d;
		}
		int64_t expect = st->next_t_ns + (int64_t)d * h->samples_per_channel * period_ns;
		int64_t jump = h->t0_ns - expect;
		if (llabs(jump) > period_ns / 2 + 1) {
			st->h.clock_jumps++;
			if (l->in_event)
				l->ev_flags |= WIM_FLAG_CLOCK;
		}
		if (d > 0)
			lane_hole(p, l, (int64_t)d * h->samples_per_channel);
		if (llabs(jump) > period_ns / 2 + 1 || !l->timeline_ok) {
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
	/* the frame's channels that feed the lane, with their slot and scaling */
	int n_used = 0, used_c[PL_MAX_SLOTS], used_slot[PL_MAX_SLOTS];
	double used_scale[PL_MAX_SLOTS], used_offset[PL_MAX_SLOTS];
	for (int c = 0; c < st->n_map && n_used < PL_MAX_SLOTS; c++) {
		int pc = st->map[c];
		if (pc < 0)
			continue;
		used_c[n_used] = c;
		used_slot[n_used] = p->ch[pc].slot;
		used_scale[n_used] = p->ch[pc].scale;
		used_offset[n_used] = p->ch[pc].offset;
		n_used++;
	}
	double values[PL_MAX_SLOTS];
	for (int s = 0; s < PL_MAX_SLOTS; s++)
		values[s] = NAN;
	const uint8_t *pl = f->payload;
	size_t stride = 4u * h->channel_count;
	for (unsigned k = 0; k < h->samples_per_channel; k++, pl += stride) {
		for (int u = 0; u < n_used; u++) {
			const uint8_t *q = pl + 4 * used_c[u];
			uint32_t bits = (uint32_t)q[0] | ((uint32_t)q[1] << 8) | ((uint32_t)q[2] << 16) |
					((uint32_t)q[3] << 24);
			double raw;
			if (h->encoding == WIM_ENC_F32_KN) {
				float fv;
				memcpy(&fv, &bits, sizeof(fv));
				raw = fv;
			} else {
				raw = (double)(int32_t)bits;
			}
			values[used_slot[u]] = raw * used_scale[u] + used_offset[u];
		}
		lane_sample(p, l, values, 1);
	}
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
	h->n_lanes = p->n_lanes;
	for (int l = 0; l < p->n_lanes; l++)
		h->lanes[l] = p->lanes[l].h;
	h->unknown_stream_frames = p->unknown_stream_frames;
	h->metadata_frames = p->metadata_frames;
	h->vehicles = p->vehicles;
	h->axles = p->axles;
}
