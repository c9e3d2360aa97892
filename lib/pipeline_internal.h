/* pipeline_internal.h: the correction stage's internal state, shared by pipeline.c (streams,
 * channels, detection), event.c (axles of one event: the joint's dynamics removed) and
 * assembly.c (straddling, vehicles, records). Not a public header. */
#ifndef WIM_PIPELINE_INTERNAL_H
#define WIM_PIPELINE_INTERNAL_H

#include "wim/pipeline.h"
#include "wim/response.h"

#define PL_MAX_SLOTS (2 * WIM_MAX_BARS + 1) /* bearings then the gap sensor */
#define PL_RING_S 0.5 /* history kept per lane beyond the longest event */
#define PL_MAX_EVENT_AXLES 24
#define PL_MAX_PENDING 256 /* axles waiting for straddle merging and assembly */
#define PL_BAD_SENSOR 1 /* a channel value was unusable and replaced by 0 */
#define PL_BAD_DATA_GAP 2 /* the sample was lost (sequence gap) */
#define PL_T_MAX_NS ((int64_t)1 << 62) /* frame times beyond ±2^62 ns (146 years) are refused */
#define PL_SILENT_NS INT64_C(5000000000) /* a stream this far behind the newest is silent */
#define PL_RATE_FRAMES 8 /* frames in a row at another rate before a lane follows it */
#define PL_REORDER_FRAMES 64 /* frames further behind than this are a DAQ restart, not reordering */
#define PL_REZERO_S 0.25 /* the stretch a stepped zero is taken again from */
#define PL_ZERO_CLIP2 64.0 /* idle deviations beyond 8 sigma are clipped in the zero tracking */
#define PL_ZERO_SD_MIN2 (0.005 * 0.005) /* kN^2: the noise floor of that sigma */
#define PL_FAULT_HOLD_S 1.0 /* clean data a faulty channel must give before it counts as ok again */
#define PL_DECONV_WINDOW_S 0.4 /* the deconvolution's window: the next power of two of samples */
#define PL_DECONV_LAMBDA 0.1 /* its regularisation on the loads' second differences */

struct pl_channel {
	int cfg_index;
	int lane_index;
	int slot;
	double scale, offset, range_kn;
	double zero_kn, var_kn2;
	uint64_t n_idle;
	float last_value;
	uint64_t same_run; /* consecutive identical samples */
	uint64_t good_run; /* consecutive clean samples since the last faulty one */
	enum wim_channel_status status;
	uint64_t bad_samples;
	int seen;
};

struct pl_stream {
	uint32_t id;
	int lane_index; /* the lane its channels feed */
	int n_map;
	int map[WIM_FRAME_MAX_CHANNELS]; /* frame channel index -> pipeline channel, -1 unused */
	int started;
	uint32_t next_seq;
	int64_t next_t_ns;
	uint32_t rate_hz;
	int behind_run; /* consecutive frames far behind the sequence (a restart after PL_REORDER_FRAMES) */
	uint32_t new_rate_hz; /* another rate than rate_hz, seen new_rate_run frames in a row */
	int new_rate_run;
	struct wim_stream_health h;
};

/* One measured axle, before vehicle assembly. */
struct pl_axle {
	int lane_index;
	int lanes_mask;
	int64_t t_ns;
	double speed_kmh;
	/* the hump's half-height duration times the axle's speed over the joint's loaded width:
	 * about 1.05 when the tyre force is steady over the crossing; far off it, the force
	 * varied (a hopping wheel) and the speed from the moments is not to be trusted */
	double dur_ratio;
	/* (max − min) / mean of the smoothed lane sum while the whole patch is on the joint: how
	 * much the tyre force varied over the crossing, which is what disturbs the axle's speed */
	double force_var;
	/* the speed is the load centroid's (level_speed), which the tyre force does not weight,
	 * rather than the moments' (and so carries no speed factor; a fitted one carries the
	 * centroid factor instead) */
	bool level_speed;
	/* the centroid passed only one of its two levels while the lane was loaded: the tyre landed
	 * on the joint or left it half-way (a hopping wheel), and neither the centroid nor the
	 * moments (which then read up to 5 times off) say its speed; the vehicle's does */
	bool speed_partial;
	/* the expected scatter of speed_kmh, relative (event.c: the centroid's, the moments' by
	 * force_var, or the two together): the axle's weight in the vehicle's speed */
	double speed_sd_rel;
	double load_kn; /* calibrated */
	double load_uncal_kn;
	double area_kns; /* corrected ∫S dt (kN·s); load = v · area / b_eff for the area method */
	double b_eff_m;
	double cal_at_speed; /* calibration factor used */
	double peak_kn;
	double left_kn, right_kn;
	double y_road_m; /* load centroid in road coordinates */
	double uncertainty_kn;
	uint32_t flags;
	uint32_t event_id;
	int merged; /* consumed by a straddle merge into another axle */
	uint32_t partner_event; /* the event of the axle merged into this one (0: none) */
	int partner_lane;
};

/* A closed event's raw samples, kept until the vehicles that use it are emitted. */
struct pl_snippet {
	uint32_t event_id;
	int lane_index;
	int refs;
	struct wim_snippet s;
	float *buf;
};

