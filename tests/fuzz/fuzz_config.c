/* fuzz_config.c: fuzz target for the configuration reader: arbitrary bytes as a wimd
 * configuration (YAML tree, every section parser, the cross-checks). */
#include <stdint.h>
#include <stdlib.h>

#include "wim/config.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	/* large (tens of kB): not on the fuzzer's stack */
	static struct wim_config c;
	struct wim_diag d;
	if (wim_config_load_string("fuzz.yaml", (const char *)data, size, &c, &d) == 0)
		wim_config_validate(&c, &d);
	return 0;
}
