/* wim-accuracy: the accuracy of wim-process records against the virtual test rig's ground
 * truth (lib/accuracy.c): detection and assembly counts, load errors against the instantaneous
 * tyre force and the static load per speed band with the dynamic-load floor beside them,
 * COST 323 classes, speed, spacing, offset and class confusion; a baseline side by side. */
#include <errno.h>
#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wim/accuracy.h"
#include "wim_build_config.h"

#define EXIT_USAGE 2

static const char usage[] =
	"usage: wim-accuracy --truth TRUTH.jsonl --records RECORDS.jsonl [--baseline RECORDS.jsonl]\n"
	"                    [--bands 5,30,60,90,130] [--plan r1|r2|R1|R2] [--env I|II|III] [--initial]\n"
	"                    [--floor FLOOR.json] [--json OUT.json] [--csv-errors FILE.csv] [--valid-only]\n"
	"                    [--match-window S] [--label NAME] [--baseline-label NAME] [--problems "
	"FILE.csv]\n"
	"                    [--quiet]\n"
	"  matches records to ground truth and prints per speed band and overall: detection and\n"
	"  assembly counts, axle-load errors against the instantaneous tyre force and the static load\n"
	"  (with the dynamic-load floor), COST 323 classes, speed, spacing, lateral offset, classes;\n"
	"  --problems lists every passage not assembled correctly and every ghost or fragment record\n";

struct dataset {
	const char *path, *label;
	struct wim_vehicle_record *rec;
	int n;
	char method[16], calibration_id[64];
	struct wim_acc_report *rep;
};

static int usage_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

static int usage_error(const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	fputs("wim-accuracy: ", stderr);
	vfprintf(stderr, fmt, ap);
	va_end(ap);
	fputc('\n', stderr);
	fputs(usage, stderr);
	return EXIT_USAGE;
}

/* a JSON-lines file through wim_jsonl_read; -1 with a message */
static int read_jsonl(const char *path, size_t elem,
		      int (*parse)(const char *, size_t, void *, struct wim_diag *), void **ret, int *ret_n)
{
	struct wim_diag d = { 0 };
	char msg[1024];
	if (wim_jsonl_read(path, elem, parse, ret, ret_n, &d)) {
		fprintf(stderr, "wim-accuracy: %s\n", wim_diag_format(&d, msg, sizeof(msg)));
		return -1;
	}
	return 0;
}

static int parse_truth(const char *s, size_t len, void *slot, struct wim_diag *d)
{
	return wim_truth_from_json(s, len, slot, d);
}

static int parse_record(const char *s, size_t len, void *slot, struct wim_diag *d)
{
	return wim_record_from_json(s, len, slot, d);
}

static char *read_file(const char *path, size_t *ret_len)
{
	FILE *f = fopen(path, "rb");
	if (!f)
		return NULL;
	size_t cap = 4096, n = 0;
	char *buf = malloc(cap);
	while (buf) {
		size_t got = fread(buf + n, 1, cap - n, f);
		n += got;
		if (n < cap)
			break;
		char *nb = realloc(buf, cap *= 2);
		if (!nb) {
			free(buf);
			buf = NULL;
		}
		buf = nb;
	}
	int err = ferror(f);
	fclose(f);
	if (err) {
		free(buf);
		return NULL;
	}
	*ret_len = n;
	return buf;
}

/* ---- text tables ---- */

static const char *band_name(const struct wim_acc_band *b, char *buf, size_t len)
{
	if (b->lo_kmh == 0 && isinf(b->hi_kmh))
		snprintf(buf, len, "all");
	else if (isinf(b->hi_kmh))
		snprintf(buf, len, ">%g", b->lo_kmh);
	else
		snprintf(buf, len, "%g-%g", b->lo_kmh, b->hi_kmh);
	return buf;
}

static const struct wim_acc_band *band_at(const struct wim_acc_report *r, int b)
{
	return b < r->n_bands ? &r->bands[b] : &r->overall;
}

static void num(double v, int width, int prec)
{
	if (isnan(v))
		printf(" %*s", width, "-");
	else
		printf(" %*.*f", width, prec, v);
}

