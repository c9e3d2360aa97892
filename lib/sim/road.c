/* road.c: ISO 8608 road profiles for the virtual test rig: FFT synthesis of a left/right pair
 * with a shared (coherent) and a private part per track, the input modes of seed 002, the
 * tyre envelopment filter and the YAML reader of the road parameters. */
#include "wim/sim/road.h"

#include <complex.h>
#include <fftw3.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "wim/sim/rng.h"

#define ROAD_N0_CYC_M 0.1
/* sub-stream purposes of wim_rng_derive: the phases of the shared part and of each track's
 * private part come from separate streams, so that the input mode or the band does not
 * reshuffle the other parts */
#define ROAD_RNG_PURPOSE 0x524f4144u /* "ROAD" */
#define ROAD_STREAM_COMMON 0
#define ROAD_STREAM_PRIVATE 1 /* + side */
/* longest grid the synthesis accepts (2^28 points: 13 000 km at 0.05 m) */
#define ROAD_MAX_LOG2 28
/* the envelope kernel is sampled on the profile grid; half-widths beyond this are clipped
 * (a tyre patch of 0.5 m at a 1 mm grid still fits) */
#define ROAD_ENVELOPE_MAX_HALF 512

int wim_iso8608_class_gd(char cls, double *ret_gd_n0_m3)
{
	if (cls >= 'a' && cls <= 'h')
		cls = (char)(cls - 'a' + 'A');
	if (cls < 'A' || cls > 'H')
		return -EINVAL;
	/* class means grow by a factor 4 per class from A = 16e-6 m^3 */
	*ret_gd_n0_m3 = 16e-6 * ldexp(1.0, 2 * (cls - 'A'));
	return 0;
}

void wim_road_params_default(struct wim_road_params *p)
{
	*p = (struct wim_road_params){
		.gd_n0_m3 = 16e-6,
		.waviness = 2.0,
		.n_min_cyc_m = 0.011,
		.n_max_cyc_m = 2.83,
		.coherence = WIM_COHERENCE_ISOTROPIC,
		.correlation = 0.5,
		.input_mode = WIM_ROAD_EACH_OWN,
		.dx_m = 0.05,
	};
}

int wim_road_params_parse(struct wim_yctx *c, const struct wim_ynode *node, struct wim_road_params *ret)
{
	static const char *const coherences[] = { "isotropic", "constant", NULL };
	static const char *const modes[] = { "each", "left", "right", NULL };
	struct wim_road_params p;
	wim_road_params_default(&p);
	if (c->err)
		return c->err;
	if (!node || node->type != WIM_Y_MAP)
		return wim_y_error(c, node, "road parameters must be a mapping");

	const struct wim_ynode *cls_node = wim_ymap_lookup(node, "class");
	const struct wim_ynode *gd_node = wim_ymap_lookup(node, "gd_n0_m3");
	if (cls_node && gd_node)
		return wim_y_error(c, gd_node, "give either 'class' or 'gd_n0_m3', not both");
	if (cls_node) {
		char cls[8];
		if (wim_y_str(c, node, "class", true, cls, sizeof(cls)) &&
		    (strlen(cls) != 1 || wim_iso8608_class_gd(cls[0], &p.gd_n0_m3) < 0))
			wim_y_error(c, cls_node, "'class' must be an ISO 8608 class letter A..H, not '%s'",
				    cls);
	} else {
		p.gd_n0_m3 = wim_y_num(c, node, "gd_n0_m3", false, p.gd_n0_m3, 1e-12, 1.0);
	}
	p.waviness = wim_y_num(c, node, "waviness", false, p.waviness, 0.5, 5.0);
	p.n_min_cyc_m = wim_y_num(c, node, "n_min_cyc_m", false, p.n_min_cyc_m, 1e-4, 100.0);
	p.n_max_cyc_m = wim_y_num(c, node, "n_max_cyc_m", false, p.n_max_cyc_m, 1e-4, 100.0);
	p.coherence =
		(enum wim_road_coherence)wim_y_enum(c, node, "coherence", false, p.coherence, coherences);
	p.correlation = wim_y_num(c, node, "correlation", false, p.correlation, 0.0, 1.0);
	p.input_mode =
		(enum wim_road_input_mode)wim_y_enum(c, node, "input_mode", false, p.input_mode, modes);
	p.dx_m = wim_y_num(c, node, "dx_m", false, p.dx_m, 1e-4, 1.0);
	if (!c->err && p.n_max_cyc_m <= p.n_min_cyc_m)
		wim_y_error(c, wim_ymap_lookup(node, "n_max_cyc_m") ?: node,
			    "'n_max_cyc_m' = %g must be above 'n_min_cyc_m' = %g", p.n_max_cyc_m,
			    p.n_min_cyc_m);
	/* the grid must resolve the shortest wave of the band (Nyquist: 2 points per wave) */
	if (!c->err && p.n_max_cyc_m * p.dx_m >= 0.5)
		wim_y_error(c, wim_ymap_lookup(node, "dx_m") ?: node,
			    "'dx_m' = %g does not resolve n_max_cyc_m = %g (need dx_m < 1/(2 n_max))", p.dx_m,
			    p.n_max_cyc_m);
	wim_y_check_unused(c, node);
	if (c->err)
		return c->err;
	*ret = p;
	return 0;
}

