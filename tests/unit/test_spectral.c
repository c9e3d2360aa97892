/* test_spectral.c: the spectral method (seed 000) against closed forms and against long
 * time-domain runs of the same linear models on synthesised roads: a pair of quarter cars
 * and a two-axle half car, whose axles see the road in or out of phase at particular speeds;
 * then against wim_spectral_time_domain on the real vehicle models (truck3, semi5 with linear
 * dampers, truck3_17dof; truck3 with its degressive dampers reported); and the averaging window
 * (a single mode against sinc², moving averages of the time-domain forces). */
#include <setjmp.h>
#include <stdbool.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include <complex.h>
#include <math.h>
#include <stdlib.h>

#include "wim/sim/spectral.h"
#include "wim_build_config.h"
#include "vehicle_type.h"

#define MAX_X 16

/* ---- fixtures: linear models written as x' = f(x, u, u'), y = g(x, u, u'), probed column by
 * column into a wim_veh_ss (they are linear, so the probing is exact) ---- */

struct model {
	int nx, nu;
	const void *par;
	void (*eval)(const void *par, const double *x, const double *u, const double *du, double *ret_xdot,
		     double *ret_y);
};

static void ss_from_model(const struct model *m, struct wim_veh_ss *ss)
{
	int nx = m->nx, nu = m->nu, ny = nu;
	*ss = (struct wim_veh_ss){ .nx = nx, .nu = nu, .ny = ny };
	ss->A = calloc((size_t)nx * nx, sizeof(double));
	ss->B0 = calloc((size_t)nx * nu, sizeof(double));
	ss->B1 = calloc((size_t)nx * nu, sizeof(double));
	ss->C = calloc((size_t)ny * nx, sizeof(double));
	ss->D0 = calloc((size_t)ny * nu, sizeof(double));
	ss->D1 = calloc((size_t)ny * nu, sizeof(double));
	assert_true(ss->A && ss->B0 && ss->B1 && ss->C && ss->D0 && ss->D1);
	double x[MAX_X], u[MAX_X], du[MAX_X], xd[MAX_X], y[MAX_X];
	for (int col = 0; col < nx + 2 * nu; col++) {
		memset(x, 0, sizeof(x));
		memset(u, 0, sizeof(u));
		memset(du, 0, sizeof(du));
		if (col < nx)
			x[col] = 1;
		else if (col < nx + nu)
			u[col - nx] = 1;
		else
			du[col - nx - nu] = 1;
		m->eval(m->par, x, u, du, xd, y);
		for (int i = 0; i < nx; i++) {
			if (col < nx)
				ss->A[i * nx + col] = xd[i];
			else if (col < nx + nu)
				ss->B0[i * nu + col - nx] = xd[i];
			else
				ss->B1[i * nu + col - nx - nu] = xd[i];
		}
		for (int i = 0; i < ny; i++) {
			if (col < nx)
				ss->C[i * nx + col] = y[i];
			else if (col < nx + nu)
				ss->D0[i * nu + col - nx] = y[i];
			else
				ss->D1[i * nu + col - nx - nu] = y[i];
		}
	}
}

static void ss_release(struct wim_veh_ss *ss)
{
	free(ss->A);
	free(ss->B0);
	free(ss->B1);
	free(ss->C);
	free(ss->D0);
	free(ss->D1);
}

/* Left and right quarter cars of one truck wheel each (independent): states per side
 * [z_body, z_axle, v_body, v_axle]; the tyre force k_t(u − z_a) + c_t(u' − v_a). */
struct quarter {
	double ms, mu, ks, cs, kt, ct;
};

static void quarter_eval(const void *vp, const double *x, const double *u, const double *du, double *xd,
			 double *y)
{
	const struct quarter *q = vp;
	for (int s = 0; s < 2; s++) {
		const double *xs = x + 4 * s;
		double fs = q->ks * (xs[0] - xs[1]) + q->cs * (xs[2] - xs[3]);
		double ft = q->kt * (u[s] - xs[1]) + q->ct * (du[s] - xs[3]);
		xd[4 * s + 0] = xs[2];
		xd[4 * s + 1] = xs[3];
		xd[4 * s + 2] = -fs / q->ms;
		xd[4 * s + 3] = (fs + ft) / q->mu;
		y[s] = ft;
	}
}

/* Planar two-axle half car (body bounce and pitch, two axles): the axle sees the mean of its
 * left and right road heights and its load is split equally between the wheels, as in the
 * planar models of seed 001. */
struct halfcar {
	double mb, jb, x[2]; /* axle positions from the CG, forward positive */
	double mu[2], ks[2], cs[2], kt[2];
};

static void halfcar_eval(const void *vp, const double *x, const double *u, const double *du, double *xd,
			 double *y)
{
	const struct halfcar *h = vp;
	double fz = 0, mth = 0;
	for (int i = 0; i < 2; i++) {
		double d = x[0] + h->x[i] * x[1] - x[2 + i];
		double dd = x[4] + h->x[i] * x[5] - x[6 + i];
		double fs = h->ks[i] * d + h->cs[i] * dd;
		double ft = h->kt[i] * (0.5 * (u[2 * i] + u[2 * i + 1]) - x[2 + i]);
		fz -= fs;
		mth -= h->x[i] * fs;
		xd[2 + i] = x[6 + i];
		xd[6 + i] = (fs + ft) / h->mu[i];
		y[2 * i] = y[2 * i + 1] = 0.5 * ft;
	}
	xd[0] = x[4];
	xd[1] = x[5];
	xd[4] = fz / h->mb;
	xd[5] = mth / h->jb;
}

/* Sign of the axle delay: y_L0 = u_L0 − lowpass(u_L1) with τ = a/v. For long waves
 * H ≈ jω(a/v + τ) with the right delay and ≈ jω(τ − a/v) = 0 with the wrong one. */
struct delay_probe {
	double tau;
};

