/* vehicle_internal.h: the vehicle instance shared by the planar models (vehicle.c) and the
 * 17-DOF truck (vehicle17.c). Everything a step needs is sized here at compile time, so an
 * instance is one allocation and stepping never allocates. */
#ifndef WIM_SIM_VEHICLE_INTERNAL_H
#define WIM_SIM_VEHICLE_INTERNAL_H

#include "wim/sim/vehicle.h"

#define WIM_VEH_G_M_S2 9.80665
#define VEH_NQ_MAX 20 /* generalised coordinates (planar: 2·3 + 10, 17-DOF: 5 + 4·3) */
#define VEH_NK_MAX (VEH_NQ_MAX + WIM_VEH_MAX_COUPLINGS) /* KKT system */
#define VEH_NW_MAX (2 * WIM_VEH_MAX_AXLES) /* wheels */
#define VEH_NS_MAX (2 * VEH_NQ_MAX + VEH_NW_MAX) /* ODE state */

struct wim_veh {
	struct wim_veh_params p;
	double payload_kg[WIM_VEH_MAX_BODIES];
	double body_x_m[WIM_VEH_MAX_BODIES]; /* CG ahead of body 0's CG */
	double axle_x_m[WIM_VEH_MAX_AXLES]; /* axle ahead of body 0's CG */
	int nq; /* generalised coordinates */
	int nc; /* constraints (planar) */
	int nlag; /* tyre-lag states: planar one per axle, 17-DOF one per wheel */
	int ns; /* ODE state length: 2·nq + nlag */
	double M[VEH_NQ_MAX * VEH_NQ_MAX];
	double fg[VEH_NQ_MAX]; /* gravity */
	double G[WIM_VEH_MAX_COUPLINGS * VEH_NQ_MAX];
	/* planar: inverse of [M −Gᵀ; G 0] (dynamics) and of [K −Gᵀ; G 0] (statics), both
	 * constant; 17-DOF: M⁻¹K_int, M⁻¹C_int, M⁻¹fg and K_total⁻¹ */
	double kkt_inv[VEH_NK_MAX * VEH_NK_MAX];
	double static_inv[VEH_NK_MAX * VEH_NK_MAX];
	double mik[VEH_NQ_MAX * VEH_NQ_MAX], mic[VEH_NQ_MAX * VEH_NQ_MAX], mifg[VEH_NQ_MAX];
	double wheel_mass_kg[VEH_NW_MAX];
	double bg_k, bg_c; /* Baumgarte ω², 2ζω */
	/* state [q, q', lag forces] and the RK4 scratch */
	double s[VEH_NS_MAX], k1[VEH_NS_MAX], k2[VEH_NS_MAX], k3[VEH_NS_MAX], k4[VEH_NS_MAX], tmp[VEH_NS_MAX];
	/* road under each wheel now (m) and its rate within the last step (m/s) */
	double zr_m[VEH_NW_MAX], zr_rate_m_s[VEH_NW_MAX];
	double static_left_n[WIM_VEH_MAX_AXLES], static_right_n[WIM_VEH_MAX_AXLES];
};

/* 17-DOF truck (vehicle17.c), called by the dispatch in vehicle.c on an instance whose
 * params, payload and positions are filled in. */
int wim_veh17_init(struct wim_veh *v, struct wim_diag *diag);
void wim_veh17_reset(struct wim_veh *v, const double *zr_left, const double *zr_right);
void wim_veh17_step(struct wim_veh *v, double dt, const double *zr0_left, const double *zr0_right,
		    const double *zr1_left, const double *zr1_right);
void wim_veh17_wheel_forces(const struct wim_veh *v, double *ret_left_n, double *ret_right_n);
int wim_veh17_state_space(const struct wim_veh *v, struct wim_veh_ss *ret);
int wim_veh17_modes(const struct wim_veh *v, struct wim_mode *ret, int max, int *ret_n);

/* Shared helpers (vehicle.c). */
int wim_veh_ss_alloc(struct wim_veh_ss *ss, int nx, int nu, int ny);
/* Fill modes from an undamped eigenproblem K v = w M v on n coordinates whose full-coordinate
 * shapes are T·v (T nfull x n, NULL: identity), with labels per full coordinate. */
int wim_veh_modes_from(int nfull, int n, const double *T, const double *Mfull, const double *Mred,
		       const double *Kred, const char (*labels)[WIM_MODE_LABEL_LEN], struct wim_mode *ret,
		       int max, int *ret_n);

#endif
