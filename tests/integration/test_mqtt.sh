#!/usr/bin/env bash
# test_mqtt.sh: the MQTT publisher end to end against a real mosquitto on 127.0.0.1 (a free
# port, a configuration of our own): payloads and QoS 1 on the right topics, the retained
# status and the will, username/password, the broker absent at start, the broker killed and
# restarted mid-stream (unacknowledged records republished, none lost), and a memory bound
# smaller than the backlog (records pushed out come back through the refill hook).
# Usage: test_mqtt.sh MQTT_PUB MOSQUITTO
set -euo pipefail
pub=$1
mosquitto=$2
work=$(mktemp -d)
pids=()
broker_pid=
cleanup() {
	for p in "${pids[@]}"; do kill -CONT "$p" 2>/dev/null || true; kill "$p" 2>/dev/null || true; done
	for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
	rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 1' TERM INT
fail() {
	echo "FAIL: $*" >&2
	for f in "$work"/*.err; do [ -s "$f" ] && { echo "--- $f" >&2; tail -n 15 "$f" >&2; }; done
	exit 1
}
free_port() {
	python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}
# wait_for SECONDS COMMAND...: poll until the command succeeds
wait_for() {
	local t=$1
	shift
	for _ in $(seq $((t * 10))); do "$@" && return 0; sleep 0.1; done
	return 1
}
lines() { [ -f "$1" ] && wc -l <"$1" || echo 0; }
has_lines() { [ "$(lines "$1")" -ge "$2" ]; }

# broker CONF: start mosquitto, wait until it accepts connections
broker() {
	"$mosquitto" -c "$1" >>"$work/broker.err" 2>&1 &
	broker_pid=$!
	pids+=("$broker_pid")
	wait_for 5 mosquitto_pub -h 127.0.0.1 -p "$port" "${auth[@]}" -t probe/up -m x 2>/dev/null ||
		fail "broker did not start"
}
kill_broker() {
	kill -9 "$broker_pid"
	wait "$broker_pid" 2>/dev/null || true
}
# subscribe OUT [FORMAT]: mosquitto_sub on wim/#, returns once it provably receives
subscribe() {
	local out=$1
	shift
	mosquitto_sub -h 127.0.0.1 -p "$port" "${auth[@]}" -q 1 -t 'wim/#' "$@" >"$out" 2>>"$work/sub.err" &
	sub_pid=$!
	pids+=("$sub_pid")
	for _ in $(seq 50); do
		mosquitto_pub -h 127.0.0.1 -p "$port" "${auth[@]}" -t wim/probe -m probe 2>/dev/null || true
		grep -q probe "$out" 2>/dev/null && return 0
		sleep 0.1
	done
	fail "subscriber not receiving"
}
# record ids received on vehicle topics (from mosquitto_sub -v output files)
received_ids() {
	cat "$@" | grep -o '^wim/TEST/[0-9]*/vehicle {"schema_version":1,"record_id":"[^"]*"' | sed 's/.*"record_id":"//; s/"$//'
}
retained_status() {
	mosquitto_sub -h 127.0.0.1 -p "$port" "${auth[@]}" -t wim/TEST/status -C 1 -W 3 2>/dev/null
}

conf="$work/mosquitto.conf"
write_conf() {
	printf 'listener %s 127.0.0.1\nallow_anonymous true\npersistence false\n' "$port" >"$conf"
}
auth=()

# --- 1. payloads, topics and QoS; retained status; the will on SIGKILL; clean stop
port=$(free_port)
write_conf
broker "$conf"
subscribe "$work/sub1.out" -v
mosquitto_sub -h 127.0.0.1 -p "$port" -q 1 -t 'wim/+/+/vehicle' -F '%q %r %t' >"$work/qos.out" 2>>"$work/sub.err" &
pids+=($!)
sleep 0.3
"$pub" --port "$port" --count 8 --hold --expect "$work/exp1" --acked "$work/acked1" 2>"$work/pub1.err" &
pub_pid=$!
pids+=("$pub_pid")
wait_for 10 has_lines "$work/acked1" 8 || fail "8 records not acknowledged"
wait_for 5 has_lines "$work/qos.out" 8 || fail "QoS subscriber got $(lines "$work/qos.out") of 8"
grep '/vehicle ' "$work/sub1.out" | sort >"$work/got1"
sort "$work/exp1" >"$work/exp1.sorted"
cmp -s "$work/got1" "$work/exp1.sorted" || { diff "$work/exp1.sorted" "$work/got1" | head >&2; fail "payloads differ"; }
if grep -qv '^1 0 wim/TEST/[12]/vehicle$' "$work/qos.out"; then fail "QoS/retain/topic: $(sort -u "$work/qos.out")"; fi
# the status is refreshed every status interval (1 s here): wait for one with the counters
status_online_8() {
	case $(retained_status) in *'"state":"online"'*'"mqtt":{"published":8,'*'"acknowledged":8,"pending":0,'*) return 0 ;; esac
	return 1
}
wait_for 5 status_online_8 || fail "retained status: $(retained_status)"
kill -9 "$pub_pid"
wait "$pub_pid" 2>/dev/null || true
wait_for 5 sh -c "mosquitto_sub -h 127.0.0.1 -p $port -t wim/TEST/status -C 1 -W 2 | grep -q '\"state\":\"offline\"'" ||
	fail "no retained offline will after SIGKILL: $(retained_status)"
