/* test_pipeline.c: the correction stage fed with the rig's frames in memory: vehicles found
 * and measured, and every kind of bad input (lost, duplicated, reordered frames, clock jumps,
 * NaN and dead channels, frames of unknown streams or the wrong layout, a lane missing a
 * channel) counted and flagged without a crash, and the same records whatever the
 * interleaving of the streams. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>
#include <math.h>

#include "wim/capture.h"
#include "wim/pipeline.h"
#include "wim/sim/rig.h"
#include "rig_channels.h"
#include "wim_build_config.h"

#define PL_REORDER_FRAMES_TEST 64 /* lib/pipeline_internal.h PL_REORDER_FRAMES */
#define PL_RATE_FRAMES_TEST 8 /* lib/pipeline_internal.h PL_RATE_FRAMES */

#define MODES                                                                                                \
	"    modes: [{f_hz: 109.0, zeta: 0.0165}, {f_hz: 120.3, zeta: 0.0207}, {f_hz: 130, zeta: 0.0205},"   \
	" {f_hz: 139, zeta: 0.0227}, {f_hz: 147, zeta: 0.029}, {f_hz: 159, zeta: 0.033}]\n"

static const char config_text[] = "station: {id: T}\n"
				  "lanes:\n"
				  "  - lane: 1\n"
				  "    joint: {segment_y0_m: 0.0}\n" MODES LANE_CHANNELS(
					  1) "  - lane: 2\n"
					     "    joint: {segment_y0_m: 3.75}\n" MODES LANE_CHANNELS(2);

/* the same with a heavy-vehicle term in both lanes */
#define HEAVY_CAL "    calibration: {heavy_offset: {factor: 0.9, kn_per_kmh: 0.05, kn_per_kmh2: 0.0001}}\n"
static const char config_heavy_text[] =
	"station: {id: T}\n"
	"lanes:\n"
	"  - lane: 1\n"
	"    joint: {segment_y0_m: 0.0}\n" MODES HEAVY_CAL LANE_CHANNELS(
		1) "  - lane: 2\n"
		   "    joint: {segment_y0_m: 3.75}\n" MODES HEAVY_CAL LANE_CHANNELS(2);

/* frames of a short rig run, encoded as on the wire */
struct frames {
	int n, cap;
	uint8_t **buf;
	size_t *len;
	struct wim_truth_vehicle truth[160];
	int n_truth;
};

static int on_frame(void *ctx, const struct wim_frame_header *h, const float *s)
{
	struct frames *f = ctx;
	if (f->n == f->cap) {
		f->cap = f->cap ? 2 * f->cap : 1024;
		f->buf = realloc(f->buf, sizeof(*f->buf) * (size_t)f->cap);
		f->len = realloc(f->len, sizeof(*f->len) * (size_t)f->cap);
	}
	static uint32_t seq[8];
	struct wim_frame_header hh = *h;
	hh.seq = seq[h->stream_id % 8]++;
	size_t cap = wim_frame_len(h->payload_len);
	f->buf[f->n] = malloc(cap);
	assert_int_equal(wim_frame_encode_values(&hh, s, NULL, f->buf[f->n], cap, &f->len[f->n]), 0);
	f->n++;
	return 0;
}

static int on_truth(void *ctx, const struct wim_truth_vehicle *t)
{
	struct frames *f = ctx;
	if (f->n_truth < 160)
		f->truth[f->n_truth++] = *t;
	return 0;
}

static struct frames frames;

/* the first duration_s of a scenario of config/scenarios, as frames and truth into fr, with
 * the scenario changed by tweak (may be NULL) */
static void rig_frames_tweaked(const char *scenario, double duration_s, void (*tweak)(struct wim_scenario *),
			       struct frames *fr)
{
	struct wim_scenario *s = calloc(1, sizeof(*s));
	char path[512];
	snprintf(path, sizeof(path), "%s/config/scenarios/%s", WIM_SOURCE_ROOT, scenario);
	struct wim_diag d = { 0 };
	assert_int_equal(wim_scenario_load(path, s, &d), 0);
	s->duration_s = duration_s;
	if (tweak)
		tweak(s);
	struct wim_plan p;
	assert_int_equal(wim_scenario_plan(s, &p), 0);
	struct wim_rig *rig;
	assert_int_equal(wim_rig_create(s, &p, &rig, &d), 0);
	struct wim_rig_sink sink = { .ctx = fr, .frame = on_frame, .truth = on_truth };
	assert_int_equal(wim_rig_run(rig, 0, &sink), 0);
	wim_rig_free(rig);
	wim_plan_free(&p);
	free(s);
}

static void rig_frames(const char *scenario, double duration_s, struct frames *fr)
{
	rig_frames_tweaked(scenario, duration_s, NULL, fr);
}

static void make_frames(void)
{
	rig_frames("traffic.yaml", 40, &frames);
}

#define RESULT_MAX 192

struct result {
	int n;
	struct wim_vehicle_record r[RESULT_MAX];
	int snippets;
};

static void on_vehicle(void *ctx, const struct wim_vehicle_record *r, const struct wim_snippet *sn, int n_sn)
{
	struct result *res = ctx;
	if (res->n < RESULT_MAX)
		res->r[res->n++] = *r;
	res->snippets += n_sn;
	for (int i = 0; i < n_sn; i++) {
		assert_true(sn[i].n_samples > 0);
		assert_int_equal(sn[i].n_channels, 7);
	}
}

static struct wim_config cfg;

static struct wim_pipeline *new_pipeline_with(struct result *res, const char *text)
{
	struct wim_diag d = { 0 };
	assert_int_equal(wim_config_load_string("t.yaml", text, strlen(text), &cfg, &d), 0);
	struct wim_pipeline *p;
	struct wim_pipeline_sink sink = { .ctx = res, .vehicle = on_vehicle };
	assert_int_equal(wim_pipeline_create(&cfg, &sink, &p, &d), 0);
	return p;
}

static struct wim_pipeline *new_pipeline(struct result *res)
{
	return new_pipeline_with(res, config_text);
}

static void push_raw(struct wim_pipeline *p, const uint8_t *buf, size_t len)
{
	struct wim_frame_view v;
	assert_int_equal(wim_frame_decode(buf, len, &v, NULL), WIM_DECODE_OK);
	assert_int_equal(wim_pipeline_push(p, &v), 0);
}

static const struct wim_vehicle_record *find(const struct result *res, int64_t t_ns, int lane_mask)
{
	for (int i = 0; i < res->n; i++)
		if (llabs(res->r[i].t_ns - t_ns) < 20000000 && (res->r[i].lanes_mask & lane_mask))
			return &res->r[i];
	return NULL;
}

/* Every passage found with its axles; loads against the joint-weighted tyre force and speed
 * within what an uncalibrated run can promise. */
