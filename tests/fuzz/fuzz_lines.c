/* fuzz_lines.c: fuzz target for the site set-up's JSON line readers: arbitrary bytes as a line
 * of a hammer log (wim_hammer_from_json) or of a response file (wim_response_from_json); a
 * response that parses is also prepared for deconvolution and its impulses computed, as
 * joint_model_fit --response and the correction stage do with it. The first byte picks. */
#include <stdint.h>
#include <stdlib.h>

#include "wim/calibrate.h"
#include "wim/response.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	if (size < 1)
		return 0;
	struct wim_diag d = { 0 };
	const char *line = (const char *)data + 1;
	if (data[0] & 1) {
		struct wim_hammer_hit h;
		if (wim_hammer_from_json(line, size - 1, &h, &d) == 0) {
			double f[64];
			wim_hammer_force(&h, h.t_ns, 5000, f, 64);
		}
		return 0;
	}
	struct wim_response r;
	struct wim_response_info info;
	if (wim_response_from_json(line, size - 1, &r, &info, &d) == 0) {
		struct wim_deconv *dc = NULL;
		if (wim_deconv_create(&r, 256, 0.1, 0, &dc) == 0)
			wim_deconv_free(dc);
		double *h = malloc(sizeof(double) * (size_t)r.n_out * wim_response_n_in(&r) * 16);
		if (h)
			wim_response_impulses(&r, 16, h);
		free(h);
		wim_response_free(&r);
	}
	return 0;
}
