/* wim/response.h: a lane segment's joint response model and its inverse. The model gives each
 * bearing force as a linear, time-invariant response to each lamella's tyre loads times
 * s^0..s^4 of their places across the segment (s = y / segment length − 1/2; the joint's load
 * shapes are quartic in s, so with all its modes the model is exact): per (bearing, input) a
 * static gain and, per mode (shared poles), two numerator coefficients of a second-order
 * section. It is identified at a site from hammer hits at known places on the lamellae: the
 * poles from one signal subspace over all the hits' free decays (wim_esprit_acc, calibrate.h),
 * the coefficients by least squares (wim_response_fit). Its inverse (wim_deconv) estimates the
 * lamella loads from the bearing forces over a window, by a regularised stationary
 * deconvolution per frequency bin (FFTW), for given places of the tyres: what the load
 * centroid's passages need at motorway speeds, where moving averages span the crossing.
 * Pure but for reading a response file (wim_response_read_file, as the configuration reads its
 * site file); wim_deconv_run allocates nothing. */
#ifndef WIM_RESPONSE_H
#define WIM_RESPONSE_H

#include <stdbool.h>
#include <stddef.h>

#include "wim/common.h"
#include "wim/meta.h"

#define WIM_RESP_POWERS 5 /* s^0..s^4 */
#define WIM_RESP_MAX_MODES 32
#define WIM_RESP_MAX_OUT (2 * WIM_MAX_BARS)
#define WIM_RESP_MAX_IN (WIM_RESP_POWERS * WIM_MAX_LAMELLAE)
/* the section filters' input scaling (keeps the coefficients near the static gains' size) */
#define WIM_RESP_SECTION_GAIN 1e-3

struct wim_resp_mode {
	double f_hz; /* undamped natural frequency */
	double zeta;
};

struct wim_response {
	int n_out; /* bearings */
	int n_lamellae; /* inputs: n_lamellae · WIM_RESP_POWERS, lamella j's in j·5 .. j·5+4 */
	int n_modes;
	double rate_hz;
	struct wim_resp_mode modes[WIM_RESP_MAX_MODES];
	/* coef[((o · n_in) + in) · (1 + 2·n_modes) + c]: c = 0 the static gain, 1 + 2k and 2 + 2k
	 * mode k's numerator on its section's state now and one sample ago */
	double *coef;
};

static inline int wim_response_n_in(const struct wim_response *r)
{
	return r->n_lamellae * WIM_RESP_POWERS;
}

static inline int wim_response_per_input(const struct wim_response *r)
{
	return 1 + 2 * r->n_modes;
}

/* Set up r with its coefficients zeroed (allocates coef). -EINVAL for sizes out of range or
 * modes that are not stable and below Nyquist. */
int wim_response_init(struct wim_response *r, int n_out, int n_lamellae, double rate_hz,
		      const struct wim_resp_mode *modes, int n_modes);
void wim_response_free(struct wim_response *r);

/* Mode k's section denominator 1 + a1 z⁻¹ + a2 z⁻² at the model's rate. */
void wim_response_section(const struct wim_response *r, int k, double *ret_a1, double *ret_a2);

/* The impulse responses over n samples from each input to each output (a unit input at sample
 * 0): ret[(o · n_in + in) · n + i]. */
void wim_response_impulses(const struct wim_response *r, int n, double *ret);

/* Identification from hammer hits. Each hit is one force history f (n samples, starting with
 * the joint at rest) at one place on one lamella, with the bearings' responses y over the same
 * samples (channel-major: y[o · n + i]). Its inputs are f · s^e on that lamella, so its
 * regressors are s^e times those of f alone: a hit costs (1 + 2·n_modes)² · n operations,
 * not n_in² times that. */
struct wim_response_fit;
int wim_response_fit_create(const struct wim_response *r, struct wim_response_fit **ret);
void wim_response_fit_free(struct wim_response_fit *f);
/* -EINVAL for a lamella out of range or n < 3 */
int wim_response_fit_add_hit(struct wim_response_fit *f, int lamella, double s, const double *force_n, int n,
			     const double *y);
/* Solve the normal equations into r's coefficients (ridge ε·trace for inputs the hits left
 * undetermined, reported in ret_rank: the parameters per output that are determined).
 * -EDOM without enough hits (fewer than 5 places on some lamella). */
int wim_response_fit_solve(struct wim_response_fit *f, struct wim_response *r, int *ret_rank);

/* The model's response of every output to given inputs u (n_in series of n samples, channel-
 * major), starting at rest, into y (n_out × n). */
