/* joint.c: the lumped model of one lane segment of the modular expansion joint (seed 001,
 * Fig. 3), assembled once and advanced exactly in complex modal coordinates with loads held
 * linear between samples (first-order hold). Parameters, their YAML form and plausibility.
 *
 * Model choices:
 *  - Lamella: 5 nodal DOFs at y_k = k·L/4 (the seed's "modal masses"); the deflection between
 *    them is the 4th-order Lagrange polynomial through the five. Mass ρA∫NᵀN dy (consistent, so
 *    a load and the inertia see the same shape) and bending stiffness EI∫N''ᵀN'' dy, both by
 *    5-point Gauss–Legendre, which is exact for these degree-8 and degree-4 integrands. A free
 *    lamella keeps its two rigid-body shapes (K singular); the mounts hold it.
 *  - Support bar: rigid, hub z_b and pitch θ_b about its CG midway between its bearings, which
 *    sit at wim_joint_bearing_x_m() for the nominal gap; a point at x moves z_b + (x − x_c)·θ_b.
 *  - Mounts: linear spring + damper between two displacements: lamella j at y = bar_y[b] and
 *    bar b at the lamella's centre x_j (lamella/bar); bar b at its front and rear bearing and
 *    the ground (bar/bridge, bar/road). The load cells read the force of the front and rear
 *    mounts, plus the dead-weight preload (K q₀ = weight).
 *  - Damping: the mount dampers (non-proportional) plus β·K_bend on lamella bending, with
 *    β = 2·lamella_zeta/ω₁ and ω₁ the first undamped mode whose strain energy is mostly
 *    lamella bending: the structural damping then contributes lamella_zeta where it matters.
 *  - Integration: x = [ω_s·q; q̇] (ω_s only balances the two halves for the eigen-solver),
 *    ẋ = A x + B f, A = V Λ V⁻¹. Per modal coordinate η = (V⁻¹x)_m, with the load linear over
 *    the step, η⁺ = e^{λh} η + h(φ₁ − φ₂)(λh) p₀ + h φ₂(λh) p₁, φ₁(z) = (eᶻ − 1)/z,
 *    φ₂(z) = (eᶻ − 1 − z)/z²: exact for the model. Only one coordinate of each conjugate pair
 *    is kept (x = Σ 2·Re(v η)); the real-valued outputs fold that factor into their rows.
 *    Positions are deviations from the dead-weight equilibrium, so rest is η = 0.
 *  - Modes: one per conjugate pair (each real eigenvalue of an overdamped mode on its own),
 *    f = |λ|/2π and ζ = −Re λ/|λ| (so f·√(1 − ζ²) is the ringing frequency); the dominant
 *    DOF is the one with the largest share of modal kinetic energy Re(φᵢ*·(Mφ)ᵢ).
 *  - Idle: the outputs are bounded by Σ_m c_m·|η_m| ≤ √(Σc_m²·Σ|η_m|²), c_m the largest
 *    bearing gain (or lamella deflection times the mount stiffness) of coordinate m; every
 *    |η_m| only decays without load, so the bound holds from then on. Far below the idle
 *    threshold the state is set to exact rest, after which a step costs a flag test. */
#include "wim/sim/joint.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wim/linalg.h"

#define NN WIM_JOINT_NODES
#define MAX_NODES (WIM_MAX_LAMELLAE * NN)
#define MAX_MD (2 * WIM_JOINT_MAX_DOF) /* modal coordinates: at most one per state eigenvalue */
#define BLK 4 /* per-sample loops work on blocks of 4 modal coordinates */
#define IDLE_FLOOR_N 1e-3 /* wim_joint_idle(): below the load cells' noise floor */
#define REST_FLOOR_N 1e-7 /* snap to exact rest: far below anything measurable */

struct wim_joint {
	struct wim_joint_params p;
	double h_s;
	int n_lam, n_bars, n_dof, n_bear, n_nodes;
	int n_md; /* modal coordinates kept */
	int n_md_pad; /* n_md rounded up to BLK; the padding coordinates are all zero */
	/* per modal coordinate, real and imaginary parts apart so the loops vectorise */
	double ph_re[MAX_MD], ph_im[MAX_MD]; /* e^{λh} */
	double a_re[MAX_MD], a_im[MAX_MD]; /* weight of the previous sample's load */
	double b_re[MAX_MD], b_im[MAX_MD]; /* weight of this sample's load */
	double eta_re[MAX_MD], eta_im[MAX_MD];
	double pp_re[MAX_MD], pp_im[MAX_MD]; /* modal input of the previous sample's loads */
	double win_re[MAX_NODES][MAX_MD], win_im[MAX_NODES][MAX_MD]; /* nodal load → modal input */
	double wout_re[WIM_JOINT_MAX_BEARINGS][MAX_MD], wout_im[WIM_JOINT_MAX_BEARINGS][MAX_MD];
	double wdef_re[MAX_NODES][MAX_MD], wdef_im[MAX_NODES][MAX_MD]; /* η → nodal deflection */
	double f_now[MAX_NODES]; /* consistent nodal loads of this sample */
	unsigned mask_now; /* lamellae that carry a load now */
	bool prev_loaded;
	bool at_rest; /* η is exactly zero */
	double idle_g2; /* Σ_m c_m²: |any output| ≤ sqrt(idle_g2·Σ|η|²) */
	double preload_n[WIM_JOINT_MAX_BEARINGS];
	double infl[WIM_JOINT_MAX_BEARINGS][MAX_NODES]; /* static bearing force per unit nodal load */
	int n_modes;
	struct wim_mode modes[MAX_MD];
};