static void delay_probe_eval(const void *vp, const double *x, const double *u, const double *du, double *xd,
			     double *y)
{
	const struct delay_probe *d = vp;
	xd[0] = (u[2] - x[0]) / d->tau;
	y[0] = u[0] - x[0];
	y[1] = y[2] = y[3] = 0;
}

static const struct quarter truck_wheel = {
	.ms = 4000,
	.mu = 400,
	.ks = 400e3,
	.cs = 16e3,
	.kt = 1.6e6,
	.ct = 0,
};

/* ---- time-domain reference: RK4 of the state space at 1 kHz, road heights interpolated
 * linearly within a step (as wim_veh_step does), first seconds discarded ---- */

struct td_result {
	double wheel_sigma_n[2 * WIM_VEH_MAX_AXLES];
	double axle_sigma_n[WIM_VEH_MAX_AXLES];
	double gross_sigma_n;
};

static void ss_deriv(const struct wim_veh_ss *ss, const double *x, const double *u, const double *du,
		     double *xd)
{
	for (int i = 0; i < ss->nx; i++) {
		double s = 0;
		for (int j = 0; j < ss->nx; j++)
			s += ss->A[i * ss->nx + j] * x[j];
		for (int j = 0; j < ss->nu; j++)
			s += ss->B0[i * ss->nu + j] * u[j] + ss->B1[i * ss->nu + j] * du[j];
		xd[i] = s;
	}
}

static void road_inputs(const struct wim_road_profile *r, int na, const double *apos, double x_front,
			double *u)
{
	for (int i = 0; i < na; i++)
		for (int s = 0; s < 2; s++)
			u[2 * i + s] = wim_road_height(r, s, x_front - apos[i]);
}

/* ret_y: NULL, or every output after settling, one row of nu per step (for the windows) */
static void time_domain_rec(const struct wim_veh_ss *ss, int na, const double *apos,
			    const struct wim_road_profile *r, double speed, double t_settle, double t_total,
			    struct td_result *ret, double *ret_y)
{
	const double dt = 1e-3;
	int nx = ss->nx, nu = ss->nu;
	double x[MAX_X] = { 0 }, u0[MAX_X], u1[MAX_X], um[MAX_X], du[MAX_X], k[4][MAX_X], xt[MAX_X], y[MAX_X];
	double sum[3 * WIM_VEH_MAX_AXLES + 1] = { 0 }, sum2[3 * WIM_VEH_MAX_AXLES + 1] = { 0 };
	long cnt = 0;
	double x_front = r->x0_m + apos[na - 1] + 1.0;
	long steps = lround(t_total / dt), settle = lround(t_settle / dt);
	assert_true(x_front + speed * t_total < r->x0_m + (r->n - 1) * r->dx_m);
	road_inputs(r, na, apos, x_front, u0);
	for (long n = 0; n < steps; n++) {
		road_inputs(r, na, apos, x_front + speed * dt, u1);
		for (int j = 0; j < nu; j++) {
			um[j] = 0.5 * (u0[j] + u1[j]);
			du[j] = (u1[j] - u0[j]) / dt;
		}
		ss_deriv(ss, x, u0, du, k[0]);
		for (int i = 0; i < nx; i++)
			xt[i] = x[i] + 0.5 * dt * k[0][i];
		ss_deriv(ss, xt, um, du, k[1]);
		for (int i = 0; i < nx; i++)
			xt[i] = x[i] + 0.5 * dt * k[1][i];
		ss_deriv(ss, xt, um, du, k[2]);
		for (int i = 0; i < nx; i++)
			xt[i] = x[i] + dt * k[2][i];
		ss_deriv(ss, xt, u1, du, k[3]);
		for (int i = 0; i < nx; i++)
			x[i] += dt / 6.0 * (k[0][i] + 2 * k[1][i] + 2 * k[2][i] + k[3][i]);
		x_front += speed * dt;
		memcpy(u0, u1, sizeof(double) * nu);
		if (n < settle)
			continue;
		/* outputs at the end of the step; u' is that of the step just taken */
		double g = 0;
		for (int p = 0; p < nu; p++) {
			double s = 0;
			for (int j = 0; j < nx; j++)
				s += ss->C[p * nx + j] * x[j];
			for (int j = 0; j < nu; j++)
				s += ss->D0[p * nu + j] * u1[j] + ss->D1[p * nu + j] * du[j];
			y[p] = s;
			g += s;
		}
		double vals[3 * WIM_VEH_MAX_AXLES + 1];
		for (int p = 0; p < 2 * na; p++)
			vals[p] = y[p];
		for (int i = 0; i < na; i++)
			vals[2 * na + i] = y[2 * i] + y[2 * i + 1];
		vals[3 * na] = g;
		if (ret_y)
			memcpy(ret_y + (size_t)cnt * nu, y, sizeof(double) * nu);
		for (int j = 0; j <= 3 * na; j++) {
			sum[j] += vals[j];
			sum2[j] += vals[j] * vals[j];
		}
		cnt++;
	}
	double sd[3 * WIM_VEH_MAX_AXLES + 1];
	for (int j = 0; j <= 3 * na; j++)
		sd[j] = sqrt(fmax(sum2[j] / cnt - (sum[j] / cnt) * (sum[j] / cnt), 0));
	for (int p = 0; p < 2 * na; p++)
		ret->wheel_sigma_n[p] = sd[p];
	for (int i = 0; i < na; i++)
		ret->axle_sigma_n[i] = sd[2 * na + i];
	ret->gross_sigma_n = sd[3 * na];
}

static void time_domain(const struct wim_veh_ss *ss, int na, const double *apos,
			const struct wim_road_profile *r, double speed, double t_settle, double t_total,
			struct td_result *ret)
{
	time_domain_rec(ss, na, apos, r, speed, t_settle, t_total, ret, NULL);
}

/* The recorded outputs (n rows of 2·na) averaged over m steps, axle i's window shift_i steps
 * later (its crossing of the joint): σ of the wheel and axle means and of their sum, the
 * gross as a weighing at one location sees it. */
