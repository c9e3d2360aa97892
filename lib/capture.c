/* capture.c: the frame splitter for byte streams and the capture file reader/writer. */
#include "wim/capture.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void wim_splitter_init(struct wim_frame_splitter *s, uint8_t *buf, size_t cap)
{
	memset(s, 0, sizeof(*s));
	s->buf = buf;
	s->cap = cap;
}

uint8_t *wim_splitter_space(struct wim_frame_splitter *s, size_t *ret_avail)
{
	if (s->off > 0) {
		memmove(s->buf, s->buf + s->off, s->len - s->off);
		s->len -= s->off;
		s->off = 0;
	}
	*ret_avail = s->cap - s->len;
	return s->buf + s->len;
}

void wim_splitter_commit(struct wim_frame_splitter *s, size_t n)
{
	s->len += n;
}

static void skip_bad(struct wim_frame_splitter *s)
{
	size_t next = wim_frame_resync(s->buf, s->len, s->off + 1);
	s->c.bytes_skipped += next - s->off;
	s->off = next;
}

int wim_splitter_next(struct wim_frame_splitter *s, struct wim_frame_view *ret)
{
	for (;;) {
		size_t need = 0;
		enum wim_decode_status st = wim_frame_decode(s->buf + s->off, s->len - s->off, ret, &need);
		switch (st) {
		case WIM_DECODE_OK:
			s->off += ret->frame_len;
			s->c.frames_ok++;
			return 1;
		case WIM_DECODE_SHORT:
			if (need > s->cap) { /* cannot ever fit: treat as garbage */
				s->c.insane++;
				skip_bad(s);
				continue;
			}
			return 0;
		case WIM_DECODE_BAD_MAGIC:
			s->c.bad_magic++;
			break;
		case WIM_DECODE_BAD_VERSION:
			s->c.bad_version++;
			break;
		case WIM_DECODE_BAD_CRC:
			s->c.bad_crc++;
			break;
		case WIM_DECODE_INSANE:
			s->c.insane++;
			break;
		}
		skip_bad(s);
		if (s->len - s->off < 4)
			return 0;
	}
}

int wim_meta_frame_encode(const struct wim_capture_meta *m, uint8_t **ret_buf, size_t *ret_len)
{
	char *json = wim_meta_to_json(m);
	if (!json)
		return -EINVAL;
	size_t jl = strlen(json);
	if (jl > WIM_FRAME_MAX_PAYLOAD) {
		free(json);
		return -E2BIG;
	}
	struct wim_frame_header h = {
		.version = WIM_FRAME_VERSION,
		.type = WIM_FRAME_META,
		.encoding = WIM_ENC_JSON,
		.payload_len = (uint32_t)jl,
	};
	size_t cap = wim_frame_len(h.payload_len);
	uint8_t *buf = malloc(cap);
	int r = -ENOMEM;
	if (buf && (r = wim_frame_encode(&h, json, buf, cap, ret_len)) == 0)
		*ret_buf = buf;
	else
		free(buf);
	free(json);
	return r;
}

int wim_capture_writer_open(struct wim_capture_writer *w, FILE *f, const struct wim_capture_meta *m)
{
	memset(w, 0, sizeof(*w));
	w->f = f;
	w->n_streams = m->n_streams;
	for (int i = 0; i < m->n_streams; i++)
		w->stream_ids[i] = m->streams[i].stream_id;
	uint8_t *mf;
	size_t ml;
	int r = wim_meta_frame_encode(m, &mf, &ml);
	if (r)
		return r;
	r = wim_capture_write_raw(w, mf, ml);
	free(mf);
	return r;
}

int wim_capture_write_raw(struct wim_capture_writer *w, const uint8_t *frame, size_t len)
{
	if (fwrite(frame, 1, len, w->f) != len)
		return -EIO;
	w->bytes_written += len;
	return 0;
}

int wim_frame_encode_values(const struct wim_frame_header *hin, const float *values, const double *scale,
			    uint8_t *buf, size_t cap, size_t *ret_len)
{
	struct wim_frame_header h = *hin;
	h.version = WIM_FRAME_VERSION;
	h.type = WIM_FRAME_SAMPLES;
	size_t n = (size_t)h.channel_count * h.samples_per_channel;
	h.payload_len = (uint32_t)(n * 4u);
	if (n == 0 || h.channel_count > WIM_FRAME_MAX_CHANNELS || h.payload_len > WIM_FRAME_MAX_PAYLOAD)
		return -EINVAL;
	if (cap < wim_frame_len(h.payload_len))
		return -ENOSPC;
	/* encode the payload in place after the header, then let the codec frame it */
	uint8_t *pl = buf + WIM_FRAME_HEADER_LEN;
	for (size_t i = 0; i < n; i++) {
		uint32_t u;
		if (h.encoding == WIM_ENC_I32_COUNTS) {
			double c = values[i] / scale[i % h.channel_count];
			int32_t v = isfinite(c) ? (int32_t)fmax(fmin(llround(c), INT32_MAX), INT32_MIN)
						: INT32_MIN;
			u = (uint32_t)v;
		} else {
			memcpy(&u, &values[i], 4);
		}
		pl[4 * i] = (uint8_t)u;
		pl[4 * i + 1] = (uint8_t)(u >> 8);
		pl[4 * i + 2] = (uint8_t)(u >> 16);
		pl[4 * i + 3] = (uint8_t)(u >> 24);
	}
	return wim_frame_encode(&h, pl, buf, cap, ret_len);
}

