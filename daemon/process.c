/* process.c: the processing thread. It sleeps on the sources' eventfds, a control eventfd
 * and a status timer; on every wake-up it drains all queues into the pipeline (frames were
 * validated by the sources, the pipeline counts sequence and clock problems), so the
 * pipeline's callbacks run here and hand records to the archive and axle events to DDS.
 * When the input ends (every source finished, or live ones silent for their stall time) the
 * pipeline is flushed so the last vehicles do not wait for data that may never come. */
#include "process.h"

#include <errno.h>
#include <inttypes.h>
#include <pthread.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include "log.h"
#include "source_common.h"

#define POP_BATCH 64 /* frames per source per round: fairness between sources */

enum cmd { CMD_NONE = 0, CMD_SWAP, CMD_STOP };

struct wimd_process {
	pthread_t thread;
	bool started;
	int epfd, ctl_fd, timer_fd;
	struct wimd_outputs *out;
	/* owned by the thread while it runs */
	const struct wim_config *cfg;
	struct wim_pipeline *pipe;
	int n_sources;
	struct wimd_source *sources[WIM_CFG_MAX_SOURCES];
	int64_t last_pop_ns[WIM_CFG_MAX_SOURCES];
	uint64_t dropped_seen[WIM_CFG_MAX_SOURCES];
	bool pushed_since_flush;
	bool can_wait; /* every source is a replay (file, simulator at full speed) */
	uint64_t frames, push_errors, decode_errors;
	/* the frame being pushed: the vehicles it completes report it (latency trace) */
	int64_t frame_rx_ns, frame_end_t_ns;
	uint32_t frame_stream;
	/* since start: a pipeline counts only its own, and reloads and flushes replace it */
	_Atomic uint64_t vehicles, axles;
	_Atomic uint64_t heartbeat;
	_Atomic(const char *) state;
	/* control from the main thread */
	pthread_mutex_t mu;
	pthread_cond_t cv;
	enum cmd cmd;
	bool cmd_done;
	struct wim_pipeline *new_pipe;
	const struct wim_config *new_cfg, *old_cfg;
	int new_n;
	struct wimd_source *new_sources[WIM_CFG_MAX_SOURCES];
	struct wimd_health snap; /* under mu */
	/* each channel's status and bad-sample count at the last health report (for the log) */
	enum wim_channel_status ch_status_seen[WIM_CFG_MAX_CHANNELS];
	uint64_t ch_bad_seen[WIM_CFG_MAX_CHANNELS];
	/* counters at the last report: alarms are raised on what they added since */
	uint64_t refused_seen[WIM_MAX_STREAMS], zero_resets_seen[WIM_MAX_LANES];
	uint64_t records_dropped_seen, archive_errors_seen;
};

static void on_vehicle(void *ctx, const struct wim_vehicle_record *r, const struct wim_snippet *sn, int n)
{
	struct wimd_process *p = ctx;
	p->vehicles++;
	/* the latency trace (debug): which frame's arrival made this record possible, in data time
	 * and when it was received (0 when a flush closed the vehicle) */
	log_debug("proc",
		  "trace: record=%s lane=%d last_axle_t_ns=%" PRId64 " frame_stream=%" PRIu32
		  " frame_end_t_ns=%" PRId64 " frame_rx_ns=%" PRId64 " emit_ns=%" PRId64,
		  r->record_id, r->lane, r->n_axles > 0 ? r->axles[r->n_axles - 1].t_ns : r->t_ns,
		  p->frame_stream, p->frame_end_t_ns, p->frame_rx_ns, wimd_real_ns());
	wimd_outputs_vehicle(p->out, r, sn, n, p->can_wait);
}

static void on_axle(void *ctx, const struct wim_axle_event *e)
{
	struct wimd_process *p = ctx;
	p->axles++;
	wimd_outputs_axle(p->out, e);
}

int wimd_process_new_pipeline(struct wimd_process *p, const struct wim_config *cfg, struct wim_pipeline **ret,
			      struct wim_diag *diag)
{
	const struct wim_pipeline_sink sink = { .ctx = p, .vehicle = on_vehicle, .axle = on_axle };
	return wim_pipeline_create(cfg, &sink, ret, diag);
}

static int arm_timer(int fd, double interval_s)
{
	if (!(interval_s > 0))
		interval_s = 10;
	int64_t ns = (int64_t)(interval_s * 1e9);
	struct itimerspec its = {
		.it_interval = { .tv_sec = ns / WIM_NS_PER_S, .tv_nsec = ns % WIM_NS_PER_S },
		.it_value = { .tv_sec = ns / WIM_NS_PER_S, .tv_nsec = ns % WIM_NS_PER_S },
	};
	return timerfd_settime(fd, 0, &its, NULL) < 0 ? -errno : 0;
}

