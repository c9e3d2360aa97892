/* test_sources.c: wimd's sources against real sockets and files: the file source delivers the
 * capture frame for frame (and, looping, with times and sequence numbers shifted), the UDP
 * source accepts one frame per datagram (stamped with its receive time), rejects garbage and
 * denies senders outside its list, the TCP source splits a byte stream with bad bytes in it and
 * reconnects when the peer goes, and the simulator source starts with the metadata frame and
 * continues without gaps. */
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <poll.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "log.h"
#include "source.h"
#include "source_common.h"
#include "wim/capture.h"
#include "wim_build_config.h"

#define RATE_HZ 1000
#define NS 50 /* samples per frame */
#define NC 3

static void make_meta(struct wim_capture_meta *m)
{
	memset(m, 0, sizeof(*m));
	snprintf(m->station_id, sizeof(m->station_id), "TEST");
	m->n_streams = 1;
	m->streams[0].stream_id = 1;
	m->streams[0].sample_rate_hz = RATE_HZ;
	m->streams[0].encoding = WIM_ENC_F32_KN;
	m->streams[0].n_channels = NC;
	for (int c = 0; c < NC; c++) {
		snprintf(m->streams[0].ch[c].name, WIM_NAME_LEN, "C%d", c);
		m->streams[0].ch[c].lane = 1;
		m->streams[0].ch[c].bar = c < 2 ? 1 : 0;
		m->streams[0].ch[c].end = c == 0 ? WIM_END_FRONT : c == 1 ? WIM_END_REAR : WIM_END_GAP;
		snprintf(m->streams[0].ch[c].unit, sizeof(m->streams[0].ch[c].unit), "%s",
			 c < 2 ? "kN" : "mm");
		m->streams[0].ch[c].scale = 1;
	}
	m->n_lanes = 1;
	m->lanes[0].lane = 1;
	wim_joint_geometry_default(&m->lanes[0].joint);
}

static const int64_t T0 = INT64_C(1780293600000000000); /* 2026-06-01T06:00:00Z */

/* Encode frame k of stream 1 into buf. */
static size_t make_frame(uint32_t k, uint8_t *buf, size_t cap)
{
	float v[NS * NC];
	for (int i = 0; i < NS * NC; i++)
		v[i] = (float)k + 0.001f * (float)i;
	struct wim_frame_header h = {
		.stream_id = 1,
		.seq = k,
		.t0_ns = T0 + (int64_t)k * NS * (WIM_NS_PER_S / RATE_HZ),
		.sample_rate_hz = RATE_HZ,
		.channel_count = NC,
		.samples_per_channel = NS,
		.encoding = WIM_ENC_F32_KN,
	};
	size_t len = 0;
	assert_int_equal(wim_frame_encode_values(&h, v, NULL, buf, cap, &len), 0);
	return len;
}

static void write_capture(const char *path, int n_frames)
{
	FILE *f = fopen(path, "wb");
	assert_non_null(f);
	struct wim_capture_meta m;
	make_meta(&m);
	uint8_t *mf;
	size_t ml;
	assert_int_equal(wim_meta_frame_encode(&m, &mf, &ml), 0);
	assert_int_equal(fwrite(mf, 1, ml, f), ml);
	free(mf);
	uint8_t buf[4096];
	for (int k = 0; k < n_frames; k++) {
		size_t len = make_frame((uint32_t)k, buf, sizeof(buf));
		assert_int_equal(fwrite(buf, 1, len, f), len);
	}
	fclose(f);
}

