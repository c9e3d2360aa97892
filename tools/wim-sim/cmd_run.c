/* cmd_run.c: wim-sim traffic|reference|hits|stream: run a scenario through the rig and write
 * the capture and the ground truth, or send the frames live over UDP as a DAQ would. */
#include <arpa/inet.h>
#include <errno.h>
#include <getopt.h>
#include <netinet/in.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "tool.h"
#include "wim/calibrate.h"
#include "wim/capture.h"
#include "wim/sim/rig.h"

static const char usage_run[] =
	"usage: wim-sim traffic|reference|hits [SCENARIO] -o CAPTURE [-t TRUTH] [--seed N] [--duration S] "
	"[--stats]\n"
	"       wim-sim hits [SCENARIO] -o CAPTURE [-t TRUTH] [--hammer LOG]\n"
	"       wim-sim reference [SCENARIO] -o CAPTURE [-t TRUTH] --loads LOADS.yaml\n"
	"       wim-sim stream [SCENARIO] --to ADDR:PORT [--rate X] [-t TRUTH] [--seed N] [--duration S]\n"
	"  SCENARIO  scenario file (default: the shipped scenarios/<command>.yaml; stream: traffic)\n"
	"  -o FILE   capture to write ('-' for standard output)\n"
	"  -t FILE   ground truth, JSON lines (default: CAPTURE with .truth.jsonl)\n"
	"  --hammer FILE  hits: the hammer's log of its hits, JSON lines (default: CAPTURE with\n"
	"            .hammer.jsonl), what wim-calibrate response identifies the joint from\n"
	"  --loads F reference: the static axle loads of the reference trucks (YAML), as a static\n"
	"            scale would weigh them\n"
	"  --to      numeric IPv4/IPv6 address and port to send frames to (one frame per datagram)\n"
	"  --rate X  stream pacing: 1 = real time (default), 10 = ten times faster, 0 = as fast as "
	"possible\n";

struct out {
	struct wim_capture_writer w;
	FILE *truth;
	int sock;
	struct sockaddr_storage to;
	socklen_t to_len;
	double rate;
	struct timespec wall0;
	int64_t sim0_ns;
	double scale[WIM_MAX_STREAMS][WIM_MAX_STREAM_CHANNELS];
	const struct wim_capture_meta *meta;
	uint32_t seq[WIM_MAX_STREAMS];
	uint8_t *buf;
	size_t cap;
	uint64_t frames, vehicles, send_errors;
};

static int stream_index(const struct wim_capture_meta *m, uint32_t id)
{
	for (int i = 0; i < m->n_streams; i++)
		if (m->streams[i].stream_id == id)
			return i;
	return 0;
}

static int on_frame_file(void *ctx, const struct wim_frame_header *h, const float *samples)
{
	struct out *o = ctx;
	o->frames++;
	return wim_capture_write_values(&o->w, h, samples, o->scale[stream_index(o->meta, h->stream_id)]);
}

static void pace(struct out *o, int64_t t_ns)
{
	if (o->rate <= 0)
		return;
	double dt = (double)(t_ns - o->sim0_ns) * 1e-9 / o->rate;
	struct timespec due = o->wall0;
	due.tv_sec += (time_t)dt;
	due.tv_nsec += (long)((dt - (double)(time_t)dt) * 1e9);
	if (due.tv_nsec >= 1000000000L) {
		due.tv_sec++;
		due.tv_nsec -= 1000000000L;
	}
	while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &due, NULL) == EINTR)
		;
}

static int on_frame_udp(void *ctx, const struct wim_frame_header *h, const float *samples)
{
	struct out *o = ctx;
	int si = stream_index(o->meta, h->stream_id);
	struct wim_frame_header hh = *h;
	hh.seq = o->seq[si]++;
	size_t n;
	int e = wim_frame_encode_values(&hh, samples, o->scale[si], o->buf, o->cap, &n);
	if (e)
		return e;
	/* a frame is sent when its last sample has been taken */
	pace(o, h->t0_ns + (int64_t)h->samples_per_channel * 1000000000LL / h->sample_rate_hz);
	if (sendto(o->sock, o->buf, n, 0, (struct sockaddr *)&o->to, o->to_len) != (ssize_t)n)
		o->send_errors++;
	o->frames++;
	return 0;
}