int wimd_process_create(const struct wim_config *cfg, struct wimd_outputs *out, struct wimd_process **ret,
			struct wim_diag *diag)
{
	struct wimd_process *p = calloc(1, sizeof(*p));
	if (!p)
		return -ENOMEM;
	p->out = out;
	p->cfg = cfg;
	p->epfd = p->ctl_fd = p->timer_fd = -1;
	atomic_init(&p->heartbeat, 0);
	atomic_init(&p->vehicles, 0);
	atomic_init(&p->axles, 0);
	atomic_init(&p->state, "starting");
	pthread_mutex_init(&p->mu, NULL);
	pthread_cond_init(&p->cv, NULL);
	int e = wimd_process_new_pipeline(p, cfg, &p->pipe, diag);
	if (e)
		goto free_p;
	e = -errno;
	p->epfd = epoll_create1(EPOLL_CLOEXEC);
	p->ctl_fd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
	p->timer_fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
	if (p->epfd < 0 || p->ctl_fd < 0 || p->timer_fd < 0) {
		e = -errno;
		goto close_fds;
	}
	if ((e = arm_timer(p->timer_fd, cfg->daemon.status_interval_s)))
		goto close_fds;
	struct epoll_event ev = { .events = EPOLLIN, .data.fd = p->ctl_fd };
	epoll_ctl(p->epfd, EPOLL_CTL_ADD, p->ctl_fd, &ev);
	ev.data.fd = p->timer_fd;
	epoll_ctl(p->epfd, EPOLL_CTL_ADD, p->timer_fd, &ev);
	*ret = p;
	return 0;

close_fds:
	if (p->epfd >= 0)
		close(p->epfd);
	if (p->ctl_fd >= 0)
		close(p->ctl_fd);
	if (p->timer_fd >= 0)
		close(p->timer_fd);
	wim_pipeline_free(p->pipe);
free_p:
	pthread_mutex_destroy(&p->mu);
	pthread_cond_destroy(&p->cv);
	free(p);
	return e;
}

static void watch_sources(struct wimd_process *p, int op)
{
	for (int i = 0; i < p->n_sources; i++) {
		struct epoll_event ev = { .events = EPOLLIN, .data.fd = p->sources[i]->queue.efd };
		epoll_ctl(p->epfd, op, p->sources[i]->queue.efd, &ev);
	}
}

static void set_sources(struct wimd_process *p, struct wimd_source **sources, int n)
{
	watch_sources(p, EPOLL_CTL_DEL);
	p->n_sources = n;
	int64_t now = wimd_mono_ns();
	p->can_wait = n > 0;
	for (int i = 0; i < n; i++) {
		const struct wim_source_cfg *c = &sources[i]->cfg;
		if (!(c->kind == WIM_SRC_FILE || (c->kind == WIM_SRC_SIM && c->rate <= 0)))
			p->can_wait = false;
		p->sources[i] = sources[i];
		p->last_pop_ns[i] = now;
		p->dropped_seen[i] = atomic_load(&sources[i]->stats.dropped_full);
	}
	watch_sources(p, EPOLL_CTL_ADD);
}

/* Pop up to max frames of one source into the pipeline; returns how many. */
static int drain_source(struct wimd_process *p, int i, int max)
{
	struct wimd_source *s = p->sources[i];
	int n = 0;
	const void *item;
	size_t len;
	while (n < max && (item = wimd_queue_peek(&s->queue, &len))) {
		struct wim_frame_view v;
		if (wim_frame_decode(item, len, &v, NULL) == WIM_DECODE_OK) {
			p->frame_rx_ns = wimd_queue_stamp(&s->queue);
			p->frame_stream = v.h.stream_id;
			p->frame_end_t_ns = v.h.type == WIM_FRAME_SAMPLES && v.h.sample_rate_hz
						    ? wim_frame_sample_t_ns(&v.h, v.h.samples_per_channel)
						    : v.h.t0_ns;
			int e = wim_pipeline_push(p->pipe, &v);
			p->frame_rx_ns = p->frame_end_t_ns = 0;
			p->frame_stream = 0;
			if (e && p->push_errors++ == 0)
				log_warning("proc", "pipeline rejected a frame of stream %" PRIu32 ": %s",
					    v.h.stream_id, wim_strerror(e));
			p->frames++;
			p->pushed_since_flush = true;
		} else {
			p->decode_errors++; /* cannot happen: sources queue validated frames */
		}
		wimd_queue_release(&s->queue);
		n++;
	}
	if (n)
		p->last_pop_ns[i] = wimd_mono_ns();
	return n;
}