static void windowed_sigma(const double *y, long n, int na, long m, const long *shift, struct td_result *ret)
{
	int nu = 2 * na;
	long n_out = n - m - shift[na - 1];
	assert_true(n_out > 1000);
	double sum[3 * WIM_VEH_MAX_AXLES + 1] = { 0 }, sum2[3 * WIM_VEH_MAX_AXLES + 1] = { 0 };
	double run[2 * WIM_VEH_MAX_AXLES] = { 0 };
	/* running sums: run[p] over rows t + shift .. t + shift + m − 1 */
	for (int p = 0; p < nu; p++)
		for (long k = 0; k < m; k++)
			run[p] += y[(size_t)(shift[p / 2] + k) * nu + p];
	for (long t = 0; t < n_out; t++) {
		double vals[3 * WIM_VEH_MAX_AXLES + 1] = { 0 };
		for (int p = 0; p < nu; p++) {
			vals[p] = run[p] / (double)m;
			vals[nu + p / 2] += vals[p];
			vals[3 * na] += vals[p];
		}
		for (int j = 0; j <= 3 * na; j++) {
			sum[j] += vals[j];
			sum2[j] += vals[j] * vals[j];
		}
		for (int p = 0; p < nu; p++) {
			long s0 = shift[p / 2] + t;
			run[p] += y[(size_t)(s0 + m) * nu + p] - y[(size_t)s0 * nu + p];
		}
	}
	double sd[3 * WIM_VEH_MAX_AXLES + 1];
	for (int j = 0; j <= 3 * na; j++)
		sd[j] = sqrt(fmax(sum2[j] / n_out - (sum[j] / n_out) * (sum[j] / n_out), 0));
	for (int p = 0; p < nu; p++)
		ret->wheel_sigma_n[p] = sd[p];
	for (int i = 0; i < na; i++)
		ret->axle_sigma_n[i] = sd[nu + i];
	ret->gross_sigma_n = sd[3 * na];
}

static void road_class(struct wim_road_params *p, char cls)
{
	wim_road_params_default(p);
	assert_int_equal(wim_iso8608_class_gd(cls, &p->gd_n0_m3), 0);
}

/* ---- tests ---- */

static void frf_closed_form(void **state)
{
	struct model m = { .nx = 8, .nu = 2, .par = &truck_wheel, .eval = quarter_eval };
	struct wim_veh_ss ss;
	ss_from_model(&m, &ss);
	const struct quarter *q = &truck_wheel;
	double complex H[4];
	for (double f = 0.3; f < 100; f *= 1.7) {
		assert_int_equal(wim_spectral_frf(&ss, f, H), 0);
		/* 2-DOF quarter car: (a − m_s ω²) Z_s = a Z_a, (a + k_t − m_a ω²) Z_a = a Z_s + k_t U */
		double w = 2 * M_PI * f;
		double complex a = q->ks + I * w * q->cs;
		double complex za = q->kt / (a + q->kt - q->mu * w * w - a * a / (a - q->ms * w * w));
		double complex want = q->kt * (1.0 - za);
		assert_true(cabs(H[0] - want) < 1e-9 * cabs(want));
		assert_true(cabs(H[1]) < 1e-9 * cabs(want)); /* left road does not reach the right wheel */
		assert_true(cabs(H[3] - want) < 1e-9 * cabs(want));
	}
	/* slow waves lift the whole car (no force), fast ones only compress the tyre */
	assert_int_equal(wim_spectral_frf(&ss, 1e-3, H), 0);
	assert_true(cabs(H[0]) < 1e-3 * q->kt);
	assert_int_equal(wim_spectral_frf(&ss, 2e3, H), 0);
	assert_true(fabs(cabs(H[0]) / q->kt - 1.0) < 0.01);
	ss_release(&ss);
}

static void check_close(const char *what, double spectral, double td, double tol)
{
	print_message("%-34s spectral %10.4g   time domain %10.4g   ratio %.3f\n", what, spectral, td,
		      spectral / td);
	assert_true(fabs(spectral / td - 1.0) < tol);
}

static void quarter_car_time_domain(void **state)
{
	struct quarter q = truck_wheel;
	const double v = 20.0, t_settle = 5, t_total = 155, apos[1] = { 0 };
	struct wim_road_params road;
	road_class(&road, 'B'); /* w = 2, isotropic, each track its own */
	struct wim_road_profile prof;
	assert_int_equal(wim_road_generate(&road, 1.8, -5.0, v * t_total + 20, 0.0, 2024, &prof), 0);
	for (int damped = 0; damped < 2; damped++) {
		q.ct = damped ? 2000 : 0; /* a tyre damper exercises B1 and D1 */
		struct model m = { .nx = 8, .nu = 2, .par = &q, .eval = quarter_eval };
		struct wim_veh_ss ss;
		ss_from_model(&m, &ss);
		struct wim_spectral_input in = {
			.ss = &ss,
			.n_axles = 1,
			.axle_pos_m = apos,
			.track_m = 1.8,
			.road = &road,
			.speed_m_s = v,
		};
		struct wim_spectral_result sr;
		assert_int_equal(wim_spectral_run(&in, &sr, NULL), 0);
		struct td_result tr;
		time_domain(&ss, 1, apos, &prof, v, t_settle, t_total, &tr);
		char what[64];
		for (int s = 0; s < 2; s++) {
			snprintf(what, sizeof(what), "quarter car%s, %s wheel", damped ? " + c_t" : "",
				 s ? "right" : "left");
			check_close(what, sr.wheel_sigma_n[s], tr.wheel_sigma_n[s], 0.10);
		}
		/* the sum of both wheels depends on the left/right coherence */
		snprintf(what, sizeof(what), "quarter car%s, L+R", damped ? " + c_t" : "");
		check_close(what, sr.axle_sigma_n[0], tr.axle_sigma_n[0], 0.10);
		/* class B at 72 km/h: a few per cent of the 44 kN static wheel load */
		assert_true(sr.wheel_sigma_n[0] > 500 && sr.wheel_sigma_n[0] < 5000);
		ss_release(&ss);
	}
	wim_road_profile_free(&prof);
}

