/* cmd_convert.c: wim-sim convert: a capture to CSV (one stream, metadata in a comment line)
 * and CSV back to a capture (re-framed, new sequence numbers and CRCs). */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <stdlib.h>
#include <string.h>

#include "tool.h"
#include "wim/capture.h"

static const char usage_convert[] = "usage: wim-sim convert [--stream ID] [--frame-samples N] IN OUT\n"
				    "  capture -> CSV when OUT ends in .csv, CSV -> capture when IN does\n";

static int ends_with(const char *s, const char *suffix)
{
	size_t a = strlen(s), b = strlen(suffix);
	return a >= b && !strcmp(s + a - b, suffix);
}

static int capture_to_csv(FILE *in, FILE *out, long want_stream)
{
	struct wim_capture_reader r;
	struct wim_diag d = { 0 };
	int e = wim_capture_reader_open(&r, in, &d);
	if (e)
		return diag_error(&d);
	struct wim_capture_meta *m = &r.meta;
	const struct wim_stream_meta *sm = want_stream >= 0 ? wim_meta_find_stream(m, (uint32_t)want_stream)
							    : (m->n_streams ? &m->streams[0] : NULL);
	if (!sm) {
		fprintf(stderr, "wim-sim: the capture has no stream %ld\n", want_stream);
		wim_capture_reader_close(&r);
		return 1;
	}
	/* the CSV holds one stream: its metadata says so */
	struct wim_capture_meta *one = malloc(sizeof(*one));
	*one = *m;
	one->n_streams = 1;
	one->streams[0] = *sm;
	char *json = wim_meta_to_json(one);
	free(one);
	fprintf(out, "# wim-meta: %s\nt_s", json);
	free(json);
	for (int c = 0; c < sm->n_channels; c++)
		fprintf(out, ",%s", sm->ch[c].name);
	fputc('\n', out);
	struct wim_frame_view v;
	while ((e = wim_capture_read(&r, &v)) == 1) {
		if (v.h.type != WIM_FRAME_SAMPLES || v.h.stream_id != sm->stream_id)
			continue;
		if (v.h.channel_count != sm->n_channels) {
			fprintf(stderr, "wim-sim: frame %" PRIu32 " has %u channels, metadata %d\n", v.h.seq,
				v.h.channel_count, sm->n_channels);
			e = -EBADMSG;
			break;
		}
		for (unsigned k = 0; k < v.h.samples_per_channel; k++) {
			int64_t t = wim_frame_sample_t_ns(&v.h, k);
			int64_t sec = t / 1000000000, ns = t % 1000000000;
			if (ns < 0) {
				ns += 1000000000;
				sec--;
			}
			fprintf(out, "%" PRId64 ".%09" PRId64, sec, ns);
			for (unsigned c = 0; c < v.h.channel_count; c++) {
				if (v.h.encoding == WIM_ENC_F32_KN)
					fprintf(out, ",%.9g", (double)wim_frame_get_f32(&v, k, c));
				else
					fprintf(out, ",%" PRId32, wim_frame_get_i32(&v, k, c));
			}
			fputc('\n', out);
		}
	}
	uint64_t skipped = r.sp.c.bytes_skipped;
	wim_capture_reader_close(&r);
	if (e < 0) {
		fprintf(stderr, "wim-sim: reading the capture: %s\n", wim_strerror(e));
		return 1;
	}
	if (skipped)
		fprintf(stderr, "wim-sim: warning: %" PRIu64 " damaged bytes skipped\n", skipped);
	return ferror(out) ? 1 : 0;
}

static int write_frame(struct wim_capture_writer *w, const struct wim_stream_meta *sm, int64_t t0, int n,
		       const float *buf, const double *scale)
{
	struct wim_frame_header h = { .stream_id = sm->stream_id,
				      .t0_ns = t0,
				      .sample_rate_hz = sm->sample_rate_hz,
				      .channel_count = (uint16_t)sm->n_channels,
				      .samples_per_channel = (uint16_t)n,
				      .encoding = (uint8_t)sm->encoding };
	return wim_capture_write_values(w, &h, buf, scale);
}

