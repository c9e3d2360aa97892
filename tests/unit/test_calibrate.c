/* test_calibrate.c: ESPRIT recovers the frequencies and damping of noisy sums of damped
 * sinusoids, and over many decays that each hold some of the modes (one subspace); clustering finds a mode
 * across decays and ranks it; the factor fit recovers a known speed dependence and keeps a single factor
 * where there is none; the statistics match tabulated values; site files round-trip, override a configuration
 * and report file:line:col; loads files are read and records matched to their trucks; the heavy-vehicle term
 * (factor and kN over speed) is recovered from synthetic reference axles, applied with its speed held to the
 * calibrated range, and its configuration round-trips and is refused where implausible; the hammer
 * log round-trips through a JSON-lines file and a bad line is refused with its number. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>
#include <math.h>
#include <unistd.h>

#include "wim/calibrate.h"
#include "wim/classify.h"
#include "wim/config.h"
#include "wim/sim/rng.h"

#include "rig_channels.h"

#define RATE_HZ 5000.0

struct mode {
	double f_hz, zeta;
};

/* channels of free vibration: sum over modes of amp·e^{-ζω t}·cos(ω_d t + φ), plus noise */
static void synth(double *x, int n_ch, int n, const struct mode *m, int nm, double noise, uint64_t seed)
{
	struct wim_rng r;
	wim_rng_seed(&r, seed);
	for (int c = 0; c < n_ch; c++)
		for (int i = 0; i < n; i++)
			x[(size_t)c * n + i] = 0;
	for (int k = 0; k < nm; k++) {
		double w0 = 2 * M_PI * m[k].f_hz, s = m[k].zeta * w0,
		       wd = w0 * sqrt(1 - m[k].zeta * m[k].zeta);
		for (int c = 0; c < n_ch; c++) {
			double amp = (1.0 + c) * (k % 2 ? 0.6 : 1.4) * (1 + 0.3 * k), ph = 0.7 * k + 1.3 * c;
			for (int i = 0; i < n; i++) {
				double t = i / RATE_HZ;
				x[(size_t)c * n + i] += amp * exp(-s * t) * cos(wd * t + ph);
			}
		}
	}
	for (int c = 0; c < n_ch; c++)
		for (int i = 0; i < n; i++)
			x[(size_t)c * n + i] +=
				noise * wim_rng_normal(&r) + 0.05 * (c + 1); /* and an offset */
}

static const struct wim_pole *nearest(const struct wim_pole *p, int n, double f_hz)
{
	const struct wim_pole *best = NULL;
	for (int i = 0; i < n; i++)
		if (!best || fabs(p[i].f_hz - f_hz) < fabs(best->f_hz - f_hz))
			best = &p[i];
	return best;
}

static void esprit_recovers_modes(void **state)
{
	/* the rig's kind of ringing: bending, the bearing-sum mode, a mount mode, bar hub */
	static const struct mode m[] = {
		{ 98.2, 0.010 }, { 109.0, 0.017 }, { 145.0, 0.028 }, { 648.0, 0.060 }
	};
	enum { N_CH = 4, N = 1500 };
	double *x = malloc(sizeof(double) * N_CH * N);
	struct wim_pole p[32];
	for (uint64_t seed = 1; seed <= 5; seed++) {
		synth(x, N_CH, N, m, 4, 0.05, seed);
		int n = 0;
		assert_int_equal(wim_esprit(x, N_CH, N, 1 / RATE_HZ, 24, 0, p, 32, &n), 0);
		assert_true(n >= 4);
		for (int k = 0; k < 4; k++) {
			const struct wim_pole *q = nearest(p, n, m[k].f_hz);
			double ef = fabs(q->f_hz / m[k].f_hz - 1), ez = fabs(q->zeta / m[k].zeta - 1);
			if (ef > 0.005 || ez > 0.10)
				fprintf(stderr, "seed %llu mode %.1f Hz: got %.3f Hz zeta %.4f (%.4f)\n",
					(unsigned long long)seed, m[k].f_hz, q->f_hz, q->zeta, m[k].zeta);
			assert_true(ef < 0.005);
			assert_true(ez < 0.10);
			assert_true(q->energy[0] > 0 && q->energy[3] > q->energy[0]);
		}
	}
	/* too short for the order */
	int n = 0;
	assert_int_equal(wim_esprit(x, 1, 20, 1 / RATE_HZ, 24, 0, p, 32, &n), -EINVAL);
	free(x);
}

static void esprit_noise_free_is_exact(void **state)
{
	static const struct mode m[] = { { 109.0, 0.017 }, { 985.0, 0.051 } };
	enum { N = 800 };
	double *x = malloc(sizeof(double) * N);
	synth(x, 1, N, m, 2, 0.0, 1);
	struct wim_pole p[8];
	int n = 0;
	assert_int_equal(wim_esprit(x, 1, N, 1 / RATE_HZ, 5, 0, p, 8, &n), 0);
	assert_int_equal(n, 2);
	assert_float_equal(p[0].f_hz, 109.0, 1e-6);
	assert_float_equal(p[0].zeta, 0.017, 1e-8);
	assert_float_equal(p[1].f_hz, 985.0, 1e-5);
	assert_float_equal(p[1].zeta, 0.051, 1e-8);
	free(x);
}