/* Pop frames from a source's queue until n arrived or timeout; returns how many. */
static int collect(struct wimd_source *s, struct wim_frame_header *hdrs, int n, double timeout_s, bool values)
{
	int got = 0;
	int64_t deadline = wimd_mono_ns() + (int64_t)(timeout_s * 1e9);
	while (got < n && wimd_mono_ns() < deadline) {
		struct pollfd pfd = { .fd = s->queue.efd, .events = POLLIN };
		poll(&pfd, 1, 20);
		wimd_queue_drain_event(&s->queue);
		const void *item;
		size_t len;
		while (got < n && (item = wimd_queue_peek(&s->queue, &len))) {
			struct wim_frame_view v;
			assert_int_equal(wim_frame_decode(item, len, &v, NULL), WIM_DECODE_OK);
			assert_int_equal(v.frame_len, len);
			hdrs[got++] = v.h;
			if (values && v.h.type == WIM_FRAME_SAMPLES)
				assert_float_equal(wim_frame_get_f32(&v, 0, 0), (float)v.h.seq, 1e-3);
			wimd_queue_release(&s->queue);
		}
	}
	return got;
}

static void test_file_source_whole_capture(void **state)
{
	char path[] = "/tmp/wimd-test-capXXXXXX";
	int fd = mkstemp(path);
	assert_true(fd >= 0);
	close(fd);
	write_capture(path, 40);
	struct wim_source_cfg c = { .kind = WIM_SRC_FILE, .rate = 0, .queue_frames = 8 };
	snprintf(c.name, sizeof(c.name), "file0");
	snprintf(c.path, sizeof(c.path), "%s", path);
	struct wimd_source *s;
	assert_int_equal(wimd_source_create(&c, &s), 0);
	assert_int_equal(s->ops->start(s), 0);
	/* a queue of 8 for 41 frames: the file source waits for room, it never drops */
	struct wim_frame_header h[64];
	assert_int_equal(collect(s, h, 41, 10, true), 41);
	assert_int_equal(h[0].type, WIM_FRAME_META);
	for (int k = 0; k < 40; k++) {
		assert_int_equal(h[k + 1].type, WIM_FRAME_SAMPLES);
		assert_int_equal(h[k + 1].seq, (uint32_t)k);
	}
	for (int i = 0; i < 100 && !atomic_load(&s->stats.finished); i++)
		usleep(10000);
	assert_true(atomic_load(&s->stats.finished));
	assert_int_equal(atomic_load(&s->stats.dropped_full), 0);
	assert_int_equal(atomic_load(&s->stats.state), WIMD_SRC_DONE);
	s->ops->stop(s);
	s->ops->destroy(s);
	unlink(path);
}

static void test_file_source_loops_continuously(void **state)
{
	char path[] = "/tmp/wimd-test-capXXXXXX";
	int fd = mkstemp(path);
	assert_true(fd >= 0);
	close(fd);
	write_capture(path, 5);
	struct wim_source_cfg c = { .kind = WIM_SRC_FILE, .rate = 0, .loop = true, .queue_frames = 4 };
	snprintf(c.name, sizeof(c.name), "loop");
	snprintf(c.path, sizeof(c.path), "%s", path);
	struct wimd_source *s;
	assert_int_equal(wimd_source_create(&c, &s), 0);
	assert_int_equal(s->ops->start(s), 0);
	struct wim_frame_header h[17];
	assert_int_equal(collect(s, h, 16, 10, false), 16); /* meta + three passes of 5 */
	s->ops->stop(s);
	assert_int_equal(h[0].type, WIM_FRAME_META);
	int64_t period = NS * (WIM_NS_PER_S / RATE_HZ);
	for (int k = 0; k < 15; k++) {
		/* the later passes continue the sequence and the clock: no gap, no jump back */
		assert_int_equal(h[k + 1].seq, (uint32_t)k);
		assert_true(h[k + 1].t0_ns == T0 + k * period);
	}
	s->ops->destroy(s);
	unlink(path);
}

