/* test_config.c: the shipped configurations load and validate, every kind of error names the
 * exact file:line:column, absent sections get their defaults, tables given replace the
 * default ones, relative paths follow the configuration file. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>
#include <math.h>
#include <sys/stat.h>
#include <unistd.h>

#include "wim/config.h"
#include "wim_build_config.h"

#define T_KN 9.80665

/* a complete, minimal configuration: 12 lines, positions below count from it */
#define BASE                                                                                                 \
	"station:\n"                                                                                         \
	"  id: T-1\n"                                                                                        \
	"lanes:\n"                                                                                           \
	"  - lane: 1\n"                                                                                      \
	"    channels:\n"                                                                                    \
	"      - {name: B1F, stream: 1, index: 0, bar: 1, end: front}\n"                                     \
	"      - {name: B1R, stream: 1, index: 1, bar: 1, end: rear}\n"                                      \
	"      - {name: B2F, stream: 1, index: 2, bar: 2, end: front}\n"                                     \
	"      - {name: B2R, stream: 1, index: 3, bar: 2, end: rear}\n"                                      \
	"      - {name: B3F, stream: 1, index: 4, bar: 3, end: front}\n"                                     \
	"      - {name: B3R, stream: 1, index: 5, bar: 3, end: rear}\n"                                      \
	"      - {name: GAP, stream: 1, index: 6, end: gap}\n"

static struct wim_config cfg, def;

static int load(const char *text, struct wim_diag *d)
{
	memset(d, 0, sizeof(*d));
	return wim_config_load_string("t.yaml", text, strlen(text), &cfg, d);
}

/* the error must be exactly "t.yaml:line:column: ..." with msg containing what */
static void expect_error(const char *text, int line, int column, const char *what)
{
	struct wim_diag d;
	int r = load(text, &d);
	char buf[1024];
	wim_diag_format(&d, buf, sizeof(buf));
	if (r != -EINVAL || d.line != line || d.column != column || !strstr(d.msg, what))
		fprintf(stderr, "got %d '%s', want %d:%d '%s'\n", r, buf, line, column, what);
	assert_int_equal(r, -EINVAL);
	assert_string_equal(d.file, "t.yaml");
	assert_int_equal(d.line, line);
	assert_int_equal(d.column, column);
	assert_non_null(strstr(d.msg, what));
	char prefix[64];
	snprintf(prefix, sizeof(prefix), "t.yaml:%d:%d: ", line, column);
	assert_memory_equal(buf, prefix, strlen(prefix));
}

