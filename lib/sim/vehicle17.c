/* vehicle17.c: the 17-DOF three-axle truck of seed 002 (Fig. 6, Table 3): one rigid body
 * (vertical, lateral, pitch, yaw, roll) and six wheels (vertical, lateral), linear upper
 * (suspension) and lower (tyre) springs and dampers, vertical and lateral, per side.
 *
 * Geometry (our reading of Table 3): axle i at x_i ahead of the body CG (L1 = 3.1 m ahead,
 * L2 = 0.4 m and L3 = 1.8 m behind); wheels at y = ±b1 (b1 = 0.9 m, half the track, y to the
 * left); the upper lateral springs act h1 = 0.8 m below the body CG, so body roll moves them
 * sideways; h2 = 1.0 m (CG above the lower lateral springs at the road) does not enter a model
 * whose wheels only translate; b2 = 0 (no lateral CG offset) is not a parameter. Coordinates:
 * z up, y left, pitch β nose up (a point at x moves z + x·β), yaw ψ nose left (y + x·ψ), roll
 * φ left side up (a point at y moves z + y·φ, a point h below the CG moves y + h·φ).
 * Tyre force of wheel w (compression positive) K_l·(z_R − z_w) + C_l·(ż_R − ż_w), zero when
 * negative (lift-off), optionally lagged like eq. 3 of seed 001 when the data file gives a
 * lag; the road rate is the slope of the linearly interpolated road inside a step. */
#include "vehicle_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "wim/linalg.h"

enum { Q_Z, Q_Y, Q_PITCH, Q_YAW, Q_ROLL, Q_WHEELS };

static inline int wz(int w)
{
	return Q_WHEELS + 2 * w;
}

static inline int wy(int w)
{
	return Q_WHEELS + 2 * w + 1;
}

static inline double side_y(const struct wim_veh_axle_params *a, int side)
{
	return side == 0 ? 0.5 * a->track_m : -0.5 * a->track_m;
}

/* a spring/damper whose deflection is c·q (three coefficients at most) */
static void add_element(int nq, double *K, double *C, const int *idx, const double *c, int n, double k,
			double d)
{
	for (int r = 0; r < n; r++)
		for (int s = 0; s < n; s++) {
			K[idx[r] * nq + idx[s]] += k * c[r] * c[s];
			if (C)
				C[idx[r] * nq + idx[s]] += d * c[r] * c[s];
		}
}

/* Internal stiffness and damping: suspensions vertical and lateral, tyres lateral; with_tyres
 * adds the vertical tyres (all, or only those without a lag state when lagged_out). */
static void k17(const struct wim_veh *v, bool with_tyres, bool lagged_out, double *K, double *C)
{
	const struct wim_veh_params *p = &v->p;
	const int nq = v->nq;
	const double h1 = p->bodies[0].h1_m;
	memset(K, 0, sizeof(double) * nq * nq);
	memset(C, 0, sizeof(double) * nq * nq);
	for (int i = 0; i < p->n_axles; i++) {
		const struct wim_veh_axle_params *a = &p->axles[i];
		for (int s = 0; s < 2; s++) {
			int w = 2 * i + s;
			int iv[4] = { wz(w), Q_Z, Q_PITCH, Q_ROLL };
			double cv[4] = { 1, -1, -a->x_m, -side_y(a, s) };
			add_element(nq, K, C, iv, cv, 4, 0.5 * a->susp_k_n_m, 0.5 * a->susp_d0_ns_m);
			int il[4] = { wy(w), Q_Y, Q_YAW, Q_ROLL };
			double cl[4] = { 1, -1, -a->x_m, -h1 };
			add_element(nq, K, C, il, cl, 4, a->susp_lat_k_n_m, a->susp_lat_c_ns_m);
			int it[1] = { wy(w) };
			double ct[1] = { 1 };
			add_element(nq, K, C, it, ct, 1, a->tyre_lat_k_n_m, a->tyre_lat_c_ns_m);
			if (with_tyres && !(lagged_out && a->tyre_lag_s > 0)) {
				int iz[1] = { wz(w) };
				add_element(nq, K, C, iz, ct, 1, 0.5 * a->tyre_k_n_m, a->tyre_c_ns_m);
			}
		}
	}
}