/* ---- parameters ---------------------------------------------------------------------- */

void wim_joint_params_default(struct wim_joint_params *p)
{
	memset(p, 0, sizeof(*p));
	wim_joint_geometry_default(&p->geom);
	/* Targets: seed 001 (21 vertical modes in 98–986 Hz, first lamella bending ≈ 100 Hz) and
	 * seed 000 Fig. 3a (modal damping 1–7 %). The default lane segment then has: three
	 * two-span bending modes at 98.2–98.3 Hz (the three lamellae, barely coupled; nodes near
	 * the bars, so they show little in the load cells), twelve lamella-on-mount modes 109–161 Hz and
	 * three higher bending modes 278–295 Hz, bar hub modes ≈ 650 Hz and bar pitch modes ≈ 985 Hz.
	 *
	 * Lamella: a box girder about twice the usual width (seed 000): 160 mm wide, 100 mm high,
	 * 10 mm walls ≈ 38 kg/m of steel, with the diamond top plates and fittings ≈ 55 kg/m. */
	p->lamella_mass_kg_m = 55.0;
	/* The section alone gives EI ≈ 1.5e6 N·m²; one 4th-order polynomial over the 3.75 m
	 * segment stiffens the two-span bending shape (over-estimating it by ≈ 1.35 in frequency)
	 * and the model has no shear, bar or mount-seat compliance, so EI is an effective value,
	 * chosen to put the first bending mode at the seed's ≈ 100 Hz (98 Hz): f ∝ √EI. */
	p->lamella_ei_nm2 = 5.0e5;
	/* 1 % at the first bending mode, the lower end of seed 000's 1–7 %: welded steel girders
	 * carry little damping of their own; the higher bending modes get 3–4 % (stiffness-
	 * proportional) and the elastomers supply the rest. */
	p->lamella_zeta = 0.01;
	/* Support bar: steel beam spanning 0.94 m between its bearings (total joint width
	 * 0.64 m + 2 × 0.15 m), ≈ 48 kg/m; a uniform bar: J = m·l²/12. */
	p->bar_mass_kg = 45.0;
	p->bar_pitch_inertia_kgm2 = 3.3;
	/* Lamella/bar elastomer (one pad per crossing), 60 kN/mm: stiff enough that the lamella-
	 * on-mount modes stay above the first bending (lowest 109 Hz), soft enough to be an
	 * elastomer. The damper gives those modes 1.7–3.4 % (loss factor ≈ 0.04–0.07). */
	p->mount_lb_k_n_m = 6.0e7;
	p->mount_lb_c_ns_m = 4.0e3;
	/* Sliding bearings with load cell and elastomer seat, 275 kN/mm each, place the bar pitch
	 * modes at the seed's top frequency (985 Hz) and the hub modes at ≈ 650 Hz; the dampers
	 * give them 5–6 %, the upper end of the observed range. */
	p->mount_bb_k_n_m = 2.75e8;
	p->mount_bb_c_ns_m = 4.0e3;
	p->mount_br_k_n_m = 2.75e8;
	p->mount_br_c_ns_m = 4.0e3;
	p->gravity_m_s2 = 9.81;
}

/* Plausible ranges, shared by the YAML reader (errors at the key) and the check. */
struct prange {
	const char *key;
	size_t off;
	double min, max;
};

#define PR(f, lo, hi)                                                                                        \
	{                                                                                                    \
#f, offsetof(struct wim_joint_params, f), lo, hi                                             \
	}
static const struct prange pranges[] = {
	PR(lamella_mass_kg_m, 1.0, 1000.0),
	PR(lamella_ei_nm2, 1e3, 1e10),
	PR(lamella_zeta, 0.0, 0.2),
	PR(bar_mass_kg, 0.1, 5000.0),
	PR(bar_pitch_inertia_kgm2, 1e-4, 1e4),
	PR(mount_lb_k_n_m, 1e3, 1e11),
	PR(mount_lb_c_ns_m, 0.0, 1e7),
	PR(mount_bb_k_n_m, 1e3, 1e11),
	PR(mount_bb_c_ns_m, 0.0, 1e7),
	PR(mount_br_k_n_m, 1e3, 1e11),
	PR(mount_br_c_ns_m, 0.0, 1e7),
	PR(gravity_m_s2, 0.0, 20.0),
};
#undef PR

