#!/usr/bin/env bash
# accuracy.sh: the accuracy regression test (suite 'regression'): a short seeded scenario
# (accuracy.yaml) end to end, wim-sim -> wim-process (default method and the raw-peak
# baseline) -> wim-accuracy --json, with the figures asserted within margins around what they
# were when the test was written, so that an accuracy regression fails it. When the
# correction stage improves, tighten the limits below to the new figures (the test prints them).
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
"$proc" "$tmp/r.wcap" --config "$src/config/bench.yaml" -o "$tmp/r.jsonl" --quiet
"$proc" "$tmp/r.wcap" --config "$src/config/bench.yaml" --method peak -o "$tmp/r.peak.jsonl" --quiet
"$acc" --truth "$tmp/r.truth.jsonl" --records "$tmp/r.jsonl" --baseline "$tmp/r.peak.jsonl" \
	--json "$tmp/r.json" --quiet

python3 - "$tmp/r.json" <<'EOF'
import json
import sys

d = json.load(open(sys.argv[1]))
rec, base = d["results"]
fails, checks = [], 0


def check(name, value, lo=None, hi=None):
    global checks
    checks += 1
    ok = value is not None and (lo is None or value >= lo) and (hi is None or value <= hi)
    lim = " and ".join(x for x in (f">= {lo}" if lo is not None else "", f"<= {hi}" if hi is not None else "") if x)
    print(f"{'ok  ' if ok else 'FAIL'} {name:40s} {value!s:>22}   (want {lim})")
    if not ok:
        fails.append(name)


c, o = rec["counts"], rec["overall"]["q"]
# measured when written (uncalibrated, area method): 154/154 axles, 49/49 matched, 47 ok
check("passages", rec["truth_vehicles"], 45, 55)
check("axles detected (fraction)", c["axles_detected"] / c["truth_axles"], 0.99)
check("vehicles matched (fraction)", c["matched"] / rec["truth_vehicles"], 0.97)
check("assembled correctly (fraction)", c["ok"] / rec["truth_vehicles"], 0.90)
check("ghost records", c["ghosts"], None, 2)
check("heavy: TLS class right (fraction)", c["heavy_class_ok"] / c["heavy"], 0.90)
# against the instantaneous tyre force: -0.55 ± 3.57 %, p95 6.96 %, 57 % within ±2 %
check("axle vs instantaneous: n", o["axle_inst"]["n"], 100)
check("axle vs instantaneous: mean (%)", o["axle_inst"]["mean"], -1.5, 1.5)
check("axle vs instantaneous: sd (%)", o["axle_inst"]["sd"], None, 4.5)
check("axle vs instantaneous: p95 |e| (%)", o["axle_inst"]["p95_abs"], None, 9.0)
check("axle vs instantaneous: within ±2 %", o["axle_inst"]["within"], 0.50)
# gross vs the sum of instantaneous forces: -0.74 ± 2.68 %, p95 5.09 %
check("gross vs instantaneous: sd (%)", o["gross_inst"]["sd"], None, 3.5)
check("gross vs instantaneous: p95 |e| (%)", o["gross_inst"]["p95_abs"], None, 6.5)
# speed -1.43 ± 2.81 %, p95 5.47 %; spacing p95 5.70 %; offset p95 0.012 m
check("speed: p95 |e| (%)", o["speed"]["p95_abs"], None, 7.0)
check("speed: mean (%)", o["speed"]["mean"], -2.5, 0.5)
check("spacing: p95 |e| (%)", o["spacing"]["p95_abs"], None, 7.0)
check("offset: p95 |e| (m)", o["offset"]["p95_abs"], None, 0.02)
check("offset: within ±5 cm", o["offset"]["within"], 0.98)
# the raw-peak baseline stays far worse (p95 72 %): the evaluation tells them apart
check("baseline: axle vs instantaneous p95 (%)", base["overall"]["q"]["axle_inst"]["p95_abs"], 30.0)
check("baseline worse than the default (p95)",
      base["overall"]["q"]["axle_inst"]["p95_abs"] - o["axle_inst"]["p95_abs"], 20.0)
print(f"{checks - len(fails)} passed, {len(fails)} failed")
sys.exit(1 if fails else 0)
EOF
