#!/usr/bin/env bash
# test_calibrate.sh: setting up a site from its own data, as a site engineer does it: hits on
# the rig -> wim-calibrate joint -> the strongest mode is the rig's dominant bearing-sum mode
# (109.0 Hz, docs/virtual-test-rig.md) and the others are modes of the rig; reference runs with
# their static loads -> wim-calibrate reference -> the site file holds plausible factors and
# wim-process, reading it through the configuration's site_file, weighs the reference trucks
# right on average; the steer-axle report; bad input exits 1 with a message, usage errors 2.
# Usage: test_calibrate.sh WIM_SIM WIM_CALIBRATE WIM_PROCESS SOURCE_ROOT
set -euo pipefail
sim=$1
cal=$2
proc=$3
src=$4
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/common.sh" # fail, expect_rc

# the station's configuration: the demo's lanes, and the site file next to it
sed -n '1,/^sources:/p' "$src/config/demo.yaml" | grep -v '^sources:' >"$tmp/wimd.yaml"
echo "site_file: site.yaml" >>"$tmp/wimd.yaml"

# usage errors: exit 2 with the usage
expect_rc 2 usage "$cal"
expect_rc 2 usage "$cal" frobnicate
expect_rc 2 usage "$cal" reference x.wcap --loads x.yaml
expect_rc 2 usage "$cal" reference x.wcap --config "$tmp/wimd.yaml"
expect_rc 2 usage "$cal" joint --config "$tmp/wimd.yaml"
expect_rc 2 usage "$cal" joint x.wcap --config "$tmp/wimd.yaml" --max-modes 0
expect_rc 2 usage "$cal" reference x.wcap --config "$tmp/wimd.yaml" --loads x.yaml --method nonsense
expect_rc 2 usage "$cal" steer
expect_rc 2 usage "$sim" hits --loads "$tmp/l.yaml" -o "$tmp/x.wcap"

# ---- the joint's modes from hits (vehicles and hammer taps) ----
"$sim" hits --duration 150 -o "$tmp/hits.wcap" -t "$tmp/hits.truth.jsonl"
"$cal" joint "$tmp/hits.wcap" --config "$tmp/wimd.yaml" >"$tmp/joint.out"
cat "$tmp/joint.out"
[ -s "$tmp/site.yaml" ] || fail "joint wrote no site file"
# the hammer taps (events without axles) reach it through the pipeline's event sink
grep -Eq "[1-9][0-9]* after events without axles" "$tmp/joint.out" || fail "no decays after impulses"
"$sim" modes --joint >"$tmp/rig_modes.out"
python3 - "$tmp/site.yaml" "$tmp/rig_modes.out" <<'PY' || fail "identified modes"
import re, sys
site = open(sys.argv[1]).read()
rig = [float(l.split()[1]) for l in open(sys.argv[2]) if re.match(r"\s+\d+\s+\d", l)]
lanes = re.split(r"\n  - lane: ", site)[1:]
assert len(lanes) == 2, site
for text in lanes:
    lane = int(text.split("\n")[0])
    f = [float(x) for x in re.findall(r"\{f_hz: ([0-9.e+-]+), zeta", text)]
    z = [float(x) for x in re.findall(r"zeta: ([0-9.e+-]+)\}", text)]
    assert len(f) >= 3, text
    # the strongest: the rig's dominant bearing-sum mode, 109.0 Hz, zeta 0.017
    assert abs(f[0] / 109.0 - 1) < 0.02, (lane, f[0])
    assert abs(z[0] / 0.017 - 1) < 0.15, (lane, z[0])
    # the three strongest are all modes of the rig's joint
    for fi in f[:3]:
        near = min(rig, key=lambda r: abs(r - fi))
        assert abs(fi / near - 1) < 0.015, (lane, fi, near)
    print("lane %d: %s Hz (rig: 109.03)" % (lane, ", ".join("%.2f" % x for x in f)))
PY
grep -q 'tool: "wim-calibrate joint"' "$tmp/site.yaml" || fail "no history entry"

# ---- calibration from reference trucks ----
"$sim" reference -o "$tmp/ref.wcap" -t "$tmp/ref.truth.jsonl" --loads "$tmp/loads.yaml"
grep -q "name: ref_semi5" "$tmp/loads.yaml" || fail "loads file: $(cat "$tmp/loads.yaml")"
# bad input first: no site file may come of it
expect_rc 1 "no record matches a reference truck" \
	"$cal" reference "$tmp/hits.wcap" --config "$tmp/wimd.yaml" --loads "$tmp/loads.yaml"
