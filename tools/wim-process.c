/* wim-process: the correction stage offline. Reads a capture, runs it through the same
 * pipeline as wimd (lib/pipeline.c) with a station configuration, and writes one JSON line per
 * vehicle (docs/records.md); optionally the raw snippets' sizes, the axle events and a health
 * summary on stderr. */
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "wim/capture.h"
#include "wim/pipeline.h"
#include "wim_build_config.h"

static const char usage[] =
	"usage: wim-process CAPTURE --config FILE [-o RECORDS.jsonl] [--method area|seed001|peak]\n"
	"                   [--axles FILE.jsonl] [--health] [--stats] [--quiet]\n"
	"  writes one JSON line per vehicle (to standard output without -o)\n";

struct out {
	FILE *records, *axles;
	unsigned long vehicles, axle_events;
};

static void on_vehicle(void *ctx, const struct wim_vehicle_record *r, const struct wim_snippet *sn, int n_sn)
{
	struct out *o = ctx;
	char *j = wim_record_to_json(r);
	if (j) {
		fprintf(o->records, "%s\n", j);
		free(j);
	}
	o->vehicles++;
	(void)sn;
	(void)n_sn;
}

static void on_axle(void *ctx, const struct wim_axle_event *e)
{
	struct out *o = ctx;
	o->axle_events++;
	if (!o->axles)
		return;
	char tbuf[40];
	fprintf(o->axles,
		"{\"station\":\"%s\",\"lane\":%d,\"seq\":%llu,\"t_ns\":%lld,\"time\":\"%s\",\"load_kn\":%.2f,"
		"\"speed_kmh\":%.2f,\"lateral_offset_m\":%.3f,\"flags\":%u}\n",
		e->station_id, e->lane, (unsigned long long)e->seq, (long long)e->t_ns,
		wim_time_format_utc(e->t_ns, tbuf, sizeof(tbuf)), e->load_kn, e->speed_kmh,
		e->lateral_offset_m, e->flags);
}

/* The capture says which channels it has; the configuration says where they go. */
static int check_channels(const struct wim_capture_meta *m, const struct wim_config *c, int quiet)
{
	int problems = 0;
	for (int s = 0; s < m->n_streams; s++)
		for (int k = 0; k < m->streams[s].n_channels; k++) {
			const struct wim_channel_meta *ch = &m->streams[s].ch[k];
			const struct wim_channel_cfg *found = NULL;
			for (int i = 0; i < c->n_channels; i++)
				if (!strcmp(c->channels[i].name, ch->name))
					found = &c->channels[i];
			if (!found) {
				if (!quiet)
					fprintf(stderr,
						"wim-process: warning: capture channel %s (stream %u index "
						"%d) is not in %s; ignored\n",
						ch->name, m->streams[s].stream_id, k, c->path);
				problems++;
			} else if (found->stream_id != m->streams[s].stream_id || found->index != k) {
				if (!quiet)
					fprintf(stderr,
						"wim-process: warning: channel %s is stream %u index %d in "
						"the capture but stream %u index %d in %s\n",
						ch->name, m->streams[s].stream_id, k, found->stream_id,
						found->index, c->path);
				problems++;
			}
		}
	for (int i = 0; i < c->n_channels; i++) {
		int found = 0;
		for (int s = 0; s < m->n_streams; s++)
			for (int k = 0; k < m->streams[s].n_channels; k++)
				found |= !strcmp(m->streams[s].ch[k].name, c->channels[i].name);
		if (!found) {
			if (!quiet)
				fprintf(stderr,
					"wim-process: warning: configured channel %s is not in the capture\n",
					c->channels[i].name);
			problems++;
		}
	}
	return problems;
}

