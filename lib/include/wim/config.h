/* wim/config.h: the configuration model of wimd and of the offline tools (one YAML file,
 * docs/configuration.md documents every key): station, lanes with their channel map, joint
 * geometry, identified joint modes and calibration, the correction stage's processing
 * options, classification rule tables, weight limits, and for the daemon its sources,
 * outputs, archive and logging. Parsing reports file:line:column on the first error. */
#ifndef WIM_CONFIG_H
#define WIM_CONFIG_H

#include <stdbool.h>
#include <stdint.h>

#include "wim/common.h"
#include "wim/meta.h"

#define WIM_CFG_MAX_CHANNELS (WIM_MAX_LANES * (2 * WIM_MAX_BARS + 1))
#define WIM_CFG_MAX_MODES 8
#define WIM_CFG_MAX_CAL_POINTS 16
#define WIM_CFG_MAX_RULES 48
#define WIM_CFG_MAX_SPACINGS 11
#define WIM_CFG_MAX_SOURCES 8
#define WIM_CFG_MAX_ALLOWED 8
#define WIM_CFG_PATH_LEN 256

/* ---- station and lanes ---- */

struct wim_station_cfg {
	char id[64];
	char name[128];
	double latitude_deg, longitude_deg;
	char road[64]; /* e.g. "A9" */
	char direction[64]; /* e.g. "Munich" */
};

/* Where one sample of a stream goes. */
struct wim_channel_cfg {
	char name[WIM_NAME_LEN];
	uint32_t stream_id;
	int index; /* position in the stream's frames, 0-based */
	int lane;
	int bar; /* 1-based, 0 for the gap sensor */
	enum wim_channel_end end;
	double scale, offset; /* engineering = raw * scale + offset (int32 counts), f32: applied too */
	double range_kn; /* |value| at or above this is saturation */
};

/* A damped mode of a lane segment, identified from the site's own data (wim-calibrate joint). */
struct wim_mode_cfg {
	double f_hz;
	double zeta;
};

/* Calibration of a lane: factor(speed) applied to the corrected loads. */
struct wim_calibration_cfg {
	char id[64]; /* e.g. "2026-06-01-ref" */
	char date[32]; /* ISO 8601 */
	double factor; /* at all speeds if no points */
	int n_points; /* piecewise-linear factor over speed */
	double speed_kmh[WIM_CFG_MAX_CAL_POINTS];
	double factor_at[WIM_CFG_MAX_CAL_POINTS];
	double speed_factor; /* multiplies the measured speed (when there are no speed points) */
	int n_speed_points; /* speed factor over the measured speed, piecewise linear */
	double speed_pt_kmh[WIM_CFG_MAX_CAL_POINTS];
	double speed_factor_at[WIM_CFG_MAX_CAL_POINTS];
	/* the same for the fitted load centroid's speed (processing.level_fit_min_kmh) */
	double level_factor;
	int n_level_points;
	double level_pt_kmh[WIM_CFG_MAX_CAL_POINTS];
	double level_factor_at[WIM_CFG_MAX_CAL_POINTS];
	double min_speed_kmh; /* calibrated speed range; outside: flag */
	double max_speed_kmh;
	double max_load_kn; /* calibrated load range; above: flag */
	double residual_rel; /* relative standard deviation left after calibration */
	double steer_target_kn; /* steer-axle drift tracking target (0: off) */
	/* heavy vehicles (TLS Lkw, LkwA, Sattel-Kfz, Bus): load = (heavy_factor + heavy_factor_per_kmh
	 * · v) · uncalibrated load + heavy_kn_per_kmh · v + heavy_kn_per_kmh2 · v² per axle, v the
	 * vehicle's speed at the axle held within min/max_speed_kmh, instead of the factor over speed;
	 * the joint's lamella drop costs an axle a roughly fixed force at a speed whatever its
	 * payload, the lamellae's deflection one in proportion to it (docs/calibration.md) */
	bool has_heavy;
	double heavy_factor;
	double heavy_factor_per_kmh;
	double heavy_kn_per_kmh;
	double heavy_kn_per_kmh2;
};

