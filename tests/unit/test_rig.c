/* test_rig.c: checks of the virtual test rig as a whole (docs/virtual-test-rig.md): a vehicle at
 * rest on the joint, the seed 001 speed trend, straddling, byte-identical reproduction. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>
#include <math.h>
#include <zlib.h>

#include "wim/sim/rig.h"
#include "wim_build_config.h"

struct collect {
	int n_lanes;
	double *sum[2]; /* lane force sum per sample (kN, with preload) */
	size_t n[2], cap;
	struct wim_truth_vehicle truth[64];
	int n_truth;
	uint32_t crc;
	uint64_t bytes;
};

static int on_frame(void *ctx, const struct wim_frame_header *h, const float *s)
{
	struct collect *c = ctx;
	int l = (int)h->stream_id - 1;
	c->crc = (uint32_t)crc32(c->crc, (const Bytef *)s, h->channel_count * h->samples_per_channel * 4u);
	c->crc = (uint32_t)crc32(c->crc, (const Bytef *)&h->t0_ns, sizeof(h->t0_ns));
	c->bytes += h->channel_count * h->samples_per_channel * 4u;
	if (l < 0 || l > 1 || !c->sum[l])
		return 0;
	for (unsigned k = 0; k < h->samples_per_channel && c->n[l] < c->cap; k++) {
		double v = 0;
		for (int b = 0; b < h->channel_count - 1; b++)
			v += s[k * h->channel_count + b];
		c->sum[l][c->n[l]++] = v;
	}
	return 0;
}

static int on_truth(void *ctx, const struct wim_truth_vehicle *t)
{
	struct collect *c = ctx;
	if (c->n_truth < 64)
		c->truth[c->n_truth++] = *t;
	return 0;
}

static void quiet_scenario(struct wim_scenario *s, const char *vehicle, int n_lanes)
{
	wim_scenario_defaults(s);
	s->kind = WIM_SCEN_REFERENCE;
	char path[512];
	snprintf(path, sizeof(path), "%s/config/vehicles/%s.yaml", WIM_SOURCE_ROOT, vehicle);
	struct wim_diag d;
	assert_int_equal(wim_veh_params_load(path, &s->types[0], &d), 0);
	s->n_types = 1;
	s->n_lanes = n_lanes;
	for (int l = 0; l < n_lanes; l++) {
		s->lanes[l].lane = l + 1;
		wim_joint_params_default(&s->lanes[l].joint);
		s->lanes[l].joint.geom.segment_y0_m = l * s->lanes[l].joint.geom.segment_length_m;
	}
	s->road.gd_n0_m3 = 0;
	struct wim_sensor_params *sp = &s->sensors;
	sp->noise_kn = sp->drift_kn_sqrt_h = sp->temp_zero_kn = sp->quant_kn = 0;
	sp->gap_noise_mm = sp->gap_quant_mm = 0;
}

static void run(const struct wim_scenario *s, const struct wim_plan *p, struct collect *c)
{
	struct wim_rig *rig;
	struct wim_diag d;
	assert_int_equal(wim_rig_create(s, p, &rig, &d), 0);
	struct wim_rig_sink sink = { .ctx = c, .frame = on_frame, .truth = on_truth };
	assert_int_equal(wim_rig_run(rig, 0, &sink), 0);
	wim_rig_free(rig);
}

/* A truck parked with its second axle on the middle lamella: after taring, the bearing forces
 * sum to the tyre force the axle puts on the joint (0.5 %). */
