#!/usr/bin/env bash
# `povstream check` on the defects it had and on the project's fixtures: hostile input is an error with
# its place (exit 2), never a crash; what it assumed or did not check is printed.
#   check_cli.sh POVSTREAM FIXTURES_DIR
source "$(dirname "$0")/cli_lib.sh"
POVSTREAM="$1"
FIXTURES="$2"
cd "$WORK"

# Nesting: 20 000 blocks and 50 000 parentheses crashed with SIGSEGV.
{ printf 'povray {\n'; repeat 20000 'a {'; repeat 20000 '}'; printf '\n}\n'; } > nest.prm
expect 2 "^nest.prm:2:766: block 'a' is nested too deeply: more than 256 blocks" "$POVSTREAM" check nest.prm --domain 10,10,10
{ printf 'povray {\n spacing '; repeat 50000 '('; printf 1; repeat 50000 ')'; printf ';\n}\n'; } > paren.prm
expect 2 "^paren.prm:2:266: .*more than 256 parentheses" "$POVSTREAM" check paren.prm --domain 10,10,10

# A NUL byte was read as the end of the file.
printf 'povray {\n spacing 10;\0\n}\n' > nul.prm
expect 2 "^nul.prm:2:13: NUL byte \(0x00\)" "$POVSTREAM" check nul.prm --domain 10,10,10

# A leading byte order mark is accepted; elsewhere its first byte is named.
printf '\xEF\xBB\xBFpovray {\n spacing 10;\n}\n' > bom.prm
expect 0 "spacing +10 \(every 10 time steps\)" "$POVSTREAM" check bom.prm --domain 10,10,10
printf 'povray {\n\xEF\xBB\xBF spacing 10;\n}\n' > bom2.prm
expect 2 "^bom2.prm:2:1: expected a name or '\}', found byte 0xEF$" "$POVSTREAM" check bom2.prm --domain 10,10,10

# A 200 000-digit number is abbreviated, not echoed.
{ printf 'povray {\n spacing '; head -c 200000 /dev/zero | tr '\0' 9; printf ';\n}\n'; } > big.prm
expect 2 "^big.prm:2:10: in 'spacing': number out of range: 9{32}…\(200000 characters\)$" "$POVSTREAM" check big.prm --domain 10,10,10
[[ $(wc -c < out.txt) -lt 200 ]] || failed "the message about the long number is $(wc -c < out.txt) bytes"

# A reversed range is named as such.
printf 'povray {\n DensField { x L 5..2; field FIELD_DENS; }\n}\n' > rev.prm
expect 2 "^rev.prm:2:16: DensField range x 5..2 is reversed" "$POVSTREAM" check rev.prm --domain 10,10,10

# A resource file that does not exist.
printf 'povray {\n resource { file /nonexistent/thing.inc; }\n}\n' > res.prm
expect 2 "^res.prm:2:2: resource file '/nonexistent/thing.inc' not found" "$POVSTREAM" check res.prm --domain 10,10,10
# ... while one beside the parameter file is found from any working directory.
expect 0 "found: $FIXTURES/Densities.dat" "$POVSTREAM" check "$FIXTURES/densfield-velocity.prm"

# A DensField without z: the full extent, said so.
expect 0 "not given +z: the full extent of the domain is used" "$POVSTREAM" check "$FIXTURES/densfield-density.prm" --domain 50,50,50

# --domain other than the file's own domain is a warning naming both.
expect 0 "densfield-velocity.prm:4:11: warning: --domain 50,50,50 overrides the file's domain <60,40,30>" \
  "$POVSTREAM" check "$FIXTURES/densfield-velocity.prm" --domain 50,50,50

# The freesurface block (Listing 12) is checked and listed; a bad iso level is an error at its place.
expect 0 "mode +mesh: one welded triangle mesh where the fill level crosses 0.5" \
  "$POVSTREAM" check --domain 64,64,64 "$FIXTURES/listing12-freesurface.prm"
printf 'povray { }\nfreesurface {\n  smoothsurface 2;\n}\n' > fs.prm
expect 2 "^fs.prm:3:17: in 'smoothsurface': expected a fill level strictly between 0 and 1" \
  "$POVSTREAM" check fs.prm --domain 10,10,10

# The solver's block is not checked here, and the summary says which command checks it.
printf 'lbm { domain <10,10,10>; tua 0.8; }\npovray { spacing 2; }\n' > lbm.prm
expect 0 "block \`lbm\` at lbm.prm:1:1: not checked by povstream check \(the solver's own block; \`lbm-mini --check lbm.prm\` checks it\)" \
  "$POVSTREAM" check lbm.prm

# Exit codes: unreadable file and bad --domain are 2, like every configuration or usage error.
expect 2 "^missing.prm: cannot read file: No such file or directory$" "$POVSTREAM" check missing.prm --domain 10,10,10
mkdir adir
expect 2 "^adir: cannot read file: is a directory$" "$POVSTREAM" check adir --domain 10,10,10
expect 2 "^povstream check: error: --domain: " "$POVSTREAM" check bom.prm --domain 1,2
printf 'povray { }\n' > nodomain.prm
expect 2 "no domain size" "$POVSTREAM" check nodomain.prm

# Every fixture is valid.
for f in "$FIXTURES"/*.prm; do
  expect 0 "^povray configuration of " "$POVSTREAM" check "$f" --domain 60,40,30
done
finish
