/* test_archive.c: the SQLite archive of wimd on real files: rows as submitted, commit order and
 * batching, checkpoints after publishing, migrations, retention, disk full and recovery,
 * never-blocking submit, the outbox, snippets bit-exact. Helper modes for the integration test
 * and the throughput measurement:
 *   test_archive --make-archive PATH     a deterministic archive for tests/integration/test_query.sh
 *   test_archive --bench N [DIR]         records/s with snippets (N records, archive in DIR) */
#include <dirent.h>
#include <float.h>
#include <inttypes.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#include <cmocka.h>
#include <sqlite3.h>
#include <zlib.h>

#include "archive.h"
#include "log.h"

/* ---- fixtures ---- */

static char tmpdir[128];
static char dbpath[200];

static int setup_dir(void **state)
{
	snprintf(tmpdir, sizeof(tmpdir), "/tmp/wim-archive-XXXXXX");
	if (!mkdtemp(tmpdir))
		return -1;
	snprintf(dbpath, sizeof(dbpath), "%s/archive.db", tmpdir);
	return 0;
}

static int teardown_dir(void **state)
{
	DIR *d = opendir(tmpdir);
	struct dirent *e;
	while (d && (e = readdir(d))) {
		if (e->d_name[0] == '.')
			continue;
		char p[600];
		snprintf(p, sizeof(p), "%s/%s", tmpdir, e->d_name);
		unlink(p);
	}
	if (d)
		closedir(d);
	rmdir(tmpdir);
	return 0;
}

static const char *const classes[] = { "Pkw", "Lkw", "LkwA", "Sattel", "Bus" };

static int64_t now_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_REALTIME, &ts);
	return (int64_t)ts.tv_sec * WIM_NS_PER_S + ts.tv_nsec;
}

static void sleep_ms(int ms)
{
	struct timespec ts = { ms / 1000, (long)(ms % 1000) * 1000000L };
	nanosleep(&ts, NULL);
}

static void make_record(struct wim_vehicle_record *r, int i, int64_t t_ns, int lane)
{
	memset(r, 0, sizeof(*r));
	r->schema_version = WIM_RECORD_SCHEMA_VERSION;
	snprintf(r->station_id, sizeof(r->station_id), "T1");
	r->lane = lane;
	r->lanes_mask = 1 << (lane - 1);
	r->t_ns = t_ns;
	r->speed_kmh = 60 + i % 40;
	r->lateral_offset_m = 0.01 * (i % 21 - 10);
	r->n_axles = 2 + i % 4;
	double x = 0;
	for (int k = 0; k < r->n_axles; k++) {
		struct wim_axle_record *a = &r->axles[k];
		double sp = k ? 1.3 + 0.5 * k : 0;
		x += sp;
		a->t_ns = t_ns + (int64_t)(x / (r->speed_kmh / 3.6) * 1e9);
		a->load_kn = 40 + (i * 7 + k * 13) % 60;
		a->load_left_kn = a->load_kn * 0.52;
		a->load_right_kn = a->load_kn * 0.48;
		a->uncertainty_kn = 2.5;
		a->spacing_m = sp;
		a->speed_kmh = r->speed_kmh;
		a->lateral_offset_m = r->lateral_offset_m;
		a->group = k;
		r->gvw_kn += a->load_kn;
	}
	r->n_groups = r->n_axles;
	for (int g = 0; g < r->n_groups; g++)
		r->groups[g] = (struct wim_group_record){ g, 1, r->axles[g].load_kn, 115 };
	r->gvw_uncertainty_kn = 5;
	r->length_m = x;
	snprintf(r->class_tls, sizeof(r->class_tls), "%s", classes[i % 5]);
	snprintf(r->class_tls5, sizeof(r->class_tls5), "%s", i % 5 == 0 ? "Pkw" : "Lkw");
	r->class_fhwa = 2 + i % 12;
	r->flags = i % 3 == 0 ? WIM_FLAG_PARTIAL : 0;
	r->overload = i % 7 == 0 ? WIM_OVERLOAD_GROSS : 0;
	r->valid = r->flags == 0;
	snprintf(r->method, sizeof(r->method), "area");
	snprintf(r->calibration_id, sizeof(r->calibration_id), "cal-1");
	wim_record_make_id(r);
}

/* incompressible unless smooth: noise makes the size tests meaningful */
static void fill_samples(float *s, size_t n, uint32_t seed, bool noise)
{
	uint32_t x = seed * 2654435761u + 1;
	for (size_t k = 0; k < n; k++) {
		x ^= x << 13;
		x ^= x >> 17;
		x ^= x << 5;
		double v = 10 * sin(0.001 * (double)k) + (noise ? (double)x / 4294967296.0 * 100 : 0);
		s[k] = (float)v;
	}
}

struct snipbuf {
	struct wim_snippet sn;
	float *samples;
};

static void make_snippet(struct snipbuf *b, int64_t t0_ns, int n_ch, int n_s, uint32_t seed, bool noise)
{
	b->samples = malloc((size_t)n_ch * (size_t)n_s * sizeof(float));
	fill_samples(b->samples, (size_t)n_ch * (size_t)n_s, seed, noise);
	b->sn = (struct wim_snippet){ .stream_id = 7,
				      .t0_ns = t0_ns,
				      .sample_rate_hz = 5000,
				      .n_channels = n_ch,
				      .n_samples = n_s,
				      .samples = b->samples };
}

static void cfg_init(struct wim_archive_cfg *c, int batch_max, double batch_max_s)
{
	memset(c, 0, sizeof(*c));
	snprintf(c->path, sizeof(c->path), "%s", dbpath);
	c->snippets = true;
	c->batch_max = batch_max;
	c->batch_max_s = batch_max_s;
}

static struct wimd_archive *open_ok(const struct wim_archive_cfg *c, const struct wimd_archive_opts *o,
				    const char *cfg_text)
{
	struct wimd_archive *a = NULL;
	char err[256] = "";
	int r = wimd_archive_open_opts(c, o, cfg_text ? "/etc/wimd/wimd.yaml" : NULL, cfg_text, &a, err,
				       sizeof(err));
	if (r)
		print_error("open: %s\n", err);
	assert_int_equal(r, 0);
	assert_non_null(a);
	return a;
}

static int submit_n(struct wimd_archive *a, int first, int n, int64_t t0, int64_t dt, int n_samples,
		    bool noise)
{
	int ok = 0;
	for (int i = first; i < first + n; i++) {
		struct wim_vehicle_record r;
		make_record(&r, i, t0 + (int64_t)(i - first) * dt, 1 + i % 2);
		struct snipbuf b;
		make_snippet(&b, r.t_ns - 500000000, 7, n_samples, (uint32_t)i, noise);
		if (wimd_archive_submit(a, &r, &b.sn, 1) == 0)
			ok++;
		free(b.samples);
	}
	return ok;
}

static sqlite3 *db_open(void)
{
	sqlite3 *db = NULL;
	assert_int_equal(sqlite3_open_v2(dbpath, &db, SQLITE_OPEN_READWRITE, NULL), SQLITE_OK);
	sqlite3_busy_timeout(db, 2000);
	return db;
}

static int64_t q_int(sqlite3 *db, const char *fmt, ...)
{
	char sql[1024];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(sql, sizeof(sql), fmt, ap);
	va_end(ap);
	sqlite3_stmt *s = NULL;
	if (sqlite3_prepare_v2(db, sql, -1, &s, NULL) != SQLITE_OK)
		fail_msg("%s: %s", sql, sqlite3_errmsg(db));
	int64_t v = sqlite3_step(s) == SQLITE_ROW ? sqlite3_column_int64(s, 0) : INT64_MIN;
	sqlite3_finalize(s);
	return v;
}

static char *q_text(sqlite3 *db, const char *sql)
{
	sqlite3_stmt *s = NULL;
	if (sqlite3_prepare_v2(db, sql, -1, &s, NULL) != SQLITE_OK)
		fail_msg("%s: %s", sql, sqlite3_errmsg(db));
	char *v = NULL;
	if (sqlite3_step(s) == SQLITE_ROW && sqlite3_column_text(s, 0))
		v = strdup((const char *)sqlite3_column_text(s, 0));
	sqlite3_finalize(s);
	return v;
}

static void exec_ok(sqlite3 *db, const char *sql)
{
	char *msg = NULL;
	if (sqlite3_exec(db, sql, NULL, NULL, &msg) != SQLITE_OK)
		fail_msg("%s: %s", sql, msg);
}

static struct wimd_archive_stats stats_of(struct wimd_archive *a)
{
	struct wimd_archive_stats s;
	wimd_archive_get_stats(a, &s);
	return s;
}

