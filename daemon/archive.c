/* archive.c: the SQLite archive of wimd (docs/archive.md). Callers enqueue copies; one writer
 * thread owns the connection, commits batches, keeps a failing batch in memory and retries it
 * with back-off, runs retention between batches and calls back after every COMMIT so that the
 * publishers only ever see archived records. Also the snippet reader and the archive as a sink. */
#include "archive.h"

#include <errno.h>
#include <inttypes.h>
#include <stdarg.h>
#include <jansson.h>
#include <pthread.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <zlib.h>
#include <zstd.h>

#include "log.h"

#define TAG "[db]"
/* zstd level for snippets: on the rig's quantised float32 level 3 stores 42 % of the raw bytes
 * at 140 MB/s, where zlib level 1 stored 43 % at 70 MB/s. Snippets are compressed after their
 * records are published, but before the next batch's records, so speed still counts. */
#define SNIPPET_ZSTD_LEVEL 3
/* WAL pages after which the writer checkpoints: once nothing waits to be committed, and at
 * the latest at the larger count (SQLite's automatic checkpoint, 1000 pages, would do it inside
 * the COMMIT of the record that crosses it, before that record is published) */
#define WAL_CHECKPOINT_IDLE_PAGES 1000
#define WAL_CHECKPOINT_MAX_PAGES 4000
/* other items (health, events, acknowledgements) allowed per batch besides batch_max records */
#define BATCH_EXTRA_ITEMS 256
/* retention deletes this many vehicles per transaction at most, so batches interleave */
#define RETENTION_CHUNK 500

/* ---- schema and migrations ---- */

static const char schema_v1[] =
	"CREATE TABLE schema_version (version INTEGER PRIMARY KEY, applied_at TEXT NOT NULL,"
	" description TEXT NOT NULL);"
	"CREATE TABLE vehicles (id INTEGER PRIMARY KEY, record_id TEXT NOT NULL UNIQUE,"
	" station TEXT NOT NULL, lane INTEGER NOT NULL, t_ns INTEGER NOT NULL, time TEXT NOT NULL,"
	" speed_kmh REAL, lateral_offset_m REAL, n_axles INTEGER NOT NULL, gvw_kn REAL,"
	" gvw_uncertainty_kn REAL, length_m REAL, class_tls TEXT, class_tls5 TEXT, class_fhwa INTEGER,"
	" flags INTEGER NOT NULL DEFAULT 0, overload INTEGER NOT NULL DEFAULT 0, valid INTEGER NOT NULL,"
	" method TEXT, calibration_id TEXT, json TEXT NOT NULL, archived_at TEXT NOT NULL);"
	"CREATE INDEX vehicles_t ON vehicles (t_ns);"
	"CREATE INDEX vehicles_lane_t ON vehicles (lane, t_ns);"
	"CREATE INDEX vehicles_class_t ON vehicles (class_tls, t_ns);"
	"CREATE INDEX vehicles_overload_t ON vehicles (t_ns) WHERE overload != 0;"
	"CREATE TABLE axles (record_id TEXT NOT NULL REFERENCES vehicles (record_id) ON DELETE CASCADE,"
	" axle_index INTEGER NOT NULL, t_ns INTEGER NOT NULL, load_kn REAL, load_left_kn REAL,"
	" load_right_kn REAL, uncertainty_kn REAL, spacing_m REAL, speed_kmh REAL, lateral_offset_m REAL,"
	" group_index INTEGER, PRIMARY KEY (record_id, axle_index)) WITHOUT ROWID;"
	"CREATE TABLE snippets (id INTEGER PRIMARY KEY,"
	" record_id TEXT NOT NULL REFERENCES vehicles (record_id) ON DELETE CASCADE,"
	" stream_id INTEGER NOT NULL, t0_ns INTEGER NOT NULL, sample_rate_hz INTEGER NOT NULL,"
	" n_channels INTEGER NOT NULL, n_samples INTEGER NOT NULL, encoding TEXT NOT NULL,"
	" data BLOB NOT NULL, crc32 INTEGER NOT NULL);"
	"CREATE INDEX snippets_record ON snippets (record_id);"
	"CREATE TABLE health (id INTEGER PRIMARY KEY, t_ns INTEGER NOT NULL, json TEXT NOT NULL);"
	"CREATE INDEX health_t ON health (t_ns);"
	"CREATE TABLE source_events (id INTEGER PRIMARY KEY, t_ns INTEGER NOT NULL, source TEXT NOT NULL,"
	" event TEXT NOT NULL, detail TEXT);"
	"CREATE INDEX source_events_t ON source_events (t_ns);";

static const char schema_v2[] =
	"CREATE TABLE outbox (record_id TEXT NOT NULL REFERENCES vehicles (record_id) ON DELETE CASCADE,"
	" sink TEXT NOT NULL, published_at TEXT, PRIMARY KEY (record_id, sink)) WITHOUT ROWID;"
	"CREATE INDEX outbox_pending ON outbox (sink, record_id) WHERE published_at IS NULL;"
	"CREATE TABLE calibration_history (id INTEGER PRIMARY KEY, t_ns INTEGER NOT NULL,"
	" lane INTEGER NOT NULL, calibration_id TEXT NOT NULL, json TEXT NOT NULL);"
	"CREATE INDEX calibration_history_lane ON calibration_history (lane, id);"
	"CREATE TABLE config_history (id INTEGER PRIMARY KEY, t_ns INTEGER NOT NULL, crc32 INTEGER NOT NULL,"
	" path TEXT, text TEXT NOT NULL);";

static const struct migration {
	int version;
	const char *description;
	const char *sql;
} migrations[] = {
	{ 1, "vehicles, axles, snippets, health, source events", schema_v1 },
	{ 2, "outbox for at-least-once publication; calibration and configuration history", schema_v2 },
};
_Static_assert(sizeof(migrations) / sizeof(migrations[0]) == WIMD_ARCHIVE_SCHEMA_VERSION,
	       "one migration step per schema version");

/* ---- queued items ---- */

enum item_kind { IT_VEHICLE, IT_HEALTH, IT_EVENT, IT_CALIBRATION, IT_CONFIG, IT_PUBLISHED, IT_SQL };

struct snip {
	struct wim_snippet sn;
	float *raw; /* copy of the samples until compressed */
	unsigned char *blob; /* compressed little-endian float32 */
	size_t blob_len;
	uint32_t crc;
};

struct item {
	struct item *next;
	enum item_kind kind;
	size_t bytes; /* charged to memory_max */
	int64_t t_ns; /* wall clock at submit (rows without their own time) */
	int64_t mono_ns; /* when queued: the batch timer */
	struct wim_vehicle_record *rec;
	char *json;
	struct snip *sn;
	int n_sn;
	char *s1, *s2, *s3; /* per kind: source/event/detail, record_id/sink, path/text, id/json, sql */
	int lane;
	/* outcome of the last attempt */
	bool inserted, duplicate, rejected;
	/* IT_SQL: done by the writer, result for the waiting caller */
	bool finished;
	int result;
};

struct fifo {
	struct item *head, *tail;
	int n_records, n_other;
};

struct stmts {
	sqlite3_stmt *vehicle, *axle, *snippet, *outbox, *published, *health, *event;
	sqlite3_stmt *last_calibration, *calibration, *last_config, *config;
	sqlite3_stmt *savepoint, *release, *rollback_to;
};

struct wimd_archive {
	struct wim_archive_cfg cfg;
	struct wimd_archive_opts opts;
	char sinks[8][32];
	int n_sinks;
	sqlite3 *db; /* the writer's */
	struct stmts st;
	ZSTD_CCtx *zc; /* the writer's compression context, kept between records */
	bool incremental_vacuum;
	int wal_pages; /* frames in the WAL after the last commit (the WAL hook; writer only) */

	pthread_t thread;
	bool thread_started;
	pthread_mutex_t lock;
	pthread_cond_t wake; /* to the writer */
	pthread_cond_t done; /* from the writer: seq_out advanced, SQL finished */
	struct fifo q; /* data, in order */
	struct fifo ctl; /* IT_SQL */
	size_t bytes;
	uint64_t seq_in, seq_out, sync_target;
	bool stop;
	struct wimd_archive_stats stats;

	wimd_archive_committed_fn cb;
	void *cb_ctx;

	pthread_mutex_t rlock; /* the reading connection of wimd_archive_pending */
	sqlite3 *rdb;
};

/* ---- small helpers ---- */

static int64_t clock_ns(clockid_t id)
{
	struct timespec ts;
	clock_gettime(id, &ts);
	return (int64_t)ts.tv_sec * WIM_NS_PER_S + ts.tv_nsec;
}

static int64_t mono_ns(void)
{
	return clock_ns(CLOCK_MONOTONIC);
}

static int64_t real_ns(void)
{
	return clock_ns(CLOCK_REALTIME);
}

