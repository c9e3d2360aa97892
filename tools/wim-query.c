/* wim-query: the operators' query tool for wimd's SQLite archive (docs/archive.md). Opens the
 * archive read-only, so it runs while wimd writes; selects vehicles by time, lane, class, overload
 * and weight and prints them as JSON lines (wim-process's schema), CSV or a table, counts them
 * per lane and class, or writes a record's raw signal snippet as CSV. */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <sqlite3.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "archive.h"
#include "wim/common.h"
#include "wim/record.h"

enum format { FMT_TABLE, FMT_CSV, FMT_JSONL };

struct query {
	const char *path;
	bool has_from, has_to, overload, count;
	int64_t from_ns, to_ns;
	int lane; /* 0: any */
	const char *cls;
	bool has_min_gvw;
	double min_gvw_kn;
	enum format fmt;
	long long limit; /* -1: none */
	const char *snippet;
};

static void usage(FILE *f)
{
	fprintf(f,
		"usage: wim-query ARCHIVE [--from TIME] [--to TIME] [--lane N] [--class TLS] [--overload]\n"
		"                 [--min-gvw KN] [--format jsonl|csv|table] [--limit N] [--count]\n"
		"                 [--snippet RECORD_ID]\n"
		"  TIME is ISO 8601 UTC, e.g. 2026-06-01T06:00:00Z (--from inclusive, --to exclusive)\n"
		"  --class      TLS 8+1 class (class_tls)      --overload  only overloaded vehicles\n"
		"  --min-gvw    gross weight at least KN       --limit     at most N vehicles, oldest first\n"
		"  --format     jsonl: the stored records (wim-process's schema); csv, table (default):\n"
		"               the main columns\n"
		"  --count      vehicles per lane and class instead of the vehicles\n"
		"  --snippet    write the record's raw signal snippet as CSV (stream_id, t_ns, channels)\n");
}

static int parse_args(int argc, char **argv, struct query *q)
{
	static const struct option opts[] = {
		{ "from", required_argument, NULL, 'f' },   { "to", required_argument, NULL, 't' },
		{ "lane", required_argument, NULL, 'l' },   { "class", required_argument, NULL, 'c' },
		{ "overload", no_argument, NULL, 'o' },	    { "min-gvw", required_argument, NULL, 'g' },
		{ "format", required_argument, NULL, 'F' }, { "limit", required_argument, NULL, 'n' },
		{ "count", no_argument, NULL, 'C' },	    { "snippet", required_argument, NULL, 's' },
		{ "help", no_argument, NULL, 'h' },	    { NULL, 0, NULL, 0 },
	};
	memset(q, 0, sizeof(*q));
	q->limit = -1;
	int c;
	char *end;
	opterr = 0;
	while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (c) {
		case 'f':
		case 't':
			if (wim_time_parse_utc(optarg, c == 'f' ? &q->from_ns : &q->to_ns)) {
				fprintf(stderr, "wim-query: --%s: not an ISO 8601 UTC time: %s\n",
					c == 'f' ? "from" : "to", optarg);
				return 2;
			}
			*(c == 'f' ? &q->has_from : &q->has_to) = true;
			break;
		case 'l':
			q->lane = (int)strtol(optarg, &end, 10);
			if (*end || end == optarg || q->lane < 1 || q->lane > 64) {
				fprintf(stderr, "wim-query: --lane: not a lane number: %s\n", optarg);
				return 2;
			}
			break;
		case 'c':
			q->cls = optarg;
			break;
		case 'o':
			q->overload = true;
			break;
		case 'g':
			q->min_gvw_kn = strtod(optarg, &end);
			if (*end || end == optarg) {
				fprintf(stderr, "wim-query: --min-gvw: not a number: %s\n", optarg);
				return 2;
			}
			q->has_min_gvw = true;
			break;
		case 'F':
			if (!strcmp(optarg, "jsonl"))
				q->fmt = FMT_JSONL;
			else if (!strcmp(optarg, "csv"))
				q->fmt = FMT_CSV;
			else if (!strcmp(optarg, "table"))
				q->fmt = FMT_TABLE;
			else {
				fprintf(stderr, "wim-query: --format: jsonl, csv or table, not %s\n", optarg);
				return 2;
			}
			break;
		case 'n':
			q->limit = strtoll(optarg, &end, 10);
			if (*end || end == optarg || q->limit < 0) {
				fprintf(stderr, "wim-query: --limit: not a count: %s\n", optarg);
				return 2;
			}
			break;
		case 'C':
			q->count = true;
			break;
		case 's':
			q->snippet = optarg;
			break;
		case 'h':
			usage(stdout);
			exit(0);
		default:
			fprintf(stderr, "wim-query: unknown or incomplete option: %s\n", argv[optind - 1]);
			return 2;
		}
	}
	if (optind != argc - 1) {
		fprintf(stderr, "wim-query: %s\n", optind >= argc ? "no archive given" : "one archive only");
		return 2;
	}
	if (q->count && q->snippet) {
		fprintf(stderr, "wim-query: --count and --snippet exclude each other\n");
		return 2;
	}
	q->path = argv[optind];
	return 0;
}

