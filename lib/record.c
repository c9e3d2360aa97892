/* record.c: the vehicle record's JSON form (docs/records.md), shared by wim-process, the MQTT
 * publisher and the archive, and its reproducible record id. */
#include "wim/record.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static const char *const flag_names[] = {
	"speed_change", "straddling",	"partial",	 "overlap",  "sensor_fault",
	"out_of_range", "gap_fallback", "data_gap",	 "clock",    "saturated",
	"unclassified", "implausible",	"ghost_suspect", "off_edge",
};
static const char *const overload_names[] = { "axle", "group", "gross" };

const char *wim_record_flags_str(uint32_t flags, char *buf, size_t len)
{
	buf[0] = 0;
	for (size_t i = 0; i < WIM_ARRAY_SIZE(flag_names); i++)
		if (flags & (1u << i)) {
			size_t l = strlen(buf);
			snprintf(buf + l, len - l, "%s%s", l ? "," : "", flag_names[i]);
		}
	return buf;
}

void wim_record_make_id(struct wim_vehicle_record *r)
{
	snprintf(r->record_id, sizeof(r->record_id), "%s-%d-%lld", r->station_id, r->lane,
		 (long long)r->t_ns);
}

/* round to a fixed number of decimals so that the JSON is short and stable */
static double rnd(double v, int decimals)
{
	if (!isfinite(v))
		return 0;
	double s = pow(10, decimals);
	return nearbyint(v * s) / s;
}

static json_t *names(uint32_t mask, const char *const *tab, size_t n)
{
	json_t *a = json_array();
	for (size_t i = 0; i < n; i++)
		if (mask & (1u << i))
			json_array_append_new(a, json_string(tab[i]));
	return a;
}

char *wim_record_to_json(const struct wim_vehicle_record *r)
{
	char tbuf[40];
	json_t *axles = json_array();
	for (int i = 0; i < r->n_axles; i++) {
		const struct wim_axle_record *a = &r->axles[i];
		json_array_append_new(
			axles,
			json_pack("{s:I,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:i,s:f}", "t_ns", (json_int_t)a->t_ns,
				  "load_kn", rnd(a->load_kn, 2), "load_left_kn", rnd(a->load_left_kn, 2),
				  "load_right_kn", rnd(a->load_right_kn, 2), "uncertainty_kn",
				  rnd(a->uncertainty_kn, 2), "spacing_m", rnd(a->spacing_m, 3), "speed_kmh",
				  rnd(a->speed_kmh, 2), "lateral_offset_m", rnd(a->lateral_offset_m, 3),
				  "group", a->group, "raw_peak_kn", rnd(a->raw_peak_kn, 2)));
	}
	json_t *groups = json_array();
	for (int g = 0; g < r->n_groups; g++) {
		const struct wim_group_record *gr = &r->groups[g];
		json_array_append_new(groups,
				      json_pack("{s:i,s:i,s:f,s:f}", "first_axle", gr->first_axle, "n_axles",
						gr->n_axles, "load_kn", rnd(gr->load_kn, 2), "limit_kn",
						rnd(gr->limit_kn, 1)));
	}
	json_t *lanes = json_array();
	for (int l = 0; l < 31; l++)
		if (r->lanes_mask & (1 << l))
			json_array_append_new(lanes, json_integer(l + 1));
	json_t *root =
		json_pack("{s:i,s:s,s:s,s:i,s:o,s:I,s:s,s:f,s:f,s:i,s:o,s:o,s:f,s:f,s:f,s:s,s:s,s:i,s:o,s:o,"
			  "s:b,s:s,s:s}",
			  "schema_version", r->schema_version, "record_id", r->record_id, "station",
			  r->station_id, "lane", r->lane, "lanes", lanes, "t_ns", (json_int_t)r->t_ns, "time",
			  wim_time_format_utc(r->t_ns, tbuf, sizeof(tbuf)), "speed_kmh", rnd(r->speed_kmh, 2),
			  "lateral_offset_m", rnd(r->lateral_offset_m, 3), "n_axles", r->n_axles, "axles",
			  axles, "groups", groups, "gvw_kn", rnd(r->gvw_kn, 2), "gvw_uncertainty_kn",
			  rnd(r->gvw_uncertainty_kn, 2), "length_m", rnd(r->length_m, 3), "class_tls",
			  r->class_tls, "class_tls5", r->class_tls5, "class_fhwa", r->class_fhwa, "flags",
			  names(r->flags, flag_names, WIM_ARRAY_SIZE(flag_names)), "overload",
			  names(r->overload, overload_names, WIM_ARRAY_SIZE(overload_names)), "valid",
			  r->valid, "method", r->method, "calibration_id", r->calibration_id);
	if (!root)
		return NULL;
	char *s = json_dumps(root, JSON_COMPACT | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(12));
	json_decref(root);
	return s;
}

