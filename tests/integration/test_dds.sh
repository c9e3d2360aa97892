#!/usr/bin/env bash
# test_dds.sh: the DDS publisher end to end on loopback: the real sink (dds_pub) against real
# wim-listen processes. Checks that every vehicle line equals wim_record_to_json of the record
# sent, that axle events arrive, that a late-joining subscriber still gets the last health
# sample (transient-local), and wim-listen's exit statuses.
# Usage: test_dds.sh DDS_PUB WIM_LISTEN   (CYCLONEDDS_URI set by meson to config/cyclonedds.xml)
set -euo pipefail
dds_pub=$1
listen=$2
: "${CYCLONEDDS_URI:?CYCLONEDDS_URI must point at config/cyclonedds.xml}"

work=$(mktemp -d)
pids=()
cleanup() {
	for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
	for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
	rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 1' TERM INT
fail() {
	echo "FAIL: $*" >&2
	exit 1
}

# a domain and topic prefix of our own, so that parallel runs (and a running demo) do not mix
domain=$((100 + RANDOM % 130))
prefix="t$$_"
n=25
echo "domain $domain, prefix $prefix"

# --- usage errors and timeouts
set +e
"$listen" --bogus >/dev/null 2>&1; rc=$?
[ $rc -eq 2 ] || fail "unknown option: status $rc, want 2"
"$listen" --count x >/dev/null 2>&1; rc=$?
[ $rc -eq 2 ] || fail "bad count: status $rc, want 2"
"$listen" --health-count 1 >/dev/null 2>&1; rc=$?
[ $rc -eq 2 ] || fail "--health-count without --health: status $rc, want 2"
"$listen" --domain "$domain" --prefix "${prefix}none_" --count 1 --timeout 0.5 >/dev/null 2>&1; rc=$?
[ $rc -eq 1 ] || fail "timeout before the count: status $rc, want 1"
set -e

# --- vehicles (and axle events) to a subscriber that is there first
"$listen" --domain "$domain" --prefix "$prefix" --axles --count $n --timeout 30 >"$work/listen.out" 2>"$work/listen.err" &
lpid=$!
pids+=($lpid)
"$dds_pub" --domain "$domain" --prefix "$prefix" --count $n --expect "$work/expected.jsonl" --wait-readers 15 \
	2>"$work/pub.err" || { cat "$work/pub.err" >&2; fail "dds_pub"; }
set +e
wait $lpid; rc=$?
set -e
[ $rc -eq 0 ] || { cat "$work/listen.err" >&2; fail "wim-listen exit status $rc"; }
grep -v '^{"type":' "$work/listen.out" >"$work/vehicles.jsonl" || true
grep '^{"type":"axle_event"' "$work/listen.out" >"$work/axles.jsonl" || true
[ "$(wc -l <"$work/expected.jsonl")" -eq $n ] || fail "expected $n records"
if ! cmp -s "$work/vehicles.jsonl" "$work/expected.jsonl"; then
	diff "$work/expected.jsonl" "$work/vehicles.jsonl" | head -n 20 >&2
	fail "vehicle lines differ from wim_record_to_json of the records sent"
fi
n_axles=$(wc -l <"$work/axles.jsonl")
want_axles=$(grep -o '"t_ns":[0-9]*,"load_kn"' "$work/expected.jsonl" | wc -l)
echo "vehicles: $n byte-identical; axle events: $n_axles of $want_axles (best effort)"
[ "$n_axles" -ge 1 ] || fail "no axle event arrived"
# best effort: any of them may be lost while discovery settles, but every one that arrives is whole
bad=$(grep -cvE '^\{"type":"axle_event","schema_version":1,"station":"TEST","lane":[12],"seq":[0-9]+,"t_ns":[0-9]+,"time":"[^"]+","load_kn":[-0-9.e]+,' \
	"$work/axles.jsonl" || true)
[ "$bad" -eq 0 ] || fail "$bad malformed axle events: $(head -n 3 "$work/axles.jsonl")"

# --- health and vehicles, to subscribers joining after they were written (transient-local)
"$dds_pub" --domain "$domain" --prefix "$prefix" --count 6 --expect "$work/expected2.jsonl" --health --linger 20 \
	--ready "$work/ready" 2>"$work/pub2.err" &
ppid=$!
pids+=($ppid)
for _ in $(seq 100); do [ -e "$work/ready" ] && break; sleep 0.1; done
[ -e "$work/ready" ] || fail "health publisher not ready"
sleep 0.5 # written well before the subscriber exists
"$listen" --domain "$domain" --prefix "$prefix" --no-vehicles --health --health-count 1 --timeout 15 \
	>"$work/health.out" 2>"$work/health.err" || { cat "$work/health.err" >&2; fail "late joiner got no health"; }
grep -q '^{"type":"station_health","schema_version":1,"station":"TEST","t_ns":1780000000000000000,' "$work/health.out" ||
	fail "health line: $(cat "$work/health.out")"
for want in '"state":"running"' '"records_published_mqtt":5' '"mqtt_pending":1' '"dds_ok":true' \
	'"channels_faulty":1' '"channel_faults":[{"name":"l2b1s","lane":2,"status":3}]' \
	'"sources":[{"name":"udp0","state":1,"frames":1000' '"seq_gaps":2' '"alarm":"channel l2b1s stuck"'; do
	grep -qF "$want" "$work/health.out" || fail "health misses $want: $(cat "$work/health.out")"
done
"$listen" --domain "$domain" --prefix "$prefix" --count 6 --timeout 15 >"$work/late.jsonl" 2>"$work/late.err" ||
	{ cat "$work/late.err" >&2; fail "late joiner did not get the vehicle history"; }
# history is delivered instance (lane) by instance: compare as sets
cmp -s <(sort "$work/late.jsonl") <(sort "$work/expected2.jsonl") || fail "late joiner's vehicles differ"
kill "$ppid"
wait "$ppid" || fail "publisher exit status"
echo "late joiners: health and the last 6 vehicles received"
echo "PASS"
