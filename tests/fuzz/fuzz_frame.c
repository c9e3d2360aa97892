/* fuzz_frame.c: fuzz target for the frame decoder and the byte-stream splitter. The
 * decoder must never read out of bounds and every byte must end up in a frame or a counter. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "wim/capture.h"
#include "wim/stream.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct wim_frame_view v;
	size_t need;
	if (wim_frame_decode(data, size, &v, &need) == WIM_DECODE_OK) {
		if (v.h.type == WIM_FRAME_SAMPLES) {
			double *out = malloc(sizeof(double) * v.h.channel_count * v.h.samples_per_channel);
			if (out) {
				wim_frame_to_double(&v, NULL, NULL, out,
						    (size_t)v.h.channel_count * v.h.samples_per_channel);
				free(out);
			}
		}
	}
	static uint8_t *buf;
	if (!buf)
		buf = malloc(WIM_FRAME_MAX_LEN);
	struct wim_frame_splitter sp;
	wim_splitter_init(&sp, buf, WIM_FRAME_MAX_LEN);
	size_t pos = 0, frames_bytes = 0;
	while (pos < size) {
		size_t avail;
		uint8_t *dst = wim_splitter_space(&sp, &avail);
		size_t k = size - pos < 4096 ? size - pos : 4096;
		if (k > avail)
			k = avail;
		memcpy(dst, data + pos, k);
		wim_splitter_commit(&sp, k);
		pos += k;
		while (wim_splitter_next(&sp, &v))
			frames_bytes += v.frame_len;
	}
	/* conservation: everything consumed is either a frame or skipped */
	if (frames_bytes + sp.c.bytes_skipped != size - (sp.len - sp.off))
		abort();
	return 0;
}
