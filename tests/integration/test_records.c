/* test_records.c: the hand-made records of test_records.h. Values are deterministic in i so
 * that a failing comparison can be reproduced. */
#include "test_records.h"

#include <stdio.h>
#include <string.h>

void test_make_record(int i, const char *station, int64_t t0_ns, struct wim_vehicle_record *ret)
{
	struct wim_vehicle_record *r = ret;
	memset(r, 0, sizeof(*r));
	r->schema_version = WIM_RECORD_SCHEMA_VERSION;
	snprintf(r->station_id, sizeof(r->station_id), "%s", station);
	r->lane = 1 + i % 2;
	r->lanes_mask = 1 << (r->lane - 1);
	if (i % 7 == 3)
		r->lanes_mask |= 1 << r->lane; /* straddling */
	r->t_ns = t0_ns + (int64_t)i * 1370000000 + 123457;
	r->speed_kmh = 60.0 + 0.731 * i + 1.0 / 3.0;
	r->lateral_offset_m = -0.4 + 0.0371 * (i % 23);
	r->n_axles = 1 + i % WIM_RECORD_MAX_AXLES;
	double pos_m = 0;
	for (int a = 0; a < r->n_axles; a++) {
		struct wim_axle_record *ax = &r->axles[a];
		double spacing = a ? 1.31 + 0.917 * ((a * 7 + i) % 5) : 0;
		pos_m += spacing;
		ax->t_ns = r->t_ns + (int64_t)(pos_m / (r->speed_kmh / 3.6) * 1e9);
		ax->load_kn = 41.2345678 + 13.1 * ((a + i) % 9) + 1e-7 * i;
		ax->load_left_kn = ax->load_kn * 0.48;
		ax->load_right_kn = ax->load_kn - ax->load_left_kn;
		ax->uncertainty_kn = 0.05 * ax->load_kn;
		ax->spacing_m = spacing;
		ax->speed_kmh = r->speed_kmh + 0.01 * a;
		ax->lateral_offset_m = r->lateral_offset_m + 0.002 * a;
		ax->raw_peak_kn = ax->load_kn * 1.137;
		r->gvw_kn += ax->load_kn;
	}
	r->length_m = pos_m;
	/* one group per pair of axles */
	for (int a = 0; a < r->n_axles && r->n_groups < WIM_RECORD_MAX_GROUPS; a += 2) {
		struct wim_group_record *g = &r->groups[r->n_groups];
		g->first_axle = a;
		g->n_axles = a + 1 < r->n_axles ? 2 : 1;
		for (int k = 0; k < g->n_axles; k++) {
			g->load_kn += r->axles[a + k].load_kn;
			r->axles[a + k].group = r->n_groups;
		}
		g->limit_kn = g->n_axles == 2 ? 180.0 : 100.0;
		r->n_groups++;
	}
	for (int a = 0; a < r->n_axles; a++)
		if (r->axles[a].group >= r->n_groups)
			r->axles[a].group = r->n_groups - 1;
	r->gvw_uncertainty_kn = 0.03 * r->gvw_kn;
	snprintf(r->class_tls, sizeof(r->class_tls), "%d", 1 + i % 8);
	snprintf(r->class_tls5, sizeof(r->class_tls5), "%s", i % 3 ? "truck" : "car");
	r->class_fhwa = 2 + i % 12;
	r->flags = (uint32_t)(i * 2654435761u) & 0x1fff;
	r->overload = (uint32_t)i & 7;
	r->valid = i % 5 != 4;
	snprintf(r->method, sizeof(r->method), "%s", i % 2 ? "modal" : "area");
	snprintf(r->calibration_id, sizeof(r->calibration_id), "cal-2026-06-%02d", 1 + i % 28);
	wim_record_make_id(r);
}
