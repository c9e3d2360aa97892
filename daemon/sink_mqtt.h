/* sink_mqtt.h: the MQTT publisher (libmosquitto, docs/interfaces.md): vehicle records as JSON
 * on <prefix>/<station>/<lane>/vehicle with QoS 1, a retained <prefix>/<station>/status and an
 * "offline" will. Its own thread connects, reconnects with exponential back-off and republishes
 * every record not acknowledged yet (at least once: subscribers drop duplicates by record_id).
 * Publishing only enqueues; memory is bounded and every record pushed out is counted. */
#ifndef WIMD_SINK_MQTT_H
#define WIMD_SINK_MQTT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "sink.h"

#define WIMD_MQTT_DEFAULT_MAX_PENDING 1024
#define WIMD_MQTT_FLUSH_S 2.0 /* stop: longest wait for the last acknowledgements */
#define WIMD_MQTT_CONNACK_TIMEOUT_S 10.0 /* a connection attempt without CONNACK is abandoned */
#define WIMD_MQTT_SYSTEM_CA_PATH "/etc/ssl/certs" /* TLS without ca_file */

/* How the owner (the daemon core) keeps the archive's outbox in step. Both hooks run on the MQTT
 * thread and must not block (mark a row, or wake the core's thread). ctx is passed back. */
struct wimd_mqtt_hooks {
	void *ctx;
	/* The broker acknowledged record_id: mark it published in the outbox. */
	void (*acked)(void *ctx, const char *record_id);
	/* Records were pushed out of memory (or refused by wimd_sink_mqtt_requeue) and there is
	 * room again for `room` of them: requeue unacknowledged records from the outbox, oldest
	 * first, with wimd_sink_mqtt_requeue (from any thread), and when the outbox holds none
	 * that is not in memory any more call wimd_sink_mqtt_refill_done(s, generation). Asked
	 * again every few seconds while the overflow lasts. */
	void (*need_refill)(void *ctx, size_t room, uint64_t generation);
};

struct wimd_mqtt_stats {
	uint64_t published; /* PUBLISH of a record sent (republications included) */
	uint64_t republished; /* of those, sent again after a lost connection */
	uint64_t acknowledged; /* records acknowledged by the broker */
	uint64_t pending; /* records in memory not acknowledged yet */
	uint64_t dropped_from_memory; /* pushed out when memory was full (still in the outbox) */
	uint64_t reconnects; /* successful connections after the first one */
	uint64_t connect_failures; /* attempts refused, failed or timed out */
	bool connected;
	bool overflow; /* some unacknowledged records are only in the outbox */
};

/* Copies what it needs from cfg (mqtt, station, daemon.status_interval_s); max_pending bounds
 * the records held in memory (0: WIMD_MQTT_DEFAULT_MAX_PENDING); hooks may be NULL. The thread
 * starts with ops->start. -EINVAL if the station id cannot be a topic level. */
int wimd_sink_mqtt_create(const struct wim_config *cfg, size_t max_pending,
			  const struct wimd_mqtt_hooks *hooks, struct wimd_sink **ret);
/* Queue a record again (from the outbox, after an overflow or at start-up): -EEXIST if it is
 * in memory already, -ENOSPC if memory is full (then need_refill will ask again later). */
int wimd_sink_mqtt_requeue(struct wimd_sink *s, const char *record_id, int lane, const char *json);
void wimd_sink_mqtt_refill_done(struct wimd_sink *s, uint64_t generation);
void wimd_sink_mqtt_get_stats(struct wimd_sink *s, struct wimd_mqtt_stats *ret);

#endif
