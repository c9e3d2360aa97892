/* contact.c: the tyre contact patch: length from load and radius, 4th-order pressure over
 * 101 points, and the split of the load over deck, lamellae and road with the gaps bridged. */
#include "wim/sim/contact.h"

#include <math.h>
#include <string.h>

double wim_contact_length_m(double tyre_load_n, double radius_m, double tyre_k_n_m)
{
	if (!(tyre_load_n > 0) || !(tyre_k_n_m > 0) || !(radius_m > 0))
		return 0.0;
	double dz = tyre_load_n / tyre_k_n_m;
	if (dz > radius_m)
		dz = radius_m;
	return 2.0 * sqrt(radius_m * dz);
}

void wim_contact_weights(double ret_w[WIM_CONTACT_POINTS])
{
	double sum = 0;
	for (int i = 0; i < WIM_CONTACT_POINTS; i++) {
		double u = 2.0 * ((double)i / (WIM_CONTACT_POINTS - 1) - 0.5); /* 2ξ/L in [-1, 1] */
		double u2 = u * u;
		ret_w[i] = 1.0 - u2 * u2;
		sum += ret_w[i];
	}
	for (int i = 0; i < WIM_CONTACT_POINTS; i++)
		ret_w[i] /= sum;
}

void wim_joint_surface_at(const struct wim_joint_geometry *g, double gap_m, struct wim_joint_surface *ret)
{
	memset(ret, 0, sizeof(*ret));
	double half = 0.5 * wim_joint_total_width_m(g, gap_m);
	ret->n_lamellae = g->n_lamellae;
	ret->deck_end_x_m = -half;
	ret->road_start_x_m = half;
	ret->direction = g->direction;
	for (int j = 0; j < g->n_lamellae; j++) {
		double xc = wim_joint_lamella_x_m(g, gap_m, j);
		ret->lam_x0_m[j] = xc - 0.5 * g->lamella_width_m;
		ret->lam_x1_m[j] = xc + 0.5 * g->lamella_width_m;
	}
	wim_contact_weights(ret->w);
}

void wim_contact_patch(const struct wim_joint_surface *s, double x_c_m, double length_m,
		       double (*pavement_z)(void *ctx, double x_m), void *ctx, const double *lamella_z_m,
		       struct wim_patch *ret)
{
	memset(ret, 0, sizeof(*ret));
	double supported = 0, zsum = 0;
	for (int i = 0; i < WIM_CONTACT_POINTS; i++) {
		double x = x_c_m + length_m * ((double)i / (WIM_CONTACT_POINTS - 1) - 0.5);
		double w = s->w[i];
		if (x <= s->deck_end_x_m || x >= s->road_start_x_m) {
			supported += w;
			zsum += w * pavement_z(ctx, x);
			ret->share_pavement += w;
			continue;
		}
		ret->on_joint = 1;
		for (int j = 0; j < s->n_lamellae; j++) {
			if (x >= s->lam_x0_m[j] && x <= s->lam_x1_m[j]) {
				supported += w;
				zsum += w * lamella_z_m[j];
				ret->share_lamella[j] += w;
				break;
			}
		}
		/* a point over a gap carries nothing: the tyre bridges it */
	}
	if (supported <= 0) {
		/* a patch shorter than a gap (no real tyre): let the pavement carry it */
		ret->share_pavement = 1.0;
		ret->z_mean_m = pavement_z(ctx, x_c_m);
		return;
	}
	for (int j = 0; j < s->n_lamellae; j++)
		ret->share_lamella[j] /= supported;
	ret->share_pavement /= supported;
	ret->z_mean_m = zsum / supported;
}
