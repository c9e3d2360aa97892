/* wim/accuracy.h: the accuracy evaluation of the correction stage against the virtual test
 * rig's ground truth: COST 323 acceptance (tolerances, required and achieved confidence with
 * Student's t, the accepted class), the matching of vehicle records to true passages, and the
 * error statistics per speed band that wim-accuracy prints and docs/accuracy.md tabulates. */
#ifndef WIM_ACCURACY_H
#define WIM_ACCURACY_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "wim/common.h"
#include "wim/record.h"
#include "wim/sim/truth.h"

/* ---- distributions ---- */

/* Standard normal CDF Φ(x). */
double wim_normal_cdf(double x);
/* Regularised incomplete beta I_x(a, b) (continued fraction); -EDOM for a, b <= 0 or x outside
 * [0, 1], -ERANGE if the continued fraction does not converge. */
int wim_beta_inc_reg(double a, double b, double x, double *ret);
/* Student's t with nu > 0 degrees of freedom: CDF P(T <= t); nu = INFINITY is the normal. */
double wim_student_t_cdf(double t, double nu);
/* Quantile: the t with P(T <= t) = p, 0 < p < 1 (bracketed root solve of the CDF). */
int wim_student_t_quantile(double p, double nu, double *ret_t);

/* ---- COST 323 ---- */

enum wim_cost_criterion {
	WIM_COST_GROSS = 0,
	WIM_COST_GROUP = 1, /* group of axles (tandem, tridem) */
	WIM_COST_SINGLE = 2, /* single axle */
	WIM_COST_AXLE_OF_GROUP = 3,
	WIM_COST_SPEED = 4, /* tolerances unverified (wim-standards.md) */
	WIM_COST_SPACING = 5, /* inter-axle distance, tolerances unverified */
	WIM_COST_N_CRITERIA = 6,
};

/* Test plans: r1 full repeatability, r2 extended repeatability, R1 limited and R2 full
 * reproducibility. Environments I (hours), II (days in one season), III (a year). */
enum wim_cost_plan { WIM_PLAN_r1 = 0, WIM_PLAN_r2 = 1, WIM_PLAN_R1 = 2, WIM_PLAN_R2 = 3 };
enum wim_cost_env { WIM_ENV_I = 1, WIM_ENV_II = 2, WIM_ENV_III = 3 };

/* Classes A(5) B+(7) B(10) C(15) D+(20) D(25) E, indices 0..6. */
#define WIM_COST_N_CLASSES 7
#define WIM_COST_CLASS_E (WIM_COST_N_CLASSES - 1)

const char *wim_cost_class_name(int cls); /* "A(5)" .. "E", "n/a" out of range */
const char *wim_cost_criterion_name(enum wim_cost_criterion c); /* "gross weight", ... */
int wim_cost_plan_parse(const char *s, enum wim_cost_plan *ret); /* "r1", "r2", "R1", "R2" */
int wim_cost_env_parse(const char *s, enum wim_cost_env *ret); /* "I", "II", "III" (or 1-3) */

/* Tolerance δ (%) of a class (0..5) for a criterion, NAN for E or out of range. */
double wim_cost_tolerance_pct(enum wim_cost_criterion c, int cls);
/* Continuous class value d -> δ (the official spreadsheet's formulas; speed and spacing:
 * piecewise linear through their table) and back. */
double wim_cost_delta_of_d(enum wim_cost_criterion c, double d);
double wim_cost_d_of_delta(enum wim_cost_criterion c, double delta_pct);

/* Required confidence π₀ (0..1) for n values (n = INFINITY: the asymptotic one), n >= 2. */
int wim_cost_pi0(double n, enum wim_cost_plan plan, enum wim_cost_env env, double *ret_pi0);
/* Achieved confidence π (0..1) that |error| <= delta_pct, for n errors of mean m and standard
 * deviation s (%), s > 0, n >= 2. */
double wim_cost_pi(double delta_pct, double m, double s, double n);
/* The smallest δ with π(δ) = π₀ (bracketed root solve; π rises monotonically with δ). */
int wim_cost_delta_min(double m, double s, double n, double pi0, double *ret_delta_pct);

struct wim_cost_result {
	int n;
	double mean_pct, sd_pct;
	double pi0; /* required confidence */
	double delta_min_pct; /* smallest tolerance met with confidence π₀ */
	double d; /* continuous class value of delta_min (/0.8 for initial verification) */
	int cls; /* accepted class: the best whose tolerance >= delta_min; -1 if not evaluated */
	double pi_at_class; /* π at that class's tolerance (NAN for E) */
};

/* COST 323 acceptance of one criterion from n relative errors with mean and standard
 * deviation (%). -EDOM for n < 2 or sd <= 0 (ret->cls = -1, n/mean/sd filled). */