static double *pfield(struct wim_joint_params *p, const struct prange *r)
{
	return (double *)((char *)p + r->off);
}

int wim_joint_params_check(const struct wim_joint_params *p, struct wim_diag *diag)
{
	int r = wim_joint_geometry_check(&p->geom, diag);
	if (r)
		return r;
	for (size_t i = 0; i < WIM_ARRAY_SIZE(pranges); i++) {
		double v = *pfield((struct wim_joint_params *)p, &pranges[i]);
		if (!(v >= pranges[i].min && v <= pranges[i].max))
			return wim_diag_set(diag, -EINVAL, NULL, 0, 0, "joint: %s = %g outside [%g, %g]",
					    pranges[i].key, v, pranges[i].min, pranges[i].max);
	}
	return 0;
}

int wim_joint_params_parse(struct wim_yctx *c, const struct wim_ynode *node, struct wim_joint_params *ret)
{
	struct wim_joint_params p;
	wim_joint_params_default(&p);
	if (c->err)
		return c->err;
	if (!node || node->type != WIM_Y_MAP)
		return wim_y_error(c, node, "joint parameters must be a mapping");
	int r = wim_joint_geometry_parse(c, node, &p.geom);
	if (r)
		return r;
	for (size_t i = 0; i < WIM_ARRAY_SIZE(pranges); i++) {
		double *f = pfield(&p, &pranges[i]);
		*f = wim_y_num(c, node, pranges[i].key, false, *f, pranges[i].min, pranges[i].max);
	}
	if (wim_y_check_unused(c, node))
		return c->err;
	if (c->err)
		return c->err;
	struct wim_diag d = { 0 };
	if (wim_joint_params_check(&p, &d))
		return wim_y_error(c, node, "%s", d.msg);
	*ret = p;
	return 0;
}

/* ---- shape functions ----------------------------------------------------------------- */

/* Lagrange basis through s_k = k/4 on s = y/L ∈ [0, 1], as polynomial coefficients. */
static void basis_coeffs(double ret_c[NN][NN])
{
	for (int k = 0; k < NN; k++) {
		double poly[NN] = { 1.0 };
		int deg = 0;
		for (int m = 0; m < NN; m++) {
			if (m == k)
				continue;
			double sm = m / 4.0, den = (k - m) / 4.0;
			/* poly *= (s − s_m)/den */
			for (int e = deg + 1; e >= 0; e--) {
				double lo = e > 0 ? poly[e - 1] : 0.0, hi = e <= deg ? poly[e] : 0.0;
				poly[e] = (lo - sm * hi) / den;
			}
			deg++;
		}
		memcpy(ret_c[k], poly, sizeof(poly));
	}
}

static void shape(double s, double ret_n[NN])
{
	for (int k = 0; k < NN; k++) {
		double v = 1.0;
		for (int m = 0; m < NN; m++)
			if (m != k)
				v *= (s - m / 4.0) / ((k - m) / 4.0);
		ret_n[k] = v;
	}
}

static double seg_s(const struct wim_joint *j, double y_m)
{
	double s = y_m / j->p.geom.segment_length_m;
	return s < 0.0 ? 0.0 : s > 1.0 ? 1.0 : s;
}

/* Lamella element matrices: mass (per ρA·L) and bending stiffness (per EI/L³) in s. */
static void lamella_element(double ret_m[NN][NN], double ret_k[NN][NN])
{
	static const double gx[5] = { -0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
				      0.9061798459386640 };
	static const double gw[5] = { 0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
				      0.4786286704993665, 0.2369268850561891 };
	double c[NN][NN];
	basis_coeffs(c);
	memset(ret_m, 0, sizeof(double) * NN * NN);
	memset(ret_k, 0, sizeof(double) * NN * NN);
	for (int g = 0; g < 5; g++) {
		double s = 0.5 * (gx[g] + 1.0), w = 0.5 * gw[g];
		double n[NN], d2[NN];
		for (int k = 0; k < NN; k++) {
			n[k] = d2[k] = 0.0;
			for (int e = NN - 1; e >= 0; e--)
				n[k] = n[k] * s + c[k][e];
			for (int e = NN - 1; e >= 2; e--)
				d2[k] = d2[k] * s + e * (e - 1) * c[k][e];
		}
		for (int a = 0; a < NN; a++)
			for (int b = 0; b < NN; b++) {
				ret_m[a][b] += w * n[a] * n[b];
				ret_k[a][b] += w * d2[a] * d2[b];
			}
	}
}

