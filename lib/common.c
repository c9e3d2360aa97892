/* common.c: diagnostics, error strings, UTC times and JSON-lines files shared by the core. */
#include "wim/common.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

int wim_diag_set(struct wim_diag *d, int err, const char *file, int line, int column, const char *fmt, ...)
{
	if (!d)
		return err;
	snprintf(d->file, sizeof(d->file), "%s", file ? file : "");
	d->line = line;
	d->column = column;
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(d->msg, sizeof(d->msg), fmt, ap);
	va_end(ap);
	return err;
}

const char *wim_diag_format(const struct wim_diag *d, char *buf, size_t len)
{
	if (!d->file[0])
		snprintf(buf, len, "%s", d->msg);
	else if (d->line <= 0)
		snprintf(buf, len, "%s: %s", d->file, d->msg);
	else if (d->column <= 0)
		snprintf(buf, len, "%s:%d: %s", d->file, d->line, d->msg);
	else
		snprintf(buf, len, "%s:%d:%d: %s", d->file, d->line, d->column, d->msg);
	return buf;
}

const char *wim_strerror(int err)
{
	return strerror(err < 0 ? -err : err);
}

int wim_time_parse_utc(const char *s, int64_t *ret_t_ns)
{
	struct tm tm = { 0 };
	int n = 0;
	if (sscanf(s, "%4d-%2d-%2dT%2d:%2d:%2d%n", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour,
		   &tm.tm_min, &tm.tm_sec, &n) != 6)
		return -EINVAL;
	if (tm.tm_mon < 1 || tm.tm_mon > 12 || tm.tm_mday < 1 || tm.tm_mday > 31 || tm.tm_hour > 23 ||
	    tm.tm_min > 59 || tm.tm_sec > 60)
		return -EINVAL;
	int64_t frac_ns = 0;
	const char *p = s + n;
	if (*p == '.') {
		int64_t scale = 100000000;
		p++;
		if (*p < '0' || *p > '9')
			return -EINVAL;
		for (; *p >= '0' && *p <= '9'; p++) {
			frac_ns += (*p - '0') * scale;
			scale /= 10;
		}
	}
	if (strcmp(p, "Z") != 0)
		return -EINVAL;
	tm.tm_year -= 1900;
	tm.tm_mon -= 1;
	time_t t = timegm(&tm);
	*ret_t_ns = (int64_t)t * WIM_NS_PER_S + frac_ns;
	return 0;
}

const char *wim_time_format_utc(int64_t t_ns, char *buf, size_t len)
{
	int64_t sec = t_ns / WIM_NS_PER_S, ns = t_ns % WIM_NS_PER_S;
	if (ns < 0) {
		ns += WIM_NS_PER_S;
		sec--;
	}
	time_t t = (time_t)sec;
	struct tm tm;
	gmtime_r(&t, &tm);
	snprintf(buf, len, "%04d-%02d-%02dT%02d:%02d:%02d.%06dZ", tm.tm_year + 1900, tm.tm_mon + 1,
		 tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, (int)(ns / 1000));
	return buf;
}

int wim_jsonl_read(const char *path, size_t elem,
		   int (*parse)(const char *line, size_t len, void *elem, struct wim_diag *d), void **ret,
		   int *ret_n, struct wim_diag *d)
{
	FILE *f = fopen(path, "r");
	if (!f)
		return wim_diag_set(d, -errno, path, 0, 0, "%s", strerror(errno));
	char *line = NULL, *arr = NULL;
	size_t cap = 0, n = 0, n_alloc = 0;
	ssize_t len;
	int lineno = 0, e = 0;
	while ((len = getline(&line, &cap, f)) >= 0) {
		lineno++;
		while (len > 0 && (line[len - 1] == '\n' || line[len - 1] == '\r' || line[len - 1] == ' '))
			line[--len] = 0;
		if (len == 0)
			continue;
		if (n == n_alloc) {
			size_t na = n_alloc ? 2 * n_alloc : 256;
			char *nb = realloc(arr, na * elem);
			if (!nb) {
				e = wim_diag_set(d, -ENOMEM, path, lineno, 0, "out of memory");
				break;
			}
			arr = nb;
			n_alloc = na;
		}
		struct wim_diag ld = { 0 };
		if (parse(line, (size_t)len, arr + n * elem, &ld)) {
			e = wim_diag_set(d, -EINVAL, path, lineno, ld.column, "%s", ld.msg);
			break;
		}
		n++;
	}
	if (!e && ferror(f))
		e = wim_diag_set(d, -EIO, path, 0, 0, "read error");
	free(line);
	fclose(f);
	if (e) {
		free(arr);
		return e;
	}
	*ret = arr;
	*ret_n = (int)n;
	return 0;
}