static void esprit_acc_across_decays(void **state)
{
	/* hammer hits: each decay holds some of the modes only (a hit excites what its lamella and
	 * place drive), two of them 1.3 % apart; one subspace over all the decays finds them all,
	 * where a third of the decays or fewer have each */
	static const struct mode m[] = { { 98.2, 0.010 },  { 109.0, 0.017 }, { 119.5, 0.020 },
					 { 121.1, 0.021 }, { 277.3, 0.032 }, { 648.0, 0.060 } };
	enum { N = 1500, ROWS = 300, DECAYS = 24 };
	double *x = malloc(sizeof(double) * N);
	struct wim_esprit_acc *a = NULL;
	assert_int_equal(wim_esprit_acc_create(ROWS, &a), 0);
	for (int d = 0; d < DECAYS; d++) {
		struct mode sub[6];
		int ns = 0;
		for (int k = 0; k < 6; k++)
			if ((k + d) % 3 == 0)
				sub[ns++] = m[k];
		synth(x, 1, N, sub, ns, 0.05, 100 + (uint64_t)d);
		assert_int_equal(wim_esprit_acc_add(a, x, N), 0);
	}
	assert_int_equal(wim_esprit_acc_decays(a), DECAYS);
	struct wim_pole p[40];
	int n = 0;
	double ratio = 0;
	assert_int_equal(wim_esprit_acc_poles(a, 1 / RATE_HZ, 40, p, 40, &n, &ratio), 0);
	assert_true(ratio > 0 && ratio <= 1);
	for (int k = 0; k < 6; k++) {
		const struct wim_pole *q = nearest(p, n, m[k].f_hz);
		double ef = fabs(q->f_hz / m[k].f_hz - 1), ez = fabs(q->zeta / m[k].zeta - 1);
		if (ef > 0.005 || ez > 0.15)
			fprintf(stderr, "mode %.1f Hz: got %.3f Hz zeta %.4f (%.4f)\n", m[k].f_hz, q->f_hz,
				q->zeta, m[k].zeta);
		assert_true(ef < 0.005);
		assert_true(ez < 0.15);
	}
	/* the close pair is two poles */
	assert_true(nearest(p, n, m[2].f_hz) != nearest(p, n, m[3].f_hz));
	for (int i = 1; i < n; i++)
		assert_true(p[i].f_hz >= p[i - 1].f_hz);
	/* refused: a decay too short for the rows, a NaN, an order the rows cannot hold */
	assert_int_equal(wim_esprit_acc_add(a, x, ROWS), -EINVAL);
	x[7] = NAN;
	assert_int_equal(wim_esprit_acc_add(a, x, N), -EINVAL);
	assert_int_equal(wim_esprit_acc_decays(a), DECAYS);
	assert_int_equal(wim_esprit_acc_poles(a, 1 / RATE_HZ, ROWS, p, 40, &n, NULL), -EINVAL);
	wim_esprit_acc_free(a);
	assert_int_equal(wim_esprit_acc_create(2, &a), -EINVAL);
	free(x);
}

static void cluster_across_decays(void **state)
{
	struct wim_mode_estimate e[64];
	int n = 0;
	struct wim_rng r;
	wim_rng_seed(&r, 3);
	for (int d = 0; d < 10; d++) {
		e[n++] = (struct wim_mode_estimate){ 109.0 * (1 + 0.002 * wim_rng_normal(&r)), 0.017, 0.6,
						     0.2, d };
		if (d % 2 == 0) /* a weaker mode seen in half of them */
			e[n++] = (struct wim_mode_estimate){ 131.0 * (1 + 0.003 * wim_rng_normal(&r)), 0.025,
							     0.2, 0.7, d };
		/* noise poles scattered over the band */
		e[n++] = (struct wim_mode_estimate){ 200 + 70.0 * d, 0.2, 0.1, 0.1, d };
	}
	struct wim_mode_cluster c[8];
	int nc = 0;
	assert_int_equal(wim_mode_cluster(e, n, 10, 0.02, 3, c, 8, &nc), 0);
	assert_int_equal(nc, 2);
	assert_float_equal(c[0].f_hz, 109.0, 0.5);
	assert_int_equal(c[0].n_decays, 10);
	assert_float_equal(c[0].strength, 0.6, 1e-9);
	assert_float_equal(c[0].aux, 0.2, 1e-9);
	assert_true(c[0].f_sd_hz > 0 && c[0].f_sd_hz < 0.5);
	assert_float_equal(c[1].f_hz, 131.0, 0.8);
	assert_int_equal(c[1].n_decays, 5);
	assert_float_equal(c[1].strength, 0.1, 1e-9);
	assert_float_equal(c[1].aux, 0.35, 1e-9);
}