/* ---- assembly -------------------------------------------------------------------------- */

struct system {
	int n;
	double *M, *K, *C, *Kb; /* n x n */
	double *gk, *gc; /* n_bear x n: output rows on q and on q̇ */
	double *fg; /* dead weight, n */
};

static int lam_dof(int lamella, int node)
{
	return lamella * NN + node;
}

static void add_mount(double *K, double *C, int n, const double *g, double k, double c)
{
	for (int a = 0; a < n; a++) {
		if (g[a] == 0.0)
			continue;
		for (int b = 0; b < n; b++) {
			K[a * n + b] += k * g[a] * g[b];
			C[a * n + b] += c * g[a] * g[b];
		}
	}
}

static void assemble(const struct wim_joint_params *p, int nl, int nb, struct system *ret_s)
{
	struct system *s = ret_s;
	const struct wim_joint_geometry *geo = &p->geom;
	int n = s->n, bar0 = nl * NN;
	double me[NN][NN], ke[NN][NN], L = geo->segment_length_m;
	lamella_element(me, ke);
	double mscale = p->lamella_mass_kg_m * L, kscale = p->lamella_ei_nm2 / (L * L * L);
	for (int l = 0; l < nl; l++)
		for (int a = 0; a < NN; a++)
			for (int b = 0; b < NN; b++) {
				int i = lam_dof(l, a), k = lam_dof(l, b);
				s->M[i * n + k] = mscale * me[a][b];
				s->Kb[i * n + k] = kscale * ke[a][b];
				s->K[i * n + k] = kscale * ke[a][b];
			}
	double xf = wim_joint_bearing_x_m(geo, geo->gap_nominal_m, WIM_END_FRONT);
	double xr = wim_joint_bearing_x_m(geo, geo->gap_nominal_m, WIM_END_REAR);
	double xc = 0.5 * (xf + xr);
	double g[WIM_JOINT_MAX_DOF];
	for (int b = 0; b < nb; b++) {
		int zb = bar0 + 2 * b, tb = zb + 1;
		s->M[zb * n + zb] = p->bar_mass_kg;
		s->M[tb * n + tb] = p->bar_pitch_inertia_kgm2;
		double nb_y[NN];
		shape(geo->bar_y_m[b] / L, nb_y);
		for (int l = 0; l < nl; l++) {
			memset(g, 0, sizeof(double) * n);
			for (int k = 0; k < NN; k++)
				g[lam_dof(l, k)] = nb_y[k];
			g[zb] = -1.0;
			g[tb] = -(wim_joint_lamella_x_m(geo, geo->gap_nominal_m, l) - xc);
			add_mount(s->K, s->C, n, g, p->mount_lb_k_n_m, p->mount_lb_c_ns_m);
		}
		for (int e = 0; e < 2; e++) {
			double k = e ? p->mount_br_k_n_m : p->mount_bb_k_n_m;
			double c = e ? p->mount_br_c_ns_m : p->mount_bb_c_ns_m;
			memset(g, 0, sizeof(double) * n);
			g[zb] = 1.0;
			g[tb] = (e ? xr : xf) - xc;
			add_mount(s->K, s->C, n, g, k, c);
			double *rk = s->gk + (2 * b + e) * n, *rc = s->gc + (2 * b + e) * n;
			for (int i = 0; i < n; i++) {
				rk[i] = k * g[i];
				rc[i] = c * g[i];
			}
		}
	}
	/* dead weight: M times the unit downward translation of every body (pitch DOFs none) */
	for (int i = 0; i < n; i++) {
		bool pitch = i >= bar0 && (i - bar0) % 2 == 1;
		double sum = 0;
		for (int k = 0; k < n; k++) {
			bool kp = k >= bar0 && (k - bar0) % 2 == 1;
			if (!kp)
				sum += s->M[i * n + k];
		}
		s->fg[i] = pitch ? 0.0 : sum * p->gravity_m_s2;
	}
}

static void dof_label(int nl, int dof, char *buf, size_t len)
{
	if (dof < nl * NN)
		snprintf(buf, len, "lamella %d node %d", dof / NN + 1, dof % NN + 1);
	else
		snprintf(buf, len, "bar %d %s", (dof - nl * NN) / 2 + 1,
			 (dof - nl * NN) % 2 ? "pitch" : "hub");
}

static int cmp_mode(const void *a, const void *b)
{
	double fa = ((const struct wim_mode *)a)->f_hz, fb = ((const struct wim_mode *)b)->f_hz;
	return fa < fb ? -1 : fa > fb;
}