static void pct(double frac, int width)
{
	if (isnan(frac))
		printf(" %*s", width, "-");
	else
		printf(" %*.1f%%", width - 1, 100 * frac);
}

static void print_header(const struct dataset *ds, int n_ds, const char *cols, int width)
{
	printf("%-9s", "band");
	for (int k = 0; k < n_ds; k++) {
		printf(" |");
		int pad = width - (int)strlen(ds[k].label);
		printf(" %s%*s", ds[k].label, pad > 0 ? pad - 1 : 0, "");
	}
	printf("\n%-9s", "km/h");
	for (int k = 0; k < n_ds; k++)
		printf(" |%s", cols);
	printf("\n");
}

/* n, mean, sd, p95 |e|, within; against static also the floor's sd, its road part and the sd
 * of a perfect joint, which reads the instantaneous force (quantity ideal; -1: none) */
static void print_load_table(const struct dataset *ds, int n_ds, int q, const char *title, bool floor,
			     int ideal)
{
	printf("\n%s\n", title);
	char cols[96];
	snprintf(cols, sizeof(cols), "     n   mean     sd p95|e| within%s%s", floor ? "  floor   road" : "",
		 ideal >= 0 ? "  ideal" : "");
	print_header(ds, n_ds, cols, (int)strlen(cols));
	for (int b = 0; b <= ds[0].rep->n_bands; b++) {
		char nb[32];
		printf("%-9s", band_name(band_at(ds[0].rep, b), nb, sizeof(nb)));
		for (int k = 0; k < n_ds; k++) {
			const struct wim_acc_stat *s = &band_at(ds[k].rep, b)->q[q];
			printf(" |");
			printf(" %5d", s->n);
			num(s->mean, 6, 2);
			num(s->sd, 6, 2);
			num(s->p95_abs, 6, 2);
			pct(s->within, 6);
			if (floor) {
				num(s->floor_sd, 6, 2);
				num(s->floor_road_sd, 6, 2);
			}
			if (ideal >= 0)
				num(band_at(ds[k].rep, b)->q[ideal].sd, 6, 2);
		}
		printf("\n");
	}
}

static void print_cost_table(const struct dataset *ds, int n_ds, bool have_floor)
{
	printf("\nCOST 323 classes against static loads (class, δ_min %%%s)\n",
	       have_floor ? "; [the dynamic-load floor's class and δ: road and joint profile]" : "");
	for (int k = 0; k < n_ds; k++) {
		printf("%s:\n%-9s", ds[k].label, "band");
		for (int c = 0; c < WIM_COST_N_CRITERIA; c++)
			printf(" %-*s", c <= WIM_COST_AXLE_OF_GROUP && have_floor ? 28 : 15,
			       wim_cost_criterion_name((enum wim_cost_criterion)c));
		printf("\n");
		for (int b = 0; b <= ds[k].rep->n_bands; b++) {
			const struct wim_acc_band *bb = band_at(ds[k].rep, b);
			char nb[32], cell[64];
			printf("%-9s", band_name(bb, nb, sizeof(nb)));
			for (int c = 0; c < WIM_COST_N_CRITERIA; c++) {
				const struct wim_cost_result *r = &bb->cost[c], *f = &bb->cost_floor[c];
				int n = snprintf(cell, sizeof(cell), "%s %.1f", wim_cost_class_name(r->cls),
						 r->delta_min_pct);
				if (r->cls < 0)
					n = snprintf(cell, sizeof(cell), "n/a (n=%d)", r->n);
				if (c <= WIM_COST_AXLE_OF_GROUP && have_floor && n > 0 &&
				    (size_t)n < sizeof(cell)) {
					if (f->cls >= 0)
						snprintf(cell + n, sizeof(cell) - (size_t)n, " [%s %.1f]",
							 wim_cost_class_name(f->cls), f->delta_min_pct);
					else
						snprintf(cell + n, sizeof(cell) - (size_t)n, " [-]");
				}
				printf(" %-*s", c <= WIM_COST_AXLE_OF_GROUP && have_floor ? 28 : 15, cell);
			}
			printf("\n");
		}
	}
}

