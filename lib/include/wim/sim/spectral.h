/* wim/sim/spectral.h: the spectral method of seed 000 (eqs. 3-8): frequency response of a
 * linear vehicle model, the road's spectral density matrix at the wheels (time frequency
 * f = n·v, axle i delayed by a_i/v, left/right coupled by the coherence) and the standard
 * deviation of the dynamic wheel forces, σ² = ∫ S_FF df up to f_limit. This is the dynamic
 * load that a single-location WIM cannot remove. */
#ifndef WIM_SIM_SPECTRAL_H
#define WIM_SIM_SPECTRAL_H

#include <complex.h>
#include <stdint.h>

#include "wim/meta.h"
#include "wim/sim/contact.h"
#include "wim/sim/road.h"
#include "wim/sim/vehicle.h"

#define WIM_SPECTRAL_DEFAULT_NFREQ 2048

/* An averaging window: what a weighing at one location sees of each wheel is not its
 * instantaneous force but its mean while the axle crosses the joint, weighted by the tyre
 * load's share on the lamellae (the rig's truth mean_kn). That mean filters everything faster
 * than the crossing, T = (joint width + patch length)/v: at 5 km/h about 0.6 s, which takes
 * most of the body bounce away. In the frequency domain each wheel's response is multiplied
 * by W(f) = Σ_k w_k e^{jω(a_i + x_k)/v} / Σ_k w_k (a_i: its axle's distance behind the first,
 * so that every axle is averaged when it is on the joint; the gross weight is the sum of the
 * axles' means, as the truth's). */
struct wim_spectral_window {
	double x0_m, dx_m; /* the axle's position relative to the joint's centre: x_k = x0 + k·dx */
	int n_points;
	/* the weight of each wheel [L0, R0, L1, R1, ...] at x_k: 2·n_axles rows of n_points,
	 * not negative, every row with a positive sum */
	const double *weight;
};

struct wim_spectral_input {
	/* linear model (wim_veh_state_space or a hand-made one): u = road heights under the wheels
	 * [L0, R0, L1, R1, ...] (m), y = dynamic wheel forces in the same order (N), so
	 * nu = ny = 2·n_axles */
	const struct wim_veh_ss *ss;
	int n_axles;
	const double *axle_pos_m; /* distance of each axle behind the first (m), n_axles values */
	double track_m; /* lateral distance of the wheel tracks, for the isotropic coherence */
	const struct wim_road_params *road; /* PSD, band, coherence and input mode */
	double speed_m_s;
	/* upper end of the integral (eq. 8); 0 or anything above the road band: n_max·v. The
	 * lower end is n_min·v, where the synthesised road starts. */
	double f_limit_hz;
	int n_freq; /* points of the logarithmic frequency grid; 0: WIM_SPECTRAL_DEFAULT_NFREQ */
	/* NULL: the σ of the instantaneous forces (the gross: their sum at one instant); else of
	 * the forces averaged over the window (the gross: the sum of the axles' means) */
	const struct wim_spectral_window *window;
	/* optional further outputs y = row · x (n_extra rows of nx), whose instantaneous σ is
	 * returned in extra_sigma (the suspensions' compression velocities, for the equivalent
	 * linearisation of their dampers) */
	const double *extra_rows;
	int n_extra; /* at most WIM_VEH_MAX_AXLES */
};

struct wim_spectral_result {
	int n_wheels, n_axles;
	double wheel_sigma_n[2 * WIM_VEH_MAX_AXLES]; /* standard deviation of each wheel's dynamic force */
	double axle_sigma_n[WIM_VEH_MAX_AXLES]; /* of the axle load (left + right) */
	double gross_sigma_n; /* of the sum of all wheels */
	double extra_sigma[WIM_VEH_MAX_AXLES]; /* of the extra outputs (their unit) */
	double f_lo_hz, f_hi_hz; /* integration range used */
};

/* Optional spectra on the grid (for plots): caller-provided arrays of n_freq rows, or NULL
 * members. One-sided PSDs in N²/Hz, row-major (one row per frequency). */
struct wim_spectral_psd {
	double *f_hz; /* n_freq */
	double *wheel_n2_hz; /* n_freq × n_wheels */
	double *axle_n2_hz; /* n_freq × n_axles */
	double *gross_n2_hz; /* n_freq */
};

/* Standard deviations of the dynamic forces (and optionally their PSDs). Allocates its work
 * arrays per call (O(nx²)) and LAPACK's per frequency; no state survives the call.
 * -EINVAL for inconsistent dimensions or parameters, -EDOM if jωI − A is singular, -ERANGE
 * if the model does not decay (an eigenvalue of A with Re λ >= 0: no stationary response). */
int wim_spectral_run(const struct wim_spectral_input *in, struct wim_spectral_result *ret,
		     const struct wim_spectral_psd *psd);

/* The widest track of a vehicle type: the lateral distance for the left/right coherence of
 * its road, as the rig uses it (1 m for a single-track vehicle, where the planar model
 * averages two tracks anyway). */
double wim_spectral_track_m(const struct wim_veh_params *p);

