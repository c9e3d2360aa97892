#!/usr/bin/env bash
# test_wim_sim.sh: the virtual test rig's command line as a user meets it: usage errors exit 2,
# a physically invalid parameter names the parameter and file:line:column, captures convert
# to CSV and back without loss, and `stream` sends every frame over UDP to 127.0.0.1.
# Usage: test_wim_sim.sh WIM_SIM_BINARY SOURCE_ROOT
set -euo pipefail
sim=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# usage errors: exit 2 with the usage on stderr
for args in "" "frobnicate" "traffic" "traffic --duration -3 -o x" "convert a" "modes" "stream" \
	"stream --to nohost:1" "modes --vehicle car --joint"; do
	set +e
	# shellcheck disable=SC2086
	"$sim" $args >/dev/null 2>"$tmp/err"
	rc=$?
	set -e
	[ $rc -eq 2 ] || fail "'wim-sim $args' exited $rc, want 2"
	grep -q "usage" "$tmp/err" || fail "'wim-sim $args' printed no usage"
done

# a physically invalid vehicle parameter: file:line:column and the parameter's name
sed 's/pr_s_m: [0-9.]*/pr_s_m: 0.5/' "$src/config/vehicles/truck2.yaml" >"$tmp/bad_truck.yaml"
set +e
"$sim" modes --vehicle "$tmp/bad_truck.yaml" >/dev/null 2>"$tmp/err"
rc=$?
set -e
[ $rc -eq 1 ] || fail "bad vehicle file exited $rc, want 1"
grep -Eq "bad_truck.yaml:[0-9]+:[0-9]+: .*pr_s_m" "$tmp/err" || fail "no file:line:column naming pr_s_m: $(cat "$tmp/err")"

# a scenario with a bad value: file:line:column
sed 's/sample_rate_hz: 5000/sample_rate_hz: -5/' "$src/config/scenarios/traffic.yaml" |
	sed "s|vehicle_dir: ../vehicles|vehicle_dir: $src/config/vehicles|" >"$tmp/bad.yaml"
set +e
"$sim" traffic "$tmp/bad.yaml" -o "$tmp/x.wcap" 2>"$tmp/err"
rc=$?
set -e
[ $rc -eq 1 ] || fail "bad scenario exited $rc, want 1"
grep -Eq "bad.yaml:[0-9]+:[0-9]+: 'sample_rate_hz'" "$tmp/err" || fail "scenario error: $(cat "$tmp/err")"

# a short capture, its truth, CSV and back
"$sim" traffic --duration 20 -o "$tmp/t.wcap" -t "$tmp/t.truth.jsonl"
[ -s "$tmp/t.truth.jsonl" ] || fail "no truth written"
grep -q '"schema":"wim-truth/1"' "$tmp/t.truth.jsonl" || fail "truth schema"
"$sim" convert "$tmp/t.wcap" "$tmp/a.csv"
"$sim" convert "$tmp/a.csv" "$tmp/b.wcap"
"$sim" convert "$tmp/b.wcap" "$tmp/b.csv"
cmp -s "$tmp/a.csv" "$tmp/b.csv" || fail "capture -> CSV -> capture -> CSV differs"
head -1 "$tmp/a.csv" | grep -q '^# wim-meta: {' || fail "CSV without metadata line"
sed -n 2p "$tmp/a.csv" | grep -q '^t_s,L1_B1_F,L1_B1_R' || fail "CSV header"
[ "$(wc -l <"$tmp/a.csv")" -eq $((20 * 5000 + 2)) ] || fail "CSV rows: $(wc -l <"$tmp/a.csv")"

# stream over UDP to a receiver on 127.0.0.1 that checks magic and CRC of every datagram
port_file="$tmp/port"
python3 - "$port_file" >"$tmp/recv.out" <<'PY' &
import socket, struct, sys, zlib
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
s.bind(("127.0.0.1", 0))
open(sys.argv[1], "w").write(str(s.getsockname()[1]))
s.settimeout(10)
frames = meta = bad = 0
try:
    while True:
        d, _ = s.recvfrom(70000)
        ok = len(d) >= 44 and d[:4] == b"WIMF" and struct.unpack("<I", d[-4:])[0] == zlib.crc32(d[:-4])
        if not ok:
            bad += 1
        elif d[5] == 2:
            meta += 1
        else:
            frames += 1
        s.settimeout(2)
except socket.timeout:
    pass