static void factor_fit_recovers_speed_dependence(void **state)
{
	struct wim_cal_obs o[60];
	struct wim_rng r;
	wim_rng_seed(&r, 9);
	static const double speeds[] = { 10, 30, 50, 70, 90 };
	int n = 0;
	for (int s = 0; s < 5; s++)
		for (int k = 0; k < 6; k++) {
			double v = speeds[s] * (1 + 0.02 * wim_rng_normal(&r));
			double truth = 1.04 - 0.0008 * (v - 50); /* 1.072 at 10 km/h, 1.008 at 90 */
			o[n++] = (struct wim_cal_obs){ v, truth * (1 + 0.006 * wim_rng_normal(&r)) };
		}
	struct wim_cal_fit f;
	assert_int_equal(wim_cal_fit_factor(o, n, NULL, &f), 0);
	assert_true(f.piecewise);
	assert_int_equal(f.n_bins, 5);
	assert_true(f.p_value < 1e-6);
	/* each bin within 4 standard errors of the truth (0.0026 for 6 passes), and the slope
	 * through the bins within 10 % */
	double sv = 0, sf = 0, svv = 0, svf = 0;
	for (int k = 0; k < 5; k++) {
		assert_int_equal(f.bin_n[k], 6);
		assert_float_equal(f.bin_factor[k], 1.04 - 0.0008 * (f.bin_speed_kmh[k] - 50), 0.0105);
		sv += f.bin_speed_kmh[k];
		sf += f.bin_factor[k];
		svv += f.bin_speed_kmh[k] * f.bin_speed_kmh[k];
		svf += f.bin_speed_kmh[k] * f.bin_factor[k];
	}
	double slope = (5 * svf - sv * sf) / (5 * svv - sv * sv);
	assert_float_equal(slope, -0.0008, 0.00008);
	struct wim_calibration_cfg cal;
	wim_calibration_defaults(&cal);
	wim_cal_fit_apply(&f, &cal);
	assert_int_equal(cal.n_points, 5);
	/* between the points the factor is interpolated, beyond them held */
	assert_float_equal(wim_calibration_factor(&cal, 40.0), 1.048, 0.006);
	assert_float_equal(wim_calibration_factor(&cal, 150.0), cal.factor_at[4], 1e-12);
	assert_float_equal(wim_calibration_factor(&cal, 1.0), cal.factor_at[0], 1e-12);

	/* no speed dependence: one factor */
	n = 0;
	for (int s = 0; s < 5; s++)
		for (int k = 0; k < 6; k++)
			o[n++] = (struct wim_cal_obs){ speeds[s], 0.97 * (1 + 0.006 * wim_rng_normal(&r)) };
	assert_int_equal(wim_cal_fit_factor(o, n, NULL, &f), 0);
	assert_false(f.piecewise);
	assert_float_equal(f.factor, 0.97, 0.003);
	wim_cal_fit_apply(&f, &cal);
	assert_int_equal(cal.n_points, 0);
	assert_float_equal(wim_calibration_factor(&cal, 70), f.factor, 1e-12);

	/* a bin with too few passes is merged into its neighbour */
	n = 0;
	for (int k = 0; k < 4; k++)
		o[n++] = (struct wim_cal_obs){ 30, 1.0 };
	for (int k = 0; k < 4; k++)
		o[n++] = (struct wim_cal_obs){ 80, 1.0 };
	o[n++] = (struct wim_cal_obs){ 95, 1.0 };
	assert_int_equal(wim_cal_fit_factor(o, n, NULL, &f), 0);
	assert_int_equal(f.n_bins, 2);
	assert_int_equal(f.bin_n[1], 5);
	assert_int_equal(wim_cal_fit_factor(o, 1, NULL, &f), -EINVAL);

	/* runs at 5 and at 10 km/h, measured within ±0.02 km/h: the 5 km/h bin's width (5 km/h)
	 * ends inside the 10 km/h cluster, the gap between the clusters ends the bin first */
	n = 0;
	for (int k = 0; k < 10; k++)
		o[n++] = (struct wim_cal_obs){ 5.0 + 0.004 * (k - 5), 1.00 };
	for (int k = 0; k < 10; k++)
		o[n++] = (struct wim_cal_obs){ 10.0 + 0.004 * (k - 5), 1.02 };
	assert_int_equal(wim_cal_fit_factor(o, n, NULL, &f), 0);
	assert_int_equal(f.n_bins, 2);
	assert_int_equal(f.bin_n[0], 10);
	assert_int_equal(f.bin_n[1], 10);
	assert_float_equal(f.bin_factor[1], 1.02, 1e-12);
}

static void statistics(void **state)
{
	/* tabulated critical values: F(2, 10) 5 % = 4.103, F(4, 25) 1 % = 4.177; t(10) 5 % = 2.228 */
	assert_float_equal(wim_f_sf(4.1028, 2, 10), 0.05, 2e-4);
	assert_float_equal(wim_f_sf(4.1774, 4, 25), 0.01, 1e-4);
	assert_float_equal(wim_t_sf2(2.2281, 10), 0.05, 1e-4);
	assert_float_equal(wim_betainc(2, 3, 0.4), 0.5248, 1e-4);
	assert_float_equal(wim_betainc(0.5, 0.5, 0.5), 0.5, 1e-12);
	double v[] = { 5, 1, 4, 2, 3 };
	assert_float_equal(wim_median_inplace(v, 5), 3, 0);
	assert_float_equal(wim_median_inplace(v, 4), 2.5, 0);
	double m, sd;
	wim_mean_sd(v, 5, &m, &sd);
	assert_float_equal(m, 3, 1e-12);
	assert_float_equal(sd, sqrt(2.5), 1e-12);
}

/* ---- site files ---- */

static const char site_text[] =
	"lanes:\n"
	"  - lane: 1\n"
	"    modes:\n"
	"      - {f_hz: 109.1, zeta: 0.017}\n"
	"      - {f_hz: 131.5, zeta: 0.025}\n"
	"    calibration:\n"
	"      id: \"SIM-L1-ref\"\n"
	"      date: \"2026-06-01\"\n"
	"      factor: 1.02\n"
	"      points:\n"
	"        - {speed_kmh: 10, factor: 1.03}\n"
	"        - {speed_kmh: 90, factor: 1.01}\n"
	"      speed_factor: 1.004\n"
	"      level_points:\n"
	"        - {speed_kmh: 70, factor: 0.9985}\n"
	"        - {speed_kmh: 90, factor: 0.9998}\n"
	"      min_speed_kmh: 9.5\n"
	"      max_speed_kmh: 91\n"
	"      max_load_kn: 106\n"
	"      residual_rel: 0.012\n"
	"      steer_target_kn: 63.8\n"
	"      heavy_offset: {factor: 0.986, kn_per_kmh: 0.0749, kn_per_kmh2: -0.000175}\n"
	"  - lane: 2\n"
	"    modes: [{f_hz: 108.7, zeta: 0.018}]\n"
	"history:\n"
	"  - {date: \"2026-06-01T05:00:00Z\", tool: \"wim-calibrate joint\", summary: \"a \\\"b\\\"\"}\n";