expect_rc 1 "missing.yaml" \
	"$cal" reference "$tmp/ref.wcap" --config "$tmp/wimd.yaml" --loads "$tmp/missing.yaml"
sed '0,/gross_kn:/s/gross_kn: .*/gross_kn: 1/' "$tmp/loads.yaml" >"$tmp/bad_loads.yaml"
expect_rc 1 "bad_loads.yaml:[0-9]+:[0-9]+: .*gross_kn" \
	"$cal" reference "$tmp/ref.wcap" --config "$tmp/wimd.yaml" --loads "$tmp/bad_loads.yaml"
# loads of other trucks than those that drove: a factor far outside 0.5..2
python3 - "$tmp/loads.yaml" >"$tmp/light_loads.yaml" <<'PY'
import re, sys
def scale(m):
    return "[" + ", ".join("%.4f" % (float(x) / 3) for x in m.group(1).split(",")) + "]"
t = re.sub(r"axle_loads_kn: \[([^\]]*)\]", lambda m: "axle_loads_kn: " + scale(m), open(sys.argv[1]).read())
t = re.sub(r"gross_kn: ([0-9.]+)", lambda m: "gross_kn: %.4f" % (float(m.group(1)) / 3), t)
print(t)
PY
expect_rc 1 "implausible calibration factor" \
	"$cal" reference "$tmp/ref.wcap" --config "$tmp/wimd.yaml" --loads "$tmp/light_loads.yaml"
# a loads file whose first truck's steer axle weighs 15 kN (its load moved to the next axle,
# the gross weights unchanged, so the factor stays plausible): no heavy-vehicle term explains
# those axles, its fit leaves far more scatter than the passes' own dynamics
python3 - "$tmp/loads.yaml" >"$tmp/shifted_loads.yaml" <<'PY'
import re, sys
t = open(sys.argv[1]).read()
def move(m):
    v = [float(x) for x in m.group(1).split(",")]
    v[1] += v[0] - 15
    v[0] = 15
    return "axle_loads_kn: [" + ", ".join("%.4f" % x for x in v) + "]"
print(re.sub(r"axle_loads_kn: \[([^\]]*)\]", move, t, count=1))
PY
expect_rc 1 "heavy-vehicle fit leaves [0-9.]+ kN of scatter" \
	"$cal" reference "$tmp/ref.wcap" --config "$tmp/wimd.yaml" --loads "$tmp/shifted_loads.yaml"
expect_rc 1 "only [0-9]+ reference passes" \
	"$cal" reference "$tmp/ref.wcap" --config "$tmp/wimd.yaml" --loads "$tmp/loads.yaml" --min-passes 200
grep -q "calibration:" "$tmp/site.yaml" && fail "a refused calibration was written"

"$cal" reference "$tmp/ref.wcap" --config "$tmp/wimd.yaml" --loads "$tmp/loads.yaml" \
	--speeds "$tmp/ref.truth.jsonl" >"$tmp/ref.out"
cat "$tmp/ref.out"
grep -q "all axles: before" "$tmp/ref.out" || fail "no residual table"
python3 - "$tmp/site.yaml" <<'PY' || fail "site file after calibration"
import re, sys
site = open(sys.argv[1]).read()
lanes = re.split(r"\n  - lane: ", site)[1:]
assert len(lanes) == 2
for text in lanes:
    assert "modes:" in text, "the joint's modes were not kept"
    cal = text[text.index("calibration:"):]
    factors = [float(x) for x in re.findall(r"factor: ([0-9.e+-]+)", cal)]
    assert factors and all(0.9 <= f <= 1.2 for f in factors), factors
    sf = float(re.search(r"speed_factor: ([0-9.e+-]+)", cal).group(1))
    assert 0.97 < sf < 1.03, sf
    # the fitted centroid's factor, from the passes at 55-100 km/h: within a few tenths of 1
    lf = float(re.search(r"level_factor: ([0-9.e+-]+)", cal).group(1))
    assert 0.99 < lf < 1.01 and lf != 1.0, lf
    rr = float(re.search(r"residual_rel: ([0-9.e+-]+)", cal).group(1))
    assert 0 < rr < 0.10, rr
    # the heavy-vehicle term: the joint costs a heavy axle some kN at motorway speed
    # (the trucks at two loads: the factor's slope over speed where the F-test keeps it)
    h = re.search(r"heavy_offset: \{factor: ([0-9.e+-]+), factor_per_kmh: ([0-9.e+-]+), kn_per_kmh: ([0-9.e+-]+), kn_per_kmh2: ([0-9.e+-]+)\}", cal)
    assert h, cal
    f, f1, c1, c2 = (float(x) for x in h.groups())
    assert 0.95 < f < 1.02, f
    assert 0.9 < f + 100 * f1 < 1.02, (f, f1)
    assert 2 < c1 * 100 + c2 * 1e4 < 12, (c1, c2)
