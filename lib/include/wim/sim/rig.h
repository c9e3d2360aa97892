/* wim/sim/rig.h: the virtual test rig: executes a scenario plan sample by sample. Every lane
 * segment is a joint model (wim/sim/joint.h); every passage is a vehicle model running over
 * its own road profile (wim/sim/vehicle.h, road.h) and loading the lamellae through its tyre
 * patches (contact.h); the sensors (sensor.h) turn bearing forces and gap widths into the
 * DAQ's frames. The rig hands frames and ground truth to callbacks and does no I/O itself. */
#ifndef WIM_SIM_RIG_H
#define WIM_SIM_RIG_H

#include "wim/meta.h"
#include "wim/sim/joint.h"
#include "wim/sim/scenario.h"
#include "wim/sim/truth.h"
#include "wim/stream.h"

/* One lane segment's sample as the joint sees it, without the sensors: the loads the tyres
 * apply to each lamella now (N; side 0 the left wheels, 1 the right ones; lamella 0 first in
 * the direction of travel), where across the segment each side's load acts (the load-weighted
 * mean of its tyres' places, segment coordinates, m; NAN without load), and the bearing forces
 * less their preload (N, bearing 2·bar + end, front 0). */
#define WIM_RIG_S_POWERS 5 /* s⁰..s⁴ in wim_rig_loads.lamella_s_n */

struct wim_rig_loads {
	int lane;
	uint64_t k; /* sample, from 0 */
	int n_lamellae, n_bearings;
	double lamella_n[2][WIM_MAX_LAMELLAE];
	double wheel_y_m[2];
	/* per lamella, Σ over the tyres on it of its load times s⁰..s⁴, s = its place across the
	 * segment over the segment's length, from the middle (the joint's load shapes are quartic
	 * in s, so the bearing forces are linear in these); a hammer impulse's force counts here
	 * too (not in lamella_n) */
	double lamella_s_n[WIM_MAX_LAMELLAE][WIM_RIG_S_POWERS];
	double bearing_n[WIM_JOINT_MAX_BEARINGS];
};

struct wim_rig_sink {
	void *ctx;
	/* one frame of a lane's stream: interleaved samples, channel order as in the metadata */
	int (*frame)(void *ctx, const struct wim_frame_header *h, const float *samples);
	/* a passage is complete (called in order of completion) */
	int (*truth)(void *ctx, const struct wim_truth_vehicle *t);
	/* optional, per lane segment and sample: what the joint sees (struct wim_rig_loads), for
	 * studies of its response (tests/bench/joint_model_fit.c) */
	int (*loads)(void *ctx, const struct wim_rig_loads *l);
};

struct wim_rig;

int wim_rig_create(const struct wim_scenario *s, const struct wim_plan *plan, struct wim_rig **ret,
		   struct wim_diag *diag);
void wim_rig_free(struct wim_rig *r);
/* The capture metadata of the streams this rig produces. */
void wim_rig_meta(const struct wim_rig *r, struct wim_capture_meta *ret);
/* Run until the plan's end (or until t_end_ns if earlier, if > 0). Returns 0 or the first
 * callback error. Can be called repeatedly to run in slices (for real-time streaming). */
int wim_rig_run(struct wim_rig *r, int64_t t_end_ns, const struct wim_rig_sink *sink);
int64_t wim_rig_now_ns(const struct wim_rig *r);
int wim_rig_done(const struct wim_rig *r);

/* Counters for benchmarks. */
struct wim_rig_stats {
	uint64_t samples; /* per lane */
	uint64_t joint_steps; /* non-idle joint steps */
	uint64_t vehicle_steps;
	uint64_t passages_done;
};
void wim_rig_stats(const struct wim_rig *r, struct wim_rig_stats *ret);

#endif
