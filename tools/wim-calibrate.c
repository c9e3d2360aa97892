/* wim-calibrate: site set-up from the site's own data, written into the site file that the
 * configuration names (site_file) so that wimd and wim-process use it unchanged:
 *   reference  calibration factor(speed), speed factor and residuals from reference trucks of
 *              known static axle loads (seed 001 procedure), through the same pipeline as wimd;
 *   joint      each lane segment's damped modes from the free decays after vehicles;
 *   response   each lane segment's response model (wim/response.h) from hammer hits;
 *   steer      steer-axle drift of loaded five-axle semi-trailers over records (a report).
 * The numeric parts are in lib/calibrate.c; nothing here reads ground truth except the
 * reference trucks' speeds (--speeds: their GPS speeds; in the rig, the truth file's speed and
 * time fields stand for them). */
#include <errno.h>
#include <getopt.h>
#include <jansson.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "wim/calibrate.h"
#include "wim/capture.h"
#include "wim/pipeline.h"
#include "wim/response.h"
#include "wim_build_config.h"

#define EXIT_USAGE 2
#define MAX_CAPTURES 64
#define SPACING_TOL_REL 0.10 /* a record is a reference truck if every spacing is this close */
#define FACTOR_MIN 0.5 /* plausible calibration and speed factors */
#define FACTOR_MAX 2.0
#define SPEED_MATCH_S 0.5 /* a reference speed belongs to the record whose first axle is this close */

static const char usage_text[] =
	"usage: wim-calibrate reference CAPTURE... --config CFG --loads LOADS.yaml [--speeds TRUTH.jsonl]\n"
	"                     [-o SITE.yaml] [--method NAME] [--lane N]...\n"
	"                     [--min-passes N] [--id ID] [--no-heavy]\n"
	"       wim-calibrate joint CAPTURE... --config CFG [-o SITE.yaml] [--max-modes N] [--lane N]...\n"
	"                     [--no-impulses] [--verbose]\n"
	"       wim-calibrate response CAPTURE... --config CFG --hammer LOG -o RESPONSE.jsonl\n"
	"                     [--order N] [--rows N] [--lane N]... [--verbose]\n"
	"       wim-calibrate steer RECORDS.jsonl [--target-kn KN] [--window N] [--every N]\n"
	"  reference  calibration from reference trucks of known static axle loads\n"
	"  joint      the lane segments' damped modes from free decays after vehicles\n"
	"  response   each lane segment's response (bearings from the lamellae's loads, all modes)\n"
	"             from an instrumented hammer's hits (its log: wim-sim hits --hammer)\n"
	"  steer      steer-axle drift of loaded 5-axle semi-trailers (reported, never applied)\n"
	"  -o FILE    site file to write or update (default: the configuration's site_file)\n"
	"  --lane N   only these lanes (default: every configured lane, each must have data)\n"
	"  --method   the correction method to calibrate (default: the configuration's)\n"
	"  --speeds   the reference trucks' own speeds (GPS; JSON lines with t_ns and speed_kmh)\n"
	"  --no-heavy reference: no heavy-vehicle term (kN per axle over speed), the factor only\n"
	"  --no-impulses  joint: decays after vehicles only, not after events without axles\n"
	"  --verbose  joint: every decay's poles on standard error; response: every hit\n"
	"  --order N  response: ESPRIT's order over all hits (complex exponentials, default 64)\n"
	"  --rows N   response: rows of each decay's Hankel matrix (default 500)\n";

static int usage_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

static int usage_error(const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	fputs("wim-calibrate: ", stderr);
	vfprintf(stderr, fmt, ap);
	fputc('\n', stderr);
	va_end(ap);
	fputs(usage_text, stderr);
	return EXIT_USAGE;
}

