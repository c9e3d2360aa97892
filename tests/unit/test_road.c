/* test_road.c: synthesised ISO 8608 profiles have the PSD, left/right correlation and input
 * modes they claim; K1 against tables; the envelope filter and the YAML reader. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include <complex.h>
#include <fftw3.h>
#include <math.h>
#include <stdlib.h>

#include "wim/sim/road.h"

/* profiles of exactly N points are one period of the synthesis: the periodogram is exact */
#define TEST_N 16384
#define TEST_DX 0.05
#define TEST_LEN ((TEST_N - 1) * TEST_DX)
#define TEST_TRACK 1.8

static void k1_table(void **state)
{
	/* K1(x), A&S Table 9.8 (and the integral ∫ e^{-x cosh t} cosh t dt) */
	static const double tab[][2] = {
		{ 0.1, 9.853844780871269 },	  { 0.5, 1.6564411200034135 },	{ 1.0, 0.6019072301972604 },
		{ 2.0, 0.13986588181652534 },	  { 3.0, 0.04015643112819433 }, { 5.0, 0.004044613445452177 },
		{ 10.0, 1.8648773453825504e-05 },
	};
	for (size_t i = 0; i < WIM_ARRAY_SIZE(tab); i++) {
		double k = wim_bessel_k1(tab[i][0]);
		assert_true(fabs(k / tab[i][1] - 1.0) < 1e-6);
	}
	/* both branches meet at x = 2 */
	assert_true(fabs(wim_bessel_k1(2.0 - 1e-9) / wim_bessel_k1(2.0 + 1e-9) - 1.0) < 1e-6);
}

static void class_letters(void **state)
{
	static const double gd_e6[] = { 16, 64, 256, 1024, 4096, 16384, 65536, 262144 };
	for (int i = 0; i < 8; i++) {
		double gd = 0;
		assert_int_equal(wim_iso8608_class_gd((char)('A' + i), &gd), 0);
		assert_true(fabs(gd / (gd_e6[i] * 1e-6) - 1.0) < 1e-12);
	}
	double gd = -1;
	assert_int_equal(wim_iso8608_class_gd('I', &gd), -EINVAL);
	assert_int_equal(wim_iso8608_class_gd('@', &gd), -EINVAL);
	assert_true(gd == -1);

	struct wim_road_params p;
	wim_road_params_default(&p);
	assert_int_equal(wim_iso8608_class_gd('B', &p.gd_n0_m3), 0);
	assert_true(fabs(wim_road_psd(&p, 0.1) - 64e-6) < 1e-18);
	assert_true(fabs(wim_road_psd(&p, 0.2) - 16e-6) < 1e-18); /* w = 2: a quarter per octave */
	assert_true(wim_road_psd(&p, 0.005) == 0.0); /* outside the band */
	assert_true(wim_road_psd(&p, 3.0) == 0.0);
}

static void gen(const struct wim_road_params *p, uint64_t seed, struct wim_road_profile *r)
{
	assert_int_equal(wim_road_generate(p, TEST_TRACK, 0.0, TEST_LEN, 0.5 * TEST_LEN, seed, r), 0);
	assert_int_equal(r->n, TEST_N);
}

/* One-sided periodogram of z (N points): G(m Δn) = 2 |Z_m|^2 dx / N. */
static void periodogram(const double *z, double *ret_g)
{
	double *in = fftw_alloc_real(TEST_N);
	fftw_complex *out = fftw_alloc_complex(TEST_N / 2 + 1);
	assert_non_null(in);
	assert_non_null(out);
	fftw_plan plan = fftw_plan_dft_r2c_1d(TEST_N, in, out, FFTW_ESTIMATE);
	memcpy(in, z, sizeof(double) * TEST_N);
	fftw_execute(plan);
	for (int m = 0; m <= TEST_N / 2; m++) {
		double complex c = out[m]; /* fftw_complex is C99 complex after complex.h */
		ret_g[m] = 2.0 * creal(c * conj(c)) * TEST_DX / TEST_N;
	}
	fftw_destroy_plan(plan);
	fftw_free(in);
	fftw_free(out);
}

