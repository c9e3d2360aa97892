#!/usr/bin/env bash
# accuracy.sh: the accuracy regression test (suite 'regression'): a short seeded scenario
# (accuracy.yaml) end to end, wim-sim -> wim-process (the default method on the benchmark's
# site files site-area*.yaml, and the raw-peak baseline) -> wim-accuracy --json, with the
# figures asserted within margins around what they were when the test was written, so that an
# accuracy regression fails it. When the correction stage improves, tighten the limits below
# to the new figures (the test prints them); refresh the site files from
# `tools/accuracy-bench --keep --work DIR` when the modes or the calibration change.
# Usage: accuracy.sh WIM_SIM WIM_PROCESS WIM_ACCURACY SOURCE_ROOT
set -euo pipefail
[ $# -eq 4 ] || { echo "usage: $0 WIM_SIM WIM_PROCESS WIM_ACCURACY SOURCE_ROOT" >&2; exit 2; }
sim=$1 proc=$2 acc=$3 src=$4
tmp=$(mktemp -d "${TMPDIR:-/tmp}/wim-accuracy-regression.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

# wrong usage is exit 2, bad input exit 1, never a crash
expect_rc() {
	local want=$1; shift
	local rc=0
	"$@" >/dev/null 2>&1 || rc=$?
	[ "$rc" = "$want" ] || { echo "FAIL exit $rc (want $want): $*" >&2; exit 1; }
}
expect_rc 2 "$acc"
expect_rc 2 "$acc" --truth x --records y --bands 30,10
expect_rc 2 "$acc" --truth x --records y --plan R3
printf '{"schema":"wim-truth/1"\n' >"$tmp/bad.jsonl"
expect_rc 1 "$acc" --truth "$tmp/bad.jsonl" --records "$tmp/bad.jsonl"
expect_rc 1 "$acc" --truth "$tmp/missing.jsonl" --records "$tmp/missing.jsonl"

"$sim" traffic "$src/tests/regression/accuracy.yaml" -o "$tmp/r.wcap" -t "$tmp/r.truth.jsonl" >/dev/null
# the station as the benchmark sets it up: identified modes and the area method's calibration
# (site-area.yaml), and the same with load factor 1 for the comparison with the tyre force
for site in site-area site-area-f1; do
	{ cat "$src/config/bench.yaml"; printf '\nsite_file: %s\n' "$src/tests/regression/$site.yaml"; } \
		>"$tmp/$site.config.yaml"
	"$proc" "$tmp/r.wcap" --config "$tmp/$site.config.yaml" -o "$tmp/$site.jsonl" --quiet
done
"$proc" "$tmp/r.wcap" --config "$src/config/bench.yaml" --method peak -o "$tmp/peak.jsonl" --quiet
"$acc" --truth "$tmp/r.truth.jsonl" --records "$tmp/site-area-f1.jsonl" --baseline "$tmp/peak.jsonl" \
	--json "$tmp/f1.json" --quiet
"$acc" --truth "$tmp/r.truth.jsonl" --records "$tmp/site-area.jsonl" --json "$tmp/cal.json" --quiet

python3 - "$tmp/f1.json" "$tmp/cal.json" <<'EOF2'
import json
import sys

rec, base = json.load(open(sys.argv[1]))["results"]
cal = json.load(open(sys.argv[2]))["results"][0]
fails, checks = [], 0


def check(name, value, lo=None, hi=None):
    global checks
    checks += 1
    ok = value is not None and (lo is None or value >= lo) and (hi is None or value <= hi)
    lim = " and ".join(x for x in (f">= {lo}" if lo is not None else "", f"<= {hi}" if hi is not None else "") if x)
    print(f"{'ok  ' if ok else 'FAIL'} {name:44s} {value!s:>22}   (want {lim})")
    if not ok:
        fails.append(name)


CLASSES = ["A(5)", "B+(7)", "B(10)", "C(15)", "D+(20)", "D(25)", "E"]
c, o = rec["counts"], rec["overall"]["q"]
# measured when written: 49 passages, 154/154 axles, all 49 assembled right
check("passages", rec["truth_vehicles"], 45, 55)
check("axles detected (fraction)", c["axles_detected"] / c["truth_axles"], 0.99)
check("vehicles matched (fraction)", c["matched"] / rec["truth_vehicles"], 0.97)
check("assembled correctly (fraction)", c["ok"] / rec["truth_vehicles"], 0.95)
check("ghost records", c["ghosts"], None, 1)
check("heavy: TLS class right (fraction)", c["heavy_class_ok"] / c["heavy"], 0.95)
# load factor 1 against the instantaneous tyre force: +0.04 ± 0.61 %, p95 1.12 %, 100 % within
# ±2 % (2026-12-13, with the reference trucks at two loads; +0.07 ± 0.61 % with loaded ones only,
# +0.10 ± 0.64 % before the humps were ended where the tyre leaves the joint; 98 % within before the ringing tails were averaged, 93 % before the loads were
# re-derived with the variance-weighted mean speed, 88 % before the timing was normalised by
# the tyre force); gross ± 0.61 %, p95 1.07 %
check("axle vs instantaneous: n", o["axle_inst"]["n"], 105)
check("axle vs instantaneous: mean (%)", o["axle_inst"]["mean"], -1.0, 1.0)
check("axle vs instantaneous: sd (%)", o["axle_inst"]["sd"], None, 0.9)
check("axle vs instantaneous: p95 |e| (%)", o["axle_inst"]["p95_abs"], None, 1.6)
check("axle vs instantaneous: within ±2 %", o["axle_inst"]["within"], 0.97)
# gross vs the sum of instantaneous forces: ± 0.79 %, p95 1.54 % (± 1.37 %, p95 2.98 % before)
check("gross vs instantaneous: sd (%)", o["gross_inst"]["sd"], None, 0.9)
check("gross vs instantaneous: p95 |e| (%)", o["gross_inst"]["p95_abs"], None, 1.7)
# speed -0.04 %, p95 0.92 %; spacing p95 0.83 % (2026-12-13, with the load centroid's speed below
# 55 km/h; 1.09 % and 1.10 % with the moments at every speed); +0.01 %, 1.20 % and 1.21 % with
# the hump cut 25 % beyond the crossing (2026-12-13, the speed factor fitted on the
# reference trucks at two loads; 1.13 % and 1.11 % with loaded ones only, with each hump ended
# where the tyre has left the joint; 1.31 % and 1.18 % before that; 2.17 % and 1.69 % before the ringing tails were
# averaged over a period of boundaries; 3.06 % and 3.29 % before the vehicle's speed line was
# weighted by the axles' force variation); offset p95 0.0031 m. With the centroid up to 70 km/h
# and blended with the moments up to 100 km/h (2026-12-13): speed -0.11 %, p95 1.05 %; spacing
# p95 1.09 %: on this scenario's 49 vehicles a few at 76-89 km/h read 0.5-1.2 % lower than with
# the moments alone (the centroid's bias for steer axles there), while on the benchmark's 1104
# vehicles (and two more seeds of each road) the vehicles within 1 % went up: road A 93.3 ->
# 94.9 %, road B 79.0 -> 89.5 %, spacings within 2 % on road B 94.7 -> 98.1 %; hence the spacing
# limit 1.1 -> 1.3 % here
check("speed: mean (%)", o["speed"]["mean"], -1.0, 1.0)
# below 70 km/h the speed is the load centroid's passage over the gap centres (event.c,
# level_speed): p95 0.07 % at 5-30 km/h and 0.20 % at 30-60 km/h (0.09 and 0.14 % with the
# centroid's third mode smoothed too, before 2026-12-13), 1.28 % and 1.05 % with the moments
# there (processing: {level_speed_max_kmh: 0})
for b in rec["bands"]:
    if (b["hi_kmh"] or 1e9) <= 60 and b["q"]["speed"]["n"]:
        check(f"speed {b['lo_kmh']:.0f}-{b['hi_kmh']:.0f} km/h: p95 |e| (%)", b["q"]["speed"]["p95_abs"], None, 0.5)
check("speed: p95 |e| (%)", o["speed"]["p95_abs"], None, 1.2)
check("spacing: p95 |e| (%)", o["spacing"]["p95_abs"], None, 1.3)
check("offset: p95 |e| (m)", o["offset"]["p95_abs"], None, 0.01)
check("offset: within ±5 cm", o["offset"]["within"], 0.98)
# calibrated against static: gross -0.83 ± 4.83 % C(15) (B(10) before the rig's tyre lags were
# shortened: the vehicles' own dynamic load against the static one grew), single axles
# δ_min 10.8 %
co = cal["overall"]
check("calibrated gross vs static: mean (%)", co["q"]["gross_static"]["mean"], -2.5, 2.5)
check("calibrated gross vs static: sd (%)", co["q"]["gross_static"]["sd"], None, 5.5)
check("calibrated gross: COST 323 class index", CLASSES.index(co["cost"]["gross"]["class"])
      if co["cost"]["gross"]["class"] in CLASSES else None, None, CLASSES.index("C(15)"))
check("calibrated single axle: δ_min (%)", co["cost"]["single"]["delta_min_pct"], None, 15.0)
# the raw-peak baseline stays far worse (p95 78 %): the evaluation tells them apart
check("baseline: axle vs instantaneous p95 (%)", base["overall"]["q"]["axle_inst"]["p95_abs"], 30.0)
check("baseline worse than the default (p95)",
      base["overall"]["q"]["axle_inst"]["p95_abs"] - o["axle_inst"]["p95_abs"], 20.0)
print(f"{checks - len(fails)} passed, {len(fails)} failed")
sys.exit(1 if fails else 0)
EOF2

# Queued traffic: the benchmark's class A traffic with another seed (777), whose first three
# minutes hold a van at 112 km/h one second behind a bus at 15 km/h on the same lane (passages 54
# and 55). They were one record of four axles before an axle twice as fast and too far behind
# at its own speed started a new vehicle; the later minutes held three more such pairs (a
# second's gap in slow traffic is as long as a coupling, where the track now decides).
"$sim" traffic "$src/config/scenarios/bench-class-a.yaml" --seed 777 --duration 180 -o "$tmp/q.wcap" \
	-t "$tmp/q.truth.jsonl" >/dev/null
"$proc" "$tmp/q.wcap" --config "$tmp/site-area.config.yaml" -o "$tmp/q.jsonl" --quiet
"$acc" --truth "$tmp/q.truth.jsonl" --records "$tmp/q.jsonl" --json "$tmp/q.json" --quiet
python3 - "$tmp/q.json" <<'EOF3'
import json
import sys

c = json.load(open(sys.argv[1]))["results"][0]["counts"]
print(f"queued traffic (seed 777, 180 s): {c['ok']}/{c['matched']} assembled right, "
      f"{c['merged_records']} merged records, {c['split']} split passages")
# measured when written: 61/62 right, 0 merged, 1 split (a semi-trailer's last tridem axle
# read 31 % fast on its own); before the fix: the bus and the van as one record
assert c["merged_records"] == 0, c
assert c["ok"] >= c["matched"] - 2, c
EOF3