static int csv_to_capture(FILE *in, FILE *out, int frame_samples)
{
	size_t cap = 1 << 20;
	char *line = malloc(cap);
	int ret = 1, lineno = 0;
	struct wim_capture_meta *m = calloc(1, sizeof(*m));
	float *buf = NULL;
	struct wim_capture_writer w = { 0 };
	int writer_open = 0;
	if (!line || !m)
		goto out;
	struct wim_diag d = { 0 };
	if (!fgets(line, (int)cap, in) || strncmp(line, "# wim-meta: ", 12)) {
		fprintf(stderr, "wim-sim: CSV line 1: expected '# wim-meta: {...}'\n");
		goto out;
	}
	lineno = 1;
	if (wim_meta_from_json(line + 12, strlen(line + 12), m, &d)) {
		fprintf(stderr, "wim-sim: CSV line 1: %s\n", d.msg);
		goto out;
	}
	if (m->n_streams != 1) {
		fprintf(stderr, "wim-sim: CSV line 1: the metadata must describe exactly one stream\n");
		goto out;
	}
	struct wim_stream_meta *sm = &m->streams[0];
	if (!fgets(line, (int)cap, in) || strncmp(line, "t_s,", 4)) {
		fprintf(stderr, "wim-sim: CSV line 2: expected the header 't_s,<channels>'\n");
		goto out;
	}
	lineno = 2;
	int nc = sm->n_channels;
	buf = malloc(sizeof(float) * (size_t)nc * (size_t)frame_samples);
	if (!buf || wim_capture_writer_open(&w, out, m))
		goto out;
	writer_open = 1;
	double scale[WIM_MAX_STREAM_CHANNELS];
	for (int c = 0; c < nc; c++)
		scale[c] = sm->ch[c].scale;
	int n = 0;
	int64_t t0 = 0;
	while (fgets(line, (int)cap, in)) {
		lineno++;
		char *p = line, *end;
		long long sec = strtoll(p, &end, 10);
		long long ns = 0;
		if (*end == '.') {
			p = end + 1;
			char frac[10] = "000000000";
			size_t k = 0;
			while (p[k] >= '0' && p[k] <= '9' && k < 9) {
				frac[k] = p[k];
				k++;
			}
			ns = strtoll(frac, NULL, 10);
			end = p + k;
			while (*end >= '0' && *end <= '9')
				end++;
		}
		if (end == line || *end != ',') {
			fprintf(stderr, "wim-sim: CSV line %d: bad time\n", lineno);
			goto out;
		}
		int64_t t = (int64_t)sec * 1000000000LL + (sec < 0 ? -ns : ns);
		if (n == 0)
			t0 = t;
		p = end;
		for (int c = 0; c < nc; c++) {
			if (*p != ',') {
				fprintf(stderr, "wim-sim: CSV line %d: expected %d values\n", lineno, nc);
				goto out;
			}
			double v = strtod(p + 1, &end);
			if (end == p + 1) {
				fprintf(stderr, "wim-sim: CSV line %d: value %d is not a number\n", lineno,
					c + 1);
				goto out;
			}
			/* int32 channels are stored as counts in the CSV: back to engineering units */
			buf[(size_t)n * nc + c] =
				(float)(sm->encoding == WIM_ENC_I32_COUNTS ? v * scale[c] : v);
			p = end;
		}
		if (++n == frame_samples) {
			if (write_frame(&w, sm, t0, n, buf, scale))
				goto out;
			n = 0;
		}
	}
	if (n > 0 && write_frame(&w, sm, t0, n, buf, scale))
		goto out;
	ret = 0;
out:
	if (writer_open && wim_capture_writer_close(&w))
		ret = 1;
	free(buf);
	free(m);
	free(line);
	return ret;
}

int cmd_convert(int argc, char **argv)
{
	long stream = -1, frame_samples = 250;
	static const struct option opts[] = { { "stream", required_argument, 0, 's' },
					      { "frame-samples", required_argument, 0, 'f' },
					      { "help", no_argument, 0, 'h' },
					      { 0, 0, 0, 0 } };
	optind = 1;
	int c;
	char *end;
	while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		if (c == 's') {
			stream = strtol(optarg, &end, 10);
			if (*end || stream < 0)
				return usage_error(usage_convert, "--stream needs a stream id");
		} else if (c == 'f') {
			frame_samples = strtol(optarg, &end, 10);
			if (*end || frame_samples < 1 || frame_samples > 65535)
				return usage_error(usage_convert, "--frame-samples needs 1..65535");
		} else if (c == 'h') {
			fputs(usage_convert, stdout);
			return 0;
		} else {
			return usage_error(usage_convert, "bad option");
		}
	}
	if (argc - optind != 2)
		return usage_error(usage_convert, "convert needs IN and OUT");
	const char *inp = argv[optind], *outp = argv[optind + 1];
	int to_csv = ends_with(outp, ".csv"), from_csv = ends_with(inp, ".csv");
	if (to_csv == from_csv)
		return usage_error(usage_convert, "exactly one of IN and OUT must end in .csv");
	FILE *in = fopen(inp, from_csv ? "r" : "rb");
	if (!in) {
		fprintf(stderr, "wim-sim: %s: %s\n", inp, strerror(errno));
		return 1;
	}
	FILE *out = fopen(outp, to_csv ? "w" : "wb");
	if (!out) {
		fprintf(stderr, "wim-sim: %s: %s\n", outp, strerror(errno));
		fclose(in);
		return 1;
	}
	int r = to_csv ? capture_to_csv(in, out, stream) : csv_to_capture(in, out, (int)frame_samples);
	fclose(in);
	if (fclose(out) != 0)
		r = 1;
	return r;
}
