/* wim-listen: a DDS subscriber for wimd's topics (docs/interfaces.md). Every vehicle sample is
 * printed as one JSON line byte-identical to what wim-process prints for the same record (the
 * sample is converted back and serialised by wim_record_to_json); axle events and health, if
 * asked for, are JSON lines with a leading "type" key. */
#include <dds/dds.h>
#include <getopt.h>
#include <inttypes.h>
#include <jansson.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "wim/common.h"
#include "wim/record.h"
#include "wim_dds.h"

#define TAKE_MAX 256

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
	(void)sig;
	stop_requested = 1;
}

static void usage(FILE *f)
{
	fprintf(f, "usage: wim-listen [OPTIONS]\n"
		   "Print wimd's DDS samples as JSON lines (vehicles in the wim-process schema).\n"
		   "  -d, --domain N        DDS domain id (default 0)\n"
		   "  -p, --prefix P        topic name prefix (default wim_: wim_Vehicle, wim_AxleEvent, "
		   "wim_Health)\n"
		   "  -a, --axles           also print axle events ({\"type\":\"axle_event\",...})\n"
		   "  -H, --health          also print station health ({\"type\":\"station_health\",...})\n"
		   "      --no-vehicles     do not subscribe to vehicles\n"
		   "  -n, --count N         exit after N vehicles\n"
		   "      --health-count N  exit after N health samples (with --health)\n"
		   "  -t, --timeout S       exit after S seconds; status 1 if a count was not reached\n"
		   "      --rx-time         start every line with the time it was received\n"
		   "                        (CLOCK_REALTIME ns and a space): latency measurements\n"
		   "  -v, --verbose         report matched writers on stderr\n"
		   "  -h, --help\n"
		   "Set CYCLONEDDS_URI (e.g. file://$PWD/config/cyclonedds.xml) for the network "
		   "configuration.\n");
}

static int parse_count(const char *s, long *ret)
{
	char *end;
	long v = strtol(s, &end, 10);
	if (!*s || *end || v < 0)
		return -EINVAL;
	*ret = v;
	return 0;
}

static int64_t mono_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * WIM_NS_PER_S + ts.tv_nsec;
}

static void print_json(json_t *o)
{
	char *s = json_dumps(o, JSON_COMPACT | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(12));
	json_decref(o);
	if (s) {
		fputs(s, stdout);
		fputc('\n', stdout);
		free(s);
	}
}

static void print_vehicle(const wim_VehicleRecord *s)
{
	struct wim_vehicle_record r;
	if (wim_dds_vehicle_to_record(s, &r) < 0) {
		fprintf(stderr, "wim-listen: vehicle %s: too many axles or groups, skipped\n", s->record_id);
		return;
	}
	char *json = wim_record_to_json(&r);
	if (!json)
		return;
	fputs(json, stdout);
	fputc('\n', stdout);
	free(json);
}

static void print_axle(const wim_AxleEvent *s)
{
	char tbuf[40], fbuf[256];
	print_json(json_pack("{s:s,s:i,s:s,s:i,s:I,s:I,s:s,s:f,s:f,s:f,s:s}", "type", "axle_event",
			     "schema_version", s->schema_version, "station", s->station, "lane", s->lane,
			     "seq", (json_int_t)s->seq, "t_ns", (json_int_t)s->t_ns, "time",
			     wim_time_format_utc(s->t_ns, tbuf, sizeof(tbuf)), "load_kn", s->load_kn,
			     "speed_kmh", s->speed_kmh, "lateral_offset_m", s->lateral_offset_m, "flags",
			     wim_record_flags_str(s->flags, fbuf, sizeof(fbuf))));
}

