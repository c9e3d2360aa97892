/* wim/sim/vehicle.h: vehicle models of the virtual test rig.
 *  - planar multi-body models after seed 001: rigid bodies with hub and pitch, axles with hop,
 *    suspension springs with the degressive compression/rebound damper of eq. 2, tyres with
 *    the first-order load lag of eq. 3, bodies coupled at king pins by vertical constraints
 *    (eq. 1) solved by index reduction with Baumgarte stabilisation; the wheel load of a
 *    planar model is split equally between its left and right wheels;
 *  - the 17-DOF three-axle truck of seed 002 (Table 3): body vertical, lateral, pitch, yaw,
 *    roll, each of six wheels vertical and lateral; linear springs and dampers; separate
 *    left and right wheel forces.
 * Parameters come from YAML data files (config/vehicles/), never from code.
 *
 * Coordinates: z up (m); body pitch positive nose up, so a point x metres ahead of a body's
 * centre of gravity moves z + x·pitch; axle positions are given relative to their body's CG,
 * positive forward. Forces are in N, tyre forces positive in compression (pushing the road). */
#ifndef WIM_SIM_VEHICLE_H
#define WIM_SIM_VEHICLE_H

#include <stdbool.h>

#include "wim/common.h"
#include "wim/yamldoc.h"

#define WIM_VEH_MAX_AXLES 10
#define WIM_VEH_MAX_BODIES 3
#define WIM_VEH_MAX_COUPLINGS 2
#define WIM_VEH_MAX_DOF 48
#define WIM_VEH_NAME_LEN 32

enum wim_veh_model {
	WIM_VEH_PLANAR = 1,
	WIM_VEH_17DOF = 2,
};

struct wim_veh_body_params {
	char name[WIM_VEH_NAME_LEN];
	double mass_kg; /* sprung mass without payload */
	double pitch_inertia_kgm2; /* about the lateral axis through the CG */
	double roll_inertia_kgm2; /* 17-DOF only */
	double yaw_inertia_kgm2; /* 17-DOF only */
	/* payload: a point mass drawn per vehicle in [min, max], placed x metres ahead of the CG;
	 * reference trucks set min = max */
	double payload_min_kg, payload_max_kg, payload_x_m;
	/* CG ahead of body 0's CG (m). Needed only for a body that no coupling places (a drawbar
	 * trailer on its own axles); for body 0 it is 0 and for a body that is body_b of a
	 * coupling it is derived from the coupling points (parse fills it in, create ignores any
	 * value given). */
	double x_cg_m;
	/* 17-DOF only (seed 002 Table 3): h1, height of the body CG above the upper lateral
	 * springs (they act between body and wheels); h2, height of the body CG above the lower
	 * lateral springs (tyre-road contact), recorded only, since wheels that translate make
	 * the lower springs' height irrelevant */
	double h1_m, h2_m;
};

struct wim_veh_axle_params {
	int body; /* index of the body it hangs from */
	double x_m; /* relative to the body's CG, forward positive */
	double mass_kg; /* unsprung mass of the axle (both sides) */
	/* suspension (both sides together): F = k·u + F_D(v), eq. 2 */
	double susp_k_n_m;
	double susp_d0_ns_m;
	double susp_pc_s_m; /* p_C > 0, compression */
	double susp_pr_s_m; /* p_R > p_C, rebound */
	/* tyres (all tyres of the axle together): F_S = k_T·(z_R − z_A), T_D·dF_D/dt = F_S − F_D */
	double tyre_k_n_m;
	double tyre_lag_s;
	double tyre_radius_m; /* unloaded radius */
	double tyre_k1_n_m; /* vertical stiffness of one tyre, for the contact length */
	int tyres_per_side; /* 1 single, 2 dual */
	double track_m; /* lateral distance of the left and right wheel centres */
	double dual_spacing_m; /* lateral distance of the two tyres of a dual wheel */
	/* 17-DOF only: lateral springs/dampers and the tyre (lower) damper, per side */
	double susp_lat_k_n_m, susp_lat_c_ns_m, tyre_c_ns_m, tyre_lat_k_n_m, tyre_lat_c_ns_m;
};

struct wim_veh_coupling {
	/* the point x_a ahead of body a's CG and the point x_b ahead of body b's CG move together
	 * vertically (king pin / fifth wheel) */
	int body_a, body_b;
	double x_a_m, x_b_m;
};

struct wim_veh_params {
	char name[WIM_VEH_NAME_LEN];
	char description[128];
	enum wim_veh_model model;
	int n_bodies;
	struct wim_veh_body_params bodies[WIM_VEH_MAX_BODIES];
	int n_axles; /* ordered front to rear */
	struct wim_veh_axle_params axles[WIM_VEH_MAX_AXLES];
	int n_couplings;
	struct wim_veh_coupling couplings[WIM_VEH_MAX_COUPLINGS];
	double baumgarte_f_hz; /* constraint stabilisation, default 10 Hz */
	double baumgarte_zeta; /* default 0.5 */
	double front_overhang_m; /* bumper ahead of the first axle */
	double rear_overhang_m; /* beyond the last axle */
	/* ground truth classes of this vehicle type */
	char class_tls[16]; /* TLS 8+1: Krad, Pkw, Lfw, PkwA, Lkw, LkwA, Sattel-Kfz, Bus, nk */
	char class_tls5[16]; /* TLS 5+1 */
	int class_fhwa; /* FHWA 13 */
};

