/* config.c: the configuration model (wim/config.h): defaults for every section, the YAML
 * reader (lib/yamldoc.h getters, unknown keys are errors) and the cross-checks, which point at
 * file:line:column when the configuration came from a file. docs/configuration.md is the
 * user-facing description of every key; keep the two in step. */
#include "wim/config.h"

#include <arpa/inet.h>
#include <ctype.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "wim/calibrate.h"
#include "wim/yamldoc.h"

/* 1 t of mass as a weight in kN (standard gravity, as the EU directive's tonnes are meant) */
#define T_KN 9.80665
#define ANY_GVW_KN 5000.0
#define ANY_LENGTH_M 100.0

/* ------------------------------------------------------------------------------------------ */
/* Default classification tables. Spacings in m, gross weights in kN. The thresholds are
 * chosen so that the rig's vehicle types (the data files in config/vehicles/) land well inside their
 * class with spacings measured ±3 % and weights ±10 %, and so that they are plausible for
 * European motorway traffic; docs/configuration.md has the reasoning as a table. Ranges are
 * inclusive and the first matching rule wins, so specific patterns come before general ones.
 * Key thresholds:
 * - 1.9 m / 8 kN: motorcycles (wheelbase 1.3-1.7 m, under 0.6 t with riders);
 * - 3.2 m: car / van wheelbase (cars 2.3-3.1 m, vans from 3.25 m, rig 2.64 / 3.66 m);
 * - 45 kN (4.6 t): light vehicles; a van's 3.5 t permissible mass plus WIM error and the
 *   usual overloading, still far below an empty 2-axle truck (7.5 t, 6.7 t at -10 %);
 * - 5.5 m: coaches (wheelbase 5.9-7 m) against 2-axle trucks (mostly 3.5-5.5 m). A rigid
 *   truck with a longer wheelbase is called a bus: axle data cannot tell them apart;
 * - 2.2 m: axles closer than this belong to one group (tandem 1.0-1.8 m, tridem 1.1-1.4 m);
 *   a spacing behind the first one that is longer is a coupling (trailer) or a long overhang;
 * - tractor wheelbase at most 4.4 m (2-axle tractors 3.6-3.9 m), 3.8 m for 3-axle tractors,
 *   which separates them from 3-axle rigid trucks (3.9-5 m) pulling a centre-axle trailer. */

/* clang-format off: one rule per line reads as a table */
#define R2(a, b)                                                                                             \
	{                                                                                                    \
		a, b                                                                                         \
	}
#define ANYG R2(0.0, ANY_GVW_KN)
#define ANYL R2(0.0, ANY_LENGTH_M)

static const struct wim_class_rule tls_default_rules[] = {
	/* two axles */
	{ "Krad", 2, 2, R2(0, 8), ANYL, 1, { R2(0.8, 1.9) }, 0, 0 },
	{ "Pkw", 2, 2, R2(0, 45), ANYL, 1, { R2(1.7, 3.2) }, 0, 0 },
	{ "Lfw", 2, 2, R2(0, 45), ANYL, 1, { R2(3.2, 4.5) }, 0, 0 },
	{ "Bus", 2, 2, R2(80, ANY_GVW_KN), ANYL, 1, { R2(5.5, 7.5) }, 0, 0 },
	{ "Lkw", 2, 2, ANYG, ANYL, 1, { R2(1.7, 7.5) }, 0, 0 },
	/* three axles: car or van with a trailer, coach with a tag axle, rigid trucks, combinations */
	{ "PkwA", 3, 3, R2(0, 60), ANYL, 2, { R2(1.7, 4.5), R2(2.2, 9.0) }, 0, 0 },
	{ "Bus", 3, 3, R2(100, ANY_GVW_KN), ANYL, 2, { R2(5.5, 8.0), R2(1.1, 1.8) }, 0, 0 },
	{ "Lkw", 3, 3, ANYG, ANYL, 2, { R2(2.5, 7.0), R2(0.9, 2.2) }, 0, 0 },
	{ "Lkw", 3, 3, R2(60, ANY_GVW_KN), ANYL, 2, { R2(1.2, 2.2), R2(2.5, 7.0) }, 0, 0 },
	{ "Sattel-Kfz", 3, 3, ANYG, ANYL, 2, { R2(2.5, 4.4), R2(6.0, 12.0) }, 0, 0 },
	{ "LkwA", 3, 3, ANYG, ANYL, 2, { R2(2.5, 7.0), R2(2.2, 12.0) }, 0, 0 },
	/* four axles */
	{ "PkwA", 4, 4, R2(0, 70), ANYL, 3, { R2(1.7, 4.5), R2(2.2, 9.0), R2(0.5, 1.5) }, 0, 0 },
	{ "Lkw", 4, 4, ANYG, ANYL, 3, { R2(1.2, 2.3), R2(2.3, 7.0), R2(0.9, 2.2) }, 0, 0 },
	{ "Lkw", 4, 4, ANYG, ANYL, 3, { R2(2.5, 7.0), R2(0.9, 2.2), R2(0.9, 2.2) }, 0, 0 },
	{ "Sattel-Kfz", 4, 4, ANYG, ANYL, 3, { R2(2.5, 4.4), R2(4.5, 12.0), R2(0.9, 2.2) }, 0, 0 },
	{ "LkwA", 4, 4, ANYG, ANYL, 3, { R2(2.5, 7.0), R2(2.2, 12.0), R2(0.9, 9.0) }, 0, 0 },
	{ "LkwA", 4, 4, ANYG, ANYL, 3, { R2(2.5, 7.0), R2(0.9, 2.2), R2(2.2, 12.0) }, 0, 0 },
	/* rigid multi-axle vehicles: no long spacing behind the first (cranes, 10x4) */
	{ "Lkw", 4, 12, ANYG, ANYL, 0, { R2(0, 0) }, 0, 2.5 },
	/* five axles: tractor 2 + tridem semi-trailer, tractor 3 + tandem semi-trailer, then
	 * truck + trailer in either split */
	{ "Sattel-Kfz",
	  5,
	  5,
	  ANYG,
	  ANYL,
	  4,
	  { R2(2.5, 4.4), R2(4.5, 12.0), R2(0.9, 2.2), R2(0.9, 2.2) },
	  0,
	  0 },
	{ "Sattel-Kfz",
	  5,
	  5,
	  ANYG,
	  ANYL,
	  4,
	  { R2(2.5, 3.8), R2(0.9, 1.9), R2(4.0, 12.0), R2(0.9, 2.2) },
	  0,
	  0 },
	{ "LkwA", 5, 5, ANYG, ANYL, 4, { R2(2.5, 7.0), R2(0.9, 2.2), R2(2.2, 12.0), R2(0.9, 9.0) }, 0, 0 },
	{ "LkwA", 5, 5, ANYG, ANYL, 4, { R2(2.5, 7.0), R2(2.2, 12.0), R2(0.9, 9.0), R2(0.9, 9.0) }, 0, 0 },
	/* six axles: tractor 3 + tridem semi-trailer */
	{ "Sattel-Kfz",
	  6,
	  6,
	  ANYG,
	  ANYL,
	  5,
	  { R2(2.5, 3.8), R2(0.9, 1.9), R2(4.0, 12.0), R2(0.9, 2.2), R2(0.9, 2.2) },
	  0,
	  0 },
	/* any other combination with a coupling: trucks with trailers, long combinations */
	{ "LkwA", 4, 12, ANYG, ANYL, 0, { R2(0, 0) }, 2.2, 0 },
};

/* FHWA 13 after the usual state axle-spacing tables, converted to m and to European vehicles
 * (a 6 m coach is a bus; a car with a light trailer stays class 2, a van with one class 3). */
static const struct wim_class_rule fhwa_default_rules[] = {
	{ "1", 2, 2, R2(0, 8), ANYL, 1, { R2(0.8, 1.9) }, 0, 0 },
	{ "2", 2, 2, R2(0, 45), ANYL, 1, { R2(1.7, 3.2) }, 0, 0 },
	{ "3", 2, 2, R2(0, 45), ANYL, 1, { R2(3.2, 7.0) }, 0, 0 },
	{ "4", 2, 2, R2(80, ANY_GVW_KN), ANYL, 1, { R2(5.5, 7.5) }, 0, 0 },
	{ "5", 2, 2, ANYG, ANYL, 1, { R2(1.7, 7.5) }, 0, 0 },
	{ "2", 3, 3, R2(0, 60), ANYL, 2, { R2(1.7, 3.2), R2(2.2, 9.0) }, 0, 0 },
	{ "3", 3, 3, R2(0, 60), ANYL, 2, { R2(3.2, 4.5), R2(2.2, 9.0) }, 0, 0 },
	{ "2", 4, 4, R2(0, 70), ANYL, 3, { R2(1.7, 3.2), R2(2.2, 9.0), R2(0.5, 1.5) }, 0, 0 },
	{ "3", 4, 4, R2(0, 70), ANYL, 3, { R2(3.2, 4.5), R2(2.2, 9.0), R2(0.5, 1.5) }, 0, 0 },
	{ "4", 3, 3, R2(100, ANY_GVW_KN), ANYL, 2, { R2(5.5, 8.0), R2(1.1, 1.8) }, 0, 0 },
	{ "6", 3, 3, ANYG, ANYL, 2, { R2(2.5, 7.0), R2(0.9, 2.2) }, 0, 0 },
	{ "6", 3, 3, R2(60, ANY_GVW_KN), ANYL, 2, { R2(1.2, 2.2), R2(2.5, 7.0) }, 0, 0 },
	{ "8", 3, 3, ANYG, ANYL, 2, { R2(2.5, 7.0), R2(2.2, 12.0) }, 0, 0 },
	{ "7", 4, 4, ANYG, ANYL, 3, { R2(1.2, 2.3), R2(2.3, 7.0), R2(0.9, 2.2) }, 0, 0 },
	{ "7", 4, 12, ANYG, ANYL, 0, { R2(0, 0) }, 0, 2.5 },
	{ "8", 4, 4, ANYG, ANYL, 0, { R2(0, 0) }, 2.2, 0 },
	/* five axles: 3S2 and 3-2 (truck + full trailer), 2S3 and 2-3, then 2S1-2 */
	{ "9", 5, 5, ANYG, ANYL, 4, { R2(2.5, 7.0), R2(0.9, 2.2), R2(2.2, 12.0), R2(0.9, 9.0) }, 0, 0 },
	{ "9", 5, 5, ANYG, ANYL, 4, { R2(2.5, 7.0), R2(2.2, 12.0), R2(0.9, 2.2), R2(0.9, 2.2) }, 0, 0 },
	{ "9", 5, 5, ANYG, ANYL, 4, { R2(2.5, 7.0), R2(2.2, 12.0), R2(2.2, 9.0), R2(0.9, 2.2) }, 0, 0 },
	{ "11", 5, 5, ANYG, ANYL, 4, { R2(2.5, 7.0), R2(2.2, 12.0), R2(2.2, 9.0), R2(2.2, 9.0) }, 0, 0 },
	/* six axles: 3S1-2 is multi-trailer, every other six-axle combination a single trailer */
	{ "12",
	  6,
	  6,
	  ANYG,
	  ANYL,
	  5,
	  { R2(2.5, 7.0), R2(0.9, 2.2), R2(2.2, 12.0), R2(2.2, 9.0), R2(2.2, 9.0) },
	  0,
	  0 },
	{ "10", 6, 6, ANYG, ANYL, 0, { R2(0, 0) }, 2.2, 0 },
	/* seven and more: counted as multi-trailer (the simplification of most state tables) */
	{ "13", 7, 12, ANYG, ANYL, 0, { R2(0, 0) }, 2.2, 0 },
};
/* clang-format on */

static const char *const tls5_default_map[][2] = {
	{ "Krad", "Pkw-group" },  { "Pkw", "Pkw-group" }, { "Lfw", "Pkw-group" },
	{ "PkwA", "PkwA" },	  { "Lkw", "Lkw" },	  { "LkwA", "LkwA" },
	{ "Sattel-Kfz", "LkwA" }, { "Bus", "Bus" },	  { "nk", "nk" },
};

/* EU 96/53/EC. Where the directive distinguishes motor vehicles and trailers, or air
 * suspension, the more permissive value is the default: axle data cannot tell them apart
 * and an overload flag must not accuse a legal vehicle. Rows that touch at a boundary both
 * match there and the higher limit applies (wim_check_limits). */
static const struct wim_group_limit eu_group_limits[] = {
	{ 2, 0.0, 1.0, 11.5 * T_KN }, /* tandem, motor vehicle (trailer: 11 t) */
	{ 2, 1.0, 1.3, 16.0 * T_KN },
	{ 2, 1.3, 1.8, 19.0 * T_KN }, /* 18 t, 19 t with air suspension (motor vehicle) */
	{ 2, 1.8, 2.5, 20.0 * T_KN }, /* trailer tandem at 1.8 m and more */
	{ 3, 0.0, 1.3, 21.0 * T_KN }, /* tridem of a trailer */
	{ 3, 1.3, 2.5, 24.0 * T_KN }, /* 1.3-1.4 m in the directive, kept up to 2.5 m */
};

/* ------------------------------------------------------------------------------------------ */

