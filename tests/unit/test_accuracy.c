/* test_accuracy.c: the accuracy evaluation: Student's t and the incomplete beta against
 * tabulated values, the COST 323 worked example and π₀ table of wim-standards.md, the class
 * value mapping, matching of records to passages (missed, ghost, split, merged, axle count,
 * lanes) and the error statistics and floors of wim_acc_evaluate on hand-made data. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>
#include <math.h>

#include "wim/accuracy.h"

#define T0_NS INT64_C(1780293600000000000)

static void test_normal_and_beta(void **state)
{
	(void)state;
	assert_float_equal(wim_normal_cdf(0), 0.5, 1e-15);
	assert_float_equal(wim_normal_cdf(1.959963985), 0.975, 1e-9);
	assert_float_equal(wim_normal_cdf(-3), 0.0013498980316, 1e-12);
	double v;
	/* integer a, b: a binomial tail, I_0.5(2, 3) = 11/16 */
	assert_int_equal(wim_beta_inc_reg(2, 3, 0.5, &v), 0);
	assert_float_equal(v, 11.0 / 16.0, 1e-13);
	/* I_x(1, b) = 1 - (1 - x)^b, on both sides of the symmetry switch */
	assert_int_equal(wim_beta_inc_reg(1, 4, 0.1, &v), 0);
	assert_float_equal(v, 1 - pow(0.9, 4), 1e-13);
	assert_int_equal(wim_beta_inc_reg(1, 4, 0.9, &v), 0);
	assert_float_equal(v, 1 - pow(0.1, 4), 1e-13);
	/* I_x(1/2, 1/2) = (2/π) asin √x */
	assert_int_equal(wim_beta_inc_reg(0.5, 0.5, 0.3, &v), 0);
	assert_float_equal(v, 2 / M_PI * asin(sqrt(0.3)), 1e-12);
	assert_int_equal(wim_beta_inc_reg(0, 1, 0.5, &v), -EDOM);
	assert_int_equal(wim_beta_inc_reg(1, 1, 1.5, &v), -EDOM);
}

static void test_student_t(void **state)
{
	(void)state;
	/* Cauchy (ν = 1) and ν = 2 have closed forms */
	for (double t = -20; t <= 20; t += 0.73) {
		assert_float_equal(wim_student_t_cdf(t, 1), 0.5 + atan(t) / M_PI, 1e-12);
		assert_float_equal(wim_student_t_cdf(t, 2), 0.5 + t / (2 * sqrt(2 + t * t)), 1e-12);
	}
	assert_float_equal(wim_student_t_cdf(2.0, 5), 0.9490302605850709, 1e-11);
	assert_float_equal(wim_student_t_cdf(1.5, 1e9), wim_normal_cdf(1.5), 1e-9);
	assert_float_equal(wim_student_t_cdf(1.5, INFINITY), wim_normal_cdf(1.5), 1e-15);
	/* quantiles (statistical tables, 6 significant digits) */
	static const struct {
		double p, nu, t;
	} q[] = {
		{ 0.975, 1, 12.7062 },	{ 0.975, 2, 4.30265 }, { 0.975, 9, 2.26216 }, { 0.975, 29, 2.04523 },
		{ 0.975, 85, 1.98827 }, { 0.995, 3, 5.84091 }, { 0.95, 10, 1.81246 }, { 0.9, 100, 1.29007 },
		{ 0.025, 9, -2.26216 }, { 0.999, 5, 5.89343 }, { 0.6, 4, 0.270722 },
	};
	for (size_t i = 0; i < WIM_ARRAY_SIZE(q); i++) {
		double t;
		assert_int_equal(wim_student_t_quantile(q[i].p, q[i].nu, &t), 0);
		assert_float_equal(t, q[i].t, 5e-6 * fabs(q[i].t) + 1e-6);
		assert_float_equal(wim_student_t_cdf(t, q[i].nu), q[i].p, 1e-12);
	}
	double t;
	assert_int_equal(wim_student_t_quantile(0.5, 7, &t), 0);
	assert_float_equal(t, 0, 1e-15);
	assert_int_equal(wim_student_t_quantile(1.0, 7, &t), -EDOM);
	assert_int_equal(wim_student_t_quantile(0.5, 0, &t), -EDOM);
}

/* wim-standards.md: π₀ for plan R2, environment I */
static void test_cost_pi0_table(void **state)
{
	(void)state;
	static const struct {
		double n, pi0_pct;
	} tab[] = {
		{ 10, 80.1 }, { 20, 87.4 }, { 30, 89.6 }, { 60, 91.8 }, { 120, 93.1 }, { INFINITY, 95.4 }
	};
	double prev = 0;
	for (size_t i = 0; i < WIM_ARRAY_SIZE(tab); i++) {
		double pi0;
		assert_int_equal(wim_cost_pi0(tab[i].n, WIM_PLAN_R2, WIM_ENV_I, &pi0), 0);
		/* the table is rounded to one decimal (95.45 printed as 95.4) */
		assert_float_equal(100 * pi0, tab[i].pi0_pct, 0.06);
		assert_true(pi0 > prev);
		prev = pi0;
	}
	/* n -> ∞ is 2Φ(u₀/k) - 1 exactly; a harder plan or environment asks less confidence */
	double a, b;
	assert_int_equal(wim_cost_pi0(INFINITY, WIM_PLAN_r1, WIM_ENV_I, &a), 0);
	assert_float_equal(a, 2 * wim_normal_cdf(2.675) - 1, 1e-15);
	assert_int_equal(wim_cost_pi0(50, WIM_PLAN_R2, WIM_ENV_III, &b), 0);
	assert_int_equal(wim_cost_pi0(50, WIM_PLAN_R2, WIM_ENV_I, &a), 0);
	assert_true(b < a);
	assert_int_equal(wim_cost_pi0(1, WIM_PLAN_R2, WIM_ENV_I, &a), -EDOM);
}

