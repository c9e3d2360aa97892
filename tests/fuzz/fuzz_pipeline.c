/* fuzz_pipeline.c: fuzz target for the correction stage. The input is read as a series of
 * frames for a two-lane station: each begins with a 12-byte control block (stream, frame
 * length, sequence step, clock step, rate, encoding, flags, channel count) and the bytes after
 * it are the samples, one byte a value (NaN, infinities and huge values included), repeated
 * to fill the frame. The frames are encoded as on the wire, decoded and pushed through
 * wim_pipeline_push, then flushed: the stage must never crash, read out of bounds or overflow,
 * and every record it emits must serialise. */
#include <math.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "wim/capture.h"
#include "wim/config.h"
#include "wim/pipeline.h"
#include "wim/record.h"
#include "wim/stream.h"

#include "../unit/rig_channels.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define LANE(l, y0)                                                                                          \
	"  - lane: " #l "\n"                                                                                 \
	"    joint: {segment_y0_m: " #y0 "}\n"                                                               \
	"    modes: [{f_hz: 109.0, zeta: 0.0165}, {f_hz: 130, zeta: 0.0205}, {f_hz: 139, zeta: "             \
	"0.0227}]\n" LANE_CHANNELS(l)

static const char config_text[] = "station: {id: FUZZ}\n"
				  "processing: {max_event_s: 2}\n"
				  "lanes:\n" LANE(1, 0.0) LANE(2, 3.75);

static void on_vehicle(void *ctx, const struct wim_vehicle_record *r, const struct wim_snippet *sn, int n)
{
	(void)sn;
	(void)n;
	char *j = wim_record_to_json(r);
	if (!j)
		abort();
	*(size_t *)ctx += strlen(j);
	free(j);
}

static float value(uint8_t b, unsigned ch)
{
	switch (b) {
	case 0x80:
		return NAN;
	case 0x81:
		return INFINITY;
	case 0x82:
		return -1e30f;
	default:
		return ch == 6 ? 50.0f + 0.1f * (int8_t)b : 0.7f * (int8_t)b;
	}
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct wim_config cfg;
	static int loaded;
	if (!loaded) {
		struct wim_diag d = { 0 };
		if (wim_config_load_string("fuzz.yaml", config_text, strlen(config_text), &cfg, &d)) {
			fprintf(stderr, "fuzz_pipeline: %s\n", d.msg);
			abort();
		}
		loaded = 1;
	}
	size_t out = 0;
	struct wim_pipeline *p;
	struct wim_pipeline_sink sink = { .ctx = &out, .vehicle = on_vehicle };
	struct wim_diag d = { 0 };
	if (wim_pipeline_create(&cfg, &sink, &p, &d))
		abort();
	static const uint32_t rates[] = { 5000, 1000, 10000, 100, 5000, 20000, 7, 5000 };
	uint32_t seq[3] = { 0, 0, 0 };
	/* the harness's own clock wraps (unsigned): any int64 reaches the pipeline */
	uint64_t t_ns[3] = { 1780000000000000000ULL, 1780000000000000000ULL, 1780000000000000000ULL };
	size_t off = 0;
	static float vals[8 * 4096];
	static uint8_t buf[WIM_FRAME_HEADER_LEN + sizeof(vals) + WIM_FRAME_TRAILER_LEN];
	while (off + 12 <= size) {
		const uint8_t *c = data + off;
		off += 12;
		int s = c[0] % 3; /* 0, 1: lanes 1 and 2; 2: a stream nobody configured */
		unsigned spc = 1 + ((unsigned)c[1] | (unsigned)c[2] << 8) % 4096;
		unsigned nc = 6 + c[11] % 3; /* 6 is too narrow for the lane */
		struct wim_frame_header h = {
			.stream_id = s == 2 ? 9 : (uint32_t)s + 1,
			.sample_rate_hz = rates[c[8] % 8],
			.channel_count = (uint16_t)nc,
			.samples_per_channel = (uint16_t)spc,
			.encoding = c[9] & 1 ? WIM_ENC_I32_COUNTS : WIM_ENC_F32_KN,
			.flags = c[10] & 3,
		};
		/* sequence: the next one mostly; duplicates, reordering and jumps of any size */
		int8_t step = (int8_t)c[3];
		if (step == -128)
			seq[s] += (uint32_t)c[4] << 24 | (uint32_t)c[5] << 16 | (uint32_t)c[6] << 8 | c[7];
		else if (step > 4 || step < -4)
			seq[s] += 1;
		else
			seq[s] += (uint32_t)(int32_t)step;
		h.seq = seq[s];
		/* clock: on time mostly; jumps of up to ±2^31 ms, or to anywhere */
		int32_t jump = (int32_t)((uint32_t)c[4] | (uint32_t)c[5] << 8 | (uint32_t)c[6] << 16 |
					 (uint32_t)c[7] << 24);
		if ((c[10] & 0xf0) == 0x10)
			t_ns[s] += (uint64_t)((int64_t)jump * 1000000);
		else if ((c[10] & 0xf0) == 0x20)
			t_ns[s] = (uint64_t)jump << 32 | (uint32_t)jump;
		h.t0_ns = (int64_t)t_ns[s];
		t_ns[s] += (uint64_t)spc * (1000000000ULL / h.sample_rate_hz);
		size_t n_bytes = size - off < 4096 ? size - off : 4096;
		for (unsigned k = 0; k < spc; k++)
			for (unsigned ch = 0; ch < nc; ch++) {
				size_t i = (size_t)k * nc + ch;
				vals[i] = n_bytes ? value(data[off + i % n_bytes], ch) : 0;
			}
		off += n_bytes < 64 ? n_bytes : 64;
		size_t n;
		static const double scale[8] = { 1, 1, 1, 1, 1, 1, 1, 1 }; /* counts: as configured */
		if (wim_frame_encode_values(&h, vals, scale, buf, sizeof(buf), &n) != 0)
			continue;
		struct wim_frame_view v;
		if (wim_frame_decode(buf, n, &v, NULL) != WIM_DECODE_OK)
			continue;
		wim_pipeline_push(p, &v);
	}
	wim_pipeline_flush(p);
	struct wim_pipeline_health hl;
	wim_pipeline_get_health(p, &hl);
	wim_pipeline_free(p);
	return 0;
}
