/* wim/sim/scenario.h: what the virtual test rig simulates: a scenario file (YAML) describes
 * the station, the lanes and their joint segments, the road, the sensors and the traffic
 * (mixed traffic, reference runs with named trucks, isolated hits for modal identification);
 * wim_scenario_plan() turns it, deterministically from the seed, into a list of vehicle
 * passages and impulses that the rig (wim/sim/rig.h) executes. */
#ifndef WIM_SIM_SCENARIO_H
#define WIM_SIM_SCENARIO_H

#include <stdint.h>

#include "wim/meta.h"
#include "wim/sim/joint.h"
#include "wim/sim/road.h"
#include "wim/sim/sensor.h"
#include "wim/sim/vehicle.h"

#define WIM_SCEN_MAX_TYPES 24
#define WIM_SCEN_MAX_RUNS 32

enum wim_scenario_kind {
	WIM_SCEN_TRAFFIC = 0,
	WIM_SCEN_REFERENCE = 1,
	WIM_SCEN_HITS = 2,
};

enum wim_speed_dist {
	WIM_SPEED_NORMAL = 0, /* mean, sd, truncated to [min, max] */
	WIM_SPEED_UNIFORM = 1,
};

struct wim_speed_spec {
	enum wim_speed_dist dist;
	double mean_kmh, sd_kmh, min_kmh, max_kmh;
};

/* A vehicle type in the traffic mix of a lane. */
struct wim_mix_entry {
	int type; /* index into scenario.types */
	double share; /* of the lane's flow */
	struct wim_speed_spec speed;
};

struct wim_scen_lane {
	int lane;
	struct wim_joint_params joint; /* geometry (incl. segment_y0_m) and structure */
	double flow_veh_h;
	int n_mix;
	struct wim_mix_entry mix[WIM_SCEN_MAX_TYPES];
	double offset_mean_m, offset_sd_m; /* lateral offset of the vehicle centre from the lane centre */
	double straddle_fraction; /* vehicles driving on the lane boundary */
	double braking_fraction; /* vehicles decelerating through the joint */
	double min_gap_s; /* last axle of one to first axle of the next */
};

/* Reference run: a named truck, several speeds, several passes. */
struct wim_scen_run {
	int type;
	int lane;
	int n_speeds;
	double speeds_kmh[16];
	int passes;
	double offset_m;
	double offset_sd_m;
};

struct wim_scenario {
	char path[256];
	enum wim_scenario_kind kind;
	uint64_t seed;
	int64_t start_t_ns;
	double duration_s; /* traffic, hits */
	uint32_t sample_rate_hz;
	int frame_samples;
	char station_id[64], station_name[128];
	int n_lanes;
	struct wim_scen_lane lanes[WIM_MAX_LANES];
	struct wim_road_params road;
	struct wim_sensor_params sensors;
	double gap_amplitude_mm; /* slow gap variation (temperature), sinusoid */
	double gap_period_s;
	double approach_s; /* simulated run-up before the first axle reaches the joint */
	int n_types;
	struct wim_veh_params types[WIM_SCEN_MAX_TYPES];
	/* reference */
	int n_runs;
	struct wim_scen_run runs[WIM_SCEN_MAX_RUNS];
	double run_gap_s; /* time between passages in reference and hits scenarios */
	/* hits */
	int impulses_per_lane;
	double impulse_kn, impulse_ms;
	double impulse_margin_m; /* hits stay this far from the segment's ends (at most 0.45 of it) */
};

int wim_scenario_load(const char *path, struct wim_scenario *ret, struct wim_diag *diag);
int wim_scenario_parse(const char *path, struct wim_yctx *c, const struct wim_ynode *root,
		       struct wim_scenario *ret);
void wim_scenario_defaults(struct wim_scenario *s);

/* One planned vehicle passage. */
struct wim_passage {
	uint32_t id; /* 1-based, in order of t_joint_ns */
	int type;
	int lane; /* lane of the vehicle centre */
	int64_t t_joint_ns; /* first axle at the joint centre (x = 0) */
	double speed_mps; /* at the joint */
	double accel_mps2; /* constant, negative when braking */
	double y_center_m; /* vehicle centre line in road coordinates */
	double offset_m; /* from the lane centre */
	int straddling;
	double park_x_m; /* speed 0: the first axle stays at this x (static tests) */
	double payload_kg[WIM_VEH_MAX_BODIES];
	uint64_t seed; /* its road */
};

/* An impulse on a lamella (hammer tap for modal identification). */
struct wim_impulse {
	int lane;
	int64_t t_ns;
	int lamella;
	double y_m;
	double force_n;
	double duration_s;
};

struct wim_plan {
	int n_passages, cap_passages;
	struct wim_passage *passages;
	int n_impulses, cap_impulses;
	struct wim_impulse *impulses;
	int64_t end_t_ns;
};

int wim_scenario_plan(const struct wim_scenario *s, struct wim_plan *ret);
void wim_plan_free(struct wim_plan *p);
const char *wim_scenario_kind_str(enum wim_scenario_kind k);

#endif
