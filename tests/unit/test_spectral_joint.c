/* test_spectral_joint.c: the joint's own height profile through the linear vehicle model
 * (wim_spectral_joint, frequency domain by FFT) against the real vehicle model stepped over
 * the same profile on a flat road (wim_veh_step), and the physics of the term: no drop, no
 * load; twice the drop, twice the load; the profile itself. And the road's σ averaged over
 * the time on the joint (wim_spectral_vehicle_on_joint). */
#include <setjmp.h>
#include <stdbool.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include <math.h>
#include <stdlib.h>

#include "wim/sim/spectral.h"
#include "wim_build_config.h"
#include "vehicle_type.h"

#define TD_DX_M 1e-3 /* half the FFT grid's step: the reference resolves the profile better */

/* The time-domain reference: the real model from static equilibrium, stepped (RK4, heights
 * interpolated linearly within a step) over the profile under each wheel, with the means
 * weighted as wim_spectral_joint's (the rig's truth). ret_d per axle, ret_gross. */
static void time_domain(const struct wim_veh_params *p, const double *payload,
			const struct wim_joint_geometry *g, double v, double *ret_d, double *ret_gross)
{
	struct wim_veh *veh;
	assert_int_equal(wim_veh_create(p, payload, &veh, NULL), 0);
	int na = wim_veh_n_axles(veh);
	double pos[WIM_VEH_MAX_AXLES], st[2][WIM_VEH_MAX_AXLES], len[2][WIM_VEH_MAX_AXLES], len_max = 0;
	wim_veh_static_wheel_loads(veh, st[0], st[1]);
	for (int i = 0; i < na; i++) {
		int tps = p->axles[i].tyres_per_side == 2 ? 2 : 1;
		pos[i] = wim_veh_axle_pos_m(veh, i);
		for (int s = 0; s < 2; s++) {
			len[s][i] = wim_contact_length_m(st[s][i] / tps, p->axles[i].tyre_radius_m,
							 p->axles[i].tyre_k1_n_m);
			len_max = fmax(len_max, len[s][i]);
		}
	}
	struct wim_joint_surface surf;
	wim_joint_surface_at(g, g->gap_nominal_m, &surf);
	double reach = -surf.deck_end_x_m + 0.5 * len_max + 0.05, drop = g->lamella_drop_mm * 1e-3;
	double z0[2][WIM_VEH_MAX_AXLES] = { { 0 } }, z1[2][WIM_VEH_MAX_AXLES], f[2][WIM_VEH_MAX_AXLES];
	double sw[2][WIM_VEH_MAX_AXLES] = { { 0 } }, swf[2][WIM_VEH_MAX_AXLES] = { { 0 } };
	wim_veh_reset(veh, z0[0], z0[1]);
	long n = (long)ceil((2 * reach + pos[na - 1]) / TD_DX_M);
	double dt = TD_DX_M / v;
	for (long k = 1; k <= n; k++) {
		double xf = -reach + TD_DX_M * (double)k, share[2][WIM_VEH_MAX_AXLES];
		for (int i = 0; i < na; i++)
			for (int s = 0; s < 2; s++) {
				double x = xf - pos[i];
				z1[s][i] = share[s][i] = 0;
				if (fabs(x) < reach)
					wim_spectral_joint_height(&surf, drop, len[s][i], x, &z1[s][i],
								  &share[s][i]);
			}
		wim_veh_step(veh, dt, z0[0], z0[1], z1[0], z1[1]);
		memcpy(z0, z1, sizeof(z0));
		wim_veh_wheel_forces(veh, f[0], f[1]);
		for (int i = 0; i < na; i++)
			for (int s = 0; s < 2; s++) {
				sw[s][i] += share[s][i];
				swf[s][i] += share[s][i] * (f[s][i] - st[s][i]);
			}
	}
	double gm = 0, gs = 0;
	for (int i = 0; i < na; i++) {
		double m = 0;
		for (int s = 0; s < 2; s++)
			m += sw[s][i] > 0 ? swf[s][i] / sw[s][i] : 0;
		ret_d[i] = m / (st[0][i] + st[1][i]);
		gm += m;
		gs += st[0][i] + st[1][i];
	}
	*ret_gross = gm / gs;
	wim_veh_free(veh);
}

