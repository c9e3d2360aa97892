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

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(getters),
		cmocka_unit_test(errors_have_positions),
		cmocka_unit_test(empty_and_multi),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
