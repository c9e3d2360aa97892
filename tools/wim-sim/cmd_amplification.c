/* cmd_amplification.c: wim-sim amplification: the seed 001 trend made visible. One vehicle
 * crosses the rig's joint at a series of speeds on a smooth road with noise-free sensors;
 * for every axle the peak of the lane force sum and the residual ringing after the axle has
 * left are compared with the static axle load. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "tool.h"
#include "wim/sim/rig.h"

static const char usage_amp[] =
	"usage: wim-sim amplification [--vehicle NAME|FILE] [--speeds KMH,KMH,...] [--road-class C] [--csv]\n"
	"  defaults: --vehicle truck3 --speeds 5,10,20,30,40,50,60,70,80,90,100,110,120,130, smooth road\n";

struct collect {
	double *sum;
	size_t n, cap;
	double preload;
	int have_preload;
	int64_t t0_ns;
	uint32_t rate;
	struct wim_truth_vehicle *truth;
	int n_truth, cap_truth;
};

static int on_frame(void *ctx, const struct wim_frame_header *h, const float *s)
{
	struct collect *c = ctx;
	if (c->n + h->samples_per_channel > c->cap) {
		size_t nc = 2 * (c->n + h->samples_per_channel);
		double *ns = realloc(c->sum, nc * sizeof(*ns));
		if (!ns)
			return -ENOMEM;
		c->sum = ns;
		c->cap = nc;
	}
	if (!c->n) {
		c->t0_ns = h->t0_ns;
		c->rate = h->sample_rate_hz;
	}
	int nb = h->channel_count - 1; /* the last channel is the gap */
	for (unsigned k = 0; k < h->samples_per_channel; k++) {
		double v = 0;
		for (int b = 0; b < nb; b++)
			v += s[(size_t)k * h->channel_count + b];
		if (!c->have_preload) {
			c->preload = v;
			c->have_preload = 1;
		}
		c->sum[c->n++] = v - c->preload;
	}
	return 0;
}

static int on_truth(void *ctx, const struct wim_truth_vehicle *t)
{
	struct collect *c = ctx;
	if (c->n_truth == c->cap_truth) {
		int nc = c->cap_truth ? 2 * c->cap_truth : 16;
		struct wim_truth_vehicle *nt = realloc(c->truth, sizeof(*nt) * (size_t)nc);
		if (!nt)
			return -ENOMEM;
		c->truth = nt;
		c->cap_truth = nc;
	}
	c->truth[c->n_truth++] = *t;
	return 0;
}

static long idx(const struct collect *c, int64_t t_ns)
{
	long i = (long)llround((double)(t_ns - c->t0_ns) * 1e-9 * c->rate);
	return i < 0 ? 0 : (i >= (long)c->n ? (long)c->n - 1 : i);
}