static void coherence_and_options(void **state)
{
	struct model m = { .nx = 8, .nu = 2, .par = &truck_wheel, .eval = quarter_eval };
	struct wim_veh_ss ss;
	ss_from_model(&m, &ss);
	const double apos[1] = { 0 };
	struct wim_road_params road;
	road_class(&road, 'A');
	struct wim_spectral_input in = {
		.ss = &ss,
		.n_axles = 1,
		.axle_pos_m = apos,
		.track_m = 1.8,
		.road = &road,
		.speed_m_s = 25,
	};
	struct wim_spectral_result iso, cst, both;
	assert_int_equal(wim_spectral_run(&in, &iso, NULL), 0);
	road.coherence = WIM_COHERENCE_CONSTANT;
	road.correlation = 0.3;
	assert_int_equal(wim_spectral_run(&in, &cst, NULL), 0);
	road.input_mode = WIM_ROAD_LEFT_BOTH;
	assert_int_equal(wim_spectral_run(&in, &both, NULL), 0);
	/* independent wheels: each wheel's σ does not depend on the coherence, the pair's does:
	 * σ²(L+R) = 2σ²(1 + ρ), and the consistent input modes are fully coherent */
	assert_true(fabs(cst.wheel_sigma_n[0] / iso.wheel_sigma_n[0] - 1) < 1e-12);
	assert_true(fabs(both.wheel_sigma_n[1] / iso.wheel_sigma_n[1] - 1) < 1e-12);
	double s2 = cst.wheel_sigma_n[0] * cst.wheel_sigma_n[0];
	assert_true(fabs(cst.axle_sigma_n[0] * cst.axle_sigma_n[0] / (2 * s2 * 1.3) - 1) < 1e-9);
	assert_true(fabs(both.axle_sigma_n[0] / (2 * both.wheel_sigma_n[0]) - 1) < 1e-9);
	assert_true(iso.axle_sigma_n[0] > cst.axle_sigma_n[0] && iso.axle_sigma_n[0] < both.axle_sigma_n[0]);

	/* the PSD output integrates to σ², and a lower f_limit cuts the axle hop off */
	road.input_mode = WIM_ROAD_EACH_OWN;
	enum { NF = 1500 };
	double *f = malloc(sizeof(double) * NF), *pw = malloc(sizeof(double) * NF * 2);
	double *pa = malloc(sizeof(double) * NF), *pg = malloc(sizeof(double) * NF);
	assert_true(f && pw && pa && pg);
	struct wim_spectral_psd psd = { .f_hz = f, .wheel_n2_hz = pw, .axle_n2_hz = pa, .gross_n2_hz = pg };
	in.n_freq = NF;
	struct wim_spectral_result r;
	assert_int_equal(wim_spectral_run(&in, &r, &psd), 0);
	double var = 0;
	for (int k = 0; k + 1 < NF; k++)
		var += 0.5 * (pw[2 * k] + pw[2 * k + 2]) * (f[k + 1] - f[k]);
	assert_true(fabs(sqrt(var) / r.wheel_sigma_n[0] - 1) < 1e-9);
	assert_true(fabs(f[0] - road.n_min_cyc_m * 25) < 1e-9 &&
		    fabs(f[NF - 1] - road.n_max_cyc_m * 25) < 1e-9);
	for (int k = 0; k < NF; k++)
		assert_true(fabs(pg[k] / pa[k] - 1) < 1e-9); /* one axle: gross = axle */
	/* the grid is fine enough: 4 times coarser changes σ by < 0.5 % */
	in.n_freq = NF / 4;
	struct wim_spectral_result coarse;
	assert_int_equal(wim_spectral_run(&in, &coarse, NULL), 0);
	assert_true(fabs(coarse.wheel_sigma_n[0] / r.wheel_sigma_n[0] - 1) < 5e-3);
	in.n_freq = 0;
	in.f_limit_hz = 5.0; /* below the 11 Hz axle hop */
	struct wim_spectral_result cut;
	assert_int_equal(wim_spectral_run(&in, &cut, NULL), 0);
	assert_true(cut.f_hi_hz == 5.0);
	assert_true(cut.wheel_sigma_n[0] < 0.8 * r.wheel_sigma_n[0] && cut.wheel_sigma_n[0] > 0);
	in.f_limit_hz = 0.1; /* below the road band: nothing */
	assert_int_equal(wim_spectral_run(&in, &cut, NULL), 0);
	assert_true(cut.wheel_sigma_n[0] == 0);

	/* inconsistent dimensions are refused and ret is untouched */
	struct wim_spectral_result untouched = { .n_wheels = -3 };
	in.f_limit_hz = 0;
	in.n_axles = 2;
	assert_int_equal(wim_spectral_run(&in, &untouched, NULL), -EINVAL);
	in.n_axles = 1;
	in.speed_m_s = 0;
	assert_int_equal(wim_spectral_run(&in, &untouched, NULL), -EINVAL);
	assert_int_equal(untouched.n_wheels, -3);
	free(f);
	free(pw);
	free(pa);
	free(pg);
	ss_release(&ss);
}

static const struct halfcar rigid_truck = {
	.mb = 12000,
	.jb = 40000,
	.x = { 1.8, -2.7 },
	.mu = { 700, 1000 },
	.ks = { 500e3, 800e3 },
	.cs = { 20e3, 30e3 },
	.kt = { 2.0e6, 3.6e6 },
};

