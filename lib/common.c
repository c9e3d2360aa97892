/* common.c: diagnostics and error strings shared by the core. */
#include "wim/common.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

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
