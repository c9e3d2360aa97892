/* wim/calibrate.h: the numeric parts of setting up a site (tools/wim-calibrate.c): modal
 * identification of a lane segment from its free decays (multi-channel ESPRIT, clustering
 * of the estimates across decays), calibration from reference trucks (matching records to
 * the trucks' known axle loads, a factor over speed where the data support it, residuals)
 * and the small statistics they need. Pure: no I/O except reading a loads file. */
#ifndef WIM_CALIBRATE_H
#define WIM_CALIBRATE_H

#include <stdbool.h>

#include "wim/common.h"
#include "wim/config.h"
#include "wim/record.h"

/* ---- modal identification ---- */

#define WIM_ESPRIT_MAX_CH 8

/* One damped oscillatory pole of a decay, with the energy of its part of each channel
 * (sum over the samples of the fitted component squared, signal units² · samples). */
struct wim_pole {
	double f_hz; /* natural frequency |s| / 2π (as the configuration's modes: undamped) */
	double zeta;
	double energy[WIM_ESPRIT_MAX_CH];
};

/* ESPRIT on the free decay x (n_ch channels of n samples each, channel-major: x[c * n + i]),
 * sampled every dt_s. order: number of complex exponentials in the model (an oscillatory mode
 * takes two, a constant or a drift one); rows: rows of each channel's Hankel matrix (0: a
 * default from n and order). The channels share the poles (one block Hankel matrix), each has
 * its own amplitudes. Oscillatory poles (one of each conjugate pair) go to ret, ascending in
 * frequency; real poles (offsets) are fitted but not returned. -EINVAL if n or rows are too
 * small for the order. */
int wim_esprit(const double *x, int n_ch, int n, double dt_s, int order, int rows, struct wim_pole *ret,
	       int max, int *ret_n);

/* ESPRIT over many decays at once (hammer hits, each exciting some of the modes only): the Gram
 * matrices of every decay's Hankel matrix (rows rows) are summed into one, whose dominant
 * eigenvectors span the signal subspace of all of them; the poles come from its shift
 * invariance. Adding a decay of n samples costs rows² + rows·n operations. */
struct wim_esprit_acc;
int wim_esprit_acc_create(int rows, struct wim_esprit_acc **ret);
void wim_esprit_acc_free(struct wim_esprit_acc *a);
/* one channel's free decay; -EINVAL for n < 2·rows */
int wim_esprit_acc_add(struct wim_esprit_acc *a, const double *x, int n);
int wim_esprit_acc_decays(const struct wim_esprit_acc *a);
/* the oscillatory poles of the given order (complex exponentials, below rows − 1), ascending in
 * frequency, energies zeroed; ret_sv_ratio (may be NULL): singular value order+1 over order
 * (how clearly the order separates signal from noise). */
int wim_esprit_acc_poles(const struct wim_esprit_acc *a, double dt_s, int order, struct wim_pole *ret,
			 int max, int *ret_n, double *ret_sv_ratio);

/* ---- hammer hits: the site's identification of the joint's response (wim/response.h) ---- */

#define WIM_HAMMER_SCHEMA "wim-hammer/1"

/* One hit of the instrumented hammer, as its log records it (one JSON object a line, schema
 * wim-hammer/1, docs/calibration.md): when it struck (t_ns, its force's start), where (lane,
 * lamella 1-based in the direction of travel, y_m across the lane segment from its start), and
 * its force: a half-sine of peak force_kn over duration_ms, what the hammer's load cell read. */
struct wim_hammer_hit {
	int64_t t_ns;
	int lane;
	int lamella;
	double y_m;
	double force_kn;
	double duration_ms;
};

/* One line of JSON (malloc'd, no newline); NULL out of memory. */
char *wim_hammer_to_json(const struct wim_hammer_hit *h);
/* -EINVAL with a message (column of a JSON error) for a line that is not a plausible hit. */
int wim_hammer_from_json(const char *line, size_t len, struct wim_hammer_hit *ret, struct wim_diag *d);
/* The hit's force (kN) at n samples t0_ns + i / rate_hz, as the rig applies it. */
void wim_hammer_force(const struct wim_hammer_hit *h, int64_t t0_ns, double rate_hz, double *f, int n);

