/* sink_dds.c: the DDS publisher (sink_dds.h). Samples are filled in buffers allocated once per
 * topic, so a write never allocates on our side; the QoS choices are explained in
 * docs/interfaces.md (vehicle: reliable, transient-local, keep-last; axle events:
 * best-effort; health: reliable, transient-local, keep-last 1 per station). */
#include "sink_dds.h"

#include <dds/dds.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "log.h"
#include "wim_dds.h"

struct dds_sink {
	struct wimd_sink base;
	struct wim_dds_cfg cfg;
	char station[64];
	dds_entity_t participant;
	dds_entity_t w_vehicle, w_axle, w_health;
	/* one buffer per topic: the ops may be called from different threads, each op from one */
	struct wim_dds_vehicle vehicle;
	wim_AxleEvent axle;
	wim_StationHealth health;
	wim_LaneHealth health_lanes[wim_MAX_LANES];
	wim_StreamHealth health_streams[wim_MAX_STREAMS];
	wim_SourceHealth health_sources[wim_MAX_SOURCES];
	wim_ChannelFault health_faults[wim_MAX_CHANNEL_FAULTS];
	_Atomic uint64_t n_vehicles, n_axles, n_health, n_failures;
	_Atomic int64_t last_fail_log_ns;
};

#define COPY_STR(dst, src) snprintf((dst), sizeof(dst), "%s", (src))

static int64_t mono_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * WIM_NS_PER_S + ts.tv_nsec;
}

/* A slow reader makes every write time out: log the first failure and then at most every 10 s,
 * with the running count, so that the journal is not flooded. */
static void count_failure(struct dds_sink *d, const char *what, dds_return_t rc)
{
	uint64_t n = atomic_fetch_add(&d->n_failures, 1) + 1;
	int64_t now = mono_ns(), last = atomic_load(&d->last_fail_log_ns);
	if (last && now - last < 10 * WIM_NS_PER_S)
		return;
	if (!atomic_compare_exchange_strong(&d->last_fail_log_ns, &last, now))
		return;
	log_warning("dds", "write %s: %s (%llu write failures so far)", what, dds_strretcode(rc),
		    (unsigned long long)n);
}

static dds_entity_t make_writer(struct dds_sink *d, const dds_topic_descriptor_t *desc, const char *suffix,
				dds_reliability_kind_t rel, dds_durability_kind_t dur, int32_t depth)
{
	char name[128];
	snprintf(name, sizeof(name), "%s%s", d->cfg.topic_prefix, suffix);
	dds_entity_t topic = dds_create_topic(d->participant, desc, name, NULL, NULL);
	if (topic < 0) {
		log_error("dds", "create topic %s: %s", name, dds_strretcode(topic));
		return topic;
	}
	dds_qos_t *qos = dds_create_qos();
	dds_qset_reliability(qos, rel, DDS_MSECS(WIMD_DDS_MAX_BLOCKING_MS));
	dds_qset_durability(qos, dur);
	dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, depth);
	/* what a late joiner gets of a transient-local writer is the durability service's history
	 * (keep-last 1 by default), not the writer's: make it the same */
	if (dur == DDS_DURABILITY_TRANSIENT_LOCAL)
		dds_qset_durability_service(qos, 0, DDS_HISTORY_KEEP_LAST, depth, DDS_LENGTH_UNLIMITED,
					    DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
	dds_entity_t w = dds_create_writer(d->participant, topic, qos, NULL);
	dds_delete_qos(qos);
	if (w < 0)
		log_error("dds", "create writer %s: %s", name, dds_strretcode(w));
	else
		log_info("dds", "writer %s ready (domain %d)", name, d->cfg.domain_id);
	return w;
}

static int dds_start(struct wimd_sink *s)
{
	struct dds_sink *d = s->priv;
	d->participant = dds_create_participant((dds_domainid_t)d->cfg.domain_id, NULL, NULL);
	if (d->participant < 0) {
		log_error("dds", "create participant on domain %d: %s (check CYCLONEDDS_URI)",
			  d->cfg.domain_id, dds_strretcode(d->participant));
		d->participant = 0;
		return -EIO;
	}
	int32_t depth = d->cfg.history_depth > 0 ? d->cfg.history_depth : 32;
	d->w_vehicle = make_writer(d, &wim_VehicleRecord_desc, "Vehicle", DDS_RELIABILITY_RELIABLE,
				   DDS_DURABILITY_TRANSIENT_LOCAL, depth);
	if (d->w_vehicle < 0)
		goto delete_participant;
	d->w_axle = make_writer(d, &wim_AxleEvent_desc, "AxleEvent", DDS_RELIABILITY_BEST_EFFORT,
				DDS_DURABILITY_VOLATILE, WIMD_DDS_AXLE_HISTORY);
	if (d->w_axle < 0)
		goto delete_participant;
	d->w_health = make_writer(d, &wim_StationHealth_desc, "Health", DDS_RELIABILITY_RELIABLE,
				  DDS_DURABILITY_TRANSIENT_LOCAL, 1);
	if (d->w_health < 0)
		goto delete_participant;
	return 0;

delete_participant:
	dds_delete(d->participant); /* deletes the topics and writers created so far */
	d->participant = d->w_vehicle = d->w_axle = d->w_health = 0;
	return -EIO;
}