static void print_health(const struct wim_pipeline_health *h)
{
	fprintf(stderr, "wim-process: %llu vehicles, %llu axles\n", (unsigned long long)h->vehicles,
		(unsigned long long)h->axles);
	for (int i = 0; i < h->n_streams; i++) {
		const struct wim_stream_health *s = &h->streams[i];
		fprintf(stderr,
			"  stream %u: %llu frames, %llu samples, %llu gaps (%llu frames lost), %llu "
			"duplicates, "
			"%llu reordered, %llu clock jumps, %llu wrong layout\n",
			s->stream_id, (unsigned long long)s->frames, (unsigned long long)s->samples,
			(unsigned long long)s->seq_gaps, (unsigned long long)s->frames_lost,
			(unsigned long long)s->duplicates, (unsigned long long)s->reordered,
			(unsigned long long)s->clock_jumps, (unsigned long long)s->wrong_layout);
	}
	for (int i = 0; i < h->n_channels; i++) {
		const struct wim_channel_health *c = &h->channels[i];
		if (c->status != WIM_CH_OK || c->bad_samples)
			fprintf(stderr, "  channel %s: %s, %llu bad samples\n", c->name,
				wim_channel_status_str(c->status), (unsigned long long)c->bad_samples);
	}
	for (int i = 0; i < h->n_lanes; i++) {
		const struct wim_lane_health *l = &h->lanes[i];
		fprintf(stderr,
			"  lane %d: %llu events, %llu axles, %llu vehicles (%llu flagged), gap %.1f mm%s, "
			"%llu "
			"zero resets",
			l->lane, (unsigned long long)l->events, (unsigned long long)l->axles,
			(unsigned long long)l->vehicles, (unsigned long long)l->flagged, l->gap_mm,
			l->gap_ok ? "" : " (sensor missing: nominal)", (unsigned long long)l->zero_resets);
		if (l->deconv_used || l->deconv_refused)
			fprintf(stderr,
				", speed from the joint's response for %llu axles (%llu refused; its misfit "
				"%.3g times the noise's)",
				(unsigned long long)l->deconv_used, (unsigned long long)l->deconv_refused,
				l->deconv_fit_ratio);
		fprintf(stderr, "\n");
	}
	if (h->unknown_stream_frames)
		fprintf(stderr, "  %llu frames of streams not in the configuration\n",
			(unsigned long long)h->unknown_stream_frames);
}