/* Structural damping coefficient: see the header comment. */
static int bending_beta(const struct wim_joint_params *p, const struct system *s, double *ret_beta)
{
	int n = s->n, r = -ENOMEM;
	double *w = malloc(sizeof(double) * n), *v = malloc(sizeof(double) * n * n);
	if (!w || !v)
		goto free_vectors;
	if ((r = wim_la_sym_eig(n, s->K, s->M, w, v)))
		goto free_vectors;
	double best_share = -1.0, omega = sqrt(fmax(w[0], 0.0));
	for (int m = 0; m < n; m++) {
		double eb = 0, et = 0;
		for (int a = 0; a < n; a++)
			for (int b = 0; b < n; b++) {
				double va = v[a * n + m], vb = v[b * n + m];
				eb += va * s->Kb[a * n + b] * vb;
				et += va * s->K[a * n + b] * vb;
			}
		double share = et > 0 ? eb / et : 0;
		if (share >= 0.5) {
			omega = sqrt(w[m]);
			break;
		}
		if (share > best_share) {
			best_share = share;
			omega = sqrt(w[m]);
		}
	}
	*ret_beta = omega > 0 ? 2.0 * p->lamella_zeta / omega : 0.0;
	r = 0;
free_vectors:
	free(w);
	free(v);
	return r;
}

/* φ₁(z) = (eᶻ − 1)/z and φ₂(z) = (eᶻ − 1 − z)/z², by series where they cancel. */
static void phi12(double complex z, double complex *ret_p1, double complex *ret_p2)
{
	if (cabs(z) < 0.1) {
		double complex p1 = 0, p2 = 0, t = 1.0; /* t = zᵏ/k! */
		for (int k = 0; k < 14; k++) {
			p1 += t / (k + 1);
			p2 += t / ((k + 1) * (k + 2));
			t *= z / (k + 1);
		}
		*ret_p1 = p1;
		*ret_p2 = p2;
		return;
	}
	double complex e = cexp(z);
	*ret_p1 = (e - 1.0) / z;
	*ret_p2 = (e - 1.0 - z) / (z * z);
}

struct work {
	struct system s;
	double *minv_k, *minv_c, *minv_e, *A, *X;
	double complex *lam, *V, *U;
};

static void work_free(struct work *w)
{
	free(w->s.M);
	free(w->minv_k);
	free(w->lam);
}

static int work_alloc(struct work *w, int n, int nb)
{
	size_t nn = (size_t)n * n, n2 = 2 * (size_t)n;
	memset(w, 0, sizeof(*w));
	w->s.n = n;
	/* three blocks so that the cleanup is three frees */
	double *d = calloc(4 * nn + 2 * (size_t)nb * n + n, sizeof(double));
	double *e = calloc(3 * nn + n2 * n2 + (size_t)n * (n + 1), sizeof(double));
	double complex *z = calloc(n2 + 2 * n2 * n2, sizeof(double complex));
	w->s.M = d;
	w->minv_k = e;
	w->lam = z;
	if (!d || !e || !z) {
		work_free(w);
		return -ENOMEM;
	}
	w->s.K = d + nn;
	w->s.C = d + 2 * nn;
	w->s.Kb = d + 3 * nn;
	w->s.gk = d + 4 * nn;
	w->s.gc = w->s.gk + (size_t)nb * n;
	w->s.fg = w->s.gc + (size_t)nb * n;
	w->minv_c = e + nn;
	w->minv_e = e + 2 * nn; /* M⁻¹ (all columns) */
	w->A = e + 3 * nn;
	w->X = w->A + n2 * n2; /* K⁻¹ [E | f_g]: n x (n + 1) */
	w->V = z + n2;
	w->U = w->V + n2 * n2;
	return 0;
}

static void label_mode(struct wim_joint *j, const struct system *s, const double complex *phi,
		       struct wim_mode *ret_mode)
{
	int n = s->n, best = 0, second = -1;
	double e[WIM_JOINT_MAX_DOF], tot = 0;
	for (int i = 0; i < n; i++) {
		double complex mp = 0;
		for (int k = 0; k < n; k++)
			mp += s->M[i * n + k] * phi[k];
		e[i] = fmax(0.0, creal(conj(phi[i]) * mp));
		tot += e[i];
	}
	for (int i = 1; i < n; i++)
		if (e[i] > e[best])
			best = i;
	for (int i = 0; i < n; i++)
		if (i != best && (second < 0 || e[i] > e[second]))
			second = i;
	dof_label(j->n_lam, best, ret_mode->dominant, sizeof(ret_mode->dominant));
	ret_mode->share = tot > 0 ? e[best] / tot : 0;
	if (second >= 0) {
		dof_label(j->n_lam, second, ret_mode->second, sizeof(ret_mode->second));
		ret_mode->second_share = tot > 0 ? e[second] / tot : 0;
	}
}