static void site_round_trip(void **state)
{
	struct wim_site *s = malloc(sizeof(*s)), *s2 = malloc(sizeof(*s2));
	struct wim_diag d = { 0 };
	char buf[1024];
	int r = wim_site_load_string("site.yaml", site_text, strlen(site_text), s, &d);
	if (r)
		fprintf(stderr, "%s\n", wim_diag_format(&d, buf, sizeof(buf)));
	assert_int_equal(r, 0);
	assert_int_equal(s->n_lanes, 2);
	assert_true(s->lanes[0].has_modes && s->lanes[0].has_calibration);
	assert_true(s->lanes[1].has_modes && !s->lanes[1].has_calibration);
	assert_int_equal(s->lanes[0].cal.n_points, 2);
	assert_string_equal(s->history[0].summary, "a \"b\"");
	char *y = wim_site_to_yaml(s);
	assert_non_null(y);
	r = wim_site_load_string("again.yaml", y, strlen(y), s2, &d);
	if (r)
		fprintf(stderr, "%s\n%s\n", wim_diag_format(&d, buf, sizeof(buf)), y);
	assert_int_equal(r, 0);
	assert_int_equal(s2->n_lanes, 2);
	assert_float_equal(s2->lanes[0].modes[1].f_hz, 131.5, 1e-9);
	assert_float_equal(s2->lanes[0].cal.factor_at[1], 1.01, 1e-9);
	assert_float_equal(s2->lanes[0].cal.steer_target_kn, 63.8, 1e-9);
	/* the centroid factor: its points, the single factor at its default, the rule */
	assert_int_equal(s2->lanes[0].cal.n_level_points, 2);
	assert_float_equal(s2->lanes[0].cal.level_factor, 1.0, 0);
	assert_float_equal(wim_level_factor(&s2->lanes[0].cal, 80), 0.99915, 1e-12);
	assert_float_equal(wim_level_factor(&s2->lanes[0].cal, 120), 0.9998, 1e-12);
	assert_float_equal(wim_level_factor(&s2->lanes[1].cal, 80), 1.0, 0);
	assert_string_equal(s2->lanes[0].cal.id, "SIM-L1-ref");
	assert_true(s2->lanes[0].cal.has_heavy);
	assert_float_equal(s2->lanes[0].cal.heavy_factor, 0.986, 1e-9);
	assert_float_equal(s2->lanes[0].cal.heavy_kn_per_kmh, 0.0749, 1e-9);
	assert_float_equal(s2->lanes[0].cal.heavy_kn_per_kmh2, -0.000175, 1e-12);
	assert_false(s2->lanes[1].has_calibration);
	assert_int_equal(s2->n_history, 1);
	assert_string_equal(s2->history[0].summary, "a \"b\"");
	free(y);
	/* history is bounded: the oldest entries go */
	for (int i = 0; i < WIM_SITE_MAX_HISTORY + 5; i++) {
		char sum[32];
		snprintf(sum, sizeof(sum), "entry %d", i);
		wim_site_add_history(s2, "2026-06-02", "test", sum);
	}
	assert_int_equal(s2->n_history, WIM_SITE_MAX_HISTORY);
	assert_string_equal(s2->history[WIM_SITE_MAX_HISTORY - 1].summary, "entry 132");
	free(s);
	free(s2);
}

static void site_errors(void **state)
{
	static const struct {
		const char *text;
		int line, column;
		const char *what;
	} cases[] = {
		{ "lanes:\n  - lane: 1\n    modes: [{f_hz: 0.5, zeta: 0.01}]\n", 3, 20, "out of range" },
		{ "lanes:\n  - lane: 1\n    calibration: {factor: 9}\n", 3, 27, "out of range" },
		{ "lanes:\n  - lane: 1\n  - lane: 1\n", 3, 11, "listed twice" },
		{ "lanes:\n  - lane: 1\n    calibration:\n      points:\n        - {speed_kmh: 50, factor: "
		  "1}\n"
		  "        - {speed_kmh: 30, factor: 1}\n",
		  6, 11, "ascending" },
		{ "lanes:\n  - lane: 1\n    calibration:\n      level_points:\n        - {speed_kmh: 90, "
		  "factor: "
		  "1}\n"
		  "        - {speed_kmh: 70, factor: 1}\n",
		  6, 11, "level_points must have ascending" },
		{ "lanes:\n  - lane: 1\n    calibration: {level_factor: 3}\n", 3, 33, "out of range" },
		{ "lanes:\n  - lane: 1\n    colibration: {}\n", 3, 5, "unknown key" },
		{ "history:\n  - {date: yesterday, tool: x}\n", 2, 12, "ISO 8601" },
		{ "lanes:\n  - lane: 1\n    calibration:\n      heavy_offset: {factor: 3}\n", 4, 30,
		  "out of range" },
		{ "lanes:\n  - lane: 1\n    calibration:\n      heavy_offset: {kn_per_kmh: 0.5}\n", 4, 21,
		  "at most 30 kN" },
		{ "lanes:\n  - lane: 1\n    calibration:\n      heavy_offset: {kn: 1}\n", 4, 22,
		  "unknown key" },
	};
	struct wim_site *s = malloc(sizeof(*s));
	for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		struct wim_diag d = { 0 };
		int r = wim_site_load_string("s.yaml", cases[i].text, strlen(cases[i].text), s, &d);
		if (r != -EINVAL || d.line != cases[i].line || d.column != cases[i].column ||
		    !strstr(d.msg, cases[i].what))
			fprintf(stderr, "case %zu: %d %d:%d %s\n", i, r, d.line, d.column, d.msg);
		assert_int_equal(r, -EINVAL);
		assert_string_equal(d.file, "s.yaml");
		assert_int_equal(d.line, cases[i].line);
		assert_int_equal(d.column, cases[i].column);
		assert_non_null(strstr(d.msg, cases[i].what));
	}
	free(s);
}