static int on_truth(void *ctx, const struct wim_truth_vehicle *t)
{
	struct out *o = ctx;
	o->vehicles++;
	if (!o->truth)
		return 0;
	char *j = wim_truth_to_json(t);
	if (!j)
		return -ENOMEM;
	int r = fprintf(o->truth, "%s\n", j) < 0 ? -EIO : 0;
	free(j);
	return r;
}

static int parse_addr(const char *s, struct sockaddr_storage *ss, socklen_t *len)
{
	char host[128];
	const char *colon = strrchr(s, ':');
	if (!colon || colon == s || (size_t)(colon - s) >= sizeof(host))
		return -EINVAL;
	memcpy(host, s, (size_t)(colon - s));
	host[colon - s] = 0;
	char *end;
	long port = strtol(colon + 1, &end, 10);
	if (*end || port < 1 || port > 65535)
		return -EINVAL;
	char *h = host;
	if (h[0] == '[' && h[strlen(h) - 1] == ']') {
		h[strlen(h) - 1] = 0;
		h++;
	}
	memset(ss, 0, sizeof(*ss));
	struct sockaddr_in *a4 = (struct sockaddr_in *)ss;
	struct sockaddr_in6 *a6 = (struct sockaddr_in6 *)ss;
	if (inet_pton(AF_INET, h, &a4->sin_addr) == 1) {
		a4->sin_family = AF_INET;
		a4->sin_port = htons((uint16_t)port);
		*len = sizeof(*a4);
		return 0;
	}
	if (inet_pton(AF_INET6, h, &a6->sin6_addr) == 1) {
		a6->sin6_family = AF_INET6;
		a6->sin6_port = htons((uint16_t)port);
		*len = sizeof(*a6);
		return 0;
	}
	return -EINVAL;
}

/* The reference trucks' static axle loads, as a site engineer gets them from a static scale:
 * each type the runs use, at its fixed payload, in static equilibrium on a flat road. */
static int write_loads(const struct wim_scenario *s, const char *path)
{
	bool used[WIM_SCEN_MAX_TYPES] = { false };
	for (int i = 0; i < s->n_runs; i++)
		used[s->runs[i].type] = true;
	FILE *f = fopen(path, "w");
	if (!f) {
		fprintf(stderr, "wim-sim: %s: %s\n", path, strerror(errno));
		return 1;
	}
	fprintf(f,
		"# static axle loads of the reference trucks of %s (wim-sim reference --loads)\n"
		"trucks:\n",
		s->path);
	int ret = 0;
	for (int t = 0; t < s->n_types && !ret; t++) {
		if (!used[t])
			continue;
		const struct wim_veh_params *vp = &s->types[t];
		double payload[WIM_VEH_MAX_BODIES] = { 0 };
		for (int b = 0; b < vp->n_bodies; b++) {
			if (vp->bodies[b].payload_min_kg != vp->bodies[b].payload_max_kg) {
				fprintf(stderr,
					"wim-sim: %s: type '%s' has no fixed payload (body '%s': %g..%g kg), "
					"so "
					"its static loads are not known\n",
					s->path, vp->name, vp->bodies[b].name, vp->bodies[b].payload_min_kg,
					vp->bodies[b].payload_max_kg);
				ret = 1;
				break;
			}
			payload[b] = vp->bodies[b].payload_min_kg;
		}
		if (ret)
			break;
		struct wim_veh *v = NULL;
		struct wim_diag d = { 0 };
		if (wim_veh_create(vp, payload, &v, &d)) {
			ret = diag_error(&d);
			break;
		}
		int n = wim_veh_n_axles(v);
		double left[WIM_VEH_MAX_AXLES], right[WIM_VEH_MAX_AXLES], gross = 0;
		wim_veh_static_wheel_loads(v, left, right);
		fprintf(f, "  - name: %s\n    axles: %d\n    spacings_m: [", vp->name, n);
		for (int i = 1; i < n; i++)
			fprintf(f, "%s%.4f", i > 1 ? ", " : "",
				wim_veh_axle_pos_m(v, i) - wim_veh_axle_pos_m(v, i - 1));
		fprintf(f, "]\n    axle_loads_kn: [");
		for (int i = 0; i < n; i++) {
			double kn = 1e-3 * (left[i] + right[i]);
			gross += kn;
			fprintf(f, "%s%.4f", i ? ", " : "", kn);
		}
		fprintf(f, "]\n    gross_kn: %.4f\n", gross);
		wim_veh_free(v);
	}
	if (fclose(f) != 0 && !ret) {
		fprintf(stderr, "wim-sim: %s: %s\n", path, strerror(errno));
		ret = 1;
	}
	return ret;
}

