#!/usr/bin/env bash
# Every GhostLayerField kind the coupling reads in place (FieldKinds) on RANKS ranks: POV-Ray's FIELD
# functions at every cell centre equal the field's values within the quantization bound.
source "$(dirname "$0")/lib.sh"
ranks=${1:-2}
cp "$APP_BIN/field_kinds.prm" "$WORK/"
OUT="$WORK/out"
start_server "$OUT"
run_app "$ranks" FieldKinds field_kinds.prm
wait_server 30
python3 - "$OUT" <<'PY' || fail "a field kind does not arrive as the field holds it"
import subprocess, sys
out = sys.argv[1]
fields = ["FIELD_D_FZYX_0", "FIELD_F_ZYXF_2", "FIELD_D3_ZYXF_1", "FIELD_F3_FZYX_3", "FIELD_V3_ZYXF_2"]
names = [f + str(i) for i, f in enumerate(fields)]  # DensField i of field f: FIELD function f<i>
cells = [(x, y, z) for z in range(8) for y in range(10) for x in range(18)]
with open(out + "/kinds.pov", "w") as s:
    s.write('#declare timestep = 0;\n#include "Globals.inc"\n#fopen o "kinds.txt" write\n')
    for n in names:
        for x, y, z in cells:
            s.write('#write (o, str(%s(%g, %g, %g), 0, 6), "\\n")\n' % (n, x + 0.5, z + 0.5, y + 0.5))
    s.write('#fclose o\ncamera { location <0, 0, -10> look_at 0 }\n')
subprocess.run(["povray", "-D", "+W8", "+H8", "+Ikinds.pov", "+Okinds.png"], cwd=out, check=True,
               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
got = [float(v) for v in open(out + "/kinds.txt").read().split()]
bound = 80000 / (2 * (2 ** 32 - 1)) + 1e-9
bad = 0
for i, n in enumerate(names):
    worst = max(abs(got[i * len(cells) + k] - (x + 100 * y + 10000 * z)) for k, (x, y, z) in enumerate(cells))
    print("%s: %d cells, largest |error| %.2e (bound %.2e)" % (n, len(cells), worst, bound))
    bad += worst > bound
sys.exit(1 if bad else 0)
PY
echo PASS
