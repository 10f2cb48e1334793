#!/usr/bin/env bash
# The load test on a small scale (2 ranks x 24 frames, the steady server) must pass, and its checker must
# catch each kind of loss or damage when it is put into what that run left behind: a frame missing from
# the manifest, a rank's counts that do not add up, a truncated df3, a value in the wrong place, a missing
# include, a CellField box lost, an include POV-Ray cannot parse, a resident set above the bound.
#   checker_test.sh BUILD_DIR
set -euo pipefail
build="${1:?usage: $0 BUILD_DIR}"
here="$(cd "$(dirname "$0")" && pwd)"
tmp="$(mktemp -d /tmp/povstream-soak-check.XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}

RANKS=2 FRAMES=24 VARIANTS=steady POVRAY_JOBS=4 KEEP=1 SOAK_OUT="$tmp/results" \
  "$here/soak.sh" "$build" > "$tmp/soak.txt" 2>&1 || {
  cat "$tmp/soak.txt"
  fail "the small soak run did not pass"
}
grep -q "^soak: PASS" "$tmp/soak.txt" || fail "no PASS line"
grep -q "| steady | 2 x 24 |" "$tmp/soak.txt" || fail "no summary row"
good="$tmp/results/steady"
[[ -f $good/out/manifest.tsv && -f $good/rss.tsv && -f $good/stats/rank-1.tsv ]] || fail "results not kept"

# damage NAME EXPECTED COMMAND...: COMMAND changes a copy of the good run (in $d); check.py must then
# exit 1 with a violation matching EXPECTED (an extended regular expression). POV-Ray runs ($jobs
# processes) only where the damage is for POV-Ray to find.
jobs=0
damage() {
  local name="$1" expected="$2"
  shift 2
  d="$tmp/$name"
  rm -rf "$d"
  cp -r "$good" "$d"
  "$@"
  local rc=0
  python3 "$here/check.py" --variant steady --dir "$d" --ranks 2 --frames 24 --wall 1 --povray-jobs "$jobs" \
    > "$d/check.out" 2>&1 || rc=$?
  [[ $rc == 1 ]] || {
    cat "$d/check.out"
    fail "$name: check.py exited $rc, expected 1"
  }
  grep -qE "VIOLATION: .*$expected" "$d/check.out" || {
    cat "$d/check.out"
    fail "$name: no violation matching '$expected'"
  }
  echo "caught: $name"
}

# The good run passes the checker alone too (the baseline of every damage below; soak.sh ran POV-Ray).
python3 "$here/check.py" --variant steady --dir "$good" --ranks 2 --frames 24 --wall 1 --povray-jobs 0 \
  > "$tmp/good.out" 2>&1 || {
  cat "$tmp/good.out"
  fail "check.py fails the good run"
}

damage manifest_line "frames sent by every rank are not written complete: \[3\]" \
  sed -i '/^3\t/d' "$tmp/manifest_line/out/manifest.tsv"
damage rank_counts "rank 1: sent 23 \+ dropped 0 != produced 24" \
  sed -i 's/^frames_sent\t24$/frames_sent\t23/' "$tmp/rank_counts/stats/rank-1.tsv"
damage df3_truncated "DensField0_5.df3: header" \
  truncate -s 100 "$tmp/df3_truncated/out/dat/DensField0_5.df3"
# Rank 1's block starts at x = 17: its corner cell <17,1,1> is the 17th byte after the header.
damage df3_value "DensField0_6.df3: values not the rank's: cell <17,1,1>" \
  python3 -c 'import sys; p = sys.argv[1]; b = bytearray(open(p, "rb").read()); b[6 + 16] ^= 0x80; open(p, "wb").write(b)' \
  "$tmp/df3_value/out/dat/DensField0_6.df3"
damage objects_missing "frame 7: missing \['Objects'\]" rm "$tmp/objects_missing/out/dat/Objects_7.inc"
damage cellfield_box "CellField0_8.inc: flag 0 says [0-9]+ boxes" \
  sed -i '0,/^box{/{/^box{/d}' "$tmp/cellfield_box/out/dat/CellField0_8.inc"
jobs=2
damage povray_parse "POV-Ray over frames [0-9]+\.\.[0-9]+: exit" \
  sed -i '1i #declare = broken' "$tmp/povray_parse/out/dat/Objects_9.inc"
jobs=0
damage rss_bound "server RSS peaked at .* above the bound" \
  bash -c "echo -e \"\$(tail -1 '$tmp/rss_bound/rss.tsv' | cut -f1)\t99999999\" >> '$tmp/rss_bound/rss.tsv'"
echo PASS