static void vehicle_at_rest(void **state)
{
	struct wim_scenario *s = calloc(1, sizeof(*s));
	quiet_scenario(s, "truck3", 1);
	struct wim_passage ps = { .id = 1, .lane = 1, .speed_mps = 0, .y_center_m = 1.875 };
	ps.payload_kg[0] = s->types[0].bodies[0].payload_max_kg;
	/* active from t = 1 s: the first second gives the preload */
	ps.t_joint_ns = s->start_t_ns + (int64_t)((s->approach_s + 1.0) * 1e9);
	struct wim_veh *v;
	struct wim_diag d;
	assert_int_equal(wim_veh_create(&s->types[0], ps.payload_kg, &v, &d), 0);
	ps.park_x_m = wim_veh_axle_pos_m(v, 1);
	wim_veh_free(v);
	struct wim_plan p = { .n_passages = 1, .passages = &ps, .end_t_ns = s->start_t_ns + (int64_t)(5e9) };
	struct collect c = { .cap = 5 * 5000 };
	c.sum[0] = calloc(c.cap, sizeof(double));
	run(s, &p, &c);
	assert_int_equal(c.n_truth, 1);
	double preload = c.sum[0][100], loaded = 0;
	int n = 0;
	for (size_t k = c.n[0] - 2500; k < c.n[0]; k++, n++)
		loaded += c.sum[0][k];
	loaded = loaded / n - preload;
	const struct wim_truth_axle *ax = &c.truth[0].axles[1];
	printf("# at rest: tared bearing sum %.3f kN, tyre force %.3f kN (static on flat road %.3f kN)\n",
	       loaded, ax->mean_kn, ax->static_kn);
	assert_true(fabs(loaded - ax->mean_kn) < 0.005 * ax->mean_kn);
	/* the lamella drop relieves the axle a little, but not by much */
	assert_true(fabs(ax->mean_kn - ax->static_kn) < 0.05 * ax->static_kn);
	free(c.sum[0]);
	free(s);
}

/* Mean over a vehicle's axles of peak/static (lane sum while the axle is on the joint) and of
 * the residual ringing after it has left (before the next axle arrives), as in
 * wim-sim amplification. */
static void amplification(const char *vehicle, double v_kmh, double *ret_peak, double *ret_resid)
{
	struct wim_scenario *s = calloc(1, sizeof(*s));
	quiet_scenario(s, vehicle, 1);
	struct wim_passage ps = { .id = 1, .lane = 1, .speed_mps = v_kmh / 3.6, .y_center_m = 1.875 };
	ps.payload_kg[0] = s->types[0].bodies[0].payload_max_kg;
	ps.t_joint_ns = s->start_t_ns + (int64_t)((s->approach_s + 0.5) * 1e9);
	struct wim_plan p = { .n_passages = 1, .passages = &ps, .end_t_ns = ps.t_joint_ns + (int64_t)2e9 };
	struct collect c = { .cap = 8 * 5000 };
	c.sum[0] = calloc(c.cap, sizeof(double));
	run(s, &p, &c);
	assert_int_equal(c.n_truth, 1);
	const struct wim_truth_vehicle *t = &c.truth[0];
	double preload = c.sum[0][0], half = 0.5 * 0.64 + 0.15, v = v_kmh / 3.6;
	long h = (long)(half / v * 5000);
	double sum_pk = 0, sum_res = 0;
	for (int a = 0; a < t->n_axles; a++) {
		const struct wim_truth_axle *ax = &t->axles[a];
		long i0 = (long)((double)(ax->t_ns - s->start_t_ns) * 1e-9 * 5000);
		long i1 = i0 + 250;
		if (a + 1 < t->n_axles)
			i1 = (long)((double)(t->axles[a + 1].t_ns - s->start_t_ns) * 1e-9 * 5000) - h;
		double pk = 0, res = 0;
		for (long i = i0 - h; i <= i0 + h; i++)
			pk = fmax(pk, c.sum[0][i] - preload);
		for (long i = i0 + h + 10; i < i0 + h + 250 && i < i1; i++)
			res = fmax(res, fabs(c.sum[0][i] - preload));
		sum_pk += pk / ax->static_kn;
		sum_res += res / ax->static_kn;
		/* the moment principle on the applied lamella loads: the true speed but for how the
		 * tyre force varies over the crossing (the lamella drop on this quiet road) */
		printf("# %s %.0f km/h axle %d: speed from the applied loads' moments %.3f km/h\n", vehicle,
		       v_kmh, a, ax->speed_moments_kmh);
		/* within 0.8 % at 30 km/h, 1-2 % low at 90-120 km/h (the speed factor's ~1.02) */
		double e = ax->speed_moments_kmh / v_kmh - 1;
		assert_true(fabs(e) < (v_kmh < 60 ? 0.01 : 0.03));
		if (v_kmh >= 90)
			assert_true(e < -0.005);
		/* the load centroid principle on the same loads: the tyre force cancels in it, so it
		 * holds at every speed (exact here: the patch keeps its length on this quiet road) */
		printf("# %s %.0f km/h axle %d: speed from the applied loads' centroid %.3f km/h\n", vehicle,
		       v_kmh, a, ax->speed_centroid_kmh);
		assert_true(fabs(ax->speed_centroid_kmh / v_kmh - 1) < 0.002);
	}
	*ret_peak = sum_pk / t->n_axles;
	*ret_resid = sum_res / t->n_axles;
	free(c.sum[0]);
	free(s);
}

