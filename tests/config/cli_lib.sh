# Helpers of the command-line tests in this folder (sourced): a scratch directory removed on exit, and
# `expect CODE PATTERN COMMAND...`, which runs COMMAND and checks its exit status and that its output
# (stdout and stderr together) matches the extended regular expression PATTERN.
set -euo pipefail
WORK="$(mktemp -d "${TMPDIR:-/tmp}/povstream-config-cli.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
expect() {
  local code="$1" pattern="$2"
  shift 2
  local rc=0
  "$@" > "$WORK/out.txt" 2>&1 || rc=$?
  if [[ $rc != "$code" ]]; then
    head -c 2000 "$WORK/out.txt" >&2
    fail "'$*' exited with $rc, expected $code"
  fi
  grep -Eq -- "$pattern" "$WORK/out.txt" || { head -c 2000 "$WORK/out.txt" >&2; fail "'$*': no match for: $pattern"; }
}
# `repeat N TEXT`: TEXT N times, without a trailing newline.
repeat() {
  local i
  for ((i = 0; i < $1; ++i)); do printf '%s' "$2"; done
}