struct pl_lane {
	const struct wim_lane_cfg *cfg;
	int lane;
	int index;
	int n_bars, n_bearings, n_slots;
	struct pl_channel *chp[PL_MAX_SLOTS]; /* the channel of each slot, NULL if not configured */
	uint32_t stream_id;
	uint32_t rate_hz;
	double dt;
	/* timeline: sample k was taken at t_base_ns + (k - k_base) / rate */
	int64_t t_base_ns;
	int64_t k_base;
	int64_t k; /* next sample index */
	int timeline_ok;
	/* rings of conditioned (zero removed, kN/mm) and raw engineering values */
	size_t ring_n;
	size_t ring_pos; /* k % ring_n, kept as k advances (no division per sample) */
	float *cond;
	float *raw;
	uint8_t *bad; /* per sample: a bad channel value was replaced */
	/* detection */
	double noise_sum_kn;
	double thr_on_kn, thr_off_kn; /* per frame */
	double zero_alpha; /* EWMA weight of the zero tracking */
	uint64_t zero_n; /* samples until the EWMA replaces the running mean */
	/* per-sample limits in samples, from the processing configuration at each frame */
	int64_t quiet_k; /* an event closes after this many quiet samples */
	int64_t max_event_k; /* and is cut at this length */
	uint64_t stuck_n; /* an unchanged value for longer is a stuck channel */
	uint64_t fault_hold_n; /* clean samples that end a channel's fault (PL_FAULT_HOLD_S) */
	int in_event;
	int rezero; /* an event was cut at max_event_s while loaded: take the zero again */
	int64_t ev_start_k, ev_last_above_k, ev_quiet_until_k;
	uint32_t ev_flags;
	uint32_t next_event_id;
	int64_t warmup_k;
	/* gap */
	double gap_m; /* one gap (of n_lamellae + 1) */
	int gap_ok;
	double gap_filt_mm;
	/* last sample time with data */
	int64_t last_t_ns;
	struct wim_lane_health h;
	/* steer-axle drift tracking: recent steer loads of loaded articulated trucks */
	double steer_hist[64];
	int n_steer;
	/* the joint's response (the configuration's response_file) and its inverse, with their
	 * buffers: the bearings over a window and the lamella loads (event.c, deconv_speed) */
	struct wim_response resp;
	struct wim_deconv *dc;
	double dc_fit_log; /* the fit ratio's running mean of its logarithm (event.c) */
	uint64_t dc_fit_n;
	int dc_n;
	double *dc_y, *dc_p;
};

struct pl_vehicle_open {
	int active;
	int n;
	struct pl_axle axles[WIM_RECORD_MAX_AXLES];
	int64_t last_t_ns;
	double last_speed_kmh;
};

/* doubles of wim_pipeline.work per sample of an event (event.c): the front, rear and bar sums, the
 * lane sum and its smoothing, and the load centroid's (level_speed 3, level_fit 6) */
#define PL_LEVEL_WORK 9
#define PL_EVENT_WORK(n_bars) (2 + (n_bars) + 2 + PL_LEVEL_WORK)

struct wim_pipeline {
	const struct wim_config *cfg;
	struct wim_pipeline_sink sink;
	int n_channels;
	struct pl_channel ch[WIM_CFG_MAX_CHANNELS];
	int n_streams;
	struct pl_stream streams[WIM_MAX_STREAMS];
	int n_lanes;
	struct pl_lane lanes[WIM_MAX_LANES];
	/* axles waiting for the watermark */
	int n_pending;
	struct pl_axle pending[PL_MAX_PENDING];
	struct pl_vehicle_open open[WIM_MAX_LANES];
	int n_snips, cap_snips;
	struct pl_snippet *snips;
	uint64_t axle_seq[WIM_MAX_LANES];
	uint64_t unknown_stream_frames, metadata_frames, vehicles, axles;
	/* work buffers for event analysis, sized at create */
	size_t work_n;
	double *work;
};

/* event.c: analyse one closed event of a lane: samples [k0, k1) of its ring. Appends the
 * axles found to the pipeline's pending list. */
int pl_event_analyse(struct wim_pipeline *p, struct pl_lane *l, int64_t k0, int64_t k1, uint32_t flags,
		     uint32_t event_id);
/* ring access */
static inline size_t pl_ring_pos(const struct pl_lane *l, int64_t k)
{
	return (size_t)(k % (int64_t)l->ring_n);
}

/* assembly.c */
/* a measured axle into the pending list (sorted by time; never refused, see there) */
void pl_assembly_add(struct wim_pipeline *p, const struct pl_axle *a);
/* everything older than the watermark can be merged and assigned; flush: all of it */
void pl_assembly_advance(struct wim_pipeline *p, int64_t watermark_ns, int flush);
void pl_snippet_release(struct wim_pipeline *p, uint32_t event_id, int lane_index);
int pl_snippet_store(struct wim_pipeline *p, struct pl_lane *l, int64_t k0, int64_t k1, uint32_t event_id);

/* time of a lane sample */
static inline int64_t pl_lane_t_ns(const struct pl_lane *l, int64_t k)
{
	return l->t_base_ns + (int64_t)((double)(k - l->k_base) * 1e9 / l->rate_hz + 0.5);
}

#endif
