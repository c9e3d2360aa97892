/* process.h: the processing thread: it drains the sources' queues into the correction stage
 * (one pipeline for all lanes), hands records and axle events to the outputs and publishes a
 * health snapshot every status interval. The main thread controls it with swap and stop,
 * which return when the thread has done them. */
#ifndef WIMD_PROCESS_H
#define WIMD_PROCESS_H

#include <stdatomic.h>
#include <stdint.h>

#include "outputs.h"
#include "sink.h"
#include "source.h"
#include "wim/config.h"
#include "wim/pipeline.h"

struct wimd_process;

/* cfg (and its pipeline) stays in use until a swap replaces it. */
int wimd_process_create(const struct wim_config *cfg, struct wimd_outputs *out, struct wimd_process **ret,
			struct wim_diag *diag);
int wimd_process_start(struct wimd_process *p, struct wimd_source **sources, int n_sources);
/* Make a pipeline for cfg with the processing thread's callbacks (validation for a reload). */
int wimd_process_new_pipeline(struct wimd_process *p, const struct wim_config *cfg, struct wim_pipeline **ret,
			      struct wim_diag *diag);
/* Flush the running pipeline into the outputs and continue with pipe/cfg and these sources
 * (the old sources, if replaced, must be stopped already: their queues are drained first).
 * Takes ownership of pipe; returns the configuration that is no longer used. */
const struct wim_config *wimd_process_swap(struct wimd_process *p, struct wim_pipeline *pipe,
					   const struct wim_config *cfg, struct wimd_source **sources,
					   int n_sources);
/* Drain every queue (sources stopped first), flush the pipeline, end the thread. */
void wimd_process_stop(struct wimd_process *p);
void wimd_process_free(struct wimd_process *p);

/* Latest health snapshot (made every status interval and after a swap). */
void wimd_process_health(struct wimd_process *p, struct wimd_health *ret);
/* The daemon's state for the health reports ("running", "reloading", "stopping"). */
void wimd_process_set_state(struct wimd_process *p, const char *state);
uint64_t wimd_process_heartbeat(struct wimd_process *p);
/* Vehicles out of the correction stage since start (any thread). */
uint64_t wimd_process_vehicles(struct wimd_process *p);

#endif