/* Everything that is queued now, round robin; until_empty also waits out stopped sources. */
static void drain_all(struct wimd_process *p)
{
	for (;;) {
		atomic_fetch_add_explicit(&p->heartbeat, 1, memory_order_relaxed);
		int got = 0;
		for (int i = 0; i < p->n_sources; i++) {
			wimd_queue_drain_event(&p->sources[i]->queue);
			got += drain_source(p, i, POP_BATCH);
		}
		if (!got)
			return;
	}
}

static void flush_pipeline(struct wimd_process *p)
{
	int e = wim_pipeline_flush(p->pipe);
	if (e)
		log_warning("proc", "pipeline flush: %s", wim_strerror(e));
	p->pushed_since_flush = false;
}

/* The input has ended for now: no source can bring the data that would close the last
 * vehicles, so close them; a fresh pipeline takes whatever comes later. */
static void check_idle(struct wimd_process *p)
{
	if (!p->pushed_since_flush || p->n_sources == 0)
		return;
	int64_t now = wimd_mono_ns();
	for (int i = 0; i < p->n_sources; i++) {
		struct wimd_source *s = p->sources[i];
		if (atomic_load(&s->stats.finished) && wimd_queue_depth(&s->queue) == 0)
			continue;
		bool live = s->cfg.kind == WIM_SRC_UDP || s->cfg.kind == WIM_SRC_TCP;
		if (live && s->cfg.stall_s > 0 && now - p->last_pop_ns[i] > (int64_t)(s->cfg.stall_s * 1e9) &&
		    wimd_queue_depth(&s->queue) == 0)
			continue;
		return;
	}
	log_notice("proc", "end of input (every source finished or silent): flushing the pipeline");
	flush_pipeline(p);
	struct wim_pipeline *fresh;
	struct wim_diag diag = { 0 };
	if (wimd_process_new_pipeline(p, p->cfg, &fresh, &diag) == 0) {
		wim_pipeline_free(p->pipe);
		p->pipe = fresh;
	}
}

/* a counter's increase since the last report, which becomes the new mark (a pipeline or
 * archive made anew starts from 0 again) */
static uint64_t since(uint64_t now, uint64_t *seen)
{
	uint64_t d = now >= *seen ? now - *seen : now;
	*seen = now;
	return d;
}

/* The first active alarm: states that hold now, and counters that grew since the last report
 * (a transient error raises the alarm for one report, not for the rest of the run). */
static void first_alarm(struct wimd_process *p, struct wimd_health *h)
{
	char a[sizeof(h->alarm)] = "";
	for (int i = 0; i < p->n_sources; i++) {
		struct wimd_source *s = p->sources[i];
		uint64_t d = since(atomic_load(&s->stats.dropped_full), &p->dropped_seen[i]);
		if (d && !a[0])
			snprintf(a, sizeof(a), "source %s: %" PRIu64 " frames dropped (queue full)",
				 s->cfg.name, d);
	}
	for (int i = 0; i < p->n_sources && !a[0]; i++) {
		int st = h->sources[i].state;
		if (st == WIMD_SRC_STALLED || st == WIMD_SRC_RECONNECTING)
			snprintf(a, sizeof(a), "source %s: %s", h->sources[i].name,
				 wimd_source_state_str(st));
	}
	/* before the first frame every channel reads missing: that is the sources' alarm */
	for (int c = 0; c < h->pipeline.n_channels && !a[0] && p->frames; c++)
		if (h->pipeline.channels[c].status != WIM_CH_OK)
			snprintf(a, sizeof(a), "channel %s %s", h->pipeline.channels[c].name,
				 wim_channel_status_str(h->pipeline.channels[c].status));
	for (int i = 0; i < h->pipeline.n_streams && i < WIM_MAX_STREAMS; i++) {
		const struct wim_stream_health *st = &h->pipeline.streams[i];
		uint64_t d = since(st->wrong_layout + st->reordered + st->duplicates, &p->refused_seen[i]);
		if (d && !a[0])
			snprintf(a, sizeof(a),
				 "stream %" PRIu32 ": %" PRIu64
				 " frames refused (wrong layout, late or twice)",
				 st->stream_id, d);
	}
	for (int i = 0; i < h->pipeline.n_lanes && i < WIM_MAX_LANES; i++) {
		const struct wim_lane_health *l = &h->pipeline.lanes[i];
		uint64_t d = since(l->zero_resets, &p->zero_resets_seen[i]);
		if (d) {
			log_warning("proc",
				    "lane %d: the load cells' zero taken again %" PRIu64
				    " times: loaded after an event cut at max_event_s (the zero stepped, or "
				    "a vehicle stands on the joint)",
				    l->lane, d);
			if (!a[0])
				snprintf(a, sizeof(a), "lane %d: zero taken again after a cut event",
					 l->lane);
		}
	}
	uint64_t dropped = since(h->records_dropped, &p->records_dropped_seen);
	uint64_t errors = since(h->archive_errors, &p->archive_errors_seen);
	if (!a[0] && dropped)
		snprintf(a, sizeof(a), "%" PRIu64 " records dropped", dropped);
	if (!a[0] && errors)
		snprintf(a, sizeof(a), "archive: %" PRIu64 " errors", errors);
	memcpy(h->alarm, a, sizeof(a));
}