static void print_counts(const struct dataset *ds, int n_ds)
{
	printf("\nDetection and assembly");
	for (int k = 0; k < n_ds; k++)
		printf(" | %-22s", ds[k].label);
	printf("\n");
#define ROW(name, expr_num, expr_den)                                                                        \
	do {                                                                                                 \
		printf("%-22s", name);                                                                       \
		for (int k = 0; k < n_ds; k++) {                                                             \
			const struct wim_acc_report *r = ds[k].rep;                                          \
			const struct wim_acc_match_counts *c = &r->counts;                                   \
			(void)c;                                                                             \
			double den = (expr_den);                                                             \
			char cell[48];                                                                       \
			if (den > 0)                                                                         \
				snprintf(cell, sizeof(cell), "%d/%d (%.2f%%)", (int)(expr_num), (int)den,    \
					 100.0 * (expr_num) / den);                                          \
			else                                                                                 \
				snprintf(cell, sizeof(cell), "%d", (int)(expr_num));                         \
			printf(" | %-22s", cell);                                                            \
		}                                                                                            \
		printf("\n");                                                                                \
	} while (0)
	ROW("passages", r->truth_vehicles, 0);
	ROW("records", r->records, 0);
	ROW("axles detected", c->axles_detected, c->truth_axles);
	ROW("ghost axles", c->ghost_axles, c->record_axles);
	ROW("vehicles matched", c->matched, r->truth_vehicles);
	ROW("assembled correctly", c->ok, r->truth_vehicles);
	ROW("missed", c->missed, 0);
	ROW("split", c->split, 0);
	ROW("merged (records)", c->merged_records, 0);
	ROW("merged (passages)", c->merged_truths, 0);
	ROW("wrong axle count", c->axle_mismatch, 0);
	ROW("unmatched", c->unmatched, 0);
	ROW("ghost records", c->ghosts, r->records);
	ROW("straddlers correct", c->straddling_ok, c->straddling);
	ROW("valid records", r->valid_records, r->records);
	ROW("flagged records", r->flagged_records, r->records);
	ROW("TLS 8+1 correct", c->class_ok, c->matched);
	ROW("heavy: TLS correct", c->heavy_class_ok, c->heavy);
#undef ROW
}

static void print_kinematics(const struct dataset *ds, int n_ds)
{
	static const struct {
		int q;
		const char *title;
		int prec;
	} t[] = {
		{ WIM_ACC_SPEED, "Speed error (%, within ±1 %)", 2 },
		{ WIM_ACC_MOMENTS_SPEED,
		  "Speed from the moments of the loads the tyres apply to the lamellae (the measuring "
		  "principle with the joint's dynamics removed exactly, uncalibrated: the truth's "
		  "speed_moments_kmh; %, within ±1 %)",
		  2 },
		{ WIM_ACC_CENTROID_SPEED,
		  "Speed from the centroid of the loads the tyres apply to the lamellae (its passages over "
		  "the gap centres, the joint's dynamics removed exactly: the truth's speed_centroid_kmh; "
		  "%, within ±1 %)",
		  2 },
		{ WIM_ACC_SPACING, "Axle spacing error (%, within ±2 %)", 2 },
		{ WIM_ACC_OFFSET,
		  "Lateral offset error per axle (m, against the centroid of the tyre forces; within ±0.05 "
		  "m)",
		  3 },
	};
	for (size_t i = 0; i < WIM_ARRAY_SIZE(t); i++) {
		if ((t[i].q == WIM_ACC_MOMENTS_SPEED || t[i].q == WIM_ACC_CENTROID_SPEED) &&
		    ds[0].rep->overall.q[t[i].q].n == 0)
			continue; /* a truth file without speed_moments_kmh or speed_centroid_kmh */
		printf("\n%s\n", t[i].title);
		const char *cols = "     n    mean      sd  p95|e| within";
		print_header(ds, n_ds, cols, (int)strlen(cols));
		for (int b = 0; b <= ds[0].rep->n_bands; b++) {
			char nb[32];
			printf("%-9s", band_name(band_at(ds[0].rep, b), nb, sizeof(nb)));
			for (int k = 0; k < n_ds; k++) {
				const struct wim_acc_stat *s = &band_at(ds[k].rep, b)->q[t[i].q];
				printf(" | %5d", s->n);
				num(s->mean, 7, t[i].prec + 1);
				num(s->sd, 7, t[i].prec + 1);
				num(s->p95_abs, 7, t[i].prec + 1);
				pct(s->within, 6);
			}
			printf("\n");
		}
	}
}