int wim_cost_evaluate(enum wim_cost_criterion c, int n, double mean_pct, double sd_pct,
		      enum wim_cost_plan plan, enum wim_cost_env env, bool initial_verification,
		      struct wim_cost_result *ret);

/* ---- matching records to ground truth ---- */

#define WIM_ACC_MAX_BANDS 12

struct wim_acc_options {
	int n_bands;
	double band_lo_kmh[WIM_ACC_MAX_BANDS]; /* band i = [lo_i, lo_i+1), the last open; slower: band 0 */
	double match_window_s; /* first-axle times of a record and its passage: closer than this */
	double axle_window_s; /* an axle's times: closer than this (and than 0.45 x the axle gap) */
	double min_load_kn; /* axle-load statistics: axles with at least this static load */
	double within_load_rel; /* "within" fractions: load (vs instantaneous), speed, spacing, offset */
	double within_speed_rel;
	double within_spacing_rel;
	double within_offset_m;
	double cost_min_gross_kn; /* COST 323 domain: gross weight above 3.5 t ... */
	double cost_min_axle_kn; /* ... axle loads above 1 t */
	double group_spacing_m; /* axles closer than this form a group (as the records' groups) */
	enum wim_cost_plan plan;
	enum wim_cost_env env;
	bool initial_verification;
	bool valid_only; /* error statistics from valid records only (counts always from all) */
};

void wim_acc_options_default(struct wim_acc_options *ret);
/* "5,30,60,90,130": increasing lower band edges (km/h). */
int wim_acc_parse_bands(const char *s, struct wim_acc_options *o);

/* What became of each passage and each record. */
enum wim_acc_truth_status {
	WIM_ACC_T_OK = 0, /* one record, same axles, nothing else in it */
	WIM_ACC_T_MISSED = 1, /* no record axle at any of its axles */
	WIM_ACC_T_SPLIT = 2, /* its axles ended up in several records */
	WIM_ACC_T_MERGED = 3, /* its record also holds another passage's axles */
	WIM_ACC_T_AXLES = 4, /* one record, but a different number of axles */
	WIM_ACC_T_UNMATCHED = 5, /* axles seen, but no record starts at its first axle */
};
enum wim_acc_record_status {
	WIM_ACC_R_MATCHED = 0, /* the record of a passage */
	WIM_ACC_R_GHOST = 1, /* no axle of it is at a true axle */
	WIM_ACC_R_FRAGMENT = 2, /* part of a split passage, not its matched record */
};

struct wim_acc_match {
	int n_truth, n_records;
	int *truth_record; /* [n_truth]: matched record, -1 */
	int *record_truth; /* [n_records]: matched passage, -1 */
	int *truth_status; /* enum wim_acc_truth_status */
	int *record_status; /* enum wim_acc_record_status */
	int *truth_axles_detected; /* [n_truth]: axles with a record axle (one-to-one) */
	int truth_axles, axles_detected, record_axles, ghost_axles;
	int split, merged_records, merged_truths, axle_mismatch, missed, unmatched, ghosts, ok;
};

/* Match by lane (lane masks overlap) and first-axle time (closest within match_window_s,
 * one-to-one), axles by time (one-to-one, closest first); split/merge from which records hold
 * which passages' axles. Allocates the arrays; wim_acc_match_free() releases them. */
int wim_acc_match_run(const struct wim_truth_vehicle *truth, int n_truth,
		      const struct wim_vehicle_record *rec, int n_records, const struct wim_acc_options *o,
		      struct wim_acc_match *ret);
void wim_acc_match_free(struct wim_acc_match *m);

/* ---- dynamic-load floor (spectral method, σ/static per vehicle type and speed) ---- */

#define WIM_ACC_FLOOR_MAX_PAYLOADS 8

struct wim_acc_floor_point {
	char vehicle[WIM_VEH_NAME_LEN];
	double speed_kmh;
	int n_axles;
	double axle_rel[WIM_VEH_MAX_AXLES]; /* σ of the dynamic axle load / static */
	double gross_rel;
	/* the deterministic load of the joint's own height profile (wim_spectral_joint), signed,
	 * / static; has_joint = 0 for a floor made before it (NAN then) */
	int has_joint;
	double axle_joint_rel[WIM_VEH_MAX_AXLES];
	double gross_joint_rel;
	/* the same in kN (has_joint_kn): the absolute dip hardly depends on the payload (the
	 * unsprung mass and tyre set it), so it is divided by each passage's own static load */
	int has_joint_kn;
	double axle_joint_kn[WIM_VEH_MAX_AXLES];
	double gross_joint_kn;
	/* the road's σ in kN at n_payloads points of the type's payload range (0 or >= 2; a floor
	 * made before them has 0), in the order of the payload, with the static loads there: σ in kN
	 * is far from proportional to the static load (an empty axle bounces more per kN), so each
	 * passage's σ is read at its own static load (wim_acc_floor_road_at) */
	int n_payloads;
	double payload_frac[WIM_ACC_FLOOR_MAX_PAYLOADS];
	double axle_static_kn[WIM_ACC_FLOOR_MAX_PAYLOADS][WIM_VEH_MAX_AXLES];
	double axle_sigma_kn[WIM_ACC_FLOOR_MAX_PAYLOADS][WIM_VEH_MAX_AXLES];
	double gross_static_kn[WIM_ACC_FLOOR_MAX_PAYLOADS], gross_sigma_kn[WIM_ACC_FLOOR_MAX_PAYLOADS];
};

