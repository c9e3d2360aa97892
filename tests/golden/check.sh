#!/usr/bin/env bash
# check.sh: golden-output regression of the correction stage (suite 'regression'): the seeded
# scenario golden.yaml -> wim-sim -> wim-process with the benchmark station (config/bench.yaml and
# the regression site file) must give the records in golden.records.jsonl: the same vehicles
# (record ids, axle counts, classes, flags, validity) and the same values within a tolerance that
# allows the last-bit differences of another CPU's libm, not a change of method. Then the
# offline tool's handling of bad input: a truncated capture keeps every complete frame and says
# so, a capture channel the configuration lacks is reported and ignored, a lane missing a bearing
# is refused with a message, usage errors exit 2.
# Usage: check.sh WIM_SIM WIM_PROCESS SOURCE_ROOT [--update]
set -euo pipefail
[ $# -ge 3 ] || { echo "usage: $0 WIM_SIM WIM_PROCESS SOURCE_ROOT [--update]" >&2; exit 2; }
sim=$1 proc=$2 src=$3 update=${4:-}
here=$src/tests/golden
tmp=$(mktemp -d "${TMPDIR:-/tmp}/wim-golden.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

{ cat "$src/config/bench.yaml"; printf '\nsite_file: %s\n' "$src/tests/regression/site-area.yaml"; } >"$tmp/station.yaml"
"$sim" traffic "$here/golden.yaml" -o "$tmp/g.wcap" -t "$tmp/g.truth.jsonl" >/dev/null
"$proc" "$tmp/g.wcap" --config "$tmp/station.yaml" -o "$tmp/g.jsonl" --quiet
if [ "$update" = --update ]; then
	cp "$tmp/g.jsonl" "$here/golden.records.jsonl"
	echo "golden.records.jsonl updated: $(wc -l <"$here/golden.records.jsonl") records"
	exit 0
fi
python3 - "$here/golden.records.jsonl" "$tmp/g.jsonl" <<'PY'
import json, sys
gold = [json.loads(l) for l in open(sys.argv[1])]
new = [json.loads(l) for l in open(sys.argv[2])]
bad = []
if len(gold) != len(new):
    bad.append("records: %d, golden %d" % (len(new), len(gold)))
def close(a, b, rel, absol):
    return abs(a - b) <= max(absol, rel * abs(b))
for g, n in zip(gold, new):
    rid = g["record_id"]
    # the first axle's time may move by rounding of the last bits: compare ids by lane and time
    gt, nt = int(rid.rsplit("-", 1)[1]), int(n["record_id"].rsplit("-", 1)[1])
    if g["lane"] != n["lane"] or abs(gt - nt) > 20000:
        bad.append("%s: became %s" % (rid, n["record_id"]))
        continue
    for k in ("n_axles", "class_tls", "class_tls5", "class_fhwa", "flags", "overload", "valid", "lanes", "method", "calibration_id"):
        if g[k] != n[k]:
            bad.append("%s: %s %r, golden %r" % (rid, k, n[k], g[k]))
    if not close(n["gvw_kn"], g["gvw_kn"], 0.002, 0.05):
        bad.append("%s: gvw %.2f, golden %.2f" % (rid, n["gvw_kn"], g["gvw_kn"]))
    if not close(n["speed_kmh"], g["speed_kmh"], 0.001, 0.02):
        bad.append("%s: speed %.2f, golden %.2f" % (rid, n["speed_kmh"], g["speed_kmh"]))
    for i, (ga, na) in enumerate(zip(g["axles"], n["axles"])):
        if not close(na["load_kn"], ga["load_kn"], 0.002, 0.05) or not close(na["spacing_m"], ga["spacing_m"], 0.002, 0.005):
            bad.append("%s axle %d: %.2f kN %.3f m, golden %.2f kN %.3f m" % (rid, i, na["load_kn"], na["spacing_m"], ga["load_kn"], ga["spacing_m"]))
if bad:
    print("\n".join(bad[:20]))
    sys.exit("%d differences from the golden records" % len(bad))
print("golden: %d records equal" % len(gold))
PY

# a truncated capture: every complete frame is used, the damaged tail is reported
size=$(stat -c %s "$tmp/g.wcap")
head -c $((size - 3000)) "$tmp/g.wcap" >"$tmp/t.wcap"
"$proc" "$tmp/t.wcap" --config "$tmp/station.yaml" -o "$tmp/t.jsonl" 2>"$tmp/t.err" || fail "truncated capture: exit $?"
grep -q "damaged or truncated bytes skipped" "$tmp/t.err" || fail "truncated capture not reported: $(cat "$tmp/t.err")"
[ "$(wc -l <"$tmp/t.jsonl")" -ge $(($(wc -l <"$tmp/g.jsonl") - 2)) ] || fail "truncated capture lost records"

# a capture channel the configuration does not know: reported, the rest is measured
grep -v 'L2_GAP' "$tmp/station.yaml" >"$tmp/nogap.yaml"
"$proc" "$tmp/g.wcap" --config "$tmp/nogap.yaml" -o "$tmp/n.jsonl" 2>"$tmp/n.err" || fail "unknown channel: exit $?"
grep -q "L2_GAP .* is not in" "$tmp/n.err" || fail "unknown capture channel not reported: $(cat "$tmp/n.err")"
[ "$(wc -l <"$tmp/n.jsonl")" -eq "$(wc -l <"$tmp/g.jsonl")" ] || fail "records lost without the gap channel"
grep -q '"gap_fallback"' "$tmp/n.jsonl" || fail "lane 2 without its gap sensor should flag gap_fallback"

# a lane without one of its bearings cannot be measured: refused with a message
grep -v 'L1_B2_R' "$tmp/station.yaml" >"$tmp/nobar.yaml"
set +e
"$proc" "$tmp/g.wcap" --config "$tmp/nobar.yaml" -o "$tmp/x.jsonl" 2>"$tmp/x.err"
rc=$?
set -e
[ $rc -eq 1 ] || fail "a lane missing a bearing: exit $rc, want 1"
grep -qi "bar 2" "$tmp/x.err" || fail "no message naming the missing bearing: $(cat "$tmp/x.err")"

# usage errors
set +e
"$proc" >/dev/null 2>&1; rc1=$?
"$proc" "$tmp/g.wcap" >/dev/null 2>&1; rc2=$?
"$proc" "$tmp/g.wcap" --config "$tmp/station.yaml" --method modal >/dev/null 2>&1; rc3=$?
set -e
[ $rc1 -eq 2 ] && [ $rc2 -eq 2 ] && [ $rc3 -eq 2 ] || fail "usage errors exit $rc1 $rc2 $rc3, want 2"
echo "ok: golden records, truncated capture, unknown channel, missing bearing, usage"