static void psd_octaves(void **state)
{
	struct wim_road_params p;
	wim_road_params_default(&p);
	assert_int_equal(wim_iso8608_class_gd('B', &p.gd_n0_m3), 0);
	const int seeds = 6;
	double *g = malloc(sizeof(double) * (TEST_N / 2 + 1));
	double *acc = calloc(TEST_N / 2 + 1, sizeof(double));
	assert_non_null(g);
	assert_non_null(acc);
	for (int s = 0; s < seeds; s++) {
		struct wim_road_profile r;
		gen(&p, 1000 + s, &r);
		for (int side = 0; side < 2; side++) {
			periodogram(r.z[side], g);
			for (int m = 0; m <= TEST_N / 2; m++)
				acc[m] += g[m] / (2 * seeds);
		}
		wim_road_profile_free(&r);
	}
	double dn = 1.0 / (TEST_N * TEST_DX);
	int bands = 0;
	for (double lo = p.n_min_cyc_m; lo * 2 <= p.n_max_cyc_m; lo *= 2, bands++) {
		double meas = 0, want = 0;
		int cnt = 0;
		for (int m = 1; m < TEST_N / 2; m++) {
			double n = m * dn;
			if (n < lo || n >= 2 * lo)
				continue;
			meas += acc[m];
			want += wim_road_psd(&p, n);
			cnt++;
		}
		assert_true(cnt >= 5);
		print_message("octave %.4f..%.4f cyc/m: %4d bins, measured/Gd = %.3f\n", lo, 2 * lo, cnt,
			      meas / want);
		assert_true(fabs(meas / want - 1.0) < 0.15);
	}
	assert_int_equal(bands, 8);
	/* nothing outside the band */
	for (int m = 1; m < TEST_N / 2; m++)
		if (m * dn > p.n_max_cyc_m * 1.001 || m * dn < p.n_min_cyc_m * 0.999)
			assert_true(acc[m] < 1e-12 * wim_road_psd(&p, p.n_max_cyc_m));
	free(g);
	free(acc);
}

static double correlation(const struct wim_road_profile *r)
{
	double ml = 0, mr = 0;
	for (int i = 0; i < r->n; i++) {
		ml += r->z[0][i];
		mr += r->z[1][i];
	}
	ml /= r->n;
	mr /= r->n;
	double sll = 0, srr = 0, slr = 0;
	for (int i = 0; i < r->n; i++) {
		double a = r->z[0][i] - ml, b = r->z[1][i] - mr;
		sll += a * a;
		srr += b * b;
		slr += a * b;
	}
	return slr / sqrt(sll * srr);
}

/* Expected correlation and the scatter of its estimate over one period: with fixed amplitudes
 * and random phases the bin covariance is ½[a² + ab cos + ab cos + b² cos], so its variance is
 * ¼(a²b² + b⁴/2) (a², b²: shared and private power of the bin). A few long waves carry most of
 * the variance, hence the large scatter that measured profiles show too. */
static void expected_correlation(const struct wim_road_params *p, double *ret_mean, double *ret_std)
{
	double dn = 1.0 / (TEST_N * TEST_DX), cov = 0, var = 0, vcov = 0;
	for (int m = 1; m < TEST_N / 2; m++) {
		double n = m * dn, g = wim_road_psd(p, n);
		double rho = wim_road_coherence(p, n, TEST_TRACK);
		double a2 = rho * 2 * g * dn, b2 = (1 - rho) * 2 * g * dn;
		cov += 0.5 * a2;
		var += 0.5 * (a2 + b2);
		vcov += 0.25 * (a2 * b2 + 0.5 * b2 * b2);
	}
	*ret_mean = cov / var;
	*ret_std = sqrt(vcov) / var;
}