static void copy_str(char *dst, size_t len, const char *src)
{
	size_t n = strlen(src);
	if (n >= len)
		n = len - 1;
	memcpy(dst, src, n);
	dst[n] = '\0';
}

static void scheme_set(struct wim_class_scheme *s, const char *name, const struct wim_class_rule *rules,
		       size_t n, const char *fallback)
{
	memset(s, 0, sizeof(*s));
	copy_str(s->name, sizeof(s->name), name);
	for (size_t i = 0; i < n && i < WIM_CFG_MAX_RULES; i++)
		s->rules[s->n_rules++] = rules[i];
	copy_str(s->fallback, sizeof(s->fallback), fallback);
}

static void classification_defaults(struct wim_classification_cfg *c)
{
	scheme_set(&c->tls, "TLS 8+1", tls_default_rules, WIM_ARRAY_SIZE(tls_default_rules), "nk");
	scheme_set(&c->fhwa, "FHWA 13", fhwa_default_rules, WIM_ARRAY_SIZE(fhwa_default_rules), "0");
	c->n_tls5 = 0;
	for (size_t i = 0; i < WIM_ARRAY_SIZE(tls5_default_map); i++) {
		copy_str(c->tls5_from[i], sizeof(c->tls5_from[i]), tls5_default_map[i][0]);
		copy_str(c->tls5_to[i], sizeof(c->tls5_to[i]), tls5_default_map[i][1]);
		c->n_tls5++;
	}
}

static void limits_defaults(struct wim_limits_cfg *l)
{
	memset(l, 0, sizeof(*l));
	l->single_axle_kn = 10.0 * T_KN;
	l->drive_axle_kn = 11.5 * T_KN;
	for (size_t i = 0; i < WIM_ARRAY_SIZE(eu_group_limits); i++)
		l->groups[l->n_groups++] = eu_group_limits[i];
	l->gross_kn[2] = 18.0 * T_KN;
	l->gross_kn[3] = 26.0 * T_KN; /* 25 t, 26 t with air suspension */
	l->gross_kn[4] = 32.0 * T_KN; /* rigid; 4-axle combinations 36 t (raise if they are common) */
	for (int n = 5; n <= WIM_CFG_MAX_SPACINGS + 1; n++)
		l->gross_kn[n] = 40.0 * T_KN; /* 44 t only in combined transport */
	/* a single-row joint WIM measures gross weight to B(10)-C(15) (COST 323): a flag is a
	 * pre-selection for static weighing, so only clear excesses are flagged */
	l->tolerance_rel = 0.10;
}

void wim_calibration_defaults(struct wim_calibration_cfg *cal)
{
	memset(cal, 0, sizeof(*cal));
	copy_str(cal->id, sizeof(cal->id), "uncalibrated");
	cal->factor = 1.0;
	cal->speed_factor = 1.0;
	cal->level_factor = 1.0;
	cal->min_speed_kmh = 5.0;
	cal->max_speed_kmh = 200.0;
	cal->max_load_kn = 20.0 * T_KN; /* heaviest legal axle group and then some */
	cal->residual_rel = 0.10; /* unknown until calibrated: a C(15)-like guess */
	cal->steer_target_kn = 0.0;
}

static void lane_defaults(struct wim_lane_cfg *l, int lane)
{
	memset(l, 0, sizeof(*l));
	l->lane = lane;
	wim_joint_geometry_default(&l->geom);
	l->n_modes = 0;
	wim_calibration_defaults(&l->cal);
	/* design values of the rig's default joint (config/joints/default.yaml) */
	l->neighbour_gap_m = 0.0;
}

static void channel_defaults(struct wim_channel_cfg *ch)
{
	memset(ch, 0, sizeof(*ch));
	ch->scale = 1.0;
	ch->offset = 0.0;
	ch->range_kn = 500.0; /* the rig's and a typical bearing load cell's range */
}

static void source_defaults(struct wim_source_cfg *s)
{
	memset(s, 0, sizeof(*s));
	s->kind = WIM_SRC_UDP;
	copy_str(s->address, sizeof(s->address), "0.0.0.0");
	s->reconnect_min_s = 1.0;
	s->reconnect_max_s = 30.0;
	s->stall_s = 5.0; /* 100 frames of 50 ms */
	s->rate = 1.0;
	s->loop = false;
	s->seed = -1;
	s->queue_frames = 256; /* about 13 s of 50 ms frames: rides out a slow correction step */
}

void wim_config_defaults(struct wim_config *c)
{
	memset(c, 0, sizeof(*c));
	struct wim_processing_cfg *p = &c->processing;
	p->method = WIM_METHOD_AREA;
	/* detection: a car wheel over one bar gives about 1.5-4 kN on its bearings, the rig's
	 * noise is 0.02 kN: 2 kN on the lane sum (or 6 sigma of the idle noise) finds every
	 * vehicle axle while the off threshold of 1 kN gives hysteresis against flicker */
	p->detect_on_kn = 0.8; /* a motorcycle axle carries 1.3-2.3 kN; 16 x the idle noise of 6 load cells */
	p->detect_off_kn = 0.4;
	p->detect_sigma = 6.0;
	/* slow against axles (ms); fast against the load cells' drift: the zero lags a random
	 * walk by its increments over the time constant, and a zero off by a few N tips a light
	 * axle's moment times (docs/correction.md) */
	p->zero_tau_s = 1.0;
	p->pre_s = 0.2;
	p->post_s = 0.3; /* covers ringing_s */
	p->max_event_s = 8.0; /* a 16.5 m truck at 8 km/h */
	p->ringing_s = 0.25; /* first joint mode near 100 Hz, 1-6 % damping: decayed in 0.25 s */
	p->max_axle_spacing_m = 10.0; /* a semi-trailer's drive axle to tridem is up to ~8.5 m */
	p->max_axle_gap_s = 10.0; /* the longest wait for a vehicle's next axle: 10 m at 3.6 km/h */
	p->speed_tolerance_rel = 0.05;
	p->offset_tolerance_m = 0.4;
	p->straddle_window_s = 0.1;
	p->group_spacing_m = 2.0; /* tandems and tridems are 1.0-1.8 m, couplings longer */
	p->stuck_s = 5.0;
	p->noise_max_kn = 0.5; /* 25 x the rig's noise */
	p->gap_min_mm = 20.0;
	p->gap_max_mm = 400.0;
	p->track_single_m = 2.05; /* truck steer axle (single tyres); cars are narrower */
	p->track_dual_m = 1.82; /* between the centres of the dual-tyre pairs */
	p->ghost_max_kn = 3.0; /* lighter than a car wheel pair: a lone ghost, not an axle */
	/* the centroid's passage needs the joint's ringing smoothed out over two mode periods,
	 * which the crossing outlasts up to about 70 km/h on the rig's joint; above, the centroid
	 * and the moments together up to 100 km/h (docs/correction.md). The speed factor is fitted
	 * on the moments alone (wim-calibrate), so the switch may fall on a reference speed */
	p->level_speed_max_kmh = 70.0;
	p->level_blend_max_kmh = 100.0;
	p->level_fit_min_kmh = 55.0;
	p->deconv_min_kmh = 90.0;
	p->deconv_fmax_hz = 400.0;

	classification_defaults(&c->classification);
	limits_defaults(&c->limits);

	c->dds.enabled = true;
	c->dds.domain_id = 0;
	copy_str(c->dds.topic_prefix, sizeof(c->dds.topic_prefix), "wim_");
	c->dds.history_depth = 16;

	c->mqtt.enabled = false;
	copy_str(c->mqtt.host, sizeof(c->mqtt.host), "127.0.0.1");
	c->mqtt.port = 1883;
	copy_str(c->mqtt.topic_prefix, sizeof(c->mqtt.topic_prefix), "wim");
	c->mqtt.keepalive_s = 30;
	c->mqtt.qos = 1;
	c->mqtt.tls = false;
	c->mqtt.reconnect_min_s = 1.0;
	c->mqtt.reconnect_max_s = 60.0;
	c->mqtt.max_inflight = 20; /* libmosquitto's default */

	copy_str(c->archive.path, sizeof(c->archive.path), "wimd.sqlite");
	c->archive.retention_days = 365.0;
	c->archive.max_size_mb = 0.0;
	c->archive.snippets = true;
	c->archive.batch_max = 64;
	/* groups what one frame closes; a commit costs no fsync (WAL, synchronous NORMAL) */
	c->archive.batch_max_s = 0.002;

	c->logging.level = 6;
	c->logging.target = WIM_LOG_AUTO;

	c->daemon.status_interval_s = 10.0;
	c->daemon.watchdog_margin = 0.5;
	c->daemon.record_queue = 1024;
}

const struct wim_lane_cfg *wim_config_lane(const struct wim_config *c, int lane)
{
	for (int i = 0; i < c->n_lanes; i++)
		if (c->lanes[i].lane == lane)
			return &c->lanes[i];
	return NULL;
}

const char *wim_method_str(enum wim_method m)
{
	switch (m) {
	case WIM_METHOD_AREA:
		return "area";
	case WIM_METHOD_SEED001:
		return "seed001";
	case WIM_METHOD_PEAK:
		return "peak";
	}
	return "?";
}

/* ------------------------------------------------------------------------------------------ */
/* Positions of what the cross-checks may complain about, recorded while parsing so that
 * validate() can point into the file; without a file (wim_config_validate on a struct) the
 * diagnostics carry no position. */

struct pos {
	int line, column;
};

struct cfg_pos {
	struct pos root, station;
	struct pos lane[WIM_MAX_LANES], lane_no[WIM_MAX_LANES], joint[WIM_MAX_LANES];
	struct pos lane_channels[WIM_MAX_LANES], modes[WIM_MAX_LANES];
	struct pos cal_speed[WIM_MAX_LANES], cal_point[WIM_MAX_LANES][WIM_CFG_MAX_CAL_POINTS];
	struct pos ch[WIM_CFG_MAX_CHANNELS], ch_name[WIM_CFG_MAX_CHANNELS], ch_index[WIM_CFG_MAX_CHANNELS];
	struct pos ch_bar[WIM_CFG_MAX_CHANNELS];
	struct pos processing, detect_off, gap_range, post, max_event, group_spacing, level_blend;
	struct pos tls_rule[WIM_CFG_MAX_RULES], fhwa_rule[WIM_CFG_MAX_RULES], tls5, tls_fallback,
		fhwa_fallback;
	struct pos limit_group[12], limits;
	struct pos src[WIM_CFG_MAX_SOURCES], src_name[WIM_CFG_MAX_SOURCES],
		src_reconnect[WIM_CFG_MAX_SOURCES];
	struct pos mqtt, mqtt_tls, mqtt_reconnect, mqtt_cert;
	struct pos site_file;
};

static struct pos at(const struct wim_ynode *n)
{
	return n ? (struct pos){ n->line, n->column } : (struct pos){ 0, 0 };
}

/* the value of key in map if present, else the map itself */
static struct pos key_at(const struct wim_ynode *map, const char *key)
{
	const struct wim_ynode *n = wim_ymap_lookup(map, key);
	return at(n ? n : map);
}

/* ------------------------------------------------------------------------------------------ */
/* Parsing. Every function reads one mapping, leaves the first error in y, and reports
 * keys it did not read as unknown. */

struct parse {
	struct wim_yctx *y;
	struct cfg_pos *pos;
	char base_dir[WIM_CFG_PATH_LEN]; /* relative paths are relative to this ("" : cwd) */
	bool site_optional; /* wim_config_load_base: the site file need not exist yet */
};

static bool ident_ok(const char *s, const char *extra)
{
	if (!s[0])
		return false;
	for (const char *p = s; *p; p++)
		if (!isalnum((unsigned char)*p) && !strchr(extra, *p))
			return false;
	return true;
}

/* A path key: resolved against the configuration file's directory; must_exist for inputs. */
static void read_path(struct parse *ps, const struct wim_ynode *map, const char *key, bool required,
		      bool must_exist, char *buf, size_t len)
{
	char raw[WIM_CFG_PATH_LEN];
	if (!wim_y_str(ps->y, map, key, required, raw, sizeof(raw)))
		return;
	const struct wim_ynode *n = wim_ymap_lookup(map, key);
	if (!raw[0]) {
		wim_y_error(ps->y, n, "'%s' must not be empty", key);
		return;
	}
	if (raw[0] == '/' || !ps->base_dir[0]) {
		if (strlen(raw) >= len) {
			wim_y_error(ps->y, n, "'%s' is longer than %zu characters", key, len - 1);
			return;
		}
		copy_str(buf, len, raw);
	} else {
		int w = snprintf(buf, len, "%s/%s", ps->base_dir, raw);
		if (w < 0 || (size_t)w >= len) {
			wim_y_error(ps->y, n, "'%s' relative to %s is longer than %zu characters", key,
				    ps->base_dir, len - 1);
			return;
		}
	}
	if (must_exist && access(buf, R_OK) != 0)
		wim_y_error(ps->y, n, "'%s': cannot read '%s': %s", key, buf, wim_strerror(-errno));
}