/* The hammer's log of a hits scenario's impulses (what an instrumented hammer records). */
static int write_hammer_log(const struct wim_plan *plan, const char *path)
{
	FILE *f = fopen(path, "w");
	if (!f) {
		fprintf(stderr, "wim-sim: %s: %s\n", path, strerror(errno));
		return 1;
	}
	int ret = 0;
	for (int i = 0; i < plan->n_impulses && !ret; i++) {
		const struct wim_impulse *im = &plan->impulses[i];
		struct wim_hammer_hit h = { .t_ns = im->t_ns,
					    .lane = im->lane,
					    .lamella = im->lamella + 1,
					    .y_m = im->y_m,
					    .force_kn = im->force_n * 1e-3,
					    .duration_ms = im->duration_s * 1e3 };
		char *j = wim_hammer_to_json(&h);
		if (!j || fprintf(f, "%s\n", j) < 0)
			ret = 1;
		free(j);
	}
	if (fclose(f) != 0)
		ret = 1;
	if (ret)
		fprintf(stderr, "wim-sim: %s: %s\n", path, strerror(errno));
	return ret;
}

int cmd_run(int argc, char **argv)
{
	const char *cmd = argv[0];
	bool streaming = !strcmp(cmd, "stream");
	enum wim_scenario_kind want = !strcmp(cmd, "reference") ? WIM_SCEN_REFERENCE
				      : !strcmp(cmd, "hits")	? WIM_SCEN_HITS
								: WIM_SCEN_TRAFFIC;
	const char *output = NULL, *truth_path = NULL, *to = NULL, *loads = NULL, *hammer_path = NULL;
	long seed = -1;
	double duration = -1, rate = 1.0;
	int stats = 0;
	static const struct option opts[] = {
		{ "output", required_argument, 0, 'o' },
		{ "truth", required_argument, 0, 't' },
		{ "seed", required_argument, 0, 's' },
		{ "duration", required_argument, 0, 'd' },
		{ "to", required_argument, 0, 'T' },
		{ "rate", required_argument, 0, 'r' },
		{ "stats", no_argument, 0, 'S' },
		{ "loads", required_argument, 0, 'L' },
		{ "hammer", required_argument, 0, 'H' },
		{ "help", no_argument, 0, 'h' },
		{ 0, 0, 0, 0 },
	};
	optind = 1;
	int c;
	char *end;
	while ((c = getopt_long(argc, argv, "o:t:h", opts, NULL)) != -1) {
		switch (c) {
		case 'o':
			output = optarg;
			break;
		case 't':
			truth_path = optarg;
			break;
		case 's':
			seed = strtol(optarg, &end, 10);
			if (*end || seed < 0)
				return usage_error(usage_run, "--seed needs a non-negative integer");
			break;
		case 'd':
			duration = strtod(optarg, &end);
			if (*end || !(duration > 0))
				return usage_error(usage_run,
						   "--duration needs a positive number of seconds");
			break;
		case 'T':
			to = optarg;
			break;
		case 'r':
			rate = strtod(optarg, &end);
			if (*end || rate < 0)
				return usage_error(usage_run, "--rate needs a number >= 0");
			break;
		case 'S':
			stats = 1;
			break;
		case 'L':
			loads = optarg;
			break;
		case 'H':
			hammer_path = optarg;
			break;
		case 'h':
			fputs(usage_run, stdout);
			return 0;
		default:
			return usage_error(usage_run, "bad option");
		}
	}
	if (argc - optind > 1)
		return usage_error(usage_run, "one scenario file at most");
	if (!streaming && !output)
		return usage_error(usage_run, "%s needs -o CAPTURE", cmd);
	if (streaming && !to)
		return usage_error(usage_run, "stream needs --to ADDR:PORT");
	if (loads && want != WIM_SCEN_REFERENCE)
		return usage_error(usage_run, "--loads is for reference scenarios only");
	if (hammer_path && want != WIM_SCEN_HITS)
		return usage_error(usage_run, "--hammer is for hits scenarios only");
	char pathbuf[1024];
	const char *path = argc > optind ? argv[optind] : NULL;
	if (!path) {
		char rel[64];
		snprintf(rel, sizeof(rel), "scenarios/%s.yaml", wim_scenario_kind_str(want));
		path = find_data_file(rel, pathbuf, sizeof(pathbuf));
		if (!path) {
			fprintf(stderr, "wim-sim: no default scenario %s found\n", rel);
			return 1;
		}
	}

	int ret = 1;
	struct wim_diag d = { 0 };
	struct wim_scenario *s = malloc(sizeof(*s));
	struct out *o = calloc(1, sizeof(*o));
	struct wim_plan plan = { 0 };
	struct wim_rig *rig = NULL;
	struct wim_capture_meta *meta = malloc(sizeof(*meta));
	FILE *cap = NULL;
	if (!s || !o || !meta)
		goto out;
	if (wim_scenario_load(path, s, &d)) {
		diag_error(&d);
		goto out;
	}
	if (!streaming && s->kind != want) {
		fprintf(stderr, "wim-sim: %s is a '%s' scenario; run it with 'wim-sim %s'\n", path,
			wim_scenario_kind_str(s->kind), wim_scenario_kind_str(s->kind));
		ret = EXIT_USAGE;
		goto out;
	}
	if (loads && write_loads(s, loads))
		goto out;
	if (seed >= 0)
		s->seed = (uint64_t)seed;
	if (duration > 0)
		s->duration_s = duration;
	int e = wim_scenario_plan(s, &plan);
	if (!e)
		e = wim_rig_create(s, &plan, &rig, &d);
	if (e) {
		if (d.msg[0])
			diag_error(&d);
		else
			fprintf(stderr, "wim-sim: %s\n", wim_strerror(e));
		goto out;
	}
	wim_rig_meta(rig, meta);
	o->meta = meta;
	for (int i = 0; i < meta->n_streams; i++)
		for (int k = 0; k < meta->streams[i].n_channels; k++)
			o->scale[i][k] = meta->streams[i].ch[k].scale;
	char truth_buf[1100];
	if (!truth_path && output && strcmp(output, "-")) {
		snprintf(truth_buf, sizeof(truth_buf), "%s", output);
		char *dot = strrchr(truth_buf, '.');
		if (dot && !strchr(dot, '/'))
			*dot = 0;
		strncat(truth_buf, ".truth.jsonl", sizeof(truth_buf) - strlen(truth_buf) - 1);
		truth_path = truth_buf;
	}
	if (truth_path && !(o->truth = fopen(truth_path, "w"))) {
		fprintf(stderr, "wim-sim: %s: %s\n", truth_path, strerror(errno));
		goto out;
	}
	char hammer_buf[1100];
	if (s->kind == WIM_SCEN_HITS && !hammer_path && output && strcmp(output, "-")) {
		snprintf(hammer_buf, sizeof(hammer_buf), "%s", output);
		char *dot = strrchr(hammer_buf, '.');
		if (dot && !strchr(dot, '/'))
			*dot = 0;
		strncat(hammer_buf, ".hammer.jsonl", sizeof(hammer_buf) - strlen(hammer_buf) - 1);
		hammer_path = hammer_buf;
	}
	if (s->kind == WIM_SCEN_HITS && hammer_path && write_hammer_log(&plan, hammer_path))
		goto out;
	struct wim_rig_sink sink = { .ctx = o, .truth = on_truth };
	if (streaming) {
		if (parse_addr(to, &o->to, &o->to_len)) {
			ret = usage_error(usage_run, "--to: '%s' is not a numeric ADDR:PORT", to);
			goto out;
		}
		o->sock = socket(o->to.ss_family, SOCK_DGRAM | SOCK_CLOEXEC, 0);
		if (o->sock < 0) {
			perror("wim-sim: socket");
			goto out;
		}
		o->cap = WIM_FRAME_MAX_LEN;
		o->buf = malloc(o->cap);
		o->rate = rate;
		clock_gettime(CLOCK_MONOTONIC, &o->wall0);
		o->sim0_ns = s->start_t_ns;
		sink.frame = on_frame_udp;
		/* the DAQ announces its channels once: the metadata frame, as in a capture */
		uint8_t *mf;
		size_t ml;
		if (!wim_meta_frame_encode(meta, &mf, &ml)) {
			if (sendto(o->sock, mf, ml, 0, (struct sockaddr *)&o->to, o->to_len) != (ssize_t)ml)
				o->send_errors++;
			free(mf);
		}
	} else {
		cap = strcmp(output, "-") ? fopen(output, "wb") : stdout;
		if (!cap) {
			fprintf(stderr, "wim-sim: %s: %s\n", output, strerror(errno));
			goto out;
		}
		if ((e = wim_capture_writer_open(&o->w, cap, meta))) {
			fprintf(stderr, "wim-sim: %s: %s\n", output, wim_strerror(e));
			goto out;
		}
		sink.frame = on_frame_file;
	}
	struct timespec t0, t1;
	clock_gettime(CLOCK_MONOTONIC, &t0);
	e = wim_rig_run(rig, 0, &sink);
	clock_gettime(CLOCK_MONOTONIC, &t1);
	if (!streaming) {
		int e2 = wim_capture_writer_close(&o->w);
		if (!e)
			e = e2;
	}
	if (o->truth && fflush(o->truth) != 0 && !e)
		e = -EIO;
	if (e) {
		fprintf(stderr, "wim-sim: %s\n", wim_strerror(e));
		goto out;
	}
	double wall = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
	double sim = (double)(plan.end_t_ns - s->start_t_ns) * 1e-9;
	if (stats || streaming)
		fprintf(stderr,
			"wim-sim: %s: %d lanes, %.1f s simulated in %.2f s (%.1fx real time), %llu vehicles, "
			"%llu frames%s\n",
			wim_scenario_kind_str(s->kind), s->n_lanes, sim, wall, sim / wall,
			(unsigned long long)o->vehicles, (unsigned long long)o->frames,
			o->send_errors ? ", SEND ERRORS" : "");
	ret = 0;
out:
	if (cap && cap != stdout)
		fclose(cap);
	if (o && o->truth)
		fclose(o->truth);
	if (o && o->sock > 0)
		close(o->sock);
	if (o)
		free(o->buf);
	wim_rig_free(rig);
	wim_plan_free(&plan);
	free(meta);
	free(o);
	free(s);
	return ret;
}