/* A pole of one decay, for clustering: strength is its share of that decay's energy (what the
 * clusters are ranked by), aux a second share averaged alike (e.g. in another signal). */
struct wim_mode_estimate {
	double f_hz, zeta, strength, aux;
	int decay;
};

struct wim_mode_cluster {
	double f_hz, zeta; /* medians over the decays */
	double f_sd_hz, zeta_sd; /* spread across the decays */
	double f_min_hz, f_max_hz;
	int n_decays; /* decays in which it was found */
	double strength; /* mean share of the decays' energy (0 where it was not found) */
	double aux; /* mean of the estimates' aux, alike */
};

/* Group estimates of the same mode found in different decays: the strongest remaining estimate
 * seeds a cluster, which takes from every decay the estimate closest to it within rel_tol of
 * its frequency (and none twice). Clusters found in fewer than min_decays decays are dropped.
 * ret is sorted by strength, strongest first. */
int wim_mode_cluster(const struct wim_mode_estimate *e, int n, int n_decays, double rel_tol, int min_decays,
		     struct wim_mode_cluster *ret, int max, int *ret_n);

/* ---- reference trucks ---- */

#define WIM_CAL_MAX_TRUCKS 16

/* A reference truck as weighed on a static scale (wim-sim reference --loads writes these). */
struct wim_ref_truck {
	char name[32];
	int n_axles;
	double spacing_m[WIM_RECORD_MAX_AXLES]; /* spacing_m[i]: axle i to i+1 */
	double axle_kn[WIM_RECORD_MAX_AXLES];
	double gross_kn;
};

/* Read a loads file: trucks: [{name, axles, spacings_m, axle_loads_kn, gross_kn}]; errors at
 * file:line:column (gross_kn must agree with the axle loads within 0.5 %). */
int wim_ref_trucks_load(const char *path, struct wim_ref_truck *ret, int max, int *ret_n,
			struct wim_diag *diag);

/* The reference truck a record is: same axle count, every spacing within tol_rel of the truck's
 * (the closest if several; among trucks of the same geometry, the one weighed nearest the
 * record's gross weight: one truck weighed at two loads); -1 if none. */
int wim_ref_truck_match(const struct wim_ref_truck *t, int n, const struct wim_vehicle_record *r,
			double tol_rel);

/* ---- calibration factor over speed ---- */

/* One reference pass: its speed and the ratio static / measured of its gross weight. */
struct wim_cal_obs {
	double speed_kmh;
	double ratio;
};

struct wim_cal_fit_opts {
	int min_bin_passes; /* a speed bin needs this many passes (else it is merged), >= 2 */
	double bin_rel; /* passes within this fraction ... */
	double bin_min_kmh; /* ... or this many km/h of a bin's slowest pass share the bin */
	double bin_gap_kmh; /* a gap wider than this between two passes in speed order ends a bin */
	double alpha; /* significance of the speed dependence (one-way ANOVA F-test) */
	double min_effect; /* and the bins' factors must differ from the mean by at least this */
};

void wim_cal_fit_opts_default(struct wim_cal_fit_opts *o);

struct wim_cal_fit {
	double factor; /* mean ratio over all passes */
	double factor_sd; /* standard deviation of the pass ratios */
	int n_obs;
	int n_bins;
	double bin_speed_kmh[WIM_CFG_MAX_CAL_POINTS]; /* mean speed of the bin's passes */
	double bin_factor[WIM_CFG_MAX_CAL_POINTS];
	double bin_sd[WIM_CFG_MAX_CAL_POINTS];
	int bin_n[WIM_CFG_MAX_CAL_POINTS];
	double f_stat, p_value; /* ANOVA over the bins (p = 1 with one bin) */
	bool piecewise; /* the factor depends on speed: one point per bin */
	double min_speed_kmh, max_speed_kmh;
};

/* Fit factor(speed): bins of similar speed, one factor per bin where an F-test finds the bins
 * differ beyond the scatter of the passes (p < alpha) and by at least min_effect, else one
 * factor. -EINVAL with fewer than 2 observations. */
int wim_cal_fit_factor(const struct wim_cal_obs *o, int n, const struct wim_cal_fit_opts *opts,
		       struct wim_cal_fit *ret);

