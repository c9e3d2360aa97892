/* cmd_modes.c: wim-sim modes: natural frequencies of a vehicle model or of a joint segment,
 * each with its dominant degrees of freedom. */
#include <getopt.h>
#include <stdlib.h>
#include <string.h>

#include "tool.h"
#include "wim/sim/joint.h"
#include "wim/sim/vehicle.h"

static const char usage_modes[] =
	"usage: wim-sim modes --vehicle NAME|FILE [--payload KG[,KG...]]\n"
	"       wim-sim modes --joint [FILE] [--rate HZ]\n"
	"  NAME   a shipped vehicle type (car, truck3, semi5, truck3_17dof, ...) or a YAML file\n"
	"  FILE   joint parameters (YAML; default: the rig's default joint)\n";

static void print_modes(const struct wim_mode *m, int n, int damped)
{
	printf("%4s %10s %s  %-24s %6s  %-24s %6s\n", "mode", "f_hz", damped ? "  zeta" : "", "dominant",
	       "share", "second", "share");
	for (int i = 0; i < n; i++) {
		if (damped)
			printf("%4d %10.3f %6.3f  %-24s %6.2f  %-24s %6.2f\n", i + 1, m[i].f_hz, m[i].zeta,
			       m[i].dominant, m[i].share, m[i].second, m[i].second_share);
		else
			printf("%4d %10.3f  %-24s %6.2f  %-24s %6.2f\n", i + 1, m[i].f_hz, m[i].dominant,
			       m[i].share, m[i].second, m[i].second_share);
	}
}

static int vehicle_modes(const char *arg, const char *payload_arg)
{
	struct wim_veh_params p;
	struct wim_diag d = { 0 };
	double payload[WIM_VEH_MAX_BODIES];
	if (load_vehicle(arg, payload_arg, 0, &p, payload))
		return 1;
	struct wim_veh *v;
	if (wim_veh_create(&p, payload, &v, &d))
		return diag_error(&d);
	struct wim_mode modes[WIM_VEH_MAX_DOF];
	int n = 0;
	int e = wim_veh_modes(v, modes, WIM_VEH_MAX_DOF, &n);
	if (e) {
		fprintf(stderr, "wim-sim: modal analysis failed: %s\n", wim_strerror(e));
		wim_veh_free(v);
		return 1;
	}
	double sl[WIM_VEH_MAX_AXLES], sr[WIM_VEH_MAX_AXLES], total = 0;
	wim_veh_static_wheel_loads(v, sl, sr);
	printf("# vehicle %s (%s), %d axles, static axle loads kN:", p.name, p.description, p.n_axles);
	for (int i = 0; i < p.n_axles; i++) {
		printf(" %.1f", (sl[i] + sr[i]) * 1e-3);
		total += sl[i] + sr[i];
	}
	printf(" (gross %.1f kN)\n", total * 1e-3);
	print_modes(modes, n, 0);
	wim_veh_free(v);
	return 0;
}

static int joint_modes(const char *file, double rate)
{
	struct wim_joint_params p;
	if (load_joint_params(file, &p))
		return 1;
	struct wim_diag d = { 0 };
	struct wim_joint *j;
	if (wim_joint_create(&p, rate, &j, &d))
		return diag_error(&d);
	struct wim_mode modes[WIM_JOINT_MAX_DOF];
	int n = 0;
	int e = wim_joint_modes(j, modes, WIM_JOINT_MAX_DOF, &n);
	if (!e) {
		printf("# joint lane segment: %d DOF (%d lamellae x %d nodes + %d bars x 2)\n",
		       wim_joint_n_dof(j), p.geom.n_lamellae, WIM_JOINT_NODES, p.geom.n_bars);
		print_modes(modes, n, 1);
	} else {
		fprintf(stderr, "wim-sim: modal analysis failed: %s\n", wim_strerror(e));
	}
	wim_joint_free(j);
	return e ? 1 : 0;
}

int cmd_modes(int argc, char **argv)
{
	const char *vehicle = NULL, *payload = NULL;
	int joint = 0;
	double rate = 5000;
	static const struct option opts[] = {
		{ "vehicle", required_argument, 0, 'v' }, { "payload", required_argument, 0, 'p' },
		{ "joint", no_argument, 0, 'j' },	  { "rate", required_argument, 0, 'r' },
		{ "help", no_argument, 0, 'h' },	  { 0, 0, 0, 0 }
	};
	optind = 1;
	int c;
	char *end;
	while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (c) {
		case 'v':
			vehicle = optarg;
			break;
		case 'p':
			payload = optarg;
			break;
		case 'j':
			joint = 1;
			break;
		case 'r':
			rate = strtod(optarg, &end);
			if (*end || rate < 500 || rate > 100000)
				return usage_error(usage_modes, "--rate needs 500..100000 Hz");
			break;
		case 'h':
			fputs(usage_modes, stdout);
			return 0;
		default:
			return usage_error(usage_modes, "bad option");
		}
	}
	if (!!vehicle == !!joint)
		return usage_error(usage_modes, "give either --vehicle or --joint");
	if (vehicle) {
		if (optind != argc)
			return usage_error(usage_modes, "unexpected argument '%s'", argv[optind]);
		return vehicle_modes(vehicle, payload);
	}
	if (argc - optind > 1)
		return usage_error(usage_modes, "one joint file at most");
	return joint_modes(optind < argc ? argv[optind] : NULL, rate);
}