static void wheelbase_filter(void **state)
{
	/* symmetric half car: the gross force only sees the mean of the two axles' inputs, so its
	 * PSD is that of a zero-wheelbase car times (1 + cos 2πfa/v)/2 */
	struct halfcar sym = rigid_truck;
	sym.x[0] = 2.25;
	sym.x[1] = -2.25;
	sym.mu[1] = sym.mu[0];
	sym.ks[1] = sym.ks[0];
	sym.cs[1] = sym.cs[0];
	sym.kt[1] = sym.kt[0];
	struct model m = { .nx = 8, .nu = 4, .par = &sym, .eval = halfcar_eval };
	struct wim_veh_ss ss;
	ss_from_model(&m, &ss);
	struct wim_road_params road;
	road_class(&road, 'A');
	road.input_mode = WIM_ROAD_LEFT_BOTH;
	enum { NF = 800 };
	double f[NF], g1[NF], g0[NF];
	const double apos[2] = { 0, 4.5 }, zero[2] = { 0, 0 }, v = 15;
	struct wim_spectral_input in = {
		.ss = &ss,
		.n_axles = 2,
		.axle_pos_m = apos,
		.track_m = 2.0,
		.road = &road,
		.speed_m_s = v,
		.n_freq = NF,
	};
	struct wim_spectral_result r1, r0;
	assert_int_equal(
		wim_spectral_run(&in, &r1, &(struct wim_spectral_psd){ .f_hz = f, .gross_n2_hz = g1 }), 0);
	in.axle_pos_m = zero;
	assert_int_equal(wim_spectral_run(&in, &r0, &(struct wim_spectral_psd){ .gross_n2_hz = g0 }), 0);
	for (int k = 0; k < NF; k++)
		assert_true(fabs(g1[k] - g0[k] * 0.5 * (1 + cos(2 * M_PI * f[k] * 4.5 / v))) < 1e-9 * g0[k]);
	assert_true(r1.gross_sigma_n < r0.gross_sigma_n);
	ss_release(&ss);

	/* the real (asymmetric) fixture in the time domain at the speeds where the two axles see
	 * the bounce frequency in phase (v = a f_b) and in antiphase (v = 2 a f_b) */
	m.par = &rigid_truck;
	ss_from_model(&m, &ss);
	/* undamped modes of the fixture: 1.25 Hz bounce, 2.11 Hz pitch, 9.5 and 10.6 Hz hop */
	const double a = 4.5, f_b = 1.25;
	double ratio[2];
	road.input_mode = WIM_ROAD_EACH_OWN;
	for (int c = 0; c < 2; c++) {
		double vc = (c ? 2 : 1) * a * f_b, t_total = 125;
		in.speed_m_s = vc;
		in.n_freq = 0;
		in.axle_pos_m = apos;
		assert_int_equal(wim_spectral_run(&in, &r1, NULL), 0);
		in.axle_pos_m = zero;
		assert_int_equal(wim_spectral_run(&in, &r0, NULL), 0);
		/* the bounce band only (below the pitch mode) */
		in.f_limit_hz = 1.7;
		struct wim_spectral_result b1, b0;
		assert_int_equal(wim_spectral_run(&in, &b0, NULL), 0);
		in.axle_pos_m = apos;
		assert_int_equal(wim_spectral_run(&in, &b1, NULL), 0);
		in.f_limit_hz = 0;
		ratio[c] = b1.gross_sigma_n / b0.gross_sigma_n;
		print_message("%.1f m/s: gross σ / zero wheelbase: all %.3f, below 1.7 Hz %.3f\n", vc,
			      r1.gross_sigma_n / r0.gross_sigma_n, ratio[c]);
		struct wim_road_profile prof;
		assert_int_equal(wim_road_generate(&road, 2.0, -10.0, vc * t_total + 20, 0.0, 77 + c, &prof),
				 0);
		struct td_result tr;
		time_domain(&ss, 2, apos, &prof, vc, 5, t_total, &tr);
		char what[64];
		for (int i = 0; i < 2; i++) {
			snprintf(what, sizeof(what), "half car %.1f m/s, axle %d", vc, i + 1);
			check_close(what, r1.axle_sigma_n[i], tr.axle_sigma_n[i], 0.10);
		}
		snprintf(what, sizeof(what), "half car %.1f m/s, gross", vc);
		check_close(what, r1.gross_sigma_n, tr.gross_sigma_n, 0.10);
		wim_road_profile_free(&prof);
	}
	assert_true(ratio[0] > 0.9);
	assert_true(ratio[1] < 0.7 * ratio[0]);
	ss_release(&ss);
}

static void delay_sign(void **state)
{
	const double a = 2.0, v = 20.0, t_total = 125;
	const double apos[2] = { 0, a }, wrong[2] = { 0, -a };
	struct delay_probe d = { .tau = a / v };
	struct model m = { .nx = 1, .nu = 4, .par = &d, .eval = delay_probe_eval };
	struct wim_veh_ss ss;
	ss_from_model(&m, &ss);
	struct wim_road_params road;
	road_class(&road, 'A');
	road.n_max_cyc_m = 0.2; /* long waves only, where the sign decides */
	road.input_mode = WIM_ROAD_LEFT_BOTH;
	struct wim_spectral_input in = {
		.ss = &ss,
		.n_axles = 2,
		.axle_pos_m = apos,
		.track_m = 2.0,
		.road = &road,
		.speed_m_s = v,
	};
	struct wim_spectral_result right, flipped;
	assert_int_equal(wim_spectral_run(&in, &right, NULL), 0);
	in.axle_pos_m = wrong;
	assert_int_equal(wim_spectral_run(&in, &flipped, NULL), 0);
	struct wim_road_profile prof;
	assert_int_equal(wim_road_generate(&road, 2.0, -10.0, v * t_total + 20, 0.0, 5, &prof), 0);
	struct td_result tr;
	time_domain(&ss, 2, apos, &prof, v, 5, t_total, &tr);
	check_close("delay probe, e^(-j w a/v)", right.wheel_sigma_n[0], tr.wheel_sigma_n[0], 0.05);
	check_close("delay probe, e^(+j w a/v) (wrong)", flipped.wheel_sigma_n[0], tr.wheel_sigma_n[0], 10);
	assert_true(flipped.wheel_sigma_n[0] < 0.7 * tr.wheel_sigma_n[0]);
	wim_road_profile_free(&prof);
	ss_release(&ss);
}