int cmd_amplification(int argc, char **argv)
{
	const char *vehicle = "truck3";
	char speeds_arg[512] = "5,10,20,30,40,50,60,70,80,90,100,110,120,130";
	char road_class = 0;
	int csv = 0;
	static const struct option opts[] = { { "vehicle", required_argument, 0, 'v' },
					      { "speeds", required_argument, 0, 's' },
					      { "road-class", required_argument, 0, 'r' },
					      { "csv", no_argument, 0, 'c' },
					      { "help", no_argument, 0, 'h' },
					      { 0, 0, 0, 0 } };
	optind = 1;
	int opt;
	while ((opt = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (opt) {
		case 'v':
			vehicle = optarg;
			break;
		case 's':
			snprintf(speeds_arg, sizeof(speeds_arg), "%s", optarg);
			break;
		case 'r':
			if (strlen(optarg) != 1 || optarg[0] < 'A' || optarg[0] > 'H')
				return usage_error(usage_amp, "--road-class needs a letter A..H");
			road_class = optarg[0];
			break;
		case 'c':
			csv = 1;
			break;
		case 'h':
			fputs(usage_amp, stdout);
			return 0;
		default:
			return usage_error(usage_amp, "bad option");
		}
	}
	if (optind != argc)
		return usage_error(usage_amp, "unexpected argument '%s'", argv[optind]);
	double speeds[64];
	int n_speeds = 0;
	for (char *save = NULL, *tok = strtok_r(speeds_arg, ",", &save); tok && n_speeds < 64;
	     tok = strtok_r(NULL, ",", &save)) {
		char *end;
		speeds[n_speeds] = strtod(tok, &end);
		if (*end || !(speeds[n_speeds] >= 1 && speeds[n_speeds] <= 200))
			return usage_error(usage_amp, "--speeds: '%s' is not a speed in 1..200 km/h", tok);
		n_speeds++;
	}

	int ret = 1;
	struct wim_diag d = { 0 };
	struct wim_scenario *s = malloc(sizeof(*s));
	struct collect col = { 0 };
	struct wim_plan plan = { 0 };
	struct wim_rig *rig = NULL;
	char buf[1024];
	if (!s)
		return 1;
	wim_scenario_defaults(s);
	s->kind = WIM_SCEN_REFERENCE;
	const char *path = resolve_vehicle(vehicle, buf, sizeof(buf));
	if (!path) {
		fprintf(stderr, "wim-sim: no vehicle '%s'\n", vehicle);
		goto out;
	}
	if (wim_veh_params_load(path, &s->types[0], &d)) {
		diag_error(&d);
		goto out;
	}
	s->n_types = 1;
	s->n_lanes = 1;
	s->lanes[0].lane = 1;
	wim_joint_params_default(&s->lanes[0].joint);
	if (road_class) {
		wim_iso8608_class_gd(road_class, &s->road.gd_n0_m3);
	} else {
		s->road.gd_n0_m3 = 0;
	}
	struct wim_sensor_params *sp = &s->sensors;
	sp->noise_kn = sp->drift_kn_sqrt_h = sp->temp_zero_kn = sp->quant_kn = 0;
	sp->gap_noise_mm = sp->gap_quant_mm = 0;
	plan.passages = calloc((size_t)n_speeds, sizeof(*plan.passages));
	if (!plan.passages)
		goto out;
	double t = s->approach_s + 0.5;
	for (int i = 0; i < n_speeds; i++) {
		struct wim_passage *ps = &plan.passages[plan.n_passages++];
		ps->id = (uint32_t)(i + 1);
		ps->type = 0;
		ps->lane = 1;
		ps->speed_mps = speeds[i] / 3.6;
		for (int b = 0; b < s->types[0].n_bodies; b++)
			ps->payload_kg[b] = s->types[0].bodies[b].payload_max_kg;
		ps->y_center_m = 0.5 * s->lanes[0].joint.geom.segment_length_m;
		ps->seed = 1000 + (uint64_t)i;
		ps->t_joint_ns = s->start_t_ns + (int64_t)llround(t * 1e9);
		t += 25.0 / ps->speed_mps + s->approach_s + 1.0;
	}
	plan.end_t_ns = s->start_t_ns + (int64_t)llround(t * 1e9);
	s->duration_s = t;
	if (wim_rig_create(s, &plan, &rig, &d)) {
		diag_error(&d);
		goto out;
	}
	struct wim_rig_sink sink = { .ctx = &col, .frame = on_frame, .truth = on_truth };
	int e = wim_rig_run(rig, 0, &sink);
	if (e) {
		fprintf(stderr, "wim-sim: %s\n", wim_strerror(e));
		goto out;
	}
	const struct wim_joint_geometry *g = &s->lanes[0].joint.geom;
	double half = 0.5 * wim_joint_total_width_m(g, g->gap_nominal_m) + 0.15;
	if (csv)
		printf("speed_kmh,axle,static_kn,mean_tyre_kn,peak_kn,peak_over_static,residual_over_"
		       "static\n");
	else
		printf("# %s on the default joint, %s road, noise-free sensors\n"
		       "# peak: maximum of the lane force sum while the axle is on the joint; residual: "
		       "largest\n"
		       "# |force| in the 50 ms after the axle has left (before the next axle arrives)\n"
		       "%9s %5s %10s %10s %10s %8s %9s\n",
		       s->types[0].name, road_class ? "rough" : "smooth", "speed_kmh", "axle", "static_kn",
		       "tyre_kn", "peak_kn", "peak/st", "resid/st");
	for (int v = 0; v < col.n_truth; v++) {
		const struct wim_truth_vehicle *tv = &col.truth[v];
		double vel = tv->speed_kmh / 3.6, sum_pk = 0, sum_res = 0;
		for (int a = 0; a < tv->n_axles; a++) {
			const struct wim_truth_axle *ax = &tv->axles[a];
			int64_t h_ns = (int64_t)(half / vel * 1e9);
			double pk = 0, res = 0;
			for (long i = idx(&col, ax->t_ns - h_ns); i <= idx(&col, ax->t_ns + h_ns); i++)
				pk = fmax(pk, col.sum[i]);
			int64_t r0 = ax->t_ns + h_ns + 2000000, r1 = ax->t_ns + h_ns + 50000000;
			if (a + 1 < tv->n_axles && tv->axles[a + 1].t_ns - h_ns < r1)
				r1 = tv->axles[a + 1].t_ns - h_ns;
			for (long i = idx(&col, r0); r1 > r0 && i <= idx(&col, r1); i++)
				res = fmax(res, fabs(col.sum[i]));
			sum_pk += pk / ax->static_kn;
			sum_res += res / ax->static_kn;
			if (csv)
				printf("%.1f,%d,%.3f,%.3f,%.3f,%.4f,%.4f\n", tv->speed_kmh, a + 1,
				       ax->static_kn, ax->mean_kn, pk, pk / ax->static_kn,
				       res / ax->static_kn);
			else
				printf("%9.1f %5d %10.2f %10.2f %10.2f %8.3f %9.3f\n", tv->speed_kmh, a + 1,
				       ax->static_kn, ax->mean_kn, pk, pk / ax->static_kn,
				       res / ax->static_kn);
		}
		if (!csv)
			printf("%9.1f %5s %10s %10s %10s %8.3f %9.3f\n", tv->speed_kmh, "mean", "", "", "",
			       sum_pk / tv->n_axles, sum_res / tv->n_axles);
	}
	ret = 0;
out:
	wim_rig_free(rig);
	free(plan.passages);
	free(col.sum);
	free(col.truth);
	free(s);
	return ret;
}