static void set_err(char *err, size_t errlen, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void set_err(char *err, size_t errlen, const char *fmt, ...)
{
	if (!err || !errlen)
		return;
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(err, errlen, fmt, ap);
	va_end(ap);
}

/* SQLite result -> negative errno, for the API */
static int sql_errno(int rc)
{
	switch (rc & 0xff) {
	case SQLITE_OK:
	case SQLITE_DONE:
	case SQLITE_ROW:
		return 0;
	case SQLITE_NOMEM:
		return -ENOMEM;
	case SQLITE_FULL:
		return -ENOSPC;
	case SQLITE_BUSY:
	case SQLITE_LOCKED:
		return -EBUSY;
	case SQLITE_READONLY:
	case SQLITE_PERM:
	case SQLITE_AUTH:
		return -EACCES;
	case SQLITE_CANTOPEN:
		return -ENOENT;
	case SQLITE_NOTADB:
	case SQLITE_CORRUPT:
		return -EPROTO;
	case SQLITE_CONSTRAINT:
	case SQLITE_MISMATCH:
	case SQLITE_RANGE:
	case SQLITE_TOOBIG:
		return -EINVAL;
	default:
		return -EIO;
	}
}

/* Whether a failure belongs to the database (retry the batch later) or to one record (reject
 * that record and commit the others). */
static bool sql_transient(int rc)
{
	switch (rc & 0xff) {
	case SQLITE_CONSTRAINT:
	case SQLITE_MISMATCH:
	case SQLITE_RANGE:
	case SQLITE_TOOBIG:
		return false;
	default:
		return true;
	}
}

static char *xstrdup(const char *s)
{
	return s ? strdup(s) : NULL;
}

static const char *iso_now(char *buf, size_t len)
{
	return wim_time_format_utc(real_ns(), buf, len);
}

static void item_free(struct item *it)
{
	if (!it)
		return;
	for (int i = 0; i < it->n_sn; i++) {
		free(it->sn[i].raw);
		free(it->sn[i].blob);
	}
	free(it->sn);
	free(it->rec);
	free(it->json);
	free(it->s1);
	free(it->s2);
	free(it->s3);
	free(it);
}

/* a list of items linked by next */
static void items_free(struct item *list)
{
	for (struct item *it = list, *nx; it; it = nx) {
		nx = it->next;
		item_free(it);
	}
}

static void fifo_push(struct fifo *f, struct item *it)
{
	it->next = NULL;
	if (f->tail)
		f->tail->next = it;
	else
		f->head = it;
	f->tail = it;
	if (it->kind == IT_VEHICLE)
		f->n_records++;
	else
		f->n_other++;
}

static struct item *fifo_pop(struct fifo *f)
{
	struct item *it = f->head;
	if (!it)
		return NULL;
	f->head = it->next;
	if (!f->head)
		f->tail = NULL;
	it->next = NULL;
	if (it->kind == IT_VEHICLE)
		f->n_records--;
	else
		f->n_other--;
	return it;
}

static int exec(sqlite3 *db, const char *sql)
{
	char *msg = NULL;
	int rc = sqlite3_exec(db, sql, NULL, NULL, &msg);
	if (rc != SQLITE_OK)
		log_error(TAG, "%s: %s", sql, msg ? msg : sqlite3_errstr(rc));
	sqlite3_free(msg);
	return rc;
}

/* one step of a prepared statement, reset afterwards; SQLITE_OK on completion */
static int step_done(sqlite3_stmt *s)
{
	int rc = sqlite3_step(s);
	sqlite3_reset(s);
	sqlite3_clear_bindings(s);
	return rc == SQLITE_DONE || rc == SQLITE_ROW ? SQLITE_OK : rc;
}

static void bind_text(sqlite3_stmt *s, int i, const char *v)
{
	if (v)
		sqlite3_bind_text(s, i, v, -1, SQLITE_STATIC);
	else
		sqlite3_bind_null(s, i);
}

/* ---- schema version and migration ---- */

int wimd_archive_schema_version(struct sqlite3 *db)
{
	sqlite3_stmt *s = NULL;
	int ret;
	if (sqlite3_prepare_v2(
		    db, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'schema_version'",
		    -1, &s, NULL) != SQLITE_OK)
		return sql_errno(sqlite3_errcode(db)) ? sql_errno(sqlite3_errcode(db)) : -EIO;
	int rc = sqlite3_step(s);
	bool has = rc == SQLITE_ROW && sqlite3_column_int(s, 0) > 0;
	sqlite3_finalize(s);
	if (rc != SQLITE_ROW)
		return sql_errno(rc) ? sql_errno(rc) : -EIO;
	const char *q = has ? "SELECT coalesce(max(version), 0) FROM schema_version"
			    : "SELECT -count(*) FROM sqlite_master WHERE type = 'table'";
	if (sqlite3_prepare_v2(db, q, -1, &s, NULL) != SQLITE_OK)
		return -EIO;
	rc = sqlite3_step(s);
	ret = rc == SQLITE_ROW ? sqlite3_column_int(s, 0) : (sql_errno(rc) ? sql_errno(rc) : -EIO);
	sqlite3_finalize(s);
	if (!has && ret < 0)
		return -EPROTO; /* tables but no schema_version: someone else's database */
	return ret;
}

static int migrate(sqlite3 *db, const char *path, char *err, size_t errlen)
{
	int rc = exec(db, "BEGIN IMMEDIATE");
	if (rc != SQLITE_OK) {
		set_err(err, errlen, "%s: cannot start the schema transaction: %s", path, sqlite3_errmsg(db));
		return sql_errno(rc);
	}
	int ret = 0;
	int v = wimd_archive_schema_version(db);
	if (v == -EPROTO) {
		set_err(err, errlen, "%s: not a wim archive (tables without schema_version)", path);
		ret = -EPROTO;
		goto rollback;
	}
	if (v < 0) {
		set_err(err, errlen, "%s: cannot read the schema version: %s", path, sqlite3_errmsg(db));
		ret = v;
		goto rollback;
	}
	if (v > WIMD_ARCHIVE_SCHEMA_VERSION) {
		set_err(err, errlen,
			"%s: archive schema version %d is newer than this wimd knows (%d); "
			"use a newer wimd or another archive",
			path, v, WIMD_ARCHIVE_SCHEMA_VERSION);
		ret = -EPROTONOSUPPORT;
		goto rollback;
	}
	for (size_t i = 0; i < WIM_ARRAY_SIZE(migrations); i++) {
		const struct migration *m = &migrations[i];
		if (m->version <= v)
			continue;
		char *msg = NULL;
		rc = sqlite3_exec(db, m->sql, NULL, NULL, &msg);
		if (rc != SQLITE_OK) {
			set_err(err, errlen, "%s: migration to schema version %d failed: %s", path,
				m->version, msg ? msg : sqlite3_errstr(rc));
			sqlite3_free(msg);
			ret = sql_errno(rc) ? sql_errno(rc) : -EIO;
			goto rollback;
		}
		char sql[256], now[40];
		sqlite3_snprintf(sizeof(sql), sql, "INSERT INTO schema_version VALUES (%d, %Q, %Q)",
				 m->version, iso_now(now, sizeof(now)), m->description);
		rc = exec(db, sql);
		if (rc != SQLITE_OK) {
			set_err(err, errlen, "%s: recording schema version %d failed: %s", path, m->version,
				sqlite3_errmsg(db));
			ret = sql_errno(rc) ? sql_errno(rc) : -EIO;
			goto rollback;
		}
		if (v > 0)
			log_notice(TAG, "%s: migrated to schema version %d (%s)", path, m->version,
				   m->description);
	}
	rc = exec(db, "COMMIT");
	if (rc != SQLITE_OK) {
		set_err(err, errlen, "%s: committing the schema failed: %s", path, sqlite3_errmsg(db));
		ret = sql_errno(rc) ? sql_errno(rc) : -EIO;
		goto rollback;
	}
	return 0;
rollback:
	if (!sqlite3_get_autocommit(db))
		sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
	return ret;
}

static int prepare(sqlite3 *db, sqlite3_stmt **s, const char *sql)
{
	return sqlite3_prepare_v3(db, sql, -1, SQLITE_PREPARE_PERSISTENT, s, NULL);
}

static int prepare_all(struct wimd_archive *a)
{
	struct stmts *st = &a->st;
	const struct {
		sqlite3_stmt **s;
		const char *sql;
	} list[] = {
		{ &st->vehicle,
		  "INSERT INTO vehicles (record_id, station, lane, t_ns, time, speed_kmh, lateral_offset_m,"
		  " n_axles, gvw_kn, gvw_uncertainty_kn, length_m, class_tls, class_tls5, class_fhwa,"
		  " flags, overload, valid, method, calibration_id, json, archived_at)"
		  " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17,"
		  " ?18, ?19, ?20, ?21) ON CONFLICT (record_id) DO NOTHING" },
		{ &st->axle,
		  "INSERT INTO axles (record_id, axle_index, t_ns, load_kn, load_left_kn, load_right_kn,"
		  " uncertainty_kn, spacing_m, speed_kmh, lateral_offset_m, group_index)"
		  " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)" },
		{ &st->snippet,
		  "INSERT INTO snippets (record_id, stream_id, t0_ns, sample_rate_hz, n_channels,"
		  " n_samples, encoding, data, crc32) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)" },
		{ &st->outbox, "INSERT OR IGNORE INTO outbox (record_id, sink) VALUES (?1, ?2)" },
		{ &st->published, "UPDATE outbox SET published_at = ?3 WHERE record_id = ?1 AND sink = ?2"
				  " AND published_at IS NULL" },
		{ &st->health, "INSERT INTO health (t_ns, json) VALUES (?1, ?2)" },
		{ &st->event,
		  "INSERT INTO source_events (t_ns, source, event, detail) VALUES (?1, ?2, ?3, ?4)" },
		{ &st->last_calibration,
		  "SELECT calibration_id, json FROM calibration_history WHERE lane = ?1"
		  " ORDER BY id DESC LIMIT 1" },
		{ &st->calibration, "INSERT INTO calibration_history (t_ns, lane, calibration_id, json)"
				    " VALUES (?1, ?2, ?3, ?4)" },
		{ &st->last_config,
		  "SELECT coalesce(path, ''), text FROM config_history ORDER BY id DESC LIMIT 1" },
		{ &st->config,
		  "INSERT INTO config_history (t_ns, crc32, path, text) VALUES (?1, ?2, ?3, ?4)" },
		{ &st->savepoint, "SAVEPOINT item" },
		{ &st->release, "RELEASE item" },
		{ &st->rollback_to, "ROLLBACK TO item" },
	};
	for (size_t i = 0; i < WIM_ARRAY_SIZE(list); i++) {
		int rc = prepare(a->db, list[i].s, list[i].sql);
		if (rc != SQLITE_OK)
			return rc;
	}
	return SQLITE_OK;
}

static void finalize_all(struct stmts *st)
{
	sqlite3_stmt **all[] = { &st->vehicle,	   &st->axle,	     &st->snippet, &st->outbox,
				 &st->published,   &st->health,	     &st->event,   &st->last_calibration,
				 &st->calibration, &st->last_config, &st->config,  &st->savepoint,
				 &st->release,	   &st->rollback_to };
	for (size_t i = 0; i < WIM_ARRAY_SIZE(all); i++) {
		sqlite3_finalize(*all[i]);
		*all[i] = NULL;
	}
}

/* ---- writing one batch ---- */

/* Work done outside the lock and outside the transaction: the JSON before the record's
 * transaction, the compression of its snippets (with_snippets) before theirs. */
static int item_prepare(struct wimd_archive *a, struct item *it, bool with_snippets, size_t *ret_freed)
{
	if (it->kind != IT_VEHICLE)
		return 0;
	if (!it->json) {
		it->json = wim_record_to_json(it->rec);
		if (!it->json)
			return -ENOMEM;
	}
	for (int i = 0; with_snippets && i < it->n_sn; i++) {
		struct snip *s = &it->sn[i];
		if (s->blob)
			continue;
		size_t raw_len = (size_t)s->sn.n_channels * (size_t)s->sn.n_samples * sizeof(float);
#if __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
		uint32_t *w = (uint32_t *)s->raw;
		for (size_t k = 0; k < raw_len / 4; k++)
			w[k] = __builtin_bswap32(w[k]);
#endif
		size_t cap = ZSTD_compressBound(raw_len);
		if (!a->zc && !(a->zc = ZSTD_createCCtx()))
			return -ENOMEM;
		s->blob = malloc(cap ? cap : 1);
		if (!s->blob)
			return -ENOMEM;
		size_t got = ZSTD_compressCCtx(a->zc, s->blob, cap, s->raw, raw_len, SNIPPET_ZSTD_LEVEL);
		if (ZSTD_isError(got)) {
			free(s->blob);
			s->blob = NULL;
			return -ENOMEM;
		}
		s->blob_len = got;
		s->crc = (uint32_t)crc32(crc32(0L, Z_NULL, 0), (const Bytef *)s->raw, (uInt)raw_len);
		free(s->raw);
		s->raw = NULL;
		/* the raw copy is gone, the blob stays until commit */
		size_t freed = raw_len > s->blob_len ? raw_len - s->blob_len : 0;
		*ret_freed += freed;
		it->bytes -= freed;
	}
	return 0;
}

static int write_vehicle(struct wimd_archive *a, struct item *it, const char *archived_at)
{
	const struct wim_vehicle_record *r = it->rec;
	struct stmts *st = &a->st;
	char tbuf[40];
	sqlite3_stmt *s = st->vehicle;
	bind_text(s, 1, r->record_id);
	bind_text(s, 2, r->station_id);
	sqlite3_bind_int(s, 3, r->lane);
	sqlite3_bind_int64(s, 4, r->t_ns);
	sqlite3_bind_text(s, 5, wim_time_format_utc(r->t_ns, tbuf, sizeof(tbuf)), -1, SQLITE_TRANSIENT);
	sqlite3_bind_double(s, 6, r->speed_kmh);
	sqlite3_bind_double(s, 7, r->lateral_offset_m);
	sqlite3_bind_int(s, 8, r->n_axles);
	sqlite3_bind_double(s, 9, r->gvw_kn);
	sqlite3_bind_double(s, 10, r->gvw_uncertainty_kn);
	sqlite3_bind_double(s, 11, r->length_m);
	bind_text(s, 12, r->class_tls);
	bind_text(s, 13, r->class_tls5);
	sqlite3_bind_int(s, 14, r->class_fhwa);
	sqlite3_bind_int64(s, 15, r->flags);
	sqlite3_bind_int64(s, 16, r->overload);
	sqlite3_bind_int(s, 17, r->valid);
	bind_text(s, 18, r->method);
	bind_text(s, 19, r->calibration_id);
	bind_text(s, 20, it->json);
	bind_text(s, 21, archived_at);
	int rc = step_done(s);
	if (rc != SQLITE_OK)
		return rc;
	if (sqlite3_changes(a->db) == 0) {
		it->duplicate = true;
		return SQLITE_OK;
	}
	for (int i = 0; i < r->n_axles; i++) {
		const struct wim_axle_record *ax = &r->axles[i];
		s = st->axle;
		bind_text(s, 1, r->record_id);
		sqlite3_bind_int(s, 2, i);
		sqlite3_bind_int64(s, 3, ax->t_ns);
		sqlite3_bind_double(s, 4, ax->load_kn);
		sqlite3_bind_double(s, 5, ax->load_left_kn);
		sqlite3_bind_double(s, 6, ax->load_right_kn);
		sqlite3_bind_double(s, 7, ax->uncertainty_kn);
		sqlite3_bind_double(s, 8, ax->spacing_m);
		sqlite3_bind_double(s, 9, ax->speed_kmh);
		sqlite3_bind_double(s, 10, ax->lateral_offset_m);
		sqlite3_bind_int(s, 11, ax->group);
		if ((rc = step_done(s)) != SQLITE_OK)
			return rc;
	}
	for (int i = 0; i < a->n_sinks; i++) {
		s = st->outbox;
		bind_text(s, 1, r->record_id);
		bind_text(s, 2, a->sinks[i]);
		if ((rc = step_done(s)) != SQLITE_OK)
			return rc;
	}
	it->inserted = true;
	return SQLITE_OK;
}

/* insert unless the latest entry (of the lane) is the same */
static int write_history(struct wimd_archive *a, struct item *it)
{
	struct stmts *st = &a->st;
	bool is_cal = it->kind == IT_CALIBRATION;
	sqlite3_stmt *q = is_cal ? st->last_calibration : st->last_config;
	if (is_cal)
		sqlite3_bind_int(q, 1, it->lane);
	bool same = false;
	int rc = sqlite3_step(q);
	if (rc == SQLITE_ROW) {
		const char *c0 = (const char *)sqlite3_column_text(q, 0);
		const char *c1 = (const char *)sqlite3_column_text(q, 1);
		same = c0 && c1 && !strcmp(c0, it->s1 ? it->s1 : "") && !strcmp(c1, it->s2 ? it->s2 : "");
	}
	sqlite3_reset(q);
	sqlite3_clear_bindings(q);
	if (rc != SQLITE_ROW && rc != SQLITE_DONE)
		return rc;
	if (same)
		return SQLITE_OK;
	sqlite3_stmt *s = is_cal ? st->calibration : st->config;
	sqlite3_bind_int64(s, 1, it->t_ns);
	if (is_cal) {
		sqlite3_bind_int(s, 2, it->lane);
		bind_text(s, 3, it->s1);
		bind_text(s, 4, it->s2);
	} else {
		const char *text = it->s2 ? it->s2 : "";
		sqlite3_bind_int64(
			s, 2, (int64_t)crc32(crc32(0L, Z_NULL, 0), (const Bytef *)text, (uInt)strlen(text)));
		bind_text(s, 3, it->s1);
		bind_text(s, 4, text);
	}
	return step_done(s);
}

static int write_item(struct wimd_archive *a, struct item *it, const char *archived_at)
{
	struct stmts *st = &a->st;
	sqlite3_stmt *s;
	switch (it->kind) {
	case IT_VEHICLE:
		return write_vehicle(a, it, archived_at);
	case IT_HEALTH:
		s = st->health;
		sqlite3_bind_int64(s, 1, it->t_ns);
		bind_text(s, 2, it->s1);
		return step_done(s);
	case IT_EVENT:
		s = st->event;
		sqlite3_bind_int64(s, 1, it->t_ns);
		bind_text(s, 2, it->s1);
		bind_text(s, 3, it->s2);
		bind_text(s, 4, it->s3);
		return step_done(s);
	case IT_PUBLISHED:
		s = st->published;
		bind_text(s, 1, it->s1);
		bind_text(s, 2, it->s2);
		bind_text(s, 3, archived_at);
		return step_done(s);
	case IT_CALIBRATION:
	case IT_CONFIG:
		return write_history(a, it);
	case IT_SQL:
		break;
	}
	return SQLITE_MISUSE;
}

static const char *kind_name(enum item_kind k)
{
	static const char *const names[] = { "record",	    "health row",    "source event",
					     "calibration", "configuration", "acknowledgement",
					     "sql" };
	return names[k];
}

/* Ends the writer's transaction: COMMIT if rc is SQLITE_OK, else (or if the COMMIT fails) the
 * error message and a ROLLBACK. Returns SQLITE_OK or the error. */
static int txn_finish(struct wimd_archive *a, int rc, char *ret_msg, size_t msg_len)
{
	if (rc == SQLITE_OK)
		rc = sqlite3_exec(a->db, "COMMIT", NULL, NULL, NULL);
	if (rc == SQLITE_OK)
		return SQLITE_OK;
	snprintf(ret_msg, msg_len, "%s", sqlite3_errmsg(a->db));
	if (!sqlite3_get_autocommit(a->db))
		sqlite3_exec(a->db, "ROLLBACK", NULL, NULL, NULL);
	return rc;
}

/* One transaction; every item in its own savepoint so that one bad record is rejected alone.
 * Returns SQLITE_OK, or the error that makes the whole batch wait for a retry. */
static int write_batch(struct wimd_archive *a, struct item *batch, char *ret_msg, size_t msg_len)
{
	char archived_at[40];
	iso_now(archived_at, sizeof(archived_at));
	int rc = sqlite3_exec(a->db, "BEGIN IMMEDIATE", NULL, NULL, NULL);
	if (rc != SQLITE_OK)
		return txn_finish(a, rc, ret_msg, msg_len);
	for (struct item *it = batch; it; it = it->next) {
		it->inserted = it->duplicate = false;
		if (it->rejected)
			continue;
		if ((rc = step_done(a->st.savepoint)) != SQLITE_OK)
			goto rollback;
		rc = write_item(a, it, archived_at);
		if (rc != SQLITE_OK && sql_transient(rc))
			goto rollback;
		if (rc != SQLITE_OK) {
			log_error(TAG, "%s %s rejected: %s", kind_name(it->kind),
				  it->kind == IT_VEHICLE ? it->rec->record_id : "", sqlite3_errmsg(a->db));
			it->rejected = true;
			it->inserted = it->duplicate = false;
			int rc2 = step_done(a->st.rollback_to);
			if (rc2 != SQLITE_OK) {
				rc = rc2;
				goto rollback;
			}
		}
		if ((rc = step_done(a->st.release)) != SQLITE_OK)
			goto rollback;
	}
	return txn_finish(a, SQLITE_OK, ret_msg, msg_len);
rollback:
	return txn_finish(a, rc, ret_msg, msg_len);
}

/* The snippets of the batch's newly inserted records, in a transaction after theirs: the
 * compression is then off the records' way to the publishers. A snippet SQLite refuses is
 * counted and left out; a transient error makes the batch's snippets wait for a retry. */
static int write_snippets(struct wimd_archive *a, struct item *batch, char *ret_msg, size_t msg_len)
{
	bool any = false;
	for (struct item *it = batch; it && !any; it = it->next)
		any = it->kind == IT_VEHICLE && it->inserted && it->n_sn > 0;
	if (!any)
		return SQLITE_OK;
	int rc = sqlite3_exec(a->db, "BEGIN IMMEDIATE", NULL, NULL, NULL);
	if (rc != SQLITE_OK)
		goto rollback;
	for (struct item *it = batch; it; it = it->next) {
		if (it->kind != IT_VEHICLE || !it->inserted)
			continue;
		for (int i = 0; i < it->n_sn; i++) {
			const struct snip *sp = &it->sn[i];
			sqlite3_stmt *s = a->st.snippet;
			bind_text(s, 1, it->rec->record_id);
			sqlite3_bind_int64(s, 2, sp->sn.stream_id);
			sqlite3_bind_int64(s, 3, sp->sn.t0_ns);
			sqlite3_bind_int64(s, 4, sp->sn.sample_rate_hz);
			sqlite3_bind_int(s, 5, sp->sn.n_channels);
			sqlite3_bind_int(s, 6, sp->sn.n_samples);
			sqlite3_bind_text(s, 7, WIMD_ARCHIVE_SNIPPET_ENCODING, -1, SQLITE_STATIC);
			sqlite3_bind_blob64(s, 8, sp->blob, sp->blob_len, SQLITE_STATIC);
			sqlite3_bind_int64(s, 9, sp->crc);
			if ((rc = step_done(s)) == SQLITE_OK)
				continue;
			if (sql_transient(rc))
				goto rollback;
			log_error(TAG, "snippet of record %s rejected: %s", it->rec->record_id,
				  sqlite3_errmsg(a->db));
			pthread_mutex_lock(&a->lock);
			a->stats.snippets_dropped++;
			pthread_mutex_unlock(&a->lock);
		}
	}
	return txn_finish(a, SQLITE_OK, ret_msg, msg_len);
rollback:
	return txn_finish(a, rc, ret_msg, msg_len);
}

/* ---- retention ---- */

static int64_t query_int(sqlite3 *db, const char *sql, int64_t fallback)
{
	sqlite3_stmt *s = NULL;
	int64_t v = fallback;
	if (sqlite3_prepare_v2(db, sql, -1, &s, NULL) == SQLITE_OK && sqlite3_step(s) == SQLITE_ROW &&
	    sqlite3_column_type(s, 0) != SQLITE_NULL)
		v = sqlite3_column_int64(s, 0);
	sqlite3_finalize(s);
	return v;
}

static int64_t used_bytes(sqlite3 *db)
{
	int64_t pages = query_int(db, "PRAGMA page_count", 0),
		free_pages = query_int(db, "PRAGMA freelist_count", 0);
	return (pages - free_pages) * query_int(db, "PRAGMA page_size", 4096);
}

/* one statement in its own transaction, ?1 = arg (or text, if given), ?2 = limit; number of
 * rows changed or -1 */
static int64_t delete_in_txn_as(struct wimd_archive *a, const char *sql, int64_t arg, const char *text,
				int limit)
{
	sqlite3_stmt *s = NULL;
	int rc = sqlite3_prepare_v2(a->db, sql, -1, &s, NULL);
	if (rc == SQLITE_OK) {
		if (text)
			sqlite3_bind_text(s, 1, text, -1, SQLITE_TRANSIENT);
		else
			sqlite3_bind_int64(s, 1, arg);
		sqlite3_bind_int(s, 2, limit);
		rc = exec(a->db, "BEGIN IMMEDIATE");
	}
	if (rc == SQLITE_OK) {
		rc = sqlite3_step(s);
		rc = rc == SQLITE_DONE ? SQLITE_OK : rc;
	}
	int64_t n = rc == SQLITE_OK ? sqlite3_changes(a->db) : 0;
	if (rc == SQLITE_OK)
		rc = exec(a->db, "COMMIT");
	sqlite3_finalize(s);
	if (rc != SQLITE_OK) {
		log_warning(TAG, "retention: %s", sqlite3_errmsg(a->db));
		if (!sqlite3_get_autocommit(a->db))
			sqlite3_exec(a->db, "ROLLBACK", NULL, NULL, NULL);
		return -1;
	}
	return n;
}

static int64_t delete_in_txn(struct wimd_archive *a, const char *sql, int64_t arg, int limit)
{
	return delete_in_txn_as(a, sql, arg, NULL, limit);
}

/* Vehicles go by when they were archived and in the order they were, never by their own time:
 * that is the DAQ's, and a DAQ whose clock is unsynchronised (1970) or years off would have
 * its records deleted at once, or never. Ids grow with insertion, so only the oldest ?2 rows
 * are looked at (no scan of the table). */
static const char del_vehicles_before[] =
	"DELETE FROM vehicles WHERE id IN (SELECT id FROM vehicles WHERE id < (SELECT min(id) FROM vehicles)"
	" + ?2 AND archived_at < ?1)";
static const char del_health_before[] =
	"DELETE FROM health WHERE id IN (SELECT id FROM health WHERE t_ns < ?1 ORDER BY t_ns LIMIT ?2)";
static const char del_events_before[] = "DELETE FROM source_events WHERE id IN (SELECT id FROM source_events "
					"WHERE t_ns < ?1 ORDER BY t_ns LIMIT ?2)";
static const char del_oldest_vehicles[] =
	"DELETE FROM vehicles WHERE id IN (SELECT id FROM vehicles WHERE ?1 = ?1 ORDER BY id LIMIT ?2)";
static const char del_oldest_health[] =
	"DELETE FROM health WHERE id IN (SELECT id FROM health WHERE ?1 = ?1 ORDER BY t_ns LIMIT ?2)";

static void count_deleted(struct wimd_archive *a, int64_t n)
{
	pthread_mutex_lock(&a->lock);
	a->stats.deleted += (uint64_t)n;
	pthread_mutex_unlock(&a->lock);
}

/* Returns true when there is more to delete (run again soon). Runs between batches only. */
static bool retention(struct wimd_archive *a)
{
	int64_t deleted = 0;
	bool more = false;
	if (a->cfg.retention_days > 0) {
		int64_t cutoff = real_ns() - (int64_t)(a->cfg.retention_days * 86400.0 * 1e9);
		char cutoff_utc[40];
		wim_time_format_utc(cutoff, cutoff_utc, sizeof(cutoff_utc));
		int64_t n = delete_in_txn_as(a, del_vehicles_before, 0, cutoff_utc, RETENTION_CHUNK);
		if (n > 0) {
			deleted += n;
			count_deleted(a, n);
		}
		more |= n == RETENTION_CHUNK;
		more |= delete_in_txn(a, del_health_before, cutoff, 4 * RETENTION_CHUNK) ==
			4 * RETENTION_CHUNK;
		more |= delete_in_txn(a, del_events_before, cutoff, 4 * RETENTION_CHUNK) ==
			4 * RETENTION_CHUNK;
	}
	if (a->cfg.max_size_mb > 0) {
		/* down to 90 % of the limit, so that retention does not run after every batch */
		int64_t limit = (int64_t)(a->cfg.max_size_mb * 1048576.0), target = limit / 10 * 9;
		for (int iter = 0; iter < 8; iter++) {
			int64_t used = used_bytes(a->db);
			if (used <= (iter == 0 ? limit : target))
				break;
			int64_t lo = query_int(a->db, "SELECT min(id) FROM vehicles", 0);
			int64_t hi = query_int(a->db, "SELECT max(id) FROM vehicles", -1);
			int64_t n_est = hi - lo + 1, n;
			if (n_est > 0) {
				/* ids grow with insertion, so hi - lo estimates the count without a scan */
				double per = (double)used / (double)n_est;
				int64_t want = (int64_t)((double)(used - target) / per) + 1;
				want = want < 1 ? 1 : want > RETENTION_CHUNK ? RETENTION_CHUNK : want;
				n = delete_in_txn(a, del_oldest_vehicles, 0, (int)want);
				if (n > 0) {
					deleted += n;
					count_deleted(a, n);
					/* nothing older than the oldest vehicle is worth its space (by
					 * when it was archived: health and events carry the wall time) */
					int64_t oldest = query_int(a->db,
								   "SELECT CAST((julianday(archived_at) - "
								   "2440587.5) * 86400e9 AS INTEGER)"
								   " FROM vehicles ORDER BY id LIMIT 1",
								   INT64_MAX);
					delete_in_txn(a, del_health_before, oldest, 4 * RETENTION_CHUNK);
					delete_in_txn(a, del_events_before, oldest, 4 * RETENTION_CHUNK);
				}
			} else {
				n = delete_in_txn(a, del_oldest_health, 0, RETENTION_CHUNK);
			}
			if (n <= 0)
				break;
			more = iter == 7;
		}
	}
	if (deleted > 0) {
		if (a->incremental_vacuum)
			exec(a->db, "PRAGMA incremental_vacuum");
		/* lets the file shrink now rather than at the next automatic checkpoint */
		sqlite3_wal_checkpoint_v2(a->db, NULL, SQLITE_CHECKPOINT_PASSIVE, NULL, NULL);
		log_info(TAG, "retention: %" PRId64 " vehicles deleted", deleted);
	}
	return more;
}

/* ---- the writer thread ---- */

static void timespec_at(struct timespec *ts, int64_t t_ns)
{
	ts->tv_sec = (time_t)(t_ns / WIM_NS_PER_S);
	ts->tv_nsec = (long)(t_ns % WIM_NS_PER_S);
}

static void run_sql(struct wimd_archive *a, struct item *it)
{
	char *msg = NULL;
	int rc = sqlite3_exec(a->db, it->s1, NULL, NULL, &msg);
	if (rc != SQLITE_OK)
		log_warning(TAG, "%s: %s", it->s1, msg ? msg : sqlite3_errstr(rc));
	sqlite3_free(msg);
	it->result = sql_errno(rc);
}

/* count what a batch did, after COMMIT or when it is given up (lock held) */
static void account(struct wimd_archive *a, struct item *batch, bool given_up)
{
	for (struct item *it = batch; it; it = it->next) {
		a->bytes -= it->bytes;
		a->seq_out++;
		if (it->kind != IT_VEHICLE)
			continue;
		if (given_up || it->rejected) {
			a->stats.dropped++;
			a->stats.drop_reason = given_up ? "not archived at shutdown" : "rejected by SQLite";
		} else if (it->duplicate)
			a->stats.duplicates++;
		else if (it->inserted)
			a->stats.committed++;
	}
}

/* Replaces SQLite's automatic checkpoint: only remembers how large the WAL has grown. */
static int wal_hook(void *ctx, sqlite3 *db, const char *name, int n_pages)
{
	(void)db;
	(void)name;
	((struct wimd_archive *)ctx)->wal_pages = n_pages;
	return SQLITE_OK;
}

/* After a batch was published: copy the WAL into the database when it is large enough and
 * nothing waits (or it is very large), so the checkpoint's writes and syncs delay no record on
 * its way to the publishers. PASSIVE: readers (wim-query) are never waited for. */
static void checkpoint_if_due(struct wimd_archive *a, bool idle)
{
	if (a->wal_pages < (idle ? WAL_CHECKPOINT_IDLE_PAGES : WAL_CHECKPOINT_MAX_PAGES))
		return;
	int log_frames = 0, done_frames = 0;
	sqlite3_wal_checkpoint_v2(a->db, NULL, SQLITE_CHECKPOINT_PASSIVE, &log_frames, &done_frames);
	/* all copied: the next commit starts the WAL again from its beginning */
	a->wal_pages = done_frames < log_frames ? log_frames : 0;
}

static void *writer_main(void *arg)
{
	struct wimd_archive *a = arg;
	const int64_t batch_ns = (int64_t)(a->cfg.batch_max_s * 1e9);
	const int64_t maint_ns = (int64_t)(a->opts.maintenance_s * 1e9);
	const int64_t retry_min_ns = (int64_t)(a->opts.retry_min_s * 1e9);
	const int64_t retry_max_ns = (int64_t)(a->opts.retry_max_s * 1e9);
	struct item *batch = NULL, *batch_tail = NULL;
	int batch_records = 0;
	bool records_done = false; /* the batch's records are committed and published */
	int64_t retry_ns = 0, retry_at = 0, close_deadline = 0, next_log_drop = 0;
	int64_t next_maint = mono_ns() + (maint_ns < WIM_NS_PER_S ? maint_ns : WIM_NS_PER_S);
	uint64_t failures = 0, dropped_logged = 0;
	bool retention_on = a->cfg.retention_days > 0 || a->cfg.max_size_mb > 0;

	pthread_mutex_lock(&a->lock);
	for (;;) {
		int64_t now = mono_ns();
		/* SQL for tests: between transactions, even while a batch waits for a retry */
		struct item *c;
		while ((c = fifo_pop(&a->ctl))) {
			pthread_mutex_unlock(&a->lock);
			run_sql(a, c);
			pthread_mutex_lock(&a->lock);
			c->finished = true;
			pthread_cond_broadcast(&a->done);
		}
		if (a->stats.dropped > dropped_logged && now >= next_log_drop) {
			log_error(TAG,
				  "ALARM: %" PRIu64 " records dropped so far (%" PRIu64 " new), last: %s%s",
				  a->stats.dropped, a->stats.dropped - dropped_logged, a->stats.drop_reason,
				  a->stats.failing ? " (the database is failing)" : "");
			dropped_logged = a->stats.dropped;
			next_log_drop = now + 5 * WIM_NS_PER_S;
		}
		if (a->stop && !close_deadline)
			close_deadline = now + (int64_t)(a->opts.close_timeout_s * 1e9);

		/* at shutdown, a database that keeps failing costs at most close_timeout_s */
		if (a->stop && batch && now >= close_deadline) {
			struct item *lost = batch, *lost_tail = batch_tail;
			if (records_done) {
				/* committed and published already: only their snippets are lost */
				uint64_t n_sn = 0;
				for (struct item *it = batch; it; it = it->next)
					if (it->kind == IT_VEHICLE && it->inserted)
						n_sn += (uint64_t)it->n_sn;
				log_error(TAG,
					  "closing with a failing database: the snippets of %d records not "
					  "archived (lost)",
					  batch_records);
				a->stats.snippets_dropped += n_sn;
				account(a, batch, false);
				pthread_mutex_unlock(&a->lock);
				items_free(batch);
				pthread_mutex_lock(&a->lock);
				lost = lost_tail = NULL;
				records_done = false;
			}
			uint64_t n = (uint64_t)(lost ? batch_records : 0) + (uint64_t)a->q.n_records;
			if (n)
				log_error(TAG,
					  "closing with a failing database: %" PRIu64
					  " records not archived (lost)",
					  n);
			struct item *rest;
			while ((rest = fifo_pop(&a->q))) {
				rest->next = NULL;
				if (lost_tail)
					lost_tail->next = rest;
				else
					lost = rest;
				lost_tail = rest;
			}
			account(a, lost, true);
			pthread_cond_broadcast(&a->done);
			pthread_mutex_unlock(&a->lock);
			items_free(lost);
			pthread_mutex_lock(&a->lock);
			batch = batch_tail = NULL;
			batch_records = 0;
			continue;
		}

		bool queued = a->q.head != NULL;
		bool due = batch ? now >= retry_at
				 : queued && (a->q.n_records >= a->cfg.batch_max ||
					      now >= a->q.head->mono_ns + batch_ns || a->stop ||
					      a->sync_target > a->seq_out ||
					      a->q.n_other >= a->cfg.batch_max + BATCH_EXTRA_ITEMS);
		if (!due) {
			if (a->stop && !batch && !queued)
				break;
			if (retention_on && !batch && now >= next_maint) {
				pthread_mutex_unlock(&a->lock);
				bool more = retention(a);
				pthread_mutex_lock(&a->lock);
				next_maint = mono_ns() + (more ? 0 : maint_ns);
				continue;
			}
			int64_t wake = INT64_MAX;
			if (batch)
				wake = retry_at;
			else if (queued)
				wake = a->q.head->mono_ns + batch_ns;
			if (retention_on && !batch && next_maint < wake)
				wake = next_maint;
			if (a->stop && close_deadline < wake)
				wake = close_deadline;
			if (wake == INT64_MAX) {
				pthread_cond_wait(&a->wake, &a->lock);
			} else {
				struct timespec ts;
				timespec_at(&ts, wake);
				pthread_cond_timedwait(&a->wake, &a->lock, &ts);
			}
			continue;
		}

		/* take the next batch (a failed one is retried as it was) */
		if (!batch) {
			int n_items = 0;
			while (a->q.head && batch_records < a->cfg.batch_max &&
			       n_items < a->cfg.batch_max + BATCH_EXTRA_ITEMS) {
				struct item *it = fifo_pop(&a->q);
				if (batch_tail)
					batch_tail->next = it;
				else
					batch = it;
				batch_tail = it;
				n_items++;
				batch_records += it->kind == IT_VEHICLE;
			}
		}
		pthread_mutex_unlock(&a->lock);

		size_t freed = 0;
		int prep = 0, rc = SQLITE_OK;
		char msg[sizeof(a->stats.last_error)] = "out of memory";
		/* the records first, published as soon as they are committed; then their snippets
		 * are compressed and committed in a second transaction: a crash in between loses
		 * those snippets, never a record */
		if (!records_done) {
			for (struct item *it = batch; it && !prep; it = it->next)
				prep = item_prepare(a, it, false, &freed);
			rc = prep ? SQLITE_NOMEM : write_batch(a, batch, msg, sizeof(msg));
			if (rc == SQLITE_OK) {
				records_done = true;
				pthread_mutex_lock(&a->lock);
				wimd_archive_committed_fn cb = a->cb;
				void *cb_ctx = a->cb_ctx;
				pthread_mutex_unlock(&a->lock);
				for (struct item *it = batch; it && cb; it = it->next)
					if (it->kind == IT_VEHICLE && it->inserted)
						cb(cb_ctx, it->rec, it->json);
			}
		}
		if (records_done) {
			for (struct item *it = batch; it && !prep; it = it->next)
				if (it->kind == IT_VEHICLE && it->inserted)
					prep = item_prepare(a, it, true, &freed);
			rc = prep ? SQLITE_NOMEM : write_snippets(a, batch, msg, sizeof(msg));
		}

		if (rc == SQLITE_OK) {
			if (failures)
				log_notice(TAG, "database writable again after %" PRIu64 " failed attempts",
					   failures);
			failures = 0;
			retry_ns = 0;
			records_done = false;
			pthread_mutex_lock(&a->lock);
			a->bytes -= freed;
			account(a, batch, false);
			a->stats.transactions++;
			a->stats.failing = false;
			pthread_cond_broadcast(&a->done);
			pthread_mutex_unlock(&a->lock);
			items_free(batch);
			batch = batch_tail = NULL;
			batch_records = 0;
			pthread_mutex_lock(&a->lock);
			bool idle = a->q.head == NULL;
			pthread_mutex_unlock(&a->lock);
			checkpoint_if_due(a, idle);
			pthread_mutex_lock(&a->lock);
		} else {
			failures++;
			retry_ns = retry_ns ? retry_ns * 2 : retry_min_ns;
			if (retry_ns > retry_max_ns)
				retry_ns = retry_max_ns;
			/* log the first failures and then about once per back-off maximum */
			if (failures <= 3 || retry_ns < retry_max_ns || failures % 8 == 0)
				log_error(TAG,
					  "transaction of %d records%s failed (%s), keeping them in memory, "
					  "retry in %.2f s",
					  batch_records, records_done ? "' snippets" : "", msg,
					  (double)retry_ns / 1e9);
			pthread_mutex_lock(&a->lock);
			a->bytes -= freed;
			a->stats.errors++;
			a->stats.failing = true;
			snprintf(a->stats.last_error, sizeof(a->stats.last_error), "%s", msg);
			retry_at = mono_ns() + retry_ns;
		}
	}
	pthread_mutex_unlock(&a->lock);
	return NULL;
}

/* ---- opening and closing ---- */

void wimd_archive_opts_default(struct wimd_archive_opts *o)
{
	memset(o, 0, sizeof(*o));
	o->queue_max = 1024;
	o->memory_max = (size_t)16 << 20;
	o->retry_min_s = 0.1;
	o->retry_max_s = 10;
	o->maintenance_s = 60;
	o->close_timeout_s = 10;
	o->busy_timeout_ms = 1000;
}

static void parse_sinks(struct wimd_archive *a, const char *list)
{
	for (const char *p = list; p && *p && a->n_sinks < (int)WIM_ARRAY_SIZE(a->sinks);) {
		size_t n = strcspn(p, ", ");
		if (n > 0 && n < sizeof(a->sinks[0])) {
			memcpy(a->sinks[a->n_sinks], p, n);
			a->sinks[a->n_sinks++][n] = 0;
		}
		p += n;
		p += strspn(p, ", ");
	}
}

static int open_db(struct wimd_archive *a, char *err, size_t errlen)
{
	const char *path = a->cfg.path;
	int rc = sqlite3_open_v2(path, &a->db,
				 SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, NULL);
	if (rc != SQLITE_OK) {
		set_err(err, errlen, "%s: cannot open: %s", path,
			a->db ? sqlite3_errmsg(a->db) : sqlite3_errstr(rc));
		return sql_errno(rc) ? sql_errno(rc) : -EIO;
	}
	sqlite3_extended_result_codes(a->db, 1);
	sqlite3_busy_timeout(a->db, a->opts.busy_timeout_ms);
	int v = wimd_archive_schema_version(a->db);
	if (v == -EPROTO) {
		set_err(err, errlen, "%s: not a wim archive (tables without schema_version, or not SQLite)",
			path);
		return -EPROTO;
	}
	if (v < 0) {
		set_err(err, errlen, "%s: cannot read: %s", path, sqlite3_errmsg(a->db));
		return v;
	}
	/* must precede the first table; an archive created without it keeps its free pages instead */
	if (v == 0)
		exec(a->db, "PRAGMA auto_vacuum = INCREMENTAL");
	sqlite3_stmt *s = NULL;
	const char *mode = NULL;
	if (sqlite3_prepare_v2(a->db, "PRAGMA journal_mode = WAL", -1, &s, NULL) == SQLITE_OK &&
	    sqlite3_step(s) == SQLITE_ROW)
		mode = (const char *)sqlite3_column_text(s, 0);
	bool wal = mode && !strcmp(mode, "wal");
	sqlite3_finalize(s);
	if (!wal) {
		set_err(err, errlen, "%s: cannot switch to WAL mode: %s", path, sqlite3_errmsg(a->db));
		return -EIO;
	}
	if (exec(a->db, "PRAGMA synchronous = NORMAL") != SQLITE_OK ||
	    exec(a->db, "PRAGMA foreign_keys = ON") != SQLITE_OK ||
	    exec(a->db, "PRAGMA journal_size_limit = 16777216") != SQLITE_OK) {
		set_err(err, errlen, "%s: %s", path, sqlite3_errmsg(a->db));
		return -EIO;
	}
	/* the writer checkpoints after publishing (checkpoint_if_due), not inside a COMMIT */
	sqlite3_wal_hook(a->db, wal_hook, a);
	int ret = migrate(a->db, path, err, errlen);
	if (ret)
		return ret;
	a->incremental_vacuum = query_int(a->db, "PRAGMA auto_vacuum", 0) == 2;
	rc = prepare_all(a);
	if (rc != SQLITE_OK) {
		set_err(err, errlen, "%s: preparing statements: %s", path, sqlite3_errmsg(a->db));
		return -EIO;
	}
	return 0;
}

static void archive_free(struct wimd_archive *a)
{
	if (!a)
		return;
	finalize_all(&a->st);
	if (a->db)
		sqlite3_close_v2(a->db);
	if (a->rdb)
		sqlite3_close_v2(a->rdb);
	ZSTD_freeCCtx(a->zc);
	pthread_mutex_destroy(&a->lock);
	pthread_mutex_destroy(&a->rlock);
	pthread_cond_destroy(&a->wake);
	pthread_cond_destroy(&a->done);
	free(a);
}

/* the configuration as the daemon read it, when the caller did not pass its text */
static void log_config_file(struct wimd_archive *a, const char *path)
{
	FILE *f = fopen(path, "rb");
	if (!f) {
		log_warning(TAG, "%s: cannot read for config_history: %s", path, strerror(errno));
		return;
	}
	char *text = NULL;
	size_t len = 0;
	FILE *m = open_memstream(&text, &len);
	char buf[4096];
	size_t n;
	while (m && (n = fread(buf, 1, sizeof(buf), f)) > 0)
		fwrite(buf, 1, n, m);
	fclose(f);
	if (m && fclose(m) == 0 && text)
		wimd_archive_log_config(a, path, text);
	free(text);
}

int wimd_archive_open_opts(const struct wim_archive_cfg *cfg, const struct wimd_archive_opts *opts,
			   const char *config_path, const char *config_text, struct wimd_archive **ret,
			   char *err, size_t errlen)
{
	if (!cfg || !ret || !cfg->path[0]) {
		set_err(err, errlen, "archive: no path");
		return -EINVAL;
	}
	struct wimd_archive *a = calloc(1, sizeof(*a));
	if (!a) {
		set_err(err, errlen, "archive: out of memory");
		return -ENOMEM;
	}
	a->cfg = *cfg;
	if (a->cfg.batch_max <= 0)
		a->cfg.batch_max = 100;
	if (!(a->cfg.batch_max_s > 0))
		a->cfg.batch_max_s = 1;
	struct wimd_archive_opts d;
	wimd_archive_opts_default(&d);
	a->opts = d;
	if (opts) {
		a->opts = *opts;
		if (a->opts.queue_max <= 0)
			a->opts.queue_max = d.queue_max;
		if (!a->opts.memory_max)
			a->opts.memory_max = d.memory_max;
		if (!(a->opts.retry_min_s > 0))
			a->opts.retry_min_s = d.retry_min_s;
		if (!(a->opts.retry_max_s >= a->opts.retry_min_s))
			a->opts.retry_max_s =
				a->opts.retry_min_s > d.retry_max_s ? a->opts.retry_min_s : d.retry_max_s;
		if (!(a->opts.maintenance_s > 0))
			a->opts.maintenance_s = d.maintenance_s;
		if (!(a->opts.close_timeout_s > 0))
			a->opts.close_timeout_s = d.close_timeout_s;
		if (a->opts.busy_timeout_ms <= 0)
			a->opts.busy_timeout_ms = d.busy_timeout_ms;
		parse_sinks(a, opts->outbox_sinks);
	}
	a->opts.outbox_sinks = NULL; /* not kept: the caller's string */
	pthread_mutex_init(&a->lock, NULL);
	pthread_mutex_init(&a->rlock, NULL);
	pthread_condattr_t ca;
	pthread_condattr_init(&ca);
	pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
	pthread_cond_init(&a->wake, &ca);
	pthread_cond_init(&a->done, &ca);
	pthread_condattr_destroy(&ca);

	int r = open_db(a, err, errlen);
	if (r)
		goto free_archive;
	r = -pthread_create(&a->thread, NULL, writer_main, a);
	if (r) {
		set_err(err, errlen, "archive: cannot start the writer thread: %s", strerror(-r));
		goto free_archive;
	}
	pthread_setname_np(a->thread, "archive"); /* top -H, the benchmarks' per-thread CPU */
	a->thread_started = true;
	if (config_text)
		wimd_archive_log_config(a, config_path, config_text);
	else if (config_path)
		log_config_file(a, config_path);
	log_info(TAG, "%s: open, schema version %d, batches of %d records or %.2f s", a->cfg.path,
		 WIMD_ARCHIVE_SCHEMA_VERSION, a->cfg.batch_max, a->cfg.batch_max_s);
	*ret = a;
	return 0;
free_archive:
	log_error(TAG, "%s", err && errlen ? err : "cannot open the archive");
	archive_free(a);
	return r;
}

int wimd_archive_open(const struct wim_archive_cfg *cfg, const char *config_path, const char *config_text,
		      struct wimd_archive **ret, char *err, size_t errlen)
{
	return wimd_archive_open_opts(cfg, NULL, config_path, config_text, ret, err, errlen);
}

void wimd_archive_close(struct wimd_archive *a)
{
	wimd_archive_close_stats(a, NULL);
}

void wimd_archive_close_stats(struct wimd_archive *a, struct wimd_archive_stats *ret_final)
{
	if (!a)
		return;
	if (a->thread_started) {
		pthread_mutex_lock(&a->lock);
		a->stop = true;
		pthread_cond_signal(&a->wake);
		pthread_mutex_unlock(&a->lock);
		pthread_join(a->thread, NULL);
	}
	/* queued SQL that the writer never ran (it exits only with empty queues, but be safe) */
	struct item *c;
	while ((c = fifo_pop(&a->ctl))) {
		c->result = -ESHUTDOWN;
		c->finished = true;
	}
	exec(a->db, "PRAGMA optimize");
	struct wimd_archive_stats s = a->stats;
	s.backlog = a->seq_in - a->seq_out;
	wimd_log(s.dropped ? LOG_WARNING : LOG_INFO, TAG,
		 "%s: closed: %" PRIu64 " records committed, %" PRIu64 " dropped, %" PRIu64 " errors",
		 a->cfg.path, s.committed, s.dropped, s.errors);
	if (ret_final)
		*ret_final = s;
	archive_free(a);
}

/* ---- enqueueing ---- */

static int enqueue(struct wimd_archive *a, struct item *it)
{
	pthread_mutex_lock(&a->lock);
	int ret = 0;
	if (a->stop) {
		ret = -ESHUTDOWN;
	} else if (it->kind == IT_VEHICLE) {
		if (a->q.n_records >= a->opts.queue_max) {
			ret = -ENOSPC;
			a->stats.drop_reason = "queue full";
		} else if (a->bytes + it->bytes > a->opts.memory_max) {
			/* keep the record, lose its raw signal: the smaller loss */
			size_t sn_bytes = 0;
			for (int i = 0; i < it->n_sn; i++)
				sn_bytes += (size_t)it->sn[i].sn.n_channels * (size_t)it->sn[i].sn.n_samples *
					    sizeof(float);
			if (it->n_sn && a->bytes + it->bytes - sn_bytes <= a->opts.memory_max) {
				a->stats.snippets_dropped += (uint64_t)it->n_sn;
				for (int i = 0; i < it->n_sn; i++)
					free(it->sn[i].raw);
				free(it->sn);
				it->sn = NULL;
				it->n_sn = 0;
				it->bytes -= sn_bytes;
			} else {
				ret = -ENOSPC;
				a->stats.drop_reason = "memory full";
			}
		}
		if (ret == -ENOSPC)
			a->stats.dropped++;
		else
			a->stats.submitted++;
	} else if (it->kind != IT_SQL && a->q.n_other >= 4 * a->opts.queue_max) {
		ret = -ENOSPC;
		/* counted, and logged at the 1st, 2nd, 4th ... loss: a lost acknowledgement only
		 * means the record is published again after a restart */
		uint64_t n = ++a->stats.other_dropped;
		if ((n & (n - 1)) == 0)
			log_warning(TAG,
				    "%" PRIu64
				    " health rows, source events or publish acknowledgements lost: the "
				    "queue is full (%s)",
				    n, a->stats.failing ? a->stats.last_error : "the writer is behind");
	}
	if (!ret) {
		bool wake;
		if (it->kind == IT_SQL) {
			fifo_push(&a->ctl, it);
			wake = true;
		} else {
			it->mono_ns = mono_ns();
			wake = !a->q.head ||
			       (it->kind == IT_VEHICLE && a->q.n_records + 1 == a->cfg.batch_max);
			fifo_push(&a->q, it);
			a->bytes += it->bytes;
			a->seq_in++;
		}
		/* the writer only needs waking to start a batch timer or commit a full batch */
		if (wake)
			pthread_cond_signal(&a->wake);
	}
	pthread_mutex_unlock(&a->lock);
	return ret;
}

static struct item *item_new(enum item_kind kind)
{
	struct item *it = calloc(1, sizeof(*it));
	if (it) {
		it->kind = kind;
		it->t_ns = real_ns();
		it->bytes = sizeof(*it);
	}
	return it;
}

int wimd_archive_submit_json(struct wimd_archive *a, const struct wim_vehicle_record *r, const char *json,
			     const struct wim_snippet *sn, int n_sn)
{
	if (!a || !r || n_sn < 0 || (n_sn && !sn))
		return -EINVAL;
	if (!a->cfg.snippets)
		n_sn = 0;
	struct item *it = item_new(IT_VEHICLE);
	if (!it)
		goto nomem;
	it->rec = malloc(sizeof(*it->rec));
	if (!it->rec)
		goto nomem;
	*it->rec = *r;
	if (!it->rec->record_id[0])
		wim_record_make_id(it->rec);
	if (it->rec->n_axles < 0 || it->rec->n_axles > WIM_RECORD_MAX_AXLES)
		it->rec->n_axles = it->rec->n_axles < 0 ? 0 : WIM_RECORD_MAX_AXLES;
	it->bytes += sizeof(*it->rec);
	if (json) {
		it->json = strdup(json);
		if (!it->json)
			goto nomem;
		it->bytes += strlen(json) + 1;
	}
	if (n_sn) {
		it->sn = calloc((size_t)n_sn, sizeof(*it->sn));
		if (!it->sn)
			goto nomem;
		for (int i = 0; i < n_sn; i++) {
			const struct wim_snippet *s = &sn[i];
			if (s->n_channels <= 0 || s->n_samples < 0 || (s->n_samples && !s->samples) ||
			    (int64_t)s->n_channels * s->n_samples > (INT64_C(1) << 28)) {
				item_free(it);
				return -EINVAL;
			}
			size_t len = (size_t)s->n_channels * (size_t)s->n_samples * sizeof(float);
			struct snip *d = &it->sn[it->n_sn++];
			d->sn = *s;
			d->raw = malloc(len ? len : 1);
			if (!d->raw)
				goto nomem;
			if (len)
				memcpy(d->raw, s->samples, len);
			d->sn.samples = NULL;
			it->bytes += len;
		}
	}
	int ret = enqueue(a, it);
	if (ret)
		item_free(it);
	return ret;
nomem:
	item_free(it);
	pthread_mutex_lock(&a->lock);
	a->stats.dropped++;
	a->stats.drop_reason = "out of memory";
	pthread_mutex_unlock(&a->lock);
	return -ENOMEM;
}

int wimd_archive_submit(struct wimd_archive *a, const struct wim_vehicle_record *r,
			const struct wim_snippet *sn, int n_sn)
{
	return wimd_archive_submit_json(a, r, NULL, sn, n_sn);
}

static int submit_strings(struct wimd_archive *a, enum item_kind kind, int lane, const char *s1,
			  const char *s2, const char *s3)
{
	if (!a)
		return -EINVAL;
	struct item *it = item_new(kind);
	if (!it)
		return -ENOMEM;
	it->lane = lane;
	it->s1 = xstrdup(s1);
	it->s2 = xstrdup(s2);
	it->s3 = xstrdup(s3);
	if ((s1 && !it->s1) || (s2 && !it->s2) || (s3 && !it->s3)) {
		item_free(it);
		return -ENOMEM;
	}
	it->bytes += (s1 ? strlen(s1) : 0) + (s2 ? strlen(s2) : 0) + (s3 ? strlen(s3) : 0);
	int ret = enqueue(a, it);
	if (ret)
		item_free(it);
	return ret;
}

int wimd_archive_mark_published(struct wimd_archive *a, const char *record_id, const char *sink)
{
	if (!record_id || !sink)
		return -EINVAL;
	return submit_strings(a, IT_PUBLISHED, 0, record_id, sink, NULL);
}

int wimd_archive_log_health(struct wimd_archive *a, const char *json)
{
	if (!json)
		return -EINVAL;
	return submit_strings(a, IT_HEALTH, 0, json, NULL, NULL);
}

int wimd_archive_log_event(struct wimd_archive *a, const char *source, const char *event, const char *detail)
{
	if (!source || !event)
		return -EINVAL;
	return submit_strings(a, IT_EVENT, 0, source, event, detail);
}

int wimd_archive_log_calibration(struct wimd_archive *a, int lane, const char *calibration_id,
				 const char *json)
{
	if (!calibration_id || !json)
		return -EINVAL;
	return submit_strings(a, IT_CALIBRATION, lane, calibration_id, json, NULL);
}

int wimd_archive_log_config(struct wimd_archive *a, const char *path, const char *text)
{
	if (!text)
		return -EINVAL;
	return submit_strings(a, IT_CONFIG, 0, path ? path : "", text, NULL);
}

static char *calibration_json(int lane, const struct wim_calibration_cfg *c)
{
	json_t *sp = json_array(), *fa = json_array();
	for (int i = 0; i < c->n_points && i < WIM_CFG_MAX_CAL_POINTS; i++) {
		json_array_append_new(sp, json_real(c->speed_kmh[i]));
		json_array_append_new(fa, json_real(c->factor_at[i]));
	}
	json_t *o = json_pack("{s:i,s:s,s:s,s:f,s:o,s:o,s:f,s:f,s:f,s:f,s:f,s:f}", "lane", lane, "id", c->id,
			      "date", c->date, "factor", c->factor, "speed_kmh", sp, "factor_at", fa,
			      "speed_factor", c->speed_factor, "min_speed_kmh", c->min_speed_kmh,
			      "max_speed_kmh", c->max_speed_kmh, "max_load_kn", c->max_load_kn,
			      "residual_rel", c->residual_rel, "steer_target_kn", c->steer_target_kn);
	if (!o)
		return NULL;
	char *s = json_dumps(o, JSON_COMPACT | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(12));
	json_decref(o);
	return s;
}

int wimd_archive_log_config_model(struct wimd_archive *a, const struct wim_config *cfg)
{
	if (!a || !cfg)
		return -EINVAL;
	int ret = 0;
	for (int i = 0; i < cfg->n_lanes && i < WIM_MAX_LANES; i++) {
		const struct wim_lane_cfg *l = &cfg->lanes[i];
		char *js = calibration_json(l->lane, &l->cal);
		int r = js ? wimd_archive_log_calibration(a, l->lane, l->cal.id, js) : -ENOMEM;
		free(js);
		if (r && !ret)
			ret = r;
	}
	return ret;
}

int wimd_archive_debug_sql(struct wimd_archive *a, const char *sql)
{
	if (!a || !sql)
		return -EINVAL;
	struct item *it = item_new(IT_SQL);
	if (!it || !(it->s1 = strdup(sql))) {
		item_free(it);
		return -ENOMEM;
	}
	int ret = enqueue(a, it);
	if (ret) {
		item_free(it);
		return ret;
	}
	pthread_mutex_lock(&a->lock);
	while (!it->finished)
		pthread_cond_wait(&a->done, &a->lock);
	pthread_mutex_unlock(&a->lock);
	ret = it->result;
	item_free(it);
	return ret;
}

void wimd_archive_set_committed_cb(struct wimd_archive *a, wimd_archive_committed_fn cb, void *ctx)
{
	pthread_mutex_lock(&a->lock);
	a->cb = cb;
	a->cb_ctx = ctx;
	pthread_mutex_unlock(&a->lock);
}

int wimd_archive_sync(struct wimd_archive *a, double timeout_s)
{
	if (!a)
		return -EINVAL;
	struct timespec ts;
	timespec_at(&ts, mono_ns() + (int64_t)(timeout_s * 1e9));
	int ret = 0;
	pthread_mutex_lock(&a->lock);
	uint64_t target = a->seq_in;
	if (a->sync_target < target)
		a->sync_target = target;
	pthread_cond_signal(&a->wake);
	while (a->seq_out < target && ret == 0)
		if (pthread_cond_timedwait(&a->done, &a->lock, &ts) == ETIMEDOUT)
			ret = a->seq_out < target ? -ETIMEDOUT : 0;
	pthread_mutex_unlock(&a->lock);
	return ret;
}

void wimd_archive_get_stats(struct wimd_archive *a, struct wimd_archive_stats *ret)
{
	pthread_mutex_lock(&a->lock);
	*ret = a->stats;
	ret->backlog = a->seq_in - a->seq_out;
	pthread_mutex_unlock(&a->lock);
}

/* ---- reading ---- */

int wimd_archive_pending(struct wimd_archive *a, const char *sink, int max, wimd_archive_pending_fn cb,
			 void *ctx)
{
	if (!a || !sink || !cb || max < 0)
		return -EINVAL;
	pthread_mutex_lock(&a->rlock);
	int ret = 0;
	if (!a->rdb) {
		int rc = sqlite3_open_v2(a->cfg.path, &a->rdb, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX,
					 NULL);
		if (rc != SQLITE_OK) {
			log_error(TAG, "%s: cannot open for reading: %s", a->cfg.path, sqlite3_errstr(rc));
			sqlite3_close_v2(a->rdb);
			a->rdb = NULL;
			ret = sql_errno(rc) ? sql_errno(rc) : -EIO;
			goto unlock;
		}
		sqlite3_busy_timeout(a->rdb, a->opts.busy_timeout_ms);
	}
	sqlite3_stmt *s = NULL;
	int rc = sqlite3_prepare_v2(
		a->rdb,
		"SELECT o.record_id, v.json FROM outbox o JOIN vehicles v ON v.record_id = o.record_id"
		" WHERE o.sink = ?1 AND o.published_at IS NULL ORDER BY v.t_ns, v.id LIMIT ?2",
		-1, &s, NULL);
	if (rc != SQLITE_OK) {
		log_error(TAG, "pending: %s", sqlite3_errmsg(a->rdb));
		ret = -EIO;
		goto unlock;
	}
	sqlite3_bind_text(s, 1, sink, -1, SQLITE_STATIC);
	sqlite3_bind_int(s, 2, max);
	while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
		ret++;
		if (cb(ctx, (const char *)sqlite3_column_text(s, 0), (const char *)sqlite3_column_text(s, 1)))
			break;
	}
	if (rc != SQLITE_ROW && rc != SQLITE_DONE) {
		log_error(TAG, "pending: %s", sqlite3_errmsg(a->rdb));
		ret = sql_errno(rc) ? sql_errno(rc) : -EIO;
	}
	sqlite3_finalize(s);
unlock:
	pthread_mutex_unlock(&a->rlock);
	return ret;
}

