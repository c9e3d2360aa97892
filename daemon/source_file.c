/* source_file.c: a capture file as a source, for replays and tests: paced by the frames'
 * timestamps (rate 1 is real time, 10 ten times faster) or as fast as the processing thread
 * takes them (rate 0: it waits for room rather than dropping, a file loses nothing by
 * waiting). At the end it is finished, or starts again with times and sequence numbers
 * shifted so the pipeline sees one continuous stream. A restart resumes where it was. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "log.h"
#include "source_common.h"
#include "wim/capture.h"
#include "wim/stream.h"

struct stream_span {
	uint32_t stream_id;
	uint32_t frames; /* samples frames per pass */
	int64_t last_end_ns; /* end of its last frame in the file */
};

struct file_priv {
	uint8_t *buf; /* the splitter's buffer */
	size_t cap;
	long offset; /* bytes of the file consumed (resume point) */
	int pass; /* 0 the first time through */
	bool have_first;
	int64_t first_t0_ns, span_ns;
	int n_streams;
	struct stream_span streams[WIM_MAX_STREAMS];
	/* pacing: data time t plays at wall time wall0 + (t - t0) / rate */
	int64_t pace_t0_ns, pace_wall0_ns;
	bool paced_started;
	uint64_t oversize;
	struct wim_stream_counters total;
	bool has_thread; /* started and not yet joined */
};

static struct stream_span *span_of(struct file_priv *p, uint32_t id)
{
	for (int i = 0; i < p->n_streams; i++)
		if (p->streams[i].stream_id == id)
			return &p->streams[i];
	if (p->n_streams == WIM_MAX_STREAMS)
		return NULL;
	struct stream_span *sp = &p->streams[p->n_streams++];
	memset(sp, 0, sizeof(*sp));
	sp->stream_id = id;
	return sp;
}

static int64_t frame_end_ns(const struct wim_frame_header *h)
{
	return h->sample_rate_hz ? wim_frame_sample_t_ns(h, h->samples_per_channel) : h->t0_ns;
}

/* Wait until the frame's time is due; true if asked to stop. */
static bool pace(struct wimd_source *s, struct file_priv *p, int64_t t0_ns)
{
	if (s->cfg.rate <= 0)
		return false;
	if (!p->paced_started) {
		p->paced_started = true;
		p->pace_t0_ns = t0_ns;
		p->pace_wall0_ns = wimd_mono_ns();
		return false;
	}
	int64_t due = p->pace_wall0_ns + (int64_t)((double)(t0_ns - p->pace_t0_ns) / s->cfg.rate);
	return wimd_source_sleep_until(s, due, true);
}

/* Queue one frame; on later passes with its time and sequence shifted. 1 sent, 0 skipped,
 * -ECANCELED stopping. */
static int send_frame(struct wimd_source *s, struct file_priv *p, const struct wim_frame_view *v)
{
	bool wait = s->cfg.rate <= 0;
	if (v->h.type == WIM_FRAME_META && p->pass > 0)
		return 0; /* the stream description does not change between passes */
	if (v->frame_len > s->queue.slot_size) {
		p->oversize++;
		return 0;
	}
	struct wim_frame_header h = v->h;
	struct stream_span *sp = NULL;
	if (h.type == WIM_FRAME_SAMPLES) {
		sp = span_of(p, h.stream_id);
		if (p->pass > 0) {
			h.t0_ns += (int64_t)p->pass * p->span_ns;
			h.seq += (uint32_t)p->pass * (sp ? sp->frames : 0);
		}
		if (pace(s, p, h.t0_ns))
			return -ECANCELED;
	}
	uint8_t *slot = wimd_source_reserve(s, wait);
	if (!slot && wait)
		return -ECANCELED;
	if (slot) {
		size_t len = v->frame_len;
		if (p->pass > 0 && h.type == WIM_FRAME_SAMPLES) {
			if (wim_frame_encode(&h, v->payload, slot, s->queue.slot_size, &len) < 0)
				return 0;
		} else {
			memcpy(slot, v->payload - WIM_FRAME_HEADER_LEN, len);
		}
		wimd_source_commit(s, len);
	} else {
		wimd_source_dropped(s);
	}
	if (p->pass == 0 && sp) {
		/* the first pass measures the capture for the shifts of the later ones */
		sp->frames++;
		sp->last_end_ns = frame_end_ns(&h);
		if (!p->have_first) {
			p->have_first = true;
			p->first_t0_ns = h.t0_ns;
		}
		if (sp->last_end_ns - p->first_t0_ns > p->span_ns)
			p->span_ns = sp->last_end_ns - p->first_t0_ns;
	}
	return 1;
}

static void publish_counters(struct wimd_source *s, struct file_priv *p, const struct wim_stream_counters *c)
{
	struct wim_stream_counters t = p->total;
	t.frames_ok += c->frames_ok;
	t.bytes_skipped += c->bytes_skipped;
	t.bad_magic += c->bad_magic;
	t.bad_version += c->bad_version;
	t.bad_crc += c->bad_crc;
	t.insane += c->insane;
	s->splitter = t;
	atomic_store_explicit(&s->stats.rejected,
			      t.bad_magic + t.bad_version + t.bad_crc + t.insane + p->oversize,
			      memory_order_relaxed);
}

