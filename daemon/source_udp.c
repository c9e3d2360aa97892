/* source_udp.c: the UDP source: a DAQ sends one frame per datagram to the bound address and
 * port. Datagrams from addresses outside the allowed list are denied, datagrams that are not
 * exactly one valid frame are rejected; both are counted, neither reaches the pipeline. The
 * datagram is received straight into the queue slot, so a frame is copied once. */
#include <arpa/inet.h>
#include <errno.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "log.h"
#include "source_common.h"
#include "wim/stream.h"

#define UDP_RCVBUF_BYTES (8 << 20) /* a few seconds of a busy station, capped by rmem_max */

struct allowed_net {
	int family; /* AF_INET or AF_INET6 */
	uint8_t addr[16];
	int prefix_bits;
};

struct udp_priv {
	int n_allowed;
	struct allowed_net allowed[WIM_CFG_MAX_ALLOWED];
	uint8_t *scratch; /* where a datagram goes when the queue is full */
};

static int parse_allowed(const char *text, struct allowed_net *ret)
{
	char buf[64];
	snprintf(buf, sizeof(buf), "%s", text);
	char *slash = strchr(buf, '/');
	int prefix = -1;
	if (slash) {
		*slash = '\0';
		char *end;
		long v = strtol(slash + 1, &end, 10);
		if (*end || v < 0 || v > 128)
			return -EINVAL;
		prefix = (int)v;
	}
	struct allowed_net n = { 0 };
	if (inet_pton(AF_INET, buf, n.addr) == 1) {
		n.family = AF_INET;
		if (prefix > 32)
			return -EINVAL;
		n.prefix_bits = prefix < 0 ? 32 : prefix;
	} else if (inet_pton(AF_INET6, buf, n.addr) == 1) {
		n.family = AF_INET6;
		n.prefix_bits = prefix < 0 ? 128 : prefix;
	} else {
		return -EINVAL;
	}
	*ret = n;
	return 0;
}

static bool prefix_match(const uint8_t *a, const uint8_t *b, int bits)
{
	int bytes = bits / 8, rest = bits % 8;
	if (memcmp(a, b, (size_t)bytes) != 0)
		return false;
	if (rest == 0)
		return true;
	uint8_t mask = (uint8_t)(0xffu << (8 - rest));
	return (a[bytes] & mask) == (b[bytes] & mask);
}

static bool peer_allowed(const struct udp_priv *p, const struct sockaddr_storage *peer)
{
	if (p->n_allowed == 0)
		return true;
	int family = peer->ss_family;
	const uint8_t *addr;
	if (family == AF_INET) {
		addr = (const uint8_t *)&((const struct sockaddr_in *)peer)->sin_addr;
	} else {
		addr = (const uint8_t *)&((const struct sockaddr_in6 *)peer)->sin6_addr;
		/* an IPv4 sender on a dual-stack socket arrives as ::ffff:a.b.c.d */
		if (IN6_IS_ADDR_V4MAPPED((const struct in6_addr *)addr)) {
			family = AF_INET;
			addr += 12;
		}
	}
	for (int i = 0; i < p->n_allowed; i++)
		if (p->allowed[i].family == family &&
		    prefix_match(addr, p->allowed[i].addr, p->allowed[i].prefix_bits))
			return true;
	return false;
}

static int open_socket(struct wimd_source *s)
{
	const struct wim_source_cfg *c = &s->cfg;
	struct addrinfo hints = { .ai_socktype = SOCK_DGRAM,
				  .ai_flags = AI_PASSIVE | AI_NUMERICHOST | AI_NUMERICSERV };
	char port[16];
	snprintf(port, sizeof(port), "%d", c->port);
	struct addrinfo *ai;
	int g = getaddrinfo(c->address[0] ? c->address : NULL, port, &hints, &ai);
	if (g) {
		log_error("acq", "source %s: bad bind address '%s': %s", c->name, c->address,
			  gai_strerror(g));
		return -EINVAL;
	}
	int fd = socket(ai->ai_family, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
	if (fd < 0) {
		int e = -errno;
		freeaddrinfo(ai);
		return e;
	}
	int one = 1, rcvbuf = UDP_RCVBUF_BYTES;
	setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
	setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof(rcvbuf));
	if (bind(fd, ai->ai_addr, ai->ai_addrlen) < 0) {
		int e = -errno;
		log_error("acq", "source %s: cannot bind %s port %d: %s", c->name,
			  c->address[0] ? c->address : "*", c->port, strerror(-e));
		close(fd);
		freeaddrinfo(ai);
		return e;
	}
	freeaddrinfo(ai);
	return fd;
}