void wimd_archive_snippets_free(struct wimd_snippet_data *s, int n)
{
	for (int i = 0; s && i < n; i++)
		free(s[i].samples);
	free(s);
}

int wimd_archive_read_snippets(struct sqlite3 *db, const char *record_id, struct wimd_snippet_data **ret,
			       int *ret_n)
{
	sqlite3_stmt *s = NULL;
	int rc = sqlite3_prepare_v2(
		db,
		"SELECT stream_id, t0_ns, sample_rate_hz, n_channels, n_samples, encoding, data, crc32"
		" FROM snippets WHERE record_id = ?1 ORDER BY id",
		-1, &s, NULL);
	if (rc != SQLITE_OK)
		return sql_errno(rc) ? sql_errno(rc) : -EIO;
	sqlite3_bind_text(s, 1, record_id, -1, SQLITE_STATIC);
	struct wimd_snippet_data *out = NULL;
	int n = 0, err = 0;
	while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
		struct wimd_snippet_data *grown = realloc(out, (size_t)(n + 1) * sizeof(*out));
		if (!grown) {
			err = -ENOMEM;
			break;
		}
		out = grown;
		struct wimd_snippet_data *d = &out[n++];
		memset(d, 0, sizeof(*d));
		d->sn.stream_id = (uint32_t)sqlite3_column_int64(s, 0);
		d->sn.t0_ns = sqlite3_column_int64(s, 1);
		d->sn.sample_rate_hz = (uint32_t)sqlite3_column_int64(s, 2);
		d->sn.n_channels = sqlite3_column_int(s, 3);
		d->sn.n_samples = sqlite3_column_int(s, 4);
		const char *enc = (const char *)sqlite3_column_text(s, 5);
		bool zstd = enc && !strcmp(enc, WIMD_ARCHIVE_SNIPPET_ENCODING);
		if (!enc || (!zstd && strcmp(enc, WIMD_ARCHIVE_SNIPPET_ENCODING_ZLIB)) ||
		    d->sn.n_channels <= 0 || d->sn.n_samples < 0 ||
		    (int64_t)d->sn.n_channels * d->sn.n_samples > (INT64_C(1) << 28)) {
			err = -EPROTO;
			break;
		}
		const void *blob = sqlite3_column_blob(s, 6);
		int blob_len = sqlite3_column_bytes(s, 6);
		uLongf len = (uLongf)d->sn.n_channels * (uLongf)d->sn.n_samples * sizeof(float);
		d->samples = malloc(len ? len : 1);
		if (!d->samples) {
			err = -ENOMEM;
			break;
		}
		uLongf got = len;
		bool unpacked;
		if (zstd) {
			size_t n_out = ZSTD_decompress(d->samples, len, blob ? blob : (const void *)"",
						       (size_t)blob_len);
			unpacked = !ZSTD_isError(n_out) && n_out == len;
		} else {
			unpacked = uncompress((Bytef *)d->samples, &got, blob ? blob : (const void *)"",
					      (uLong)blob_len) == Z_OK &&
				   got == len;
		}
		if (!unpacked || (uint32_t)crc32(crc32(0L, Z_NULL, 0), (const Bytef *)d->samples,
						 (uInt)len) != (uint32_t)sqlite3_column_int64(s, 7)) {
			err = -EBADMSG;
			break;
		}
#if __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
		uint32_t *w = (uint32_t *)d->samples;
		for (size_t k = 0; k < len / 4; k++)
			w[k] = __builtin_bswap32(w[k]);
#endif
		d->sn.samples = d->samples;
	}
	if (!err && rc != SQLITE_DONE)
		err = sql_errno(rc) ? sql_errno(rc) : -EIO;
	sqlite3_finalize(s);
	if (!err && n == 0)
		err = -ENOENT;
	if (err) {
		wimd_archive_snippets_free(out, n);
		return err;
	}
	*ret = out;
	*ret_n = n;
	return 0;
}