static void parse_station(struct parse *ps, const struct wim_ynode *n, struct wim_station_cfg *s)
{
	struct wim_yctx *y = ps->y;
	if (!n)
		return;
	ps->pos->station = key_at(n, "id");
	wim_y_str(y, n, "id", true, s->id, sizeof(s->id));
	wim_y_str(y, n, "name", false, s->name, sizeof(s->name));
	s->latitude_deg = wim_y_num(y, n, "latitude_deg", false, s->latitude_deg, -90, 90);
	s->longitude_deg = wim_y_num(y, n, "longitude_deg", false, s->longitude_deg, -180, 180);
	wim_y_str(y, n, "road", false, s->road, sizeof(s->road));
	wim_y_str(y, n, "direction", false, s->direction, sizeof(s->direction));
	wim_y_check_unused(y, n);
}

/* the largest heavy-vehicle offset a plausible calibration adds to one axle: a third of a light
 * loaded axle; the rig's joint costs about 6 kN at 100 km/h */
#define HEAVY_OFFSET_MAX_KN 30.0

/* heavy_offset: {factor, factor_per_kmh, kn_per_kmh, kn_per_kmh2}, after the speed range (its
 * offset and factor are held beyond the range, so only the range is checked) */
static void parse_heavy_offset(struct wim_yctx *y, const struct wim_ynode *cal_node,
			       struct wim_calibration_cfg *cal)
{
	const struct wim_ynode *h = wim_y_map(y, cal_node, "heavy_offset", false);
	if (!h || y->err)
		return;
	cal->heavy_factor = wim_y_num(y, h, "factor", false, 1.0, 0.5, 2.0);
	cal->heavy_factor_per_kmh = wim_y_num(y, h, "factor_per_kmh", false, 0, -0.005, 0.005);
	cal->heavy_kn_per_kmh = wim_y_num(y, h, "kn_per_kmh", false, 0, -1.0, 1.0);
	cal->heavy_kn_per_kmh2 = wim_y_num(y, h, "kn_per_kmh2", false, 0, -0.01, 0.01);
	wim_y_check_unused(y, h);
	if (y->err)
		return;
	cal->has_heavy = true;
	double ve, fe = wim_heavy_factor_extreme(cal, &ve);
	if (!(fe >= 0.5 && fe <= 2.0)) {
		wim_y_error(y, h,
			    "heavy_offset's factor is %.3f at %.0f km/h (must be 0.5..2 within "
			    "min_speed_kmh..max_speed_kmh)",
			    fe, ve);
		return;
	}
	double v, off = wim_heavy_offset_max_kn(cal, &v);
	if (off > HEAVY_OFFSET_MAX_KN)
		wim_y_error(y, h,
			    "heavy_offset adds %.1f kN per axle at %.0f km/h (at most %.0f kN within "
			    "min_speed_kmh..max_speed_kmh)",
			    off, v, HEAVY_OFFSET_MAX_KN);
}

/* A sequence key of {speed_kmh, factor} points over speed (speed_points, level_points): at most
 * WIM_CFG_MAX_CAL_POINTS, ascending speed_kmh, factors within 0.5..2 */
static void factor_points(struct wim_yctx *y, const struct wim_ynode *n, const char *key, int *ret_n,
			  double *kmh, double *factor)
{
	const struct wim_ynode *pts = wim_y_seq(y, n, key, false);
	if (!pts)
		return;
	if (pts->n > WIM_CFG_MAX_CAL_POINTS) {
		wim_y_error(y, pts, "at most %d %s", WIM_CFG_MAX_CAL_POINTS, key);
		return;
	}
	*ret_n = 0;
	for (size_t i = 0; i < pts->n && !y->err; i++) {
		const struct wim_ynode *p = pts->items[i];
		if (p->type != WIM_Y_MAP) {
			wim_y_error(y, p, "%s: a point must be a mapping {speed_kmh, factor}", key);
			return;
		}
		kmh[i] = wim_y_num(y, p, "speed_kmh", true, 0, 0, 300);
		factor[i] = wim_y_num(y, p, "factor", true, 1, 0.5, 2.0);
		if (!y->err && i > 0 && !(kmh[i] > kmh[i - 1]))
			wim_y_error(y, p, "%s must have ascending speed_kmh", key);
		wim_y_check_unused(y, p);
		(*ret_n)++;
	}
}

static void parse_calibration(struct parse *ps, const struct wim_ynode *n, struct wim_calibration_cfg *cal,
			      int li)
{
	struct wim_yctx *y = ps->y;
	if (!n)
		return;
	wim_y_str(y, n, "id", false, cal->id, sizeof(cal->id));
	if (wim_y_str(y, n, "date", false, cal->date, sizeof(cal->date))) {
		int64_t t;
		char day[40];
		snprintf(day, sizeof(day), "%.10sT00:00:00Z", cal->date);
		if (strlen(cal->date) < 10 || wim_time_parse_utc(day, &t) != 0)
			wim_y_error(y, wim_ymap_lookup(n, "date"),
				    "'date' must be an ISO 8601 date, got '%s'", cal->date);
	}
	cal->factor = wim_y_num(y, n, "factor", false, cal->factor, 0.2, 5.0);
	const struct wim_ynode *pts = wim_y_seq(y, n, "points", false);
	if (pts) {
		if (pts->n > WIM_CFG_MAX_CAL_POINTS) {
			wim_y_error(y, pts, "at most %d calibration points", WIM_CFG_MAX_CAL_POINTS);
			return;
		}
		cal->n_points = 0;
		for (size_t i = 0; i < pts->n && !y->err; i++) {
			const struct wim_ynode *p = pts->items[i];
			if (p->type != WIM_Y_MAP) {
				wim_y_error(y, p,
					    "a calibration point must be a mapping {speed_kmh, factor}");
				return;
			}
			ps->pos->cal_point[li][i] = at(p);
			cal->speed_kmh[i] = wim_y_num(y, p, "speed_kmh", true, 0, 0, 300);
			cal->factor_at[i] = wim_y_num(y, p, "factor", true, 1, 0.2, 5.0);
			wim_y_check_unused(y, p);
			cal->n_points++;
		}
	}
	cal->speed_factor = wim_y_num(y, n, "speed_factor", false, cal->speed_factor, 0.5, 2.0);
	factor_points(y, n, "speed_points", &cal->n_speed_points, cal->speed_pt_kmh, cal->speed_factor_at);
	cal->level_factor = wim_y_num(y, n, "level_factor", false, cal->level_factor, 0.5, 2.0);
	factor_points(y, n, "level_points", &cal->n_level_points, cal->level_pt_kmh, cal->level_factor_at);
	ps->pos->cal_speed[li] = key_at(n, "max_speed_kmh");
	cal->min_speed_kmh = wim_y_num(y, n, "min_speed_kmh", false, cal->min_speed_kmh, 0, 300);
	cal->max_speed_kmh = wim_y_num(y, n, "max_speed_kmh", false, cal->max_speed_kmh, 1, 300);
	cal->max_load_kn = wim_y_num(y, n, "max_load_kn", false, cal->max_load_kn, 1, 5000);
	cal->residual_rel = wim_y_num(y, n, "residual_rel", false, cal->residual_rel, 0, 1);
	cal->steer_target_kn = wim_y_num(y, n, "steer_target_kn", false, cal->steer_target_kn, 0, 200);
	parse_heavy_offset(y, n, cal);
	wim_y_check_unused(y, n);
}

static void parse_channel(struct parse *ps, const struct wim_ynode *n, struct wim_channel_cfg *ch, int ci)
{
	static const char *const ends[] = { "front", "rear", "gap", NULL };
	struct wim_yctx *y = ps->y;
	if (n->type != WIM_Y_MAP) {
		wim_y_error(y, n, "a channel must be a mapping");
		return;
	}
	ps->pos->ch[ci] = at(n);
	ps->pos->ch_name[ci] = key_at(n, "name");
	ps->pos->ch_index[ci] = key_at(n, "index");
	ps->pos->ch_bar[ci] = key_at(n, "bar");
	if (wim_y_str(y, n, "name", true, ch->name, sizeof(ch->name)) && !ident_ok(ch->name, "_-."))
		wim_y_error(y, wim_ymap_lookup(n, "name"),
			    "channel name '%s': letters, digits, '_', '-' and '.' only", ch->name);
	ch->stream_id = (uint32_t)wim_y_int(y, n, "stream", true, 0, 0, UINT32_MAX);
	ch->index = (int)wim_y_int(y, n, "index", true, 0, 0, WIM_MAX_STREAM_CHANNELS - 1);
	ch->end = (enum wim_channel_end)(wim_y_enum(y, n, "end", true, 0, ends) + 1);
	if (y->err)
		return;
	if (ch->end == WIM_END_GAP) {
		ch->bar = (int)wim_y_int(y, n, "bar", false, 0, 0, 0);
		if (wim_ymap_lookup(n, "range_kn"))
			wim_y_error(y, wim_ymap_lookup(n, "range_kn"),
				    "'range_kn' applies to force channels only");
		ch->range_kn = 0.0;
	} else {
		ch->bar = (int)wim_y_int(y, n, "bar", true, 0, 1, WIM_MAX_BARS);
		ch->range_kn = wim_y_num(y, n, "range_kn", false, ch->range_kn, 1, 1e5);
	}
	ch->scale = wim_y_num(y, n, "scale", false, ch->scale, -1e9, 1e9);
	ch->offset = wim_y_num(y, n, "offset", false, ch->offset, -1e9, 1e9);
	if (!y->err && ch->scale == 0.0)
		wim_y_error(y, wim_ymap_lookup(n, "scale"), "'scale' must not be 0");
	wim_y_check_unused(y, n);
}

/* modes: [{f_hz, zeta}, ...], the first the dominant one */
static void parse_modes(struct wim_yctx *y, const struct wim_ynode *modes, struct wim_mode_cfg *ret,
			int *ret_n)
{
	if (!modes || y->err)
		return;
	if (modes->n > WIM_CFG_MAX_MODES) {
		wim_y_error(y, modes, "at most %d modes", WIM_CFG_MAX_MODES);
		return;
	}
	*ret_n = 0;
	for (size_t i = 0; i < modes->n && !y->err; i++) {
		const struct wim_ynode *m = modes->items[i];
		if (m->type != WIM_Y_MAP) {
			wim_y_error(y, m, "a mode must be a mapping {f_hz, zeta}");
			return;
		}
		ret[i].f_hz = wim_y_num(y, m, "f_hz", true, 0, 1, 20000);
		ret[i].zeta = wim_y_num(y, m, "zeta", true, 0, 0, 0.99);
		wim_y_check_unused(y, m);
		(*ret_n)++;
	}
}

static void parse_lane(struct parse *ps, const struct wim_ynode *n, struct wim_config *c)
{
	struct wim_yctx *y = ps->y;
	int li = c->n_lanes;
	if (n->type != WIM_Y_MAP) {
		wim_y_error(y, n, "a lane must be a mapping");
		return;
	}
	if (li >= WIM_MAX_LANES) {
		wim_y_error(y, n, "at most %d lanes", WIM_MAX_LANES);
		return;
	}
	struct wim_lane_cfg *l = &c->lanes[li];
	ps->pos->lane[li] = at(n);
	ps->pos->lane_no[li] = key_at(n, "lane");
	int lane = (int)wim_y_int(y, n, "lane", true, 0, 1, WIM_MAX_LANES);
	lane_defaults(l, lane);
	const struct wim_ynode *j = wim_y_map(y, n, "joint", false);
	if (j) {
		ps->pos->joint[li] = at(j);
		wim_joint_geometry_parse(y, j, &l->geom);
		wim_y_check_unused(y, j);
	} else {
		ps->pos->joint[li] = at(n);
	}
	const struct wim_ynode *modes = wim_y_seq(y, n, "modes", false);
	ps->pos->modes[li] = at(modes ? modes : n);
	parse_modes(y, modes, l->modes, &l->n_modes);
	if (y->err)
		return;
	parse_calibration(ps, wim_y_map(y, n, "calibration", false), &l->cal, li);
	const struct wim_ynode *chs = wim_y_seq(y, n, "channels", true);
	ps->pos->lane_channels[li] = at(chs ? chs : n);
	for (size_t i = 0; chs && i < chs->n && !y->err; i++) {
		if (c->n_channels >= WIM_CFG_MAX_CHANNELS) {
			wim_y_error(y, chs->items[i], "at most %d channels in all", WIM_CFG_MAX_CHANNELS);
			return;
		}
		struct wim_channel_cfg *ch = &c->channels[c->n_channels];
		channel_defaults(ch);
		parse_channel(ps, chs->items[i], ch, c->n_channels);
		ch->lane = lane;
		c->n_channels++;
	}
	l->neighbour_gap_m = wim_y_num(y, n, "neighbour_gap_m", false, l->neighbour_gap_m, 0, 5);
	wim_y_check_unused(y, n);
	if (!y->err)
		c->n_lanes++;
}