/* One datagram: into a queue slot if there is room (else into scratch, then dropped).
 * Returns false when there was none to read. */
static bool receive_one(struct wimd_source *s, struct udp_priv *p, int fd)
{
	uint8_t *slot = wimd_source_reserve(s, false);
	uint8_t *buf = slot ? slot : p->scratch;
	struct sockaddr_storage peer;
	socklen_t plen = sizeof(peer);
	ssize_t n = recvfrom(fd, buf, WIMD_SLOT_MAX, MSG_TRUNC, (struct sockaddr *)&peer, &plen);
	if (n < 0)
		return false;
	int64_t rx_ns = wimd_real_ns();
	if (!peer_allowed(p, &peer)) {
		atomic_fetch_add_explicit(&s->stats.denied, 1, memory_order_relaxed);
		return true;
	}
	struct wim_frame_view v;
	if (n > WIMD_SLOT_MAX || wim_frame_decode(buf, (size_t)n, &v, NULL) != WIM_DECODE_OK ||
	    v.frame_len != (size_t)n) {
		atomic_fetch_add_explicit(&s->stats.rejected, 1, memory_order_relaxed);
		return true;
	}
	if (!slot)
		wimd_source_dropped(s);
	else
		wimd_source_commit_at(s, (size_t)n, rx_ns);
	return true;
}

static void *udp_thread(void *arg)
{
	struct wimd_source *s = arg;
	struct udp_priv *p = s->priv;
	int fd = open_socket(s);
	if (fd < 0) {
		/* the main thread sees no frames and restarts us after stall_s */
		atomic_store(&s->stats.state, WIMD_SRC_STALLED);
		while (!wimd_source_sleep_until(s, wimd_mono_ns() + WIMD_BEAT_NS, false))
			;
		return NULL;
	}
	int fresh = WIMD_SRC_STARTING;
	atomic_compare_exchange_strong(&s->stats.state, &fresh, WIMD_SRC_RUNNING);
	log_info("acq", "source %s: listening on udp %s port %d", s->cfg.name,
		 s->cfg.address[0] ? s->cfg.address : "*", s->cfg.port);
	struct pollfd pfd = { .fd = fd, .events = POLLIN };
	while (!wimd_source_stopping(s)) {
		wimd_source_beat(s);
		int r = poll(&pfd, 1, (int)(WIMD_BEAT_NS / 1000000));
		if (r <= 0)
			continue;
		/* drain what is there, bounded so the heartbeat keeps going under a flood */
		for (int i = 0; i < 256 && receive_one(s, p, fd); i++)
			;
	}
	close(fd);
	return NULL;
}

static int udp_start(struct wimd_source *s)
{
	return wimd_source_thread_start(s, udp_thread);
}

static void udp_destroy(struct wimd_source *s)
{
	struct udp_priv *p = s->priv;
	if (p)
		free(p->scratch);
	free(p);
	wimd_queue_destroy(&s->queue);
	free(s);
}

static const struct wimd_source_ops udp_ops = {
	.kind = "udp",
	.start = udp_start,
	.stop = wimd_source_thread_stop,
	.destroy = udp_destroy,
};

int wimd_source_udp_init(struct wimd_source *s)
{
	struct udp_priv *p = calloc(1, sizeof(*p));
	if (!p)
		return -ENOMEM;
	int e = -EINVAL;
	for (int i = 0; i < s->cfg.n_allowed; i++) {
		if (parse_allowed(s->cfg.allowed[i], &p->allowed[i]) < 0) {
			log_error("acq", "source %s: allowed address '%s' is not an IP address or prefix",
				  s->cfg.name, s->cfg.allowed[i]);
			goto free_priv;
		}
	}
	p->n_allowed = s->cfg.n_allowed;
	e = -ENOMEM;
	p->scratch = malloc(WIMD_SLOT_MAX);
	if (!p->scratch)
		goto free_priv;
	e = wimd_source_queue_init(s, WIMD_SLOT_MAX);
	if (e)
		goto free_scratch;
	s->ops = &udp_ops;
	s->priv = p;
	return 0;

free_scratch:
	free(p->scratch);
free_priv:
	free(p);
	return e;
}