static void test_file_source_paced(void **state)
{
	char path[] = "/tmp/wimd-test-capXXXXXX";
	int fd = mkstemp(path);
	assert_true(fd >= 0);
	close(fd);
	write_capture(path, 11); /* 0.5 s of data after the first frame */
	struct wim_source_cfg c = { .kind = WIM_SRC_FILE, .rate = 2.0 };
	snprintf(c.name, sizeof(c.name), "paced");
	snprintf(c.path, sizeof(c.path), "%s", path);
	struct wimd_source *s;
	assert_int_equal(wimd_source_create(&c, &s), 0);
	int64_t t0 = wimd_mono_ns();
	assert_int_equal(s->ops->start(s), 0);
	struct wim_frame_header h[12];
	assert_int_equal(collect(s, h, 12, 10, true), 12);
	double took = (double)(wimd_mono_ns() - t0) * 1e-9;
	/* 0.5 s of data at twice real time */
	assert_true(took > 0.22 && took < 0.6);
	s->ops->stop(s);
	s->ops->destroy(s);
	unlink(path);
}

static int free_port(int type)
{
	int fd = socket(AF_INET, type, 0);
	struct sockaddr_in a = { .sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK) };
	socklen_t l = sizeof(a);
	assert_int_equal(bind(fd, (struct sockaddr *)&a, sizeof(a)), 0);
	assert_int_equal(getsockname(fd, (struct sockaddr *)&a, &l), 0);
	close(fd);
	return ntohs(a.sin_port);
}

static void send_udp(int port, const void *buf, size_t len)
{
	int fd = socket(AF_INET, SOCK_DGRAM, 0);
	struct sockaddr_in a = { .sin_family = AF_INET,
				 .sin_port = htons((uint16_t)port),
				 .sin_addr.s_addr = htonl(INADDR_LOOPBACK) };
	assert_int_equal(sendto(fd, buf, len, 0, (struct sockaddr *)&a, sizeof(a)), (ssize_t)len);
	close(fd);
}

static struct wimd_source *start_udp(int port, const char *allowed)
{
	struct wim_source_cfg c = { .kind = WIM_SRC_UDP, .port = port };
	snprintf(c.name, sizeof(c.name), "udp0");
	snprintf(c.address, sizeof(c.address), "127.0.0.1");
	if (allowed) {
		c.n_allowed = 1;
		snprintf(c.allowed[0], sizeof(c.allowed[0]), "%s", allowed);
	}
	struct wimd_source *s;
	assert_int_equal(wimd_source_create(&c, &s), 0);
	assert_int_equal(s->ops->start(s), 0);
	for (int i = 0; i < 200 && atomic_load(&s->stats.state) != WIMD_SRC_RUNNING; i++)
		usleep(5000);
	assert_int_equal(atomic_load(&s->stats.state), WIMD_SRC_RUNNING);
	return s;
}

static void test_udp_source(void **state)
{
	int port = free_port(SOCK_DGRAM);
	struct wimd_source *s = start_udp(port, "127.0.0.0/8");
	uint8_t buf[4096];
	int64_t sent0_ns = wimd_real_ns();
	for (uint32_t k = 0; k < 10; k++) {
		size_t len = make_frame(k, buf, sizeof(buf));
		send_udp(port, buf, len);
		if (k == 4) {
			send_udp(port, "garbage, not a frame", 20);
			buf[len - 1] ^= 0xff; /* CRC broken */
			send_udp(port, buf, len);
			buf[len - 1] ^= 0xff;
			uint8_t two[8192]; /* two frames in one datagram are not one frame */
			memcpy(two, buf, len);
			memcpy(two + len, buf, len);
			send_udp(port, two, 2 * len);
		}
	}
	/* every frame carries the time the source received it: after we sent it, before we look */
	for (int i = 0; i < 500 && wimd_queue_depth(&s->queue) < 10; i++)
		usleep(2000);
	int64_t seen_ns = wimd_real_ns();
	assert_int_equal(wimd_queue_depth(&s->queue), 10);
	assert_non_null(wimd_queue_peek(&s->queue, NULL));
	int64_t rx_ns = wimd_queue_stamp(&s->queue);
	assert_true(rx_ns >= sent0_ns && rx_ns <= seen_ns);
	struct wim_frame_header h[10];
	assert_int_equal(collect(s, h, 10, 5, true), 10);
	for (uint32_t k = 0; k < 10; k++)
		assert_int_equal(h[k].seq, k);
	assert_int_equal(atomic_load(&s->stats.rejected), 3);
	assert_int_equal(atomic_load(&s->stats.denied), 0);
	s->ops->stop(s);
	s->ops->destroy(s);

	/* only ::1 may send: our 127.0.0.1 datagrams are denied and counted */
	s = start_udp(port, "::1");
	size_t len = make_frame(0, buf, sizeof(buf));
	send_udp(port, buf, len);
	send_udp(port, buf, len);
	for (int i = 0; i < 200 && atomic_load(&s->stats.denied) < 2; i++)
		usleep(5000);
	assert_int_equal(atomic_load(&s->stats.denied), 2);
	assert_int_equal(atomic_load(&s->stats.frames), 0);
	s->ops->stop(s);
	s->ops->destroy(s);
}