static int dds_vehicle(struct wimd_sink *s, const struct wim_vehicle_record *r, const char *json,
		       const struct wim_snippet *snippets, int n_snippets)
{
	struct dds_sink *d = s->priv;
	if (!d->w_vehicle)
		return -ENOTCONN;
	int ret = wim_dds_vehicle_from_record(&d->vehicle, r);
	if (ret < 0) {
		count_failure(d, "vehicle (record does not fit the type)", DDS_RETCODE_BAD_PARAMETER);
		return ret;
	}
	dds_return_t rc = dds_write(d->w_vehicle, &d->vehicle.sample);
	if (rc != DDS_RETCODE_OK) {
		count_failure(d, "vehicle", rc);
		return rc == DDS_RETCODE_TIMEOUT ? -ETIMEDOUT : -EIO;
	}
	atomic_fetch_add(&d->n_vehicles, 1);
	return 0;
}

static int dds_axle(struct wimd_sink *s, const struct wim_axle_event *e)
{
	struct dds_sink *d = s->priv;
	if (!d->w_axle)
		return -ENOTCONN;
	wim_dds_axle_from_event(&d->axle, e);
	dds_return_t rc = dds_write(d->w_axle, &d->axle);
	if (rc != DDS_RETCODE_OK) {
		count_failure(d, "axle event", rc);
		return -EIO;
	}
	atomic_fetch_add(&d->n_axles, 1);
	return 0;
}

static void fill_health(struct dds_sink *d, const struct wimd_health *h)
{
	wim_StationHealth *o = &d->health;
	const struct wim_pipeline_health *p = &h->pipeline;
	o->schema_version = wim_SCHEMA_VERSION;
	COPY_STR(o->station, d->station);
	o->t_ns = h->t_ns;
	COPY_STR(o->state, h->state);
	o->vehicles = p->vehicles;
	o->axles = p->axles;
	o->records_archived = h->records_archived;
	o->records_published_dds = h->records_published_dds;
	o->records_published_mqtt = h->records_published_mqtt;
	o->records_dropped = h->records_dropped;
	o->archive_errors = h->archive_errors;
	o->archive_backlog = h->archive_backlog;
	o->mqtt_pending = h->mqtt_pending;
	o->mqtt_connected = h->mqtt_connected;
	o->dds_ok = h->dds_ok;
	o->unknown_stream_frames = p->unknown_stream_frames;

	uint32_t n = 0;
	for (int i = 0; i < p->n_lanes && n < wim_MAX_LANES; i++, n++) {
		const struct wim_lane_health *l = &p->lanes[i];
		uint32_t faulty = 0;
		for (int c = 0; c < p->n_channels && c < WIM_CFG_MAX_CHANNELS; c++)
			if (p->channels[c].lane == l->lane && p->channels[c].status != WIM_CH_OK)
				faulty++;
		d->health_lanes[n] = (wim_LaneHealth){
			.lane = l->lane,
			.in_event = l->in_event != 0,
			.gap_mm = l->gap_mm,
			.gap_ok = l->gap_ok != 0,
			.events = l->events,
			.axles = l->axles,
			.vehicles = l->vehicles,
			.flagged = l->flagged,
			.steer_drift_factor = l->steer_drift_factor,
			.channels_faulty = faulty,
			.zero_resets = l->zero_resets,
			.deconv_used = l->deconv_used,
			.deconv_refused = l->deconv_refused,
			.deconv_fit_ratio = l->deconv_fit_ratio,
		};
	}
	o->lanes._length = n;

	n = 0;
	for (int i = 0; i < p->n_streams && n < wim_MAX_STREAMS; i++, n++) {
		const struct wim_stream_health *st = &p->streams[i];
		d->health_streams[n] = (wim_StreamHealth){
			.stream_id = st->stream_id,
			.frames = st->frames,
			.seq_gaps = st->seq_gaps,
			.frames_lost = st->frames_lost,
			.duplicates = st->duplicates,
			.reordered = st->reordered,
			.clock_jumps = st->clock_jumps,
			.unsynced_frames = st->unsynced_frames,
			.overruns = st->overruns,
			.wrong_layout = st->wrong_layout,
			.last_t_ns = st->last_t_ns,
		};
	}
	o->streams._length = n;

	n = 0;
	for (int i = 0; i < h->n_sources && i < WIM_CFG_MAX_SOURCES && n < wim_MAX_SOURCES; i++, n++) {
		wim_SourceHealth *so = &d->health_sources[n];
		memset(so, 0, sizeof(*so));
		COPY_STR(so->name, h->sources[i].name);
		so->state = h->sources[i].state;
		so->frames = h->sources[i].frames;
		so->rejected = h->sources[i].rejected;
		so->dropped = h->sources[i].dropped;
		so->restarts = h->sources[i].restarts;
	}
	o->sources._length = n;

	n = 0;
	for (int c = 0; c < p->n_channels && c < WIM_CFG_MAX_CHANNELS && n < wim_MAX_CHANNEL_FAULTS; c++) {
		const struct wim_channel_health *ch = &p->channels[c];
		if (ch->status == WIM_CH_OK)
			continue;
		wim_ChannelFault *f = &d->health_faults[n++];
		memset(f, 0, sizeof(*f));
		COPY_STR(f->name, ch->name);
		f->lane = ch->lane;
		f->status = (int32_t)ch->status;
	}
	o->channel_faults._length = n;
	COPY_STR(o->alarm, h->alarm);
}

