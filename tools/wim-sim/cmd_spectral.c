/* cmd_spectral.c: wim-sim spectral: the spectral method of seed 000 for a vehicle on an
 * ISO 8608 road: standard deviation of every wheel and axle force, relative to the static
 * load. This is the dynamic-load floor that no weighing at a single location can beat: by
 * default of the load averaged over each axle's time on the joint, as a perfect joint (the
 * rig's truth) sees it; --instantaneous for the σ of the instantaneous load.
 * --time-domain adds the reference of the real (nonlinear) model stepped over a road. The last
 * columns, joint/st and joint_kn, are the deterministic part at the joint: the mean dynamic load
 * while the axle is on the joint that the joint's own height profile causes (wim_spectral_joint),
 * over the static load and in kN. --payload-points gives the same table at several points of each
 * body's payload range (the rig draws every passage's payload uniformly in it), one table per
 * point with a last column `payload` (the fraction), so that the floor can follow each passage's
 * own static load. */
#include <getopt.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "tool.h"
#include "wim/sim/joint.h"
#include "wim/sim/spectral.h"

static const char usage_spec[] =
	"usage: wim-sim spectral --vehicle NAME|FILE [--road-class C] [--speeds KMH,...] [--payload KG,...]\n"
	"                        [--input-mode each|left|right] [--correlation R] [--psd FILE.csv]\n"
	"                        [--time-domain SECONDS [--seed N]] [--joint FILE]\n"
	"                        [--payload-points F,...] [--instantaneous]\n"
	"  prints per axle the standard deviation of the dynamic load and its ratio to the static load:\n"
	"  of the load averaged over the axle's time on the joint (weighted by the tyres' load share on\n"
	"  the lamellae, as the rig's truth), the gross weight as the sum of these axle means;\n"
	"  --instantaneous: of the instantaneous load (the gross: all wheels at one instant), as before;\n"
	"  --time-domain also runs the real vehicle model over SECONDS of a synthesised road (after\n"
	"  settling) and prints its sigma (instantaneous) and the ratio spectral / time domain (compare\n"
	"  with --instantaneous); the last column,\n"
	"  joint/st, is the signed mean dynamic load on the joint caused by the joint's own height\n"
	"  profile, over the static load, joint_kn the same in kN (FILE: joint parameters, default\n"
	"  joints/default.yaml); --payload-points: one table per fraction F of every body's payload\n"
	"  range (0 empty, 1 the maximum; instead of --payload, not with --psd), each after a line\n"
	"  '# payload F: KG kg, ...' and with a last column payload = F\n";

/* The joint's geometry from a joint parameter file (the keys of config/joints/default.yaml). */
static int load_joint(const char *file, struct wim_joint_geometry *ret)
{
	char buf[1024];
	struct wim_joint_params p;
	if (!file && !(file = find_data_file("joints/default.yaml", buf, sizeof(buf)))) {
		wim_joint_params_default(&p);
		*ret = p.geom; /* the same values, compiled in */
		return 0;
	}
	if (load_joint_params(file, &p))
		return 1;
	*ret = p.geom;
	return 0;
}

/* One table: every speed at one payload; frac is its fraction of the payload range (NAN: a
 * payload given as such, no payload column). */
struct spectral_args {
	const struct wim_road_params *road;
	const struct wim_joint_geometry *joint;
	const double *speeds;
	int n_speeds;
	double td_s;
	unsigned long long seed;
	bool instantaneous; /* σ of the instantaneous force instead of its mean on the joint */
	FILE *psd_out;
};