static void shipped_configs(void **state)
{
	struct wim_diag d = { 0 };
	char buf[1024];
	int r = wim_config_load(WIM_SOURCE_ROOT "/config/wimd.example.yaml", &cfg, &d);
	if (r)
		fprintf(stderr, "%s\n", wim_diag_format(&d, buf, sizeof(buf)));
	assert_int_equal(r, 0);
	assert_int_equal(wim_config_validate(&cfg, &d), 0);
	assert_string_equal(cfg.station.id, "A9-BW402e");
	assert_int_equal(cfg.n_lanes, 2);
	assert_int_equal(cfg.n_channels, 14);
	assert_int_equal(cfg.lanes[0].n_modes, 3);
	assert_int_equal(cfg.lanes[0].cal.n_points, 3);
	assert_int_equal(cfg.n_sources, 1);
	assert_int_equal(cfg.sources[0].kind, WIM_SRC_UDP);
	assert_int_equal(cfg.sources[0].port, 5500);
	assert_int_equal(cfg.sources[0].n_allowed, 1);
	assert_true(cfg.dds.enabled && cfg.mqtt.enabled);
	assert_string_equal(cfg.archive.path, "/var/lib/wimd/wimd.sqlite");
	assert_int_equal(cfg.logging.level, 6);
	/* the example writes the default limits out: they must agree */
	wim_config_defaults(&def);
	const struct wim_limits_cfg *a = &cfg.limits, *b = &def.limits;
	assert_float_equal(a->single_axle_kn, b->single_axle_kn, 0.006);
	assert_float_equal(a->drive_axle_kn, b->drive_axle_kn, 0.006);
	assert_float_equal(a->tolerance_rel, b->tolerance_rel, 1e-12);
	assert_int_equal(a->n_groups, b->n_groups);
	for (int i = 0; i < a->n_groups; i++) {
		assert_int_equal(a->groups[i].n_axles, b->groups[i].n_axles);
		assert_float_equal(a->groups[i].spacing_min_m, b->groups[i].spacing_min_m, 1e-12);
		assert_float_equal(a->groups[i].spacing_max_m, b->groups[i].spacing_max_m, 1e-12);
		assert_float_equal(a->groups[i].limit_kn, b->groups[i].limit_kn, 0.006);
	}
	for (size_t i = 0; i < WIM_ARRAY_SIZE(a->gross_kn); i++)
		assert_float_equal(a->gross_kn[i], b->gross_kn[i], 0.006);
	assert_memory_equal(&cfg.processing, &def.processing, sizeof(def.processing));
	assert_memory_equal(&cfg.classification, &def.classification, sizeof(def.classification));

	r = wim_config_load(WIM_SOURCE_ROOT "/config/demo.yaml", &cfg, &d);
	if (r)
		fprintf(stderr, "%s\n", wim_diag_format(&d, buf, sizeof(buf)));
	assert_int_equal(r, 0);
	assert_int_equal(cfg.n_lanes, 2);
	assert_int_equal(cfg.n_channels, 14);
	for (int i = 0; i < cfg.n_channels; i++) {
		const struct wim_channel_cfg *ch = &cfg.channels[i];
		int lane = i / 7 + 1, k = i % 7;
		char name[32];
		if (k < 6)
			snprintf(name, sizeof(name), "L%d_B%d_%c", lane, k / 2 + 1, k % 2 ? 'R' : 'F');
		else
			snprintf(name, sizeof(name), "L%d_GAP", lane);
		/* as the rig names and orders them (lib/sim/rig.c) */
		assert_string_equal(ch->name, name);
		assert_int_equal(ch->lane, lane);
		assert_int_equal((int)ch->stream_id, lane);
		assert_int_equal(ch->index, k);
		assert_int_equal(ch->bar, k < 6 ? k / 2 + 1 : 0);
	}
	struct wim_joint_geometry g;
	wim_joint_geometry_default(&g);
	assert_memory_equal(&cfg.lanes[0].geom, &g, sizeof(g));
	g.segment_y0_m = 3.75;
	assert_memory_equal(&cfg.lanes[1].geom, &g, sizeof(g));
	assert_int_equal(cfg.sources[0].kind, WIM_SRC_SIM);
	assert_string_equal(cfg.sources[0].scenario, WIM_SOURCE_ROOT "/config/scenarios/traffic.yaml");
	assert_true(cfg.sources[0].rate == 1.0);
	assert_string_equal(cfg.archive.path, WIM_SOURCE_ROOT "/config/demo-archive.sqlite");
	assert_true(cfg.dds.enabled);
	assert_true(cfg.mqtt.enabled);
	assert_string_equal(cfg.mqtt.host, "127.0.0.1");
	assert_int_equal(cfg.mqtt.port, 1883);
}

