/* source.c: the source factory and what every source kind shares: its queue, its thread,
 * delivering frames without ever blocking a live input, and sleeps that keep the heartbeat
 * (the watchdog's proof of progress) going. */
#include "source.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "log.h"
#include "source_common.h"

int64_t wimd_mono_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * WIM_NS_PER_S + ts.tv_nsec;
}

int64_t wimd_real_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_REALTIME, &ts);
	return (int64_t)ts.tv_sec * WIM_NS_PER_S + ts.tv_nsec;
}

const char *wimd_source_state_str(int state)
{
	switch (state) {
	case WIMD_SRC_STARTING:
		return "starting";
	case WIMD_SRC_RUNNING:
		return "running";
	case WIMD_SRC_STALLED:
		return "stalled";
	case WIMD_SRC_RECONNECTING:
		return "reconnecting";
	case WIMD_SRC_DONE:
		return "done";
	}
	return "?";
}

int wimd_source_create(const struct wim_source_cfg *cfg, struct wimd_source **ret)
{
	struct wimd_source *s = calloc(1, sizeof(*s));
	if (!s)
		return -ENOMEM;
	s->cfg = *cfg;
	atomic_init(&s->stop, false);
	atomic_store(&s->stats.last_frame_mono_ns, wimd_mono_ns());
	int e;
	switch (cfg->kind) {
	case WIM_SRC_UDP:
		e = wimd_source_udp_init(s);
		break;
	case WIM_SRC_TCP:
		e = wimd_source_tcp_init(s);
		break;
	case WIM_SRC_FILE:
		e = wimd_source_file_init(s);
		break;
	case WIM_SRC_SIM:
		e = wimd_source_sim_init(s);
		break;
	default:
		e = -EINVAL;
	}
	if (e) {
		free(s);
		return e;
	}
	*ret = s;
	return 0;
}

int wimd_source_queue_init(struct wimd_source *s, size_t slot_size)
{
	size_t want = s->cfg.queue_frames > 0 ? (size_t)s->cfg.queue_frames : WIMD_QUEUE_DEFAULT;
	size_t n = 2;
	while (n < want)
		n <<= 1;
	return wimd_queue_init(&s->queue, n, slot_size, 1);
}

int wimd_source_thread_start(struct wimd_source *s, void *(*fn)(void *))
{
	atomic_store(&s->stop, false);
	/* a restarted source stays "stalled" (an alarm) until a frame comes */
	if (atomic_load(&s->stats.state) != WIMD_SRC_STALLED)
		atomic_store(&s->stats.state, WIMD_SRC_STARTING);
	/* a fresh thread gets a full stall period before it is judged */
	atomic_store(&s->stats.last_frame_mono_ns, wimd_mono_ns());
	int e = pthread_create(&s->thread, NULL, fn, s);
	if (e)
		return -e;
	/* thread names are 15 bytes at most: a cut name is fine */
	char name[16] = "src-";
	memcpy(name + 4, s->cfg.name, sizeof(name) - 5);
	name[sizeof(name) - 1] = '\0';
	pthread_setname_np(s->thread, name);
	return 0;
}

void wimd_source_thread_stop(struct wimd_source *s)
{
	atomic_store(&s->stop, true);
	pthread_join(s->thread, NULL);
}

void *wimd_source_reserve(struct wimd_source *s, bool wait)
{
	for (;;) {
		void *slot = wimd_queue_reserve(&s->queue);
		if (slot || !wait)
			return slot;
		/* back-pressure from a source that loses nothing by waiting: not a stall */
		if (wimd_source_sleep_until(s, wimd_mono_ns() + 1000000, true))
			return NULL;
	}
}

void wimd_source_commit(struct wimd_source *s, size_t len)
{
	wimd_source_commit_at(s, len, wimd_real_ns());
}

void wimd_source_commit_at(struct wimd_source *s, size_t len, int64_t rx_ns)
{
	wimd_queue_commit_at(&s->queue, len, rx_ns);
	atomic_fetch_add_explicit(&s->stats.frames, 1, memory_order_relaxed);
	atomic_fetch_add_explicit(&s->stats.bytes, len, memory_order_relaxed);
	atomic_store_explicit(&s->stats.last_frame_mono_ns, wimd_mono_ns(), memory_order_relaxed);
	if (atomic_load_explicit(&s->stats.state, memory_order_relaxed) != WIMD_SRC_RUNNING)
		atomic_store(&s->stats.state, WIMD_SRC_RUNNING);
}

void wimd_source_dropped(struct wimd_source *s)
{
	atomic_fetch_add_explicit(&s->queue.dropped, 1, memory_order_relaxed);
	atomic_fetch_add_explicit(&s->stats.dropped_full, 1, memory_order_relaxed);
	/* the input is alive even if the consumer is not keeping up */
	atomic_store_explicit(&s->stats.last_frame_mono_ns, wimd_mono_ns(), memory_order_relaxed);
}

int wimd_source_deliver(struct wimd_source *s, const void *frame, size_t len, bool wait)
{
	if (len > s->queue.slot_size) {
		atomic_fetch_add_explicit(&s->stats.rejected, 1, memory_order_relaxed);
		return -E2BIG;
	}
	void *slot = wimd_source_reserve(s, wait);
	if (!slot) {
		if (wait)
			return -ECANCELED;
		wimd_source_dropped(s);
		return -ENOSPC;
	}
	memcpy(slot, frame, len);
	wimd_source_commit(s, len);
	return 0;
}

bool wimd_source_sleep_until(struct wimd_source *s, int64_t mono_ns, bool alive)
{
	for (;;) {
		wimd_source_beat(s);
		if (alive)
			atomic_store_explicit(&s->stats.last_frame_mono_ns, wimd_mono_ns(),
					      memory_order_relaxed);
		if (wimd_source_stopping(s))
			return true;
		int64_t now = wimd_mono_ns();
		if (now >= mono_ns)
			return false;
		int64_t step = mono_ns - now < WIMD_BEAT_NS ? mono_ns - now : WIMD_BEAT_NS;
		struct timespec ts = { .tv_sec = step / WIM_NS_PER_S, .tv_nsec = step % WIM_NS_PER_S };
		nanosleep(&ts, NULL);
	}
}