double wim_road_psd(const struct wim_road_params *p, double n_cyc_m)
{
	/* band-limited: this is the PSD of what wim_road_generate synthesises, so that the
	 * spectral method and the time-domain rig integrate the same input */
	if (n_cyc_m < p->n_min_cyc_m || n_cyc_m > p->n_max_cyc_m || n_cyc_m <= 0)
		return 0.0;
	return p->gd_n0_m3 * pow(n_cyc_m / ROAD_N0_CYC_M, -p->waviness);
}

/* Modified Bessel function I1 for |x| <= 3.75 (A&S 9.8.3), needed by K1 below 2. */
static double bessel_i1_small(double x)
{
	double t = x / 3.75, t2 = t * t;
	return x *
	       (0.5 +
		t2 * (0.87890594 +
		      t2 * (0.51498869 +
			    t2 * (0.15084934 + t2 * (0.02658733 + t2 * (0.00301532 + t2 * 0.00032411))))));
}

double wim_bessel_k1(double x)
{
	if (!(x > 0))
		return x == 0 ? INFINITY : NAN;
	if (x <= 2.0) {
		/* A&S 9.8.7, |error| < 8e-9 in x·K1(x) */
		double y = x * x / 4.0;
		double xk1 = x * log(x / 2.0) * bessel_i1_small(x) + 1.0 +
			     y * (0.15443144 +
				  y * (-0.67278579 +
				       y * (-0.18156897 +
					    y * (-0.01919402 + y * (-0.00110404 + y * -0.00004686)))));
		return xk1 / x;
	}
	/* A&S 9.8.8, relative error < 2.2e-7 */
	double y = 2.0 / x;
	double s = 1.25331414 +
		   y * (0.23498619 +
			y * (-0.03655620 +
			     y * (0.01504268 + y * (-0.00780353 + y * (0.00325614 + y * -0.00068245)))));
	return s * exp(-x) / sqrt(x);
}

double wim_road_coherence(const struct wim_road_params *p, double n_cyc_m, double track_m)
{
	if (p->coherence == WIM_COHERENCE_CONSTANT)
		return p->correlation;
	double x = 2.0 * M_PI * fabs(n_cyc_m) * fabs(track_m);
	if (x < 1e-12)
		return 1.0; /* x·K1(x) → 1: waves much longer than the track hit both wheels alike */
	/* x·K1(x) underflows harmlessly for very short waves */
	return x * wim_bessel_k1(x);
}

