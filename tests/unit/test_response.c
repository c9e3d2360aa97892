/* test_response.c: the joint response model (wim/response.h): its impulse responses and its
 * response to inputs agree; least squares on synthetic hammer hits recovers a known model's
 * coefficients (exactly without noise, closely with it) and refuses hits at too few places;
 * the deconvolution recovers the lamella loads of a passage from the bearings through the
 * model, its misfit (over the window and over the crossing, and the band's) is far larger at
 * wrong places, the track search finds two tyres' half-track (also near the range's end), and
 * it refuses windows that are not a power of two; the response file's lines round-trip
 * and broken ones are refused with a message. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>
#include <errno.h>
#include <math.h>

#include "wim/response.h"
#include "wim/sim/rng.h"

#define RATE_HZ 5000.0

static const struct wim_resp_mode modes[] = {
	{ 98.2, 0.010 }, { 109.0, 0.017 }, { 277.3, 0.032 }, { 648.0, 0.060 }
};

/* a model of 6 bearings and 3 lamellae with coefficients of the rig joint's size: static gains
 * about 1/6 falling off with the power of s, numerators a few times that */
static void known_model(struct wim_response *r, uint64_t seed)
{
	assert_int_equal(wim_response_init(r, 6, 3, RATE_HZ, modes, 4), 0);
	struct wim_rng g;
	wim_rng_seed(&g, seed);
	int ni = wim_response_n_in(r), per = wim_response_per_input(r);
	for (int o = 0; o < 6; o++)
		for (int in = 0; in < ni; in++) {
			double scale = 1.0 / (1 + in % WIM_RESP_POWERS);
			double *b = r->coef + ((size_t)o * ni + in) * per;
			b[0] = scale * (0.1 + 0.1 * wim_rng_uniform(&g));
			for (int c = 1; c < per; c++)
				b[c] = scale * 20 * (wim_rng_uniform(&g) - 0.5);
		}
}

static void impulses_match_apply(void **state)
{
	struct wim_response r;
	known_model(&r, 1);
	int ni = wim_response_n_in(&r), n = 600;
	double *u = calloc((size_t)ni * n, sizeof(double)), *y = malloc(sizeof(double) * 6 * n),
	       *h = malloc(sizeof(double) * 6 * ni * n);
	wim_response_impulses(&r, n, h);
	/* a unit impulse on input 7 at sample 10 */
	u[7 * n + 10] = 1;
	wim_response_apply(&r, u, n, y);
	for (int o = 0; o < 6; o++)
		for (int i = 0; i < n; i++)
			assert_float_equal(y[o * n + i], i < 10 ? 0 : h[((size_t)o * ni + 7) * n + i - 10],
					   1e-12);
	/* the first sample: the static gain and every section's first state */
	double h0 = r.coef[0];
	for (int k = 0; k < 4; k++)
		h0 += WIM_RESP_SECTION_GAIN * r.coef[1 + 2 * k];
	assert_float_equal(h[0], h0, 1e-12);
	free(u);
	free(y);
	free(h);
	wim_response_free(&r);
	/* refused */
	struct wim_resp_mode bad = { 3000, 0.01 };
	assert_int_equal(wim_response_init(&r, 6, 3, RATE_HZ, &bad, 1), -EINVAL);
	assert_int_equal(wim_response_init(&r, 0, 3, RATE_HZ, modes, 4), -EINVAL);
}

/* one half-sine hit of force_n peak over ms milliseconds at sample 20 of n */
static void hit_force(double *f, int n, double force_n, double ms)
{
	int len = (int)(ms * 1e-3 * RATE_HZ + 0.5);
	for (int i = 0; i < n; i++)
		f[i] = i >= 20 && i < 20 + len ? force_n * sin(M_PI * (i - 20 + 0.5) / len) : 0;
}