static void print_confusion(const struct dataset *d)
{
	printf("\nTLS 8+1 classes, %s (rows: true class, columns: reported; '-': no record)\n", d->label);
	printf("%-11s", "");
	for (int c = 0; c < WIM_ACC_N_TLS; c++)
		printf(" %6.6s", wim_acc_tls_classes[c]);
	printf(" %6s\n", "-");
	for (int r = 0; r < WIM_ACC_N_TLS; r++) {
		int any = 0;
		for (int c = 0; c <= WIM_ACC_N_TLS; c++)
			any |= d->rep->confusion[r][c];
		if (!any)
			continue;
		printf("%-11s", wim_acc_tls_classes[r]);
		for (int c = 0; c <= WIM_ACC_N_TLS; c++)
			printf(" %6d", d->rep->confusion[r][c]);
		printf("\n");
	}
}

/* ---- JSON ---- */

static json_t *jnum(double v)
{
	return isfinite(v) ? json_real(v) : json_null();
}

static json_t *stat_json(const struct wim_acc_stat *s)
{
	return json_pack("{s:i,s:o,s:o,s:o,s:o,s:o,s:o,s:o,s:o,s:i}", "n", s->n, "mean", jnum(s->mean), "sd",
			 jnum(s->sd), "p95_abs", jnum(s->p95_abs), "within", jnum(s->within), "floor_sd",
			 jnum(s->floor_sd), "floor_road_sd", jnum(s->floor_road_sd), "floor_joint_sd",
			 jnum(s->floor_joint_sd), "floor_joint_mean", jnum(s->floor_joint_mean), "n_floor",
			 s->n_floor);
}

static json_t *cost_json(const struct wim_cost_result *c)
{
	return json_pack("{s:i,s:o,s:o,s:o,s:o,s:o,s:s,s:o}", "n", c->n, "mean_pct", jnum(c->mean_pct),
			 "sd_pct", jnum(c->sd_pct), "pi0", jnum(c->pi0), "delta_min_pct",
			 jnum(c->delta_min_pct), "d", jnum(c->d), "class", wim_cost_class_name(c->cls),
			 "pi_at_class", jnum(c->pi_at_class));
}

static const char *const cost_keys[WIM_COST_N_CRITERIA] = { "gross",	     "group", "single",
							    "axle_of_group", "speed", "spacing" };

static json_t *band_json(const struct wim_acc_band *b)
{
	json_t *q = json_object(), *c = json_object(), *cf = json_object(), *ci = json_object(),
	       *cr = json_object();
	for (int i = 0; i < WIM_ACC_N_QUANTITIES; i++)
		json_object_set_new(q, wim_acc_quantity_name((enum wim_acc_quantity)i), stat_json(&b->q[i]));
	for (int i = 0; i < WIM_COST_N_CRITERIA; i++) {
		json_object_set_new(c, cost_keys[i], cost_json(&b->cost[i]));
		json_object_set_new(cf, cost_keys[i], cost_json(&b->cost_floor[i]));
		json_object_set_new(cr, cost_keys[i], cost_json(&b->cost_floor_road[i]));
		json_object_set_new(ci, cost_keys[i], cost_json(&b->cost_ideal[i]));
	}
	return json_pack("{s:o,s:o,s:i,s:i,s:i,s:i,s:o,s:o,s:o,s:o,s:o}", "lo_kmh", jnum(b->lo_kmh), "hi_kmh",
			 jnum(b->hi_kmh), "vehicles", b->vehicles, "axles", b->axles, "matched", b->matched,
			 "assembled_ok", b->assembled_ok, "q", q, "cost", c, "cost_floor", cf,
			 "cost_floor_road", cr, "cost_ideal", ci);
}