/* wim-standards.md: the worked example, plan R2, environment I, not initial verification */
static void test_cost_worked_example(void **state)
{
	(void)state;
	static const struct {
		enum wim_cost_criterion c;
		int n;
		double m, s, pi0_pct, delta_min;
	} ex[] = {
		{ WIM_COST_GROSS, 86, -2.27, 6.09, 92.584, 13.03 },
		{ WIM_COST_GROUP, 66, 1.00, 8.44, 92.060, 17.22 },
		{ WIM_COST_SINGLE, 197, -3.92, 7.66, 93.704, 17.09 },
		{ WIM_COST_AXLE_OF_GROUP, 169, -0.19, 10.07, 93.542, 20.27 },
	};
	for (size_t i = 0; i < WIM_ARRAY_SIZE(ex); i++) {
		struct wim_cost_result r;
		assert_int_equal(wim_cost_evaluate(ex[i].c, ex[i].n, ex[i].m, ex[i].s, WIM_PLAN_R2, WIM_ENV_I,
						   false, &r),
				 0);
		printf("  %-16s n %3d  m %6.2f  s %5.2f  pi0 %.3f %%  delta_min %.3f  d %.2f  %s\n",
		       wim_cost_criterion_name(ex[i].c), ex[i].n, ex[i].m, ex[i].s, 100 * r.pi0,
		       r.delta_min_pct, r.d, wim_cost_class_name(r.cls));
		assert_float_equal(100 * r.pi0, ex[i].pi0_pct, 0.0006);
		assert_float_equal(r.delta_min_pct, ex[i].delta_min, 0.006);
		assert_string_equal(wim_cost_class_name(r.cls), "C(15)");
		/* the root: π(δ_min) = π₀, and π at the class tolerance is above it */
		assert_float_equal(wim_cost_pi(r.delta_min_pct, ex[i].m, ex[i].s, ex[i].n), r.pi0, 1e-9);
		assert_true(r.pi_at_class > r.pi0);
		/* the class below would not pass */
		double tol_b = wim_cost_tolerance_pct(ex[i].c, 2);
		assert_true(wim_cost_pi(tol_b, ex[i].m, ex[i].s, ex[i].n) < r.pi0);
		/* the continuous class value lies in C's interval (10, 15] */
		assert_true(r.d > 10 && r.d <= 15);
	}
	/* initial verification: tolerances x 0.8, so the same errors fall to D+(20) for gross */
	struct wim_cost_result r;
	assert_int_equal(wim_cost_evaluate(WIM_COST_GROSS, 86, -2.27, 6.09, WIM_PLAN_R2, WIM_ENV_I, true, &r),
			 0);
	assert_string_equal(wim_cost_class_name(r.cls), "D+(20)");
	assert_float_equal(r.d, 13.029 / 0.8, 0.01);
	/* a perfect-looking system is A(5); hopeless is E */
	assert_int_equal(wim_cost_evaluate(WIM_COST_GROSS, 200, 0.1, 1.0, WIM_PLAN_R2, WIM_ENV_I, false, &r),
			 0);
	assert_int_equal(r.cls, 0);
	assert_int_equal(wim_cost_evaluate(WIM_COST_GROSS, 200, 5, 20, WIM_PLAN_R2, WIM_ENV_I, false, &r), 0);
	assert_int_equal(r.cls, WIM_COST_CLASS_E);
	assert_true(isnan(r.pi_at_class));
	assert_int_equal(wim_cost_evaluate(WIM_COST_GROSS, 1, 0, 1, WIM_PLAN_R2, WIM_ENV_I, false, &r),
			 -EDOM);
	assert_int_equal(r.cls, -1);
}

static void test_cost_class_values(void **state)
{
	(void)state;
	for (int c = 0; c < WIM_COST_N_CRITERIA; c++) {
		/* monotone, continuous, and inverted exactly */
		double prev = 0;
		for (double d = 0.25; d < 60; d += 0.25) {
			double delta = wim_cost_delta_of_d((enum wim_cost_criterion)c, d);
			assert_true(delta > prev);
			assert_true(delta - prev < 1.5); /* no jump at the formula boundaries */
			prev = delta;
			assert_float_equal(wim_cost_d_of_delta((enum wim_cost_criterion)c, delta), d, 1e-9);
		}
		assert_true(isnan(wim_cost_tolerance_pct((enum wim_cost_criterion)c, WIM_COST_CLASS_E)));
	}
	/* the formulas reproduce the tolerance table at the class values d = 7, 10, 15, 20, 25 */
	static const double d_cls[] = { 5, 7, 10, 15, 20, 25 };
	for (int k = 1; k < 6; k++) {
		assert_float_equal(wim_cost_delta_of_d(WIM_COST_GROSS, d_cls[k]),
				   wim_cost_tolerance_pct(WIM_COST_GROSS, k), 1e-12);
		assert_float_equal(wim_cost_delta_of_d(WIM_COST_GROUP, d_cls[k]),
				   wim_cost_tolerance_pct(WIM_COST_GROUP, k), 1e-12);
		assert_float_equal(wim_cost_delta_of_d(WIM_COST_SINGLE, d_cls[k]),
				   wim_cost_tolerance_pct(WIM_COST_SINGLE, k), 0.1); /* 10.92 for B+(11) */
		assert_float_equal(wim_cost_delta_of_d(WIM_COST_AXLE_OF_GROUP, d_cls[k]),
				   wim_cost_tolerance_pct(WIM_COST_AXLE_OF_GROUP, k), 1e-12);
		assert_float_equal(wim_cost_delta_of_d(WIM_COST_SPEED, d_cls[k]),
				   wim_cost_tolerance_pct(WIM_COST_SPEED, k), 1e-12);
	}
	assert_string_equal(wim_cost_class_name(1), "B+(7)");
	assert_string_equal(wim_cost_class_name(7), "n/a");
	enum wim_cost_plan p;
	enum wim_cost_env e;
	assert_int_equal(wim_cost_plan_parse("r2", &p), 0);
	assert_int_equal(p, WIM_PLAN_r2);
	assert_int_equal(wim_cost_plan_parse("R3", &p), -EINVAL);
	assert_int_equal(wim_cost_env_parse("III", &e), 0);
	assert_int_equal(e, WIM_ENV_III);
	assert_int_equal(wim_cost_env_parse("IV", &e), -EINVAL);
}

/* ---- matching ---- */

