/* mqtt_pub: the publisher half of test_mqtt.sh. Drives the real MQTT sink (daemon/sink_mqtt.c)
 * with hand-made records and plays the daemon core's part: it keeps every record as the
 * archive's outbox would, logs acknowledgements, and answers the sink's refill requests by
 * requeueing what is unacknowledged. Exit 0 once every record is acknowledged (--wait-acked). */
#include <getopt.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "sink_mqtt.h"
#include "test_records.h"

#define MAX_RECORDS 1000

static volatile sig_atomic_t stop_requested;

/* the "outbox": every record, and whether the broker acknowledged it */
static struct wim_vehicle_record records[MAX_RECORDS];
static char *jsons[MAX_RECORDS];
static atomic_bool acked[MAX_RECORDS];
static atomic_int n_acked;
static int n_records;
static FILE *acked_log;
static atomic_bool refill_wanted;
static _Atomic uint64_t refill_gen;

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

static void hook_acked(void *ctx, const char *record_id)
{
	for (int i = 0; i < n_records; i++)
		if (!strcmp(records[i].record_id, record_id)) {
			if (!atomic_exchange(&acked[i], true))
				atomic_fetch_add(&n_acked, 1);
			break;
		}
	if (acked_log) {
		fprintf(acked_log, "%s\n", record_id);
		fflush(acked_log);
	}
}

static void hook_need_refill(void *ctx, size_t room, uint64_t generation)
{
	atomic_store(&refill_gen, generation);
	atomic_store(&refill_wanted, true);
}

/* What the core does on need_refill: requeue the outbox's unacknowledged records, oldest first,
 * until memory is full; if none was refused, the outbox is drained. */
static void refill(struct wimd_sink *s, int upto)
{
	if (!atomic_exchange(&refill_wanted, false))
		return;
	uint64_t gen = atomic_load(&refill_gen);
	for (int i = 0; i < upto; i++) {
		if (atomic_load(&acked[i]))
			continue;
		int r = wimd_sink_mqtt_requeue(s, records[i].record_id, records[i].lane, jsons[i]);
		if (r == -ENOSPC)
			return;
	}
	wimd_sink_mqtt_refill_done(s, gen);
}