static void test_udp_source_full_queue_drops(void **state)
{
	/* nobody drains the queue: a live source drops and counts, it never waits */
	int port = free_port(SOCK_DGRAM);
	struct wim_source_cfg c = { .kind = WIM_SRC_UDP, .port = port, .queue_frames = 8 };
	snprintf(c.name, sizeof(c.name), "full");
	snprintf(c.address, sizeof(c.address), "127.0.0.1");
	struct wimd_source *s;
	assert_int_equal(wimd_source_create(&c, &s), 0);
	assert_int_equal(s->ops->start(s), 0);
	for (int i = 0; i < 200 && atomic_load(&s->stats.state) != WIMD_SRC_RUNNING; i++)
		usleep(5000);
	uint8_t buf[4096];
	for (uint32_t k = 0; k < 20; k++) {
		size_t len = make_frame(k, buf, sizeof(buf));
		send_udp(port, buf, len);
	}
	for (int i = 0; i < 200 && atomic_load(&s->stats.frames) + atomic_load(&s->stats.dropped_full) < 20;
	     i++)
		usleep(5000);
	assert_int_equal(atomic_load(&s->stats.frames), 8);
	assert_int_equal(atomic_load(&s->stats.dropped_full), 12);
	assert_int_equal(atomic_load(&s->queue.dropped), 12);
	/* the oldest frames are the ones kept */
	struct wim_frame_header h[8];
	assert_int_equal(collect(s, h, 8, 5, true), 8);
	for (uint32_t k = 0; k < 8; k++)
		assert_int_equal(h[k].seq, k);
	s->ops->stop(s);
	s->ops->destroy(s);
}

static int accept_one(int lfd, double timeout_s)
{
	struct pollfd pfd = { .fd = lfd, .events = POLLIN };
	if (poll(&pfd, 1, (int)(timeout_s * 1000)) != 1)
		return -1;
	return accept(lfd, NULL, NULL);
}

