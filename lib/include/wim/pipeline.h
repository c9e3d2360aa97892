/* wim/pipeline.h: the correction stage as one streaming object, the same code for the daemon
 * (live sources) and the offline tools (captures): frames in, vehicle records, axle events
 * and health out. Per channel: scaling, zero tracking while idle, health; per lane: event
 * detection, removal of the joint's dynamics, speed, lateral offset; then vehicle assembly
 * across lanes, classification, limits, flags and uncertainty. It works on data time only,
 * so the same frames give the same records whatever the wall clock or the interleaving of
 * streams. Memory is bounded by the event window; pushing a frame never allocates. */
#ifndef WIM_PIPELINE_H
#define WIM_PIPELINE_H

#include "wim/config.h"
#include "wim/record.h"
#include "wim/stream.h"

struct wim_pipeline;

struct wim_pipeline_sink {
	void *ctx;
	/* a finished vehicle and the raw snippets of the lane(s) it was measured on */
	void (*vehicle)(void *ctx, const struct wim_vehicle_record *r, const struct wim_snippet *snippets,
			int n_snippets);
	/* an axle as soon as it is measured (may be NULL) */
	void (*axle)(void *ctx, const struct wim_axle_event *e);
	/* every closed event of a lane with its raw snippet, also those without axles (impulses,
	 * ghosts), after its axles were measured (may be NULL): modal identification */
	void (*event)(void *ctx, int lane, int n_axles, const struct wim_snippet *snippet);
};

enum wim_channel_status {
	WIM_CH_OK = 0,
	WIM_CH_MISSING = 1, /* configured but not in the frames (or its stream is silent) */
	WIM_CH_NAN = 2,
	WIM_CH_STUCK = 3,
	WIM_CH_SATURATED = 4,
	WIM_CH_NOISY = 5,
	WIM_CH_DEAD = 6, /* reads 0 while the others see load */
};

struct wim_channel_health {
	char name[WIM_NAME_LEN];
	int lane;
	enum wim_channel_status status;
	double zero_kn; /* tracked zero (preload) */
	double noise_kn; /* idle noise, standard deviation */
	uint64_t bad_samples;
};

struct wim_stream_health {
	uint32_t stream_id;
	uint64_t frames, samples;
	uint64_t seq_gaps, frames_lost, duplicates, reordered;
	uint64_t clock_jumps, unsynced_frames, overruns;
	uint64_t wrong_layout; /* frames whose channel count or rate disagree with the configuration */
	int64_t last_t_ns;
};

struct wim_lane_health {
	int lane;
	int in_event;
	double gap_mm;
	int gap_ok;
	uint64_t events, axles, vehicles, flagged;
	double steer_drift_factor; /* steer-axle drift tracking (reported, never applied) */
	uint64_t steer_samples;
	uint64_t zero_resets; /* zeros taken again after an event cut at max_event_s while loaded */
	/* with the joint's response: the axles from deconv_min_kmh whose speed came from it, and
	 * those it was tried on and not used (no passage found, or 10 % or more off the moments'
	 * speed); a response that no longer fits the joint shows in the second */
	uint64_t deconv_used, deconv_refused;
	/* the misfit the response leaves over a fast axle's crossing, over what the load cells'
	 * idle noise alone would leave: a geometric mean over about the last 32 such axles, 0
	 * before the first. Its level depends on the site and its traffic (on the rig 0.7-50); a
	 * response whose modes are 1 % off the joint's raises it about tenfold */
	double deconv_fit_ratio;
};

struct wim_pipeline_health {
	int n_streams, n_channels, n_lanes;
	struct wim_stream_health streams[WIM_MAX_STREAMS];
	struct wim_channel_health channels[WIM_CFG_MAX_CHANNELS];
	struct wim_lane_health lanes[WIM_MAX_LANES];
	uint64_t unknown_stream_frames;
	uint64_t metadata_frames;
	uint64_t vehicles, axles;
};

int wim_pipeline_create(const struct wim_config *cfg, const struct wim_pipeline_sink *sink,
			struct wim_pipeline **ret, struct wim_diag *diag);
void wim_pipeline_free(struct wim_pipeline *p);
/* One decoded frame. Metadata frames are checked against the configuration (a channel of the
 * capture missing from the configuration is reported in diag and counted, not fatal). */
int wim_pipeline_push(struct wim_pipeline *p, const struct wim_frame_view *f);
/* End of input: close open events, emit every pending vehicle. */
int wim_pipeline_flush(struct wim_pipeline *p);
void wim_pipeline_get_health(const struct wim_pipeline *p, struct wim_pipeline_health *ret);
const char *wim_channel_status_str(enum wim_channel_status s);

#endif
