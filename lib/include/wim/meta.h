/* wim/meta.h: capture metadata: station, streams and their channel lists, and the joint
 * geometry of each lane segment. Stored as the JSON payload of the first frame of a
 * capture file (docs/stream-format.md) and shared with the configuration model. */
#ifndef WIM_META_H
#define WIM_META_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "wim/common.h"

#define WIM_MAX_LANES 8
#define WIM_MAX_STREAMS 8
#define WIM_MAX_STREAM_CHANNELS 64
#define WIM_MAX_BARS 4
#define WIM_MAX_LAMELLAE 4
#define WIM_NAME_LEN 32

#define WIM_META_SCHEMA "wim-capture-meta/1"

enum wim_channel_end {
	WIM_END_FRONT = 1, /* load cell at the bridge-side end of a support bar */
	WIM_END_REAR = 2, /* load cell at the abutment-side end */
	WIM_END_GAP = 3, /* draw-wire gap-width sensor of the lane segment */
};

struct wim_channel_meta {
	char name[WIM_NAME_LEN];
	int lane; /* 1-based */
	int bar; /* 1-based support bar; 0 for the gap sensor */
	enum wim_channel_end end;
	char unit[8]; /* "kN" or "mm" */
	double scale; /* engineering value = raw * scale + offset (raw counts for int32 frames) */
	double offset;
};

/* Geometry of one lane segment of the joint. x runs in the driving direction with x = 0 at
 * the joint centre; y runs across the lane from the segment's left edge. */
struct wim_joint_geometry {
	int n_lamellae;
	double lamella_width_m; /* top width of a lamella in x */
	double gap_nominal_m; /* each of the n_lamellae + 1 gaps at the nominal opening */
	double segment_length_m; /* lamella length across the lane (y) */
	double segment_y0_m; /* y of the segment's left edge in road coordinates */
	int n_bars;
	double bar_y_m[WIM_MAX_BARS]; /* support bar positions along the lamellae */
	double bar_end_offset_m; /* bearing distance beyond the outer gap edges (x) */
	double lamella_drop_mm; /* lamella tops below the pavement */
	int direction; /* +1: traffic goes from the front (bridge) side to the rear */
};

struct wim_stream_meta {
	uint32_t stream_id;
	uint32_t sample_rate_hz;
	int encoding; /* enum wim_encoding */
	int n_channels;
	struct wim_channel_meta ch[WIM_MAX_STREAM_CHANNELS];
};

struct wim_lane_meta {
	int lane;
	struct wim_joint_geometry joint;
};

struct wim_capture_meta {
	char station_id[64];
	char station_name[128];
	int n_streams;
	struct wim_stream_meta streams[WIM_MAX_STREAMS];
	int n_lanes;
	struct wim_lane_meta lanes[WIM_MAX_LANES];
	char generator[128]; /* free text: tool, version, scenario */
	uint64_t seed;
};

/* Geometry helpers: total opening of all gaps at a gap width, lamella centre x. */
double wim_joint_total_width_m(const struct wim_joint_geometry *g, double gap_m);
double wim_joint_lamella_x_m(const struct wim_joint_geometry *g, double gap_m, int lamella);
/* x of a bar's front (bridge-side) and rear bearing. */
double wim_joint_bearing_x_m(const struct wim_joint_geometry *g, double gap_m, enum wim_channel_end e);
/* The lever constant of the moment speed: for a load crossing at v, the first-moment times of
 * the rear and front bearing sums differ by K / v, K = 4 Σ x_j² / (n_lamellae · L_bar), x_j the
 * lamella centres at the gap, L_bar the bearings' distance (lever rule; docs/correction.md). */
double wim_joint_moment_k_m(const struct wim_joint_geometry *g, double gap_m);
/* Default A9-like geometry (3 lamellae, 3 bars, 3.75 m segment). */
void wim_joint_geometry_default(struct wim_joint_geometry *g);
int wim_joint_geometry_check(const struct wim_joint_geometry *g, struct wim_diag *diag);
/* Read the geometry keys of a YAML mapping (the JSON key names: n_lamellae, lamella_width_m,
 * gap_nominal_m, segment_length_m, segment_y0_m, bar_y_m, bar_end_offset_m, lamella_drop_mm,
 * direction) into g; absent keys keep g's values, other keys are left to the caller. Errors
 * name the key at file:line:column (c->err, also returned); g is untouched on failure. */
struct wim_yctx;
struct wim_ynode;
int wim_joint_geometry_parse(struct wim_yctx *c, const struct wim_ynode *node, struct wim_joint_geometry *g);

/* JSON (de)serialisation. to_json returns a malloc'd string (caller frees) or NULL. */
char *wim_meta_to_json(const struct wim_capture_meta *m);
int wim_meta_from_json(const char *json, size_t len, struct wim_capture_meta *ret, struct wim_diag *diag);

const struct wim_stream_meta *wim_meta_find_stream(const struct wim_capture_meta *m, uint32_t stream_id);
const struct wim_lane_meta *wim_meta_find_lane(const struct wim_capture_meta *m, int lane);
const char *wim_channel_end_str(enum wim_channel_end e);
int wim_channel_end_parse(const char *s, enum wim_channel_end *ret);

#endif
