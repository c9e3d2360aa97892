/* log.c: wimd's logger. One call formats a whole line and hands it over in one write (stderr)
 * or one sd_journal_send (journal, with the subsystem as a field), so lines from different
 * threads never interleave; the level is an atomic so SIGHUP can change it while threads log. */
#include "log.h"

#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <systemd/sd-journal.h>

static _Atomic int log_level = LOG_INFO;
static _Atomic int log_to_journal = 0;

/* The journal is the target when stderr is the stream systemd connected for this service
 * ($JOURNAL_STREAM names its device and inode), as systemd documents for this choice. */
static int stderr_is_journal(void)
{
	const char *js = getenv("JOURNAL_STREAM");
	struct stat st;
	unsigned long long dev, ino;
	if (!js || sscanf(js, "%llu:%llu", &dev, &ino) != 2 || fstat(STDERR_FILENO, &st) < 0)
		return 0;
	return (unsigned long long)st.st_dev == dev && (unsigned long long)st.st_ino == ino;
}

void wimd_log_init(enum wim_log_target target, int level)
{
	int journal = target == WIM_LOG_JOURNAL || (target == WIM_LOG_AUTO && stderr_is_journal());
	atomic_store(&log_to_journal, journal);
	wimd_log_set_level(level);
}

void wimd_log_set_level(int level)
{
	if (level < LOG_EMERG)
		level = LOG_EMERG;
	if (level > LOG_DEBUG)
		level = LOG_DEBUG;
	atomic_store(&log_level, level);
}

static const char *prio_name(int p)
{
	static const char *const names[] = { "emerg",	"alert",  "crit", "error",
					     "warning", "notice", "info", "debug" };
	return p >= 0 && p <= LOG_DEBUG ? names[p] : "?";
}

void wimd_log(int priority, const char *subsys, const char *fmt, ...)
{
	if (priority > atomic_load(&log_level))
		return;
	char msg[1024];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(msg, sizeof(msg), fmt, ap);
	va_end(ap);
	/* callers pass "acq" or "[acq]": the tag is printed once, in brackets */
	char tag[32];
	size_t tl = strcspn(subsys + (subsys[0] == '['), "]");
	if (tl >= sizeof(tag))
		tl = sizeof(tag) - 1;
	memcpy(tag, subsys + (subsys[0] == '['), tl);
	tag[tl] = '\0';
	if (atomic_load(&log_to_journal)) {
		sd_journal_send("MESSAGE=[%s] %s", tag, msg, "PRIORITY=%d", priority,
				"SYSLOG_IDENTIFIER=wimd", "WIM_SUBSYSTEM=%s", tag, NULL);
		return;
	}
	struct timespec ts;
	clock_gettime(CLOCK_REALTIME, &ts);
	struct tm tm;
	gmtime_r(&ts.tv_sec, &tm);
	char line[1200];
	int n = snprintf(line, sizeof(line), "%04d-%02d-%02dT%02d:%02d:%02d.%03ldZ wimd %s: [%s] %s\n",
			 tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
			 ts.tv_nsec / 1000000, prio_name(priority), tag, msg);
	if (n < 0)
		return;
	if ((size_t)n >= sizeof(line)) {
		n = (int)sizeof(line) - 1;
		line[n - 1] = '\n';
	}
	/* one write per line; a failing stderr has nowhere to report to */
	ssize_t w = write(STDERR_FILENO, line, (size_t)n);
	(void)w;
}
