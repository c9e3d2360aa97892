/* outputs.h: the daemon's outputs as one object: the SQLite archive first, and the publishers
 * (DDS, MQTT) fed from the archive's committed callback, so a record is committed before it
 * is published. The processing thread hands over records, axle events and health; the main
 * thread opens and closes. */
#ifndef WIMD_OUTPUTS_H
#define WIMD_OUTPUTS_H

#include <stdbool.h>
#include <stdint.h>

#include "sink.h"
#include "wim/config.h"
#include "wim/record.h"

struct wimd_outputs;

/* Open the archive and the DDS writer (both required for READY) and start MQTT if
 * configured (a broker that is down does not fail this). -errno with a sentence in err. */
int wimd_outputs_open(const struct wim_config *cfg, const char *config_text, struct wimd_outputs **ret,
		      char *err, size_t errlen);
/* From the processing thread; never block, except can_wait (every input can wait: a replay),
 * which waits for the archive rather than outrun it. */
void wimd_outputs_vehicle(struct wimd_outputs *o, const struct wim_vehicle_record *r,
			  const struct wim_snippet *sn, int n_sn, bool can_wait);
void wimd_outputs_axle(struct wimd_outputs *o, const struct wim_axle_event *e);
/* Fill the outputs' counters into h, then hand h to every sink. */
void wimd_outputs_health(struct wimd_outputs *o, struct wimd_health *h);
/* Main thread, every tick: work the publishers asked for (refilling MQTT from the outbox). */
void wimd_outputs_tick(struct wimd_outputs *o);
/* Main thread, at each watchdog pet: false if the archive's writer has work but committed
 * nothing since the previous call. */
bool wimd_outputs_progress(struct wimd_outputs *o);
/* Counters only (for STATUS=). */
void wimd_outputs_fill(struct wimd_outputs *o, struct wimd_health *h);
/* Something happened to a source (stalled, restarted, reconnected): archived as an event. */
void wimd_outputs_source_event(struct wimd_outputs *o, const char *source, const char *event,
			       const char *detail);
/* A reloaded configuration: the archive keeps its history. */
void wimd_outputs_config_changed(struct wimd_outputs *o, const struct wim_config *cfg,
				 const char *config_text);
/* Drain and close the archive (its last commits are still published), then the publishers. */
void wimd_outputs_close(struct wimd_outputs *o);

#endif
