/* test_vehicle.c: the vehicle models against statics, their own modal analysis, time-domain
 * free decay and the state space; the data files load and bad ones are reported with
 * file:line:column. Prints the modes and the step cost for the record. */
#include <complex.h>
#include <dirent.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <cmocka.h>

#include "wim_build_config.h"
#include "wim/linalg.h"
#include "wim/sim/vehicle.h"

#define G_M_S2 9.80665

static void vpath(const char *name, char *buf, size_t len)
{
	snprintf(buf, len, "%s/config/vehicles/%s.yaml", WIM_SOURCE_ROOT, name);
}

static void load(const char *name, struct wim_veh_params *p)
{
	char path[512], msg[800];
	struct wim_diag d = { 0 };
	vpath(name, path, sizeof(path));
	int r = wim_veh_params_load(path, p, &d);
	if (r)
		fail_msg("%s: %s", name, wim_diag_format(&d, msg, sizeof(msg)));
}

static struct wim_veh *create(const struct wim_veh_params *p, const double *payload)
{
	struct wim_veh *v = NULL;
	struct wim_diag d = { 0 };
	char msg[800];
	if (wim_veh_create(p, payload, &v, &d))
		fail_msg("%s: %s", p->name, wim_diag_format(&d, msg, sizeof(msg)));
	return v;
}

static double total_mass_kg(const struct wim_veh_params *p, const double *payload)
{
	double m = 0;
	for (int b = 0; b < p->n_bodies; b++)
		m += p->bodies[b].mass_kg + payload[b];
	for (int i = 0; i < p->n_axles; i++)
		m += p->axles[i].mass_kg;
	return m;
}

static void payload_of(const struct wim_veh_params *p, int max, double *ret)
{
	for (int b = 0; b < p->n_bodies; b++)
		ret[b] = max ? p->bodies[b].payload_max_kg : p->bodies[b].payload_min_kg;
}

/* every vehicle data file in config/vehicles, sorted */
static int vehicle_files(char names[][64], int max)
{
	char dir[512];
	snprintf(dir, sizeof(dir), "%s/config/vehicles", WIM_SOURCE_ROOT);
	DIR *d = opendir(dir);
	assert_non_null(d);
	int n = 0;
	struct dirent *e;
	while ((e = readdir(d)) && n < max) {
		size_t l = strlen(e->d_name);
		if (l > 5 && l < 60 && !strcmp(e->d_name + l - 5, ".yaml")) {
			memcpy(names[n], e->d_name, l - 5);
			names[n][l - 5] = 0;
			n++;
		}
	}
	closedir(d);
	qsort(names, n, sizeof(names[0]), (int (*)(const void *, const void *))strcmp);
	return n;
}

static const char *const required[] = { "car",		 "motorcycle",	 "van",	       "car_trailer",
					"truck2",	 "truck3",	 "bus",	       "semi5",
					"truck_trailer", "truck3_17dof", "ref_truck2", "ref_truck3",
					"ref_semi5" };

static void files_load_and_check(void **state)
{
	char names[64][64];
	int n = vehicle_files(names, 64);
	for (size_t k = 0; k < WIM_ARRAY_SIZE(required); k++) {
		bool found = false;
		for (int i = 0; i < n; i++)
			found |= !strcmp(names[i], required[k]);
		if (!found)
			fail_msg("config/vehicles/%s.yaml missing", required[k]);
	}
	for (int i = 0; i < n; i++) {
		struct wim_veh_params p;
		struct wim_diag d = { 0 };
		load(names[i], &p);
		assert_int_equal(wim_veh_params_check(&p, &d), 0);
		assert_string_equal(p.name, names[i]);
		for (int pass = 0; pass < 2; pass++) {
			double pl[WIM_VEH_MAX_BODIES];
			payload_of(&p, pass, pl);
			struct wim_veh *v = create(&p, pl);
			double L[WIM_VEH_MAX_AXLES], R[WIM_VEH_MAX_AXLES];
			wim_veh_static_wheel_loads(v, L, R);
			printf("%-14s %s %7.0f kg, axle loads t:", names[i], pass ? "full " : "empty",
			       total_mass_kg(&p, pl));
			for (int a = 0; a < p.n_axles; a++)
				printf(" %5.2f", (L[a] + R[a]) / G_M_S2 / 1000);
			printf("  at");
			for (int a = 0; a < p.n_axles; a++)
				printf(" %.2f", wim_veh_axle_pos_m(v, a));
			printf(" m\n");
			struct wim_mode m[WIM_VEH_MAX_DOF];
			int nm;
			assert_int_equal(wim_veh_modes(v, m, WIM_VEH_MAX_DOF, &nm), 0);
			printf("%20s modes Hz:", "");
			for (int k = 0; k < nm && k < 9; k++)
				printf(" %.2f (%s)", m[k].f_hz, m[k].dominant);
			printf("%s\n", nm > 9 ? " ..." : "");
			/* EU limits: 10 t single axle, 11.5 t drive axle, 40 t gross */
			for (int a = 0; a < p.n_axles; a++)
				assert_true((L[a] + R[a]) / G_M_S2 < 11500 * 1.001);
			assert_true(total_mass_kg(&p, pl) <= 40000 * 1.0001);
			wim_veh_free(v);
		}
	}
}