static void defaults_for_absent_sections(void **state)
{
	struct wim_diag d;
	assert_int_equal(load(BASE, &d), 0);
	wim_config_defaults(&def);
	assert_memory_equal(&cfg.processing, &def.processing, sizeof(def.processing));
	assert_memory_equal(&cfg.classification, &def.classification, sizeof(def.classification));
	assert_memory_equal(&cfg.limits, &def.limits, sizeof(def.limits));
	assert_memory_equal(&cfg.dds, &def.dds, sizeof(def.dds));
	assert_memory_equal(&cfg.archive, &def.archive, sizeof(def.archive)); /* "t.yaml": no directory */
	assert_memory_equal(&cfg.logging, &def.logging, sizeof(def.logging));
	assert_memory_equal(&cfg.daemon, &def.daemon, sizeof(def.daemon));
	assert_false(cfg.mqtt.enabled);
	assert_string_equal(cfg.mqtt.client_id, "wimd-T-1");
	assert_int_equal(cfg.n_sources, 0);
	/* the values the brief fixes */
	assert_true(def.processing.method == WIM_METHOD_AREA);
	assert_true(def.processing.detect_on_kn == 0.8 && def.processing.detect_off_kn == 0.4);
	assert_true(def.processing.track_single_m == 2.05 && def.processing.gap_max_mm == 400);
	assert_float_equal(def.limits.single_axle_kn, 98.0665, 1e-9);
	assert_float_equal(def.limits.gross_kn[5], 40 * T_KN, 1e-9);
	assert_string_equal(def.archive.path, "wimd.sqlite");
	assert_true(def.archive.retention_days == 365 && def.archive.snippets && def.archive.batch_max == 64);
	assert_int_equal(def.mqtt.port, 1883);
	assert_int_equal(def.mqtt.qos, 1);
	assert_int_equal(def.mqtt.keepalive_s, 30);
	assert_true(def.mqtt.reconnect_min_s == 1 && def.mqtt.reconnect_max_s == 60);
	assert_int_equal(def.dds.domain_id, 0);
	assert_string_equal(def.dds.topic_prefix, "wim_");
	assert_int_equal(def.dds.history_depth, 16);
	assert_int_equal(def.logging.level, 6);
	assert_int_equal(def.logging.target, WIM_LOG_AUTO);
	assert_true(def.daemon.status_interval_s == 10);
	/* the lane takes the default joint and calibration */
	struct wim_joint_geometry g;
	wim_joint_geometry_default(&g);
	assert_memory_equal(&cfg.lanes[0].geom, &g, sizeof(g));
	assert_true(cfg.lanes[0].cal.factor == 1.0);
	assert_true(cfg.channels[0].scale == 1.0 && cfg.channels[0].range_kn == 500);
	assert_int_equal(cfg.channels[6].end, WIM_END_GAP);
	assert_ptr_equal(wim_config_lane(&cfg, 1), &cfg.lanes[0]);
	assert_null(wim_config_lane(&cfg, 2));
	assert_string_equal(wim_method_str(WIM_METHOD_SEED001), "seed001");
}