/* ---- the archive as a sink ---- */

static int sink_start(struct wimd_sink *s)
{
	return 0;
}

static int sink_vehicle(struct wimd_sink *s, const struct wim_vehicle_record *r, const char *json,
			const struct wim_snippet *snippets, int n_snippets)
{
	return wimd_archive_submit_json(s->priv, r, json, snippets, n_snippets);
}

static int sink_axle(struct wimd_sink *s, const struct wim_axle_event *e)
{
	return 0; /* axles are archived with their vehicle */
}

static char *health_json(const struct wimd_health *h)
{
	json_t *src = json_array();
	for (int i = 0; i < h->n_sources && i < WIM_CFG_MAX_SOURCES; i++)
		json_array_append_new(src, json_pack("{s:s,s:i,s:I,s:I,s:I,s:I}", "name", h->sources[i].name,
						     "state", h->sources[i].state, "frames",
						     (json_int_t)h->sources[i].frames, "rejected",
						     (json_int_t)h->sources[i].rejected, "dropped",
						     (json_int_t)h->sources[i].dropped, "restarts",
						     (json_int_t)h->sources[i].restarts));
	json_t *lanes = json_array();
	for (int i = 0; i < h->pipeline.n_lanes && i < WIM_MAX_LANES; i++) {
		const struct wim_lane_health *l = &h->pipeline.lanes[i];
		json_array_append_new(lanes, json_pack("{s:i,s:I,s:I,s:I,s:f,s:i,s:I,s:I,s:I,s:f}", "lane",
						       l->lane, "vehicles", (json_int_t)l->vehicles, "axles",
						       (json_int_t)l->axles, "flagged",
						       (json_int_t)l->flagged, "gap_mm", l->gap_mm, "gap_ok",
						       l->gap_ok, "zero_resets", (json_int_t)l->zero_resets,
						       "deconv_used", (json_int_t)l->deconv_used,
						       "deconv_refused", (json_int_t)l->deconv_refused,
						       "deconv_fit_ratio", l->deconv_fit_ratio));
	}
	json_t *ch = json_array();
	for (int i = 0; i < h->pipeline.n_channels && i < WIM_CFG_MAX_CHANNELS; i++) {
		const struct wim_channel_health *c = &h->pipeline.channels[i];
		json_array_append_new(ch, json_pack("{s:s,s:i,s:i,s:f,s:f}", "name", c->name, "lane", c->lane,
						    "status", (int)c->status, "zero_kn", c->zero_kn,
						    "noise_kn", c->noise_kn));
	}
	json_t *o = json_pack("{s:I,s:s,s:I,s:I,s:I,s:I,s:I,s:I,s:I,s:b,s:b,s:s,s:o,s:o,s:o}", "t_ns",
			      (json_int_t)h->t_ns, "state", h->state, "records_archived",
			      (json_int_t)h->records_archived, "records_published_dds",
			      (json_int_t)h->records_published_dds, "records_published_mqtt",
			      (json_int_t)h->records_published_mqtt, "records_dropped",
			      (json_int_t)h->records_dropped, "archive_errors", (json_int_t)h->archive_errors,
			      "archive_backlog", (json_int_t)h->archive_backlog, "mqtt_pending",
			      (json_int_t)h->mqtt_pending, "mqtt_connected", h->mqtt_connected, "dds_ok",
			      h->dds_ok, "alarm", h->alarm, "sources", src, "lanes", lanes, "channels", ch);
	if (!o)
		return NULL;
	char *s = json_dumps(o, JSON_COMPACT | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(9));
	json_decref(o);
	return s;
}