static void static_loads_sum_to_weight(void **state)
{
	char names[64][64];
	int n = vehicle_files(names, 64);
	for (int i = 0; i < n; i++) {
		struct wim_veh_params p;
		load(names[i], &p);
		for (int pass = 0; pass < 2; pass++) {
			double pl[WIM_VEH_MAX_BODIES], L[WIM_VEH_MAX_AXLES], R[WIM_VEH_MAX_AXLES], s = 0;
			payload_of(&p, pass, pl);
			struct wim_veh *v = create(&p, pl);
			wim_veh_static_wheel_loads(v, L, R);
			for (int a = 0; a < p.n_axles; a++)
				s += L[a] + R[a];
			double w = total_mass_kg(&p, pl) * G_M_S2;
			if (fabs(s - w) > 1e-9 * w)
				fail_msg("%s: wheel loads %.9g N, weight %.9g N", names[i], s, w);
			wim_veh_free(v);
		}
	}
}

/* The king pin: each body of the semi-trailer combination is in equilibrium of forces and
 * moments with the coupling force the model reports. */
static void king_pin_statics(void **state)
{
	const char *const files[] = { "semi5", "ref_semi5", "car_trailer" };
	for (size_t f = 0; f < WIM_ARRAY_SIZE(files); f++) {
		struct wim_veh_params p;
		load(files[f], &p);
		double pl[WIM_VEH_MAX_BODIES];
		payload_of(&p, 1, pl);
		struct wim_veh *v = create(&p, pl);
		double L[WIM_VEH_MAX_AXLES], R[WIM_VEH_MAX_AXLES];
		wim_veh_static_wheel_loads(v, L, R);
		double kp = wim_veh_coupling_force_n(v, 0);
		const struct wim_veh_coupling *c = &p.couplings[0];
		for (int b = 0; b < 2; b++) {
			const struct wim_veh_body_params *bp = &p.bodies[b];
			double fz = -(bp->mass_kg + pl[b]) * G_M_S2, my = -pl[b] * bp->payload_x_m * G_M_S2;
			double sign = b == c->body_a ? -1 : 1, xc = b == c->body_a ? c->x_a_m : c->x_b_m;
			fz += sign * kp;
			my += sign * kp * xc;
			for (int a = 0; a < p.n_axles; a++) {
				if (p.axles[a].body != b)
					continue;
				double susp = L[a] + R[a] - p.axles[a].mass_kg * G_M_S2;
				fz += susp;
				my += susp * p.axles[a].x_m;
			}
			double scale = (bp->mass_kg + pl[b]) * G_M_S2;
			if (fabs(fz) > 1e-9 * scale || fabs(my) > 1e-9 * scale)
				fail_msg("%s body %d: force residual %g N, moment residual %g N·m", files[f],
					 b, fz, my);
		}
		printf("%-12s coupling load %.1f kg\n", files[f], kp / G_M_S2);
		if (!strcmp(files[f], "ref_semi5")) /* 40 t minus axle loads 5.6 + 10.8 t: about 10 t */
			assert_true(fabs(kp / G_M_S2 - 10000) < 100);
		wim_veh_free(v);
	}
}

static void rest_stays_at_rest(void **state)
{
	char names[64][64];
	int n = vehicle_files(names, 64);
	double flat[WIM_VEH_MAX_AXLES] = { 0 };
	for (int i = 0; i < n; i++) {
		struct wim_veh_params p;
		load(names[i], &p);
		double pl[WIM_VEH_MAX_BODIES];
		payload_of(&p, 1, pl);
		struct wim_veh *v = create(&p, pl);
		double L0[WIM_VEH_MAX_AXLES], R0[WIM_VEH_MAX_AXLES], L[WIM_VEH_MAX_AXLES],
			R[WIM_VEH_MAX_AXLES];
		wim_veh_static_wheel_loads(v, L0, R0);
		double worst = 0;
		for (int k = 0; k < 10000; k++) {
			wim_veh_step(v, 1e-3, flat, flat, flat, flat);
			if (k % 100)
				continue;
			wim_veh_wheel_forces(v, L, R);
			for (int a = 0; a < p.n_axles; a++) {
				worst = fmax(worst, fabs(L[a] - L0[a]) / L0[a]);
				worst = fmax(worst, fabs(R[a] - R0[a]) / R0[a]);
			}
		}
		if (worst > 1e-6)
			fail_msg("%s drifts at rest: %g relative", names[i], worst);
		assert_true(wim_veh_constraint_residual(v) < 1e-9);
		wim_veh_free(v);
	}
}

/* a road with a step of height h at x_step, heights per wheel for a vehicle whose front axle is
 * at x_front */