/* the bearings' response to a hit: inputs f·s^e on the lamella, through the model */
static void hit_response(const struct wim_response *r, int lamella, double s, const double *f, int n,
			 double *u, double *y)
{
	int ni = wim_response_n_in(r);
	memset(u, 0, sizeof(double) * (size_t)ni * n);
	double se = 1;
	for (int e = 0; e < WIM_RESP_POWERS; e++, se *= s)
		for (int i = 0; i < n; i++)
			u[(size_t)(lamella * WIM_RESP_POWERS + e) * n + i] = f[i] * se;
	wim_response_apply(r, u, n, y);
}

static double fit_error(double noise_n, int hits_per_lamella, int *ret_rank)
{
	struct wim_response truth, est;
	known_model(&truth, 2);
	assert_int_equal(wim_response_init(&est, 6, 3, RATE_HZ, modes, 4), 0);
	struct wim_response_fit *fit = NULL;
	assert_int_equal(wim_response_fit_create(&est, &fit), 0);
	int ni = wim_response_n_in(&truth), n = 2000;
	double *u = malloc(sizeof(double) * (size_t)ni * n), *y = malloc(sizeof(double) * 6 * n),
	       *f = malloc(sizeof(double) * n);
	struct wim_rng g;
	wim_rng_seed(&g, 9);
	for (int j = 0; j < 3; j++)
		for (int h = 0; h < hits_per_lamella; h++) {
			double s = -0.4 + 0.8 * wim_rng_uniform(&g);
			hit_force(f, n, 20e3 * (0.7 + 0.6 * wim_rng_uniform(&g)), 0.5);
			hit_response(&truth, j, s, f, n, u, y);
			for (int i = 0; i < 6 * n; i++)
				y[i] += noise_n * wim_rng_normal(&g);
			assert_int_equal(wim_response_fit_add_hit(fit, j, s, f, n, y), 0);
		}
	int rank = 0;
	assert_int_equal(wim_response_fit_solve(fit, &est, &rank), 0);
	*ret_rank = rank;
	/* the error of the impulse responses at places across the segment (what a tyre there
	 * drives; single powers of s are not what the hits determine) over the signal's */
	int m = 1500;
	double *ht = malloc(sizeof(double) * 6 * ni * m), *he = malloc(sizeof(double) * 6 * ni * m), se = 0,
	       st = 0;
	wim_response_impulses(&truth, m, ht);
	wim_response_impulses(&est, m, he);
	for (int o = 0; o < 6; o++)
		for (int j = 0; j < 3; j++)
			for (int q = -4; q <= 4; q++)
				for (int i = 0; i < m; i++) {
					double a = 0, b = 0, sk = 1;
					for (int e = 0; e < WIM_RESP_POWERS; e++, sk *= 0.1 * q) {
						size_t at =
							((size_t)o * ni + j * WIM_RESP_POWERS + e) * m + i;
						a += sk * ht[at];
						b += sk * he[at];
					}
					se += (b - a) * (b - a);
					st += a * a;
				}
	free(ht);
	free(he);
	free(u);
	free(y);
	free(f);
	wim_response_fit_free(fit);
	wim_response_free(&truth);
	wim_response_free(&est);
	return sqrt(se / st);
}

static void fit_recovers_model(void **state)
{
	int rank = 0, per = 1 + 2 * 4;
	double e0 = fit_error(0, 12, &rank);
	fprintf(stderr, "noise-free hits: impulse responses at places within %.2e (rank %d)\n", e0, rank);
	assert_true(e0 < 1e-6);
	assert_int_equal(rank, 3 * WIM_RESP_POWERS * per);
	double e1 = fit_error(20, 40, &rank);
	fprintf(stderr, "20 N noise: impulse responses at places within %.2e\n", e1);
	assert_true(e1 < 0.01);
	assert_true(e1 > e0);
}

