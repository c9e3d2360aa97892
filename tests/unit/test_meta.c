/* test_meta.c: capture metadata JSON round trip, geometry helpers, capture files. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>
#include <math.h>
#include <unistd.h>

#include "wim/capture.h"
#include "wim/meta.h"

static void fill_meta(struct wim_capture_meta *m)
{
	memset(m, 0, sizeof(*m));
	snprintf(m->station_id, sizeof(m->station_id), "TEST-1");
	snprintf(m->station_name, sizeof(m->station_name), "unit test station");
	m->n_streams = 1;
	struct wim_stream_meta *s = &m->streams[0];
	s->stream_id = 1;
	s->sample_rate_hz = 5000;
	s->encoding = WIM_ENC_F32_KN;
	s->n_channels = 7;
	for (int b = 0; b < 3; b++)
		for (int e = 0; e < 2; e++) {
			struct wim_channel_meta *c = &s->ch[b * 2 + e];
			snprintf(c->name, sizeof(c->name), "L1_B%d_%s", b + 1, e ? "R" : "F");
			c->lane = 1;
			c->bar = b + 1;
			c->end = e ? WIM_END_REAR : WIM_END_FRONT;
			snprintf(c->unit, sizeof(c->unit), "kN");
			c->scale = 1;
		}
	struct wim_channel_meta *g = &s->ch[6];
	snprintf(g->name, sizeof(g->name), "L1_GAP");
	g->lane = 1;
	g->end = WIM_END_GAP;
	snprintf(g->unit, sizeof(g->unit), "mm");
	g->scale = 1;
	m->n_lanes = 1;
	m->lanes[0].lane = 1;
	wim_joint_geometry_default(&m->lanes[0].joint);
	m->seed = 12345;
}

static void json_round_trip(void **state)
{
	struct wim_capture_meta m, back;
	fill_meta(&m);
	char *j = wim_meta_to_json(&m);
	assert_non_null(j);
	struct wim_diag d = { 0 };
	assert_int_equal(wim_meta_from_json(j, strlen(j), &back, &d), 0);
	assert_string_equal(back.station_id, "TEST-1");
	assert_int_equal(back.streams[0].n_channels, 7);
	assert_int_equal(back.streams[0].ch[3].end, WIM_END_REAR);
	assert_string_equal(back.streams[0].ch[6].name, "L1_GAP");
	assert_true(back.lanes[0].joint.bar_y_m[2] == 3.30);
	assert_true(back.seed == 12345);
	free(j);
	assert_int_equal(wim_meta_from_json("{\"schema\":1}", 12, &back, &d), -EINVAL);
	assert_int_equal(wim_meta_from_json("{", 1, &back, &d), -EINVAL);
}

static void geometry(void **state)
{
	struct wim_joint_geometry g;
	wim_joint_geometry_default(&g);
	assert_int_equal(wim_joint_geometry_check(&g, NULL), 0);
	double w = wim_joint_total_width_m(&g, 0.04);
	assert_true(fabs(w - (4 * 0.04 + 3 * 0.16)) < 1e-12);
	/* lamellae symmetric about the centre */
	assert_true(fabs(wim_joint_lamella_x_m(&g, 0.04, 1)) < 1e-12);
	assert_true(fabs(wim_joint_lamella_x_m(&g, 0.04, 0) + wim_joint_lamella_x_m(&g, 0.04, 2)) < 1e-12);
	g.bar_y_m[1] = 5.0;
	struct wim_diag d = { 0 };
	assert_int_equal(wim_joint_geometry_check(&g, &d), -EINVAL);
	assert_non_null(strstr(d.msg, "bar_y_m[1]"));
}

static void capture_file(void **state)
{
	struct wim_capture_meta m;
	fill_meta(&m);
	FILE *f = tmpfile();
	struct wim_capture_writer w;
	assert_int_equal(wim_capture_writer_open(&w, f, &m), 0);
	float s[7 * 100];
	for (int k = 0; k < 5; k++) {
		for (int i = 0; i < 700; i++)
			s[i] = (float)(k * 1000 + i);
		assert_int_equal(wim_capture_write_f32(&w, 1, k * 20000000LL, 5000, 7, 100, s, 0), 0);
	}
	assert_int_equal(wim_capture_write_f32(&w, 9, 0, 5000, 7, 100, s, 0), -EINVAL);
	assert_int_equal(wim_capture_writer_close(&w), 0);
	long size = ftell(f);
	rewind(f);
	struct wim_capture_reader r;
	struct wim_diag d = { 0 };
	assert_int_equal(wim_capture_reader_open(&r, f, &d), 0);
	assert_string_equal(r.meta.station_id, "TEST-1");
	struct wim_frame_view v;
	int n = 0;
	while (wim_capture_read(&r, &v) == 1) {
		assert_int_equal(v.h.seq, n);
		assert_true(wim_frame_get_f32(&v, 99, 6) == (float)(n * 1000 + 699));
		n++;
	}
	assert_int_equal(n, 5);
	assert_int_equal(r.sp.c.bytes_skipped, 0);
	wim_capture_reader_close(&r);

	/* truncated file: the complete frames are kept, the tail is counted */
	assert_int_equal(ftruncate(fileno(f), size - 100), 0);
	rewind(f);
	assert_int_equal(wim_capture_reader_open(&r, f, &d), 0);
	n = 0;
	while (wim_capture_read(&r, &v) == 1)
		n++;
	assert_int_equal(n, 4);
	assert_true(r.sp.c.bytes_skipped > 0);
	wim_capture_reader_close(&r);
	fclose(f);

	/* not a capture */
	f = tmpfile();
	fputs("t_s,a,b\n0,1,2\n", f);
	rewind(f);
	assert_int_equal(wim_capture_reader_open(&r, f, &d), -EBADMSG);
	fclose(f);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(json_round_trip),
		cmocka_unit_test(geometry),
		cmocka_unit_test(capture_file),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