static void step_road(const struct wim_veh *v, double x_front, double x_step, double h, double *ret)
{
	for (int a = 0; a < wim_veh_n_axles(v); a++)
		ret[a] = x_front - wim_veh_axle_pos_m(v, a) >= x_step ? h : 0;
}

/* time (s) at which wheel force of axle `axle` first rises by `rise` N above its static value */
static double step_run(const struct wim_veh_params *p, double dt, double t_end, int axle, double rise,
		       double *ret_residual, double *ret_settled)
{
	double pl[WIM_VEH_MAX_BODIES];
	payload_of(p, 1, pl);
	struct wim_veh *v = create(p, pl);
	double L0[WIM_VEH_MAX_AXLES], R0[WIM_VEH_MAX_AXLES], L[WIM_VEH_MAX_AXLES], R[WIM_VEH_MAX_AXLES];
	double z0[WIM_VEH_MAX_AXLES], z1[WIM_VEH_MAX_AXLES];
	wim_veh_static_wheel_loads(v, L0, R0);
	const double speed = 80 / 3.6, x_start = -5.0, h = 0.02;
	double t_rise = -1, residual = 0;
	int nsteps = (int)lround(t_end / dt);
	for (int k = 0; k < nsteps; k++) {
		step_road(v, x_start + speed * k * dt, 0, h, z0);
		step_road(v, x_start + speed * (k + 1) * dt, 0, h, z1);
		wim_veh_step(v, dt, z0, z0, z1, z1);
		wim_veh_wheel_forces(v, L, R);
		if (t_rise < 0 && L[axle] + R[axle] - L0[axle] - R0[axle] >= rise)
			t_rise = (k + 1) * dt;
		residual = fmax(residual, wim_veh_constraint_residual(v));
	}
	double settled = 0;
	for (int a = 0; a < p->n_axles; a++)
		settled = fmax(settled, fabs(L[a] + R[a] - L0[a] - R0[a]) / (L0[a] + R0[a]));
	*ret_residual = residual;
	*ret_settled = settled;
	wim_veh_free(v);
	return t_rise;
}

static void semi5_step_bump(void **state)
{
	struct wim_veh_params p;
	load("semi5", &p);
	const double dt = 1e-4, h = 0.02, speed = 80 / 3.6;
	/* the step reaches the front axle after 5 m; the road of the step in which it does ramps
	 * over that step, so the effective step time is half a step later */
	double t_step = floor(5.0 / speed / dt) * dt + 0.5 * dt;
	double td = p.axles[0].tyre_lag_s, dfs = p.axles[0].tyre_k_n_m * h;
	double residual, settled;
	double t63 = step_run(&p, dt, 6.0, 0, (1 - exp(-1)) * dfs, &residual, &settled);
	printf("semi5 step: 63%% rise after %.3f ms (T_D %.3f ms), constraint residual %.3g m, "
	       "dynamic force after 6 s %.2g of static\n",
	       (t63 - t_step) * 1e3, td * 1e3, residual, settled);
	assert_true(residual < 1e-5);
	assert_true(settled < 5e-3);
	assert_true(fabs(t63 - t_step - td) < 0.25e-3);
	/* without the lag the force is there within the step */
	struct wim_veh_params q = p;
	for (int a = 0; a < q.n_axles; a++)
		q.axles[a].tyre_lag_s = 0;
	double t0 = step_run(&q, dt, 1.0, 0, (1 - exp(-1)) * dfs, &residual, &settled);
	printf("  without lag: after %.3f ms\n", (t0 - t_step) * 1e3);
	assert_true(t0 - t_step < 0.1e-3);
}

static void damper_asymmetry(void **state)
{
	struct wim_veh_axle_params a = { .susp_d0_ns_m = 20e3, .susp_pc_s_m = 1.0, .susp_pr_s_m = 2.0 };
	double v = 0.5;
	assert_float_equal(wim_veh_damper_force_n(&a, v), 20e3 * 0.5 / 1.5, 1e-9);
	assert_float_equal(wim_veh_damper_force_n(&a, -v), -20e3 * 0.5 / 2.0, 1e-9);
	/* same slope d0 at rest on both sides, degressive, rebound (p_R > p_C) saturating lower */
	double e = 1e-7;
	assert_float_equal(wim_veh_damper_force_n(&a, e) / e, 20e3, 1e-2);
	assert_float_equal(wim_veh_damper_force_n(&a, -e) / -e, 20e3, 1e-2);
	assert_true(fabs(wim_veh_damper_force_n(&a, -v)) < wim_veh_damper_force_n(&a, v));
	assert_float_equal(wim_veh_damper_force_n(&a, 1e6), 20e3 / 1.0, 1.0);
	assert_float_equal(wim_veh_damper_force_n(&a, -1e6), -20e3 / 2.0, 1.0);
	assert_true(wim_veh_damper_force_n(&a, 0.2) < 20e3 * 0.2);
	struct wim_veh_axle_params lin = { .susp_d0_ns_m = 20e3 };
	assert_float_equal(wim_veh_damper_force_n(&lin, -0.3), -6e3, 1e-9);
}