/* Largest |frequency − time domain| over the axles and the gross, in units of the static
 * load; prints both. */
static double compare(const char *what, const struct wim_spectral_joint_result *fd, const double *td,
		      double td_gross)
{
	char line[512];
	int l = snprintf(line, sizeof(line), "%-28s d (%%) fd/td:", what);
	double worst = fabs(fd->gross_rel - td_gross);
	for (int i = 0; i < fd->n_axles; i++) {
		l += snprintf(line + l, sizeof(line) - (size_t)l, " %+.2f/%+.2f", 100 * fd->axle_rel[i],
			      100 * td[i]);
		worst = fmax(worst, fabs(fd->axle_rel[i] - td[i]));
	}
	print_message("%s, gross %+.2f/%+.2f, worst |diff| %.2f %% of static (N = %ld)\n", line,
		      100 * fd->gross_rel, 100 * td_gross, 100 * worst, fd->n_fft);
	return worst;
}

static double max_abs_d(const struct wim_spectral_joint_result *r)
{
	double m = fabs(r->gross_rel);
	for (int i = 0; i < r->n_axles; i++)
		m = fmax(m, fabs(r->axle_rel[i]));
	return m;
}

/* With linear dampers the two methods solve the same linear problem: they must agree to the
 * discretisation (the FFT grid of 4 mm against RK4 on 1 mm; seen: < 0.005 % of static). The
 * degressive dampers respond more softly at low damper velocities than their slope d0 at rest,
 * which the linearisation uses: seen up to 0.10 % of static at 30 km/h, less at speed. */
#define LINEAR_TOL 0.0005 /* of the static load; d itself is 0.3-7 % */
#define DEGRESSIVE_TOL 0.002

static void against_time_domain(void **state)
{
	static const char *const types[] = { "semi5", "truck3" };
	static const double speeds_kmh[] = { 30, 90, 120 };
	struct wim_joint_geometry g;
	wim_joint_geometry_default(&g);
	for (size_t c = 0; c < WIM_ARRAY_SIZE(types); c++)
		for (int lin = 1; lin >= 0; lin--) {
			struct wim_veh_params p;
			double payload[WIM_VEH_MAX_BODIES];
			load_type(types[c], lin, &p, payload);
			for (size_t k = 0; k < WIM_ARRAY_SIZE(speeds_kmh); k++) {
				double v = speeds_kmh[k] / 3.6, td[WIM_VEH_MAX_AXLES], tg;
				struct wim_spectral_joint_result fd;
				assert_int_equal(wim_spectral_joint(&p, payload, &g, v, &fd), 0);
				assert_int_equal(fd.n_axles, p.n_axles);
				time_domain(&p, payload, &g, v, td, &tg);
				char what[64];
				snprintf(what, sizeof(what), "%s %s %.0f km/h", types[c],
					 lin ? "linear" : "degressive", speeds_kmh[k]);
				double worst = compare(what, &fd, td, tg);
				assert_true(max_abs_d(&fd) > 0.005); /* the term is there at all */
				assert_true(worst < (lin ? LINEAR_TOL : DEGRESSIVE_TOL));
			}
		}
}