/* One pass from p->offset to the end; 1 at the end of file, 0 stopped, <0 error. */
static int read_pass(struct wimd_source *s, struct file_priv *p, FILE *f)
{
	struct wim_frame_splitter sp;
	wim_splitter_init(&sp, p->buf, p->cap);
	long pos = p->offset; /* file position after the bytes held by the splitter */
	bool eof = false;
	int ret = 1;
	for (;;) {
		wimd_source_beat(s);
		if (wimd_source_stopping(s)) {
			ret = 0;
			break;
		}
		struct wim_frame_view v;
		if (wim_splitter_next(&sp, &v)) {
			if (send_frame(s, p, &v) == -ECANCELED) {
				/* resume at this frame next time */
				p->offset = pos - (long)(sp.len - sp.off) - (long)v.frame_len;
				ret = 0;
				break;
			}
			p->offset = pos - (long)(sp.len - sp.off);
			continue;
		}
		p->offset = pos - (long)(sp.len - sp.off);
		if (eof)
			break;
		size_t avail;
		uint8_t *dst = wim_splitter_space(&sp, &avail);
		size_t n = fread(dst, 1, avail, f);
		wim_splitter_commit(&sp, n);
		pos += (long)n;
		if (n == 0) {
			if (ferror(f)) {
				ret = -EIO;
				break;
			}
			eof = true;
		}
	}
	if (eof)
		sp.c.bytes_skipped += sp.len - sp.off; /* a truncated last frame */
	publish_counters(s, p, &sp.c);
	p->total = s->splitter; /* a resumed pass starts after what was counted */
	return ret;
}

static void *file_thread(void *arg)
{
	struct wimd_source *s = arg;
	struct file_priv *p = s->priv;
	const char *path = s->cfg.path;
	FILE *f = fopen(path, "rb");
	if (!f) {
		log_error("acq", "source %s: cannot open capture %s: %s", s->cfg.name, path, strerror(errno));
		atomic_store(&s->stats.state, WIMD_SRC_DONE);
		atomic_store(&s->stats.finished, 1);
		return NULL;
	}
	if (p->offset > 0 && fseek(f, p->offset, SEEK_SET) < 0) {
		log_error("acq", "source %s: cannot seek in %s: %s", s->cfg.name, path, strerror(errno));
		goto close_file;
	}
	atomic_store(&s->stats.state, WIMD_SRC_RUNNING);
	if (p->offset == 0 && p->pass == 0)
		log_info("acq", "source %s: replaying %s (%s)", s->cfg.name, path,
			 s->cfg.rate > 0 ? "paced" : "as fast as possible");
	/* on a resumed pass, pacing starts over from the next frame */
	p->paced_started = false;
	for (;;) {
		int r = read_pass(s, p, f);
		if (r < 0) {
			log_error("acq", "source %s: read error in %s", s->cfg.name, path);
			break;
		}
		if (r == 0)
			goto close_file; /* stopped: resume later */
		if (!s->cfg.loop || p->span_ns <= 0)
			break;
		p->pass++;
		p->offset = 0;
		rewind(f);
		log_debug("acq", "source %s: pass %d", s->cfg.name, p->pass + 1);
	}
	log_notice("acq", "source %s: end of %s after %llu frames", s->cfg.name, path,
		   (unsigned long long)atomic_load(&s->stats.frames));
	atomic_store(&s->stats.state, WIMD_SRC_DONE);
	atomic_store(&s->stats.finished, 1);
close_file:
	fclose(f);
	return NULL;
}

static int file_start(struct wimd_source *s)
{
	struct file_priv *p = s->priv;
	if (atomic_load(&s->stats.finished))
		return 0; /* nothing left to read: no thread */
	int e = wimd_source_thread_start(s, file_thread);
	p->has_thread = e == 0;
	return e;
}

static void file_stop(struct wimd_source *s)
{
	struct file_priv *p = s->priv;
	if (!p->has_thread)
		return;
	wimd_source_thread_stop(s);
	p->has_thread = false;
}

static void file_destroy(struct wimd_source *s)
{
	struct file_priv *p = s->priv;
	if (p)
		free(p->buf);
	free(p);
	wimd_queue_destroy(&s->queue);
	free(s);
}

static const struct wimd_source_ops file_ops = {
	.kind = "file",
	.start = file_start,
	.stop = file_stop,
	.destroy = file_destroy,
};

int wimd_source_file_init(struct wimd_source *s)
{
	struct file_priv *p = calloc(1, sizeof(*p));
	if (!p)
		return -ENOMEM;
	int e = -ENOMEM;
	p->cap = 4 * WIMD_SLOT_MAX; /* few large reads; larger frames are graded insane */
	p->buf = malloc(p->cap);
	if (!p->buf)
		goto free_priv;
	e = wimd_source_queue_init(s, WIMD_SLOT_MAX);
	if (e)
		goto free_buf;
	s->ops = &file_ops;
	s->priv = p;
	return 0;

free_buf:
	free(p->buf);
free_priv:
	free(p);
	return e;
}