/* The damper's equivalent linear slope E[v·F(v)]/E[v²] for a Gaussian velocity (the spectral
 * method's linearisation): d0 for a linear damper and at σ = 0, falling with σ for a degressive
 * one, and at small σ the expansion d0·(1 − (p_C + p_R)·σ·√(2/π) + 3(p_C² + p_R²)σ²/2). */
static void damper_equivalent_slope(void **state)
{
	struct wim_veh_axle_params a = { .susp_d0_ns_m = 20e3, .susp_pc_s_m = 1.0, .susp_pr_s_m = 2.0 };
	struct wim_veh_axle_params lin = { .susp_d0_ns_m = 20e3 };
	assert_float_equal(wim_veh_damper_equivalent_ns_m(&lin, 0.5), 20e3, 1e-9);
	assert_float_equal(wim_veh_damper_equivalent_ns_m(&a, 0.0), 20e3, 1e-9);
	double s = 0.01, want = 1 - 3.0 * s * sqrt(2 / M_PI) + 1.5 * 5.0 * s * s;
	assert_float_equal(wim_veh_damper_equivalent_ns_m(&a, s) / 20e3, want, 2e-4);
	double prev = 20e3;
	for (double sg = 0.05; sg < 1.0; sg += 0.1) {
		double c = wim_veh_damper_equivalent_ns_m(&a, sg);
		assert_true(c < prev && c > 0);
		prev = c;
	}
	/* against a plain Riemann sum over ±10 σ */
	double sg = 0.3, num = 0, h = 20 * sg / 200000;
	for (int k = 0; k < 200000; k++) {
		double v = -10 * sg + (k + 0.5) * h;
		num += v * wim_veh_damper_force_n(&a, v) * exp(-0.5 * v * v / (sg * sg));
	}
	num *= h / (sg * sqrt(2 * M_PI));
	assert_float_equal(wim_veh_damper_equivalent_ns_m(&a, sg), num / (sg * sg), 1e-4 * 20e3);
}

static void print_modes(const char *name, const struct wim_mode *m, int n)
{
	printf("%s modes:\n", name);
	for (int k = 0; k < n; k++)
		printf("  %2d %8.3f Hz  %-22s %4.2f  %-22s %4.2f\n", k + 1, m[k].f_hz, m[k].dominant,
		       m[k].share, m[k].second, m[k].second_share);
}

/* power at f of signals x[s][0..n) sampled at dt, Hann-windowed (a direct DFT term by phasor
 * rotation) */
static double power_at(double *const *x, int nsig, int n, double dt, double f)
{
	double pw = 0;
	for (int s = 0; s < nsig; s++) {
		double complex acc = 0, ph = 1, rot = cexp(-I * 2 * M_PI * f * dt);
		double complex wph = 1, wrot = cexp(I * 2 * M_PI / (n - 1)); /* Hann window phasor */
		for (int k = 0; k < n; k++) {
			acc += (0.5 - 0.5 * creal(wph)) * x[s][k] * ph;
			ph *= rot;
			wph *= wrot;
		}
		pw += creal(acc * conj(acc));
	}
	return pw;
}

