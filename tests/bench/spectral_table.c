/* spectral_table.c: the dynamic-load floor a single-location WIM cannot beat: σ of the dynamic
 * axle and gross loads relative to the static ones (spectral method, seed 000) for every
 * shipped vehicle type, loaded, on ISO 8608 class A and B roads at 30-120 km/h; then the
 * agreement of the spectral method with its time-domain reference on the real models.
 * Usage: spectral_table [--duration S] [--seed N] [--no-time-domain]
 *   (S seconds of time domain per case, default 600; the matrix takes about half a minute) */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "wim/sim/spectral.h"
#include "wim_build_config.h"

#define MAX_TYPES 64
#define NAME_LEN 64

static const double speeds_kmh[] = { 30, 60, 90, 120 };
static const char classes[] = { 'A', 'B' };

static int cmp_names(const void *a, const void *b)
{
	return strcmp(a, b);
}

/* the vehicle files of config/vehicles, sorted so that the table is stable */
static int list_types(char (*ret)[NAME_LEN])
{
	char dir[1024];
	snprintf(dir, sizeof(dir), "%s/config/vehicles", WIM_SOURCE_ROOT);
	DIR *d = opendir(dir);
	if (!d) {
		perror(dir);
		return -1;
	}
	int n = 0;
	for (struct dirent *e; (e = readdir(d)) && n < MAX_TYPES;) {
		size_t l = strlen(e->d_name);
		if (l > 5 && l < NAME_LEN && !strcmp(e->d_name + l - 5, ".yaml")) {
			memcpy(ret[n], e->d_name, l - 5);
			ret[n++][l - 5] = 0;
		}
	}
	closedir(d);
	qsort(ret, (size_t)n, NAME_LEN, cmp_names);
	return n;
}

static int load_type(const char *name, struct wim_veh_params *p, double *payload)
{
	char path[1024];
	snprintf(path, sizeof(path), "%s/config/vehicles/%s.yaml", WIM_SOURCE_ROOT, name);
	struct wim_diag d = { 0 };
	if (wim_veh_params_load(path, p, &d)) {
		char buf[1024];
		fprintf(stderr, "spectral_table: %s\n", wim_diag_format(&d, buf, sizeof(buf)));
		return -1;
	}
	for (int b = 0; b < p->n_bodies; b++)
		payload[b] = p->bodies[b].payload_max_kg; /* loaded */
	return 0;
}

static void road_of_class(char cls, struct wim_road_params *road)
{
	wim_road_params_default(road);
	wim_iso8608_class_gd(cls, &road->gd_n0_m3);
}

static int floor_table(void)
{
	char names[MAX_TYPES][NAME_LEN];
	int n = list_types(names);
	if (n < 0)
		return 1;
	printf("# dynamic-load floor: sigma of the dynamic load / static load (%%), spectral method\n"
	       "# (seed 000), loaded vehicles, ISO 8608 w = 2, band 0.011-2.83 cycles/m, isotropic\n"
	       "# left/right coherence, each track its own profile, integral over the whole band\n");
	printf("%-14s %3s %4s %8s  %s\n", "vehicle", "cls", "kmh", "gross_kn", "gross   axle 1, 2, ...");
	for (int t = 0; t < n; t++) {
		struct wim_veh_params p;
		double payload[WIM_VEH_MAX_BODIES];
		if (load_type(names[t], &p, payload))
			return 1;
		struct wim_veh *v;
		if (wim_veh_create(&p, payload, &v, NULL)) {
			fprintf(stderr, "spectral_table: %s: cannot create\n", names[t]);
			return 1;
		}
		int na = wim_veh_n_axles(v);
		double sl[WIM_VEH_MAX_AXLES], sr[WIM_VEH_MAX_AXLES], gross = 0;
		wim_veh_static_wheel_loads(v, sl, sr);
		for (int i = 0; i < na; i++)
			gross += sl[i] + sr[i];
		for (size_t c = 0; c < sizeof(classes); c++)
			for (size_t k = 0; k < WIM_ARRAY_SIZE(speeds_kmh); k++) {
				struct wim_road_params road;
				road_of_class(classes[c], &road);
				struct wim_spectral_result res;
				int e = wim_spectral_vehicle(&p, payload, &road, speeds_kmh[k] / 3.6, 0, 0,
							     &res, NULL);
				if (e) {
					fprintf(stderr, "spectral_table: %s: %s\n", names[t],
						wim_strerror(e));
					wim_veh_free(v);
					return 1;
				}
				printf("%-14s %3c %4.0f %8.1f  %5.2f  ", names[t], classes[c], speeds_kmh[k],
				       gross * 1e-3, 100 * res.gross_sigma_n / gross);
				for (int i = 0; i < na; i++)
					printf(" %5.2f", 100 * res.axle_sigma_n[i] / (sl[i] + sr[i]));
				putchar('\n');
			}
		wim_veh_free(v);
	}
	return 0;
}

/* the cases of the agreement matrix: the planar types as they are (degressive dampers) and
 * with linear dampers (p_C = p_R = 0, which is what the spectral method linearises to) */