static void fit_refuses_too_few_places(void **state)
{
	struct wim_response r;
	known_model(&r, 3);
	struct wim_response_fit *fit = NULL;
	assert_int_equal(wim_response_fit_create(&r, &fit), 0);
	int n = 500;
	double *y = calloc(6 * (size_t)n, sizeof(double)), f[500];
	hit_force(f, n, 1e4, 0.5);
	for (int j = 0; j < 3; j++)
		for (int h = 0; h < 8; h++) /* four places on each lamella, twice */
			assert_int_equal(wim_response_fit_add_hit(fit, j, -0.3 + 0.2 * (h % 4), f, n, y), 0);
	assert_int_equal(wim_response_fit_solve(fit, &r, NULL), -EDOM);
	assert_int_equal(wim_response_fit_add_hit(fit, 3, 0, f, n, y), -EINVAL);
	assert_int_equal(wim_response_fit_add_hit(fit, 0, NAN, f, n, y), -EINVAL);
	assert_int_equal(wim_response_fit_add_hit(fit, 0, 0, f, 2, y), -EINVAL);
	wim_response_fit_free(fit);
	free(y);
	wim_response_free(&r);
}

/* a passage: one axle's tyres cross the three lamellae (0.3 m apart) at 30 m/s with a patch
 * of 0.2 m, the load rising slightly over the crossing; each lamella's load is the patch's
 * share on it */
static void passage_loads(double *p, int n, int c0, double v_mps, double load_n)
{
	for (int j = 0; j < 3; j++)
		for (int i = 0; i < n; i++) {
			double t = (i - c0) / RATE_HZ, x = v_mps * t - 0.3 * j, half = 0.1;
			double on = fabs(x) < half ? 0.5 * (1 + cos(M_PI * x / half)) : 0;
			p[(size_t)j * n + i] = load_n * on * (1 + 0.5 * t);
		}
}

/* the estimated loads' rms error over the axle's crossing (the window's middle), relative */
static double crossing_error(const double *est, const double *p, int n)
{
	double se = 0, sp = 0;
	for (int j = 0; j < 3; j++)
		for (int i = n / 2 - 200; i < n / 2 + 200; i++) {
			double e = est[(size_t)j * n + i] - p[(size_t)j * n + i];
			se += e * e;
			sp += p[(size_t)j * n + i] * p[(size_t)j * n + i];
		}
	return sqrt(se / sp);
}