/* ---- output ---- */

static const char *overload_str(uint32_t m, char *buf, size_t len)
{
	static const char *const names[] = { "axle", "group", "gross" };
	buf[0] = 0;
	for (size_t i = 0; i < WIM_ARRAY_SIZE(names); i++)
		if (m & (1u << i)) {
			size_t l = strlen(buf);
			snprintf(buf + l, len - l, "%s%s", l ? "," : "", names[i]);
		}
	return buf;
}

/* RFC 4180: quote what contains a separator or a quote */
static void csv_field(const char *s, bool last)
{
	if (strpbrk(s, ",\"\n")) {
		putchar('"');
		for (; *s; s++) {
			if (*s == '"')
				putchar('"');
			putchar(*s);
		}
		putchar('"');
	} else {
		fputs(s, stdout);
	}
	putchar(last ? '\n' : ',');
}

static const char *col_text(sqlite3_stmt *s, int i)
{
	const char *t = (const char *)sqlite3_column_text(s, i);
	return t ? t : "";
}

static const char *const main_columns[] = { "record_id",  "time",     "lane",	  "speed_kmh",
					    "n_axles",	  "gvw_kn",   "length_m", "class_tls",
					    "class_fhwa", "overload", "flags",	  "valid" };

static void print_row(sqlite3_stmt *s, enum format fmt)
{
	char speed[32], gvw[32], len[32], ov[64], fl[256];
	snprintf(speed, sizeof(speed), "%.2f", sqlite3_column_double(s, 3));
	snprintf(gvw, sizeof(gvw), "%.2f", sqlite3_column_double(s, 5));
	snprintf(len, sizeof(len), "%.3f", sqlite3_column_double(s, 6));
	overload_str((uint32_t)sqlite3_column_int64(s, 9), ov, sizeof(ov));
	wim_record_flags_str((uint32_t)sqlite3_column_int64(s, 10), fl, sizeof(fl));
	if (fmt == FMT_CSV) {
		csv_field(col_text(s, 0), false);
		csv_field(col_text(s, 1), false);
		printf("%d,%s,%d,%s,%s,", sqlite3_column_int(s, 2), speed, sqlite3_column_int(s, 4), gvw,
		       len);
		csv_field(col_text(s, 7), false);
		printf("%d,", sqlite3_column_int(s, 8));
		csv_field(ov, false);
		csv_field(fl, false);
		printf("%d\n", sqlite3_column_int(s, 11));
	} else {
		printf("%-32s %-27s %4d %9s %7d %9s %8s %-10s %10d %-16s %-5s %s\n", col_text(s, 0),
		       col_text(s, 1), sqlite3_column_int(s, 2), speed, sqlite3_column_int(s, 4), gvw, len,
		       col_text(s, 7), sqlite3_column_int(s, 8), ov[0] ? ov : "-",
		       sqlite3_column_int(s, 11) ? "yes" : "no", fl[0] ? fl : "-");
	}
}

static void print_header(enum format fmt)
{
	if (fmt == FMT_CSV) {
		for (size_t i = 0; i < WIM_ARRAY_SIZE(main_columns); i++)
			printf("%s%c", main_columns[i], i + 1 < WIM_ARRAY_SIZE(main_columns) ? ',' : '\n');
	} else if (fmt == FMT_TABLE) {
		printf("%-32s %-27s %4s %9s %7s %9s %8s %-10s %10s %-16s %-5s %s\n", "record_id", "time",
		       "lane", "speed_kmh", "n_axles", "gvw_kn", "length_m", "class_tls", "class_fhwa",
		       "overload", "valid", "flags");
	}
}