static json_t *report_json(const struct dataset *d)
{
	const struct wim_acc_report *r = d->rep;
	const struct wim_acc_match_counts *c = &r->counts;
	json_t *counts = json_object();
#define C(k) json_object_set_new(counts, #k, json_integer(c->k))
	C(matched);
	C(ok);
	C(missed);
	C(split);
	C(merged_records);
	C(merged_truths);
	C(axle_mismatch);
	C(unmatched);
	C(ghosts);
	C(truth_axles);
	C(axles_detected);
	C(record_axles);
	C(ghost_axles);
	C(straddling);
	C(straddling_ok);
	C(heavy);
	C(heavy_class_ok);
	C(class_ok);
	C(offset_skipped);
#undef C
	json_t *bands = json_array();
	for (int b = 0; b < r->n_bands; b++)
		json_array_append_new(bands, band_json(&r->bands[b]));
	json_t *cls = json_array(), *mat = json_array();
	for (int i = 0; i < WIM_ACC_N_TLS; i++) {
		json_array_append_new(cls, json_string(wim_acc_tls_classes[i]));
		json_t *row = json_array();
		for (int k = 0; k <= WIM_ACC_N_TLS; k++)
			json_array_append_new(row, json_integer(r->confusion[i][k]));
		json_array_append_new(mat, row);
	}
	return json_pack("{s:s,s:s,s:s,s:s,s:i,s:i,s:i,s:i,s:o,s:o,s:o,s:{s:o,s:o}}", "label", d->label,
			 "file", d->path, "method", d->method, "calibration_id", d->calibration_id,
			 "truth_vehicles", r->truth_vehicles, "records", r->records, "valid_records",
			 r->valid_records, "flagged_records", r->flagged_records, "counts", counts, "bands",
			 bands, "overall", band_json(&r->overall), "confusion", "classes", cls, "matrix",
			 mat);
}

static int write_json(const char *path, const char *truth_path, const struct wim_acc_options *o,
		      const char *floor_path, const struct wim_acc_floor *fl, const struct dataset *ds,
		      int n_ds)
{
	static const char *const plans[] = { "r1", "r2", "R1", "R2" }, *const envs[] = { "I", "II", "III" };
	json_t *bands = json_array();
	for (int b = 0; b < o->n_bands; b++)
		json_array_append_new(bands, json_real(o->band_lo_kmh[b]));
	json_t *res = json_array();
	for (int k = 0; k < n_ds; k++)
		json_array_append_new(res, report_json(&ds[k]));
	json_t *root = json_pack(
		"{s:s,s:s,s:s,s:{s:o,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:s,s:s,s:b,s:b},s:o,s:o,s:o}",
		"schema", "wim-accuracy/1", "version", WIM_VERSION, "truth", truth_path, "options",
		"bands_lo_kmh", bands, "match_window_s", o->match_window_s, "axle_window_s", o->axle_window_s,
		"min_load_kn", o->min_load_kn, "within_load_rel", o->within_load_rel, "within_speed_rel",
		o->within_speed_rel, "within_spacing_rel", o->within_spacing_rel, "within_offset_m",
		o->within_offset_m, "cost_min_gross_kn", o->cost_min_gross_kn, "cost_min_axle_kn",
		o->cost_min_axle_kn, "group_spacing_m", o->group_spacing_m, "plan", plans[o->plan], "env",
		envs[o->env - 1], "initial_verification", o->initial_verification, "valid_only",
		o->valid_only, "floor", floor_path ? json_string(floor_path) : json_null(),
		"floor_road_class", fl ? json_string(fl->road_class) : json_null(), "results", res);
	if (!root) {
		fprintf(stderr, "wim-accuracy: cannot build the JSON report\n");
		return -1;
	}
	int e = json_dump_file(root, path, JSON_INDENT(1) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(8));
	json_decref(root);
	if (e) {
		fprintf(stderr, "wim-accuracy: %s: cannot write\n", path);
		return -1;
	}
	return 0;
}

/* ---- CSV of every error ---- */

struct csv_ctx {
	FILE *f;
	const char *label;
};

static void csv_num(FILE *f, double v, int prec)
{
	if (isfinite(v))
		fprintf(f, ",%.*f", prec, v);
	else
		fputs(",", f);
}

