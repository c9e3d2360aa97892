/* dds_pub: the publisher half of test_dds.sh. Drives the real DDS sink (daemon/sink_dds.c)
 * with hand-made records, axle events and one health sample, and writes the JSON lines a
 * subscriber must print (wim_record_to_json of each record) to --expect. */
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "sink_dds.h"
#include "test_records.h"

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
	(void)sig;
	stop_requested = 1;
}

static void sleep_ms(int ms)
{
	struct timespec ts = { ms / 1000, (long)(ms % 1000) * 1000000L };
	nanosleep(&ts, NULL);
}

static void make_health(struct wimd_health *h)
{
	memset(h, 0, sizeof(*h));
	h->t_ns = INT64_C(1780000000000000000);
	snprintf(h->state, sizeof(h->state), "running");
	h->pipeline.n_lanes = 2;
	h->pipeline.lanes[0] = (struct wim_lane_health){ .lane = 1,
							 .gap_mm = 42.5,
							 .gap_ok = 1,
							 .events = 7,
							 .axles = 19,
							 .vehicles = 6,
							 .flagged = 1,
							 .steer_drift_factor = 1.01 };
	h->pipeline.lanes[1] =
		(struct wim_lane_health){ .lane = 2, .in_event = 1, .gap_mm = 40.0, .events = 3 };
	h->pipeline.n_streams = 1;
	h->pipeline.streams[0] = (struct wim_stream_health){ .stream_id = 17,
							     .frames = 1000,
							     .seq_gaps = 2,
							     .frames_lost = 3,
							     .last_t_ns = 1780000000000000000 };
	h->pipeline.n_channels = 3;
	snprintf(h->pipeline.channels[0].name, WIM_NAME_LEN, "l1b1n");
	h->pipeline.channels[0].lane = 1;
	snprintf(h->pipeline.channels[1].name, WIM_NAME_LEN, "l2b1s");
	h->pipeline.channels[1].lane = 2;
	h->pipeline.channels[1].status = WIM_CH_STUCK;
	snprintf(h->pipeline.channels[2].name, WIM_NAME_LEN, "l2gap");
	h->pipeline.channels[2].lane = 2;
	h->pipeline.vehicles = 6;
	h->pipeline.axles = 19;
	h->records_archived = 6;
	h->records_published_dds = 6;
	h->records_published_mqtt = 5;
	h->mqtt_pending = 1;
	h->dds_ok = true;
	h->n_sources = 1;
	snprintf(h->sources[0].name, sizeof(h->sources[0].name), "udp0");
	h->sources[0].state = 1;
	h->sources[0].frames = 1000;
	snprintf(h->alarm, sizeof(h->alarm), "channel l2b1s stuck");
}

int main(int argc, char **argv)
{
	static const struct option opts[] = {
		{ "domain", required_argument, NULL, 'd' },
		{ "prefix", required_argument, NULL, 'p' },
		{ "count", required_argument, NULL, 'n' },
		{ "expect", required_argument, NULL, 'e' },
		{ "linger", required_argument, NULL, 'l' },
		{ "wait-readers", required_argument, NULL, 'w' },
		{ "health", no_argument, NULL, 'H' },
		{ "ready", required_argument, NULL, 'r' },
		{ "interval-ms", required_argument, NULL, 'i' },
		{ 0 },
	};
	struct wim_config *cfg = calloc(1, sizeof(*cfg));
	if (!cfg)
		return 1;
	cfg->dds.enabled = true;
	cfg->dds.history_depth = 64;
	snprintf(cfg->dds.topic_prefix, sizeof(cfg->dds.topic_prefix), "wim_");
	snprintf(cfg->station.id, sizeof(cfg->station.id), "TEST");
	int count = 0, health = 0, interval_ms = 0;
	double linger_s = 0, wait_s = 0;
	const char *expect = NULL, *ready = NULL;
	int c;
	while ((c = getopt_long(argc, argv, "d:p:n:e:l:w:Hr:i:", opts, NULL)) != -1) {
		switch (c) {
		case 'd':
			cfg->dds.domain_id = atoi(optarg);
			break;
		case 'p':
			snprintf(cfg->dds.topic_prefix, sizeof(cfg->dds.topic_prefix), "%s", optarg);
			break;
		case 'n':
			count = atoi(optarg);
			break;
		case 'e':
			expect = optarg;
			break;
		case 'l':
			linger_s = atof(optarg);
			break;
		case 'w':
			wait_s = atof(optarg);
			break;
		case 'H':
			health = 1;
			break;
		case 'r':
			ready = optarg;
			break;
		case 'i':
			interval_ms = atoi(optarg);
			break;
		default:
			return 2;
		}
	}
	signal(SIGTERM, on_signal);
	signal(SIGINT, on_signal);

	struct wimd_sink *s;
	int ret = wimd_sink_dds_create(cfg, &s);
	if (ret < 0 || s->ops->start(s) < 0) {
		fprintf(stderr, "dds_pub: sink: %d\n", ret);
		return 1;
	}
	struct wimd_dds_stats st;
	for (int waited = 0; wait_s > 0; waited += 20) {
		wimd_sink_dds_get_stats(s, &st);
		if (st.vehicle_readers > 0 && st.axle_readers > 0)
			break;
		if (waited > wait_s * 1000) {
			fprintf(stderr, "dds_pub: no vehicle and axle reader matched within %.1f s\n",
				wait_s);
			return 1;
		}
		sleep_ms(20);
	}
	FILE *fe = expect ? fopen(expect, "w") : NULL;
	int status = 0;
	for (int i = 0; i < count; i++) {
		struct wim_vehicle_record r;
		test_make_record(i, "TEST", INT64_C(1780000000000000000), &r);
		for (int a = 0; a < r.n_axles; a++) {
			struct wim_axle_event e = { .lane = r.lane,
						    .t_ns = r.axles[a].t_ns,
						    .load_kn = r.axles[a].load_kn,
						    .speed_kmh = r.axles[a].speed_kmh,
						    .lateral_offset_m = r.axles[a].lateral_offset_m,
						    .seq = (uint64_t)(i * 100 + a) };
			snprintf(e.station_id, sizeof(e.station_id), "TEST");
			s->ops->axle(s, &e);
		}
		char *json = wim_record_to_json(&r);
		if (fe)
			fprintf(fe, "%s\n", json);
		if (s->ops->vehicle(s, &r, json, NULL, 0) < 0)
			status = 1;
		free(json);
		if (interval_ms)
			sleep_ms(interval_ms);
	}
	if (fe)
		fclose(fe);
	if (health) {
		struct wimd_health h;
		make_health(&h);
		if (s->ops->health(s, &h) < 0)
			status = 1;
	}
	if (ready) {
		FILE *fr = fopen(ready, "w");
		if (fr)
			fclose(fr);
	}
	for (int t = 0; t < linger_s * 1000 && !stop_requested; t += 20)
		sleep_ms(20);
	wimd_sink_dds_get_stats(s, &st);
	fprintf(stderr, "dds_pub: vehicles=%llu axles=%llu health=%llu write_failures=%llu\n",
		(unsigned long long)st.vehicles, (unsigned long long)st.axles, (unsigned long long)st.health,
		(unsigned long long)st.write_failures);
	s->ops->stop(s);
	s->ops->destroy(s);
	free(cfg);
	return status || st.write_failures ? 1 : 0;
}