static void physics(void **state)
{
	struct wim_veh_params p;
	double payload[WIM_VEH_MAX_BODIES];
	load_type("semi5", false, &p, payload);
	struct wim_joint_geometry g;
	wim_joint_geometry_default(&g);
	struct wim_joint_surface surf;
	wim_joint_surface_at(&g, g.gap_nominal_m, &surf);
	/* the profile: flat pavement far away, the lamellae's depth when the patch sits on one
	 * lamella only, in between shallower where it bridges a gap onto the pavement */
	double z, share;
	wim_spectral_joint_height(&surf, 2e-3, 0.2, 1.0, &z, &share);
	assert_true(z == 0 && share == 0);
	double xc = wim_joint_lamella_x_m(&g, g.gap_nominal_m, 1);
	wim_spectral_joint_height(&surf, 2e-3, 0.1, g.direction * xc, &z, &share);
	assert_true(fabs(z + 2e-3) < 1e-12 && fabs(share - 1) < 1e-12);
	wim_spectral_joint_height(&surf, 2e-3, 0.25, surf.deck_end_x_m * g.direction, &z, &share);
	assert_true(z < 0 && z > -2e-3 && share > 0 && share < 1);

	double v = 90 / 3.6;
	struct wim_spectral_joint_result r0, r2, r4;
	g.lamella_drop_mm = 0;
	assert_int_equal(wim_spectral_joint(&p, payload, &g, v, &r0), 0);
	g.lamella_drop_mm = 2;
	assert_int_equal(wim_spectral_joint(&p, payload, &g, v, &r2), 0);
	g.lamella_drop_mm = 4;
	assert_int_equal(wim_spectral_joint(&p, payload, &g, v, &r4), 0);
	assert_true(max_abs_d(&r0) < 1e-12); /* flush lamellae: the gaps alone change no height */
	assert_true(max_abs_d(&r2) > 0.01);
	/* linear in the drop */
	assert_true(fabs(r4.gross_rel - 2 * r2.gross_rel) < 1e-9);
	for (int i = 0; i < r2.n_axles; i++)
		assert_true(fabs(r4.axle_rel[i] - 2 * r2.axle_rel[i]) < 1e-9);
	/* the tyres drop into the joint: while on it, they carry less (the body cannot follow) */
	assert_true(r2.gross_rel < 0);
	/* bad arguments */
	assert_int_equal(wim_spectral_joint(&p, payload, &g, 0, &r0), -EINVAL);
	assert_int_equal(wim_spectral_joint(&p, payload, NULL, v, &r0), -EINVAL);
}

/* The road's σ averaged over each axle's time on the joint (wim_spectral_vehicle_on_joint): at
 * walking pace the crossing (about 0.6 s) filters the body modes, at speed it hardly changes
 * an axle's σ; without a joint it is wim_spectral_vehicle. */
static void road_on_joint(void **state)
{
	struct wim_veh_params p;
	double payload[WIM_VEH_MAX_BODIES];
	load_type("semi5", false, &p, payload);
	struct wim_joint_geometry g;
	wim_joint_geometry_default(&g);
	struct wim_road_params road;
	wim_road_params_default(&road);
	assert_int_equal(wim_iso8608_class_gd('A', &road.gd_n0_m3), 0);
	const double speeds_kmh[] = { 5, 120 };
	for (int c = 0; c < 2; c++) {
		double v = speeds_kmh[c] / 3.6;
		struct wim_spectral_result inst, avg, same;
		assert_int_equal(wim_spectral_vehicle(&p, payload, &road, v, 0, 0, &inst, NULL), 0);
		assert_int_equal(
			wim_spectral_vehicle_on_joint(&p, payload, &road, NULL, v, 0, 0, &same, NULL), 0);
		assert_int_equal(wim_spectral_vehicle_on_joint(&p, payload, &road, &g, v, 0, 0, &avg, NULL),
				 0);
		assert_true(same.gross_sigma_n == inst.gross_sigma_n);
		for (int i = 0; i < avg.n_axles; i++) {
			double q = avg.axle_sigma_n[i] / inst.axle_sigma_n[i];
			print_message("semi5, %3.0f km/h, axle %d: on the joint / instantaneous %.3f\n",
				      speeds_kmh[c], i + 1, q);
			/* walking pace: the tractor's axles lose their body bounce, the trailer's less */
			if (c == 0)
				assert_true(q < (i < 2 ? 0.6 : 0.95));
			else /* the short waves the patch and the lamellae average away */
				assert_true(q > 0.85 && q <= 1.0);
		}
	}
	g.n_lamellae = 0;
	struct wim_spectral_result r;
	assert_int_equal(wim_spectral_vehicle_on_joint(&p, payload, &road, &g, 10, 0, 0, &r, NULL), -EINVAL);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(physics),
		cmocka_unit_test(against_time_domain),
		cmocka_unit_test(road_on_joint),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