static int fail(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

static int fail(const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	fputs("wim-calibrate: ", stderr);
	vfprintf(stderr, fmt, ap);
	fputc('\n', stderr);
	va_end(ap);
	return 1;
}

static int diag_fail(const struct wim_diag *d)
{
	char buf[1024];
	return fail("%s", wim_diag_format(d, buf, sizeof(buf)));
}

/* ------------------------------------------------------------------------------------------ */
/* options shared by the subcommands */

struct opts {
	const char *config, *output, *loads, *speeds, *method, *id, *hammer;
	const char *captures[MAX_CAPTURES];
	int n_captures;
	int lanes[WIM_MAX_LANES], n_lanes;
	int min_passes, max_modes, window, every, order, rows;
	bool no_impulses, verbose, no_heavy;
	double target_kn;
};

static int parse_int(const char *s, int lo, int hi, int *ret)
{
	char *end;
	long v = strtol(s, &end, 10);
	if (!*s || *end || v < lo || v > hi)
		return -1;
	*ret = (int)v;
	return 0;
}

static int parse_opts(int argc, char **argv, struct opts *o)
{
	static const struct option lo[] = {
		{ "config", required_argument, 0, 'c' },
		{ "output", required_argument, 0, 'o' },
		{ "loads", required_argument, 0, 'L' },
		{ "speeds", required_argument, 0, 'S' },
		{ "method", required_argument, 0, 'm' },
		{ "id", required_argument, 0, 'I' },
		{ "lane", required_argument, 0, 'l' },
		{ "min-passes", required_argument, 0, 'p' },
		{ "max-modes", required_argument, 0, 'M' },
		{ "target-kn", required_argument, 0, 't' },
		{ "window", required_argument, 0, 'w' },
		{ "every", required_argument, 0, 'e' },
		{ "no-impulses", no_argument, 0, 'N' },
		{ "no-heavy", no_argument, 0, 'H' },
		{ "verbose", no_argument, 0, 'v' },
		{ "hammer", required_argument, 0, 'A' },
		{ "order", required_argument, 0, 'O' },
		{ "rows", required_argument, 0, 'R' },
		{ "help", no_argument, 0, 'h' },
		{ 0, 0, 0, 0 },
	};
	memset(o, 0, sizeof(*o));
	o->min_passes = 6;
	o->max_modes = 6;
	o->window = 50;
	o->every = 10;
	o->target_kn = 63.8;
	o->order = 64;
	o->rows = 500;
	optind = 1;
	int c;
	char *end;
	while ((c = getopt_long(argc, argv, "c:o:h", lo, NULL)) != -1) {
		switch (c) {
		case 'c':
			o->config = optarg;
			break;
		case 'o':
			o->output = optarg;
			break;
		case 'L':
			o->loads = optarg;
			break;
		case 'S':
			o->speeds = optarg;
			break;
		case 'm':
			o->method = optarg;
			break;
		case 'I':
			o->id = optarg;
			break;
		case 'l':
			if (o->n_lanes == WIM_MAX_LANES ||
			    parse_int(optarg, 1, WIM_MAX_LANES, &o->lanes[o->n_lanes]))
				return usage_error("--lane needs a lane number 1..%d", WIM_MAX_LANES);
			o->n_lanes++;
			break;
		case 'p':
			if (parse_int(optarg, 2, 100000, &o->min_passes))
				return usage_error("--min-passes needs a number of at least 2");
			break;
		case 'M':
			if (parse_int(optarg, 1, WIM_CFG_MAX_MODES, &o->max_modes))
				return usage_error("--max-modes needs a number 1..%d", WIM_CFG_MAX_MODES);
			break;
		case 'w':
			if (parse_int(optarg, 3, 100000, &o->window))
				return usage_error("--window needs a number of at least 3");
			break;
		case 'e':
			if (parse_int(optarg, 1, 1000000, &o->every))
				return usage_error("--every needs a positive number");
			break;
		case 't':
			o->target_kn = strtod(optarg, &end);
			if (*end || !(o->target_kn > 0 && o->target_kn < 500))
				return usage_error("--target-kn needs a load in kN");
			break;
		case 'N':
			o->no_impulses = true;
			break;
		case 'A':
			o->hammer = optarg;
			break;
		case 'O':
			if (parse_int(optarg, 2, 2 * WIM_RESP_MAX_MODES, &o->order))
				return usage_error("--order needs a number 2..%d", 2 * WIM_RESP_MAX_MODES);
			break;
		case 'R':
			if (parse_int(optarg, 8, 2000, &o->rows))
				return usage_error("--rows needs a number 8..2000");
			break;
		case 'v':
			o->verbose = true;
			break;
		case 'H':
			o->no_heavy = true;
			break;
		case 'h':
			fputs(usage_text, stdout);
			exit(0);
		default:
			return usage_error("bad option");
		}
	}
	for (int i = optind; i < argc; i++) {
		if (o->n_captures == MAX_CAPTURES)
			return usage_error("at most %d input files", MAX_CAPTURES);
		o->captures[o->n_captures++] = argv[i];
	}
	return 0;
}

static bool lane_selected(const struct opts *o, int lane)
{
	if (o->n_lanes == 0)
		return true;
	for (int i = 0; i < o->n_lanes; i++)
		if (o->lanes[i] == lane)
			return true;
	return false;
}

static const char *base_name(const char *p)
{
	const char *s = strrchr(p, '/');
	return s ? s + 1 : p;
}

static void now_utc(char *buf, size_t len)
{
	time_t t = time(NULL);
	struct tm tm;
	gmtime_r(&t, &tm);
	strftime(buf, len, "%Y-%m-%dT%H:%M:%SZ", &tm);
}

/* ------------------------------------------------------------------------------------------ */
/* configuration and site file */

struct setup {
	struct wim_config *base; /* the main configuration alone */
	struct wim_config *cfg; /* with the site applied: what wimd would run */
	struct wim_site *site; /* as read (or empty): what gets updated and written */
	char site_path[WIM_CFG_PATH_LEN];
};

static void setup_free(struct setup *s)
{
	free(s->base);
	free(s->cfg);
	free(s->site);
}

static int setup_load(const struct opts *o, struct setup *s)
{
	struct wim_diag d = { 0 };
	memset(s, 0, sizeof(*s));
	s->base = malloc(sizeof(*s->base));
	s->cfg = malloc(sizeof(*s->cfg));
	s->site = calloc(1, sizeof(*s->site));
	if (!s->base || !s->cfg || !s->site)
		return fail("out of memory");
	if (wim_config_load_base(o->config, s->base, &d))
		return diag_fail(&d);
	*s->cfg = *s->base;
	const char *path = o->output ? o->output : s->cfg->site_file;
	if (!path[0])
		return usage_error("no site file to write: give -o SITE.yaml or set site_file in %s",
				   o->config);
	snprintf(s->site_path, sizeof(s->site_path), "%s", path);
	if (o->output && s->cfg->site_file[0] && strcmp(s->cfg->site_file, o->output))
		fprintf(stderr,
			"wim-calibrate: warning: %s names site file %s, not %s: wimd will not read this "
			"one\n",
			o->config, s->cfg->site_file, o->output);
	else if (o->output && !s->cfg->site_file[0])
		fprintf(stderr, "wim-calibrate: note: add 'site_file: %s' to %s so that wimd reads it\n",
			o->output, o->config);
	if (access(s->site_path, F_OK) == 0) {
		if (wim_site_load(s->site_path, s->site, &d))
			return diag_fail(&d);
		if (wim_config_apply_site(s->cfg, s->site, &d))
			return diag_fail(&d);
	}
	snprintf(s->site->path, sizeof(s->site->path), "%s", s->site_path);
	for (int i = 0; i < o->n_lanes; i++)
		if (!wim_config_lane(s->cfg, o->lanes[i]))
			return fail("--lane %d: lane %d is not configured in %s", o->lanes[i], o->lanes[i],
				    o->config);
	return 0;
}

/* written next to the target and renamed, so that a reader never sees half a file */
static int site_write(const struct wim_site *site, const char *path)
{
	char *y = wim_site_to_yaml(site);
	if (!y)
		return fail("out of memory");
	char tmp[WIM_CFG_PATH_LEN + 16];
	snprintf(tmp, sizeof(tmp), "%s.tmp", path);
	FILE *f = fopen(tmp, "w");
	int ret = 0;
	if (!f) {
		ret = fail("%s: %s", tmp, strerror(errno));
	} else {
		bool ok = fputs(y, f) >= 0;
		ok &= fclose(f) == 0;
		if (!ok || rename(tmp, path) != 0) {
			ret = fail("%s: %s", path, strerror(errno));
			unlink(tmp);
		}
	}
	free(y);
	return ret;
}

/* ------------------------------------------------------------------------------------------ */
/* running captures through the pipeline */

struct records {
	struct wim_vehicle_record *r;
	int n, cap;
};

static int records_add(struct records *rs, const struct wim_vehicle_record *r)
{
	if (rs->n == rs->cap) {
		int nc = rs->cap ? 2 * rs->cap : 256;
		struct wim_vehicle_record *nr = realloc(rs->r, sizeof(*nr) * (size_t)nc);
		if (!nr)
			return -ENOMEM;
		rs->r = nr;
		rs->cap = nc;
	}
	rs->r[rs->n++] = *r;
	return 0;
}

static int run_capture(const struct wim_config *cfg, const char *path, const struct wim_pipeline_sink *sink)
{
	struct wim_diag d = { 0 };
	char buf[1024];
	FILE *in = fopen(path, "rb");
	if (!in)
		return fail("%s: %s", path, strerror(errno));
	struct wim_capture_reader r;
	struct wim_pipeline *p = NULL;
	int ret = 1;
	if (wim_capture_reader_open(&r, in, &d)) {
		fail("%s: %s", path, wim_diag_format(&d, buf, sizeof(buf)));
		goto close_file;
	}
	if (wim_pipeline_create(cfg, sink, &p, &d)) {
		diag_fail(&d);
		goto close_reader;
	}
	struct wim_frame_view v;
	int e;
	while ((e = wim_capture_read(&r, &v)) == 1)
		if ((e = wim_pipeline_push(p, &v)) < 0)
			break;
	if (e < 0) {
		fail("%s: %s", path, wim_strerror(e));
		goto free_pipeline;
	}
	if ((e = wim_pipeline_flush(p)) < 0) {
		fail("%s: %s", path, wim_strerror(e));
		goto free_pipeline;
	}
	ret = 0;
free_pipeline:
	wim_pipeline_free(p);
close_reader:
	wim_capture_reader_close(&r);
close_file:
	fclose(in);
	return ret;
}

static void collect_vehicle(void *ctx, const struct wim_vehicle_record *r, const struct wim_snippet *sn,
			    int n)
{
	struct records *rs = ctx;
	if (records_add(rs, r))
		rs->n = -1; /* reported after the run */
	(void)sn;
	(void)n;
}

static int run_all(const struct wim_config *cfg, const struct opts *o, struct records *rs)
{
	rs->n = 0;
	struct wim_pipeline_sink sink = { .ctx = rs, .vehicle = collect_vehicle };
	for (int i = 0; i < o->n_captures; i++) {
		if (run_capture(cfg, o->captures[i], &sink))
			return 1;
		if (rs->n < 0)
			return fail("out of memory");
	}
	return 0;
}

static int method_from_name(const char *m, enum wim_method *ret)
{
	char names[128] = "";
	/* the correction stage's own list of names, so that the two never disagree */
	for (int i = 0; i < 16 && strcmp(wim_method_str((enum wim_method)i), "?"); i++) {
		const char *name = wim_method_str((enum wim_method)i);
		if (!strcmp(m, name)) {
			*ret = (enum wim_method)i;
			return 0;
		}
		size_t len = strlen(names);
		snprintf(names + len, sizeof(names) - len, "%s%s", i ? ", " : "", name);
	}
	return usage_error("--method must be one of %s", names);
}

/* ------------------------------------------------------------------------------------------ */
/* reference: calibration from reference trucks */

/* reference speeds (GPS): only the time and speed of each passage */
struct ref_speed {
	int64_t t_ns;
	double speed_kmh;
};

static int load_speeds(const char *path, struct ref_speed **ret, int *ret_n)
{
	FILE *f = fopen(path, "r");
	if (!f)
		return fail("%s: %s", path, strerror(errno));
	struct ref_speed *v = NULL;
	int n = 0, cap = 0, line = 0, ret_code = 0;
	char *buf = NULL;
	size_t len = 0;
	ssize_t got;
	while ((got = getline(&buf, &len, f)) > 0) {
		line++;
		if (got <= 1)
			continue;
		json_error_t je;
		json_t *o = json_loadb(buf, (size_t)got, 0, &je);
		json_t *t = o ? json_object_get(o, "t_ns") : NULL,
		       *s = o ? json_object_get(o, "speed_kmh") : NULL;
		if (!o || !json_is_integer(t) || !json_is_number(s)) {
			ret_code = fail("%s:%d: a line needs 't_ns' and 'speed_kmh'%s%s", path, line,
					o ? "" : ": ", o ? "" : je.text);
			json_decref(o);
			break;
		}
		if (n == cap) {
			cap = cap ? 2 * cap : 256;
			struct ref_speed *nv = realloc(v, sizeof(*nv) * (size_t)cap);
			if (!nv) {
				json_decref(o);
				ret_code = fail("out of memory");
				break;
			}
			v = nv;
		}
		v[n++] = (struct ref_speed){ (int64_t)json_integer_value(t), json_number_value(s) };
		json_decref(o);
	}
	free(buf);
	fclose(f);
	if (ret_code) {
		free(v);
		return ret_code;
	}
	*ret = v;
	*ret_n = n;
	return 0;
}

static const struct ref_speed *nearest_speed(const struct ref_speed *v, int n, int64_t t_ns)
{
	const struct ref_speed *best = NULL;
	for (int i = 0; i < n; i++)
		if (llabs(v[i].t_ns - t_ns) < (int64_t)(SPEED_MATCH_S * 1e9) &&
		    (!best || llabs(v[i].t_ns - t_ns) < llabs(best->t_ns - t_ns)))
			best = &v[i];
	return best;
}

/* one matched reference pass */
struct pass {
	const struct wim_vehicle_record *r;
	int truck;
};

struct lane_cal {
	int lane;
	int n_passes, n_unmatched, n_invalid;
	struct pass *passes;
	double speed_factor;
	int n_speed_refs;
	struct wim_cal_fit speed_fit; /* speed factor over the measured speed */
	int n_level_refs; /* passes the fitted centroid's factor was fitted on (0: none) */
	double level_fit_min_kmh; /* from where (processing.level_fit_min_kmh) */
	struct wim_cal_fit level_fit; /* the fitted centroid's factor over its speed */
	struct wim_cal_fit fit;
	struct wim_calibration_cfg cal;
	double before_mean, before_sd, after_mean, after_sd; /* relative axle errors */
	double gross_before_mean, gross_before_sd, gross_after_mean, gross_after_sd;
	bool heavy; /* the heavy-vehicle term was fitted */
	struct wim_heavy_fit heavy_fit;
	double heavy_mean, heavy_sd; /* relative axle errors with the term */
	double gross_heavy_mean, gross_heavy_sd;
	double lightest_kn; /* the lightest reference axle */
};

/* The ratio reference / measured speed per pass of lane l whose measured speed is in [lo_kmh,
 * hi_kmh), fitted over the measured speed like the load factor (wim_cal_fit_factor): the vehicle's
 * speed, not its axles', since a factor scales every axle's estimate at that speed alike and so
 * the vehicle's speed, which the pipeline forms with its own weights. *ret_n: the passes with a
 * reference speed in the range. 0, or -ENOMEM, or wim_cal_fit_factor's error. */
static int fit_speed_ratio(const struct lane_cal *l, const struct ref_speed *speeds, int n_speeds,
			   double lo_kmh, double hi_kmh, struct wim_cal_fit *ret, int *ret_n)
{
	*ret_n = 0;
	struct wim_cal_obs *so = calloc((size_t)l->n_passes + 1, sizeof(*so));
	if (!so)
		return -ENOMEM;
	for (int i = 0; i < l->n_passes; i++) {
		const struct wim_vehicle_record *r = l->passes[i].r;
		const struct ref_speed *sp = nearest_speed(speeds, n_speeds, r->t_ns);
		if (!sp || !(r->speed_kmh > 0) || r->speed_kmh < lo_kmh || r->speed_kmh >= hi_kmh)
			continue;
		so[(*ret_n)++] = (struct wim_cal_obs){ r->speed_kmh, sp->speed_kmh / r->speed_kmh };
	}
	int e = *ret_n > 0 ? wim_cal_fit_factor(so, *ret_n, NULL, ret) : 0;
	free(so);
	return e;
}

/* the calibration of lane `lane` in cfg, NULL if it has none */
static struct wim_calibration_cfg *lane_cal_of(struct wim_config *cfg, int lane)
{
	for (int i = 0; i < cfg->n_lanes; i++)
		if (cfg->lanes[i].lane == lane)
			return &cfg->lanes[i].cal;
	return NULL;
}

/* a fitted factor over speed as a calibration's single factor and its points (these only where
 * the fit says the factor depends on speed) */
static void put_factor(const struct wim_cal_fit *f, double *ret_factor, int *ret_n, double *kmh, double *at)
{
	*ret_factor = f->factor;
	*ret_n = 0;
	if (f->piecewise)
		for (int b = 0; b < f->n_bins; b++) {
			kmh[b] = f->bin_speed_kmh[b];
			at[b] = f->bin_factor[b];
			(*ret_n)++;
		}
}

/* every factor of a fit within FACTOR_MIN..FACTOR_MAX */
static bool factor_plausible(const struct wim_cal_fit *f)
{
	bool ok = f->factor >= FACTOR_MIN && f->factor <= FACTOR_MAX;
	for (int b = 0; b < f->n_bins; b++)
		ok &= f->bin_factor[b] >= FACTOR_MIN && f->bin_factor[b] <= FACTOR_MAX;
	return ok;
}

static int match_passes(const struct records *rs, const struct wim_ref_truck *t, int nt, struct lane_cal *lc,
			int n_lanes)
{
	for (int k = 0; k < n_lanes; k++) {
		free(lc[k].passes);
		lc[k].passes = calloc((size_t)rs->n + 1, sizeof(struct pass));
		lc[k].n_passes = lc[k].n_unmatched = lc[k].n_invalid = 0;
		if (!lc[k].passes)
			return fail("out of memory");
	}
	for (int i = 0; i < rs->n; i++) {
		const struct wim_vehicle_record *r = &rs->r[i];
		struct lane_cal *l = NULL;
		for (int k = 0; k < n_lanes; k++)
			if (lc[k].lane == r->lane)
				l = &lc[k];
		if (!l)
			continue;
		/* invalid or straddling passes are no reference */
		if (!r->valid || (r->flags & WIM_FLAG_STRADDLING)) {
			l->n_invalid++;
			continue;
		}
		int m = wim_ref_truck_match(t, nt, r, SPACING_TOL_REL);
		if (m < 0) {
			l->n_unmatched++;
			continue;
		}
		l->passes[l->n_passes++] = (struct pass){ r, m };
	}
	return 0;
}

static double axle_factor(const struct wim_calibration_cfg *cal, const struct wim_axle_record *a)
{
	/* the correction stage applies the factor at each axle's own speed */
	return wim_calibration_factor(cal, a->speed_kmh);
}

static void residual_stats(struct lane_cal *l, const struct wim_ref_truck *t)
{
	int na = 0, ng = l->n_passes;
	for (int i = 0; i < l->n_passes; i++)
		na += l->passes[i].r->n_axles;
	double *b = malloc(sizeof(double) * (size_t)(na + 1)), *a = malloc(sizeof(double) * (size_t)(na + 1));
	double *gb = malloc(sizeof(double) * (size_t)(ng + 1)),
	       *ga = malloc(sizeof(double) * (size_t)(ng + 1));
	if (!a || !b || !ga || !gb)
		goto free_work;
	int k = 0;
	for (int i = 0; i < l->n_passes; i++) {
		const struct wim_vehicle_record *r = l->passes[i].r;
		const struct wim_ref_truck *tr = &t[l->passes[i].truck];
		double gross_after = 0;
		for (int x = 0; x < r->n_axles; x++) {
			double m = r->axles[x].load_kn, s = tr->axle_kn[x],
			       f = axle_factor(&l->cal, &r->axles[x]);
			b[k] = m / s - 1;
			a[k] = f * m / s - 1;
			gross_after += f * m;
			k++;
		}
		gb[i] = r->gvw_kn / tr->gross_kn - 1;
		ga[i] = gross_after / tr->gross_kn - 1;
	}
	wim_mean_sd(b, na, &l->before_mean, &l->before_sd);
	wim_mean_sd(a, na, &l->after_mean, &l->after_sd);
	wim_mean_sd(gb, ng, &l->gross_before_mean, &l->gross_before_sd);
	wim_mean_sd(ga, ng, &l->gross_after_mean, &l->gross_after_sd);
free_work:
	free(a);
	free(b);
	free(ga);
	free(gb);
}

/* a speed or centroid factor's bins and whether it depends on speed */
static void print_speed_fit(const char *what, const struct wim_cal_fit *f)
{
	printf("  %s over speed:", what);
	for (int b = 0; b < f->n_bins; b++)
		printf("%s %.1f km/h %.4f (n %d, sd %.4f)", b ? ";" : "", f->bin_speed_kmh[b],
		       f->bin_factor[b], f->bin_n[b], f->bin_sd[b]);
	printf("\n  %s: %s (ANOVA F = %.2f, p = %.3g)\n", what,
	       f->piecewise ? "piecewise over speed" : "one factor", f->f_stat, f->p_value);
}

/* the table of residual errors per truck, speed bin and axle, before and after calibration */
static void print_table(const struct lane_cal *l, const struct wim_ref_truck *t, int nt)
{
	printf("\nlane %d: %d reference passes (%d records matched no reference truck, %d invalid or "
	       "straddling)\n",
	       l->lane, l->n_passes, l->n_unmatched, l->n_invalid);
	printf("  %-12s %7s %4s %5s %9s  %8s %7s  %8s %7s\n", "truck", "km/h", "n", "axle", "static_kn",
	       "before_%", "sd_%", "after_%", "sd_%");
	const struct wim_cal_fit *f = &l->fit;
	for (int tr = 0; tr < nt; tr++)
		for (int bin = 0; bin < f->n_bins; bin++) {
			/* the passes of this truck nearest to this bin's speed */
			int idx[4096], n = 0;
			double vs = 0;
			for (int i = 0; i < l->n_passes && n < 4096; i++) {
				if (l->passes[i].truck != tr)
					continue;
				double v = l->passes[i].r->speed_kmh;
				int nb = 0;
				for (int k = 1; k < f->n_bins; k++)
					if (fabs(f->bin_speed_kmh[k] - v) < fabs(f->bin_speed_kmh[nb] - v))
						nb = k;
				if (nb != bin)
					continue;
				idx[n++] = i;
				vs += v;
			}
			if (n == 0)
				continue;
			for (int x = 0; x <= t[tr].n_axles; x++) {
				bool gross = x == t[tr].n_axles;
				double eb[4096], ea[4096];
				for (int j = 0; j < n; j++) {
					const struct wim_vehicle_record *r = l->passes[idx[j]].r;
					double m = 0, ma = 0, s = gross ? t[tr].gross_kn : t[tr].axle_kn[x];
					for (int y = 0; y < r->n_axles; y++)
						if (gross || y == x) {
							m += r->axles[y].load_kn;
							ma += axle_factor(&l->cal, &r->axles[y]) *
							      r->axles[y].load_kn;
						}
					eb[j] = 100 * (m / s - 1);
					ea[j] = 100 * (ma / s - 1);
				}
				double mb, sb, ma_, sa;
				wim_mean_sd(eb, n, &mb, &sb);
				wim_mean_sd(ea, n, &ma_, &sa);
				char axle[16];
				snprintf(axle, sizeof(axle), "%d", x + 1);
				printf("  %-12s %7.1f %4d %5s %9.2f  %+8.2f %7.2f  %+8.2f %7.2f\n",
				       x == 0 ? t[tr].name : "", vs / n, n, gross ? "gross" : axle,
				       gross ? t[tr].gross_kn : t[tr].axle_kn[x], mb, sb, ma_, sa);
			}
		}
	printf("  all axles: before %+.2f %% (sd %.2f %%), after %+.2f %% (sd %.2f %%)\n",
	       100 * l->before_mean, 100 * l->before_sd, 100 * l->after_mean, 100 * l->after_sd);
	printf("  gross:     before %+.2f %% (sd %.2f %%), after %+.2f %% (sd %.2f %%)\n",
	       100 * l->gross_before_mean, 100 * l->gross_before_sd, 100 * l->gross_after_mean,
	       100 * l->gross_after_sd);
	printf("  speed bins:");
	for (int k = 0; k < f->n_bins; k++)
		printf(" %.1f km/h %.4f (n %d, sd %.4f)%s", f->bin_speed_kmh[k], f->bin_factor[k],
		       f->bin_n[k], f->bin_sd[k], k + 1 < f->n_bins ? ";" : "");
	printf("\n  factor: %s", f->piecewise ? "piecewise over speed" : "one factor");
	if (f->n_bins >= 2)
		printf(" (ANOVA F = %.2f, p = %.3g; a speed dependence needs p < 0.01 and a bin 0.5 %% off)",
		       f->f_stat, f->p_value);
	printf(", mean %.4f; speed factor %.4f%s\n", f->factor, l->speed_factor,
	       l->n_speed_refs ? "" : " (no reference speeds)");
	if (l->n_speed_refs && l->speed_fit.n_bins >= 2)
		print_speed_fit("speed factor", &l->speed_fit);
	if (l->n_level_refs) {
		print_speed_fit("centroid factor", &l->level_fit);
		printf("  centroid factor %.4f (the fitted load centroid's speed, from %g km/h, %d passes)\n",
		       l->level_fit.factor, l->level_fit_min_kmh, l->n_level_refs);
	} else if (l->n_speed_refs) {
		printf("  centroid factor 1 (too few reference passes from %g km/h to the blend zone's "
		       "end)\n",
		       l->level_fit_min_kmh);
	} else {
		printf("  centroid factor 1 (no reference speeds)\n");
	}
	printf("  calibrated %.1f..%.1f km/h, axle loads up to %.1f kN, residual_rel %.4f\n",
	       l->cal.min_speed_kmh, l->cal.max_speed_kmh, l->cal.max_load_kn, l->cal.residual_rel);
}

/* an offset larger than this share of the lightest reference axle, at any calibrated speed,
 * is no joint effect but a bad fit (too few speeds, a wrong loads file) */
#define HEAVY_OFFSET_MAX_REL 0.30
/* the rig's fit leaves about 5 % of the mean reference axle (the passes' own dynamic load);
 * three times that is a loads file that does not belong to the trucks */
#define HEAVY_RESID_MAX_REL 0.15

/* Whether the lane has passes of the same truck weighed heavier than truck k: a reference truck
 * of k's geometry (axle count, spacings within 2 %) whose gross weight is a quarter or more
 * above k's (wim_ref_truck_match tells the two apart by gross weight). */
static bool heavier_passed(const struct lane_cal *l, const struct wim_ref_truck *t, int k)
{
	for (int i = 0; i < l->n_passes; i++) {
		const struct wim_ref_truck *a = &t[k], *b = &t[l->passes[i].truck];
		if (a->n_axles != b->n_axles || !(b->gross_kn > 1.25 * a->gross_kn))
			continue;
		bool same = true;
		for (int x = 0; x + 1 < a->n_axles; x++)
			same &= fabs(a->spacing_m[x] - b->spacing_m[x]) <= 0.02 * a->spacing_m[x];
		if (same)
			return true;
	}
	return false;
}

/* The heavy-vehicle term from the reference axles (measured with factor 1): static = (f + f1 · v)
 * · measured + c1 · v + c2 · v² at the vehicle's speed (f1 where the data support it); refused
 * (nonzero) when implausible. The
 * residuals with it, per axle and gross, go into l. */
static int fit_heavy(struct lane_cal *l, const struct wim_ref_truck *t)
{
	int na = 0;
	for (int i = 0; i < l->n_passes; i++)
		na += l->passes[i].r->n_axles;
	struct wim_heavy_obs *ob = malloc(sizeof(*ob) * (size_t)(na + 1));
	double *e = malloc(sizeof(double) * (size_t)(na + 1)),
	       *g = malloc(sizeof(double) * (size_t)(l->n_passes + 1));
	int ret = 1, k = 0;
	if (!ob || !e || !g) {
		fail("out of memory");
		goto free_work;
	}
	l->lightest_kn = INFINITY;
	double sum_kn = 0;
	for (int i = 0; i < l->n_passes; i++) {
		const struct wim_vehicle_record *r = l->passes[i].r;
		const struct wim_ref_truck *tr = &t[l->passes[i].truck];
		for (int x = 0; x < r->n_axles; x++) {
			ob[k++] = (struct wim_heavy_obs){ r->speed_kmh, r->axles[x].load_kn, tr->axle_kn[x] };
			l->lightest_kn = fmin(l->lightest_kn, tr->axle_kn[x]);
			sum_kn += tr->axle_kn[x];
		}
	}
	/* the same truck at two loads: a pass whose truck was also passed heavier */
	bool two_loads = false;
	for (int i = 0; i < l->n_passes && !two_loads; i++)
		two_loads = heavier_passed(l, t, l->passes[i].truck);
	int err = wim_cal_fit_heavy(ob, k, two_loads, &l->heavy_fit);
	if (err) {
		fail("lane %d: the heavy-vehicle term cannot be fitted (%s): reference runs at several "
		     "speeds are needed (--no-heavy calibrates the factor only)",
		     l->lane, err == -EDOM ? "the passes span less than 20 km/h" : wim_strerror(err));
		goto free_work;
	}
	struct wim_calibration_cfg c = l->cal;
	c.has_heavy = true;
	c.heavy_factor = l->heavy_fit.factor;
	c.heavy_factor_per_kmh = l->heavy_fit.factor_per_kmh;
	c.heavy_kn_per_kmh = l->heavy_fit.kn_per_kmh;
	c.heavy_kn_per_kmh2 = l->heavy_fit.kn_per_kmh2;
	double v_f, fv = wim_heavy_factor_extreme(&c, &v_f);
	if (!(fv >= FACTOR_MIN && fv <= FACTOR_MAX)) {
		fail("lane %d: implausible heavy-vehicle factor %.4f at %.0f km/h (outside %.1f..%.1f)",
		     l->lane, fv, v_f, FACTOR_MIN, FACTOR_MAX);
		goto free_work;
	}
	double mean_kn = sum_kn / k;
	if (l->heavy_fit.resid_sd_kn > HEAVY_RESID_MAX_REL * mean_kn) {
		fail("lane %d: the heavy-vehicle fit leaves %.1f kN of scatter per axle (more than %.0f %% "
		     "of the mean reference axle, %.1f kN): do the loads file's axle loads belong to "
		     "these trucks? (--no-heavy calibrates the factor only)",
		     l->lane, l->heavy_fit.resid_sd_kn, 100 * HEAVY_RESID_MAX_REL, mean_kn);
		goto free_work;
	}
	double v_off, off_max = wim_heavy_offset_max_kn(&c, &v_off);
	if (off_max > HEAVY_OFFSET_MAX_REL * l->lightest_kn) {
		fail("lane %d: implausible heavy-vehicle offset %+.1f kN per axle at %.0f km/h (more than "
		     "%.0f %% of the lightest reference axle, %.1f kN; --no-heavy calibrates the factor "
		     "only)",
		     l->lane, wim_heavy_offset_kn(&c, v_off), v_off, 100 * HEAVY_OFFSET_MAX_REL,
		     l->lightest_kn);
		goto free_work;
	}
	k = 0;
	for (int i = 0; i < l->n_passes; i++) {
		const struct wim_vehicle_record *r = l->passes[i].r;
		const struct wim_ref_truck *tr = &t[l->passes[i].truck];
		double gross = 0;
		for (int x = 0; x < r->n_axles; x++) {
			double m = wim_heavy_load_kn(&c, r->axles[x].load_kn, r->speed_kmh);
			e[k++] = m / tr->axle_kn[x] - 1;
			gross += m;
		}
		g[i] = gross / tr->gross_kn - 1;
	}
	wim_mean_sd(e, k, &l->heavy_mean, &l->heavy_sd);
	wim_mean_sd(g, l->n_passes, &l->gross_heavy_mean, &l->gross_heavy_sd);
	l->cal = c;
	l->heavy = true;
	ret = 0;
free_work:
	free(ob);
	free(e);
	free(g);
	return ret;
}

static void print_heavy(const struct lane_cal *l)
{
	if (!l->heavy) {
		printf("  heavy vehicles: no heavy-vehicle term (--no-heavy): the factor over speed\n");
		return;
	}
	const struct wim_heavy_fit *h = &l->heavy_fit;
	printf("  heavy vehicles (TLS Lkw, LkwA, Sattel-Kfz, Bus): static = (%.4f %+.7f/(km/h) * v) * "
	       "measured %+.5f kN/(km/h) * v %+.7f kN/(km/h)^2 * v^2 (%d axles, residual sd %.2f kN)\n",
	       h->factor, h->factor_per_kmh, h->kn_per_kmh, h->kn_per_kmh2, h->n_obs, h->resid_sd_kn);
	if (h->p_factor_speed < 1)
		printf("  heavy factor over speed: %s (F-test p = %.2g; needs p < 0.01 and 0.5 %% over "
		       "the range)\n",
		       h->factor_over_speed ? "fitted" : "not supported, held constant", h->p_factor_speed);
	else
		printf("  heavy factor over speed: held constant (no truck passed at two loads, which "
		       "the factor's slope needs)\n");
	printf("  heavy offset per axle:");
	const struct wim_cal_fit *f = &l->fit;
	for (int b = 0; b < f->n_bins; b++)
		printf("%s %.1f km/h %+.2f kN", b ? ";" : "", f->bin_speed_kmh[b],
		       wim_heavy_offset_kn(&l->cal, f->bin_speed_kmh[b]));
	printf("\n  all axles:  factor over speed %+.2f %% (sd %.2f %%) -> heavy term %+.2f %% (sd %.2f "
	       "%%)\n",
	       100 * l->after_mean, 100 * l->after_sd, 100 * l->heavy_mean, 100 * l->heavy_sd);
	printf("  gross:      factor over speed %+.2f %% (sd %.2f %%) -> heavy term %+.2f %% (sd %.2f %%)\n",
	       100 * l->gross_after_mean, 100 * l->gross_after_sd, 100 * l->gross_heavy_mean,
	       100 * l->gross_heavy_sd);
}

static int cmd_reference(const struct opts *o)
{
	if (!o->config)
		return usage_error("reference: --config CFG is required");
	if (!o->loads)
		return usage_error("reference: --loads LOADS.yaml is required");
	if (o->n_captures < 1)
		return usage_error("reference: at least one capture");
	enum wim_method method = WIM_METHOD_AREA;
	if (o->method && method_from_name(o->method, &method))
		return EXIT_USAGE;
	struct setup su;
	struct records rs = { 0 };
	struct ref_speed *speeds = NULL;
	int n_speeds = 0, ret = 1;
	struct lane_cal lc[WIM_MAX_LANES];
	int n_lc = 0;
	memset(lc, 0, sizeof(lc));
	struct wim_config *run = malloc(sizeof(*run));
	if (!run) {
		fail("out of memory");
		return 1;
	}
	if ((ret = setup_load(o, &su)))
		goto free_all;
	ret = 1;
	struct wim_ref_truck trucks[WIM_CAL_MAX_TRUCKS];
	int nt = 0;
	struct wim_diag d = { 0 };
	if (wim_ref_trucks_load(o->loads, trucks, WIM_CAL_MAX_TRUCKS, &nt, &d)) {
		diag_fail(&d);
		goto free_all;
	}
	if (o->speeds && load_speeds(o->speeds, &speeds, &n_speeds))
		goto free_all;
	/* the run: what wimd runs, with the calibration neutral and the range open */
	*run = *su.cfg;
	if (o->method)
		run->processing.method = method;
	for (int i = 0; i < run->n_lanes; i++) {
		struct wim_calibration_cfg *c = &run->lanes[i].cal;
		double steer = c->steer_target_kn;
		wim_calibration_defaults(c);
		snprintf(c->id, sizeof(c->id), "calibrating");
		c->min_speed_kmh = 0;
		c->max_speed_kmh = 300;
		c->max_load_kn = 5000;
		c->steer_target_kn = steer;
		if (lane_selected(o, run->lanes[i].lane)) {
			lc[n_lc].lane = run->lanes[i].lane;
			lc[n_lc].speed_factor = 1.0;
			lc[n_lc].level_fit_min_kmh = run->processing.level_fit_min_kmh;
			n_lc++;
		}
	}
	/* The speed factor corrects the moments' speed, so it is fitted on the moments' speeds at
	 * every reference speed; the load centroid's speed below level_speed_max_kmh needs none
	 * (docs/calibration.md) and is back for the runs after the fit. */
	double level_max_kmh = run->processing.level_speed_max_kmh;
	if (speeds)
		run->processing.level_speed_max_kmh = 0;
	if (run_all(run, o, &rs) || match_passes(&rs, trucks, nt, lc, n_lc))
		goto free_all;
	/* speed factor from the reference speeds, then the loads again with it: the area method's
	 * load is proportional to the speed, so the load factor must be found after it */
	if (speeds) {
		run->processing.level_speed_max_kmh = level_max_kmh;
		for (int k = 0; k < n_lc; k++) {
			/* the ratio reference / measured per pass, over the measured speed: the bias of
			 * the speed estimate changes with speed (how the tyre force varies over the
			 * lamellae does), so it is fitted like the load factor, by speed bins; the
			 * vehicle's speed (fit_speed_ratio): an unweighted mean over axles would let
			 * tandem and tridem axles, which scatter and are biased by the overlap, set it */
			int n = 0,
			    e = fit_speed_ratio(&lc[k], speeds, n_speeds, 0, INFINITY, &lc[k].speed_fit, &n);
			lc[k].n_speed_refs = n;
			if (n < o->min_passes) {
				fail("lane %d: only %d reference passes have a reference speed in %s (at "
				     "least %d needed)",
				     lc[k].lane, n, o->speeds, o->min_passes);
				goto free_all;
			}
			if (e) {
				fail("lane %d: the speed factor cannot be fitted: %s", lc[k].lane,
				     wim_strerror(e));
				goto free_all;
			}
			lc[k].speed_factor = lc[k].speed_fit.factor;
			if (!factor_plausible(&lc[k].speed_fit)) {
				fail("lane %d: implausible speed factor %.4f (outside %.1f..%.1f): are %s "
				     "the speeds of these captures?",
				     lc[k].lane, lc[k].speed_factor, FACTOR_MIN, FACTOR_MAX, o->speeds);
				goto free_all;
			}
			struct wim_calibration_cfg *c = lane_cal_of(run, lc[k].lane);
			if (c)
				put_factor(&lc[k].speed_fit, &c->speed_factor, &c->n_speed_points,
					   c->speed_pt_kmh, c->speed_factor_at);
		}
		/* The fitted centroid's factor (from level_fit_min_kmh to the blend zone's end,
		 * docs/calibration.md): the captures again with the centroid alone up to the end of
		 * the blend zone, the ratio reference / measured per pass in that range. */
		if (level_max_kmh > 0) {
			run->processing.level_speed_max_kmh = run->processing.level_blend_max_kmh;
			if (run_all(run, o, &rs) || match_passes(&rs, trucks, nt, lc, n_lc))
				goto free_all;
			run->processing.level_speed_max_kmh = level_max_kmh;
			for (int k = 0; k < n_lc; k++) {
				int n = 0, e = fit_speed_ratio(&lc[k], speeds, n_speeds,
							       run->processing.level_fit_min_kmh,
							       run->processing.level_blend_max_kmh,
							       &lc[k].level_fit, &n);
				if (e) {
					fail("lane %d: the centroid's factor cannot be fitted: %s",
					     lc[k].lane, wim_strerror(e));
					goto free_all;
				}
				/* too few passes in the range leave it at 1, said in the report */
				lc[k].n_level_refs = n >= o->min_passes ? n : 0;
				if (lc[k].n_level_refs && !factor_plausible(&lc[k].level_fit)) {
					fail("lane %d: implausible centroid factor %.4f (outside %.1f..%.1f)",
					     lc[k].lane, lc[k].level_fit.factor, FACTOR_MIN, FACTOR_MAX);
					goto free_all;
				}
				struct wim_calibration_cfg *c = lane_cal_of(run, lc[k].lane);
				if (c && lc[k].n_level_refs)
					put_factor(&lc[k].level_fit, &c->level_factor, &c->n_level_points,
						   c->level_pt_kmh, c->level_factor_at);
			}
		}
		if (run_all(run, o, &rs) || match_passes(&rs, trucks, nt, lc, n_lc))
			goto free_all;
	}
	/* per lane: the factor over speed from the gross-weight ratios, refusing what cannot be */
	char date[32] = "";
	char tbuf[40];
	for (int k = 0; k < n_lc; k++) {
		struct lane_cal *l = &lc[k];
		if (l->n_passes == 0) {
			fail("lane %d: no record matches a reference truck of %s (%d records, %d invalid): "
			     "no "
			     "data for this lane%s",
			     l->lane, o->loads, l->n_unmatched + l->n_invalid, l->n_invalid,
			     o->n_lanes ? "" : " (--lane selects the lanes to calibrate)");
			goto free_all;
		}
		if (l->n_passes < o->min_passes) {
			fail("lane %d: only %d reference passes matched (at least %d needed, --min-passes)",
			     l->lane, l->n_passes, o->min_passes);
			goto free_all;
		}
		struct wim_cal_obs *ob = malloc(sizeof(*ob) * (size_t)l->n_passes);
		if (!ob) {
			fail("out of memory");
			goto free_all;
		}
		/* The factor over speed is what light vehicles get: from the loaded trucks only where
		 * a truck was also passed at a part load. The lamella drop costs a truck's axle a
		 * roughly fixed force, so a part load loses a larger fraction than a loaded truck; a
		 * light vehicle's soft tyres lose about the loaded truck's fraction (bench, road A,
		 * cars' gross weight at 60-130 km/h against static: -0.05 % with the loaded trucks'
		 * factor, +2.39 % with both loads'; docs/calibration.md). The heavy-vehicle term takes
		 * every pass. */
		int n_ob = 0;
		for (int i = 0; i < l->n_passes; i++)
			if (!heavier_passed(l, trucks, l->passes[i].truck))
				ob[n_ob++] = (struct wim_cal_obs){ l->passes[i].r->speed_kmh,
								   trucks[l->passes[i].truck].gross_kn /
									   l->passes[i].r->gvw_kn };
		int e = wim_cal_fit_factor(ob, n_ob, NULL, &l->fit);
		free(ob);
		if (e) {
			fail("lane %d: the factor fit failed: %s", l->lane, wim_strerror(e));
			goto free_all;
		}
		const struct wim_cal_fit *f = &l->fit;
		bool bad = !(f->factor >= FACTOR_MIN && f->factor <= FACTOR_MAX);
		for (int b = 0; f->piecewise && b < f->n_bins; b++)
			bad |= !(f->bin_factor[b] >= FACTOR_MIN && f->bin_factor[b] <= FACTOR_MAX);
		if (bad) {
			fail("lane %d: implausible calibration factor %.4f (outside %.1f..%.1f): wrong loads "
			     "file, "
			     "wrong channel scaling or a broken joint?",
			     l->lane, f->factor, FACTOR_MIN, FACTOR_MAX);
			goto free_all;
		}
		if (!date[0])
			snprintf(date, sizeof(date), "%.10s",
				 wim_time_format_utc(l->passes[0].r->t_ns, tbuf, sizeof(tbuf)));
		const struct wim_site_lane *old = wim_site_lane(su.site, l->lane);
		const struct wim_lane_cfg *lcfg = wim_config_lane(su.cfg, l->lane);
		wim_calibration_defaults(&l->cal);
		wim_cal_fit_apply(f, &l->cal);
		if (l->n_speed_refs)
			put_factor(&l->speed_fit, &l->cal.speed_factor, &l->cal.n_speed_points,
				   l->cal.speed_pt_kmh, l->cal.speed_factor_at);
		if (l->n_level_refs)
			put_factor(&l->level_fit, &l->cal.level_factor, &l->cal.n_level_points,
				   l->cal.level_pt_kmh, l->cal.level_factor_at);
		l->cal.steer_target_kn =
			old && old->has_calibration ? old->cal.steer_target_kn : lcfg->cal.steer_target_kn;
		double max_kn = 0;
		for (int i = 0; i < l->n_passes; i++) {
			const struct wim_ref_truck *tr = &trucks[l->passes[i].truck];
			for (int x = 0; x < tr->n_axles; x++)
				max_kn = fmax(max_kn, tr->axle_kn[x]);
		}
		l->cal.max_load_kn = max_kn;
		residual_stats(l, trucks);
		l->cal.residual_rel = l->after_sd;
		/* the heavy-vehicle term beside the factor (which light vehicles keep) */
		if (!o->no_heavy && fit_heavy(l, trucks))
			goto free_all;
		snprintf(l->cal.date, sizeof(l->cal.date), "%s", date);
		if (o->id)
			snprintf(l->cal.id, sizeof(l->cal.id), "%s", o->id);
		else
			snprintf(l->cal.id, sizeof(l->cal.id), "%.32s-L%d-%.10s-ref", su.cfg->station.id,
				 l->lane, date);
	}
	printf("wim-calibrate reference: %d capture%s, method %s, %d reference truck%s from %s\n",
	       o->n_captures, o->n_captures == 1 ? "" : "s", wim_method_str(run->processing.method), nt,
	       nt == 1 ? "" : "s", o->loads);
	for (int k = 0; k < n_lc; k++) {
		print_table(&lc[k], trucks, nt);
		print_heavy(&lc[k]);
	}
	if (run->processing.method != su.cfg->processing.method)
		fprintf(stderr,
			"wim-calibrate: warning: calibrated with method %s, but %s runs method %s: the "
			"factors fit %s only\n",
			wim_method_str(run->processing.method), o->config,
			wim_method_str(su.cfg->processing.method), wim_method_str(run->processing.method));
	/* into the site file, keeping everything else in it */
	char summary[256], part[128], now[32];
	int w = snprintf(summary, sizeof(summary), "method %s, %s:", wim_method_str(run->processing.method),
			 base_name(o->captures[0]));
	for (int k = 0; k < n_lc; k++) {
		struct wim_site_lane *sl = wim_site_add_lane(su.site, lc[k].lane);
		if (!sl) {
			fail("%s: too many lanes", su.site_path);
			goto free_all;
		}
		sl->has_calibration = true;
		sl->cal = lc[k].cal;
		snprintf(part, sizeof(part), " lane %d %s %.4f, speed %.4f, residual %.2f %%, %d passes%s;",
			 lc[k].lane, lc[k].fit.piecewise ? "piecewise" : "factor", lc[k].fit.factor,
			 lc[k].speed_factor, 100 * lc[k].cal.residual_rel, lc[k].n_passes,
			 lc[k].heavy ? ", heavy term" : "");
		if (w >= 0 && (size_t)w < sizeof(summary))
			w += snprintf(summary + w, sizeof(summary) - (size_t)w, "%s", part);
	}
	now_utc(now, sizeof(now));
	wim_site_add_history(su.site, now, "wim-calibrate reference", summary);
	if (site_write(su.site, su.site_path))
		goto free_all;
	printf("\nwrote %s\n", su.site_path);
	ret = 0;
free_all:
	for (int k = 0; k < WIM_MAX_LANES; k++)
		free(lc[k].passes);
	free(rs.r);
	free(speeds);
	free(run);
	setup_free(&su);
	return ret;
}

/* ------------------------------------------------------------------------------------------ */
/* joint: modes from free decays */

#define DECAY_MAX_S 0.4 /* longer than this is noise for the modes of interest */
#define DECAY_MIN_S 0.06 /* six periods of a 100 Hz mode */
#define IMPULSE_S 0.005 /* a hammer tap's contact time, and a margin */
#define ESPRIT_ORDER 32 /* complex exponentials: over-modelled, the noise poles are screened */
#define MODE_F_MIN_HZ 40.0
#define MODE_F_MAX_HZ 1000.0
#define MODE_ZETA_MAX 0.25
#define CLUSTER_TOL_REL 0.02
#define MAX_SIGNALS (3 + WIM_MAX_BARS)

struct joint_lane {
	int lane;
	int n_decays, n_skipped, n_impulses;
	int n_est, cap_est;
	struct wim_mode_estimate *est;
};

struct joint_ctx {
	const struct wim_config *cfg;
	bool impulses, verbose;
	struct joint_lane lanes[WIM_MAX_LANES];
	int n_lanes;
	int err;
	double *work;
	size_t work_n;
};

static struct joint_lane *joint_lane_of(struct joint_ctx *j, int lane)
{
	for (int i = 0; i < j->n_lanes; i++)
		if (j->lanes[i].lane == lane)
			return &j->lanes[i];
	return NULL;
}

static int lane_of_stream(const struct wim_config *c, uint32_t stream_id)
{
	for (int i = 0; i < c->n_channels; i++)
		if (c->channels[i].stream_id == stream_id)
			return c->channels[i].lane;
	return 0;
}

/* The free decay in one snippet from t_start_s on (after the vehicle's last axle has left the
 * lamellae; for an event without axles, impulse, from where the lane sum first leaves the idle
 * band plus the hammer's contact time): tared lane sum, front and rear sums and bar sums, cut
 * where the next load arrives or the signal sinks into the noise; then ESPRIT and the
 * screened poles as estimates of this decay. */
static void decay_from(struct joint_ctx *j, int lane, const struct wim_snippet *s, double t_start_s,
		       bool impulse)
{
	struct joint_lane *jl = joint_lane_of(j, lane);
	const struct wim_lane_cfg *lc = wim_config_lane(j->cfg, lane);
	if (!jl || !lc)
		return;
	int nb = lc->geom.n_bars, n_sig = 3 + nb, n = s->n_samples;
	if (s->n_channels < 2 * nb || s->sample_rate_hz == 0 || n < 100)
		return;
	double dt = 1.0 / s->sample_rate_hz;
	/* the pipeline keeps pre_s of idle signal before an event: the tare and the noise */
	int n_tare = (int)(0.5 * j->cfg->processing.pre_s / dt);
	if (n_tare > n / 4)
		n_tare = n / 4;
	if (n_tare < 10) {
		jl->n_skipped++;
		return;
	}
	size_t need = (size_t)n * n_sig * 2;
	if (need > j->work_n) {
		double *nw = realloc(j->work, need * sizeof(double));
		if (!nw) {
			j->err = -ENOMEM;
			return;
		}
		j->work = nw;
		j->work_n = need;
	}
	double *x = j->work; /* signal-major: [sig][n] */
	double tare[2 * WIM_MAX_BARS] = { 0 };
	for (int c = 0; c < 2 * nb; c++) {
		for (int i = 0; i < n_tare; i++)
			tare[c] += s->samples[(size_t)i * s->n_channels + c];
		tare[c] /= n_tare;
	}
	for (int i = 0; i < n; i++) {
		const float *row = s->samples + (size_t)i * s->n_channels;
		double f = 0, rr = 0;
		for (int b = 0; b < nb; b++) {
			double fb = row[2 * b] - tare[2 * b], rb = row[2 * b + 1] - tare[2 * b + 1];
			f += fb;
			rr += rb;
			x[(size_t)(3 + b) * n + i] = fb + rb;
		}
		x[i] = f + rr;
		x[(size_t)n + i] = f;
		x[(size_t)2 * n + i] = rr;
	}
	double m0 = 0, v0 = 0;
	for (int i = 0; i < n_tare; i++)
		m0 += x[i];
	m0 /= n_tare;
	for (int i = 0; i < n_tare; i++)
		v0 += (x[i] - m0) * (x[i] - m0);
	double noise = sqrt(v0 / (n_tare - 1)) + 1e-6;
	int i0 = (int)ceil(t_start_s / dt);
	if (impulse) {
		i0 = -1;
		for (int i = n_tare; i < n && i0 < 0; i++)
			if (fabs(x[i]) > fmax(j->cfg->processing.detect_off_kn, 10 * noise))
				i0 = i + (int)(IMPULSE_S / dt);
	}
	if (i0 < n_tare || i0 >= n) {
		jl->n_skipped++;
		return;
	}
	/* the end: the next load (the 50 ms mean of the sum rises, ringing averages out) or the
	 * last 10 ms block whose RMS stands clear of the noise */
	int box = (int)(0.05 / dt), blk = (int)(0.01 / dt);
	int i1 = i0 + (int)(DECAY_MAX_S / dt);
	if (i1 > n)
		i1 = n;
	double acc = 0;
	for (int i = i0; i < i1; i++) {
		acc += x[i];
		if (i - i0 >= box)
			acc -= x[i - box];
		if (i - i0 >= box - 1 && acc / box > fmax(1.5, 10 * noise)) {
			i1 = i - box;
			break;
		}
	}
	int last = i0;
	for (int b0 = i0; b0 + blk <= i1; b0 += blk) {
		double e = 0;
		for (int i = b0; i < b0 + blk; i++)
			e += x[i] * x[i];
		if (sqrt(e / blk) > 4 * noise)
			last = b0 + blk;
	}
	int len = last - i0;
	if (len < (int)(DECAY_MIN_S / dt)) {
		jl->n_skipped++;
		return;
	}
	/* the decay's own channels, contiguous, and their energies */
	double *y = x + (size_t)n_sig * n, e_ch[MAX_SIGNALS] = { 0 }, e_bars = 0;
	for (int c = 0; c < n_sig; c++) {
		for (int i = 0; i < len; i++) {
			double v = x[(size_t)c * n + i0 + i];
			y[(size_t)c * len + i] = v;
			e_ch[c] += v * v;
		}
		if (c >= 3)
			e_bars += e_ch[c];
	}
	struct wim_pole poles[ESPRIT_ORDER];
	int np = 0;
	if (wim_esprit(y, n_sig, len, dt, ESPRIT_ORDER, 0, poles, ESPRIT_ORDER, &np) || !(e_bars > 0) ||
	    !(e_ch[0] > 0)) {
		jl->n_skipped++;
		return;
	}
	int decay = jl->n_decays++;
	jl->n_impulses += impulse;
	for (int k = 0; k < np; k++) {
		const struct wim_pole *p = &poles[k];
		if (p->f_hz < MODE_F_MIN_HZ || p->f_hz > MODE_F_MAX_HZ || !(p->zeta > 0) ||
		    p->zeta > MODE_ZETA_MAX)
			continue;
		/* ranked by the energy in the bars' bearing sums: what the support bars ring with,
		 * whatever the phase between them; the lane sum, where modes of bars in antiphase
		 * cancel, is kept beside it */
		double en = 0;
		for (int c = 3; c < n_sig; c++)
			en += p->energy[c];
		if (jl->n_est == jl->cap_est) {
			int nc = jl->cap_est ? 2 * jl->cap_est : 256;
			struct wim_mode_estimate *ne = realloc(jl->est, sizeof(*ne) * (size_t)nc);
			if (!ne) {
				j->err = -ENOMEM;
				return;
			}
			jl->est = ne;
			jl->cap_est = nc;
		}
		if (j->verbose) {
			fprintf(stderr, "lane %d decay %d%s E %.3g: %.2f Hz %.4f:", lane, decay,
				impulse ? " imp" : "", e_bars, p->f_hz, p->zeta);
			for (int c = 0; c < n_sig; c++)
				fprintf(stderr, " %.3g", p->energy[c] / e_ch[c]);
			fprintf(stderr, "\n");
		}
		jl->est[jl->n_est++] = (struct wim_mode_estimate){ p->f_hz, p->zeta, en / e_bars,
								   p->energy[0] / e_ch[0], decay };
	}
}

static void joint_vehicle(void *ctx, const struct wim_vehicle_record *r, const struct wim_snippet *sn, int n)
{
	struct joint_ctx *j = ctx;
	if (r->n_axles < 1 || !(r->speed_kmh > 1))
		return;
	for (int i = 0; i < n && !j->err; i++) {
		const struct wim_snippet *s = &sn[i];
		int lane = lane_of_stream(j->cfg, s->stream_id);
		const struct wim_lane_cfg *lc = wim_config_lane(j->cfg, lane);
		if (!lc)
			continue;
		/* the last tyre in this snippet (a slow vehicle may span several events) has left the
		 * lamellae: half their span, half a long contact patch and a margin after its axle
		 * crossed the joint centre */
		const struct wim_joint_geometry *g = &lc->geom;
		double half_span =
			0.5 * (g->n_lamellae * g->lamella_width_m + (g->n_lamellae + 1) * g->gap_nominal_m);
		double t_end = (double)s->n_samples / s->sample_rate_hz;
		int last = -1;
		for (int a = 0; a < r->n_axles; a++)
			if ((double)(r->axles[a].t_ns - s->t0_ns) * 1e-9 < t_end)
				last = a;
		if (last < 0)
			continue;
		double t = (double)(r->axles[last].t_ns - s->t0_ns) * 1e-9 +
			   (half_span + 0.3) / (r->speed_kmh / 3.6) + 0.01;
		decay_from(j, lane, s, t, false);
	}
}

static void joint_event(void *ctx, int lane, int n_axles, const struct wim_snippet *s)
{
	struct joint_ctx *j = ctx;
	if (n_axles == 0 && !j->err && j->impulses)
		decay_from(j, lane, s, 0, true);
}

static int cmd_joint(const struct opts *o)
{
	if (!o->config)
		return usage_error("joint: --config CFG is required");
	if (o->n_captures < 1)
		return usage_error("joint: at least one capture");
	if (o->loads || o->speeds || o->method || o->id)
		return usage_error("joint: --loads, --speeds, --method and --id are for 'reference'");
	struct setup su;
	struct joint_ctx *j = calloc(1, sizeof(*j));
	int ret = 1;
	if (!j)
		return fail("out of memory");
	if ((ret = setup_load(o, &su)))
		goto free_all;
	ret = 1;
	/* the events from the main configuration alone, so that identifying again gives the same
	 * whatever modes an earlier run left in the site file */
	j->cfg = su.base;
	for (int i = 0; i < su.cfg->n_lanes; i++)
		if (lane_selected(o, su.cfg->lanes[i].lane))
			j->lanes[j->n_lanes++].lane = su.cfg->lanes[i].lane;
	j->impulses = !o->no_impulses;
	j->verbose = o->verbose;
	struct wim_pipeline_sink sink = { .ctx = j, .vehicle = joint_vehicle, .event = joint_event };
	for (int i = 0; i < o->n_captures; i++) {
		if (run_capture(su.base, o->captures[i], &sink))
			goto free_all;
		if (j->err) {
			fail("%s", wim_strerror(j->err));
			goto free_all;
		}
	}
	printf("wim-calibrate joint: %d capture%s; modes %g..%g Hz from the free decays after vehicles%s "
	       "(ESPRIT "
	       "on the lane sum, front/rear and bar sums), ranked by their share of the bar sums' energy "
	       "(bars_%%); lane_%%: their share of the lane sum's\n",
	       o->n_captures, o->n_captures == 1 ? "" : "s", MODE_F_MIN_HZ, MODE_F_MAX_HZ,
	       o->no_impulses ? "" : " and impulses");
	struct wim_mode_cluster cl[WIM_MAX_LANES][WIM_CFG_MAX_MODES];
	int ncl[WIM_MAX_LANES] = { 0 };
	for (int k = 0; k < j->n_lanes; k++) {
		struct joint_lane *jl = &j->lanes[k];
		if (jl->n_decays < 3) {
			fail("lane %d: %d usable free decays in the captures (%d events too short or not "
			     "free), at "
			     "least 3 needed: no data for this lane%s",
			     jl->lane, jl->n_decays, jl->n_skipped,
			     o->n_lanes ? "" : " (--lane selects lanes)");
			goto free_all;
		}
		int min_dec = jl->n_decays * 3 / 10 > 3 ? jl->n_decays * 3 / 10 : 3;
		int e = wim_mode_cluster(jl->est, jl->n_est, jl->n_decays, CLUSTER_TOL_REL, min_dec, cl[k],
					 o->max_modes, &ncl[k]);
		if (e || ncl[k] == 0) {
			fail("lane %d: no mode was found in %d or more of the %d decays", jl->lane, min_dec,
			     jl->n_decays);
			goto free_all;
		}
		printf("\nlane %d: %d free decays (%d after vehicles, %d after events without axles; %d "
		       "events too "
		       "short or not free), %d modes found in at least %d of them\n",
		       jl->lane, jl->n_decays, jl->n_decays - jl->n_impulses, jl->n_impulses, jl->n_skipped,
		       ncl[k], min_dec);
		printf("  %4s %9s %8s %17s %8s %8s %7s %8s %8s\n", "rank", "f_hz", "sd_hz", "range_hz",
		       "zeta", "sd", "decays", "bars_%", "lane_%");
		for (int m = 0; m < ncl[k]; m++) {
			const struct wim_mode_cluster *c = &cl[k][m];
			printf("  %4d %9.2f %8.2f %8.2f..%-8.2f %8.4f %8.4f %3d/%-3d %8.2f %8.2f\n", m + 1,
			       c->f_hz, c->f_sd_hz, c->f_min_hz, c->f_max_hz, c->zeta, c->zeta_sd,
			       c->n_decays, jl->n_decays, 100 * c->strength, 100 * c->aux);
		}
	}
	char summary[256], now[32];
	int w = snprintf(summary, sizeof(summary), "%s:", base_name(o->captures[0]));
	for (int k = 0; k < j->n_lanes; k++) {
		struct wim_site_lane *sl = wim_site_add_lane(su.site, j->lanes[k].lane);
		if (!sl) {
			fail("%s: too many lanes", su.site_path);
			goto free_all;
		}
		sl->has_modes = true;
		sl->n_modes = ncl[k];
		for (int m = 0; m < ncl[k]; m++)
			sl->modes[m] = (struct wim_mode_cfg){ cl[k][m].f_hz, cl[k][m].zeta };
		if (w >= 0 && (size_t)w < sizeof(summary))
			w += snprintf(summary + w, sizeof(summary) - (size_t)w,
				      " lane %d %d modes from %d decays, strongest %.2f Hz zeta %.4f;",
				      j->lanes[k].lane, ncl[k], j->lanes[k].n_decays, cl[k][0].f_hz,
				      cl[k][0].zeta);
	}
	now_utc(now, sizeof(now));
	wim_site_add_history(su.site, now, "wim-calibrate joint", summary);
	if (site_write(su.site, su.site_path))
		goto free_all;
	printf("\nwrote %s (modes ordered by strength: the first is the dominant mode)\n", su.site_path);
	ret = 0;
free_all:
	for (int k = 0; k < WIM_MAX_LANES; k++)
		free(j->lanes[k].est);
	free(j->work);
	free(j);
	setup_free(&su);
	return ret;
}

/* ------------------------------------------------------------------------------------------ */
/* steer: drift of the steer-axle load of loaded five-axle semi-trailers */

struct steer_lane {
	int lane;
	double *hist; /* ring of the last window first-axle loads */
	int n;
	double f_min, f_max, f_last;
	char last_time[40];
	int reported;
};

static int cmd_steer(const struct opts *o)
{
	if (o->n_captures != 1)
		return usage_error("steer: one records file (JSON lines) expected");
	if (o->config || o->loads || o->speeds || o->output)
		return usage_error("steer: only --target-kn, --window and --every apply");
	const char *path = o->captures[0];
	FILE *f = fopen(path, "r");
	if (!f)
		return fail("%s: %s", path, strerror(errno));
	struct steer_lane sl[WIM_MAX_LANES];
	int nsl = 0, ret = 1, line = 0, used = 0, total = 0;
	memset(sl, 0, sizeof(sl));
	double *tmp = malloc(sizeof(double) * (size_t)o->window);
	char *buf = NULL;
	size_t cap = 0;
	ssize_t got;
	struct wim_vehicle_record *r = malloc(sizeof(*r));
	if (!tmp || !r) {
		fail("out of memory");
		goto free_all;
	}
	printf("wim-calibrate steer: %s, loaded 5-axle Sattel-Kfz (gross > 300 kN), running median of the "
	       "last %d steer-axle loads against %.2f kN (a report: no calibration is changed)\n",
	       path, o->window, o->target_kn);
	printf("  %4s %-27s %6s %10s %8s\n", "lane", "time", "n", "median_kn", "factor");
	while ((got = getline(&buf, &cap, f)) > 0) {
		line++;
		if (got <= 1)
			continue;
		struct wim_diag d = { 0 };
		if (wim_record_from_json(buf, (size_t)got, r, &d)) {
			fail("%s:%d: %s", path, line, d.msg);
			goto free_all;
		}
		total++;
		if (r->n_axles != 5 || strcmp(r->class_tls, "Sattel-Kfz") || !(r->gvw_kn > 300) || !r->valid)
			continue;
		struct steer_lane *l = NULL;
		for (int i = 0; i < nsl; i++)
			if (sl[i].lane == r->lane)
				l = &sl[i];
		if (!l) {
			if (nsl == WIM_MAX_LANES)
				continue;
			l = &sl[nsl++];
			l->lane = r->lane;
			l->f_min = INFINITY;
			l->f_max = -INFINITY;
			if (!(l->hist = malloc(sizeof(double) * (size_t)o->window))) {
				fail("out of memory");
				goto free_all;
			}
		}
		used++;
		l->hist[l->n % o->window] = r->axles[0].load_kn;
		l->n++;
		int k = l->n < o->window ? l->n : o->window;
		if (k < 10)
			continue;
		memcpy(tmp, l->hist, sizeof(double) * (size_t)k);
		double med = wim_median_inplace(tmp, k), fac = o->target_kn / med;
		l->f_last = fac;
		l->f_min = fmin(l->f_min, fac);
		l->f_max = fmax(l->f_max, fac);
		wim_time_format_utc(r->t_ns, l->last_time, sizeof(l->last_time));
		if ((l->n - 10) % o->every == 0) {
			printf("  %4d %-27s %6d %10.2f %8.4f\n", l->lane, l->last_time, l->n, med, fac);
			l->reported = 1;
		}
	}
	printf("%d records, %d loaded 5-axle semi-trailers\n", total, used);
	for (int i = 0; i < nsl; i++) {
		if (sl[i].n >= 10)
			printf("  lane %d: %d trucks, factor now %.4f (range %.4f..%.4f over time)%s\n",
			       sl[i].lane, sl[i].n, sl[i].f_last, sl[i].f_min, sl[i].f_max,
			       fabs(sl[i].f_last - 1) > 0.05 ? ": drift beyond 5 %, check the calibration"
							     : "");
		else
			printf("  lane %d: %d trucks, fewer than 10: no median yet\n", sl[i].lane, sl[i].n);
	}
	ret = 0;
free_all:
	for (int i = 0; i < nsl; i++)
		free(sl[i].hist);
	free(tmp);
	free(r);
	free(buf);
	fclose(f);
	return ret;
}

/* ------------------------------------------------------------------------------------------ */

/* ------------------------------------------------------------------------------------------ */
/* response: the joint's response model from hammer hits */

#define RESP_LEAD 20 /* samples of rest kept before a hit in its fit window */
#define RESP_FIT_N 2000 /* samples of a hit's fit window at most */
#define RESP_FIT_MIN 400 /* and at least */
#define RESP_DECAY_N 1500 /* samples of a hit's free decay for ESPRIT at most */
#define RESP_F_MIN_HZ 40.0
#define RESP_ZETA_MAX 0.2

struct resp_hit {
	int lamella; /* 0-based */
	double s;
	int m; /* samples */
	double *f; /* m, kN */
	double *y; /* n_out × m, kN, tared */
};

struct resp_lane {
	int lane, n_out;
	double rate_hz, segment_length_m;
	struct wim_esprit_acc *acc;
	struct resp_hit *hits;
	int n_hits, cap_hits, n_short, n_double, n_unmatched;
	double noise_e; /* Σ over hits and bearings of the idle variance times the window's samples */
};

struct resp_ctx {
	const struct wim_config *cfg;
	const struct wim_hammer_hit *log;
	int n_log;
	bool *used;
	struct resp_lane lanes[WIM_MAX_LANES];
	int n_lanes, rows, err;
	bool verbose;
};

static int parse_hit(const char *line, size_t len, void *elem, struct wim_diag *d)
{
	return wim_hammer_from_json(line, len, elem, d);
}

static int hammer_read(const char *path, struct wim_hammer_hit **ret, int *ret_n)
{
	struct wim_diag d = { 0 };
	if (wim_jsonl_read(path, sizeof(**ret), parse_hit, (void **)ret, ret_n, &d))
		return diag_fail(&d);
	if (*ret_n == 0) {
		free(*ret);
		*ret = NULL;
		return fail("%s: no hits", path);
	}
	return 0;
}

static void resp_event(void *ctx, int lane, int n_axles, const struct wim_snippet *s)
{
	struct resp_ctx *c = ctx;
	struct resp_lane *rl = NULL;
	for (int i = 0; i < c->n_lanes; i++)
		if (c->lanes[i].lane == lane)
			rl = &c->lanes[i];
	const struct wim_lane_cfg *lc = wim_config_lane(c->cfg, lane);
	if (!rl || !lc || n_axles != 0 || c->err || s->sample_rate_hz == 0)
		return;
	int no = 2 * lc->geom.n_bars, n = s->n_samples;
	double rate = s->sample_rate_hz;
	int64_t t_end = s->t0_ns + (int64_t)(1e9 * n / rate);
	int k = -1, n_in = 0;
	for (int i = 0; i < c->n_log; i++)
		if (c->log[i].lane == lane && c->log[i].t_ns >= s->t0_ns && c->log[i].t_ns < t_end) {
			c->used[i] = true; /* in an event: not "in no event" whatever becomes of it */
			n_in++;
			if (k < 0)
				k = i;
		}
	if (k < 0)
		return;
	if (n_in > 1) { /* two hits in one event: their responses overlap */
		rl->n_double++;
		return;
	}
	const struct wim_hammer_hit *h = &c->log[k];
	int i_hit = (int)floor((double)(h->t_ns - s->t0_ns) * 1e-9 * rate);
	int n_tare = (int)(0.5 * c->cfg->processing.pre_s * rate);
	if (n_tare > i_hit - RESP_LEAD)
		n_tare = i_hit - RESP_LEAD;
	int i0 = i_hit - RESP_LEAD, m = n - i0 < RESP_FIT_N ? n - i0 : RESP_FIT_N;
	if (s->n_channels < no || n_tare < 10 || m < RESP_FIT_MIN || h->lamella > lc->geom.n_lamellae) {
		rl->n_short++;
		return;
	}
	if (rl->n_hits == rl->cap_hits) {
		int nc = rl->cap_hits ? 2 * rl->cap_hits : 64;
		struct resp_hit *nh = realloc(rl->hits, sizeof(*nh) * (size_t)nc);
		if (!nh) {
			c->err = -ENOMEM;
			return;
		}
		rl->hits = nh;
		rl->cap_hits = nc;
	}
	struct resp_hit *rh = &rl->hits[rl->n_hits];
	rh->f = malloc(sizeof(double) * (size_t)m);
	rh->y = malloc(sizeof(double) * (size_t)m * no);
	if (!rh->f || !rh->y) {
		free(rh->f);
		free(rh->y);
		c->err = -ENOMEM;
		return;
	}
	rl->n_hits++;
	rh->m = m;
	rh->lamella = h->lamella - 1;
	rh->s = h->y_m / lc->geom.segment_length_m - 0.5;
	wim_hammer_force(h, s->t0_ns + (int64_t)(1e9 * i0 / rate), rate, rh->f, m);
	for (int o = 0; o < no; o++) {
		double tare = 0, var = 0;
		for (int i = 0; i < n_tare; i++)
			tare += s->samples[(size_t)i * s->n_channels + o];
		tare /= n_tare;
		for (int i = 0; i < n_tare; i++) {
			double v = s->samples[(size_t)i * s->n_channels + o] - tare;
			var += v * v;
		}
		rl->noise_e += var / (n_tare - 1) * m;
		for (int i = 0; i < m; i++)
			rh->y[(size_t)o * m + i] = s->samples[(size_t)(i0 + i) * s->n_channels + o] - tare;
	}
	rl->n_out = no;
	rl->rate_hz = rate;
	rl->segment_length_m = lc->geom.segment_length_m;
	/* the free decay once the hammer has left */
	int d0 = RESP_LEAD + (int)ceil(h->duration_ms * 1e-3 * rate) + 1, nd = m - d0;
	if (nd > RESP_DECAY_N)
		nd = RESP_DECAY_N;
	bool decay = nd >= 2 * c->rows;
	for (int o = 0; decay && o < no; o++)
		wim_esprit_acc_add(rl->acc, rh->y + (size_t)o * m + d0, nd);
	if (c->verbose)
		fprintf(stderr, "lane %d hit %d: lamella %d, s %+.3f, %.1f kN, %d samples%s\n", lane,
			rl->n_hits, h->lamella, rh->s, h->force_kn, m,
			decay ? "" : " (decay too short for ESPRIT)");
}

/* the model's misfit over the hits: rms over their signal */
static double resp_residual(const struct wim_response *r, const struct resp_lane *rl, double *ret_noise_rel)
{
	int ni = wim_response_n_in(r);
	double se = 0, sy = 0;
	for (int h = 0; h < rl->n_hits; h++) {
		const struct resp_hit *rh = &rl->hits[h];
		double *u = calloc((size_t)ni * rh->m, sizeof(double)),
		       *y = malloc(sizeof(double) * rh->m * r->n_out);
		if (!u || !y) {
			free(u);
			free(y);
			return NAN;
		}
		double sk = 1;
		for (int e = 0; e < WIM_RESP_POWERS; e++, sk *= rh->s)
			for (int i = 0; i < rh->m; i++)
				u[(size_t)(rh->lamella * WIM_RESP_POWERS + e) * rh->m + i] = rh->f[i] * sk;
		wim_response_apply(r, u, rh->m, y);
		for (size_t i = 0; i < (size_t)rh->m * r->n_out; i++) {
			se += (y[i] - rh->y[i]) * (y[i] - rh->y[i]);
			sy += rh->y[i] * rh->y[i];
		}
		free(u);
		free(y);
	}
	*ret_noise_rel = sy > 0 ? sqrt(rl->noise_e / sy) : NAN;
	return sy > 0 ? sqrt(se / sy) : NAN;
}

static int cmd_response(const struct opts *o)
{
	if (!o->config || !o->hammer || !o->output)
		return usage_error("response: --config CFG, --hammer LOG and -o RESPONSE.jsonl are required");
	if (o->n_captures < 1)
		return usage_error("response: at least one capture");
	if (o->order >= o->rows - 1)
		return usage_error("response: --order must be below --rows minus 1");
	struct wim_diag d = { 0 };
	struct wim_config *cfg = malloc(sizeof(*cfg));
	struct resp_ctx *c = calloc(1, sizeof(*c));
	struct wim_hammer_hit *log = NULL;
	FILE *out = NULL;
	char tmp[WIM_CFG_PATH_LEN + 16];
	int ret = 1;
	tmp[0] = 0;
	if (!cfg || !c) {
		ret = fail("out of memory");
		goto free_all;
	}
	if (wim_config_load_base(o->config, cfg, &d)) {
		ret = diag_fail(&d);
		goto free_all;
	}
	for (int i = 0; i < o->n_lanes; i++)
		if (!wim_config_lane(cfg, o->lanes[i])) {
			ret = fail("--lane %d: lane %d is not configured in %s", o->lanes[i], o->lanes[i],
				   o->config);
			goto free_all;
		}
	if ((ret = hammer_read(o->hammer, &log, &c->n_log)))
		goto free_all;
	ret = 1;
	c->cfg = cfg;
	c->log = log;
	c->rows = o->rows;
	c->verbose = o->verbose;
	c->used = calloc((size_t)c->n_log, sizeof(bool));
	if (!c->used) {
		ret = fail("out of memory");
		goto free_all;
	}
	for (int i = 0; i < cfg->n_lanes; i++) {
		if (!lane_selected(o, cfg->lanes[i].lane))
			continue;
		struct resp_lane *rl = &c->lanes[c->n_lanes++];
		rl->lane = cfg->lanes[i].lane;
		if (wim_esprit_acc_create(o->rows, &rl->acc)) {
			ret = fail("out of memory");
			goto free_all;
		}
	}
	struct wim_pipeline_sink sink = { .ctx = c, .event = resp_event };
	for (int i = 0; i < o->n_captures; i++) {
		if (run_capture(cfg, o->captures[i], &sink))
			goto free_all;
		if (c->err) {
			fail("%s", wim_strerror(c->err));
			goto free_all;
		}
	}
	for (int i = 0; i < c->n_log; i++)
		if (!c->used[i])
			for (int k = 0; k < c->n_lanes; k++)
				if (c->lanes[k].lane == log[i].lane)
					c->lanes[k].n_unmatched++;
	snprintf(tmp, sizeof(tmp), "%s.tmp", o->output);
	if (!(out = fopen(tmp, "w"))) {
		fail("%s: %s", tmp, strerror(errno));
		tmp[0] = 0;
		goto free_all;
	}
	printf("wim-calibrate response: %d capture%s, %d hits in %s\n", o->n_captures,
	       o->n_captures == 1 ? "" : "s", c->n_log, o->hammer);
	for (int k = 0; k < c->n_lanes; k++) {
		struct resp_lane *rl = &c->lanes[k];
		printf("\nlane %d: %d hits fitted (%d in events with another hit, %d too close to the "
		       "event's "
		       "edges, %d in no event without axles), %d free decays\n",
		       rl->lane, rl->n_hits, rl->n_double, rl->n_short, rl->n_unmatched,
		       wim_esprit_acc_decays(rl->acc) / (rl->n_out ? rl->n_out : 1));
		struct wim_pole poles[2 * WIM_RESP_MAX_MODES];
		int np = 0;
		double ratio = 0;
		if (rl->n_hits < 3 * WIM_RESP_POWERS || wim_esprit_acc_decays(rl->acc) == 0 ||
		    wim_esprit_acc_poles(rl->acc, 1 / rl->rate_hz, o->order, poles, 2 * WIM_RESP_MAX_MODES,
					 &np, &ratio)) {
			fail("lane %d: %d usable hits, at least %d needed (and free decays of %d samples)",
			     rl->lane, rl->n_hits, 3 * WIM_RESP_POWERS, 2 * o->rows);
			goto free_all;
		}
		struct wim_resp_mode modes[WIM_RESP_MAX_MODES];
		int nm = 0;
		for (int q = 0; q < np && nm < WIM_RESP_MAX_MODES; q++)
			if (poles[q].f_hz >= RESP_F_MIN_HZ && poles[q].f_hz < 0.45 * rl->rate_hz &&
			    poles[q].zeta > 0 && poles[q].zeta <= RESP_ZETA_MAX)
				modes[nm++] = (struct wim_resp_mode){ poles[q].f_hz, poles[q].zeta };
		struct wim_response r;
		struct wim_response_fit *fit = NULL;
		int rank = 0, e;
		if ((e = wim_response_init(&r, rl->n_out, wim_config_lane(cfg, rl->lane)->geom.n_lamellae,
					   rl->rate_hz, modes, nm)) ||
		    (e = wim_response_fit_create(&r, &fit))) {
			fail("lane %d: %s", rl->lane, wim_strerror(e));
			wim_response_free(&r);
			goto free_all;
		}
		for (int h = 0; h < rl->n_hits && !e; h++)
			e = wim_response_fit_add_hit(fit, rl->hits[h].lamella, rl->hits[h].s, rl->hits[h].f,
						     rl->hits[h].m, rl->hits[h].y);
		if (!e)
			e = wim_response_fit_solve(fit, &r, &rank);
		wim_response_fit_free(fit);
		if (e) {
			fail("lane %d: %s", rl->lane,
			     e == -EDOM ? "fewer than five places hit on some lamella" : wim_strerror(e));
			wim_response_free(&r);
			goto free_all;
		}
		double noise_rel = NAN;
		struct wim_response_info info = { .lane = rl->lane,
						  .segment_length_m = rl->segment_length_m,
						  .n_hits = rl->n_hits,
						  .residual_rel = resp_residual(&r, rl, &noise_rel) };
		printf("  %d modes (ESPRIT order %d over %d rows; singular value %d over %d: %.2e):", nm,
		       o->order, o->rows, o->order + 1, o->order, ratio);
		for (int q = 0; q < nm; q++)
			printf("%s %.2f:%.4f", q % 8 ? "" : "\n   ", modes[q].f_hz, modes[q].zeta);
		printf("\n  %d of %d coefficients per bearing determined; misfit over the hits' signal "
		       "%.3f %% (rms; the load cells' idle noise over it %.3f %%)\n",
		       rank, wim_response_n_in(&r) * wim_response_per_input(&r), 100 * info.residual_rel,
		       100 * noise_rel);
		char *line = wim_response_to_json(&r, &info);
		wim_response_free(&r);
		if (!line || fprintf(out, "%s\n", line) < 0) {
			free(line);
			fail("%s: %s", tmp, strerror(errno));
			goto free_all;
		}
		free(line);
	}
	bool ok = fclose(out) == 0;
	out = NULL;
	if (!ok || rename(tmp, o->output) != 0) {
		fail("%s: %s", o->output, strerror(errno));
		goto free_all;
	}
	tmp[0] = 0;
	printf("\nwrote %s\n", o->output);
	ret = 0;
free_all:
	if (out)
		fclose(out);
	if (tmp[0])
		unlink(tmp);
	if (c) {
		for (int k = 0; k < c->n_lanes; k++) {
			for (int h = 0; h < c->lanes[k].n_hits; h++) {
				free(c->lanes[k].hits[h].f);
				free(c->lanes[k].hits[h].y);
			}
			free(c->lanes[k].hits);
			wim_esprit_acc_free(c->lanes[k].acc);
		}
		free(c->used);
	}
	free(c);
	free(cfg);
	free(log);
	return ret;
}

int main(int argc, char **argv)
{
	if (argc < 2)
		return usage_error("a command is needed");
	const char *cmd = argv[1];
	if (!strcmp(cmd, "--help") || !strcmp(cmd, "-h") || !strcmp(cmd, "help")) {
		fputs(usage_text, stdout);
		return 0;
	}
	if (!strcmp(cmd, "--version")) {
		printf("wim-calibrate %s\n", WIM_VERSION);
		return 0;
	}
	struct opts o;
	int r = parse_opts(argc - 1, argv + 1, &o);
	if (r)
		return r;
	if (!strcmp(cmd, "reference"))
		return cmd_reference(&o);
	if (!strcmp(cmd, "joint"))
		return cmd_joint(&o);
	if (!strcmp(cmd, "response"))
		return cmd_response(&o);
	if (!strcmp(cmd, "steer"))
		return cmd_steer(&o);
	return usage_error("unknown command '%s'", cmd);
}
