#!/usr/bin/env bash
# Listing 3 drives a real run: a small MPI program (objects/listing3_solver.cpp) reads the report's object
# block (cases/listing03-object-block.prm, verbatim) and puts the sphere's state through the adaptor on 2
# ranks as it moves across their border, with a box that vanishes and returns, a shadow copy, a zero force
# and invalid objects; `povstream serve` writes dat/Objects_<frame>.inc, and real POV-Ray renders frames
# 6, then 2 and 4 (earlier frames after later ones): pixel checks find the sphere where its state says, its
# track behind it and not ahead, its force cone, and the box only where it is present.
source "$(dirname "$0")/lib.sh"
SOLVER="${2:?usage: $0 BIN_DIR LISTING3_SOLVER}"
if [[ -f "${POVSTREAM_SHARED_DIR:-/nonexistent}/seed/listings/listing03-object-block.prm" ]]; then
  cmp -s "$POVSTREAM_SHARED_DIR/seed/listings/listing03-object-block.prm" "$HERE/cases/listing03-object-block.prm" ||
    fail "cases/listing03-object-block.prm is not the report's Listing 3"
fi
cat "$HERE/cases/listing03-object-block.prm" "$HERE/cases/objects-povray.prm" > "$WORK/run.prm"
ep=$(free_endpoint)
out="$WORK/out"
start_server "$ep" "$out" --writers 3
POVSTREAM_ENDPOINT="$ep" mpiexec --oversubscribe -n 2 "$SOLVER" "$WORK/run.prm" > "$WORK/solver.log" 2>&1 ||
  { cat "$WORK/solver.log"; fail "solver failed"; }
wait_server "$SERVER_PID" 60
cat "$out.log"
cat "$WORK/solver.log"
grep -q " 0 rejected, 9 frames written, 0 discarded" "$out.log" || fail "the server refused or discarded something"
# Rejected on the rank, named with their cause; the frame still travelled (9 written).
grep -q "put_objects: object 2 (id 3) rejected: position\[0\] is nan" "$WORK/solver.log" || fail "NaN position not named"
grep -q "put_objects: object 3 (id 4) rejected: force\[2\] is inf" "$WORK/solver.log" || fail "Inf force not named"
! grep -q "object3_\|object4_" "$out/dat/Objects_1.inc" || fail "a rejected object reached the scene"
# The shadow copy of frame 3 was resolved to one object.
grep -q "1 duplicate record(s) of 1 id(s) in this frame, the lowest rank's kept: 1 (ranks 0 1)" \
  "$out/dat/Objects_3.inc" || fail "the shadow copy was not counted"
# One object 1, one track of 7 positions in frame 6 (frames 0..6, across the rank border at frame 4).
[[ $(grep -c "// object 1: sphere" "$out/dat/Objects_6.inc") == 1 ]] || fail "object 1 is not drawn once"
grep -q "// track of object 1: 7 positions from frame 0" "$out/dat/Objects_6.inc" || fail "track of frame 6"
grep -q "#declare object2_present = false;" "$out/dat/Objects_4.inc" || fail "object 2 should be absent in frame 4"
grep -q "#declare object2_position = <16, 8, 26>;" "$out/dat/Objects_4.inc" || fail "object 2 lost its last state"

for f in 6 2 4; do
  "$BIN/povstream" render "$out" --frames "$f" --size 480x240 || fail "render of frame $f failed"
  ffmpeg -loglevel error -y -i "$out/png/Cam0_$f.png" -f image2 -vcodec ppm "$WORK/frame$f.ppm"
done
check() { python3 "$HERE/objects/objects_check.py" "$WORK/frame$1.ppm" "$out/dat/Objects_$1.inc" "${@:2}"; }
check 6 object track-behind no-track-ahead force box || fail "frame 6"
check 2 object track-behind no-track-ahead no-force box || fail "frame 2 (rendered after frame 6)"
check 4 object track-behind no-track-ahead force no-box || fail "frame 4"
[[ -n "${POVSTREAM_KEEP_PNG:-}" ]] && cp "$out"/png/*.png "$POVSTREAM_KEEP_PNG"/
echo "PASS"