static void vehicles_measured(void **state)
{
	struct result *res = calloc(1, sizeof(*res));
	struct wim_pipeline *p = new_pipeline(res);
	for (int i = 0; i < frames.n; i++)
		push_raw(p, frames.buf[i], frames.len[i]);
	wim_pipeline_flush(p);
	assert_true(frames.n_truth >= 6);
	int found = 0;
	double sum_ev = 0;
	for (int t = 0; t < frames.n_truth; t++) {
		const struct wim_truth_vehicle *tv = &frames.truth[t];
		const struct wim_vehicle_record *r = find(res, tv->t_ns, tv->lanes_mask);
		if (!r)
			continue;
		found++;
		if (r->n_axles != tv->n_axles) {
			char *j = wim_record_to_json(r);
			fprintf(stderr, "truth %u %s v %.1f y %.2f axles %d: %s\n", tv->id, tv->vehicle,
				tv->speed_kmh, tv->y_center_m, tv->n_axles, j);
			free(j);
		}
		assert_int_equal(r->n_axles, tv->n_axles);
		double ev = (r->speed_kmh - tv->speed_kmh) / tv->speed_kmh;
		printf("# %s %.1f km/h: speed %+.2f %%\n", tv->vehicle, tv->speed_kmh, 100 * ev);
		sum_ev += fabs(ev);
		assert_true(fabs(ev) < 0.08);
		assert_true(fabs(r->lateral_offset_m - tv->lateral_offset_m) < 0.1 || tv->straddling);
		for (int a = 0; a < tv->n_axles; a++)
			if (tv->axles[a].mean_kn > 20)
				assert_true(fabs(r->axles[a].load_kn - tv->axles[a].mean_kn) <
					    0.08 * tv->axles[a].mean_kn);
		assert_true(r->valid);
		assert_string_equal(r->station_id, "T");
	}
	assert_int_equal(found, frames.n_truth);
	assert_int_equal(res->n, frames.n_truth);
	assert_true(sum_ev / found < 0.025);
	assert_int_equal(res->snippets >= res->n, 1);
	struct wim_pipeline_health h;
	wim_pipeline_get_health(p, &h);
	assert_int_equal(h.streams[0].seq_gaps, 0);
	assert_int_equal(h.lanes[0].gap_ok, 1);
	wim_pipeline_free(p);
	free(res);
}

/* lane 1's frames all before lane 2's, or interleaved: the same records */
static void interleaving_does_not_matter(void **state)
{
	struct result *a = calloc(1, sizeof(*a)), *b = calloc(1, sizeof(*b));
	struct wim_pipeline *pa = new_pipeline(a), *pb = new_pipeline(b);
	for (int i = 0; i < frames.n; i++)
		push_raw(pa, frames.buf[i], frames.len[i]);
	for (int pass = 1; pass <= 2; pass++)
		for (int i = 0; i < frames.n; i++) {
			struct wim_frame_view v;
			wim_frame_decode(frames.buf[i], frames.len[i], &v, NULL);
			if ((int)v.h.stream_id == pass)
				push_raw(pb, frames.buf[i], frames.len[i]);
		}
	wim_pipeline_flush(pa);
	wim_pipeline_flush(pb);
	assert_int_equal(a->n, b->n);
	for (int i = 0; i < a->n; i++) {
		const struct wim_vehicle_record *r = find(b, a->r[i].t_ns, a->r[i].lanes_mask);
		assert_non_null(r);
		char *ja = wim_record_to_json(&a->r[i]), *jb = wim_record_to_json(r);
		assert_string_equal(ja, jb);
		free(ja);
		free(jb);
	}
	wim_pipeline_free(pa);
	wim_pipeline_free(pb);
	free(a);
	free(b);
}

/* The heavy-vehicle term: heavy classes get 0.9 · load + 0.05 · v + 0.0001 · v² per axle (the
 * uncalibrated run's loads are the uncalibrated loads), with the wheel loads, the gross weight
 * and the groups following; light vehicles are unchanged to the byte. */
static void heavy_term_heavy_only(void **state)
{
	struct result *a = calloc(1, sizeof(*a)), *b = calloc(1, sizeof(*b));
	struct wim_pipeline *pa = new_pipeline(a);
	for (int i = 0; i < frames.n; i++)
		push_raw(pa, frames.buf[i], frames.len[i]);
	wim_pipeline_flush(pa);
	wim_pipeline_free(pa);
	struct wim_pipeline *pb = new_pipeline_with(b, config_heavy_text);
	for (int i = 0; i < frames.n; i++)
		push_raw(pb, frames.buf[i], frames.len[i]);
	wim_pipeline_flush(pb);
	wim_pipeline_free(pb);
	assert_int_equal(a->n, b->n);
	int n_heavy = 0, n_light = 0;
	for (int i = 0; i < a->n; i++) {
		const struct wim_vehicle_record *ra = &a->r[i], *rb = find(b, ra->t_ns, ra->lanes_mask);
		assert_non_null(rb);
		bool heavy = !strcmp(ra->class_tls, "Lkw") || !strcmp(ra->class_tls, "LkwA") ||
			     !strcmp(ra->class_tls, "Sattel-Kfz") || !strcmp(ra->class_tls, "Bus");
		if (!heavy) {
			char *ja = wim_record_to_json(ra), *jb = wim_record_to_json(rb);
			assert_string_equal(ja, jb);
			free(ja);
			free(jb);
			n_light++;
			continue;
		}
		n_heavy++;
		assert_int_equal(ra->n_axles, rb->n_axles);
		double gvw = 0;
		for (int x = 0; x < ra->n_axles; x++) {
			const struct wim_axle_record *xa = &ra->axles[x], *xb = &rb->axles[x];
			double v = ra->speed_kmh, want = 0.9 * xa->load_kn + 0.05 * v + 0.0001 * v * v;
			/* the vehicle's speed at the axle: the record's speed unless it braked */
			assert_float_equal(xb->load_kn, want, 0.01 * want);
			assert_float_equal(xb->load_left_kn + xb->load_right_kn, xb->load_kn,
					   1e-6 * xb->load_kn);
			assert_float_equal(xb->load_left_kn / xb->load_kn, xa->load_left_kn / xa->load_kn,
					   1e-9);
			assert_true(xb->load_kn != xa->load_kn);
			gvw += xb->load_kn;
		}
		assert_float_equal(rb->gvw_kn, gvw, 1e-9 * gvw);
		for (int g = 0; g < rb->n_groups; g++) {
			double gl = 0;
			for (int x = 0; x < rb->groups[g].n_axles; x++)
				gl += rb->axles[rb->groups[g].first_axle + x].load_kn;
			assert_float_equal(rb->groups[g].load_kn, gl, 1e-9 * gl);
		}
	}
	printf("# heavy-vehicle term: %d heavy, %d light records\n", n_heavy, n_light);
	assert_true(n_heavy >= 1 && n_light >= 1);
	free(a);
	free(b);
}

