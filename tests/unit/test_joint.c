/* test_joint.c: the lumped expansion-joint model: mode range, static equilibrium of the
 * bearing forces, the exact modal integrator against an independently assembled RK4
 * reference, free ringing and idling, the dead-weight preload, parameter files. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>
#include <complex.h>
#include <math.h>

#include "wim/linalg.h"
#include "wim/sim/joint.h"
#include "wim_build_config.h"

#define RATE_HZ 5000.0

static struct wim_joint *make_default(void)
{
	struct wim_joint_params p;
	wim_joint_params_default(&p);
	struct wim_joint *j = NULL;
	struct wim_diag d = { 0 };
	int r = wim_joint_create(&p, RATE_HZ, &j, &d);
	if (r)
		fprintf(stderr, "create: %s\n", d.msg);
	assert_int_equal(r, 0);
	return j;
}

static void dof_and_modes(void **state)
{
	struct wim_joint *j = make_default();
	assert_int_equal(wim_joint_n_dof(j), 21);
	assert_int_equal(wim_joint_n_bearings(j), 6);
	struct wim_mode m[64];
	int n = 0;
	assert_int_equal(wim_joint_modes(j, m, 64, &n), 0);
	assert_int_equal(n, 21);
	printf("  mode   f (Hz)   zeta    dominant (share)\n");
	for (int i = 0; i < n; i++) {
		printf("  %4d %8.1f %7.4f    %s (%.2f), %s (%.2f)\n", i + 1, m[i].f_hz, m[i].zeta,
		       m[i].dominant, m[i].share, m[i].second, m[i].second_share);
		assert_true(m[i].f_hz >= 98.0 - 1.0 && m[i].f_hz <= 986.0 + 5.0);
		assert_true(m[i].zeta >= 0.009 && m[i].zeta <= 0.075);
		if (i)
			assert_true(m[i].f_hz >= m[i - 1].f_hz);
		assert_true(m[i].share > 0 && m[i].share <= 1);
	}
	assert_true(fabs(m[0].f_hz - 98.0) < 1.5);
	assert_true(fabs(m[n - 1].f_hz - 986.0) < 5.0);
	assert_non_null(strstr(m[0].dominant, "lamella"));
	assert_non_null(strstr(m[n - 1].dominant, "bar"));
	assert_non_null(strstr(m[n - 1].dominant, "pitch"));
	/* a short max copies only what fits but reports the total */
	assert_int_equal(wim_joint_modes(j, m, 2, &n), 0);
	assert_int_equal(n, 21);
	wim_joint_free(j);
}

/* Lowest mode is the first lamella bending: a two-span shape with a node at the middle bar
 * and the two spans in antiphase, seen in the deflection after a blow to lamella 2. */
static void first_bending_shape(void **state)
{
	struct wim_joint *j = make_default();
	struct wim_mode m[32];
	int n;
	wim_joint_modes(j, m, 32, &n);
	double fd = m[0].f_hz * sqrt(1 - m[0].zeta * m[0].zeta);
	struct wim_joint_params p;
	wim_joint_params_default(&p);
	double yb = p.geom.bar_y_m[1], ya = 0.5 * (p.geom.bar_y_m[0] + yb),
	       yc = 0.5 * (yb + p.geom.bar_y_m[2]);
	double ys[3] = { ya, yb, yc };
	double complex acc[3] = { 0 };
	int ns = (int)(1.0 * RATE_HZ);
	for (int k = 0; k < ns; k++) {
		wim_joint_clear_loads(j);
		if (k == 1)
			wim_joint_add_load(j, 1, 1.1, 1e4);
		wim_joint_step(j);
		double t = k / RATE_HZ, win = 0.5 - 0.5 * cos(2 * M_PI * k / ns);
		for (int i = 0; i < 3; i++)
			acc[i] += win * wim_joint_deflection_m(j, 1, ys[i]) * cexp(-2 * M_PI * I * fd * t);
	}
	printf("  bending %.1f Hz: |W| span1 %.3g, middle bar %.3g, span2 %.3g; phase(span2/span1) %.0f "
	       "deg\n",
	       fd, cabs(acc[0]), cabs(acc[1]), cabs(acc[2]), carg(acc[2] / acc[0]) * 180 / M_PI);
	assert_true(m[0].f_hz > 95.0 && m[0].f_hz < 105.0);
	assert_true(cabs(acc[1]) < 0.2 * cabs(acc[0]));
	assert_true(cabs(acc[2]) > 0.5 * cabs(acc[0]));
	assert_true(fabs(carg(acc[2] / acc[0])) > 0.8 * M_PI);
	wim_joint_free(j);
}