static void errors_with_positions(void **state)
{
	/* a wrong type */
	expect_error(BASE "processing:\n  detect_on_kn: high\n", 14, 17,
		     "'detect_on_kn' must be a number, got 'high'");
	/* out of range */
	expect_error(BASE "outputs:\n  mqtt:\n    qos: 3\n", 15, 10, "'qos' = 3 out of range [0, 2]");
	/* limits below which no vehicle keeps two axles, or every axle's event is cut */
	expect_error(BASE "processing:\n  max_axle_gap_s: 0.1\n", 14, 19,
		     "'max_axle_gap_s' = 0.1 out of range [0.5, 10]");
	expect_error(BASE "processing:\n  speed_tolerance_rel: 0\n", 14, 24,
		     "'speed_tolerance_rel' = 0 out of range [0.01, 1]");
	expect_error(BASE "processing:\n  max_event_s: 0.8\n", 14, 16,
		     "max_event_s 0.8 must be at least pre_s 0.2 + 1 s");
	/* the blend zone starts where the centroid alone ends */
	expect_error(BASE "processing:\n  level_blend_max_kmh: 60\n", 14, 24,
		     "level_blend_max_kmh 60 must be at least level_speed_max_kmh 70");
	const char *one_lamella = "station:\n"
				  "  id: T-1\n"
				  "lanes:\n"
				  "  - lane: 1\n"
				  "    joint: {n_lamellae: 1}\n"
				  "    channels:\n"
				  "      - {name: B1F, stream: 1, index: 0, bar: 1, end: front}\n";
	expect_error(one_lamella, 5, 25, "'n_lamellae' = 1 out of range [2, 4]");
	/* an unknown key, also in a nested mapping and at the top */
	expect_error(BASE "archive:\n  pathh: x.sqlite\n", 14, 3, "unknown key 'pathh'");
	expect_error(BASE "processing:\n  method: area\nlimit:\n  single_axle_kn: 90\n", 15, 1,
		     "unknown key 'limit'");
	/* a lane missing a channel: B2R taken out */
	const char *missing = "station:\n"
			      "  id: T-1\n"
			      "lanes:\n"
			      "  - lane: 1\n"
			      "    channels:\n"
			      "      - {name: B1F, stream: 1, index: 0, bar: 1, end: front}\n"
			      "      - {name: B1R, stream: 1, index: 1, bar: 1, end: rear}\n"
			      "      - {name: B2F, stream: 1, index: 2, bar: 2, end: front}\n"
			      "      - {name: B3F, stream: 1, index: 4, bar: 3, end: front}\n"
			      "      - {name: B3R, stream: 1, index: 5, bar: 3, end: rear}\n";
	expect_error(missing, 6, 7, "lane 1: no rear channel for bar 2");
	/* two channels on one stream index: B2F on index 1 */
	const char *twice = "station:\n"
			    "  id: T-1\n"
			    "lanes:\n"
			    "  - lane: 1\n"
			    "    channels:\n"
			    "      - {name: B1F, stream: 1, index: 0, bar: 1, end: front}\n"
			    "      - {name: B1R, stream: 1, index: 1, bar: 1, end: rear}\n"
			    "      - {name: B2F, stream: 1, index: 1, bar: 2, end: front}\n";
	expect_error(twice, 8, 39, "channel 'B2F': stream 1 index 1 is already channel 'B1R'");
	/* an unknown source kind */
	expect_error(BASE "sources:\n  - name: s\n    kind: serial\n", 15, 11,
		     "'kind' must be one of: udp, tcp, file, sim");
	/* a missing file */
	expect_error(BASE "sources:\n  - name: s\n    kind: sim\n    scenario: nowhere/none.yaml\n", 16, 15,
		     "'scenario': cannot read 'nowhere/none.yaml'");
	struct wim_diag d = { 0 };
	assert_int_equal(wim_config_load("/nonexistent/wimd.yaml", &cfg, &d), -ENOENT);
	assert_string_equal(d.file, "/nonexistent/wimd.yaml");
	/* a YAML syntax error */
	expect_error(BASE "processing: {method: area\n", 14, 1, "YAML syntax");
}

