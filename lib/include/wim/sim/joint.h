/* wim/sim/joint.h: the lumped model of one lane segment of the modular expansion joint
 * (seed 001, Fig. 3): n_lamellae lamellae x 5 modal masses whose deflection along the lane is
 * the 4th-order polynomial through them, support bars as rigid bodies with hub and pitch,
 * linear rubber mounts lamella/bar, bar/bridge (front bearing) and bar/road (rear bearing)
 * with non-proportional damping: 3 x 5 + 3 x 2 = 21 DOF for the standard joint.
 * The model is linear and is advanced exactly: complex modal decomposition of the damped
 * state equations, first-order-hold input between samples. The load cells measure the force
 * in the bearings (front and rear of each bar), including the joint's dead-weight preload.
 *
 * Coordinates: x in the driving direction, x = 0 at the joint centre; y along the lamellae
 * from the segment's left edge; loads and bearing forces positive downward (compression). */
#ifndef WIM_SIM_JOINT_H
#define WIM_SIM_JOINT_H

#include <stdbool.h>

#include "wim/meta.h"
#include "wim/sim/vehicle.h" /* struct wim_mode */
#include "wim/yamldoc.h"

#define WIM_JOINT_NODES 5 /* modal masses per lamella */
#define WIM_JOINT_MAX_DOF (WIM_MAX_LAMELLAE * WIM_JOINT_NODES + 2 * WIM_MAX_BARS)
#define WIM_JOINT_MAX_BEARINGS (2 * WIM_MAX_BARS)

struct wim_joint_params {
	struct wim_joint_geometry geom;
	double lamella_mass_kg_m; /* mass per metre of lamella (with its top plate) */
	double lamella_ei_nm2; /* bending stiffness */
	double lamella_zeta; /* structural damping ratio of lamella bending (stiffness-prop.) */
	double bar_mass_kg; /* one support bar */
	double bar_pitch_inertia_kgm2;
	double mount_lb_k_n_m, mount_lb_c_ns_m; /* lamella/bar elastomer (each crossing) */
	double mount_bb_k_n_m, mount_bb_c_ns_m; /* bar/bridge: front sliding bearing */
	double mount_br_k_n_m, mount_br_c_ns_m; /* bar/road: rear sliding bearing */
	double gravity_m_s2;
};

/* The rig's default lane segment: modes in the 98–986 Hz range, first bending near 100 Hz. */
void wim_joint_params_default(struct wim_joint_params *p);
int wim_joint_params_parse(struct wim_yctx *c, const struct wim_ynode *node, struct wim_joint_params *ret);
int wim_joint_params_check(const struct wim_joint_params *p, struct wim_diag *diag);

struct wim_joint;

/* Build the model for a sample rate (allocates; the per-sample calls never do). */
int wim_joint_create(const struct wim_joint_params *p, double sample_rate_hz, struct wim_joint **ret,
		     struct wim_diag *diag);
void wim_joint_free(struct wim_joint *j);
int wim_joint_n_dof(const struct wim_joint *j);
int wim_joint_n_bearings(const struct wim_joint *j); /* 2 x n_bars */

/* Damped modes (frequency, damping ratio, dominant DOF such as "lamella 2 node 3", "bar 1
 * pitch"), ascending in frequency. */
int wim_joint_modes(const struct wim_joint *j, struct wim_mode *ret, int max, int *ret_n);

/* Per sample: clear, add the loads acting now, step. Loads are point forces on lamella
 * `lamella` (0-based) at y (m, segment coordinates), N downward. */
void wim_joint_clear_loads(struct wim_joint *j);
void wim_joint_add_load(struct wim_joint *j, int lamella, double y_m, double force_n);
/* Advance one sample period with first-order hold from the previous sample's loads. */
void wim_joint_step(struct wim_joint *j);
/* Bearing forces now (N, compression positive, with preload): [bar0 front, bar0 rear,
 * bar1 front, ...]. */
void wim_joint_bearing_forces(const struct wim_joint *j, double *ret_n);
/* Dead-weight preload of each bearing (N), same order. */
void wim_joint_preload(const struct wim_joint *j, double *ret_n);
/* Dynamic downward deflection of a lamella's top at y (m), for the tyre contact. */
double wim_joint_deflection_m(const struct wim_joint *j, int lamella, double y_m);
/* True when no load acts and the vibration has decayed below the noise floor (1e-3 N in
 * every bearing): the caller may skip stepping until the next load. */
bool wim_joint_idle(const struct wim_joint *j);
/* Reset to rest. */
void wim_joint_reset(struct wim_joint *j);

/* Static response to a unit load (no inertia): bearing forces for 1 N at (lamella, y), used
 * by tests (equilibrium) and as the correction stage's influence lines. */
int wim_joint_static_influence(const struct wim_joint *j, int lamella, double y_m, double *ret_n);

#endif