struct wim_acc_floor {
	char road_class[8];
	int n_points;
	struct wim_acc_floor_point *points; /* sorted by vehicle, then speed */
};

/* JSON {"schema":"wim-floor/1","road_class":"A","points":[{"vehicle":"semi5","speed_kmh":30,
 * "axle_rel":[..],"gross_rel":.., "axle_joint_rel":[..],"gross_joint_rel":..,
 * "axle_joint_kn":[..],"gross_joint_kn":.., "payloads":[{"fraction":0,"axle_static_kn":[..],
 * "axle_sigma_kn":[..],"gross_static_kn":..,"gross_sigma_kn":..}, ..]}, ..]} (docs/accuracy.md;
 * the joint members and payloads optional, each joint pair together; payloads 2..8 in the order
 * of the fraction). Allocates points. */
int wim_acc_floor_from_json(const char *text, size_t len, struct wim_acc_floor *ret, struct wim_diag *diag);
void wim_acc_floor_free(struct wim_acc_floor *f);
/* σ/static of one axle (axle >= 0) or of the gross weight (axle = -1) of a vehicle type at a
 * speed, linear in speed between the points (clamped at the ends); NAN if unknown. */
double wim_acc_floor_rel(const struct wim_acc_floor *f, const char *vehicle, int axle, double speed_kmh);
/* The road's σ / static of a passage with the given static load (kN, of the axle or the gross):
 * where the floor has payload points, σ in kN linear in the static load between them (clamped
 * to the ends) and over static_kn; else wim_acc_floor_rel (the floor's one payload). */
double wim_acc_floor_road_at(const struct wim_acc_floor *f, const char *vehicle, int axle, double speed_kmh,
			     double static_kn);
/* The same for the joint-profile term (signed); NAN if unknown or not in the floor. */
double wim_acc_floor_joint_rel(const struct wim_acc_floor *f, const char *vehicle, int axle,
			       double speed_kmh);
/* The joint-profile term of a passage with the given static load (kN, of the axle or the
 * gross): joint_kn / static_kn where the floor has it in kN, else the relative term. */
double wim_acc_floor_joint_at(const struct wim_acc_floor *f, const char *vehicle, int axle, double speed_kmh,
			      double static_kn);

/* ---- error statistics ---- */

enum wim_acc_quantity {
	WIM_ACC_AXLE_INST = 0, /* axle load vs the instantaneous tyre force (axles >= min_load_kn), % */
	WIM_ACC_AXLE_STATIC = 1, /* axle load vs static (axles >= min_load_kn), % */
	WIM_ACC_GROSS_INST = 2, /* gross weight vs the sum of instantaneous forces (COST domain), % */
	WIM_ACC_GROSS_STATIC = 3, /* COST 323 criteria vs static, in their domain, % */
	WIM_ACC_GROUP_STATIC = 4,
	WIM_ACC_SINGLE_STATIC = 5,
	WIM_ACC_AXLE_OF_GROUP_STATIC = 6,
	WIM_ACC_SPEED = 7, /* %, every matched vehicle */
	WIM_ACC_SPACING = 8, /* %, every axle spacing of vehicles with the right axle count */
	WIM_ACC_OFFSET = 9, /* m, per axle: vs the centroid of the instantaneous wheel forces */
	/* a perfect joint: the instantaneous tyre force itself against the static load, for the
	 * same axles, vehicles and groups as the static-load quantities above */
	WIM_ACC_IDEAL_AXLE_STATIC = 10,
	WIM_ACC_IDEAL_GROSS_STATIC = 11,
	WIM_ACC_IDEAL_GROUP_STATIC = 12,
	WIM_ACC_IDEAL_SINGLE_STATIC = 13,
	WIM_ACC_IDEAL_AXLE_OF_GROUP_STATIC = 14,
	/* the measuring principle: the speed the first moments of the loads the tyres apply to the
	 * lamellae give (the truth's speed_moments_kmh, load-weighted over the axles), for the same
	 * vehicles as WIM_ACC_SPEED; %, uncalibrated (its mean is the joint's bias the speed factor
	 * removes, its sd what no removal of the joint's dynamics can) */
	WIM_ACC_MOMENTS_SPEED = 15,
	/* the load centroid principle on the same loads (the truth's speed_centroid_kmh, likewise
	 * weighted): the tyre force cancels in it, so its sd is what removing the joint's dynamics
	 * from the centroid could reach */
	WIM_ACC_CENTROID_SPEED = 16,
	WIM_ACC_N_QUANTITIES = 17,
};

