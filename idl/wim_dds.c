/* wim_dds.c: record <-> DDS sample conversion (wim_dds.h). Field by field and lossless: the
 * doubles travel unrounded, so rounding happens once, in wim_record_to_json, on both sides. */
#include "wim_dds.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#define COPY_STR(dst, src) snprintf((dst), sizeof(dst), "%s", (src))

void wim_dds_vehicle_init(struct wim_dds_vehicle *v)
{
	memset(v, 0, sizeof(*v));
	v->sample.axles._maximum = wim_MAX_AXLES;
	v->sample.axles._buffer = v->axles;
	v->sample.axles._release = false;
	v->sample.groups._maximum = wim_MAX_GROUPS;
	v->sample.groups._buffer = v->groups;
	v->sample.groups._release = false;
}

int wim_dds_vehicle_from_record(struct wim_dds_vehicle *v, const struct wim_vehicle_record *r)
{
	if (r->n_axles < 0 || r->n_axles > wim_MAX_AXLES || r->n_groups < 0 || r->n_groups > wim_MAX_GROUPS)
		return -E2BIG;
	wim_VehicleRecord *s = &v->sample;
	s->schema_version = r->schema_version;
	COPY_STR(s->record_id, r->record_id);
	COPY_STR(s->station, r->station_id);
	s->lane = r->lane;
	s->lanes_mask = (uint32_t)r->lanes_mask;
	s->t_ns = r->t_ns;
	s->speed_kmh = r->speed_kmh;
	s->lateral_offset_m = r->lateral_offset_m;
	s->axles._length = (uint32_t)r->n_axles;
	for (int i = 0; i < r->n_axles; i++) {
		const struct wim_axle_record *a = &r->axles[i];
		v->axles[i] = (wim_Axle){
			.t_ns = a->t_ns,
			.load_kn = a->load_kn,
			.load_left_kn = a->load_left_kn,
			.load_right_kn = a->load_right_kn,
			.uncertainty_kn = a->uncertainty_kn,
			.spacing_m = a->spacing_m,
			.speed_kmh = a->speed_kmh,
			.lateral_offset_m = a->lateral_offset_m,
			.group = a->group,
			.raw_peak_kn = a->raw_peak_kn,
		};
	}
	s->groups._length = (uint32_t)r->n_groups;
	for (int g = 0; g < r->n_groups; g++) {
		const struct wim_group_record *gr = &r->groups[g];
		v->groups[g] = (wim_AxleGroup){
			.first_axle = gr->first_axle,
			.n_axles = gr->n_axles,
			.load_kn = gr->load_kn,
			.limit_kn = gr->limit_kn,
		};
	}
	s->gvw_kn = r->gvw_kn;
	s->gvw_uncertainty_kn = r->gvw_uncertainty_kn;
	s->length_m = r->length_m;
	COPY_STR(s->class_tls, r->class_tls);
	COPY_STR(s->class_tls5, r->class_tls5);
	s->class_fhwa = r->class_fhwa;
	s->flags = r->flags;
	s->overload = r->overload;
	s->valid = r->valid;
	COPY_STR(s->method, r->method);
	COPY_STR(s->calibration_id, r->calibration_id);
	return 0;
}

int wim_dds_vehicle_to_record(const wim_VehicleRecord *s, struct wim_vehicle_record *ret)
{
	if (s->axles._length > WIM_RECORD_MAX_AXLES || s->groups._length > WIM_RECORD_MAX_GROUPS)
		return -E2BIG;
	struct wim_vehicle_record *r = ret;
	memset(r, 0, sizeof(*r));
	r->schema_version = s->schema_version;
	COPY_STR(r->record_id, s->record_id);
	COPY_STR(r->station_id, s->station);
	r->lane = s->lane;
	r->lanes_mask = (int)s->lanes_mask;
	r->t_ns = s->t_ns;
	r->speed_kmh = s->speed_kmh;
	r->lateral_offset_m = s->lateral_offset_m;
	r->n_axles = (int)s->axles._length;
	for (int i = 0; i < r->n_axles; i++) {
		const wim_Axle *a = &s->axles._buffer[i];
		r->axles[i] = (struct wim_axle_record){
			.t_ns = a->t_ns,
			.load_kn = a->load_kn,
			.load_left_kn = a->load_left_kn,
			.load_right_kn = a->load_right_kn,
			.uncertainty_kn = a->uncertainty_kn,
			.spacing_m = a->spacing_m,
			.speed_kmh = a->speed_kmh,
			.lateral_offset_m = a->lateral_offset_m,
			.group = a->group,
			.raw_peak_kn = a->raw_peak_kn,
		};
	}
	r->n_groups = (int)s->groups._length;
	for (int g = 0; g < r->n_groups; g++) {
		const wim_AxleGroup *gr = &s->groups._buffer[g];
		r->groups[g] = (struct wim_group_record){
			.first_axle = gr->first_axle,
			.n_axles = gr->n_axles,
			.load_kn = gr->load_kn,
			.limit_kn = gr->limit_kn,
		};
	}
	r->gvw_kn = s->gvw_kn;
	r->gvw_uncertainty_kn = s->gvw_uncertainty_kn;
	r->length_m = s->length_m;
	COPY_STR(r->class_tls, s->class_tls);
	COPY_STR(r->class_tls5, s->class_tls5);
	r->class_fhwa = s->class_fhwa;
	r->flags = s->flags;
	r->overload = s->overload;
	r->valid = s->valid;
	COPY_STR(r->method, s->method);
	COPY_STR(r->calibration_id, s->calibration_id);
	return 0;
}

void wim_dds_axle_from_event(wim_AxleEvent *ret, const struct wim_axle_event *e)
{
	memset(ret, 0, sizeof(*ret));
	ret->schema_version = wim_SCHEMA_VERSION;
	COPY_STR(ret->station, e->station_id);
	ret->lane = e->lane;
	ret->seq = e->seq;
	ret->t_ns = e->t_ns;
	ret->load_kn = e->load_kn;
	ret->speed_kmh = e->speed_kmh;
	ret->lateral_offset_m = e->lateral_offset_m;
	ret->flags = e->flags;
}

void wim_dds_axle_to_event(const wim_AxleEvent *s, struct wim_axle_event *ret)
{
	memset(ret, 0, sizeof(*ret));
	COPY_STR(ret->station_id, s->station);
	ret->lane = s->lane;
	ret->seq = s->seq;
	ret->t_ns = s->t_ns;
	ret->load_kn = s->load_kn;
	ret->speed_kmh = s->speed_kmh;
	ret->lateral_offset_m = s->lateral_offset_m;
	ret->flags = s->flags;
}