int main(int argc, char **argv)
{
	const char *config = NULL, *output = NULL, *axles = NULL, *method = NULL;
	int health = 0, quiet = 0, stats = 0;
	static const struct option opts[] = {
		{ "config", required_argument, 0, 'c' }, { "output", required_argument, 0, 'o' },
		{ "method", required_argument, 0, 'm' }, { "axles", required_argument, 0, 'a' },
		{ "health", no_argument, 0, 'H' },	 { "stats", no_argument, 0, 'S' },
		{ "quiet", no_argument, 0, 'q' },	 { "help", no_argument, 0, 'h' },
		{ "version", no_argument, 0, 'V' },	 { 0, 0, 0, 0 }
	};
	int c;
	while ((c = getopt_long(argc, argv, "c:o:qh", opts, NULL)) != -1) {
		switch (c) {
		case 'c':
			config = optarg;
			break;
		case 'o':
			output = optarg;
			break;
		case 'm':
			method = optarg;
			break;
		case 'a':
			axles = optarg;
			break;
		case 'H':
			health = 1;
			break;
		case 'q':
			quiet = 1;
			break;
		case 'S':
			stats = 1;
			break;
		case 'h':
			fputs(usage, stdout);
			return 0;
		case 'V':
			printf("wim-process %s\n", WIM_VERSION);
			return 0;
		default:
			fputs(usage, stderr);
			return 2;
		}
	}
	if (argc - optind != 1 || !config) {
		fprintf(stderr, "wim-process: %s\n",
			!config ? "--config FILE is required" : "one capture file expected");
		fputs(usage, stderr);
		return 2;
	}
	struct wim_config *cfg = malloc(sizeof(*cfg));
	struct wim_diag d = { 0 };
	char buf[1024];
	if (!cfg)
		return 1;
	if (wim_config_load(config, cfg, &d)) {
		fprintf(stderr, "wim-process: %s\n", wim_diag_format(&d, buf, sizeof(buf)));
		free(cfg);
		return 1;
	}
	if (method) {
		static const char *const names[] = { "area", "seed001", "peak" };
		int m = -1;
		for (int i = 0; i < 3; i++)
			if (!strcmp(method, names[i]))
				m = i;
		if (m < 0) {
			fprintf(stderr, "wim-process: --method must be area, seed001 or peak\n");
			free(cfg);
			return 2;
		}
		cfg->processing.method = (enum wim_method)m;
	}
	int ret = 1;
	FILE *in = fopen(argv[optind], "rb");
	struct out o = { .records = stdout };
	struct wim_pipeline *p = NULL;
	struct wim_capture_reader r;
	int reader_open = 0;
	if (!in) {
		fprintf(stderr, "wim-process: %s: %s\n", argv[optind], strerror(errno));
		goto out;
	}
	if (wim_capture_reader_open(&r, in, &d)) {
		fprintf(stderr, "wim-process: %s: %s\n", argv[optind], wim_diag_format(&d, buf, sizeof(buf)));
		goto out;
	}
	reader_open = 1;
	check_channels(&r.meta, cfg, quiet);
	if (output && !(o.records = fopen(output, "w"))) {
		fprintf(stderr, "wim-process: %s: %s\n", output, strerror(errno));
		o.records = NULL;
		goto out;
	}
	if (axles && !(o.axles = fopen(axles, "w"))) {
		fprintf(stderr, "wim-process: %s: %s\n", axles, strerror(errno));
		goto out;
	}
	struct wim_pipeline_sink sink = { .ctx = &o, .vehicle = on_vehicle, .axle = on_axle };
	if (wim_pipeline_create(cfg, &sink, &p, &d)) {
		fprintf(stderr, "wim-process: %s\n", wim_diag_format(&d, buf, sizeof(buf)));
		goto out;
	}
	struct wim_frame_view v;
	int e;
	uint64_t ch_samples = 0;
	struct timespec w0, w1;
	clock_gettime(CLOCK_MONOTONIC, &w0);
	while ((e = wim_capture_read(&r, &v)) == 1) {
		if (v.h.type == WIM_FRAME_SAMPLES)
			ch_samples += (uint64_t)v.h.channel_count * v.h.samples_per_channel;
		if ((e = wim_pipeline_push(p, &v)) < 0)
			break;
	}
	if (e < 0) {
		fprintf(stderr, "wim-process: %s: %s\n", argv[optind], wim_strerror(e));
		goto out;
	}
	wim_pipeline_flush(p);
	clock_gettime(CLOCK_MONOTONIC, &w1);
	if (stats) {
		/* CPU time of this process: reading, CRC checks and the whole correction stage */
		struct rusage ru;
		getrusage(RUSAGE_SELF, &ru);
		double cpu = (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec +
			     (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
		double wall = (double)(w1.tv_sec - w0.tv_sec) + 1e-9 * (double)(w1.tv_nsec - w0.tv_nsec);
		fprintf(stderr,
			"wim-process: %llu channel-samples, %lu vehicles in %.3f s CPU (%.3f s wall): %.1f "
			"million "
			"channel-samples per CPU second, peak RSS %ld MB\n",
			(unsigned long long)ch_samples, o.vehicles, cpu, wall,
			(double)ch_samples / cpu * 1e-6, ru.ru_maxrss / 1024);
	}
	if (r.sp.c.bytes_skipped && !quiet)
		fprintf(stderr,
			"wim-process: warning: %llu damaged or truncated bytes skipped (%llu bad CRC, %llu "
			"bad magic)\n",
			(unsigned long long)r.sp.c.bytes_skipped, (unsigned long long)r.sp.c.bad_crc,
			(unsigned long long)r.sp.c.bad_magic);
	if (health) {
		struct wim_pipeline_health *h = malloc(sizeof(*h));
		if (h) {
			wim_pipeline_get_health(p, h);
			print_health(h);
			free(h);
		}
	}
	ret = 0;
	if (fflush(o.records) != 0)
		ret = 1;
out:
	wim_pipeline_free(p);
	if (reader_open)
		wim_capture_reader_close(&r);
	if (in)
		fclose(in);
	if (o.records && o.records != stdout)
		fclose(o.records);
	if (o.axles)
		fclose(o.axles);
	free(cfg);
	return ret;
}