/* ---- the real vehicle models against the time-domain reference ---- */

/* Seconds of time domain per case. The estimate scatters from seed to seed because the body
 * modes (1-3 Hz, bandwidth ~0.5 Hz) hold only ~0.5·T bins of 1/T: at 100 s axle sigmas missed
 * the spectral ones by up to 15 %, at 200 s by up to 6 %, at 400 s by at most 4.6 % over
 * 10 seeds x 3 vehicles (the frequency grid, f_limit and the step were checked: 8x the grid
 * or a 4x shorter step change the ratios by < 0.2 %). Under the sanitizers (-O0, ten times
 * slower) the runs are shorter and the tolerance wider: that build is for memory and UB, the
 * plain one asserts the 10 %. */
#ifdef __SANITIZE_ADDRESS__
#define TD_SECONDS 100.0
#define TD_TOL 0.25
#else
#define TD_SECONDS 400.0
#define TD_TOL 0.10
#endif
#define TD_SEED 7

/* Largest |spectral/time domain − 1| over the gross, axle and wheel sigmas; prints the case. */
static double agreement(const char *what, const struct wim_spectral_result *s,
			const struct wim_spectral_result *t)
{
	double worst = fabs(s->gross_sigma_n / t->gross_sigma_n - 1);
	char axles[128] = "";
	for (int i = 0; i < s->n_axles; i++) {
		double q = s->axle_sigma_n[i] / t->axle_sigma_n[i];
		size_t l = strlen(axles);
		snprintf(axles + l, sizeof(axles) - l, " %.3f", q);
		worst = fmax(worst, fabs(q - 1));
	}
	for (int w = 0; w < s->n_wheels; w++)
		worst = fmax(worst, fabs(s->wheel_sigma_n[w] / t->wheel_sigma_n[w] - 1));
	print_message("%-30s gross %7.3f / %7.3f kN = %.3f, axles%s, worst incl. wheels %.1f %%\n", what,
		      s->gross_sigma_n * 1e-3, t->gross_sigma_n * 1e-3, s->gross_sigma_n / t->gross_sigma_n,
		      axles, 100 * worst);
	return worst;
}

static void real_models_linear(void **state)
{
	static const char *const types[] = { "truck3", "semi5", "truck3_17dof" };
	static const double speeds_kmh[] = { 30, 60, 90 };
	for (size_t c = 0; c < WIM_ARRAY_SIZE(types); c++) {
		struct wim_veh_params p;
		double payload[WIM_VEH_MAX_BODIES];
		load_type(types[c], true, &p, payload); /* the 17-DOF model is linear anyway */
		struct wim_road_params road_a, road_b;
		road_class(&road_a, 'A');
		road_class(&road_b, 'B');
		for (size_t k = 0; k < WIM_ARRAY_SIZE(speeds_kmh); k++) {
			double v = speeds_kmh[k] / 3.6;
			struct wim_spectral_result s, t;
			assert_int_equal(wim_spectral_vehicle(&p, payload, &road_a, v, 0, 0, &s, NULL), 0);
			assert_int_equal(
				wim_spectral_time_domain(&p, payload, &road_a, v, TD_SECONDS, TD_SEED, &t),
				0);
			assert_int_equal(t.n_axles, p.n_axles);
			assert_int_equal(t.n_wheels, 2 * p.n_axles);
			assert_true(fabs(t.f_hi_hz - road_a.n_max_cyc_m * v) < 1e-9 &&
				    t.f_lo_hz == s.f_lo_hz);
			char what[64];
			snprintf(what, sizeof(what), "%s linear, A, %.0f km/h", types[c], speeds_kmh[k]);
			assert_true(agreement(what, &s, &t) < TD_TOL);
			if (k != 1 || p.model != WIM_VEH_PLANAR)
				continue;
			/* class B is class A times two in amplitude, in both methods: the same seed gives
			 * the same phases, and nothing in these models clips (no lift-off); the nonlinear
			 * test below relies on it */
			struct wim_spectral_result sb, tb;
			assert_int_equal(wim_spectral_vehicle(&p, payload, &road_b, v, 0, 0, &sb, NULL), 0);
			assert_int_equal(
				wim_spectral_time_domain(&p, payload, &road_b, v, TD_SECONDS, TD_SEED, &tb),
				0);
			assert_true(fabs(sb.gross_sigma_n / s.gross_sigma_n - 2) < 1e-9);
			for (int w = 0; w < t.n_wheels; w++)
				assert_true(fabs(tb.wheel_sigma_n[w] / t.wheel_sigma_n[w] - 2) < 1e-6);
			assert_true(fabs(tb.gross_sigma_n / t.gross_sigma_n - 2) < 1e-6);
		}
	}
}

/* The shipped truck3 with its degressive dampers: the incremental damping d0/(1 + p·|v|)² falls
 * with the damper velocity, so the real model responds more than with linear dampers, the more
 * so the rougher the road (asserted against the linear-damper copy on the same road). The
 * spectral method linearises each damper at the σ of its velocity (equivalent linearisation,
 * spectral.c) and agrees with the time domain as the linear cases do; linearised at rest (d0)
 * it gave 0.89-0.95 of the time domain's σ. */
