# common.sh: what the shell integration tests share, sourced after they set tmp (their own
# temporary directory): fail MESSAGE, and expect_rc RC PATTERN COMMAND... (the command's exit
# code, and PATTERN, an extended regular expression, in its standard error).
fail() { echo "FAIL: $*" >&2; exit 1; }

expect_rc() {
	local want=$1 pattern=$2
	shift 2
	set +e
	"$@" >"$tmp/out" 2>"$tmp/err"
	local rc=$?
	set -e
	[ $rc -eq "$want" ] || fail "'$*' exited $rc, want $want: $(cat "$tmp/err")"
	grep -Eq "$pattern" "$tmp/err" || fail "'$*': no '$pattern' in: $(cat "$tmp/err")"
}