static void parse_processing(struct parse *ps, const struct wim_ynode *n, struct wim_processing_cfg *p)
{
	static const char *const methods[] = { "area", "seed001", "peak", NULL };
	struct wim_yctx *y = ps->y;
	if (!n)
		return;
	struct cfg_pos *pp = ps->pos;
	pp->processing = at(n);
	pp->detect_off = key_at(n, "detect_off_kn");
	pp->gap_range = key_at(n, "gap_max_mm");
	pp->post = key_at(n, "post_s");
	pp->max_event = key_at(n, "max_event_s");
	pp->group_spacing = key_at(n, "group_spacing_m");
	pp->level_blend = key_at(n, "level_blend_max_kmh");
	p->method = (enum wim_method)wim_y_enum(y, n, "method", false, p->method, methods);
	p->detect_on_kn = wim_y_num(y, n, "detect_on_kn", false, p->detect_on_kn, 0.01, 1000);
	p->detect_off_kn = wim_y_num(y, n, "detect_off_kn", false, p->detect_off_kn, 0.005, 1000);
	p->detect_sigma = wim_y_num(y, n, "detect_sigma", false, p->detect_sigma, 0, 100);
	p->zero_tau_s = wim_y_num(y, n, "zero_tau_s", false, p->zero_tau_s, 0.1, 86400);
	p->pre_s = wim_y_num(y, n, "pre_s", false, p->pre_s, 0, 5);
	p->post_s = wim_y_num(y, n, "post_s", false, p->post_s, 0, 5);
	p->max_event_s = wim_y_num(y, n, "max_event_s", false, p->max_event_s, 0.5, 120);
	p->ringing_s = wim_y_num(y, n, "ringing_s", false, p->ringing_s, 0, 5);
	/* the lower ends: below them no vehicle keeps two axles (a car's wheelbase is 2.3-3 m, its
	 * second axle 0.1 s behind the first at 100 km/h, and no two axles agree exactly) */
	p->max_axle_spacing_m = wim_y_num(y, n, "max_axle_spacing_m", false, p->max_axle_spacing_m, 5, 30);
	p->max_axle_gap_s = wim_y_num(y, n, "max_axle_gap_s", false, p->max_axle_gap_s, 0.5, 10);
	p->speed_tolerance_rel =
		wim_y_num(y, n, "speed_tolerance_rel", false, p->speed_tolerance_rel, 0.01, 1);
	p->offset_tolerance_m = wim_y_num(y, n, "offset_tolerance_m", false, p->offset_tolerance_m, 0.05, 5);
	p->straddle_window_s = wim_y_num(y, n, "straddle_window_s", false, p->straddle_window_s, 0, 2);
	p->group_spacing_m = wim_y_num(y, n, "group_spacing_m", false, p->group_spacing_m, 0.5, 5);
	p->stuck_s = wim_y_num(y, n, "stuck_s", false, p->stuck_s, 0.1, 3600);
	p->noise_max_kn = wim_y_num(y, n, "noise_max_kn", false, p->noise_max_kn, 0, 100);
	p->gap_min_mm = wim_y_num(y, n, "gap_min_mm", false, p->gap_min_mm, 0, 2000);
	p->gap_max_mm = wim_y_num(y, n, "gap_max_mm", false, p->gap_max_mm, 0, 2000);
	p->track_single_m = wim_y_num(y, n, "track_single_m", false, p->track_single_m, 0.5, 3.5);
	p->track_dual_m = wim_y_num(y, n, "track_dual_m", false, p->track_dual_m, 0.5, 3.5);
	p->ghost_max_kn = wim_y_num(y, n, "ghost_max_kn", false, p->ghost_max_kn, 0, 100);
	p->level_speed_max_kmh =
		wim_y_num(y, n, "level_speed_max_kmh", false, p->level_speed_max_kmh, 0, 300);
	p->level_blend_max_kmh =
		wim_y_num(y, n, "level_blend_max_kmh", false, p->level_blend_max_kmh, 0, 300);
	p->level_fit_min_kmh = wim_y_num(y, n, "level_fit_min_kmh", false, p->level_fit_min_kmh, 0, 300);
	p->deconv_min_kmh = wim_y_num(y, n, "deconv_min_kmh", false, p->deconv_min_kmh, 0, 300);
	p->deconv_fmax_hz = wim_y_num(y, n, "deconv_fmax_hz", false, p->deconv_fmax_hz, 100, 100000);
	wim_y_check_unused(y, n);
}

/* [min, max] as a two-element sequence node */
static void node_range(struct wim_yctx *y, const struct wim_ynode *n, const char *what, double lo, double hi,
		       struct wim_range *r)
{
	if (y->err)
		return;
	if (n->type != WIM_Y_SEQ || n->n != 2) {
		wim_y_error(y, n, "%s must be a range [min, max]", what);
		return;
	}
	struct wim_ynode *const *it = n->items;
	double a = wim_y_node_num(y, it[0], lo, hi), b = wim_y_node_num(y, it[1], lo, hi);
	if (y->err)
		return;
	if (a > b) {
		wim_y_error(y, n, "%s: min %g is above max %g", what, a, b);
		return;
	}
	r->min = a;
	r->max = b;
}

static void key_range(struct wim_yctx *y, const struct wim_ynode *map, const char *key, double lo, double hi,
		      struct wim_range *r)
{
	const struct wim_ynode *n = wim_y_node(y, map, key, false);
	if (n)
		node_range(y, n, key, lo, hi, r);
}

/* 'axles': N or [min, max] */
static void parse_axle_count(struct wim_yctx *y, const struct wim_ynode *map, const char *key, int *lo,
			     int *hi)
{
	const struct wim_ynode *n = wim_y_node(y, map, key, true);
	if (!n)
		return;
	int max = WIM_CFG_MAX_SPACINGS + 1;
	if (n->type == WIM_Y_SCALAR) {
		*lo = *hi = (int)wim_y_int(y, map, key, true, 2, 1, max);
		return;
	}
	struct wim_range r = { 0, 0 };
	node_range(y, n, key, 1, max, &r);
	if (!y->err && (r.min != (int)r.min || r.max != (int)r.max))
		wim_y_error(y, n, "'%s' must be whole numbers", key);
	*lo = (int)r.min;
	*hi = (int)r.max;
}

static void parse_rule(struct wim_yctx *y, const struct wim_ynode *n, struct wim_class_rule *r)
{
	memset(r, 0, sizeof(*r));
	r->gvw_kn = (struct wim_range){ 0, ANY_GVW_KN };
	r->length_m = (struct wim_range){ 0, ANY_LENGTH_M };
	if (n->type != WIM_Y_MAP) {
		wim_y_error(y, n, "a rule must be a mapping");
		return;
	}
	wim_y_str(y, n, "class", true, r->cls, sizeof(r->cls));
	parse_axle_count(y, n, "axles", &r->axles_min, &r->axles_max);
	key_range(y, n, "gvw_kn", 0, 1e5, &r->gvw_kn);
	key_range(y, n, "length_m", 0, 1000, &r->length_m);
	const struct wim_ynode *sp = wim_y_seq(y, n, "spacing_m", false);
	if (sp && !y->err) {
		if (sp->n < 1 || sp->n > WIM_CFG_MAX_SPACINGS) {
			wim_y_error(y, sp, "'spacing_m' must have 1 to %d ranges", WIM_CFG_MAX_SPACINGS);
			return;
		}
		if (r->axles_min != r->axles_max || (int)sp->n != r->axles_min - 1) {
			wim_y_error(
				y, sp,
				"'spacing_m' needs a fixed axle count and one range per spacing (%zu ranges)",
				sp->n);
			return;
		}
		for (size_t i = 0; i < sp->n; i++)
			node_range(y, sp->items[i], "a spacing", 0, 100, &r->spacing_m[i]);
		r->n_spacings = (int)sp->n;
	}
	r->coupling_min_m = wim_y_num(y, n, "coupling_min_m", false, 0, 0, 100);
	r->coupling_max_absent_m = wim_y_num(y, n, "coupling_max_absent_m", false, 0, 0, 100);
	wim_y_check_unused(y, n);
}

static void parse_scheme(struct parse *ps, const struct wim_ynode *n, struct wim_class_scheme *s,
			 struct pos *rule_pos, struct pos *fallback_pos)
{
	struct wim_yctx *y = ps->y;
	if (!n)
		return;
	*fallback_pos = key_at(n, "fallback");
	wim_y_str(y, n, "fallback", false, s->fallback, sizeof(s->fallback));
	const struct wim_ynode *rules = wim_y_seq(y, n, "rules", false);
	if (rules) {
		if (rules->n > WIM_CFG_MAX_RULES) {
			wim_y_error(y, rules, "at most %d rules", WIM_CFG_MAX_RULES);
			return;
		}
		/* a table given replaces the default one: merging rule lists would make the
		 * first-match order unclear */
		s->n_rules = 0;
		for (size_t i = 0; i < rules->n && !y->err; i++) {
			rule_pos[i] = at(rules->items[i]);
			parse_rule(y, rules->items[i], &s->rules[i]);
			s->n_rules++;
		}
	}
	wim_y_check_unused(y, n);
}

static void parse_classification(struct parse *ps, const struct wim_ynode *n,
				 struct wim_classification_cfg *c)
{
	struct wim_yctx *y = ps->y;
	if (!n)
		return;
	parse_scheme(ps, wim_y_map(y, n, "tls", false), &c->tls, ps->pos->tls_rule, &ps->pos->tls_fallback);
	parse_scheme(ps, wim_y_map(y, n, "fhwa", false), &c->fhwa, ps->pos->fhwa_rule,
		     &ps->pos->fhwa_fallback);
	const struct wim_ynode *m = wim_y_map(y, n, "tls5", false);
	if (m && !y->err) {
		ps->pos->tls5 = at(m);
		if (m->n > WIM_ARRAY_SIZE(c->tls5_from)) {
			wim_y_error(y, m, "at most %zu entries in 'tls5'", WIM_ARRAY_SIZE(c->tls5_from));
			return;
		}
		c->n_tls5 = 0;
		for (size_t i = 0; i < m->n && !y->err; i++) {
			const char *from = m->keys[i]->value;
			if (strlen(from) >= sizeof(c->tls5_from[0])) {
				wim_y_error(y, m->keys[i], "class name '%s' is too long", from);
				return;
			}
			for (int k = 0; k < c->n_tls5; k++)
				if (!strcmp(c->tls5_from[k], from)) {
					wim_y_error(y, m->keys[i], "'%s' is mapped twice", from);
					return;
				}
			copy_str(c->tls5_from[i], sizeof(c->tls5_from[i]), from);
			wim_y_str(y, m, from, true, c->tls5_to[i], sizeof(c->tls5_to[i]));
			c->n_tls5++;
		}
	}
	wim_y_check_unused(y, n);
}

static void parse_limits(struct parse *ps, const struct wim_ynode *n, struct wim_limits_cfg *l)
{
	struct wim_yctx *y = ps->y;
	if (!n)
		return;
	ps->pos->limits = at(n);
	l->single_axle_kn = wim_y_num(y, n, "single_axle_kn", false, l->single_axle_kn, 1, 1e4);
	l->drive_axle_kn = wim_y_num(y, n, "drive_axle_kn", false, l->drive_axle_kn, 1, 1e4);
	l->tolerance_rel = wim_y_num(y, n, "tolerance_rel", false, l->tolerance_rel, 0, 1);
	const struct wim_ynode *g = wim_y_seq(y, n, "groups", false);
	if (g && !y->err) {
		if (g->n > WIM_ARRAY_SIZE(l->groups)) {
			wim_y_error(y, g, "at most %zu group limits", WIM_ARRAY_SIZE(l->groups));
			return;
		}
		l->n_groups = 0;
		for (size_t i = 0; i < g->n && !y->err; i++) {
			const struct wim_ynode *e = g->items[i];
			struct wim_group_limit *gl = &l->groups[i];
			if (e->type != WIM_Y_MAP) {
				wim_y_error(y, e,
					    "a group limit must be a mapping {axles, spacing_m, limit_kn}");
				return;
			}
			ps->pos->limit_group[i] = at(e);
			gl->n_axles = (int)wim_y_int(y, e, "axles", true, 2, 2, WIM_CFG_MAX_SPACINGS + 1);
			struct wim_range r = { 0, 100 };
			const struct wim_ynode *sn = wim_y_node(y, e, "spacing_m", true);
			if (sn)
				node_range(y, sn, "spacing_m", 0, 100, &r);
			gl->spacing_min_m = r.min;
			gl->spacing_max_m = r.max;
			gl->limit_kn = wim_y_num(y, e, "limit_kn", true, 0, 1, 1e4);
			wim_y_check_unused(y, e);
			l->n_groups++;
		}
	}
	const struct wim_ynode *gr = wim_y_map(y, n, "gross_kn", false);
	if (gr && !y->err) {
		/* keys are axle counts; like the other tables, a table given replaces the default */
		double gross[WIM_ARRAY_SIZE(l->gross_kn)] = { 0 };
		bool seen[WIM_ARRAY_SIZE(l->gross_kn)] = { false };
		for (size_t i = 0; i < gr->n && !y->err; i++) {
			const struct wim_ynode *k = gr->keys[i];
			char *end = NULL;
			long na = strtol(k->value, &end, 10);
			if (!k->value[0] || *end || na < 1 || na >= (long)WIM_ARRAY_SIZE(l->gross_kn)) {
				wim_y_error(y, k, "'gross_kn' keys are axle counts 1..%zu, got '%s'",
					    WIM_ARRAY_SIZE(l->gross_kn) - 1, k->value);
				return;
			}
			if (seen[na]) {
				wim_y_error(y, k, "gross limit for %ld axles given twice", na);
				return;
			}
			seen[na] = true;
			gross[na] = wim_y_num(y, gr, k->value, true, 0, 0, 1e5);
		}
		if (!y->err)
			memcpy(l->gross_kn, gross, sizeof(gross));
	}
	wim_y_check_unused(y, n);
}