static void check_equilibrium(const double *r_n, double f_n, double y_m, int lamella, const char *what)
{
	struct wim_joint_params p;
	wim_joint_params_default(&p);
	const struct wim_joint_geometry *g = &p.geom;
	double sum = 0, mx = 0, my = 0;
	for (int b = 0; b < g->n_bars; b++)
		for (int e = 0; e < 2; e++) {
			double r = r_n[2 * b + e];
			double x =
				wim_joint_bearing_x_m(g, g->gap_nominal_m, e ? WIM_END_REAR : WIM_END_FRONT);
			sum += r;
			mx += r * g->bar_y_m[b];
			my += r * x;
		}
	double xj = wim_joint_lamella_x_m(g, g->gap_nominal_m, lamella);
	printf("  %s: sum %.6g N (load %.6g), moment x %.6g (%.6g), moment y %.6g (%.6g) N*m\n", what, sum,
	       f_n, mx, f_n * y_m, my, f_n * xj);
	assert_true(fabs(sum - f_n) < 0.005 * fabs(f_n));
	assert_true(fabs(mx - f_n * y_m) < 0.005 * fabs(f_n * y_m));
	/* x_j is 0 for the middle lamella: the tolerance is 0.5 % of F times a lamella pitch */
	assert_true(fabs(my - f_n * xj) < 0.005 * fabs(f_n) * fmax(fabs(xj), 0.2));
}

static void static_equilibrium(void **state)
{
	struct wim_joint *j = make_default();
	const double f = 5e4, y = 1.2;
	const int lam = 1;
	double pre[WIM_JOINT_MAX_BEARINGS], r[WIM_JOINT_MAX_BEARINGS], infl[WIM_JOINT_MAX_BEARINGS];
	wim_joint_preload(j, pre);
	for (int k = 0; k < (int)(4.0 * RATE_HZ); k++) {
		wim_joint_clear_loads(j);
		wim_joint_add_load(j, lam, y, f);
		wim_joint_step(j);
	}
	wim_joint_bearing_forces(j, r);
	for (int o = 0; o < 6; o++)
		r[o] -= pre[o];
	check_equilibrium(r, f, y, lam, "stepped");
	assert_false(wim_joint_idle(j));

	assert_int_equal(wim_joint_static_influence(j, lam, y, infl), 0);
	for (int o = 0; o < 6; o++) {
		infl[o] *= f;
		assert_true(fabs(infl[o] - r[o]) < 1e-6 * f);
	}
	check_equilibrium(infl, f, y, lam, "influence");
	/* off-centre lamella and an eccentric load too */
	assert_int_equal(wim_joint_static_influence(j, 0, 3.4, infl), 0);
	check_equilibrium(infl, 1.0, 3.4, 0, "influence lamella 1, y 3.4");
	/* outside the segment: clamped to its edge */
	double edge[WIM_JOINT_MAX_BEARINGS];
	assert_int_equal(wim_joint_static_influence(j, 2, -0.5, infl), 0);
	assert_int_equal(wim_joint_static_influence(j, 2, 0.0, edge), 0);
	for (int o = 0; o < 6; o++)
		assert_true(infl[o] == edge[o]);
	assert_int_equal(wim_joint_static_influence(j, 3, 1.0, infl), -EINVAL);
	wim_joint_free(j);
}

/* ---- independent reference: the same model assembled here, advanced by RK4 ---- */

#define N 21
#define NL 3
#define NB 3

static double lagr(int k, double s)
{
	double v = 1;
	for (int m = 0; m < 5; m++)
		if (m != k)
			v *= (s - m / 4.0) / ((k - m) / 4.0);
	return v;
}

/* second derivative in s of the Lagrange basis function k, term by term */
static double lagr_d2(int k, double s)
{
	double den = 1, sum = 0;
	for (int m = 0; m < 5; m++)
		if (m != k)
			den *= (k - m) / 4.0;
	for (int a = 0; a < 5; a++)
		for (int b = 0; b < 5; b++) {
			if (a == k || b == k || a == b)
				continue;
			double prod = 1;
			for (int m = 0; m < 5; m++)
				if (m != k && m != a && m != b)
					prod *= s - m / 4.0;
			sum += prod;
		}
	return sum / den;
}

