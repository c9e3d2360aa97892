/* truth.c: the ground-truth JSON line of a simulated passage (schema wim-truth/1). */
#include "wim/sim/truth.h"

#include <jansson.h>
#include <stdlib.h>
#include <string.h>

char *wim_truth_to_json(const struct wim_truth_vehicle *t)
{
	char tbuf[40];
	json_t *axles = json_array();
	for (int i = 0; i < t->n_axles; i++) {
		const struct wim_truth_axle *a = &t->axles[i];
		json_t *ax = json_pack("{s:f,s:f,s:I,s:f,s:f,s:f,s:f,s:f,s:i,s:f,s:f,s:f,s:i,s:f,s:f}",
				       "position_m", a->position_m, "spacing_m", a->spacing_m, "t_ns",
				       (json_int_t)a->t_ns, "static_kn", a->static_kn, "static_left_kn",
				       a->static_left_kn, "static_right_kn", a->static_right_kn, "y_left_m",
				       a->y_left_m, "y_right_m", a->y_right_m, "tyres_per_side",
				       a->tyres_per_side, "mean_kn", a->mean_kn, "mean_left_kn",
				       a->mean_left_kn, "mean_right_kn", a->mean_right_kn, "samples_on_joint",
				       a->samples_on_joint, "speed_moments_kmh", a->speed_moments_kmh,
				       "speed_centroid_kmh", a->speed_centroid_kmh);
		json_array_append_new(axles, ax);
	}
	json_t *lanes = json_array();
	for (int l = 0; l < 31; l++)
		if (t->lanes_mask & (1 << l))
			json_array_append_new(lanes, json_integer(l + 1));
	json_t *root =
		json_pack("{s:s,s:I,s:s,s:i,s:o,s:b,s:I,s:s,s:f,s:f,s:f,s:f,s:s,s:s,s:i,s:f,s:f,s:f,s:i,s:o}",
			  "schema", WIM_TRUTH_SCHEMA, "id", (json_int_t)t->id, "vehicle", t->vehicle, "lane",
			  t->lane, "lanes", lanes, "straddling", t->straddling, "t_ns", (json_int_t)t->t_ns,
			  "time", wim_time_format_utc(t->t_ns, tbuf, sizeof(tbuf)), "speed_kmh", t->speed_kmh,
			  "accel_mps2", t->accel_mps2, "lateral_offset_m", t->lateral_offset_m, "y_center_m",
			  t->y_center_m, "class_tls", t->class_tls, "class_tls5", t->class_tls5, "class_fhwa",
			  t->class_fhwa, "gvw_kn", t->gvw_kn, "length_m", t->length_m, "overall_length_m",
			  t->overall_length_m, "n_axles", t->n_axles, "axles", axles);
	if (!root)
		return NULL;
	char *s = json_dumps(root, JSON_COMPACT | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(9));
	json_decref(root);
	return s;
}

static double num(json_t *o, const char *k)
{
	return json_number_value(json_object_get(o, k));
}

int wim_truth_from_json(const char *line, size_t len, struct wim_truth_vehicle *t, struct wim_diag *d)
{
	json_error_t je;
	json_t *root = json_loadb(line, len, 0, &je);
	if (!root)
		return wim_diag_set(d, -EINVAL, NULL, 0, je.column, "truth: %s", je.text);
	int r = -EINVAL;
	json_t *schema = json_object_get(root, "schema");
	json_t *axles = json_object_get(root, "axles");
	if (!json_is_string(schema) || strcmp(json_string_value(schema), WIM_TRUTH_SCHEMA) ||
	    !json_is_array(axles) || json_array_size(axles) < 1 ||
	    json_array_size(axles) > WIM_VEH_MAX_AXLES) {
		wim_diag_set(d, r, NULL, 0, 0, "truth: not a %s record", WIM_TRUTH_SCHEMA);
		goto out;
	}
	memset(t, 0, sizeof(*t));
	t->id = (uint32_t)json_integer_value(json_object_get(root, "id"));
	json_t *v = json_object_get(root, "vehicle");
	snprintf(t->vehicle, sizeof(t->vehicle), "%s", json_is_string(v) ? json_string_value(v) : "");
	t->lane = (int)json_integer_value(json_object_get(root, "lane"));
	json_t *lanes = json_object_get(root, "lanes");
	for (size_t i = 0; json_is_array(lanes) && i < json_array_size(lanes); i++) {
		json_int_t l = json_integer_value(json_array_get(lanes, i));
		if (l >= 1 && l <= 31)
			t->lanes_mask |= 1 << (l - 1);
	}
	t->straddling = json_is_true(json_object_get(root, "straddling"));
	t->t_ns = (int64_t)json_integer_value(json_object_get(root, "t_ns"));
	t->speed_kmh = num(root, "speed_kmh");
	t->accel_mps2 = num(root, "accel_mps2");
	t->lateral_offset_m = num(root, "lateral_offset_m");
	t->y_center_m = num(root, "y_center_m");
	json_t *c = json_object_get(root, "class_tls");
	snprintf(t->class_tls, sizeof(t->class_tls), "%s", json_is_string(c) ? json_string_value(c) : "");
	c = json_object_get(root, "class_tls5");
	snprintf(t->class_tls5, sizeof(t->class_tls5), "%s", json_is_string(c) ? json_string_value(c) : "");
	t->class_fhwa = (int)json_integer_value(json_object_get(root, "class_fhwa"));
	t->gvw_kn = num(root, "gvw_kn");
	t->length_m = num(root, "length_m");
	t->overall_length_m = num(root, "overall_length_m");
	t->n_axles = (int)json_array_size(axles);
	for (int i = 0; i < t->n_axles; i++) {
		json_t *a = json_array_get(axles, (size_t)i);
		struct wim_truth_axle *ax = &t->axles[i];
		ax->position_m = num(a, "position_m");
		ax->spacing_m = num(a, "spacing_m");
		ax->t_ns = (int64_t)json_integer_value(json_object_get(a, "t_ns"));
		ax->static_kn = num(a, "static_kn");
		ax->static_left_kn = num(a, "static_left_kn");
		ax->static_right_kn = num(a, "static_right_kn");
		ax->y_left_m = num(a, "y_left_m");
		ax->y_right_m = num(a, "y_right_m");
		ax->tyres_per_side = (int)json_integer_value(json_object_get(a, "tyres_per_side"));
		ax->mean_kn = num(a, "mean_kn");
		ax->mean_left_kn = num(a, "mean_left_kn");
		ax->mean_right_kn = num(a, "mean_right_kn");
		ax->samples_on_joint = (int)json_integer_value(json_object_get(a, "samples_on_joint"));
		ax->speed_moments_kmh = num(a, "speed_moments_kmh"); /* absent in older files: 0 */
		ax->speed_centroid_kmh = num(a, "speed_centroid_kmh"); /* likewise */
	}
	r = 0;
out:
	json_decref(root);
	return r;
}