static void real_models_nonlinear(void **state)
{
	static const double speeds_kmh[] = { 30, 60, 90 };
	struct wim_veh_params pn, pl;
	double payload[WIM_VEH_MAX_BODIES];
	load_type("truck3", false, &pn, payload);
	load_type("truck3", true, &pl, payload);
	struct wim_road_params road[2];
	road_class(&road[0], 'A');
	road_class(&road[1], 'B');
	for (size_t k = 0; k < WIM_ARRAY_SIZE(speeds_kmh); k++) {
		double v = speeds_kmh[k] / 3.6, excess[2];
		/* the linear-damper copy on class B is twice that on A (real_models_linear) */
		struct wim_spectral_result tl;
		assert_int_equal(
			wim_spectral_time_domain(&pl, payload, &road[0], v, TD_SECONDS, TD_SEED, &tl), 0);
		for (int c = 0; c < 2; c++) {
			struct wim_spectral_result s, tn;
			assert_int_equal(wim_spectral_vehicle(&pn, payload, &road[c], v, 0, 0, &s, NULL), 0);
			assert_int_equal(
				wim_spectral_time_domain(&pn, payload, &road[c], v, TD_SECONDS, TD_SEED, &tn),
				0);
			char what[64];
			snprintf(what, sizeof(what), "truck3 degressive, %c, %.0f km/h", c ? 'B' : 'A',
				 speeds_kmh[k]);
			/* the dampers linearised at the σ of their velocity (equivalent linearisation):
			 * as close as the linear cases (linearised at rest: 0.89-0.95) */
			assert_true(agreement(what, &s, &tn) < TD_TOL);
			excess[c] = tn.gross_sigma_n / ((c ? 2 : 1) * tl.gross_sigma_n);
			print_message("%-30s degressive / linear damper on the same road: %.3f\n", "",
				      excess[c]);
			assert_true(excess[c] > 1.0 && excess[c] < 1.35);
		}
		assert_true(excess[1] > excess[0]);
	}
}

/* Models without a stationary response are reported, not averaged, and bad arguments are
 * refused with ret untouched. The tyre lag of eq. 3 acts as a negative damper k_T·T_D
 * (2.8 kN·s/m on a semi5 trailer axle with T_D = 0.8 ms): with a twentieth of its damping semi5's
 * linearisation has an unstable hop. (With T_D = 1.5 ms the shipped semi5 ran away on class B
 * at 120 km/h; the lags were shortened for that reason.) */
static void time_domain_errors(void **state)
{
	struct wim_veh_params p;
	double payload[WIM_VEH_MAX_BODIES];
	load_type("semi5", true, &p, payload);
	for (int i = 0; i < p.n_axles; i++)
		p.axles[i].susp_d0_ns_m *= 0.05;
	struct wim_road_params road;
	road_class(&road, 'A');
	struct wim_spectral_result t = { .n_wheels = -3 };
	assert_int_equal(wim_spectral_time_domain(&p, payload, &road, 20.0, 60.0, 1, &t), -ERANGE);
	assert_int_equal(wim_spectral_vehicle(&p, payload, &road, 20.0, 0, 0, &t, NULL), -ERANGE);
	road_class(&road, 'A');
	load_type("truck3", false, &p, payload);
	assert_int_equal(wim_spectral_time_domain(&p, payload, &road, 0.0, 60.0, 1, &t), -EINVAL);
	assert_int_equal(wim_spectral_time_domain(&p, payload, &road, 20.0, 0.0, 1, &t), -EINVAL);
	assert_int_equal(wim_spectral_time_domain(&p, payload, &road, 20.0, NAN, 1, &t), -EINVAL);
	payload[0] = 1e9; /* beyond the payload range: wim_veh_create refuses */
	assert_int_equal(wim_spectral_time_domain(&p, payload, &road, 20.0, 60.0, 1, &t), -EINVAL);
	assert_int_equal(t.n_wheels, -3);
}

/* A single lightly damped mode per wheel (mass on a tyre spring, damped against the body's
 * inertial frame, so that the force is narrow-band around f0 = 1 Hz): a boxcar of length L in
 * x, time T = L/v, multiplies the force spectrum by sinc²(fT), so σ falls by |sinc(f0 T)|. */
struct single_mode {
	double m, k, c;
};

static void single_mode_eval(const void *vp, const double *x, const double *u, const double *du, double *xd,
			     double *y)
{
	const struct single_mode *q = vp;
	(void)du;
	for (int s = 0; s < 2; s++) {
		double ft = q->k * (u[s] - x[2 * s]);
		xd[2 * s] = x[2 * s + 1];
		xd[2 * s + 1] = (ft - q->c * x[2 * s + 1]) / q->m;
		y[s] = ft;
	}
}

static void boxcar(int n_wheels, int n, double *w)
{
	for (int k = 0; k < n_wheels * n; k++)
		w[k] = 1.0;
}

