/* wim/sim/contact.h: the tyre contact patch (seed 001, Fig. 4): its length from the wheel
 * load and the unloaded tyre radius, a 4th-order pressure distribution sampled at 101 points,
 * and the split of a tyre's load between the bridge deck, the lamellae and the road, with the
 * gaps bridged (pressure over a gap is carried by the supported rest of the patch). */
#ifndef WIM_SIM_CONTACT_H
#define WIM_SIM_CONTACT_H

#include "wim/meta.h"

#define WIM_CONTACT_POINTS 101

/* Length of the patch: L = 2·sqrt(r0·dz), dz = load / k (one tyre). */
double wim_contact_length_m(double tyre_load_n, double radius_m, double tyre_k_n_m);

/* Normalised pressure weights of the 101 points ξ_i = L·(i/100 − 1/2) (sum 1):
 * p ∝ 1 − (2ξ/L)^4. */
void wim_contact_weights(double ret_w[WIM_CONTACT_POINTS]);

/* Where the surfaces are along x at the current gap width. */
struct wim_joint_surface {
	int n_lamellae;
	double deck_end_x_m; /* bridge deck surface for x < this */
	double road_start_x_m; /* road (abutment) surface for x > this */
	double lam_x0_m[WIM_MAX_LAMELLAE]; /* lamella top from x0 to x1 */
	double lam_x1_m[WIM_MAX_LAMELLAE];
	int direction; /* +1: deck is upstream */
	double w[WIM_CONTACT_POINTS]; /* wim_contact_weights() */
};

void wim_joint_surface_at(const struct wim_joint_geometry *g, double gap_m, struct wim_joint_surface *ret);

struct wim_patch {
	double share_lamella[WIM_MAX_LAMELLAE]; /* fraction of the tyre load on each lamella */
	double share_pavement; /* deck + road */
	double z_mean_m; /* pressure-weighted mean height of the supported points */
	int on_joint; /* any point on a lamella or over a gap */
};

/* Evaluate a patch of length L centred at x_c. pavement_z(ctx, x) gives the pavement height
 * at x (road/deck, m); lamella_z[j] the height of lamella j's top under the tyre (m, negative
 * below the pavement, including its deflection). */
void wim_contact_patch(const struct wim_joint_surface *s, double x_c_m, double length_m,
		       double (*pavement_z)(void *ctx, double x_m), void *ctx, const double *lamella_z_m,
		       struct wim_patch *ret);

#endif