struct wim_lane_cfg {
	int lane;
	struct wim_joint_geometry geom;
	int n_modes;
	struct wim_mode_cfg modes[WIM_CFG_MAX_MODES];
	struct wim_calibration_cfg cal;
	double neighbour_gap_m; /* lateral gap to the next segment (straddling detection) */
};

/* ---- correction stage ---- */

enum wim_method {
	WIM_METHOD_AREA = 0, /* momentum-consistent area method with ringing-corrected windows */
	WIM_METHOD_SEED001 = 1, /* dominant eigenfrequency excited at contact, subtracted (seed 001) */
	WIM_METHOD_PEAK = 2, /* raw peak x calibration factor (naive baseline) */
};

struct wim_processing_cfg {
	enum wim_method method;
	double detect_on_kn; /* hysteresis on the lane sum (at least; also detect_sigma x noise) */
	double detect_off_kn;
	double detect_sigma;
	double zero_tau_s; /* zero tracking time constant while idle */
	double pre_s, post_s; /* context kept before and after an event */
	double max_event_s; /* longest event before it is cut (PARTIAL) */
	double ringing_s; /* how long the joint rings after an axle has left */
	/* vehicle assembly */
	double max_axle_spacing_m;
	double max_axle_gap_s;
	double speed_tolerance_rel;
	double offset_tolerance_m;
	double straddle_window_s; /* axles on two lanes this close in time may be one vehicle */
	double group_spacing_m; /* axles closer than this form a group */
	/* channel health */
	double stuck_s; /* no change for this long while the lane is loaded: stuck */
	double noise_max_kn; /* idle noise above this: excessive noise */
	double gap_min_mm, gap_max_mm; /* plausible total gap opening */
	/* nominal tyre track widths for the left/right split */
	double track_single_m, track_dual_m;
	double ghost_max_kn; /* single axles lighter than this are ghost suspects */
	/* axles slower than this take their speed from the load centroid's passage over the gap
	 * centres (event.c, level_speed) instead of the moments; 0: the moments at every speed */
	double level_speed_max_kmh;
	/* between level_speed_max_kmh and this, an axle's speed is the centroid's and the moments'
	 * together, each weighted by the inverse of its expected variance (event.c); above, the
	 * moments' alone */
	double level_blend_max_kmh;
	/* from this speed (the moments') on, the centroid's speed is fitted with a model of its own
	 * smoothing rather than read off its passages; in the blend zone only for axles of 12 kN or
	 * more; at or above level_blend_max_kmh: never */
	double level_fit_min_kmh;
	/* with the configuration's response_file: from this speed (the moments') on, the axle's
	 * speed is the load centroid's of the lamella loads deconvolved from the bearings (event.c);
	 * 0: never */
	double deconv_min_kmh;
	double deconv_fmax_hz; /* the loads solved up to this frequency */
};

/* ---- classification ---- */

struct wim_range {
	double min, max; /* inclusive; max < min means "no upper limit" is not allowed: use a big max */
};

struct wim_class_rule {
	char cls[16];
	int axles_min, axles_max;
	struct wim_range gvw_kn;
	struct wim_range length_m; /* first to last axle */
	int n_spacings; /* 0: any; else exactly n_axles - 1 ranges */
	struct wim_range spacing_m[WIM_CFG_MAX_SPACINGS];
	double coupling_min_m; /* some spacing must be at least this (a trailer's coupling), 0: none */
	double coupling_max_absent_m; /* no spacing may reach this (rigid vehicles), 0: no check */
};

struct wim_class_scheme {
	char name[16];
	int n_rules;
	struct wim_class_rule rules[WIM_CFG_MAX_RULES];
	char fallback[16];
};