/* A passage of n axles, 4 m apart (first spacing) then 1.3 m, at speed v (km/h), each axle
 * 50 kN static and inst_factor x 50 kN instantaneous. */
static void make_truth(struct wim_truth_vehicle *t, uint32_t id, int lane, double t_s, int n, double v_kmh)
{
	memset(t, 0, sizeof(*t));
	t->id = id;
	snprintf(t->vehicle, sizeof(t->vehicle), "%s", n >= 5 ? "semi5" : "truck2");
	snprintf(t->class_tls, sizeof(t->class_tls), "%s", n >= 5 ? "Sattel-Kfz" : "Lkw");
	t->lane = lane;
	t->lanes_mask = 1 << (lane - 1);
	t->t_ns = T0_NS + (int64_t)llround(t_s * 1e9);
	t->speed_kmh = v_kmh;
	t->lateral_offset_m = 0.1;
	t->y_center_m = 1.875 + 0.1 + 3.75 * (lane - 1);
	t->n_axles = n;
	double x = 0;
	for (int a = 0; a < n; a++) {
		struct wim_truth_axle *ax = &t->axles[a];
		ax->spacing_m = a == 0 ? 0 : a == 1 ? 4.0 : 1.3;
		x += ax->spacing_m;
		ax->position_m = x;
		ax->t_ns = t->t_ns + (int64_t)llround(x / (v_kmh / 3.6) * 1e9);
		ax->static_kn = 50;
		ax->static_left_kn = ax->static_right_kn = 25;
		ax->mean_kn = 48;
		ax->mean_left_kn = 23; /* centroid 2.1 cm left of the vehicle centre */
		ax->mean_right_kn = 25;
		ax->y_left_m = t->y_center_m - 1.0;
		ax->y_right_m = t->y_center_m + 1.0;
		t->gvw_kn += ax->static_kn;
	}
	t->length_m = x;
}

/* The record a perfect system would write for it, loads = factor x instantaneous */
static void make_record(struct wim_vehicle_record *r, const struct wim_truth_vehicle *t, double factor)
{
	memset(r, 0, sizeof(*r));
	r->lane = t->lane;
	r->lanes_mask = t->lanes_mask;
	r->t_ns = t->t_ns + 100000; /* 0.1 ms late */
	r->speed_kmh = t->speed_kmh;
	r->n_axles = t->n_axles;
	r->valid = true;
	snprintf(r->class_tls, sizeof(r->class_tls), "%s", t->class_tls);
	for (int a = 0; a < t->n_axles; a++) {
		struct wim_axle_record *ax = &r->axles[a];
		ax->t_ns = t->axles[a].t_ns + 100000;
		ax->load_kn = factor * t->axles[a].mean_kn;
		ax->spacing_m = t->axles[a].spacing_m;
		ax->speed_kmh = t->speed_kmh;
		double c = (23 * -1.0 + 25 * 1.0) / 48;
		ax->lateral_offset_m = t->lateral_offset_m + c;
		r->gvw_kn += ax->load_kn;
	}
}

/* keep axles [a0, a1) of a record (a split piece) */
static void cut_record(struct wim_vehicle_record *r, int a0, int a1)
{
	struct wim_vehicle_record c = *r;
	r->n_axles = a1 - a0;
	r->gvw_kn = 0;
	for (int a = a0; a < a1; a++) {
		r->axles[a - a0] = c.axles[a];
		r->gvw_kn += c.axles[a].load_kn;
	}
	r->axles[0].spacing_m = 0;
	r->t_ns = r->axles[0].t_ns;
}

static void test_match_cases(void **state)
{
	(void)state;
	enum { NT = 8 };
	struct wim_truth_vehicle *t = calloc(NT, sizeof(*t));
	struct wim_vehicle_record *r = calloc(16, sizeof(*r));
	int nr = 0;
	make_truth(&t[0], 1, 1, 0, 5, 80); /* ok */
	make_truth(&t[1], 2, 1, 10, 2, 80); /* missed */
	make_truth(&t[2], 3, 1, 20, 5, 30); /* split in two records */
	make_truth(&t[3], 4, 1, 30, 2, 60); /* merged with the next one */
	make_truth(&t[4], 5, 1, 30.5, 2, 60);
	make_truth(&t[5], 6, 2, 0.0005, 2, 100); /* ok, lane 2 beside passage 1 at the same time */
	make_truth(&t[6], 7, 2, 40, 5, 90); /* an axle missed: record has 4 axles */
	make_truth(&t[7], 8, 2, 50, 2, 30); /* first axle missed: second chance by its axles */
	make_record(&r[nr++], &t[0], 1.0);
	make_record(&r[nr], &t[2], 1.0);
	cut_record(&r[nr++], 0, 2);
	make_record(&r[nr], &t[2], 1.0);
	cut_record(&r[nr++], 2, 5);
	/* merged: one record with both passages' axles */
	make_record(&r[nr], &t[3], 1.0);
	r[nr].n_axles = 4;
	r[nr].axles[2] = r[nr].axles[0];
	r[nr].axles[3] = r[nr].axles[1];
	r[nr].axles[2].t_ns = t[4].axles[0].t_ns;
	r[nr].axles[3].t_ns = t[4].axles[1].t_ns;
	nr++;
	make_record(&r[nr++], &t[5], 1.0);
	make_record(&r[nr], &t[6], 1.0);
	r[nr].axles[3] = r[nr].axles[4];
	r[nr++].n_axles = 4;
	make_record(&r[nr], &t[7], 1.0);
	cut_record(&r[nr++], 1, 2);
	/* a ghost on lane 1 and a record on the wrong lane at passage 2's time (also a ghost) */
	make_record(&r[nr], &t[1], 1.0);
	r[nr].t_ns += 5 * WIM_NS_PER_S;
	for (int a = 0; a < r[nr].n_axles; a++)
		r[nr].axles[a].t_ns += 5 * WIM_NS_PER_S;
	nr++;
	make_record(&r[nr], &t[1], 1.0);
	r[nr].lane = 2;
	r[nr++].lanes_mask = 2;

	struct wim_acc_options o;
	wim_acc_options_default(&o);
	struct wim_acc_match m;
	assert_int_equal(wim_acc_match_run(t, NT, r, nr, &o, &m), 0);
	static const int want[NT] = { WIM_ACC_T_OK,	WIM_ACC_T_MISSED, WIM_ACC_T_SPLIT, WIM_ACC_T_MERGED,
				      WIM_ACC_T_MERGED, WIM_ACC_T_OK,	  WIM_ACC_T_AXLES, WIM_ACC_T_AXLES };
	for (int i = 0; i < NT; i++) {
		printf("  passage %d: %s (record %d)\n", i + 1, wim_acc_truth_status_str(m.truth_status[i]),
		       m.truth_record[i]);
		assert_int_equal(m.truth_status[i], want[i]);
	}
	assert_int_equal(m.truth_record[0], 0);
	assert_int_equal(m.truth_record[5], 4);
	assert_int_equal(m.truth_record[2], 1);
	assert_int_equal(m.record_status[2], WIM_ACC_R_FRAGMENT);
	assert_int_equal(m.truth_record[7], 6); /* matched through its axles */
	assert_int_equal(m.record_status[7], WIM_ACC_R_GHOST);
	assert_int_equal(m.record_status[8], WIM_ACC_R_GHOST);
	assert_int_equal(m.ghosts, 2);
	assert_int_equal(m.missed, 1);
	assert_int_equal(m.split, 1);
	assert_int_equal(m.merged_records, 1);
	assert_int_equal(m.merged_truths, 2);
	assert_int_equal(m.axle_mismatch, 2);
	assert_int_equal(m.ok, 2);
	/* 5+2+5+2+2+2+5+2 = 25 true axles; missed: 2 (passage 2), 1 (passage 7), 1 (passage 8) */
	assert_int_equal(m.truth_axles, 25);
	assert_int_equal(m.axles_detected, 21);
	assert_int_equal(m.record_axles, 25);
	assert_int_equal(m.ghost_axles, 4);
	wim_acc_match_free(&m);

	/* the report carries the same counts and the class confusion */
	struct wim_acc_report *rep = calloc(1, sizeof(*rep));
	assert_int_equal(wim_acc_evaluate(t, NT, r, nr, &o, NULL, NULL, rep), 0);
	assert_int_equal(rep->counts.matched, 6);
	assert_int_equal(rep->counts.missed, 1);
	assert_int_equal(rep->counts.ghosts, 2);
	assert_int_equal(rep->counts.heavy, NT);
	assert_int_equal(rep->confusion[7][7], 3); /* Sattel-Kfz matched: passages 1, 3, 7 */
	assert_int_equal(rep->confusion[5][WIM_ACC_N_TLS], 2); /* Lkw without a record: 2, 5 (merged) */
	free(rep);
	free(t);
	free(r);
}

