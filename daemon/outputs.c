/* outputs.c: wires the sinks together. The processing thread submits records to the archive;
 * the archive's writer thread, after each COMMIT, calls back here and the record goes to DDS
 * and MQTT: nothing is published that is not archived. Axle events go straight to DDS and
 * health to every sink. Each sink is called under its own mutex because the writer thread and
 * the processing thread both reach the publishers; the calls are short by the sinks' contract. */
#include "outputs.h"

#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "archive.h"
#include "log.h"
#include "sink_dds.h"
#include "sink_mqtt.h"

/* Records waiting for the archive's writer before a replay waits for its commits. */
#define WIMD_REPLAY_BACKLOG 4

struct locked_sink {
	struct wimd_sink *s;
	pthread_mutex_t mu;
	_Atomic bool started; /* read by the archive's writer thread */
};

struct wimd_outputs {
	const struct wim_config *cfg;
	struct locked_sink archive, dds, mqtt;
	struct wimd_archive *a;
	_Atomic uint64_t published_dds, published_mqtt, publish_errors;
	_Atomic uint64_t axle_errors;
	_Atomic uint64_t submit_failures;
	/* the MQTT sink asks (on its thread) for records from the outbox; the main thread does it */
	_Atomic bool refill_wanted;
	_Atomic size_t refill_room;
	_Atomic uint64_t refill_generation;
	size_t mqtt_max_pending;
	uint64_t wd_transactions; /* main thread: the archive's progress at the last watchdog pet */
};

static void sink_init(struct locked_sink *l)
{
	memset(l, 0, sizeof(*l));
	pthread_mutex_init(&l->mu, NULL);
}

static int sink_vehicle(struct locked_sink *l, const struct wim_vehicle_record *r, const char *json)
{
	if (!l->started || !l->s->ops->vehicle)
		return -ENOTCONN;
	pthread_mutex_lock(&l->mu);
	int e = l->s->ops->vehicle(l->s, r, json, NULL, 0);
	pthread_mutex_unlock(&l->mu);
	return e;
}

static void sink_health(struct locked_sink *l, const struct wimd_health *h)
{
	if (!l->started || !l->s->ops->health)
		return;
	pthread_mutex_lock(&l->mu);
	l->s->ops->health(l->s, h);
	pthread_mutex_unlock(&l->mu);
}

static void sink_close(struct locked_sink *l)
{
	bool was_started = atomic_exchange(&l->started, false);
	if (l->s) {
		if (was_started && l->s->ops->stop)
			l->s->ops->stop(l->s);
		if (l->s->ops->destroy)
			l->s->ops->destroy(l->s);
	}
	l->s = NULL;
	pthread_mutex_destroy(&l->mu);
}

/* In the archive's writer thread, once per newly committed record. */
static void on_committed(void *ctx, const struct wim_vehicle_record *r, const char *json)
{
	struct wimd_outputs *o = ctx;
	if (o->dds.started) {
		if (sink_vehicle(&o->dds, r, json) == 0)
			atomic_fetch_add(&o->published_dds, 1);
		else
			atomic_fetch_add(&o->publish_errors, 1);
	}
	/* MQTT keeps what the broker has not acknowledged in the archive's outbox */
	if (o->mqtt.started && sink_vehicle(&o->mqtt, r, json) == 0)
		atomic_fetch_add(&o->published_mqtt, 1);
}

static void on_acked(void *ctx, const char *record_id)
{
	struct wimd_outputs *o = ctx;
	wimd_archive_mark_published(o->a, record_id, "mqtt");
}

static void on_need_refill(void *ctx, size_t room, uint64_t generation)
{
	struct wimd_outputs *o = ctx;
	atomic_store(&o->refill_room, room);
	atomic_store(&o->refill_generation, generation);
	atomic_store(&o->refill_wanted, true);
}

struct refill {
	struct wimd_outputs *o;
	int requeued, in_memory, rows;
	bool full;
};

static int requeue_one(void *ctx, const char *record_id, const char *json)
{
	struct refill *r = ctx;
	r->rows++;
	json_t *root = json_loads(json, 0, NULL);
	int lane = root ? (int)json_integer_value(json_object_get(root, "lane")) : 0;
	json_decref(root);
	int e = wimd_sink_mqtt_requeue(r->o->mqtt.s, record_id, lane, json);
	if (e == -ENOSPC) {
		r->full = true;
		return 1;
	}
	if (e == -EEXIST)
		r->in_memory++;
	else if (e == 0)
		r->requeued++;
	return 0;
}