static void window_sinc(void **state)
{
	const double f0 = 1.0, zeta = 0.01, mass = 4000, L = 0.80, dx = 2e-3, apos[1] = { 0 };
	const double w0 = 2 * M_PI * f0;
	struct single_mode q = { .m = mass, .k = mass * w0 * w0, .c = 2 * zeta * mass * w0 };
	struct model m = { .nx = 4, .nu = 2, .par = &q, .eval = single_mode_eval };
	struct wim_veh_ss ss;
	ss_from_model(&m, &ss);
	struct wim_road_params road;
	road_class(&road, 'A');
	enum { NPT = 401 }; /* L / dx + 1 points: a boxcar of L */
	double w[2 * NPT];
	boxcar(2, NPT, w);
	struct wim_spectral_window win = { .x0_m = -0.5 * L, .dx_m = dx, .n_points = NPT, .weight = w };
	struct wim_spectral_input in = {
		.ss = &ss,
		.n_axles = 1,
		.axle_pos_m = apos,
		.track_m = 1.8,
		.road = &road,
		.n_freq = 16384, /* the resonance is 2ζf0 wide */
	};
	const double speeds_kmh[] = { 5, 10, 100 };
	for (size_t c = 0; c < WIM_ARRAY_SIZE(speeds_kmh); c++) {
		in.speed_m_s = speeds_kmh[c] / 3.6;
		struct wim_spectral_result inst, avg;
		in.window = NULL;
		assert_int_equal(wim_spectral_run(&in, &inst, NULL), 0);
		in.window = &win;
		assert_int_equal(wim_spectral_run(&in, &avg, NULL), 0);
		double T = (L + dx) / in.speed_m_s; /* NPT points of dx each */
		double want = fabs(sin(M_PI * f0 * T) / (M_PI * f0 * T));
		double got = avg.wheel_sigma_n[0] / inst.wheel_sigma_n[0];
		print_message("%5.0f km/h, T = %.3f s: windowed / instantaneous %.4f, |sinc(f0 T)| %.4f\n",
			      speeds_kmh[c], T, got, want);
		assert_true(fabs(got / want - 1) < 0.02);
		assert_true(fabs(avg.wheel_sigma_n[1] / avg.wheel_sigma_n[0] - 1) < 1e-9);
		if (speeds_kmh[c] >= 100)
			assert_true(got > 0.99);
		else
			assert_true(got < 0.9);
	}
	/* a one-point window is no window; bad windows are refused */
	double one[2] = { 1, 3 };
	struct wim_spectral_window w1 = { .x0_m = 0.3, .dx_m = dx, .n_points = 1, .weight = one };
	struct wim_spectral_result inst, avg;
	in.speed_m_s = 20;
	in.window = NULL;
	assert_int_equal(wim_spectral_run(&in, &inst, NULL), 0);
	in.window = &w1;
	assert_int_equal(wim_spectral_run(&in, &avg, NULL), 0);
	assert_true(fabs(avg.wheel_sigma_n[0] / inst.wheel_sigma_n[0] - 1) < 1e-9);
	assert_true(fabs(avg.axle_sigma_n[0] / inst.axle_sigma_n[0] - 1) < 1e-9);
	one[1] = 0;
	assert_int_equal(wim_spectral_run(&in, &avg, NULL), -EINVAL);
	one[1] = -1;
	one[0] = 2;
	assert_int_equal(wim_spectral_run(&in, &avg, NULL), -EINVAL);
	one[1] = 1;
	w1.dx_m = 0;
	assert_int_equal(wim_spectral_run(&in, &avg, NULL), -EINVAL);
	ss_release(&ss);
}

/* The window against a moving average of the time-domain forces: the quarter cars (body and
 * axle hop) and the two-axle half car, whose gross weight is the sum of the axles' means each
 * taken when that axle crosses (4.5 m, 900 steps, later for the rear axle). */
static void window_time_domain(void **state)
{
	const double v = 5.0, dt = 1e-3, t_settle = 5, t_total = 185;
	const long msteps = 160; /* 0.8 m at v: 0.16 s */
	struct wim_road_params road;
	road_class(&road, 'B');
	for (int c = 0; c < 2; c++) {
		int na = c ? 2 : 1;
		const double apos[2] = { 0, 4.5 };
		struct model m =
			c ? (struct model){ .nx = 8, .nu = 4, .par = &rigid_truck, .eval = halfcar_eval }
			  : (struct model){ .nx = 8, .nu = 2, .par = &truck_wheel, .eval = quarter_eval };
		struct wim_veh_ss ss;
		ss_from_model(&m, &ss);
		double w[4 * 160];
		boxcar(2 * na, (int)msteps, w);
		/* row k is the force k steps after the window's start: x_k = k v dt */
		struct wim_spectral_window win = {
			.x0_m = 0, .dx_m = v * dt, .n_points = (int)msteps, .weight = w
		};
		struct wim_spectral_input in = {
			.ss = &ss,
			.n_axles = na,
			.axle_pos_m = apos,
			.track_m = 2.0,
			.road = &road,
			.speed_m_s = v,
			.n_freq = 8192,
		};
		struct wim_spectral_result inst, avg;
		assert_int_equal(wim_spectral_run(&in, &inst, NULL), 0);
		in.window = &win;
		assert_int_equal(wim_spectral_run(&in, &avg, NULL), 0);
		struct wim_road_profile prof;
		assert_int_equal(wim_road_generate(&road, 2.0, -10.0, v * t_total + 20, 0.0, 505 + c, &prof),
				 0);
		long n = lround((t_total - t_settle) / dt);
		double *y = malloc(sizeof(double) * (size_t)(n + 2) * 2 * na);
		assert_non_null(y);
		struct td_result tr, tw;
		time_domain_rec(&ss, na, apos, &prof, v, t_settle, t_total, &tr, y);
		const long shift[2] = { 0, lround(apos[1] / (v * dt)) };
		windowed_sigma(y, n - 1, na, msteps, shift, &tw);
		char what[64];
		for (int i = 0; i < na; i++) {
			snprintf(what, sizeof(what), "%s, axle %d instantaneous",
				 c ? "half car" : "quarter car", i + 1);
			check_close(what, inst.axle_sigma_n[i], tr.axle_sigma_n[i], 0.10);
			snprintf(what, sizeof(what), "%s, axle %d averaged %.2f s",
				 c ? "half car" : "quarter car", i + 1, msteps * dt);
			check_close(what, avg.axle_sigma_n[i], tw.axle_sigma_n[i], 0.10);
			assert_true(avg.axle_sigma_n[i] < 0.8 * inst.axle_sigma_n[i]);
		}
		if (c) {
			check_close("half car, gross: sum of axle means", avg.gross_sigma_n, tw.gross_sigma_n,
				    0.10);
			print_message(
				"half car gross: instantaneous sum %.4g N, sum of the axle means %.4g N\n",
				inst.gross_sigma_n, avg.gross_sigma_n);
		}
		free(y);
		wim_road_profile_free(&prof);
		ss_release(&ss);
	}
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(frf_closed_form),
		cmocka_unit_test(quarter_car_time_domain),
		cmocka_unit_test(coherence_and_options),
		cmocka_unit_test(wheelbase_filter),
		cmocka_unit_test(delay_sign),
		cmocka_unit_test(real_models_linear),
		cmocka_unit_test(real_models_nonlinear),
		cmocka_unit_test(time_domain_errors),
		cmocka_unit_test(window_sinc),
		cmocka_unit_test(window_time_domain),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