/* ---- statistics ---- */

struct sink_count {
	int axles, gross;
};

static void count_errors(void *ctx, const struct wim_acc_error *e)
{
	struct sink_count *c = ctx;
	if (!strcmp(e->kind, "axle"))
		c->axles++;
	else
		c->gross++;
}

static void test_evaluate_statistics(void **state)
{
	(void)state;
	enum { N = 40 };
	struct wim_truth_vehicle *t = calloc(N, sizeof(*t));
	struct wim_vehicle_record *r = calloc(N, sizeof(*r));
	/* 5-axle passages at 10..127 km/h; loads +1 % / +3 % of the instantaneous force in turn */
	for (int i = 0; i < N; i++) {
		make_truth(&t[i], (uint32_t)i + 1, 1, 20.0 * i, 5, 10 + 3 * i);
		make_record(&r[i], &t[i], i % 2 ? 1.03 : 1.01);
	}
	r[3].speed_kmh *= 1.02; /* one speed 2 % off */
	r[4].axles[2].spacing_m *= 1.05; /* one spacing 5 % off */
	r[5].axles[0].lateral_offset_m += 0.08; /* one offset 8 cm off */
	r[6].valid = false;
	static const char floor_json[] = "{\"schema\":\"wim-floor/1\",\"road_class\":\"A\",\"points\":["
					 "{\"vehicle\":\"semi5\",\"speed_kmh\":100,\"axle_rel\":[0.06,0.06,0."
					 "06,0.06,0.06],\"gross_rel\":0.03},"
					 "{\"vehicle\":\"semi5\",\"speed_kmh\":20,\"axle_rel\":[0.02,0.02,0."
					 "02,0.02,0.02],\"gross_rel\":0.01}]}";
	struct wim_acc_floor fl;
	struct wim_diag d = { 0 };
	assert_int_equal(wim_acc_floor_from_json(floor_json, sizeof(floor_json) - 1, &fl, &d), 0);
	assert_float_equal(wim_acc_floor_rel(&fl, "semi5", 0, 60), 0.04, 1e-12);
	assert_float_equal(wim_acc_floor_rel(&fl, "semi5", -1, 5), 0.01, 1e-12);
	assert_float_equal(wim_acc_floor_rel(&fl, "semi5", 4, 130), 0.06, 1e-12);
	assert_true(isnan(wim_acc_floor_rel(&fl, "semi5", 7, 60)));
	assert_true(isnan(wim_acc_floor_rel(&fl, "car", 0, 60)));

	struct wim_acc_options o;
	wim_acc_options_default(&o);
	struct wim_acc_report *rep = calloc(1, sizeof(*rep));
	struct sink_count sc = { 0 };
	struct wim_acc_error_sink sink = { &sc, count_errors };
	assert_int_equal(wim_acc_evaluate(t, N, r, N, &o, &fl, &sink, rep), 0);
	assert_int_equal(sc.axles, 5 * N);
	assert_int_equal(sc.gross, N);
	assert_int_equal(rep->counts.ok, N);
	assert_int_equal(rep->counts.axles_detected, 5 * N);
	assert_int_equal(rep->valid_records, N - 1);
	const struct wim_acc_band *all = &rep->overall;
	const struct wim_acc_stat *ai = &all->q[WIM_ACC_AXLE_INST], *as = &all->q[WIM_ACC_AXLE_STATIC];
	assert_int_equal(ai->n, 5 * N);
	assert_float_equal(ai->mean, 2.0, 1e-9);
	/* half +1, half +3: sd = 1 · sqrt(n / (n - 1)) */
	assert_float_equal(ai->sd, sqrt(200.0 / 199.0), 1e-9);
	assert_float_equal(ai->p95_abs, 3.0, 1e-9);
	assert_float_equal(ai->within, 0.5, 1e-12);
	/* vs static: loads are 48/50 of static times 1.01 or 1.03 */
	assert_float_equal(as->mean, 100 * (0.96 * 1.02 - 1), 1e-9);
	assert_true(isfinite(as->floor_sd) && as->floor_sd > 2 && as->floor_sd < 6);
	assert_int_equal(as->n_floor, 5 * N);
	assert_int_equal(all->q[WIM_ACC_SPEED].n, N);
	assert_float_equal(all->q[WIM_ACC_SPEED].within, (N - 1.0) / N, 1e-12);
	assert_int_equal(all->q[WIM_ACC_SPACING].n, 4 * N);
	assert_float_equal(all->q[WIM_ACC_SPACING].within, (4 * N - 1.0) / (4 * N), 1e-12);
	assert_int_equal(all->q[WIM_ACC_OFFSET].n, 5 * N);
	assert_float_equal(all->q[WIM_ACC_OFFSET].within, (5 * N - 1.0) / (5 * N), 1e-12);
	/* groups from the spacing: semi5-like axle 1, 2 single (4 m), 3..5 a 1.3 m tridem... here
	 * axles 2..5 are 1.3 m apart: one single and a group of four */
	assert_int_equal(all->q[WIM_ACC_SINGLE_STATIC].n, N);
	assert_int_equal(all->q[WIM_ACC_AXLE_OF_GROUP_STATIC].n, 4 * N);
	assert_int_equal(all->q[WIM_ACC_GROUP_STATIC].n, N);
	assert_int_equal(all->q[WIM_ACC_GROSS_STATIC].n, N);
	/* a perfect joint reads the instantaneous 48 kN of every 50 kN axle: -4 %, on the same items */
	assert_int_equal(all->q[WIM_ACC_IDEAL_AXLE_STATIC].n, as->n);
	assert_float_equal(all->q[WIM_ACC_IDEAL_AXLE_STATIC].mean, -4.0, 1e-9);
	assert_float_equal(all->q[WIM_ACC_IDEAL_AXLE_STATIC].within, 0.0, 1e-12);
	assert_int_equal(all->q[WIM_ACC_IDEAL_GROUP_STATIC].n, N);
	assert_int_equal(all->q[WIM_ACC_IDEAL_SINGLE_STATIC].n, N);
	assert_int_equal(all->q[WIM_ACC_IDEAL_AXLE_OF_GROUP_STATIC].n, 4 * N);
	assert_float_equal(all->q[WIM_ACC_IDEAL_GROSS_STATIC].mean, -4.0, 1e-9);
	assert_int_equal(all->cost_ideal[WIM_COST_GROSS].cls, -1); /* no scatter: not evaluated */
	assert_float_equal(all->q[WIM_ACC_GROSS_INST].mean, 2.0, 1e-9);
	/* COST classes: gross errors -2.1 % ± 1 % -> A(5); the floor is evaluated too */
	assert_int_equal(all->cost[WIM_COST_GROSS].cls, 0);
	assert_int_equal(all->cost[WIM_COST_GROSS].n, N);
	assert_true(all->cost_floor[WIM_COST_GROSS].cls >= 0);
	assert_int_equal(all->cost_floor[WIM_COST_SPEED].cls, -1);
	/* bands: 10..127 km/h over 5 bands, every passage in exactly one */
	int nv = 0, na = 0;
	for (int b = 0; b < rep->n_bands; b++) {
		nv += rep->bands[b].vehicles;
		na += rep->bands[b].q[WIM_ACC_AXLE_INST].n;
	}
	assert_int_equal(nv, N);
	assert_int_equal(na, 5 * N);
	assert_int_equal(rep->bands[0].vehicles, 7); /* 10..28 km/h */
	assert_true(isinf(rep->bands[rep->n_bands - 1].hi_kmh));

	/* valid only: one vehicle fewer in the statistics, the counts unchanged */
	o.valid_only = true;
	assert_int_equal(wim_acc_evaluate(t, N, r, N, &o, &fl, NULL, rep), 0);
	assert_int_equal(rep->overall.q[WIM_ACC_AXLE_INST].n, 5 * (N - 1));
	assert_int_equal(rep->counts.ok, N);

	/* the joint-profile term: its variance over the items adds to the road's mean square
	 * (its mean is what a calibration per speed removes); the road part stays visible */
	o.valid_only = false;
	assert_int_equal(wim_acc_evaluate(t, N, r, N, &o, &fl, NULL, rep), 0);
	double road_sd = as->floor_sd, gross_road_sd = all->q[WIM_ACC_GROSS_STATIC].floor_sd;
	assert_float_equal(as->floor_road_sd, road_sd, 1e-12);
	assert_float_equal(as->floor_joint_sd, 0, 1e-12); /* a floor without the joint term */
	static const char joint_json[] =
		"{\"schema\":\"wim-floor/1\",\"road_class\":\"A\",\"points\":["
		"{\"vehicle\":\"semi5\",\"speed_kmh\":100,\"axle_rel\":[0.06,0.06,0."
		"06,0.06,0.06],\"gross_rel\":0.03,\"axle_joint_rel\":[-0.06,-0.06,-0.06,"
		"-0.06,-0.06],\"gross_joint_rel\":-0.05},"
		"{\"vehicle\":\"semi5\",\"speed_kmh\":20,\"axle_rel\":[0.02,0.02,0."
		"02,0.02,0.02],\"gross_rel\":0.01,\"axle_joint_rel\":[-0.02,-0.02,-0.02,"
		"-0.02,-0.02],\"gross_joint_rel\":-0.01}]}";
	struct wim_acc_floor fj;
	assert_int_equal(wim_acc_floor_from_json(joint_json, sizeof(joint_json) - 1, &fj, &d), 0);
	assert_float_equal(wim_acc_floor_joint_rel(&fj, "semi5", 3, 60), -0.04, 1e-12);
	assert_float_equal(wim_acc_floor_joint_rel(&fj, "semi5", -1, 130), -0.05, 1e-12);
	assert_true(isnan(wim_acc_floor_joint_rel(&fl, "semi5", 0, 60))); /* the old floor */
	assert_true(isnan(wim_acc_floor_joint_rel(&fj, "car", 0, 60)));
	assert_int_equal(wim_acc_evaluate(t, N, r, N, &o, &fj, NULL, rep), 0);
	/* overall: each band's variance about its own mean, pooled (the calibration follows the
	 * speed); every axle of a passage has the same term here, as has its gross weight */
	double js = 0, ss_a = 0, ss_g = 0, bs[WIM_ACC_MAX_BANDS][4] = { { 0 } }; /* n, Σa, Σa², Σg² */
	double bg[WIM_ACC_MAX_BANDS] = { 0 };
	for (int i = 0; i < N; i++) {
		double v = fmin(fmax(t[i].speed_kmh, 20), 100), w = (v - 20) / 80;
		double ja = -(2 + 4 * w), jg = -(1 + 4 * w); /* % */
		int b = 0;
		while (b + 1 < o.n_bands && t[i].speed_kmh >= o.band_lo_kmh[b + 1])
			b++;
		bs[b][0] += 1, bs[b][1] += ja, bs[b][2] += ja * ja, bs[b][3] += jg * jg, bg[b] += jg;
		js += ja;
	}
	for (int b = 0; b < WIM_ACC_MAX_BANDS; b++)
		if (bs[b][0] > 0) {
			ss_a += bs[b][2] - bs[b][1] * bs[b][1] / bs[b][0];
			ss_g += bs[b][3] - bg[b] * bg[b] / bs[b][0];
		}
	double jsd = sqrt(ss_a / N), gsd = sqrt(ss_g / N);
	assert_true(jsd > 0.1 && jsd < 1.5); /* smaller than the spread over all speeds */
	const struct wim_acc_stat *b0 = &rep->bands[1].q[WIM_ACC_AXLE_STATIC];
	assert_float_equal(b0->floor_joint_sd, sqrt((bs[1][2] - bs[1][1] * bs[1][1] / bs[1][0]) / bs[1][0]),
			   1e-9);
	const struct wim_acc_stat *aj = &rep->overall.q[WIM_ACC_AXLE_STATIC],
				  *gj = &rep->overall.q[WIM_ACC_GROSS_STATIC];
	assert_float_equal(aj->floor_road_sd, road_sd, 1e-9);
	assert_float_equal(aj->floor_joint_sd, jsd, 1e-9);
	assert_float_equal(aj->floor_joint_mean, js / N, 1e-9);
	assert_float_equal(aj->floor_sd, sqrt(road_sd * road_sd + jsd * jsd), 1e-9);
	assert_float_equal(gj->floor_sd, sqrt(gross_road_sd * gross_road_sd + gsd * gsd), 1e-9);
	assert_float_equal(rep->overall.q[WIM_ACC_IDEAL_AXLE_STATIC].floor_joint_sd, jsd, 1e-9);
	/* the group of four: its axles' joint terms weighted by their static loads, all equal */
	assert_float_equal(rep->overall.q[WIM_ACC_GROUP_STATIC].floor_joint_sd, jsd, 1e-9);
	/* the COST class of the road part alone is kept beside it */
	assert_true(rep->overall.cost_floor_road[WIM_COST_GROSS].delta_min_pct <
		    rep->overall.cost_floor[WIM_COST_GROSS].delta_min_pct);
	/* the floor without kN: the relative term whatever the static load */
	assert_float_equal(wim_acc_floor_joint_at(&fj, "semi5", 0, 100, 25), -0.06, 1e-12);
	wim_acc_floor_free(&fj);
	/* in kN: divided by the passage's own static load (a half-empty axle: twice the term) */
	static const char kn_json[] = "{\"schema\":\"wim-floor/1\",\"points\":[{\"vehicle\":\"semi5\","
				      "\"speed_kmh\":100,\"axle_rel\":[0.06,0.06],\"gross_rel\":0.03,"
				      "\"axle_joint_rel\":[-0.06,-0.06],\"gross_joint_rel\":-0.06,"
				      "\"axle_joint_kn\":[-3,-3],\"gross_joint_kn\":-6}]}";
	assert_int_equal(wim_acc_floor_from_json(kn_json, sizeof(kn_json) - 1, &fj, &d), 0);
	assert_float_equal(wim_acc_floor_joint_at(&fj, "semi5", 1, 100, 50), -0.06, 1e-12);
	assert_float_equal(wim_acc_floor_joint_at(&fj, "semi5", 1, 120, 25), -0.12, 1e-12);
	assert_float_equal(wim_acc_floor_joint_at(&fj, "semi5", -1, 100, 60), -0.1, 1e-12);
	assert_float_equal(wim_acc_floor_joint_rel(&fj, "semi5", 0, 100), -0.06, 1e-12);
	wim_acc_floor_free(&fj);
	static const char half_joint[] = "{\"schema\":\"wim-floor/1\",\"points\":[{\"vehicle\":\"a\","
					 "\"speed_kmh\":20,\"axle_rel\":[0.02],\"gross_rel\":0.01,"
					 "\"axle_joint_rel\":[-0.02]}]}";
	assert_int_equal(wim_acc_floor_from_json(half_joint, sizeof(half_joint) - 1, &fj, &d), -EINVAL);
	assert_true(strstr(d.msg, "joint") != NULL);

	wim_acc_floor_free(&fl);
	free(rep);
	free(t);
	free(r);
}

