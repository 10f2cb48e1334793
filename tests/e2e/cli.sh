#!/usr/bin/env bash
# The command line: --help everywhere (the exit statuses once), `check` on the project's own case and on broken input; on the
# report's Listing 4 too when ../shared (not part of the repository) is there.
source "$(dirname "$0")/lib.sh"
LISTINGS="${POVSTREAM_SHARED_DIR:-$HERE/../../../shared}/seed/listings"
# Every subcommand's help ends with the exit statuses, once (CLI11 copies the app's footer into each
# subcommand made after it is set).
for sub in "" serve render movie df3 check cells mesh keygen; do
  "$BIN/povstream" $sub --help > "$WORK/help.txt" || fail "povstream $sub --help failed"
  [[ -s "$WORK/help.txt" ]] || fail "povstream $sub --help printed nothing"
  n=$(grep -c "^Exit status (every subcommand)" "$WORK/help.txt" || true)
  [[ $n == 1 ]] || fail "povstream $sub --help has the exit statuses $n times"
done
"$BIN/lbm-mini" --help > /dev/null || fail "lbm-mini --help failed"

check_slice() {  # check_slice FILE: the velocity slice at z = 25 of a 50^3 domain, as `check` resolves it
  "$BIN/povstream" check "$1" --domain 50,50,50 > "$WORK/check.txt" || fail "check of $1 failed"
  cat "$WORK/check.txt"
  grep -q "<1,1,25> to <50,50,25>" "$WORK/check.txt" || fail "check of $1 does not show the resolved cell box"
  grep -qi "FIELD_VELOCITY" "$WORK/check.txt" || fail "check of $1 does not show the field"
}
check_slice "$HERE/cases/velocity-slice.prm"
if [[ -d "$LISTINGS" ]]; then
  check_slice "$LISTINGS/listing04-densfield-velocity.prm"
else
  echo "skipped: the report's Listing 4 ($LISTINGS is not there; it is not part of the repository)"
fi

# The domain from the solver's own block.
printf 'lbm { domain <30,20,10>; }\npovray { DensField { x L 0..%sdomainX%s; field FIELD_DENS; } }\n' "'" "'" > "$WORK/dom.prm"
"$BIN/povstream" check "$WORK/dom.prm" > "$WORK/dom.txt" || fail "check with the solver's domain failed"
grep -q "<1,1,1> to <30,20,10>" "$WORK/dom.txt" || { cat "$WORK/dom.txt"; fail "the solver's domain was not used"; }

# waLBerla's DomainSetup gives the domain; --dx (a solver's physical cell size) divides values without L.
printf 'DomainSetup { blocks <2,2,1>; cellsPerBlock <10,8,6>; }\npovray { DensField { x 0.001..0.002; field FIELD_DENS; } }\n' > "$WORK/wb.prm"
"$BIN/povstream" check "$WORK/wb.prm" --dx 0.0001 > "$WORK/wb.txt" || { cat "$WORK/wb.txt"; fail "check of a waLBerla file failed"; }
grep -q "20 x 16 x 6 cells, dx 0.0001" "$WORK/wb.txt" && grep -q "<10,1,1> to <20,16,6>" "$WORK/wb.txt" ||
  { cat "$WORK/wb.txt"; fail "check did not take the domain from DomainSetup or the cell size from --dx"; }

# Broken input: exit 2, file:line:column and the cause.
printf 'povray {\n  spacing 10;\n  DensField { x L 0..5; precision 3; field FIELD_DENS; }\n}\n' > "$WORK/broken.prm"
set +e
"$BIN/povstream" check "$WORK/broken.prm" --domain 10,10,10 > /dev/null 2> "$WORK/err.txt"
rc=$?
set -e
[[ $rc == 2 ]] || fail "check of a broken file exited with $rc, expected 2"
cat "$WORK/err.txt"
grep -q "broken.prm:3:" "$WORK/err.txt" || fail "the error does not name file and line"
grep -qi "precision" "$WORK/err.txt" || fail "the error does not name the cause"
echo "PASS"