static int spectral_table(const struct wim_veh_params *pp, const double *payload, double frac,
			  const struct spectral_args *args)
{
	struct wim_veh_params p = *pp;
	const struct wim_road_params road = *args->road;
	const double *speeds = args->speeds, td_s = args->td_s;
	int n_speeds = args->n_speeds;
	unsigned long long seed = args->seed;
	FILE *psd_out = args->psd_out;
	struct wim_diag d = { 0 };
	struct wim_veh *v;
	if (wim_veh_create(&p, payload, &v, &d))
		return diag_error(&d);
	int na = wim_veh_n_axles(v);
	double sl[WIM_VEH_MAX_AXLES], sr[WIM_VEH_MAX_AXLES], gross = 0;
	wim_veh_static_wheel_loads(v, sl, sr);
	wim_veh_free(v);
	for (int i = 0; i < na; i++)
		gross += sl[i] + sr[i];
	if (isfinite(frac)) {
		printf("# payload %g:", frac);
		for (int b = 0; b < p.n_bodies; b++)
			printf("%s %s %.6g kg", b ? "," : "", p.bodies[b].name, payload[b]);
		printf("\n");
	}
	printf("%9s %5s %10s %10s %9s", "speed_kmh", "axle", "static_kn", "sigma_kn", "sigma/st");
	if (td_s > 0)
		printf(" %10s %9s", "td_sig_kn", "spec/td");
	printf(" %9s %9s%s\n", "joint/st", "joint_kn", isfinite(frac) ? "   payload" : "");
	int ret = 0, nf = WIM_SPECTRAL_DEFAULT_NFREQ;
	double *fbuf = NULL, *abuf = NULL;
	struct wim_spectral_psd psd = { 0 };
	if (psd_out) {
		fbuf = calloc((size_t)nf, sizeof(double));
		abuf = calloc((size_t)nf * na, sizeof(double));
		if (!fbuf || !abuf) {
			fprintf(stderr, "wim-sim: out of memory\n");
			ret = 1;
			n_speeds = 0;
		}
		psd.f_hz = fbuf;
		psd.axle_n2_hz = abuf;
	}
	for (int k = 0; k < n_speeds; k++) {
		struct wim_spectral_result res, td;
		double v_m_s = speeds[k] / 3.6;
		int e = wim_spectral_vehicle_on_joint(&p, payload, &road,
						      args->instantaneous ? NULL : args->joint, v_m_s, 0, nf,
						      &res, psd_out ? &psd : NULL);
		if (e) {
			fprintf(stderr, "wim-sim: spectral method failed: %s\n", wim_strerror(e));
			ret = 1;
			break;
		}
		int td_e =
			td_s > 0 ? wim_spectral_time_domain(&p, payload, &road, v_m_s, td_s, seed, &td) : 0;
		if (td_e && td_e != -ERANGE) {
			fprintf(stderr, "wim-sim: time domain failed: %s\n", wim_strerror(td_e));
			ret = 1;
			break;
		}
		struct wim_spectral_joint_result jr;
		if ((e = wim_spectral_joint(&p, payload, args->joint, v_m_s, &jr))) {
			fprintf(stderr, "wim-sim: joint profile term failed: %s\n", wim_strerror(e));
			ret = 1;
			break;
		}
		for (int i = 0; i <= na; i++) {
			bool g = i == na;
			double st = (g ? gross : sl[i] + sr[i]) * 1e-3,
			       sig = (g ? res.gross_sigma_n : res.axle_sigma_n[i]) * 1e-3;
			char label[16];
			snprintf(label, sizeof(label), g ? "gross" : "%d", i + 1);
			printf("%9.1f %5s %10.2f %10.3f %9.4f", speeds[k], label, st, sig, sig / st);
			if (td_s > 0 && td_e)
				printf(" %10s %9s", "runaway", "-"); /* a self-excited hop, see spectral.h */
			else if (td_s > 0) {
				double t = (g ? td.gross_sigma_n : td.axle_sigma_n[i]) * 1e-3;
				printf(" %10.3f %9.3f", t, sig / t);
			}
			double jkn = 0;
			for (int a = 0; a < na; a++)
				jkn += g || a == i ? jr.axle_mean_n[a] * 1e-3 : 0;
			printf(" %+9.4f %+9.3f", g ? jr.gross_rel : jr.axle_rel[i], jkn);
			if (isfinite(frac))
				printf(" %9.3f", frac);
			printf("\n");
		}
		if (psd_out) {
			if (k == 0) {
				fprintf(psd_out, "speed_kmh,f_hz");
				for (int i = 0; i < na; i++)
					fprintf(psd_out, ",axle%d_n2_hz", i + 1);
				fputc('\n', psd_out);
			}
			for (int f = 0; f < nf; f++) {
				fprintf(psd_out, "%.1f,%.6g", speeds[k], fbuf[f]);
				for (int i = 0; i < na; i++)
					fprintf(psd_out, ",%.6g", abuf[(size_t)f * na + i]);
				fputc('\n', psd_out);
			}
		}
	}
	free(fbuf);
	free(abuf);
	return ret;
}