/* ---- queries ---- */

static void where_clause(const struct query *q, char *buf, size_t len)
{
	snprintf(buf, len, " WHERE 1");
	size_t l;
#define ADD(cond)                                                                                            \
	do {                                                                                                 \
		l = strlen(buf);                                                                             \
		snprintf(buf + l, len - l, " AND " cond);                                                    \
	} while (0)
	if (q->has_from)
		ADD("t_ns >= :from");
	if (q->has_to)
		ADD("t_ns < :to");
	if (q->lane)
		ADD("lane = :lane");
	if (q->cls)
		ADD("class_tls = :class");
	if (q->overload)
		ADD("overload != 0");
	if (q->has_min_gvw)
		ADD("gvw_kn >= :gvw");
#undef ADD
}

static void bind_filters(sqlite3_stmt *s, const struct query *q)
{
	int i;
	if ((i = sqlite3_bind_parameter_index(s, ":from")))
		sqlite3_bind_int64(s, i, q->from_ns);
	if ((i = sqlite3_bind_parameter_index(s, ":to")))
		sqlite3_bind_int64(s, i, q->to_ns);
	if ((i = sqlite3_bind_parameter_index(s, ":lane")))
		sqlite3_bind_int(s, i, q->lane);
	if ((i = sqlite3_bind_parameter_index(s, ":class")))
		sqlite3_bind_text(s, i, q->cls, -1, SQLITE_STATIC);
	if ((i = sqlite3_bind_parameter_index(s, ":gvw")))
		sqlite3_bind_double(s, i, q->min_gvw_kn);
	if ((i = sqlite3_bind_parameter_index(s, ":limit")))
		sqlite3_bind_int64(s, i, q->limit);
}

static int run(sqlite3 *db, const char *sql, const struct query *q, sqlite3_stmt **ret)
{
	if (sqlite3_prepare_v2(db, sql, -1, ret, NULL) != SQLITE_OK) {
		fprintf(stderr, "wim-query: %s: %s\n", q->path, sqlite3_errmsg(db));
		return 1;
	}
	bind_filters(*ret, q);
	return 0;
}

static int finish(sqlite3 *db, sqlite3_stmt *s, int rc, const struct query *q)
{
	sqlite3_finalize(s);
	if (rc != SQLITE_DONE) {
		fprintf(stderr, "wim-query: %s: %s\n", q->path, sqlite3_errmsg(db));
		return 1;
	}
	return 0;
}

static int list_vehicles(sqlite3 *db, const struct query *q)
{
	char where[512], sql[1024];
	where_clause(q, where, sizeof(where));
	snprintf(sql, sizeof(sql),
		 "SELECT record_id, time, lane, speed_kmh, n_axles, gvw_kn, length_m, class_tls, class_fhwa, "
		 "overload,"
		 " flags, valid, json FROM vehicles%s ORDER BY t_ns, id LIMIT :limit",
		 where);
	sqlite3_stmt *s;
	if (run(db, sql, q, &s))
		return 1;
	print_header(q->fmt);
	int rc;
	while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
		if (q->fmt == FMT_JSONL)
			printf("%s\n", col_text(s, 12));
		else
			print_row(s, q->fmt);
	}
	return finish(db, s, rc, q);
}