static void truck3_frequencies(void **state)
{
	struct wim_veh_params p;
	load("ref_truck3", &p);
	struct wim_veh *v = create(&p, NULL);
	struct wim_mode m[WIM_VEH_MAX_DOF];
	int n;
	assert_int_equal(wim_veh_modes(v, m, WIM_VEH_MAX_DOF, &n), 0);
	print_modes("ref_truck3", m, n);
	assert_int_equal(n, 5);
	/* reference table (walking-beam tandem): 1.37, 1.85, 9.4, 9.6, 11.4 Hz; with seed 001's
	 * independent tandem axles the body modes come out a little stiffer and the tandem hops
	 * near 11 Hz instead of beam tramp 9.6 / beam bounce 11.4 */
	const double ref[5] = { 1.37, 1.85, 9.4, 9.6, 11.4 };
	const double own[5] = { 1.409, 1.928, 9.354, 11.077, 11.723 };
	for (int k = 0; k < 5; k++) {
		printf("  mode %d: %.3f Hz, reference table %.2f Hz (%+.1f %%)\n", k + 1, m[k].f_hz, ref[k],
		       100 * (m[k].f_hz / ref[k] - 1));
		assert_float_equal(m[k].f_hz, own[k], 0.003 * own[k]);
	}
	assert_float_equal(m[0].f_hz, ref[0], 0.04 * ref[0]);
	assert_float_equal(m[1].f_hz, ref[1], 0.05 * ref[1]);
	assert_float_equal(m[2].f_hz, ref[2], 0.01 * ref[2]);
	assert_string_equal(m[2].dominant, "axle 1 hop");
	wim_veh_free(v);

	/* free decay of the undamped, lag-free model after a short road pulse under axle 1: the
	 * spectrum of the wheel forces peaks at the modal frequencies */
	struct wim_veh_params q = p;
	for (int a = 0; a < q.n_axles; a++) {
		q.axles[a].susp_d0_ns_m = q.axles[a].susp_pc_s_m = q.axles[a].susp_pr_s_m = 0;
		q.axles[a].tyre_lag_s = 0;
	}
	v = create(&q, NULL);
	const double dt = 1e-3;
	const int ns = 30000;
	double *sig[3];
	for (int a = 0; a < 3; a++)
		sig[a] = calloc(ns, sizeof(double));
	double z0[3] = { 0 }, z1[3] = { 0 }, L[3], R[3], L0[3], R0[3];
	wim_veh_static_wheel_loads(v, L0, R0);
	for (int k = 0; k < ns; k++) {
		z0[0] = k * dt < 0.01 ? 1e-3 : 0;
		z1[0] = (k + 1) * dt < 0.01 ? 1e-3 : 0;
		wim_veh_step(v, dt, z0, z0, z1, z1);
		wim_veh_wheel_forces(v, L, R);
		for (int a = 0; a < 3; a++)
			sig[a][k] = L[a] + R[a] - L0[a] - R0[a];
	}
	for (int k = 0; k < 5; k++) {
		double best = 0, fbest = 0;
		for (double f = 0.97013 * own[k]; f <= 1.03 * own[k]; f += 0.0005 * own[k]) {
			double pw = power_at(sig, 3, ns, dt, f);
			if (pw > best) {
				best = pw;
				fbest = f;
			}
		}
		printf("  free decay peak %.3f Hz (modal %.3f Hz)\n", fbest, own[k]);
		assert_float_equal(fbest, own[k], 0.005 * own[k]);
	}
	for (int a = 0; a < 3; a++)
		free(sig[a]);
	wim_veh_free(v);
}

static const struct wim_mode *find_mode(const struct wim_mode *m, int n, const char *dominant)
{
	for (int k = 0; k < n; k++)
		if (!strcmp(m[k].dominant, dominant))
			return &m[k];
	fail_msg("no mode dominated by %s", dominant);
	return NULL;
}

static void truck17_modes(void **state)
{
	struct wim_veh_params p;
	load("truck3_17dof", &p);
	struct wim_veh *v = create(&p, NULL);
	struct wim_mode m[WIM_VEH_MAX_DOF];
	int n;
	assert_int_equal(wim_veh_modes(v, m, WIM_VEH_MAX_DOF, &n), 0);
	print_modes("truck3_17dof", m, n);
	assert_int_equal(n, 17);
	/* own values: body lateral, yaw, vertical, roll, pitch, then 12 wheel modes 17.6-25.6 Hz */
	const double own[5] = { 1.481, 2.059, 2.681, 2.900, 7.847 };
	for (int k = 0; k < 5; k++)
		assert_float_equal(m[k].f_hz, own[k], 0.003 * own[k]);
	assert_true(m[5].f_hz > 17 && m[16].f_hz < 26);
	const struct wim_mode *vert = find_mode(m, n, "body vertical");
	const struct wim_mode *pitch = find_mode(m, n, "body pitch");
	/* the paper: 2.658 Hz and 4.891 Hz, "both vertical", i.e. bounce and pitch. Bounce agrees
	 * within 1 %; the pitch mode of Table 3's 10 000 kg·m² is 7.85 Hz. */
	printf("  bounce %.3f Hz (paper 2.658, %+.1f %%), pitch %.3f Hz (paper 4.891)\n", vert->f_hz,
	       100 * (vert->f_hz / 2.658 - 1), pitch->f_hz);
	assert_float_equal(vert->f_hz, 2.658, 0.015 * 2.658);
	assert_float_equal(pitch->f_hz, 7.847, 0.003 * 7.847);
	wim_veh_free(v);
	/* Which reading reproduces 4.891 Hz: halving stiffnesses (per axle instead of per side)
	 * moves bounce off 2.658, so does a 2.2 m rear arm; a pitch inertia of 27 000 kg·m²
	 * (radius of gyration 1.0 m instead of 0.61 m) gives both paper values. */
	p.bodies[0].pitch_inertia_kgm2 = 27000;
	v = create(&p, NULL);
	assert_int_equal(wim_veh_modes(v, m, WIM_VEH_MAX_DOF, &n), 0);
	vert = find_mode(m, n, "body vertical");
	pitch = find_mode(m, n, "body pitch");
	printf("  with I_pitch = 27 000 kg·m²: bounce %.3f Hz, pitch %.3f Hz\n", vert->f_hz, pitch->f_hz);
	assert_float_equal(pitch->f_hz, 4.891, 0.01 * 4.891);
	assert_float_equal(vert->f_hz, 2.658, 0.01 * 2.658);
	wim_veh_free(v);
	/* static front wheel load against the paper's mean contact force (Table 5, about 37.7 kN) */
	load("truck3_17dof", &p);
	v = create(&p, NULL);
	double L[3], R[3];
	wim_veh_static_wheel_loads(v, L, R);
	printf("  static wheel loads kN: %.1f/%.1f %.1f/%.1f %.1f/%.1f (paper front mean 37.7)\n", L[0] / 1e3,
	       R[0] / 1e3, L[1] / 1e3, R[1] / 1e3, L[2] / 1e3, R[2] / 1e3);
	assert_float_equal(L[0], R[0], 1e-6 * L[0]);
	wim_veh_free(v);
}