static void print_health(const wim_StationHealth *s)
{
	char tbuf[40];
	json_t *lanes = json_array(), *streams = json_array(), *sources = json_array(),
	       *faults = json_array();
	for (uint32_t i = 0; i < s->lanes._length; i++) {
		const wim_LaneHealth *l = &s->lanes._buffer[i];
		json_array_append_new(
			lanes,
			json_pack("{s:i,s:b,s:f,s:b,s:I,s:I,s:I,s:I,s:f,s:i,s:I,s:I,s:I,s:f}", "lane",
				  l->lane, "in_event", l->in_event, "gap_mm", l->gap_mm, "gap_ok", l->gap_ok,
				  "events", (json_int_t)l->events, "axles", (json_int_t)l->axles, "vehicles",
				  (json_int_t)l->vehicles, "flagged", (json_int_t)l->flagged,
				  "steer_drift_factor", l->steer_drift_factor, "channels_faulty",
				  (int)l->channels_faulty, "zero_resets", (json_int_t)l->zero_resets,
				  "deconv_used", (json_int_t)l->deconv_used, "deconv_refused",
				  (json_int_t)l->deconv_refused, "deconv_fit_ratio", l->deconv_fit_ratio));
	}
	for (uint32_t i = 0; i < s->streams._length; i++) {
		const wim_StreamHealth *st = &s->streams._buffer[i];
		json_array_append_new(
			streams,
			json_pack("{s:I,s:I,s:I,s:I,s:I,s:I,s:I,s:I,s:I,s:I,s:I}", "stream_id",
				  (json_int_t)st->stream_id, "frames", (json_int_t)st->frames, "seq_gaps",
				  (json_int_t)st->seq_gaps, "frames_lost", (json_int_t)st->frames_lost,
				  "duplicates", (json_int_t)st->duplicates, "reordered",
				  (json_int_t)st->reordered, "clock_jumps", (json_int_t)st->clock_jumps,
				  "unsynced_frames", (json_int_t)st->unsynced_frames, "overruns",
				  (json_int_t)st->overruns, "wrong_layout", (json_int_t)st->wrong_layout,
				  "last_t_ns", (json_int_t)st->last_t_ns));
	}
	for (uint32_t i = 0; i < s->sources._length; i++) {
		const wim_SourceHealth *so = &s->sources._buffer[i];
		json_array_append_new(sources,
				      json_pack("{s:s,s:i,s:I,s:I,s:I,s:I}", "name", so->name, "state",
						so->state, "frames", (json_int_t)so->frames, "rejected",
						(json_int_t)so->rejected, "dropped", (json_int_t)so->dropped,
						"restarts", (json_int_t)so->restarts));
	}
	for (uint32_t i = 0; i < s->channel_faults._length; i++) {
		const wim_ChannelFault *f = &s->channel_faults._buffer[i];
		json_array_append_new(faults, json_pack("{s:s,s:i,s:i}", "name", f->name, "lane", f->lane,
							"status", f->status));
	}
	print_json(json_pack(
		"{s:s,s:i,s:s,s:I,s:s,s:s,s:I,s:I,s:I,s:I,s:I,s:I,s:I,s:I,s:I,s:b,s:b,s:I,s:o,s:o,s:o,"
		"s:o,s:s}",
		"type", "station_health", "schema_version", s->schema_version, "station", s->station, "t_ns",
		(json_int_t)s->t_ns, "time", wim_time_format_utc(s->t_ns, tbuf, sizeof(tbuf)), "state",
		s->state, "vehicles", (json_int_t)s->vehicles, "axles", (json_int_t)s->axles,
		"records_archived", (json_int_t)s->records_archived, "records_published_dds",
		(json_int_t)s->records_published_dds, "records_published_mqtt",
		(json_int_t)s->records_published_mqtt, "records_dropped", (json_int_t)s->records_dropped,
		"archive_errors", (json_int_t)s->archive_errors, "archive_backlog",
		(json_int_t)s->archive_backlog, "mqtt_pending", (json_int_t)s->mqtt_pending, "mqtt_connected",
		s->mqtt_connected, "dds_ok", s->dds_ok, "unknown_stream_frames",
		(json_int_t)s->unknown_stream_frames, "lanes", lanes, "streams", streams, "sources", sources,
		"channel_faults", faults, "alarm", s->alarm));
}

struct topic_reader {
	const char *what;
	dds_entity_t reader, rcond, scond;
	long seen;
	void (*print)(const void *sample);
};

static void print_vehicle_v(const void *s)
{
	print_vehicle(s);
}
static void print_axle_v(const void *s)
{
	print_axle(s);
}
static void print_health_v(const void *s)
{
	print_health(s);
}

static int make_reader(dds_entity_t pp, dds_entity_t ws, const dds_topic_descriptor_t *desc,
		       const char *prefix, const char *suffix, const dds_qos_t *qos, struct topic_reader *tr)
{
	char name[128];
	snprintf(name, sizeof(name), "%s%s", prefix, suffix);
	dds_entity_t topic = dds_create_topic(pp, desc, name, NULL, NULL);
	if (topic < 0) {
		fprintf(stderr, "wim-listen: topic %s: %s\n", name, dds_strretcode(topic));
		return -1;
	}
	tr->reader = dds_create_reader(pp, topic, qos, NULL);
	if (tr->reader < 0) {
		fprintf(stderr, "wim-listen: reader %s: %s\n", name, dds_strretcode(tr->reader));
		return -1;
	}
	tr->rcond = dds_create_readcondition(tr->reader, DDS_ANY_STATE);
	tr->scond = tr->reader; /* the reader's status condition */
	dds_set_status_mask(tr->reader, DDS_SUBSCRIPTION_MATCHED_STATUS);
	if (tr->rcond < 0 || dds_waitset_attach(ws, tr->rcond, (dds_attach_t)tr) < 0 ||
	    dds_waitset_attach(ws, tr->scond, (dds_attach_t)0) < 0) {
		fprintf(stderr, "wim-listen: waitset for %s failed\n", name);
		return -1;
	}
	return 0;
}