static void make_health(struct wimd_process *p, struct wimd_health *h)
{
	memset(h, 0, sizeof(*h));
	struct timespec ts;
	clock_gettime(CLOCK_REALTIME, &ts);
	h->t_ns = (int64_t)ts.tv_sec * WIM_NS_PER_S + ts.tv_nsec;
	wim_pipeline_get_health(p->pipe, &h->pipeline);
	h->pipeline.vehicles = p->vehicles;
	h->pipeline.axles = p->axles;
	h->n_sources = p->n_sources;
	for (int i = 0; i < p->n_sources; i++) {
		struct wimd_source *s = p->sources[i];
		snprintf(h->sources[i].name, sizeof(h->sources[i].name), "%s", s->cfg.name);
		h->sources[i].state = atomic_load(&s->stats.state);
		h->sources[i].frames = atomic_load(&s->stats.frames);
		h->sources[i].rejected = atomic_load(&s->stats.rejected) + atomic_load(&s->stats.denied);
		h->sources[i].dropped = atomic_load(&s->stats.dropped_full);
		h->sources[i].restarts = atomic_load(&s->stats.restarts);
	}
	wimd_outputs_fill(p->out, h);
	first_alarm(p, h);
	const char *st = atomic_load(&p->state);
	if (!strcmp(st, "running") && h->alarm[0])
		st = "degraded";
	snprintf(h->state, sizeof(h->state), "%s", st);
}

/* A channel's fault, its end and bad samples since the last report go to the log once. */
static void log_channels(struct wimd_process *p, const struct wim_pipeline_health *ph)
{
	for (int c = 0; c < ph->n_channels && c < WIM_CFG_MAX_CHANNELS && p->frames; c++) {
		const struct wim_channel_health *ch = &ph->channels[c];
		uint64_t bad = since(ch->bad_samples, &p->ch_bad_seen[c]);
		if (ch->status != WIM_CH_OK && (ch->status != p->ch_status_seen[c] || bad))
			log_warning("proc",
				    "channel %s (lane %d): %s, %" PRIu64 " bad samples since the last report",
				    ch->name, ch->lane, wim_channel_status_str(ch->status), bad);
		else if (ch->status == WIM_CH_OK && p->ch_status_seen[c] != WIM_CH_OK)
			log_notice("proc",
				   "channel %s (lane %d): ok again (%" PRIu64
				   " bad samples since the last report)",
				   ch->name, ch->lane, bad);
		else if (bad)
			log_warning("proc",
				    "channel %s (lane %d): %" PRIu64
				    " bad samples since the last report, ok now",
				    ch->name, ch->lane, bad);
		p->ch_status_seen[c] = ch->status;
	}
}

static void report_health(struct wimd_process *p)
{
	struct wimd_health *h = malloc(sizeof(*h));
	if (!h)
		return;
	make_health(p, h);
	log_channels(p, &h->pipeline);
	wimd_outputs_health(p->out, h);
	pthread_mutex_lock(&p->mu);
	p->snap = *h;
	pthread_mutex_unlock(&p->mu);
	free(h);
}

static void do_swap(struct wimd_process *p)
{
	bool new_sources = p->new_n != p->n_sources ||
			   memcmp(p->new_sources, p->sources, sizeof(p->sources[0]) * (size_t)p->n_sources);
	/* frames already queued belong to the old configuration */
	drain_all(p);
	flush_pipeline(p);
	wim_pipeline_free(p->pipe);
	p->pipe = p->new_pipe;
	p->new_pipe = NULL;
	p->old_cfg = p->cfg;
	p->cfg = p->new_cfg;
	if (new_sources)
		set_sources(p, p->new_sources, p->new_n);
	arm_timer(p->timer_fd, p->cfg->daemon.status_interval_s);
}