/* |H| of output `out` to the inputs in `cols` driven together (sum of columns) at f */
static double ss_gain(const struct wim_veh_ss *ss, int out, const int *cols, int ncols, double f)
{
	const int nx = ss->nx, nu = ss->nu;
	double w = 2 * M_PI * f;
	double complex *A = calloc((size_t)nx * nx, sizeof(*A)), *b = calloc(nx, sizeof(*b));
	for (int r = 0; r < nx; r++) {
		for (int c = 0; c < nx; c++)
			A[r * nx + c] = (r == c ? I * w : 0) - ss->A[r * nx + c];
		for (int k = 0; k < ncols; k++)
			b[r] += ss->B0[r * nu + cols[k]] + I * w * ss->B1[r * nu + cols[k]];
	}
	assert_int_equal(wim_la_zsolve(nx, 1, A, b, b), 0);
	double complex h = 0;
	for (int c = 0; c < nx; c++)
		h += ss->C[out * nx + c] * b[c];
	for (int k = 0; k < ncols; k++)
		h += ss->D0[out * nu + cols[k]] + I * w * ss->D1[out * nu + cols[k]];
	free(A);
	free(b);
	return cabs(h);
}

/* Drive the inputs `cols` (wheel indices 2·axle + side) with a sinusoid and compare every
 * output's amplitude with the state space. */
static void compare_ss(const struct wim_veh_params *p, const double *payload, const int *cols, int ncols,
		       double f)
{
	struct wim_veh *v = create(p, payload);
	struct wim_veh_ss ss;
	assert_int_equal(wim_veh_state_space(v, &ss), 0);
	const int na = p->n_axles, nw = 2 * na;
	assert_int_equal(ss.nu, nw);
	assert_int_equal(ss.ny, nw);
	const double amp = 1e-3, dt = 5e-4, t_settle = 15.0;
	const int per = (int)lround(1 / f / dt), nmeas = 4 * per;
	const int nsettle = (int)(t_settle / dt);
	double zl0[WIM_VEH_MAX_AXLES], zr0[WIM_VEH_MAX_AXLES], zl1[WIM_VEH_MAX_AXLES], zr1[WIM_VEH_MAX_AXLES];
	double L[WIM_VEH_MAX_AXLES], R[WIM_VEH_MAX_AXLES];
	double sc[2 * WIM_VEH_MAX_AXLES][2] = { { 0 } };
	for (int k = 0; k < nsettle + nmeas; k++) {
		double u0 = amp * sin(2 * M_PI * f * k * dt), u1 = amp * sin(2 * M_PI * f * (k + 1) * dt);
		for (int a = 0; a < na; a++)
			zl0[a] = zr0[a] = zl1[a] = zr1[a] = 0;
		for (int c = 0; c < ncols; c++) {
			(cols[c] % 2 ? zr0 : zl0)[cols[c] / 2] = u0;
			(cols[c] % 2 ? zr1 : zl1)[cols[c] / 2] = u1;
		}
		wim_veh_step(v, dt, zl0, zr0, zl1, zr1);
		if (k + 1 <= nsettle)
			continue;
		wim_veh_wheel_forces(v, L, R);
		double t = (k + 1) * dt;
		for (int w = 0; w < nw; w++) {
			double y = w % 2 ? R[w / 2] : L[w / 2];
			sc[w][0] += y * sin(2 * M_PI * f * t);
			sc[w][1] += y * cos(2 * M_PI * f * t);
		}
	}
	double gmax = 0, g[2 * WIM_VEH_MAX_AXLES];
	for (int w = 0; w < nw; w++)
		gmax = fmax(gmax, g[w] = ss_gain(&ss, w, cols, ncols, f));
	for (int w = 0; w < nw; w++) {
		double meas = 2.0 / nmeas * hypot(sc[w][0], sc[w][1]) / amp;
		printf("  %s %4.1f Hz wheel %d%c: |H| %10.4g N/m, time domain %10.4g N/m (%+.2f %%)\n",
		       p->name, f, w / 2 + 1, w % 2 ? 'R' : 'L', g[w], meas, 100 * (meas / g[w] - 1));
		if (g[w] > 0.01 * gmax)
			assert_float_equal(meas, g[w], 0.02 * g[w]);
	}
	wim_veh_ss_free(&ss);
	wim_veh_free(v);
}

