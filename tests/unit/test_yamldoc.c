/* test_yamldoc.c: the YAML tree keeps positions and the getters report file:line:column. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "wim/yamldoc.h"

static const char doc_text[] = "station:\n"
			       "  id: A9-BW402e\n"
			       "  rate: 5000\n"
			       "  gain: 1.25\n"
			       "  live: yes\n"
			       "bars: [0.45, 1.875, 3.3]\n"
			       "base: &b {k: 1}\n"
			       "copy: *b\n"
			       "mode: area\n";

static void getters(void **state)
{
	struct wim_ydoc *d;
	struct wim_diag diag = { 0 };
	assert_int_equal(wim_ydoc_load_string("t.yaml", doc_text, strlen(doc_text), &d, &diag), 0);
	struct wim_yctx c;
	wim_yctx_init(&c, d, &diag);
	const struct wim_ynode *root = wim_ydoc_root(d);
	const struct wim_ynode *st = wim_y_map(&c, root, "station", true);
	char id[32];
	assert_string_equal(wim_y_str(&c, st, "id", true, id, sizeof(id)), "A9-BW402e");
	assert_int_equal(wim_y_int(&c, st, "rate", true, 0, 1, 100000), 5000);
	assert_true(wim_y_num(&c, st, "gain", true, 0, 0, 10) == 1.25);
	assert_true(wim_y_bool(&c, st, "live", true, false));
	assert_true(wim_y_num(&c, st, "absent", false, 7.5, 0, 10) == 7.5);
	double bars[4];
	assert_int_equal(wim_y_num_array(&c, root, "bars", true, bars, 2, 4, 0, 10), 3);
	assert_true(bars[1] == 1.875);
	const struct wim_ynode *cp = wim_y_map(&c, root, "copy", true);
	assert_int_equal(wim_y_int(&c, cp, "k", true, 0, 0, 9), 1);
	static const char *const modes[] = { "peak", "area", "modal", NULL };
	assert_int_equal(wim_y_enum(&c, root, "mode", true, 0, modes), 1);
	assert_int_equal(c.err, 0);
	/* "base" was never read: reported with its position */
	assert_int_equal(wim_y_check_unused(&c, root), -EINVAL);
	assert_string_equal(diag.file, "t.yaml");
	assert_int_equal(diag.line, 7);
	assert_int_equal(diag.column, 1);
	assert_non_null(strstr(diag.msg, "unknown key 'base'"));
	wim_ydoc_free(d);
}

static void errors_have_positions(void **state)
{
	struct wim_ydoc *d;
	struct wim_diag diag = { 0 };
	const char *bad = "a: 1\nb: [1, 2\n";
	assert_int_equal(wim_ydoc_load_string("bad.yaml", bad, strlen(bad), &d, &diag), -EINVAL);
	assert_int_equal(diag.line, 3);
	assert_non_null(strstr(diag.msg, "YAML syntax"));

	const char *range = "x:\n  rate: -3\n  name: [1]\n";
	assert_int_equal(wim_ydoc_load_string("r.yaml", range, strlen(range), &d, &diag), 0);
	struct wim_yctx c;
	wim_yctx_init(&c, d, &diag);
	const struct wim_ynode *x = wim_y_map(&c, wim_ydoc_root(d), "x", true);
	wim_y_int(&c, x, "rate", true, 0, 1, 10);
	assert_int_equal(c.err, -EINVAL);
	assert_int_equal(diag.line, 2);
	assert_int_equal(diag.column, 9);
	char buf[600];
	assert_string_equal(wim_diag_format(&diag, buf, sizeof(buf)),
			    "r.yaml:2:9: 'rate' = -3 out of range [1, 10]");
	/* sticky: the next error does not overwrite the first */
	char s[8];
	wim_y_str(&c, x, "name", true, s, sizeof(s));
	assert_int_equal(diag.line, 2);
	wim_ydoc_free(d);

	const char *q = "n: '12'\n";
	assert_int_equal(wim_ydoc_load_string("q.yaml", q, strlen(q), &d, &diag), 0);
	wim_yctx_init(&c, d, &diag);
	wim_y_num(&c, wim_ydoc_root(d), "n", true, 0, 0, 100);
	assert_int_equal(c.err, -EINVAL); /* a quoted scalar is a string */
	wim_ydoc_free(d);

	assert_int_equal(wim_ydoc_load_file("/nonexistent/x.yaml", &d, &diag), -ENOENT);
}

