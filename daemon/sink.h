/* sink.h: the output plug-in family: the SQLite archive, DDS and MQTT. A sink is driven by the
 * thread that owns it and must not block its caller for long; a slow or absent peer costs
 * memory only up to the sink's own bound and every drop is counted. One small vtable; one
 * file per sink (archive.c, sink_dds.c, sink_mqtt.c). */
#ifndef WIMD_SINK_H
#define WIMD_SINK_H

#include <stdbool.h>
#include <stdint.h>

#include "wim/config.h"
#include "wim/pipeline.h"
#include "wim/record.h"

/* What the daemon reports about itself (DDS health topic, MQTT status, archive health rows). */
struct wimd_health {
	int64_t t_ns;
	char state[16]; /* "starting", "running", "degraded", "stopping" */
	struct wim_pipeline_health pipeline;
	uint64_t records_archived, records_published_dds, records_published_mqtt;
	uint64_t records_dropped; /* anywhere: alarm */
	uint64_t archive_errors, archive_backlog;
	uint64_t mqtt_pending; /* not yet acknowledged by the broker */
	bool mqtt_connected, dds_ok;
	int n_sources;
	struct {
		char name[32];
		int state;
		uint64_t frames, rejected, dropped, restarts;
	} sources[WIM_CFG_MAX_SOURCES];
	char alarm[128]; /* first active alarm, "" if none */
};

struct wimd_sink;

struct wimd_sink_ops {
	const char *name;
	int (*start)(struct wimd_sink *s);
	/* a vehicle committed to the archive (for publishers) or to archive (for the archive);
	 * json is the record's JSON (wim_record_to_json) */
	int (*vehicle)(struct wimd_sink *s, const struct wim_vehicle_record *r, const char *json,
		       const struct wim_snippet *snippets, int n_snippets);
	int (*axle)(struct wimd_sink *s, const struct wim_axle_event *e);
	int (*health)(struct wimd_sink *s, const struct wimd_health *h);
	void (*stop)(struct wimd_sink *s); /* flush what can be flushed, then stop */
	void (*destroy)(struct wimd_sink *s);
};

struct wimd_sink {
	const struct wimd_sink_ops *ops;
	const struct wim_config *cfg;
	void *priv;
};

#endif