void wim_response_apply(const struct wim_response *r, const double *u, int n, double *y);

/* ---- the response file: one JSON object a line per lane (schema wim-response/1) ---- */

#define WIM_RESPONSE_SCHEMA "wim-response/1"

/* What the identification reports beside the model. */
struct wim_response_info {
	int lane;
	double segment_length_m; /* the places' scale: s = y / segment_length_m − 1/2 */
	int n_hits;
	double residual_rel; /* rms of the hits' misfit over their signal */
};

/* One line (malloc'd, no newline); NULL out of memory. */
char *wim_response_to_json(const struct wim_response *r, const struct wim_response_info *info);
/* Parse one line into r (allocated; free with wim_response_free) and info: -EINVAL with a
 * message for a line that is not a consistent wim-response/1 model. */
int wim_response_from_json(const char *line, size_t len, struct wim_response *r,
			   struct wim_response_info *info, struct wim_diag *d);

/* The line of lane in a response file, parsed into r (free with wim_response_free); -ENOENT
 * (no message) if the file has none for it, another error with file:line:column. */
int wim_response_read_file(const char *path, int lane, struct wim_response *r, struct wim_response_info *info,
			   struct wim_diag *d);

/* ---- the inverse ---- */

struct wim_deconv;
/* For windows of n samples (a power of two, 256..65536) and regularisation lambda on the
 * loads' second differences, the loads solved up to f_max_hz (0: to Nyquist; the tyres' loads
 * carry nothing near 1 kHz, and each bin solved costs the same). Precomputes the model's
 * frequency responses. */
int wim_deconv_create(const struct wim_response *r, int n, double lambda, double f_max_hz,
		      struct wim_deconv **ret);
void wim_deconv_free(struct wim_deconv *d);
/* The lamella loads p (n_lamellae × n) from the outputs y (n_out × n, channel-major) over one
 * window, for tyres whose places on lamella j have the load-weighted moments mom[j][e] (mean of
 * s^e over the tyres, weighted by their loads; Σ = 1 for e = 0). ret_misfit (may be NULL): the
 * outputs' misfit Σ_o Σ_i (y − model(p))² over the window: which places explain the outputs. */
int wim_deconv_run(struct wim_deconv *d, const double (*mom)[WIM_RESP_POWERS], const double *y, double *p,
		   double *ret_misfit);
/* The same in two steps, for several places on one window: the outputs once (copied, and
 * transformed), then a solve per set of places (p may be NULL: only the misfit). */
void wim_deconv_set_outputs(struct wim_deconv *d, const double *y);
int wim_deconv_solve(struct wim_deconv *d, const double (*mom)[WIM_RESP_POWERS], double *p,
		     double *ret_misfit);
/* The last solve's misfit over samples [i0, i1) of the window only (the model's outputs for its
 * loads back in time); NAN before a solve or for a bad range. */
double wim_deconv_misfit(struct wim_deconv *d, int i0, int i1);
/* The same for the band solved only (below f_max_hz; above it no loads explain the outputs),
 * from every dec-th sample of [i0, i1) times dec, dec the largest power of two that keeps the
 * band below the Nyquist frequency (4 at 400 Hz of 5 kHz): the track search's criterion. */
double wim_deconv_misfit_band(struct wim_deconv *d, int i0, int i1);

/* The moments of two tyres with equal halves at s_left and s_right (each counted where it is on
 * the segment, |s| ≤ 1/2; neither: the segment's middle stands in), alike on every lamella;
 * returns how many are on it. */
int wim_deconv_two_tyres_moments(int n_lamellae, double s_left, double s_right,
				 double (*mom)[WIM_RESP_POWERS]);
/* On the outputs set: the loads p (n_lamellae × n; may be NULL) of two tyres at s_c ± the
 * half-track in [half_min_s, half_max_s] (s units) whose loads leave the least misfit in the band
 * over [lo, hi) (wim_deconv_misfit_band): a grid over the range, then parabolic steps until one
 * is shorter than about tol_s; returns that half-track, and its misfit in ret_misfit (may be
 * NULL). */
double wim_deconv_track(struct wim_deconv *d, double s_c, double half_min_s, double half_max_s, double tol_s,
			int lo, int hi, double *p, double *ret_misfit);
/* The share of the band solved in the outputs' spectrum (kmax bins of the half spectrum): white
 * noise of variance σ² leaves about σ² · this share per sample and output in the band's misfit. */
double wim_deconv_band_share(const struct wim_deconv *d);

#endif