static void state_space_matches_time_domain(void **state)
{
	struct wim_veh_params p;
	load("semi5", &p);
	for (int a = 0; a < p.n_axles; a++)
		p.axles[a].susp_pc_s_m = p.axles[a].susp_pr_s_m = 0; /* linear damper variant */
	double pl[WIM_VEH_MAX_BODIES];
	payload_of(&p, 1, pl);
	const int front[2] = { 0, 1 }, drive[2] = { 2, 3 };
	compare_ss(&p, pl, front, 2, 2.0);
	compare_ss(&p, pl, drive, 2, 10.0);
	load("truck3_17dof", &p);
	const int left_front[1] = { 0 };
	compare_ss(&p, NULL, left_front, 1, 2.0);
	compare_ss(&p, NULL, left_front, 1, 10.0);
	/* a 17-DOF variant with tyre lag exercises the lag states of its state space */
	for (int a = 0; a < p.n_axles; a++)
		p.axles[a].tyre_lag_s = 0.002;
	compare_ss(&p, NULL, left_front, 1, 10.0);
}

static void state_space_is_stable(void **state)
{
	char names[64][64];
	int n = vehicle_files(names, 64);
	for (int i = 0; i < n; i++) {
		struct wim_veh_params p;
		load(names[i], &p);
		struct wim_veh *v = create(&p, NULL);
		struct wim_veh_ss ss;
		assert_int_equal(wim_veh_state_space(v, &ss), 0);
		double complex *lam = calloc(ss.nx, sizeof(*lam));
		assert_int_equal(wim_la_eig(ss.nx, ss.A, lam, NULL), 0);
		double worst = -1e9;
		for (int k = 0; k < ss.nx; k++)
			worst = fmax(worst, creal(lam[k]));
		if (!(worst < 0))
			fail_msg("%s: unstable pole, Re = %g", names[i], worst);
		free(lam);
		wim_veh_ss_free(&ss);
		wim_veh_free(v);
	}
}

static const char good_text[] = "name: bad\n"
				"model: planar\n"
				"classes: {tls: Lkw, tls5: Lkw, fhwa: 5}\n"
				"overhang: {front_m: 1, rear_m: 1}\n"
				"bodies:\n"
				"  - name: chassis\n"
				"    mass_kg: 5000\n"
				"    pitch_inertia_kgm2: 30000\n"
				"axles:\n"
				"  - x_m: 2.0\n"
				"    mass_kg: 700\n"
				"    suspension: {k_n_m: 500e3, d0_ns_m: 10e3, pc_s_m: 1.0, pr_s_m: 2.0}\n"
				"    tyre: {k_n_m: 1750e3, lag_s: 0.0015, radius_m: 0.535, k1_n_m: 875e3, "
				"per_side: 1, track_m: 2.05}\n"
				"  - x_m: -3.0\n"
				"    mass_kg: 1100\n"
				"    suspension: {k_n_m: 1300e3, d0_ns_m: 20e3, pc_s_m: 1.0, pr_s_m: 2.0}\n"
				"    tyre: {k_n_m: 1750e3, lag_s: 0.0015, radius_m: 0.535, k1_n_m: 875e3, "
				"per_side: 1, track_m: 2.05}\n";

/* good_text with the first `from` after line `line` replaced by `to`; the expected column of
 * `to` (1-based) goes to ret_col */
static void variant(char *buf, size_t len, int line, const char *from, const char *to, int *ret_col)
{
	const char *s = good_text;
	for (int l = 1; l < line; l++)
		s = strchr(s, '\n') + 1;
	const char *hit = strstr(s, from);
	assert_non_null(hit);
	*ret_col = (int)(hit - s) + 1;
	snprintf(buf, len, "%.*s%s%s", (int)(hit - good_text), good_text, to, hit + strlen(from));
}

static void expect_error(const char *text, int line, int col, const char *param)
{
	struct wim_ydoc *d = NULL;
	struct wim_diag diag = { 0 };
	struct wim_veh_params p;
	char msg[800];
	int r = wim_ydoc_load_string("bad.yaml", text, strlen(text), &d, &diag);
	if (!r) {
		struct wim_yctx c;
		wim_yctx_init(&c, d, &diag);
		r = wim_veh_params_parse(&c, wim_ydoc_root(d), &p);
		wim_ydoc_free(d);
	}
	wim_diag_format(&diag, msg, sizeof(msg));
	printf("  %s\n", msg);
	assert_int_equal(r, -EINVAL);
	assert_string_equal(diag.file, "bad.yaml");
	assert_int_equal(diag.line, line);
	if (col)
		assert_int_equal(diag.column, col);
	if (param && !strstr(diag.msg, param))
		fail_msg("'%s' not named in: %s", param, msg);
}

