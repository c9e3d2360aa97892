#!/usr/bin/env bash
# test_query.sh: wim-query against a real archive made by test_archive --make-archive (40
# vehicles, lanes 1 and 2 alternating, one every 30 s from 2026-06-01T06:00:00Z, classes
# cycling Pkw Lkw LkwA Sattel Bus, every seventh overloaded): every format and filter, the
# snippet export, read-only access while another connection writes, exit code 2 on bad options.
# Usage: test_query.sh WIM_QUERY TEST_ARCHIVE
set -euo pipefail
q=$1
mk=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
db=$dir/archive.db
timeout 30 "$mk" --make-archive "$db"

fail() { echo "FAIL: $*" >&2; exit 1; }
# has PATTERN TEXT: grep -q on a string (grep -q in a pipe would SIGPIPE the writer under pipefail)
has() { grep -Eq -- "$1" <<<"$2"; }
check_eq() { [ "$1" = "$2" ] || fail "$3: got '$1', want '$2'"; }
wq() { timeout 10 "$q" "$@"; }
sql() { sqlite3 -readonly "$db" "$1"; }

# jsonl: the stored records, one per line, oldest first, identical to the json column
wq "$db" --format jsonl >"$dir/all.jsonl"
check_eq "$(wc -l <"$dir/all.jsonl")" 40 "jsonl lines"
sql "SELECT json FROM vehicles ORDER BY t_ns" >"$dir/want.jsonl"
cmp -s "$dir/all.jsonl" "$dir/want.jsonl" || fail "jsonl differs from the stored JSON"
has '^\{"schema_version":1,"record_id":"T1-1-1780293600000000000"' "$(head -n1 "$dir/all.jsonl")" || fail "first record"
grep -q '"schema_version":1' "$dir/all.jsonl" || fail "schema_version in jsonl"

# time range: --from inclusive, --to exclusive (06:00:00 .. 06:05:00 -> 10 vehicles)
check_eq "$(wq "$db" --format jsonl --from 2026-06-01T06:00:00Z --to 2026-06-01T06:05:00Z | wc -l)" 10 "time range"
check_eq "$(wq "$db" --format jsonl --from 2026-06-01T06:19:30Z | wc -l)" 1 "from the last one"
check_eq "$(wq "$db" --format jsonl --to 2026-06-01T06:00:00.000001Z | wc -l)" 1 "to just after the first"

# lane, class, overload, weight, limit
check_eq "$(wq "$db" --format jsonl --lane 2 | grep -c '"lane":2,')" 20 "lane 2"
check_eq "$(wq "$db" --format jsonl --lane 2 | wc -l)" 20 "lane 2 only"
check_eq "$(wq "$db" --format jsonl --class Sattel | wc -l)" "$(sql "SELECT count(*) FROM vehicles WHERE class_tls = 'Sattel'")" "class"
check_eq "$(wq "$db" --format jsonl --class Sattel | grep -vc '"class_tls":"Sattel"' || true)" 0 "class only"
check_eq "$(wq "$db" --format jsonl --overload | wc -l)" 6 "overload (i = 0, 7, ..., 35)"
has '"overload":\["gross"\]' "$(wq "$db" --format jsonl --overload)" || fail "overload names"
want=$(sql "SELECT count(*) FROM vehicles WHERE gvw_kn >= 250")
check_eq "$(wq "$db" --format jsonl --min-gvw 250 | wc -l)" "$want" "min-gvw"
[ "$want" -gt 0 ] && [ "$want" -lt 40 ] || fail "min-gvw splits the set ($want)"
check_eq "$(wq "$db" --format jsonl --limit 3 | wc -l)" 3 "limit"
check_eq "$(wq "$db" --format jsonl --lane 1 --overload --limit 2 | wc -l)" 2 "filters combined"
check_eq "$(wq "$db" --format jsonl --from 2027-01-01T00:00:00Z | wc -l)" 0 "nothing after"