static int invert(int n, const double *A, double *ret)
{
	double eye[VEH_NQ_MAX * VEH_NQ_MAX] = { 0 };
	for (int k = 0; k < n; k++)
		eye[k * n + k] = 1;
	return wim_la_solve(n, n, A, eye, ret);
}

int wim_veh17_init(struct wim_veh *v, struct wim_diag *diag)
{
	const struct wim_veh_params *p = &v->p;
	const struct wim_veh_body_params *b = &p->bodies[0];
	const int nw = 2 * p->n_axles, nq = v->nq = Q_WHEELS + 2 * nw;
	v->nc = 0;
	v->nlag = nw;
	v->ns = 2 * nq + nw;
	double mp = v->payload_kg[0], xp = b->payload_x_m, g = WIM_VEH_G_M_S2;
	memset(v->M, 0, sizeof(v->M));
	memset(v->fg, 0, sizeof(v->fg));
	v->M[Q_Z * nq + Q_Z] = v->M[Q_Y * nq + Q_Y] = b->mass_kg + mp;
	v->M[Q_PITCH * nq + Q_PITCH] = b->pitch_inertia_kgm2 + mp * xp * xp;
	v->M[Q_YAW * nq + Q_YAW] = b->yaw_inertia_kgm2 + mp * xp * xp;
	v->M[Q_ROLL * nq + Q_ROLL] = b->roll_inertia_kgm2;
	v->M[Q_Z * nq + Q_PITCH] = v->M[Q_PITCH * nq + Q_Z] = mp * xp;
	v->M[Q_Y * nq + Q_YAW] = v->M[Q_YAW * nq + Q_Y] = mp * xp;
	v->fg[Q_Z] = -(b->mass_kg + mp) * g;
	v->fg[Q_PITCH] = -mp * xp * g;
	for (int w = 0; w < nw; w++) {
		double m = 0.5 * p->axles[w / 2].mass_kg;
		v->wheel_mass_kg[w] = m;
		v->M[wz(w) * nq + wz(w)] = v->M[wy(w) * nq + wy(w)] = m;
		v->fg[wz(w)] = -m * g;
	}
	double Mi[VEH_NQ_MAX * VEH_NQ_MAX], K[VEH_NQ_MAX * VEH_NQ_MAX], C[VEH_NQ_MAX * VEH_NQ_MAX],
		Kt[VEH_NQ_MAX * VEH_NQ_MAX], Inv[VEH_NQ_MAX * VEH_NQ_MAX];
	if (invert(nq, v->M, Mi))
		return wim_diag_set(diag, -EINVAL, p->name, 0, 0, "singular mass matrix");
	k17(v, false, false, K, C);
	wim_la_mul(nq, nq, nq, Mi, K, v->mik);
	wim_la_mul(nq, nq, nq, Mi, C, v->mic);
	wim_la_mul(nq, nq, 1, Mi, v->fg, v->mifg);
	k17(v, true, false, Kt, C);
	if (invert(nq, Kt, Inv))
		return wim_diag_set(diag, -EINVAL, p->name, 0, 0, "singular stiffness matrix");
	for (int r = 0; r < nq; r++)
		for (int s = 0; s < nq; s++)
			v->static_inv[r * VEH_NK_MAX + s] = Inv[r * nq + s];
	return 0;
}

static inline double tyre_force(const struct wim_veh_axle_params *a, double zr, double zrd, double z,
				double zd)
{
	double f = 0.5 * a->tyre_k_n_m * (zr - z) + a->tyre_c_ns_m * (zrd - zd);
	return f > 0 ? f : 0;
}