/* The road's σ at each passage's own payload: σ in kN read at the passage's static load between
 * the floor's payload points (linear, held at the ends), over that static load. */
static void test_floor_payloads(void **state)
{
	(void)state;
	/* truck2-like: axle 1 and the gross gain static load with the payload, axle 2 of another
	 * type loses it (a payload ahead of it); the 20 km/h point has half the 100 km/h σ */
	static const char js[] =
		"{\"schema\":\"wim-floor/1\",\"points\":["
		"{\"vehicle\":\"truck2\",\"speed_kmh\":100,\"axle_rel\":[0.05,0.0636],\"gross_rel\":0.047,"
		"\"payloads\":[{\"fraction\":0,\"axle_static_kn\":[40,30],\"axle_sigma_kn\":[2,4],"
		"\"gross_static_kn\":70,\"gross_sigma_kn\":5},"
		"{\"fraction\":0.5,\"axle_static_kn\":[50,70],\"axle_sigma_kn\":[2.2,6],"
		"\"gross_static_kn\":120,\"gross_sigma_kn\":6.5},"
		"{\"fraction\":1,\"axle_static_kn\":[60,110],\"axle_sigma_kn\":[3,7],"
		"\"gross_static_kn\":170,\"gross_sigma_kn\":8}]},"
		"{\"vehicle\":\"truck2\",\"speed_kmh\":20,\"axle_rel\":[0.025,0.0318],\"gross_rel\":0.0235,"
		"\"payloads\":[{\"fraction\":0,\"axle_static_kn\":[40,30],\"axle_sigma_kn\":[1,2],"
		"\"gross_static_kn\":70,\"gross_sigma_kn\":2.5},"
		"{\"fraction\":0.5,\"axle_static_kn\":[50,70],\"axle_sigma_kn\":[1.1,3],"
		"\"gross_static_kn\":120,\"gross_sigma_kn\":3.25},"
		"{\"fraction\":1,\"axle_static_kn\":[60,110],\"axle_sigma_kn\":[1.5,3.5],"
		"\"gross_static_kn\":170,\"gross_sigma_kn\":4}]},"
		"{\"vehicle\":\"bus\",\"speed_kmh\":100,\"axle_rel\":[0.05,0.05],\"gross_rel\":0.04,"
		"\"payloads\":[{\"fraction\":0,\"axle_static_kn\":[50,60],\"axle_sigma_kn\":[1,3],"
		"\"gross_static_kn\":110,\"gross_sigma_kn\":4},"
		"{\"fraction\":1,\"axle_static_kn\":[40,60],\"axle_sigma_kn\":[3,4],"
		"\"gross_static_kn\":100,\"gross_sigma_kn\":5}]},"
		"{\"vehicle\":\"old\",\"speed_kmh\":100,\"axle_rel\":[0.05],\"gross_rel\":0.04}]}";
	struct wim_acc_floor fl;
	struct wim_diag d = { 0 };
	assert_int_equal(wim_acc_floor_from_json(js, sizeof(js) - 1, &fl, &d), 0);
	/* between the points, linear in the static load: 45 kN is half-way from 40 to 50 */
	assert_float_equal(wim_acc_floor_road_at(&fl, "truck2", 0, 100, 45), 2.1 / 45, 1e-12);
	assert_float_equal(wim_acc_floor_road_at(&fl, "truck2", 1, 100, 90), 6.5 / 90, 1e-12);
	assert_float_equal(wim_acc_floor_road_at(&fl, "truck2", -1, 100, 145), 7.25 / 145, 1e-12);
	/* at the points themselves: the empty σ is 2.5 times the loaded one relative to static */
	assert_float_equal(wim_acc_floor_road_at(&fl, "truck2", 1, 100, 30), 4.0 / 30, 1e-12);
	assert_float_equal(wim_acc_floor_road_at(&fl, "truck2", 1, 100, 110), 7.0 / 110, 1e-12);
	/* clamped: σ in kN held at the ends, still divided by the passage's own load */
	assert_float_equal(wim_acc_floor_road_at(&fl, "truck2", 0, 100, 20), 2.0 / 20, 1e-12);
	assert_float_equal(wim_acc_floor_road_at(&fl, "truck2", 0, 100, 80), 3.0 / 80, 1e-12);
	/* in speed between the points (60 km/h: half-way), and held beyond them */
	assert_float_equal(wim_acc_floor_road_at(&fl, "truck2", 0, 60, 45), (2.1 + 1.05) / 2 / 45, 1e-12);
	assert_float_equal(wim_acc_floor_road_at(&fl, "truck2", 0, 5, 45), 1.05 / 45, 1e-12);
	assert_float_equal(wim_acc_floor_road_at(&fl, "truck2", 0, 130, 60), 3.0 / 60, 1e-12);
	/* the relative term stays the one of the maximum payload */
	assert_float_equal(wim_acc_floor_rel(&fl, "truck2", 0, 100), 0.05, 1e-12);
	/* a static load that falls with the payload, and one the payload does not change (σ at the
	 * maximum payload) */
	assert_float_equal(wim_acc_floor_road_at(&fl, "bus", 0, 100, 45), 2.0 / 45, 1e-12);
	assert_float_equal(wim_acc_floor_road_at(&fl, "bus", 0, 100, 55), 1.0 / 55, 1e-12);
	assert_float_equal(wim_acc_floor_road_at(&fl, "bus", 0, 100, 35), 3.0 / 35, 1e-12);
	assert_float_equal(wim_acc_floor_road_at(&fl, "bus", 1, 100, 60), 4.0 / 60, 1e-12);
	assert_float_equal(wim_acc_floor_road_at(&fl, "bus", -1, 100, 105), 4.5 / 105, 1e-12);
	/* a floor without payloads: its relative term, whatever the static load */
	assert_float_equal(wim_acc_floor_road_at(&fl, "old", 0, 100, 10), 0.05, 1e-12);
	assert_float_equal(wim_acc_floor_road_at(&fl, "old", -1, 50, 300), 0.04, 1e-12);
	assert_true(isnan(wim_acc_floor_road_at(&fl, "truck2", 2, 100, 45)));
	assert_true(isnan(wim_acc_floor_road_at(&fl, "car", 0, 100, 45)));

	/* the statistics use it: two truck2 at 100 km/h, one empty, one loaded */
	struct wim_truth_vehicle t[2];
	struct wim_vehicle_record r[2];
	static const double st[2][2] = { { 40, 30 }, { 60, 110 } };
	for (int i = 0; i < 2; i++) {
		make_truth(&t[i], (uint32_t)i + 1, 1, 10.0 * i, 2, 100);
		t[i].gvw_kn = 0;
		for (int a = 0; a < 2; a++) {
			t[i].axles[a].static_kn = st[i][a];
			t[i].axles[a].mean_kn = st[i][a];
			t[i].gvw_kn += st[i][a];
		}
		make_record(&r[i], &t[i], 1.0);
	}
	struct wim_acc_options o;
	wim_acc_options_default(&o);
	o.min_load_kn = 1;
	o.cost_min_gross_kn = 1;
	struct wim_acc_report *rep = calloc(1, sizeof(*rep));
	assert_int_equal(wim_acc_evaluate(t, 2, r, 2, &o, &fl, NULL, rep), 0);
	const struct wim_acc_stat *as = &rep->overall.q[WIM_ACC_AXLE_STATIC],
				  *gs = &rep->overall.q[WIM_ACC_GROSS_STATIC];
	double ms = (pow(2.0 / 40, 2) + pow(4.0 / 30, 2) + pow(3.0 / 60, 2) + pow(7.0 / 110, 2)) / 4;
	assert_int_equal(as->n_floor, 4);
	assert_float_equal(as->floor_road_sd, 100 * sqrt(ms), 1e-9);
	assert_float_equal(gs->floor_road_sd, 100 * sqrt((pow(5.0 / 70, 2) + pow(8.0 / 170, 2)) / 2), 1e-9);
	/* the maximum payload's σ/static for all would have been lower */
	double ms_max = (2 * 0.05 * 0.05 + 2 * 0.0636 * 0.0636) / 4;
	assert_true(as->floor_road_sd > 100 * sqrt(ms_max) * 1.3);
	free(rep);
	wim_acc_floor_free(&fl);

	/* payloads that do not fit: one point, the wrong length, fractions not increasing */
	static const char *bad[] = {
		"{\"schema\":\"wim-floor/"
		"1\",\"points\":[{\"vehicle\":\"a\",\"speed_kmh\":10,\"axle_rel\":[0.1],"
		"\"gross_rel\":0.1,\"payloads\":[{\"fraction\":0,\"axle_static_kn\":[1],\"axle_sigma_kn\":[1]"
		","
		"\"gross_static_kn\":1,\"gross_sigma_kn\":1}]}]}",
		"{\"schema\":\"wim-floor/"
		"1\",\"points\":[{\"vehicle\":\"a\",\"speed_kmh\":10,\"axle_rel\":[0.1],"
		"\"gross_rel\":0.1,\"payloads\":[{\"fraction\":0,\"axle_static_kn\":[1,2],\"axle_sigma_kn\":["
		"1],"
		"\"gross_static_kn\":1,\"gross_sigma_kn\":1},{\"fraction\":1,\"axle_static_kn\":[1],"
		"\"axle_sigma_kn\":[1],\"gross_static_kn\":1,\"gross_sigma_kn\":1}]}]}",
		"{\"schema\":\"wim-floor/"
		"1\",\"points\":[{\"vehicle\":\"a\",\"speed_kmh\":10,\"axle_rel\":[0.1],"
		"\"gross_rel\":0.1,\"payloads\":[{\"fraction\":1,\"axle_static_kn\":[1],\"axle_sigma_kn\":[1]"
		","
		"\"gross_static_kn\":1,\"gross_sigma_kn\":1},{\"fraction\":0,\"axle_static_kn\":[2],"
		"\"axle_sigma_kn\":[1],\"gross_static_kn\":2,\"gross_sigma_kn\":1}]}]}",
	};
	for (size_t i = 0; i < WIM_ARRAY_SIZE(bad); i++) {
		assert_int_equal(wim_acc_floor_from_json(bad[i], strlen(bad[i]), &fl, &d), -EINVAL);
		assert_true(strstr(d.msg, "payloads") != NULL);
	}
}