# csv: header, main columns, a row per vehicle; quoted lists
wq "$db" --format csv --lane 1 >"$dir/l1.csv"
check_eq "$(head -n1 "$dir/l1.csv")" "record_id,time,lane,speed_kmh,n_axles,gvw_kn,length_m,class_tls,class_fhwa,overload,flags,valid" "csv header"
check_eq "$(wc -l <"$dir/l1.csv")" 21 "csv rows"
grep -q '^T1-1-1780293600000000000,2026-06-01T06:00:00.000000Z,1,60.00,2,' "$dir/l1.csv" || fail "csv first row"
check_eq "$(tail -n +2 "$dir/l1.csv" | cut -d, -f3 | sort -u)" 1 "csv lane column"

# table
wq "$db" --limit 5 >"$dir/t.txt"
has '^record_id .*gvw_kn .*class_tls' "$(head -n1 "$dir/t.txt")" || fail "table header"
check_eq "$(wc -l <"$dir/t.txt")" 6 "table rows"
grep -q '^T1-2-1780293630000000000 ' "$dir/t.txt" || fail "table row"

# --count: per lane and class, the numbers of SQL's GROUP BY
wq "$db" --count --format csv >"$dir/c.csv"
sql "SELECT lane || ',' || class_tls || ',' || count(*) || ',' || sum(overload != 0) FROM vehicles GROUP BY lane, class_tls ORDER BY lane, class_tls" >"$dir/c.want"
check_eq "$(tail -n +2 "$dir/c.csv")" "$(cat "$dir/c.want")" "count csv"
has '^ *all +40 +6$' "$(wq "$db" --count)" || fail "count table total"
has '^\{"lane":2,"class_tls":"Lkw","vehicles":4,"overloaded":[0-9]+\}$' "$(wq "$db" --count --format jsonl --lane 2)" || fail "count jsonl"

# --snippet: the raw samples as CSV, bit-exact to %.9g
id=T1-2-1780293630000000000
wq "$db" --snippet "$id" >"$dir/s.csv"
check_eq "$(head -n1 "$dir/s.csv")" "stream_id,t_ns,ch0,ch1,ch2" "snippet header"
check_eq "$(wc -l <"$dir/s.csv")" 51 "snippet rows"
check_eq "$(sed -n 2p "$dir/s.csv" | cut -d, -f1,2)" "7,1780293629800000000" "snippet first sample time"
check_eq "$(sed -n 3p "$dir/s.csv" | cut -d, -f2)" "1780293629800200000" "snippet sample period (5 kHz)"
set +e
wq "$db" --snippet NO-SUCH-RECORD >/dev/null 2>&1; rc=$?
set -e
check_eq "$rc" 1 "snippet of an unknown record"

# read-only while another connection writes (WAL): the writer holds its transaction open
check_eq "$(sqlite3 "$db" "PRAGMA journal_mode")" wal "journal mode"
( printf 'BEGIN IMMEDIATE;\nDELETE FROM vehicles WHERE lane = 1;\n'; sleep 3; printf 'ROLLBACK;\n' ) | sqlite3 "$db" &
writer=$!
sleep 0.5
check_eq "$(wq "$db" --format jsonl | wc -l)" 40 "read while writing"
wait "$writer"

# bad usage: exit 2 with the usage text
for args in "" "--format xml $db" "--lane x $db" "--lane 0 $db" "--from yesterday $db" "--bogus $db" \
	"--min-gvw heavy $db" "--limit -1 $db" "$db $db" "--count --snippet x $db" "--lane"; do
	set +e
	# shellcheck disable=SC2086
	out=$(timeout 10 "$q" $args 2>&1 >/dev/null); rc=$?
	set -e
	check_eq "$rc" 2 "exit code for '$args'"
	has '^usage: wim-query' "$out" || fail "usage for '$args'"
done
has '^usage: wim-query' "$(timeout 10 "$q" --help)" || fail "--help"

# not an archive, missing file: exit 1
set +e
timeout 10 "$q" "$dir/none.db" >/dev/null 2>&1; rc=$?
set -e
check_eq "$rc" 1 "missing archive"
[ ! -e "$dir/none.db" ] || fail "a read-only query created a file"
echo "all wim-query checks passed"
