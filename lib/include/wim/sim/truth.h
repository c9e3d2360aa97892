/* wim/sim/truth.h: ground truth of simulated passages, one JSON object a line
 * (schema wim-truth/1, documented in docs/virtual-test-rig.md), written by the rig and read
 * by the accuracy evaluation. */
#ifndef WIM_SIM_TRUTH_H
#define WIM_SIM_TRUTH_H

#include <stdint.h>

#include "wim/common.h"
#include "wim/sim/vehicle.h"

#define WIM_TRUTH_SCHEMA "wim-truth/1"

struct wim_truth_axle {
	double position_m; /* behind the first axle */
	double spacing_m; /* to the previous axle, 0 for the first */
	int64_t t_ns; /* this axle at the joint centre */
	double static_kn, static_left_kn, static_right_kn;
	double y_left_m, y_right_m; /* wheel centre lines, road coordinates */
	int tyres_per_side;
	/* mean instantaneous tyre force while the axle's contact patches touch the lamellae,
	 * weighted by the share of the force the lamellae carry (what the joint can know) */
	double mean_kn, mean_left_kn, mean_right_kn;
	int samples_on_joint;
	/* the speed the correction stage's moment principle gives when the joint's dynamics are
	 * removed exactly: K / (t̄_rear − t̄_front) of the applied lamella loads, each lamella's share
	 * to the front and rear bearings by the lever rule (docs/correction.md); it differs from
	 * speed_kmh by how the tyre force varies over the crossing. 0 when not on the joint. */
	double speed_moments_kmh;
	/* the speed of the load centroid principle with the joint's dynamics removed exactly: the
	 * centroid of the applied lamella loads along the direction of travel passes the two gap
	 * centres of the middle lamella pitch / v apart; the tyre force cancels in the centroid.
	 * 0 when a passage is missing. */
	double speed_centroid_kmh;
};

struct wim_truth_vehicle {
	uint32_t id;
	char vehicle[WIM_VEH_NAME_LEN];
	int lane;
	int lanes_mask; /* bit (lane-1) for every lane segment a wheel touched */
	int straddling;
	int64_t t_ns; /* first axle at the joint centre */
	double speed_kmh;
	double accel_mps2;
	double lateral_offset_m; /* vehicle centre from the lane centre */
	double y_center_m;
	char class_tls[16], class_tls5[16];
	int class_fhwa;
	double gvw_kn;
	double length_m; /* first to last axle */
	double overall_length_m;
	int n_axles;
	struct wim_truth_axle axles[WIM_VEH_MAX_AXLES];
};

/* One line of JSON (malloc'd, no newline). */
char *wim_truth_to_json(const struct wim_truth_vehicle *t);
int wim_truth_from_json(const char *line, size_t len, struct wim_truth_vehicle *ret, struct wim_diag *diag);

#endif