static int road_params_valid(const struct wim_road_params *p)
{
	return p->dx_m > 0 && p->gd_n0_m3 >= 0 && p->n_min_cyc_m > 0 && p->n_max_cyc_m > p->n_min_cyc_m &&
	       p->correlation >= 0 && p->correlation <= 1 && isfinite(p->waviness) &&
	       (p->coherence == WIM_COHERENCE_ISOTROPIC || p->coherence == WIM_COHERENCE_CONSTANT) &&
	       (p->input_mode == WIM_ROAD_EACH_OWN || p->input_mode == WIM_ROAD_LEFT_BOTH ||
		p->input_mode == WIM_ROAD_RIGHT_BOTH);
}

/* One track: shared part (phases from the common stream) plus the track's private part,
 * inverse real FFT onto buf (N points). */
static void synth_track(const struct wim_road_params *p, double track_m, uint64_t seed, int side, int N,
			fftw_complex *spec, double *buf, fftw_plan plan)
{
	struct wim_rng rc, rp;
	wim_rng_seed(&rc, wim_rng_derive(seed, ROAD_RNG_PURPOSE, ROAD_STREAM_COMMON));
	wim_rng_seed(&rp, wim_rng_derive(seed, ROAD_RNG_PURPOSE, ROAD_STREAM_PRIVATE + (uint64_t)side));
	double dn = 1.0 / (N * p->dx_m);
	double complex *y = (double complex *)spec;
	y[0] = 0;
	for (int m = 1; m <= N / 2; m++) {
		/* phases are drawn for every bin, in band or not, to keep the streams aligned */
		double phc = 2.0 * M_PI * wim_rng_uniform(&rc);
		double php = 2.0 * M_PI * wim_rng_uniform(&rp);
		double n = m * dn;
		double g = m < N / 2 ? wim_road_psd(p, n) : 0.0; /* the Nyquist bin must stay real */
		if (g <= 0) {
			y[m] = 0;
			continue;
		}
		double rho = wim_road_coherence(p, n, track_m);
		rho = rho < 0 ? 0 : rho > 1 ? 1 : rho;
		/* z = Σ A cos(2π n x + φ), A = sqrt(2 G Δn); c2r sums Y e^{+j..} + conj, so Y = A/2 e^{jφ} */
		double half_a = 0.5 * sqrt(2.0 * g * dn);
		y[m] = half_a * (sqrt(rho) * cexp(I * phc) + sqrt(1.0 - rho) * cexp(I * php));
	}
	fftw_execute_dft_c2r(plan, spec, buf);
}