int wim_joint_create(const struct wim_joint_params *p, double sample_rate_hz, struct wim_joint **ret,
		     struct wim_diag *diag)
{
	int r = wim_joint_params_check(p, diag);
	if (r)
		return r;
	if (!(sample_rate_hz >= 100.0 && sample_rate_hz <= 1e7))
		return wim_diag_set(diag, -EINVAL, NULL, 0, 0, "joint: sample rate %g Hz outside [100, 1e7]",
				    sample_rate_hz);
	struct wim_joint *j = calloc(1, sizeof(*j));
	if (!j)
		return -ENOMEM;
	j->p = *p;
	j->h_s = 1.0 / sample_rate_hz;
	j->n_lam = p->geom.n_lamellae;
	j->n_bars = p->geom.n_bars;
	j->n_nodes = j->n_lam * NN;
	j->n_dof = j->n_nodes + 2 * j->n_bars;
	j->n_bear = 2 * j->n_bars;
	int n = j->n_dof, n2 = 2 * n, nb = j->n_bear, nq = j->n_nodes;
	struct work w;
	if ((r = work_alloc(&w, n, nb)))
		goto free_joint;
	struct system *s = &w.s;
	assemble(p, j->n_lam, j->n_bars, s);

	double beta;
	if ((r = bending_beta(p, s, &beta)))
		goto numeric_failure;
	for (int i = 0; i < n * n; i++)
		s->C[i] += beta * s->Kb[i];

	/* statics: K⁻¹ on the nodal unit loads and on the dead weight */
	double *rhs = w.X; /* n x (n + 1), first n columns identity */
	for (int i = 0; i < n; i++) {
		for (int k = 0; k < n; k++)
			rhs[i * (n + 1) + k] = i == k;
		rhs[i * (n + 1) + n] = s->fg[i];
	}
	if ((r = wim_la_solve(n, n + 1, s->K, rhs, w.X)))
		goto numeric_failure;
	for (int o = 0; o < nb; o++) {
		for (int i = 0; i < nq; i++) {
			double f = 0;
			for (int k = 0; k < n; k++)
				f += s->gk[o * n + k] * w.X[k * (n + 1) + i];
			j->infl[o][i] = f;
		}
		double f = 0;
		for (int k = 0; k < n; k++)
			f += s->gk[o * n + k] * w.X[k * (n + 1) + n];
		j->preload_n[o] = f;
	}

	/* state matrix in x = [ω_s q; q̇]; ω_s is the geometric middle of the expected band */
	double ws = 2 * M_PI * 300.0;
	for (int i = 0; i < n * n; i++)
		w.minv_e[i] = (i / n) == (i % n);
	if ((r = wim_la_solve(n, n, s->M, s->K, w.minv_k)) ||
	    (r = wim_la_solve(n, n, s->M, s->C, w.minv_c)) ||
	    (r = wim_la_solve(n, n, s->M, w.minv_e, w.minv_e)))
		goto numeric_failure;
	memset(w.A, 0, sizeof(double) * n2 * n2);
	for (int i = 0; i < n; i++) {
		w.A[i * n2 + n + i] = ws;
		for (int k = 0; k < n; k++) {
			w.A[(n + i) * n2 + k] = -w.minv_k[i * n + k] / ws;
			w.A[(n + i) * n2 + n + k] = -w.minv_c[i * n + k];
		}
	}
	if ((r = wim_la_eig(n2, w.A, w.lam, w.V)) || (r = wim_la_zinv(n2, w.V, w.U)))
		goto numeric_failure;
	/* a (nearly) defective A, e.g. a critically damped mode, has no usable modal basis */
	for (int a = 0; a < n2; a++)
		for (int b = 0; b < n2; b++) {
			double complex e = 0;
			for (int k = 0; k < n2; k++)
				e += w.U[(size_t)a * n2 + k] * w.V[(size_t)k * n2 + b];
			if (cabs(e - (a == b)) > 1e-6) {
				r = wim_diag_set(
					diag, -EDOM, NULL, 0, 0,
					"joint: no modal basis (nearly repeated, critically damped modes)");
				goto free_work;
			}
		}

