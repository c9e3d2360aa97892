/* archive.h: wimd's SQLite archive (docs/archive.md): one writer thread owns the connection and
 * commits vehicles, axles, raw snippets, health rows and source events in batched transactions;
 * callers only enqueue (never block, drops are counted). Records are published only after their
 * COMMIT (committed callback) and the outbox remembers what each broker has acknowledged. */
#ifndef WIMD_ARCHIVE_H
#define WIMD_ARCHIVE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "sink.h"
#include "wim/config.h"
#include "wim/record.h"

/* The schema this code writes (and migrates older archives to). */
#define WIMD_ARCHIVE_SCHEMA_VERSION 2
/* snippets.encoding of the samples blob: a zstd frame of little-endian float32, interleaved;
 * earlier versions of wimd wrote zlib (compress2) streams, which are still read */
#define WIMD_ARCHIVE_SNIPPET_ENCODING "zstd-f32le"
#define WIMD_ARCHIVE_SNIPPET_ENCODING_ZLIB "zlib-f32le"

struct sqlite3;
struct wimd_archive;

/* Tuning that is not part of the configuration file; zero fields take the defaults. */
struct wimd_archive_opts {
	int queue_max; /* items waiting for the writer (default 1024) */
	size_t memory_max; /* bytes of records and snippets held (queue + batch; default 16 MiB) */
	double retry_min_s; /* back-off after a failed transaction (default 0.1 s) ... */
	double retry_max_s; /* ... doubling up to this (default 10 s) */
	double maintenance_s; /* retention runs this often (default 60 s) */
	double close_timeout_s; /* how long close keeps retrying a failing database (default 10 s) */
	int busy_timeout_ms; /* SQLite busy handler (default 1000 ms) */
	const char *outbox_sinks; /* comma-separated sinks that acknowledge records, e.g. "mqtt" */
};

struct wimd_archive_stats {
	uint64_t submitted; /* records accepted by submit */
	uint64_t committed; /* records committed */
	uint64_t duplicates; /* records whose record_id was already archived (not re-published) */
	uint64_t dropped; /* records lost: queue or memory full, rejected by SQLite, or at close */
	uint64_t snippets_dropped; /* snippets left out to stay within memory_max (record kept) */
	uint64_t errors; /* failed transactions and statements */
	uint64_t transactions; /* committed transactions */
	uint64_t backlog; /* items queued or in the uncommitted batch */
	uint64_t deleted; /* vehicles removed by retention */
	uint64_t other_dropped; /* health rows, source events and publish acknowledgements lost
				   (queue full, during a long database failure) */
	bool failing; /* the last transaction failed and is being retried */
	char last_error[128]; /* SQLite's message of the last failed transaction */
	const char *drop_reason; /* of the last drop (static text), NULL if none */
};

void wimd_archive_opts_default(struct wimd_archive_opts *o);

/* Open (create or migrate) cfg->path and start the writer thread. config_path/config_text
 * (either may be NULL) go to config_history when they differ from the last entry. Errors:
 * -errno with a sentence in err (a newer schema than this code knows is -EPROTONOSUPPORT). */
int wimd_archive_open(const struct wim_archive_cfg *cfg, const char *config_path, const char *config_text,
		      struct wimd_archive **ret, char *err, size_t errlen);
int wimd_archive_open_opts(const struct wim_archive_cfg *cfg, const struct wimd_archive_opts *opts,
			   const char *config_path, const char *config_text, struct wimd_archive **ret,
			   char *err, size_t errlen);

/* Copy a record and its snippets into the writer's queue. Never blocks: -ENOSPC when the queue
 * or the memory budget is full (counted in dropped, logged by the writer as an alarm). */
int wimd_archive_submit(struct wimd_archive *a, const struct wim_vehicle_record *r,
			const struct wim_snippet *sn, int n_sn);
/* The same with the record's JSON already made (it is made in the writer thread otherwise). */
int wimd_archive_submit_json(struct wimd_archive *a, const struct wim_vehicle_record *r, const char *json,
			     const struct wim_snippet *sn, int n_sn);

