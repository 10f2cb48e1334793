#!/usr/bin/env bash
# `povstream serve` as one MPI job of K = 1, 2 and 3 processes, fed by lbm-mini on 8 ranks: the canal
# (DensFields, a VectorField), porous medium (a CellField), sphere (objects) and breaking dam (a free
# surface) write the same df3 files, objects includes, free-surface and VectorField includes byte for byte
# for every K; the CellField includes select the same cells; the dam's mesh stays closed and manifold
# across the seams between the server processes.
#   cluster_identical.sh BIN_DIR [CASE...]   (default: canal porous sphere dam)
source "$(dirname "$0")/lib.sh"
CASES=("${@:2}")
[[ ${#CASES[@]} -gt 0 ]] || CASES=(canal porous sphere dam)
declare -A STEPS=([canal]=750 [porous]=400 [sphere]=300 [dam]=900)
cp "$HERE/../../solver-mini/cases/"*.inc "$HERE/../../solver-mini/cases/Densities.dat" "$WORK/"

serve_job() {  # serve_job K OUT: the K-process job in the background; sets SERVER_PID and ep
  local k="$1" out="$2"
  mpiexec --oversubscribe -n "$k" "$BIN/povstream" serve --listen "tcp://127.0.0.1:*" --out "$out" \
    --exit-after-run > "$out.log" 2>&1 &
  SERVER_PID=$!
  SERVERS+=("$SERVER_PID")
  ep=$(listening_endpoint "$out.log")
}

for c in "${CASES[@]}"; do
  cp "$HERE/../../solver-mini/cases/$c.prm" "$WORK/$c.prm"
  for k in 1 2 3; do
    out="$WORK/$c-k$k"
    serve_job "$k" "$out"
    (cd "$WORK" && run_solver 8 "$ep" "$c.prm" --steps "${STEPS[$c]}") > "$out.solver.log" 2>&1 ||
      { cat "$out.solver.log"; fail "$c: solver failed (K = $k)"; }
    wait_server "$SERVER_PID" 300 || { cat "$out.log"; fail "$c: the K = $k job failed"; }
    n=$(frames_in_manifest "$out")
    [[ $n -gt 0 ]] || { cat "$out.log"; fail "$c: K = $k wrote no frame"; }
  done
  base="$WORK/$c-k1"
  files=$(cd "$base" && find dat -type f \( -name '*.df3' -o -name 'Objects*.inc' -o -name 'FreeSurface*.inc' \
    -o -name 'VectorField*.inc' -o -name 'DensField*.inc' \) | sort)
  [[ -n "$files" ]] || fail "$c: no data files with K = 1"
  for k in 2 3; do
    other="$WORK/$c-k$k"
    [[ "$(frames_in_manifest "$other")" == "$(frames_in_manifest "$base")" ]] ||
      fail "$c: K = $k wrote $(frames_in_manifest "$other") frames, K = 1 $(frames_in_manifest "$base")"
    # Every frame whole: a rank sent to another process at its first Hello takes every frame there.
    /usr/bin/python3 -c "
import sys
rows = [l.split('\t') for l in open(sys.argv[1]) if not l.startswith('#')]
bad = [r[0] for r in rows if r[3] != 'complete']
sys.exit('frames not complete: ' + ' '.join(bad) if bad else 0)" "$other/manifest.tsv" || fail "$c: K = $k"
    # The same manifest: frames, steps, ranks, status and files (each once).
    /usr/bin/python3 -c "
import sys
def rows(p):
    return [l.split('\t')[:4] + [sorted(l.split('\t')[4].split(','))] for l in open(p) if not l.startswith('#')]
a, b = rows(sys.argv[1]), rows(sys.argv[2])
sys.exit(0 if a == b else 'manifests differ: %s / %s' % (next((x, y) for x, y in zip(a, b) if x != y) if any(x != y for x, y in zip(a, b)) else (len(a), len(b))))" \
      "$base/manifest.tsv" "$other/manifest.tsv" || fail "$c: K = $k"
    # Its checksums are the files' (those written together come from every process's part of the file).
    /usr/bin/python3 -c "
import sys, zlib
d = sys.argv[1]
for l in open(d + '/manifest.tsv'):
    if l.startswith('#'): continue
    r = l.rstrip('\n').split('\t')
    for f, c in zip(r[4].split(','), r[6].split(',')):
        got = '%08x' % zlib.crc32(open(d + '/' + f, 'rb').read())
        assert got == c, '%s: the manifest says %s, the file is %s' % (f, c, got)" "$other" || fail "$c: K = $k"
    for f in $files; do
      [[ -f "$other/$f" ]] || fail "$c: K = $k has no $f"
      cmp -s "$base/$f" "$other/$f" || fail "$c: $f differs between K = 1 and K = $k"
    done
    for f in $(cd "$base" && find dat -type f -name 'CellField*.inc' | sort); do
      /usr/bin/python3 "$HERE/cluster_cells.py" "$base/$f" "$other/$f" || fail "$c: $f selects other cells with K = $k"
    done
  done
  if [[ -n "$(cd "$base" && find dat -name 'CellField*.inc')" ]]; then
    # Other boxes, the same cells: POV-Ray draws the same picture, but for a ray that meets a box at an
    # edge where the boxes are cut differently (its face taken by the ray's direction within POV-Ray's
    # CLOSE_TOLERANCE; docs/SCENE.md): at most 1 pixel in 1000.
    for k in 1 3; do
      "$BIN/povstream" render "$WORK/$c-k$k" --frames 0 --camera 0 --size 160x120 --photons off > "$WORK/$c-k$k.render.log" 2>&1 ||
        { cat "$WORK/$c-k$k.render.log"; fail "$c: render of K = $k failed"; }
    done
    /usr/bin/python3 -c "
import sys
from PIL import Image
a, b = (Image.open(p).convert('RGB') for p in sys.argv[1:])
n = sum(1 for p, q in zip(a.getdata(), b.getdata()) if p != q)
print(f'{n} of {a.width * a.height} pixels differ between K = 1 and K = 3')
sys.exit(0 if a.size == b.size and n * 1000 <= a.width * a.height else 1)" "$WORK/$c-k1/png/Cam0_0.png" "$WORK/$c-k3/png/Cam0_0.png" ||
      fail "$c: frame 0 renders differently for K = 1 and K = 3"
  fi
  echo "$c: $(echo "$files" | wc -w) files identical for K = 1, 2, 3"
done
if [[ " ${CASES[*]} " == *" dam "* ]]; then
  last=$(cd "$WORK/dam-k3/dat" && ls FreeSurface*.inc | sort -t_ -k2 -n | tail -1)
  /usr/bin/python3 "$HERE/cluster_mesh_check.py" "$WORK/dam-k3/dat/$last" || fail "the K = 3 dam mesh is not closed and manifold"
fi
echo "PASS: ${CASES[*]} identical for K = 1, 2, 3"