static void write_file(const char *path, const char *text)
{
	FILE *f = fopen(path, "w");
	assert_non_null(f);
	fputs(text, f);
	fclose(f);
}

static void site_overrides_config(void **state)
{
	char dir[] = "/tmp/test_calibrate.XXXXXX";
	assert_non_null(mkdtemp(dir));
	char cfg_path[128], site_path[128];
	snprintf(cfg_path, sizeof(cfg_path), "%s/wimd.yaml", dir);
	snprintf(site_path, sizeof(site_path), "%s/site.yaml", dir);
	write_file(cfg_path, "station: {id: T-1}\n"
			     "site_file: site.yaml\n"
			     "lanes:\n"
			     "  - lane: 1\n"
			     "    modes: [{f_hz: 100, zeta: 0.03}]\n"
			     "    calibration: {factor: 1.2, steer_target_kn: 60}\n" LANE_CHANNELS(
				     1) "  - lane: 2\n"
					"    joint: {segment_y0_m: 3.75}\n"
					"    calibration: {factor: 1.1}\n" LANE_CHANNELS(2));
	struct wim_config *c = malloc(sizeof(*c));
	struct wim_diag d = { 0 };
	char buf[1024];
	/* the site file is named but missing: wim_config_load refuses, the base load does not */
	assert_int_equal(wim_config_load(cfg_path, c, &d), -EINVAL);
	assert_int_equal(d.line, 2);
	assert_int_equal(d.column, 12);
	assert_non_null(strstr(d.msg, "site_file"));
	assert_int_equal(wim_config_load_base(cfg_path, c, &d), 0);
	assert_string_equal(c->site_file, site_path);
	write_file(site_path, site_text);
	int r = wim_config_load(cfg_path, c, &d);
	if (r)
		fprintf(stderr, "%s\n", wim_diag_format(&d, buf, sizeof(buf)));
	assert_int_equal(r, 0);
	const struct wim_lane_cfg *l1 = wim_config_lane(c, 1), *l2 = wim_config_lane(c, 2);
	assert_int_equal(l1->n_modes, 2);
	assert_float_equal(l1->modes[0].f_hz, 109.1, 1e-9);
	assert_float_equal(l1->cal.factor, 1.02, 1e-9);
	assert_int_equal(l1->cal.n_points, 2);
	assert_string_equal(l1->cal.id, "SIM-L1-ref");
	/* lane 2: modes from the site, its own calibration kept */
	assert_int_equal(l2->n_modes, 1);
	assert_float_equal(l2->cal.factor, 1.1, 1e-9);
	/* a site lane that is not configured: the site file's position */
	write_file(site_path, "lanes:\n  - lane: 1\n  - lane: 3\n    modes: []\n");
	assert_int_equal(wim_config_load(cfg_path, c, &d), -EINVAL);
	assert_string_equal(d.file, site_path);
	assert_int_equal(d.line, 3);
	assert_int_equal(d.column, 5);
	assert_non_null(strstr(d.msg, "lane 3 is not configured"));
	/* an error inside the site file */
	write_file(site_path, "lanes:\n  - lane: 1\n    modes: [{f_hz: 109}]\n");
	assert_int_equal(wim_config_load(cfg_path, c, &d), -EINVAL);
	assert_string_equal(d.file, site_path);
	assert_int_equal(d.line, 3);
	unlink(site_path);
	unlink(cfg_path);
	rmdir(dir);
	free(c);
}

/* ---- reference trucks ---- */

