/* wim/common.h: conventions shared by the whole core: error returns, diagnostics, time.
 * Functions return 0 or a negative errno value; outputs are named ret_* and are left
 * untouched on failure. Times are int64_t nanoseconds since the Unix epoch (t_ns). */
#ifndef WIM_COMMON_H
#define WIM_COMMON_H

#include <errno.h>
#include <stddef.h>
#include <stdint.h>

#define WIM_ARRAY_SIZE(a) (sizeof(a) / sizeof((a)[0]))
#define WIM_NS_PER_S INT64_C(1000000000)

/* A diagnostic attached to a failure in user-supplied input (configuration, parameter
 * or scenario files): where it is and what is wrong. line/column are 1-based, 0 if unknown. */
struct wim_diag {
	char file[256];
	int line;
	int column;
	char msg[512];
};

/* Fill a diagnostic (printf-style); a NULL diag is accepted and ignored. Returns err so that
 * callers can write `return wim_diag_set(d, -EINVAL, ...)`. */
int wim_diag_set(struct wim_diag *d, int err, const char *file, int line, int column, const char *fmt, ...)
	__attribute__((format(printf, 6, 7)));

/* "file:line:column: message" (or less when parts are unknown) into buf. */
const char *wim_diag_format(const struct wim_diag *d, char *buf, size_t len);

/* UTC times: "2026-06-01T06:00:00Z" or with a fraction ("…00.123456789Z") <-> ns since epoch. */
int wim_time_parse_utc(const char *s, int64_t *ret_t_ns);
/* Writes "YYYY-MM-DDTHH:MM:SS.ffffffZ" (microseconds) into buf (at least 32 bytes). */
const char *wim_time_format_utc(int64_t t_ns, char *buf, size_t len);

/* A file of one JSON object a line (blank lines and trailing whitespace skipped): parse fills
 * the next element of elem bytes from each line; *ret (to free) and *ret_n. Errors carry the
 * file, the line and parse's column; a file without a line is not an error. */
int wim_jsonl_read(const char *path, size_t elem,
		   int (*parse)(const char *line, size_t len, void *elem, struct wim_diag *d), void **ret,
		   int *ret_n, struct wim_diag *d);

/* strerror for the negative errno values the library returns. */
const char *wim_strerror(int err);

#endif
