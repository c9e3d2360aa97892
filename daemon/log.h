/* log.h: wimd's logging: level-gated, subsystem-tagged ("[acq]", "[dds]", "[mqtt]", "[db]"),
 * to the journal under systemd and to stderr otherwise. Only daemon/ logs; lib/ never does. */
#ifndef WIMD_LOG_H
#define WIMD_LOG_H

#include <syslog.h>

#include "wim/config.h"

void wimd_log_init(enum wim_log_target target, int level);
void wimd_log_set_level(int level);
void wimd_log(int priority, const char *subsys, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

#define log_error(sub, ...) wimd_log(LOG_ERR, sub, __VA_ARGS__)
#define log_warning(sub, ...) wimd_log(LOG_WARNING, sub, __VA_ARGS__)
#define log_notice(sub, ...) wimd_log(LOG_NOTICE, sub, __VA_ARGS__)
#define log_info(sub, ...) wimd_log(LOG_INFO, sub, __VA_ARGS__)
#define log_debug(sub, ...) wimd_log(LOG_DEBUG, sub, __VA_ARGS__)

#endif
