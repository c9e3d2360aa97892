/* stream.c: encoder and graded, bounds-checked decoder of the raw frame format. */
#include "wim/stream.h"

#include <errno.h>
#include <libdeflate.h>
#include <string.h>

static inline uint16_t rd16(const uint8_t *p)
{
	return (uint16_t)(p[0] | (p[1] << 8));
}
static inline uint32_t rd32(const uint8_t *p)
{
	return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
static inline uint64_t rd64(const uint8_t *p)
{
	return (uint64_t)rd32(p) | ((uint64_t)rd32(p + 4) << 32);
}
static inline void wr16(uint8_t *p, uint16_t v)
{
	p[0] = (uint8_t)v;
	p[1] = (uint8_t)(v >> 8);
}
static inline void wr32(uint8_t *p, uint32_t v)
{
	for (int i = 0; i < 4; i++)
		p[i] = (uint8_t)(v >> (8 * i));
}
static inline void wr64(uint8_t *p, uint64_t v)
{
	wr32(p, (uint32_t)v);
	wr32(p + 4, (uint32_t)(v >> 32));
}

const char *wim_decode_status_str(enum wim_decode_status s)
{
	switch (s) {
	case WIM_DECODE_OK:
		return "ok";
	case WIM_DECODE_SHORT:
		return "short";
	case WIM_DECODE_BAD_MAGIC:
		return "bad magic";
	case WIM_DECODE_BAD_VERSION:
		return "bad version";
	case WIM_DECODE_BAD_CRC:
		return "bad crc";
	case WIM_DECODE_INSANE:
		return "insane header";
	}
	return "unknown";
}

static void parse_header(const uint8_t *p, struct wim_frame_header *h)
{
	h->version = p[4];
	h->type = p[5];
	h->stream_id = rd32(p + 8);
	h->seq = rd32(p + 12);
	h->t0_ns = (int64_t)rd64(p + 16);
	h->sample_rate_hz = rd32(p + 24);
	h->channel_count = rd16(p + 28);
	h->samples_per_channel = rd16(p + 30);
	h->encoding = p[32];
	h->flags = p[33];
	h->payload_len = rd32(p + 36);
}

static bool header_sane(const struct wim_frame_header *h, uint16_t header_len)
{
	if (header_len != WIM_FRAME_HEADER_LEN || h->payload_len > WIM_FRAME_MAX_PAYLOAD)
		return false;
	switch (h->type) {
	case WIM_FRAME_SAMPLES:
		if (h->encoding != WIM_ENC_F32_KN && h->encoding != WIM_ENC_I32_COUNTS)
			return false;
		if (h->sample_rate_hz == 0 || h->sample_rate_hz > WIM_FRAME_MAX_RATE_HZ)
			return false;
		if (h->channel_count == 0 || h->channel_count > WIM_FRAME_MAX_CHANNELS)
			return false;
		if (h->samples_per_channel == 0)
			return false;
		return (uint64_t)h->channel_count * h->samples_per_channel * 4u == h->payload_len;
	case WIM_FRAME_META:
		return h->encoding == WIM_ENC_JSON && h->payload_len > 0;
	default:
		return false;
	}
}

enum wim_decode_status wim_frame_decode(const uint8_t *buf, size_t len, struct wim_frame_view *ret,
					size_t *ret_need)
{
	if (ret_need)
		*ret_need = 0;
	if (len < 4)
		return WIM_DECODE_SHORT;
	if (rd32(buf) != WIM_FRAME_MAGIC)
		return WIM_DECODE_BAD_MAGIC;
	if (len < 6)
		return WIM_DECODE_SHORT;
	if (buf[4] != WIM_FRAME_VERSION)
		return WIM_DECODE_BAD_VERSION;
	if (len < WIM_FRAME_HEADER_LEN)
		return WIM_DECODE_SHORT;
	struct wim_frame_header h;
	parse_header(buf, &h);
	if (!header_sane(&h, rd16(buf + 6)))
		return WIM_DECODE_INSANE;
	size_t need = wim_frame_len(h.payload_len);
	if (len < need) {
		if (ret_need)
			*ret_need = need;
		return WIM_DECODE_SHORT;
	}
	uint32_t crc = libdeflate_crc32(0, buf, need - WIM_FRAME_TRAILER_LEN);
	if (crc != rd32(buf + need - WIM_FRAME_TRAILER_LEN))
		return WIM_DECODE_BAD_CRC;
	ret->h = h;
	ret->payload = buf + WIM_FRAME_HEADER_LEN;
	ret->frame_len = need;
	return WIM_DECODE_OK;
}

size_t wim_frame_resync(const uint8_t *buf, size_t len, size_t from)
{
	for (size_t i = from; i + 4 <= len; i++)
		if (buf[i] == 'W' && buf[i + 1] == 'I' && buf[i + 2] == 'M' && buf[i + 3] == 'F')
			return i;
	/* keep a tail of up to three bytes: it may be the start of the next magic */
	return len - from > 3 ? len - 3 : from;
}

int wim_frame_encode(const struct wim_frame_header *h, const void *payload, uint8_t *buf, size_t cap,
		     size_t *ret_len)
{
	if (!header_sane(h, WIM_FRAME_HEADER_LEN) || h->version != WIM_FRAME_VERSION)
		return -EINVAL;
	size_t n = wim_frame_len(h->payload_len);
	if (cap < n)
		return -ENOSPC;
	wr32(buf, WIM_FRAME_MAGIC);
	buf[4] = h->version;
	buf[5] = h->type;
	wr16(buf + 6, WIM_FRAME_HEADER_LEN);
	wr32(buf + 8, h->stream_id);
	wr32(buf + 12, h->seq);
	wr64(buf + 16, (uint64_t)h->t0_ns);
	wr32(buf + 24, h->sample_rate_hz);
	wr16(buf + 28, h->channel_count);
	wr16(buf + 30, h->samples_per_channel);
	buf[32] = h->encoding;
	buf[33] = h->flags;
	wr16(buf + 34, 0);
	wr32(buf + 36, h->payload_len);
	if (h->payload_len)
		memcpy(buf + WIM_FRAME_HEADER_LEN, payload, h->payload_len);
	wr32(buf + n - WIM_FRAME_TRAILER_LEN, libdeflate_crc32(0, buf, n - WIM_FRAME_TRAILER_LEN));
	*ret_len = n;
	return 0;
}

float wim_frame_get_f32(const struct wim_frame_view *f, unsigned sample, unsigned channel)
{
	uint32_t u = rd32(f->payload + 4u * ((size_t)sample * f->h.channel_count + channel));
	float v;
	memcpy(&v, &u, sizeof(v));
	return v;
}

int32_t wim_frame_get_i32(const struct wim_frame_view *f, unsigned sample, unsigned channel)
{
	return (int32_t)rd32(f->payload + 4u * ((size_t)sample * f->h.channel_count + channel));
}

int wim_frame_to_double(const struct wim_frame_view *f, const double *scale, const double *offset,
			double *out, size_t out_len)
{
	if (f->h.type != WIM_FRAME_SAMPLES)
		return -EINVAL;
	unsigned nc = f->h.channel_count, ns = f->h.samples_per_channel;
	if (out_len < (size_t)nc * ns)
		return -ENOSPC;
	const uint8_t *p = f->payload;
	if (f->h.encoding == WIM_ENC_F32_KN) {
		for (size_t i = 0; i < (size_t)nc * ns; i++) {
			uint32_t u = rd32(p + 4 * i);
			float v;
			memcpy(&v, &u, sizeof(v));
			out[i] = v;
		}
	} else {
		for (unsigned s = 0; s < ns; s++)
			for (unsigned c = 0; c < nc; c++) {
				size_t i = (size_t)s * nc + c;
				double v = (double)(int32_t)rd32(p + 4 * i);
				out[i] = v * (scale ? scale[c] : 1.0) + (offset ? offset[c] : 0.0);
			}
	}
	return 0;
}