static void *process_thread(void *arg)
{
	struct wimd_process *p = arg;
	struct epoll_event evs[WIM_CFG_MAX_SOURCES + 2];
	report_health(p); /* STATUS= has numbers from the start */
	for (;;) {
		atomic_fetch_add_explicit(&p->heartbeat, 1, memory_order_relaxed);
		int n = epoll_wait(p->epfd, evs, (int)WIM_ARRAY_SIZE(evs), (int)(WIMD_BEAT_NS / 1000000));
		bool status = false;
		for (int i = 0; i < n; i++) {
			uint64_t v;
			/* source eventfds are cleared by drain_all; the control one only wakes us */
			if (evs[i].data.fd == p->timer_fd && read(p->timer_fd, &v, sizeof(v)) > 0)
				status = true;
			else if (evs[i].data.fd == p->ctl_fd)
				(void)!read(p->ctl_fd, &v, sizeof(v));
		}
		drain_all(p);
		check_idle(p);
		if (status)
			report_health(p);
		pthread_mutex_lock(&p->mu);
		enum cmd c = p->cmd;
		pthread_mutex_unlock(&p->mu);
		if (c == CMD_NONE)
			continue;
		if (c == CMD_SWAP)
			do_swap(p);
		else {
			drain_all(p);
			flush_pipeline(p);
		}
		report_health(p);
		pthread_mutex_lock(&p->mu);
		p->cmd = CMD_NONE;
		p->cmd_done = true;
		pthread_cond_broadcast(&p->cv);
		pthread_mutex_unlock(&p->mu);
		if (c == CMD_STOP)
			break;
	}
	return NULL;
}

int wimd_process_start(struct wimd_process *p, struct wimd_source **sources, int n_sources)
{
	set_sources(p, sources, n_sources);
	int e = pthread_create(&p->thread, NULL, process_thread, p);
	if (e)
		return -e;
	pthread_setname_np(p->thread, "process");
	p->started = true;
	return 0;
}

/* Post a command and wait until the thread has carried it out. */
static void command(struct wimd_process *p, enum cmd c)
{
	pthread_mutex_lock(&p->mu);
	p->cmd = c;
	p->cmd_done = false;
	pthread_mutex_unlock(&p->mu);
	uint64_t one = 1;
	ssize_t w = write(p->ctl_fd, &one, sizeof(one));
	(void)w;
	pthread_mutex_lock(&p->mu);
	while (!p->cmd_done)
		pthread_cond_wait(&p->cv, &p->mu);
	pthread_mutex_unlock(&p->mu);
}

const struct wim_config *wimd_process_swap(struct wimd_process *p, struct wim_pipeline *pipe,
					   const struct wim_config *cfg, struct wimd_source **sources,
					   int n_sources)
{
	pthread_mutex_lock(&p->mu);
	p->new_pipe = pipe;
	p->new_cfg = cfg;
	p->new_n = n_sources;
	memcpy(p->new_sources, sources, sizeof(sources[0]) * (size_t)n_sources);
	pthread_mutex_unlock(&p->mu);
	command(p, CMD_SWAP);
	return p->old_cfg;
}

void wimd_process_stop(struct wimd_process *p)
{
	if (!p->started)
		return;
	command(p, CMD_STOP);
	pthread_join(p->thread, NULL);
	p->started = false;
	log_info("proc", "processed %" PRIu64 " frames (%" PRIu64 " rejected by the pipeline)", p->frames,
		 p->push_errors);
}

void wimd_process_free(struct wimd_process *p)
{
	if (!p)
		return;
	wimd_process_stop(p);
	wim_pipeline_free(p->pipe);
	close(p->epfd);
	close(p->ctl_fd);
	close(p->timer_fd);
	pthread_mutex_destroy(&p->mu);
	pthread_cond_destroy(&p->cv);
	free(p);
}

void wimd_process_health(struct wimd_process *p, struct wimd_health *ret)
{
	pthread_mutex_lock(&p->mu);
	*ret = p->snap;
	pthread_mutex_unlock(&p->mu);
}

void wimd_process_set_state(struct wimd_process *p, const char *state)
{
	atomic_store(&p->state, state);
}

uint64_t wimd_process_vehicles(struct wimd_process *p)
{
	return atomic_load(&p->vehicles);
}

uint64_t wimd_process_heartbeat(struct wimd_process *p)
{
	return atomic_load(&p->heartbeat);
}