/* frames lost, duplicated, reordered, clock jumps: counted; records in the hole flagged */
static void sequence_faults(void **state)
{
	struct result *res = calloc(1, sizeof(*res));
	struct wim_pipeline *p = new_pipeline(res);
	/* the frame index of lane 1 in the middle of the first truth vehicle on lane 1 */
	int64_t t_hole = 0;
	for (int t = 0; t < frames.n_truth; t++)
		if (frames.truth[t].lane == 1 && !frames.truth[t].straddling) {
			t_hole = frames.truth[t].t_ns;
			break;
		}
	assert_true(t_hole > 0);
	int dropped = 0, duplicated = 0, swapped = 0, jumped = 0;
	for (int i = 0; i < frames.n; i++) {
		struct wim_frame_view v;
		wim_frame_decode(frames.buf[i], frames.len[i], &v, NULL);
		if (v.h.stream_id == 1 && !dropped && v.h.t0_ns <= t_hole && v.h.t0_ns + 50000000 > t_hole) {
			dropped = 1; /* lost in the middle of an axle */
			continue;
		}
		push_raw(p, frames.buf[i], frames.len[i]);
		if (v.h.stream_id == 2 && i > frames.n / 2 && !duplicated) {
			push_raw(p, frames.buf[i], frames.len[i]);
			duplicated = 1;
		}
		if (v.h.stream_id == 2 && i > 2 * frames.n / 3 && !swapped && i >= 4) {
			/* an old frame arrives late */
			push_raw(p, frames.buf[i - 4], frames.len[i - 4]);
			swapped = 1;
		}
	}
	/* a clock jump: the last frames of lane 2 again, 10 s later, as new frames */
	for (int i = frames.n - 40; i < frames.n; i++) {
		struct wim_frame_view v;
		wim_frame_decode(frames.buf[i], frames.len[i], &v, NULL);
		if (v.h.stream_id != 2)
			continue;
		struct wim_frame_header h = v.h;
		h.seq += 1000;
		h.t0_ns += 10 * 1000000000LL;
		uint8_t buf[8192];
		size_t n;
		assert_int_equal(wim_frame_encode(&h, v.payload, buf, sizeof(buf), &n), 0);
		if (!jumped)
			jumped = 1;
		push_raw(p, buf, n);
	}
	wim_pipeline_flush(p);
	struct wim_pipeline_health h;
	wim_pipeline_get_health(p, &h);
	assert_int_equal(h.streams[0].seq_gaps, 1);
	assert_int_equal(h.streams[0].frames_lost, 1);
	assert_int_equal(h.streams[1].duplicates, 1);
	assert_int_equal(h.streams[1].reordered, 1);
	assert_true(h.streams[1].clock_jumps >= 1);
	const struct wim_vehicle_record *r = find(res, t_hole, 1);
	if (!r) /* the hole may have split the vehicle: any record near it */
		for (int i = 0; i < res->n && !r; i++)
			if (llabs(res->r[i].t_ns - t_hole) < 1000000000LL && (res->r[i].lanes_mask & 1))
				r = &res->r[i];
	assert_non_null(r);
	assert_true(r->flags & WIM_FLAG_DATA_GAP);
	assert_false(r->valid);
	assert_true(res->n >= frames.n_truth - 1);
	wim_pipeline_free(p);
	free(res);
}

/* A frame of the rig, changed by edit() (samples, header) before it is pushed. */
typedef void (*frame_edit)(struct wim_frame_header *h, float *vals, void *ctx);

static void push_edited_from(struct wim_pipeline *p, const struct frames *fr, int i, frame_edit edit,
			     void *ctx)
{
	struct wim_frame_view v;
	wim_frame_decode(fr->buf[i], fr->len[i], &v, NULL);
	static float vals[7 * 250];
	for (unsigned k = 0; k < v.h.samples_per_channel; k++)
		for (unsigned c = 0; c < v.h.channel_count; c++)
			vals[k * v.h.channel_count + c] = wim_frame_get_f32(&v, k, c);
	struct wim_frame_header h = v.h;
	edit(&h, vals, ctx);
	uint8_t buf[8192];
	size_t n;
	assert_int_equal(wim_frame_encode_values(&h, vals, NULL, buf, sizeof(buf), &n), 0);
	push_raw(p, buf, n);
}

static void push_edited(struct wim_pipeline *p, int i, frame_edit edit, void *ctx)
{
	push_edited_from(p, &frames, i, edit, ctx);
}

/* every frame of fr through a new pipeline with configuration text into res, flushed; the
 * pipeline is returned for its health */
static struct wim_pipeline *run_frames(const struct frames *fr, const char *text, struct result *res)
{
	struct wim_pipeline *p = new_pipeline_with(res, text);
	for (int i = 0; i < fr->n; i++)
		push_raw(p, fr->buf[i], fr->len[i]);
	wim_pipeline_flush(p);
	return p;
}

/* run_frames with the regression site file (modes and calibration of the bench's site) */
static struct wim_pipeline *run_frames_site(const struct frames *fr, struct result *res)
{
	char text[sizeof(config_text) + 512];
	snprintf(text, sizeof(text), "%ssite_file: %s/tests/regression/site-area.yaml\n", config_text,
		 WIM_SOURCE_ROOT);
	return run_frames(fr, text, res);
}

static void frames_free(struct frames *fr)
{
	for (int i = 0; i < fr->n; i++)
		free(fr->buf[i]);
	free(fr->buf);
	free(fr->len);
	free(fr);
}

static int64_t first_t0_ns(void)
{
	struct wim_frame_view v;
	wim_frame_decode(frames.buf[0], frames.len[0], &v, NULL);
	return v.h.t0_ns;
}

/* L1_B2_R reads NaN, L2_B1_F 0 (dead), all along */
static void edit_faults(struct wim_frame_header *h, float *vals, void *ctx)
{
	(void)ctx;
	for (unsigned k = 0; k < h->samples_per_channel; k++) {
		if (h->stream_id == 1)
			vals[k * h->channel_count + 3] = NAN; /* L1_B2_R */
		if (h->stream_id == 2)
			vals[k * h->channel_count + 0] = 0; /* L2_B1_F dead */
	}
}

/* a NaN channel and a dead one: records kept and flagged, health says which */
static void channel_faults(void **state)
{
	struct result *res = calloc(1, sizeof(*res));
	struct wim_pipeline *p = new_pipeline(res);
	for (int i = 0; i < frames.n; i++)
		push_edited(p, i, edit_faults, NULL);
	wim_pipeline_flush(p);
	assert_true(res->n > 0);
	for (int i = 0; i < res->n; i++) {
		assert_true(res->r[i].flags & WIM_FLAG_SENSOR_FAULT);
		assert_false(res->r[i].valid);
	}
	struct wim_pipeline_health h;
	wim_pipeline_get_health(p, &h);
	assert_int_equal(h.channels[3].status, WIM_CH_NAN);
	assert_true(h.channels[3].bad_samples > 0);
	assert_int_equal(h.channels[7].status, WIM_CH_DEAD);
	wim_pipeline_free(p);
	free(res);
}

/* L1_B2_R reads NaN for the one frame of stream 1 that holds t_ns; end_ns: that frame's end */
struct glitch {
	int64_t t_ns, end_ns;
};

static void edit_glitch(struct wim_frame_header *h, float *vals, void *ctx)
{
	struct glitch *g = ctx;
	int64_t span_ns = (int64_t)h->samples_per_channel * 1000000000LL / h->sample_rate_hz;
	if (h->stream_id != 1 || g->t_ns < h->t0_ns || g->t_ns >= h->t0_ns + span_ns)
		return;
	for (unsigned k = 0; k < h->samples_per_channel; k++)
		vals[k * h->channel_count + 3] = NAN; /* L1_B2_R */
	g->end_ns = h->t0_ns + span_ns;
}