static void check_correlation(struct wim_road_params *p, const char *what)
{
	const int seeds = 32;
	double mean = 0;
	for (int s = 0; s < seeds; s++) {
		struct wim_road_profile r;
		gen(p, 77 + s, &r);
		mean += correlation(&r) / seeds;
		wim_road_profile_free(&r);
	}
	double want, sd;
	expected_correlation(p, &want, &sd);
	double tol = 3.5 * sd / sqrt(seeds) + 0.01;
	print_message("%s: correlation %.3f, expected %.3f ± %.3f\n", what, mean, want, tol);
	assert_true(fabs(mean - want) < tol);
}

static void correlation_constant(void **state)
{
	struct wim_road_params p;
	wim_road_params_default(&p);
	p.coherence = WIM_COHERENCE_CONSTANT;
	p.correlation = 0.88;
	double want, sd;
	expected_correlation(&p, &want, &sd);
	assert_true(fabs(want - 0.88) < 1e-12);
	check_correlation(&p, "constant 0.88");
	p.correlation = 0.1;
	check_correlation(&p, "constant 0.10");
	/* the estimate separates the two measured extremes of seed 002 */
	assert_true(3.5 * sd < 0.3);
}

static void coherence_isotropic(void **state)
{
	struct wim_road_params p;
	wim_road_params_default(&p);
	assert_true(fabs(wim_road_coherence(&p, 1e-7, TEST_TRACK) - 1.0) < 1e-6);
	assert_true(wim_road_coherence(&p, 0.0, TEST_TRACK) == 1.0);
	double prev = 1.0;
	for (double n = 1e-3; n < 10; n *= 1.2) {
		double rho = wim_road_coherence(&p, n, TEST_TRACK);
		assert_true(rho > 0 && rho <= 1);
		assert_true(rho < prev); /* shorter waves are less alike across the lane */
		prev = rho;
	}
	/* x·K1(x) at x = 1: 0.6019 */
	assert_true(fabs(wim_road_coherence(&p, 1.0 / (2 * M_PI * TEST_TRACK), TEST_TRACK) - 0.6019072) <
		    1e-6);
	/* a wider track decorrelates more */
	assert_true(wim_road_coherence(&p, 0.1, 2.5) < wim_road_coherence(&p, 0.1, 1.5));
	check_correlation(&p, "isotropic B = 1.8 m");
	/* constant mode ignores the track */
	p.coherence = WIM_COHERENCE_CONSTANT;
	p.correlation = 0.3;
	assert_true(wim_road_coherence(&p, 2.0, TEST_TRACK) == 0.3);
}

static void input_modes(void **state)
{
	struct wim_road_params p;
	wim_road_params_default(&p);
	struct wim_road_profile each, left, right;
	gen(&p, 5, &each);
	p.input_mode = WIM_ROAD_LEFT_BOTH;
	gen(&p, 5, &left);
	p.input_mode = WIM_ROAD_RIGHT_BOTH;
	gen(&p, 5, &right);
	size_t bytes = sizeof(double) * TEST_N;
	assert_memory_equal(left.z[0], left.z[1], bytes);
	assert_memory_equal(right.z[0], right.z[1], bytes);
	/* the consistent modes take one of the inconsistent pair, as in seed 002 */
	assert_memory_equal(left.z[0], each.z[0], bytes);
	assert_memory_equal(right.z[0], each.z[1], bytes);
	assert_memory_not_equal(each.z[0], each.z[1], bytes);
	wim_road_profile_free(&each);
	wim_road_profile_free(&left);
	wim_road_profile_free(&right);
}