/* The fit as a lane calibration (factor or points, speed range); other fields untouched. */
void wim_cal_fit_apply(const struct wim_cal_fit *f, struct wim_calibration_cfg *cal);

/* The factor a calibration applies at a speed (the correction stage's rule: piecewise linear
 * between the points, constant beyond them; the single factor without points). */
double wim_calibration_factor(const struct wim_calibration_cfg *c, double speed_kmh);
/* The speed factor at a measured (uncorrected) speed: piecewise linear between the speed
 * points, constant beyond them; speed_factor without points. */
double wim_speed_factor(const struct wim_calibration_cfg *c, double raw_kmh);
/* The fitted load centroid's factor at its speed (from processing.level_fit_min_kmh the centroid's
 * speed is fitted rather than taken from its passages, docs/correction.md): piecewise linear
 * between the level points, constant beyond them; level_factor without points. */
double wim_level_factor(const struct wim_calibration_cfg *c, double fit_kmh);

/* ---- heavy-vehicle term ---- */

/* One reference axle: the vehicle's speed, its load measured with factor 1 and its static load. */
struct wim_heavy_obs {
	double speed_kmh;
	double measured_kn;
	double static_kn;
};

struct wim_heavy_fit {
	/* static = (f + f1 · v) · measured + c1 · v + c2 · v² */
	double factor, factor_per_kmh, kn_per_kmh, kn_per_kmh2;
	int n_obs;
	double resid_sd_kn; /* standard deviation of static − model */
	double min_speed_kmh, max_speed_kmh;
	bool factor_over_speed; /* f1 was fitted: the data support it (else f1 = 0) */
	double p_factor_speed; /* the F-test's p for f1 (1 when it could not be tested) */
};

/* Least squares fit of the heavy-vehicle term over reference axles. The factor's slope over
 * speed f1 is tried only with two_loads (the same trucks weighed loaded and at a part load: the
 * same axle at two loads tells a factor on the load from an offset in kN, where axles of one
 * load would confound the load with the axle's type) and kept only where an F-test against the
 * model without it gives p < 0.01 and it moves the factor by at least 0.5 % over the speed range.
 * -EINVAL with fewer than 5 observations, -EDOM when the speeds span less than 20 km/h (no shape
 * over speed to fit). */
int wim_cal_fit_heavy(const struct wim_heavy_obs *o, int n, bool two_loads, struct wim_heavy_fit *ret);

/* The heavy-vehicle offset (kN per axle) at a speed, held beyond the calibrated speed range;
 * 0 without the term. */
double wim_heavy_offset_kn(const struct wim_calibration_cfg *c, double speed_kmh);
/* The largest |offset| of the term over min_speed_kmh..max_speed_kmh (where it is not held), and
 * the speed where it is (ret_at_kmh may be NULL); 0 without a term. */
double wim_heavy_offset_max_kn(const struct wim_calibration_cfg *c, double *ret_at_kmh);
/* The term's factor f + f1·v at the end of min_speed_kmh..max_speed_kmh where it is farthest
 * from 1 as a ratio (a non-positive factor is farthest), and that end's speed (ret_at_kmh may be
 * NULL): the factor is linear in v, so a range symmetric as a ratio (0.5..2) holds over the
 * calibrated speeds when it holds there. */
double wim_heavy_factor_extreme(const struct wim_calibration_cfg *c, double *ret_at_kmh);
/* A heavy axle's calibrated load from its uncalibrated one (the factor over speed without the
 * term). */
double wim_heavy_load_kn(const struct wim_calibration_cfg *c, double load_uncal_kn, double speed_kmh);

/* ---- statistics ---- */

/* Regularised incomplete beta function I_x(a, b). */
double wim_betainc(double a, double b, double x);
/* Upper tail P(F > f) of the F distribution with d1, d2 degrees of freedom. */
double wim_f_sf(double f, double d1, double d2);
/* Two-sided P(|T| > t) of Student's t with dof degrees of freedom. */
double wim_t_sf2(double t, double dof);
/* Median of v (sorts v in place); 0 for n = 0. */
double wim_median_inplace(double *v, int n);
/* Mean and sample standard deviation (sd 0 for n < 2). */
void wim_mean_sd(const double *v, int n, double *ret_mean, double *ret_sd);

#endif