/* a NaN glitch of one frame: the record it touches is flagged, the channel is ok again after
 * PL_FAULT_HOLD_S of clean data and the lane's later records carry no sensor fault */
static void transient_fault(void **state)
{
	const struct wim_truth_vehicle *hit = NULL;
	for (int t = 0; t < frames.n_truth && !hit; t++)
		if (frames.truth[t].lanes_mask == 1 &&
		    frames.truth[t].t_ns > frames.truth[0].t_ns + 4000000000LL)
			hit = &frames.truth[t];
	assert_non_null(hit);
	struct result *res = calloc(1, sizeof(*res));
	struct wim_pipeline *p = new_pipeline(res);
	struct glitch g = { .t_ns = hit->t_ns };
	for (int i = 0; i < frames.n; i++)
		push_edited(p, i, edit_glitch, &g);
	int64_t glitch_end_ns = g.end_ns;
	wim_pipeline_flush(p);
	assert_true(glitch_end_ns > 0);
	const struct wim_vehicle_record *r = find(res, hit->t_ns, 1);
	assert_non_null(r);
	assert_true(r->flags & WIM_FLAG_SENSOR_FAULT);
	assert_false(r->valid);
	int later = 0;
	for (int i = 0; i < res->n; i++) {
		if (res->r[i].lanes_mask != 1 || res->r[i].t_ns < glitch_end_ns + 2000000000LL)
			continue;
		later++;
		assert_false(res->r[i].flags & WIM_FLAG_SENSOR_FAULT);
	}
	assert_true(later >= 3);
	struct wim_pipeline_health h;
	wim_pipeline_get_health(p, &h);
	assert_int_equal(h.channels[3].status, WIM_CH_OK);
	assert_int_equal(h.channels[3].bad_samples, 250);
	wim_pipeline_free(p);
	free(res);
}

/* lane 1's load cell L1_B1_F steps by +3 kN at 10 s (an amplifier re-zeroed, a bearing
 * settled) */
static void edit_step(struct wim_frame_header *h, float *vals, void *ctx)
{
	int64_t t_step = *(int64_t *)ctx;
	if (h->stream_id != 1)
		return;
	for (unsigned k = 0; k < h->samples_per_channel; k++)
		if (h->t0_ns + (int64_t)k * 200000 >= t_step)
			vals[k * h->channel_count + 0] += 3.0f;
}

/* The lane is loaded for good after the step: the event is cut at max_event_s, the zero is
 * taken again and the lane's later vehicles are measured and valid (before: one cut event
 * after the other, every later record of the lane invalid). */
static void zero_step(void **state)
{
	struct result *res = calloc(1, sizeof(*res));
	struct wim_pipeline *p = new_pipeline(res);
	int64_t t_step = first_t0_ns() + 10000000000LL;
	for (int i = 0; i < frames.n; i++)
		push_edited(p, i, edit_step, &t_step);
	wim_pipeline_flush(p);
	int64_t after = t_step + (int64_t)(cfg.processing.max_event_s * 1e9) + 3000000000LL;
	int later = 0, truth_later = 0;
	for (int t = 0; t < frames.n_truth; t++)
		truth_later += frames.truth[t].lanes_mask == 1 && frames.truth[t].t_ns > after;
	for (int i = 0; i < res->n; i++)
		if (res->r[i].lanes_mask == 1 && res->r[i].t_ns > after) {
			later++;
			assert_true(res->r[i].valid);
		}
	assert_true(truth_later >= 2);
	assert_int_equal(later, truth_later);
	struct wim_pipeline_health h;
	wim_pipeline_get_health(p, &h);
	assert_true(h.lanes[0].zero_resets >= 1);
	assert_int_equal(h.lanes[1].zero_resets, 0);
	wim_pipeline_free(p);
	free(res);
}

/* stream 1's DAQ restarts half-way and counts its frames from 0 again */
static void edit_restart(struct wim_frame_header *h, float *vals, void *ctx)
{
	(void)vals;
	const uint32_t *half = ctx;
	if (h->stream_id == 1 && h->seq >= *half)
		h->seq -= *half;
	else if (h->stream_id == 1)
		h->seq += 1000000; /* it had been running for a while */
}

/* Frames after a DAQ restart are a new start of the stream, not reordered old frames: the
 * lane's vehicles after it are all there (before: every frame refused until the counter
 * caught up). */
static void seq_restart(void **state)
{
	struct result *base = calloc(1, sizeof(*base)), *res = calloc(1, sizeof(*res));
	struct wim_pipeline *p = new_pipeline(base);
	for (int i = 0; i < frames.n; i++)
		push_raw(p, frames.buf[i], frames.len[i]);
	wim_pipeline_flush(p);
	wim_pipeline_free(p);
	uint32_t half = 400; /* stream 1's frame 400: 20 s */
	p = new_pipeline(res);
	for (int i = 0; i < frames.n; i++)
		push_edited(p, i, edit_restart, &half);
	wim_pipeline_flush(p);
	int n_base = 0, n_res = 0;
	for (int i = 0; i < base->n; i++)
		n_base += base->r[i].lanes_mask == 1;
	for (int i = 0; i < res->n; i++)
		n_res += res->r[i].lanes_mask == 1;
	assert_true(n_res >= n_base - 1);
	struct wim_pipeline_health h;
	wim_pipeline_get_health(p, &h);
	assert_true(h.streams[0].seq_gaps >= 1);
	assert_true(h.streams[0].reordered <= PL_REORDER_FRAMES_TEST);
	wim_pipeline_free(p);
	free(base);
	free(res);
}

/* stream 1's sample clock runs 1000 ppm slow against its synchronised frame times */
static void edit_drift(struct wim_frame_header *h, float *vals, void *ctx)
{
	(void)vals;
	int64_t t0 = *(int64_t *)ctx;
	if (h->stream_id == 1)
		h->t0_ns = t0 + (int64_t)((double)(h->t0_ns - t0) * 1.001);
}

/* The records follow the frames' times, not the count of samples since the last clock jump:
 * each frame is 50 us late against the last one (under half a sample, no clock jump), 40 ms
 * over the run (before: the records 30-40 ms off by the end). */
static void clock_drift(void **state)
{
	struct result *res = calloc(1, sizeof(*res));
	struct wim_pipeline *p = new_pipeline(res);
	int64_t t0 = first_t0_ns();
	for (int i = 0; i < frames.n; i++)
		push_edited(p, i, edit_drift, &t0);
	wim_pipeline_flush(p);
	int checked = 0;
	for (int t = 0; t < frames.n_truth; t++) {
		const struct wim_truth_vehicle *tv = &frames.truth[t];
		if (tv->lanes_mask != 1 || tv->t_ns - t0 < 20000000000LL)
			continue;
		int64_t want = t0 + (int64_t)((double)(tv->t_ns - t0) * 1.001);
		const struct wim_vehicle_record *r = find(res, want, 1);
		assert_non_null(r);
		assert_true(llabs(r->t_ns - want) < 2000000);
		checked++;
	}
	assert_true(checked >= 2);
	struct wim_pipeline_health h;
	wim_pipeline_get_health(p, &h);
	assert_int_equal(h.streams[0].clock_jumps, 0);
	wim_pipeline_free(p);
	free(res);
}