/* keys of a source by kind (what each kind reads); used to tell "does not apply" from "unknown" */
static const char *const source_keys_all[] = { "name",
					       "kind",
					       "address",
					       "port",
					       "allowed",
					       "reconnect_min_s",
					       "reconnect_max_s",
					       "stall_s",
					       "path",
					       "rate",
					       "loop",
					       "scenario",
					       "seed",
					       "queue_frames",
					       NULL };

static void parse_source(struct parse *ps, const struct wim_ynode *n, struct wim_source_cfg *s, int si)
{
	static const char *const kinds[] = { "udp", "tcp", "file", "sim", NULL };
	struct wim_yctx *y = ps->y;
	if (n->type != WIM_Y_MAP) {
		wim_y_error(y, n, "a source must be a mapping");
		return;
	}
	ps->pos->src[si] = at(n);
	ps->pos->src_name[si] = key_at(n, "name");
	if (wim_y_str(y, n, "name", true, s->name, sizeof(s->name)) && !ident_ok(s->name, "_-."))
		wim_y_error(y, wim_ymap_lookup(n, "name"),
			    "source name '%s': letters, digits, '_', '-' and '.' only", s->name);
	s->kind = (enum wim_source_kind)wim_y_enum(y, n, "kind", true, 0, kinds);
	if (y->err)
		return;
	s->stall_s = wim_y_num(y, n, "stall_s", false, s->stall_s, 0.1, 3600);
	s->queue_frames = (int)wim_y_int(y, n, "queue_frames", false, s->queue_frames, 8, 65536);
	switch (s->kind) {
	case WIM_SRC_UDP: {
		wim_y_str(y, n, "address", false, s->address, sizeof(s->address));
		s->port = (int)wim_y_int(y, n, "port", false, 0, 1, 65535);
		const struct wim_ynode *al = wim_y_seq(y, n, "allowed", false);
		if (al && al->n > WIM_CFG_MAX_ALLOWED) {
			wim_y_error(y, al, "at most %d allowed addresses", WIM_CFG_MAX_ALLOWED);
			return;
		}
		for (size_t i = 0; al && i < al->n && !y->err; i++) {
			const struct wim_ynode *a = al->items[i];
			unsigned char buf[16];
			if (a->type != WIM_Y_SCALAR || strlen(a->value) >= sizeof(s->allowed[0]) ||
			    (inet_pton(AF_INET, a->value, buf) != 1 &&
			     inet_pton(AF_INET6, a->value, buf) != 1)) {
				wim_y_error(y, a, "'allowed' entries must be IPv4 or IPv6 addresses");
				return;
			}
			copy_str(s->allowed[i], sizeof(s->allowed[i]), a->value);
			s->n_allowed++;
		}
		unsigned char buf[16];
		if (!y->err && inet_pton(AF_INET, s->address, buf) != 1 &&
		    inet_pton(AF_INET6, s->address, buf) != 1)
			wim_y_error(
				y, wim_ymap_lookup(n, "address"),
				"'address' of a udp source must be an IPv4 or IPv6 address to bind, got '%s'",
				s->address);
		break;
	}
	case WIM_SRC_TCP:
		s->address[0] = '\0';
		wim_y_str(y, n, "address", false, s->address, sizeof(s->address));
		s->port = (int)wim_y_int(y, n, "port", false, 0, 1, 65535);
		ps->pos->src_reconnect[si] = key_at(n, "reconnect_max_s");
		s->reconnect_min_s =
			wim_y_num(y, n, "reconnect_min_s", false, s->reconnect_min_s, 0.01, 3600);
		s->reconnect_max_s =
			wim_y_num(y, n, "reconnect_max_s", false, s->reconnect_max_s, 0.01, 3600);
		break;
	case WIM_SRC_FILE:
		s->address[0] = '\0';
		read_path(ps, n, "path", false, true, s->path, sizeof(s->path));
		s->rate = wim_y_num(y, n, "rate", false, s->rate, 0, 1000);
		s->loop = wim_y_bool(y, n, "loop", false, s->loop);
		break;
	case WIM_SRC_SIM:
		s->address[0] = '\0';
		read_path(ps, n, "scenario", false, true, s->scenario, sizeof(s->scenario));
		s->rate = wim_y_num(y, n, "rate", false, s->rate, 0, 1000);
		s->loop = wim_y_bool(y, n, "loop", false, s->loop);
		s->seed = wim_y_int(y, n, "seed", false, s->seed, -1, LONG_MAX);
		break;
	}
	if (y->err)
		return;
	for (size_t i = 0; i < n->n; i++) {
		if (n->keys[i]->used)
			continue;
		for (int k = 0; source_keys_all[k]; k++)
			if (!strcmp(source_keys_all[k], n->keys[i]->value)) {
				wim_y_error(y, n->keys[i], "'%s' does not apply to a %s source",
					    n->keys[i]->value, kinds[s->kind]);
				return;
			}
	}
	wim_y_check_unused(y, n);
}

static void parse_outputs(struct parse *ps, const struct wim_ynode *n, struct wim_config *c)
{
	struct wim_yctx *y = ps->y;
	if (!n)
		return;
	const struct wim_ynode *d = wim_y_map(y, n, "dds", false);
	if (d) {
		struct wim_dds_cfg *dds = &c->dds;
		dds->enabled = wim_y_bool(y, d, "enabled", false, true);
		dds->domain_id = (int)wim_y_int(y, d, "domain_id", false, dds->domain_id, 0, 232);
		if (wim_y_str(y, d, "topic_prefix", false, dds->topic_prefix, sizeof(dds->topic_prefix)) &&
		    dds->topic_prefix[0] && !ident_ok(dds->topic_prefix, "_"))
			wim_y_error(y, wim_ymap_lookup(d, "topic_prefix"),
				    "'topic_prefix': letters, digits and '_' only (DDS topic names)");
		dds->history_depth =
			(int)wim_y_int(y, d, "history_depth", false, dds->history_depth, 1, 10000);
		wim_y_check_unused(y, d);
	}
	const struct wim_ynode *m = wim_y_map(y, n, "mqtt", false);
	if (m) {
		struct wim_mqtt_cfg *q = &c->mqtt;
		struct cfg_pos *pp = ps->pos;
		pp->mqtt = at(m);
		pp->mqtt_tls = key_at(m, "tls");
		pp->mqtt_reconnect = key_at(m, "reconnect_max_s");
		pp->mqtt_cert = key_at(m, "cert_file");
		/* a section written out means MQTT is wanted */
		q->enabled = wim_y_bool(y, m, "enabled", false, true);
		wim_y_str(y, m, "host", false, q->host, sizeof(q->host));
		q->port = (int)wim_y_int(y, m, "port", false, q->port, 1, 65535);
		wim_y_str(y, m, "client_id", false, q->client_id, sizeof(q->client_id));
		wim_y_str(y, m, "username", false, q->username, sizeof(q->username));
		wim_y_str(y, m, "password", false, q->password, sizeof(q->password));
		if (wim_y_str(y, m, "topic_prefix", false, q->topic_prefix, sizeof(q->topic_prefix)) &&
		    (!q->topic_prefix[0] || strpbrk(q->topic_prefix, "+#") || q->topic_prefix[0] == '/' ||
		     q->topic_prefix[strlen(q->topic_prefix) - 1] == '/'))
			wim_y_error(
				y, wim_ymap_lookup(m, "topic_prefix"),
				"'topic_prefix' must be a topic without wildcards or leading/trailing '/'");
		q->keepalive_s = (int)wim_y_int(y, m, "keepalive_s", false, q->keepalive_s, 5, 3600);
		q->qos = (int)wim_y_int(y, m, "qos", false, q->qos, 0, 2);
		q->tls = wim_y_bool(y, m, "tls", false, q->tls);
		read_path(ps, m, "ca_file", false, true, q->ca_file, sizeof(q->ca_file));
		read_path(ps, m, "cert_file", false, true, q->cert_file, sizeof(q->cert_file));
		read_path(ps, m, "key_file", false, true, q->key_file, sizeof(q->key_file));
		q->reconnect_min_s =
			wim_y_num(y, m, "reconnect_min_s", false, q->reconnect_min_s, 0.01, 3600);
		q->reconnect_max_s =
			wim_y_num(y, m, "reconnect_max_s", false, q->reconnect_max_s, 0.01, 3600);
		q->max_inflight = (int)wim_y_int(y, m, "max_inflight", false, q->max_inflight, 1, 65535);
		wim_y_check_unused(y, m);
	}
	wim_y_check_unused(y, n);
}

static void parse_archive(struct parse *ps, const struct wim_ynode *n, struct wim_archive_cfg *a)
{
	struct wim_yctx *y = ps->y;
	if (n) {
		read_path(ps, n, "path", false, false, a->path, sizeof(a->path));
		a->retention_days = wim_y_num(y, n, "retention_days", false, a->retention_days, 0, 36600);
		a->max_size_mb = wim_y_num(y, n, "max_size_mb", false, a->max_size_mb, 0, 1e7);
		a->snippets = wim_y_bool(y, n, "snippets", false, a->snippets);
		a->batch_max = (int)wim_y_int(y, n, "batch_max", false, a->batch_max, 1, 100000);
		a->batch_max_s = wim_y_num(y, n, "batch_max_s", false, a->batch_max_s, 0.001, 60);
		wim_y_check_unused(y, n);
	}
	/* the default (a relative file name) follows the same rule as a path written out */
	if (!y->err && a->path[0] != '/' && ps->base_dir[0] && (!n || !wim_ymap_lookup(n, "path"))) {
		char tmp[WIM_CFG_PATH_LEN];
		int w = snprintf(tmp, sizeof(tmp), "%s/%s", ps->base_dir, a->path);
		if (w < 0 || (size_t)w >= sizeof(tmp))
			wim_y_error(y, n, "archive path relative to %s is too long", ps->base_dir);
		else
			copy_str(a->path, sizeof(a->path), tmp);
	}
}

static void parse_logging(struct parse *ps, const struct wim_ynode *n, struct wim_logging_cfg *l)
{
	static const char *const targets[] = { "auto", "journal", "stderr", NULL };
	/* syslog priorities 3..7 by name; "error" as a synonym of "err" */
	static const char *const levels[] = { "err", "warning", "notice", "info", "debug", "error", NULL };
	struct wim_yctx *y = ps->y;
	if (!n)
		return;
	const struct wim_ynode *lv = wim_y_node(y, n, "level", false);
	if (lv && lv->type == WIM_Y_SCALAR && !lv->quoted && isdigit((unsigned char)lv->value[0])) {
		l->level = (int)wim_y_int(y, n, "level", false, l->level, 3, 7);
	} else if (lv) {
		int v = wim_y_enum(y, n, "level", false, -1, levels);
		if (v >= 0)
			l->level = v == 5 ? 3 : v + 3;
	}
	l->target = (enum wim_log_target)wim_y_enum(y, n, "target", false, l->target, targets);
	wim_y_check_unused(y, n);
}

static void parse_daemon(struct parse *ps, const struct wim_ynode *n, struct wim_daemon_cfg *d)
{
	struct wim_yctx *y = ps->y;
	if (!n)
		return;
	d->status_interval_s = wim_y_num(y, n, "status_interval_s", false, d->status_interval_s, 0.1, 3600);
	d->watchdog_margin = wim_y_num(y, n, "watchdog_margin", false, d->watchdog_margin, 0.05, 0.95);
	d->record_queue = (int)wim_y_int(y, n, "record_queue", false, d->record_queue, 16, 1 << 20);
	wim_y_check_unused(y, n);
}

static void parse_root(struct parse *ps, const struct wim_ynode *root, struct wim_config *c)
{
	struct wim_yctx *y = ps->y;
	if (!root || root->type != WIM_Y_MAP) {
		wim_y_error(y, root, "the configuration must be a mapping of sections");
		return;
	}
	ps->pos->root = at(root);
	ps->pos->site_file = key_at(root, "site_file");
	read_path(ps, root, "site_file", false, !ps->site_optional, c->site_file, sizeof(c->site_file));
	read_path(ps, root, "response_file", false, true, c->response_file, sizeof(c->response_file));
	parse_station(ps, wim_y_map(y, root, "station", true), &c->station);
	const struct wim_ynode *lanes = wim_y_seq(y, root, "lanes", true);
	if (lanes && !y->err && lanes->n == 0)
		wim_y_error(y, lanes, "at least one lane is needed");
	for (size_t i = 0; lanes && i < lanes->n && !y->err; i++)
		parse_lane(ps, lanes->items[i], c);
	parse_processing(ps, wim_y_map(y, root, "processing", false), &c->processing);
	parse_classification(ps, wim_y_map(y, root, "classification", false), &c->classification);
	parse_limits(ps, wim_y_map(y, root, "limits", false), &c->limits);
	const struct wim_ynode *src = wim_y_seq(y, root, "sources", false);
	if (src && !y->err && src->n > WIM_CFG_MAX_SOURCES)
		wim_y_error(y, src, "at most %d sources", WIM_CFG_MAX_SOURCES);
	for (size_t i = 0; src && i < src->n && !y->err; i++) {
		source_defaults(&c->sources[i]);
		parse_source(ps, src->items[i], &c->sources[i], (int)i);
		c->n_sources++;
	}
	parse_outputs(ps, wim_y_map(y, root, "outputs", false), c);
	parse_archive(ps, wim_y_map(y, root, "archive", false), &c->archive);
	parse_logging(ps, wim_y_map(y, root, "logging", false), &c->logging);
	parse_daemon(ps, wim_y_map(y, root, "daemon", false), &c->daemon);
	wim_y_check_unused(y, root);
	if (!y->err && !c->mqtt.client_id[0]) {
		/* a stable client id per station, so that the broker resumes the session */
		char id[sizeof(c->mqtt.client_id)];
		snprintf(id, sizeof(id), "wimd-%.*s", (int)sizeof(id) - 6, c->station.id);
		copy_str(c->mqtt.client_id, sizeof(c->mqtt.client_id), id);
	}
}