static void eval17(const struct wim_veh *v, const double *s, const double *zr, const double *zrd, double *ds)
{
	const int nq = v->nq, nw = 2 * v->p.n_axles;
	const double *q = s, *qd = s + nq, *fd = s + 2 * nq;
	memcpy(ds, qd, sizeof(double) * nq);
	double *acc = ds + nq;
	for (int r = 0; r < nq; r++) {
		const double *rk = v->mik + r * nq, *rc = v->mic + r * nq;
		double a = v->mifg[r];
		for (int k = 0; k < nq; k++)
			a -= rk[k] * q[k] + rc[k] * qd[k];
		acc[r] = a;
	}
	for (int w = 0; w < nw; w++) {
		const struct wim_veh_axle_params *a = &v->p.axles[w / 2];
		double fs = tyre_force(a, zr[w], zrd[w], q[wz(w)], qd[wz(w)]);
		if (a->tyre_lag_s > 0) {
			acc[wz(w)] += fd[w] / v->wheel_mass_kg[w];
			ds[2 * nq + w] = (fs - fd[w]) / a->tyre_lag_s;
		} else {
			acc[wz(w)] += fs / v->wheel_mass_kg[w];
			ds[2 * nq + w] = 0;
		}
	}
}

void wim_veh17_reset(struct wim_veh *v, const double *zr_left, const double *zr_right)
{
	const int nq = v->nq, nw = 2 * v->p.n_axles;
	double rhs[VEH_NQ_MAX];
	memcpy(rhs, v->fg, sizeof(double) * nq);
	for (int w = 0; w < nw; w++) {
		v->zr_m[w] = (w % 2 ? zr_right : zr_left)[w / 2];
		v->zr_rate_m_s[w] = 0;
		rhs[wz(w)] += 0.5 * v->p.axles[w / 2].tyre_k_n_m * v->zr_m[w];
	}
	memset(v->s, 0, sizeof(v->s));
	for (int r = 0; r < nq; r++) {
		double a = 0;
		for (int k = 0; k < nq; k++)
			a += v->static_inv[r * VEH_NK_MAX + k] * rhs[k];
		v->s[r] = a;
	}
	for (int w = 0; w < nw; w++)
		v->s[2 * nq + w] = tyre_force(&v->p.axles[w / 2], v->zr_m[w], 0, v->s[wz(w)], 0);
}

void wim_veh17_step(struct wim_veh *v, double dt, const double *zr0_left, const double *zr0_right,
		    const double *zr1_left, const double *zr1_right)
{
	const int ns = v->ns, nq = v->nq, nw = 2 * v->p.n_axles;
	double z0[VEH_NW_MAX], z1[VEH_NW_MAX], zm[VEH_NW_MAX], rate[VEH_NW_MAX];
	for (int w = 0; w < nw; w++) {
		z0[w] = (w % 2 ? zr0_right : zr0_left)[w / 2];
		z1[w] = (w % 2 ? zr1_right : zr1_left)[w / 2];
		zm[w] = 0.5 * (z0[w] + z1[w]);
		rate[w] = (z1[w] - z0[w]) / dt;
	}
	eval17(v, v->s, z0, rate, v->k1);
	for (int k = 0; k < ns; k++)
		v->tmp[k] = v->s[k] + 0.5 * dt * v->k1[k];
	eval17(v, v->tmp, zm, rate, v->k2);
	for (int k = 0; k < ns; k++)
		v->tmp[k] = v->s[k] + 0.5 * dt * v->k2[k];
	eval17(v, v->tmp, zm, rate, v->k3);
	for (int k = 0; k < ns; k++)
		v->tmp[k] = v->s[k] + dt * v->k3[k];
	eval17(v, v->tmp, z1, rate, v->k4);
	for (int k = 0; k < ns; k++)
		v->s[k] += dt / 6 * (v->k1[k] + 2 * v->k2[k] + 2 * v->k3[k] + v->k4[k]);
	for (int w = 0; w < nw; w++) {
		const struct wim_veh_axle_params *a = &v->p.axles[w / 2];
		if (a->tyre_lag_s <= 0)
			v->s[2 * nq + w] = tyre_force(a, z1[w], rate[w], v->s[wz(w)], v->s[nq + wz(w)]);
		v->zr_m[w] = z1[w];
		v->zr_rate_m_s[w] = rate[w];
	}
}

void wim_veh17_wheel_forces(const struct wim_veh *v, double *ret_left_n, double *ret_right_n)
{
	for (int i = 0; i < v->p.n_axles; i++) {
		ret_left_n[i] = v->s[2 * v->nq + 2 * i];
		ret_right_n[i] = v->s[2 * v->nq + 2 * i + 1];
	}
}