struct wim_acc_stat {
	int n;
	double mean, sd, p95_abs; /* p95_abs: 95th percentile of |error| */
	double within; /* fraction with |error| <= the quantity's tolerance (NAN if none) */
	/* the dynamic-load floor over the same items, %: floor_sd² = floor_road_sd² +
	 * floor_joint_sd², the mean square of the road's σ/static (spectral method) and the
	 * variance of the joint-profile term d about its mean over the items (its mean is what a
	 * speed-dependent calibration removes; over several bands, the overall row, the bands'
	 * variances about their own means, pooled); floor_joint_mean the mean of d over all items;
	 * floor_joint_sd 0 when the floor has no joint term, all NAN without a floor */
	double floor_sd;
	double floor_road_sd, floor_joint_sd, floor_joint_mean;
	int n_floor;
};

struct wim_acc_band {
	double lo_kmh, hi_kmh; /* hi = INFINITY for the last band */
	int vehicles, axles; /* passages (and their axles) in the band */
	int matched, assembled_ok;
	struct wim_acc_stat q[WIM_ACC_N_QUANTITIES];
	struct wim_cost_result cost[WIM_COST_N_CRITERIA];
	/* what the dynamic-load floor alone allows: mean 0, sd = floor_sd, same n */
	struct wim_cost_result cost_floor[WIM_COST_N_CRITERIA];
	/* the same with the road's part of the floor only (floor_road_sd): the floor as it was
	 * defined before the joint-profile term */
	struct wim_cost_result cost_floor_road[WIM_COST_N_CRITERIA];
	/* what a perfect joint gets (the IDEAL quantities); speed and spacing not evaluated */
	struct wim_cost_result cost_ideal[WIM_COST_N_CRITERIA];
};

/* TLS 8+1 classes in the order of the confusion matrix; other names count as nk. */
#define WIM_ACC_N_TLS 9
extern const char *const wim_acc_tls_classes[WIM_ACC_N_TLS];

struct wim_acc_report {
	int truth_vehicles, records;
	int valid_records, flagged_records; /* flagged: any quality flag set */
	struct wim_acc_match_counts {
		int matched, ok, missed, split, merged_records, merged_truths, axle_mismatch, unmatched,
			ghosts;
		int truth_axles, axles_detected, record_axles, ghost_axles;
		int straddling, straddling_ok;
		int heavy, heavy_class_ok; /* heavy: Lkw, LkwA, Sattel-Kfz, Bus (all passages) */
		int class_ok; /* matched passages with the right TLS 8+1 class */
		int offset_skipped; /* axles whose record lane differs from the passage's */
	} counts;
	int n_bands;
	struct wim_acc_band bands[WIM_ACC_MAX_BANDS];
	struct wim_acc_band overall;
	/* [true class][reported class], the last column: passages without a matched record */
	int confusion[WIM_ACC_N_TLS][WIM_ACC_N_TLS + 1];
};

/* One error of the per-axle listing (kind "axle") or of a gross weight (kind "gross"). */
struct wim_acc_error {
	const char *kind;
	uint32_t truth_id;
	const char *vehicle, *class_tls;
	int lane, axle, n_axles, group_size; /* axle: 0-based, -1 for gross */
	bool valid;
	double speed_kmh, static_kn, inst_kn, load_kn, raw_peak_kn;
	double err_inst_pct, err_static_pct, floor_rel;
};

struct wim_acc_error_sink {
	void *ctx;
	void (*error)(void *ctx, const struct wim_acc_error *e);
};

/* The whole evaluation; floor and sink may be NULL. Allocates its work arrays per call. */
int wim_acc_evaluate(const struct wim_truth_vehicle *truth, int n_truth, const struct wim_vehicle_record *rec,
		     int n_records, const struct wim_acc_options *o, const struct wim_acc_floor *floor,
		     const struct wim_acc_error_sink *sink, struct wim_acc_report *ret);

const char *wim_acc_quantity_name(enum wim_acc_quantity q);
const char *wim_acc_truth_status_str(enum wim_acc_truth_status s);

#endif