/* ------------------------------------------------------------------------------------------ */
/* Cross-checks. */

static int fail(struct wim_diag *d, const struct wim_config *c, const struct cfg_pos *pp, const struct pos *p,
		const char *fmt, ...) __attribute__((format(printf, 5, 6)));

static int fail(struct wim_diag *d, const struct wim_config *c, const struct cfg_pos *pp, const struct pos *p,
		const char *fmt, ...)
{
	char msg[sizeof(d->msg)];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(msg, sizeof(msg), fmt, ap);
	va_end(ap);
	int line = pp && p ? p->line : 0, col = pp && p ? p->column : 0;
	return wim_diag_set(d, -EINVAL, c->path[0] ? c->path : NULL, line, col, "%s", msg);
}

/* position helper: NULL when there is no position table */
#define P(field) (pp ? &pp->field : NULL)

static int validate_lanes(const struct wim_config *c, const struct cfg_pos *pp, struct wim_diag *d)
{
	if (c->n_lanes < 1)
		return fail(d, c, pp, P(root), "at least one lane is needed");
	for (int i = 0; i < c->n_lanes; i++) {
		const struct wim_lane_cfg *l = &c->lanes[i];
		struct wim_diag gd = { 0 };
		if (l->lane < 1 || l->lane > WIM_MAX_LANES)
			return fail(d, c, pp, P(lane_no[i]), "lane %d: lanes are numbered 1..%d", l->lane,
				    WIM_MAX_LANES);
		for (int k = 0; k < i; k++)
			if (c->lanes[k].lane == l->lane)
				return fail(d, c, pp, P(lane_no[i]), "lane %d is configured twice", l->lane);
		if (wim_joint_geometry_check(&l->geom, &gd))
			return fail(d, c, pp, P(joint[i]), "lane %d: %s", l->lane, gd.msg);
		for (int k = 0; k < i; k++) {
			const struct wim_joint_geometry *a = &c->lanes[k].geom, *b = &l->geom;
			/* lane segments side by side; touching is what adjacent segments do */
			double lo = a->segment_y0_m > b->segment_y0_m ? a->segment_y0_m : b->segment_y0_m;
			double ea = a->segment_y0_m + a->segment_length_m,
			       eb = b->segment_y0_m + b->segment_length_m;
			double hi = ea < eb ? ea : eb;
			if (hi - lo > 1e-6)
				return fail(d, c, pp, P(joint[i]),
					    "lane %d: segment [%g, %g] m overlaps lane %d's [%g, %g] m "
					    "(segment_y0_m)",
					    l->lane, b->segment_y0_m, eb, c->lanes[k].lane, a->segment_y0_m,
					    ea);
		}
		const struct wim_calibration_cfg *cal = &l->cal;
		for (int k = 1; k < cal->n_points; k++)
			if (!(cal->speed_kmh[k] > cal->speed_kmh[k - 1]))
				return fail(d, c, pp, P(cal_point[i][k]),
					    "lane %d: calibration points must have ascending speed_kmh (%g "
					    "after %g)",
					    l->lane, cal->speed_kmh[k], cal->speed_kmh[k - 1]);
		if (!(cal->min_speed_kmh < cal->max_speed_kmh))
			return fail(d, c, pp, P(cal_speed[i]),
				    "lane %d: min_speed_kmh %g must be below max_speed_kmh %g", l->lane,
				    cal->min_speed_kmh, cal->max_speed_kmh);
		if (!(cal->factor > 0) || !(cal->speed_factor > 0) || !(cal->level_factor > 0))
			return fail(d, c, pp, P(lane[i]), "lane %d: calibration factors must be positive",
				    l->lane);
	}
	return 0;
}

static int validate_channels(const struct wim_config *c, const struct cfg_pos *pp, struct wim_diag *d)
{
	for (int i = 0; i < c->n_channels; i++) {
		const struct wim_channel_cfg *ch = &c->channels[i];
		const struct wim_lane_cfg *l = wim_config_lane(c, ch->lane);
		if (!l)
			return fail(d, c, pp, P(ch[i]), "channel '%s': lane %d is not configured", ch->name,
				    ch->lane);
		if (ch->end != WIM_END_FRONT && ch->end != WIM_END_REAR && ch->end != WIM_END_GAP)
			return fail(d, c, pp, P(ch[i]), "channel '%s': end must be front, rear or gap",
				    ch->name);
		if (ch->end == WIM_END_GAP && ch->bar != 0)
			return fail(d, c, pp, P(ch_bar[i]), "channel '%s': a gap channel has no bar",
				    ch->name);
		if (ch->end != WIM_END_GAP && (ch->bar < 1 || ch->bar > l->geom.n_bars))
			return fail(d, c, pp, P(ch_bar[i]),
				    "channel '%s': bar %d, but lane %d has bars 1..%d", ch->name, ch->bar,
				    ch->lane, l->geom.n_bars);
		if (ch->index < 0 || ch->index >= WIM_MAX_STREAM_CHANNELS)
			return fail(d, c, pp, P(ch_index[i]), "channel '%s': index must be 0..%d", ch->name,
				    WIM_MAX_STREAM_CHANNELS - 1);
		if (!ch->name[0])
			return fail(d, c, pp, P(ch[i]), "a channel needs a name");
		if (!(ch->scale != 0.0))
			return fail(d, c, pp, P(ch[i]), "channel '%s': scale must not be 0", ch->name);
		for (int k = 0; k < i; k++)
			if (!strcmp(c->channels[k].name, ch->name))
				return fail(d, c, pp, P(ch_name[i]), "channel name '%s' is used twice",
					    ch->name);
		for (int k = 0; k < i; k++) {
			const struct wim_channel_cfg *o = &c->channels[k];
			if (o->stream_id == ch->stream_id && o->index == ch->index)
				return fail(d, c, pp, P(ch_index[i]),
					    "channel '%s': stream %u index %d is already channel '%s'",
					    ch->name, (unsigned)ch->stream_id, ch->index, o->name);
		}
		for (int k = 0; k < i; k++) {
			const struct wim_channel_cfg *o = &c->channels[k];
			if (o->lane == ch->lane && o->end == ch->end && o->bar == ch->bar) {
				char what[32] = "a gap channel";
				if (ch->end != WIM_END_GAP)
					snprintf(what, sizeof(what), "a %s channel for bar %d",
						 wim_channel_end_str(ch->end), ch->bar);
				return fail(d, c, pp, P(ch[i]), "channel '%s': lane %d already has %s ('%s')",
					    ch->name, ch->lane, what, o->name);
			}
		}
	}
	/* the pipeline keeps per-stream state for at most WIM_MAX_STREAMS streams */
	uint32_t streams[WIM_MAX_STREAMS];
	int n_streams = 0;
	for (int i = 0; i < c->n_channels; i++) {
		bool known = false;
		for (int k = 0; k < n_streams && !known; k++)
			known = streams[k] == c->channels[i].stream_id;
		if (known)
			continue;
		if (n_streams == WIM_MAX_STREAMS)
			return fail(d, c, pp, P(ch[i]), "channel '%s': more than %d streams",
				    c->channels[i].name, WIM_MAX_STREAMS);
		streams[n_streams++] = c->channels[i].stream_id;
	}
	/* completeness: every bar of every lane needs both bearings; the gap sensor is optional
	 * (the pipeline falls back to the nominal gap and flags it) */
	for (int i = 0; i < c->n_lanes; i++) {
		const struct wim_lane_cfg *l = &c->lanes[i];
		for (int b = 1; b <= l->geom.n_bars; b++)
			for (int e = WIM_END_FRONT; e <= WIM_END_REAR; e++) {
				bool found = false;
				for (int k = 0; k < c->n_channels && !found; k++)
					found = c->channels[k].lane == l->lane && c->channels[k].bar == b &&
						(int)c->channels[k].end == e;
				if (!found)
					return fail(d, c, pp, P(lane_channels[i]),
						    "lane %d: no %s channel for bar %d", l->lane,
						    wim_channel_end_str((enum wim_channel_end)e), b);
			}
	}
	return 0;
}

static int validate_processing(const struct wim_config *c, const struct cfg_pos *pp, struct wim_diag *d)
{
	const struct wim_processing_cfg *p = &c->processing;
	if (p->method < WIM_METHOD_AREA || p->method > WIM_METHOD_PEAK)
		return fail(d, c, pp, P(processing), "processing: unknown method %d", (int)p->method);
	if (!(p->detect_off_kn <= p->detect_on_kn))
		return fail(d, c, pp, P(detect_off),
			    "processing: detect_off_kn %g must not exceed detect_on_kn %g", p->detect_off_kn,
			    p->detect_on_kn);
	if (!(p->gap_min_mm < p->gap_max_mm))
		return fail(d, c, pp, P(gap_range), "processing: gap_min_mm %g must be below gap_max_mm %g",
			    p->gap_min_mm, p->gap_max_mm);
	if (!(p->post_s >= p->ringing_s))
		return fail(d, c, pp, P(post), "processing: post_s %g must cover ringing_s %g", p->post_s,
			    p->ringing_s);
	/* an event opens pre_s before its first loaded sample and is cut max_event_s after that */
	if (!(p->max_event_s >= p->pre_s + 1.0))
		return fail(d, c, pp, P(max_event),
			    "processing: max_event_s %g must be at least pre_s %g + 1 s (else every axle's "
			    "event is cut)",
			    p->max_event_s, p->pre_s);
	if (!(p->level_blend_max_kmh >= p->level_speed_max_kmh))
		return fail(d, c, pp, P(level_blend),
			    "processing: level_blend_max_kmh %g must be at least level_speed_max_kmh %g",
			    p->level_blend_max_kmh, p->level_speed_max_kmh);
	if (!(p->group_spacing_m < p->max_axle_spacing_m))
		return fail(d, c, pp, P(group_spacing),
			    "processing: group_spacing_m %g must be below max_axle_spacing_m %g",
			    p->group_spacing_m, p->max_axle_spacing_m);
	return 0;
}

static bool fhwa_name_ok(const char *s)
{
	char *end;
	long v = strtol(s, &end, 10);
	return s[0] && !*end && v >= 0 && v <= 15;
}

static bool range_ok(const struct wim_range *r)
{
	return r->min <= r->max && r->min >= 0;
}

static int validate_scheme(const struct wim_config *c, const struct cfg_pos *pp, struct wim_diag *d,
			   const struct wim_class_scheme *s, bool fhwa)
{
	const struct pos *rp = pp ? (fhwa ? pp->fhwa_rule : pp->tls_rule) : NULL;
	const struct pos *fp = pp ? (fhwa ? &pp->fhwa_fallback : &pp->tls_fallback) : NULL;
	const char *scheme = fhwa ? "fhwa" : "tls";
	if (s->n_rules < 0 || s->n_rules > WIM_CFG_MAX_RULES)
		return fail(d, c, pp, fp, "classification %s: %d rules", scheme, s->n_rules);
	if (!s->fallback[0] || (fhwa && !fhwa_name_ok(s->fallback)))
		return fail(d, c, pp, fp, "classification %s: fallback '%s' is not a class%s", scheme,
			    s->fallback, fhwa ? " (FHWA classes are 0..15)" : "");
	for (int i = 0; i < s->n_rules; i++) {
		const struct wim_class_rule *r = &s->rules[i];
		const struct pos *p = rp ? &rp[i] : NULL;
		if (!r->cls[0] || (fhwa && !fhwa_name_ok(r->cls)))
			return fail(d, c, pp, p, "classification %s rule %d: class '%s' is not valid%s",
				    scheme, i + 1, r->cls, fhwa ? " (FHWA classes are 0..15)" : "");
		if (r->axles_min < 1 || r->axles_max > WIM_CFG_MAX_SPACINGS + 1 ||
		    r->axles_min > r->axles_max)
			return fail(d, c, pp, p, "classification %s rule %d: axles %d..%d", scheme, i + 1,
				    r->axles_min, r->axles_max);
		if (!range_ok(&r->gvw_kn) || !range_ok(&r->length_m))
			return fail(d, c, pp, p, "classification %s rule %d: a range has min above max",
				    scheme, i + 1);
		if (r->n_spacings < 0 || r->n_spacings > WIM_CFG_MAX_SPACINGS ||
		    (r->n_spacings > 0 &&
		     (r->axles_min != r->axles_max || r->n_spacings != r->axles_min - 1)))
			return fail(d, c, pp, p,
				    "classification %s rule %d: %d spacing ranges for %d..%d axles", scheme,
				    i + 1, r->n_spacings, r->axles_min, r->axles_max);
		for (int k = 0; k < r->n_spacings; k++)
			if (!range_ok(&r->spacing_m[k]))
				return fail(d, c, pp, p,
					    "classification %s rule %d: spacing %d has min above max", scheme,
					    i + 1, k + 1);
		if (r->coupling_min_m < 0 || r->coupling_max_absent_m < 0)
			return fail(d, c, pp, p, "classification %s rule %d: negative coupling length",
				    scheme, i + 1);
	}
	return 0;
}

