/* source_tcp.c: the TCP client source: connects to a DAQ (or a forwarder) that streams
 * frames as a byte stream, splits them with the library's frame splitter (bad bytes are
 * skipped and counted) and reconnects with exponential back-off whenever the connection is
 * refused, drops or goes silent (the main thread restarts a stalled source). */
#include <errno.h>
#include <netdb.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "log.h"
#include "source_common.h"
#include "wim/capture.h"

#define CONNECT_TIMEOUT_NS (5 * WIM_NS_PER_S)

struct tcp_priv {
	uint8_t *buf; /* the splitter's buffer: two maximal frames */
	size_t cap;
	double backoff_s;
	struct wim_stream_counters total; /* over all connections */
	uint64_t oversize; /* valid frames too large for a queue slot */
};

/* Non-blocking connect, polled in heartbeat steps so a black-holed peer cannot stall us. */
static int connect_once(struct wimd_source *s)
{
	const struct wim_source_cfg *c = &s->cfg;
	struct addrinfo hints = { .ai_socktype = SOCK_STREAM, .ai_flags = AI_NUMERICSERV };
	char port[16];
	snprintf(port, sizeof(port), "%d", c->port);
	struct addrinfo *ai, *it;
	int g = getaddrinfo(c->address, port, &hints, &ai);
	if (g) {
		log_warning("acq", "source %s: cannot resolve '%s': %s", c->name, c->address,
			    gai_strerror(g));
		return -EHOSTUNREACH;
	}
	int fd = -1, e = -ECONNREFUSED;
	for (it = ai; it && fd < 0 && !wimd_source_stopping(s); it = it->ai_next) {
		fd = socket(it->ai_family, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
		if (fd < 0) {
			e = -errno;
			continue;
		}
		if (connect(fd, it->ai_addr, it->ai_addrlen) == 0)
			break;
		if (errno != EINPROGRESS) {
			e = -errno;
			goto next;
		}
		int64_t deadline = wimd_mono_ns() + CONNECT_TIMEOUT_NS;
		struct pollfd pfd = { .fd = fd, .events = POLLOUT };
		int r = 0;
		while (!wimd_source_stopping(s) && wimd_mono_ns() < deadline &&
		       (r = poll(&pfd, 1, (int)(WIMD_BEAT_NS / 1000000))) == 0)
			wimd_source_beat(s);
		if (r <= 0) {
			e = -ETIMEDOUT;
			goto next;
		}
		int soerr = 0;
		socklen_t sl = sizeof(soerr);
		getsockopt(fd, SOL_SOCKET, SO_ERROR, &soerr, &sl);
		if (soerr == 0)
			break;
		e = -soerr;
	next:
		close(fd);
		fd = -1;
	}
	freeaddrinfo(ai);
	return fd >= 0 ? fd : e;
}

static void add_counters(struct wim_stream_counters *a, const struct wim_stream_counters *b)
{
	a->frames_ok += b->frames_ok;
	a->bytes_skipped += b->bytes_skipped;
	a->bad_magic += b->bad_magic;
	a->bad_version += b->bad_version;
	a->bad_crc += b->bad_crc;
	a->insane += b->insane;
}

static uint64_t bad_frames(const struct wim_stream_counters *c)
{
	return c->bad_magic + c->bad_version + c->bad_crc + c->insane;
}

/* Read frames until the peer goes away or we are asked to stop; returns frames delivered. */
static uint64_t stream_frames(struct wimd_source *s, struct tcp_priv *p, int fd)
{
	struct wim_frame_splitter sp;
	wim_splitter_init(&sp, p->buf, p->cap);
	struct pollfd pfd = { .fd = fd, .events = POLLIN };
	uint64_t n_frames = 0;
	while (!wimd_source_stopping(s)) {
		wimd_source_beat(s);
		int r = poll(&pfd, 1, (int)(WIMD_BEAT_NS / 1000000));
		if (r < 0 && errno != EINTR)
			break;
		if (r <= 0)
			continue;
		size_t avail;
		uint8_t *dst = wim_splitter_space(&sp, &avail);
		ssize_t n = recv(fd, dst, avail, 0);
		if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR))
			break;
		if (n < 0)
			continue;
		wim_splitter_commit(&sp, (size_t)n);
		struct wim_frame_view v;
		while (wim_splitter_next(&sp, &v)) {
			const uint8_t *frame = v.payload - WIM_FRAME_HEADER_LEN;
			if (v.frame_len > s->queue.slot_size)
				p->oversize++;
			else if (wimd_source_deliver(s, frame, v.frame_len, false) == 0)
				n_frames++;
		}
		struct wim_stream_counters now = p->total;
		add_counters(&now, &sp.c);
		s->splitter = now;
		atomic_store_explicit(&s->stats.rejected, bad_frames(&now) + p->oversize,
				      memory_order_relaxed);
	}
	/* a frame cut by the disconnect is lost; count its bytes */
	sp.c.bytes_skipped += sp.len - sp.off;
	add_counters(&p->total, &sp.c);
	s->splitter = p->total;
	return n_frames;
}