static void seeds_and_zero(void **state)
{
	struct wim_road_params p;
	wim_road_params_default(&p);
	struct wim_road_profile a, b, c;
	const double x0 = -50.0, len = 200.0, xz = 37.123;
	assert_int_equal(wim_road_generate(&p, TEST_TRACK, x0, len, xz, 42, &a), 0);
	assert_int_equal(wim_road_generate(&p, TEST_TRACK, x0, len, xz, 42, &b), 0);
	assert_int_equal(wim_road_generate(&p, TEST_TRACK, x0, len, xz, 43, &c), 0);
	assert_int_equal(a.n, 4001);
	assert_true(a.x0_m == x0 && a.dx_m == p.dx_m);
	for (int s = 0; s < 2; s++) {
		assert_memory_equal(a.z[s], b.z[s], sizeof(double) * a.n);
		double d = 0, rms = 0;
		for (int i = 0; i < a.n; i++) {
			d = fmax(d, fabs(a.z[s][i] - c.z[s][i]));
			rms += a.z[s][i] * a.z[s][i] / a.n;
		}
		assert_true(d > 0.5 * sqrt(rms));
		assert_true(fabs(wim_road_height(&a, s, xz)) < 1e-15);
		/* class A over 200 m: millimetres, not metres */
		assert_true(sqrt(rms) > 1e-4 && sqrt(rms) < 2e-2);
	}
	/* outside the grid the height is 0; interpolation is linear */
	assert_true(wim_road_height(&a, 0, x0 - 1) == 0.0);
	assert_true(wim_road_height(&a, 1, x0 + len + 1) == 0.0);
	double mid = wim_road_height(&a, 0, x0 + 10.5 * p.dx_m);
	assert_true(fabs(mid - 0.5 * (a.z[0][10] + a.z[0][11])) < 1e-15);
	wim_road_profile_free(&a);
	wim_road_profile_free(&b);
	wim_road_profile_free(&c);
	/* bad input leaves ret untouched */
	struct wim_road_profile d = { .n = -7 };
	assert_int_equal(wim_road_generate(&p, TEST_TRACK, x0, len, x0 + len + 1, 1, &d), -EINVAL);
	assert_int_equal(wim_road_generate(&p, TEST_TRACK, x0, -1, x0, 1, &d), -EINVAL);
	p.n_max_cyc_m = p.n_min_cyc_m;
	assert_int_equal(wim_road_generate(&p, TEST_TRACK, x0, len, x0, 1, &d), -EINVAL);
	assert_int_equal(d.n, -7);
	wim_road_profile_free(NULL);
}

static void envelope(void **state)
{
	const double dx = 0.005, patch = 0.3;
	const int n = 4000;
	double *z0 = malloc(sizeof(double) * n), *z1 = malloc(sizeof(double) * n);
	assert_non_null(z0);
	assert_non_null(z1);
	struct wim_road_profile r = { .n = n, .x0_m = 0, .dx_m = dx, .z = { z0, z1 } };
	/* left: a long wave (20 patches), right: a wave as long as the patch */
	for (int i = 0; i < n; i++) {
		z0[i] = 0.01 * sin(2 * M_PI * i * dx / (20 * patch)) + 0.003;
		z1[i] = 0.01 * sin(2 * M_PI * i * dx / patch);
	}
	wim_road_envelope(&r, patch);
	double a0 = 0, a1 = 0;
	for (int i = n / 4; i < 3 * n / 4; i++) {
		a0 = fmax(a0, fabs(z0[i] - 0.003));
		a1 = fmax(a1, fabs(z1[i]));
	}
	print_message("envelope over %.2f m: long wave x%.4f, wave = patch x%.4f\n", patch, a0 / 0.01,
		      a1 / 0.01);
	assert_true(fabs(a0 / 0.01 - 1.0) < 0.01);
	/* continuous transfer of the kernel at λ = L: ∫(1−q⁴)cos(πq)dq / ∫(1−q⁴)dq = 0.1986 */
	assert_true(fabs(a1 / 0.01 - 0.1986) < 0.01);
	/* a constant stays constant, also at the ends where the patch is truncated */
	for (int i = 0; i < n; i++)
		z1[i] = 0.02;
	wim_road_envelope(&r, patch);
	for (int i = 0; i < n; i++)
		assert_true(fabs(z1[i] - 0.02) < 1e-15);
	free(z0);
	free(z1);
}