struct ref {
	double M[N * N], K[N * N], C[N * N], Minv[N * N];
	double gk[2 * NB][N], gc[2 * NB][N];
};

static void ref_build(const struct wim_joint_params *p, struct ref *s)
{
	const struct wim_joint_geometry *g = &p->geom;
	double L = g->segment_length_m, Kb[N * N] = { 0 };
	memset(s, 0, sizeof(*s));
	/* composite Simpson, 2000 intervals: a different quadrature from the library's */
	const int ni = 2000;
	for (int a = 0; a < 5; a++)
		for (int b = 0; b < 5; b++) {
			double im = 0, ik = 0;
			for (int i = 0; i <= ni; i++) {
				double sv = (double)i / ni, w = (i == 0 || i == ni) ? 1 : (i % 2 ? 4 : 2);
				im += w * lagr(a, sv) * lagr(b, sv);
				ik += w * lagr_d2(a, sv) * lagr_d2(b, sv);
			}
			im /= 3.0 * ni;
			ik /= 3.0 * ni;
			for (int l = 0; l < NL; l++) {
				int i = l * 5 + a, k = l * 5 + b;
				s->M[i * N + k] = p->lamella_mass_kg_m * L * im;
				Kb[i * N + k] = p->lamella_ei_nm2 / (L * L * L) * ik;
			}
		}
	memcpy(s->K, Kb, sizeof(Kb));
	double xf = wim_joint_bearing_x_m(g, g->gap_nominal_m, WIM_END_FRONT);
	double xr = wim_joint_bearing_x_m(g, g->gap_nominal_m, WIM_END_REAR), xc = 0.5 * (xf + xr);
	for (int b = 0; b < NB; b++) {
		int z = 15 + 2 * b, t = z + 1;
		s->M[z * N + z] = p->bar_mass_kg;
		s->M[t * N + t] = p->bar_pitch_inertia_kgm2;
		for (int l = 0; l < NL; l++) {
			double v[N] = { 0 };
			for (int k = 0; k < 5; k++)
				v[l * 5 + k] = lagr(k, g->bar_y_m[b] / L);
			v[z] = -1;
			v[t] = -(wim_joint_lamella_x_m(g, g->gap_nominal_m, l) - xc);
			for (int a = 0; a < N; a++)
				for (int c = 0; c < N; c++) {
					s->K[a * N + c] += p->mount_lb_k_n_m * v[a] * v[c];
					s->C[a * N + c] += p->mount_lb_c_ns_m * v[a] * v[c];
				}
		}
		for (int e = 0; e < 2; e++) {
			double v[N] = { 0 }, k = e ? p->mount_br_k_n_m : p->mount_bb_k_n_m;
			double c = e ? p->mount_br_c_ns_m : p->mount_bb_c_ns_m;
			v[z] = 1;
			v[t] = (e ? xr : xf) - xc;
			for (int a = 0; a < N; a++) {
				s->gk[2 * b + e][a] = k * v[a];
				s->gc[2 * b + e][a] = c * v[a];
				for (int d = 0; d < N; d++) {
					s->K[a * N + d] += k * v[a] * v[d];
					s->C[a * N + d] += c * v[a] * v[d];
				}
			}
		}
	}
	/* structural damping β·K_bend, β = 2ζ/ω at the first mode that is mostly bending */
	double w[N], V[N * N];
	assert_int_equal(wim_la_sym_eig(N, s->K, s->M, w, V), 0);
	double omega = 0;
	for (int m = 0; m < N && omega == 0; m++) {
		double eb = 0;
		for (int a = 0; a < N; a++)
			for (int c = 0; c < N; c++)
				eb += V[a * N + m] * Kb[a * N + c] * V[c * N + m];
		if (eb / w[m] >= 0.5)
			omega = sqrt(w[m]);
	}
	assert_true(omega > 0);
	for (int i = 0; i < N * N; i++)
		s->C[i] += 2 * p->lamella_zeta / omega * Kb[i];
	double eye[N * N] = { 0 };
	for (int i = 0; i < N; i++)
		eye[i * N + i] = 1;
	assert_int_equal(wim_la_solve(N, N, s->M, eye, s->Minv), 0);
}