static void deconv_recovers_loads(void **state)
{
	struct wim_response r;
	known_model(&r, 4);
	int n = 4096, ni = wim_response_n_in(&r);
	double mom[WIM_MAX_LAMELLAE][WIM_RESP_POWERS];
	/* two tyres at s = -0.35 and +0.25 with 55 % and 45 % of the load */
	for (int j = 0; j < 3; j++)
		for (int e = 0; e < WIM_RESP_POWERS; e++)
			mom[j][e] = 0.55 * pow(-0.35, e) + 0.45 * pow(0.25, e);
	double *p = malloc(sizeof(double) * 3 * n), *u = calloc((size_t)ni * n, sizeof(double)),
	       *y = malloc(sizeof(double) * 6 * n), *est = malloc(sizeof(double) * 3 * n);
	/* a previous axle 0.3 s earlier too, whose ringing is in the window */
	passage_loads(p, n, n / 2, 30, 50e3);
	double *p2 = malloc(sizeof(double) * 3 * n);
	passage_loads(p2, n, n / 2 - 1500, 30, 30e3);
	for (int i = 0; i < 3 * n; i++)
		p[i] += p2[i];
	for (int j = 0; j < 3; j++)
		for (int e = 0; e < WIM_RESP_POWERS; e++)
			for (int i = 0; i < n; i++)
				u[(size_t)(j * WIM_RESP_POWERS + e) * n + i] =
					p[(size_t)j * n + i] * mom[j][e];
	wim_response_apply(&r, u, n, y);
	struct wim_deconv *d = NULL, *d0 = NULL;
	assert_int_equal(wim_deconv_create(&r, 3000, 0.1, 0, &d), -EINVAL);
	assert_int_equal(wim_deconv_create(&r, n, -1, 0, &d), -EINVAL);
	assert_int_equal(wim_deconv_create(&r, n, 0, 0, &d0), 0);
	assert_int_equal(wim_deconv_create(&r, n, 0.1, 0, &d), 0);
	struct wim_rng g;
	wim_rng_seed(&g, 5);
	double *yn = malloc(sizeof(double) * 6 * n);
	for (int i = 0; i < 6 * n; i++) /* the load cells' noise */
		yn[i] = y[i] + 20 * wim_rng_normal(&g);
	/* unregularised on exact outputs: the loads exactly; regularised on noisy ones: closely,
	 * and closer than unregularised */
	double rel[3], misfits[3];
	for (int pass = 0; pass < 3; pass++) {
		double misfit = -1;
		assert_int_equal(wim_deconv_run(pass == 1 ? d : d0, (const double(*)[WIM_RESP_POWERS])mom,
						pass ? yn : y, est, &misfit),
				 0);
		misfits[pass] = misfit;
		rel[pass] = crossing_error(est, p, n);
	}
	fprintf(stderr,
		"deconvolution, loads over the crossing within (rms): %.2e exact, %.2e with 20 N noise and "
		"lambda 0.1, %.2e unregularised\n",
		rel[0], rel[1], rel[2]);
	assert_true(rel[0] < 1e-5);
	assert_true(rel[1] < 0.01);
	assert_true(rel[2] > rel[1]);
	/* wrong places explain the outputs worse */
	double wrong[WIM_MAX_LAMELLAE][WIM_RESP_POWERS], mw = 0;
	for (int j = 0; j < 3; j++)
		for (int e = 0; e < WIM_RESP_POWERS; e++)
			wrong[j][e] = 0.5 * pow(-0.1, e) + 0.5 * pow(0.45, e);
	struct wim_deconv *fresh = NULL; /* no misfit before a run */
	assert_int_equal(wim_deconv_create(&r, n, 0.1, 0, &fresh), 0);
	assert_true(isnan(wim_deconv_misfit(fresh, 0, n)));
	wim_deconv_free(fresh);
	assert_int_equal(wim_deconv_run(d, (const double(*)[WIM_RESP_POWERS])mom, yn, est, NULL), 0);
	/* over the axle's crossing only: the noise's (20 N on 6 × 400 samples) */
	double local = wim_deconv_misfit(d, n / 2 - 200, n / 2 + 200);
	assert_true(local > 0.5 * 6 * 400 * 400 && local < 1.1 * 6 * 400 * 400);
	assert_true(isnan(wim_deconv_misfit(d, 10, 5)) && isnan(wim_deconv_misfit(d, 0, n + 1)));
	assert_int_equal(wim_deconv_run(d, (const double(*)[WIM_RESP_POWERS])wrong, yn, est, &mw), 0);
	double local_wrong = wim_deconv_misfit(d, n / 2 - 200, n / 2 + 200);
	fprintf(stderr, "misfit over the crossing: %.3g at the places, %.3g at wrong places\n", local,
		local_wrong);
	assert_true(local_wrong > 10 * local);
	double sy = 0;
	for (int i = 0; i < 6 * n; i++)
		sy += y[i] * y[i];
	fprintf(stderr,
		"misfit over the signal: exact %.3g, noisy %.3g, noisy at wrong places %.3g (noise %.3g)\n",
		misfits[0] / sy, misfits[1] / sy, mw / sy, 6.0 * n * 400 / sy);
	/* what the window's loads cannot explain is its edges (the signal is not periodic in it):
	 * little; at wrong places far more */
	assert_true(misfits[0] >= 0 && misfits[0] < 1e-3 * sy);
	assert_true(mw > 10 * misfits[1]);
	/* the loads solved up to 800 Hz only: as close (the patch carries nothing there) */
	struct wim_deconv *dlow = NULL;
	assert_int_equal(wim_deconv_create(&r, n, 0.1, -1, &dlow), -EINVAL);
	assert_int_equal(wim_deconv_create(&r, n, 0.1, 800, &dlow), 0);
	assert_int_equal(wim_deconv_run(dlow, (const double(*)[WIM_RESP_POWERS])mom, yn, est, NULL), 0);
	double rel_low = crossing_error(est, p, n);
	fprintf(stderr, "deconvolution up to 800 Hz: loads over the crossing within %.2e\n", rel_low);
	assert_true(rel_low < 0.01);
	wim_deconv_free(dlow);
	wim_deconv_free(d0);
	free(yn);
	wim_deconv_free(d);
	free(p);
	free(p2);
	free(u);
	free(y);
	free(est);
	wim_response_free(&r);
}