static void csv_error(void *ctx, const struct wim_acc_error *e)
{
	struct csv_ctx *c = ctx;
	fprintf(c->f, "%s,%u,%s,%s,%d,%s,%d,%d,%d,%d", c->label, e->truth_id, e->vehicle, e->class_tls,
		e->lane, e->kind, e->axle, e->n_axles, e->group_size, e->valid);
	csv_num(c->f, e->speed_kmh, 3);
	csv_num(c->f, e->static_kn, 3);
	csv_num(c->f, e->inst_kn, 3);
	csv_num(c->f, e->load_kn, 3);
	csv_num(c->f, e->raw_peak_kn, 3);
	csv_num(c->f, e->err_inst_pct, 4);
	csv_num(c->f, e->err_static_pct, 4);
	csv_num(c->f, e->floor_rel, 5);
	fputc('\n', c->f);
}

/* Passages that were not assembled correctly and records that belong to no passage or only
 * to part of one: where to look when the counts are off. */
static int write_problems(const char *path, const struct wim_truth_vehicle *truth, int n_truth,
			  const struct dataset *ds, int n_ds, const struct wim_acc_options *o)
{
	FILE *f = fopen(path, "w");
	if (!f) {
		fprintf(stderr, "wim-accuracy: %s: %s\n", path, strerror(errno));
		return -1;
	}
	fputs("method,what,status,truth_id,vehicle,lane,speed_kmh,n_axles_true,axles_detected,record_id,"
	      "record_n_axles,record_speed_kmh,record_flags\n",
	      f);
	int rc = 0;
	for (int k = 0; k < n_ds && !rc; k++) {
		struct wim_acc_match m;
		int e = wim_acc_match_run(truth, n_truth, ds[k].rec, ds[k].n, o, &m);
		if (e) {
			fprintf(stderr, "wim-accuracy: matching failed: %s\n", strerror(-e));
			rc = -1;
			break;
		}
		char fl[256];
		for (int i = 0; i < n_truth; i++) {
			if (m.truth_status[i] == WIM_ACC_T_OK)
				continue;
			const struct wim_truth_vehicle *t = &truth[i];
			int j = m.truth_record[i];
			const struct wim_vehicle_record *r = j >= 0 ? &ds[k].rec[j] : NULL;
			fprintf(f, "%s,passage,%s,%u,%s,%d,%.2f,%d,%d,%s,%d,%.2f,\"%s\"\n", ds[k].label,
				wim_acc_truth_status_str((enum wim_acc_truth_status)m.truth_status[i]), t->id,
				t->vehicle, t->lane, t->speed_kmh, t->n_axles, m.truth_axles_detected[i],
				r ? r->record_id : "", r ? r->n_axles : 0, r ? r->speed_kmh : 0,
				r ? wim_record_flags_str(r->flags, fl, sizeof(fl)) : "");
		}
		for (int j = 0; j < ds[k].n; j++) {
			if (m.record_status[j] == WIM_ACC_R_MATCHED)
				continue;
			const struct wim_vehicle_record *r = &ds[k].rec[j];
			fprintf(f, "%s,record,%s,,,%d,,,,%s,%d,%.2f,\"%s\"\n", ds[k].label,
				m.record_status[j] == WIM_ACC_R_GHOST ? "ghost" : "fragment", r->lane,
				r->record_id, r->n_axles, r->speed_kmh,
				wim_record_flags_str(r->flags, fl, sizeof(fl)));
		}
		wim_acc_match_free(&m);
	}
	if (fclose(f) && !rc) {
		fprintf(stderr, "wim-accuracy: %s: write error\n", path);
		rc = -1;
	}
	return rc;
}

static double parse_pos(const char *s, int *ok)
{
	char *end;
	double v = strtod(s, &end);
	*ok = *end == 0 && v > 0 && isfinite(v);
	return v;
}

