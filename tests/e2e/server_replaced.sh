#!/usr/bin/env bash
# A second server replaces the first mid-run: the first stops (SIGINT) and another one binds the same
# endpoint with an --out of its own. The ranks' connections are made again and each says Hello again (rank 0
# with its Config, every CellField mask whole again), whether frames are still to come (mid: before the next
# one, and the second server writes every frame from the later rank's Hello on complete, the bytes of an
# undisturbed run) or the solver has sent its last frame (end: while closing, and the second server closes
# the run by itself). The frames in between are lost: those sent to the first after it stopped reading, and
# those a rank sent before its Hello reached the second.
source "$(dirname "$0")/lib.sh"
source "$HERE/survive_lib.sh"
reference "$(free_endpoint)" "$WORK/ref"
replace_server replace mid
replace_server replace end
echo "PASS"