/* Suspension damper force of eq. 2 (N) at compression velocity v (m/s; v >= 0 compression,
 * v < 0 rebound): d0·v/(1 + p_C·v) or d0·v/(1 − p_R·v); linear when p_C = p_R = 0. */
double wim_veh_damper_force_n(const struct wim_veh_axle_params *a, double v_m_s);
/* The damper's equivalent linear slope for a Gaussian velocity of standard deviation σ (m/s):
 * E[v·F(v)] / E[v²] (statistical linearisation); d0 at σ = 0 and for a linear damper. */
double wim_veh_damper_equivalent_ns_m(const struct wim_veh_axle_params *a, double sigma_m_s);
/* Whether any suspension damper of the type is degressive (p_C or p_R not 0). */
bool wim_veh_params_degressive(const struct wim_veh_params *p);

/* Read a vehicle data file; errors name the parameter and file:line:column. */
int wim_veh_params_load(const char *path, struct wim_veh_params *ret, struct wim_diag *diag);
int wim_veh_params_parse(struct wim_yctx *c, const struct wim_ynode *root, struct wim_veh_params *ret);
/* Physical plausibility (positive masses, p_R > p_C > 0, ...); -EINVAL with a diag naming it. */
int wim_veh_params_check(const struct wim_veh_params *p, struct wim_diag *diag);

struct wim_veh;

/* A vehicle instance with the given payload per body (kg, NULL: the minimum), in static
 * equilibrium on a flat road. Allocates once; stepping never allocates. */
int wim_veh_create(const struct wim_veh_params *p, const double *payload_kg, struct wim_veh **ret,
		   struct wim_diag *diag);
void wim_veh_free(struct wim_veh *v);
const struct wim_veh_params *wim_veh_get_params(const struct wim_veh *v);

int wim_veh_n_axles(const struct wim_veh *v);
/* Distance of axle i behind the first axle (m; 0 for the first). */
double wim_veh_axle_pos_m(const struct wim_veh *v, int axle);
/* Static loads at equilibrium on a flat road (N), per wheel (a wheel = all tyres of one side). */
void wim_veh_static_wheel_loads(const struct wim_veh *v, double *ret_left_n, double *ret_right_n);

/* Put the vehicle back into static equilibrium with the given road heights under its wheels. */
void wim_veh_reset(struct wim_veh *v, const double *zr_left_m, const double *zr_right_m);

/* Advance by dt (RK4). Road heights under each wheel at the start (zr0) and end (zr1) of the
 * step; they are interpolated linearly inside it. Arrays have n_axles entries. */
void wim_veh_step(struct wim_veh *v, double dt, const double *zr0_left, const double *zr0_right,
		  const double *zr1_left, const double *zr1_right);

/* Current dynamic tyre forces per wheel (N, all tyres of that side). */
void wim_veh_wheel_forces(const struct wim_veh *v, double *ret_left_n, double *ret_right_n);

/* Largest deviation of the coupling constraints (m), for tests of the DAE stabilisation. */
double wim_veh_constraint_residual(const struct wim_veh *v);
/* Vertical force in coupling i now (N): the load with which body_b rests on body_a (the
 * king-pin load, −λ of the constraint); 0 for a model without couplings. */
double wim_veh_coupling_force_n(const struct wim_veh *v, int coupling);

/* Linearised model about the static equilibrium (dampers with their slope d0 at rest),
 * first-order form  x' = A x + B0 u + B1 u',  y = C x + D0 u + D1 u'
 * with u the road heights under the wheels [left_0, right_0, left_1, right_1, ...] (m) and y
 * the dynamic wheel forces in the same order (N, deviation from static). Used by the
 * spectral method (seed 000). Matrices are row-major and malloc'd; free with _free.
 * Planar models: x = [reduced coordinates, their rates, F_D of each axle with a tyre lag];
 * the couplings are eliminated exactly (null space of G: a coupled body's hub follows from
 * the coupling), so there are no Baumgarte poles; B1 = D1 = 0. 17-DOF: x = [q, q', F of each
 * lagged wheel], B1 and D1 carry the tyre dampers' road-velocity terms. */
struct wim_veh_ss {
	int nx, nu, ny;
	double *A, *B0, *B1, *C, *D0, *D1;
};
int wim_veh_state_space(const struct wim_veh *v, struct wim_veh_ss *ret);
/* The same with each axle's suspension damper at slope damper_ns_m[i] (N·s/m) instead of its d0,
 * and, if ret_rows is given, the rows (n_axles × nx, row-major) that give each suspension's
 * compression velocity from the state; planar models only (-ENOTSUP for the 17-DOF model). */
int wim_veh_state_space_damped(const struct wim_veh *v, const double *damper_ns_m, struct wim_veh_ss *ret,
			       double *ret_rows);
void wim_veh_ss_free(struct wim_veh_ss *ss);

/* Undamped modal analysis (constraints eliminated exactly): natural frequencies ascending and,
 * per mode, the degree of freedom with the largest share of modal kinetic energy. */
#define WIM_MODE_LABEL_LEN 48
struct wim_mode {
	double f_hz;
	double zeta; /* damping ratio where the analysis is damped, else 0 */
	char dominant[WIM_MODE_LABEL_LEN]; /* e.g. "chassis hub", "axle 2 hop", "body roll" */
	double share; /* energy share of the dominant DOF, 0..1 */
	char second[WIM_MODE_LABEL_LEN]; /* next largest contributor, or "" */
	double second_share;
};
int wim_veh_modes(const struct wim_veh *v, struct wim_mode *ret, int max, int *ret_n);

#endif
