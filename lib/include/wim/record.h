/* wim/record.h: the vehicle record the correction stage produces and every output carries
 * (JSON lines of wim-process, MQTT payloads, DDS samples, the SQLite archive). Field names
 * carry their units. The JSON form is documented in docs/records.md (schema version below). */
#ifndef WIM_RECORD_H
#define WIM_RECORD_H

#include <stdbool.h>
#include <stdint.h>

#include "wim/common.h"

#define WIM_RECORD_SCHEMA_VERSION 1
#define WIM_RECORD_MAX_AXLES 12
#define WIM_RECORD_MAX_GROUPS 8
#define WIM_RECORD_ID_LEN 96

/* Validity and quality flags (bit set; docs/records.md). */
enum wim_record_flag {
	WIM_FLAG_SPEED_CHANGE = 1u << 0, /* speed differs between axles beyond tolerance */
	WIM_FLAG_STRADDLING = 1u << 1, /* drove on the boundary of two lane segments (merged) */
	WIM_FLAG_PARTIAL = 1u << 2, /* event cut by a data gap, start-up or end of input */
	WIM_FLAG_OVERLAP = 1u << 3, /* axle responses overlapped too much to separate cleanly */
	WIM_FLAG_SENSOR_FAULT = 1u << 4, /* a channel of the lane was unhealthy during the event */
	WIM_FLAG_OUT_OF_RANGE = 1u << 5, /* speed or load outside the calibrated range */
	WIM_FLAG_GAP_FALLBACK = 1u << 6, /* gap sensor missing or implausible: nominal gap used */
	WIM_FLAG_DATA_GAP = 1u << 7, /* lost, duplicated or reordered frames in the event */
	WIM_FLAG_CLOCK = 1u << 8, /* DAQ clock unsynchronised or jumped */
	WIM_FLAG_SATURATED = 1u << 9, /* a channel saturated */
	WIM_FLAG_UNCLASSIFIED = 1u << 10, /* no classification rule matched */
	WIM_FLAG_IMPLAUSIBLE = 1u << 11, /* plausibility checks failed (steer axle, spacing, gross) */
	WIM_FLAG_GHOST_SUSPECT = 1u << 12, /* single light axle, probably not a vehicle */
	WIM_FLAG_OFF_EDGE = 1u << 13, /* a wheel probably beyond the instrumented width: loads short */
};

/* Overload flags (bit set) against the limits of the configuration. */
enum wim_overload_flag {
	WIM_OVERLOAD_AXLE = 1u << 0,
	WIM_OVERLOAD_GROUP = 1u << 1,
	WIM_OVERLOAD_GROSS = 1u << 2,
};

struct wim_axle_record {
	int64_t t_ns; /* axle at the joint centre */
	double load_kn; /* quasi-static axle load, calibrated */
	double load_left_kn; /* wheel loads */
	double load_right_kn;
	double uncertainty_kn; /* standard uncertainty of load_kn against the static load */
	double spacing_m; /* to the previous axle, 0 for the first */
	double speed_kmh; /* this axle's own speed estimate */
	double lateral_offset_m; /* load centroid from the lane centre (+ right) */
	int group; /* index into the vehicle's groups */
	double raw_peak_kn; /* peak of the lane force sum (diagnostics, naive baseline) */
};

enum wim_group_kind { WIM_GROUP_SINGLE = 1, WIM_GROUP_TANDEM = 2, WIM_GROUP_TRIDEM = 3 };

struct wim_group_record {
	int first_axle;
	int n_axles;
	double load_kn;
	double limit_kn; /* from the limits table, 0 if none applies */
};

struct wim_vehicle_record {
	int schema_version;
	char record_id[WIM_RECORD_ID_LEN]; /* unique and reproducible: station, lane, first axle time */
	char station_id[64];
	int lane;
	int lanes_mask; /* every lane segment the vehicle touched (bit lane-1) */
	int64_t t_ns; /* first axle at the joint centre, ns since the Unix epoch */
	double speed_kmh;
	double lateral_offset_m;
	int n_axles;
	struct wim_axle_record axles[WIM_RECORD_MAX_AXLES];
	int n_groups;
	struct wim_group_record groups[WIM_RECORD_MAX_GROUPS];
	double gvw_kn;
	double gvw_uncertainty_kn;
	double length_m; /* first to last axle */
	char class_tls[16];
	char class_tls5[16];
	int class_fhwa;
	uint32_t flags;
	uint32_t overload;
	bool valid;
	char method[16]; /* correction method used */
	char calibration_id[64]; /* which calibration produced the loads */
};

/* A raw signal snippet of one vehicle: every channel of the lane(s) around the event, kept so
 * that the record can be re-processed later with a new calibration. */
struct wim_snippet {
	uint32_t stream_id;
	int64_t t0_ns;
	uint32_t sample_rate_hz;
	int n_channels;
	int n_samples;
	const float *samples; /* interleaved, engineering units */
};

/* An axle as soon as it is measured (before vehicle assembly), for low-latency consumers. */
struct wim_axle_event {
	char station_id[64];
	int lane;
	int64_t t_ns;
	double load_kn;
	double speed_kmh;
	double lateral_offset_m;
	uint32_t flags;
	uint64_t seq; /* per lane */
};

/* JSON (one line, malloc'd). */
char *wim_record_to_json(const struct wim_vehicle_record *r);
int wim_record_from_json(const char *text, size_t len, struct wim_vehicle_record *ret, struct wim_diag *diag);
/* Names of the set flags, comma-separated, into buf. */
const char *wim_record_flags_str(uint32_t flags, char *buf, size_t len);
void wim_record_make_id(struct wim_vehicle_record *r);

#endif