static bool tls5_has(const struct wim_classification_cfg *cl, const char *cls)
{
	for (int k = 0; k < cl->n_tls5; k++)
		if (!strcmp(cl->tls5_from[k], cls))
			return true;
	return false;
}

static int validate_classification(const struct wim_config *c, const struct cfg_pos *pp, struct wim_diag *d)
{
	const struct wim_classification_cfg *cl = &c->classification;
	int r;
	if ((r = validate_scheme(c, pp, d, &cl->tls, false)) ||
	    (r = validate_scheme(c, pp, d, &cl->fhwa, true)))
		return r;
	if (cl->n_tls5 < 0 || cl->n_tls5 > (int)WIM_ARRAY_SIZE(cl->tls5_from))
		return fail(d, c, pp, P(tls5), "classification tls5: %d entries", cl->n_tls5);
	/* every TLS 8+1 class the rules can produce needs its TLS 5+1 group */
	for (int i = 0; i <= cl->tls.n_rules; i++) {
		bool fb = i == cl->tls.n_rules;
		const char *cls = fb ? cl->tls.fallback : cl->tls.rules[i].cls;
		/* point at the map if one was written, else at what produces the class */
		const struct pos *p = !pp	      ? NULL
				      : pp->tls5.line ? &pp->tls5
				      : fb	      ? &pp->tls_fallback
						      : &pp->tls_rule[i];
		if (!tls5_has(cl, cls))
			return fail(d, c, pp, p,
				    "classification tls5: no TLS 5+1 group for TLS 8+1 class '%s'", cls);
	}
	for (int k = 0; k < cl->n_tls5; k++)
		if (!cl->tls5_to[k][0])
			return fail(d, c, pp, P(tls5), "classification tls5: '%s' maps to nothing",
				    cl->tls5_from[k]);
	return 0;
}

static int validate_limits(const struct wim_config *c, const struct cfg_pos *pp, struct wim_diag *d)
{
	const struct wim_limits_cfg *l = &c->limits;
	if (!(l->single_axle_kn > 0) || !(l->drive_axle_kn > 0))
		return fail(d, c, pp, P(limits), "limits: axle limits must be positive");
	if (!(l->tolerance_rel >= 0 && l->tolerance_rel <= 1))
		return fail(d, c, pp, P(limits), "limits: tolerance_rel must be within [0, 1]");
	if (l->n_groups < 0 || l->n_groups > (int)WIM_ARRAY_SIZE(l->groups))
		return fail(d, c, pp, P(limits), "limits: %d group limits", l->n_groups);
	for (int i = 0; i < l->n_groups; i++) {
		const struct wim_group_limit *g = &l->groups[i];
		if (g->n_axles < 2 || !(g->spacing_min_m >= 0 && g->spacing_min_m <= g->spacing_max_m) ||
		    !(g->limit_kn > 0))
			return fail(d, c, pp, P(limit_group[i]),
				    "limits: group limit %d needs 2 or more axles, a spacing range and a "
				    "positive limit",
				    i + 1);
	}
	for (size_t n = 0; n < WIM_ARRAY_SIZE(l->gross_kn); n++)
		if (!(l->gross_kn[n] >= 0))
			return fail(d, c, pp, P(limits), "limits: gross limit for %zu axles is negative", n);
	return 0;
}

static int validate_sources(const struct wim_config *c, const struct cfg_pos *pp, struct wim_diag *d)
{
	static const char *const kinds[] = { "udp", "tcp", "file", "sim" };
	if (c->n_sources < 0 || c->n_sources > WIM_CFG_MAX_SOURCES)
		return fail(d, c, pp, P(root), "%d sources", c->n_sources);
	for (int i = 0; i < c->n_sources; i++) {
		const struct wim_source_cfg *s = &c->sources[i];
		if ((int)s->kind < 0 || (int)s->kind > WIM_SRC_SIM)
			return fail(d, c, pp, P(src[i]), "source %d: unknown kind", i + 1);
		const char *k = kinds[s->kind];
		if (!s->name[0])
			return fail(d, c, pp, P(src[i]), "source %d: a source needs a name", i + 1);
		for (int j = 0; j < i; j++)
			if (!strcmp(c->sources[j].name, s->name))
				return fail(d, c, pp, P(src_name[i]), "source name '%s' is used twice",
					    s->name);
		switch (s->kind) {
		case WIM_SRC_UDP:
			if (s->port < 1 || s->port > 65535)
				return fail(d, c, pp, P(src[i]), "source '%s' (%s): 'port' is required",
					    s->name, k);
			break;
		case WIM_SRC_TCP:
			if (!s->address[0])
				return fail(d, c, pp, P(src[i]), "source '%s' (%s): 'address' is required",
					    s->name, k);
			if (s->port < 1 || s->port > 65535)
				return fail(d, c, pp, P(src[i]), "source '%s' (%s): 'port' is required",
					    s->name, k);
			if (!(s->reconnect_min_s > 0 && s->reconnect_min_s <= s->reconnect_max_s))
				return fail(d, c, pp, P(src_reconnect[i]),
					    "source '%s': reconnect_min_s %g must be positive and not above "
					    "reconnect_max_s %g",
					    s->name, s->reconnect_min_s, s->reconnect_max_s);
			break;
		case WIM_SRC_FILE:
			if (!s->path[0])
				return fail(d, c, pp, P(src[i]), "source '%s' (%s): 'path' is required",
					    s->name, k);
			break;
		case WIM_SRC_SIM:
			if (!s->scenario[0])
				return fail(d, c, pp, P(src[i]), "source '%s' (%s): 'scenario' is required",
					    s->name, k);
			break;
		}
		if (!(s->rate >= 0) || !(s->stall_s > 0) || s->queue_frames < 1)
			return fail(d, c, pp, P(src[i]),
				    "source '%s': rate, stall_s and queue_frames out of range", s->name);
	}
	return 0;
}

static int validate_station(const struct wim_config *c, const struct cfg_pos *pp, struct wim_diag *d)
{
	if (!c->station.id[0])
		return fail(d, c, pp, P(station), "station: 'id' is required");
	/* the station id is a topic level (MQTT) and part of every record id */
	if (!ident_ok(c->station.id, "_-."))
		return fail(d, c, pp, P(station), "station id '%s': letters, digits, '_', '-' and '.' only",
			    c->station.id);
	return 0;
}

static int validate_outputs(const struct wim_config *c, const struct cfg_pos *pp, struct wim_diag *d)
{
	const struct wim_mqtt_cfg *q = &c->mqtt;
	if (c->dds.enabled && (c->dds.history_depth < 1 || c->dds.domain_id < 0 || c->dds.domain_id > 232))
		return fail(d, c, pp, P(root), "outputs.dds: domain_id 0..232 and history_depth >= 1");
	if (q->enabled) {
		if (!q->host[0])
			return fail(d, c, pp, P(mqtt), "outputs.mqtt: 'host' is required");
		if (q->port < 1 || q->port > 65535 || q->qos < 0 || q->qos > 2)
			return fail(d, c, pp, P(mqtt), "outputs.mqtt: port 1..65535 and qos 0..2");
		if (!(q->reconnect_min_s > 0 && q->reconnect_min_s <= q->reconnect_max_s))
			return fail(d, c, pp, P(mqtt_reconnect),
				    "outputs.mqtt: reconnect_min_s %g must be positive and not above "
				    "reconnect_max_s %g",
				    q->reconnect_min_s, q->reconnect_max_s);
		if (q->tls && !q->ca_file[0])
			return fail(d, c, pp, P(mqtt_tls), "outputs.mqtt: tls needs 'ca_file'");
		if (!q->cert_file[0] != !q->key_file[0])
			return fail(d, c, pp, P(mqtt_cert),
				    "outputs.mqtt: 'cert_file' and 'key_file' go together");
		if (!q->tls && (q->ca_file[0] || q->cert_file[0]))
			return fail(d, c, pp, P(mqtt_tls), "outputs.mqtt: TLS files given but 'tls' is off");
		if (q->password[0] && !q->username[0])
			return fail(d, c, pp, P(mqtt), "outputs.mqtt: 'password' without 'username'");
	}
	if (!c->archive.path[0])
		return fail(d, c, pp, P(root), "archive: 'path' must not be empty");
	if (c->archive.batch_max < 1 || !(c->archive.batch_max_s > 0))
		return fail(d, c, pp, P(root), "archive: batch_max and batch_max_s must be positive");
	if (c->logging.level < 3 || c->logging.level > 7)
		return fail(d, c, pp, P(root), "logging: level must be 3 (err) .. 7 (debug)");
	return 0;
}

static int validate(const struct wim_config *c, const struct cfg_pos *pp, struct wim_diag *d)
{
	int r;
	if ((r = validate_station(c, pp, d)) || (r = validate_lanes(c, pp, d)) ||
	    (r = validate_channels(c, pp, d)) || (r = validate_processing(c, pp, d)) ||
	    (r = validate_classification(c, pp, d)) || (r = validate_limits(c, pp, d)) ||
	    (r = validate_sources(c, pp, d)) || (r = validate_outputs(c, pp, d)))
		return r;
	return 0;
}

#undef P

int wim_config_validate(const struct wim_config *c, struct wim_diag *diag)
{
	return validate(c, NULL, diag);
}

/* ------------------------------------------------------------------------------------------ */

static void dir_of(const char *path, char *buf, size_t len)
{
	const char *slash = strrchr(path, '/');
	buf[0] = '\0';
	if (!slash)
		return;
	size_t n = (size_t)(slash - path);
	if (n == 0) {
		copy_str(buf, len, "/");
		return;
	}
	if (n >= len)
		n = len - 1;
	memcpy(buf, path, n);
	buf[n] = '\0';
}

/* ------------------------------------------------------------------------------------------ */
/* The site file: per lane what wim-calibrate identified (modes, calibration), and a history of
 * what was done. Kept apart from the main configuration so that the tools can write it without
 * touching a file that an operator edits by hand. */

struct wim_site_lane *wim_site_lane(struct wim_site *s, int lane)
{
	for (int i = 0; i < s->n_lanes; i++)
		if (s->lanes[i].lane == lane)
			return &s->lanes[i];
	return NULL;
}

struct wim_site_lane *wim_site_add_lane(struct wim_site *s, int lane)
{
	struct wim_site_lane *l = wim_site_lane(s, lane);
	if (l)
		return l;
	if (s->n_lanes >= WIM_MAX_LANES)
		return NULL;
	l = &s->lanes[s->n_lanes++];
	memset(l, 0, sizeof(*l));
	l->lane = lane;
	wim_calibration_defaults(&l->cal);
	return l;
}

void wim_site_add_history(struct wim_site *s, const char *date, const char *tool, const char *summary)
{
	if (s->n_history >= WIM_SITE_MAX_HISTORY) {
		memmove(s->history, s->history + 1, sizeof(s->history[0]) * (WIM_SITE_MAX_HISTORY - 1));
		s->n_history = WIM_SITE_MAX_HISTORY - 1;
	}
	struct wim_site_history *h = &s->history[s->n_history++];
	copy_str(h->date, sizeof(h->date), date);
	copy_str(h->tool, sizeof(h->tool), tool);
	copy_str(h->summary, sizeof(h->summary), summary);
}

static bool iso_date_ok(const char *d)
{
	int64_t t;
	char day[40];
	snprintf(day, sizeof(day), "%.10sT00:00:00Z", d);
	return strlen(d) >= 10 && wim_time_parse_utc(day, &t) == 0;
}