	/* keep one of each conjugate pair (weight 2) and every real eigenvalue (weight 1) */
	int md = 0;
	for (int e = 0; e < n2; e++) {
		double complex lam = w.lam[e];
		if (cimag(lam) < 0.0)
			continue;
		if (creal(lam) > 1e-9 * cabs(lam)) {
			r = wim_diag_set(diag, -EDOM, NULL, 0, 0, "joint: mode %d is not damped (Re λ = %g)",
					 e, creal(lam));
			goto free_work;
		}
		double wt = cimag(lam) > 0.0 ? 2.0 : 1.0;
		double complex p1, p2, ph = cexp(lam * j->h_s);
		phi12(lam * j->h_s, &p1, &p2);
		double complex ca = j->h_s * (p1 - p2), cb = j->h_s * p2;
		j->ph_re[md] = creal(ph);
		j->ph_im[md] = cimag(ph);
		j->a_re[md] = creal(ca);
		j->a_im[md] = cimag(ca);
		j->b_re[md] = creal(cb);
		j->b_im[md] = cimag(cb);
		for (int i = 0; i < nq; i++) {
			double complex v = 0;
			for (int k = 0; k < n; k++)
				v += w.U[(size_t)e * n2 + n + k] * w.minv_e[k * n + i];
			j->win_re[i][md] = creal(v);
			j->win_im[i][md] = cimag(v);
			double complex d = wt * w.V[(size_t)i * n2 + e] / ws;
			j->wdef_re[i][md] = creal(d);
			j->wdef_im[i][md] = cimag(d);
		}
		for (int o = 0; o < nb; o++) {
			double complex y = 0;
			for (int k = 0; k < n; k++)
				y += s->gk[o * n + k] * w.V[(size_t)k * n2 + e] / ws +
				     s->gc[o * n + k] * w.V[(size_t)(n + k) * n2 + e];
			j->wout_re[o][md] = creal(wt * y);
			j->wout_im[o][md] = cimag(wt * y);
		}
		/* bound on every output per unit |η|: bearings, and deflection seen through a mount */
		double cm = 0;
		for (int o = 0; o < nb; o++)
			cm = fmax(cm, hypot(j->wout_re[o][md], j->wout_im[o][md]));
		for (int i = 0; i < nq; i++)
			cm = fmax(cm, p->mount_lb_k_n_m * hypot(j->wdef_re[i][md], j->wdef_im[i][md]));
		j->idle_g2 += cm * cm;

		struct wim_mode *mo = &j->modes[md];
		memset(mo, 0, sizeof(*mo));
		mo->f_hz = cabs(lam) / (2 * M_PI);
		mo->zeta = -creal(lam) / cabs(lam);
		double complex phi[WIM_JOINT_MAX_DOF];
		for (int k = 0; k < n; k++)
			phi[k] = w.V[(size_t)k * n2 + e];
		label_mode(j, s, phi, mo);
		md++;
	}
	j->n_md = md;
	j->n_md_pad = (md + BLK - 1) / BLK * BLK;
	j->n_modes = md;
	qsort(j->modes, (size_t)md, sizeof(j->modes[0]), cmp_mode);
	j->at_rest = true;
	work_free(&w);
	*ret = j;
	return 0;
numeric_failure:
	wim_diag_set(diag, r, NULL, 0, 0, "joint: the model's matrices are singular or ill-posed (%s)",
		     wim_strerror(r));
free_work:
	work_free(&w);
free_joint:
	free(j);
	return r;
}

void wim_joint_free(struct wim_joint *j)
{
	free(j);
}

int wim_joint_n_dof(const struct wim_joint *j)
{
	return j->n_dof;
}

int wim_joint_n_bearings(const struct wim_joint *j)
{
	return j->n_bear;
}

int wim_joint_modes(const struct wim_joint *j, struct wim_mode *ret, int max, int *ret_n)
{
	if (max < 0 || (max > 0 && !ret))
		return -EINVAL;
	int n = j->n_modes < max ? j->n_modes : max;
	if (n > 0)
		memcpy(ret, j->modes, sizeof(*ret) * (size_t)n);
	*ret_n = j->n_modes;
	return 0;
}

/* ---- per sample ------------------------------------------------------------------------ */

void wim_joint_clear_loads(struct wim_joint *j)
{
	for (int l = 0; l < j->n_lam; l++)
		if (j->mask_now & (1u << l))
			memset(&j->f_now[l * NN], 0, sizeof(double) * NN);
	j->mask_now = 0;
}

void wim_joint_add_load(struct wim_joint *j, int lamella, double y_m, double force_n)
{
	if (lamella < 0 || lamella >= j->n_lam || force_n == 0.0 || !isfinite(force_n))
		return;
	double n[NN];
	shape(seg_s(j, y_m), n);
	for (int k = 0; k < NN; k++)
		j->f_now[lamella * NN + k] += n[k] * force_n;
	j->mask_now |= 1u << lamella;
}