static void ref_deriv(const struct ref *s, const double *q, const double *v, const double *f, double *ret_a)
{
	double r[N];
	for (int i = 0; i < N; i++) {
		r[i] = f[i];
		for (int k = 0; k < N; k++)
			r[i] -= s->K[i * N + k] * q[k] + s->C[i * N + k] * v[k];
	}
	for (int i = 0; i < N; i++) {
		ret_a[i] = 0;
		for (int k = 0; k < N; k++)
			ret_a[i] += s->Minv[i * N + k] * r[k];
	}
}

static void ref_loads(double t, double L, double *ret_f, double *ret_a1, double *ret_a2)
{
	/* two smooth (haversine) pulses: 50 kN on lamella 2 at 1.2 m, 4 ms, and 30 kN on
	 * lamella 1 at 3.0 m, 6 ms, starting 2 ms later */
	double a1 = 0, a2 = 0;
	if (t > 0.001 && t < 0.005)
		a1 = 5e4 * 0.5 * (1 - cos(2 * M_PI * (t - 0.001) / 0.004));
	if (t > 0.003 && t < 0.009)
		a2 = 3e4 * 0.5 * (1 - cos(2 * M_PI * (t - 0.003) / 0.006));
	memset(ret_f, 0, sizeof(double) * N);
	for (int k = 0; k < 5; k++) {
		ret_f[5 + k] += a1 * lagr(k, 1.2 / L);
		ret_f[k] += a2 * lagr(k, 3.0 / L);
	}
	*ret_a1 = a1;
	*ret_a2 = a2;
}

static void exact_vs_rk4(void **state)
{
	struct wim_joint_params p;
	wim_joint_params_default(&p);
	struct ref *s = calloc(1, sizeof(*s));
	assert_non_null(s);
	ref_build(&p, s);
	struct wim_joint *j = make_default();
	double pre[6], out[6], L = p.geom.segment_length_m, h = 1 / RATE_HZ;
	wim_joint_preload(j, pre);
	const int sub = 20, ns = (int)(0.1 * RATE_HZ);
	double q[N] = { 0 }, v[N] = { 0 }, f0[N], f1[N], a1, a2;
	double max_ref = 0, max_err = 0, max_defl = 0, max_derr = 0;
	ref_loads(0, L, f0, &a1, &a2);
	for (int k = 1; k <= ns; k++) {
		ref_loads(k * h, L, f1, &a1, &a2);
		/* the loads are linear between samples in both integrators */
		for (int ss = 0; ss < sub; ss++) {
			double dt = h / sub, fa[N], fm[N], fb[N];
			double ta = (double)ss / sub, tm = (ss + 0.5) / sub, tb = (ss + 1.0) / sub;
			for (int i = 0; i < N; i++) {
				fa[i] = f0[i] + (f1[i] - f0[i]) * ta;
				fm[i] = f0[i] + (f1[i] - f0[i]) * tm;
				fb[i] = f0[i] + (f1[i] - f0[i]) * tb;
			}
			double k1q[N], k1v[N], k2q[N], k2v[N], k3q[N], k3v[N], k4q[N], k4v[N], qt[N], vt[N];
			memcpy(k1q, v, sizeof(v));
			ref_deriv(s, q, v, fa, k1v);
			for (int i = 0; i < N; i++) {
				qt[i] = q[i] + 0.5 * dt * k1q[i];
				vt[i] = v[i] + 0.5 * dt * k1v[i];
			}
			memcpy(k2q, vt, sizeof(vt));
			ref_deriv(s, qt, vt, fm, k2v);
			for (int i = 0; i < N; i++) {
				qt[i] = q[i] + 0.5 * dt * k2q[i];
				vt[i] = v[i] + 0.5 * dt * k2v[i];
			}
			memcpy(k3q, vt, sizeof(vt));
			ref_deriv(s, qt, vt, fm, k3v);
			for (int i = 0; i < N; i++) {
				qt[i] = q[i] + dt * k3q[i];
				vt[i] = v[i] + dt * k3v[i];
			}
			memcpy(k4q, vt, sizeof(vt));
			ref_deriv(s, qt, vt, fb, k4v);
			for (int i = 0; i < N; i++) {
				q[i] += dt / 6 * (k1q[i] + 2 * k2q[i] + 2 * k3q[i] + k4q[i]);
				v[i] += dt / 6 * (k1v[i] + 2 * k2v[i] + 2 * k3v[i] + k4v[i]);
			}
		}
		memcpy(f0, f1, sizeof(f1));
		wim_joint_clear_loads(j);
		if (a1 != 0)
			wim_joint_add_load(j, 1, 1.2, a1);
		if (a2 != 0)
			wim_joint_add_load(j, 0, 3.0, a2);
		wim_joint_step(j);
		wim_joint_bearing_forces(j, out);
		for (int o = 0; o < 6; o++) {
			double r = 0;
			for (int i = 0; i < N; i++)
				r += s->gk[o][i] * q[i] + s->gc[o][i] * v[i];
			max_ref = fmax(max_ref, fabs(r));
			max_err = fmax(max_err, fabs(out[o] - pre[o] - r));
		}
		for (int l = 0; l < 3; l++)
			for (int yi = 0; yi <= 6; yi++) {
				double y = yi * L / 6, w = 0;
				for (int kk = 0; kk < 5; kk++)
					w += lagr(kk, y / L) * q[l * 5 + kk];
				max_defl = fmax(max_defl, fabs(w));
				max_derr = fmax(max_derr, fabs(wim_joint_deflection_m(j, l, y) - w));
			}
	}
	printf("  bearings: max |dynamic force| %.4g N, max error %.3g N (%.2g relative)\n", max_ref, max_err,
	       max_err / max_ref);
	printf("  deflection: max %.4g m, max error %.3g m (%.2g relative)\n", max_defl, max_derr,
	       max_derr / max_defl);
	assert_true(max_ref > 1e3);
	assert_true(max_err < 1e-3 * max_ref);
	assert_true(max_derr < 1e-3 * max_defl);
	wim_joint_free(j);
	free(s);
}