/* one wild sample on L1_B1_F while the lane is idle: 400 kN, inside the load cell's range
 * (500 kN), so it is not flagged saturated */
static void edit_spike(struct wim_frame_header *h, float *vals, void *ctx)
{
	int64_t t = *(int64_t *)ctx;
	if (h->stream_id == 1 && t >= h->t0_ns && t < h->t0_ns + (int64_t)h->samples_per_channel * 200000)
		vals[(size_t)((t - h->t0_ns) / 200000) * h->channel_count] = 400.0f;
}

/* The spike moves the zero and the noise estimate by a bounded step: the lane's later
 * vehicles are all found (before: the zero moved by 0.08 kN and the noise estimate to 5.7 kN,
 * which took the detection threshold with it, and the lane went blind for seconds). */
static void idle_spike(void **state)
{
	struct result *res = calloc(1, sizeof(*res));
	struct wim_pipeline *p = new_pipeline(res);
	int64_t t_spike = first_t0_ns() + 3000000000LL;
	for (int t = 0; t < frames.n_truth; t++) /* in a quiet second of lane 1 */
		if (frames.truth[t].lanes_mask & 1 && llabs(frames.truth[t].t_ns - t_spike) < 1500000000LL)
			t_spike = frames.truth[t].t_ns + 1500000000LL;
	double noise_after = -1;
	for (int i = 0; i < frames.n; i++) {
		push_edited(p, i, edit_spike, &t_spike);
		struct wim_frame_view v;
		wim_frame_decode(frames.buf[i], frames.len[i], &v, NULL);
		if (noise_after < 0 && v.h.stream_id == 1 && v.h.t0_ns > t_spike + 200000000LL) {
			struct wim_pipeline_health hh;
			wim_pipeline_get_health(p, &hh);
			noise_after = hh.channels[0].noise_kn;
		}
	}
	wim_pipeline_flush(p);
	assert_true(noise_after >= 0 && noise_after < 0.05);
	int later = 0, truth_later = 0;
	for (int t = 0; t < frames.n_truth; t++)
		truth_later +=
			frames.truth[t].lanes_mask == 1 && frames.truth[t].t_ns > t_spike + 500000000LL;
	for (int i = 0; i < res->n; i++)
		later += res->r[i].lanes_mask == 1 && res->r[i].t_ns > t_spike + 500000000LL;
	assert_true(truth_later >= 3);
	assert_int_equal(later, truth_later);
	struct wim_pipeline_health h;
	wim_pipeline_get_health(p, &h);
	assert_true(h.channels[0].noise_kn < 0.05);
	wim_pipeline_free(p);
	free(res);
}

/* Stream 2 stops at 20 s while stream 1 goes on: lane 2's channels read missing in the health
 * (before: they kept the status of the last frame, ok). */
static void silent_stream(void **state)
{
	struct result *res = calloc(1, sizeof(*res));
	struct wim_pipeline *p = new_pipeline(res);
	int64_t t_stop = first_t0_ns() + 20000000000LL;
	for (int i = 0; i < frames.n; i++) {
		struct wim_frame_view v;
		wim_frame_decode(frames.buf[i], frames.len[i], &v, NULL);
		if (v.h.stream_id == 2 && v.h.t0_ns > t_stop)
			continue;
		push_raw(p, frames.buf[i], frames.len[i]);
	}
	struct wim_pipeline_health h;
	wim_pipeline_get_health(p, &h);
	for (int c = 0; c < h.n_channels; c++)
		assert_int_equal(h.channels[c].status, h.channels[c].lane == 2 ? WIM_CH_MISSING : WIM_CH_OK);
	wim_pipeline_free(p);
	free(res);
}

/* Stream 1's DAQ is set to 10 kHz at 20 s (its frames from then on: every sample twice, 500
 * a frame): after a few refused frames the lane follows the new rate and its later vehicles
 * are measured (before: every frame refused as the wrong layout for the rest of the run). */
static void rate_change(void **state)
{
	struct result *res = calloc(1, sizeof(*res));
	struct wim_pipeline *p = new_pipeline(res);
	int64_t t_switch = first_t0_ns() + 20000000000LL;
	static float vals[7 * 500];
	for (int i = 0; i < frames.n; i++) {
		struct wim_frame_view v;
		wim_frame_decode(frames.buf[i], frames.len[i], &v, NULL);
		if (v.h.stream_id != 1 || v.h.t0_ns < t_switch) {
			push_raw(p, frames.buf[i], frames.len[i]);
			continue;
		}
		struct wim_frame_header h = v.h;
		h.sample_rate_hz = 2 * v.h.sample_rate_hz;
		h.samples_per_channel = (uint16_t)(2 * v.h.samples_per_channel);
		for (unsigned k = 0; k < h.samples_per_channel; k++)
			for (unsigned c = 0; c < h.channel_count; c++)
				vals[k * h.channel_count + c] = wim_frame_get_f32(&v, k / 2, c);
		uint8_t buf[16384];
		size_t n;
		assert_int_equal(wim_frame_encode_values(&h, vals, NULL, buf, sizeof(buf), &n), 0);
		push_raw(p, buf, n);
	}
	wim_pipeline_flush(p);
	int64_t after = t_switch + 2000000000LL;
	int later = 0, truth_later = 0;
	for (int t = 0; t < frames.n_truth; t++) {
		const struct wim_truth_vehicle *tv = &frames.truth[t];
		if (tv->lanes_mask != 1 || tv->t_ns < after)
			continue;
		truth_later++;
		const struct wim_vehicle_record *r = find(res, tv->t_ns, 1);
		if (!r)
			continue;
		later++;
		assert_true(fabs(r->speed_kmh / tv->speed_kmh - 1) < 0.05);
	}
	assert_true(truth_later >= 2);
	assert_int_equal(later, truth_later);
	struct wim_pipeline_health h;
	wim_pipeline_get_health(p, &h);
	assert_int_equal(h.streams[0].wrong_layout, PL_RATE_FRAMES_TEST - 1);
	wim_pipeline_free(p);
	free(res);
}

/* frames nobody configured, frames too narrow, metadata frames: counted, harmless */
static void foreign_frames(void **state)
{
	struct result *res = calloc(1, sizeof(*res));
	struct wim_pipeline *p = new_pipeline(res);
	float vals[3 * 10] = { 0 };
	struct wim_frame_header h = { .stream_id = 9,
				      .t0_ns = 1,
				      .sample_rate_hz = 5000,
				      .channel_count = 3,
				      .samples_per_channel = 10,
				      .encoding = WIM_ENC_F32_KN };
	uint8_t buf[4096];
	size_t n;
	assert_int_equal(wim_frame_encode_values(&h, vals, NULL, buf, sizeof(buf), &n), 0);
	push_raw(p, buf, n);
	h.stream_id = 1; /* stream 1 needs 7 channels */
	assert_int_equal(wim_frame_encode_values(&h, vals, NULL, buf, sizeof(buf), &n), 0);
	push_raw(p, buf, n);
	struct wim_pipeline_health hl;
	wim_pipeline_get_health(p, &hl);
	assert_int_equal(hl.unknown_stream_frames, 1);
	assert_int_equal(hl.streams[0].wrong_layout, 1);
	wim_pipeline_flush(p);
	assert_int_equal(res->n, 0);
	wim_pipeline_free(p);
	free(res);
}