/* x = [q, q', F of the lagged wheels]; u and y per wheel [L0, R0, L1, ...]. */
int wim_veh17_state_space(const struct wim_veh *v, struct wim_veh_ss *ret)
{
	const int nq = v->nq, nw = 2 * v->p.n_axles;
	double K[VEH_NQ_MAX * VEH_NQ_MAX], C[VEH_NQ_MAX * VEH_NQ_MAX], Mi[VEH_NQ_MAX * VEH_NQ_MAX],
		MiK[VEH_NQ_MAX * VEH_NQ_MAX], MiC[VEH_NQ_MAX * VEH_NQ_MAX];
	int r = invert(nq, v->M, Mi);
	if (r)
		return r;
	k17(v, true, true, K, C);
	wim_la_mul(nq, nq, nq, Mi, K, MiK);
	wim_la_mul(nq, nq, nq, Mi, C, MiC);
	int lag[VEH_NW_MAX], nl = 0;
	for (int w = 0; w < nw; w++)
		lag[w] = v->p.axles[w / 2].tyre_lag_s > 0 ? nl++ : -1;
	const int nx = 2 * nq + nl;
	struct wim_veh_ss ss;
	if ((r = wim_veh_ss_alloc(&ss, nx, nw, nw)))
		return r;
	for (int a = 0; a < nq; a++) {
		ss.A[a * nx + nq + a] = 1;
		for (int b = 0; b < nq; b++) {
			ss.A[(nq + a) * nx + b] = -MiK[a * nq + b];
			ss.A[(nq + a) * nx + nq + b] = -MiC[a * nq + b];
		}
	}
	for (int w = 0; w < nw; w++) {
		const struct wim_veh_axle_params *a = &v->p.axles[w / 2];
		double kl = 0.5 * a->tyre_k_n_m, cl = a->tyre_c_ns_m, m = v->wheel_mass_kg[w];
		if (lag[w] >= 0) {
			int xl = 2 * nq + lag[w];
			double td = a->tyre_lag_s;
			ss.A[(nq + wz(w)) * nx + xl] = 1 / m;
			ss.A[xl * nx + wz(w)] = -kl / td;
			ss.A[xl * nx + nq + wz(w)] = -cl / td;
			ss.A[xl * nx + xl] = -1 / td;
			ss.B0[xl * nw + w] = kl / td;
			ss.B1[xl * nw + w] = cl / td;
			ss.C[w * nx + xl] = 1;
		} else {
			ss.B0[(nq + wz(w)) * nw + w] = kl / m;
			ss.B1[(nq + wz(w)) * nw + w] = cl / m;
			ss.C[w * nx + wz(w)] = -kl;
			ss.C[w * nx + nq + wz(w)] = -cl;
			ss.D0[w * nw + w] = kl;
			ss.D1[w * nw + w] = cl;
		}
	}
	*ret = ss;
	return 0;
}

int wim_veh17_modes(const struct wim_veh *v, struct wim_mode *ret, int max, int *ret_n)
{
	const int nq = v->nq, nw = 2 * v->p.n_axles;
	double K[VEH_NQ_MAX * VEH_NQ_MAX], C[VEH_NQ_MAX * VEH_NQ_MAX];
	char labels[VEH_NQ_MAX][WIM_MODE_LABEL_LEN];
	const char *nm = v->p.bodies[0].name;
	static const char *const what[Q_WHEELS] = { "vertical", "lateral", "pitch", "yaw", "roll" };
	for (int k = 0; k < Q_WHEELS; k++)
		snprintf(labels[k], WIM_MODE_LABEL_LEN, "%s %s", nm, what[k]);
	for (int w = 0; w < nw; w++) {
		snprintf(labels[wz(w)], WIM_MODE_LABEL_LEN, "wheel %d%c vertical", w / 2 + 1,
			 w % 2 ? 'R' : 'L');
		snprintf(labels[wy(w)], WIM_MODE_LABEL_LEN, "wheel %d%c lateral", w / 2 + 1,
			 w % 2 ? 'R' : 'L');
	}
	k17(v, true, false, K, C);
	return wim_veh_modes_from(nq, nq, NULL, v->M, v->M, K, (const char(*)[WIM_MODE_LABEL_LEN])labels, ret,
				  max, ret_n);
}