struct wim_classification_cfg {
	struct wim_class_scheme tls; /* TLS 8+1 */
	struct wim_class_scheme fhwa; /* FHWA 13 (class names "1".."13") */
	int n_tls5;
	char tls5_from[12][16], tls5_to[12][16]; /* TLS 8+1 -> 5+1 */
};

/* ---- weight limits (EU 96/53/EC defaults) ---- */

struct wim_group_limit {
	int n_axles;
	double spacing_min_m, spacing_max_m;
	double limit_kn;
};

struct wim_limits_cfg {
	double single_axle_kn;
	double drive_axle_kn;
	int n_groups;
	struct wim_group_limit groups[12];
	double gross_kn[WIM_CFG_MAX_SPACINGS + 2]; /* by number of axles, 0: no limit */
	double tolerance_rel; /* flag only above limit * (1 + tolerance) */
};

/* ---- daemon: sources, outputs, archive, logging ---- */

enum wim_source_kind { WIM_SRC_UDP = 0, WIM_SRC_TCP = 1, WIM_SRC_FILE = 2, WIM_SRC_SIM = 3 };

struct wim_source_cfg {
	char name[32];
	enum wim_source_kind kind;
	/* udp: bind; tcp: connect */
	char address[64];
	int port;
	int n_allowed;
	char allowed[WIM_CFG_MAX_ALLOWED][64]; /* udp: source addresses accepted (empty: any) */
	double reconnect_min_s, reconnect_max_s; /* tcp back-off */
	double stall_s; /* no frame for this long: stalled, restart */
	/* file */
	char path[WIM_CFG_PATH_LEN];
	double rate; /* file/sim pacing: 1 real time, 0 as fast as possible */
	bool loop; /* file: start again at the end */
	/* sim */
	char scenario[WIM_CFG_PATH_LEN];
	int64_t seed; /* -1: the scenario's */
	int queue_frames; /* depth of the queue to the processing thread */
};

struct wim_dds_cfg {
	bool enabled;
	int domain_id;
	char topic_prefix[64]; /* topics <prefix>Vehicle, <prefix>AxleEvent, <prefix>Health */
	int history_depth;
};

struct wim_mqtt_cfg {
	bool enabled;
	char host[128];
	int port;
	char client_id[64];
	char username[64];
	char password[128];
	char topic_prefix[64]; /* wim/<station>/... */
	int keepalive_s;
	int qos;
	bool tls;
	char ca_file[WIM_CFG_PATH_LEN], cert_file[WIM_CFG_PATH_LEN], key_file[WIM_CFG_PATH_LEN];
	double reconnect_min_s, reconnect_max_s;
	int max_inflight;
};

struct wim_archive_cfg {
	char path[WIM_CFG_PATH_LEN];
	double retention_days; /* 0: keep forever */
	double max_size_mb; /* 0: no limit */
	bool snippets; /* keep the raw signal of every vehicle */
	int batch_max; /* records per transaction */
	double batch_max_s; /* longest wait before committing */
};

enum wim_log_target { WIM_LOG_AUTO = 0, WIM_LOG_JOURNAL = 1, WIM_LOG_STDERR = 2 };

struct wim_logging_cfg {
	int level; /* syslog priority: 3 err .. 7 debug */
	enum wim_log_target target;
};

struct wim_daemon_cfg {
	double status_interval_s; /* STATUS= and health publication */
	double watchdog_margin; /* fraction of WatchdogSec between pets */
	int record_queue; /* depth of the queue to the sinks */
};