static void more_cross_checks(void **state)
{
	/* a bar the geometry does not have */
	expect_error(BASE "      - {name: B4F, stream: 1, index: 7, bar: 4, end: front}\n", 13, 47,
		     "bar 4, but lane 1 has bars 1..3");
	/* a second gap channel */
	expect_error(BASE "      - {name: GAP2, stream: 1, index: 7, end: gap}\n", 13, 9,
		     "already has a gap channel ('GAP')");
	/* a name used twice */
	expect_error(BASE "      - {name: GAP, stream: 2, index: 0, bar: 1, end: front}\n", 13, 16,
		     "channel name 'GAP' is used twice");
	/* calibration points must ascend */
	expect_error("station: {id: T}\n"
		     "lanes:\n"
		     "  - lane: 1\n"
		     "    calibration:\n"
		     "      points:\n"
		     "        - {speed_kmh: 80, factor: 1.0}\n"
		     "        - {speed_kmh: 60, factor: 1.1}\n"
		     "    channels: [{name: x, stream: 9, index: 0, bar: 1, end: front}]\n",
		     7, 11, "calibration points must have ascending speed_kmh (60 after 80)");
	/* what a source kind needs, and what it does not take */
	expect_error(BASE "sources:\n  - name: s\n    kind: udp\n", 14, 5,
		     "source 's' (udp): 'port' is required");
	expect_error(BASE "sources:\n  - {name: s, kind: tcp, port: 5501}\n", 14, 5,
		     "source 's' (tcp): 'address' is required");
	expect_error(BASE "sources:\n  - {name: s, kind: udp, port: 5500, path: x.wcap}\n", 14, 38,
		     "'path' does not apply to a udp source");
	expect_error(BASE "sources:\n  - {name: s, kind: file}\n", 14, 5,
		     "source 's' (file): 'path' is required");
	expect_error(BASE "sources:\n  - {name: s, kind: udp, port: 1}\n  - {name: s, kind: udp, port: 2}\n",
		     15, 12, "source name 's' is used twice");
	expect_error(BASE "sources:\n  - {name: s, kind: udp, port: 1, allowed: [daq.local]}\n", 14, 45,
		     "'allowed' entries must be IPv4 or IPv6 addresses");
	/* MQTT TLS needs its CA file */
	expect_error(BASE "outputs:\n  mqtt:\n    tls: true\n", 15, 10, "tls needs 'ca_file'");
	/* overlapping lane segments */
	expect_error("station: {id: T}\n"
		     "lanes:\n"
		     "  - {lane: 1, channels: [{name: y, stream: 8, index: 0, bar: 1, end: front}]}\n"
		     "  - lane: 2\n"
		     "    joint: {segment_y0_m: 2.0}\n"
		     "    channels: [{name: x, stream: 9, index: 0, bar: 1, end: front}]\n",
		     5, 12, "lane 2: segment [2, 5.75] m overlaps lane 1's [0, 3.75] m");
	/* a lane twice */
	expect_error(BASE "  - {lane: 1, channels: [{name: y, stream: 8, index: 0, bar: 1, end: front}]}\n",
		     13, 12, "lane 1 is configured twice");
	/* hysteresis the wrong way round */
	expect_error(BASE "processing: {detect_on_kn: 1, detect_off_kn: 2}\n", 13, 46,
		     "must not exceed detect_on_kn");
	/* only the methods that exist */
	expect_error(BASE "processing: {method: modal}\n", 13, 22, "must be one of: area, seed001, peak");
	/* a rule's spacings must match its axle count */
	expect_error(
		BASE
		"classification:\n  tls:\n    rules:\n      - {class: X, axles: 3, spacing_m: [[1, 2]]}\n",
		16, 41, "'spacing_m' needs a fixed axle count");
	/* a TLS class without its 5+1 group */
	expect_error(BASE "classification:\n  tls:\n    rules:\n      - {class: Tram, axles: 4}\n", 16, 9,
		     "no TLS 5+1 group for TLS 8+1 class 'Tram'");
	expect_error(BASE "classification:\n  fhwa: {fallback: x}\n", 14, 20, "fallback 'x' is not a class");
	/* lanes are required */
	expect_error("station: {id: T}\n", 1, 1, "missing required key 'lanes'");
	/* without a file: no position, but the same check */
	struct wim_diag d;
	assert_int_equal(load(BASE, &d), 0);
	cfg.channels[3].index = 0;
	assert_int_equal(wim_config_validate(&cfg, &d), -EINVAL);
	assert_int_equal(d.line, 0);
	assert_string_equal(d.file, "t.yaml");
	assert_non_null(strstr(d.msg, "stream 1 index 0 is already channel 'B1F'"));
}

static void tables_replace_defaults(void **state)
{
	struct wim_diag d;
	char buf[1024];
	const char *text = BASE "classification:\n"
				"  tls:\n"
				"    fallback: nk\n"
				"    rules:\n"
				"      - {class: Pkw, axles: 2, gvw_kn: [0, 40]}\n"
				"      - {class: Lkw, axles: [2, 12], coupling_max_absent_m: 3}\n"
				"  tls5: {Pkw: Pkw-group, Lkw: Lkw, nk: nk}\n"
				"  fhwa:\n"
				"    rules:\n"
				"      - {class: \"2\", axles: 2, spacing_m: [[1.5, 3.2]]}\n"
				"limits:\n"
				"  tolerance_rel: 0.05\n"
				"  groups:\n"
				"    - {axles: 2, spacing_m: [1.0, 2.0], limit_kn: 180}\n"
				"  gross_kn: {5: 431.5, 2: 176.5}\n"
				"logging: {level: debug, target: stderr}\n";
	int r = load(text, &d);
	if (r)
		fprintf(stderr, "%s\n", wim_diag_format(&d, buf, sizeof(buf)));
	assert_int_equal(r, 0);
	const struct wim_classification_cfg *c = &cfg.classification;
	assert_int_equal(c->tls.n_rules, 2);
	assert_int_equal(c->tls.rules[1].axles_min, 2);
	assert_int_equal(c->tls.rules[1].axles_max, 12);
	assert_true(c->tls.rules[1].coupling_max_absent_m == 3);
	assert_true(c->tls.rules[0].gvw_kn.max == 40);
	assert_int_equal(c->n_tls5, 3);
	assert_int_equal(c->fhwa.n_rules, 1);
	assert_int_equal(c->fhwa.rules[0].n_spacings, 1);
	assert_string_equal(c->fhwa.fallback, "0"); /* not given: the default */
	assert_int_equal(cfg.limits.n_groups, 1);
	assert_true(cfg.limits.gross_kn[5] == 431.5 && cfg.limits.gross_kn[2] == 176.5);
	assert_true(cfg.limits.gross_kn[3] == 0 && cfg.limits.gross_kn[6] == 0);
	assert_true(cfg.limits.single_axle_kn == 10 * T_KN); /* not given: the default */
	assert_int_equal(cfg.logging.level, 7);
	assert_int_equal(cfg.logging.target, WIM_LOG_STDERR);
	expect_error(BASE "limits:\n  gross_kn: {five: 400}\n", 14, 14, "'gross_kn' keys are axle counts");
	expect_error(BASE "logging: {level: loud}\n", 13, 18, "'level' must be one of");
}

