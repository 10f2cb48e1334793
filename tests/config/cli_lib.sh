# Helpers of the command-line tests in this folder (sourced): a scratch directory removed on exit, and
# `expect CODE PATTERN COMMAND...`, which runs COMMAND and checks its exit status and that its output
# (stdout and stderr together) matches the extended regular expression PATTERN. A failed expectation is
# reported and the script goes on, so one run lists every failure; `finish` sets the exit status.
set -euo pipefail
WORK="$(mktemp -d "${TMPDIR:-/tmp}/povstream-config-cli.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
FAILURES=0
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
failed() {
  echo "FAIL: $*" >&2
  FAILURES=$((FAILURES + 1))
}
finish() {
  if ((FAILURES > 0)); then
    echo "$FAILURES expectation(s) failed" >&2
    exit 1
  fi
  echo PASS
}
expect() {
  local code="$1" pattern="$2"
  shift 2
  local rc=0
  "$@" > "$WORK/out.txt" 2>&1 || rc=$?
  if [[ $rc != "$code" ]]; then
    head -c 2000 "$WORK/out.txt" >&2
    failed "'$*' exited with $rc, expected $code"
  elif ! grep -Eq -- "$pattern" "$WORK/out.txt"; then
    head -c 2000 "$WORK/out.txt" >&2
    failed "'$*': no match for: $pattern"
  fi
}
# `repeat N TEXT`: TEXT N times, without a trailing newline.
repeat() {
  local i
  for ((i = 0; i < $1; ++i)); do printf '%s' "$2"; done
}