struct td_case {
	const char *type;
	int linear;
};

/* One row of the matrix; the worst deviation (gross, axle or wheel) to ret_worst. */
static int agreement_row(const struct td_case *tc, const struct wim_veh_params *p, const double *payload,
			 char cls, double speed_kmh, double duration_s, uint64_t seed, double *ret_worst)
{
	const char *damper = p->model == WIM_VEH_17DOF || tc->linear ? "linear" : "degr.";
	struct wim_road_params road;
	road_of_class(cls, &road);
	double v = speed_kmh / 3.6;
	struct wim_spectral_result s, t;
	int e = wim_spectral_vehicle(p, payload, &road, v, 0, 0, &s, NULL);
	if (!e)
		e = wim_spectral_time_domain(p, payload, &road, v, duration_s, seed, &t);
	if (e == -ERANGE) {
		printf("%-14s %-6s %3c %4.0f %9.3f %9s  runaway: self-excited wheel hop\n", tc->type, damper,
		       cls, speed_kmh, s.gross_sigma_n * 1e-3, "-");
		*ret_worst = INFINITY;
		return 0;
	}
	if (e) {
		fprintf(stderr, "spectral_table: %s: %s\n", tc->type, wim_strerror(e));
		return e;
	}
	double gr = s.gross_sigma_n / t.gross_sigma_n, ww = 1;
	for (int w = 0; w < s.n_wheels; w++) {
		double q = s.wheel_sigma_n[w] / t.wheel_sigma_n[w];
		if (fabs(q - 1) > fabs(ww - 1))
			ww = q;
	}
	printf("%-14s %-6s %3c %4.0f %9.3f %9.3f %6.3f  %6.3f ", tc->type, damper, cls, speed_kmh,
	       s.gross_sigma_n * 1e-3, t.gross_sigma_n * 1e-3, gr, ww);
	double worst = fmax(fabs(gr - 1), fabs(ww - 1));
	for (int i = 0; i < s.n_axles; i++) {
		double q = s.axle_sigma_n[i] / t.axle_sigma_n[i];
		printf(" %6.3f", q);
		worst = fmax(worst, fabs(q - 1));
	}
	putchar('\n');
	fflush(stdout);
	*ret_worst = worst;
	return 0;
}

static int agreement_matrix(double duration_s, uint64_t seed)
{
	static const struct td_case cases[] = {
		{ "truck3", 1 }, { "truck3", 0 }, { "semi5", 1 }, { "semi5", 0 }, { "truck3_17dof", 1 },
	};
	printf("\n# spectral / time domain (wim_spectral_time_domain, %.0f s per case, seed %llu):\n"
	       "# ratios of the sigmas of the gross load, of the worst wheel and of each axle\n",
	       duration_s, (unsigned long long)seed);
	printf("%-14s %-6s %3s %4s %9s %9s %6s  %-6s %s\n", "vehicle", "damper", "cls", "kmh", "spec_kn",
	       "td_kn", "gross", "wheel", "axle 1, 2, ...");
	double worst_linear = 0;
	for (size_t c = 0; c < WIM_ARRAY_SIZE(cases); c++) {
		struct wim_veh_params p;
		double payload[WIM_VEH_MAX_BODIES];
		if (load_type(cases[c].type, &p, payload))
			return 1;
		bool is_linear = p.model == WIM_VEH_17DOF || cases[c].linear;
		if (cases[c].linear)
			for (int i = 0; i < p.n_axles; i++)
				p.axles[i].susp_pc_s_m = p.axles[i].susp_pr_s_m = 0;
		for (size_t cl = 0; cl < sizeof(classes); cl++)
			for (size_t k = 0; k < WIM_ARRAY_SIZE(speeds_kmh); k++) {
				double worst;
				if (agreement_row(&cases[c], &p, payload, classes[cl], speeds_kmh[k],
						  duration_s, seed, &worst))
					return 1;
				if (is_linear)
					worst_linear = fmax(worst_linear, worst);
			}
	}
	printf("# worst deviation of a linear case (gross, axle or wheel): %.1f %%\n", 100 * worst_linear);
	return 0;
}

int main(int argc, char **argv)
{
	double duration_s = 600;
	uint64_t seed = 1;
	int with_td = 1;
	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--duration") && i + 1 < argc)
			duration_s = atof(argv[++i]);
		else if (!strcmp(argv[i], "--seed") && i + 1 < argc)
			seed = strtoull(argv[++i], NULL, 10);
		else if (!strcmp(argv[i], "--no-time-domain"))
			with_td = 0;
		else {
			fprintf(stderr,
				"usage: spectral_table [--duration S] [--seed N] [--no-time-domain]\n");
			return 2;
		}
	}
	if (!(duration_s > 0)) {
		fprintf(stderr, "spectral_table: --duration needs seconds > 0\n");
		return 2;
	}
	clock_t c0 = clock();
	if (floor_table())
		return 1;
	if (with_td && agreement_matrix(duration_s, seed))
		return 1;
	fprintf(stderr, "spectral_table: %.1f s of CPU\n", (double)(clock() - c0) / CLOCKS_PER_SEC);
	return 0;
}