static void file_round_trip(void **state)
{
	struct wim_response r, back;
	known_model(&r, 6);
	struct wim_response_info info = { .lane = 2,
					  .segment_length_m = 3.5,
					  .n_hits = 120,
					  .residual_rel = 0.0031 },
				 ib;
	char *line = wim_response_to_json(&r, &info);
	assert_non_null(line);
	struct wim_diag d = { 0 };
	assert_int_equal(wim_response_from_json(line, strlen(line), &back, &ib, &d), 0);
	assert_int_equal(ib.lane, 2);
	assert_float_equal(ib.segment_length_m, 3.5, 1e-12);
	assert_int_equal(ib.n_hits, 120);
	assert_int_equal(back.n_modes, 4);
	assert_int_equal(back.n_out, 6);
	size_t nc = (size_t)6 * wim_response_n_in(&r) * wim_response_per_input(&r);
	for (size_t i = 0; i < nc; i++)
		assert_float_equal(back.coef[i], r.coef[i], 1e-10 * fabs(r.coef[i]) + 1e-15);
	wim_response_free(&back);
	/* broken lines: a message, nothing allocated */
	static const char *bad[] = {
		"{\"schema\":\"wim-response/1\"",
		"{\"schema\":\"wim-truth/1\",\"modes\":[],\"coef\":[]}",
		"{\"schema\":\"wim-response/1\",\"lane\":1,\"rate_hz\":5000,\"segment_length_m\":3.5,"
		"\"n_bearings\":6,\"n_lamellae\":3,\"modes\":[],\"coef\":[1,2,3]}",
		"{\"schema\":\"wim-response/1\",\"lane\":1,\"rate_hz\":5000,\"segment_length_m\":3.5,"
		"\"n_bearings\":6,\"n_lamellae\":3,\"modes\":[{\"f_hz\":4000,\"zeta\":0.01}],\"coef\":[]}",
	};
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		memset(&d, 0, sizeof(d));
		assert_int_equal(wim_response_from_json(bad[i], strlen(bad[i]), &back, &ib, &d), -EINVAL);
		assert_true(d.msg[0] != 0);
		assert_null(back.coef);
	}
	free(line);
	wim_response_free(&r);
}

/* the track search on a passage of two tyres with equal halves at s_c ± half_s (3.5 m segment),
 * the loads solved up to f_max_hz: the half-track that explains the bearings best is theirs,
 * and the loads follow */