static void loads_and_matching(void **state)
{
	char path[] = "/tmp/test_calibrate_loads.XXXXXX";
	int fd = mkstemp(path);
	assert_true(fd >= 0);
	close(fd);
	write_file(path,
		   "trucks:\n"
		   "  - {name: ref_truck3, axles: 3, spacings_m: [3.9, 1.35], axle_loads_kn: [73.4, 91.2, "
		   "90.4], gross_kn: 255.0}\n"
		   "  - {name: ref_semi5, axles: 5, spacings_m: [3.6, 6.4, 1.1, 1.1], axle_loads_kn: [55, "
		   "106, 78, 78, 78], gross_kn: 395}\n");
	struct wim_ref_truck t[4];
	int n = 0;
	struct wim_diag d = { 0 };
	assert_int_equal(wim_ref_trucks_load(path, t, 4, &n, &d), 0);
	assert_int_equal(n, 2);
	assert_string_equal(t[1].name, "ref_semi5");
	assert_float_equal(t[1].spacing_m[1], 6.4, 1e-12);
	struct wim_vehicle_record r;
	memset(&r, 0, sizeof(r));
	r.n_axles = 3;
	r.axles[1].spacing_m = 3.85;
	r.axles[2].spacing_m = 1.40;
	assert_int_equal(wim_ref_truck_match(t, n, &r, 0.10), 0);
	r.axles[2].spacing_m = 1.60; /* 18.5 % off */
	assert_int_equal(wim_ref_truck_match(t, n, &r, 0.10), -1);
	r.n_axles = 2;
	assert_int_equal(wim_ref_truck_match(t, n, &r, 0.10), -1);
	/* one truck weighed at two loads: the nearer gross weight decides, the geometry first */
	write_file(path, "trucks:\n"
			 "  - {name: full, axles: 3, spacings_m: [3.9, 1.35], axle_loads_kn: [73.4, 91.2, "
			 "90.4], gross_kn: 255.0}\n"
			 "  - {name: part, axles: 3, spacings_m: [3.9, 1.35], axle_loads_kn: [62.0, 59.4, "
			 "45.3], gross_kn: 166.7}\n"
			 "  - {name: other, axles: 3, spacings_m: [3.5, 1.35], axle_loads_kn: [60, 55, 52], "
			 "gross_kn: 167}\n");
	assert_int_equal(wim_ref_trucks_load(path, t, 4, &n, &d), 0);
	r.n_axles = 3;
	r.axles[1].spacing_m = 3.88;
	r.axles[2].spacing_m = 1.36;
	r.gvw_kn = 178; /* 7 % heavy: still the part-loaded truck, not the full one */
	assert_int_equal(wim_ref_truck_match(t, n, &r, 0.15), 1);
	r.gvw_kn = 240;
	assert_int_equal(wim_ref_truck_match(t, n, &r, 0.15), 0);
	r.axles[1].spacing_m = 3.52; /* the other geometry, whatever the weight */
	assert_int_equal(wim_ref_truck_match(t, n, &r, 0.15), 2);
	/* a gross weight that is not the sum, at its position */
	write_file(path, "trucks:\n  - {name: a, axles: 2, spacings_m: [4], axle_loads_kn: [50, 60], "
			 "gross_kn: 120}\n");
	assert_int_equal(wim_ref_trucks_load(path, t, 4, &n, &d), -EINVAL);
	assert_int_equal(d.line, 2);
	assert_non_null(strstr(d.msg, "not the sum"));
	write_file(path, "trucks:\n  - {name: a, axles: 3, spacings_m: [4], axle_loads_kn: [50, 60, 1], "
			 "gross_kn: 111}\n");
	assert_int_equal(wim_ref_trucks_load(path, t, 4, &n, &d), -EINVAL);
	assert_int_equal(d.line, 2);
	unlink(path);
}

/* ---- heavy-vehicle term ---- */

/* Reference axles of 30-110 kN at 10-130 km/h with a known term: recovered exactly without
 * noise, and within what 1 kN of scatter on 280 axles allows with it. */
/* 280 reference axles: 10-132 km/h in steps of 20 (five passes 0.5 km/h apart), eight axles of
 * 30-115 kN each, static = (f + f1·v)·measured + c1·v + c2·v² + noise_kn · N(0, 1) */
static int heavy_obs(struct wim_heavy_obs *o, double f, double f1, double c1, double c2, double noise_kn,
		     struct wim_rng *r)
{
	int n = 0;
	for (int v = 10; v <= 130; v += 20)
		for (int rep = 0; rep < 5; rep++)
			for (int a = 0; a < 8; a++) {
				double m = 30 + 10 * a + 3 * rep, sp = v + 0.5 * rep;
				double st = (f + f1 * sp) * m + c1 * sp + c2 * sp * sp;
				o[n++] = (struct wim_heavy_obs){ sp, m, st + noise_kn * wim_rng_normal(r) };
			}
	return n;
}

static void heavy_fit_recovers_term(void **state)
{
	const double f = 0.986, c1 = 0.0749, c2 = -0.000175;
	struct wim_heavy_obs o[280];
	for (int pass = 0; pass < 2; pass++) {
		struct wim_rng r;
		wim_rng_seed(&r, 42);
		int n = heavy_obs(o, f, 0, c1, c2, pass, &r);
		assert_int_equal(n, 280);
		struct wim_heavy_fit h;
		assert_int_equal(wim_cal_fit_heavy(o, n, false, &h), 0);
		assert_false(h.factor_over_speed);
		assert_float_equal(h.p_factor_speed, 1.0, 1e-12);
		assert_float_equal(h.factor_per_kmh, 0, 1e-12);
		/* axles at several loads allow the factor's slope, but the data have none */
		struct wim_heavy_fit h2;
		assert_int_equal(wim_cal_fit_heavy(o, n, true, &h2), 0);
		assert_false(h2.factor_over_speed);
		assert_float_equal(h2.factor, h.factor, 1e-9);
		printf("# noise %d kN: f %.5f c1 %.5f c2 %.7f, resid %.3f kN\n", pass, h.factor, h.kn_per_kmh,
		       h.kn_per_kmh2, h.resid_sd_kn);
		double tol = pass ? 1 : 1e-6;
		assert_float_equal(h.factor, f, 0.01 * tol);
		assert_float_equal(h.kn_per_kmh, c1, 0.02 * tol);
		assert_float_equal(h.kn_per_kmh2, c2, 0.00015 * tol);
		/* the offset at 100 km/h (5.74 kN) within 0.5 kN */
		assert_float_equal(h.kn_per_kmh * 100 + h.kn_per_kmh2 * 1e4, c1 * 100 + c2 * 1e4, 0.5 * tol);
		assert_float_equal(h.resid_sd_kn, pass ? 1.0 : 0.0, 0.15);
		assert_float_equal(h.min_speed_kmh, 10, 1e-9);
		assert_float_equal(h.max_speed_kmh, 132, 1e-9);
	}
	/* no shape over speed in passes at one speed; too few axles */
	for (int i = 0; i < 20; i++)
		o[i].speed_kmh = 80 + 0.5 * i;
	struct wim_heavy_fit h;
	assert_int_equal(wim_cal_fit_heavy(o, 20, false, &h), -EDOM);
	assert_int_equal(wim_cal_fit_heavy(o, 4, false, &h), -EINVAL);
}

