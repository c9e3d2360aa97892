/* wim/sim/road.h: road profiles for the virtual test rig: ISO 8608 displacement PSDs
 * (classes A–H), left/right wheel tracks with partial coherence (isotropic model or a given
 * correlation) and the three input modes of seed 002; rear axles see the same profile later,
 * because profiles are functions of the position along the lane. */
#ifndef WIM_SIM_ROAD_H
#define WIM_SIM_ROAD_H

#include <stdint.h>

#include "wim/common.h"
#include "wim/yamldoc.h"

enum wim_road_coherence {
	WIM_COHERENCE_ISOTROPIC = 0, /* rho(n) = 2πnB·K1(2πnB), B the vehicle's track */
	WIM_COHERENCE_CONSTANT = 1, /* rho(n) = correlation for all n */
};

enum wim_road_input_mode {
	WIM_ROAD_EACH_OWN = 0, /* left and right tracks each their own profile (inconsistent) */
	WIM_ROAD_LEFT_BOTH = 1, /* the left profile under both tracks */
	WIM_ROAD_RIGHT_BOTH = 2, /* the right profile under both tracks */
};

struct wim_road_params {
	double gd_n0_m3; /* Gd(n0) at n0 = 0.1 cycles/m, m^3 */
	double waviness; /* w, 2 in ISO 8608 */
	double n_min_cyc_m; /* band of the synthesis, default 0.011 .. 2.83 cycles/m */
	double n_max_cyc_m;
	enum wim_road_coherence coherence;
	double correlation; /* for WIM_COHERENCE_CONSTANT, 0..1 */
	enum wim_road_input_mode input_mode;
	double dx_m; /* grid of the synthesised profile, default 0.05 m */
};

/* ISO 8608 class letter (A..H) to the class's geometric mean Gd(n0) in m^3 (A: 16e-6). */
int wim_iso8608_class_gd(char cls, double *ret_gd_n0_m3);
void wim_road_params_default(struct wim_road_params *p); /* class A, isotropic, each own */
int wim_road_params_parse(struct wim_yctx *c, const struct wim_ynode *node, struct wim_road_params *ret);

/* One-sided displacement PSD Gd(n) (m^3; 0 outside the band n_min..n_max, as synthesised) and
 * the left/right coherence at n (cycles/m). */
double wim_road_psd(const struct wim_road_params *p, double n_cyc_m);
double wim_road_coherence(const struct wim_road_params *p, double n_cyc_m, double track_m);
/* Modified Bessel function of the second kind K1(x), x > 0 (A&S 9.8.7/9.8.8; not in libm). */
double wim_bessel_k1(double x);

/* A synthesised pair of profiles on a grid starting at x0_m. */
struct wim_road_profile {
	int n;
	double x0_m, dx_m;
	double *z[2]; /* [0] left, [1] right (m) */
};

/* Synthesise length_m of profile (FFT synthesis with random phases, coherent part shared
 * between the tracks), then apply the input mode. Deterministic in seed. The mean is
 * removed and the profile is shifted so that z(x_zero_m) = 0 on both tracks (the joint is
 * installed flush with the pavement around it); x_zero_m must lie on the grid (-EINVAL).
 * Allocates the two tracks (free with _free). */
int wim_road_generate(const struct wim_road_params *p, double track_m, double x0_m, double length_m,
		      double x_zero_m, uint64_t seed, struct wim_road_profile *ret);
void wim_road_profile_free(struct wim_road_profile *r);
/* Height at x (linear interpolation; 0 outside the grid). side 0 left, 1 right. */
double wim_road_height(const struct wim_road_profile *r, int side, double x_m);
/* Smooth the profile in place with the tyre's envelopment: the pressure-weighted mean over a
 * contact patch of length patch_m (wim_contact_pressure shape). */
void wim_road_envelope(struct wim_road_profile *r, double patch_m);

#endif
