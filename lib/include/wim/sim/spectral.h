/* wim/sim/spectral.h: the spectral method of seed 000 (eqs. 3-8): frequency response of a
 * linear vehicle model, the road's spectral density matrix at the wheels (time frequency
 * f = n·v, axle i delayed by a_i/v, left/right coupled by the coherence) and the standard
 * deviation of the dynamic wheel forces, σ² = ∫ S_FF df up to f_limit. This is the dynamic
 * load that a single-location WIM cannot remove. */
#ifndef WIM_SIM_SPECTRAL_H
#define WIM_SIM_SPECTRAL_H

#include <complex.h>

#include "wim/sim/road.h"
#include "wim/sim/vehicle.h"

#define WIM_SPECTRAL_DEFAULT_NFREQ 2048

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
};

struct wim_spectral_result {
	int n_wheels, n_axles;
	double wheel_sigma_n[2 * WIM_VEH_MAX_AXLES]; /* standard deviation of each wheel's dynamic force */
	double axle_sigma_n[WIM_VEH_MAX_AXLES]; /* of the axle load (left + right) */
	double gross_sigma_n; /* of the sum of all wheels */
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
 * -EINVAL for inconsistent dimensions or parameters, -EDOM if jωI − A is singular. */
int wim_spectral_run(const struct wim_spectral_input *in, struct wim_spectral_result *ret,
		     const struct wim_spectral_psd *psd);

/* Frequency response matrix H(f) = C (jωI − A)⁻¹ (B0 + jωB1) + D0 + jωD1 of the model at f:
 * ny × nu complex, row-major, N/m. */
int wim_spectral_frf(const struct wim_veh_ss *ss, double f_hz, double complex *ret_H);

#endif