static void bad_files(void **state)
{
	char buf[2048];
	int col;
	struct wim_ydoc *d;
	struct wim_diag diag = { 0 };
	struct wim_veh_params p;
	/* the base text is valid */
	assert_int_equal(wim_ydoc_load_string("good.yaml", good_text, strlen(good_text), &d, &diag), 0);
	struct wim_yctx c;
	wim_yctx_init(&c, d, &diag);
	assert_int_equal(wim_veh_params_parse(&c, wim_ydoc_root(d), &p), 0);
	wim_ydoc_free(d);

	variant(buf, sizeof(buf), 12, "2.0}", "0.5}", &col); /* p_R < p_C */
	expect_error(buf, 12, col, "pr_s_m");
	variant(buf, sizeof(buf), 7, "5000", "-5000", &col); /* negative mass */
	expect_error(buf, 7, col, "mass_kg");
	variant(buf, sizeof(buf), 14, "-3.0", "2.5", &col); /* axles out of order */
	expect_error(buf, 14, col, "x_m");
	variant(buf, sizeof(buf), 11, "700", "heavy", &col); /* type */
	expect_error(buf, 11, col, "mass_kg");
	variant(buf, sizeof(buf), 13, "875e3", "600e3", &col); /* one tyre vs the axle's tyres */
	expect_error(buf, 13, col, "k1_n_m");
	variant(buf, sizeof(buf), 3, "tls5: Lkw", "tls5: Bus", &col); /* classes disagree */
	expect_error(buf, 3, col + 6, "tls5");
	variant(buf, sizeof(buf), 12, "pc_s_m: 1.0", "pc_s_m: -1.0", &col);
	expect_error(buf, 12, col + 8, "pc_s_m");
	variant(buf, sizeof(buf), 12, "2.0}", "2.0", &col); /* syntax */
	expect_error(buf, 13, 0, NULL);

	/* through a file: the diag names the file */
	char path[] = "/tmp/wim_test_vehicle_XXXXXX";
	int fd = mkstemp(path);
	assert_true(fd >= 0);
	variant(buf, sizeof(buf), 12, "2.0}", "0.5}", &col);
	assert_true(write(fd, buf, strlen(buf)) == (ssize_t)strlen(buf));
	close(fd);
	assert_int_equal(wim_veh_params_load(path, &p, &diag), -EINVAL);
	unlink(path);
	assert_string_equal(diag.file, path);
	assert_int_equal(diag.line, 12);
	assert_int_equal(diag.column, col);

	/* check() on a struct built in code names the parameter */
	load("truck2", &p);
	p.axles[1].susp_pr_s_m = 0.5;
	assert_int_equal(wim_veh_params_check(&p, &diag), -EINVAL);
	assert_non_null(strstr(diag.msg, "axles[1].suspension.pr_s_m"));
	struct wim_veh *v = NULL;
	assert_int_equal(wim_veh_create(&p, NULL, &v, &diag), -EINVAL);
	assert_null(v);
	load("truck2", &p);
	double too_much = p.bodies[0].payload_max_kg + 1;
	assert_int_equal(wim_veh_create(&p, &too_much, &v, &diag), -EINVAL);
	assert_non_null(strstr(diag.msg, "payload"));
}

static void step_cost(void **state)
{
	struct wim_veh_params p;
	load("semi5", &p);
	struct wim_veh *v = create(&p, NULL);
	double z[WIM_VEH_MAX_AXLES] = { 0 }, z1[WIM_VEH_MAX_AXLES] = { 0.001, 0.001, 0, 0, 0 };
	const int n = 100000;
	struct timespec t0, t1;
	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (int k = 0; k < n; k++)
		wim_veh_step(v, 1e-4, k % 2 ? z1 : z, k % 2 ? z1 : z, k % 2 ? z : z1, k % 2 ? z : z1);
	clock_gettime(CLOCK_MONOTONIC, &t1);
	double ns = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / n;
	printf("semi5: %.0f ns per RK4 step\n", ns);
	wim_veh_free(v);
	load("truck3_17dof", &p);
	v = create(&p, NULL);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (int k = 0; k < n; k++)
		wim_veh_step(v, 1e-4, k % 2 ? z1 : z, k % 2 ? z1 : z, k % 2 ? z : z1, k % 2 ? z : z1);
	clock_gettime(CLOCK_MONOTONIC, &t1);
	ns = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / n;
	printf("truck3_17dof: %.0f ns per RK4 step\n", ns);
	wim_veh_free(v);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(files_load_and_check),
		cmocka_unit_test(static_loads_sum_to_weight),
		cmocka_unit_test(king_pin_statics),
		cmocka_unit_test(rest_stays_at_rest),
		cmocka_unit_test(semi5_step_bump),
		cmocka_unit_test(damper_asymmetry),
		cmocka_unit_test(damper_equivalent_slope),
		cmocka_unit_test(truck3_frequencies),
		cmocka_unit_test(truck17_modes),
		cmocka_unit_test(state_space_matches_time_domain),
		cmocka_unit_test(state_space_is_stable),
		cmocka_unit_test(bad_files),
		cmocka_unit_test(step_cost),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
