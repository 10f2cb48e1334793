#!/usr/bin/env bash
# `lbm-mini --check FILE`: the solver's own block and the povray block validated without running and
# without MPI; 0 valid, 2 invalid.
#   lbm_check.sh LBM_MINI FIXTURES_DIR
source "$(dirname "$0")/cli_lib.sh"
LBM="$1"
FIXTURES="$2"
cd "$WORK"

# The misspelled key that `povstream check` leaves to the solver.
printf 'lbm {\n  domain <10,10,10>;\n  tua 0.8;\n}\npovray { spacing 2; }\n' > typo.prm
expect 2 "^lbm-mini: typo.prm:3:3: unknown key 'tua' in block 'lbm'" "$LBM" --check typo.prm

# The povray block and its resources are checked against the lbm block's domain.
printf 'lbm { domain <10,10,10>; }\npovray {\n  DensField { x L 5..2; field FIELD_DENS; }\n}\n' > rev.prm
expect 2 "^lbm-mini: rev.prm:3:17: DensField range x 5..2 is reversed" "$LBM" --check rev.prm
printf 'lbm { domain <10,10,10>; }\npovray {\n  resource { file nothing.inc; }\n}\n' > res.prm
expect 2 "^lbm-mini: res.prm:3:3: resource file 'nothing.inc' not found" "$LBM" --check res.prm
printf 'lbm { domain <10,10,10>; }\npovray {\n  DensField { x L 0..20; field FIELD_DENS; }\n}\n' > wide.prm
expect 0 "warning: DensField x 0..20 reaches beyond the domain" "$LBM" --check wide.prm
# lbm-mini names its flags (povstream_name_flag): a CellField's flag name must be one of them.
printf 'lbm { domain <10,10,10>; }\npovray {\n  CellField { flag { value no_slip; } flag { value NOSLP; } }\n}\n' > flags.prm
expect 2 "^lbm-mini: flags.prm:3:39: the solver named no flag 'NOSLP' in FLAG_FIELD \(it named Fluid 1, NoSlip 256, .*\); did you mean 'NoSlip'\?" "$LBM" --check flags.prm

# Valid files: both blocks named, other blocks listed as not checked.
expect 0 "lbm-mini: block \`lbm\` at $FIXTURES/povray-block.prm:3:1: valid \(domain 60x40x30" "$LBM" --check "$FIXTURES/povray-block.prm"
grep -q "block \`povray\` at $FIXTURES/povray-block.prm:7:1: valid (0 DensField(s), 1 camera(s), 2 resource(s) found)" out.txt ||
  failed "the povray block is not reported valid"
printf 'lbm { domain <4,4,4>; }\nfreesurface { povvistype 2; }\n' > other.prm
expect 0 "block \`freesurface\` at other.prm:2:1: not checked" "$LBM" --check other.prm
grep -q "no povray block" out.txt || failed "a file without povray block is not said to run without visualization"

# Usage errors are 2 as well; a file without an lbm block is invalid.
expect 2 "no parameter file given" "$LBM" --check
expect 2 "^lbm-mini: $FIXTURES/freesurface.prm:1:1: no \`lbm \{ ... \}\` block" "$LBM" --check "$FIXTURES/freesurface.prm"

# No MPI: with a communication layer that cannot start (Open MPI told to use a PML that does not exist)
# a run fails in MPI_Init, --check does not.
if OMPI_MCA_pml=no_such_pml "$LBM" other.prm --steps 1 > mpi.txt 2>&1; then
  echo "note: this MPI ignores OMPI_MCA_pml; the no-MPI check is skipped"
else
  expect 0 "lbm-mini: block \`lbm\` at other.prm:1:1: valid" env OMPI_MCA_pml=no_such_pml "$LBM" --check other.prm
fi
finish
