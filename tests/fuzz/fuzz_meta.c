/* fuzz_meta.c: fuzz target for the capture metadata JSON reader. */
#include <stdint.h>
#include <stdlib.h>

#include "wim/meta.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct wim_capture_meta m;
	struct wim_diag d;
	if (wim_meta_from_json((const char *)data, size, &m, &d) == 0) {
		char *j = wim_meta_to_json(&m);
		free(j);
	}
	return 0;
}