/* Queue unacknowledged records from the outbox into the MQTT sink: after an overflow, and at
 * start for what the last run left (at least once across restarts). */
static void refill(struct wimd_outputs *o, size_t room, uint64_t generation, bool tell_done)
{
	struct wimd_mqtt_stats ms;
	wimd_sink_mqtt_get_stats(o->mqtt.s, &ms);
	/* the oldest rows include those still in memory: ask for enough to get past them */
	int max = (int)(room + ms.pending + 16);
	struct refill r = { .o = o };
	int n = wimd_archive_pending(o->a, "mqtt", max, requeue_one, &r);
	if (n < 0) {
		log_warning("mqtt", "cannot read the outbox: %s", strerror(-n));
		return;
	}
	if (r.requeued)
		log_info("mqtt", "%d unacknowledged records queued again from the archive", r.requeued);
	if (tell_done && !r.full && r.rows < max) {
		atomic_store(&o->refill_wanted, false);
		wimd_sink_mqtt_refill_done(o->mqtt.s, generation);
	}
}

bool wimd_outputs_progress(struct wimd_outputs *o)
{
	struct wimd_archive_stats as;
	wimd_archive_get_stats(o->a, &as);
	bool ok = as.backlog == 0 || as.failing || as.transactions != o->wd_transactions;
	o->wd_transactions = as.transactions;
	return ok;
}

void wimd_outputs_tick(struct wimd_outputs *o)
{
	if (!o->mqtt.started || !atomic_exchange(&o->refill_wanted, false))
		return;
	refill(o, atomic_load(&o->refill_room), atomic_load(&o->refill_generation), true);
}

int wimd_outputs_open(const struct wim_config *cfg, const char *config_text, struct wimd_outputs **ret,
		      char *err, size_t errlen)
{
	struct wimd_outputs *o = calloc(1, sizeof(*o));
	if (!o) {
		snprintf(err, errlen, "out of memory");
		return -ENOMEM;
	}
	o->cfg = cfg;
	sink_init(&o->archive);
	sink_init(&o->dds);
	sink_init(&o->mqtt);
	struct wimd_archive_opts aopts;
	wimd_archive_opts_default(&aopts);
	aopts.outbox_sinks = cfg->mqtt.enabled ? "mqtt" : NULL;
	int e = wimd_archive_sink_create(cfg, &aopts, config_text, &o->archive.s, err, errlen);
	if (e)
		goto fail;
	o->a = wimd_archive_sink_get(o->archive.s);
	wimd_archive_set_committed_cb(o->a, on_committed, o);
	if (o->archive.s->ops->start && (e = o->archive.s->ops->start(o->archive.s))) {
		snprintf(err, errlen, "archive %s: %s", cfg->archive.path, strerror(-e));
		goto fail;
	}
	o->archive.started = true;
	log_info("db", "archive %s open", cfg->archive.path);

	if (cfg->dds.enabled) {
		if ((e = wimd_sink_dds_create(cfg, &o->dds.s)) || (e = o->dds.s->ops->start(o->dds.s))) {
			snprintf(err, errlen, "DDS writer (domain %d): %s", cfg->dds.domain_id, strerror(-e));
			goto fail;
		}
		o->dds.started = true;
		log_info("dds", "DDS writer up on domain %d", cfg->dds.domain_id);
	}
	if (cfg->mqtt.enabled) {
		/* the sink connects in the background: a broker that is down is retried, never waited for */
		const struct wimd_mqtt_hooks hooks = { .ctx = o,
						       .acked = on_acked,
						       .need_refill = on_need_refill };
		o->mqtt_max_pending = cfg->daemon.record_queue > 0 ? (size_t)cfg->daemon.record_queue : 0;
		if ((e = wimd_sink_mqtt_create(cfg, o->mqtt_max_pending, &hooks, &o->mqtt.s)) ||
		    (e = o->mqtt.s->ops->start(o->mqtt.s))) {
			snprintf(err, errlen, "MQTT client for %s port %d: %s", cfg->mqtt.host,
				 cfg->mqtt.port, strerror(-e));
			goto fail;
		}
		o->mqtt.started = true;
		/* what the last run published but the broker never acknowledged goes out again */
		refill(o, o->mqtt_max_pending ? o->mqtt_max_pending : WIMD_MQTT_DEFAULT_MAX_PENDING, 0,
		       false);
	}
	*ret = o;
	return 0;

fail:
	wimd_outputs_close(o);
	return e;
}