int main(int argc, char **argv)
{
	static const struct option opts[] = {
		{ "port", required_argument, NULL, 'P' },
		{ "count", required_argument, NULL, 'n' },
		{ "interval-ms", required_argument, NULL, 'i' },
		{ "user", required_argument, NULL, 'u' },
		{ "password", required_argument, NULL, 'w' },
		{ "expect", required_argument, NULL, 'e' },
		{ "acked", required_argument, NULL, 'a' },
		{ "wait-acked", required_argument, NULL, 'W' },
		{ "hold", no_argument, NULL, 'h' },
		{ "max-pending", required_argument, NULL, 'm' },
		{ "reconnect-min", required_argument, NULL, 1 },
		{ "reconnect-max", required_argument, NULL, 2 },
		{ "status-interval", required_argument, NULL, 3 },
		{ "first", required_argument, NULL, 4 },
		{ "tls", no_argument, NULL, 5 },
		{ "ca", required_argument, NULL, 6 },
		{ "cert", required_argument, NULL, 7 },
		{ "key", required_argument, NULL, 8 },
		{ 0 },
	};
	struct wim_config *cfg = calloc(1, sizeof(*cfg));
	if (!cfg)
		return 1;
	snprintf(cfg->station.id, sizeof(cfg->station.id), "TEST");
	struct wim_mqtt_cfg *mc = &cfg->mqtt;
	mc->enabled = true;
	snprintf(mc->host, sizeof(mc->host), "127.0.0.1");
	snprintf(mc->topic_prefix, sizeof(mc->topic_prefix), "wim");
	mc->qos = 1;
	mc->keepalive_s = 5;
	mc->max_inflight = 20;
	mc->reconnect_min_s = 0.2;
	mc->reconnect_max_s = 1.0;
	cfg->daemon.status_interval_s = 1;
	int interval_ms = 0, hold = 0, first = 0;
	double wait_s = 0;
	size_t max_pending = 0;
	const char *expect = NULL;
	int c;
	while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
		switch (c) {
		case 'P':
			mc->port = atoi(optarg);
			break;
		case 'n':
			n_records = atoi(optarg);
			break;
		case 'i':
			interval_ms = atoi(optarg);
			break;
		case 'u':
			snprintf(mc->username, sizeof(mc->username), "%s", optarg);
			break;
		case 'w':
			snprintf(mc->password, sizeof(mc->password), "%s", optarg);
			break;
		case 'e':
			expect = optarg;
			break;
		case 'a':
			acked_log = fopen(optarg, "w");
			break;
		case 'W':
			wait_s = atof(optarg);
			break;
		case 'h':
			hold = 1;
			break;
		case 'm':
			max_pending = (size_t)atoi(optarg);
			break;
		case 1:
			mc->reconnect_min_s = atof(optarg);
			break;
		case 2:
			mc->reconnect_max_s = atof(optarg);
			break;
		case 3:
			cfg->daemon.status_interval_s = atof(optarg);
			break;
		case 4:
			first = atoi(optarg);
			break;
		case 5:
			mc->tls = true;
			break;
		case 6:
			snprintf(mc->ca_file, sizeof(mc->ca_file), "%s", optarg);
			break;
		case 7:
			snprintf(mc->cert_file, sizeof(mc->cert_file), "%s", optarg);
			break;
		case 8:
			snprintf(mc->key_file, sizeof(mc->key_file), "%s", optarg);
			break;
		default:
			return 2;
		}
	}
	if (n_records < 0 || n_records > MAX_RECORDS)
		return 2;
	signal(SIGTERM, on_signal);
	signal(SIGINT, on_signal);

	struct wimd_mqtt_hooks hooks = { .acked = hook_acked, .need_refill = hook_need_refill };
	struct wimd_sink *s;
	int ret = wimd_sink_mqtt_create(cfg, max_pending, &hooks, &s);
	if (ret < 0 || s->ops->start(s) < 0) {
		fprintf(stderr, "mqtt_pub: sink: %d\n", ret);
		return 1;
	}
	FILE *fe = expect ? fopen(expect, "w") : NULL;
	for (int i = 0; i < n_records; i++) {
		test_make_record(first + i, "TEST", INT64_C(1780000000000000000), &records[i]);
		jsons[i] = wim_record_to_json(&records[i]);
		if (fe)
			fprintf(fe, "wim/TEST/%d/vehicle %s\n", records[i].lane, jsons[i]);
	}
	if (fe)
		fclose(fe);
	struct wimd_health h = { .records_archived = 0 };
	snprintf(h.state, sizeof(h.state), "running");
	s->ops->health(s, &h);
	for (int i = 0; i < n_records && !stop_requested; i++) {
		if (s->ops->vehicle(s, &records[i], jsons[i], NULL, 0) < 0)
			fprintf(stderr, "mqtt_pub: enqueue %d failed\n", i);
		refill(s, i + 1);
		if (interval_ms)
			sleep_ms(interval_ms);
	}
	int status = 0;
	if (wait_s > 0) {
		int64_t waited = 0;
		while (atomic_load(&n_acked) < n_records && waited < wait_s * 1000 && !stop_requested) {
			refill(s, n_records);
			sleep_ms(10);
			waited += 10;
		}
		status = atomic_load(&n_acked) == n_records ? 0 : 1;
	}
	while (hold && !stop_requested) {
		refill(s, n_records);
		sleep_ms(20);
	}
	struct wimd_mqtt_stats st;
	wimd_sink_mqtt_get_stats(s, &st);
	s->ops->stop(s);
	fprintf(stderr,
		"mqtt_pub: records=%d acked=%d published=%llu republished=%llu acknowledged=%llu "
		"pending=%llu "
		"dropped_from_memory=%llu reconnects=%llu connect_failures=%llu connected=%d\n",
		n_records, atomic_load(&n_acked), (unsigned long long)st.published,
		(unsigned long long)st.republished, (unsigned long long)st.acknowledged,
		(unsigned long long)st.pending, (unsigned long long)st.dropped_from_memory,
		(unsigned long long)st.reconnects, (unsigned long long)st.connect_failures, st.connected);
	s->ops->destroy(s);
	for (int i = 0; i < n_records; i++)
		free(jsons[i]);
	if (acked_log)
		fclose(acked_log);
	free(cfg);
	return status;
}