/* A factor that falls with speed (the lamellae deflecting more under the tyre at speed), on
 * axles of 30-110 kN with 1 kN of scatter: found with two loads, held constant without. */
static void heavy_fit_factor_over_speed(void **state)
{
	const double f = 0.995, f1 = -0.0004, c1 = 0.086, c2 = -0.00014;
	struct wim_heavy_obs o[280];
	struct wim_rng r;
	wim_rng_seed(&r, 7);
	int n = heavy_obs(o, f, f1, c1, c2, 1.0, &r);
	struct wim_heavy_fit h;
	assert_int_equal(wim_cal_fit_heavy(o, n, true, &h), 0);
	printf("# slope: f %.5f f1 %.7f c1 %.5f c2 %.7f p %.2g\n", h.factor, h.factor_per_kmh, h.kn_per_kmh,
	       h.kn_per_kmh2, h.p_factor_speed);
	assert_true(h.factor_over_speed);
	assert_true(h.p_factor_speed < 1e-6);
	assert_float_equal(h.factor_per_kmh, f1, 0.0001);
	assert_float_equal(h.factor, f, 0.006);
	assert_float_equal(h.resid_sd_kn, 1.0, 0.15);
	/* 80 kN at 100 km/h: the model's load within 0.3 kN */
	double want = (f + f1 * 100) * 80 + c1 * 100 + c2 * 1e4;
	assert_float_equal((h.factor + h.factor_per_kmh * 100) * 80 + h.kn_per_kmh * 100 +
				   h.kn_per_kmh2 * 1e4,
			   want, 0.3);
	/* one load: the slope is not tried, the factor is held constant */
	assert_int_equal(wim_cal_fit_heavy(o, n, false, &h), 0);
	assert_false(h.factor_over_speed);
	assert_float_equal(h.factor_per_kmh, 0, 1e-12);
	/* applied: the factor at the axle's speed, held beyond the range like the offset */
	struct wim_calibration_cfg c;
	wim_calibration_defaults(&c);
	c.min_speed_kmh = 10;
	c.max_speed_kmh = 130;
	c.has_heavy = true;
	c.heavy_factor = f;
	c.heavy_factor_per_kmh = f1;
	c.heavy_kn_per_kmh = c1;
	c.heavy_kn_per_kmh2 = c2;
	assert_float_equal(wim_heavy_load_kn(&c, 80, 100), want, 1e-9);
	assert_float_equal(wim_heavy_load_kn(&c, 80, 160), wim_heavy_load_kn(&c, 80, 130), 1e-12);
	/* the factor's extreme over the range, as a ratio to 1: 0.991 at 10 km/h, 0.943 at 130 */
	double at;
	assert_float_equal(wim_heavy_factor_extreme(&c, &at), f + f1 * 130, 1e-12);
	assert_float_equal(at, 130, 1e-12);
	/* 0.7 at 10 km/h is nearer 1 as a ratio than 1.9 at 130; a factor at or below 0 is farthest */
	c.heavy_factor = 0.6;
	c.heavy_factor_per_kmh = 0.01;
	assert_float_equal(wim_heavy_factor_extreme(&c, &at), 1.9, 1e-12);
	assert_float_equal(at, 130, 1e-12);
	c.heavy_factor_per_kmh = -0.01;
	assert_true(wim_heavy_factor_extreme(&c, NULL) <= 0);
}