/* wim_spectral_run for a vehicle type at a payload (kg per body, NULL: the minimum): its
 * linearised model (wim_veh_state_space), axle positions and wim_spectral_track_m. The
 * road's own f_limit and n_freq are the arguments (0: defaults); psd as for _run. */
int wim_spectral_vehicle(const struct wim_veh_params *p, const double *payload_kg,
			 const struct wim_road_params *road, double speed_m_s, double f_limit_hz, int n_freq,
			 struct wim_spectral_result *ret, const struct wim_spectral_psd *psd);

/* wim_spectral_vehicle averaged over each axle's time on the joint g (at its nominal gap): the
 * window's weights are the load shares on the lamellae of wim_spectral_joint_height for each
 * tyre's static patch length, as wim_spectral_joint and the rig's truth weight the force.
 * g NULL: the same as wim_spectral_vehicle (instantaneous). */
int wim_spectral_vehicle_on_joint(const struct wim_veh_params *p, const double *payload_kg,
				  const struct wim_road_params *road, const struct wim_joint_geometry *g,
				  double speed_m_s, double f_limit_hz, int n_freq,
				  struct wim_spectral_result *ret, const struct wim_spectral_psd *psd);

/* Time-domain reference of the spectral method: the real vehicle (wim_veh_create: the
 * planar models with their degressive dampers and tyre lift-off, so not linearised) driven
 * with wim_veh_step over a synthesised road (wim_road_generate with the road's band, PSD,
 * coherence and input mode, left and right track, every axle on the same profile a_i/v
 * later). The road is synthesised as one period of exactly speed·duration_s metres on a grid
 * of at most road->dx_m and at least 32 points per shortest wave, and is looked up
 * periodically, so the measured duration_s covers each synthesised wave a whole number of
 * times. Before it, the vehicle settles (from static equilibrium on the road under it) for
 * 8 time constants of its slowest linearised mode, 5 to 60 s. Steps of at most 1 ms, and
 * at least 20 per period of the highest road frequency. Returns the standard deviations of
 * the wheel, axle and gross forces about their means, f_lo/f_hi the road band in Hz.
 * Allocates the vehicle and the road at the start, nothing while stepping. -EINVAL for bad
 * parameters or a vehicle that wim_veh_create refuses, -E2BIG for a road too long, -ERANGE
 * for a linearisation that does not decay or when a wheel force leaves 10 times its static
 * load (a model that runs away, see spectral.c). */
int wim_spectral_time_domain(const struct wim_veh_params *p, const double *payload_kg,
			     const struct wim_road_params *road, double speed_m_s, double duration_s,
			     uint64_t seed, struct wim_spectral_result *ret);

/* Frequency response matrix H(f) = C (jωI − A)⁻¹ (B0 + jωB1) + D0 + jωD1 of the model at f:
 * ny × nu complex, row-major, N/m. */
int wim_spectral_frf(const struct wim_veh_ss *ss, double f_hz, double complex *ret_H);

/* ---- the joint's own height profile (deterministic part of the dynamic load) ---- */

/* Effective height a tyre of (static) patch length length_m sees with its centre at x_m over
 * a static joint (no deflection) on flat pavement, as the rig's contact model does: the
 * lamella tops lie drop_m below the pavement, points over a gap carry nothing, the height is
 * the pressure-weighted mean of the supported points. x_m is along the direction of travel
 * (0 at the joint's centre); s from wim_joint_surface_at. ret_share: the fraction of the tyre
 * load on the lamellae, the weight of the rig's ground truth (mean_kn); may be NULL. */
void wim_spectral_joint_height(const struct wim_joint_surface *s, double drop_m, double length_m, double x_m,
			       double *ret_z_m, double *ret_share);

struct wim_spectral_joint_result {
	int n_axles;
	/* d_k: mean of the dynamic axle force while axle k is on the joint, weighted as the rig's
	 * truth mean_kn (each side by its load share on the lamellae), over the static axle load;
	 * signed */
	double axle_rel[WIM_VEH_MAX_AXLES];
	double axle_mean_n[WIM_VEH_MAX_AXLES]; /* that mean (N), left + right */
	double axle_static_n[WIM_VEH_MAX_AXLES];
	double gross_rel; /* Σ of the axles' means over the gross static load */
	double dt_s; /* time step of the FFT grid */
	long n_fft; /* its length (zero-padded for the response to decay) */
};

/* The deterministic dynamic load that the joint's own height profile causes, by the linear
 * model of the spectral method: the vehicle's linearisation (wim_veh_state_space), the profile
 * of wim_spectral_joint_height for each tyre's static patch length under every axle, left and
 * right alike, axle i a_i/v later, transformed with FFTW, multiplied by H(f) (evaluated in
 * modal form, equal to wim_spectral_frf) and transformed back on a window that ends 8 time
 * constants of the slowest mode after the last axle has left the joint. The joint at its
 * nominal gap. Allocates per call. -EINVAL for bad arguments, -ERANGE for a linearisation that
 * does not decay, -E2BIG for a window of more than 2^22 points. */
int wim_spectral_joint(const struct wim_veh_params *p, const double *payload_kg,
		       const struct wim_joint_geometry *g, double speed_m_s,
		       struct wim_spectral_joint_result *ret);

#endif