static void empty_and_multi(void **state)
{
	struct wim_ydoc *d;
	struct wim_diag diag = { 0 };
	assert_int_equal(wim_ydoc_load_string("e.yaml", "", 0, &d, &diag), 0);
	assert_int_equal(wim_ydoc_root(d)->type, WIM_Y_MAP);
	wim_ydoc_free(d);
	const char *two = "a: 1\n---\nb: 2\n";
	assert_int_equal(wim_ydoc_load_string("m.yaml", two, strlen(two), &d, &diag), -EINVAL);
	assert_int_equal(diag.line, 2);
}

/* aliases share their node: one inside the node it names would make the tree a cycle (the
 * first input hung every reader of it, found by the fuzzer), and nested aliases are bounded by
 * the size they expand to */
static void aliases_bounded(void **state)
{
	struct wim_ydoc *d;
	struct wim_diag diag = { 0 };
	const char *map_cycle = "a:: &x {es, e: *x, e: *x}\n";
	assert_int_equal(wim_ydoc_load_string("c.yaml", map_cycle, strlen(map_cycle), &d, &diag), -EINVAL);
	assert_int_equal(diag.line, 1);
	assert_int_equal(diag.column, 16);
	assert_non_null(strstr(diag.msg, "alias *x inside the node it names"));
	const char *seq_cycle = "a: &s [1, [2, *s]]\n";
	assert_int_equal(wim_ydoc_load_string("s.yaml", seq_cycle, strlen(seq_cycle), &d, &diag), -EINVAL);
	assert_non_null(strstr(diag.msg, "cycle"));

	/* nine levels of ten aliases each: 10^9 nodes expanded */
	char laughs[2048];
	int len = snprintf(laughs, sizeof(laughs), "l0: &a0 [x, x, x, x, x, x, x, x, x, x]\n");
	for (int i = 1; i < 9; i++) {
		len += snprintf(laughs + len, sizeof(laughs) - (size_t)len, "l%d: &a%d [", i, i);
		for (int k = 0; k < 10; k++)
			len += snprintf(laughs + len, sizeof(laughs) - (size_t)len, "%s*a%d", k ? ", " : "",
					i - 1);
		len += snprintf(laughs + len, sizeof(laughs) - (size_t)len, "]\n");
	}
	assert_int_equal(wim_ydoc_load_string("l.yaml", laughs, (size_t)len, &d, &diag), -EINVAL);
	assert_non_null(strstr(diag.msg, "aliases expand the document beyond"));

	/* aliases to complete nodes, also inside other anchored nodes, stay shared */
	const char *shared = "a: &x [1, 2]\nb: *x\nc: &y {k: *x}\nd: *y\n";
	assert_int_equal(wim_ydoc_load_string("ok.yaml", shared, strlen(shared), &d, &diag), 0);
	struct wim_yctx c;
	wim_yctx_init(&c, d, &diag);
	const struct wim_ynode *dn = wim_y_map(&c, wim_ydoc_root(d), "d", true);
	double k[4];
	assert_int_equal(wim_y_num_array(&c, dn, "k", true, k, 2, 4, 0, 10), 2);
	assert_true(k[1] == 2.0);
	assert_int_equal(c.err, 0);
	wim_ydoc_free(d);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(getters),
		cmocka_unit_test(errors_have_positions),
		cmocka_unit_test(empty_and_multi),
		cmocka_unit_test(aliases_bounded),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
