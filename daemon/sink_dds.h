/* sink_dds.h: the DDS publisher (Cyclone DDS): one participant, the Vehicle, AxleEvent and
 * Health topics of idl/wim.idl with the QoS documented in docs/interfaces.md. Writes never
 * block the caller for more than a few milliseconds; a write that fails is counted, not retried. */
#ifndef WIMD_SINK_DDS_H
#define WIMD_SINK_DDS_H

#include <stdint.h>

#include "sink.h"

/* Longest a write may block on a reliable writer whose readers do not acknowledge. */
#define WIMD_DDS_MAX_BLOCKING_MS 10
/* History of the best-effort axle-event writer, per lane. */
#define WIMD_DDS_AXLE_HISTORY 16

struct wimd_dds_stats {
	uint64_t vehicles, axles, health; /* samples written */
	uint64_t write_failures; /* timeouts (slow readers) and errors */
	uint32_t vehicle_readers, axle_readers, health_readers; /* matched right now */
};

/* Copies what it needs from cfg (dds, station); the entities are created by ops->start. */
int wimd_sink_dds_create(const struct wim_config *cfg, struct wimd_sink **ret);
void wimd_sink_dds_get_stats(struct wimd_sink *s, struct wimd_dds_stats *ret);

#endif