echo "1: 8 records byte-identical on wim/TEST/<lane>/vehicle with QoS 1; retained online; will offline after SIGKILL"
"$pub" --port "$port" --count 1 --first 100 --wait-acked 10 2>"$work/pub1b.err" || fail "clean run"
status=$(retained_status)
case $status in *'"state":"offline"'*'"reason":"stopped"'*) ;; *) fail "status after a clean stop: $status" ;; esac
echo "1: clean stop leaves a retained offline status"
kill_broker

# --- 2. username and password
port=$(free_port)
printf 'wim:s3cret\n' >"$work/passwd"
mosquitto_passwd -U "$work/passwd" 2>/dev/null || fail "mosquitto_passwd"
# (run as root, mosquitto would switch to its own user, who cannot read our private directory)
printf 'listener %s 127.0.0.1\nallow_anonymous false\npassword_file %s\npersistence false\nuser %s\n' \
	"$port" "$work/passwd" "$(id -un)" >"$work/auth.conf"
auth=(-u wim -P s3cret)
broker "$work/auth.conf"
subscribe "$work/sub2.out" -v
set +e
"$pub" --port "$port" --count 3 --user wim --password wrong --wait-acked 2 2>"$work/pub2bad.err"
rc=$?
set -e
[ $rc -eq 1 ] || fail "wrong password: status $rc"
grep -q 'refused the connection' "$work/pub2bad.err" || fail "wrong password not reported"
"$pub" --port "$port" --count 3 --user wim --password s3cret --wait-acked 10 --acked "$work/acked2" \
	2>"$work/pub2.err" || fail "right password: records not acknowledged"
wait_for 5 sh -c "[ \$(grep -c '/vehicle ' '$work/sub2.out') -ge 3 ]" || fail "authenticated records not received"
echo "2: wrong password refused (counted, retried), right password: 3 records"
kill_broker
auth=()

# --- 3. broker absent at start, started later
port=$(free_port)
write_conf
"$pub" --port "$port" --count 10 --wait-acked 40 --reconnect-min 0.2 --reconnect-max 0.4 --acked "$work/acked3" \
	2>"$work/pub3.err" &
pub_pid=$!
pids+=("$pub_pid")
sleep 1.5
# hold the publisher while the broker and the subscriber come up, so that the subscriber is
# there before the first record is published
kill -STOP "$pub_pid"
broker "$conf"
subscribe "$work/sub3.out" -v
kill -CONT "$pub_pid"
wait "$pub_pid" || fail "broker came later: not all records acknowledged"
grep -q 'connect_failures=[1-9]' "$work/pub3.err" || fail "no failed attempt while the broker was absent"
wait_for 5 sh -c "[ \$(grep -c '/vehicle ' '$work/sub3.out') -ge 10 ]" || fail "records lost: $(grep -c '/vehicle ' "$work/sub3.out")"
[ "$(received_ids "$work/sub3.out" | sort -u | wc -l)" -eq 10 ] || fail "not 10 distinct records"
echo "3: broker absent at start: $(grep -o 'connect_failures=[0-9]*' "$work/pub3.err"), then all 10 records"
kill_broker

# --- 4. broker killed mid-stream (while records are in flight) and restarted
port=$(free_port)
write_conf
broker "$conf"
subscribe "$work/sub4a.out" -v
sub_a=$sub_pid
"$pub" --port "$port" --count 40 --interval-ms 40 --wait-acked 60 --reconnect-min 0.2 --reconnect-max 0.4 \
	--acked "$work/acked4" --expect "$work/exp4" 2>"$work/pub4.err" &
