#!/usr/bin/env bash
# test_response.sh: a lane segment's response identified as a site engineer would do it, from
# an instrumented hammer's hits: a hammer campaign on the rig (wim-sim hits with its hammer log)
# -> wim-calibrate response, through the pipeline's events without axles -> a response file
# whose modes include the rig joint's main ones and whose misfit over the hits is the load
# cells' noise; that model, deconvolved over the fast axles of seeded class B traffic (the
# product's wim_deconv in joint_model_fit --response), puts the load centroid's speed within
# 1 % of the exact centroid's for most of them (an accuracy regression: 55 of 61 with the
# tyres' places from the truth, 52 with the axle's place from the bars and the track by the
# misfit, on 2026-12-25); and through wim-process with the configuration's response_file the
# vehicles above 90 km/h on 300 s of class B traffic (30 of them) are within 1 % of their speed
# for 85 % or more (96.7 % when written), 30 points above the same without it (uncalibrated,
# 23.3 %); the lanes' health counts those axles and shows the response fitting them far worse
# once the joint has stiffened; bad input exits 1 with a message, usage errors 2.
# Usage: test_response.sh WIM_SIM WIM_CALIBRATE JOINT_MODEL_FIT WIM_PROCESS SOURCE_ROOT
set -euo pipefail
sim=$1
cal=$2
jmf=$3
proc=$4
src=$5
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/common.sh" # fail, expect_rc

cfg=$src/config/bench.yaml
"$sim" hits "$src/config/scenarios/hammer.yaml" --duration 450 -o "$tmp/hammer.wcap"
[ -s "$tmp/hammer.hammer.jsonl" ] || fail "no hammer log beside the capture"
n_hits=$(wc -l <"$tmp/hammer.hammer.jsonl")
[ "$n_hits" -ge 60 ] || fail "$n_hits hits in the log"

# usage and bad input
expect_rc 2 usage "$cal" response "$tmp/hammer.wcap" --config "$cfg" -o "$tmp/r.jsonl"
expect_rc 2 usage "$cal" response "$tmp/hammer.wcap" --config "$cfg" --hammer "$tmp/hammer.hammer.jsonl" \
	-o "$tmp/r.jsonl" --order 60 --rows 50
expect_rc 2 usage "$sim" traffic --hammer "$tmp/x.jsonl" -o "$tmp/x.wcap"
printf '{"schema":"wim-hammer/1","t_ns":1,"lane":1,"lamella":9,"y_m":1,"force_kn":20,"duration_ms":0.5}\n' \
	>"$tmp/bad.jsonl"
expect_rc 1 "bad.jsonl:1:.*implausible hit" "$cal" response "$tmp/hammer.wcap" --config "$cfg" \
	--hammer "$tmp/bad.jsonl" -o "$tmp/r.jsonl"
head -c 50 "$tmp/hammer.hammer.jsonl" >"$tmp/cut.jsonl"
expect_rc 1 "cut.jsonl:1:" "$cal" response "$tmp/hammer.wcap" --config "$cfg" --hammer "$tmp/cut.jsonl" \
	-o "$tmp/r.jsonl"
head -3 "$tmp/hammer.hammer.jsonl" >"$tmp/few.jsonl"
expect_rc 1 "usable hits, at least 15 needed" "$cal" response "$tmp/hammer.wcap" --config "$cfg" \
	--hammer "$tmp/few.jsonl" -o "$tmp/r.jsonl"
[ ! -e "$tmp/r.jsonl" ] || fail "a failed identification left a response file"

# the identification
"$cal" response "$tmp/hammer.wcap" --config "$cfg" --hammer "$tmp/hammer.hammer.jsonl" \
	-o "$tmp/response.jsonl" >"$tmp/resp.out"