/* a lane without one of its bearings cannot be measured: refused at create, with a message */
static void missing_channel_refused(void **state)
{
	struct wim_config *c = calloc(1, sizeof(*c));
	struct wim_diag d = { 0 };
	assert_int_equal(wim_config_load_string("t.yaml", config_text, strlen(config_text), c, &d), 0);
	c->channels[2] = c->channels[--c->n_channels]; /* drop L1_B2_F */
	struct wim_pipeline *p;
	assert_int_equal(wim_pipeline_create(c, NULL, &p, &d), -EINVAL);
	assert_non_null(strstr(d.msg, "bar 2 front"));
	free(c);
}

static int setup(void **state)
{
	make_frames();
	return 0;
}

static int teardown(void **state)
{
	for (int i = 0; i < frames.n; i++)
		free(frames.buf[i]);
	free(frames.buf);
	free(frames.len);
	return 0;
}

/* The vehicles of 360 s of the bench's class B traffic through the benchmark's site
 * (tests/regression/site-area.yaml: modes, speed and centroid factors) at lo..hi km/h (heavy ones
 * only where heavy, gross weight 35 kN or more), processed twice: as configured (run 0) and with
 * `alt` added to the configuration (run 1). Run 0 must do better: over the same eight or more
 * vehicles, a mean |speed error| below max_ratio times run 1's, and at least as many within 1 %. */
static void speed_two_ways(const char *alt, double lo_kmh, double hi_kmh, bool heavy, const char *what0,
			   const char *what1, double max_ratio)
{
	double sum_err[2];
	int within[2], n[2];
	struct frames *fr = calloc(1, sizeof(*fr));
	rig_frames("bench-class-b.yaml", 360, fr);
	for (int run = 0; run < 2; run++) {
		struct result *res = calloc(1, sizeof(*res));
		char text[sizeof(config_text) + 512];
		snprintf(text, sizeof(text), "%ssite_file: %s/tests/regression/site-area.yaml\n%s",
			 config_text, WIM_SOURCE_ROOT, run ? alt : "");
		struct wim_pipeline *p = run_frames(fr, text, res);
		sum_err[run] = 0;
		within[run] = n[run] = 0;
		for (int t = 0; t < fr->n_truth; t++) {
			const struct wim_truth_vehicle *tv = &fr->truth[t];
			const struct wim_vehicle_record *r = find(res, tv->t_ns, tv->lanes_mask);
			if (!r || tv->speed_kmh < lo_kmh || tv->speed_kmh >= hi_kmh ||
			    r->n_axles != tv->n_axles || (heavy && tv->gvw_kn < 35))
				continue;
			double e = r->speed_kmh / tv->speed_kmh - 1;
			printf("# %s %.1f km/h, %s: speed %+.2f %%\n", tv->vehicle, tv->speed_kmh,
			       run ? what1 : what0, 100 * e);
			sum_err[run] += fabs(e);
			within[run] += fabs(e) < 0.01;
			n[run]++;
		}
		wim_pipeline_free(p);
		free(res);
	}
	printf("# %.0f-%.0f km/h, class B%s: mean |speed error| %.2f %% (%s) against %.2f %% (%s), within 1 "
	       "%%: "
	       "%d and %d of %d vehicles\n",
	       lo_kmh, hi_kmh, heavy ? ", heavy vehicles" : "", 100 * sum_err[0] / fmax(n[0], 1), what0,
	       100 * sum_err[1] / fmax(n[1], 1), what1, within[0], within[1], n[0]);
	frames_free(fr);
	assert_true(n[0] >= 8 && n[1] == n[0]);
	assert_true(sum_err[0] < max_ratio * sum_err[1]);
	assert_true(within[0] >= within[1]);
}

/* Traffic at 72-100 km/h on a class B road: the centroid's and the moments' speeds together (the
 * blend zone, event.c) against the moments alone (no blend zone: it ends where the centroid alone
 * ends), whose error there is the tyre force's variation over the crossing: the blend's mean
 * |error| is well below the moments'. */
static void level_blend_rough(void **state)
{
	(void)state;
	if (!WIM_SLOW_TESTS)
		skip();
	speed_two_ways("processing: {level_blend_max_kmh: 70}\n", 72, 100, false, "blend", "moments", 0.75);
}

/* Heavy vehicles at 60-95 km/h on a class B road: the fitted centroid (from level_fit_min_kmh,
 * event.c) against its passages (the fit switched off), which the smoothing moves at these
 * speeds: the fit's mean |error| is well below. */
static void level_fit_heavy(void **state)
{
	(void)state;
	if (!WIM_SLOW_TESTS)
		skip();
	speed_two_ways("processing: {level_fit_min_kmh: 300}\n", 60, 95, true, "fit", "passages", 0.8);
}

/* lane 1 as busy as a lane gets (one vehicle a second, heavy vehicles and vans: no cars and
 * motorcycles, the first two of its mix), lane 2 almost empty; no straddlers, so that lane 1's
 * records cannot depend on lane 2 */
static void dense_lane1(struct wim_scenario *s)
{
	s->lanes[0].flow_veh_h = 3600;
	s->lanes[0].mix[0].share = 0;
	s->lanes[0].mix[1].share = 0;
	s->lanes[0].straddle_fraction = 0;
	s->lanes[1].flow_veh_h = 30;
	s->lanes[1].straddle_fraction = 0;
}

/* lane 2's six bearings carry 15 kN more from t_hold on: a vehicle standing on the joint */
static void edit_hold(struct wim_frame_header *h, float *vals, void *ctx)
{
	int64_t t_hold = *(int64_t *)ctx;
	if (h->stream_id != 2)
		return;
	for (unsigned k = 0; k < h->samples_per_channel; k++)
		if (h->t0_ns + (int64_t)k * 200000 >= t_hold)
			for (unsigned c = 0; c < 6; c++)
				vals[k * h->channel_count + c] += 15.0f;
}

/* A lane held in one event (up to max_event_s, here 120 s) holds the watermark, and with it the
 * assembly of every lane. The other lane's axles then fill the pending list (256 axles); the
 * oldest is then assigned at once: lane 1's vehicles come out while lane 2 is still held, and
 * they are the same as without the hold (before: the axles beyond 256 were dropped). */
