/* wim/capture.h: capture files (a metadata frame followed by sample frames) and the
 * incremental frame splitter that every byte-stream input (file, TCP) goes through. */
#ifndef WIM_CAPTURE_H
#define WIM_CAPTURE_H

#include <stdio.h>

#include "wim/meta.h"
#include "wim/stream.h"

/* Counters of a byte stream's health, kept by the splitter. */
struct wim_stream_counters {
	uint64_t frames_ok;
	uint64_t bytes_skipped; /* bytes discarded while resynchronising */
	uint64_t bad_magic;
	uint64_t bad_version;
	uint64_t bad_crc;
	uint64_t insane;
};

/* Splits a byte stream into frames. The caller owns buf (at least WIM_FRAME_MAX_LEN bytes is
 * enough for any valid frame); no allocation after init. */
struct wim_frame_splitter {
	uint8_t *buf;
	size_t cap;
	size_t len; /* bytes held */
	size_t off; /* start of unparsed data */
	struct wim_stream_counters c;
};

void wim_splitter_init(struct wim_frame_splitter *s, uint8_t *buf, size_t cap);
/* Where to write the next bytes, and how many fit (compacts the buffer first). */
uint8_t *wim_splitter_space(struct wim_frame_splitter *s, size_t *ret_avail);
void wim_splitter_commit(struct wim_frame_splitter *s, size_t n);
/* Next complete valid frame: 1 and *ret filled (valid until the next call to space/commit),
 * 0 if more bytes are needed. Bad bytes are skipped and counted. */
int wim_splitter_next(struct wim_frame_splitter *s, struct wim_frame_view *ret);

/* Capture writer: writes the metadata frame at open, then sample frames. */
struct wim_capture_writer {
	FILE *f;
	uint32_t seq[WIM_MAX_STREAMS];
	uint32_t stream_ids[WIM_MAX_STREAMS];
	int n_streams;
	uint8_t *frame_buf;
	size_t frame_cap;
	uint64_t bytes_written;
};

int wim_capture_writer_open(struct wim_capture_writer *w, FILE *f, const struct wim_capture_meta *m);
/* Write one frame of ns samples x nc channels (interleaved float32, engineering units). */
int wim_capture_write_f32(struct wim_capture_writer *w, uint32_t stream_id, int64_t t0_ns, uint32_t rate_hz,
			  unsigned nc, unsigned ns, const float *samples, uint8_t flags);
/* Write one samples frame described by h (stream_id, t0_ns, rate, geometry, encoding, flags;
 * seq and payload_len are filled in) from engineering values; for int32 encoding each value
 * is stored as round(value / scale[channel]). */
int wim_capture_write_values(struct wim_capture_writer *w, const struct wim_frame_header *h,
			     const float *values, const double *scale);
/* Encode a samples frame from engineering values into buf (the same rules), e.g. for UDP. */
int wim_frame_encode_values(const struct wim_frame_header *h, const float *values, const double *scale,
			    uint8_t *buf, size_t cap, size_t *ret_len);
/* Write an already-encoded frame (used by converters and forwarding). */
int wim_capture_write_raw(struct wim_capture_writer *w, const uint8_t *frame, size_t len);
/* Flush; does not close the FILE. */
int wim_capture_writer_close(struct wim_capture_writer *w);

/* Capture reader: reads frames sequentially with bounded memory. */
struct wim_capture_reader {
	FILE *f;
	struct wim_frame_splitter sp;
	struct wim_capture_meta meta;
	bool eof;
};

/* Opens and reads the metadata frame; -EBADMSG (with diag) if the file does not start with one. */
int wim_capture_reader_open(struct wim_capture_reader *r, FILE *f, struct wim_diag *diag);
/* 1: a frame in *ret; 0: end of file; <0: read error. */
int wim_capture_read(struct wim_capture_reader *r, struct wim_frame_view *ret);
void wim_capture_reader_close(struct wim_capture_reader *r);

/* Build a metadata frame (JSON payload) into a malloc'd buffer. */
int wim_meta_frame_encode(const struct wim_capture_meta *m, uint8_t **ret_buf, size_t *ret_len);

#endif
