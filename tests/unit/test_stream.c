/* test_stream.c: round trip (its CRC zlib's) and graded failures of the frame codec and the
 * splitter. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>
#include <zlib.h>

#include "wim/capture.h"
#include "wim/stream.h"

static size_t make_frame(uint8_t *buf, size_t cap, uint32_t seq, unsigned nc, unsigned ns)
{
	float s[1024];
	for (unsigned i = 0; i < nc * ns; i++)
		s[i] = (float)i * 0.5f - 3.0f;
	struct wim_frame_header h = {
		.version = WIM_FRAME_VERSION,
		.type = WIM_FRAME_SAMPLES,
		.stream_id = 7,
		.seq = seq,
		.t0_ns = INT64_C(1700000000123456789),
		.sample_rate_hz = 5000,
		.channel_count = (uint16_t)nc,
		.samples_per_channel = (uint16_t)ns,
		.encoding = WIM_ENC_F32_KN,
		.payload_len = nc * ns * 4,
	};
	size_t n = 0;
	assert_int_equal(wim_frame_encode(&h, s, buf, cap, &n), 0);
	return n;
}

static void round_trip(void **state)
{
	uint8_t buf[8192];
	size_t n = make_frame(buf, sizeof(buf), 42, 7, 10);
	assert_int_equal(n, WIM_FRAME_HEADER_LEN + 7 * 10 * 4 + 4);
	/* the trailer is the CRC-32 any zlib reader computes (docs/stream-format.md) */
	uint32_t crc = (uint32_t)crc32(0L, buf, (uInt)(n - 4));
	assert_true(buf[n - 4] == (crc & 0xff) && buf[n - 3] == ((crc >> 8) & 0xff) &&
		    buf[n - 2] == ((crc >> 16) & 0xff) && buf[n - 1] == crc >> 24);
	struct wim_frame_view v;
	size_t need;
	assert_int_equal(wim_frame_decode(buf, n, &v, &need), WIM_DECODE_OK);
	assert_int_equal(v.h.seq, 42);
	assert_int_equal(v.h.stream_id, 7);
	assert_true(v.h.t0_ns == INT64_C(1700000000123456789));
	assert_int_equal(v.h.channel_count, 7);
	assert_int_equal(v.h.samples_per_channel, 10);
	assert_true(wim_frame_get_f32(&v, 2, 3) == (float)(2 * 7 + 3) * 0.5f - 3.0f);
	double d[70];
	assert_int_equal(wim_frame_to_double(&v, NULL, NULL, d, 70), 0);
	assert_true(d[69] == 69 * 0.5 - 3.0);
	assert_true(wim_frame_sample_t_ns(&v.h, 5) == INT64_C(1700000000123456789) + 1000000);
}

static void graded_failures(void **state)
{
	uint8_t buf[8192];
	size_t n = make_frame(buf, sizeof(buf), 1, 2, 4);
	struct wim_frame_view v;
	size_t need = 0;
	/* every truncation is SHORT, never a read past the end */
	for (size_t k = 0; k < n; k++) {
		uint8_t *copy = malloc(k ? k : 1);
		memcpy(copy, buf, k);
		assert_int_equal(wim_frame_decode(copy, k, &v, &need), WIM_DECODE_SHORT);
		free(copy);
	}
	assert_int_equal(wim_frame_decode(buf, 20, &v, &need), WIM_DECODE_SHORT);
	assert_int_equal(need, 0);
	wim_frame_decode(buf, 41, &v, &need);
	assert_int_equal(need, n);

	uint8_t bad[8192];
	memcpy(bad, buf, n);
	bad[0] = 'X';
	assert_int_equal(wim_frame_decode(bad, n, &v, NULL), WIM_DECODE_BAD_MAGIC);
	memcpy(bad, buf, n);
	bad[4] = 9;
	assert_int_equal(wim_frame_decode(bad, n, &v, NULL), WIM_DECODE_BAD_VERSION);
	memcpy(bad, buf, n);
	bad[50] ^= 0x10;
	assert_int_equal(wim_frame_decode(bad, n, &v, NULL), WIM_DECODE_BAD_CRC);
	memcpy(bad, buf, n);
	bad[28] = 0; /* channel_count 0 */
	bad[29] = 0;
	assert_int_equal(wim_frame_decode(bad, n, &v, NULL), WIM_DECODE_INSANE);
	memcpy(bad, buf, n);
	bad[24] = bad[25] = bad[26] = bad[27] = 0xff; /* sample rate 4 GHz */
	assert_int_equal(wim_frame_decode(bad, n, &v, NULL), WIM_DECODE_INSANE);
	memcpy(bad, buf, n);
	bad[32] = 77; /* encoding */
	assert_int_equal(wim_frame_decode(bad, n, &v, NULL), WIM_DECODE_INSANE);
	/* encode refuses an inconsistent header */
	struct wim_frame_header h = v.h;
	h.payload_len += 4;
	size_t len;
	assert_int_equal(wim_frame_encode(&h, bad, bad, sizeof(bad), &len), -EINVAL);
}

static void splitter_resyncs(void **state)
{
	/* stream: garbage, frame 0, frame 1 with a flipped bit, garbage, frame 2, half a frame */
	uint8_t stream[16384], f[4096];
	size_t len = 0, n;
	memcpy(stream + len, "garbageWIM", 10);
	len += 10;
	n = make_frame(f, sizeof(f), 0, 3, 5);
	memcpy(stream + len, f, n);
	len += n;
	n = make_frame(f, sizeof(f), 1, 3, 5);
	f[60] ^= 1;
	memcpy(stream + len, f, n);
	len += n;
	memcpy(stream + len, "\x01\x02WIMX", 6);
	len += 6;
	n = make_frame(f, sizeof(f), 2, 3, 5);
	memcpy(stream + len, f, n);
	len += n;
	memcpy(stream + len, f, n / 2);
	len += n / 2;

	uint8_t *buf = malloc(WIM_FRAME_MAX_LEN);
	struct wim_frame_splitter sp;
	wim_splitter_init(&sp, buf, WIM_FRAME_MAX_LEN);
	uint32_t seqs[8];
	int got = 0;
	/* feed in awkward 7-byte pieces */
	for (size_t pos = 0; pos < len;) {
		size_t avail;
		uint8_t *dst = wim_splitter_space(&sp, &avail);
		size_t k = len - pos < 7 ? len - pos : 7;
		if (k > avail)
			k = avail;
		memcpy(dst, stream + pos, k);
		wim_splitter_commit(&sp, k);
		pos += k;
		struct wim_frame_view v;
		while (wim_splitter_next(&sp, &v))
			seqs[got++] = v.h.seq;
	}
	assert_int_equal(got, 2);
	assert_int_equal(seqs[0], 0);
	assert_int_equal(seqs[1], 2);
	assert_int_equal(sp.c.frames_ok, 2);
	assert_int_equal(sp.c.bad_crc, 1);
	assert_true(sp.c.bytes_skipped >= 7 + n + 6);
	free(buf);
}

static void resync_edges(void **state)
{
	const uint8_t *s = (const uint8_t *)"abWIMFcd";
	assert_int_equal(wim_frame_resync(s, 8, 0), 2);
	assert_int_equal(wim_frame_resync(s, 8, 3), 5); /* nothing: keep last 3 bytes */
	assert_int_equal(wim_frame_resync(s, 2, 0), 0);
	assert_int_equal(wim_frame_resync((const uint8_t *)"xxxxxWIM", 8, 0), 5);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(round_trip),
		cmocka_unit_test(graded_failures),
		cmocka_unit_test(splitter_resyncs),
		cmocka_unit_test(resync_edges),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