/* Hann-windowed DFT amplitude of the free ringing (after the blow) at f */
static double ring_amplitude(const double *x, int ns, double f)
{
	double complex acc = 0;
	for (int k = 10; k < ns; k++)
		acc += (0.5 - 0.5 * cos(2 * M_PI * (k - 10) / (ns - 10))) * x[k] *
		       cexp(-2 * M_PI * I * f * k / RATE_HZ);
	return cabs(acc);
}

static void impulse_ringing(void **state)
{
	struct wim_joint *j = make_default();
	struct wim_mode m[32];
	int n;
	wim_joint_modes(j, m, 32, &n);
	double pre[6], r[6], psum = 0;
	wim_joint_preload(j, pre);
	for (int o = 0; o < 6; o++)
		psum += pre[o];
	assert_true(wim_joint_idle(j));
	const int ns = (int)(0.5 * RATE_HZ);
	double *x = calloc((size_t)ns, sizeof(double));
	assert_non_null(x);
	double early = 0, late = 0;
	for (int k = 0; k < ns; k++) {
		wim_joint_clear_loads(j);
		if (k == 1)
			wim_joint_add_load(j, 1, 1.6, 2e4);
		if (k == 1)
			assert_false(wim_joint_idle(j));
		wim_joint_step(j);
		wim_joint_bearing_forces(j, r);
		double sum = -psum;
		for (int o = 0; o < 6; o++)
			sum += r[o];
		x[k] = sum;
		if (k > 10 && k < 60)
			early = fmax(early, fabs(sum));
		if (k > ns - 50)
			late = fmax(late, fabs(sum));
	}
	assert_false(wim_joint_idle(j));
	/* dominant frequency of the free ringing (Hann-windowed DFT, 0.25 Hz grid) */
	double best_f = 0, best_a = 0;
	for (double f = 50; f < 1200; f += 0.25) {
		double a = ring_amplitude(x, ns, f);
		if (a > best_a) {
			best_a = a;
			best_f = f;
		}
	}
	/* the mode it belongs to */
	int best_m = 0;
	for (int i = 1; i < n; i++)
		if (fabs(m[i].f_hz - best_f) < fabs(m[best_m].f_hz - best_f))
			best_m = i;
	double fd = m[best_m].f_hz * sqrt(1 - m[best_m].zeta * m[best_m].zeta);
	printf("  ringing at %.2f Hz: mode %d (%.2f Hz damped, zeta %.4f, %s); early %.4g N, late %.3g N\n",
	       best_f, best_m + 1, fd, m[best_m].zeta, m[best_m].dominant, early, late);
	assert_true(fabs(best_f - fd) < fmax(0.5, m[best_m].zeta * fd));
	/* it is the lowest strongly excited one: the bending modes below it barely load the bars */
	assert_true(m[best_m].f_hz < 200.0);
	for (int i = 0; i < best_m; i++) {
		double fi = m[i].f_hz * sqrt(1 - m[i].zeta * m[i].zeta), a = ring_amplitude(x, ns, fi);
		printf("  below: mode %d at %.2f Hz has %.3f of the peak\n", i + 1, fi, a / best_a);
		assert_true(a < 0.3 * best_a);
	}
	assert_true(late < 0.05 * early);
	/* decays to idle within a few seconds */
	int k_idle = -1;
	for (int k = 0; k < (int)(10 * RATE_HZ); k++) {
		wim_joint_clear_loads(j);
		wim_joint_step(j);
		if (wim_joint_idle(j)) {
			k_idle = k;
			break;
		}
	}
	printf("  idle after %.2f s more\n", k_idle / RATE_HZ);
	assert_true(k_idle > 0);
	wim_joint_bearing_forces(j, r);
	for (int o = 0; o < 6; o++)
		assert_true(fabs(r[o] - pre[o]) < 1e-3);
	/* stepping on goes to exact rest; then the outputs are the preload */
	for (int k = 0; k < (int)(10 * RATE_HZ); k++)
		wim_joint_step(j);
	wim_joint_bearing_forces(j, r);
	for (int o = 0; o < 6; o++)
		assert_true(r[o] == pre[o]);
	assert_true(wim_joint_deflection_m(j, 1, 1.0) == 0.0);
	/* reset from a loaded state */
	wim_joint_add_load(j, 0, 1.0, 1e4);
	wim_joint_step(j);
	assert_false(wim_joint_idle(j));
	wim_joint_reset(j);
	assert_true(wim_joint_idle(j));
	free(x);
	wim_joint_free(j);
}

