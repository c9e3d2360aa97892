/* log_stub.c: a stand-in for daemon/log.c (the core's) so that the publisher tests link the
 * sinks on their own: every message to stderr with its subsystem tag, gated by level. */
#include <stdarg.h>
#include <stdio.h>

#include "log.h"

static int max_level = LOG_INFO;

void wimd_log_init(enum wim_log_target target, int level)
{
	(void)target;
	max_level = level;
}

void wimd_log_set_level(int level)
{
	max_level = level;
}

void wimd_log(int priority, const char *subsys, const char *fmt, ...)
{
	if (priority > max_level)
		return;
	va_list ap;
	va_start(ap, fmt);
	fprintf(stderr, "[%s] ", subsys);
	vfprintf(stderr, fmt, ap);
	fputc('\n', stderr);
	va_end(ap);
}