static void pending_full(void **state)
{
	(void)state;
	struct frames *fr = calloc(1, sizeof(*fr));
	rig_frames_tweaked("traffic.yaml", 121, dense_lane1, fr);
	struct wim_frame_view v0;
	wim_frame_decode(fr->buf[0], fr->len[0], &v0, NULL);
	int64_t t_hold = v0.h.t0_ns + 2000000000LL;
	struct result *base = calloc(1, sizeof(*base)), *res = calloc(1, sizeof(*res));
	char text[sizeof(config_text) + 64];
	snprintf(text, sizeof(text), "%sprocessing: {max_event_s: 120}\n", config_text);
	wim_pipeline_free(run_frames(fr, text, base));

	struct wim_pipeline *p = new_pipeline_with(res, text);
	int while_held = 0, lane1_truth_axles = 0;
	struct wim_pipeline_health *h = calloc(1, sizeof(*h));
	for (int i = 0; i < fr->n; i++) {
		push_edited_from(p, fr, i, edit_hold, &t_hold);
		if (i % 200 == 0) {
			wim_pipeline_get_health(p, h);
			if (h->lanes[1].in_event)
				while_held = res->n;
		}
	}
	wim_pipeline_get_health(p, h);
	assert_true(h->lanes[1].in_event); /* held to the end of the capture */
	wim_pipeline_flush(p);
	for (int t = 0; t < fr->n_truth; t++)
		if (fr->truth[t].lanes_mask == 1)
			lane1_truth_axles += fr->truth[t].n_axles;
	int n1 = 0, axles1 = 0;
	for (int i = 0; i < base->n; i++)
		if (base->r[i].lanes_mask == 1) {
			n1++;
			axles1 += base->r[i].n_axles;
		}
	printf("# lane 1: %d vehicles, %d axles (truth %d); %d records out while lane 2 was held\n", n1,
	       axles1, lane1_truth_axles, while_held);
	assert_true(axles1 > 256 + 16); /* beyond the pending list */
	assert_true(axles1 >= lane1_truth_axles - 2);
	assert_true(while_held >= 8);
	int k = 0;
	for (int i = 0; i < res->n; i++) {
		if (res->r[i].lanes_mask != 1)
			continue;
		while (k < base->n && base->r[k].lanes_mask != 1)
			k++;
		assert_true(k < base->n);
		const struct wim_vehicle_record *a = &base->r[k++], *b = &res->r[i];
		assert_int_equal(a->t_ns, b->t_ns);
		assert_int_equal(a->n_axles, b->n_axles);
		assert_true(fabs(a->gvw_kn - b->gvw_kn) < 1e-9);
	}
	while (k < base->n && base->r[k].lanes_mask != 1)
		k++;
	assert_int_equal(k, base->n);
	wim_pipeline_free(p);
	free(h);
	free(base);
	free(res);
	frames_free(fr);
}

/* Slow traffic on a class B road, where the tyre force varies most over a slow crossing: the
 * load centroid's speed (event.c, level_speed) is within 0.5 % for every vehicle below 50 km/h,
 * with no calibration, and beats the moments' speed the same run gives with it switched off. */
static void level_speed_slow_rough(void **state)
{
	(void)state;
	if (!WIM_SLOW_TESTS)
		skip();
	struct frames *fr = calloc(1, sizeof(*fr));
	rig_frames("bench-class-b.yaml", 240, fr);
	double sum_err[2] = { 0, 0 };
	int n_slow[2] = { 0, 0 };
	for (int run = 0; run < 2; run++) {
		struct result *res = calloc(1, sizeof(*res));
		char text[sizeof(config_text) + 64];
		/* run 1: the moments at every speed */
		snprintf(text, sizeof(text), "%s%s", config_text,
			 run ? "processing: {level_speed_max_kmh: 0}\n" : "");
		struct wim_pipeline *p = run_frames(fr, text, res);
		for (int t = 0; t < fr->n_truth; t++) {
			const struct wim_truth_vehicle *tv = &fr->truth[t];
			const struct wim_vehicle_record *r = find(res, tv->t_ns, tv->lanes_mask);
			if (!r || tv->speed_kmh >= 50 || r->n_axles != tv->n_axles ||
			    !strcmp(tv->vehicle, "motorcycle"))
				continue;
			double e = r->speed_kmh / tv->speed_kmh - 1;
			printf("# %s %.1f km/h, %s: speed %+.2f %%\n", tv->vehicle, tv->speed_kmh,
			       run ? "moments" : "centroid", 100 * e);
			if (run == 0 && fabs(e) >= 0.005) {
				char *j = wim_record_to_json(r);
				fprintf(stderr, "truth v %.3f: %s\n", tv->speed_kmh, j);
				free(j);
			}
			if (run == 0)
				assert_true(fabs(e) < 0.005);
			sum_err[run] += fabs(e);
			n_slow[run]++;
		}
		wim_pipeline_free(p);
		free(res);
	}
	printf("# below 50 km/h: mean |speed error| %.2f %% (centroid) against %.2f %% (moments), %d "
	       "vehicles\n",
	       100 * sum_err[0] / n_slow[0], 100 * sum_err[1] / n_slow[1], n_slow[0]);
	assert_true(n_slow[0] >= 8 && n_slow[1] == n_slow[0]);
	assert_true(sum_err[0] < 0.5 * sum_err[1]);
	frames_free(fr);
}

/* only empty semi-trailers, at 30-45 km/h unless set otherwise, on both lanes, no straddlers: on
 * the class B road their trailer tridems hop over the joint */
/* the speed range of empty_semi5 (hopping_axles_fast sets its own) */
static double empty_semi5_min_kmh = 30, empty_semi5_max_kmh = 45;

static void empty_semi5(struct wim_scenario *s)
{
	for (int t = 0; t < s->n_types; t++)
		if (!strcmp(s->types[t].name, "semi5"))
			for (int b = 0; b < s->types[t].n_bodies; b++)
				s->types[t].bodies[b].payload_max_kg = s->types[t].bodies[b].payload_min_kg;
	for (int l = 0; l < s->n_lanes; l++) {
		struct wim_scen_lane *ln = &s->lanes[l];
		ln->flow_veh_h = 400;
		ln->straddle_fraction = 0;
		for (int m = 0; m < ln->n_mix; m++) {
			bool semi = !strcmp(s->types[ln->mix[m].type].name, "semi5");
			ln->mix[m].share = semi ? 1 : 0;
			ln->mix[m].speed.min_kmh = empty_semi5_min_kmh;
			ln->mix[m].speed.max_kmh = empty_semi5_max_kmh;
		}
	}
}

/* The same empty semi-trailers at 110-130 km/h: there their trailer axles often leave the joint
 * in the air. Every passage is one record (an axle whose moments read 50 % fast but that follows
 * its neighbour 1.3 m behind belongs to it: no vehicle follows that close), every semi-trailer
 * whose five axles all put 8 kN or more on the lamellae (the truth's mean force) comes out with
 * five, and 98 % as many axles are found as put 2 kN or more on the lamellae. */