static void preload(void **state)
{
	struct wim_joint_params p;
	wim_joint_params_default(&p);
	struct wim_joint *j = make_default();
	double pre[6], sum = 0;
	wim_joint_preload(j, pre);
	for (int o = 0; o < 6; o++) {
		assert_true(pre[o] > 0);
		sum += pre[o];
	}
	double w = (p.geom.n_lamellae * p.lamella_mass_kg_m * p.geom.segment_length_m +
		    p.geom.n_bars * p.bar_mass_kg) *
		   p.gravity_m_s2;
	printf("  preload %.2f N, weight %.2f N; per bearing:", sum, w);
	for (int o = 0; o < 6; o++)
		printf(" %.1f", pre[o]);
	printf("\n");
	assert_true(fabs(sum - w) < 1e-9 * w);
	/* at rest the load cells read exactly the preload */
	double r[6];
	wim_joint_bearing_forces(j, r);
	assert_memory_equal(r, pre, sizeof(r));
	wim_joint_free(j);
}

static int parse_text(const char *text, struct wim_joint_params *ret, struct wim_diag *d)
{
	struct wim_ydoc *doc;
	int r = wim_ydoc_load_string("j.yaml", text, strlen(text), &doc, d);
	if (r)
		return r;
	struct wim_yctx c;
	wim_yctx_init(&c, doc, d);
	r = wim_joint_params_parse(&c, wim_ydoc_root(doc), ret);
	wim_ydoc_free(doc);
	return r;
}

static bool same_params(const struct wim_joint_params *a, const struct wim_joint_params *b)
{
	const struct wim_joint_geometry *ga = &a->geom, *gb = &b->geom;
	bool same = ga->n_lamellae == gb->n_lamellae && ga->lamella_width_m == gb->lamella_width_m &&
		    ga->gap_nominal_m == gb->gap_nominal_m && ga->segment_length_m == gb->segment_length_m &&
		    ga->segment_y0_m == gb->segment_y0_m && ga->n_bars == gb->n_bars &&
		    ga->bar_end_offset_m == gb->bar_end_offset_m &&
		    ga->lamella_drop_mm == gb->lamella_drop_mm && ga->direction == gb->direction;
	for (int i = 0; i < WIM_MAX_BARS; i++)
		same = same && ga->bar_y_m[i] == gb->bar_y_m[i];
#define F(f) (a->f == b->f)
	return same && F(lamella_mass_kg_m) && F(lamella_ei_nm2) && F(lamella_zeta) && F(bar_mass_kg) &&
	       F(bar_pitch_inertia_kgm2) && F(mount_lb_k_n_m) && F(mount_lb_c_ns_m) && F(mount_bb_k_n_m) &&
	       F(mount_bb_c_ns_m) && F(mount_br_k_n_m) && F(mount_br_c_ns_m) && F(gravity_m_s2);
#undef F
}