static void parse_site_lane(struct parse *ps, const struct wim_ynode *n, struct wim_site *s)
{
	struct wim_yctx *y = ps->y;
	int li = s->n_lanes;
	if (n->type != WIM_Y_MAP) {
		wim_y_error(y, n, "a site lane must be a mapping {lane, modes, calibration}");
		return;
	}
	if (li >= WIM_MAX_LANES) {
		wim_y_error(y, n, "at most %d lanes", WIM_MAX_LANES);
		return;
	}
	struct wim_site_lane *sl = &s->lanes[li];
	memset(sl, 0, sizeof(*sl));
	sl->line = n->line;
	sl->column = n->column;
	sl->lane = (int)wim_y_int(y, n, "lane", true, 0, 1, WIM_MAX_LANES);
	for (int k = 0; k < li && !y->err; k++)
		if (s->lanes[k].lane == sl->lane)
			wim_y_error(y, wim_ymap_lookup(n, "lane"), "lane %d is listed twice", sl->lane);
	const struct wim_ynode *modes = wim_y_seq(y, n, "modes", false);
	if (modes) {
		sl->has_modes = true;
		parse_modes(y, modes, sl->modes, &sl->n_modes);
	}
	wim_calibration_defaults(&sl->cal);
	const struct wim_ynode *cal = wim_y_map(y, n, "calibration", false);
	if (cal && !y->err) {
		sl->has_calibration = true;
		parse_calibration(ps, cal, &sl->cal, li);
	}
	wim_y_check_unused(y, n);
	if (y->err)
		return;
	const struct wim_calibration_cfg *c = &sl->cal;
	for (int k = 1; k < c->n_points; k++)
		if (!(c->speed_kmh[k] > c->speed_kmh[k - 1])) {
			struct pos p = ps->pos->cal_point[li][k];
			wim_diag_set(
				y->diag, -EINVAL, wim_ydoc_name(y->doc), p.line, p.column,
				"lane %d: calibration points must have ascending speed_kmh (%g after %g)",
				sl->lane, c->speed_kmh[k], c->speed_kmh[k - 1]);
			y->err = -EINVAL;
			return;
		}
	if (!(c->min_speed_kmh < c->max_speed_kmh)) {
		struct pos p = ps->pos->cal_speed[li];
		wim_diag_set(y->diag, -EINVAL, wim_ydoc_name(y->doc), p.line, p.column,
			     "lane %d: min_speed_kmh %g must be below max_speed_kmh %g", sl->lane,
			     c->min_speed_kmh, c->max_speed_kmh);
		y->err = -EINVAL;
		return;
	}
	s->n_lanes++;
}

static void parse_site_history(struct wim_yctx *y, const struct wim_ynode *h, struct wim_site *s)
{
	if (!h || y->err)
		return;
	if (h->n > WIM_SITE_MAX_HISTORY) {
		wim_y_error(y, h, "at most %d history entries", WIM_SITE_MAX_HISTORY);
		return;
	}
	for (size_t i = 0; i < h->n && !y->err; i++) {
		const struct wim_ynode *e = h->items[i];
		struct wim_site_history *he = &s->history[s->n_history];
		if (e->type != WIM_Y_MAP) {
			wim_y_error(y, e, "a history entry must be a mapping {date, tool, summary}");
			return;
		}
		memset(he, 0, sizeof(*he));
		if (wim_y_str(y, e, "date", true, he->date, sizeof(he->date)) && !iso_date_ok(he->date))
			wim_y_error(y, wim_ymap_lookup(e, "date"),
				    "'date' must be an ISO 8601 date, got '%s'", he->date);
		wim_y_str(y, e, "tool", true, he->tool, sizeof(he->tool));
		wim_y_str(y, e, "summary", false, he->summary, sizeof(he->summary));
		wim_y_check_unused(y, e);
		s->n_history++;
	}
}

static int site_doc(const char *name, const struct wim_ydoc *doc, struct wim_site *ret, struct wim_diag *diag)
{
	int r = -ENOMEM;
	struct wim_site *s = calloc(1, sizeof(*s));
	struct cfg_pos *pos = calloc(1, sizeof(*pos));
	if (!s || !pos) {
		wim_diag_set(diag, r, name, 0, 0, "out of memory");
		goto free_buffers;
	}
	copy_str(s->path, sizeof(s->path), name);
	struct wim_yctx y;
	wim_yctx_init(&y, doc, diag);
	struct parse ps = { .y = &y, .pos = pos };
	const struct wim_ynode *root = wim_ydoc_root(doc);
	if (!root || root->type != WIM_Y_MAP) {
		wim_y_error(&y, root, "a site file must be a mapping with 'lanes' and 'history'");
	} else {
		const struct wim_ynode *lanes = wim_y_seq(&y, root, "lanes", false);
		for (size_t i = 0; lanes && i < lanes->n && !y.err; i++)
			parse_site_lane(&ps, lanes->items[i], s);
		parse_site_history(&y, wim_y_seq(&y, root, "history", false), s);
		wim_y_check_unused(&y, root);
	}
	if ((r = y.err))
		goto free_buffers;
	*ret = *s;
free_buffers:
	free(pos);
	free(s);
	return r;
}

int wim_site_load(const char *path, struct wim_site *ret, struct wim_diag *diag)
{
	struct wim_ydoc *doc;
	int r = wim_ydoc_load_file(path, &doc, diag);
	if (r)
		return r;
	r = site_doc(path, doc, ret, diag);
	wim_ydoc_free(doc);
	return r;
}

int wim_site_load_string(const char *name, const char *text, size_t len, struct wim_site *ret,
			 struct wim_diag *diag)
{
	struct wim_ydoc *doc;
	int r = wim_ydoc_load_string(name, text, len, &doc, diag);
	if (r)
		return r;
	r = site_doc(name, doc, ret, diag);
	wim_ydoc_free(doc);
	return r;
}

/* the site's parameters into the configuration, without the cross-checks */
static int site_merge(struct wim_config *c, const struct wim_site *s, struct wim_diag *diag)
{
	for (int i = 0; i < s->n_lanes; i++) {
		const struct wim_site_lane *sl = &s->lanes[i];
		struct wim_lane_cfg *l = NULL;
		for (int k = 0; k < c->n_lanes; k++)
			if (c->lanes[k].lane == sl->lane)
				l = &c->lanes[k];
		if (!l)
			return wim_diag_set(diag, -EINVAL, s->path[0] ? s->path : NULL, sl->line, sl->column,
					    "lane %d is not configured in %s", sl->lane,
					    c->path[0] ? c->path : "the configuration");
		if (sl->has_modes) {
			l->n_modes = sl->n_modes;
			memcpy(l->modes, sl->modes, sizeof(l->modes));
		}
		if (sl->has_calibration)
			l->cal = sl->cal;
	}
	return 0;
}

int wim_config_apply_site(struct wim_config *c, const struct wim_site *s, struct wim_diag *diag)
{
	int r = site_merge(c, s, diag);
	return r ? r : wim_config_validate(c, diag);
}

/* a growing text buffer for the writer */
struct text {
	char *p;
	size_t n, cap;
	int err;
};

static void put(struct text *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

static void put(struct text *t, const char *fmt, ...)
{
	if (t->err)
		return;
	for (;;) {
		va_list ap;
		va_start(ap, fmt);
		int w = vsnprintf(t->p + t->n, t->cap - t->n, fmt, ap);
		va_end(ap);
		if (w < 0) {
			t->err = -EINVAL;
			return;
		}
		if ((size_t)w < t->cap - t->n) {
			t->n += (size_t)w;
			return;
		}
		size_t nc = 2 * t->cap + (size_t)w + 1;
		char *np = realloc(t->p, nc);
		if (!np) {
			t->err = -ENOMEM;
			return;
		}
		t->p = np;
		t->cap = nc;
	}
}

/* a YAML double-quoted scalar */
static void put_str(struct text *t, const char *s)
{
	put(t, "\"");
	for (const unsigned char *c = (const unsigned char *)s; *c; c++) {
		if (*c == '"' || *c == '\\')
			put(t, "\\%c", *c);
		else if (*c < 0x20)
			put(t, "\\x%02x", *c);
		else
			put(t, "%c", *c);
	}
	put(t, "\"");
}

char *wim_site_to_yaml(const struct wim_site *s)
{
	struct text t = { .p = malloc(4096), .cap = 4096 };
	if (!t.p)
		return NULL;
	t.p[0] = '\0';
	put(&t, "# Site file: the joint's modes and the calibration identified at this site, per lane\n"
		"# (written by wim-calibrate; docs/configuration.md, site_file). It overrides the lanes'\n"
		"# own modes and calibration in the configuration that names it.\n");
	put(&t, "lanes:%s\n", s->n_lanes ? "" : " []");
	for (int i = 0; i < s->n_lanes; i++) {
		const struct wim_site_lane *l = &s->lanes[i];
		put(&t, "  - lane: %d\n", l->lane);
		if (l->has_modes) {
			put(&t, "    modes:%s\n", l->n_modes ? "" : " []");
			for (int k = 0; k < l->n_modes; k++)
				put(&t, "      - {f_hz: %.6g, zeta: %.4g}\n", l->modes[k].f_hz,
				    l->modes[k].zeta);
		}
		if (l->has_calibration) {
			const struct wim_calibration_cfg *c = &l->cal;
			put(&t, "    calibration:\n      id: ");
			put_str(&t, c->id);
			put(&t, "\n      date: ");
			put_str(&t, c->date);
			put(&t, "\n      factor: %.6g\n", c->factor);
			put(&t, "      points:%s\n", c->n_points ? "" : " []");
			for (int k = 0; k < c->n_points; k++)
				put(&t, "        - {speed_kmh: %.6g, factor: %.6g}\n", c->speed_kmh[k],
				    c->factor_at[k]);
			put(&t, "      speed_points:%s\n", c->n_speed_points ? "" : " []");
			for (int k = 0; k < c->n_speed_points; k++)
				put(&t, "        - {speed_kmh: %.6g, factor: %.6g}\n", c->speed_pt_kmh[k],
				    c->speed_factor_at[k]);
			put(&t, "      level_points:%s\n", c->n_level_points ? "" : " []");
			for (int k = 0; k < c->n_level_points; k++)
				put(&t, "        - {speed_kmh: %.6g, factor: %.6g}\n", c->level_pt_kmh[k],
				    c->level_factor_at[k]);
			put(&t, "      level_factor: %.6g\n", c->level_factor);
			put(&t,
			    "      speed_factor: %.6g\n      min_speed_kmh: %.6g\n      max_speed_kmh: %.6g\n"
			    "      max_load_kn: %.6g\n      residual_rel: %.4g\n      steer_target_kn: "
			    "%.6g\n",
			    c->speed_factor, c->min_speed_kmh, c->max_speed_kmh, c->max_load_kn,
			    c->residual_rel, c->steer_target_kn);
			if (c->has_heavy)
				put(&t,
				    "      heavy_offset: {factor: %.6g, factor_per_kmh: %.6g, kn_per_kmh: "
				    "%.6g, kn_per_kmh2: %.6g}\n",
				    c->heavy_factor, c->heavy_factor_per_kmh, c->heavy_kn_per_kmh,
				    c->heavy_kn_per_kmh2);
		}
	}
	put(&t, "history:%s\n", s->n_history ? "" : " []");
	for (int i = 0; i < s->n_history; i++) {
		const struct wim_site_history *h = &s->history[i];
		put(&t, "  - date: ");
		put_str(&t, h->date);
		put(&t, "\n    tool: ");
		put_str(&t, h->tool);
		put(&t, "\n    summary: ");
		put_str(&t, h->summary);
		put(&t, "\n");
	}
	if (t.err) {
		free(t.p);
		return NULL;
	}
	return t.p;
}

static int load_doc(const char *name, struct wim_ydoc *doc, bool with_site, struct wim_config *ret,
		    struct wim_diag *diag)
{
	int r;
	struct wim_config *c = malloc(sizeof(*c));
	struct cfg_pos *pos = calloc(1, sizeof(*pos));
	struct wim_site *site = NULL;
	if (!c || !pos) {
		r = wim_diag_set(diag, -ENOMEM, name, 0, 0, "out of memory");
		goto free_buffers;
	}
	wim_config_defaults(c);
	copy_str(c->path, sizeof(c->path), name);
	struct wim_yctx y;
	wim_yctx_init(&y, doc, diag);
	struct parse ps = { .y = &y, .pos = pos, .site_optional = !with_site };
	dir_of(name, ps.base_dir, sizeof(ps.base_dir));
	parse_root(&ps, wim_ydoc_root(doc), c);
	if ((r = y.err))
		goto free_buffers;
	if (with_site && c->site_file[0]) {
		/* before the cross-checks, which may need the site's modes */
		if (!(site = malloc(sizeof(*site)))) {
			r = wim_diag_set(diag, -ENOMEM, name, 0, 0, "out of memory");
			goto free_buffers;
		}
		if ((r = wim_site_load(c->site_file, site, diag)) || (r = site_merge(c, site, diag)))
			goto free_buffers;
	}
	if ((r = validate(c, pos, diag)))
		goto free_buffers;
	*ret = *c;
free_buffers:
	free(site);
	free(pos);
	free(c);
	return r;
}

int wim_config_load(const char *path, struct wim_config *ret, struct wim_diag *diag)
{
	struct wim_ydoc *doc;
	int r = wim_ydoc_load_file(path, &doc, diag);
	if (r)
		return r;
	r = load_doc(path, doc, true, ret, diag);
	wim_ydoc_free(doc);
	return r;
}

int wim_config_load_base(const char *path, struct wim_config *ret, struct wim_diag *diag)
{
	struct wim_ydoc *doc;
	int r = wim_ydoc_load_file(path, &doc, diag);
	if (r)
		return r;
	r = load_doc(path, doc, false, ret, diag);
	wim_ydoc_free(doc);
	return r;
}

int wim_config_load_string(const char *name, const char *text, size_t len, struct wim_config *ret,
			   struct wim_diag *diag)
{
	struct wim_ydoc *doc;
	int r = wim_ydoc_load_string(name, text, len, &doc, diag);
	if (r)
		return r;
	r = load_doc(name, doc, true, ret, diag);
	wim_ydoc_free(doc);
	return r;
}