void wim_joint_step(struct wim_joint *j)
{
	bool loaded = j->mask_now != 0;
	if (!loaded && !j->prev_loaded && j->at_rest)
		return;
	/* loops run over whole blocks of BLK coordinates (the padding is zero) so that the
	 * compiler turns the fixed inner loops into vector code */
	int nm = j->n_md_pad;
	double pr[MAX_MD] = { 0 }, pi[MAX_MD] = { 0 };
	for (int l = 0; l < j->n_lam; l++) {
		if (!(j->mask_now & (1u << l)))
			continue;
		for (int k = l * NN; k < (l + 1) * NN; k++) {
			double f = j->f_now[k];
			const double *wr = j->win_re[k], *wi = j->win_im[k];
			for (int m0 = 0; m0 < nm; m0 += BLK)
				for (int m = m0; m < m0 + BLK; m++) {
					pr[m] += wr[m] * f;
					pi[m] += wi[m] * f;
				}
		}
	}
	double e2[BLK] = { 0 };
	for (int m0 = 0; m0 < nm; m0 += BLK)
		for (int u = 0; u < BLK; u++) {
			int m = m0 + u;
			double er = j->eta_re[m], ei = j->eta_im[m];
			double nr = j->ph_re[m] * er - j->ph_im[m] * ei + j->a_re[m] * j->pp_re[m] -
				    j->a_im[m] * j->pp_im[m] + j->b_re[m] * pr[m] - j->b_im[m] * pi[m];
			double ni = j->ph_re[m] * ei + j->ph_im[m] * er + j->a_re[m] * j->pp_im[m] +
				    j->a_im[m] * j->pp_re[m] + j->b_re[m] * pi[m] + j->b_im[m] * pr[m];
			j->eta_re[m] = nr;
			j->eta_im[m] = ni;
			j->pp_re[m] = pr[m];
			j->pp_im[m] = pi[m];
			e2[u] += nr * nr + ni * ni;
		}
	j->prev_loaded = loaded;
	j->at_rest = false;
	if (!loaded && (e2[0] + e2[1] + e2[2] + e2[3]) * j->idle_g2 < REST_FLOOR_N * REST_FLOOR_N) {
		/* decayed far below the noise: exact rest makes the following idle steps free */
		memset(j->eta_re, 0, sizeof(j->eta_re));
		memset(j->eta_im, 0, sizeof(j->eta_im));
		j->at_rest = true;
	}
}

void wim_joint_bearing_forces(const struct wim_joint *j, double *ret_n)
{
	int nm = j->n_md_pad;
	for (int o = 0; o < j->n_bear; o++) {
		double f[BLK] = { 0 };
		if (!j->at_rest) {
			const double *wr = j->wout_re[o], *wi = j->wout_im[o];
			for (int m0 = 0; m0 < nm; m0 += BLK)
				for (int u = 0; u < BLK; u++)
					f[u] += wr[m0 + u] * j->eta_re[m0 + u] -
						wi[m0 + u] * j->eta_im[m0 + u];
		}
		ret_n[o] = j->preload_n[o] + ((f[0] + f[1]) + (f[2] + f[3]));
	}
}

void wim_joint_preload(const struct wim_joint *j, double *ret_n)
{
	memcpy(ret_n, j->preload_n, sizeof(double) * (size_t)j->n_bear);
}

double wim_joint_deflection_m(const struct wim_joint *j, int lamella, double y_m)
{
	if (lamella < 0 || lamella >= j->n_lam || j->at_rest)
		return 0.0;
	double n[NN], w = 0;
	shape(seg_s(j, y_m), n);
	for (int k = 0; k < NN; k++) {
		const double *wr = j->wdef_re[lamella * NN + k], *wi = j->wdef_im[lamella * NN + k];
		double q = 0;
		for (int m = 0; m < j->n_md; m++)
			q += wr[m] * j->eta_re[m] - wi[m] * j->eta_im[m];
		w += n[k] * q;
	}
	return w;
}

bool wim_joint_idle(const struct wim_joint *j)
{
	if (j->mask_now || j->prev_loaded)
		return false;
	if (j->at_rest)
		return true;
	double e2 = 0;
	for (int m = 0; m < j->n_md; m++)
		e2 += j->eta_re[m] * j->eta_re[m] + j->eta_im[m] * j->eta_im[m];
	return e2 * j->idle_g2 < IDLE_FLOOR_N * IDLE_FLOOR_N;
}

void wim_joint_reset(struct wim_joint *j)
{
	wim_joint_clear_loads(j);
	memset(j->eta_re, 0, sizeof(j->eta_re));
	memset(j->eta_im, 0, sizeof(j->eta_im));
	memset(j->pp_re, 0, sizeof(j->pp_re));
	memset(j->pp_im, 0, sizeof(j->pp_im));
	j->prev_loaded = false;
	j->at_rest = true;
}

int wim_joint_static_influence(const struct wim_joint *j, int lamella, double y_m, double *ret_n)
{
	if (lamella < 0 || lamella >= j->n_lam)
		return -EINVAL;
	double n[NN];
	shape(seg_s(j, y_m), n);
	for (int o = 0; o < j->n_bear; o++) {
		double f = 0;
		for (int k = 0; k < NN; k++)
			f += j->infl[o][lamella * NN + k] * n[k];
		ret_n[o] = f;
	}
	return 0;
}