static void relative_paths(void **state)
{
	char dir[] = "/tmp/wim-test-config-XXXXXX";
	assert_non_null(mkdtemp(dir));
	char path[512], scen[512], cfgpath[512];
	snprintf(scen, sizeof(scen), "%s/scen.yaml", dir);
	snprintf(cfgpath, sizeof(cfgpath), "%s/wimd.yaml", dir);
	FILE *f = fopen(scen, "w");
	assert_non_null(f);
	fputs("kind: traffic\n", f);
	fclose(f);
	f = fopen(cfgpath, "w");
	assert_non_null(f);
	fputs(BASE "sources:\n  - {name: rig, kind: sim, scenario: scen.yaml, seed: 7}\n"
		   "  - {name: abs, kind: sim, scenario: /dev/null}\n"
		   "archive: {path: db/a.sqlite}\n",
	      f);
	fclose(f);
	struct wim_diag d = { 0 };
	assert_int_equal(wim_config_load(cfgpath, &cfg, &d), 0);
	assert_string_equal(cfg.path, cfgpath);
	assert_string_equal(cfg.sources[0].scenario, scen);
	assert_true(cfg.sources[0].seed == 7);
	assert_string_equal(cfg.sources[1].scenario, "/dev/null");
	snprintf(path, sizeof(path), "%s/db/a.sqlite", dir);
	assert_string_equal(cfg.archive.path, path);
	/* the default archive file lands next to the configuration too */
	f = fopen(cfgpath, "w");
	assert_non_null(f);
	fputs(BASE, f);
	fclose(f);
	assert_int_equal(wim_config_load(cfgpath, &cfg, &d), 0);
	snprintf(path, sizeof(path), "%s/wimd.sqlite", dir);
	assert_string_equal(cfg.archive.path, path);
	unlink(cfgpath);
	unlink(scen);
	rmdir(dir);
}

static void failed_load_leaves_output(void **state)
{
	struct wim_diag d;
	assert_int_equal(load(BASE, &d), 0);
	struct wim_config *keep = malloc(sizeof(*keep));
	assert_non_null(keep);
	memcpy(keep, &cfg, sizeof(cfg));
	const char *bad = BASE "processing: {stuck_s: -1}\n";
	assert_int_equal(wim_config_load_string("t.yaml", bad, strlen(bad), &cfg, &d), -EINVAL);
	/* a reload that fails keeps the running configuration intact */
	assert_memory_equal(keep, &cfg, sizeof(cfg));
	free(keep);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(shipped_configs),	     cmocka_unit_test(defaults_for_absent_sections),
		cmocka_unit_test(errors_with_positions),     cmocka_unit_test(more_cross_checks),
		cmocka_unit_test(tables_replace_defaults),   cmocka_unit_test(relative_paths),
		cmocka_unit_test(failed_load_leaves_output),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
