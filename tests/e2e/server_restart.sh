#!/usr/bin/env bash
# The server is killed (SIGKILL) mid-run and started again on the same endpoint and --out. The ranks'
# connections are made again and each says Hello again (rank 0 with its Config, every CellField mask whole
# again), whether frames are still to come (mid: before the next one, and every frame from the later rank's
# Hello on is written complete, its df3 volume, CellField mask and sphere the bytes of an undisturbed run) or
# the solver has sent its last frame (end: while closing, and the new server closes the run by itself). The
# frames in between are lost: those the killed server had not written, and those a rank sent before its
# Hello reached the new server.
source "$(dirname "$0")/lib.sh"
source "$HERE/survive_lib.sh"
reference "$(free_endpoint)" "$WORK/ref"
replace_server restart mid
replace_server restart end
echo "PASS"