static void heavy_term_applied(void **state)
{
	struct wim_calibration_cfg c;
	wim_calibration_defaults(&c);
	c.factor = 1.05;
	c.min_speed_kmh = 10;
	c.max_speed_kmh = 130;
	/* without the term: the factor */
	assert_float_equal(wim_heavy_offset_kn(&c, 100), 0, 1e-12);
	assert_float_equal(wim_heavy_load_kn(&c, 80, 100), 84, 1e-9);
	c.has_heavy = true;
	c.heavy_factor = 0.99;
	c.heavy_kn_per_kmh = 0.08;
	c.heavy_kn_per_kmh2 = -0.0002;
	assert_float_equal(wim_heavy_load_kn(&c, 80, 100), 0.99 * 80 + 8 - 2, 1e-9);
	/* held beyond the calibrated range */
	assert_float_equal(wim_heavy_offset_kn(&c, 160), wim_heavy_offset_kn(&c, 130), 1e-12);
	assert_float_equal(wim_heavy_offset_kn(&c, 3), 0.08 * 10 - 0.0002 * 100, 1e-12);
	/* the largest offset within the range: the vertex (200 km/h) is beyond it, so at 130 km/h;
	 * with c2 -0.0008 over 10-90 km/h at the vertex, 50 km/h (2 kN against 0.72 kN at the ends) */
	double at;
	assert_float_equal(wim_heavy_offset_max_kn(&c, &at), 0.08 * 130 - 0.0002 * 130 * 130, 1e-9);
	assert_float_equal(at, 130, 1e-12);
	c.heavy_kn_per_kmh2 = -0.0008;
	c.max_speed_kmh = 90;
	assert_float_equal(wim_heavy_offset_max_kn(&c, &at), 2.0, 1e-9);
	assert_float_equal(at, 50, 1e-9);
	c.heavy_kn_per_kmh2 = -0.0002;
	c.max_speed_kmh = 130;
	assert_true(wim_class_is_heavy("Sattel-Kfz") && wim_class_is_heavy("Lkw") &&
		    wim_class_is_heavy("LkwA") && wim_class_is_heavy("Bus"));
	assert_false(wim_class_is_heavy("Pkw") || wim_class_is_heavy("Lfw") || wim_class_is_heavy("PkwA") ||
		     wim_class_is_heavy(""));
}

/* the hammer log's lines round-trip through a JSON-lines file (wim_jsonl_read: blank lines
 * skipped, a bad line refused with its number), and the hit's force is its half-sine */
static int parse_hit(const char *line, size_t len, void *elem, struct wim_diag *d)
{
	return wim_hammer_from_json(line, len, elem, d);
}

static void hammer_log_file(void **state)
{
	struct wim_hammer_hit h[2] = {
		{ .t_ns = INT64_C(1780000000000000000),
		  .lane = 1,
		  .lamella = 2,
		  .y_m = 1.25,
		  .force_kn = 20,
		  .duration_ms = 0.5 },
		{ .t_ns = INT64_C(1780000001000000000),
		  .lane = 2,
		  .lamella = 3,
		  .y_m = 3.5,
		  .force_kn = 18.5,
		  .duration_ms = 1 },
	};
	char path[] = "/tmp/wim-test-hammer-XXXXXX";
	int fd = mkstemp(path);
	assert_true(fd >= 0);
	FILE *f = fdopen(fd, "w");
	for (int i = 0; i < 2; i++) {
		char *j = wim_hammer_to_json(&h[i]);
		assert_non_null(j);
		fprintf(f, "%s\n\n", j);
		free(j);
	}
	fclose(f);
	struct wim_hammer_hit *got = NULL;
	int n = 0;
	struct wim_diag d = { 0 };
	assert_int_equal(wim_jsonl_read(path, sizeof(*got), parse_hit, (void **)&got, &n, &d), 0);
	assert_int_equal(n, 2);
	for (int i = 0; i < 2; i++) {
		assert_true(got[i].t_ns == h[i].t_ns);
		assert_int_equal(got[i].lane, h[i].lane);
		assert_int_equal(got[i].lamella, h[i].lamella);
		assert_float_equal(got[i].y_m, h[i].y_m, 1e-9);
		assert_float_equal(got[i].force_kn, h[i].force_kn, 1e-9);
		assert_float_equal(got[i].duration_ms, h[i].duration_ms, 1e-9);
	}
	free(got);
	/* a hit on lamella 9 on the file's fifth line */
	f = fopen(path, "a");
	fprintf(f, "{\"schema\":\"wim-hammer/1\",\"t_ns\":1,\"lane\":1,\"lamella\":9,\"y_m\":1,"
		   "\"force_kn\":20,\"duration_ms\":0.5}\n");
	fclose(f);
	got = NULL;
	assert_int_equal(wim_jsonl_read(path, sizeof(*got), parse_hit, (void **)&got, &n, &d), -EINVAL);
	assert_null(got);
	assert_int_equal(d.line, 5);
	assert_string_equal(d.file, path);
	assert_non_null(strstr(d.msg, "implausible hit"));
	unlink(path);
	assert_true(wim_jsonl_read(path, sizeof(*got), parse_hit, (void **)&got, &n, &d) == -ENOENT);
	/* the force: a half-sine of the hit's duration from its time, zero outside */
	double force[8];
	wim_hammer_force(&h[0], h[0].t_ns - 200000, 4000, force, 8); /* 0.25 ms a sample */
	assert_float_equal(force[0], 0, 1e-12); /* 0.2 ms before the hit */
	assert_float_equal(force[1], 20 * sin(M_PI * 0.05 / 0.5), 1e-9);
	assert_float_equal(force[2], 20 * sin(M_PI * 0.3 / 0.5), 1e-9);
	for (int i = 3; i < 8; i++) /* 0.55 ms on: over */
		assert_float_equal(force[i], 0, 1e-12);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(esprit_recovers_modes),
		cmocka_unit_test(esprit_noise_free_is_exact),
		cmocka_unit_test(esprit_acc_across_decays),
		cmocka_unit_test(cluster_across_decays),
		cmocka_unit_test(hammer_log_file),
		cmocka_unit_test(factor_fit_recovers_speed_dependence),
		cmocka_unit_test(statistics),
		cmocka_unit_test(site_round_trip),
		cmocka_unit_test(site_errors),
		cmocka_unit_test(site_overrides_config),
		cmocka_unit_test(loads_and_matching),
		cmocka_unit_test(heavy_fit_recovers_term),
		cmocka_unit_test(heavy_fit_factor_over_speed),
		cmocka_unit_test(heavy_term_applied),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