static uint32_t parse_names(json_t *a, const char *const *tab, size_t n)
{
	uint32_t m = 0;
	for (size_t i = 0; json_is_array(a) && i < json_array_size(a); i++) {
		const char *s = json_string_value(json_array_get(a, i));
		for (size_t k = 0; s && k < n; k++)
			if (!strcmp(s, tab[k]))
				m |= 1u << k;
	}
	return m;
}

static double num(json_t *o, const char *k)
{
	return json_number_value(json_object_get(o, k));
}

static void str(json_t *o, const char *k, char *buf, size_t len)
{
	const char *s = json_string_value(json_object_get(o, k));
	snprintf(buf, len, "%s", s ? s : "");
}

int wim_record_from_json(const char *text, size_t len, struct wim_vehicle_record *r, struct wim_diag *d)
{
	json_error_t je;
	json_t *root = json_loadb(text, len, 0, &je);
	if (!root)
		return wim_diag_set(d, -EINVAL, NULL, 0, je.column, "record: %s", je.text);
	int ret = -EINVAL;
	json_t *axles = json_object_get(root, "axles");
	if (!json_is_integer(json_object_get(root, "schema_version")) || !json_is_array(axles) ||
	    json_array_size(axles) > WIM_RECORD_MAX_AXLES) {
		wim_diag_set(d, ret, NULL, 0, 0, "record: not a vehicle record");
		goto out;
	}
	memset(r, 0, sizeof(*r));
	r->schema_version = (int)json_integer_value(json_object_get(root, "schema_version"));
	str(root, "record_id", r->record_id, sizeof(r->record_id));
	str(root, "station", r->station_id, sizeof(r->station_id));
	r->lane = (int)json_integer_value(json_object_get(root, "lane"));
	json_t *lanes = json_object_get(root, "lanes");
	for (size_t i = 0; json_is_array(lanes) && i < json_array_size(lanes); i++) {
		json_int_t l = json_integer_value(json_array_get(lanes, i));
		if (l >= 1 && l <= 31)
			r->lanes_mask |= 1 << (l - 1);
	}
	r->t_ns = (int64_t)json_integer_value(json_object_get(root, "t_ns"));
	r->speed_kmh = num(root, "speed_kmh");
	r->lateral_offset_m = num(root, "lateral_offset_m");
	r->n_axles = (int)json_array_size(axles);
	for (int i = 0; i < r->n_axles; i++) {
		json_t *a = json_array_get(axles, (size_t)i);
		struct wim_axle_record *ax = &r->axles[i];
		ax->t_ns = (int64_t)json_integer_value(json_object_get(a, "t_ns"));
		ax->load_kn = num(a, "load_kn");
		ax->load_left_kn = num(a, "load_left_kn");
		ax->load_right_kn = num(a, "load_right_kn");
		ax->uncertainty_kn = num(a, "uncertainty_kn");
		ax->spacing_m = num(a, "spacing_m");
		ax->speed_kmh = num(a, "speed_kmh");
		ax->lateral_offset_m = num(a, "lateral_offset_m");
		ax->group = (int)json_integer_value(json_object_get(a, "group"));
		ax->raw_peak_kn = num(a, "raw_peak_kn");
	}
	json_t *groups = json_object_get(root, "groups");
	for (size_t g = 0; json_is_array(groups) && g < json_array_size(groups) && g < WIM_RECORD_MAX_GROUPS;
	     g++) {
		json_t *go = json_array_get(groups, g);
		struct wim_group_record *gr = &r->groups[r->n_groups++];
		gr->first_axle = (int)json_integer_value(json_object_get(go, "first_axle"));
		gr->n_axles = (int)json_integer_value(json_object_get(go, "n_axles"));
		gr->load_kn = num(go, "load_kn");
		gr->limit_kn = num(go, "limit_kn");
	}
	r->gvw_kn = num(root, "gvw_kn");
	r->gvw_uncertainty_kn = num(root, "gvw_uncertainty_kn");
	r->length_m = num(root, "length_m");
	str(root, "class_tls", r->class_tls, sizeof(r->class_tls));
	str(root, "class_tls5", r->class_tls5, sizeof(r->class_tls5));
	r->class_fhwa = (int)json_integer_value(json_object_get(root, "class_fhwa"));
	r->flags = parse_names(json_object_get(root, "flags"), flag_names, WIM_ARRAY_SIZE(flag_names));
	r->overload = parse_names(json_object_get(root, "overload"), overload_names,
				  WIM_ARRAY_SIZE(overload_names));
	r->valid = json_is_true(json_object_get(root, "valid"));
	str(root, "method", r->method, sizeof(r->method));
	str(root, "calibration_id", r->calibration_id, sizeof(r->calibration_id));
	ret = 0;
out:
	json_decref(root);
	return ret;
}