PY
grep -q "heavy vehicles (TLS" "$tmp/ref.out" || fail "no heavy-vehicle fit printed"
[ "$(grep -cE "centroid factor [0-9.]+ \(the fitted load centroid's speed, from 55 km/h, [0-9]+ passes\)" "$tmp/ref.out")" -eq 2 ] ||
	fail "the centroid factor was not fitted on both lanes: $(grep 'centroid factor' "$tmp/ref.out")"
# the trucks at two loads are recognised on both lanes: the factor's slope is tried (the F-test
# decides; it is printed with its p either way)
[ "$(grep -cE 'heavy factor over speed: (fitted|not supported).*F-test p' "$tmp/ref.out")" -eq 2 ] ||
	fail "the factor's slope was not tried with the trucks at two loads: $(grep 'heavy factor' "$tmp/ref.out")"
# --no-heavy: the factor alone
"$cal" reference "$tmp/ref.wcap" --config "$tmp/wimd.yaml" --loads "$tmp/loads.yaml" \
	--speeds "$tmp/ref.truth.jsonl" --no-heavy -o "$tmp/site_noheavy.yaml" >"$tmp/ref_noheavy.out"
grep -q "heavy_offset" "$tmp/site_noheavy.yaml" && fail "--no-heavy wrote a heavy-vehicle term"
grep -q "no heavy-vehicle term" "$tmp/ref_noheavy.out" || fail "--no-heavy: $(cat "$tmp/ref_noheavy.out")"
[ "$(grep -c 'tool: "wim-calibrate' "$tmp/site.yaml")" -eq 2 ] || fail "history: $(cat "$tmp/site.yaml")"

# wim-process reads the calibration through site_file: gross weights right on average
"$proc" "$tmp/ref.wcap" --config "$tmp/wimd.yaml" -o "$tmp/ref.records.jsonl"
python3 - "$tmp/ref.records.jsonl" "$tmp/ref.truth.jsonl" <<'PY' || fail "calibrated gross weights"
import json, statistics, sys
recs = [json.loads(l) for l in open(sys.argv[1])]
truth = [json.loads(l) for l in open(sys.argv[2])]
err = []
for r in recs:
    assert r["calibration_id"].endswith("-ref"), r["calibration_id"]
    t = min(truth, key=lambda t: abs(t["t_ns"] - r["t_ns"]))
    assert abs(t["t_ns"] - r["t_ns"]) < 5e8
    err.append(r["gvw_kn"] / t["gvw_kn"] - 1)
assert len(err) == len(truth) == 320, (len(err), len(truth))
mean = statistics.mean(err)
print("calibrated gross error on the reference runs: mean %+.2f %%, sd %.2f %% (%d passes)"
      % (100 * mean, 100 * statistics.stdev(err), len(err)))
assert abs(mean) < 0.01, mean
PY

# a broken site file is an error at its file:line:column, for wim-process as for wimd
sed 's/^      factor: .*/      factor: 9/' "$tmp/site.yaml" >"$tmp/site_bad.yaml"
sed 's/site_file: site.yaml/site_file: site_bad.yaml/' "$tmp/wimd.yaml" >"$tmp/wimd_bad.yaml"
expect_rc 1 "site_bad.yaml:[0-9]+:[0-9]+: 'factor'" "$proc" "$tmp/ref.wcap" --config "$tmp/wimd_bad.yaml"

# the steer-axle report over the records: the reference semi-trailer's own steer load as target
"$cal" steer "$tmp/ref.records.jsonl" --target-kn 55.06 >"$tmp/steer.out"
cat "$tmp/steer.out"
python3 - "$tmp/steer.out" <<'PY' || fail "steer report"
import re, sys
t = open(sys.argv[1]).read()
now = [float(x) for x in re.findall(r"factor now ([0-9.]+)", t)]
assert len(now) == 2 and all(abs(f - 1) < 0.03 for f in now), now
PY
expect_rc 1 "not.jsonl" "$cal" steer "$tmp/not.jsonl"
echo "PASS"