static int dds_health(struct wimd_sink *s, const struct wimd_health *h)
{
	struct dds_sink *d = s->priv;
	if (!d->w_health)
		return -ENOTCONN;
	fill_health(d, h);
	dds_return_t rc = dds_write(d->w_health, &d->health);
	if (rc != DDS_RETCODE_OK) {
		count_failure(d, "health", rc);
		return -EIO;
	}
	atomic_fetch_add(&d->n_health, 1);
	return 0;
}

static void dds_stop(struct wimd_sink *s)
{
	struct dds_sink *d = s->priv;
	if (!d->participant)
		return;
	/* give matched reliable readers a moment to acknowledge the last samples */
	if (d->w_vehicle > 0)
		(void)dds_wait_for_acks(d->w_vehicle, DDS_MSECS(500));
	if (d->w_health > 0)
		(void)dds_wait_for_acks(d->w_health, DDS_MSECS(200));
	dds_delete(d->participant);
	d->participant = d->w_vehicle = d->w_axle = d->w_health = 0;
	log_info("dds", "stopped: %llu vehicles, %llu axle events, %llu health samples, %llu write failures",
		 (unsigned long long)atomic_load(&d->n_vehicles),
		 (unsigned long long)atomic_load(&d->n_axles), (unsigned long long)atomic_load(&d->n_health),
		 (unsigned long long)atomic_load(&d->n_failures));
}

static void dds_destroy(struct wimd_sink *s)
{
	if (!s)
		return;
	struct dds_sink *d = s->priv;
	if (d->participant)
		dds_delete(d->participant);
	free(d);
}

static const struct wimd_sink_ops dds_ops = {
	.name = "dds",
	.start = dds_start,
	.vehicle = dds_vehicle,
	.axle = dds_axle,
	.health = dds_health,
	.stop = dds_stop,
	.destroy = dds_destroy,
};

static uint32_t matched(dds_entity_t w)
{
	dds_publication_matched_status_t st;
	if (w <= 0 || dds_get_publication_matched_status(w, &st) != DDS_RETCODE_OK)
		return 0;
	return st.current_count;
}

void wimd_sink_dds_get_stats(struct wimd_sink *s, struct wimd_dds_stats *ret)
{
	struct dds_sink *d = s->priv;
	*ret = (struct wimd_dds_stats){
		.vehicles = atomic_load(&d->n_vehicles),
		.axles = atomic_load(&d->n_axles),
		.health = atomic_load(&d->n_health),
		.write_failures = atomic_load(&d->n_failures),
		.vehicle_readers = matched(d->w_vehicle),
		.axle_readers = matched(d->w_axle),
		.health_readers = matched(d->w_health),
	};
}

int wimd_sink_dds_create(const struct wim_config *cfg, struct wimd_sink **ret)
{
	if (cfg->dds.domain_id < 0 || cfg->dds.domain_id > 232)
		return -EINVAL; /* DDSI port mapping allows domains 0..232 */
	struct dds_sink *d = calloc(1, sizeof(*d));
	if (!d)
		return -ENOMEM;
	d->cfg = cfg->dds;
	if (!d->cfg.topic_prefix[0])
		COPY_STR(d->cfg.topic_prefix, "wim_");
	COPY_STR(d->station, cfg->station.id);
	wim_dds_vehicle_init(&d->vehicle);
	d->health.lanes =
		(dds_sequence_wim_LaneHealth){ ._maximum = wim_MAX_LANES, ._buffer = d->health_lanes };
	d->health.streams =
		(dds_sequence_wim_StreamHealth){ ._maximum = wim_MAX_STREAMS, ._buffer = d->health_streams };
	d->health.sources =
		(dds_sequence_wim_SourceHealth){ ._maximum = wim_MAX_SOURCES, ._buffer = d->health_sources };
	d->health.channel_faults = (dds_sequence_wim_ChannelFault){ ._maximum = wim_MAX_CHANNEL_FAULTS,
								    ._buffer = d->health_faults };
	d->base = (struct wimd_sink){ .ops = &dds_ops, .cfg = cfg, .priv = d };
	*ret = &d->base;
	return 0;
}