pub_pid=$!
pids+=("$pub_pid")
wait_for 10 has_lines "$work/acked4" 10 || fail "stream did not start"
# freeze the broker so that the next records stay unacknowledged, then kill it
kill -STOP "$broker_pid"
sleep 0.5
kill_broker
kill "$sub_a" # mosquitto_sub would reconnect on its own: the new subscriber must be provably there
wait "$sub_a" 2>/dev/null || true
sleep 0.5
kill -STOP "$pub_pid"
broker "$conf"
subscribe "$work/sub4b.out" -v
kill -CONT "$pub_pid"
wait "$pub_pid" || fail "after the restart: not all records acknowledged"
republished=$(grep -o 'republished=[0-9]*' "$work/pub4.err" | cut -d= -f2)
[ "${republished:-0}" -ge 1 ] || fail "nothing was republished: $(tail -n 1 "$work/pub4.err")"
sleep 0.5
received_ids "$work/sub4a.out" "$work/sub4b.out" | sort -u >"$work/ids4"
grep -o '"record_id":"[^"]*"' "$work/exp4" | sed 's/.*:"//; s/"$//' | sort -u >"$work/want4"
missing=$(comm -23 "$work/want4" "$work/ids4" | wc -l)
total=$(received_ids "$work/sub4a.out" "$work/sub4b.out" | wc -l)
[ "$missing" -eq 0 ] || fail "$missing record(s) lost across the broker restart"
echo "4: broker killed and restarted: $republished republished, 40 of 40 received ($((total - 40)) duplicates)"
kill_broker

# --- 5. memory bound below the backlog: pushed-out records come back through the refill hook
port=$(free_port)
write_conf
"$pub" --port "$port" --count 30 --max-pending 8 --wait-acked 40 --reconnect-min 0.2 --reconnect-max 0.4 \
	2>"$work/pub5.err" &
pub_pid=$!
pids+=("$pub_pid")
sleep 1
kill -STOP "$pub_pid"
broker "$conf"
subscribe "$work/sub5.out" -v
kill -CONT "$pub_pid"
wait "$pub_pid" || fail "refill: not all records acknowledged"
grep -q 'dropped_from_memory=22 ' "$work/pub5.err" || fail "dropped_from_memory: $(tail -n 1 "$work/pub5.err")"
sleep 0.3
[ "$(received_ids "$work/sub5.out" | sort -u | wc -l)" -eq 30 ] || fail "refill: records missing"
echo "5: 30 records through 8 slots of memory: 22 pushed out, requeued from the outbox, all received"
kill_broker

# --- 6. TLS with a CA of our own (and a client certificate), and a CA that does not match
if command -v openssl >/dev/null; then
	port=$(free_port)
	pki=$work/pki
	mkdir "$pki"
	ec=(-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes)
	openssl req -x509 "${ec[@]}" -keyout "$pki/ca.key" -out "$pki/ca.crt" -days 2 -subj /CN=wim-test-ca 2>/dev/null
	openssl req -x509 "${ec[@]}" -keyout "$pki/other.key" -out "$pki/other.crt" -days 2 -subj /CN=other-ca 2>/dev/null
	for who in server client; do
		openssl req "${ec[@]}" -keyout "$pki/$who.key" -out "$pki/$who.csr" -subj /CN=127.0.0.1 2>/dev/null
		openssl x509 -req -in "$pki/$who.csr" -CA "$pki/ca.crt" -CAkey "$pki/ca.key" -CAcreateserial \
			-out "$pki/$who.crt" -days 2 -extfile <(printf 'subjectAltName=DNS:127.0.0.1,IP:127.0.0.1\n') 2>/dev/null
	done
	printf 'listener %s 127.0.0.1\nallow_anonymous true\npersistence false\nuser %s\ncafile %s\ncertfile %s\nkeyfile %s\nrequire_certificate true\n' \
		"$port" "$(id -un)" "$pki/ca.crt" "$pki/server.crt" "$pki/server.key" >"$work/tls.conf"
	auth=(--cafile "$pki/ca.crt" --cert "$pki/client.crt" --key "$pki/client.key")
	broker "$work/tls.conf"
	subscribe "$work/sub6.out" -v
	tls=(--tls --cert "$pki/client.crt" --key "$pki/client.key")
	set +e
	"$pub" --port "$port" --count 2 "${tls[@]}" --ca "$pki/other.crt" --wait-acked 2 2>"$work/pub6bad.err"
	rc=$?
	set -e
	[ $rc -eq 1 ] || fail "TLS with the wrong CA: status $rc"
	"$pub" --port "$port" --count 4 "${tls[@]}" --ca "$pki/ca.crt" --wait-acked 10 2>"$work/pub6.err" ||
		fail "TLS: records not acknowledged"
	wait_for 5 sh -c "[ \$(grep -c '/vehicle ' '$work/sub6.out') -ge 4 ]" || fail "TLS records not received"
	echo "6: TLS: a broker certificate from another CA refused, ours accepted: 4 records"
	kill_broker
	auth=()
else
	echo "6: skipped (no openssl)"
fi
echo PASS