/* Called in the writer thread after each COMMIT, once per newly archived record, in submission
 * order. Set it before the first submit. It may submit, log and mark_published, but must not
 * call sync, debug_sql or close (they wait for the writer), and should hand over, not block. */
typedef void (*wimd_archive_committed_fn)(void *ctx, const struct wim_vehicle_record *r, const char *json);
void wimd_archive_set_committed_cb(struct wimd_archive *a, wimd_archive_committed_fn cb, void *ctx);

/* The broker acknowledged record_id on sink (any thread; queued, applied with the next batch). */
int wimd_archive_mark_published(struct wimd_archive *a, const char *record_id, const char *sink);
/* Records of sink not yet acknowledged, oldest first, at most max (any thread, reads committed
 * data on its own connection). Returns how many were passed to cb or -errno; cb returning
 * non-zero stops early. */
typedef int (*wimd_archive_pending_fn)(void *ctx, const char *record_id, const char *json);
int wimd_archive_pending(struct wimd_archive *a, const char *sink, int max, wimd_archive_pending_fn cb,
			 void *ctx);

/* Health rows and source events (any thread; queued with the records, same never-block rule). */
int wimd_archive_log_health(struct wimd_archive *a, const char *json);
int wimd_archive_log_event(struct wimd_archive *a, const char *source, const char *event, const char *detail);
/* A lane's calibration and the configuration file: stored when they differ from the last entry
 * (start and SIGHUP reload). wimd_archive_log_config_model logs every lane's calibration. */
int wimd_archive_log_calibration(struct wimd_archive *a, int lane, const char *calibration_id,
				 const char *json);
int wimd_archive_log_config(struct wimd_archive *a, const char *path, const char *text);
int wimd_archive_log_config_model(struct wimd_archive *a, const struct wim_config *cfg);

/* Commit what is queued now without waiting for batch_max / batch_max_s, and wait until it is
 * committed (or dropped): 0, or -ETIMEDOUT. Not for the processing thread. */
int wimd_archive_sync(struct wimd_archive *a, double timeout_s);
void wimd_archive_get_stats(struct wimd_archive *a, struct wimd_archive_stats *ret);
/* Run SQL on the writer's connection between transactions (tests: PRAGMA max_page_count). */
int wimd_archive_debug_sql(struct wimd_archive *a, const char *sql);
/* Drain the queue (retrying a failing database for at most close_timeout_s, then counting what
 * is left as dropped), stop the writer and close the database. NULL is accepted. The _stats form
 * also gives the final counters (for the last STATUS= line and the log). */
void wimd_archive_close(struct wimd_archive *a);
void wimd_archive_close_stats(struct wimd_archive *a, struct wimd_archive_stats *ret_final);

/* ---- reading (wim-query, re-processing): on any connection to an archive ---- */

struct wimd_snippet_data {
	struct wim_snippet sn; /* sn.samples points into samples */
	float *samples; /* malloc'd, n_channels * n_samples, interleaved */
};

/* Every snippet of record_id, in stored order, CRC-checked (-EBADMSG if it does not match,
 * -ENOENT if the record has none). Free with wimd_archive_snippets_free. */
int wimd_archive_read_snippets(struct sqlite3 *db, const char *record_id, struct wimd_snippet_data **ret,
			       int *ret_n);
void wimd_archive_snippets_free(struct wimd_snippet_data *s, int n);
/* The schema version of an open archive (0: empty database, -EPROTO: not a wim archive). */
int wimd_archive_schema_version(struct sqlite3 *db);

/* ---- as a sink (daemon/sink.h): vehicle() submits, health() logs a health row ---- */

/* Opens cfg->archive (errors as for wimd_archive_open) and logs the configuration and the lanes'
 * calibrations. wimd_archive_sink_get gives the archive for the callbacks and the outbox. */
int wimd_archive_sink_create(const struct wim_config *cfg, const struct wimd_archive_opts *opts,
			     const char *config_text, struct wimd_sink **ret, char *err, size_t errlen);
struct wimd_archive *wimd_archive_sink_get(struct wimd_sink *s);

#endif