static void parameter_files(void **state)
{
	struct wim_joint_params def, p;
	wim_joint_params_default(&def);
	struct wim_diag d = { 0 };

	/* the shipped file is the default set */
	struct wim_ydoc *doc;
	assert_int_equal(wim_ydoc_load_file(WIM_SOURCE_ROOT "/config/joints/default.yaml", &doc, &d), 0);
	struct wim_yctx c;
	wim_yctx_init(&c, doc, &d);
	memset(&p, 0, sizeof(p));
	assert_int_equal(wim_joint_params_parse(&c, wim_ydoc_root(doc), &p), 0);
	wim_ydoc_free(doc);
	assert_true(same_params(&p, &def));

	/* missing keys keep the defaults */
	assert_int_equal(parse_text("mount_lb_k_n_m: 5.0e7\nbar_y_m: [0.5, 3.2]\n", &p, &d), 0);
	assert_true(p.mount_lb_k_n_m == 5.0e7);
	assert_int_equal(p.geom.n_bars, 2);
	assert_true(p.geom.bar_y_m[1] == 3.2 && p.geom.bar_y_m[2] == 0);
	assert_true(p.lamella_ei_nm2 == def.lamella_ei_nm2);
	struct wim_joint *j;
	assert_int_equal(wim_joint_create(&p, RATE_HZ, &j, &d), 0);
	assert_int_equal(wim_joint_n_dof(j), 19);
	wim_joint_free(j);

	char buf[600];
	memset(&p, 0, sizeof(p));
	struct wim_joint_params untouched;
	memset(&untouched, 0, sizeof(untouched));
	assert_int_equal(parse_text("lamella_zeta: 0.01\nmount_bb_k_n_m: -2.0e8\n", &p, &d), -EINVAL);
	printf("  %s\n", wim_diag_format(&d, buf, sizeof(buf)));
	assert_string_equal(d.file, "j.yaml");
	assert_int_equal(d.line, 2);
	assert_int_equal(d.column, 17);
	assert_non_null(strstr(d.msg, "mount_bb_k_n_m"));
	assert_memory_equal(&p, &untouched, sizeof(p));

	assert_int_equal(
		parse_text("segment_length_m: 3.75\nbar_y_m:\n  - 0.45\n  - 1.875\n  - 4.1\n", &p, &d),
		-EINVAL);
	printf("  %s\n", wim_diag_format(&d, buf, sizeof(buf)));
	assert_int_equal(d.line, 5);
	assert_int_equal(d.column, 5);
	assert_non_null(strstr(d.msg, "bar_y_m"));

	assert_int_equal(parse_text("lamella_ei_nm2: stiff\n", &p, &d), -EINVAL);
	assert_int_equal(d.line, 1);
	assert_non_null(strstr(d.msg, "lamella_ei_nm2"));
	assert_int_equal(parse_text("lamella_mass_kg: 55\n", &p, &d), -EINVAL);
	assert_non_null(strstr(d.msg, "unknown key 'lamella_mass_kg'"));
	assert_int_equal(parse_text("direction: 0\n", &p, &d), -EINVAL);
	assert_non_null(strstr(d.msg, "direction"));

	/* the check names the parameter too */
	p = def;
	p.mount_lb_k_n_m = -1;
	assert_int_equal(wim_joint_params_check(&p, &d), -EINVAL);
	assert_non_null(strstr(d.msg, "mount_lb_k_n_m"));
	assert_int_equal(wim_joint_create(&p, RATE_HZ, &j, &d), -EINVAL);
	p = def;
	p.geom.bar_y_m[2] = 4.0;
	assert_int_equal(wim_joint_params_check(&p, &d), -EINVAL);
	assert_non_null(strstr(d.msg, "bar_y_m"));
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(dof_and_modes),      cmocka_unit_test(first_bending_shape),
		cmocka_unit_test(static_equilibrium), cmocka_unit_test(exact_vs_rk4),
		cmocka_unit_test(impulse_ringing),    cmocka_unit_test(preload),
		cmocka_unit_test(parameter_files),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