static void *tcp_thread(void *arg)
{
	struct wimd_source *s = arg;
	struct tcp_priv *p = s->priv;
	const struct wim_source_cfg *c = &s->cfg;
	double bmin = c->reconnect_min_s > 0 ? c->reconnect_min_s : 0.5;
	double bmax = c->reconnect_max_s >= bmin ? c->reconnect_max_s : bmin;
	while (!wimd_source_stopping(s)) {
		int fd = connect_once(s);
		if (fd >= 0) {
			/* running once frames come (wimd_source_commit) */
			log_info("acq", "source %s: connected to %s port %d", c->name, c->address, c->port);
			uint64_t got = stream_frames(s, p, fd);
			close(fd);
			if (wimd_source_stopping(s))
				break;
			log_warning("acq", "source %s: connection to %s port %d lost after %llu frames",
				    c->name, c->address, c->port, (unsigned long long)got);
			if (got > 0)
				p->backoff_s = 0;
		} else if (p->backoff_s == 0 || p->backoff_s >= bmax) {
			/* log the first failure and then once per back-off ceiling, not every attempt */
			log_warning("acq", "source %s: cannot connect to %s port %d: %s", c->name, c->address,
				    c->port, strerror(-fd));
		}
		atomic_store(&s->stats.state, WIMD_SRC_RECONNECTING);
		atomic_fetch_add(&s->stats.restarts, 1);
		p->backoff_s = p->backoff_s == 0 ? bmin : p->backoff_s * 2;
		if (p->backoff_s > bmax)
			p->backoff_s = bmax;
		/* waiting to reconnect is not a stall of the input */
		if (wimd_source_sleep_until(s, wimd_mono_ns() + (int64_t)(p->backoff_s * 1e9), true))
			break;
	}
	return NULL;
}

static int tcp_start(struct wimd_source *s)
{
	return wimd_source_thread_start(s, tcp_thread);
}

static void tcp_destroy(struct wimd_source *s)
{
	struct tcp_priv *p = s->priv;
	if (p)
		free(p->buf);
	free(p);
	wimd_queue_destroy(&s->queue);
	free(s);
}

static const struct wimd_source_ops tcp_ops = {
	.kind = "tcp",
	.start = tcp_start,
	.stop = wimd_source_thread_stop,
	.destroy = tcp_destroy,
};

int wimd_source_tcp_init(struct wimd_source *s)
{
	struct tcp_priv *p = calloc(1, sizeof(*p));
	if (!p)
		return -ENOMEM;
	int e = -ENOMEM;
	/* frames larger than a slot cannot be queued: the splitter grades them insane */
	p->cap = 2 * WIMD_SLOT_MAX;
	p->buf = malloc(p->cap);
	if (!p->buf)
		goto free_priv;
	e = wimd_source_queue_init(s, WIMD_SLOT_MAX);
	if (e)
		goto free_buf;
	s->ops = &tcp_ops;
	s->priv = p;
	return 0;

free_buf:
	free(p->buf);
free_priv:
	free(p);
	return e;
}