static int stream_index(const struct wim_capture_writer *w, uint32_t stream_id)
{
	for (int i = 0; i < w->n_streams; i++)
		if (w->stream_ids[i] == stream_id)
			return i;
	return -1;
}

static int ensure_buf(struct wim_capture_writer *w, size_t need)
{
	if (need <= w->frame_cap)
		return 0;
	uint8_t *nb = realloc(w->frame_buf, need);
	if (!nb)
		return -ENOMEM;
	w->frame_buf = nb;
	w->frame_cap = need;
	return 0;
}

int wim_capture_write_values(struct wim_capture_writer *w, const struct wim_frame_header *hin,
			     const float *values, const double *scale)
{
	int si = stream_index(w, hin->stream_id);
	if (si < 0)
		return -EINVAL;
	struct wim_frame_header h = *hin;
	h.seq = w->seq[si];
	size_t need = wim_frame_len((uint32_t)h.channel_count * h.samples_per_channel * 4u);
	int r = ensure_buf(w, need);
	size_t n;
	if (r || (r = wim_frame_encode_values(&h, values, scale, w->frame_buf, w->frame_cap, &n)))
		return r;
	w->seq[si]++;
	return wim_capture_write_raw(w, w->frame_buf, n);
}

int wim_capture_write_f32(struct wim_capture_writer *w, uint32_t stream_id, int64_t t0_ns, uint32_t rate_hz,
			  unsigned nc, unsigned ns, const float *samples, uint8_t flags)
{
	if (nc == 0 || nc > WIM_FRAME_MAX_CHANNELS || ns == 0 || ns > UINT16_MAX)
		return -EINVAL;
	struct wim_frame_header h = {
		.stream_id = stream_id,
		.t0_ns = t0_ns,
		.sample_rate_hz = rate_hz,
		.channel_count = (uint16_t)nc,
		.samples_per_channel = (uint16_t)ns,
		.encoding = WIM_ENC_F32_KN,
		.flags = flags,
	};
	return wim_capture_write_values(w, &h, samples, NULL);
}

int wim_capture_writer_close(struct wim_capture_writer *w)
{
	free(w->frame_buf);
	w->frame_buf = NULL;
	w->frame_cap = 0;
	return fflush(w->f) == 0 ? 0 : -EIO;
}

static int fill(struct wim_capture_reader *r)
{
	size_t avail;
	uint8_t *p = wim_splitter_space(&r->sp, &avail);
	if (avail == 0)
		return 0;
	size_t n = fread(p, 1, avail, r->f);
	wim_splitter_commit(&r->sp, n);
	if (n == 0) {
		if (ferror(r->f))
			return -EIO;
		r->eof = true;
	}
	return 0;
}

int wim_capture_read(struct wim_capture_reader *r, struct wim_frame_view *ret)
{
	for (;;) {
		if (wim_splitter_next(&r->sp, ret))
			return 1;
		if (r->eof) {
			/* whatever is left cannot become a frame: a truncated tail */
			r->sp.c.bytes_skipped += r->sp.len - r->sp.off;
			r->sp.off = r->sp.len;
			return 0;
		}
		int e = fill(r);
		if (e)
			return e;
	}
}

int wim_capture_reader_open(struct wim_capture_reader *r, FILE *f, struct wim_diag *diag)
{
	memset(r, 0, sizeof(*r));
	r->f = f;
	uint8_t *buf = malloc(WIM_FRAME_MAX_LEN + 65536);
	if (!buf)
		return -ENOMEM;
	wim_splitter_init(&r->sp, buf, WIM_FRAME_MAX_LEN + 65536);
	struct wim_frame_view v;
	int e = wim_capture_read(r, &v);
	if (e < 0)
		goto fail;
	if (e == 0 || v.h.type != WIM_FRAME_META || r->sp.c.bytes_skipped != 0) {
		e = wim_diag_set(diag, -EBADMSG, NULL, 0, 0,
				 "not a capture: it does not start with a metadata frame");
		goto fail;
	}
	e = wim_meta_from_json((const char *)v.payload, v.h.payload_len, &r->meta, diag);
	if (e)
		goto fail;
	return 0;
fail:
	free(buf);
	r->sp.buf = NULL;
	return e;
}

void wim_capture_reader_close(struct wim_capture_reader *r)
{
	free(r->sp.buf);
	r->sp.buf = NULL;
}