int cmd_spectral(int argc, char **argv)
{
	const char *vehicle = NULL, *payload_arg = NULL, *psd_path = NULL, *joint_path = NULL;
	double td_s = 0;
	unsigned long long seed = 1;
	bool instantaneous = false;
	char speeds_arg[256] = "30,60,90,120", fracs_arg[256] = "";
	struct wim_road_params road;
	wim_road_params_default(&road);
	static const struct option opts[] = { { "vehicle", required_argument, 0, 'v' },
					      { "road-class", required_argument, 0, 'r' },
					      { "speeds", required_argument, 0, 's' },
					      { "speed", required_argument, 0, 's' },
					      { "payload", required_argument, 0, 'p' },
					      { "input-mode", required_argument, 0, 'i' },
					      { "correlation", required_argument, 0, 'c' },
					      { "psd", required_argument, 0, 'P' },
					      { "time-domain", required_argument, 0, 't' },
					      { "seed", required_argument, 0, 'S' },
					      { "joint", required_argument, 0, 'j' },
					      { "payload-points", required_argument, 0, 'F' },
					      { "instantaneous", no_argument, 0, 'I' },
					      { "help", no_argument, 0, 'h' },
					      { 0, 0, 0, 0 } };
	optind = 1;
	int opt;
	char *end;
	while ((opt = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (opt) {
		case 'v':
			vehicle = optarg;
			break;
		case 'r':
			if (strlen(optarg) != 1 || wim_iso8608_class_gd(optarg[0], &road.gd_n0_m3))
				return usage_error(usage_spec, "--road-class needs a letter A..H");
			break;
		case 's':
			snprintf(speeds_arg, sizeof(speeds_arg), "%s", optarg);
			break;
		case 'p':
			payload_arg = optarg;
			break;
		case 'i':
			if (!strcmp(optarg, "each"))
				road.input_mode = WIM_ROAD_EACH_OWN;
			else if (!strcmp(optarg, "left"))
				road.input_mode = WIM_ROAD_LEFT_BOTH;
			else if (!strcmp(optarg, "right"))
				road.input_mode = WIM_ROAD_RIGHT_BOTH;
			else
				return usage_error(usage_spec, "--input-mode is each, left or right");
			break;
		case 'c':
			road.correlation = strtod(optarg, &end);
			if (*end || road.correlation < 0 || road.correlation > 1)
				return usage_error(usage_spec, "--correlation needs 0..1");
			road.coherence = WIM_COHERENCE_CONSTANT;
			break;
		case 'P':
			psd_path = optarg;
			break;
		case 't':
			td_s = strtod(optarg, &end);
			if (*end || !(td_s >= 1 && td_s <= 100000))
				return usage_error(usage_spec, "--time-domain needs seconds in 1..100000");
			break;
		case 'S':
			seed = strtoull(optarg, &end, 0);
			if (*end || !*optarg)
				return usage_error(usage_spec, "--seed needs an integer");
			break;
		case 'j':
			joint_path = optarg;
			break;
		case 'F':
			snprintf(fracs_arg, sizeof(fracs_arg), "%s", optarg);
			break;
		case 'I':
			instantaneous = true;
			break;
		case 'h':
			fputs(usage_spec, stdout);
			return 0;
		default:
			return usage_error(usage_spec, "bad option");
		}
	}
	if (!vehicle)
		return usage_error(usage_spec, "spectral needs --vehicle");
	if (optind != argc)
		return usage_error(usage_spec, "unexpected argument '%s'", argv[optind]);
	double speeds[32];
	int n_speeds = 0;
	for (char *save = NULL, *tok = strtok_r(speeds_arg, ",", &save); tok && n_speeds < 32;
	     tok = strtok_r(NULL, ",", &save)) {
		speeds[n_speeds] = strtod(tok, &end);
		if (*end || !(speeds[n_speeds] >= 1 && speeds[n_speeds] <= 200))
			return usage_error(usage_spec, "--speeds: '%s' is not a speed in 1..200 km/h", tok);
		n_speeds++;
	}
	double fracs[16];
	int n_fracs = 0;
	for (char *save = NULL, *tok = strtok_r(fracs_arg, ",", &save); tok && n_fracs < 16;
	     tok = strtok_r(NULL, ",", &save)) {
		fracs[n_fracs] = strtod(tok, &end);
		if (*end || !(fracs[n_fracs] >= 0 && fracs[n_fracs] <= 1))
			return usage_error(usage_spec, "--payload-points: '%s' is not a fraction in 0..1",
					   tok);
		n_fracs++;
	}
	if (n_fracs && (payload_arg || psd_path))
		return usage_error(usage_spec, "--payload-points goes with neither --payload nor --psd");
	struct wim_joint_geometry joint;
	if (load_joint(joint_path, &joint))
		return 1;
	struct wim_veh_params p;
	double payload[WIM_VEH_MAX_BODIES];
	if (load_vehicle(vehicle, payload_arg, 1, &p, payload))
		return 1;
	FILE *psd_out = NULL;
	if (psd_path && !(psd_out = fopen(psd_path, "w"))) {
		perror(psd_path);
		return 1;
	}
	printf("# %s, joint: %d lamellae %.0f mm below the pavement, gaps %.0f mm; road Gd(n0) = %.3g m^3 "
	       "(waviness %.1f), %s tracks; sigma of the dynamic load%s\n",
	       p.name, joint.n_lamellae, joint.lamella_drop_mm, joint.gap_nominal_m * 1e3, road.gd_n0_m3,
	       road.waviness,
	       road.input_mode == WIM_ROAD_EACH_OWN
		       ? "own"
		       : (road.input_mode == WIM_ROAD_LEFT_BOTH ? "left" : "right"),
	       instantaneous
		       ? " (instantaneous)"
		       : " averaged over each axle's time on the joint (gross: the sum of the axle means)");
	if (td_s > 0)
		printf("# time domain: the %s model as in the file, %.0f s after settling, seed %llu\n",
		       p.model == WIM_VEH_17DOF ? "17-DOF" : "planar (degressive dampers)", td_s, seed);
	struct spectral_args a = { &road, &joint, speeds, n_speeds, td_s, seed, instantaneous, psd_out };
	int ret = 0;
	if (!n_fracs)
		ret = spectral_table(&p, payload, NAN, &a);
	for (int k = 0; k < n_fracs && !ret; k++) {
		/* the same point of every body's range, as the rig's uniform draw spans it */
		for (int b = 0; b < p.n_bodies; b++)
			payload[b] = p.bodies[b].payload_min_kg +
				     fracs[k] * (p.bodies[b].payload_max_kg - p.bodies[b].payload_min_kg);
		ret = spectral_table(&p, payload, fracs[k], &a);
	}
	if (psd_out)
		fclose(psd_out);
	return ret;
}