void wimd_outputs_vehicle(struct wimd_outputs *o, const struct wim_vehicle_record *r,
			  const struct wim_snippet *sn, int n_sn, bool can_wait)
{
	if (can_wait) {
		/* a replay runs faster than the archive compresses snippets: keep the writer's queue
		 * short by having it commit what it holds now (it would wait for a full batch or
		 * batch_max_s otherwise), so its memory bound is never reached and nothing dropped */
		struct wimd_archive_stats as;
		wimd_archive_get_stats(o->a, &as);
		if (as.backlog >= WIMD_REPLAY_BACKLOG && wimd_archive_sync(o->a, 30) < 0)
			log_warning("db", "the archive does not keep up with the replay");
	}
	/* the archive copies the record and snippets into its queue and never blocks */
	int e = wimd_archive_submit(o->a, r, sn, n_sn);
	if (e && atomic_fetch_add(&o->submit_failures, 1) == 0)
		log_warning("db",
			    "record %s not archived (and so not published): %s; the archive counts "
			    "and reports every further one",
			    r->record_id, strerror(-e));
}

void wimd_outputs_axle(struct wimd_outputs *o, const struct wim_axle_event *ev)
{
	struct locked_sink *l = &o->dds;
	if (!l->started || !l->s->ops->axle)
		return;
	pthread_mutex_lock(&l->mu);
	int e = l->s->ops->axle(l->s, ev);
	pthread_mutex_unlock(&l->mu);
	if (e)
		atomic_fetch_add(&o->axle_errors, 1);
}

void wimd_outputs_fill(struct wimd_outputs *o, struct wimd_health *h)
{
	struct wimd_archive_stats as;
	wimd_archive_get_stats(o->a, &as);
	h->records_archived = as.committed;
	h->records_dropped = as.dropped;
	h->archive_errors = as.errors;
	h->archive_backlog = as.backlog;
	h->records_published_dds = atomic_load(&o->published_dds);
	h->records_published_mqtt = atomic_load(&o->published_mqtt);
	if (o->dds.started) {
		struct wimd_dds_stats ds;
		wimd_sink_dds_get_stats(o->dds.s, &ds);
		h->records_published_dds = ds.vehicles; /* written */
		h->dds_ok = true;
	}
	if (o->mqtt.started) {
		struct wimd_mqtt_stats ms;
		wimd_sink_mqtt_get_stats(o->mqtt.s, &ms);
		/* published means acknowledged by the broker: the rest is pending */
		h->records_published_mqtt = ms.acknowledged;
		h->mqtt_connected = ms.connected;
		h->mqtt_pending = ms.pending;
	}
}

void wimd_outputs_health(struct wimd_outputs *o, struct wimd_health *h)
{
	wimd_outputs_fill(o, h);
	sink_health(&o->archive, h);
	sink_health(&o->dds, h);
	sink_health(&o->mqtt, h);
}

void wimd_outputs_source_event(struct wimd_outputs *o, const char *source, const char *event,
			       const char *detail)
{
	if (o && o->a)
		wimd_archive_log_event(o->a, source, event, detail);
}

void wimd_outputs_config_changed(struct wimd_outputs *o, const struct wim_config *cfg,
				 const char *config_text)
{
	if (config_text)
		wimd_archive_log_config(o->a, cfg->path, config_text);
	wimd_archive_log_config_model(o->a, cfg);
}

void wimd_outputs_close(struct wimd_outputs *o)
{
	if (!o)
		return;
	/* everything submitted is committed, and so published, before the publishers stop; the
	 * broker's last acknowledgements still reach the outbox before the archive closes */
	if (o->a && wimd_archive_sync(o->a, 30) < 0)
		log_warning("db", "the last records were not all committed within 30 s");
	sink_close(&o->mqtt);
	sink_close(&o->dds);
	sink_close(&o->archive);
	o->a = NULL;
	free(o);
}
