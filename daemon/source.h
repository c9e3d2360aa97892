/* source.h: the acquisition plug-in family: UDP, TCP (client with reconnect), capture file,
 * built-in simulator. Each source runs its own thread, turns bytes into validated frames and
 * pushes them into its own queue to the processing thread; it never blocks on anything
 * downstream. One small vtable; one file per source kind (source_udp.c, ...). */
#ifndef WIMD_SOURCE_H
#define WIMD_SOURCE_H

#include <pthread.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>

#include "queue.h"
#include "wim/capture.h"
#include "wim/config.h"

struct wimd_source;

struct wimd_source_ops {
	const char *kind;
	int (*start)(struct wimd_source *s); /* create the thread */
	void (*stop)(struct wimd_source *s); /* ask to stop and join */
	void (*destroy)(struct wimd_source *s);
};

/* Counters a source keeps (read by the main thread for health and STATUS=). */
struct wimd_source_stats {
	_Atomic uint64_t frames; /* pushed */
	_Atomic uint64_t bytes;
	_Atomic uint64_t dropped_full; /* queue full */
	_Atomic uint64_t rejected; /* bad frames (splitter counters or datagram decode errors) */
	_Atomic uint64_t denied; /* datagrams from addresses not allowed */
	_Atomic uint64_t restarts; /* reconnects or restarts after a stall */
	_Atomic int64_t last_frame_mono_ns;
	_Atomic uint64_t heartbeat; /* advanced by the thread's loop: watchdog */
	_Atomic int state; /* enum wimd_source_state */
	_Atomic int finished; /* file source at its end (not looping) */
};

enum wimd_source_state {
	WIMD_SRC_STARTING = 0,
	WIMD_SRC_RUNNING,
	WIMD_SRC_STALLED,
	WIMD_SRC_RECONNECTING,
	WIMD_SRC_DONE
};

struct wimd_source {
	const struct wimd_source_ops *ops;
	struct wim_source_cfg cfg;
	struct wimd_queue queue; /* frames (whole encoded frames, CRC-checked) */
	struct wimd_source_stats stats;
	struct wim_stream_counters splitter; /* copied by the thread */
	pthread_t thread;
	atomic_bool stop;
	void *priv;
};

/* Create the source of cfg->kind (does not start it). */
int wimd_source_create(const struct wim_source_cfg *cfg, struct wimd_source **ret);
const char *wimd_source_state_str(int state);

#endif