cat "$tmp/resp.out"
[ "$(wc -l <"$tmp/response.jsonl")" -eq 2 ] || fail "not one line per lane"
"$sim" modes --joint >"$tmp/rig_modes.out"
python3 - "$tmp/response.jsonl" "$tmp/rig_modes.out" <<'PY' || fail "identified response"
import json, re, sys
rig = [float(l.split()[1]) for l in open(sys.argv[2]) if re.match(r"\s+\d+\s+\d", l)]
for line in open(sys.argv[1]):
    r = json.loads(line)
    assert r["schema"] == "wim-response/1", r["schema"]
    assert r["n_bearings"] == 6 and r["n_lamellae"] == 3, r
    f = [m["f_hz"] for m in r["modes"]]
    # the rig joint's modes that stand apart from others are found within 0.2 %, the bar hub
    # modes (three within 1 %, 645-651 Hz) as one within 1 % of them
    for want, tol in ((98.2, 0.002), (109.0, 0.002), (129.9, 0.002), (138.6, 0.002), (157.6, 0.002),
                      (277.3, 0.002), (646.1, 0.01)):
        near = min(rig, key=lambda x: abs(x - want))
        got = min(f, key=lambda x: abs(x - near))
        assert abs(got / near - 1) < tol, (r["lane"], near, got)
    # the model explains the hits down to the load cells' noise
    assert r["residual_rel"] < 0.08, r["residual_rel"]
    assert r["n_hits"] >= 30, r["n_hits"]
    print("lane %d: %d modes, %d hits, misfit %.2f %%" % (r["lane"], len(f), r["n_hits"], 100 * r["residual_rel"]))
PY
grep -Eq "misfit over the hits' signal [0-9.]+ % \(rms; the load cells' idle noise over it" "$tmp/resp.out" ||
	fail "no misfit report"

# the identified model inverted over seeded traffic's fast axles: with the tyres' places from
# the truth, and with nothing of it (the axle's place from the bars, the track by the misfit)
check_deconv() { # check_deconv MIN_SHARE ARGS...
	local share=$1
	shift
	"$jmf" "$src/config/scenarios/bench-class-b.yaml" 150 --wiener 0.1 35 --wiener-len 2048 \
		--response "$tmp/response.jsonl" "$@" >"$tmp/deconv.out"
	cat "$tmp/deconv.out"
	python3 - "$tmp/deconv.out" "$share" <<'PY' || fail "deconvolution accuracy ($*)"
import re, sys
tot = ok = 0
for m in re.finditer(r"(\d+) of (\d+) axles above 90 km/h with both passages, (\d+) within 1 %", open(sys.argv[1]).read()):
    tot += int(m.group(2))
    ok += int(m.group(3))
assert tot >= 55, tot
assert ok >= float(sys.argv[2]) * tot, (ok, tot)
print("fast axles within 1 %% of the exact centroid's speed: %d of %d" % (ok, tot))
PY
}
check_deconv 0.82
check_deconv 0.75 --inv-places 3 --bars-place

# the correction stage with the response (the configuration's response_file): the vehicles
# above 90 km/h take the deconvolved centroid's speed
"$sim" traffic "$src/config/scenarios/bench-class-b.yaml" --duration 300 -o "$tmp/b.wcap" -t "$tmp/b.truth.jsonl"
{ cat "$cfg"; echo "response_file: $tmp/response.jsonl"; } >"$tmp/resp.yaml"
"$proc" "$tmp/b.wcap" --config "$tmp/resp.yaml" -o "$tmp/b-resp.jsonl" --quiet
"$proc" "$tmp/b.wcap" --config "$cfg" -o "$tmp/b-plain.jsonl" --quiet
python3 "$src/tests/bench/speed_errors.py" --min-kmh 90 "$tmp/b.truth.jsonl" "$tmp/b-resp.jsonl" >"$tmp/se-resp.txt"
python3 "$src/tests/bench/speed_errors.py" --min-kmh 90 "$tmp/b.truth.jsonl" "$tmp/b-plain.jsonl" >"$tmp/se-plain.txt"
within() { awk '$1 == "all" { sub("%", "", $5); print $5 }' "$1"; }
w_resp=$(within "$tmp/se-resp.txt")
w_plain=$(within "$tmp/se-plain.txt")
echo "vehicles above 90 km/h within 1 %: $w_resp % with the response, $w_plain % without"
awk -v a="$w_resp" -v b="$w_plain" 'BEGIN { exit !(a >= 85 && a > b + 30) }' ||
	fail "with the response $w_resp %, without $w_plain %"