/* seed 001: at 30 km/h the peak is close to the static load; at 90 km/h the signal is far
 * more dynamic: a larger overshoot and ringing after the axle has left. */
static void speed_trend(void **state)
{
	double pk30, r30, pk90, r90, pk120, r120;
	amplification("truck3", 30, &pk30, &r30);
	amplification("truck3", 90, &pk90, &r90);
	amplification("truck3", 120, &pk120, &r120);
	printf("# truck3: peak/static 30 km/h %.3f, 90 km/h %.3f, 120 km/h %.3f; residual %.3f, %.3f, %.3f\n",
	       pk30, pk90, pk120, r30, r90, r120);
	assert_true(fabs(pk30 - 1.0) < 0.06);
	assert_true(r30 < 0.05);
	assert_true(pk90 > pk30 + 0.05);
	assert_true(r90 > 5 * r30);
	assert_true(pk120 > pk90);
}

/* A vehicle on the boundary of two lane segments loads both, with the same timing. */
static void straddling(void **state)
{
	struct wim_scenario *s = calloc(1, sizeof(*s));
	quiet_scenario(s, "car", 2);
	struct wim_passage ps = { .id = 1, .lane = 1, .speed_mps = 20, .y_center_m = 3.75, .straddling = 1 };
	ps.t_joint_ns = s->start_t_ns + (int64_t)((s->approach_s + 0.5) * 1e9);
	struct wim_plan p = { .n_passages = 1, .passages = &ps, .end_t_ns = ps.t_joint_ns + (int64_t)1e9 };
	struct collect c = { .cap = 5 * 5000 };
	c.sum[0] = calloc(c.cap, sizeof(double));
	c.sum[1] = calloc(c.cap, sizeof(double));
	run(s, &p, &c);
	assert_int_equal(c.truth[0].lanes_mask, 3);
	double m0 = 0, m1 = 0;
	for (size_t k = 0; k < c.n[0]; k++) {
		m0 = fmax(m0, c.sum[0][k] - c.sum[0][0]);
		m1 = fmax(m1, c.sum[1][k] - c.sum[1][0]);
	}
	double wheel = c.truth[0].axles[0].static_left_kn;
	assert_true(m0 > 0.8 * wheel && m1 > 0.8 * wheel);
	free(c.sum[0]);
	free(c.sum[1]);
	free(s);
}

static uint32_t traffic_crc(uint64_t seed, uint64_t *ret_bytes)
{
	struct wim_scenario *s = calloc(1, sizeof(*s));
	char path[512];
	snprintf(path, sizeof(path), "%s/config/scenarios/traffic.yaml", WIM_SOURCE_ROOT);
	struct wim_diag d = { 0 };
	assert_int_equal(wim_scenario_load(path, s, &d), 0);
	s->seed = seed;
	s->duration_s = 40;
	struct wim_plan p;
	assert_int_equal(wim_scenario_plan(s, &p), 0);
	struct collect c = { 0 };
	run(s, &p, &c);
	assert_true(c.n_truth > 3);
	wim_plan_free(&p);
	free(s);
	*ret_bytes = c.bytes;
	return c.crc;
}

static void reproducible(void **state)
{
	uint64_t b1, b2, b3;
	uint32_t a = traffic_crc(42, &b1), b = traffic_crc(42, &b2), c = traffic_crc(43, &b3);
	assert_int_equal(a, b);
	assert_true(b1 == b2);
	assert_int_not_equal(a, c);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(vehicle_at_rest),
		cmocka_unit_test(speed_trend),
		cmocka_unit_test(straddling),
		cmocka_unit_test(reproducible),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