/* poll a counter until it reaches want (the writer works on its own schedule) */
#define WAIT_FOR(a, cond, timeout_ms)                                                                        \
	do {                                                                                                 \
		struct wimd_archive_stats st_;                                                               \
		int waited_ = 0;                                                                             \
		for (;;) {                                                                                   \
			wimd_archive_get_stats((a), &st_);                                                   \
			const struct wimd_archive_stats *S = &st_;                                           \
			(void)S;                                                                             \
			if (cond)                                                                            \
				break;                                                                       \
			if (waited_ >= (timeout_ms))                                                         \
				fail_msg("timeout waiting for %s", #cond);                                   \
			sleep_ms(5);                                                                         \
			waited_ += 5;                                                                        \
		}                                                                                            \
	} while (0)

/* ---- rows as submitted ---- */

static void rows_as_submitted(void **state)
{
	struct wim_archive_cfg c;
	cfg_init(&c, 10, 0.05);
	const char *cfg_text = "station:\n  id: T1\n";
	struct wimd_archive *a = open_ok(&c, NULL, cfg_text);
	assert_int_equal(submit_n(a, 0, 25, INT64_C(1780300800) * WIM_NS_PER_S, WIM_NS_PER_S, 1000, false),
			 25);
	wimd_archive_close(a);

	sqlite3 *db = db_open();
	assert_int_equal(q_int(db, "SELECT count(*) FROM vehicles"), 25);
	assert_int_equal(q_int(db, "SELECT max(version) FROM schema_version"), WIMD_ARCHIVE_SCHEMA_VERSION);
	char *mode = q_text(db, "PRAGMA journal_mode");
	assert_string_equal(mode, "wal");
	free(mode);
	assert_int_equal(q_int(db, "PRAGMA auto_vacuum"), 2);
	assert_int_equal(q_int(db, "SELECT count(*) FROM snippets"), 25);
	assert_int_equal(q_int(db, "SELECT count(*) FROM config_history"), 1);
	int64_t axles = 0;
	for (int i = 0; i < 25; i++) {
		struct wim_vehicle_record r;
		make_record(&r, i, INT64_C(1780300800) * WIM_NS_PER_S + (int64_t)i * WIM_NS_PER_S, 1 + i % 2);
		axles += r.n_axles;
		char sql[256];
		snprintf(sql, sizeof(sql), "SELECT json FROM vehicles WHERE record_id = '%s'", r.record_id);
		char *js = q_text(db, sql), *want = wim_record_to_json(&r);
		assert_non_null(js);
		assert_string_equal(js, want);
		free(js);
		free(want);
		assert_int_equal(q_int(db,
				       "SELECT count(*) FROM vehicles WHERE record_id = '%s' AND lane = %d "
				       "AND t_ns = %lld"
				       " AND n_axles = %d AND abs(gvw_kn - %.17g) < 1e-9 AND class_tls = '%s'"
				       " AND class_fhwa = %d AND flags = %u AND overload = %u AND valid = %d"
				       " AND method = 'area' AND calibration_id = 'cal-1' AND station = 'T1'"
				       " AND time LIKE '2026-06-01T%%Z' AND archived_at LIKE '20%%Z'",
				       r.record_id, r.lane, (long long)r.t_ns, r.n_axles, r.gvw_kn,
				       r.class_tls, r.class_fhwa, r.flags, r.overload, r.valid),
				 1);
		assert_int_equal(
			q_int(db,
			      "SELECT count(*) FROM axles WHERE record_id = '%s' AND axle_index = %d"
			      " AND abs(load_kn - %.17g) < 1e-9 AND t_ns = %lld AND group_index = %d",
			      r.record_id, r.n_axles - 1, r.axles[r.n_axles - 1].load_kn,
			      (long long)r.axles[r.n_axles - 1].t_ns, r.axles[r.n_axles - 1].group),
			1);
	}
	assert_int_equal(q_int(db, "SELECT count(*) FROM axles"), axles);
	sqlite3_close(db);

	/* same configuration: no new history row; a changed one: a new row; a record again: duplicate */
	a = open_ok(&c, NULL, cfg_text);
	struct wim_vehicle_record r;
	make_record(&r, 3, INT64_C(1780300800) * WIM_NS_PER_S + 3 * WIM_NS_PER_S, 2);
	assert_int_equal(wimd_archive_submit(a, &r, NULL, 0), 0);
	assert_int_equal(wimd_archive_sync(a, 5), 0);
	struct wimd_archive_stats s = stats_of(a);
	assert_int_equal(s.duplicates, 1);
	assert_int_equal(s.committed, 0);
	wimd_archive_close(a);
	a = open_ok(&c, NULL, "station:\n  id: T2\n");
	wimd_archive_close(a);
	db = db_open();
	assert_int_equal(q_int(db, "SELECT count(*) FROM vehicles"), 25);
	assert_int_equal(q_int(db, "SELECT count(*) FROM config_history"), 2);
	assert_int_equal(q_int(db, "SELECT count(*) FROM config_history WHERE text LIKE '%%T2%%'"
				   " AND path = '/etc/wimd/wimd.yaml' AND crc32 != 0"),
			 1);
	sqlite3_close(db);
}

/* ---- the committed callback: after COMMIT, in submission order ---- */

struct cb_log {
	int n;
	char ids[200][WIM_RECORD_ID_LEN];
	int visible; /* how many were already readable from another connection */
	bool json_ok;
};

static void on_committed(void *ctx, const struct wim_vehicle_record *r, const char *json)
{
	struct cb_log *l = ctx;
	if (l->n < 200)
		snprintf(l->ids[l->n], sizeof(l->ids[0]), "%s", r->record_id);
	l->n++;
	l->json_ok &= json && strstr(json, r->record_id) != NULL;
	sqlite3 *db = NULL;
	if (sqlite3_open_v2(dbpath, &db, SQLITE_OPEN_READONLY, NULL) == SQLITE_OK) {
		char sql[256];
		snprintf(sql, sizeof(sql), "SELECT count(*) FROM vehicles WHERE record_id = '%s'",
			 r->record_id);
		sqlite3_stmt *s = NULL;
		if (sqlite3_prepare_v2(db, sql, -1, &s, NULL) == SQLITE_OK && sqlite3_step(s) == SQLITE_ROW &&
		    sqlite3_column_int(s, 0) == 1)
			l->visible++;
		sqlite3_finalize(s);
	}
	sqlite3_close(db);
}

static void committed_callback_order(void **state)
{
	struct wim_archive_cfg c;
	cfg_init(&c, 10, 0.02);
	struct wimd_archive *a = open_ok(&c, NULL, NULL);
	struct cb_log *l = calloc(1, sizeof(*l));
	l->json_ok = true;
	wimd_archive_set_committed_cb(a, on_committed, l);
	/* out of time order on purpose: the callback follows submission, not t_ns */
	int64_t t0 = INT64_C(1780300800) * WIM_NS_PER_S;
	for (int i = 0; i < 57; i++) {
		struct wim_vehicle_record r;
		make_record(&r, i, t0 + (int64_t)((i * 37) % 57) * WIM_NS_PER_S, 1);
		assert_int_equal(wimd_archive_submit(a, &r, NULL, 0), 0);
		if (i == 30)
			sleep_ms(50); /* a batch timer in between */
	}
	assert_int_equal(wimd_archive_sync(a, 5), 0);
	assert_int_equal(l->n, 57);
	assert_int_equal(l->visible, 57);
	assert_true(l->json_ok);
	for (int i = 0; i < 57; i++) {
		struct wim_vehicle_record r;
		make_record(&r, i, t0 + (int64_t)((i * 37) % 57) * WIM_NS_PER_S, 1);
		assert_string_equal(l->ids[i], r.record_id);
	}
	assert_int_equal(stats_of(a).committed, 57);
	wimd_archive_close(a);
	free(l);
}

/* ---- snippets after their records: compression off the way to the publishers ---- */

struct snip_log {
	int n;
	int snippets_at_publish; /* the record's snippet rows visible when it was published */
	int vehicles_at_publish;
	sqlite3 *lock_db; /* if set: takes the write lock at the first record (a busy database) */
};

static void on_committed_snip(void *ctx, const struct wim_vehicle_record *r, const char *json)
{
	(void)json;
	struct snip_log *l = ctx;
	l->n++;
	sqlite3 *db = NULL;
	if (sqlite3_open_v2(dbpath, &db, SQLITE_OPEN_READONLY, NULL) == SQLITE_OK) {
		l->vehicles_at_publish +=
			(int)q_int(db, "SELECT count(*) FROM vehicles WHERE record_id = '%s'", r->record_id);
		l->snippets_at_publish +=
			(int)q_int(db, "SELECT count(*) FROM snippets WHERE record_id = '%s'", r->record_id);
	}
	sqlite3_close(db);
	if (l->lock_db && l->n == 1)
		exec_ok(l->lock_db, "BEGIN IMMEDIATE");
}

static void snippets_after_records(void **state)
{
	struct wim_archive_cfg c;
	cfg_init(&c, 10, 0.01);
	struct wimd_archive_opts o;
	wimd_archive_opts_default(&o);
	o.busy_timeout_ms = 50;
	o.retry_min_s = 0.01;
	o.retry_max_s = 0.05;
	struct wimd_archive *a = open_ok(&c, &o, NULL);
	struct snip_log *l = calloc(1, sizeof(*l));
	wimd_archive_set_committed_cb(a, on_committed_snip, l);
	int64_t t0 = INT64_C(1780300800) * WIM_NS_PER_S;
	/* published when the record is committed, before its snippet is */
	assert_int_equal(submit_n(a, 0, 5, t0, WIM_NS_PER_S, 2000, false), 5);
	assert_int_equal(wimd_archive_sync(a, 5), 0);
	assert_int_equal(l->n, 5);
	assert_int_equal(l->vehicles_at_publish, 5);
	assert_int_equal(l->snippets_at_publish, 0);
	sqlite3 *db = db_open();
	assert_int_equal(q_int(db, "SELECT count(*) FROM snippets"), 5);

	/* the database busy between the two transactions: the snippets wait and are retried,
	 * the records are published once */
	l->lock_db = db;
	l->n = 0;
	assert_int_equal(submit_n(a, 10, 3, t0 + 100 * WIM_NS_PER_S, WIM_NS_PER_S, 2000, false), 3);
	WAIT_FOR(a, S->failing, 3000);
	assert_true(l->n >= 1);
	exec_ok(db, "COMMIT");
	l->lock_db = NULL;
	assert_int_equal(wimd_archive_sync(a, 5), 0);
	assert_int_equal(l->n, 3);
	assert_int_equal(q_int(db, "SELECT count(*) FROM snippets"), 8);
	struct wimd_archive_stats st = stats_of(a);
	assert_false(st.failing);
	assert_int_equal(st.committed, 8);
	assert_int_equal(st.snippets_dropped, 0);

	/* a snippet SQLite refuses is counted and left out; its record stays */
	exec_ok(db,
		"CREATE TRIGGER no_snippets BEFORE INSERT ON snippets BEGIN SELECT RAISE(ABORT, 'no'); END");
	assert_int_equal(submit_n(a, 20, 2, t0 + 200 * WIM_NS_PER_S, WIM_NS_PER_S, 2000, false), 2);
	assert_int_equal(wimd_archive_sync(a, 5), 0);
	st = stats_of(a);
	assert_int_equal(st.committed, 10);
	assert_int_equal(st.snippets_dropped, 2);
	assert_int_equal(q_int(db, "SELECT count(*) FROM vehicles"), 10);
	assert_int_equal(q_int(db, "SELECT count(*) FROM snippets"), 8);
	sqlite3_close(db);
	wimd_archive_close(a);
	free(l);
}

/* ---- batches: batch_max records or batch_max_s ---- */

static void batch_commit(void **state)
{
	struct wim_archive_cfg c;
	cfg_init(&c, 10, 60);
	struct wimd_archive *a = open_ok(&c, NULL, NULL);
	int64_t t0 = INT64_C(1780300800) * WIM_NS_PER_S;
	assert_int_equal(submit_n(a, 0, 25, t0, WIM_NS_PER_S, 100, false), 25);
	WAIT_FOR(a, S->committed >= 20, 5000);
	sleep_ms(300);
	struct wimd_archive_stats s = stats_of(a);
	assert_int_equal(s.committed, 20); /* the last 5 wait for batch_max_s (60 s) */
	assert_int_equal(s.transactions, 2);
	assert_int_equal(s.backlog, 5);
	wimd_archive_close(a); /* close commits them */
	sqlite3 *db = db_open();
	assert_int_equal(q_int(db, "SELECT count(*) FROM vehicles"), 25);
	sqlite3_close(db);

	/* a short batch_max_s commits a small batch on its own */
	cfg_init(&c, 1000, 0.05);
	a = open_ok(&c, NULL, NULL);
	assert_int_equal(submit_n(a, 100, 3, t0 + 1000 * WIM_NS_PER_S, WIM_NS_PER_S, 100, false), 3);
	WAIT_FOR(a, S->committed == 3, 3000);
	assert_int_equal(stats_of(a).transactions, 1);
	wimd_archive_close(a);
}

/* ---- checkpoints: after publishing, never inside the COMMIT before it ---- */

/* In WAL mode only a checkpoint writes the database file itself: its size at each committed
 * callback shows whether the checkpoint ran before that record was published. */
struct ckpt_log {
	int n;
	off_t db_size[32];
};

static void on_committed_size(void *ctx, const struct wim_vehicle_record *r, const char *json)
{
	(void)r;
	(void)json;
	struct ckpt_log *l = ctx;
	struct stat st;
	if (l->n < 32)
		l->db_size[l->n] = stat(dbpath, &st) == 0 ? st.st_size : -1;
	l->n++;
}

static void checkpoint_after_publishing(void **state)
{
	struct wim_archive_cfg c;
	cfg_init(&c, 1, 0.001);
	struct wimd_archive *a = open_ok(&c, NULL, NULL);
	struct ckpt_log *l = calloc(1, sizeof(*l));
	wimd_archive_set_committed_cb(a, on_committed_size, l);
	int64_t t0 = INT64_C(1780300800) * WIM_NS_PER_S;
	/* one record at a time, about 230 pages each (1 MB of noise barely compresses): the WAL
	 * passes 1000 pages with the fourth or fifth */
	const int n = 8;
	for (int i = 0; i < n; i++) {
		assert_int_equal(submit_n(a, i, 1, t0 + i * WIM_NS_PER_S, WIM_NS_PER_S, 36000, true), 1);
		WAIT_FOR(a, S->committed == (uint64_t)i + 1, 5000);
		sleep_ms(20);
	}
	assert_int_equal(l->n, n);
	wimd_archive_close(a);
	sqlite3 *db = db_open();
	int64_t page = q_int(db, "PRAGMA page_size");
	/* the first callback that sees the database file grown, and what was committed before it */
	int first = -1;
	for (int i = 0; i < n && first < 0; i++)
		if (l->db_size[i] > 2 * 1024 * 1024)
			first = i;
	assert_true(first > 0);
	int64_t before = q_int(db, "SELECT sum(length(data)) FROM snippets WHERE id <= %d", first);
	sqlite3_close(db);
	/* SQLite's automatic checkpoint runs inside the COMMIT that takes the WAL past 1000 pages,
	 * so that record's callback would already see the file grown, with less than 1000 pages
	 * committed before it. Here the checkpoint follows the callback. */
	assert_true(before >= 900 * page);
	assert_true(l->db_size[first - 1] < 2 * 1024 * 1024);
	free(l);
}

/* under a sustained load the writer is never idle: the WAL is checkpointed all the same */
static void checkpoint_under_load(void **state)
{
	struct wim_archive_cfg c;
	cfg_init(&c, 2, 0.001);
	struct wimd_archive *a = open_ok(&c, NULL, NULL);
	int64_t t0 = INT64_C(1780300800) * WIM_NS_PER_S;
	int ok = 0;
	for (int i = 0; i < 60; i++) {
		ok += submit_n(a, i, 1, t0 + i * WIM_NS_PER_S, WIM_NS_PER_S, 36000, true);
		if (i % 10 == 9)
			assert_int_equal(wimd_archive_sync(a, 10), 0);
	}
	assert_int_equal(ok, 60);
	char wal[256];
	snprintf(wal, sizeof(wal), "%s-wal", dbpath);
	struct stat st_db, st_wal;
	assert_int_equal(stat(dbpath, &st_db), 0);
	assert_int_equal(stat(wal, &st_wal), 0);
	/* about 55 MB committed: most of it is in the database file, the WAL stays near its cap */
	assert_true(st_db.st_size > 30 * 1024 * 1024);
	assert_true(st_wal.st_size < 24 * 1024 * 1024);
	wimd_archive_close(a);
}

/* ---- migrations ---- */

/* schema version 1 as it was shipped: the test keeps its own copy */
static const char v1_sql[] =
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
	"CREATE INDEX source_events_t ON source_events (t_ns);"
	"INSERT INTO schema_version VALUES (1, '2026-01-01T00:00:00Z', 'v1');"
	"INSERT INTO vehicles (record_id, station, lane, t_ns, time, n_axles, valid, json, archived_at)"
	" VALUES ('T1-1-1', 'T1', 1, 1, '1970-01-01T00:00:00.000000Z', 2, 1, '{}', '2026-01-01T00:00:00Z');"
	"INSERT INTO axles (record_id, axle_index, t_ns, load_kn) VALUES ('T1-1-1', 0, 1, 50), ('T1-1-1', 1, "
	"2, 60);";

static sqlite3 *db_create(void)
{
	sqlite3 *db = NULL;
	assert_int_equal(sqlite3_open_v2(dbpath, &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, NULL),
			 SQLITE_OK);
	return db;
}

static void migration_from_v1(void **state)
{
	sqlite3 *db = db_create();
	exec_ok(db, v1_sql);
	sqlite3_close(db);

	struct wim_archive_cfg c;
	cfg_init(&c, 10, 0.02);
	struct wimd_archive_opts o;
	wimd_archive_opts_default(&o);
	o.outbox_sinks = "mqtt";
	struct wimd_archive *a = open_ok(&c, &o, NULL);
	assert_int_equal(submit_n(a, 0, 3, INT64_C(1780300800) * WIM_NS_PER_S, WIM_NS_PER_S, 100, false), 3);
	wimd_archive_close(a);

	db = db_open();
	assert_int_equal(q_int(db, "SELECT max(version) FROM schema_version"), 2);
	assert_int_equal(q_int(db, "SELECT count(*) FROM schema_version"), 2);
	assert_int_equal(q_int(db, "SELECT count(*) FROM vehicles"), 4);
	assert_int_equal(q_int(db, "SELECT count(*) FROM axles WHERE record_id = 'T1-1-1'"), 2);
	assert_int_equal(q_int(db, "SELECT count(*) FROM outbox WHERE published_at IS NULL"), 3);
	assert_int_equal(q_int(db, "SELECT count(*) FROM sqlite_master WHERE name IN ('calibration_history',"
				   " 'config_history', 'outbox', 'outbox_pending')"),
			 4);
	sqlite3_close(db);
}

static void migration_failure_rolls_back(void **state)
{
	sqlite3 *db = db_create();
	exec_ok(db, v1_sql);
	/* something in the way of step 2: its CREATE TABLE outbox fails */
	exec_ok(db, "CREATE TABLE outbox (x)");
	sqlite3_close(db);
	struct wim_archive_cfg c;
	cfg_init(&c, 10, 0.02);
	struct wimd_archive *a = NULL;
	char err[256] = "";
	assert_int_equal(wimd_archive_open(&c, NULL, NULL, &a, err, sizeof(err)), -EIO);
	assert_null(a);
	assert_non_null(strstr(err, "migration to schema version 2 failed"));
	db = db_open();
	assert_int_equal(q_int(db, "SELECT max(version) FROM schema_version"), 1);
	assert_int_equal(q_int(db, "SELECT count(*) FROM sqlite_master WHERE name = 'calibration_history'"),
			 0);
	sqlite3_close(db);
}

static void migration_refuses_newer(void **state)
{
	sqlite3 *db = db_create();
	exec_ok(db, v1_sql);
	exec_ok(db, "INSERT INTO schema_version VALUES (2, '2027-01-01T00:00:00Z', 'v2'),"
		    " (3, '2028-01-01T00:00:00Z', 'a future version');"
		    "CREATE TABLE future (x)");
	sqlite3_close(db);
	struct wim_archive_cfg c;
	cfg_init(&c, 10, 0.02);
	struct wimd_archive *a = NULL;
	char err[256] = "";
	assert_int_equal(wimd_archive_open(&c, NULL, NULL, &a, err, sizeof(err)), -EPROTONOSUPPORT);
	assert_null(a);
	assert_non_null(strstr(err, "schema version 3 is newer than this wimd knows (2)"));
	db = db_open();
	assert_int_equal(q_int(db, "SELECT max(version) FROM schema_version"), 3); /* untouched */
	sqlite3_close(db);
}

static void not_an_archive(void **state)
{
	sqlite3 *db = db_create();
	exec_ok(db, "CREATE TABLE t (x); INSERT INTO t VALUES (1)");
	sqlite3_close(db);
	struct wim_archive_cfg c;
	cfg_init(&c, 10, 0.02);
	struct wimd_archive *a = NULL;
	char err[256] = "";
	assert_int_equal(wimd_archive_open(&c, NULL, NULL, &a, err, sizeof(err)), -EPROTO);
	assert_non_null(strstr(err, "not a wim archive"));
	unlink(dbpath);
	FILE *f = fopen(dbpath, "w");
	fputs("station:\n  id: T1\n this is a YAML file, not a database, and long enough to have a header "
	      "...\n",
	      f);
	fclose(f);
	assert_int_equal(wimd_archive_open(&c, NULL, NULL, &a, err, sizeof(err)), -EPROTO);
	snprintf(c.path, sizeof(c.path), "%s/no/such/dir/a.db", tmpdir);
	assert_true(wimd_archive_open(&c, NULL, NULL, &a, err, sizeof(err)) < 0);
	assert_non_null(strstr(err, "cannot open"));
}

/* ---- retention ---- */

static void retention_by_age(void **state)
{
	struct wim_archive_cfg c;
	cfg_init(&c, 10, 0.02);
	c.retention_days = 5;
	struct wimd_archive_opts o;
	wimd_archive_opts_default(&o);
	o.maintenance_s = 0.05;
	o.outbox_sinks = "mqtt";
	/* ten records archived ten days ago (made so in the file), ten today; ten more today from a
	 * DAQ whose clock says 1970: retention goes by when a record was archived, not by the
	 * DAQ's time, so only the first ten go */
	struct wimd_archive *a = open_ok(&c, &o, NULL);
	int64_t now = now_ns(), day = 86400 * WIM_NS_PER_S;
	assert_int_equal(submit_n(a, 0, 10, now - 10 * day, 60 * WIM_NS_PER_S, 200, false), 10);
	assert_int_equal(wimd_archive_sync(a, 10), 0);
	wimd_archive_close(a);
	sqlite3 *db = db_open();
	char old_utc[40], sql[160];
	wim_time_format_utc(now - 10 * day, old_utc, sizeof(old_utc));
	snprintf(sql, sizeof(sql), "UPDATE vehicles SET archived_at = '%s'", old_utc);
	assert_int_equal(sqlite3_exec(db, sql, NULL, NULL, NULL), SQLITE_OK);
	sqlite3_close(db);
	a = open_ok(&c, &o, NULL);
	assert_int_equal(submit_n(a, 10, 10, now - 4 * day, 60 * WIM_NS_PER_S, 200, false), 10);
	assert_int_equal(submit_n(a, 20, 10, 1000 * WIM_NS_PER_S, 60 * WIM_NS_PER_S, 200, false), 10);
	WAIT_FOR(a, S->deleted >= 10, 5000);
	sleep_ms(150);
	assert_int_equal(stats_of(a).deleted, 10);
	wimd_archive_close(a);
	db = db_open();
	assert_int_equal(q_int(db, "SELECT count(*) FROM vehicles"), 20);
	assert_int_equal(
		q_int(db, "SELECT count(*) FROM vehicles WHERE t_ns < %lld", (long long)(now - 5 * day)), 10);
	assert_int_equal(
		q_int(db, "SELECT count(*) FROM vehicles WHERE t_ns < %lld", (long long)(now - 9 * day)),
		10); /* the 1970 ones */
	/* children went with their vehicles */
	assert_int_equal(q_int(db, "SELECT count(*) FROM snippets"), 20);
	assert_int_equal(q_int(db, "SELECT count(*) FROM outbox"), 20);
	assert_int_equal(
		q_int(db,
		      "SELECT count(*) FROM axles WHERE record_id NOT IN (SELECT record_id FROM vehicles)"),
		0);
	assert_true(q_int(db, "SELECT count(*) FROM axles") >= 40);
	sqlite3_close(db);
}

static void retention_by_size(void **state)
{
	struct wim_archive_cfg c;
	cfg_init(&c, 5, 0.02);
	c.max_size_mb = 1;
	struct wimd_archive_opts o;
	wimd_archive_opts_default(&o);
	o.maintenance_s = 0.05;
	struct wimd_archive *a = open_ok(&c, &o, NULL);
	int64_t t0 = INT64_C(1780300800) * WIM_NS_PER_S;
	/* 40 records of 7 x 4000 noisy samples: about 100 kB each compressed, 4 MB in all */
	for (int k = 0; k < 8; k++) {
		assert_int_equal(submit_n(a, 5 * k, 5, t0 + 5 * k * WIM_NS_PER_S, WIM_NS_PER_S, 4000, true),
				 5);
		assert_int_equal(wimd_archive_sync(a, 10), 0);
	}
	sqlite3 *db = db_open();
	int64_t used = 0;
	for (int i = 0; i < 400; i++) {
		used = (q_int(db, "PRAGMA page_count") - q_int(db, "PRAGMA freelist_count")) *
		       q_int(db, "PRAGMA page_size");
		if (used <= 1048576)
			break;
		sleep_ms(10);
	}
	assert_true(used <= 1048576);
	int64_t kept = q_int(db, "SELECT count(*) FROM vehicles");
	sqlite3_close(db);
	WAIT_FOR(a, S->deleted + (uint64_t)kept == 40, 2000);
	struct wimd_archive_stats s = stats_of(a);
	assert_int_equal(s.committed, 40);
	assert_true(s.deleted >= 30);
	wimd_archive_close(a);

	struct stat stb;
	assert_int_equal(stat(dbpath, &stb), 0);
	assert_true(stb.st_size <= 1048576 + 65536); /* incremental vacuum gave the pages back */
	db = db_open();
	int64_t n = q_int(db, "SELECT count(*) FROM vehicles");
	assert_true(n >= 1 && n <= 10);
	/* the newest survive, the oldest went first */
	assert_int_equal(q_int(db, "SELECT max(t_ns) FROM vehicles"), t0 + 39 * WIM_NS_PER_S);
	assert_int_equal(q_int(db, "SELECT min(t_ns) FROM vehicles"), t0 + (40 - n) * WIM_NS_PER_S);
	assert_int_equal(q_int(db, "SELECT count(*) FROM snippets"), n);
	sqlite3_close(db);
}

/* ---- failures: disk full, locked, rejected records ---- */

static void disk_full_and_recovery(void **state)
{
	struct wim_archive_cfg c;
	cfg_init(&c, 5, 0.02);
	struct wimd_archive_opts o;
	wimd_archive_opts_default(&o);
	o.retry_min_s = 0.02;
	o.retry_max_s = 0.1;
	struct wimd_archive *a = open_ok(&c, &o, NULL);
	struct cb_log *l = calloc(1, sizeof(*l));
	l->json_ok = true;
	wimd_archive_set_committed_cb(a, on_committed, l);
	int64_t t0 = INT64_C(1780300800) * WIM_NS_PER_S;
	assert_int_equal(submit_n(a, 0, 10, t0, WIM_NS_PER_S, 1000, true), 10);
	assert_int_equal(wimd_archive_sync(a, 5), 0);

	sqlite3 *db = db_open();
	int64_t pages = q_int(db, "PRAGMA page_count");
	sqlite3_close(db);
	char sql[128];
	snprintf(sql, sizeof(sql), "PRAGMA max_page_count = %lld", (long long)pages);
	assert_int_equal(wimd_archive_debug_sql(a, sql), 0);

	assert_int_equal(submit_n(a, 10, 20, t0 + 10 * WIM_NS_PER_S, WIM_NS_PER_S, 1000, true), 20);
	WAIT_FOR(a, S->errors >= 3, 5000);
	struct wimd_archive_stats s = stats_of(a);
	assert_true(s.failing);
	assert_int_equal(s.committed, 10);
	assert_int_equal(s.dropped, 0);
	assert_int_equal(s.backlog, 20);
	assert_non_null(strstr(s.last_error, "full"));
	assert_int_equal(l->n, 10); /* nothing published that is not archived */

	/* space again: everything arrives, in order */
	assert_int_equal(wimd_archive_debug_sql(a, "PRAGMA max_page_count = 1073741823"), 0);
	assert_int_equal(wimd_archive_sync(a, 5), 0);
	s = stats_of(a);
	assert_false(s.failing);
	assert_int_equal(s.committed, 30);
	assert_int_equal(s.dropped, 0);
	assert_int_equal(l->n, 30);
	assert_int_equal(l->visible, 30);
	for (int i = 0; i < 30; i++) {
		struct wim_vehicle_record r;
		make_record(&r, i, t0 + (int64_t)i * WIM_NS_PER_S, 1 + i % 2);
		assert_string_equal(l->ids[i], r.record_id);
	}
	wimd_archive_close(a);
	db = db_open();
	assert_int_equal(q_int(db, "SELECT count(*) FROM vehicles"), 30);
	assert_int_equal(q_int(db, "SELECT count(*) FROM snippets"), 30);
	struct wimd_snippet_data *sd;
	int n;
	assert_int_equal(wimd_archive_read_snippets(db, l->ids[29], &sd, &n), 0);
	assert_int_equal(n, 1);
	wimd_archive_snippets_free(sd, n);
	sqlite3_close(db);
	free(l);
}

/* An archive (batches of 4, short retries) whose writer cannot commit: another connection, returned
 * in *other, holds the write lock, so every transaction of the writer fails (busy). queue_max and
 * close_timeout_s 0: the defaults. */
static struct wimd_archive *open_locked(struct wim_archive_cfg *c, struct wimd_archive_opts *o, int queue_max,
					int busy_timeout_ms, double close_timeout_s, sqlite3 **other)
{
	cfg_init(c, 4, 0.01);
	wimd_archive_opts_default(o);
	if (queue_max > 0)
		o->queue_max = queue_max;
	if (close_timeout_s > 0)
		o->close_timeout_s = close_timeout_s;
	o->busy_timeout_ms = busy_timeout_ms;
	o->retry_min_s = 0.01;
	o->retry_max_s = 0.05;
	struct wimd_archive *a = open_ok(c, o, NULL);
	*other = db_open();
	exec_ok(*other, "BEGIN IMMEDIATE");
	return a;
}

/* a submission's result: accepted, refused for room (-ENOSPC), or a failure of the test */
static void count_submit(int ret, int *accepted, int *refused)
{
	if (ret == 0)
		(*accepted)++;
	else if (ret == -ENOSPC)
		(*refused)++;
	else
		fail_msg("submit: %d", ret);
}

static void submit_never_blocks(void **state)
{
	struct wim_archive_cfg c;
	struct wimd_archive_opts o;
	sqlite3 *other;
	struct wimd_archive *a = open_locked(&c, &o, 16, 200, 0, &other);

	int64_t t0 = INT64_C(1780300800) * WIM_NS_PER_S;
	int accepted = 0, refused = 0;
	double worst_s = 0, total_s = 0;
	for (int i = 0; i < 200; i++) {
		struct wim_vehicle_record r;
		make_record(&r, i, t0 + (int64_t)i * WIM_NS_PER_S, 1);
		struct snipbuf b;
		make_snippet(&b, r.t_ns, 7, 500, (uint32_t)i, false);
		struct timespec t1, t2;
		clock_gettime(CLOCK_MONOTONIC, &t1);
		int ret = wimd_archive_submit(a, &r, &b.sn, 1);
		clock_gettime(CLOCK_MONOTONIC, &t2);
		free(b.samples);
		double dt = (double)(t2.tv_sec - t1.tv_sec) + 1e-9 * (double)(t2.tv_nsec - t1.tv_nsec);
		total_s += dt;
		worst_s = dt > worst_s ? dt : worst_s;
		count_submit(ret, &accepted, &refused);
		if (i % 20 == 0)
			sleep_ms(5); /* let the writer take a batch and fail on it */
	}
	/* the writer waits up to busy_timeout_ms (200 ms) per attempt; submit must not */
	print_message("submit: worst %.3f ms, total %.3f ms; accepted %d, refused %d\n", worst_s * 1e3,
		      total_s * 1e3, accepted, refused);
	assert_true(worst_s < 0.1);
	assert_true(total_s < 0.5);
	assert_int_equal(accepted + refused, 200);
	assert_true(accepted <= o.queue_max + c.batch_max);
	assert_true(refused >= 200 - o.queue_max - c.batch_max);
	struct wimd_archive_stats s = stats_of(a);
	assert_int_equal(s.dropped, (uint64_t)refused);
	assert_string_equal(s.drop_reason, "queue full");
	assert_int_equal(s.submitted, (uint64_t)accepted);
	assert_int_equal(s.committed, 0);
	/* longer than the busy timeout: the writer's transactions fail and are retried */
	WAIT_FOR(a, S->errors >= 2 && S->failing, 5000);

	exec_ok(other, "COMMIT");
	sqlite3_close(other);
	assert_int_equal(wimd_archive_sync(a, 5), 0);
	s = stats_of(a);
	assert_int_equal(s.committed, (uint64_t)accepted);
	assert_true(s.errors >= 1);
	wimd_archive_close(a);
	sqlite3 *db = db_open();
	assert_int_equal(q_int(db, "SELECT count(*) FROM vehicles"), accepted);
	sqlite3_close(db);
}

/* The other items (health rows, source events, publish acknowledgements) have their own bound,
 * 4 × queue_max: beyond it they are refused and counted in other_dropped, the vehicles' queue is
 * not touched, and what was accepted is archived once the database is back. */
static void other_queue_full(void **state)
{
	struct wim_archive_cfg c;
	struct wimd_archive_opts o;
	sqlite3 *other;
	struct wimd_archive *a = open_locked(&c, &o, 4, 50, 0, &other);
	int accepted = 0, refused = 0;
	for (int i = 0; i < 60; i++) {
		char detail[32];
		snprintf(detail, sizeof(detail), "event %d", i);
		int ret = i % 3 == 0   ? wimd_archive_log_health(a, "{\"state\":\"degraded\"}")
			  : i % 3 == 1 ? wimd_archive_log_event(a, "udp0", "gap", detail)
				       : wimd_archive_mark_published(a, "no-such-record", "mqtt");
		count_submit(ret, &accepted, &refused);
	}
	struct wimd_archive_stats s = stats_of(a);
	print_message("other items: accepted %d, refused %d\n", accepted, refused);
	assert_int_equal(accepted + refused, 60);
	assert_true(refused >= 60 - 4 * o.queue_max - c.batch_max - 16);
	assert_int_equal(s.other_dropped, (uint64_t)refused);
	assert_int_equal(s.dropped, 0);
	/* the vehicles' own bound is not used up by them */
	assert_int_equal(submit_n(a, 0, 2, INT64_C(1780300800) * WIM_NS_PER_S, WIM_NS_PER_S, 10, false), 2);
	exec_ok(other, "COMMIT");
	sqlite3_close(other);
	assert_int_equal(wimd_archive_sync(a, 5), 0);
	s = stats_of(a);
	assert_int_equal(s.committed, 2);
	assert_int_equal(s.other_dropped, (uint64_t)refused);
	wimd_archive_close(a);
	sqlite3 *db = db_open();
	int rows = q_int(db, "SELECT count(*) FROM health WHERE json LIKE '%%degraded%%'") +
		   q_int(db, "SELECT count(*) FROM source_events WHERE source = 'udp0'");
	/* acknowledgements of an unknown record leave no row: they are counted among the accepted */
	int acks = 0;
	for (int i = 0; i < 60; i++)
		acks += i % 3 == 2;
	assert_true(rows <= accepted && rows >= accepted - acks);
	assert_int_equal(q_int(db, "SELECT count(*) FROM vehicles"), 2);
	sqlite3_close(db);
}

/* SIGTERM with a database that does not come back: close gives up after close_timeout_s and
 * says how many records it could not archive */
static void close_with_failing_database(void **state)
{
	struct wim_archive_cfg c;
	struct wimd_archive_opts o;
	sqlite3 *other;
	struct wimd_archive *a = open_locked(&c, &o, 0, 20, 0.3, &other);
	assert_int_equal(submit_n(a, 0, 10, INT64_C(1780300800) * WIM_NS_PER_S, WIM_NS_PER_S, 100, false),
			 10);
	assert_int_equal(wimd_archive_log_event(a, "udp0", "gap", NULL), 0);
	struct timespec t1, t2;
	clock_gettime(CLOCK_MONOTONIC, &t1);
	struct wimd_archive_stats s;
	wimd_archive_close_stats(a, &s);
	clock_gettime(CLOCK_MONOTONIC, &t2);
	double dt = (double)(t2.tv_sec - t1.tv_sec) + 1e-9 * (double)(t2.tv_nsec - t1.tv_nsec);
	assert_true(dt >= 0.25 && dt < 2);
	assert_int_equal(s.committed, 0);
	assert_int_equal(s.dropped, 10);
	assert_string_equal(s.drop_reason, "not archived at shutdown");
	assert_int_equal(s.backlog, 0);
	assert_true(s.errors >= 1);
	exec_ok(other, "ROLLBACK");
	assert_int_equal(q_int(other, "SELECT count(*) FROM vehicles"), 0);
	sqlite3_close(other);
}

static void memory_bound_drops_snippets_first(void **state)
{
	struct wim_archive_cfg c;
	cfg_init(&c, 1000, 60);
	struct wimd_archive_opts o;
	wimd_archive_opts_default(&o);
	o.memory_max = 1 << 20;
	struct wimd_archive *a = open_ok(&c, &o, NULL);
	/* 7 x 10000 samples = 280 kB each: the fourth no longer fits with its snippet */
	assert_int_equal(submit_n(a, 0, 6, INT64_C(1780300800) * WIM_NS_PER_S, WIM_NS_PER_S, 10000, false),
			 6);
	struct wimd_archive_stats s = stats_of(a);
	assert_int_equal(s.snippets_dropped, 3);
	assert_int_equal(s.dropped, 0);
	assert_null(s.drop_reason);
	wimd_archive_close(a);
	sqlite3 *db = db_open();
	assert_int_equal(q_int(db, "SELECT count(*) FROM vehicles"), 6);
	assert_int_equal(q_int(db, "SELECT count(*) FROM snippets"), 3);
	sqlite3_close(db);
}

static void rejected_record_alone(void **state)
{
	struct wim_archive_cfg c;
	cfg_init(&c, 10, 0.02);
	struct wimd_archive *a = open_ok(&c, NULL, NULL);
	struct cb_log *l = calloc(1, sizeof(*l));
	l->json_ok = true;
	wimd_archive_set_committed_cb(a, on_committed, l);
	assert_int_equal(wimd_archive_debug_sql(
				 a, "CREATE TEMP TRIGGER reject BEFORE INSERT ON vehicles"
				    " WHEN NEW.lane = 9 BEGIN SELECT RAISE(ABORT, 'lane 9 refused'); END"),
			 0);
	int64_t t0 = INT64_C(1780300800) * WIM_NS_PER_S;
	for (int i = 0; i < 3; i++) {
		struct wim_vehicle_record r;
		make_record(&r, i, t0 + i * WIM_NS_PER_S, i == 1 ? 9 : 1);
		assert_int_equal(wimd_archive_submit(a, &r, NULL, 0), 0);
	}
	assert_int_equal(wimd_archive_sync(a, 5), 0);
	struct wimd_archive_stats s = stats_of(a);
	assert_int_equal(s.committed, 2);
	assert_int_equal(s.dropped, 1); /* counted, logged, and the others committed */
	assert_string_equal(s.drop_reason, "rejected by SQLite");
	assert_int_equal(l->n, 2);
	wimd_archive_close(a);
	sqlite3 *db = db_open();
	assert_int_equal(q_int(db, "SELECT count(*) FROM vehicles"), 2);
	assert_int_equal(
		q_int(db,
		      "SELECT count(*) FROM axles WHERE record_id NOT IN (SELECT record_id FROM vehicles)"),
		0);
	sqlite3_close(db);
	free(l);
}

/* ---- outbox ---- */

struct pend {
	int n, stop_after;
	char ids[64][WIM_RECORD_ID_LEN];
};

static int on_pending(void *ctx, const char *record_id, const char *json)
{
	struct pend *p = ctx;
	if (p->n < 64 && json && strstr(json, record_id))
		snprintf(p->ids[p->n], sizeof(p->ids[0]), "%s", record_id);
	p->n++;
	return p->stop_after && p->n >= p->stop_after;
}

static void pending_and_published(void **state)
{
	struct wim_archive_cfg c;
	cfg_init(&c, 100, 0.02);
	struct wimd_archive_opts o;
	wimd_archive_opts_default(&o);
	o.outbox_sinks = "mqtt, dds";
	struct wimd_archive *a = open_ok(&c, &o, NULL);
	int64_t t0 = INT64_C(1780300800) * WIM_NS_PER_S;
	char ids[10][WIM_RECORD_ID_LEN];
	for (int i = 0; i < 10; i++) {
		struct wim_vehicle_record r;
		/* submitted newest first: pending is oldest first by time */
		make_record(&r, i, t0 + (int64_t)(9 - i) * WIM_NS_PER_S, 1);
		snprintf(ids[9 - i], sizeof(ids[0]), "%s", r.record_id);
		assert_int_equal(wimd_archive_submit(a, &r, NULL, 0), 0);
	}
	assert_int_equal(wimd_archive_sync(a, 5), 0);
	struct pend p = { 0 };
	assert_int_equal(wimd_archive_pending(a, "mqtt", 100, on_pending, &p), 10);
	for (int i = 0; i < 10; i++)
		assert_string_equal(p.ids[i], ids[i]);
	for (int i = 0; i < 4; i++)
		assert_int_equal(wimd_archive_mark_published(a, ids[i], "mqtt"), 0);
	assert_int_equal(wimd_archive_mark_published(a, "no-such-record", "mqtt"), 0);
	assert_int_equal(wimd_archive_sync(a, 5), 0);
	memset(&p, 0, sizeof(p));
	assert_int_equal(wimd_archive_pending(a, "mqtt", 100, on_pending, &p), 6);
	assert_string_equal(p.ids[0], ids[4]);
	memset(&p, 0, sizeof(p));
	assert_int_equal(wimd_archive_pending(a, "dds", 100, on_pending, &p), 10);
	memset(&p, 0, sizeof(p));
	assert_int_equal(wimd_archive_pending(a, "mqtt", 2, on_pending, &p), 2);
	assert_string_equal(p.ids[1], ids[5]);
	memset(&p, 0, sizeof(p));
	p.stop_after = 1;
	assert_int_equal(wimd_archive_pending(a, "mqtt", 100, on_pending, &p), 1);
	memset(&p, 0, sizeof(p));
	assert_int_equal(wimd_archive_pending(a, "other", 100, on_pending, &p), 0);
	wimd_archive_mark_published(a, ids[4], "mqtt"); /* applied by close */
	wimd_archive_close(a);

	/* after a restart: still there */
	a = open_ok(&c, &o, NULL);
	memset(&p, 0, sizeof(p));
	assert_int_equal(wimd_archive_pending(a, "mqtt", 100, on_pending, &p), 5);
	assert_string_equal(p.ids[0], ids[5]);
	wimd_archive_close(a);
	sqlite3 *db = db_open();
	assert_int_equal(
		q_int(db, "SELECT count(*) FROM outbox WHERE sink = 'mqtt' AND published_at LIKE '20%%Z'"),
		5);
	sqlite3_close(db);
}

/* ---- snippets bit-exact ---- */

static void snippet_round_trip(void **state)
{
	struct wim_archive_cfg c;
	cfg_init(&c, 10, 0.02);
	struct wimd_archive *a = open_ok(&c, NULL, NULL);
	struct wim_vehicle_record r;
	make_record(&r, 1, INT64_C(1780300800) * WIM_NS_PER_S, 1);
	enum { NCH = 5, NS = 3001 };
	float *s1 = malloc(NCH * NS * sizeof(float)), *s2 = malloc(3 * 17 * sizeof(float));
	fill_samples(s1, NCH * NS, 3, true);
	/* values that a conversion through double or text would not keep */
	uint32_t specials[] = { 0x7fc00001u, 0xffc12345u, 0x80000000u, 0x7f800000u, 0xff800000u,
				0x00000001u, 0x007fffffu, 0x7f7fffffu, 0x3f800001u, 0x7fbfffffu };
	memcpy(s1, specials, sizeof(specials));
	for (int k = 0; k < 3 * 17; k++) {
		uint32_t w = 0x9e3779b9u * (uint32_t)(k + 1);
		memcpy(&s2[k], &w, sizeof(w));
	}
	struct wim_snippet sn[2] = {
		{ .stream_id = 0xfffffffeu,
		  .t0_ns = r.t_ns - 123456789,
		  .sample_rate_hz = 5000,
		  .n_channels = NCH,
		  .n_samples = NS,
		  .samples = s1 },
		{ .stream_id = 2,
		  .t0_ns = -5,
		  .sample_rate_hz = 10000,
		  .n_channels = 3,
		  .n_samples = 17,
		  .samples = s2 },
	};
	assert_int_equal(wimd_archive_submit(a, &r, sn, 2), 0);
	/* the copy is taken at submit */
	memset(s1, 0, NCH * NS * sizeof(float));
	fill_samples(s1, NCH * NS, 3, true);
	memcpy(s1, specials, sizeof(specials));
	wimd_archive_close(a);

	sqlite3 *db = NULL;
	assert_int_equal(sqlite3_open_v2(dbpath, &db, SQLITE_OPEN_READONLY, NULL), SQLITE_OK);
	struct wimd_snippet_data *d;
	int n;
	assert_int_equal(wimd_archive_read_snippets(db, r.record_id, &d, &n), 0);
	assert_int_equal(n, 2);
	for (int i = 0; i < 2; i++) {
		assert_int_equal(d[i].sn.stream_id, sn[i].stream_id);
		assert_int_equal(d[i].sn.t0_ns, sn[i].t0_ns);
		assert_int_equal(d[i].sn.sample_rate_hz, sn[i].sample_rate_hz);
		assert_int_equal(d[i].sn.n_channels, sn[i].n_channels);
		assert_int_equal(d[i].sn.n_samples, sn[i].n_samples);
		assert_memory_equal(d[i].sn.samples, sn[i].samples,
				    (size_t)sn[i].n_channels * (size_t)sn[i].n_samples * sizeof(float));
	}
	wimd_archive_snippets_free(d, n);
	assert_int_equal(
		q_int(db, "SELECT count(*) FROM snippets WHERE encoding = '" WIMD_ARCHIVE_SNIPPET_ENCODING
			  "' AND length(data) < n_channels * n_samples * 4 + 64"),
		2);
	assert_int_equal(wimd_archive_read_snippets(db, "nope", &d, &n), -ENOENT);
	sqlite3_close(db);
	/* archives of earlier versions hold zlib streams of the same bytes: still read bit-exact */
	db = db_open();
	{
		size_t raw_len = 3 * 17 * sizeof(float);
		uLongf zlen = compressBound((uLong)raw_len);
		unsigned char *z = malloc(zlen);
		assert_int_equal(compress2(z, &zlen, (const Bytef *)s2, (uLong)raw_len, 1), Z_OK);
		sqlite3_stmt *st;
		assert_int_equal(sqlite3_prepare_v2(
					 db,
					 "UPDATE snippets SET encoding = '" WIMD_ARCHIVE_SNIPPET_ENCODING_ZLIB
					 "', data = ?1 WHERE stream_id = 2",
					 -1, &st, NULL),
				 SQLITE_OK);
		sqlite3_bind_blob(st, 1, z, (int)zlen, SQLITE_TRANSIENT);
		assert_int_equal(sqlite3_step(st), SQLITE_DONE);
		sqlite3_finalize(st);
		free(z);
		assert_int_equal(wimd_archive_read_snippets(db, r.record_id, &d, &n), 0);
		assert_int_equal(n, 2);
		assert_memory_equal(d[1].sn.samples, s2, raw_len);
		assert_memory_equal(d[0].sn.samples, s1, (size_t)NCH * NS * sizeof(float));
		wimd_archive_snippets_free(d, n);
		/* an encoding nobody wrote is refused, not guessed */
		exec_ok(db, "UPDATE snippets SET encoding = 'lz4-f32le' WHERE stream_id = 2");
		assert_int_equal(wimd_archive_read_snippets(db, r.record_id, &d, &n), -EPROTO);
		exec_ok(db, "UPDATE snippets SET encoding = '" WIMD_ARCHIVE_SNIPPET_ENCODING_ZLIB
			    "' WHERE stream_id = 2");
	}
	/* a damaged blob is detected */
	exec_ok(db, "UPDATE snippets SET crc32 = (crc32 + 1) % 4294967296 WHERE stream_id = 2");
	assert_int_equal(wimd_archive_read_snippets(db, r.record_id, &d, &n), -EBADMSG);
	sqlite3_close(db);
	free(s1);
	free(s2);
}

/* ---- health, events, history; the archive as a sink ---- */

static void health_events_history(void **state)
{
	struct wim_archive_cfg c;
	cfg_init(&c, 10, 0.02);
	struct wimd_archive *a = open_ok(&c, NULL, NULL);
	assert_int_equal(wimd_archive_log_health(a, "{\"state\":\"running\"}"), 0);
	assert_int_equal(wimd_archive_log_event(a, "udp0", "gap", "12 frames lost"), 0);
	assert_int_equal(wimd_archive_log_event(a, "udp0", "stalled", NULL), 0);
	assert_int_equal(wimd_archive_log_calibration(a, 1, "cal-1", "{\"factor\":1.0}"), 0);
	assert_int_equal(wimd_archive_log_calibration(a, 1, "cal-1", "{\"factor\":1.0}"), 0);
	assert_int_equal(wimd_archive_log_calibration(a, 2, "cal-1", "{\"factor\":1.0}"), 0);
	assert_int_equal(wimd_archive_log_calibration(a, 1, "cal-2", "{\"factor\":1.02}"), 0);
	assert_int_equal(wimd_archive_log_event(NULL, "x", "y", NULL), -EINVAL);
	wimd_archive_close(a);
	sqlite3 *db = db_open();
	assert_int_equal(q_int(db,
			       "SELECT count(*) FROM health WHERE json LIKE '%%running%%' AND t_ns > %lld",
			       (long long)(now_ns() - 60 * WIM_NS_PER_S)),
			 1);
	assert_int_equal(q_int(db, "SELECT count(*) FROM source_events WHERE source = 'udp0'"), 2);
	assert_int_equal(
		q_int(db, "SELECT count(*) FROM source_events WHERE event = 'stalled' AND detail IS NULL"),
		1);
	assert_int_equal(q_int(db, "SELECT count(*) FROM calibration_history"), 3);
	assert_int_equal(q_int(db, "SELECT count(*) FROM calibration_history WHERE lane = 1"), 2);
	sqlite3_close(db);
}

static void as_a_sink(void **state)
{
	struct wim_config *cfg = calloc(1, sizeof(*cfg));
	snprintf(cfg->path, sizeof(cfg->path), "%s/wimd.yaml", tmpdir);
	FILE *f = fopen(cfg->path, "w");
	fputs("station: {id: T1}\n", f);
	fclose(f);
	cfg_init(&cfg->archive, 10, 0.02);
	cfg->n_lanes = 2;
	for (int i = 0; i < 2; i++) {
		cfg->lanes[i].lane = i + 1;
		snprintf(cfg->lanes[i].cal.id, sizeof(cfg->lanes[i].cal.id), "cal-%d", i + 1);
		cfg->lanes[i].cal.factor = 1.0 + 0.01 * i;
	}
	struct wimd_sink *s = NULL;
	char err[256];
	assert_int_equal(wimd_archive_sink_create(cfg, NULL, NULL, &s, err, sizeof(err)), 0);
	assert_string_equal(s->ops->name, "archive");
	assert_int_equal(s->ops->start(s), 0);
	struct wim_vehicle_record r;
	make_record(&r, 1, INT64_C(1780300800) * WIM_NS_PER_S, 1);
	struct snipbuf b;
	make_snippet(&b, r.t_ns, 7, 100, 1, false);
	char *js = wim_record_to_json(&r);
	assert_int_equal(s->ops->vehicle(s, &r, js, &b.sn, 1), 0);
	free(js);
	free(b.samples);
	struct wimd_health *h = calloc(1, sizeof(*h));
	snprintf(h->state, sizeof(h->state), "running");
	h->records_archived = 1;
	h->n_sources = 1;
	snprintf(h->sources[0].name, sizeof(h->sources[0].name), "udp0");
	assert_int_equal(s->ops->health(s, h), 0);
	free(h);
	struct wimd_archive *a = wimd_archive_sink_get(s);
	assert_int_equal(wimd_archive_sync(a, 5), 0);
	assert_int_equal(stats_of(a).committed, 1);
	s->ops->stop(s);
	s->ops->destroy(s);
	sqlite3 *db = db_open();
	assert_int_equal(q_int(db, "SELECT count(*) FROM vehicles"), 1);
	assert_int_equal(q_int(db, "SELECT count(*) FROM snippets"), 1);
	assert_int_equal(q_int(db, "SELECT count(*) FROM health WHERE json LIKE '%%\"udp0\"%%'"), 1);
	assert_int_equal(
		q_int(db, "SELECT count(*) FROM calibration_history WHERE json LIKE '%%\"factor\":1.01%%'"),
		1);
	assert_int_equal(q_int(db, "SELECT count(*) FROM config_history WHERE text LIKE 'station:%%'"), 1);
	sqlite3_close(db);
	free(cfg);
}

/* ---- helper modes ---- */

/* The archive that tests/integration/test_query.sh queries: 40 vehicles over two lanes, from
 * 2026-06-01T06:00:00Z one every 30 s, classes cycling, every seventh overloaded. */
static int make_archive(const char *path)
{
	snprintf(dbpath, sizeof(dbpath), "%s", path);
	struct wim_archive_cfg c;
	cfg_init(&c, 50, 0.02);
	struct wimd_archive *a = NULL;
	char err[256];
	if (wimd_archive_open(&c, NULL, "station:\n  id: T1\n", &a, err, sizeof(err))) {
		fprintf(stderr, "%s\n", err);
		return 1;
	}
	int64_t t0 = INT64_C(1780293600) * WIM_NS_PER_S; /* 2026-06-01T06:00:00Z */
	for (int i = 0; i < 40; i++) {
		struct wim_vehicle_record r;
		make_record(&r, i, t0 + (int64_t)i * 30 * WIM_NS_PER_S, 1 + i % 2);
		struct snipbuf b;
		make_snippet(&b, r.t_ns - 200000000, 3, 50, (uint32_t)i, false);
		if (wimd_archive_submit(a, &r, &b.sn, 1))
			return 1;
		free(b.samples);
	}
	struct wimd_archive_stats s;
	wimd_archive_close(a);
	(void)s;
	return 0;
}

/* records/s into the archive with a realistic snippet (one lane: 7 channels, 1.5 s at 5 kHz) */
static int bench(int n, const char *dir)
{
	snprintf(dbpath, sizeof(dbpath), "%s/bench-%d.db", dir, (int)getpid());
	for (int with_sn = 1; with_sn >= 0; with_sn--) {
		unlink(dbpath);
		struct wim_archive_cfg c;
		cfg_init(&c, 50, 1);
		struct wimd_archive *a = NULL;
		char err[256];
		if (wimd_archive_open(&c, NULL, NULL, &a, err, sizeof(err))) {
			fprintf(stderr, "%s\n", err);
			return 1;
		}
		enum { NCH = 7, NS = 7500 };
		float *sig = malloc(NCH * NS * sizeof(float));
		/* as the rig's sensors give it: a preload, three axles, noise of a few counts of 1 N */
		uint32_t x = 1;
		for (int k = 0; k < NS; k++)
			for (int ch = 0; ch < NCH; ch++) {
				x = x * 1664525u + 1013904223u;
				double tk = (double)k / 5000.0, load = 20;
				for (int ax = 0; ax < 3; ax++)
					load += 50 * (0.8 + 0.05 * ch) *
						exp(-pow((tk - 0.4 - 0.15 * ax) / 0.01, 2));
				sig[k * NCH + ch] =
					(float)(0.001 * (nearbyint(load / 0.001) + (double)(x >> 29) - 4));
			}
		int64_t t0 = INT64_C(1780293600) * WIM_NS_PER_S;
		struct timespec ts1, ts2;
		clock_gettime(CLOCK_MONOTONIC, &ts1);
		for (int i = 0; i < n; i++) {
			struct wim_vehicle_record r;
			make_record(&r, i, t0 + (int64_t)i * WIM_NS_PER_S, 1 + i % 2);
			struct wim_snippet sn = { 7, r.t_ns, 5000, NCH, NS, sig };
			while (wimd_archive_submit(a, &r, with_sn ? &sn : NULL, with_sn) == -ENOSPC)
				sleep_ms(1); /* the bench measures the writer, not drops */
			struct wimd_archive_stats st;
			wimd_archive_get_stats(a, &st);
			/* 32 snippets of 205 kB stay below the archive's memory bound: none dropped */
			if (st.backlog >= 32)
				wimd_archive_sync(a, 10);
		}
		wimd_archive_sync(a, 60);
		clock_gettime(CLOCK_MONOTONIC, &ts2);
		struct wimd_archive_stats st;
		wimd_archive_get_stats(a, &st);
		wimd_archive_close(a);
		struct stat sb;
		stat(dbpath, &sb);
		double dt = (double)(ts2.tv_sec - ts1.tv_sec) + 1e-9 * (double)(ts2.tv_nsec - ts1.tv_nsec);
		printf("%s: %d records in %.3f s: %.0f records/s (%" PRIu64 " committed, %" PRIu64
		       " snippets dropped), %.1f MB, %.1f kB per record (raw snippet %.1f kB)\n",
		       with_sn ? "with snippets (7 ch x 7500 samples, 1 N steps)" : "without snippets", n, dt,
		       (double)n / dt, st.committed, st.snippets_dropped, (double)sb.st_size / 1048576.0,
		       (double)sb.st_size / 1024.0 / n, with_sn ? NCH * NS * 4 / 1024.0 : 0.0);
		free(sig);
		unlink(dbpath);
	}
	return 0;
}

int main(int argc, char **argv)
{
	wimd_log_init(WIM_LOG_STDERR, LOG_WARNING);
	if (argc == 3 && !strcmp(argv[1], "--make-archive"))
		return make_archive(argv[2]);
	if (argc >= 3 && !strcmp(argv[1], "--bench"))
		return bench(atoi(argv[2]), argc > 3 ? argv[3] : "/tmp");
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(rows_as_submitted, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(committed_callback_order, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(snippets_after_records, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(batch_commit, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(checkpoint_after_publishing, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(checkpoint_under_load, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(migration_from_v1, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(migration_failure_rolls_back, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(migration_refuses_newer, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(not_an_archive, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(retention_by_age, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(retention_by_size, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(disk_full_and_recovery, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(submit_never_blocks, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(other_queue_full, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(close_with_failing_database, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(memory_bound_drops_snippets_first, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(rejected_record_alone, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(pending_and_published, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(snippet_round_trip, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(health_events_history, setup_dir, teardown_dir),
		cmocka_unit_test_setup_teardown(as_a_sink, setup_dir, teardown_dir),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