static void hopping_axles_fast(void **state)
{
	(void)state;
	if (!WIM_SLOW_TESTS)
		skip();
	empty_semi5_min_kmh = 110;
	empty_semi5_max_kmh = 130;
	struct frames *fr = calloc(1, sizeof(*fr));
	rig_frames_tweaked("bench-class-b.yaml", 240, empty_semi5, fr);
	empty_semi5_min_kmh = 30;
	empty_semi5_max_kmh = 45;
	struct result *res = calloc(1, sizeof(*res));
	struct wim_pipeline *p = run_frames_site(fr, res);
	int n = 0, n_felt = 0, n_felt_right = 0, n_right = 0, n_touch = 0, n_found = 0;
	for (int t = 0; t < fr->n_truth; t++) {
		const struct wim_truth_vehicle *tv = &fr->truth[t];
		const struct wim_vehicle_record *r = find(res, tv->t_ns, tv->lanes_mask);
		assert_non_null(r);
		assert_true(r->n_axles >= 2 && r->n_axles <= 5);
		bool felt = true;
		for (int a = 0; a < tv->n_axles; a++) {
			felt &= tv->axles[a].mean_kn >= 8.0;
			n_touch += tv->axles[a].mean_kn >= 2.0;
		}
		n_found += r->n_axles;
		n_felt += felt;
		n_felt_right += felt && r->n_axles == 5;
		n_right += r->n_axles == 5;
		n++;
	}
	printf("# %d empty semi-trailers at 110-130 km/h, class B: one record each, %d of them with five "
	       "axles; %d of the %d whose axles all loaded the joint with 8 kN or more; %d axles found, "
	       "%d put 2 kN or more on the lamellae\n",
	       n, n_right, n_felt_right, n_felt, n_found, n_touch);
	assert_true(n >= 30 && res->n == n);
	assert_true(n_felt >= 10 && n_felt_right == n_felt);
	/* a hump whose timing gives no speed, farther off its neighbour than a crossing, is an axle
	 * (event.c); joined to its neighbour, 175 instead of 180 axles were found here */
	assert_true(n_found >= 0.98 * n_touch);
	wim_pipeline_free(p);
	free(res);
	frames_free(fr);
}

/* A hopping wheel's tyre force varies so much over the crossing that its moments read 10 % to
 * five times off; the load centroid does not depend on the force, and is kept against them then
 * (event.c, LEVEL_RATIO_MAX); a tyre that lands on the joint half-way has no speed of its own at
 * all (speed_partial), and the vehicle's is used; an empty trailer's hopping axle reads as light
 * as a car's, but it leads a group (assembly.c). Before, 12 of these 57 semi-trailers came out
 * split or short of axles. Every empty semi-trailer is one record of five axles within 1 % of its
 * speed, and all but one of the 285 axles' own speeds are within 5 % of it. */
static void hopping_axles_centroid(void **state)
{
	(void)state;
	if (!WIM_SLOW_TESTS)
		skip();
	struct frames *fr = calloc(1, sizeof(*fr));
	rig_frames_tweaked("bench-class-b.yaml", 240, empty_semi5, fr);
	struct result *res = calloc(1, sizeof(*res));
	struct wim_pipeline *p = run_frames_site(fr, res);
	int n = 0, n_axles = 0, n_off = 0;
	for (int t = 0; t < fr->n_truth; t++) {
		const struct wim_truth_vehicle *tv = &fr->truth[t];
		const struct wim_vehicle_record *r = find(res, tv->t_ns, tv->lanes_mask);
		assert_non_null(r);
		assert_int_equal(r->n_axles, 5);
		assert_true(fabs(r->speed_kmh / tv->speed_kmh - 1) < 0.01);
		for (int a = 0; a < r->n_axles; a++) {
			double e = r->axles[a].speed_kmh / tv->speed_kmh - 1;
			if (fabs(e) >= 0.05)
				printf("# %.1f km/h, axle %d: own speed %+.1f %%\n", tv->speed_kmh, a + 1,
				       100 * e);
			n_off += fabs(e) >= 0.05;
			n_axles++;
		}
		n++;
	}
	printf("# %d empty semi-trailers at 30-45 km/h, class B: all of five axles, %d of %d axles' own "
	       "speeds 5 %% or more off\n",
	       n, n_off, n_axles);
	assert_true(n >= 50 && res->n == n);
	assert_true(n_off <= 1);
	wim_pipeline_free(p);
	free(res);
	frames_free(fr);
}

/* semi-trailers only, at 60-110 km/h, 0.9 m off their lane's centre towards the station's outer
 * edges (lane 1 to the left, lane 2 to the right), no straddlers */
static void semi5_at_outer_edges(struct wim_scenario *s)
{
	for (int l = 0; l < s->n_lanes; l++) {
		struct wim_scen_lane *ln = &s->lanes[l];
		ln->flow_veh_h = 300;
		ln->straddle_fraction = 0;
		ln->offset_mean_m = l == 0 ? -0.9 : 0.9;
		ln->offset_sd_m = 0.01;
		for (int m = 0; m < ln->n_mix; m++) {
			ln->mix[m].share = !strcmp(s->types[ln->mix[m].type].name, "semi5") ? 1 : 0;
			ln->mix[m].speed.min_kmh = 60;
			ln->mix[m].speed.max_kmh = 110;
		}
	}
}

/* A wheel beyond the instrumented width takes its share off one axle's load centroid and not
 * the next's: the steer axle's outer tyre is off the joint, the drive axle's twin tyres half on
 * it, and their offsets disagree by more than offset_tolerance_m. Axles closer than two
 * vehicles ever follow each other stay one vehicle, flagged off_edge and not valid (before, the
 * steer axle came out as a vehicle of its own). */
static void wheel_off_edge(void **state)
{
	(void)state;
	struct frames *fr = calloc(1, sizeof(*fr));
	rig_frames_tweaked("bench-class-a.yaml", 120, semi5_at_outer_edges, fr);
	struct result *res = calloc(1, sizeof(*res));
	struct wim_pipeline *p = run_frames_site(fr, res);
	int n = 0, n_edge = 0;
	for (int t = 0; t < fr->n_truth; t++) {
		const struct wim_truth_vehicle *tv = &fr->truth[t];
		const struct wim_vehicle_record *r = find(res, tv->t_ns, tv->lanes_mask);
		assert_non_null(r);
		assert_int_equal(r->n_axles, 5);
		if (r->flags & WIM_FLAG_OFF_EDGE) {
			assert_false(r->valid);
			n_edge++;
		}
		n++;
	}
	printf("# %d semi-trailers 0.9 m off their lane's centre: all of five axles, %d flagged "
	       "off_edge\n",
	       n, n_edge);
	assert_true(n >= 10 && res->n == n);
	assert_true(n_edge >= n / 2);
	wim_pipeline_free(p);
	free(res);
	frames_free(fr);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(vehicles_measured),
		cmocka_unit_test(interleaving_does_not_matter),
		cmocka_unit_test(sequence_faults),
		cmocka_unit_test(channel_faults),
		cmocka_unit_test(transient_fault),
		cmocka_unit_test(zero_step),
		cmocka_unit_test(seq_restart),
		cmocka_unit_test(clock_drift),
		cmocka_unit_test(idle_spike),
		cmocka_unit_test(silent_stream),
		cmocka_unit_test(rate_change),
		cmocka_unit_test(foreign_frames),
		cmocka_unit_test(missing_channel_refused),
		cmocka_unit_test(heavy_term_heavy_only),
		cmocka_unit_test(level_speed_slow_rough),
		cmocka_unit_test(level_blend_rough),
		cmocka_unit_test(level_fit_heavy),
		cmocka_unit_test(pending_full),
		cmocka_unit_test(hopping_axles_centroid),
		cmocka_unit_test(wheel_off_edge),
		cmocka_unit_test(hopping_axles_fast),
	};
	return cmocka_run_group_tests(tests, setup, teardown);
}