static void test_tcp_source_reconnects(void **state)
{
	int lfd = socket(AF_INET, SOCK_STREAM, 0);
	int one = 1;
	setsockopt(lfd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
	struct sockaddr_in a = { .sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK) };
	socklen_t l = sizeof(a);
	assert_int_equal(bind(lfd, (struct sockaddr *)&a, sizeof(a)), 0);
	assert_int_equal(getsockname(lfd, (struct sockaddr *)&a, &l), 0);
	assert_int_equal(listen(lfd, 4), 0);
	struct wim_source_cfg c = { .kind = WIM_SRC_TCP,
				    .port = ntohs(a.sin_port),
				    .reconnect_min_s = 0.05,
				    .reconnect_max_s = 0.2 };
	snprintf(c.name, sizeof(c.name), "tcp0");
	snprintf(c.address, sizeof(c.address), "127.0.0.1");
	struct wimd_source *s;
	assert_int_equal(wimd_source_create(&c, &s), 0);
	assert_int_equal(s->ops->start(s), 0);

	uint8_t buf[4096];
	int cfd = accept_one(lfd, 5);
	assert_true(cfd >= 0);
	for (uint32_t k = 0; k < 6; k++) {
		size_t len = make_frame(k, buf, sizeof(buf));
		if (k == 3)
			assert_int_equal(write(cfd, "junkjunk", 8), 8); /* skipped, counted */
		/* frames cut at odd places: the splitter reassembles them */
		assert_int_equal(write(cfd, buf, 7), 7);
		usleep(2000);
		assert_int_equal(write(cfd, buf + 7, len - 7), (ssize_t)(len - 7));
	}
	struct wim_frame_header h[12];
	assert_int_equal(collect(s, h, 6, 5, true), 6);
	for (uint32_t k = 0; k < 6; k++)
		assert_int_equal(h[k].seq, k);
	close(cfd);

	/* the peer went away: the source reconnects and carries on */
	cfd = accept_one(lfd, 5);
	assert_true(cfd >= 0);
	for (uint32_t k = 6; k < 9; k++) {
		size_t len = make_frame(k, buf, sizeof(buf));
		assert_int_equal(write(cfd, buf, len), (ssize_t)len);
	}
	assert_int_equal(collect(s, h, 3, 5, true), 3);
	assert_int_equal(h[0].seq, 6);
	assert_true(atomic_load(&s->stats.restarts) >= 1);
	assert_true(s->splitter.bytes_skipped >= 8 || atomic_load(&s->stats.rejected) >= 1);
	close(cfd);
	s->ops->stop(s);
	s->ops->destroy(s);
	close(lfd);
}

static void test_sim_source(void **state)
{
	struct wim_source_cfg c = { .kind = WIM_SRC_SIM, .rate = 0, .seed = 7, .queue_frames = 16 };
	snprintf(c.name, sizeof(c.name), "sim0");
	snprintf(c.scenario, sizeof(c.scenario), "%s/config/scenarios/traffic.yaml", WIM_SOURCE_ROOT);
	struct wimd_source *s;
	assert_int_equal(wimd_source_create(&c, &s), 0);
	assert_int_equal(s->ops->start(s), 0);
	const void *item;
	size_t len;
	int got = 0;
	uint32_t next_seq[3] = { 0 };
	int64_t deadline = wimd_mono_ns() + 10 * WIM_NS_PER_S;
	/* 2 s of two lanes: meta + 2 x 40 frames of 50 ms */
	while (got < 81 && wimd_mono_ns() < deadline) {
		if (!(item = wimd_queue_peek(&s->queue, &len))) {
			usleep(1000);
			continue;
		}
		struct wim_frame_view v;
		assert_int_equal(wim_frame_decode(item, len, &v, NULL), WIM_DECODE_OK);
		if (got == 0) {
			assert_int_equal(v.h.type, WIM_FRAME_META);
		} else {
			assert_int_equal(v.h.type, WIM_FRAME_SAMPLES);
			assert_true(v.h.stream_id >= 1 && v.h.stream_id <= 2);
			assert_int_equal(v.h.seq, next_seq[v.h.stream_id]);
			next_seq[v.h.stream_id]++;
		}
		got++;
		wimd_queue_release(&s->queue);
	}
	assert_int_equal(got, 81);
	assert_int_equal(atomic_load(&s->stats.dropped_full), 0);
	s->ops->stop(s);
	s->ops->destroy(s);
}

int main(void)
{
	wimd_log_init(WIM_LOG_STDERR, LOG_WARNING);
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_file_source_whole_capture),
		cmocka_unit_test(test_file_source_loops_continuously),
		cmocka_unit_test(test_file_source_paced),
		cmocka_unit_test(test_udp_source),
		cmocka_unit_test(test_udp_source_full_queue_drops),
		cmocka_unit_test(test_tcp_source_reconnects),
		cmocka_unit_test(test_sim_source),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
