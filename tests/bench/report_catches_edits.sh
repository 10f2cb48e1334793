#!/usr/bin/env bash
# The report's checks must fail on the edits they exist to catch: a figure changed by hand inside a doc's
# generated block, a changed docs/REPORT.md, and a measured figure typed outside any block. Each edit is made
# to a copy of the docs (report.py --root), never to the checkout.
#   report_catches_edits.sh PYTHON REPO
set -euo pipefail
source "$(dirname "$0")/report_lib.sh"
report_setup report_catches_edits "$@"

fresh() {
  rm -rf "$work/root" && mkdir -p "$work/root/clients/walberla"
  cp "$repo/README.md" "$work/root/"
  cp -r "$repo/docs" "$work/root/docs"
  [[ -f $repo/clients/walberla/README.md ]] && cp "$repo/clients/walberla/README.md" "$work/root/clients/walberla/"
  return 0
}
expect_failure() {  # what, subcommand, a string the complaint must contain
  local what=$1 cmd=$2 needle=$3
  if "$py" "$report" --root "$work/root" "$cmd" > "$work/out" 2>&1; then
    cat "$work/out" >&2; fail "$cmd passed after $what"
  fi
  grep -qF -- "$needle" "$work/out" || { cat "$work/out" >&2; fail "$cmd failed after $what but did not name $needle"; }
  echo "ok: $cmd catches $what"
}

fresh
"$py" "$report" --root "$work/root" check > /dev/null || fail "the unedited copy does not pass check"
"$py" "$report" --root "$work/root" lint > /dev/null 2>&1 || fail "the unedited copy does not pass lint"

# 1. A digit inside the first generated block of a doc other than REPORT.md.
doc=$(grep -l -- "<!-- report:" "$work/root/README.md" "$work/root"/docs/*.md | grep -v REPORT.md | head -1 || true)
[[ -n $doc ]] || fail "no doc has a generated block"
"$py" - "$doc" <<'PY'
import re, sys
p = sys.argv[1]; s = open(p).read()
m = re.search(r"<!-- report:([a-z0-9_]+)\.([a-z0-9_]+) -->\n(.*?)<!-- /report:", s, re.S)
body = m[3]
d = re.search(r"\d", body)
if not d:
    sys.exit(f"{p}: the first generated block has no digit to edit")
i = m.start(3) + d.start()
s = s[:i] + ("7" if s[i] != "7" else "3") + s[i + 1:]
open(p, "w").write(s)
PY
expect_failure "a figure edited in $(basename "$doc")'s generated block" check "$(basename "$doc")"

# 2. A figure edited in docs/REPORT.md.
fresh
sed -i '0,/[0-9]\.[0-9]/s//9.9/' "$work/root/docs/REPORT.md"
expect_failure "a figure edited in docs/REPORT.md" check "docs/REPORT.md differs"

# 3. A block whose measure gives no such key.
fresh
printf '\n<!-- report:quantize.no_such_key -->\n1.0\n<!-- /report:quantize.no_such_key -->\n' >> "$work/root/docs/SCENE.md"
expect_failure "a block no result gives" check "quantize.no_such_key"

# 4. A measured figure typed by hand outside any block.
fresh
printf '\nA frame costs 7.5 ms, 1.36× a memcpy.\n' >> "$work/root/docs/SCENE.md"
expect_failure "a hand-typed figure" lint "'7.5 ms'"