static void test_options_and_floor_errors(void **state)
{
	(void)state;
	struct wim_acc_options o;
	wim_acc_options_default(&o);
	assert_int_equal(wim_acc_parse_bands("0,50,100", &o), 0);
	assert_int_equal(o.n_bands, 3);
	assert_float_equal(o.band_lo_kmh[2], 100, 0);
	assert_int_equal(wim_acc_parse_bands("50,40", &o), -EINVAL);
	assert_int_equal(wim_acc_parse_bands("5,x", &o), -EINVAL);
	assert_int_equal(wim_acc_parse_bands("5,", &o), -EINVAL);
	assert_int_equal(wim_acc_parse_bands("", &o), -EINVAL);
	assert_int_equal(o.n_bands, 3);
	struct wim_acc_floor fl;
	struct wim_diag d = { 0 };
	static const char *bad[] = {
		"{\"schema\":\"wim-floor/2\",\"points\":[]}",
		"{\"schema\":\"wim-floor/"
		"1\",\"points\":[{\"vehicle\":\"car\",\"speed_kmh\":0,\"axle_rel\":[0.1],"
		"\"gross_rel\":0.1}]}",
		"{\"schema\":\"wim-floor/"
		"1\",\"points\":[{\"vehicle\":\"car\",\"speed_kmh\":10,\"gross_rel\":0.1}]}",
		"{\"schema\":",
	};
	for (size_t i = 0; i < WIM_ARRAY_SIZE(bad); i++) {
		assert_int_equal(wim_acc_floor_from_json(bad[i], strlen(bad[i]), &fl, &d), -EINVAL);
		assert_true(strstr(d.msg, "floor") != NULL);
	}
	/* no passages, no records: an empty report, not a failure */
	struct wim_acc_report *rep = calloc(1, sizeof(*rep));
	assert_int_equal(wim_acc_evaluate(NULL, 0, NULL, 0, &o, NULL, NULL, rep), 0);
	assert_int_equal(rep->overall.q[WIM_ACC_AXLE_INST].n, 0);
	assert_true(isnan(rep->overall.q[WIM_ACC_AXLE_INST].mean));
	assert_int_equal(rep->overall.cost[WIM_COST_GROSS].cls, -1);
	free(rep);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_normal_and_beta),	    cmocka_unit_test(test_student_t),
		cmocka_unit_test(test_cost_pi0_table),	    cmocka_unit_test(test_cost_worked_example),
		cmocka_unit_test(test_cost_class_values),   cmocka_unit_test(test_match_cases),
		cmocka_unit_test(test_evaluate_statistics), cmocka_unit_test(test_options_and_floor_errors),
		cmocka_unit_test(test_floor_payloads),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