# the lane's health: the fast axles' speed from the response, and how well it fits them; the
# same traffic over a joint whose elastomer mounts have stiffened by 4 % since the campaign
# (the rig's mount stiffnesses in the scenario's joint key) fits more than five times worse
# (about 25 times when written, and 43 % of the vehicles within 1 % instead of 97 %)
sed "s|^vehicle_dir: .*|vehicle_dir: $src/config/vehicles|" "$src/config/scenarios/bench-class-b.yaml" >"$tmp/stiff.yaml"
echo "joint: {mount_lb_k_n_m: 6.24e7, mount_bb_k_n_m: 2.86e8, mount_br_k_n_m: 2.86e8}" >>"$tmp/stiff.yaml"
"$sim" traffic "$tmp/stiff.yaml" --duration 300 -o "$tmp/stiff.wcap" -t "$tmp/stiff.truth.jsonl"
"$proc" "$tmp/b.wcap" --config "$tmp/resp.yaml" -o /dev/null --quiet --health 2>"$tmp/h-resp.txt"
"$proc" "$tmp/stiff.wcap" --config "$tmp/resp.yaml" -o /dev/null --quiet --health 2>"$tmp/h-shifted.txt"
grep "lane [12]:" "$tmp/h-resp.txt" "$tmp/h-shifted.txt"
python3 - "$tmp/h-resp.txt" "$tmp/h-shifted.txt" <<'PY' || fail "the response's fit in the lanes' health"
import re, sys
pat = r"lane (\d): .* speed from the joint's response for (\d+) axles \((\d+) refused; its misfit ([0-9.e+]+) times"
good = {m[0]: m[1:] for m in re.findall(pat, open(sys.argv[1]).read())}
shifted = {m[0]: m[1:] for m in re.findall(pat, open(sys.argv[2]).read())}
assert set(good) == {"1", "2"} and set(shifted) == {"1", "2"}, (good, shifted)
for lane, (used, refused, fit) in good.items():
    assert int(used) >= 20 and int(used) > 2 * int(refused), (lane, used, refused)
    assert float(shifted[lane][2]) > 5 * float(fit), (lane, fit, shifted[lane][2])
PY
# a lane the response does not fit, a broken line, a missing file: refused with a message
sed 's/"segment_length_m":[0-9.e+-]*/"segment_length_m":9.9/' "$tmp/response.jsonl" >"$tmp/bad-resp.jsonl"
{ cat "$cfg"; echo "response_file: $tmp/bad-resp.jsonl"; } >"$tmp/bad.yaml"
expect_rc 1 "bad-resp.jsonl.*9.900 m segment" "$proc" "$tmp/b.wcap" --config "$tmp/bad.yaml" -o "$tmp/x.jsonl"
head -c 100 "$tmp/response.jsonl" >"$tmp/cut-resp.jsonl"
{ cat "$cfg"; echo "response_file: $tmp/cut-resp.jsonl"; } >"$tmp/cut.yaml"
expect_rc 1 "cut-resp.jsonl:1:" "$proc" "$tmp/b.wcap" --config "$tmp/cut.yaml" -o "$tmp/x.jsonl"
{ cat "$cfg"; echo "response_file: $tmp/none.jsonl"; } >"$tmp/none.yaml"
expect_rc 1 "none.jsonl" "$proc" "$tmp/b.wcap" --config "$tmp/none.yaml" -o "$tmp/x.jsonl"
echo "response: ok"
