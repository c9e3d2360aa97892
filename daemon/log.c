/* log.c: minimal stand-in for wimd's logging (daemon/log.h) so that the archive's tests link:
 * level-gated, "[subsys] message" lines on stderr. The core's log.c (journal, STATUS) replaces it. */
#include "log.h"

#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>

static atomic_int log_level = LOG_INFO;

void wimd_log_init(enum wim_log_target target, int level)
{
	atomic_store(&log_level, level);
}

void wimd_log_set_level(int level)
{
	atomic_store(&log_level, level);
}

void wimd_log(int priority, const char *subsys, const char *fmt, ...)
{
	if (priority > atomic_load(&log_level))
		return;
	char line[1024];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(line, sizeof(line), fmt, ap);
	va_end(ap);
	/* one write per line, so that threads do not interleave */
	fprintf(stderr, "%s %s\n", subsys, line);
}