int wim_road_generate(const struct wim_road_params *p, double track_m, double x0_m, double length_m,
		      double x_zero_m, uint64_t seed, struct wim_road_profile *ret)
{
	if (!p || !ret || !road_params_valid(p) || !(length_m > 0) || !isfinite(x0_m))
		return -EINVAL;
	double steps = ceil(length_m / p->dx_m - 1e-9);
	if (!(steps < ldexp(1.0, ROAD_MAX_LOG2)))
		return -E2BIG;
	int n = (int)steps + 1;
	if (!(x_zero_m >= x0_m && x_zero_m <= x0_m + (n - 1) * p->dx_m))
		return -EINVAL;
	int N = 2;
	while (N < n)
		N *= 2;

	int r = -ENOMEM;
	struct wim_road_profile prof = { .n = n, .x0_m = x0_m, .dx_m = p->dx_m };
	double *buf = fftw_alloc_real((size_t)N);
	fftw_complex *spec = fftw_alloc_complex((size_t)N / 2 + 1);
	if (!buf || !spec)
		goto free_fft;
	prof.z[0] = malloc(sizeof(double) * (size_t)n);
	prof.z[1] = malloc(sizeof(double) * (size_t)n);
	if (!prof.z[0] || !prof.z[1])
		goto free_profile;
	/* ESTIMATE chooses the plan from sizes alone and NO_SIMD keeps it to scalar codelets, so the
	 * plan and its arithmetic are the same run after run on this kind of machine */
	fftw_plan plan = fftw_plan_dft_c2r_1d(N, spec, buf, FFTW_ESTIMATE | FFTW_NO_SIMD);
	if (!plan)
		goto free_profile;

	for (int side = 0; side < 2; side++) {
		if ((p->input_mode == WIM_ROAD_LEFT_BOTH && side == 1) ||
		    (p->input_mode == WIM_ROAD_RIGHT_BOTH && side == 0))
			continue;
		synth_track(p, track_m, seed, side, N, spec, buf, plan);
		memcpy(prof.z[side], buf, sizeof(double) * (size_t)n);
	}
	if (p->input_mode == WIM_ROAD_LEFT_BOTH)
		memcpy(prof.z[1], prof.z[0], sizeof(double) * (size_t)n);
	else if (p->input_mode == WIM_ROAD_RIGHT_BOTH)
		memcpy(prof.z[0], prof.z[1], sizeof(double) * (size_t)n);

	for (int side = 0; side < 2; side++) {
		double mean = 0;
		for (int i = 0; i < n; i++)
			mean += prof.z[side][i];
		mean /= n;
		for (int i = 0; i < n; i++)
			prof.z[side][i] -= mean;
		/* the joint is installed flush with the pavement around it */
		double z0 = wim_road_height(&prof, side, x_zero_m);
		for (int i = 0; i < n; i++)
			prof.z[side][i] -= z0;
	}
	fftw_destroy_plan(plan);
	fftw_free(spec);
	fftw_free(buf);
	*ret = prof;
	return 0;

free_profile:
	free(prof.z[0]);
	free(prof.z[1]);
free_fft:
	fftw_free(spec);
	fftw_free(buf);
	return r;
}

void wim_road_profile_free(struct wim_road_profile *r)
{
	if (!r)
		return;
	free(r->z[0]);
	free(r->z[1]);
	r->z[0] = r->z[1] = NULL;
	r->n = 0;
}

double wim_road_height(const struct wim_road_profile *r, int side, double x_m)
{
	if (!r || r->n < 1 || side < 0 || side > 1)
		return 0.0;
	double s = (x_m - r->x0_m) / r->dx_m;
	if (!(s >= 0) || s > r->n - 1)
		return 0.0;
	int i = (int)s;
	if (i >= r->n - 1)
		return r->z[side][r->n - 1];
	double f = s - i;
	return r->z[side][i] + f * (r->z[side][i + 1] - r->z[side][i]);
}

void wim_road_envelope(struct wim_road_profile *r, double patch_m)
{
	if (!r || r->n < 2 || !(patch_m > 0))
		return;
	double half_l = 0.5 * patch_m;
	int h = (int)floor(half_l / r->dx_m);
	if (h > ROAD_ENVELOPE_MAX_HALF)
		h = ROAD_ENVELOPE_MAX_HALF;
	if (h < 1)
		return; /* a patch shorter than two grid steps sees the grid as it is */
	double w[2 * ROAD_ENVELOPE_MAX_HALF + 1];
	double ring[2 * ROAD_ENVELOPE_MAX_HALF + 1];
	int R = 2 * h + 1;
	for (int k = -h; k <= h; k++) {
		double q = k * r->dx_m / half_l;
		w[k + h] = 1.0 - q * q * q * q;
	}
	for (int side = 0; side < 2; side++) {
		double *z = r->z[side];
		/* in place: the originals of the last h points are kept in a ring, the points ahead
		 * are still untouched in z */
		for (int i = 0; i < r->n; i++) {
			double s = 0, ws = 0;
			for (int k = -h; k <= h; k++) {
				int j = i + k;
				if (j < 0 || j >= r->n)
					continue; /* at the ends the patch is truncated and renormalised */
				s += w[k + h] * (k < 0 ? ring[j % R] : z[j]);
				ws += w[k + h];
			}
			ring[i % R] = z[i];
			z[i] = s / ws;
		}
	}
}