print(meta, frames, bad)
PY
recv=$!
for _ in $(seq 50); do [ -s "$port_file" ] && break; sleep 0.1; done
[ -s "$port_file" ] || fail "UDP receiver did not start"
"$sim" stream --duration 5 --rate 10 --to "127.0.0.1:$(cat "$port_file")" -t /dev/null 2>"$tmp/stream.err"
wait $recv
read -r meta frames bad <"$tmp/recv.out"
[ "$meta" -eq 1 ] || fail "metadata frames received: $meta"
[ "$bad" -eq 0 ] || fail "bad datagrams: $bad"
# 5 s, 2 lanes, 250 samples a frame at 5 kHz: 200 frames
[ "$frames" -eq 200 ] || fail "frames received: $frames, want 200"

# spectral --payload-points: the ends are the rig's payload range (every body's min_kg and max_kg
# in the vehicle file, drawn uniformly per passage), each table the same as --payload at it
for v in motorcycle truck_trailer; do
	mins=$(sed -n 's/.*payload: {min_kg: \([0-9.]*\), max_kg: \([0-9.]*\).*/\1/p' "$src/config/vehicles/$v.yaml" | paste -sd,)
	maxs=$(sed -n 's/.*payload: {min_kg: \([0-9.]*\), max_kg: \([0-9.]*\).*/\2/p' "$src/config/vehicles/$v.yaml" | paste -sd,)
	mids=$(paste -d' ' <(tr , '\n' <<<"$mins") <(tr , '\n' <<<"$maxs") | awk '{ print ($1 + $2) / 2 }' | paste -sd,)
	"$sim" spectral --vehicle "$v" --speeds 30,110 --payload-points 0,0.5,1 >"$tmp/pp.txt"
	i=0
	for pl in "$mins" "$mids" "$maxs"; do
		f=$(echo "0 0.5 1" | cut -d' ' -f$((i + 1)))
		kg=$(grep "^# payload $f:" "$tmp/pp.txt" | grep -o '[0-9.]* kg' | awk '{ print $1 }' | paste -sd,)
		[ "$kg" = "$pl" ] || fail "spectral $v: payload $f is '$kg' kg, want '$pl' (the vehicle file's range)"
		"$sim" spectral --vehicle "$v" --speeds 30,110 --payload "$pl" | awk '!/^#/ && $1 != "speed_kmh" { $1 = $1; print }' \
			>"$tmp/one.txt"
		awk -v f="$f" '!/^#/ && $1 != "speed_kmh" && $NF + 0 == f + 0 { NF--; print }' "$tmp/pp.txt" |
			diff - "$tmp/one.txt" >/dev/null || fail "spectral $v: the payload $f table differs from --payload $pl"
		i=$((i + 1))
	done
	# the empty end really is lighter and (relative to its static load) bounces more
	awk '!/^#/ && $1 == "110.0" && $2 == "gross" { st[$NF] = $3; rel[$NF] = $5 }
		END { exit !(st["0.000"] < st["1.000"] && rel["0.000"] > rel["1.000"]) }' "$tmp/pp.txt" ||
		fail "spectral $v: the empty gross is not lighter with a larger sigma/static"
done
# the floor's sigma is averaged over each axle's time on the joint unless --instantaneous; at
# walking pace the crossing filters the body bounce, so it is smaller
"$sim" spectral --vehicle truck2 --speeds 5 >"$tmp/win.txt"
"$sim" spectral --vehicle truck2 --speeds 5 --instantaneous >"$tmp/inst.txt"
head -1 "$tmp/win.txt" | grep -q "averaged over each axle's time on the joint" || fail "spectral: the header does not say the window"
head -1 "$tmp/inst.txt" | grep -q "(instantaneous)" || fail "spectral --instantaneous: the header does not say so"
paste "$tmp/win.txt" "$tmp/inst.txt" | awk '!/^#/ && $1 != "speed_kmh" { n++; if (!($4 < 0.8 * $(4 + NF / 2))) bad++ }
	END { exit !(n == 3 && !bad) }' || fail "spectral: the windowed sigma at 5 km/h is not below 0.8 of the instantaneous"
for args in "--payload-points 1.5" "--payload-points 0,1 --payload 0" "--payload-points 0,1 --psd x.csv"; do
	set +e
	# shellcheck disable=SC2086
	"$sim" spectral --vehicle truck2 $args >/dev/null 2>"$tmp/err"
	rc=$?
	set -e
	[ $rc -eq 2 ] || fail "'wim-sim spectral $args' exited $rc, want 2"
done

echo "ok: usage, parameter errors, CSV round trip, UDP stream ($frames frames)"