static void track_case(const struct wim_response *r, double s_c, double half_s, double f_max_hz)
{
	int n = 4096, ni = wim_response_n_in(r);
	double mom[WIM_MAX_LAMELLAE][WIM_RESP_POWERS];
	assert_int_equal(wim_deconv_two_tyres_moments(3, s_c - half_s, s_c + half_s, mom), 2);
	double *p = malloc(sizeof(double) * 3 * n), *u = calloc((size_t)ni * n, sizeof(double)),
	       *y = malloc(sizeof(double) * 6 * n), *est = malloc(sizeof(double) * 3 * n);
	passage_loads(p, n, n / 2, 30, 50e3);
	for (int j = 0; j < 3; j++)
		for (int e = 0; e < WIM_RESP_POWERS; e++)
			for (int i = 0; i < n; i++)
				u[(size_t)(j * WIM_RESP_POWERS + e) * n + i] =
					p[(size_t)j * n + i] * mom[j][e];
	wim_response_apply(r, u, n, y);
	struct wim_rng g;
	wim_rng_seed(&g, 8);
	for (int i = 0; i < 6 * n; i++)
		y[i] += 20 * wim_rng_normal(&g);
	struct wim_deconv *d = NULL;
	assert_int_equal(wim_deconv_create(r, n, 0.1, f_max_hz, &d), 0);
	wim_deconv_set_outputs(d, y);
	assert_true(isnan(wim_deconv_misfit_band(d, 0, n))); /* before a solve */
	double half = wim_deconv_track(d, s_c, 0.75 / 3.5, 1.10 / 3.5, 0.01 / 3.5, n / 2 - 200, n / 2 + 450,
				       est, NULL);
	fprintf(stderr, "track search at %.0f Hz: half-track %.4f (true %.4f), loads within %.2e\n", f_max_hz,
		half, half_s, crossing_error(est, p, n));
	assert_true(fabs(half - half_s) < 0.01 / 3.5);
	/* the loads as close as those solved at the tyres' places (up to 400 Hz the patch's pulse
	 * at 30 m/s is not all there: 1 % off the loads' own) */
	double *at_places = malloc(sizeof(double) * 3 * n);
	wim_deconv_solve(d, (const double(*)[WIM_RESP_POWERS])mom, at_places, NULL);
	double e_search = crossing_error(est, p, n), e_places = crossing_error(at_places, p, n);
	free(at_places);
	assert_true(e_places < 0.011);
	assert_true(e_search < 1.1 * e_places + 1e-3);
	/* the band's misfit over the crossing: the noise's at the tyres' places, far more 5 cm off */
	double at = wim_deconv_misfit_band(d, n / 2 - 200, n / 2 + 450);
	assert_int_equal(
		wim_deconv_two_tyres_moments(3, s_c - half_s - 0.05 / 3.5, s_c + half_s + 0.05 / 3.5, mom),
		2);
	wim_deconv_solve(d, (const double(*)[WIM_RESP_POWERS])mom, NULL, NULL);
	double off = wim_deconv_misfit_band(d, n / 2 - 200, n / 2 + 450);
	fprintf(stderr, "band misfit over the crossing: %.3g at the places, %.3g 5 cm off\n", at, off);
	assert_true(off > 3 * at);
	assert_true(isnan(wim_deconv_misfit_band(d, 10, 5)) && isnan(wim_deconv_misfit_band(d, 0, n + 1)));
	wim_deconv_free(d);
	free(p);
	free(u);
	free(y);
	free(est);
}

/* a 1.9 m track (the middle of the range searched), and a car's 1.56 m, 3 cm above the range's
 * lower end, where the least lies between the end and the grid's next point */
static void track_search(void **state)
{
	struct wim_response r;
	known_model(&r, 7);
	track_case(&r, 0.05, 0.27, 800);
	track_case(&r, -0.03, 0.78 / 3.5, 400);
	double mom[WIM_MAX_LAMELLAE][WIM_RESP_POWERS];
	/* a tyre beyond the segment's end does not count; none on it: the middle stands in */
	assert_int_equal(wim_deconv_two_tyres_moments(3, 0.3, 0.7, mom), 1);
	assert_float_equal(mom[2][1], 0.3, 1e-12);
	assert_int_equal(wim_deconv_two_tyres_moments(3, 0.6, 0.9, mom), 0);
	assert_float_equal(mom[0][0], 1, 1e-12);
	assert_float_equal(mom[0][1], 0, 1e-12);
	wim_response_free(&r);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(impulses_match_apply),
		cmocka_unit_test(fit_recovers_model),
		cmocka_unit_test(fit_refuses_too_few_places),
		cmocka_unit_test(deconv_recovers_loads),
		cmocka_unit_test(track_search),
		cmocka_unit_test(file_round_trip),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