/* A take returns samples instance by instance; print them in the order they were written
 * (source timestamp, ties in take order) so that lanes and stations interleave as they happened. */
static void sort_by_source_time(const dds_sample_info_t *infos, int n, int *order)
{
	for (int i = 0; i < n; i++) {
		int k = i;
		while (k > 0 && infos[order[k - 1]].source_timestamp > infos[i].source_timestamp) {
			order[k] = order[k - 1];
			k--;
		}
		order[k] = i;
	}
}

static int64_t real_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_REALTIME, &ts);
	return (int64_t)ts.tv_sec * WIM_NS_PER_S + ts.tv_nsec;
}

/* rx_time: prefix each line with when the take returned it (the application's receipt) */
static void drain(struct topic_reader *tr, long limit, int rx_time)
{
	static void *samples[TAKE_MAX];
	static dds_sample_info_t infos[TAKE_MAX];
	static int order[TAKE_MAX];
	for (;;) {
		memset(samples, 0, sizeof(samples));
		dds_return_t n = dds_take(tr->reader, samples, infos, TAKE_MAX, TAKE_MAX);
		if (n <= 0)
			return;
		int64_t rx_ns = real_ns();
		sort_by_source_time(infos, n, order);
		for (int k = 0; k < n; k++) {
			int i = order[k];
			if (!infos[i].valid_data)
				continue; /* dispose/unregister notices carry no sample */
			if (limit > 0 && tr->seen >= limit)
				continue;
			if (rx_time)
				printf("%" PRId64 " ", rx_ns);
			tr->print(samples[i]);
			tr->seen++;
		}
		fflush(stdout);
		dds_return_loan(tr->reader, samples, n);
	}
}

/* Always take the matched status (an untaken status keeps the waitset awake); say it if asked. */
static void take_matches(struct topic_reader *trs, int n, int verbose)
{
	for (int i = 0; i < n; i++) {
		uint32_t st = 0;
		if (!trs[i].reader ||
		    dds_take_status(trs[i].reader, &st, DDS_SUBSCRIPTION_MATCHED_STATUS) < 0 || !st ||
		    !verbose)
			continue;
		dds_subscription_matched_status_t m;
		if (dds_get_subscription_matched_status(trs[i].reader, &m) == DDS_RETCODE_OK)
			fprintf(stderr, "wim-listen: %s: %u writer(s) matched\n", trs[i].what,
				m.current_count);
	}
}

