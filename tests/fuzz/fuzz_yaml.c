/* fuzz_yaml.c: fuzz target for the YAML tree loader and its getters. */
#include <stdint.h>
#include <stdlib.h>

#include "wim/yamldoc.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void walk(struct wim_yctx *c, const struct wim_ynode *n, int depth)
{
	if (!n || depth > 80)
		return;
	if (n->type == WIM_Y_MAP) {
		for (size_t i = 0; i < n->n; i++) {
			wim_y_num(c, n, n->keys[i]->value, false, 0, -1e9, 1e9);
			c->err = 0;
			walk(c, n->items[i], depth + 1);
		}
		wim_y_check_unused(c, n);
		c->err = 0;
	} else if (n->type == WIM_Y_SEQ) {
		for (size_t i = 0; i < n->n; i++)
			walk(c, n->items[i], depth + 1);
	}
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct wim_ydoc *d;
	struct wim_diag diag;
	if (wim_ydoc_load_string("fuzz.yaml", (const char *)data, size, &d, &diag) == 0) {
		struct wim_yctx c;
		wim_yctx_init(&c, d, &diag);
		walk(&c, wim_ydoc_root(d), 0);
		wim_ydoc_free(d);
	}
	return 0;
}