static int parse_text(const char *text, struct wim_road_params *ret, struct wim_diag *diag)
{
	struct wim_ydoc *d;
	int r = wim_ydoc_load_string("road.yaml", text, strlen(text), &d, diag);
	if (r)
		return r;
	struct wim_yctx c;
	wim_yctx_init(&c, d, diag);
	r = wim_road_params_parse(&c, wim_ydoc_root(d), ret);
	wim_ydoc_free(d);
	return r;
}

static void parse(void **state)
{
	struct wim_road_params p;
	struct wim_diag diag = { 0 };
	const char *ok = "class: C\n"
			 "waviness: 2.5\n"
			 "n_min_cyc_m: 0.02\n"
			 "n_max_cyc_m: 4\n"
			 "coherence: constant\n"
			 "correlation: 0.88\n"
			 "input_mode: right\n"
			 "dx_m: 0.02\n";
	assert_int_equal(parse_text(ok, &p, &diag), 0);
	assert_true(fabs(p.gd_n0_m3 - 256e-6) < 1e-18);
	assert_true(p.waviness == 2.5 && p.n_min_cyc_m == 0.02 && p.n_max_cyc_m == 4 && p.dx_m == 0.02);
	assert_int_equal(p.coherence, WIM_COHERENCE_CONSTANT);
	assert_true(p.correlation == 0.88);
	assert_int_equal(p.input_mode, WIM_ROAD_RIGHT_BOTH);

	assert_int_equal(parse_text("gd_n0_m3: 3e-5\n", &p, &diag), 0);
	assert_true(p.gd_n0_m3 == 3e-5 && p.waviness == 2.0 && p.dx_m == 0.05);
	assert_int_equal(p.coherence, WIM_COHERENCE_ISOTROPIC);
	assert_int_equal(p.input_mode, WIM_ROAD_EACH_OWN);

	static const struct {
		const char *text;
		int line, column;
		const char *msg;
	} bad[] = {
		{ "waviness: 2\nclass: Z\n", 2, 8, "class letter" },
		{ "class: AB\n", 1, 8, "class letter" },
		{ "class: A\ngd_n0_m3: 1e-5\n", 2, 11, "either" },
		{ "coherence: anisotropic\n", 1, 12, "one of" },
		{ "input_mode: both\n", 1, 13, "one of" },
		{ "correlation: 1.5\n", 1, 14, "out of range" },
		{ "class: A\nwavyness: 2\n", 2, 1, "unknown key 'wavyness'" },
		{ "n_min_cyc_m: 1\nn_max_cyc_m: 0.5\n", 2, 14, "above" },
		{ "dx_m: 0.5\n", 1, 7, "resolve" },
	};
	for (size_t i = 0; i < WIM_ARRAY_SIZE(bad); i++) {
		memset(&diag, 0, sizeof(diag));
		p.dx_m = -1;
		assert_int_equal(parse_text(bad[i].text, &p, &diag), -EINVAL);
		assert_true(p.dx_m == -1); /* untouched */
		assert_string_equal(diag.file, "road.yaml");
		if (diag.line != bad[i].line || diag.column != bad[i].column || !strstr(diag.msg, bad[i].msg))
			fail_msg("case %zu: %d:%d %s", i, diag.line, diag.column, diag.msg);
	}
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(k1_table),
		cmocka_unit_test(class_letters),
		cmocka_unit_test(psd_octaves),
		cmocka_unit_test(correlation_constant),
		cmocka_unit_test(coherence_isotropic),
		cmocka_unit_test(input_modes),
		cmocka_unit_test(seeds_and_zero),
		cmocka_unit_test(envelope),
		cmocka_unit_test(parse),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