int main(int argc, char **argv)
{
	enum { OPT_NO_VEHICLES = 256, OPT_HEALTH_COUNT, OPT_RX_TIME };
	static const struct option opts[] = {
		{ "domain", required_argument, NULL, 'd' },
		{ "prefix", required_argument, NULL, 'p' },
		{ "axles", no_argument, NULL, 'a' },
		{ "health", no_argument, NULL, 'H' },
		{ "no-vehicles", no_argument, NULL, OPT_NO_VEHICLES },
		{ "count", required_argument, NULL, 'n' },
		{ "health-count", required_argument, NULL, OPT_HEALTH_COUNT },
		{ "timeout", required_argument, NULL, 't' },
		{ "rx-time", no_argument, NULL, OPT_RX_TIME },
		{ "verbose", no_argument, NULL, 'v' },
		{ "help", no_argument, NULL, 'h' },
		{ 0 },
	};
	long domain = 0, count = 0, health_count = 0;
	double timeout_s = 0;
	const char *prefix = "wim_";
	int want_vehicles = 1, want_axles = 0, want_health = 0, verbose = 0, rx_time = 0;
	int c;
	while ((c = getopt_long(argc, argv, "d:p:aHn:t:vh", opts, NULL)) != -1) {
		char *end;
		switch (c) {
		case 'd':
			if (parse_count(optarg, &domain) < 0 || domain > 232) {
				fprintf(stderr, "wim-listen: bad domain id '%s' (0..232)\n", optarg);
				return 2;
			}
			break;
		case 'p':
			prefix = optarg;
			break;
		case 'a':
			want_axles = 1;
			break;
		case 'H':
			want_health = 1;
			break;
		case OPT_NO_VEHICLES:
			want_vehicles = 0;
			break;
		case 'n':
			if (parse_count(optarg, &count) < 0) {
				fprintf(stderr, "wim-listen: bad count '%s'\n", optarg);
				return 2;
			}
			break;
		case OPT_HEALTH_COUNT:
			if (parse_count(optarg, &health_count) < 0) {
				fprintf(stderr, "wim-listen: bad health count '%s'\n", optarg);
				return 2;
			}
			break;
		case 't':
			timeout_s = strtod(optarg, &end);
			if (!*optarg || *end || !(timeout_s > 0)) {
				fprintf(stderr, "wim-listen: bad timeout '%s' (seconds > 0)\n", optarg);
				return 2;
			}
			break;
		case OPT_RX_TIME:
			rx_time = 1;
			break;
		case 'v':
			verbose = 1;
			break;
		case 'h':
			usage(stdout);
			return 0;
		default:
			usage(stderr);
			return 2;
		}
	}
	if (optind < argc) {
		fprintf(stderr, "wim-listen: unexpected argument '%s'\n", argv[optind]);
		usage(stderr);
		return 2;
	}
	if (!want_vehicles && !want_axles && !want_health) {
		fprintf(stderr, "wim-listen: nothing to listen to\n");
		return 2;
	}
	if ((count && !want_vehicles) || (health_count && !want_health)) {
		fprintf(stderr, "wim-listen: a count needs its topic (--count: vehicles, --health-count: "
				"--health)\n");
		return 2;
	}

	setvbuf(stdout, NULL, _IOLBF, 0);
	struct sigaction sa = { .sa_handler = on_signal };
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	signal(SIGPIPE, SIG_IGN);

	int status = 1;
	dds_entity_t pp = dds_create_participant((dds_domainid_t)domain, NULL, NULL);
	if (pp < 0) {
		fprintf(stderr, "wim-listen: participant: %s (check CYCLONEDDS_URI)\n", dds_strretcode(pp));
		return 1;
	}
	dds_entity_t ws = dds_create_waitset(pp);
	struct topic_reader trs[3] = {
		{ .what = "vehicles", .print = print_vehicle_v },
		{ .what = "axle events", .print = print_axle_v },
		{ .what = "health", .print = print_health_v },
	};
	/* vehicles and health: reliable and transient-local, so that a late joiner gets the
	 * writers' history (per lane, and the last health sample); keep-all so a burst is not
	 * thinned out by our own history */
	dds_qos_t *q_rel = dds_create_qos();
	dds_qset_reliability(q_rel, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
	dds_qset_durability(q_rel, DDS_DURABILITY_TRANSIENT_LOCAL);
	dds_qset_history(q_rel, DDS_HISTORY_KEEP_ALL, 0);
	dds_qos_t *q_be = dds_create_qos();
	dds_qset_reliability(q_be, DDS_RELIABILITY_BEST_EFFORT, 0);
	dds_qset_history(q_be, DDS_HISTORY_KEEP_ALL, 0);
	int bad = 0;
	if (want_vehicles)
		bad |= make_reader(pp, ws, &wim_VehicleRecord_desc, prefix, "Vehicle", q_rel, &trs[0]);
	if (want_axles)
		bad |= make_reader(pp, ws, &wim_AxleEvent_desc, prefix, "AxleEvent", q_be, &trs[1]);
	if (want_health)
		bad |= make_reader(pp, ws, &wim_StationHealth_desc, prefix, "Health", q_rel, &trs[2]);
	dds_delete_qos(q_rel);
	dds_delete_qos(q_be);
	if (bad)
		goto delete_participant;

	int64_t deadline = timeout_s > 0 ? mono_ns() + (int64_t)(timeout_s * 1e9) : INT64_MAX;
	for (;;) {
		for (int i = 0; i < 3; i++)
			if (trs[i].reader)
				drain(&trs[i], i == 0 ? count : i == 2 ? health_count : 0, rx_time);
		take_matches(trs, 3, verbose);
		int done_v = !count || trs[0].seen >= count,
		    done_h = !health_count || trs[2].seen >= health_count;
		if ((count || health_count) && done_v && done_h) {
			status = 0;
			break;
		}
		if (stop_requested) {
			status = 0;
			break;
		}
		int64_t now = mono_ns();
		if (now >= deadline) {
			status = done_v && done_h ? 0 : 1;
			if (status)
				fprintf(stderr,
					"wim-listen: timeout: %ld of %ld vehicles, %ld of %ld health "
					"samples\n",
					trs[0].seen, count, trs[2].seen, health_count);
			break;
		}
		/* wake at least every 200 ms to notice signals */
		int64_t wait = deadline - now < DDS_MSECS(200) ? deadline - now : DDS_MSECS(200);
		(void)dds_waitset_wait(ws, NULL, 0, wait);
	}

delete_participant:
	dds_delete(pp);
	return status;
}
