/* wim/stream.h: the raw stream format (docs/stream-format.md): framed, CRC-protected binary
 * records that a data-acquisition unit sends over UDP/TCP and a capture file stores.
 * All multi-byte fields are little-endian. The decoder never reads past the given buffer and
 * grades every failure, so a corrupt byte stream costs a counter, never a crash. */
#ifndef WIM_STREAM_H
#define WIM_STREAM_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define WIM_FRAME_MAGIC 0x464d4957u /* bytes 'W' 'I' 'M' 'F' */
#define WIM_FRAME_VERSION 1
#define WIM_FRAME_HEADER_LEN 40
#define WIM_FRAME_TRAILER_LEN 4 /* CRC-32 (zlib polynomial) over header and payload */
#define WIM_FRAME_MAX_PAYLOAD (1u << 20)
#define WIM_FRAME_MAX_CHANNELS 256
#define WIM_FRAME_MAX_RATE_HZ 1000000u
#define WIM_FRAME_MAX_LEN (WIM_FRAME_HEADER_LEN + WIM_FRAME_MAX_PAYLOAD + WIM_FRAME_TRAILER_LEN)

enum wim_frame_type {
	WIM_FRAME_SAMPLES = 1, /* interleaved samples of one stream */
	WIM_FRAME_META = 2, /* JSON metadata record (capture files start with one) */
};

enum wim_encoding {
	WIM_ENC_F32_KN = 1, /* float32, already in engineering units (kN, mm for gap) */
	WIM_ENC_I32_COUNTS = 2, /* int32 ADC counts; value = counts * scale + offset */
	WIM_ENC_JSON = 3, /* UTF-8 JSON text (metadata frames) */
};

/* Frame flags (bit set). */
#define WIM_FRAME_FLAG_DAQ_OVERRUN 0x01u /* the DAQ lost samples before this frame */
#define WIM_FRAME_FLAG_CLOCK_UNSYNC 0x02u /* the DAQ clock is not disciplined (no PTP/NTP lock) */

struct wim_frame_header {
	uint8_t version;
	uint8_t type; /* enum wim_frame_type */
	uint32_t stream_id; /* DAQ stream, one per lane segment usually */
	uint32_t seq; /* per stream, +1 per frame, wraps */
	int64_t t0_ns; /* time of the first sample, ns since the Unix epoch */
	uint32_t sample_rate_hz; /* 0 for metadata frames */
	uint16_t channel_count;
	uint16_t samples_per_channel;
	uint8_t encoding; /* enum wim_encoding */
	uint8_t flags;
	uint32_t payload_len; /* bytes */
};

enum wim_decode_status {
	WIM_DECODE_OK = 0,
	WIM_DECODE_SHORT, /* fewer bytes than the header or the announced frame */
	WIM_DECODE_BAD_MAGIC,
	WIM_DECODE_BAD_VERSION,
	WIM_DECODE_BAD_CRC,
	WIM_DECODE_INSANE, /* header values out of range or inconsistent */
};

/* A decoded frame: the header and a pointer into the caller's buffer. */
struct wim_frame_view {
	struct wim_frame_header h;
	const uint8_t *payload;
	size_t frame_len; /* header + payload + CRC */
};

const char *wim_decode_status_str(enum wim_decode_status s);

/* Decode the frame at buf[0..len). On WIM_DECODE_OK fills *ret. On WIM_DECODE_SHORT,
 * *ret_need (if not NULL) tells how many bytes the frame needs in total when that is known
 * from a sane header (0 otherwise). */
enum wim_decode_status wim_frame_decode(const uint8_t *buf, size_t len, struct wim_frame_view *ret,
					size_t *ret_need);

/* Offset of the next possible frame start (the magic) in buf[from..len), or len if none;
 * used to resynchronise a byte stream after a bad frame. */
size_t wim_frame_resync(const uint8_t *buf, size_t len, size_t from);

/* Encode a frame. payload_len and the sample geometry are taken from h; h->payload_len must
 * match. Returns 0 and the frame length in *ret_len, or -ENOSPC/-EINVAL. */
int wim_frame_encode(const struct wim_frame_header *h, const void *payload, uint8_t *buf, size_t cap,
		     size_t *ret_len);

static inline size_t wim_frame_len(uint32_t payload_len)
{
	return WIM_FRAME_HEADER_LEN + (size_t)payload_len + WIM_FRAME_TRAILER_LEN;
}

/* Sample accessors (payload is little-endian, interleaved: sample-major, channel-minor). */
float wim_frame_get_f32(const struct wim_frame_view *f, unsigned sample, unsigned channel);
int32_t wim_frame_get_i32(const struct wim_frame_view *f, unsigned sample, unsigned channel);

/* Convert the whole payload of a samples frame to doubles in engineering units, using
 * per-channel scale/offset for counts (scale/offset may be NULL for f32 frames).
 * out holds samples_per_channel * channel_count values, interleaved as in the frame. */
int wim_frame_to_double(const struct wim_frame_view *f, const double *scale, const double *offset,
			double *out, size_t out_len);

/* Time of sample k of a frame. */
static inline int64_t wim_frame_sample_t_ns(const struct wim_frame_header *h, uint32_t k)
{
	return h->t0_ns + (int64_t)((double)k * 1e9 / (double)h->sample_rate_hz + 0.5);
}

#endif