struct wim_config {
	char path[WIM_CFG_PATH_LEN];
	/* the site file (identified modes and calibration per lane, written by wim-calibrate),
	 * resolved against the configuration's directory; "" when there is none */
	char site_file[WIM_CFG_PATH_LEN];
	/* the joint's response per lane (wim-calibrate response, wim/response.h), resolved against
	 * the configuration's directory; "" when there is none */
	char response_file[WIM_CFG_PATH_LEN];
	struct wim_station_cfg station;
	int n_lanes;
	struct wim_lane_cfg lanes[WIM_MAX_LANES];
	int n_channels;
	struct wim_channel_cfg channels[WIM_CFG_MAX_CHANNELS];
	struct wim_processing_cfg processing;
	struct wim_classification_cfg classification;
	struct wim_limits_cfg limits;
	int n_sources;
	struct wim_source_cfg sources[WIM_CFG_MAX_SOURCES];
	struct wim_dds_cfg dds;
	struct wim_mqtt_cfg mqtt;
	struct wim_archive_cfg archive;
	struct wim_logging_cfg logging;
	struct wim_daemon_cfg daemon;
};

/* Defaults for everything that has one (EU limits, TLS 8+1 and FHWA 13 tables, processing). */
void wim_config_defaults(struct wim_config *c);
/* Load and validate; on error -EINVAL (or -errno) and diag with file:line:column. */
int wim_config_load(const char *path, struct wim_config *ret, struct wim_diag *diag);
int wim_config_load_string(const char *name, const char *text, size_t len, struct wim_config *ret,
			   struct wim_diag *diag);
/* Cross-checks after parsing (channels complete per lane, no duplicates, ranges). */
int wim_config_validate(const struct wim_config *c, struct wim_diag *diag);

/* ---- site file: what wim-calibrate identified at the site, per lane ---- */

#define WIM_SITE_MAX_HISTORY 128

struct wim_site_history {
	char date[32]; /* ISO 8601 */
	char tool[64];
	char summary[256];
};

struct wim_site_lane {
	int lane;
	int line, column; /* of the lane's entry in the site file (0 if not from a file) */
	bool has_modes; /* modes given: they replace the lane's */
	int n_modes;
	struct wim_mode_cfg modes[WIM_CFG_MAX_MODES];
	bool has_calibration; /* calibration given: it replaces the lane's (absent keys: defaults) */
	struct wim_calibration_cfg cal;
};

struct wim_site {
	char path[WIM_CFG_PATH_LEN];
	int n_lanes;
	struct wim_site_lane lanes[WIM_MAX_LANES];
	int n_history; /* oldest first */
	struct wim_site_history history[WIM_SITE_MAX_HISTORY];
};

/* The main configuration alone: site_file is resolved but neither read nor required to exist
 * (wim-calibrate, which writes it). wim_config_load() is this plus the site file applied. */
int wim_config_load_base(const char *path, struct wim_config *ret, struct wim_diag *diag);
/* Read a site file; errors at file:line:column. */
int wim_site_load(const char *path, struct wim_site *ret, struct wim_diag *diag);
int wim_site_load_string(const char *name, const char *text, size_t len, struct wim_site *ret,
			 struct wim_diag *diag);
/* A lane of the site (NULL if absent); add one (its defaults; NULL when full). */
struct wim_site_lane *wim_site_lane(struct wim_site *s, int lane);
struct wim_site_lane *wim_site_add_lane(struct wim_site *s, int lane);
/* Append a history entry; the oldest is dropped when the history is full. */
void wim_site_add_history(struct wim_site *s, const char *date, const char *tool, const char *summary);
/* Override the lanes' modes and calibrations with the site's; a site lane that is not
 * configured is an error at its position in the site file. Validates the result. */
int wim_config_apply_site(struct wim_config *c, const struct wim_site *s, struct wim_diag *diag);
/* The site as YAML that wim_site_load reads back (malloc'd, NUL-terminated). */
char *wim_site_to_yaml(const struct wim_site *s);
/* The calibration a lane has without one (the defaults of lanes[].calibration). */
void wim_calibration_defaults(struct wim_calibration_cfg *cal);

const struct wim_lane_cfg *wim_config_lane(const struct wim_config *c, int lane);
const char *wim_method_str(enum wim_method m);

#endif