static int sink_health(struct wimd_sink *s, const struct wimd_health *h)
{
	char *js = health_json(h);
	if (!js)
		return -ENOMEM;
	int ret = wimd_archive_log_health(s->priv, js);
	free(js);
	return ret;
}

static void sink_stop(struct wimd_sink *s)
{
	wimd_archive_close(s->priv);
	s->priv = NULL;
}

static void sink_destroy(struct wimd_sink *s)
{
	if (!s)
		return;
	wimd_archive_close(s->priv);
	free(s);
}

static const struct wimd_sink_ops archive_sink_ops = {
	.name = "archive",
	.start = sink_start,
	.vehicle = sink_vehicle,
	.axle = sink_axle,
	.health = sink_health,
	.stop = sink_stop,
	.destroy = sink_destroy,
};

int wimd_archive_sink_create(const struct wim_config *cfg, const struct wimd_archive_opts *opts,
			     const char *config_text, struct wimd_sink **ret, char *err, size_t errlen)
{
	struct wimd_sink *s = calloc(1, sizeof(*s));
	if (!s) {
		set_err(err, errlen, "archive: out of memory");
		return -ENOMEM;
	}
	struct wimd_archive *a;
	int r = wimd_archive_open_opts(&cfg->archive, opts, cfg->path[0] ? cfg->path : NULL, config_text, &a,
				       err, errlen);
	if (r) {
		free(s);
		return r;
	}
	wimd_archive_log_config_model(a, cfg);
	s->ops = &archive_sink_ops;
	s->cfg = cfg;
	s->priv = a;
	*ret = s;
	return 0;
}

struct wimd_archive *wimd_archive_sink_get(struct wimd_sink *s)
{
	return s ? s->priv : NULL;
}
