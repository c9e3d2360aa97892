/* source_common.h: what the source implementations share (private to daemon/source*.c): the
 * per-kind constructors, the thread start/stop that every kind uses, the delivery of a frame
 * into the source's queue (drop and count, or wait for room when the input can wait), and
 * interruptible sleeps that keep the heartbeat going. */
#ifndef WIMD_SOURCE_COMMON_H
#define WIMD_SOURCE_COMMON_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "source.h"

/* Largest frame a source queues: a UDP datagram cannot be larger, and byte-stream sources
 * count larger frames as rejected (a DAQ sends frames of tens of milliseconds, a few kB). */
#define WIMD_SLOT_MAX 65536
#define WIMD_QUEUE_DEFAULT 256
/* Longest time a source thread waits without advancing its heartbeat. */
#define WIMD_BEAT_NS (200 * INT64_C(1000000))

int wimd_source_udp_init(struct wimd_source *s);
int wimd_source_tcp_init(struct wimd_source *s);
int wimd_source_file_init(struct wimd_source *s);
int wimd_source_sim_init(struct wimd_source *s);

int64_t wimd_mono_ns(void);
int64_t wimd_real_ns(void);

/* Allocate the queue (depth from the configuration, rounded up to a power of two). */
int wimd_source_queue_init(struct wimd_source *s, size_t slot_size);
/* Run fn(s) in the source's thread; stop asks it to end and joins. */
int wimd_source_thread_start(struct wimd_source *s, void *(*fn)(void *));
void wimd_source_thread_stop(struct wimd_source *s);

static inline void wimd_source_beat(struct wimd_source *s)
{
	atomic_fetch_add_explicit(&s->stats.heartbeat, 1, memory_order_relaxed);
}

static inline bool wimd_source_stopping(struct wimd_source *s)
{
	return atomic_load_explicit(&s->stop, memory_order_relaxed);
}

/* A slot for the next frame. Live inputs (wait false) get NULL when the queue is full: the
 * caller drops the frame and counts it (wimd_source_dropped). Inputs that lose nothing by
 * waiting (a file, the simulator at full speed) wait for room; NULL then means stop. */
void *wimd_source_reserve(struct wimd_source *s, bool wait);
/* Publish the reserved slot: len bytes of one whole validated frame, stamped with the time it
 * was received (CLOCK_REALTIME ns; wimd_source_commit stamps it now): the processing thread
 * reports it with every vehicle the frame completes (latency, docs/performance.md). */
void wimd_source_commit(struct wimd_source *s, size_t len);
void wimd_source_commit_at(struct wimd_source *s, size_t len, int64_t rx_ns);
void wimd_source_dropped(struct wimd_source *s);
/* Copy a frame in (reserve + copy + commit); -ENOSPC when dropped, -E2BIG if too large,
 * -ECANCELED if stopping while waiting. */
int wimd_source_deliver(struct wimd_source *s, const void *frame, size_t len, bool wait);

/* Sleep until the monotonic time, in heartbeat-sized steps; returns true if asked to stop.
 * alive: also refresh last_frame_mono_ns, for sources that are idle by design (pacing). */
bool wimd_source_sleep_until(struct wimd_source *s, int64_t mono_ns, bool alive);

#endif