int main(int argc, char **argv)
{
	const char *truth_path = NULL, *json_path = NULL, *csv_path = NULL, *floor_path = NULL,
		   *problems = NULL;
	struct dataset ds[2] = { { .label = "records" }, { .label = "baseline" } };
	int n_ds = 1, quiet = 0, ok;
	struct wim_acc_options o;
	wim_acc_options_default(&o);
	static const struct option opts[] = {
		{ "truth", required_argument, 0, 't' },
		{ "records", required_argument, 0, 'r' },
		{ "baseline", required_argument, 0, 'b' },
		{ "bands", required_argument, 0, 'B' },
		{ "plan", required_argument, 0, 'p' },
		{ "env", required_argument, 0, 'e' },
		{ "initial", no_argument, 0, 'i' },
		{ "json", required_argument, 0, 'j' },
		{ "csv-errors", required_argument, 0, 'c' },
		{ "floor", required_argument, 0, 'f' },
		{ "valid-only", no_argument, 0, 'v' },
		{ "match-window", required_argument, 0, 'w' },
		{ "label", required_argument, 0, 'l' },
		{ "baseline-label", required_argument, 0, 'L' },
		{ "quiet", no_argument, 0, 'q' },
		{ "help", no_argument, 0, 'h' },
		{ "version", no_argument, 0, 'V' },
		{ "problems", required_argument, 0, 'P' },
		{ 0, 0, 0, 0 },
	};
	int opt;
	while ((opt = getopt_long(argc, argv, "t:r:b:qh", opts, NULL)) != -1) {
		switch (opt) {
		case 't':
			truth_path = optarg;
			break;
		case 'r':
			ds[0].path = optarg;
			break;
		case 'b':
			ds[1].path = optarg;
			n_ds = 2;
			break;
		case 'B':
			if (wim_acc_parse_bands(optarg, &o))
				return usage_error(
					"--bands needs increasing speeds in km/h, e.g. 5,30,60 (got '%s')",
					optarg);
			break;
		case 'p':
			if (wim_cost_plan_parse(optarg, &o.plan))
				return usage_error("--plan is r1, r2, R1 or R2 (got '%s')", optarg);
			break;
		case 'e':
			if (wim_cost_env_parse(optarg, &o.env))
				return usage_error("--env is I, II or III (got '%s')", optarg);
			break;
		case 'i':
			o.initial_verification = true;
			break;
		case 'j':
			json_path = optarg;
			break;
		case 'c':
			csv_path = optarg;
			break;
		case 'f':
			floor_path = optarg;
			break;
		case 'v':
			o.valid_only = true;
			break;
		case 'w':
			o.match_window_s = parse_pos(optarg, &ok);
			if (!ok)
				return usage_error("--match-window needs seconds > 0 (got '%s')", optarg);
			break;
		case 'l':
			ds[0].label = optarg;
			break;
		case 'L':
			ds[1].label = optarg;
			break;
		case 'q':
			quiet = 1;
			break;
		case 'P':
			problems = optarg;
			break;
		case 'h':
			fputs(usage, stdout);
			return 0;
		case 'V':
			printf("wim-accuracy %s\n", WIM_VERSION);
			return 0;
		default:
			fputs(usage, stderr);
			return EXIT_USAGE;
		}
	}
	if (optind != argc)
		return usage_error("unexpected argument '%s'", argv[optind]);
	if (!truth_path || !ds[0].path)
		return usage_error("%s", "--truth and --records are required");

	int ret = 1;
	struct wim_truth_vehicle *truth = NULL;
	int n_truth = 0;
	struct wim_acc_floor floor = { 0 }, *fl = NULL;
	FILE *csv = NULL;
	if (read_jsonl(truth_path, sizeof(*truth), parse_truth, (void **)&truth, &n_truth))
		goto out;
	for (int k = 0; k < n_ds; k++) {
		if (read_jsonl(ds[k].path, sizeof(*ds[k].rec), parse_record, (void **)&ds[k].rec, &ds[k].n))
			goto out;
		if (ds[k].n) {
			snprintf(ds[k].method, sizeof(ds[k].method), "%s", ds[k].rec[0].method);
			snprintf(ds[k].calibration_id, sizeof(ds[k].calibration_id), "%s",
				 ds[k].rec[0].calibration_id);
		}
		if (!(ds[k].rep = calloc(1, sizeof(*ds[k].rep)))) {
			fprintf(stderr, "wim-accuracy: out of memory\n");
			goto out;
		}
	}
	if (floor_path) {
		size_t len;
		char *text = read_file(floor_path, &len);
		struct wim_diag d = { 0 };
		if (!text) {
			fprintf(stderr, "wim-accuracy: %s: %s\n", floor_path, strerror(errno));
			goto out;
		}
		int e = wim_acc_floor_from_json(text, len, &floor, &d);
		free(text);
		if (e) {
			fprintf(stderr, "wim-accuracy: %s:%d:%d: %s\n", floor_path, d.line, d.column, d.msg);
			goto out;
		}
		fl = &floor;
	}
	if (csv_path) {
		if (!(csv = fopen(csv_path, "w"))) {
			fprintf(stderr, "wim-accuracy: %s: %s\n", csv_path, strerror(errno));
			goto out;
		}
		fputs("method,truth_id,vehicle,class_tls,lane,kind,axle,n_axles,group_size,valid,speed_kmh,"
		      "static_kn,"
		      "inst_kn,load_kn,raw_peak_kn,err_inst_pct,err_static_pct,floor_rel\n",
		      csv);
	}
	for (int k = 0; k < n_ds; k++) {
		struct csv_ctx cc = { csv, ds[k].label };
		struct wim_acc_error_sink sink = { &cc, csv_error };
		int e = wim_acc_evaluate(truth, n_truth, ds[k].rec, ds[k].n, &o, fl, csv ? &sink : NULL,
					 ds[k].rep);
		if (e) {
			fprintf(stderr, "wim-accuracy: evaluation failed: %s\n", strerror(-e));
			goto out;
		}
	}
	if (!quiet) {
		printf("wim-accuracy: %s: %d passages\n", truth_path, n_truth);
		for (int k = 0; k < n_ds; k++)
			printf("  %s: %s: %d records, method %s, calibration %s\n", ds[k].label, ds[k].path,
			       ds[k].n, ds[k].method[0] ? ds[k].method : "?",
			       ds[k].calibration_id[0] ? ds[k].calibration_id : "?");
		printf("  COST 323 plan %s, environment %s%s; floor: %s\n",
		       (const char *[]){ "r1", "r2", "R1", "R2" }[o.plan],
		       (const char *[]){ "I", "II", "III" }[o.env - 1],
		       o.initial_verification ? ", initial verification" : "",
		       fl ? floor_path : "none (--floor FLOOR.json)");
		print_counts(ds, n_ds);
		print_load_table(ds, n_ds, WIM_ACC_AXLE_INST,
				 "Axle load against the instantaneous tyre force (axles >= 20 kN static), %",
				 false, -1);
		print_load_table(ds, n_ds, WIM_ACC_AXLE_STATIC,
				 "Axle load against the static load (axles >= 20 kN), %; floor: rms "
				 "sigma/static of the "
				 "vehicles' own dynamic load; ideal: sd of the instantaneous force itself",
				 fl != NULL, WIM_ACC_IDEAL_AXLE_STATIC);
		print_load_table(ds, n_ds, WIM_ACC_GROSS_INST,
				 "Gross weight against the sum of instantaneous tyre forces (> 3.5 t), %",
				 false, -1);
		print_load_table(ds, n_ds, WIM_ACC_GROSS_STATIC,
				 "Gross weight against the static weight (> 3.5 t), %", fl != NULL,
				 WIM_ACC_IDEAL_GROSS_STATIC);
		print_cost_table(ds, n_ds, fl != NULL);
		print_kinematics(ds, n_ds);
		for (int k = 0; k < n_ds; k++)
			print_confusion(&ds[k]);
	}
	if (json_path && write_json(json_path, truth_path, &o, floor_path, fl, ds, n_ds))
		goto out;
	if (problems && write_problems(problems, truth, n_truth, ds, n_ds, &o))
		goto out;
	if (csv && fflush(csv)) {
		fprintf(stderr, "wim-accuracy: %s: write error\n", csv_path);
		goto out;
	}
	ret = 0;
out:
	if (csv)
		fclose(csv);
	wim_acc_floor_free(&floor);
	for (int k = 0; k < 2; k++) {
		free(ds[k].rec);
		free(ds[k].rep);
	}
	free(truth);
	return ret;
}