static int count_vehicles(sqlite3 *db, const struct query *q)
{
	char where[512], sql[1024];
	where_clause(q, where, sizeof(where));
	snprintf(sql, sizeof(sql),
		 "SELECT lane, coalesce(class_tls, ''), count(*), sum(overload != 0) FROM vehicles%s"
		 " GROUP BY lane, class_tls ORDER BY lane, class_tls",
		 where);
	sqlite3_stmt *s;
	if (run(db, sql, q, &s))
		return 1;
	if (q->fmt == FMT_CSV)
		printf("lane,class_tls,vehicles,overloaded\n");
	else if (q->fmt == FMT_TABLE)
		printf("%4s %-10s %9s %10s\n", "lane", "class_tls", "vehicles", "overloaded");
	int rc;
	int64_t total = 0, total_over = 0;
	while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
		int lane = sqlite3_column_int(s, 0);
		const char *cls = col_text(s, 1);
		int64_t n = sqlite3_column_int64(s, 2), over = sqlite3_column_int64(s, 3);
		total += n;
		total_over += over;
		if (q->fmt == FMT_JSONL) {
			printf("{\"lane\":%d,\"class_tls\":\"", lane);
			for (const char *p = cls; *p; p++)
				printf(*p == '"' || *p == '\\' ? "\\%c" : "%c", *p);
			printf("\",\"vehicles\":%" PRId64 ",\"overloaded\":%" PRId64 "}\n", n, over);
		} else if (q->fmt == FMT_CSV) {
			printf("%d,", lane);
			csv_field(cls, false);
			printf("%" PRId64 ",%" PRId64 "\n", n, over);
		} else {
			printf("%4d %-10s %9" PRId64 " %10" PRId64 "\n", lane, cls, n, over);
		}
	}
	if (q->fmt == FMT_TABLE)
		printf("%4s %-10s %9" PRId64 " %10" PRId64 "\n", "all", "", total, total_over);
	return finish(db, s, rc, q);
}

static int write_snippet(sqlite3 *db, const struct query *q)
{
	struct wimd_snippet_data *d;
	int n;
	int r = wimd_archive_read_snippets(db, q->snippet, &d, &n);
	if (r == -ENOENT) {
		fprintf(stderr, "wim-query: %s: no snippet for record %s\n", q->path, q->snippet);
		return 1;
	}
	if (r) {
		fprintf(stderr, "wim-query: %s: snippet of %s: %s\n", q->path, q->snippet,
			r == -EBADMSG ? "damaged (CRC mismatch)" : wim_strerror(r));
		return 1;
	}
	int max_ch = 0;
	for (int i = 0; i < n; i++)
		max_ch = d[i].sn.n_channels > max_ch ? d[i].sn.n_channels : max_ch;
	printf("stream_id,t_ns");
	for (int c = 0; c < max_ch; c++)
		printf(",ch%d", c);
	putchar('\n');
	for (int i = 0; i < n; i++) {
		const struct wim_snippet *sn = &d[i].sn;
		for (int k = 0; k < sn->n_samples; k++) {
			int64_t t = sn->t0_ns +
				    (sn->sample_rate_hz ? (int64_t)k * WIM_NS_PER_S / sn->sample_rate_hz : 0);
			printf("%" PRIu32 ",%" PRId64, sn->stream_id, t);
			for (int c = 0; c < max_ch; c++) {
				if (c < sn->n_channels)
					printf(",%.9g",
					       (double)sn->samples[(size_t)k * (size_t)sn->n_channels +
								   (size_t)c]);
				else
					putchar(',');
			}
			putchar('\n');
		}
	}
	wimd_archive_snippets_free(d, n);
	return 0;
}

int main(int argc, char **argv)
{
	struct query q;
	int r = parse_args(argc, argv, &q);
	if (r) {
		usage(stderr);
		return r;
	}
	sqlite3 *db = NULL;
	int rc = sqlite3_open_v2(q.path, &db, SQLITE_OPEN_READONLY, NULL);
	if (rc != SQLITE_OK) {
		fprintf(stderr, "wim-query: %s: cannot open: %s\n", q.path,
			db ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
		sqlite3_close(db);
		return 1;
	}
	/* a reader waits out a checkpoint or a WAL recovery of the running daemon */
	sqlite3_busy_timeout(db, 5000);
	int v = wimd_archive_schema_version(db);
	if (v <= 0) {
		fprintf(stderr, "wim-query: %s: not a wim archive%s\n", q.path,
			v == 0	       ? " (empty)"
			: v == -EPROTO ? ""
				       : " (cannot read it)");
		sqlite3_close(db);
		return 1;
	}
	if (v > WIMD_ARCHIVE_SCHEMA_VERSION)
		fprintf(stderr,
			"wim-query: %s: schema version %d is newer than this tool knows (%d); reading "
			"anyway\n",
			q.path, v, WIMD_ARCHIVE_SCHEMA_VERSION);
	if (q.snippet)
		r = write_snippet(db, &q);
	else if (q.count)
		r = count_vehicles(db, &q);
	else
		r = list_vehicles(db, &q);
	sqlite3_close(db);
	if (fflush(stdout) != 0 || ferror(stdout)) {
		fprintf(stderr, "wim-query: writing the output failed\n");
		return 1;
	}
	return r;
}
